"""``mogbench curves``: one held-out part for every row, the majority
baseline, and reports of separate runs merged with ``--append`` (one process
per family on a small machine) only when they share dataset, seed and split."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from mogbench.learning.collect import collect_dataset
from mogbench.learning.dataset import open_dataset
from mogbench.learning.training import split_indices
from tests.test_learning_pipeline import toy  # noqa: F401  (fixture)


@pytest.fixture
def datasets(toy, tmp_path):  # noqa: F811
    collect_dataset("filtered", 60, tmp_path / "a", max_per_scene=6, progress=lambda m: None)
    collect_dataset("filtered", 40, tmp_path / "b", max_per_scene=6, progress=lambda m: None, first_seed=2000)
    return tmp_path / "a", tmp_path / "b"


def curves(*args: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mogbench", "curves", *map(str, args)], capture_output=True,
                          text=True, timeout=300)


def test_majority_baseline_is_the_most_common_label_per_group_size(datasets, tmp_path):
    from mogbench.learning.curves import run_curves

    a, _ = datasets
    rep = run_curves(a, [20, 40], ["gbt"], groups=("vertices", "band", "h0"))
    cols, _ = open_dataset(a)
    y, n_o = cols["label"].astype(int), np.diff(cols["group_offset"]).astype(int)
    tr, te = split_indices(len(y), 0.2, 0)
    guess = {n: np.bincount(y[tr][n_o[tr] == n]).argmax() for n in set(n_o[tr].tolist())}
    expected = np.mean([guess.get(n, 0) == yy for n, yy in zip(n_o[te], y[te])])
    assert rep["baseline"]["accuracy"] == pytest.approx(expected, abs=1e-3)
    assert [r["n_train"] for r in rep["rows"]] == [20, 40] and all(r["n"] == len(te) for r in rep["rows"])


def test_paper_families_share_the_paper_input_and_differ_by_early_stopping(datasets):
    from mogbench.learning.curves import run_curves

    a, _ = datasets
    rep = run_curves(a, [40], ["paper", "paper-es"])
    paper, es = rep["rows"]
    assert (paper["family"], es["family"]) == ("paper", "paper-es")
    assert paper["groups"] == es["groups"] == ["vertices"] and paper["n"] == es["n"]
    assert (paper["log_loss"], paper["accuracy"]) != (es["log_loss"], es["accuracy"])


def test_append_merges_separate_runs_and_refuses_another_dataset(datasets, tmp_path):
    a, b = datasets
    out = tmp_path / "curve.json"
    r = curves("--data", a, "--sizes", "20,40", "--families", "gbt", "-o", out)
    assert r.returncode == 0, r.stderr
    first = json.loads(out.read_text())
    r = curves("--data", a, "--sizes", "30,40", "--families", "gbt", "-o", out, "--append", "--plot", tmp_path / "c.png")
    assert r.returncode == 0, r.stderr
    merged = json.loads(out.read_text())
    assert sorted((x["family"], x["n_train"]) for x in merged["rows"]) == [("gbt", 20), ("gbt", 30), ("gbt", 40)]
    assert merged["sizes"] == [20, 30, 40] and len(merged["commands"]) == 2
    # The repeated size is the later run's row (same seed: the same figures), not a second copy.
    row40 = [x for x in merged["rows"] if x["n_train"] == 40]
    assert len(row40) == 1 and row40[0]["accuracy"] == [x for x in first["rows"] if x["n_train"] == 40][0]["accuracy"]
    assert (tmp_path / "c.png").stat().st_size > 0
    before = out.read_bytes()
    r = curves("--data", b, "--sizes", "20", "--families", "gbt", "-o", out, "--append")
    assert r.returncode == 2 and str(out) in r.stderr and "cannot append" in r.stderr
    assert out.read_bytes() == before  # nothing already written is lost
    r = curves("--data", a, "--sizes", "20", "--families", "gbt", "--append")
    assert r.returncode == 2 and "--append needs" in r.stderr
