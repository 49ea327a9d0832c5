"""``mogbench bench holds``: the physics validation suite of the MuJoCo cell
(issue 11, item 4). Every figure is what the simulation did with one scripted
grasp (rows) or the planner's grasp (planner section).

Sections:
  rows        k identical prisms per polygon family, face-to-face,
              vertex-to-face and vertex-to-vertex, and mixed rows, jittered
              (gaps 0-2 mm, offsets 2 mm / 3 deg) under the paper's sigma_u
  thresholds  a pair squeezed across a cut inclined phi, below and above the
              angle the cell's pair frictions predict, for each object set
  coulomb     squares hanging on the pads at 1.5 and 0.6 times the
              pad-object threshold mass (tests/test_mujoco_friction.py)
  planner     the method's chosen grasps on benchmark scenes (or --from-run)
  folds       vertex-to-face rows of three and four (--k) drawn exactly with
              the second prism just inside and just outside the offsets at
              which the statics of their chain (``chain``) lets them stay
              straight, both sets
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from mogbench.errors import ConfigError
from mogbench.machine import describe_machine

SECTIONS = ("rows", "thresholds", "coulomb", "planner", "folds")
TARGET_WHOLE = 0.90
"""Issue 11: face-to-face and vertex-to-face rows, k <= 3, frictional set."""
TARGET_OFF_TABLE_PER_100 = 1.0
MIXED_ROWS = {"4-3-4": (4, 3, 4), "6-3-6": (6, 3, 6), "random k=3": None}


def _ints(text: str, what: str) -> tuple[int, ...]:
    try:
        return tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise ConfigError(f"{what} must be comma-separated integers, got {text!r}") from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    from mogbench.backends.mujoco.materials import GRIP_FORCE_N
    from mogbench.backends.mujoco.timing import DEFAULT_TIME_MODEL

    p.add_argument("--trials", type=int, default=20, help="trials per row configuration (default 20)")
    p.add_argument("--families", default="3,4,5,6,7,8", help="polygon families by side count (default 3..8)")
    p.add_argument("--k", default="2,3,4", help="prisms per row (default 2,3,4)")
    p.add_argument("--arrangements", default="face-to-face,vertex-to-face,vertex-to-vertex")
    p.add_argument("--object-set", default="frictional", help="frictional | low-friction (rows, coulomb, planner)")
    p.add_argument("--grip-force", type=float, default=GRIP_FORCE_N, help=f"grip force [N] (default {GRIP_FORCE_N:g})")
    p.add_argument("--grip-speed", type=float, default=None,
                   help=f"the gripper's closing speed [m/s], 0.02-0.15 (default {DEFAULT_TIME_MODEL.gripper_close_speed:g})")
    p.add_argument("--materials", type=Path, default=None,
                   help="a materials file overriding the cell's contact pairs and drive (docs/mujoco.md)")
    p.add_argument("--workers", type=int, default=1, help="processes (results do not depend on it)")
    p.add_argument("--seed", type=int, default=0, help="base seed of every trial's generator")
    p.add_argument("--sections", default=",".join(SECTIONS), help=f"subset of {','.join(SECTIONS)}")
    p.add_argument("--no-mixed", action="store_true", help="leave out the mixed rows")
    p.add_argument("--exact", action="store_true",
                   help="rows drawn exactly: no gaps, offsets or control noise (the arrangement's mechanics alone)")
    # default None, resolved to folds.FOLD_MARGIN when the section runs: importing folds here would load
    # MuJoCo into every command's start-up, since every parser is built at start
    p.add_argument("--fold-margin", type=float, default=None,
                   help="folds section: how far inside and outside its admissible offsets the second prism's hinge is put, "
                        "as a share of the interval's half-width (default 0.2, folds.FOLD_MARGIN)")
    p.add_argument("--method", default="mognet", help="planner section: method (default mognet)")
    p.add_argument("--planner-scenes", type=int, default=3, help="planner section: benchmark scenes (default 3)")
    p.add_argument("--planner-attempts", type=int, default=10, help="planner section: attempts per scene (default 10)")
    p.add_argument("--from-run", type=Path, action="append", default=None,
                   help="planner section: read a `mogbench run` results dir (repeat to pool several runs)")
    p.add_argument("--markdown", type=Path, default=None, help="also write the tables as Markdown to this file")
    p.add_argument("--progress", action="store_true", help="print progress on stderr")


@functools.lru_cache(maxsize=None)
def representative(family: int):
    """The object of a family that can make the most rows fit the opening
    with their contacts in the pad band (then the most rows drawn exactly,
    then the lowest id): real size, mass and height, as the set has them."""
    from mogbench.scene.objects import load_object_set

    from .rows import ARRANGEMENTS, identical_row

    specs = [o for o in load_object_set().objects if o.n_sides == family]
    if not specs:
        raise ConfigError(f"--families: the object set has no {family}-sided prism")

    def score(o):
        notes = [identical_row(o, a, k).notes for a in ARRANGEMENTS for k in (2, 3, 4)]
        fits = sum(not any("long" in n or "band" in n for n in ns) for ns in notes)
        return (fits, sum(not ns for ns in notes), -o.id)

    return max(specs, key=score)


def _row_trials(args, families, ks, arrangements):
    from .rows import identical_row, mixed_row
    from .trials import Trial, trial_seed

    layouts, trials = {}, []
    for fam in families:
        spec = representative(fam)
        for arr in arrangements:
            for k in ks:
                lay = identical_row(spec, arr, k)
                layouts[lay.name] = lay
                trials += [Trial(lay.name, i, lay, args.object_set, args.grip_force, trial_seed(lay.name, i, args.seed),
                                 jitter=not args.exact, control_noise=not args.exact) for i in range(args.trials)]
    if not args.no_mixed:
        reps = {f: representative(f) for f in range(3, 9)}
        for name, fams in MIXED_ROWS.items():
            cfg = f"mixed {name}"
            for i in range(args.trials):
                seed = trial_seed(cfg, i, args.seed)
                f = fams or tuple(np.random.default_rng(seed + 1).integers(3, 9, 3))
                lay = mixed_row([reps[int(x)] for x in f], f"mixed {'-'.join(map(str, f))}")
                layouts.setdefault(cfg, lay)
                trials.append(Trial(cfg, i, lay, args.object_set, args.grip_force, seed,
                                    jitter=not args.exact, control_noise=not args.exact))
    return layouts, trials


def row_trial(config: str, index: int, seed: int = 0, object_set: str = "frictional", grip_force: float | None = None,
              exact: bool = False, materials: Path | None = None, grip_speed: float | None = None):
    """Trial ``index`` of the row configuration named ``config`` (as ``bench holds``
    names its rows, e.g. 'vertex-to-face 3-gon k=3'), drawn as the suite draws it,
    in the cell of ``materials`` and closing at ``grip_speed`` (None: the defaults)."""
    from argparse import Namespace
    from dataclasses import replace

    from mogbench.backends.mujoco.materials import GRIP_FORCE_N

    from .rows import ARRANGEMENTS

    if index < 0:
        raise ConfigError(f"--trial must be 0 or more, got {index}")
    args = Namespace(object_set=object_set, grip_force=GRIP_FORCE_N if grip_force is None else grip_force,
                     trials=index + 1, seed=seed, exact=exact, no_mixed=False)
    layouts, trials = _row_trials(args, tuple(range(3, 9)), (2, 3, 4), ARRANGEMENTS)
    if config not in layouts:
        raise ConfigError(f"--row {config!r}: no such row; bench holds names them like "
                          f"{', '.join(repr(n) for n in list(layouts)[:3])} (see its output)")
    t = next(t for t in trials if t.config == config and t.index == index)
    return replace(t, materials=None if materials is None else str(materials), grip_speed=grip_speed)


def _threshold_trials(args):
    """Wedge pairs below and above phi* for both object sets."""
    from .friction import MAX_WEDGE_DEG, wedge_pair, wedge_threshold_deg
    from .trials import Trial, trial_seed

    rows, trials, notes = [], [], []
    for oset in ("frictional", "low-friction"):
        mu = _cell_mu(oset, args.materials)
        phi_star = wedge_threshold_deg(mu["object-object"], mu["pad-object"])
        phi_oo = math.degrees(math.atan(mu["object-object"]))
        # "between" separates phi* from the frictionless-pad threshold atan(mu_oo): it holds only if
        # the pads' friction takes its share, as the statics says it must
        for side, phi in (("below", phi_oo / 2), ("between", (phi_oo + phi_star) / 2), ("above", phi_star + 10.0)):
            cfg = f"wedge {oset} {side}"
            if phi > MAX_WEDGE_DEG:
                notes.append(f"{cfg}: phi = {phi:.1f} deg is steeper than the wedge allows ({MAX_WEDGE_DEG:.1f} deg)")
                continue
            lay = wedge_pair(phi)
            rows.append({"config": cfg, "object_set": oset, "phi_deg": round(phi, 2), "phi_star_deg": round(phi_star, 2),
                         "phi_star_pads_frictionless_deg": round(phi_oo, 2),
                         "mu_model": mu, "predicted": "slips" if side == "above" else "holds"})
            trials += [Trial(cfg, i, lay, oset, args.grip_force, trial_seed(cfg, i, args.seed), jitter=False)
                       for i in range(args.trials)]
    return rows, trials, notes


def _coulomb_trials(args):
    from .friction import DROP_FORCE_N, hanging_squares, push_square
    from .trials import Trial, trial_seed

    mu = _cell_mu(args.object_set, args.materials)
    rows, trials = [], []
    for n in (1, 2):
        for factor in (1.5, 0.6):
            cfg = f"pad-object {n} square(s) {factor:g} x mu*"
            lay = hanging_squares(n, mu["pad-object"], factor)
            rows.append({"config": cfg, "pair": "pad-object", "object_set": args.object_set, "mu_model": mu,
                         "mass_kg": round(lay.masses[0], 4), "grip_force_n": DROP_FORCE_N,
                         "predicted": "holds" if factor >= 1 else "slips"})
            trials += [Trial(cfg, i, lay, args.object_set, DROP_FORCE_N, trial_seed(cfg, i, args.seed), jitter=False)
                       for i in range(args.trials)]
    lay = push_square()
    for factor in (0.6, 1.5):
        cfg = f"object-table square pushed at {factor:g} x mu m g"
        rows.append({"config": cfg, "pair": "object-table", "object_set": args.object_set, "mu_model": mu,
                     "mass_kg": round(lay.masses[0], 4), "grip_force_n": 0.0,
                     "predicted": "holds" if factor < 1 else "slips"})
        trials += [Trial(cfg, i, lay, args.object_set, args.grip_force, trial_seed(cfg, i, args.seed), jitter=False,
                         control_noise=False, push_factor=factor) for i in range(args.trials)]
    return rows, trials


def _cell_friction(object_set: str, materials_file: Path | None = None) -> tuple[dict[str, float], dict[str, float]]:
    """Sliding friction and edge patch [m] of each pair class of the cell as compiled for ``object_set``."""
    from mogbench.backends.mujoco.materials import load_materials, object_material
    from mogbench.backends.mujoco.world import build_world

    from .friction import model_mu, model_patch, wedge_pair
    from .trials import draw_scene

    cell = load_materials(materials_file) if materials_file else None
    model, h = build_world(draw_scene(wedge_pair(20.0), None), object_material(object_set, cell))
    return model_mu(model, h.object_geom_to_id), model_patch(model, h.object_geom_to_id)


def _cell_mu(object_set: str, materials_file: Path | None = None) -> dict[str, float]:
    """Pair frictions of the cell as compiled for ``object_set``."""
    return _cell_friction(object_set, materials_file)[0]


def _cell_hinges(object_set: str, materials_file: Path | None = None):
    """A vertex contact's hinge between two prisms and at a pad (``chain.Hinge``), from the compiled cell."""
    from .chain import Hinge

    mu, patch = _cell_friction(object_set, materials_file)
    return Hinge(mu["object-object"], patch["object-object"]), Hinge(mu["pad-object"], patch["pad-object"])


