"""bench holds: row geometry, the in-band area fraction, per-seed
determinism, and a tiny end-to-end run through the real pick cycle."""

import argparse
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from mogbench.geometry.jaws import in_band_area_fraction
from mogbench.gripper import ROBOTIQ_2F85
from mogbench.scene.objects import ObjectSpec
from mogbench.validation import rows as R
from mogbench.validation.friction import wedge_threshold_deg
from mogbench.validation.trials import draw_scene, trial_seed

HALF_BAND = ROBOTIQ_2F85.pad_width / 2


def square(side=0.02):
    s = side / 2
    return np.array([[-s, -s], [s, -s], [s, s], [-s, s]])


def spec(v, n_sides=None):
    return ObjectSpec(0, np.asarray(v, float), 0.02, 0.01)


# --- in-band area fraction, by hand ---------------------------------------------------------


def test_in_band_fraction_of_a_centred_square_is_band_over_side():
    sq = square(0.04) + [0.1, 0.2]
    assert in_band_area_fraction([sq], (0.1, 0.2, 0.0), 0.022) == pytest.approx([0.022 / 0.04])
    # turned by 90 deg the band runs the other way over the same square
    assert in_band_area_fraction([sq], (0.1, 0.2, math.pi / 2), 0.022) == pytest.approx([0.55])


def test_in_band_fraction_of_offset_and_missing_squares():
    sq = square(0.04)  # y in [-0.02, 0.02]
    got = in_band_area_fraction([sq + [0, 0.015], sq + [0, 0.05]], (0.0, 0.0, 0.0), 0.022)
    # first: y in [-0.005, 0.035], band [-0.011, 0.011] keeps 16 mm of 40; second misses
    assert got == pytest.approx([0.016 / 0.04, 0.0])


def test_in_band_fraction_of_a_triangle_tip_is_quadratic():
    # triangle with apex at y = 0.011 (band edge) and base 20 mm lower: the band
    # holds its whole area. Shifted up 10 mm, its tip of height 10 mm (a similar
    # triangle, (10/20)^2 of the area) sticks out: 3/4 inside. Shifted down
    # 10 mm, only the 12 mm below the apex is inside: (12/20)^2 = 0.36.
    tri = np.array([[-0.01, -0.009], [0.01, -0.009], [0.0, 0.011]])
    assert in_band_area_fraction([tri], (0.0, 0.0, 0.0), 0.022) == pytest.approx([1.0])
    assert in_band_area_fraction([tri + [0, 0.010]], (0.0, 0.0, 0.0), 0.022) == pytest.approx([0.75])
    assert in_band_area_fraction([tri - [0, 0.010]], (0.0, 0.0, 0.0), 0.022) == pytest.approx([0.36])
    # with the jaw direction along x (theta = pi/2 turns the band to |x| <= 11 mm): whole triangle again
    assert in_band_area_fraction([tri], (0.0, 0.0, math.pi / 2), 0.022) == pytest.approx([1.0])


# --- row geometry ---------------------------------------------------------------------------


def test_gap_along_u_of_two_squares():
    a = square()
    b = square() + [0.025, 0.003]
    assert R.gap_along_u(a, b) == pytest.approx(0.005)
    assert R.gap_along_u(a, square() + [0.015, 0.0]) == pytest.approx(-0.005)
    assert R.gap_along_u(a, square() + [0.0, 0.05]) == math.inf


def test_squares_face_to_face_touch_on_full_faces_along_the_axis():
    lay = R.identical_row(spec(square()), "face-to-face", 3)
    polys = R.place(lay, [0.0, 0.0])
    cs = R.contacts(polys)
    assert [c.kind for c in cs] == ["face-to-face"] * 2
    assert all(c.normal_tilt_deg == pytest.approx(0.0, abs=1e-6) for c in cs)
    assert R.row_length(polys) == pytest.approx(0.06)
    assert all(abs(c.point[1]) <= HALF_BAND for c in cs)
    assert lay.notes == ()


@pytest.mark.parametrize("arrangement,kind", [("vertex-to-face", "vertex-to-face"),
                                              ("vertex-to-vertex", "vertex-to-vertex")])
