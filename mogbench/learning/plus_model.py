"""Model families for the extended scorer (``learning.extended``), each a
P(N_g = c | x) over c = 0..N_g^max evaluated in numpy from plain arrays:

``mlp``  the paper's family on the extended input: five one-vs-rest
         MLPs (500, 300, 150, 50) (``training.fit_mognet``), inputs
         standardised (folded into the first layer's weights) and NaN
         inputs replaced by the training mean; the outputs renormalised
         over 0..n_o (``calibration.count_distribution``).
``gbt``  gradient-boosted trees: scikit-learn's
         HistGradientBoostingClassifier (softmax over the classes seen in
         training), exported as node arrays (``TreeEnsemble``) and
         evaluated here; NaN inputs follow each split's learned side.

Both are calibrated by a temperature T on the log-probabilities, fitted by
maximum likelihood on a validation part of the training data that the model
was not fitted on: q_c ~ p_c^(1/T), renormalised over 0..n_o.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from mogbench.learning.calibration import count_distribution
from mogbench.learning.extended import ExtendedSpec
from mogbench.learning.model import MogNet
from mogbench.learning.tree_walk import walk_trees

FAMILIES = ("mlp", "gbt")
N_CLASSES = 5
_EPS = 1e-9


@dataclass(frozen=True)
class TreeEnsemble:
    """Additive trees: raw[c] = baseline[c] + sum of leaf values of the trees of class c.

    Node arrays are concatenated over trees; tree t's nodes are
    ``offset[t]:offset[t+1]`` and its root is its first node; ``left`` and
    ``right`` are indices within the tree."""

    feature: np.ndarray  # (N,) int64
    threshold: np.ndarray  # (N,) float64; x <= threshold goes left
    missing_left: np.ndarray  # (N,) bool
    left: np.ndarray  # (N,) int64
    right: np.ndarray  # (N,) int64
    is_leaf: np.ndarray  # (N,) bool
    value: np.ndarray  # (N,) float64
    offset: np.ndarray  # (T+1,) int64
    tree_class: np.ndarray  # (T,) int64, column of ``classes``
    baseline: np.ndarray  # (C_seen,) float64
    classes: np.ndarray  # (C_seen,) int64, the N_g of each raw column

    def raw(self, x: np.ndarray) -> np.ndarray:
        """(K, C_seen) raw scores, every (candidate, tree) walk compiled
        (``tree_walk``)."""
        return walk_trees(np.ascontiguousarray(x, dtype=np.float64), *self._walk)

    @cached_property
    def _walk(self) -> tuple[np.ndarray, ...]:
        """The node arrays as ``tree_walk.walk_trees`` reads them: each tree's
        root and depth, and the two children of node n at 2n (left) and
        2n + 1 (right) as absolute node indices, a leaf's both itself; the
        side a missing input takes as "goes right"."""
        roots = self.offset[:-1].astype(np.int64)
        root = np.repeat(roots, np.diff(self.offset))
        nodes = np.arange(len(self.feature))
        leaf = self.is_leaf.astype(bool)
        child = np.stack([np.where(leaf, nodes, root + self.left), np.where(leaf, nodes, root + self.right)], axis=1)
        level = np.zeros(len(nodes), dtype=np.int64)  # parents precede children within a tree
        for n in np.flatnonzero(~leaf):
            level[child[n]] = level[n] + 1
        depth = np.maximum.reduceat(level, roots) if len(roots) else np.zeros(0, np.int64)
        feature = np.where(leaf, 0, self.feature).astype(np.int64)  # a leaf reads any input, then stays
        return (roots, depth.astype(np.int64), feature, self.threshold.astype(np.float64), child.ravel().astype(np.int64),
                ~self.missing_left.astype(bool), self.value.astype(np.float64), self.tree_class.astype(np.int64),
                self.baseline.astype(np.float64))

    def proba(self, x: np.ndarray) -> np.ndarray:
        """(K, N_CLASSES) softmax over the classes seen, 0 for the others."""
        r = self.raw(x)
        if len(self.classes) == 1:
            p_seen = np.ones_like(r)
        elif len(self.classes) == 2 and r.shape[1] == 1:  # binary: one logit
            p1 = 1.0 / (1.0 + np.exp(-r[:, 0]))
            p_seen = np.stack([1 - p1, p1], axis=1)
        else:
            e = np.exp(r - r.max(axis=1, keepdims=True))
            p_seen = e / e.sum(axis=1, keepdims=True)
        p = np.zeros((len(x), N_CLASSES))
        p[:, self.classes] = p_seen
        return p


@dataclass(frozen=True)
class PlusModel:
    spec: ExtendedSpec
    family: str
    temperature: float = 1.0
    mlp: MogNet | None = None
    trees: TreeEnsemble | None = None
    impute: np.ndarray | None = None
    """(n_features,) values replacing NaN inputs (the MLP only)."""
    meta: dict = field(default_factory=dict, compare=False)

    def raw_proba(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self.family == "mlp":
            assert self.mlp is not None and self.impute is not None
            return self.mlp.class_proba(np.where(np.isnan(x), self.impute[None, :], x))
        assert self.trees is not None
        return self.trees.proba(x)

    def distribution(self, x: np.ndarray, n_o: int | np.ndarray) -> np.ndarray:
        """(K, N_CLASSES) calibrated P(N_g = c), 0 above each group's size."""
        return tempered(self.raw_proba(x), n_o, self.temperature)

    def expected_count(self, x: np.ndarray, n_o: int | np.ndarray) -> np.ndarray:
        return self.distribution(x, n_o) @ np.arange(N_CLASSES, dtype=float)


