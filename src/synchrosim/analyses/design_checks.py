"""Design checks of every shift of a gearbox (thesis Eqs. 5-7 and section 6).

For each shift (adjacent shifts up and down, plus the parameter set's skip
shifts) at the design conditions (upshifts start at the design upshift
engine speed, downshifts at the downshift one; the deficit and the force are
the scenario's unless given) the checks are:

- ``self_locking``: Eq. (5), mu_c <= tan(alpha_c);
- ``blocking_safety``: tau_I < tau_s during synchronization;
- ``full_engagement``: Eq. (7), tau_I > tau_D,g at the target engine speed,
  i.e. the fork force above the minimum of Fig. 6-6;
- ``engine_idle`` (downshifts only): the lowest engine speed before sync
  above ``vehicle.engine_idle_speed`` (an assumption: the thesis gives none).
  Below the threshold force of :mod:`synchrosim.analyses.threshold` the gap
  first grows and the engine falls, possibly far below idle, before the
  speeds meet (thesis 7.2, SEED_NOTES 10);
- ``tire_slip``: the synchronization torque below the torque that makes the
  tires slip (6.1.1);
- ``ring_yield``: the FEA ring stress (Fig. 6-2) below the yield strength;
- ``specific_power``: E_dis / (A t_sync) (Eq. 20) against the fail limit
  ``design.specific_power_max``; it warns above the high end of the literature
  range (``design.specific_power_literature_low``-``_high``, 0.09-0.45 W/mm^2
  in 6.2.1), with the cone friction energy per area.

Each reads PASS, WARN or FAIL with its value, limit, unit and margin (how far
the value is inside the limit, positive when it holds): PASS and WARN are
inside the limit (margin >= 0), FAIL is not.

Checks that need optional data the parameter set does not have are omitted
(see :func:`unavailable_checks`): ``tire_slip`` without
``vehicle.tire_slip_wheel_torque``, ``ring_yield`` without
``synchronizer.ring_stress_per_force`` and ``ring_yield_strength``,
``specific_power`` without a friction area (neither ``synchronizer.friction_area``
nor ``synchronizer.cone_width``; the area is n_cones pi D_m b_w unless
``friction_area`` is given, and the check says which). The set defines
no such limit, so there is nothing to pass or fail; a FAIL would be a
false alarm and a PASS a false assurance.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .. import physics, scenario
from ..errors import InputError, check_scalar
from ..model import RPM, sync_torque_per_force
from ..params import ParameterSet, load_params
from .conditions import check_conditions, condition, design_start, gearbox_shifts  # noqa: F401 (part of this module's API)

__all__ = ["Check", "design_checks", "gearbox_shifts", "checks_table", "checks_to_json", "checks_report",
           "check_conditions", "scenario_warnings", "failing_checks", "grid_warnings", "CHECK_MEANINGS", "minimum_engagement_force_at",
           "unavailable_checks", "validate_shifts", "material_checks", "unavailable_material_checks", "assist_checks", "WARN_FRACTION"]

#: A check warns when the value is within this fraction of its limit.
WARN_FRACTION = 0.10


#: What each check's value and limit are, when it holds, and whether it depends on the shift
#: (``scope`` "synchronizer": the same for every shift, from the geometry, friction and force only).
CHECK_MEANINGS = {
    "self_locking": {
        "scope": "synchronizer", "holds_when": "value < limit",
        "value_means": "cone friction coefficient mu_c [-]",
        "limit_means": "tan(alpha_c) of the cone angle; above it the cone locks (Eq. 5)"},
    "blocking_safety": {
        "scope": "synchronizer", "holds_when": "value < limit",
        "value_means": "index torque tau_I at the fork force [N m] (Eq. 6)",
        "limit_means": "synchronization torque tau_s at the fork force [N m]; above it the ring unblocks early"},
    "full_engagement": {
        "scope": "shift", "holds_when": "value > limit",
        "value_means": "fork force [N]",
        "limit_means": "least fork force for full engagement at the target engine speed [N] (Eq. 7, Fig. 6-6)"},
    "engine_idle": {
        "scope": "shift", "holds_when": "value > limit",
        "value_means": "lowest engine speed before sync [rpm]",
        "limit_means": "engine idle speed [rpm] (vehicle.engine_idle_speed, an assumption)"},
    "tire_slip": {
        "scope": "synchronizer", "holds_when": "value < limit",
        "value_means": "fork force [N]",
        "limit_means": "fork force whose synchronization torque makes the tires slip [N] (6.1.1)"},
    "ring_yield": {
        "scope": "synchronizer", "holds_when": "value < limit",
        "value_means": "FEA blocker-ring stress at the fork force [MPa] (Fig. 6-2)",
        "limit_means": "yield strength of the ring [MPa]"},
    "simulated_engagement": {
        "scope": "shift", "holds_when": "the whole engagement ends engaged",
        "value_means": "t_engaged of the simulated whole engagement [s] (models/engagement.py; NaN: not engaged)",
        "limit_means": "the engagement's horizon [s]; PASS engaged, FAIL clash / hang_up / never synchronizes, "
                       "WARN not engaged within the horizon"},
    "cone_pressure": {
        "scope": "synchronizer", "holds_when": "value < limit",
        "value_means": "mean normal pressure on a cone face at the fork force [MPa] (F / (sin alpha_c pi D_m b))",
        "limit_means": "the friction material's maximum pressure [MPa] (--material)"},
    "friction_energy_per_area": {
        "scope": "shift", "holds_when": "value < limit",
        "value_means": "cone friction energy of the shift per friction area [J/mm^2]",
        "limit_means": "the friction material's maximum friction energy per area and shift [J/mm^2] (--material)"},
    "surface_temperature": {
        "scope": "shift", "holds_when": "value < limit",
        "value_means": "peak surface temperature of the ring in the shift, from the oil's [degC] (bulk plus flash)",
        "limit_means": "the friction material's maximum surface temperature [degC] (--material)"},
    "ring_temperature": {
        "scope": "shift", "holds_when": "value < limit",
        "value_means": "peak bulk temperature of the shift's synchronizer ring over a duty cycle [degC]",
        "limit_means": "the friction material's maximum bulk temperature [degC] (--material)"},
    "assisted_specific_power": {
        "scope": "shift", "holds_when": "value < limit",
        "value_means": "the synchronizer's E_dis / (A t_sync) after the speed control's handover [W/mm^2] (--assist)",
        "limit_means": "design.specific_power_max [W/mm^2]; warns above the literature range"},
    "shift_time": {
        "scope": "shift", "holds_when": "value < limit",
        "value_means": "the whole shift with speed control: ramp-down, speed matching, synchronization, ramp-up [s]",
        "limit_means": "--max-shift-time-ms"},
    "specific_power": {
        "scope": "shift", "holds_when": "value < limit",
        "value_means": "E_dis / (A t_sync) of the shift [W/mm^2] (Eq. 20)",
        "limit_means": "design.specific_power_max [W/mm^2]; warns above the literature range "
                       "(design.specific_power_literature_high)"},
}


@dataclass(frozen=True)
class Check:
    """One design check of one shift."""

    name: str
    shift: str
    status: str          # PASS | WARN | FAIL
    value: float
    limit: float
    unit: str
    margin: float        # limit - value for upper limits, value - limit for lower ones
    detail: str = ""
    extra: dict = None

    def to_dict(self) -> dict:
        d = asdict(self)
        extra = d.pop("extra") or {}
        d.update(CHECK_MEANINGS.get(self.name, {}))
        d.update(extra)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def _upper(name, shift, value, limit, unit, detail="", extra=None, warn=WARN_FRACTION):
    margin = limit - value
    if not math.isfinite(value) or value >= limit:
        status = "FAIL"
    elif value >= (1.0 - warn) * limit:
        status = "WARN"
    else:
        status = "PASS"
    return Check(name, shift, status, float(value), float(limit), unit, float(margin), detail, extra)


def _lower(name, shift, value, limit, unit, detail="", extra=None, warn=WARN_FRACTION):
    margin = value - limit
    if not math.isfinite(value) or value <= limit:
        status = "FAIL"
    elif value <= (1.0 + warn) * limit:
        status = "WARN"
    else:
        status = "PASS"
    return Check(name, shift, status, float(value), float(limit), unit, float(margin), detail, extra)


def unavailable_checks(params) -> dict:
    """The checks the parameter set lacks optional data for: {name: reason}.

    :func:`design_checks` omits these (see the module docstring).
    """
    params = load_params(params)
    syn, veh = params.synchronizer, params.vehicle
    out = {}
    if not veh.tire_slip_wheel_torque:
        out["tire_slip"] = "the parameter set has no vehicle.tire_slip_wheel_torque"
    missing = [k for k in ("ring_stress_per_force", "ring_yield_strength") if not getattr(syn, k)]
    if missing:
        out["ring_yield"] = "the parameter set has no " + " / ".join(f"synchronizer.{k}" for k in missing)
    if syn.area() is None:
        out["specific_power"] = ("the parameter set has no synchronizer.friction_area and no "
                                 "synchronizer.cone_width (for A = n_cones pi D_m b_w)")
    return out


def validate_shifts(shifts, n):
    if isinstance(shifts, (str, bytes)):
        raise InputError(f"shifts must be a list of (from, to) pairs of gears, got {shifts!r}")
    try:
        shifts = list(shifts)
    except TypeError:
        raise InputError(f"shifts must be a list of (from, to) pairs of gears, got {shifts!r}") from None
    out = []
    for s in shifts:
        if isinstance(s, (str, bytes)) or not hasattr(s, "__len__") or len(s) != 2:
            raise InputError(f"shifts: each shift must be a (from, to) pair of gears, got {s!r}")
        pair = []
        for g in s:
            if isinstance(g, bool) or not isinstance(g, (int, np.integer)):
                raise InputError(f"shifts: gears must be integers, got {g!r} in {s!r}")
            pair.append(int(g))
        a, b = pair
        if not (1 <= a <= n and 1 <= b <= n) or a == b:
            raise InputError(f"shift {a}->{b}: gears must be different and in [1, {n}]")
        out.append((a, b))
    if not out:
        raise InputError("shifts is empty: give at least one (from, to) pair")
    return out


def minimum_engagement_force_at(params: ParameterSet, gear: int, target_engine_speed):
    """Minimum fork force for full engagement (Eq. 7, Fig. 6-6) into ``gear``. [N]

    ``target_engine_speed`` [rad/s] is the engine speed once in that gear;
    the gear speed is w_E / r and the drag is reflected as the parameter set says.
    """
    veh, syn = params.vehicle, params.synchronizer
    if syn.flank_angle is None or syn.mu_flank is None:
        raise InputError("the synchronizer has no flank_angle / mu_flank: index torque (Eq. 6) is unknown")
    r = params.gearbox.ratio(gear)
    drag = physics.reflected_engine_drag(np.asarray(target_engine_speed) / r, veh.engine_coulomb_drag,
                                         veh.engine_viscous_drag, r, veh.engine_drag_reflection)
    return physics.minimum_engagement_force(drag, syn.sleeve_radius, syn.flank_angle, syn.mu_flank)


def simulated_engagement_checks(params, shifts, starts, delta_rpm, force, mu, horizon_s=1.0) -> list:
    """The whole engagement of every shift at the design conditions (:func:`synchrosim.simulate_engagement`,
    the built-in engagement design), as checks: PASS engaged, FAIL clash / hang_up / never
    synchronizes, WARN not engaged within ``horizon_s``; the value is t_engaged [s]."""
    from ..engagement import simulate_engagement

    out = []
    for (a, b), w in zip(shifts, starts):
        r = simulate_engagement(a, b, engine_rpm=w / RPM, delta_rpm=delta_rpm, fork_force_n=force, mu_cone=mu,
                                params=params, horizon_s=horizon_s, traces=False)
        status = ("PASS" if r.status == "engaged" else
                  "WARN" if r.status == "not_engaged_within_horizon" else "FAIL")
        t = r.t_engaged_s if r.t_engaged_s is not None else math.nan
        out.append(Check("simulated_engagement", f"{a}->{b}", status, t, horizon_s, "s",
                         horizon_s - t if math.isfinite(t) else math.nan,
                         f"{r.status}: {r.reason}" + (f"; t_sync {r.t_sync_s * 1e3:.1f} ms" if r.t_sync_s else ""),
                         {"engagement_status": r.status, "t_sync_s": r.t_sync_s,
                          "phases": [p["name"] for p in r.phases]}))
    return out


def unavailable_material_checks(material) -> dict:
    """The material checks a material gives no limit for: {name: reason} (:func:`material_checks` omits
    them)."""
    limits = {"cone_pressure": material.max_pressure, "friction_energy_per_area": material.max_specific_energy,
              "surface_temperature": material.max_surface_temperature,
              "ring_temperature": material.max_bulk_temperature}
    return {k: f"the material {material.name!r} gives no limit for it" for k, v in limits.items() if v is None}


def material_checks(params, shifts, starts, delta_rpm, force, mu, material, duty_repeat=20,
                    duty_interval_s=2.0) -> tuple:
    """The checks of a friction material's limits on every shift: ``cone_pressure``,
    ``friction_energy_per_area``, ``surface_temperature`` (the shift from the oil's temperature) and
    ``ring_temperature`` (the peak over a duty cycle of every gear up and back, ``duty_repeat`` times, a
    shift every ``duty_interval_s``). Returns (checks, {name: why not checked}) for the limits the material
    does not give."""
    from ..cone_loads import shift_loads, thermal_for
    from ..params.materials import load_material

    mat = load_material(material)
    duty_repeat = int(check_scalar("duty_repeat", duty_repeat, lo=1, hi=100_000, integer=True))
    duty_interval_s = check_scalar("duty_interval_s", duty_interval_s, lo=0.0, lo_open=True, unit="s")
    th = thermal_for(mat)
    syn = params.synchronizer
    area = syn.area()
    if area is None:
        raise InputError("--material: the material checks need a friction area (synchronizer.cone_width or "
                         "friction_area), which the parameter set lacks")
    left_out = unavailable_material_checks(mat)
    who = f"{mat.name} ({mat.kind} values)"
    checks = []
    peaks = {}
    if mat.max_bulk_temperature is not None:
        from .duty import ShiftDoesNotSynchronize, run_duty_cycle

        try:
            duty = run_duty_cycle(range(1, params.gearbox.n_gears + 1), duty_repeat, duty_interval_s, params=params,
                                  fork_force_n=force, delta_rpm=delta_rpm, mu_cone=mu, material=mat)
            peaks = duty.peak_ring_temperature_c
        except ShiftDoesNotSynchronize as e:
            peaks = {"error": str(e)}         # the design fails the check: FAIL rows
        except InputError as e:
            text = str(e)                     # a bad duty option: the user's mistake, named as given
            raise InputError("duty_" + text if text.startswith(("interval_s", "repeat")) else text) from None
    for k, (a, b) in enumerate(shifts):
        label = f"{a}->{b}"
        r = _api().simulate_shift(a, b, engine_rpm=starts[k] / RPM, delta_rpm=delta_rpm, fork_force_n=force,
                                  mu_cone=mu, params=params, traces=True)
        loads = shift_loads(r, th)
        synced = r.status == "synced"
        if mat.max_pressure is not None:
            p = loads["max_cone_pressure_mpa"]
            checks.append(_upper("cone_pressure", label, p, mat.max_pressure / 1e6, "MPa",
                                 f"{p:.3g} MPa on each cone face at {force:g} N against {who}'s "
                                 f"{mat.max_pressure / 1e6:g} MPa"))
        if mat.max_specific_energy is not None:
            e = loads["friction_energy_per_area_j_mm2"] if synced else math.nan
            checks.append(_upper("friction_energy_per_area", label, e, mat.max_specific_energy / 1e6, "J/mm^2",
                                 f"{e:.4g} J/mm^2 of cone friction against {who}'s {mat.max_specific_energy / 1e6:g} "
                                 f"J/mm^2" if synced else f"the shift does not synchronize ({r.status})"))
        if mat.max_surface_temperature is not None:
            t = loads["peak_surface_temperature_c"] if synced else math.nan
            checks.append(_upper("surface_temperature", label, t, mat.max_surface_temperature, "degC",
                                 f"peak surface {t:.1f} degC from oil at {th['oil_temperature']:g} degC (bulk plus "
                                 f"flash, {mat.name}'s lining) against {mat.max_surface_temperature:g} degC"
                                 if synced else f"the shift does not synchronize ({r.status})"))
        if mat.max_bulk_temperature is not None:
            t = float(peaks.get(f"gear {b}", math.nan))
            detail = (f"peak bulk ring temperature of gear {b}'s synchronizer over a duty cycle of every gear up and "
                      f"back x{duty_repeat}, a shift every {duty_interval_s:g} s: {t:.1f} degC against "
                      f"{mat.max_bulk_temperature:g} degC" if "error" not in peaks else
                      f"no duty cycle: {peaks['error']}")
            checks.append(_upper("ring_temperature", label, t, mat.max_bulk_temperature, "degC", detail,
                                 extra={"duty_repeat": duty_repeat, "duty_interval_s": duty_interval_s}))
    return checks, left_out


def _api():
    from .. import api

    return api


def design_checks(params=None, *, fork_force_n=None, mu_cone=None, delta_rpm=None, shifts=None, simulate=False,
                  material=None, duty_repeat=20, duty_interval_s=2.0, assist=None):
    """Run every design check on every shift; return a list of :class:`Check`.

    Parameters
    ----------
    params : str, path or ParameterSet, optional
    fork_force_n : float, optional
        Fork force [N] (default: the parameter set's scenario).
    mu_cone : float, optional
        Cone friction coefficient [-] (default: the synchronizer's).
    delta_rpm : float, optional
        Speed deficit for the specific-power check [rpm] (default: scenario).
    shifts : list of (from, to), optional
        Pairs of integer gears. Default: :func:`gearbox_shifts`.
    simulate : bool
        Add the simulated whole engagement of every shift beside the static checks
        (:func:`simulated_engagement_checks`; check name ``simulated_engagement``).
    material : str, path or Material, optional
        A friction material (:func:`synchrosim.params.load_material`): add the checks of its limits
        (:func:`material_checks`; those it gives no limit for are omitted).
    duty_repeat, duty_interval_s : int, float
        The duty cycle of the ``ring_temperature`` check (default 20 cycles, a shift every 2 s).
    assist : dict, optional
        The clutchless shift with speed control: ``source`` ("motor" | "engine") and optionally
        ``assist_torque_nm``, ``handover_rpm``, ``assist_file``, ``max_shift_time_s``: add every shift with
        the source matching its whole speed change first (:func:`assist_checks`: ``assisted_specific_power``,
        and ``shift_time`` with a maximum).

    Checks the parameter set has no data for are omitted (module docstring,
    :func:`unavailable_checks`). Raises :class:`InputError` for bad inputs and
    when a shift is invalid at the design conditions.

    Examples
    --------
    >>> checks = design_checks(mu_cone=0.12)
    >>> [c.status for c in checks if c.name == "self_locking"][:1]
    ['FAIL']
    """
    params = load_params(params)
    syn, veh, des = params.synchronizer, params.vehicle, params.design
    if material is not None:
        from ..params.materials import material_and_mu

        material, mu_cone = material_and_mu(material, mu_cone)   # its friction, as shift --material takes it
    force = params.scenario.fork_force if fork_force_n is None else condition("fork_force_n", fork_force_n)
    mu = syn.mu_cone if mu_cone is None else condition("mu_cone", mu_cone)
    delta = params.scenario.speed_deficit / RPM if delta_rpm is None else condition("delta_rpm", delta_rpm)
    n = params.gearbox.n_gears
    shifts = gearbox_shifts(params) if shifts is None else validate_shifts(shifts, n)
    skip = unavailable_checks(params)

    tan_a = math.tan(syn.cone_angle)
    per_n = float(sync_torque_per_force(params, mu_cone=mu))
    tau_s = per_n * force
    has_flank = syn.flank_angle is not None and syn.mu_flank is not None
    tau_i = float(physics.index_torque(force, syn.sleeve_radius, syn.flank_angle, syn.mu_flank)) if has_flank \
        else math.nan

    # the specific power of every shift at the design conditions, in one batch
    starts = [design_start(params, a, b) for a, b in shifts]
    batch = _solve_shifts(params, shifts, starts, delta, force, mu)
    area = syn.area()
    area_mm2 = area * 1e6 if area is not None else math.nan
    bad = [k for k, row in enumerate(batch) if row["status"] == "invalid"]
    if len(bad):
        k = bad[0]
        raise InputError(f"shift {shifts[k][0]}->{shifts[k][1]} at the design conditions: {batch[k]['error']}")

    checks = []
    for k, (a, b) in enumerate(shifts):
        label = f"{a}->{b}"
        w_start = starts[k]
        target = w_start * params.gearbox.ratio(b) / params.gearbox.ratio(a)
        checks.append(_upper("self_locking", label, mu, tan_a, "-",
                             f"Eq. 5: mu_c = {mu:g} must not exceed tan({math.degrees(syn.cone_angle):g} deg) "
                             f"= {tan_a:.4f}", warn=0.05))
        checks.append(_upper("blocking_safety", label, tau_i, tau_s, "N*m",
                             f"index torque tau_I = {tau_i:.1f} N m must stay below the synchronization "
                             f"torque tau_s = {tau_s:.1f} N m at {force:g} N"))
        f_min = float(minimum_engagement_force_at(params, b, target)) if has_flank else math.nan
        checks.append(_lower("full_engagement", label, force, f_min, "N",
                             f"Eq. 7: tau_I > tau_D,g at the target engine speed {target / RPM:.0f} rpm "
                             f"needs at least {f_min:.0f} N", extra={"target_engine_rpm": target / RPM}))
        if b < a:
            checks.append(_engine_idle_check(params, label, a, b, w_start, delta, force, mu, batch[k]))
        if "tire_slip" not in skip:
            hub_limit = float(physics.tire_slip_hub_torque(veh.tire_slip_wheel_torque, veh.final_drive_ratio))
            f_slip = hub_limit / per_n
            checks.append(_upper("tire_slip", label, force, f_slip, "N",
                                 f"tau_s = {tau_s:.1f} N m against {hub_limit:.1f} N m at the synchronizer "
                                 f"({veh.tire_slip_wheel_torque:g} N m at the wheels)",
                                 extra={"sync_torque_nm": tau_s, "sync_torque_limit_nm": hub_limit}))
        if "ring_yield" not in skip:
            stress = float(physics.ring_stress(force, syn.ring_stress_per_force)) / 1e6
            f_yield = float(physics.ring_yield_force(syn.ring_yield_strength, syn.ring_stress_per_force))
            checks.append(_upper("ring_yield", label, stress, syn.ring_yield_strength / 1e6, "MPa",
                                 f"FEA stress {stress:.2f} MPa at {force:g} N; the ring yields at "
                                 f"{f_yield / 1e3:.2f} kN ({f_yield * per_n:.1f} N m)",
                                 extra={"yield_force_n": f_yield}))
        if "specific_power" in skip:
            continue
        row = batch[k]
        sp = float(row["specific_power_w_mm2"])
        cone_e = float(row["cone_friction_energy_j"]) / area_mm2 if row["status"] == "synced" else math.nan
        lit_lo, lit_hi = des.specific_power_literature_low, des.specific_power_literature_high
        sp_max = des.specific_power_max
        if row["status"] == "synced" and float(row["t_sync_s"]) == 0.0:
            # no speed deficit: synchronized at once, nothing dissipated (Eq. 20 is 0/0)
            sp, cone_e = 0.0, 0.0
            status_sp = "PASS"
            detail = (f"no speed deficit at {w_start / RPM:.0f} rpm: the shift is synchronized at once and "
                      f"dissipates nothing (0 W/mm^2); {_area_text(syn)}")
        elif row["status"] != "synced" or not math.isfinite(sp):
            detail = f"the shift does not synchronize ({row['status']}): no specific power"
            status_sp = "FAIL"
        else:
            status_sp = "PASS" if sp <= lit_hi else ("WARN" if sp <= sp_max else "FAIL")
            where = {"PASS": "within", "WARN": "above", "FAIL": "above"}[status_sp] if sp >= lit_lo else "below"
            detail = (f"E_dis/(A t_sync) at {w_start / RPM:.0f} rpm, deficit {delta:g} rpm: {sp:.3g} W/mm^2, "
                      f"{where} the literature range {lit_lo:g}-{lit_hi:g} W/mm^2 (warns above {lit_hi:g}); "
                      f"fails above {sp_max:g} W/mm^2; cone friction energy {cone_e:.4g} J/mm^2; "
                      f"{_area_text(syn)}")
        checks.append(Check("specific_power", label, status_sp, sp, sp_max, "W/mm^2", sp_max - sp, detail,
                            {"literature_range_w_mm2": [lit_lo, lit_hi], "warn_above": lit_hi,
                             "t_sync_s": float(row["t_sync_s"]),
                             "cone_friction_energy_per_area_j_mm2": cone_e,
                             "cone_specific_power_w_mm2": float(row["cone_specific_power_w_mm2"]),
                             "friction_area_mm2": area_mm2, "friction_area_source": syn.friction_area_source}))
    if simulate:
        if not has_flank:
            raise InputError("simulate = True: the whole engagement needs the ring chamfer (synchronizer.flank_angle "
                             "and mu_flank), which the parameter set lacks")
        checks += simulated_engagement_checks(params, shifts, starts, delta, force, mu)
    if material is not None:
        checks += material_checks(params, shifts, starts, delta, force, mu, material, duty_repeat, duty_interval_s)[0]
    if assist is not None:
        opts = dict(assist)
        source = opts.pop("source", "motor")
        opts = {k: v for k, v in opts.items() if v is not None}
        checks += assist_checks(params, shifts, starts, force, source, mu_cone=mu, **opts)
    return checks


def assist_checks(params, shifts, starts, force, assist, *, max_shift_time_s=None, **options) -> list:
    """Every shift with the assist, from its design start speed over its whole speed change, as design checks:
    ``assisted_specific_power`` (the synchronizer's E_dis / (A t_sync) after the handover, against the
    specific-power limits: PASS within the literature range, WARN above it, FAIL above
    ``design.specific_power_max`` or unsynchronized) and, with ``max_shift_time_s``, ``shift_time`` (the
    whole shift's time against it)."""
    from .assist_map import default_handover, default_torque, solve_assisted_rows

    a = np.array([s[0] for s in shifts])
    b = np.array([s[1] for s in shifts])
    rpm = np.asarray(starts, dtype=float) / RPM
    torque = options.pop("assist_torque_nm", None)
    handover = options.pop("handover_rpm", None)
    res = solve_assisted_rows(params, a, b, rpm, force,
                              default_torque(assist, options.get("assist_file")) if torque is None else torque,
                              default_handover(options.get("assist_file")) if handover is None else handover,
                              assist=assist, **options)
    des = params.design
    out = []
    for k, (x, y) in enumerate(shifts):
        label = f"{x}->{y}"
        sp = float(res["specific_power_w_mm2"][k])
        extra = {("shift_status" if key == "status" else key): (float(v[k]) if key != "status" else str(v[k]))
                 for key, v in res.items()}
        if res["status"][k] != "synced":
            out.append(Check("assisted_specific_power", label, "FAIL", math.nan, des.specific_power_max, "W/mm^2",
                             math.nan, f"with the {assist}, the shift does not synchronize ({res['status'][k]})",
                             extra))
        else:
            status = ("PASS" if sp <= des.specific_power_literature_high else
                      "WARN" if sp <= des.specific_power_max else "FAIL")
            out.append(Check("assisted_specific_power", label, status, sp, des.specific_power_max, "W/mm^2",
                             des.specific_power_max - sp,
                             f"with the {assist} matching {rpm[k]:.0f} rpm's shift to a residual of "
                             f"{extra['residual_rpm_at_handover']:.0f} rpm: the synchronizer takes "
                             f"{extra['t_sync_s'] * 1e3:.1f} ms at {sp:.3g} W/mm^2 (warns above "
                             f"{des.specific_power_literature_high:g}); whole shift "
                             f"{extra['t_total_s'] * 1e3:.0f} ms", extra))
        if max_shift_time_s is not None:
            t = float(res["t_total_s"][k])
            out.append(_upper("shift_time", label, t if math.isfinite(t) else math.nan, max_shift_time_s, "s",
                              f"ramp-down, speed matching, synchronization and ramp-up with the {assist}: "
                              f"{t * 1e3:.0f} ms against {max_shift_time_s * 1e3:.0f} ms", extra))
    return out


def _solve_shifts(params, shifts, starts, delta, force, mu) -> list:
    """Each shift at the design conditions, solved as :func:`synchrosim.api.solve_batch` solves it
    (horizon 10 s): one dict per shift of its result columns, ``status`` by name.

    Through :func:`synchrosim.api.solve_arrays` on plain arrays, without building a DataFrame: the
    checks of one shift (``synchrosim shift``) need no pandas, and a few rows no compiled kernel.
    """
    from ..api import solve_arrays
    from ..status import STATUS_NAMES

    n = len(shifts)
    cols = {"shift_from": np.array([float(a) for a, _ in shifts]), "shift_to": np.array([float(b) for _, b in shifts]),
            "engine_rpm": np.array(starts, dtype=float) / RPM, "delta_rpm": np.full(n, float(delta)),
            "fork_force_n": np.full(n, float(force)), "mu_cone": np.full(n, float(mu))}
    res = solve_arrays(cols, horizon_s=10.0, params=params)
    rows = [{k: v[i] for k, v in res.items()} for i in range(n)]
    for row in rows:
        row["status"] = STATUS_NAMES[row["status"]]
    return rows


def _engine_idle_check(params, label, a, b, w_start, delta, force, mu, row):
    """The lowest engine speed of a downshift against the idle speed (thesis 7.2)."""
    from .threshold import threshold_force

    idle = params.vehicle.engine_idle_speed / RPM
    rpm_min = float(row["engine_rpm_min"])
    f_star = float(threshold_force(a, b, engine_rpm=w_start / RPM, delta_rpm=delta, mu_cone=mu, params=params))
    side = "below" if force < f_star else "above"
    detail = (f"lowest engine speed before sync at {w_start / RPM:.0f} rpm, deficit {delta:g} rpm, {force:g} N: "
              f"{rpm_min:.0f} rpm; it must stay above the idle speed {idle:.0f} rpm (vehicle.engine_idle_speed, "
              f"an assumption). The force is {side} the threshold {f_star:.0f} N below which the speed gap "
              f"first grows (torque balance at t = 0)")
    if row["status"] != "synced":
        detail += f"; the shift does not synchronize ({row['status']})"
    return _lower("engine_idle", label, rpm_min, idle, "rpm", detail,
                  extra={"threshold_force_n": f_star, "shift_status": str(row["status"])})


def checks_to_json(checks, **context) -> dict:
    return {**context, "checks": [c.to_dict() for c in checks]}


def checks_table(checks) -> str:
    """A readable table of checks."""
    lines = [f"{'shift':<6} {'check':<16} {'status':<6} {'value':>11} {'limit':>11} {'margin':>11}  unit"]
    for c in checks:
        def f(x):
            return "-" if not math.isfinite(x) else f"{x:.4g}"
        lines.append(f"{c.shift:<6} {c.name:<16} {c.status:<6} {f(c.value):>11} {f(c.limit):>11} "
                     f"{f(c.margin):>11}  {c.unit}")
    counts = {s: sum(c.status == s for c in checks) for s in ("PASS", "WARN", "FAIL")}
    lines.append(f"\n{counts['PASS']} PASS, {counts['WARN']} WARN, {counts['FAIL']} FAIL")
    return "\n".join(lines)


def _area_text(syn, n_cones=None, cone_diameter=None) -> str:
    """The friction area and where it comes from, for messages."""
    area = syn.area(n_cones, cone_diameter)
    if area is None:
        return "no friction area (no synchronizer.friction_area or cone_width)"
    if syn.friction_area_source == "explicit":
        return f"friction area A = {area * 1e6:.5g} mm^2 (synchronizer.friction_area, given explicitly)"
    n = syn.n_cones if n_cones is None else n_cones
    d = syn.cone_diameter if cone_diameter is None else cone_diameter
    return (f"friction area A = {area * 1e6:.5g} mm^2 from the geometry: n_cones pi D_m b_w = "
            f"{n:g} x pi x {d * 1e3:g} mm x {syn.cone_width * 1e3:.4g} mm")


def _shared(checks) -> list:
    """Names of the checks that are the same for every shift (scope "synchronizer" and equal values)."""
    out = []
    for name, info in CHECK_MEANINGS.items():
        found = [c for c in checks if c.name == name]
        if len(found) > 1 and info["scope"] == "synchronizer" and len(
                {(c.status, repr(c.value), repr(c.limit), c.unit) for c in found}) == 1:
            out.append(name)
    return out


def checks_report(checks, conditions=None) -> str:
    """The checks as ``synchrosim check`` prints them.

    The conditions first; then the checks that do not depend on the shift
    (self-locking, blocking safety, tire slip, ring yield), once; then the
    per-shift checks; then what value and limit mean for each check.
    """
    def f(x):
        return "-" if not math.isfinite(x) else f"{x:.4g}"

    lines = []
    if conditions:
        c = conditions
        src = c.get("given", {})
        lines.append("conditions of the checks")
        lines.append(f"  upshifts start at        {c['upshift_engine_rpm']:g} rpm engine speed "
                     f"(design.upshift_engine_speed)")
        lines.append(f"  downshifts start at      {c['downshift_engine_rpm']:g} rpm engine speed "
                     f"(design.downshift_engine_speed)")
        lines.append(f"  speed deficit            {c['delta_rpm']:g} rpm ({src.get('delta_rpm', '')})")
        lines.append(f"  fork force               {c['fork_force_n']:g} N ({src.get('fork_force_n', '')})")
        lines.append(f"  cone friction mu_c       {c['mu_cone']:g} ({src.get('mu_cone', '')})")
        lines.append(f"  cones                    {c['n_cones']} x {c['cone_diameter_mm']:g} mm mean diameter, "
                     f"{c['cone_angle_deg']:g} deg")
        if c["friction_area_mm2"] is None:
            lines.append("  friction area            none (no friction_area or cone_width)")
        elif c["friction_area_source"] == "explicit":
            lines.append(f"  friction area            {c['friction_area_mm2']:.5g} mm^2 "
                         f"(synchronizer.friction_area, given explicitly)")
        else:
            lines.append(f"  friction area            {c['friction_area_mm2']:.5g} mm^2 from the geometry "
                         f"(n_cones pi D_m b_w, b_w = {c['cone_width_mm']:.4g} mm)")
        if c.get("engine_idle_rpm") is not None:
            lines.append(f"  engine idle speed        {c['engine_idle_rpm']:g} rpm (vehicle.engine_idle_speed, "
                         f"an assumption)")
        lines.append("  each shift's target engine speed is its start speed times r_to / r_from")
        lines.append("")
    head = f"{'check':<16} {'status':<6} {'value':>11} {'limit':>11} {'margin':>11}  unit"
    shared = _shared(checks)
    if shared:
        lines.append("checks that do not depend on the shift (the same for every shift):")
        lines.append(head)
        for name in shared:
            c = next(c for c in checks if c.name == name)
            lines.append(f"{c.name:<16} {c.status:<6} {f(c.value):>11} {f(c.limit):>11} {f(c.margin):>11}  {c.unit}")
        for name in shared:
            c = next(c for c in checks if c.name == name)
            if c.detail:
                lines.append(f"  {c.name}: {c.detail}")
        lines.append("")
    rest = [c for c in checks if c.name not in shared]
    if rest:
        lines.append("checks of each shift:")
        lines.append(f"{'shift':<6} {head}")
        for c in rest:
            lines.append(f"{c.shift:<6} {c.name:<16} {c.status:<6} {f(c.value):>11} {f(c.limit):>11} "
                         f"{f(c.margin):>11}  {c.unit}")
        lines.append("")
    lines.append("what value and limit mean (PASS and WARN hold the limit, FAIL does not; "
                 "margin > 0 is inside the limit):")
    for name in dict.fromkeys(c.name for c in checks):
        info = CHECK_MEANINGS.get(name)
        if info:
            lines.append(f"  {name:<16} value: {info['value_means']}; limit: {info['limit_means']}; "
                         f"holds when {info['holds_when']}")
    shown = [c for c in checks if c.name not in shared] + [next(c for c in checks if c.name == n) for n in shared]
    counts = {s: sum(c.status == s for c in shown) for s in ("PASS", "WARN", "FAIL")}
    n_shifts = len(dict.fromkeys(c.shift for c in checks))
    lines.append(f"\n{counts['PASS']} PASS, {counts['WARN']} WARN, {counts['FAIL']} FAIL "
                 f"({n_shifts} shift(s); the checks that do not depend on the shift counted once)")
    return "\n".join(lines)


def scenario_warnings(params=None, *, shift_from=None, shift_to=None, engine_rpm=None, delta_rpm=None,
                      fork_force_n=None, mu_cone=None, cone_diameter_mm=None, n_cones=None) -> list:
    """The design checks that fail for one shift's inputs, one sentence each (empty: none fails).

    Runs :func:`design_checks` for the shift ``shift_from -> shift_to``
    starting at ``engine_rpm`` with the given deficit, force, mu_c and cone
    geometry (each defaults to the parameter set's), e.g. ``mu_cone=2``
    breaks self-locking (Eq. 5). For ``synchrosim shift`` and ``sweep``.
    Inputs are in boundary units (rpm, N, mm); bad ones raise :class:`InputError`.

    Examples
    --------
    >>> scenario_warnings(mu_cone=2.0)[0][:40]
    'self_locking FAILS for these inputs: Eq.'
    """
    return [f"{c.name} FAILS for these inputs: {c.detail}"
            for c in failing_checks(params, shift_from=shift_from, shift_to=shift_to, engine_rpm=engine_rpm,
                                    delta_rpm=delta_rpm, fork_force_n=fork_force_n, mu_cone=mu_cone,
                                    cone_diameter_mm=cone_diameter_mm, n_cones=n_cones)]


def failing_checks(params=None, *, shift_from=None, shift_to=None, engine_rpm=None, delta_rpm=None,
                   fork_force_n=None, mu_cone=None, cone_diameter_mm=None, n_cones=None) -> list:
    """The :class:`Check` objects that FAIL for one shift's inputs (see :func:`scenario_warnings`)."""
    from .. import scenario

    params = load_params(params)
    given = {"shift_from": shift_from, "shift_to": shift_to, "engine_rpm": engine_rpm, "delta_rpm": delta_rpm,
             "fork_force_n": fork_force_n, "mu_cone": mu_cone, "cone_diameter_mm": cone_diameter_mm,
             "n_cones": n_cones}
    given = {k: v for k, v in given.items() if v is not None}
    values = scenario.check_values({**scenario.defaults(params), **given}, params)   # the schema's ranges
    si = scenario.to_si(values)
    a, b = int(values["shift_from"]), int(values["shift_to"])
    changes = {}
    for name in ("mu_cone", "cone_diameter_mm", "n_cones"):   # inputs whose default is a synchronizer key
        if name in given:
            i = scenario.get(name)
            changes[i.default.split(".", 1)[1]] = int(si[i.si_name]) if i.integer else si[i.si_name]
    key = "upshift_engine_speed" if b > a else "downshift_engine_speed"
    try:
        ps = params.replace(synchronizer=changes, design={key: si["engine_speed"]})
    except InputError:
        raise
    except Exception as e:   # a ParameterError of the replaced values: name them as inputs
        raise InputError(str(e)) from None
    checks = design_checks(ps, fork_force_n=fork_force_n, delta_rpm=delta_rpm, shifts=[(a, b)])
    return [c for c in checks if c.status == "FAIL"]


#: Varied scenario inputs whose grid corners :func:`grid_warnings` checks (at most this many).
GRID_CORNER_AXES = 4


def grid_warnings(params, base: dict, vary: dict) -> list:
    """Design checks that fail somewhere on a sweep's grid, one sentence per check.

    ``base`` holds the fixed scenario inputs and ``vary`` the swept values (boundary units, by
    scenario input name; other keys, such as a parameter axis like cone_angle, are held at their
    base value). The checks are monotone in each scenario input over the ranges a sweep spans
    (self-locking in mu, ring yield and tire slip in force, ...), so they are evaluated at the
    corners of the first :data:`GRID_CORNER_AXES` varied scenario inputs. A corner that is not a
    valid scenario is skipped: the sweep reports such points as invalid itself.
    """
    from .. import scenario
    from ..errors import SynchrosimError

    # every scenario input but the rise time, which no design check depends on
    names = tuple(n for n in scenario.NAMES if n != "force_rise_ms")
    fixed = {k: v for k, v in base.items() if k in names}
    axes = {k: (min(v), max(v)) for k, v in vary.items() if k in names and len(v)}
    axes = dict(list(axes.items())[:GRID_CORNER_AXES])
    corners = [{}]
    for k, (lo, hi) in axes.items():
        corners = [{**c, k: x} for c in corners for x in ((lo,) if lo == hi else (lo, hi))]
    failing = {}
    for c in corners:
        try:
            checks = failing_checks(params, **{**fixed, **c})
        except SynchrosimError:
            continue
        for check in checks:
            failing.setdefault(check.name, (check, ", ".join(f"{k} = {v:g}" for k, v in c.items())))
    return [f"{check.name} FAILS on this sweep's grid: {check.detail}"
            + (f" (at {where}, a corner of the grid)" if where else "")
            for check, where in failing.values()]
