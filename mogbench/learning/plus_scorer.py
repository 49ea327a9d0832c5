"""The extended model as a mu-MOG scorer: the expected N_g of every
candidate, E[N_g] = sum_c c P(N_g = c | extended inputs), in one batched call.

It reads the whole observed table (the group's neighbours are inputs) and
takes gamma from mu-MOG (``uses_gamma``), so mu-MOG's argmax is
argmax gamma * E[N_g]."""

from __future__ import annotations

import numpy as np

from mogbench.learning.extended import extended_features
from mogbench.learning.plus_model import N_CLASSES, PlusModel
from mogbench.state import State


class PlusScorer:
    uses_gamma = True
    max_score_per_object = 1.0
    """E[N_g] never exceeds the group's size (``mu_mog.score_candidates``)."""

    def __init__(self, model: PlusModel, name: str = "mognet-plus") -> None:
        self.model = model
        self.name = name

    def distribution(self, state: State, group: tuple[int, ...], cands: np.ndarray,
                     gamma: np.ndarray | None = None) -> np.ndarray:
        cands = np.asarray(cands, dtype=float).reshape(-1, 3)
        members = set(group)
        context = [o.vertices for o in state.objects if o.id not in members]
        g = np.full(len(cands), np.nan) if gamma is None else np.asarray(gamma, float)
        x = extended_features([state.by_id(i).vertices for i in group], context, cands, g, self.model.spec)
        return self.model.distribution(x, len(group))

    def score(self, state: State, group: tuple[int, ...], cands: np.ndarray,
              gamma: np.ndarray | None = None) -> np.ndarray:
        """(K,) expected number of the group's objects each candidate picks."""
        if len(cands) == 0:
            return np.zeros(0)
        return self.distribution(state, group, cands, gamma) @ np.arange(N_CLASSES, dtype=float)
