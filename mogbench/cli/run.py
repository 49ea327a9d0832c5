"""``mogbench run``: the decluttering experiment of Sec. VII (Table II)."""

from __future__ import annotations

import argparse

HELP = "run methods through the decluttering task and report Table II's metrics"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", help="method name, comma-separated names, or 'all' "
                   "(sog, randnet, frictionless-mog, frictionless-mognet, mognet)")
    p.add_argument("--seeds", help="benchmark scenes: a count (10 = seeds 0..9), a list (0,3,5) or a range (0-4)")
    p.add_argument("--scene", dest="scenes", action="append", metavar="FILE",
                   help="run on this scene file instead of benchmark seeds (repeatable)")
    p.add_argument("--split", help="scene split: benchmark (default; seeds 0-9), test (scenes/test, seeds "
                   "100-119) or confirm (scenes/confirm, seeds 200-219: once per question, after a choice made "
                   "on the test split); --seeds then picks scenes of the split")
    p.add_argument("--conditions", help="reading of the necessary conditions: parallel-jaw (default) or paper "
                   "(Sec. V-B's point-contact pairs; docs/planning.md)")
    p.add_argument("--model", dest="models", action="append", metavar="METHOD=MODEL",
                   help="the learned model a method's scorer loads instead of its own, a shipped name or a "
                   "directory (e.g. mognet=mognet-paper; repeatable; [models] in a TOML file)")
    p.add_argument("--config", metavar="TOML", help="experiment file (e.g. experiments/table2.toml); "
                   "command-line options override it")
    p.add_argument("--object-set", choices=("frictional", "low-friction"),
                   help="object set for every method (default: each method's own, as in the paper)")
    p.add_argument("--backend", help="mujoco (default), real, or module:factory")
    p.add_argument("--cell-config", help="real backend: the cell configuration file")
    p.add_argument("--calibration", help="real backend: the camera calibration file")
    p.add_argument("--live", action="store_true", default=None, help="real backend: move the robot for real")
    p.add_argument("--materials", help="mujoco backend: a materials file overriding the contact pairs (docs/mujoco.md)")
    p.add_argument("--grip-force", type=float, help="mujoco backend: grip force [N] (20-235; default 60)")
    p.add_argument("--grip-speed", type=float,
                   help="mujoco backend: the gripper's closing speed [m/s] (0.02-0.15; default 0.10)")
    p.add_argument("--sigma-x", type=float, help="state noise std per axis [m] (default 0.002)")
    p.add_argument("--sigma-u-xy", type=float, help="control noise std per axis [m] (default 0.002)")
    p.add_argument("--sigma-u-theta-deg", type=float, help="control noise std of the angle [deg] (default 2)")
    p.add_argument("--time-limit", dest="time_limit_s", type=float,
                   help="episode limit on robot + planning time [s] (default 1800)")
    p.add_argument("--max-attempts", type=int, help="pick attempts per episode (default 200)")
    p.add_argument("--max-consecutive-failures", type=int, help="failed attempts in a row that end an episode (default 10)")
    p.add_argument("--perception", action=argparse.BooleanOptionalAction, default=None,
                   help="plan from camera pixels instead of the (perturbed) true state")
    p.add_argument("--workers", type=int, help="episodes run in parallel (default 1)")
    p.add_argument("--executor", choices=("auto", "serial", "process", "ray"),
                   help="where episodes run (default: serial for 1 worker, else a process pool)")
    p.add_argument("--ray-address", help="Ray cluster address (with --executor ray; default: start a local Ray)")
    p.add_argument("--out", help="results directory (default runs/<timestamp>-<method>); re-running into it resumes")
    p.add_argument("--record", action="store_true",
                   help="save a Rerun replay per episode to <out>/[<method>/]replays/<scene>.rrd "
                   "(view with: python -m mogbench replay FILE.rrd)")
    p.add_argument("--protocol", choices=("declutter", "opo", "apt", "pta"),
                   help="task (docs/protocols.md): declutter (Table II, default); MOGB's opo (pick exactly n in one "
                   "grasp), apt (transfer exactly N), pta (clear the table, MOGB's metrics)")
    p.add_argument("--target", help="opo: counts per grasp, e.g. 1,2,3,4 (default); apt: the total N, e.g. 10")
    p.add_argument("--rounds", type=int, help="opo: rounds per scene and target (default 5)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar: one line per episode")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="also print every attempt's line (always written to <out>/run.log)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mogbench.harness.experiment import build_experiment, load_toml
    from mogbench.harness.runner import default_out, is_dry_run, run_experiment, summaries_table

    file = load_toml(args.config) if args.config else None
    backend_options = {k: v for k, v in (("cell_config", args.cell_config), ("calibration", args.calibration),
                                          ("live", args.live), ("materials", args.materials),
                                          ("grip_force", args.grip_force), ("grip_speed", args.grip_speed))
                       if v is not None}
    cli = {
        "methods": args.method, "seeds": args.seeds, "scenes": args.scenes, "object_set": args.object_set,
        "backend": args.backend, "backend_options": backend_options, "sigma_x": args.sigma_x,
        "sigma_u_xy": args.sigma_u_xy, "sigma_u_theta_deg": args.sigma_u_theta_deg,
        "time_limit_s": args.time_limit_s, "max_attempts": args.max_attempts,
        "max_consecutive_failures": args.max_consecutive_failures, "perception": args.perception,
        "workers": args.workers, "executor": args.executor, "ray_address": args.ray_address, "out": args.out,
        "split": args.split, "conditions": args.conditions, "models": args.models,
        "protocol": args.protocol, "target": args.target, "rounds": args.rounds,
    }
    exp = build_experiment(file, cli)
    dry = is_dry_run(exp)
    out = Path(exp.out) if exp.out else default_out(exp.methods, dry_run=dry)
    summaries = run_experiment(exp, out, record=args.record, verbose=args.verbose,
                               bar=False if args.quiet else None)
    if dry:  # nothing moved, nothing was measured: no table beside the paper's
        print(f"\ndry run (nothing moved, not a result): every waypoint and gripper command is in {out / 'dry-run.log'}")
        return 0
    print(summaries_table(summaries))
    print(f"\nresults: {out}")
    return 0
