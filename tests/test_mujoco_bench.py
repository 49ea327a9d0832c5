import argparse

from mogbench.backends.mujoco.bench import run_bench, scripted_grasp
from mogbench.paths import benchmark_scene_path
from mogbench.scene.format import load_scene


def test_bench_sim_reports_figures_from_real_picks():
    figures = run_bench(argparse.Namespace(scenes=1, picks=2, objects="frictional"))
    assert figures["picks"] == 2 and figures["objects_per_scene"] == 58
    assert figures["real_time_factor"] > 0 and figures["real_time_factor_cpu"] > 0
    assert 5 < figures["robot_s_per_pick"] < 12
    assert figures["objects_in_box"] >= 1  # the scripted grasps are real, collision-free picks
    # MuJoCo's stage timers, accumulated over the timed picks only
    us = figures["us_per_step"]
    assert us["mj_step"] > 0 and all(v >= 0 for v in us.values())
    assert us["collision_broad"] + us["collision_narrow"] + us["solver"] < us["mj_step"]
    assert 0 < figures["mj_step_share_of_wall"] < 1  # both on the wall clock: true under any load
    # 2 ms steps, 1 ms from the close to the release: a pick of 5-12 s is 2500-12000 steps
    assert 2500 < figures["steps_per_pick"] < 12000


def test_scripted_grasp_keeps_the_jaws_clear_of_other_objects():
    import numpy as np
    import shapely

    state = load_scene(benchmark_scene_path(0)).state()
    g = scripted_grasp(state)
    polys = [shapely.Polygon(o.vertices) for o in state.objects]
    ax = np.array([np.cos(g.theta), np.sin(g.theta)])
    for s in (-1, 1):
        pad = shapely.Point(np.array([g.x, g.y]) + s * 0.0485 * ax).buffer(0.004)
        assert not any(p.intersects(pad) for p in polys)


def test_bench_sim_splits_the_pick_into_its_phases():
    figures = run_bench(argparse.Namespace(scenes=1, picks=2, objects="frictional"))
    phases = figures["phases"]
    assert {"transit to the grasp", "descent", "closing", "lift", "transit to the box", "release"} <= set(phases)
    # the phases are the timed picks' servo loops: nearly all of their CPU, never more
    share = sum(p["cpu_share"] for p in phases.values())
    assert 0.7 < share <= 1.0
    # a held step (1 ms, objects in the jaws) costs more than an empty-handed one (2 ms)
    assert phases["transit to the box"]["us_per_step"] > phases["transit to the grasp"]["us_per_step"]
    assert phases["transit to the grasp"]["real_time_factor_cpu"] > phases["transit to the box"]["real_time_factor_cpu"]


def test_bench_cli_prints_a_table_of_rows_one_row_per_line(capsys, monkeypatch):
    import types

    from mogbench.cli import bench as cli_bench

    fake = types.SimpleNamespace(run_bench=lambda args: {
        "picks": 3, "phases": {"lift": {"cpu_share": 0.25, "us_per_step": 55.0}, "release": {"cpu_share": 0.06}}})
    monkeypatch.setattr(cli_bench.importlib, "import_module", lambda name: fake)
    assert cli_bench.run(argparse.Namespace(_bench_module="x", json=False)) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["picks", "3"]
    assert lines[1] == "phases"
    assert lines[2].split() == ["lift", "cpu_share", "0.25", "us_per_step", "55.0"]
    assert lines[3].split() == ["release", "cpu_share", "0.06"]


def test_resting_floor_steps_a_copy_of_a_sleeping_world():
    import mujoco
    import numpy as np

    from mogbench.backends.base import Uncertainty
    from mogbench.backends.mujoco.backend import MujocoBackend
    from mogbench.backends.mujoco.bench import resting_us_per_step

    b = MujocoBackend(object_set="frictional", uncertainty=Uncertainty.none())
    b.reset(load_scene(benchmark_scene_path(0)), np.random.default_rng(0))
    qpos, t, dt = b.data.qpos.copy(), b.data.time, b.model.opt.timestep
    assert resting_us_per_step(b.model, b.data, steps=100, blocks=2) > 0
    # the measured world is left as it was, timestep included
    assert np.array_equal(b.data.qpos, qpos) and b.data.time == t and b.model.opt.timestep == dt
    # the premise of the floor: left to rest, the clutter stays asleep and only the arm's trees move
    scratch = mujoco.MjData(b.model)
    mujoco.mj_copyData(scratch, b.model, b.data)
    for _ in range(300):
        mujoco.mj_step(b.model, scratch)
    assert scratch.nv_awake == b.model.nv - 6 * 58
    b.close()


def test_bench_sim_reports_the_resting_floor_and_its_ceiling():
    figures = run_bench(argparse.Namespace(scenes=1, picks=1, objects="frictional"))
    rest = figures["resting_us_per_step"]
    assert set(rest) == {"all_objects", "one_object"} and all(v > 0 for v in rest.values())
    # ceiling = robot time / (steps x the floor's cost): recomputed from the printed figures
    ceiling = figures["robot_s_per_pick"] / (figures["steps_per_pick"] * 1e-6 * rest["all_objects"])
    assert abs(figures["real_time_factor_cpu_ceiling"] - ceiling) < 0.02 * ceiling + 0.1
