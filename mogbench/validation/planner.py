"""The grasps a planner chose on the benchmark scenes: objects delivered
against group size and against how much of the group lies in the pad band.

Attempts come from episode files of ``python -m mogbench run`` (``--from-run``:
the planner's observed state and commanded grasp), or from a few attempts
per scene run here through the harness's own ``declutter`` loop (the true
state before each attempt and the executed grasp, plus the closing speed).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mogbench.backends.mujoco.materials import GRIP_FORCE_N
from mogbench.errors import ResultsError
from mogbench.geometry.jaws import in_band_area_fraction
from mogbench.gripper import ROBOTIQ_2F85

from .trials import off_table_causes

BAND_BINS = (0.0, 0.25, 0.5, 0.75, 1.0 + 1e-9)


@dataclass(frozen=True)
class PlannedAttempt:
    group_size: int
    delivered: int
    min_in_band: float
    """Smallest in-band area fraction among the group's objects."""
    left_table: int
    peak_speed_m_s: float | None
    left_table_by_cause: dict[str, int]
    """``trials.off_table_causes``: from the table / dropped while carried."""


def _attempt(group: list[int], outlines: dict[int, np.ndarray], grasp, outcome: dict,
             peak: float | None, where: str) -> PlannedAttempt:
    missing = [g for g in group if g not in outlines]
    if missing:
        raise ResultsError(f"{where}: group objects {missing} are not in the attempt's state")
    frac = in_band_area_fraction([outlines[g] for g in group], grasp, ROBOTIQ_2F85.pad_width)
    left = outcome.get("left_table", ())
    return PlannedAttempt(len(group), len(set(outcome.get("in_box", ()))), float(frac.min()) if len(frac) else 0.0,
                          len(left), peak, off_table_causes(left, outcome.get("extra")))


def from_runs(run_dirs: list[Path]) -> list[PlannedAttempt]:
    """Executed attempts of every episode of every run in ``run_dirs``."""
    return [a for d in run_dirs for a in from_run(d)]


def from_run(run_dir: Path) -> list[PlannedAttempt]:
    """Executed attempts of every episode file under ``run_dir/episodes``."""
    files = sorted(Path(run_dir).glob("episodes/*.json"))
    if not files:
        raise ResultsError(f"{run_dir}: no episode files (episodes/*.json); is it a `mogbench run` results directory?")
    out = []
    for f in files:
        try:
            doc = json.loads(f.read_text())
            attempts = doc["record"]["attempts"]
        except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
            raise ResultsError(f"{f}: not an episode document ({e})") from None
        for a in attempts:
            if a.get("grasp") is None or a.get("outcome") is None:
                continue
            group = (a.get("plan") or {}).get("group")
            if group is None:
                raise ResultsError(f"{f}: attempt {a.get('index')} has no plan.group")
            outlines = {o["id"]: np.asarray(o["vertices"], float) for o in a["observed"]}
            g = a["grasp"]
            o = a["outcome"]
            peak = o.get("peak_object_speed_closing_m_s", (o.get("extra") or {}).get("peak_object_speed_closing_m_s"))
            out.append(_attempt(group, outlines, (g["x"], g["y"], g["theta"]), a["outcome"], peak,
                                f"{f} attempt {a.get('index')}"))
    return out


class _TrueStateRecorder:
    """A harness Recorder: the true outlines before each attempt, and the
    closing-speed probe on the backend of each episode."""

    def __init__(self) -> None:
        self.states: list[dict[int, np.ndarray]] = []
        self.probe = None
        self.peaks: list[float] = []

    def on_reset(self, backend, scene) -> None:
        from .trials import PickProbe

        self.probe = PickProbe(backend)

    def on_observe(self, observation, backend) -> None:
        self.states.append({o.id: o.vertices for o in backend.true_state().objects})
        self.probe.peak = 0.0

    def on_attempt(self, record, observation, backend) -> None:
        self.peaks.append(self.probe.peak)


def live(method: str, scene_seeds: list[int], attempts: int, object_set: str,
         materials_file: Path | None = None, grip_force: float = GRIP_FORCE_N,
         grip_speed: float | None = None) -> list[PlannedAttempt]:
    """The first ``attempts`` attempts of ``method`` on benchmark scenes
    ``scene_seeds``, with the paper's uncertainty and the harness's seeding,
    in the cell of ``materials_file`` (None: the defaults), at ``grip_force`` and closing at ``grip_speed``
    (None: the time model's)."""
    from mogbench.backends.base import Uncertainty
    from mogbench.backends.mujoco.backend import MujocoBackend
    from mogbench.backends.mujoco.materials import load_materials
    from mogbench.harness.declutter import Limits, declutter
    from mogbench.harness.seeding import episode_rngs
    from mogbench.methods.registry import get_method
    from mogbench.paths import benchmark_scene_path
    from mogbench.scene.format import load_scene

    from .trials import peak_closing_speed

    out = []
    unc = Uncertainty()
    table = load_materials(materials_file) if materials_file else None
    for seed in scene_seeds:
        planner = get_method(method).make_planner(unc)
        rngs = episode_rngs(method, seed)
        backend = MujocoBackend(object_set=object_set, uncertainty=unc, materials_table=table,
                                grip_force=grip_force, grip_speed=grip_speed)
        rec = _TrueStateRecorder()
        try:
            ep = declutter(backend, planner, load_scene(benchmark_scene_path(seed)), Limits(max_attempts=attempts),
                           rngs.world, rngs.planner, recorder=rec)
        finally:
            backend.close()
        for a, state, peak in zip(ep.attempts, rec.states, rec.peaks):
            if a.grasp is None or a.outcome is None:
                continue
            ex = a.outcome.get("executed") or a.grasp
            outcome_peak = a.outcome.get("peak_object_speed_closing_m_s")
            out.append(_attempt(list(a.plan.get("group") or ()), state, (ex["x"], ex["y"], ex["theta"]), a.outcome,
                                peak if outcome_peak is None else float(outcome_peak), f"scene {seed} attempt {a.index}"))
    return out


def histograms(attempts: list[PlannedAttempt]) -> dict:
    """Counts of attempts by (group size, objects delivered), and by
    (smallest in-band fraction bin, group size) with the objects delivered."""
    by_size: dict[str, dict[str, int]] = {}
    for a in attempts:
        row = by_size.setdefault(str(a.group_size), {})
        row[str(a.delivered)] = row.get(str(a.delivered), 0) + 1
    by_band = []
    for lo, hi in zip(BAND_BINS, BAND_BINS[1:]):
        sel = [a for a in attempts if lo <= a.min_in_band < hi]
        for size in sorted({a.group_size for a in sel}):
            s = [a for a in sel if a.group_size == size]
            by_band.append({
                "min_in_band": f"[{lo:.2f}, {min(hi, 1.0):.2f}{']' if hi > 1 else ')'}",
                "group_size": size,
                "attempts": len(s),
                "mean_delivered": round(float(np.mean([a.delivered for a in s])), 3),
                "all_delivered": sum(a.delivered >= size for a in s),
            })
    return {"attempts": len(attempts), "delivered_by_group_size": dict(sorted(by_size.items())),
            "by_min_in_band_fraction": by_band}
