"""The public entry points: :func:`simulate_shift` and :func:`solve_batch`.

Inputs cross this boundary in the units engineers quote (rpm, N, mm) with
the unit in the name; everything inside is SI.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
from collections.abc import Mapping

import numpy as np

from . import scenario
from .errors import InputError, check_scalar, describe_range
from .model import RPM, shift_coefficients
from .params import ParameterSet, load_params
from .result import ShiftResult, energies_from, energy_dissipated
from .user_values import not_real, real_input, shown

__all__ = ["simulate_shift", "solve_batch", "INPUT_COLUMNS", "OUTPUT_COLUMNS", "MAX_FORK_FORCE_N",
           "FORCE_TABLE_FORMS", "FORCE_TABLE_SCALES", "SOLVERS", "force_table_from"]

#: Largest fork force accepted, in every form (a constant, a table, a function of time) and by both
#: solvers [N] (declared with the other scenario inputs in :mod:`synchrosim.scenario`).
MAX_FORK_FORCE_N = scenario.MAX_FORK_FORCE_N

#: The forms of a time-varying fork force, as shown in error messages.
FORCE_TABLE_FORMS = (
    "a function of time t [s] returning newtons; "
    "a mapping {'time_s': [...], 'force_n': [...]} (or a DataFrame with those columns); "
    "a pair (times_s, forces_n) of two equal-length sequences of 1 or of 3 or more points; "
    "or an array of shape (n, 2), n != 2, whose rows are (time_s, force_n). "
    "A table of exactly 2 points must use the mapping: as a pair or as rows it could be read either way")

#: Scenario columns of a batch (and keyword arguments of simulate_shift): the inputs of
#: :data:`synchrosim.scenario.INPUTS`, in order.
INPUT_COLUMNS = scenario.NAMES
REQUIRED_COLUMNS = scenario.REQUIRED
#: Result columns a batch adds after the input columns.
OUTPUT_COLUMNS = ("status", "reason", "t_sync_s", "omega_gear_end_rad_s", "omega_hub_end_rad_s",
                  "energy_dissipated_j", "cone_friction_energy_j", "fork_loss_energy_j",
                  "specific_power_w_mm2", "cone_specific_power_w_mm2", "friction_area_mm2", "engine_drag_energy_j",
                  "car_drag_energy_j", "t_end_s", "engine_rpm_end", "engine_rpm_min", "error")

def _fmt(x) -> str:
    x = float(x)
    return repr(x) if not math.isfinite(x) else f"{x:g}"


# the checks of a user's number live in synchrosim.user_values (the assisted shift uses them too)
_show, _not_real, _real = shown, not_real, real_input



def _solve_law_columns(law, c, safe, horizon_s, params, invalid, table):
    """Validated SI columns under a friction law that is not constant (the batched event solver on the
    two-inertia model): the raw result columns of :func:`_solve_columns`."""
    from .law_shift import solve_law_rows
    from .status import INVALID, INVALID_INPUT

    n = invalid.size
    force = np.asarray(safe["fork_force"], dtype=float)
    if table is not None:
        tables, scale = (table.times, table.forces), (force if table.scaled else 1.0)
    else:                                   # a step is a constant table, a ramp two points
        rise = np.asarray(safe.get("force_rise_s", np.zeros(n)), dtype=float)
        ramp = rise > 0.0
        if ramp.any():       # a step's second point at the horizon, where its run ends anyway
            end = horizon_s if np.isfinite(horizon_s) else 1e300
            times = np.column_stack([np.zeros(n), np.where(ramp, rise, end)])
            forces = np.column_stack([np.where(ramp, 0.0, force), force])
        else:                # steps only: one point a row, as simulate_shift solves one (the same steps)
            times, forces = np.zeros((n, 1)), force.reshape(-1, 1)
        tables, scale = (times, forces), 1.0
    run = solve_law_rows(law, params, safe, tables, horizon_s, scale=scale, trace_times=np.zeros(1))
    f = run.final
    raw = {"status": run.status_code.astype(np.int8), "reason": run.reason_code.astype(np.int8),
           "t_sync": run.t_sync, "t_end": run.t_end, "omega_gear_end": f["omega_gear"],
           "omega_hub_end": f["omega_hub"], "ring_temperature_end": f["ring_temperature"].copy(),
           "cone_power_start": np.abs(run.traces["cone_power"][:, 0])}
    for k in ("engine_kinetic_change", "engine_drag_energy", "car_kinetic_change", "car_drag_energy",
              "cone_friction_energy", "fork_loss_energy"):
        raw[k] = f[k]
    # under a law the gear side's speed is not the solution of its own one-way equation (mu follows the
    # gap): it can dip inside the run, which the run's end values do not show, and the batch does not trace
    # it. Not known (NaN) rather than a wrong number; simulate_shift's traces give it
    raw["omega_gear_min"] = np.full(n, np.nan)
    if invalid.any():
        raw["status"][invalid] = INVALID
        raw["reason"][invalid] = INVALID_INPUT
        for k in raw:
            if isinstance(raw[k], np.ndarray) and raw[k].dtype.kind == "f":
                raw[k][invalid] = np.nan
    raw["solver"] = "batched"
    return raw


def _solve_columns(si: dict, horizon_s: float, params: ParameterSet, invalid: np.ndarray, table=None, law=None):
    """Solve validated SI columns (keyed by the schema's SI names) under their force profile.

    A step (force_rise_s 0 in every row, no table) runs the exact closed form
    as it always has; a ramp or a shared force table (``table``, a
    :class:`~synchrosim.solvers.profiles.ForceTable`) runs the batched event
    solver (:func:`synchrosim.solvers.profiles.solve_rows`). ``raw`` also
    holds ``omega_gear_min`` [rad/s] and ``solver``.
    """
    from .solvers.profiles import solve_rows

    d = scenario.defaults_si(params)
    safe = {k: np.where(invalid, d[k], v) if invalid.any() else v for k, v in si.items()}
    c = shift_coefficients(params, safe["shift_from"], safe["shift_to"], safe["engine_speed"],
                           safe["speed_deficit"], safe["mu_cone"], safe["cone_diameter"], safe["n_cones"])
    if law is not None:
        return c, _solve_law_columns(law, c, safe, horizon_s, params, invalid, table)
    raw = solve_rows(c, safe["fork_force"], horizon_s, rise_time=safe.get("force_rise_s"), table=table,
                     invalid=invalid)
    return c, raw


#: Solvers of :func:`simulate_shift`: ``auto`` chooses the closed form for a step to a constant
#: force, the batched event solver for a ramp or a table, the ODE solver for a function of time.
SOLVERS = ("auto", "closed_form", "batched", "ode")


def _shift_solver(solver, constant_force, force_fn, breakpoints, fork_force_n, rise_s):
    """(solver to run, table times [s] or None, table forces [N] or None) of one shift."""
    function = constant_force is None and not breakpoints
    if constant_force is not None and rise_s > 0.0:
        if solver == "closed_form":
            raise InputError(f"solver = 'closed_form' solves a constant fork force only, and force_rise_ms = "
                             f"{rise_s * 1e3:g} ms makes it rise in time: use solver = 'batched' or 'ode' "
                             f"(or 'auto', which chooses)")
        tt, ff = np.array([0.0, rise_s]), np.array([0.0, float(fork_force_n)])
    elif constant_force is not None:
        tt, ff = np.array([0.0]), np.array([float(fork_force_n)])
    elif not function:
        tt = np.array(breakpoints, dtype=float)
        ff = np.array([force_fn(t) for t in tt], dtype=float)       # the table's own points
    else:
        if solver == "batched":
            raise InputError("solver = 'batched' solves a ramp (force_rise_ms) or a table of the fork force, and "
                             "fork_force_n is a function of time: use solver = 'ode' (or 'auto', which chooses it)")
        return "ode", None, None
    if solver == "auto":
        solver = "closed_form" if constant_force is not None and rise_s == 0.0 else "batched"
    return solver, tt, ff


def _table_of(times, forces):
    from .solvers.profiles import ForceTable

    return ForceTable(np.asarray(times, dtype=float), np.asarray(forces, dtype=float))


def _as_column(name, value, n, default):
    """A numeric column of length n from a user value (scalar or array)."""
    if value is None:
        return np.full(n, float(default))
    arr = np.asarray(value)
    if arr.ndim == 0:
        arr = np.full(n, arr)
    return arr


def simulate_shift(shift_from=None, shift_to=None, *, engine_rpm=None, delta_rpm=None, fork_force_n=None,
                   force_rise_ms=None, mu_cone=None, cone_diameter_mm=None, n_cones=None, horizon_s=10.0,
                   params=None,
                   traces=True, n_points=400, solver="auto", material=None, friction_law=None,
                   friction_parameters=None, assist=None, assist_torque_nm=None, handover_rpm=None,
                   assist_options=None):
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
        [0, :data:`MAX_FORK_FORCE_N`] = [0, 100000] N. A table is solved by the
        batched event solver, a function by the ODE solver.
    force_rise_ms : float, optional
        Time in which a constant fork force rises linearly from 0 to
        ``fork_force_n``, which is then held; 0 (the default) is a step, the
        force acting in full from t = 0. In [0, 10000] ms; with a
        time-varying ``fork_force_n`` it must be 0. [ms]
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
    material : str, path or Material, optional
        The ring's friction material (:func:`synchrosim.params.load_material`): its sliding
        coefficient is ``mu_cone`` unless that is given, and its lining sets the heat's split and the
        surface temperature of :meth:`ShiftResult.cone_loads` (``inputs["material"]``).
    friction_law : str, FrictionSpec, FrictionLaw or callable, optional
        The cone's friction law (:mod:`synchrosim.params.friction_laws`): a built-in law's name
        (``constant``, ``stribeck``, ``log_speed``, ``fitted``), ``"package.module:name"`` of your own, a
        :class:`synchrosim.models.FrictionLaw`, or a function of (sliding speed [m/s], cone pressure [Pa],
        ring temperature [degC]) -> mu. Default: the parameter set's ``[friction]`` section, else the
        thesis's constant mu_cone. A law that is not constant runs on the batched event solver (no
        closed form), with the ring's temperature in the state; a constant one changes nothing.
    friction_parameters : dict, optional
        The named law's coefficients (numbers in SI, or "number unit" texts such as ``"0.5 m/s"``),
        e.g. ``{"mu_static": 0.13, "stribeck_speed": 0.5}``; ``mu_cone`` stays the scenario's.
    assist : {None, "motor", "engine"}
        A clutchless shift with speed control (:func:`synchrosim.assist.simulate_assisted_shift`): the
        motor or the engine matches the speed until the residual ``handover_rpm`` [rpm], then the
        synchronizer closes it. ``delta_rpm`` defaults then to the shift's whole engine speed change;
        ``assist_torque_nm`` [N m, engine shaft] is the source's torque limit; ``assist_options`` a dict
        of that function's other keywords (``controller``, ``assist_in_sync``, ``handover_time_ms``,
        ``assist_file``). None (the default): the synchronizer alone, as the thesis.
    solver : {"auto", "closed_form", "batched", "ode"}
        ``auto`` uses the exact closed form for a step to a constant force,
        the batched event solver (:mod:`synchrosim.solvers.batched`: compiled
        DOP853 with event location, the closed form after the ramp's end or
        the table's last point; traces from the same solve) for a ramp or a
        table, and the scipy ODE solver for a function of time.
        ``closed_form`` with a force that varies in time, and ``batched``
        with a function, are errors.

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
    if assist is not None:
        return _assisted(locals())
    if assist_torque_nm is not None or handover_rpm is not None or assist_options:
        raise InputError("assist_torque_nm, handover_rpm and assist_options go with assist = 'motor' or 'engine'")
    if not isinstance(solver, str) or solver not in SOLVERS:
        raise InputError(f"solver = {_show(solver)}; choose one of: {', '.join(SOLVERS)}")
    d = scenario.defaults(params)
    mat = None
    if material is not None:
        from .params.materials import material_and_mu

        mat, mu_cone = material_and_mu(material, mu_cone)
    given = {"shift_from": shift_from, "shift_to": shift_to, "engine_rpm": engine_rpm,
             "delta_rpm": delta_rpm, "force_rise_ms": force_rise_ms, "mu_cone": mu_cone,
             "cone_diameter_mm": cone_diameter_mm, "n_cones": n_cones}
    force_fn, breakpoints, constant_force, const_after = _force_input(fork_force_n, d["fork_force_n"])
    if solver == "closed_form" and constant_force is None:
        raise InputError("solver = 'closed_form' solves a constant fork force only, and fork_force_n varies "
                         "in time (a table or a function): use solver = 'batched' (a table) or 'ode' (a table "
                         "or a function), or 'auto', which chooses")
    values = {}
    for k, v in given.items():
        v = d[k] if v is None else v
        values[k] = _real(k, v, scenario.get(k).unit) + 0.0      # + 0.0: an input of -0.0 is reported as 0
    values["fork_force_n"] = constant_force if constant_force is not None else 0.0
    cols = {k: np.array([v]) for k, v in values.items()}
    invalid, messages = scenario.validate(cols, params)
    if invalid[0]:
        raise InputError(messages[0])
    if constant_force is None and values["force_rise_ms"] != 0.0:
        raise InputError(f"force_rise_ms = {values['force_rise_ms']:g} ms ramps a constant fork force, and "
                         f"fork_force_n varies in time (a table or a function): give the rise in the table or "
                         f"the function, and force_rise_ms = 0")
    si = scenario.to_si(cols)                  # the one conversion to SI
    # force_rise_ms is shown only when the force rises: a step's inputs are those of a constant force
    inputs = {k: (int(values[k]) if scenario.get(k).integer else values[k])
              for k in INPUT_COLUMNS if k != "force_rise_ms" or values[k] != 0.0}
    if mat is not None:
        inputs["material"] = mat.name
    if constant_force is None:
        inputs["fork_force_n"] = "time-varying"
    # the friction area follows the scenario's geometry (A = n_cones pi D_m b_w) unless the set gives one
    area = params.synchronizer.area(values["n_cones"], float(si["cone_diameter"][0]))
    rise_s = float(si["force_rise_s"][0])
    from .law_shift import reported_friction, resolve_friction

    law = resolve_friction(friction_law, friction_parameters, params)
    if law is not None:
        if constant_force is None and not breakpoints:
            raise InputError("a friction law that is not constant runs on the batched event solver, which takes "
                             "a constant fork force, a ramp or a table, and fork_force_n is a function of time: "
                             "give it as a table")
        if solver not in ("auto", "batched"):
            raise InputError(f"solver = {solver!r}: a friction law that is not constant has no closed form and "
                             f"runs on the batched event solver: use solver = 'batched' or 'auto'")
        solver = "batched"
    kind, tt, ff = _shift_solver(solver, constant_force, force_fn, breakpoints, values["fork_force_n"], rise_s)
    if law is not None:
        kind = "law"
    from .solvers.profiles import profile_of

    profile = profile_of(values["fork_force_n"], values["force_rise_ms"],
                         None if tt is None or constant_force is not None else _table_of(tt, ff),
                         function=constant_force is None and not breakpoints)
    mu_trace = stick = None
    if kind == "law":
        from .cone_loads import thermal_for
        from .law_shift import law_shift
        from .status import REASON_TEXT

        c = shift_coefficients(params, si["shift_from"], si["shift_to"], si["engine_speed"],
                               si["speed_deficit"], si["mu_cone"], si["cone_diameter"], si["n_cones"])
        one = law_shift(law, params, si, thermal_for(mat), tt, ff, horizon_s, traces, n_points)
        status, reason = one["status"], REASON_TEXT[one["reason_code"]]
        t_sync = one["t_sync"] if status == "synced" else None
        time, wg, wh = one.get("time"), one.get("omega_gear"), one.get("omega_hub")
        ff, mu_trace = one.get("fork_force"), one.get("mu_cone")
        if status == "synced":
            stick = {"hold_torque_nm": abs(one["hold_torque_nm"]), "static_torque_nm": one["static_torque_nm"],
                     "holds": bool(abs(one["hold_torque_nm"]) <= one["static_torque_nm"])}
        solver_name = "batched"
    elif kind == "batched":
        from .solvers.profiles import simulate_one

        c = shift_coefficients(params, si["shift_from"], si["shift_to"], si["engine_speed"],
                               si["speed_deficit"], si["mu_cone"], si["cone_diameter"], si["n_cones"])
        one = simulate_one(c, tt, ff, horizon_s, traces=traces, n_points=n_points)
        status, reason = one["status"], one["reason"]
        t_sync = one["t_sync"] if status == "synced" else None
        time, wg, wh, ff = one["time"], one["omega_gear"], one["omega_hub"], one["fork_force"]
        solver_name = "batched"
    elif kind == "closed_form":
        c, raw = _solve_columns(si, horizon_s, params, np.zeros(1, dtype=bool))
        one = {k: (v[0].item() if isinstance(v, np.ndarray) else v) for k, v in raw.items()}
        from .status import REASON_TEXT, STATUS_NAMES

        status = STATUS_NAMES[one["status"]]
        reason = REASON_TEXT[one["reason"]]
        t_sync = one["t_sync"] if status == "synced" else None
        time = wg = wh = ff = None
        if traces:
            time = np.linspace(0.0, one["t_end"], n_points) if one["t_end"] > 0 else np.zeros(1)
            from .solvers import interpreted

            # the first few shifts of a process: the same source interpreted (about 1 ms for the traces,
            # against about 0.4 s to load numba); then, or once numba is loaded anyway, the compiled kernel
            if interpreted.use_interpreted():
                speed_traces = interpreted.speed_traces
            else:
                from .solvers.closed_form import speed_traces

            f = values["fork_force_n"]
            wg, wh = speed_traces(time, c.omega_gear0[0], c.omega_hub0[0],
                                  *[float(np.ravel(x)[0]) for x in c.kernel_args(f)])
            ff = np.full_like(time, f)
        solver_name = "closed_form"
    else:
        from .solvers.closed_form import REASON_TEXT
        from .solvers.ode import solve_time_varying

        c = shift_coefficients(params, si["shift_from"], si["shift_to"], si["engine_speed"],
                               si["speed_deficit"], si["mu_cone"], si["cone_diameter"], si["n_cones"])
        constant_after = (rise_s if force_fn is None else const_after)
        if force_fn is None:
            f0 = values["fork_force_n"]
            if rise_s > 0.0:      # the ramp, its end a step boundary of the ODE solver
                force_fn = lambda t: f0 * min(t / rise_s, 1.0)  # noqa: E731
                breakpoints = [rise_s]
            else:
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
                       friction_area_source=params.synchronizer.friction_area_source,
                       force_profile=profile, material=mat,
                       friction=reported_friction(friction_law, friction_parameters, params, law),
                       mu_trace=mu_trace, stick=stick)


def _assisted(a: dict):
    """simulate_shift's arguments (``a``) for an assisted shift, to simulate_assisted_shift."""
    from .assist import simulate_assisted_shift

    for name in ("force_rise_ms", "material", "friction_law", "friction_parameters"):
        if a[name] is not None and not (name == "force_rise_ms" and a[name] == 0):
            raise InputError(f"{name} does not go with assist (the assisted shift takes a constant fork force from "
                             f"the handover and the constant mu_cone)")
    if a["solver"] not in ("auto", "batched"):
        raise InputError(f"solver = {_show(a['solver'])}: the assisted shift runs on the batched event solver")
    f = a["fork_force_n"]
    if f is not None and (callable(f) or not isinstance(f, (int, float, np.integer, np.floating))):
        raise InputError("with assist, fork_force_n is a constant force [N] (it presses from the handover)")
    opts = dict(a["assist_options"] or {})
    allowed = {"controller", "assist_in_sync", "handover_time_ms", "assist_file"}
    if set(opts) - allowed:
        raise InputError(f"assist_options has {sorted(set(opts) - allowed)[0]!r}; allowed: {', '.join(sorted(allowed))}")
    return simulate_assisted_shift(
        a["shift_from"], a["shift_to"], assist=a["assist"], assist_torque_nm=a["assist_torque_nm"],
        handover_rpm=a["handover_rpm"], engine_rpm=a["engine_rpm"], delta_rpm=a["delta_rpm"], fork_force_n=f,
        mu_cone=a["mu_cone"], cone_diameter_mm=a["cone_diameter_mm"], n_cones=a["n_cones"],
        horizon_s=a["horizon_s"], params=a["params"], traces=a["traces"], n_points=a["n_points"], **opts)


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
    import sys

    # a DataFrame or Series exists only once pandas is loaded: a plain number never waits for pandas
    pd = sys.modules.get("pandas")
    frames, series = ((pd.DataFrame,), (pd.Series,)) if pd is not None else ((), ())
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return None                      # a number
    forms = f"accepted forms of fork_force_n: a number [N]; {FORCE_TABLE_FORMS}"
    if isinstance(value, (Mapping, *frames)):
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
            isinstance(v, (tuple, list, np.ndarray, *series)) and np.ndim(v) == 1 for v in value):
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


