"""Fork-force profiles and the solver each one takes (thesis Eqs. 1-2, Appendix C).

A shift's fork force is one of

* a step to a constant force (``force_rise_ms`` = 0, the thesis's case): the
  exact closed form (:mod:`synchrosim.solvers.closed_form`);
* a ramp, rising linearly from 0 to ``fork_force_n`` in ``force_rise_ms`` and
  then held: the batched event solver
  (:func:`synchrosim.solvers.batched.solve_ramp_batch`), whose rows with a
  rise time of 0 run the closed form's own row kernel, so a step is the
  closed form bit for bit;
* a table of times and forces shared by all rows (:class:`ForceTable`),
  linear between its points and held outside them, in newtons or, scaled per
  row, as fractions of each row's ``fork_force_n``: the batched event solver
  (:func:`~synchrosim.solvers.batched.solve_table_batch`);
* a Python function of time: the scipy ODE solver
  (:mod:`synchrosim.solvers.ode`), one shift at a time.

After the last kink of a ramp or a table the force is constant and the closed
form finishes the run, so the statuses are decided exactly: ``synced``,
``not_synced_within_horizon``, ``never_synchronizes``.

This module also gives the lowest gear (engine) speed of a run under a
piecewise-linear force, exactly: the gear side, J_g w_g' = -s F(t) - a_g w_g -
b_g (Eq. 2), is linear and decoupled from the hub, so on each linear piece of
F its solution and its stationary point are closed forms
(:func:`gear_speed_min`).

Inputs and outputs are SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import interpreted

__all__ = ["ForceTable", "SCALE_BY", "solve_rows", "gear_speed_min", "describe_profile", "profile_of"]

#: The accepted values of a force table's per-row scale: None (the table is in newtons) or
#: ``"fork_force_n"`` (the table's forces are fractions [-] multiplied by each row's fork_force_n).
SCALE_BY = (None, "fork_force_n")


@dataclass(frozen=True, eq=False)
class ForceTable:
    """A fork-force table shared by every row of a batch or sweep.

    Linear between its points, held at its first value before the first time
    and at its last value after the last.

    Attributes
    ----------
    time_s : numpy.ndarray
        Strictly increasing times. [s]
    force : numpy.ndarray
        Forces at those times: [N], or fractions [-] of each row's
        ``fork_force_n`` when ``scale_by == "fork_force_n"``.
    scale_by : {None, "fork_force_n"}
        What the forces are multiplied by, per row.
    """

    time_s: np.ndarray
    force: np.ndarray
    scale_by: Optional[str] = None

    @property
    def scaled(self) -> bool:
        return self.scale_by is not None

    def describe(self) -> str:
        """One line with units, e.g. ``table of 3 point(s) over 0-20 ms, 0-2500 N, linear between points,
        held after 20 ms``."""
        t0, t1 = float(self.time_s[0]) * 1e3, float(self.time_s[-1]) * 1e3
        lo, hi = float(self.force.min()), float(self.force.max())
        unit = " x fork_force_n" if self.scaled else " N"
        span = f"{t0:g} ms" if self.time_s.size == 1 else f"{t0:g}-{t1:g} ms"
        return (f"table of {self.time_s.size} point(s) over {span}, {lo:g}-{hi:g}{unit}, "
                f"linear between points, held after {t1:g} ms")

    def spec(self) -> dict:
        """A JSON-ready description (the sweep's checkpoint hash includes it)."""
        return {"time_s": [float(x) for x in self.time_s], "force": [float(x) for x in self.force],
                "scale_by": self.scale_by}


def describe_profile(fork_force_n=None, force_rise_ms=0.0, table: Optional[ForceTable] = None,
                     function: bool = False) -> str:
    """The force profile of one shift in words, with units.

    >>> describe_profile(1500.0, 10.0)
    'ramp from 0 to 1500 N in 10 ms, then held'
    >>> describe_profile(1500.0)
    'step to 1500 N, held'
    """
    if function:
        return "a function of time [N]"
    if table is not None:
        return table.describe() + (f" (fork_force_n {fork_force_n:g} N)" if table.scaled else "")
    if force_rise_ms:
        return f"ramp from 0 to {fork_force_n:g} N in {force_rise_ms:g} ms, then held"
    return f"step to {fork_force_n:g} N, held"


def profile_of(fork_force_n=None, force_rise_ms=0.0, table: Optional[ForceTable] = None,
               function: bool = False) -> dict:
    """The force profile of one shift as a JSON-ready mapping with units in the keys."""
    if function:
        return {"kind": "function", "description": describe_profile(function=True)}
    if table is not None:
        out = {"kind": "table", "time_s": [float(x) for x in table.time_s],
               ("force_fraction" if table.scaled else "force_n"): [float(x) for x in table.force]}
        if table.scaled:
            out["scale_by"] = table.scale_by
            out["fork_force_n"] = float(fork_force_n)
        out["description"] = describe_profile(fork_force_n, table=table)
        return out
    kind = "ramp" if force_rise_ms else "step"
    return {"kind": kind, "fork_force_n": float(fork_force_n), "force_rise_ms": float(force_rise_ms),
            "description": describe_profile(fork_force_n, force_rise_ms)}


def _table_rows(c, table: ForceTable, fork_force):
    """Per-row breakpoints (n, m) and forces (n, m) [N] of a shared table."""
    n = np.asarray(c.gap0).size
    times = np.broadcast_to(table.time_s, (n, table.time_s.size))
    scale = np.asarray(fork_force, dtype=float).reshape(-1, 1) if table.scaled else 1.0
    forces = np.broadcast_to(table.force * scale, (n, table.force.size))
    return times, forces


def solve_rows(c, fork_force, horizon, *, rise_time=None, table: Optional[ForceTable] = None, invalid=None,
               rtol=None, atol=None):
    """Solve the rows of :class:`~synchrosim.model.ShiftCoefficients` ``c`` under their force profile.

    Parameters
    ----------
    c : ShiftCoefficients
    fork_force : array_like
        Each row's constant force, the force its ramp reaches, or the scale
        of a table with ``scale_by``. [N]
    horizon : float or array_like
        Longest time simulated. [s]
    rise_time : array_like, optional
        Each row's ramp time (0: a step). [s]
    table : ForceTable, optional
        A table shared by all rows (then ``rise_time`` must be absent or 0).
    invalid : array of bool, optional
        Rows to skip (status ``invalid``).

    Returns
    -------
    dict of arrays
        The keys of :func:`closed_form.solve_constant_force`, plus
        ``omega_gear_min`` [rad/s] (the lowest gear speed from 0 to t_end)
        and ``solver`` (``"closed_form"`` or ``"batched"``).
    """
    force = np.asarray(fork_force, dtype=float)
    tol = {}
    if rtol is not None:
        tol["rtol"] = rtol
    if atol is not None:
        tol["atol"] = atol
    ramp = rise_time is not None and np.any(np.asarray(rise_time) != 0.0)
    if table is None and not ramp:
        # the thesis's step: the closed form, exactly as a constant force has always been solved; a few
        # rows (one shift, its design checks) by the same source interpreted, which needs no numba
        rows = np.broadcast_shapes(np.shape(c.gap0), np.shape(force), np.shape(horizon))
        if interpreted.use_interpreted(math.prod(rows)):
            solve_constant_force = interpreted.solve_constant_force
        else:
            from .closed_form import solve_constant_force
        raw = solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), horizon, invalid=invalid)
        # constant force: the gear speed is monotone (1-D autonomous ODE), so its minimum is at an end
        raw["omega_gear_min"] = np.minimum(c.omega_gear0, raw["omega_gear_end"])
        raw["solver"] = "closed_form"
        return raw
    from . import batched

    if table is not None:
        scale = force if table.scaled else 1.0
        raw = batched.solve_table_batch(*batched.coefficient_arrays(c), table.time_s, table.force, horizon,
                                        scale=scale, invalid=invalid, **tol)
        times, forces = _table_rows(c, table, force)
    else:
        rise = np.asarray(rise_time, dtype=float)
        raw = batched.solve_ramp_batch(*batched.coefficient_arrays(c), force, rise, horizon, invalid=invalid, **tol)
        n = np.asarray(c.gap0).size
        rise_n = np.broadcast_to(rise, (n,))
        times = np.stack([np.zeros(n), rise_n], axis=1)
        forces = np.stack([np.zeros(n), np.broadcast_to(force, (n,))], axis=1)
    wmin = gear_speed_min(c, times, forces, raw["t_end"], raw["omega_gear_end"])
    if table is None:
        # a step row: the closed form's own formula, so that it is identical to a constant-force run
        step = rise_n == 0.0
        wmin = np.where(step, np.minimum(c.omega_gear0, raw["omega_gear_end"]), wmin)
    raw["omega_gear_min"] = wmin
    raw["solver"] = "batched"
    return raw


