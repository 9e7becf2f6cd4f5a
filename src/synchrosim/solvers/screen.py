"""A compiled first look at large scenario batches: which rows may fail validation.

:func:`synchrosim.scenario.validate` checks each input's range, whole
numbers, two different gears and a downshift's deficit with numpy, a dozen
passes over every column. For a large batch :func:`suspects` first marks, in
one parallel pass, every row that fails any of the same checks; validate then
runs its own checks (and writes its messages) on those rows only. The checks
here are the same predicates, so a row passed here passes there.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["suspects"]


@njit(cache=True, inline="always")
def _outside(x, lo, hi, lo_open, hi_open, integer):
    if not math.isfinite(x):
        return True
    if (x <= lo) if lo_open else (x < lo):
        return True
    if (x >= hi) if hi_open else (x > hi):
        return True
    return integer and x != math.floor(x)


@njit(cache=True, parallel=True)
def _suspects(c0, c1, c2, c3, c4, c5, c6, c7, c8, lo, hi, lo_open, hi_open, integer, ratios, out):
    n_gears = ratios.shape[0]
    for i in prange(c0.shape[0]):
        sf, st, rpm, delta = c0[i], c1[i], c2[i], c3[i]
        bad = (_outside(sf, lo[0], hi[0], lo_open[0], hi_open[0], integer[0])
               or _outside(st, lo[1], hi[1], lo_open[1], hi_open[1], integer[1])
               or _outside(rpm, lo[2], hi[2], lo_open[2], hi_open[2], integer[2])
               or _outside(delta, lo[3], hi[3], lo_open[3], hi_open[3], integer[3])
               or _outside(c4[i], lo[4], hi[4], lo_open[4], hi_open[4], integer[4])
               or _outside(c5[i], lo[5], hi[5], lo_open[5], hi_open[5], integer[5])
               or _outside(c6[i], lo[6], hi[6], lo_open[6], hi_open[6], integer[6])
               or _outside(c7[i], lo[7], hi[7], lo_open[7], hi_open[7], integer[7])
               or _outside(c8[i], lo[8], hi[8], lo_open[8], hi_open[8], integer[8])
               or sf == st)
        if not bad:
            f = int(sf) - 1
            t = int(st) - 1
            if f < 0 or t < 0 or f >= n_gears or t >= n_gears:
                bad = True
            elif t < f and delta >= rpm * ratios[t] / ratios[f]:
                bad = True
        out[i] = bad


def suspects(columns, inputs, n_gears, ratios):
    """Rows of ``columns`` (nine float arrays of one length, in the order of ``inputs``) that fail a check.

    ``inputs`` are the :class:`~synchrosim.scenario.Input` declarations (their
    ranges, open ends and whole-number flags), ``n_gears`` fills the gears'
    upper bound and ``ratios`` are the gearbox's ratios. Returns a boolean mask, or None when the
    inputs are not the nine this kernel knows (gears, engine speed and deficit first).
    """
    names = tuple(i.name for i in inputs)
    if len(columns) != 9 or names[:4] != ("shift_from", "shift_to", "engine_rpm", "delta_rpm"):
        return None
    cols = [np.ascontiguousarray(c, dtype=np.float64) for c in columns]
    lo = np.array([float(i.lo) for i in inputs])
    hi = np.array([math.inf if i.upper(n_gears) is None else float(i.upper(n_gears)) for i in inputs])
    lo_open = np.array([bool(i.lo_open) for i in inputs])
    hi_open = np.array([bool(i.hi_open) for i in inputs])
    integer = np.array([bool(i.integer) for i in inputs])
    out = np.empty(cols[0].shape[0], dtype=np.bool_)
    _suspects(*cols, lo, hi, lo_open, hi_open, integer, np.ascontiguousarray(ratios, dtype=np.float64), out)
    return out