def test_a_pentagon_row_makes_the_contacts_drawn_inside_the_band(arrangement, kind):
    ang = np.linspace(0, 2 * np.pi, 6)[:-1] + 0.3
    pent = 0.011 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    lay = R.identical_row(spec(pent), arrangement, 3)
    polys = R.place(lay, [0.0, 0.0])
    cs = R.contacts(polys)
    assert [c.kind for c in cs] == [kind, kind]
    assert all(abs(p[1]) <= HALF_BAND for p in R.contact_points(polys))
    if kind == "vertex-to-face":
        assert all(c.normal_tilt_deg == pytest.approx(0.0, abs=1e-6) for c in cs)


def test_triangles_cannot_be_face_to_face_beyond_two_and_say_so():
    tri = np.array([[-0.01, -0.006], [0.01, -0.006], [0.0, 0.011]])
    two = R.identical_row(spec(tri), "face-to-face", 2)
    assert two.notes == () and R.contacts(R.place(two, [0.0]))[0].kind == "face-to-face"
    three = R.identical_row(spec(tri), "face-to-face", 3)
    assert any("inclined" in n for n in three.notes)
    c = R.contacts(R.place(three, [0.0, 0.0]))
    assert [x.kind for x in c] == ["face-to-face"] * 2
    assert all(x.normal_tilt_deg > 20 for x in c)


def test_gaps_and_offsets_are_as_drawn():
    lay = R.identical_row(spec(square()), "face-to-face", 3)
    rng = np.random.default_rng(3)
    dw, dyaw = rng.uniform(-0.002, 0.002, 3), rng.uniform(-0.05, 0.05, 3)
    polys = R.place(lay, [0.0015, 0.0007], dw, dyaw)
    assert R.gap_along_u(polys[0], polys[1]) == pytest.approx(0.0015, abs=1e-9)
    assert R.gap_along_u(polys[1], polys[2]) == pytest.approx(0.0007, abs=1e-9)
    centroids = [p.mean(axis=0) for p in polys]
    assert [c[1] for c in centroids] == pytest.approx(list(np.array(lay.w) + dw), abs=1e-9)


def test_rows_too_long_for_the_opening_are_flagged():
    lay = R.identical_row(spec(square(0.03)), "face-to-face", 3)  # 90 mm > 85 mm opening
    assert any("long" in n for n in lay.notes)


def test_wedge_threshold_adds_friction_angles():
    assert wedge_threshold_deg(0.5, 0.0) == pytest.approx(math.degrees(math.atan(0.5)))
    assert wedge_threshold_deg(0.1, 0.1) == pytest.approx(2 * math.degrees(math.atan(0.1)))
    # the statics at phi*: (cos + mu_oo sin)(cos + mu_po sin) = 1
    phi = math.radians(wedge_threshold_deg(0.3, 0.7))
    assert (math.cos(phi) + 0.3 * math.sin(phi)) * (math.cos(phi) + 0.7 * math.sin(phi)) == pytest.approx(1.0)


# --- determinism ----------------------------------------------------------------------------


def test_trial_scenes_depend_on_the_seed_only():
    lay = R.identical_row(spec(square()), "vertex-to-face", 3)
    s1 = trial_seed("row", 4, 0)
    assert s1 == trial_seed("row", 4, 0) != trial_seed("row", 5, 0) != trial_seed("other", 4, 0)
    a = draw_scene(lay, np.random.default_rng(s1))
    b = draw_scene(lay, np.random.default_rng(s1))
    c = draw_scene(lay, np.random.default_rng(s1 + 1))
    assert all(np.array_equal(x.vertices, y.vertices) for x, y in zip(a.objects, b.objects))
    assert not all(np.array_equal(x.vertices, y.vertices) for x, y in zip(a.objects, c.objects))


# --- end to end -----------------------------------------------------------------------------


def _args(**kw):
    from mogbench.cli.bench import add_arguments

    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args(["holds", *kw.pop("argv")])


