"""``mogbench replay FILE.rrd``: watch an episode recorded with ``run --record``."""

from __future__ import annotations

import argparse

HELP = "open an episode replay (.rrd from `run --record`) in the Rerun viewer"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.rrd", help="replay file (RUN_DIR/[METHOD/]replays/<scene>.rrd)")
    p.add_argument("--info", action="store_true", help="only print what the file holds; do not open a viewer")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mogbench.replay.inspect import read_replay
    from mogbench.replay.viewer import has_display, how_to_view, spawn_viewer

    path = Path(args.file)
    summary = read_replay(path)  # a missing or broken file stops here with a ResultsError (exit 2)
    print(summary.describe())
    if args.info:
        return 0
    if not has_display():
        print(how_to_view(path))
        return 0
    proc = spawn_viewer(path)
    print(f"opened the Rerun viewer (pid {proc.pid})")
    return 0
