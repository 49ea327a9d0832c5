"""Training the extended scorer: every family on the same seeded 80/20
split as ``train``, the one with the lowest held-out log loss saved (the
held-out figures of the chosen one are therefore slightly optimistic; the
others are reported beside it)."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from mogbench.learning.curves import metrics
from mogbench.learning.extended import ExtendedSpec, dataset_extended
from mogbench.learning.plus_model import fit_plus
from mogbench.learning.training import split_indices


def train_plus(data_dir: Path, out_dir: Path, families: list[str], groups: tuple[str, ...], seed: int = 0,
               command: str = "", test_fraction: float = 0.2, with_data: tuple[Path, ...] = ()) -> dict:
    """``with_data``: more datasets whose samples join ``data_dir``'s before the
    split (DAgger's aggregation: the on-policy samples of a planner with the
    data its model was trained on)."""
    from mogbench.errors import ConfigError
    from mogbench.io import write_json_atomic
    from mogbench.learning.collect import library_versions
    from mogbench.learning.dataset import concat_columns, histogram, open_dataset
    from mogbench.learning.plus_file import load_plus, save_plus

    if not families:
        raise ConfigError("no model family given")
    cols, doc = open_dataset(Path(data_dir))
    extra = [open_dataset(Path(d)) for d in with_data]
    if extra:
        cols = concat_columns([cols, *(c for c, _ in extra)])
    spec = ExtendedSpec(groups)
    x, y, n_o = dataset_extended(cols, spec)
    tr, te = split_indices(len(y), test_fraction, seed)
    fitted, figures = {}, {}
    for fam in families:
        t0 = time.process_time()
        model, info = fit_plus(x[tr], y[tr], n_o[tr], spec, fam, seed)
        figures[fam] = {**metrics(model.distribution(x[te], n_o[te]), y[te], n_o[te]),
                        "temperature": info["temperature"], "cpu_s": round(time.process_time() - t0, 1)}
        fitted[fam] = (model, info)
    chosen = min(figures, key=lambda f: figures[f]["log_loss"])
    model, info = fitted[chosen]
    meta = {"name": Path(out_dir).name, "beyond_the_paper": True,
            "training": {"dataset": {"path": str(data_dir), "sha256": doc.get("sha256"), "n_samples": int(len(y)),
                                     "policy": doc.get("policy"), "command": doc.get("command"),
                                     "histogram": histogram(y),
                                     "context_recorded": float(cols["has_context"].mean()) if "has_context" in cols
                                     else 0.0,
                                     "with": [{"path": str(d), "sha256": o.get("sha256"), "policy": o.get("policy"),
                                               "scorer": o.get("scorer"), "n_samples": o.get("n_samples")}
                                              for d, (_, o) in zip(with_data, extra)]},
                         "seed": seed, "test_fraction": test_fraction, "n_train": int(len(tr)),
                         "n_test": int(len(te)), "command": command, **info},
            "held_out": figures[chosen], "library_versions": library_versions()}
    save_plus(replace(model, meta=meta), Path(out_dir))
    back = load_plus(Path(out_dir))  # report on exactly what was saved
    report = {"model": Path(out_dir).name, "command": command, "chosen": chosen, "families": figures,
              "held_out_saved": metrics(back.distribution(x[te], n_o[te]), y[te], n_o[te]),
              "dataset": meta["training"]["dataset"], "groups": list(groups)}
    write_json_atomic(Path(out_dir) / "report.json", report)
    return report