def _fold_trials(args, families):
    """Both object sets' fold rows (``folds``), their hinges read from the compiled cell."""
    from .folds import FOLD_MARGIN, fold_rows

    hinges = {oset: _cell_hinges(oset, args.materials) for oset in ("frictional", "low-friction")}
    margin = FOLD_MARGIN if args.fold_margin is None else args.fold_margin
    ks = tuple(k for k in _ints(args.k, "--k") if k >= 3)
    return fold_rows({f: representative(f) for f in families}, hinges, args.grip_force, args.seed, margin, ks)


def _summary(results: list[dict]) -> dict:
    n = len(results)
    whole = sum(r["lifted_whole"] for r in results)
    fails = Counter(r["failure"] for r in results if r["failure"] and not r["lifted_whole"])
    mu_used: dict[str, set] = {}
    for r in results:
        for k, v in r["mu_used"].items():
            mu_used.setdefault(k, set()).add(v)
    return {
        "trials": n,
        "lifted_whole": whole,
        "lifted_whole_fraction": round(whole / n, 3) if n else None,
        "mean_delivered": round(float(np.mean([r["delivered"] for r in results])), 3) if n else None,
        "left_table": sum(r["left_table"] for r in results),
        "left_table_by_cause": _causes(r["left_table_by_cause"] for r in results),
        "failures": dict(fails.most_common(3)),
        # which trials to look at: `mogbench explain --row CONFIG --trial N` replays one with its contacts
        "not_lifted_whole": sorted(r["index"] for r in results if not r["lifted_whole"]),
        "mu_used": {k: sorted(v) for k, v in sorted(mu_used.items())},
    }