def test_tiny_bench_run_structure_and_squares_hold(tmp_path):
    from mogbench.validation.bench import run_bench

    md = tmp_path / "holds.md"
    args = _args(argv=["--json", "--trials", "2", "--families", "4", "--k", "2", "--arrangements", "face-to-face",
                       "--sections", "rows", "--no-mixed", "--markdown", str(md)])
    f = run_bench(args)
    json.dumps(f)
    (row,) = f["rows"]
    assert row["config"] == "face-to-face 4-gon k=2" and row["trials"] == 2 and row["k"] == 2
    assert set(row) >= {"lifted_whole", "lifted_whole_fraction", "mean_delivered", "left_table", "failures"}
    # the trials that were not lifted whole, by index (what `mogbench explain --row CONFIG --trial N` takes)
    assert len(row["not_lifted_whole"]) == 2 - row["lifted_whole"] and set(row["not_lifted_whole"]) <= {0, 1}
    assert f["rows_peak_speed_closing_m_s"]["n"] == 2
    # the squeeze's deepest penetration, per pair class the squares made (read from data.contact)
    assert set(f["rows_contact_depth_mm"]) >= {"object-object", "pad-object"}
    depth = f["rows_contact_depth_mm"]
    assert all(0 < depth[k]["p50"] <= depth[k]["max"] < 1 for k in ("object-object", "pad-object")), depth
    # resting on the table carries only the prisms' weight: next to no overlap
    assert all(0 <= d["p50"] <= d["max"] < 1 for d in depth.values()), depth
    assert "| face-to-face 4-gon k=2 |" in md.read_text()
    # the cone usage of the most loaded contacts, read at the end of the squeeze and of the lift
    cone = f["rows_friction_cone"]
    assert cone["squeezed_rows"] == 2 and cone["carried_whole_rows"] <= 2
    assert "Friction cone usage of the most loaded grip contact" in md.read_text()
    # two squares face to face at mu 0.5 are lifted whole (they hold in the current cell too)
    from mogbench.validation.trials import Trial, run_trial

    lay = R.identical_row(ObjectSpec(0, square(0.03), 0.02, 0.012), "face-to-face", 2)
    r = run_trial(Trial("squares", 0, lay, "frictional", 60.0, trial_seed("squares", 0, 0)))
    assert r["lifted_whole"] and r["delivered"] == 2, r


def test_results_do_not_depend_on_workers():
    from mogbench.validation.trials import Trial, run_trials

    lay = R.identical_row(ObjectSpec(0, square(0.02), 0.02, 0.01), "vertex-to-face", 2)
    trials = [Trial("v", i, lay, "frictional", 60.0, trial_seed("v", i, 0)) for i in range(2)]
    assert run_trials(trials, 1) == run_trials(trials, 2)


def test_bad_options_are_refused_before_simulation():
    from mogbench.errors import ConfigError
    from mogbench.validation.bench import run_bench

    for argv in (["--families", "9"], ["--k", "1"], ["--sections", "rows,nope"], ["--object-set", "wood"],
                 ["--trials", "0"], ["--grip-force", "300"]):
        with pytest.raises(ConfigError):
            run_bench(_args(argv=argv))
    with pytest.raises(ConfigError, match="gripper speed 0.3 m/s is outside the Robotiq 2F-85's 20-150 mm/s"):
        run_bench(_args(argv=["--grip-speed", "0.3"]))


def test_a_trial_closes_at_the_suite_s_closing_speed(monkeypatch):
    import mogbench.backends.mujoco.backend as backend_module
    from mogbench.validation.bench import row_trial
    from mogbench.validation.trials import run_trial

    seen = []

    class Stop(Exception):
        pass

    def capture(self, *a, **kw):
        seen.append(kw)
        raise Stop

    monkeypatch.setattr(backend_module.MujocoBackend, "__init__", capture)
    t = row_trial("vertex-to-face 4-gon k=2", 0)
    for speed in (None, 0.05):
        with pytest.raises(Stop):
            run_trial(replace(t, grip_speed=speed))
    assert [kw["grip_speed"] for kw in seen] == [None, 0.05]
    # the same trial explained (`mogbench explain --row ... --grip-speed`) closes at the same speed
    from mogbench.validation.explain import explain_trial

    assert row_trial("vertex-to-face 4-gon k=2", 0, grip_speed=0.05) == replace(t, grip_speed=0.05)
    with pytest.raises(Stop):
        explain_trial(row_trial("vertex-to-face 4-gon k=2", 0, grip_speed=0.05), 0.25)
    assert seen[-1]["grip_speed"] == 0.05


def test_off_table_causes_tell_drops_from_pushes():
    from mogbench.validation.trials import off_table_causes

    assert off_table_causes((3, 5, 8), {"lifted": [5, 9]}) == {"from the table": 2, "dropped while carried": 1}
    assert off_table_causes((5,), {"lifted": [5]}) == {"dropped while carried": 1}
    assert off_table_causes((), {"lifted": [5]}) == {}
    # episode files written before the backend recorded ``lifted``
    assert off_table_causes((1, 2), {}) == {"not recorded": 2}
    assert off_table_causes((1,), None) == {"not recorded": 1}


