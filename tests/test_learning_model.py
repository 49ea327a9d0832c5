import json
import warnings

import numpy as np
import pytest

from mogbench.errors import ModelError
from mogbench.learning.features import FeatureSpec
from mogbench.learning.model import BinaryMlp, MogNet
from mogbench.learning.modelfile import MODEL_JSON, WEIGHTS_NPZ, load_model, save_model
from mogbench.learning.training import accuracy, fit_mognet, split_indices

SPEC = FeatureSpec()
SMALL = (16, 8)


def synthetic(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features whose label is a simple function of two inputs."""
    rng = np.random.default_rng(seed)
    x = rng.normal(0, 1.0, (n, SPEC.n_features))
    n_o = rng.integers(2, 5, n)
    y = np.minimum(np.digitize(x[:, 0] + x[:, 1], [-1.0, 0.0, 1.0, 2.0]), n_o)
    return x, y, n_o


@pytest.fixture(scope="module")
def trained() -> tuple[MogNet, np.ndarray, np.ndarray, np.ndarray]:
    x, y, n_o = synthetic(300, 1)
    model, log = fit_mognet(x, y, SPEC, seed=3, hidden_layer_sizes=SMALL, max_iter=300)
    return model, x, y, n_o


def test_numpy_forward_pass_equals_sklearn_predict_proba():
    from sklearn.neural_network import MLPClassifier

    x, y, _ = synthetic(200, 2)
    clf = MLPClassifier(hidden_layer_sizes=(20, 10, 5), random_state=0, max_iter=50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        clf.fit(x, y == 1)
    net = BinaryMlp(1, tuple(clf.coefs_), tuple(clf.intercepts_))
    xt = synthetic(100, 9)[0] * 100  # large inputs exercise both expit branches
    np.testing.assert_allclose(net.proba(xt), clf.predict_proba(xt)[:, 1], rtol=1e-12, atol=1e-14)


def test_fit_is_seeded_and_learns(trained):
    model, x, y, n_o = trained
    again, _ = fit_mognet(x, y, SPEC, seed=3, hidden_layer_sizes=SMALL, max_iter=300)
    np.testing.assert_array_equal(model.class_proba(x), again.class_proba(x))
    assert accuracy(model, x, y, n_o).overall > 0.8


def test_early_stopping_stops_on_held_out_samples_and_is_seeded():
    # labels that are pure noise: without stopping the nets fit them for all
    # max_iter epochs; stopped early, each ends within 10 epochs of the best
    # validation score, so every net trains for fewer epochs
    rng = np.random.default_rng(5)
    x, y = rng.normal(0, 1.0, (300, SPEC.n_features)), rng.integers(0, 4, 300)
    full, log_full = fit_mognet(x, y, SPEC, seed=3, hidden_layer_sizes=SMALL, max_iter=100)
    es, log_es = fit_mognet(x, y, SPEC, seed=3, hidden_layer_sizes=SMALL, max_iter=100, early_stopping=True)
    again, _ = fit_mognet(x, y, SPEC, seed=3, hidden_layer_sizes=SMALL, max_iter=100, early_stopping=True)
    iters = [(a["n_iter"], b["n_iter"]) for a, b in zip(log_full["classes"], log_es["classes"]) if a["kind"] == "mlp"]
    assert iters and all(b < a for a, b in iters)
    assert not np.array_equal(full.class_proba(x), es.class_proba(x))
    np.testing.assert_array_equal(es.class_proba(x), again.class_proba(x))


def test_early_stopping_refuses_a_class_too_rare_to_hold_out():
    from mogbench.errors import DatasetError

    x = np.random.default_rng(0).normal(0, 1.0, (30, SPEC.n_features))
    y = np.array([0] * 14 + [1] * 15 + [2])  # one sample with N_g = 2: nothing of it to hold out
    with pytest.raises(DatasetError, match=r"early stopping .* 30 training samples for N_g = 2 \(1 of them"):
        fit_mognet(x, y, SPEC, seed=0, hidden_layer_sizes=(4,), early_stopping=True)
    fit_mognet(x, y, SPEC, seed=0, hidden_layer_sizes=(4,), max_iter=5)  # the paper's training takes it


def test_predict_only_queries_classes_up_to_group_size():
    nets = tuple(BinaryMlp(c, constant=p) for c, p in enumerate([0.1, 0.2, 0.3, 0.4, 0.9]))
    model = MogNet(SPEC, nets)
    x = np.zeros((3, SPEC.n_features))
    np.testing.assert_array_equal(model.predict(x, np.array([1, 3, 4])), [1, 3, 4])
    np.testing.assert_array_equal(model.predict(x, 2), [2, 2, 2])


def test_constant_class_when_label_never_seen():
    x, y, _ = synthetic(60, 4)
    y = np.minimum(y, 2)
    model, log = fit_mognet(x, y, SPEC, seed=0, hidden_layer_sizes=(4,), max_iter=5)
    assert [n.constant for n in model.nets[3:]] == [0.0, 0.0]
    assert log["classes"][4]["kind"] == "constant"


def test_round_trip(tmp_path, trained):
    model, x, _, n_o = trained
    model = MogNet(model.spec, model.nets + (), {"training": {"seed": 3}})
    save_model(model, tmp_path / "m")
    back = load_model(tmp_path / "m")
    assert back.spec == model.spec and back.classes == model.classes
    assert back.meta["training"] == {"seed": 3}
    np.testing.assert_array_equal(back.class_proba(x), model.class_proba(x))
    np.testing.assert_array_equal(back.predict(x, n_o), model.predict(x, n_o))


@pytest.fixture
def saved(tmp_path, trained):
    return save_model(trained[0], tmp_path / "m")


def test_refuses_tampered_weights(saved):
    w = saved / WEIGHTS_NPZ
    data = bytearray(w.read_bytes())
    data[len(data) // 2] ^= 0xFF
    w.write_bytes(bytes(data))
    with pytest.raises(ModelError, match=r"weights\.npz: sha256 mismatch"):
        load_model(saved)


def test_refuses_truncated_weights(saved):
    w = saved / WEIGHTS_NPZ
    w.write_bytes(w.read_bytes()[:100])
    with pytest.raises(ModelError, match=r"weights\.npz: truncated"):
        load_model(saved)


def test_refuses_edited_metadata(saved):
    doc = json.loads((saved / MODEL_JSON).read_text())
    doc["features"]["frame"] = "world"
    doc["features"]["version"] = FeatureSpec(frame="world").version
    (saved / MODEL_JSON).write_text(json.dumps(doc))
    with pytest.raises(ModelError, match=r"model\.json: content hash mismatch"):
        load_model(saved)


def test_refuses_truncated_metadata(saved):
    p = saved / MODEL_JSON
    p.write_text(p.read_text()[:50])
    with pytest.raises(ModelError, match=r"model\.json: not valid JSON"):
        load_model(saved)


def test_refuses_consistent_but_mismatched_shapes(saved):
    # An attacker who also recomputes the hashes still cannot feed weights of
    # the wrong shape: the structural checks name the layer.
    import hashlib
    import io

    from mogbench.learning.modelfile import _content_hash

    with np.load(saved / WEIGHTS_NPZ) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["c2_W0"] = arrays["c2_W0"][:-1]
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    (saved / WEIGHTS_NPZ).write_bytes(buf.getvalue())
    doc = json.loads((saved / MODEL_JSON).read_text())
    doc["weights"].update(sha256=hashlib.sha256(buf.getvalue()).hexdigest(), bytes=len(buf.getvalue()))
    doc["content_sha256"] = _content_hash(doc)
    (saved / MODEL_JSON).write_text(json.dumps(doc))
    with pytest.raises(ModelError, match=r"class 2: layer 0 has shapes"):
        load_model(saved)


def test_missing_model_file(tmp_path):
    with pytest.raises(ModelError, match="model file not found"):
        load_model(tmp_path / "nothing")


def test_weights_never_unpickled(saved):
    import io

    with np.load(saved / WEIGHTS_NPZ) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["c0_W0"] = np.array([object()], dtype=object)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    import hashlib

    from mogbench.learning.modelfile import _content_hash

    (saved / WEIGHTS_NPZ).write_bytes(buf.getvalue())
    doc = json.loads((saved / MODEL_JSON).read_text())
    doc["weights"].update(sha256=hashlib.sha256(buf.getvalue()).hexdigest(), bytes=len(buf.getvalue()))
    doc["content_sha256"] = _content_hash(doc)
    (saved / MODEL_JSON).write_text(json.dumps(doc))
    with pytest.raises(ModelError, match="unreadable npz"):
        load_model(saved)


def test_split_is_seeded_and_disjoint():
    a_tr, a_te = split_indices(100, 0.2, 7)
    b_tr, b_te = split_indices(100, 0.2, 7)
    assert len(a_te) == 20 and not set(a_tr) & set(a_te) and len(a_tr) + len(a_te) == 100
    np.testing.assert_array_equal(a_te, b_te)
    assert not np.array_equal(split_indices(100, 0.2, 8)[1], a_te)
