"""``mogbench regress``: the CI regression benchmark against its baseline."""

from __future__ import annotations

import argparse

HELP = "run the reduced CI benchmark and compare PPH, success and cleared with the committed baseline"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from mogbench.paths import EXPERIMENTS_DIR

    p.add_argument("--config", default=str(EXPERIMENTS_DIR / "ci.toml"), help="experiment file (default experiments/ci.toml)")
    p.add_argument("--baseline", default=str(EXPERIMENTS_DIR / "ci_baseline.json"), help="baseline file")
    p.add_argument("--update", action="store_true", help="write the current figures as the new baseline and show what changed")
    p.add_argument("--out", help="results directory (default: a fresh temporary directory)")
    p.add_argument("--workers", type=int, help="episodes in parallel (default: the config's)")
    p.add_argument("--no-samples", action="store_true",
                   help="with --update: do not re-run the experiment under other floating-point kernels")
    p.add_argument("--sample-from", action="append", default=[], metavar="BASELINE",
                   help="with --update: also record another baseline file's figures as a sample (the same code "
                        "run on another machine); repeatable")


def run(args: argparse.Namespace) -> int:
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from mogbench.harness.backends import cell_identity
    from mogbench.harness.experiment import build_experiment, load_toml
    from mogbench.harness.regression import (check_same_cell, compare, episode_digests, format_checks,
                                             load_baseline, method_figures, provenance, provenance_notes,
                                             replay_report, save_baseline)
    from mogbench.harness.results import ResultsDir, run_options
    from mogbench.harness.runner import method_dirs, run_experiment
    from mogbench.methods.registry import get_method
    from mogbench.numerics import OTHER_OPENBLAS_KERNELS, other_kernels_env, pinnable

    exp = build_experiment(load_toml(args.config), {"workers": args.workers})
    tmp = None if args.out else tempfile.TemporaryDirectory(prefix="mogbench-regress-")
    out = Path(args.out or tmp.name)  # type: ignore[union-attr]
    baseline_path = Path(args.baseline)
    cell = cell_identity(exp.backend, exp.backend_options)
    if not args.update:  # before the run: a baseline of another cell is refused at once
        check_same_cell(load_baseline(baseline_path), cell, baseline_path)
    def read(run_dir: Path) -> tuple[dict, dict]:
        figures, digests = {}, {}
        for method, d in method_dirs(exp, run_dir).items():
            specs = exp.episode_specs(method)
            results = ResultsDir(d, get_method(method), run_options(specs[0]))
            docs = [results.load_episode(s) for s in specs]
            figures[method], digests[method] = method_figures(docs), episode_digests(docs)
        return figures, digests

    samples: dict[str, dict] = {}
    try:
        run_experiment(exp, out)  # the progress display on a terminal; attempt lines in <out>/run.log
        figures, digests = read(out)
        if args.update and not args.no_samples and pinnable():
            for kernel in OTHER_OPENBLAS_KERNELS:  # the same experiment, another floating-point sample
                d = out / f"kernels-{kernel}"
                cmd = [sys.executable, "-m", "mogbench", "run", "--config", str(args.config), "--out", str(d), "-q"]
                if args.workers:
                    cmd += ["--workers", str(args.workers)]
                subprocess.run(cmd, env=other_kernels_env(kernel), check=True)
                samples[f"OpenBLAS {kernel} kernels, this machine"] = read(d)[0]
    finally:
        if tmp is not None:
            tmp.cleanup()
    if args.update:
        old = None
        if baseline_path.exists():
            old = load_baseline(baseline_path)["methods"]
        for other in args.sample_from:
            b = load_baseline(Path(other))
            samples[f"{Path(other).name}: {b.get('numerics') or 'kernels unrecorded'}, {b.get('engine')}"] = b["methods"]
        save_baseline(baseline_path, figures, str(args.config), cell, provenance(), digests, samples)
        for label, sample in samples.items():
            print(f"sample {label}: " + "; ".join(f"{m} {f['success_rate']:.1f} % / {f['robot_pph']:.1f} PPH"
                                                   for m, f in sample.items()))
        if old:
            print(format_checks(compare({m: old[m] for m in old if m in figures}, figures)))
            new_methods = sorted(set(figures) - set(old))
            if new_methods:
                print(f"new methods in the baseline: {', '.join(new_methods)}")
        else:
            print("\n".join(f"{m}: {f}" for m, f in figures.items()))
        print(f"baseline written: {baseline_path}")
        return 0
    recorded = load_baseline(baseline_path)
    checks = compare(recorded["methods"], figures, recorded.get("samples"))
    print(format_checks(checks))
    notes = provenance_notes(recorded, provenance())
    for note in notes:
        print(note)
    print(replay_report(recorded, digests, same_provenance=not notes))
    for m, f in figures.items():
        print(f"{m}: full PPH (robot + planning time, machine-dependent) {f['picks_per_hour']:.1f}")
    bad = [c for c in checks if not c.ok]
    if bad:
        print(f"\nREGRESSION: {len(bad)} figure(s) fell below the baseline's tolerance (see docs/results.md); "
              "if the change is intended, refresh with: python -m mogbench regress --update")
        return 1
    print("\nno regression")
    return 0
