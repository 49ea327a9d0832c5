"""An audit of the necessary conditions against physics
(``python -m mogbench audit conditions``).

A necessary condition that rejects a grasp which physically held a group is
not necessary. So grasps are drawn at random -- not only ones the conditions
admit -- over the collection scenes (``generate_scene`` with seeds from
``learning.collect.FIRST_COLLECTION_SEED`` up, the same draw as the
``random`` collection policy: a random multi-object group, a random
collision-free candidate of it), each executed once in the cell
(``Backend.execute``) under the paper's noise. For every grasp, both
readings of the conditions (``PlannerConfig.conditions``) are evaluated at
the *executed* grasp (commanded + control noise) on the *true* state before
it, at the object set's friction, for

* the drawn group g: is it admitted, and did physics deliver all of it
  (g a subset of the objects that reached the box)?
* the delivered set G, when it holds two or more objects: a reading that
  rejects G is a false rejection, listed with its scene, sample and grasp.

Sample s uses scene seed first_seed + s // GRASPS_PER_SCENE, reset to the
scene's initial state, and draws everything (observation and control noise,
group, grasp) from SeedSequence([scene seed, AUDIT_CODE, s]): each sample is
a pure function of its index, so any executor gives the same audit, and a
rerun into the same directory resumes from the finished scenes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from mogbench.errors import ConfigError, ResultsError
from mogbench.planning.config import CONDITIONS, PlannerConfig

AUDIT_SCHEMA = "mogbench.audit-conditions/1"
AUDIT_CODE = 12
"""Separates the audit's random streams from collection's (policy codes 1, 2)."""
GRASPS_PER_SCENE = 5
"""Samples drawn from one scene's initial state (the scene is generated once)."""
BAND_BINS = (0.0, 0.25, 0.5, 0.75, 1.0)
MARGIN_BINS_MM = (-math.inf, -20.0, -10.0, 0.0, 10.0, 20.0, math.inf)


@dataclass(frozen=True)
class AuditTask:
    scene_seed: int
    samples: tuple[int, ...]
    object_set: str = "frictional"
    mu: float = 0.5
    backend: str = "mujoco"

    def key(self) -> dict:
        return {"schema": AUDIT_SCHEMA, "scene_seed": self.scene_seed, "samples": list(self.samples),
                "object_set": self.object_set, "mu": self.mu, "backend": self.backend}


def readings_at(state, group: tuple[int, ...], grasp: np.ndarray, mu: float) -> dict:
    """Both readings' verdict on ``group`` at one grasp: per reading admitted,
    h*_f [m] and h_0 - h*_f [m]; and the group's per-object A_i(0) > 0 and
    in-band area fraction (reading-independent)."""
    from mogbench.geometry.jaws import band_area_fractions, to_grasp_frame
    from mogbench.planning.necessary_conds import condition_terms, group_h_star, group_vertices

    cfg = PlannerConfig(mu=mu)
    v = group_vertices(state, group).transpose(1, 0, 2)  # (V, n_o, 2)
    u, w = to_grasp_frame(v, grasp[0], grasp[1], grasp[2])
    in_s, h0 = condition_terms(u, w, cfg.gripper)
    out = {"in_s": in_s.tolist(), "h0": float(h0),
           "band_fraction": band_area_fractions(u, w, cfg.gripper.pad_width).tolist()}
    for reading in CONDITIONS:
        h_star = group_h_star(state, group, replace(cfg, conditions=reading))
        out[reading] = {"admitted": bool(in_s.all() and h0 >= h_star), "h_star": h_star,
                        "margin": float(h0 - h_star)}
    return out


def reset_sample(backend, scene, scene_seed: int, sample: int) -> np.random.Generator:
    """Reset ``backend`` to sample ``sample``'s world (the scene's initial
    state under that sample's own noise); returns the sample's draw
    generator. The audit's run and its explanations both start here."""
    ss_world, ss_draw = np.random.SeedSequence([scene_seed, AUDIT_CODE, sample]).spawn(2)
    backend.reset(scene, np.random.default_rng(ss_world))
    return np.random.default_rng(ss_draw)


