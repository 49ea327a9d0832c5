import json

import pytest

from mogbench.errors import ResultsError
from mogbench.harness.regression import compare, format_checks, load_baseline, method_figures, save_baseline


def doc(success, cleared, in_box, robot_s, pph):
    return {
        "record": {"robot_time_s": robot_s, "in_box": list(range(in_box))},
        "metrics": {"success_rate": success, "cleared_pct": cleared, "picks_per_hour": pph},
    }


def test_figures_average_episodes_and_use_robot_time_only():
    f = method_figures([doc(50, 10, 6, 360, 55), doc(100, 20, 12, 360, 110)])
    assert f["success_rate"] == 75 and f["cleared_pct"] == 15
    assert f["robot_pph"] == pytest.approx((60 + 120) / 2)  # 6 and 12 objects in 0.1 h
    assert f["picks_per_hour"] == pytest.approx(82.5)


def test_only_drops_beyond_tolerance_fail():
    base = {"m": {"success_rate": 80.0, "cleared_pct": 50.0, "robot_pph": 300.0}}
    same = compare(base, base)
    assert all(c.ok and not c.changed for c in same)
    worse = compare(base, {"m": {"success_rate": 74.0, "cleared_pct": 46.0, "robot_pph": 285.0}})
    assert {c.metric: c.ok for c in worse} == {"success_rate": False, "cleared_pct": True, "robot_pph": True}
    pph_drop = compare(base, {"m": {"success_rate": 80.0, "cleared_pct": 50.0, "robot_pph": 270.0 - 10}})
    assert not [c for c in pph_drop if c.metric == "robot_pph"][0].ok  # 13 % below
    better = compare(base, {"m": {"success_rate": 99.0, "cleared_pct": 60.0, "robot_pph": 400.0}})
    assert all(c.ok for c in better) and "improved" in format_checks(better)


def test_missing_method_in_run_is_an_error():
    with pytest.raises(ResultsError, match="'m'"):
        compare({"m": {"success_rate": 1, "cleared_pct": 1, "robot_pph": 1}}, {})


def test_baseline_round_trip_and_bad_files(tmp_path):
    p = tmp_path / "b.json"
    save_baseline(p, {"sog": {"success_rate": 1.0, "cleared_pct": 2.0, "robot_pph": 3.0, "picks_per_hour": 2.9}}, "ci.toml")
    assert load_baseline(p)["methods"]["sog"]["robot_pph"] == 3.0
    with pytest.raises(ResultsError, match="regress --update"):
        load_baseline(tmp_path / "none.json")
    p.write_text(json.dumps({"schema": "other"}))
    with pytest.raises(ResultsError, match="not a"):
        load_baseline(p)
    p.write_text(json.dumps({"schema": "mogbench.ci-baseline/1", "methods": {"sog": {"success_rate": 1}}}))
    with pytest.raises(ResultsError, match="lacks"):
        load_baseline(p)


def test_a_baseline_of_another_cell_is_refused(tmp_path):
    from mogbench.backends.mujoco import materials
    from mogbench.harness.regression import check_same_cell

    p = tmp_path / "b.json"
    figs = {"sog": {"success_rate": 1.0, "cleared_pct": 2.0, "robot_pph": 3.0, "picks_per_hour": 2.9}}
    save_baseline(p, figs, "ci.toml", materials.cell_digest())
    check_same_cell(load_baseline(p), materials.cell_digest(), p)  # same cell: compared
    soft = tmp_path / "soft.toml"
    soft.write_text("[materials.solver]\nnoslip_iterations = 10\n")
    with pytest.raises(ResultsError, match="another simulated cell.*regress --update"):
        check_same_cell(load_baseline(p), materials.cell_digest(materials.load_materials(soft)), p)
    save_baseline(p, figs, "ci.toml")  # a baseline that does not say its cell is not taken for this one
    with pytest.raises(ResultsError, match="another simulated cell"):
        check_same_cell(load_baseline(p), materials.cell_digest(), p)


