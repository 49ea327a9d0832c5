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
