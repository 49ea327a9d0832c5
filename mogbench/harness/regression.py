"""CI regression of picks per hour, success rate and percent cleared.

A reduced benchmark (``experiments/ci.toml``: every method, few scenes,
short episodes) runs on every CI build and is compared with a committed
baseline (``experiments/ci_baseline.json``). Only regressions fail the
build; improvements are reported so the baseline can be refreshed on purpose
(``mogbench regress --update``), which prints what changed.

Which PPH: Table II's PPH divides by robot time *plus measured planning
time*, and planning time is wall-clock time of whatever machine runs CI, so
it is not reproducible. The regression compares ``robot_pph``: objects in
the box per hour of robot time alone, which is a pure function of the seeds,
the code and the floating-point kernels. (The full PPH is printed beside it for information.)

Tolerances (per method, on the mean over the CI scenes): the run is
deterministic given the code, the library versions and the floating-point
kernels, which ``mogbench.numerics`` pins to the same set on every x86-64
machine with AVX2 and FMA; so on such a machine any difference is a change of
behaviour. The tolerances alone do not cover another set of kernels (or another
engine): a 24-attempt episode is chaotic, and another sample moved Rand-Net's
robot PPH by 11 % (docs/results.md, "Reproducibility across machines"); the baseline records
both, and the report says when they differ. So the baseline also keeps the experiment's figures
under other OpenBLAS kernels (``samples``, measured by ``--update``) and each episode's record
digest: a limit is the tolerance below the lowest sample, and the report says how many episodes
replayed bit for bit.
- success_rate: may drop by at most 5 percentage points;
- cleared_pct: may drop by at most 5 percentage points;
- robot_pph: may drop by at most 7 % (relative).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from mogbench.errors import ResultsError
from mogbench.io import write_json_atomic

BASELINE_SCHEMA = "mogbench.ci-baseline/1"
TOLERANCES = {"success_rate": ("abs", 5.0), "cleared_pct": ("abs", 5.0), "robot_pph": ("rel", 0.07)}


def method_figures(episode_docs: Sequence[Mapping]) -> dict[str, float]:
    """Mean over episodes of the regressed figures, from saved episode documents."""
    if not episode_docs:
        raise ResultsError("no episodes to summarise")
    n = len(episode_docs)
    out = {"success_rate": 0.0, "cleared_pct": 0.0, "robot_pph": 0.0, "picks_per_hour": 0.0}
    for doc in episode_docs:
        rec, m = doc["record"], doc["metrics"]
        out["success_rate"] += m["success_rate"] / n
        out["cleared_pct"] += m["cleared_pct"] / n
        out["picks_per_hour"] += m["picks_per_hour"] / n
        hours = rec["robot_time_s"] / 3600.0
        out["robot_pph"] += (len(rec["in_box"]) / hours if hours > 0 else 0.0) / n
    return {k: round(v, 3) for k, v in out.items()}


@dataclass(frozen=True)
class Check:
    method: str
    metric: str
    baseline: float
    current: float
    limit: float
    """The lowest value that still passes."""

    @property
    def ok(self) -> bool:
        return self.current >= self.limit - 1e-9

    @property
    def changed(self) -> bool:
        return abs(self.current - self.baseline) > 1e-9


def compare(baseline: Mapping[str, Mapping[str, float]], current: Mapping[str, Mapping[str, float]],
            samples: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None) -> list[Check]:
    """One check per method and figure. ``samples``: the same experiment's figures under other
    floating-point kernels (label -> method -> figures, measured by ``regress --update``); the limit is the
    tolerance below the lowest of the baseline and its samples, so that a figure fails only where
    it falls below what a change of arithmetic alone has given."""
    checks = []
    for method, base in baseline.items():
        if method not in current:
            raise ResultsError(f"baseline has method {method!r}, which the regression run did not produce")
        for metric, (kind, tol) in TOLERANCES.items():
            b, c = float(base[metric]), float(current[method][metric])
            floor = min([b, *(float(s[method][metric]) for s in (samples or {}).values() if method in s)])
            limit = floor - tol if kind == "abs" else floor * (1 - tol)
            checks.append(Check(method, metric, b, c, limit))
    return checks


def load_baseline(path: Path) -> dict:
    from mogbench.loading import load_object

    if not Path(path).exists():
        raise ResultsError(f"{path}: no baseline yet; create it with: python -m mogbench regress --update")
    data = load_object(path, "results", fmt="json")
    if data.get("schema") != BASELINE_SCHEMA or not isinstance(data.get("methods"), dict):
        raise ResultsError(f"{path}: not a {BASELINE_SCHEMA} baseline")
    samples = data.get("samples", {})
    if not isinstance(samples, dict) or not all(isinstance(v, dict) for v in samples.values()):
        raise ResultsError(f"{path}: samples must map a label to figures per method")
    for where, methods in [("methods", data["methods"]), *((f"samples.{k}", v) for k, v in samples.items())]:
        for method, figs in methods.items():
            missing = [k for k in TOLERANCES if not isinstance(figs, dict) or k not in figs]
            if missing:
                raise ResultsError(f"{path}: {where}: method {method!r} lacks {', '.join(missing)}")
    return data


def save_baseline(path: Path, figures: Mapping[str, Mapping[str, float]], config: str,
                  cell: str | None = None, made_with: Mapping[str, str] | None = None,
                  episodes: Mapping[str, Mapping[str, str]] | None = None,
                  samples: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None) -> None:
    """``cell``: the simulated cell's materials digest (``materials.cell_digest``), so that a
    baseline is never compared with figures from another cell. ``made_with``: what computed
    the figures besides the code (``provenance()``), so that a comparison can say when it changed.
    ``episodes``: per method, each episode's record digest (``episode_digests``). ``samples``: the
    figures under other floating-point kernels, which lower the limits (``compare``)."""
    write_json_atomic(Path(path), {
        "schema": BASELINE_SCHEMA,
        "config": config,
        "cell": cell,
        **dict(made_with or {}),
        "tolerances": {k: {"kind": kind, "drop": tol} for k, (kind, tol) in TOLERANCES.items()},
        "methods": {m: dict(f) for m, f in sorted(figures.items())},
        **({"episodes": {m: dict(sorted(e.items())) for m, e in sorted(episodes.items())}} if episodes else {}),
        **({"samples": {k: {m: dict(f) for m, f in sorted(v.items())} for k, v in samples.items()}} if samples else {}),
    })


def episode_digests(episode_docs: Sequence[Mapping]) -> dict[str, str]:
    """Scene name -> digest of the episode's record (``records.record_digest``)."""
    from mogbench.harness.records import record_digest

    return {doc["spec"]["scene_name"]: record_digest(doc["record"]) for doc in episode_docs}


