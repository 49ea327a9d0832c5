import math

import numpy as np
import pytest

from mogbench.backends.mujoco.kinematics import JOINT_SPEED_LIMIT, forward_kinematics, solve_ik
from mogbench.backends.mujoco.pick import HOME_SEED, flange_pose
from mogbench.backends.mujoco.trajectory import MotionLimits, move_linear, trapezoid


@pytest.mark.parametrize("length,v,a", [(0.5, 0.35, 1.2), (0.01, 0.35, 1.2), (0.147, 0.1, 1.2)])
def test_trapezoid_reaches_the_end_within_limits(length, v, a):
    dt = 0.002
    s, sd = trapezoid(length, v, a, dt)
    assert s[-1] == pytest.approx(length)
    assert sd.max() <= v + 1e-9
    assert np.all(np.diff(s) >= -1e-12)
    assert np.abs(np.diff(sd) / dt).max() <= a * 1.01
    assert sd[-1] == pytest.approx(0.0, abs=1e-9)
    t_min = length / v  # cannot beat constant top speed
    assert len(s) * dt >= t_min


def test_move_linear_follows_the_line_within_joint_limits():
    base = (0.0, -0.45)
    q0 = solve_ik(flange_pose(base, 0.42, -0.5, 0.0, 0.15), HOME_SEED)
    start, end = forward_kinematics(q0), flange_pose(base, -0.2, 0.15, 1.0, 0.15)
    limits = MotionLimits(0.35, 1.2)
    traj = move_linear(q0, start, end, limits, 0.002)
    assert np.abs(traj.qd).max() <= JOINT_SPEED_LIMIT + 1e-6
    np.testing.assert_allclose(forward_kinematics(traj.q_end).pos, end.pos, atol=1e-4)
    # every sample stays near the straight segment, at the commanded height
    u = (end.pos - start.pos) / np.linalg.norm(end.pos - start.pos)
    for q in traj.q[::25]:
        p = forward_kinematics(q).pos - start.pos
        assert np.linalg.norm(p - np.dot(p, u) * u) < 2e-3
    # velocity reference is the derivative of the position reference
    # (up to the slope change at waypoints, where the joints switch segments)
    np.testing.assert_allclose(np.diff(traj.q, axis=0) / 0.002, traj.qd[1:], atol=0.1)
    # the tool does not exceed its speed
    speed = np.linalg.norm(np.diff([forward_kinematics(q).pos for q in traj.q[::5]], axis=0), axis=1) / 0.01
    assert speed.max() <= limits.tool_speed * 1.05
    assert traj.duration > math.dist(start.pos, end.pos) / limits.tool_speed
