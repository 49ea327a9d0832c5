"""The compiled necessary-conditions test counts exactly what the numpy
formulation of the conditions (``necessary_conds.conditions_hold`` on the
perturbed polygons, float32) counts."""

from __future__ import annotations

import numpy as np
import pytest

from mogbench.paths import benchmark_scene_path
from mogbench.planning.candidates import gen_grasp_cands
from mogbench.planning.config import PlannerConfig
from mogbench.planning.groups import create_obj_groups
from mogbench.planning.necessary_conds import (
    _frames,
    conditions_hold,
    draw_perturbations,
    group_h_star,
    perturbed_conds_proba,
)
from mogbench.scene.format import load_scene


def _numpy_gamma(state, group, cands, gripper, h_star, pert) -> np.ndarray:
    """gamma of every candidate over all samples, each perturbed polygon built
    with numpy arrays: (u, w) = R(-d_theta) (u0, w0) + the object's offset
    dx_i - du_c in the perturbed grasp frame."""
    f32 = np.float32
    u0, w0 = (a.astype(f32) for a in _frames(state, group, cands))  # (V, n_o, K)
    s = len(pert.d_th)
    kk, ss = np.divmod(np.arange(len(cands) * s), s)
    th = cands[kk, 2].astype(f32) + pert.d_th[ss]
    c, sn = np.cos(pert.d_th[ss]), np.sin(pert.d_th[ss])
    off = (pert.d_x[ss] - pert.d_c[ss][:, None, :]).transpose(1, 0, 2)  # (n_o, P, 2)
    cos_t, sin_t = np.cos(th), np.sin(th)
    u_, w_ = u0[:, :, kk], w0[:, :, kk]
    u = u_ * c + w_ * sn + (off[..., 0] * cos_t + off[..., 1] * sin_t)
    w = w_ * c - u_ * sn + (off[..., 1] * cos_t - off[..., 0] * sin_t)
    passed = conditions_hold(u, w, gripper, h_star)
    return np.bincount(kk[passed], minlength=len(cands)) / s


@pytest.mark.parametrize("sigma", [0.002, 0.008])
def test_compiled_gamma_equals_the_numpy_formulation(sigma):
    cfg = PlannerConfig(sigma_u=(sigma, sigma, np.radians(1000 * sigma)), sigma_x=sigma, n_mc=40)
    state = load_scene(benchmark_scene_path(2)).state()
    rng = np.random.default_rng(5)
    groups = create_obj_groups(state, cfg.gripper)
    checked, partial = 0, 0
    for group in groups[:: max(1, len(groups) // 25)]:
        cands = gen_grasp_cands(state, group, cfg.gripper, 8, 6)
        if len(cands) == 0:
            continue
        h = group_h_star(state, group, cfg)
        for h_star in (h, 0.6 * h):  # the diameter condition on both sides
            pert = draw_perturbations(len(group), cfg, rng)
            fast = perturbed_conds_proba(state, group, cands, cfg.gripper, h_star, pert, screen=False)
            np.testing.assert_array_equal(fast, _numpy_gamma(state, group, cands, cfg.gripper, h_star, pert))
            checked += len(cands)
            partial += int(((fast > 0) & (fast < 1)).sum())
    assert checked > 500 and partial > 20  # marginal candidates, where a wrong edge case would show
