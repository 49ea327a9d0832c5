"""Materials by contact pair (issue #11, item 2): MuJoCo's priority and mixing
rules must produce exactly the pair values of ``materials``, read back from
the contacts MuJoCo built during a real grasp; bad materials are refused."""

import json
import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from mogbench.backends.base import Uncertainty
from mogbench.backends.mujoco import materials
from mogbench.backends.mujoco.backend import MujocoBackend
from mogbench.backends.mujoco.pick import run_pick_cycle
from mogbench.backends.mujoco.watcher import Periodic, PickWatcher
from mogbench.backends.mujoco.world import PAD_EDGE_GEOMS, present
from mogbench.errors import ConfigError
from mogbench.grasp import Grasp
from mogbench.paths import EXPERIMENTS_DIR
from mogbench.scene.format import Scene, SceneObject

CX, CY = 0.05, 0.05


def square(oid, cx, side=0.03, mass=0.012):
    h = side / 2
    v = np.array([[cx - h, CY - h], [cx + h, CY - h], [cx + h, CY + h], [cx - h, CY + h]])
    return SceneObject(oid, v, 0.02, mass)


def contacts_by_class(b: MujocoBackend) -> dict[str, set[tuple]]:
    """(friction triple, condim) of every active contact, by pair class."""
    m, d, h = b.model, b.data, b.h
    pads = {m.geom(n).id for n in ("left_pad", "right_pad")} | set(present(m, PAD_EDGE_GEOMS))
    table = {m.geom("table_top").id}
    out: dict[str, set[tuple]] = {"object-object": set(), "pad-object": set(), "object-table": set()}
    for i in range(d.ncon):
        c = d.contact[i]
        g = {int(c.geom1), int(c.geom2)}
        objs = g & set(h.object_geom_to_id)
        key = None
        if len(objs) == 2:
            key = "object-object"
        elif objs and g & pads:
            key = "pad-object"
        elif objs and g & table:
            key = "object-table"
        if key:
            # contact.friction is (slide, slide, spin, roll, roll); only condim's components act
            used = (0, 2, 3)[: {3: 1, 4: 2, 6: 3}[int(c.dim)]]
            out[key].add((tuple(round(float(c.friction[j]), 9) for j in used), int(c.dim)))
    return out


@pytest.mark.parametrize("object_set,pad_edge_radius_m", [("frictional", 0.0), ("low-friction", 0.0),
                                                          ("frictional", 0.002)])
def test_each_pair_class_uses_its_own_material_during_a_grasp(object_set, pad_edge_radius_m):
    scene = Scene((square(0, CX - 0.015), square(1, CX + 0.015)))
    cell = replace(materials.DEFAULT_CELL_MATERIALS, pad_edge_radius_m=pad_edge_radius_m)
    b = MujocoBackend(object_set=object_set, uncertainty=Uncertainty.none(), materials_table=cell)
    b.reset(scene, np.random.default_rng(0))
    seen: dict[str, set[tuple]] = {k: set() for k in materials.PAIR_CLASSES}

    def watch(_data):
        for k, v in contacts_by_class(b).items():
            seen[k] |= v

    b.cell.watch(Periodic(watch, 0.005))  # every 5 ms through the whole cycle
    assert run_pick_cycle(b.cell, Grasp(CX, CY, 0.0)).abort is None
    want = materials.object_material(object_set)
    for pair_class in materials.PAIR_CLASSES:
        pair = want.pair(pair_class)
        expected = (tuple(round(f, 9) for f in pair.friction[: {3: 1, 4: 2, 6: 3}[pair.condim]]), pair.condim)
        assert seen[pair_class] == {expected}, (pair_class, seen[pair_class], expected)


