"""Plots of the rig workflow: the identification fit (Fig. 3-2), runs (Table 1), engagement (Figs. 4-1 to 4-4).

Synthetic records are marked SYNTHETIC in every title.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_identification", "plot_runs", "plot_engagement"]


def _pyplot(path):
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _finish(fig, path):
    if path is not None:
        from ..io import atomic_savefig, check_plot_path

        check_plot_path(path)
        atomic_savefig(fig, path)
        _pyplot(path).close(fig)
    return fig


def _tag(record) -> str:
    return "SYNTHETIC record: " if record is not None and record.synthetic else ""


def _side_notes(ax, handles_ax, text, fontsize=8.5):
    """Legend and a text box to the right of ``ax``, outside the data (never over it)."""
    leg = handles_ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=fontsize)
    if text:
        # at the foot of the same column outside the axes, below the legend
        ax.text(1.02, 0.0, text, transform=ax.transAxes, ha="left", va="bottom", fontsize=fontsize,
                bbox=dict(boxstyle="round", fc="white", ec="0.7"))
    return leg


def plot_identification(ident, path=None):
    """Input torque, measured and simulated speed and the residual (thesis Figs. 3-1 b and 3-2).

    Legend and estimates stand to the right of the axes, clear of the data. A
    fit that did not identify shows the measured record and the reason.
    """
    import textwrap

    from ..physics.spindle import SPINDLE_PARAMETERS as PARAMETERS

    plt = _pyplot(path)
    fig, axes = plt.subplots(3, 1, figsize=(9.6, 6.4), sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": [1.0, 2.2, 0.9]})
    t = ident.time
    rec = ident.record
    fitted = ident.success and ident.omega_simulated is not None
    axes[0].plot(t, ident.torque, color="tab:red", lw=1.0)
    axes[0].set_ylabel("Input torque [N m]")
    axes[0].set_title(f"{_tag(rec)}{rec.name if rec else ''}\nspindle identification, Eq. (9) (as thesis Fig. 3-2)",
                      fontsize=10)
    axes[1].plot(t, ident.omega_measured, "o", ms=2.5, color="tab:blue", alpha=0.6,
                 label="measured" + (" (synthetic)" if rec is not None and rec.synthetic else ""))
    if fitted:
        axes[1].plot(t, ident.omega_simulated, "-", color="k", lw=1.2, label="simulated, Eq. (9)\nwith the estimates")
        units = {"inertia": "kg m²", "viscous_drag": "kg m²/s", "coulomb_torque": "N m"}
        symbols = {"inertia": "J", "viscous_drag": "D", "coulomb_torque": "τ_C"}
        text = "\n".join(f"{symbols[name]} = {getattr(ident, name):.4g}\n    ± {getattr(ident, name + '_ci95'):.2g} "
                         f"{units[name]}" for name, _, _ in PARAMETERS)
        text += f"\n(95 % intervals)\nresidual RMS\n    {ident.residual_rms:.3g} rad/s"
        axes[2].plot(t, ident.omega_measured - ident.omega_simulated, ".", ms=2.5, color="0.3")
    else:
        text = "NOT IDENTIFIED:\n" + "\n".join(textwrap.wrap(ident.message, 30)[:14])
        axes[2].text(0.5, 0.5, "no fit: no residual", transform=axes[2].transAxes, ha="center", va="center",
                     color="0.4")
        axes[2].set_yticks([])
    axes[1].set_ylabel("Spindle speed [rad/s]")
    _side_notes(axes[1], axes[1], text)
    axes[2].axhline(0.0, color="k", lw=0.6)
    axes[2].set_ylabel("Residual [rad/s]")
    axes[2].set_xlabel("Time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return _finish(fig, path)


def plot_runs(summary, path=None):
    """Each run's estimate with its 95 % interval, and the mean ± 95 % CI across runs (Table 1)."""
    from ..physics.spindle import SPINDLE_PARAMETERS as PARAMETERS

    plt = _pyplot(path)
    fig, axes = plt.subplots(1, 3, figsize=(9.0, 3.8), layout="constrained")
    units = {"inertia": "kg m²", "viscous_drag": "kg m²/s", "coulomb_torque": "N m"}
    idx = np.arange(1, summary.n_runs + 1)
    synthetic = any(r.record is not None and r.record.synthetic for r in summary.runs)
    for ax, (name, _, key) in zip(axes, PARAMETERS):
        est = np.array([getattr(r, name) for r in summary.runs])      # NaN for runs not identified: not drawn
        hw = np.array([getattr(r, name + "_ci95") for r in summary.runs])
        ax.errorbar(idx, est, yerr=hw, fmt="o", ms=3, capsize=2, color="tab:blue", label="run ± 95 %")
        mean, ci = getattr(summary, name), getattr(summary, name + "_ci95")
        ax.axhline(mean, color="k", lw=1.0, label="mean")
        ax.axhspan(mean - ci, mean + ci, color="0.6", alpha=0.3, label="mean ± 95 % CI")
        truths = {r.record.metadata.get("truth", {}).get(key) for r in summary.runs
                  if r.record is not None and r.record.synthetic}
        if len(truths) == 1 and None not in truths:
            ax.axhline(truths.pop(), color="tab:red", ls="--", lw=1.0, label="truth (synthetic)")
        ax.set_xlim(0.5, summary.n_runs + 0.5)
        if summary.n_runs <= 20:
            ax.set_xticks(idx)
        ax.set_xlabel("Run [-]")
        ax.set_ylabel(f"{name.replace('_', ' ')} [{units[name]}]")
        ax.grid(True, alpha=0.3)
    # one legend for the three panels, below them (clear of every error bar)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    failed = [str(i) for i, r in zip(idx, summary.runs) if not r.success]
    fig.suptitle(("SYNTHETIC records: " if synthetic else "") + f"{summary.n_runs} identification run(s) "
                 "(as thesis Table 1)" + (f"; not identified, not drawn: run {', '.join(failed)}" if failed else ""),
                 fontsize=10)
    return _finish(fig, path)


