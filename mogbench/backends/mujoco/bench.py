"""``mogbench bench sim``: real-time factor of the MuJoCo cell over a scripted
sequence of picks on the benchmark scenes (58 objects, arm and gripper).

The script is planner-free so that it measures the simulator only: at each
step it grasps the most isolated object on the table across its narrowest
width (12 directions), from the true state, without noise."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import mujoco
    import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=int, default=3, help="benchmark scenes seed_000.. to use (default 3)")
    parser.add_argument("--picks", type=int, default=10, help="picks per scene (default 10)")
    parser.add_argument("--objects", default="frictional", help="object set (default frictional)")
    parser.add_argument("--materials", help="a materials file overriding the cell's contact pairs (docs/mujoco.md)")


def scripted_grasp(state):  # -> Grasp | None
    """The most isolated object whose narrowest jaw-collision-free direction
    exists, grasped at its centroid; None if no object has one."""
    import numpy as np
    import shapely

    from mogbench.grasp import Grasp
    from mogbench.gripper import ROBOTIQ_2F85 as g

    c = state.centroids()
    polys = np.array([shapely.Polygon(o.vertices) for o in state.objects])
    dist = np.linalg.norm(c[:, None] - c[None], axis=2) + np.eye(len(c)) * 1e9
    thetas = np.linspace(0, np.pi, 12, endpoint=False)
    for k in np.argsort(-dist.min(axis=1)):
        v = state.objects[k].vertices
        for t in sorted(thetas, key=lambda t: np.ptp(v @ np.array([np.cos(t), np.sin(t)]))):
            ax, jaw = np.array([np.cos(t), np.sin(t)]), np.array([-np.sin(t), np.cos(t)])
            if np.ptp(v @ ax) > g.max_opening - 0.01:
                break
            off = g.max_opening / 2 + g.finger_thickness / 2
            pads = [
                shapely.Polygon(
                    [c[k] + s * off * ax + a * g.finger_thickness / 2 * ax + b * g.pad_width / 2 * jaw
                     for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
                )
                for s in (-1, 1)
            ]
            if not any(shapely.intersects(polys, p).any() for p in pads):
                return Grasp(float(c[k, 0]), float(c[k, 1]), float(t))
    return None


# MuJoCo's own stage timers (mjData.timer), reported per step so that a reader
# sees where mj_step's time goes: collision, building the constraints and
# their projection (J M^-1 J^T, which MuJoCo computes for the noslip pass),
# and the solver (Newton plus noslip).
STAGE_TIMERS = {
    "mj_step": "mjTIMER_STEP",
    "collision_broad": "mjTIMER_COL_BROAD",
    "collision_narrow": "mjTIMER_COL_NARROW",
    "constraint_make": "mjTIMER_POS_MAKE",
    "constraint_project": "mjTIMER_POS_PROJECT",
    "solver": "mjTIMER_CONSTRAINT",
    "kinematics": "mjTIMER_POS_KINEMATICS",
}


def _stage_totals(data: mujoco.MjData) -> tuple[np.ndarray, int]:
    """Cumulative seconds of each STAGE_TIMERS stage since the data was made, and the steps taken."""
    import mujoco
    import numpy as np

    seconds = np.array([data.timer[int(getattr(mujoco.mjtTimer, t))].duration for t in STAGE_TIMERS.values()])
    return seconds, int(data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].number)


RESTING_STEPS = 600
RESTING_BLOCKS = 5
"""The resting world is timed in 5 blocks of 600 steps (3 s at 1 ms, a few
tenths of a CPU second) and the cheapest block is kept: a floor is the least
a step costs, and on a shared machine a single block can catch a burst of
other load."""


def resting_us_per_step(
    model: mujoco.MjModel, data: mujoco.MjData, steps: int = RESTING_STEPS, blocks: int = RESTING_BLOCKS
) -> float:
    """CPU microseconds per 1 ms step of the world in ``data`` left to rest:
    the arm holding its pose, every object asleep. No step of a pick costs
    less (the arm is always awake; held and pushed objects add to it), so
    this is the floor that MuJoCo and this machine put under the figures.
    Steps a copy, so ``data`` is untouched."""
    import time

    import mujoco

    from .pick import stepping_at
    from .world import GRASP_TIMESTEP

    scratch = mujoco.MjData(model)
    mujoco.mj_copyData(scratch, model, data)
    with stepping_at(model, GRASP_TIMESTEP):
        for _ in range(100):  # settle the servo and the caches before timing
            mujoco.mj_step(model, scratch)
        best = float("inf")
        for _ in range(blocks):
            c = time.process_time()
            for _ in range(steps):
                mujoco.mj_step(model, scratch)
            best = min(best, time.process_time() - c)
    return 1e6 * best / steps


def run_bench(args: argparse.Namespace) -> dict:
    import dataclasses
    import time

    import numpy as np

    from mogbench.backends.base import Uncertainty
    from mogbench.backends.mujoco.backend import MujocoBackend
    from mogbench.backends.mujoco.pick import PhaseCost
    from mogbench.errors import ConfigError
    from mogbench.paths import benchmark_scene_path
    from mogbench.scene.format import load_scene

    if args.scenes < 1 or args.picks < 1:
        raise ConfigError("--scenes and --picks must be at least 1")
    from mogbench.backends.mujoco.materials import load_materials

    table = load_materials(args.materials) if getattr(args, "materials", None) else None
    import mogbench.geometry.jaws  # noqa: F401  (loads its compiled kernels here, not inside the first timed pick)
    backend = MujocoBackend(object_set=args.objects, uncertainty=Uncertainty.none(), materials_table=table)
    wall_exec = cpu_exec = wall_reset = robot = 0.0
    picks = in_box = failures = steps = 0
    stages = np.zeros(len(STAGE_TIMERS))
    phases: dict[str, PhaseCost] = {}
    n_objects = 0
    resting: dict[str, list[float]] = {}
    for seed in range(args.scenes):
        scene = load_scene(benchmark_scene_path(seed))
        n_objects = max(n_objects, len(scene.objects))
        t = time.perf_counter()
        backend.reset(scene, np.random.default_rng(seed))
        wall_reset += time.perf_counter() - t
        # the floor, before any pick wakes the clutter: the whole scene, then
        # the same cell with one object (what the sleeping rest cost); once per
        # scene, so that it spans the run as the picks do
        resting.setdefault("all_objects", []).append(resting_us_per_step(backend.model, backend.data))
        one = MujocoBackend(object_set=args.objects, uncertainty=Uncertainty.none(), materials_table=table)
        one.reset(dataclasses.replace(scene, objects=scene.objects[:1]), np.random.default_rng(seed))
        resting.setdefault("one_object", []).append(resting_us_per_step(one.model, one.data))
        one.close()
        for _ in range(args.picks):
            state = backend.observe().state
            if len(state) == 0:
                break
            grasp = scripted_grasp(state)
            if grasp is None:
                break
            before, n_before = _stage_totals(backend.data)
            t, c = time.perf_counter(), time.process_time()
            out = backend.execute(grasp)
            wall_exec += time.perf_counter() - t
            cpu_exec += time.process_time() - c
            after, n_after = _stage_totals(backend.data)
            stages += after - before
            steps += n_after - n_before
            robot += out.extra.get("motion_s", 0.0)
            picks += 1
            in_box += out.n_in_box
            failures += out.failure is not None
        for name, cost in backend.phase_costs().items():  # this scene's Cell, before the next reset replaces it
            phases.setdefault(name, PhaseCost()).add(cost.cpu_s, cost.steps, cost.robot_s)
    backend.close()
    floor = {k: float(np.median(v)) for k, v in resting.items()}
    return {
        # wall-clock figure, and the same per CPU second of this process (one
        # core's worth, independent of other load on the machine)
        "real_time_factor": round(robot / wall_exec, 1),
        "real_time_factor_cpu": round(robot / cpu_exec, 1),
        "cpu_s_per_pick": round(cpu_exec / picks, 4),
        "wall_s_per_pick": round(wall_exec / picks, 4),
        "robot_s_per_pick": round(robot / picks, 3),
        "wall_s_per_reset": round(wall_reset / args.scenes, 4),
        # MuJoCo's timers: mean microseconds per step, and mj_step's share of the pick's wall time
        # (the timers run on the wall clock, so a share of CPU time exceeds 1 on a loaded machine)
        "us_per_step": {k: round(float(1e6 * v / max(steps, 1)), 2) for k, v in zip(STAGE_TIMERS, stages)},
        "mj_step_share_of_wall": round(float(stages[0]) / wall_exec, 3),
        "steps_per_pick": round(steps / picks),
        # the resting world's step (every object asleep, the arm holding its
        # pose; 1 ms, CPU time; per scene the cheapest of 5 blocks, then the median over the scenes),
        # with one object instead of the scene's, and
        # the real-time factor the picks would reach if no step cost more
        "resting_us_per_step": {k: round(v, 1) for k, v in floor.items()},
        "real_time_factor_cpu_ceiling": round(robot / (steps * 1e-6 * floor["all_objects"]), 1),
        # per phase of the cycle: its share of the pick's CPU, its step cost
        # and its own real-time factor (1 ms steps from the close to the release)
        "phases": {
            name: {
                "cpu_share": round(c.cpu_s / cpu_exec, 3),
                "us_per_step": round(1e6 * c.cpu_s / max(c.steps, 1), 1),
                "real_time_factor_cpu": round(c.robot_s / c.cpu_s, 1) if c.cpu_s > 0 else None,
            }
            for name, c in phases.items()
        },
        "picks": picks,
        "objects_in_box": in_box,
        "failed_picks": failures,
        "objects_per_scene": n_objects,
        "object_set": args.objects,
    }
