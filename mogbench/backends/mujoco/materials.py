"""Contact materials of the simulated cell, by contact pair.

Three pair classes decide what a grasp holds, each with its own numbers per
object set (the paper's two sets, Sec. VII-A):

* ``object-object``: prism against prism. The planner's mu is a lower bound of
  this one (paper Sec. IV).
* ``pad-object``: the 2F-85's rubber fingertip pads against a prism (taped or
  bare). The same pads in both experiments; the object's surface differs.
* ``object-table``: a prism against the table top (and the box, which is
  lined with the same board in our cell).

Each pair has a sliding friction coefficient and an **edge patch** length
(MuJoCo's rolling friction, condim 6): a real vertical prism edge pressed on
a face is not a knife edge but a strip of half-width ``a`` (the edge's
rounding flattened by the contact force), so the contact carries a moment
about the edge of up to ``a * N`` before the edge rolls; MuJoCo bounds the
rolling moment by exactly ``rolling * N``. Without it, a vertex pressed
against a neighbour's face is a frictionless hinge and rows of prisms fold
under the squeeze (issue #11). The same patch bounds the torsional moment
about the contact normal (``torsional = a``, condim >= 4).

How MuJoCo is made to use exactly these pairs: object geoms have priority 2
and carry the set's object-object values (equal priority, equal values, so
MuJoCo's max rule returns them); pads, table and box have priority 3, so a
pad-object or table-object contact takes the pad's or table's friction,
condim, solref and solimp, which the world builder sets to the pair's values
for the object set in use (solref and solimp from the pair's contact time
constant and impedance: how stiff the contact is). ``tests/test_mujoco_materials.py`` reads the
friction MuJoCo actually used per pair class from ``data.contact``.

Sources are given per value in ``DEFAULT_MATERIALS``; every value can be
overridden from a materials file (``load_materials``) so that a lab can put in
what it measured (procedure in docs/mujoco.md, "Materials").
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from mogbench.errors import ConfigError

PAIR_CLASSES = ("object-object", "pad-object", "object-table")

OBJECT_PRIORITY = 2
"""Geom priority of objects."""
SURFACE_PRIORITY = 3
"""Geom priority of pads, table and box: above the objects, so their pair values win."""

CONTACT_TIMECONST_S = 0.0025
"""MuJoCo's contact time constant (solref[0], critically damped): the time
scale on which a soft contact removes a penetration. 2.5 ms, as stiff as the
1 ms grasp step allows with margin (MuJoCo raises anything under two steps to
two steps)."""
CONTACT_DMAX = 0.995
"""MuJoCo's contact impedance at depth (solimp[1]): the share of the force
the contact carries rigidly, for the pads and the table. Penetration at a
given force scales with (1 - impedance) * timeconst^2 / mass. A real taped
edge sinks ~0.1-0.25 mm into tape and rubber pads take ~0.2-0.5 mm
(docs/mujoco.md, "Contact stiffness"); with 2.5 ms, 0.995 and the impedance
at full strength from 0.1 mm (CONTACT_SOLIMP_WIDTH_M), prisms squeezed at
60 N sink 0.18 mm into the pads (median, `bench holds`). The cell before
2026-12-15 used 5 ms and 0.99 (experiments/cells/soft-contacts.toml
reproduces it). A materials file may set both per pair class."""
OBJECT_OBJECT_DMAX = 0.9975
"""The impedance at depth between two prisms: tape on tape over acrylic on
both sides, so each contact has the two prisms' masses (6-24 g) where a pad
contact has the arm's; at 0.995 they sank 0.3 mm into each other at 60 N,
at 0.9975 0.17 mm (median), inside the 0.1-0.25 mm a taped edge sinks."""
CONTACT_SOLIMP_D0 = 0.95
"""The impedance at first touch (solimp[0]): softer than at depth, so that a
contact forms without an impulse."""
CONTACT_SOLIMP_WIDTH_M = 0.0001
"""The depth over which the impedance rises from CONTACT_SOLIMP_D0 to dmax
(solimp[2]; MuJoCo's default midpoint 0.5 and power 2 shape the rise). It,
not dmax, sets how far a squeezed prism sinks: a contact settles where
(1 - impedance(depth)) * timeconst^2 * force / mass equals the depth. So it is
the depth at which the modelled contact becomes as stiff as it gets, and the
real counterpart is how far a taped edge sinks before the acrylic under the
tape carries the load: ~0.1-0.25 mm (the tape is 0.25 mm thick); 0.1 mm, the
low end. Until 2026-12-23 it was 1 mm, a value with no source, at which the
impedance at 0.7 mm is still ~0.99 and prisms squeezed at 60 N overlapped
0.74 mm, the pads 0.63 mm (experiments/cells/impedance-width-1mm.toml
reproduces that cell; docs/mujoco.md, "Why the default changed (2026-12-23)").
A materials file may set it per pair class (``contact_width_m``)."""
TIMECONST_RANGE_S = (0.002, 0.05)
"""2 ms is twice the 1 ms grasp step: MuJoCo raises shorter ones to that anyway."""
DMAX_RANGE = (0.95, 0.9999)
WIDTH_RANGE_M = (0.00002, 0.005)
"""20 um (a tenth of the tape) to 5 mm (well beyond any real overlap)."""

GRIP_FORCE_N = 60.0
"""Default grip force [N], inside the 2F-85's 20-235 N; a moderate setting
that holds the heaviest 24 g prism with margin at either mu."""


@dataclass(frozen=True)
class PairMaterial:
    """What one pair class uses: Coulomb friction and the edge patch half-width [m]."""

    mu: float
    edge_patch_m: float
    source: str = ""
    contact_timeconst_s: float = CONTACT_TIMECONST_S
    contact_dmax: float = CONTACT_DMAX
    contact_width_m: float = CONTACT_SOLIMP_WIDTH_M

    @property
    def solref(self) -> tuple[float, float]:
        """MuJoCo's (time constant, damping ratio): critically damped."""
        return (self.contact_timeconst_s, 1.0)

    @property
    def solimp(self) -> tuple[float, float, float, float, float]:
        return (CONTACT_SOLIMP_D0, self.contact_dmax, self.contact_width_m, 0.5, 2.0)

    @property
    def friction(self) -> tuple[float, float, float]:
        """MuJoCo's (sliding, torsional, rolling) for this pair."""
        return (self.mu, self.edge_patch_m, self.edge_patch_m)

    @property
    def condim(self) -> int:
        """6 (sliding, torsion, rolling) when the pair has an edge patch, else 3."""
        return 6 if self.edge_patch_m > 0 else 3


@dataclass(frozen=True)
class ObjectSetMaterials:
    """The three pair classes for one object set."""

    name: str
    object_object: PairMaterial
    pad_object: PairMaterial
    object_table: PairMaterial

    @property
    def mu(self) -> float:
        """Object-object friction: what the planner's mu bounds from below."""
        return self.object_object.mu

    def pair(self, pair_class: str) -> PairMaterial:
        return {"object-object": self.object_object, "pad-object": self.pad_object,
                "object-table": self.object_table}[pair_class]


FRICTIONAL = ObjectSetMaterials(
    "frictional",
    object_object=PairMaterial(
        0.5, 0.0005, contact_dmax=OBJECT_OBJECT_DMAX, source=
        "mu: the paper's value for the taped set (Sec. VII-A (iii)); the planner's lower bound taken as the "
        "true value, the conservative choice. Patch: clear grip tape (~0.25 mm) wrapped round a laser-cut "
        "edge gives an edge radius of ~0.5 mm; a Hertz line contact of that radius on the tape's polymer "
        "(E* ~ 10 MPa) at 60 N over a 20 mm edge has a half-width of ~0.45 mm.",
    ),
    pad_object=PairMaterial(
        1.0, 0.001,
        "mu: dry elastomer on smooth polymer, typically 0.8-1.2 (measure yours: inclined-plane test, "
        "docs/mujoco.md). Patch: a 0.5 mm taped edge pressed into the ~3 mm rubber pad (E ~ 3 MPa) at 60 N "
        "over 20 mm: Hertz half-width ~0.8 mm, rounded to 1 mm.",
    ),
    object_table=PairMaterial(
        0.5, 0.0,
        "tape on a melamine-faced board, estimated equal to tape on tape; measure yours with the "
        "inclined-plane test. No patch: a prism rests on the table on its face.",
    ),
)
"""Objects wrapped in clear grip tape (paper Sec. VII-A)."""

LOW_FRICTION = ObjectSetMaterials(
    "low-friction",
    object_object=PairMaterial(
        0.1, 0.00002, contact_dmax=OBJECT_OBJECT_DMAX, source=
        "mu: bare acrylic; the paper plans with mu = 0.01 but never states the true value: 0.1 is above "
        "that lower bound, gives a friction cone of only 5.7 deg (grasps that need friction between "
        "objects fail) and stays clear of MuJoCo's soft-contact creep below ~0.05. Patch: a bare laser-cut "
        "acrylic edge (radius ~0.1 mm, E* ~ 1.8 GPa) at 60 N over 20 mm: Hertz half-width ~0.02 mm.",
    ),
    pad_object=PairMaterial(
        0.8, 0.001,
        "mu: dry elastomer on smooth acrylic, the low end of 0.8-1.2 (measure yours). Patch: as for the "
        "taped set, the pad's rubber sets it.",
    ),
    object_table=PairMaterial(
        0.3, 0.0,
        "bare acrylic on a melamine-faced board, estimated; measure yours with the inclined-plane test.",
    ),
)
"""The same objects, bare (paper Sec. VII-A)."""

DEFAULT_MATERIALS: dict[str, ObjectSetMaterials] = {m.name: m for m in (FRICTIONAL, LOW_FRICTION)}
OBJECT_SETS = tuple(DEFAULT_MATERIALS)

FRICTIONAL_MU = FRICTIONAL.mu
LOW_FRICTION_MU = LOW_FRICTION.mu

DRIVE_INERTIA_KG = 5.0
"""Reflected inertia of the 2F-85's geared drive on the closure [kg]
(docs/mujoco.md, "Gripper drive"): the one non-contact parameter a materials
file may override, because what a squeezed row does when it gives way depends
on it as much as on the contacts."""
DRIVE_INERTIA_RANGE_KG = (0.01, 50.0)

NOSLIP_ITERATIONS = 50
"""Iterations of MuJoCo's noslip pass (docs/mujoco.md, "Why noslip"): the
second numerical setting a materials file may override ([materials.solver]),
because a pass stopped before it converges leaves part of the soft-contact
creep it exists to remove, in the rolling (edge-patch) dimensions first.
Ten (the cell before 2026-12-15) left rows held by their vertex contacts
creeping at ~1 deg/s until they folded in transit; 50 converge on them (the
exact 7-gon row turns 0.5 deg and is delivered), and the pass stops early at
MuJoCo's noslip_tolerance when it converges sooner."""
NOSLIP_RANGE = (0, 1000)
NOSLIP_TOLERANCE_RANGE = (1e-15, 1e-3)
MUJOCO_NOSLIP_TOLERANCE = 1e-6
"""MuJoCo's own stopping tolerance for the noslip pass: the cell's until 2026-12-25
(``experiments/cells/noslip-tolerance-1e-6.toml`` is that cell, digest and all)."""
NOSLIP_TOLERANCE = 1e-8
"""The noslip pass's stopping tolerance (``[materials.solver] noslip_tolerance``;
docs/mujoco.md, "The converged noslip pass"). The pass stops when an iteration
improves its cost by less than this (relative). At MuJoCo's 1e-6 it stopped
before the rolling dimensions of a long chain of vertex contacts had
converged: rows held in that cell crept about their hinges and folded
seconds after the grip closed, whatever the arm did meanwhile (7 of the rows
``bench holds`` carries; docs/mujoco.md, "Rows that fold while carried").
At 1e-8, with the same 50 iterations, 6 of those 7 are delivered; the pass
then runs more of its iterations on every held step, which costs 20-45 % of
``bench sim``'s speed (docs/mujoco.md, "What a converged noslip pass costs").
Static rolling resistance does not creep, so this is convergence, not a
physical parameter."""

PAD_EDGE_RADIUS_M = 0.0
"""Radius of the pads' vertical edges, at the sides of the 22 mm band [m]
([materials.gripper] pad_edge_radius_m; docs/mujoco.md, "The pads' edges").
0 is the square edge of the modelled pad box, the cell as it was built: no
source gives the 2F-85 pad's edge radius, and the cell does not guess one. A
lab measures its own pads' with a radius gauge (or a profile photographed
beside a scale) across the band's side edge, and sets it here; ``bench
holds`` and a run with the file show what it changes."""
PAD_EDGE_RADIUS_RANGE_M = (0.0, 0.005)
"""Up to 5 mm: within the pad's 6 mm half-thickness and 11 mm half-width."""

MU_RANGE = (0.001, 5.0)
"""Friction coefficients outside this are not a material (a mu of 5 is already tacky rubber)."""
PATCH_RANGE_M = (0.0, 0.005)
"""Edge patch half-widths [m]: 0 (a knife edge) to 5 mm (beyond a rubber pad's thickness)."""


@dataclass(frozen=True)
class CellMaterials:
    """Everything a materials file sets: the pair materials of each object set
    and the gripper drive's reflected inertia."""

    sets: Mapping[str, ObjectSetMaterials]
    drive_inertia_kg: float = DRIVE_INERTIA_KG
    noslip_iterations: int = NOSLIP_ITERATIONS
    pad_edge_radius_m: float = PAD_EDGE_RADIUS_M
    noslip_tolerance: float = NOSLIP_TOLERANCE


DEFAULT_CELL_MATERIALS = CellMaterials(DEFAULT_MATERIALS)


def object_material(object_set: str, cell: CellMaterials | None = None) -> ObjectSetMaterials:
    """The materials of a named object set; unknown names are a ConfigError."""
    table = (cell or DEFAULT_CELL_MATERIALS).sets
    try:
        return table[object_set]
    except KeyError:
        raise ConfigError(
            f"unknown object set {object_set!r}; choose one of {', '.join(sorted(table))}"
        ) from None


def with_overrides(doc: Mapping, where: str = "materials") -> CellMaterials:
    """The default materials with the values of a materials document replaced:
    ``{set: {pair-class: {mu: .., edge_patch_m: .., source: ..}}, gripper:
    {drive_inertia_kg: .., pad_edge_radius_m: ..}, solver: {noslip_iterations: .., noslip_tolerance: ..}}``. Every key is checked; a bad one is a
    ConfigError naming ``where`` and the field."""
    if not isinstance(doc, Mapping):
        raise ConfigError(f"{where}: expected a table of object sets, got {type(doc).__name__}")
    out = dict(DEFAULT_MATERIALS)
    inertia = DRIVE_INERTIA_KG
    noslip = NOSLIP_ITERATIONS
    noslip_tolerance = NOSLIP_TOLERANCE
    edge_radius = PAD_EDGE_RADIUS_M
    for set_name, pairs in doc.items():
        if set_name == "solver":
            if not isinstance(pairs, Mapping) or set(pairs) - {"noslip_iterations", "noslip_tolerance", "source"}:
                raise ConfigError(f"{where}.solver: expected a table with noslip_iterations, noslip_tolerance "
                                  "(and source)")
            if "noslip_iterations" in pairs:
                v = pairs["noslip_iterations"]
                if isinstance(v, bool) or not isinstance(v, int) or not NOSLIP_RANGE[0] <= v <= NOSLIP_RANGE[1]:
                    raise ConfigError(f"{where}.solver.noslip_iterations: expected an integer in "
                                      f"{NOSLIP_RANGE[0]}-{NOSLIP_RANGE[1]}, got {v!r}")
                noslip = v
            if "noslip_tolerance" in pairs:
                noslip_tolerance = _number(f"{where}.solver.noslip_tolerance", pairs["noslip_tolerance"],
                                           NOSLIP_TOLERANCE_RANGE)
            continue
        if set_name == "gripper":
            if not isinstance(pairs, Mapping) or set(pairs) - {"drive_inertia_kg", "pad_edge_radius_m", "source"}:
                raise ConfigError(f"{where}.gripper: expected a table with drive_inertia_kg, pad_edge_radius_m "
                                  "(and source)")
            if "drive_inertia_kg" in pairs:
                inertia = _number(f"{where}.gripper.drive_inertia_kg", pairs["drive_inertia_kg"], DRIVE_INERTIA_RANGE_KG)
            if "pad_edge_radius_m" in pairs:
                edge_radius = _number(f"{where}.gripper.pad_edge_radius_m", pairs["pad_edge_radius_m"],
                                      PAD_EDGE_RADIUS_RANGE_M)
            continue
        if set_name not in DEFAULT_MATERIALS:
            raise ConfigError(
                f"{where}: unknown object set {set_name!r}; choose one of {', '.join(OBJECT_SETS)} (or gripper, solver)"
            )
        if not isinstance(pairs, Mapping):
            raise ConfigError(f"{where}.{set_name}: expected a table of pair classes")
        current = out[set_name]
        for pair_class, values in pairs.items():
            field_name = str(pair_class).replace("-", "_")
            if pair_class not in PAIR_CLASSES:
                raise ConfigError(
                    f"{where}.{set_name}: unknown pair class {pair_class!r}; choose one of {', '.join(PAIR_CLASSES)}"
                )
            if not isinstance(values, Mapping):
                raise ConfigError(f"{where}.{set_name}.{pair_class}: expected a table with mu and edge_patch_m")
            pair = current.pair(pair_class)
            for key, value in values.items():
                f = f"{where}.{set_name}.{pair_class}.{key}"
                if key == "source":
                    pair = replace(pair, source=str(value))
                elif key == "mu":
                    pair = replace(pair, mu=_number(f, value, MU_RANGE))
                elif key == "edge_patch_m":
                    pair = replace(pair, edge_patch_m=_number(f, value, PATCH_RANGE_M))
                elif key == "contact_timeconst_s":
                    pair = replace(pair, contact_timeconst_s=_number(f, value, TIMECONST_RANGE_S))
                elif key == "contact_dmax":
                    pair = replace(pair, contact_dmax=_number(f, value, DMAX_RANGE))
                elif key == "contact_width_m":
                    pair = replace(pair, contact_width_m=_number(f, value, WIDTH_RANGE_M))
                else:
                    raise ConfigError(f"{f}: unknown field; choose mu, edge_patch_m, contact_timeconst_s, "
                                      "contact_dmax, contact_width_m or source")
            current = replace(current, **{field_name: pair})
        out[set_name] = current
    return CellMaterials(out, inertia, noslip, edge_radius, noslip_tolerance)


def cell_digest(cell: CellMaterials | None = None) -> str:
    """A fingerprint of every number the materials put into the compiled cell
    (each pair's friction, edge patch, solref and solimp per object set, the
    drive's inertia, the noslip iterations and tolerance, a pad edge radius; not the sources' prose). It is part
    of each simulated episode's identity, so results of one cell are never
    resumed into, or taken for, another's: the default cell changed on
    2026-12-15, 2026-12-23 and 2026-12-25, and a results directory written
    before a change is refused."""
    cell = cell or DEFAULT_CELL_MATERIALS
    numbers: dict[str, object] = {"drive_inertia_kg": cell.drive_inertia_kg,
                                  "noslip_iterations": cell.noslip_iterations}
    if cell.pad_edge_radius_m:  # square pad edges are the cell as it was before the radius could be set
        numbers["pad_edge_radius_m"] = cell.pad_edge_radius_m
    if cell.noslip_tolerance != MUJOCO_NOSLIP_TOLERANCE:  # MuJoCo's own is the cell before it could be set
        numbers["noslip_tolerance"] = cell.noslip_tolerance
    for name in sorted(cell.sets):
        for pair_class in PAIR_CLASSES:
            pair = cell.sets[name].pair(pair_class)
            numbers[f"{name}.{pair_class}"] = [pair.mu, pair.edge_patch_m, list(pair.solref), list(pair.solimp)]
    text = json.dumps(numbers, sort_keys=True, separators=(",", ":"))
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()[:16]


def load_materials(path: str | Path) -> CellMaterials:
    """Materials from a TOML (or JSON) file: overrides of the defaults, under
    a ``[materials]`` table or at the top level (see docs/mujoco.md)."""
    from mogbench.loading import load_object

    doc = load_object(path, kind="materials", fmt="json" if str(path).endswith(".json") else "toml")
    return with_overrides(doc.get("materials", doc), where=str(path))


def _number(field_name: str, value: object, bounds: tuple[float, float]) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{field_name}: expected a number, got {value!r}")
    v = float(value)
    lo, hi = bounds
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ConfigError(f"{field_name}: {value!r} is outside {lo:g}-{hi:g}")
    return v
