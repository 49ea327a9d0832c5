"""``bench holds`` figures as aligned text lines and as Markdown tables."""

from __future__ import annotations


def _pct(r: dict) -> str:
    return f"{r['lifted_whole']:>3}/{r['trials']:<3} ({100 * r['lifted_whole_fraction']:5.1f} %)"


def _fail(r: dict) -> str:
    return "; ".join(f"{k} x{v}" for k, v in r["failures"].items())


def _speed(s: dict) -> str:
    if not s:
        return "-"
    return f"p50 {s['p50']:.3f}  p90 {s['p90']:.3f}  p99 {s['p99']:.3f}  max {s['max']:.3f} m/s (n={s['n']})"


def _causes(c: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in c.items()) or "none"


def _depth(d: dict) -> str:
    return "; ".join(f"{k} p50 {v['p50']:.2f} p90 {v['p90']:.2f} max {v['max']:.2f} mm" for k, v in d.items()) or "-"


def _cone(c: dict) -> str:
    if not c or not c["squeezed_rows"]:
        return "-"
    at, below = c["carried_at_limit"], c["carried_below_limit"]

    def whole(g: dict) -> str:
        return f"{g['delivered_whole']}/{g['rows']} delivered whole" if g["rows"] else "none"

    parts = ", ".join(f"{k} {v}" for k, v in c["at_limit_largest_component"].items()) or "-"
    left = "-" if c["at_limit_sliding_left_p50"] is None else f"{c['at_limit_sliding_left_p50']:.2f}"
    cr = c.get("creep_while_carried") or {"rows": 0}
    creep = "-" if not cr["rows"] else (
        f"p50 {cr['p50_mm_s']:.2f} p90 {cr['p90_mm_s']:.2f} max {cr['max_mm_s']:.2f} mm/s; faster than "
        f"{cr['threshold_mm_s']:g} mm/s: {whole(cr['creeping'])}, slower: {whole(cr['not_creeping'])}")
    return (f"a grip contact at >= {c['limit']:g} of its cone at the end of the squeeze in {c['squeeze_at_limit']} of "
            f"{c['squeezed_rows']} rows; of the {c['carried_whole_rows']} rows carried whole at the end of the lift, "
            f"at the limit: {whole(at)}, below it: {whole(below)}; at the limit, the largest part: {parts}; "
            f"sliding friction left there (share of mu N, median): {left}; fastest slip inside the cone "
            f"(creep) while carried to the box: {creep}")


def _speed_mm_s(f: dict) -> str:
    # figures written before the closing speed could be set were all at the time model's 0.10 m/s
    return f"{1000 * f.get('grip_speed_m_s', 0.10):g}"


def _interval(r: dict) -> str:
    a = r["admissible_offset_mm"]
    return "none" if a is None else f"{a[0]:+.3f}..{a[1]:+.3f} mm"


def _by_k(fo: dict) -> str:
    return ", ".join(f"k = {k}: {v['agree']} of {v['trials']}" for k, v in fo.get("by_k", {}).items())


def _turn(r: dict) -> str:
    return "-" if r["turn_deg"] is None else f"{r['turn_deg']:.1f} deg"


def _statics(r: dict) -> str:
    c = r.get("chain_statics")
    if not c:
        return ""
    return (f"  [chain statics admits {c['admitted']}/{c['draws']} draws straight, {c['admitted_lifted_whole']} of them "
            f"lifted whole; of the {c['not_admitted']} it does not, {c['not_admitted_lifted_whole']}]")


