"""UR5 kinematics from its DH parameters: forward kinematics, the geometric
Jacobian and a damped-least-squares inverse kinematics for the flange.

The MJCF model in ``assets/ur5_robotiq`` is built so that its kinematics equal
these (``tests/test_ur5_model.py`` checks it), so a joint vector solved here
is the joint vector the simulated servos track.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mogbench.errors import MogbenchError

# Universal Robots, "Parameters for calculations of kinematics and dynamics" (UR5, CB3).
DH_D = np.array([0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823])
DH_A = np.array([0.0, -0.425, -0.39225, 0.0, 0.0, 0.0])
DH_ALPHA = np.array([math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0])
# UR5 user manual, technical specifications: +-360 deg on every joint, 180 deg/s.
JOINT_LIMIT = 2 * math.pi
JOINT_SPEED_LIMIT = math.pi


class IKError(MogbenchError, RuntimeError):
    """No joint configuration reaches the requested flange pose."""


class Pose(NamedTuple):
    pos: np.ndarray
    """(3,) [m]"""
    rot: np.ndarray
    """(3, 3) rotation matrix, columns are the frame's axes."""


def dh_frames(q: np.ndarray) -> list[np.ndarray]:
    """The 4x4 DH frames 0..6 in the base frame for joint vector q."""
    frames = [np.eye(4)]
    t = np.eye(4)
    for i in range(6):
        ct, st = math.cos(q[i]), math.sin(q[i])
        ca, sa = math.cos(DH_ALPHA[i]), math.sin(DH_ALPHA[i])
        a = np.array(
            [
                [ct, -st * ca, st * sa, DH_A[i] * ct],
                [st, ct * ca, -ct * sa, DH_A[i] * st],
                [0.0, sa, ca, DH_D[i]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        t = t @ a
        frames.append(t)
    return frames


def forward_kinematics(q: np.ndarray) -> Pose:
    """Flange pose (DH frame 6) in the base frame."""
    t = dh_frames(np.asarray(q, float))[-1]
    return Pose(t[:3, 3].copy(), t[:3, :3].copy())


def jacobian(frames: list[np.ndarray]) -> np.ndarray:
    """(6, 6) geometric Jacobian of the flange [linear; angular] in the base frame."""
    stack = np.stack(frames[:6])
    z = stack[:, :3, 2]
    r = frames[-1][:3, 3] - stack[:, :3, 3]
    jac = np.empty((6, 6))
    # z x r, written out: np.cross costs more than the whole FK at this size
    jac[0] = z[:, 1] * r[:, 2] - z[:, 2] * r[:, 1]
    jac[1] = z[:, 2] * r[:, 0] - z[:, 0] * r[:, 2]
    jac[2] = z[:, 0] * r[:, 1] - z[:, 1] * r[:, 0]
    jac[3:] = z.T
    return jac


def _rotation_error(r_target: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Axis-angle vector taking r to r_target, in the base frame."""
    e = r_target @ r.T
    angle = math.acos(max(-1.0, min(1.0, (np.trace(e) - 1) / 2)))
    v = np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])
    if angle < 1e-9:
        return 0.5 * v
    s = math.sin(angle)
    if s < 1e-6:  # near pi: use the diagonal to find the axis
        axis = np.sqrt(np.maximum((np.diag(e) + 1) / 2, 0.0))
        axis = axis * np.sign(np.where(v == 0, 1.0, v))
        return angle * axis / max(np.linalg.norm(axis), 1e-12)
    return angle * v / (2 * s)


def solve_ik(
    target: Pose,
    q_seed: np.ndarray,
    pos_tol: float = 1e-5,
    rot_tol: float = 1e-4,
    max_iter: int = 100,
    damping: float = 1e-3,
) -> np.ndarray:
    """Flange pose -> joint vector near ``q_seed`` (damped least squares).

    Staying near the seed is what keeps the arm in one branch (elbow up,
    wrist down) through a pick. Raises ``IKError`` when the pose is out of
    reach, or the solution leaves the joint ranges.
    """
    q = np.array(q_seed, float)
    for _ in range(max_iter):
        frames = dh_frames(q)
        t = frames[-1]
        err = np.concatenate([target.pos - t[:3, 3], _rotation_error(target.rot, t[:3, :3])])
        if np.linalg.norm(err[:3]) < pos_tol and np.linalg.norm(err[3:]) < rot_tol:
            if np.any(np.abs(q) > JOINT_LIMIT):
                raise IKError(f"IK solution leaves the joint range (q = {np.round(q, 3).tolist()})")
            return q
        jac = jacobian(frames)
        step = jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(6), err)
        # limit the step so that the linearisation stays valid far from the target
        norm = np.linalg.norm(step)
        if norm > 0.5:
            step *= 0.5 / norm
        q = q + step
    reach = np.linalg.norm(target.pos[:2])
    raise IKError(
        f"IK did not converge for flange position {np.round(target.pos, 4).tolist()} "
        f"(base frame, {reach:.3f} m from the base axis): out of reach or singular"
    )


def top_down_rotation(theta: float) -> np.ndarray:
    """Flange orientation with the tool z axis pointing down and the jaws'
    closing axis (tool x) along world angle ``theta``."""
    c, s = math.cos(theta), math.sin(theta)
    x = np.array([c, s, 0.0])
    z = np.array([0.0, 0.0, -1.0])
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)
