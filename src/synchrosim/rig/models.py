"""Models of the lathe test rig, thesis Sections 2-4: the spindle equation integrated over sampled inputs.

The pointwise physics (Eq. 9, the string's torque, the synchronizer's braking
torque per force, the coast-down) lives in :mod:`synchrosim.physics.spindle`
and is re-exported here. Two models share one spindle equation,

    J w' = tau_in(t) - D w - sgn(w) (tau_C + tau_fr(t)),    (Eq. 9 extended)

with the Coulomb law set-valued at rest: a spindle at rest stays at rest while
|tau_in| <= tau_C + tau_fr (it sticks), and starts in the direction of tau_in
when the drive exceeds the friction.

* The parameter-identification rig (Eq. 9, Appendix A): a string wound round
  the spindle is pulled by hand; tau_in = F d_spdl / 2 and tau_fr = 0.
* The lathe engagement experiment (Section 4): a synchronizer brakes the
  spindle against a clamped gear. The cone torque (Eq. 4) and the fork torque
  (Eq. 8) are friction torques opposing the rotation, tau_fr = tau_s(F) +
  tau_f(F), with tau_in = 0. The thesis's Appendix B instead adds the force as
  a drive torque F d_spdl / 2, which is the Appendix A rig (SEED_NOTES 3).

:func:`simulate_spindle` integrates the equation *exactly* for inputs that are
linear between samples: on each sample interval the ODE is linear with a ramp
input, whose solution is w(u) = w0 e^(-lam u) + (a u phi1(-lam u) + b u^2
phi2(-lam u)) / J with lam = D / J; the instants where the spindle stops or
breaks away are found inside the interval (Newton iteration on a bracket).

Symbols (thesis nomenclature): J = J_spdl spindle inertia, D = D_spdl linear
drag coefficient, tau_C = tau_C,spdl Coulomb torque, w = w_spdl spindle speed.
All quantities SI. Reference: A. Antonini, *Characterization of Synchronizer
Performance for a Clutchless Transmission*, B.Sc. thesis, MIT, 2016.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..physics.spindle import (  # Eq. 9 and the engagement torques live in the physics layer
    braking_torque_per_force,
    coast_down_speed,
    coast_down_stop_time,
    engagement_acceleration,
    input_torque,
    spindle_acceleration,
    spindle_speed,
    steady_state_speed,
)

__all__ = [
    "input_torque", "spindle_speed", "spindle_acceleration", "steady_state_speed",
    "coast_down_speed", "coast_down_stop_time", "braking_torque_per_force",
    "engagement_acceleration", "simulate_spindle", "simulate_engagement", "between_samples",
    "between_samples_transpose", "evenly_sampled", "motion_tails", "noise_gains", "gain_transpose",
    "gain_frobenius2",
]


# --------------------------------------------------------------------------- exact integration

@njit(cache=True)
def _phi1(z):
    """expm1(z) / z (-> 1 at z = 0)."""
    if abs(z) < 1e-5:
        return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0)))
    return math.expm1(z) / z


@njit(cache=True)
def _phi2(z):
    """(expm1(z) - z) / z^2 (-> 1/2 at z = 0); series for |z| < 0.1 (truncation < 1e-15)."""
    if abs(z) < 0.1:
        return 0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z * (1.0 / 720.0 + z * (
            1.0 / 5040.0 + z * (1.0 / 40320.0 + z * (1.0 / 362880.0 + z * (1.0 / 3628800.0))))))))
    return (math.expm1(z) - z) / (z * z)


@njit(cache=True)
def _log1p_x(x):
    """log1p(x) / x (-> 1 at x = 0)."""
    if abs(x) < 1e-6:
        return 1.0 - x * (0.5 - x / 3.0)
    return math.log1p(x) / x


@njit(cache=True)
def _advance(w0, u, lam, inv_j, net0, slope):
    """Speed u after a point with speed w0, net torque net0 + slope u (no sign change). [rad/s]"""
    z = -lam * u
    return w0 * math.exp(z) + inv_j * u * (net0 * _phi1(z) + slope * u * _phi2(z))


@njit(cache=True)
def _root(w0, lo, hi, lam, inv_j, net0, slope, sigma):
    """First u in (lo, hi] with sigma w(u) = 0, sigma w monotone there, sigma w(lo) > 0 >= sigma w(hi)."""
    for _ in range(200):
        if hi - lo <= 1e-15 * (1.0 + hi):
            break
        mid = 0.5 * (lo + hi)
        # Newton step from the end nearer the root, kept inside the bracket
        w = _advance(w0, mid, lam, inv_j, net0, slope)
        dw = inv_j * (net0 + slope * mid) - lam * w
        if sigma * w > 0.0:
            lo = mid
        else:
            hi = mid
        if dw != 0.0:
            x = mid - w / dw
            if lo < x < hi:
                wx = _advance(w0, x, lam, inv_j, net0, slope)
                if sigma * wx > 0.0:
                    lo = x
                else:
                    hi = x
                if abs(wx) <= 1e-15 * (abs(w0) + 1e-300):
                    return x
    return hi


@njit(cache=True)
def _integrate(t, drive, friction, inertia, viscous_drag, coulomb_torque, omega0, out, tail):
    """Exact integration of the spindle equation for inputs linear between samples.

    Writes the speed at every sample into ``out`` and, for every interval, the
    length of the motion it ends with into ``tail`` (0 if it ends at rest, the
    whole interval if the spindle turned throughout); returns the instant the
    spindle first comes to rest after moving (NaN if it never does). [s]
    """
    n = t.size
    lam = viscous_drag / inertia
    inv_j = 1.0 / inertia
    w = omega0
    out[0] = w
    first_stop = np.nan
    for k in range(n - 1):
        h = t[k + 1] - t[k]
        a_in = drive[k]
        b_in = (drive[k + 1] - a_in) / h
        a_f = coulomb_torque + friction[k]
        b_f = (friction[k + 1] - friction[k]) / h
        s = 0.0
        moved_from = 0.0 if w != 0.0 else -1.0  # start of the current stretch of motion, -1 at rest
        for _ in range(8):                      # events inside one interval
            if s >= h:
                break
            if w == 0.0:
                d = a_in + b_in * s
                f = a_f + b_f * s
                sb = np.inf
                sg = 0.0
                if d > f:
                    sb, sg = s, 1.0
                elif -d > f:
                    sb, sg = s, -1.0
                else:
                    sp = b_in - b_f             # d - f grows: breakaway forwards
                    if sp > 0.0:
                        x = (a_f - a_in) / sp
                        if x < sb:
                            sb, sg = max(x, s), 1.0
                    sm = -b_in - b_f            # -d - f grows: breakaway backwards
                    if sm > 0.0:
                        x = (a_f + a_in) / sm
                        if x < sb:
                            sb, sg = max(x, s), -1.0
                if sb >= h:
                    s = h                       # sticks to the end of the interval
                    break
                s = sb
                sigma = sg
                moved_from = sb
            else:
                sigma = 1.0 if w > 0.0 else -1.0
            net0 = (a_in - sigma * a_f) + (b_in - sigma * b_f) * s
            slope = b_in - sigma * b_f
            if w == 0.0 and sigma * net0 < 0.0:
                net0 = 0.0                      # breakaway: the net torque is zero there (rounding)
            u_end = h - s
            w_end = _advance(w, u_end, lam, inv_j, net0, slope)
            f0 = sigma * w
            # the speed's derivative is monotone on the interval: at most one extremum, at ue
            wp0 = inv_j * net0 - lam * w
            c = inv_j * slope
            ue = np.inf
            if wp0 * c < 0.0:
                ue = -wp0 / c * _log1p_x(-lam * wp0 / c)
            lo = -1.0
            hi = -1.0
            if 0.0 < ue < u_end:
                fe = sigma * _advance(w, ue, lam, inv_j, net0, slope)
                if sigma * wp0 < 0.0:           # falls first: a minimum at ue
                    if fe <= 0.0:
                        lo, hi = 0.0, ue
                elif sigma * w_end <= 0.0:      # rises first, then falls back through zero
                    lo, hi = ue, u_end
            elif sigma * w_end <= 0.0:
                lo, hi = 0.0, u_end
            if hi < 0.0:                        # keeps moving to the end of the interval
                w = w_end
                s = h
                break
            if f0 == 0.0 and lo == 0.0:         # broke away but cannot get going (rounding)
                s = h
                w = 0.0
                moved_from = -1.0
                break
            u = _root(w, lo, hi, lam, inv_j, net0, slope, sigma)
            if math.isnan(first_stop):
                first_stop = t[k] + s + u
            s = s + u
            w = 0.0
            moved_from = -1.0
        out[k + 1] = w
        tail[k] = h - moved_from if (w != 0.0 and moved_from >= 0.0) else 0.0
    return first_stop


def between_samples(values, time=None):
    r"""Sample values whose linear interpolant has the signal's interval integrals to fourth order.

    A measured force is known only at the samples; Appendix A interpolates it
    linearly (``interp1``), whose integral over an interval (the trapezoid
    rule) is off by -h^2 F''/12. Shifting each interior sample by minus a
    twelfth of its second difference,

    .. math:: 	ilde F_k = F_k - (F_{k+1} - 2F_k + F_{k-1}) / 12,

    makes the interpolant's interval integrals the fourth-order (Simpson-like)
    ones, so a force that varies within a sample interval (a hand's tremor)
    drives the model as it drove the spindle. Constant and linear stretches are
    unchanged; the first and last samples are kept. With uneven sampling
    (``time`` spacing varying by more than 1 %) the values are returned as they are.

    Examples
    --------
    A parabola's interval means are exact after the correction:

    >>> t = np.linspace(0.0, 1.0, 11)
    >>> f = between_samples(t ** 2, t)
    >>> bool(np.isclose((f[3] + f[4]) / 2 * 0.1, (0.4 ** 3 - 0.3 ** 3) / 3))
    True
    """
    v = np.asarray(values, dtype=float)
    if v.size < 3 or (time is not None and not evenly_sampled(time)):
        return v.copy()
    out = v.copy()
    out[1:-1] -= (v[2:] - 2.0 * v[1:-1] + v[:-2]) / 12.0
    return out


def evenly_sampled(time) -> bool:
    """True when the sample intervals differ by at most 1 % (what :func:`between_samples` needs)."""
    dt = np.diff(np.asarray(time, dtype=float))
    return dt.size == 0 or bool(dt.max() <= 1.01 * dt.min())


def between_samples_transpose(y):
    """M^T y for the linear map of :func:`between_samples` (y of shape (n, p))."""
    y = np.asarray(y, dtype=float)
    out = y.copy()
    if y.shape[0] < 3:
        return out
    c = y[1:-1] / 12.0                    # rows k = 1..n-2: -1/12, +2/12, -1/12 at columns k-1, k, k+1
    out[1:-1] += 2.0 * c
    out[:-2] -= c
    out[2:] -= c
    return out


def _as_input(name, value, n):
    arr = np.zeros(n) if value is None else np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} has shape {arr.shape}; expected ({n},) like time")
    return np.ascontiguousarray(arr, dtype=np.float64)


def simulate_spindle(time, drive_torque, inertia, viscous_drag, coulomb_torque, omega0=0.0,
                     friction_torque=None, return_stop=False):
    r"""Spindle speed at the sample times for inputs linear between samples, Eq. (9), exactly.

    .. math:: J \dot\omega = \tau_{in}(t) - D\omega - \mathrm{sgn}(\omega)(\tau_C + \tau_{fr}(t))

    with the spindle sticking at rest while ``|tau_in| <= tau_C + tau_fr``.
    The solution is exact for inputs that are linear between the samples (as
    Appendix A's ``interp1`` makes them); stops and breakaways inside a sample
    interval are located to machine precision.

    Parameters
    ----------
    time : array_like
        Strictly increasing sample times. [s]
    drive_torque : array_like or float
        Input torque tau_in at the samples (Appendix A: F d_spdl / 2). [N m]
    inertia, viscous_drag, coulomb_torque : float
        J_spdl > 0 [kg m^2], D_spdl >= 0 [N m s], tau_C,spdl >= 0 [N m].
    omega0 : float
        Speed at the first sample. [rad/s]
    friction_torque : array_like, optional
        Further friction torque opposing the rotation at the samples (>= 0),
        e.g. the synchronizer's cone and fork torques. [N m]
    return_stop : bool
        Also return the first instant the moving spindle comes to rest (NaN if never). [s]

    Returns
    -------
    omega : numpy.ndarray
        Spindle speed at ``time``. [rad/s]

    Examples
    --------
    Table 1, gearbox disengaged, coasting from 20 rad/s: the exact solution
    stops at 2.2409 s, as :func:`coast_down_stop_time`.

    >>> t = np.linspace(0.0, 3.0, 151)
    >>> w, t_stop = simulate_spindle(t, 0.0, 0.0429, 0.026, 0.18, omega0=20.0, return_stop=True)
    >>> round(float(t_stop), 6), float(w[-1])
    (2.240904, 0.0)
    """
    t = np.ascontiguousarray(np.asarray(time, dtype=float))
    n = t.size
    drive = _as_input("drive_torque", drive_torque, n)
    fr = _as_input("friction_torque", friction_torque, n)
    out = np.empty(n)
    if n == 0:
        return (out, math.nan) if return_stop else out
    tail = np.empty(max(n - 1, 0))
    stop = _integrate(t, drive, fr, float(inertia), float(viscous_drag), float(coulomb_torque),
                      float(omega0), out, tail)
    return (out, float(stop)) if return_stop else out


def motion_tails(time, drive_torque, inertia, viscous_drag, coulomb_torque, omega0=0.0):
    """(omega, tail): the simulation and, per interval, the length of the motion it ends with. [rad/s], [s]"""
    t = np.ascontiguousarray(np.asarray(time, dtype=float))
    drive = _as_input("drive_torque", drive_torque, t.size)
    out = np.empty(t.size)
    tail = np.empty(t.size - 1)
    _integrate(t, drive, np.zeros(t.size), float(inertia), float(viscous_drag), float(coulomb_torque),
               float(omega0), out, tail)
    return out, tail


@njit(cache=True)
def noise_gains(t, tail, inertia, viscous_drag):
    """Linear map from drive-torque perturbations n_k to speed perturbations, per interval.

    d w_{k+1} = a_k d w_k + c0_k n_k + c1_k n_{k+1}; zero while the spindle sticks
    (friction absorbs a small perturbation), from the breakaway instant on
    when it breaks away inside the interval.
    """
    m = tail.size
    a = np.zeros(m)
    c0 = np.zeros(m)
    c1 = np.zeros(m)
    lam = viscous_drag / inertia
    for k in range(m):
        u = tail[k]
        if u <= 0.0:
            continue
        h = t[k + 1] - t[k]
        z = -lam * u
        p1 = _phi1(z)
        p2 = _phi2(z)
        # integral of e^(-lam (h - s)) over the last u of the interval, weighted by the
        # linear interpolation of n_k (1 - s/h) and n_{k+1} (s/h)
        c0[k] = u * u / h * (p1 - p2) / inertia
        c1[k] = (u * p1 - u * u / h * (p1 - p2)) / inertia
        if u >= h:
            a[k] = math.exp(-lam * h)
    return a, c0, c1


@njit(cache=True)
def gain_transpose(a, c0, c1, x):
    """G^T x for the map of :func:`noise_gains` (n samples, x of shape (n, p))."""
    n, p = x.shape
    out = np.zeros((n, p))
    q = np.zeros(p)
    for k in range(n - 1, -1, -1):
        # q = sum over m >= k of x_m d(dw_m)/d(dw_k)
        for j in range(p):
            q[j] = x[k, j] + (a[k] * q[j] if k < n - 1 else 0.0)
        if k >= 1:
            for j in range(p):
                out[k, j] += c1[k - 1] * q[j]
        if k >= 1:                              # c0_{k-1} n_{k-1} enters dw_k
            for j in range(p):
                out[k - 1, j] += c0[k - 1] * q[j]
    return out


@njit(cache=True)
def gain_frobenius2(a, c0, c1):
    """Sum over samples of Var(d w_k) for unit white torque noise: ||G||_F^2."""
    m = a.size
    v = 0.0
    total = 0.0
    c1_prev = 0.0
    for k in range(m):
        v = a[k] * a[k] * v + c0[k] * c0[k] + c1[k] * c1[k] + 2.0 * a[k] * c0[k] * c1_prev
        total += v
        c1_prev = c1[k]
    return total


def simulate_engagement(time, fork_force, inertia, viscous_drag, coulomb_torque, torque_per_force,
                        omega0):
    r"""Spindle braked by a synchronizer against a clamped gear (Section 4, SEED_NOTES 3).

    .. math:: J \dot\omega = -\tau_s(F(t)) - \tau_f(F(t)) - D\omega - \tau_C

    The fork force is linear between samples (negative readings, sensor noise
    at rest, count as zero); the run is exact, and the spindle stays at rest
    once it has stopped: that instant is the synchronization time.

    Parameters
    ----------
    time : array_like
        Sample times. [s]
    fork_force : array_like
        Measured fork force. [N]
    inertia, viscous_drag, coulomb_torque : float
        Table 1 spindle parameters. [kg m^2], [N m s], [N m]
    torque_per_force : float
        (tau_s + tau_f) / F, :func:`braking_torque_per_force`. [N m / N]
    omega0 : float
        Spindle speed at the first sample. [rad/s]

    Returns
    -------
    (omega, t_sync) : (numpy.ndarray, float)
        Speed at ``time`` [rad/s] and synchronization time, NaN if the spindle
        is still turning at the last sample. [s]

    Examples
    --------
    Table 1 (gearbox disengaged), synchronizer #1 at a constant 100 N from 20 rad/s:

    >>> k = braking_torque_per_force(0.13, 0.02455, np.radians(6.7), 1, 0.12, 0.0355)
    >>> t = np.linspace(0.0, 0.5, 26)
    >>> w, t_sync = simulate_engagement(t, np.full(26, 100.0), 0.0429, 0.026, 0.18, k, 20.0)
    >>> round(t_sync, 4)
    0.2387
    """
    t = np.asarray(time, dtype=float)
    fr = torque_per_force * np.maximum(_as_input("fork_force", fork_force, t.size), 0.0)
    return simulate_spindle(t, 0.0, inertia, viscous_drag, coulomb_torque, omega0=omega0,
                            friction_torque=fr, return_stop=True)
