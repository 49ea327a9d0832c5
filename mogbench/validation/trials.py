"""One grasp on one drawn row, through the backend's own pick cycle, and a
process pool of them whose results depend on each trial's seed only.

What a trial held is read from the backend's Outcome (the simulation state
after the cycle); nothing here predicts it.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

import mujoco
import numpy as np

from mogbench.backends.base import Uncertainty
from mogbench.backends.mujoco.watcher import PickWatcher
from mogbench.grasp import Grasp
from mogbench.scene.format import Scene, SceneObject, check_no_overlaps

from .friction import ConeUsage, contact_cone_usage, contact_creep, contact_depth_mm, contact_mu, geom_classes
from .rows import MAX_GAP_M, MAX_W_OFFSET_M, MAX_YAW_OFFSET_RAD, RowLayout, place

if TYPE_CHECKING:
    from mogbench.backends.base import Outcome
    from mogbench.backends.mujoco.backend import MujocoBackend

W = TypeVar("W")

ROW_XY = (0.0, 0.0)
"""Where rows are drawn: the workspace centre, well inside the UR5's reach."""
PAPER_CONTROL_NOISE = Uncertainty(sigma_x=0.0, sigma_u_xy=0.002, sigma_u_theta=math.radians(2.0))
"""sigma_u of the paper (Sec. VII-A); the grasp is scripted from the true
layout, so state noise plays no part."""


CREEP_SAMPLE_S = 0.05
"""How often the probe reads the grip's creep while the arm carries the objects to the box."""


class PickProbe(PickWatcher):
    """What the pick cycle's state says beyond its outcome, read without
    changing it: the peak linear speed of any object while the jaws close
    (the cell's own, ``Cell.peak_speed``, read as each 'closing' phase ends,
    so that only the cell computes it every step); at the end of the squeeze, the
    friction MuJoCo used in each pair class and the deepest penetration of
    each; the friction cone usage of each pair class's most loaded contact at
    the end of the squeeze and at the end of the lift, when the jaws carry the
    objects (``friction.ConeUsage``); and, every CREEP_SAMPLE_S of the transit
    to the box, the fastest slip of a grip contact inside its cone (creep,
    ``friction.contact_creep``). It watches the backend's cell (a
    ``PickWatcher``) from construction on, so build it after reset."""

    def __init__(self, backend) -> None:
        self.peak = 0.0
        self.mu_used: dict[str, float] = {}
        self.depth_mm: dict[str, float] = {}
        self.cone: dict[str, dict[str, ConeUsage]] = {}
        """'squeeze' and 'lift': pair class -> the most loaded contact's cone usage."""
        self.creep_m_s: float | None = None
        """The fastest creep of a grip contact while carried to the box (None: nothing was carried)."""
        self.turn_deg: float | None = None
        """The largest turn of any object about the vertical over the squeeze (None: the jaws never closed)."""
        self._yaw0: np.ndarray | None = None
        self._bodies = np.array(sorted(backend.h.object_body.values()), dtype=int)
        self.model = backend.model
        self._cell = backend.cell
        self._classes = geom_classes(backend.model, backend.h.object_geom_to_id)
        self._cell.watch(self)

    def period_s(self, phase: str) -> float | None:
        return CREEP_SAMPLE_S if phase == "transit to the box" else None

    def begin(self, phase: str, data: mujoco.MjData) -> None:
        if phase == "transit to the grasp":  # a new pick (the planner section probes a whole episode)
            self.cone, self.creep_m_s, self.turn_deg, self._yaw0 = {}, None, None, None
        if phase == "closing" and self._yaw0 is None:
            self._yaw0 = self._yaws(data)

    def _yaws(self, data: mujoco.MjData) -> np.ndarray:
        r = data.xmat[self._bodies]  # rows of the flattened rotation: R[1, 0] = [3], R[0, 0] = [0]
        return np.arctan2(r[:, 3], r[:, 0])

    def sample(self, phase: str, data: mujoco.MjData) -> None:
        if self.cone.get("lift"):  # the carry: creep, if something is carried
            self.creep_m_s = max(self.creep_m_s or 0.0, contact_creep(self.model, data, self._classes))

    def end(self, phase: str, data: mujoco.MjData, completed: bool) -> None:
        if phase == "closing":  # the cell tracks it over both closing phases of a pick, from 0 at the first
            self.peak = max(self.peak, self._cell.peak_speed)
            if self._yaw0 is not None and len(self._bodies):
                turn = (self._yaws(data) - self._yaw0 + np.pi) % (2 * np.pi) - np.pi
                self.turn_deg = float(np.degrees(np.abs(turn).max()))
        # the last closing phase (the grip settle) ends the squeeze; a lift counts only if it was completed
        if phase == "closing" or (phase == "lift" and completed):
            at = "squeeze" if phase == "closing" else "lift"
            self.cone[at] = contact_cone_usage(self.model, data, self._classes)
            if at == "squeeze":
                self.mu_used.update(contact_mu(self.model, data, self._classes))
                self.depth_mm = contact_depth_mm(self.model, data, self._classes)

    def cone_json(self) -> dict[str, dict[str, dict[str, float]]]:
        return {phase: {k: u.to_json() for k, u in sorted(by.items())} for phase, by in self.cone.items()}


