"""The report's figures, drawn with matplotlib's Agg backend (no display)
and saved atomically as PNG:

- ``metrics_plot``: picks per hour and success rate per method, mean with
  its 95% Student-t interval over episodes, beside the paper's Table II;
- ``cleared_plot``: objects cleared (in the box) against robot time, every
  episode as a thin step line and the mean over episodes in bold;
- ``histogram_plot``: Table I's class histograms, ours beside the paper's.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mogbench.io import write_bytes_atomic
from mogbench.report.histograms import PAPER_TABLE_I, Histogram
from mogbench.report.runs import RunData

DPI = 120
PAPER_COLOUR = "#bbbbbb"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    _pyplot().close(fig)
    write_bytes_atomic(path, buf.getvalue())
    return path


def _colours(n: int) -> list:
    cmap = _pyplot().get_cmap("tab10")
    return [cmap(k % 10) for k in range(n)]


def _err(ci: float | None) -> float:
    return 0.0 if ci is None else float(ci)


def metrics_plot(runs: Sequence[RunData], path: Path) -> Path:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(max(7.0, 1.6 * len(runs) + 4), 3.8))
    colours = _colours(len(runs))
    x = np.arange(len(runs))
    w = 0.38
    for ax, metric, title in ((axes[0], "picks_per_hour", "Picks per hour"),
                              (axes[1], "success_rate", "Success rate (%)")):
        ours = [r.summary["metrics"][metric] for r in runs]
        paper = [(r.summary.get("paper") or {}).get(metric) for r in runs]
        ax.bar(x - w / 2, [o["mean"] for o in ours], w, yerr=[_err(o.get("ci95")) for o in ours], capsize=4,
               color=colours, edgecolor="black", linewidth=0.6, label="mogbench (95% CI)")
        has_paper = [k for k, p in enumerate(paper) if p is not None]
        if has_paper:
            ax.bar(x[has_paper] + w / 2, [paper[k]["mean"] for k in has_paper], w,
                   yerr=[_err(paper[k].get("ci95")) for k in has_paper], capsize=4, color=PAPER_COLOUR,
                   edgecolor="black", linewidth=0.6, hatch="//", label="paper (Table II)")
        ax.set_xticks(x, [r.name for r in runs], rotation=20, ha="right")
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
        if metric == "success_rate":
            ax.set_ylim(0, 105)
    axes[0].legend(loc="best", fontsize=8)
    n = ", ".join(f"n={r.summary['n_episodes']}" for r in runs)
    fig.suptitle(f"Decluttering: mean ± 95% CI over episodes ({n})", fontsize=10)
    return _save(fig, path)


def cleared_curve(attempts: Sequence[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Step points (robot time, objects in the box) of one episode, from t = 0."""
    t = [0.0] + [float(a["robot_time_end_s"]) for a in attempts]
    c = [0] + [int(a["cleared_after"]) for a in attempts]
    return np.asarray(t), np.asarray(c, float)


def mean_cleared(curves: Sequence[tuple[np.ndarray, np.ndarray]], grid: np.ndarray) -> np.ndarray:
    """Mean over episodes of cleared(t) on ``grid``; an episode that ended holds its final count."""
    vals = [c[np.searchsorted(t, grid, side="right") - 1] for t, c in curves]
    return np.mean(vals, axis=0) if vals else np.zeros_like(grid)


