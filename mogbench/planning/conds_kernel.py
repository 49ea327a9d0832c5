"""The necessary conditions for many (candidate, Monte-Carlo sample) pairs,
compiled: the inner loops of ``necessary_conds.perturbed_conds_proba``
(``pass_counts``) and of its screen (``screen_mask``).

For each pair it moves the group's polygons by the sample's perturbation,
takes each polygon's u-extent inside the pad band
(``geometry.jaws_kernels.band_extent``), clips it to the opening, and
counts the pair if every object reaches into S and the span h_0 reaches
h*_f (``necessary_conds.conditions_hold``). The arithmetic is float32, in
the order of the numpy formulation's expressions, with the scalars cast to
float32 as numpy casts Python floats against float32 arrays, so the counts
are those of the numpy formulation exactly (tests/test_conds_kernel.py
compares the two).
"""

from __future__ import annotations

import numpy as np

from mogbench.geometry.jaws_kernels import band_extent
from mogbench.jit import kernel


@kernel("int64[::1](float32[:, :, ::1], float32[:, :, ::1], int64[:], int64[:], float32[::1], float32[::1], "
        "float32[::1], float32[::1], float32[:, :, ::1], float32, float32, float32)")
def pass_counts(
    u0: np.ndarray,
    w0: np.ndarray,
    kk: np.ndarray,
    ss: np.ndarray,
    cos_d: np.ndarray,
    sin_d: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    offset: np.ndarray,
    half_band: np.float32,
    half_open: np.float32,
    h_star: np.float32,
) -> np.ndarray:
    """(K,) how many of the pairs (kk[p], ss[p]) satisfy the conditions.

    ``u0``, ``w0``: (V, n_o, K) float32 nominal grasp-frame vertices of each
    candidate; ``cos_d``, ``sin_d``: (S,) of each sample's d_theta;
    ``cos_t``, ``sin_t``: (P,) of each pair's perturbed grasp angle;
    ``offset``: (S, n_o, 2) each object's offset dx_i - du_c."""
    n_v, n_o, k = u0.shape
    counts = np.zeros(k, dtype=np.int64)
    u = np.empty(n_v, dtype=np.float32)
    w = np.empty(n_v, dtype=np.float32)
    inf = np.float32(np.inf)
    for p in range(len(kk)):
        c, s = kk[p], ss[p]
        ct, st, cd, sd = cos_t[p], sin_t[p], cos_d[s], sin_d[s]
        inside, lo_all, hi_all = True, inf, -inf
        for i in range(n_o):
            o0, o1 = offset[s, i, 0], offset[s, i, 1]
            shift_u = o0 * ct + o1 * st
            shift_w = o1 * ct - o0 * st
            for v in range(n_v):
                a, b = u0[v, i, c], w0[v, i, c]
                u[v] = a * cd + b * sd + shift_u
                w[v] = b * cd - a * sd + shift_w
            lo, hi = band_extent(u, w, half_band, inf)
            lo, hi = max(lo, -half_open), min(hi, half_open)
            if not hi > lo:
                inside = False
                break
            lo_all, hi_all = min(lo_all, lo), max(hi_all, hi)
        if inside and hi_all - lo_all >= h_star:
            counts[c] += 1
    return counts


@kernel("boolean[:, ::1](float64[:, ::1], float64[:, ::1], float32[:, ::1], int64[:, ::1], float32[:, ::1], "
        "float32[:, ::1], float32[:, :, ::1], float32, float32, float32)")
def screen_mask(
    centres: np.ndarray,
    cands: np.ndarray,
    table: np.ndarray,
    j: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    offset: np.ndarray,
    half_band: np.float32,
    half_open: np.float32,
    h_star: np.float32,
) -> np.ndarray:
    """(K, S) the screen of ``necessary_conds.screen_samples``, whose
    docstring derives it: False where sample s of candidate k certainly fails.

    ``centres``: (n_o, 2) float64 reference points; ``cands``: (K, 3);
    ``table``: (n_o, M) float32 widened support function at M directions;
    ``j``: (K, S) index of each perturbed angle in the table;
    ``cos_t``, ``sin_t``: (K, S) float32 of the perturbed angles;
    ``offset``: (S, n_o, 2) float32 each object's offset dx_i - du_c."""
    n_o, m = table.shape
    k_n, s_n = j.shape
    q = m // 4
    out = np.zeros((k_n, s_n), dtype=np.bool_)
    for k in range(k_n):
        for s in range(s_n):
            jj, ct, st = j[k, s], cos_t[k, s], sin_t[k, s]
            ok, u_hi_max, u_lo_min = True, -np.float32(np.inf), np.float32(np.inf)
            for i in range(n_o):
                d0 = np.float32(centres[i, 0] - cands[k, 0]) + offset[s, i, 0]
                d1 = np.float32(centres[i, 1] - cands[k, 1]) + offset[s, i, 1]
                u_c = d0 * ct + d1 * st
                w_c = d1 * ct - d0 * st
                u_hi = u_c + table[i, jj]
                u_lo = u_c - table[i, (jj + 2 * q) % m]
                if not (w_c + table[i, (jj + q) % m] > -half_band and w_c - table[i, (jj - q) % m] < half_band
                        and u_hi > -half_open and u_lo < half_open):
                    ok = False
                    break
                u_hi_max, u_lo_min = max(u_hi_max, u_hi), min(u_lo_min, u_lo)
            if ok:
                out[k, s] = min(u_hi_max, half_open) - max(u_lo_min, -half_open) >= h_star
    return out
