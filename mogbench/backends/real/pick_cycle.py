"""The waypoints of one pick (paper Sec. VII-A): above the grasp with the jaws
open, down to just above the table, close, lift, over the box, open, and back
to the observation pose out of the camera's view.

All waypoints of a cycle are built and checked before the first is sent, so
a refusal never leaves the arm half-way through a pick holding objects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mogbench.backends.real.config import CellConfig
from mogbench.backends.real.frames import TableInBase, tool_pose, tool_yaw_for_grasp
from mogbench.backends.real.safety import Waypoint, check_waypoint
from mogbench.grasp import Grasp


@dataclass(frozen=True)
class PickCycle:
    grasp: Grasp
    yaw: float
    """Tool yaw in the base frame [rad]."""
    above: Waypoint
    down: Waypoint
    lift: Waypoint
    over_box: Waypoint
    observe: Waypoint

    @property
    def waypoints(self) -> tuple[Waypoint, ...]:
        return (self.above, self.down, self.lift, self.over_box, self.observe)


def _wp(name: str, xyz: np.ndarray, yaw: float, motion: str, cfg: CellConfig, near_table: bool = False) -> Waypoint:
    m = cfg.motion
    if motion == "moveL":
        v, a = (m.approach_speed, m.approach_acceleration) if near_table else (m.tool_speed, m.tool_acceleration)
    else:
        v, a = m.joint_speed, m.joint_acceleration
    return Waypoint(name, tool_pose(xyz, yaw), motion, v, a)


def observe_waypoint(cfg: CellConfig) -> Waypoint:
    return _wp("observe", np.asarray(cfg.motion.observe_position), math.radians(cfg.motion.wrist_neutral_yaw_deg), cfg.motion.transit, cfg)


def plan_pick_cycle(grasp: Grasp, cfg: CellConfig, frame: TableInBase) -> PickCycle:
    """Build and check every waypoint; raises WaypointRefused, sending nothing, if any is outside."""
    neutral = math.radians(cfg.motion.wrist_neutral_yaw_deg)
    yaw = tool_yaw_for_grasp(grasp.theta, frame, cfg.gripper.closing_axis, neutral)
    xy = frame.to_base(np.array([grasp.x, grasp.y]))[0]
    m = cfg.motion

    def at(h: float) -> np.ndarray:
        return np.array([xy[0], xy[1], frame.z + h])

    cycle = PickCycle(
        grasp=grasp,
        yaw=yaw,
        above=_wp("above grasp", at(m.approach_height), yaw, m.transit, cfg),
        down=_wp("grasp", at(m.grasp_height), yaw, "moveL", cfg, near_table=True),
        lift=_wp("lift", at(m.lift_height), yaw, "moveL", cfg, near_table=True),
        # Keep the tool's yaw while carrying: no wrist turn with objects between the jaws.
        over_box=_wp("over box", np.asarray(cfg.box.release_position), yaw, m.transit, cfg),
        observe=observe_waypoint(cfg),
    )
    for wp in cycle.waypoints:
        check_waypoint(wp, cfg.safety)
    return cycle
