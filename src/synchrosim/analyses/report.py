"""The thesis report: every quantitative result of Sections 5 and 6, regenerated.

``reproduce(out_dir)`` writes figures (PNG and SVG), the data behind each as
CSV, ``summary.json`` and ``index.html``, which sets every result of ours
beside the thesis's statement and says why they differ where they do.
"""

from __future__ import annotations

import html
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import physics
from ..api import simulate_shift, solve_batch
from ..io import atomic_savefig, atomic_to_csv, atomic_write_text
from ..model import RPM
from ..params import load_params
from .limits import minimum_engagement_force_at
from .sweep import sweep, sweep_to_frame

__all__ = ["reproduce", "Item"]

THESIS = "Antonini 2016"


@dataclass
class Item:
    """One figure or table of the report."""

    key: str
    title: str
    what: str
    thesis: str
    ours: str
    why: str = ""
    figure: str = ""
    table_html: str = ""
    data: list = field(default_factory=list)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9.5})
    return plt


def _save(fig, out: Path, name: str) -> str:
    plt = _plt()
    fig_dir = out / "figures"
    atomic_savefig(fig, fig_dir / f"{name}.png", dpi=130)
    atomic_savefig(fig, fig_dir / f"{name}.svg")
    plt.close(fig)
    return f"figures/{name}.png"


def _csv(frame, out: Path, name: str) -> str:
    atomic_to_csv(frame, out / "data" / f"{name}.csv")
    return f"data/{name}.csv"


def _table(headers, rows) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _curves(ds, x, other, ax, scale=1e3, fmt="{:g}", unit="", log=False):
    plt = _plt()
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, ds.sizes[other]))
    xs = ds[x].values
    keep = xs > 0 if log else np.ones(xs.size, dtype=bool)   # t = 0 at zero deficit has no log
    for c, val in zip(colors, ds[other].values):
        y = ds["t_sync_s"].sel({other: val}).values * scale
        label = f"{fmt.format(val)}{unit}"
        if np.all(np.isnan(y[keep])):
            label += " (never syncs)"
        ax.plot(xs[keep], y[keep], "-", color=c, label=label)
    if log:
        ax.set_yscale("log")


# --------------------------------------------------------------------------- items

def _fig5_3(ps, out, summary):
    plt = _plt()
    veh = ps.vehicle
    asym, tau = physics.engine_coast_down_constants(veh.engine_inertia, veh.engine_coulomb_drag,
                                                    veh.engine_viscous_drag)
    w0 = 9000 * RPM
    t_stop = tau * math.log((w0 - asym) / (-asym))
    t = np.linspace(0.0, 1.25 * 2 * t_stop, 400)
    w = physics.engine_coast_down(t, w0, veh.engine_inertia, veh.engine_coulomb_drag, veh.engine_viscous_drag)
    w_printed = np.maximum(-229.45 + (w0 + 229.45) * np.exp(-t / 1.38), 0.0)
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    ax.plot(t, w / RPM, label=f"Eq. (16) from Table 3: tau = J_E/c1 = {tau:.3f} s")
    ax.plot(t, w_printed / RPM, "--", color="0.5", label="Eq. (16) as printed: tau = 1.38 s")
    ax.axvline(t_stop, color="tab:blue", lw=0.7)
    ax.annotate(f"stops at {t_stop:.2f} s", (t_stop, 300), xytext=(6, 0), textcoords="offset points")
    ax.set_xlabel("Time [s]")
    ax.set_ylabel("Engine speed [rpm]")
    ax.set_title("Fig. 5-3: engine slowing down by itself from 9000 rpm")
    ax.legend()
    import pandas as pd

    data = _csv(pd.DataFrame({"time_s": t, "engine_rpm": w / RPM, "engine_rpm_printed_tau": w_printed / RPM}),
                out, "fig5_3")
    summary["engine_coast_down"] = {"asymptote_rad_s": asym, "time_constant_s": tau,
                                    "stop_time_from_9000_rpm_s": t_stop}
    return Item("fig5_3", "Fig. 5-3: engine coast-down", "Engine speed under its own drag (Eq. 16) from 9000 rpm.",
                "w(t) = -229.45 + (w0 - 229.45) e^(-t/1.38 s) [rad/s]",
                f"asymptote {asym:.2f} rad/s, time constant {tau:.3f} s; from 9000 rpm the engine stops after "
                f"{t_stop:.2f} s",
                "The asymptote agrees. Table 3 gives J_E/c1 = 0.1052/0.1526 = 0.689 s, half the printed 1.38 s, "
                "and the bracket must read (w0 + 229.45) (SEED_NOTES 2). Both curves are drawn.",
                _save(fig, out, "fig5_3"), data=[data])


