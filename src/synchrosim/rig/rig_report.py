"""The rig section of the thesis report: Fig. 3-2, Table 1 and Figs. 4-1 to 4-4 on SYNTHETIC records.

No measured data ships with the thesis, so every item here runs the thesis's
workflow on synthetic records with Table 1's and Table 2's parameters as the
truth, and says so in its title, its text and its figure.

Each item is computed (:func:`identification_data`, :func:`engagement_data`),
drawn (:func:`draw_rig_fig3_2`, :func:`draw_rig_table1`,
:func:`draw_rig_engagement`) and written (:func:`rig_items`) in separate steps.
"""

from __future__ import annotations

from ..report_items import Item, html_table, save_figure, write_csv

__all__ = ["rig_items", "rig_step", "fork_share_sentence", "TABLE1_THESIS", "ENGAGEMENT_CASES",
           "identification_data", "draw_rig_fig3_2", "draw_rig_table1", "engagement_data", "draw_rig_engagement"]

#: Table 1 as printed: (J, D, tau_C) means and 95 % half-widths.
TABLE1_THESIS = {
    "low": {"inertia": (0.0429, 0.0002), "viscous_drag": (0.026, 0.002), "coulomb_torque": (0.18, 0.01)},
    "high": {"inertia": (0.0895, 0.0184), "viscous_drag": (0.220, 0.003), "coulomb_torque": (2.07, 0.06)},
}
#: Figs. 4-1 to 4-4: (figure, Table 1 configuration, Table 2 synchronizer).
ENGAGEMENT_CASES = (("4_1", "low", 1), ("4_2", "low", 2), ("4_3", "high", 1), ("4_4", "high", 2))
_LABEL = {"low": "gearbox disengaged (low inertia and drag)", "high": "gearbox engaged (high inertia and drag)"}


_save, _csv, _table = save_figure, write_csv, html_table


def _agg():
    import matplotlib

    matplotlib.use("Agg")


def identification_data(*, runs_per_config=8, seed=2016) -> dict:
    """Table 1 (and Fig. 3-2 from its first run) on SYNTHETIC string pulls: ``runs_per_config`` per configuration.

    Returns ``fits``: configuration ('low', 'high') -> the
    :class:`~synchrosim.rig.identification.RunsSummary` of its runs (each run
    seeded from ``seed``), and ``runs_per_config``.
    """
    from .identification import identify_runs
    from .synthetic import synth_pull

    fits = {}
    for k, cfg in enumerate(("low", "high")):
        records = [synth_pull(cfg, seed=seed + 100 * k + i) for i in range(runs_per_config)]
        fits[cfg] = identify_runs(records)
    return {"fits": fits, "runs_per_config": runs_per_config}


def draw_rig_fig3_2(data):
    """Fig. 3-2 from :func:`identification_data`: the first gearbox-disengaged run and its fit."""
    _agg()
    fig = data["fits"]["low"].runs[0].plot()
    fig.axes[0].set_title("SYNTHETIC record (gearbox disengaged): spindle identification, as thesis Fig. 3-2",
                          fontsize=10)
    return fig


def draw_rig_table1(data):
    """The Table 1 figure from :func:`identification_data`: the gearbox-engaged runs with their intervals."""
    _agg()
    return data["fits"]["high"].plot()


def engagement_data(*, seed=2016) -> list:
    """Figs. 4-1 to 4-4 on SYNTHETIC engagement records (:data:`ENGAGEMENT_CASES`), seeded from ``seed + 10``.

    Returns one dict per figure: ``figure`` ('4_1', ...), ``configuration``,
    ``synchronizer``, ``record``, ``validation`` (the
    :class:`~synchrosim.rig.engage.EngagementValidation`) and ``t_sync_true_s``
    (from the force onset) [s].
    """
    from .engage import validate_engagement
    from .synthetic import synth_engagement

    runs = []
    for k, (figno, cfg, sync) in enumerate(ENGAGEMENT_CASES):
        rec = synth_engagement(cfg, sync, seed=seed + 10 + k)
        v = validate_engagement(rec, sync, cfg)
        if not v.synced:
            raise RuntimeError(f"synthetic engagement rig_fig{figno} did not synchronize within its record")
        runs.append({"figure": figno, "configuration": cfg, "synchronizer": sync, "record": rec, "validation": v,
                     "t_sync_true_s": rec.metadata["truth"]["t_sync_s"] - v.force_onset})
    return runs


