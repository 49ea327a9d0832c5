"""The decluttering metrics of the paper (Sec. VII-D, Table II), per episode
and over episodes as mean +- 95% confidence interval (Student t).

Per episode, with A the executed pick attempts and P all planner calls:
- success_rate: percent of A that moved at least one object into the box;
- picks_per_hour: objects in the box / ((robot time + planning time) / 3600 s),
  the backend's robot clock plus the measured planning time;
- grasped_per_attempt: objects in the box / |A| (objects that were lifted but
  fell before the box do not count: they were not picked);
- planning_time_s: mean wall-clock planning time per planner call in P;
- cleared_pct: percent of the initial objects that ended in the box (objects
  that left the table count as not cleared);
- pick_attempts: |A|.
An episode with no executed attempt has success rate and grasped per attempt 0.

Beyond the paper, ``picks_per_hour_cpu`` counts the planner's CPU time
(``time.process_time`` around each call) instead of its wall-clock time.
Wall-clock planning time grows when other jobs share the machine: on the
held-out split re-run beside the test suite (2026-12-18), Frictionless MOG's
planning took 1.06 s per attempt against 0.45 s idle and its PPH fell by 22,
while its success rate moved by under a point. Its CPU time does not grow so,
so runs made under different loads compare on it. It is None for records
that did not measure it, and not one of ``METRICS`` (Table II's columns are
the paper's).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

METRICS = ("success_rate", "picks_per_hour", "grasped_per_attempt", "planning_time_s", "cleared_pct", "pick_attempts")

LABELS = {
    "success_rate": "Success rate (%)",
    "picks_per_hour": "Picks per hour",
    "grasped_per_attempt": "Grasped Objs.",
    "planning_time_s": "Planning time (s)",
    "cleared_pct": "Cleared (%)",
    "pick_attempts": "Pick attempts",
}


@dataclass(frozen=True)
class EpisodeMetrics:
    success_rate: float
    picks_per_hour: float
    grasped_per_attempt: float
    planning_time_s: float
    cleared_pct: float
    pick_attempts: int
    picks_per_hour_cpu: float | None = None
    """Objects in the box per hour of robot time plus planning CPU time; None if an attempt lacks the latter."""

    def to_json(self) -> dict:
        return {k: (v if isinstance(v, int) or v is None else round(float(v), 6)) for k, v in asdict(self).items()}


def episode_metrics(record: Mapping) -> EpisodeMetrics:
    """Metrics of one episode from its JSON record (``EpisodeRecord.to_json``)."""
    attempts = record["attempts"]
    executed = [a for a in attempts if a["executed"]]
    n_exec = len(executed)
    successes = sum(1 for a in executed if a["outcome"]["in_box"])
    n_in_box = sum(len(a["outcome"]["in_box"]) for a in executed)
    planning = sum(a["planning_time_s"] for a in attempts)
    hours = (record["robot_time_s"] + planning) / 3600.0
    cpu = [a.get("planning_cpu_s") for a in attempts]
    cpu_hours = None if None in cpu else (record["robot_time_s"] + sum(cpu)) / 3600.0
    return EpisodeMetrics(
        success_rate=100.0 * successes / n_exec if n_exec else 0.0,
        picks_per_hour=n_in_box / hours if hours > 0 else 0.0,
        grasped_per_attempt=n_in_box / n_exec if n_exec else 0.0,
        planning_time_s=planning / len(attempts) if attempts else 0.0,
        cleared_pct=100.0 * n_in_box / record["n_objects"] if record["n_objects"] else 0.0,
        pick_attempts=n_exec,
        picks_per_hour_cpu=None if cpu_hours is None else (n_in_box / cpu_hours if cpu_hours > 0 else 0.0),
    )


@dataclass(frozen=True)
class Estimate:
    mean: float
    ci95: float | None
    """Half-width of the 95% Student-t interval; None for fewer than 2 values."""
    n: int

    def to_json(self) -> dict:
        return {
            "mean": round(self.mean, 6),
            "ci95": None if self.ci95 is None else round(self.ci95, 6),
            "n": self.n,
        }


def t_quantile_975(dof: int) -> float:
    """Two-sided 95% critical value of Student's t with ``dof`` degrees of freedom."""
    from scipy.stats import t

    return float(t.ppf(0.975, dof))


def mean_ci95(values: Sequence[float]) -> Estimate:
    n = len(values)
    if n == 0:
        return Estimate(math.nan, None, 0)
    mean = math.fsum(values) / n
    if n < 2:
        return Estimate(mean, None, n)
    var = math.fsum((v - mean) ** 2 for v in values) / (n - 1)
    return Estimate(mean, t_quantile_975(n - 1) * math.sqrt(var / n), n)


def summarize(episodes: Sequence[EpisodeMetrics]) -> dict[str, Estimate]:
    return {m: mean_ci95([float(getattr(e, m)) for e in episodes]) for m in METRICS}
