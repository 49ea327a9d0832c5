"""The dataset class histograms of Table I: samples per N_g (objects
grasped, 0..4) of MOG-Net's filtered dataset and Rand-Net's random one,
ours beside the paper's.

Ours are read from what the learning pipeline writes (docs/learning.md):
a model directory's ``model.json`` (``training.dataset.histogram``, the
dataset it was trained on) or a dataset directory's ``histogram.json`` /
``dataset.json``. The policy names the dataset: ``filtered`` is MOG-Net's,
``random`` Rand-Net's.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from mogbench.errors import DatasetError

PAPER_TABLE_I = {
    # Agboh et al., IROS 2023, Table I: 1545 grasp samples per dataset, collected on the physical robot.
    "Rand-Net": (543, 665, 250, 74, 13),
    "MOG-Net": (278, 322, 474, 341, 130),
}
POLICY_LABEL = {"filtered": "MOG-Net", "random": "Rand-Net"}
MODEL_LABEL = {"mognet": "MOG-Net", "randnet": "Rand-Net"}


@dataclass(frozen=True)
class Histogram:
    label: str
    """Which dataset: 'MOG-Net', 'Rand-Net' or the directory's name."""
    counts: tuple[int, ...]
    """Samples per N_g = 0, 1, ..."""
    source: str
    variant: str = ""
    """Which of the method's datasets, when ours has more than one (the model's name, e.g. 'mognet-paper')."""

    @property
    def name(self) -> str:
        """The label with the variant, as tables show it: 'MOG-Net (mognet-paper)'."""
        return f"{self.label} ({self.variant})" if self.variant else self.label

    @property
    def total(self) -> int:
        return sum(self.counts)


def _read(path: Path) -> dict:
    from mogbench.loading import load_object

    return load_object(path, "dataset", fmt="json")


def _counts(value: object, path: Path) -> tuple[int, ...]:
    if isinstance(value, dict):
        value = value.get("counts")
    if not isinstance(value, list) or not value or not all(isinstance(c, int) and c >= 0 for c in value):
        raise DatasetError(f"{path}: the histogram must be a non-empty list of sample counts, got {value!r}")
    return tuple(value)


def _shown(path: Path) -> str:
    """The path as a report shows it: relative to the repository when inside it."""
    from mogbench.paths import REPO_ROOT

    try:
        return str(path.resolve().relative_to(REPO_ROOT.resolve()))
    except ValueError:
        return str(path)


def read_histogram(directory: str | Path) -> Histogram:
    """The class histogram of a model directory or a dataset directory."""
    d = Path(directory)
    if (d / "model.json").is_file():
        doc = _read(d / "model.json")
        ds = (doc.get("training") or {}).get("dataset") or {}
        if "histogram" not in ds:
            raise DatasetError(f"{d / 'model.json'}: no training.dataset.histogram (model trained by an older mogbench?)")
        label = POLICY_LABEL.get(ds.get("policy")) or MODEL_LABEL.get(d.name, d.name)
        return Histogram(label, _counts(ds["histogram"], d / "model.json"), _shown(d / "model.json"))
    for name, key in (("histogram.json", None), ("dataset.json", "histogram")):
        f = d / name
        if f.is_file():
            doc = _read(f)
            value = doc if key is None else doc.get(key)
            return Histogram(POLICY_LABEL.get(doc.get("policy"), d.name), _counts(value, f), _shown(f))
    raise DatasetError(f"{d}: neither a model directory (model.json) nor a dataset directory "
                       "(histogram.json or dataset.json)")


def shipped_histograms(models_dir: Path) -> list[Histogram]:
    """Histograms of the shipped models (``mogbench/models/<name>/``) that have one: one row per
    dataset (models trained on the same data, e.g. ``mognet`` and ``mognet-plus``, give one), and
    a second dataset of the same policy (``mognet-paper``'s) named by its model (``variant``)."""
    out: list[Histogram] = []
    for d in sorted(p for p in Path(models_dir).glob("*") if (p / "model.json").is_file()):
        try:
            h = read_histogram(d)
        except DatasetError:
            continue
        same_label = [o for o in out if o.label == h.label]
        if any(o.counts == h.counts for o in same_label):
            continue
        out.append(replace(h, variant=d.name) if same_label else h)
    return out
