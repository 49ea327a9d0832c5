"""Run an experiment into results directories: check that every method can
run, skip finished episodes, run the rest on the chosen executor, save each
episode as it completes, then write the summaries and tables."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from mogbench.harness.episode import EpisodeSpec, run_episode
from mogbench.harness.executors import resolve_executor, run_tasks_indexed
from mogbench.harness.experiment import Experiment
from mogbench.harness.results import MANIFEST, ResultsDir, run_options
from mogbench.io import remove_start, write_text_atomic

Log = Callable[[str], None]


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def is_dry_run(exp: Experiment) -> bool:
    """``--backend real`` without ``--live``: nothing moves, so nothing is measured."""
    return exp.backend == "real" and not exp.backend_options.get("live")


def default_out(methods: tuple[str, ...], dry_run: bool = False) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    name = f"{stamp}-{methods[0] if len(methods) == 1 else 'all'}"
    return Path("runs") / "dry-runs" / name if dry_run else Path("runs") / name


def method_dirs(exp: Experiment, out: Path) -> dict[str, Path]:
    """One results directory per method: ``out`` itself for a single method."""
    if len(exp.methods) == 1:
        return {exp.methods[0]: out}
    return {m: out / m.replace(":", "-") for m in exp.methods}


REPLAYS = "replays"
"""Subdirectory of a method's results directory holding ``<scene>.rrd`` (``run --record``)."""
RUN_LOG = "run.log"
"""In the run's output directory: every episode's and attempt's line, appended by each run into it."""


def run_experiment(exp: Experiment, out: Path, progress: bool = True, log: Log = _stderr,
                   record: bool = False, verbose: bool = False, bar: bool | None = None) -> list[dict]:
    """Run what is not finished yet; return one summary per method. With
    ``record``, each episode run now also saves a Rerun replay. ``progress``
    shows the progress display (``harness.progress``; ``bar`` None: on a
    terminal) and writes the per-attempt lines to ``out/run.log``, which
    ``verbose`` also prints; ``log`` gets the run's own lines."""
    from mogbench.methods.registry import get_method

    kind = resolve_executor(exp.executor, exp.workers)
    methods = {ref: get_method(ref) for ref in exp.methods}
    for ref, m in methods.items():  # a missing model stops the run before any episode, with its how-to
        m.make_planner(exp.uncertainty, exp.conditions, exp.models.get(ref))
    _check_backend_files(exp)
    existed = out.exists()
    try:
        if is_dry_run(exp):
            return _dry_run(exp, out, log)
        return _run(exp, out, progress, log, record, kind, methods, verbose, bar)
    except BaseException:
        if not existed:
            _remove_if_empty(out)  # a refused or failed start leaves nothing behind
        raise


def _check_backend_files(exp: Experiment) -> None:
    """The real cell's config and calibration files are read before anything
    runs or is written (the episodes read them again, in their own processes)."""
    if exp.backend != "real":
        return
    opts = exp.backend_options
    if opts.get("cell_config"):
        from mogbench.backends.real.config import load_cell_config

        load_cell_config(str(opts["cell_config"]))
    if opts.get("calibration"):
        from mogbench.backends.real.calibration import load_calibration

        load_calibration(str(opts["calibration"]))


def _remove_if_empty(out: Path) -> None:
    """Remove what this run created if no episode finished: run.json files and empty directories."""
    from mogbench.harness.results import DRY_RUN_LOG

    if any(out.rglob("episodes/*.json")):
        return
    dry_log = out / DRY_RUN_LOG
    if dry_log.exists() and dry_log.stat().st_size > 0:
        return  # a dry run that got as far as planning waypoints: its log is what it is for
    # the progress log of a run that never ran an episode, and its methods' manifests
    remove_start(out, [dry_log, out / RUN_LOG, *out.rglob(MANIFEST)])


def _dry_run(exp: Experiment, out: Path, log: Log) -> list[dict]:
    """Every episode with the dry-run cell: its waypoints and gripper commands go to
    ``<out>/dry-run.log``; no episode file, summary or table (they are not results)."""
    from mogbench.harness.results import DRY_RUN_LOG, write_dry_run_manifest

    out.mkdir(parents=True, exist_ok=True)
    log_path = out / DRY_RUN_LOG
    specs = [replace(s, backend_options={**s.backend_options, "dry_run_log": str(log_path)})
             for ref in exp.methods for s in exp.episode_specs(ref, progress=False)]
    write_dry_run_manifest(out, run_options(specs[0]))
    log(f"mogbench run: dry run of the real cell ({len(specs)} episode(s)); nothing moves, nothing is measured; "
        f"log -> {log_path}")
    for spec in specs:
        run_episode(spec)
    return []


