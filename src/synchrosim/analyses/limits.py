"""Design checks of every shift of a gearbox (thesis Eqs. 5-7 and section 6).

For each shift (adjacent shifts up and down, plus the parameter set's skip
shifts) at the design conditions (upshifts start at the design upshift
engine speed, downshifts at the downshift one; the deficit and the force are
the scenario's unless given) the checks are:

- ``self_locking``: Eq. (5), mu_c <= tan(alpha_c);
- ``blocking_safety``: tau_I < tau_s during synchronization;
- ``full_engagement``: Eq. (7), tau_I > tau_D,g at the target engine speed,
  i.e. the fork force above the minimum of Fig. 6-6;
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
``specific_power`` without ``synchronizer.friction_area``. The set defines
no such limit, so there is nothing to pass or fail; a FAIL would be a
false alarm and a PASS a false assurance.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .. import physics
from ..errors import InputError, check_scalar
from ..model import RPM, sync_torque_per_force
from ..params import ParameterSet, load_params

__all__ = ["Check", "design_checks", "gearbox_shifts", "checks_table", "checks_to_json",
           "minimum_engagement_force_at", "unavailable_checks", "WARN_FRACTION"]

#: A check warns when the value is within this fraction of its limit.
WARN_FRACTION = 0.10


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
        d.update(extra)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def gearbox_shifts(params: ParameterSet):
    """All adjacent shifts up and down, then the listed skip shifts, as (from, to)."""
    n = params.gearbox.n_gears
    shifts = [(g, g + 1) for g in range(1, n)] + [(g + 1, g) for g in range(1, n)]
    for a, b in params.gearbox.skip_shifts:
        if (a, b) not in shifts:
            shifts.append((a, b))
    return shifts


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
    if not syn.friction_area:
        out["specific_power"] = "the parameter set has no synchronizer.friction_area"
    return out


def _validate_shifts(shifts, n):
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


def design_checks(params=None, *, fork_force_n=None, mu_cone=None, delta_rpm=None, shifts=None):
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

    Checks the parameter set has no data for are omitted (module docstring,
    :func:`unavailable_checks`). Raises :class:`InputError` for bad inputs and
    when a shift is invalid at the design conditions.

    Examples
    --------
    >>> checks = design_checks(mu_cone=0.12)
    >>> [c.status for c in checks if c.name == "self_locking"][:1]
    ['FAIL']
    """
    from ..api import solve_batch

    params = load_params(params)
    syn, veh, des = params.synchronizer, params.vehicle, params.design
    force = params.scenario.fork_force if fork_force_n is None else check_scalar(
        "fork_force_n", fork_force_n, lo=0.0, unit="N")
    mu = syn.mu_cone if mu_cone is None else check_scalar("mu_cone", mu_cone, lo=0.0, lo_open=True)
    delta = params.scenario.speed_deficit / RPM if delta_rpm is None else check_scalar(
        "delta_rpm", delta_rpm, lo=0.0, unit="rpm")
    n = params.gearbox.n_gears
    shifts = gearbox_shifts(params) if shifts is None else _validate_shifts(shifts, n)
    skip = unavailable_checks(params)

    tan_a = math.tan(syn.cone_angle)
    per_n = float(sync_torque_per_force(params, mu_cone=mu))
    tau_s = per_n * force
    has_flank = syn.flank_angle is not None and syn.mu_flank is not None
    tau_i = float(physics.index_torque(force, syn.sleeve_radius, syn.flank_angle, syn.mu_flank)) if has_flank \
        else math.nan

    # the specific power of every shift at the design conditions, in one batch
    starts = [des.upshift_engine_speed if b > a else des.downshift_engine_speed for a, b in shifts]
    batch = solve_batch({"shift_from": np.array([a for a, _ in shifts]),
                         "shift_to": np.array([b for _, b in shifts]),
                         "engine_rpm": np.array(starts) / RPM, "delta_rpm": delta,
                         "fork_force_n": force, "mu_cone": mu}, params=params)
    area_mm2 = syn.friction_area * 1e6 if syn.friction_area else math.nan
    bad = batch.index[batch["status"] == "invalid"]
    if len(bad):
        k = bad[0]
        raise InputError(f"shift {shifts[k][0]}->{shifts[k][1]} at the design conditions: {batch.at[k, 'error']}")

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
        row = batch.iloc[k]
        sp = float(row["specific_power_w_mm2"])
        cone_e = float(row["cone_friction_energy_j"]) / area_mm2 if row["status"] == "synced" else math.nan
        lit_lo, lit_hi = des.specific_power_literature_low, des.specific_power_literature_high
        sp_max = des.specific_power_max
        if row["status"] != "synced" or not math.isfinite(sp):
            detail = f"the shift does not synchronize ({row['status']}): no specific power"
            status_sp = "FAIL"
        else:
            status_sp = "PASS" if sp <= lit_hi else ("WARN" if sp <= sp_max else "FAIL")
            where = {"PASS": "within", "WARN": "above", "FAIL": "above"}[status_sp] if sp >= lit_lo else "below"
            detail = (f"E_dis/(A t_sync) at {w_start / RPM:.0f} rpm, deficit {delta:g} rpm: {sp:.3g} W/mm^2, "
                      f"{where} the literature range {lit_lo:g}-{lit_hi:g} W/mm^2 (warns above {lit_hi:g}); "
                      f"fails above {sp_max:g} W/mm^2; cone friction energy {cone_e:.4g} J/mm^2")
        checks.append(Check("specific_power", label, status_sp, sp, sp_max, "W/mm^2", sp_max - sp, detail,
                            {"literature_range_w_mm2": [lit_lo, lit_hi], "warn_above": lit_hi,
                             "t_sync_s": float(row["t_sync_s"]),
                             "cone_friction_energy_per_area_j_mm2": cone_e,
                             "cone_specific_power_w_mm2": float(row["cone_specific_power_w_mm2"])}))
    return checks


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