def _add_chain_statics(rows: list[dict], trials: list, by_cfg: dict[str, list[dict]], args) -> None:
    """To each vertex-to-face row, what the statics of its chain says of its
    draws (``folds.chain_statics_of_draws``), its hinges read from the
    compiled cell of the rows' object set."""
    from .folds import chain_statics_of_draws, row_hinges

    chains = [r for r in rows if r["arrangement"] == "vertex-to-face"]
    if not chains:
        return
    between, pad = _cell_hinges(args.object_set, args.materials)
    by_config: dict[str, list] = {}
    for t in trials:
        by_config.setdefault(t.config, []).append(t)
    for r in chains:
        r["chain_statics"] = chain_statics_of_draws(by_config[r["config"]], by_cfg[r["config"]],
                                                    row_hinges(between, pad, r["k"]))


def _causes(by_cause) -> dict[str, int]:
    """Objects off the table summed by cause over ``trials.off_table_causes`` counts."""
    total: Counter = Counter()
    for c in by_cause:
        total.update(c)
    return dict(sorted(total.items()))


def _per_100(causes: dict[str, int], grasps: int) -> dict[str, float]:
    return {k: round(100 * v / grasps, 2) for k, v in causes.items()} if grasps else {}


def _depths(results: list[dict]) -> dict[str, dict]:
    """Deepest contact penetration at the end of each squeeze, by pair class."""
    by: dict[str, list[float]] = {}
    for r in results:
        for k, v in r["depth_mm"].items():
            by.setdefault(k, []).append(v)
    return {k: {"n": len(v), **{f"p{q}": round(float(np.percentile(v, q)), 3) for q in (50, 90)},
                "max": round(max(v), 3)} for k, v in sorted(by.items())}


