"""The thesis report: every quantitative result of Sections 5 and 6, regenerated.

``reproduce(out_dir)`` writes figures (PNG and SVG), the data behind each as
CSV, ``summary.json`` and ``index.html``, which sets every result of ours
beside the thesis's statement and says why they differ where they do.

Every statement under "synchrosim" and "Why" is computed from the results of
the parameter set given, so it holds for any set; the "Thesis" column quotes
the thesis verbatim. Items that need optional data the set lacks
(``synchronizer.friction_area``, ``ring_stress_per_force``,
``ring_yield_strength``, ``vehicle.tire_slip_wheel_torque``) are skipped, or
drawn without the missing part, and listed with the reason in index.html and
under ``"skipped"`` in summary.json.

Every figure item is three steps (:mod:`synchrosim.report_items`):
``<item>_data(params)`` computes it (e.g. :func:`fig5_4_data`),
``draw_<item>(data)`` draws it (:func:`draw_fig5_4`), and the report's writer
saves both and states the result beside the thesis; other front ends (the
explorer) call the first two alone.
"""

from __future__ import annotations

import html
import json
import math
import time
from pathlib import Path

import numpy as np

from .. import physics
from ..api import simulate_shift, solve_batch
from ..io import atomic_write_text
from ..model import RPM, sync_torque_per_force
from ..params import load_params
from ..report_items import Item, html_table, pyplot, save_figure, write_csv
from ..status import STATUS_NAMES
from .design_checks import minimum_engagement_force_at
from .threshold import threshold_force
from .sweep import sweep, sweep_to_frame

__all__ = ["reproduce", "Item", "draw_sweep_curves",
           "fig5_3_data", "draw_fig5_3", "fig5_4_data", "draw_fig5_4", "fig5_5_data", "draw_fig5_5",
           "fig5_6_data", "draw_fig5_6", "fig5_7_data", "draw_fig5_7", "fig5_8_data", "draw_fig5_8",
           "fig5_9_data", "draw_fig5_9", "fig5_10_data", "draw_fig5_10", "fig6_2_data", "draw_fig6_2",
           "fig6_3_data", "draw_fig6_3", "fig6_6_data", "draw_fig6_6", "table3_data", "table4_data",
           "case_study_data", "force_rise_data", "draw_force_rise"]

THESIS = "Antonini 2016"


#: The optional parameters each item needs, as (section, field).
_NEEDS = {
    "friction_area": ("synchronizer", "friction_area"),
    "ring_stress_per_force": ("synchronizer", "ring_stress_per_force"),
    "ring_yield_strength": ("synchronizer", "ring_yield_strength"),
    "tire_slip_wheel_torque": ("vehicle", "tire_slip_wheel_torque"),
}


def _missing(ps, *names):
    """The optional parameters among ``names`` the set lacks, as 'section.field'."""
    out = []
    for n in names:
        sec, fld = _NEEDS[n]
        if n == "friction_area":   # given, or from the geometry (n_cones pi D_m b_w)
            if ps.synchronizer.area() is None:
                out.append(f"{sec}.{fld}")
            continue
        if not getattr(getattr(ps, sec), fld):
            out.append(f"{sec}.{fld}")
    return out


def _skip(summary, key, title, missing, what):
    """Record that ``what`` of item ``key`` was skipped for want of ``missing``."""
    entry = {"item": key, "title": title, "skipped": what, "missing": list(missing),
             "reason": "the parameter set has no " + ", ".join(missing)}
    summary.setdefault("skipped", []).append(entry)
    return entry


def _finite_or_none(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _outcome(r, fmt="{:.2f} ms"):
    """A simulate_shift result's time, or why it has none."""
    if r.status == "synced":
        return fmt.format(r.t_sync * 1e3)
    return f"no synchronization ({r.reason})"


def _ms(t, fmt="{:.1f} ms"):
    return fmt.format(t * 1e3) if math.isfinite(t) else "no synchronization"


_plt = pyplot
_csv = write_csv
_table = html_table


def _save(fig, out: Path, name: str) -> str:
    """Write a figure of the report (PNG and SVG) in the report's style; the one place the writers save."""
    _plt()
    return save_figure(fig, out, name)


#: Line style of the points where the engine falls below idle before the speeds meet (thesis 7.2).
IDLE_STYLE = dict(ls=(0, (6, 3)), lw=2.0)
IDLE_LABEL = "engine below idle before sync"
#: Line style and label of the curves whose cone self-locks (Eq. 5 fails: mu_c >= tan alpha_c), Fig. 5-10.
SELF_LOCKING_STYLE = ("-.", " self-locking (\u03bc \u2265 tan \u03b1)")
#: Marker of the points whose fork force is below the threshold F*: the speed gap first grows.
GROWS_STYLE = dict(ls="none", marker="o", mfc="none", mec="0.15", ms=4.0, mew=0.8)
GROWS_LABEL = "F < F*: the speed gap first grows"


def _curves(ds, x, other, ax, scale=1e3, fmt="{:g}", unit="", log=False, below_idle=None, grows=None,
            styles=None, suffix=None):
    """One curve of t_sync per value of ``other``.

    ``below_idle`` and ``grows`` are boolean arrays (n_other, n_x): those points
    are drawn in :data:`IDLE_STYLE` / marked with :data:`GROWS_STYLE`.
    ``styles`` maps a value of ``other`` to (line style, label suffix);
    ``suffix`` maps a value to extra label text. Returns the style-key handles
    for the legend.
    """
    plt = _plt()
    from matplotlib.lines import Line2D

    colors = plt.cm.viridis(np.linspace(0.0, 0.9, ds.sizes[other]))
    xs = ds[x].values
    keep = xs > 0 if log else np.ones(xs.size, dtype=bool)   # t = 0 at zero deficit has no log
    any_idle = any_grows = False
    for i, (c, val) in enumerate(zip(colors, ds[other].values)):
        y = ds["t_sync_s"].sel({other: val}).values * scale
        ls, extra = (styles or {}).get(val, ("-", ""))
        label = f"{fmt.format(val)}{unit}{extra}"
        if suffix and val in suffix:
            label += suffix[val]
        if np.all(np.isnan(y[keep])):
            label += " (never syncs)"
        idle = np.zeros(xs.size, dtype=bool) if below_idle is None else np.asarray(below_idle[i], dtype=bool)
        idle &= np.isfinite(y) & keep
        if idle.any():
            label += f" ({IDLE_LABEL})"
            any_idle = True
        normal = keep & ~idle
        # the idle part is drawn over the normal one, sharing the boundary point
        y_normal = np.where(normal, y, np.nan)
        first = True
        if np.isfinite(y_normal).any() or not idle.any():
            ax.plot(xs[keep], y_normal[keep], ls=ls, color=c, label=label)
            first = False
        if idle.any():
            edge = idle | np.r_[idle[1:], False] | np.r_[False, idle[:-1]]
            ax.plot(xs, np.where(edge & keep, y, np.nan), color=c, label=label if first else None,
                    **IDLE_STYLE)
        if grows is not None:
            g = np.asarray(grows[i], dtype=bool) & np.isfinite(y) & keep
            if g.any():
                any_grows = True
                ax.plot(xs[g], y[g], color=c, markevery=3 if g.sum() > 12 else 1, **GROWS_STYLE)
    if log:
        ax.set_yscale("log")
    keys = []
    if any_idle:
        keys.append(Line2D([], [], color="0.3", label=IDLE_LABEL, **IDLE_STYLE))
    if any_grows:
        keys.append(Line2D([], [], color="0.3", label=GROWS_LABEL, **GROWS_STYLE))
    return keys


# --------------------------------------------------------------------------- items
#
# Each item is three steps: ``<item>_data(params)`` computes what it shows, ``draw_<item>(data)`` draws
# the figure from that data alone, and the writer ``_<item>(ps, out, summary)`` saves the figure and the
# data, fills the summary and states the result beside the thesis's (an Item for index.html).

def _require(ps, key, *names):
    """Refuse to compute item ``key`` on a set that lacks the optional parameters ``names``."""
    from ..errors import ParameterError

    missing = _missing(ps, *names)
    if missing:
        raise ParameterError(f"{key} needs {', '.join(missing)}: the parameter set '{ps.name}' has none")


def fig5_3_data(params=None) -> dict:
    """Fig. 5-3: the engine slowing down by itself from 9000 rpm (Eq. 16), with Table 3's and the printed tau.

    Returns time_s [s], engine_rpm and engine_rpm_printed_tau [rpm] (400 points), asymptote_rad_s
    [rad/s], time_constant_s [s] and stop_time_from_9000_rpm_s [s].
    """
    ps = load_params(params)
    veh = ps.vehicle
    asym, tau = physics.engine_coast_down_constants(veh.engine_inertia, veh.engine_coulomb_drag,
                                                    veh.engine_viscous_drag)
    w0 = 9000 * RPM
    t_stop = tau * math.log((w0 - asym) / (-asym))
    t = np.linspace(0.0, 1.25 * 2 * t_stop, 400)
    w = physics.engine_coast_down(t, w0, veh.engine_inertia, veh.engine_coulomb_drag, veh.engine_viscous_drag)
    w_printed = np.maximum(-229.45 + (w0 + 229.45) * np.exp(-t / 1.38), 0.0)
    return {"time_s": t, "engine_rpm": w / RPM, "engine_rpm_printed_tau": w_printed / RPM,
            "asymptote_rad_s": asym, "time_constant_s": tau, "stop_time_from_9000_rpm_s": t_stop}


def draw_fig5_3(data):
    """The figure of :func:`fig5_3_data`."""
    plt = _plt()
    t, tau, t_stop = data["time_s"], data["time_constant_s"], data["stop_time_from_9000_rpm_s"]
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    ax.plot(t, data["engine_rpm"], label=f"Eq. (16) from Table 3: tau = J_E/c1 = {tau:.3f} s")
    ax.plot(t, data["engine_rpm_printed_tau"], "--", color="0.5", label="Eq. (16) as printed: tau = 1.38 s")
    ax.axvline(t_stop, color="tab:blue", lw=0.7)
    ax.annotate(f"stops at {t_stop:.2f} s", (t_stop, 300), xytext=(6, 0), textcoords="offset points")
    ax.set_xlabel("Time [s]")
    ax.set_ylabel("Engine speed [rpm]")
    ax.set_title("Fig. 5-3: engine slowing down by itself from 9000 rpm")
    ax.legend()
    return fig


def _fig5_3(ps, out, summary):
    import pandas as pd

    d = fig5_3_data(ps)
    fig = draw_fig5_3(d)
    veh = ps.vehicle
    asym, tau, t_stop = d["asymptote_rad_s"], d["time_constant_s"], d["stop_time_from_9000_rpm_s"]
    data = _csv(pd.DataFrame({k: d[k] for k in ("time_s", "engine_rpm", "engine_rpm_printed_tau")}), out, "fig5_3")
    summary["engine_coast_down"] = {"asymptote_rad_s": asym, "time_constant_s": tau,
                                    "stop_time_from_9000_rpm_s": t_stop}
    agrees = abs(asym + 229.45) <= 0.005 * 229.45
    why = ("The asymptote agrees with the printed 229.45 rad/s. " if agrees else
           f"The asymptote differs from the printed 229.45 rad/s ({asym:.2f} rad/s from this set's drag). ")
    why += (f"This set gives J_E/c1 = {veh.engine_inertia:g}/{veh.engine_viscous_drag:g} = {tau:.3f} s against "
            "the printed 1.38 s (Table 3's own 0.1052/0.1526 = 0.689 s is half of it), and the bracket must read "
            "(w0 + 229.45) (SEED_NOTES 2). Both curves are drawn.")
    return Item("fig5_3", "Fig. 5-3: engine coast-down", "Engine speed under its own drag (Eq. 16) from 9000 rpm.",
                "w(t) = -229.45 + (w0 - 229.45) e^(-t/1.38 s) [rad/s]",
                f"asymptote {asym:.2f} rad/s, time constant {tau:.3f} s; from 9000 rpm the engine stops after "
                f"{t_stop:.2f} s", why, _save(fig, out, "fig5_3"), data=[data])


def fig5_4_data(params=None) -> dict:
    """Fig. 5-4: the upshift 1->2 from 9000 rpm with a 500 rpm deficit at 1500 N, with traces.

    Returns ``result``, the :class:`~synchrosim.result.ShiftResult`.
    """
    ps = load_params(params)
    return {"result": simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, params=ps)}