def test_a_lab_s_materials_file_overrides_the_defaults(tmp_path):
    f = tmp_path / "lab.toml"
    f.write_text('[materials.frictional.pad-object]\nmu = 1.3\nsource = "tilt test, 2026-12-01"\n')
    table = materials.load_materials(f)
    assert table.sets["frictional"].pad_object.mu == 1.3
    assert table.sets["frictional"].pad_object.edge_patch_m == materials.FRICTIONAL.pad_object.edge_patch_m
    assert table.sets["frictional"].object_object == materials.FRICTIONAL.object_object
    assert table.drive_inertia_kg == materials.DRIVE_INERTIA_KG
    b = MujocoBackend(uncertainty=Uncertainty.none(), materials_table=table)
    b.reset(Scene((square(0, CX),)), np.random.default_rng(0))
    assert b.model.geom("left_pad").friction[0] == pytest.approx(1.3)
    f.write_text("[materials.gripper]\ndrive_inertia_kg = 2.5\n")
    b = MujocoBackend(uncertainty=Uncertainty.none(), materials_table=materials.load_materials(f))
    b.reset(Scene((square(0, CX),)), np.random.default_rng(0))
    assert b.model.dof_armature[b.model.joint("left_finger").dofadr[0]] == pytest.approx(5.0)
    assert b.model.opt.noslip_iterations == materials.NOSLIP_ITERATIONS
    f.write_text("[materials.solver]\nnoslip_iterations = 50\n")
    b = MujocoBackend(uncertainty=Uncertainty.none(), materials_table=materials.load_materials(f))
    b.reset(Scene((square(0, CX),)), np.random.default_rng(0))
    assert b.model.opt.noslip_iterations == 50


def test_contact_stiffness_by_pair_class_is_what_mujoco_uses_and_sets_the_penetration(tmp_path):
    """Each pair class's time constant, impedance and impedance width reach
    data.contact; a softer pair overlaps more under the same squeeze, and a
    pair whose impedance reaches dmax at a greater depth (the 1 mm of the cell
    until 2026-12-23) overlaps more."""
    from mogbench.validation.friction import contact_depth_mm, geom_classes

    soft, wide = tmp_path / "soft.toml", tmp_path / "wide.toml"
    soft.write_text("[materials.frictional.object-object]\ncontact_timeconst_s = 0.005\ncontact_dmax = 0.99\n"
                    "[materials.frictional.pad-object]\ncontact_timeconst_s = 0.004\n")
    wide.write_text("[materials.frictional.object-object]\ncontact_width_m = 0.001\n")
    depth, used = {}, {}
    for name, cell in (("default", None), ("soft", materials.load_materials(soft)),
                       ("wide", materials.load_materials(wide))):
        b = MujocoBackend(uncertainty=Uncertainty.none(), materials_table=cell)
        b.reset(Scene((square(0, CX - 0.015, mass=0.006), square(1, CX + 0.015, mass=0.006))), np.random.default_rng(0))
        classes = geom_classes(b.model, b.h.object_geom_to_id)
        seen: dict[str, set] = {}

        def watch(d, b=b, classes=classes, seen=seen):
            for i in range(d.ncon):
                c = d.contact[i]
                a, k = classes.get(int(c.geom1)), classes.get(int(c.geom2))
                if a and k and {a, k} in ({"object"}, {"pad", "object"}):
                    key = "object-object" if a == k else "pad-object"
                    seen.setdefault(key, set()).add(
                        (tuple(np.round(c.solref, 6)), round(float(c.solimp[1]), 6), round(float(c.solimp[2]), 6)))

        probe_depth = {}

        class Squeeze(PickWatcher):
            def end(self, phase, d, completed, b=b, classes=classes, out=probe_depth):
                if phase == "closing":
                    out.update(contact_depth_mm(b.model, d, classes))

        b.cell.watch(Periodic(watch, 0.01))
        b.cell.watch(Squeeze())
        run_pick_cycle(b.cell, Grasp(CX, CY, 0.0))
        depth[name], used[name] = probe_depth, seen
    assert used["default"] == {"object-object": {((0.0025, 1.0), 0.9975, 0.0001)},
                               "pad-object": {((0.0025, 1.0), 0.995, 0.0001)}}
    assert used["soft"] == {"object-object": {((0.005, 1.0), 0.99, 0.0001)},
                            "pad-object": {((0.004, 1.0), 0.995, 0.0001)}}
    assert used["wide"] == {"object-object": {((0.0025, 1.0), 0.9975, 0.001)},
                            "pad-object": {((0.0025, 1.0), 0.995, 0.0001)}}
    for k in ("object-object", "pad-object"):
        assert depth["default"][k] < 0.8 * depth["soft"][k], (k, depth)
    assert depth["wide"]["object-object"] > 1.4 * depth["default"]["object-object"], depth
    assert depth["wide"]["pad-object"] == pytest.approx(depth["default"]["pad-object"], rel=0.2), depth


