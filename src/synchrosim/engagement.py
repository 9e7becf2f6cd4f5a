"""The whole engagement from Python: :func:`simulate_engagement` (one shift, with its phase timeline,
event log, bumps and traces) and :func:`engagement_monte_carlo` (the spread over the random relative
angle of the dog teeth). The model is :mod:`synchrosim.models.engagement`, run by the generic
solver (:mod:`synchrosim.solvers.generic`). Inputs in display units as :func:`synchrosim.simulate_shift`
takes them; results in SI with the unit in every name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import scenario
from .errors import InputError, check_scalar

__all__ = ["simulate_engagement", "engagement_monte_carlo", "solve_engagement_batch", "EngagementResult",
           "DEFAULT_HORIZON_S", "BATCH_COLUMNS"]

#: Default horizon of an engagement. [s]
DEFAULT_HORIZON_S = 1.0
#: Monte Carlo runs of at least this many samples use the parallel kernel.
PARALLEL_SAMPLES = 2000
_RPM = math.pi / 30.0


@dataclass
class EngagementResult:
    """What happened in one whole engagement (SI units; the unit is in each name).

    ``status``: ``engaged``, ``clash``, ``hang_up``, ``not_engaged_within_horizon``,
    ``never_synchronizes`` or ``invalid``; ``reason`` its sentence. ``phases``: a list of
    {"name", "t_start_s", "t_end_s"}. ``events``: the event log, {"name", "t_s", "mode_before",
    "mode_after"}. ``t_sync_s``: the end of blocking (the speeds met), None if they did not;
    ``t_engaged_s``: the end stop, None if not reached. ``first_bump_n``, ``second_bump_n``: the
    peaks of the axial contact force on the sleeve at the ring (blocking and unblocking) and at the
    dog teeth (sliding contact; None when the dog contact was impacts only). ``dog_impulse_n_s``: the
    normal impulse on the dog chamfers. ``residual_slip_rpm``: the speed difference of gear and hub
    when the dog teeth met (the first dog contact) [rpm]. ``friction_energy_by_phase_j``: cone and
    chamfer friction energy per phase. ``energies_j``: every energy at the end;
    ``energy_residual_j``: the balance's residual (fork work and kinetic energy changes less the
    drags, losses and the detent's stored energy). ``traces``: time [s] and every state and output.
    """

    status: str
    reason: str
    inputs: dict
    t_end_s: float
    t_sync_s: float | None
    t_engaged_s: float | None
    phases: list
    events: list
    first_bump_n: float | None
    second_bump_n: float | None
    dog_impulse_n_s: float
    dog_impacts: int
    residual_slip_rpm: float | None
    friction_energy_by_phase_j: dict
    energies_j: dict
    energy_residual_j: float
    traces: dict | None = field(default=None, repr=False)
    design_source: str = ""
    #: The cone's friction law, {"law": name, coefficients in the file's units} (the constant mu_cone when
    #: none was named).
    friction: dict | None = None

    @property
    def engaged(self) -> bool:
        return self.status == "engaged"

    def to_dict(self) -> dict:
        """Everything but the traces, as plain JSON-ready values."""
        keys = ("status", "reason", "inputs", "t_end_s", "t_sync_s", "t_engaged_s", "phases", "events",
                "first_bump_n", "second_bump_n", "dog_impulse_n_s", "dog_impacts", "residual_slip_rpm",
                "friction_energy_by_phase_j", "energies_j", "energy_residual_j", "design_source")
        return {**{k: getattr(self, k) for k in keys}, "friction_law": self.friction or {"law": "constant"}}

    def summary(self) -> str:
        def s(v, unit, fmt="{:.6g}"):
            return "-" if v is None else fmt.format(v) + f" {unit}"

        lines = [f"status: {self.status} ({self.reason})",
                 f"t_sync {s(self.t_sync_s, 's')}, t_engaged {s(self.t_engaged_s, 's')}, "
                 f"first bump {s(self.first_bump_n, 'N')}, second bump {s(self.second_bump_n, 'N')}, "
                 f"dog impulse {self.dog_impulse_n_s:.4g} N s over {self.dog_impacts} impact(s), "
                 f"residual slip at the dog teeth {s(self.residual_slip_rpm, 'rpm', '{:.4g}')}",
                 "phases:"]
        lines += [f"  {p['name']:<16s} {p['t_start_s'] * 1e3:10.4f} .. {p['t_end_s'] * 1e3:10.4f} ms"
                  for p in self.phases]
        lines.append(f"energy balance residual {self.energy_residual_j:.3g} J "
                     f"(fork work {self.energies_j.get('fork_work', float('nan')):.4g} J)")
        return "\n".join(lines)

    def plot(self, directory):
        """Write ``force_travel.png`` (the axial contact force against sleeve travel: the double bump)
        and ``engagement.png`` (speeds and torques against time, the phases shaded) into
        ``directory``; return their paths."""
        from .analyses.engagement_plots import plot_engagement

        return plot_engagement(self, directory)


def _design(design):
    from .params.phase_sets import load_engagement_design

    if design is None or isinstance(design, (str, bytes)) or hasattr(design, "__fspath__"):
        return load_engagement_design(design)
    if isinstance(design, dict):
        from .params.phase_sets import detent_table

        base = load_engagement_design()
        unknown = set(design) - set(base)
        if unknown:
            raise InputError(f"design has no key {sorted(unknown)[0]!r}; keys: "
                             f"{', '.join(k for k in base if k != 'source')}")
        out = {**base, **design}
        out.update(detent_table(out["detent_table_travel"], out["detent_table_force"], "design"))
        from .params.phase_sets import check_design

        try:
            vals = {k: (v if k in ("detent_table_travel", "detent_table_force", "source") else float(v))
                    for k, v in out.items()}
        except (TypeError, ValueError):
            raise InputError("design values must be numbers in SI units (see params/data/phases/engagement.toml)") \
                from None
        check_design(vals, "design")
        return vals
    raise InputError(f"design = {design!r}: give a TOML file's path, a dict of SI values, or None")


def _force_table(fork_force_n, force_rise_ms, default_force):
    """(times [s], forces [N]) of the fork force: a constant, a ramp to it, or a table mapping."""
    if isinstance(fork_force_n, dict):
        if set(fork_force_n) != {"time_s", "force_n"}:
            raise InputError("fork_force_n as a table is a mapping {'time_s': [...], 'force_n': [...]}")
        tt = np.asarray(fork_force_n["time_s"], dtype=float)
        ff = np.asarray(fork_force_n["force_n"], dtype=float)
        if tt.ndim != 1 or tt.shape != ff.shape or tt.size < 1 or not np.all(np.isfinite(tt)) \
                or not np.all(np.isfinite(ff)) or np.any(np.diff(tt) <= 0) or np.any(ff < 0) or np.any(ff > 1e5):
            raise InputError("fork_force_n table: time_s strictly increasing, force_n in [0, 100000] N, equal "
                             "lengths, finite")
        if force_rise_ms not in (None, 0, 0.0):
            raise InputError("force_rise_ms ramps a constant force: with a table give the rise in the table")
        return (tt, ff), float(ff[-1])
    if callable(fork_force_n):
        return fork_force_n, None
    f = default_force if fork_force_n is None else fork_force_n
    return None, f


#: Points at which a fork force given as a function of time is tabulated over the horizon.
FUNCTION_POINTS = 4001


def _tabulate(fn, horizon_s, force_rise_ms):
    """A fork force function of time [s] -> [N] as a table of :data:`FUNCTION_POINTS` points over
    [0, horizon] (linear between them: the function's linear interpolation)."""
    if force_rise_ms not in (None, 0, 0.0):
        raise InputError("force_rise_ms ramps a constant force: with a function of time give the rise in it")
    tt = np.linspace(0.0, horizon_s, FUNCTION_POINTS)
    try:
        ff = np.array([float(fn(t)) for t in tt])
    except Exception as e:  # noqa: BLE001 - the user's function: say what it did
        raise InputError(f"fork_force_n: the function of time raised {type(e).__name__}: {e}") from None
    if not np.all(np.isfinite(ff)) or np.any(ff < 0) or np.any(ff > 1e5):
        k = int(np.argmax(~np.isfinite(ff) | (ff < 0) | (ff > 1e5)))
        raise InputError(f"fork_force_n({tt[k]:g} s) = {ff[k]:g} N is outside the allowed range [0, 100000] N")
    return (tt, ff), float(ff[-1])


def _phases(run, i, model):
    """The phase timeline from the event log's phase state."""
    from .models.engagement import PHASE_NAMES

    out = []
    start, cur = 0.0, 1
    for e in run.events(i):
        after = int(round(e.after["phase"]))
        if after != cur:
            out.append({"name": PHASE_NAMES[cur], "t_start_s": start, "t_end_s": e.time})
            start, cur = e.time, after
    out.append({"name": PHASE_NAMES[cur], "t_start_s": start, "t_end_s": float(run.t_end[i])})
    return out


def _gap_rpm(state, p):
    from .models import engagement as E

    return (p[E.G0] + state["dw_gear"] - state["dw_hub"]) / _RPM


def law_overrides(friction_law, friction_parameters, params) -> tuple:
    """(engagement model parameter overrides, the law as results report it) of a friction law: the
    whole engagement's model takes the built-in laws (:mod:`synchrosim.params.friction_laws`); ``mu_cone``
    stays the scenario's, and mu_static follows it unless given."""
    from .law_shift import reported_friction, resolve_friction
    from .params.friction_laws import FrictionSpec

    law = resolve_friction(friction_law, friction_parameters, params)
    shown = reported_friction(friction_law, friction_parameters, params, law)
    if law is None:
        return {}, shown
    if not isinstance(law, FrictionSpec) or not law.builtin:
        raise InputError("the whole engagement takes the built-in friction laws (constant, stribeck, log_speed, "
                         "fitted); a law of your own runs in the cone phase (simulate_shift, synchrosim shift)")
    over = {k: v for k, v in law.values.items() if k != "mu_static" or v is not None}
    if params.synchronizer.cone_width is None and over.get("pressure_slope", 0.0) != 0.0:
        raise InputError("the friction law's pressure_slope needs the cone's pressure, and the parameter set has "
                         "no synchronizer.cone_width (give it, e.g. cone_width = \"9.15 mm\")")
    return over, shown


def _prepare(shift_from=None, shift_to=None, *, engine_rpm=None, delta_rpm=None, fork_force_n=None,
             force_rise_ms=None, mu_cone=None, cone_diameter_mm=None, n_cones=None, dog_angle_deg=None,
             horizon_s=DEFAULT_HORIZON_S, params=None, design=None, friction_law=None, friction_parameters=None):
    """Validated inputs -> (model, parameter array (1 row), force for the solver, horizon, display values,
    design)."""
    from .models.engagement import engagement_model
    from .params import load_params

    params = load_params(params)
    horizon_s = check_scalar("horizon_s", horizon_s, lo=0.0, lo_open=True, hi=100.0, unit="s")
    d = scenario.defaults(params)
    table, held = _force_table(fork_force_n, force_rise_ms, d["fork_force_n"])
    if callable(table):
        table, held = _tabulate(table, horizon_s, force_rise_ms)
    given = {"shift_from": shift_from, "shift_to": shift_to, "engine_rpm": engine_rpm, "delta_rpm": delta_rpm,
             "fork_force_n": held, "force_rise_ms": force_rise_ms, "mu_cone": mu_cone,
             "cone_diameter_mm": cone_diameter_mm, "n_cones": n_cones}
    values = {}
    for k, v in given.items():
        v = d[k] if v is None else v
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise InputError(f"{k} = {v!r} is not a number ({scenario.get(k).unit})")
        values[k] = float(v)
    cols = {k: np.array([v]) for k, v in values.items()}
    invalid, messages = scenario.validate(cols, params)
    if invalid[0]:
        raise InputError(messages[0])
    si = scenario.to_si(cols)
    des = _design(design)
    over = {}
    if dog_angle_deg is not None:
        over["dog_angle0"] = math.radians(check_scalar("dog_angle_deg", dog_angle_deg, lo=-360.0, hi=360.0,
                                                       unit="deg"))
    model = engagement_model()
    law_over, shown = law_overrides(friction_law, friction_parameters, params)
    over.update(law_over)
    des = {**des, "_friction": shown}
    # the detent's hang-up test looks at the largest force of the profile (a ramp or a table rises later)
    over["fork_force_max"] = float(np.max(table[1])) if table is not None else float(held)
    P = model.scenario_parameters(params, si["shift_from"], si["shift_to"], si["engine_speed"], si["speed_deficit"],
                                  si["mu_cone"], si["cone_diameter"], si["n_cones"], design=des, **over)
    rise = float(si["force_rise_s"][0])
    if table is None:
        force = (np.array([0.0, rise]), np.array([0.0, held])) if rise > 0 else held
    else:
        force = table
    return model, P, force, horizon_s, values, des


def simulate_engagement(shift_from=None, shift_to=None, *, traces=True, n_points=2000,
                        **kwargs) -> EngagementResult:
    """Simulate one whole engagement (phases 1-6) and say what happened.

    The scenario arguments (keywords) are those of :func:`synchrosim.simulate_shift` (display units:
    ``engine_rpm``, ``delta_rpm`` [rpm], ``fork_force_n`` [N], ``force_rise_ms`` [ms], ``mu_cone``,
    ``cone_diameter_mm`` [mm], ``n_cones``, ``horizon_s`` [s], ``params``, and ``friction_law`` /
    ``friction_parameters``: a built-in friction law, default the parameter set's [friction] section),
    with the parameter set's defaults. ``fork_force_n``: a constant [N] (with ``force_rise_ms`` a ramp to it), a table
    ``{"time_s": [...], "force_n": [...]}``, or a function of time [s] -> [N] (tabulated at
    :data:`FUNCTION_POINTS` points over the horizon, linear between them). ``dog_angle_deg``: the angle of the gear's dog gap to
    the sleeve's tooth at the start [deg] (default: the design's, 0). ``design``: the engagement's
    design values (a TOML file with a [design] table, or a dict of SI values by key of
    :data:`synchrosim.params.phase_sets.ENGAGEMENT_KEYS`; default the built-in set from Modelica_TDL's
    synchronizer). ``traces``: keep the ``n_points`` samples of every state and output in the result
    (the bumps are read off them either way).

    Examples
    --------
    The thesis's Fig. 5-4 shift as a whole engagement:

    >>> r = simulate_engagement(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, traces=False)
    >>> r.status, [p["name"] for p in r.phases][:3]
    ('engaged', ['travel', 'blocking', 'unblocking'])
    """
    from .solvers import generic

    n_points = int(check_scalar("n_points", n_points, lo=2, hi=1_000_000, integer=True))
    model, P, force, horizon_s, values, des = _prepare(shift_from, shift_to, **kwargs)
    run = generic.solve(model, P, force_table=force, horizon=horizon_s, log_size=512, max_events=2000,
                        parallel=False)
    # the bumps are read off the traces: a second solve with the trace grid (the same run), also when the
    # caller does not keep the traces
    grid = np.linspace(0.0, float(run.t_end[0]), n_points) if run.t_end[0] > 0 else np.zeros(1)
    trun = generic.solve(model, P, force_table=force, horizon=horizon_s, trace_times=grid, log_size=512,
                         max_events=2000, parallel=False)
    res = _result(model, run, trun, P[0], values, des)
    if not traces:
        res.traces = None
    return res


def _result(model, run, trun, p, values, des, i=0) -> EngagementResult:
    evs = run.events(i)
    t_sync = next((e.time for e in evs if e.name == "sync"), None)
    status = str(run.status[i])
    t_eng = float(run.t_event[i]) if status == "engaged" else None
    phases = _phases(run, i, model)
    dog = next((e for e in evs if e.name == "dog_contact"), None)
    slip = _gap_rpm(dog.before, p) if dog is not None else None
    impacts = sum(1 for e in evs if e.name in ("upper_impact", "lower_impact"))
    # friction energy per phase: differences of the cone and chamfer energies at the phase boundaries
    marks = [(0.0, 0.0)] + [(e.after["cone_friction_energy"] + e.after["chamfer_friction_energy"], e.time)
                            for e in evs]
    by_phase = {}
    fin = run.final
    total_end = float(fin["cone_friction_energy"][i] + fin["chamfer_friction_energy"][i])
    for ph in phases:
        e0 = max((m for m in marks if m[1] <= ph["t_start_s"]), key=lambda m: m[1])[0]
        later = [m for m in marks if m[1] <= ph["t_end_s"]]
        e1 = total_end if ph is phases[-1] else max(later, key=lambda m: m[1])[0]
        by_phase[ph["name"]] = by_phase.get(ph["name"], 0.0) + float(e1 - e0)
    first = second = None
    tr = None
    if trun is not None:
        names = model.state_names + model.output_names
        tr = {"time_s": trun.trace_times.copy(), **{n: trun.traces[n][i].copy() for n in names}}
        ph, cf = tr["phase"], tr["contact_force"]
        ring = (ph == 2) | (ph == 3)
        first = float(np.nanmax(cf[ring])) if ring.any() else None
        sl = (ph == 5) & (tr["contact"] != 0)
        second = float(np.nanmax(cf[sl])) if sl.any() else None
    energies = {n: float(fin[n][i]) for n in ("fork_work", "cone_friction_energy", "fork_loss_energy",
                                              "engine_drag_energy", "car_drag_energy", "axial_loss_energy",
                                              "chamfer_friction_energy", "impact_loss_energy", "detent_energy",
                                              "sleeve_kinetic_energy", "engine_kinetic_change", "car_kinetic_change",
                                              "energy_dissipated")}
    inputs = {k: (int(v) if scenario.get(k).integer else v) for k, v in values.items()}
    inputs["dog_angle_deg"] = math.degrees(p[model.parameter_index("dog_angle0")])
    return EngagementResult(
        status=status, reason=str(run.reason[i]), inputs=inputs, t_end_s=float(run.t_end[i]), t_sync_s=t_sync,
        t_engaged_s=t_eng, phases=phases,
        events=[{"name": e.name, "t_s": e.time, "mode_before": e.mode_before, "mode_after": e.mode_after}
                for e in evs],
        first_bump_n=first, second_bump_n=second, dog_impulse_n_s=float(fin["dog_impulse"][i]),
        dog_impacts=impacts, residual_slip_rpm=slip, friction_energy_by_phase_j=by_phase, energies_j=energies,
        energy_residual_j=float(fin["energy_residual"][i]), traces=tr,
        design_source=des.get("source", {}).get("citation", ""), friction=des.get("_friction"))


def engagement_monte_carlo(shift_from=None, shift_to=None, *, samples=200, seed=0, **kwargs) -> dict:
    """Engagements over ``samples`` random relative dog angles (uniform over one dog pitch; the rest
    of the scenario as :func:`simulate_engagement` takes it): the statuses and the spread
    (percentiles 0, 5, 50, 95, 100) of t_engaged and of the dog impulse, the second bump's
    dispersion that Lovas et al. explain by the relative tooth angle; and every sample's values."""
    from .solvers import generic

    samples = int(check_scalar("samples", samples, lo=1, hi=1_000_000, integer=True))
    seed = int(check_scalar("seed", seed, lo=0, hi=10**9, integer=True))
    if kwargs.get("dog_angle_deg") is not None:
        raise InputError("engagement_monte_carlo draws the dog angle at random: leave out dog_angle_deg")
    kwargs.pop("dog_angle_deg", None)
    model, P, force, horizon_s, values, des = _prepare(shift_from, shift_to, **kwargs)
    pitch = 2.0 * P[0, model.parameter_index("dog_half_width")] / P[0, model.parameter_index("dog_radius")]
    rng = np.random.default_rng(seed)
    PP = np.repeat(P, samples, axis=0)
    angles = rng.uniform(-0.5 * pitch, 0.5 * pitch, samples)
    PP[:, model.parameter_index("dog_angle0")] = angles
    # the parallel kernel from PARALLEL_SAMPLES rows on (below that, compiling it costs more than it saves)
    run = generic.solve(model, PP, force_table=force, horizon=horizon_s, log_size=1, max_events=2000,
                        parallel=samples >= PARALLEL_SAMPLES)
    st = run.status
    t_eng = np.where(st == "engaged", run.t_event, np.nan)
    imp = np.asarray(run.final["dog_impulse"], dtype=float)
    counts = {str(s): int(np.sum(st == s)) for s in sorted(set(st.tolist()))}

    def pct(a):
        a = a[np.isfinite(a)]
        return None if a.size == 0 else {str(q): float(np.percentile(a, q)) for q in (0, 5, 50, 95, 100)}

    return {"samples": samples, "seed": seed, "statuses": counts, "t_engaged_s": pct(t_eng),
            "dog_impulse_n_s": pct(imp), "inputs": {k: (int(v) if scenario.get(k).integer else v)
                                                    for k, v in values.items()},
            "dog_angle_deg_all": np.degrees(angles), "t_engaged_all_s": t_eng, "dog_impulse_all_n_s": imp}


#: Result columns of a batch of whole engagements (:func:`solve_engagement_batch`), after the inputs.
BATCH_COLUMNS = ("status", "reason", "t_sync_s", "t_engaged_s", "t_end_s", "dog_impacts", "dog_impulse_n_s",
                 "residual_slip_rpm", "fork_work_j", "cone_friction_energy_j", "chamfer_friction_energy_j",
                 "impact_loss_energy_j", "energy_residual_j", "error")


def solve_engagement_batch(data: dict, n: int, *, horizon_s=DEFAULT_HORIZON_S, params=None, design=None,
                           messages=None, friction_law=None, friction_parameters=None):
    """Whole engagements of many scenarios in one call of the generic solver (both cores).

    ``data``: the columns of :func:`synchrosim.solve_batch` as real numbers (display units; missing
    ones take the parameter set's values) and optionally ``dog_angle_deg`` [deg] (numbers or text);
    ``n`` rows; ``messages``: an object array of the rows' messages so far (a row with one is
    invalid), filled in place. Returns {column: array} of :data:`BATCH_COLUMNS` (``status`` and
    ``reason`` as names and sentences). A row with a bad value is ``invalid`` with its message in
    ``error``; the others are solved. ``friction_law``, ``friction_parameters``: a built-in law, as
    :func:`simulate_engagement` takes them.
    """
    from .models.engagement import engagement_model
    from .params import load_params
    from .solvers import generic
    from .status import INVALID_INPUT, INVALID, REASON_TEXT, STATUS_NAMES

    params = load_params(params)
    horizon_s = check_scalar("horizon_s", horizon_s, lo=0.0, lo_open=True, hi=100.0, unit="s")
    law_over, _ = law_overrides(friction_law, friction_parameters, params)
    d = scenario.defaults(params)
    messages = scenario.empty_messages(n) if messages is None else messages
    cols = {}
    for name in scenario.NAMES:
        cols[name] = (np.asarray(data[name], dtype=np.float64) if name in data else np.full(n, float(d[name])))
    invalid, messages = scenario.validate(cols, params, messages)
    angle = np.zeros(n)
    if "dog_angle_deg" in data:
        raw = np.asarray(data["dog_angle_deg"])
        if raw.ndim == 0:
            raw = np.full(n, raw.item(), dtype=raw.dtype if raw.dtype.kind in "fiu" else object)
        elif raw.shape != (n,):
            raise InputError(f"dog_angle_deg has {raw.size} values for {n} rows: give one per row or one number")
        if raw.dtype.kind in "fiu":
            angle = raw.astype(np.float64)
        else:
            angle = np.full(n, np.nan)
            for i, cell in enumerate(raw):
                try:
                    angle[i] = float(str(cell).strip())
                except ValueError:
                    if messages[i] == "":
                        messages[i] = f"dog_angle_deg = {cell!s} is not a number; allowed range [-360, 360] deg"
        bad = ~(np.abs(angle) <= 360.0) & (messages == "")
        for i in np.nonzero(bad)[0]:
            messages[i] = f"dog_angle_deg = {angle[i]:g} deg is outside the allowed range [-360, 360] deg"
        invalid = invalid | (messages != "")
    ok = ~invalid
    out = {k: np.full(n, np.nan) for k in BATCH_COLUMNS if k not in ("status", "reason", "error", "dog_impacts")}
    status = np.full(n, INVALID, dtype=np.int64)
    reason = np.full(n, INVALID_INPUT, dtype=np.int64)
    impacts = np.zeros(n, dtype=np.int64)
    if ok.any():
        sub = {k: v[ok] for k, v in cols.items()}
        si = scenario.to_si(sub)
        model = engagement_model()
        des = _design(design)
        P = model.scenario_parameters(params, si["shift_from"], si["shift_to"], si["engine_speed"],
                                      si["speed_deficit"], si["mu_cone"], si["cone_diameter"], si["n_cones"],
                                      design=des, dog_angle0=np.radians(angle[ok]),
                                      fork_force_max=np.asarray(sub["fork_force_n"], dtype=float), **law_over)
        m = int(ok.sum())
        rise = np.asarray(si["force_rise_s"], dtype=float)
        f = np.asarray(sub["fork_force_n"], dtype=float)
        # per-row two-point tables: a ramp to the force in the rise time, or the force held from 0
        TT = np.stack([np.zeros(m), np.where(rise > 0, rise, 1.0)], axis=1)
        FF = np.stack([np.where(rise > 0, 0.0, f), f], axis=1)
        run = generic.solve(model, P, force_table=(TT, FF), horizon=horizon_s, log_size=512, max_events=2000)
        status[ok] = run.status_code
        reason[ok] = run.reason_code
        log_k, log_t, log_yb, _ = run._log
        names = model.event_names
        k_sync, k_dog = names.index("sync"), names.index("dog_contact")
        hits = log_k == k_sync
        out["t_sync_s"][ok] = np.where(hits.any(axis=1), np.where(hits, log_t, np.inf).min(axis=1), np.nan)
        dog = log_k == k_dog
        first = np.argmax(dog, axis=1)
        has = dog.any(axis=1)
        sidx = model.state_names.index
        yb = log_yb[np.arange(m), first]
        gap = P[:, 0] + yb[:, sidx("dw_gear")] - yb[:, sidx("dw_hub")]
        out["residual_slip_rpm"][ok] = np.where(has, gap / _RPM, np.nan)
        out["t_engaged_s"][ok] = np.where(run.status == "engaged", run.t_event, np.nan)
        out["t_end_s"][ok] = run.t_end
        fin = run.final
        out["dog_impulse_n_s"][ok] = fin["dog_impulse"]
        for col, state in (("fork_work_j", "fork_work"), ("cone_friction_energy_j", "cone_friction_energy"),
                           ("chamfer_friction_energy_j", "chamfer_friction_energy"),
                           ("impact_loss_energy_j", "impact_loss_energy"), ("energy_residual_j", "energy_residual")):
            out[col][ok] = fin[state]
        imp = np.isin(log_k, [names.index("upper_impact"), names.index("lower_impact")]).sum(axis=1)
        impacts[ok] = imp
    res = {"status": np.asarray(STATUS_NAMES, dtype=object)[status],
           "reason": np.asarray(REASON_TEXT, dtype=object)[reason], **out, "dog_impacts": impacts,
           "error": messages}
    return {k: res[k] for k in BATCH_COLUMNS}
