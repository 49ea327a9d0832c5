"""How many scenes a paired comparison needs: the power of the paired t test.

A paired comparison (``harness.paired``) of two methods on n common scenes is a
one-sample t test of the per-scene differences d_s. With a true mean
difference delta and a scene-to-scene standard deviation sd of d_s, the
statistic mean(d) / (sd(d) / sqrt(n)) follows a noncentral t distribution with
n - 1 degrees of freedom and noncentrality delta sqrt(n) / sd, so the test's
power (the chance that its two-sided 95 % interval excludes zero) is exact for
normal differences, not a large-sample approximation. From the sd a run
measured, that answers the two questions a reader of a paired table has: the
smallest difference its scenes can detect, and how many scenes a difference of
a given size would need. The sd is itself estimated from few scenes, so both
are estimates: read them to the nearest few scenes, not exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mogbench.errors import ResultsError
from mogbench.harness.paired import PairedDifference

ALPHA = 0.05
"""Two-sided level of the paired t test (its 95 % interval)."""
POWER = 0.8
"""Conventional target power (Cohen 1988)."""
MAX_SCENES = 1_000_000
"""Beyond this the question has no practical answer."""


def _check(sd: float, alpha: float, power: float | None = None) -> None:
    if not (math.isfinite(sd) and sd >= 0):
        raise ResultsError(f"the scene-to-scene standard deviation must be a finite number >= 0, got {sd!r}")
    if not 0 < alpha < 1:
        raise ResultsError(f"the test's level alpha must lie in (0, 1), got {alpha!r}")
    if power is not None and not alpha < power < 1:
        raise ResultsError(f"the target power must lie in (alpha, 1) = ({alpha}, 1), got {power!r}")


def paired_t_power(effect: float, sd: float, n: int, alpha: float = ALPHA) -> float:
    """Probability that a two-sided paired t test at level ``alpha`` on ``n``
    scenes rejects a zero mean difference when the true one is ``effect`` and
    the differences' standard deviation is ``sd`` (normal differences)."""
    from scipy import stats

    _check(sd, alpha)
    if n < 2:
        raise ResultsError(f"a paired t test needs at least 2 scenes, got {n}")
    if sd == 0:  # no spread: harness.paired separates every nonzero difference and never a zero one
        return 1.0 if effect != 0 else 0.0
    df = n - 1
    nc = abs(effect) * math.sqrt(n) / sd
    t_crit = stats.t.ppf(1 - alpha / 2, df)
    return float(stats.nct.sf(t_crit, df, nc) + stats.nct.cdf(-t_crit, df, nc))


def scenes_needed(effect: float, sd: float, power: float = POWER, alpha: float = ALPHA) -> int:
    """The fewest scenes (at least 2) with which the paired t test detects a
    mean difference of ``effect`` with at least ``power``."""
    _check(sd, alpha, power)
    if effect == 0:
        raise ResultsError("a difference of 0 cannot be detected with any number of scenes; give one > 0")
    meets = lambda n: paired_t_power(effect, sd, n, alpha) >= power  # noqa: E731  (power grows with n)
    if meets(2):
        return 2
    lo, hi = 2, 4
    while not meets(hi):
        lo, hi = hi, hi * 2
        if hi > MAX_SCENES:
            raise ResultsError(f"a difference of {effect:g} with a scene-to-scene sd of {sd:g} needs more than "
                               f"{MAX_SCENES} scenes")
    while hi - lo > 1:  # meets(hi), not meets(lo)
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if meets(mid) else (mid, hi)
    return hi


def detectable_difference(sd: float, n: int, power: float = POWER, alpha: float = ALPHA) -> float:
    """The smallest mean difference that ``n`` scenes detect with ``power``
    (the root in delta of ``paired_t_power(delta, sd, n) = power``)."""
    from scipy import optimize

    _check(sd, alpha, power)
    if sd == 0:
        return 0.0
    f = lambda delta: paired_t_power(delta, sd, n, alpha) - power  # noqa: E731
    hi = sd
    while f(hi) < 0:  # power rises to 1 with delta: bracket the root
        hi *= 2
    return float(optimize.brentq(f, 0.0, hi, xtol=1e-9 * sd))


@dataclass(frozen=True)
class ScenesForPower:
    """One paired comparison's power: what its scenes detect, what a given difference needs."""

    a: str
    b: str
    metric: str
    n: int
    """Common scenes of the comparison."""
    sd: float
    """Standard deviation (ddof 1) of the per-scene differences."""
    detectable: float
    """Smallest mean difference that ``n`` scenes detect with ``power``."""
    effect: float
    """The difference asked about (in the metric's units)."""
    needed: int
    """Scenes needed to detect ``effect`` with ``power``."""
    power: float = POWER
    alpha: float = ALPHA

    def to_json(self) -> dict:
        r = lambda x: round(float(x), 6)  # noqa: E731
        return {"a": self.a, "b": self.b, "metric": self.metric, "n": self.n, "sd": r(self.sd),
                "detectable": r(self.detectable), "effect": r(self.effect), "scenes_needed": self.needed,
                "power": self.power, "alpha": self.alpha}


def scenes_for_power(pairs: Sequence[PairedDifference], effect: float, power: float = POWER,
                     alpha: float = ALPHA) -> list[ScenesForPower]:
    """For each comparison, from the spread of its own per-scene differences."""
    if not (math.isfinite(effect) and effect > 0):
        raise ResultsError(f"the difference to detect must be a number > 0, got {effect!r}")
    out = []
    for p in pairs:
        sd = float(np.std(p.diffs, ddof=1))
        out.append(ScenesForPower(p.a, p.b, p.metric, p.n, sd, detectable_difference(sd, p.n, power, alpha),
                                  effect, scenes_needed(effect, sd, power, alpha), power, alpha))
    return out
