"""Paired comparisons of methods run on the same scenes.

Every method of Table II runs on the same scenes, so a method's advantage is
best measured scene by scene: d_s = metric(A, s) - metric(B, s). Its mean
over the common scenes gets two 95 % intervals: the paired Student t
(``scipy.stats.ttest_rel``'s, i.e. mean(d) +- t_{0.975, n-1} * sd(d)/sqrt(n))
and a percentile bootstrap of mean(d) (``scipy.stats.bootstrap``) drawn from
an explicit ``numpy.random.Generator``, so a report is the same every time.
The paper compares MOG-Net with each other method; ``paired_table`` makes
those pairs, and ``ordering`` ranks the methods by mean with the pairs whose
interval excludes zero.

Each interval is a 95 % interval of one comparison. A table compares the
reference with k methods per metric, so ``paired_table`` also gives each
comparison Holm's step-down adjusted p-value over those k (``holm``): the
family-wise error of reading "p (Holm) < 0.05" as separated is at most 5 %
for the table, where k unadjusted readings allow up to k x 5 %.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from mogbench.errors import ResultsError

PAIRED_METRICS = ("picks_per_hour", "success_rate")
CPU_PPH = "picks_per_hour_cpu"
"""PPH with the planner's CPU time for its wall-clock time (``metrics``): compared too when every episode has it."""
METRIC_NAMES = {"picks_per_hour": "PPH", "success_rate": "success rate (points)",
                CPU_PPH: "PPH with planning CPU time"}
REFERENCE = "mognet"
"""The paper's method: every other method is compared with it."""
HOLM_ALPHA = 0.05
"""Family-wise error rate at which a Holm-adjusted p-value counts as separated."""
BOOTSTRAP_RESAMPLES = 10000
BOOTSTRAP_SEED = 20230001


@dataclass(frozen=True)
class PairedDifference:
    a: str
    b: str
    metric: str
    n: int
    """Common scenes."""
    mean: float
    """mean over scenes of metric(a) - metric(b)."""
    t_ci: tuple[float, float]
    """95 % paired-t interval of the mean difference."""
    p_value: float
    """Two-sided paired t test of mean difference 0."""
    boot_ci: tuple[float, float]
    """95 % percentile-bootstrap interval of the mean difference."""
    scenes: tuple[str, ...]
    diffs: tuple[float, ...]
    p_holm: float | None = None
    """``p_value`` adjusted by Holm's method over the comparisons of one metric in
    one table (``paired_table``); None for a comparison made on its own."""

    @property
    def separated_after_holm(self) -> bool:
        """Its Holm-adjusted p-value is below ``HOLM_ALPHA`` (False when it was not adjusted)."""
        return self.p_holm is not None and self.p_holm < HOLM_ALPHA

    @property
    def excludes_zero(self) -> bool:
        """Both intervals lie on one side of 0 (the conservative reading)."""
        return all(lo > 0 or hi < 0 for lo, hi in (self.t_ci, self.boot_ci))

    def to_json(self) -> dict:
        r = lambda x: round(float(x), 6)  # noqa: E731
        return {"a": self.a, "b": self.b, "metric": self.metric, "n": self.n, "mean": r(self.mean),
                "t_ci95": [r(v) for v in self.t_ci], "p_value": r(self.p_value),
                "p_holm": None if self.p_holm is None else r(self.p_holm),
                "bootstrap_ci95": [r(v) for v in self.boot_ci], "excludes_zero": self.excludes_zero,
                "scenes": list(self.scenes), "diffs": [r(v) for v in self.diffs]}


def holm(p_values: Sequence[float]) -> tuple[float, ...]:
    """Holm's (1979) step-down adjusted p-values, in the given order: the
    i-th smallest of m becomes max over j <= i of min(1, (m - j + 1) p_(j)).
    Rejecting where the adjusted value is below alpha keeps the family-wise
    error rate at alpha without assuming the tests independent (they are not
    here: every comparison shares the reference's episodes)."""
    p = np.asarray(p_values, dtype=float)
    if p.ndim != 1 or np.any(~np.isfinite(p)) or np.any((p < 0) | (p > 1)):
        raise ResultsError(f"p-values must be a list of numbers in [0, 1], got {list(p_values)!r}")
    m = len(p)
    order = np.argsort(p, kind="stable")
    adjusted = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        adjusted[i] = running
    return tuple(float(v) for v in adjusted)


