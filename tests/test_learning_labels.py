"""Labels by group size (``mogbench.learning.labels``, ``mogbench dataset``)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mogbench.errors import DatasetError
from mogbench.learning.dataset import load_columns
from mogbench.learning.labels import labels_by_group_size

REPO = Path(__file__).resolve().parent.parent
SAMPLE = REPO / "tests" / "data" / "mognet_sample"


def _cols(sizes: list[int], labels: list[int]) -> dict[str, np.ndarray]:
    return {"group_offset": np.concatenate([[0], np.cumsum(sizes)]), "label": np.array(labels, np.int8)}


def test_each_group_size_counts_its_own_samples():
    # pairs: 2, 0, 1, 2 delivered; triples: 3, 1; one quad: 0
    by = labels_by_group_size(_cols([2, 3, 2, 2, 4, 3, 2], [2, 3, 0, 1, 0, 1, 2]))
    assert [g.size for g in by] == [2, 3, 4]
    pairs, triples, quads = by
    assert (pairs.n, pairs.mean_delivered, pairs.none_pct, pairs.whole_pct) == (4, 1.25, 25.0, 50.0)
    assert pairs.counts == (1, 1, 2)
    assert (triples.n, triples.mean_delivered, triples.none_pct, triples.whole_pct) == (2, 2.0, 0.0, 50.0)
    assert triples.counts == (0, 1, 0, 1)
    assert (quads.n, quads.none_pct, quads.whole_pct, quads.counts) == (1, 100.0, 0.0, (1, 0, 0, 0, 0))


def test_a_label_above_its_group_size_or_a_short_offset_is_refused():
    with pytest.raises(DatasetError, match=r"d: sample 1 has label 3 outside 0\.\.2 \(its group size\)"):
        labels_by_group_size(_cols([3, 2], [3, 3]), "d")
    with pytest.raises(DatasetError, match="3 labels but 2 groups"):
        labels_by_group_size({"group_offset": np.array([0, 2, 4]), "label": np.array([1, 1, 1])})


def test_dataset_command_agrees_with_the_dataset_file():
    p = subprocess.run([sys.executable, "-m", "mogbench", "dataset", SAMPLE, "--format", "json"], cwd=REPO,
                       capture_output=True, text=True, timeout=120, check=True)
    (doc,) = json.loads(p.stdout)
    cols = load_columns(SAMPLE / "dataset.npz")
    size, label = np.diff(cols["group_offset"]), cols["label"].astype(int)
    assert doc["n_samples"] == len(label) and sum(doc["histogram"]) == len(label)
    for g in doc["by_group_size"]:
        m = size == g["size"]
        assert g["n"] == m.sum() and g["whole_pct"] == pytest.approx(100 * np.mean(label[m] == g["size"]))
    assert sum(g["n"] for g in doc["by_group_size"]) == len(label)
    md = subprocess.run([sys.executable, "-m", "mogbench", "dataset", SAMPLE], cwd=REPO, capture_output=True,
                        text=True, timeout=120, check=True).stdout
    pairs = next(g for g in doc["by_group_size"] if g["size"] == 2)
    assert f"{pairs['mean_delivered']:.2f} ({pairs['none_pct']:.0f} % / {pairs['whole_pct']:.0f} %) of {pairs['n']}" in md


def test_dataset_command_names_a_missing_directory(tmp_path):
    p = subprocess.run([sys.executable, "-m", "mogbench", "dataset", tmp_path / "nope"], cwd=REPO,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and f"{tmp_path / 'nope'}: dataset directory not found" in p.stderr
