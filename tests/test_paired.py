"""Paired statistics (harness.paired) on hand-made per-scene values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mogbench.errors import ResultsError
from mogbench.harness.paired import all_pairs, compare, holm, ordering, paired_difference, paired_markdown, paired_table


def _summary(method: str, values: dict[str, list[float]], label: str | None = None) -> dict:
    scenes = [f"seed_{k:03d}" for k in range(len(next(iter(values.values()))))]
    eps = [{"scene": s, **{m: v[k] for m, v in values.items()}} for k, s in enumerate(scenes)]
    return {"method": method, "label": label or method, "episodes": eps}


def test_paired_t_by_hand():
    # d = a - b = [1, 2, 3, 4]: mean 2.5, sd = sqrt(5/3), se = sd/2, t_{0.975,3} = 3.182446305
    a, b = [11.0, 12.0, 13.0, 14.0], [10.0, 10.0, 10.0, 10.0]
    p = paired_difference(a, b, ("A", "B"), "picks_per_hour")
    se = math.sqrt(5 / 3) / 2
    assert p.mean == pytest.approx(2.5)
    assert p.t_ci[0] == pytest.approx(2.5 - 3.182446305 * se, abs=1e-6)
    assert p.t_ci[1] == pytest.approx(2.5 + 3.182446305 * se, abs=1e-6)
    # t = 2.5 / se = 3.8729833; two-sided p of t(3) at that value is 0.030466 (tables)
    assert p.p_value == pytest.approx(0.0305, abs=5e-4)
    assert p.excludes_zero
    # the bootstrap of the mean of [1,2,3,4] can never leave [1, 4]
    assert 1.0 <= p.boot_ci[0] < 2.5 < p.boot_ci[1] <= 4.0


def test_pairing_is_what_matters():
    # Large scene-to-scene spread, constant +1 advantage: unpaired CIs overlap, paired CI is [1, 1].
    base = [100.0, 300.0, 200.0, 500.0, 50.0]
    p = paired_difference([v + 1 for v in base], base)
    assert p.t_ci == (1.0, 1.0) and p.boot_ci == (1.0, 1.0) and p.excludes_zero
    q = paired_difference(base, base)
    assert q.mean == 0 and not q.excludes_zero and q.p_value == 1.0


def test_bootstrap_is_deterministic_and_covers():
    rng = np.random.default_rng(1)
    a, b = rng.normal(5, 2, 12), rng.normal(4, 2, 12)
    p1 = paired_difference(a, b, random_state=np.random.default_rng(7))
    p2 = paired_difference(a, b, random_state=np.random.default_rng(7))
    assert p1.boot_ci == p2.boot_ci
    p3 = paired_difference(a, b, random_state=np.random.default_rng(8))
    assert p3.boot_ci != p1.boot_ci
    # Coverage on a known case: differences N(1, 1), n = 15; the 95 % percentile
    # bootstrap should contain the true mean 1 in roughly 90-98 % of 200 draws.
    gen = np.random.default_rng(123)
    hits = 0
    for _ in range(200):
        d = gen.normal(1.0, 1.0, 15)
        lo, hi = paired_difference(d, np.zeros(15), random_state=gen, n_resamples=999).boot_ci
        hits += lo <= 1.0 <= hi
    assert 0.88 <= hits / 200 <= 0.99


def test_compare_uses_common_scenes_only():
    a = _summary("mognet", {"picks_per_hour": [10, 20, 30]})
    b = _summary("sog", {"picks_per_hour": [9, 18, 27, 99]})
    p = compare(a, b, "picks_per_hour")
    assert p.n == 3 and p.diffs == (1.0, 2.0, 3.0)
    with pytest.raises(ResultsError, match="share 1 scene"):
        compare(_summary("mognet", {"picks_per_hour": [1]}), b, "picks_per_hour")


def test_table_and_ordering():
    m = _summary("mognet", {"picks_per_hour": [10, 11, 12, 13], "success_rate": [50, 60, 70, 80]}, "MOG-Net")
    s = _summary("sog", {"picks_per_hour": [5, 6, 7, 8.5], "success_rate": [50, 61, 69, 80]}, "SOG")
    r = _summary("randnet", {"picks_per_hour": [10, 11.5, 11, 13.2], "success_rate": [40, 50, 60, 70]}, "Rand")
    diffs = paired_table([m, s, r])
    assert [(d.b, d.metric) for d in diffs] == [("sog", "picks_per_hour"), ("sog", "success_rate"),
                                                 ("randnet", "picks_per_hour"), ("randnet", "success_rate")]
    # the same comparison gets the same bootstrap whatever else is in the table
    alone = paired_table([m, r])
    assert alone[0].boot_ci == diffs[2].boot_ci
    order, sep = ordering([s, r, m], "picks_per_hour")
    assert order == ["mognet", "randnet", "sog"]  # means 11.5, 11.425, 6.625
    assert {(p.a, p.b) for p in sep} == {("mognet", "sog"), ("randnet", "sog")}
    # the ordering's pairs carry Holm's p over all three pairs of the order
    ranked = sorted([s, r, m], key=lambda x: order.index(x["method"]))
    every = all_pairs(ranked, "picks_per_hour")
    adjusted = dict(zip([(p.a, p.b) for p in every], holm([p.p_value for p in every]), strict=True))
    assert all(p.p_holm == pytest.approx(adjusted[(p.a, p.b)]) for p in sep)
    md = paired_markdown([m, s, r])
    assert "| MOG-Net − SOG | PPH | 4 | +4.9 |" in md
    assert "Ordering by PPH: MOG-Net > Rand > SOG" in md
    with pytest.raises(ResultsError, match="no run of it"):
        paired_table([s, r])


def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04 of m = 3: 3 x 0.01 = 0.03; 2 x 0.03 = 0.06; 1 x 0.04 = 0.04 -> kept at 0.06 (step-down)
    assert holm([0.04, 0.01, 0.03]) == pytest.approx((0.06, 0.03, 0.06))
    assert holm([0.5, 0.6]) == pytest.approx((1.0, 1.0))  # capped at 1
    assert holm([0.02]) == (0.02,)  # one comparison: nothing to adjust
    assert holm([]) == ()
    with pytest.raises(ResultsError, match="p-values"):
        holm([0.1, float("nan")])
    with pytest.raises(ResultsError, match="p-values"):
        holm([1.5])


def test_table_adjusts_each_metric_over_its_own_comparisons():
    m = _summary("mognet", {"picks_per_hour": [10, 11, 12, 13], "success_rate": [50, 60, 70, 80]}, "MOG-Net")
    s = _summary("sog", {"picks_per_hour": [5, 6, 7, 8.5], "success_rate": [50, 61, 69, 80]}, "SOG")
    r = _summary("randnet", {"picks_per_hour": [10, 11.5, 11, 13.2], "success_rate": [40, 50, 60, 70]}, "Rand")
    diffs = paired_table([m, s, r])
    for metric in ("picks_per_hour", "success_rate"):
        family = [d for d in diffs if d.metric == metric]
        assert [d.p_holm for d in family] == pytest.approx(list(holm([d.p_value for d in family])))
        assert all(d.p_holm >= d.p_value for d in family)
    # a comparison on its own is not adjusted; in a table of one comparison per metric Holm's p is the t test's
    assert compare(m, s, "picks_per_hour").p_holm is None
    assert all(d.p_holm == d.p_value for d in paired_table([m, s]))
    md = paired_markdown([m, s, r])
    assert "over the 2 comparison(s) of each metric" in md
    sog_pph = next(d for d in diffs if d.b == "sog" and d.metric == "picks_per_hour")
    assert f"| {sog_pph.p_value:.3f} | {sog_pph.p_holm:.3f} |" in md


def test_paired_plot_draws(tmp_path):
    import matplotlib.image

    from mogbench.report.plots import paired_plot

    m = _summary("mognet", {"picks_per_hour": [10, 11, 12, 13], "success_rate": [50, 60, 70, 80]}, "MOG-Net")
    s = _summary("sog", {"picks_per_hour": [5, 6, 7, 8.5], "success_rate": [50, 61, 69, 80]}, "SOG")
    path = paired_plot(paired_table([m, s]), tmp_path / "paired.png")
    img = matplotlib.image.imread(path)
    assert img.shape[0] > 200 and img.shape[1] > 400 and np.std(img[..., :3]) > 0.05


def test_two_runs_of_one_method_are_compared_apart_and_a_second_reference_is_refused():
    from mogbench.harness.paired import distinct

    def summary(method, values):
        return {"method": method, "label": method.upper(),
                "episodes": [{"scene": f"s{k}", "picks_per_hour": v, "success_rate": 50.0} for k, v in enumerate(values)]}

    ref, base, other = summary("mognet", [10, 20, 30]), summary("x", [11, 21, 31]), summary("x", [15, 25, 35])
    with pytest.raises(ResultsError, match="more than one run of 'x'"):
        paired_table([ref, base, other])  # keyed by name, the second run would silently replace the first
    runs = distinct([ref, base, other], ["table2", "a", "b"])
    assert [s["method"] for s in runs] == ["mognet", "x", "x@b"] and runs[2]["label"] == "X [b]"
    diffs = {p.b: p.mean for p in paired_table(runs, metrics=("picks_per_hour",))}
    assert diffs == {"x": pytest.approx(-1.0), "x@b": pytest.approx(-5.0)}
    with pytest.raises(ResultsError, match="two runs of the reference method 'mognet'"):
        distinct([ref, base, ref], ["t", "a", "b"])


def test_any_method_or_run_can_be_the_reference():
    from mogbench.harness.paired import distinct
    from mogbench.harness.table import paired_block

    def summary(method, values):
        return {"method": method, "label": method.upper(),
                "episodes": [{"scene": f"s{k}", "picks_per_hour": v, "success_rate": 50.0} for k, v in enumerate(values)]}

    walk, method, sog = summary("groups", [10, 20, 30]), summary("groups", [14, 22, 36]), summary("sog", [9, 19, 28])
    # two runs of one method: the second is named groups@<run> and can be the reference
    runs = distinct([walk, method, sog], ["walk_ablation", "shipped", "t2"], reference="groups@shipped")
    diffs = {p.b: p.mean for p in paired_table(runs, reference="groups@shipped", metrics=("picks_per_hour",))}
    assert diffs == {"groups": pytest.approx(4.0), "sog": pytest.approx(16 / 3)}  # [4, 2, 6] and [5, 3, 8]
    assert "GROUPS [shipped] minus each method" in paired_block(runs, "groups@shipped")
    # ... and so can the first of them, named groups@<its run>, the other keeping its plain name
    runs = distinct([method, walk, sog], ["shipped", "walk_ablation", "t2"], reference="groups@shipped")
    assert [r["method"] for r in runs] == ["groups@shipped", "groups", "sog"]
    diffs = {p.b: p.mean for p in paired_table(runs, reference="groups@shipped", metrics=("picks_per_hour",))}
    assert diffs == {"groups": pytest.approx(4.0), "sog": pytest.approx(16 / 3)}
    # a plain reference given twice is as ambiguous as mognet given twice
    with pytest.raises(ResultsError, match="two runs of the reference method 'groups'"):
        distinct([walk, method], ["a", "b"], reference="groups")
    with pytest.raises(ResultsError, match="compare 'nope' with the others"):
        paired_table(runs, reference="nope")


def test_pph_with_planning_cpu_time_is_compared_when_every_episode_has_it():
    from mogbench.harness.paired import CPU_PPH, PAIRED_METRICS, paired_metrics, per_scene

    m = _summary("mognet", {"picks_per_hour": [10, 11, 12], "success_rate": [50, 60, 70], CPU_PPH: [12, 13, 14]},
                 "MOG-Net")
    s = _summary("sog", {"picks_per_hour": [5, 6, 7], "success_rate": [50, 61, 69], CPU_PPH: [5, 6, 8]}, "SOG")
    assert paired_metrics([m, s]) == (*PAIRED_METRICS, CPU_PPH)
    diffs = paired_table([m, s])
    assert [d.metric for d in diffs] == ["picks_per_hour", "success_rate", CPU_PPH]
    assert diffs[2].diffs == (7.0, 7.0, 6.0)
    md = paired_markdown([m, s])
    assert "| MOG-Net − SOG | PPH with planning CPU time | 3 | +6.7 |" in md
    assert "Ordering by PPH with planning CPU time: MOG-Net > SOG" in md
    # one run without it (an older run): the paper's two metrics only, and asking for it names what is missing
    old = _summary("sog", {"picks_per_hour": [5, 6, 7], "success_rate": [50, 61, 69], CPU_PPH: [5, None, None]})
    assert paired_metrics([m, old]) == PAIRED_METRICS
    assert "planning CPU" not in paired_markdown([m, old])
    with pytest.raises(ResultsError, match=r"sog: no picks_per_hour_cpu for 2 episode\(s\) \(seed_001, seed_002\); "
                                           "runs written before 2026-12-18"):
        per_scene(old, CPU_PPH)
