"""The method registry, Table II's rows and each method's planner."""

from __future__ import annotations

import numpy as np
import pytest
from test_harness_doubles import square

from mogbench.errors import ConfigError, ModelError
from mogbench.methods.base import OBJECT_SETS, MethodSpec
from mogbench.methods.registry import get_method, method_names, resolve_methods
from mogbench.state import ObjectState, State

PAPER_ORDER = ("sog", "randnet", "frictionless-mog", "frictionless-mognet", "mognet")


def test_registry_has_the_five_methods_of_table2_with_the_papers_object_sets():
    assert method_names() == PAPER_ORDER
    sets = {n: get_method(n).object_set for n in PAPER_ORDER}
    assert sets == {"sog": "frictional", "randnet": "frictional", "frictionless-mog": "low-friction",
                    "frictionless-mognet": "low-friction", "mognet": "frictional"}
    assert all(s in OBJECT_SETS for s in sets.values())
    assert get_method("mognet").paper_row.picks_per_hour == (580.7, 29.1)
    assert get_method("frictionless-mog").paper_row.planning_time_s == (2.21, 0.2)


def test_resolve_methods():
    assert resolve_methods("all") == PAPER_ORDER
    assert resolve_methods("mognet,sog,mognet") == ("mognet", "sog")
    with pytest.raises(ConfigError, match="unknown method 'mog'"):
        resolve_methods("mog")
    with pytest.raises(ConfigError):
        get_method("no.such.module:SPEC")
    assert isinstance(get_method("test_harness_doubles:SPEC"), MethodSpec)


@pytest.mark.parametrize("name", ["mognet", "randnet", "frictionless-mognet"])
def test_learned_methods_without_a_model_say_how_to_get_one(name, monkeypatch, tmp_path):
    import mogbench.learning.scorer as scorer

    monkeypatch.setattr(scorer, "MODELS_DIR", tmp_path)  # no model there
    with pytest.raises(ModelError, match="train"):
        get_method(name).make_planner()


def _pair_state():
    return State((ObjectState(0, square(-0.0105, 0.0, 0.01)), ObjectState(1, square(0.0105, 0.0, 0.01)),
                  ObjectState(2, square(0.15, 0.1, 0.01))))


def test_sim_predictor_lifts_what_is_between_the_jaws_only():
    from mogbench.methods.sim_predictor import SimPredictor

    p = SimPredictor(_pair_state(), (0, 1))
    assert p.rollout(0.0, 0.0, 0.0).lifted == (0, 1)  # closing along the pair: both held
    assert p.rollout(-0.0105, 0.0, np.pi / 2).lifted == (0,)
    assert p.rollout(0.0, 0.06, 0.0).lifted == ()  # empty table
    assert 2 not in p.bodies  # far objects are not modelled


def test_sim_predictor_contacts_are_its_own_not_the_cells():
    from mogbench.backends.mujoco import materials as M
    from mogbench.methods.sim_predictor import SIM_MU, SimPredictor, sim_contacts

    want = sim_contacts()
    assert (want.mu, want.edge_patch_m, want.condim) == (SIM_MU, 0.0, 3)
    # one stiffness for every pair: the cell's pad and table default, not its stiffer object-object value
    assert want.contact_dmax == M.CONTACT_DMAX != M.OBJECT_OBJECT_DMAX
    m = SimPredictor(_pair_state(), (0, 1)).model
    objects = [g for g in range(m.ngeom) if m.geom_priority[g] == M.OBJECT_PRIORITY]
    assert len(objects) == 2
    others = [g for g in range(m.ngeom) if g not in objects and m.geom_contype[g] + m.geom_conaffinity[g] > 0]
    # the objects outrank every surface they can touch, so their values decide each pair
    assert max(m.geom_priority[g] for g in others) < M.OBJECT_PRIORITY
    for g in objects:
        assert tuple(m.geom_friction[g]) == pytest.approx(want.friction)
        assert tuple(m.geom_solref[g]) == pytest.approx(want.solref)
        assert tuple(m.geom_solimp[g]) == pytest.approx(want.solimp)
        assert m.geom_condim[g] == want.condim


def test_frictionless_mog_plans_from_the_observed_state_and_records_its_rollouts():
    plan = get_method("frictionless-mog").make_planner().plan(_pair_state(), np.random.default_rng(0))
    assert plan.grasp is not None and plan.group == (0, 1)
    sims = plan.to_json(with_candidates=True)["simulations"]
    assert sims and sims[-1]["lifted"] == [0, 1]
    assert plan.gamma == 1.0  # passed the nominal frictionless conditions
    # the chosen candidate is the best-ranked by A_T among those simulated to pick the group
    gp = plan.tried[-1]
    assert gp.best == sims[-1]["candidate"]
    assert gp.score[gp.best] == pytest.approx(max(gp.score[s["candidate"]] for s in sims if s["lifted"] == [0, 1]))


def test_sog_plans_single_object_groups():
    plan = get_method("sog").make_planner().plan(_pair_state(), np.random.default_rng(0))
    assert plan.grasp is not None and len(plan.group) == 1
    assert all(len(g.group) == 1 for g in plan.tried)
