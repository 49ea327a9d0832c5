"""The real ur_rtde client (mogbench[robot]) against the protocol-level UR
controller (``mogbench rehearse``) on loopback: moves end to end, every fault
ends in a clean abort within the 2 s the docs promise, and malformed traffic
gives a one-line error naming the address. Skipped without ur_rtde.

The abort times are deadlines of the stop path (a safety property), asserted
with the figure printed; the measured values are in docs/real-cell.md."""

from __future__ import annotations

import copy
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

pytest.importorskip("rtde_control", reason="needs ur_rtde (pip install 'mogbench[robot]')")

from ur_controller_process import ROOT, ControllerProcess  # noqa: E402

from mogbench.backends.real.arm import ArmDriver, MotionFailed, connect_ur_rtde  # noqa: E402
from mogbench.backends.real.config import example_cell_config, parse_cell_config  # noqa: E402
from mogbench.backends.real.frames import tool_pose  # noqa: E402
from mogbench.backends.real.safety import ConnectionLost, RobotStopped, Waypoint  # noqa: E402
from mogbench.errors import BackendError  # noqa: E402

ABORT_DEADLINE_S = 2.0


def cell(host: str, **robot: object):
    d = copy.deepcopy(example_cell_config())
    d["robot"].update(host=host, **robot)
    return parse_cell_config(d, "test-cell.toml")


def wp(x: float, y: float, z: float, speed: float = 0.1, acc: float = 0.5, motion: str = "moveL") -> Waypoint:
    return Waypoint("test target", tool_pose(np.array([x, y, z]), 0.0), motion, speed, acc)


def test_moves_tcp_and_getters_end_to_end():
    with ControllerProcess() as c:
        cfg = cell(c.host, tcp_offset=[0.0, 0.0, 0.16, 0.0, 0.0, 0.0])
        ctl, rx = connect_ur_rtde(cfg)
        arm = ArmDriver(ctl, rx, cfg)
        try:
            assert ctl.isProgramRunning() and rx.isConnected() and rx.getSafetyMode() == 1
            np.testing.assert_allclose(arm.tcp_pose(), c.ask("state")["pose"], atol=1e-3)
            start = arm.tcp_pose()
            target = wp(0.05, 0.30, 0.25)
            took = arm.move(target)
            # Trapezoid with a cruise phase: d/v + v/a; the TCP cannot arrive before d/v.
            d = float(np.linalg.norm(target.pose[:3] - start[:3]))
            assert d / 0.1 <= took < d / 0.1 + 0.1 / 0.5 + 1.0
            state = c.ask("state")
            np.testing.assert_allclose(state["pose"], target.pose, atol=1e-6)
            np.testing.assert_allclose(arm.tcp_pose(), target.pose, atol=1e-6)
            assert state["tcp_offset"] == [0.0, 0.0, 0.16, 0.0, 0.0, 0.0]
            arm.move(wp(0.0, 0.30, 0.30, speed=0.5, acc=0.5, motion="moveJ"))  # moveJ_IK
            np.testing.assert_allclose(c.ask("state")["pose"][:3], [0.0, 0.30, 0.30], atol=1e-6)
        finally:
            arm.close()
        state = c.ask("state")
        assert not state["program_running"]
        # setTcp (29), moveL (3), stopL? no: moveJ_IK (2), then stopScript (255) from close().
        assert state["commands"][:3] == [29, 3, 2] and state["commands"][-1] == 255


FAULTS = {
    "drop": (ConnectionLost, "lost the RTDE connection", False),
    "silent": (ConnectionLost, "has not advanced", False),
    "protective-stop": (RobotStopped, "protective stop", True),
    "emergency-stop": (RobotStopped, "emergency-stopped", True),
    "stop-program": (MotionFailed, "no longer running", True),
}


