"""Parameters of the grasp planner, with the paper's values (Sec. VII-A)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mogbench.errors import PlanningError
from mogbench.geometry.diameter import READINGS
from mogbench.gripper import ROBOTIQ_2F85, GripperSpec
from mogbench.scene.format import DEFAULT_REACHABLE, Workspace

FRICTIONAL_MU = 0.5
"""mu of the frictional necessary conditions (paper Sec. VII-A (iii))."""
FRICTIONLESS_MU = 0.01
"""mu of the frictionless necessary conditions (paper Sec. VII-A (iii))."""
CONDITIONS = READINGS
"""How the diameter condition resolves d*_f: "parallel-jaw" (flat pads, the
default) or "paper" (Sec. V-B's point-contact pairs, literally); see
docs/planning.md."""
DEFAULT_CONDITIONS = "parallel-jaw"


def check_conditions(value: object, where: str = "conditions") -> str:
    """``value`` if it names a reading, else a ConfigError naming ``where``
    (an option or a file key)."""
    from mogbench.errors import ConfigError

    if value not in CONDITIONS:
        raise ConfigError(f"{where}: unknown conditions {value!r}; choose one of {', '.join(CONDITIONS)}")
    return str(value)


@dataclass(frozen=True)
class PlannerConfig:
    mu: float = FRICTIONAL_MU
    """Lower bound on the friction coefficient used by the necessary conditions."""
    n_points: int = 25
    """N_p: grasp centres per group."""
    n_theta: int = 12
    """N_theta: closing-axis orientations per centre."""
    n_mc: int = 100
    """Monte-Carlo samples per candidate for gamma."""
    sigma_u: tuple[float, float, float] = (0.002, 0.002, math.radians(2.0))
    """Control noise std (x [m], y [m], theta [rad])."""
    sigma_x: float = 0.002
    """State noise std per object and axis [m] (a rigid translation of each object)."""
    n_contact_samples: int = 5
    """N_s: contact points sampled per edge for d*_f."""
    max_group_size: int = 4
    """N_g^max: a group keeps at most this many objects (the gripper's capacity)."""
    single_object_only: bool = False
    """Frictional SOG: plan for single-object groups only."""
    gripper: GripperSpec = ROBOTIQ_2F85
    reachable: Workspace | None = DEFAULT_REACHABLE
    """Where grasp centres may lie (the robot's pick area); None: anywhere."""
    conditions: str = field(default=DEFAULT_CONDITIONS, repr=False)
    """Reading of d*_f (``CONDITIONS``). Not in repr, so that the repr of a
    parallel-jaw config -- part of stored dataset keys -- is what it was
    before this option existed; ``describe()`` includes it."""
    compare_groups: int = field(default=0, repr=False)
    """0 is Alg. 1: the first ranked group with a robust grasp is executed.
    K >= 1 (beyond the paper, MOG-Net+ with group choice): mu-MOG runs on the
    ranked groups until K groups *of each size* from N_g^max down to 2 have a
    robust grasp (or the groups run out), and the largest gamma * score among
    them is executed, so that a pair the scorer expects to deliver 1.9 objects
    can win over a triple it expects to deliver 1.1 (Alg. 1 takes the triple:
    larger groups come first). Single-object groups are tried, in Alg. 1's
    order, only when no multi-object group has a robust grasp, because a
    scorer learned on multi-object grasps says nothing reliable about
    singletons. Not in repr, like ``conditions``."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mu) and self.mu >= 0):
            raise PlanningError(f"PlannerConfig.mu must be >= 0, got {self.mu}")
        for name in ("n_points", "n_theta", "n_mc", "n_contact_samples", "max_group_size"):
            if int(getattr(self, name)) < 1:
                raise PlanningError(f"PlannerConfig.{name} must be >= 1, got {getattr(self, name)}")
        if any(s < 0 for s in (*self.sigma_u, self.sigma_x)):
            raise PlanningError("PlannerConfig noise standard deviations must be >= 0")
        if int(self.compare_groups) < 0:
            raise PlanningError(f"PlannerConfig.compare_groups must be >= 0, got {self.compare_groups}")
        if self.conditions not in CONDITIONS:
            raise PlanningError(f"unknown conditions {self.conditions!r}; choose one of {', '.join(CONDITIONS)}")

    def describe(self) -> str:
        """repr plus the conditions when they are not the default."""
        r = repr(self)
        if self.conditions != DEFAULT_CONDITIONS:
            r = f"{r[:-1]}, conditions={self.conditions!r})"
        if self.compare_groups != 0:
            r = f"{r[:-1]}, compare_groups={self.compare_groups})"
        return r
