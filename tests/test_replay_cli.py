"""``mogbench replay``: bad files exit 2 with a message naming them; with a
display the viewer is spawned on the file; the summary reads Rerun's chunks."""

from __future__ import annotations

import sys

import pytest
import rerun as rr

from mogbench.cli.main import main
from mogbench.errors import ResultsError
from mogbench.replay import viewer
from mogbench.replay.inspect import read_replay, scalar_series


@pytest.fixture
def small_rrd(tmp_path):
    path = tmp_path / "ep.rrd"
    rec = rr.RecordingStream("mogbench", recording_id="t/ep")
    rec.save(str(path))
    rec.log("world/thing", rr.Boxes3D(half_sizes=[[0.1, 0.1, 0.1]]), static=True)
    for k, t in enumerate([0.0, 1.5, 4.25]):
        rec.set_time("robot_time", duration=t)
        rec.set_time("attempt", sequence=k)
        rec.log("metrics/cleared", rr.Scalars(float(2 * k)))
    rec.flush()
    rec.disconnect()
    return path


def test_read_replay_summary(small_rrd):
    s = read_replay(small_rrd)
    assert s.recording_id == "t/ep" and s.application_id == "mogbench"
    assert {"/world/thing", "/metrics/cleared"} <= s.entities
    assert s.time_ranges["robot_time"] == (0.0, 4.25) and s.time_ranges["attempt"] == (0.0, 2.0)
    t, v = scalar_series(small_rrd, "metrics/cleared")
    assert t.tolist() == [0.0, 1.5, 4.25] and v.tolist() == [0.0, 2.0, 4.0]


def test_missing_and_broken_files_exit_2(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "nope.rrd")]) == 2
    assert "nope.rrd: no such replay file" in capsys.readouterr().err
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not a recording at all" * 10)
    assert main(["replay", str(bad)]) == 2
    assert "bad.rrd: not a readable Rerun recording" in capsys.readouterr().err
    with pytest.raises(ResultsError):
        read_replay(tmp_path)  # a directory is not a replay


def test_without_display_it_says_how_to_view(small_rrd, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setattr(viewer, "spawn_viewer", lambda p: pytest.fail("no viewer without a display"))
    assert main(["replay", str(small_rrd)]) == 0
    out = capsys.readouterr().out
    assert f"rerun {small_rrd}" in out and f"rerun --serve-web {small_rrd}" in out


def test_with_display_it_spawns_the_viewer_on_the_file(small_rrd, monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", ":0")
    spawned = []

    class FakeProc:
        pid = 4242

    monkeypatch.setattr(viewer, "spawn_viewer", lambda p: spawned.append(p) or FakeProc())
    assert main(["replay", str(small_rrd)]) == 0
    assert spawned == [small_rrd]
    assert "pid 4242" in capsys.readouterr().out
    assert viewer.viewer_command(small_rrd) == [sys.executable, "-m", "rerun", str(small_rrd)]


def test_info_never_opens_a_viewer(small_rrd, monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(viewer, "spawn_viewer", lambda p: pytest.fail("--info must not open a viewer"))
    assert main(["replay", "--info", str(small_rrd)]) == 0
    assert "timeline robot_time: 0 .. 4.25" in capsys.readouterr().out


def test_has_display(monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    assert viewer.has_display({"DISPLAY": ":1"}) and viewer.has_display({"WAYLAND_DISPLAY": "wayland-0"})
    assert not viewer.has_display({})
