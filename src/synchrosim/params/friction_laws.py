"""Friction laws of the cone as data: which law, and its coefficients (SI), as a parameter file's
``[friction]`` section, a command's ``--friction-law`` and ``--law-param`` options or the Python API give
them. Pure data (no compiled code): :mod:`synchrosim.models.friction` turns a :class:`FrictionSpec` into
the model's law.

The built-in laws are terms of one form, the law ``fitted`` (mu [-] of the sliding speed v [m/s] at the
mean cone radius, the cone's normal pressure p [Pa] and the ring's bulk temperature T [degC]):

    mu = mu_cone + (mu_static - mu_cone) exp(-(v / v_s)^2)          Stribeck-like rise toward v = 0
         + a ln(max(v, v_floor) / v_ref)                              logarithmic in the sliding speed
         + c_p (p - p_ref) + c_T (T - T_ref)                          linear in pressure and temperature

clipped at 0 (no law turns the friction torque around). Each named law sets the others' terms to zero:

- ``constant``: mu = mu_cone, the thesis's (Eq. 4, Table 3);
- ``stribeck``: the first line (mu_static at rest, mu_cone when sliding fast);
- ``log_speed``: mu_cone + a ln(v / v_ref), the form fitted to pin-on-disc and SAE No. 2 machine tests of
  ring linings (v below v_floor is taken as v_floor, so the law stays finite at rest);
- ``fitted``: every term: the form is linear in its coefficients, so it fits measured (v, p, T, mu) by
  least squares (:func:`synchrosim.models.friction.fit_friction_law`).

The law's value at rest, mu(0, p, T), is the static coefficient of the stick phase: after the speeds
meet, the cone holds them together if the torque that takes is at most |lever| mu(0, p, T) F.

A user's own law is ``"package.module:name"`` (importable), naming a
:class:`synchrosim.models.FrictionLaw` or a function of (v [m/s], p [Pa], T [degC]); its parameters,
if it declares any, are given by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ParameterError
from .schema import Field
from .units import factor, to_si

__all__ = ["FrictionSpec", "LAW_FIELDS", "LAW_DEFAULTS", "BUILTIN_LAWS", "friction_spec",
           "parse_friction_section", "GENERAL_ORDER"]

#: The coefficients of the general form: SI unit, the unit files and messages use, meaning, range
#: (in that unit), the default (SI; None: mu_static defaults to mu_cone).
LAW_FIELDS = {
    "mu_static": Field("", "", "coefficient at rest (Stribeck); default mu_cone", lo=0.0, hi=2.0),
    "stribeck_speed": Field("m/s", "m/s", "Stribeck speed v_s at which the rise has fallen to 1/e", lo=0.0,
                            hi=100.0, lo_open=True),
    "speed_log_slope": Field("", "", "a: change of mu per e-fold of sliding speed", lo=-1.0, hi=1.0),
    "reference_speed": Field("m/s", "m/s", "v_ref of the logarithmic term", lo=0.0, hi=100.0, lo_open=True),
    "speed_floor": Field("m/s", "m/s", "v_floor: below it the logarithmic term is held", lo=0.0, hi=100.0,
                         lo_open=True),
    "pressure_slope": Field("1/Pa", "1/MPa", "c_p: change of mu per MPa of cone pressure", lo=-1.0, hi=1.0),
    "reference_pressure": Field("Pa", "MPa", "p_ref of the pressure term", lo=0.0, hi=1000.0),
    "temperature_slope": Field("1/K", "1/K", "c_T: change of mu per kelvin of ring temperature", lo=-0.1,
                               hi=0.1),
    "reference_temperature": Field("degC", "degC", "T_ref of the temperature term", lo=-60.0, hi=600.0),
}

#: Defaults (SI, temperatures in degC). The slopes' are 0, so a reference only matters with its slope.
LAW_DEFAULTS = {"mu_static": None, "stribeck_speed": 0.1, "speed_log_slope": 0.0, "reference_speed": 1.0,
                "speed_floor": 0.01, "pressure_slope": 0.0, "reference_pressure": 0.0,
                "temperature_slope": 0.0, "reference_temperature": 80.0}

#: The column order of the general law's parameters after mu_cone (models.friction.mu_general's q[1:]).
GENERAL_ORDER = tuple(LAW_FIELDS)

#: The built-in laws and the coefficients each may be given.
BUILTIN_LAWS = {
    "constant": (),
    "stribeck": ("mu_static", "stribeck_speed"),
    "log_speed": ("speed_log_slope", "reference_speed", "speed_floor"),
    "fitted": GENERAL_ORDER,
}

@dataclass(frozen=True)
class FrictionSpec:
    """A friction law and its coefficients: ``law`` a built-in name (:data:`BUILTIN_LAWS`) or
    ``"module:name"``; ``values`` SI (temperatures in degC) by parameter name, the built-in laws' completed
    with their defaults; ``mu_cone`` comes from the scenario, not from here."""

    law: str = "constant"
    values: dict = field(default_factory=dict)

    @property
    def builtin(self) -> bool:
        return self.law in BUILTIN_LAWS

    @property
    def is_constant(self) -> bool:
        """True for a law whose mu is the scenario's mu_cone whatever v, p and T (the closed form holds)."""
        if not self.builtin:
            return False
        v = self.values
        return (v["speed_log_slope"] == 0.0 and v["pressure_slope"] == 0.0 and v["temperature_slope"] == 0.0
                and v["mu_static"] is None)

    def general_values(self, mu_cone):
        """The general form's coefficients (SI) in :data:`GENERAL_ORDER`, mu_static from ``mu_cone`` if
        not given."""
        out = dict(self.values)
        if out["mu_static"] is None:
            out["mu_static"] = mu_cone
        return {k: out[k] for k in GENERAL_ORDER}

    def to_dict(self) -> dict:
        """The law and the coefficients it uses, in the file's units (the keys name them; temperatures
        in degC)."""
        d = {"law": self.law}
        for k, v in self.values.items():
            if v is None or (self.builtin and k not in BUILTIN_LAWS[self.law]):
                continue
            f = LAW_FIELDS.get(k) if self.builtin else None
            if f is None:
                d[k] = v
            elif f.si_unit == "degC":
                d[k + "_c"] = v
            else:
                unit = f.display_unit
                d[k + ("_" + unit.replace("1/", "per_").replace("/", "_").lower() if unit else "")] = \
                    v / factor(unit, f.si_unit)
        return d


