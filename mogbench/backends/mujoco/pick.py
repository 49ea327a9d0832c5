"""The pick cycle of Sec. VII-A, run in the simulated cell: move above the
grasp pose, lower until just above the table, close the jaws, lift, move over
the packing box, open. Every phase has a deadline; the arm only ever follows
servo references and the gripper only ever gets actuator commands.

What the attempt did is read afterwards from the simulation state alone
(``outcome.py``). A phase that meets trouble (jaw landing on an object,
numerical blow-up, deadline) ends the attempt with a stated reason.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mogbench.grasp import Grasp
from mogbench.gripper import ROBOTIQ_2F85

from .gripper_control import GripperController, GripperRequest, ObjectStatus
from .kinematics import IKError, Pose, forward_kinematics, solve_ik, top_down_rotation
from .stepping import mj_step_address, servo_block
from .timing import TimeModel
from .trajectory import TRANSIT_SPACING, JointTrajectory, hold, move_linear
from .watcher import PickWatcher
from .world import BOX_CENTRE, FLOOR_Z, GRASP_TIMESTEP, WorldHandles

PAD_BOTTOM_OFFSET = 0.16
"""Flange to pad bottom along the tool axis [m] (site ``pad_bottom`` in the MJCF)."""
HOME_SEED = np.array([-math.pi / 2, -1.6, 1.6, -1.57, -1.57, 0.0])
"""Elbow up, wrist down: the branch every pick stays in."""
CHECK_S = 0.02
"""Time between event checks."""
SANITY_S = 0.1
"""Time between checks for a numerical blow-up."""
MAX_OBJECT_SPEED = 20.0
"""[m/s] An object squeezed out of a 60 N grasp can leave at a few m/s (real
ones do); beyond this it is a numerical blow-up."""
MAX_OBJECT_SPIN = 1000.0
"""[rad/s] likewise for rotation."""
WORLD_RADIUS = 3.0
"""[m] an object farther than this from the cell, and not lying on the floor,
has been launched. One on the floor is only lost: a low-friction prism that
fell off the table can slide that far, and flagging it would fail every later
attempt of the episode."""


_BLOWUP_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)
_OVERFLOW_WARNINGS = (mujoco.mjtWarning.mjWARN_CONTACTFULL, mujoco.mjtWarning.mjWARN_CNSTRFULL)


class PickAborted(Exception):
    """A phase stopped the attempt; ``reason`` says why."""

    def __init__(self, reason: str, kind: str) -> None:
        super().__init__(reason)
        self.reason = reason
        self.kind = kind


@dataclass
class PickLog:
    """What happened along the cycle, for the outcome and for replay."""

    phases: list[tuple[str, float]] = field(default_factory=list)
    """(phase name, robot time at its end) in order."""
    final_opening_m: float | None = None
    lifted: tuple[int, ...] = ()
    """Objects above the table at the end of the lift."""
    grasp_status: ObjectStatus | None = None
    """The gripper's gOBJ at the end of the close: STOPPED_CLOSING when it
    detected an object, AT_POSITION when it closed on nothing."""
    peak_object_speed_closing_m_s: float = 0.0
    """Fastest any object moved while the jaws closed and settled."""
    abort: PickAborted | None = None


@contextlib.contextmanager
def stepping_at(model: mujoco.MjModel, dt: float) -> Iterator[float]:
    """Step ``model`` at ``dt`` inside the block, and at its own step again after."""
    opt = model.opt
    saved, opt.timestep = opt.timestep, dt
    try:
        yield dt
    finally:
        opt.timestep = saved


def flange_pose(base_xy: tuple[float, float], x: float, y: float, theta: float, pad_z: float) -> Pose:
    """Flange pose in the robot base frame for a top-down gripper whose pad
    bottom is at height pad_z above the table."""
    return Pose(np.array([x - base_xy[0], y - base_xy[1], pad_z + PAD_BOTTOM_OFFSET]), top_down_rotation(theta))


@dataclass
class PhaseCost:
    """What one phase of the cycle has cost so far, summed over every run of it."""

    cpu_s: float = 0.0
    """CPU time of this process inside the phase (MuJoCo and the servo loop)."""
    steps: int = 0
    robot_s: float = 0.0
    """Simulated time."""

    def add(self, cpu_s: float, steps: int, robot_s: float) -> None:
        self.cpu_s += cpu_s
        self.steps += steps
        self.robot_s += robot_s


class Cell:
    """Drives one compiled world through pick cycles."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        handles: WorldHandles,
        base_xy: tuple[float, float],
        time_model: TimeModel,
        grip_force: float,
        watchers: tuple[PickWatcher, ...] = (),
    ) -> None:
        self.model, self.data, self.h = model, data, handles
        self.base_xy = base_xy
        self.tm = time_model
        self.watchers: list[PickWatcher] = list(watchers)
        """Told of every phase and sampled on their own clocks (``watcher.py``); they only read."""
        self._due: dict[PickWatcher, float] = {}
        """Each watcher's next sample time (simulated), carried from phase to phase."""
        self.set_grip_force(grip_force)
        self._finger_dof = np.array(
            [model.jnt_dofadr[model.joint(j).id] for j in ("left_finger", "right_finger")]
        ) if handles.with_arm else np.zeros(0, int)
        self._fingers = np.array([*(handles.finger_qpos if len(handles.finger_qpos) else (0, 0)),
                                  *(self._finger_dof if len(self._finger_dof) else (0, 0))], np.int64)
        """The finger joints' qpos and dof addresses, as ``stepping.servo_block`` takes them."""
        self.command_gripper(self.request(0.0, time_model.gripper_open_speed))
        self.track_speed = False
        self.peak_speed = 0.0
        self.phase_costs: dict[str, PhaseCost] = {}
        """Per phase name, for ``bench sim``: where a pick's CPU goes."""
        self.obj_qpos = np.array([handles.object_qpos[i] for i in handles.object_ids])
        self.obj_dof = np.array([handles.object_dof[i] for i in handles.object_ids])
        self._obj_lin_dof = np.ascontiguousarray(
            self.obj_dof[:, None] + np.arange(3) if len(self.obj_dof) else np.zeros((0, 3)), np.int64)
        self._obj_vel_idx = self.obj_dof[:, None] + np.arange(6) if len(self.obj_dof) else np.zeros((0, 6), int)
        self._obj_pos_idx = self.obj_qpos[:, None] + np.arange(3) if len(self.obj_qpos) else np.zeros((0, 3), int)

    @contextlib.contextmanager
    def watching(self, watcher: PickWatcher) -> Iterator[PickWatcher]:
        """Watch the enclosed picks with ``watcher`` (see ``watch``)."""
        self.watch(watcher)
        try:
            yield watcher
        finally:
            self.unwatch(watcher)

    def watch(self, watcher: PickWatcher) -> None:
        """Add a watcher from the next phase on; its clock starts due."""
        if watcher not in self.watchers:
            self.watchers.append(watcher)

    def unwatch(self, watcher: PickWatcher) -> None:
        if watcher in self.watchers:
            self.watchers.remove(watcher)
        self._due.pop(watcher, None)

    def timestep(self, dt: float) -> contextlib.AbstractContextManager[float]:
        """Run the enclosed phases with MuJoCo steps of ``dt``."""
        return stepping_at(self.model, dt)

    # --- configuration ---------------------------------------------------------------------

    def set_grip_force(self, force: float) -> None:
        """The force every later request holds with (checked against the 2F-85's range)."""
        GripperRequest.make(0.0, ROBOTIQ_2F85.speed_range[1], force)
        self.grip_force = float(force)

    def request(self, closure: float, speed: float) -> GripperRequest:
        """A gripper request at the cell's grip force."""
        return GripperRequest.make(closure, speed, self.grip_force)

    def command_gripper(self, request: GripperRequest) -> None:
        """Send a request, as writing rPR/rSP/rFR and setting rGTO does."""
        self.gripper = GripperController(request)

    def closure_rate(self) -> float:
        return float(self.data.qvel[self._finger_dof].sum())

    def gripper_status(self) -> ObjectStatus:
        """gOBJ as the real gripper reports it."""
        return self.gripper.status(self.closure(), self.closure_rate())

    def home_q(self) -> np.ndarray:
        """Above the box, jaws along x: where every pick starts and ends."""
        tm = self.tm
        return solve_ik(flange_pose(self.base_xy, *BOX_CENTRE, 0.0, tm.transit_height + 0.0), HOME_SEED)

    def place_arm(self, q: np.ndarray) -> None:
        """Put the arm at q at rest with the jaws open (used at reset only)."""
        d, h = self.data, self.h
        d.qpos[h.arm_qpos] = q
        d.qvel[h.arm_dof] = 0.0
        d.qpos[h.finger_qpos] = 0.0
        d.ctrl[h.arm_pos_act] = q
        d.ctrl[h.arm_vel_act] = 0.0
        d.ctrl[h.gripper_act] = 0.0
        self.command_gripper(self.request(0.0, self.tm.gripper_open_speed))
        mujoco.mj_forward(self.model, d)

    # --- state read-outs -------------------------------------------------------------------

    def arm_q(self) -> np.ndarray:
        return self.data.qpos[self.h.arm_qpos].copy()

    def ref_q(self) -> np.ndarray:
        """The servo reference: plan from here, not from the measured q, so
        that tracking error never accumulates over a cycle."""
        return self.data.ctrl[self.h.arm_pos_act].copy()

    def opening(self) -> float:
        return float(ROBOTIQ_2F85.max_opening - self.data.qpos[self.h.finger_qpos].sum())

    def closure(self) -> float:
        return float(self.data.qpos[self.h.finger_qpos].sum())

    # --- the servo loop --------------------------------------------------------------------

    def _check_sane(self, phase: str) -> None:
        d = self.data
        # one reduction each over the whole state: a NaN or inf anywhere makes the sum non-finite
        if not (math.isfinite(float(d.qpos.sum())) and math.isfinite(float(d.qvel.sum()))):
            raise PickAborted(f"simulation unstable during {phase}: NaN in the state", "unstable")
        warning = d.warning
        for w in _BLOWUP_WARNINGS:
            if warning[w].number > 0:
                raise PickAborted(f"simulation unstable during {phase}: MuJoCo warning {w.name}", "unstable")
        for w in _OVERFLOW_WARNINGS:
            if warning[w].number > 0:
                raise PickAborted(f"simulation overflow during {phase}: MuJoCo warning {w.name}", "unstable")
        if len(self.obj_dof):
            v = d.qvel[self._obj_vel_idx]
            p = d.qpos[self._obj_pos_idx]
            bad = (
                (np.einsum("ij,ij->i", v[:, :3], v[:, :3]) > MAX_OBJECT_SPEED**2)
                | (np.abs(v[:, 3:]).max(axis=1) > MAX_OBJECT_SPIN)
                | ((np.einsum("ij,ij->i", p, p) > WORLD_RADIUS**2) & (p[:, 2] > FLOOR_Z + 0.05))
            )
            if bad.any():
                oid = self.h.object_ids[int(np.argmax(bad))]
                raise PickAborted(f"simulation unstable during {phase}: object {oid} flew off", "unstable")

    def run(
        self,
        phase: str,
        traj: JointTrajectory,
        gripper: GripperRequest | None = None,
        watch: Callable[[], str | None] | None = None,
        stop_when: Callable[[], bool] | None = None,
    ) -> None:
        """Servo along ``traj``; ``gripper``, if given, is sent first (else the
        current request stands). The gripper's controller runs every step.
        Every CHECK_S the state is checked; ``watch`` may return a
        reason to abort, ``stop_when`` ends the phase early (successfully).
        The cell's watchers are told of the phase and sampled as they ask.
        The steps between two checks run compiled (``stepping.servo_block``);
        the checks run here, after the same steps as a step-by-step loop's."""
        m, d, h = self.model, self.data, self.h
        if gripper is not None:
            self.command_gripper(gripper)
        n = len(traj.q)
        ctrl = np.empty((n, m.nu))
        ctrl[:] = d.ctrl
        ctrl[:, h.arm_pos_act] = traj.q
        ctrl[:, h.arm_vel_act] = traj.qd
        # the compiled steps (stepping.py) read and write the data's own arrays
        request = np.array([self.gripper.request.closure, self.gripper.request.speed, self.gripper.request.force])
        state = np.array([self.gripper.integral, self.peak_speed, d.time])
        addresses = (mj_step_address(), m._address, d._address)
        g_act = int(h.gripper_act)
        track = self.track_speed
        watchers = tuple(self.watchers)
        for w in watchers:
            w.begin(phase, d)
        # [next sample time, period, watcher] for those sampled in this phase
        due = [[self._due.get(w, 0.0), p, w] for w in watchers if (p := w.period_s(phase)) is not None]
        check_every = max(1, round(CHECK_S / m.opt.timestep))
        sanity_every = max(1, round(SANITY_S / m.opt.timestep))
        step_timer = d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
        cpu0, time0, steps0 = time.process_time(), d.time, step_timer.number
        completed = False
        try:
            k = 0
            while k < n:
                # step without Python up to the next step after which something is checked
                end = min(n, (k // check_every + 1) * check_every, (k // sanity_every + 1) * sanity_every)
                t_due = min((s[0] for s in due), default=math.inf)
                k = servo_block(*addresses, ctrl, k, end, d.ctrl, d.qpos, d.qvel, self._fingers, g_act, request, state,
                                m.opt.timestep, self._obj_lin_dof, track, t_due)
                self.gripper.integral, self.peak_speed = float(state[0]), float(state[1])
                if state[2] != d.time:
                    raise RuntimeError(f"the compiled steps lost MuJoCo's clock: {state[2]!r} s against {d.time!r} s")
                if due:
                    t = d.time
                    for s in due:
                        if t >= s[0]:
                            s[2].sample(phase, d)
                            s[0] = t + s[1]
                if k % sanity_every == sanity_every - 1 or k == n - 1:
                    self._check_sane(phase)
                if k % check_every == check_every - 1 or k == n - 1:
                    if watch is not None:
                        reason = watch()
                        if reason is not None:
                            raise PickAborted(reason, "blocked")
                    if stop_when is not None and stop_when():
                        break
                k += 1
            completed = True
        finally:
            self.phase_costs.setdefault(phase, PhaseCost()).add(
                time.process_time() - cpu0, step_timer.number - steps0, d.time - time0)
            for s in due:
                self._due[s[2]] = s[0]
            for w in watchers:
                w.end(phase, d, completed)

    # --- watchers --------------------------------------------------------------------------

    def jaw_on_object(self) -> str | None:
        """A gripper geom pressing down on an object's top (contact normal
        within 45 deg of vertical) during the descent: the jaw came down on it."""
        d, h = self.data, self.h
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 in h.gripper_geoms and g2 in h.object_geom_to_id:
                oid = h.object_geom_to_id[g2]
            elif g2 in h.gripper_geoms and g1 in h.object_geom_to_id:
                oid = h.object_geom_to_id[g1]
            else:
                continue
            if abs(c.frame[2]) > math.cos(math.radians(45)):
                return f"jaw came down on object {oid} during the descent"
        return None

    def lifted_objects(self, min_z: float = 0.03) -> tuple[int, ...]:
        """Objects more than min_z above the table and not in the box (so: held)."""
        from .outcome import in_box

        p = self.data.qpos[self.obj_qpos[:, None] + np.arange(3)]
        boxed = in_box(p)
        return tuple(
            i
            for i, zi, b in zip(self.h.object_ids, p[:, 2], boxed)
            if zi > min_z + self.h.object_height[i] / 2 and not b
        )


def choose_theta(q_ref: np.ndarray, theta: float) -> float:
    """theta and theta + pi are the same parallel-jaw grasp; take the one
    that turns the wrist least from where it is."""
    pose_theta = math.atan2(forward_kinematics(q_ref).rot[1, 0], forward_kinematics(q_ref).rot[0, 0])
    best = theta
    best_d = math.inf
    for cand in (theta, theta + math.pi, theta - math.pi):
        dd = abs((cand - pose_theta + math.pi) % (2 * math.pi) - math.pi)
        if dd < best_d:
            best, best_d = cand, dd
    # keep the wrist near its current winding: express best relative to pose_theta
    return pose_theta + ((best - pose_theta + math.pi) % (2 * math.pi) - math.pi)


def run_pick_cycle(cell: Cell, grasp: Grasp) -> PickLog:
    """Run the cycle for an executed grasp. Raises IKError before any motion
    if a waypoint is unreachable; other trouble is recorded in the log."""
    tm, d = cell.tm, cell.data
    log = PickLog()
    dt = cell.model.opt.timestep
    q0 = cell.ref_q()
    start = forward_kinematics(q0)
    theta = choose_theta(q0, grasp.theta)
    above = flange_pose(cell.base_xy, grasp.x, grasp.y, theta, tm.pregrasp_height)
    at = flange_pose(cell.base_xy, grasp.x, grasp.y, theta, tm.grasp_clearance)
    home = forward_kinematics(q0)
    # Plan the motions to the grasp before moving: an unreachable grasp must not move the arm.
    to_above = move_linear(q0, start, above, tm.transit_limits(), dt, TRANSIT_SPACING)
    descend = move_linear(to_above.q_end, above, at, tm.approach_limits(), dt)
    open_req = cell.request(0.0, tm.gripper_open_speed)
    close_req = cell.request(ROBOTIQ_2F85.max_opening, tm.gripper_close_speed)

    def mark(name: str) -> None:
        log.phases.append((name, float(d.time)))

    try:
        cell.run("transit to the grasp", to_above, open_req)
        mark("transit")
        cell.run("descent", descend, watch=cell.jaw_on_object)
        mark("descent")
    except PickAborted as e:
        log.abort = e
        if e.kind == "blocked":
            _retreat(cell, home, log)
        return log
    try:
        full = ROBOTIQ_2F85.max_opening
        lift_to = flange_pose(cell.base_xy, grasp.x, grasp.y, theta, tm.transit_height)
        with cell.timestep(GRASP_TIMESTEP) as fine:
            # Close: the gripper moves at the set speed until it stalls on the
            # objects (or closes fully), then holds the set force.
            stall = StallDetector(cell)
            t_close = (full - cell.closure()) / tm.gripper_close_speed + 0.5  # deadline: travel + 0.5 s
            cell.track_speed, cell.peak_speed = True, 0.0
            try:
                cell.run("closing", hold(descend.q_end, t_close, fine), close_req, stop_when=stall)
                cell.run("closing", hold(descend.q_end, tm.grip_settle_s, fine))
            finally:
                cell.track_speed = False
                log.peak_object_speed_closing_m_s = cell.peak_speed
            log.grasp_status = cell.gripper_status()
            mark("close")
            lift = move_linear(descend.q_end, at, lift_to, tm.approach_limits(), fine)
            cell.run("lift", lift)
            mark("lift")
            log.final_opening_m = cell.opening()
            log.lifted = cell.lifted_objects()
            to_box = move_linear(lift.q_end, lift_to, home, tm.transit_limits(), fine, TRANSIT_SPACING)
            cell.run("transit to the box", to_box)
            mark("transit to box")
            t_open = (cell.closure() + 0.002) / tm.gripper_open_speed
            cell.run("release", hold(to_box.q_end, t_open, fine), open_req)
            cell.run("release", hold(to_box.q_end, tm.release_settle_s, fine))
            mark("release")
    except IKError as e:
        log.abort = PickAborted(f"unreachable during the pick: {e}", "unreachable")
    except PickAborted as e:
        log.abort = e
    return log


def _retreat(cell: Cell, home: Pose, log: PickLog) -> None:
    """After a protective stop in the descent: straight up, then home."""
    dt = cell.model.opt.timestep
    try:
        q = cell.ref_q()
        here = forward_kinematics(q)
        up = Pose(here.pos + np.array([0.0, 0.0, cell.tm.pregrasp_height]), here.rot)
        lift = move_linear(q, here, up, cell.tm.approach_limits(), dt)
        cell.run("retreat", lift, cell.request(0.0, cell.tm.gripper_open_speed))
        back = move_linear(lift.q_end, up, home, cell.tm.transit_limits(), dt, TRANSIT_SPACING)
        cell.run("retreat", back)
        log.phases.append(("retreat", float(cell.data.time)))
    except (IKError, PickAborted):
        pass


class StallDetector:
    """True once the jaws have stopped moving for 60 ms (on objects or closed):
    the moment the real gripper's gOBJ leaves "moving"."""

    def __init__(self, cell: Cell) -> None:
        self.cell = cell
        self.last = cell.closure()
        self.still = 0
        self.checks = 0

    def __call__(self) -> bool:
        c = self.cell.closure()
        moved = abs(c - self.last)
        self.last = c
        self.checks += 1
        # 0.2 mm per check = 10 mm/s: well below the slowest closing speed
        self.still = self.still + 1 if moved < 2e-4 else 0
        return self.checks > 3 and self.still >= 3
