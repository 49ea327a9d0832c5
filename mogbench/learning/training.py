"""Training MOG-Net (paper Sec. VI-B and VII-C) and measuring its accuracy.

Each class gets scikit-learn's ``MLPClassifier`` with
``hidden_layer_sizes=(500, 300, 150, 50)`` and otherwise default parameters,
except ``random_state``, which is derived from the training seed so that a
model is reproducible. The data for class c labels the samples with
N_g == c true and all others false, as the paper says.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mogbench.learning.features import N_G_MAX, FeatureSpec
from mogbench.learning.model import BinaryMlp, MogNet

HIDDEN_LAYER_SIZES = (500, 300, 150, 50)
CLASSES = tuple(range(N_G_MAX + 1))


def split_indices(n: int, test_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded shuffle split: (train, test) sorted index arrays."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5F117]))
    perm = rng.permutation(n)
    n_test = int(round(test_fraction * n))
    return np.sort(perm[n_test:]), np.sort(perm[:n_test])


def nested_subset(train: np.ndarray, n: int, seed: int) -> np.ndarray:
    """The first ``n`` of one seeded permutation of the training indices,
    sorted: subsets of growing ``n`` are nested, so a larger training set
    only adds samples (learning curves, ``train --train-size``)."""
    perm = train[np.random.default_rng(np.random.SeedSequence([seed, 0xC0FE])).permutation(len(train))]
    return np.sort(perm[: min(int(n), len(perm))])


def fit_mognet(
    x: np.ndarray,
    y: np.ndarray,
    spec: FeatureSpec,
    seed: int,
    hidden_layer_sizes: tuple[int, ...] = HIDDEN_LAYER_SIZES,
    classes: tuple[int, ...] = CLASSES,
    max_iter: int = 200,
    early_stopping: bool = False,
) -> tuple[MogNet, dict]:
    """Train one binary MLP per class. Returns the model and a training log
    (iterations, convergence, seconds per class). ``early_stopping`` is not
    the paper's: scikit-learn then holds out 10 % of the training samples and
    stops when their accuracy has not improved for 10 epochs (the
    ``paper-es`` family of the learning curves)."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPClassifier

    seeds = np.random.SeedSequence([seed, 0x3A9]).generate_state(len(classes))
    nets: list[BinaryMlp] = []
    log: list[dict] = []
    for cls, s in zip(classes, seeds):
        t0 = time.perf_counter()
        target = np.asarray(y) == cls
        if target.all() or not target.any():
            nets.append(BinaryMlp(cls, constant=float(target.all())))
            log.append({"class": cls, "kind": "constant", "positives": int(target.sum())})
            continue
        clf = MLPClassifier(hidden_layer_sizes=hidden_layer_sizes, random_state=int(s), max_iter=max_iter,
                            early_stopping=early_stopping)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            try:
                clf.fit(x, target)
            except ValueError as e:
                if not early_stopping:
                    raise
                from mogbench.errors import DatasetError

                # sklearn's stratified 10 % validation split needs >= 2 samples of each side and a split of >= 2
                raise DatasetError(f"early stopping cannot hold out 10 % of the {len(target)} training samples "
                                   f"for N_g = {cls} ({int(target.sum())} of them with N_g = {cls}): {e}; "
                                   "collect more or train without early stopping") from None
        converged = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
        pos = list(clf.classes_).index(True)
        if pos != 1:  # the forward pass returns P(class) as the single output unit
            raise RuntimeError(f"unexpected sklearn class order {clf.classes_}")
        nets.append(
            BinaryMlp(
                cls,
                tuple(np.array(w, dtype=np.float64) for w in clf.coefs_),
                tuple(np.array(b, dtype=np.float64) for b in clf.intercepts_),
            )
        )
        log.append({"class": cls, "kind": "mlp", "positives": int(target.sum()), "n_iter": int(clf.n_iter_),
                    "converged": converged, "final_loss": round(float(clf.loss_), 6),
                    "seconds": round(time.perf_counter() - t0, 2)})
    return MogNet(spec, tuple(nets)), {"classes": log}


