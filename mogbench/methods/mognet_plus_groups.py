"""MOG-Net+ with group choice (beyond the paper, issue 13).

Alg. 1 executes the first ranked group that has any robust grasp, so a
scorer only ever chooses a grasp *within* that group: a group of three
whose best grasp is expected to deliver 1.1 objects is taken over a pair
expected to deliver 1.9. This method is MOG-Net+ (the extended scorer, its
calibrated E[N_g]) with mu-MOG run on the ranked groups until
``COMPARE_GROUPS`` groups of each size (4, 3, 2) have a robust grasp, and the
largest gamma * E[N_g] among them executed (``PlannerConfig.compare_groups``). Frictional necessary
conditions (mu = 0.5), frictional objects, the ``mognet-plus`` model."""

from __future__ import annotations

from dataclasses import replace

from mogbench.backends.base import Uncertainty
from mogbench.methods.base import MethodSpec, Planner
from mogbench.methods.learned import load_learned_scorer
from mogbench.methods.mu_mog_planner import MuMogPlanner, planner_config

COMPARE_GROUPS = 1
"""Robust groups compared per group size: each costs one mu-MOG, and the
planning budget is 20 ms median."""


def make_planner(uncertainty: Uncertainty) -> Planner:
    from mogbench.planning.config import FRICTIONAL_MU

    config = replace(planner_config(FRICTIONAL_MU, uncertainty), compare_groups=COMPARE_GROUPS)
    return MuMogPlanner(config, load_learned_scorer("mognet-plus"))


SPEC = MethodSpec(
    name="mognet-plus-groups",
    label="MOG-Net+ with group choice (beyond the paper)",
    object_set="frictional",
    paper_row=None,
    factory=make_planner,
    description=f"beyond the paper: MOG-Net+'s scorer, and the group chosen by the largest gamma * E[N_g] over "
    f"the first {COMPARE_GROUPS} robust group(s) of each size 4, 3, 2 (Alg. 1 takes the first, largest), mu=0.5",
)
