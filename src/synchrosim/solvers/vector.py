"""Constant-force batches across SIMD lanes: the closed form of :mod:`.closed_form`, chunk by chunk.

The exact kernel (:mod:`synchrosim.solvers.closed_form`) solves one scenario at
a time, calling scalar libm for every tanh, tan, expm1, log1p and atanh; those
calls are most of its cost. numpy's own ufuncs for these functions are
SIMD-dispatched (AVX2/AVX-512 where the CPU has them) and cost 1-3 ns per
float64 element. This module solves a batch as chunks of :data:`CHUNK` lanes
(scenarios) held as rows of one per-thread work buffer:

1. ``_prepare`` (compiled): the validity screen of :mod:`synchrosim.solvers.screen`,
   the coefficients of Eqs. (1)-(2) (operation by operation those of
   :func:`synchrosim.model.shift_coefficients` and ``closed_form._sides``), the
   second-order Taylor guess of the crossing, the arguments of the
   zero-speed times.
2. numpy's arctanh/arctan (the zero-speed times, ``_zero_times``), then up to
   :data:`VECTOR_STEPS` Halley steps (``_halley``: tanh/tan by ufunc, the
   kernel's acceptance test); the few lanes still going finish with scalar
   libm (``_halley_scalar``). A lane without a Taylor guess (the gap first
   widens) is looked at at t1 and at the first zero-speed time instead.
3. expm1, tan and log1p by ufunc at t_end, then ``_finish``: the statuses,
   the angle integrals, the energies of Eqs. (18)-(20), the specific powers
   and the engine speeds.

Every lane runs the same straight-line code (both of the hub's cases,
tanh and tan, are computed and one is selected), which LLVM vectorizes.

A row is decided here only where the closed form's own reasoning decides it:
the speeds move in opposite directions (the gap is monotone for all time:
one root); or they move the same way and the gap rate is enclosed away from
zero on [0, t_end] by the end values of the two monotone rates, or
kappa = b_g - (2 a_h w_h + b_h), the derivative of ln(q_h / q_g), keeps its
sign there (the gap is unimodal); "not synchronized" only with no root in
[0, t1] by the same shapes, then a stop, or a root beyond the horizon. A root
within 8 eps of the horizon or of a stop, or a gap within 64 eps of zero there,
is a tie. Every row not decided (an input the screen flags, a force rise, a
degenerate coefficient, an iteration that leaves (0, inf), a tie, an outcome
the shapes do not decide) is returned as a *fallback* row for the exact
kernel. The statuses are the kernel's; the numbers agree with it to rounding.

A chunk is one compiled call (``_chunk``) with the GIL released throughout: it
reads the chunk's inputs from the caller's columns (any of the usual dtypes,
through typed pointers), makes the result's copies of them, runs every pass,
calls numpy's own SIMD loops for the transcendental functions through their C
function pointers (:mod:`synchrosim.solvers.native`, checked bit for bit
against the ufuncs), and writes the results. Calling the ufuncs from Python
between compiled passes instead made two threads wait for each other's GIL
some 40 times a chunk (measured: 30 us a wait, a third more time per chunk on
2 cores). The chunk's work buffer (:data:`CHUNK` lanes, 1.6 MB) stays in the
core's L2 cache; a batch of several chunks runs on one thread per core, each
taking the next chunk. The same :func:`_passes` run interpreted, calling the
ufuncs from Python, for a few rows before numba is loaded
(:func:`synchrosim.solvers.interpreted.vector`), and where numpy's loops
cannot be found; both give the same bits.
"""

from __future__ import annotations

import concurrent.futures
import functools
import math
import os
import threading
import types
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import carray, njit

from ..status import NEVER, NOT_WITHIN_HORIZON, SYNCED
from . import pool

__all__ = ["solve_chunked", "input_ranges", "applies", "constants", "OUTPUTS", "CHUNK"]

_INF = math.inf
_RPM = math.pi / 30.0


# ------------------------------------------------------------------ work layout

#: Padding of each work row [float64 elements]: rows a power of two of bytes apart would share the
#: same L1 cache sets (a pass touches some 30 rows at once) and thrash it (measured: 10x slower).
#: A multiple of 8, so that rows stay 64-byte aligned.
_PAD = 40

#: Lanes per chunk, and the distance between two rows of the work buffer [float64 elements]. Every
#: pass addresses one flat buffer at compile-time offsets, so the compiler sees that its rows never
#: overlap and vectorizes the passes (with rows at run-time offsets it gives up on the alias checks).
CHUNK = 4096
_M = CHUNK + _PAD
# rows of the work buffer: lane fields, the chunk's nine inputs, ufunc arguments and results
_FIELDS = ("T", "G0", "WG0", "WH0", "BG", "CG", "QG", "CH", "QH", "PH", "S2H", "SGH", "TS", "TF", "JG", "RTO", "AREA",
           "TZG", "TZH", "T1", "TEND", "STATE", "TP", "QP", "ISGG", "ISGH", "W2")
(_T, _G0, _WG0, _WH0, _BG, _CG, _QG, _CH, _QH, _PH, _S2H, _SGH, _TS, _TF, _JG, _RTO, _AREA, _TZG, _TZH, _T1,
 _TEND, _STATE, _TP, _QP, _ISGG, _ISGH, _W2) = [r * _M for r in range(len(_FIELDS))]
_COLS = len(_FIELDS) * _M
(_X0, _X1, _X2, _X3, _X4) = [(len(_FIELDS) + 9 + r) * _M for r in range(5)]
(_Y0, _Y1, _Y2, _Y3, _Y4, _Y5, _Y6) = [(len(_FIELDS) + 14 + r) * _M for r in range(7)]
_L1P = _Y6
_ROWS = len(_FIELDS) + 21
_INV_RPM = 30.0 / math.pi          # rpm per rad/s
# _finish writes its 14 output columns over the input and argument rows (dead by then), the status
# and reason over _TP and _QP; the caller copies them out (stores at run-time offsets into the
# result columns would again keep the compiler from vectorizing)
_OUT = _COLS

#: Float output columns, in the order of the rows of the output array.
OUTPUTS = ("t_sync", "t_end", "omega_gear_end", "omega_hub_end", "cone_friction_energy", "fork_loss_energy",
           "engine_drag_energy", "car_drag_energy", "energy_dissipated", "specific_power", "cone_specific_power",
           "friction_area_mm2", "engine_rpm_end", "engine_rpm_min")

