"""Executors: serial, process pool and a local Ray give the same episodes."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import pytest
from test_harness_doubles import BACKEND, METHOD, toy_scene

from mogbench.errors import ConfigError
from mogbench.harness.declutter import Limits
from mogbench.harness.episode import EpisodeSpec, run_episode
from mogbench.harness.executors import resolve_executor, run_tasks, run_tasks_indexed
from mogbench.harness.records import strip_measured

TESTS_DIR = str(Path(__file__).resolve().parent)


def _specs(n=4):
    return [EpisodeSpec(METHOD, f"toy_{k}", k, toy_scene(6, seed=k).to_json(), "<test>", "low-friction",
                        backend=BACKEND, limits=Limits(max_consecutive_failures=5)) for k in range(n)]


def _by_scene(results):
    return {r["spec"]["scene_name"]: strip_measured(r) for r in results}


def test_resolve_executor():
    assert resolve_executor("auto", 1) == "serial"
    assert resolve_executor("auto", 2) == "process"
    for bad in [("nope", 1), ("serial", 2), ("auto", 0), ("process", True)]:
        with pytest.raises(ConfigError):
            resolve_executor(*bad)


def test_task_function_must_be_module_level():
    with pytest.raises(ConfigError, match="module-level"):
        list(run_tasks(lambda x: x, [1]))


def test_indexed_results_name_their_task():
    specs = _specs(3)
    for i, doc in run_tasks_indexed(run_episode, specs, workers=2, executor="process"):
        assert doc["spec"]["scene_name"] == specs[i].scene_name


def test_serial_process_and_ray_agree(monkeypatch):
    specs = _specs(4)
    serial = _by_scene(run_tasks(run_episode, specs))
    # the episodes differ from each other, so agreement below is not trivial
    assert len({str(v["record"]["in_box"]) + str(v["record"]["attempts"][0]["grasp"]) for v in serial.values()}) > 1
    process = _by_scene(run_tasks(run_episode, specs, workers=2, executor="process"))
    assert process == serial
    pytest.importorskip("ray")
    # Ray's workers import the toy world by name.
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([TESTS_DIR, os.environ.get("PYTHONPATH", "")]))
    ray_results = _by_scene(run_tasks(run_episode, specs, workers=2, executor="ray"))
    assert ray_results == serial


class _BlasThreadsPlanner:
    """Records how many threads the BLAS may use while the episode plans."""

    seen: list[int] = []

    def plan(self, state, random_state):  # noqa: ANN001, ANN201
        from test_harness_doubles import NearestPlanner
        from threadpoolctl import threadpool_info

        _BlasThreadsPlanner.seen += [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
        return NearestPlanner().plan(state, random_state)


def _blas_spec():  # noqa: ANN202
    from test_harness_doubles import SPEC

    return replace(SPEC, name="toy-blas", factory=lambda u: _BlasThreadsPlanner())


BLAS_SPEC = _blas_spec()


def test_episodes_plan_with_one_blas_thread():
    # Episodes are the unit of parallelism: a multi-threaded BLAS in each
    # worker oversubscribes the cores and inflates measured planning time.
    from threadpoolctl import threadpool_info, threadpool_limits

    if not any(i["user_api"] == "blas" for i in threadpool_info()):
        pytest.skip("numpy's BLAS is not visible to threadpoolctl here")
    _BlasThreadsPlanner.seen.clear()
    spec = replace(_specs(1)[0], method="test_harness_executors:BLAS_SPEC")
    with threadpool_limits(limits=2, user_api="blas"):  # what a 2-core machine gives a process by default
        run_episode(spec)
    assert _BlasThreadsPlanner.seen and set(_BlasThreadsPlanner.seen) == {1}
