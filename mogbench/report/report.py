"""``build_report``: the figures and a Markdown page comparing runs.

REPORT_DIR/
    report.md          Table II (ours beside the paper's), the figures, Table I, where every number came from
    metrics.png        picks per hour and success rate, 95% CI
    cleared.png        objects cleared over robot time
    histograms.png     Table I's dataset class histograms (the paper's, and ours when found)
    paired.png         MOG-Net minus each method per scene, paired-t and bootstrap 95% CIs
                       (when MOG-Net and another method ran on common scenes)

Every number comes from the harness's summaries and episode records
(``harness.results``, ``harness.metrics``), none is recomputed here except
the cleared-over-time curves, which are read straight off the records.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from mogbench.harness.table import table_markdown
from mogbench.io import write_text_atomic
from mogbench.report import plots
from mogbench.report.histograms import PAPER_TABLE_I, Histogram, read_histogram, shipped_histograms
from mogbench.report.runs import RunData, load_runs

REPORT_MD = "report.md"
METRICS_PNG = "metrics.png"
CLEARED_PNG = "cleared.png"
HISTOGRAMS_PNG = "histograms.png"
PAIRED_PNG = "paired.png"


@dataclass(frozen=True)
class Report:
    directory: Path
    files: tuple[Path, ...]
    runs: tuple[RunData, ...]
    histograms: tuple[Histogram, ...]


def histogram_table(ours: Sequence[Histogram]) -> str:
    n_cls = max([len(h.counts) for h in ours] + [len(v) for v in PAPER_TABLE_I.values()])
    header = "| Dataset | " + " | ".join(f"N_g = {c}" for c in range(n_cls)) + " | total |"
    rows = [header, "|---" * (n_cls + 2) + "|"]
    entries = [(f"{k} (paper)", v) for k, v in PAPER_TABLE_I.items()] + [(f"{h.name} (mogbench)", h.counts)
                                                                         for h in ours]
    for name, counts in entries:
        cells = [str(counts[c]) if c < len(counts) else "-" for c in range(n_cls)]
        rows.append(f"| {name} | " + " | ".join(cells) + f" | {sum(counts)} |")
    return "\n".join(rows)


def _runs_table(runs: Sequence[RunData]) -> str:
    rows = ["| Run | Method | Episodes | Object set | Perception | Backend | Directory |", "|---|---|---|---|---|---|---|"]
    for r in runs:
        o = r.summary.get("options") or {}
        rows.append(f"| {r.name} | `{r.summary['method']}` | {r.summary['n_episodes']} | "
                    f"{r.summary.get('object_set', '?')} | {o.get('perception', '?')} | {o.get('backend', '?')} | "
                    f"`{r.path}` |")
    return "\n".join(rows)


def _terminations(runs: Sequence[RunData]) -> str:
    rows = ["| Run | Episodes ended by |", "|---|---|"]
    for r in runs:
        counts: dict[str, int] = {}
        for e in r.summary["episodes"]:
            counts[e["termination"]] = counts.get(e["termination"], 0) + 1
        rows.append(f"| {r.name} | " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) + " |")
    return "\n".join(rows)


def _run_names(runs: Sequence[RunData]) -> list[str] | None:
    """Directory names in the table when one method appears in several runs."""
    labels = [r.summary.get("label", r.summary["method"]) for r in runs]
    return [r.path.name for r in runs] if len(set(labels)) < len(labels) else None


def _paired_section(summaries: Sequence[dict], out: Path, files: list[Path]) -> list[str]:
    """The paired comparisons with MOG-Net, when they can be made."""
    from mogbench.errors import ResultsError
    from mogbench.harness.paired import paired_markdown, paired_table

    try:
        diffs = paired_table(summaries)
        block = paired_markdown(summaries)
    except ResultsError as e:
        return ["## Paired comparisons", "", f"Not computed: {e}.", ""]
    labels = {s["method"]: s.get("label", s["method"]) for s in summaries}
    from dataclasses import replace

    files.append(plots.paired_plot([replace(d, a=labels[d.a], b=labels[d.b]) for d in diffs], out / PAIRED_PNG))
    return ["## Paired comparisons", "", block, "", f"![paired differences]({PAIRED_PNG})", ""]


def build_report(run_dirs: Sequence[str | Path], out_dir: str | Path, data_dirs: Sequence[str | Path] = (),
                 models_dir: Path | None = None, title: str = "mogbench report") -> Report:
    """Write the report of ``run_dirs`` into ``out_dir``. Histograms come from
    ``data_dirs`` (dataset or model directories) and the models in
    ``models_dir`` (default: the shipped ``mogbench/models``)."""
    from mogbench.paths import MODELS_DIR

    out = Path(out_dir)
    every = load_runs(run_dirs)
    runs = [r for r in every if not r.summary.get("protocol")]
    protocol_runs = [r for r in every if r.summary.get("protocol")]
    hists = [read_histogram(d) for d in data_dirs]
    seen = {h.source for h in hists}
    hists += [h for h in shipped_histograms(models_dir or MODELS_DIR) if h.source not in seen]
    files = [plots.histogram_plot(hists, out / HISTOGRAMS_PNG)]
    if runs:
        files += [plots.metrics_plot(runs, out / METRICS_PNG), plots.cleared_plot(runs, out / CLEARED_PNG)]
    summaries = [r.summary for r in runs]
    md = [f"# {title}", "", "## Runs", "", _runs_table(every), ""]
    md += [] if not runs else [
        "## Table II: decluttering metrics", "",
        "Mean ± 95% Student-t interval over episodes; the paper's rows (Agboh et al., IROS 2023, Table II, "
        "physical robot) beside ours.", "",
        table_markdown(summaries, with_paper=True, run_names=_run_names(runs)),
        "", _terminations(runs), "",
        f"![picks per hour and success rate]({METRICS_PNG})", "",
        "## Objects cleared over robot time", "",
        "Thin lines: episodes; bold: mean over episodes (an episode that ended keeps its final count). "
        "Robot time is the backend's clock (motion and perception), without planning time.", "",
        f"![objects cleared over robot time]({CLEARED_PNG})", "",
    ]
    if protocol_runs:
        from mogbench.report.protocol_section import protocol_section

        section, pfiles = protocol_section(protocol_runs, out)
        md += section
        files += pfiles
    md += [
        "## Table I: dataset class histograms", "",
        histogram_table(hists), "",
        f"![dataset class histograms]({HISTOGRAMS_PNG})", "",
    ]
    if hists:
        md += ["Ours from: " + "; ".join(f"{h.name}: `{h.source}`" for h in hists) + ".", ""]
    else:
        md += ["No dataset of ours was found (no shipped model with a histogram, no `--data DIR`): "
               "only the paper's rows are shown.", ""]
    md += _paired_section(summaries, out, files)
    md += ["---", f"Generated by `python -m mogbench report {' '.join(str(p) for p in run_dirs)} -o {out}`.", ""]
    write_text_atomic(out / REPORT_MD, "\n".join(md))
    files.append(out / REPORT_MD)
    return Report(out, tuple(files), tuple(every), tuple(hists))
