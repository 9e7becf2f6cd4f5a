"""The report's section on the thesis's design under its tolerance mu = 0.10 +- 0.02 (issue 14): the
probability that each design check fails, shift by shift, the sensitivity of the Fig. 5-4 shift, and the
smallest synchronizer that passes every check of every shift at both ends of the tolerance, with the Pareto
front of its size against its longest shift."""

from __future__ import annotations

import numpy as np

from ..model import RPM
from ..report_items import Item, html_table, save_figure, write_csv

__all__ = ["robust_step", "optimize_item", "MU_TOLERANCE", "MU_WORST_CASE"]

#: The thesis's friction coefficient and its tolerance (Table 3: 0.10 +- 0.02), read as a normal with the
#: tolerance as two standard deviations, truncated to [0.05, 0.15].
MU_TOLERANCE = "mu_cone=truncnorm:0.10:0.01:0.05:0.15"
SAMPLES = 20000
#: The same tolerance as a worst case for the optimizer: every check at mu = 0.08 and 0.12.
MU_WORST_CASE = "mu_cone=0.02"


def robust_step(ps, out, summary):
    """The report item "Robust design: the thesis's synchronizer under mu = 0.10 +- 0.02"."""
    import pandas as pd

    from ..report_items import pyplot
    from .conditions import design_start, gearbox_shifts
    from .robust import monte_carlo, plot_tornado, sensitivity

    plt = pyplot()
    shifts = gearbox_shifts(ps)
    rows, data = [], []
    checks = None
    for a, b in shifts:
        w = design_start(ps, a, b) / RPM
        r = monte_carlo(a, b, vary=[MU_TOLERANCE], n=SAMPLES, seed=1, params=ps, engine_rpm=w,
                        delta_rpm=ps.scenario.speed_deficit / RPM, fork_force_n=ps.scenario.fork_force)
        fp = r.failure_probability()
        q = r.quantiles()["t_sync_s"]
        checks = list(fp)
        rows.append((f"{a}->{b}", f"{w:.0f}", f"{q['p05'] * 1e3:.1f}-{q['p95'] * 1e3:.1f}",
                     *[f"{fp[k]['probability']:.3f}" for k in checks]))
        data.append({"shift": f"{a}->{b}", "engine_rpm": w, "t_sync_p05_s": q["p05"], "t_sync_p95_s": q["p95"],
                     **{f"p_fail_{k}": fp[k]["probability"] for k in checks}})
    f1 = write_csv(pd.DataFrame(data), out, "robust_checks")
    fig, ax = plt.subplots(figsize=(8, 4))
    x = np.arange(len(shifts))
    for k, name in enumerate(checks):
        ax.bar(x + (k - len(checks) / 2) * 0.15, [d[f"p_fail_{name}"] for d in data], 0.15, label=name)
    ax.set_xticks(x, [d["shift"] for d in data])
    ax.set_ylabel("probability of failing")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title(f"Design checks under {MU_TOLERANCE.split('=')[1]} ({SAMPLES} samples per shift)", fontsize=9)
    fig.tight_layout()
    fig1 = save_figure(fig, out, "robust_checks")
    sens = sensitivity(1, 2, vary=[MU_TOLERANCE, "fork_force_n=uniform:1350:1650", "delta_rpm=uniform:400:600"],
                       n=1024, seed=1, params=ps, engine_rpm=9000)
    fig2 = plot_tornado(sens, "t_sync_s")
    f2 = save_figure(fig2, out, "robust_tornado")
    d2 = write_csv(pd.DataFrame([{"result": key, "input": k, **v} for key in ("t_sync_s", "specific_power_w_mm2",
                                                                          "cone_friction_energy_j")
                                 if key in sens for k, v in sens[key].items()]), out, "robust_sensitivity")
    summary["robust"] = {"tolerance": MU_TOLERANCE, "samples": SAMPLES, "shifts": data,
                         "sensitivity_t_sync": sens["t_sync_s"]}
    lock = max(d["p_fail_self_locking"] for d in data)
    st = sens["t_sync_s"]
    items = [Item(
        "robust_checks", "Robust design: the thesis's synchronizer under mu = 0.10 +- 0.02",
        f"Every shift of the gearbox at the check's conditions ({ps.scenario.fork_force:g} N, "
        f"{ps.scenario.speed_deficit / RPM:g} rpm deficit, the design's up- and downshift speeds), with mu drawn "
        f"{SAMPLES} times from a normal of mean 0.10 and standard deviation 0.01 (the tolerance as two standard "
        f"deviations) truncated to [0.05, 0.15]: each check's probability of failing. Then the Sobol' indices of the "
        f"Fig. 5-4 shift's t_sync with mu, the force (1350-1650 N) and the deficit (400-600 rpm) varied.",
        "The thesis checks its design at mu = 0.10 only (Table 3 gives 0.10 +- 0.02).",
        f"self-locking fails in {lock:.1%} of the rings (mu above tan alpha); t_sync's variance: "
        + ", ".join(f"{k} {v['ST']:.0%}" for k, v in sorted(st.items(), key=lambda kv: -kv[1]["ST"])),
        "At its nominal values the design passes self-locking; within its own tolerance a few per cent of the rings "
        "self-lock, which no check at the nominal mu can show.", figure=fig1,
        table_html=html_table(["shift", "from [rpm]", "t_sync p05-p95 [ms]", *checks], rows), data=[f1]),
        Item("robust_tornado", "Robust design: what t_sync depends on",
             "The Sobol' indices (SALib) of the Fig. 5-4 shift's t_sync, total and first order.", "Not in the thesis.",
             "; ".join(f"{k}: S1 {v['S1']:.2f}, ST {v['ST']:.2f}" for k, v in st.items()),
             "The indices add to about 1 and ST is close to S1: the inputs act almost additively.", figure=f2,
             data=[d2])]
    syn = ps.synchronizer
    needs = [k for k, v in (("synchronizer.cone_width", syn.cone_width), ("synchronizer.flank_angle", syn.flank_angle),
                            ("synchronizer.mu_flank", syn.mu_flank)) if v is None]
    if syn.friction_area:
        needs.append("no synchronizer.friction_area (an area that does not follow the geometry)")
    if needs:
        summary.setdefault("skipped", []).append({
            "item": "robust_optimum", "title": "Robust design: the smallest synchronizer for every shift at "
                                              "mu = 0.10 +- 0.02",
            "skipped": "the item", "missing": needs,
            "reason": "the optimizer sizes the cones from their width and judges blocking and engagement by the "
                      "chamfer: the parameter set lacks " + ", ".join(needs)})
    else:
        items.append(optimize_item(ps, out, summary))
    return items


