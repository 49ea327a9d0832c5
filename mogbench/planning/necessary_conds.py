"""The multi-object grasping necessary conditions (paper Sec. V-C) and
NecessaryCondsProba, their Monte-Carlo probability gamma under state and
control uncertainty (Sec. IV-B).

For a grasp u and a group of n_o objects the conditions are
  (1) intersection area: A_i(0) > 0 for every object i of the group, where
      A_i is the area of object i inside the region S between the open jaws;
  (2) diameter: h_0 >= h*_f = sum_i d*_f,i, where h_0 is the extent along
      the closing axis of the objects' parts inside S (the opening minus the
      free space b_l + b_r next to each jaw).

What NecessaryCondsProba perturbs, per Monte-Carlo sample:
  u' = u + du, du ~ N(0, diag(sigma_u)^2): the grasp centre and its angle;
  x' = x + dx: every object of the group is translated rigidly by its own
      dx_i ~ N(0, sigma_x^2 I_2). Objects are not rotated or deformed, so
      they stay the same convex polygons and d*_f,i is unchanged.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mogbench.geometry.diameter import min_final_diameter_memo
from mogbench.geometry.jaws import areas_in_jaws, band_extents, to_grasp_frame
from mogbench.geometry.polygon import pad_vertices
from mogbench.gripper import GripperSpec
from mogbench.planning.conds_kernel import pass_counts, screen_mask
from mogbench.planning.config import PlannerConfig
from mogbench.state import State


def group_vertices(state: State, group: tuple[int, ...]) -> np.ndarray:
    """(n_o, V, 2) polygons padded to the group's largest vertex count (padding
    repeats the last vertex, which changes no extent, so less is faster)."""
    polys = [state.by_id(i).vertices for i in group]
    return pad_vertices(polys, max(len(v) for v in polys))


def min_group_diameter(
    state: State, group: tuple[int, ...], mu: float, n_samples: int = 5, conditions: str = "parallel-jaw"
) -> float:
    """h*_f = sum of the objects' d*_f (paper Eq. 2) in the given reading;
    +inf when some object has no stable contact pair (paper reading)."""
    return float(sum(min_final_diameter_memo(state.by_id(i).vertices, mu, n_samples, conditions) for i in group))


def group_h_star(state: State, group: tuple[int, ...], config: PlannerConfig) -> float:
    """h*_f of ``group`` under the planner's mu, N_s and conditions."""
    return min_group_diameter(state, group, config.mu, config.n_contact_samples, config.conditions)


def condition_terms(u: np.ndarray, w: np.ndarray, gripper: GripperSpec) -> tuple[np.ndarray, np.ndarray]:
    """(per-object A_i(0) > 0, h_0) for polygons in grasp frames.

    ``u``, ``w``: (V, n_o, ...) -- vertices, then the group's objects, then
    any batch axes; returns arrays of shape (n_o, ...) and (...). The short
    vertex and object axes lead because numpy reduces leading axes fast."""
    half = gripper.max_opening / 2
    lo, hi = band_extents(u, w, gripper.pad_width / 2)  # (n_o, ...)
    lo, hi = np.maximum(lo, -half), np.minimum(hi, half)
    # Inside S along u with positive length <=> positive area inside S.
    return hi > lo, hi.max(axis=0) - lo.min(axis=0)


def conditions_hold(u: np.ndarray, w: np.ndarray, gripper: GripperSpec, h_star: float) -> np.ndarray:
    """Both necessary conditions for polygons in grasp frames (see
    ``condition_terms``); a boolean array of the batch shape."""
    in_s, h0 = condition_terms(u, w, gripper)
    return in_s.all(axis=0) & (h0 >= h_star)