def _is_bare_number(raw) -> bool:
    """A number, or a text that is only a number (no unit)."""
    if not isinstance(raw, str):
        return True
    try:
        float(raw)
    except ValueError:
        return False
    return True


def _value(key, raw, require_units):
    f = LAW_FIELDS[key]
    where = f"friction.{key}"
    if f.si_unit == "degC":
        if isinstance(raw, str):
            text = raw.strip()
            if not text.endswith("degC"):
                raise ParameterError(f"{where} = {raw!r}: give a temperature in degC, e.g. \"80 degC\"")
            try:
                v = float(text[:-4])
            except ValueError:
                raise ParameterError(f"{where} = {raw!r} is not a number of degC") from None
        elif require_units:
            raise ParameterError(f"{where} = {raw!r}: give a temperature in degC, e.g. \"80 degC\"")
        else:
            v = to_si(raw, "", where)
        shown = v
    else:
        if require_units and f.si_unit and _is_bare_number(raw):
            raise ParameterError(f"{where} = {raw!r} needs its unit, e.g. \"{raw} {f.display_unit}\" ({f.doc})")
        v = to_si(raw, f.si_unit, where)
        shown = v / factor(f.display_unit, f.si_unit)
    if not math.isfinite(v):
        raise ParameterError(f"{where} = {raw!r} is not a finite number")
    lo_ok = f.lo is None or (shown > f.lo if f.lo_open else shown >= f.lo)
    hi_ok = f.hi is None or (shown < f.hi if f.hi_open else shown <= f.hi)
    if not (lo_ok and hi_ok):
        lo = "(" if f.lo_open else "["
        hi = ")" if f.hi_open else "]"
        unit = f" {f.display_unit}" if f.display_unit else ""
        raise ParameterError(f"{where} = {shown:g}{unit} is outside the allowed range {lo}{f.lo:g}, {f.hi:g}{hi}"
                             f"{unit} ({f.doc})")
    return v