@pytest.mark.parametrize("fault", list(FAULTS))
def test_fault_mid_move_is_a_clean_abort_within_2_s(fault):
    error, message, stop_sendable = FAULTS[fault]
    with ControllerProcess() as c:
        cfg = cell(c.host)
        ctl, rx = connect_ur_rtde(cfg)
        arm = ArmDriver(ctl, rx, cfg)
        injected: dict[str, float] = {}

        def inject() -> None:
            time.sleep(0.4)
            injected["t"] = time.monotonic()
            c.ask(fault)

        threading.Thread(target=inject, daemon=True).start()
        with pytest.raises(error, match=message):
            arm.move(wp(0.0, 0.30, 0.10, speed=0.05))  # a 4 s move
        arm.close()
        took = time.monotonic() - injected["t"]
        print(f"\n{fault}: fault -> abort -> closed in {took:.3f} s")
        assert took < ABORT_DEADLINE_S
        if stop_sendable:
            assert arm.stop_report == "stopL sent"
        else:
            assert "no stop command could be sent" in arm.stop_report and "check the pendant" in arm.stop_report
        # With the link gone no stop reaches the controller: its script finishes the move on its own
        # (what docs/real-cell.md says happens, and why the pendant must be checked).
        assert c.ask("state")["moving"] == (not stop_sendable)


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_ctrl_c_or_sigterm_during_a_move_stops_the_arm_within_2_s(sig):
    """A real signal to the process mid-move, with the handlers a live session installs (``StopSignals``):
    without them SIGINT does nothing in a process that inherited it ignored (every background job of a
    non-interactive shell, CI included: the cause of this test's earlier failures there) and SIGTERM ends the
    process without stopping the arm."""
    import os
    import signal

    from mogbench.backends.real.stop_signals import StopSignals

    with ControllerProcess() as c:
        cfg = cell(c.host)
        ctl, rx = connect_ur_rtde(cfg)
        arm = ArmDriver(ctl, rx, cfg)
        stop = StopSignals()
        injected: dict[str, float] = {}

        def interrupt() -> None:
            time.sleep(0.4)
            injected["t"] = time.monotonic()
            os.kill(os.getpid(), getattr(signal, sig))

        th = threading.Thread(target=interrupt, daemon=True)
        th.start()
        try:
            with pytest.raises(KeyboardInterrupt, match=sig):
                arm.move(wp(0.0, 0.30, 0.10, speed=0.05))
        finally:
            try:  # a move that ended early must not let the signal land outside this test
                th.join()
                time.sleep(0.05)
            except KeyboardInterrupt:
                pass
            stop.restore()
        stopped = time.monotonic() - injected["t"]
        arm.close()
        took = time.monotonic() - injected["t"]
        print(f"\n{sig}: stopped in {stopped:.3f} s, closed in {took:.3f} s")
        assert took < ABORT_DEADLINE_S and arm.stop_report == "stopL sent"
        state = c.ask("state")
        assert not state["moving"] and 33 in state["commands"] and state["commands"][-1] == 255
        assert 0.30 - 1e-3 > state["pose"][2] > 0.10  # stopped part-way down


def test_close_never_blocks_past_its_deadline_on_a_silent_controller():
    with ControllerProcess() as c:
        cfg = cell(c.host, command_timeout_s=0.5)
        ctl, rx = connect_ur_rtde(cfg)
        arm = ArmDriver(ctl, rx, cfg)
        c.ask("silent")
        t = time.monotonic()
        arm.close()  # right away: the link does not look stale yet, so stopL is tried and abandoned
        took = time.monotonic() - t
        print(f"\nclose() on a silent controller: {took:.3f} s (deadline {arm.close_deadline_s:g} s)")
        assert took <= arm.close_deadline_s + 0.25
        assert "did not return within 0.5 s" in arm.stop_report


def test_a_controller_that_never_answers_fails_the_start_in_bounded_time():
    with ControllerProcess("--mute") as c:
        cfg = cell(c.host, connect_timeout_s=1.0)
        t = time.monotonic()
        with pytest.raises(BackendError, match=rf"RTDE interface at {c.host}:30004 accepts connections but did not answer within 1 s"):
            connect_ur_rtde(cfg)
        assert time.monotonic() - t < 1.0 + 1.0


@pytest.mark.parametrize("kind,problem", [
    ("protocol-version", r"protocol"),
    ("recipe", r"recipe|variables|dropped the connection"),
    ("truncated", r"dropped the connection|recipe|RTDE"),
    ("garbage", r"RTDE|hand-shake|dropped"),
])
def test_malformed_traffic_is_a_one_line_error_naming_the_address(kind, problem):
    with ControllerProcess("--malformed", kind) as c:
        cfg = cell(c.host, connect_timeout_s=2.0)
        t = time.monotonic()
        with pytest.raises(BackendError, match=problem) as e:
            connect_ur_rtde(cfg)
        print(f"\n{kind}: {e.value} ({time.monotonic() - t:.2f} s)")
        assert c.host in str(e.value) and "\n" not in str(e.value)
        assert time.monotonic() - t < 2.0 + 1.0


def test_live_run_against_a_malformed_controller_exits_2_with_one_line(tmp_path):
    """The whole command, as a user runs it: no traceback, no hang, nothing left behind."""
    from mogbench.backends.real.calibration import save_calibration
    from mogbench.backends.real.factory import nominal_calibration

    with ControllerProcess("--malformed", "protocol-version") as c:
        d = copy.deepcopy(example_cell_config())
        d["robot"].update(host=c.host, connect_timeout_s=2.0)
        (tmp_path / "cell.json").write_text(__import__("json").dumps(d))
        save_calibration(nominal_calibration(), tmp_path / "cal.json")
        out = tmp_path / "runs" / "x"
        r = subprocess.run(
            [sys.executable, "-m", "mogbench", "run", "--backend", "real", "--live", "--cell-config",
             str(tmp_path / "cell.json"), "--calibration", str(tmp_path / "cal.json"), "--method", "sog",
             "--seeds", "1", "--out", str(out)],
            capture_output=True, text=True, timeout=60, cwd=ROOT, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)},
        )
        assert r.returncode == 2, r.stderr
        errors = [ln for ln in r.stderr.splitlines() if ln.startswith("mogbench run: error:")]
        assert len(errors) == 1 and c.host in errors[0] and "Traceback" not in r.stderr
        assert not out.exists()
