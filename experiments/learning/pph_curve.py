"""The planner's PPH against MOG-Net's training-set size (issue 13, the
learning curve's second axis; docs/learning.md, sec. 9).

For each size N this trains the paper's model (five MLPs on the 65-d input)
on the nested subset of N training samples that ``curves`` uses at size N
(``train --train-size N``; same held-out part), then runs MOG-Net with that
model on the benchmark scenes (``run --method mognet --model mognet=DIR``),
and writes one JSON and one Markdown table. Run from the repository root:

    python experiments/learning/pph_curve.py --data data/mognet5k --sizes 300,1000,4000 --workers 2 \\
        -o experiments/results/pph_curve

Models and runs go under ``--work`` (default ``runs/pph_curve``); re-running
skips the sizes whose model and run are finished (the run itself resumes).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from mogbench.io import write_json_atomic, write_text_atomic


def mogbench(*args: object) -> None:
    cmd = [sys.executable, "-m", "mogbench", *map(str, args)]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, help="dataset directory (from `mogbench collect`)")
    p.add_argument("--sizes", required=True, help="training-set sizes, comma-separated")
    p.add_argument("--seeds", default="10", help="benchmark scenes (default 10)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--seed", type=int, default=0, help="split and initialisation seed (as `curves`)")
    p.add_argument("--work", default="runs/pph_curve", help="where the models and runs go")
    p.add_argument("--early-stopping", action="store_true",
                   help="train the paper's model stopped early (`train --early-stopping`, not the paper's)")
    p.add_argument("-o", "--out", required=True, help="directory for pph_curve.json and pph_curve.md")
    args = p.parse_args(argv)
    try:
        sizes = sorted({int(s) for s in args.sizes.split(",") if s.strip()})
    except ValueError:
        p.error(f"--sizes must be comma-separated integers, got {args.sizes!r}")
    work, out = Path(args.work), Path(args.out)
    rows = []
    for n in sizes:
        es = "-es" if args.early_stopping else ""
        model, run = work / "models" / f"mognet{es}-{n}", work / "runs" / f"n{n}{es}"
        if not (model / "report.json").is_file():
            mogbench("train", "--data", args.data, "-o", model, "--seed", args.seed, "--train-size", n,
                     *(["--early-stopping"] if args.early_stopping else []))
        mogbench("run", "--method", "mognet", "--model", f"mognet={model}", "--seeds", args.seeds,
                 "--workers", args.workers, "--out", run, "-q")
        rep = json.loads((model / "report.json").read_text())
        summary = json.loads((run / "summary.json").read_text())  # a one-method run keeps it at the top
        m = summary["metrics"]
        rows.append({"n_train": rep["train"]["n"], "held_out_accuracy": rep["held_out"]["overall"],
                     "held_out_n": rep["held_out"]["n"], "pph": m["picks_per_hour"],
                     "success_rate": m["success_rate"], "grasped_per_attempt": m["grasped_per_attempt"],
                     "model": str(model), "run": str(run)})
    doc = {"data": args.data, "seeds": args.seeds, "seed": args.seed, "early_stopping": args.early_stopping,
           "rows": rows,
           "command": "python experiments/learning/pph_curve.py " + " ".join(argv or sys.argv[1:])}
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "pph_curve.json", doc)

    def ci(v: dict) -> str:
        return f"{v['mean']:.2f} ± {v['ci95']:.2f}" if v["mean"] < 10 else f"{v['mean']:.1f} ± {v['ci95']:.1f}"

    lines = ["| training samples | held-out accuracy | PPH | success rate (%) | objects per attempt |",
             "|---|---|---|---|---|"]
    lines += [f"| {r['n_train']} | {100 * r['held_out_accuracy']:.1f} % of {r['held_out_n']} | {ci(r['pph'])} | "
              f"{ci(r['success_rate'])} | {ci(r['grasped_per_attempt'])} |" for r in rows]
    write_text_atomic(out / "pph_curve.md", "\n".join(lines) + "\n")
    plot(rows, out / "pph_curve.png", args.data)
    print("\n".join(lines))
    return 0


def plot(rows: list[dict], path: Path, data: str) -> None:
    """PPH (mean and 95 % CI over the benchmark scenes) and held-out accuracy against training-set size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = [r["n_train"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.errorbar(n, [r["pph"]["mean"] for r in rows], yerr=[r["pph"]["ci95"] for r in rows], marker="o", capsize=4,
                color="tab:purple", label="MOG-Net PPH, 10 benchmark scenes (95 % CI)")
    ax.set_xscale("log")
    ax.set_xlabel(f"training samples (nested subsets of {Path(data).name})")
    ax.set_ylabel("picks per hour")
    acc = ax.twinx()
    acc.plot(n, [100 * r["held_out_accuracy"] for r in rows], marker="s", ls="--", color="tab:gray",
             label="held-out accuracy")
    acc.set_ylabel("held-out accuracy [%]")
    lines = ax.get_legend_handles_labels()[0] + acc.get_legend_handles_labels()[0]
    ax.legend(lines, [h.get_label() for h in lines], loc="lower right", fontsize=8)
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)  # atomic: a reader never sees half a file


if __name__ == "__main__":
    raise SystemExit(main())