def draw_fig5_4(data):
    """The figure of :func:`fig5_4_data`: both speed traces, and the thesis's 34 ms."""
    plt = _plt()
    r = data["result"]
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    r.plot(ax=ax)
    _thesis_marks(ax, [(34.0, r.omega_hub_end, "thesis: around 34 ms")])
    ax.legend(fontsize=8)
    ax.set_title("Fig. 5-4: upshift 1\u21922, 9000 rpm, 500 rpm deficit, 1500 N")
    return fig


def _fig5_4(ps, out, summary):
    d = fig5_4_data(ps)
    r = d["result"]
    fig = draw_fig5_4(d)
    data = _csv(r.to_pandas(), out, "fig5_4")
    summary["fig5_4"] = {"t_sync_s": _finite_or_none(r.t_sync), "engine_rpm_end": r.engine_rpm_end,
                         "specific_power_w_mm2": _finite_or_none(r.energies.specific_power)}
    return Item("fig5_4", "Fig. 5-4: synchronization event, upshift 1\u21922",
                "Gear (engine side) and hub (wheel side) speeds from fork engagement to synchronization.",
                "\u201cuntil around 34 ms the selected gear and the shaft are rotating together\u201d; the engine "
                "ends \u201cslightly above 6,400 rpm\u201d.",
                f"t_sync = {_outcome(r, '{:.4f} ms')}; engine at {r.engine_rpm_end:.1f} rpm at the end",
                "", _save(fig, out, "fig5_4"), data=[data])


def _thesis_marks(ax, marks):
    """Mark the values the thesis states: (x, y, text) points, or (x, y, text, 'bound') for upper bounds.

    A dict as the last element of a mark is passed to ``annotate`` (e.g. another ``xytext``, ``ha``), so
    that the text can be put where it covers no data.
    """
    for k, m in enumerate(marks):
        x, y, text = m[:3]
        kw = dict(xytext=(6, 6), textcoords="offset points", fontsize=7.5, color="tab:red")
        if isinstance(m[-1], dict):
            kw.update(m[-1])
        bound = "bound" in m[3:]
        ax.plot([x], [y], marker="v" if bound else "*", color="tab:red", ms=9, ls="none",
                label="thesis" if k == 0 else None, zorder=5)
        if text:
            ax.annotate(text, (x, y), **kw)


#: A thin leader from a thesis mark to its label, when the label sits away from the lines.
_MARK_ARROW = dict(arrowstyle="-", color="tab:red", lw=0.7, shrinkB=5)


THRESHOLD_EQUATION = ("F* = -A/B with d(w_g - w_h)/dt at t = 0 = A + B F, A = -tau_D,g(w_g0)/J_g + "
                      "tau_D,h(w_h0)/J_h, B = -dir c_s (1/J_g + 1/J_h) + c_f/J_h (Eqs. 1-2, 4, 8; "
                      "tau_s = dir c_s F, tau_f = c_f F)")
_THRESHOLD_WHY = ("F* solves the torque balance at t = 0 (Eqs. 1-2) for the force at which the gap's rate is zero: "
                  + THRESHOLD_EQUATION + ". Below F* the engine side slows faster than the wheels at first; the "
                  "speeds may still meet once the car has slowed, after the engine has fallen far below any idle "
                  "speed: the thesis's \u201cdoes not synchronize\u201d (7.2). The idle speed, {idle:.0f} rpm, is "
                  "an assumption (vehicle.engine_idle_speed; the thesis gives none).")


def _downshift_extras(ds, fixed, x, other, ps):
    """Add the lowest engine speed and the threshold force F* to a 2-D downshift sweep ``ds`` (dims other, x).

    Returns the new Dataset and masks (n_other, n_x): ``below_idle`` (the engine falls below idle before the
    end of the run) and ``grows`` (the force is below F*: the speed gap first grows).
    """
    from .threshold import threshold_force

    o, xx = np.meshgrid(ds[other].values, ds[x].values, indexing="ij")
    cases = dict(fixed)
    cases[other] = o.ravel()
    cases[x] = xx.ravel()
    df = solve_batch(cases, params=ps)
    rpm_min = df["engine_rpm_min"].to_numpy(dtype=float).reshape(o.shape)
    f_star = np.asarray(threshold_force(cases["shift_from"], cases["shift_to"],
                                        engine_rpm=np.broadcast_to(cases["engine_rpm"], o.size),
                                        delta_rpm=np.broadcast_to(cases["delta_rpm"], o.size), params=ps),
                        dtype=float).reshape(o.shape)
    force = np.broadcast_to(np.asarray(cases["fork_force_n"], dtype=float), o.size).reshape(o.shape)
    ds = ds.assign(engine_rpm_min=((other, x), rpm_min, {"units": "rpm"}),
                   threshold_force_n=((other, x), f_star, {"units": "N"}))
    idle = ps.vehicle.engine_idle_speed / RPM
    synced = np.isfinite(ds["t_sync_s"].transpose(other, x).values)
    return ds, {"below_idle": (rpm_min < idle) & synced, "grows": (force < f_star) & (xx > 0)}


def _ordering(ds, other, increasing=True):
    """Whether every curve of ``ds`` lies above the one for the next lower ``other`` (below if not
    ``increasing``), over the deficits > 0 where both synchronize. Returns (holds, violations, compared)."""
    vals = ds[other].values
    t = ds["t_sync_s"]
    bad, n = [], 0
    for lo, hi in zip(vals[:-1], vals[1:]):
        a = t.sel({other: lo}).values[1:]
        b = t.sel({other: hi}).values[1:]
        ok = np.isfinite(a) & np.isfinite(b)
        n += int(ok.sum())
        wrong = int(np.count_nonzero((b <= a if increasing else b >= a) & ok))
        if wrong:
            bad.append((lo, hi, wrong))
    return not bad and n > 0, bad, n


def _status_names(ds, sel):
    codes = np.unique(ds["status"].sel(sel).values)
    return [STATUS_NAMES[int(c)] for c in codes]


