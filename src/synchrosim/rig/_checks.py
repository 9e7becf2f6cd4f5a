"""Scalar checks of the rig package: :func:`synchrosim.errors.check_scalar` on plain Python numbers.

A numpy scalar is shown by its value (``nan``, ``0.5``), never as ``np.float64(nan)``.
"""

from __future__ import annotations

import numpy as np

from ..errors import check_scalar as _check_scalar

__all__ = ["check_scalar", "plain"]


def plain(value):
    """A numpy scalar or 0-d array as the Python number it holds; anything else unchanged."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value.item()
    return value


def check_scalar(name, value, **kwargs) -> float:
    """:func:`synchrosim.errors.check_scalar` with numpy scalars shown as plain numbers."""
    return _check_scalar(name, plain(value), **kwargs)
