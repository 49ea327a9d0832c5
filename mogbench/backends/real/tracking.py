"""Object identity across images. A camera sees outlines, not ids: the cell
keeps ids by pairing each new image's objects with the previous ones
(Hungarian assignment on centroid distance, gated, with a shape check), so
that "what was picked" is the set of objects that vanished from the table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from mogbench.geometry.polygon import polygon_area
from mogbench.state import ObjectState, State

# An object that moved farther than this between images is taken as gone (and any new outline as new).
DEFAULT_GATE_M = 0.03
# Outlines whose areas differ by more than this factor are not the same object.
MAX_AREA_RATIO = 1.5
# Nor are outlines whose compactness (perimeter^2 / area) differs by more than
# this factor: it tells a triangle (>= 20.8) from a square (16) or an octagon
# (13.3) of similar area, which the area check alone paired after a push left
# one beside the other's old place.
MAX_COMPACTNESS_RATIO = 1.15


def _compactness(v: np.ndarray) -> float:
    perimeter = float(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum())
    return perimeter**2 / max(polygon_area(v), 1e-12)


def _ratio(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.maximum(a[:, None], b[None, :]) / np.maximum(np.minimum(a[:, None], b[None, :]), 1e-12)


@dataclass(frozen=True)
class Tracked:
    state: State
    """The new image's objects, carrying the previous ids where paired."""
    vanished: tuple[int, ...]
    """Previous ids with no partner in the new image."""
    appeared: tuple[int, ...]
    """Ids given to new outlines with no previous partner."""
    moved_m: dict[int, float]
    """Centroid displacement of each paired object [m]."""


def track(prev: State, new: State, next_id: int, gate_m: float = DEFAULT_GATE_M) -> Tracked:
    pc, nc = prev.centroids(), new.centroids()
    pairs: dict[int, int] = {}
    if len(pc) and len(nc):
        cost = np.linalg.norm(nc[:, None, :] - pc[None, :, :], axis=2)
        area = _ratio(*(np.array([polygon_area(o.vertices) for o in s.objects]) for s in (new, prev)))
        shape = _ratio(*(np.array([_compactness(o.vertices) for o in s.objects]) for s in (new, prev)))
        big = 1e6
        cost = np.where((cost <= gate_m) & (area <= MAX_AREA_RATIO) & (shape <= MAX_COMPACTNESS_RATIO), cost, big)
        rows, cols = linear_sum_assignment(cost)
        pairs = {int(i): int(j) for i, j in zip(rows, cols) if cost[i, j] < big}
    objects: list[ObjectState] = []
    appeared: list[int] = []
    moved: dict[int, float] = {}
    for i, o in enumerate(new.objects):
        if i in pairs:
            oid = prev.objects[pairs[i]].id
            moved[oid] = float(np.linalg.norm(nc[i] - pc[pairs[i]]))
        else:
            oid = next_id
            next_id += 1
            appeared.append(oid)
        objects.append(ObjectState(oid, o.vertices))
    kept = {prev.objects[j].id for j in pairs.values()}
    vanished = tuple(o.id for o in prev.objects if o.id not in kept)
    return Tracked(State(tuple(objects)), vanished, tuple(appeared), moved)
