"""Self-supervised data collection (paper Sec. VI-A).

One *chunk* is one scene episode, a pure function of (policy, scene seed,
settings): every random draw (the backend's observation and control noise,
the group choice, gamma's Monte-Carlo samples, the random grasp) comes from
``SeedSequence([scene_seed, policy code])``. So chunks can run in any order,
on any executor, and a dataset is the same whichever ran it.

Procedure, per scene (the decluttering loop of Alg. 1 with the paper's two
changes):

1. ``generate_scene(seed)`` with seed >= 1000 (benchmark scenes are 0-9),
   reset the MuJoCo cell on it.
2. Observe (the planner sees the noisy state), form the groups with
   ``create_obj_groups`` and keep those of at least 2 objects.
3. Take the groups in a random order. ``filtered`` (MOG-Net's data): the
   frictional necessary conditions give gamma for every candidate of
   ``gen_grasp_cands``, and the grasp with the largest gamma * A_T is
   executed; a group whose best gamma * A_T is 0 is skipped for the next
   one. ``random`` (Rand-Net's data): a candidate of the unfiltered
   ``gen_grasp_cands`` list, uniformly at random. ``on-policy`` (beyond the
   paper; DAgger-style data for a learned scorer, docs/learning.md): the
   grasp that a learned planner itself would execute, mu-MOG with the
   ``scorer`` model walking the groups largest first (Alg. 1's ranking), so
   the labels cover the argmax choices that the model makes, which the
   A_T-filtered data does not.
4. Execute; the label is how many of the group's objects the simulation put
   in the box. Objects in the box or off the table are gone from the next
   observation; the scene continues from where the grasp left it (as on the
   real robot, where the table is not reset after every grasp).
5. The scene ends when no multi-object group is left to try or after
   ``max_per_scene`` samples (so that no single scene dominates); the next
   chunk starts a fresh scene with the next seed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from mogbench.errors import ConfigError, DatasetError
from mogbench.io import write_json_atomic
from mogbench.learning.dataset import (
    DATASET_JSON,
    DATASET_NPZ,
    DATASET_SCHEMA,
    GraspSample,
    concat_columns,
    histogram,
    load_columns,
    save_columns,
    take,
    to_columns,
)
from mogbench.planning.config import PlannerConfig

POLICIES = ("filtered", "random", "on-policy")
_POLICY_CODE = {"filtered": 1, "random": 2, "on-policy": 3}
FIRST_COLLECTION_SEED = 1000
"""Collection scenes use seeds from here up; the benchmark uses 0-9."""


@dataclass(frozen=True)
class ChunkTask:
    policy: str
    scene_seed: int
    max_per_scene: int = 25
    config: PlannerConfig = field(default_factory=PlannerConfig)
    object_set: str = "frictional"
    backend: str = "mujoco"
    """A ``mogbench.harness.backends`` name: mujoco, real, or module:factory."""
    backend_options: tuple[tuple[str, object], ...] = ()
    scorer: str = ""
    """``on-policy``: the model whose planner chooses the grasps (a shipped name or a directory)."""
    scorer_sha256: str = ""
    """The model's content hash, so that a resumed collection cannot mix models."""
    cell: str = ""
    """The simulated cell's materials digest (``harness.backends.cell_identity``;
    empty for other backends), so that a resumed collection cannot mix cells."""

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ConfigError(f"unknown collection policy {self.policy!r}; choose one of {', '.join(POLICIES)}")
        if (self.policy == "on-policy") != bool(self.scorer):
            raise ConfigError("--scorer MODEL is required with --policy on-policy, and only with it")
        from mogbench.scene.splits import describe_seeds, reserved_seed

        split = reserved_seed(self.scene_seed)
        if self.scene_seed < 10 or split is not None:
            raise ConfigError(f"collection scene seed {self.scene_seed} collides with the {split or 'benchmark'} "
                              f"scene split ({describe_seeds()}; collection starts at 1000)")

    def key(self) -> dict:
        """What a stored chunk must match to be reused on resume."""
        key = {"policy": self.policy, "scene_seed": self.scene_seed, "max_per_scene": self.max_per_scene,
               "config": self.config.describe(), "object_set": self.object_set, "backend": self.backend}
        if self.scorer:  # only then: the keys of filtered and random chunks stay as they were
            key.update(scorer=self.scorer, scorer_sha256=self.scorer_sha256)
        if self.cell:
            key["cell"] = self.cell
        # the grip's settings change the physics too; the materials file is the cell digest
        grip = {k: v for k, v in self.backend_options if k in ("grip_force", "grip_speed")}
        if grip:
            key["grip"] = grip
        return key


