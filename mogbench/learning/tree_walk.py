"""The walk of a tree ensemble (``plus_model.TreeEnsemble``), compiled.

Each (candidate, tree) pair descends from the tree's root to a leaf: at a
split, x <= threshold goes left, a missing (NaN) input goes to the side
learned in training. Leaf values are added to their class's raw score in
tree order (the order of the numpy walk this replaced, so the raw scores,
and every plan, are bit for bit what they were; tests/test_learning_plus.py
compares the probabilities with scikit-learn's own predictions).

The walk is level-synchronous and branch-free: every candidate takes one
step of the same tree per pass, and a leaf's two children are the leaf
itself, so after as many passes as the tree is deep every walk stands on its
leaf. The candidates' walks are independent, so the processor overlaps them
instead of waiting on one chain of node loads after another."""

from __future__ import annotations

import numpy as np

from mogbench.jit import kernel


@kernel("float64[:, ::1](float64[:, ::1], int64[::1], int64[::1], int64[::1], float64[::1], int64[::1], "
        "boolean[::1], float64[::1], int64[::1], float64[::1])")
def walk_trees(
    x: np.ndarray,
    roots: np.ndarray,
    depth: np.ndarray,
    feature: np.ndarray,
    threshold: np.ndarray,
    child: np.ndarray,
    missing_right: np.ndarray,
    value: np.ndarray,
    tree_class: np.ndarray,
    baseline: np.ndarray,
) -> np.ndarray:
    """(K, C) raw scores: ``baseline`` plus, per tree t, the value of the
    leaf candidate k reaches, added to column ``tree_class[t]``.

    ``x``: (K, F) float64 inputs; node arrays are absolute indices over all
    trees; the children of node n are ``child[2n]`` (left) and
    ``child[2n + 1]`` (right), a leaf's both itself; ``depth[t]``: the
    deepest leaf's depth in tree t."""
    k, n_c = x.shape[0], len(baseline)
    out = np.empty((k, n_c))
    for i in range(k):
        for c in range(n_c):
            out[i, c] = baseline[c]
    node = np.empty(k, dtype=np.int64)
    for t in range(len(roots)):
        node[:] = roots[t]
        for _ in range(depth[t]):
            for i in range(k):
                n = node[i]
                v = x[i, feature[n]]
                right = (v > threshold[n]) | (np.isnan(v) & missing_right[n])
                node[i] = child[2 * n + right]
        c = tree_class[t]
        for i in range(k):
            out[i, c] += value[node[i]]
    return out