# lane states (floats, so that every pass is straight-line arithmetic the compiler vectorizes):
# iterating, converged to a root, handed to the exact kernel, no root found by the iteration; and for
# a lane without a Taylor guess: the gap to be evaluated at t1, then at t_dom, then both known
_ITER, _DONE, _FALLBACK, _NOROOT, _PROBE1, _PROBE2, _PROBED = 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0
#: Halley steps over the whole chunk (ufuncs) at most; lanes still iterating then finish with scalar libm.
VECTOR_STEPS = 2
#: Share of the lanes still going below which they finish with scalar libm rather than another ufunc pass
#: (a pass costs some 10 ns a lane; a scalar step some 40 ns a lane that takes it).
SCALAR_SHARE = 0.2
#: Halley steps in all before a lane that has not converged is left without a root.
MAX_STEPS = 40
_HALF_PI = 0.5 * math.pi
#: Relative margins of the ties left to the exact kernel: a root this close (relative) to the horizon or
#: a stop, and a gap this close to zero relative to the speeds (8 and 64 double-precision epsilons).
_T_TIE = 8.0 * 2.220446049250313e-16
_G_TIE = 64.0 * 2.220446049250313e-16


def constants(params, horizon_s: float) -> np.ndarray:
    """The parameter set's scalars as one float array, in the order ``_prepare`` reads them: c1, c0,
    consistent (1 or 0), J_E, J_h, k2, k1, k0, sin(cone angle), generatrix half length, fork torque per
    newton, area mode (0 none, 1 explicit, 2 from the geometry), the area or cone width, horizon."""
    from ..physics import fork_torque

    veh, syn = params.vehicle, params.synchronizer
    j_h, k2, k1, k0 = veh.hub_terms()
    if syn.friction_area:
        mode, value = 1.0, float(syn.friction_area)
    elif syn.cone_width:
        mode, value = 2.0, float(syn.cone_width)
    else:
        mode, value = 0.0, math.nan
    return np.array([veh.engine_viscous_drag, veh.engine_coulomb_drag,
                     1.0 if veh.engine_drag_reflection == "consistent" else 0.0, veh.engine_inertia,
                     j_h, k2, k1, k0, float(np.sin(syn.cone_angle)), float(syn.generatrix_half_length),
                     float(fork_torque(1.0, syn.mu_fork, syn.sleeve_radius)), mode, value, float(horizon_s)],
                    dtype=np.float64)


def applies(params) -> bool:
    """Whether a parameter set's batches can run here (the engine-drag forms this module knows, and a
    gearbox of two gears or more)."""
    return (params.vehicle.engine_drag_reflection in ("thesis", "consistent") and params.gearbox.n_gears >= 2)


# ------------------------------------------------------------------ compiled passes (straight-line lanes)

#: The passes and their helpers that run the same operations in every lane: run interpreted, they run on
#: arrays of all the lanes at once (:mod:`synchrosim.solvers.array_lanes`).
ARRAY_LANES = ("_phi", "_psi2", "_m_log", "_x_minus_sin_over_x3", "_zero_phi", "_outside", "_prepare", "_zero_time",
               "_zero_times", "_gap_step", "_next_state", "_advance", "_halley", "_halley_scalar", "_end_arguments",
               "_log_arguments", "_finish")

_jit = dict(cache=True, nogil=True, error_model="numpy")
_inl = dict(cache=True, nogil=True, error_model="numpy", inline="always")


@njit(**_inl)
def _phi(s2, inv_sg, t, f):
    """closed_form._phi with f = tanh(sg t) (s2 > 0) or tan(sg t) (s2 < 0) computed outside, and 1/sg."""
    y = s2 * t * t
    series = t * (1.0 + y * (-1.0 / 3.0 + y * (2.0 / 15.0 + y * (-17.0 / 315.0 + y * (62.0 / 2835.0)))))
    return series if abs(y) < 4e-4 else f * inv_sg


@njit(**_inl)
def _psi2(y, e):
    """closed_form._psi2 with e = expm1(-y) computed outside."""
    series = 0.5 + y * (-0.16666666666666666 + y * (0.041666666666666664 + y * (-0.008333333333333333 + y * (0.001388888888888889 + y * (-0.0001984126984126984 + y * (2.48015873015873e-05 + y * (-2.7557319223985893e-06 + y * (2.755731922398589e-07))))))))
    return series if abs(y) < 0.05 else (y + e) / (y * y)


@njit(**_inl)
def _m_log(z, l1p):
    """closed_form._m_log with l1p = log1p(z) computed outside."""
    series = 0.5 + z * (-0.3333333333333333 + z * (0.25 + z * (-0.2 + z * (0.16666666666666666 + z * (-0.14285714285714285 + z * (0.125 + z * (-0.1111111111111111 + z * (0.1 + z * (-0.09090909090909091 + z * (0.08333333333333333 + z * (-0.07692307692307693 + z * (0.07142857142857142))))))))))))
    return series if abs(z) < 0.05 else (z - l1p) / (z * z)


@njit(**_inl)
def _x_minus_sin_over_x3(x, sin_x):
    """closed_form._x_minus_sin_over_x3 with sin_x = sin(x) computed outside."""
    x2 = x * x
    series = 0.16666666666666666 + x2 * (-0.008333333333333333 + x2 * (0.0001984126984126984 + x2 * (-2.7557319223985893e-06 + x2 * (2.505210838544172e-08 + x2 * (-1.6059043836821613e-10 + x2 * (7.647163731819816e-13 + x2 * (-2.8114572543455206e-15)))))))
    return series if abs(x) < 0.05 else (x - sin_x) / (x * x * x)


@njit(**_inl)
def _zero_phi(omega0, beta, gamma, q0):
    """phi* = w0 / (q0 - p w0) of closed_form._zero_time, or inf where the speed never reaches 0."""
    d = 0.5 * beta * omega0 + gamma
    return omega0 / d if (q0 > 0.0 and d > 0.0) else _INF


@njit(**_inl)
def _outside(x, lo, hi, lo_open, hi_open, integer):
    """The predicate of screen._outside and scenario.validate, without branches."""
    below = (x <= lo) if lo_open != 0.0 else (x < lo)
    above = (x >= hi) if hi_open != 0.0 else (x > hi)
    return (not (abs(x) < _INF)) | below | above | (integer != 0.0 and x != math.floor(x))