def _e1_e2(k, tau):
    """E1 = (1 - e^{-k tau})/k and E2 = (tau - E1)/k, stable as k tau -> 0 (E1 -> tau, E2 -> tau^2/2)."""
    x = k * tau
    small = np.abs(x) < 1e-3
    with np.errstate(divide="ignore", invalid="ignore"):
        e1 = np.where(small, tau * (1.0 - x / 2.0 + x * x / 6.0 - x ** 3 / 24.0),
                      -np.expm1(-x) / np.where(k == 0.0, 1.0, k))
        e2 = np.where(small, tau * tau * (0.5 - x / 6.0 + x * x / 24.0 - x ** 3 / 120.0 + x ** 4 / 720.0),
                      (tau - e1) / np.where(k == 0.0, 1.0, k))
    return e1, e2


def gear_speed_min(c, times, forces, t_end, omega_gear_end):
    """Lowest gear speed from 0 to ``t_end`` under a piecewise-linear force, exactly. [rad/s]

    The gear side (Eq. 2), J_g w' = -s F(t) - (a_g w + b_g), is linear in w
    and does not depend on the hub. On a piece where F = F_a + m tau, with
    k = a_g/J_g, c0 = -(s F_a + b_g)/J_g, c1 = -s m/J_g and d = c0 - k w_a
    (the slope at the piece's start):

        w(tau)  = w_a e^{-k tau} + c0 E1(tau) + c1 E2(tau),
        w'(tau) = d e^{-k tau} + c1 E1(tau),

    E1 = (1 - e^{-k tau})/k, E2 = (tau - E1)/k, and w' = 0 at
    tau* = log1p(-d k/c1)/k (-d/c1 when k = 0). Where the force is constant
    the speed is monotone, so the minimum is the least of the start, the end,
    each piece's ends and its stationary point inside the run.

    Parameters
    ----------
    c : ShiftCoefficients
    times, forces : array (n, m)
        Each row's breakpoints [s] (increasing) and forces there [N]; held
        outside.
    t_end : array (n,)
        End of each run. [s]
    omega_gear_end : array (n,)
        Gear speed at the end (from the solver). [rad/s]
    """
    w0 = np.asarray(c.omega_gear0, dtype=float)
    n = w0.size
    s = np.broadcast_to(np.asarray(c.sync_torque_per_force, dtype=float), (n,))
    a = np.broadcast_to(np.asarray(c.gear_drag_linear, dtype=float), (n,))
    b = np.broadcast_to(np.asarray(c.gear_drag_constant, dtype=float), (n,))
    j = np.broadcast_to(np.asarray(c.gear_inertia, dtype=float), (n,))
    t_end = np.asarray(t_end, dtype=float)
    k = a / j
    best = np.minimum(w0, omega_gear_end)
    times = np.asarray(times, dtype=float)
    forces = np.asarray(forces, dtype=float)
    m = times.shape[1]
    # pieces: held first value on [0, T_0], then each linear piece [T_i, T_i+1]; after T_m-1 the
    # force is constant and the speed monotone up to the end (whose value is omega_gear_end)
    starts = [np.zeros(n)] + [times[:, i] for i in range(m - 1)]
    ends = [times[:, 0]] + [times[:, i + 1] for i in range(m - 1)]
    f_at = [forces[:, 0]] + [forces[:, i] for i in range(m - 1)]
    slopes = [np.zeros(n)]
    for i in range(m - 1):
        with np.errstate(divide="ignore", invalid="ignore"):
            slopes.append((forces[:, i + 1] - forces[:, i]) / (times[:, i + 1] - times[:, i]))
    w = w0.copy()
    t_now = np.zeros(n)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for lo, hi, fa, sl in zip(starts, ends, f_at, slopes):
            lo_c = np.maximum(lo, t_now)
            hi_c = np.minimum(hi, t_end)
            length = hi_c - lo_c
            live = np.isfinite(length) & (length > 0.0)
            if not live.any():
                t_now = np.maximum(t_now, np.minimum(hi, t_end))
                continue
            f_s = fa + sl * (lo_c - lo)
            c0 = -(s * f_s + b) / j
            c1 = -s * sl / j
            d = c0 - k * w
            # stationary point inside the piece
            ratio = np.where(c1 != 0.0, -d / np.where(c1 != 0.0, c1, 1.0), -1.0)
            x = ratio * k
            factor = np.where(np.abs(x) > 1e-12, np.log1p(np.where(x > -1.0, x, np.nan))
                              / np.where(np.abs(x) > 1e-12, x, 1.0), 1.0 - x / 2.0)
            tau_star = ratio * factor
            e1, e2 = _e1_e2(k, length)
            w_end = w * np.exp(-k * length) + c0 * e1 + c1 * e2
            inside = live & np.isfinite(tau_star) & (tau_star > 0.0) & (tau_star < length)
            if inside.any():
                ts_ = np.where(inside, tau_star, 0.0)
                s1, s2 = _e1_e2(k, ts_)
                w_star = w * np.exp(-k * ts_) + c0 * s1 + c1 * s2
                best = np.where(inside, np.minimum(best, w_star), best)
            best = np.where(live, np.minimum(best, w_end), best)
            w = np.where(live, w_end, w)
            t_now = np.where(live, hi_c, np.maximum(t_now, np.minimum(hi, t_end)))
    return np.where(np.isfinite(omega_gear_end), best, np.nan)


