"""The checks of ``polygon.as_ccw_convex`` compiled: every state a backend
observes builds an outline per object (58 of them, twice an attempt: the
true state and the perturbed one), and in numpy the checks cost about 0.48 ms
an outline, 6 % of a simulated episode's CPU (17 us compiled).

The kernel decides what numpy decided, with the same expressions in the same
order (the vertices dropped as straight, the orientation, the refusals); the
outline it returns is a selection of the input's rows, so its coordinates are
the input's, bit for bit. tests/test_polygon.py compares it with the numpy
formulation on random, near-straight, closed, reversed and invalid outlines.
"""

from __future__ import annotations

import math

import numpy as np

from mogbench.jit import kernel

OK = 0
REPEATED = 1
"""Two consecutive vertices coincide."""
COLLINEAR = 2
"""Fewer than 3 vertices are left once the straight ones are dropped."""
NOT_CONVEX = 3
"""The outline turns both ways."""
WINDS = 4
"""It turns one way but winds more than once (a star)."""


@kernel("Tuple((int64, int64[::1], boolean, float64))(float64[:, ::1], float64, float64)")
def convex_outline(v: np.ndarray, eps: float, straight_tol: float) -> tuple[int, np.ndarray, bool, float]:
    """(status, the rows kept in order, whether to reverse them, the turning
    angle) for the finite (n, 2) outline ``v`` (n >= 3): a closing vertex equal
    to the first (``np.allclose``) is dropped, then the vertices within
    ``straight_tol`` of their neighbours' line, one at a time, nearest first
    (each removal changes its neighbours' lines); the rest must turn one way
    and wind once."""
    n = v.shape[0]
    # a closed ring: np.allclose(v[0], v[-1]), rtol 1e-5, atol 1e-8
    if (abs(v[0, 0] - v[n - 1, 0]) <= 1e-8 + 1e-5 * abs(v[n - 1, 0])
            and abs(v[0, 1] - v[n - 1, 1]) <= 1e-8 + 1e-5 * abs(v[n - 1, 1])):
        n -= 1
    keep = np.arange(n)
    empty = np.zeros(0, np.int64)
    # repeated consecutive vertices, relative to the largest edge component
    scale = 0.0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        scale = max(scale, abs(v[j, 0] - v[i, 0]), abs(v[j, 1] - v[i, 1]))
    scale = max(scale, eps)
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ex, ey = v[j, 0] - v[i, 0], v[j, 1] - v[i, 1]
        if math.sqrt(ex * ex + ey * ey) < 1e-9 * scale:
            return REPEATED, empty, False, 0.0
    # straight vertices
    while n >= 3:
        best, best_dist = -1, math.inf
        for i in range(n):
            p, c, q = keep[i - 1 if i > 0 else n - 1], keep[i], keep[i + 1 if i + 1 < n else 0]
            cx, cy = v[q, 0] - v[p, 0], v[q, 1] - v[p, 1]
            length = max(math.sqrt(cx * cx + cy * cy), eps)
            ox, oy = v[c, 0] - v[p, 0], v[c, 1] - v[p, 1]
            dist = abs(cx * oy - cy * ox) / length
            along = (ox * cx + oy * cy) / length**2
            # a vertex that doubles back lies "on" its neighbours' line but beyond them: kept
            if dist < straight_tol and along > 0 and along < 1 and dist < best_dist:
                best, best_dist = i, dist
        if best < 0:
            break
        keep = np.concatenate((keep[:best], keep[best + 1:]))
        n -= 1
    if n < 3:
        return COLLINEAR, empty, False, 0.0
    # one way round at every vertex, and the turning angle, which a star
    # (one way round, but more than once) makes a multiple of 2 pi
    pos = neg = 0
    turning = 0.0
    for i in range(n):
        a, b, c = keep[i], keep[i + 1 if i + 1 < n else 0], keep[i + 2 if i + 2 < n else i + 2 - n]
        ex, ey = v[b, 0] - v[a, 0], v[b, 1] - v[a, 1]
        fx, fy = v[c, 0] - v[b, 0], v[c, 1] - v[b, 1]
        cross = ex * fy - ey * fx
        pos += cross > 0
        neg += cross < 0
        turning += math.atan2(cross, ex * fx + ey * fy)
    if pos != n and neg != n:
        return NOT_CONVEX, empty, False, 0.0
    # orientation: the sign of the area (all turns are one way, so it is theirs)
    reverse = neg == n
    if reverse:
        turning = -turning
    if abs(turning - 2 * math.pi) > 1e-6:
        return WINDS, empty, reverse, turning
    return OK, keep, reverse, turning
