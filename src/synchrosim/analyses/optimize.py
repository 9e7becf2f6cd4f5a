"""The optimizer (issue 14): the synchronizer that passes every design check of every shift, up and down,
at the worst case of the given tolerances, and is the smallest (or the fastest, or the coolest) doing so.

**Design variables** (:data:`VARIABLES`, bounds in display units, each can be bounded or fixed):
``n_cones`` (a whole number), ``cone_diameter_mm`` (mean diameter D_m), ``cone_width_mm`` (b_w),
``cone_angle_deg`` (alpha_c), ``flank_angle_deg`` (the chamfer's beta_s) and ``fork_force_n`` (a variable
only when no fork force is given: with ``fork_force_n=`` the force is a condition, as ``check --force``
takes it), and the ring's material when several are given (one search per material).

**Objectives** (:data:`OBJECTIVES`): ``area`` (the friction area n_cones pi D_m b_w [mm^2]),
``shift_time`` (the longest synchronization time over every shift and tolerance corner [ms]),
``specific_power`` (the highest Eq. 20 specific power [W/mm^2]) and ``temperature`` (the ring's highest
peak surface temperature [degC]). One objective: a genetic algorithm
(pymoo's GA) then a local refinement (scipy's SLSQP on the continuous variables, every shift's
constraint kept apart so that they are smooth), then each continuous variable pushed, by bisection, as far
as the checks allow in the direction that lowers the objective, judged by :func:`design_checks` itself.
The answer therefore lies on its constraints, and ``synchrosim check`` passes it. Several objectives:
NSGA-II (pymoo) and the Pareto front; the answer is the front's best design for the first objective.
The other results can be bounded: ``max_shift_time_ms``, ``max_specific_power_w_mm2``.

**Constraints**: every design check that :func:`synchrosim.analyses.design_checks.design_checks` makes
for the parameter set (``self_locking``, ``blocking_safety``, ``full_engagement``, ``engine_idle``,
``tire_slip``, ``ring_yield``, ``specific_power``) at the conditions of ``check`` (the set's design
upshift and downshift engine speeds, ``delta_rpm``, the fork force, mu_cone), on every shift of
:func:`gearbox_shifts`, at the nominal design and at every corner of the tolerance box. A tolerance is
``NAME=HALF_WIDTH`` in the variable's unit (``mu_cone=0.02``: mu from 0.08 to 0.12) or ``NAME=P%``.

**Evaluation.** A population of P designs, C tolerance corners and S shifts is one batch of P C S shifts
through :func:`synchrosim.api.solve_arrays`. The cone angle enters the two-inertia model only through the
synchronization torque per newton (Eq. 3-4), so each row's design is given to the batch as its mean
diameter, its number of cones and an equivalent mu_cone with the same torque per newton at the set's
cone angle; every check uses the design's true values. With a ``dask.distributed`` client the
population is solved in chunks on its workers (:mod:`synchrosim.cluster`).
"""

from __future__ import annotations

import itertools
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, check_scalar, nearest_key

__all__ = ["DesignVariable", "VARIABLES", "OBJECTIVES", "OBJECTIVE_COLUMNS", "TOLERANCES", "parse_tolerance", "parse_bound",
           "parse_fix", "DesignProblem", "design_problem", "evaluate_designs", "passing_fraction", "design_params", "optimize",
           "OptimizationResult", "worst_case_checks", "write_design", "NO_DIRECT_EFFECT", "WHOLE_NUMBER", "BOUNDARY_TOLERANCE",
           "check_command"]

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class DesignVariable:
    """One design variable: its name (display unit in the name), unit, default bounds, whether it is a
    whole number, where it lives in the parameter set, and the factor to SI (si = value * factor)."""

    name: str
    unit: str
    lo: float
    hi: float
    integer: bool
    section: str
    key: str
    factor: float
    label: str


#: The design variables and their default bounds: inside the ranges synchronizers have
#: (:data:`synchrosim.params.schema.PLAUSIBLE`), the diameter and force about the thesis's car's.
VARIABLES = {v.name: v for v in (
    DesignVariable("n_cones", "-", 1, 3, True, "synchronizer", "n_cones", 1.0, "number of cones"),
    DesignVariable("cone_diameter_mm", "mm", 40.0, 150.0, False, "synchronizer", "cone_diameter", 1e-3,
                   "mean cone diameter D_m"),
    DesignVariable("cone_width_mm", "mm", 4.0, 25.0, False, "synchronizer", "cone_width", 1e-3,
                   "cone width b_w"),
    DesignVariable("cone_angle_deg", "deg", 5.0, 12.0, False, "synchronizer", "cone_angle", _DEG,
                   "cone angle alpha_c"),
    DesignVariable("flank_angle_deg", "deg", 20.0, 70.0, False, "synchronizer", "flank_angle", _DEG,
                   "chamfer (flank) angle beta_s"),
    DesignVariable("fork_force_n", "N", 300.0, 5000.0, False, "scenario", "fork_force", 1.0, "fork force F_f"),
)}

#: The objectives: (what it is, unit).
OBJECTIVES = {"area": ("friction area n_cones pi D_m b_w", "mm^2"),
              "shift_time": ("longest synchronization time over every shift", "ms"),
              "specific_power": ("highest specific power E_dis / (A t_sync) over every shift (Eq. 20)", "W/mm^2"),
              "temperature": ("highest peak surface temperature of the ring over every shift (bulk plus flash)",
                              "degC")}

#: Each objective's column (with its unit) in the Pareto front's CSV.
OBJECTIVE_COLUMNS = {"area": "friction_area_mm2", "shift_time": "shift_time_ms",
                     "specific_power": "specific_power_w_mm2", "temperature": "peak_surface_temperature_c"}

#: The quantities a tolerance may be put on, and their units.
TOLERANCES = {"mu_cone": "-", "mu_flank": "-", "fork_force_n": "N", "cone_angle_deg": "deg",
              "flank_angle_deg": "deg", "cone_diameter_mm": "mm", "cone_width_mm": "mm"}

#: What :attr:`OptimizationResult.limited_by` says of a variable the objective does not depend on
#: directly (the cone and chamfer angles of the friction area): set with the others by the search.
NO_DIRECT_EFFECT = "no direct effect on the objective (set with the others)"

#: What :attr:`OptimizationResult.limited_by` says of a whole-number variable (the number of cones).
WHOLE_NUMBER = "a whole number, chosen by the search"

#: Bisection stops when a variable's step is below this fraction of its value.
BOUNDARY_TOLERANCE = 1e-4


def parse_tolerance(text) -> tuple:
    """``NAME=HALF_WIDTH`` or ``NAME=P%`` as (name, half-width in the unit, relative: bool).

    >>> parse_tolerance("mu_cone=0.02")
    ('mu_cone', 0.02, False)
    """
    name, sep, value = str(text).partition("=")
    name = name.strip()
    if not sep or not value.strip():
        raise InputError(f"--tolerance {text!r}: give NAME=HALF_WIDTH (e.g. mu_cone=0.02) or NAME=P% "
                         f"(e.g. fork_force_n=5%)")
    if name not in TOLERANCES:
        raise InputError(f"--tolerance {name!r} is not a quantity that takes a tolerance; {nearest_key(name, TOLERANCES)}")
    value = value.strip()
    rel = value.endswith("%")
    try:
        w = float(value[:-1] if rel else value)
    except ValueError:
        raise InputError(f"--tolerance {name}={value}: the half-width must be a number"
                         + ("" if TOLERANCES[name] == "-" else f" in {TOLERANCES[name]}") + " or a percentage") from None
    if not math.isfinite(w) or not w >= 0 or (rel and w >= 100):
        raise InputError(f"--tolerance {name}={value}: the half-width must be in "
                         + ("[0, 100) %" if rel else "[0, inf)" + ("" if TOLERANCES[name] == "-" else
                                                                 f" {TOLERANCES[name]}")))
    return name, (w / 100.0 if rel else w), rel


def parse_bound(text) -> tuple:
    """``NAME=LOW:HIGH`` (display units) as (name, low, high)."""
    name, sep, value = str(text).partition("=")
    name = name.strip()
    if name not in VARIABLES:
        raise InputError(f"--bound {name!r} is not a design variable; {nearest_key(name, VARIABLES)}")
    lo, colon, hi = value.partition(":")
    try:
        lo, hi = float(lo), float(hi)
    except ValueError:
        lo = hi = math.nan
    if not sep or not colon or not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise InputError(f"--bound {text!r}: give {name}=LOW:HIGH with LOW < HIGH in {VARIABLES[name].unit}")
    return name, lo, hi


