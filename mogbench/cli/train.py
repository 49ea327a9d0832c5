"""``mogbench train``: train MOG-Net's five binary MLPs on a dataset from
``mogbench collect``, save the model, report held-out accuracy."""

from __future__ import annotations

import argparse

HELP = "train a MOG-Net model on a collected dataset and report held-out accuracy"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", required=True, metavar="DIR", help="dataset directory from `mogbench collect`")
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="model directory (e.g. models/mognet)")
    p.add_argument("--seed", type=int, default=0, help="split and initialisation seed (default 0)")
    p.add_argument("--test-fraction", type=float, default=0.2, help="held-out fraction (default 0.2)")
    p.add_argument("--combined-with", action="append", default=[], metavar="DIR",
                   help="another dataset whose held-out part joins the combined test set (repeatable)")
    p.add_argument("--train-size", type=int, default=None, metavar="N",
                   help="train on N samples of the training part: the nested subset that `curves` uses at size N "
                   "(learning curves of the planner's PPH; default all)")
    p.add_argument("--early-stopping", action="store_true",
                   help="not the paper's: stop each MLP when 10%% of its training samples, held out, stop improving "
                   "(the `paper-es` family of `curves`; docs/learning.md)")
    p.add_argument("--frame", default="grasp", choices=("grasp", "world"), help="feature frame (docs/learning.md)")
    p.add_argument("--unit-m", type=float, default=1.0, help="length unit of the vertex features in metres (default 1)")


def command_line(args: argparse.Namespace) -> str:
    extra = "".join(f" --combined-with {d}" for d in args.combined_with)
    size = "" if args.train_size is None else f" --train-size {args.train_size}"
    stop = " --early-stopping" if args.early_stopping else ""
    return (f"python -m mogbench train --data {args.data} -o {args.out} --seed {args.seed} "
            f"--test-fraction {args.test_fraction:g}{size}{stop} --frame {args.frame} --unit-m {args.unit_m:g}{extra}")


def _line(name: str, acc: dict) -> str:
    per = "  ".join(f"{c}: {'-' if v is None else f'{100 * v:.1f}%'}" for c, v in acc["per_class"].items())
    return f"{name:<14} {100 * acc['overall']:.1f}% of {acc['n']}   per class  {per}"


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mogbench.errors import ConfigError
    from mogbench.learning.features import FeatureSpec
    from mogbench.learning.training import train_from_dataset

    if not 0.0 < args.test_fraction < 1.0:
        raise ConfigError(f"--test-fraction must be in (0, 1), got {args.test_fraction}")
    rep = train_from_dataset(Path(args.data), Path(args.out), seed=args.seed, test_fraction=args.test_fraction,
                             spec=FeatureSpec(frame=args.frame, unit_m=args.unit_m),
                             combined_with=tuple(Path(d) for d in args.combined_with), command=command_line(args),
                             train_size=args.train_size, early_stopping=args.early_stopping)
    print(f"wrote {args.out}: trained on {rep['train']['n']} samples "
          f"in {rep['train_seconds']:.1f} s")
    print(_line("train", rep["train"]))
    print(_line("held-out", rep["held_out"]))
    if "combined_test" in rep:
        print(_line("combined test", rep["combined_test"]))
    return 0
