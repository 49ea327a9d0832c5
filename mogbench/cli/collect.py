"""``mogbench collect``: self-supervised grasp data for MOG-Net / Rand-Net
(paper Sec. VI-A). Resumable: rerunning the same command continues where an
interrupted run stopped. See docs/learning.md."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "collect a self-supervised grasp dataset (filtered: MOG-Net, random: Rand-Net)"


def positive_int(text: str) -> int:
    """argparse type: a positive integer (argparse turns the error into exit 2)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return n


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--policy", required=True, choices=("filtered", "random", "on-policy"),
                   help="filtered: best gamma*A_T of the necessary-condition-filtered candidates; random: any "
                   "candidate; on-policy: the grasp the --scorer model's planner chooses (DAgger-style data)")
    p.add_argument("--scorer", default="", metavar="MODEL",
                   help="with --policy on-policy: the model (shipped name or directory) whose planner chooses")
    p.add_argument("--samples", type=positive_int, default=1545, help="number of grasp samples (default: 1545, as the paper)")
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="dataset directory (e.g. data/mognet)")
    p.add_argument("--workers", type=positive_int, default=1,
                   help="parallel scenes (default: 1); with --executor ray, scenes in flight on the cluster")
    p.add_argument("--executor", default="auto", choices=("auto", "serial", "process", "ray"),
                   help="the harness executors of `run`: auto (process pool when --workers > 1), serial, "
                   "process, ray")
    p.add_argument("--ray-address", default=None,
                   help="with --executor ray: the cluster to join, e.g. ray://head:10001 or auto "
                   "(default: start a local Ray)")
    p.add_argument("--first-seed", type=int, default=1000, help="first scene seed (>= 10; default 1000)")
    p.add_argument("--backend", default="mujoco",
                   help="cell to collect in: mujoco (default), real, or module:factory")
    p.add_argument("--cell-config", default=None, metavar="FILE", help="real cell config (with --backend real)")
    p.add_argument("--materials", default=None, metavar="FILE",
                   help="mujoco backend: a materials file overriding the cell's contact pairs (docs/mujoco.md); "
                   "recorded in the dataset as the cell's digest")
    p.add_argument("--grip-force", type=float, default=None, help="mujoco backend: grip force [N] (default 60)")
    p.add_argument("--grip-speed", type=float, default=None,
                   help="mujoco backend: the gripper's closing speed [m/s], 0.02-0.15 (default 0.1)")
    p.add_argument("--max-per-scene", type=int, default=25, help="samples at most per scene before a new scene")
    p.add_argument("--conditions", default="parallel-jaw", metavar="READING",
                   help="reading of the necessary conditions that filter grasps: parallel-jaw (default) or paper "
                   "(docs/planning.md)")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="print every scene's line (always written to <out>/collect.log)")


def command_line(args: argparse.Namespace) -> str:
    return (f"python -m mogbench collect --policy {args.policy} --samples {args.samples} -o {args.out} "
            f"--first-seed {args.first_seed} --max-per-scene {args.max_per_scene} --backend {args.backend}"
            + (f" --conditions {args.conditions}" if args.conditions != "parallel-jaw" else "")
            + (f" --scorer {args.scorer}" if args.scorer else "")
            + "".join(f" --{flag} {v}" for flag, v in (("materials", args.materials), ("grip-force", args.grip_force),
                                                      ("grip-speed", args.grip_speed)) if v is not None))


def backend_options(args: argparse.Namespace) -> dict | None:
    """What the chosen backend is built with; the MuJoCo cell's options with another backend are an error."""
    sim = {k: v for k, v in (("materials", args.materials), ("grip_force", args.grip_force),
                             ("grip_speed", args.grip_speed)) if v is not None}
    if sim and args.backend != "mujoco":
        from mogbench.errors import ConfigError

        raise ConfigError(f"--{next(iter(sim)).replace('_', '-')} sets the simulated cell; it needs --backend mujoco, "
                          f"not {args.backend!r}")
    opts = {**sim, **({"cell_config": args.cell_config} if args.cell_config else {})}
    return opts or None


def run(args: argparse.Namespace) -> int:
    from mogbench.harness.progress import Progress
    from mogbench.learning.collect import collect_dataset
    from mogbench.planning.config import PlannerConfig, check_conditions

    config = PlannerConfig(conditions=check_conditions(args.conditions, "--conditions"))
    options = backend_options(args)
    out = Path(args.out)
    fresh = not out.exists()
    # One bar over the samples: a sample is one executed grasp, its objects in the box are cleared.
    display = Progress(args.samples, "samples", out / "collect.log", verbose=args.verbose)

    def on_samples(done: int, columns) -> None:  # noqa: ANN001
        if columns is not None:
            display.count(f"scene {int(columns['scene_seed'][0])}" if len(columns["label"]) else "empty",
                          len(columns["label"]), int(columns["n_in_box"].sum()))
        display.advance(max(0, done - display.bar.n))

    try:
        with display:
            doc = collect_dataset(args.policy, args.samples, out, workers=args.workers,
                                  executor=args.executor, ray_address=args.ray_address, first_seed=args.first_seed,
                                  max_per_scene=args.max_per_scene, command=command_line(args), backend=args.backend,
                                  config=config,
                                  backend_options=options,
                                  progress=display.line, on_samples=on_samples, scorer=args.scorer)
    except BaseException:
        if fresh and not any(out.glob("chunks/*.npz")):  # a refused or failed start leaves nothing behind
            from mogbench.io import remove_start

            remove_start(out, [out / "collect.log"])
        raise
    counts = doc["histogram"]["counts"]
    print(f"wrote {args.out}/dataset.npz: {doc['n_samples']} samples from {doc['n_scenes']} scenes "
          f"(seeds {doc['scene_seeds'][0]}-{doc['scene_seeds'][1]}) in {doc['wall_time_s']:.0f} s")
    print("class histogram (objects grasped: samples)  " + "  ".join(f"{c}: {n}" for c, n in enumerate(counts)))
    return 0

