"""Generate assets/objects.json, the 58-object set, from a fixed seed.

    python assets/make_objects.py            # rewrites assets/objects.json

Design (paper Sec. VII-A: 58 convex polygons with 3 to 8 sides):
- side counts 3..8 as evenly as 58 allows (10, 10, 10, 10, 9, 9);
- each object's minimum width uniform in [15, 30] mm, so that up to four
  objects side by side fit in the 2F-85's 85 mm opening;
- aspect (diameter / minimum width) at most 2.2, so every object fits
  across the open gripper in some orientation;
- extruded 20 mm, mass from the density of acrylic (PMMA, 1190 kg/m^3),
  the usual material of laser-cut benchmark prisms.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from mogbench.geometry.polygon import as_ccw_convex, min_width, polygon_centroid  # noqa: E402
from mogbench.scene.objects import OBJECT_SET_SCHEMA, object_mass  # noqa: E402

SEED = 20230501
N_OBJECTS = 58
SIDES = (3, 4, 5, 6, 7, 8)
HEIGHT = 0.020
DENSITY = 1190.0
MIN_WIDTH_RANGE = (0.015, 0.030)
MAX_ASPECT = 2.2


def random_convex(n: int, rng: np.random.Generator) -> np.ndarray:
    """A convex n-gon: jittered angles on a jittered ellipse, kept only if convex
    with all n vertices (no collinear merges) and not too elongated."""
    while True:
        base = np.sort(rng.uniform(0, 2 * np.pi / n, 1) + np.arange(n) * 2 * np.pi / n)
        ang = base + rng.uniform(-0.3, 0.3, n) * (2 * np.pi / n)
        ang = np.sort(ang)
        stretch = rng.uniform(1.0, 1.6)
        r = rng.uniform(0.85, 1.0, n)
        v = np.stack([stretch * r * np.cos(ang), r * np.sin(ang)], axis=1)
        try:
            v = as_ccw_convex(v)
        except ValueError:
            continue
        if len(v) != n:
            continue
        e = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
        if e.min() < 0.25 * e.max():
            continue  # keep edges long enough to be seen by a camera
        d = max(np.linalg.norm(a - b) for a in v for b in v)
        if d / min_width(v) > MAX_ASPECT:
            continue
        return v


def main() -> None:
    rng = np.random.default_rng(SEED)
    counts = [N_OBJECTS // len(SIDES)] * len(SIDES)
    for k in range(N_OBJECTS - sum(counts)):
        counts[k] += 1
    sides = [s for s, c in zip(SIDES, counts) for _ in range(c)]
    objects = []
    for k, n in enumerate(sides):
        v = random_convex(n, rng)
        v = v * (rng.uniform(*MIN_WIDTH_RANGE) / min_width(v))
        v = v - polygon_centroid(v)
        objects.append(
            {
                "id": k,
                "n_sides": n,
                "vertices": np.round(v, 6).tolist(),
                "height": HEIGHT,
                "mass": round(object_mass(v, HEIGHT, DENSITY), 6),
            }
        )
    # Re-centre after rounding so the stored vertices are about the centroid.
    for o in objects:
        v = np.asarray(o["vertices"])
        o["vertices"] = np.round(v - polygon_centroid(v), 7).tolist()
    data = {
        "schema": OBJECT_SET_SCHEMA,
        "generator": {"script": "assets/make_objects.py", "seed": SEED},
        "units": "m, kg",
        "density": DENSITY,
        "material": "acrylic (PMMA)",
        "objects": objects,
    }
    out = Path(__file__).resolve().parent / "objects.json"
    out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {out}: {len(objects)} objects, sides {dict(zip(SIDES, counts))}")


if __name__ == "__main__":
    main()