def text_lines(f: dict) -> dict:
    """Label -> aligned line, for the generic ``bench`` printer."""
    out: dict[str, str] = {"object set / grip force / closing speed":
                           f"{f['object_set']} / {f['grip_force_n']:g} N / {_speed_mm_s(f)} mm/s"}
    for r in f.get("rows", []):
        note = f"  [{'; '.join(r['notes'])}]" if r["notes"] else ""
        out[r["config"]] = (f"lifted whole {_pct(r)}  delivered {r['mean_delivered']:.2f}/{r['k']}  "
                            f"off table {r['left_table']}  {_fail(r)}{note}{_statics(r)}")
    for r in f.get("thresholds", []):
        out[r["config"]] = (f"phi {r['phi_deg']:5.1f} deg (phi* {r['phi_star_deg']:.1f}, pads frictionless "
                            f"{r['phi_star_pads_frictionless_deg']:.1f}) predicted {r['predicted']:<5} "
                            f"lifted whole {_pct(r)}  agrees {100 * r['agrees_with_prediction']:.0f} %  "
                            f"mu used {r['mu_used']}")
    for n in f.get("threshold_notes", []):
        out[f"note: {n.split(':')[0]}"] = n.split(":", 1)[1].strip()
    for r in f.get("coulomb", []):
        load = "pushed" if r["pair"] == "object-table" else f"at {r['grip_force_n']:g} N"
        out[r["config"]] = (f"mass {r['mass_kg']:.3f} kg {load}, predicted {r['predicted']:<5} "
                            f"{'held' if r['pair'] == 'object-table' else 'lifted whole'} {_pct(r)}  "
                            f"agrees {100 * r['agrees_with_prediction']:.0f} %")
    for n in f.get("coulomb_notes", []):
        out[f"coulomb: {n.split(':')[0]}"] = n.split(":", 1)[1].strip()
    if "rows_left_table_per_100_grasps" in f and f.get("rows"):
        out["rows: off the table per 100 grasps"] = (
            f"{f['rows_left_table_per_100_grasps']}  (target <= 1); by cause: "
            f"{_causes(f['rows_left_table_per_100_grasps_by_cause'])}")
        out["rows: deepest contact penetration"] = _depth(f["rows_contact_depth_mm"])
        out["rows: peak object speed closing"] = _speed(f["rows_peak_speed_closing_m_s"])
        out["rows: friction cone usage"] = _cone(f.get("rows_friction_cone", {}))
    fo = f.get("folds")
    if fo:
        for r in fo["rows"]:
            out[r["config"]] = (f"admissible {_interval(r)}, predicted {r['predicted']:<8} turned {_turn(r)}"
                                f"  {'AGREES' if r['agrees'] else 'DISAGREES'}  lifted whole {r['lifted_whole']}")
        out["folds: agree with the chain statics"] = f"{fo['agree']} of {fo['trials']} ({_by_k(fo)})"
    p = f.get("planner")
    if p:
        out["planner basis"] = p["basis"]
        for size, row in p["delivered_by_group_size"].items():
            out[f"planner group size {size}: delivered"] = "  ".join(f"{k}: {v}" for k, v in sorted(row.items()))
        for b in p["by_min_in_band_fraction"]:
            out[f"planner in-band {b['min_in_band']} size {b['group_size']}"] = (
                f"{b['attempts']} attempts, mean delivered {b['mean_delivered']:.2f}, all delivered {b['all_delivered']}")
        out["planner: off the table per 100 grasps"] = (
            f"{p['left_table_per_100_grasps']}  (target <= 1); by cause: {_causes(p['left_table_per_100_grasps_by_cause'])}")
        out["planner: peak object speed closing"] = _speed(p["peak_speed_closing_m_s"])
    for name, t in f.get("targets", {}).items():
        extra = f"  below: {', '.join(t['below_target'])}" if t.get("below_target") else ""
        out[f"target: {name}"] = ("met" if t["met"] else "NOT met") + (f" ({t['value']})" if "value" in t else "") + extra
    out["trials run / wall time"] = f"{f['trials_run']} / {f['wall_s']} s"
    return out