def parse_fix(text) -> tuple:
    """``NAME=VALUE`` (display unit) as (name, value): the variable held at that value."""
    name, sep, value = str(text).partition("=")
    name = name.strip()
    if name not in VARIABLES:
        raise InputError(f"--fix {name!r} is not a design variable; {nearest_key(name, VARIABLES)}")
    try:
        v = float(value)
    except ValueError:
        v = math.nan
    if not sep or not math.isfinite(v):
        raise InputError(f"--fix {text!r}: give {name}=VALUE, a number in {VARIABLES[name].unit}")
    return name, v


@dataclass(frozen=True)
class DesignProblem:
    """What is optimized: the parameter set, the free variables and their bounds (display units), the
    values of the others, the conditions of ``check``, the tolerance corners, the shifts, the objectives
    and the bounds on the results."""

    params: object
    free: tuple                 # names of the free variables, in VARIABLES' order
    lower: tuple
    upper: tuple
    fixed: dict                 # display values of the variables that are not free
    delta_rpm: float
    mu_cone: float
    shifts: tuple
    starts: tuple               # engine speed at each shift's start [rad/s]
    corners: tuple              # each a dict {tolerance name: signed half-width (display unit)}
    tolerances: dict            # {name: (half-width, relative)}
    objectives: tuple
    checks: tuple               # the design checks judged
    max_shift_time_s: float = math.nan
    max_specific_power_w_mm2: float = math.nan
    #: None: every check at the worst case of the tolerance box (its 2^k corners). A probability P: every
    #: check at the nominal design, and all checks together with probability P over ``corners[1:]``,
    #: samples of normals whose standard deviations are each half-width / ``sigmas``.
    reliability: float = None
    sigmas: float = 3.0
    #: The ring's friction material (:class:`synchrosim.params.materials.Material`) or None; its limits
    #: are checks too, and its sliding coefficient is the nominal mu_cone unless one is given.
    material: object = None

    @property
    def check_corners(self) -> tuple:
        """The corners :func:`design_checks` judges: every one (worst case), or the nominal design only."""
        return self.corners if self.reliability is None else self.corners[:1]

    @property
    def integer(self) -> np.ndarray:
        return np.array([VARIABLES[k].integer for k in self.free])

    def values(self, X) -> dict:
        """Display values {variable: array (P,)} of the designs X (P, n_free), the fixed ones broadcast."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        out = {k: np.full(X.shape[0], float(v)) for k, v in self.fixed.items()}
        for j, k in enumerate(self.free):
            out[k] = np.round(X[:, j]) if VARIABLES[k].integer else X[:, j]
        return out


def _range_of(section, key):
    from ..params import schema

    f = schema.SECTIONS[section][key]
    return f


def design_problem(params=None, *, fork_force_n=None, delta_rpm=None, mu_cone=None, objectives=("area",),
                   tolerances=(), bounds=(), fix=(), max_shift_time_ms=None, max_specific_power_w_mm2=None,
                   shifts=None, reliability=None, samples=512, sigmas=3.0, seed=1, material=None) -> DesignProblem:
    """Check and assemble a :class:`DesignProblem` (module docstring). ``tolerances``, ``bounds`` and
    ``fix``: texts as :func:`parse_tolerance`, :func:`parse_bound`, :func:`parse_fix` take them, or
    tuples already parsed."""
    from ..api import load_params
    from .conditions import condition, design_start, gearbox_shifts
    from ..model import RPM
    from .design_checks import unavailable_checks, validate_shifts

    params = load_params(params)
    syn, des = params.synchronizer, params.design
    if syn.friction_area:
        raise InputError("optimize: the parameter set gives synchronizer.friction_area, an area that does not "
                         "follow the geometry; give synchronizer.cone_width instead (A = n_cones pi D_m b_w)")
    if syn.flank_angle is None or syn.mu_flank is None:
        raise InputError("optimize: the blocking and engagement checks need synchronizer.flank_angle and "
                         "mu_flank, which the parameter set lacks")
    if syn.cone_width is None:
        raise InputError("optimize: the friction area (the area objective and the specific_power check) needs "
                         "synchronizer.cone_width, which the parameter set lacks: give it (e.g. cone_width = "
                         "\"9 mm\")")
    objectives = tuple(objectives if not isinstance(objectives, str) else objectives.split(","))
    objectives = tuple(o.strip() for o in objectives)
    for o in objectives:
        if o not in OBJECTIVES:
            raise InputError(f"objective {o!r} is not known; {nearest_key(o, OBJECTIVES)}")
    if not objectives or len(set(objectives)) != len(objectives):
        raise InputError(f"objective: give one or more of {', '.join(OBJECTIVES)}, each once")

    lo = {k: v.lo for k, v in VARIABLES.items()}
    hi = {k: v.hi for k, v in VARIABLES.items()}
    fixed = {}
    bounded = set()
    for b in bounds:
        name, a, z = parse_bound(b) if isinstance(b, str) else b
        lo[name], hi[name] = float(a), float(z)
        bounded.add(name)
    for f in fix:
        name, v = parse_fix(f) if isinstance(f, str) else f
        if name in bounded:
            raise InputError(f"{name} is both bounded (--bound) and fixed (--fix); give one")
        fixed[name] = float(v)
    if fork_force_n is not None:
        if "fork_force_n" in fixed:
            raise InputError("the fork force is given twice (fork_force_n and --fix fork_force_n)")
        if "fork_force_n" in bounded:
            raise InputError("--bound fork_force_n goes without --force: with a fork force given it is a condition, "
                             "not a design variable")
        fixed["fork_force_n"] = condition("fork_force_n", fork_force_n)
    for name, var in VARIABLES.items():
        f = _range_of(var.section, var.key)          # the schema's range, in the display unit (= the variable's)
        flo, fhi = f.lo, f.hi
        if name in fixed:
            check_scalar(name, fixed[name], lo=flo, hi=fhi, lo_open=f.lo_open, hi_open=f.hi_open, unit=var.unit,
                         integer=var.integer)
            continue
        for side, value in (("lower", lo[name]), ("upper", hi[name])):
            check_scalar(f"{name} ({side} bound)", value, lo=flo, hi=fhi, lo_open=f.lo_open, hi_open=f.hi_open,
                         unit=var.unit)
        if var.integer:
            given = (lo[name], hi[name])
            lo[name], hi[name] = math.ceil(lo[name]), math.floor(hi[name])
            if lo[name] > hi[name]:
                raise InputError(f"{name}: the bounds {given[0]:g}:{given[1]:g} hold no whole number; allowed "
                                 f"range [{f.lo:g}, {f.hi:g}]")
            if lo[name] == hi[name]:
                fixed[name] = float(lo[name])
    free = tuple(k for k in VARIABLES if k not in fixed)
    if not free:
        raise InputError("optimize: every design variable is fixed; free at least one")

    delta = params.scenario.speed_deficit / RPM if delta_rpm is None else condition("delta_rpm", delta_rpm)
    mat = None
    if material is not None:
        from ..params.materials import material_and_mu

        mat, mu_cone = material_and_mu(material, mu_cone)
        if mu_cone is None:
            raise InputError(f"material {mat.name!r} gives no sliding coefficient (mu_dynamic): give --mu")
    mu = syn.mu_cone if mu_cone is None else condition("mu_cone", mu_cone)
    shifts = tuple(gearbox_shifts(params) if shifts is None else validate_shifts(shifts, params.gearbox.n_gears))
    starts = tuple(design_start(params, a, b) for a, b in shifts)

    tol = {}
    for t in tolerances:
        name, w, rel = parse_tolerance(t) if isinstance(t, str) else t
        if name in tol:
            raise InputError(f"--tolerance {name} is given twice")
        if w > 0:
            tol[name] = (float(w), bool(rel))
    _check_condition_ends(tol, mu, float(syn.mu_flank), fixed.get("fork_force_n"))
    if reliability is None:
        if len(tol) > 6:
            raise InputError(f"{len(tol)} tolerances: at most 6 (the worst case is judged at every one of the "
                             f"2^k corners; with a reliability, samples take any number)")
        corners = [{}] + [dict(zip(tol, signs)) for signs in itertools.product((-1.0, 1.0), repeat=len(tol))] \
            if tol else [{}]
    else:
        reliability = check_scalar("reliability", reliability, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
        samples = int(check_scalar("samples", samples, lo=16, hi=100_000, integer=True))
        sigmas = check_scalar("sigmas", sigmas, lo=0.5, hi=10.0, unit="standard deviations")
        if not tol:
            raise InputError("reliability: give the tolerances it is judged over (--tolerance NAME=HALF_WIDTH)")
        corners = [{}] + _normal_samples(tol, samples, sigmas, seed)
    skip = unavailable_checks(params)
    checks = tuple(c for c in ("self_locking", "blocking_safety", "full_engagement", "engine_idle", "tire_slip",
                               "ring_yield", "specific_power") if c not in skip)
    if mat is not None:
        from .design_checks import unavailable_material_checks
        from .robust import MATERIAL_CHECKS     # the limits one shift's loads judge (the duty cycle's: at the end)

        checks += tuple(k for k in MATERIAL_CHECKS if k not in unavailable_material_checks(mat))
    cap_t = math.nan if max_shift_time_ms is None else \
        check_scalar("max_shift_time_ms", max_shift_time_ms, lo=0.0, lo_open=True, unit="ms") * 1e-3
    cap_p = math.nan if max_specific_power_w_mm2 is None else \
        check_scalar("max_specific_power_w_mm2", max_specific_power_w_mm2, lo=0.0, lo_open=True, unit="W/mm^2")
    return DesignProblem(params=params, free=free, lower=tuple(float(lo[k]) for k in free),
                         upper=tuple(float(hi[k]) for k in free), fixed={k: float(v) for k, v in fixed.items()},
                         delta_rpm=float(delta), mu_cone=float(mu), shifts=shifts, starts=starts,
                         corners=tuple(corners), tolerances=tol, objectives=objectives, checks=checks,
                         max_shift_time_s=cap_t, max_specific_power_w_mm2=cap_p,
                         reliability=None if reliability is None else float(reliability), sigmas=float(sigmas),
                         material=mat)


def _check_condition_ends(tol, mu, mu_flank, force):
    """A tolerance on mu_cone, mu_flank or a given fork force must keep both ends of the box in range (> 0, >= 0);
    the design variables' tolerances are judged per design (a corner outside its range fails it)."""
    for name, nominal, what in (("mu_cone", mu, "> 0"), ("mu_flank", mu_flank, ">= 0"),
                                ("fork_force_n", force, ">= 0")):
        if name not in tol or nominal is None:
            continue
        w, rel = tol[name]
        low = nominal * (1.0 - w) if rel else nominal - w
        if not (low > 0 if what == "> 0" else low >= 0):
            most = "100 %" if rel else f"{nominal:g}"
            raise InputError(f"--tolerance {name}={w * 100 if rel else w:g}{' %' if rel else ''}: its lower end "
                             f"{low:g} is outside {name}'s allowed range {what}; the half-width must be below {most}")


