"""The arm: the subset of ur_rtde the backend uses, and the one place that sends motion.

``ArmControl`` and ``ArmReceive`` name exactly the ``RTDEControlInterface``
and ``RTDEReceiveInterface`` methods used, with ur_rtde's own names and
signatures, so the library's objects satisfy them as they are and a stand-in
(the dry run, the digital twin, a test fake) must speak the same interface.

``ArmDriver`` sends one checked waypoint at a time, asynchronously, and polls
the robot until it arrives: that keeps the loop in Python, so a protective
stop, a frozen RTDE link, a timeout or Ctrl-C are noticed *during* the motion
and answered with a stop, not after a blocking call returns.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from mogbench.backends.real.config import CellConfig, SafetyConfig
from mogbench.backends.real.safety import RobotStateMonitor, Waypoint, check_waypoint
from mogbench.errors import BackendError, SafetyError

log = logging.getLogger("mogbench.real.arm")

ROBOT_EXTRA_HINT = "install the robot extra: pip install 'mogbench[robot]'"


class ArmControl(Protocol):
    """Subset of ur_rtde's RTDEControlInterface."""

    def moveL(self, pose: Sequence[float], speed: float, acceleration: float, asynchronous: bool) -> bool: ...
    def moveJ_IK(self, pose: Sequence[float], speed: float, acceleration: float, asynchronous: bool) -> bool: ...
    def stopL(self, a: float) -> None: ...
    def stopJ(self, a: float) -> None: ...
    def stopScript(self) -> None: ...
    def isProgramRunning(self) -> bool: ...
    def disconnect(self) -> None: ...


class ArmReceive(Protocol):
    """Subset of ur_rtde's RTDEReceiveInterface."""

    def getActualTCPPose(self) -> list[float]: ...
    def getActualTCPSpeed(self) -> list[float]: ...
    def getTimestamp(self) -> float: ...
    def isConnected(self) -> bool: ...
    def isProtectiveStopped(self) -> bool: ...
    def isEmergencyStopped(self) -> bool: ...
    def getSafetyMode(self) -> int: ...
    def disconnect(self) -> None: ...


class MotionFailed(SafetyError):
    """A move was rejected by the controller or did not arrive; the arm was stopped."""


def connect_ur_rtde(cfg: CellConfig) -> tuple[ArmControl, ArmReceive]:
    """Open the receive interface first (read-only), then the control interface."""
    try:
        import rtde_control
        import rtde_receive
    except ImportError as e:
        raise BackendError(f"the live robot needs ur_rtde ({e.name} is missing): {ROBOT_EXTRA_HINT}") from None
    host = cfg.robot.host
    try:
        rx = rtde_receive.RTDEReceiveInterface(host, cfg.robot.rtde_frequency_hz)
    except RuntimeError as e:
        raise BackendError(f"cannot reach the robot's RTDE interface at {host} ({cfg.source} [robot].host): {e}") from None
    try:
        ctl = rtde_control.RTDEControlInterface(host, cfg.robot.rtde_frequency_hz)
    except RuntimeError as e:
        rx.disconnect()
        raise BackendError(
            f"connected to {host} but could not start the RTDE control script (is the robot in remote control, "
            f"powered on and brakes released?): {e}"
        ) from None
    if cfg.robot.tcp_offset is not None and not ctl.setTcp(list(cfg.robot.tcp_offset)):
        ctl.stopScript()
        ctl.disconnect()
        rx.disconnect()
        raise BackendError(f"the robot refused the TCP offset {cfg.robot.tcp_offset} from {cfg.source} [robot].tcp_offset")
    return ctl, rx