def _cone(results: list[dict], ks: list[int]) -> dict:
    """Friction cone usage of the rows' most loaded grip contacts (pad-object and object-object, ``trials.PickProbe``):
    at the end of the squeeze, and at the end of the lift for the rows carried
    whole, split by whether a contact was at the cone's limit, with what
    became of those rows and which friction component took most of the cone."""
    from .friction import AT_CONE_LIMIT, GRIP_PAIRS

    def worst(r: dict, phase: str) -> dict | None:
        by = [u for k, u in r.get("cone", {}).get(phase, {}).items() if k in GRIP_PAIRS]
        return max(by, key=lambda u: u["total"]) if by else None

    squeezed = [w for r in results if (w := worst(r, "squeeze")) is not None]
    carried = [(r, worst(r, "lift")) for r, k in zip(results, ks) if r["lifted"] == k]
    carried = [(r, w) for r, w in carried if w is not None]
    at = [(r, w) for r, w in carried if w["total"] >= AT_CONE_LIMIT]
    below = [(r, w) for r, w in carried if w["total"] < AT_CONE_LIMIT]
    parts = Counter(max(("sliding", "torsional", "rolling"), key=lambda c: w[c]) for _, w in at)
    return {
        "limit": AT_CONE_LIMIT,
        "squeezed_rows": len(squeezed),
        "squeeze_at_limit": sum(w["total"] >= AT_CONE_LIMIT for w in squeezed),
        "carried_whole_rows": len(carried),
        "carried_at_limit": _delivered([r for r, _ in at]),
        "carried_below_limit": _delivered([r for r, _ in below]),
        "at_limit_largest_component": dict(sorted(parts.items())),
        "at_limit_sliding_left_p50": round(float(np.median([w["sliding_left"] for _, w in at])), 3) if at else None,
        "creep_while_carried": _creep([r for r, _ in carried]),
    }


