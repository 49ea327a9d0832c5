import json

import numpy as np
import pytest
import shapely

from mogbench.errors import SceneError, SceneGenerationError
from mogbench.paths import benchmark_scene_path
from mogbench.scene.format import load_scene, parse_scene
from mogbench.scene.generate import SceneParams, generate_scene
from mogbench.scene.objects import load_object_set


def test_object_set_is_58_prisms_of_3_to_8_sides_that_fit_the_gripper():
    objs = load_object_set().objects
    assert len(objs) == 58
    sides = np.bincount([o.n_sides for o in objs], minlength=9)[3:]
    assert sides.min() >= 9 and sides.max() <= 10
    from mogbench.geometry import min_width

    widths = [min_width(o.vertices) for o in objs]
    assert 0.0145 <= min(widths) and max(widths) <= 0.0305
    assert all(o.mass > 0 and o.height > 0 for o in objs)


@pytest.mark.parametrize("seed", range(10))
def test_benchmark_scenes_are_valid_and_reproducible(seed):
    path = benchmark_scene_path(seed)
    scene = load_scene(path)
    assert len(scene.objects) == 58 and len(scene.clusters) == 17
    assert sorted(o.id for o in scene.objects) == list(range(58))
    for o in scene.objects:
        assert scene.workspace.contains(o.vertices).all()
    polys = [shapely.Polygon(o.vertices) for o in scene.objects]
    for i in range(len(polys)):
        for j in range(i + 1, len(polys)):
            assert polys[i].intersection(polys[j]).area == 0.0
    regenerated = json.dumps(generate_scene(seed).to_json(), indent=1) + "\n"
    assert regenerated == path.read_text(), "benchmark scene file differs from its generator"


def test_clusters_follow_the_footnote():
    scene = generate_scene(11)
    for c in scene.clusters:
        axis = np.array([np.cos(c["direction"]), np.sin(c["direction"])])
        normal = np.array([-axis[1], axis[0]])
        for oid in c["objects"]:
            v = scene.by_id(oid).vertices
            e = np.roll(v, -1, axis=0) - v
            k = int(np.argmax(np.linalg.norm(e, axis=1)))
            mid = v[k] + e[k] / 2
            rel = mid - np.array(c["centre"])
            assert abs(rel @ normal) <= 0.009 + 1e-6  # on the diameter, up to the 0.9 cm noise
            assert abs(rel @ axis) <= c["length"] / 2 + 1e-6


def test_different_seeds_differ():
    a, b = generate_scene(100), generate_scene(101)
    assert json.dumps(a.to_json()["objects"]) != json.dumps(b.to_json()["objects"])


def test_impossible_scene_is_a_clear_error():
    from mogbench.scene.format import Workspace

    with pytest.raises(SceneGenerationError, match="could not place"):
        generate_scene(0, workspace=Workspace((-0.05, 0.05), (-0.05, 0.05)), params=SceneParams(scene_attempts=2, cluster_attempts=3))


def _doc(objects):
    return {"schema": "mogbench.scene/1", "seed": None, "objects": objects}


SQ = [[0, 0], [0.02, 0], [0.02, 0.02], [0, 0.02]]


@pytest.mark.parametrize(
    "objects, pattern",
    [
        ([{"id": 4, "vertices": [[0, 0], [0.04, 0], [0.02, 0.005], [0.02, 0.03]]}], "object 4.*not convex"),
        ([{"id": 5, "vertices": [[0, 0], [0.01, 0]]}], "object 5.*at least 3"),
        ([{"id": 6, "vertices": [[0, 0], [0.01, 0], [float("nan"), 0.01]]}], "object 6.*NaN"),
        ([{"id": 1, "vertices": SQ}, {"id": 1, "vertices": [[0.1, 0], [0.12, 0], [0.12, 0.02]]}], "duplicate object id 1"),
        ([{"id": 1, "vertices": SQ}, {"id": 2, "vertices": [[0.01, 0.01], [0.03, 0.01], [0.03, 0.03]]}], "objects 1 and 2 overlap"),
        ([{"id": "a", "vertices": SQ}], "id must be an integer"),
    ],
)
def test_bad_scenes_are_refused_naming_the_object(objects, pattern):
    with pytest.raises(SceneError, match=pattern):
        parse_scene(_doc(objects), "bad.json")


def test_unknown_schema_is_refused():
    with pytest.raises(SceneError, match="unknown scene schema"):
        parse_scene({"schema": "mogbench.scene/9", "objects": [{"id": 0, "vertices": SQ}]}, "x.json")


def test_unreadable_and_invalid_json_files(tmp_path):
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(SceneError, match="not valid JSON"):
        load_scene(bad)