def cleared_plot(runs: Sequence[RunData], path: Path) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    t_max = max((float(a["robot_time_end_s"]) for r in runs for e in r.episodes for a in e["record"]["attempts"]),
                default=1.0)
    grid = np.linspace(0.0, max(t_max, 1e-6), 400)
    for r, colour in zip(runs, _colours(len(runs))):
        curves = [cleared_curve(e["record"]["attempts"]) for e in r.episodes]
        for t, c in curves:
            ax.step(t / 60, c, where="post", color=colour, alpha=0.25, linewidth=0.8)
        ax.plot(grid / 60, mean_cleared(curves, grid), color=colour, linewidth=2.2,
                label=f"{r.name} (mean of {len(curves)})")
    ax.set_xlabel("robot time (min)")
    ax.set_ylabel("objects cleared (in the box)")
    ax.set_title("Objects cleared over robot time")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def histogram_plot(ours: Sequence[Histogram], path: Path) -> Path:
    """One panel per dataset (MOG-Net, Rand-Net, then any other), ours and the paper's. A second
    dataset of ours for the same method ("MOG-Net (mognet-paper)") shares its method's panel."""
    plt = _pyplot()
    labels = list(PAPER_TABLE_I) + list(dict.fromkeys(h.label for h in ours if h.label not in PAPER_TABLE_I))
    fig, axes = plt.subplots(1, len(labels), figsize=(4.2 * len(labels), 3.6), squeeze=False)
    for ax, label in zip(axes[0], labels):
        mine = [h for h in ours if h.label == label]
        series = [(f"paper ({sum(PAPER_TABLE_I[label])})", PAPER_TABLE_I[label], PAPER_COLOUR)] \
            if label in PAPER_TABLE_I else []
        series += [(f"mogbench{f' ({h.variant})' if h.variant else ''} ({h.total})", h.counts, c)
                   for h, c in zip(mine, _colours(len(mine)))]
        n_cls = max(len(s[1]) for s in series)
        x = np.arange(n_cls)
        w = 0.8 / len(series)
        for k, (name, counts, colour) in enumerate(series):
            frac = 100.0 * np.asarray(counts, float) / max(1, sum(counts))
            ax.bar(x + (k - (len(series) - 1) / 2) * w, np.pad(frac, (0, n_cls - len(frac))), w, color=colour,
                   edgecolor="black", linewidth=0.6, label=name, hatch="//" if name.startswith("paper") else None)
        ax.set_xticks(x, [str(c) for c in x])
        ax.set_xlabel("objects grasped N_g")
        ax.set_ylabel("share of samples (%)")
        ax.set_title(f"{label} dataset" + ("" if mine else " (no dataset of ours found)"), fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Table I: dataset class histograms (samples in the legend)", fontsize=10)
    return _save(fig, path)


def paired_plot(diffs: Sequence, path: Path) -> Path:
    """The paired differences (``harness.paired.PairedDifference``), one panel
    per metric: per-scene differences as dots, the mean as a bar, the paired-t
    interval as a thick line and the bootstrap interval as a thin one."""
    plt = _pyplot()
    metrics = list(dict.fromkeys(d.metric for d in diffs))
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.2 * len(metrics), 3.8), squeeze=False)
    titles = {"picks_per_hour": "Picks per hour", "success_rate": "Success rate (points)",
              "picks_per_hour_cpu": "Picks per hour, planning CPU time"}
    for ax, metric in zip(axes[0], metrics):
        rows = [d for d in diffs if d.metric == metric]
        for k, d in enumerate(rows):
            ax.scatter(np.full(len(d.diffs), k) + np.linspace(-0.15, 0.15, len(d.diffs)), d.diffs, s=9,
                       color="#888888", zorder=2)
            ax.plot([k - 0.3, k + 0.3], [d.mean] * 2, color="k", lw=2, zorder=3)
            ax.plot([k + 0.22] * 2, d.t_ci, color="tab:blue", lw=4, zorder=3, label="paired t 95 %" if k == 0 else None)
            ax.plot([k + 0.3] * 2, d.boot_ci, color="tab:orange", lw=1.5, zorder=3,
                    label="bootstrap 95 %" if k == 0 else None)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xticks(range(len(rows)), [f"{d.a} − {d.b}" for d in rows], rotation=20, ha="right", fontsize=8)
        ax.set_title(f"{titles.get(metric, metric)}: paired difference per scene")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)
