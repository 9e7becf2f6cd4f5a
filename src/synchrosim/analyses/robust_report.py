"""The report's section on the thesis's design under its tolerance mu = 0.10 +- 0.02 (issue 14): the
probability that each design check fails, shift by shift, and the sensitivity of the Fig. 5-4 shift."""

from __future__ import annotations

import numpy as np

from ..model import RPM
from ..report_items import Item, html_table, save_figure, write_csv

__all__ = ["robust_step", "MU_TOLERANCE"]

#: The thesis's friction coefficient and its tolerance (Table 3: 0.10 +- 0.02), read as a normal with the
#: tolerance as two standard deviations, truncated to [0.05, 0.15].
MU_TOLERANCE = "mu_cone=truncnorm:0.10:0.01:0.05:0.15"
SAMPLES = 20000


def robust_step(ps, out, summary):
    """The report item "Robust design: the thesis's synchronizer under mu = 0.10 +- 0.02"."""
    import pandas as pd

    from ..report_items import pyplot
    from .conditions import gearbox_shifts
    from .robust import monte_carlo, plot_tornado, sensitivity

    plt = pyplot()
    shifts = gearbox_shifts(ps)
    rows, data = [], []
    checks = None
    for a, b in shifts:
        w = (ps.design.upshift_engine_speed if b > a else ps.design.downshift_engine_speed) / RPM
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
    return items
