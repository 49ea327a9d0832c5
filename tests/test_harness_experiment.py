"""Experiment files and options: seeds, merging, validation, the shipped TOMLs."""

from __future__ import annotations

import math

import pytest

from mogbench.errors import ConfigError
from mogbench.harness.experiment import build_experiment, load_toml, parse_seeds
from mogbench.harness.seeding import episode_rngs
from mogbench.paths import EXPERIMENTS_DIR


@pytest.mark.parametrize("value, seeds", [(3, (0, 1, 2)), ("3", (0, 1, 2)), ("0,4,2", (0, 4, 2)),
                                          ("2-4", (2, 3, 4)), ([5, 1], (5, 1))])
def test_parse_seeds(value, seeds):
    assert parse_seeds(value) == seeds


@pytest.mark.parametrize("value", [0, -1, "x", "1,,2", "1,1", "4-2", [1, "a"], [], True, 1.5, "1.5"])
def test_parse_seeds_rejects(value):
    with pytest.raises(ConfigError, match="invalid seed list"):
        parse_seeds(value)


def test_cli_overrides_file_and_defaults_fill_the_rest():
    exp = build_experiment({"methods": ["sog"], "seeds": 4, "max_attempts": 7, "uncertainty": {"sigma_x": 0.001}},
                           {"seeds": "1,2", "sigma_u_theta_deg": 4.0, "max_attempts": None})
    assert [s.seed for s in exp.scenes] == [1, 2] and exp.scenes[0].name == "seed_001"
    assert exp.limits.max_attempts == 7 and exp.limits.time_limit_s == 1800.0
    assert exp.uncertainty.sigma_x == 0.001 and exp.uncertainty.sigma_u_theta == pytest.approx(math.radians(4))
    assert exp.object_set_of("sog") == "frictional"
    forced = build_experiment({"methods": "frictionless-mog"}, {"object_set": "frictional", "seeds": 1})
    assert forced.object_set_of("frictionless-mog") == "frictional"


@pytest.mark.parametrize("file, cli, message", [
    ({}, {}, "no method given"),
    ({"methods": ["sog"]}, {"object_set": "sticky"}, "unknown object set"),
    ({"methods": ["sog"], "time_limit_s": -1}, {}, "time_limit_s must be positive"),
    ({"methods": ["sog"]}, {"backend": "gazebo"}, "unknown backend"),
    ({"methods": ["sog"]}, {"executor": "serial", "workers": 2}, "serial executor"),
    ({"methods": ["sog"]}, {"seeds": 2, "scenes": ["a.json"]}, "either --seeds"),
])
def test_invalid_experiments(file, cli, message):
    with pytest.raises(ConfigError, match=message):
        build_experiment(file, cli)


def test_shipped_experiment_files():
    t2 = build_experiment(load_toml(EXPERIMENTS_DIR / "table2.toml"), {})
    from mogbench.methods.registry import BEYOND_METHOD_MODULES, method_names

    # The paper's five, and one row beyond the paper (issue 13).
    assert t2.methods[:5] == method_names() and set(t2.methods[5:]) <= set(BEYOND_METHOD_MODULES)
    assert [s.seed for s in t2.scenes] == list(range(10))
    assert {m: t2.object_set_of(m) for m in t2.methods}["frictionless-mog"] == "low-friction"
    assert all(s.path.exists() for s in t2.scenes)
    smoke = build_experiment(load_toml(EXPERIMENTS_DIR / "smoke.toml"), {})
    assert set(smoke.methods) == {"sog", "frictionless-mog"}


def test_episode_rngs_depend_on_method_and_seed_only():
    a, b = episode_rngs("sog", 3), episode_rngs("sog", 3)
    assert a.world.random() == b.world.random() and a.planner.random() == b.planner.random()
    c, d = episode_rngs("sog", 3), episode_rngs("mognet", 3)
    assert c.world.random() != d.world.random()
    e = episode_rngs("sog", 3)
    assert e.world.random() != e.planner.random()
