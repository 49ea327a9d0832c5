"""Where a `bench holds` row trial's contacts sit at the end of the closing:
per touching pair (prism-prism, pad-prism), how many contact points MuJoCo
made, how far apart they are across the contact (along the horizontal tangent)
and along the height, and the deepest overlap. A face-to-face contact shows
points several mm apart across the face; a vertex on a face, two points along
the edge at one place across it (docs/mujoco.md, "Why the default changed (2026-12-23)").

    python experiments/edge_models/contact_spread.py "vertex-to-face 6-gon k=3" 1    # the current cell
    python experiments/edge_models/contact_spread.py "vertex-to-face 6-gon k=3" 1 experiments/cells/impedance-width-1mm.toml
"""

from __future__ import annotations

import argparse

import numpy as np

from mogbench.backends.mujoco.backend import MujocoBackend
from mogbench.backends.mujoco.watcher import PickWatcher
from mogbench.validation.bench import row_trial
from mogbench.validation.friction import geom_classes
from mogbench.validation.trials import execute_row_trial


class EndOfClosing(PickWatcher):
    """Reads the contacts once, when the first closing phase ends; watches the
    backend's cell from construction on."""

    def __init__(self, backend: MujocoBackend) -> None:
        self.b = backend
        self.classes = geom_classes(backend.model, backend.h.object_geom_to_id)
        self.pairs: dict[tuple, list] = {}
        backend.cell.watch(self)

    def end(self, phase, d, completed) -> None:
        if phase != "closing" or self.pairs:
            return
        ids = self.b.h.object_geom_to_id
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            a, k = self.classes.get(g1), self.classes.get(g2)
            if a == k == "object":
                key: tuple = tuple(sorted((ids[g1], ids[g2])))
            elif {a, k} == {"pad", "object"}:
                key = ("pad", ids[g1 if a == "object" else g2])
            else:
                continue
            self.pairs.setdefault(key, []).append((c.pos.copy(), c.frame[:3].copy(), float(c.dist)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("row", help="a bench holds row name, e.g. 'vertex-to-face 6-gon k=3'")
    p.add_argument("trial", type=int)
    p.add_argument("materials", nargs="?", default=None)
    args = p.parse_args()
    t = row_trial(args.row, args.trial, materials=args.materials)
    out, w = execute_row_trial(t, EndOfClosing)  # the draw, noise and grasp of the suite's own trial
    for key, cs in sorted(w.pairs.items(), key=str):
        tangent = np.cross(cs[0][1], [0.0, 0.0, 1.0])
        tangent /= max(float(np.linalg.norm(tangent)), 1e-9)
        across = [float(pos @ tangent) for pos, _, _ in cs]
        height = [float(pos[2]) for pos, _, _ in cs]
        print(f"{str(key):12s} {len(cs):2d} points, {1000 * (max(across) - min(across)):5.2f} mm apart across, "
              f"{1000 * (max(height) - min(height)):4.1f} mm in height, deepest {-1000 * min(d for *_, d in cs):.3f} mm")
    print(f"in the box: {out.in_box}")


if __name__ == "__main__":
    main()
