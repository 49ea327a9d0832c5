"""The overhead RGB-D camera, modelled on the Intel RealSense D435, shared by
the simulated cell (which renders through it) and perception (which inverts it).

Source: Intel RealSense D400 series datasheet: colour sensor field of view
69 deg x 42 deg (H x V), colour resolutions up to 1920 x 1080; 1280 x 720 is
one of its native modes and gives ~1 mm per pixel on the table from 1 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraSpec:
    width: int
    height: int
    fovy_deg: float
    """Vertical field of view [deg]."""
    position: tuple[float, float, float]
    """Optical centre in the world (table) frame [m]; the camera looks straight down."""

    @property
    def focal_px(self) -> float:
        return (self.height / 2) / math.tan(math.radians(self.fovy_deg) / 2)

    @property
    def intrinsics(self) -> np.ndarray:
        f = self.focal_px
        return np.array([[f, 0, self.width / 2], [0, f, self.height / 2], [0, 0, 1.0]])

    def world_to_pixel(self, xyz: np.ndarray) -> np.ndarray:
        """(n, 3) world points -> (n, 2) pixel coordinates (u right, v down).

        Image up is world +y (away from the robot), image right is world +x.
        """
        p = np.atleast_2d(xyz)
        cx, cy, cz = self.position
        depth = cz - p[:, 2]
        f = self.focal_px
        u = self.width / 2 + f * (p[:, 0] - cx) / depth
        v = self.height / 2 - f * (p[:, 1] - cy) / depth
        return np.stack([u, v], axis=1)

    def pixel_to_world(self, uv: np.ndarray, z: float) -> np.ndarray:
        """(n, 2) pixels -> (n, 2) world xy on the horizontal plane at height z."""
        q = np.atleast_2d(uv).astype(float)
        cx, cy, cz = self.position
        depth = cz - z
        f = self.focal_px
        x = cx + (q[:, 0] - self.width / 2) * depth / f
        y = cy - (q[:, 1] - self.height / 2) * depth / f
        return np.stack([x, y], axis=1)


D435_OVERHEAD = CameraSpec(width=1280, height=720, fovy_deg=42.0, position=(0.0, 0.0, 1.0))
