"""Frictionless MOG-Net (Table II, Sec. VII-B.4): mu-MOG with MOG-Net but
frictionless necessary conditions (mu = 0.01), low-friction objects."""

from __future__ import annotations

from mogbench.backends.base import Uncertainty
from mogbench.methods.base import MethodSpec, Planner
from mogbench.methods.learned import load_learned_scorer
from mogbench.methods.mu_mog_planner import MuMogPlanner, planner_config
from mogbench.methods.paper import TABLE2


def make_planner(uncertainty: Uncertainty) -> Planner:
    from mogbench.planning.config import FRICTIONLESS_MU

    return MuMogPlanner(planner_config(FRICTIONLESS_MU, uncertainty), load_learned_scorer("mognet"))


SPEC = MethodSpec(
    name="frictionless-mognet",
    label="Frictionless MOG-Net",
    object_set="low-friction",
    paper_row=TABLE2["frictionless-mognet"],
    factory=make_planner,
    description="mu-MOG with MOG-Net, frictionless necessary conditions (mu=0.01)",
)
