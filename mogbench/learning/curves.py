"""Held-out figures of N_g models against dataset size, model family and
input groups: learning curves, family comparison, ablations (issue 13).

Every figure is measured on the same held-out part of one dataset (the
seeded split of ``training.split_indices``, the one ``train`` uses); the
training subsets are nested (the first n of one seeded permutation of the
training part), so a larger size only adds samples.

Families: ``paper`` (MOG-Net as shipped: five MLPs (500, 300, 150, 50) on
the 65-d input, outputs renormalised over 0..n_o, no calibration),
``paper-es`` (the same with scikit-learn's early stopping, which the paper
does not use: does regularising the paper's model close its gap?) and the
extended ones of ``learning.plus_model`` (``mlp``, ``gbt``; calibrated).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from mogbench.learning.calibration import calibration_report, count_distribution
from mogbench.learning.extended import GROUPS, ExtendedSpec, dataset_extended
from mogbench.learning.plus_model import N_CLASSES, fit_plus, log_loss
from mogbench.learning.training import nested_subset, split_indices

CURVE_FAMILIES = ("paper", "paper-es", "mlp", "gbt")
PAPER_FAMILIES = ("paper", "paper-es")
"""Trained by ``training.fit_mognet`` on the paper's 65-d input."""


def metrics(dist: np.ndarray, y: np.ndarray, n_o: np.ndarray) -> dict:
    """Accuracy of argmax, recall per true class, log loss, Brier, ECE per class."""
    pred = np.argmax(dist, axis=1)
    cal = calibration_report(dist, y, n_o)
    return {"n": int(len(y)), "accuracy": round(float(np.mean(pred == y)), 4),
            "recall": {str(c): (round(float(np.mean(pred[y == c] == c)), 4) if np.any(y == c) else None)
                       for c in range(N_CLASSES)},
            "log_loss": round(log_loss(dist, y), 4), "brier": cal["brier_multiclass"],
            "ece": {c: v["ece"] for c, v in cal["classes"].items()}}


def fit_and_score(family: str, x: np.ndarray, y: np.ndarray, n_o: np.ndarray, tr: np.ndarray, te: np.ndarray,
                  spec: ExtendedSpec, seed: int) -> dict:
    """Train ``family`` on rows ``tr``, measure on rows ``te``."""
    t0 = time.process_time()
    if family in PAPER_FAMILIES:
        from mogbench.learning.training import fit_mognet

        net, _ = fit_mognet(x[tr], y[tr], spec.base, seed, early_stopping=family == "paper-es")
        dist = count_distribution(net.class_proba(x[te]), n_o[te])
        info: dict = {}
    else:
        model, info = fit_plus(x[tr], y[tr], n_o[tr], spec, family, seed)
        dist = model.distribution(x[te], n_o[te])
    return {"family": family, "n_train": int(len(tr)), "groups": list(spec.groups),
            "cpu_s": round(time.process_time() - t0, 1), **metrics(dist, y[te], n_o[te]),
            **({"temperature": info["temperature"]} if "temperature" in info else {})}


def majority_baseline(y: np.ndarray, n_o: np.ndarray, tr: np.ndarray, te: np.ndarray) -> dict:
    """Predict each group size's most common training label (and its label frequencies)."""
    dist = np.zeros((len(te), N_CLASSES))
    for k, i in enumerate(te):
        same = y[tr][n_o[tr] == n_o[i]]
        counts = np.bincount(same, minlength=N_CLASSES)[:N_CLASSES].astype(float) + 0.5  # add-half smoothing
        counts[n_o[i] + 1:] = 0
        dist[k] = counts / counts.sum()
    return {"family": "majority-per-size", **metrics(dist, y[te], n_o[te])}


def features_for(cols: dict[str, np.ndarray], family: str, groups: tuple[str, ...]) -> tuple[ExtendedSpec, tuple]:
    spec = ExtendedSpec(("vertices",)) if family in PAPER_FAMILIES else ExtendedSpec(groups)
    return spec, dataset_extended(cols, spec)