def _e1_e2_scalar(k, tau):
    x = k * tau
    if abs(x) < 1e-3:
        return (tau * (1.0 - x / 2.0 + x * x / 6.0 - x ** 3 / 24.0),
                tau * tau * (0.5 - x / 6.0 + x * x / 24.0 - x ** 3 / 120.0 + x ** 4 / 720.0))
    e1 = -math.expm1(-x) / k
    return e1, (tau - e1) / k


def scalar_gear_speed_min(c, times, forces, t_end, omega_gear_end) -> float:
    """:func:`gear_speed_min` of one shift (``c`` with arrays of length 1), in plain floats. [rad/s]"""
    if not (math.isfinite(t_end) and math.isfinite(omega_gear_end)):
        return math.nan
    w = float(np.ravel(c.omega_gear0)[0])
    s = float(np.ravel(c.sync_torque_per_force)[0])
    a = float(np.ravel(c.gear_drag_linear)[0])
    b = float(np.ravel(c.gear_drag_constant)[0])
    j = float(np.ravel(c.gear_inertia)[0])
    k = a / j
    tt = [float(x) for x in np.ravel(times)]
    ff = [float(x) for x in np.ravel(forces)]
    best = min(w, omega_gear_end)
    pieces = [(0.0, tt[0], ff[0], 0.0)] + [(tt[i], tt[i + 1], ff[i], (ff[i + 1] - ff[i]) / (tt[i + 1] - tt[i]))
                                          for i in range(len(tt) - 1)]
    t_now = 0.0
    for lo, hi, fa, sl in pieces:
        lo_c, hi_c = max(lo, t_now), min(hi, t_end)
        length = hi_c - lo_c
        if not length > 0.0:
            continue
        f_s = fa + sl * (lo_c - lo)
        c0 = -(s * f_s + b) / j
        c1 = -s * sl / j
        d = c0 - k * w
        if c1 != 0.0:
            ratio = -d / c1
            x = ratio * k
            if x > -1.0:
                tau = ratio * (math.log1p(x) / x if abs(x) > 1e-12 else 1.0 - x / 2.0)
                if 0.0 < tau < length:
                    e1, e2 = _e1_e2_scalar(k, tau)
                    best = min(best, w * math.exp(-k * tau) + c0 * e1 + c1 * e2)
        e1, e2 = _e1_e2_scalar(k, length)
        w = w * math.exp(-k * length) + c0 * e1 + c1 * e2
        best = min(best, w)
        t_now = hi_c
    return best


