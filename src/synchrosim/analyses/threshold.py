"""The fork force below which the speed gap first grows (thesis 7.2), exactly.

At t = 0 Eqs. (1)-(2) give the rate of the gap g = w_g - w_h:

    g'(0) = (-tau_s - tau_D,g(w_g0)) / J_g - (tau_s - tau_f - tau_D,h(w_h0)) / J_h

The synchronization torque tau_s = dir c_s F (Eq. 4) and the fork torque
tau_f = c_f F (Eq. 8) are linear in the fork force F, so the rate is too:

    g'(0) = A + B F,
    A = -tau_D,g(w_g0) / J_g + tau_D,h(w_h0) / J_h,               [rad/s^2]
    B = -dir c_s (1/J_g + 1/J_h) + c_f / J_h.                      [rad/s^2/N]

The gap starts with the sign dir (+1 upshift, -1 downshift), so its size
|g| grows at first when dir g'(0) > 0. Where dir B < 0 (more force closes the
gap faster: always in a downshift, and in an upshift whenever
c_s (1/J_g + 1/J_h) > c_f / J_h) the threshold force is the root

    F* = -A / B                                                     [N]

and |g| first grows for F < F*, first shrinks for F > F*. A threshold <= 0
means the gap closes from the start at every force. A downshift below F*
may still synchronize much later, once the car has slowed down, after the
engine has fallen far below idle (SEED_NOTES 10): see
:attr:`synchrosim.result.ShiftResult.engine_rpm_min`.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model import ShiftCoefficients, shift_coefficients
from ..params import load_params

__all__ = ["initial_gap_rate", "initial_gap_rate_terms", "threshold_force", "threshold_force_from"]


def initial_gap_rate_terms(c: ShiftCoefficients):
    """(A [rad/s^2], B [rad/s^2/N]) of g'(0) = A + B F for assembled coefficients (module docstring)."""
    wg0, wh0 = np.asarray(c.omega_gear0, dtype=float), np.asarray(c.omega_hub0, dtype=float)
    tdg0 = c.gear_drag_linear * wg0 + c.gear_drag_constant                      # tau_D,g(w_g0) [N m]
    tdh0 = (c.hub_drag_quadratic * wh0 + c.hub_drag_linear) * wh0 + c.hub_drag_constant  # Eq. 14 [N m]
    a = -tdg0 / c.gear_inertia + tdh0 / c.hub_inertia
    b = (-c.sync_torque_per_force * (1.0 / c.gear_inertia + 1.0 / c.hub_inertia)
         + c.fork_torque_per_force / c.hub_inertia)
    return a, b


def initial_gap_rate(c: ShiftCoefficients, fork_force):
    """d(w_g - w_h)/dt at t = 0 for fork force ``fork_force`` [N]. [rad/s^2]"""
    a, b = initial_gap_rate_terms(c)
    return a + b * np.asarray(fork_force, dtype=float)


def threshold_force_from(c: ShiftCoefficients):
    """F* = -A/B [N] for assembled coefficients; NaN where more force does not close the gap faster."""
    a, b = initial_gap_rate_terms(c)
    closes = c.direction * b < 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(closes, -a / np.where(closes, b, 1.0), np.nan)


def threshold_force(shift_from=None, shift_to=None, *, engine_rpm=None, delta_rpm=None, mu_cone=None,
                    cone_diameter_mm=None, n_cones=None, params=None):
    """The fork force below which the speed gap first grows (torque balance at t = 0). [N]

    Parameters are those of :func:`synchrosim.simulate_shift` (engine speed and
    deficit in rpm, cone diameter in mm; the parameter set's values by
    default) and may be arrays. Returns a float, or an array for array input.
    A value <= 0 means the gap closes from t = 0 at every fork force; NaN
    means more force does not close the gap faster (fork loss above the cone
    torque's effect in an upshift).

    Examples
    --------
    Fig. 5-6's downshift 2->1 from 2000 rpm with a 100 rpm deficit:

    >>> round(threshold_force(2, 1, engine_rpm=2000, delta_rpm=100))
    1179
    """
    from .. import scenario

    params = load_params(params)
    d = scenario.defaults(params)
    given = {"shift_from": shift_from, "shift_to": shift_to, "engine_rpm": engine_rpm, "delta_rpm": delta_rpm,
             "fork_force_n": None, "mu_cone": mu_cone, "cone_diameter_mm": cone_diameter_mm, "n_cones": n_cones}
    arrays = {}
    for k, v in given.items():
        v = d[k] if v is None else v
        try:
            arr = np.asarray(v)
            if arr.dtype.kind == "b" or arr.dtype.kind not in "fiu":
                raise TypeError
            arrays[k] = arr.astype(float)
        except (TypeError, ValueError):
            raise InputError(f"{k} = {v!r} is not a number") from None
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values()))
    except ValueError:
        raise InputError("threshold_force: the array inputs have different lengths; they must match") from None
    cols = {k: np.broadcast_to(arrays[k], shape).ravel().copy() for k in arrays}
    bad, messages = scenario.validate(cols, params)
    if bad.any():
        raise InputError(messages[int(np.flatnonzero(bad)[0])])
    si = scenario.to_si(cols)
    c = shift_coefficients(params, si["shift_from"], si["shift_to"], si["engine_speed"], si["speed_deficit"],
                           si["mu_cone"], si["cone_diameter"], si["n_cones"])
    out = threshold_force_from(c).reshape(shape)
    return float(out) if out.ndim == 0 else out