def paired_difference(a: Sequence[float], b: Sequence[float], names: tuple[str, str] = ("a", "b"),
                      metric: str = "", scenes: Sequence[str] | None = None,
                      random_state: np.random.Generator | None = None,
                      n_resamples: int = BOOTSTRAP_RESAMPLES) -> PairedDifference:
    """Paired difference a - b of per-scene values (same order)."""
    from scipy import stats

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ResultsError(f"paired values must be two equal-length lists, got {x.shape} and {y.shape}")
    n = len(x)
    if n < 2:
        raise ResultsError(f"a paired comparison needs at least 2 common scenes, got {n}")
    d = x - y
    rng = random_state if random_state is not None else np.random.default_rng(BOOTSTRAP_SEED)
    if np.ptp(d) == 0:  # no spread: both intervals collapse on the one value (scipy would warn / give NaN)
        t_ci = boot = (float(d[0]), float(d[0]))
        p = 1.0 if d[0] == 0 else 0.0
    else:
        res = stats.ttest_rel(x, y)
        ci = res.confidence_interval(0.95)
        t_ci, p = (float(ci.low), float(ci.high)), float(res.pvalue)
        bs = stats.bootstrap((d,), np.mean, n_resamples=n_resamples, confidence_level=0.95,
                             method="percentile", random_state=rng)
        boot = (float(bs.confidence_interval.low), float(bs.confidence_interval.high))
    return PairedDifference(names[0], names[1], metric, n, float(d.mean()), t_ci, p, boot,
                            tuple(scenes) if scenes is not None else tuple(str(i) for i in range(n)),
                            tuple(float(v) for v in d))


def paired_metrics(summaries: Sequence[Mapping]) -> tuple[str, ...]:
    """PAIRED_METRICS, and CPU_PPH when every episode of every summary measured it (runs from 2026-12-18 on)."""
    if summaries and all(e.get(CPU_PPH) is not None for s in summaries for e in s["episodes"]):
        return (*PAIRED_METRICS, CPU_PPH)
    return PAIRED_METRICS


def per_scene(summary: Mapping, metric: str) -> dict[str, float]:
    """scene name -> metric value of one method's summary."""
    missing = [e["scene"] for e in summary["episodes"] if e.get(metric) is None]
    if missing:
        why = "; runs written before 2026-12-18 did not measure the planner's CPU time" if metric == CPU_PPH else ""
        raise ResultsError(f"{summary['method']}: no {metric} for {len(missing)} episode(s) "
                           f"({', '.join(missing[:3])}{', ...' if len(missing) > 3 else ''}){why}")
    return {e["scene"]: float(e[metric]) for e in summary["episodes"]}


def compare(sa: Mapping, sb: Mapping, metric: str, random_state: np.random.Generator | None = None) -> PairedDifference:
    """Paired difference of two methods' summaries on their common scenes."""
    va, vb = per_scene(sa, metric), per_scene(sb, metric)
    common = [s for s in va if s in vb]
    if len(common) < 2:
        raise ResultsError(f"{sa['method']} and {sb['method']} share {len(common)} scene(s); "
                           "a paired comparison needs at least 2")
    return paired_difference([va[s] for s in common], [vb[s] for s in common], (sa["method"], sb["method"]),
                             metric, common, random_state)


def distinct(summaries: Sequence[Mapping], run_names: Sequence[str], reference: str = REFERENCE) -> list[dict]:
    """The summaries with unique ``method`` keys, which every comparison here
    is keyed by: a method's second and later runs (another model, reading of
    the conditions or object set) become ``method@run`` with ``[run]`` added
    to their label. A ``reference`` of the form ``method@run`` names that run,
    whichever place it has (the first too). A repeated plain ``reference`` is
    an error: which run would be the one every method is compared with?"""
    named_method, at, named_run = reference.partition("@")
    keys = [(s["method"], run) for s, run in zip(summaries, run_names, strict=True)]
    repeated = sorted({k for k in keys if keys.count(k) > 1})
    if repeated:
        m, run = repeated[0]
        raise ResultsError(f"two runs of {m!r} are both named {run!r}, so {m}@{run} names neither: give one "
                           "another name (mogbench table --label NAME=RUN_DIR)")
    out: list[dict] = []
    seen: dict[str, str] = {}
    for s, run in zip(summaries, run_names, strict=True):
        m = s["method"]
        if at and m == named_method and run == named_run:
            s = {**s, "method": reference, "label": f"{s.get('label', m)} [{run}]"}
        elif m in seen:
            if m == reference:
                raise ResultsError(f"two runs of the reference method {m!r} ({seen[m]} and {run}): paired statistics "
                                   f"compare every method with one of them; give one, or --reference {m}@RUN_DIR_NAME")
            s = {**s, "method": f"{m}@{run}", "label": f"{s.get('label', m)} [{run}]"}
        else:
            seen[m] = run
        out.append(dict(s))
    return out


def _check_distinct(summaries: Sequence[Mapping]) -> None:
    names = [s["method"] for s in summaries]
    repeated = sorted({m for m in names if names.count(m) > 1})
    if repeated:
        raise ResultsError(f"more than one run of {', '.join(map(repr, repeated))}: paired statistics compare methods "
                           "by name (``distinct`` tells the runs apart)")


