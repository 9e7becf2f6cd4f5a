"""Reading values with units ("84.1 mm", "6.55 deg") into SI numbers."""

from __future__ import annotations

import functools
import math
import re

from ..errors import ParameterError

__all__ = ["to_si", "from_si", "factor"]

#: A number followed by a unit with no space between ("84.1mm").
_NUMBER_UNIT = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)([A-Za-z].*)$")


@functools.lru_cache(maxsize=1)
def _registry():
    import pint  # lazy: ~0.3 s

    ureg = pint.UnitRegistry()
    return ureg


@functools.lru_cache(maxsize=4096)
def factor(unit: str, si_unit: str) -> float:
    """Multiplier taking a value in ``unit`` to ``si_unit`` (pint's conversion, cached).

    >>> factor("mm", "m")
    0.001
    """
    known = KNOWN_FACTORS.get((unit, si_unit))
    if known is not None:
        return known
    ureg = _registry()
    return float(ureg.Quantity(1.0, unit or "dimensionless").to(si_unit or "dimensionless").magnitude)


#: Conversions of the units the parameter files and the schema's display units use, (unit, SI unit) ->
#: multiplier, each equal to pint's own (tests/test_params.py checks every one against pint): loading a
#: parameter set needs no unit registry (pint's takes about 0.3 s to build). Any other unit goes to pint.
KNOWN_FACTORS = {
    ("", ""): 1.0,
    ("MPa", "Pa"): 1000000.0,
    ("MPa/N", "Pa/N"): 1000000.0,
    ("N", "N"): 1.0,
    ("N*m", "N*m"): 1.0,
    ("N*m*s", "N*m*s"): 1.0,
    ("N*m*s^2", "N*m*s^2"): 1.0,
    ("W/mm^2", "W/mm^2"): 1.0,
    ("deg", "rad"): 0.017453292519943295,
    ("kg", "kg"): 1.0,
    ("kg*m^2", "kg*m^2"): 1.0,
    ("kg*m^2/s", "N*m*s"): 1.0,
    ("kg/Mg", ""): 0.001,
    ("kg/Mg*s/m", "s/m"): 0.001,
    ("kg/m^3", "kg/m^3"): 1.0,
    ("m", "m"): 1.0,
    ("m/s^2", "m/s^2"): 1.0,
    ("m^2", "m^2"): 1.0,
    ("mm", "m"): 0.001,
    ("mm^2", "m^2"): 1e-06,
    ("rpm", "rad/s"): 0.10471975511965977,
    ("J/(kg*K)", "J/(kg*K)"): 1.0,
    ("W/(m*K)", "W/(m*K)"): 1.0,
    ("W/K", "W/K"): 1.0,
    ("m/s", "m/s"): 1.0,
    ("1/MPa", "1/Pa"): 1e-06,
    ("1/K", "1/K"): 1.0,
    ("ms", "s"): 0.001,
    ("s", "s"): 1.0,
    ("Hz", "Hz"): 1.0,
    ("N*m/s", "N*m/s"): 1.0,
}


def to_si(value, si_unit: str, name: str) -> float:
    """Convert a number or a "number unit" string to a float in ``si_unit``.

    A bare number is taken to be in ``si_unit`` already.
    """
    if isinstance(value, bool):
        raise ParameterError(f"{name} = {value!r} is not a number")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        example = f"'1.5 {si_unit}'" if si_unit else "1.5"
        raise ParameterError(f"{name} = {value!r} is a {_kind(value)}, not a number or a 'number unit' "
                             f"text such as {example}")
    text = value.strip()
    parts = text.split(None, 1)
    glued = _NUMBER_UNIT.match(text)
    if glued and len(parts) == 1 and glued.group(2):      # "84.1mm": number and unit without a space
        parts = [glued.group(1), glued.group(2)]
    try:
        number = float(parts[0])
    except (ValueError, IndexError):
        example = f"1.5 {si_unit}" if si_unit else "1.5"
        raise ParameterError(f"{name} = {value!r}: expected a number, optionally followed by a unit "
                             f"(e.g. '{example}')") from None
    if len(parts) == 1:
        return number
    unit = parts[1].strip()
    if (unit, si_unit) in KNOWN_FACTORS:
        return number * KNOWN_FACTORS[unit, si_unit]
    import pint

    try:
        scale = factor(unit, si_unit)
    except pint.errors.DimensionalityError:
        raise ParameterError(f"{name} = {value!r}: unit '{unit}' cannot be converted to "
                             f"'{si_unit or 'dimensionless'}'") from None
    except Exception:
        raise ParameterError(f"{name} = {value!r}: unknown unit '{unit}'") from None
    return number * scale


def _kind(value) -> str:
    """What a TOML value is, in the file's terms."""
    if isinstance(value, list):
        return "list"
    if isinstance(value, dict):
        return "table"
    return "date or time" if hasattr(value, "isoformat") else "value of another kind"


def from_si(value: float, si_unit: str, display_unit: str) -> float:
    """Express an SI value in ``display_unit``."""
    if si_unit == display_unit or not display_unit:
        return value
    if display_unit == "deg" and si_unit == "rad":
        return math.degrees(value)
    return value / factor(display_unit, si_unit)