@njit(**_jit)
def _prepare(m, b, ratios, rng, k):
    """Validity screen, coefficients, Taylor guess and the zero-time ufunc arguments of every lane.

    The rows at ``_COLS`` hold the nine inputs of scenario.INPUTS (display units);
    ``rng`` their ranges (lo, hi, lo_open, hi_open, integer) as columns.
    """
    n_gears = float(ratios.shape[0])
    c1, c0, consistent, j_e = k[0], k[1], k[2], k[3]
    j_h, k2, k1, k0 = k[4], k[5], k[6], k[7]
    s, gl, fpf, area_mode, area_value = k[8], k[9], k[10], k[11], k[12]
    ah = k2 / j_h
    bh = k1 / j_h
    # the gears' ratios: a gather, in its own pass so that the next one is straight-line lanes
    for j in range(m):
        sf, stg = b[_COLS + j], b[_COLS + _M + j]
        ok = sf >= 1.0 and sf <= n_gears and stg >= 1.0 and stg <= n_gears
        b[_TP + j] = ratios[int(sf) - 1 if ok else 0]
        b[_QP + j] = ratios[int(stg) - 1 if ok else 1]
    for j in range(m):
        sf, stg, rpm, delta, force = (b[_COLS + j], b[_COLS + _M + j], b[_COLS + 2 * _M + j], b[_COLS + 3 * _M + j],
                                      b[_COLS + 4 * _M + j])
        rise, mu, diam, nc = b[_COLS + 5 * _M + j], b[_COLS + 6 * _M + j], b[_COLS + 7 * _M + j], b[_COLS + 8 * _M + j]
        # the screen of solvers/screen.py (each input's range, whole numbers), then two different gears
        # and a step force (a rise goes to the batched event solver)
        out = (_outside(sf, rng[0, 0], rng[1, 0], rng[2, 0], rng[3, 0], rng[4, 0])
               | _outside(stg, rng[0, 1], rng[1, 1], rng[2, 1], rng[3, 1], rng[4, 1])
               | _outside(rpm, rng[0, 2], rng[1, 2], rng[2, 2], rng[3, 2], rng[4, 2])
               | _outside(delta, rng[0, 3], rng[1, 3], rng[2, 3], rng[3, 3], rng[4, 3])
               | _outside(force, rng[0, 4], rng[1, 4], rng[2, 4], rng[3, 4], rng[4, 4])
               | _outside(rise, rng[0, 5], rng[1, 5], rng[2, 5], rng[3, 5], rng[4, 5])
               | _outside(mu, rng[0, 6], rng[1, 6], rng[2, 6], rng[3, 6], rng[4, 6])
               | _outside(diam, rng[0, 7], rng[1, 7], rng[2, 7], rng[3, 7], rng[4, 7])
               | _outside(nc, rng[0, 8], rng[1, 8], rng[2, 8], rng[3, 8], rng[4, 8]))
        ok = (not out) and sf != stg and rise == 0.0
        ok = ok and sf >= 1.0 and sf <= n_gears and stg >= 1.0 and stg <= n_gears
        rf = b[_TP + j]
        rt = b[_QP + j]
        r_from = rf if ok else ratios[0]
        r_to = rt if ok else ratios[1]
        up = (stg > sf) if ok else True
        ok = ok and not ((not up) and delta >= rpm * r_to / r_from)
        # model.shift_coefficients, operation by operation
        direction = 1.0 if up else -1.0
        wh0 = rpm * _RPM / r_from
        g0 = direction * (delta * _RPM) / r_to
        wg0 = wh0 + g0
        a_g = c1 * r_to * r_to if consistent != 0.0 else c1 * r_to
        b_g = c0 * r_to
        j_g = r_to * r_to * j_e
        radius = diam * 1e-3 / 2.0
        qr = gl / radius
        corr = 1.0 + qr * qr * s * s / 3.0        # numpy evaluates (gl / R) ** 2 as a square
        per_force = nc * mu * radius / s * corr
        ts = direction * per_force * force
        tf = fpf * force
        # closed_form._sides (gear: alpha = 0)
        bg = a_g / j_g
        cg = (ts + b_g) / j_g
        ch = (k0 + tf - ts) / j_h
        qg = (0.0 * wg0 + bg) * wg0 + cg
        qh = (ah * wh0 + bh) * wh0 + ch
        ph = ah * wh0 + 0.5 * bh
        s2h = 0.25 * bh * bh - ah * ch
        sgg = math.sqrt(0.25 * bg * bg - 0.0 * cg)
        sgh = math.sqrt(abs(s2h))
        sgn = 1.0 if g0 > 0.0 else -1.0
        # cases left to the exact kernel: degenerate coefficients, a growing monotone gap
        ok = ok and g0 != 0.0 and bg > 0.0 and qg != 0.0 and qh != 0.0 and s2h != 0.0 and ah > 0.0
        ok = ok and not (s2h > 0.0 and not (sgh + ph > 0.0))
        ok = ok and not (qg * qh <= 0.0 and (qh - qg) * sgn >= 0.0)
        ok = ok and abs(s2h + qg + qh + wg0 + ts + tf) < _INF
        # closed_form._taylor_guess (ag = 0)
        g1 = -qg + qh
        g2 = bg * qg - (2.0 * ah * wh0 + bh) * qh
        disc = g1 * g1 - 2.0 * g2 * g0
        r = -2.0 * g0 / (g1 + math.copysign(math.sqrt(abs(disc)), g1))
        t0 = -g0 / g1 if (disc < 0.0 or g2 == 0.0 or not (r > 0.0)) else r
        # no usable guess (the gap first widens, or the guess is past the hub's tan pole): start from t1
        t0 = t0 if (t0 > 0.0 and t0 < _INF and not (s2h < 0.0 and sgh * t0 >= _HALF_PI)) else -1.0
        b[_T + j] = t0
        b[_G0 + j] = g0
        b[_WG0 + j] = wg0
        b[_WH0 + j] = wh0
        b[_BG + j] = bg
        b[_CG + j] = cg
        b[_QG + j] = qg
        b[_CH + j] = ch
        b[_QH + j] = qh
        b[_PH + j] = ph
        b[_S2H + j] = s2h
        b[_SGH + j] = sgh
        b[_ISGG + j] = 1.0 / sgg
        b[_ISGH + j] = 1.0 / sgh
        b[_TS + j] = ts
        b[_TF + j] = tf
        b[_JG + j] = j_g
        b[_RTO + j] = r_to
        b[_AREA + j] = area_value if area_mode == 1.0 else (nc * math.pi * (diam * 1e-3) * area_value
                                                          if area_mode == 2.0 else math.nan)
        b[_STATE + j] = _ITER if ok else _FALLBACK
        b[_TP + j] = math.nan                    # the looks at t_dom (``_advance``): none yet
        b[_QP + j] = math.nan
        b[_W2 + j] = math.nan
        pzg = _zero_phi(wg0, bg, cg, qg)
        pzh = _zero_phi(wh0, bh, ch, qh)
        b[_TZG + j] = pzg
        b[_TZH + j] = pzh
        yg = sgg * pzg
        yh = sgh * pzh
        b[_X0 + j] = yg if yg < 1.0 else 0.0
        b[_X1 + j] = yh if (yh < 1.0 or (s2h < 0.0 and yh < _INF)) else 0.0


@njit(**_inl)
def _zero_time(phi_star, sg, inv_sg, s2, f):
    """closed_form._zero_time from phi* and f = atanh(y) (s2 > 0) or atan(y) (s2 < 0), y = sg phi*."""
    y = sg * phi_star
    tz = phi_star if y < 1e-8 else f * inv_sg
    tz = _INF if (s2 > 0.0 and y >= 1.0) else tz
    return _INF if phi_star == _INF else tz