def test_the_report_says_when_the_engine_or_the_kernels_differ_from_the_baselines(tmp_path):
    from mogbench.harness.regression import provenance, provenance_notes

    p = tmp_path / "b.json"
    figs = {"sog": {"success_rate": 1.0, "cleared_pct": 2.0, "robot_pph": 3.0, "picks_per_hour": 2.9}}
    here = provenance()
    save_baseline(p, figs, "ci.toml", made_with=here)
    assert load_baseline(p)["engine"].startswith("mujoco ")
    assert load_baseline(p)["numerics"] == here["numerics"]
    assert provenance_notes(load_baseline(p), here) == []
    notes = provenance_notes(load_baseline(p), {**here, "engine": "mujoco 9.9.9"})
    assert len(notes) == 1 and here["engine"] in notes[0] and "mujoco 9.9.9" in notes[0]
    other = {**here, "numerics": "x86_64 blas SkylakeX numpy X86_V4"}
    notes = provenance_notes(load_baseline(p), other)
    assert len(notes) == 1 and "SkylakeX" in notes[0] and here["numerics"] in notes[0]
    save_baseline(p, figs, "ci.toml")  # an older baseline, without the fields
    notes = provenance_notes(load_baseline(p), here)
    assert len(notes) == 2 and all("unrecorded" in n for n in notes)


def test_record_digest_ignores_the_wall_clock_and_sees_any_other_bit():
    from mogbench.harness.records import record_digest

    rec = {"attempts": [{"index": 0, "planning_time_s": 0.012, "outcome": {"n_in_box": 2, "motion_s": 9.071}}],
           "termination": "cleared", "robot_time_s": 9.071}
    again = {**rec, "attempts": [{**rec["attempts"][0], "planning_time_s": 0.5}]}
    assert record_digest(rec) == record_digest(again)  # only planning time differs
    moved = {**rec, "robot_time_s": 9.071 + 1e-12}  # one ulp-scale difference in robot time
    assert record_digest(rec) != record_digest(moved)


def test_the_report_counts_episodes_identical_to_the_baselines(tmp_path):
    from mogbench.harness.regression import replay_report

    p = tmp_path / "b.json"
    figs = {"sog": {"success_rate": 1.0, "cleared_pct": 2.0, "robot_pph": 3.0, "picks_per_hour": 2.9}}
    eps = {"sog": {"seed_000": "sha256:aa", "seed_001": "sha256:bb"}}
    save_baseline(p, figs, "ci.toml", episodes=eps)
    base = load_baseline(p)
    assert replay_report(base, eps, same_provenance=True).endswith("2 of 2")
    changed = {"sog": {"seed_000": "sha256:aa", "seed_001": "sha256:cc"}}
    line = replay_report(base, changed, same_provenance=True)
    assert "1 of 2" in line and "behaviour changed" in line
    assert "behaviour" not in replay_report(base, changed, same_provenance=False)  # another engine: no verdict
    save_baseline(p, figs, "ci.toml")
    assert "no episode digests" in replay_report(load_baseline(p), eps, same_provenance=True)


def test_samples_under_other_kernels_lower_the_limits_to_below_all_of_them(tmp_path):
    from mogbench.harness.regression import compare

    base = {"sog": {"success_rate": 90.0, "cleared_pct": 20.0, "robot_pph": 400.0, "picks_per_hour": 390.0}}
    sample = {"sog": {"success_rate": 80.0, "cleared_pct": 22.0, "robot_pph": 300.0, "picks_per_hour": 290.0}}
    current = {"sog": {"success_rate": 76.0, "cleared_pct": 16.0, "robot_pph": 280.0, "picks_per_hour": 270.0}}
    plain = {c.metric: c for c in compare(base, current)}
    assert not plain["success_rate"].ok and not plain["robot_pph"].ok  # against the baseline alone: regressed
    checks = {c.metric: c for c in compare(base, current, {"other kernels": sample})}
    assert checks["success_rate"].limit == 75.0 and checks["success_rate"].ok  # 5 points below the sample's 80
    assert checks["robot_pph"].limit == 300.0 * 0.93 and checks["robot_pph"].ok
    assert checks["cleared_pct"].limit == 15.0 and checks["cleared_pct"].ok  # the baseline's 20 is the lower
    assert checks["success_rate"].baseline == 90.0  # the report still shows the baseline's own figure
    worse = {"sog": {**current["sog"], "robot_pph": 270.0}}
    assert not {c.metric: c for c in compare(base, worse, {"other kernels": sample})}["robot_pph"].ok

    p = tmp_path / "b.json"
    save_baseline(p, base, "ci.toml", samples={"other kernels": sample})
    assert load_baseline(p)["samples"] == {"other kernels": sample}
    save_baseline(p, base, "ci.toml", samples={"other kernels": {"sog": {"success_rate": 1.0}}})
    with pytest.raises(ResultsError, match="samples.other kernels: method 'sog' lacks"):
        load_baseline(p)
