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

import numpy as np

from mogbench.geometry.diameter import min_final_diameter_ccw
from mogbench.geometry.jaws import areas_in_jaws, band_extents, to_grasp_frame
from mogbench.geometry.polygon import pad_vertices
from mogbench.gripper import GripperSpec
from mogbench.planning.config import PlannerConfig
from mogbench.state import State

_CHUNK_ELEMENTS = 32768


def group_vertices(state: State, group: tuple[int, ...]) -> np.ndarray:
    """(n_o, V, 2) polygons padded to the group's largest vertex count (padding
    repeats the last vertex, which changes no extent, so less is faster)."""
    polys = [state.by_id(i).vertices for i in group]
    return pad_vertices(polys, max(len(v) for v in polys))


def min_group_diameter(
    state: State, group: tuple[int, ...], mu: float, n_samples: int = 5, cache: dict[int, float] | None = None
) -> float:
    """h*_f = sum of the objects' d*_f (paper Eq. 2). ``cache`` keeps d*_f per
    object id across the groups of one plan (objects recur in many groups)."""
    cache = {} if cache is None else cache
    for i in group:
        if i not in cache:
            cache[i] = min_final_diameter_ccw(state.by_id(i).vertices, mu, n_samples)
    return float(sum(cache[i] for i in group))


def conditions_hold(u: np.ndarray, w: np.ndarray, gripper: GripperSpec, h_star: float) -> np.ndarray:
    """Both necessary conditions for polygons in grasp frames.

    ``u``, ``w``: (V, n_o, ...) -- vertices, then the group's objects, then
    any batch axes. Returns a boolean array of the batch shape. The short
    vertex and object axes lead because numpy reduces leading axes fast."""
    half = gripper.max_opening / 2
    lo, hi = band_extents(u, w, gripper.pad_width / 2)  # (n_o, ...)
    lo, hi = np.maximum(lo, -half), np.minimum(hi, half)
    # Inside S along u with positive length <=> positive area inside S.
    area_ok = (hi > lo).all(axis=0)
    h0 = hi.max(axis=0) - lo.min(axis=0)
    return area_ok & (h0 >= h_star)


def _frames(state: State, group: tuple[int, ...], cands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = group_vertices(state, group).transpose(1, 0, 2)[:, :, None]  # (V, n_o, 1, 2)
    return to_grasp_frame(v, cands[:, 0], cands[:, 1], cands[:, 2])  # (V, n_o, K)


def necessary_conds_nominal(
    state: State, group: tuple[int, ...], cands: np.ndarray, config: PlannerConfig, h_star: float | None = None
) -> np.ndarray:
    """(K,) whether each candidate satisfies the conditions without noise."""
    if h_star is None:
        h_star = min_group_diameter(state, group, config.mu, config.n_contact_samples)
    if len(cands) == 0:
        return np.zeros(0, dtype=bool)
    u, w = _frames(state, group, cands)
    return conditions_hold(u, w, config.gripper, h_star)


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
    k, s, n_o = len(cands), config.n_mc, len(group)
    if k == 0:
        return np.zeros(0)
    if h_star is None:
        h_star = min_group_diameter(state, group, config.mu, config.n_contact_samples)
    sx, sy, sth = config.sigma_u
    f32 = np.float32
    d_c = random_state.standard_normal((k, s, 2), dtype=f32) * np.array([sx, sy], dtype=f32)
    d_th = random_state.standard_normal((k, s), dtype=f32) * f32(sth)
    d_x = random_state.standard_normal((k, s, n_o, 2), dtype=f32) * f32(config.sigma_x)
    if h_star > config.gripper.max_opening:
        return np.zeros(k)  # h_0 <= opening always: no sample can pass
    # Nominal grasp-frame coordinates, rotated by d_theta and shifted by each
    # object's offset from the perturbed grasp centre. float32 is ample
    # (micrometres at table scale) and halves the memory traffic; chunks of
    # candidates keep the (V, n_o, chunk, S) temporaries in cache.
    u0, w0 = _frames(state, group, cands)  # (V, n_o, K)
    th = cands[:, 2, None].astype(f32) + d_th  # (K, S)
    off = (d_x - d_c[:, :, None, :]).transpose(2, 0, 1, 3)  # (n_o, K, S, 2)
    cos_t, sin_t = np.cos(th), np.sin(th)
    off_u = off[..., 0] * cos_t + off[..., 1] * sin_t
    off_w = off[..., 1] * cos_t - off[..., 0] * sin_t
    c, sn = np.cos(d_th), np.sin(d_th)  # (K, S)
    u0, w0 = u0.astype(f32)[..., None], w0.astype(f32)[..., None]  # (V, n_o, K, 1)
    gamma = np.empty(k)
    step = max(1, _CHUNK_ELEMENTS // (s * n_o * u0.shape[0]))
    for a in range(0, k, step):
        b = slice(a, a + step)
        u = u0[:, :, b] * c[b] + w0[:, :, b] * sn[b] + off_u[:, b]
        w = w0[:, :, b] * c[b] - u0[:, :, b] * sn[b] + off_w[:, b]
        gamma[b] = conditions_hold(u, w, config.gripper, h_star).mean(axis=-1)
    return gamma


def intersection_areas(
    state: State, group: tuple[int, ...], cands: np.ndarray, gripper: GripperSpec
) -> np.ndarray:
    """(K, n_o) A_i(0): area of each group object inside S for each candidate."""
    if len(cands) == 0:
        return np.zeros((0, len(group)))
    u, w = _frames(state, group, cands)  # (V, n_o, K)
    return areas_in_jaws(u, w, gripper.max_opening, gripper.pad_width).T