def _normal_samples(tol, n, sigmas, seed) -> list:
    """n samples of every toleranced quantity as multiples of its half-width: standard normals (scrambled
    Sobol' points, :func:`synchrosim.analyses.robust.sample_inputs`) divided by ``sigmas``."""
    from .robust import Distribution, sample_inputs

    z = sample_inputs([Distribution(k, "normal", (0.0, 1.0)) for k in tol], int(n), int(seed), "sobol")
    return [{k: float(z[k][i]) / float(sigmas) for k in tol} for i in range(int(n))]


def _set_values(params) -> dict:
    """The parameter set's own value of every design variable (display units)."""
    return {name: float(getattr(getattr(params, var.section), var.key)) / var.factor
            for name, var in VARIABLES.items()}


@dataclass
class DesignEvaluation:
    """The designs' objectives (P, n_obj), their constraints {name: (P,)} (<= 0 holds; each the worst over
    every shift and corner, relative to its limit) and the raw worst-case values."""

    objectives: np.ndarray
    constraints: dict
    detail: dict = field(default_factory=dict, repr=False)

    @property
    def G(self) -> np.ndarray:
        return np.column_stack([self.constraints[k] for k in self.constraints]) if self.constraints else \
            np.zeros((self.objectives.shape[0], 0))

    @property
    def feasible(self) -> np.ndarray:
        return np.all(self.G < 0.0, axis=1)


def _design_arrays(problem, X):
    """SI arrays (P,) of every design quantity of the designs X."""
    base = _set_values(problem.params)
    v = problem.values(X)
    P = np.atleast_2d(X).shape[0]
    get = {k: (v[k] if k in v else np.full(P, base[k])) for k in VARIABLES}
    return {"n_cones": get["n_cones"], "cone_diameter": get["cone_diameter_mm"] * 1e-3,
            "cone_width": get["cone_width_mm"] * 1e-3, "cone_angle": get["cone_angle_deg"] * _DEG,
            "flank_angle": get["flank_angle_deg"] * _DEG, "fork_force": get["fork_force_n"]}


#: Where each toleranced quantity lives among the SI design quantities, and its factor to SI.
_TOLERANCE_KEYS = {"mu_cone": ("mu_cone", 1.0), "mu_flank": ("mu_flank", 1.0), "fork_force_n": ("fork_force", 1.0),
                   "cone_angle_deg": ("cone_angle", _DEG), "flank_angle_deg": ("flank_angle", _DEG),
                   "cone_diameter_mm": ("cone_diameter", 1e-3), "cone_width_mm": ("cone_width", 1e-3)}


def _at_corners(problem, d, corners):
    """The SI design quantities of ``d`` (arrays (P,)) at each of ``corners`` (dicts {name: multiple of the
    half-width}), with mu_cone and mu_flank: arrays (P, C)."""
    syn = problem.params.synchronizer
    P, C = d["cone_diameter"].size, len(corners)
    base = {**d, "mu_cone": np.full(P, problem.mu_cone), "mu_flank": np.full(P, float(syn.mu_flank))}
    out = {k: np.repeat(np.asarray(v, dtype=float)[:, None], C, axis=1) for k, v in base.items()}
    for name, (w, rel) in problem.tolerances.items():
        m = np.array([c.get(name, 0.0) for c in corners])[None, :]
        k, f = _TOLERANCE_KEYS[name]
        out[k] = out[k] * (1.0 + m * w) if rel else out[k] + m * w * f
    return out


def _with_corner(problem, d, corner):
    """The SI design quantities of ``d`` at one tolerance corner (arrays (P,))."""
    return {k: v[:, 0] for k, v in _at_corners(problem, d, [corner]).items()}


def _rows(problem, X):
    """Every (design, corner, shift) of X as a batch of rows, with the per-row design values: a dict of
    arrays of length P C S (design slowest, shift fastest) and the shape (P, C, S)."""
    from .. import physics

    syn = problem.params.synchronizer
    d = _design_arrays(problem, X)
    P, C, S = d["cone_diameter"].size, len(problem.corners), len(problem.shifts)
    q = _at_corners(problem, d, problem.corners)                                        # (P, C)
    q = {k: np.repeat(v[:, :, None], S, axis=2) for k, v in q.items()}                 # (P, C, S)
    L = syn.generatrix_half_length
    per_n = physics.synchronization_torque_per_force(q["mu_cone"], q["cone_diameter"] / 2.0, q["cone_angle"],
                                                     q["n_cones"], L)
    unit = physics.synchronization_torque_per_force(1.0, q["cone_diameter"] / 2.0, syn.cone_angle, q["n_cones"], L)
    q["per_n"] = per_n
    q["mu_equivalent"] = per_n / unit
    a = np.array([s[0] for s in problem.shifts], dtype=float)
    b = np.array([s[1] for s in problem.shifts], dtype=float)
    q["shift_from"] = np.broadcast_to(a, (P, C, S))
    q["shift_to"] = np.broadcast_to(b, (P, C, S))
    q["start"] = np.broadcast_to(np.array(problem.starts, dtype=float), (P, C, S))
    return q, (P, C, S)


def _solve(problem, q, shape):
    from ..api import solve_arrays
    from ..model import RPM

    n = int(np.prod(shape))
    cols = {"shift_from": q["shift_from"].reshape(n).astype(float), "shift_to": q["shift_to"].reshape(n).astype(float),
            "engine_rpm": q["start"].reshape(n) / RPM, "delta_rpm": np.full(n, problem.delta_rpm),
            "fork_force_n": q["fork_force"].reshape(n), "mu_cone": q["mu_equivalent"].reshape(n),
            "cone_diameter_mm": q["cone_diameter"].reshape(n) * 1e3, "n_cones": q["n_cones"].reshape(n)}
    res = solve_arrays(cols, horizon_s=10.0, params=problem.params)
    out = {k: np.asarray(v).reshape(shape) for k, v in res.items()
           if k in ("status", "t_sync_s", "energy_dissipated_j", "engine_rpm_min")}
    if problem.material is not None or "temperature" in problem.objectives:
        from ..cone_loads import batch_loads

        area = (q["n_cones"] * math.pi * q["cone_diameter"] * q["cone_width"]).reshape(n)
        loads = batch_loads(cols, res, problem.params, material=problem.material, area=area,
                            sin_cone_angle=np.sin(q["cone_angle"]).reshape(n))
        out.update({k: np.asarray(v, dtype=float).reshape(shape) for k, v in loads.items()})
    return out