def _checked_table(times, forces, fractions=False):
    """A force table's (times [s], forces [N]) checked: at least one point, finite, strictly increasing
    times, forces in [0, MAX_FORK_FORCE_N] N (``fractions``: forces are fractions [-] >= 0)."""
    if times.size < 1:
        raise InputError("fork force table is empty: give at least one (time_s, force_n) point")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(forces))):
        raise InputError("fork force table contains NaN or infinite values")
    if np.any(np.diff(times) <= 0):
        i = int(np.flatnonzero(np.diff(times) <= 0)[0])
        raise InputError(f"fork force table: times_s must be strictly increasing; point {i + 2} "
                         f"({_fmt(times[i + 1])} s) follows {_fmt(times[i])} s")
    bad = (forces < 0) | ((forces > MAX_FORK_FORCE_N) if not fractions else False)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        if fractions:
            raise InputError(f"fork force table: fraction {_fmt(forces[i])} at t = {_fmt(times[i])} s is outside "
                             f"the allowed range >= 0 (a fraction of fork_force_n)")
        raise InputError(f"fork force table: force {_fmt(forces[i])} N at t = {_fmt(times[i])} s is outside "
                         f"the allowed range {_force_range()}")
    return times, forces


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
        times, forces = _checked_table(*table)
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
            messages[i] = f"{name} = {text} {what}; allowed range {scenario.range_text(name, n_gears)}"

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
            messages[i] = f"{name} is empty (no value in this row); allowed range {scenario.range_text(name, n_gears)}"
    out[blocked] = np.nan
    return out


