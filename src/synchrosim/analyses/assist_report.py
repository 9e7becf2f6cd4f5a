"""The report's section "The clutchless shift": the thesis's case study (6.4) with the motor doing the speed
matching, and the trade-off between the synchronizer's size and the motor's torque (issue 13)."""

from __future__ import annotations

import math

import numpy as np

from ..model import RPM
from ..report_items import Item, html_table, save_figure, write_csv

__all__ = ["assist_step", "case_study_with_motor", "size_torque_tradeoff"]

#: The case study's shifts (thesis 6.4) and the synchronizer times the thesis asks of them.
CASES = {"upshift": (1, 2, 9000.0, 0.010), "downshift": (2, 1, 2000.0, 0.050)}
#: The trade-off's synchronizer sizes (cones, mean diameter [mm]), motor torque limits [N m] and handover
#: residuals [rpm].
TRADEOFF_SIZES = ((1, 60.0), (2, 72.0), (3, 84.1), (4, 100.0))
TRADEOFF_TORQUES_NM = (0.0, 25.0, 50.0, 75.0, 100.0, 150.0, 200.0, 300.0, 400.0)
TRADEOFF_RESIDUALS_RPM = (50.0, 100.0, 200.0, 400.0, 800.0, 1600.0, 2609.0)


def _force_for_time(ps, a, b, rpm, target_s, torque, handover, f_lo=100.0, f_hi=20000.0):
    """The smallest fork force [N] whose synchronizer time after the handover is at most ``target_s`` (a
    grid in one batch, then bisection), or NaN."""
    from .assist_map import solve_assisted_rows

    grid = np.concatenate([[0.0] if f_lo == 0.0 else [], np.geomspace(max(f_lo, 100.0), f_hi, 24)])
    res = solve_assisted_rows(ps, a, b, rpm, grid, torque, handover)
    ok = (res["status"] == "synced") & (res["t_sync_s"] <= target_s)
    if not ok.any():
        return math.nan
    k = int(np.argmax(ok))
    lo, hi = (grid[k - 1] if k else 0.0), grid[k]
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        one = solve_assisted_rows(ps, a, b, rpm, mid, torque, handover)
        if one["status"][0] == "synced" and one["t_sync_s"][0] <= target_s:
            hi = mid
        else:
            lo = mid
    return float(hi)


def case_study_with_motor(ps, torque_nm=None, handover_rpm=None) -> dict:
    """Per case-study shift: the synchronizer alone over the whole speed change, and with the motor
    (the assist file's torque and residual unless given): times, residual, energies, specific powers, and
    the fork force the thesis's synchronizer time then needs."""
    from ..api import simulate_shift
    from ..assist import full_speed_change_rpm
    from ..params.assist_set import load_assist
    from .design_checks import minimum_engagement_force_at

    values = load_assist()
    torque = values["motor"]["torque_max"] if torque_nm is None else float(torque_nm)
    hand = values["controller"]["handover_rpm"] / RPM if handover_rpm is None else float(handover_rpm)
    out = {}
    for name, (a, b, rpm, target) in CASES.items():
        f7 = float(minimum_engagement_force_at(ps, b, rpm * ps.gearbox.ratio(b) / ps.gearbox.ratio(a) * RPM))
        full = full_speed_change_rpm(ps, a, b, rpm)
        alone = simulate_shift(a, b, engine_rpm=rpm, delta_rpm=full, fork_force_n=f7, params=ps, traces=False)
        motor = simulate_shift(a, b, engine_rpm=rpm, fork_force_n=f7, params=ps, traces=False, assist="motor",
                               assist_torque_nm=torque, handover_rpm=hand)
        f_alone = _force_alone(ps, a, b, rpm, full, target)
        f_motor = _force_for_time(ps, a, b, rpm, target, torque, hand, f_lo=0.0)
        out[name] = {"shift": f"{a}->{b}", "engine_rpm": rpm, "speed_change_rpm": full, "target_t_sync_s": target,
                     "eq7_force_n": f7, "alone": alone, "motor": motor, "force_for_target_alone_n": f_alone,
                     "force_for_target_with_motor_n": f_motor, "torque_nm": torque, "handover_rpm": hand}
    return out


