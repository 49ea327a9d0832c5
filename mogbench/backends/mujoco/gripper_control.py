"""The Robotiq 2F-85's own controller, as the simulated cell runs it.

The real gripper takes a request (position, speed, force: registers rPR, rSP,
rFR), moves its fingers at the requested speed towards the position and, if
an object stops them first, holds it with the requested force at whatever
width that is; gOBJ reports what happened (moving / stopped on an object
while opening / while closing / at the requested position).

Here, as in the real gripper, one geared motor drives both fingers (the
MJCF's ``gripper`` actuator is a force source on the ``closure`` tendon, the
sum of the finger travels) under a speed loop with a current (force) limit:
a PI controller on the closure rate, whose output is clipped to the
requested force. In free motion it holds the requested speed (tapering over
the last ``APPROACH_M`` before the position); when an object stops the
fingers, the integral winds up to the limit and the pads press with exactly
the requested force, independent of the width. If the object gives way, the
fingers follow at no more than the requested speed, as a speed-controlled
gearmotor does: they do not spring shut.

The fingers carry the reflected inertia of that drive (``armature`` in the
MJCF, docs/mujoco.md): a small DC motor's rotor behind a reduction that turns
~5000 rpm into 150 mm/s weighs several kilograms at the fingertips, which is
why a real gripper's jaws do not slam when a grasped row gives way.

Why not a position servo aimed at "fully closed" (the model before): it
pressed with kp times the remaining travel, so its force was capped by the
opening (44 N on a 16 mm object at any setting).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from mogbench.errors import ConfigError
from mogbench.gripper import ROBOTIQ_2F85, GripperSpec
from mogbench.jit import kernel

APPROACH_M = 0.002
"""Closure distance over which the commanded speed tapers to zero at the requested position [m]."""
KV = 1000.0
"""Proportional gain of the speed loop [N per m/s]: with the drive's reflected
inertia (5 kg on the closure) it is stable at the cell's 1-2 ms steps."""
KI = 1.0e5
"""Integral gain of the speed loop [N per m]: stalled at the slowest 20 mm/s,
the force reaches the largest 235 N within ~0.1 s."""
AT_POSITION_M = 0.0005
"""Closure error within which the fingers are at the requested position [m]."""
STALL_RATE_M_S = 0.002
"""Below this closure rate, with the position not reached, the fingers have stalled [m/s]."""


class ObjectStatus(enum.IntEnum):
    """gOBJ of the 2F-85 (Robotiq manual, Sec. 4.7 "Robot Input Registers & Status")."""

    MOVING = 0
    STOPPED_OPENING = 1
    """Fingers stopped by contact while opening: an object detected."""
    STOPPED_CLOSING = 2
    """Fingers stopped by contact while closing: an object detected (the grasp)."""
    AT_POSITION = 3
    """Fingers at the requested position: no object detected (or the object was lost)."""


@dataclass(frozen=True)
class GripperRequest:
    """One request to the gripper: target closure [m] (0 = fully open,
    ``max_opening`` = fully closed), speed [m/s] and force [N]."""

    closure: float
    speed: float
    force: float

    @staticmethod
    def make(closure: float, speed: float, force: float, spec: GripperSpec = ROBOTIQ_2F85) -> GripperRequest:
        """A request checked against the gripper's ranges (as the real
        gripper clips its registers, but loudly: a wrong setting is a bug)."""
        lo, hi = spec.grip_force_range
        if not lo <= force <= hi:
            raise ConfigError(f"grip force {force!r} N is outside the {spec.name}'s {lo:g}-{hi:g} N")
        slo, shi = spec.speed_range
        if not slo - 1e-12 <= speed <= shi + 1e-12:
            raise ConfigError(
                f"gripper speed {speed!r} m/s is outside the {spec.name}'s {slo * 1000:g}-{shi * 1000:g} mm/s"
            )
        if not 0.0 <= closure <= spec.max_opening:
            raise ConfigError(f"gripper closure {closure!r} m is outside 0-{spec.max_opening:g} m")
        return GripperRequest(float(closure), float(speed), float(force))


class GripperController:
    """Runs one request: call ``actuate`` every step; ``status`` reads gOBJ."""

    def __init__(self, request: GripperRequest) -> None:
        self.request = request
        self.integral = 0.0

    def actuate(self, closure: float, rate: float, dt: float) -> float:
        """The drive's force along the closure [N] for this step."""
        r = self.request
        force, self.integral = drive_force(r.closure, r.speed, r.force, self.integral, closure, rate, dt)
        return force

    def status(self, closure: float, rate: float) -> ObjectStatus:
        r = self.request
        err = r.closure - closure
        if abs(err) <= AT_POSITION_M:
            return ObjectStatus.AT_POSITION
        if abs(rate) > STALL_RATE_M_S:
            return ObjectStatus.MOVING
        return ObjectStatus.STOPPED_CLOSING if err > 0 else ObjectStatus.STOPPED_OPENING


@kernel("UniTuple(float64, 2)(float64, float64, float64, float64, float64, float64, float64)")
def drive_force(
    target: float, speed: float, f_max: float, integral: float, closure: float, rate: float, dt: float
) -> tuple[float, float]:
    """One step of the drive's speed loop: (force along the closure [N], the
    integral after the step). The speed command tapers over the last
    APPROACH_M before the target; the integral and the force are both clipped
    to the requested force (the current limit, and its anti-windup).

    Compiled, because the pick cycle's servo loop (``stepping.py``) runs it
    every MuJoCo step without returning to Python; ``GripperController``
    calls the same function. The clips are written out as Python's
    ``max(lo, min(hi, x))`` evaluates them, so the two agree bit for bit."""
    e = (target - closure) / APPROACH_M
    err = speed * (1.0 if e > 1.0 else -1.0 if e < -1.0 else e) - rate
    i = integral + KI * err * dt
    i = i if i < f_max else f_max  # min(f_max, i)
    i = i if i > -f_max else -f_max  # max(-f_max, ...)
    f = KV * err + i
    f = f if f < f_max else f_max
    f = f if f > -f_max else -f_max
    return f, i