def friction_spec(law=None, *, require_units=False, **values) -> FrictionSpec:
    """A validated :class:`FrictionSpec`: ``law`` a built-in name or ``"module:name"`` (default
    ``constant``); ``values`` numbers (SI, temperatures in degC) or ``"number unit"`` texts (e.g.
    ``stribeck_speed="0.5 m/s"``, ``pressure_slope="-0.002 1/MPa"``). ``require_units``: a dimensional
    coefficient must be such a text (as in files and on the command line).

    >>> friction_spec("stribeck", mu_static=0.13, stribeck_speed="0.5 m/s").values["stribeck_speed"]
    0.5
    """
    law = "constant" if law is None else law
    if isinstance(law, FrictionSpec):
        if values:
            law = friction_spec(law.law, require_units=require_units, **{**law.values, **values})
        return law
    if not isinstance(law, str) or not law.strip():
        raise ParameterError(f"friction.law = {law!r}: give a built-in law ({', '.join(BUILTIN_LAWS)}) or "
                             f"\"package.module:name\" of your own")
    law = law.strip()
    if law in BUILTIN_LAWS:
        allowed = BUILTIN_LAWS[law]
        unknown = [k for k, v in values.items() if k not in allowed and v is not None]
        if unknown:
            from ..errors import nearest_key

            hint = (f"law {law!r} takes {', '.join(allowed)}" if allowed else f"law {law!r} takes no coefficients")
            if unknown[0] in LAW_FIELDS:
                hint += "; the law 'fitted' takes every coefficient"
            else:
                hint = f"no such coefficient ({nearest_key(unknown[0], LAW_FIELDS)}); " + hint
            raise ParameterError(f"friction.{unknown[0]}: {hint}")
        out = dict(LAW_DEFAULTS)
        for k, raw in values.items():
            if raw is not None:
                out[k] = _value(k, raw, require_units)
        return FrictionSpec(law, out)
    if ":" not in law or law.startswith(":") or law.endswith(":"):
        from ..errors import nearest_key

        raise ParameterError(f"friction.law = {law!r} is neither a built-in law ({nearest_key(law, BUILTIN_LAWS)}) "
                             f"nor \"package.module:name\" of your own")
    # a user's law declares its parameters' units: a "number unit" text is kept and converted when the law
    # is loaded (synchrosim.models.friction.law_for); a number is in the law's own unit
    out = {}
    for k, raw in values.items():
        if raw is None:
            continue
        if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
            raise ParameterError(f"friction.{k} = {raw!r} is not a number or a 'number unit' text")
        out[k] = raw if isinstance(raw, str) else float(raw)
    return FrictionSpec(law, out)


def parse_friction_section(raw) -> FrictionSpec:
    """The ``[friction]`` section of a parameter file (``law = "..."`` and the coefficients) as a spec."""
    if raw is None:
        return None
    if not isinstance(raw, dict):
        raise ParameterError("[friction] must be a table of key = value pairs, e.g. law = \"stribeck\"")
    values = dict(raw)
    law = values.pop("law", None)
    if law is None:
        raise ParameterError("[friction] needs law = \"...\": one of " + ", ".join(BUILTIN_LAWS)
                             + ", or \"package.module:name\"")
    return friction_spec(law, require_units=True, **values)
