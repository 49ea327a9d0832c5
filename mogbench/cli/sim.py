"""``mogbench sim``: run one pick attempt on a scene in the MuJoCo cell and
print what the physics says happened."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HELP = "run one simulated pick (UR5 + 2F-85 in MuJoCo) on a scene and print the outcome"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", required=True, type=Path, help="scene file (mogbench.scene/1 JSON)")
    parser.add_argument(
        "--grasp", required=True, nargs=3, type=float, metavar=("X", "Y", "THETA"),
        help="grasp centre [m] and closing-axis direction [rad], world frame",
    )
    parser.add_argument("--objects", default="frictional", help="object set: frictional | low-friction")
    parser.add_argument("--seed", type=int, default=0, help="seed of the control noise (default 0)")
    parser.add_argument("--no-noise", action="store_true", help="execute the grasp exactly (sigma_u = 0)")
    parser.add_argument("--grip-force", type=float, default=None, help="grip force [N], 20-235")
    parser.add_argument("--grip-speed", type=float, default=None, help="closing speed [m/s], 0.02-0.15 (default 0.10)")
    parser.add_argument("--materials", type=Path, help="a materials file overriding the contact pairs (docs/mujoco.md)")
    parser.add_argument("--json", action="store_true", help="print the outcome as JSON")
    parser.add_argument("--png", type=Path, help="save an overhead render of the end state")


def run(args: argparse.Namespace) -> int:
    import os
    import time

    os.environ.setdefault("MUJOCO_GL", "egl")
    import numpy as np

    from mogbench.backends.base import Uncertainty
    from mogbench.backends.mujoco import materials
    from mogbench.backends.mujoco.backend import MujocoBackend
    from mogbench.grasp import Grasp
    from mogbench.scene.format import load_scene

    scene = load_scene(args.scene)
    uncertainty = Uncertainty.none() if args.no_noise else Uncertainty()
    force = materials.GRIP_FORCE_N if args.grip_force is None else args.grip_force
    table = materials.load_materials(args.materials) if args.materials else None
    backend = MujocoBackend(object_set=args.objects, uncertainty=uncertainty, grip_force=force, materials_table=table,
                            grip_speed=args.grip_speed)
    try:
        backend.reset(scene, np.random.default_rng(args.seed))
        t0 = time.perf_counter()
        outcome = backend.execute(Grasp(*args.grasp))
        wall = time.perf_counter() - t0
        if args.png:
            import cv2

            from mogbench.io import write_bytes_atomic

            ok, png = cv2.imencode(".png", cv2.cvtColor(backend.render(), cv2.COLOR_RGB2BGR))
            if ok:
                write_bytes_atomic(args.png, png.tobytes())
        on_table = backend.objects_on_table()
    finally:
        backend.close()
    doc = {**outcome.to_json(), "objects_on_table": on_table, "object_set": args.objects, "wall_time_s": round(wall, 4)}
    if args.json:
        print(json.dumps(doc, indent=1))
    else:
        print(f"in box: {list(outcome.in_box) or 'none'}")
        print(f"failure: {outcome.failure or 'none'}")
        print(f"execution time: {outcome.execution_time_s:.2f} s robot time ({wall:.3f} s wall)")
        for key in ("pushed", "toppled", "left_table"):
            if doc[key]:
                print(f"{key.replace('_', ' ')}: {doc[key]}")
        if outcome.final_opening_m is not None:
            print(f"final jaw opening: {outcome.final_opening_m * 1000:.1f} mm")
    return 0