@njit(**_jit)
def _zero_times(m, b, horizon):
    """Zero-speed times, t1 = min(horizon, t_dom), and the first iterate's ufunc arguments."""
    for j in range(m):
        bg = b[_BG + j]
        s2h = b[_S2H + j]
        sgg = math.sqrt(0.25 * bg * bg)
        tzg = _zero_time(b[_TZG + j], sgg, b[_ISGG + j], 1.0, b[_Y0 + j])
        f_atanh = b[_Y1 + j]
        f_atan = b[_Y2 + j]
        tzh = _zero_time(b[_TZH + j], b[_SGH + j], b[_ISGH + j], s2h, f_atanh if s2h > 0.0 else f_atan)
        b[_TZG + j] = tzg
        b[_TZH + j] = tzh
        t1 = min(horizon, min(tzg, tzh))
        b[_T1 + j] = t1
        t = b[_T + j]
        # no usable Taylor guess (the gap first widens): look at the gap at t1 first (``_advance``)
        start_ok = t1 < _INF and not (s2h < 0.0 and b[_SGH + j] * t1 >= _HALF_PI)
        st = b[_STATE + j]
        st = (_PROBE1 if start_ok else _NOROOT) if (st == _ITER and t < 0.0) else st
        b[_STATE + j] = st
        t = t if t > 0.0 else t1
        b[_T + j] = t
        b[_X2 + j] = sgg * t
        b[_X3 + j] = b[_SGH + j] * t


@njit(**_inl)
def _gap_step(t, g0, wg0, wh0, bg, cg, qg, ah, bh, ch, qh, ph, s2h, isgg, isgh, fg_raw, fh_raw):
    """The gap, its rate and the Halley step at t (closed_form._gap_derivatives and _refine)."""
    pg = 0.5 * bg
    fg = _phi(0.25 * bg * bg, isgg, t, fg_raw)
    fh = _phi(s2h, isgh, t, fh_raw)
    dg = -qg * fg / (1.0 + pg * fg)
    dh = -qh * fh / (1.0 + ph * fh)
    wg = wg0 + dg
    wh = wh0 + dh
    q_g = (0.0 * wg + bg) * wg + cg
    q_h = (ah * wh + bh) * wh + ch
    gt = g0 + dg - dh
    d = q_h - q_g
    dd = (2.0 * 0.0 * wg + bg) * q_g - (2.0 * ah * wh + bh) * q_h
    den = 2.0 * d * d - gt * dd
    tn = t - 2.0 * gt * d / den if den != 0.0 else -1.0
    return gt, tn, d, wh


@njit(**_inl)
def _next_state(st, gt, t, tn, s2h, sgh):
    """The kernel's acceptance: a step inside (0, inf) below 1e-6 of t; a step that leaves (0, inf),
    reaches the hub's tan pole or is not finite ends the iteration without a root."""
    inside = tn > 0.0 and tn < _INF and not (s2h < 0.0 and sgh * tn >= _HALF_PI)
    conv = abs(tn - t) <= 1e-6 * abs(tn)
    new = _DONE if (gt == 0.0 or (inside and conv)) else (_ITER if inside else _NOROOT)
    return new if st == _ITER else st


@njit(**_inl)
def _advance(st, t, gt, tn, d, wh, s2h, sgh, sgn, t1, tdom, r2, g2, w2):
    """A lane's next (state, t, and at t_dom: the gap rate, the gap, the hub speed) after the gap
    g(t) = gt, its rate d, the hub speed wh and the Halley step tn at t.

    An iterating lane takes the step (``_next_state``). A lane without a Taylor guess is looked at
    first at t1: if the gap has changed sign there, a root lies in (0, t1] and the lane iterates from
    t1; otherwise the gap at t_dom (when t1 < t_dom < inf) is looked at too, which decides whether a
    root lies beyond the horizon (``_finish``), and no root is sought.
    """
    root_inside = st == _PROBE1 and sgn * gt <= 0.0
    it = st == _ITER or root_inside
    new_it = _next_state(_ITER, gt, t, tn, s2h, sgh)
    moved = gt != 0.0 and (new_it == _DONE or new_it == _ITER)
    probe2 = t1 < tdom and tdom < _INF and not (s2h < 0.0 and sgh * tdom >= _HALF_PI)
    if it:
        return new_it, (tn if moved else t), r2, g2, w2
    if st == _PROBE1:
        return (_PROBE2 if probe2 else _PROBED), (tdom if probe2 else t), r2, g2, w2
    if st == _PROBE2:
        return _PROBED, t1, d, gt, wh
    return st, t, r2, g2, w2


@njit(**_jit)
def _halley(m, b, ah, bh):
    """One Halley step (or look) at every lane, tanh/tan from the ufuncs; returns the lanes still going."""
    left = 0
    for j in range(m):
        t = b[_T + j]
        st = b[_STATE + j]
        s2h = b[_S2H + j]
        sgh = b[_SGH + j]
        f_tanh = b[_Y4 + j]
        f_tan = b[_Y5 + j]
        g0 = b[_G0 + j]
        gt, tn, d, wh = _gap_step(t, g0, b[_WG0 + j], b[_WH0 + j], b[_BG + j], b[_CG + j], b[_QG + j], ah, bh,
                                  b[_CH + j], b[_QH + j], b[_PH + j], s2h, b[_ISGG + j], b[_ISGH + j], b[_Y3 + j],
                                  f_tanh if s2h > 0.0 else f_tan)
        r2 = b[_TP + j]
        g2 = b[_QP + j]
        w2 = b[_W2 + j]
        new, tt, r2, g2, w2 = _advance(st, t, gt, tn, d, wh, s2h, sgh, 1.0 if g0 > 0.0 else -1.0, b[_T1 + j],
                                       min(b[_TZG + j], b[_TZH + j]), r2, g2, w2)
        b[_TP + j] = r2
        b[_QP + j] = g2
        b[_W2 + j] = w2
        b[_T + j] = tt
        b[_STATE + j] = new
        b[_X2 + j] = math.sqrt(0.25 * b[_BG + j] * b[_BG + j]) * tt
        b[_X3 + j] = sgh * tt
        left += 1 if (new == _ITER or new == _PROBE1 or new == _PROBE2) else 0
    return left


@njit(**_jit)
def _halley_scalar(m, b, ah, bh, steps):
    """The lanes still going, to the end with scalar libm (few lanes: no ufunc pass)."""
    for j in range(m):
        for _ in range(steps):
            st = b[_STATE + j]
            if not (st == _ITER or st == _PROBE1 or st == _PROBE2):
                break
            t = b[_T + j]
            s2h = b[_S2H + j]
            sgh = b[_SGH + j]
            bg = b[_BG + j]
            g0 = b[_G0 + j]
            fg_raw = math.tanh(math.sqrt(0.25 * bg * bg) * t)
            fh_raw = math.tanh(sgh * t) if s2h > 0.0 else math.tan(sgh * t)
            gt, tn, d, wh = _gap_step(t, g0, b[_WG0 + j], b[_WH0 + j], bg, b[_CG + j], b[_QG + j], ah, bh,
                                      b[_CH + j], b[_QH + j], b[_PH + j], s2h, b[_ISGG + j], b[_ISGH + j], fg_raw,
                                      fh_raw)
            new, tt, r2, g2, w2 = _advance(st, t, gt, tn, d, wh, s2h, sgh, 1.0 if g0 > 0.0 else -1.0, b[_T1 + j],
                                           min(b[_TZG + j], b[_TZH + j]), b[_TP + j], b[_QP + j], b[_W2 + j])
            b[_TP + j] = r2
            b[_QP + j] = g2
            b[_W2 + j] = w2
            b[_T + j] = tt
            b[_STATE + j] = new
        st = b[_STATE + j]
        if st == _ITER or st == _PROBE1 or st == _PROBE2:
            b[_STATE + j] = _NOROOT