#: From this many rows on, :func:`solve_arrays` derives its result columns in one compiled pass
#: (:func:`synchrosim.solvers.closed_form.finish_columns`); below, with numpy (no numba to load).
_FUSED_ROWS = 2048


#: The result keys of :func:`solve_arrays` filled from :data:`synchrosim.solvers.vector.OUTPUTS`, in order.
_VECTOR_KEYS = {"t_sync": "t_sync_s", "t_end": "t_end_s", "omega_gear_end": "omega_gear_end_rad_s",
                "omega_hub_end": "omega_hub_end_rad_s", "cone_friction_energy": "cone_friction_energy_j",
                "fork_loss_energy": "fork_loss_energy_j", "engine_drag_energy": "engine_drag_energy_j",
                "car_drag_energy": "car_drag_energy_j", "energy_dissipated": "energy_dissipated_j",
                "specific_power": "specific_power_w_mm2", "cone_specific_power": "cone_specific_power_w_mm2",
                "friction_area_mm2": "friction_area_mm2", "engine_rpm_end": "engine_rpm_end",
                "engine_rpm_min": "engine_rpm_min"}
def _vector_columns(cols, n):
    """The nine input columns for :mod:`synchrosim.solvers.vector`, or None if one is not a plain
    real array of length n (or a number)."""
    out = []
    for k in INPUT_COLUMNS:
        v = cols.get(k)
        if v is None:
            return None
        if isinstance(v, np.ndarray):
            if v.shape != (n,) or v.dtype.kind not in "fiu":
                return None
        elif not isinstance(v, (int, float)) or isinstance(v, bool):
            return None
        out.append(v)
    return out


