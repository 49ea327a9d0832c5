"""``mogbench bench planning``: planning time on the 10 benchmark scenes.

Each benchmark scene is decluttered on paper: plan, remove the chosen
group's objects from the state (as if the grasp had picked them all), plan
again, until no grasp is found or ``--plans-per-scene`` plans were made. So
the figures cover full scenes as well as sparse late-episode tables, like a
real run, without any physics in the timing.
"""

from __future__ import annotations

import argparse
import platform
import time
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from mogbench.planning.config import PlannerConfig
    from mogbench.planning.scorers import Scorer


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mu", type=float, default=0.5, help="friction of the necessary conditions")
    p.add_argument("--mc", type=int, default=100, help="Monte-Carlo samples per candidate")
    p.add_argument("--plans-per-scene", type=int, default=15)
    p.add_argument("--seeds", type=int, default=10, help="benchmark scenes 0..N-1")
    p.add_argument("--scorer", default="area", help="'area' (A_T) or a model name/path, e.g. mognet")
    p.add_argument("--conditions", default="parallel-jaw", help="parallel-jaw (default) or paper")
    p.add_argument("--method", default=None,
                   help="time this method's own planner (e.g. mognet-plus-groups, whose walk compares groups) "
                   "instead of Alg. 1 with --mu/--scorer; --mc and --conditions still apply")


def run_bench(args: argparse.Namespace) -> dict:
    from threadpoolctl import threadpool_limits

    from mogbench.planning.config import PlannerConfig, check_conditions
    from mogbench.planning.scorers import scorer_by_name

    config = PlannerConfig(mu=args.mu, n_mc=args.mc, conditions=check_conditions(args.conditions, "--conditions"))
    if args.method is None:
        scorer = scorer_by_name(args.scorer, config.gripper)
    else:
        from dataclasses import replace

        from mogbench.methods.registry import get_method

        planner = get_method(args.method).make_planner()
        config = replace(planner.config, n_mc=args.mc, conditions=config.conditions)  # type: ignore[attr-defined]
        scorer = planner.scorer  # type: ignore[attr-defined]
    with threadpool_limits(limits=1, user_api="blas"):  # as in an episode (harness.episode)
        return _bench(args, config, scorer)


def _bench(args: argparse.Namespace, config: PlannerConfig, scorer: Scorer) -> dict:
    from mogbench.paths import benchmark_scene_path
    from mogbench.planning.mu_mog import plan_grasp
    from mogbench.scene.format import load_scene

    times, cpu, candidates, found = [], [], 0, 0
    for seed in range(args.seeds):
        state = load_scene(benchmark_scene_path(seed)).state()
        rng = np.random.default_rng(seed)
        plan_grasp(state, config, scorer, rng)  # warm caches and imports
        for _ in range(args.plans_per_scene):
            t_cpu = time.thread_time()
            plan = plan_grasp(state, config, scorer, rng)
            cpu.append(time.thread_time() - t_cpu)
            times.append(plan.planning_time_s)
            candidates += sum(len(g.cands) for g in plan.tried)
            if plan.grasp is None:
                break
            found += 1
            state = state.subset([i for i in state.ids if i not in plan.group])
            if len(state) == 0:
                break
    t = np.array(times)
    return {
        "plans": len(t),
        "median_ms": round(1e3 * float(np.median(t)), 2),
        "p90_ms": round(1e3 * float(np.percentile(t, 90)), 2),
        "mean_ms": round(1e3 * float(t.mean()), 2),
        # CPU time of the planning thread: what a plan costs whatever else the machine runs.
        "median_cpu_ms": round(1e3 * float(np.median(cpu)), 2),
        "p90_cpu_ms": round(1e3 * float(np.percentile(cpu, 90)), 2),
        "candidate_evaluations_per_s": round(candidates / float(t.sum())),
        "mc_condition_checks_per_s": round(candidates * config.n_mc / float(t.sum())),
        "mc_samples": config.n_mc,
        "scorer": scorer.name,
        "method": args.method,
        "compare_groups": config.compare_groups,
        "conditions": config.conditions,
        "grasps_found": int(found),
        "machine": f"{platform.machine()} {platform.python_implementation()} {platform.python_version()}",
    }