@njit(**_jit)
def _end_arguments(m, b):
    """t_end of every lane (the root when it lies in [0, t1], else t1) and the ufunc arguments there."""
    for j in range(m):
        st = b[_STATE + j]
        t = b[_T + j]
        t1 = b[_T1 + j]
        te = t if (st == _DONE and t <= t1) else t1
        bad = not (te < _INF)
        b[_STATE + j] = _FALLBACK if bad else st
        te = 1.0 if bad else te
        b[_TEND + j] = te
        bg = b[_BG + j]
        xg = math.sqrt(0.25 * bg * bg) * te
        xh = b[_SGH + j] * te
        b[_X1 + j] = xh                         # tan: the hub speed (tan lanes)
        b[_X2 + j] = -2.0 * xg                  # expm1: the gear speed and angle
        b[_X3 + j] = -2.0 * xh                  # expm1: the hub speed and angle (tanh lanes)
        b[_X4 + j] = 0.5 * xh                   # tan of the half angle: the hub angle (tan lanes)


@njit(**_jit)
def _log_arguments(m, b, ah):
    """The argument of log1p in the hub's angle integral: z (tanh lanes) or E - 1 (tan lanes)."""
    for j in range(m):
        te = b[_TEND + j]
        qh, ph, s2h, sg = b[_QH + j], b[_PH + j], b[_S2H + j], b[_SGH + j]
        xh = sg * te
        e2h = b[_Y4 + j]
        h = te if xh < 1e-8 else -0.5 * e2h * b[_ISGH + j]
        z = ah * qh * h * (1.0 / (sg + ph))
        tau = b[_Y5 + j]                                # tan(x/2)
        i1t = 1.0 / (1.0 + tau * tau)
        sh2 = tau * tau * i1t                        # sin^2(x/2)
        sin_x = 2.0 * tau * i1t
        e1 = -2.0 * sh2 + ph * (te * (1.0 - xh * xh * _x_minus_sin_over_x3(xh, sin_x)))
        b[_X0 + j] = z if s2h > 0.0 else e1