#: Rows left by the vector lanes up to which the exact path runs interpreted while its compiled kernel
#: is not loaded (the scalar kernel's source, about 60 us a row, against seconds to compile it into a cold cache).
FALLBACK_INTERPRETED = 512


def _solve_vector(cols, n, *, horizon_s, params, copies=()):
    """Constant-force rows through :mod:`synchrosim.solvers.vector`; the rows it leaves (the screen
    flagged them, a force rise, an outcome its certificates do not decide) through the exact path.
    None when the lanes do not take these columns (:func:`_vector_columns`) or this parameter set."""
    import time

    from .solvers import interpreted

    columns = _vector_columns(cols, n)
    if columns is None:
        return None

    # before numba is loaded, a batch small enough for what is left of the interpreter's budget runs
    # the same passes interpreted (identical results: the same IEEE operations and numpy ufuncs)
    interpret = interpreted.batch_budget(n)
    if interpret:
        solver = interpreted.vector()
    else:
        from .solvers import vector as solver
    if not solver.applies(params):
        return None
    t0 = time.perf_counter()
    ranges = solver.input_ranges(scenario.INPUTS, params.gearbox.n_gears)
    status, reason, out, fallback = solver.solve_chunked(columns, n, params, horizon_s, ranges, copies)
    if interpret:
        interpreted.charge(time.perf_counter() - t0)
    res = {"status": status, "reason": reason}
    res.update({_VECTOR_KEYS[k]: out[i] for i, k in enumerate(solver.OUTPUTS)})
    messages = scenario.empty_messages(n)
    if fallback.size:
        sub = {k: (np.asarray(v[fallback], dtype=np.float64) if isinstance(v, np.ndarray)
                   else np.full(fallback.size, float(v))) for k, v in cols.items()}
        # a few rows, and the scalar kernel not loaded: its source interpreted (the same results to
        # the last bit), so that a cold cache compiles the lanes only
        few = fallback.size <= FALLBACK_INTERPRETED and "synchrosim.solvers.closed_form" not in sys.modules
        with interpreted.preferred() if few else contextlib.nullcontext():
            exact = solve_arrays(sub, horizon_s=horizon_s, params=params, _vector=False)
        for k, v in exact.items():
            if k == "error":
                messages[fallback] = v
            else:
                res[k][fallback] = v
    res["error"] = messages
    return {k: res[k] for k in OUTPUT_COLUMNS}


