"""The dm_env environment built with dm_control's composer (mogbench.envs.composer_env)."""

from __future__ import annotations

import json

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from mogbench.harness.declutter import Limits
from mogbench.harness.records import CLEARED
from mogbench.paths import benchmark_scene_path
from mogbench.scene.format import load_scene
from mogbench.envs.composer_env import make_environment
from mogbench.envs.policies import MethodPolicy


def run(env, policy=None, actions=None) -> list[dm_env.TimeStep]:
    """One episode from reset; the time steps."""
    steps = [env.reset()]
    if policy is not None:
        policy.reset(env.task.planner_rng)
    k = 0
    while not steps[-1].last():
        action = policy(steps[-1].observation) if policy is not None else actions[k]
        steps.append(env.step(action))
        k += 1
    return steps


class DeclutterConformanceTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's own conformance checks, with episodes short enough to end twice."""

    def make_object_under_test(self):
        return make_environment(random_state=0, limits={"max_attempts": 2})

    def make_action_sequence(self):
        # Three grasps: the episode ends (LAST) on the second, the third starts the next (FIRST).
        for x in (0.0, 0.05, -0.05):
            yield np.array([x, 0.0, 0.0])


def test_specs_are_the_workspace_and_the_padded_objects():
    env = make_environment(image=False, true_state=True)
    try:
        spec = env.action_spec()
        assert spec.shape == (3,)
        np.testing.assert_array_equal(spec.minimum, [-0.30, -0.22, -np.pi])
        np.testing.assert_array_equal(spec.maximum, [0.30, 0.22, np.pi])
        obs = env.observation_spec()
        assert set(obs) == {"ids", "vertices", "object_mask", "vertex_mask",
                            "true_ids", "true_vertices", "true_object_mask", "true_vertex_mask"}
        assert obs["vertices"].shape == (58, 16, 2)
    finally:
        env.close()


def test_same_random_state_gives_the_same_episodes():
    actions = [np.array([0.02, -0.05, 0.3]), np.array([-0.1, 0.1, 1.0])]

    def two_episodes(seed: int) -> list[dict]:
        env = make_environment(random_state=seed, image=False, limits={"max_attempts": 2})
        try:
            out = []
            for _ in range(2):
                run(env, actions=actions)
                out.append(env.task.core.episode.record().to_json())
            return out
        finally:
            env.close()

    first = two_episodes(4)
    assert two_episodes(4) == first
    assert first[0]["attempts"][0]["observed"] != first[1]["attempts"][0]["observed"]  # a new seed per episode
    assert two_episodes(5)[0]["attempts"][0]["observed"] != first[0]["attempts"][0]["observed"]


def test_mognet_through_composer_is_the_harness_episode():
    from mogbench.harness.episode import EpisodeSpec, run_episode

    limits = Limits(max_attempts=3)
    env = make_environment(episode_seed=2, scene_seed=2, limits={"max_attempts": 3}, rng_name="mognet", image=False)
    try:
        steps = run(env, MethodPolicy("mognet"))
        mine = env.task.core.episode.record().to_json()
        scene = env.task.core.scene
    finally:
        env.close()
    theirs = run_episode(EpisodeSpec("mognet", "seed_002", 2, scene.to_json(), scene.source, "frictional",
                                     limits=limits))["record"]
    for m, t in zip(mine["attempts"], theirs["attempts"], strict=True):
        for key in ("observed", "grasp", "outcome"):
            assert m[key] == t[key]
    assert mine["termination"] == theirs["termination"] and mine["in_box"] == theirs["in_box"]
    assert [s.reward for s in steps[1:]] == [len(t["outcome"]["in_box"]) for t in theirs["attempts"]]
    assert steps[-1].discount == 1.0  # the attempt cap truncates


def test_clearing_the_table_ends_with_discount_zero(tmp_path):
    doc = load_scene(benchmark_scene_path(0)).to_json()
    doc["objects"] = doc["objects"][:1]
    (tmp_path / "one.json").write_text(json.dumps(doc))
    env = make_environment(scene_file=str(tmp_path / "one.json"), limits={"max_attempts": 4}, rng_name="mognet",
                           image=False)
    try:
        steps = run(env, MethodPolicy("mognet"))
        assert env.task.core.termination == CLEARED
        assert steps[-1].last() and steps[-1].discount == 0.0 and steps[-1].reward == 1.0
    finally:
        env.close()


def test_composer_physics_mirrors_the_cell_and_renders_it():
    env = make_environment(random_state=1, limits={"max_attempts": 2})
    try:
        env.reset()
        step = env.step(np.array([0.0, 0.0, 0.0]))
        backend = env.task.core.backend
        np.testing.assert_array_equal(env.physics.data.qpos, backend.data.qpos)
        assert env.physics.data.time == backend.data.time > 0
        image = step.observation["image"]
        assert image.shape == (720, 1280, 3) and image.dtype == np.uint8
        # composer's camera over the mirror and the backend's own render of the cell agree
        # (up to a few pixels of rasterisation)
        differs = np.any(image != backend.render(), axis=-1)
        assert differs.mean() < 1e-3
    finally:
        env.close()


def test_the_mirror_is_the_cell_of_the_materials_file(tmp_path):
    """A materials file changes the backend's cell; the composer physics is compiled from that cell, not the
    default one (same solver settings, same gripper drive), so the mirror stays the same model."""
    f = tmp_path / "lab.toml"
    f.write_text("[materials.solver]\nnoslip_iterations = 7\n[materials.gripper]\ndrive_inertia_kg = 0.05\n")
    env = make_environment(random_state=1, limits={"max_attempts": 1}, image=False,
                           backend_options={"materials": str(f)})
    try:
        env.reset()
        backend = env.task.core.backend
        assert backend.model.opt.noslip_iterations == env.physics.model.opt.noslip_iterations == 7
        left = backend.model.joint("left_finger").id
        np.testing.assert_allclose(env.physics.model.dof_armature, backend.model.dof_armature)
        assert backend.model.dof_armature[backend.model.jnt_dofadr[left]] == pytest.approx(0.1)
    finally:
        env.close()


def test_only_the_mujoco_cell_can_be_mirrored():
    from mogbench.errors import ConfigError

    with pytest.raises(ConfigError, match="mirrors the MuJoCo cell"):
        make_environment(backend="test_harness_doubles:make_backend", image=False)
