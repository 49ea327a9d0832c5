"""The folds section of ``bench holds``: vertex-to-face rows of three fold in
the cell where the statics of their chain (``validation.chain``) says, both
object sets, read from the squeeze through the real pick cycle."""

import json

import pytest

from mogbench.errors import ConfigError

from mogbench.validation import folds as F
from mogbench.validation.bench import representative
from mogbench.validation.chain import Hinge
from mogbench.validation.rows import identical_row, place
from mogbench.validation.trials import run_trials

from test_holds import _args


def test_offsets_straddle_the_admissible_interval():
    got = F.fold_offsets((-1.0e-3, 2.0e-3))
    assert [p for _, p in got] == ["straight", "straight", "folds", "folds"]
    assert [o for o, _ in got] == pytest.approx([-0.7e-3, 1.7e-3, -1.3e-3, 2.3e-3])
    assert F.fold_offsets(None) == [(0.0, "folds")]
    assert [o for o, _ in F.fold_offsets((-1.0e-3, 1.0e-3), 0.05)] == pytest.approx([-0.95e-3, 0.95e-3, -1.05e-3, 1.05e-3])
    for bad in (0.0, 1.0, float("nan")):
        with pytest.raises(ConfigError, match="--fold-margin"):
            F.fold_offsets(None, bad)


def test_the_offset_row_moves_only_the_middle_prism():
    lay = identical_row(representative(6), "vertex-to-face", 3)
    moved = F.offset_row(lay, 0.4e-3)
    a, b = place(lay, [0.0, 0.0]), place(moved, [0.0, 0.0])
    assert (b[0] == a[0]).all()
    assert b[1][:, 1] - a[1][:, 1] == pytest.approx(0.4e-3)
    # the last prism is pushed to touch the moved middle one's vertex on its flat face: same u, same w
    assert b[2] == pytest.approx(a[2], abs=1e-12)


@pytest.mark.slow
def test_rows_fold_where_the_chain_statics_says_in_both_object_sets(tmp_path):
    """A hexagon row (inclined 0.8 deg) a fifth inside and outside its
    admissible offsets, and a low-friction heptagon row, whose chain is
    inclined 16 deg against a friction angle of 5.7 deg: it folds as drawn.
    A cell without edge patches, or a statics with the wrong bound, fails
    here (the straight rows fold, or the outside ones stand)."""
    from mogbench.validation.bench import run_bench

    md = tmp_path / "folds.md"
    f = run_bench(_args(argv=["--json", "--sections", "folds", "--families", "6", "--k", "3", "--workers", "2",
                              "--markdown", str(md)]))
    json.dumps(f)
    fo = f["folds"]
    assert fo["trials"] == 8 and fo["agree"] == 8, [(r["config"], r["turn_deg"]) for r in fo["rows"]]
    straight = [r["turn_deg"] for r in fo["rows"] if r["predicted"] == "straight"]
    folded = [r["turn_deg"] for r in fo["rows"] if r["predicted"] == "folds"]
    assert max(straight) < 0.5 < 5 < min(folded)
    lows = [r for r in fo["rows"] if r["object_set"] == "low-friction"]
    assert all(r["hinges"][0] == {"mu": 0.1, "patch_mm": 0.02} for r in lows)
    assert "The statics of the chain agrees in 8 of 8" in md.read_text()

    assert fo["by_k"] == {"3": {"agree": 8, "trials": 8}}

    rows, trials = F.fold_rows({7: representative(7)}, {"low-friction": (Hinge(0.1, 2e-5), Hinge(0.8, 1e-3))},
                               60.0, 0, ks=(3,))
    assert [r["admissible_offset_mm"] for r in rows] == [None] and rows[0]["chain_inclination_deg"] < -15
    (r,) = run_trials(trials, 1)
    assert r["turn_deg"] > F.FOLD_TURN_DEG, r


@pytest.mark.slow
def test_a_row_of_four_folds_where_its_three_link_chain_says():
    """Pentagons, frictional: three links, hinge 1 moved; the bound is about
    2a = 1 mm (two hinges' patches), not the row of three's 1.25 mm."""
    rows, trials = F.fold_rows({5: representative(5)}, {"frictional": (Hinge(0.5, 5e-4), Hinge(1.0, 1e-3))},
                               60.0, 0, ks=(4,))
    lo, hi = rows[0]["admissible_offset_mm"]
    assert 0.9 < -lo < 1.0 and 0.9 < hi < 1.0
    s = F.summarise(rows, {r["config"]: [res] for r, res in zip(rows, run_trials(trials, 2))})
    assert s["agree"] == s["trials"] == 4, [(r["offset_mm"], r["turn_deg"]) for r in s["rows"]]


def test_the_statics_of_the_draws_counts_each_draw_by_what_it_admits():
    """Exact draws of a vertex-to-face row of three are collinear: all
    admitted; the same row with its middle prism 3 mm off the line: none.
    Jittered draws are read from each trial's own seed, as the suite draws them."""
    from mogbench.validation.trials import Trial, trial_seed

    hinges = (Hinge(0.5, 5e-4), Hinge(0.5, 5e-4), Hinge(1.0, 1e-3))
    lay = identical_row(representative(6), "vertex-to-face", 3)
    exact = [Trial("x", i, lay, "frictional", 60.0, trial_seed("x", i, 0), jitter=False) for i in range(3)]
    results = [{"lifted_whole": w} for w in (True, False, True)]
    got = F.chain_statics_of_draws(exact, results, hinges)
    assert got == {"draws": 3, "admitted": 3, "admitted_lifted_whole": 2, "not_admitted": 0,
                   "not_admitted_lifted_whole": 0, "not_a_chain": 0}
    off = [Trial("o", 0, F.offset_row(lay, 3e-3), "frictional", 60.0, 1, jitter=False)]
    assert F.chain_statics_of_draws(off, [{"lifted_whole": True}], hinges)["not_admitted"] == 1
    jittered = [Trial("j", i, lay, "frictional", 60.0, trial_seed("j", i, 0)) for i in range(40)]
    got = F.chain_statics_of_draws(jittered, [{"lifted_whole": True}] * 40, hinges)
    # offsets up to 2 mm against a tolerance of 1.25 mm: some draws of each kind
    assert 0 < got["admitted"] < 40 and got["admitted"] + got["not_admitted"] + got["not_a_chain"] == 40
