"""Friction by contact pair, as the compiled cell has it, and the rows that
test Coulomb's law on both sides of each pair's threshold.

The coefficients are read from the world MuJoCo builds (``pair_mu``, by its
documented mixing rules) and from the contacts it actually made
(``contact_mu``), never from mogbench's materials table: the suite checks
the cell, whatever the materials description says.
"""

from __future__ import annotations

import math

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


def pair_mu(model: mujoco.MjModel, g1: int, g2: int) -> float:
    """Sliding friction MuJoCo uses between two geoms: an explicit <pair>
    if there is one, else the higher-priority geom's, else the larger
    (MuJoCo documentation, "Contact parameters")."""
    for p in range(model.npair):
        if {int(model.pair_geom1[p]), int(model.pair_geom2[p])} == {g1, g2}:
            return float(model.pair_friction[p, 0])
    p1, p2 = model.geom_priority[g1], model.geom_priority[g2]
    if p1 != p2:
        return float(model.geom_friction[g1 if p1 > p2 else g2, 0])
    return float(max(model.geom_friction[g1, 0], model.geom_friction[g2, 0]))


def model_mu(model: mujoco.MjModel, object_geoms) -> dict[str, float]:
    """The friction of each pair class in the compiled world (first geoms found)."""
    cls = geom_classes(model, object_geoms)
    first = {}
    objs = [g for g, c in cls.items() if c == "object"]
    for c in ("pad", "table"):
        first[c] = next((g for g, k in cls.items() if k == c), None)
    out = {}
    if len(objs) >= 2:
        out["object-object"] = pair_mu(model, objs[0], objs[1])
    if objs and first["pad"] is not None:
        out["pad-object"] = pair_mu(model, first["pad"], objs[0])
    if objs and first["table"] is not None:
        out["object-table"] = pair_mu(model, first["table"], objs[0])
    return out


def _contacts_by_pair_class(data: mujoco.MjData, classes: dict[int, str]):
    """(pair class, contact) for each contact MuJoCo made between two classified geoms."""
    for i in range(data.ncon):
        c = data.contact[i]
        a, b = classes.get(int(c.geom1)), classes.get(int(c.geom2))
        k = pair_class(a, b) if a is not None and b is not None else None
        if k is not None:
            yield k, c


def contact_mu(model: mujoco.MjModel, data: mujoco.MjData, classes: dict[int, str]) -> dict[str, float]:
    """The sliding friction of the contacts MuJoCo made, by pair class (the
    value it used, from ``data.contact``)."""
    return {k: round(float(c.friction[0]), 4) for k, c in _contacts_by_pair_class(data, classes)}


def contact_depth_mm(model: mujoco.MjModel, data: mujoco.MjData, classes: dict[int, str]) -> dict[str, float]:
    """The deepest penetration of the contacts MuJoCo made, by pair class [mm]:
    how far its soft contacts let the bodies overlap to carry their force."""
    out: dict[str, float] = {}
    for k, c in _contacts_by_pair_class(data, classes):
        out[k] = max(out.get(k, 0.0), round(-1000.0 * float(c.dist), 3))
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
