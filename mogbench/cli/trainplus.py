"""``mogbench trainplus``: train the extended N_g scorer (issue 13, beyond the
paper) on a dataset's seeded 80%, pick the family by held-out log loss, save
it in the no-pickle ``mogbench.mognet-plus/1`` format with a report."""

from __future__ import annotations

import argparse

HELP = "train the extended scorer (mognet-plus; beyond the paper) and save it without pickle"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", required=True, metavar="DIR", help="dataset directory from `mogbench collect`")
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="model directory (e.g. mogbench/models/mognet-plus)")
    p.add_argument("--families", default="gbt,mlp", help="families to compare by held-out log loss (default gbt,mlp)")
    p.add_argument("--drop", action="append", default=[], metavar="GROUP", help="leave an input group out")
    p.add_argument("--seed", type=int, default=0, help="split and initialisation seed (default 0)")
    p.add_argument("--with-data", action="append", default=[], metavar="DIR",
                   help="another dataset joined to --data before the split, e.g. on-policy samples "
                   "(DAgger's aggregation; repeatable)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mogbench.errors import ConfigError
    from mogbench.learning.extended import GROUPS
    from mogbench.learning.plus_training import train_plus

    bad = [g for g in args.drop if g not in GROUPS]
    if bad:
        raise ConfigError(f"--drop {bad[0]!r}: not an input group ({', '.join(GROUPS)})")
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    command = (f"python -m mogbench trainplus --data {args.data} -o {args.out} --families {args.families} "
               f"--seed {args.seed}" + "".join(f" --drop {g}" for g in args.drop)
               + "".join(f" --with-data {d}" for d in args.with_data))
    rep = train_plus(Path(args.data), Path(args.out), families, tuple(g for g in GROUPS if g not in args.drop),
                     args.seed, command, with_data=tuple(Path(d) for d in args.with_data))
    for fam, r in rep["families"].items():
        print(f"{fam:<4} held-out accuracy {100 * r['accuracy']:.1f}%  log loss {r['log_loss']:.3f}  "
              f"brier {r['brier']:.3f}  T={r.get('temperature')}  ({r['cpu_s']} CPU-s)")
    print(f"wrote {args.out}: family {rep['chosen']} (lowest held-out log loss)")
    return 0
