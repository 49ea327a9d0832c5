"""``mogbench curves``: learning curves, model families and input ablations
of the N_g scorer on one dataset's held-out split (docs/learning.md, sec. 7)."""

from __future__ import annotations

import argparse

HELP = "held-out accuracy / log loss / calibration of N_g models against dataset size, family and inputs"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", required=True, metavar="DIR", help="dataset directory from `mogbench collect`")
    p.add_argument("--sizes", default="100,200,400,800,1236", help="training subset sizes (nested; default 100..1236)")
    p.add_argument("--families", default="paper,mlp,gbt",
                   help="paper (MOG-Net, 65-d), paper-es (the same, stopped early), mlp, gbt (extended input)")
    p.add_argument("--drop", action="append", default=[], metavar="GROUP",
                   help="leave an extended input group out (vertices, band, jaw_pos, neighbours, h0, gamma)")
    p.add_argument("--ablate", action="store_true", help="also train the extended families with each group dropped")
    p.add_argument("--seed", type=int, default=0, help="split, subset and initialisation seed (default 0)")
    p.add_argument("--plot", default=None, metavar="PNG", help="write the learning-curve plot here")
    p.add_argument("-o", "--out", default=None, metavar="JSON", help="write the report here")
    p.add_argument("--append", action="store_true",
                   help="add this run's rows to the report already at --out (same dataset, seed and split), "
                   "e.g. families or sizes run in separate processes")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mogbench.errors import ConfigError
    from mogbench.io import write_json_atomic
    from mogbench.learning.curves import merge_reports, plot_curves, run_curves
    from mogbench.learning.extended import GROUPS
    from mogbench.loading import load_object

    try:
        sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    except ValueError:
        raise ConfigError(f"--sizes must be comma-separated integers, got {args.sizes!r}") from None
    bad = [g for g in args.drop if g not in GROUPS]
    if bad:
        raise ConfigError(f"--drop {bad[0]!r}: not an input group ({', '.join(GROUPS)})")
    groups = tuple(g for g in GROUPS if g not in args.drop)
    if args.append and not args.out:
        raise ConfigError("--append needs -o/--out: the report to add to")
    old = load_object(Path(args.out), "results", fmt="json") if args.append else None
    rep = run_curves(Path(args.data), sizes, [f.strip() for f in args.families.split(",") if f.strip()],
                     seed=args.seed, groups=groups, ablate=args.ablate)
    rep["command"] = "python -m mogbench curves " + " ".join(
        f"--{k.replace('_', '-')} {v}" for k, v in (("data", args.data), ("sizes", args.sizes),
                                                    ("families", args.families), ("seed", args.seed)))
    if old is not None:
        rep = merge_reports(old, rep, args.out)
    if args.out:
        write_json_atomic(Path(args.out), rep)
    if args.plot:
        plot_curves(rep, Path(args.plot))
    b = rep["baseline"]
    print(f"{rep['data']}: {rep['n_samples']} samples, {rep['n_held_out']} held out; context recorded for "
          f"{100 * rep['has_context']:.0f}%")
    print(f"{'family':<18} {'n_train':>7} {'acc':>6} {'logloss':>7} {'brier':>6}  recall 0/1/2/3/4   cpu_s")

    def line(name: str, r: dict) -> str:
        rec = "/".join("-" if v is None else f"{100 * v:.0f}" for v in r["recall"].values())
        return (f"{name:<18} {r.get('n_train', '-'):>7} {100 * r['accuracy']:5.1f}% {r['log_loss']:7.3f} "
                f"{r['brier']:6.3f}  {rec:<17} {r.get('cpu_s', '-')}")

    print(line("majority/size", b))
    for r in rep["rows"]:
        print(line(r["family"], r))
    for r in rep["ablations"]:
        print(line(f"{r['family']} -{r['dropped']}", r))
    return 0
