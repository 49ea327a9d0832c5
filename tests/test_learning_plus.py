"""The extended scorer: its inputs, the tree export (equal to scikit-learn),
the no-pickle model file and its refusals, and its use inside mu-MOG."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mogbench.errors import ModelError
from mogbench.gripper import ROBOTIQ_2F85
from mogbench.learning.extended import GROUPS, ExtendedSpec, extended_features
from mogbench.learning.plus_file import ARRAYS_NPZ, load_plus, save_plus
from mogbench.learning.plus_model import export_hgb, fit_plus

SQ = np.array([[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]])


def test_band_fraction_jaw_position_and_neighbour_clearance_by_hand():
    spec = ExtendedSpec()
    # Two 2 cm squares on the closing axis (theta = 0: u = x, w = y), one offset 1.1 cm across the jaw.
    a, b = SQ + [-0.015, 0.0], SQ + [0.015, 0.011]
    # A neighbour whose near edge is 3 mm beyond the +u jaw's outer face.
    outer = ROBOTIQ_2F85.max_opening / 2 + ROBOTIQ_2F85.finger_thickness
    n = SQ + [outer + 0.003 + 0.01, 0.0]
    x = extended_features([b, a], [n], np.array([[0.0, 0.0, 0.0]]), np.array([0.8]), spec)[0]
    w = spec.widths()
    at = dict(zip(w, np.cumsum([0, *w.values()])[:-1]))
    band = x[at["band"]: at["band"] + 4]
    # a: fully inside |w| <= 11 mm; b spans w in [1, 21] mm: half inside. Slots follow the closing axis: a first.
    np.testing.assert_allclose(band, [1.0, 0.5, 0.5, 0.5], atol=1e-9)
    jp = x[at["jaw_pos"]: at["jaw_pos"] + 8].reshape(4, 2)
    np.testing.assert_allclose(jp[:2], [[0.0, -0.015], [0.011, 0.015]], atol=1e-9)
    nb = x[at["neighbours"]: at["neighbours"] + 3]
    assert nb[0] == pytest.approx(0.003, abs=1e-9) and nb[1] == pytest.approx(spec.cap_m) and nb[2] == 0.0
    # The jaw lands on a neighbour 2 mm inside its slab: negative clearance.
    hit = extended_features([a], [SQ + [outer - 0.002 + 0.01, 0.0]], np.zeros((1, 3)), np.ones(1), spec)[0]
    assert hit[at["neighbours"]] == pytest.approx(-0.002, abs=1e-9) or hit[at["neighbours"]] < 0
    assert x[at["gamma"]] == pytest.approx(0.8)
    # Unknown context: NaN neighbours; the group's order does not matter.
    y = extended_features([a, b], None, np.array([[0.0, 0.0, 0.0]]), np.array([0.8]), spec)[0]
    assert np.isnan(y[at["neighbours"]: at["neighbours"] + 3]).all()
    np.testing.assert_array_equal(np.delete(x, range(at["neighbours"], at["neighbours"] + 3)),
                                  np.delete(y, range(at["neighbours"], at["neighbours"] + 3)))


def _toy_data(n: int = 400, seed: int = 0):
    rng = np.random.default_rng(seed)
    spec = ExtendedSpec(("band", "h0", "gamma"))
    x = rng.normal(size=(n, spec.n_features))
    x[rng.random(x.shape) < 0.05] = np.nan
    n_o = rng.integers(2, 5, n)
    y = np.minimum(np.clip((np.nan_to_num(x[:, 0]) > 0).astype(int) + (np.nan_to_num(x[:, 1]) > 0.5), 0, 4), n_o)
    return spec, x, y, n_o


@pytest.mark.parametrize("n_classes", [2, 3])
def test_exported_trees_equal_sklearn(n_classes):
    from sklearn.ensemble import HistGradientBoostingClassifier

    spec, x, y, _ = _toy_data()
    y = np.minimum(y, n_classes - 1)
    clf = HistGradientBoostingClassifier(max_iter=30, random_state=0).fit(x, y)
    p = export_hgb(clf).proba(x)
    np.testing.assert_allclose(p[:, clf.classes_], clf.predict_proba(x), atol=1e-10)
    assert np.all(p[:, n_classes:] == 0)


@pytest.mark.parametrize("family", ["gbt", "mlp"])
def test_model_file_round_trip(tmp_path, family):
    spec, x, y, n_o = _toy_data(200)
    model, info = fit_plus(x, y, n_o, spec, family, seed=0)
    save_plus(model, tmp_path / "m")
    back = load_plus(tmp_path / "m")
    np.testing.assert_allclose(back.distribution(x, n_o), model.distribution(x, n_o), atol=1e-12)
    d = back.distribution(x, n_o)
    np.testing.assert_allclose(d.sum(axis=1), 1.0)
    assert np.all(d[np.arange(5)[None, :] > n_o[:, None]] == 0)
    assert info["temperature"] > 0 and back.family == family
    # Learnt something: beats the class frequencies on its own training data.
    freq = np.bincount(y, minlength=5) / len(y)
    assert np.mean(np.log(d[np.arange(len(y)), y])) > np.mean(np.log(np.maximum(freq[y], 1e-9)))


def _rehash(directory):
    from mogbench.learning.modelfile import _content_hash

    doc = json.loads((directory / "model.json").read_text())
    data = (directory / ARRAYS_NPZ).read_bytes()
    import hashlib

    doc["arrays"].update(sha256=hashlib.sha256(data).hexdigest(), bytes=len(data))
    doc["content_sha256"] = _content_hash(doc)
    (directory / "model.json").write_text(json.dumps(doc))


def test_bad_model_files_are_refused_with_the_file_named(tmp_path):
    spec, x, y, n_o = _toy_data(200)
    model, _ = fit_plus(x, y, n_o, spec, "gbt", seed=0)
    d = save_plus(model, tmp_path / "m")
    good_json, good_arr = (d / "model.json").read_text(), (d / ARRAYS_NPZ).read_bytes()

    def reset():
        (d / "model.json").write_text(good_json)
        (d / ARRAYS_NPZ).write_bytes(good_arr)

    doc = json.loads(good_json)
    (d / "model.json").write_text(json.dumps({**doc, "temperature": 0.5}))
    with pytest.raises(ModelError, match=r"model\.json: content hash mismatch"):
        load_plus(d)
    reset()
    (d / ARRAYS_NPZ).write_bytes(good_arr[:-10])
    with pytest.raises(ModelError, match=r"arrays\.npz: truncated or replaced"):
        load_plus(d)
    reset()
    (d / ARRAYS_NPZ).write_bytes(good_arr[:-1] + bytes([good_arr[-1] ^ 1]))
    with pytest.raises(ModelError, match=r"arrays\.npz: sha256 mismatch"):
        load_plus(d)
    reset()
    (d / "model.json").write_text(json.dumps({**doc, "schema": "mogbench.mognet-plus/0"}))
    with pytest.raises(ModelError, match="unknown model schema 'mogbench.mognet-plus/0'"):
        load_plus(d)
    reset()
    # A feature spec that does not match its own width, or that the trees read past.
    doc2 = json.loads(good_json)
    doc2["features"]["n_features"] += 1
    (d / "model.json").write_text(json.dumps(doc2))
    _rehash(d)
    with pytest.raises(ModelError, match="feature spec says"):
        load_plus(d)
    reset()
    doc3 = json.loads(good_json)
    doc3["features"]["groups"] = ["gamma"]  # 1 input, but the trees read band[...] and h0
    doc3["features"]["n_features"] = 1
    (d / "model.json").write_text(json.dumps(doc3))
    _rehash(d)
    with pytest.raises(ModelError, match="feature outside the spec's 1 inputs"):
        load_plus(d)
    reset()
    # Object arrays are never unpickled.
    arrs = dict(np.load(d / ARRAYS_NPZ))
    arrs["feature"] = np.array([None] * len(arrs["feature"]), dtype=object)
    np.savez(d / ARRAYS_NPZ, **arrs)
    (d / ARRAYS_NPZ).rename(d / ARRAYS_NPZ)
    _rehash(d)
    with pytest.raises(ModelError, match=r"arrays\.npz"):
        load_plus(d)
    reset()
    # A child pointing back to its parent (a loop) is refused.
    arrs = dict(np.load(d / ARRAYS_NPZ))
    inner = np.flatnonzero(~arrs["is_leaf"])[0]
    arrs["left"][inner] = 0
    np.savez(d / ARRAYS_NPZ, **arrs)
    _rehash(d)
    with pytest.raises(ModelError, match="before its parent"):
        load_plus(d)


def test_plus_scorer_in_mu_mog_gets_gamma(tmp_path):
    from mogbench.learning.plus_scorer import PlusScorer
    from mogbench.learning.scorer import load_mognet
    from mogbench.planning.config import PlannerConfig
    from mogbench.planning.mu_mog import plan_grasp
    from mogbench.scene.generate import generate_scene

    spec = ExtendedSpec(GROUPS)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(120, spec.n_features)) * 0.01
    x[:, -1] = rng.random(120)
    y = (x[:, -1] > 0.5).astype(int) * 2  # the label follows gamma: a model that needs it
    model, _ = fit_plus(x, y, np.full(120, 3), spec, "gbt", seed=0)
    save_plus(model, tmp_path / "plus")
    scorer = load_mognet(str(tmp_path / "plus"))
    assert isinstance(scorer, PlusScorer)
    seen = []
    orig = scorer.score

    def spy(state, group, cands, gamma=None):
        seen.append(gamma)
        return orig(state, group, cands, gamma=gamma)

    scorer.score = spy
    plan = plan_grasp(generate_scene(1000).state(), PlannerConfig(), scorer, np.random.default_rng(1))
    assert plan.grasp is not None and seen and all(g is not None and np.all(g > 0) for g in seen)


def test_shipped_mognet_plus_is_registered_beyond_the_paper_and_plans():
    from mogbench.learning.plus_scorer import PlusScorer
    from mogbench.methods.registry import get_method, method_names, resolve_methods
    from mogbench.scene.generate import generate_scene

    spec = get_method("mognet-plus")
    assert "mognet-plus" not in method_names() and resolve_methods("all") == method_names()
    assert spec.paper_row is None and "beyond the paper" in spec.label
    planner = spec.make_planner()
    assert isinstance(planner.scorer, PlusScorer) and planner.scorer.model.meta["beyond_the_paper"]
    plan = planner.plan(generate_scene(1001).state(), np.random.default_rng(0))
    assert plan.grasp is not None and plan.scorer == "mognet-plus"


def test_mognet_plus_groups_is_registered_beyond_the_paper_and_compares_groups():
    from mogbench.methods.registry import get_method, method_names, resolve_methods
    from mogbench.planning.mu_mog import plan_grasp
    from mogbench.scene.generate import generate_scene

    spec = get_method("mognet-plus-groups")
    assert "mognet-plus-groups" not in method_names() and resolve_methods("all") == method_names()
    assert spec.paper_row is None and "beyond the paper" in spec.label
    planner = spec.make_planner()
    plain = get_method("mognet-plus").make_planner()
    assert planner.config.compare_groups == 1 and plain.config.compare_groups == 0
    assert planner.scorer.model.meta == plain.scorer.model.meta  # the same shipped model
    state = generate_scene(1001).state()
    plan = planner.plan(state, np.random.default_rng(0))
    # Its choice is the best gamma * E[N_g] over the groups it planned, one robust group per size.
    robust = [g for g in plan.tried if g.best is not None]
    assert sorted(len(g.group) for g in robust) == sorted({len(g.group) for g in robust})
    assert plan.gamma * plan.score == pytest.approx(max(g.gamma[g.best] * g.score[g.best] for g in robust))
    # Alg. 1 on the same state and draws takes the first robust group, the largest.
    first = plan_grasp(state, plain.config, plain.scorer, np.random.default_rng(0))
    assert len(first.group) == max(len(g.group) for g in robust)