def evaluate_designs(problem: DesignProblem, X, client=None, chunks=None) -> DesignEvaluation:
    """Objectives and worst-case constraints of the designs X (P, n_free), display units (module docstring).

    Each constraint is relative to its limit and holds when < 0: e.g. ``specific_power`` is
    max(sp / sp_max) - 1 over every shift and corner. A shift that does not synchronize fails
    ``specific_power`` and ``engine_idle`` (+1)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    if client is not None and X.shape[0] > 1:
        from ..cluster import map_chunks, piece_edges

        edges = piece_edges(X.shape[0], client, 2, chunks)
        parts = map_chunks(_evaluate_chunk, [(problem, X[lo:hi]) for lo, hi in zip(edges[:-1], edges[1:])], client)
        return DesignEvaluation(np.concatenate([p.objectives for p in parts]),
                                {k: np.concatenate([p.constraints[k] for p in parts]) for k in parts[0].constraints},
                                {k: np.concatenate([p.detail[k] for p in parts]) for k in parts[0].detail})
    per = _per_shift(problem, X)
    return DesignEvaluation(per["objectives"], _aggregate(problem, per["g"]), per["detail"])


def _aggregate(problem, g) -> dict:
    """The constraints of each design from every (design, corner, shift)'s: the worst over every shift and
    corner; with a reliability, the worst over the shifts at the nominal design, and ``reliability``: the
    ceil(P N)-th smallest, over the N samples, of the worst of every check and shift (< 0: at least that
    many samples pass every check, i.e. the probability of passing is at least P)."""
    if problem.reliability is None:
        return {k: v.reshape(v.shape[0], -1).max(axis=1) for k, v in g.items()}
    out = {k: v[:, 0, :].max(axis=1) for k, v in g.items()}
    joint = np.max(np.stack([v[:, 1:, :].max(axis=2) for v in g.values()]), axis=0)     # (P, N)
    k = math.ceil(problem.reliability * joint.shape[1]) - 1
    out["reliability"] = np.sort(joint, axis=1)[:, min(k, joint.shape[1] - 1)]
    return out


def passing_fraction(problem, X) -> np.ndarray:
    """With a reliability: the fraction of the problem's samples at which each design passes every check."""
    per = _per_shift(problem, np.atleast_2d(X))["g"]
    joint = np.max(np.stack([v[:, 1:, :].max(axis=2) for v in per.values()]), axis=0)
    return np.mean(joint < 0.0, axis=1)


def _evaluate_chunk(job):
    problem, X = job
    return evaluate_designs(problem, X)


def _per_shift(problem, X):
    """The relative constraint of every check at every (design, corner, shift), and the objectives."""
    from .. import physics
    from ..model import RPM
    from ..status import STATUS_NAMES

    params = problem.params
    syn, veh, des = params.synchronizer, params.vehicle, params.design
    q, shape = _rows(problem, X)
    r = _solve(problem, q, shape)
    synced = r["status"] == STATUS_NAMES.index("synced")
    t = np.asarray(r["t_sync_s"], dtype=float)
    F = q["fork_force"]
    tau_s = q["per_n"] * F
    tau_i = physics.index_torque(F, syn.sleeve_radius, q["flank_angle"], q["mu_flank"])
    area_mm2 = q["n_cones"] * math.pi * q["cone_diameter"] * q["cone_width"] * 1e6
    with np.errstate(divide="ignore", invalid="ignore"):
        sp = np.where(t > 0, r["energy_dissipated_j"] / (t * area_mm2), 0.0)
    sp = np.where(synced, sp, np.inf)
    t_eff = np.where(synced, t, np.inf)
    g = {}
    fail = 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        if "self_locking" in problem.checks:
            g["self_locking"] = q["mu_cone"] / np.tan(q["cone_angle"]) - 1.0
        if "blocking_safety" in problem.checks:
            g["blocking_safety"] = tau_i / tau_s - 1.0
        if "full_engagement" in problem.checks:
            ratio_to = np.array([params.gearbox.ratio(b) for _, b in problem.shifts])
            ratio_from = np.array([params.gearbox.ratio(a) for a, _ in problem.shifts])
            target = np.array(problem.starts) * ratio_to / ratio_from
            drag = physics.reflected_engine_drag(target / ratio_to, veh.engine_coulomb_drag, veh.engine_viscous_drag,
                                                 ratio_to, veh.engine_drag_reflection)
            f_min = physics.minimum_engagement_force(np.broadcast_to(drag, shape), syn.sleeve_radius,
                                                     q["flank_angle"], q["mu_flank"])
            g["full_engagement"] = 1.0 - F / f_min
        if "engine_idle" in problem.checks:
            down = np.array([b < a for a, b in problem.shifts])
            idle = veh.engine_idle_speed / RPM
            gi = np.where(synced, 1.0 - np.asarray(r["engine_rpm_min"], dtype=float) / idle, fail)
            g["engine_idle"] = np.where(down[None, None, :], gi, -np.inf)      # upshifts: no idle check
        if "tire_slip" in problem.checks:
            hub = float(physics.tire_slip_hub_torque(veh.tire_slip_wheel_torque, veh.final_drive_ratio))
            g["tire_slip"] = tau_s / hub - 1.0
        if "ring_yield" in problem.checks:
            g["ring_yield"] = np.asarray(physics.ring_stress(F, syn.ring_stress_per_force)) / syn.ring_yield_strength - 1.0
        if "specific_power" in problem.checks:
            g["specific_power"] = np.where(np.isfinite(sp), sp / des.specific_power_max - 1.0, fail)
        mat = problem.material
        if "cone_pressure" in problem.checks:
            g["cone_pressure"] = r["max_cone_pressure_mpa"] / (mat.max_pressure / 1e6) - 1.0
        if "friction_energy_per_area" in problem.checks:
            g["friction_energy_per_area"] = np.where(
                synced, r["friction_energy_per_area_j_mm2"] / (mat.max_specific_energy / 1e6) - 1.0, fail)
        if "surface_temperature" in problem.checks:
            g["surface_temperature"] = np.where(
                synced, r["peak_surface_temperature_c"] / mat.max_surface_temperature - 1.0, fail)
        if math.isfinite(problem.max_shift_time_s):
            g["shift_time"] = np.where(np.isfinite(t_eff), t_eff / problem.max_shift_time_s - 1.0, fail)
        if math.isfinite(problem.max_specific_power_w_mm2):
            g["max_specific_power"] = np.where(np.isfinite(sp), sp / problem.max_specific_power_w_mm2 - 1.0, fail)
    # a tolerance corner (or sample) that takes a design quantity outside its allowed range fails every check
    out_of_range = _outside_ranges(problem, q)
    g = {k: np.where(np.isnan(v) | out_of_range, fail, np.broadcast_to(v, shape)) for k, v in g.items()}
    P = shape[0]
    area = area_mm2[:, 0, 0]                 # the nominal design's (corner 0 is the nominal one)
    over = slice(None) if problem.reliability is None else slice(0, 1)     # with a reliability: the nominal
    obj = {"area": area, "shift_time": t_eff[:, over, :].reshape(P, -1).max(axis=1) * 1e3,
           "specific_power": sp[:, over, :].reshape(P, -1).max(axis=1)}
    if "peak_surface_temperature_c" in r:
        temp = np.where(synced, r["peak_surface_temperature_c"], np.inf)
        obj["temperature"] = temp[:, over, :].reshape(P, -1).max(axis=1)
    objectives = np.column_stack([obj[k] for k in problem.objectives])
    detail = {"t_sync_max_ms": obj["shift_time"], "specific_power_max_w_mm2": obj["specific_power"],
              "area_mm2": obj["area"]}
    if "temperature" in obj:
        detail["peak_surface_temperature_c"] = obj["temperature"]
    return {"g": g, "objectives": objectives, "detail": detail}


#: The SI design quantities a tolerance can move, and their fields in the parameter schema.
_RANGED = {"cone_diameter": ("synchronizer", "cone_diameter", 1e-3), "cone_width": ("synchronizer", "cone_width", 1e-3),
           "cone_angle": ("synchronizer", "cone_angle", _DEG), "flank_angle": ("synchronizer", "flank_angle", _DEG),
           "mu_cone": ("synchronizer", "mu_cone", 1.0), "mu_flank": ("synchronizer", "mu_flank", 1.0),
           "fork_force": ("scenario", "fork_force", 1.0)}


def _outside_ranges(problem, q) -> np.ndarray:
    """Where a design quantity (at its corner) leaves the parameter schema's range (display units there)."""
    bad = np.zeros(np.shape(q["cone_diameter"]), dtype=bool)
    for key, (section, field_name, factor) in _RANGED.items():
        f = _range_of(section, field_name)
        v = np.asarray(q[key], dtype=float) / factor
        if f.lo is not None:
            bad |= (v <= f.lo) if f.lo_open else (v < f.lo)
        if f.hi is not None:
            bad |= (v >= f.hi) if f.hi_open else (v > f.hi)
    return bad


