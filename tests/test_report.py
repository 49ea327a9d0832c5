"""``mogbench report`` on results written by the real harness (the MuJoCo
cell on two small scenes, and the toy world of test_harness_doubles as a
second method): the PNGs, the Markdown with Table II and Table I, the plotted
numbers against the summaries, and the dataset histograms' sources."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from test_harness_doubles import BACKEND, METHOD, write_toy_scenes
from test_replay_recorder import small_scene

from mogbench.errors import DatasetError, ResultsError
from mogbench.harness.table import format_estimate
from mogbench.report import plots
from mogbench.report.histograms import PAPER_TABLE_I, read_histogram
from mogbench.report.report import build_report, histogram_table
from mogbench.report.runs import load_runs

REPO = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent


def _mogbench(*args: object, check: bool = True) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), str(TESTS), os.environ.get("PYTHONPATH", "")]),
               MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    p = subprocess.run([sys.executable, "-m", "mogbench", *map(str, args)], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=300)
    if check:
        assert p.returncode == 0, f"exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p


def _write_model_dir(d: Path, policy: str, counts: list[int]) -> Path:
    d.mkdir(parents=True)
    (d / "model.json").write_text(json.dumps({"schema": "mogbench.mognet/1", "training": {
        "dataset": {"policy": policy, "histogram": counts, "n_samples": sum(counts)}}}))
    return d


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    scenes = [small_scene(d / "a.json", 3), small_scene(d / "b.json", 4)]
    args = ["run", "--method", "sog", "--max-attempts", 2, "-q", "--out", d / "sog"]
    for s in scenes:
        args += ["--scene", s]
    _mogbench(*args)
    toy = ["run", "--method", METHOD, "--backend", BACKEND, "-q", "--out", d / "toy"]
    for s in write_toy_scenes(d, n_scenes=3, n_objects=5):
        toy += ["--scene", s]
    _mogbench(*toy)
    data = d / "data" / "mine"
    data.mkdir(parents=True)
    (data / "histogram.json").write_text(json.dumps({"policy": "filtered", "classes": [0, 1, 2, 3, 4],
                                                     "counts": [10, 20, 30, 5, 1]}))
    models = d / "models"
    _write_model_dir(models / "randnet", "random", [7, 6, 5, 4, 3])
    return d


def test_report_command_writes_pngs_and_markdown(runs):
    out = runs / "rep"
    p = _mogbench("report", runs / "sog", runs / "toy", "-o", out, "--data", runs / "data" / "mine",
                  "--models-dir", runs / "models")
    for name in ("metrics.png", "cleared.png", "histograms.png", "report.md"):
        assert (out / name).is_file() and str(out / name) in p.stdout
    for name in ("metrics.png", "cleared.png", "histograms.png"):
        img = matplotlib.image.imread(out / name)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400
        assert np.std(img[..., :3]) > 0.05  # something was drawn
    md = (out / "report.md").read_text()
    for name in ("metrics.png", "cleared.png", "histograms.png"):
        assert f"]({name})" in md
    sog = json.loads((runs / "sog" / "summary.json").read_text())
    for m in ("success_rate", "picks_per_hour", "cleared_pct"):
        assert format_estimate(m, sog["metrics"][m]) in md
        assert format_estimate(m, sog["paper"][m]) in md
    assert "Frictional SOG (paper)" in md and "| Toy " in md
    assert "| Rand-Net (paper) | 543 | 665 | 250 | 74 | 13 | 1545 |" in md
    assert "| MOG-Net (paper) | 278 | 322 | 474 | 341 | 130 | 1545 |" in md
    assert "| MOG-Net (mogbench) | 10 | 20 | 30 | 5 | 1 | 66 |" in md
    assert "| Rand-Net (mogbench) | 7 | 6 | 5 | 4 | 3 | 25 |" in md


def test_bad_run_dir_exits_2(tmp_path):
    p = _mogbench("report", tmp_path / "missing", "-o", tmp_path / "rep", check=False)
    assert p.returncode == 2 and "no such results directory" in p.stderr
    (tmp_path / "empty").mkdir()
    p = _mogbench("report", tmp_path / "empty", "-o", tmp_path / "rep", check=False)
    assert p.returncode == 2 and "summary.json" in p.stderr


def test_metrics_plot_draws_the_summaries(runs, monkeypatch, tmp_path):
    figs = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figs.append(fig) or path)
    rs = load_runs([runs / "sog", runs / "toy"])
    plots.metrics_plot(rs, tmp_path / "m.png")
    (fig,) = figs
    for ax, metric in zip(fig.axes, ("picks_per_hour", "success_rate")):
        heights = [b.get_height() for b in ax.patches]
        ours = [r.summary["metrics"][metric]["mean"] for r in rs]
        paper = [r.summary["paper"][metric]["mean"] for r in rs]
        assert heights == pytest.approx(ours + paper)


def test_cleared_curves_from_the_records(runs, monkeypatch, tmp_path):
    rs = load_runs([runs / "sog"])
    for e in rs[0].episodes:
        t, c = plots.cleared_curve(e["record"]["attempts"])
        assert t[0] == 0 and c[0] == 0 and np.all(np.diff(t) > 0)
        assert c[-1] == len(e["record"]["in_box"])
    figs = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figs.append(fig) or path)
    plots.cleared_plot(rs, tmp_path / "c.png")
    lines = figs[0].axes[0].get_lines()
    assert len(lines) == len(rs[0].episodes) + 1  # one step line per episode, and the mean


def test_mean_cleared_holds_finished_episodes():
    a = (np.array([0.0, 10.0, 20.0]), np.array([0.0, 1.0, 3.0]))
    b = (np.array([0.0, 5.0]), np.array([0.0, 2.0]))
    grid = np.array([0.0, 4.9, 5.0, 10.0, 15.0, 30.0])
    assert plots.mean_cleared([a, b], grid).tolist() == [0.0, 0.0, 1.0, 1.5, 1.5, 2.5]


def test_histogram_sources(tmp_path):
    m = _write_model_dir(tmp_path / "mognet", "filtered", [1, 2, 3, 4, 5])
    h = read_histogram(m)
    assert h.label == "MOG-Net" and h.counts == (1, 2, 3, 4, 5) and h.total == 15
    ds = tmp_path / "ds"
    ds.mkdir()
    (ds / "dataset.json").write_text(json.dumps({"policy": "random", "histogram": {"counts": [3, 2, 1, 0, 0]}}))
    assert read_histogram(ds).label == "Rand-Net" and read_histogram(ds).counts == (3, 2, 1, 0, 0)
    with pytest.raises(DatasetError, match="neither a model directory"):
        read_histogram(tmp_path)
    (ds / "dataset.json").write_text(json.dumps({"policy": "random", "histogram": [1, -2]}))
    with pytest.raises(DatasetError, match="sample counts"):
        read_histogram(ds)
    table = histogram_table([h])
    assert "| MOG-Net (mogbench) | 1 | 2 | 3 | 4 | 5 | 15 |" in table
    assert sum(PAPER_TABLE_I["MOG-Net"]) == sum(PAPER_TABLE_I["Rand-Net"]) == 1545  # the paper's 1545 samples


def test_same_method_twice_is_told_apart(runs, tmp_path):
    rep = build_report([runs / "sog", runs / "sog"], tmp_path / "rep", models_dir=tmp_path / "none")
    assert [r.name for r in rep.runs] == ["Frictional SOG [sog]", "Frictional SOG [sog]"]
    assert not rep.histograms
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "Frictional SOG (sog)" in md and "No dataset of ours was found" in md
    with pytest.raises(ResultsError):
        load_runs([tmp_path / "rep"])


def test_shipped_histograms_one_row_per_dataset(tmp_path):
    from mogbench.report.histograms import shipped_histograms

    _write_model_dir(tmp_path / "mognet", "filtered", [1, 2, 3, 4, 5])
    _write_model_dir(tmp_path / "mognet-paper", "filtered", [2, 2, 3, 4, 4])
    _write_model_dir(tmp_path / "mognet-plus", "filtered", [1, 2, 3, 4, 5])  # trained on mognet's data
    _write_model_dir(tmp_path / "randnet", "random", [5, 4, 3, 2, 1])
    rows = [(h.name, h.counts) for h in shipped_histograms(tmp_path)]
    assert rows == [("MOG-Net", (1, 2, 3, 4, 5)), ("MOG-Net (mognet-paper)", (2, 2, 3, 4, 4)),
                    ("Rand-Net", (5, 4, 3, 2, 1))]


def test_a_second_dataset_of_a_method_shares_its_panel(tmp_path, monkeypatch):
    from mogbench.report.histograms import Histogram

    figs = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figs.append(fig) or path)
    plots.histogram_plot([Histogram("MOG-Net", (1, 2, 3, 4, 5), "a"), Histogram("MOG-Net", (2, 2, 3, 4, 4), "b", variant="mognet-paper"),
                          Histogram("Rand-Net", (5, 4, 3, 2, 1), "c")], tmp_path / "h.png")
    axes = figs[0].axes
    assert [a.get_title() for a in axes] == ["Rand-Net dataset", "MOG-Net dataset"]
    legend = [t.get_text() for t in axes[1].get_legend().get_texts()]
    assert legend == ["paper (1545)", "mogbench (15)", "mogbench (mognet-paper) (15)"]
