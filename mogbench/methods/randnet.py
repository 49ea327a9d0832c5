"""Rand-Net (Table II, Sec. VII-B.2): the mu-MOG planner with a model of the
same architecture trained on unfiltered random grasps; frictional necessary
conditions (mu = 0.5), frictional objects."""

from __future__ import annotations

from mogbench.backends.base import Uncertainty
from mogbench.methods.base import MethodSpec, Planner
from mogbench.methods.learned import load_learned_scorer
from mogbench.methods.mu_mog_planner import MuMogPlanner, planner_config
from mogbench.methods.paper import TABLE2


def make_planner(uncertainty: Uncertainty) -> Planner:
    from mogbench.planning.config import FRICTIONAL_MU

    return MuMogPlanner(planner_config(FRICTIONAL_MU, uncertainty), load_learned_scorer("randnet"))


SPEC = MethodSpec(
    name="randnet",
    label="Rand-Net",
    object_set="frictional",
    paper_row=TABLE2["randnet"],
    factory=make_planner,
    description="mu-MOG with a model trained on random grasps, frictional necessary conditions",
)
