"""``mogbench bench KIND``: speed benchmarks that print figures.

Each kind is a module exposing ``add_arguments(parser)`` and
``run_bench(args) -> dict``; the dict is printed as JSON with ``--json``,
otherwise as aligned lines.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

from mogbench.machine import describe_machine
from mogbench.provenance import code_revision, measured_with

HELP = "measure speed (planning, sim, harness), d*_f over the object set (diameters) and physics validity (holds)"

KINDS = {
    "planning": "mogbench.planning.bench",
    "sim": "mogbench.backends.mujoco.bench",
    "harness": "mogbench.harness.bench",
    "diameters": "mogbench.geometry.diameter_table",
    "holds": "mogbench.validation.bench",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="kind", metavar="KIND", required=True)
    for kind, modname in KINDS.items():
        p = sub.add_parser(kind, help=f"benchmark {kind}")
        p.add_argument("--json", action="store_true", help="print the figures as JSON")
        p.set_defaults(_bench_module=modname)
        try:
            importlib.import_module(modname).add_arguments(p)
        except ModuleNotFoundError:
            pass


def run(args: argparse.Namespace) -> int:
    mod = importlib.import_module(args._bench_module)
    before = code_revision()
    figures = mod.run_bench(args)
    figures.setdefault("machine", describe_machine())  # bench holds already has it, for its --markdown
    figures["code"] = measured_with(before, code_revision())
    if figures["code"]["changed_during_run"]:
        print("mogbench bench: the package's source changed while this ran; its worker processes may have run "
              "different code, so these figures belong to no one version (run measurements from a checkout that "
              "nothing edits, e.g. `git worktree add`)", file=sys.stderr)
    elif figures["code"]["dirty"]:
        print("mogbench bench: measured on uncommitted changes (figures['code']['dirty'])", file=sys.stderr)
    if args.json:
        print(json.dumps(figures, indent=1))
    else:
        width = max(len(k) for k in figures)
        for k, v in figures.items():
            if isinstance(v, dict) and v and all(isinstance(x, dict) for x in v.values()):
                # a table of rows (bench sim's phases): one line per row
                print(k)
                inner = max(len(str(r)) for r in v)
                for row, cols in v.items():
                    print(f"  {row:<{inner}}  " + "  ".join(f"{c} {x}" for c, x in cols.items()))
            else:
                print(f"{k:<{width}}  {v}")
    return 0