def plot_engagement(val, path=None):
    """Measured and simulated spindle speed and the fork force (thesis Figs. 4-1 to 4-4)."""
    plt = _pyplot(path)
    fig, axes = plt.subplots(2, 1, figsize=(10.0, 5.6), sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": [2.2, 1.0]})
    t = val.time
    rec = val.record
    ax = axes[0]
    ax.plot(t, val.omega_coast, ":", color="0.5", label="no synchronizer: spindle\ncoasting under its drag (model)")
    ax.plot(t, val.omega_measured, "o", ms=2.5, color="tab:blue", alpha=0.7,
            label="measured, synchronized" + (" (synthetic)" if rec is not None and rec.synthetic else ""))
    ax.plot(t, val.omega_simulated, "-", color="tab:red", lw=1.3, label="simulated: cone + fork torque")
    ax.plot(t, val.omega_without_fork, "--", color="tab:orange", lw=1.0, label="simulated without\nfork torque (Eq. 8)")
    for ts, color, name in ((val.t_sync_measured, "tab:blue", "measured"), (val.t_sync_simulated, "tab:red",
                                                                               "simulated")):
        if ts is not None:
            ax.axvline(val.force_onset + ts, color=color, lw=0.7, alpha=0.8)
    lines = []
    if val.t_sync_measured is not None:
        lines.append(f"t_sync measured {val.t_sync_measured * 1e3:.1f} ms")
    if val.t_sync_simulated is not None:
        lines.append(f"t_sync simulated {val.t_sync_simulated * 1e3:.1f} ms"
                     + (f" ({val.sync_time_error_pct:+.2f} %)" if val.sync_time_error_pct is not None else ""))
    if val.fork_torque_effect_pct is not None:
        lines.append(f"without fork torque {val.fork_torque_effect_pct:+.1f} %")
    lines.append(f"RMS speed error {val.rms_speed_error:.3g} rad/s")
    ax.set_ylabel("Spindle speed [rad/s]")
    ax.set_ylim(bottom=min(-0.5, float(np.min(val.omega_measured)) - 0.2))
    # legend and numbers to the right of the axes, clear of the data
    _side_notes(ax, ax, "\n".join(lines) + "\n(times from the force onset)")
    ax.set_title(f"{_tag(rec)}{rec.name if rec else ''}\nsynchronizer #{val.synchronizer_name}, spindle "
                 f"'{val.configuration_name}' (as thesis Figs. 4-1 to 4-4)", fontsize=10)
    axes[1].plot(t, val.force, color="tab:green", lw=1.0)
    axes[1].axvline(val.force_onset, color="0.4", lw=0.7, ls="--")
    axes[1].set_ylabel("Fork force [N]")
    axes[1].set_xlabel("Time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    return _finish(fig, path)
