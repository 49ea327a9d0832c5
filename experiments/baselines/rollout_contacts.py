"""Frictionless MOG with its rollout model's object-object contacts as stiff
as the cell's (dmax 0.9975, materials.OBJECT_OBJECT_DMAX) instead of its own
one value for every pair (0.995, ``sim_predictor.sim_contacts``); pads and
table keep 0.995 and win their pairs, as in the cell (docs/harness.md,
"Frictionless MOG's rollouts").

The variant is not a method of its own: it patches the rollout model after
it is compiled, so it runs in this process (one worker, the serial
executor). Run from the repository root, then pair it with Table II's run:

    python experiments/baselines/rollout_contacts.py --seeds 10 --out runs/fm_rollout_contacts
    python -m mogbench table runs/table2/frictionless-mog runs/fm_rollout_contacts \\
        --paired --reference frictionless-mog@frictionless-mog
"""

from __future__ import annotations

import argparse

from mogbench.backends.mujoco import materials as M
from mogbench.cli.main import main as mogbench_main
from mogbench.methods import sim_predictor

SURFACES = ("table", "left_pad", "right_pad")


def stiffer_object_contacts() -> None:
    original = sim_predictor.SimPredictor.__init__

    def init(self, *args, **kwargs) -> None:
        original(self, *args, **kwargs)
        m, own = self.model, sim_predictor.sim_contacts()
        for g in range(m.ngeom):
            if m.geom(g).name in SURFACES:  # outrank the prisms with the model's own values
                m.geom_priority[g] = M.SURFACE_PRIORITY
                m.geom_friction[g] = own.friction
                m.geom_solref[g] = own.solref
                m.geom_solimp[g] = own.solimp
            elif m.geom_priority[g] == M.OBJECT_PRIORITY:
                m.geom_solimp[g][1] = M.OBJECT_OBJECT_DMAX

    sim_predictor.SimPredictor.__init__ = init


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="10")
    p.add_argument("--split", default="benchmark")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    stiffer_object_contacts()
    return mogbench_main(["run", "--method", "frictionless-mog", "--split", args.split, "--seeds", args.seeds,
                          "--workers", "1", "--out", args.out])


if __name__ == "__main__":
    raise SystemExit(main())
