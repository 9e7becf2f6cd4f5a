"""General solver for time-varying fork force: scipy ODE integration with events.

Integrates Eqs. (1)-(2) together with the energy integrals (cone friction,
fork loss, engine drag, car drag) as extra states, so the energy balance of
Eq. (20) is an independent check. The run stops at the first of: the speeds
meet (synced), a speed reaches zero (engine stalled or car stopped: the drag
laws hold for forward rotation only), or the horizon.

A tabulated force is linear between its points and held at its last value;
the integration restarts at every table point (up to 200 of them) so that
kinks cost no accuracy; a longer record is integrated in one pass with steps
of at most two samples.
"""

from __future__ import annotations

import math

import numpy as np

from ..status import (ENGINE_STALLS, MEETS_AFTER_HORIZON, NEVER, NOT_WITHIN_HORIZON, SPEEDS_MET, STATUS_NAMES,
                      SYNCED, UNDECIDED_AFTER_HORIZON, VEHICLE_STOPS)

__all__ = ["solve_time_varying"]

#: Up to this many table points the integration restarts at each of them.
_MAX_RESTARTS = 200


def _events(gap0):
    # states: [dw_g, dw_h, E_cone, E_fork, E_Dg, E_Dh]; speeds are w0 + dw
    def gap(t, y, w):
        return gap0 + y[0] - y[1]

    def gear_stop(t, y, w):
        return w[0] + y[0]

    def hub_stop(t, y, w):
        return w[1] + y[1]

    for ev in (gap, gear_stop, hub_stop):
        ev.terminal = True
    gear_stop.direction = -1.0
    hub_stop.direction = -1.0
    return [gap, gear_stop, hub_stop]


