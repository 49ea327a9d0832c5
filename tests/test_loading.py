"""The guarded loader (``mogbench.loading``) and every loader built on it,
fuzzed: malformed variants of valid files (flipped bytes, truncation, deep
nesting, values of the wrong type, huge numbers, NaN, arbitrary bytes) must
load or raise one of mogbench's own errors, never anything else; and the
specific refusals of the issue each give a clear message naming the file."""

from __future__ import annotations

import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mogbench.errors import ConfigError, DatasetError, ModelError, MogbenchError, ResultsError, SceneError
from mogbench.loading import KINDS, MAX_DEPTH, load_arrays, load_document
from mogbench.paths import benchmark_scene_path

REPO = Path(__file__).resolve().parent.parent
FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))

# --- malformed variants of a valid file ---------------------------------------------------------

ODD_VALUES = ["x", "", [], {}, [[1, 2]], {"a": {"b": [None]}}, None, True, False, -1, 0, 2.5, 10 ** 30,
              float("nan"), float("inf"), -float("inf"), 1e308, [0.0] * 50]
ODD_LITERALS = [b"NaN", b"Infinity", b"-Infinity", b"1e999", b"-1e999", b"1e-999", b"123456789012345678901234567890",
                b"9" * 5000, b'"\\ud800"', b"true", b"null", b'"x"', b"[]", b"{}"]


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node[:20]):  # the first few of long lists are enough
            yield from _paths(v, (*prefix, i))


def _swap(doc, path, value):
    if not path:
        return value
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    parent[path[-1]] = value
    return doc


def _deep(n: int) -> bytes:
    return b"[" * n + b"]" * n


BYTE_DAMAGE = ["flip", "truncate", "bytes", "non-utf8"]


