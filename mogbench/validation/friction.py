"""Friction by contact pair, as the compiled cell has it, and the rows that
test Coulomb's law on both sides of each pair's threshold.

The coefficients are read from the world MuJoCo builds (``pair_mu``, by its
documented mixing rules) and from the contacts it actually made
(``contact_mu``), never from mogbench's materials table: the suite checks
the cell, whatever the materials description says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from mogbench.geometry.polygon import polygon_area, polygon_centroid

from .rows import RowLayout

G = 9.81
PAIR_CLASSES = ("pad-object", "object-object", "object-table")
DENSITY = 1190.0
"""Acrylic, as the object set (assets/make_objects.py)."""


def geom_classes(model: mujoco.MjModel, object_geoms) -> dict[int, str]:
    """'pad', 'object' or 'table' for the geoms that make the three pair classes."""
    cls = {int(g): "object" for g in object_geoms}
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if "pad" in name:
            cls[g] = "pad"
        elif name == "table_top":
            cls[g] = "table"
    return cls


def pair_class(a: str, b: str) -> str | None:
    key = "-".join(sorted((a, b), key=("pad", "object", "table").index))
    return key if key in PAIR_CLASSES else None


def _pair_params(model: mujoco.MjModel, g1: int, g2: int) -> tuple[tuple[float, float, float], int]:
    """((sliding, torsional, rolling) friction, condim) MuJoCo uses between
    two geoms: an explicit <pair>'s if there is one, else the higher-priority
    geom's, else the larger of each (MuJoCo documentation, "Contact
    parameters")."""
    for p in range(model.npair):
        if {int(model.pair_geom1[p]), int(model.pair_geom2[p])} == {g1, g2}:
            f = model.pair_friction[p]
            return (float(f[0]), float(f[2]), float(f[3])), int(model.pair_dim[p])
    p1, p2 = model.geom_priority[g1], model.geom_priority[g2]
    if p1 != p2:
        g = g1 if p1 > p2 else g2
        f, condim = model.geom_friction[g], model.geom_condim[g]
    else:
        f = np.maximum(model.geom_friction[g1], model.geom_friction[g2])
        condim = max(model.geom_condim[g1], model.geom_condim[g2])
    return (float(f[0]), float(f[1]), float(f[2])), int(condim)


def pair_friction(model: mujoco.MjModel, g1: int, g2: int) -> tuple[float, float, float]:
    """Sliding, torsional and rolling friction MuJoCo uses between two geoms (``_pair_params``)."""
    return _pair_params(model, g1, g2)[0]


def pair_mu(model: mujoco.MjModel, g1: int, g2: int) -> float:
    """Sliding friction MuJoCo uses between two geoms (``pair_friction``)."""
    return pair_friction(model, g1, g2)[0]


def pair_patch(model: mujoco.MjModel, g1: int, g2: int) -> float:
    """The edge patch [m] of a pair: the rolling friction MuJoCo uses between
    two geoms, which bounds the moment about a contact's tangent axes (the
    vertical edge among them) at patch x N; 0 unless the pair's contacts
    have all six dimensions (condim, resolved like the friction)."""
    friction, condim = _pair_params(model, g1, g2)
    return friction[2] if condim == 6 else 0.0


def _class_pairs(model: mujoco.MjModel, object_geoms) -> dict[str, tuple[int, int]]:
    """Two geoms that make each pair class in the compiled world (first found)."""
    cls = geom_classes(model, object_geoms)
    objs = [g for g, c in cls.items() if c == "object"]
    first = {c: next((g for g, k in cls.items() if k == c), None) for c in ("pad", "table")}
    out = {}
    if len(objs) >= 2:
        out["object-object"] = (objs[0], objs[1])
    for c, name in (("pad", "pad-object"), ("table", "object-table")):
        if objs and first[c] is not None:
            out[name] = (first[c], objs[0])
    return out