def solve_time_varying(force, breakpoints, *, omega_gear0, omega_hub0, gear_inertia, gear_drag_linear,
                       gear_drag_constant, hub_inertia, hub_drag_quadratic, hub_drag_linear,
                       hub_drag_constant, sync_torque_per_force, fork_torque_per_force, horizon,
                       gap0=None, constant_after=None, rtol=1e-12, atol=1e-12, method="DOP853",
                       n_points=400):
    """Integrate one shift with fork force ``force(t)`` [N].

    ``breakpoints`` are times [s] where the force has kinks (table points);
    the integration restarts there. Coefficients are scalars in SI (see
    :class:`synchrosim.model.ShiftCoefficients`); ``gap0`` is w_g0 - w_h0
    (kept exact for tiny deficits). The states are the speed *changes*, so
    the kinetic energies and Eq. (20) keep full precision on short shifts.

    If the force is constant from ``constant_after`` [s] on (a constant force,
    or a table held at its last value), a run that has not synchronized by the
    horizon is classified exactly: integration continues to ``constant_after``
    if needed, then the closed form decides whether the speeds meet later
    (``not_synced_within_horizon``) or never (``never_synchronizes``).
    Otherwise such a run is ``not_synced_within_horizon``.

    Returns a dict with status, reason code, t_sync, t_end, final speeds,
    energies, kinetic energy changes and traces.
    """
    from scipy.integrate import solve_ivp

    jg, jh = gear_inertia, hub_inertia
    ag, bg = gear_drag_linear, gear_drag_constant
    k2, k1, k0 = hub_drag_quadratic, hub_drag_linear, hub_drag_constant
    sp, fp = sync_torque_per_force, fork_torque_per_force
    wg0, wh0 = float(omega_gear0), float(omega_hub0)
    g0 = float(wg0 - wh0) if gap0 is None else float(gap0)
    w_init = (wg0, wh0)

    def rhs(t, y, w):
        f = force(t)
        ts = sp * f
        tf = fp * f
        wg, wh = w[0] + y[0], w[1] + y[1]
        tdg = ag * wg + bg
        tdh = (k2 * wh + k1) * wh + k0
        return [(-ts - tdg) / jg, (ts - tf - tdh) / jh,
                ts * (g0 + y[0] - y[1]), tf * wh, tdg * wg, tdh * wh]

    y0 = np.zeros(6)
    scale = max(abs(wg0), abs(wh0), 1.0)
    atol_vec = np.array([atol * scale, atol * scale, atol, atol, atol, atol])
    if g0 == 0.0:
        return _pack(STATUS_NAMES[SYNCED], SPEEDS_MET, 0.0, 0.0, w_init, y0, [], jg, jh, n_points)
    events = _events(g0)

    def integrate(t_start, t_stop, y, sols):
        inner = sorted({float(b) for b in breakpoints if t_start < b < t_stop})
        max_step = np.inf
        if len(inner) > _MAX_RESTARTS:
            # a long record (e.g. measured at 1 kHz): one pass, steps no longer than two samples
            max_step = 2.0 * float(np.median(np.diff(inner)))
            inner = []
        edges = [t_start, *inner, t_stop]
        for t_a, t_b in zip(edges[:-1], edges[1:]):
            sol = solve_ivp(rhs, (t_a, t_b), y, method=method, rtol=rtol, atol=atol_vec, args=(w_init,),
                            events=events, dense_output=True, max_step=max_step)
            if sol.status == -1:
                raise RuntimeError(f"ODE integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
            sols.append(sol)
            hit = [(te[0], k) for k, te in enumerate(sol.t_events) if te.size]
            if hit:
                te, k = min(hit)
                return float(te), k, sol.sol(te)
            y = sol.y[:, -1]
        return None, None, y

    sols = []
    te, k, y = integrate(0.0, float(horizon), y0, sols)
    if te is not None:
        if k == 0:
            return _pack(STATUS_NAMES[SYNCED], SPEEDS_MET, te, te, w_init, y, sols, jg, jh, n_points)
        return _pack(STATUS_NAMES[NEVER], ENGINE_STALLS if k == 1 else VEHICLE_STOPS, math.nan, te, w_init, y, sols,
                     jg, jh, n_points)
    status, reason = STATUS_NAMES[NOT_WITHIN_HORIZON], UNDECIDED_AFTER_HORIZON
    if constant_after is not None:
        t_c = max(float(horizon), float(constant_after))
        te2, k2_, y2 = integrate(float(horizon), t_c, y, []) if t_c > horizon else (None, None, y)
        if te2 is not None:
            status, reason = ((STATUS_NAMES[NOT_WITHIN_HORIZON], MEETS_AFTER_HORIZON) if k2_ == 0 else
                              (STATUS_NAMES[NEVER], ENGINE_STALLS if k2_ == 1 else VEHICLE_STOPS))
        else:
            from .closed_form import solve_constant_force

            f_c = float(force(t_c))
            wh_c = wh0 + y2[1]
            raw = solve_constant_force(g0 + y2[0] - y2[1], wh_c, ag, bg, jg, sp * f_c, jh, k2, k1, k0,
                                       fp * f_c, np.inf)
            code = int(raw["status"][0])
            later = code in (SYNCED, NOT_WITHIN_HORIZON)     # the closed form's status from there on
            status = STATUS_NAMES[NOT_WITHIN_HORIZON] if later else STATUS_NAMES[NEVER]
            reason = MEETS_AFTER_HORIZON if later else int(raw["reason"][0])
    return _pack(status, reason, math.nan, float(horizon), w_init, y, sols, jg, jh, n_points)


def _pack(status, reason, t_sync, t_end, w_init, y1, sols, jg, jh, n_points):
    wg0, wh0 = w_init
    if sols and t_end > 0:
        times = np.linspace(0.0, t_end, n_points)
        wg = np.empty(n_points)
        wh = np.empty(n_points)
        starts = [s.t[0] for s in sols]
        for i, t in enumerate(times):
            j = max(0, int(np.searchsorted(starts, t, side="right")) - 1)
            val = sols[j].sol(min(t, sols[j].t[-1]))
            wg[i], wh[i] = wg0 + val[0], wh0 + val[1]
    else:
        times, wg, wh = np.array([0.0]), np.array([wg0]), np.array([wh0])
    dwg, dwh = float(y1[0]), float(y1[1])
    wg_min = _gear_speed_min(sols, t_end, wg0, wg0 + dwg)
    if status == STATUS_NAMES[SYNCED] and len(times) > 1:
        wh[-1] = wg[-1]
    return {
        "status": status, "reason": reason, "t_sync": t_sync, "t_end": t_end,
        "omega_gear_end": wg0 + dwg, "omega_hub_end": wh0 + dwh, "omega_gear_min": wg_min,
        "cone_friction_energy": float(y1[2]), "fork_loss_energy": float(y1[3]),
        "engine_drag_energy": float(y1[4]), "car_drag_energy": float(y1[5]),
        "engine_kinetic_change": 0.5 * jg * dwg * (2.0 * wg0 + dwg),
        "car_kinetic_change": 0.5 * jh * dwh * (2.0 * wh0 + dwh),
        "time": times, "omega_gear": wg, "omega_hub": wh,
    }


def _gear_speed_min(sols, t_end, wg_start, wg_end):
    """Lowest gear speed on [0, t_end] from the dense ODE solutions. [rad/s]

    Each integration step is sampled at 8 points of its interpolant; the
    lowest sample is refined by a bounded scalar minimization on it.
    """
    best, where = min(wg_start, wg_end), None
    for j, s in enumerate(sols):
        t = s.t[s.t <= t_end]
        if t.size < 2:
            continue
        grid = (t[:-1, None] + np.diff(t)[:, None] * np.linspace(0.0, 1.0, 9)[None, :]).ravel()
        speeds = wg_start + s.sol(grid)[0]        # the states are the speed changes
        i = int(np.argmin(speeds))
        if speeds[i] < best:
            best, where = float(speeds[i]), (j, grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)])
    if where is not None:
        from scipy.optimize import minimize_scalar

        j, a, b = where
        if b > a:
            r = minimize_scalar(lambda x: float(sols[j].sol(x)[0]), bounds=(a, b), method="bounded",
                                options={"xatol": 1e-12 * max(b, 1e-300)})
            best = min(best, float(r.fun) + wg_start)
    return float(best)
