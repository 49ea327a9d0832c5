"""``bench planning``: Alg. 1 with a scorer, or a method's own planner (its
group comparison included), timed on benchmark scenes decluttered on paper."""

from __future__ import annotations

import argparse

import pytest

from mogbench.errors import ConfigError
from mogbench.planning.bench import run_bench


def args(**kw) -> argparse.Namespace:
    base = dict(mu=0.5, mc=20, plans_per_scene=3, seeds=1, scorer="area", conditions="parallel-jaw", method=None)
    return argparse.Namespace(**{**base, **kw})


def test_a_methods_planner_is_timed_with_its_own_walk():
    plain = run_bench(args(scorer="mognet-plus"))
    groups = run_bench(args(method="mognet-plus-groups"))
    assert plain["compare_groups"] == 0 and plain["method"] is None
    assert groups["compare_groups"] >= 1 and groups["scorer"] == "mognet-plus"
    assert groups["plans"] == plain["plans"] == 3
    assert groups["grasps_found"] == 3
    # The planning thread's CPU time cannot exceed the wall-clock time it took.
    for r in (plain, groups):
        assert 0 < r["median_cpu_ms"] <= r["median_ms"] * 1.01 + 0.1


def test_an_unknown_method_is_refused_by_name():
    with pytest.raises(ConfigError, match="nonesuch"):
        run_bench(args(method="nonesuch"))
