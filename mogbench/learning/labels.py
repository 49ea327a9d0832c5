"""What a grasp dataset's labels say by group size.

A sample's group size is how many objects the planner meant to pick
(``diff(group_offset)``, 1..4); its label N_g is how many of them the cell
delivered to the box (read from the simulation, ``dataset.py``). Table I of
the paper is the label histogram alone; broken down by group size it shows
where a cell loses objects: pairs delivered whole, triples mostly not
(docs/learning.md §10.1's "Why" table is this, of two datasets).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mogbench.learning.dataset import check_labels


@dataclass(frozen=True)
class GroupSizeLabels:
    """The labels of the samples whose group has ``size`` objects."""

    size: int
    n: int
    """Samples with this group size."""
    mean_delivered: float
    """Mean N_g, objects of the group that reached the box."""
    none_pct: float
    """Samples that delivered none of the group (%)."""
    whole_pct: float
    """Samples that delivered the whole group, N_g == size (%)."""
    counts: tuple[int, ...]
    """Samples per N_g = 0..size."""


def labels_by_group_size(cols: dict[str, np.ndarray], source: str = "dataset") -> tuple[GroupSizeLabels, ...]:
    """One entry per group size present, ascending. ``source`` names the dataset in errors; the labels
    are checked as a dataset's are (``dataset.check_labels``)."""
    offset, label = np.asarray(cols["group_offset"], dtype=np.int64), np.asarray(cols["label"])
    check_labels(label, offset, source)
    size, label = np.diff(offset), label.astype(np.int64)
    out = []
    for k in np.unique(size):
        m = size == k
        lab = label[m]
        out.append(GroupSizeLabels(
            size=int(k), n=int(m.sum()), mean_delivered=float(lab.mean()),
            none_pct=float(100 * np.mean(lab == 0)), whole_pct=float(100 * np.mean(lab == k)),
            counts=tuple(np.bincount(lab, minlength=k + 1).tolist())))
    return tuple(out)
