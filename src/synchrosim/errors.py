"""Exceptions raised by synchrosim.

Every error a user can cause by giving bad input is a :class:`SynchrosimError`.
The command-line interface turns these into a one-line message and exit code 2;
anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import difflib
import math

__all__ = ["SynchrosimError", "ParameterError", "InputError", "nearest_key", "show_value", "check_scalar",
           "describe_range"]


class SynchrosimError(Exception):
    """Base class of errors caused by the user's input."""


class ParameterError(SynchrosimError, ValueError):
    """A parameter file or parameter value is invalid."""


class InputError(SynchrosimError, ValueError):
    """A scenario, case table or command-line value is invalid."""


def nearest_key(key: str, valid) -> str:
    """Return a hint naming the valid key closest to ``key`` (or all of them)."""
    valid = sorted(valid)
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
    if close:
        return f"did you mean '{close[0]}'?"
    return "valid keys: " + ", ".join(valid)


def describe_range(lo=None, hi=None, lo_open=False, hi_open=False, unit="") -> str:
    """Human-readable interval such as ``(0, 90) deg`` or ``>= 0 N``."""
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None and math.isfinite(hi):
        return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}{u}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {hi:g}{u}"
    return "any finite value"


def show_value(value) -> str:
    """A value as the user would write it: numbers as numbers (no ``np.float64(...)``), text quoted."""
    item = getattr(value, "item", None)
    if callable(item) and getattr(value, "ndim", None) == 0:
        try:
            value = item()
        except (TypeError, ValueError):
            pass
    return repr(value)


def check_scalar(name: str, value, *, lo=None, hi=None, lo_open=False, hi_open=False,
                 unit="", integer=False, exc=InputError) -> float:
    """Validate one number, raising ``exc`` naming the parameter, value and range."""
    rng = describe_range(lo, hi, lo_open, hi_open, unit)
    shown = show_value(value)
    if isinstance(value, (bool, complex, str, bytes)) or type(value).__name__ in (
            "bool", "bool_", "complex64", "complex128", "clongdouble", "timedelta64", "datetime64"):
        raise exc(f"{name} = {shown} is not a number; allowed range {rng}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise exc(f"{name} = {shown} is not a number; allowed range {rng}") from None
    bad = not math.isfinite(v)
    if not bad and lo is not None:
        bad = v <= lo if lo_open else v < lo
    if not bad and hi is not None:
        bad = v >= hi if hi_open else v > hi
    if not bad and integer and v != int(v):
        raise exc(f"{name} = {shown} is not a whole number; allowed range {rng}")
    if bad:
        raise exc(f"{name} = {shown}{(' ' + unit) if unit else ''} is outside the allowed range {rng}")
    return v
