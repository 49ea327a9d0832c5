"""Collection at scale: an interrupted `collect` (killed mid-run) resumes from
the chunks it wrote and gives the same dataset as an uninterrupted run; bad
--samples and reserved scene seeds are refused; context columns round-trip.

A toy world stands in for the MuJoCo cell (a grasp picks the objects whose
centroid lies between the jaws); it is written to a module file so that a
separate `python -m mogbench collect` process can load it as module:factory."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from mogbench.errors import ConfigError, DatasetError
from mogbench.learning.collect import collect_dataset
from mogbench.learning.dataset import DATASET_NPZ, from_columns, load_columns, open_dataset

REPO = Path(__file__).resolve().parents[1]

TOY = textwrap.dedent('''
    import os, time
    import numpy as np
    from mogbench.backends.base import Observation, Outcome
    from mogbench.gripper import ROBOTIQ_2F85
    from mogbench.state import State

    class Toy:
        name = "toy"
        def reset(self, scene, random_state):
            self.state = scene.state()
        def observe(self):
            return Observation(self.state)
        def execute(self, grasp):
            time.sleep(float(os.environ.get("TOY_SLEEP", "0")))
            c = self.state.centroids() - np.array([grasp.x, grasp.y])
            hit = (np.abs(c @ grasp.closing_axis) < 0.03) & (np.abs(c @ grasp.jaw_axis) < ROBOTIQ_2F85.pad_width / 2)
            ids = tuple(i for i, h in zip(self.state.ids, hit) if h)
            self.state = State(tuple(o for o in self.state.objects if o.id not in ids))
            return Outcome(in_box=ids, execution_time_s=1.0)
        def objects_on_table(self):
            return len(self.state)
        def robot_time_s(self):
            return 0.0
        def close(self):
            pass

    def make(**kwargs):
        return Toy()
''')


@pytest.fixture
def toy_module(tmp_path, monkeypatch):
    mod_dir = tmp_path / "mods"
    mod_dir.mkdir()
    (mod_dir / "toycell.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(mod_dir))
    return mod_dir


def _cli(out: Path, mod_dir: Path, samples: str, sleep: float = 0.0) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": f"{REPO}{os.pathsep}{mod_dir}", "TOY_SLEEP": str(sleep)}
    return subprocess.Popen([sys.executable, "-m", "mogbench", "collect", "--policy", "random", "--samples", samples,
                             "-o", str(out), "--max-per-scene", "4", "--backend", "toycell:make"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_killed_collection_resumes_to_the_uninterrupted_result(toy_module, tmp_path):
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    collect_dataset("random", 20, whole, max_per_scene=4, backend="toycell:make", progress=lambda m: None,
                    command="x")
    p = _cli(killed, toy_module, "20", sleep=0.15)
    deadline = time.monotonic() + 60
    while len(list((killed / "chunks").glob("*.json"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.communicate()
    done_before = sorted(f.name for f in (killed / "chunks").glob("*.npz"))
    assert len(done_before) >= 2 and not (killed / DATASET_NPZ).exists()
    assert len(done_before) < 5, "the run finished before it was killed: the test did not interrupt it"
    p = _cli(killed, toy_module, "20")
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert f"resuming: {len(done_before)} scenes" in (killed / "collect.log").read_text()
    assert (killed / DATASET_NPZ).read_bytes() == (whole / DATASET_NPZ).read_bytes()


@pytest.mark.parametrize("bad", ["0", "-3", "1.5", "many"])
def test_samples_must_be_a_positive_integer_and_nothing_is_lost(toy_module, tmp_path, bad):
    out = tmp_path / "d"
    collect_dataset("random", 6, out, max_per_scene=4, backend="toycell:make", progress=lambda m: None)
    before = {f.name: f.read_bytes() for f in (out / "chunks").iterdir()}
    p = _cli(out, toy_module, bad)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "--samples" in err and "positive integer" in err and bad in err
    assert {f.name: f.read_bytes() for f in (out / "chunks").iterdir()} == before
    with pytest.raises(ConfigError, match="positive integer"):
        collect_dataset("random", 0, out, backend="toycell:make", progress=lambda m: None)


@pytest.mark.parametrize("first", [0, 9, 100, 119, 95, 200, 219, 195])
def test_collection_never_uses_benchmark_or_test_scenes(toy_module, tmp_path, first):
    with pytest.raises(ConfigError, match="collides with the"):
        # From 95 (195) the scenes run into the test split 100-119 (the confirmation split 200-219) before 500 samples.
        collect_dataset("random", 500, tmp_path / "d", first_seed=first, max_per_scene=4, backend="toycell:make",
                        progress=lambda m: None)


def test_samples_record_their_context_and_old_datasets_load(toy_module, tmp_path):
    out = tmp_path / "d"
    collect_dataset("random", 5, out, max_per_scene=4, backend="toycell:make", progress=lambda m: None)
    cols, doc = open_dataset(out)
    samples = from_columns(cols)
    from mogbench.scene.generate import generate_scene

    n_objects = len(generate_scene(1000).objects)
    first = samples[0]
    assert first.step == 0 and first.context is not None
    # The first attempt sees the whole scene: group + context = every object.
    assert len(first.group) + len(first.context) == n_objects
    # A dataset written before the context columns existed loads without context.
    old = {k: v for k, v in cols.items() if not k.startswith(("ctx_", "has_context"))}
    np.savez(tmp_path / "old.npz", **old)
    assert all(s.context is None for s in from_columns(load_columns(tmp_path / "old.npz")))


def test_open_dataset_refuses_missing_truncated_and_foreign(toy_module, tmp_path):
    out = tmp_path / "d"
    with pytest.raises(DatasetError, match="dataset directory not found"):
        open_dataset(out)
    collect_dataset("random", 5, out, max_per_scene=4, backend="toycell:make", progress=lambda m: None)
    import json

    doc = json.loads((out / "dataset.json").read_text())
    (out / "dataset.json").write_text(json.dumps({**doc, "schema": "mogbench.graspdata/0"}))
    with pytest.raises(DatasetError, match=r"dataset\.json: dataset schema 'mogbench.graspdata/0'"):
        open_dataset(out)
    (out / "dataset.json").write_text(json.dumps(doc))
    data = (out / DATASET_NPZ).read_bytes()
    (out / DATASET_NPZ).write_bytes(data[: len(data) // 2])
    with pytest.raises(DatasetError, match=r"dataset\.npz: sha256 differs"):
        open_dataset(out)
    (out / DATASET_NPZ).unlink()
    with pytest.raises(DatasetError, match=r"dataset\.npz: dataset file not found.*resumes"):
        open_dataset(out)
    cols = load_columns(out / "chunks" / "scene_001000.npz")
    np.savez(tmp_path / "wide.npz", **{**cols, "vertices": np.zeros((len(cols["vertices"]), 3))})
    with pytest.raises(DatasetError, match=r"wide\.npz: 'grasp' must be \(S, 3\) and 'vertices' \(V, 2\)"):
        load_columns(tmp_path / "wide.npz")


def test_on_policy_collects_the_models_own_choice_and_never_mixes_models(toy_module, tmp_path):
    from mogbench.learning.collect import model_sha256
    from mogbench.learning.scorer import load_mognet
    from mogbench.planning.config import PlannerConfig
    from mogbench.planning.groups import create_obj_groups
    from mogbench.planning.mu_mog import plan_grasp
    from mogbench.scene.generate import generate_scene

    out = tmp_path / "d"
    doc = collect_dataset("on-policy", 3, out, max_per_scene=4, backend="toycell:make", progress=lambda m: None,
                          scorer="mognet-plus")
    assert doc["scorer"] == "mognet-plus" and doc["scorer_sha256"] == model_sha256("mognet-plus")
    first = from_columns(open_dataset(out)[0])[0]
    # The first attempt of scene 1000 is what the model's planner chooses on it: Alg. 1's ranking of the
    # multi-object groups (largest first, ties in the chunk's random order) and its first robust grasp.
    state = generate_scene(1000).state()
    rng = np.random.default_rng(np.random.SeedSequence([1000, 3]).spawn(2)[1])
    groups = [g for g in create_obj_groups(state, PlannerConfig().gripper, 4) if len(g) >= 2]
    ranked = sorted((groups[i] for i in rng.permutation(len(groups))), key=len, reverse=True)
    plan = plan_grasp(state, PlannerConfig(), load_mognet("mognet-plus"), rng, groups=ranked)
    assert first.group == plan.group and np.allclose(first.grasp, np.array(plan.grasp, dtype=float))
    # The filtered policy (argmax gamma * A_T over groups in random order) chooses otherwise here.
    other = collect_dataset("filtered", 1, tmp_path / "f", max_per_scene=4, backend="toycell:make",
                            progress=lambda m: None)
    assert other["n_samples"] == 1
    f0 = from_columns(open_dataset(tmp_path / "f")[0])[0]
    assert (f0.group, tuple(f0.grasp)) != (first.group, tuple(first.grasp))
    # Resuming with another model is refused: its chunks would mix two policies.
    with pytest.raises(DatasetError, match="other settings"):
        collect_dataset("on-policy", 6, out, max_per_scene=4, backend="toycell:make", progress=lambda m: None,
                        scorer="mognet")
    with pytest.raises(ConfigError, match="--scorer"):
        collect_dataset("on-policy", 3, tmp_path / "e", max_per_scene=4, backend="toycell:make",
                        progress=lambda m: None)


def test_trainplus_with_data_trains_on_the_aggregate_and_records_it(toy_module, tmp_path):
    from mogbench.learning.plus_training import train_plus

    collect_dataset("random", 40, tmp_path / "a", max_per_scene=4, backend="toycell:make", progress=lambda m: None)
    collect_dataset("on-policy", 20, tmp_path / "b", max_per_scene=4, backend="toycell:make",
                    progress=lambda m: None, scorer="mognet-plus", first_seed=2000)
    groups = ("vertices", "band", "h0")
    alone = train_plus(tmp_path / "a", tmp_path / "m1", ["gbt"], groups)
    both = train_plus(tmp_path / "a", tmp_path / "m2", ["gbt"], groups, with_data=(tmp_path / "b",))
    assert alone["dataset"]["n_samples"] == 40 and both["dataset"]["n_samples"] == 60
    assert both["families"]["gbt"]["n"] == 12  # the seeded 20 % of all 60
    (w,) = both["dataset"]["with"]
    assert w["policy"] == "on-policy" and w["scorer"] == "mognet-plus" and w["n_samples"] == 20
    with pytest.raises(DatasetError):
        train_plus(tmp_path / "a", tmp_path / "m3", ["gbt"], groups, with_data=(tmp_path / "missing",))


def test_a_collection_records_its_cell_and_never_resumes_into_another(tmp_path):
    """The MuJoCo cell's materials digest is part of every chunk's key and of
    dataset.json: resuming a directory with another materials file is refused
    before any scene runs, as a default-cell change would otherwise mix cells."""
    from mogbench.backends.mujoco import materials
    from mogbench.learning.dataset import DATASET_JSON

    out = tmp_path / "d"
    doc = collect_dataset("random", 1, out, max_per_scene=1, progress=lambda m: None)
    assert doc["cell"] == materials.cell_digest() and "backend_options" not in doc
    assert '"cell"' in next((out / "chunks").glob("*.json")).read_text()
    wide = tmp_path / "wide.toml"  # the impedance width of the cell until 2026-12-23
    wide.write_text("[materials.frictional.object-object]\ncontact_width_m = 0.001\n")
    before = (out / DATASET_JSON).read_bytes()
    with pytest.raises(DatasetError, match="other settings"):
        collect_dataset("random", 2, out, max_per_scene=1, progress=lambda m: None,
                        backend_options={"materials": str(wide)})
    with pytest.raises(DatasetError, match="other settings"):  # the grip's settings are the cell's too
        collect_dataset("random", 2, out, max_per_scene=1, progress=lambda m: None,
                        backend_options={"grip_speed": 0.05})
    with pytest.raises(ConfigError, match="grip_speed"):
        collect_dataset("random", 2, tmp_path / "e", max_per_scene=1, progress=lambda m: None,
                        backend_options={"grip_speed": 0.5})
    assert (out / DATASET_JSON).read_bytes() == before and not (tmp_path / "e").exists()


def test_collect_cli_refuses_cell_options_it_cannot_apply_and_writes_nothing(toy_module, tmp_path):
    env = {**os.environ, "PYTHONPATH": f"{REPO}{os.pathsep}{toy_module}"}
    for extra, message in ((["--backend", "toycell:make", "--grip-speed", "0.05"], "needs --backend mujoco"),
                           (["--materials", str(tmp_path / "missing.toml")], "missing.toml"),
                           (["--grip-force", "300"], "grip_force: expected a grip force in 20-235 N"),
                           (["--policy", "on-policy", "--scorer", "no-such-model"], "no-such-model")):
        out = tmp_path / "o"
        p = subprocess.run([sys.executable, "-m", "mogbench", "collect", "--policy", "random", "--samples", "2",
                            "-o", str(out), *extra], env=env, capture_output=True, text=True, timeout=120)
        assert p.returncode == 2 and message in p.stderr, p.stderr
        assert not out.exists(), extra


def test_a_model_records_the_cell_its_data_came_from(toy_module, tmp_path):
    import json

    from mogbench.learning.dataset import DATASET_JSON
    from mogbench.learning.training import train_from_dataset

    collect_dataset("random", 40, tmp_path / "a", max_per_scene=4, backend="toycell:make", progress=lambda m: None)
    doc = json.loads((tmp_path / "a" / DATASET_JSON).read_text())
    assert "cell" not in doc  # another backend has no materials digest
    doc["cell"] = "sha256:0123456789abcdef"
    (tmp_path / "a" / DATASET_JSON).write_text(json.dumps(doc))
    train_from_dataset(tmp_path / "a", tmp_path / "m", seed=0)
    meta = json.loads((tmp_path / "m" / "model.json").read_text())
    assert meta["training"]["dataset"]["cell"] == "sha256:0123456789abcdef"
