"""The force-controlled 2F-85 (issue #11, item 1): it closes at the set speed
until it stalls, then holds the set force whatever the width, and reports
gOBJ as the real gripper does. Forces are read from MuJoCo's contacts."""

import mujoco
import numpy as np
import pytest

from mogbench.backends.base import Uncertainty
from mogbench.backends.mujoco import pick as P
from mogbench.backends.mujoco.backend import MujocoBackend
from mogbench.backends.mujoco.gripper_control import GripperController, GripperRequest, ObjectStatus
from mogbench.backends.mujoco.trajectory import hold, move_linear
from mogbench.backends.mujoco.world import GRASP_TIMESTEP
from mogbench.errors import ConfigError
from mogbench.scene.format import Scene, SceneObject

CX, CY = 0.05, 0.05


def lowered_cell(width: float | None, force: float, speed: float = 0.1):
    """The arm lowered over a heavy block of ``width`` along the closing axis
    (or over nothing), jaws open."""
    from mogbench.backends.mujoco.timing import DEFAULT_TIME_MODEL

    w = 0.02 if width is None else width
    v = np.array([[CX - w / 2, CY - 0.01], [CX + w / 2, CY - 0.01], [CX + w / 2, CY + 0.01], [CX - w / 2, CY + 0.01]])
    if width is None:
        v = v + [0.0, 0.2]  # far from the jaws
    tm = DEFAULT_TIME_MODEL.__class__(**{**DEFAULT_TIME_MODEL.__dict__, "gripper_close_speed": speed})
    b = MujocoBackend(uncertainty=Uncertainty.none(), grip_force=force, time_model=tm)
    b.reset(Scene((SceneObject(0, v, 0.02, 0.5),)), np.random.default_rng(0))
    cell = b.cell
    q0 = cell.ref_q()
    theta = P.choose_theta(q0, 0.0)
    above = P.flange_pose(cell.base_xy, CX, CY, theta, cell.tm.pregrasp_height)
    at = P.flange_pose(cell.base_xy, CX, CY, theta, cell.tm.grasp_clearance)
    dt = cell.model.opt.timestep
    to_above = move_linear(q0, P.forward_kinematics(q0), above, cell.tm.transit_limits(), dt, P.TRANSIT_SPACING)
    desc = move_linear(to_above.q_end, above, at, cell.tm.approach_limits(), dt)
    cell.run("transit", to_above)
    cell.run("descent", desc)
    return b, cell, desc.q_end


def pad_forces(b) -> tuple[float, float]:
    m, d = b.model, b.data
    pads = [m.geom("left_pad").id, m.geom("right_pad").id]
    tot, f = [0.0, 0.0], np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        for k, g in enumerate(pads):
            if g in (c.geom1, c.geom2):
                mujoco.mj_contactForce(m, d, i, f)
                tot[k] += f[0]
    return tot[0], tot[1]


@pytest.mark.parametrize("width", [0.010, 0.030, 0.050, 0.080])
@pytest.mark.parametrize("force", [20.0, 60.0, 235.0])
def test_pad_force_is_the_setting_at_any_width(width, force):
    b, cell, q = lowered_cell(width, force)
    with cell.timestep(GRASP_TIMESTEP) as fine:
        cell.run("closing", hold(q, 1.2, fine), cell.request(0.085, cell.tm.gripper_close_speed))
        left, right = pad_forces(b)
        status = cell.gripper_status()
    assert left == pytest.approx(force, rel=0.1) and right == pytest.approx(force, rel=0.1)
    assert status is ObjectStatus.STOPPED_CLOSING
    assert cell.opening() == pytest.approx(width, abs=0.001)


@pytest.mark.parametrize("speed", [0.02, 0.15])
def test_jaws_close_at_the_set_speed_and_report_no_object(speed):
    b, cell, q = lowered_cell(None, 60.0, speed)
    with cell.timestep(GRASP_TIMESTEP) as fine:
        cell.command_gripper(cell.request(0.085, speed))
        cell.run("closing", hold(q, 0.2, fine))  # accelerate
        c0, t0 = cell.closure(), float(b.data.time)
        cell.run("closing", hold(q, 0.1, fine))
        rate = (cell.closure() - c0) / (float(b.data.time) - t0)
        assert rate == pytest.approx(speed, rel=0.1)
        assert cell.gripper_status() is ObjectStatus.MOVING
        cell.run("closing", hold(q, 0.085 / speed + 0.3, fine))
        assert cell.gripper_status() is ObjectStatus.AT_POSITION
        assert cell.opening() < 0.001


def test_opening_stopped_by_an_object_reports_it():
    ctl = GripperController(GripperRequest(0.0, 0.1, 60.0))
    assert ctl.status(0.03, 0.0) is ObjectStatus.STOPPED_OPENING
    assert ctl.status(0.03, -0.1) is ObjectStatus.MOVING
    assert ctl.status(0.0002, 0.0) is ObjectStatus.AT_POSITION


def test_the_drive_never_exceeds_the_requested_force():
    ctl = GripperController(GripperRequest(0.085, 0.1, 40.0))
    forces = [ctl.actuate(0.02, 0.0, 0.001) for _ in range(500)]  # stalled
    assert max(forces) == pytest.approx(40.0) and min(forces) > 0
    assert abs(ctl.actuate(0.02, 1.0, 0.001)) <= 40.0  # overspeed: brakes, within the limit


@pytest.mark.parametrize("closure,speed,force,what", [
    (0.0, 0.1, 19.0, "grip force"), (0.0, 0.1, 236.0, "grip force"),
    (0.0, 0.01, 60.0, "gripper speed"), (0.0, 0.2, 60.0, "gripper speed"), (0.09, 0.1, 60.0, "closure"),
])
def test_requests_outside_the_ranges_are_refused(closure, speed, force, what):
    with pytest.raises(ConfigError, match=what):
        GripperRequest.make(closure, speed, force)