def test_contact_depth_is_the_deepest_overlap_per_pair_class():
    import mujoco

    from mogbench.validation.friction import contact_depth_mm

    xml = """<mujoco><worldbody>
      <geom name="table_top" type="box" size=".1 .1 .01" pos="0 0 -.01"/>
      <body><freejoint/><geom name="a" type="box" size=".01 .01 .01" pos="0 0 .008"/></body>
      <body><freejoint/><geom name="b" type="box" size=".01 .01 .01" pos=".0185 0 .01"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    classes = {0: "table", 1: "object", 2: "object"}
    depth = contact_depth_mm(m, d, classes)
    assert depth["object-table"] == pytest.approx(2.0, abs=1e-3)
    assert depth["object-object"] == pytest.approx(1.5, abs=1e-3)
    assert "pad-object" not in depth


def _sphere_on_incline(incline_deg: float, mu: float, mu_roll: float, radius: float, steps: int = 500):
    import mujoco

    c, s_ = math.cos(math.radians(incline_deg)), math.sin(math.radians(incline_deg))
    # the plane turned about y by the incline; the sphere rests on it (its centre one radius along the normal)
    xml = f"""<mujoco><option cone="elliptic" noslip_iterations="50"/><worldbody>
      <geom name="table_top" type="plane" size="1 1 .01" euler="0 {incline_deg} 0"
            friction="{mu} {mu_roll} {mu_roll}" condim="6"/>
      <body pos="{radius * s_} 0 {radius * c}"><freejoint/>
        <geom name="ball" type="sphere" size="{radius}" mass="0.05" friction="{mu} {mu_roll} {mu_roll}" condim="6"/>
      </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for _ in range(steps):
        mujoco.mj_step(m, d)
    return m, d


def test_cone_usage_splits_a_resting_contact_into_its_sliding_and_rolling_parts():
    """A ball held still on an incline by friction and rolling resistance:
    the contact carries f = m g sin(a) along the slope and, about the
    contact, the moment f r, so sliding uses tan(a) / mu of its cone and
    rolling r tan(a) / mu_roll; the elliptic cone adds them in quadrature."""
    from mogbench.validation.friction import cone_usage, contact_cone_usage

    a, mu, mu_roll, r = 10.0, 1.0, 0.02, 0.01
    m, d = _sphere_on_incline(a, mu, mu_roll, r)
    assert d.ncon == 1 and np.linalg.norm(d.qvel) < 1e-3  # at rest
    u = cone_usage(m, d, 0)
    t = math.tan(math.radians(a))
    assert u.normal_n == pytest.approx(0.05 * 9.81 * math.cos(math.radians(a)), rel=0.02)
    assert u.sliding == pytest.approx(t / mu, rel=0.03)
    assert u.rolling == pytest.approx(r * t / mu_roll, rel=0.03)
    assert u.torsional == pytest.approx(0.0, abs=1e-3)
    assert u.total == pytest.approx(t * math.hypot(1 / mu, r / mu_roll), rel=0.03)
    assert u.sliding_left == pytest.approx(math.sqrt(1 - u.rolling ** 2), rel=1e-6)
    # by pair class, and left out when it carries less than the minimum normal force
    assert contact_cone_usage(m, d, {0: "table", 1: "object"})["object-table"] == u
    assert contact_cone_usage(m, d, {0: "table", 1: "object"}, min_normal_n=1.0) == {}
    # with less rolling resistance than r tan(a) / mu_roll = 1 needs, the ball rolls down: at the cone's limit
    m, d = _sphere_on_incline(a, mu, 0.05 * mu_roll, r, steps=100)
    rolling = cone_usage(m, d, 0)
    assert d.qvel[0] > 0.01 and rolling.total == pytest.approx(1.0, abs=0.02)


