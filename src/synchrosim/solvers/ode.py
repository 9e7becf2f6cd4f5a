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

__all__ = ["solve_time_varying"]

#: Up to this many table points the integration restarts at each of them.
_MAX_RESTARTS = 200


def _events():
    def gap(t, y, *a):
        return y[0] - y[1]

    def gear_stop(t, y, *a):
        return y[0]

    def hub_stop(t, y, *a):
        return y[1]

    for ev in (gap, gear_stop, hub_stop):
        ev.terminal = True
    gear_stop.direction = -1.0
    hub_stop.direction = -1.0
    return [gap, gear_stop, hub_stop]


def solve_time_varying(force, breakpoints, *, omega_gear0, omega_hub0, gear_inertia, gear_drag_linear,
                       gear_drag_constant, hub_inertia, hub_drag_quadratic, hub_drag_linear,
                       hub_drag_constant, sync_torque_per_force, fork_torque_per_force, horizon,
                       rtol=1e-12, atol=1e-12, method="DOP853", n_points=400):
    """Integrate one shift with fork force ``force(t)`` [N].

    ``breakpoints`` are times [s] where the force has kinks (table points);
    the integration restarts there. Coefficients are scalars in SI (see
    :class:`synchrosim.model.ShiftCoefficients`). Returns a dict with status,
    reason code, t_sync, t_end, final speeds, energies and traces.
    """
    from scipy.integrate import solve_ivp

    jg, jh = gear_inertia, hub_inertia
    ag, bg = gear_drag_linear, gear_drag_constant
    k2, k1, k0 = hub_drag_quadratic, hub_drag_linear, hub_drag_constant
    sp, fp = sync_torque_per_force, fork_torque_per_force

    def rhs(t, y):
        f = force(t)
        ts = sp * f
        tf = fp * f
        wg, wh = y[0], y[1]
        tdg = ag * wg + bg
        tdh = (k2 * wh + k1) * wh + k0
        return [(-ts - tdg) / jg, (ts - tf - tdh) / jh,
                ts * (wg - wh), tf * wh, tdg * wg, tdh * wh]

    y0 = np.array([omega_gear0, omega_hub0, 0.0, 0.0, 0.0, 0.0])
    scale = max(abs(omega_gear0), abs(omega_hub0), 1.0)
    atol_vec = np.array([atol * scale, atol * scale, atol, atol, atol, atol])
    if omega_gear0 == omega_hub0:
        return _pack("synced", 0, 0.0, 0.0, y0, y0, [np.array([0.0])], [y0[:, None]], [])
    inner = sorted({float(b) for b in breakpoints if 0.0 < b < horizon})
    max_step = np.inf
    if len(inner) > _MAX_RESTARTS:
        # a long record (e.g. measured at 1 kHz): one pass, steps no longer than two samples
        max_step = 2.0 * float(np.median(np.diff(inner)))
        inner = []
    edges = [0.0, *inner, float(horizon)]
    events = _events()
    y = y0
    ts_list, ys_list, sols = [], [], []
    status, reason, t_sync, t_end = "not_synced_within_horizon", 1, math.nan, float(horizon)
    for t_a, t_b in zip(edges[:-1], edges[1:]):
        sol = solve_ivp(rhs, (t_a, t_b), y, method=method, rtol=rtol, atol=atol_vec,
                        events=events, dense_output=True, max_step=max_step)
        if sol.status == -1:
            raise RuntimeError(f"ODE integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
        sols.append(sol)
        ts_list.append(sol.t)
        ys_list.append(sol.y)
        hit = [(te[0], k) for k, te in enumerate(sol.t_events) if te.size]
        if hit:
            te, k = min(hit)
            y = sol.sol(te)
            t_end = float(te)
            if k == 0:
                status, reason, t_sync = "synced", 0, float(te)
                y[1] = y[0]
            else:
                status, reason = "never_synchronizes", 2 if k == 1 else 3
            break
        y = sol.y[:, -1]
    return _pack(status, reason, t_sync, t_end, y0, y, ts_list, ys_list, sols, n_points=n_points)


def _pack(status, reason, t_sync, t_end, y0, y1, ts_list, ys_list, sols, n_points=400):
    if sols and t_end > 0:
        times = np.linspace(0.0, t_end, n_points)
        wg = np.empty(n_points)
        wh = np.empty(n_points)
        starts = [s.t[0] for s in sols]
        for i, t in enumerate(times):
            j = max(0, int(np.searchsorted(starts, t, side="right")) - 1)
            val = sols[j].sol(min(t, sols[j].t[-1]))
            wg[i], wh[i] = val[0], val[1]
    else:
        times, wg, wh = np.array([0.0]), np.array([y0[0]]), np.array([y0[1]])
    return {
        "status": status, "reason": reason, "t_sync": t_sync, "t_end": t_end,
        "omega_gear_end": float(y1[0]), "omega_hub_end": float(y1[1]),
        "cone_friction_energy": float(y1[2]), "fork_loss_energy": float(y1[3]),
        "engine_drag_energy": float(y1[4]), "car_drag_energy": float(y1[5]),
        "time": times, "omega_gear": wg, "omega_hub": wh,
    }
