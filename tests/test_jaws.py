import numpy as np
import pytest

from mogbench.geometry.jaws import areas_in_jaws, band_extents, jaw_collisions, to_grasp_frame
from mogbench.gripper import ROBOTIQ_2F85 as G
from tests.conftest import square


def frame(poly, x=0.0, y=0.0, theta=0.0):
    v = poly[:, None, :]  # (V, 1, 2)
    return to_grasp_frame(v, np.array([x]), np.array([y]), np.array([theta]))


def test_band_extents_of_a_square_crossing_the_band():
    u, w = frame(square(0.01, 0.0, 0.04))
    lo, hi = band_extents(u, w, 0.011)
    assert lo[0] == pytest.approx(-0.01) and hi[0] == pytest.approx(0.03)


def test_band_extents_of_a_rotated_square_use_the_crossings():
    # A diamond centred on the origin: its chord at |w| = h is narrower than
    # at w = 0, so the extent is the vertex at w = 0.
    u, w = frame(square(0.0, 0.0, 0.04, np.pi / 4))
    lo, hi = band_extents(u, w, 0.005)
    r = 0.02 * np.sqrt(2)
    assert lo[0] == pytest.approx(-r) and hi[0] == pytest.approx(r)
    # Band shifted off-centre by moving the grasp: only the crossings count.
    u, w = frame(square(0.0, 0.0, 0.04, np.pi / 4), y=0.02)
    lo, hi = band_extents(u, w, 0.005)
    assert hi[0] == pytest.approx(r - 0.015) and lo[0] == pytest.approx(-(r - 0.015))


def test_polygon_outside_the_band_has_no_extent():
    u, w = frame(square(0.0, 0.05, 0.02))
    lo, hi = band_extents(u, w, 0.011)
    assert lo[0] > hi[0]


def test_area_inside_jaws_matches_geometry():
    u, w = frame(square(0.0, 0.0, 0.02))  # fully inside S
    assert areas_in_jaws(u, w, G.max_opening, G.pad_width)[0] == pytest.approx(0.0004, rel=1e-6)
    u, w = frame(square(0.0, 0.0, 0.04))  # clipped to the 22 mm pad band
    assert areas_in_jaws(u, w, G.max_opening, G.pad_width)[0] == pytest.approx(0.04 * G.pad_width, rel=1e-6)
    u, w = frame(square(0.06, 0.0, 0.04))  # half outside the opening along u
    expected = (G.max_opening / 2 - 0.04) * G.pad_width
    assert areas_in_jaws(u, w, G.max_opening, G.pad_width)[0] == pytest.approx(expected, rel=1e-6)


def test_jaw_collision_only_where_a_jaw_lands_on_the_object():
    neighbour = square(0.05, 0.0, 0.02)[None]  # spans u in [40, 60] mm: under the right jaw
    cands = np.array([[0, 0, 0.0], [0, 0, np.pi / 2], [0, 0, np.pi], [0.1, 0.1, 0.0]])
    hit = jaw_collisions(neighbour, cands, G.max_opening, G.pad_width, G.finger_thickness)
    assert hit.tolist() == [True, False, True, False]


def test_object_between_the_jaws_is_not_a_collision():
    obj = square(0.0, 0.0, 0.03)[None]
    hit = jaw_collisions(obj, np.array([[0, 0, 0.3]]), G.max_opening, G.pad_width, G.finger_thickness)
    assert not hit[0]
