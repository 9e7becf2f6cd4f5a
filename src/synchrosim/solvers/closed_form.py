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

# status and reason codes written by the kernel, their names and sentences (STATUS_NAMES extends
# result.STATUSES with invalid): defined once in synchrosim.status
from ..status import INVALID, NEVER, NOT_WITHIN_HORIZON, REASON_TEXT, STATUS_NAMES, SYNCED

__all__ = ["solve_constant_force", "speed_traces", "STATUS_NAMES", "REASON_TEXT", "solve_one", "solve_row", "sides",
           "delta_speed", "finish_columns", "FINISHED"]

_INF = math.inf


# --------------------------------------------------------------------------- series helpers

# Series coefficients (Horner form, no divisions in the hot path).
@njit(cache=True)
def _psi2(y):
    """(y + expm1(-y)) / y^2, accurate for small y (-> 1/2).

    For |y| < 0.05 the series sum_k (-y)^k / (k+2)! to k = 8 (truncation < 1e-19).
    """
    if abs(y) < 0.05:
        return 0.5 + y * (-0.16666666666666666 + y * (0.041666666666666664 + y * (-0.008333333333333333 + y * (0.001388888888888889 + y * (-0.0001984126984126984 + y * (2.48015873015873e-05 + y * (-2.7557319223985893e-06 + y * (2.755731922398589e-07))))))))
    return (y + math.expm1(-y)) / (y * y)


@njit(cache=True)
def _m_log(z):
    """(z - log1p(z)) / z^2, accurate for small z (-> 1/2).

    For |z| < 0.05 the series sum_k (-z)^k / (k+2) to k = 12 (truncation < 2e-17).
    """
    if abs(z) < 0.05:
        return 0.5 + z * (-0.3333333333333333 + z * (0.25 + z * (-0.2 + z * (0.16666666666666666 + z * (-0.14285714285714285 + z * (0.125 + z * (-0.1111111111111111 + z * (0.1 + z * (-0.09090909090909091 + z * (0.08333333333333333 + z * (-0.07692307692307693 + z * (0.07142857142857142))))))))))))
    return (z - math.log1p(z)) / (z * z)


@njit(cache=True)
def _x_minus_sin_over_x3(x):
    """(x - sin x) / x^3, accurate for small x (-> 1/6).

    For |x| < 0.05 the series sum_k (-x^2)^k / (2k+3)! to k = 7.
    """
    if abs(x) < 0.05:
        x2 = x * x
        return 0.16666666666666666 + x2 * (-0.008333333333333333 + x2 * (0.0001984126984126984 + x2 * (-2.7557319223985893e-06 + x2 * (2.505210838544172e-08 + x2 * (-1.6059043836821613e-10 + x2 * (7.647163731819816e-13 + x2 * (-2.8114572543455206e-15)))))))
    return (x - math.sin(x)) / (x * x * x)


# --------------------------------------------------------------------------- one side

@njit(cache=True)
def _phi(s2, t):
    """Phi(t) of the module docstring.

    For sigma t < 0.02 the Taylor series of tanh(x)/x (tan(x)/x) to x^8 is
    used: its truncation error is below 1e-19.
    """
    if s2 == 0.0:
        return t
    y = s2 * t * t          # x^2 for tanh (s2 > 0); -x^2 for tan (s2 < 0)
    if abs(y) < 4e-4:
        # tanh(x)/x = 1 - x^2/3 + 2x^4/15 - 17x^6/315 + 62x^8/2835; tan: same with y = -x^2
        return t * (1.0 + y * (-1.0 / 3.0 + y * (2.0 / 15.0 + y * (-17.0 / 315.0 + y * (62.0 / 2835.0)))))
    if s2 > 0.0:
        sg = math.sqrt(s2)
        return math.tanh(sg * t) / sg
    nu = math.sqrt(-s2)
    return math.tan(nu * t) / nu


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
def _gap(t, g0, qg, pg, s2g, qh, ph, s2h):
    return g0 + _delta_speed(qg, pg, s2g, t) - _delta_speed(qh, ph, s2h, t)


