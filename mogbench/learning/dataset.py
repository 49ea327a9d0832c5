"""The grasp dataset format, ``mogbench.graspdata/1``.

A dataset is a directory::

    dataset.npz     the samples, columnar (below); np.load(allow_pickle=False)
    dataset.json    schema, policy, command line, planner/uncertainty settings,
                    scene seeds, class histogram, sha256 of dataset.npz
    histogram.json  the class histogram alone (Table I of the paper)
    chunks/         one npz per collected scene, kept so collection resumes

Columns of ``dataset.npz`` (S samples, O group objects, V vertices)::

    scene_seed    (S,)   int64   generate_scene seed of the sample's scene
    step          (S,)   int32   pick attempt index within that scene
    label         (S,)   int8    N_g: the group's objects that reached the box,
                                 read from the simulation (never the planner)
    n_in_box      (S,)   int16   all objects that reached the box
    grasp         (S, 3) float64 executed command [x, y, theta] (world, m, rad)
    gamma         (S,)   float64 gamma of that grasp (NaN for random grasps)
    n_cands       (S,)   int32   candidates the grasp was chosen from
    group_offset  (S+1,) int64   sample s's objects are obj_*[group_offset[s]:group_offset[s+1]]
    obj_id        (O,)   int32   object ids of the group, ascending
    vert_offset   (O+1,) int64   object o's vertices are vertices[vert_offset[o]:vert_offset[o+1]]
    vertices      (V, 2) float64 the group's polygons as the planner observed
                                 them (world frame, CCW, m)

Optional context columns (written since issue 13; a dataset without them
loads with ``has_context`` all False): the other objects the planner saw on
the table at that attempt, so that features about a grasp's surroundings (a
jaw landing on a neighbour outside the group) can be computed::

    has_context     (S,)   bool    whether the sample recorded its context
    ctx_offset      (S+1,) int64   sample s's context polygons are ctx_*[ctx_offset[s]:ctx_offset[s+1]]
    ctx_vert_offset (C+1,) int64   context polygon c is ctx_vertices[ctx_vert_offset[c]:ctx_vert_offset[c+1]]
    ctx_vertices    (W, 2) float64 observed outlines (world frame, CCW, m)

Features are recomputed from these raw inputs (``dataset_features``), so a
new feature version needs no new data.
"""

from __future__ import annotations

import hashlib
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mogbench.errors import DatasetError
from mogbench.io import write_bytes_atomic
from mogbench.loading import load_arrays, parsing, read_bytes
from mogbench.learning.features import N_G_MAX, FeatureSpec, grasp_features

DATASET_SCHEMA = "mogbench.graspdata/1"
DATASET_NPZ = "dataset.npz"
DATASET_JSON = "dataset.json"

COLUMNS = {
    "scene_seed": np.int64, "step": np.int32, "label": np.int8, "n_in_box": np.int16, "grasp": np.float64,
    "gamma": np.float64, "n_cands": np.int32, "group_offset": np.int64, "obj_id": np.int32,
    "vert_offset": np.int64, "vertices": np.float64,
}
CONTEXT_COLUMNS = {"has_context": np.bool_, "ctx_offset": np.int64, "ctx_vert_offset": np.int64,
                   "ctx_vertices": np.float64}


@dataclass(frozen=True)
class GraspSample:
    scene_seed: int
    step: int
    group: tuple[int, ...]
    polygons: tuple[np.ndarray, ...]
    grasp: np.ndarray
    label: int
    n_in_box: int
    gamma: float
    n_cands: int
    context: tuple[np.ndarray, ...] | None = None
    """Observed outlines of the table's other objects; None: not recorded."""


def to_columns(samples: list[GraspSample]) -> dict[str, np.ndarray]:
    objs = [(i, p) for s in samples for i, p in zip(s.group, s.polygons)]
    cols = {
        "scene_seed": [s.scene_seed for s in samples], "step": [s.step for s in samples],
        "label": [s.label for s in samples], "n_in_box": [s.n_in_box for s in samples],
        "grasp": np.array([s.grasp for s in samples], dtype=float).reshape(-1, 3),
        "gamma": [s.gamma for s in samples], "n_cands": [s.n_cands for s in samples],
        "group_offset": np.concatenate([[0], np.cumsum([len(s.group) for s in samples])]),
        "obj_id": [i for i, _ in objs],
        "vert_offset": np.concatenate([[0], np.cumsum([len(p) for _, p in objs])]),
        "vertices": np.concatenate([p for _, p in objs]) if objs else np.zeros((0, 2)),
    }
    ctx_polys = [p for s in samples for p in (s.context or ())]
    cols.update({
        "has_context": [s.context is not None for s in samples],
        "ctx_offset": np.concatenate([[0], np.cumsum([len(s.context or ()) for s in samples])]),
        "ctx_vert_offset": np.concatenate([[0], np.cumsum([len(p) for p in ctx_polys])]),
        "ctx_vertices": np.concatenate(ctx_polys) if ctx_polys else np.zeros((0, 2)),
    })
    dtypes = {**COLUMNS, **CONTEXT_COLUMNS}
    return {k: np.asarray(v, dtype=dtypes[k]) for k, v in cols.items()}


