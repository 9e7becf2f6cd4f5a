"""The report's "Friction and heat" section: the cone loads and temperatures of the thesis's Fig. 5-4
shift and of the case study's clutchless shifts, and a duty cycle of the thesis's car."""

from __future__ import annotations

from ..report_items import Item, html_table, pyplot, save_figure, write_csv

__all__ = ["heat_step", "heat_cases"]

#: Fig. 5-4's shift; the case study's (6.4) shifts are added at their minimum forces (Eq. 7).
FIG54 = dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0)


#: The case study's shifts (thesis 6.4): (from, to, engine speed [rpm]), 100 rpm deficit.
CASE_STUDY = {"upshift": (1, 2, 9000.0), "downshift": (2, 1, 2000.0)}


def heat_cases(ps) -> list:
    """(name, simulate_shift arguments): Fig. 5-4, and the case study's upshift 1->2 from 9000 rpm and
    downshift 2->1 from 2000 rpm (100 rpm deficit) at their minimum forces for full engagement (Eq. 7 at
    the target engine speed, as the report's case study)."""
    from ..model import RPM
    from .design_checks import minimum_engagement_force_at

    cases = [("Fig. 5-4: 1->2 from 9000 rpm, 500 rpm deficit, 1500 N", FIG54)]
    for name, (a, b, rpm) in CASE_STUDY.items():
        target = rpm * ps.gearbox.ratio(b) / ps.gearbox.ratio(a)
        f = float(minimum_engagement_force_at(ps, b, target * RPM))
        cases.append((f"case study 6.4 {name}: {a}->{b} from {rpm:.0f} rpm, 100 rpm deficit, {f:.0f} N",
                      dict(shift_from=a, shift_to=b, engine_rpm=rpm, delta_rpm=100.0, fork_force_n=f)))
    return cases


DUTY_REPEAT = 20
DUTY_INTERVAL_S = 2.0
#: The mu(T) example's slope [1/K] and reference temperature [degC]: an assumption for illustration (no
#: published slope for the built-in materials was found), marked as such in the report.
MU_T_SLOPE = -0.002
MU_T_REFERENCE_C = 80.0


