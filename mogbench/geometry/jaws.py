"""Polygons seen from a parallel-jaw grasp, vectorised over candidates and
Monte-Carlo samples.

In the grasp frame of u = (x, y, theta), a point has coordinate ``u`` along
the closing axis and ``w`` along the jaw. The region between the open jaws
is S = {|u| <= opening/2, |w| <= pad_width/2}; each jaw occupies
opening/2 <= |u| <= opening/2 + finger_thickness in the same band of w.

Everything here reduces to one primitive: the extent along u of a convex
polygon clipped to the band |w| <= pad_width/2 (``band_extents``). The
clipped polygon is convex, so it meets a u-interval of the band exactly when
its u-extent does -- which answers jaw collisions, the intersection-area
condition A_i(0) > 0 and the multi-object grasp diameter h_0 without
building any polygon.
"""

from __future__ import annotations

import numpy as np

from mogbench.geometry.jaws_kernels import jaw_pair_hits


def to_grasp_frame(
    vertices: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates (u, w) of ``vertices`` (V, ..., 2) in the frames of grasps
    whose x, y, theta broadcast against vertices[0, ..., 0].

    The vertex axis comes first throughout this module: reductions over a
    short trailing axis are an order of magnitude slower in numpy than
    element-wise minima across a leading one."""
    c, s = np.cos(theta), np.sin(theta)
    dx = vertices[..., 0] - x
    dy = vertices[..., 1] - y
    return dx * c + dy * s, -dx * s + dy * c


def band_extents(u: np.ndarray, w: np.ndarray, half_band: float) -> tuple[np.ndarray, np.ndarray]:
    """u-extent (lo, hi) of each closed polygon, vertices along axis 0,
    clipped to the band |w| <= half_band.

    lo = +inf and hi = -inf where the polygon misses the band's interior."""
    inf = np.inf
    inside = np.abs(w) <= half_band
    lo = np.where(inside, u, inf).min(axis=0)
    hi = np.where(inside, u, -inf).max(axis=0)
    u1 = np.roll(u, -1, axis=0)
    w1 = np.roll(w, -1, axis=0)
    dw = w1 - w
    du = u1 - u
    with np.errstate(divide="ignore", invalid="ignore"):
        for line in (half_band, -half_band):
            crosses = (w - line) * (w1 - line) < 0  # strictly: dw != 0 follows
            uc = u + (line - w) / dw * du
            lo = np.minimum(lo, np.where(crosses, uc, inf).min(axis=0))
            hi = np.maximum(hi, np.where(crosses, uc, -inf).max(axis=0))
    # A polygon that only grazes the band edge has no area inside it.
    grazes = (w.max(axis=0) <= -half_band) | (w.min(axis=0) >= half_band)
    lo = np.where(grazes, inf, lo)
    hi = np.where(grazes, -inf, hi)
    return lo, hi


def chord_extents(u: np.ndarray, w: np.ndarray, level: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """u-extent (lo, hi) of the chord cut by the line w = level from each
    closed polygon (vertices along axis 0); lo > hi where the line misses.
    ``level`` broadcasts against the polygons' batch shape."""
    inf = np.inf
    u1 = np.roll(u, -1, axis=0)
    a = w - level
    a1 = np.roll(a, -1, axis=0)
    crosses = (a <= 0) != (a1 <= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        uc = u - a * (u1 - u) / (a1 - a)
    lo = np.where(crosses, uc, inf).min(axis=0)
    hi = np.where(crosses, uc, -inf).max(axis=0)
    return lo, hi


def areas_in_jaws(u: np.ndarray, w: np.ndarray, opening: float, pad_width: float) -> np.ndarray:
    """Exact area of each polygon (vertices along axis 0) inside S.

    The area is the integral over w in the pad band of the chord length
    clipped to |u| <= opening/2. That integrand is linear between the
    breakpoints -- the vertices' w, the w where an edge crosses u =
    +-opening/2, and the band edges -- so the midpoint rule on each interval
    between sorted breakpoints is exact (and never samples a discontinuity)."""
    half_u, half_w = opening / 2, pad_width / 2
    u1, w1 = np.roll(u, -1, axis=0), np.roll(w, -1, axis=0)
    breaks = [w]
    with np.errstate(divide="ignore", invalid="ignore"):
        for edge in (half_u, -half_u):
            t = (edge - u) / (u1 - u)
            breaks.append(np.where((t > 0) & (t < 1), w + t * (w1 - w), w))
    band = np.broadcast_to(np.array([-half_w, half_w]).reshape((2,) + (1,) * (u.ndim - 1)), (2,) + u.shape[1:])
    b = np.sort(np.clip(np.concatenate(breaks + [band]), -half_w, half_w), axis=0)
    mid, width = (b[1:] + b[:-1]) / 2, np.diff(b, axis=0)
    lo, hi = chord_extents(u[:, None], w[:, None], mid)
    length = np.minimum(hi, half_u) - np.maximum(lo, -half_u)
    return (np.clip(length, 0.0, None) * width).sum(axis=0)


def jaw_collisions(
    vertices: np.ndarray, cands: np.ndarray, opening: float, pad_width: float, finger_thickness: float
) -> np.ndarray:
    """(K,) True where either open jaw of candidate k overlaps any polygon.

    ``vertices``: (N, V, 2) padded polygons of every object on the table;
    ``cands``: (K, 3) rows [x, y, theta]."""
    if len(vertices) == 0 or len(cands) == 0:
        return np.zeros(len(cands), dtype=bool)
    # Broad phase: a jaw can only touch objects whose bounding circle meets
    # the jaw's; the exact test -- the jaw's u-interval against the object's
    # extent in the band -- runs on those (candidate, object) pairs only,
    # compiled (``jaws_kernels.jaw_pair_hits``).
    centre = vertices.mean(axis=1)  # (N, 2)
    radius = np.linalg.norm(vertices - centre[:, None], axis=2).max(axis=1)
    cos_t, sin_t = np.cos(cands[:, 2]), np.sin(cands[:, 2])
    axis = np.stack([cos_t, sin_t], axis=1)
    offset = opening / 2 + finger_thickness / 2
    jaw_r = np.hypot(finger_thickness, pad_width) / 2
    hit = np.zeros(len(cands), dtype=bool)
    polys, grasps = np.ascontiguousarray(vertices, dtype=float), np.ascontiguousarray(cands, dtype=float)
    for sign in (1.0, -1.0):
        jaw = cands[:, :2] + sign * offset * axis  # (K, 2)
        dist = np.linalg.norm(jaw[:, None] - centre[None], axis=2)
        kk, nn = np.nonzero(dist <= radius[None] + jaw_r)
        if len(kk) == 0:
            continue
        pair_hit = jaw_pair_hits(polys, grasps, cos_t, sin_t, kk, nn, sign, opening, pad_width, finger_thickness)
        hit[kk[pair_hit]] = True
    return hit


def band_area_fractions(u: np.ndarray, w: np.ndarray, pad_width: float) -> np.ndarray:
    """Fraction of each polygon's area (vertices along axis 0, in a grasp's
    frame) inside the pad band |w| <= pad_width / 2, over the whole length of
    the band: how much of an object the pads can squeeze at all, whatever the
    opening. The planner's condition A_i > 0 accepts any sliver of it; a prism
    held by a sliver turns out of the grasp."""
    span = 2.0 * float(np.abs(u).max()) + 1.0  # an opening no polygon reaches past
    inside = areas_in_jaws(u, w, span, pad_width)
    u1, w1 = np.roll(u, -1, axis=0), np.roll(w, -1, axis=0)
    total = np.abs((u * w1 - u1 * w).sum(axis=0)) / 2
    return np.where(total > 0, inside / np.where(total > 0, total, 1.0), 0.0)


def in_band_area_fraction(vertices_list: list[np.ndarray], grasp: tuple[float, float, float],
                          pad_width: float) -> np.ndarray:
    """``band_area_fractions`` of a list of outlines (world frame) at ``grasp`` = (x, y, theta)."""
    from mogbench.geometry.polygon import pad_vertices

    if len(vertices_list) == 0:
        return np.zeros(0)
    polys = [np.asarray(v, float) for v in vertices_list]
    v = pad_vertices(polys, max(len(p) for p in polys)).transpose(1, 0, 2)
    x, y, theta = (float(g) for g in grasp)
    u, w = to_grasp_frame(v, np.float64(x), np.float64(y), np.float64(theta))
    return band_area_fractions(u, w, pad_width)
