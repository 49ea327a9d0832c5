"""Compiled counterparts of ``geometry.jaws`` for the planner's inner loops:
the u-extent of one polygon clipped to the pad band, and the jaw-collision
test of (candidate, object) pairs. Same expressions, same order, same
precision as the numpy functions (whose docstrings define them), so the
results are identical; tests/test_jaws_kernels.py compares them."""

from __future__ import annotations

import numpy as np

from mogbench.jit import kernel


@kernel("UniTuple(float32, 2)(float32[::1], float32[::1], float32, float32)",
        "UniTuple(float64, 2)(float64[::1], float64[::1], float64, float64)")
def band_extent(u: np.ndarray, w: np.ndarray, half_band: float, inf: float) -> tuple[float, float]:
    """u-extent (lo, hi) of one closed polygon (vertices u[v], w[v]) clipped
    to |w| <= half_band; (inf, -inf) where it misses the band's interior
    (``jaws.band_extents``). Computes in the precision of the arrays, which
    ``half_band`` and ``inf`` must share (float32 kernels pass np.float32)."""
    lo, hi = inf, -inf
    w_min, w_max = w[0], w[0]
    n = len(u)
    for v in range(n):
        wv, uv = w[v], u[v]
        w_min, w_max = min(w_min, wv), max(w_max, wv)
        if abs(wv) <= half_band:
            lo, hi = min(lo, uv), max(hi, uv)
        v1 = v + 1 if v + 1 < n else 0
        for line in (half_band, -half_band):
            if (wv - line) * (w[v1] - line) < 0:  # the edge crosses the band's edge strictly
                uc = uv + (line - wv) / (w[v1] - wv) * (u[v1] - uv)
                lo, hi = min(lo, uc), max(hi, uc)
    if w_max <= -half_band or w_min >= half_band:  # grazes the band: no area inside it
        return inf, -inf
    return lo, hi


@kernel("boolean[::1](float64[:, :, ::1], float64[:, ::1], float64[::1], float64[::1], int64[:], int64[:], "
        "float64, float64, float64, float64)")
def jaw_pair_hits(
    vertices: np.ndarray,
    cands: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    kk: np.ndarray,
    nn: np.ndarray,
    sign: float,
    opening: float,
    pad_width: float,
    finger_thickness: float,
) -> np.ndarray:
    """(P,) whether the jaw on side ``sign`` of candidate kk[p] overlaps
    object nn[p] (``jaws.jaw_collisions``' exact test, float64).

    ``vertices``: (N, V, 2) padded polygons; ``cands``: (K, 3);
    ``cos_t``, ``sin_t``: (K,) of each candidate's theta."""
    n_v = vertices.shape[1]
    u = np.empty(n_v)
    w = np.empty(n_v)
    hit = np.zeros(len(kk), dtype=np.bool_)
    half_open, half_band = opening / 2, pad_width / 2
    for p in range(len(kk)):
        k, o = kk[p], nn[p]
        c, s = cos_t[k], sin_t[k]
        for v in range(n_v):
            dx = vertices[o, v, 0] - cands[k, 0]
            dy = vertices[o, v, 1] - cands[k, 1]
            u[v] = dx * c + dy * s
            w[v] = -dx * s + dy * c
        lo, hi = band_extent(u, w, half_band, np.inf)
        if sign > 0:
            hit[p] = hi > half_open and lo < half_open + finger_thickness
        else:
            hit[p] = lo < -half_open and hi > -half_open - finger_thickness
    return hit
