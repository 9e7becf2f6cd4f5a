"""Event location on a step's dense output, shared by the compiled solvers.

:func:`hermite_dip` finds where an event function that is positive at both
ends of a step dips to zero inside it (a crossing and a recrossing within one
step, which a sign test at the step's ends cannot see): the batched kernels
(:mod:`synchrosim.solvers.batched`) and the generic model solver
(:mod:`synchrosim.solvers.generic`) both call it.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["hermite_dip"]


@njit(cache=True)
def hermite_dip(ea, eb, da, db):
    """theta in (0, 1) where the cubic Hermite interpolant of an event (values ea, eb
    > 0, derivatives da, db times the step) dips to <= 0, or -1 if it does not."""
    # p(th) = ea + da th + c2 th^2 + c3 th^3
    c2 = 3.0 * (eb - ea) - 2.0 * da - db
    c3 = 2.0 * (ea - eb) + da + db
    # p'(th) = da + 2 c2 th + 3 c3 th^2
    qa, qb, qc = 3.0 * c3, 2.0 * c2, da
    best = -1.0
    r1 = r2 = -1.0
    if qa == 0.0:
        if qb != 0.0:
            r1 = -qc / qb
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc >= 0.0:
            q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
            r1 = q / qa
            r2 = qc / q if q != 0.0 else -1.0
    for th in (r1, r2):
        if 0.0 < th < 1.0:
            p = ea + th * (da + th * (c2 + th * c3))
            if p <= 0.0 and (best < 0.0 or th < best):
                best = th
    return best