def peak_closing_speed(outcome, probe: PickProbe) -> float:
    """The backend's own figure once it reports one, else the probe's."""
    v = (outcome.extra or {}).get("peak_object_speed_closing_m_s")
    return float(probe.peak if v is None else v)


def off_table_causes(left_table, extra: dict | None) -> dict[str, int]:
    """Objects that left the table, by how: held at the end of the lift and
    then lost on the way to the box ("dropped while carried"), or never
    lifted, so pushed or launched off the table top while the jaws came down,
    closed or lifted ("from the table"). Episode files written before the
    backend recorded ``lifted`` give "not recorded"."""
    left = {int(i) for i in left_table}
    lifted = (extra or {}).get("lifted")
    if lifted is None:
        return {"not recorded": len(left)} if left else {}
    out = {"from the table": len(left - set(lifted)), "dropped while carried": len(left & set(lifted))}
    return {k: v for k, v in out.items() if v}


@dataclass(frozen=True)
class Trial:
    """One grasp on one row: ``layout`` jittered (gaps, offsets) or not."""

    config: str
    index: int
    layout: RowLayout
    object_set: str
    grip_force: float
    seed: int
    jitter: bool = True
    control_noise: bool = True
    materials: str | None = None
    """A materials file (for sensitivity studies); None: the defaults."""
    grip_speed: float | None = None
    """The gripper's closing speed [m/s]; None: the time model's (0.10)."""
    push_factor: float | None = None
    """None: one grasp through the pick cycle. A number: no grasp; the row's
    single prism is pushed along the table at this multiple of its sliding
    threshold (``run_push_trial``)."""


def trial_seed(config: str, index: int, base_seed: int) -> int:
    """Independent of the order trials run in and of the number of workers."""
    e = int.from_bytes(hashlib.sha256(config.encode()).digest()[:8], "little")
    return int(np.random.SeedSequence([e, index, base_seed]).generate_state(1, dtype=np.uint64)[0])


def draw_offsets(k: int, rng: np.random.Generator | None) -> tuple[list[float], np.ndarray, np.ndarray]:
    """(gaps, w offsets, yaw offsets) of a row of k: gaps 0-2 mm and offsets
    up to 2 mm / 3 deg per prism, the first draws from ``rng``; none if it is None."""
    if rng is None:
        return [0.0] * (k - 1), np.zeros(k), np.zeros(k)
    gaps = list(rng.uniform(0.0, MAX_GAP_M, k - 1))
    dw = rng.uniform(-MAX_W_OFFSET_M, MAX_W_OFFSET_M, k)
    dyaw = rng.uniform(-MAX_YAW_OFFSET_RAD, MAX_YAW_OFFSET_RAD, k)
    return gaps, dw, dyaw


def draw_scene(layout: RowLayout, rng: np.random.Generator | None) -> Scene:
    """The row as a scene, centred on ROW_XY along x, with ``draw_offsets``."""
    polys = place(layout, *draw_offsets(layout.k, rng))
    allv = np.vstack(polys)
    shift = np.array([ROW_XY[0] - (allv[:, 0].min() + allv[:, 0].max()) / 2, ROW_XY[1]])
    objs = tuple(
        SceneObject(i, p + shift, layout.heights[i], layout.masses[i]) for i, p in enumerate(polys)
    )
    scene = Scene(objs, source=f"<row {layout.name}>")
    check_no_overlaps(scene)
    return scene


