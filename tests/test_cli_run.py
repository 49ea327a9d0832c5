"""``mogbench run`` and ``mogbench table`` end to end, as a user runs them:
results files, resume, a killed run, bad input. The world here is the toy
world of test_harness_doubles (see test_cli_run_mujoco.py for the real one)."""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_harness_doubles import BACKEND, METHOD, write_toy_scenes

from mogbench.harness.metrics import METRICS

REPO = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(TESTS), env.get("PYTHONPATH", "")])
    env.update(extra)
    return env


def mogbench(*args, env=None, check=True):
    p = subprocess.run([sys.executable, "-m", "mogbench", *map(str, args)], cwd=REPO, env=env or _env(),
                       capture_output=True, text=True, timeout=300)
    if check and p.returncode != 0:
        raise AssertionError(f"exit {p.returncode}\n{p.stdout}\n{p.stderr}")
    return p


@pytest.fixture
def scenes(tmp_path):
    return write_toy_scenes(tmp_path, n_scenes=3, n_objects=6)


def _toy_run(out, scenes, *extra):
    args = ["run", "--method", METHOD, "--backend", BACKEND, "--out", out]
    for s in scenes:
        args += ["--scene", s]
    return mogbench(*args, *extra)


def test_run_writes_wellformed_results(tmp_path, scenes):
    out = tmp_path / "run"
    p = _toy_run(out, scenes)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "toy" and len(summary["episodes"]) == 3
    assert set(summary["metrics"]) == set(METRICS)
    for m in METRICS:
        assert set(summary["metrics"][m]) >= {"mean", "ci95"}
    mt = summary["metrics"]
    assert 0 <= mt["success_rate"]["mean"] <= 100 and mt["picks_per_hour"]["mean"] > 0
    for e in summary["episodes"]:
        doc = json.loads((out / e["file"]).read_text())
        assert doc["schema"] == "mogbench.episode/1"
        n_in_box = len(doc["record"]["in_box"])
        assert doc["metrics"]["pick_attempts"] >= n_in_box / 4
        assert doc["metrics"]["cleared_pct"] == pytest.approx(100 * n_in_box / 6, abs=1e-4)
    assert (out / "episodes.csv").read_text().count("\n") == 4
    assert "Toy (paper)" in (out / "table.md").read_text()
    # progress without a terminal: a line per episode; per attempt in the log file; the table on stdout
    assert "[3/3]" in p.stderr and "attempt 1:" not in p.stderr and p.stderr.count("mogbench run: 1 method") == 1
    log = (out / "run.log").read_text()
    assert "/toy_0 attempt 1:" in log and "[3/3]" in log
    assert "Success rate (%)" in p.stdout and "51.5 ± 2.2" in p.stdout
    table = mogbench("table", out, out)
    assert table.stdout.count("Toy (") == 3  # the run twice and the paper's row once


def test_resume_skips_finished_episodes(tmp_path, scenes):
    out = tmp_path / "run"
    _toy_run(out, scenes[:2])
    first = {p.name: p.stat().st_mtime_ns for p in (out / "episodes").iterdir()}
    p = _toy_run(out, scenes)
    assert "(2 already finished)" in p.stderr and "[3/3]" in p.stderr and "[1/3]" not in p.stderr
    after = {p.name: p.stat().st_mtime_ns for p in (out / "episodes").iterdir()}
    assert all(after[k] == v for k, v in first.items()) and len(after) == 3
    assert len(json.loads((out / "summary.json").read_text())["episodes"]) == 3


def test_resume_refuses_different_options_or_incompatible_version(tmp_path, scenes):
    out = tmp_path / "run"
    _toy_run(out, scenes[:1])
    args = ["run", "--method", METHOD, "--backend", BACKEND, "--out", out, "--scene", scenes[0], "--sigma-x", "0.005"]
    p = mogbench(*args, check=False)
    assert p.returncode == 2 and "different options" in p.stderr and "sigma_x" in p.stderr
    manifest = json.loads((out / "run.json").read_text())
    manifest["schema"] = "mogbench.results/0"
    (out / "run.json").write_text(json.dumps(manifest))
    p = mogbench(*args[:-2], check=False)
    assert p.returncode == 2 and "incompatible" in p.stderr
    p = mogbench("table", tmp_path / "nowhere", check=False)
    assert p.returncode == 2 and "no such results directory" in p.stderr