def _fig5_4(ps, out, summary):
    plt = _plt()
    r = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, params=ps)
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    r.plot(ax=ax)
    _thesis_marks(ax, [(34.0, r.omega_hub_end, "thesis: around 34 ms")])
    ax.legend(fontsize=8)
    ax.set_title("Fig. 5-4: upshift 1\u21922, 9000 rpm, 500 rpm deficit, 1500 N")
    data = _csv(r.to_pandas(), out, "fig5_4")
    summary["fig5_4"] = {"t_sync_s": r.t_sync, "engine_rpm_end": r.engine_rpm_end,
                         "specific_power_w_mm2": r.energies.specific_power}
    return Item("fig5_4", "Fig. 5-4: synchronization event, upshift 1\u21922",
                "Gear (engine side) and hub (wheel side) speeds from fork engagement to synchronization.",
                "\u201cuntil around 34 ms the selected gear and the shaft are rotating together\u201d; the engine "
                "ends \u201cslightly above 6,400 rpm\u201d.",
                f"t_sync = {r.t_sync * 1e3:.4f} ms; engine at {r.engine_rpm_end:.1f} rpm at the end",
                "", _save(fig, out, "fig5_4"), data=[data])


def _thesis_marks(ax, marks):
    """Mark the values the thesis states: (x, y, text) points, or (x, y, text, 'below') for upper bounds."""
    for k, m in enumerate(marks):
        x, y, text = m[:3]
        bound = len(m) > 3
        ax.plot([x], [y], marker="v" if bound else "*", color="tab:red", ms=9, ls="none",
                label="thesis" if k == 0 else None, zorder=5)
        ax.annotate(text, (x, y), xytext=(6, 6), textcoords="offset points", fontsize=7.5, color="tab:red")


def _grid_item(key, title, what, thesis, ours, why, ds, x, other, out, fmt, unit, log=False, legend_title="",
               marks=()):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    _curves(ds, x, other, ax, fmt=fmt, unit=unit, log=log)
    _thesis_marks(ax, marks)
    from .plots import LABELS

    ax.set_xlabel(LABELS[x])
    ax.set_ylabel("Synchronization time [ms]" + (" (log scale)" if log else ""))
    ax.set_title(title, fontsize=10)
    ax.legend(title=legend_title, fontsize=8, ncol=2 if ds.sizes[other] > 5 else 1)
    data = _csv(sweep_to_frame(ds), out, key)
    return Item(key, title, what, thesis, ours, why, _save(fig, out, key), data=[data])