@njit(**_jit)
def _finish(m, b, ah, bh, j_h, inv_ah):
    """Statuses, end state, energies and derived columns of every lane, into the rows at _OUT, _TP
    and _QP (a lane left to the exact kernel is overwritten later). Returns the fallback count."""
    nf = 0
    for j in range(m):
        te = b[_TEND + j]
        t1 = b[_T1 + j]
        t_root = b[_T + j]
        state = b[_STATE + j]
        g0, wg0, wh0 = b[_G0 + j], b[_WG0 + j], b[_WH0 + j]
        bg, cg, qg = b[_BG + j], b[_CG + j], b[_QG + j]
        ch, qh, ph, s2h, sgh = b[_CH + j], b[_QH + j], b[_PH + j], b[_S2H + j], b[_SGH + j]
        sgg = math.sqrt(0.25 * bg * bg)
        pg = 0.5 * bg
        # speeds at t_end
        isgg = b[_ISGG + j]
        isgh = b[_ISGH + j]
        # tanh x = -expm1(-2x) / (2 + expm1(-2x)): the expm1 the angle integrals need anyway
        eg = b[_Y3 + j]
        eh = b[_Y4 + j]
        fg = _phi(0.25 * bg * bg, isgg, te, -eg / (2.0 + eg))
        f_tanh = -eh / (2.0 + eh)
        f_tan = b[_Y2 + j]
        fh = _phi(s2h, isgh, te, f_tanh if s2h > 0.0 else f_tan)
        dwg = -qg * fg / (1.0 + pg * fg)
        dwh = -qh * fh / (1.0 + ph * fh)
        wg1 = wg0 + dwg
        wh1 = wh0 + dwh
        sgn = 1.0 if g0 > 0.0 else -1.0
        q_g1 = (0.0 * wg1 + bg) * wg1 + cg
        q_h1 = (ah * wh1 + bh) * wh1 + ch
        # Both speeds moving the same way (qg qh > 0): (a) the gap rate g' = q_h - q_g on [0, t_end]
        # lies between the end values of the two monotone rates; enclosed away from zero, g is
        # monotone there. (b) ln(q_h / q_g) has the derivative kappa = b_g - (2 a_h w_h + b_h)
        # (q_g' = -b_g q_g, q_h' = -(2 a_h w_h + b_h) q_h), monotone in t with w_h: if kappa keeps
        # its sign on [0, t_end], g' changes sign at most once there (g is unimodal).
        same = qg * qh > 0.0
        d_low = min(qh, q_h1) - max(qg, q_g1)
        d_high = max(qh, q_h1) - min(qg, q_g1)
        enclosed = (not same) or d_low > 0.0 or d_high < 0.0
        kap0 = bg - (2.0 * ah * wh0 + bh)
        kap1 = bg - (2.0 * ah * wh1 + bh)
        unimodal = (kap0 > 0.0 and kap1 > 0.0) or (kap0 < 0.0 and kap1 < 0.0)
        shape_ok = enclosed or (unimodal and wh1 > 0.0)
        synced = state == _DONE and t_root <= t1
        tzg, tzh = b[_TZG + j], b[_TZH + j]
        tdom = min(tzg, tzh)
        # Ties within rounding go to the exact kernel, whose last bits may decide them the other way: a
        # root within 8 eps of the horizon or of a stop, a gap within 64 eps of the speeds of zero.
        g_tol = _G_TIE * (abs(wg0) + abs(wh0))
        tie = state == _DONE and (abs(t_root - t1) <= _T_TIE * t1
                                  or (tdom < _INF and abs(t_root - tdom) <= _T_TIE * tdom))
        # synced: for a unimodal g, a root where g moves toward zero from its initial side is the first
        sync_ok = enclosed or sgn * (q_h1 - q_g1) < 0.0
        # not synced: no root in [0, t1] (g keeps its sign at t1, and g is monotone there, or unimodal
        # and moving away from zero first, or unimodal and moving toward zero at both ends)
        s0 = sgn * (qh - qg)
        s1 = sgn * (q_h1 - q_g1)
        none_ok = (g0 + dwg - dwh) * sgn > g_tol and (enclosed or s0 > 0.0 or (s0 < 0.0 and s1 < 0.0))
        stall = t1 >= tdom
        # a root after the horizon, before either speed stops: the iteration found one, or the gap
        # changes sign between t1 and t_dom, or (no stop) between t1 and the limit speeds
        lim_g = -cg / (sgg + 0.5 * bg)
        lim_h = -ch / (sgh + 0.5 * bh)
        g_inf = lim_g - lim_h
        probed = state == _PROBED and t1 < tdom
        later = ((state == _DONE and t1 < t_root and t_root < tdom)
                 or (probed and tdom < _INF and b[_QP + j] * sgn < -g_tol)
                 or (probed and tdom == _INF and s2h > 0.0 and g_inf * sgn < -g_tol))
        # the speeds never meet, a stop coming after the horizon (the kernel's stall reason): opposite
        # directions (one root at most) with the root after the stop; or, looked at t_dom, the gap keeps
        # its sign there and is unimodal on [0, t_dom], moving away from zero first or toward it throughout
        kap2 = bg - (2.0 * ah * b[_W2 + j] + bh)
        s2 = sgn * b[_TP + j]
        shape2 = (((kap0 > 0.0 and kap2 > 0.0) or (kap0 < 0.0 and kap2 < 0.0)) and b[_W2 + j] >= 0.0
                  and (s0 > 0.0 or (s0 < 0.0 and s2 < 0.0)))
        never_after = ((not same) and state == _DONE and t1 < tdom and tdom < t_root and tdom < _INF) or (
            probed and tdom < _INF and b[_QP + j] * sgn > g_tol and shape2)
        decided = state != _FALLBACK and shape_ok and not tie and (
            (synced and sync_ok) or ((not synced) and none_ok and (stall or later or never_after)))
        stall = stall or never_after
        st = SYNCED if synced else (NEVER if stall else NOT_WITHIN_HORIZON)
        rs = 0 if synced else ((2 if tzg <= tzh else 3) if stall else 1)
        tsync = te if synced else math.nan
        # angle integrals (closed_form._delta_angle)
        xg = sgg * te
        e2g = b[_Y3 + j]
        hg = te if xg < 1e-8 else -0.5 * e2g * isgg
        psig = -qg / (sgg + pg) * (2.0 * sgg * te * te * _psi2(2.0 * xg, b[_Y3 + j]) + hg * 0.0 * 0.5)
        xh = sgh * te
        e2h = b[_Y4 + j]
        hh = te if xh < 1e-8 else -0.5 * e2h * isgh
        sph = sgh + ph
        isph = 1.0 / sph
        z = ah * qh * hh * isph
        psi_tanh = -qh * isph * (2.0 * sgh * te * te * _psi2(2.0 * xh, b[_Y4 + j]) + hh * z * _m_log(z, b[_L1P + j]))
        tau = b[_Y5 + j]
        i1t = 1.0 / (1.0 + tau * tau)
        sh2 = tau * tau * i1t                  # sin^2(x/2)
        sin_x = 2.0 * tau * i1t
        xs = _x_minus_sin_over_x3(xh, sin_x)
        e1 = -2.0 * sh2 + ph * (te * (1.0 - xh * xh * xs))
        psi_tan = (-e1 * e1 * _m_log(e1, b[_L1P + j]) - 2.0 * sh2 + ph * (-xh * xh * xh * xs * isgh)) * inv_ah
        psih = psi_tanh if s2h > 0.0 else psi_tan
        psig = 0.0 if te == 0.0 else psig
        psih = 0.0 if te == 0.0 else psih
        # closed_form._solve_row
        ts, tf, jg = b[_TS + j], b[_TF + j], b[_JG + j]
        theta_g = wg0 * te + psig
        theta_h = wh0 * te + psih
        dtheta = g0 * te + psig - psih
        e_cone = max(ts * dtheta, 0.0)
        e_fork = tf * theta_h
        dekg = 0.5 * jg * dwg * (wg1 + wg0)
        dekh = 0.5 * j_h * dwh * (wh1 + wh0)
        e_de = -dekg - ts * theta_g + 0.0
        e_dc = (ts - tf) * theta_h - dekh + 0.0
        # closed_form._finish_arrays
        ed = (-dekg - e_de) - (dekh + e_dc)
        a_mm2 = b[_AREA + j] * 1e6
        den = (tsync if tsync > 0 else math.nan) * a_mm2
        r = b[_RTO + j]
        b[_TP + j] = st
        b[_QP + j] = rs
        b[_OUT + j] = tsync + 0.0
        b[_OUT + _M + j] = te + 0.0
        b[_OUT + 2 * _M + j] = wg1 + 0.0
        b[_OUT + 3 * _M + j] = wh1 + 0.0
        b[_OUT + 4 * _M + j] = e_cone + 0.0
        b[_OUT + 5 * _M + j] = e_fork + 0.0
        b[_OUT + 6 * _M + j] = e_de + 0.0
        b[_OUT + 7 * _M + j] = e_dc + 0.0
        b[_OUT + 8 * _M + j] = ed + 0.0
        iden = 1.0 / den
        b[_OUT + 9 * _M + j] = ed * iden + 0.0
        b[_OUT + 10 * _M + j] = e_cone * iden + 0.0
        b[_OUT + 11 * _M + j] = a_mm2 + 0.0
        b[_OUT + 12 * _M + j] = wg1 * r * _INV_RPM + 0.0
        b[_OUT + 13 * _M + j] = min(wg0, wg1) * r * _INV_RPM + 0.0
        b[_STATE + j] = state if decided else _FALLBACK
        nf += 0 if decided else 1
    return nf


@njit(**_jit)
def _fallback_rows(m, b, offset, rows):
    n = 0
    for j in range(m):
        if b[_STATE + j] == _FALLBACK:
            rows[n] = offset + j
            n += 1
    return n


# ------------------------------------------------------------------ one chunk, and the batch

class _Work:
    """One thread's work buffer (see _M) and fallback list."""

    def __init__(self):
        # 64-byte aligned (a cache line; _M * 8 bytes is a multiple of 64, so every row is aligned too):
        # vector loads that straddle cache lines cost up to half again as much (measured)
        raw = np.empty(_ROWS * _M + 8)
        skip = (-raw.ctypes.data % 64) // 8
        self.b = raw[skip:skip + _ROWS * _M]
        self.rows = np.empty(CHUNK, dtype=np.int64)
        self.iw = np.zeros(8, dtype=np.int64)       # numpy's loop arguments (``_ufunc``)

    def row(self, r, m):
        """Row ``r`` (an offset such as _X0) of the buffer, its first m lanes: a contiguous view."""
        return self.b[r:r + m]


_local = threading.local()


def _work():
    wk = getattr(_local, "work", None)
    if wk is None:
        wk = _Work()
        _local.work = wk
    return wk


#: numpy's ufuncs the passes call, by index (``_ufunc``'s ``which``).
UFUNCS = ("tanh", "tan", "arctanh", "arctan", "expm1", "log1p")
_TANH, _TAN, _ATANH, _ATAN, _EXPM1, _LOG1P = range(len(UFUNCS))


