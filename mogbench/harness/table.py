"""Table II as text: our rows (mean +- 95% CI over episodes) beside the
paper's, from summaries (``harness.results``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict

from mogbench.harness.metrics import LABELS, METRICS
from mogbench.harness.paired import REFERENCE
from mogbench.harness.records import same_records
from mogbench.methods.base import PaperRow

DECIMALS = {"success_rate": 1, "picks_per_hour": 1, "grasped_per_attempt": 2, "planning_time_s": 2,
            "cleared_pct": 1, "pick_attempts": 1}


def paper_metrics(row: PaperRow) -> dict:
    return {m: {"mean": mean, "ci95": ci} for m, (mean, ci) in asdict(row).items()}


def format_estimate(metric: str, est: Mapping) -> str:
    d = DECIMALS[metric]
    mean = est.get("mean")
    if mean is None or mean != mean:
        return "n/a"
    ci = est.get("ci95")
    return f"{mean:.{d}f} ± {ci:.{d}f}" if ci is not None else f"{mean:.{d}f}"


def table_rows(summaries: Sequence[Mapping], with_paper: bool = True,
               run_names: Sequence[str] | None = None) -> list[list[str]]:
    rows: list[list[str]] = []
    paper_done: set[str] = set()
    for k, s in enumerate(summaries):
        label = s.get("label", s["method"])
        name = f"{label} ({run_names[k]})" if run_names else f"{label} (mogbench, n={s.get('n_episodes', '?')})"
        rows.append([name, *(format_estimate(m, s["metrics"][m]) for m in METRICS)])
        if with_paper and s.get("paper") and s["method"] not in paper_done:
            paper_done.add(s["method"])
            rows.append([f"{label} (paper)", *(format_estimate(m, s["paper"][m]) for m in METRICS)])
    return rows


def table_markdown(summaries: Sequence[Mapping], with_paper: bool = True,
                   run_names: Sequence[str] | None = None) -> str:
    header = ["Methods", *(LABELS[m] for m in METRICS)]
    rows = table_rows(summaries, with_paper, run_names)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |"  # noqa: E731
    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(header), sep, *(line(r) for r in rows)])


def _in_table_order(summaries: Sequence[Mapping]) -> list[Mapping]:
    from mogbench.methods.registry import method_names

    order = {m: k for k, m in enumerate(method_names())}
    return sorted(summaries, key=lambda s: order.get(s["method"], len(order)))


def paired_block(summaries: Sequence[Mapping], reference: str = REFERENCE) -> str:
    """The paired comparisons (``harness.paired``), ``reference`` minus each method, as a Markdown block."""
    from mogbench.harness.paired import paired_markdown

    return paired_markdown(_in_table_order(summaries), reference)


def paired_json(summaries: Sequence[Mapping], reference: str = REFERENCE) -> dict:
    from mogbench.harness.paired import ordering, paired_metrics, paired_table

    ss = _in_table_order(summaries)
    metrics = paired_metrics(ss)
    out: dict = {"paired": [p.to_json() for p in paired_table(ss, reference, metrics)], "ordering": {}}
    for m in metrics:
        order, sep = ordering(ss, m)
        out["ordering"][m] = {"order": order, "separated": [[p.a, p.b] for p in sep],
                              "separated_holm": [[p.a, p.b] for p in sep if p.separated_after_holm]}
    return out


def _power_rows(summaries: Sequence[Mapping], reference: str, effect: float, metric: str) -> tuple[list[Mapping], list]:
    """The summaries in table order and ``harness.power``'s rows of their paired comparisons in ``metric``."""
    from mogbench.harness.paired import paired_table
    from mogbench.harness.power import scenes_for_power

    ss = _in_table_order(summaries)
    return ss, scenes_for_power(paired_table(ss, reference, [metric]), effect)


def power_block(summaries: Sequence[Mapping], reference: str, effect: float, metric: str = "picks_per_hour") -> str:
    """For each comparison of ``paired_block`` in ``metric``: the scenes its runs have, the spread of its
    per-scene differences, the smallest difference those scenes detect and the scenes ``effect`` needs
    (``harness.power``; 80 % power, two-sided 5 %)."""
    from mogbench.harness.paired import METRIC_NAMES
    from mogbench.harness.power import ALPHA, POWER

    ss, rows = _power_rows(summaries, reference, effect, metric)
    labels = {s["method"]: s.get("label", s["method"]) for s in ss}
    name = METRIC_NAMES[metric]
    lines = [f"Scenes for {POWER:.0%} power ({name}; paired t, two-sided {ALPHA:.0%}; from each comparison's "
             "scene-to-scene standard deviation, itself an estimate from these scenes):", "",
             f"| comparison | n | sd of the differences | smallest difference n scenes detect | scenes to detect "
             f"{effect:g} |", "|---|---|---|---|---|"]
    lines += [f"| {labels[r.a]} − {labels[r.b]} | {r.n} | {r.sd:.1f} | {r.detectable:.1f} | {r.needed} |" for r in rows]
    return "\n".join(lines)


def power_json(summaries: Sequence[Mapping], reference: str, effect: float, metric: str = "picks_per_hour") -> list:
    return [r.to_json() for r in _power_rows(summaries, reference, effect, metric)[1]]


def same_episodes(summaries: Sequence[Mapping], run_names: Sequence[str]) -> list[str]:
    """For every method given in more than one run: how many of the first run's episodes each later run
    repeats bit for bit (their record digests agree on the common scenes). Runs of one method on other
    machines or kernels (numerics.py) differ here, and only their statistics can be compared."""
    first: dict[str, tuple[str, Mapping]] = {}
    lines = []
    for s, run in zip(summaries, run_names, strict=True):
        m = s["method"]
        if m not in first:
            first[m] = (run, s)
            continue
        run0, s0 = first[m]
        counts = same_records({e["scene"]: e.get("record_digest") for e in s0["episodes"]},
                              {e["scene"]: e.get("record_digest") for e in s["episodes"]})
        if counts is None:
            lines.append(f"- {m}: {run0} and {run}: cannot tell, a summary without episode digests (written before "
                         "2026-12-18)")
            continue
        lines.append(f"- {m}: {counts[0]} of {counts[1]} common episodes of {run} are {run0}'s, bit for bit")
    return lines
