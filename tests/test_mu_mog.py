import numpy as np
import pytest

from mogbench.errors import PlanningError
from mogbench.planning.config import PlannerConfig
from mogbench.planning.mu_mog import mu_mog, plan_grasp
from mogbench.planning.scorers import IntersectionAreaScorer
from mogbench.scene.format import load_scene
from mogbench.paths import benchmark_scene_path
from tests.conftest import make_state, square

CFG = PlannerConfig(n_mc=40)
AREA = IntersectionAreaScorer(CFG.gripper)


class ConstantScorer:
    name = "constant"

    def __init__(self, value: float) -> None:
        self.value = value

    def score(self, state, group, cands):
        return np.full(len(cands), self.value)


def test_pair_is_planned_as_one_multi_object_grasp():
    st = make_state(square(0.0, 0, 0.025), square(0.027, 0, 0.025))
    plan = plan_grasp(st, CFG, AREA, np.random.default_rng(0))
    assert plan.group == (0, 1)
    assert plan.grasp is not None and plan.gamma > 0.5
    # The chosen closing axis runs along the pair (x), not across it.
    assert abs(np.cos(plan.grasp.theta)) > 0.9


def test_single_object_only_plans_singletons():
    st = make_state(square(0.0, 0, 0.025), square(0.027, 0, 0.025))
    plan = plan_grasp(st, PlannerConfig(n_mc=40, single_object_only=True), AREA, np.random.default_rng(0))
    assert len(plan.group) == 1
    assert all(len(g.group) == 1 for g in plan.tried)


def test_argmax_is_gamma_times_score_and_zero_scores_fall_through():
    st = make_state(square(0.0, 0, 0.025), square(0.027, 0, 0.025))
    gp = mu_mog(st, (0, 1), CFG, AREA, np.random.default_rng(0))
    assert gp.best == int(np.nanargmax(gp.gamma * gp.score))
    # A scorer that predicts 0 objects for every candidate yields no grasp.
    assert plan_grasp(st, CFG, ConstantScorer(0.0), np.random.default_rng(0)).grasp is None


def test_scorer_sees_only_candidates_with_positive_gamma_in_one_call():
    calls = []

    class Spy(ConstantScorer):
        def score(self, state, group, cands):
            calls.append(len(cands))
            return super().score(state, group, cands)

    st = make_state(square(0.0, 0, 0.025), square(0.027, 0, 0.025))
    gp = mu_mog(st, (0, 1), CFG, Spy(1.0), np.random.default_rng(0))
    assert calls == [int((gp.gamma > 0).sum())]
    assert np.all(np.isnan(gp.score[gp.gamma == 0])) and np.all(gp.score[gp.gamma > 0] == 1.0)
    assert None in gp.to_json()["score"] or (gp.gamma > 0).all()


def test_scorer_with_wrong_shape_is_refused():
    class Bad:
        name = "bad"

        def score(self, state, group, cands):
            return np.ones(3)

    st = make_state(square(0.0, 0, 0.025), square(0.2, 0, 0.025))
    with pytest.raises(PlanningError, match="bad"):
        mu_mog(st, (0,), CFG, Bad(), np.random.default_rng(0))


def test_group_wider_than_the_opening_is_skipped_without_candidates():
    st = make_state(*(square(0.031 * k, 0, 0.03) for k in range(3)))
    gp = mu_mog(st, (0, 1, 2), CFG, AREA, np.random.default_rng(0))
    assert gp.h_star > CFG.gripper.max_opening and gp.best is None and len(gp.cands) == 0


def test_plan_on_a_benchmark_scene_is_deterministic_and_serialisable():
    st = load_scene(benchmark_scene_path(0)).state()
    a = plan_grasp(st, CFG, AREA, np.random.default_rng(5))
    b = plan_grasp(st, CFG, AREA, np.random.default_rng(5))
    assert a.grasp == b.grasp and a.group == b.group
    d = a.to_json(with_candidates=True)
    assert set(d["grasp"]) == {"x", "y", "theta"} and -np.pi / 2 <= d["grasp"]["theta"] < np.pi / 2
    assert len(d["tried"][-1]["gamma"]) == len(d["tried"][-1]["candidates"])


class GroupScorer:
    """Scores every candidate of a group with that group's value (default 1)."""

    name = "per-group"

    def __init__(self, values: dict) -> None:
        self.values = values

    def score(self, state, group, cands):
        return np.full(len(cands), float(self.values.get(tuple(group), 1.0)))


def a_row_a_pair_and_a_single():
    # A row of three 20 mm squares (groups (0, 1, 2), (0, 1), (1, 2)), a pair far away (3, 4), a lone square (5).
    return make_state(square(-0.15, 0, 0.02), square(-0.128, 0, 0.02), square(-0.106, 0, 0.02),
                      square(0.1, 0, 0.02), square(0.122, 0, 0.02), square(0.0, 0.18, 0.02))