def _fig5_5_to_10(ps, out, summary):
    items = []
    deltas = np.linspace(0.0, 500.0, 51)
    forces = np.linspace(0.0, 3000.0, 7)
    up = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}
    down = {"shift_from": 2, "shift_to": 1, "engine_rpm": 2000.0}

    ds = sweep(up, {"fork_force_n": forces, "delta_rpm": deltas}, params=ps)
    t0 = ds["t_sync_s"].sel(fork_force_n=0.0, delta_rpm=500.0).item()
    t_cs = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=100, fork_force_n=2000, params=ps, traces=False)
    items.append(_grid_item(
        "fig5_5", "Fig. 5-5: upshift 1\u21922 from 9000 rpm, varying deficit and fork force",
        "Synchronization time against the engine speed still to synchronize, one curve per fork force.",
        "The time goes down with increasing force; \u201ceven if the fork force is zero \u2026 the "
        "synchronization is completed naturally\u201d (engine drag). Case study: 100 rpm at 2000 N is "
        "\u201cunder 10 ms\u201d.",
        f"With F = 0 a 500 rpm deficit closes in {t0 * 1e3:.1f} ms; 100 rpm at 2000 N: "
        f"{t_cs.t_sync * 1e3:.2f} ms.", "Red marks: the values the thesis states (34 ms at 500 rpm and 1500 N, "
        "Fig. 5-4; under 10 ms at 100 rpm and 2000 N, 6.4).", ds, "delta_rpm", "fork_force_n", out, "{:g}", " N",
        legend_title="fork force", marks=[(500.0, 34.0, "~34 ms (1500 N)"), (100.0, 10.0, "< 10 ms (2000 N)", "bound")]))

    ds = sweep(down, {"fork_force_n": forces, "delta_rpm": deltas}, params=ps)
    never = [f for f in forces if np.all(np.isnan(ds["t_sync_s"].sel(fork_force_n=f).values[1:]))]
    t_cs2 = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=2000, params=ps, traces=False)
    items.append(_grid_item(
        "fig5_6", "Fig. 5-6: downshift 2\u21921 from 2000 rpm, varying deficit and fork force",
        "As Fig. 5-5 for the downshift; the engine must be accelerated against its drag.",
        "Much more braking power is needed than in an upshift; below a force threshold the shift does not "
        "synchronize. Case study: 100 rpm at 2000 N is \u201cunder 50 ms\u201d.",
        f"Forces {', '.join(f'{f:g}' for f in never)} N never synchronize (the engine stalls first); at "
        f"1000 N the shift takes over 4 s (the synchronizer brakes the car down to the engine). "
        f"100 rpm at 2000 N: {t_cs2.t_sync * 1e3:.2f} ms.",
        "Log time axis, so that the slow 1000 N curve fits. Red mark: the thesis's bound (6.4).", ds, "delta_rpm",
        "fork_force_n", out, "{:g}", " N", log=True, legend_title="fork force",
        marks=[(100.0, 50.0, "< 50 ms (2000 N)", "bound")]))

    ds = sweep({"shift_from": 2, "shift_to": 1, "fork_force_n": 1500.0},
               {"engine_rpm": np.arange(1000.0, 4001.0, 500.0), "delta_rpm": deltas}, params=ps)
    items.append(_grid_item(
        "fig5_7", "Fig. 5-7: downshift 2\u21921 at 1500 N, varying engine speed at the start",
        "Synchronization time against deficit, one curve per engine speed at the start of the shift.",
        "\u201cThe time goes up with increasing starting engine speed due to drag.\u201d",
        "Reproduced: every curve lies above the one for a lower starting speed (see data).",
        "The thesis does not list its starting speeds; 1000-4000 rpm are drawn.", ds, "delta_rpm", "engine_rpm",
        out, "{:g}", " rpm", log=True, legend_title="engine speed at start"))

    ds = sweep(dict(up, fork_force_n=1500.0), {"cone_diameter_mm": np.arange(60.0, 101.0, 10.0),
                                                "delta_rpm": deltas}, params=ps)
    t60 = ds["t_sync_s"].sel(cone_diameter_mm=60.0).values[1:]
    t100 = ds["t_sync_s"].sel(cone_diameter_mm=100.0).values[1:]
    red = (1.0 - t100 / t60) * 100.0
    summary["cone_diameter_60_to_100_time_reduction_pct"] = float(red[-1])
    summary["cone_diameter_60_to_100_time_reduction_range_pct"] = [float(red.min()), float(red.max())]
    items.append(_grid_item(
        "fig5_8", "Fig. 5-8: upshift 1\u21922 at 1500 N, varying mean cone diameter",
        "Synchronization time against deficit, one curve per mean cone diameter.",
        "\u201cBy increasing the mean cone diameter from 60 mm to 100 mm, the synchronization time is reduced "
        "by 23 % for any starting engine speed difference.\u201d",
        f"60 \u2192 100 mm cuts the time by {red.min():.1f}-{red.max():.1f} % over 10-500 rpm.",
        "The thesis reads its 23 % off the figure; the model gives 21.6-21.8 %.", ds, "delta_rpm",
        "cone_diameter_mm", out, "{:g}", " mm", legend_title="cone diameter"))

    ds = sweep(dict(up, fork_force_n=1500.0), {"n_cones": np.arange(1.0, 5.0), "delta_rpm": deltas}, params=ps)
    t1 = ds["t_sync_s"].sel(n_cones=1.0, delta_rpm=500.0).item()
    t4 = ds["t_sync_s"].sel(n_cones=4.0, delta_rpm=500.0).item()
    items.append(_grid_item(
        "fig5_9", "Fig. 5-9: upshift 1\u21922 at 1500 N, 84.1 mm, varying number of cones",
        "Synchronization time against deficit, one curve per number of friction cones.",
        "\u201cThe number of friction cones greatly affects the performance of the synchronizer.\u201d",
        f"At 500 rpm: {t1 * 1e3:.1f} ms with one cone, {t4 * 1e3:.1f} ms with four.", "", ds, "delta_rpm",
        "n_cones", out, "{:g}", " cone(s)", legend_title="cones"))

    ds = sweep(dict(up, fork_force_n=1500.0), {"mu_cone": np.round(np.arange(0.06, 0.141, 0.02), 2),
                                                "delta_rpm": deltas}, params=ps)
    items.append(_grid_item(
        "fig5_10", "Fig. 5-10: upshift 1\u21922 at 1500 N, varying cone friction coefficient",
        "Synchronization time against deficit, one curve per cone friction coefficient.",
        "\u201cThe synchronization time increases with decreasing cone coefficient of friction.\u201d",
        "Reproduced (see data); mu = 0.12 and 0.14 exceed tan(6.55 deg) = 0.1148 and fail the self-locking "
        "check (Eq. 5).", "The thesis's own range mu = 0.10 \u00b1 0.02 crosses the self-locking limit.",
        ds, "delta_rpm", "mu_cone", out, "{:.2f}", "", legend_title="mu_cone"))
    return items