def design_params(problem: DesignProblem, x, corner=None):
    """The parameter set of one design x (the free variables' display values), optionally moved to a
    tolerance corner ({name: sign}); returns (params, fork force [N], mu_cone)."""
    d = _design_arrays(problem, np.atleast_2d(x))
    if corner:
        d = _with_corner(problem, d, corner)
        mu, mu_f = float(d["mu_cone"][0]), float(d["mu_flank"][0])
    else:
        mu, mu_f = problem.mu_cone, float(problem.params.synchronizer.mu_flank)
    syn = {"n_cones": int(round(float(d["n_cones"][0]))), "cone_diameter": float(d["cone_diameter"][0]),
           "cone_width": float(d["cone_width"][0]), "cone_angle": float(d["cone_angle"][0]),
           "flank_angle": float(d["flank_angle"][0]), "mu_cone": mu, "mu_flank": mu_f}
    F = float(d["fork_force"][0])
    return problem.params.replace(synchronizer=syn, scenario={"fork_force": F}), F, mu


def worst_case_checks(problem: DesignProblem, x, material=True) -> list:
    """:func:`design_checks` of design x at the nominal values and at every tolerance corner (with a
    reliability, at the nominal values only): a list of (corner, checks). ``material=False`` leaves the
    material's checks out (they are the slow ones: a traced shift each, and a duty cycle)."""
    from .design_checks import design_checks

    from ..errors import SynchrosimError

    out = []
    for corner in problem.check_corners:
        try:
            ps, F, mu = design_params(problem, x, corner)
            checks = design_checks(ps, fork_force_n=F, mu_cone=mu, delta_rpm=problem.delta_rpm,
                                   shifts=list(problem.shifts), material=problem.material if material else None)
        except SynchrosimError as exc:     # a corner outside a parameter's range: the design fails there
            checks = exc
        out.append((corner, checks))
    return out


def _passes(problem, x, full=True, checks=None) -> bool:
    """Whether design x passes every check at every corner, and the bounds on the results. ``full=False``
    (the bisection's many trials): the material's checks from the batched evaluation instead of
    :func:`design_checks`' traced shifts, the duty cycle's ring temperature left to the final verification.
    ``checks``: :func:`worst_case_checks`' result for x (full), when it is made already."""
    for _, checks in (worst_case_checks(problem, x, material=full) if checks is None else checks):
        if isinstance(checks, Exception) or any(c.status == "FAIL" for c in checks):
            return False
    if math.isfinite(problem.max_shift_time_s) or math.isfinite(problem.max_specific_power_w_mm2) or \
            problem.reliability is not None or (problem.material is not None and not full):
        ev = evaluate_designs(problem, np.atleast_2d(x))
        return bool(ev.feasible[0])
    return True


#: With a material, the verification's steps back from the bisection's boundary (each 0.1 % of a value).
VERIFY_STEPS = 30


def _verified(problem, x) -> tuple:
    """x itself if it passes every check (the material's too); otherwise x stepped back, 0.1 % at a time,
    along the variables the objective depends on, until it does (at most :data:`VERIFY_STEPS` steps)."""
    if _passes(problem, x):
        return x, True
    pushed = [j for j, k in enumerate(problem.free) if not VARIABLES[k].integer]
    y = np.array(x, dtype=float)
    for _ in range(VERIFY_STEPS):
        for j in pushed:
            s = _direction(problem, y, j)
            y[j] = float(np.clip(y[j] * (1.0 - 1e-3 * s), problem.lower[j], problem.upper[j]))
        if _passes(problem, y):
            return y, True
    return x, False


# --------------------------------------------------------------------------- the search

def _pymoo_problem(problem, client, counter):
    from pymoo.core.problem import Problem

    class _P(Problem):
        def __init__(self):
            n_g = len(problem.checks) + math.isfinite(problem.max_shift_time_s) + \
                math.isfinite(problem.max_specific_power_w_mm2) + (problem.reliability is not None)
            super().__init__(n_var=len(problem.free), n_obj=len(problem.objectives), n_ieq_constr=int(n_g),
                             xl=np.array(problem.lower), xu=np.array(problem.upper))

        def _evaluate(self, X, out, *args, **kwargs):
            ev = evaluate_designs(problem, X, client=client)
            counter[0] += X.shape[0]
            F = np.where(np.isfinite(ev.objectives), ev.objectives, 1e30)
            out["F"] = F
            out["G"] = np.nan_to_num(ev.G, nan=1e6, posinf=1e6, neginf=-1e6)

    return _P()


def _rounding(problem):
    from pymoo.core.repair import Repair

    mask = problem.integer

    class _Round(Repair):
        def _do(self, prob, X, **kwargs):
            X = np.array(X, dtype=float)
            X[:, mask] = np.round(X[:, mask])
            return X

    return _Round()


def _search(problem, pop_size, generations, seed, client, progress, initial=None):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.callback import Callback
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.operators.sampling.lhs import LHS
    from pymoo.optimize import minimize

    counter = [0]
    history = []

    class _Progress(Callback):
        def notify(self, algorithm):
            opt = algorithm.opt
            cv = opt.get("CV")
            f = opt.get("F")
            best = float(np.min(f[:, 0])) if f is not None and len(f) and np.all(cv <= 0) else math.nan
            history.append({"generation": int(algorithm.n_gen), "evaluations": int(counter[0]),
                            "best": best, "feasible": bool(np.any(cv <= 0))})
            if progress is not None:
                progress(int(algorithm.n_gen), int(generations), best)

    sampling = LHS()
    if initial is not None and len(initial):
        from scipy.stats import qmc

        lo, hi = np.array(problem.lower), np.array(problem.upper)
        X0 = lo + qmc.LatinHypercube(len(problem.free), seed=int(seed)).random(int(pop_size)) * (hi - lo)
        init = np.clip(np.atleast_2d(np.asarray(initial, dtype=float)), lo, hi)[:int(pop_size)]
        X0[:init.shape[0]] = init
        X0[:, problem.integer] = np.round(X0[:, problem.integer])
        sampling = X0
    kw = dict(pop_size=int(pop_size), sampling=sampling, crossover=SBX(prob=0.9, eta=15),
              mutation=PM(eta=20), repair=_rounding(problem), eliminate_duplicates=True)
    algo = GA(**kw) if len(problem.objectives) == 1 else NSGA2(**kw)
    res = minimize(_pymoo_problem(problem, client, counter), algo, ("n_gen", int(generations)), seed=int(seed),
                   callback=_Progress(), verbose=False)
    return res, counter[0], history


def _refine(problem, x0):
    """SLSQP from x0 over the continuous variables (integers held), every (check, shift, corner)
    constraint apart; returns the better of x0 and its result (by the vectorized evaluation)."""
    from scipy.optimize import minimize as sp_minimize

    cont = ~problem.integer
    if not cont.any():
        return x0
    lo, hi = np.array(problem.lower)[cont], np.array(problem.upper)[cont]
    span = hi - lo

    def full(z):
        x = np.array(x0, dtype=float)
        x[cont] = lo + np.clip(z, 0.0, 1.0) * span
        return x

    cache = {}

    def per(z):
        key = tuple(np.round(z, 14))
        if key not in cache:
            p = _per_shift(problem, full(z)[None, :])
            if problem.reliability is None:        # every (check, corner, shift) apart: smooth constraints
                gs = np.concatenate([v.reshape(-1) for v in p["g"].values()]) if p["g"] else np.zeros(0)
            else:                                  # the nominal design's apart, and the reliability
                gs = np.concatenate([v[:, 0, :].reshape(-1) for v in p["g"].values()]
                                    + [_aggregate(problem, p["g"])["reliability"]])
            cache[key] = (float(p["objectives"][0, 0]), np.nan_to_num(gs, nan=1e3, posinf=1e3, neginf=-1e3))
        return cache[key]

    f0 = per((x0[cont] - lo) / span)[0]
    scale = abs(f0) if math.isfinite(f0) and f0 != 0 else 1.0
    z0 = (np.asarray(x0, dtype=float)[cont] - lo) / span
    try:
        r = sp_minimize(lambda z: per(z)[0] / scale, z0, method="SLSQP", bounds=[(0.0, 1.0)] * int(cont.sum()),
                        constraints=[{"type": "ineq", "fun": lambda z: -per(z)[1] - 1e-9}],
                        options={"maxiter": 100 if problem.reliability is None else 30, "ftol": 1e-12,
                                 "eps": 1e-7})
    except (ValueError, FloatingPointError):
        return x0
    x1 = full(r.x)
    ev = evaluate_designs(problem, np.vstack([x0, x1]))
    if ev.feasible[1] and (not ev.feasible[0] or ev.objectives[1, 0] <= ev.objectives[0, 0]):
        return x1
    return x0


def _direction(problem, x, j):
    """-1 or +1: the direction of variable j that lowers the first objective (0: no effect)."""
    x = np.array(x, dtype=float)
    h = max(abs(x[j]) * 1e-4, 1e-9)
    xs = np.vstack([x, x])
    xs[0, j] -= h
    xs[1, j] += h
    f = evaluate_designs(problem, xs).objectives[:, 0]
    if not np.all(np.isfinite(f)) or f[0] == f[1]:
        return 0
    return -1 if f[0] < f[1] else 1