def _damaged(draw, valid: bytes, how: str) -> bytes:
    """A few bytes replaced, the end cut off, arbitrary bytes, or a byte that is not UTF-8 inserted."""
    if how == "flip":
        data = bytearray(valid)
        for i, b in draw(st.lists(st.tuples(st.integers(0, len(data) - 1), st.integers(0, 255)), min_size=1,
                                  max_size=8)):
            data[i] = b
        return bytes(data)
    if how == "truncate":
        return valid[:draw(st.integers(0, len(valid) - 1))]
    if how == "non-utf8":
        i = draw(st.integers(0, len(valid) - 1))
        return valid[:i] + draw(st.sampled_from([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x80\x80"])) + valid[i:]
    return draw(st.binary(max_size=3000))


@st.composite
def json_variants(draw, valid: bytes) -> bytes:
    doc = json.loads(valid)
    how = draw(st.sampled_from([*BYTE_DAMAGE, "swap", "literal", "nest"]))
    if how in BYTE_DAMAGE:
        return _damaged(draw, valid, how)
    if how == "swap":
        paths = list(_paths(doc))
        path = paths[draw(st.integers(0, len(paths) - 1))]
        value = draw(st.sampled_from(ODD_VALUES))
        return json.dumps(_swap(doc, path, json.loads(json.dumps(value)))).encode()
    if how == "literal":  # a number of the file replaced by an out-of-range literal
        numbers = [m.span() for m in re.finditer(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?", valid)]
        a, b = numbers[draw(st.integers(0, len(numbers) - 1))]
        return valid[:a] + draw(st.sampled_from(ODD_LITERALS)) + valid[b:]
    if how == "nest":
        n = draw(st.sampled_from([MAX_DEPTH, 100, 3000, 100_000]))
        paths = [p for p in _paths(doc) if p]
        path = paths[draw(st.integers(0, len(paths) - 1))]
        text = json.dumps(_swap(doc, path, "@@DEEP@@")).encode()
        return text.replace(b'"@@DEEP@@"', _deep(n))
    raise AssertionError(how)


@st.composite
def toml_variants(draw, valid: bytes) -> bytes:
    lines = valid.split(b"\n")
    how = draw(st.sampled_from([*BYTE_DAMAGE, "swap", "nest"]))
    if how in BYTE_DAMAGE:
        return _damaged(draw, valid, how)
    keyed = [i for i, line in enumerate(lines) if b" = " in line and not line.lstrip().startswith(b"#")]
    i = keyed[draw(st.integers(0, len(keyed) - 1))]
    key = lines[i].split(b" = ")[0]
    if how == "nest":
        value = _deep(draw(st.sampled_from([MAX_DEPTH, 100, 3000, 50_000])))
    else:
        value = draw(st.sampled_from([b'"x"', b"[]", b"{ a = 1 }", b"[[1], [2]]", b"nan", b"inf", b"-inf",
                                      b"1e999", b"99999999999999999999999999", b"true", b"0", b"-1",
                                      b"[0.0, 0.0, 0.0, 0.0]", b"1979-05-27T07:32:00Z"]))
    lines[i] = key + b" = " + value
    return b"\n".join(lines)


@st.composite
def npz_variants(draw, arrays: dict[str, np.ndarray]) -> bytes:
    def pack(d: dict) -> bytes:
        buf = io.BytesIO()
        np.savez(buf, **d)
        return buf.getvalue()

    valid = pack(arrays)
    how = draw(st.sampled_from([*BYTE_DAMAGE, "swap", "drop"]))
    if how in BYTE_DAMAGE:
        return _damaged(draw, valid, how)
    names = sorted(arrays)
    name = names[draw(st.integers(0, len(names) - 1))]
    changed = dict(arrays)
    if how == "drop":
        changed.pop(name)
    else:
        changed[name] = draw(st.sampled_from([
            np.array(["a", "b"]), np.zeros((0,)), np.full(arrays[name].shape, np.nan), np.array(3.0),
            np.zeros((2, 2, 2)), np.array([None, 1], dtype=object), np.array([True]),
            np.full(arrays[name].shape, 10 ** 18, dtype=np.int64), arrays[name].astype(np.float32)]))
    try:
        return pack(changed)
    except ValueError:  # object arrays need pickling: write it pickled, the loader must refuse it
        buf = io.BytesIO()
        np.savez(buf, **{k: v for k, v in changed.items()})
        return buf.getvalue()


def _only_mogbench_errors(load, path: Path, data: bytes) -> None:
    path.write_bytes(data)
    try:
        load(path)
    except MogbenchError as e:
        assert str(path.parent) in str(e), e  # the message names the file (or its neighbour: a model's weights)
        assert "\n" not in str(e)


# --- the loaders ----------------------------------------------------------------------------------

SCENE = benchmark_scene_path(0).read_bytes()


@FUZZ
@given(data=json_variants(SCENE))
def test_scene_loader_fuzz(tmp_path_factory, data):
    from mogbench.scene.format import load_scene

    _only_mogbench_errors(load_scene, tmp_path_factory.mktemp("s") / "scene.json", data)


@FUZZ
@given(data=json_variants((REPO / "assets" / "objects.json").read_bytes()))
def test_object_set_loader_fuzz(tmp_path_factory, data):
    from mogbench.scene.objects import load_object_set

    _only_mogbench_errors(load_object_set.__wrapped__, tmp_path_factory.mktemp("o") / "objects.json", data)


@FUZZ
@given(data=toml_variants((REPO / "experiments" / "table2.toml").read_bytes()))
def test_experiment_loader_fuzz(tmp_path_factory, data):
    from mogbench.harness.experiment import build_experiment, load_toml

    _only_mogbench_errors(lambda p: build_experiment(load_toml(p), {}), tmp_path_factory.mktemp("e") / "x.toml", data)


def _toml(doc: dict) -> bytes:
    """A TOML writer for the cell config's shape (top-level scalars, tables of scalars and lists)."""
    def lit(v):
        return json.dumps(v)

    head = [f"{k} = {lit(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    body = [f"\n[{k}]\n" + "\n".join(f"{kk} = {lit(vv)}" for kk, vv in v.items())
            for k, v in doc.items() if isinstance(v, dict)]
    return ("\n".join(head) + "\n" + "\n".join(body) + "\n").encode()


def _cell_config() -> dict:
    from mogbench.backends.real.config import example_cell_config

    return example_cell_config()


@FUZZ
@given(data=json_variants(json.dumps(_cell_config()).encode()))
def test_cell_config_json_fuzz(tmp_path_factory, data):
    from mogbench.backends.real.config import load_cell_config

    _only_mogbench_errors(load_cell_config, tmp_path_factory.mktemp("c") / "cell.json", data)


@FUZZ
@given(data=toml_variants(_toml(_cell_config())))
def test_cell_config_toml_fuzz(tmp_path_factory, data):
    from mogbench.backends.real.config import load_cell_config

    _only_mogbench_errors(load_cell_config, tmp_path_factory.mktemp("c") / "cell.toml", data)


def test_cell_config_toml_writer_gives_a_valid_file(tmp_path):
    from mogbench.backends.real.config import load_cell_config

    (tmp_path / "cell.toml").write_bytes(_toml(_cell_config()))
    assert load_cell_config(tmp_path / "cell.toml").robot.host == "192.168.1.10"


def _calibration() -> bytes:
    from mogbench.backends.real.calibration import Calibration, TableInBase
    from mogbench.camera import D435_OVERHEAD

    # Pixels -> table for the nominal overhead camera: a scale about the image centre (1 m above the table).
    f = D435_OVERHEAD.focal_px
    h = np.array([[1 / f, 0, -640 / f], [0, -1 / f, 360 / f], [0, 0, 1.0]])
    cal = Calibration(h, (0.0, 0.0, 1.0), (1280, 720), TableInBase(0.0, 0.45, 0.0, 0.0),
                      intrinsics=D435_OVERHEAD.intrinsics, residuals={"homography_rms_m": 0.0005})
    return json.dumps(cal.to_json()).encode()


@FUZZ
@given(data=json_variants(_calibration()))
def test_calibration_loader_fuzz(tmp_path_factory, data):
    from mogbench.backends.real.calibration import load_calibration

    _only_mogbench_errors(load_calibration, tmp_path_factory.mktemp("k") / "calibration.json", data)


def test_the_fuzzed_calibration_is_valid(tmp_path):
    from mogbench.backends.real.calibration import load_calibration

    (tmp_path / "c.json").write_bytes(_calibration())
    assert load_calibration(tmp_path / "c.json").image_size == (1280, 720)


MODEL = REPO / "mogbench" / "models" / "mognet"


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("model") / "m"
    shutil.copytree(MODEL, d)
    return d


def _rehash(data: bytes) -> bytes:
    """Recompute the content hash of a mutated model.json, so the fuzz reaches past the hash check."""
    from mogbench.learning.modelfile import _content_hash

    try:
        doc = json.loads(data)
        doc["content_sha256"] = _content_hash(doc)
        return json.dumps(doc).encode()
    except Exception:  # noqa: BLE001 - not a JSON object with a hashable body: use it as it is
        return data


@FUZZ
@given(data=json_variants(MODEL.joinpath("model.json").read_bytes()), rehash=st.booleans())
def test_model_metadata_fuzz(model_dir, data, rehash):
    from mogbench.learning.modelfile import load_model

    _only_mogbench_errors(lambda p: load_model(p.parent), model_dir / "model.json", _rehash(data) if rehash else data)


def _weights() -> dict[str, np.ndarray]:
    with np.load(MODEL / "weights.npz", allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@FUZZ
@given(data=npz_variants(_weights()))
def test_model_weights_fuzz(tmp_path_factory, data):
    """The weights as written (sha256 and size fixed up in model.json, so the arrays themselves are checked)."""
    import hashlib

    from mogbench.learning.modelfile import _content_hash, load_model

    d = tmp_path_factory.mktemp("w")
    shutil.copytree(MODEL, d / "m")
    doc = json.loads((d / "m" / "model.json").read_text())
    doc["weights"].update(sha256=hashlib.sha256(data).hexdigest(), bytes=len(data))
    doc["content_sha256"] = _content_hash(doc)
    (d / "m" / "model.json").write_text(json.dumps(doc))
    _only_mogbench_errors(lambda p: load_model(p.parent), d / "m" / "weights.npz", data)


def _dataset_columns() -> dict[str, np.ndarray]:
    from mogbench.learning.dataset import GraspSample, to_columns

    sq = np.array([[0, 0], [0.02, 0], [0.02, 0.02], [0, 0.02]], float)
    samples = [GraspSample(1000 + k, k, (0, 1), (sq, sq + 0.03), np.array([0.01, 0.02, 0.3]), k % 3, k % 3,
                           0.5, 12) for k in range(4)]
    return to_columns(samples)


@FUZZ
@given(data=npz_variants(_dataset_columns()))
def test_dataset_arrays_fuzz(tmp_path_factory, data):
    from mogbench.learning.dataset import load_columns

    _only_mogbench_errors(load_columns, tmp_path_factory.mktemp("d") / "dataset.npz", data)


@FUZZ
@given(data=json_variants(json.dumps({"policy": "filtered", "histogram": {"classes": [0, 1, 2], "counts": [4, 5, 6]},
                                      "n_samples": 15}).encode()))
def test_dataset_description_fuzz(tmp_path_factory, data):
    from mogbench.report.histograms import read_histogram

    _only_mogbench_errors(read_histogram, tmp_path_factory.mktemp("h") / "dataset.json", data)


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    """A finished toy run (test_harness_doubles' world): its episode files are what resuming reads."""
    from test_harness_doubles import BACKEND, METHOD, write_toy_scenes

    from mogbench.harness.experiment import build_experiment
    from mogbench.harness.runner import run_experiment

    d = tmp_path_factory.mktemp("run")
    scenes = write_toy_scenes(d, n_scenes=1, n_objects=4)
    exp = build_experiment(None, {"methods": METHOD, "scenes": [str(s) for s in scenes], "backend": BACKEND})
    run_experiment(exp, d / "out", progress=False, log=lambda m: None)
    return exp, d / "out"


def test_episode_loader_fuzz(toy_run):
    from mogbench.harness.results import ResultsDir, run_options
    from mogbench.methods.registry import get_method
    from mogbench.harness.results import load_episode_doc

    exp, out = toy_run
    spec = exp.episode_specs(exp.methods[0])[0]
    results = ResultsDir(out, get_method(exp.methods[0]), run_options(spec))
    path = results.episode_path(spec)
    valid = path.read_bytes()

    @FUZZ
    @given(data=json_variants(valid))
    def check(data):
        _only_mogbench_errors(lambda p: results.load_episode(spec), path, data)
        _only_mogbench_errors(load_episode_doc, path, data)

    try:
        check()
    finally:
        path.write_bytes(valid)


@FUZZ
@given(data=json_variants(json.dumps({"schema": "mogbench.materials/1", "table": {"mu": 0.5},
                                      "objects": {"frictional": {"mu": 0.5}}}).encode()))
def test_materials_documents_load_or_fail_cleanly(tmp_path_factory, data):
    _only_mogbench_errors(lambda p: load_document(p, "materials"), tmp_path_factory.mktemp("m") / "m.json", data)


# --- the refusals the issue names -----------------------------------------------------------------

def test_arbitrary_bytes_are_not_utf8(tmp_path):
    from mogbench.scene.format import load_scene

    p = tmp_path / "scene.json"
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(SceneError, match=r"scene\.json: not UTF-8 text \(byte 0x80 at offset 128\)"):
        load_scene(p)


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 100_000])
def test_deep_nesting_is_refused(tmp_path, depth):
    from mogbench.scene.format import load_scene

    p = tmp_path / "scene.json"
    p.write_bytes(b'{"schema": "mogbench.scene/1", "objects": ' + _deep(depth) + b"}")
    with pytest.raises(SceneError, match="nested deeper than any valid scene file"):
        load_scene(p)


def test_valid_files_are_not_too_deep():
    """The limit is above every valid file: the deepest, an episode document, nests 10."""
    assert load_document(benchmark_scene_path(0), "scene")  # and the run tests load episodes and models


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_files_far_beyond_any_valid_size_are_refused_unread(tmp_path, kind):
    p = tmp_path / "big.json"
    with p.open("wb") as f:
        f.truncate(KINDS[kind].max_bytes + 1)  # sparse: nothing is written, or read
    with pytest.raises(KINDS[kind].error, match=r"big\.json: \d+ bytes, far more than any valid"):
        load_document(p, kind)


def test_an_npz_that_inflates_beyond_any_valid_size_is_refused(tmp_path):
    p = tmp_path / "bomb.npz"
    np.savez_compressed(p, x=np.zeros(3_000_000))  # 24 MB of zeros in a few kB
    with pytest.raises(DatasetError, match="would inflate to 24000128 bytes"):
        load_arrays(p, "dataset-arrays", max_bytes=16 << 20)


@pytest.mark.parametrize("literal, message", [
    (b"NaN", r"objects\[0\]\.height is nan"),
    (b"1e999", r"objects\[0\]\.height is inf"),
    (b"12345678901234567890123", r"holds an integer of 23 digits"),
    (b"9" * 5000, r"holds an integer of 5000 digits"),
])
def test_numbers_no_valid_file_holds_are_refused(tmp_path, literal, message):
    from mogbench.scene.format import load_scene

    doc = json.loads(SCENE)
    doc["objects"][0]["height"] = "@@"
    p = tmp_path / "scene.json"
    p.write_bytes(json.dumps(doc).encode().replace(b'"@@"', literal))
    with pytest.raises(SceneError, match=message):
        load_scene(p)


@pytest.mark.parametrize("where, message", [
    ((1000.0, 0.05), r"object (\d+) at \(1000\.000, 0\.050\) m lies outside the workspace"),
    ((0.31, -0.1), r"object (\d+) at \(0\.310, -0\.100\) m lies outside the workspace"),
])
def test_objects_off_the_workspace_are_refused_with_id_and_position(tmp_path, where, message):
    from mogbench.scene.format import load_scene

    doc = json.loads(SCENE)
    o = doc["objects"][5]
    from mogbench.geometry.polygon import polygon_centroid

    v = np.array(o["vertices"])
    v = v - polygon_centroid(v) + np.array(where)
    o["vertices"] = v.tolist()
    o.pop("pose", None)
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=message) as e:
        load_scene(p)
    assert e.value.args[0].count(f"object {o['id']} at") == 1


def test_a_workspace_off_the_table_is_refused(tmp_path):
    from mogbench.scene.format import load_scene

    doc = json.loads(SCENE)
    doc["workspace"] = {"x": [-1000.0, 1000.0], "y": [-0.22, 0.22]}
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=r"workspace corner \(-1000, -0\.22\) m is 1000\.\d+ m from the robot base"):
        load_scene(p)


def test_wrong_types_name_the_file_and_field(tmp_path):
    from mogbench.scene.format import load_scene

    doc = json.loads(SCENE)
    doc["objects"][2]["pose"] = [1, 2, 3]
    p = tmp_path / "scene.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=r"scene\.json: object \d+: pose must be"):
        load_scene(p)


# --- every command, end to end: exit 2 and one line -----------------------------------------------

BAD_FILES = {
    "bytes.json": bytes(range(256)),
    "deep.json": _deep(100_000),
    "far.json": None,  # a scene with an object a thousand kilometres away
    "typed.json": b'{"schema": "mogbench.scene/1", "objects": {"id": 1}}',
}


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    for name, data in BAD_FILES.items():
        if data is None:
            doc = json.loads(SCENE)
            doc["objects"][0]["vertices"] = (np.array(doc["objects"][0]["vertices"]) + [1e6, 0]).tolist()
            data = json.dumps(doc).encode()
        (d / name).write_bytes(data)
    (d / "bytes.toml").write_bytes(bytes(range(256)))
    (d / "deep.toml").write_bytes(b"methods = " + _deep(50_000))
    (d / "typed.toml").write_bytes(b'methods = "sog"\nuncertainty = 3\n')
    model = d / "model"
    model.mkdir()
    (model / "model.json").write_bytes(_deep(100_000))
    data = d / "data"
    data.mkdir()
    (data / "dataset.npz").write_bytes(bytes(range(256)))
    run = d / "run"
    (run / "episodes").mkdir(parents=True)
    (run / "summary.json").write_bytes(b'{"schema": "mogbench.summary/1", "method": ' + _deep(5000) + b"}")
    return d


def _cli(*args) -> subprocess.CompletedProcess:
    env = {"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl", "HOME": "/tmp"}
    return subprocess.run([sys.executable, "-m", "mogbench", *map(str, args)], cwd=REPO, capture_output=True,
                          text=True, timeout=120, env=env)


@pytest.mark.parametrize("args, message", [
    (("scene", "--check", "{d}/bytes.json"), "not UTF-8 text"),
    (("scene", "--check", "{d}/deep.json"), "nested deeper"),
    (("scene", "--check", "{d}/far.json"), "lies outside the workspace"),
    (("scene", "--check", "{d}/typed.json"), "'objects' must be a non-empty list"),
    (("plan", "--scene", "{d}/bytes.json"), "not UTF-8 text"),
    (("sim", "--scene", "{d}/far.json", "--grasp", "0", "0", "0"), "lies outside the workspace"),
    (("perceive", "--scene", "{d}/deep.json"), "nested deeper"),
    (("run", "--method", "sog", "--scene", "{d}/far.json"), "lies outside the workspace"),
    (("run", "--config", "{d}/bytes.toml"), "not UTF-8 text"),
    (("run", "--config", "{d}/deep.toml"), "nested deeper"),
    (("run", "--config", "{d}/typed.toml"), r"\[uncertainty\] must be a table"),
    (("run", "--method", "sog", "--seeds", "1", "--backend", "real", "--cell-config", "{d}/deep.json",
      "--out", "{d}/r1"), "nested deeper"),
    (("run", "--method", "sog", "--seeds", "1", "--backend", "real", "--calibration", "{d}/bytes.json",
      "--out", "{d}/r2"), "not UTF-8"),
    (("train", "--data", "{d}/data", "-o", "{d}/out"), "unreadable npz"),
    (("report", "{d}/run", "-o", "{d}/rep"), "nested deeper"),
    (("table", "{d}/run"), "nested deeper"),
    (("calibrate", "--cell-config", "{d}/bytes.json", "--out", "{d}/cal.json"), "not UTF-8"),
    (("plan", "--scene", str(benchmark_scene_path(0)), "--scorer", "{d}/model"), "nested deeper"),
    (("perceive", "--scene", str(benchmark_scene_path(0)), "--image", "{d}/bytes.json"), "not an image"),
])
def test_commands_refuse_bad_files_in_one_line(bad_files, args, message):
    p = _cli(*(a.format(d=bad_files) for a in args))
    assert p.returncode == 2, (p.returncode, p.stderr[-3000:])
    lines = [line for line in p.stderr.strip().splitlines() if not line.startswith("mogbench run: 1 method")]
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr[-3000:]  # (run's header line aside)
    assert re.search(message, lines[0]), lines[0]
    assert str(bad_files) in lines[0]  # the file is named
