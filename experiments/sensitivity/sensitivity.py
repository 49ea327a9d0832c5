"""Sensitivity of the cell's conclusions to each physical parameter that
issue #11 introduced: every parameter at half and at double its value, the
others at their defaults (docs/mujoco.md, "Sensitivity").

For each variant this writes a materials file, then measures
- the hold rates: ``bench holds`` rows (face-to-face and vertex-to-face,
  k = 2 and 3, the six polygon families, ``--trials`` per row), and
- the reduced experiment: ``run --config experiments/ci.toml`` (the five
  methods on two benchmark scenes, 12 attempts each),
and writes one Markdown table. Run from the repository root:

    python experiments/sensitivity/sensitivity.py --trials 10 --workers 2 -o experiments/results/sensitivity

Re-running skips the variants whose results are already there.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from mogbench.backends.mujoco import materials as M
from mogbench.errors import ConfigError

SETS = {"frictional": M.FRICTIONAL, "low-friction": M.LOW_FRICTION}


def pair_scaled(pair_class: str, field: str, factor: float) -> dict:
    """A materials document scaling one field of one pair class in both object sets."""
    doc: dict = {}
    for name, mats in SETS.items():
        value = getattr(mats.pair(pair_class), field) * factor
        doc.setdefault(name, {})[pair_class] = {field: value}
    return doc


def contact_scaled(timeconst_factor: float = 1.0, softness_factor: float = 1.0, width_factor: float = 1.0) -> dict:
    """Every pair class of both sets with its contact time constant, its
    softness 1 - dmax and the depth over which its impedance reaches dmax
    scaled: penetration goes with (1 - impedance(depth)) timeconst^2."""
    doc: dict = {}
    for name, mats in SETS.items():
        for pc in M.PAIR_CLASSES:
            pair = mats.pair(pc)
            values = {"contact_timeconst_s": pair.contact_timeconst_s * timeconst_factor,
                      "contact_dmax": 1.0 - (1.0 - pair.contact_dmax) * softness_factor}
            if width_factor != 1.0:  # written only when scaled: the files of the variants measured before it was settable stay as they were
                values["contact_width_m"] = pair.contact_width_m * width_factor
            doc.setdefault(name, {})[pc] = values
    return doc


PARAMETERS = {
    "object-object edge patch": lambda f: pair_scaled("object-object", "edge_patch_m", f),
    "pad-object edge patch": lambda f: pair_scaled("pad-object", "edge_patch_m", f),
    "pad-object mu": lambda f: pair_scaled("pad-object", "mu", f),
    "object-table mu": lambda f: pair_scaled("object-table", "mu", f),
    "drive inertia": lambda f: {"gripper": {"drive_inertia_kg": M.DRIVE_INERTIA_KG * f}},
    "contact time constant": lambda f: contact_scaled(timeconst_factor=f),
    "contact softness 1-dmax": lambda f: contact_scaled(softness_factor=f),
    "contact impedance width": lambda f: contact_scaled(width_factor=f),
    "noslip iterations": lambda f: {"solver": {"noslip_iterations": round(M.NOSLIP_ITERATIONS * f)}},
    "noslip tolerance": lambda f: {"solver": {"noslip_tolerance": M.NOSLIP_TOLERANCE * f}},
}
FACTORS = (0.5, 2.0)
SOFT_CONTACT_CELL = "experiments/cells/soft-contacts.toml"
COMBINED = {
    "soft-contact cell (5 ms, dmax 0.99, noslip 10)": SOFT_CONTACT_CELL,
    "pad edges rounded 1 mm": "experiments/cells/pad-edges-1mm.toml",
    "pad edges rounded 2 mm": "experiments/cells/pad-edges-2mm.toml",
    "real overlaps (impedance width 0.1 mm, object-object dmax 0.9975)": "experiments/cells/real-overlap.toml",
    "1 mm cell (impedance width 1 mm, object-object dmax 0.995)": "experiments/cells/impedance-width-1mm.toml",
    "noslip pass converged (tolerance 1e-8, 200 iterations)": "experiments/cells/noslip-converged.toml",
    "noslip tolerance 1e-8 (50 iterations)": "experiments/cells/noslip-tolerance-1e-8.toml",
    "cell of 2026-12-23 (noslip tolerance 1e-6)": "experiments/cells/noslip-tolerance-1e-6.toml",
    "noslip tolerance 1e-7 (50 iterations)": "experiments/cells/noslip-tolerance-1e-7.toml",
}
"""Beyond half and double, read from their materials files: the cell before
2026-12-15 (contacts twice as soft, an unconverged noslip pass; docs/mujoco.md,
"Why the default changed (2026-12-15)"), the pads' vertical edges rounded
instead of square (a radius of 0 has no half or double; docs/mujoco.md, "The
pads' edges"), contacts that sink as far as a real taped edge does (the default
since 2026-12-23, so that file is the defaults in today's cell) and the cell
before that ("Why the default changed (2026-12-23)"), and the noslip pass run
to convergence instead of stopping at MuJoCo's tolerance (not a physical
parameter, so it has no half or double; docs/mujoco.md, "Rows that fold while
carried"); since that is the default, the file of the cell before it is
the row that shows what the change did)."""


def toml_of(doc: dict) -> str:
    lines = []
    for table, pairs in doc.items():
        if table in ("gripper", "solver"):
            lines += [f"[materials.{table}]", *(f"{k} = {v!r}" for k, v in pairs.items()), ""]
            continue
        for pair_class, values in pairs.items():
            lines += [f"[materials.{table}.{pair_class}]", *(f"{k} = {v!r}" for k, v in values.items()), ""]
    return "\n".join(lines)


def run(cmd: list[str]) -> str:
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
    return done.stdout


def measure(name: str, materials_file: Path | None, out: Path, args: argparse.Namespace) -> dict | None:
    """The variant's figures: stored ones if measured, else measured now if
    ``--only`` selects it, else None (not measured in this cell)."""
    res_file = out / f"{name}.json"
    if res_file.exists():
        return json.loads(res_file.read_text())
    if args.only and not any(name.startswith(o) for o in args.only):
        return None
    extra = ["--materials", str(materials_file)] if materials_file else []
    holds = json.loads(run([sys.executable, "-m", "mogbench", "bench", "holds", "--json", "--sections", "rows",
                            "--no-mixed", "--k", "2,3", "--arrangements", "face-to-face,vertex-to-face",
                            "--trials", str(args.trials), "--workers", str(args.workers), *extra]))
    run_dir = out / "runs" / name
    run([sys.executable, "-m", "mogbench", "run", "--config", "experiments/ci.toml", "--out", str(run_dir), "-q",
         "--workers", str(args.workers), *extra])
    ci = {}
    for method_dir in sorted(p for p in run_dir.iterdir() if (p / "summary.json").exists()):
        s = json.loads((method_dir / "summary.json").read_text())
        ci[method_dir.name] = {k: s["metrics"][k]["mean"] for k in ("picks_per_hour", "success_rate")}
    rows = holds["rows"]
    doc = {
        "variant": name,
        "lifted_whole": {f"{a} k={k}": round(sum(r["lifted_whole"] for r in rows if r["arrangement"] == a and r["k"] == k)
                                             / max(1, sum(r["trials"] for r in rows if r["arrangement"] == a and r["k"] == k)), 3)
                         for a in ("face-to-face", "vertex-to-face") for k in (2, 3)},
        "off_table_per_100": holds["rows_left_table_per_100_grasps"],
        "peak_speed_p90": holds["rows_peak_speed_closing_m_s"].get("p90"),
        "depth_p50_mm": {k: v["p50"] for k, v in holds.get("rows_contact_depth_mm", {}).items()
                         if k in ("object-object", "pad-object")},
        "ci": ci,
    }
    res_file.write_text(json.dumps(doc, indent=1))
    return doc


def _depth(r: dict) -> str:
    d = r.get("depth_p50_mm")
    return f"{d.get('object-object', 0):.2f} / {d.get('pad-object', 0):.2f}" if d else "-"


def markdown(results: list[dict]) -> str:
    methods = list(results[0]["ci"])
    holds_cols = list(results[0]["lifted_whole"])
    head = ["variant", *holds_cols, "off table /100", "peak v p90 [m/s]", "overlap p50 obj-obj / pad-obj [mm]",
            *(f"{m} PPH" for m in methods)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        cells = [r["variant"], *(f"{100 * r['lifted_whole'][c]:.0f} %" for c in holds_cols),
                 f"{r['off_table_per_100']:.1f}", f"{r['peak_speed_p90']:.2f}", _depth(r),
                 *(f"{r['ci'][m]['picks_per_hour']:.0f}" for m in methods)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("-o", "--out", type=Path, default=Path("experiments/results/sensitivity"))
    p.add_argument("--only", type=lambda v: [x.strip() for x in v.split(",") if x.strip()], default=[],
                   help="measure only the variants whose names start with one of these (comma-separated; "
                        "'defaults', 'noslip', ...); the table lists every variant measured so far")
    args = p.parse_args()
    names = ["defaults", *(f"{param} x{f:g}" for param in PARAMETERS for f in FACTORS), *COMBINED]
    if args.only:
        for o in args.only:
            if not any(n.startswith(o) for n in names):
                sys.exit(f"--only {o!r}: no variant's name starts with it; the variants are: {', '.join(names)}")
        chosen = [n for n in names if any(n.startswith(o) for o in args.only)]
        print(f"--only selects {len(chosen)} variant(s): {', '.join(chosen)}", file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    results = [measure("defaults", None, args.out, args)]
    unrepresentable = []
    for param, make in PARAMETERS.items():
        for f in FACTORS:
            name = f"{param} x{f:g}"
            path = args.out / "materials" / f"{name.replace(' ', '_')}.toml"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(toml_of(make(f)))
            try:
                M.load_materials(path)
            except ConfigError as e:  # e.g. a time constant below MuJoCo's floor of two steps
                path.unlink()
                unrepresentable.append(f"{name}: {e}")
                continue
            results.append(measure(name, path, args.out, args))
    for name, source in COMBINED.items():
        results.append(measure(name, Path(source), args.out, args))
    measured = [r for r in results if r is not None]
    for r in measured:
        print(f"{r['variant']}: {r['lifted_whole']}", flush=True)
    notes = "".join(f"\nNot representable: {u}" for u in unrepresentable)
    (args.out / "sensitivity.md").write_text(markdown(measured) + notes + ("\n" if notes else ""))
    print(markdown(measured) + notes)


if __name__ == "__main__":
    main()