def heat_step(ps, out, summary):
    """Report step (the signature of :func:`synchrosim.analyses.thesis_report.reproduce`'s steps)."""
    import pandas as pd

    from ..api import simulate_shift
    from ..cone_loads import shift_load_traces, shift_loads
    from .duty import run_duty_cycle

    plt = pyplot()
    items = []
    if ps.synchronizer.area() is None:
        # the cone loads and the surface temperature are per friction area; the duty cycle needs none
        summary.setdefault("skipped", []).append({
            "item": "heat_shifts", "title": "Friction and heat: cone loads and ring temperatures of a shift",
            "skipped": "the cone loads", "missing": ["synchronizer.friction_area"],
            "reason": "the parameter set has no synchronizer.friction_area"})
        return _duty_items(ps, out, summary, pd, plt)
    rows, frames, loads_json = [], [], {}
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for name, kw in heat_cases(ps):
        r = simulate_shift(**kw, params=ps, n_points=1000)
        loads = shift_loads(r)
        tr = shift_load_traces(r)
        loads_json[name] = {**loads, "t_sync_s": r.t_sync, "cone_specific_power_w_mm2": r.energies.cone_specific_power}
        rows.append((name, f"{r.t_sync * 1e3:.2f}", f"{loads['max_cone_pressure_mpa']:.2f}",
                     f"{loads['friction_energy_per_area_j_mm2']:.4f}", f"{r.energies.cone_specific_power:.3f}",
                     f"{loads['peak_friction_power_w_mm2']:.3f}", f"{loads['ring_temperature_end_c']:.2f}",
                     f"{loads['peak_surface_temperature_c']:.2f}", f"{r.energies.specific_power:.3f}"))
        ax1.plot(tr["time_s"] * 1e3, tr["friction_power_w_mm2"], label=name.split(":")[0])
        line, = ax2.plot(tr["time_s"] * 1e3, tr["ring_surface_temperature_c"], label=name.split(":")[0] + ", surface")
        ax2.plot(tr["time_s"] * 1e3, tr["ring_bulk_temperature_c"], ls="--", color=line.get_color(),
                 label=name.split(":")[0] + ", bulk")
        frames.append(pd.DataFrame({"case": name, "time_s": tr["time_s"],
                                    "friction_power_w_mm2": tr["friction_power_w_mm2"],
                                    "ring_bulk_temperature_c": tr["ring_bulk_temperature_c"],
                                    "ring_surface_temperature_c": tr["ring_surface_temperature_c"]}))
        th = tr["thermal"]
    ax1.set_xlabel("time [ms]")
    ax1.set_ylabel("friction power per area [W/mm^2]")
    ax1.legend(fontsize=7)
    ax2.set_xlabel("time [ms]")
    ax2.set_ylabel("ring temperature [degC]")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    f1 = save_figure(fig, out, "heat_shifts")
    data = write_csv(pd.concat(frames, ignore_index=True), out, "heat_shifts")
    summary["heat_shifts"] = loads_json
    head = ["shift", "t_sync [ms]", "max cone pressure [MPa]", "friction energy [J/mm^2]",
            "mean cone power [W/mm^2]", "peak cone power [W/mm^2]", "ring at end [degC]", "peak surface [degC]",
            "specific power, Eq. 20 [W/mm^2]"]
    items.append(Item(
        "heat_shifts", "Friction and heat: cone loads and ring temperatures of a shift",
        "The cone pressure, the friction power per area over time, and the ring's bulk and surface (flash) "
        "temperature from oil at "
        f"{th['oil_temperature']:g} degC, for Fig. 5-4's shift and the case study's clutchless shifts at their "
        "minimum forces. The ring takes "
        f"{tr['ring_share']:.3f} of the heat (brass on steel, by effusivity); its surface temperature is Duhamel's "
        "integral of that flux on the bulk (docs/heat.md). Masses and cooling are assumptions "
        "(params/data/phases/thermal.toml).",
        "The thesis judges rings by the mean specific power only: 0.09-0.45 W/mm^2 in manual transmissions, "
        "1.3-1.5 W/mm^2 for the clutchless case study (6.2.1, 6.4).",
        "; ".join(f"{r_[0].split(':')[0]}: {r_[3]} J/mm^2, cone power peak {r_[5]} W/mm^2 (mean {r_[4]}; "
                  f"Eq. 20 with the fork's loss {r_[8]}), surface {r_[7]} degC" for r_ in rows) + ".",
        "The peak cone power is about twice its mean (the gap closes almost linearly). The thesis's Eq. 20 adds "
        "the fork's loss to the cone's heat; in the case study's 100 rpm shifts that loss is most of it, while "
        "the cone's friction is what heats the ring. A single shift warms the bulk ring by a few kelvin at most; "
        "the flash temperature adds more at the surface.", figure=f1, table_html=html_table(head, rows),
        data=[data]))
    return items + _duty_items(ps, out, summary, pd, plt)


def _duty_items(ps, out, summary, pd, plt) -> list:
    """The duty cycle of the thesis's car, and the same with mu(T)."""
    from .duty import run_duty_cycle

    items = []
    duty = run_duty_cycle(range(1, len(ps.gearbox.ratios) + 1), DUTY_REPEAT, DUTY_INTERVAL_S, params=ps)
    fig = duty.plot()
    f2 = save_figure(fig, out, "heat_duty_cycle")
    peaks = duty.peak_ring_temperature_c
    drows = [(s, f"{duty.peak[k, 0]:.2f}", f"{duty.peak[k, 1]:.2f}", f"{duty.final[k, 0]:.2f}")
             for k, s in enumerate(duty.synchronizers)]
    ddata = write_csv(pd.DataFrame(drows, columns=["synchronizer", "peak_ring_c", "peak_cone_c", "final_ring_c"]),
                      out, "heat_duty_cycle")
    summary["heat_duty_cycle"] = duty.to_json()
    hottest = max(peaks, key=peaks.get)
    items.append(Item(
        "heat_duty_cycle", "Friction and heat: a duty cycle of the thesis's car",
        f"{len(duty.shifts)} shifts: every gear up and back, {DUTY_REPEAT} times, one every {DUTY_INTERVAL_S:g} s, "
        f"each the check's shift (upshifts from {duty.conditions['upshift_engine_rpm']:g} rpm, downshifts from "
        f"{duty.conditions['downshift_engine_rpm']:g} rpm, {duty.conditions['delta_rpm']:g} rpm deficit, "
        f"{duty.conditions['fork_force_n']:g} N), starting from the temperatures the last one left; each gear's "
        "synchronizer a ring and a cone node cooled by the oil.",
        "Not in the thesis.",
        f"the hottest ring is {hottest}'s at {peaks[hottest]:.2f} degC; heat balance {duty.heat_balance:.1e}; "
        f"{duty.energy / 1e3:.1f} kJ of friction, {duty.to_oil.sum() / 1e3:.1f} kJ to the oil.",
        "The downshifts dissipate the most (the engine is sped up): the low gears' synchronizers run warmest.",
        figure=f2, table_html=html_table(["synchronizer", "peak ring [degC]", "peak cone [degC]",
                                          "final ring [degC]"], drows), data=[ddata]))
    items.append(_mu_of_temperature(ps, out, summary, duty, pd, plt))
    if ps.synchronizer.area() is not None:       # the law's cone loads per area need the friction area
        items.append(_friction_laws(ps, out, summary, pd, plt))
    else:
        summary.setdefault("skipped", []).append({
            "item": "heat_friction_laws", "title": "Friction and heat: a friction law against the constant mu",
            "skipped": "the item", "missing": ["synchronizer.friction_area"],
            "reason": "the parameter set has no synchronizer.friction_area"})
    return items