def _force_alone(ps, a, b, rpm, delta, target_s):
    """The smallest fork force whose synchronizer-alone time is at most ``target_s`` (the closed form's
    batch over a grid, then bisection), or NaN."""
    from ..api import solve_batch

    grid = np.geomspace(100.0, 1e5, 40)
    df = solve_batch({"shift_from": np.full(grid.size, a), "shift_to": np.full(grid.size, b),
                      "engine_rpm": np.full(grid.size, rpm), "delta_rpm": np.full(grid.size, delta),
                      "fork_force_n": grid}, params=ps)
    ok = (df["status"] == "synced").to_numpy() & (df["t_sync_s"].to_numpy() <= target_s)
    if not ok.any():
        return math.nan
    k = int(np.argmax(ok))
    lo, hi = (grid[k - 1] if k else 0.0), grid[k]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        one = solve_batch({"shift_from": [a], "shift_to": [b], "engine_rpm": [rpm], "delta_rpm": [delta],
                           "fork_force_n": [mid]}, params=ps)
        if one["status"][0] == "synced" and one["t_sync_s"][0] <= target_s:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-3 * hi:
            break
    return float(hi)


def size_torque_tradeoff(ps, shift=(1, 2), engine_rpm=9000.0, fork_force_n=None) -> list:
    """For each synchronizer size (:data:`TRADEOFF_SIZES`, cones x mean diameter) and each motor torque limit
    (:data:`TRADEOFF_TORQUES_NM`, engine shaft): the shortest whole shift over the handover residuals of
    :data:`TRADEOFF_RESIDUALS_RPM` with the synchronizer's specific power within ``design.specific_power_max``
    (the best residual kept; NaN if none keeps it). One batch per size. Rows: dicts."""
    from .assist_map import solve_assisted_rows

    force = ps.scenario.fork_force if fork_force_n is None else float(fork_force_n)
    tq = np.asarray(TRADEOFF_TORQUES_NM, dtype=float)
    res_rpm = np.asarray(TRADEOFF_RESIDUALS_RPM, dtype=float)
    T, H = np.meshgrid(tq, res_rpm, indexing="ij")
    rows = []
    for n, dmm in TRADEOFF_SIZES:
        p = ps.replace(synchronizer={"n_cones": n, "cone_diameter": dmm * 1e-3})
        area = p.synchronizer.area()
        r = solve_assisted_rows(p, *shift, engine_rpm, force, T.ravel(), H.ravel())
        ok = (r["status"] == "synced") & ~(r["specific_power_w_mm2"] > p.design.specific_power_max)
        total = np.where(ok, r["t_total_s"], np.inf).reshape(T.shape)
        for i, t in enumerate(tq):
            j = int(np.argmin(total[i]))
            k = i * res_rpm.size + j
            good = math.isfinite(total[i, j])
            rows.append({"n_cones": n, "cone_diameter_mm": dmm, "friction_area_mm2": area * 1e6,
                         "torque_nm": float(t), "t_total_s": float(total[i, j]) if good else math.nan,
                         "handover_rpm": float(res_rpm[j]) if good else math.nan,
                         "t_sync_s": float(r["t_sync_s"][k]) if good else math.nan,
                         "specific_power_w_mm2": float(r["specific_power_w_mm2"][k]) if good else math.nan})
    return rows


def _finite_or_none(rows):
    """The rows with NaN as None (the summary is JSON: a size that cannot meet the limit has no value)."""
    return [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()} for r in rows]


