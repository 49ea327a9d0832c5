"""``mogbench run`` end to end in the MuJoCo cell, for every method that
needs no trained model, on a small scene cut from benchmark scene 0."""

from __future__ import annotations

import json

import pytest
from test_cli_run import mogbench

from mogbench.harness.declutter import Limits
from mogbench.harness.episode import EpisodeSpec, run_episode
from mogbench.harness.executors import run_tasks
from mogbench.harness.records import strip_measured
from mogbench.paths import benchmark_scene_path
from mogbench.scene.format import Scene, load_scene, save_scene


def small_scene(n_clusters: int = 2, seed: int = 0) -> Scene:
    full = load_scene(benchmark_scene_path(seed))
    keep = sorted({o.cluster for o in full.objects})[:n_clusters]
    return Scene(tuple(o for o in full.objects if o.cluster in keep), seed=seed, workspace=full.workspace)


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes") / "small.json"
    save_scene(small_scene(), path)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("method", ["sog", "frictionless-mog"])
def test_method_runs_an_episode_with_sane_results(method, scene_file, tmp_path):
    out = tmp_path / method
    mogbench("run", "--method", method, "--scene", scene_file, "--out", out, "--max-attempts", "12", "-q")
    summary = json.loads((out / "summary.json").read_text())
    m = {k: v["mean"] for k, v in summary["metrics"].items()}
    assert 0 <= m["success_rate"] <= 100
    assert m["picks_per_hour"] > 0
    assert 0 <= m["cleared_pct"] <= 100
    doc = json.loads((out / "episodes" / "small.json").read_text())
    cleared = len(doc["record"]["in_box"])
    assert m["pick_attempts"] >= cleared / 4
    assert doc["spec"]["object_set"] == ("frictional" if method == "sog" else "low-friction")
    first = doc["record"]["attempts"][0]
    assert first["plan"]["tried"], "every candidate of the tried groups is recorded"
    assert first["outcome"]["execution_time_s"] > 0
    # the summary carries the episode's digest and kernels, so that another run can be checked against it
    from mogbench.harness.records import record_digest
    from mogbench.numerics import numerics_signature

    assert summary["episodes"][0]["record_digest"] == record_digest(doc["record"])
    assert summary["numerics"] == [doc["numerics"]] == [numerics_signature()]


@pytest.mark.slow
def test_mujoco_episodes_identical_serial_and_process():
    scenes = [small_scene(1, seed=s) for s in (1, 2)]
    specs = [EpisodeSpec("sog", f"s{k}", k, sc.to_json(), "<test>", "frictional",
                         limits=Limits(max_attempts=4))
             for k, sc in enumerate(scenes)]
    serial = {d["spec"]["scene_name"]: strip_measured(d) for d in run_tasks(run_episode, specs)}
    process = {d["spec"]["scene_name"]: strip_measured(d) for d in run_tasks(run_episode, specs, 2, "process")}
    assert serial == process