CREEPING_MM_S = 1.0
"""Slip inside the cone faster than this is creep that matters: over the 2-3 s carry it adds up to millimetres,
more than an edge patch is wide (static friction would allow none)."""


def _creep(carried: list[dict]) -> dict:
    """The fastest slip inside the cone while carried to the box, over the rows carried whole, and what
    became of the rows that crept faster than CREEPING_MM_S."""
    v = [r["creep_mm_s"] for r in carried if r.get("creep_mm_s") is not None]
    fast = [r for r in carried if (r.get("creep_mm_s") or 0.0) > CREEPING_MM_S]
    slow = [r for r in carried if r.get("creep_mm_s") is not None and r["creep_mm_s"] <= CREEPING_MM_S]
    if not v:
        return {"rows": 0}
    return {"rows": len(v), "threshold_mm_s": CREEPING_MM_S,
            **{f"p{q}_mm_s": round(float(np.percentile(v, q)), 3) for q in (50, 90)}, "max_mm_s": round(max(v), 3),
            "creeping": _delivered(fast), "not_creeping": _delivered(slow)}


def _delivered(rows: list[dict]) -> dict:
    """How many of these row trials were delivered whole."""
    d = sum(r["lifted_whole"] for r in rows)
    return {"rows": len(rows), "delivered_whole": d, "fraction": round(d / len(rows), 3) if rows else None}


def _speeds(values: list[float]) -> dict:
    if not values:
        return {}
    v = np.asarray(values)
    return {"n": len(v), **{f"p{q}": round(float(np.percentile(v, q)), 4) for q in (50, 90, 99)},
            "max": round(float(v.max()), 4)}