def run_curves(data_dir: Path, sizes: list[int], families: list[str], seed: int = 0, test_fraction: float = 0.2,
               groups: tuple[str, ...] = GROUPS, ablate: bool = False) -> dict:
    """Learning curves of each family; with ``ablate``, each extended family
    also trained at the largest size with each input group dropped."""
    from mogbench.errors import ConfigError
    from mogbench.learning.dataset import open_dataset

    cols, doc = open_dataset(Path(data_dir))
    unknown = [f for f in families if f not in CURVE_FAMILIES]
    if unknown:
        raise ConfigError(f"unknown family {unknown[0]!r}; choose from {', '.join(CURVE_FAMILIES)}")
    tr_all, te = split_indices(len(cols["label"]), test_fraction, seed)
    sizes = sorted({min(int(n), len(tr_all)) for n in sizes})
    if not sizes or sizes[0] < 10:
        raise ConfigError(f"sizes must be at least 10 training samples, got {sizes}")
    report: dict = {"data": str(data_dir), "data_sha256": doc.get("sha256"), "n_samples": int(len(cols["label"])),
                    "n_held_out": int(len(te)), "seed": seed, "sizes": sizes, "rows": [], "ablations": []}
    y, n_o = cols["label"].astype(int), np.diff(cols["group_offset"]).astype(int)
    report["baseline"] = majority_baseline(y, n_o, tr_all, te)
    report["has_context"] = float(np.mean(cols.get("has_context", np.zeros(len(y), bool))))
    for fam in families:
        spec, (x, y, n_o) = features_for(cols, fam, groups)
        for n in sizes:
            report["rows"].append(fit_and_score(fam, x, y, n_o, nested_subset(tr_all, n, seed), te, spec, seed))
        if ablate and fam not in PAPER_FAMILIES:
            full = nested_subset(tr_all, sizes[-1], seed)
            for g in spec.groups:
                kept = tuple(h for h in spec.groups if h != g)
                sub = ExtendedSpec(kept)
                keep_cols = np.concatenate([np.arange(a, a + w) for a, w, name in _spans(spec) if name != g])
                row = fit_and_score(fam, x[:, keep_cols], y, n_o, full, te, sub, seed)
                report["ablations"].append({"dropped": g, **row})
    return report


def merge_reports(old: dict, new: dict, source: str = "report") -> dict:
    """``new``'s rows added to ``old``'s (a row of the same family, size and
    inputs replaced): curves measured in separate runs, e.g. one process per
    family on a 2-core machine. Only reports of the same dataset (hash), seed
    and held-out part can be merged."""
    from mogbench.errors import ConfigError

    for k in ("data_sha256", "seed", "n_held_out", "n_samples"):
        if old.get(k) != new.get(k):
            raise ConfigError(f"{source}: cannot append, its {k} is {old.get(k)!r} and this run's {new.get(k)!r} "
                              "(another dataset, seed or split)")

    def key(r: dict) -> tuple:
        return (r["family"], r["n_train"], tuple(r["groups"]), r.get("dropped"))

    out = {**old, "rows": list(old["rows"]), "ablations": list(old["ablations"])}
    for part in ("rows", "ablations"):
        fresh = {key(r) for r in new[part]}
        out[part] = [r for r in out[part] if key(r) not in fresh] + list(new[part])
    out["sizes"] = sorted({r["n_train"] for r in out["rows"]})
    commands = old.get("commands") or [old.get("command", "")]
    out["commands"] = [c for c in commands if c] + [new.get("command", "")]
    out["command"] = " && ".join(out["commands"])
    return out


def _spans(spec: ExtendedSpec) -> list[tuple[int, int, str]]:
    out, a = [], 0
    for name, w in spec.widths().items():
        out.append((a, w, name))
        a += w
    return out


def plot_curves(report: dict, path: Path) -> Path:
    """Held-out accuracy and log loss against training size, one line per family."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for fam in dict.fromkeys(r["family"] for r in report["rows"]):
        rows = [r for r in report["rows"] if r["family"] == fam]
        n = [r["n_train"] for r in rows]
        axes[0].plot(n, [100 * r["accuracy"] for r in rows], marker="o", label=fam)
        axes[1].plot(n, [r["log_loss"] for r in rows], marker="o", label=fam)
    base = report["baseline"]
    axes[0].axhline(100 * base["accuracy"], color="grey", ls=":", label="majority per group size")
    axes[1].axhline(base["log_loss"], color="grey", ls=":")
    for ax, lab in zip(axes, ("held-out accuracy [%]", "held-out log loss [nats]")):
        ax.set_xscale("log")
        ax.set_xlabel("training samples")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{Path(report['data']).name}: {report['n_held_out']} held-out samples (seed {report['seed']})",
                 fontsize=9)
    fig.tight_layout()
    from mogbench.io import write_bytes_atomic
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_bytes_atomic(Path(path), buf.getvalue())
    return Path(path)
