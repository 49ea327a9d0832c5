"""The decluttering loop of Alg. 1 (paper Sec. IV-A): observe the table, let
the planner create and rank groups and plan a grasp, execute it, repeat until
the table is clear or time runs out.

``Episode`` is that loop in steps (reset, observe, attempt, termination,
record) so that other drivers (the MOGB protocols, an environment API) run
the same bookkeeping; ``declutter`` is the loop over it. A task other than
decluttering adds a ``StopRule``, checked before the clearing check.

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


class StopRule(Protocol):
    """A task's own way to end an episode, checked before the caps
    (``harness.protocols``): a termination name, or None to go on."""

    def __call__(self, episode: Episode) -> str | None: ...


class Episode:
    """One episode on one scene, stepped from outside: the loop of Alg. 1
    without the loop, so decluttering (``declutter``), the MOGB protocols
    (``harness.protocols``) and an environment API drive the same code.

    ``reset()`` puts the world in the scene; then, while not ``done``:
    ``observe()`` (one observation), ``attempt(plan, planning_time_s)`` (the
    plan's grasp executed, or nothing when it is None) and the returned
    ``AttemptRecord``; ``record()`` gives the episode's record at any time.
    ``step(planner, rng)`` is one observe-plan-attempt, timing the planner.
    """

    def __init__(self, backend: Backend, scene: Scene, limits: Limits, world_rng: np.random.Generator,
                 recorder: Recorder | None = None, stop: StopRule | None = None) -> None:
        self.backend = backend
        self.scene = scene
        self.limits = limits
        self.world_rng = world_rng
        self.recorder = recorder
        self.stop = stop
        self.n_objects = len(scene.objects)
        self._reset_counters()
        self._started = False

    def _reset_counters(self) -> None:
        self.attempts: list[AttemptRecord] = []
        self.in_box: list[int] = []
        self.left_table: list[int] = []
        self.planning_total = 0.0
        self.n_executed = 0
        self.failures_in_row = 0
        self.no_grasp_in_row = 0
        self.on_table = self.n_objects
        self._pending: tuple[Observation, float, float] | None = None
        self._ended: str | None = None

    def reset(self) -> None:
        """Reset the backend to the scene (drawing from ``world_rng``) and the counters."""
        self.backend.reset(self.scene, self.world_rng)
        if self.recorder is not None:
            self.recorder.on_reset(self.backend, self.scene)
        self._reset_counters()
        self.on_table = self.backend.objects_on_table()
        self._started = True

    @property
    def termination(self) -> str | None:
        """How the episode ended, or None while it runs: the task's stop rule,
        cleared, then the caps, in the order of the module docstring. Once
        not None it stays (until ``reset``): nothing may be attempted after."""
        if self._ended is None:
            self._ended = self._check()
        return self._ended

    def _check(self) -> str | None:
        limits = self.limits
        # The task's own end first: an apt trial whose last pick cleared the table reached its target.
        if self.stop is not None and (reason := self.stop(self)) is not None:
            return reason
        if self.on_table == 0:
            return CLEARED
        if self.backend.robot_time_s() + self.planning_total >= limits.time_limit_s:
            return TIME_LIMIT
        if self.n_executed >= limits.max_attempts:
            return ATTEMPT_CAP
        if self.failures_in_row >= limits.max_consecutive_failures:
            return CONSECUTIVE_FAILURES
        if self.no_grasp_in_row >= limits.max_consecutive_no_grasp:
            return NO_GRASP
        return None

    @property
    def done(self) -> bool:
        return self.termination is not None

    def observe(self) -> Observation:
        """Look at the table; the next ``attempt`` is recorded against this observation."""
        if not self._started:
            raise RuntimeError("Episode.observe before reset")
        if self.done:
            raise RuntimeError(f"Episode.observe after the episode ended ({self._ended})")
        robot_now = self.backend.robot_time_s()
        obs = self.backend.observe()
        if self.recorder is not None:
            self.recorder.on_observe(obs, self.backend)
        self._pending = (obs, robot_now, robot_now + self.planning_total)
        return obs

    def attempt(self, plan: PlanLike, planning_time_s: float = 0.0, planning_cpu_s: float | None = None) -> AttemptRecord:
        """Execute ``plan.grasp`` (nothing when None), update the counters and
        return the attempt's record; ``planning_time_s`` (wall clock) joins the
        episode clock, ``planning_cpu_s`` is recorded beside it."""
        if self._pending is None:
            raise RuntimeError("Episode.attempt needs an observe() first")
        obs, robot_now, episode_start = self._pending
        self._pending = None
        backend = self.backend
        self.planning_total += planning_time_s
        grasp = plan.grasp
        outcome = None
        if grasp is None:
            self.no_grasp_in_row += 1
        else:
            self.no_grasp_in_row = 0
            self.n_executed += 1
            outcome = backend.execute(grasp)
            self.in_box.extend(outcome.in_box)
            self.left_table.extend(outcome.left_table)
            self.failures_in_row = 0 if outcome.in_box else self.failures_in_row + 1
            self.on_table = backend.objects_on_table()
        robot_end = backend.robot_time_s()
        with _gc_paused():
            record = AttemptRecord(
                index=len(self.attempts),
                observed=obs.state.to_json(),
                plan=_plan_json(plan),
                grasp=None if grasp is None else _grasp_json(grasp),
                planning_time_s=planning_time_s,
                outcome=None if outcome is None else outcome.to_json(),
                execution_time_s=0.0 if outcome is None else float(outcome.execution_time_s),
                robot_time_start_s=float(robot_now),
                robot_time_end_s=float(robot_end),
                episode_time_start_s=float(episode_start),
                episode_time_end_s=float(robot_end + self.planning_total),
                perception_time_s=float(obs.perception_time_s),
                objects_on_table_after=int(self.on_table),
                cleared_after=len(self.in_box),
                planning_cpu_s=planning_cpu_s,
            )
        self.attempts.append(record)
        if self.recorder is not None:
            self.recorder.on_attempt(record, obs, backend)
        return record

    def step(self, planner: PlannerLike, planner_rng: np.random.Generator) -> AttemptRecord:
        """Observe, plan (timed on the wall clock and in CPU time) and attempt."""
        obs = self.observe()
        t0, c0 = time.perf_counter(), time.process_time()
        plan = planner.plan(obs.state, planner_rng)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return self.attempt(plan, wall, cpu)

    def record(self) -> EpisodeRecord:
        return EpisodeRecord(
            n_objects=self.n_objects,
            attempts=tuple(self.attempts),
            termination=self.termination or "running",
            robot_time_s=float(self.backend.robot_time_s()),
            planning_time_s=self.planning_total,
            in_box=tuple(self.in_box),
            left_table=tuple(self.left_table),
            objects_on_table_end=int(self.on_table),
            limits=asdict(self.limits),
        )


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
    return drive(Episode(backend, scene, limits, world_rng, recorder), planner, planner_rng, on_attempt)


def drive(episode: Episode, planner: PlannerLike, planner_rng: np.random.Generator,
          on_attempt: AttemptCallback | None = None) -> EpisodeRecord:
    """Reset ``episode`` and step it with ``planner`` until it ends: the loop
    of every task (a task differs only in the episode's stop rule and in
    which planner, or which count, is asked)."""
    episode.reset()
    while not episode.done:
        record = episode.step(planner, planner_rng)
        if on_attempt is not None:
            on_attempt(record, episode.n_objects)
    return episode.record()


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
