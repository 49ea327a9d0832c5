"""The decluttering loop of Alg. 1 (paper Sec. IV-A): observe the table, let
the planner create and rank groups and plan a grasp, execute it, repeat until
the table is clear or time runs out.

The planner owns lines 3-9 of Alg. 1 (groups, ranking, the walk over groups);
the loop owns the rest and the bookkeeping. What a grasp achieved is read
from the backend's outcome, i.e. from the world, never from the plan.

Caps, so that every episode ends:
- ``time_limit_s``: the episode clock (robot time + planning time) is checked
  before each planner call; the paper's "time remaining".
- ``max_attempts``: executed pick attempts. 200 is 2.5x Frictional SOG's mean
  in Table II (80.7) on 58 objects; no method that still makes progress hits it.
- ``max_consecutive_failures``: executed attempts in a row that put nothing
  in the box. A method stuck on an object it cannot pick ends its episode.
- ``max_consecutive_no_grasp``: planner calls in a row that found no grasp.
  Nothing is executed then, so the world does not change; only a fresh,
  differently perturbed observation can help, which is worth a few tries.
Objects that leave the table (fall off, or out of the workspace) are not
cleared; once the table holds no object the episode ends as ``cleared`` even
if some were lost, and percent cleared says how many made it to the box.
"""

from __future__ import annotations

import contextlib
import functools
import gc
import inspect
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from typing import Protocol

import numpy as np

from mogbench.backends.base import Backend, Observation
from mogbench.harness.records import (
    ATTEMPT_CAP,
    CLEARED,
    CONSECUTIVE_FAILURES,
    NO_GRASP,
    TIME_LIMIT,
    AttemptRecord,
    EpisodeRecord,
)
from mogbench.scene.format import Scene
from mogbench.state import State


@dataclass(frozen=True)
class Limits:
    time_limit_s: float = 1800.0
    max_attempts: int = 200
    max_consecutive_failures: int = 10
    max_consecutive_no_grasp: int = 3


class PlanLike(Protocol):
    @property
    def grasp(self): ...

    def to_json(self) -> dict: ...


class PlannerLike(Protocol):
    def plan(self, state: State, random_state: np.random.Generator) -> PlanLike: ...


AttemptCallback = Callable[[AttemptRecord, int], None]
"""Called after every planner call with the record and the initial object count."""


class Recorder(Protocol):
    """Watches an episode as it runs (``mogbench.replay.recorder.EpisodeRecorder``);
    it may read the backend but never changes what the loop does."""

    def on_reset(self, backend: Backend, scene: Scene) -> None: ...

    def on_observe(self, observation: Observation, backend: Backend) -> None: ...

    def on_attempt(self, record: AttemptRecord, observation: Observation, backend: Backend) -> None: ...


def declutter(
    backend: Backend,
    planner: PlannerLike,
    scene: Scene,
    limits: Limits,
    world_rng: np.random.Generator,
    planner_rng: np.random.Generator,
    on_attempt: AttemptCallback | None = None,
    recorder: Recorder | None = None,
) -> EpisodeRecord:
    """Run one episode on ``scene``; the backend is reset here."""
    backend.reset(scene, world_rng)
    if recorder is not None:
        recorder.on_reset(backend, scene)
    n_objects = len(scene.objects)
    attempts: list[AttemptRecord] = []
    in_box: list[int] = []
    left_table: list[int] = []
    planning_total = 0.0
    n_executed = 0
    failures_in_row = 0
    no_grasp_in_row = 0
    on_table = backend.objects_on_table()
    while True:
        robot_now = backend.robot_time_s()
        if on_table == 0:
            termination = CLEARED
            break
        if robot_now + planning_total >= limits.time_limit_s:
            termination = TIME_LIMIT
            break
        if n_executed >= limits.max_attempts:
            termination = ATTEMPT_CAP
            break
        if failures_in_row >= limits.max_consecutive_failures:
            termination = CONSECUTIVE_FAILURES
            break
        if no_grasp_in_row >= limits.max_consecutive_no_grasp:
            termination = NO_GRASP
            break

        episode_start = robot_now + planning_total
        obs = backend.observe()
        if recorder is not None:
            recorder.on_observe(obs, backend)
        t0 = time.perf_counter()
        plan = planner.plan(obs.state, planner_rng)
        dt = time.perf_counter() - t0
        planning_total += dt
        grasp = plan.grasp
        outcome = None
        if grasp is None:
            no_grasp_in_row += 1
        else:
            no_grasp_in_row = 0
            n_executed += 1
            outcome = backend.execute(grasp)
            in_box.extend(outcome.in_box)
            left_table.extend(outcome.left_table)
            failures_in_row = 0 if outcome.in_box else failures_in_row + 1
            on_table = backend.objects_on_table()
        robot_end = backend.robot_time_s()
        with _gc_paused():
            record = AttemptRecord(
                index=len(attempts),
                observed=obs.state.to_json(),
                plan=_plan_json(plan),
                grasp=None if grasp is None else _grasp_json(grasp),
                planning_time_s=dt,
                outcome=None if outcome is None else outcome.to_json(),
                execution_time_s=0.0 if outcome is None else float(outcome.execution_time_s),
                robot_time_start_s=float(robot_now),
                robot_time_end_s=float(robot_end),
                episode_time_start_s=float(episode_start),
                episode_time_end_s=float(robot_end + planning_total),
                perception_time_s=float(obs.perception_time_s),
                objects_on_table_after=int(on_table),
                cleared_after=len(in_box),
            )
        attempts.append(record)
        if recorder is not None:
            recorder.on_attempt(record, obs, backend)
        if on_attempt is not None:
            on_attempt(record, n_objects)
    return EpisodeRecord(
        n_objects=n_objects,
        attempts=tuple(attempts),
        termination=termination,
        robot_time_s=float(backend.robot_time_s()),
        planning_time_s=planning_total,
        in_box=tuple(in_box),
        left_table=tuple(left_table),
        objects_on_table_end=int(on_table),
        limits=asdict(limits),
    )


@contextlib.contextmanager
def _gc_paused() -> Iterator[None]:
    """An attempt's record is tens of thousands of small lists (every
    candidate of every group tried); while they are built, the cyclic garbage
    collector would rescan the growing episode record over and over (2/3 of
    the harness's time for Frictionless MOG). The record holds no cycles."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _plan_json(plan: PlanLike) -> dict:
    # mu-MOG's Plan leaves its candidates out unless asked; the record keeps them all.
    if "with_candidates" in _to_json_params(type(plan)):
        return plan.to_json(with_candidates=True)  # type: ignore[call-arg]
    return plan.to_json()


@functools.cache
def _to_json_params(cls: type) -> frozenset[str]:
    return frozenset(inspect.signature(cls.to_json).parameters)


def _grasp_json(grasp) -> dict:
    return {"x": float(grasp[0]), "y": float(grasp[1]), "theta": float(grasp[2])}