def _per_row(params) -> bool:
    """Whether ``params`` holds per-row values (arrays of the batch's length) in its synchronizer or vehicle,
    as :func:`synchrosim.analyses.robust.row_params` builds them for parameter tolerances: such a set is
    solved on the exact path (the SIMD lanes take the set's scalars)."""
    return any(isinstance(v, np.ndarray) for sec in (params.synchronizer, params.vehicle) for v in vars(sec).values())


def solve_arrays(cols: dict, *, horizon_s: float, params: ParameterSet, messages=None, force_table=None,
                 copies=(), _vector=True, friction=None) -> dict:
    """Solve numeric scenario columns; return result arrays keyed like :data:`OUTPUT_COLUMNS`.

    ``cols`` maps names of :data:`INPUT_COLUMNS` to float arrays of one length
    (or numbers shared by every row; at least one array), in their display
    units (rpm, N, ms, mm); a name left out takes the
    parameter set's value (:func:`synchrosim.scenario.defaults`). The columns
    are validated once and converted to SI once (:mod:`synchrosim.scenario`).
    Rows that fail validation get status code 3 (invalid) and their
    message in ``messages`` (an object array, filled in place). ``status`` and
    ``reason`` are returned as int8 codes into ``closed_form.STATUS_NAMES`` and
    ``closed_form.REASON_TEXT``.

    ``force_table`` (a :class:`synchrosim.solvers.profiles.ForceTable`, see
    :func:`solve_batch`) gives every row the same fork-force table; a row
    whose ``force_rise_ms`` is not 0, or whose scaled table exceeds
    :data:`MAX_FORK_FORCE_N`, is invalid. Rows with ``force_rise_ms`` > 0 run
    the batched event solver, the others the closed form. ``friction``, a law that is not constant
    (:func:`synchrosim.law_shift.resolve_friction`), runs every row on the batched event solver.

    ``copies`` are pairs (source, destination) of arrays of the batch's length:
    each source is copied into its destination during the solve (on the
    solver's threads, while the rows are in cache).

    A batch of more than :data:`CHUNK_ROWS` rows is solved in chunks of that
    many rows into preallocated result arrays, so that its temporaries stay
    the size of a chunk; every row is solved on its own, so the results are
    those of one call.
    """
    arrays = [v for v in cols.values() if isinstance(v, np.ndarray) and v.ndim == 1]
    if not arrays:
        raise InputError("solve_arrays needs at least one column given as an array (the number of rows)")
    n = len(arrays[0])
    per_row = _per_row(params)
    if _vector and not per_row and messages is None and force_table is None and friction is None:
        missing = {k: float(v) for k, v in scenario.defaults(params).items() if k not in cols}
        res = _solve_vector({**cols, **missing}, n, horizon_s=horizon_s, params=params, copies=copies)
        if res is not None:
            return res
    for src, dst in copies:
        dst[...] = src
    cols = {k: (np.asarray(v, dtype=np.float64) if isinstance(v, np.ndarray) else np.full(n, float(v)))
            for k, v in cols.items()}
    if n > CHUNK_ROWS and friction is None and not per_row and all(isinstance(v, np.ndarray) and v.shape == (n,)
                                                   for v in cols.values()):
        return _solve_chunks(cols, n, horizon_s=horizon_s, params=params, messages=messages,
                             force_table=force_table)
    missing = [k for k in INPUT_COLUMNS if k not in cols]
    if missing:
        d = scenario.defaults(params)
        cols = {**cols, **{k: np.full(n, float(d[k])) for k in missing}}
    if messages is None:
        messages = scenario.empty_messages(n)
    invalid, _ = scenario.validate(cols, params, messages)
    if force_table is not None:
        invalid = _check_rows_with_table(cols, force_table, messages, invalid)
    si = scenario.to_si(cols)                  # the one conversion to SI
    c, raw = _solve_columns(si, horizon_s, params, invalid, table=force_table, law=friction)
    t_sync = raw["t_sync"]
    # per row: A = n_cones pi D_m b_w from the row's geometry, or the set's explicit friction_area
    area = params.synchronizer.area(si["n_cones"], si["cone_diameter"])
    fused = None
    if n >= _FUSED_ROWS:
        # a large batch: the derived columns and the clearing of negative zeros in one compiled pass
        from .solvers.closed_form import finish_columns

        fused = finish_columns(raw, c.ratio_to, area)
    if fused is not None:
        e_dis, sp, cone_sp = fused["energy_dissipated"], fused["specific_power"], fused["cone_specific_power"]
        area_mm2, rpm_end, rpm_min = fused["friction_area_mm2"], fused["engine_rpm_end"], fused["engine_rpm_min"]
    else:
        e_dis = energy_dissipated(raw["engine_kinetic_change"], raw["engine_drag_energy"],
                                  raw["car_kinetic_change"], raw["car_drag_energy"])
        with np.errstate(divide="ignore", invalid="ignore"):
            denom = np.where(t_sync > 0, t_sync, np.nan) * (np.asarray(area) * 1e6 if area is not None else np.nan)
            sp = e_dis / denom
            cone_sp = raw["cone_friction_energy"] / denom
        area_mm2 = (np.broadcast_to(np.asarray(area, dtype=float) * 1e6, (n,)).copy()
                    if area is not None else np.full(n, np.nan))
        rpm_end = raw["omega_gear_end"] * c.ratio_to / RPM
        # a step: min(start, end) (the gear speed is monotone); a ramp or a table: exact, piece by piece
        rpm_min = raw["omega_gear_min"] * c.ratio_to / RPM
    res = {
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
        # the area of the specific powers: from each row's geometry, or the set's explicit friction_area
        "friction_area_mm2": area_mm2,
        "engine_drag_energy_j": raw["engine_drag_energy"],
        "car_drag_energy_j": raw["car_drag_energy"],
        "t_end_s": raw["t_end"],
        "engine_rpm_end": rpm_end,
        "engine_rpm_min": rpm_min,
        "error": messages,
    }
    if friction is not None:           # for the cone loads (solve_batch's loads=True)
        res["_cone_power_start"] = raw["cone_power_start"]
        res["_ring_temperature_end"] = raw["ring_temperature_end"]
    for k, v in res.items():           # -0.0 -> 0.0: no negative zeros in a sweep or batch result
        if fused is not None:
            break                      # cleared by the compiled pass
        if isinstance(v, np.ndarray) and v.dtype.kind == "f":
            if v.flags.writeable and v.flags.owndata:
                np.add(v, 0.0, out=v)  # in place: every result array is this call's own
            else:
                res[k] = v + 0.0
    return res


