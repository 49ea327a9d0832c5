"""The overhead 2D view of a replay: what the planner saw and chose, drawn
in the pixel frame of the overhead camera image (scaled to the logged
image's width), so polygons, groups and grasps lie on the picture.

Entities (under ``overhead/``): ``image``, ``observed`` (polygons as the
planner saw them), ``groups`` (hulls of the groups mu-MOG evaluated; the
chosen one highlighted), ``candidates/axes`` and ``candidates/centres``
(every candidate, coloured by gamma * score), ``grasp`` (the commanded
grasp's jaws) and ``grasp_executed`` (after control noise).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mogbench.camera import D435_OVERHEAD, CameraSpec
from mogbench.gripper import ROBOTIQ_2F85, GripperSpec

OVERHEAD = "overhead"
CHOSEN_GROUP_RGB = (255, 40, 200)
OTHER_GROUP_RGB = (150, 150, 150)
OBSERVED_RGB = (20, 20, 20)
GRASP_RGB = (255, 255, 255)
EXECUTED_RGB = (255, 140, 0)
CANDIDATE_AXIS_M = 0.012
"""Half-length of a candidate's closing-axis segment in the drawing [m]."""


class PixelFrame:
    """World (x, y) on the table -> pixels of an image ``scale`` times the camera's size."""

    def __init__(self, camera: CameraSpec = D435_OVERHEAD, scale: float = 1.0, z: float = 0.0) -> None:
        self.camera, self.scale, self.z = camera, float(scale), float(z)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(np.asarray(xy, float))
        xyz = np.column_stack([p[:, :2], np.full(len(p), self.z)])
        return self.camera.world_to_pixel(xyz) * self.scale

    @property
    def metres_to_px(self) -> float:
        return self.camera.focal_px * self.scale / (self.camera.position[2] - self.z)


def closed(strip: np.ndarray) -> np.ndarray:
    return np.vstack([strip, strip[:1]])


def value_colours(values: np.ndarray) -> np.ndarray:
    """(K, 3) uint8: dark blue at 0 through green to yellow at the maximum
    (a viridis-like ramp, so the best candidates stand out on the image)."""
    v = np.asarray(values, float)
    top = float(np.max(v)) if len(v) else 0.0
    t = np.clip(v / top, 0.0, 1.0) if top > 0 else np.zeros_like(v)
    stops = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], float)
    x = t * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[:, None]
    return np.round(stops[i] * (1 - f) + stops[i + 1] * f).astype(np.uint8)


def jaw_rectangles(x: float, y: float, theta: float, gripper: GripperSpec = ROBOTIQ_2F85) -> list[np.ndarray]:
    """The two fingers of a fully open gripper at a grasp, as world-frame (4, 2) rectangles."""
    c = np.array([np.cos(theta), np.sin(theta)])
    j = np.array([-c[1], c[0]])
    centre = np.array([x, y])
    half_t, half_w = gripper.finger_thickness / 2, gripper.pad_width / 2
    out = []
    for side in (-1.0, 1.0):
        mid = centre + side * (gripper.max_opening / 2 + half_t) * c
        out.append(np.array([mid - half_t * c - half_w * j, mid + half_t * c - half_w * j,
                             mid + half_t * c + half_w * j, mid - half_t * c + half_w * j]))
    return out


def group_hulls(observed: Mapping[int, np.ndarray], groups: Sequence[Sequence[int]]) -> list[np.ndarray]:
    """Convex hull of each group's observed polygons (world frame)."""
    import shapely

    hulls = []
    for g in groups:
        pts = [observed[i] for i in g if i in observed]
        if not pts:
            hulls.append(np.zeros((0, 2)))
            continue
        hull = shapely.MultiPoint(np.vstack(pts)).convex_hull
        hulls.append(np.asarray(hull.exterior.coords)[:-1] if hull.geom_type == "Polygon"
                     else np.asarray(hull.coords if hull.geom_type != "Point" else [hull.coords[0]]))
    return hulls


def candidate_segments(cands: np.ndarray) -> np.ndarray:
    """(K, 2, 2) world-frame segments along each candidate's closing axis."""
    c = np.asarray(cands, float).reshape(-1, 3)
    d = CANDIDATE_AXIS_M * np.column_stack([np.cos(c[:, 2]), np.sin(c[:, 2])])
    return np.stack([c[:, :2] - d, c[:, :2] + d], axis=1)
