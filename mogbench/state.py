"""The state x of the paper (Sec. III-A): the objects on the table, each a
convex polygon given by its vertices in the world (table) frame, in metres.

This is what a planner sees. Whether it is the simulator's true state, a
perturbed copy or the output of perception is decided by the backend, never
by the planner.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from mogbench.geometry.polygon import as_ccw_convex, polygon_centroid


@dataclass(frozen=True)
class ObjectState:
    id: int
    vertices: np.ndarray
    """(n, 2) float array, CCW, world frame [m]. Read-only."""

    def __post_init__(self) -> None:
        v = as_ccw_convex(self.vertices, name=f"object {self.id}")
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    @cached_property
    def centroid(self) -> np.ndarray:
        c = polygon_centroid(self.vertices)
        c.setflags(write=False)
        return c

    @cached_property
    def circumradius(self) -> float:
        """Largest distance from the centroid to a vertex [m]."""
        return float(np.linalg.norm(self.vertices - self.centroid, axis=1).max())

    def to_json(self) -> dict:
        return {"id": int(self.id), "vertices": np.round(self.vertices, 6).tolist()}


@dataclass(frozen=True)
class State:
    objects: tuple[ObjectState, ...]
    _index: dict[int, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", tuple(self.objects))
        index: dict[int, int] = {}
        for k, o in enumerate(self.objects):
            if o.id in index:
                from mogbench.errors import SceneError

                raise SceneError(f"duplicate object id {o.id} in state")
            index[o.id] = k
        object.__setattr__(self, "_index", index)

    def __len__(self) -> int:
        return len(self.objects)

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(o.id for o in self.objects)

    def by_id(self, object_id: int) -> ObjectState:
        return self.objects[self._index[object_id]]

    def centroids(self) -> np.ndarray:
        """(N, 2) array of object centroids, in state order."""
        return self._centroids.copy()

    @cached_property
    def _centroids(self) -> np.ndarray:
        return np.array([o.centroid for o in self.objects]).reshape(-1, 2)

    @cached_property
    def circumradii(self) -> np.ndarray:
        """(N,) each object's circumradius about its centroid, in state order."""
        return np.array([o.circumradius for o in self.objects])

    def subset(self, ids: tuple[int, ...] | list[int]) -> State:
        return State(tuple(self.by_id(i) for i in ids))

    def to_json(self) -> list[dict]:
        return [o.to_json() for o in self.objects]

    @staticmethod
    def from_json(objs: list[dict]) -> State:
        return State(tuple(ObjectState(int(o["id"]), np.asarray(o["vertices"], float)) for o in objs))
