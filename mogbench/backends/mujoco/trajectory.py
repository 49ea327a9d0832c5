"""Time-parameterised joint trajectories for the UR5: straight tool lines
(like URScript ``movel``) with a trapezoidal speed profile, slowed down where
any joint would exceed its speed or acceleration limit.

A line is solved by inverse kinematics at waypoints every ``WAYPOINT_SPACING``
(warm-started one from the next, which keeps the arm in its branch), and the
joints are interpolated linearly in between; the trajectory is sampled at the
simulation time step so that the servo loop only indexes arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .kinematics import JOINT_SPEED_LIMIT, Pose, solve_ik

WAYPOINT_SPACING = 0.02
"""[m] along the line; also one waypoint per 5 deg of tool rotation. Between
waypoints the joints move linearly; the tool leaves the line by ~0.1 mm."""
TRANSIT_SPACING = 0.05
"""Coarser waypoints for free-space moves high above the table (~1 mm off the line)."""


@dataclass(frozen=True)
class MotionLimits:
    tool_speed: float
    """[m/s]"""
    tool_accel: float
    """[m/s^2]"""
    joint_speed: float = JOINT_SPEED_LIMIT
    """[rad/s], every joint."""
    joint_accel: float = 2 * math.pi
    """[rad/s^2]"""


@dataclass(frozen=True)
class JointTrajectory:
    q: np.ndarray
    """(n, 6) reference joint positions, one row per time step."""
    qd: np.ndarray
    """(n, 6) reference joint velocities."""
    dt: float

    @property
    def duration(self) -> float:
        return len(self.q) * self.dt

    @property
    def q_end(self) -> np.ndarray:
        return self.q[-1]


def trapezoid(length: float, v_max: float, a_max: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples of position s(t) and speed v(t) along a path of ``length``,
    starting and ending at rest, for t = dt, 2 dt, ..., T (T rounded up to a step)."""
    if length <= 0:
        return np.zeros(1), np.zeros(1)
    t_acc = v_max / a_max
    if a_max * t_acc**2 >= length:  # triangle: never reaches v_max
        t_acc = math.sqrt(length / a_max)
        v_max = a_max * t_acc
    t_flat = (length - a_max * t_acc**2) / v_max
    total = 2 * t_acc + t_flat
    n = max(1, math.ceil(total / dt))
    t = np.arange(1, n + 1) * dt * (total / (n * dt))  # stretch so the last sample is exactly T
    s = np.where(
        t < t_acc,
        0.5 * a_max * t**2,
        np.where(
            t < t_acc + t_flat,
            0.5 * a_max * t_acc**2 + v_max * (t - t_acc),
            length - 0.5 * a_max * np.maximum(total - t, 0.0) ** 2,
        ),
    )
    v = np.where(t < t_acc, a_max * t, np.where(t < t_acc + t_flat, v_max, a_max * np.maximum(total - t, 0.0)))
    return np.minimum(s, length), v


def _rotvec(r: np.ndarray) -> np.ndarray:
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2)))
    if angle < 1e-9:
        return np.zeros(3)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return angle * v / (2 * math.sin(angle))


def _rotation(rotvec: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return np.eye(3)
    k = rotvec / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def line_waypoints(
    q_start: np.ndarray, start: Pose, end: Pose, spacing: float = WAYPOINT_SPACING
) -> tuple[np.ndarray, np.ndarray]:
    """IK along the straight line start -> end (rotation interpolated about
    one axis). Returns the path parameter in [0, 1] and the joint waypoints.
    Raises IKError if any waypoint is out of reach."""
    dist = float(np.linalg.norm(end.pos - start.pos))
    rel = _rotvec(end.rot @ start.rot.T)
    n = max(2, math.ceil(dist / spacing), math.ceil(np.linalg.norm(rel) / math.radians(5))) + 1
    s = np.linspace(0.0, 1.0, n)
    qs = np.empty((n, 6))
    qs[0] = q_start
    q = np.asarray(q_start, float)
    for i in range(1, n):
        pose = Pose(start.pos + s[i] * (end.pos - start.pos), _rotation(s[i] * rel) @ start.rot)
        # extrapolating the last two solutions halves the IK iterations
        seed = 2 * qs[i - 1] - qs[i - 2] if i >= 2 else q
        q = solve_ik(pose, seed)
        qs[i] = q
    return s, qs


def time_parameterise(
    s_grid: np.ndarray, q_grid: np.ndarray, length: float, limits: MotionLimits, dt: float
) -> JointTrajectory:
    """Trapezoidal timing of a joint path q(s), s in [0, 1], whose tool path
    is ``length`` long: tool speed and acceleration limits, scaled down until
    no joint exceeds its own."""
    dq_ds = np.abs(np.diff(q_grid, axis=0) / np.diff(s_grid)[:, None]).max()
    sd_max = limits.tool_speed / max(length, 1e-9)
    sdd_max = limits.tool_accel / max(length, 1e-9)
    if dq_ds > 0:
        sd_max = min(sd_max, limits.joint_speed / dq_ds)
        sdd_max = min(sdd_max, limits.joint_accel / dq_ds)
    s, sd = trapezoid(1.0, sd_max, sdd_max, dt)
    q = np.column_stack([np.interp(s, s_grid, q_grid[:, j]) for j in range(6)])
    seg = np.clip(np.searchsorted(s_grid, s, side="right") - 1, 0, len(s_grid) - 2)
    slope = np.diff(q_grid, axis=0) / np.diff(s_grid)[:, None]
    qd = slope[seg] * sd[:, None]
    return JointTrajectory(q, qd, dt)


def move_linear(
    q_start: np.ndarray, start: Pose, end: Pose, limits: MotionLimits, dt: float, spacing: float = WAYPOINT_SPACING
) -> JointTrajectory:
    s, qs = line_waypoints(q_start, start, end, spacing)
    return time_parameterise(s, qs, float(np.linalg.norm(end.pos - start.pos)), limits, dt)


def hold(q: np.ndarray, duration: float, dt: float) -> JointTrajectory:
    n = max(1, math.ceil(duration / dt))
    return JointTrajectory(np.tile(q, (n, 1)), np.zeros((n, 6)), dt)