def arrangement(state, group: tuple[int, ...], grasp: np.ndarray, mu: float, conditions: str) -> dict:
    """How ``group`` lies between the jaws at ``grasp``, the facts that tell
    why a diameter condition rejected a set that held: ``u_overlap``, the
    largest overlap of two objects' in-band extents along the closing axis
    as a fraction of the shorter one (0: a row in series, as h_0 >= sum
    d*_f assumes; > 0: partly side by side across the pad band), and
    ``short``, the objects whose in-band extent is below their own d*_f
    (only a corner reaches into the band)."""
    from mogbench.geometry.jaws import band_extents, to_grasp_frame
    from mogbench.geometry.diameter import min_final_diameter_memo
    from mogbench.planning.necessary_conds import group_vertices

    cfg = PlannerConfig(mu=mu)
    v = group_vertices(state, group).transpose(1, 0, 2)
    u, w = to_grasp_frame(v, grasp[0], grasp[1], grasp[2])
    lo, hi = band_extents(u, w, cfg.gripper.pad_width / 2)
    best = 0.0
    for a in range(len(group)):
        for b in range(a + 1, len(group)):
            shorter = min(hi[a] - lo[a], hi[b] - lo[b])
            if shorter > 0:
                best = max(best, max(0.0, min(hi[a], hi[b]) - max(lo[a], lo[b])) / shorter)
    d_star = [min_final_diameter_memo(state.by_id(i).vertices, mu, cfg.n_contact_samples, conditions) for i in group]
    short = [int(i) for i, l, h, d in zip(group, lo, hi, d_star) if h - l < d]
    return {"u_overlap": round(float(best), 3), "short": short}


def explain_false_rejections(report: dict, backend_name: str = "mujoco") -> None:
    """Adds its arrangement (``arrangement``, at the true state before the
    grasp, rebuilt by the sample's own reset) to every false rejection of
    ``report``, and a count per cause to each reading: ``infinite d*_f``
    (an object of the set has no stable pair, paper reading), ``side by
    side`` (u_overlap >= 0.1), ``corner in band`` (else an object's in-band
    extent below its d*_f), ``staggered`` (else 0 < u_overlap < 0.1),
    ``other``."""
    from mogbench.backends.base import Uncertainty
    from mogbench.harness.backends import make_backend
    from mogbench.scene.generate import generate_scene

    backend = None  # built only if there is a false rejection to explain
    truths: dict[tuple[int, int], object] = {}
    try:
        for reading, r in report["readings"].items():
            causes = {"infinite d*_f": 0, "side by side": 0, "corner in band": 0, "staggered": 0, "other": 0}
            for f in r["false_rejection_list"]:
                key = (f["scene_seed"], f["sample"])
                if key not in truths:
                    if backend is None:
                        backend = make_backend(backend_name, report["object_set"], Uncertainty(), perception=False)
                    reset_sample(backend, generate_scene(f["scene_seed"]), *key)
                    truths[key] = backend.true_state()
                a = arrangement(truths[key], tuple(f["delivered"]), np.array(f["executed"]), report["mu"], reading)
                cause = ("infinite d*_f" if f["h_star_mm"] is None else "side by side" if a["u_overlap"] >= 0.1
                         else "corner in band" if a["short"] else "staggered" if a["u_overlap"] > 0 else "other")
                f.update(a, cause=cause)
                causes[cause] += 1
            r["false_rejection_causes"] = causes
    finally:
        if backend is not None:
            backend.close()


def run_scene(task: AuditTask) -> dict:
    """The samples of one scene: {"key", "samples": [...], "seconds"}."""
    from mogbench.grasp import Grasp
    from mogbench.harness.backends import make_backend
    from mogbench.learning.collect import ChunkTask, choose_grasp
    from mogbench.planning.groups import create_obj_groups
    from mogbench.scene.generate import generate_scene

    from mogbench.backends.base import Uncertainty

    t0 = time.perf_counter()
    scene = generate_scene(task.scene_seed)
    draw = ChunkTask("random", task.scene_seed)  # collection's random policy: group, then candidate
    backend = make_backend(task.backend, task.object_set, Uncertainty(), perception=False)
    if not hasattr(backend, "true_state"):
        raise ConfigError(f"backend {task.backend!r} cannot report the true state the audit needs")
    rows = []
    try:
        for s in task.samples:
            rng = reset_sample(backend, scene, task.scene_seed, s)
            observed = backend.observe().state
            groups = [g for g in create_obj_groups(observed, draw.config.gripper, draw.config.max_group_size)
                      if len(g) >= 2]
            chosen = choose_grasp(observed, [groups[i] for i in rng.permutation(len(groups))], draw, rng)
            row: dict = {"sample": s, "scene_seed": task.scene_seed}
            if chosen is None:
                rows.append({**row, "grasp": None})
                continue
            group, grasp, _, _ = chosen
            truth = backend.true_state()
            outcome = backend.execute(Grasp(*map(float, grasp)))
            ex = outcome.executed or outcome.commanded
            executed = np.array([ex.x, ex.y, ex.theta], dtype=float)
            delivered = tuple(sorted(outcome.in_box))
            row.update({"group": list(group), "grasp": [float(x) for x in grasp], "executed": executed.tolist(),
                        "delivered": list(delivered), "failure": outcome.failure,
                        "drawn": readings_at(truth, tuple(group), executed, task.mu)})
            if len(delivered) >= 2:
                row["delivered_set"] = readings_at(truth, delivered, executed, task.mu)
            rows.append(row)
    finally:
        backend.close()
    return {"key": task.key(), "samples": rows, "seconds": time.perf_counter() - t0}


