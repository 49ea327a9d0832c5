"""collect -> train -> plan on the simulated cell, a handful of samples; and
the shipped models and test sample dataset."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mogbench.learning.collect import ChunkTask, collect_chunk, collect_dataset
from mogbench.learning.dataset import DATASET_NPZ, dataset_features, from_columns, load_columns
from mogbench.learning.scorer import load_mognet
from mogbench.learning.training import accuracy, train_from_dataset
from mogbench.paths import MODELS_DIR, REPO_ROOT

SAMPLE = REPO_ROOT / "tests" / "data" / "mognet_sample"


@pytest.mark.slow
def test_mujoco_collect_train_plan(tmp_path):
    from mogbench.planning.config import PlannerConfig
    from mogbench.planning.mu_mog import plan_grasp
    from mogbench.scene.generate import generate_scene

    doc = collect_dataset("filtered", 4, tmp_path / "d", max_per_scene=4, progress=lambda m: None)
    cols = load_columns(tmp_path / "d" / DATASET_NPZ)
    assert doc["n_samples"] == 4 and cols["scene_seed"].tolist() == [1000] * 4
    assert np.all(cols["gamma"] > 0) and np.all(np.diff(cols["group_offset"]) >= 2)
    assert np.all(cols["label"] <= cols["n_in_box"])
    # A chunk is a pure function of its task: the same seed gives the same samples.
    again = collect_chunk(ChunkTask("filtered", 1000, max_per_scene=2))["columns"]
    np.testing.assert_array_equal(again["grasp"], cols["grasp"][:2])
    np.testing.assert_array_equal(again["label"], cols["label"][:2])

    rep = train_from_dataset(tmp_path / "d", tmp_path / "m", seed=0)
    assert rep["held_out"]["n"] == 1
    scorer = load_mognet(str(tmp_path / "m"))
    state = generate_scene(3).state()
    plan = plan_grasp(state, PlannerConfig(), scorer, np.random.default_rng(0))
    assert plan.scorer == scorer.name
    for gp in plan.tried:
        scored = gp.score[gp.gamma > 0]  # the rest are not scored (gamma * N_g = 0)
        assert set(np.unique(scored)) <= set(range(len(gp.group) + 1))


@pytest.mark.parametrize("name", ["mognet", "randnet"])
def test_shipped_models_load_and_match_their_records(name):
    scorer = load_mognet(name)
    report = json.loads((MODELS_DIR / name / "report.json").read_text())
    meta = scorer.model.meta["training"]
    assert meta["dataset"]["sha256"] == report["dataset"]["sha256"]
    assert sum(report["dataset"]["histogram"]) == report["dataset"]["n_samples"]
    assert scorer.model.classes == (0, 1, 2, 3, 4) and scorer.model.spec.n_features == 65
    assert meta["hidden_layer_sizes"] == [500, 300, 150, 50]


def test_sample_dataset_is_valid_and_shipped_model_beats_chance_on_it():
    cols = load_columns(SAMPLE / DATASET_NPZ)
    samples = from_columns(cols)
    assert len(samples) >= 30 and all(len(s.group) >= 2 for s in samples)
    scorer = load_mognet("mognet")
    x, y, n_o = dataset_features(cols, scorer.model.spec)
    acc = accuracy(scorer.model, x, y, n_o)
    majority = np.bincount(y).max() / len(y)
    # The sample comes from the model's own training data (mostly), so it
    # must fit it better than always answering the most common class.
    assert acc.overall > majority