def model_mu(model: mujoco.MjModel, object_geoms) -> dict[str, float]:
    """The sliding friction of each pair class in the compiled world."""
    return {k: pair_mu(model, *g) for k, g in _class_pairs(model, object_geoms).items()}


def model_patch(model: mujoco.MjModel, object_geoms) -> dict[str, float]:
    """The edge patch [m] of each pair class in the compiled world (``pair_patch``)."""
    return {k: pair_patch(model, *g) for k, g in _class_pairs(model, object_geoms).items()}


def _contacts_by_pair_class(data: mujoco.MjData, classes: dict[int, str]):
    """(pair class, index, contact) for each contact MuJoCo made between two classified geoms."""
    for i in range(data.ncon):
        c = data.contact[i]
        a, b = classes.get(int(c.geom1)), classes.get(int(c.geom2))
        k = pair_class(a, b) if a is not None and b is not None else None
        if k is not None:
            yield k, i, c


def contact_mu(model: mujoco.MjModel, data: mujoco.MjData, classes: dict[int, str]) -> dict[str, float]:
    """The sliding friction of the contacts MuJoCo made, by pair class (the
    value it used, from ``data.contact``)."""
    return {k: round(float(c.friction[0]), 4) for k, _, c in _contacts_by_pair_class(data, classes)}


def contact_depth_mm(model: mujoco.MjModel, data: mujoco.MjData, classes: dict[int, str]) -> dict[str, float]:
    """The deepest penetration of the contacts MuJoCo made, by pair class [mm]:
    how far its soft contacts let the bodies overlap to carry their force."""
    out: dict[str, float] = {}
    for k, _, c in _contacts_by_pair_class(data, classes):
        out[k] = max(out.get(k, 0.0), round(-1000.0 * float(c.dist), 3))
    return out


MIN_CONE_NORMAL_N = 0.1
"""Contacts carrying less normal force than this are left out of the cone
usage: a grazing contact's ratio of friction to a vanishing normal force says
nothing about the grip (the lightest prism weighs 0.06 N, the grip 20-235 N)."""
AT_CONE_LIMIT = 0.98
"""A contact whose cone usage reaches this is at the limit: it slips (slides,
turns or rolls) under any further load."""
GRIP_PAIRS = ("pad-object", "object-object")
"""The pair classes that hold a grasp (a prism squeezed along the table slides on it, as it should)."""


@dataclass(frozen=True)
class ConeUsage:
    """How much of its friction cone one contact uses, each friction component
    as a fraction of what the normal force N allows that component alone:
    sliding |f_t| / (mu N), torsional |tau_n| / (mu_spin N), rolling
    |tau_t| / (mu_roll N) (the edge patch's moment, docs/mujoco.md).

    MuJoCo's elliptic cone bounds the root sum of squares (``total``) by 1, so
    the components share one budget: a hinge carrying its edge moment at the
    limit leaves its contact no sliding friction (``sliding_left``). A real
    strip contact takes its moment from where the normal pressure sits and its
    friction from the shear, so there only sliding and torsion share a budget."""

    sliding: float
    torsional: float
    rolling: float
    normal_n: float

    @property
    def total(self) -> float:
        return math.sqrt(self.sliding ** 2 + self.torsional ** 2 + self.rolling ** 2)

    @property
    def sliding_left(self) -> float:
        """The share of mu N that sliding could still take, given the moments."""
        return math.sqrt(max(0.0, 1.0 - self.torsional ** 2 - self.rolling ** 2))

    def to_json(self) -> dict[str, float]:
        return {"total": round(self.total, 3), "sliding": round(self.sliding, 3),
                "torsional": round(self.torsional, 3), "rolling": round(self.rolling, 3),
                "sliding_left": round(self.sliding_left, 3), "normal_n": round(self.normal_n, 2)}


