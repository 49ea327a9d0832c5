"""``RealBackend``: the episode logic of the physical cell behind the same
``Backend`` interface as the simulator.

It only talks to the world through three thin interfaces, so that the code
that would drive the robot is the code under test on the digital twin:
the arm (ur_rtde's control and receive interfaces, via ``ArmDriver``), the
gripper (the URCap client's ``activate``/``move``/``state``) and perception
(the camera and the simulator's segmentation, via a ``Perceiver``).

What a pick did is counted as on the robot in the paper (Sec. VI-A): the
objects that vanished from the overhead image taken after the pick, provided
the gripper's jaw position says it held something until it opened over the box.

Any safety stop, lost connection or gripper fault stops the arm, aborts the
episode with the reason, and leaves the backend refusing further motion.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mogbench.backends.base import Observation, Outcome
from mogbench.backends.real.arm import ArmControl, ArmDriver, ArmReceive
from mogbench.backends.real.config import CellConfig
from mogbench.backends.real.frames import TableInBase, closing_axis_of_pose
from mogbench.backends.real.pick_cycle import PickCycle, observe_waypoint, plan_pick_cycle
from mogbench.backends.real.safety import RobotStateMonitor
from mogbench.backends.real.stop_signals import StopSignals
from mogbench.backends.real.tracking import track
from mogbench.backends.real.urcap import GripState
from mogbench.errors import BackendError, SafetyError
from mogbench.grasp import Grasp
from mogbench.gripper import ROBOTIQ_2F85
from mogbench.scene.format import Scene
from mogbench.state import State

log = logging.getLogger("mogbench.real")

# An object still on the table that moved farther than this was pushed (Outcome.pushed).
PUSHED_M = 0.005


class Gripper(Protocol):
    """What the backend asks of the gripper (``urcap.UrcapGripper`` implements it)."""

    def activate(self, timeout_s: float) -> None: ...
    def move(self, opening_m: float, speed_m_s: float, force_n: float, timeout_s: float) -> GripState: ...
    def state(self) -> GripState: ...
    def close(self) -> None: ...


@dataclass(frozen=True)
class Perception:
    state: State
    image: np.ndarray | None


class Perceiver(Protocol):
    """Looks at the table: the objects on it, with arbitrary ids."""

    def perceive(self) -> Perception: ...
    def close(self) -> None: ...


MODES = ("live", "dry-run", "twin")
"""live: the physical cell; dry-run: nothing moves, waypoints are printed; twin: the MuJoCo digital twin."""

SceneSetter = Callable[[Scene, np.random.Generator], None]


class EpisodeAborted(SafetyError):
    """The episode was stopped for safety; the arm was left stopped."""


class RealBackend:
    name = "real"

    def __init__(
        self,
        cfg: CellConfig,
        frame: TableInBase,
        control: ArmControl,
        receive: ArmReceive,
        gripper: Gripper,
        perceiver: Perceiver,
        set_scene: SceneSetter,
        *,
        mode: str,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        gate_m: float = 0.03,
    ) -> None:
        if mode not in MODES:
            raise BackendError(f"unknown real-backend mode {mode!r}; one of {MODES}")
        self.cfg, self.frame, self.mode = cfg, frame, mode
        self.arm = ArmDriver(control, receive, cfg, clock=clock, sleep=sleep, bounded=mode == "live")
        self.gripper, self.perceiver, self._set_scene = gripper, perceiver, set_scene
        self._clock = clock
        self._gate = gate_m
        self._state = State(())
        self._image: np.ndarray | None = None
        self._fresh = False
        self._perception_s = 0.0
        self._next_id = 0
        self._time = 0.0
        self._aborted: str | None = None
        self._closed = False
        # Last, so that nothing can fail after it: a live arm stops on Ctrl-C, SIGINT and SIGTERM alike, even in
        # a background process that inherited SIGINT ignored (stop_signals.py); close() restores the handlers.
        self._signals = StopSignals() if mode == "live" else None

    # -- guards -------------------------------------------------------------------------------
    def _guard(self) -> None:
        if self._closed:
            raise BackendError("the real backend is closed")
        if self._aborted is not None:
            raise EpisodeAborted(f"the cell was stopped earlier and needs a person: {self._aborted}")

    def _abort(self, e: BaseException) -> str:
        """Stop the arm (bounded; skipped on a lost link) and refuse further motion. Returns what the stop did."""
        stopped = self.arm.stop()
        reason = str(e) or type(e).__name__
        self._aborted = reason
        log.error("episode aborted (%s): %s", stopped, reason)
        return stopped

    def _safely(self, fn: Callable[[], object]) -> object:
        self._guard()
        try:
            return fn()
        except (SafetyError, BackendError) as e:
            stopped = self._abort(e)
            if isinstance(e, EpisodeAborted):
                raise
            raise EpisodeAborted(f"episode aborted: {e}; {stopped}") from e
        except BaseException as e:  # KeyboardInterrupt and bugs: stop first, then let it through
            self._abort(e)
            raise

    # -- Backend --------------------------------------------------------------------------------
    def reset(self, scene: Scene, random_state: np.random.Generator) -> None:
        self._safely(lambda: self._reset(scene, random_state))

    def _reset(self, scene: Scene, random_state: np.random.Generator) -> None:
        t0 = self._clock()
        # The scene first (a person sets it up, or the twin is rebuilt), then the
        # arm goes to the observation pose: it starts and ends every cycle there.
        self._set_scene(scene, random_state)
        self.arm.monitor = RobotStateMonitor(self.arm.receive, self.cfg.robot.stale_timeout_s, self._clock)
        self._open_jaws()
        self.arm.move(observe_waypoint(self.cfg))
        seen = self._look()
        # Name what the camera sees after the scene's objects, so outcomes speak in scene ids.
        self._next_id = max([o.id for o in scene.objects] + [999]) + 1
        t = track(scene.state(), seen.state, self._next_id, self._gate)
        self._next_id += len(t.appeared)
        if t.vanished or t.appeared:
            log.warning(
                "the table does not match scene %s: scene objects not seen %s, unexpected outlines %s",
                scene.seed, list(t.vanished), list(t.appeared),
            )
        self._state, self._image, self._fresh = t.state, seen.image, True
        self._time = 0.0
        log.info("scene %s set up in %.1f s", scene.seed, self._clock() - t0)

    def _look(self) -> Perception:
        t0 = self._clock()
        p = self.perceiver.perceive()
        self._perception_s = self._clock() - t0
        return p

    def observe(self) -> Observation:
        return self._safely(self._observe)  # type: ignore[return-value]

    def _observe(self) -> Observation:
        if not self._fresh:
            self.arm.check_state()
            p = self._look()
            t = track(self._state, p.state, self._next_id, self._gate)
            self._next_id += len(t.appeared)
            self._state, self._image = t.state, p.image
            self._time += self._perception_s
        self._fresh = False
        return Observation(state=self._state, image=self._image, perception_time_s=self._perception_s)

    def execute(self, grasp: Grasp) -> Outcome:
        return self._safely(lambda: self._execute(grasp))  # type: ignore[return-value]

    def _grip(self, opening_m: float, speed_m_s: float) -> GripState:
        g = self.cfg.gripper
        st = self.gripper.move(opening_m, speed_m_s, g.grip_force, g.move_timeout_s)
        self.gripper_check(st)
        return st

    def _open_jaws(self) -> GripState:
        return self._grip(ROBOTIQ_2F85.max_opening, ROBOTIQ_2F85.speed_range[1])

    def _held(self, st: GripState) -> bool:
        return st.holding and st.opening_m > self.cfg.gripper.empty_opening_m

    def _execute(self, grasp: Grasp) -> Outcome:
        t0 = self._clock()
        cycle: PickCycle = plan_pick_cycle(grasp, self.cfg, self.frame)  # refuses before anything moves
        g = self.cfg.gripper
        before = self._state
        self._open_jaws()
        self.arm.move(cycle.above)
        self.arm.move(cycle.down)
        reached = self.arm.tcp_pose()
        closed = self._grip(0.0, g.grip_speed)
        self.arm.move(cycle.lift)
        after_lift = self.gripper.state()
        self.gripper_check(after_lift)
        self.arm.move(cycle.over_box)
        at_box = self.gripper.state()
        self.gripper_check(at_box)
        self._open_jaws()
        self.arm.move(cycle.observe)
        p = self._look()
        t = track(before, p.state, self._next_id, self._gate)
        self._next_id += len(t.appeared)
        self._state, self._image, self._fresh = t.state, p.image, True

        held_to_box = self._held(after_lift) and self._held(at_box)
        vanished = tuple(sorted(t.vanished))
        in_box = vanished if held_to_box else ()
        left = () if held_to_box else vanished
        pushed = tuple(sorted(i for i, d in t.moved_m.items() if d > PUSHED_M))
        if in_box:
            failure = None
        elif self.mode == "dry-run":
            failure = "dry run: nothing moved"
        elif not self._held(closed):
            failure = "missed: the jaws closed on nothing"
        elif not self._held(after_lift):
            failure = "dropped during the lift"
        elif not self._held(at_box):
            failure = "dropped on the way to the box"
        else:
            failure = "the gripper held something but no object left the table"
        dt = self._clock() - t0
        self._time += dt
        return Outcome(
            in_box=in_box,
            execution_time_s=dt,
            failure=failure,
            left_table=left,
            pushed=pushed,
            final_opening_m=after_lift.opening_m,
            commanded=grasp,
            executed=self._measured_grasp(reached),
            extra={
                "jaw_closed_m": round(closed.opening_m, 5),
                "jaw_after_lift_m": round(after_lift.opening_m, 5),
                "jaw_at_box_m": round(at_box.opening_m, 5),
                "obj_after_lift": after_lift.obj,
                "appeared": list(t.appeared),
                "mode": self.mode,
            },
        )

    def _measured_grasp(self, pose: np.ndarray) -> Grasp:
        """The grasp as the arm actually was when the jaws closed (its measured TCP pose)."""
        xy = self.frame.to_table(pose[:2])[0]
        theta = closing_axis_of_pose(pose, self.frame, self.cfg.gripper.closing_axis)
        return Grasp(float(xy[0]), float(xy[1]), theta).normalized()

    def gripper_check(self, st: GripState) -> None:
        if st.flt != 0:
            from mogbench.backends.real.urcap import FAULT_NAMES, GripperFault

            raise GripperFault(f"the gripper reports fault 0x{st.flt:02X}: {FAULT_NAMES.get(st.flt, 'unknown fault code')}")

    def objects_on_table(self) -> int:
        return len(self._state)

    def robot_time_s(self) -> float:
        return self._time

    def close(self) -> None:
        """Stop the motion, stop the control script, disconnect everything. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        for name, fn in (("arm", self.arm.close), ("gripper", self.gripper.close), ("camera", self.perceiver.close)):
            try:
                fn()
            except Exception as e:  # noqa: BLE001 - clean-up goes on whatever one part says
                log.error("closing the %s failed: %s", name, e)
        if self._signals is not None:
            self._signals.restore()

    def __enter__(self) -> RealBackend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
