"""The ``folds`` section of ``bench holds``: does a row fold where the
statics of its chain says it must?

Each family's vertex-to-face rows of three and four (``rows.identical_row``)
are drawn exactly (no gaps, offsets or control noise), and the second prism
is moved across the closing axis, along w, so that its vertex (hinge 1)
stands just inside and just outside the offsets at which the chain can stay
straight (``chain.admissible_offsets``, with the hinges' friction and edge
patches read from the compiled cell): 1 - FOLD_MARGIN and 1 + FOLD_MARGIN
times the distance from the admissible interval's centre to each of its ends. A row whose chain
cannot stay straight at any offset (inclined beyond the friction angle) is
drawn as it is. What the cell did is read from the squeeze: the largest turn
of any prism about the vertical (``trials.PickProbe``); the row folded if it
exceeds FOLD_TURN_DEG. Both object sets, one grasp per offset (the draw has
nothing random in it).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mogbench.errors import ConfigError

from .chain import Hinge, admissible_offsets, chain_pins, fold_margin, inclination_deg
from .rows import RowLayout, identical_row, place
from .trials import Trial, draw_offsets, trial_seed

FOLD_MARGIN = 0.2
"""Where hinge 1 is put: (1 -/+ FOLD_MARGIN) of the way from the
admissible interval's centre to its ends, a fifth inside and a fifth outside
(``bench holds --fold-margin``)."""
FOLD_TURN_DEG = 2.0
"""A straight row's prisms turn by at most 0.6 deg over the squeeze, a folded
row's by 5.9-153 deg (measured on these rows of three and four, 2026-12-24):
three times the one, a third of the least of the other."""


MOVED = 1
"""The prism moved, and so the hinge: the second prism's vertex, the first
hinge free to move (the first prism lies on its pad)."""
FOLD_KS = (3, 4)
"""Rows of two have no hinge free to move across the axis: their one link hangs between the pads' friction."""


def row_hinges(between: Hinge, pad: Hinge, k: int) -> tuple[Hinge, ...]:
    """The hinges of a vertex-to-face row of k: k - 1 between prisms, then the pad's."""
    return (between,) * (k - 1) + (pad,)


def offset_row(layout: RowLayout, offset_m: float) -> RowLayout:
    """``layout`` with its second prism moved ``offset_m`` along w."""
    if layout.k < 3:
        raise ConfigError(f"{layout.name}: a fold row has three or more prisms, got {layout.k}")
    w = list(layout.w)
    w[MOVED] += offset_m
    return dataclasses.replace(layout, name=f"{layout.name} prism {MOVED} {1000 * offset_m:+.3f} mm", w=tuple(w))


def check_margin(margin: float) -> None:
    if not 0 < margin < 1:
        raise ConfigError(f"--fold-margin must lie strictly between 0 and 1, got {margin!r}")


def fold_offsets(interval: tuple[float, float] | None, margin: float = FOLD_MARGIN) -> list[tuple[float, str]]:
    """(offset, predicted) pairs to draw for an admissible interval."""
    check_margin(margin)
    if interval is None:
        return [(0.0, "folds")]
    centre, half = (interval[0] + interval[1]) / 2, (interval[1] - interval[0]) / 2
    return [(centre + s * f * half, "straight" if f < 1 else "folds") for f in (1 - margin, 1 + margin) for s in (-1, 1)]


def fold_rows(specs: dict[int, object], hinges: dict[str, tuple[Hinge, Hinge]], grip_force: float,
              seed: int, margin: float = FOLD_MARGIN, ks: tuple[int, ...] = FOLD_KS) -> tuple[list[dict], list[Trial]]:
    """The rows to draw and their trials: ``specs`` maps a family to its
    representative object, ``hinges`` an object set to its hinges between
    prisms and at the pad."""
    check_margin(margin)  # before any statics
    rows, trials = [], []
    for oset, (between, pad) in hinges.items():
        for k in ks:
            hs = row_hinges(between, pad, k)
            for fam, spec in specs.items():
                base = identical_row(spec, "vertex-to-face", k)
                pins = chain_pins(place(base, [0.0] * (k - 1)))
                interval = admissible_offsets(pins, hs, MOVED)
                for offset, predicted in fold_offsets(interval, margin):
                    lay = offset_row(base, offset)
                    chain_pins(place(lay, [0.0] * (k - 1)))  # still vertex-to-face contacts only, or refuse
                    cfg = f"fold {oset} {lay.name}"
                    rows.append({
                        "config": cfg, "object_set": oset, "family": fam, "k": k, "object_id": spec.id,
                        "chain_inclination_deg": round(inclination_deg(pins), 2),
                        "link_lengths_mm": np.round(1000 * np.diff(pins[:, 0]), 2).tolist(),
                        "hinges": [{"mu": h.mu, "patch_mm": round(1000 * h.patch_m, 4)} for h in hs],
                        "admissible_offset_mm": None if interval is None else [round(1000 * x, 4) for x in interval],
                        "offset_mm": round(1000 * offset, 4), "margin": margin, "predicted": predicted})
                    trials.append(Trial(cfg, 0, lay, oset, grip_force, trial_seed(cfg, 0, seed), jitter=False,
                                        control_noise=False))
    return rows, trials


def summarise(rows: list[dict], by_cfg: dict[str, list[dict]]) -> dict:
    """Each fold row with what the cell did, and how often it agreed with the statics."""
    out = []
    for row in rows:
        r = by_cfg[row["config"]][0]
        turn = r["turn_deg"]
        folded = turn is not None and turn > FOLD_TURN_DEG
        out.append({**row, "turn_deg": turn, "folded": folded,
                    "agrees": folded == (row["predicted"] == "folds"),
                    "lifted_whole": r["lifted_whole"], "failure": r["failure"]})
    by_k = {str(k): {"agree": sum(r["agrees"] for r in out if r["k"] == k), "trials": sum(r["k"] == k for r in out)}
            for k in sorted({r["k"] for r in out})}
    return {"fold_turn_deg": FOLD_TURN_DEG, "fold_margin": rows[0]["margin"] if rows else None, "rows": out,
            "agree": sum(r["agrees"] for r in out), "trials": len(out), "by_k": by_k}


def chain_statics_of_draws(trials: list[Trial], results: list[dict], hinges: tuple[Hinge, ...]) -> dict:
    """The statics on the jittered draws of a vertex-to-face row:
    each trial's row as drawn (``trials.draw_offsets`` from its seed), its
    gaps closed, its offsets and yaws kept, the control noise left out (it
    turns the jaws, not the row's hinges), every contact normal taken along
    the closing axis (the yaws tilt them by up to 3 deg, a first-order
    approximation of ``chain``'s); how many draws the chain admits
    straight and how often each kind was lifted whole. A draw whose
    neighbours no longer meet vertex to face is counted apart."""
    admitted, refused, other = [], [], 0
    for t, r in zip(trials, results):
        _, dw, dyaw = draw_offsets(t.layout.k, np.random.default_rng(t.seed) if t.jitter else None)
        try:
            pins = chain_pins(place(t.layout, [0.0] * (t.layout.k - 1), dw, dyaw))
        except ConfigError:
            other += 1
            continue
        (admitted if fold_margin(pins, hinges) >= 0 else refused).append(r["lifted_whole"])
    return {"draws": len(trials), "admitted": len(admitted), "admitted_lifted_whole": sum(admitted),
            "not_admitted": len(refused), "not_admitted_lifted_whole": sum(refused), "not_a_chain": other}