def assist_step(ps, out, summary):
    """The report items of "The clutchless shift"."""
    import pandas as pd

    from ..report_items import pyplot

    plt = pyplot()
    if ps.synchronizer.area() is None:
        summary.setdefault("skipped", []).append({
            "item": "assist_case_study", "title": "The clutchless shift", "skipped": "the section",
            "missing": ["synchronizer.friction_area"],
            "reason": "the parameter set has no synchronizer.friction_area (the specific powers need it)"})
        return []
    cs = case_study_with_motor(ps)
    rows, data = [], []
    for name, d in cs.items():
        al, mo = d["alone"], d["motor"]
        a = mo.assist
        rows.append((f"{name} {d['shift']} from {d['engine_rpm']:.0f} rpm ({d['speed_change_rpm']:.0f} rpm to match)",
                     f"{d['eq7_force_n']:.0f}",
                     f"{al.t_sync * 1e3:.1f}" if al.t_sync else al.status, f"{al.energies.specific_power:.2f}",
                     f"{a['t_speed_match_s'] * 1e3:.1f}", f"{a['residual_rpm_at_handover']:.0f}",
                     f"{mo.t_sync * 1e3:.2f}", f"{mo.energies.specific_power:.2f}", f"{a['t_total_s'] * 1e3:.0f}",
                     f"{d['force_for_target_alone_n']:.0f}", f"{d['force_for_target_with_motor_n']:.0f}"))
        data.append({"case": name, "eq7_force_n": d["eq7_force_n"], "alone_t_sync_s": al.t_sync,
                     "alone_specific_power_w_mm2": al.energies.specific_power,
                     "motor_t_speed_match_s": a["t_speed_match_s"], "motor_residual_rpm": a["residual_rpm_at_handover"],
                     "motor_t_sync_s": mo.t_sync, "motor_specific_power_w_mm2": mo.energies.specific_power,
                     "motor_t_total_s": a["t_total_s"], "target_t_sync_s": d["target_t_sync_s"],
                     "force_for_target_alone_n": d["force_for_target_alone_n"],
                     "force_for_target_with_motor_n": d["force_for_target_with_motor_n"]})
    head = ["shift", "Eq. 7 force [N]", "alone: t_sync [ms]", "alone: W/mm^2", "motor: matching [ms]",
            "residual [rpm]", "motor: t_sync [ms]", "motor: W/mm^2", "whole shift [ms]",
            "force for the thesis's time, alone [N]", "with the motor [N]"]
    f1 = write_csv(pd.DataFrame(data), out, "assist_case_study")
    up, down = cs["upshift"], cs["downshift"]
    summary["assist_case_study"] = _finite_or_none(data)
    from ..api import simulate_shift

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for d, style in ((up, "-"), (down, "--")):
        a, b = (int(g) for g in d["shift"].split("->"))
        tr = simulate_shift(a, b, engine_rpm=d["engine_rpm"], fork_force_n=d["eq7_force_n"], params=ps,
                            assist="motor", assist_torque_nm=d["torque_nm"], handover_rpm=d["handover_rpm"],
                            n_points=600)
        ax.plot(tr.time * 1e3, tr.assist_traces["engine_rpm"], style, label=f"{d['shift']}: engine speed")
        ax.axvline(tr.assist["t_speed_match_s"] * 1e3, color="0.6", lw=0.8, ls=style)
    ax.set_xlabel("time from the old gear's opening [ms]")
    ax.set_ylabel("engine speed [rpm]")
    ax.set_title("Case study 6.4 with the motor: speed matching, then the synchronizer (handover: grey lines)",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig1 = save_figure(fig, out, "assist_case_study")
    items = [Item(
        "assist_case_study", "The clutchless shift: the case study with the motor",
        f"The case study's shifts (thesis 6.4) over their whole engine speed change, at the Eq. 7 minimum fork "
        f"force: the synchronizer alone, and with a {up['torque_nm']:g} N m motor on the crankshaft matching the "
        f"speed until a {up['handover_rpm']:g} rpm residual (PI speed control; the motor, controller and timeline "
        f"are assumptions, params/data/phases/assist.toml). The last columns: the fork force with which the "
        f"synchronizer meets the thesis's times ({up['target_t_sync_s'] * 1e3:g} ms up, "
        f"{down['target_t_sync_s'] * 1e3:g} ms down).",
        "The thesis (6.4, 7) finds about 3.3 kN up and 2.8 kN down for full engagement, at 1.3-1.5 W/mm^2, and "
        "concludes that the motor or the engine must do most of the speed matching.",
        f"upshift: alone {rows[0][2]} ms at {rows[0][3]} W/mm^2; with the motor {rows[0][6]} ms at {rows[0][7]} "
        f"W/mm^2 after {rows[0][4]} ms of matching; downshift: alone {rows[1][2]} ms, with the motor "
        f"{rows[1][6]} ms.",
        "With the motor the synchronizer only closes the residual: its time and friction energy fall by orders of "
        "magnitude, and the force it needs for the thesis's times with them. Its mean specific power by Eq. 20 "
        "hardly falls, since Eq. 20 counts the fork's friction loss, which goes on at the same rate however short "
        "the synchronization; the cone's own share falls with the residual.",
        figure=fig1, table_html=html_table(head, rows), data=[f1])]
    trade = size_torque_tradeoff(ps)
    summary["assist_tradeoff"] = _finite_or_none(trade)
    f2 = write_csv(pd.DataFrame(trade), out, "assist_tradeoff")
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for n, dmm in TRADEOFF_SIZES:
        sel = [r for r in trade if r["n_cones"] == n and r["cone_diameter_mm"] == dmm]
        ax.plot([r["torque_nm"] for r in sel], [r["t_total_s"] * 1e3 for r in sel], "o-",
                label=f"{n} x {dmm:g} mm (A = {sel[0]['friction_area_mm2']:.0f} mm^2)")
    ax.set_xlabel("motor torque limit [N m, crankshaft]")
    ax.set_ylabel("whole shift, best handover residual [ms]")
    ax.set_title(f"1->2 from 9000 rpm, {ps.scenario.fork_force:g} N: shift time by synchronizer size and motor "
                 f"(specific power within {ps.design.specific_power_max:g} W/mm^2)", fontsize=9)
    ax.legend(fontsize=8, title="cones x mean diameter", title_fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig2 = save_figure(fig, out, "assist_tradeoff")
    trows = []
    for n, dmm in TRADEOFF_SIZES:
        sel = [r for r in trade if r["n_cones"] == n and r["cone_diameter_mm"] == dmm]
        trows.append((f"{n} x {dmm:g}", f"{sel[0]['friction_area_mm2']:.0f}",
                      *["-" if not math.isfinite(r["t_total_s"]) else
                        f"{r['t_total_s'] * 1e3:.0f} ({r['handover_rpm']:g})" for r in sel]))
    no_motor = {f"{r['n_cones']}x{r['cone_diameter_mm']:g}": r["t_total_s"] for r in trade if r["torque_nm"] == 0.0}
    items.append(Item(
        "assist_tradeoff", "The clutchless shift: synchronizer size against motor torque",
        "The upshift 1->2 from 9000 rpm over its whole speed change, for four synchronizers (cones x mean diameter, "
        f"the thesis's cone width) and motor torque limits 0-{TRADEOFF_TORQUES_NM[-1]:g} N m: the shortest whole "
        "shift (the assist file's ramps included) over the handover residuals "
        f"{', '.join(f'{h:g}' for h in TRADEOFF_RESIDUALS_RPM)} rpm (the last: the synchronizer alone) that keeps "
        f"the synchronizer's specific power within {ps.design.specific_power_max:g} W/mm^2. Table: ms (residual rpm).",
        "Not in the thesis, which sizes the synchronizer for the whole speed change.",
        "without the motor: " + ", ".join(f"{k} {'-' if not math.isfinite(v) else f'{v * 1e3:.0f} ms'}"
                                          for k, v in no_motor.items()),
        "Where the synchronizer alone breaks the specific-power limit, the motor makes the shift possible; above a "
        "few tens of N m the motor's torque, held to constant power above its base speed, sets the time, and a "
        "larger synchronizer buys little more.",
        figure=fig2, table_html=html_table(["cones x D_m [mm]", "A [mm^2]"]
                                           + [f"{t:g} N m" for t in TRADEOFF_TORQUES_NM], trows), data=[f2]))
    return items
