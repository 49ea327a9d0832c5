import math

import numpy as np
import pytest

from mogbench.errors import PlanningError
from mogbench.learning.features import FeatureSpec, fold_theta, grasp_features, simplify_polygon

SQ = np.array([[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]])
TRI = np.array([[0.03, 0.0], [0.05, 0.0], [0.04, 0.02]])
WORLD = FeatureSpec(frame="world")


def slots(f: np.ndarray, spec: FeatureSpec = WORLD) -> np.ndarray:
    """(K, n_g_max, n_v, 2) view of the vertex part."""
    return f[:, :-1].reshape(len(f), spec.n_g_max, spec.n_v, 2)


def test_size_is_65_and_last_entry_is_folded_theta():
    c = np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.3 + math.pi], [0.01, 0.0, -2.0]])
    f = grasp_features([SQ, TRI], c)
    assert f.shape == (3, 65)
    np.testing.assert_allclose(f[:, -1], [0.3, 0.3, -2.0 + math.pi])
    # theta and theta + pi are the same grasp, hence the same features.
    np.testing.assert_allclose(f[0], f[1], atol=1e-12)


def test_world_frame_vertices_are_relative_to_grasp_centre_with_padding():
    # theta = 0: closing axis +x. The square's centroid is left of the
    # triangle's, so the square comes first; its start vertex is the one with
    # the smallest x, ties broken by smallest y: (-0.01, -0.01).
    g = np.array([[0.005, 0.002, 0.0]])
    f = slots(grasp_features([TRI, SQ], g, WORLD))[0]
    rel_sq = SQ - g[0, :2]
    # CCW from (-0.01,-0.01) is: (-0.01,-0.01) -> (0.01,-0.01) ... but the
    # start vertex is the smallest-x one: (-0.01,-0.01) and (-0.01,0.01) tie on
    # x, the smaller y wins.
    np.testing.assert_allclose(f[0, :4], rel_sq)
    np.testing.assert_allclose(f[0, 4:], np.repeat(rel_sq[-1:], 4, axis=0))  # padded with the last vertex
    rel_tri = TRI - g[0, :2]
    np.testing.assert_allclose(f[1, :3], rel_tri)
    np.testing.assert_allclose(f[1, 3:], np.repeat(rel_tri[-1:], 5, axis=0))
    # Group of 2 < 4 objects: padded with the last object's vertices.
    np.testing.assert_allclose(f[2], f[1])
    np.testing.assert_allclose(f[3], f[1])


def test_grasp_frame_rotates_into_closing_and_jaw_axes():
    theta = 0.7
    g = np.array([[0.01, -0.02, theta]])
    fw = slots(grasp_features([SQ, TRI], g, WORLD))
    fg = slots(grasp_features([SQ, TRI], g, FeatureSpec(frame="grasp")))
    c, j = np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])
    np.testing.assert_allclose(fg[..., 0], fw @ c, atol=1e-15)
    np.testing.assert_allclose(fg[..., 1], fw @ j, atol=1e-15)


def test_invariant_to_group_id_order_and_polygon_start_vertex():
    rng = np.random.default_rng(0)
    c = np.column_stack([rng.uniform(-0.02, 0.06, 40), rng.uniform(-0.02, 0.02, 40), rng.uniform(-3, 3, 40)])
    hexa = np.array([[0.0, 0.03], [0.01, 0.025], [0.015, 0.035], [0.01, 0.045], [0.0, 0.045], [-0.005, 0.035]])
    base = grasp_features([SQ, TRI, hexa], c)
    for polys in ([TRI, hexa, SQ], [np.roll(hexa, 2, axis=0), np.roll(SQ, 3, axis=0), np.roll(TRI, 1, axis=0)]):
        np.testing.assert_allclose(grasp_features(polys, c), base, atol=1e-15)


def test_objects_sorted_along_closing_axis():
    # theta = 1.5 (folded: itself): closing axis nearly +y, the lower object
    # comes first; theta = pi/2 folds to -pi/2, closing axis -y: upper first.
    low, high = SQ + [0.0, -0.03], SQ + [0.0, 0.03]
    f = slots(grasp_features([high, low], np.array([[0.0, 0.0, 1.5]]), WORLD))[0]
    assert f[0, :, 1].max() < 0 < f[1, :, 1].min()
    f2 = slots(grasp_features([low, high], np.array([[0.0, 0.0, math.pi / 2]]), WORLD))[0]
    assert f2[1, :, 1].max() < 0 < f2[0, :, 1].min()
    assert (f[2] == f[1]).all() and (f[3] == f[1]).all()


def test_more_than_four_objects_keeps_the_nearest_four():
    objs = [SQ + [0.03 * i, 0.0] for i in range(6)]  # centroids at x = 0, 0.03, ..., 0.15
    f = slots(grasp_features(objs, np.array([[0.0, 0.0, 0.0]]), WORLD))[0]
    np.testing.assert_allclose(f[:, 0, 0], [-0.01, 0.02, 0.05, 0.08])


def test_too_many_vertices_are_simplified_least_area_first():
    ang = np.linspace(0, 2 * np.pi, 11)[:-1]
    deca = 0.02 * np.column_stack([np.cos(ang), np.sin(ang)])
    deca[3] *= 1.3  # a spike: must survive
    v = simplify_polygon(deca, 8)
    assert len(v) == 8
    assert any(np.allclose(p, deca[3]) for p in v)
    f = grasp_features([deca], np.array([[0.0, 0.0, 0.0]]))
    assert f.shape == (1, 65) and np.isfinite(f).all()


def test_bad_inputs_raise_planning_error():
    with pytest.raises(PlanningError):
        grasp_features([SQ], np.zeros((3, 2)))
    with pytest.raises(PlanningError):
        grasp_features([], np.zeros((1, 3)))
    with pytest.raises(PlanningError):
        FeatureSpec(frame="camera")


def test_fold_theta_range():
    t = fold_theta(np.linspace(-10, 10, 101))
    assert (t >= -math.pi / 2).all() and (t < math.pi / 2).all()