def draw_sweep_curves(ds, x, other, title, fmt, unit, log=False, legend_title="", marks=(), below_idle=None,
                      grows=None, styles=None, suffix=None, note=None, legend_outside=False):
    """Synchronization time of the 2-D sweep ``ds`` against ``x``, one curve per value of ``other``.

    The drawing of Figs. 5-5 to 5-10: ``marks`` are the thesis's values
    (:func:`_thesis_marks`), ``below_idle``/``grows``/``styles``/``suffix`` as
    :func:`_curves`, ``note`` a text box in the lower right corner.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8.6 if legend_outside else 6.5, 4.0), constrained_layout=True)
    keys = _curves(ds, x, other, ax, fmt=fmt, unit=unit, log=log, below_idle=below_idle, grows=grows,
                   styles=styles, suffix=suffix)
    _thesis_marks(ax, marks)
    from .plots import LABELS

    ax.set_xlabel(LABELS[x])
    ax.set_ylabel("Synchronization time [ms]" + (" (log scale)" if log else ""))
    ax.set_title(title, fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    handles += keys
    labels += [k.get_label() for k in keys]
    if legend_outside:
        ax.legend(handles, labels, title=legend_title, fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0, handlelength=3.2)
    else:
        ax.legend(handles, labels, title=legend_title, fontsize=8, ncol=2 if ds.sizes[other] > 5 else 1,
                  handlelength=3.2 if styles else 2.0)
    if note:
        ax.text(0.98, 0.03, note, transform=ax.transAxes, ha="right", va="bottom", fontsize=7.5,
                bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="0.7", alpha=0.95))
    return fig


def _grid_item(key, title, what, thesis, ours, why, ds, fig, out):
    """Write a sweep figure and its grid (tidy CSV); the Item beside the thesis."""
    data = _csv(sweep_to_frame(ds), out, key)
    return Item(key, title, what, thesis, ours, why, _save(fig, out, key), data=[data])


#: The grids of Figs. 5-5 to 5-10: deficits [rpm], fork forces [N] (Figs. 5-5 and 5-6), the two shifts.
DELTAS_RPM = np.linspace(0.0, 500.0, 51)
FORCES_N = np.linspace(0.0, 3000.0, 7)
UPSHIFT = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}
DOWNSHIFT = {"shift_from": 2, "shift_to": 1, "engine_rpm": 2000.0}
FIG5_TITLES = {
    "fig5_5": "Fig. 5-5: upshift 1\u21922 from 9000 rpm, varying deficit and fork force",
    "fig5_6": "Fig. 5-6: downshift 2\u21921 from 2000 rpm, varying deficit and fork force",
    "fig5_7": "Fig. 5-7: downshift 2\u21921 at 1500 N, varying engine speed at the start",
    "fig5_8": "Fig. 5-8: upshift 1\u21922 at 1500 N, varying mean cone diameter",
    "fig5_10": "Fig. 5-10: upshift 1\u21922 at 1500 N, varying cone friction coefficient",
}


def _fig5_9_title(d_mm):
    return f"Fig. 5-9: upshift 1\u21922 at 1500 N, {d_mm:.3g} mm, varying number of cones"


def fig5_5_data(params=None) -> dict:
    """Fig. 5-5: the upshift 1->2 from 9000 rpm over deficit x fork force.

    Returns ``sweep`` (Dataset, dims fork_force_n [N] x delta_rpm [rpm]),
    ``t_sync_f0_500rpm_s`` [s] (no force, 500 rpm) and ``case_study`` (the
    ShiftResult of 100 rpm at 2000 N).
    """
    ps = load_params(params)
    ds = sweep(UPSHIFT, {"fork_force_n": FORCES_N, "delta_rpm": DELTAS_RPM}, params=ps)
    return {"sweep": ds, "t_sync_f0_500rpm_s": ds["t_sync_s"].sel(fork_force_n=0.0, delta_rpm=500.0).item(),
            "case_study": simulate_shift(1, 2, engine_rpm=9000, delta_rpm=100, fork_force_n=2000, params=ps,
                                         traces=False)}


def draw_fig5_5(data):
    return draw_sweep_curves(
        data["sweep"], "delta_rpm", "fork_force_n", FIG5_TITLES["fig5_5"], "{:g}", " N", legend_title="fork force",
        marks=[(500.0, 34.0, "~34 ms (1500 N)", dict(xytext=(0.97, 0.08), textcoords="axes fraction", ha="right",
                                                     arrowprops=_MARK_ARROW)),
               (100.0, 10.0, "< 10 ms (2000 N)", "bound",
                dict(xytext=(0.24, 0.5), textcoords="axes fraction", arrowprops=_MARK_ARROW))])


def _fig5_5(ps, out, summary):
    d = fig5_5_data(ps)
    return _grid_item(
        "fig5_5", FIG5_TITLES["fig5_5"],
        "Synchronization time against the engine speed still to synchronize, one curve per fork force.",
        "The time goes down with increasing force; \u201ceven if the fork force is zero \u2026 the "
        "synchronization is completed naturally\u201d (engine drag). Case study: 100 rpm at 2000 N is "
        "\u201cunder 10 ms\u201d.",
        f"With F = 0 a 500 rpm deficit: {_ms(d['t_sync_f0_500rpm_s'])}; 100 rpm at 2000 N: "
        f"{_outcome(d['case_study'])}.",
        "Red marks: the values the thesis states (34 ms at 500 rpm and 1500 N, "
        "Fig. 5-4; under 10 ms at 100 rpm and 2000 N, 6.4).", d["sweep"], draw_fig5_5(d), out)


def fig5_6_data(params=None) -> dict:
    """Fig. 5-6: the downshift 2->1 from 2000 rpm over deficit x fork force, with what explains it.

    Returns ``sweep`` (Dataset, dims fork_force_n [N] x delta_rpm [rpm], with
    engine_rpm_min [rpm] and threshold_force_n [N]); masks ``below_idle`` and
    ``grows`` (n_forces, n_deficits); ``never`` and ``partly`` (forces [N] that
    synchronize at no deficit > 0 / at some only); ``never_reasons`` ("status:
    reason" -> forces); ``t_sync_max_s`` (force -> slowest synchronizing time
    [s]); ``case_study`` (100 rpm at 2000 N); ``below_threshold`` (100 rpm at
    1000 N) and its ``below_threshold_force_star_n`` [N]; ``idle_rpm`` [rpm].
    """
    ps = load_params(params)
    deltas, forces = DELTAS_RPM, FORCES_N
    ds = sweep(DOWNSHIFT, {"fork_force_n": forces, "delta_rpm": deltas}, params=ps)
    never = [f for f in forces if np.all(np.isnan(ds["t_sync_s"].sel(fork_force_n=f).values[1:]))]
    partly = [f for f in forces if f not in never
              and np.any(np.isnan(ds["t_sync_s"].sel(fork_force_n=f).values[1:]))]
    by_reason = {}
    for f in never:
        # why: the sweep's status at every deficit, and simulate_shift's reason at the largest one
        r = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=float(deltas[-1]), fork_force_n=float(f),
                           params=ps, traces=False)
        status = "/".join(_status_names(ds, {"fork_force_n": f, "delta_rpm": deltas[1:]}))
        by_reason.setdefault(f"{status}: {r.reason}", []).append(f)
    t_max = {f: np.nanmax(ds["t_sync_s"].sel(fork_force_n=f).values) for f in forces if f not in never}
    ds, ex = _downshift_extras(ds, DOWNSHIFT, "delta_rpm", "fork_force_n", ps)
    return {"sweep": ds, "below_idle": ex["below_idle"], "grows": ex["grows"], "never": never, "partly": partly,
            "never_reasons": by_reason, "t_sync_max_s": t_max,
            "case_study": simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=2000, params=ps,
                                         traces=False),
            "below_threshold": simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=1000, params=ps,
                                              traces=False),
            "below_threshold_force_star_n": float(threshold_force(2, 1, engine_rpm=2000.0, delta_rpm=100.0,
                                                                  params=ps)),
            "idle_rpm": ps.vehicle.engine_idle_speed / RPM}


def draw_fig5_6(data):
    ds, idle_rpm = data["sweep"], data["idle_rpm"]
    f_star = ds["threshold_force_n"].values[0]          # F* does not depend on the force: one row
    hi_f = float(np.max(f_star))
    deltas = ds["delta_rpm"].values
    note6 = (f"threshold F* (torque balance at t = 0): {hi_f:.0f} N at \u0394 \u2192 0,\n"
             f"{f_star[-1]:.0f} N at \u0394 = {deltas[-1]:g} rpm; below it the gap first grows\n"
             f"idle speed {idle_rpm:.0f} rpm (assumed)")
    return draw_sweep_curves(
        ds, "delta_rpm", "fork_force_n", FIG5_TITLES["fig5_6"], "{:g}", " N", log=True, legend_title="fork force",
        marks=[(100.0, 50.0, "< 50 ms (2000 N)", "bound",
                dict(xytext=(0.04, 0.62), textcoords="axes fraction", va="bottom", arrowprops=_MARK_ARROW))],
        below_idle=data["below_idle"], grows=data["grows"], note=note6, legend_outside=True)


def _fig5_6(ps, out, summary):
    d = fig5_6_data(ps)
    ds, never, partly, idle_rpm = d["sweep"], d["never"], d["partly"], d["idle_rpm"]
    forces, deltas = ds["fork_force_n"].values, ds["delta_rpm"].values
    parts = []
    if never:
        parts.append("; ".join(f"forces {', '.join(f'{f:g}' for f in fs)} N never synchronize ({why})"
                               for why, fs in d["never_reasons"].items()))
    else:
        parts.append("every force synchronizes at some deficit")
    if partly:
        parts.append(f"forces {', '.join(f'{f:g}' for f in partly)} N synchronize at some deficits only")
    t_max = d["t_sync_max_s"]
    if t_max:
        slow = max(t_max, key=t_max.get)
        parts.append(f"the slowest synchronizing curve, {slow:g} N, takes up to {t_max[slow]:.3g} s")
    parts.append(f"100 rpm at 2000 N: {_outcome(d['case_study'])}")
    f_star = ds["threshold_force_n"].values[0]
    lo_f, hi_f = float(np.min(f_star)), float(np.max(f_star))
    parts.append(f"the threshold force below which the speed gap first grows is F* = {lo_f:.0f}-{hi_f:.0f} N "
                 f"({hi_f:.0f} N as the deficit goes to 0, {f_star[-1]:.0f} N at {deltas[-1]:g} rpm)")
    idle_forces = [f for i, f in enumerate(forces) if d["below_idle"][i].any()]
    for f in idle_forces:
        i = list(forces).index(f)
        m = d["below_idle"][i]
        rpm = ds["engine_rpm_min"].values[i][m]
        parts.append(f"{f:g} N synchronizes only after the engine has fallen to {rpm.min():.0f}-{rpm.max():.0f} rpm, "
                     f"below its {idle_rpm:.0f} rpm idle speed: {IDLE_LABEL} (dashed)")
    r_ex = d["below_threshold"]
    summary["threshold_force"] = {
        "equation": THRESHOLD_EQUATION,
        "fig5_6": {"shift_from": 2, "shift_to": 1, "engine_rpm": 2000.0, "delta_rpm": [float(v) for v in deltas],
                   "threshold_force_n": [float(f) for f in f_star]},
    }
    summary["engine_idle_rpm"] = idle_rpm
    summary["downshift_below_threshold"] = {
        "shift_from": 2, "shift_to": 1, "engine_rpm": 2000.0, "delta_rpm": 100.0, "fork_force_n": 1000.0,
        "threshold_force_n": d["below_threshold_force_star_n"],
        "status": r_ex.status, "t_sync_s": _finite_or_none(r_ex.t_sync if r_ex.t_sync is not None else math.nan),
        "engine_rpm_min": r_ex.engine_rpm_min, "engine_below_idle": r_ex.engine_below_idle}
    summary["fig5_6_below_idle_forces_n"] = [float(f) for f in idle_forces]
    ours6 = "; ".join(parts) + "."
    ours6 = ours6[0].upper() + ours6[1:]
    return _grid_item(
        "fig5_6", FIG5_TITLES["fig5_6"],
        "As Fig. 5-5 for the downshift; the engine must be accelerated against its drag.",
        "Much more braking power is needed than in an upshift; below a force threshold the shift does not "
        "synchronize. Case study: 100 rpm at 2000 N is \u201cunder 50 ms\u201d.",
        ours6,
        "Log time axis, so that the slowest curve fits. Red mark: the thesis's bound (6.4). "
        + _THRESHOLD_WHY.format(idle=idle_rpm), ds, draw_fig5_6(d), out)


FIG5_7_FIXED = {"shift_from": 2, "shift_to": 1, "fork_force_n": 1500.0}


def fig5_7_data(params=None) -> dict:
    """Fig. 5-7: the downshift 2->1 at 1500 N over starting engine speed x deficit.

    Returns ``sweep`` (dims engine_rpm [rpm] x delta_rpm [rpm], with
    engine_rpm_min and threshold_force_n), masks ``below_idle`` and ``grows``,
    ``ordering`` ((holds, violations, compared): every curve above the one for
    a lower starting speed) and ``idle_rpm`` [rpm].
    """
    ps = load_params(params)
    ds = sweep(FIG5_7_FIXED, {"engine_rpm": np.arange(1000.0, 4001.0, 500.0), "delta_rpm": DELTAS_RPM}, params=ps)
    ordering = _ordering(ds, "engine_rpm", increasing=True)
    ds, ex = _downshift_extras(ds, FIG5_7_FIXED, "delta_rpm", "engine_rpm", ps)
    return {"sweep": ds, "below_idle": ex["below_idle"], "grows": ex["grows"], "ordering": ordering,
            "idle_rpm": ps.vehicle.engine_idle_speed / RPM}


def draw_fig5_7(data):
    ds, idle_rpm = data["sweep"], data["idle_rpm"]
    suffix7 = {v: f", F* {row.min():.0f}-{row.max():.0f} N"
               for v, row in zip(ds["engine_rpm"].values, ds["threshold_force_n"].values)}
    note7 = ("F = 1500 N; F* = threshold force (torque balance at t = 0),\n"
             "given per curve in the legend; below it the gap first grows\n"
             f"idle speed {idle_rpm:.0f} rpm (assumed)")
    return draw_sweep_curves(
        ds, "delta_rpm", "engine_rpm", FIG5_TITLES["fig5_7"], "{:g}", " rpm", log=True,
        legend_title="engine speed at start", below_idle=data["below_idle"], grows=data["grows"], suffix=suffix7,
        note=note7, legend_outside=True)


def _fig5_7(ps, out, summary):
    d = fig5_7_data(ps)
    ds, idle_rpm, ex = d["sweep"], d["idle_rpm"], d
    holds, bad, n = d["ordering"]
    summary["fig5_7_time_increases_with_engine_speed"] = bool(holds)
    if holds:
        ours7 = (f"Reproduced: every curve lies above the one for a lower starting speed ({n} point pairs "
                 "compared, see data).")
    elif n == 0:
        ours7 = "Not checked: no two adjacent curves synchronize at the same deficit."
    else:
        ours7 = ("Not reproduced: the curve does not lie above the one for the next lower starting speed at "
                 + "; ".join(f"{w} deficits ({hi:g} vs {lo:g} rpm)" for lo, hi, w in bad)
                 + f", of {n} point pairs compared.")
    f_star7 = ds["threshold_force_n"].values
    speeds7 = ds["engine_rpm"].values
    summary["threshold_force"]["fig5_7"] = {
        "shift_from": 2, "shift_to": 1, "fork_force_n": 1500.0, "engine_rpm": [float(v) for v in speeds7],
        "delta_rpm": [float(v) for v in ds["delta_rpm"].values],
        "threshold_force_n": [[float(f) for f in row] for row in f_star7]}
    grows7 = [(v, ds["delta_rpm"].values[ex["grows"][i]]) for i, v in enumerate(speeds7) if ex["grows"][i].any()]
    idle7 = [v for i, v in enumerate(speeds7) if ex["below_idle"][i][1:].any()]
    summary["fig5_7_below_idle_engine_rpm"] = [float(v) for v in idle7]
    ours7 += (f" The threshold force F* rises with the starting speed, from {f_star7.min():.0f} N to "
              f"{f_star7.max():.0f} N")
    if grows7:
        ours7 += "; 1500 N is below it " + "; ".join(
            f"from {v:g} rpm at deficits {g.min():g}-{g.max():g} rpm (circles: the gap first grows)" for v, g in grows7)
    else:
        ours7 += "; 1500 N is above it everywhere (the gap closes from the start)"
    ours7 += ("; " + ", ".join(f"{v:g}" for v in idle7) + f" rpm: {IDLE_LABEL}." if idle7 else
              f"; the engine stays above its {idle_rpm:.0f} rpm idle speed on every curve.")
    return _grid_item(
        "fig5_7", FIG5_TITLES["fig5_7"],
        "Synchronization time against deficit, one curve per engine speed at the start of the shift.",
        "\u201cThe time goes up with increasing starting engine speed due to drag.\u201d",
        ours7,
        "The thesis does not list its starting speeds; 1000-4000 rpm are drawn. "
        + _THRESHOLD_WHY.format(idle=idle_rpm), ds, draw_fig5_7(d), out)


def fig5_8_data(params=None) -> dict:
    """Fig. 5-8: the upshift 1->2 at 1500 N over mean cone diameter (60-100 mm) x deficit.

    Returns ``sweep`` and ``time_reduction_pct`` (60 -> 100 mm, per deficit > 0) [%].
    """
    ps = load_params(params)
    ds = sweep(dict(UPSHIFT, fork_force_n=1500.0), {"cone_diameter_mm": np.arange(60.0, 101.0, 10.0),
                                                     "delta_rpm": DELTAS_RPM}, params=ps)
    t60 = ds["t_sync_s"].sel(cone_diameter_mm=60.0).values[1:]
    t100 = ds["t_sync_s"].sel(cone_diameter_mm=100.0).values[1:]
    return {"sweep": ds, "time_reduction_pct": (1.0 - t100 / t60) * 100.0}


def draw_fig5_8(data):
    return draw_sweep_curves(data["sweep"], "delta_rpm", "cone_diameter_mm", FIG5_TITLES["fig5_8"], "{:g}", " mm",
                             legend_title="cone diameter")


def _fig5_8(ps, out, summary):
    d = fig5_8_data(ps)
    red = d["time_reduction_pct"]
    summary["cone_diameter_60_to_100_time_reduction_pct"] = float(red[-1])
    summary["cone_diameter_60_to_100_time_reduction_range_pct"] = [float(red.min()), float(red.max())]
    return _grid_item(
        "fig5_8", FIG5_TITLES["fig5_8"],
        "Synchronization time against deficit, one curve per mean cone diameter.",
        "\u201cBy increasing the mean cone diameter from 60 mm to 100 mm, the synchronization time is reduced "
        "by 23 % for any starting engine speed difference.\u201d",
        f"60 \u2192 100 mm cuts the time by {red.min():.1f}-{red.max():.1f} % over 10-500 rpm.",
        f"The thesis reads its 23 % off the figure; the model gives {red.min():.1f}-{red.max():.1f} %.", d["sweep"],
        draw_fig5_8(d), out)


def fig5_9_data(params=None) -> dict:
    """Fig. 5-9: the upshift 1->2 at 1500 N over the number of cones (1-4) x deficit.

    Returns ``sweep``, ``cone_diameter_mm`` [mm] and the times at 500 rpm with one and four cones [s].
    """
    ps = load_params(params)
    ds = sweep(dict(UPSHIFT, fork_force_n=1500.0), {"n_cones": np.arange(1.0, 5.0), "delta_rpm": DELTAS_RPM},
               params=ps)
    return {"sweep": ds, "cone_diameter_mm": ps.synchronizer.cone_diameter * 1e3,
            "t_sync_1_cone_500rpm_s": ds["t_sync_s"].sel(n_cones=1.0, delta_rpm=500.0).item(),
            "t_sync_4_cones_500rpm_s": ds["t_sync_s"].sel(n_cones=4.0, delta_rpm=500.0).item()}


def draw_fig5_9(data):
    return draw_sweep_curves(data["sweep"], "delta_rpm", "n_cones", _fig5_9_title(data["cone_diameter_mm"]), "{:g}",
                             " cone(s)", legend_title="cones")


def _fig5_9(ps, out, summary):
    d = fig5_9_data(ps)
    return _grid_item(
        "fig5_9", _fig5_9_title(d["cone_diameter_mm"]),
        "Synchronization time against deficit, one curve per number of friction cones.",
        "\u201cThe number of friction cones greatly affects the performance of the synchronizer.\u201d",
        f"At 500 rpm: {_ms(d['t_sync_1_cone_500rpm_s'])} with one cone, {_ms(d['t_sync_4_cones_500rpm_s'])} "
        "with four.", "", d["sweep"], draw_fig5_9(d), out)


def fig5_10_data(params=None) -> dict:
    """Fig. 5-10: the upshift 1->2 at 1500 N over the cone friction coefficient (0.06-0.14) x deficit.

    Returns ``sweep``, ``ordering`` (every curve below the one for a lower mu),
    ``tan_cone_angle`` [-], ``cone_angle_deg`` [deg] and ``self_locking`` (the
    mu >= tan alpha, Eq. 5).
    """
    ps = load_params(params)
    ds = sweep(dict(UPSHIFT, fork_force_n=1500.0), {"mu_cone": np.round(np.arange(0.06, 0.141, 0.02), 2),
                                                     "delta_rpm": DELTAS_RPM}, params=ps)
    tan_a = math.tan(ps.synchronizer.cone_angle)
    return {"sweep": ds, "ordering": _ordering(ds, "mu_cone", increasing=False), "tan_cone_angle": tan_a,
            "cone_angle_deg": math.degrees(ps.synchronizer.cone_angle),
            "self_locking": [m for m in ds["mu_cone"].values if m >= tan_a]}    # Eq. 5 fails: the cone self-locks


def draw_fig5_10(data):
    tan_a, angle = data["tan_cone_angle"], data["cone_angle_deg"]
    return draw_sweep_curves(data["sweep"], "delta_rpm", "mu_cone", FIG5_TITLES["fig5_10"], "{:.2f}", "",
                             legend_title=f"mu_cone (tan {angle:g}\u00b0 = {tan_a:.4f})",
                             styles={m: SELF_LOCKING_STYLE for m in data["self_locking"]})


def _fig5_10(ps, out, summary):
    d = fig5_10_data(ps)
    holds, bad, n = d["ordering"]
    tan_a, angle, over = d["tan_cone_angle"], d["cone_angle_deg"], d["self_locking"]
    ours10 = ("Reproduced: every curve lies below the one for a lower mu (see data)" if holds else
              "Not reproduced: " + "; ".join(f"mu = {hi:.2f} is not faster than {lo:.2f} at {w} deficits"
                                             for lo, hi, w in bad) if n else
              "Not checked: no two adjacent curves synchronize at the same deficit")
    if over:
        ours10 += (f"; mu = {' and '.join(f'{m:.2f}' for m in over)} exceed{'s' if len(over) == 1 else ''} "
                   f"tan({angle:g} deg) = {tan_a:.4f} and fail the self-locking check (Eq. 5): drawn dash-dotted "
                   f"and labelled self-locking.")
    else:
        ours10 += f"; every mu drawn is below tan({angle:g} deg) = {tan_a:.4f} (Eq. 5 holds)."
    crosses = 0.08 <= tan_a < 0.12
    why10 = (f"The thesis's own range mu = 0.10 \u00b1 0.02 {'crosses' if crosses else 'does not cross'} the "
             f"self-locking limit tan({angle:g} deg) = {tan_a:.4f}.")
    return _grid_item(
        "fig5_10", FIG5_TITLES["fig5_10"],
        "Synchronization time against deficit, one curve per cone friction coefficient.",
        "\u201cThe synchronization time increases with decreasing cone coefficient of friction.\u201d",
        ours10, why10, d["sweep"], draw_fig5_10(d), out)


def _fig5_5_to_10(ps, out, summary):
    return [writer(ps, out, summary) for writer in (_fig5_5, _fig5_6, _fig5_7, _fig5_8, _fig5_9, _fig5_10)]


FIG6_2_TITLE = "Fig. 6-2: ring stress and yield"


#: Rise times [ms] and fork forces [N] of the force-rise item (beyond the thesis).
RISES_MS = np.linspace(0.0, 40.0, 41)
RISE_FORCES_N = np.array([1500.0, 2500.0, 3500.0])


def force_rise_data(params=None) -> dict:
    """Beyond the thesis: the Fig. 5-4 upshift with a fork force that rises linearly in ``force_rise_ms``.

    The thesis applies the fork force as a step. A real actuator needs time to
    build it; ``force_rise_ms`` ramps it from 0 to the fork force, then holds it.
    Returns ``sweep`` (Dataset, dims fork_force_n [N] x force_rise_ms [ms]) and
    ``delay_per_rise`` (the extra t_sync per ms of rise at 1500 N, over rises
    that end before sync) [-]. When sync comes after the ramp ends, a linear
    ramp loses half its impulse, so the delay is close to half the rise time.
    """
    ps = load_params(params)
    base = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0}
    ds = sweep(base, {"fork_force_n": RISE_FORCES_N, "force_rise_ms": RISES_MS}, params=ps)
    t = ds["t_sync_s"].sel(fork_force_n=1500.0).values
    rises = RISES_MS * 1e-3
    ended = np.isfinite(t) & (rises < t)
    slope = float(np.polyfit(rises[ended], t[ended], 1)[0]) if ended.sum() >= 2 else math.nan
    # the fork force's share of the gap's closing rate at t = 0 (g'(0) = A + B F, Eqs. 1-2)
    from ..model import shift_coefficients
    from .threshold import initial_gap_rate_terms

    syn = ps.synchronizer
    c = shift_coefficients(ps, 1, 2, 9000.0 * RPM, 500.0 * RPM, syn.mu_cone, syn.cone_diameter, syn.n_cones)
    a, b = (float(np.ravel(x)[0]) for x in initial_gap_rate_terms(c))
    share = b * 1500.0 / (a + b * 1500.0)
    return {"sweep": ds, "delay_per_rise": slope, "force_share_1500n": share}


def draw_force_rise(data):
    """The figure of :func:`force_rise_data`: t_sync against the rise time, one curve per force."""
    return draw_sweep_curves(data["sweep"], "force_rise_ms", "fork_force_n",
                             "Beyond the thesis: upshift 1\u21922, 9000 rpm, 500 rpm, force rising in t_rise",
                             "{:g}", " N", legend_title="fork force")


def _force_rise(ps, out, summary):
    d = force_rise_data(ps)
    ds = d["sweep"]
    t0 = ds["t_sync_s"].sel(fork_force_n=1500.0, force_rise_ms=0.0).item()
    t20 = ds["t_sync_s"].sel(fork_force_n=1500.0, force_rise_ms=20.0).item()
    summary["force_rise"] = {"t_sync_step_1500n_s": _finite_or_none(t0), "t_sync_20ms_1500n_s": _finite_or_none(t20),
                             "delay_per_rise": _finite_or_none(d["delay_per_rise"]),
                             "force_share_of_closing_rate_1500n": d["force_share_1500n"]}
    return _grid_item(
        "force_rise", "Beyond the thesis: a fork force that rises",
        "Synchronization time of the Fig. 5-4 upshift when the fork force ramps linearly from 0 to its value in "
        "force_rise_ms, then holds (the batched event solver; 0 ms is the thesis's step).",
        "The thesis applies the fork force as a step (Appendix C).",
        f"0 ms (a step): {_ms(t0, '{:.3f} ms')}, as Fig. 5-4; a 20 ms rise at 1500 N: {_ms(t20, '{:.3f} ms')}. "
        f"Each ms of rise delays synchronization by {d['delay_per_rise']:.3f} ms.",
        f"When synchronization comes after the ramp ends, the ramp delivers half the fork impulse of a step over "
        f"its rise time. In an upshift the engine's drag also closes the gap, so the delay is half the rise time "
        f"times the fork force's share of the closing rate: that share is {d['force_share_1500n']:.1%} at 1500 N "
        f"(torque balance at t = 0), giving {0.5 * d['force_share_1500n']:.3f} ms per ms against the "
        f"{d['delay_per_rise']:.3f} simulated (the drag torques change as the speeds fall).",
        ds, draw_force_rise(d), out)


def fig6_2_data(params=None) -> dict:
    """Fig. 6-2: the maximum blocker-ring stress (FEA, linear) against fork force, and the force at yield.

    Needs synchronizer.ring_stress_per_force and ring_yield_strength. Returns
    fork_force_n [N] and max_stress_mpa [MPa] (0-20 kN), stress_at_1500_n_mpa
    [MPa], yield_force_n [N], yield_strength_mpa [MPa] and
    sync_torque_per_force_nm_per_n [N m/N].
    """
    ps = load_params(params)
    _require(ps, "fig6_2", "ring_stress_per_force", "ring_yield_strength")
    syn = ps.synchronizer
    forces = np.linspace(0.0, 20000.0, 201)
    return {"fork_force_n": forces, "max_stress_mpa": physics.ring_stress(forces, syn.ring_stress_per_force) / 1e6,
            "stress_at_1500_n_mpa": float(physics.ring_stress(1500.0, syn.ring_stress_per_force)) / 1e6,
            "yield_force_n": float(physics.ring_yield_force(syn.ring_yield_strength, syn.ring_stress_per_force)),
            "yield_strength_mpa": syn.ring_yield_strength / 1e6,
            "sync_torque_per_force_nm_per_n": float(sync_torque_per_force(ps))}


def draw_fig6_2(data):
    plt = _plt()
    f_yield = data["yield_force_n"]
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    ax.plot(data["fork_force_n"] / 1e3, data["max_stress_mpa"], label="FEA max. von Mises stress (linear)")
    ax.axhline(data["yield_strength_mpa"], color="tab:red", ls="--",
               label=f"yield strength {data['yield_strength_mpa']:g} MPa")
    # labels sit where no line runs: below-right of the rising stress line, left of the yield force
    _thesis_marks(ax, [(1.5, 33.69, "33.69 MPa at 1.5 kN", dict(xytext=(10, -4), va="top")),
                       (17.8, 400.0, "yield ~17.8 kN", dict(xytext=(-10, 8), ha="right", va="bottom"))])
    ax.axvline(f_yield / 1e3, color="0.5", lw=0.8)
    ax.annotate(f"yields at {f_yield / 1e3:.2f} kN", (f_yield / 1e3, 120), xytext=(-6, 0),
                textcoords="offset points", ha="right")
    ax.set_ylim(-40.0, 480.0)
    ax.set_xlabel("Fork force [kN]")
    ax.set_ylabel("Maximum ring stress [MPa]")
    ax.set_title("Fig. 6-2: maximum ring stress against fork force")
    # in the empty corner below the stress line, left of the yield force
    ax.legend(loc="lower right", fontsize=8, bbox_to_anchor=(0.84, 0.01))
    return fig


def _fig6_2(ps, out, summary):
    title = FIG6_2_TITLE
    missing = _missing(ps, "ring_stress_per_force", "ring_yield_strength")
    if missing:
        _skip(summary, "fig6_2", title, missing, "the whole item")
        return []
    import pandas as pd

    d = fig6_2_data(ps)
    fig = draw_fig6_2(d)
    per_n, f_yield, s15 = d["sync_torque_per_force_nm_per_n"], d["yield_force_n"], d["stress_at_1500_n_mpa"]
    data = _csv(pd.DataFrame({"fork_force_n": d["fork_force_n"], "max_stress_mpa": d["max_stress_mpa"]}), out,
                "fig6_2")
    summary["ring_yield"] = {"fork_force_n": f_yield, "sync_torque_nm": f_yield * per_n}
    return Item("fig6_2", title, "Maximum blocker-ring stress (FEA) against fork force.",
                "33.69 MPa at 1500 N; \u201cthe material would not yield unless the force is around 17,800 N\u201d, "
                "giving 1968.5 N m.",
                f"{s15:.2f} MPa at 1500 N; yield at {f_yield:.0f} N, a synchronization torque of "
                f"{f_yield * per_n:.1f} N m",
                f"The thesis multiplies the rounded 17.8 kN: 17800 N x {per_n:.5f} N m/N = {17800 * per_n:.1f} N m.",
                _save(fig, out, "fig6_2"), data=[data])


FIG6_3_TITLE = "Fig. 6-3: critical torques"


def fig6_3_data(params=None) -> dict:
    """Fig. 6-3: synchronization time against synchronization torque (upshift 1->2, 9000 rpm, 500 rpm deficit).

    Returns ``batch`` (the solve_batch frame over 250 N-20 kN), sync_torque_nm
    [N m] per row, sync_torque_per_force_nm_per_n [N m/N]; and, when the set
    has the data, tire_slip_sync_torque_nm / tire_slip_fork_force_n /
    tire_slip_wheel_torque_nm (else None) and ring_yield_force_n (else None).
    """
    ps = load_params(params)
    syn, veh = ps.synchronizer, ps.vehicle
    per_n = float(sync_torque_per_force(ps))
    forces = np.linspace(250.0, 20000.0, 80)
    df = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                      "fork_force_n": forces}, params=ps)
    d = {"batch": df, "sync_torque_nm": forces * per_n, "sync_torque_per_force_nm_per_n": per_n,
         "tire_slip_sync_torque_nm": None, "tire_slip_fork_force_n": None, "tire_slip_wheel_torque_nm": None,
         "final_drive_ratio": veh.final_drive_ratio, "ring_yield_force_n": None}
    if not _missing(ps, "tire_slip_wheel_torque"):
        hub_slip = float(physics.tire_slip_hub_torque(veh.tire_slip_wheel_torque, veh.final_drive_ratio))
        d.update(tire_slip_sync_torque_nm=hub_slip, tire_slip_fork_force_n=hub_slip / per_n,
                 tire_slip_wheel_torque_nm=veh.tire_slip_wheel_torque)
    if not _missing(ps, "ring_stress_per_force", "ring_yield_strength"):
        d["ring_yield_force_n"] = float(physics.ring_yield_force(syn.ring_yield_strength, syn.ring_stress_per_force))
    return d


def draw_fig6_3(data):
    plt = _plt()
    df, torque, per_n = data["batch"], data["sync_torque_nm"], data["sync_torque_per_force_nm_per_n"]
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    ax.plot(torque, df["t_sync_s"] * 1e3, label="upshift 1\u21922, 9000 rpm, 500 rpm deficit")
    if data["tire_slip_sync_torque_nm"] is not None:
        hub_slip, f_slip = data["tire_slip_sync_torque_nm"], data["tire_slip_fork_force_n"]
        ax.axvline(hub_slip, color="tab:orange", ls="--", label=f"tire slip: {hub_slip:.1f} N m ({f_slip:.0f} N)")
    if data["ring_yield_force_n"] is not None:
        f_yield = data["ring_yield_force_n"]
        ax.axvline(f_yield * per_n, color="tab:red", ls="--",
                   label=f"ring yield: {f_yield * per_n:.1f} N m ({f_yield / 1e3:.1f} kN)")
    t_at = np.interp([816.37, 1968.5], torque, df["t_sync_s"] * 1e3)
    _thesis_marks(ax, [(816.37, t_at[0], "816.37 N m"), (1968.5, t_at[1], "1968.5 N m")])
    ax.set_xlabel("Synchronization torque [N m]")
    ax.set_ylabel("Synchronization time [ms]")
    ax.set_title("Fig. 6-3: critical torques for wheel slip and ring yield")
    ax.legend(fontsize=8)
    return fig


def _fig6_3(ps, out, summary):
    title = FIG6_3_TITLE
    no_slip = _missing(ps, "tire_slip_wheel_torque")
    no_ring = _missing(ps, "ring_stress_per_force", "ring_yield_strength")
    if no_slip and no_ring:
        _skip(summary, "fig6_3", title, no_slip + no_ring, "the whole item")
        return []
    if no_slip:
        _skip(summary, "fig6_3", title, no_slip, "the tire-slip torque")
    if no_ring:
        _skip(summary, "fig6_3", title, no_ring, "the ring-yield torque")
    d = fig6_3_data(ps)
    fig = draw_fig6_3(d)
    per_n = d["sync_torque_per_force_nm_per_n"]
    ours, why = [], ""
    if not no_slip:
        hub_slip, f_slip = d["tire_slip_sync_torque_nm"], d["tire_slip_fork_force_n"]
        summary["tire_slip"] = {"sync_torque_nm": hub_slip, "fork_force_n": f_slip,
                                "wheel_torque_nm": d["tire_slip_wheel_torque_nm"]}
        ours.append(f"tire slip at {hub_slip:.1f} N m = {f_slip:.1f} N")
        why = (f"{hub_slip:.1f} N m is {d['tire_slip_wheel_torque_nm']:g} N m at the wheels through the final drive "
               f"r_FD = {d['final_drive_ratio']:g}.")
    if not no_ring:
        ours.append(f"ring yield at {d['ring_yield_force_n'] * per_n:.1f} N m")
    data = _csv(d["batch"].assign(sync_torque_nm=d["sync_torque_nm"]), out, "fig6_3")
    if no_slip or no_ring:
        ours.append("not drawn: the " + " and the ".join(
            w for w, m in (("tire-slip torque", no_slip), ("ring-yield torque", no_ring)) if m)
            + " (the parameter set has no " + ", ".join(no_slip + no_ring) + ")")
    return Item("fig6_3", title, "Synchronization time against synchronization torque, with "
                "the torque that makes the tires slip and the torque at ring yield.",
                "\u201cA fork force of 7382.0 N would create a torque of 816.37 N m making the tires slip. And a "
                "force of 17.8 kN would create a torque of 1968.5 N m.\u201d",
                "; ".join(ours), why, _save(fig, out, "fig6_3"), data=[data])


def fig6_6_data(params=None) -> dict:
    """Fig. 6-6: the minimum fork force for full engagement (Eq. 7) against target engine speed, every gear.

    Returns ``forces`` (column -> values: target_engine_rpm [rpm] 1000-9000,
    min_force_gear<g>_n [N]), gear ``ratios``, and the case-study shifts:
    upshift_target_rpm / upshift_1_2_n (1->2 from 9000 rpm) and
    downshift_target_rpm / downshift_2_1_n (2->1 from 2000 rpm).
    """
    ps = load_params(params)
    speeds = np.linspace(1000.0, 9000.0, 81)
    cols = {"target_engine_rpm": speeds}
    for g in range(1, ps.gearbox.n_gears + 1):
        cols[f"min_force_gear{g}_n"] = minimum_engagement_force_at(ps, g, speeds * RPM)
    r1, r2 = ps.gearbox.ratio(1), ps.gearbox.ratio(2)
    up_target = 9000.0 * r2 / r1
    down_target = 2000.0 * r1 / r2
    return {"forces": cols, "ratios": [ps.gearbox.ratio(g) for g in range(1, ps.gearbox.n_gears + 1)],
            "upshift_target_rpm": up_target,
            "upshift_1_2_n": float(minimum_engagement_force_at(ps, 2, up_target * RPM)),
            "downshift_target_rpm": down_target,
            "downshift_2_1_n": float(minimum_engagement_force_at(ps, 1, down_target * RPM))}


def draw_fig6_6(data):
    plt = _plt()
    cols, ratios = data["forces"], data["ratios"]
    speeds = cols["target_engine_rpm"]
    fig, ax = plt.subplots(figsize=(6.5, 4.0), constrained_layout=True)
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, len(ratios)))
    for g, ratio in enumerate(ratios, 1):
        ax.plot(speeds, cols[f"min_force_gear{g}_n"] / 1e3, color=colors[g - 1], label=f"into gear {g} (r = {ratio:g})")
    up_target, down_target = data["upshift_target_rpm"], data["downshift_target_rpm"]
    f_up, f_down = data["upshift_1_2_n"], data["downshift_2_1_n"]
    ax.plot([up_target, down_target], [f_up / 1e3, f_down / 1e3], "ko", ms=4)
    _thesis_marks(ax, [(6391.0, 3.3, ""), (2800.0, 2.8, "")])
    # the lines fill a band from lower left to upper right: labels go in the empty corners, with arrows
    lo_all = min(float(np.min(v)) for k, v in cols.items() if k != "target_engine_rpm") / 1e3
    hi_all = max(float(np.max(v)) for k, v in cols.items() if k != "target_engine_rpm") / 1e3
    arrow = dict(arrowstyle="-", color="0.3", lw=0.7, shrinkA=2, shrinkB=4)
    ax.annotate(f"1\u21922 from 9000 rpm: {f_up:.0f} N\n(thesis: about 3.3 kN)", (up_target, f_up / 1e3),
                xytext=(0.97, 0.06), textcoords="axes fraction", ha="right", va="bottom", fontsize=8,
                arrowprops=arrow)
    ax.annotate(f"2\u21921 from 2000 rpm: {f_down:.0f} N\n(thesis: about 2800 N)", (down_target, f_down / 1e3),
                xytext=(0.03, 0.62), textcoords="axes fraction", ha="left", va="bottom", fontsize=8,
                arrowprops=arrow)
    ax.set_ylim(lo_all - 0.65, hi_all + 1.45)
    ax.set_xlabel("Target engine speed [rpm]")
    ax.set_ylabel("Minimum fork force for full engagement [kN]")
    ax.set_title("Fig. 6-6: minimum force for full engagement (Eq. 7)")
    ax.legend(fontsize=7.5, ncol=2, loc="upper left")
    return fig


def _fig6_6(ps, out, summary):
    import pandas as pd

    d = fig6_6_data(ps)
    fig = draw_fig6_6(d)
    up_target, down_target = d["upshift_target_rpm"], d["downshift_target_rpm"]
    f_up, f_down = d["upshift_1_2_n"], d["downshift_2_1_n"]
    data = _csv(pd.DataFrame(d["forces"]), out, "fig6_6")
    summary["minimum_engagement_force"] = {"upshift_1_2_n": f_up, "upshift_target_rpm": up_target,
                                           "downshift_2_1_n": f_down, "downshift_target_rpm": down_target}
    return Item("fig6_6", "Fig. 6-6: minimum force for full engagement",
                "The fork force at which the index torque (Eq. 6) equals the engine drag on the target gear "
                "(Eq. 7), against the target engine speed, for every gear.",
                "Upshift into 2nd at 6391 rpm: \u201cabout 3.3 kN\u201d; downshift into 1st at "
                "\u201c\u2248 2800 rpm\u201d: \u201cabout 2800 N\u201d.",
                f"{f_up:.0f} N at {up_target:.0f} rpm; {f_down:.0f} N at {down_target:.0f} rpm",
                f"The thesis reads both off its figure and puts the downshift target at \u2248 2800 rpm "
                f"(2000 rpm x 3.077 / 2.185 = 2816 rpm with its ratios; {down_target:.0f} rpm with this set's).",
                _save(fig, out, "fig6_6"), data=[data])


def table3_data(params=None) -> dict:
    """Table 3: the car's reflected inertia J_h [kg m^2] (Eq. 10) and drag coefficients (Eq. 14) of the set."""
    ps = load_params(params)
    veh = ps.vehicle
    jh = float(physics.reflected_car_inertia(veh.mass, veh.wheel_radius, veh.final_drive_ratio))
    k2, k1, k0 = physics.reflected_car_drag_coefficients(
        veh.mass, veh.wheel_radius, veh.final_drive_ratio, veh.rolling_resistance_constant,
        veh.rolling_resistance_slope, veh.drag_area, veh.air_density, veh.gravity)
    return {"car_reflected_inertia_kg_m2": jh, "car_drag_quadratic": k2, "car_drag_linear": k1,
            "car_drag_constant_nm": k0}