@pytest.mark.parametrize(
    "doc,field",
    [
        ({"frictional": {"pad-object": {"mu": -0.2}}}, "frictional.pad-object.mu"),
        ({"frictional": {"pad-object": {"mu": math.nan}}}, "frictional.pad-object.mu"),
        ({"frictional": {"object-object": {"mu": "high"}}}, "frictional.object-object.mu"),
        ({"frictional": {"object-object": {"edge_patch_m": 0.5}}}, "frictional.object-object.edge_patch_m"),
        ({"frictional": {"pad-table": {"mu": 0.5}}}, "unknown pair class 'pad-table'"),
        ({"sticky": {"pad-object": {"mu": 0.5}}}, "unknown object set 'sticky'"),
        ({"frictional": {"pad-object": {"nu": 0.5}}}, "frictional.pad-object.nu"),
        ({"frictional": {"pad-object": {"contact_timeconst_s": 0.001}}}, "frictional.pad-object.contact_timeconst_s"),
        ({"low-friction": {"object-object": {"contact_dmax": 1.0}}}, "low-friction.object-object.contact_dmax"),
        ({"frictional": {"pad-object": {"contact_width_m": 0.0}}}, "frictional.pad-object.contact_width_m: 0.0 is outside"),
        ({"frictional": {"object-table": {"contact_width_m": math.nan}}}, "frictional.object-table.contact_width_m"),
        ({"low-friction": {"pad-object": {"contact_width_m": "0.1 mm"}}},
         "low-friction.pad-object.contact_width_m: expected a number"),
        ({"gripper": {"drive_inertia_kg": 0.0}}, "gripper.drive_inertia_kg"),
        ({"gripper": {"stiffness": 1.0}}, "gripper: expected a table with drive_inertia_kg"),
        ({"gripper": {"pad_edge_radius_m": 0.006}}, "gripper.pad_edge_radius_m: 0.006 is outside 0-0.005"),
        ({"gripper": {"pad_edge_radius_m": -0.001}}, "gripper.pad_edge_radius_m"),
        ({"gripper": {"pad_edge_radius_m": math.nan}}, "gripper.pad_edge_radius_m"),
        ({"gripper": {"pad_edge_radius_m": "1 mm"}}, "gripper.pad_edge_radius_m: expected a number"),
        ({"solver": {"noslip_iterations": 2.5}}, "solver.noslip_iterations"),
        ({"solver": {"noslip_iterations": -1}}, "solver.noslip_iterations"),
        ({"solver": {"iterations": 10}}, "solver: expected a table with noslip_iterations"),
        ({"solver": {"noslip_tolerance": 0.0}}, "solver.noslip_tolerance: 0.0 is outside 1e-15-0.001"),
        ({"solver": {"noslip_tolerance": 0.01}}, "solver.noslip_tolerance: 0.01 is outside"),
        ({"solver": {"noslip_tolerance": math.nan}}, "solver.noslip_tolerance"),
        ({"solver": {"noslip_tolerance": "1e-10"}}, "solver.noslip_tolerance: expected a number"),
    ],
)
def test_bad_materials_are_refused_naming_the_field(doc, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.").replace("(", r"\(")):
        materials.with_overrides(doc)


def test_a_pad_edge_radius_is_its_own_cell_and_square_edges_are_the_cell_as_before(tmp_path):
    f = tmp_path / "rounded.toml"
    f.write_text('[materials.gripper]\npad_edge_radius_m = 0.0015\nsource = "radius gauge, 2026-12-18"\n')
    cell = materials.load_materials(f)
    assert cell.pad_edge_radius_m == 0.0015 and cell.drive_inertia_kg == materials.DRIVE_INERTIA_KG
    # the digest names the cell: a rounded one is another cell; a radius of 0 is the default's digest unchanged,
    # so results written before the radius could be set are still this cell's
    square_edges = replace(materials.DEFAULT_CELL_MATERIALS, pad_edge_radius_m=0.0)
    assert materials.cell_digest(square_edges) == materials.cell_digest()
    assert materials.cell_digest(cell) != materials.cell_digest()
    b = MujocoBackend(uncertainty=Uncertainty.none(), materials_table=cell)
    b.reset(Scene((square(0, CX - 0.015), square(1, CX + 0.015))), np.random.default_rng(0))
    assert b.model.geom("left_pad_edge_0").size[0] == pytest.approx(0.0015)
    # the edges carry the pads' material, and the pad-object friction study reaches them too
    for g in ("left_pad_edge_0", "right_pad_edge_1"):
        assert b.model.geom(g).priority[0] == b.model.geom("left_pad").priority[0]
        assert list(b.model.geom(g).friction) == list(b.model.geom("left_pad").friction)
    b.set_pair_friction("pad-object", 0.7)
    assert b.model.geom("right_pad_edge_1").friction[0] == pytest.approx(0.7)


def test_a_noslip_tolerance_reaches_mujoco_and_is_its_own_cell(tmp_path):
    f = tmp_path / "converged.toml"
    f.write_text("[materials.solver]\nnoslip_iterations = 400\nnoslip_tolerance = 1e-10\n")
    cell = materials.load_materials(f)
    assert (cell.noslip_iterations, cell.noslip_tolerance) == (400, 1e-10)
    b = MujocoBackend(uncertainty=Uncertainty.none(), materials_table=cell)
    b.reset(Scene((square(0, CX),)), np.random.default_rng(0))
    assert (b.model.opt.noslip_iterations, b.model.opt.noslip_tolerance) == (400, 1e-10)
    default = MujocoBackend(uncertainty=Uncertainty.none())
    default.reset(Scene((square(0, CX),)), np.random.default_rng(0))
    assert default.model.opt.noslip_tolerance == materials.NOSLIP_TOLERANCE != mujoco.MjOption().noslip_tolerance
    # another tolerance is another cell, and the default is the committed CI baseline's
    assert materials.cell_digest(cell) != materials.cell_digest(replace(cell, noslip_tolerance=1e-8))
    baseline = json.loads((EXPERIMENTS_DIR / "ci_baseline.json").read_text())
    assert materials.cell_digest() == baseline["cell"]


def test_the_cell_before_the_converged_noslip_pass_keeps_its_digest():
    """MuJoCo's own tolerance (the cell until 2026-12-25) is left out of the
    digest, so experiments/cells/noslip-tolerance-1e-6.toml is that cell: its
    results, kept as history, can be resumed and compared under the file."""
    earlier = materials.load_materials(EXPERIMENTS_DIR / "cells" / "noslip-tolerance-1e-6.toml")
    assert earlier.noslip_tolerance == materials.MUJOCO_NOSLIP_TOLERANCE == mujoco.MjOption().noslip_tolerance
    assert earlier == replace(materials.DEFAULT_CELL_MATERIALS, noslip_tolerance=1e-6)
    kept = EXPERIMENTS_DIR / "results" / "table2_noslip_1e-6" / "mognet" / "summary.json"
    kept_cell = json.loads(kept.read_text())["options"]["cell"]
    assert materials.cell_digest(earlier) == kept_cell != materials.cell_digest()


@pytest.mark.slow
def test_a_row_held_near_its_fold_bound_is_carried_only_with_the_noslip_pass_converged():
    """At MuJoCo's tolerance (the cell until 2026-12-25) the noslip pass stops
    while the hinges of this vertex-to-face row of three pentagons still creep:
    lifted whole, it folds in transit (3.5 s after the jaws closed) and its
    prisms fall short of the box. In the default cell (tolerance 1e-8) the same
    draw is delivered whole."""
    from mogbench.validation.bench import row_trial
    from mogbench.validation.trials import run_trials

    t = row_trial("vertex-to-face 5-gon k=3", 19)
    earlier = EXPERIMENTS_DIR / "cells" / "noslip-tolerance-1e-6.toml"
    unconverged, default = run_trials([replace(t, materials=str(earlier)), t], 2)
    assert unconverged["lifted"] == 3 and unconverged["delivered"] < 3
    assert unconverged["left_table_by_cause"].get("dropped while carried", 0) >= 1
    assert default["lifted"] == 3 and default["delivered"] == 3 and default["left_table"] == 0


def test_a_materials_file_that_is_not_toml_is_refused(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_bytes(b"\xff\xfe\x00[")
    with pytest.raises(ConfigError, match="bad.toml"):
        materials.load_materials(f)


@pytest.mark.parametrize("force,speed", [(10.0, None), (300.0, None), (60.0, 0.01), (60.0, 0.2)])
def test_gripper_settings_outside_the_2f85_ranges_are_refused_before_simulating(force, speed):
    from mogbench.backends.mujoco.timing import DEFAULT_TIME_MODEL

    tm = DEFAULT_TIME_MODEL if speed is None else DEFAULT_TIME_MODEL.__class__(
        **{**DEFAULT_TIME_MODEL.__dict__, "gripper_close_speed": speed}
    )
    with pytest.raises(ConfigError, match="grip force|gripper speed"):
        MujocoBackend(grip_force=force, time_model=tm)


def test_the_run_options_reach_the_mujoco_backend(tmp_path):
    from mogbench.harness.backends import make_backend

    f = tmp_path / "lab.toml"
    f.write_text("[materials.low-friction.object-table]\nmu = 0.15\n")
    b = make_backend("mujoco", "low-friction", Uncertainty.none(), False, {"materials": str(f), "grip_force": 100})
    assert b.grip_force == 100 and b.material.object_table.mu == 0.15
    assert b.time_model.gripper_close_speed == 0.10  # the time model's, unless the options set it
    b = make_backend("mujoco", "frictional", Uncertainty.none(), False, {"grip_speed": 0.05})
    assert b.time_model.gripper_close_speed == 0.05
    with pytest.raises(ConfigError, match="grip_force"):
        make_backend("mujoco", "frictional", Uncertainty.none(), False, {"grip_force": "strong"})
    for bad in (0.01, 0.2, "fast", True):
        with pytest.raises(ConfigError, match=r"backend_options\.grip_speed: expected a closing speed in 0\.02-0\.15"):
            make_backend("mujoco", "frictional", Uncertainty.none(), False, {"grip_speed": bad})
    with pytest.raises(ConfigError, match="materials, grip_force and grip_speed"):
        make_backend("mujoco", "frictional", Uncertainty.none(), False, {"cell_config": "x"})


def test_mujoco_mixing_rule_is_what_the_priorities_assume():
    """Independent of the cell: at unequal priority the higher geom's friction
    and condim win, even when the other's friction is larger."""
    xml = """<mujoco><worldbody>
      <geom name="floor" type="plane" size="1 1 0.1" friction="0.3 0.001 0.001" priority="3" condim="3"/>
      <body pos="0 0 0.05"><freejoint/><geom type="box" size="0.05 0.05 0.05" friction="0.9 0.01 0.01" priority="2" condim="6"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.ncon > 0
    assert d.contact[0].friction[0] == pytest.approx(0.3) and d.contact[0].dim == 3