#: Rows per chunk of a large :func:`solve_arrays` call. A batch of up to 2^21 rows is solved in one
#: piece (measured: chunks of 2^18 cost 10-30 % at 1e6 rows, in parallel-region launches and copies);
#: larger batches in chunks of this size, so that memory stays near the inputs plus the outputs.
CHUNK_ROWS = 1 << 21


def _solve_chunks(cols, n, *, messages, **options):
    """:func:`solve_arrays` of ``n`` > :data:`CHUNK_ROWS` rows, chunk by chunk into preallocated arrays."""
    if messages is None:
        messages = scenario.empty_messages(n)
    res = None
    for lo in range(0, n, CHUNK_ROWS):
        part = slice(lo, min(n, lo + CHUNK_ROWS))
        # views of the columns and of the messages (filled in place)
        r = solve_arrays({k: v[part] for k, v in cols.items()}, messages=messages[part], **options)
        if res is None:
            res = {k: (messages if k == "error" else np.empty(n, dtype=v.dtype)) for k, v in r.items()}
        for k, v in r.items():
            if k != "error":
                res[k][part] = v
    return res


def _check_rows_with_table(cols, table, messages, invalid):
    """Rows that a shared force table makes invalid: a rise time given too, or a scaled force above the bound."""
    rise = cols["force_rise_ms"]
    bad = ~invalid & (rise != 0.0)
    for i in np.flatnonzero(bad):
        messages[i] = (f"force_rise_ms = {_fmt(rise[i])} ms, and a force table shapes the force of every row: "
                       f"with a force table force_rise_ms must be 0")
    invalid = invalid | bad
    if table.scaled:
        peak = float(np.max(table.force)) * cols["fork_force_n"]
        over = ~invalid & (peak > MAX_FORK_FORCE_N)
        for i in np.flatnonzero(over):
            messages[i] = (f"fork_force_n = {_fmt(cols['fork_force_n'][i])} N times the force table's largest "
                           f"fraction {float(np.max(table.force)):g} is {_fmt(peak[i])} N, outside the allowed "
                           f"range {_force_range()}")
        invalid = invalid | over
    return invalid


#: Accepted values of ``force_table_scale`` (:func:`solve_batch`, :func:`synchrosim.analyses.sweep.sweep`).
FORCE_TABLE_SCALES = (None, "fork_force_n")