def _table3(ps, out, summary):
    veh = ps.vehicle
    d = table3_data(ps)
    jh, k2, k1, k0 = (d[k] for k in ("car_reflected_inertia_kg_m2", "car_drag_quadratic", "car_drag_linear",
                                     "car_drag_constant_nm"))
    reflect = veh.engine_drag_reflection
    drag_form = (f"{veh.engine_viscous_drag:g} r w_g + {veh.engine_coulomb_drag:g} r" if reflect == "thesis" else
                 f"{veh.engine_viscous_drag:g} r^2 w_g + {veh.engine_coulomb_drag:g} r")
    printed = [(jh, 7.2028), (k2, 0.000137), (k1, 0.01045), (k0, 9.5982)]
    worst = max(abs(v / p - 1.0) for v, p in printed) * 100.0
    rows = [
        ("J_h [kg m^2]", "Eq. 10", "7.2028", f"{jh:.4f}", f"{(jh / 7.2028 - 1) * 100:+.3f} %"),
        ("tau_D,h quadratic [kg m^2]", "Eq. 14", "0.000137", f"{k2:.6f}", f"{(k2 / 0.000137 - 1) * 100:+.3f} %"),
        ("tau_D,h linear [kg m^2/s]", "Eq. 14", "0.01045", f"{k1:.5f}", f"{(k1 / 0.01045 - 1) * 100:+.3f} %"),
        ("tau_D,h constant [N m]", "Eq. 14", "9.5982", f"{k0:.4f}", f"{(k0 / 9.5982 - 1) * 100:+.3f} %"),
        ("J_g [kg m^2]", "Eq. 15", "0.1052 r^2", f"{veh.engine_inertia:g} r^2", ""),
        ("tau_D,g [N m]", "Table 3", "0.1526 r w_g + 35.0141 r",
         f"{drag_form} ({reflect} reflection)", ""),
    ]
    import pandas as pd

    data = _csv(pd.DataFrame(rows, columns=["term", "equation", "thesis", "synchrosim", "difference"]), out, "table3")
    summary["table3"] = {"car_reflected_inertia_kg_m2": jh, "car_drag_quadratic": k2, "car_drag_linear": k1,
                         "car_drag_constant_nm": k0, "largest_difference_pct": worst}
    return Item("table3", "Table 3: vehicle parameters, derived from the physical quantities",
                f"Eqs. 10 and 14 from m = {veh.mass:g} kg, R_w = {veh.wheel_radius:g} m, r_FD = "
                f"{veh.final_drive_ratio:g}, C_rr = {veh.rolling_resistance_constant * 1e3:g} + "
                f"{veh.rolling_resistance_slope * 1e3:g} v kg/Mg, C_x A = {veh.drag_area:g} m^2, "
                f"rho = {veh.air_density:g} kg/m^3.",
                "Table 3 as printed.",
                (f"Within {worst:.3f} % of every printed value (the printed values are rounded)." if worst < 0.1
                 else f"The largest difference from a printed value is {worst:.2f} %."),
                "The thesis does not print m, R_w, r_FD or C_x A: they are back-calculated (SEED_NOTES).",
                table_html=_table(["term", "equation", "thesis", "synchrosim", "difference"], rows), data=[data])


