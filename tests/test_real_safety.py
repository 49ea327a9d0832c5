"""Waypoint refusals (never clipping), the pick-cycle geometry, and the RTDE state monitor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mogbench.backends.real.config import example_cell_config, parse_cell_config
from mogbench.backends.real.frames import (
    TableInBase,
    closing_axis_of_pose,
    rotvec_to_matrix,
    tool_down_rotvec,
    tool_pose,
    tool_yaw_for_grasp,
)
from mogbench.backends.real.pick_cycle import plan_pick_cycle
from mogbench.backends.real.safety import (
    ConnectionLost,
    RobotStateMonitor,
    RobotStopped,
    Waypoint,
    WaypointRefused,
    check_waypoint,
)
from mogbench.grasp import Grasp

CFG = parse_cell_config(example_cell_config(), "cell.toml")
S = CFG.safety


def wp(xyz, yaw=0.0, motion="moveL", v=0.1, a=0.3, name="t") -> Waypoint:
    return Waypoint(name, tool_pose(np.asarray(xyz, float), yaw), motion, v, a)


def test_inside_waypoint_passes_and_each_bound_refuses():
    check_waypoint(wp([0.0, 0.4, 0.1]), S)
    for k, (lo, hi) in enumerate(zip(S.workspace.lo, S.workspace.hi)):
        for bad in (lo - 1e-4, hi + 1e-4):
            p = [0.0, 0.4, 0.1]
            p[k] = bad
            w = wp(p)
            before = w.pose.copy()
            with pytest.raises(WaypointRefused, match=f"{'xyz'[k]} = .* outside the workspace bounds"):
                check_waypoint(w, S)
            np.testing.assert_array_equal(w.pose, before)  # refused, not clipped


def test_z_floor_tilt_and_limits_refuse():
    with pytest.raises(WaypointRefused, match="below the z floor"):
        check_waypoint(wp([0.0, 0.4, S.z_floor - 1e-4]), S)
    tilted = Waypoint("tilt", np.array([0.0, 0.4, 0.1, 0.0, 0.0, 0.0]), "moveL", 0.1, 0.3)  # tool z up
    with pytest.raises(WaypointRefused, match="tilted"):
        check_waypoint(tilted, S)
    with pytest.raises(WaypointRefused, match="speed 0.3 m/s exceeds the limit 0.25"):
        check_waypoint(wp([0.0, 0.4, 0.1], v=0.3), S)
    with pytest.raises(WaypointRefused, match="acceleration"):
        check_waypoint(wp([0.0, 0.4, 0.1], a=0.6), S)
    with pytest.raises(WaypointRefused, match="rad/s exceeds"):
        check_waypoint(wp([0.0, 0.4, 0.1], motion="moveJ", v=1.5), S)
    with pytest.raises(WaypointRefused, match="finite"):
        check_waypoint(wp([0.0, float("nan"), 0.1]), S)


def test_tool_down_rotation_and_closing_axis():
    for yaw in np.linspace(-3, 3, 13):
        R = rotvec_to_matrix(tool_down_rotvec(yaw))
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-12)
        np.testing.assert_allclose(R[:, 0], [math.cos(yaw), math.sin(yaw), 0], atol=1e-12)
    frame = TableInBase(0.1, 0.5, 0.02, math.radians(30))
    for axis in ("x", "y"):
        for theta in np.linspace(-1.5, 1.5, 7):
            yaw = tool_yaw_for_grasp(theta, frame, axis, neutral_yaw=0.2)
            assert abs(yaw - 0.2) <= math.pi / 2 + 1e-9  # wrist kept near neutral
            back = closing_axis_of_pose(tool_pose(np.zeros(3), yaw), frame, axis)
            # Same line as theta (up to the half-turn symmetry of a parallel-jaw grasp).
            assert abs(math.sin(back - theta)) < 1e-9


def test_pick_cycle_heights_and_frame():
    frame = TableInBase(0.0, 0.45, 0.01, 0.0)
    c = plan_pick_cycle(Grasp(0.1, -0.05, 0.4), CFG, frame)
    names = [w.name for w in c.waypoints]
    assert names == ["above grasp", "grasp", "lift", "over box", "observe"]
    np.testing.assert_allclose(c.down.pose[:3], [0.1, 0.40, 0.01 + CFG.motion.grasp_height])
    np.testing.assert_allclose(c.above.pose[:2], c.down.pose[:2])
    assert c.above.pose[2] == pytest.approx(0.01 + CFG.motion.approach_height)
    np.testing.assert_allclose(c.over_box.pose[:3], CFG.box.release_position)
    np.testing.assert_allclose(c.over_box.pose[3:], c.down.pose[3:])  # no wrist turn while carrying
    assert abs(math.sin(closing_axis_of_pose(c.down.pose, frame, "y") - 0.4)) < 1e-9


def test_cycle_outside_envelope_is_refused_whole():
    frame = TableInBase(0.0, 0.45, 0.0, 0.0)
    with pytest.raises(WaypointRefused, match="'above grasp': x = \\+0.6000"):
        plan_pick_cycle(Grasp(0.6, 0.0, 0.0), CFG, frame)
    # A table that the calibration puts too low makes the grasp height go under the floor.
    with pytest.raises(WaypointRefused, match="'grasp'.*z floor"):
        plan_pick_cycle(Grasp(0.0, 0.0, 0.0), CFG, TableInBase(0.0, 0.45, -0.01, 0.0))


class Rx:
    def __init__(self):
        self.t, self.connected, self.p, self.e, self.mode = 0.0, True, False, False, 1

    def isConnected(self):
        return self.connected

    def getTimestamp(self):
        return self.t

    def isProtectiveStopped(self):
        return self.p

    def isEmergencyStopped(self):
        return self.e

    def getSafetyMode(self):
        return self.mode


def test_monitor_detects_frozen_timestamp_stops_and_disconnect():
    now = [0.0]
    rx = Rx()
    m = RobotStateMonitor(rx, stale_timeout_s=0.5, clock=lambda: now[0])
    m.check()
    for _ in range(5):  # live data: timestamp advances with the clock
        now[0] += 0.3
        rx.t += 0.3
        m.check()
    now[0] += 0.4  # frozen, but not yet for long
    m.check()
    now[0] += 0.2
    with pytest.raises(ConnectionLost, match="has not advanced for 0.60 s"):
        m.check()
    rx.t += 0.008
    m.check()  # data flows again
    rx.t -= 1.0
    with pytest.raises(ConnectionLost, match="went backwards"):
        m.check()
    rx.t += 2.0
    rx.p = True
    with pytest.raises(RobotStopped, match="protective stop"):
        m.check()
    rx.p, rx.e = False, True
    with pytest.raises(RobotStopped, match="emergency"):
        m.check()
    rx.e, rx.mode = False, 5
    with pytest.raises(RobotStopped, match="safeguard stop"):
        m.check()
    rx.mode, rx.connected = 2, False
    with pytest.raises(ConnectionLost, match="disconnected"):
        m.check()


def test_wait_live_refuses_a_frozen_link():
    now = [0.0]
    rx = Rx()
    m = RobotStateMonitor(rx, stale_timeout_s=10.0, clock=lambda: now[0])

    def sleep(dt):
        now[0] += dt

    with pytest.raises(ConnectionLost, match="did not advance within"):
        m.wait_live(0.2, sleep=sleep)

    def sleep_live(dt):
        now[0] += dt
        rx.t += dt

    RobotStateMonitor(rx, 10.0, clock=lambda: now[0]).wait_live(0.2, sleep=sleep_live)