def draw_rig_engagement(case):
    """One of Figs. 4-1 to 4-4 from an element of :func:`engagement_data`."""
    _agg()
    fig = case["validation"].plot()
    fig.axes[0].set_title(f"SYNTHETIC record, as thesis Fig. {case['figure'].replace('_', '-')}:\n"
                          f"synchronizer #{case['synchronizer']}, {_LABEL[case['configuration']]}", fontsize=10)
    return fig


def rig_items(out_dir, summary=None, *, runs_per_config=8, seed=2016) -> list:
    """Report items (:class:`synchrosim.report_items.Item`) of the rig workflow, written into ``out_dir``.

    Fills ``summary['rig']`` (when given) with the headline numbers. Every
    record is SYNTHETIC (:mod:`synchrosim.rig.synthetic`), seeded from ``seed``.
    """
    _agg()
    import pandas as pd
    from pathlib import Path

    out = Path(out_dir)
    rig = {"synthetic": True, "note": "every rig result is computed on SYNTHETIC records: no measured data "
                                      "ships with the thesis"}
    items = []

    # ---- Table 1 (and Fig. 3-2 from its first run)
    ident = identification_data(runs_per_config=runs_per_config, seed=seed)
    fits = ident["fits"]
    rows, data_rows = [], []
    s_low = fits["low"]
    first = s_low.runs[0]
    figure = _save(draw_rig_fig3_2(ident), out, "rig_fig3_2")
    truth = first.record.metadata["truth"]
    data = _csv(pd.DataFrame({"time_s": first.time, "torque_n_m": first.torque,
                              "omega_measured_rad_s": first.omega_measured,
                              "omega_simulated_rad_s": first.omega_simulated}), out, "rig_fig3_2")
    rig["fig3_2"] = {"inertia_kg_m2": first.inertia, "viscous_drag_n_m_s": first.viscous_drag,
                     "coulomb_torque_n_m": first.coulomb_torque, "inertia_ci95_kg_m2": first.inertia_ci95,
                     "viscous_drag_ci95_n_m_s": first.viscous_drag_ci95,
                     "coulomb_torque_ci95_n_m": first.coulomb_torque_ci95, "residual_rms_rad_s": first.residual_rms,
                     "n_samples": first.n_samples}
    items.append(Item(
        "rig_fig3_2", "Fig. 3-2 (SYNTHETIC record): spindle response fitted by Eq. (9)",
        "A SYNTHETIC string pull on the spindle with the gearbox disengaged (50 Hz, 0.15 N and 0.05 rad/s sensor "
        "noise, a hand pull of about 1 s, a coast-down, Coulomb sticking), fitted by least squares on the "
        "simulated response driven by the measured torque, with no initial guess.",
        "Table 1 (gearbox disengaged): J = 0.0429 kg m^2, D = 0.026 kg m^2/s, tau_C = 0.18 N m; Fig. 3-2: "
        "\u201cthe mean squared error for this fit is 1.5134\u201d (fminsearch from x0 = [0.1, 0.15, 0.5]).",
        f"J = {first.inertia:.5f} \u00b1 {first.inertia_ci95:.5f} kg m^2, D = {first.viscous_drag:.5f} \u00b1 "
        f"{first.viscous_drag_ci95:.5f} kg m^2/s, tau_C = {first.coulomb_torque:.4f} \u00b1 "
        f"{first.coulomb_torque_ci95:.4f} N m (truth {truth['inertia_kg_m2']}, {truth['viscous_drag_n_m_s']}, "
        f"{truth['coulomb_torque_n_m']}); residual RMS {first.residual_rms:.4f} rad/s over {first.n_samples} samples "
        f"(residual norm, Appendix A's sumSquares, {first.residual_rms * first.n_samples ** 0.5:.3f} rad/s).",
        "Synthetic: the truth is Table 1's value, so the fit can be checked against it; the thesis's 1.5134 is "
        "the norm of its residual vector on measured data, not comparable.", figure, data=[data]))

    for cfg in ("low", "high"):
        s = fits[cfg]
        for i, r in enumerate(s.runs, 1):
            data_rows.append({"configuration": cfg, "run": i, "synthetic": True, **{
                key: getattr(r, name) for name, key in (("inertia", "inertia_kg_m2"),
                                                        ("viscous_drag", "viscous_drag_n_m_s"),
                                                        ("coulomb_torque", "coulomb_torque_n_m"))},
                "inertia_ci95_kg_m2": r.inertia_ci95, "viscous_drag_ci95_n_m_s": r.viscous_drag_ci95,
                "coulomb_torque_ci95_n_m": r.coulomb_torque_ci95})
        th = TABLE1_THESIS[cfg]
        cells = [f"{_LABEL[cfg]}"]
        for name, fmt in (("inertia", "{:.4f}"), ("viscous_drag", "{:.4f}"), ("coulomb_torque", "{:.3f}")):
            cells.append(f"{fmt.format(th[name][0])} \u00b1 {fmt.format(th[name][1])}")
            cells.append(f"{fmt.format(getattr(s, name))} \u00b1 {getattr(s, name + '_ci95'):.2g}")
        rows.append(cells)
        rig[f"table1_{cfg}"] = {"n_runs": s.n_runs, "inertia_kg_m2": s.inertia, "viscous_drag_n_m_s": s.viscous_drag,
                                "coulomb_torque_n_m": s.coulomb_torque, "inertia_ci95_kg_m2": s.inertia_ci95,
                                "viscous_drag_ci95_n_m_s": s.viscous_drag_ci95,
                                "coulomb_torque_ci95_n_m": s.coulomb_torque_ci95}
    figure = _save(draw_rig_table1(ident), out, "rig_table1")
    data = _csv(pd.DataFrame(data_rows), out, "rig_table1")
    items.append(Item(
        "rig_table1", f"Table 1 (SYNTHETIC records): {runs_per_config} identification runs per configuration",
        "Each configuration's runs fitted one by one; mean \u00b1 95 % CI across runs, t(0.975, N-1) s/sqrt(N), as "
        "Table 1. The figure shows the gearbox-engaged runs with each run's own 95 % interval.",
        "Table 1 as printed (mean \u00b1 95 % CI over the thesis's measured runs).",
        "See the table: thesis | synchrosim on synthetic runs, for J [kg m^2], D [kg m^2/s], tau_C [N m].",
        "The synthetic runs differ only by sensor noise and the hand's pull, so their spread is far below the "
        "thesis's measured runs, which also differ physically from run to run (J \u00b1 0.0184 kg m^2 with the "
        "gearbox engaged).", figure,
        table_html=_table(["configuration", "J thesis", "J synthetic", "D thesis", "D synthetic", "tau_C thesis",
                           "tau_C synthetic"], rows), data=[data]))

    # ---- Figs. 4-1 to 4-4: all four first, so that each item's text can compare them
    runs = engagement_data(seed=seed)
    share = fork_share_sentence({(c["configuration"], c["synchronizer"]): c["validation"].fork_torque_effect_pct
                                 for c in runs})
    rig["fork_torque_share"] = share
    for case in runs:
        figno, cfg, sync, v = case["figure"], case["configuration"], case["synchronizer"], case["validation"]
        t_true = case["t_sync_true_s"]
        key = f"rig_fig{figno}"
        figure = _save(draw_rig_engagement(case), out, key)
        data = _csv(pd.DataFrame({"time_s": v.time, "fork_force_n": v.force, "omega_measured_rad_s": v.omega_measured,
                                  "omega_simulated_rad_s": v.omega_simulated,
                                  "omega_without_fork_rad_s": v.omega_without_fork,
                                  "omega_coasting_rad_s": v.omega_coast}), out, key)
        rig[f"fig{figno}"] = {"configuration": cfg, "synchronizer": sync, "t_sync_measured_s": v.t_sync_measured,
                              "t_sync_simulated_s": v.t_sync_simulated, "t_sync_true_s": t_true,
                              "sync_time_error_pct": v.sync_time_error_pct,
                              "fork_torque_effect_pct": v.fork_torque_effect_pct,
                              "rms_speed_error_rad_s": v.rms_speed_error}
        thesis = ("\u201cthe synchronization time tends to be slightly overestimated in the simulation \u2026 by up "
                  "to about 7 %\u201d")
        if figno == "4_4":
            thesis += ("; without the fork torque \u201can overestimation of the synchronization time by an extra "
                       "5 %\u201d")
        items.append(Item(
            key, f"Fig. {figno.replace('_', '-')} (SYNTHETIC record): synchronizer #{sync}, {_LABEL[cfg]}",
            "A SYNTHETIC engagement: the spindle coasting at about 30 rad/s when the fork force rises; the model "
            "J w' = -tau_s(F) - tau_f(F) - D w - tau_C (Eqs. 4 and 8, Table 2; SEED_NOTES 3) driven by the "
            "recorded force, against the recorded speed.",
            thesis,
            f"t_sync measured {v.t_sync_measured * 1e3:.1f} ms, simulated {v.t_sync_simulated * 1e3:.1f} ms "
            f"({v.sync_time_error_pct:+.2f} %), true {t_true * 1e3:.1f} ms; without the fork torque "
            f"{v.fork_torque_effect_pct:+.1f} %; RMS speed error {v.rms_speed_error:.3f} rad/s.",
            "Synthetic: the record is made with the model's own parameters, so the simulation matches it to "
            "within the 50 Hz sampling; the thesis's 7 % on measured data reflects the uncertain cone friction. "
            + share, figure, data=[data]))
    if summary is not None:
        summary["rig"] = rig
    return items


