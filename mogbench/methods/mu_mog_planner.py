"""A planner that is Alg. 1's walk over ranked groups with mu-MOG (Alg. 2)
for each group, parameterised by the friction of its necessary conditions
and the scorer that predicts N_g. Four of the five Table II methods are this
planner with different settings."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from mogbench.backends.base import Uncertainty
from mogbench.state import State

if TYPE_CHECKING:
    from mogbench.planning.config import PlannerConfig
    from mogbench.planning.mu_mog import Plan
    from mogbench.planning.scorers import Scorer


def planner_config(mu: float, uncertainty: Uncertainty, single_object_only: bool = False) -> PlannerConfig:
    """The paper's planner parameters (Sec. VII-A), with gamma assuming the run's noise."""
    from mogbench.planning.config import PlannerConfig

    return replace(
        PlannerConfig(),
        mu=mu,
        sigma_u=(uncertainty.sigma_u_xy, uncertainty.sigma_u_xy, uncertainty.sigma_u_theta),
        sigma_x=uncertainty.sigma_x,
        single_object_only=single_object_only,
    )


@dataclass(frozen=True)
class MuMogPlanner:
    config: PlannerConfig
    scorer: Scorer

    def plan(self, state: State, random_state: np.random.Generator) -> Plan:
        from mogbench.planning.mu_mog import plan_grasp

        return plan_grasp(state, self.config, self.scorer, random_state)
