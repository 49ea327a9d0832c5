"""Contact materials of the simulated cell: the two object sets of the paper
(Sec. VII-A) and the contact parameters that make object friction govern.

MuJoCo mixes the parameters of two touching geoms by ``priority``: the
higher-priority geom's friction, solref and solimp are used; at equal
priority it takes the larger friction. The objects get the highest priority,
so pad-object, table-object and box-object contacts all use the object's
own mu, and object-object contacts use it too (equal priority, equal mu).
Without this, every grasp would be held with the pads' friction.
"""

from __future__ import annotations

from dataclasses import dataclass

from mogbench.errors import ConfigError

FRICTIONAL_MU = 0.5
"""Objects wrapped in grip tape (paper Sec. VII-A, (iii): mu = 0.5)."""

LOW_FRICTION_MU = 0.1
"""Bare acrylic objects. The paper plans the frictionless baselines with
mu = 0.01 but never states the objects' true friction. We take 0.1: (a) it is
at least the planner's lower bound 0.01, so every grasp the frictionless
conditions admit stays valid (Sec. IV: mu is a lower bound on the true
value); (b) it gives a friction cone of only 5.7 deg, so grasps that need
friction between objects (the frictional method's advantage) fail; (c)
vertical holding of a single object is still certain, as real acrylic grasps
are: 2 * 0.1 * 20 N (the gripper's minimum force) = 4 N against at most
0.24 N of weight; (d) MuJoCo's soft contacts creep noticeably below ~0.05."""

OBJECT_SETS = {"frictional": FRICTIONAL_MU, "low-friction": LOW_FRICTION_MU}

OBJECT_PRIORITY = 2
"""Geom priority of objects: above table, box and gripper (all 0)."""

CONTACT_SOLREF = (0.005, 1.0)
"""Contact time constant 5 ms (2.5 time steps) with critical damping: stiff
enough that 20 mm prisms squeezed at 235 N sink < 1 mm into each other."""

CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)

TORSIONAL_FRICTION = 0.005
ROLLING_FRICTION = 0.0001

TABLE_MU = 0.5
"""Table and box friction; irrelevant against objects (which have priority)."""

GRIP_FORCE_N = 60.0
"""Default grip force [N], inside the 2F-85's 20-235 N; a moderate setting
that holds the heaviest 24 g prism with margin at either mu."""


@dataclass(frozen=True)
class ObjectMaterial:
    name: str
    mu: float


def object_material(object_set: str) -> ObjectMaterial:
    """The material of a named object set; unknown names are a ConfigError."""
    try:
        return ObjectMaterial(object_set, OBJECT_SETS[object_set])
    except KeyError:
        raise ConfigError(
            f"unknown object set {object_set!r}; choose one of {', '.join(sorted(OBJECT_SETS))}"
        ) from None
