"""min_final_diameter: hand cases and the properties the issue demands."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mogbench.errors import InvalidPolygonError, PlanningError
from mogbench.geometry import min_final_diameter, min_width
from mogbench.geometry.diameter import equilibrium_widths
from mogbench.geometry.polygon import as_ccw_convex, rotate
from mogbench.scene.objects import load_object_set


@st.composite
def convex_polygons(draw):
    n = draw(st.integers(3, 9))
    angles = np.sort(np.array(draw(st.lists(st.floats(0, 2 * np.pi), min_size=n, max_size=n, unique=True))))
    radii = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=n, max_size=n)))
    stretch = draw(st.floats(1.0, 4.0))
    pts = np.stack([stretch * radii * np.cos(angles), radii * np.sin(angles)], axis=1) * 0.02
    import shapely

    hull = shapely.convex_hull(shapely.MultiPoint(pts))
    if hull.geom_type != "Polygon" or hull.area < 1e-7:
        return as_ccw_convex([[0, 0], [0.03, 0], [0.01, 0.02]])
    try:
        return as_ccw_convex(np.asarray(hull.exterior.coords)[:-1])
    except InvalidPolygonError:  # near-duplicate hull points: not a polygon of interest
        assume(False)


def test_rectangle_frictionless_admits_parallel_edges():
    rect = np.array([[0, 0], [0.05, 0], [0.05, 0.02], [0, 0.02]])
    assert min_final_diameter(rect, 0.01) == pytest.approx(0.02)


def test_triangle_frictionless_admits_vertex_against_edge():
    tri = np.array([[0, 0], [0.05, 0], [0.02, 0.02]])
    # The base is the longest edge and the apex's foot (x = 0.02) lies on it:
    # antipodal without friction, at the triangle's smallest altitude.
    assert min_final_diameter(tri, 0.01) == pytest.approx(0.02)
    assert min_final_diameter(tri, 0.0) == pytest.approx(0.02)


def test_sheared_contact_needs_friction_along_that_axis():
    # Along y, the bottom edge x in [0, 0.01] and the top edge x in [0.02, 0.03]
    # do not overlap: a parallel-jaw grasp along y is an equilibrium only if
    # the 10 mm offset is within mu * 10 mm.
    v = as_ccw_convex([[0, 0], [0.01, 0], [0.03, 0.01], [0.02, 0.01]])
    axis = np.array([[0.0, 1.0]])
    assert np.isinf(equilibrium_widths(v, axis, 0.5)[0])
    assert equilibrium_widths(v, axis, 1.0)[0] == pytest.approx(0.01)


def test_bad_arguments():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    with pytest.raises(PlanningError):
        min_final_diameter(sq, -0.1)
    with pytest.raises(PlanningError):
        min_final_diameter(sq, float("nan"))
    with pytest.raises(PlanningError):
        min_final_diameter(sq, 0.5, n_samples=1)


@settings(max_examples=150, deadline=None)
@given(convex_polygons(), st.floats(0.0, 2.0), st.floats(0.0, 2.0))
def test_never_below_min_width_and_non_increasing_in_mu(v, mu_a, mu_b):
    lo, hi = sorted((mu_a, mu_b))
    d_lo, d_hi = min_final_diameter(v, lo), min_final_diameter(v, hi)
    assert d_hi <= d_lo + 1e-12
    assert d_hi >= min_width(v) - 1e-12


@settings(max_examples=100, deadline=None)
@given(convex_polygons(), st.floats(0.0, 1.0), st.floats(-np.pi, np.pi), st.floats(-1, 1), st.integers(0, 8))
def test_invariant_under_rigid_motion_reversal_and_start(v, mu, angle, shift, start):
    d = min_final_diameter(v, mu)
    moved = rotate(v, angle) + np.array([shift, -shift])
    assert min_final_diameter(moved, mu) == pytest.approx(d, rel=1e-9, abs=1e-12)
    assert min_final_diameter(v[::-1], mu) == pytest.approx(d, rel=1e-9, abs=1e-12)
    assert min_final_diameter(np.roll(v, start % len(v), axis=0), mu) == pytest.approx(d, rel=1e-9, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(convex_polygons(), st.floats(0.0, 1.0), st.integers(2, 9))
def test_at_most_the_diameter_and_independent_of_sampling_density(v, mu, n):
    diam = max(np.linalg.norm(a - b) for a in v for b in v)
    d = min_final_diameter(v, mu, n_samples=n)
    assert np.isfinite(d) and d <= diam + 1e-12
    assert d == pytest.approx(min_final_diameter(v, mu, n_samples=5), rel=1e-9)


def test_finite_for_the_whole_object_set():
    for o in load_object_set().objects:
        d = min_final_diameter(o.vertices, 0.5)
        assert np.isfinite(d)
        assert min_width(o.vertices) - 1e-12 <= d <= 0.085


@settings(max_examples=150, deadline=None)
@given(convex_polygons(), st.floats(0.01, 2.0))
def test_equals_the_minimum_width_for_a_parallel_jaw_gripper(v, mu):
    # At the minimum width the opposite support's foot lies on the flush edge
    # (else turning the caliper would narrow it): a frictionless antipodal
    # grasp, so friction cannot lower d*_f below it (docs/planning.md).
    assert min_final_diameter(v, mu) == pytest.approx(min_width(v), rel=1e-9, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(convex_polygons(), st.floats(0.01, 2.0), st.floats(-np.pi, np.pi))
def test_memo_returns_the_computed_value_for_moved_and_unmoved_objects(v, mu, angle):
    from mogbench.geometry.diameter import min_final_diameter_ccw, min_final_diameter_memo

    moved = rotate(v, angle) + 0.1
    assert min_final_diameter_memo(v, mu) == min_final_diameter_ccw(v, mu)
    assert min_final_diameter_memo(v, mu) == min_final_diameter_ccw(v, mu)  # the remembered value
    assert min_final_diameter_memo(moved, mu) == min_final_diameter_ccw(moved, mu)
    assert min_final_diameter_memo(v, 2 * mu) == min_final_diameter_ccw(v, 2 * mu)  # mu is in the key
