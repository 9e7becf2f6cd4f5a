"""The clutchless shift with speed control (:mod:`synchrosim.models.assist`): a motor or the engine
matches most of the speed, the synchronizer closes the residual, and the shift's timeline around it.

:func:`simulate_assisted_shift` answers for one shift what :func:`synchrosim.simulate_shift` answers for
the synchronizer alone, with the timeline: the drive torque's ramp-down, the speed matching, the
synchronization, the ramp-up; the residual at the handover; the torque interruption and the driveline's
torque hole. ``simulate_shift(..., assist="motor")`` calls it.
"""

from __future__ import annotations

import math

import numpy as np

from . import scenario
from .errors import InputError
from .result import ShiftEnergies, ShiftResult

__all__ = ["simulate_assisted_shift", "assist_parameters", "ASSIST_KEYS", "full_speed_change_rpm"]

#: The keys the result's ``assist`` dict (and ``to_dict``) adds, units in the names.
ASSIST_KEYS = ("assist", "assist_torque_nm", "handover_rpm", "handover_time_ms", "controller", "assist_in_sync",
               "t_ramp_down_s",
               "t_speed_match_s", "t_sync_s", "t_ramp_up_s", "t_total_s", "torque_interruption_s",
               "residual_rpm_at_handover", "assist_energy_j", "drive_torque_nm", "torque_hole_nms",
               "energy_residual_j")

_RPM = math.pi / 30.0


def full_speed_change_rpm(params, shift_from, shift_to, engine_rpm) -> float:
    """The engine's whole speed change of a shift, |n_E (1 - r_to / r_from)|: what a clutchless shift
    must match, by the synchronizer alone or with a motor. [rpm]"""
    r = params.gearbox
    return abs(engine_rpm * (1.0 - r.ratio(shift_to) / r.ratio(shift_from)))


def assist_parameters(params, c, mu_cone, source, values, *, torque_max=None, handover_rpm=None,
                      handover_time=0.0, controller=None, assist_in_sync=None, area=math.nan):
    """The parameter array (rows of ``c``, :class:`synchrosim.model.ShiftCoefficients`) of the assisted
    shift's model: ``source`` "motor" or "engine"; ``values`` the speed control's
    (:func:`synchrosim.params.assist_set.load_assist`); ``torque_max`` [N m, engine shaft],
    ``handover_rpm`` [rpm of the engine], ``handover_time`` [s] (0: by the residual), ``controller``
    ("pi" | "time_optimal") and ``assist_in_sync`` override the values'."""
    from .models.assist import ENGINE, MOTOR, PI, TIME_OPTIMAL, assisted_shift_model

    model = assisted_shift_model()
    src = values[source]
    ctrl = values["controller"]
    kind = ctrl["kind"] if controller is None else controller
    if kind not in ("pi", "time_optimal"):
        raise InputError(f"controller = {kind!r}; choose one of: pi, time_optimal")
    if kind == "time_optimal" and not src["rate_limit"] > 0.0:
        raise InputError(f"controller = 'time_optimal' brakes the torque at its rate limit, and {source}.rate_limit "
                         f"= 0: give the {source}'s rate limit (N*m/s, e.g. 20000) in the assist file")
    r = np.asarray(c.ratio_to, dtype=float)
    tmax = src["torque_max"] if torque_max is None else np.asarray(torque_max, dtype=float)
    hand = ctrl["handover_rpm"] if handover_rpm is None else np.asarray(handover_rpm, dtype=float) * _RPM
    keep = ctrl["assist_in_sync"] if assist_in_sync is None else bool(assist_in_sync)
    jg = np.asarray(c.gear_inertia, dtype=float)
    wc = 2.0 * math.pi * ctrl["bandwidth"]
    kp = jg * wc
    gap0 = np.asarray(c.gap0, dtype=float)
    lever = np.asarray(c.sync_torque_per_force, dtype=float) / np.asarray(mu_cone, dtype=float)
    P = model.parameter_array(
        gap0=gap0, omega_hub0=c.omega_hub0, gap_sign=np.where(gap0 < 0.0, -1.0, 1.0), gear_inertia=jg,
        gear_drag_linear=c.gear_drag_linear, gear_drag_constant=c.gear_drag_constant, hub_inertia=c.hub_inertia,
        hub_drag_quadratic=c.hub_drag_quadratic, hub_drag_linear=c.hub_drag_linear,
        hub_drag_constant=c.hub_drag_constant, sync_lever=lever, fork_torque_per_force=c.fork_torque_per_force,
        normal_force_per_force=1.0 / math.sin(params.synchronizer.cone_angle), friction_area=area, mu_cone=mu_cone,
        source=MOTOR if source == "motor" else ENGINE, torque_pos=tmax * r,
        torque_neg=(tmax * r) if source == "motor" else 0.0, base_speed=src["base_speed"] / r,
        time_constant=src["time_constant"], rate_limit=src["rate_limit"] * r,
        controller=PI if kind == "pi" else TIME_OPTIMAL, kp=kp, ki=kp * wc / 4.0, sensor_lag=ctrl["sensor_lag"],
        handover_gap=hand / r, handover_time=handover_time, assist_in_sync=1.0 if keep else 0.0, engine_ratio=r)
    def shown(x):
        return float(x) if np.ndim(x) == 0 else x

    return model, P, {"assist": source, "assist_torque_nm": shown(tmax), "handover_rpm": shown(hand / _RPM),
                      "controller": kind, "assist_in_sync": keep}