def _to_boundary(problem, x):
    """Each continuous variable pushed, by bisection with :func:`design_checks`, as far as every check at
    every corner allows in the direction that lowers the first objective (or to its bound), twice over.
    Returns x, feasible throughout."""
    x = np.array(x, dtype=float)
    for sweep in range(2):
        before = x.copy()
        for j, name in enumerate(problem.free):
            if VARIABLES[name].integer:
                continue
            s = _direction(problem, x, j)
            if s == 0:
                continue
            bound = problem.lower[j] if s < 0 else problem.upper[j]
            far = x.copy()
            far[j] = bound
            if _passes(problem, far, full=False):
                x = far
                continue
            good, bad = x[j], bound
            while abs(bad - good) > BOUNDARY_TOLERANCE * max(abs(good), 1e-9):
                mid = 0.5 * (good + bad)
                trial = x.copy()
                trial[j] = mid
                if _passes(problem, trial, full=False):
                    good = mid
                else:
                    bad = mid
            x[j] = good
        if np.array_equal(x, before):       # nothing moved: a second sweep would repeat the same trials
            break
    return x


#: The step, as a fraction of a variable's value, at which :func:`_limits` looks for the check that fails.
LIMIT_STEP = 2e-3


def _limits(problem, x) -> dict:
    """{variable: what holds it where it is}: a bound it sits on, and the checks that fail a step of
    :data:`LIMIT_STEP` further in the direction that lowers the first objective."""
    out = {}
    for j, name in enumerate(problem.free):
        var = VARIABLES[name]
        if var.integer:
            out[name] = WHOLE_NUMBER
            continue
        at = {side: b for side, b in (("lower", problem.lower[j]), ("upper", problem.upper[j]))
              if abs(x[j] - b) <= 1e-9 * max(1.0, abs(b))}
        bound = "; ".join(f"at its {side} bound {b:g} {var.unit}" for side, b in at.items())
        s = _direction(problem, x, j)
        if s == 0:
            out[name] = (bound + "; " if bound else "") + NO_DIRECT_EFFECT
            continue
        if ("lower" if s < 0 else "upper") in at:
            out[name] = bound                 # the bound, not a check, stops it
            continue
        trial = np.array(x, dtype=float)
        trial[j] = float(np.clip(x[j] * (1.0 + s * LIMIT_STEP), problem.lower[j], problem.upper[j]))
        fails = _first_failure(problem, trial, full=False)
        what = f"{'smaller' if s < 0 else 'larger'} fails {fails}" if fails else \
            f"no check fails {LIMIT_STEP:.1%} {'smaller' if s < 0 else 'larger'}"
        out[name] = (bound + "; " if bound else "") + what
    return out


def _first_failure(problem, x, full=True) -> str:
    """The checks that fail at design x (name and shift, worst corner first), as a text. ``full=False``: the
    material's checks from the batched evaluation (:func:`_passes`)."""
    fails = []
    for corner, checks in worst_case_checks(problem, x, material=full):
        where = "" if not corner else " at " + ", ".join(f"{k} {'+' if s > 0 else '-'}" for k, s in corner.items())
        if isinstance(checks, Exception):
            fails.append(f"{checks}{where}")
            continue
        for c in checks:
            if c.status == "FAIL":
                fails.append(f"{c.name} ({c.shift}{where})")
    if not fails:
        ev = evaluate_designs(problem, np.atleast_2d(x))
        fails = [k for k, v in ev.constraints.items() if v[0] >= 0]
    seen = []
    for f in fails:
        if f not in seen:
            seen.append(f)
    return ", ".join(seen[:3])


@dataclass
class OptimizationResult:
    """The optimum: the design (display values), its parameter set, the objectives, the checks at every
    corner, what binds, the Pareto front (several objectives), the search's history."""

    problem: DesignProblem = field(repr=False)
    x: np.ndarray
    design: dict
    params: object = field(repr=False)
    objectives: dict
    feasible: bool
    binding: list
    limited_by: dict
    checks: list = field(repr=False)
    front: list
    history: list = field(repr=False)
    evaluations: int
    seconds: float
    message: str = ""
    #: The parameter set as given (a built-in name or a file's path), the base of the written file.
    source: object = None
    #: With a reliability: the probability required and reached (:func:`optimize`).
    reliability: dict = None
    #: With several materials: each one's result ({material, mu_cone, feasible, objectives, message}).
    materials: list = None

    def to_json(self) -> dict:
        """A JSON-ready dict (what ``--json`` prints); a number that is not finite is None."""
        return _finite(self._json())

    def _json(self) -> dict:
        p = self.problem
        return {
            "feasible": self.feasible, "message": self.message,
            "design": self.design, "objectives": self.objectives,
            "objective": list(p.objectives),
            "conditions": {"fork_force_n": p.fixed.get("fork_force_n"), "delta_rpm": p.delta_rpm,
                           "mu_cone": p.mu_cone, "shifts": [f"{a}->{b}" for a, b in p.shifts],
                           "upshift_engine_rpm": p.params.design.upshift_engine_speed * 30 / math.pi,
                           "downshift_engine_rpm": p.params.design.downshift_engine_speed * 30 / math.pi},
            "tolerances": {k: (f"+-{w * 100:g} %" if rel else f"+-{w:g}" + ("" if TOLERANCES[k] == "-"
                                                                             else f" {TOLERANCES[k]}"))
                           for k, (w, rel) in p.tolerances.items()},
            "variables": {k: {"lower": lo, "upper": hi, "unit": VARIABLES[k].unit}
                          for k, lo, hi in zip(p.free, p.lower, p.upper)},
            "fixed": dict(p.fixed),
            "binding": self.binding, "limited_by": self.limited_by,
            "pareto_front": self.front, "evaluations": self.evaluations, "seconds": self.seconds,
            "reliability": self.reliability,
            "material": None if p.material is None else p.material.name, "materials": self.materials,
        }

    def write(self, path, base=None) -> None:
        """Write the design as a parameter file (TOML) that ``synchrosim check --params`` reads."""
        write_design(self, path, base=base)

    def plot(self, path=None):
        """The Pareto front (two objectives) with the chosen design, or the search's history."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
        p = self.problem
        if len(p.objectives) >= 2 and self.front:
            a, b = p.objectives[0], p.objectives[1]
            pts = np.array([[f["objectives"][a], f["objectives"][b]] for f in self.front])
            order = np.argsort(pts[:, 0])
            ax.plot(pts[order, 0], pts[order, 1], "o-", color="tab:blue", ms=4, label="Pareto front")
            ax.plot([self.objectives[a]], [self.objectives[b]], "*", color="tab:red", ms=12,
                    label=f"written design (best {a})")
            ax.set_xlabel(f"{a}: {OBJECTIVES[a][0]} [{OBJECTIVES[a][1]}]")
            ax.set_ylabel(f"{b}: {OBJECTIVES[b][0]} [{OBJECTIVES[b][1]}]")
            ax.legend(fontsize=8)
        else:
            g = [h["generation"] for h in self.history]
            f = [h["best"] for h in self.history]
            o = p.objectives[0]
            ax.plot(g, f, "-", color="tab:blue", label="the genetic algorithm's best feasible design")
            if self.feasible:
                ax.axhline(self.objectives[o], color="tab:red", ls="--",
                           label=f"the answer, refined to its constraints: {self.objectives[o]:.6g} {OBJECTIVES[o][1]}")
            ax.set_xlabel("generation")
            ax.set_ylabel(f"best feasible {o} [{OBJECTIVES[o][1]}]")
            ax.legend(fontsize=8)
        tol = ", ".join(f"{k} +-{w:g}{' %' if rel else ''}" for k, (w, rel) in p.tolerances.items()) or "none"
        force = f"F = {p.fixed['fork_force_n']:g} N" if "fork_force_n" in p.fixed else "fork force free"
        ax.set_title(f"synchrosim optimize: {force}, deficit {p.delta_rpm:g} rpm, tolerances {tol}", fontsize=8)
        ax.grid(alpha=0.3)
        if path is not None:
            from ..io import atomic_savefig

            atomic_savefig(fig, path)
            plt.close(fig)
        return fig


def _finite(v):
    """``v`` with every float that is not finite replaced by None (JSON has no Infinity)."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


def _binding(corner_checks) -> list:
    """The checks within 1 % of their limits in :func:`worst_case_checks`' (corner, checks) pairs:
    {check, shift, corner, margin, unit, relative}."""
    out = []
    for corner, checks in corner_checks:
        if isinstance(checks, Exception):
            continue
        for c in checks:
            rel = c.margin / abs(c.limit) if c.limit else math.nan
            if math.isfinite(rel) and rel < 0.01:
                out.append({"check": c.name, "shift": c.shift, "corner": {k: ("+" if s > 0 else "-") for k, s in
                                                                          corner.items()},
                            "value": c.value, "limit": c.limit, "unit": c.unit, "margin": c.margin,
                            "relative_margin": rel})
    out.sort(key=lambda r: r["relative_margin"])
    return out


