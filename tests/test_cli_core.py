"""The core commands through the real entry point, as a user runs them."""

import json
import subprocess
import sys

from mogbench.paths import benchmark_scene_path


def mogbench(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mogbench", *args], capture_output=True, text=True, cwd=cwd)


def test_help_lists_the_commands():
    r = mogbench("--help")
    assert r.returncode == 0
    for cmd in ("scene", "plan", "bench"):
        assert cmd in r.stdout


def test_scene_command_writes_the_same_file_as_the_benchmark(tmp_path):
    out = tmp_path / "s.json"
    r = mogbench("scene", "--seed", "3", "-o", str(out), "--png", str(tmp_path / "s.png"))
    assert r.returncode == 0, r.stderr
    assert out.read_text() == benchmark_scene_path(3).read_text()
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"


def test_plan_command_prints_json():
    r = mogbench("plan", "--scene", str(benchmark_scene_path(1)), "--mu", "0.5", "--json", "--mc", "30")
    assert r.returncode == 0, r.stderr
    plan = json.loads(r.stdout)
    assert set(plan["grasp"]) == {"x", "y", "theta"}
    assert plan["group"] and 0 < plan["gamma"] <= 1 and plan["score"] > 0 and plan["planning_time_s"] > 0


def test_bad_scene_file_gives_a_one_line_error_and_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": "mogbench.scene/1", "objects": [{"id": 3, "vertices": [[0, 0], [1, 0]]}]}))
    r = mogbench("plan", "--scene", str(bad))
    assert r.returncode == 2
    assert "object 3" in r.stderr and "Traceback" not in r.stderr
    r = mogbench("plan", "--scene", str(tmp_path / "nope.json"))
    assert r.returncode == 2 and "cannot read" in r.stderr