def choose_grasp(state, groups, task: ChunkTask, rng: np.random.Generator):
    """The first of ``groups`` (already in random order) with a grasp to
    execute: (group, grasp [x, y, theta], gamma or NaN, number of
    candidates), or None when no group has one."""
    from mogbench.planning.candidates import gen_grasp_cands
    from mogbench.planning.mu_mog import plan_grasp
    from mogbench.planning.scorers import IntersectionAreaScorer

    cfg = task.config
    if task.policy == "on-policy":
        # Alg. 1's ranking (largest first, ties in the given random order) and its first robust grasp.
        ranked = sorted(groups, key=len, reverse=True)
        plan = plan_grasp(state, cfg, _on_policy_scorer(task.scorer), rng, groups=ranked)
        if plan.grasp is None:
            return None
        return plan.group, np.array(plan.grasp, dtype=float), plan.gamma, len(plan.tried[-1].cands)
    if task.policy == "random":
        for group in groups:
            cands = gen_grasp_cands(state, group, cfg.gripper, cfg.n_points, cfg.n_theta)
            if len(cands):
                return group, cands[int(rng.integers(len(cands)))], float("nan"), len(cands)
        return None
    # mu-MOG with the A_T heuristic on the given groups: argmax gamma * A_T,
    # skipping a group whose maximum is 0.
    plan = plan_grasp(state, cfg, IntersectionAreaScorer(cfg.gripper), rng, groups=list(groups))
    if plan.grasp is None:
        return None
    return plan.group, np.array(plan.grasp, dtype=float), plan.gamma, len(plan.tried[-1].cands)


def make_backend(task: ChunkTask):
    """The cell a chunk runs in, with the benchmark's noise (Uncertainty())
    and the planner seeing the backend's state (no perception pipeline)."""
    from mogbench.backends.base import Uncertainty
    from mogbench.harness.backends import make_backend as harness_make_backend

    return harness_make_backend(task.backend, task.object_set, Uncertainty(), perception=False,
                                options=dict(task.backend_options))


AttemptHook = Callable[[int, object, tuple[int, ...], np.ndarray], None]
"""Called as hook(step, backend, group, grasp) just before an attempt executes."""


def run_scene(task: ChunkTask, backend, before_execute: AttemptHook | None = None) -> list[GraspSample]:  # noqa: ANN001
    """One scene episode on an open ``backend``: the samples it gives. The
    same function replays a stored scene (``learning.repeatability``):
    ``before_execute`` sees the exact state before each attempt."""
    from mogbench.grasp import Grasp
    from mogbench.planning.groups import create_obj_groups
    from mogbench.scene.generate import generate_scene

    ss_backend, ss_policy = np.random.SeedSequence([task.scene_seed, _POLICY_CODE[task.policy]]).spawn(2)
    rng = np.random.default_rng(ss_policy)
    samples: list[GraspSample] = []
    backend.reset(generate_scene(task.scene_seed), np.random.default_rng(ss_backend))
    for step in range(task.max_per_scene):
        state = backend.observe().state
        groups = [g for g in create_obj_groups(state, task.config.gripper, task.config.max_group_size)
                  if len(g) >= 2]
        chosen = choose_grasp(state, [groups[i] for i in rng.permutation(len(groups))], task, rng)
        if chosen is None:
            break
        group, grasp, gamma, n_cands = chosen
        if before_execute is not None:
            before_execute(step, backend, tuple(group), np.asarray(grasp, dtype=float))
        outcome = backend.execute(Grasp(*map(float, grasp)))
        in_box = set(outcome.in_box)
        # The rest of the table as observed: what a jaw may land on besides the group.
        context = tuple(np.array(o.vertices) for o in state.objects if o.id not in set(group))
        samples.append(GraspSample(
            task.scene_seed, step, group, tuple(np.array(state.by_id(i).vertices) for i in group),
            np.asarray(grasp, dtype=float), len(in_box & set(group)), len(in_box), gamma, n_cands, context))
    return samples


