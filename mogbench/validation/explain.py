"""Why one attempt of a simulated episode ended as it did (``mogbench explain``).

The episode is run again from its document: its seeds make it the same
episode, bit for bit, under the same floating-point kernels (``numerics``),
and the re-run attempt's outcome is checked against the recorded one before
anything is reported. Attempt N is watched through a watcher of the pick cycle (``PickWatcher``),
which reads the simulation and changes nothing: every ``SAMPLE_PERIOD_S`` and
at the end of each phase of the pick cycle, the objects the jaws touched,
their height and speed, and for each of their contacts the normal force and
how much of its friction cone it used (``friction.ConeUsage``). The report
ends with when each object lost its last contact with the gripper.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from mogbench.backends.mujoco.pick import Cell
from mogbench.backends.mujoco.watcher import PickWatcher
from mogbench.backends.mujoco.world import JAW_PADS, PAD_GEOMS, pad_of
from mogbench.errors import ConfigError, ResultsError

from .friction import AT_CONE_LIMIT, ConeUsage, cone_usage, contact_slip_speed

SAMPLE_PERIOD_S = 0.25
"""Between phase ends, a sample every this much simulated time."""
RESTING_M_S = 0.005
"""The text report leaves out objects slower than this that touch nothing (or, before the squeeze, only the
table and their neighbours: the group at rest while the arm comes)."""
BEFORE_SQUEEZE = ("transit to the grasp", "descent")
PAD_EDGE_DEG = 5.0
"""A pad contact whose normal is further than this from the pad face's is the pad's edge on a prism face
(the rows' offsets turn prisms by at most 3 deg and the control noise by 2 deg sigma)."""



@dataclass(frozen=True)
class ContactSummary:
    """One object's contacts with one other body."""

    other: str
    """'left_pad', 'right_pad' (or another gripper geom's name), 'object N' or 'table'."""
    normal_n: float
    """Summed over the contact points."""
    cone: ConeUsage
    """The point that uses most of its friction cone."""
    across_pad_mm: float | None = None
    """For a pad: where that point is across the pad, from its centre line (the pad's half-width,
    ``ROBOTIQ_2F85.pad_width / 2``, is 11 mm: a prism face wider than the pad is touched up to there)."""
    off_pad_normal_deg: float | None = None
    """For a pad: the angle between that point's contact normal and the pad face's normal. Near 0 the pad's
    face pushes on the prism; large, the pad's square edge presses into a prism face inclined to it, and the
    push is along that face's normal, so friction must hold the prism in the jaws like a wedge."""

    slip_m_s: float = 0.0
    """How fast the two bodies slide past each other at that point (``friction.contact_slip_speed``)."""

    @property
    def on_pad_edge(self) -> bool:
        return self.off_pad_normal_deg is not None and self.off_pad_normal_deg > PAD_EDGE_DEG

    def to_json(self) -> dict:
        d = {"other": self.other, "normal_n": round(self.normal_n, 2), "cone": self.cone.to_json(),
             "slip_mm_s": round(1000.0 * self.slip_m_s, 3)}
        if self.across_pad_mm is None:
            return d
        return {**d, "across_pad_mm": round(self.across_pad_mm, 2), "off_pad_normal_deg": round(self.off_pad_normal_deg, 1)}


@dataclass(frozen=True)
class ObjectSample:
    object_id: int
    lift_mm: float
    """Height of the prism's base above the table top."""
    speed_m_s: float
    contacts: tuple[ContactSummary, ...]

    @property
    def held(self) -> bool:
        """Touching a jaw pad; the finger links and housing carry the pad's rubber too, but touching only
        them is no grip."""
        return any(c.other in JAW_PADS for c in self.contacts)

    def to_json(self) -> dict:
        return {"object": self.object_id, "lift_mm": round(self.lift_mm, 1), "speed_m_s": round(self.speed_m_s, 3),
                "contacts": [c.to_json() for c in self.contacts]}


@dataclass(frozen=True)
class Sample:
    time_s: float
    """Since the attempt began (the outcome's phase times use the same origin)."""
    phase: str
    at_end: bool
    """Taken as the phase ended (else on the periodic clock)."""
    objects: tuple[ObjectSample, ...]

    def to_json(self) -> dict:
        return {"time_s": round(self.time_s, 3), "phase": self.phase, "end_of_phase": self.at_end,
                "objects": [o.to_json() for o in self.objects]}


class _Stop(Exception):
    """Raised by the watcher once attempt N is recorded: the rest of the episode is not needed."""


class AttemptWatcher(PickWatcher):
    """A harness ``Recorder`` that samples attempt ``attempt`` of the episode, watching its pick cycle
    (a ``PickWatcher``) from the observation before it to its outcome."""

    def __init__(self, attempt: int, period_s: float = SAMPLE_PERIOD_S, follow: tuple[int, ...] = ()) -> None:
        """``follow``: objects reported from the start (the plan's group); the
        gripper's contacts, and theirs in turn, add the rest."""
        if not period_s > 0:
            raise ConfigError(f"--every must be positive, got {period_s}")
        self.attempt = attempt
        self.every_s = period_s
        self.samples: list[Sample] = []
        self.record = None
        self._done = 0
        self._touched: list[int] = list(follow)

    def on_reset(self, backend, scene) -> None:
        if not isinstance(getattr(backend, "cell", None), Cell):
            raise ConfigError(f"explain re-simulates an episode; the {backend.name!r} backend cannot be watched")

    def on_observe(self, observation, backend) -> None:
        if self._done == self.attempt:
            self.install(backend)

    def on_attempt(self, record, observation, backend) -> None:
        if record.index != self.attempt:
            self._done += 1
            return
        self.uninstall()
        self.record = record
        raise _Stop

    # --- watching the pick cycle -----------------------------------------------------------

    def install(self, backend) -> None:
        """Watch the backend's next pick cycle (until ``uninstall``)."""
        self.backend = backend
        m, h = backend.model, backend.h
        self._t0 = float(backend.data.time)
        self._phase = ""
        self._names = {g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom {g}" for g in range(m.ngeom)}
        self._gripper = h.gripper_geoms
        self._objects = h.object_geom_to_id
        self._pad_box = {pad: m.geom(pad).id for pad in JAW_PADS}
        self._cell = backend.cell
        self._cell.watch(self)

    def uninstall(self) -> None:
        if getattr(self, "_cell", None) is not None:
            self._cell.unwatch(self)
            self._cell = None

    # the pick cycle's hooks (PickWatcher), per phase and step; the harness's above are per attempt

    def period_s(self, phase: str) -> float:
        return self.every_s

    def begin(self, phase: str, data: mujoco.MjData) -> None:
        self._phase = phase

    def sample(self, phase: str, data: mujoco.MjData) -> None:
        self._sample(data, at_end=False)

    def end(self, phase: str, data: mujoco.MjData, completed: bool) -> None:
        self._sample(data, at_end=True)

    def _other(self, geom: int) -> str:
        if geom in self._objects:
            return f"object {self._objects[geom]}"
        name = pad_of(self._names[geom])  # a rounded pad's edge is part of its pad
        return "table" if name == "table_top" else name

    def _sample(self, d: mujoco.MjData, at_end: bool) -> None:
        m, h = self.backend.model, self.backend.h
        pairs = []  # (object, the other geom, contact index) for every contact of an object
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            pairs += [(self._objects[a], b, i) for a, b in ((g1, g2), (g2, g1)) if a in self._objects]
        for oid, theirs, _ in pairs:
            # the gripper's contacts and those of the objects already followed: the row it squeezes
            if oid not in self._touched and (theirs in self._gripper or self._objects.get(theirs) in self._touched):
                self._touched.append(oid)
        followed = set(self._touched)
        by: dict[int, dict[str, list]] = {}
        for oid, theirs, i in pairs:
            if oid in followed:
                by.setdefault(oid, {}).setdefault(self._other(theirs), []).append((cone_usage(m, d, i), theirs, i))
        objs = []
        for oid in self._touched:
            q, dof = h.object_qpos[oid], h.object_dof[oid]
            contacts = []
            for other, points in sorted(by.get(oid, {}).items()):
                u, geom, i = max(points, key=lambda p: p[0].total)
                across = off = None
                if other in JAW_PADS:  # the pad box's local y runs across the pad band, x is its normal
                    box = self._pad_box[other]
                    rot = d.geom_xmat[box].reshape(3, 3)
                    across = 1000.0 * float((rot.T @ (d.contact[i].pos - d.geom_xpos[box]))[1])
                    cos = abs(float(rot[:, 0] @ d.contact[i].frame[:3]))
                    off = float(np.degrees(np.arccos(min(1.0, cos))))
                contacts.append(ContactSummary(other, sum(p[0].normal_n for p in points), u, across, off,
                                               contact_slip_speed(m, d, i)))
            objs.append(ObjectSample(oid, 1000.0 * (float(d.qpos[q + 2]) - h.object_height[oid] / 2),
                                     float(np.linalg.norm(d.qvel[dof:dof + 3])), tuple(contacts)))
        self.samples.append(Sample(float(d.time) - self._t0, self._phase, at_end, tuple(objs)))


@dataclass(frozen=True)
class Explanation:
    source: str
    attempt: int
    recorded: Mapping
    """The attempt as the episode document has it (``AttemptRecord.to_json``)."""
    samples: tuple[Sample, ...]
    reproduced: bool = True
    """An episode's attempt checked against its file; False for a ``bench holds`` trial (nothing recorded)."""

    def lost(self) -> dict[int, Sample]:
        """Each object that the jaws held and then no longer touched: the first sample without a pad contact."""
        out: dict[int, Sample] = {}
        held: set[int] = set()
        for s in self.samples:
            for o in s.objects:
                if o.held:
                    held.add(o.object_id)
                elif o.object_id in held and o.object_id not in out and s.phase != "release":
                    out[o.object_id] = s
        return out

    def to_json(self) -> dict:
        return {"episode": self.source, "attempt": self.attempt, "outcome": dict(self.recorded["outcome"]),
                "lost": {str(k): {"time_s": round(s.time_s, 3), "phase": s.phase} for k, s in self.lost().items()},
                "samples": [s.to_json() for s in self.samples]}

    def text(self) -> str:
        out = self.recorded["outcome"]
        plan = self.recorded.get("plan") or {}
        head = (f"{self.source}, attempt {self.attempt}: re-simulated, same outcome as recorded" if self.reproduced
                else f"{self.source}: simulated")
        lines = [head,
                 f"group {plan.get('group')}, commanded {out['commanded']}, executed {out['executed']}",
                 f"in-band area fractions {out['extra'].get('in_band_area_fraction')}",
                 f"outcome: in box {out['in_box']}, left the table {out['left_table']}, failure {out['failure']!r}",
                 "phases end at " + ", ".join(f"{n} {t:.2f} s" for n, t in out["extra"]["phases"]),
                 f"contacts: N = normal force summed over the points, cone = the most loaded point's use of its "
                 f"friction cone (total, and sliding / torsional / rolling parts; '!' at >= {AT_CONE_LIMIT:g}), "
                 f"slip = how fast the bodies slide past each other there", ""]
        for s in self.samples:
            # an object at rest that touches nothing (on the floor, in the box) says nothing more
            shown = [o for o in s.objects if (o.contacts and s.phase not in BEFORE_SQUEEZE) or o.speed_m_s >= RESTING_M_S
                     or any(c.other in PAD_GEOMS for c in o.contacts)]
            if not shown:
                continue
            lines.append(f"{s.time_s:6.2f} s  {'end of ' if s.at_end else ''}{s.phase}")
            for o in shown:
                parts = []
                for c in o.contacts:
                    u = c.cone
                    mark = "!" if u.total >= AT_CONE_LIMIT else " "
                    where = "" if c.across_pad_mm is None else (
                        f" at {c.across_pad_mm:+.1f} mm" + (f", its edge ({c.off_pad_normal_deg:.0f} deg)" if c.on_pad_edge else ""))
                    parts.append(f"{c.other}{where}: N {c.normal_n:5.1f} cone {u.total:.2f}{mark}"
                                 f"({u.sliding:.2f}/{u.torsional:.2f}/{u.rolling:.2f}) slip {1000 * c.slip_m_s:.1f} mm/s")
                lines.append(f"    object {o.object_id:>2}  base {o.lift_mm:6.1f} mm  {o.speed_m_s:5.2f} m/s  "
                             + ("; ".join(parts) or "no contacts"))
        lost = self.lost()
        lines.append("")
        lines += [f"object {k} lost its last contact with the pads by {s.time_s:.2f} s ({s.phase})"
                  for k, s in sorted(lost.items())] or ["no object that the pads held was lost before the release"]
        return "\n".join(lines)


def load_episode(path: str | Path) -> dict:
    """An episode file through the harness's loader, with its scene (which explain runs again)."""
    from mogbench.harness.results import load_episode_doc

    doc = load_episode_doc(path)
    if not isinstance(doc.get("scene"), dict):
        raise ResultsError(f"{path}: episode file without its scene; explain needs the file `run` wrote")
    return doc


def _same(a: Mapping | None, b: Mapping | None) -> bool:
    """Outcomes and grasps compared as JSON (so tuples and lists agree)."""
    return json.loads(json.dumps(a)) == json.loads(json.dumps(b))


def explain(path: str | Path, attempt: int, period_s: float = SAMPLE_PERIOD_S) -> Explanation:
    """Run the episode of ``path`` again up to ``attempt`` and watch that attempt."""
    from mogbench.harness.episode import EpisodeSpec, run_episode

    doc = load_episode(path)
    attempts = doc["record"]["attempts"]
    if not 0 <= attempt < len(attempts):
        raise ConfigError(f"--attempt {attempt}: {path} has attempts 0..{len(attempts) - 1}")
    recorded = attempts[attempt]
    if recorded.get("outcome") is None:
        raise ConfigError(f"--attempt {attempt}: the planner found no grasp there, so nothing was executed")
    if doc["spec"]["backend"] != "mujoco":
        raise ConfigError(f"{path}: explain re-simulates an episode; this one ran on the "
                          f"{doc['spec']['backend']!r} backend")
    group = tuple(int(i) for i in (recorded.get("plan") or {}).get("group") or ())
    watcher = AttemptWatcher(attempt, period_s, follow=group)  # refuses a bad period before anything runs
    try:
        spec = EpisodeSpec.from_document(doc)
    except (KeyError, TypeError, ValueError) as e:
        raise ResultsError(f"{path}: its spec cannot be read back ({e!r})") from None
    try:
        run_episode(spec, observer=watcher)
    except _Stop:
        pass
    if watcher.record is None:
        raise ResultsError(f"{path}: the re-run ended before attempt {attempt}; it does not reproduce the episode")
    again = watcher.record.to_json()
    if not (_same(again["grasp"], recorded["grasp"]) and _same(again["outcome"], recorded["outcome"])):
        from mogbench.numerics import numerics_signature

        raise ResultsError(
            f"{path}: attempt {attempt} re-simulated differs from the recorded one (recorded under "
            f"{doc.get('numerics', 'unrecorded kernels')!r}, now {numerics_signature()!r}; episodes are chaotic, "
            f"so another mogbench version, MuJoCo or floating-point kernel gives another episode)")
    return Explanation(str(path), attempt, recorded, tuple(watcher.samples))


def explain_trial(trial, period_s: float = SAMPLE_PERIOD_S) -> Explanation:
    """One ``bench holds`` row trial (``trials.Trial``) run again and watched:
    the same draw, control noise and grasp as ``trials.run_trial``'s."""
    from .trials import execute_row_trial

    if trial.push_factor is not None:
        raise ConfigError(f"{trial.config}: a pushed square has no pick cycle to explain")
    row = tuple(range(trial.layout.k))  # draw_scene numbers the row's prisms 0..k-1
    watcher = AttemptWatcher(0, period_s, follow=row)
    try:
        out, _ = execute_row_trial(trial, watcher.install)
    finally:
        watcher.uninstall()
    recorded = {"outcome": out.to_json(), "plan": {"group": list(row)}}
    return Explanation(f"{trial.config}, trial {trial.index}", 0, recorded, tuple(watcher.samples),
                       reproduced=False)