def optimize(params=None, *, fork_force_n=None, delta_rpm=None, mu_cone=None, objective="area", tolerances=(),
             bounds=(), fix=(), max_shift_time_ms=None, max_specific_power_w_mm2=None, pop_size=40,
             generations=40, seed=1, client=None, progress=None, shifts=None, initial=None, reliability=None,
             samples=512, sigmas=3.0, material=None) -> OptimizationResult:
    """Optimize the synchronizer (module docstring). ``objective``: a name of :data:`OBJECTIVES` or several
    ("area,shift_time"). Returns an :class:`OptimizationResult`; raises :class:`InputError` for bad inputs.

    With one objective the answer is on its constraints: each continuous variable that changes the
    objective is where a check (or its bound) stops it, and :func:`design_checks` passes it at every
    tolerance corner. ``progress(generation, generations, best)`` is called after every generation.
    ``initial``: designs (rows of the free variables' display values) to start the population from, e.g. an
    earlier optimum (the rest of the first population is a Latin hypercube).

    ``material``: a friction material (name or file, :func:`synchrosim.params.load_material`): its limits are
    checks too (``check --material``), and its sliding coefficient is mu_cone unless ``mu_cone`` is given. A
    list (or "a,b") makes the material a design variable: one search per material, the best returned with
    every material's result in ``materials``.

    ``reliability``: instead of the worst case, each toleranced quantity is a normal whose standard deviation
    is its half-width / ``sigmas`` (3: the half-width is three standard deviations), and the design must pass
    every check of every shift with at least this probability over ``samples`` common samples (scrambled
    Sobol'), and every check at its nominal values (which ``check`` judges). The result's ``reliability``
    gives the probability reached and an independent estimate from 4096 fresh random samples with its 95 %
    Wilson interval."""
    t0 = time.perf_counter()
    if isinstance(material, str) and "," in material:
        material = [m.strip() for m in material.split(",") if m.strip()]
    if isinstance(material, (list, tuple)):
        # the ring material as a design variable: one search per material, the best kept
        if not material:
            raise InputError("material: give at least one material")
        kw = dict(fork_force_n=fork_force_n, delta_rpm=delta_rpm, mu_cone=mu_cone, objective=objective,
                  tolerances=tolerances, bounds=bounds, fix=fix, max_shift_time_ms=max_shift_time_ms,
                  max_specific_power_w_mm2=max_specific_power_w_mm2, pop_size=pop_size, generations=generations,
                  seed=seed, client=client, progress=progress, shifts=shifts, initial=initial,
                  reliability=reliability, samples=samples, sigmas=sigmas)
        results, table = [], []
        for m in material:
            try:
                r = optimize(params, material=m, **kw)
            except InputError as exc:          # e.g. a material without a friction coefficient: say so, go on
                table.append({"material": str(getattr(m, "name", m)), "mu_cone": None, "feasible": False,
                              "objectives": None, "message": str(exc)})
                continue
            results.append(r)
            table.append({"material": r.problem.material.name, "mu_cone": r.problem.mu_cone, "feasible": r.feasible,
                          "objectives": r.objectives if r.feasible else None, "message": r.message})
        if not results:
            raise InputError("material: " + "; ".join(f"{t['material']}: {t['message']}" for t in table))
        ok = [r for r in results if r.feasible]
        best = min(ok, key=lambda r: r.objectives[r.problem.objectives[0]]) if ok else results[0]
        best.materials = table
        best.seconds = time.perf_counter() - t0
        if not ok:
            best.message = "no material gives a design that passes every check: " + "; ".join(
                f"{t['material']}: {t['message']}" for t in table)
        return best
    problem = design_problem(params, fork_force_n=fork_force_n, delta_rpm=delta_rpm, mu_cone=mu_cone,
                             objectives=objective, tolerances=tolerances, bounds=bounds, fix=fix,
                             max_shift_time_ms=max_shift_time_ms, max_specific_power_w_mm2=max_specific_power_w_mm2,
                             shifts=shifts, reliability=reliability, samples=samples, sigmas=sigmas, seed=seed,
                             material=material)
    pop_size = int(check_scalar("pop_size", pop_size, lo=4, hi=10_000, integer=True))
    generations = int(check_scalar("generations", generations, lo=1, hi=100_000, integer=True))
    if problem.reliability is not None and initial is None and len(problem.objectives) == 1 and \
            len(problem.tolerances) <= 6:
        # start from the worst case's optimum: it passes nearly every sample, so the search begins feasible
        # and ends no larger than the worst case (the more demanding requirement)
        worst = optimize(params, fork_force_n=fork_force_n, delta_rpm=delta_rpm, mu_cone=mu_cone, objective=objective,
                         tolerances=tolerances, bounds=bounds, fix=fix, max_shift_time_ms=max_shift_time_ms,
                         max_specific_power_w_mm2=max_specific_power_w_mm2, pop_size=pop_size,
                         generations=generations, seed=seed, client=client, shifts=shifts, material=material)
        if worst.feasible:
            initial = [worst.x]
    res, n_eval, history = _search(problem, pop_size, generations, seed, client, progress, initial)
    front = []
    rel = checks = None
    if res.X is None:
        # nothing feasible: the least infeasible of the last population, and what it fails
        pop = res.pop
        k = int(np.argmin(pop.get("CV")[:, 0]))
        x = np.array(pop.get("X")[k], dtype=float)
        feasible, limited = False, {}
        message = "no design within the bounds passes every check: " + (_first_failure(problem, x) or "")
    else:
        X = np.atleast_2d(res.X)
        Fv = np.atleast_2d(res.F)
        order = np.argsort(Fv[:, 0])
        x = np.array(X[order[0]], dtype=float)
        if len(problem.objectives) == 1:
            x = _refine(problem, x)
            n_eval += 1
            x = _to_boundary(problem, x)
        if problem.material is not None:
            x, feasible = _verified(problem, x)
        else:
            checks = worst_case_checks(problem, x)
            feasible = _passes(problem, x, checks=checks)
        if problem.reliability is not None and feasible:
            moved = x
            x, feasible, rel = _reliability_verified(problem, x, seed)
            if x is not moved:
                checks = None
        limited = _limits(problem, x) if len(problem.objectives) == 1 else {}
        message = "" if feasible else "the best design found fails a check: " + _first_failure(problem, x)
        if rel is not None and not feasible:
            message = (f"the best design found passes every check with probability {rel['independent_estimate']:.4f} "
                       f"on {rel['independent_samples']} fresh samples, below the {rel['required']:g} asked for")
        if len(problem.objectives) > 1:
            ev = evaluate_designs(problem, X[order])
            for i, xi in enumerate(X[order]):
                front.append({"design": _display(problem, xi),
                              "objectives": {o: float(ev.objectives[i, j]) for j, o in enumerate(problem.objectives)}})
    ev = evaluate_designs(problem, x[None, :])
    ps, F, mu = design_params(problem, x)
    objs = {o: float(v) for o, v in zip(problem.objectives, ev.objectives[0])}
    for k, key in (("area", "area_mm2"), ("shift_time", "t_sync_max_ms"), ("specific_power", "specific_power_max_w_mm2"),
                   ("temperature", "peak_surface_temperature_c")):
        if key in ev.detail:
            objs.setdefault(k, float(ev.detail[key][0]))
    if checks is None:
        checks = worst_case_checks(problem, x)
    if problem.reliability is not None and rel is None:
        rel = _reliability_report(problem, x, seed)
    binding = _binding(checks) if feasible else []
    if rel is not None and feasible:
        est, want = rel["independent_estimate"], rel["required"]
        if (est - want) / want < 0.01:
            binding.insert(0, {"check": "reliability", "shift": "every shift", "corner": {}, "value": est,
                               "limit": want, "unit": "-", "margin": est - want,
                               "relative_margin": (est - want) / want})
    return OptimizationResult(problem=problem, x=x, design=_display(problem, x), params=ps, objectives=objs,
                              feasible=bool(feasible), binding=binding,
                              limited_by=limited, checks=checks, front=front, history=history, evaluations=int(n_eval),
                              seconds=time.perf_counter() - t0, message=message,
                              source=_source_of(params), reliability=rel)


def _source_of(params):
    """What a written file can name as its base: a built-in set's name or a file's path, also for a
    ParameterSet equal to the built-in set it is named after (None: any other ParameterSet, whose values may
    differ from any file's)."""
    from ..params.sets import DEFAULT_SET, builtin_sets, load_params

    if params is None:
        return DEFAULT_SET
    if isinstance(params, (str, os.PathLike)):
        return params
    name = getattr(params, "name", None)
    return name if name in builtin_sets() and params == load_params(name) else None