def cone_usage(model: mujoco.MjModel, data: mujoco.MjData, i: int) -> ConeUsage:
    """The friction cone usage of contact ``i`` (``data.contact[i]``), from the
    force the solver gave it (``mj_contactForce``: normal, two tangential
    forces, then the torque about the normal and about the two tangents, as
    many as the contact's condim) and the friction it used (``contact.friction``:
    sliding, sliding, torsional, rolling, rolling)."""
    c = data.contact[i]
    f = np.zeros(6)
    mujoco.mj_contactForce(model, data, i, f)
    n, mu, dim = float(f[0]), c.friction, int(c.dim)

    def part(values, coeff: float) -> float:
        return float(np.linalg.norm(values) / (coeff * n)) if n > 0 and coeff > 0 else 0.0

    return ConeUsage(
        sliding=part(f[1:3], mu[0]) if dim >= 3 else 0.0,
        torsional=part(f[3:4], mu[2]) if dim >= 4 else 0.0,
        rolling=part(f[4:6], mu[3]) if dim >= 6 else 0.0,
        normal_n=n,
    )


def contact_slip_speed(model: mujoco.MjModel, data: mujoco.MjData, i: int) -> float:
    """How fast the two bodies of contact ``i`` slide past each other [m/s]:
    their velocities at the contact point (``mj_jac``), less the part along the
    normal. Inside the friction cone static friction allows none; MuJoCo's soft
    contacts allow some (creep), which the noslip pass reduces."""
    c = data.contact[i]
    v = []
    for g in (int(c.geom1), int(c.geom2)):
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jacp, None, c.pos, int(model.geom_bodyid[g]))
        v.append(jacp @ data.qvel)
    rel, n = v[1] - v[0], np.asarray(c.frame[:3])
    return float(np.linalg.norm(rel - (rel @ n) * n))


def contact_creep(model: mujoco.MjModel, data: mujoco.MjData, classes: dict[int, str],
                  pair_classes: tuple[str, ...] = GRIP_PAIRS,
                  min_normal_n: float = MIN_CONE_NORMAL_N) -> float:
    """The fastest slip [m/s] among the contacts of ``pair_classes`` that are
    inside their friction cone (below ``AT_CONE_LIMIT``, carrying at least
    ``min_normal_n``): slip that static friction would not allow. 0 if none."""
    out = 0.0
    for k, i, _ in _contacts_by_pair_class(data, classes):
        if k not in pair_classes:
            continue
        u = cone_usage(model, data, i)
        if u.normal_n >= min_normal_n and u.total < AT_CONE_LIMIT:
            out = max(out, contact_slip_speed(model, data, i))
    return out


def contact_cone_usage(model: mujoco.MjModel, data: mujoco.MjData, classes: dict[int, str],
                       min_normal_n: float = MIN_CONE_NORMAL_N) -> dict[str, ConeUsage]:
    """Per pair class, the contact that uses most of its friction cone (of the
    contacts carrying at least ``min_normal_n``): how near the grip is to
    slipping, and through which component."""
    out: dict[str, ConeUsage] = {}
    for k, i, _ in _contacts_by_pair_class(data, classes):
        u = cone_usage(model, data, i)
        if u.normal_n >= min_normal_n and (k not in out or u.total > out[k].total):
            out[k] = u
    return out


# --- object-object: a rectangle cut at phi -------------------------------------------------


def wedge_threshold_deg(mu_object_object: float, mu_pad_object: float) -> float:
    """The cut angle below which a pair squeezed across a cut inclined phi
    from the jaw direction holds: phi* = atan(mu_oo) + atan(mu_po).

    Statics of one piece (pad force F along u, cut normal N and tangential T,
    pad friction f along w): T = (N cos phi - F)/sin phi, f = (F cos phi - N)/sin phi.
    |T| <= mu_oo N and |f| <= mu_po F have a common N iff
    (cos phi + mu_oo sin phi)(cos phi + mu_po sin phi) >= 1, i.e. the two
    friction angles add. With frictionless pads it is tan phi = mu_oo. The
    pieces' weight (< 0.3 N against F >= 20 N) is left out."""
    return math.degrees(math.atan(mu_object_object) + math.atan(mu_pad_object))