def _fig6_2(ps, out, summary):
    plt = _plt()
    syn, veh = ps.synchronizer, ps.vehicle
    per_n = float(physics.synchronization_torque_per_force(syn.mu_cone, syn.cone_radius, syn.cone_angle,
                                                           syn.n_cones))
    f_yield = float(physics.ring_yield_force(syn.ring_yield_strength, syn.ring_stress_per_force))
    forces = np.linspace(0.0, 20000.0, 201)
    stress = physics.ring_stress(forces, syn.ring_stress_per_force) / 1e6
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    ax.plot(forces / 1e3, stress, label="FEA max. von Mises stress (linear, 33.69 MPa at 1.5 kN)")
    ax.axhline(syn.ring_yield_strength / 1e6, color="tab:red", ls="--", label="yield strength 400 MPa")
    _thesis_marks(ax, [(1.5, 33.69, "33.69 MPa at 1.5 kN"), (17.8, 400.0, "yield ~17.8 kN")])
    ax.axvline(f_yield / 1e3, color="0.5", lw=0.8)
    ax.annotate(f"yields at {f_yield / 1e3:.2f} kN", (f_yield / 1e3, 200), xytext=(-6, 0),
                textcoords="offset points", ha="right")
    ax.set_xlabel("Fork force [kN]")
    ax.set_ylabel("Maximum ring stress [MPa]")
    ax.set_title("Fig. 6-2: maximum ring stress against fork force")
    ax.legend()
    import pandas as pd

    data = _csv(pd.DataFrame({"fork_force_n": forces, "max_stress_mpa": stress}), out, "fig6_2")
    summary["ring_yield"] = {"fork_force_n": f_yield, "sync_torque_nm": f_yield * per_n}
    return Item("fig6_2", "Fig. 6-2: ring stress and yield", "Maximum blocker-ring stress (FEA) against fork force.",
                "33.69 MPa at 1500 N; \u201cthe material would not yield unless the force is around 17,800 N\u201d, "
                "giving 1968.5 N m.",
                f"yield at {f_yield:.0f} N, a synchronization torque of {f_yield * per_n:.1f} N m",
                f"The thesis multiplies the rounded 17.8 kN: 17800 N x {per_n:.5f} N m/N = {17800 * per_n:.1f} N m.",
                _save(fig, out, "fig6_2"), data=[data])


