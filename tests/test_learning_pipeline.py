"""collect -> train -> plan, on a handful of samples.

The pipeline test swaps the MuJoCo cell for a toy world (a grasp picks the
objects whose centroid lies between the jaws) so that it checks the
collection logic, the dataset format and resumption in a second;
test_learning_mujoco.py runs the same path on the real simulated cell."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mogbench.backends.base import Observation, Outcome
from mogbench.errors import DatasetError, ModelError
from mogbench.gripper import ROBOTIQ_2F85
from mogbench.learning import collect as collect_mod
from mogbench.learning.dataset import (
    DATASET_NPZ,
    dataset_features,
    from_columns,
    histogram,
    load_columns,
    save_columns,
    to_columns,
)
from mogbench.learning.scorer import MogNetScorer, load_mognet
from mogbench.state import State


class ToyWorld:
    """Objects whose centroid is within the open jaws' rectangle go to the box."""

    name = "toy"

    def __init__(self, task) -> None:
        self.state: State | None = None

    def reset(self, scene, random_state: np.random.Generator) -> None:
        self.state = scene.state()

    def observe(self) -> Observation:
        return Observation(self.state)

    def execute(self, grasp) -> Outcome:
        c = self.state.centroids() - np.array([grasp.x, grasp.y])
        along = c @ grasp.closing_axis
        across = c @ grasp.jaw_axis
        hit = (np.abs(along) < 0.03) & (np.abs(across) < ROBOTIQ_2F85.pad_width / 2)
        ids = tuple(i for i, h in zip(self.state.ids, hit) if h)
        self.state = State(tuple(o for o in self.state.objects if o.id not in ids))
        return Outcome(in_box=ids, execution_time_s=1.0)

    def close(self) -> None:
        pass


@pytest.fixture
def toy(monkeypatch):
    monkeypatch.setattr(collect_mod, "make_backend", ToyWorld)


def test_dataset_columns_round_trip(tmp_path):
    tri = np.array([[0.0, 0.0], [0.02, 0.0], [0.0, 0.02]])
    s = [collect_mod.GraspSample(1000, 0, (3, 7), (tri, tri + 0.03), np.array([0.01, 0.0, 0.5]), 1, 2, 0.9, 40),
         collect_mod.GraspSample(1000, 1, (1, 2, 5), (tri, tri + 0.1, tri - 0.1), np.array([0.0, 0.1, -1.0]), 3, 3,
                                 float("nan"), 12)]
    sha = save_columns(tmp_path / "d.npz", to_columns(s))
    back = from_columns(load_columns(tmp_path / "d.npz"))
    assert len(sha) == 64
    assert [b.group for b in back] == [(3, 7), (1, 2, 5)] and [b.label for b in back] == [1, 3]
    np.testing.assert_array_equal(back[1].polygons[2], tri - 0.1)
    assert np.isnan(back[1].gamma) and back[0].n_cands == 40
    assert histogram(np.array([1, 3, 3, 0])) == [1, 1, 0, 2, 0]


def test_dataset_validation_names_the_problem(tmp_path):
    tri = np.array([[0.0, 0.0], [0.02, 0.0], [0.0, 0.02]])
    cols = to_columns([collect_mod.GraspSample(1000, 0, (3, 7), (tri, tri), np.zeros(3), 1, 1, 1.0, 1)])
    cols["label"] = np.array([3], dtype=np.int8)  # 3 of a 2-object group
    np.savez(tmp_path / "bad.npz", **cols)
    with pytest.raises(DatasetError, match=r"bad\.npz: sample 0 has label 3 outside 0\.\.2"):
        load_columns(tmp_path / "bad.npz")
    for bad in (np.nan, 1.5):
        cols["label"] = np.array([bad])
        np.savez(tmp_path / "frac.npz", **cols)
        with pytest.raises(DatasetError, match=r"frac\.npz: column 'label' must hold whole numbers"):
            load_columns(tmp_path / "frac.npz")
    cols["label"] = np.array([1.0])  # a whole number stored as a float is read
    np.savez(tmp_path / "whole.npz", **cols)
    assert load_columns(tmp_path / "whole.npz")["label"][0] == 1
    (tmp_path / "cut.npz").write_bytes((tmp_path / "bad.npz").read_bytes()[:64])
    with pytest.raises(DatasetError, match=r"cut\.npz: unreadable npz"):
        load_columns(tmp_path / "cut.npz")