def plan_tasks(n_samples: int, object_set: str, mu: float, first_seed: int, backend: str) -> list[AuditTask]:
    by_scene: dict[int, list[int]] = {}
    for s in range(n_samples):
        by_scene.setdefault(first_seed + s // GRASPS_PER_SCENE, []).append(s)
    return [AuditTask(seed, tuple(ss), object_set, mu, backend) for seed, ss in by_scene.items()]


def _chunk_path(out: Path, seed: int) -> Path:
    return out / "scenes" / f"scene_{seed:06d}.json"


def run_audit(n_samples: int, out: Path, workers: int = 1, executor: str = "auto", object_set: str = "frictional",
              mu: float | None = None, first_seed: int | None = None, backend: str = "mujoco",
              progress: Callable[[str], None] = print) -> dict:
    """Run (or resume) the audit into ``out``; returns the report (also ``out/audit.json``)."""
    import json

    from mogbench.harness.executors import run_tasks_indexed
    from mogbench.io import write_json_atomic
    from mogbench.learning.collect import FIRST_COLLECTION_SEED

    if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples < 1:
        raise ConfigError(f"--samples must be a positive integer, got {n_samples!r}")
    from mogbench.backends.mujoco.materials import object_material

    mu = object_material(object_set).mu if mu is None else float(mu)
    if not (math.isfinite(mu) and mu >= 0):
        raise ConfigError(f"--mu must be a finite number >= 0, got {mu!r}")
    first_seed = FIRST_COLLECTION_SEED if first_seed is None else first_seed
    out = Path(out)
    tasks = plan_tasks(n_samples, object_set, mu, first_seed, backend)
    for t in tasks:  # refuses split seeds like collection does
        from mogbench.learning.collect import ChunkTask

        ChunkTask("random", t.scene_seed)
    done: dict[int, list[dict]] = {}
    for t in tasks:
        p = _chunk_path(out, t.scene_seed)
        if p.is_file():
            try:
                doc = json.loads(p.read_text())
            except (OSError, ValueError):
                raise ResultsError(f"{p}: unreadable audit chunk; delete it to run that scene again") from None
            if doc.get("key") == t.key():
                done[t.scene_seed] = doc["samples"]
    todo = [t for t in tasks if t.scene_seed not in done]
    if done:
        progress(f"[audit] resuming: {len(done)} of {len(tasks)} scenes already in {out / 'scenes'}")
    t0 = time.perf_counter()
    n_run = 0
    for _, res in run_tasks_indexed(run_scene, todo, workers, executor, None):
        seed = res["key"]["scene_seed"]
        write_json_atomic(_chunk_path(out, seed), res)
        done[seed] = res["samples"]
        n_run += len(res["samples"])
        el = time.perf_counter() - t0
        progress(f"[audit] scene {seed}: {len(res['samples'])} samples; {sum(map(len, done.values()))}/{n_samples}, "
                 f"{el:.0f} s elapsed, {n_run / el:.2f} samples/s")
    wall = time.perf_counter() - t0
    rows = [r for t in tasks for r in done[t.scene_seed]]
    report = summarise(rows)
    report.update({"schema": AUDIT_SCHEMA, "object_set": object_set, "mu": mu, "first_seed": first_seed,
                   "grasps_per_scene": GRASPS_PER_SCENE, "backend": backend,
                   "samples_run_now": n_run, "wall_s_now": round(wall, 1),
                   "samples_per_s_now": round(n_run / wall, 3) if n_run and wall > 0 else None})
    explain_false_rejections(report, backend)
    write_json_atomic(out / "audit.json", report)
    return report


def _bins(values: Sequence[float], counts: Sequence[int], edges: Sequence[float], scale: float = 1.0) -> list[dict]:
    v, c = np.asarray(values, dtype=float) * scale, np.asarray(counts, dtype=float)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        last = hi == edges[-1]
        m = (v >= lo) & ((v <= hi) if last else (v < hi))
        out.append({"bin": [lo, hi], "n": int(m.sum()),
                    "mean_delivered": round(float(c[m].mean()), 3) if m.any() else None,
                    "delivered_ge2": int((c[m] >= 2).sum())})
    return out


def summarise(rows: Sequence[dict]) -> dict:
    """The audit's figures from its per-sample rows."""
    executed = [r for r in rows if r.get("grasp") is not None]
    multi = [r for r in executed if "delivered_set" in r]
    rep: dict = {"n_samples": len(rows), "n_executed": len(executed), "n_delivered_ge2": len(multi),
                 "delivered_histogram": np.bincount([len(r["delivered"]) for r in executed], minlength=5).tolist()
                 if executed else [], "readings": {}}
    got = [len(set(r["delivered"]) & set(r["group"])) for r in executed]
    for reading in CONDITIONS:
        false_rej = []
        for r in multi:
            d = r["delivered_set"]
            if not d[reading]["admitted"]:
                why = "area" if not all(d["in_s"]) else "diameter"
                false_rej.append({"sample": r["sample"], "scene_seed": r["scene_seed"], "delivered": r["delivered"],
                                  "executed": [round(x, 5) for x in r["executed"]], "reason": why,
                                  "h0_mm": round(1e3 * d["h0"], 2),
                                  "h_star_mm": round(1e3 * d[reading]["h_star"], 2)
                                  if math.isfinite(d[reading]["h_star"]) else None})
        admitted = [r for r in executed if r["drawn"][reading]["admitted"]]
        confirmed = [r for r in admitted if set(r["group"]) <= set(r["delivered"])]
        margins = [r["drawn"][reading]["margin"] for r in executed]
        rep["readings"][reading] = {
            "false_rejections": len(false_rej),
            "false_rejection_rate": round(len(false_rej) / len(multi), 4) if multi else None,
            "drawn_groups_admitted": len(admitted),
            "admitted_confirmed": len(confirmed),
            "precision": round(len(confirmed) / len(admitted), 4) if admitted else None,
            "delivered_vs_margin_mm": _bins(margins, got, MARGIN_BINS_MM, 1e3),
            "false_rejection_list": false_rej,
        }
    band = [min(r["drawn"]["band_fraction"]) for r in executed]
    rep["delivered_vs_band_fraction"] = _bins(band, got, BAND_BINS)
    return rep


def audit_markdown(rep: dict) -> str:
    """The report as Markdown tables for docs/planning.md."""
    lines = [f"{rep['n_samples']} random grasps ({rep['n_executed']} executed), "
             f"{rep['n_delivered_ge2']} delivered two or more objects; delivered-count histogram "
             f"{rep['delivered_histogram']}; object set {rep['object_set']}, conditions at mu = {rep['mu']:g}.", "",
             "| reading | false rejections (of grasps delivering >= 2) | drawn groups admitted | "
             "of those, delivered whole (precision) |", "|---|---|---|---|"]
    for reading, r in rep["readings"].items():
        fr = r["false_rejection_rate"]
        pr = r["precision"]
        lines.append(f"| {reading} | {r['false_rejections']} ({'n/a' if fr is None else f'{100 * fr:.1f} %'}) | "
                     f"{r['drawn_groups_admitted']} | {r['admitted_confirmed']} "
                     f"({'n/a' if pr is None else f'{100 * pr:.1f} %'}) |")
    lines += ["", "Objects of the drawn group delivered, against the smallest in-band area fraction of its objects:",
              "", "| in-band fraction | grasps | mean delivered | delivered >= 2 |", "|---|---|---|---|"]
    for b in rep["delivered_vs_band_fraction"]:
        lines.append(f"| {b['bin'][0]:.2f}-{b['bin'][1]:.2f} | {b['n']} | {b['mean_delivered']} | {b['delivered_ge2']} |")
    for reading, r in rep["readings"].items():
        lines += ["", f"Against h_0 - h*_f ({reading}) [mm]:", "",
                  "| h_0 - h*_f [mm] | grasps | mean delivered | delivered >= 2 |", "|---|---|---|---|"]
        for b in r["delivered_vs_margin_mm"]:
            lines.append(f"| {b['bin'][0]:g} to {b['bin'][1]:g} | {b['n']} | {b['mean_delivered']} | "
                         f"{b['delivered_ge2']} |")
        if r["false_rejection_list"]:
            causes = r.get("false_rejection_causes") or {}
            lines += ["", f"False rejections ({reading}), by cause: "
                      + ", ".join(f"{k} {v}" for k, v in causes.items()) + ":", ""]
            lines += [f"- sample {f['sample']} (scene seed {f['scene_seed']}), executed grasp {f['executed']}: "
                      f"delivered {f['delivered']}, rejected by {f['reason']} (h_0 {f['h0_mm']} mm, "
                      f"h*_f {'inf' if f['h_star_mm'] is None else f['h_star_mm']} mm)"
                      + (f"; {f['cause']}, u-overlap {f['u_overlap']:.2f}" if "cause" in f else "")
                      for f in r["false_rejection_list"][:50]]
    return "\n".join(lines)
