"""Pixel-to-table mapping: image points of an object's top face to world xy.

Perception finds outlines in pixels; the state x is in metres on the table.
The top face of every object lies in the horizontal plane z = object height,
and a plane maps to the image by a homography, so one 3x3 matrix is the whole
calibration. The simulated camera provides it exactly (``CameraPlaneMapping``);
the physical cell passes the homography it calibrated (``HomographyMapping``).

Pixel convention, shared by the renderer and ``CameraSpec``: u grows right and
v down, pixel (col, row) covers [col, col+1) x [row, row+1), so its centre is
at (col + 0.5, row + 0.5).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from mogbench.camera import CameraSpec
from mogbench.errors import PerceptionError


@runtime_checkable
class PixelToTable(Protocol):
    def __call__(self, uv: np.ndarray) -> np.ndarray:
        """(n, 2) pixel coordinates -> (n, 2) world xy [m] on the top-face plane."""
        ...


@dataclass(frozen=True)
class CameraPlaneMapping:
    """The ideal pinhole camera, back-projected to the plane z = ``z``."""

    camera: CameraSpec
    z: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.z) or self.z >= self.camera.position[2]:
            raise PerceptionError(f"plane z = {self.z} m is not below the camera at z = {self.camera.position[2]} m")

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        return self.camera.pixel_to_world(np.asarray(uv, float).reshape(-1, 2), self.z)

    def homography(self) -> np.ndarray:
        """The equivalent 3x3 pixel -> xy homography."""
        uv = np.array([[0.0, 0.0], [self.camera.width, 0.0], [self.camera.width, self.camera.height], [0.0, self.camera.height]])
        return homography_from_points(uv, self(uv))


@dataclass(frozen=True)
class HomographyMapping:
    """A calibrated plane-to-plane map: [x, y, 1]^T ~ H [u, v, 1]^T."""

    matrix: np.ndarray

    def __post_init__(self) -> None:
        h = np.array(self.matrix, dtype=float)
        if h.shape != (3, 3) or not np.all(np.isfinite(h)):
            raise PerceptionError(f"a homography must be a finite 3x3 matrix, got shape {h.shape}")
        if not np.isfinite(np.linalg.cond(h)) or np.linalg.cond(h) > 1e14:
            raise PerceptionError("the homography is singular")
        h.setflags(write=False)
        object.__setattr__(self, "matrix", h)

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        q = np.asarray(uv, float).reshape(-1, 2)
        p = np.column_stack([q, np.ones(len(q))]) @ self.matrix.T
        w = p[:, 2:3]
        if np.any(np.abs(w) < 1e-12):
            raise PerceptionError("a pixel maps to the horizon of the calibrated plane")
        return p[:, :2] / w


def homography_from_points(uv: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Least-squares homography from >= 4 pixel/table correspondences (DLT,
    points normalised first so that pixels and metres weigh alike)."""
    uv = np.asarray(uv, float).reshape(-1, 2)
    xy = np.asarray(xy, float).reshape(-1, 2)
    if len(uv) < 4 or len(uv) != len(xy):
        raise PerceptionError(f"a homography needs >= 4 matching point pairs, got {len(uv)} and {len(xy)}")

    def normaliser(p: np.ndarray) -> np.ndarray:
        c = p.mean(axis=0)
        s = np.sqrt(2) / max(np.linalg.norm(p - c, axis=1).mean(), 1e-12)
        return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1]])

    ta, tb = normaliser(uv), normaliser(xy)
    a = (np.column_stack([uv, np.ones(len(uv))]) @ ta.T)[:, :2]
    b = (np.column_stack([xy, np.ones(len(xy))]) @ tb.T)[:, :2]
    rows = []
    for (u, v), (x, y) in zip(a, b):
        rows.append([-u, -v, -1, 0, 0, 0, x * u, x * v, x])
        rows.append([0, 0, 0, -u, -v, -1, y * u, y * v, y])
    _, _, vt = np.linalg.svd(np.asarray(rows))
    hn = vt[-1].reshape(3, 3)
    h = np.linalg.inv(tb) @ hn @ ta
    return h / h[2, 2]
