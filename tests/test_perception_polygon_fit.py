"""Polygon extraction on single rendered prisms: vertex count and sub-pixel accuracy."""

import numpy as np
import pytest

from mogbench.camera import D435_OVERHEAD
from mogbench.geometry.polygon import rotate
from mogbench.perception.matching import vertex_error
from mogbench.perception.polygon_fit import fit_polygon
from mogbench.perception.segmentation import segment_objects
from mogbench.perception.synthetic import render_synthetic
from mogbench.perception.table_mapping import CameraPlaneMapping
from mogbench.scene.objects import load_object_set
from mogbench.state import ObjectState, State

H = 0.02


def _fit_one(obj: ObjectState):
    img = render_synthetic(State((obj,)), H, D435_OVERHEAD)
    regions = segment_objects(img)
    assert len(regions) == 1
    uv = fit_polygon(regions[0].contour, regions[0].sample_px)
    return ObjectState(0, CameraPlaneMapping(D435_OVERHEAD, H)(uv)).vertices


# 54: the sharpest corner (12.5 deg); 57: the shortest edge (4.4 mm); 4: an acute triangle.
@pytest.mark.parametrize("object_id", [4, 13, 29, 37, 48, 54, 57])
def test_recovers_vertex_count_and_position(object_id):
    spec = load_object_set().by_id(object_id)
    rng = np.random.default_rng(object_id)
    for _ in range(3):
        yaw = rng.uniform(0, 2 * np.pi)
        centre = rng.uniform([-0.25, -0.18], [0.25, 0.18])
        truth = ObjectState(object_id, rotate(spec.vertices, yaw) + centre)
        got = _fit_one(truth)
        assert len(got) == len(truth.vertices), (object_id, yaw, got)
        assert vertex_error(got, truth.vertices) < 1.0e-3  # target: 2 mm


def test_axis_aligned_square_is_accurate_to_a_third_of_a_millimetre():
    sq = np.array([[0.0, 0.0], [0.03, 0.0], [0.03, 0.03], [0.0, 0.03]]) + [0.0123, -0.0077]
    got = _fit_one(ObjectState(0, sq))
    assert len(got) == 4
    assert vertex_error(got, sq) < 3e-4
