"""The one description of the Robotiq 2F-85 that planner, simulator and robot
backend all read.

Sources: Robotiq 2F-85 & 2F-140 instruction manual, Sec. 6 "Specifications"
(stroke 85 mm, grip force 20-235 N, closing speed 20-150 mm/s, mass 0.925 kg).
The fingertip pad size (22 mm wide along the jaw, 37 mm tall) is that of the
standard 2F-85 fingertip; the finger thickness along the closing axis is the
pad plus the distal phalanx behind it, rounded up so that the planner's jaw
collision check is conservative. Measure your own pads if they differ.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GripperSpec:
    name: str
    max_opening: float
    """Distance between the pads when fully open [m]."""
    pad_width: float
    """Extent of a pad along the jaw, perpendicular to the closing axis [m]."""
    pad_height: float
    """Vertical extent of a pad [m]."""
    finger_thickness: float
    """Extent of a finger along the closing axis, pad included [m]."""
    grip_force_range: tuple[float, float]
    """Minimum and maximum grip force [N]."""
    speed_range: tuple[float, float]
    """Minimum and maximum rate of change of the opening [m/s]."""
    mass: float
    """Gripper mass [kg]."""

    @property
    def group_radius(self) -> float:
        """Half the maximum opening: the radius CreateObjGroups uses."""
        return self.max_opening / 2


ROBOTIQ_2F85 = GripperSpec(
    name="Robotiq 2F-85",
    max_opening=0.085,
    pad_width=0.022,
    pad_height=0.037,
    finger_thickness=0.012,
    grip_force_range=(20.0, 235.0),
    speed_range=(0.020, 0.150),
    mass=0.925,
)