def simulate_one(c, times, forces, horizon, *, traces=True, n_points=400):
    """One shift (``c`` with arrays of length 1) under a force table (a ramp: ``([0, rise], [0, F])``;
    a constant: ``([0], [F])``) by the batched event solver, traces from the same solve.

    Returns a dict: ``status`` (name), ``reason`` (text), the scalars of
    :func:`closed_form.solve_constant_force` (``t_sync`` NaN unless synced),
    ``omega_gear_min`` [rad/s], and ``time`` [s], ``omega_gear``,
    ``omega_hub`` [rad/s], ``fork_force`` [N] (None without ``traces``).
    """
    from . import batched

    tt = np.ascontiguousarray(times, dtype=np.float64)
    ff = np.ascontiguousarray(forces, dtype=np.float64)
    args = [float(np.ravel(x)[0]) for x in batched.coefficient_arrays(c)]
    grid = None if traces else np.empty(0)
    res = batched.solve_piecewise_traces(*args, tt, ff, float(horizon), n_points=int(n_points), trace_times=grid)
    if not traces:
        res["time"] = res["omega_gear"] = res["omega_hub"] = res["fork_force"] = None
    elif res["t_end"] == 0.0:                  # synced at once: one sample, as the closed form's traces
        for k in ("time", "omega_gear", "omega_hub", "fork_force"):
            res[k] = res[k][:1]
    res["omega_gear_min"] = scalar_gear_speed_min(c, tt, ff, res["t_end"], res["omega_gear_end"])
    return res
