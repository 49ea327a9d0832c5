"""MujocoBackend: the pick cycle end to end, outcomes read from physics, noise, bad input."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from mogbench.backends.base import Backend, Uncertainty
from mogbench.backends.mujoco.backend import MujocoBackend
from mogbench.backends.mujoco.timing import DEFAULT_TIME_MODEL
from mogbench.errors import BackendError, ConfigError
from mogbench.grasp import Grasp
from mogbench.paths import REPO_ROOT
from mogbench.scene.format import Scene, SceneObject, Workspace, save_scene


def rect(oid, cx, cy, w, l, mass=0.012):
    v = np.array([[cx - w / 2, cy - l / 2], [cx + w / 2, cy - l / 2], [cx + w / 2, cy + l / 2], [cx - w / 2, cy + l / 2]])
    return SceneObject(oid, v, 0.02, mass)


ISOLATED = Scene((rect(0, 0.1, 0.05, 0.025, 0.07), rect(1, -0.2, -0.1, 0.03, 0.03)))


def fresh(object_set="frictional", **kw):
    kw.setdefault("uncertainty", Uncertainty.none())
    b = MujocoBackend(object_set=object_set, **kw)
    b.reset(ISOLATED, np.random.default_rng(3))
    return b


@pytest.mark.parametrize("object_set", ["frictional", "low-friction"])
def test_isolated_prism_grasped_across_its_narrow_width_lands_in_the_box(object_set):
    b = fresh(object_set)
    assert isinstance(b, Backend) and b.name == "mujoco"
    out = b.execute(Grasp(0.1, 0.05, 0.0))
    assert out.in_box == (0,) and out.failure is None, out.to_json()
    assert out.final_opening_m == pytest.approx(0.025, abs=0.002)
    assert out.pushed == () and out.left_table == ()
    assert out.extra["lifted"] == [0]  # held at the end of the lift
    assert b.objects_on_table() == 1
    assert [o.id for o in b.observe().state.objects] == [1]


def test_a_delivered_object_is_taken_out_of_the_box_and_sleeps_on_the_floor():
    from mogbench.backends.mujoco.world import FLOOR_Z, STORE_XY

    b = fresh()
    assert b.execute(Grasp(0.1, 0.05, 0.0)).in_box == (0,)
    body = b.h.object_body[0]
    x, y, z = b.data.xpos[body]
    assert x > STORE_XY[0] - 1e-3 and y > STORE_XY[1] - 1e-3 and z == pytest.approx(FLOOR_Z + 0.01, abs=1e-3)
    # Picking the other object neither counts the stored one again nor wakes it.
    assert b.execute(Grasp(-0.2, -0.1, 0.0)).in_box == (1,)
    assert b.data.xpos[b.h.object_body[0]] == pytest.approx([x, y, z], abs=1e-4)
    assert not b.data.body_awake[body]
    assert b.objects_on_table() == 0


@pytest.mark.parametrize("z, unstable", [(None, False), (1.0, True)])
def test_an_object_far_away_is_a_blow_up_only_in_the_air(z, unstable):
    import mujoco

    from mogbench.backends.mujoco.world import FLOOR_Z

    b = fresh()
    qa = b.h.object_qpos[1]
    b.data.qpos[qa : qa + 3] = (3.5, 0.0, FLOOR_Z + 0.015 if z is None else z)  # lying on the floor, or launched
    mujoco.mj_forward(b.model, b.data)
    out = b.execute(Grasp(0.1, 0.05, 0.0))
    if unstable:
        assert out.in_box == () and "object 1 flew off" in out.failure
    else:
        assert out.in_box == (0,) and out.failure is None


def test_object_wider_than_the_stroke_fails_at_the_descent():
    b = fresh()
    # 100 mm along the closing axis: both pads (at +-45.5 mm) come down on its top
    wide = Scene((rect(0, 0.0, 0.0, 0.10, 0.03),))
    b.reset(wide, np.random.default_rng(0))
    out = b.execute(Grasp(0.0, 0.0, 0.0))
    assert out.in_box == ()
    assert "jaw came down on object 0" in out.failure


def test_jaw_coming_down_on_an_object_fails_cleanly_with_a_reason():
    b = fresh()
    # the right pad (centre 45.5 mm along the closing axis) lands on object 0's top
    out = b.execute(Grasp(0.1 - 0.0455, 0.05, 0.0))
    assert out.in_box == ()
    assert out.failure == "jaw came down on object 0 during the descent"
    assert out.final_opening_m is None
    # the arm retreated home; the next pick works
    assert b.execute(Grasp(0.1, 0.05, 0.0)).in_box == (0,)


def test_same_scene_grasp_and_seed_give_the_same_outcome():
    runs = []
    for _ in range(2):
        b = MujocoBackend()  # default noise: sigma_x, sigma_u from the paper
        b.reset(ISOLATED, np.random.default_rng(11))
        obs = b.observe()
        out = b.execute(Grasp(0.1, 0.05, 0.1))
        runs.append((obs.state.to_json(), out.to_json(), {k: v[0].tolist() for k, v in b.body_poses().items()}))
    assert runs[0] == runs[1]


def test_observation_noise_is_a_rigid_translation_per_object():
    b = MujocoBackend(uncertainty=Uncertainty(sigma_x=0.002, sigma_u_xy=0.0, sigma_u_theta=0.0))
    b.reset(ISOLATED, np.random.default_rng(5))
    true = b.true_state()
    shifts = []
    for _ in range(60):
        obs = b.observe()
        for o in obs.state.objects:
            d = o.vertices - true.by_id(o.id).vertices
            np.testing.assert_allclose(d, np.broadcast_to(d[0], d.shape), atol=1e-12)
            shifts.append(d[0])
    assert np.std(shifts) == pytest.approx(0.002, rel=0.25)
    assert obs.perception_time_s == DEFAULT_TIME_MODEL.perception_s
    # no noise: the true state
    exact = fresh()
    assert exact.observe().state.to_json() == exact.true_state().to_json()


def test_control_noise_perturbs_the_executed_grasp():
    b = MujocoBackend(uncertainty=Uncertainty(sigma_x=0.0, sigma_u_xy=0.002, sigma_u_theta=math.radians(2)))
    b.reset(ISOLATED, np.random.default_rng(8))
    out = b.execute(Grasp(0.1, 0.05, 0.0))
    d = np.subtract(out.executed, out.commanded)
    assert 0 < abs(d[0]) < 0.01 and 0 < abs(d[2]) < math.radians(10)
    assert fresh().execute(Grasp(0.1, 0.05, 0.0)).executed == Grasp(0.1, 0.05, 0.0)


def test_execution_time_is_robot_time_near_the_papers_cycle():
    b = fresh()
    b.observe()
    out = b.execute(Grasp(0.1, 0.05, 0.0))
    # Table II: ~11.3 s per attempt including ~0.35-1.8 s of planning
    assert 8.5 < out.execution_time_s < 11.5
    assert out.execution_time_s == pytest.approx(out.extra["motion_s"] + DEFAULT_TIME_MODEL.perception_s)
    assert b.robot_time_s() == pytest.approx(out.execution_time_s)
    # a slower robot takes longer
    slow = fresh(time_model=type(DEFAULT_TIME_MODEL)(transit_speed=0.2, approach_speed=0.05))
    assert slow.execute(Grasp(0.1, 0.05, 0.0)).extra["motion_s"] > out.extra["motion_s"] + 2


def test_bad_input_is_a_failed_attempt_not_a_crash():
    b = fresh()
    out = b.execute(Grasp(0.6, 0.0, 0.0))
    assert out.in_box == () and "outside the reachable area" in out.failure
    assert "not finite" in b.execute(Grasp(float("nan"), 0.0, 0.0)).failure
    assert b.robot_time_s() == 0.0  # the arm never moved
    # a workspace the UR5 cannot reach: IK fails before any motion
    far = Scene((rect(0, 1.2, 1.0, 0.03, 0.03),), workspace=Workspace((1.0, 1.4), (0.8, 1.2)))
    b.reset(far, np.random.default_rng(0))
    out = b.execute(Grasp(1.2, 1.0, 0.0))
    assert out.failure.startswith("unreachable") and out.extra["motion_s"] == 0.0
    with pytest.raises(ConfigError, match="unknown object set"):
        MujocoBackend(object_set="teflon")
    with pytest.raises(BackendError, match="reset"):
        MujocoBackend().observe()


def test_a_blow_up_ends_the_attempt_and_restores_the_world():
    b = fresh()
    before = b.true_state().to_json()
    dof = b.h.object_dof[1]
    b.data.qvel[dof + 3 : dof + 6] = 5000.0  # a numerically exploded object
    out = b.execute(Grasp(0.1, 0.05, 0.0))
    assert out.in_box == () and out.failure.startswith("simulation unstable")
    assert "object 1" in out.failure
    assert b.true_state().to_json() == before
    assert b.objects_on_table() == 2


def test_recorded_trajectory_and_body_poses():
    b = fresh(record=True)
    poses = b.body_poses()
    for name in ("table", "box", "obj_0", "obj_1", "shoulder_link", "wrist_3_link", "gripper_base", "left_finger"):
        pos, quat = poses[name]
        assert pos.shape == (3,) and quat.shape == (4,)
    out = b.execute(Grasp(0.1, 0.05, 0.0))
    traj = b.last_trajectory()
    t = np.array([s[0] for s in traj])
    assert np.all(np.diff(t) > 0)
    assert 10 <= len(traj) / out.extra["motion_s"] <= 20  # 10-20 Hz
    # the object rides with the gripper and ends in the box
    z = [s[1]["obj_0"][0][2] for s in traj]
    assert max(z) > 0.1 and traj[-1][1]["obj_0"][0][0] == pytest.approx(0.42, abs=0.1)
    assert fresh().execute(Grasp(0.1, 0.05, 0.0)) and fresh().last_trajectory() == []


def test_perception_mode_renders_and_calls_recover_state(monkeypatch):
    import mogbench.perception as perception

    seen = {}

    def fake(image, camera, object_height):
        seen.update(shape=image.shape, camera=camera, h=object_height)
        return ISOLATED.state()

    monkeypatch.setattr(perception, "recover_state", fake, raising=False)
    b = fresh(perception=True)
    try:
        obs = b.observe()
    except BackendError as e:
        pytest.skip(str(e))
    assert seen["shape"] == (720, 1280, 3) and seen["h"] == 0.02
    assert obs.image is not None and obs.image.shape == (720, 1280, 3)


def test_sim_cli_prints_the_outcome_as_json(tmp_path):
    scene_file = tmp_path / "scene.json"
    save_scene(ISOLATED, scene_file)
    png = tmp_path / "end.png"
    cmd = [sys.executable, "-m", "mogbench", "sim", "--scene", str(scene_file), "--grasp", "0.1", "0.05", "0",
           "--no-noise", "--json", "--png", str(png)]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO_ROOT, timeout=300)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["in_box"] == [0] and doc["failure"] is None and doc["execution_time_s"] > 5
    assert png.read_bytes()[:4] == b"\x89PNG"
    bad = subprocess.run(cmd[:-4] + ["--objects", "sticky", "--json"], capture_output=True, text=True, cwd=REPO_ROOT, timeout=300)
    assert bad.returncode == 2 and "unknown object set" in bad.stderr


def test_object_beyond_reach_is_seen_but_no_longer_counted_on_the_table():
    # Object 1 starts 6 cm beyond the workspace's +x edge: past the 3 cm reach margin.
    far = Scene((rect(0, 0.1, 0.05, 0.025, 0.07), rect(1, 0.36, 0.0, 0.03, 0.03)))
    b = MujocoBackend(uncertainty=Uncertainty.none())
    b.reset(far, np.random.default_rng(0))
    assert b.objects_on_table() == 1
    assert set(b.observe().state.ids) == {0, 1}  # the camera sees it; grasps must avoid it


def test_in_band_fractions_match_the_whole_true_state():
    """The backend rules out far objects by a bounding circle before it builds
    outlines; the fractions must be those of every object on the table."""
    from mogbench.geometry.jaws import in_band_area_fraction, to_grasp_frame
    from mogbench.gripper import ROBOTIQ_2F85 as g
    from mogbench.paths import benchmark_scene_path
    from mogbench.scene.format import load_scene

    b = MujocoBackend(uncertainty=Uncertainty.none())
    b.reset(load_scene(benchmark_scene_path(0)), np.random.default_rng(0))
    state = b.true_state()
    rng = np.random.default_rng(1)
    seen = 0
    for o in state.objects[:12]:
        grasp = Grasp(*(o.centroid + rng.normal(0, 0.01, 2)), float(rng.uniform(0, np.pi)))
        near = [s for s in state.objects
                if np.abs(to_grasp_frame(s.vertices, grasp.x, grasp.y, grasp.theta)[0]).min() <= g.max_opening / 2]
        frac = in_band_area_fraction([s.vertices for s in near], tuple(grasp), g.pad_width)
        expected = {str(s.id): round(float(f), 3) for s, f in zip(near, frac) if f > 0}
        assert b._in_band_fractions(grasp) == expected
        seen += len(expected)
    assert seen > 12  # the grasps reach into neighbours too
