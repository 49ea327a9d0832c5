"""One episode as a pure function of its specification: ``run_episode(spec)``
builds the method's planner and the backend, derives the episode's random
generators from (method, scene seed), runs the decluttering loop and returns
the episode document (JSON). Any executor can run it."""

from __future__ import annotations

import hashlib
import json
import sys
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

from mogbench.backends.base import Uncertainty
from mogbench.harness.declutter import Limits, Recorder
from mogbench.harness.protocols import DECLUTTER, Task, run_task
from mogbench.harness.records import AttemptRecord
from mogbench.harness.seeding import episode_rngs

EPISODE_SCHEMA = "mogbench.episode/1"


@dataclass(frozen=True)
class EpisodeSpec:
    method: str
    scene_name: str
    """Unique name of the scene in the run (the scene file's stem); names the episode file."""
    seed: int
    """Scene seed: with the method, it seeds every random generator of the episode."""
    scene: Mapping = field(repr=False)
    """The scene document (``Scene.to_json``), so the task needs no file system."""
    scene_source: str
    object_set: str
    backend: str = "mujoco"
    backend_options: Mapping = field(default_factory=dict)
    uncertainty: Uncertainty = Uncertainty()
    perception: bool = False
    limits: Limits = Limits()
    conditions: str = "parallel-jaw"
    """Reading of the planner's necessary conditions (``PlannerConfig.conditions``)."""
    model: str | None = None
    """The learned model the method's scorer loads instead of its own (``[models]``), a name or directory."""
    progress: bool = False
    """Write a line per attempt (not part of the episode's identity): on stderr, or appended to ``attempt_log``."""
    attempt_log: str | None = None
    """The run's log file, which ``harness.progress`` follows (not part of the episode's identity)."""
    record_path: str | None = None
    """Save a Rerun replay of the episode here (``run --record``; not part of its identity)."""
    task: Task = Task()
    """The protocol of ``harness.protocols`` (default decluttering, which leaves it out of the identity)."""

    @property
    def file_stem(self) -> str:
        """Names the episode file: the scene, plus target and round for opo."""
        return self.task.file_stem(self.scene_name)

    @property
    def episode_id(self) -> str:
        return f"{self.method}/{self.file_stem}"

    def scene_sha256(self) -> str:
        return hashlib.sha256(json.dumps(self.scene, sort_keys=True).encode()).hexdigest()

    def identity(self) -> dict:
        """Everything that determines the episode's outcome, as JSON."""
        from mogbench.harness.backends import cell_identity

        cell = cell_identity(self.backend, self.backend_options)
        return {
            "method": self.method,
            "scene_name": self.scene_name,
            "seed": self.seed,
            "scene_sha256": self.scene_sha256(),
            "object_set": self.object_set,
            "backend": self.backend,
            "backend_options": dict(self.backend_options),
            # The simulated cell's materials: always present for mujoco, so that results written in
            # another cell (before the default changed, or with another materials file) do not resume.
            **({"cell": cell} if cell is not None else {}),
            "uncertainty": asdict(self.uncertainty),
            "perception": self.perception,
            "limits": asdict(self.limits),
            # Only when not the default, so results written before the option existed still resume.
            **({"conditions": self.conditions} if self.conditions != "parallel-jaw" else {}),
            **({"model": self.model} if self.model is not None else {}),
            **({} if self.task.protocol == DECLUTTER else {"task": self.task.to_json()}),
        }

    def to_json(self) -> dict:
        return {**self.identity(), "scene_source": self.scene_source}

    @staticmethod
    def from_document(doc: Mapping) -> EpisodeSpec:
        """The specification an episode document (``run_episode``'s) was run
        from: its ``spec`` and ``scene``, so the episode can be run again."""
        s = doc["spec"]
        return EpisodeSpec(
            method=s["method"], scene_name=s["scene_name"], seed=int(s["seed"]), scene=doc["scene"],
            scene_source=s.get("scene_source", "<episode document>"), object_set=s["object_set"],
            backend=s["backend"], backend_options=dict(s.get("backend_options", {})),
            uncertainty=Uncertainty(**s["uncertainty"]), perception=bool(s["perception"]),
            limits=Limits(**s["limits"]), conditions=s.get("conditions", "parallel-jaw"), model=s.get("model"),
            task=Task.from_json(s.get("task")),
        )


def _progress_printer(spec: EpisodeSpec):
    def on_attempt(rec: AttemptRecord, n_objects: int) -> None:
        what = (f"+{rec.n_in_box} in box" if rec.executed else "no grasp found")
        line = f"  {spec.episode_id} attempt {rec.index + 1}: {what}, cleared {rec.cleared_after}/{n_objects}"
        if spec.attempt_log is not None:
            try:  # one short append per line: the workers of a pool share the file
                with open(spec.attempt_log, "a") as f:
                    f.write(line + "\n")
                return
            except OSError:  # not this machine's file system (a remote Ray worker): say it on stderr
                pass
        print(line, file=sys.stderr, flush=True)

    return on_attempt


def run_episode(spec: EpisodeSpec, observer: Recorder | None = None) -> dict:
    """The episode document: schema, spec, per-episode metrics and the full record.
    ``observer`` watches the episode as a replay recorder does (``mogbench
    explain``); it is not part of the episode's identity and changes nothing."""
    from threadpoolctl import threadpool_limits

    from mogbench import __version__
    from mogbench.harness.backends import make_backend
    from mogbench.harness.metrics import episode_metrics
    from mogbench.methods.registry import get_method
    from mogbench.numerics import numerics_signature
    from mogbench.planning import mu_mog  # noqa: F401  (loads the compiled kernels here, not in the first timed plan)
    from mogbench.scene.format import parse_scene

    t0 = time.perf_counter()
    scene = parse_scene(dict(spec.scene), spec.scene_source)
    planner = get_method(spec.method).make_planner(spec.uncertainty, spec.conditions, spec.model)
    rngs = episode_rngs(spec.method, spec.seed, spec.task.rng_key())
    backend = make_backend(spec.backend, spec.object_set, spec.uncertainty, spec.perception, spec.backend_options,
                           record=spec.record_path is not None)
    recorder = observer
    if spec.record_path is not None:
        if observer is not None:
            raise ValueError("run_episode: an observer and a replay recording cannot both watch one episode")
        from mogbench.replay.recorder import EpisodeRecorder

        recorder = EpisodeRecorder(spec.record_path, recording_id=spec.episode_id)
    try:
        # One BLAS thread: episodes are the unit of parallelism (process pool,
        # Ray), and a multi-threaded BLAS in each of two workers on two cores
        # made MOG-Net's MLP plans 2-7x slower in wall time than in a serial
        # run (bench planning, p90 73 ms against 19 ms), so measured planning
        # time -- and PPH -- depended on the neighbours. Plans are identical.
        with threadpool_limits(limits=1, user_api="blas"):
            record = run_task(backend, planner, scene, spec.limits, spec.task, rngs.world, rngs.planner,
                              on_attempt=_progress_printer(spec) if spec.progress else None, recorder=recorder)
    finally:
        if recorder is not None and recorder is not observer:
            recorder.close()  # the replay's file
        backend.close()
    rec = record.to_json()
    return {
        "schema": EPISODE_SCHEMA,
        "mogbench_version": __version__,
        "spec": spec.to_json(),
        "scene": dict(spec.scene),
        "metrics": episode_metrics(rec).to_json(),
        "wall_time_s": round(time.perf_counter() - t0, 3),
        # the floating-point kernels: episodes are bit-identical where this agrees (numerics.py)
        "numerics": numerics_signature(),
        "record": rec,
    }