def markdown(f: dict) -> str:
    lines = [f"Object set **{f['object_set']}**, grip force {f['grip_force_n']:g} N, closing at {_speed_mm_s(f)} mm/s, "
             f"{f['trials_per_row']} trials per "
             f"row, seed {f['seed']}.", ""]
    if f.get("rows"):
        lines += ["| row | lifted whole | delivered | off table | main failures | geometry |", "|---|---|---|---|---|---|"]
        for r in f["rows"]:
            lines.append(f"| {r['config']} | {_pct(r)} | {r['mean_delivered']:.2f} / {r['k']} | {r['left_table']} | "
                         f"{_fail(r) or '-'} | {'; '.join(r['notes']) or 'as drawn'} |")
        chains = [r for r in f["rows"] if r.get("chain_statics")]
        if chains:
            lines += ["", "Vertex-to-face rows, each draw's chain (gaps closed, offsets and yaws as drawn, "
                      "no control noise) against the statics (`validation/chain.py`):", "",
                      "| row | draws admitted straight | of them lifted whole | not admitted | of them lifted whole | "
                      "not a chain |", "|---|---|---|---|---|---|"]
            for r in chains:
                c = r["chain_statics"]
                lines.append(f"| {r['config']} | {c['admitted']} / {c['draws']} | {c['admitted_lifted_whole']} | "
                             f"{c['not_admitted']} | {c['not_admitted_lifted_whole']} | {c['not_a_chain']} |")
        lines += ["", f"Off the table per 100 row grasps: {f['rows_left_table_per_100_grasps']} (target <= 1; by cause: "
                  f"{_causes(f['rows_left_table_per_100_grasps_by_cause'])}). "
                  f"Peak object speed while closing: {_speed(f['rows_peak_speed_closing_m_s'])}. "
                  f"Deepest contact penetration at the end of the squeeze: {_depth(f['rows_contact_depth_mm'])}.", "",
                  f"Friction cone usage of the most loaded grip contact (pad-object, object-object): "
                  f"{_cone(f.get('rows_friction_cone', {}))}.", ""]
    if f.get("thresholds"):
        lines += ["| wedge pair | phi | phi* | predicted | lifted whole | agrees | mu used (pad-object, object-object) |",
                  "|---|---|---|---|---|---|---|"]
        for r in f["thresholds"]:
            mu = r["mu_used"]
            lines.append(f"| {r['config']} | {r['phi_deg']:.1f} deg | {r['phi_star_deg']:.1f} deg | {r['predicted']} | "
                         f"{_pct(r)} | {100 * r['agrees_with_prediction']:.0f} % | "
                         f"{mu.get('pad-object', '-')}, {mu.get('object-object', '-')} |")
        lines += [""] + [f"- {n}" for n in f.get("threshold_notes", [])] + [""]
    if f.get("coulomb"):
        lines += ["| Coulomb row | mass | predicted | lifted whole | agrees |", "|---|---|---|---|---|"]
        for r in f["coulomb"]:
            lines.append(f"| {r['config']} | {r['mass_kg']:.3f} kg | {r['predicted']} | {_pct(r)} | "
                         f"{100 * r['agrees_with_prediction']:.0f} % |")
        lines += [""] + [f"- {n}" for n in f.get("coulomb_notes", [])] + [""]
    fo = f.get("folds")
    if fo:
        lines += [f"Folds: vertex-to-face rows drawn exactly, the second prism's hinge moved across the axis to "
                  f"{fo['fold_margin']:g} of the admissible interval's half-width inside and outside its ends; folded = "
                  f"a prism turned more than {fo['fold_turn_deg']:g} deg over the squeeze. The statics of the chain "
                  f"agrees in {fo['agree']} of {fo['trials']} ({_by_k(fo)}).", "",
                  "| row | chain inclination | admissible offsets | offset | predicted | turned | agrees | lifted whole |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in fo["rows"]:
            lines.append(f"| {r['object_set']} {r['family']}-gon k={r['k']} | {r['chain_inclination_deg']:.1f} deg | {_interval(r)} | "
                         f"{r['offset_mm']:+.3f} mm | {r['predicted']} | {_turn(r)} | {'yes' if r['agrees'] else 'no'} | "
                         f"{'yes' if r['lifted_whole'] else 'no'} |")
        lines.append("")
    p = f.get("planner")
    if p:
        sizes = sorted(p["delivered_by_group_size"], key=int)
        most = max((int(k) for row in p["delivered_by_group_size"].values() for k in row), default=0)
        lines += [f"Planner grasps ({p['basis']}): attempts by group size and objects delivered.", "",
                  "| group size | " + " | ".join(f"{d} delivered" for d in range(most + 1)) + " |",
                  "|---|" + "---|" * (most + 1)]
        for s in sizes:
            row = p["delivered_by_group_size"][s]
            lines.append(f"| {s} | " + " | ".join(str(row.get(str(d), 0)) for d in range(most + 1)) + " |")
        lines += ["", "| smallest in-band area fraction | group size | attempts | mean delivered | all delivered |",
                  "|---|---|---|---|---|"]
        for b in p["by_min_in_band_fraction"]:
            lines.append(f"| {b['min_in_band']} | {b['group_size']} | {b['attempts']} | {b['mean_delivered']:.2f} | "
                         f"{b['all_delivered']} |")
        lines += ["", f"Off the table per 100 planner grasps: {p['left_table_per_100_grasps']} (target <= 1; by cause: "
                  f"{_causes(p['left_table_per_100_grasps_by_cause'])}). "
                  f"Peak object speed while closing: {_speed(p['peak_speed_closing_m_s'])}.", ""]
    if f.get("targets"):
        lines += ["| target | met |", "|---|---|"]
        for name, t in f["targets"].items():
            lines.append(f"| {name} | {'yes' if t['met'] else 'no'}{' (' + str(t['value']) + ')' if 'value' in t else ''} |")
    return "\n".join(lines) + "\n"
