"""The two frames of the physical cell and the top-down tool pose.

The *table frame* is mogbench's world frame (``mogbench.scene.format``): the
planner's grasps and states live in it. The *base frame* is the UR
controller's: every pose sent to the robot is in it, as
``[x, y, z, rx, ry, rz]`` with a rotation vector, the convention of
``ur_rtde``. The calibration gives the planar rigid transform between them
and the height of the table top in the base frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mogbench.scene.format import ROBOT_BASE_XY


@dataclass(frozen=True)
class TableInBase:
    """Pose of the table frame in the base frame: origin (x, y, z) and yaw about z."""

    x: float
    y: float
    z: float
    """Height of the table top in the base frame [m]."""
    yaw: float
    """Angle of the table's +x axis, CCW from the base's +x [rad]."""

    @property
    def rotation(self) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    def to_base(self, xy: np.ndarray) -> np.ndarray:
        """(n, 2) table xy -> (n, 2) base xy."""
        return np.atleast_2d(xy) @ self.rotation.T + np.array([self.x, self.y])

    def to_table(self, xy: np.ndarray) -> np.ndarray:
        """(n, 2) base xy -> (n, 2) table xy."""
        return (np.atleast_2d(xy) - np.array([self.x, self.y])) @ self.rotation

    @staticmethod
    def nominal() -> TableInBase:
        """The scene format's cell: base on the table plane at ROBOT_BASE_XY, axes along the table's."""
        return TableInBase(-ROBOT_BASE_XY[0], -ROBOT_BASE_XY[1], 0.0, 0.0)


def wrap_angle(a: float) -> float:
    """Into [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def tool_down_rotvec(yaw: float) -> np.ndarray:
    """Rotation vector of a tool whose z axis points straight down and whose x
    axis points along ``yaw`` in the base's xy plane.

    That rotation is Rz(yaw) @ Rx(pi), a half turn about the horizontal axis at
    yaw / 2; written in closed form so the pose sent is exact.
    """
    return math.pi * np.array([math.cos(yaw / 2), math.sin(yaw / 2), 0.0])


def rotvec_to_matrix(r: np.ndarray) -> np.ndarray:
    r = np.asarray(r, float)
    angle = float(np.linalg.norm(r))
    if angle < 1e-12:
        return np.eye(3)
    k = r / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def tool_yaw_for_grasp(theta_table: float, frame: TableInBase, closing_axis: str, neutral_yaw: float) -> float:
    """Tool yaw (base frame) that puts the jaws' closing axis along the grasp's theta.

    With the tool pointing down, the tool's x axis is at ``yaw`` and its y axis
    at ``yaw - pi/2`` (the half turn about x flips y). A parallel-jaw grasp is
    symmetric under a half turn, so of the two yaws we pick the one within
    +-90 deg of the wrist's neutral yaw, keeping the wrist from winding up.
    """
    theta_base = theta_table + frame.yaw
    yaw = theta_base if closing_axis == "x" else theta_base + math.pi / 2
    d = (yaw - neutral_yaw + math.pi / 2) % math.pi - math.pi / 2
    return neutral_yaw + d


def closing_axis_of_pose(pose: np.ndarray, frame: TableInBase, closing_axis: str) -> float:
    """Table-frame direction of the closing axis of a base-frame tool pose (the
    inverse of ``tool_yaw_for_grasp``, up to the half-turn symmetry)."""
    R = rotvec_to_matrix(np.asarray(pose[3:6]))
    axis = R[:, 0] if closing_axis == "x" else R[:, 1]
    return wrap_angle(math.atan2(axis[1], axis[0]) - frame.yaw)


def tool_pose(position_base: np.ndarray, yaw: float) -> np.ndarray:
    p = np.asarray(position_base, float)
    return np.concatenate([p[:3], tool_down_rotvec(yaw)])


def orientation_error(pose_a: np.ndarray, pose_b: np.ndarray) -> float:
    """Angle [rad] of the rotation between two poses' orientations."""
    Ra, Rb = rotvec_to_matrix(np.asarray(pose_a)[3:6]), rotvec_to_matrix(np.asarray(pose_b)[3:6])
    c = (np.trace(Ra.T @ Rb) - 1) / 2
    return float(math.acos(max(-1.0, min(1.0, c))))