def simulate_assisted_shift(shift_from=None, shift_to=None, *, assist="motor", assist_torque_nm=None,
                            handover_rpm=None, handover_time_ms=None, controller=None, assist_in_sync=None,
                            engine_rpm=None, delta_rpm=None, fork_force_n=None, mu_cone=None, cone_diameter_mm=None,
                            n_cones=None, horizon_s=10.0, params=None, assist_file=None, traces=True,
                            n_points=400) -> ShiftResult:
    """One clutchless shift with speed control, and what happened.

    Parameters
    ----------
    shift_from, shift_to, engine_rpm, fork_force_n, mu_cone, cone_diameter_mm, n_cones, params, horizon_s
        As :func:`synchrosim.simulate_shift` (the fork force a constant [N], pressing from the handover).
    delta_rpm : float, optional
        The engine speed still to match when the speed control starts [rpm]; default the shift's whole
        change, |n_E (1 - r_to / r_from)| (the clutchless case: the old gear has just opened).
    assist : {"motor", "engine"}
        The torque source on the engine shaft.
    assist_torque_nm : float, optional
        Its torque limit up to its base speed [N m, engine shaft]; default the assist file's.
    handover_rpm : float, optional
        The residual engine speed at which the synchronizer takes over [rpm]; default the file's.
    handover_time_ms : float, optional
        Hand over at this time instead [ms] (the residual is then whatever the speed control left).
    controller : {"pi", "time_optimal"}, optional
    assist_in_sync : bool, optional
        The source keeps its controller during synchronization (True) or hands over at once (False).
    assist_file : path, optional
        A TOML file over the built-in speed-control values (``params/data/phases/assist.toml``).

    Returns
    -------
    ShiftResult
        ``t_sync`` the synchronizer's time (handover to sync); ``assist`` the timeline
        (:data:`ASSIST_KEYS`); traces over the whole run from the start of the speed matching.
    """
    from .params import load_params
    from .user_values import real_input as _real
    from .model import shift_coefficients
    from .params.assist_set import SOURCES, load_assist
    from .solvers import generic

    if assist not in SOURCES:
        raise InputError(f"assist = {assist!r}; choose one of: {', '.join(SOURCES)}")
    params = load_params(params)
    values = load_assist(assist_file)
    d = scenario.defaults(params)
    a = int(_real("shift_from", d["shift_from"] if shift_from is None else shift_from))
    b = int(_real("shift_to", d["shift_to"] if shift_to is None else shift_to))
    rpm = _real("engine_rpm", d["engine_rpm"] if engine_rpm is None else engine_rpm, "rpm")
    given = {"shift_from": a, "shift_to": b, "engine_rpm": rpm, "delta_rpm": delta_rpm,
             "fork_force_n": fork_force_n, "force_rise_ms": 0.0, "mu_cone": mu_cone,
             "cone_diameter_mm": cone_diameter_mm, "n_cones": n_cones}
    vals = {}
    for k, v in given.items():
        if k == "delta_rpm" and v is None:
            n = params.gearbox.n_gears
            if not (1 <= a <= n and 1 <= b <= n and a != b):
                v = d[k]            # the validation names the bad gear
            else:
                v = full_speed_change_rpm(params, a, b, rpm)
        vals[k] = _real(k, d[k] if v is None else v, scenario.get(k).unit) + 0.0
    cols = {k: np.array([v]) for k, v in vals.items()}
    invalid, messages = scenario.validate(cols, params)
    if invalid[0]:
        raise InputError(messages[0])
    for name, v, lo, hi, unit in (("assist_torque_nm", assist_torque_nm, 0.0, 1e5, "N m"),
                                  ("handover_rpm", handover_rpm, 0.0, 1e5, "rpm"),
                                  ("handover_time_ms", handover_time_ms, 0.0, 1e7, "ms")):
        if v is not None:
            x = _real(name, v, unit)
            if not (lo <= x <= hi):
                raise InputError(f"{name} = {x:g} {unit} is outside the allowed range [{lo:g}, {hi:g}] {unit}")
    if handover_rpm is not None and float(handover_rpm) == 0.0 and not (handover_time_ms and handover_time_ms > 0):
        raise InputError("handover_rpm = 0 rpm never hands over (the residual only reaches 0 by crossing it): "
                         "give a residual > 0 rpm, or a handover_time_ms")
    si = scenario.to_si(cols)
    c = shift_coefficients(params, si["shift_from"], si["shift_to"], si["engine_speed"], si["speed_deficit"],
                           si["mu_cone"], si["cone_diameter"], si["n_cones"])
    area = params.synchronizer.area(vals["n_cones"], float(si["cone_diameter"][0]))
    model, P, info = assist_parameters(
        params, c, si["mu_cone"], assist, values, torque_max=assist_torque_nm, handover_rpm=handover_rpm,
        handover_time=0.0 if handover_time_ms is None else float(handover_time_ms) * 1e-3, controller=controller,
        assist_in_sync=assist_in_sync, area=math.nan if area is None else float(area))
    force = float(vals["fork_force_n"])
    run = generic.solve(model, P, force, horizon_s, log_size=8, parallel=False)
    t_end = float(run.t_end[0])
    time = wg = wh = ff = None
    trun = run
    if traces:
        grid = np.linspace(0.0, t_end, int(n_points)) if t_end > 0 else np.zeros(1)
        trun = generic.solve(model, P, force, horizon_s, trace_times=grid, log_size=8, parallel=False)
        tr = trun.traces
        time, wg, wh = grid, tr["omega_gear"][0].copy(), tr["omega_hub"][0].copy()
        ff = np.zeros_like(time)
    fin = {k: float(v[0]) for k, v in run.final.items()}
    log = run.events(0)
    hand = next((e for e in log if e.name in ("handover", "handover_at_time")), None)
    status = str(run.status[0])
    t_h = hand.time if hand is not None else None
    synced = status == "synced"
    t_sync = (t_end - t_h) if synced and t_h is not None else None
    if traces and t_h is not None:
        ff = np.where(time >= t_h, force, 0.0)
    tl = values["timeline"]
    r_to = float(c.ratio_to[0])
    residual = abs(fin["handover_gap_state"]) * r_to / _RPM if t_h is not None else None
    if t_sync is not None:
        interruption = t_h + t_sync        # no drive torque at all: from the old gear's opening to the new one's
        hole = tl["drive_torque"] * (0.5 * tl["ramp_down"] + t_h + t_sync + 0.5 * tl["ramp_up"])
    else:
        interruption = hole = None
    e_dis = fin["cone_friction_energy"] + fin["fork_loss_energy"]
    sp = cone_sp = math.nan
    if t_sync and area:
        sp = e_dis / (area * 1e6 * t_sync)
        cone_sp = fin["cone_friction_energy"] / (area * 1e6 * t_sync)
    energies = ShiftEnergies(
        energy_dissipated=e_dis, cone_friction_energy=fin["cone_friction_energy"],
        fork_loss_energy=fin["fork_loss_energy"], engine_drag_energy=fin["engine_drag_energy"],
        car_drag_energy=fin["car_drag_energy"], engine_kinetic_change=fin["engine_kinetic_change"],
        car_kinetic_change=fin["car_kinetic_change"], specific_power=sp, cone_specific_power=cone_sp)
    info["handover_time_ms"] = float(handover_time_ms) if handover_time_ms else None
    info.update(t_ramp_down_s=tl["ramp_down"], t_speed_match_s=t_h, t_sync_s=t_sync, t_ramp_up_s=tl["ramp_up"],
                t_total_s=(t_end + tl["ramp_down"] + tl["ramp_up"]) if synced else None,
                torque_interruption_s=interruption, residual_rpm_at_handover=residual,
                assist_energy_j=fin["assist_energy"], drive_torque_nm=tl["drive_torque"], torque_hole_nms=hole,
                energy_residual_j=fin["energy_residual"])
    inputs = {k: (int(vals[k]) if scenario.get(k).integer else vals[k]) for k in vals if k != "force_rise_ms"}
    wg_end = fin["omega_gear"]
    wg_min = min(float(c.omega_gear0[0]), wg_end) if wg is None else float(min(np.min(wg), wg_end))
    reason = str(run.reason[0])
    return ShiftResult(status=status, reason=reason, t_sync=t_sync, t_end=t_end, omega_gear_end=wg_end,
                       omega_hub_end=fin["omega_hub"], engine_rpm_end=wg_end * r_to / _RPM,
                       engine_rpm_min=wg_min * r_to / _RPM, energies=energies, inputs=inputs, params=params,
                       solver="batched", time=time, omega_gear=wg, omega_hub=wh, fork_force=ff,
                       friction_area_mm2=None if area is None else float(area) * 1e6,
                       friction_area_source=params.synchronizer.friction_area_source,
                       force_profile={"kind": "step", "fork_force_n": force,
                                      "description": f"{force:g} N from the handover"},
                       assist=info, assist_traces=None if trun is run else {
                           "assist_torque_nm": trun.traces["assist_torque_engine"][0].copy(),
                           "engine_rpm": trun.traces["engine_rpm"][0].copy()})
