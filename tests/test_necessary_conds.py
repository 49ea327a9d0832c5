import numpy as np
import pytest

from mogbench.planning.candidates import gen_grasp_cands
from mogbench.planning.config import PlannerConfig
from mogbench.planning.necessary_conds import (
    intersection_areas,
    min_group_diameter,
    necessary_conds_nominal,
    necessary_conds_proba,
)
from tests.conftest import make_state, square

CFG = PlannerConfig()


def test_two_30mm_squares_fit_three_do_not():
    two = make_state(square(0.0, 0, 0.03), square(0.031, 0, 0.03))
    three = make_state(square(0.0, 0, 0.03), square(0.031, 0, 0.03), square(0.062, 0, 0.03))
    grasp2 = np.array([[0.0155, 0.0, 0.0]])
    assert min_group_diameter(two, (0, 1), 0.5) == pytest.approx(0.06)
    assert necessary_conds_nominal(two, (0, 1), grasp2, CFG).tolist() == [True]
    # h*_f = 90 mm > 85 mm: no grasp of all three can satisfy h_0 >= h*_f.
    cands = np.array([[0.031, 0.0, t] for t in np.linspace(0, np.pi, 12, endpoint=False)])
    assert not necessary_conds_nominal(three, (0, 1, 2), cands, CFG).any()
    assert not necessary_conds_proba(three, (0, 1, 2), cands, CFG, np.random.default_rng(0)).any()


def test_group_not_all_in_the_jaw_region_fails_the_area_condition():
    # The second square sits 40 mm along the jaw: outside the 22 mm pad band.
    st = make_state(square(0.0, 0, 0.02), square(0.0, 0.04, 0.02))
    grasp = np.array([[0.0, 0.0, 0.0]])
    assert necessary_conds_nominal(st, (0, 1), grasp, CFG).tolist() == [False]
    assert necessary_conds_nominal(st, (0,), grasp, CFG).tolist() == [True]
    # Turning the closing axis along y puts both between the jaws.
    assert necessary_conds_nominal(st, (0, 1), np.array([[0.0, 0.02, np.pi / 2]]), CFG).tolist() == [True]


def test_diameter_condition_rejects_objects_already_closer_than_h_star():
    # Two squares 20 mm wide whose parts inside S span only 30 mm: impossible
    # in the plane, so build it with a triangle sliver: h_0 < h*_f.
    st = make_state(square(0.0, 0, 0.02))
    grasp = np.array([[0.0, 0.0, 0.0]])
    ok = necessary_conds_nominal(st, (0,), grasp, CFG, h_star=0.021)
    assert ok.tolist() == [False]
    assert necessary_conds_nominal(st, (0,), grasp, CFG, h_star=0.02).tolist() == [True]


def test_gamma_is_one_without_noise_and_drops_for_marginal_grasps():
    st = make_state(square(0.0, 0, 0.02), square(0.022, 0, 0.02))
    centred = np.array([[0.011, 0.0, 0.0]])
    quiet = PlannerConfig(sigma_u=(0, 0, 0), sigma_x=0.0, n_mc=50)
    assert necessary_conds_proba(st, (0, 1), centred, quiet, np.random.default_rng(0))[0] == 1.0
    # Offset along the jaw so the pad band only just touches the objects.
    marginal = np.array([[0.011, 0.010 + 0.011, 0.0]])
    g = necessary_conds_proba(st, (0, 1), marginal, CFG, np.random.default_rng(0))[0]
    assert 0.1 < g < 0.6


def test_gamma_is_reproducible_from_the_generator():
    st = make_state(square(0.0, 0, 0.02), square(0.022, 0, 0.02))
    cands = gen_grasp_cands(st, (0, 1), CFG.gripper)
    a = necessary_conds_proba(st, (0, 1), cands, CFG, np.random.default_rng(7))
    b = necessary_conds_proba(st, (0, 1), cands, CFG, np.random.default_rng(7))
    c = necessary_conds_proba(st, (0, 1), cands, CFG, np.random.default_rng(8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.shape == (len(cands),) and np.all((a >= 0) & (a <= 1))


def test_intersection_areas_sum_to_the_objects_inside():
    st = make_state(square(0.0, 0, 0.02), square(0.022, 0, 0.02))
    areas = intersection_areas(st, (0, 1), np.array([[0.011, 0.0, 0.0]]), CFG.gripper)
    assert areas[0] == pytest.approx([0.02 * 0.02, 0.02 * 0.02], rel=1e-6)


def _benchmark_groups(seed: int, max_groups: int):
    from mogbench.paths import benchmark_scene_path
    from mogbench.planning.groups import create_obj_groups
    from mogbench.scene.format import load_scene

    state = load_scene(benchmark_scene_path(seed)).state()
    groups = [g for g in create_obj_groups(state, CFG.gripper) if len(g) > 1][:max_groups]
    return state, groups


@pytest.mark.parametrize("sigma", [0.002, 0.006])
def test_sample_screen_is_exact_on_benchmark_groups(sigma):
    """The screen may only reject pairs the full band clipping rejects:
    gamma with and without it must agree exactly, at the paper's noise and at
    three times it (more samples near the screen's margins)."""
    from mogbench.planning.necessary_conds import (
        draw_perturbations,
        min_group_diameter,
        perturbed_conds_proba,
        screen_samples,
    )

    cfg = PlannerConfig(sigma_u=(sigma, sigma, np.radians(1000 * sigma)), sigma_x=sigma, n_mc=60)
    state, groups = _benchmark_groups(1, 12)
    rng = np.random.default_rng(3)
    rejected = 0
    for group in groups:
        cands = gen_grasp_cands(state, group, cfg.gripper)
        h_star = min_group_diameter(state, group, cfg.mu)
        pert = draw_perturbations(len(group), cfg, rng)
        fast = perturbed_conds_proba(state, group, cands, cfg.gripper, h_star, pert)
        full = perturbed_conds_proba(state, group, cands, cfg.gripper, h_star, pert, screen=False)
        assert np.array_equal(fast, full), group
        rejected += (~screen_samples(state, group, cands, cfg.gripper, h_star, pert)).sum()
    assert rejected > 0  # the screen is exercised, not vacuous


def test_candidates_share_the_monte_carlo_samples():
    # Common random numbers: a repeated candidate gets exactly the same gamma.
    st = make_state(square(0.0, 0, 0.02), square(0.022, 0, 0.02))
    marginal = np.array([[0.011, 0.021, 0.0]] * 3 + [[0.011, 0.0, 0.0]])
    g = necessary_conds_proba(st, (0, 1), marginal, CFG, np.random.default_rng(0))
    assert g[0] == g[1] == g[2] and 0 < g[0] < g[3]