@dataclass(frozen=True)
class Accuracy:
    n: int
    overall: float
    per_class: dict[int, float | None]
    """Recall of each true class (None when the class has no sample)."""
    counts: dict[int, int]
    confusion: list[list[int]]
    """confusion[true][predicted]."""

    def to_json(self) -> dict:
        return {"n": self.n, "overall": round(self.overall, 4),
                "per_class": {str(k): None if v is None else round(v, 4) for k, v in self.per_class.items()},
                "counts": {str(k): v for k, v in self.counts.items()}, "confusion": self.confusion}


def accuracy(model: MogNet, x: np.ndarray, y: np.ndarray, n_o: np.ndarray) -> Accuracy:
    pred = model.predict(x, n_o) if len(x) else np.zeros(0, int)
    y = np.asarray(y)
    classes = model.classes
    conf = [[int(np.sum((y == t) & (pred == p))) for p in classes] for t in classes]
    per = {c: (float(np.mean(pred[y == c] == c)) if np.any(y == c) else None) for c in classes}
    return Accuracy(int(len(y)), float(np.mean(pred == y)) if len(y) else float("nan"), per,
                    {c: int(np.sum(y == c)) for c in classes}, conf)


def _held_out(data_dir: Path, seed: int, test_fraction: float, spec: FeatureSpec):
    from mogbench.learning.dataset import DATASET_NPZ, dataset_features, file_sha256, open_dataset

    cols, _ = open_dataset(Path(data_dir))
    x, y, n_o = dataset_features(cols, spec)
    tr, te = split_indices(len(y), test_fraction, seed)
    return cols, (x, y, n_o), tr, te, file_sha256(Path(data_dir) / DATASET_NPZ)


def train_from_dataset(
    data_dir: Path,
    out_dir: Path,
    seed: int = 0,
    test_fraction: float = 0.2,
    spec: FeatureSpec | None = None,
    combined_with: tuple[Path, ...] = (),
    hidden_layer_sizes: tuple[int, ...] = HIDDEN_LAYER_SIZES,
    command: str = "",
    train_size: int | None = None,
    early_stopping: bool = False,
) -> dict:
    """Train on the seeded 80% of ``data_dir`` (or its nested subset of
    ``train_size`` samples, as ``curves`` draws them), save the model to
    ``out_dir``, and report accuracy on the held-out 20% and, when other
    datasets are given, on the combined test set (this held-out 20% plus
    theirs, split with the same seed). Returns the report (also saved as
    report.json)."""
    from mogbench.learning.dataset import DATASET_JSON, histogram
    from mogbench.learning.modelfile import load_model, save_model

    spec = spec or FeatureSpec()
    data_dir, out_dir = Path(data_dir), Path(out_dir)
    cols, (x, y, n_o), tr, te, sha = _held_out(data_dir, seed, test_fraction, spec)
    if train_size is not None:
        if isinstance(train_size, bool) or not isinstance(train_size, int) or train_size < 2:
            from mogbench.errors import ConfigError

            raise ConfigError(f"--train-size must be an integer of at least 2, got {train_size!r}")
        if train_size > len(tr):
            from mogbench.errors import DatasetError

            raise DatasetError(f"{data_dir}: --train-size {train_size} exceeds the {len(tr)} training samples")
        tr = nested_subset(tr, train_size, seed)
    if len(tr) < 2:
        from mogbench.errors import DatasetError

        raise DatasetError(f"{data_dir}: {len(y)} samples leave {len(tr)} for training; collect more")
    t0 = time.perf_counter()
    model, log = fit_mognet(x[tr], y[tr], spec, seed, hidden_layer_sizes, early_stopping=early_stopping)
    train_s = time.perf_counter() - t0
    from mogbench.errors import MogbenchError
    from mogbench.loading import load_object

    try:  # provenance only: a dataset without its description still trains
        ds_doc = load_object(data_dir / DATASET_JSON, "dataset", fmt="json")
    except MogbenchError:
        ds_doc = {}
    from mogbench.learning.collect import library_versions

    meta = {
        "name": out_dir.name,
        "training": {
            "dataset": {"path": str(data_dir), "sha256": sha, "n_samples": int(len(y)),
                        "policy": ds_doc.get("policy"), "command": ds_doc.get("command"),
                        **({"cell": ds_doc["cell"]} if ds_doc.get("cell") else {}),
                        "histogram": histogram(y)},
            "seed": seed, "test_fraction": test_fraction, "n_train": int(len(tr)), "n_test": int(len(te)),
            "hidden_layer_sizes": list(hidden_layer_sizes),
            "sklearn_params": "MLPClassifier defaults" + (", early_stopping=True" if early_stopping else ""),
            "seconds": round(train_s, 1), "command": command, **log,
        },
        "library_versions": library_versions(),
    }
    save_model(MogNet(spec, model.nets, meta), out_dir)
    model = load_model(out_dir)  # report on exactly what was saved
    report = {
        "model": out_dir.name, "command": command, "dataset": meta["training"]["dataset"],
        "seed": seed, "train_seconds": round(train_s, 1),
        "held_out": accuracy(model, x[te], y[te], n_o[te]).to_json(),
        "train": accuracy(model, x[tr], y[tr], n_o[tr]).to_json(),
    }
    if combined_with:
        xs, ys, ns, parts = [x[te]], [y[te]], [n_o[te]], [str(data_dir)]
        for other in combined_with:
            _, (xo, yo, no), _, te_o, _ = _held_out(Path(other), seed, test_fraction, spec)
            xs.append(xo[te_o]), ys.append(yo[te_o]), ns.append(no[te_o]), parts.append(str(other))
        report["combined_test"] = {"datasets": parts, **accuracy(model, np.concatenate(xs), np.concatenate(ys),
                                                                 np.concatenate(ns)).to_json()}
    from mogbench.io import write_json_atomic

    from mogbench.io import write_text_atomic

    write_json_atomic(out_dir / "report.json", report)
    write_text_atomic(out_dir / "README.md", model_readme(report))
    return report


