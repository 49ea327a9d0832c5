"""Table II's metrics (Sec. VII-D) and the Student-t confidence interval."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mogbench.harness.metrics import EpisodeMetrics, episode_metrics, mean_ci95, summarize


def _attempt(in_box, planning=0.5, executed=True):
    return {"executed": executed, "planning_time_s": planning,
            "outcome": {"in_box": list(in_box)} if executed else None}


def test_episode_metrics_by_hand():
    rec = {"n_objects": 10, "robot_time_s": 70.0,
           "attempts": [_attempt([1, 2]), _attempt([]), _attempt([3]), _attempt([], executed=False),
                        _attempt([4, 5, 6])]}
    m = episode_metrics(rec)
    assert m.pick_attempts == 4
    assert m.success_rate == pytest.approx(75.0)
    assert m.grasped_per_attempt == pytest.approx(6 / 4)
    assert m.planning_time_s == pytest.approx(0.5)
    assert m.cleared_pct == pytest.approx(60.0)
    # 6 objects in (70 s robot + 2.5 s planning)
    assert m.picks_per_hour == pytest.approx(6 / (72.5 / 3600))


def test_episode_without_attempts():
    m = episode_metrics({"n_objects": 5, "robot_time_s": 0.0, "attempts": []})
    assert (m.success_rate, m.picks_per_hour, m.grasped_per_attempt, m.pick_attempts) == (0.0, 0.0, 0.0, 0)


@pytest.mark.parametrize("n, t", [(2, 12.706205), (5, 2.776445), (10, 2.262157), (30, 2.045230)])
def test_ci95_uses_student_t(n, t):
    values = np.arange(n, dtype=float) ** 1.5
    est = mean_ci95(list(values))
    assert est.mean == pytest.approx(values.mean())
    assert est.ci95 == pytest.approx(t * values.std(ddof=1) / math.sqrt(n), rel=1e-5)


def test_ci95_degenerate_cases():
    assert mean_ci95([3.0]).ci95 is None and mean_ci95([3.0]).mean == 3.0
    assert mean_ci95([2.0, 2.0, 2.0]).ci95 == 0.0
    assert mean_ci95([]).n == 0


def test_summarize_covers_every_metric():
    eps = [EpisodeMetrics(50.0 + k, 200.0, 0.6, 0.1, 98.0, 80 + k) for k in range(4)]
    s = summarize(eps)
    assert s["success_rate"].mean == pytest.approx(51.5)
    assert s["pick_attempts"].mean == pytest.approx(81.5)
    assert s["picks_per_hour"].ci95 == 0.0


def test_pph_with_planning_cpu_time_counts_the_cpu_instead_of_the_wall_clock():
    """A planner that waited for the CPU (wall 2 s, CPU 0.5 s per call) loses PPH on the wall clock only."""
    attempts = [{**_attempt([k]), "planning_time_s": 2.0, "planning_cpu_s": 0.5} for k in range(4)]
    m = episode_metrics({"n_objects": 4, "robot_time_s": 40.0, "attempts": attempts})
    assert m.picks_per_hour == pytest.approx(4 / (48.0 / 3600))
    assert m.picks_per_hour_cpu == pytest.approx(4 / (42.0 / 3600))
    assert m.to_json()["picks_per_hour_cpu"] == pytest.approx(m.picks_per_hour_cpu, abs=1e-6)
    # one attempt without it (a record written before it was measured): not a number made up
    attempts[2] = _attempt([2])
    m = episode_metrics({"n_objects": 4, "robot_time_s": 40.0, "attempts": attempts})
    assert m.picks_per_hour_cpu is None and m.to_json()["picks_per_hour_cpu"] is None
