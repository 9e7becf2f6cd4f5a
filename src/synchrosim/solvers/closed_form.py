"""Exact solver for a shift at constant fork force (thesis Eqs. 1-2, Appendix C).

With constant fork force both sides of the synchronizer obey an autonomous
scalar ODE with constant coefficients,

    w' = -(alpha w^2 + beta w + gamma),

linear on the gear side (alpha = 0: Coulomb plus linear engine drag) and a
Riccati equation on the hub side (the car's quadratic air drag). Writing
q(w) = alpha w^2 + beta w + gamma, q0 = q(w0), p = q'(w0)/2 and
sigma^2 = beta^2/4 - alpha gamma, the solution is, for all cases at once,

    w(t) = w0 - q0 Phi(t) / (1 + p Phi(t)),
    Phi(t) = tanh(sigma t)/sigma  (sigma^2 > 0),  tan(nu t)/nu  (sigma^2 = -nu^2 < 0),  t  (0),

and its time integral has a closed form too (used for the energies). The
synchronization instant is the first root of the smooth gap
g(t) = w_g(t) - w_h(t), found by safeguarded Newton iteration on a bracket.

Whether the speeds ever meet is decided from the closed forms: each speed is
monotone in time (autonomous scalar ODE), the instant each reaches zero (engine
stalled, car stopped: the drag laws hold for forward rotation only) is known in
closed form, and so are the limits as t -> infinity. When the two speeds move
in opposite directions the gap is monotone and one sign test decides; when they
move the same way the gap is scanned on a geometric grid with a check of every
local extremum, and then the first bracket is refined.

Everything here is compiled with numba and runs over arrays of scenarios in
parallel. Inputs and outputs are SI.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["solve_constant_force", "speed_traces", "STATUS_NAMES", "REASON_TEXT"]

#: Status codes written by the kernel.
SYNCED, NOT_WITHIN_HORIZON, NEVER, INVALID = 0, 1, 2, 3
STATUS_NAMES = ("synced", "not_synced_within_horizon", "never_synchronizes", "invalid")

#: Reason codes: why the run ended.
REASON_TEXT = (
    "the speeds met",
    "the speeds meet only after the horizon",
    "the engine (gear side) stops before the speeds meet",
    "the vehicle (hub side) stops before the speeds meet",
    "the speed difference grows: the synchronizer cannot close it",
    "the speeds settle at different values and never meet",
    "invalid input",
)

_INF = math.inf
_NGRID = 64          # scan points for a non-monotone gap
_GRID_DECADES = 9.0  # the scan grid spans 1e-9..1 of the interval, geometrically


# --------------------------------------------------------------------------- series helpers

@njit(cache=True, fastmath=False)
def _psi2(y):
    """(y + expm1(-y)) / y^2, accurate for small y (-> 1/2)."""
    if abs(y) < 0.05:
        s = 0.0
        term = 0.5
        for k in range(12):
            s += term
            term *= -y / (k + 3)
        return s
    return (y + math.expm1(-y)) / (y * y)


@njit(cache=True)
def _m_log(z):
    """(z - log1p(z)) / z^2, accurate for small z (-> 1/2)."""
    if abs(z) < 0.05:
        s = 0.0
        zk = 1.0
        for k in range(14):
            s += zk / (k + 2)
            zk *= -z
        return s
    return (z - math.log1p(z)) / (z * z)


@njit(cache=True)
def _x_minus_sin_over_x3(x):
    """(x - sin x) / x^3, accurate for small x (-> 1/6)."""
    if abs(x) < 0.05:
        s = 0.0
        term = 1.0 / 6.0
        for k in range(8):
            s += term
            term *= -x * x / ((2 * k + 4) * (2 * k + 5))
        return s
    return (x - math.sin(x)) / (x * x * x)


# --------------------------------------------------------------------------- one side

@njit(cache=True)
def _phi(s2, t):
    """Phi(t) of the module docstring."""
    if s2 > 0.0:
        sg = math.sqrt(s2)
        x = sg * t
        return t if x < 1e-8 else math.tanh(x) / sg
    if s2 < 0.0:
        nu = math.sqrt(-s2)
        x = nu * t
        return t if x < 1e-8 else math.tan(x) / nu
    return t


@njit(cache=True)
def _delta_speed(q0, p, s2, t):
    """w(t) - w0. [rad/s]"""
    if q0 == 0.0:
        return 0.0
    ph = _phi(s2, t)
    return -q0 * ph / (1.0 + p * ph)


@njit(cache=True)
def _delta_angle(alpha, q0, p, s2, t):
    """Psi(t) = integral_0^t (w - w0) dt, the angle beyond w0 t. [rad]"""
    if q0 == 0.0 or t == 0.0:
        return 0.0
    if s2 > 0.0:
        sg = math.sqrt(s2)
        x = sg * t
        h = t if x < 1e-8 else -math.expm1(-2.0 * x) / (2.0 * sg)
        sp = sg + p
        if sp > 0.0:
            z = alpha * q0 * h / sp
            return -q0 / sp * (2.0 * sg * t * t * _psi2(2.0 * x) + h * z * _m_log(z))
        # below the unstable root (not reached for forward speeds): plain form
        e = math.cosh(x) + p * math.sinh(x) / sg
        return (math.log(e) - p * t) / alpha
    if s2 < 0.0:
        nu = math.sqrt(-s2)
        x = nu * t
        sh = math.sin(0.5 * x)
        sin_over_nu = t * (1.0 - x * x * _x_minus_sin_over_x3(x))     # sin(x)/nu
        e1 = -2.0 * sh * sh + p * sin_over_nu                          # E - 1
        sin_minus_x = -x * x * x * _x_minus_sin_over_x3(x) / nu        # (sin x - x)/nu
        return (-e1 * e1 * _m_log(e1) - 2.0 * sh * sh + p * sin_minus_x) / alpha
    # s2 == 0: repeated root (or alpha = beta = 0)
    return -q0 * t * t * _m_log(p * t)


@njit(cache=True)
def _zero_time(omega0, beta, gamma, q0, s2):
    """Time at which w reaches 0, or inf if it never does. [s]"""
    if q0 <= 0.0:
        return _INF
    d = 0.5 * beta * omega0 + gamma   # q0 - p w0
    if d <= 0.0:
        return _INF
    phi_star = omega0 / d
    if s2 > 0.0:
        sg = math.sqrt(s2)
        y = sg * phi_star
        if y >= 1.0:
            return _INF
        return phi_star if y < 1e-8 else math.atanh(y) / sg
    if s2 < 0.0:
        nu = math.sqrt(-s2)
        y = nu * phi_star
        return phi_star if y < 1e-8 else math.atan(y) / nu
    return phi_star


@njit(cache=True)
def _limit_speed(omega0, alpha, beta, gamma, q0, s2):
    """lim_{t->inf} w(t) for a side that never reaches zero speed. [rad/s]"""
    if q0 == 0.0:
        return omega0
    if s2 > 0.0:
        return -gamma / (math.sqrt(s2) + 0.5 * beta)
    if alpha > 0.0:
        return -0.5 * beta / alpha
    return _INF if q0 < 0.0 else -_INF


@njit(cache=True)
def _rate(beta, s2):
    """Slowest decay rate of a side's transient, or 0 if it has none. [1/s]"""
    if s2 > 0.0:
        return 2.0 * math.sqrt(s2)
    return 0.0


