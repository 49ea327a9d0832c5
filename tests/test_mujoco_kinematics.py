import math

import numpy as np
import pytest

from mogbench.backends.mujoco.kinematics import (
    IKError,
    Pose,
    dh_frames,
    forward_kinematics,
    jacobian,
    solve_ik,
    top_down_rotation,
)
from mogbench.backends.mujoco.pick import HOME_SEED, flange_pose


def test_jacobian_matches_finite_differences():
    q = np.array([0.4, -1.1, 1.3, -1.9, -1.4, 0.7])
    jac = jacobian(dh_frames(q))
    eps = 1e-6
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = eps
        dp = (forward_kinematics(q + dq).pos - forward_kinematics(q - dq).pos) / (2 * eps)
        np.testing.assert_allclose(jac[:3, i], dp, atol=1e-6)


@pytest.mark.parametrize("x,y,theta", [(0, 0, 0), (0.3, 0.22, 1.2), (-0.3, 0.22, -0.7), (-0.3, -0.22, 2.5), (0.42, -0.5, 0.0)])
def test_ik_reaches_top_down_poses_over_the_workspace(x, y, theta):
    target = flange_pose((0.0, -0.45), x, y, theta, 0.003)
    q = solve_ik(target, HOME_SEED)
    got = forward_kinematics(q)
    np.testing.assert_allclose(got.pos, target.pos, atol=2e-5)
    np.testing.assert_allclose(got.rot, target.rot, atol=2e-4)
    # the tool points down and the jaws close along theta
    np.testing.assert_allclose(got.rot[:, 2], [0, 0, -1], atol=1e-4)
    assert math.atan2(got.rot[1, 0], got.rot[0, 0]) == pytest.approx(math.atan2(math.sin(theta), math.cos(theta)), abs=1e-3)


def test_ik_refuses_unreachable_pose():
    with pytest.raises(IKError, match="out of reach"):
        solve_ik(Pose(np.array([1.2, 0.3, 0.2]), top_down_rotation(0.0)), HOME_SEED)


def test_top_down_rotation_is_proper():
    r = top_down_rotation(0.8)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r[:, 0], [math.cos(0.8), math.sin(0.8), 0], atol=1e-12)
