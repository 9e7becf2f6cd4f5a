"""Friction laws of the cone: mu(sliding_speed [m/s], pressure [Pa], temperature [degC], q) -> mu [-].

A law is a numba @njit function of the sliding speed at the mean cone radius, the cone's mean normal
pressure p = F / (sin alpha_c pi D_m b), the ring's bulk temperature and its own parameters ``q`` (a
slice of the scenario's parameter array, declared as :class:`~synchrosim.models.base.Parameter`
objects). The thesis uses a constant coefficient (Eq. 4, Table 3), the default.

The built-in laws are terms of one form, :func:`mu_general` (see
:mod:`synchrosim.params.friction_laws`): one compiled model serves them all, and its kernel is kept
on disk. :func:`law_for` turns a :class:`~synchrosim.params.friction_laws.FrictionSpec` (a built-in
name, or a user's ``"module:name"``) into the law and its parameter columns.

Adding a law::

    from numba import njit
    from synchrosim.models import FrictionLaw, Parameter, TwoInertiaConePhase

    @njit(cache=True)
    def _linear(v, pressure, temperature, q):     # mu = mu_0 + c v
        return q[0] + q[1] * v

    linear = FrictionLaw("linear_in_speed", _linear,
                         (Parameter("mu_cone", "-"), Parameter("mu_slope", "s/m")))
    model = TwoInertiaConePhase(friction=linear)

or, without parameters, any function of (v, p, T): ``user_law(lambda v, p, T: 0.1 + 0.01 * v)``.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
from numba import njit

from ..errors import InputError
from ..params.friction_laws import GENERAL_ORDER, LAW_FIELDS, FrictionSpec, friction_spec
from .base import FrictionLaw, Parameter, is_njit

__all__ = ["constant_friction", "scaled_constant_friction", "general_friction", "mu_general", "mu_terms", "law_for",
           "user_law", "fit_friction_law"]


@njit(cache=True)
def _mu_constant(sliding_speed, pressure, temperature, q):
    return q[0]


@njit(cache=True)
def _mu_scaled(sliding_speed, pressure, temperature, q):
    return q[0] * q[1]


@njit(cache=True, error_model="numpy")
def mu_terms(mu_cone, mu_static, v_s, a, v_ref, v_floor, c_p, p_ref, c_t, t_ref, v, pressure, temperature):
    """The built-in laws' form (synchrosim.params.friction_laws) at sliding speed v [m/s], pressure [Pa]
    and temperature [degC]: mu_cone + (mu_static - mu_cone) exp(-(v / v_s)^2) + a ln(max(v, v_floor) /
    v_ref) + c_p (p - p_ref) + c_T (T - T_ref). A term whose slope is 0 is skipped (an unknown pressure,
    NaN, then does not matter). Clipped at 0. [-]"""
    mu = mu_cone
    if mu_static != mu_cone:
        x = v / v_s
        mu += (mu_static - mu_cone) * math.exp(-x * x)
    if a != 0.0:
        mu += a * math.log(max(v, v_floor) / v_ref)
    if c_p != 0.0:
        mu += c_p * (pressure - p_ref)
    if c_t != 0.0:
        mu += c_t * (temperature - t_ref)
    return max(mu, 0.0)


@njit(cache=True, error_model="numpy")
def mu_general(v, pressure, temperature, q):
    """:func:`mu_terms` with its coefficients from q = (mu_cone, mu_static, v_s [m/s], a, v_ref [m/s],
    v_floor [m/s], c_p [1/Pa], p_ref [Pa], c_T [1/K], T_ref [degC]). [-]"""
    return mu_terms(q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], q[9], v, pressure, temperature)


def _unit(key):
    f = LAW_FIELDS[key]
    return f.si_unit or "-"


#: The thesis's constant cone friction coefficient mu_cone [-] (Eq. 4, Table 3).
constant_friction = FrictionLaw("constant", _mu_constant, (Parameter("mu_cone", "-", "cone friction coefficient"),),
                                constant=True)

#: mu = k mu_cone: a constant coefficient scaled by a factor k [-] (a law with an exact reference:
#: at constant force it is the closed form with k times the synchronization torque).
scaled_constant_friction = FrictionLaw(
    "scaled_constant", _mu_scaled,
    (Parameter("mu_cone", "-", "cone friction coefficient"), Parameter("mu_factor", "-", "factor on mu_cone")),
    constant=True)

#: Every built-in law (constant, stribeck, log_speed, fitted) as one: :func:`mu_general`.
general_friction = FrictionLaw(
    "general", mu_general,
    (Parameter("mu_cone", "-", "cone friction coefficient (sliding fast, at the references)"),)
    + tuple(Parameter(k, _unit(k), LAW_FIELDS[k].doc) for k in GENERAL_ORDER))


def user_law(fn, name=None) -> FrictionLaw:
    """A law from a function of (sliding speed [m/s], pressure [Pa], temperature [degC]) -> mu [-], plain
    Python that numba can compile (or already @njit). It has no parameters of its own; mu_cone is not
    used."""
    if not callable(fn):
        raise InputError(f"friction_law = {fn!r} is not a function of (v [m/s], p [Pa], T [degC])")
    label = name or getattr(getattr(fn, "py_func", fn), "__name__", "user")
    try:
        jit = fn if is_njit(fn) else njit(fn)
        value = float(jit(1.0, 5e6, 80.0))       # compiles it: a function numba cannot compile fails here
    except Exception as exc:                       # numba's typing errors, a wrong number of arguments
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"friction law {label!r} must be a function of (v [m/s], p [Pa], T [degC]) returning "
                         f"mu, in Python that numba can compile; it failed: {first}") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise InputError(f"friction law {label!r} gives mu = {value:g} at v = 1 m/s, p = 5 MPa, T = 80 degC; "
                         f"mu must be a finite number >= 0")
    label = label if label.isidentifier() else "user"

    @njit
    def law(v, pressure, temperature, q):
        return jit(v, pressure, temperature)

    return FrictionLaw(label, law, ())


def _import(path: str):
    mod, _, attr = path.partition(":")
    try:
        obj = importlib.import_module(mod)
    except ImportError as exc:
        raise InputError(f"friction.law = {path!r}: module {mod!r} cannot be imported ({exc})") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise InputError(f"friction.law = {path!r}: module {mod!r} has no {attr!r}")
        obj = getattr(obj, part)
    return obj


_USER = {}


def law_for(spec, mu_cone=None):
    """(FrictionLaw, {parameter: SI column}) of a spec (:class:`FrictionSpec`, a built-in law's name,
    ``"module:name"``, a :class:`FrictionLaw` or a function of (v, p, T)); the built-in laws' columns after
    ``mu_cone`` (which the model takes from the scenario)."""
    if isinstance(spec, FrictionLaw):
        return spec, {}
    if callable(spec) and not isinstance(spec, (str, FrictionSpec)):
        return user_law(spec), {}
    spec = friction_spec(spec)
    if spec.builtin:
        return general_friction, spec.general_values(mu_cone)    # mu_static None: the model takes mu_cone
    key = spec.law
    law = _USER.get(key)
    if law is None:
        obj = _import(key)
        law = obj if isinstance(obj, FrictionLaw) else user_law(obj, key.rpartition(":")[2].split(".")[-1])
        _USER[key] = law
    units = {q.name: q.unit for q in law.parameters if q.name != "mu_cone"}
    if "mu_cone" in spec.values:
        raise InputError(f"friction.mu_cone: the law {key!r} takes mu_cone from the scenario (mu_cone, on the "
                         f"command line --mu), not among its parameters")
    unknown = sorted(set(spec.values) - set(units))
    if unknown:
        raise InputError(f"friction.{unknown[0]}: law {key!r} has no such parameter; its parameters: "
                         f"{', '.join(sorted(units)) or 'none'}")
    from ..params.units import to_si

    # a number is in the law's own unit; a "number unit" text is converted to it
    values = {k: (to_si(v, "" if units[k] in ("-", "") else units[k], f"friction.{k}") if isinstance(v, str)
                  else float(v)) for k, v in spec.values.items()}
    return law, values


def fit_friction_law(v, pressure, temperature, mu, *, reference_speed=1.0, speed_floor=0.01,
                     reference_pressure=0.0, reference_temperature=80.0) -> tuple:
    """The ``fitted`` law (without its Stribeck term) by linear least squares to measured points:
    mu = mu_cone + a ln(max(v, v_floor) / v_ref) + c_p (p - p_ref) + c_T (T - T_ref).

    v [m/s], pressure [Pa], temperature [degC], mu [-]: arrays of one length, at least 4 points that vary
    in each of v, p and T. Returns (spec, mu_cone): the law ``fitted`` with the coefficients (SI), and the
    coefficient at the references, which the scenario's ``mu_cone`` then takes.
    """
    arrays = [np.asarray(x, dtype=float).ravel() for x in (v, pressure, temperature, mu)]
    n = arrays[0].size
    if any(a.size != n for a in arrays) or n < 4:
        raise InputError(f"fit_friction_law: v, pressure, temperature and mu must be arrays of one length >= 4, "
                         f"got lengths {[a.size for a in arrays]}")
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise InputError("fit_friction_law: every point must be a finite number")
    vv, pp, tt, mm = arrays
    A = np.column_stack([np.ones(n), np.log(np.maximum(vv, speed_floor) / reference_speed),
                         pp - reference_pressure, tt - reference_temperature])
    scale = np.max(np.abs(A), axis=0)            # columns of one size (pressures are ~1e7 Pa)
    if np.any(scale == 0) or np.linalg.matrix_rank(A / np.where(scale == 0, 1.0, scale)) < 4:
        raise InputError("fit_friction_law: the points do not vary in each of v, p and T (the fit is singular)")
    coef, *_ = np.linalg.lstsq(A / scale, mm, rcond=None)
    coef = coef / scale
    spec = friction_spec("fitted", speed_log_slope=float(coef[1]), reference_speed=reference_speed,
                         speed_floor=speed_floor, pressure_slope=float(coef[2]),
                         reference_pressure=reference_pressure, temperature_slope=float(coef[3]),
                         reference_temperature=reference_temperature)
    return spec, float(coef[0])