def test_collect_train_plan_end_to_end(toy, tmp_path, capsys):
    from mogbench.cli.main import main

    data, model_dir = tmp_path / "data" / "toy", tmp_path / "models" / "toy"
    assert main(["collect", "--policy", "filtered", "--samples", "14", "-o", str(data),
                 "--max-per-scene", "6"]) == 0
    captured = capsys.readouterr()  # the result on stdout; progress (a line per scene without a terminal) on stderr
    assert "class histogram" in captured.out and "14/14 samples" in captured.err
    assert "14/14 samples" in (data / "collect.log").read_text()
    doc = json.loads((data / "dataset.json").read_text())
    cols = load_columns(data / DATASET_NPZ)
    assert doc["n_samples"] == 14 and sum(doc["histogram"]["counts"]) == 14
    assert doc["histogram"]["counts"] == histogram(cols["label"])
    assert cols["scene_seed"].min() == 1000 and np.all(np.diff(cols["group_offset"]) >= 2)
    assert np.all(cols["gamma"] > 0)  # filtered: only grasps with gamma * A_T > 0
    # Labels are the toy world's, not a prediction: recompute one.
    s = from_columns(cols)[0]
    c = np.array([p.mean(axis=0) for p in s.polygons]) - s.grasp[:2]
    ax = np.array([np.cos(s.grasp[2]), np.sin(s.grasp[2])])
    assert s.label <= int(np.sum(np.abs(c @ ax) < 0.035))

    assert main(["train", "--data", str(data), "-o", str(model_dir), "--seed", "1"]) == 0
    rep = json.loads((model_dir / "report.json").read_text())
    assert rep["held_out"]["n"] == 3 and rep["dataset"]["sha256"] == doc["sha256"] and rep["train"]["n"] == 11
    # --train-size: the nested subset that `curves` trains at that size, same held-out part
    small = tmp_path / "models" / "toy5"
    assert main(["train", "--data", str(data), "-o", str(small), "--seed", "1", "--train-size", "5"]) == 0
    rep5 = json.loads((small / "report.json").read_text())
    assert rep5["train"]["n"] == 5 and rep5["held_out"]["n"] == 3 and "--train-size 5" in rep5["command"]
    # --early-stopping (not the paper's): recorded in the model's provenance and command
    es = tmp_path / "models" / "toy-es"
    assert main(["train", "--data", str(data), "-o", str(es), "--seed", "1", "--early-stopping"]) == 0
    rep_es = json.loads((es / "report.json").read_text())
    assert "--early-stopping" in rep_es["command"] and "--early-stopping" not in rep["command"]
    meta = json.loads((es / "model.json").read_text())
    assert "early_stopping=True" in json.dumps(meta) and "early_stopping" not in (model_dir / "model.json").read_text()
    from mogbench.learning.training import nested_subset

    tr = np.arange(3, 14)
    assert set(nested_subset(tr, 5, 1)) <= set(nested_subset(tr, 8, 1)) <= set(tr)
    capsys.readouterr()
    for size, message in (("12", "--train-size 12 exceeds the 11 training samples"),
                          ("1", "--train-size must be an integer of at least 2")):
        assert main(["train", "--data", str(data), "-o", str(small), "--train-size", size]) == 2
        assert message in capsys.readouterr().err
    assert json.loads((small / "report.json").read_text()) == rep5  # a refused run leaves the model as it was
    scorer = load_mognet(str(model_dir))
    assert isinstance(scorer, MogNetScorer)
    x, y, n_o = dataset_features(cols, scorer.model.spec)
    np.testing.assert_array_equal(scorer.model.predict(x, n_o) <= n_o, True)

    # Plan: one batched call scores every candidate of a group.
    from mogbench.planning.candidates import gen_grasp_cands
    from mogbench.planning.groups import create_obj_groups
    from mogbench.scene.generate import generate_scene

    state = generate_scene(1000).state()
    group = next(g for g in create_obj_groups(state, ROBOTIQ_2F85) if len(g) >= 2)
    cands = gen_grasp_cands(state, group, ROBOTIQ_2F85)
    ng = scorer.score(state, group, cands)
    assert ng.shape == (len(cands),) and ng.dtype == float and set(ng) <= set(range(len(group) + 1))
    assert np.array_equal(scorer.score(state, tuple(reversed(group)), cands), ng)


def test_collection_resumes_and_is_deterministic(toy, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    collect_mod.collect_dataset("random", 9, a, max_per_scene=4, progress=lambda m: None)
    # b: collect part, then resume to the full size.
    collect_mod.collect_dataset("random", 3, b, max_per_scene=4, progress=lambda m: None)
    msgs: list[str] = []
    collect_mod.collect_dataset("random", 9, b, max_per_scene=4, progress=msgs.append)
    assert msgs[0].startswith("[collect] resuming: 1 scenes with 4 samples")
    assert any("scene 1002" in m for m in msgs) and not any("scene 1000:" in m for m in msgs)
    assert (a / DATASET_NPZ).read_bytes() == (b / DATASET_NPZ).read_bytes()
    cols = load_columns(a / DATASET_NPZ)
    assert np.all(np.isnan(cols["gamma"]))
    with pytest.raises(DatasetError, match="collected with other settings"):
        collect_mod.collect_dataset("random", 9, b, max_per_scene=5, progress=lambda m: None)


def test_missing_model_says_how_to_produce_it(tmp_path):
    with pytest.raises(ModelError) as e:
        load_mognet(str(tmp_path / "nope"))
    assert "python -m mogbench collect --policy filtered" in str(e.value)
    assert "python -m mogbench train --data data/nope -o mogbench/models/nope" in str(e.value)