def _acc_row(name: str, acc: dict) -> str:
    per = " | ".join("-" if v is None else f"{100 * v:.1f}%" for v in acc["per_class"].values())
    return f"| {name} | {acc['n']} | {100 * acc['overall']:.1f}% | {per} |"


def model_readme(report: dict) -> str:
    """A human-readable record of how a model was made and how good it is."""
    ds = report["dataset"]
    lines = [
        f"# MOG-Net model `{report['model']}`", "",
        "Produced by (see docs/learning.md):", "", "```",
        ds.get("command") or "(dataset command not recorded)", report["command"], "```", "",
        f"Dataset: {ds['n_samples']} samples, policy `{ds.get('policy')}`, sha256 `{ds['sha256']}`.", "",
        "| N_g (objects grasped) | " + " | ".join(str(c) for c in range(len(ds["histogram"]))) + " |",
        "|---" * (len(ds["histogram"]) + 1) + "|",
        "| samples | " + " | ".join(str(n) for n in ds["histogram"]) + " |", "",
        f"Split and initialisation seed {report['seed']}; trained in {report['train_seconds']} s.", "",
        "| test set | n | accuracy | " + " | ".join(f"class {c}" for c in report["held_out"]["per_class"]) + " |",
        "|---" * (3 + len(report["held_out"]["per_class"])) + "|",
        _acc_row("train (80%)", report["train"]), _acc_row("held-out 20%", report["held_out"]),
    ]
    if "combined_test" in report:
        lines.append(_acc_row("combined test", report["combined_test"]))
        lines += ["", "Combined test set: the held-out 20% of " + " and ".join(
            f"`{d}`" for d in report["combined_test"]["datasets"]) + " (same seed)."]
    lines += ["", "Per-class figures are the recall of each true class. Full figures, confusion matrices: "
              "`report.json`; weights and provenance: `model.json`, `weights.npz`.", ""]
    return "\n".join(lines)
