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


def numpy_as_ccw_convex(vertices, name="polygon"):
    """The numpy formulation the compiled checks replaced: the oracle."""
    from mogbench.geometry.polygon import _EPS, STRAIGHT_TOL_M

    v = np.array(vertices, dtype=float)
    if len(v) > 1 and np.allclose(v[0], v[-1]):
        v = v[:-1]
    e = np.roll(v, -1, axis=0) - v
    scale = max(float(np.abs(e).max()), _EPS)
    if np.any(np.linalg.norm(e, axis=1) < 1e-9 * scale):
        raise InvalidPolygonError(f"{name}: has repeated consecutive vertices")
    while len(v) >= 3:
        prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
        chord = nxt - prev
        length = np.linalg.norm(chord, axis=1)
        off = v - prev
        dist = np.abs(chord[:, 0] * off[:, 1] - chord[:, 1] * off[:, 0]) / np.maximum(length, _EPS)
        along = (off * chord).sum(axis=1) / np.maximum(length, _EPS) ** 2
        straight = (dist < STRAIGHT_TOL_M) & (along > 0) & (along < 1)
        if not straight.any():
            break
        v = np.delete(v, int(np.argmin(np.where(straight, dist, np.inf))), axis=0)
    if len(v) < 3:
        raise InvalidPolygonError(f"{name}: all vertices are collinear (zero area)")
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if not (np.all(cross > 0) or np.all(cross < 0)):
        raise InvalidPolygonError(f"{name}: polygon is not convex (or is self-intersecting)")
    if signed_area(v) < 0:
        v = v[::-1].copy()
    e = np.roll(v, -1, axis=0) - v
    turning = np.arctan2(
        e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0],
        (e * np.roll(e, -1, axis=0)).sum(axis=1),
    ).sum()
    if abs(turning - 2 * np.pi) > 1e-6:
        raise InvalidPolygonError(f"{name}: polygon is self-intersecting (winds {turning / (2 * np.pi):.0f} times)")
    return np.ascontiguousarray(v)


def random_outline(rng):
    """Convex outlines as scenes, records and perception give them, and the
    ways they go wrong: near-straight vertices rounded to 1 um, either
    orientation, any start, closed rings, repeats, dents, stars."""
    n = int(rng.integers(3, 9))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.005, 0.05)
    v = r * np.stack([np.cos(ang), np.sin(ang)], 1) * rng.uniform(0.8, 1.2, (n, 1)) + rng.uniform(-0.4, 0.4, 2)
    kind = rng.integers(0, 9)
    if kind == 1:  # near-straight vertices, within and beyond the tolerance
        k = int(rng.integers(0, n))
        mid = (v[k] + v[(k + 1) % n]) / 2
        normal = np.array([-(v[(k + 1) % n] - v[k])[1], (v[(k + 1) % n] - v[k])[0]])
        mid = mid + normal / np.linalg.norm(normal) * rng.uniform(-3e-6, 3e-6)
        v = np.insert(v, k + 1, mid, axis=0)
    elif kind == 2:
        v = np.vstack([v, v[:1]])  # closed ring
    elif kind == 3:
        v = np.insert(v, 1, v[1], axis=0)  # repeated vertex
    elif kind == 4:
        v[1] = (v[0] + v[2]) / 2 - 0.3 * (v[1] - (v[0] + v[2]) / 2)  # dent
    elif kind == 5:
        a = np.arange(5) * 4 * np.pi / 5 * rng.choice([1, -1])  # star
        v = r * np.stack([np.cos(a), np.sin(a)], 1)
    elif kind == 6:
        v = np.array([v[0], v[0] + (v[1] - v[0]) * 0.5, v[1]])  # collinear
    elif kind == 7:
        v = np.insert(v, 1, v[1] + rng.uniform(0.1, 0.5) * (v[1] - v[0]), axis=0)  # doubles back on its line
    if rng.random() < 0.5:
        v = v[::-1]
    v = np.roll(v, int(rng.integers(0, len(v))), axis=0)
    return np.round(v, 6) if rng.random() < 0.7 else v


def test_the_compiled_checks_decide_as_numpy_did_bit_for_bit():
    rng = np.random.default_rng(0)
    kinds, dropped = {"ok": 0}, 0
    for _ in range(4000):
        v = random_outline(rng)
        try:
            expected = numpy_as_ccw_convex(v, "object 1")
        except InvalidPolygonError as e:
            with pytest.raises(InvalidPolygonError) as got:
                as_ccw_convex(v, "object 1")
            assert str(got.value) == str(e)
            reason = str(e).split(":")[1][:22]
            kinds[reason] = kinds.get(reason, 0) + 1
            continue
        got = as_ccw_convex(v, "object 1")
        assert got.tobytes() == expected.tobytes() and got.flags.c_contiguous
        kinds["ok"] += 1
        dropped += len(got) < len(v) - (np.allclose(v[0], v[-1]))
    # every path was taken, many times: four refusals, and outlines kept with and without straight vertices
    assert len(kinds) == 5 and min(kinds.values()) >= 100 and dropped >= 50, (kinds, dropped)