def _ufunc_numpy(b, m, src, dst, which, lp, iw):
    """numpy's ufunc ``UFUNCS[which]`` on the first m lanes of row ``src`` into row ``dst``, from Python
    (the interpreted lanes, or where :func:`synchrosim.solvers.native.loop_table` found no loops)."""
    getattr(np, UFUNCS[which])(b[src:src + m], out=b[dst:dst + m])


@njit(**_inl)
def _ufunc(b, m, src, dst, which, lp, iw):
    """The same numpy loop called from compiled code (:mod:`synchrosim.solvers.native`): ``lp`` holds the
    loops' addresses, ``iw`` is scratch for numpy's args, dimensions and steps."""
    base = address(b)
    iw[0] = base + 8 * src
    iw[1] = base + 8 * dst
    iw[2] = m
    iw[3] = 8
    iw[4] = 8
    w = address(iw)
    call_loop(lp[2 * which], w, w + 16, w + 24, lp[2 * which + 1])


@njit(**_jit)
def _passes(m, b, ratios, rng, k, lp, iw):
    """Every pass of one chunk whose nine inputs are in the rows at ``_COLS``: the screen and
    coefficients, the zero-speed times, the Halley steps, the end state and the energies (into the rows
    at ``_OUT``, ``_TP`` and ``_QP``). Returns the count of lanes left to the exact kernel."""
    ah = k[5] / k[4]
    bh = k[6] / k[4]
    j_h = k[4]
    _prepare(m, b, ratios, rng, k)
    _ufunc(b, m, _X0, _Y0, _ATANH, lp, iw)
    _ufunc(b, m, _X1, _Y1, _ATANH, lp, iw)
    _ufunc(b, m, _X1, _Y2, _ATAN, lp, iw)
    _zero_times(m, b, k[13])
    steps = 0
    left = 0
    for _ in range(VECTOR_STEPS):
        _ufunc(b, m, _X2, _Y3, _TANH, lp, iw)
        _ufunc(b, m, _X3, _Y4, _TANH, lp, iw)
        _ufunc(b, m, _X3, _Y5, _TAN, lp, iw)
        left = _halley(m, b, ah, bh)
        steps += 1
        if left <= SCALAR_SHARE * m:
            break                   # a few lanes: scalar libm costs less than another ufunc pass
    if left:
        _halley_scalar(m, b, ah, bh, MAX_STEPS - steps)
    _end_arguments(m, b)
    _ufunc(b, m, _X1, _Y2, _TAN, lp, iw)
    _ufunc(b, m, _X2, _Y3, _EXPM1, lp, iw)
    _ufunc(b, m, _X3, _Y4, _EXPM1, lp, iw)
    _ufunc(b, m, _X4, _Y5, _TAN, lp, iw)
    _log_arguments(m, b, ah)
    _ufunc(b, m, _X0, _L1P, _LOG1P, lp, iw)
    return _finish(m, b, ah, bh, j_h, 1.0 / ah)


@njit(**_inl)
def _convert(b, off, s, lo, m):
    """Row ``off`` of the buffer from s[lo:lo+m], each converted to float64 (numpy's conversions)."""
    for j in range(m):
        b[off + j] = np.float64(s[lo + j])


@njit(**_inl)
def _gather(b, off, kind, addr, value, lo, m):
    """Row ``off`` of the buffer from rows lo..lo+m of an input column: an array of kind ``kind``
    (:data:`synchrosim.solvers.native.DTYPE_KINDS`) at address ``addr``, or (kind 0) the number
    ``value``."""
    n = (lo + m,)
    if kind == 0:
        for j in range(m):
            b[off + j] = value
    elif kind == 1:
        _convert(b, off, carray(pointer_f8(addr), n), lo, m)
    elif kind == 2:
        _convert(b, off, carray(pointer_f4(addr), n), lo, m)
    elif kind == 3:
        _convert(b, off, carray(pointer_i8(addr), n), lo, m)
    elif kind == 4:
        _convert(b, off, carray(pointer_i4(addr), n), lo, m)
    elif kind == 5:
        _convert(b, off, carray(pointer_i2(addr), n), lo, m)
    elif kind == 6:
        _convert(b, off, carray(pointer_i1(addr), n), lo, m)
    elif kind == 7:
        _convert(b, off, carray(pointer_u8(addr), n), lo, m)
    elif kind == 8:
        _convert(b, off, carray(pointer_u4(addr), n), lo, m)
    elif kind == 9:
        _convert(b, off, carray(pointer_u2(addr), n), lo, m)
    else:
        _convert(b, off, carray(pointer_u1(addr), n), lo, m)


@njit(**_jit)
def _chunk(lo, hi, b, iw, kinds, addrs, values, ratios, rng, k, lp, out, status, reason, cp, rows):
    """One chunk, rows lo..hi, in one compiled call (the GIL released throughout): its inputs gathered
    into the buffer, the copies of ``cp`` (source address, destination address, item size; contiguous
    columns) made, :func:`_passes`, the results written to ``out``, ``status`` and ``reason``, and the rows
    left to the exact kernel listed in ``rows``. Returns their count."""
    m = hi - lo
    for c in range(kinds.shape[0]):
        _gather(b, _COLS + c * _M, kinds[c], addrs[c], values[c], lo, m)
    for c in range(cp.shape[0]):
        size = cp[c, 2]
        copy_bytes(cp[c, 1] + lo * size, cp[c, 0] + lo * size, m * size)
    nf = _passes(m, b, ratios, rng, k, lp, iw)
    for r in range(len(OUTPUTS)):
        o = _OUT + r * _M
        for j in range(m):
            out[r, lo + j] = b[o + j]
    for j in range(m):
        status[lo + j] = np.int8(b[_TP + j])
        reason[lo + j] = np.int8(b[_QP + j])
    return _fallback_rows(m, b, lo, rows) if nf else 0


def _solve_chunk(columns, lo, hi, ratios, rng, k, out, status, reason, copies=(), passes=None):
    """One chunk from Python (the interpreted lanes, or no native loops): numpy copies the inputs in and
    the results out, and ``passes`` (:func:`_passes` run by the interpreter, calling the ufuncs) solves."""
    m = hi - lo
    for src, dst in copies:
        dst[lo:hi] = src[lo:hi]
    wk = _work()
    b = wk.b
    for c, v in enumerate(columns):
        # integer columns become float64 here, in cache; a number fills the row
        b[_COLS + c * _M:_COLS + c * _M + m] = v if isinstance(v, float) else v[lo:hi]
    with np.errstate(all="ignore"):
        nf = (passes or _passes)(m, b, ratios, rng, k, None, None)
    out[:, lo:hi] = b[_OUT:_OUT + len(OUTPUTS) * _M].reshape(len(OUTPUTS), _M)[:, :m]
    status[lo:hi] = wk.row(_TP, m)
    reason[lo:hi] = wk.row(_QP, m)
    if nf == 0:
        return None
    n = _fallback_rows(m, b, lo, wk.rows)
    return wk.rows[:n].copy()