def execute_row_trial(t: Trial, before_grasp: Callable[[MujocoBackend], W]) -> tuple[Outcome, W]:
    """Trial ``t``'s pick as the suite runs it: the row drawn from the trial's
    generator (jittered as the trial says), the cell of its materials, grip
    force and speed, the paper's control noise if the trial has it, and one
    grasp at the row's centre. ``before_grasp(backend)`` runs after the reset,
    to install what watches the pick (a ``PickWatcher`` watches from then on);
    returns the Outcome and what ``before_grasp`` returned. The backend is closed."""
    from mogbench.backends.mujoco.backend import MujocoBackend
    from mogbench.backends.mujoco.materials import load_materials

    rng = np.random.default_rng(t.seed)
    scene = draw_scene(t.layout, rng if t.jitter else None)
    noise = PAPER_CONTROL_NOISE if t.control_noise else Uncertainty.none()
    table = load_materials(t.materials) if t.materials else None
    backend = MujocoBackend(object_set=t.object_set, uncertainty=noise, grip_force=t.grip_force, materials_table=table,
                            grip_speed=t.grip_speed)
    try:
        backend.reset(scene, rng)
        watching = before_grasp(backend)
        return backend.execute(Grasp(ROW_XY[0], ROW_XY[1], 0.0)), watching
    finally:
        backend.close()


def run_trial(t: Trial) -> dict:
    if t.push_factor is not None:
        return run_push_trial(t)
    out, probe = execute_row_trial(t, PickProbe)
    return {
        "config": t.config,
        "index": t.index,
        "lifted_whole": len(set(out.in_box)) == t.layout.k,
        "delivered": len(set(out.in_box)),
        "lifted": len((out.extra or {}).get("lifted", ())),
        "left_table": len(out.left_table),
        "left_table_by_cause": off_table_causes(out.left_table, out.extra),
        "failure": out.failure,
        "peak_speed_m_s": round(peak_closing_speed(out, probe), 4),
        "mu_used": probe.mu_used,
        "depth_mm": probe.depth_mm,
        "cone": probe.cone_json(),
        "creep_mm_s": None if probe.creep_m_s is None else round(1000.0 * probe.creep_m_s, 3),
        "turn_deg": None if probe.turn_deg is None else round(probe.turn_deg, 3),
    }


def run_push_trial(t: Trial) -> dict:
    """The object-table pair's Coulomb test: a prism at rest on the table,
    pushed horizontally at its centre of mass in a direction drawn from the
    trial's generator, at ``push_factor`` times mu_object-table m g (mu read
    from the compiled world) for PUSH_S. "lifted_whole" here means held in
    place: it moved less than SLID_M."""
    from mogbench.backends.mujoco.backend import MujocoBackend
    from mogbench.backends.mujoco.materials import load_materials

    from .friction import PUSH_S, SLID_M, pair_mu, push_force

    rng = np.random.default_rng(t.seed)
    scene = draw_scene(t.layout, None)
    table = load_materials(t.materials) if t.materials else None
    backend = MujocoBackend(object_set=t.object_set, uncertainty=Uncertainty.none(), materials_table=table)
    try:
        backend.reset(scene, rng)
        m, d, h = backend.model, backend.data, backend.h
        body, geom = h.object_body[0], next(iter(h.object_geom_to_id))
        mu = pair_mu(m, geom, m.geom("table_top").id)
        heading = rng.uniform(0.0, 2 * math.pi)
        f = push_force(mu, float(m.body_subtreemass[body]), t.push_factor)
        start = d.xpos[body, :2].copy()
        d.xfrc_applied[body, :2] = (f * math.cos(heading), f * math.sin(heading))  # also wakes the body
        peak = 0.0
        for _ in range(round(PUSH_S / m.opt.timestep)):
            mujoco.mj_step(m, d)
            peak = max(peak, float(np.linalg.norm(d.qvel[h.object_dof[0]:h.object_dof[0] + 3])))
        moved = float(np.linalg.norm(d.xpos[body, :2] - start))
        classes = geom_classes(m, h.object_geom_to_id)
        used = contact_mu(m, d, classes) if moved <= SLID_M else {"object-table": round(mu, 4)}
    finally:
        backend.close()
    return {
        "config": t.config, "index": t.index, "lifted_whole": moved <= SLID_M, "delivered": 0, "lifted": 0, "left_table": 0,
        "left_table_by_cause": {}, "failure": None if moved <= SLID_M else f"slid {1000 * moved:.0f} mm",
        "peak_speed_m_s": round(peak, 4), "mu_used": used, "depth_mm": {}, "cone": {}, "creep_mm_s": None,
        "turn_deg": None,
    }


def run_trials(trials: list[Trial], workers: int, progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Results in the order of ``trials`` whatever ``workers`` is."""
    results: Iterable[dict]
    if workers <= 1:
        results = map(run_trial, trials)
    else:
        pool = ProcessPoolExecutor(max_workers=workers)
        results = pool.map(run_trial, trials, chunksize=1)
    out = []
    try:
        for k, r in enumerate(results):
            out.append(r)
            if progress is not None:
                progress(k + 1, len(trials))
    finally:
        if workers > 1:
            pool.shutdown()
    return out
