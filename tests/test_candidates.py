import numpy as np
import shapely

from mogbench.gripper import ROBOTIQ_2F85 as G
from mogbench.planning.candidates import gen_grasp_cands, hull_cover_points
from tests.conftest import make_state, square


def test_cover_points_lie_in_the_hull_and_spread_out():
    hull = square(0.0, 0.0, 0.04)
    pts = hull_cover_points(hull, 25)
    assert pts.shape == (25, 2)
    assert shapely.contains_xy(shapely.Polygon(hull).buffer(1e-9), pts[:, 0], pts[:, 1]).all()
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(25)
    assert d.min() > 0.04 / 10  # no clumping: a 5x5 lattice would have 8 mm spacing


def test_candidates_are_np_times_ntheta_when_nothing_is_near():
    st = make_state(square(0.0, 0.0, 0.02))
    cands = gen_grasp_cands(st, (0,), G, n_points=25, n_theta=12)
    assert cands.shape == (300, 3)
    assert set(np.round(np.unique(cands[:, 2]), 6)) == set(np.round(np.arange(12) * np.pi / 12, 6))


def test_candidate_whose_jaw_lands_on_a_neighbour_is_rejected():
    # Neighbour 50 mm to the right: the right jaw of theta=0 grasps at the
    # target's centre lands on it.
    st = make_state(square(0.0, 0.0, 0.02), square(0.05, 0.0, 0.02))
    cands = gen_grasp_cands(st, (0,), G)
    near_centre = np.linalg.norm(cands[:, :2], axis=1) < 0.003
    assert not np.any(near_centre & np.isclose(cands[:, 2], 0.0))
    assert np.any(near_centre & np.isclose(cands[:, 2], np.pi / 2))


def test_centres_outside_the_reachable_area_are_dropped():
    from mogbench.scene.format import Workspace

    st = make_state(square(0.0, 0.0, 0.04))
    reach = Workspace((-1.0, 0.0), (-1.0, 1.0))  # only the object's left half
    cands = gen_grasp_cands(st, (0,), G, reachable=reach)
    assert len(cands) and np.all(cands[:, 0] <= 0.0)
    assert len(gen_grasp_cands(st, (0,), G, reachable=Workspace((0.5, 0.6), (0.5, 0.6)))) == 0


def test_farthest_point_sampling_picks_the_farthest_point_each_time():
    from mogbench.planning.candidates import farthest_point_sampling

    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.03, 0.03, (300, 2))
    got = farthest_point_sampling(pts, 7, 25)
    chosen = [7]
    for _ in range(24):  # the definition, point by point
        d = [min(float(np.hypot(*(p - pts[c]))) for c in chosen) for p in pts]
        chosen.append(int(np.argmax(d)))
    assert got.tolist() == chosen and len(set(chosen)) == 25