def _run(exp: Experiment, out: Path, progress: bool, log: Log, record: bool, kind: str, methods: dict,
         verbose: bool, bar: bool | None) -> list[dict]:
    from mogbench.harness.progress import Progress

    dirs = method_dirs(exp, out)
    results: dict[str, ResultsDir] = {}
    specs: dict[str, list[EpisodeSpec]] = {}
    finished: dict[str, list[dict]] = {}
    pending: list[EpisodeSpec] = []
    for ref, m in methods.items():
        specs[ref] = exp.episode_specs(ref, progress=progress)
        results[ref] = ResultsDir(dirs[ref], m, run_options(specs[ref][0], exp.protocol.to_json()))
        finished[ref] = []
        for spec in specs[ref]:
            doc = results[ref].load_episode(spec)
            if doc is None:
                if record:
                    spec = replace(spec, record_path=str(dirs[ref] / REPLAYS / f"{spec.file_stem}.rrd"))
                if progress and exp.ray_address is None:  # a remote worker cannot reach this file system
                    spec = replace(spec, attempt_log=str(out / RUN_LOG))
                pending.append(spec)
            else:
                finished[ref].append(doc)
    total = sum(len(v) for v in specs.values())
    done = total - len(pending)
    header = (f"mogbench run: {len(methods)} method(s) x {len(exp.scenes)} scene(s) = {total} episodes"
              f" ({done} already finished) -> {out}; executor {kind}, {exp.workers} worker(s)")
    log(header)
    display = Progress(total, "episodes", out / RUN_LOG, verbose=verbose, bar=bar, initial=done) if progress else None
    t0 = time.perf_counter()
    try:
        if display is not None:
            display.line(header, echo=False)  # already said by ``log``
            display.follow()
        for i, doc in run_tasks_indexed(run_episode, pending, exp.workers, kind, exp.ray_address):
            spec = pending[i]
            path = results[spec.method].save_episode(doc)
            finished[spec.method].append(doc)
            done += 1
            r, mt = doc["record"], doc["metrics"]
            aim = "" if spec.task.target is None else f" [{spec.task.protocol} target {spec.task.target}]"
            line = (f"[{done}/{total}] {spec.episode_id}{aim}: {len(r['in_box'])}/{r['n_objects']} cleared in "
                    f"{mt['pick_attempts']} attempts ({r['termination']}), success {mt['success_rate']:.1f}%, "
                    f"{mt['picks_per_hour']:.1f} PPH, planning {mt['planning_time_s']:.2f} s/attempt, "
                    f"{doc['wall_time_s']:.1f} s wall -> {path}")
            if display is None:
                log(line)
            else:
                display.line(line)
                display.advance(key=spec.episode_id, attempts=len(r["attempts"]), cleared=len(r["in_box"]))
    finally:
        if display is not None:
            display.close()
    if pending:
        log(f"ran {len(pending)} episode(s) in {time.perf_counter() - t0:.1f} s")
    if exp.protocol.name == "declutter":
        summaries = [results[ref].write_summary(finished[ref]) for ref in methods]
    else:
        summaries = [results[ref].write_protocol_summary(finished[ref], exp.protocol) for ref in methods]
    if len(methods) > 1:
        write_text_atomic(out / "table.md", summaries_table(summaries) + "\n")
    return summaries


def summaries_table(summaries: list[dict], run_names: list[str] | None = None) -> str:
    """Table II for decluttering summaries, one protocol table per protocol for the others."""
    from mogbench.harness.protocol_results import protocol_table
    from mogbench.harness.table import table_markdown

    plain = [k for k, s in enumerate(summaries) if not s.get("protocol")]
    by_protocol: dict[str, list[int]] = {}
    for k, s in enumerate(summaries):
        if s.get("protocol"):
            by_protocol.setdefault(s["protocol"]["protocol"], []).append(k)
    names = (lambda ks: [run_names[k] for k in ks] if run_names else None)  # noqa: E731
    parts = []
    if plain:
        parts.append(table_markdown([summaries[k] for k in plain], with_paper=True, run_names=names(plain)))
    for name, ks in by_protocol.items():
        parts.append(f"{name.upper()}\n\n" + protocol_table([summaries[k] for k in ks], names(ks)))
    return "\n\n".join(parts)