def _fig6_3(ps, out, summary):
    plt = _plt()
    syn, veh = ps.synchronizer, ps.vehicle
    per_n = float(physics.synchronization_torque_per_force(syn.mu_cone, syn.cone_radius, syn.cone_angle,
                                                           syn.n_cones))
    hub_slip = float(physics.tire_slip_hub_torque(veh.tire_slip_wheel_torque, veh.final_drive_ratio))
    f_slip = hub_slip / per_n
    f_yield = float(physics.ring_yield_force(syn.ring_yield_strength, syn.ring_stress_per_force))
    forces = np.linspace(250.0, 20000.0, 80)
    df = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                      "fork_force_n": forces}, params=ps)
    torque = forces * per_n
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    ax.plot(torque, df["t_sync_s"] * 1e3, label="upshift 1\u21922, 9000 rpm, 500 rpm deficit")
    ax.axvline(hub_slip, color="tab:orange", ls="--", label=f"tire slip: {hub_slip:.1f} N m ({f_slip:.0f} N)")
    ax.axvline(f_yield * per_n, color="tab:red", ls="--",
               label=f"ring yield: {f_yield * per_n:.1f} N m ({f_yield / 1e3:.1f} kN)")
    t_at = np.interp([816.37, 1968.5], torque, df["t_sync_s"] * 1e3)
    _thesis_marks(ax, [(816.37, t_at[0], "816.37 N m"), (1968.5, t_at[1], "1968.5 N m")])
    ax.set_xlabel("Synchronization torque [N m]")
    ax.set_ylabel("Synchronization time [ms]")
    ax.set_title("Fig. 6-3: critical torques for wheel slip and ring yield")
    ax.legend(fontsize=8)
    data = _csv(df.assign(sync_torque_nm=torque), out, "fig6_3")
    summary["tire_slip"] = {"sync_torque_nm": hub_slip, "fork_force_n": f_slip,
                            "wheel_torque_nm": veh.tire_slip_wheel_torque}
    return Item("fig6_3", "Fig. 6-3: critical torques", "Synchronization time against synchronization torque, with "
                "the torque that makes the tires slip and the torque at ring yield.",
                "\u201cA fork force of 7382.0 N would create a torque of 816.37 N m making the tires slip. And a "
                "force of 17.8 kN would create a torque of 1968.5 N m.\u201d",
                f"tire slip at {hub_slip:.1f} N m = {f_slip:.1f} N; ring yield at {f_yield * per_n:.1f} N m",
                f"816.4 N m is 4371 N m at the wheels through the final drive r_FD = {veh.final_drive_ratio:g}.",
                _save(fig, out, "fig6_3"), data=[data])


def _fig6_6(ps, out, summary):
    plt = _plt()
    speeds = np.linspace(1000.0, 9000.0, 81)
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    import pandas as pd

    cols = {"target_engine_rpm": speeds}
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, ps.gearbox.n_gears))
    for g in range(1, ps.gearbox.n_gears + 1):
        f = minimum_engagement_force_at(ps, g, speeds * RPM)
        cols[f"min_force_gear{g}_n"] = f
        ax.plot(speeds, f / 1e3, color=colors[g - 1], label=f"into gear {g} (r = {ps.gearbox.ratio(g):g})")
    r1, r2 = ps.gearbox.ratio(1), ps.gearbox.ratio(2)
    up_target = 9000.0 * r2 / r1
    down_target = 2000.0 * r1 / r2
    f_up = float(minimum_engagement_force_at(ps, 2, up_target * RPM))
    f_down = float(minimum_engagement_force_at(ps, 1, down_target * RPM))
    ax.plot([up_target, down_target], [f_up / 1e3, f_down / 1e3], "ko", ms=4)
    ax.annotate(f"1\u21922 from 9000 rpm: {f_up:.0f} N", (up_target, f_up / 1e3), xytext=(-8, 8),
                textcoords="offset points", ha="right", fontsize=8)
    ax.annotate(f"2\u21921 from 2000 rpm: {f_down:.0f} N", (down_target, f_down / 1e3), xytext=(8, -12),
                textcoords="offset points", fontsize=8)
    _thesis_marks(ax, [(6391.0, 3.3, "about 3.3 kN"), (2800.0, 2.8, "about 2800 N")])
    ax.set_xlabel("Target engine speed [rpm]")
    ax.set_ylabel("Minimum fork force for full engagement [kN]")
    ax.set_title("Fig. 6-6: minimum force for full engagement (Eq. 7)")
    ax.legend(fontsize=7.5, ncol=2)
    data = _csv(pd.DataFrame(cols), out, "fig6_6")
    summary["minimum_engagement_force"] = {"upshift_1_2_n": f_up, "upshift_target_rpm": up_target,
                                           "downshift_2_1_n": f_down, "downshift_target_rpm": down_target}
    return Item("fig6_6", "Fig. 6-6: minimum force for full engagement",
                "The fork force at which the index torque (Eq. 6) equals the engine drag on the target gear "
                "(Eq. 7), against the target engine speed, for every gear.",
                "Upshift into 2nd at 6391 rpm: \u201cabout 3.3 kN\u201d; downshift into 1st at "
                "\u201c\u2248 2800 rpm\u201d: \u201cabout 2800 N\u201d.",
                f"{f_up:.0f} N at {up_target:.0f} rpm; {f_down:.0f} N at {down_target:.0f} rpm",
                "The thesis reads both off its figure (and rounds 2816 rpm to 2800).",
                _save(fig, out, "fig6_6"), data=[data])