def tempered(p: np.ndarray, n_o: int | np.ndarray, t: float) -> np.ndarray:
    q = count_distribution(p, n_o)
    if t == 1.0:
        return q
    z = np.where(q > 0, np.log(np.maximum(q, 1e-300)) / t, -np.inf)
    z = z - z.max(axis=1, keepdims=True)
    e = np.where(q > 0, np.exp(z), 0.0)
    return e / e.sum(axis=1, keepdims=True)


def log_loss(dist: np.ndarray, y: np.ndarray) -> float:
    """Mean -ln P(true label), probabilities floored at 1e-9."""
    return float(-np.mean(np.log(np.maximum(dist[np.arange(len(y)), y], _EPS)))) if len(y) else float("nan")


def fit_temperature(p: np.ndarray, y: np.ndarray, n_o: np.ndarray) -> float:
    """Maximum-likelihood T on held-aside samples, searched on a log grid (robust, no optimiser state)."""
    grid = np.exp(np.linspace(np.log(0.25), np.log(8.0), 61))
    losses = [log_loss(tempered(p, n_o, t), y) for t in grid]
    return float(grid[int(np.argmin(losses))])


def _standardised_mognet(x: np.ndarray, y: np.ndarray, spec: ExtendedSpec, seed: int) -> tuple[MogNet, np.ndarray, dict]:
    from mogbench.learning.training import fit_mognet

    impute = np.nanmean(np.where(np.isfinite(x), x, np.nan), axis=0)
    impute = np.where(np.isfinite(impute), impute, 0.0)
    xi = np.where(np.isnan(x), impute[None, :], x)
    mean, std = xi.mean(axis=0), xi.std(axis=0)
    std = np.where(std > 1e-12, std, 1.0)
    net, log = fit_mognet((xi - mean) / std, y, spec.base, seed)
    # Fold (x - mean) / std into each first layer: W' = W / std, b' = b - (mean / std) @ W.
    from dataclasses import replace

    nets = tuple(n if n.constant is not None else replace(
        n, weights=(n.weights[0] / std[:, None], *n.weights[1:]),
        biases=(n.biases[0] - (mean / std) @ n.weights[0], *n.biases[1:])) for n in net.nets)
    return MogNet(spec.base, nets), impute, log