def paired_table(summaries: Sequence[Mapping], reference: str = REFERENCE,
                 metrics: Sequence[str] | None = None, seed: int = BOOTSTRAP_SEED) -> list[PairedDifference]:
    """``reference`` against every other method, for each metric (default
    ``paired_metrics``). Each comparison's bootstrap has its own generator
    from (seed, pair, metric), so adding a method does not change the
    others' intervals; its Holm-adjusted p-value is over the comparisons of
    its metric, so that one does change with the number of methods."""
    _check_distinct(summaries)
    metrics = paired_metrics(summaries) if metrics is None else metrics
    by = {s["method"]: s for s in summaries}
    if reference not in by:
        raise ResultsError(f"paired statistics compare {reference!r} with the others, but no run of it was given "
                           f"(runs: {', '.join(by)})")
    out = []
    for name, s in by.items():
        if name == reference:
            continue
        for m in metrics:
            out.append(compare(by[reference], s, m, pair_rng(seed, reference, name, m)))
    for m in metrics:
        family = [k for k, p in enumerate(out) if p.metric == m]
        for k, adjusted in zip(family, holm([out[k].p_value for k in family]), strict=True):
            out[k] = replace(out[k], p_holm=adjusted)
    return out


def pair_rng(seed: int, a: str, b: str, metric: str) -> np.random.Generator:
    """The bootstrap generator of one comparison, from its names only."""
    return np.random.default_rng([seed, *(zlib.crc32(x.encode()) for x in (a, b, metric))])


def all_pairs(summaries: Sequence[Mapping], metric: str, seed: int = BOOTSTRAP_SEED) -> list[PairedDifference]:
    """Every pair (i < j) in the given order, for ``ordering``."""
    out = []
    for i in range(len(summaries)):
        for j in range(i + 1, len(summaries)):
            a, b = summaries[i], summaries[j]
            out.append(compare(a, b, metric, pair_rng(seed, a["method"], b["method"], metric)))
    return out


def ordering(summaries: Sequence[Mapping], metric: str, seed: int = BOOTSTRAP_SEED) -> tuple[list[str], list[PairedDifference]]:
    """Methods by decreasing mean ``metric``, and the pairs (higher, lower)
    of that order whose paired difference excludes zero, each with its p-value
    adjusted by Holm's method over all the order's pairs."""
    _check_distinct(summaries)
    means = {s["method"]: float(np.mean(list(per_scene(s, metric).values()))) for s in summaries}
    order = sorted(means, key=lambda m: -means[m])
    ranked = sorted(summaries, key=lambda s: order.index(s["method"]))
    pairs = all_pairs(ranked, metric, seed)
    pairs = [replace(p, p_holm=h) for p, h in zip(pairs, holm([p.p_value for p in pairs]), strict=True)]
    return order, [p for p in pairs if p.excludes_zero]


def _f(v: float, d: int) -> str:
    return f"{v:+.{d}f}"


def paired_markdown(summaries: Sequence[Mapping], reference: str = REFERENCE,
                    labels: Mapping[str, str] | None = None) -> str:
    """The README-ready block: the paired differences and the orderings."""
    labels = dict(labels or {s["method"]: s.get("label", s["method"]) for s in summaries})
    lab = lambda m: labels.get(m, m)  # noqa: E731
    dec = {"picks_per_hour": 1, "success_rate": 1, CPU_PPH: 1}
    metrics = paired_metrics(summaries)
    table = paired_table(summaries, reference, metrics)
    k = sum(p.metric == metrics[0] for p in table)
    lines = [f"Paired differences, {lab(reference)} minus each method, per scene (95 % CI: paired t; "
             f"percentile bootstrap, {BOOTSTRAP_RESAMPLES} resamples, seeded; p (Holm): the paired t's p adjusted "
             f"over the {k} comparison(s) of each metric):", "",
             "| comparison | metric | n | mean difference | paired-t 95 % CI | p (t) | p (Holm) | bootstrap 95 % CI "
             "| CI excludes 0 |",
             "|---|---|---|---|---|---|---|---|---|"]
    for p in table:
        d = dec[p.metric]
        lines.append(f"| {lab(p.a)} − {lab(p.b)} | {METRIC_NAMES[p.metric]} | {p.n} | {_f(p.mean, d)} | "
                     f"[{_f(p.t_ci[0], d)}, {_f(p.t_ci[1], d)}] | {p.p_value:.3f} | {p.p_holm:.3f} | "
                     f"[{_f(p.boot_ci[0], d)}, {_f(p.boot_ci[1], d)}] | {'yes' if p.excludes_zero else 'no'} |")
    lines.append("")
    n_pairs = len(summaries) * (len(summaries) - 1) // 2
    for m in metrics:
        order, sep = ordering(summaries, m)
        pairs = ", ".join(f"{lab(p.a)} > {lab(p.b)}" for p in sep) or "none"
        kept = ", ".join(f"{lab(p.a)} > {lab(p.b)}" for p in sep if p.separated_after_holm) or "none"
        lines.append(f"- Ordering by {METRIC_NAMES[m]}: {' > '.join(lab(o) for o in order)}. "
                     f"Pairs whose paired CIs (both) exclude zero: {pairs}. "
                     f"Of those, p (Holm, over all {n_pairs} pairs) < {HOLM_ALPHA:g}: {kept}.")
    return "\n".join(lines)