#: Fresh random samples of the independent estimate of a design's reliability.
RELIABILITY_CHECK_SAMPLES = 4096


def _reliability_report(problem, x, seed) -> dict:
    """The probability that design x passes every check: over the problem's samples, and over
    :data:`RELIABILITY_CHECK_SAMPLES` fresh ones (plain random, another seed) with its Wilson interval."""
    import dataclasses

    from .robust import wilson_interval

    on = float(passing_fraction(problem, x)[0])
    rng = np.random.default_rng(int(seed) + 7919)
    names = list(problem.tolerances)
    z = rng.standard_normal((RELIABILITY_CHECK_SAMPLES, len(names))) / problem.sigmas
    fresh = dataclasses.replace(problem, corners=({},) + tuple({k: float(z[i, j]) for j, k in enumerate(names)}
                                                               for i in range(z.shape[0])))
    k = int(round(float(passing_fraction(fresh, x)[0]) * RELIABILITY_CHECK_SAMPLES))
    lo, hi = wilson_interval(k, RELIABILITY_CHECK_SAMPLES)
    return {"required": problem.reliability, "sigmas": problem.sigmas, "samples": len(problem.corners) - 1,
            "achieved_on_samples": on, "independent_estimate": k / RELIABILITY_CHECK_SAMPLES,
            "independent_ci95": [lo, hi], "independent_samples": RELIABILITY_CHECK_SAMPLES}


def _reliability_verified(problem, x, seed) -> tuple:
    """Design x checked on fresh samples (:func:`_reliability_report`): a search tuned to its own samples can
    fall short on others. Short of the probability asked for, x steps back, 0.1 % at a time along the
    continuous variables the objective depends on, until the fresh estimate reaches it (at most
    :data:`VERIFY_STEPS` steps; each step is judged at the nominal values by :func:`design_checks` too).
    Returns (x, reached, the report with ``stepped_back_steps``)."""
    rep = _reliability_report(problem, x, seed)
    steps = 0
    y = np.array(x, dtype=float)
    cont = [j for j, k in enumerate(problem.free) if not VARIABLES[k].integer]
    dirs = {j: _direction(problem, y, j) for j in cont}
    while rep["independent_estimate"] < problem.reliability and steps < VERIFY_STEPS:
        steps += 1
        for j in cont:
            y[j] = float(np.clip(y[j] * (1.0 - 1e-3 * dirs[j]), problem.lower[j], problem.upper[j]))
        rep = _reliability_report(problem, y, seed)
    ok = rep["independent_estimate"] >= problem.reliability and _passes(problem, y)
    rep["stepped_back_steps"] = steps
    return (y if ok else np.array(x, dtype=float)), bool(ok), rep


def _display(problem, x) -> dict:
    v = problem.values(np.atleast_2d(x))
    base = _set_values(problem.params)
    out = {}
    for k, var in VARIABLES.items():
        val = float(v[k][0]) if k in v else base[k]
        out[k] = int(round(val)) if var.integer else val
    out["friction_area_mm2"] = out["n_cones"] * math.pi * out["cone_diameter_mm"] * out["cone_width_mm"]
    return out


def check_command(result: OptimizationResult, path="best.toml") -> str:
    """The ``synchrosim check`` command that judges the written design as the optimizer judged it."""
    p = result.problem
    cmd = f"synchrosim check --params {path} --force {result.design['fork_force_n']!r} --delta-rpm {p.delta_rpm:g}"
    cmd += f" --mu {p.mu_cone!r}"
    if p.material is not None:
        cmd += f" --material {p.material.name}"
    return cmd + " --strict"


def write_design(result: OptimizationResult, path, base=None) -> None:
    """The optimum as a parameter file: over ``base`` (a built-in set's name or a parameter file's path; by
    default the one the optimizer was given) or, when there is none (a ParameterSet built in Python), the
    whole set written out. The synchronizer's geometry is written in SI to the last digit (so the file's design
    is the optimizer's, bit for bit), with the display values as comments, the fork force and deficit as the
    scenario's. Raises :class:`InputError` for a design that fails a check (nothing is written)."""
    from pathlib import Path

    from ..io import atomic_write_text, check_output_path
    from ..model import RPM
    from ..params.sets import builtin_sets
    from ..params.toml_files import toml_string

    if not result.feasible:
        raise InputError(f"the design is not written: {result.message or 'it fails a check'}")
    path = check_output_path(path)
    p = result.problem
    if base is None:
        base = result.source
    if base is not None and str(base) not in builtin_sets():
        base = str(Path(str(base)).resolve()) if Path(str(base)).exists() else None
    out = result.params.replace(scenario={"speed_deficit": p.delta_rpm * RPM})
    d = result.design
    tol = ", ".join(f"{k} +-{w * 100:g} %" if rel else f"{k} +-{w:g}" for k, (w, rel) in p.tolerances.items())
    binding = "; ".join(f"{b['check']} {b['shift']}" for b in result.binding[:6]) or "none within 1 %"
    if p.reliability is None:
        judged = ("at the nominal values and at every corner of the tolerances (" + tol + ")") if tol else \
            "at the nominal values (no tolerances)"
    else:
        r = result.reliability or {}
        judged = (f"at the nominal values, and all together with probability {r.get('independent_estimate', 0):.4f} "
                  f"(asked: {p.reliability:g}) with the tolerances ({tol}) as normals of half-width "
                  f"{p.sigmas:g} sigma")
    lines = [
        "# synchrosim parameter set written by `synchrosim optimize`",
        f"# objective: {', '.join(p.objectives)}; fork force {d['fork_force_n']:g} N; deficit {p.delta_rpm:g} rpm; "
        f"mu_cone {p.mu_cone:g}; tolerances: {tol or 'none'}"
        + ("" if p.reliability is None else f"; reliability {p.reliability:g}"),
        f"# binding checks: {binding}",
        f"# judge it with: {check_command(result, Path(path).name)}",
    ]
    if p.material is not None:
        lines.append(f"# the ring's material: {p.material.name} (a parameter set does not carry it: give --material)")
    notes = f"Written by synchrosim optimize: every design check of every shift passes {judged}."
    if base is not None:
        lines += [f"base = {toml_string(str(base))}", "", "[source]",
                  f"title = {toml_string('Optimized synchronizer over ' + str(p.params.name))}",
                  f"notes = {toml_string(notes)}", ""]
        syn = out.synchronizer
        lines += [
            "[synchronizer]",
            f"n_cones = {int(syn.n_cones)}",
            f"cone_diameter = \"{syn.cone_diameter!r} m\"      # {d['cone_diameter_mm']:.4f} mm",
            f"cone_width = \"{syn.cone_width!r} m\"         # {d['cone_width_mm']:.4f} mm "
            f"(A = {d['friction_area_mm2']:.1f} mm^2)",
            f"cone_angle = \"{syn.cone_angle!r} rad\"       # {d['cone_angle_deg']:.4f} deg",
            f"flank_angle = \"{syn.flank_angle!r} rad\"      # {d['flank_angle_deg']:.4f} deg",
            f"mu_cone = {syn.mu_cone!r}",
            "",
            "[scenario]",
            f"fork_force = \"{out.scenario.fork_force!r} N\"",
            f"speed_deficit = \"{out.scenario.speed_deficit!r} rad/s\"     # {p.delta_rpm:g} rpm",
            "",
        ]
    else:
        lines += ["", "[source]", f"title = {toml_string('Optimized synchronizer over ' + str(p.params.name))}",
                  f"notes = {toml_string(notes)}", ""] + _whole_set(out)
    atomic_write_text(path, "\n".join(lines))


def _whole_set(ps) -> list:
    """Every section of a parameter set as TOML lines, each value in its SI unit to the last digit."""
    from ..params import schema
    from ..params.toml_files import toml_string

    lines = []
    for section, fields in schema.SECTIONS.items():
        obj = getattr(ps, section)
        lines.append(f"[{section}]")
        for key, f in fields.items():
            v = getattr(obj, key, None)
            if v is None:
                continue
            if f.kind == "ratios":
                text = "[" + ", ".join(repr(float(x)) for x in v) + "]"
            elif f.kind == "pairs":
                text = "[" + ", ".join(f"[{int(a)}, {int(b)}]" for a, b in v) + "]"
            elif f.kind == "choice":
                text = toml_string(str(v))
            elif f.kind == "int":
                text = str(int(v))
            else:
                # in the SI unit, to the last digit; a ratio written with a unit (kg/Mg) as kg/kg
                unit = f.si_unit or ("kg/kg" if f.display_unit else "")
                text = f"\"{float(v)!r} {unit}\"" if unit else repr(float(v))
            lines.append(f"{key} = {text}")
        lines.append("")
    return lines