def export_hgb(clf) -> TreeEnsemble:  # noqa: ANN001
    """The fitted HistGradientBoostingClassifier's trees as plain arrays."""
    parts = {k: [] for k in ("feature", "threshold", "missing_left", "left", "right", "is_leaf", "value")}
    offset, tree_class = [0], []
    for it in clf._predictors:
        for c, pred in enumerate(it):
            nodes = pred.nodes
            if np.any(nodes["is_categorical"]):
                raise ValueError("categorical splits are not exported")
            parts["feature"].append(nodes["feature_idx"].astype(np.int64))
            parts["threshold"].append(nodes["num_threshold"].astype(np.float64))
            parts["missing_left"].append(nodes["missing_go_to_left"].astype(bool))
            parts["left"].append(nodes["left"].astype(np.int64))
            parts["right"].append(nodes["right"].astype(np.int64))
            parts["is_leaf"].append(nodes["is_leaf"].astype(bool))
            parts["value"].append(nodes["value"].astype(np.float64))
            offset.append(offset[-1] + len(nodes))
            tree_class.append(c)
    arrays = {k: np.concatenate(v) for k, v in parts.items()}
    return TreeEnsemble(**arrays, offset=np.array(offset, np.int64), tree_class=np.array(tree_class, np.int64),
                        baseline=np.asarray(clf._baseline_prediction, float).reshape(-1),
                        classes=np.asarray(clf.classes_, np.int64))


def fit_plus(x: np.ndarray, y: np.ndarray, n_o: np.ndarray, spec: ExtendedSpec, family: str, seed: int,
             calibrate: bool = True) -> tuple[PlusModel, dict]:
    """Fit ``family`` on 80% of (x, y) and its temperature on the other 20%
    (seeded split), or on all of it without calibration."""
    from mogbench.errors import ConfigError
    from mogbench.learning.training import split_indices

    if family not in FAMILIES:
        raise ConfigError(f"unknown model family {family!r}; choose one of {', '.join(FAMILIES)}")
    if x.shape[1] != spec.n_features:
        raise ConfigError(f"inputs have {x.shape[1]} columns, the feature spec {spec.n_features}")
    empty = np.flatnonzero(np.isnan(x).all(axis=0))
    if len(empty):
        names = sorted({spec.names()[i].split("[")[0] for i in empty})
        raise ConfigError(f"inputs {names} are missing (NaN) in every training sample (a dataset collected "
                          f"without context columns has no neighbours): leave them out with --drop {names[0]}")
    fit, val = split_indices(len(y), 0.2, seed + 1) if calibrate and len(y) >= 10 else (np.arange(len(y)), None)
    if family == "mlp":
        net, impute, log = _standardised_mognet(x[fit], y[fit], spec, seed)
        model = PlusModel(spec, "mlp", mlp=net, impute=impute)
    else:
        from sklearn.ensemble import HistGradientBoostingClassifier

        clf = HistGradientBoostingClassifier(max_iter=200, learning_rate=0.05, max_leaf_nodes=15,
                                             l2_regularization=1.0, min_samples_leaf=20, early_stopping=False,
                                             random_state=int(seed))
        clf.fit(x[fit], y[fit])
        model = PlusModel(spec, "gbt", trees=export_hgb(clf))
        log = {"n_iter": int(clf.n_iter_), "params": "max_iter=200 learning_rate=0.05 max_leaf_nodes=15 "
               "l2_regularization=1 min_samples_leaf=20"}
    t = 1.0
    if val is not None and len(val):
        t = fit_temperature(model.raw_proba(x[val]), y[val], n_o[val])
    from dataclasses import replace

    return replace(model, temperature=t), {"family": family, "n_fit": int(len(fit)),
                                           "n_calibration": 0 if val is None else int(len(val)),
                                           "temperature": round(t, 4), **log}
