"""``python -m mogbench COMMAND ...``.

Each command lives in ``mogbench/cli/<command>.py`` and defines ``HELP`` (one
line), ``add_arguments(parser)`` and ``run(args) -> int``. Heavy imports stay
inside ``run`` so that ``--help`` is instant. Deliberate errors
(``MogbenchError``) become one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

from mogbench.errors import MogbenchError

COMMANDS = (
    "run",
    "table",
    "scene",
    "objects",
    "plan",
    "sim",
    "perceive",
    "collect",
    "train",
    "bench",
    "report",
    "replay",
    "explain",
    "regress",
    "calibrate",
    "audit",
    "reliability",
    "rehearse",
    "repeatability",
    "curves",
    "trainplus",
    "dataset",
)


def _load(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(f"mogbench.cli.{name}")
    except ModuleNotFoundError as e:
        if e.name == f"mogbench.cli.{name}":
            return None
        raise


def build_parser() -> argparse.ArgumentParser:
    from mogbench import __version__

    parser = argparse.ArgumentParser(
        prog="mogbench",
        description="Benchmark suite for planar frictional multi-object grasping (Agboh et al., IROS 2023).",
    )
    parser.add_argument("--version", action="version", version=f"mogbench {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        mod = _load(name)
        if mod is None:
            continue
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 0
    try:
        return int(args._run(args) or 0)
    except MogbenchError as e:
        print(f"mogbench {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mogbench {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