def test_killed_run_leaves_only_whole_files_and_resumes(tmp_path):
    scenes = write_toy_scenes(tmp_path, n_scenes=4, n_objects=6)
    out = tmp_path / "run"
    args = [sys.executable, "-m", "mogbench", "run", "--method", METHOD, "--backend", BACKEND, "--out", str(out)]
    for s in scenes:
        args += ["--scene", str(s)]
    proc = subprocess.Popen(args, cwd=REPO, env=_env(TOY_DELAY_S="0.05"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list((out / "episodes").glob("*.json")):
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = list((out / "episodes").glob("*.json"))
    assert 1 <= len(done) < 4, "the kill should land mid-run"
    for f in done:
        json.loads(f.read_text())  # whole, valid
    assert not (out / "summary.json").exists()
    p = mogbench(*args[3:])
    assert f"({len(done)} already finished)" in p.stderr
    assert not list(out.rglob(".*.tmp"))
    assert len(json.loads((out / "summary.json").read_text())["episodes"]) == 4


@pytest.mark.parametrize("args, message", [
    (["--method", "nope", "--seeds", "2"], "unknown method 'nope'"),
    (["--method", "sog", "--seeds", "1,x"], "invalid seed list"),
    (["--method", "sog", "--seeds", "0"], "invalid seed list"),
    (["--method", "sog", "--scene", "/nonexistent/scene.json"], "cannot read scene file"),
    (["--config", "/nonexistent/exp.toml"], "cannot read experiment file"),
    (["--method", "sog", "--seeds", "2", "--workers", "0"], "workers must be a positive integer"),
])
def test_bad_input_gives_a_clear_message(tmp_path, args, message):
    p = mogbench("run", "--out", tmp_path / "run", "--backend", BACKEND, *args, check=False)
    assert p.returncode == 2, p.stderr
    assert message in p.stderr and "Traceback" not in p.stderr


def test_invalid_scene_and_config_files(tmp_path):
    bad_scene = tmp_path / "bad.json"
    bad_scene.write_text('{"schema": "mogbench.scene/1", "objects": [{"id": 0, "vertices": [[0, 0], [1, 1]]}]}')
    p = mogbench("run", "--method", METHOD, "--backend", BACKEND, "--scene", bad_scene, "--out", tmp_path / "r",
                 check=False)
    assert p.returncode == 2 and "bad.json" in p.stderr
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("methods = [\n")
    p = mogbench("run", "--config", bad_toml, check=False)
    assert p.returncode == 2 and "not valid TOML" in p.stderr
    bad_toml.write_text('methods = ["sog"]\nsedes = 3\n')
    p = mogbench("run", "--config", bad_toml, check=False)
    assert p.returncode == 2 and "unknown key(s) sedes" in p.stderr


def test_config_file_with_cli_override(tmp_path, scenes):
    cfg = tmp_path / "exp.toml"
    cfg.write_text(f'methods = ["{METHOD}"]\nbackend = "{BACKEND}"\nscenes = {json.dumps([s.name for s in scenes])}\n'
                   f'max_attempts = 2\n[uncertainty]\nsigma_x = 0.0\n')
    out = tmp_path / "run"
    mogbench("run", "--config", cfg, "--out", out, "--max-attempts", "3")
    run = json.loads((out / "run.json").read_text())
    assert run["options"]["limits"]["max_attempts"] == 3  # the command line wins
    assert run["options"]["uncertainty"]["sigma_x"] == 0.0  # the file's value
    assert len(json.loads((out / "summary.json").read_text())["episodes"]) == 3


def test_table_labels_tell_apart_two_runs_of_one_method_in_directories_of_the_same_name(tmp_path, scenes):
    a, b = tmp_path / "a" / "run", tmp_path / "b" / "run"
    _toy_run(a, scenes)
    _toy_run(b, scenes, "--sigma-x", "0.005")
    # without a label both runs are "toy@run": which is the reference is ambiguous, and refused
    p = mogbench("table", a, b, "--paired", "--reference", "toy@run", check=False)
    assert p.returncode == 2 and "--label" in p.stderr
    t = mogbench("table", a, b, "--label", f"noisy={b}", "--paired", "--no-paper", "--reference", "toy@run").stdout
    assert "Toy (run)" in t and "Toy (noisy)" in t
    assert "| Toy [run] − Toy | PPH | 3 |" in t and "episodes of noisy are" in t
    doc = json.loads(mogbench("table", a, b, "--label", f"noisy={b}", "--format", "json").stdout)
    assert [(r["name"], r["run"]) for r in doc] == [("run", str(a)), ("noisy", str(b))]
    for label, message in ((f"noisy{b}", "expected NAME=RUN_DIR"), (f"a@b={b}", "may not contain '@'"),
                           (f"x={tmp_path / 'c'}", "is not one of the results directories given"),
                           (f"x={tmp_path}", "holds 2 of the runs given"), (f"run={b}", "already named 'run'")):
        p = mogbench("table", a, b, "--label", label, check=False)
        assert p.returncode == 2 and message in p.stderr, (label, p.stderr)
    p = mogbench("table", a, b, "--label", f"x={b}", "--label", f"y={b}", check=False)
    assert p.returncode == 2 and "already labelled 'x'" in p.stderr
    p = mogbench("table", a, b, "--label", f"x={a}", "--label", f"x={b}", check=False)
    assert p.returncode == 2 and "already named 'x'" in p.stderr


def test_table_power_gives_the_scenes_each_comparison_needs(tmp_path, scenes):
    from mogbench.harness.power import detectable_difference, scenes_needed

    a, b = tmp_path / "a" / "run", tmp_path / "b" / "run"
    _toy_run(a, scenes)
    _toy_run(b, scenes, "--sigma-x", "0.005")
    pph = [{e["scene"]: e["picks_per_hour"] for e in json.loads((d / "summary.json").read_text())["episodes"]}
           for d in (a, b)]
    diffs = [pph[1][s] - pph[0][s] for s in pph[0]]
    sd = statistics.stdev(diffs)
    assert sd > 0  # the noisy run differs scene by scene, so the spread is measured, not the zero case
    args = ("table", a, b, "--label", f"noisy={b}", "--paired", "--no-paper", "--reference", "toy@noisy")
    t = mogbench(*args, "--power", "15").stdout
    assert "Scenes for 80% power (PPH" in t
    assert (f"| Toy [noisy] − Toy | 3 | {sd:.1f} | {detectable_difference(sd, 3):.1f} | {scenes_needed(15.0, sd)} |"
            in t), t
    doc = json.loads(mogbench(*args, "--power", "15", "--format", "json").stdout)
    (row,) = doc["power"]
    assert row["scenes_needed"] == scenes_needed(15.0, sd) and row["n"] == 3 and row["effect"] == 15.0
    p = mogbench("table", a, b, "--label", f"noisy={b}", "--power", "15", check=False)
    assert p.returncode == 2 and "--power needs --paired" in p.stderr
    p = mogbench(*args, "--power", "0", check=False)
    assert p.returncode == 2 and "must be a number > 0" in p.stderr