def collect_chunk(task: ChunkTask) -> dict:
    """Run one scene episode; return {"key", "columns", "seconds"}."""
    t0 = time.perf_counter()
    backend = make_backend(task)
    try:
        samples = run_scene(task, backend)
    finally:
        backend.close()
    return {"key": task.key(), "columns": to_columns(samples), "seconds": time.perf_counter() - t0}


def _chunk_path(out_dir: Path, seed: int) -> Path:
    return out_dir / "chunks" / f"scene_{seed:06d}.npz"


def _load_chunk(path: Path, task: ChunkTask) -> dict[str, np.ndarray] | None:
    """A stored chunk's columns, or None if absent. A chunk collected with
    other settings is an error: mixing them would corrupt the dataset."""
    if not path.is_file():
        return None
    meta_path = path.with_suffix(".json")
    from mogbench.errors import MogbenchError
    from mogbench.loading import load_object

    try:
        key = load_object(meta_path, "dataset", fmt="json")["key"]
    except (MogbenchError, KeyError) as e:
        raise DatasetError(f"{meta_path}: missing or unreadable chunk record ({e}); "
                           f"delete {path} to recollect it") from None
    if key != task.key():
        raise DatasetError(f"{path}: collected with other settings {key}, this run uses {task.key()}; "
                           "use another output directory or the same options")
    return load_columns(path)


def _save_chunk(out_dir: Path, result: dict) -> None:
    seed = result["key"]["scene_seed"]
    path = _chunk_path(out_dir, seed)
    sha = save_columns(path, result["columns"])
    write_json_atomic(path.with_suffix(".json"), {"key": result["key"], "sha256": sha,
                                                 "samples": int(len(result["columns"]["label"])),
                                                 "seconds": round(result["seconds"], 2)})