def _native_plan(columns, copies, n):
    """The arguments :func:`_chunk` reads the inputs and makes the copies from: (kinds, addresses,
    values) of the nine columns, the (source, destination, item size) rows of the copies it can make, the
    copies left to numpy, and the arrays whose memory those addresses point into (kept alive)."""
    kinds = np.zeros(len(columns), dtype=np.int64)
    addrs = np.zeros(len(columns), dtype=np.int64)
    values = np.zeros(len(columns), dtype=np.float64)
    keep = []
    for c, v in enumerate(columns):
        if isinstance(v, float):
            values[c] = v
            continue
        if v.ndim != 1 or v.shape[0] != n:
            raise ValueError(f"input column {c} has shape {v.shape}; the batch has {n} rows")
        kind = DTYPE_KINDS.get(v.dtype)
        if kind is None or v.strides[0] != v.itemsize or not v.flags.aligned:
            v = np.ascontiguousarray(v, dtype=np.float64)       # another dtype or a strided view: one copy
            kind = 1
        kinds[c] = kind
        addrs[c] = v.ctypes.data
        keep.append(v)
    native, left = [], []
    for src, dst in copies:
        plain = src.dtype == dst.dtype and not src.dtype.hasobject and src.shape == dst.shape == (n,)
        if plain and src.flags.c_contiguous and dst.flags.c_contiguous:
            native.append((src.ctypes.data, dst.ctypes.data, src.itemsize))
            keep += [src, dst]
        else:
            left.append((src, dst))
    cp = np.array(native, dtype=np.int64).reshape(len(native), 3)
    return kinds, addrs, values, cp, left, keep


def _loops():
    """numpy's inner loops of :data:`UFUNCS` for the compiled chunks, or None (the interpreted lanes, or
    loops that :func:`synchrosim.solvers.native.loop_table` could not find or check)."""
    return loop_table(UFUNCS) if _COMPILED else None


@functools.lru_cache(maxsize=None)
def _python_passes():
    """:func:`_passes` run by the interpreter, calling the ufuncs from Python (the compiled passes it calls
    stay compiled)."""
    if not _COMPILED:
        return _passes
    g = dict(globals())
    g["_ufunc"] = _ufunc_numpy
    return types.FunctionType(_passes.py_func.__code__, g, "_passes")


_pool = None
_pool_lock = threading.Lock()


def _threads() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:          # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _executor():
    """The process's pool of one thread per core (a new one in a forked child, whose copy of the
    parent's pool has no threads)."""
    global _pool
    with _pool_lock:
        if _pool is None or _pool[0] != os.getpid():
            _pool = (os.getpid(), ThreadPoolExecutor(max_workers=_threads(), thread_name_prefix="synchrosim-batch"))
        return _pool[1]


def input_ranges(inputs, n_gears) -> np.ndarray:
    """The ranges of the scenario ``inputs`` as the (5, 9) array the screen reads: lo, hi (inf: none),
    lo_open, hi_open, integer."""
    r = np.empty((5, len(inputs)))
    for c, i in enumerate(inputs):
        hi = i.upper(n_gears)
        r[:, c] = (float(i.lo), math.inf if hi is None else float(hi), float(i.lo_open), float(i.hi_open),
                   float(i.integer))
    return r


def solve_chunked(columns, n, params, horizon_s, ranges, copies=()):
    """Solve constant-force rows chunk by chunk; return (status, reason, out, fallback rows).

    ``columns`` are the nine inputs of :data:`synchrosim.scenario.INPUTS`
    (display units; arrays of any real dtype and length n, or numbers
    shared by every row), ``ranges`` their ranges (:func:`input_ranges`). ``out`` is a
    (len(OUTPUTS), n) float array (rows padded apart). The rows in the
    returned index array are not decided here: the caller solves them with the
    exact kernel and overwrites them. ``out`` comes from :mod:`.pool`. ``copies`` are pairs (source, destination)
    of n-row arrays copied chunk by chunk on the same threads (a batch's copies
    of its input columns).
    """
    columns = [c if np.ndim(c) else float(c) for c in columns]       # a number: shared by every row
    k = constants(params, horizon_s)
    ratios = np.ascontiguousarray(params.gearbox.ratios, dtype=np.float64)
    # result memory a finished batch has let go of, when there is some (:mod:`.pool`)
    out = pool.take((len(OUTPUTS), n + _PAD))[:, :n]
    status = np.empty(n, dtype=np.int8)
    reason = np.empty(n, dtype=np.int8)
    bounds = [(lo, min(n, lo + CHUNK)) for lo in range(0, n, CHUNK)]
    lp = _loops()
    if lp is not None:
        kinds, addrs, values, cp, left, keep = _native_plan(columns, copies, n)

        def task(lo, hi, _held=(keep, columns, copies)):     # the arrays behind the addresses
            for src, dst in left:
                dst[lo:hi] = src[lo:hi]
            wk = _work()
            nf = _chunk(lo, hi, wk.b, wk.iw, kinds, addrs, values, ratios, ranges, k, lp, out, status, reason, cp,
                        wk.rows)
            return wk.rows[:nf].copy() if nf else None
    else:
        passes = _python_passes()

        def task(lo, hi):
            return _solve_chunk(columns, lo, hi, ratios, ranges, k, out, status, reason, copies, passes)
    if len(bounds) <= 1:
        parts = [task(lo, hi) for lo, hi in bounds]
    else:
        # one task per thread, each taking the next chunk until none is left: the threads meet the GIL
        # once a chunk
        queue = iter(bounds)
        lock = threading.Lock()
        stop = threading.Event()

        def drain():
            done = []
            try:
                while not stop.is_set():
                    with lock:
                        b = next(queue, None)
                    if b is None:
                        break
                    done.append(task(*b))
            except BaseException:
                stop.set()                  # the other threads stop after their chunk
                raise
            return done

        ex = _executor()
        futures = [ex.submit(drain) for _ in range(min(_threads(), len(bounds)))]
        try:
            parts = [q for f in futures for q in f.result()]
        except BaseException:
            # an error in one thread, or an interrupt here: the others stop after their chunk, and this
            # call returns only once none of them reads the columns or writes the results any more (the
            # compiled chunks hold the arrays' addresses, not the arrays)
            stop.set()
            concurrent.futures.wait(futures)
            raise
    parts = [q for q in parts if q is not None]
    fallback = np.sort(np.concatenate(parts)) if parts else np.empty(0, dtype=np.int64)
    return status, reason, out, fallback


_COMPILED = hasattr(_prepare, "py_func")      # False: this source run by the interpreter (.interpreted)
if _COMPILED:
    from .native import (DTYPE_KINDS, address, call_loop, copy_bytes, loop_table, pointer_f4, pointer_f8, pointer_i1,  # noqa: F401,E402
                         pointer_i2, pointer_i4, pointer_i8, pointer_u1, pointer_u2, pointer_u4, pointer_u8)
else:
    _ufunc = _ufunc_numpy