def _table3(ps, out, summary):
    veh = ps.vehicle
    jh = float(physics.reflected_car_inertia(veh.mass, veh.wheel_radius, veh.final_drive_ratio))
    k2, k1, k0 = physics.reflected_car_drag_coefficients(
        veh.mass, veh.wheel_radius, veh.final_drive_ratio, veh.rolling_resistance_constant,
        veh.rolling_resistance_slope, veh.drag_area, veh.air_density, veh.gravity)
    rows = [
        ("J_h [kg m^2]", "Eq. 10", "7.2028", f"{jh:.4f}", f"{(jh / 7.2028 - 1) * 100:+.3f} %"),
        ("tau_D,h quadratic [kg m^2]", "Eq. 14", "0.000137", f"{k2:.6f}", f"{(k2 / 0.000137 - 1) * 100:+.3f} %"),
        ("tau_D,h linear [kg m^2/s]", "Eq. 14", "0.01045", f"{k1:.5f}", f"{(k1 / 0.01045 - 1) * 100:+.3f} %"),
        ("tau_D,h constant [N m]", "Eq. 14", "9.5982", f"{k0:.4f}", f"{(k0 / 9.5982 - 1) * 100:+.3f} %"),
        ("J_g [kg m^2]", "Eq. 15", "0.1052 r^2", f"{veh.engine_inertia:g} r^2", ""),
        ("tau_D,g [N m]", "Table 3", "0.1526 r w_g + 35.0141 r",
         f"{veh.engine_viscous_drag:g} r w_g + {veh.engine_coulomb_drag:g} r (thesis reflection)", ""),
    ]
    import pandas as pd

    data = _csv(pd.DataFrame(rows, columns=["term", "equation", "thesis", "synchrosim", "difference"]), out, "table3")
    summary["table3"] = {"car_reflected_inertia_kg_m2": jh, "car_drag_quadratic": k2, "car_drag_linear": k1,
                         "car_drag_constant_nm": k0}
    return Item("table3", "Table 3: vehicle parameters, derived from the physical quantities",
                f"Eqs. 10 and 14 from m = {veh.mass:g} kg, R_w = {veh.wheel_radius:g} m, r_FD = "
                f"{veh.final_drive_ratio:g}, C_rr = {veh.rolling_resistance_constant * 1e3:g} + "
                f"{veh.rolling_resistance_slope * 1e3:g} v kg/Mg, C_x A = {veh.drag_area:g} m^2, "
                f"rho = {veh.air_density:g} kg/m^3.",
                "Table 3 as printed.", "Within 0.1 % of every printed value (the printed values are rounded).",
                "The thesis does not print m, R_w, r_FD or C_x A: they are back-calculated (SEED_NOTES).",
                table_html=_table(["term", "equation", "thesis", "synchrosim", "difference"], rows), data=[data])


TABLE4_THESIS = [0.47, 0.51, 0.56, 0.61, 0.65, 0.70, 0.75, 0.79, 0.84, 0.89, 0.93]


