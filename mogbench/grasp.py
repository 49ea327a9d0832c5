"""The grasp action u = (x_g, y_g, theta_g) of the paper (Sec. III-B).

Convention, used everywhere in mogbench: ``theta`` is the direction of the
jaws' *closing axis*, i.e. the line along which the two jaws move towards
each other, measured in the world (table) frame, counter-clockwise from +x.
The jaw faces are perpendicular to it. A parallel-jaw grasp is symmetric, so
theta and theta + pi describe the same grasp; ``Grasp.normalized`` maps theta
into [-pi/2, pi/2).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class Grasp(NamedTuple):
    x: float
    """Grasp centre, world frame [m]."""
    y: float
    """Grasp centre, world frame [m]."""
    theta: float
    """Direction of the closing axis [rad], CCW from world +x."""

    @property
    def closing_axis(self) -> np.ndarray:
        """Unit vector along which the jaws close."""
        return np.array([math.cos(self.theta), math.sin(self.theta)])

    @property
    def jaw_axis(self) -> np.ndarray:
        """Unit vector along the jaw faces (perpendicular to the closing axis)."""
        return np.array([-math.sin(self.theta), math.cos(self.theta)])

    def normalized(self) -> Grasp:
        theta = (self.theta + math.pi / 2) % math.pi - math.pi / 2
        return Grasp(float(self.x), float(self.y), float(theta))

    def to_json(self) -> dict[str, float]:
        return {"x": float(self.x), "y": float(self.y), "theta": float(self.theta)}

    @staticmethod
    def from_json(d: dict[str, float]) -> Grasp:
        return Grasp(float(d["x"]), float(d["y"]), float(d["theta"]))
