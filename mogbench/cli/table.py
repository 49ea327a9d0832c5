"""``mogbench table``: Table II again from saved results, runs side by side."""

from __future__ import annotations

import argparse
from pathlib import Path

from mogbench.errors import ResultsError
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
                   "second and later runs are named METHOD@RUN_DIR_NAME (or METHOD@NAME, with --label)")
    p.add_argument("--power", type=float, metavar="DIFFERENCE",
                   help="with --paired: for each comparison, the smallest difference its scenes detect with 80%% "
                   "power and the scenes a paired t test needs to detect DIFFERENCE (in --power-metric's units), "
                   "from the comparison's own scene-to-scene spread (docs/results.md, \"How many scenes\")")
    p.add_argument("--power-metric", default="picks_per_hour", choices=("picks_per_hour", "success_rate"),
                   help="with --power: the metric (default picks_per_hour; success_rate in points)")
    p.add_argument("--label", action="append", default=[], metavar="NAME=RUN_DIR",
                   help="show the results directory RUN_DIR (one of those given, or one run inside one) as NAME "
                   "instead of its directory name, in the rows and in --reference METHOD@NAME: two runs of one "
                   "method in directories of the same name (e.g. runs/table2/mognet and "
                   "runs/table2_perception/mognet) can then be paired; repeatable")


def run(args: argparse.Namespace) -> int:
    import csv
    import json
    import sys

    from mogbench.harness.metrics import METRICS
    from mogbench.harness.results import find_summaries, load_summary
    from mogbench.harness.table import table_markdown

    if args.power is not None and not args.paired:
        raise ResultsError("--power needs --paired: it is computed from the paired comparisons")
    paths = [p for run_dir in args.runs for p in find_summaries(Path(run_dir))]
    summaries = [load_summary(p) for p in paths]
    names = run_names(paths, args.label)
    if args.score_as:
        summaries = [_scored_as(p, s, args.score_as) for p, s in zip(paths, summaries)]
    if any(s.get("protocol") for s in summaries):  # MOGB protocol runs (docs/protocols.md): a table per protocol
        return _protocol_tables(args.format, paths, summaries, names, args.no_paper)
    if args.format == "markdown":
        print(table_markdown(summaries, with_paper=not args.no_paper, run_names=names))
        from mogbench.harness.table import same_episodes

        shown = [str(p) if n == p.name else n for p, n in zip(paths, names)]  # a path unless labelled
        repeats = same_episodes(summaries, shown)
        if repeats:
            print("\nRuns of the same method (episode record digests):\n" + "\n".join(repeats))
        if args.paired:
            from mogbench.harness.paired import distinct
            from mogbench.harness.table import paired_block

            keyed = distinct(summaries, names, args.reference)
            print("\n" + paired_block(keyed, args.reference))
            if args.power is not None:
                from mogbench.harness.table import power_block

                print("\n" + power_block(keyed, args.reference, args.power, args.power_metric))
    elif args.format == "json":
        doc: object = [{"run": str(p), "name": n, "method": s["method"], "metrics": s["metrics"]}
                       for p, n, s in zip(paths, names, summaries)]
        if args.paired:
            from mogbench.harness.paired import distinct
            from mogbench.harness.table import paired_json

            keyed = distinct(summaries, names, args.reference)
            doc = {"runs": doc, **paired_json(keyed, args.reference)}
            if args.power is not None:
                from mogbench.harness.table import power_json

                doc["power"] = power_json(keyed, args.reference, args.power, args.power_metric)
        print(json.dumps(doc, indent=1))
    else:
        w = csv.writer(sys.stdout, lineterminator="\n")
        w.writerow(["run", "method", *[f"{m}_{k}" for m in METRICS for k in ("mean", "ci95")]])
        for p, s in zip(paths, summaries):
            w.writerow([str(p), s["method"], *[s["metrics"][m][k] for m in METRICS for k in ("mean", "ci95")]])
    return 0


def run_names(paths: list[Path], labels: list[str]) -> list[str]:
    """Each results directory's name in the tables: its directory name, or the NAME of a ``--label
    NAME=RUN_DIR`` that names it. A label is refused unless it names exactly one of ``paths``, names it once,
    and is not the name of another run of the table (which would make METHOD@NAME ambiguous)."""
    names = [p.name for p in paths]
    where = {p.resolve(): k for k, p in enumerate(paths)}
    given: dict[int, str] = {}
    for text in labels:
        name, eq, run_dir = text.partition("=")
        name = name.strip()
        if not eq or not name or not run_dir:
            raise ResultsError(f"--label {text!r}: expected NAME=RUN_DIR")
        if "@" in name or "/" in name:
            raise ResultsError(f"--label {text!r}: NAME may not contain '@' or '/' (METHOD@NAME names the run)")
        target = Path(run_dir).resolve()
        k = where.get(target)
        if k is None:
            inside = [str(p) for p in paths if target in p.resolve().parents]
            if inside:
                raise ResultsError(f"--label {text!r}: {run_dir} holds {len(inside)} of the runs given "
                                   f"({', '.join(inside)}); label one of them")
            raise ResultsError(f"--label {text!r}: {run_dir} is not one of the results directories given")
        if k in given:
            raise ResultsError(f"--label {text!r}: {paths[k]} is already labelled {given[k]!r}")
        given[k] = name
    final = [given.get(k, n) for k, n in enumerate(names)]
    for k, name in given.items():
        if final.count(name) > 1:
            raise ResultsError(f"--label {name}={paths[k]}: another run of this table is already named {name!r}")
    return final


def _scored_as(path, summary: dict, protocol: str) -> dict:  # noqa: ANN001
    """A decluttering run's summary with a protocol's part computed from its episode files."""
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
