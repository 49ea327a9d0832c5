"""``mogbench explain``: why one simulated attempt ended as it did, from a saved
episode (``EPISODE.json --attempt N``) or a ``bench holds`` row trial
(``--row CONFIG --trial I``)."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "re-simulate one attempt (of a saved episode, or a bench holds row) and report its contacts and friction cones"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("episode", metavar="EPISODE.json", nargs="?", default=None,
                   help="an episode file: RUN_DIR/METHOD/episodes/<scene>.json")
    p.add_argument("--attempt", type=int, default=None,
                   help="with EPISODE.json: the attempt's index in the episode (0-based, as in record.attempts)")
    p.add_argument("--row", default=None, metavar="CONFIG",
                   help="instead of an episode: a bench holds row, as it names them ('vertex-to-face 3-gon k=3')")
    p.add_argument("--trial", type=int, default=0, help="with --row: the trial's index (default 0)")
    p.add_argument("--seed", type=int, default=0, help="with --row: bench holds' base seed (default 0)")
    p.add_argument("--object-set", default="frictional", help="with --row: frictional | low-friction")
    p.add_argument("--grip-force", type=float, default=None, help="with --row: grip force [N] (default 60)")
    p.add_argument("--grip-speed", type=float, default=None,
                   help="with --row: closing speed [m/s] (default 0.10), as bench holds --grip-speed")
    p.add_argument("--materials", type=Path, default=None, help="with --row: a materials file (docs/mujoco.md)")
    p.add_argument("--exact", action="store_true", help="with --row: drawn without gaps, offsets or control noise")
    p.add_argument("--every", type=float, default=None, metavar="S",
                   help="simulated seconds between samples within a phase (default 0.25; phase ends always)")
    p.add_argument("--json", action="store_true", help="print the samples as JSON instead of text")


def run(args: argparse.Namespace) -> int:
    import json

    from mogbench.errors import ConfigError
    from mogbench.validation.explain import SAMPLE_PERIOD_S, explain, explain_trial

    every = SAMPLE_PERIOD_S if args.every is None else args.every
    if (args.episode is None) == (args.row is None):
        raise ConfigError("give an episode file (with --attempt N) or --row CONFIG, not both or neither")
    if args.episode is not None:
        if args.attempt is None:
            raise ConfigError("an episode file needs --attempt N")
        e = explain(args.episode, args.attempt, every)
    else:
        from mogbench.backends.mujoco.materials import load_materials, object_material
        from mogbench.validation.bench import row_trial

        # refuse a bad object set or materials file before anything is simulated
        object_material(args.object_set, load_materials(args.materials) if args.materials else None)
        e = explain_trial(row_trial(args.row, args.trial, args.seed, args.object_set, args.grip_force, args.exact,
                                    args.materials, args.grip_speed), every)
    print(json.dumps(e.to_json(), indent=1) if args.json else e.text())
    return 0