# --------------------------------------------------------------------------- the gap

@njit(cache=True)
def _gap(t, g0, qg, pg, s2g, qh, ph, s2h):
    return g0 + _delta_speed(qg, pg, s2g, t) - _delta_speed(qh, ph, s2h, t)


@njit(cache=True)
def _gap_rate(t, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h):
    wg = wg0 + _delta_speed(qg, pg, s2g, t)
    wh = wh0 + _delta_speed(qh, ph, s2h, t)
    return -((ag * wg + bg) * wg + cg) + ((ah * wh + bh) * wh + ch)


@njit(cache=True)
def _refine(a, b, ga, t, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h):
    """First root of the gap in [a, b] (sign change), safeguarded Newton."""
    if not (a < t < b):
        t = 0.5 * (a + b)
    for _ in range(200):
        gt = _gap(t, g0, qg, pg, s2g, qh, ph, s2h)
        if gt == 0.0:
            return t
        if (gt > 0.0) == (ga > 0.0):
            a = t
            ga = gt
        else:
            b = t
        d = _gap_rate(t, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
        tn = t - gt / d if d != 0.0 else 0.5 * (a + b)
        if not (a < tn < b):
            tn = 0.5 * (a + b)
        if abs(tn - t) <= 2e-16 * abs(tn) or b - a <= 4e-16 * b:
            return tn
        t = tn
    return t


@njit(cache=True)
def _scan(lo, hi, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h):
    """Scan [lo, hi] for the first sign change of the gap relative to g0.

    Returns (a, b, ga) of the first bracket, or (-1, -1, 0) if none. Between
    grid points, a local extremum of the gap that turns towards zero is located
    (bisection on the gap rate) and tested, so a double crossing inside one
    cell is not missed.
    """
    span = hi - lo
    t_prev = lo
    g_prev = _gap(lo, g0, qg, pg, s2g, qh, ph, s2h)
    d_prev = _gap_rate(lo, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
    sgn = 1.0 if g0 > 0.0 else -1.0
    if g_prev * sgn <= 0.0:
        return lo, lo, g_prev
    for j in range(_NGRID):
        t = lo + span * 10.0 ** (-_GRID_DECADES + _GRID_DECADES * j / (_NGRID - 1))
        if t <= t_prev:
            continue
        g = _gap(t, g0, qg, pg, s2g, qh, ph, s2h)
        d = _gap_rate(t, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
        if g * sgn <= 0.0:
            return t_prev, t, g_prev
        if d_prev * sgn < 0.0 and d * sgn > 0.0:
            # the gap turns back inside this cell: test its extremum
            a, b = t_prev, t
            for _ in range(100):
                m = 0.5 * (a + b)
                dm = _gap_rate(m, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
                if dm * sgn < 0.0:
                    a = m
                else:
                    b = m
                if b - a <= 4e-16 * b:
                    break
            m = 0.5 * (a + b)
            gm = _gap(m, g0, qg, pg, s2g, qh, ph, s2h)
            if gm * sgn <= 0.0:
                return t_prev, m, g_prev
        t_prev, g_prev, d_prev = t, g, d
    return -1.0, -1.0, 0.0


@njit(cache=True)
def _solve_one(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon):
    """One constant-force shift. Returns (status, reason, t_sync, t_end, Psi_g, Psi_h, dw_g, dw_h)."""
    # gear: J_g w' = -Ts - a_g w - b_g                  (Eq. 2, alpha = 0)
    ag, bg, cg = 0.0, a_g / j_g, (ts + b_g) / j_g
    # hub:  J_h w' = Ts - tau_f - (k2 w^2 + k1 w + k0)  (Eq. 1)
    ah, bh, ch = k2 / j_h, k1 / j_h, (k0 + tf - ts) / j_h
    qg = (ag * wg0 + bg) * wg0 + cg
    pg = ag * wg0 + 0.5 * bg
    s2g = 0.25 * bg * bg - ag * cg
    qh = (ah * wh0 + bh) * wh0 + ch
    ph = ah * wh0 + 0.5 * bh
    s2h = 0.25 * bh * bh - ah * ch
    g0 = wg0 - wh0

    status = NEVER
    reason = 5
    t_sync = math.nan
    if g0 == 0.0:
        return SYNCED, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0

    tzg = _zero_time(wg0, bg, cg, qg, s2g)
    tzh = _zero_time(wh0, bh, ch, qh, s2h)
    tdom = min(tzg, tzh)
    stall_reason = 2 if tzg <= tzh else 3
    t1 = min(horizon, tdom)
    sgn = 1.0 if g0 > 0.0 else -1.0
    rate_g = -qg
    rate_h = -qh
    monotone = rate_g * rate_h <= 0.0

    found = False
    a = 0.0
    b = 0.0
    ga = g0
    t_guess = 0.0
    if monotone:
        dgap = rate_g - rate_h
        if dgap * sgn >= 0.0:
            reason = 4
        else:
            g1 = _gap(t1, g0, qg, pg, s2g, qh, ph, s2h)
            if g1 * sgn <= 0.0:
                found = True
                a, b, ga = 0.0, t1, g0
                t_guess = -g0 / dgap
            elif t1 >= tdom:
                reason = stall_reason
            else:
                if tdom < _INF:
                    g2 = _gap(tdom, g0, qg, pg, s2g, qh, ph, s2h)
                    later = g2 * sgn <= 0.0
                    reason = 1 if later else stall_reason
                else:
                    g2 = (_limit_speed(wg0, ag, bg, cg, qg, s2g)
                          - _limit_speed(wh0, ah, bh, ch, qh, s2h))
                    later = g2 * sgn < 0.0
                    reason = 1 if later else 5
                if later:
                    status = NOT_WITHIN_HORIZON
    else:
        a, b, ga = _scan(0.0, t1, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
        if b >= 0.0:
            found = True
            t_guess = 0.5 * (a + b)
        elif t1 >= tdom:
            reason = stall_reason
        else:
            rg = _rate(bg, s2g)
            rh = _rate(bh, s2h)
            if tdom < _INF:
                t2 = tdom
            else:
                rmin = min(rg, rh) if min(rg, rh) > 0.0 else max(rg, rh)
                t2 = horizon + (80.0 / rmin if rmin > 0.0 else 1e6)
            a2, b2, _g = _scan(horizon, t2, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g,
                               ah, bh, ch, qh, ph, s2h)
            later = b2 >= 0.0
            if not later and tdom == _INF:
                g_far = _gap(t2, g0, qg, pg, s2g, qh, ph, s2h)
                g_inf = (_limit_speed(wg0, ag, bg, cg, qg, s2g)
                         - _limit_speed(wh0, ah, bh, ch, qh, s2h))
                later = g_inf * sgn < 0.0 or g_far * sgn <= 0.0
            if later:
                status = NOT_WITHIN_HORIZON
                reason = 1
            else:
                reason = stall_reason if tdom < _INF else 5

    if found:
        if b == a:
            t_sync = a
        else:
            t_sync = _refine(a, b, ga, t_guess, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g,
                             ah, bh, ch, qh, ph, s2h)
        status = SYNCED
        reason = 0
        t_end = t_sync
    elif status == NOT_WITHIN_HORIZON:
        t_end = horizon
    else:
        t_end = t1
    psi_g = _delta_angle(ag, qg, pg, s2g, t_end)
    psi_h = _delta_angle(ah, qh, ph, s2h, t_end)
    dwg = _delta_speed(qg, pg, s2g, t_end)
    dwh = _delta_speed(qh, ph, s2h, t_end)
    return status, reason, t_sync, t_end, psi_g, psi_h, dwg, dwh


@njit(cache=True, parallel=True)
def _solve_arrays(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon,
                  status, reason, t_sync, t_end, omega_g, omega_h,
                  e_cone, e_fork, e_drag_engine, e_drag_car, dek_engine, dek_car):
    n = wg0.shape[0]
    for i in prange(n):
        if status[i] == INVALID:
            t_sync[i] = math.nan
            t_end[i] = math.nan
            omega_g[i] = math.nan
            omega_h[i] = math.nan
            e_cone[i] = math.nan
            e_fork[i] = math.nan
            e_drag_engine[i] = math.nan
            e_drag_car[i] = math.nan
            dek_engine[i] = math.nan
            dek_car[i] = math.nan
            reason[i] = 6
            continue
        st, rs, tsync, tend, psig, psih, dwg, dwh = _solve_one(
            wg0[i], wh0[i], a_g[i], b_g[i], j_g[i], ts[i], j_h[i], k2[i], k1[i], k0[i], tf[i], horizon[i])
        status[i] = st
        reason[i] = rs
        t_sync[i] = tsync
        t_end[i] = tend
        wg1 = wg0[i] + dwg
        wh1 = wh0[i] + dwh
        omega_g[i] = wg1
        omega_h[i] = wh1
        theta_g = wg0[i] * tend + psig          # integral of w_g dt [rad]
        theta_h = wh0[i] * tend + psih          # integral of w_h dt [rad]
        dtheta = (wg0[i] - wh0[i]) * tend + psig - psih
        e_cone[i] = ts[i] * dtheta              # int tau_s (w_g - w_h) dt, >= 0
        e_fork[i] = tf[i] * theta_h             # int tau_f w_h dt
        dekg = 0.5 * j_g[i] * dwg * (wg1 + wg0[i])
        dekh = 0.5 * j_h[i] * dwh * (wh1 + wh0[i])
        dek_engine[i] = dekg
        dek_car[i] = dekh
        # Eq. (18)-(19) by the work-energy identity of each side:
        # J_g w_g w_g' = (-Ts - tau_Dg) w_g  and  J_h w_h w_h' = (Ts - tau_f - tau_Dh) w_h
        e_drag_engine[i] = -dekg - ts[i] * theta_g
        e_drag_car[i] = (ts[i] - tf[i]) * theta_h - dekh


def solve_constant_force(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon, invalid=None):
    """Solve many constant-force shifts at once.

    All arguments are arrays (or scalars) broadcast to a common length n:
    initial gear and hub speeds [rad/s], gear drag a_g [N m s] and b_g [N m],
    J_g [kg m^2], signed synchronization torque Ts [N m] (positive in an
    upshift), J_h [kg m^2], car drag k2 [N m s^2], k1 [N m s], k0 [N m], fork
    torque [N m] and horizon [s]. ``invalid`` marks rows to skip.

    Returns a dict of arrays: status, reason, t_sync, t_end, omega_gear_end,
    omega_hub_end, cone_friction_energy, fork_loss_energy, engine_drag_energy,
    car_drag_energy, engine_kinetic_change, car_kinetic_change (SI).
    """
    arrays = [np.asarray(x, dtype=np.float64) for x in
              (wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon)]
    n = int(np.prod(np.broadcast_shapes(*[a.shape for a in arrays])))
    args = [np.ascontiguousarray(a.ravel()) if a.size == n else np.full(n, a.ravel()[0]) for a in arrays]
    status = np.zeros(n, dtype=np.int8)
    if invalid is not None:
        status[np.ravel(np.broadcast_to(invalid, (n,)))] = INVALID
    reason = np.zeros(n, dtype=np.int8)
    outs = [np.empty(n) for _ in range(10)]
    _solve_arrays(*args, status, reason, *outs)
    keys = ("t_sync", "t_end", "omega_gear_end", "omega_hub_end", "cone_friction_energy",
            "fork_loss_energy", "engine_drag_energy", "car_drag_energy", "engine_kinetic_change",
            "car_kinetic_change")
    result = {"status": status, "reason": reason}
    result.update(zip(keys, outs))
    return result


@njit(cache=True)
def _traces(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, times, out_g, out_h):
    bg, cg = a_g / j_g, (ts + b_g) / j_g
    ah, bh, ch = k2 / j_h, k1 / j_h, (k0 + tf - ts) / j_h
    qg = bg * wg0 + cg
    pg = 0.5 * bg
    s2g = 0.25 * bg * bg
    qh = (ah * wh0 + bh) * wh0 + ch
    ph = ah * wh0 + 0.5 * bh
    s2h = 0.25 * bh * bh - ah * ch
    for i in range(times.shape[0]):
        out_g[i] = wg0 + _delta_speed(qg, pg, s2g, times[i])
        out_h[i] = wh0 + _delta_speed(qh, ph, s2h, times[i])


def speed_traces(times, wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf):
    """Gear and hub speeds [rad/s] at ``times`` [s] for one constant-force shift."""
    times = np.ascontiguousarray(times, dtype=np.float64)
    out_g = np.empty_like(times)
    out_h = np.empty_like(times)
    _traces(float(wg0), float(wh0), float(a_g), float(b_g), float(j_g), float(ts), float(j_h),
            float(k2), float(k1), float(k0), float(tf), times, out_g, out_h)
    return out_g, out_h
