"""The paired t test's power (harness.power) against textbook sample sizes, a simulation, and its own inverse."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mogbench.errors import ResultsError
from mogbench.harness.paired import paired_difference
from mogbench.harness.power import detectable_difference, paired_t_power, scenes_for_power, scenes_needed


@pytest.mark.parametrize(("d", "n"), [(0.2, 199), (0.5, 34), (0.8, 15), (1.2, 8)])
def test_scenes_needed_matches_the_tables(d, n):
    # One-sample (paired) t, two-sided 5 %, 80 % power, effect d in units of the differences' sd: the exact
    # noncentral-t answers (Cohen 1988; G*Power) lie just above Guenther's approximation ((z_a + z_b) / d)^2 + z_a^2 / 2.
    assert scenes_needed(d * 40.0, 40.0) == n
    assert paired_t_power(d * 40.0, 40.0, n) >= 0.8 > paired_t_power(d * 40.0, 40.0, n - 1)
    guenther = ((1.959964 + 0.841621) / d) ** 2 + 1.959964**2 / 2
    assert n - 1 < guenther + 1 and n >= guenther


def test_power_is_the_rejection_rate_of_simulated_paired_tests():
    # Paired differences N(effect, sd) on n scenes, tested as harness.paired tests them (its t interval): the share
    # of 4000 draws whose interval excludes 0 is the power within sampling error (sd of the share <= 0.008).
    gen = np.random.default_rng(20261225)
    for effect, sd, n in ((30.0, 40.0, 10), (20.0, 50.0, 20), (10.0, 40.0, 6)):
        d = gen.normal(effect, sd, size=(4000, n))
        t = d.mean(axis=1) / (d.std(axis=1, ddof=1) / math.sqrt(n))
        from scipy import stats

        rate = float(np.mean(np.abs(t) > stats.t.ppf(0.975, n - 1)))
        assert rate == pytest.approx(paired_t_power(effect, sd, n), abs=0.03), (effect, sd, n)
        # the same decision as harness.paired's interval, on a few of the draws
        for row in d[:20]:
            lo, hi = paired_difference(row, np.zeros(n)).t_ci
            assert (lo > 0 or hi < 0) == (abs(row.mean() / (row.std(ddof=1) / math.sqrt(n))) > stats.t.ppf(0.975, n - 1))


def test_power_properties():
    assert paired_t_power(0.0, 40.0, 10) == pytest.approx(0.05, abs=1e-9)  # no difference: the test's level
    assert paired_t_power(-25.0, 40.0, 10) == paired_t_power(25.0, 40.0, 10)  # two-sided
    powers = [paired_t_power(20.0, 40.0, n) for n in range(2, 60)]
    assert all(b > a for a, b in zip(powers, powers[1:]))
    assert paired_t_power(1.0, 0.0, 5) == 1.0 and paired_t_power(0.0, 0.0, 5) == 0.0
    # as harness.paired decides a comparison without spread
    assert paired_difference([2.0] * 5, [1.0] * 5).excludes_zero and not paired_difference([1.0] * 5, [1.0] * 5).excludes_zero


def test_detectable_difference_inverts_power_and_scenes_needed():
    for sd, n in ((39.8, 10), (51.1, 20), (5.0, 3)):
        delta = detectable_difference(sd, n)
        assert paired_t_power(delta, sd, n) == pytest.approx(0.8, abs=1e-6)
        assert scenes_needed(delta * 1.0001, sd) == n
        assert scenes_needed(delta * 0.98, sd) > n
    assert detectable_difference(40.0, 10, power=0.9) > detectable_difference(40.0, 10)
    assert detectable_difference(40.0, 40) < detectable_difference(40.0, 10)
    assert detectable_difference(0.0, 10) == 0.0


def test_scenes_for_power_uses_each_comparisons_spread():
    gen = np.random.default_rng(3)
    a, b = gen.normal(400, 30, 10), gen.normal(380, 30, 10)
    p = paired_difference(a, b, ("A", "B"), "picks_per_hour")
    (row,) = scenes_for_power([p], 20.0)
    sd = float(np.std(a - b, ddof=1))
    assert (row.a, row.b, row.n) == ("A", "B", 10) and row.sd == pytest.approx(sd)
    assert row.needed == scenes_needed(20.0, sd) and row.detectable == pytest.approx(detectable_difference(sd, 10))
    assert row.to_json()["scenes_needed"] == row.needed


@pytest.mark.parametrize(("call", "message"), [
    (lambda: scenes_needed(0.0, 40.0), "a difference of 0"),
    (lambda: scenes_needed(20.0, -1.0), "standard deviation"),
    (lambda: scenes_needed(20.0, math.nan), "standard deviation"),
    (lambda: scenes_needed(20.0, 40.0, power=0.01), "target power"),
    (lambda: scenes_needed(20.0, 40.0, alpha=1.5), "alpha"),
    (lambda: scenes_needed(1e-6, 1e6), "needs more than"),
    (lambda: paired_t_power(20.0, 40.0, 1), "at least 2 scenes"),
    (lambda: scenes_for_power([], -3.0), "must be a number > 0"),
])
def test_bad_input_is_refused(call, message):
    with pytest.raises(ResultsError, match=message):
        call()
