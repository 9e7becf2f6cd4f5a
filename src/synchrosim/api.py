"""The public entry points: :func:`simulate_shift` and :func:`solve_batch`.

Inputs cross this boundary in the units engineers quote (rpm, N, mm) with
the unit in the name; everything inside is SI.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import numbers
from collections.abc import Mapping

import numpy as np

from .errors import InputError, check_scalar, describe_range
from .model import RPM, shift_coefficients
from .params import ParameterSet, load_params
from .result import ShiftResult, energies_from, energy_dissipated

__all__ = ["simulate_shift", "solve_batch", "INPUT_COLUMNS", "OUTPUT_COLUMNS", "MAX_FORK_FORCE_N",
           "FORCE_TABLE_FORMS"]

#: Largest fork force accepted, in every form (a constant, a table, a function of time) and by both
#: solvers [N]. No synchronizer comes near it (the thesis's blocker ring yields at about 17.8 kN);
#: far above it a shift lasts less than a microsecond and rounding, not physics, sets the energies.
MAX_FORK_FORCE_N = 100e3

#: The forms of a time-varying fork force, as shown in error messages.
FORCE_TABLE_FORMS = (
    "a function of time t [s] returning newtons; "
    "a mapping {'time_s': [...], 'force_n': [...]} (or a DataFrame with those columns); "
    "a pair (times_s, forces_n) of two equal-length sequences of 1 or of 3 or more points; "
    "or an array of shape (n, 2), n != 2, whose rows are (time_s, force_n). "
    "A table of exactly 2 points must use the mapping: as a pair or as rows it could be read either way")

#: Scenario columns of a batch (and keyword arguments of simulate_shift).
INPUT_COLUMNS = ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n", "mu_cone",
                 "cone_diameter_mm", "n_cones")
REQUIRED_COLUMNS = ("shift_from", "shift_to")
#: Result columns a batch adds after the input columns.
OUTPUT_COLUMNS = ("status", "reason", "t_sync_s", "omega_gear_end_rad_s", "omega_hub_end_rad_s",
                  "energy_dissipated_j", "cone_friction_energy_j", "fork_loss_energy_j",
                  "specific_power_w_mm2", "cone_specific_power_w_mm2", "engine_drag_energy_j",
                  "car_drag_energy_j", "t_end_s", "engine_rpm_end", "engine_rpm_min", "error")

# name -> (lo, lo_open, hi, unit, integer); upper bounds of gears come from the gearbox
_RULES = {
    "shift_from": (1, False, None, "", True),
    "shift_to": (1, False, None, "", True),
    "engine_rpm": (0.0, True, 1e5, "rpm", False),
    "delta_rpm": (0.0, False, 1e5, "rpm", False),
    "fork_force_n": (0.0, False, MAX_FORK_FORCE_N, "N", False),
    "mu_cone": (0.0, True, None, "", False),
    "cone_diameter_mm": (0.0, True, None, "mm", False),
    "n_cones": (1, False, 8, "", True),
}


def _rule_range(name, n_gears) -> str:
    lo, lo_open, hi, unit, integer = _RULES[name]
    if name in ("shift_from", "shift_to"):
        hi = n_gears
    rng = describe_range(lo, hi, lo_open, False, unit)
    return rng + (" (a whole number)" if integer else "")


def _defaults(params: ParameterSet) -> dict:
    sc, syn = params.scenario, params.synchronizer
    return {
        "shift_from": sc.shift_from, "shift_to": sc.shift_to,
        "engine_rpm": sc.engine_speed / RPM, "delta_rpm": sc.speed_deficit / RPM,
        "fork_force_n": sc.fork_force, "mu_cone": syn.mu_cone,
        "cone_diameter_mm": syn.cone_diameter * 1e3, "n_cones": syn.n_cones,
    }


def _validate(cols: dict, params: ParameterSet, messages: np.ndarray) -> np.ndarray:
    """Mark invalid rows; write the first problem of each into ``messages``. Returns the mask."""
    n_gears = params.gearbox.n_gears
    bad_any = messages != ""
    for name, (lo, lo_open, hi, unit, integer) in _RULES.items():
        v = cols[name]
        if name in ("shift_from", "shift_to"):
            hi = n_gears
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(v) | ((v <= lo) if lo_open else (v < lo))
            if hi is not None:
                bad |= v > hi
            if integer:
                bad |= np.isfinite(v) & (v != np.round(v))
        new = bad & ~bad_any
        if new.any():
            rng = _rule_range(name, n_gears)
            u = f" {unit}" if unit else ""
            for i in np.flatnonzero(new):
                if np.isnan(v[i]):
                    messages[i] = f"{name} = nan (missing or not a number); allowed range {rng}"
                elif integer and np.isfinite(v[i]) and v[i] != np.round(v[i]):
                    messages[i] = f"{name} = {_fmt(v[i])}{u} is not a whole number; allowed range {rng}"
                else:
                    messages[i] = f"{name} = {_fmt(v[i])}{u} is outside the allowed range {rng}"
            bad_any |= new
    same = ~bad_any & (cols["shift_from"] == cols["shift_to"])
    for i in np.flatnonzero(same):
        messages[i] = (f"shift_from = shift_to = {_fmt(cols['shift_to'][i])}: a shift needs two "
                       f"different gears in [1, {n_gears}]")
    bad_any |= same
    # a downshift must not ask the gear to start at or below zero speed
    ok = ~bad_any
    if ok.any():
        ratios = np.asarray(params.gearbox.ratios)
        f = np.where(ok, cols["shift_from"], 1).astype(np.int64) - 1
        t = np.where(ok, cols["shift_to"], 2).astype(np.int64) - 1
        target_rpm = cols["engine_rpm"] * ratios[t] / ratios[f]
        down = ok & (t < f) & (cols["delta_rpm"] >= target_rpm)
        for i in np.flatnonzero(down):
            messages[i] = (f"delta_rpm = {_fmt(cols['delta_rpm'][i])} rpm is outside the allowed range "
                           f"[0, {target_rpm[i]:.6g}) rpm: a downshift's deficit must be below its "
                           f"target engine speed")
        bad_any |= down
    return bad_any


def _fmt(x) -> str:
    x = float(x)
    return repr(x) if not math.isfinite(x) else f"{x:g}"


def _show(value) -> str:
    """A value as the user would write it: no numpy reprs such as ``np.float64(nan)``."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (np.str_, np.bytes_)):
        return repr(value.item())
    if isinstance(value, (np.generic, datetime.timedelta, datetime.date)):
        return str(value)
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _not_real(value):
    """What ``value`` is if it is not a real number (that float() would still accept or mangle), else None."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)):
        return "a boolean (True/False)"
    if isinstance(value, (complex, np.complexfloating)):
        return "a complex number"
    if isinstance(value, (datetime.timedelta, np.timedelta64)):
        return "a time span"
    if isinstance(value, (datetime.date, np.datetime64)):
        return "a date"
    if isinstance(value, (str, bytes, np.str_, np.bytes_)):
        return "text"
    if isinstance(value, numbers.Real):
        return None
    if value is None:
        return "missing (None)"
    return f"a {type(value).__name__}"


def _real(name, value, unit="") -> float:
    """``value`` as a float if it is a real number; an InputError naming ``name`` otherwise.

    Booleans, complex numbers, time spans, dates and text are refused, although
    ``float()`` or numpy would turn some of them into numbers silently.
    """
    kind = _not_real(value)
    if kind is not None:
        u = f" of {unit}" if unit else ""
        raise InputError(f"{name} = {_show(value)} is {kind}; expected a real number{u}")
    return float(value)


def _solve_columns(cols: dict, horizon_s: float, params: ParameterSet, invalid: np.ndarray):
    """Run the closed-form kernel on validated SI-converted columns."""
    from .solvers.closed_form import solve_constant_force

    d = _defaults(params)
    safe = {k: np.where(invalid, d[k], v) if invalid.any() else v for k, v in cols.items()}
    c = shift_coefficients(params, safe["shift_from"], safe["shift_to"], safe["engine_rpm"] * RPM,
                           safe["delta_rpm"] * RPM, safe["mu_cone"], safe["cone_diameter_mm"] * 1e-3,
                           safe["n_cones"])
    force = safe["fork_force_n"]
    raw = solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), horizon_s, invalid=invalid)
    return c, raw


def _as_column(name, value, n, default):
    """A numeric column of length n from a user value (scalar or array)."""
    if value is None:
        return np.full(n, float(default))
    arr = np.asarray(value)
    if arr.ndim == 0:
        arr = np.full(n, arr)
    return arr


def simulate_shift(shift_from=None, shift_to=None, *, engine_rpm=None, delta_rpm=None, fork_force_n=None,
                   mu_cone=None, cone_diameter_mm=None, n_cones=None, horizon_s=10.0, params=None,
                   traces=True, n_points=400, solver="auto"):
    """Simulate one shift (thesis Eqs. 1-2, Appendix C) and say what happened.

    Parameters
    ----------
    shift_from, shift_to : int, optional
        Gears (1-based); the parameter set's scenario by default.
    engine_rpm : float, optional
        Engine speed at the start of the shift. [rpm]
    delta_rpm : float, optional
        Engine speed still to synchronize when the fork engages. [rpm]
    fork_force_n : float, callable, mapping or array, optional
        Constant fork force [N]; or a function of time [s] -> [N]; or a table
        of times [s] and forces [N] (linear between points, held at its first
        value before and its last value after), given in a form that cannot be
        misread: ``{"time_s": [...], "force_n": [...]}`` (or a DataFrame with
        those columns); a pair ``(times_s, forces_n)`` of two equal-length
        sequences of 1 or of 3 or more points; or an array of shape (n, 2),
        n != 2, whose rows are (time_s, force_n). A 2-point table must use the
        mapping (as a pair or as rows it reads either way). Every force is in
        [0, :data:`MAX_FORK_FORCE_N`] = [0, 100000] N. A time-varying force is
        solved by the ODE solver.
    mu_cone : float, optional
        Cone friction coefficient. [-]
    cone_diameter_mm : float, optional
        Mean cone diameter. [mm]
    n_cones : int, optional
        Number of cones. [-]
    horizon_s : float
        Longest time simulated. [s]
    params : str, path or ParameterSet, optional
        Parameter set (default: the thesis's, ``antonini2016``).
    traces : bool
        Compute speed traces (``n_points`` samples to the end of the run).
    solver : {"auto", "closed_form", "ode"}
        ``auto`` uses the exact closed form for a constant force and the ODE
        solver for a time-varying one; ``closed_form`` with a time-varying
        force is an error.

    Returns
    -------
    ShiftResult

    Examples
    --------
    The thesis's Fig. 5-4 (upshift 1->2, 9000 rpm, 500 rpm, 1500 N):

    >>> r = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
    >>> r.status, round(r.t_sync, 7)
    ('synced', 0.0336495)
    """
    params = load_params(params)
    horizon_s = check_scalar("horizon_s", _real("horizon_s", horizon_s, "s"), lo=0.0, lo_open=True, unit="s")
    n_points = int(check_scalar("n_points", _real("n_points", n_points), lo=2, hi=1_000_000, integer=True))
    if not isinstance(solver, str) or solver not in ("auto", "closed_form", "ode"):
        raise InputError(f"solver = {_show(solver)}; choose one of: auto, closed_form, ode")
    d = _defaults(params)
    given = {"shift_from": shift_from, "shift_to": shift_to, "engine_rpm": engine_rpm,
             "delta_rpm": delta_rpm, "mu_cone": mu_cone, "cone_diameter_mm": cone_diameter_mm,
             "n_cones": n_cones}
    force_fn, breakpoints, constant_force, const_after = _force_input(fork_force_n, d["fork_force_n"])
    if solver == "closed_form" and constant_force is None:
        raise InputError("solver = 'closed_form' solves a constant fork force only, and fork_force_n varies "
                         "in time (a table or a function): use solver = 'ode' (or 'auto', which chooses it)")
    values = {}
    for k, v in given.items():
        v = d[k] if v is None else v
        values[k] = _real(k, v, _RULES[k][3]) + 0.0      # + 0.0: an input of -0.0 is reported as 0
    values["fork_force_n"] = constant_force if constant_force is not None else 0.0
    cols = {k: np.array([v]) for k, v in values.items()}
    messages = np.array([""], dtype=object)
    if _validate(cols, params, messages)[0]:
        raise InputError(messages[0])
    inputs = {k: (int(values[k]) if k in ("shift_from", "shift_to", "n_cones") else values[k])
              for k in INPUT_COLUMNS}
    if constant_force is None:
        inputs["fork_force_n"] = "time-varying"
    # the friction area follows the scenario's geometry (A = n_cones pi D_m b_w) unless the set gives one
    area = params.synchronizer.area(values["n_cones"], values["cone_diameter_mm"] * 1e-3)
    use_ode = solver == "ode" or constant_force is None
    if not use_ode:
        c, raw = _solve_columns(cols, horizon_s, params, np.zeros(1, dtype=bool))
        one = {k: (v[0].item() if isinstance(v, np.ndarray) else v) for k, v in raw.items()}
        from .solvers.closed_form import REASON_TEXT, STATUS_NAMES, speed_traces

        status = STATUS_NAMES[one["status"]]
        reason = REASON_TEXT[one["reason"]]
        t_sync = one["t_sync"] if status == "synced" else None
        time = wg = wh = ff = None
        if traces:
            time = np.linspace(0.0, one["t_end"], n_points) if one["t_end"] > 0 else np.zeros(1)
            f = values["fork_force_n"]
            wg, wh = speed_traces(time, c.omega_gear0[0], c.omega_hub0[0],
                                  *[float(np.ravel(x)[0]) for x in c.kernel_args(f)])
            ff = np.full_like(time, f)
        solver_name = "closed_form"
    else:
        from .solvers.closed_form import REASON_TEXT
        from .solvers.ode import solve_time_varying

        c = shift_coefficients(params, cols["shift_from"], cols["shift_to"], cols["engine_rpm"] * RPM,
                               cols["delta_rpm"] * RPM, cols["mu_cone"], cols["cone_diameter_mm"] * 1e-3,
                               cols["n_cones"])
        constant_after = 0.0 if force_fn is None else const_after
        if force_fn is None:
            f0 = values["fork_force_n"]
            force_fn = lambda t: f0  # noqa: E731
        res = solve_time_varying(
            force_fn, breakpoints, omega_gear0=c.omega_gear0[0], omega_hub0=c.omega_hub0[0], gap0=c.gap0[0],
            gear_inertia=c.gear_inertia[0], gear_drag_linear=c.gear_drag_linear[0],
            gear_drag_constant=c.gear_drag_constant[0], hub_inertia=c.hub_inertia,
            hub_drag_quadratic=c.hub_drag_quadratic, hub_drag_linear=c.hub_drag_linear,
            hub_drag_constant=c.hub_drag_constant, sync_torque_per_force=c.sync_torque_per_force[0],
            fork_torque_per_force=c.fork_torque_per_force, horizon=horizon_s, constant_after=constant_after,
            n_points=n_points)
        one = dict(res)
        status = res["status"]
        reason = REASON_TEXT[res["reason"]]
        t_sync = res["t_sync"] if status == "synced" else None
        time = wg = wh = ff = None
        if traces:
            time, wg, wh = res["time"], res["omega_gear"], res["omega_hub"]
            ff = np.array([force_fn(t) for t in time], dtype=float)
        solver_name = "ode"
    one = {k: (v + 0.0 if isinstance(v, float) else v) for k, v in one.items()}   # no -0.0 in any report
    energies = energies_from(one, area, t_sync)
    energies = dataclasses.replace(energies, **{f.name: getattr(energies, f.name) + 0.0
                                                for f in dataclasses.fields(energies)})
    rpm_end = one["omega_gear_end"] * float(c.ratio_to[0]) / RPM
    # lowest engine speed: min(start, end) at constant force (monotone), the ODE trajectory's minimum otherwise
    wg_min = one.get("omega_gear_min", min(float(c.omega_gear0[0]), one["omega_gear_end"]))
    rpm_min = wg_min * float(c.ratio_to[0]) / RPM
    return ShiftResult(status=status, reason=reason, t_sync=t_sync, t_end=float(one["t_end"]),
                       omega_gear_end=float(one["omega_gear_end"]), omega_hub_end=float(one["omega_hub_end"]),
                       engine_rpm_end=float(rpm_end), engine_rpm_min=float(rpm_min) + 0.0, energies=energies,
                       inputs=inputs, params=params,
                       solver=solver_name, time=time, omega_gear=wg, omega_hub=wh, fork_force=ff,
                       friction_area_mm2=None if area is None else float(area) * 1e6,
                       friction_area_source=params.synchronizer.friction_area_source)


def _force_range() -> str:
    return describe_range(0.0, MAX_FORK_FORCE_N, unit="N")


def _table_column(label, seq) -> np.ndarray:
    """One column of a force table as floats; text, booleans, complex numbers and time spans are refused."""
    try:
        arr = np.asarray(seq)
    except (TypeError, ValueError):
        raise InputError(f"fork force table: {label} must be a sequence of numbers") from None
    if arr.ndim != 1:
        raise InputError(f"fork force table: {label} must be a flat sequence of numbers, got shape {arr.shape}")
    if arr.dtype.kind not in "iuf":
        for x in arr.ravel():
            kind = _not_real(x)
            if kind is not None:
                raise InputError(f"fork force table: {label} holds {_show(x)}, which is {kind}; "
                                 f"expected real numbers")
        arr = arr.astype(np.float64)
    return arr.astype(np.float64)


def _force_table(value):
    """(times [s], forces [N]) of a tabulated force given in one of the unambiguous forms (see FORCE_TABLE_FORMS)."""
    import pandas as pd

    if isinstance(value, np.ndarray) and value.ndim == 0:
        return None                      # a number
    forms = f"accepted forms of fork_force_n: a number [N]; {FORCE_TABLE_FORMS}"
    if isinstance(value, (Mapping, pd.DataFrame)):
        keys = [str(k) for k in value.keys()]
        unknown = [k for k in keys if k not in ("time_s", "force_n")]
        if unknown:
            from .errors import nearest_key

            hint = nearest_key(unknown[0], ["time_s", "force_n"])
            raise InputError(f"fork force table: unknown key '{unknown[0]}' ({hint}); "
                             f"a table has exactly the keys time_s [s] and force_n [N]")
        missing = [k for k in ("time_s", "force_n") if k not in keys]
        if missing:
            raise InputError(f"fork force table lacks the key {missing[0]}; a table has exactly the keys "
                             f"time_s [s] and force_n [N]")
        return _table_column("time_s", value["time_s"]), _table_column("force_n", value["force_n"])
    if isinstance(value, (tuple, list)) and len(value) == 2 and all(
            isinstance(v, (tuple, list, np.ndarray, pd.Series)) and np.ndim(v) == 1 for v in value):
        n_t, n_f = len(value[0]), len(value[1])
        if n_t != n_f:
            raise InputError(f"fork force table: {n_t} times but {n_f} forces; they must match")
        if n_t == 2:
            raise InputError(f"fork_force_n = {_show(value)} is ambiguous: two sequences of two numbers read "
                             f"as (times, forces) or as two (time, force) rows give different forces. Give "
                             f"{{'time_s': [t0, t1], 'force_n': [f0, f1]}}. {forms}")
        return _table_column("times_s", value[0]), _table_column("forces_n", value[1])
    if isinstance(value, (tuple, list, np.ndarray)):
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError):
            arr = None
        if arr is None or arr.ndim != 2 or arr.dtype.kind == "O":
            raise InputError(f"fork_force_n = {_show(value)} is not a force table. {forms}")
        if arr.shape == (2, 2):
            raise InputError(f"fork_force_n: a 2 x 2 array is ambiguous (rows or columns could be the times). "
                             f"Give {{'time_s': [t0, t1], 'force_n': [f0, f1]}}. {forms}")
        if arr.shape[1] == 2:
            return _table_column("time_s", arr[:, 0]), _table_column("force_n", arr[:, 1])
        if arr.shape[0] == 2:
            return _table_column("times_s", arr[0]), _table_column("forces_n", arr[1])
        raise InputError(f"fork_force_n: an array of shape {arr.shape} is not a force table. {forms}")
    return None


def _force_input(value, default):
    """Return (force function or None, breakpoints, constant force or None, time after which it is constant).

    Every force (a constant, each table point, each value a function returns)
    must be a real number in [0, MAX_FORK_FORCE_N] N.
    """
    if value is None:
        value = default
    rng = _force_range()
    if callable(value) and not isinstance(value, type):
        def fn(t, _f=value):
            out = _f(t)
            kind = _not_real(out)
            if kind is None and isinstance(out, np.ndarray) and out.ndim != 0:
                kind = f"an array of shape {out.shape}"
            if kind is not None:
                raise InputError(f"the fork force function returned {_show(out)} at t = {t:g} s, which is "
                                 f"{kind}; it must return a number of newtons in {rng}")
            f = float(out)
            if not (math.isfinite(f) and 0.0 <= f <= MAX_FORK_FORCE_N):
                raise InputError(f"the fork force function returned {_fmt(f)} N at t = {t:g} s; allowed range {rng}")
            return f
        return fn, [], None, None
    table = _force_table(value)
    if table is not None:
        times, forces = table
        if times.size < 1:
            raise InputError("fork force table is empty: give at least one (time_s, force_n) point")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(forces))):
            raise InputError("fork force table contains NaN or infinite values")
        if np.any(np.diff(times) <= 0):
            i = int(np.flatnonzero(np.diff(times) <= 0)[0])
            raise InputError(f"fork force table: times_s must be strictly increasing; point {i + 2} "
                             f"({_fmt(times[i + 1])} s) follows {_fmt(times[i])} s")
        bad = (forces < 0) | (forces > MAX_FORK_FORCE_N)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InputError(f"fork force table: force {_fmt(forces[i])} N at t = {_fmt(times[i])} s is outside "
                             f"the allowed range {rng}")
        return (lambda t: float(np.interp(t, times, forces))), list(times), None, float(times[-1])
    kind = _not_real(value)
    if kind is not None:
        raise InputError(f"fork_force_n = {_show(value)} is {kind}; expected a number [N] in {rng}, "
                         f"or a time-varying force: {FORCE_TABLE_FORMS}")
    return None, [], float(value) + 0.0, 0.0


def _columns_from_cases(cases):
    """Split a DataFrame or mapping into {name: 1-D array}, checking lengths."""
    import pandas as pd

    if isinstance(cases, pd.DataFrame):
        if cases.columns.duplicated().any():
            dup = str(cases.columns[cases.columns.duplicated()][0])
            raise InputError(f"cases have the column '{dup}' twice; give each column once")
        data = {str(k): cases[k].to_numpy() for k in cases.columns}
    elif isinstance(cases, Mapping):
        data = {}
        for k, v in cases.items():
            try:
                data[str(k)] = np.asarray(v)
            except (TypeError, ValueError):    # numpy refuses ragged nested lists
                raise InputError(f"column '{k}' is ragged (its entries are sequences of different lengths); "
                                 f"give one number per case") from None
    else:
        raise InputError(f"cases must be a pandas DataFrame or a mapping of column arrays, "
                         f"got {type(cases).__name__}")
    lengths = {k: (1 if v.ndim == 0 else len(v)) for k, v in data.items()}
    for k, v in data.items():
        if v.ndim > 1:
            raise InputError(f"column '{k}' must be one-dimensional, got shape {v.shape}")
    sizes = {n for n in lengths.values() if n != 1} or {1}
    if len(sizes) > 1:
        detail = ", ".join(f"{k}: {n}" for k, n in lengths.items())
        raise InputError(f"case columns have different lengths ({detail}); they must match")
    n = sizes.pop()
    data = {k: (np.repeat(v, n) if v.ndim == 1 and len(v) == 1 and n != 1 else v) for k, v in data.items()}
    return data, n


def _cell(value) -> str:
    """A cell as the user wrote it (no numpy repr)."""
    if isinstance(value, np.generic):
        value = value.item()
    return repr(value)


def _numeric(name, arr, messages, n_gears):
    """Float version of a column; cells that are not real numbers get a message.

    Numeric text is read as a number; booleans, complex numbers, time spans,
    dates, lists and other objects are refused (numpy and pandas would turn
    some of them into numbers silently).
    """
    def refuse(i, text, kind=None):
        if messages[i] == "":
            what = f"is {kind}, not a number" if kind else "is not a number"
            messages[i] = f"{name} = {text} {what}; allowed range {_rule_range(name, n_gears)}"

    if arr.dtype.kind in "fiu":
        return arr.astype(np.float64)
    kinds = {"b": "a boolean (True/False)", "c": "a complex number", "m": "a time span", "M": "a date"}
    if arr.dtype.kind in kinds:
        for i in range(len(arr)):
            refuse(i, _show(arr[i]), kinds[arr.dtype.kind])
        return np.full(arr.shape, np.nan)
    import pandas as pd

    raw = pd.Series(arr, dtype=object)
    mixed = pd.api.types.infer_dtype(raw, skipna=True) not in (
        "string", "integer", "floating", "mixed-integer-float", "decimal", "empty")
    blocked = np.zeros(len(arr), dtype=bool)
    if mixed:   # a slow look at each cell, only for columns that hold something other than numbers and text
        for i, x in enumerate(raw):
            kind = None if (x is None or x is pd.NA or x is pd.NaT) else _not_real(x)
            if kind is not None and kind != "text":
                refuse(i, _show(x), kind)
                blocked[i] = True
        raw = raw.where(~blocked, None)
    out = np.array(pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan))
    blank = (raw.astype(str).str.strip() == "").to_numpy() & raw.notna().to_numpy()
    bad = np.isnan(out) & raw.notna().to_numpy() & ~blank & ~blocked
    for i in np.flatnonzero(bad):
        refuse(i, _cell(arr[i]))
    for i in np.flatnonzero(blank):
        if messages[i] == "":
            messages[i] = f"{name} is empty (no value in this row); allowed range {_rule_range(name, n_gears)}"
    out[blocked] = np.nan
    return out


def solve_arrays(cols: dict, *, horizon_s: float, params: ParameterSet, messages=None) -> dict:
    """Solve numeric scenario columns; return result arrays keyed like :data:`OUTPUT_COLUMNS`.

    ``cols`` maps every name of :data:`INPUT_COLUMNS` to a float array of one
    length. Rows that fail validation get status code 3 (invalid) and their
    message in ``messages`` (an object array, filled in place). ``status`` and
    ``reason`` are returned as int8 codes into ``closed_form.STATUS_NAMES`` and
    ``closed_form.REASON_TEXT``.
    """
    n = len(cols["shift_from"])
    if messages is None:
        messages = np.full(n, "", dtype=object)
    invalid = _validate(cols, params, messages)
    c, raw = _solve_columns(cols, horizon_s, params, invalid)
    t_sync = raw["t_sync"]
    e_dis = energy_dissipated(raw["engine_kinetic_change"], raw["engine_drag_energy"],
                              raw["car_kinetic_change"], raw["car_drag_energy"])
    # per row: A = n_cones pi D_m b_w from the row's geometry, or the set's explicit friction_area
    area = params.synchronizer.area(cols["n_cones"], cols["cone_diameter_mm"] * 1e-3)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = np.where(t_sync > 0, t_sync, np.nan) * (np.asarray(area) * 1e6 if area is not None else np.nan)
        sp = e_dis / denom
        cone_sp = raw["cone_friction_energy"] / denom
    return {
        "status": raw["status"],
        "reason": raw["reason"],
        "t_sync_s": t_sync,
        "omega_gear_end_rad_s": raw["omega_gear_end"],
        "omega_hub_end_rad_s": raw["omega_hub_end"],
        "energy_dissipated_j": e_dis,
        "cone_friction_energy_j": raw["cone_friction_energy"],
        "fork_loss_energy_j": raw["fork_loss_energy"],
        "specific_power_w_mm2": sp,
        "cone_specific_power_w_mm2": cone_sp,
        "engine_drag_energy_j": raw["engine_drag_energy"],
        "car_drag_energy_j": raw["car_drag_energy"],
        "t_end_s": raw["t_end"],
        "engine_rpm_end": raw["omega_gear_end"] * c.ratio_to / RPM,
        # constant force: the gear speed is monotone (1-D autonomous ODE), so its minimum is at an end
        "engine_rpm_min": np.minimum(c.omega_gear0, raw["omega_gear_end"]) * c.ratio_to / RPM + 0.0,
        "error": messages,
    }


def solve_batch(cases, *, horizon_s=10.0, params=None):
    """Solve many constant-force shifts at once; one output row per case.

    Parameters
    ----------
    cases : pandas.DataFrame or mapping of arrays
        Columns ``shift_from`` and ``shift_to`` (required) and optionally
        ``engine_rpm`` [rpm], ``delta_rpm`` [rpm], ``fork_force_n`` [N],
        ``mu_cone`` [-], ``cone_diameter_mm`` [mm], ``n_cones`` [-]. A missing
        column takes the parameter set's value; other columns pass through.
    horizon_s : float
        Longest time simulated. [s]
    params : str, path or ParameterSet, optional

    Returns
    -------
    pandas.DataFrame
        The input columns (copies: the result shares no memory with ``cases``
        and keeps each column's dtype), then :data:`OUTPUT_COLUMNS`: ``status``,
        ``reason`` (why the run ended, one short sentence), the results. A row
        with bad values (out of range, or not a real number: booleans, complex
        numbers, time spans and non-numeric text are refused) has status
        ``invalid`` and a message in ``error``; the others are solved. Ragged
        or two-dimensional columns raise :class:`InputError`.

    Examples
    --------
    >>> df = solve_batch({"shift_from": [1, 2], "shift_to": [2, 1], "engine_rpm": [9000, 2000],
    ...                   "delta_rpm": [100, 100], "fork_force_n": [2000, 2000]})
    >>> [round(t * 1e3, 2) for t in df["t_sync_s"]]
    [5.82, 32.73]
    """
    import pandas as pd

    params = load_params(params)
    horizon_s = check_scalar("horizon_s", _real("horizon_s", horizon_s, "s"), lo=0.0, lo_open=True, unit="s")
    data, n = _columns_from_cases(cases)
    missing = [c for c in REQUIRED_COLUMNS if c not in data]
    if missing:
        raise InputError(f"cases lack the required column(s) {', '.join(missing)}; "
                         f"optional columns: {', '.join(INPUT_COLUMNS[2:])}")
    clash = [k for k in data if k in OUTPUT_COLUMNS]
    if clash:
        raise InputError(f"cases have column(s) {', '.join(clash)}, which the results would overwrite; "
                         f"rename them")
    messages = np.full(n, "", dtype=object)
    d = _defaults(params)
    cols = {}
    for name in INPUT_COLUMNS:
        if name in data:
            arr = data[name]
            if arr.ndim == 0:
                arr = np.full(n, arr)
            cols[name] = _numeric(name, arr, messages, params.gearbox.n_gears)
        else:
            cols[name] = np.full(n, float(d[name]))
    results = solve_arrays(cols, horizon_s=horizon_s, params=params, messages=messages)
    out = {}
    frame_keys = dict(zip(data, cases.columns)) if isinstance(cases, pd.DataFrame) else {}
    for k, v in data.items():
        if k in frame_keys:
            # a copy that keeps the column's dtype (nullable integers, categories, text) and owns its memory
            out[k] = cases[frame_keys[k]].reset_index(drop=True).copy(deep=True)
        else:
            out[k] = np.full(n, v) if v.ndim == 0 else np.array(v, copy=True)
    from .solvers.closed_form import REASON_TEXT, STATUS_NAMES

    out["status"] = pd.Categorical.from_codes(results.pop("status"), categories=list(STATUS_NAMES))
    out["reason"] = pd.Categorical.from_codes(results.pop("reason"), categories=list(REASON_TEXT))
    for k, v in results.items():
        if isinstance(v, np.ndarray) and v.dtype.kind == "f":
            v += 0.0          # -0.0 -> 0.0: no negative zeros in a report
    out.update(results)
    # keep the messages as Python objects: converting a million empty strings to a string array costs more
    # than the solve of a tenth of them
    out["error"] = pd.Series(messages, dtype=object, copy=False)
    return pd.DataFrame(out, copy=False)