def collect_dataset(
    policy: str,
    n_samples: int,
    out_dir: Path,
    workers: int = 1,
    executor: str = "auto",
    ray_address: str | None = None,
    first_seed: int = FIRST_COLLECTION_SEED,
    max_per_scene: int = 25,
    config: PlannerConfig | None = None,
    command: str = "",
    progress: Callable[[str], None] = print,
    backend: str = "mujoco",
    backend_options: dict | None = None,
    on_samples: Callable[[int, dict[str, np.ndarray] | None], None] | None = None,
    scorer: str = "",
) -> dict:
    """Collect (or resume collecting) ``n_samples`` samples into ``out_dir``.

    Scenes ``first_seed, first_seed + 1, ...`` are collected in batches until
    the contiguous run of finished scenes holds ``n_samples``; the dataset is
    their samples in seed order, cut at ``n_samples``. Returns dataset.json's
    content. ``progress`` gets a line per scene; ``on_samples(samples done,
    the scene's columns)`` is called after each scene (columns None for the
    chunks found on resume), for a progress display."""
    from mogbench.harness.backends import cell_identity, mujoco_options
    from mogbench.harness.executors import run_tasks_indexed

    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 1:
        raise ConfigError(f"--samples must be a positive integer, got {n_samples!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"--workers must be a positive integer, got {workers!r}")
    out_dir = Path(out_dir)
    config = config or PlannerConfig()
    opts = tuple(sorted((backend_options or {}).items()))
    if backend == "mujoco":  # a bad materials file or grip setting is refused before any scene runs
        mujoco_options(dict(opts))
    cell = cell_identity(backend, dict(opts)) or ""
    scorer_sha = model_sha256(scorer) if scorer else ""
    make = lambda seed: ChunkTask(policy, seed, max_per_scene, config, "frictional", backend, opts,  # noqa: E731
                                  scorer, scorer_sha, cell)
    chunks: dict[int, dict[str, np.ndarray]] = {}
    t0 = time.perf_counter()
    collect_s = 0.0

    def total() -> int:
        return sum(len(c["label"]) for c in chunks.values())

    def prefix_total() -> int:
        """Samples in the contiguous run of finished scenes from first_seed:
        only those make the dataset, whatever order scenes finish in."""
        n, s = 0, first_seed
        while s in chunks:
            n, s = n + len(chunks[s]["label"]), s + 1
        return n

    # Resume: every stored chunk of this run's settings.
    for path in sorted((out_dir / "chunks").glob("scene_*.npz")):
        s = int(path.stem.split("_")[1])
        if s >= first_seed:
            chunks[s] = _load_chunk(path, make(s))
    if chunks:
        progress(f"[collect] resuming: {len(chunks)} scenes with {total()} samples already in {out_dir / 'chunks'}")
        if on_samples is not None:
            on_samples(min(prefix_total(), n_samples), None)
    while prefix_total() < n_samples:
        per_scene = total() / len(chunks) if chunks and total() else float(max_per_scene)
        n_new = max(workers, int(np.ceil((n_samples - prefix_total()) / max(per_scene, 1.0))))
        todo, s = [], first_seed
        while len(todo) < n_new:
            if s not in chunks:
                todo.append(s)
            s += 1
        batch = [make(s) for s in todo]
        for _, res in run_tasks_indexed(collect_chunk, batch, workers, executor, ray_address):
            _save_chunk(out_dir, res)
            s = res["key"]["scene_seed"]
            chunks[s] = res["columns"]
            collect_s += res["seconds"]
            done = min(prefix_total(), n_samples)
            progress(f"[collect] scene {s}: {len(res['columns']['label'])} samples in {res['seconds']:.1f} s; "
                     f"{done}/{n_samples} samples, {time.perf_counter() - t0:.0f} s elapsed")
            if on_samples is not None:
                on_samples(done, res["columns"])
            if done >= n_samples:
                break  # the executor cancels the scenes not started yet
        if not any(len(chunks[t.scene_seed]["label"]) for t in batch if t.scene_seed in chunks):
            raise DatasetError(f"scenes {todo[0]}..{todo[-1]} gave no sample: "
                               "no multi-object group has an admissible grasp")
    used, s = [], first_seed
    while s in chunks and sum(len(chunks[u]["label"]) for u in used) < n_samples:
        used, s = used + [s], s + 1
    cols = take(concat_columns([chunks[s] for s in used]), n_samples)
    used = sorted(set(cols["scene_seed"].tolist()))
    sha = save_columns(out_dir / DATASET_NPZ, cols)
    hist = histogram(cols["label"])
    doc = {
        "schema": DATASET_SCHEMA, "name": out_dir.name, "policy": policy, "n_samples": int(len(cols["label"])),
        "histogram": {"classes": list(range(len(hist))), "counts": hist},
        "scene_seeds": [used[0], used[-1]], "n_scenes": len(used), "max_per_scene": max_per_scene,
        "object_set": "frictional", "backend": backend, "planner_config": config.describe(), "conditions": config.conditions,
        **({"cell": cell} if cell else {}), **({"backend_options": dict(opts)} if opts else {}),
        **({"scorer": scorer, "scorer_sha256": scorer_sha} if scorer else {}),
        "uncertainty": repr(_uncertainty()),
        "command": command, "sha256": sha,
        "wall_time_s": round(time.perf_counter() - t0, 1), "chunk_compute_s_this_run": round(collect_s, 1),
        "library_versions": library_versions(),
    }
    write_json_atomic(out_dir / DATASET_JSON, doc)
    write_json_atomic(out_dir / "histogram.json", {"policy": policy, **doc["histogram"]})
    return doc


def model_sha256(name_or_path: str) -> str:
    """The content hash of a model (a shipped name or a directory); loading it
    first refuses a model this checkout cannot use, naming the file."""
    from mogbench.learning.calibration import model_content_sha
    from mogbench.learning.scorer import resolve_model_dir

    _on_policy_scorer(name_or_path)
    return str(model_content_sha(resolve_model_dir(name_or_path)))


@lru_cache(maxsize=4)
def _on_policy_scorer(name_or_path: str):  # noqa: ANN202
    """The on-policy model, loaded (and its files checked) once per process,
    not at every attempt of every scene."""
    from mogbench.learning.scorer import load_mognet

    return load_mognet(name_or_path)


def _uncertainty():
    from mogbench.backends.base import Uncertainty

    return Uncertainty()


def library_versions() -> dict[str, str]:
    import platform

    import mogbench

    out = {"python": platform.python_version(), "numpy": np.__version__, "mogbench": mogbench.__version__}
    for mod in ("sklearn", "mujoco", "shapely"):
        try:
            out[mod] = __import__(mod).__version__
        except ImportError:
            pass
    return out