def _frames(state: State, group: tuple[int, ...], cands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = group_vertices(state, group).transpose(1, 0, 2)[:, :, None]  # (V, n_o, 1, 2)
    return to_grasp_frame(v, cands[:, 0], cands[:, 1], cands[:, 2])  # (V, n_o, K)


def necessary_conds_nominal(
    state: State, group: tuple[int, ...], cands: np.ndarray, config: PlannerConfig, h_star: float | None = None
) -> np.ndarray:
    """(K,) whether each candidate satisfies the conditions without noise."""
    if h_star is None:
        h_star = group_h_star(state, group, config)
    if len(cands) == 0:
        return np.zeros(0, dtype=bool)
    u, w = _frames(state, group, cands)
    return conditions_hold(u, w, config.gripper, h_star)


class Perturbations(NamedTuple):
    """S Monte-Carlo samples (du, dx) for an n_o-object group.

    Every candidate of the group is evaluated under the same S samples
    (common random numbers): each gamma is still an unbiased S-sample
    estimate, and differences in gamma between candidates -- which is what
    the argmax of mu-MOG compares -- reflect the candidates, not the draw."""

    d_c: np.ndarray
    """(S, 2) grasp-centre offsets du_x, du_y [m]."""
    d_th: np.ndarray
    """(S,) grasp-angle offsets du_theta [rad]."""
    d_x: np.ndarray
    """(S, n_o, 2) rigid translation dx_i of each group object [m]."""

    def offsets(self) -> np.ndarray:
        """(S, n_o, 2) dx_i - du_c: how far each object moves relative to the
        perturbed grasp centre, in the table's frame (float32, contiguous)."""
        return np.ascontiguousarray(self.d_x - self.d_c[:, None, :])


def draw_perturbations(n_o: int, config: PlannerConfig, random_state: np.random.Generator) -> Perturbations:
    f32 = np.float32
    sx, sy, sth = config.sigma_u
    s = config.n_mc
    d_c = random_state.standard_normal((s, 2), dtype=f32) * np.array([sx, sy], dtype=f32)
    d_th = random_state.standard_normal(s, dtype=f32) * f32(sth)
    d_x = random_state.standard_normal((s, n_o, 2), dtype=f32) * f32(config.sigma_x)
    return Perturbations(d_c, d_th, d_x)


def necessary_conds_proba(
    state: State,
    group: tuple[int, ...],
    cands: np.ndarray,
    config: PlannerConfig,
    random_state: np.random.Generator,
    h_star: float | None = None,
) -> np.ndarray:
    """(K,) gamma: the fraction of ``config.n_mc`` perturbed samples in which
    candidate k satisfies the necessary conditions."""
    k = len(cands)
    if k == 0:
        return np.zeros(0)
    if h_star is None:
        h_star = group_h_star(state, group, config)
    pert = draw_perturbations(len(group), config, random_state)
    if h_star > config.gripper.max_opening:
        return np.zeros(k)  # h_0 <= opening always: no sample can pass
    return perturbed_conds_proba(state, group, cands, config.gripper, h_star, pert)


def perturbed_conds_proba(
    state: State,
    group: tuple[int, ...],
    cands: np.ndarray,
    gripper: GripperSpec,
    h_star: float,
    pert: Perturbations,
    screen: bool = True,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """(K,) gamma for the samples ``pert``.

    Most (candidate, sample) pairs fail for a reason visible from each
    object's extent along the perturbed axes alone -- some object lies
    beside the jaws. ``screen_samples`` finds those cheaply and exactly (it
    only ever rejects pairs that the full test rejects), so the band
    clipping runs on the remaining pairs only; ``screen=False`` runs it on
    all of them, which gives the same gamma and exists to test that.
    ``mask``: the (K, S) screen already computed for these candidates (each
    candidate's gamma depends on its own row only, so a subset of candidates
    with its rows gives exactly their entries of the whole)."""
    k, s = len(cands), len(pert.d_th)
    if mask is not None:
        kk, ss = np.nonzero(mask)
    elif screen:
        kk, ss = np.nonzero(screen_samples(state, group, cands, gripper, h_star, pert))
    else:
        kk, ss = np.divmod(np.arange(k * s), s)
    # Nominal grasp-frame coordinates, rotated by d_theta and shifted by each
    # object's offset from the perturbed grasp centre, in float32 (micrometres
    # at table scale). The trigonometry is numpy's, the loop over pairs is
    # compiled (``conds_kernel``).
    f32 = np.float32
    u0, w0 = (np.ascontiguousarray(a, dtype=f32) for a in _frames(state, group, cands))  # (V, n_o, K)
    th = cands[kk, 2].astype(f32) + pert.d_th[ss]
    counts = pass_counts(u0, w0, kk, ss, np.cos(pert.d_th), np.sin(pert.d_th), np.cos(th), np.sin(th), pert.offsets(),
                         f32(gripper.pad_width / 2), f32(gripper.max_opening / 2), f32(h_star))
    return counts / s


_SUPPORT_ANGLES = 512
"""Directions at which each object's support function is tabulated."""
_SUPPORT_PHI = np.arange(_SUPPORT_ANGLES) * (2 * np.pi / _SUPPORT_ANGLES)
_SUPPORT_DIRS = np.stack([np.cos(_SUPPORT_PHI), np.sin(_SUPPORT_PHI)])
"""(2, M) unit vectors of those directions."""


def screen_samples(
    state: State,
    group: tuple[int, ...],
    cands: np.ndarray,
    gripper: GripperSpec,
    h_star: float,
    pert: Perturbations,
) -> np.ndarray:
    """(K, S) False where sample s of candidate k certainly fails.

    Every object must reach into S, so its extent along the perturbed jaw
    axis w must meet the band and its extent along the closing axis u must
    meet the opening; and h_0 cannot exceed the span of those u-extents.
    The extents come from each object's support function h_i, tabulated at
    512 directions: h_i is Lipschitz in the angle with constant r_i (the
    object's circumradius), so widening each looked-up extent by r_i * pi/512
    (plus float32 rounding) keeps the screen conservative."""
    m, eps = _SUPPORT_ANGLES, 1e-5
    objs = [state.by_id(i) for i in group]
    centres = np.array([o.centroid for o in objs])
    table = np.stack([((o.vertices - o.centroid) @ _SUPPORT_DIRS).max(axis=0) for o in objs])  # (n_o, M)
    radius = np.array([o.circumradius for o in objs])
    table = (table + (radius * np.pi / m + eps)[:, None]).astype(np.float32)
    th = cands[:, 2, None] + pert.d_th[None]  # (K, S), float64
    j = np.rint(th * (m / (2 * np.pi))).astype(np.int64) % m  # the table's direction nearest th
    # Each object's offset from the perturbed grasp centre is (centre - grasp
    # centre) + (dx_i - du_c); the loop over (candidate, sample, object) is
    # compiled (``conds_kernel.screen_mask``).
    f32 = np.float32
    return screen_mask(centres, np.ascontiguousarray(cands), table, j, np.cos(th).astype(f32), np.sin(th).astype(f32),
                       pert.offsets(), f32(gripper.pad_width / 2), f32(gripper.max_opening / 2), f32(h_star))


def intersection_areas(
    state: State, group: tuple[int, ...], cands: np.ndarray, gripper: GripperSpec
) -> np.ndarray:
    """(K, n_o) A_i(0): area of each group object inside S for each candidate."""
    if len(cands) == 0:
        return np.zeros((0, len(group)))
    u, w = _frames(state, group, cands)  # (V, n_o, K)
    return areas_in_jaws(u, w, gripper.max_opening, gripper.pad_width).T