TABLE4_THESIS = [0.47, 0.51, 0.56, 0.61, 0.65, 0.70, 0.75, 0.79, 0.84, 0.89, 0.93]


def table4_data(params=None) -> dict:
    """Table 4: the specific energy dissipation rate E_dis / (A t_sync) (Eq. 20) at 1.0-2.0 kN.

    The upshift 1->2 from 9000 rpm with a 500 rpm deficit; needs a friction
    area. Returns fork_force_kn [kN], thesis_w_mm2 (as printed),
    specific_power_w_mm2 and cone_specific_power_w_mm2 [W/mm^2], and
    friction_area_mm2 [mm^2].
    """
    ps = load_params(params)
    _require(ps, "table4", "friction_area")
    forces = np.round(np.arange(1.0, 2.01, 0.1), 1)
    df = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                      "fork_force_n": forces * 1e3}, params=ps)
    return {"fork_force_kn": forces, "thesis_w_mm2": TABLE4_THESIS,
            "specific_power_w_mm2": df["specific_power_w_mm2"].to_numpy(),
            "cone_specific_power_w_mm2": df["cone_specific_power_w_mm2"].to_numpy(),
            "friction_area_mm2": ps.synchronizer.area() * 1e6}


def _table4(ps, out, summary):
    title = "Table 4: specific energy dissipation rate against fork force"
    missing = _missing(ps, "friction_area")
    if missing:
        _skip(summary, "table4", title, missing, "the whole item")
        return []
    d = table4_data(ps)
    forces, sp, cone = d["fork_force_kn"], d["specific_power_w_mm2"], d["cone_specific_power_w_mm2"]
    rows = [(f"{f:.1f}", f"{t:.2f}", f"{s:.4f}", f"{s - t:+.4f}", f"{c:.4f}")
            for f, t, s, c in zip(forces, TABLE4_THESIS, sp, cone)]
    import pandas as pd

    data = _csv(pd.DataFrame({"fork_force_kn": forces, "thesis_w_mm2": TABLE4_THESIS, "specific_power_w_mm2": sp,
                              "cone_specific_power_w_mm2": cone}), out, "table4")
    summary["table4"] = [{"fork_force_kn": float(f), "specific_power_w_mm2": float(s),
                          "cone_specific_power_w_mm2": float(c)} for f, s, c in zip(forces, sp, cone)]
    worst = float(np.max(np.abs(sp - TABLE4_THESIS)))
    area = d["friction_area_mm2"]
    fits = worst <= 0.01
    return Item("table4", title,
                "E_dis / (A t_sync) (Eq. 20) for the upshift 1\u21922 from 9000 rpm with a 500 rpm deficit.",
                "0.47 \u2026 0.93 W/mm^2 for 1.0 \u2026 2.0 kN.",
                f"largest difference {worst:.4f} W/mm^2 with A = {area:.0f} mm^2; the cone friction alone "
                f"(without the fork loss) is {cone[0]:.3f}-{cone[-1]:.3f} W/mm^2.",
                f"The thesis gives neither the friction area nor the deficit: {area:.0f} mm^2 with the 500 rpm shift "
                f"of Fig. 5-4 {'reproduces the table to its two decimals' if fits else 'does not reproduce the table'}"
                " (SEED_NOTES 6: 7250 mm^2 does). Eq. (20) counts the fork loss as dissipated "
                "(SEED_NOTES 5), so the cone column is the heat of the friction surfaces.",
                table_html=_table(["force [kN]", "thesis [W/mm^2]", "synchrosim [W/mm^2]", "difference",
                                   "cone only [W/mm^2]"], rows), data=[data])


