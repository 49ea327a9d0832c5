"""``mogbench report``: figures and a Markdown report from saved results."""

from __future__ import annotations

import argparse

HELP = "plots (PPH, success rate, objects cleared over time, Table I histograms) and a Markdown report"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("runs", nargs="+", metavar="RUN_DIR",
                   help="results directories of `mogbench run` (one per method, or a --method all run)")
    p.add_argument("-o", "--out", required=True, metavar="REPORT_DIR", help="where to write report.md and the PNGs")
    p.add_argument("--data", action="append", default=[], metavar="DIR",
                   help="a dataset (data/NAME) or model directory whose class histogram goes into Table I "
                   "(repeatable; the shipped models in mogbench/models are always included)")
    p.add_argument("--models-dir", metavar="DIR", help="look for models here instead of mogbench/models")
    p.add_argument("--title", default="mogbench report")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mogbench.report.report import build_report

    rep = build_report(args.runs, args.out, args.data, Path(args.models_dir) if args.models_dir else None, args.title)
    for f in rep.files:
        print(f)
    return 0
