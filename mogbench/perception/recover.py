"""Perception: the overhead image -> the state x (paper Alg. 1, line 2).

``recover_state`` chains the three steps, each its own module: colour
segmentation (pixels -> one region per object top face), polygon extraction
(region -> convex polygon in pixels), and the pixel-to-table mapping of the
top-face plane (pixels -> world metres). The physical backend calls the same
function with its calibrated homography as ``mapping``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from mogbench.camera import CameraSpec
from mogbench.errors import InvalidPolygonError, PerceptionError
from mogbench.perception.polygon_fit import PolygonFitConfig, fit_polygon
from mogbench.perception.segmentation import SegmentationConfig, segment_objects
from mogbench.perception.table_mapping import CameraPlaneMapping, PixelToTable
from mogbench.state import ObjectState, State


@dataclass(frozen=True)
class PerceptionConfig:
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    polygon: PolygonFitConfig = field(default_factory=PolygonFitConfig)


@dataclass(frozen=True)
class PixelPolygon:
    """One recovered object before ids are assigned, kept for drawing/debugging."""

    uv: np.ndarray
    """(k, 2) vertices in continuous pixel coordinates."""
    xy: np.ndarray
    """(k, 2) vertices in the world frame [m], CCW."""
    hue_class: int
    split: bool


def fit_uv_from_xy(uv: np.ndarray, xy: np.ndarray, kept: np.ndarray) -> np.ndarray:
    """The pixel vertices of the world vertices that were kept."""
    idx = [int(np.argmin(np.linalg.norm(xy - k, axis=1))) for k in kept]
    return uv[idx]


def recover_polygons(
    image: np.ndarray, mapping: PixelToTable, config: PerceptionConfig = PerceptionConfig()
) -> list[PixelPolygon]:
    """Every object top face in the image as a polygon, in pixels and metres,
    sorted by world centroid (x, then y) so that ids are deterministic."""
    out: list[PixelPolygon] = []
    for region in segment_objects(image, config.segmentation):
        uv = fit_polygon(region.contour, region.sample_px, config.polygon)
        xy = np.asarray(mapping(uv), float)
        if xy.shape != uv.shape:
            raise PerceptionError(f"pixel-to-table mapping returned shape {xy.shape} for {uv.shape} pixels")
        try:
            obj = ObjectState(0, xy)
        except InvalidPolygonError:
            # A vertex fitted just inside its neighbours' chord: the hull is the outline.
            hull = xy[np.sort(cv2.convexHull(xy.astype(np.float32).reshape(-1, 1, 2), returnPoints=False).ravel())]
            try:
                obj = ObjectState(0, hull)
            except InvalidPolygonError:
                continue  # a degenerate sliver, not an object
            uv = fit_uv_from_xy(uv, xy, obj.vertices)
        out.append(PixelPolygon(uv, np.array(obj.vertices), region.hue_class, region.split))
    cents = np.array([ObjectState(0, p.xy).centroid for p in out]).reshape(-1, 2)
    order = np.lexsort((np.round(cents[:, 1], 6), np.round(cents[:, 0], 6))) if len(out) else []
    return [out[i] for i in order]


def recover_state(
    image: np.ndarray,
    camera: CameraSpec,
    object_height: float,
    *,
    mapping: PixelToTable | None = None,
    config: PerceptionConfig = PerceptionConfig(),
) -> State:
    """The state x recovered from an overhead RGB image (H, W, 3) uint8.

    Object ids are 0..n-1 in order of centroid (x, then y): perception cannot
    know the world's ids; ``match_to_truth`` pairs them up for evaluation.
    The top faces lie at z = ``object_height``; ``mapping`` overrides the ideal
    camera with a calibrated pixel-to-table map.
    """
    if mapping is None:
        mapping = CameraPlaneMapping(camera, float(object_height))
    if image.shape[:2] != (camera.height, camera.width) and isinstance(mapping, CameraPlaneMapping):
        raise PerceptionError(
            f"image is {image.shape[1]}x{image.shape[0]} but the camera is {camera.width}x{camera.height}"
        )
    polys = recover_polygons(image, mapping, config)
    return State(tuple(ObjectState(i, p.xy) for i, p in enumerate(polys)))
