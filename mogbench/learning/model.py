"""MOG-Net (paper Sec. VI-B): one binary classifier per class N_g in
{0, ..., N_g^max}; for a group of n_o objects the classes 0..n_o are queried
and the most probable one is the prediction.

Each classifier is the forward pass of a scikit-learn ``MLPClassifier``
(ReLU hidden layers, logistic output), re-implemented in numpy so that a
shipped model needs neither pickle nor scikit-learn to run. ``fit_mognet``
(in ``mogbench.learning.training``) produces these objects; the tests check
that ``BinaryMlp.proba`` equals sklearn's ``predict_proba``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mogbench.learning.features import FeatureSpec


def _expit(z: np.ndarray) -> np.ndarray:
    # Two branches so that large |z| neither overflows nor loses precision.
    out = np.empty_like(z)
    pos = z >= 0
    out[pos] = 1.0 / (1.0 + np.exp(-z[pos]))
    ez = np.exp(z[~pos])
    out[~pos] = ez / (1.0 + ez)
    return out


@dataclass(frozen=True)
class BinaryMlp:
    """P(N_g == cls | x) for one class."""

    cls: int
    weights: tuple[np.ndarray, ...] = ()
    biases: tuple[np.ndarray, ...] = ()
    constant: float | None = None
    """Set instead of weights when the training data held only one label for
    this class (e.g. no sample picked 4 objects): the probability it saw."""

    @property
    def layer_sizes(self) -> list[tuple[int, int]]:
        return [tuple(w.shape) for w in self.weights]  # type: ignore[misc]

    def proba(self, x: np.ndarray) -> np.ndarray:
        if self.constant is not None:
            return np.full(len(x), float(self.constant))
        h = x
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            h = np.maximum(h @ w + b, 0.0)
        z = h @ self.weights[-1] + self.biases[-1]
        return _expit(z[:, 0])


@dataclass(frozen=True)
class MogNet:
    spec: FeatureSpec
    nets: tuple[BinaryMlp, ...]
    meta: dict = field(default_factory=dict, compare=False)
    """Provenance (training data hash, command line, library versions ...)."""

    @property
    def classes(self) -> tuple[int, ...]:
        return tuple(n.cls for n in self.nets)

    def class_proba(self, x: np.ndarray) -> np.ndarray:
        """(K, n_classes): each classifier's probability for its class."""
        x = np.asarray(x, dtype=float)
        return np.stack([n.proba(x) for n in self.nets], axis=1)

    def predict(self, x: np.ndarray, n_o: int | np.ndarray) -> np.ndarray:
        """(K,) predicted N_g: the most probable of the classes 0..n_o."""
        x = np.asarray(x, dtype=float)
        n_o = np.broadcast_to(np.asarray(n_o), (len(x),))
        # Classes above every group size are never queried: skipping their
        # nets saves a third of the cost of a plan for a 2-object group.
        top = int(n_o.max()) if len(x) else 0
        nets = [n for n in self.nets if n.cls <= top] or list(self.nets[:1])
        classes = np.array([n.cls for n in nets])
        p = np.stack([n.proba(x) for n in nets], axis=1)
        p = np.where(classes[None, :] <= n_o[:, None], p, -np.inf)
        return classes[np.argmax(p, axis=1)]
