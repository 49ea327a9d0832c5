import numpy as np
import pytest

from mogbench.camera import D435_OVERHEAD
from mogbench.errors import PerceptionError
from mogbench.perception.table_mapping import (
    CameraPlaneMapping,
    HomographyMapping,
    PixelToTable,
    homography_from_points,
)


def test_camera_mapping_inverts_projection_at_top_face_height():
    rng = np.random.default_rng(0)
    xy = rng.uniform([-0.3, -0.22], [0.3, 0.22], (50, 2))
    uv = D435_OVERHEAD.world_to_pixel(np.column_stack([xy, np.full(50, 0.02)]))
    m = CameraPlaneMapping(D435_OVERHEAD, 0.02)
    assert isinstance(m, PixelToTable)
    np.testing.assert_allclose(m(uv), xy, atol=1e-12)
    # The wrong plane is measurably wrong (2 % scale error at 0.3 m).
    assert np.abs(CameraPlaneMapping(D435_OVERHEAD, 0.0)(uv) - xy).max() > 1e-3


def test_homography_from_camera_matches_camera_mapping():
    cam = CameraPlaneMapping(D435_OVERHEAD, 0.02)
    h = HomographyMapping(cam.homography())
    uv = np.random.default_rng(1).uniform([0, 0], [1280, 720], (100, 2))
    np.testing.assert_allclose(h(uv), cam(uv), atol=1e-9)


def test_homography_from_noisy_points_recovers_a_tilted_camera():
    true = np.array([[1e-3, 2e-5, -0.6], [3e-5, -1e-3, 0.4], [1e-6, 2e-6, 1.0]])
    uv = np.random.default_rng(2).uniform([0, 0], [1280, 720], (30, 2))
    xy = HomographyMapping(true)(uv)
    est = HomographyMapping(homography_from_points(uv, xy))
    np.testing.assert_allclose(est(uv), xy, atol=1e-9)


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.eye(2), np.full((3, 3), np.nan)])
def test_bad_homography_is_refused(bad):
    with pytest.raises(PerceptionError):
        HomographyMapping(bad)


def test_too_few_points_and_plane_above_camera_are_refused():
    with pytest.raises(PerceptionError):
        homography_from_points(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(PerceptionError):
        CameraPlaneMapping(D435_OVERHEAD, 1.5)
