"""The decluttering loop against the toy world: termination, caps, records."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_harness_doubles import ATTEMPT_TIME_S, OBSERVE_TIME_S, MissPlanner, NearestPlanner, NoGraspPlanner, ToyWorld, toy_scene

from mogbench.backends.base import Backend, Uncertainty
from mogbench.harness.declutter import Limits, declutter
from mogbench.harness.records import ATTEMPT_CAP, CLEARED, CONSECUTIVE_FAILURES, NO_GRASP, TIME_LIMIT
from mogbench.harness.seeding import episode_rngs


def _run(planner, limits=Limits(), world=None, seed=1, n=6):
    world = world or ToyWorld("frictional", Uncertainty())
    rngs = episode_rngs("toy", seed)
    return world, declutter(world, planner, toy_scene(n), limits, rngs.world, rngs.planner)


def test_toy_world_obeys_backend_protocol():
    assert isinstance(ToyWorld("frictional", Uncertainty()), Backend)


def test_clears_the_table_and_accounts_for_every_object():
    world, rec = _run(NearestPlanner())
    assert rec.termination == CLEARED
    assert world.objects_on_table() == 0 and rec.objects_on_table_end == 0
    assert sorted(rec.in_box + rec.left_table) == list(range(6))
    executed = [a for a in rec.attempts if a.executed]
    assert sum(a.n_in_box for a in executed) == len(rec.in_box)
    # robot clock: one observation and one execution per attempt
    assert rec.robot_time_s == pytest.approx(len(executed) * (ATTEMPT_TIME_S + OBSERVE_TIME_S))
    assert rec.attempts[-1].cleared_after == len(rec.in_box)


def test_objects_that_leave_the_table_are_not_cleared():
    world = ToyWorld("low-friction", Uncertainty(), p_pick=0.3, p_fall=0.6)
    _, rec = _run(NearestPlanner(), world=world, seed=3)
    assert rec.left_table, "this seed should drop objects off the table"
    assert rec.termination == CLEARED
    assert len(rec.in_box) == 6 - len(rec.left_table)
    assert not set(rec.in_box) & set(rec.left_table)


def test_consecutive_failures_end_a_stuck_episode():
    _, rec = _run(MissPlanner(), Limits(max_consecutive_failures=4))
    assert rec.termination == CONSECUTIVE_FAILURES
    assert len(rec.attempts) == 4 and all(a.executed and a.n_in_box == 0 for a in rec.attempts)


def test_no_grasp_ends_after_a_few_replans_without_executing():
    _, rec = _run(NoGraspPlanner(), Limits(max_consecutive_no_grasp=3))
    assert rec.termination == NO_GRASP
    assert len(rec.attempts) == 3 and not any(a.executed for a in rec.attempts)
    assert all(a.outcome is None and a.grasp is None for a in rec.attempts)


def test_attempt_cap_counts_executed_attempts():
    _, rec = _run(MissPlanner(), Limits(max_attempts=3, max_consecutive_failures=100))
    assert rec.termination == ATTEMPT_CAP and len(rec.attempts) == 3


def test_time_limit_is_checked_on_robot_plus_planning_time():
    # Each attempt costs 12.5 s of robot time: the 3rd starts at 25 s < 30 s, the 4th would start at 37.5 s.
    _, rec = _run(MissPlanner(), Limits(time_limit_s=30.0, max_consecutive_failures=100))
    assert rec.termination == TIME_LIMIT and len(rec.attempts) == 3


def test_record_is_complete_and_json_serialisable():
    _, rec = _run(NearestPlanner())
    doc = json.loads(json.dumps(rec.to_json()))
    a = doc["attempts"][0]
    for key in ("observed", "plan", "grasp", "planning_time_s", "outcome", "execution_time_s",
                "robot_time_start_s", "robot_time_end_s", "episode_time_start_s", "episode_time_end_s"):
        assert key in a
    assert len(a["observed"]) == 6 and a["plan"]["group"] == [0]
    assert a["robot_time_end_s"] - a["robot_time_start_s"] == pytest.approx(ATTEMPT_TIME_S + OBSERVE_TIME_S)
    times = [(x["robot_time_start_s"], x["robot_time_end_s"]) for x in doc["attempts"]]
    assert all(e0 <= s1 for (_, e0), (s1, _) in zip(times, times[1:]))


def test_same_seed_same_episode_different_seed_different_noise():
    unc = Uncertainty(0.002, 0.002, 0.0)
    grasps = lambda rec: [a.grasp for a in rec.attempts]  # noqa: E731
    _, a = _run(NearestPlanner(), world=ToyWorld("frictional", unc), seed=5)
    _, b = _run(NearestPlanner(), world=ToyWorld("frictional", unc), seed=5)
    _, c = _run(NearestPlanner(), world=ToyWorld("frictional", unc), seed=6)
    assert grasps(a) == grasps(b) and a.in_box == b.in_box
    assert grasps(a) != grasps(c)


def test_observed_state_is_what_the_backend_showed():
    world = ToyWorld("frictional", Uncertainty(0.01, 0.0, 0.0))
    _, rec = _run(NearestPlanner(), world=world)
    v = np.array(rec.attempts[0].observed[0]["vertices"])
    true = toy_scene().objects[0].vertices
    assert not np.allclose(v, true, atol=1e-4)  # perturbed by sigma_x, not the true state


@pytest.mark.parametrize("enabled", [True, False])
def test_garbage_collection_is_left_as_it_was(enabled):
    # Collection is paused while each attempt's record is built, never beyond.
    import gc

    (gc.enable if enabled else gc.disable)()
    try:
        _run(NearestPlanner())
        assert gc.isenabled() is enabled
    finally:
        gc.enable()


def test_planning_is_timed_in_cpu_time_beside_the_wall_clock():
    """A planner that waits (for the machine, here for a timer) spends wall-clock time but no CPU time."""
    import time

    from mogbench.harness.metrics import episode_metrics
    from mogbench.harness.records import strip_measured

    class Waiting(NearestPlanner):
        def plan(self, state, random_state):
            time.sleep(0.05)
            return super().plan(state, random_state)

    _, rec = _run(Waiting(), n=3)
    _, ref = _run(NearestPlanner(), n=3)
    for a in rec.attempts:
        assert a.planning_time_s >= 0.05 and 0.0 <= a.planning_cpu_s < 0.03, (a.planning_time_s, a.planning_cpu_s)
    doc = rec.to_json()
    assert doc["attempts"][0]["planning_cpu_s"] == round(rec.attempts[0].planning_cpu_s, 6)
    m = episode_metrics(doc)
    assert m.picks_per_hour_cpu > m.picks_per_hour
    # both are measurements, not part of what the episode did
    assert strip_measured(doc) == strip_measured(ref.to_json())


# --- the steppable episode (harness.declutter.Episode) ---------------------------------------

def test_stepping_an_episode_by_hand_gives_declutters_record():
    from mogbench.harness.declutter import Episode
    from mogbench.harness.records import strip_measured

    unc = Uncertainty(0.002, 0.002, 0.0)
    _, ref = _run(NearestPlanner(), world=ToyWorld("frictional", unc), seed=4)
    rngs = episode_rngs("toy", 4)
    ep = Episode(ToyWorld("frictional", unc), toy_scene(6), Limits(), rngs.world)
    ep.reset()
    planner = NearestPlanner()
    while not ep.done:
        obs = ep.observe()
        ep.attempt(planner.plan(obs.state, rngs.planner), planning_time_s=0.0)
    assert strip_measured(ep.record().to_json()) == strip_measured(ref.to_json())


def test_an_episode_refuses_attempts_out_of_order():
    from mogbench.harness.declutter import Episode

    ep = Episode(ToyWorld("frictional", Uncertainty()), toy_scene(2), Limits(max_attempts=1), np.random.default_rng(0))
    with pytest.raises(RuntimeError, match="before reset"):
        ep.observe()
    ep.reset()
    with pytest.raises(RuntimeError, match="observe"):
        ep.attempt(MissPlanner().plan(None, None))  # type: ignore[arg-type]
    ep.observe()
    ep.attempt(MissPlanner().plan(None, None))  # type: ignore[arg-type]
    assert ep.termination == ATTEMPT_CAP
    with pytest.raises(RuntimeError, match="ended"):
        ep.observe()


def test_a_stop_rule_ends_the_episode_before_the_caps():
    from mogbench.harness.declutter import Episode

    rngs = episode_rngs("toy", 1)
    ep = Episode(ToyWorld("frictional", Uncertainty()), toy_scene(6), Limits(), rngs.world,
                 stop=lambda e: "enough" if len(e.in_box) >= 2 else None)
    ep.reset()
    while not ep.done:
        ep.step(NearestPlanner(), rngs.planner)
    rec = ep.record()
    assert rec.termination == "enough" and len(rec.in_box) >= 2 and rec.objects_on_table_end > 0