def fork_share_sentence(effects) -> str:
    """The sentence comparing the fork torque's share in the two Table 1 configurations, from the numbers.

    ``effects`` maps (configuration, synchronizer) to ``fork_torque_effect_pct``
    (how much longer the simulated synchronization takes without the fork
    torque, Eq. 8) for configurations 'low' and 'high'. The configuration
    named as having the larger share is the one with the larger mean effect.
    """
    by_cfg = {}
    for (cfg, sync), pct in sorted(effects.items(), key=lambda kv: (kv[0][0] != "low", kv[0][1])):
        by_cfg.setdefault(cfg, []).append((sync, float(pct)))
    if set(by_cfg) != {"low", "high"}:
        raise ValueError("fork_share_sentence needs effects for both 'low' and 'high'")
    mean = {cfg: sum(p for _, p in v) / len(v) for cfg, v in by_cfg.items()}

    def listed(cfg):
        parts = [f"{p:.1f} % (#{s})" for s, p in by_cfg[cfg]]
        return ", ".join(parts[:-1]) + " and " + parts[-1] if len(parts) > 1 else parts[0]

    text = (f"Leaving out the fork torque lengthens the simulated synchronization by {listed('low')} with the "
            f"gearbox disengaged and by {listed('high')} with it engaged")
    if abs(mean["low"] - mean["high"]) <= 0.05 * max(abs(mean["low"]), abs(mean["high"]), 1e-12):
        return text + ": the fork torque's share is about the same in both configurations."
    larger = "low" if mean["low"] > mean["high"] else "high"
    why = {"low": ", where the spindle's own drag and Coulomb torque (Table 1) are smaller, so the synchronizer's "
                  "torques are a larger part of what brakes it", "high": ""}[larger]
    return (text + f": the fork torque's share is larger with the gearbox "
            f"{'disengaged' if larger == 'low' else 'engaged'}{why}. The thesis quotes its extra 5 % for the "
            f"large-inertia experiment with synchronizer #2 (gearbox engaged, Fig. 4-4).")


def rig_step(ps, out, summary):
    """Report step with the signature of :func:`synchrosim.analyses.thesis_report.reproduce`'s steps."""
    return rig_items(out, summary)