def force_table_from(value, scale=None):
    """A fork-force table shared by all rows, checked: a
    :class:`~synchrosim.solvers.profiles.ForceTable`.

    ``value`` is a table in one of :data:`FORCE_TABLE_FORMS` (or a
    ForceTable). ``scale`` is None (the table's forces are newtons, in
    [0, 100000] N) or ``"fork_force_n"`` (the table's forces are fractions
    [-], >= 0, multiplied by each row's ``fork_force_n``).
    """
    from .solvers.profiles import ForceTable

    if not (scale is None or (isinstance(scale, str) and scale in FORCE_TABLE_SCALES)):
        raise InputError(f"force_table_scale = {_show(scale)}; choose None (the table's forces in N) or "
                         f"'fork_force_n' (the table's forces are fractions [-] of each row's fork_force_n)")
    if isinstance(value, ForceTable):
        return ForceTable(value.time_s, value.force, scale if scale is not None else value.scale_by)
    if callable(value) and not isinstance(value, type):
        raise InputError("force_table is one table shared by every row; a function of time is taken by "
                         f"simulate_shift (fork_force_n=...). Accepted forms: {FORCE_TABLE_FORMS}")
    table = _force_table(value)
    if table is None:
        raise InputError(f"force_table = {_show(value)} is not a force table. Accepted forms: {FORCE_TABLE_FORMS}")
    times, forces = _checked_table(*table, fractions=scale is not None)
    return ForceTable(times, forces, scale)


def _engagement_batch(cases, data, n, horizon_s, params, force_table, design, friction):
    """solve_batch(model="engagement"): the inputs (copies), then the engagement's result columns."""
    import pandas as pd

    from .engagement import BATCH_COLUMNS, solve_engagement_batch
    from .status import REASON_TEXT, STATUS_NAMES

    if force_table is not None:
        raise InputError("model = 'engagement' takes each row's fork_force_n and force_rise_ms, not a force table")
    clash = [k for k in data if k in BATCH_COLUMNS]
    if clash:
        raise InputError(f"cases have column(s) {', '.join(clash)}, which the results would overwrite; rename them")
    params = load_params(params)
    messages = scenario.empty_messages(n)
    # text cells read as numbers, a message for each that is not one (as for the cone phase)
    nums = {k: (v if k not in INPUT_COLUMNS or np.asarray(v).dtype.kind in "fiu"
                else _numeric(k, np.asarray(v), messages, params.gearbox.n_gears)) for k, v in data.items()}
    res = solve_engagement_batch(nums, n, horizon_s=horizon_s, params=params, design=design, messages=messages,
                                 **friction)
    out = {}
    frame_keys = dict(zip(data, cases.columns)) if isinstance(cases, pd.DataFrame) else {}
    for k, v in data.items():
        out[k] = (cases[frame_keys[k]].reset_index(drop=True).copy(deep=True) if k in frame_keys
                  else (v.copy() if v.ndim == 1 else np.full(n, v)))
    out["status"] = pd.Categorical(res.pop("status"), categories=list(STATUS_NAMES))
    out["reason"] = pd.Categorical(res.pop("reason"), categories=list(REASON_TEXT))
    out.update(res)
    out["error"] = pd.Series(res["error"], dtype=object, copy=False)
    return pd.DataFrame(out, copy=False)