def test_slip_speed_is_the_relative_sliding_at_the_contact_point():
    """A box sliding on a frictionless plane slips at its speed; a ball rolling
    without slipping moves at the same speed but does not slip (its contact
    point is at rest: the bodies' velocities at the point, not their centres')."""
    import mujoco

    from mogbench.validation.friction import contact_slip_speed

    def world(body: str, mu: float):
        return mujoco.MjModel.from_xml_string(f"""<mujoco><option cone="elliptic" gravity="0 0 -9.81"/><worldbody>
          <geom name="table_top" type="plane" size="1 1 .01" friction="{mu} 0 0"/>
          <body pos="0 0 .01"><freejoint/>{body}</body></worldbody></mujoco>""")

    m = world('<geom type="box" size=".01 .01 .01" mass=".02" friction="0 0 0"/>', 0.0)
    d = mujoco.MjData(m)
    d.qvel[0] = 0.1
    mujoco.mj_forward(m, d)
    assert d.ncon >= 1 and contact_slip_speed(m, d, 0) == pytest.approx(0.1, rel=1e-6)
    m = world('<geom type="sphere" size=".01" mass=".02" friction="1 0 0"/>', 1.0)
    d = mujoco.MjData(m)
    d.qvel[0], d.qvel[4] = 0.1, 0.1 / 0.01  # v = omega r: rolling
    mujoco.mj_forward(m, d)
    assert d.ncon == 1 and contact_slip_speed(m, d, 0) == pytest.approx(0.0, abs=1e-9)
    d.qvel[4] = 0.0  # the same speed without turning: it skids at 0.1
    mujoco.mj_forward(m, d)
    assert contact_slip_speed(m, d, 0) == pytest.approx(0.1, rel=1e-6)


def test_cone_section_splits_carried_rows_by_whether_a_contact_was_at_the_limit():
    from mogbench.validation.bench import _cone

    def trial(lifted, whole, squeeze, lift):
        def u(total, rolling):
            return {"total": total, "sliding": 0.1, "torsional": 0.0, "rolling": rolling,
                    "sliding_left": math.sqrt(1 - rolling ** 2), "normal_n": 10.0}
        return {"lifted": lifted, "lifted_whole": whole, "creep_mm_s": 2.0 if not whole else 0.1,
                "cone": {"squeeze": {"pad-object": u(*squeeze)}, "lift": {"object-object": u(*lift)} if lift else {}}}

    results = [trial(3, True, (0.5, 0.4), (0.6, 0.5)),      # carried, below the limit, delivered
               {"lifted": 3, "lifted_whole": True,          # only the table's contact at the limit: not the grip's
                "cone": {"squeeze": {"object-table": {"total": 1.0}}, "lift": {}}, "creep_mm_s": None},
               trial(3, False, (0.99, 0.98), (1.0, 0.99)),  # carried at the limit (rolling), dropped
               trial(3, True, (0.99, 0.6), (0.99, 0.6)),    # carried at the limit, delivered
               trial(1, False, (1.0, 0.2), None)]            # not carried whole
    c = _cone(results, [3, 3, 3, 3, 3])
    assert c["squeezed_rows"] == 4 and c["squeeze_at_limit"] == 3 and c["carried_whole_rows"] == 3
    assert c["carried_at_limit"] == {"rows": 2, "delivered_whole": 1, "fraction": 0.5}
    assert c["carried_below_limit"] == {"rows": 1, "delivered_whole": 1, "fraction": 1.0}
    assert c["at_limit_largest_component"] == {"rolling": 2}
    assert c["at_limit_sliding_left_p50"] == pytest.approx(np.median([math.sqrt(1 - 0.99 ** 2), 0.8]), abs=1e-3)
    # creep while carried, over the three rows carried whole: the dropped one crept at 2 mm/s
    cr = c["creep_while_carried"]
    assert cr["rows"] == 3 and cr["max_mm_s"] == 2.0 and cr["p50_mm_s"] == 0.1
    assert cr["creeping"] == {"rows": 1, "delivered_whole": 0, "fraction": 0.0}
    assert cr["not_creeping"] == {"rows": 2, "delivered_whole": 2, "fraction": 1.0}


def test_planner_section_pools_several_runs_and_counts_causes(tmp_path):
    from mogbench.validation.planner import from_runs

    def episode(run, left, lifted):
        doc = {"record": {"attempts": [{
            "index": 0, "plan": {"group": [0]}, "grasp": {"x": 0.0, "y": 0.0, "theta": 0.0},
            "observed": [{"id": 0, "vertices": square(0.02).tolist()}, {"id": 1, "vertices": (square(0.02) + 0.1).tolist()}],
            "outcome": {"in_box": [], "left_table": left, "extra": {"lifted": lifted, "peak_object_speed_closing_m_s": 0.25}}}]}}
        (tmp_path / run / "episodes").mkdir(parents=True)
        (tmp_path / run / "episodes" / "seed_000.json").write_text(json.dumps(doc))
        return tmp_path / run

    a = from_runs([episode("a", [0], [0]), episode("b", [1], [0])])
    assert [x.left_table_by_cause for x in a] == [{"dropped while carried": 1}, {"from the table": 1}]
    assert a[0].min_in_band == pytest.approx(1.0) and a[0].peak_speed_m_s == 0.25  # the backend keeps it in extra


