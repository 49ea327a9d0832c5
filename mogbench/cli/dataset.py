"""``mogbench dataset``: what grasp datasets hold, label by group size."""

from __future__ import annotations

import argparse

HELP = "summarise grasp datasets: samples, cell, Table I's class histogram, labels by group size"

SIZE_NAMES = {1: "singles", 2: "pairs", 3: "triples", 4: "quads"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", nargs="+", metavar="DATA_DIR", help="dataset directories of `mogbench collect`")
    p.add_argument("--format", choices=("markdown", "json"), default="markdown")


def run(args: argparse.Namespace) -> int:
    import json
    from dataclasses import asdict
    from pathlib import Path

    from mogbench.learning.dataset import histogram, open_dataset
    from mogbench.learning.labels import labels_by_group_size

    rows = []
    for d in args.data:
        cols, doc = open_dataset(Path(d))
        rows.append({"dataset": d, "policy": doc.get("policy"), "cell": doc.get("cell"),
                     "n_samples": len(cols["label"]), "histogram": histogram(cols["label"]),
                     "by_group_size": [asdict(g) for g in labels_by_group_size(cols, d)]})
    if args.format == "json":
        print(json.dumps(rows, indent=1))
        return 0
    sizes = sorted({g["size"] for r in rows for g in r["by_group_size"]})
    print("| dataset | policy | cell | samples | class histogram N_g = 0..4 | "
          + " | ".join(SIZE_NAMES.get(k, f"size {k}") for k in sizes) + " |")
    print("|---" * (5 + len(sizes)) + "|")
    for r in rows:
        by = {g["size"]: g for g in r["by_group_size"]}
        cells = [f"{by[k]['mean_delivered']:.2f} ({by[k]['none_pct']:.0f} % / {by[k]['whole_pct']:.0f} %) of {by[k]['n']}"
                 if k in by else "-" for k in sizes]
        print(f"| {r['dataset']} | {r['policy'] or '?'} | {r['cell'] or '?'} | {r['n_samples']} | "
              f"{' / '.join(map(str, r['histogram']))} | " + " | ".join(cells) + " |")
    print("\nPer group size: objects of the group delivered, mean (none delivered / the whole group delivered), "
          "of how many samples; the group size is diff(group_offset), delivered the label N_g (read from the cell).")
    return 0