def run_bench(args: argparse.Namespace) -> dict:
    from .rows import ARRANGEMENTS
    from .trials import run_trials

    sections = tuple(s.strip() for s in args.sections.split(",") if s.strip())
    bad = [s for s in sections if s not in SECTIONS]
    if bad:
        raise ConfigError(f"--sections: unknown {bad}; choose from {', '.join(SECTIONS)}")
    families, ks = _ints(args.families, "--families"), _ints(args.k, "--k")
    arrangements = tuple(a.strip() for a in args.arrangements.split(",") if a.strip())
    if args.trials < 1 or args.workers < 1:
        raise ConfigError("--trials and --workers must be at least 1")
    if any(not 3 <= f <= 8 for f in families):
        raise ConfigError(f"--families: side counts must be 3..8, got {families}")
    if any(k < 2 for k in ks):
        raise ConfigError(f"--k: rows need at least 2 prisms, got {ks}")
    if any(a not in ARRANGEMENTS for a in arrangements):
        raise ConfigError(f"--arrangements: choose from {', '.join(ARRANGEMENTS)}")
    from mogbench.backends.mujoco.materials import object_material

    from mogbench.backends.mujoco.materials import load_materials

    object_material(args.object_set, load_materials(args.materials) if args.materials else None)  # refuse bad input first
    from mogbench.backends.mujoco.gripper_control import GripperRequest
    from mogbench.backends.mujoco.timing import DEFAULT_TIME_MODEL

    grip_speed = DEFAULT_TIME_MODEL.gripper_close_speed if args.grip_speed is None else args.grip_speed
    GripperRequest.make(0.0, grip_speed, args.grip_force)  # a setting outside the 2F-85's ranges, before simulating

    t0, c0 = time.perf_counter(), time.process_time()
    figures: dict = {"object_set": args.object_set, "grip_force_n": args.grip_force, "grip_speed_m_s": grip_speed,
                     "trials_per_row": args.trials,
                     "seed": args.seed, "rows_drawn": "exactly" if args.exact else "jittered"}
    trials, parts = [], {}
    if "rows" in sections:
        layouts, tr = _row_trials(args, families, ks, arrangements)
        parts["rows"] = layouts
        trials += tr
    if "thresholds" in sections:
        rows, tr, notes = _threshold_trials(args)
        parts["thresholds"] = (rows, notes)
        trials += tr
    if "coulomb" in sections:
        rows, tr = _coulomb_trials(args)
        parts["coulomb"] = rows
        trials += tr
    if "folds" in sections:
        rows, tr = _fold_trials(args, families)
        parts["folds"] = rows
        trials += tr
    progress = None
    if args.progress:
        def progress(done: int, total: int) -> None:
            print(f"\r  {done}/{total} trials", end="" if done < total else "\n", file=sys.stderr, flush=True)
    if args.materials or args.grip_speed is not None:
        from dataclasses import replace

        trials = [replace(t, materials=str(args.materials) if args.materials else None, grip_speed=args.grip_speed)
                  for t in trials]
    results = run_trials(trials, args.workers, progress)
    by_cfg: dict[str, list[dict]] = {}
    for r in results:
        by_cfg.setdefault(r["config"], []).append(r)

    if "rows" in parts:
        figures["rows"] = [
            {"config": name, "arrangement": lay.arrangement, "k": lay.k, "object_ids": list(lay.object_ids),
             "notes": list(lay.notes), **_summary(by_cfg[name])}
            for name, lay in parts["rows"].items()
        ]
        _add_chain_statics(figures["rows"], [t for t in trials if t.config in parts["rows"]], by_cfg, args)
    for key in ("thresholds", "coulomb"):
        if key in parts:
            rows = parts[key][0] if key == "thresholds" else parts[key]
            out = []
            for row in rows:
                s = _summary(by_cfg[row["config"]])
                held = s["lifted_whole"]
                agree = held if row["predicted"] == "holds" else s["trials"] - held
                out.append({**row, **s, "agrees_with_prediction": round(agree / s["trials"], 3)})
            figures[key] = out
            if key == "thresholds":
                figures["threshold_notes"] = parts[key][1]
    if "coulomb" in parts:
        figures["coulomb_notes"] = ["object-object: see thresholds (the wedge pair)",
                                    "object-table: no pick cycle crosses its threshold, so the square is pushed "
                                    "along the table at its centre of mass, in a direction drawn per trial; "
                                    "'lifted whole' there means held in place (moved < 5 mm)"]
    row_results = [r for name in parts.get("rows", {}) for r in by_cfg[name]]
    grasps = len(row_results)
    off = sum(r["left_table"] for r in row_results)
    figures["rows_left_table_per_100_grasps"] = round(100 * off / grasps, 2) if grasps else None
    causes = _causes(r["left_table_by_cause"] for r in row_results)
    figures["rows_left_table_per_100_grasps_by_cause"] = _per_100(causes, grasps)
    figures["rows_contact_depth_mm"] = _depths(row_results)
    figures["rows_peak_speed_closing_m_s"] = _speeds([r["peak_speed_m_s"] for r in row_results])
    row_ks = [lay.k for name, lay in parts.get("rows", {}).items() for _ in by_cfg[name]]
    figures["rows_friction_cone"] = _cone(row_results, row_ks)

    if "folds" in parts:
        from .folds import summarise

        figures["folds"] = summarise(parts["folds"], by_cfg)
    if "planner" in sections:
        figures["planner"] = _planner_section(args)
    figures["targets"] = _targets(figures)
    figures["wall_s"] = round(time.perf_counter() - t0, 1)
    figures["cpu_s_main_process"] = round(time.process_time() - c0, 1)
    figures["trials_run"] = len(results)
    figures["machine"] = describe_machine()
    if args.markdown is not None:
        from mogbench.io import write_text_atomic

        from .report import markdown

        write_text_atomic(args.markdown, markdown(figures))
    if args.json:
        return figures
    from .report import text_lines

    return text_lines(figures)


