"""Shared by the tests of the constant-force lanes (tests/test_vector*.py): the lanes, the exact path
they are checked against, and the filter of rows that validation would refuse."""

from __future__ import annotations

import numpy as np

from synchrosim import api
from synchrosim.params import load_params

PARAMS = load_params()


def valid(cols, params=PARAMS):
    """Drop downshifts whose deficit reaches the target engine speed (invalid rows, tested elsewhere)."""
    r = np.asarray(params.gearbox.ratios)
    ok = ~((cols["shift_to"] < cols["shift_from"])
           & (cols["delta_rpm"] >= cols["engine_rpm"] * r[cols["shift_to"] - 1] / r[cols["shift_from"] - 1]))
    return {k: v[ok] for k, v in cols.items()}


def exact(cols, horizon_s=10.0, params=PARAMS):
    """The exact path (solvers/closed_form.py's kernel, the lanes' reference and fallback)."""
    return api.solve_arrays(dict(cols), horizon_s=horizon_s, params=params, _vector=False)


def lanes(cols, horizon_s=10.0, params=PARAMS):
    """The default path: solvers/vector.py's lanes."""
    return api.solve_arrays(dict(cols), horizon_s=horizon_s, params=params)
