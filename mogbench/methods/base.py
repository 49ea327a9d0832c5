"""The method interface: what the harness needs to know about a method of
Table II, and the planner it makes.

A method is a frozen ``MethodSpec`` in ``methods.registry``; its planner is
any object with ``plan(state, random_state) -> Plan``. The planner sees only
the observed ``State`` and draws all its randomness from ``random_state``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np

from mogbench.backends.base import Uncertainty
from mogbench.state import State

if TYPE_CHECKING:
    from mogbench.planning.mu_mog import Plan

ObjectSetName = Literal["frictional", "low-friction"]
OBJECT_SETS: tuple[str, ...] = ("frictional", "low-friction")


class Planner(Protocol):
    def plan(self, state: State, random_state: np.random.Generator) -> Plan:
        """Alg. 1 lines 3-9 on the observed state: a grasp for the best group, or ``Plan.grasp is None``."""


@dataclass(frozen=True)
class PaperRow:
    """One row of Table II: each metric as (mean, 95% CI half-width)."""

    success_rate: tuple[float, float]
    picks_per_hour: tuple[float, float]
    grasped_per_attempt: tuple[float, float]
    planning_time_s: tuple[float, float]
    cleared_pct: tuple[float, float]
    pick_attempts: tuple[float, float]


PlannerFactory = Callable[[Uncertainty], Planner]


@dataclass(frozen=True)
class MethodSpec:
    name: str
    """Command-line name, e.g. ``mognet``."""
    label: str
    """Name as in Table II, e.g. ``MOG-Net``."""
    object_set: ObjectSetName
    """The object set the paper ran it on (Sec. VII-B)."""
    paper_row: PaperRow | None
    """Its Table II row; None for a method the paper did not run."""
    factory: PlannerFactory
    """Builds the planner; given the run's uncertainty, which the planner's
    robustness estimate (gamma's sigma_u, sigma_x) assumes."""
    description: str = ""
    counts: tuple[int, ...] = ()
    """The object counts its planner can aim at (the MOGB protocols opo and
    apt, ``harness.protocols``); empty: it only maximises the count."""

    def make_planner(self, uncertainty: Uncertainty | None = None, conditions: str | None = None,
                     model: str | None = None) -> Planner:
        """The method's planner; ``conditions`` (a ``PlannerConfig.conditions``
        reading) replaces the reading of its necessary conditions, ``model``
        (a model name or directory) the learned model its scorer loads."""
        planner = self.factory(Uncertainty() if uncertainty is None else uncertainty)
        if model is not None:
            planner = with_model(planner, model, self.name)
        return planner if conditions is None else with_conditions(planner, conditions, self.name)


def with_model(planner: Planner, model: str, method: str = "method") -> Planner:
    """A copy of ``planner`` whose learned scorer is the model ``model``
    (``learning.scorer.load_mognet``: a shipped name such as ``mognet-paper``
    or a model directory), e.g. MOG-Net trained on data filtered by the
    paper's reading. Only a planner that scores with a learned model has one
    to replace."""
    import copy

    from mogbench.errors import ConfigError
    from mogbench.learning.scorer import load_mognet

    scorer = getattr(planner, "scorer", None)
    if scorer is None or not hasattr(scorer, "model"):
        raise ConfigError(f"models.{method}: method {method!r} does not score with a learned model, so it has none to "
                          f"replace with {model!r}")
    new = copy.copy(planner)
    object.__setattr__(new, "scorer", load_mognet(model))  # frozen planners too
    return new


def with_conditions(planner: Planner, conditions: str, method: str = "method") -> Planner:
    """A copy of ``planner`` whose ``config`` (a ``PlannerConfig``) uses the
    given reading of the necessary conditions. The factories stay as they
    are: every planner that has necessary conditions carries them in
    ``config``; one that has none cannot switch them."""
    import copy
    from dataclasses import replace

    from mogbench.errors import ConfigError
    from mogbench.planning.config import DEFAULT_CONDITIONS, PlannerConfig, check_conditions

    check_conditions(conditions)
    config = getattr(planner, "config", None)
    if not isinstance(config, PlannerConfig):
        if conditions == DEFAULT_CONDITIONS:
            return planner
        raise ConfigError(f"{method}: its planner has no necessary conditions to switch to {conditions!r}")
    if config.conditions == conditions:
        return planner
    new = copy.copy(planner)
    object.__setattr__(new, "config", replace(config, conditions=conditions))  # frozen planners too
    return new
