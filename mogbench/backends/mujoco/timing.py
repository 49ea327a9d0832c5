"""The time model behind picks per hour in simulation.

The execution time of a pick is the *simulated* time of the UR5 motion and
the gripper action at the speeds below (the servo loop runs them in robot
time), plus a fixed perception time per observation. Planning time is the
planner's own wall time and is added by the harness.

Calibration (docs/mujoco.md): the paper's Table II gives MOG-Net 580.7 PPH at
1.83 objects per attempt, i.e. 3600 * 1.83 / 580.7 = 11.3 s per attempt
including 0.35 s planning; the ISRR 2022 code scripted 12 s. With these
defaults a pick at the workspace centre takes ~9.3 s of motion and gripper
action, plus 0.8 s perception, so with planning an attempt lands at ~10.5-11.5 s
depending on where the grasp is. The speeds are realistic UR defaults:
``movel`` at 0.35 m/s / 1.2 m/s^2 in free space, 0.10 m/s for the approach
and lift near the table, joints capped at 180 deg/s (the UR5's limit).
"""

from __future__ import annotations

from dataclasses import dataclass

from .trajectory import MotionLimits


@dataclass(frozen=True)
class TimeModel:
    transit_speed: float = 0.35
    """Tool speed between the box and the pre-grasp pose [m/s]."""
    transit_accel: float = 1.2
    """[m/s^2]"""
    approach_speed: float = 0.10
    """Tool speed of the descent to the table and of the lift [m/s]."""
    approach_accel: float = 1.2
    gripper_close_speed: float = 0.10
    """Closing speed of the 2F-85 [m/s], inside its 0.020-0.150 range."""
    gripper_open_speed: float = 0.15
    grip_settle_s: float = 0.25
    """Wait after the jaws stall, for the grip force to build (as the real
    gripper's object detection does)."""
    release_settle_s: float = 0.40
    """Wait after opening over the box, for the objects to fall in."""
    perception_s: float = 0.80
    """Camera capture (D435 at 30 fps, a few frames for exposure) and vertex
    extraction on the robot computer, measured per observation."""
    pregrasp_height: float = 0.15
    """Pad-bottom height above the table at the pre-grasp pose [m]."""
    transit_height: float = 0.15
    """Pad-bottom height while moving to and from the box [m]."""
    grasp_clearance: float = 0.003
    """Pad-bottom height at the grasp: 'just above the table' [m]."""

    def transit_limits(self) -> MotionLimits:
        return MotionLimits(self.transit_speed, self.transit_accel)

    def approach_limits(self) -> MotionLimits:
        return MotionLimits(self.approach_speed, self.approach_accel)


DEFAULT_TIME_MODEL = TimeModel()