WEDGE_LENGTH_M = 0.064
WEDGE_WIDTH_M = 0.020
WEDGE_MIN_TIP_M = 0.006
MAX_WEDGE_DEG = math.degrees(math.atan((WEDGE_LENGTH_M / 2 - WEDGE_MIN_TIP_M) / (WEDGE_WIDTH_M / 2)))
"""Steepest cut the 64 x 20 mm rectangle allows with 6 mm left at the tip."""


def wedge_pair(phi_deg: float, height: float = 0.02) -> RowLayout:
    """A 64 mm (along u) x 20 mm rectangle cut through its centre along a
    line inclined phi from the jaw direction (tests/test_mujoco_friction.py's
    configuration, narrowed so that steeper cuts fit)."""
    hl, hw = WEDGE_LENGTH_M / 2, WEDGE_WIDTH_M / 2
    h = hw * math.tan(math.radians(phi_deg))
    a = np.array([[-hl, -hw], [-h, -hw], [h, hw], [-hl, hw]])
    b = np.array([[-h, -hw], [hl, -hw], [hl, hw], [h, hw]])
    polys, ws = [], []
    for p in (a, b):
        c = polygon_centroid(p)
        polys.append(p - c)
        ws.append(float(c[1]))
    masses = tuple(polygon_area(p) * height * DENSITY for p in polys)
    return RowLayout(
        name=f"wedge phi={phi_deg:.1f}",
        arrangement="wedge",
        polygons=tuple(polys),
        object_ids=(-1, -1),
        yaw=(0.0, 0.0),
        w=tuple(ws),
        heights=(height, height),
        masses=masses,
    )


# --- pad-object: squares hanging on the pads --------------------------------------------------

DROP_FORCE_N = 20.0
"""The 2F-85's minimum grip force: the lightest prisms that can slip."""
DROP_SIDE_M = 0.03


def hanging_squares(n: int, mu_pad_object: float, factor: float, force: float = DROP_FORCE_N) -> RowLayout:
    """n 30 mm squares face to face whose mass puts mu_pad_object at
    ``factor`` times the threshold mu* = n m g / (2 F): they hang on the two
    pad contacts (the contacts between them are internal), so they hold iff
    factor >= 1 (tests/test_mujoco_friction.py, drop threshold)."""
    mass = 2 * force * mu_pad_object / (n * G * factor)
    s = DROP_SIDE_M / 2
    sq = np.array([[-s, -s], [s, -s], [s, s], [-s, s]])
    return RowLayout(
        name=f"{n} square(s) at {factor:g} x mu*",
        arrangement="hanging",
        polygons=(sq,) * n,
        object_ids=(-1,) * n,
        yaw=(0.0,) * n,
        w=(0.0,) * n,
        heights=(0.02,) * n,
        masses=(mass,) * n,
    )


# --- object-table: a square pushed along the table --------------------------------------------

PUSH_SIDE_M = 0.03
PUSH_S = 0.5
"""How long the push lasts [s]: a slipping square covers metres in that time."""
SLID_M = 0.005
"""A square that moved more than this slid (the outcome's push threshold)."""


def push_square(mass_kg: float | None = None, height: float = 0.02) -> RowLayout:
    """One 30 mm acrylic square on the table, to be pushed (``trials.run_push_trial``)."""
    s = PUSH_SIDE_M / 2
    sq = np.array([[-s, -s], [s, -s], [s, s], [-s, s]])
    mass = polygon_area(sq) * height * DENSITY if mass_kg is None else mass_kg
    return RowLayout(name="pushed square", arrangement="pushed", polygons=(sq,), object_ids=(-1,), yaw=(0.0,),
                     w=(0.0,), heights=(height,), masses=(mass,))


def push_force(mu_object_table: float, mass_kg: float, factor: float) -> float:
    """A horizontal force of ``factor`` times the sliding threshold mu m g [N]:
    applied at the centre of mass of a square wider than it is tall, it
    slides the square iff factor > 1 (it would need 1.5 m g to tip it)."""
    return factor * mu_object_table * mass_kg * G