def optimize_item(ps, out, summary):
    """The report item "Robust design: the smallest synchronizer for every shift at mu = 0.10 +- 0.02": the
    optimizer (area, the fork force free) and NSGA-II's front of area against the longest shift."""
    import json

    import pandas as pd

    from ..io import atomic_write_text
    from ..report_items import pyplot
    from .optimize import OBJECTIVE_COLUMNS, VARIABLES, optimize

    plt = pyplot()
    delta = ps.scenario.speed_deficit / RPM
    best = optimize(ps, delta_rpm=delta, tolerances=[MU_WORST_CASE], generations=40, seed=1)
    front = optimize(ps, delta_rpm=delta, tolerances=[MU_WORST_CASE], objective="area,shift_time", pop_size=60,
                     generations=80, seed=1, initial=[best.x] if best.feasible else None)
    syn = ps.synchronizer
    thesis = {"n_cones": syn.n_cones, "cone_diameter_mm": syn.cone_diameter * 1e3,
              "cone_width_mm": syn.cone_width * 1e3, "cone_angle_deg": float(np.degrees(syn.cone_angle)),
              "flank_angle_deg": float(np.degrees(syn.flank_angle)), "fork_force_n": ps.scenario.fork_force}
    fig, ax = plt.subplots(figsize=(7, 4.4))
    pts = np.array([[f["objectives"]["area"], f["objectives"]["shift_time"]] for f in front.front])
    if pts.size:
        order = np.argsort(pts[:, 0])
        ax.plot(pts[order, 0], pts[order, 1], "o-", ms=4, color="tab:blue", label="Pareto front (NSGA-II)")
    if best.feasible:
        ax.plot([best.objectives["area"]], [best.objectives["shift_time"]], "*", ms=14, color="tab:red",
                label="smallest design (GA, SLSQP, on its constraints)")
    ax.set_xlabel("friction area n_cones pi D_m b_w [mm^2]")
    ax.set_ylabel("longest synchronization time [ms]")
    ax.set_title(f"Every check of every shift at mu 0.08 and 0.12, deficit {delta:g} rpm, fork force free", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig_link = save_figure(fig, out, "robust_pareto_front")
    rows = [{**f["design"], **{OBJECTIVE_COLUMNS[o]: v for o, v in f["objectives"].items()}} for f in front.front]
    d1 = write_csv(pd.DataFrame(rows), out, "robust_pareto_front")
    links = [d1]
    if best.feasible:
        best.write(out / "data" / "robust_optimum.toml")
        atomic_write_text(out / "data" / "robust_optimum.json", json.dumps(best.to_json(), indent=2))
        links += ["data/robust_optimum.toml", "data/robust_optimum.json"]
    summary["optimize"] = {"tolerance": MU_WORST_CASE, "delta_rpm": delta, "feasible": best.feasible,
                           "design": best.design if best.feasible else None,
                           "objectives": best.objectives if best.feasible else None,
                           "limited_by": best.limited_by, "front_points": len(front.front)}
    table = [(VARIABLES[k].label + f" [{VARIABLES[k].unit}]", f"{thesis[k]:.4g}",
              f"{best.design[k]:.4g}" if best.feasible else "-", best.limited_by.get(k, "-"))
             for k in VARIABLES]
    area_thesis = syn.area() * 1e6
    table.append(("friction area [mm^2]", f"{area_thesis:.0f}",
                  f"{best.objectives['area']:.0f}" if best.feasible else "-", "the objective"))
    binding = sorted({f"{b['check']} at mu {'0.12' if b['corner'].get('mu_cone') == '+' else '0.08' if b['corner'] else '0.10'}"
                      for b in best.binding}) if best.feasible else []
    ours = (f"the smallest design: {best.design['n_cones']} cones of {best.design['cone_diameter_mm']:.1f} mm x "
            f"{best.design['cone_width_mm']:.1f} mm ({best.objectives['area']:.0f} mm^2, {best.objectives['area'] / area_thesis:.1f}x "
            f"the thesis's {area_thesis:.0f} mm^2) at {best.design['fork_force_n']:.0f} N; binding: "
            f"{', '.join(binding)}; {len(front.front)} designs on the front" if best.feasible
            else f"no design within the bounds passes: {best.message}")
    return Item(
        "robust_optimum", "Robust design: the smallest synchronizer for every shift at mu = 0.10 +- 0.02",
        f"synchrosim optimize over the number of cones, the mean diameter, the width, the cone and chamfer angles and "
        f"the fork force (bounds: {', '.join(f'{k} {v.lo:g}-{v.hi:g}' for k, v in VARIABLES.items())}): every design "
        f"check of every shift, up and down, at the design's engine speeds and a {delta:g} rpm deficit, at mu = 0.08, "
        f"0.10 and 0.12. The star is the single-objective optimum (area); the line is NSGA-II's front of area against "
        f"the longest synchronization time, started from the optimum. The optimum is written as a parameter file that synchrosim check passes.",
        "The thesis sizes its synchronizer for the Fig. 5-4 shift at mu = 0.10 and checks the others (Table 4); it "
        "does not optimize it, nor judge the tolerance's ends.",
        ours,
        "Eq. 20's specific power counts the fork's friction loss, which grows with the synchronization time: the "
        "upper upshifts, whose speed change is largest, set the width, and blocking at mu = 0.08 the diameter.",
        figure=fig_link,
        table_html=html_table(["variable", "thesis", "optimum", "what stops it"], table), data=links)
