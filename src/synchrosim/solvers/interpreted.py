"""The closed-form solver run by the Python interpreter, for a handful of rows, without numba.

A single shift costs tens of microseconds of interpreted arithmetic, while
loading numba and its cached kernels costs about 0.4 s. This module executes
the source of :mod:`synchrosim.solvers.closed_form` itself (the one
definition of the algorithm) with ``njit`` replaced by the identity and
``prange`` by ``range``, so that ``synchrosim shift``, the first
:func:`synchrosim.simulate_shift` and the design checks of one shift answer at
once. The compiled module is untouched and serves every batch of more than
:data:`MAX_ROWS` rows.

Both run the same IEEE double operations and the same libm functions, so
they agree to the last bit on the scenarios tested (tests/test_cli.py); the
compiled kernel stays the reference.
"""

from __future__ import annotations

import builtins
import contextlib
import functools
import importlib.util
import math
import threading
import types

import numpy as np

__all__ = ["MAX_ROWS", "MAX_CALLS", "BUDGET_S", "MAX_BATCH_ROWS", "use_interpreted", "preferred", "batch_budget", "charge", "load", "closed_form",
           "vector", "solve_constant_force", "speed_traces"]

#: Batches of at most this many rows are solved here; larger ones by the compiled kernels.
MAX_ROWS = 16
#: Interpreted calls after which a process switches to the compiled kernels for good: a process
#: that keeps solving single shifts pays numba's load (about 0.4 s) once, then ~0.1 ms a shift.
MAX_CALLS = 40

#: Seconds of interpreted batch solving (:mod:`synchrosim.solvers.vector`'s lanes) a process may spend
#: before it loads numba: about what loading numba and the cached kernels costs (measured 0.25-0.4 s).
#: Renting before buying: a process never pays more than about twice the better of the two choices.
BUDGET_S = 0.3
#: Estimated cost of an interpreted batch: a fixed part and a part per row [s] (the lanes on arrays,
#: :mod:`.array_lanes`: measured 3-4 ms + 3-4 us a row on the 2-core machine).
BATCH_COST_S = (5e-3, 5e-6)
#: Rows of the largest batch run interpreted: eight chunks of the lanes. A lane that takes many scalar Halley
#: steps makes its whole chunk take them on arrays (libm per element), up to some 70 ms a chunk; the cap
#: keeps such a batch near the budget.
MAX_BATCH_ROWS = 32768

_calls = 0
_spent = 0.0


_preferred = threading.local()


@contextlib.contextmanager
def preferred():
    """Within this block, this thread's closed-form solves run interpreted whatever their size (the
    few rows the vector lanes leave to the exact kernel: no compile of the scalar kernel for them)."""
    before = getattr(_preferred, "on", False)
    _preferred.on = True
    try:
        yield
    finally:
        _preferred.on = before


def use_interpreted(rows: int = 1) -> bool:
    """True if ``rows`` rows are best solved here: a few rows, numba not loaded yet, and this process
    has not yet made :data:`MAX_CALLS` interpreted calls (or inside :func:`preferred`)."""
    import sys

    global _calls
    if getattr(_preferred, "on", False):
        return True
    if rows > MAX_ROWS or "numba" in sys.modules or _calls >= MAX_CALLS:
        return False
    _calls += 1
    return True


def batch_budget(rows: int) -> bool:
    """True if a batch of ``rows`` rows is best solved by the interpreted lanes: numba is not loaded
    yet, the batch has at most :data:`MAX_BATCH_ROWS` rows and its estimated cost fits in what is left of
    :data:`BUDGET_S`."""
    import sys

    return ("numba" not in sys.modules and rows <= MAX_BATCH_ROWS
            and _spent + BATCH_COST_S[0] + rows * BATCH_COST_S[1] <= BUDGET_S)


def charge(seconds: float) -> None:
    """Count ``seconds`` of interpreted batch solving against :data:`BUDGET_S`."""
    global _spent
    _spent += seconds


def _njit(*args, **options):
    """``numba.njit`` as the identity: ``@njit`` and ``@njit(cache=True, ...)`` leave the function as it is."""
    if len(args) == 1 and callable(args[0]) and not options:
        return args[0]
    return lambda f: f


_NUMBA_STUB = types.SimpleNamespace(njit=_njit, prange=range, carray=None)


#: What the interpreted lanes of :mod:`synchrosim.solvers.vector` see as ``math``: functions that
#: return NaN or inf where numba's compiled arithmetic does (``math.sqrt(-1)`` would raise); the
#: transcendental functions stay the C library's, as in the compiled code.
_LANE_MATH = types.SimpleNamespace(**{k: getattr(math, k) for k in dir(math) if not k.startswith("_")})
_LANE_MATH.sqrt = np.sqrt
_LANE_MATH.floor = np.floor
_LANE_MATH.copysign = np.copysign


@functools.lru_cache(maxsize=None)
def load(name: str) -> types.ModuleType:
    """A module object holding the solver module ``name`` as plain Python functions."""
    spec = importlib.util.find_spec(name)
    real_import = builtins.__import__
    lanes = name.endswith(".vector")
    extra = {}
    lane_math = _LANE_MATH
    if lanes:
        # the lanes' passes on arrays of every lane at once (:mod:`.array_lanes`)
        from . import array_lanes

        code = array_lanes.code_for(spec.loader.get_source(name), spec.origin)
        extra = array_lanes.HELPERS
        lane_math = types.SimpleNamespace(**{**vars(_LANE_MATH), **array_lanes.LIBM})
    else:
        code = spec.loader.get_code(name)      # the module's own bytecode (its .pyc when there is one)

    def _import(what, globals=None, locals=None, fromlist=(), level=0):
        if what == "numba" and level == 0:
            return _NUMBA_STUB
        if what == "math" and level == 0 and lanes:
            return lane_math
        return real_import(what, globals, locals, fromlist, level)

    module = types.ModuleType(name + " (interpreted)")
    module.__dict__.update({"__package__": "synchrosim.solvers", "__file__": spec.origin,
                            "__builtins__": {**vars(builtins), "__import__": _import}})
    module.__dict__.update(extra)
    exec(code, module.__dict__)
    return module


def closed_form() -> types.ModuleType:
    """:mod:`synchrosim.solvers.closed_form` as plain Python functions."""
    return load("synchrosim.solvers.closed_form")


def vector() -> types.ModuleType:
    """:mod:`synchrosim.solvers.vector` as plain Python functions (its lanes on numpy float64 values,
    so that a division by zero gives inf as in the compiled passes)."""
    return load("synchrosim.solvers.vector")


def solve_constant_force(*args, **kwargs):
    """:func:`synchrosim.solvers.closed_form.solve_constant_force`, interpreted (for at most MAX_ROWS rows)."""
    return closed_form().solve_constant_force(*args, **kwargs)


def speed_traces(*args, **kwargs):
    """:func:`synchrosim.solvers.closed_form.speed_traces`, interpreted."""
    return closed_form().speed_traces(*args, **kwargs)