@njit(cache=True)
def _gap_derivatives(t, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h):
    """g(t), g'(t) and g''(t); w' = -q(w) and w'' = q'(w) q(w) on each side."""
    dg = _delta_speed(qg, pg, s2g, t)
    dh = _delta_speed(qh, ph, s2h, t)
    wg = wg0 + dg
    wh = wh0 + dh
    q_g = (ag * wg + bg) * wg + cg
    q_h = (ah * wh + bh) * wh + ch
    return (g0 + dg - dh, q_h - q_g,
            (2.0 * ag * wg + bg) * q_g - (2.0 * ah * wh + bh) * q_h)


@njit(cache=True)
def _refine(a, b, ga, b_checked, t, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h):
    """The root of the gap in [a, b] by safeguarded Halley iteration; -1 if none.

    If ``b_checked`` is False the sign change at b is not yet known: it is
    tested only when an iterate would leave the bracket (for a monotone gap a
    converged iterate inside [a, b] is its only root). Halley's step converges
    cubically, so once a step inside the bracket is below 1e-6 of t the next
    error is of order 1e-18 t and that step is accepted. Steps that leave the
    bracket are replaced by bisection.
    """
    if not (a < t < b):
        t = 0.5 * (a + b)
    for _ in range(200):
        gt, d, dd = _gap_derivatives(t, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
        if gt == 0.0:
            return t
        if (gt > 0.0) == (ga > 0.0):
            a = t
            ga = gt
        else:
            b = t
            b_checked = True
        den = 2.0 * d * d - gt * dd
        tn = t - 2.0 * gt * d / den if den != 0.0 else -1.0
        if a <= tn <= b and abs(tn - t) <= 1e-6 * abs(tn):
            return tn          # converged (also when the step is below rounding: tn == t)
        if not (a < tn < b):
            if not b_checked:
                if _gap(b, g0, qg, pg, s2g, qh, ph, s2h) * ga > 0.0:
                    return -1.0
                b_checked = True
            tn = math.sqrt(a * b) if a > 0.0 and b > 4.0 * a else 0.5 * (a + b)
        if b - a <= 4e-16 * b:
            return tn
        t = tn
    return t


@njit(cache=True)
def _taylor_guess(g0, wg0, wh0, ag, bg, cg, qg, ah, bh, ch, qh):
    """Root of the 2nd-order Taylor expansion of the gap at t = 0 (w'' = q'(w) q(w))."""
    g1 = -qg + qh
    g2 = (2.0 * ag * wg0 + bg) * qg - (2.0 * ah * wh0 + bh) * qh
    disc = g1 * g1 - 2.0 * g2 * g0
    if g1 == 0.0:
        return -1.0
    if disc < 0.0 or g2 == 0.0:
        return -g0 / g1
    # the root nearest t = 0, in cancellation-free form
    r = -2.0 * g0 / (g1 + math.copysign(math.sqrt(disc), g1))
    return r if r > 0.0 else -g0 / g1


@njit(cache=True)
def _point(t, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h, lim_g, lim_h):
    """Speed changes w(t) - w0 and rates w'(t) of both sides (t = inf: the limits). [rad/s], [rad/s^2]

    Changes, not speeds, so that the gap g0 + dw_g - dw_h keeps a tiny g0.
    """
    if t == _INF:
        return lim_g - wg0, lim_h - wh0, 0.0, 0.0
    dg = _delta_speed(qg, pg, s2g, t)
    dh = _delta_speed(qh, ph, s2h, t)
    wg = wg0 + dg
    wh = wh0 + dh
    return dg, dh, -((ag * wg + bg) * wg + cg), -((ah * wh + bh) * wh + ch)


@njit(cache=True)
def _first_bracket(lo, hi, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h, lim_g, lim_h):
    """Bracket the first crossing of the gap in [lo, hi] (hi may be inf).

    Branch and bound with enclosures from end-point values: each speed is
    monotone in time and so is its rate (w' = -q(w) with q' > 0 for w > 0),
    so on [a, b] every speed and every rate lies between its end values
    (the stack holds speed changes, see ``_point``). An
    interval whose gap enclosure excludes zero holds no crossing; one whose
    gap-rate enclosure excludes zero holds at most one, present if the end
    values differ in sign. Other intervals are halved, leftmost first, so the
    first bracket returned holds the first crossing. Returns (a, b, g(a)) or
    (-1, -1, 0) if the gap keeps its sign on [lo, hi].
    """
    sgn = 1.0 if g0 > 0.0 else -1.0
    n_max = 128
    st_t = np.empty((n_max, 2))
    st_v = np.empty((n_max, 8))
    wga, wha, rga, rha = _point(lo, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h, lim_g, lim_h)
    if (g0 + wga - wha) * sgn <= 0.0:
        return lo, lo, g0 + wga - wha
    wgb, whb, rgb, rhb = _point(hi, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h, lim_g, lim_h)
    top = 0
    st_t[0, 0] = lo
    st_t[0, 1] = hi
    st_v[0, 0] = wga
    st_v[0, 1] = wha
    st_v[0, 2] = rga
    st_v[0, 3] = rha
    st_v[0, 4] = wgb
    st_v[0, 5] = whb
    st_v[0, 6] = rgb
    st_v[0, 7] = rhb
    top = 1
    nodes = 0
    while top > 0 and nodes < 10_000:     # a hard cap: finite inputs need far fewer nodes
        nodes += 1
        top -= 1
        a = st_t[top, 0]
        b = st_t[top, 1]
        wga, wha, rga, rha = st_v[top, 0], st_v[top, 1], st_v[top, 2], st_v[top, 3]
        wgb, whb, rgb, rhb = st_v[top, 4], st_v[top, 5], st_v[top, 6], st_v[top, 7]
        ga = g0 + wga - wha
        gb = g0 + wgb - whb
        g_low = g0 + min(wga, wgb) - max(wha, whb)
        g_high = g0 + max(wga, wgb) - min(wha, whb)
        if (sgn > 0.0 and g_low > 0.0) or (sgn < 0.0 and g_high < 0.0):
            continue
        d_low = min(rga, rgb) - max(rha, rhb)
        d_high = max(rga, rgb) - min(rha, rhb)
        if d_low > 0.0 or d_high < 0.0 or (b < _INF and b - a <= 1e-13 * b) or top >= n_max - 2:
            if gb * sgn <= 0.0:
                return a, b, ga
            continue
        # split geometrically across decades (a crossing may lie anywhere from 1e-100 s to hours)
        if b == _INF:
            m = 16.0 * a if a > 0.0 else 1.0
        elif a > 0.0 and b > 4.0 * a:
            m = math.sqrt(a * b)
        else:
            m = 0.5 * (a + b)
        wgm, whm, rgm, rhm = _point(m, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h, lim_g, lim_h)
        # right half first, so the left half is examined next
        st_t[top, 0] = m
        st_t[top, 1] = b
        st_v[top, 0] = wgm
        st_v[top, 1] = whm
        st_v[top, 2] = rgm
        st_v[top, 3] = rhm
        st_v[top, 4] = wgb
        st_v[top, 5] = whb
        st_v[top, 6] = rgb
        st_v[top, 7] = rhb
        top += 1
        st_t[top, 0] = a
        st_t[top, 1] = m
        st_v[top, 0] = wga
        st_v[top, 1] = wha
        st_v[top, 2] = rga
        st_v[top, 3] = rha
        st_v[top, 4] = wgm
        st_v[top, 5] = whm
        st_v[top, 6] = rgm
        st_v[top, 7] = rhm
        top += 1
    return -1.0, -1.0, 0.0


@njit(cache=True)
def _sides(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf):
    """Both sides as w' = -(alpha w^2 + beta w + gamma), with q0, p and sigma^2 of each.

    gear: J_g w' = -Ts - a_g w - b_g                  (Eq. 2, alpha = 0)
    hub:  J_h w' = Ts - tau_f - (k2 w^2 + k1 w + k0)  (Eq. 1)
    """
    ag, bg, cg = 0.0, a_g / j_g, (ts + b_g) / j_g
    ah, bh, ch = k2 / j_h, k1 / j_h, (k0 + tf - ts) / j_h
    qg = (ag * wg0 + bg) * wg0 + cg
    pg = ag * wg0 + 0.5 * bg
    s2g = 0.25 * bg * bg - ag * cg
    qh = (ah * wh0 + bh) * wh0 + ch
    ph = ah * wh0 + 0.5 * bh
    s2h = 0.25 * bh * bh - ah * ch
    return ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h


@njit(cache=True)
def _solve_one(g0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon):
    """One constant-force shift from hub speed wh0 and initial gap g0 = w_g0 - w_h0.

    Returns (status, reason, t_sync, t_end, Psi_g, Psi_h, dw_g, dw_h). The
    gap is carried separately so that a tiny deficit keeps its precision.
    """
    wg0 = wh0 + g0
    ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h = _sides(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf)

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
    if monotone:
        dgap = rate_g - rate_h
        if dgap * sgn >= 0.0:
            reason = 4
        else:
            t_try = _refine(0.0, t1, g0, False, _taylor_guess(g0, wg0, wh0, ag, bg, cg, qg, ah, bh, ch, qh),
                            g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
            if t_try >= 0.0:
                found = True
                t_sync = t_try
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
        lim_g = _limit_speed(wg0, ag, bg, cg, qg, s2g)
        lim_h = _limit_speed(wh0, ah, bh, ch, qh, s2h)
        # both speeds move the same way and their rates shrink in magnitude, so |g'| <= max(|w_g'(0)|,
        # |w_h'(0)|) for all t: no crossing before |g0| / that bound
        t_min = min(abs(g0) / max(abs(qg), abs(qh)), t1)
        a, b, ga = _first_bracket(t_min, t1, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h,
                                  lim_g, lim_h)
        if b >= 0.0:
            found = True
            t_sync = a if b == a else _refine(a, b, ga, True, 0.5 * (a + b), g0, wg0, wh0, ag, bg, cg,
                                              qg, pg, s2g, ah, bh, ch, qh, ph, s2h)
        elif t1 >= tdom:
            reason = stall_reason
        else:
            a2, b2, _g = _first_bracket(horizon, tdom, g0, wg0, wh0, ag, bg, cg, qg, pg, s2g,
                                        ah, bh, ch, qh, ph, s2h, lim_g, lim_h)
            if b2 >= 0.0:
                status = NOT_WITHIN_HORIZON
                reason = 1
            else:
                reason = stall_reason if tdom < _INF else 5
    if found:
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


@njit(cache=True)
def _solve_row(i, gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon,
               status, reason, t_sync, t_end, omega_g, omega_h,
               e_cone, e_fork, e_drag_engine, e_drag_car, dek_engine, dek_car):
    ok = True
    for x in (gap0[i], wh0[i], a_g[i], b_g[i], j_g[i], ts[i], j_h[i], k2[i], k1[i], k0[i], tf[i]):
        if not (x == x) or abs(x) == _INF:
            ok = False
    ok = ok and horizon[i] > 0.0          # an infinite horizon is allowed, NaN is not and j_g[i] > 0.0 and j_h[i] > 0.0 and wh0[i] > 0.0 and wh0[i] + gap0[i] > 0.0
    if status[i] == INVALID or not ok:
        status[i] = INVALID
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
        return
    st, rs, tsync, tend, psig, psih, dwg, dwh = _solve_one(
        gap0[i], wh0[i], a_g[i], b_g[i], j_g[i], ts[i], j_h[i], k2[i], k1[i], k0[i], tf[i], horizon[i])
    status[i] = st
    reason[i] = rs
    t_sync[i] = tsync
    t_end[i] = tend
    wg0 = wh0[i] + gap0[i]
    wg1 = wg0 + dwg
    wh1 = wh0[i] + dwh
    omega_g[i] = wg1
    omega_h[i] = wh1
    theta_g = wg0 * tend + psig             # integral of w_g dt [rad]
    theta_h = wh0[i] * tend + psih          # integral of w_h dt [rad]
    dtheta = gap0[i] * tend + psig - psih
    # int tau_s (w_g - w_h) dt: the gap keeps the sign of tau_s until the end, so this is >= 0;
    # clamp rounding of the order of 1e-16 relative (seen only for absurdly small deficits)
    e_cone[i] = max(ts[i] * dtheta, 0.0)
    e_fork[i] = tf[i] * theta_h             # int tau_f w_h dt
    dekg = 0.5 * j_g[i] * dwg * (wg1 + wg0)
    dekh = 0.5 * j_h[i] * dwh * (wh1 + wh0[i])
    dek_engine[i] = dekg
    dek_car[i] = dekh
    # Eq. (18)-(19) by the work-energy identity of each side:
    # J_g w_g w_g' = (-Ts - tau_Dg) w_g  and  J_h w_h w_h' = (Ts - tau_f - tau_Dh) w_h
    e_drag_engine[i] = -dekg - ts[i] * theta_g + 0.0
    e_drag_car[i] = (ts[i] - tf[i]) * theta_h - dekh + 0.0


# Public names of the compiled building blocks, for other compiled solvers (solvers/batched.py) that
# hand the constant-force part of a run to the exact closed form. They are the numba functions
# themselves, callable from numba code.
#: Both sides as w' = -(alpha w^2 + beta w + gamma): (ag, bg, cg, qg, pg, s2g, ah, bh, ch, qh, ph, s2h).
sides = _sides
#: Speed change q0, p, sigma^2, t -> w(t) - w0 of one side at constant force. [rad/s]
delta_speed = _delta_speed
#: One constant-force shift: (status, reason, t_sync, t_end, Psi_g, Psi_h, dw_g, dw_h).
solve_one = _solve_one
#: Row i of the array kernel, written into its output arrays.
solve_row = _solve_row


@njit(cache=True, parallel=True)
def _solve_arrays(gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon,
                  status, reason, t_sync, t_end, omega_g, omega_h,
                  e_cone, e_fork, e_drag_engine, e_drag_car, dek_engine, dek_car):
    for i in prange(gap0.shape[0]):
        _solve_row(i, gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon, status, reason, t_sync,
                   t_end, omega_g, omega_h, e_cone, e_fork, e_drag_engine, e_drag_car, dek_engine, dek_car)


@njit(cache=True)
def _solve_arrays_serial(gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon,
                         status, reason, t_sync, t_end, omega_g, omega_h,
                         e_cone, e_fork, e_drag_engine, e_drag_car, dek_engine, dek_car):
    for i in range(gap0.shape[0]):
        _solve_row(i, gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon, status, reason, t_sync,
                   t_end, omega_g, omega_h, e_cone, e_fork, e_drag_engine, e_drag_car, dek_engine, dek_car)


#: Below this many rows the serial kernel is used (thread start-up costs more than it saves).
PARALLEL_THRESHOLD = 2048


def solve_constant_force(gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon, invalid=None):
    """Solve many constant-force shifts at once.

    All arguments are arrays (or scalars) broadcast to a common length n:
    the initial gap w_g0 - w_h0 and the initial hub speed [rad/s], gear drag a_g [N m s] and b_g [N m],
    J_g [kg m^2], signed synchronization torque Ts [N m] (positive in an
    upshift), J_h [kg m^2], car drag k2 [N m s^2], k1 [N m s], k0 [N m], fork
    torque [N m] and horizon [s]. ``invalid`` marks rows to skip; rows with
    non-finite or impossible coefficients (non-positive inertia, speed or
    horizon) come back with status ``invalid`` too.

    Returns a dict of arrays: status, reason, t_sync, t_end, omega_gear_end,
    omega_hub_end, cone_friction_energy, fork_loss_energy, engine_drag_energy,
    car_drag_energy, engine_kinetic_change, car_kinetic_change (SI).
    """
    arrays = [np.asarray(x, dtype=np.float64) for x in
              (gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon)]
    n = int(np.prod(np.broadcast_shapes(*[a.shape for a in arrays])))
    args = [np.ascontiguousarray(a.ravel()) if a.size == n else np.full(n, a.ravel()[0]) for a in arrays]
    status = np.zeros(n, dtype=np.int8)
    if invalid is not None:
        status[np.ravel(np.broadcast_to(invalid, (n,)))] = INVALID
    reason = np.zeros(n, dtype=np.int8)
    outs = [np.empty(n) for _ in range(10)]
    kernel = _solve_arrays if n >= PARALLEL_THRESHOLD else _solve_arrays_serial
    kernel(*args, status, reason, *outs)
    keys = ("t_sync", "t_end", "omega_gear_end", "omega_hub_end", "cone_friction_energy",
            "fork_loss_energy", "engine_drag_energy", "car_drag_energy", "engine_kinetic_change",
            "car_kinetic_change")
    result = {"status": status, "reason": reason}
    result.update(zip(keys, outs))
    return result


_RPM = math.pi / 30.0     # rad/s per rpm (model.RPM)


@njit(cache=True, parallel=True, error_model="numpy")
def _finish_arrays(t_sync, t_end, omega_g, omega_h, e_cone, e_fork, e_drag_engine, e_drag_car, dek_engine,
                   dek_car, omega_g_min, ratio_to, area_m2, e_dis, sp, cone_sp, area_mm2, rpm_end, rpm_min):
    scalar_area = area_m2.shape[0] == 1
    for i in prange(t_sync.shape[0]):
        ts = t_sync[i]
        # Eq. (20), as result.energy_dissipated
        ed = (-dek_engine[i] - e_drag_engine[i]) - (dek_car[i] + e_drag_car[i])
        a = area_m2[0] if scalar_area else area_m2[i]
        a_mm2 = a * 1e6
        den = (ts if ts > 0 else math.nan) * a_mm2
        e_dis[i] = ed + 0.0
        sp[i] = ed / den + 0.0
        cone_sp[i] = e_cone[i] / den + 0.0
        area_mm2[i] = a_mm2 + 0.0
        r = ratio_to[i]
        rpm_end[i] = omega_g[i] * r / _RPM + 0.0
        rpm_min[i] = omega_g_min[i] * r / _RPM + 0.0
        # -0.0 -> 0.0 in the solver's own columns, in place
        t_sync[i] = ts + 0.0
        t_end[i] = t_end[i] + 0.0
        omega_g[i] = omega_g[i] + 0.0
        omega_h[i] = omega_h[i] + 0.0
        e_cone[i] = e_cone[i] + 0.0
        e_fork[i] = e_fork[i] + 0.0
        e_drag_engine[i] = e_drag_engine[i] + 0.0
        e_drag_car[i] = e_drag_car[i] + 0.0


#: Result columns of :func:`finish_columns` besides the solver's own.
FINISHED = ("energy_dissipated", "specific_power", "cone_specific_power", "friction_area_mm2", "engine_rpm_end",
            "engine_rpm_min")


def finish_columns(raw, ratio_to, area_m2):
    """The derived result columns of a batch in one compiled pass, or None if ``raw`` does not allow it.

    ``raw`` holds the solver's columns (the keys of :func:`solve_constant_force`
    and ``omega_gear_min``); ``ratio_to`` is each row's target-gear ratio [-]
    and ``area_m2`` the friction area [m^2] (a number, an array, or None when
    the parameter set has none). Returns the columns of :data:`FINISHED`:
    Eq. (20)'s energy [J], the specific powers E / (A t_sync) and
    E_cone / (A t_sync) [W/mm^2] (NaN unless t_sync > 0), the area [mm^2],
    the end and lowest engine speeds [rpm]; and clears negative zeros of the
    solver's float columns in place. The arithmetic is that of the numpy
    expressions it replaces (api.solve_arrays), operation by operation.
    """
    names = ("t_sync", "t_end", "omega_gear_end", "omega_hub_end", "cone_friction_energy", "fork_loss_energy",
             "engine_drag_energy", "car_drag_energy", "engine_kinetic_change", "car_kinetic_change",
             "omega_gear_min")
    cols = [raw.get(k) for k in names]
    n = np.shape(cols[0])[0] if np.ndim(cols[0]) == 1 else -1
    for v in cols[:8]:
        if not (isinstance(v, np.ndarray) and v.dtype == np.float64 and v.ndim == 1 and v.shape[0] == n
                and v.flags.c_contiguous and v.flags.writeable and v.flags.owndata):
            return None
    extra = [np.ascontiguousarray(v, dtype=np.float64) for v in cols[8:]]
    ratio = np.ascontiguousarray(np.broadcast_to(np.asarray(ratio_to, dtype=np.float64), (n,)))
    area = np.full(1, math.nan) if area_m2 is None else np.ascontiguousarray(area_m2, dtype=np.float64).ravel()
    if any(v.shape != (n,) for v in extra) or area.shape[0] not in (1, n):
        return None
    outs = [np.empty(n) for _ in FINISHED]
    _finish_arrays(*cols[:8], *extra, ratio, area, *outs)
    return dict(zip(FINISHED, outs))


@njit(cache=True)
def _traces(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, times, out_g, out_h):
    _, _, _, qg, pg, s2g, _, _, _, qh, ph, s2h = _sides(wg0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf)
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
