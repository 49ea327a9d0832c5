"""Convex polygons as (n, 2) numpy arrays: validation, orientation, area,
centroid and width. Everything else in mogbench assumes the arrays that come
out of ``as_ccw_convex``: finite, at least 3 vertices, strictly convex, CCW.
"""

from __future__ import annotations

import numpy as np

from mogbench.errors import InvalidPolygonError
from mogbench.geometry.polygon_kernels import COLLINEAR, NOT_CONVEX, REPEATED, WINDS, convex_outline

# Relative tolerance for collinearity and convexity tests: polygons are given
# in metres with sub-micrometre noise at worst.
_EPS = 1e-12


def signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_area(v: np.ndarray) -> float:
    return abs(signed_area(v))


def polygon_centroid(v: np.ndarray) -> np.ndarray:
    """Area centroid of a simple polygon."""
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = cross.sum() / 2
    if abs(a) < _EPS:
        return v.mean(axis=0)
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * a)


STRAIGHT_TOL_M = 1e-6
"""A vertex closer than this to the line through its two neighbours lies on
that line. Scene and record files store coordinates to 1 um, and rounding a
nearly straight vertex can bend it inwards by that much: such a polygon is
still the same convex object, not a concave one."""


def as_ccw_convex(vertices: object, name: str = "polygon") -> np.ndarray:
    """Validate a convex polygon and return it as a CCW float array.

    Accepts either orientation and any starting vertex, and a closed ring
    (the first vertex repeated at the end). Vertices within
    ``STRAIGHT_TOL_M`` of the line through their neighbours are removed, one
    at a time, nearest first (each removal changes its neighbours' lines); one
    that doubles back beyond its neighbours is kept. Raises
    ``InvalidPolygonError`` naming ``name`` when the input has fewer than 3
    vertices, non-finite coordinates, repeated consecutive vertices, zero
    area, or is not convex (a non-convex or self-intersecting outline turns
    both ways; a star turns one way but winds more than once). The checks run
    compiled (``polygon_kernels.convex_outline``); the result is a selection
    of the input's rows.
    """
    try:
        v = np.array(vertices, dtype=float)
    except (TypeError, ValueError) as e:
        raise InvalidPolygonError(f"{name}: vertices are not an array of numbers ({e})") from None
    if v.ndim != 2 or v.shape[1] != 2:
        raise InvalidPolygonError(f"{name}: vertices must be a list of [x, y] pairs, got shape {v.shape}")
    if len(v) < 3:
        raise InvalidPolygonError(f"{name}: needs at least 3 vertices, got {len(v)}")
    if not np.all(np.isfinite(v)):
        raise InvalidPolygonError(f"{name}: vertices contain NaN or infinite coordinates")
    status, keep, reverse, turning = convex_outline(np.ascontiguousarray(v), _EPS, STRAIGHT_TOL_M)
    if status == REPEATED:
        raise InvalidPolygonError(f"{name}: has repeated consecutive vertices")
    if status == COLLINEAR:
        raise InvalidPolygonError(f"{name}: all vertices are collinear (zero area)")
    if status == NOT_CONVEX:
        raise InvalidPolygonError(f"{name}: polygon is not convex (or is self-intersecting)")
    if status == WINDS:
        raise InvalidPolygonError(f"{name}: polygon is self-intersecting (winds {turning / (2 * np.pi):.0f} times)")
    v = v[keep]
    return np.ascontiguousarray(v[::-1] if reverse else v)


def edge_normals(v: np.ndarray) -> np.ndarray:
    """Outward unit normals of the edges v[k] -> v[k+1] of a CCW polygon."""
    e = np.roll(v, -1, axis=0) - v
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def width_along(v: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Extent of the polygon along each unit direction, (m, 2) -> (m,)."""
    s = directions @ v.T
    return s.max(axis=1) - s.min(axis=1)


def min_width(v: np.ndarray) -> float:
    """Minimum width of a convex polygon. It is attained with one side of the
    caliper flush with an edge, so the edge normals suffice."""
    return float(width_along(v, edge_normals(v)).min())


def rotate(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return v @ np.array([[c, s], [-s, c]])


def pad_vertices(polygons: list[np.ndarray], n_max: int) -> np.ndarray:
    """Stack polygons into an (n, n_max, 2) array, padding each with copies of
    its last vertex (the paper's padding rule, Sec. VII-C). A repeated vertex
    is a zero-length edge, which leaves areas, extents and hulls unchanged."""
    out = np.empty((len(polygons), n_max, 2))
    for k, v in enumerate(polygons):
        if len(v) > n_max:
            raise InvalidPolygonError(f"polygon {k} has {len(v)} vertices, more than the maximum {n_max}")
        out[k, : len(v)] = v
        out[k, len(v) :] = v[-1]
    return out
