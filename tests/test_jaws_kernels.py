"""The compiled band extent and jaw-collision test equal the numpy
functions of geometry.jaws exactly, and agree with shapely's geometry."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from mogbench.geometry.jaws import band_extents, jaw_collisions, to_grasp_frame
from mogbench.geometry.jaws_kernels import band_extent
from mogbench.gripper import ROBOTIQ_2F85 as G


def _random_polygons(rng: np.random.Generator, n: int, on_edges: bool = True) -> list[np.ndarray]:
    """Polygons of 3-8 vertices on circles 5-50 mm across (convex), and with
    ``on_edges`` some moved so that a vertex or an edge lies exactly on a band
    edge w = +-11 mm (not always convex then: the extent is defined anyway)."""
    polys = []
    for i in range(n):
        k = int(rng.integers(3, 9))
        r = rng.uniform(0.005, 0.025)
        a = np.sort(rng.uniform(0, 2 * np.pi, k))
        v = np.column_stack([r * np.cos(a), r * np.sin(a)]) + rng.uniform(-0.03, 0.03, 2)
        if on_edges and i % 5 == 0:
            v[:, 1] += 0.011 - v[0, 1]  # a vertex on the band edge
        if on_edges and i % 7 == 0:
            v[1, 1] = v[0, 1] = -0.011  # an edge along the other band edge
        polys.append(v)
    return polys


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_band_extent_equals_the_numpy_band_extents(dtype):
    rng = np.random.default_rng(0)
    half = dtype(0.011)
    missed = 0
    for v in _random_polygons(rng, 400):
        u, w = v[:, 0].astype(dtype), v[:, 1].astype(dtype)
        lo, hi = band_extents(u[:, None], w[:, None], float(half) if dtype is np.float64 else half)
        klo, khi = band_extent(u, w, half, dtype(np.inf))
        assert (klo, khi) == (lo[0], hi[0]), v
        missed += lo[0] > hi[0]
    assert 0 < missed < 400  # both outcomes exercised


def test_band_extent_refuses_arrays_of_another_precision():
    with pytest.raises(TypeError):
        band_extent(np.zeros(3, np.float32), np.zeros(3, np.float64), np.float32(0.011), np.float32(np.inf))


def _jaw_boxes(c: np.ndarray) -> list[shapely.Polygon]:
    """The two open jaws of candidate c as shapely rectangles (the definition)."""
    half, t, pw = G.max_opening / 2, G.finger_thickness, G.pad_width / 2
    rot = np.array([[np.cos(c[2]), -np.sin(c[2])], [np.sin(c[2]), np.cos(c[2])]])
    boxes = []
    for lo, hi in ((half, half + t), (-half - t, -half)):
        local = np.array([[lo, -pw], [hi, -pw], [hi, pw], [lo, pw]])
        boxes.append(shapely.Polygon(local @ rot.T + c[:2]))
    return boxes


def test_jaw_collisions_agree_with_shapely():
    rng = np.random.default_rng(1)
    polys = _random_polygons(rng, 12, on_edges=False)
    padded = np.stack([np.vstack([p, np.repeat(p[-1:], 8 - len(p), axis=0)]) for p in polys])
    cands = np.column_stack([rng.uniform(-0.06, 0.06, (300, 2)), rng.uniform(0, np.pi, 300)])
    hit = jaw_collisions(padded, cands, G.max_opening, G.pad_width, G.finger_thickness)
    shapes = [shapely.Polygon(p) for p in polys]
    truth = np.array([any(b.intersection(s).area > 1e-12 for b in _jaw_boxes(c) for s in shapes) for c in cands])
    near = np.array([any(b.distance(s) < 1e-9 and b.intersection(s).area <= 1e-12 for b in _jaw_boxes(c)
                         for s in shapes) for c in cands])  # touching only: either answer is geometry
    assert np.array_equal(hit[~near], truth[~near])
    assert 0 < hit.sum() < len(cands)


def test_to_grasp_frame_of_the_kernel_is_numpy_s():
    # The kernel's frame is u = dx cos + dy sin, w = -dx sin + dy cos, as to_grasp_frame's.
    rng = np.random.default_rng(2)
    v = rng.uniform(-0.05, 0.05, (6, 2))
    c = np.array([0.01, -0.02, 0.7])
    u, w = to_grasp_frame(v[:, None], np.array([c[0]]), np.array([c[1]]), np.array([c[2]]))
    lo, hi = band_extents(u, w, G.pad_width / 2)
    klo, khi = band_extent(np.ascontiguousarray(u[:, 0]), np.ascontiguousarray(w[:, 0]), G.pad_width / 2, np.inf)
    assert (klo, khi) == (lo[0], hi[0])
