"""MOG-Net (Table II, the paper's method): mu-MOG with the MOG-Net scorer and
frictional necessary conditions (mu = 0.5), frictional objects."""

from __future__ import annotations

from mogbench.backends.base import Uncertainty
from mogbench.methods.base import MethodSpec, Planner
from mogbench.methods.learned import load_learned_scorer
from mogbench.methods.mu_mog_planner import MuMogPlanner, planner_config
from mogbench.methods.paper import TABLE2


def make_planner(uncertainty: Uncertainty) -> Planner:
    from mogbench.planning.config import FRICTIONAL_MU

    return MuMogPlanner(planner_config(FRICTIONAL_MU, uncertainty), load_learned_scorer("mognet"))


SPEC = MethodSpec(
    name="mognet",
    label="MOG-Net",
    object_set="frictional",
    paper_row=TABLE2["mognet"],
    factory=make_planner,
    description="mu-MOG with MOG-Net, frictional necessary conditions (mu=0.5)",
)
