"""The conditions audit (planning.audit): its per-grasp readings, its
summary on hand-made rows, and a tiny run in the MuJoCo cell that is
deterministic per sample and resumes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mogbench.errors import ConfigError
from mogbench.geometry.jaws import band_area_fractions, to_grasp_frame
from mogbench.planning.audit import arrangement, plan_tasks, readings_at, run_audit, summarise
from mogbench.state import ObjectState, State

SQ = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * 0.01  # 20 mm square


def test_band_area_fraction_by_hand():
    v = SQ[:, None, :]  # (V, 1, 2)
    for y, frac in [(0.0, 1.0), (0.01, 0.5), (0.0205, 0.0), (0.015, 0.25)]:
        # band |w| <= 11 mm about the grasp line y: the square spans [-10, 10] mm
        u, w = to_grasp_frame(v, 0.0, y, 0.0)
        got = band_area_fractions(u, w, 0.022)[0]
        lo, hi = max(-10.0, 1e3 * y - 11), min(10.0, 1e3 * y + 11)
        assert got == pytest.approx(max(0.0, hi - lo) / 20)
    # At 45 deg the square is a diamond of half-diagonal a = 14.14 mm; outside |w| <= 11 mm are
    # two corner triangles of area (a - 11)^2 each, out of 400 mm^2.
    u, w = to_grasp_frame(v, 0.0, 0.0, np.pi / 4)
    a = 10 * np.sqrt(2)
    assert band_area_fractions(u, w, 0.022)[0] == pytest.approx(1 - 2 * (a - 11) ** 2 / 400)


def test_readings_at_two_squares():
    state = State((ObjectState(0, SQ + [-0.0105, 0]), ObjectState(1, SQ + [0.0105, 0])))
    r = readings_at(state, (0, 1), np.array([0.0, 0.0, 0.0]), 0.5)
    assert r["in_s"] == [True, True] and r["h0"] == pytest.approx(0.041)
    for reading in ("parallel-jaw", "paper"):  # squares: d*_f = side in both readings at mu = 0.5
        assert r[reading]["h_star"] == pytest.approx(0.04) and r[reading]["admitted"]
        assert r[reading]["margin"] == pytest.approx(0.001)
    far = readings_at(state, (0, 1), np.array([0.0, 0.05, 0.0]), 0.5)
    assert far["in_s"] == [False, False] and not far["paper"]["admitted"]


def test_arrangement_tells_series_side_by_side_and_corner():
    grasp = np.array([0.0, 0.0, 0.0])  # closing axis along x, pad band |y| <= 11 mm
    series = State((ObjectState(0, SQ + [-0.0105, 0]), ObjectState(1, SQ + [0.0105, 0])))
    assert arrangement(series, (0, 1), grasp, 0.5, "parallel-jaw") == {"u_overlap": 0.0, "short": []}
    # side by side across the band, shifted 5 mm along the axis: in-band extents [-10, 10] and [-5, 15] mm
    side = State((ObjectState(0, SQ + [0.0, -0.008]), ObjectState(1, SQ + [0.005, 0.008])))
    a = arrangement(side, (0, 1), grasp, 0.5, "parallel-jaw")
    assert a["u_overlap"] == pytest.approx(15 / 20) and a["short"] == []
    # a diamond reaching into the band with its corner only: its in-band extent is below its 20 mm width
    diamond = np.array([[0, -1], [1, 0], [0, 1], [-1, 0]], dtype=float) * 0.0141
    corner = State((ObjectState(0, SQ + [-0.0105, 0]), ObjectState(1, diamond + [0.02, 0.02])))
    a = arrangement(corner, (0, 1), grasp, 0.5, "parallel-jaw")
    assert a["short"] == [1] and a["u_overlap"] == 0.0


def _row(sample, group, delivered, adm_pj, adm_paper, band=0.5, margin=0.001, multi_adm=None):
    drawn = {"in_s": [True] * len(group), "h0": 0.04, "band_fraction": [band] * len(group),
             "parallel-jaw": {"admitted": adm_pj, "h_star": 0.04, "margin": margin},
             "paper": {"admitted": adm_paper, "h_star": math.inf if not adm_paper else 0.03, "margin": margin}}
    row = {"sample": sample, "scene_seed": 1000, "group": group, "grasp": [0, 0, 0], "executed": [0, 0, 0],
           "delivered": delivered, "failure": None, "drawn": drawn}
    if len(delivered) >= 2:
        pj, pa = multi_adm
        row["delivered_set"] = {**drawn, "parallel-jaw": {**drawn["parallel-jaw"], "admitted": pj},
                                "paper": {**drawn["paper"], "admitted": pa}}
    return row


def test_summary_counts():
    rows = [
        _row(0, [1, 2], [1, 2], True, True, multi_adm=(True, True)),     # admitted by both, confirmed
        _row(1, [1, 2], [1, 2], False, True, multi_adm=(False, True)),   # parallel-jaw false rejection
        _row(2, [3, 4], [3], True, False),                               # admitted by pj, not confirmed
        _row(3, [3, 4], [], False, False, band=0.1, margin=-0.05),
        {"sample": 4, "scene_seed": 1000, "grasp": None},
    ]
    rep = summarise(rows)
    assert rep["n_samples"] == 5 and rep["n_executed"] == 4 and rep["n_delivered_ge2"] == 2
    pj, pa = rep["readings"]["parallel-jaw"], rep["readings"]["paper"]
    assert pj["false_rejections"] == 1 and pj["false_rejection_list"][0]["sample"] == 1
    assert pj["false_rejection_rate"] == 0.5 and pa["false_rejections"] == 0
    assert pj["drawn_groups_admitted"] == 2 and pj["admitted_confirmed"] == 1 and pj["precision"] == 0.5
    assert pa["drawn_groups_admitted"] == 2 and pa["precision"] == 1.0
    band = {tuple(b["bin"]): b for b in rep["delivered_vs_band_fraction"]}
    assert band[(0.0, 0.25)]["n"] == 1 and band[(0.0, 0.25)]["mean_delivered"] == 0
    assert band[(0.5, 0.75)]["n"] == 3 and band[(0.5, 0.75)]["mean_delivered"] == pytest.approx(5 / 3, abs=1e-3)
    assert rep["delivered_histogram"] == [1, 1, 2, 0, 0]


def test_tasks_and_bad_input(tmp_path):
    tasks = plan_tasks(12, "frictional", 0.5, 1000, "mujoco")
    assert [t.scene_seed for t in tasks] == [1000, 1001, 1002] and tasks[2].samples == (10, 11)
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ConfigError, match="--samples must be a positive integer"):
            run_audit(bad, tmp_path)
    with pytest.raises(ConfigError, match="collides with the test"):
        run_audit(1, tmp_path, first_seed=100)


def test_mujoco_audit_deterministic_and_resumes(tmp_path):
    a = run_audit(3, tmp_path / "a", progress=lambda m: None)
    first = json.loads((tmp_path / "a" / "scenes" / "scene_001000.json").read_text())["samples"]
    b = run_audit(3, tmp_path / "a", progress=lambda m: None)  # resumes: nothing rerun
    assert b["samples_run_now"] == 0 and {k: v for k, v in a.items() if "now" not in k} == \
        {k: v for k, v in b.items() if "now" not in k}
    # the same samples run again from nothing in another directory: the same grasps and outcomes
    c = run_audit(3, tmp_path / "c", progress=lambda m: None, workers=1)
    again = json.loads((tmp_path / "c" / "scenes" / "scene_001000.json").read_text())["samples"]
    assert first == again
    executed = [r for r in first if r["grasp"] is not None]
    assert executed and all(r["executed"] != r["grasp"] for r in executed)  # control noise applied
    assert c["n_samples"] == 3
