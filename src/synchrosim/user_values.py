"""A user's values as the command line, the API and the explorer receive them: what counts as a real number,
and how a refused value is shown (no numpy reprs such as ``np.float64(nan)``)."""

from __future__ import annotations

import datetime
import numbers

import numpy as np

from .errors import InputError

__all__ = ["real_input", "not_real", "shown"]


def shown(value) -> str:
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


def not_real(value):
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


def real_input(name, value, unit="") -> float:
    """``value`` as a float if it is a real number; an InputError naming ``name`` otherwise.

    Booleans, complex numbers, time spans, dates and text are refused, although
    ``float()`` or numpy would turn some of them into numbers silently.
    """
    kind = not_real(value)
    if kind is not None:
        u = f" of {unit}" if unit else ""
        raise InputError(f"{name} = {shown(value)} is {kind}; expected a real number{u}")
    return float(value)