CASE_STUDY_TITLE = "Case study 6.4: both shifts worked with our numbers"


#: The forces to which the thesis extends Table 4 for the case study (6.4: "about 3.3 kN", "about 2800 N"). [N]
CASE_STUDY_EXTENSION_FORCE = {"upshift": 3300.0, "downshift": 2800.0}


def _table4_line():
    """Least-squares line through the printed Table 4: (intercept [W/mm^2], slope [W/mm^2 per kN])."""
    forces = np.round(np.arange(1.0, 2.01, 0.1), 1)
    slope, intercept = np.polyfit(forces, TABLE4_THESIS, 1)
    return float(intercept), float(slope)


#: The case-study shifts of 6.4: (from gear, to gear, engine speed at the start [rpm]), 100 rpm deficit.
CASE_STUDY_SHIFTS = {"upshift": (1, 2, 9000.0), "downshift": (2, 1, 2000.0)}


def case_study_data(params=None) -> dict:
    """Case study 6.4: the upshift 1->2 from 9000 rpm and the downshift 2->1 from 2000 rpm, 100 rpm deficit.

    Returns, per case ("upshift", "downshift"): ``result`` (the shift at
    2000 N), ``target_engine_rpm`` [rpm], ``min_engagement_force_n`` (Eq. 7)
    [N], ``at_min_force`` (the shift at that force), and
    ``table4_shift_w_mm2`` / ``table4_shift_cone_w_mm2`` (Table 4's shift
    simulated at :data:`CASE_STUDY_EXTENSION_FORCE`) [W/mm^2] (NaN without a
    friction area); and ``table4_line`` (intercept [W/mm^2], slope [W/mm^2
    per kN]) of the printed Table 4.
    """
    ps = load_params(params)
    ext = CASE_STUDY_EXTENSION_FORCE
    # Table 4's own shift (upshift 1->2 from 9000 rpm, 500 rpm deficit) simulated at the extension forces
    t4 = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                      "fork_force_n": np.array([ext["upshift"], ext["downshift"]])}, params=ps)
    t4_sp = dict(zip(("upshift", "downshift"), t4["specific_power_w_mm2"].to_numpy(dtype=float)))
    t4_cone = dict(zip(("upshift", "downshift"), t4["cone_specific_power_w_mm2"].to_numpy(dtype=float)))
    out = {"table4_line": _table4_line()}
    for name, (a, b, rpm) in CASE_STUDY_SHIFTS.items():
        r = simulate_shift(a, b, engine_rpm=rpm, delta_rpm=100.0, fork_force_n=2000.0, params=ps, traces=False)
        target = rpm * ps.gearbox.ratio(b) / ps.gearbox.ratio(a)
        f_min = float(minimum_engagement_force_at(ps, b, target * RPM))
        out[name] = {"result": r, "target_engine_rpm": target, "min_engagement_force_n": f_min,
                     "at_min_force": simulate_shift(a, b, engine_rpm=rpm, delta_rpm=100.0, fork_force_n=f_min,
                                                    params=ps, traces=False),
                     "table4_shift_w_mm2": t4_sp[name], "table4_shift_cone_w_mm2": t4_cone[name],
                     "hub_speed_rad_s": rpm * RPM / ps.gearbox.ratio(a)}
    return out