class ArmDriver:
    """Checks, sends and watches each waypoint; stops the arm on any anomaly."""

    def __init__(
        self,
        control: ArmControl,
        receive: ArmReceive,
        cfg: CellConfig,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.control, self.receive, self.cfg = control, receive, cfg
        self.safety: SafetyConfig = cfg.safety
        self.monitor = RobotStateMonitor(receive, cfg.robot.stale_timeout_s, clock)
        self._clock, self._sleep = clock, sleep
        self.sent: list[Waypoint] = []
        self._closed = False

    def check_state(self) -> None:
        self.monitor.check()
        if not self.control.isProgramRunning():
            raise MotionFailed("the RTDE control script is no longer running on the robot (stopped from the pendant?)")

    def tcp_pose(self) -> np.ndarray:
        return np.asarray(self.receive.getActualTCPPose(), float)

    def move(self, wp: Waypoint) -> float:
        """Send one waypoint and wait for arrival; returns the time it took [s].

        Refuses before sending when the waypoint is outside the envelope.
        """
        check_waypoint(wp, self.safety)
        self.check_state()
        start_pose = self.tcp_pose()
        t0 = self._clock()
        log.info("send %s", wp.describe())
        send = self.control.moveL if wp.motion == "moveL" else self.control.moveJ_IK
        try:
            accepted = send(list(map(float, wp.pose)), wp.speed, wp.acceleration, True)
        except BaseException:
            self.stop()
            raise
        if not accepted:
            self.stop()
            raise MotionFailed(f"the robot rejected {wp.motion} to '{wp.name}' (returned False); arm stopped")
        self.sent.append(wp)
        deadline = t0 + self._expected_duration(wp, start_pose) + self.cfg.robot.move_timeout_margin_s
        try:
            while True:
                self.check_state()
                pose = self.tcp_pose()
                err = float(np.linalg.norm(pose[:3] - wp.pose[:3]))
                speed = float(np.linalg.norm(np.asarray(self.receive.getActualTCPSpeed(), float)[:3]))
                if err <= self.cfg.robot.arrive_tolerance_m and speed < 1e-3:
                    return self._clock() - t0
                if self._clock() > deadline:
                    raise MotionFailed(
                        f"'{wp.name}' not reached in time: TCP is {err * 1000:.1f} mm from the target "
                        f"after {self._clock() - t0:.1f} s; arm stopped"
                    )
                self._sleep(self.cfg.robot.poll_period_s)
        except BaseException:
            # KeyboardInterrupt included: whatever ends the wait stops the motion first.
            self.stop()
            raise

    def _expected_duration(self, wp: Waypoint, start: np.ndarray) -> float:
        d = float(np.linalg.norm(wp.pose[:3] - start[:3]))
        if wp.motion == "moveL":
            v, a = wp.speed, wp.acceleration
        else:
            # Joint moves: bound the tool speed by the joint speed times the UR5's reach (0.85 m).
            v, a = wp.speed * 0.85, wp.acceleration * 0.85
        # Trapezoidal profile, plus a quarter turn of the wrist at the same rate.
        return d / v + v / a + (math.pi / 2) / max(wp.speed, 1e-6) * (wp.motion == "moveJ")

    def stop(self) -> None:
        """Decelerate the arm now; never raises (it runs on error paths)."""
        for fn, arg in ((self.control.stopL, 2.0), (self.control.stopJ, 2.0)):
            try:
                fn(arg)
            except Exception as e:  # noqa: BLE001 - a failing stop must not hide the original error
                log.error("stop command failed: %s", e)

    def close(self) -> None:
        """Stop the motion, stop the control script, disconnect both interfaces. Idempotent."""
        if self._closed:
            return
        self._closed = True
        self.stop()
        for name, fn in (
            ("stopScript", self.control.stopScript),
            ("control.disconnect", self.control.disconnect),
            ("receive.disconnect", self.receive.disconnect),
        ):
            try:
                fn()
            except Exception as e:  # noqa: BLE001
                log.error("%s failed during clean-up: %s", name, e)


class DryRunArm:
    """Implements ArmControl and ArmReceive, moves nothing, logs every command.

    Its TCP goes to each target at once and its timestamp advances with the
    local clock, so the same ``ArmDriver`` code path (checks, arrival test) runs.
    """

    def __init__(self, start_pose: Sequence[float], printer: Callable[[str], None] | None = None) -> None:
        self._pose = np.asarray(start_pose, float)
        self._t0 = time.monotonic()
        self._print = printer
        self.commands: list[str] = []
        self.connected = True

    def _say(self, line: str) -> None:
        self.commands.append(line)
        log.info("dry run: %s", line)
        if self._print is not None:
            self._print(f"[dry run] {line}")

    def moveL(self, pose, speed, acceleration, asynchronous=False) -> bool:  # noqa: ANN001
        self._say(f"moveL   {_fmt(pose)} v={speed:g} a={acceleration:g}")
        self._pose = np.asarray(pose, float)
        return True

    def moveJ_IK(self, pose, speed, acceleration, asynchronous=False) -> bool:  # noqa: ANN001
        self._say(f"moveJ_IK {_fmt(pose)} v={speed:g} a={acceleration:g}")
        self._pose = np.asarray(pose, float)
        return True

    def stopL(self, a: float = 10.0) -> None:
        pass

    def stopJ(self, a: float = 2.0) -> None:
        pass

    def stopScript(self) -> None:
        pass

    def isProgramRunning(self) -> bool:
        return True

    def disconnect(self) -> None:
        self.connected = False

    def getActualTCPPose(self) -> list[float]:
        return self._pose.tolist()

    def getActualTCPSpeed(self) -> list[float]:
        return [0.0] * 6

    def getTimestamp(self) -> float:
        return time.monotonic() - self._t0

    def isConnected(self) -> bool:
        return self.connected

    def isProtectiveStopped(self) -> bool:
        return False

    def isEmergencyStopped(self) -> bool:
        return False

    def getSafetyMode(self) -> int:
        return 1


def _fmt(pose: Sequence[float]) -> str:
    return "[" + ", ".join(f"{float(c):+.4f}" for c in pose) + "]"
