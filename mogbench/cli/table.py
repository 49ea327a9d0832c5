"""``mogbench table``: Table II again from saved results, runs side by side."""

from __future__ import annotations

import argparse

from mogbench.harness.paired import REFERENCE

HELP = "print Table II from saved results directories"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("runs", nargs="+", metavar="RUN_DIR", help="results directories of `mogbench run`")
    p.add_argument("--no-paper", action="store_true", help="leave out the paper's rows")
    p.add_argument("--format", choices=("markdown", "csv", "json"), default="markdown")
    p.add_argument("--score-as", choices=("pta",), dest="score_as",
                   help="score decluttering runs with a MOGB protocol's metrics: pta (Pick-Transferring-All is "
                   "the decluttering episode itself, docs/protocols.md); reads the runs' episode files")
    p.add_argument("--paired", action="store_true",
                   help="also the per-scene paired differences of the reference minus each method (PPH, success "
                   "rate; paired t and bootstrap 95%% CIs) and the orderings (markdown and json)")
    p.add_argument("--reference", default=REFERENCE, metavar="METHOD",
                   help="with --paired: the method every other is compared with (default mognet); a method's "
                   "second and later runs are named METHOD@RUN_DIR_NAME")


def run(args: argparse.Namespace) -> int:
    import csv
    import json
    import sys
    from pathlib import Path

    from mogbench.harness.metrics import METRICS
    from mogbench.harness.results import find_summaries, load_summary
    from mogbench.harness.table import table_markdown

    paths = [p for run_dir in args.runs for p in find_summaries(Path(run_dir))]
    summaries = [load_summary(p) for p in paths]
    names = [p.name for p in paths]
    if args.score_as:
        summaries = [_scored_as(p, s, args.score_as) for p, s in zip(paths, summaries)]
    if any(s.get("protocol") for s in summaries):  # MOGB protocol runs (docs/protocols.md): a table per protocol
        return _protocol_tables(args.format, paths, summaries, names, args.no_paper)
    if args.format == "markdown":
        print(table_markdown(summaries, with_paper=not args.no_paper, run_names=names))
        from mogbench.harness.table import same_episodes

        repeats = same_episodes(summaries, [str(p) for p in paths])
        if repeats:
            print("\nRuns of the same method (episode record digests):\n" + "\n".join(repeats))
        if args.paired:
            from mogbench.harness.paired import distinct
            from mogbench.harness.table import paired_block

            print("\n" + paired_block(distinct(summaries, names, args.reference), args.reference))
    elif args.format == "json":
        doc: object = [{"run": str(p), "method": s["method"], "metrics": s["metrics"]}
                       for p, s in zip(paths, summaries)]
        if args.paired:
            from mogbench.harness.paired import distinct
            from mogbench.harness.table import paired_json

            doc = {"runs": doc, **paired_json(distinct(summaries, names, args.reference), args.reference)}
        print(json.dumps(doc, indent=1))
    else:
        w = csv.writer(sys.stdout, lineterminator="\n")
        w.writerow(["run", "method", *[f"{m}_{k}" for m in METRICS for k in ("mean", "ci95")]])
        for p, s in zip(paths, summaries):
            w.writerow([str(p), s["method"], *[s["metrics"][m][k] for m in METRICS for k in ("mean", "ci95")]])
    return 0


def _scored_as(path, summary: dict, protocol: str) -> dict:  # noqa: ANN001
    """A decluttering run's summary with a protocol's part computed from its episode files."""
    from mogbench.errors import ResultsError
    from mogbench.harness.protocol_results import protocol_summary
    from mogbench.harness.protocols import Protocol
    from mogbench.harness.results import load_episode_doc

    if summary.get("protocol"):
        raise ResultsError(f"{path}: already a {summary['protocol']['protocol']} run; --score-as is for decluttering runs")
    files = sorted((path / "episodes").glob("*.json"))
    if not files:
        raise ResultsError(f"{path}: no episode files to score (episodes/*.json)")
    return {**summary, **protocol_summary([load_episode_doc(f) for f in files], Protocol(protocol))}


def _protocol_tables(fmt: str, paths: list, summaries: list[dict], names: list[str], no_paper: bool) -> int:
    import csv
    import json
    import sys

    from mogbench.harness.protocol_results import protocol_csv_rows
    from mogbench.harness.runner import summaries_table

    if fmt == "markdown":
        if no_paper:
            summaries = [{**s, "paper": None} for s in summaries]
        print(summaries_table(summaries, run_names=names))
    elif fmt == "json":
        print(json.dumps([{"run": str(p), "method": s["method"], "protocol": s.get("protocol"), "metrics": s["metrics"]}
                          for p, s in zip(paths, summaries)], indent=1))
    else:
        w = csv.writer(sys.stdout, lineterminator="\n")
        done: set[str] = set()
        for p, s in zip(paths, summaries):
            if not s.get("protocol"):
                continue
            header, rows = protocol_csv_rows(s)
            if s["protocol"]["protocol"] not in done:
                w.writerow(["run", *header])
                done.add(s["protocol"]["protocol"])
            w.writerows([[str(p), *r] for r in rows])
    return 0
