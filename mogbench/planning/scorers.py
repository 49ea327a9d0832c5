"""Scorers: the N_g^k term of mu-MOG's argmax gamma * N_g (Alg. 2).

A scorer rates all candidates of one group in a single batched call, so a
learned model (MOG-Net, ``mogbench.learning``) costs one forward pass per
plan. ``IntersectionAreaScorer`` is the heuristic of Sec. VI-A (total
intersection area A_T), used before a model exists and for data collection.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from mogbench.gripper import GripperSpec
from mogbench.planning.necessary_conds import intersection_areas
from mogbench.state import State


@runtime_checkable
class Scorer(Protocol):
    name: str

    def score(self, state: State, group: tuple[int, ...], cands: np.ndarray) -> np.ndarray:
        """(K,) non-negative scores of the (K, 3) candidates for ``group``."""
        ...


class IntersectionAreaScorer:
    """A_T = sum_i A_i(0) [m^2], the paper's data-collection heuristic."""

    name = "intersection-area"

    def __init__(self, gripper: GripperSpec) -> None:
        self.gripper = gripper

    def score(self, state: State, group: tuple[int, ...], cands: np.ndarray) -> np.ndarray:
        return intersection_areas(state, group, cands, self.gripper).sum(axis=1)


def scorer_by_name(name: str, gripper: GripperSpec) -> Scorer:
    """``"area"`` for the A_T heuristic, otherwise a MOG-Net model name
    (``mognet``, ``randnet``) or model directory (``mogbench.learning``)."""
    if name == "area":
        return IntersectionAreaScorer(gripper)
    from mogbench.learning import load_mognet

    return load_mognet(name)