def replay_report(baseline: Mapping, current: Mapping[str, Mapping[str, str]], same_provenance: bool) -> str:
    """How many episodes came out bit for bit as the baseline's, and what that says: with the
    same engine and kernels, every difference is a change of the code's behaviour (or a source
    of machine dependence that the pin in numerics.py misses)."""
    recorded = baseline.get("episodes")
    if not isinstance(recorded, Mapping):
        return "episodes: the baseline records no episode digests (refresh it with --update)"
    from mogbench.harness.records import same_records

    # a scene the baseline lacks counts as an episode that differs; both sides have a digest for every
    # scene, so same_records never answers None here
    counts = [same_records({s: recorded[m].get(s, "absent") for s in eps}, eps)
              for m, eps in current.items() if isinstance(recorded.get(m), Mapping)]
    same, total = sum(c[0] for c in counts), sum(c[1] for c in counts)
    line = f"episodes identical to the baseline's, bit for bit: {same} of {total}"
    if same < total and same_provenance:
        line += ("; the engine and kernels are the baseline's, so the code's behaviour changed, or this machine's "
                 "arithmetic differs in a way mogbench/numerics.py does not pin")
    return line


def check_same_cell(baseline: Mapping, cell: str | None, path: Path) -> None:
    """Figures of one cell say nothing about a regression in another: refuse the comparison."""
    if baseline.get("cell") != cell:
        raise ResultsError(f"{path}: the baseline was measured in another simulated cell (materials "
                           f"{baseline.get('cell')!r}, this run {cell!r}); if the cell changed on purpose, "
                           "refresh it with: python -m mogbench regress --update")


def engine_version() -> str:
    """The simulator the figures come from, e.g. ``mujoco 4.0.1``."""
    import mujoco

    return f"mujoco {mujoco.__version__}"


PROVENANCE_EFFECT = {
    "engine": ("engine version", "a change of engine alone can move these figures"),
    "numerics": ("set of floating-point kernels",
                 "other floating-point kernels alone move these figures (mogbench/numerics.py)"),
}
"""What each provenance field is, and what its change does to the figures."""


def provenance() -> dict[str, str]:
    """What this run's figures are computed with besides the code: the physics engine (pyproject.toml
    pins the version every committed result was produced with) and the floating-point kernels
    (``numerics.numerics_signature``; an episode is chaotic, so another kernel is another sample)."""
    from mogbench.numerics import numerics_signature

    return {"engine": engine_version(), "numerics": numerics_signature()}


def provenance_notes(baseline: Mapping, current: Mapping[str, str]) -> list[str]:
    """A line for the report per provenance field in which the baseline differs from this run."""
    notes = []
    for key, value in current.items():
        recorded = baseline.get(key)
        if recorded != value:
            what, effect = PROVENANCE_EFFECT[key]
            notes.append(f"note: the baseline was measured with {recorded or 'an unrecorded ' + what}, "
                         f"this run with {value}; {effect}")
    return notes


def format_checks(checks: Sequence[Check]) -> str:
    lines = [f"{'method':<22}{'metric':<14}{'baseline':>10}{'current':>10}{'limit':>10}  result"]
    for c in checks:
        verdict = "ok" if c.ok else "REGRESSED"
        if c.ok and c.changed:
            verdict = "ok (improved)" if c.current > c.baseline else "ok (within tolerance)"
        lines.append(f"{c.method:<22}{c.metric:<14}{c.baseline:>10.2f}{c.current:>10.2f}{c.limit:>10.2f}  {verdict}")
    return "\n".join(lines)