def solve_batch(cases, *, horizon_s=None, params=None, force_table=None, force_table_scale=None, model="cone",
                design=None, friction_law=None, friction_parameters=None, loads=False, material=None, client=None):
    """Solve many shifts at once; one output row per case.

    Parameters
    ----------
    cases : pandas.DataFrame or mapping of arrays
        Columns ``shift_from`` and ``shift_to`` (required) and optionally
        ``engine_rpm`` [rpm], ``delta_rpm`` [rpm], ``fork_force_n`` [N],
        ``force_rise_ms`` [ms] (the force rises linearly from 0 to
        ``fork_force_n`` in that time, then is held; 0 is a step),
        ``mu_cone`` [-], ``cone_diameter_mm`` [mm], ``n_cones`` [-]: the inputs
        of :data:`synchrosim.scenario.INPUTS`. A missing column takes the
        parameter set's value (``force_rise_ms``: 0); other columns pass through.
        Rows with ``force_rise_ms`` 0 are solved by the exact closed form
        (identical to a constant force), many at once across SIMD lanes
        (:mod:`synchrosim.solvers.vector`, one thread per core); rows with a
        rise by the batched event solver (:mod:`synchrosim.solvers.batched`).
    horizon_s : float, optional
        Longest time simulated [s]: default 10 for the cone phase, 1 for the whole engagement.
    params : str, path or ParameterSet, optional
    force_table : table, optional
        One fork-force table for every row, in one of :data:`FORCE_TABLE_FORMS`
        (e.g. ``{"time_s": [0, 0.005, 0.02], "force_n": [0, 2500, 1500]}``):
        linear between its points, held at its first value before the first
        and at its last value after the last (the closed form then finishes
        each run exactly). Rows must have ``force_rise_ms`` 0.
    force_table_scale : {None, "fork_force_n"}
        None: the table's forces are newtons, and the cases must not have a
        ``fork_force_n`` column (the table is the force). ``"fork_force_n"``:
        the table's forces are fractions [-] multiplied by each row's
        ``fork_force_n`` (e.g. ``force_n`` [0, 1, 1] at [0, 0.01, 1] s ramps
        every row to its own force in 10 ms).
    model : {"cone", "engagement"}
        ``"cone"``: the thesis's cone phase (the outputs above). ``"engagement"``: the whole engagement,
        phases 1-6 (:func:`synchrosim.engagement.solve_engagement_batch`: the columns of
        :data:`synchrosim.engagement.BATCH_COLUMNS`; an optional input column ``dog_angle_deg`` [deg];
        ``design`` as :func:`synchrosim.simulate_engagement` takes it; no force table).
    friction_law, friction_parameters
        The cone's friction law, as :func:`simulate_shift` takes them (default the parameter set's
        ``[friction]`` section, else the constant mu_cone). A law that is not constant runs every row on
        the batched event solver; ``mu_cone`` stays each row's coefficient at the references.
    loads : bool
        Add the cone loads and temperatures, :data:`synchrosim.cone_loads.LOAD_KEYS`, per row
        (:func:`synchrosim.cone_loads.batch_loads`: exact pressure and energy per area, the peak power
        and the temperatures of a step; NaN where they are not known, e.g. a ramp's peak power).
    material : str, path or Material, optional
        The ring's friction material for ``loads`` (its lining sets the heat's split and the flash).
    client : dask.distributed.Client, optional
        Solve pieces of rows on the cluster's workers (four per worker, :func:`synchrosim.cluster.solve_rows`;
        on the command line ``--dask local:N`` or ``--scheduler ADDRESS``): the same frame, in the same
        order and bit for bit, as without it (every row is solved on its own).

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
    if horizon_s is None:
        horizon_s = 1.0 if model == "engagement" else 10.0
    horizon_s = check_scalar("horizon_s", _real("horizon_s", horizon_s, "s"), lo=0.0, lo_open=True, unit="s")
    data, n = _columns_from_cases(cases)
    if client is not None:          # pieces of rows on a Dask cluster, each solved by this function
        from .cluster import solve_rows

        if force_table is not None:
            force_table, force_table_scale = force_table_from(force_table, force_table_scale), None
        from .params.materials import Material, load_material

        if material is not None and not isinstance(material, Material):
            material = load_material(material)      # a file read here, not on the workers
        if isinstance(design, (str, bytes)) or hasattr(design, "__fspath__"):
            from .params.phase_sets import load_engagement_design

            design = load_engagement_design(design)
        return solve_rows(solve_batch, cases if isinstance(cases, pd.DataFrame) else data, n, client, dict(
            horizon_s=horizon_s, params=params, force_table=force_table, force_table_scale=force_table_scale,
            model=model, design=design, friction_law=friction_law, friction_parameters=friction_parameters,
            loads=loads, material=material))
    missing = [c for c in REQUIRED_COLUMNS if c not in data]
    if missing:
        raise InputError(f"cases lack the required column(s) {', '.join(missing)}; "
                         f"optional columns: {', '.join(INPUT_COLUMNS[2:])}")
    if model not in ("cone", "engagement"):
        raise InputError(f"model = {_show(model)}; choose one of: cone, engagement")
    if model == "engagement":
        if loads or material is not None:
            raise InputError("loads and material are the cone phase's: give model = 'cone' with them")
        return _engagement_batch(cases, data, n, horizon_s, params, force_table, design,
                                 dict(friction_law=friction_law, friction_parameters=friction_parameters))
    if design is not None:
        raise InputError("design is the whole engagement's: give model = 'engagement' with it")
    if material is not None and not loads:
        raise InputError("material sets the heat of the cone loads: give loads=True (on the command line "
                         "--cone-loads) with it")
    from .law_shift import resolve_friction

    law = resolve_friction(friction_law, friction_parameters, params)
    from .cone_loads import LOAD_KEYS

    clash = [k for k in data if k in OUTPUT_COLUMNS or (loads and k in LOAD_KEYS)]
    if clash:
        raise InputError(f"cases have column(s) {', '.join(clash)}, which the results would overwrite; "
                         f"rename them")
    table = None
    if force_table is not None:
        table = force_table_from(force_table, force_table_scale)
        if not table.scaled and "fork_force_n" in data:
            raise InputError("the cases have a fork_force_n column and the force table is in newtons (the table "
                             "is every row's force): drop the column, or scale the table by it "
                             "(force_table_scale='fork_force_n'; on the command line --scale-by-force)")
    elif force_table_scale is not None:
        raise InputError(f"force_table_scale = {_show(force_table_scale)} scales a force table, and no "
                         f"force_table is given")
    d = scenario.defaults(params)
    cols = {}
    # real columns go to the solver as they are (it converts them chunk by chunk); other columns are
    # read cell by cell, with a message for each cell that is not a real number
    plain = all(data[name].dtype.kind in "fiu" for name in INPUT_COLUMNS if name in data)
    messages = None if plain else scenario.empty_messages(n)
    for name in INPUT_COLUMNS:
        if name in data:
            arr = data[name]
            if arr.ndim == 0:
                arr = np.full(n, arr)
            cols[name] = arr if plain else _numeric(name, arr, messages, params.gearbox.n_gears)
        else:
            cols[name] = float(d[name])
    if not plain and messages is not None and not (messages != "").any():
        messages = None             # text that was all numbers (a CSV file): the fast path as for arrays
    if messages is not None or table is not None or law is not None or loads:
        cols = {k: (np.full(n, v) if isinstance(v, float) else v) for k, v in cols.items()}
    frame_keys = dict(zip(data, cases.columns)) if isinstance(cases, pd.DataFrame) else {}
    # the copies of the input columns in the result, made during the solve
    # (one buffer of the pool: the memory of a result the caller has let go of, when there is one)
    from .solvers import pool

    keys = [k for k, v in data.items() if k not in frame_keys and v.ndim == 1]
    copied = dict(zip(keys, pool.take_columns(n, [data[k].dtype for k in keys])))
    results = solve_arrays(cols, horizon_s=horizon_s, params=params, messages=messages, force_table=table,
                           copies=[(data[k], v) for k, v in copied.items()], friction=law)
    messages = results["error"]
    extra = {k: results.pop(k) for k in [k for k in results if k.startswith("_")]}
    if loads:
        from .cone_loads import batch_loads

        load_cols = batch_loads(cols, results, params, table=table, material=material,
                                power_start=extra.get("_cone_power_start"),
                                ring_temperature_end=extra.get("_ring_temperature_end"))
    del cols                        # the float inputs are done with: free them before the frame is built
    out = {}
    for k, v in data.items():
        if k in frame_keys:
            # a copy that keeps the column's dtype (nullable integers, categories, text) and owns its memory
            out[k] = cases[frame_keys[k]].reset_index(drop=True).copy(deep=True)
        else:
            out[k] = copied[k] if k in copied else np.full(n, v)
    from .status import CONE_STATUS_NAMES, REASON_TEXT

    out["status"] = pd.Categorical.from_codes(results.pop("status"), categories=list(CONE_STATUS_NAMES))
    out["reason"] = pd.Categorical.from_codes(results.pop("reason"), categories=list(REASON_TEXT))
    out.update(results)             # solve_arrays has cleared negative zeros
    if loads:
        out.update(load_cols)
    # keep the messages as Python objects: converting a million empty strings to a string array costs more
    # than the solve of a tenth of them
    out["error"] = pd.Series(messages, dtype=object, copy=False)
    return pd.DataFrame(out, copy=False)