PAIRS = ((0, 1), (1, 2), (3, 4))


def test_compare_groups_zero_is_alg1_the_first_robust_grasp_of_the_largest_group():
    st = a_row_a_pair_and_a_single()
    scorer = GroupScorer({(0, 1, 2): 0.2, **{p: 1.9 for p in PAIRS}})
    plan = plan_grasp(st, CFG, scorer, np.random.default_rng(3))
    assert CFG.compare_groups == 0 and plan.group == (0, 1, 2) and len(plan.tried) == 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compare_groups_takes_the_largest_gamma_times_score_over_k_groups_per_size(seed):
    from dataclasses import replace

    st = a_row_a_pair_and_a_single()
    cfg = replace(CFG, compare_groups=1)
    # The pairs are rated higher: one of them wins over the triple that Alg. 1 would take ...
    plan = plan_grasp(st, cfg, GroupScorer({(0, 1, 2): 0.2, **{p: 1.9 for p in PAIRS}}), np.random.default_rng(seed))
    assert plan.group in PAIRS
    # ... after the triple and exactly one pair (K = 1 per size) were planned, and no singleton.
    sizes = sorted(len(g.group) for g in plan.tried)
    assert sizes == [2, 3]
    best = max(plan.tried, key=lambda g: g.gamma[g.best] * g.score[g.best])
    assert plan.gamma * plan.score == pytest.approx(best.gamma[best.best] * best.score[best.best])
    # The triple rated higher wins.
    plan = plan_grasp(st, cfg, GroupScorer({(0, 1, 2): 3.0, **{p: 0.2 for p in PAIRS}}), np.random.default_rng(seed))
    assert plan.group == (0, 1, 2)
    # K = 2: two pairs are compared.
    plan = plan_grasp(st, replace(CFG, compare_groups=2), GroupScorer({(0, 1, 2): 0.2}), np.random.default_rng(seed))
    assert sorted(len(g.group) for g in plan.tried) == [2, 2, 3]


def test_compare_groups_falls_back_to_singletons_when_no_multi_object_group_is_robust():
    from dataclasses import replace

    st = a_row_a_pair_and_a_single()
    plan = plan_grasp(st, replace(CFG, compare_groups=1), GroupScorer({g: 0.0 for g in ((0, 1, 2), *PAIRS)}),
                      np.random.default_rng(0))
    assert len(plan.group) == 1 and plan.grasp is not None


def test_compare_groups_is_validated_and_described():
    from dataclasses import replace

    with pytest.raises(PlanningError, match="compare_groups"):
        PlannerConfig(compare_groups=-1)
    assert "compare_groups" not in PlannerConfig().describe()  # stored dataset keys are unchanged
    assert "compare_groups=2" in replace(PlannerConfig(), compare_groups=2).describe()


def test_a_bounded_search_gives_the_argmax_gamma_and_score_of_computing_everything():
    """``bounded_search``: for an object-counting scorer (score <= group size)
    mu-MOG computes the exact gamma and the score only where they can decide
    the argmax; the chosen grasp, its gamma and its score are those of
    computing everything, and every gamma it did compute is the same number."""
    from mogbench.planning.groups import create_obj_groups
    from mogbench.planning.mu_mog import FIRST_BATCH

    class Counting:
        name = "counting"

        def __init__(self, bounded: bool) -> None:
            self.calls = []
            if bounded:
                self.max_score_per_object = 1.0

        def score(self, state, group, cands):
            self.calls.append(len(cands))
            # Any deterministic function of the candidate, in [0, len(group)].
            return len(group) * (0.5 + 0.5 * np.sin(7 * cands[:, 0] + 5 * cands[:, 1] + cands[:, 2]) ** 2)

    st = load_scene(benchmark_scene_path(2)).state()
    groups = [g for g in create_obj_groups(st, CFG.gripper, 4) if len(g) == 2][:6]
    saved = 0
    for g in groups:
        full, bounded = Counting(False), Counting(True)
        a = mu_mog(st, g, CFG, full, np.random.default_rng(1))
        b = mu_mog(st, g, CFG, bounded, np.random.default_rng(1))
        assert a.best == b.best and len(full.calls) <= 1
        if a.best is not None:
            assert b.gamma[b.best] == a.gamma[a.best] and b.score[b.best] == a.score[a.best]
        known = ~np.isnan(b.gamma)
        np.testing.assert_array_equal(b.gamma[known], a.gamma[known])
        if len(a.cands) > FIRST_BATCH and a.best is not None:
            assert bounded.calls[0] <= FIRST_BATCH
            # Whatever was left out could not have won: gamma * N_g^max below the best value.
            left_out = (a.gamma > 0) & np.isnan(b.score)
            assert np.all(a.gamma[left_out] * len(g) < a.gamma[a.best] * a.score[a.best])
            saved += int(left_out.sum()) + int((~known).sum())
    assert saved, "nothing was left out in any group: the test does not exercise the bound"