def _case_study(ps, out, summary):
    cases = CASE_STUDY_SHIFTS
    thesis = {"upshift": ("under 10 ms", "about 3.3 kN", "about 1.5 W/mm^2 (extrapolated from Table 4)"),
              "downshift": ("under 50 ms", "about 2800 N", "about 1.3 W/mm^2 (extrapolated from Table 4)")}
    thesis_target = {"upshift": "6391 rpm", "downshift": "\u2248 2800 rpm"}
    thesis_sp = {"upshift": 1.5, "downshift": 1.3}
    no_area = _missing(ps, "friction_area")
    if no_area:
        _skip(summary, "case_study", CASE_STUDY_TITLE, no_area, "the specific powers")
    d = case_study_data(ps)
    intercept, slope = d["table4_line"]
    ext = CASE_STUDY_EXTENSION_FORCE
    t4_sp = {name: d[name]["table4_shift_w_mm2"] for name in cases}
    t4_cone = {name: d[name]["table4_shift_cone_w_mm2"] for name in cases}
    rows, compare, why_parts = [], [], {}
    summary["case_study"] = {}
    for name, (a, b, rpm) in cases.items():
        c = d[name]
        r, target, f_min, r_min = c["result"], c["target_engine_rpm"], c["min_engagement_force_n"], c["at_min_force"]
        sp_min = r_min.energies.specific_power
        cone_min = r_min.energies.cone_specific_power
        lin = intercept + slope * ext[name] / 1e3
        summary["case_study"][name] = {
            "t_sync_s": _finite_or_none(r.t_sync), "specific_power_w_mm2": _finite_or_none(r.energies.specific_power),
            "target_engine_rpm": target, "min_engagement_force_n": f_min,
            "t_sync_at_min_force_s": _finite_or_none(r_min.t_sync),
            "specific_power_at_min_force_w_mm2": _finite_or_none(sp_min),
            "cone_specific_power_at_min_force_w_mm2": _finite_or_none(cone_min),
            # the thesis's reading: Table 4 (a 500 rpm upshift) extended linearly in force (SEED_NOTES 9)
            "thesis_specific_power_w_mm2": thesis_sp[name],
            "table4_extension_force_n": ext[name],
            "table4_linear_extension_w_mm2": lin,
            "table4_shift_at_extension_force_w_mm2": _finite_or_none(t4_sp[name]),
            "table4_shift_cone_at_extension_force_w_mm2": _finite_or_none(t4_cone[name]),
            "hub_speed_rad_s": c["hub_speed_rad_s"]}
        if math.isfinite(sp_min):
            rel = "lower" if sp_min < thesis_sp[name] else "higher"
            compare.append(f"the {name}'s {sp_min:.3f} W/mm^2 is {rel} than the thesis's ~{thesis_sp[name]:g}")
            why_parts[name] = (sp_min, cone_min, lin, t4_sp[name], t4_cone[name], c["hub_speed_rad_s"])
        if r_min.status == "synced":
            compare.append(f"at {f_min / 1e3:.2f} kN the {name} closes 100 rpm in {r_min.t_sync * 1e3:.1f} ms")
        else:
            compare.append(f"at {f_min / 1e3:.2f} kN the {name} does not synchronize ({r_min.reason})")
        t_th, f_th, sp_th = thesis[name]
        rows.append((f"{name} {a}\u2192{b} from {rpm:.0f} rpm, 100 rpm deficit", "t_sync at 2000 N", t_th,
                     _outcome(r)))
        rows.append(("", "target engine speed", thesis_target[name], f"{target:.0f} rpm"))
        rows.append(("", "minimum force (Eq. 7)", f_th, f"{f_min:.0f} N"))
        rows.append(("", "t_sync at the minimum force", "\u201ceven lower\u201d", _outcome(r_min)))
        skipped = f"skipped: the parameter set has no {', '.join(no_area)}"
        rows.append(("", f"specific power, Table 4 extended linearly to {ext[name] / 1e3:g} kN (the thesis's reading)",
                     sp_th,
                     f"{lin:.2f} W/mm^2 on the least-squares line through the printed Table 4; "
                     + (f"{t4_sp[name]:.2f} W/mm^2 simulating Table 4's shift (1\u21922 from 9000 rpm, 500 rpm "
                        f"deficit) at {ext[name]:.0f} N" if math.isfinite(t4_sp[name]) else skipped)))
        rows.append(("", "specific power of this shift, simulated at the minimum force (synchrosim)",
                     "not computed",
                     f"{sp_min:.3f} W/mm^2 at {f_min:.0f} N (cone only {cone_min:.3f})"
                     if math.isfinite(sp_min) else skipped))
    import pandas as pd

    data = _csv(pd.DataFrame(rows, columns=["case", "quantity", "thesis", "synchrosim"]), out, "case_study")
    why = ("The thesis's ~1.5 and ~1.3 W/mm^2 are Table 4 extended linearly to 3.3 kN and 2.8 kN "
           f"({intercept + slope * ext['upshift'] / 1e3:.2f} and {intercept + slope * ext['downshift'] / 1e3:.2f} "
           "on the line through the printed table): the specific power of Table 4's shift, an upshift with a "
           "500 rpm deficit, not of the case-study shifts (SEED_NOTES 9).")
    if len(why_parts) == 2:
        (su, cu, _lu, tu, ctu, whu), (sd, cd, _ld, td, ctd, whd) = why_parts["upshift"], why_parts["downshift"]
        why += (f" Simulating that shift at those forces gives {tu:.2f} and {td:.2f} W/mm^2, so the linear "
                f"extension is sound for it. synchrosim's own values simulate each case-study shift at its 100 rpm "
                f"deficit and its minimum force: {su:.2f} and {sd:.2f} W/mm^2. They differ because a 100 rpm "
                f"deficit leaves less cone heat (cone part {cu:.3f} and {cd:.3f} W/mm^2 against {ctu:.2f} and "
                f"{ctd:.2f} for Table 4's shift), and Eq. (20) also counts the fork loss tau_f w_h (SEED_NOTES 5), "
                f"{(su - cu) / su * 100:.0f} % and {(sd - cd) / sd * 100:.0f} % of these values, which grows with the "
                f"fork force and the hub speed: {whu:.0f} rad/s in Table 4's shift and in the upshift from 9000 rpm, "
                f"{whd:.0f} rad/s in the downshift from 2000 rpm, so the downshift's value is the furthest from the "
                f"thesis's.")
    summary["case_study"]["specific_power_readings"] = {
        "thesis": "Table 4 (upshift 1->2, 9000 rpm, 500 rpm deficit) extended linearly to 3.3 kN and 2.8 kN",
        "table4_line_intercept_w_mm2": intercept, "table4_line_slope_w_mm2_per_kn": slope,
        "synchrosim": "each case-study shift simulated at its 100 rpm deficit and its minimum force (Eq. 7)"}
    return Item("case_study", CASE_STUDY_TITLE,
                "Upshift 1\u21922 from 9000 rpm and downshift 2\u21921 from 2000 rpm, 100 rpm deficit: the "
                "time at 2000 N, the minimum force for full engagement, and the time and specific power at "
                "that force.",
                "Times read off Figs. 5-5 and 5-6; forces off Fig. 6-6; specific powers extrapolated linearly "
                "from Table 4.",
                "See the table: " + "; ".join(compare) + ".",
                why, table_html=_table(["case", "quantity", "thesis", "synchrosim"], rows), data=[data])


