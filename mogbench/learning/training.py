"""Training MOG-Net (paper Sec. VI-B and VII-C) and measuring its accuracy.

Each class gets scikit-learn's ``MLPClassifier`` with
``hidden_layer_sizes=(500, 300, 150, 50)`` and otherwise default parameters,
except ``random_state``, which is derived from the training seed so that a
model is reproducible. The data for class c labels the samples with
N_g == c true and all others false, as the paper says.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from mogbench.learning.features import N_G_MAX, FeatureSpec
from mogbench.learning.model import BinaryMlp, MogNet

HIDDEN_LAYER_SIZES = (500, 300, 150, 50)
CLASSES = tuple(range(N_G_MAX + 1))


def split_indices(n: int, test_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded shuffle split: (train, test) sorted index arrays."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5F117]))
    perm = rng.permutation(n)
    n_test = int(round(test_fraction * n))
    return np.sort(perm[n_test:]), np.sort(perm[:n_test])


def fit_mognet(
    x: np.ndarray,
    y: np.ndarray,
    spec: FeatureSpec,
    seed: int,
    hidden_layer_sizes: tuple[int, ...] = HIDDEN_LAYER_SIZES,
    classes: tuple[int, ...] = CLASSES,
    max_iter: int = 200,
) -> tuple[MogNet, dict]:
    """Train one binary MLP per class. Returns the model and a training log
    (iterations, convergence, seconds per class)."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPClassifier

    seeds = np.random.SeedSequence([seed, 0x3A9]).generate_state(len(classes))
    nets: list[BinaryMlp] = []
    log: list[dict] = []
    for cls, s in zip(classes, seeds):
        t0 = time.perf_counter()
        target = np.asarray(y) == cls
        if target.all() or not target.any():
            nets.append(BinaryMlp(cls, constant=float(target.all())))
            log.append({"class": cls, "kind": "constant", "positives": int(target.sum())})
            continue
        clf = MLPClassifier(hidden_layer_sizes=hidden_layer_sizes, random_state=int(s), max_iter=max_iter)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            clf.fit(x, target)
        converged = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
        pos = list(clf.classes_).index(True)
        assert pos == 1, "sklearn orders boolean classes [False, True]"
        nets.append(
            BinaryMlp(
                cls,
                tuple(np.array(w, dtype=np.float64) for w in clf.coefs_),
                tuple(np.array(b, dtype=np.float64) for b in clf.intercepts_),
            )
        )
        log.append({"class": cls, "kind": "mlp", "positives": int(target.sum()), "n_iter": int(clf.n_iter_),
                    "converged": converged, "final_loss": round(float(clf.loss_), 6),
                    "seconds": round(time.perf_counter() - t0, 2)})
    return MogNet(spec, tuple(nets)), {"classes": log}


@dataclass(frozen=True)
class Accuracy:
    n: int
    overall: float
    per_class: dict[int, float | None]
    """Recall of each true class (None when the class has no sample)."""
    counts: dict[int, int]
    confusion: list[list[int]]
    """confusion[true][predicted]."""

    def to_json(self) -> dict:
        return {"n": self.n, "overall": round(self.overall, 4),
                "per_class": {str(k): None if v is None else round(v, 4) for k, v in self.per_class.items()},
                "counts": {str(k): v for k, v in self.counts.items()}, "confusion": self.confusion}


def accuracy(model: MogNet, x: np.ndarray, y: np.ndarray, n_o: np.ndarray) -> Accuracy:
    pred = model.predict(x, n_o) if len(x) else np.zeros(0, int)
    y = np.asarray(y)
    classes = model.classes
    conf = [[int(np.sum((y == t) & (pred == p))) for p in classes] for t in classes]
    per = {c: (float(np.mean(pred[y == c] == c)) if np.any(y == c) else None) for c in classes}
    return Accuracy(int(len(y)), float(np.mean(pred == y)) if len(y) else float("nan"), per,
                    {c: int(np.sum(y == c)) for c in classes}, conf)