def with_context_columns(cols: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``cols`` with empty context columns added if it has none (a dataset
    collected before they existed)."""
    if all(k in cols for k in CONTEXT_COLUMNS):
        return cols
    s = len(cols["label"])
    return {**cols, "has_context": np.zeros(s, bool), "ctx_offset": np.zeros(s + 1, np.int64),
            "ctx_vert_offset": np.zeros(1, np.int64), "ctx_vertices": np.zeros((0, 2))}


def from_columns(cols: dict[str, np.ndarray]) -> list[GraspSample]:
    cols = with_context_columns(cols)
    go, vo, v = cols["group_offset"], cols["vert_offset"], cols["vertices"]
    co, cvo, cv = cols["ctx_offset"], cols["ctx_vert_offset"], cols["ctx_vertices"]
    out = []
    for s in range(len(cols["label"])):
        objs = range(go[s], go[s + 1])
        ctx = tuple(cv[cvo[c]: cvo[c + 1]] for c in range(co[s], co[s + 1])) if cols["has_context"][s] else None
        out.append(GraspSample(
            int(cols["scene_seed"][s]), int(cols["step"][s]), tuple(int(cols["obj_id"][o]) for o in objs),
            tuple(v[vo[o]: vo[o + 1]] for o in objs), cols["grasp"][s], int(cols["label"][s]),
            int(cols["n_in_box"][s]), float(cols["gamma"][s]), int(cols["n_cands"][s]), ctx))
    return out


def concat_columns(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return to_columns([s for p in parts for s in from_columns(p)])


def take(cols: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    return to_columns(from_columns(cols)[:n])


def columns_bytes(cols: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **cols)
    return buf.getvalue()


def save_columns(path: Path, cols: dict[str, np.ndarray]) -> str:
    """Write atomically; return the sha256 of the bytes written."""
    data = columns_bytes(cols)
    write_bytes_atomic(Path(path), data)
    return hashlib.sha256(data).hexdigest()


def validate_columns(cols: dict[str, np.ndarray], source: str) -> None:
    missing = sorted(set(COLUMNS) - set(cols))
    if missing:
        raise DatasetError(f"{source}: missing columns {missing}")
    s = len(cols["label"])
    for k in ("scene_seed", "step", "n_in_box", "gamma", "n_cands"):
        if cols[k].shape != (s,):
            raise DatasetError(f"{source}: column {k!r} has shape {cols[k].shape}, expected ({s},)")
    go, vo = cols["group_offset"], cols["vert_offset"]
    o, v = len(cols["obj_id"]), len(cols["vertices"])
    if cols["grasp"].shape != (s, 3) or cols["vertices"].shape != (v, 2):
        raise DatasetError(f"{source}: 'grasp' must be (S, 3) and 'vertices' (V, 2)")
    if go.shape != (s + 1,) or go[0] != 0 or go[-1] != o or np.any(np.diff(go) < 1):
        raise DatasetError(f"{source}: 'group_offset' does not index 'obj_id' (every group needs an object)")
    if vo.shape != (o + 1,) or vo[0] != 0 or vo[-1] != v or np.any(np.diff(vo) < 3):
        raise DatasetError(f"{source}: 'vert_offset' does not index 'vertices' (every polygon needs 3 vertices)")
    check_labels(cols["label"], go, source)
    if not (np.isfinite(cols["grasp"]).all() and np.isfinite(cols["vertices"]).all()):
        raise DatasetError(f"{source}: non-finite grasp or vertex coordinates")
    present = [k for k in CONTEXT_COLUMNS if k in cols]
    if present and len(present) != len(CONTEXT_COLUMNS):
        raise DatasetError(f"{source}: context columns {sorted(set(CONTEXT_COLUMNS) - set(present))} missing "
                           f"(a dataset has all of {sorted(CONTEXT_COLUMNS)} or none)")
    if present:
        co, cvo, w = cols["ctx_offset"], cols["ctx_vert_offset"], len(cols["ctx_vertices"])
        if cols["has_context"].shape != (s,) or co.shape != (s + 1,) or co[0] != 0 or np.any(np.diff(co) < 0):
            raise DatasetError(f"{source}: 'has_context'/'ctx_offset' do not have one entry per sample")
        if cvo.shape != (co[-1] + 1,) or cvo[0] != 0 or cvo[-1] != w or np.any(np.diff(cvo) < 3):
            raise DatasetError(f"{source}: 'ctx_vert_offset' does not index 'ctx_vertices'")
        if cols["ctx_vertices"].shape != (w, 2) or not np.isfinite(cols["ctx_vertices"]).all():
            raise DatasetError(f"{source}: 'ctx_vertices' must be finite (W, 2)")


def check_labels(label: np.ndarray, group_offset: np.ndarray, source: str) -> None:
    """One label per group, each a whole number of objects from 0 to its group's size."""
    size = np.diff(group_offset)
    if len(label) != len(size):
        raise DatasetError(f"{source}: {len(label)} labels but {len(size)} groups (group_offset)")
    # a NaN or fractional label would otherwise be cast silently (NaN to a huge negative, 1.5 to 1)
    if not (label.dtype.kind in "iu" or (label.dtype.kind == "f" and np.all(label == np.round(label)))):
        raise DatasetError(f"{source}: column 'label' must hold whole numbers of objects (dtype {label.dtype})")
    lab = label.astype(int)
    if np.any(lab < 0) or np.any(lab > size):
        bad = int(np.flatnonzero((lab < 0) | (lab > size))[0])
        raise DatasetError(f"{source}: sample {bad} has label {lab[bad]} outside 0..{size[bad]} (its group size)")


def load_columns(path: Path) -> dict[str, np.ndarray]:
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: dataset file not found")
    cols = load_arrays(path, "dataset-arrays")
    with parsing(path, "dataset-arrays"):
        validate_columns(cols, str(path))
    return cols


def file_sha256(path: Path) -> str:
    return hashlib.sha256(read_bytes(path, "dataset-arrays")).hexdigest()


def histogram(labels: np.ndarray, n_classes: int = N_G_MAX + 1) -> list[int]:
    """Samples per N_g class 0..n_classes-1 (Table I)."""
    return np.bincount(np.asarray(labels, dtype=int), minlength=n_classes)[:n_classes].tolist()


def dataset_features(cols: dict[str, np.ndarray], spec: FeatureSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X (S, 65), y (S,), n_o (S,)) recomputed from the raw inputs."""
    samples = from_columns(cols)
    x = np.zeros((len(samples), spec.n_features))
    for k, s in enumerate(samples):
        x[k] = grasp_features(list(s.polygons), s.grasp[None], spec)[0]
    return x, cols["label"].astype(int), np.diff(cols["group_offset"]).astype(int)


def open_dataset(data_dir: Path) -> tuple[dict[str, np.ndarray], dict]:
    """(columns, dataset.json) of a dataset directory, checked: the directory
    and its ``dataset.npz`` exist, ``dataset.json`` (when present) is of this
    schema and its sha256 matches the npz (a truncated or replaced file is
    refused), and the columns are consistent. Errors name the file."""
    from mogbench.errors import MogbenchError
    from mogbench.loading import load_object

    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise DatasetError(f"{data_dir}: dataset directory not found (make one with `mogbench collect`)")
    npz, meta_path = data_dir / DATASET_NPZ, data_dir / DATASET_JSON
    if not npz.is_file():
        raise DatasetError(f"{npz}: dataset file not found (an unfinished collection? rerun its `collect` "
                           "command: it resumes from the chunks already written)")
    doc: dict = {}
    if meta_path.is_file():
        try:
            doc = load_object(meta_path, "dataset", fmt="json")
        except MogbenchError as e:
            raise DatasetError(f"{meta_path}: unreadable dataset record ({e})") from None
        if not isinstance(doc, dict) or doc.get("schema") != DATASET_SCHEMA:
            got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
            raise DatasetError(f"{meta_path}: dataset schema {got!r}, this mogbench reads {DATASET_SCHEMA!r}")
        if doc.get("sha256") and file_sha256(npz) != doc["sha256"]:
            raise DatasetError(f"{npz}: sha256 differs from {meta_path.name}'s: truncated, replaced or edited")
    return load_columns(npz), doc