#: The friction-law example: a Stribeck-like rise from mu_cone to mu_static as the speeds meet (values for
#: illustration, marked as such: a ring's measured law replaces them).
STRIBECK_EXAMPLE = {"mu_static": 0.13, "stribeck_speed": 0.5}


def _friction_laws(ps, out, summary, pd, plt):
    """Fig. 5-4's shift under the thesis's constant mu and under a Stribeck-like law: mu, the gap and the
    friction power over time, the stick check at sync."""
    from ..api import simulate_shift

    base = simulate_shift(**FIG54, params=ps, n_points=600)
    law = simulate_shift(**FIG54, params=ps, n_points=600, friction_law="stribeck",
                         friction_parameters=STRIBECK_EXAMPLE)
    lb, ll = base.cone_loads(), law.cone_loads()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for r, label, style in ((base, f"constant mu = {base.inputs['mu_cone']:g}", "-"),
                            (law, "Stribeck: 0.10 -> 0.13 at rest, v_s = 0.5 m/s (assumed)", "--")):
        mu = r.mu_trace if r.mu_trace is not None else [r.inputs["mu_cone"]] * len(r.time)
        ax1.plot(r.time * 1e3, mu, style, label=label)
        ax2.plot(r.time * 1e3, r.omega_gear - r.omega_hub, style, label=label)
    ax1.set_xlabel("time [ms]")
    ax1.set_ylabel("cone friction coefficient mu [-]")
    ax2.set_xlabel("time [ms]")
    ax2.set_ylabel("speed gap w_g - w_h [rad/s]")
    ax1.legend(fontsize=8)
    fig.tight_layout()
    f = save_figure(fig, out, "heat_friction_laws")
    rows = [(name, f"{r.t_sync * 1e3:.3f}", f"{r.energies.cone_friction_energy:.2f}",
             f"{lo['peak_friction_power_w_mm2']:.3f}", f"{lo['peak_surface_temperature_c']:.2f}",
             "-" if r.stick is None else f"{r.stick['hold_torque_nm']:.1f} / {r.stick['static_torque_nm']:.1f}")
            for name, r, lo in (("constant mu", base, lb), ("Stribeck", law, ll))]
    head = ["law", "t_sync [ms]", "cone friction [J]", "peak power [W/mm^2]", "peak surface [degC]",
            "hold / static torque at sync [N*m]"]
    data = write_csv(pd.DataFrame({"time_s": law.time, "mu_stribeck": law.mu_trace,
                                   "gap_stribeck_rad_s": law.omega_gear - law.omega_hub}), out,
                     "heat_friction_laws")
    summary["heat_friction_laws"] = {"t_sync_constant_s": base.t_sync, "t_sync_stribeck_s": law.t_sync,
                                     "stribeck": STRIBECK_EXAMPLE, "stick": law.stick}
    return Item(
        "heat_friction_laws", "Friction and heat: a friction law against the constant mu",
        "Fig. 5-4's shift (1->2, 9000 rpm, 500 rpm deficit, 1500 N) under the thesis's constant mu = 0.10 and "
        f"under the built-in Stribeck-like law mu = 0.10 + (0.13 - 0.10) exp(-(v / 0.5 m/s)^2), v the sliding "
        "speed at the mean cone radius (coefficients for illustration, docs/friction.md). The law has no "
        "closed form: the batched event solver runs it, with the ring's temperature in the state.",
        "The thesis takes mu = 0.10 constant (Table 3).",
        f"t_sync {base.t_sync * 1e3:.3f} ms with constant mu, {law.t_sync * 1e3:.3f} ms with the law; at sync the "
        f"cone must carry {law.stick['hold_torque_nm']:.1f} N*m to keep the speeds together and carries "
        f"{law.stick['static_torque_nm']:.1f} N*m at rest: it "
        + ("holds." if law.stick["holds"] else "slips again."),
        "A coefficient that rises as the speeds meet shortens the end of the shift, where the gap is small; "
        "the static coefficient decides whether the cone holds the speeds together until the sleeve passes.",
        figure=f, table_html=html_table(head, rows), data=[data])


