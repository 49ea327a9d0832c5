import numpy as np
import pytest

from mogbench.errors import InvalidPolygonError
from mogbench.geometry.polygon import as_ccw_convex, min_width, pad_vertices, polygon_area, signed_area


def test_ccw_orientation_and_start_are_normalised():
    sq = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], float)  # clockwise
    v = as_ccw_convex(sq)
    assert signed_area(v) > 0
    assert polygon_area(v) == pytest.approx(1.0)


def test_collinear_vertices_are_dropped():
    v = as_ccw_convex([[0, 0], [0.5, 0], [1, 0], [1, 1], [0, 1]])
    assert len(v) == 4


@pytest.mark.parametrize(
    "verts, message",
    [
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, 0], [np.nan, 1]], "NaN"),
        ([[0, 0], [1, 0], [np.inf, 1]], "infinite"),
        ([[0, 0], [2, 0], [1, 0.2], [1, 2]], "not convex"),  # a dart
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "not convex"),  # bow tie
        ([[0, 0], [1, 0], [2, 0]], "collinear"),
        ("abc", "not an array"),
    ],
)
def test_invalid_polygons_are_refused_with_a_reason(verts, message):
    with pytest.raises(InvalidPolygonError, match=message):
        as_ccw_convex(verts, name="object 7")


def test_star_polygon_is_refused():
    ang = np.arange(5) * 4 * np.pi / 5  # pentagram: turns one way, winds twice
    with pytest.raises(InvalidPolygonError, match="object 3"):
        as_ccw_convex(np.stack([np.cos(ang), np.sin(ang)], 1), name="object 3")


def test_min_width_of_rectangle_and_triangle():
    assert min_width(as_ccw_convex([[0, 0], [3, 0], [3, 1], [0, 1]])) == pytest.approx(1.0)
    tri = as_ccw_convex([[0, 0], [4, 0], [1, 3]])
    assert min_width(tri) == pytest.approx(2 * 6 / np.hypot(3, 3))  # altitude onto the longest edge


def test_pad_vertices_repeats_last_vertex():
    tri = np.array([[0, 0], [1, 0], [0, 1]], float)
    out = pad_vertices([tri], 5)
    assert out.shape == (1, 5, 2)
    assert np.all(out[0, 3:] == tri[-1])
    with pytest.raises(InvalidPolygonError):
        pad_vertices([tri], 2)


def test_micrometre_rounding_does_not_make_a_convex_polygon_concave():
    # A nearly straight vertex rounded 0.5 um inwards is still the same object.
    v = np.array([[0, 0], [0.01, 0.0000005], [0.02, 0], [0.02, 0.02], [0, 0.02]])
    out = as_ccw_convex(v)
    assert len(out) == 4 and polygon_area(out) == pytest.approx(0.0004)
    # A real concavity (0.5 mm) is still refused.
    with pytest.raises(InvalidPolygonError, match="not convex"):
        as_ccw_convex([[0, 0], [0.01, 0.0005], [0.02, 0], [0.02, 0.02], [0, 0.02]])