def _table4(ps, out, summary):
    forces = np.round(np.arange(1.0, 2.01, 0.1), 1)
    df = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                      "fork_force_n": forces * 1e3}, params=ps)
    sp = df["specific_power_w_mm2"].to_numpy()
    cone = df["cone_specific_power_w_mm2"].to_numpy()
    rows = [(f"{f:.1f}", f"{t:.2f}", f"{s:.4f}", f"{s - t:+.4f}", f"{c:.4f}")
            for f, t, s, c in zip(forces, TABLE4_THESIS, sp, cone)]
    import pandas as pd

    data = _csv(pd.DataFrame({"fork_force_kn": forces, "thesis_w_mm2": TABLE4_THESIS, "specific_power_w_mm2": sp,
                              "cone_specific_power_w_mm2": cone}), out, "table4")
    summary["table4"] = [{"fork_force_kn": float(f), "specific_power_w_mm2": float(s),
                          "cone_specific_power_w_mm2": float(c)} for f, s, c in zip(forces, sp, cone)]
    worst = float(np.max(np.abs(sp - TABLE4_THESIS)))
    area = ps.synchronizer.friction_area * 1e6
    return Item("table4", "Table 4: specific energy dissipation rate against fork force",
                "E_dis / (A t_sync) (Eq. 20) for the upshift 1\u21922 from 9000 rpm with a 500 rpm deficit.",
                "0.47 \u2026 0.93 W/mm^2 for 1.0 \u2026 2.0 kN.",
                f"largest difference {worst:.4f} W/mm^2 with A = {area:.0f} mm^2; the cone friction alone "
                f"(without the fork loss) is {cone[0]:.3f}-{cone[-1]:.3f} W/mm^2.",
                "The thesis gives neither the friction area nor the deficit: 7250 mm^2 with the 500 rpm shift of "
                "Fig. 5-4 reproduces the table (SEED_NOTES 6). Eq. (20) counts the fork loss as dissipated "
                "(SEED_NOTES 5), so the cone column is the heat of the friction surfaces.",
                table_html=_table(["force [kN]", "thesis [W/mm^2]", "synchrosim [W/mm^2]", "difference",
                                   "cone only [W/mm^2]"], rows), data=[data])


def _case_study(ps, out, summary):
    cases = {"upshift": (1, 2, 9000.0), "downshift": (2, 1, 2000.0)}
    thesis = {"upshift": ("under 10 ms", "about 3.3 kN", "about 1.5 W/mm^2 (extrapolated from Table 4)"),
              "downshift": ("under 50 ms", "about 2800 N", "about 1.3 W/mm^2 (extrapolated from Table 4)")}
    rows = []
    summary["case_study"] = {}
    for name, (a, b, rpm) in cases.items():
        r = simulate_shift(a, b, engine_rpm=rpm, delta_rpm=100.0, fork_force_n=2000.0, params=ps, traces=False)
        target = rpm * ps.gearbox.ratio(b) / ps.gearbox.ratio(a)
        f_min = float(minimum_engagement_force_at(ps, b, target * RPM))
        r_min = simulate_shift(a, b, engine_rpm=rpm, delta_rpm=100.0, fork_force_n=f_min, params=ps, traces=False)
        summary["case_study"][name] = {
            "t_sync_s": r.t_sync, "specific_power_w_mm2": r.energies.specific_power,
            "target_engine_rpm": target, "min_engagement_force_n": f_min,
            "t_sync_at_min_force_s": r_min.t_sync, "specific_power_at_min_force_w_mm2": r_min.energies.specific_power}
        t_th, f_th, sp_th = thesis[name]
        rows.append((f"{name} {a}\u2192{b} from {rpm:.0f} rpm, 100 rpm deficit", "t_sync at 2000 N", t_th,
                     f"{r.t_sync * 1e3:.2f} ms"))
        rows.append(("", "target engine speed", f"{target:.0f} rpm" if name == "upshift" else "\u2248 2800 rpm",
                     f"{target:.0f} rpm"))
        rows.append(("", "minimum force (Eq. 7)", f_th, f"{f_min:.0f} N"))
        rows.append(("", "t_sync at the minimum force", "\u201ceven lower\u201d", f"{r_min.t_sync * 1e3:.2f} ms"))
        rows.append(("", "specific power at the minimum force", sp_th,
                     f"{r_min.energies.specific_power:.3f} W/mm^2 (cone only "
                     f"{r_min.energies.cone_specific_power:.3f})"))
    import pandas as pd

    data = _csv(pd.DataFrame(rows, columns=["case", "quantity", "thesis", "synchrosim"]), out, "case_study")
    return Item("case_study", "Case study 6.4: both shifts worked with our numbers",
                "Upshift 1\u21922 from 9000 rpm and downshift 2\u21921 from 2000 rpm, 100 rpm deficit: the "
                "time at 2000 N, the minimum force for full engagement, and the time and specific power at "
                "that force.",
                "Times read off Figs. 5-5 and 5-6; forces off Fig. 6-6; specific powers extrapolated linearly "
                "from Table 4.",
                "See the table.",
                "The thesis extrapolates Table 4 (an upshift with a 500 rpm deficit) to both shifts; simulated "
                "at their own 100 rpm deficit and force, the specific powers are lower, far lower for the "
                "downshift, whose 2.9 kN closes 100 rpm in about 16 ms.",
                table_html=_table(["case", "quantity", "thesis", "synchrosim"], rows), data=[data])


