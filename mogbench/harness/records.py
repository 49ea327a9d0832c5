"""What one decluttering episode leaves behind: one record per pick attempt
(and per planner call that found no grasp), plus how the episode ended.

Everything here is plain JSON once ``to_json`` is called, so a record can be
saved, compared across executors and replayed later without mogbench's
planning code. Times are on two clocks: *robot time* (the backend's clock,
motion and perception) and *episode time* (robot time plus the planning
time spent so far, the clock of the paper's picks per hour).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

# Ways an episode ends (see harness.declutter for the caps).
CLEARED = "cleared"
TIME_LIMIT = "time_limit"
ATTEMPT_CAP = "attempt_cap"
CONSECUTIVE_FAILURES = "consecutive_failures"
NO_GRASP = "no_grasp"
TERMINATIONS = (CLEARED, TIME_LIMIT, ATTEMPT_CAP, CONSECUTIVE_FAILURES, NO_GRASP)

# Fields measured on the wall clock (planning time, and what depends on it:
# the episode clock and picks per hour) differ from run to run; everything
# else is a pure function of the episode's specification. Comparisons of runs
# across executors leave these out.
MEASURED_FIELDS = frozenset({"planning_time_s", "planning_cpu_s", "episode_time_start_s", "episode_time_end_s",
                             "picks_per_hour", "picks_per_hour_cpu", "wall_time_s"})


@dataclass(frozen=True)
class AttemptRecord:
    index: int
    """0-based index of the planner call in the episode."""
    observed: list
    """The state the planner saw (``State.to_json``)."""
    plan: dict
    """The planner's account: groups tried, every candidate with gamma and N_g or score, the chosen grasp."""
    grasp: dict | None
    """The grasp sent to the backend, or None when the planner found none (nothing executed)."""
    planning_time_s: float
    """Wall-clock time of the planner call, measured by the harness."""
    outcome: dict | None
    """``Outcome.to_json`` of the executed attempt, None if nothing was executed."""
    execution_time_s: float
    robot_time_start_s: float
    robot_time_end_s: float
    episode_time_start_s: float
    episode_time_end_s: float
    perception_time_s: float
    objects_on_table_after: int
    cleared_after: int
    """Objects in the box after this attempt, over the whole episode."""
    planning_cpu_s: float | None = None
    """CPU time of this process during the planner call (``time.process_time``): unlike the wall clock, it does
    not grow when other jobs share the machine. None where it was not measured (records before 2026-12-18, and
    attempts driven from outside the harness's ``Episode.step``)."""

    @property
    def executed(self) -> bool:
        return self.grasp is not None

    @property
    def n_in_box(self) -> int:
        return 0 if self.outcome is None else len(self.outcome["in_box"])

    def to_json(self) -> dict:
        return {
            "index": self.index,
            "executed": self.executed,
            "observed": self.observed,
            "plan": self.plan,
            "grasp": self.grasp,
            "planning_time_s": round(self.planning_time_s, 6),
            "planning_cpu_s": None if self.planning_cpu_s is None else round(self.planning_cpu_s, 6),
            "outcome": self.outcome,
            "execution_time_s": round(self.execution_time_s, 6),
            "robot_time_start_s": round(self.robot_time_start_s, 6),
            "robot_time_end_s": round(self.robot_time_end_s, 6),
            "episode_time_start_s": round(self.episode_time_start_s, 6),
            "episode_time_end_s": round(self.episode_time_end_s, 6),
            "perception_time_s": round(self.perception_time_s, 6),
            "objects_on_table_after": self.objects_on_table_after,
            "cleared_after": self.cleared_after,
        }


@dataclass(frozen=True)
class EpisodeRecord:
    n_objects: int
    """Objects on the table at the start."""
    attempts: tuple[AttemptRecord, ...]
    termination: str
    robot_time_s: float
    """Robot time at the end of the episode."""
    planning_time_s: float
    """Sum of all planner calls."""
    in_box: tuple[int, ...]
    left_table: tuple[int, ...]
    objects_on_table_end: int
    limits: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {
            "n_objects": self.n_objects,
            "termination": self.termination,
            "robot_time_s": round(self.robot_time_s, 6),
            "planning_time_s": round(self.planning_time_s, 6),
            "in_box": list(self.in_box),
            "left_table": list(self.left_table),
            "objects_on_table_end": self.objects_on_table_end,
            "limits": self.limits,
            "attempts": [a.to_json() for a in self.attempts],
        }


def strip_measured(obj: object) -> object:
    """A copy of a JSON document without wall-clock fields, for comparisons."""
    if isinstance(obj, dict):
        return {k: strip_measured(v) for k, v in obj.items() if k not in MEASURED_FIELDS}
    if isinstance(obj, list):
        return [strip_measured(v) for v in obj]
    return obj


def record_digest(record: object) -> str:
    """A digest of an episode's record without its wall-clock fields: two runs
    of an episode agree bit for bit iff their digests do (floats as repr)."""
    import hashlib
    import json

    text = json.dumps(strip_measured(record), sort_keys=True, separators=(",", ":"), allow_nan=True)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()[:16]


def same_records(a: Mapping[str, str | None], b: Mapping[str, str | None]) -> tuple[int, int] | None:
    """Of the scenes two runs share (scene -> record digest), how many replayed bit for bit, and how
    many they share; None if either lacks a digest for one of them (written before digests were kept)."""
    common = [s for s in a if s in b]
    if any(a[s] is None or b[s] is None for s in common):
        return None
    return sum(a[s] == b[s] for s in common), len(common)