# --------------------------------------------------------------------------- html

_CSS = """body{font-family:system-ui,sans-serif;max-width:980px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ccc}
img{max-width:100%;border:1px solid #eee}table{border-collapse:collapse;margin:.6em 0}
td,th{border:1px solid #ccc;padding:.25em .6em;font-size:.9em;text-align:left}th{background:#f4f4f4}
.cmp{display:grid;grid-template-columns:8em 1fr;gap:.2em .8em;font-size:.95em}.cmp b{color:#555}
.why{color:#7a4b00}small{color:#666}.skipped{background:#fff6e0;border:1px solid #e0c070;padding:0 1em}"""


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
    skipped = summary.get("skipped") or []
    if skipped:
        parts.append("<div class='skipped' id='skipped'><h2>Skipped</h2><p>The parameter set lacks optional data "
                     "some results need; these were left out:</p><ul>")
        parts += [f"<li><b>{html.escape(e['title'])}</b>: {html.escape(e['skipped'])} \u2014 "
                  f"{html.escape(e['reason'])}.</li>" for e in skipped]
        parts.append("</ul></div>")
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


def reproduce(out_dir, params=None, progress=None, extra_steps=()) -> dict:
    """Regenerate the thesis's Section 5 and 6 results into ``out_dir``; return the summary.

    Writes ``index.html``, ``summary.json``, ``figures/*.png|svg`` and
    ``data/*.csv``. ``progress`` is a callable taking a message, or None.
    ``extra_steps`` are more report items, each a writer
    ``step(params, out_dir, summary) -> Item`` (or a list of Items) that runs
    after the built-in ones (docs/architecture.md shows one).
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ps = load_params(params)
    summary = {"parameter_set": ps.name, "skipped": []}
    say = progress or (lambda msg: None)
    items = []
    from ..rig.rig_report import rig_step  # Sections 3-4 on synthetic rig records
    from .engagement_report import engagement_step  # beyond the thesis: the whole engagement, phases 1-6
    from .heat_report import heat_step  # beyond the thesis: cone loads, temperatures, a duty cycle
    from .assist_report import assist_step  # beyond the thesis: the clutchless shift with speed control
    from .robust_report import robust_step  # beyond the thesis: the design under its tolerance

    steps = [_fig5_3, _fig5_4, _fig5_5_to_10, _force_rise, _fig6_2, _fig6_3, _fig6_6, _table3, _table4,
             _case_study, rig_step, engagement_step, heat_step, assist_step, robust_step, *extra_steps]
    for k, step in enumerate(steps, 1):
        say(f"[{k}/{len(steps)}] {step.__name__.strip('_')}")
        res = step(ps, out, summary)
        items.extend(res if isinstance(res, list) else [res])
    elapsed = time.perf_counter() - t0
    summary["elapsed_s"] = elapsed
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, default=float))
    atomic_write_text(out / "index.html", _html(items, summary, ps, elapsed))
    return summary