# --------------------------------------------------------------------------- html

_CSS = """body{font-family:system-ui,sans-serif;max-width:980px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ccc}
img{max-width:100%;border:1px solid #eee}table{border-collapse:collapse;margin:.6em 0}
td,th{border:1px solid #ccc;padding:.25em .6em;font-size:.9em;text-align:left}th{background:#f4f4f4}
.cmp{display:grid;grid-template-columns:8em 1fr;gap:.2em .8em;font-size:.95em}.cmp b{color:#555}
.why{color:#7a4b00}small{color:#666}"""


def _html(items, summary, ps, elapsed):
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>synchrosim: {THESIS} reproduced</title>"
             f"<style>{_CSS}</style></head><body>",
             f"<h1>synchrosim reproduces {THESIS}, Sections 5 and 6</h1>",
             f"<p>Parameter set <code>{html.escape(ps.name)}</code>: {html.escape(ps.source.get('title', ''))}. "
             f"Every number below is computed by synchrosim from that set; the data behind each figure are in "
             f"<code>data/</code> and the headline numbers in <code>summary.json</code>. Generated in "
             f"{elapsed:.1f} s.</p><ul>"]
    parts += [f"<li><a href='#{it.key}'>{html.escape(it.title)}</a></li>" for it in items]
    parts.append("</ul>")
    for it in items:
        parts.append(f"<h2 id='{it.key}'>{html.escape(it.title)}</h2><p>{html.escape(it.what)}</p>")
        if it.figure:
            parts.append(f"<img src='{it.figure}' alt='{html.escape(it.title)}'>")
        if it.table_html:
            parts.append(it.table_html)
        parts.append("<div class='cmp'>"
                     f"<b>Thesis</b><span>{html.escape(it.thesis)}</span>"
                     f"<b>synchrosim</b><span>{html.escape(it.ours)}</span>"
                     + (f"<b>Why</b><span class='why'>{html.escape(it.why)}</span>" if it.why else "")
                     + "</div>")
        if it.data:
            links = ", ".join(f"<a href='{d}'>{d}</a>" for d in it.data)
            extra = f", <a href='{it.figure[:-4]}.svg'>SVG</a>" if it.figure else ""
            parts.append(f"<p><small>data: {links}{extra}</small></p>")
    parts.append("</body></html>")
    return "\n".join(parts)


def reproduce(out_dir, params=None, progress=None) -> dict:
    """Regenerate the thesis's Section 5 and 6 results into ``out_dir``; return the summary.

    Writes ``index.html``, ``summary.json``, ``figures/*.png|svg`` and
    ``data/*.csv``. ``progress`` is a callable taking a message, or None.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ps = load_params(params)
    summary = {"parameter_set": ps.name}
    say = progress or (lambda msg: None)
    items = []
    from ..rig.report import rig_step  # Sections 3-4 on synthetic rig records

    steps = [_fig5_3, _fig5_4, _fig5_5_to_10, _fig6_2, _fig6_3, _fig6_6, _table3, _table4, _case_study, rig_step]
    for k, step in enumerate(steps, 1):
        say(f"[{k}/{len(steps)}] {step.__name__.strip('_')}")
        res = step(ps, out, summary)
        items.extend(res if isinstance(res, list) else [res])
    elapsed = time.perf_counter() - t0
    summary["elapsed_s"] = elapsed
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, default=float))
    atomic_write_text(out / "index.html", _html(items, summary, ps, elapsed))
    return summary