def _mu_of_temperature(ps, out, summary, constant, pd, plt):
    """The duty cycle again with mu falling with the ring's temperature (an assumed slope)."""
    from ..params.materials import Material
    from .duty import run_duty_cycle

    mu0 = float(constant.conditions["mu_cone"])
    mat = Material(name="assumed_mu_of_t", label="mu(T) for illustration", kind="user", mu_dynamic=mu0,
                   mu_temperature_slope=MU_T_SLOPE, mu_reference_temperature=MU_T_REFERENCE_C)
    hot = run_duty_cycle(range(1, len(ps.gearbox.ratios) + 1), DUTY_REPEAT, DUTY_INTERVAL_S, params=ps, material=mat)
    first = [k for k, s_ in enumerate(hot.shifts) if s_ == (2, 1)]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    t_const = [constant.results[(2, 1)].t_sync * 1e3] * len(first)
    t_hot = [hot.conditions["shift_t_sync_s"][k] * 1e3 for k in first]
    ax1.plot(range(1, len(first) + 1), t_const, "o-", label=f"constant mu = {mu0:g}")
    ax1.plot(range(1, len(first) + 1), t_hot, "s-", label=f"mu(T), {MU_T_SLOPE:g}/K (assumed)")
    ax1.set_xlabel("cycle")
    ax1.set_ylabel("2->1 shift t_sync [ms]")
    ax1.legend(fontsize=8)
    ax2.plot(range(1, len(first) + 1), constant.start[first, 0], "o-", label="constant mu")
    ax2.plot(range(1, len(first) + 1), hot.start[first, 0], "s-", label="mu(T)")
    ax2.set_xlabel("cycle")
    ax2.set_ylabel("gear 1 ring at the 2->1 shift's start [degC]")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    f = save_figure(fig, out, "heat_mu_of_temperature")
    data = write_csv(pd.DataFrame({"cycle": range(1, len(first) + 1), "t_sync_constant_mu_s": [t / 1e3 for t in t_const],
                                   "t_sync_mu_of_t_s": [t / 1e3 for t in t_hot],
                                   "ring_start_constant_mu_c": constant.start[first, 0],
                                   "ring_start_mu_of_t_c": hot.start[first, 0]}), out, "heat_mu_of_temperature")
    summary["heat_mu_of_temperature"] = {"slope_per_k": MU_T_SLOPE, "reference_c": MU_T_REFERENCE_C,
                                         "t_sync_2_1_first_last_s": [t_hot[0] / 1e3, t_hot[-1] / 1e3],
                                         "peak_ring_c": hot.peak_ring_temperature_c}
    return Item(
        "heat_mu_of_temperature", "Friction and heat: mu(T) against constant mu over the duty cycle",
        f"The duty cycle above with mu = {mu0:g} {MU_T_SLOPE:+g} (T_ring - {MU_T_REFERENCE_C:g} degC) at each shift's "
        "start. The slope is an assumption for illustration: no published temperature slope for the built-in "
        "materials was found (docs/materials.md). Every shift is solved at its own mu.",
        "The thesis takes mu = 0.10 constant.",
        f"the 2->1 shift takes {t_hot[0]:.2f} ms in the first cycle and {t_hot[-1]:.2f} ms in the last "
        f"(constant mu: {t_const[0]:.2f} ms); gear 1's ring peaks at {hot.peak_ring_temperature_c['gear 1']:.2f} degC "
        f"(constant mu: {constant.peak_ring_temperature_c['gear 1']:.2f} degC).",
        "A warmer ring has less friction, so its shifts take longer; the drags act longer, the cone dissipates "
        "more, and the ring runs warmer still: a feedback the constant mu of the thesis cannot show.",
        figure=f, data=[data])
