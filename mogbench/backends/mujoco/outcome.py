"""Reading what an attempt did from the simulation state: where each object
is now compared with where it was before the attempt. Nothing here looks at
a plan or a prediction."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from mogbench.scene.format import REACH_MARGIN_M, Workspace

from .world import BOX_CENTRE, BOX_INNER, TABLE_X, TABLE_Y, WorldHandles

PUSH_THRESHOLD_M = 0.005
"""An object still on the table that moved more than this was pushed (Outcome.pushed)."""
TOPPLE_TILT_DEG = 30.0
"""Tilt of an object's extrusion axis beyond which it no longer rests on its base."""
TABLE_AREA = Workspace(TABLE_X, TABLE_Y)
"""The whole table top: what the camera sees and the planner must avoid."""


def reachable_area(workspace: Workspace) -> Workspace:
    """The pick area of a scene: an object beyond it has left the table for the
    benchmark (see ``mogbench.scene.format.REACH_MARGIN_M``)."""
    return workspace.grown(REACH_MARGIN_M)


@dataclass(frozen=True)
class ObjectPlacement:
    """Where every object is, by the simulator's account."""

    pos: np.ndarray
    """(N, 3) body positions, in handles.object_ids order."""
    quat: np.ndarray
    """(N, 4) body orientations (w, x, y, z)."""

    @staticmethod
    def read(data: mujoco.MjData, h: WorldHandles) -> ObjectPlacement:
        bodies = [h.object_body[i] for i in h.object_ids]
        return ObjectPlacement(data.xpos[bodies].copy(), data.xquat[bodies].copy())


def _tilt_cos(quat: np.ndarray) -> np.ndarray:
    """cos of the angle between each body's z axis and world z."""
    w, x, y, _ = quat.T
    return 1 - 2 * (x * x + y * y)


IN_BOX_MAX_Z = 0.14
"""Highest centre [m] of an object counted in the box. Prisms released at
the same spot stack flat, 20 mm each, so the fifth already lies above the
8 cm rim, resting on the pile inside the box: delivered. The bound stays
below any object still between the pads at the box pose (centre >= 0.157 m,
pads 15 cm up)."""


def in_box(pos: np.ndarray) -> np.ndarray:
    """Inside the box footprint, between its floor and IN_BOX_MAX_Z."""
    dx = np.abs(pos[:, 0] - BOX_CENTRE[0])
    dy = np.abs(pos[:, 1] - BOX_CENTRE[1])
    return (dx < BOX_INNER[0] / 2) & (dy < BOX_INNER[1] / 2) & (pos[:, 2] > -0.01) & (pos[:, 2] < IN_BOX_MAX_Z)


def on_table(pos: np.ndarray, heights: np.ndarray, area: Workspace) -> np.ndarray:
    """Resting on the table top within the reachable ``area`` (not in the
    box, not held, not fallen, not pushed out of reach)."""
    inside = area.contains(pos[:, :2])
    # a toppled 20 mm prism can stand on an edge up to its half-diagonal high
    low = (pos[:, 2] > -0.005) & (pos[:, 2] < np.maximum(heights, 0.03) + 0.02)
    return inside & low & ~in_box(pos)


@dataclass(frozen=True)
class Classification:
    in_box: tuple[int, ...]
    left_table: tuple[int, ...]
    pushed: tuple[int, ...]
    toppled: tuple[int, ...]
    on_table: tuple[int, ...]
    elsewhere: tuple[int, ...]
    """Neither in the box nor on the table: still in the gripper, on a box wall, or fallen."""


def classify(before: ObjectPlacement, after: ObjectPlacement, h: WorldHandles, area: Workspace) -> Classification:
    """Compare placements before and after an attempt; objects that were
    already off the table before it are not reported again."""
    ids = np.array(h.object_ids)
    heights = np.array([h.object_height[i] for i in h.object_ids])
    was_table = on_table(before.pos, heights, area)
    now_box = in_box(after.pos) & ~in_box(before.pos)
    now_table = on_table(after.pos, heights, area)
    moved = np.linalg.norm(after.pos[:, :2] - before.pos[:, :2], axis=1) > PUSH_THRESHOLD_M
    tilted = _tilt_cos(after.quat) < math.cos(math.radians(TOPPLE_TILT_DEG))
    left = was_table & ~now_table & ~now_box
    return Classification(
        in_box=tuple(int(i) for i in ids[now_box]),
        left_table=tuple(int(i) for i in ids[left]),
        pushed=tuple(int(i) for i in ids[was_table & now_table & moved]),
        toppled=tuple(int(i) for i in ids[was_table & now_table & tilted]),
        on_table=tuple(int(i) for i in ids[now_table]),
        elsewhere=tuple(int(i) for i in ids[~now_table & ~in_box(after.pos)]),
    )