@pytest.mark.parametrize("object_set,mu", [("frictional", 0.5), ("low-friction", 0.3)])
def test_object_table_push_holds_below_and_slides_above_its_threshold(object_set, mu):
    from mogbench.validation.friction import push_square
    from mogbench.validation.trials import Trial, run_trial

    lay = push_square()
    res = {f: run_trial(Trial("push", 0, lay, object_set, 60.0, trial_seed("push", 0, 0), jitter=False,
                              control_noise=False, push_factor=f)) for f in (0.8, 1.25)}
    assert res[0.8]["lifted_whole"] and res[0.8]["failure"] is None, res
    assert res[0.8]["mu_used"] == {"object-table": mu}  # read from data.contact while it held
    assert not res[1.25]["lifted_whole"] and res[1.25]["failure"].startswith("slid"), res


def test_exact_rows_are_drawn_without_offsets_or_control_noise():
    from mogbench.validation.bench import _row_trials

    for argv, drawn in ((["--exact"], False), ([], True)):
        args = _args(argv=[*argv, "--families", "4", "--k", "2", "--arrangements", "face-to-face"])
        _, trials = _row_trials(args, (4,), (2,), ("face-to-face",))
        assert trials and all(t.jitter is drawn and t.control_noise is drawn for t in trials)


def test_the_planner_section_runs_in_the_cell_of_the_materials_file(tmp_path, monkeypatch):
    import mogbench.backends.mujoco.backend as backend_module
    from mogbench.validation.planner import live

    f = tmp_path / "lab.toml"
    f.write_text("[materials.solver]\nnoslip_iterations = 30\n")
    seen = []

    class Stop(Exception):
        pass

    def capture(self, *a, materials_table=None, **kw):
        seen.append((materials_table, kw))
        raise Stop

    monkeypatch.setattr(backend_module.MujocoBackend, "__init__", capture)
    with pytest.raises(Stop):
        live("sog", [0], 1, "frictional", f)
    assert seen[0][0].noslip_iterations == 30
    assert seen[0][1]["grip_force"] == 60.0 and seen[0][1]["grip_speed"] is None
    with pytest.raises(Stop):  # and at the suite's grip setting, not the default one
        live("sog", [0], 1, "frictional", None, grip_force=120.0, grip_speed=0.05)
    assert seen[1][0] is None and seen[1][1]["grip_force"] == 120.0 and seen[1][1]["grip_speed"] == 0.05


def test_the_probe_s_closing_peak_is_the_cell_s_over_each_pick():
    """PickProbe reads the cell's peak closing speed (not a second per-step computation): per pick, the same
    figure the backend reports, and from 0 again at every pick (the planner section resets it per attempt)."""
    from mogbench.backends.base import Uncertainty
    from mogbench.backends.mujoco.backend import MujocoBackend
    from mogbench.grasp import Grasp
    from mogbench.scene.format import Scene, SceneObject
    from mogbench.validation.trials import PickProbe

    def square(oid, cx, cy=0.05, h=0.015):
        return SceneObject(oid, np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]]),
                           0.02, 0.012)

    b = MujocoBackend(uncertainty=Uncertainty(0.0, 0.002, 0.03))
    b.reset(Scene((square(0, 0.035), square(1, 0.065), square(2, 0.16))), np.random.default_rng(3))
    probe = PickProbe(b)
    for grasp in (Grasp(0.05, 0.05, 0.0), Grasp(0.16, 0.05, 0.0)):
        probe.peak = 0.0
        out = b.execute(grasp)
        reported = out.extra["peak_object_speed_closing_m_s"]
        assert reported > 0 and probe.peak == pytest.approx(reported, abs=5e-5)


def test_a_row_s_summary_names_the_trials_that_were_not_lifted_whole():
    from mogbench.validation.bench import _summary

    results = [{"index": i, "lifted_whole": i % 3 == 0, "delivered": 2 if i % 3 == 0 else 1, "left_table": 0,
                "left_table_by_cause": {}, "failure": None if i % 3 == 0 else "dropped object(s) [1] before the box",
                "mu_used": {"pad-object": 1.0}} for i in (4, 0, 2, 3, 1)]  # in the order workers finish
    s = _summary(results)
    assert s["lifted_whole"] == 2 and s["not_lifted_whole"] == [1, 2, 4]
    assert s["failures"] == {"dropped object(s) [1] before the box": 3}
