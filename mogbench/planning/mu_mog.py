"""mu-MOG (Alg. 2) and the group walk of the decluttering loop (Alg. 1)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from mogbench.errors import PlanningError
from mogbench.grasp import Grasp
from mogbench.planning.candidates import gen_grasp_cands
from mogbench.planning.config import PlannerConfig
from mogbench.planning.groups import create_obj_groups, rank_obj_groups
from mogbench.planning.necessary_conds import group_h_star, necessary_conds_proba
from mogbench.planning.scorers import Scorer
from mogbench.state import State


@dataclass(frozen=True)
class GroupPlan:
    """Everything mu-MOG computed for one group."""

    group: tuple[int, ...]
    cands: np.ndarray
    """(K, 3) candidates [x, y, theta]."""
    gamma: np.ndarray
    """(K,) probability of satisfying the necessary conditions; NaN where a
    bounded search showed it could not decide the argmax (``bounded_search``)."""
    score: np.ndarray
    """(K,) scorer output (N_g or A_T); NaN where gamma = 0, which the scorer
    is not asked about because gamma * N_g = 0 whatever N_g is."""
    h_star: float
    best: int | None
    """Index of argmax gamma * score, or None if that maximum is 0."""

    @property
    def grasp(self) -> Grasp | None:
        if self.best is None:
            return None
        x, y, th = self.cands[self.best]
        return Grasp(float(x), float(y), float(th)).normalized()

    def to_json(self) -> dict:
        return {
            "group": list(self.group),
            "h_star": round(self.h_star, 6),
            "best": self.best,
            "candidates": np.round(self.cands, 6).tolist(),
            "gamma": [None if v != v else v for v in np.round(self.gamma, 4).tolist()],  # NaN -> null
            "score": [None if v != v else v for v in np.round(self.score, 6).tolist()],  # NaN -> null
        }


@dataclass(frozen=True)
class Plan:
    """The result of planning on one state."""

    grasp: Grasp | None
    group: tuple[int, ...]
    gamma: float
    score: float
    planning_time_s: float
    tried: tuple[GroupPlan, ...]
    scorer: str

    def to_json(self, with_candidates: bool = False) -> dict:
        d = {
            "grasp": None if self.grasp is None else self.grasp.to_json(),
            "group": list(self.group),
            "gamma": round(self.gamma, 4),
            "score": round(self.score, 6),
            "planning_time_s": round(self.planning_time_s, 6),
            "scorer": self.scorer,
            "groups_tried": len(self.tried),
        }
        if with_candidates:
            d["tried"] = [g.to_json() for g in self.tried]
        return d


FIRST_BATCH = 64
"""Candidates whose exact gamma and score a bounded search computes first, those of largest bound."""


def score_candidates(state: State, group: tuple[int, ...], cands: np.ndarray, gamma: np.ndarray,
                     idx: np.ndarray, scorer: Scorer, score: np.ndarray) -> np.ndarray:
    """Fill ``score`` at the candidates ``idx`` (ascending) in one batched call
    and return ``idx``. Callers ask only candidates with gamma > 0 that can
    win: gamma * N_g = 0 otherwise, whatever N_g is."""
    if getattr(scorer, "uses_gamma", False):  # a scorer that takes gamma as an input (mognet-plus)
        s = np.asarray(scorer.score(state, group, cands[idx], gamma=gamma[idx]), dtype=float)
    else:
        s = np.asarray(scorer.score(state, group, cands[idx]), dtype=float)
    if s.shape != idx.shape:
        raise PlanningError(f"scorer {scorer.name!r} returned shape {s.shape} for {len(idx)} candidates")
    score[idx] = s
    return idx


def bounded_search(state: State, group: tuple[int, ...], cands: np.ndarray, config: PlannerConfig, scorer: Scorer,
                   score: np.ndarray, random_state: np.random.Generator, h_star: float) -> tuple[np.ndarray, np.ndarray]:
    """gamma and the scored candidates for an object-counting scorer (score
    <= ``max_score_per_object`` x group size), computing only what can decide
    the argmax of gamma * score. The cheap screen of the Monte-Carlo samples
    (``screen_samples``) bounds every gamma from above; the exact gamma (the
    full test on the screened samples) and the score are computed for the
    ``FIRST_BATCH`` candidates of largest bound, then only for candidates whose
    bound times N_g^max still reaches the best value found. The argmax, its
    gamma and its score are those of computing everything (same samples, same
    draws from ``random_state``); gamma is NaN where it was not needed."""
    from mogbench.planning.necessary_conds import draw_perturbations, perturbed_conds_proba, screen_samples

    pert = draw_perturbations(len(group), config, random_state)  # the draw necessary_conds_proba makes
    mask = screen_samples(state, group, cands, config.gripper, h_star, pert)
    bound = mask.sum(axis=1) / len(pert.d_th)
    gamma = np.where(bound > 0, np.nan, 0.0)
    cap = float(scorer.max_score_per_object) * len(group) * (1 + 1e-9)  # type: ignore[attr-defined]

    def exact(idx: np.ndarray) -> None:
        if len(idx):
            gamma[idx] = perturbed_conds_proba(state, group, cands[idx], config.gripper, h_star, pert, mask=mask[idx])

    order = np.flatnonzero(bound > 0)
    order = order[np.argsort(-bound[order], kind="stable")]
    first = np.sort(order[:FIRST_BATCH])
    exact(first)
    live = first[gamma[first] > 0]
    scored = score_candidates(state, group, cands, gamma, live, scorer, score) if len(live) else live
    found = float(np.max(gamma[scored] * score[scored])) if len(scored) else 0.0
    rest = order[FIRST_BATCH:]
    rest = np.sort(rest[bound[rest] * cap >= found])
    exact(rest)
    rest = rest[(gamma[rest] > 0) & (gamma[rest] * cap >= found)]
    if len(rest):
        scored = np.union1d(scored, score_candidates(state, group, cands, gamma, rest, scorer, score))
    return gamma, scored


def mu_mog(
    state: State,
    group: tuple[int, ...],
    config: PlannerConfig,
    scorer: Scorer,
    random_state: np.random.Generator,
) -> GroupPlan:
    """Alg. 2: candidates, their gamma and score, and argmax gamma * score."""
    h_star = group_h_star(state, group, config)
    if h_star > config.gripper.max_opening:
        # h_0 never exceeds the opening, so no candidate can satisfy the
        # diameter condition: gamma = 0 for all, without generating any.
        empty = np.zeros((0, 3))
        return GroupPlan(group, empty, np.zeros(0), np.zeros(0), h_star, None)
    cands = gen_grasp_cands(state, group, config.gripper, config.n_points, config.n_theta, config.reachable)
    score = np.full(len(cands), np.nan)
    if getattr(scorer, "max_score_per_object", None) is not None and len(cands) > FIRST_BATCH:
        gamma, scored = bounded_search(state, group, cands, config, scorer, score, random_state, h_star)
    else:
        gamma = necessary_conds_proba(state, group, cands, config, random_state, h_star=h_star)
        live = np.flatnonzero(gamma > 0)
        scored = score_candidates(state, group, cands, gamma, live, scorer, score) if len(live) else live
    best = None
    if len(scored):
        k = int(scored[np.argmax(gamma[scored] * score[scored])])
        if gamma[k] * score[k] > 0:
            best = k
    return GroupPlan(group, cands, gamma, score, h_star, best)


def plan_grasp(
    state: State,
    config: PlannerConfig,
    scorer: Scorer,
    random_state: np.random.Generator,
    groups: list[tuple[int, ...]] | None = None,
) -> Plan:
    """Alg. 1, lines 3-6: walk the ranked groups and return the first robust
    grasp found. ``groups`` overrides CreateObjGroups (data collection picks
    its own group). With ``config.single_object_only`` only singletons are
    tried (Frictional SOG). With ``config.compare_groups`` = K >= 1 the
    walk compares, for each multi-object group size, the first K groups of that
    size that have a robust grasp and takes the largest gamma * score
    (``PlannerConfig``)."""
    t0 = time.perf_counter()
    if groups is None:
        groups = create_obj_groups(state, config.gripper, config.max_group_size)
        if config.single_object_only:
            groups = [g for g in groups if len(g) == 1]
        groups = rank_obj_groups(groups, random_state)
    k = config.compare_groups
    tried: list[GroupPlan] = []
    robust: list[GroupPlan] = []
    per_size: dict[int, int] = {}
    for group in groups:
        n = len(group)
        if robust and n == 1:
            break  # singletons come last in the ranking: the multi-object comparison is complete
        if k and per_size.get(n, 0) >= k:
            continue  # K robust groups of this size are in the comparison already
        gp = mu_mog(state, group, config, scorer, random_state)
        tried.append(gp)
        if gp.best is None:
            continue
        robust.append(gp)
        per_size[n] = per_size.get(n, 0) + 1
        if not k or n == 1:
            break  # Alg. 1: the first robust grasp
    if not robust:
        return Plan(None, (), 0.0, 0.0, time.perf_counter() - t0, tuple(tried), scorer.name)
    # max() keeps the first of equal values; with K = 0 there is one candidate, Alg. 1's.
    gp = max(robust, key=lambda g: float(g.gamma[g.best] * g.score[g.best]))  # type: ignore[index]
    best = gp.best
    assert best is not None
    return Plan(gp.grasp, gp.group, float(gp.gamma[best]), float(gp.score[best]),
                time.perf_counter() - t0, tuple(tried), scorer.name)
