"""Perception accuracy: pair recovered objects with the true ones and measure
how well each was recovered (the issue's target: >= 98 % of objects as separate
polygons with the right vertex count, mean vertex error <= 2 mm)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from mogbench.state import State


@dataclass(frozen=True)
class MatchedObject:
    recovered_id: int
    truth_id: int
    centroid_error_m: float
    n_vertices_recovered: int
    n_vertices_truth: int
    vertex_error_m: float | None
    """Mean distance between corresponding vertices (best cyclic alignment);
    None when the vertex counts differ."""

    @property
    def vertex_count_ok(self) -> bool:
        return self.n_vertices_recovered == self.n_vertices_truth


@dataclass(frozen=True)
class PerceptionMatch:
    matched: tuple[MatchedObject, ...]
    unmatched_recovered: tuple[int, ...]
    unmatched_truth: tuple[int, ...]
    n_truth: int

    @property
    def recovered_fraction(self) -> float:
        """True objects recovered as their own polygon with the right vertex count."""
        ok = sum(1 for m in self.matched if m.vertex_count_ok)
        return ok / self.n_truth if self.n_truth else 1.0

    @property
    def mean_vertex_error_m(self) -> float:
        errs = [m.vertex_error_m for m in self.matched if m.vertex_error_m is not None]
        return float(np.mean(errs)) if errs else float("nan")

    def to_json(self) -> dict:
        return {
            "n_truth": self.n_truth,
            "n_recovered": len(self.matched) + len(self.unmatched_recovered),
            "recovered_fraction": round(self.recovered_fraction, 6),
            "mean_vertex_error_mm": round(1000 * self.mean_vertex_error_m, 4),
            "unmatched_truth": list(self.unmatched_truth),
            "unmatched_recovered": list(self.unmatched_recovered),
            "wrong_vertex_count": [m.truth_id for m in self.matched if not m.vertex_count_ok],
        }


def vertex_error(a: np.ndarray, b: np.ndarray) -> float | None:
    """Mean vertex distance of two CCW polygons under the best cyclic shift."""
    if len(a) != len(b):
        return None
    return float(min(np.linalg.norm(np.roll(a, s, axis=0) - b, axis=1).mean() for s in range(len(a))))


def match_to_truth(recovered: State, truth: State, gate_m: float = 0.01) -> PerceptionMatch:
    """One-to-one matching by centroid distance (Hungarian), pairs farther than
    ``gate_m`` apart are not matches. Two objects merged into one polygon leave
    one of them unmatched (and the other usually with the wrong vertex count)."""
    rc, tc = recovered.centroids(), truth.centroids()
    matched: list[MatchedObject] = []
    used_r: set[int] = set()
    used_t: set[int] = set()
    if len(rc) and len(tc):
        cost = np.linalg.norm(rc[:, None, :] - tc[None, :, :], axis=2)
        rows, cols = linear_sum_assignment(cost)
        for i, j in zip(rows, cols):
            if cost[i, j] > gate_m:
                continue
            r, t = recovered.objects[i], truth.objects[j]
            matched.append(
                MatchedObject(r.id, t.id, float(cost[i, j]), len(r.vertices), len(t.vertices), vertex_error(r.vertices, t.vertices))
            )
            used_r.add(r.id)
            used_t.add(t.id)
    return PerceptionMatch(
        matched=tuple(sorted(matched, key=lambda m: m.truth_id)),
        unmatched_recovered=tuple(i for i in recovered.ids if i not in used_r),
        unmatched_truth=tuple(i for i in truth.ids if i not in used_t),
        n_truth=len(truth),
    )