def _planner_section(args) -> dict:
    from .planner import from_runs, histograms, live

    if args.from_run:
        attempts = from_runs(args.from_run)
        basis = f"episodes in {', '.join(map(str, args.from_run))}: observed state, commanded grasp"
    else:
        if args.planner_scenes < 1 or args.planner_attempts < 1:
            raise ConfigError("--planner-scenes and --planner-attempts must be at least 1")
        attempts = live(args.method, list(range(args.planner_scenes)), args.planner_attempts, args.object_set,
                        args.materials, args.grip_force, args.grip_speed)
        basis = (f"{args.method} on benchmark scenes 0..{args.planner_scenes - 1}, first {args.planner_attempts} "
                 "attempts each: true state, executed grasp")
    off = sum(a.left_table for a in attempts)
    speeds = [a.peak_speed_m_s for a in attempts if a.peak_speed_m_s is not None]
    return {"basis": basis, **histograms(attempts),
            "left_table_per_100_grasps": round(100 * off / len(attempts), 2) if attempts else None,
            "left_table_per_100_grasps_by_cause": _per_100(_causes(a.left_table_by_cause for a in attempts),
                                                           len(attempts)),
            "peak_speed_closing_m_s": _speeds(speeds)}


def _targets(f: dict) -> dict:
    out = {}
    if "rows" in f and f["object_set"] == "frictional":
        sel = [r for r in f["rows"] if r["arrangement"] in ("face-to-face", "vertex-to-face") and r["k"] <= 3]
        below = [r["config"] for r in sel if r["lifted_whole_fraction"] < TARGET_WHOLE]
        out["face/vertex-to-face k<=3 lifted whole >= 90 %"] = {
            "met": not below and bool(sel), "rows": len(sel), "below_target": below}
    for key, val in (("rows", f.get("rows_left_table_per_100_grasps")),
                     ("planner", (f.get("planner") or {}).get("left_table_per_100_grasps"))):
        if val is not None:
            out[f"{key}: off the table per 100 grasps <= 1"] = {"met": val <= TARGET_OFF_TABLE_PER_100, "value": val}
    return out
