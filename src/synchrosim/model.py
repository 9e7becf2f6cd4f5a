"""The shift model: from a parameter set and scenario inputs to ODE coefficients.

This is thesis Eqs. (1)-(2) with Eqs. (4), (8), (10)-(15) and Table 3 filled
in, exactly as Appendix C assembles them:

    J_h w_h' =  tau_s - tau_D,h(w_h) - tau_f          (1)
    J_g w_g' = -tau_s - tau_D,g(w_g)                  (2)

The hub speed follows from the engine speed at the start of the shift and the
gear being left, w_h0 = w_E0 / r_from; the gear starts ``delta`` of engine
speed away from the hub, on the side the shift must close:
w_g0 = w_h0 + dir delta / r_to, with dir = +1 for an upshift and -1 for a
downshift. tau_s carries the sign dir (it slows the gear in an upshift).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import physics
from .params import ParameterSet

__all__ = ["ShiftCoefficients", "shift_coefficients", "sync_torque_per_force", "per_row", "RPM"]

#: rad/s per rpm.
RPM = np.pi / 30.0


class ShiftCoefficients(NamedTuple):
    """Coefficients of Eqs. (1)-(2) for an array of shifts (SI units)."""

    omega_gear0: np.ndarray        # [rad/s]
    omega_hub0: np.ndarray         # [rad/s]
    gap0: np.ndarray               # w_g0 - w_h0, kept exact for tiny deficits [rad/s]
    direction: np.ndarray          # +1 upshift, -1 downshift [-]
    ratio_from: np.ndarray         # [-]
    ratio_to: np.ndarray           # [-]
    gear_inertia: np.ndarray       # J_g [kg m^2]
    gear_drag_linear: np.ndarray   # a_g [N m s]
    gear_drag_constant: np.ndarray # b_g [N m]
    hub_inertia: float             # J_h [kg m^2]
    hub_drag_quadratic: float      # k2 [N m s^2]
    hub_drag_linear: float         # k1 [N m s]
    hub_drag_constant: float       # k0 [N m]
    sync_torque_per_force: np.ndarray  # signed tau_s / F [N m / N]
    fork_torque_per_force: float   # tau_f / F [N m / N]

    def kernel_args(self, fork_force):
        """The coefficients at a constant fork force [N], in the order of
        :func:`synchrosim.solvers.closed_form.solve_constant_force` (after gap0 and w_h0)."""
        return (self.gear_drag_linear, self.gear_drag_constant, self.gear_inertia,
                self.sync_torque_per_force * fork_force, self.hub_inertia, self.hub_drag_quadratic,
                self.hub_drag_linear, self.hub_drag_constant, self.fork_torque_per_force * fork_force)


def shift_coefficients(params: ParameterSet, shift_from, shift_to, engine_speed, speed_deficit,
                       mu_cone, cone_diameter, n_cones) -> ShiftCoefficients:
    """Assemble Eqs. (1)-(2) for arrays of (already validated) SI inputs.

    Parameters
    ----------
    params : ParameterSet
    shift_from, shift_to : array_like of int
        Gears (1-based).
    engine_speed : array_like
        Engine speed at the start of the shift. [rad/s]
    speed_deficit : array_like
        Engine speed still to synchronize when the fork engages. [rad/s]
    mu_cone : array_like
        Cone friction coefficient. [-]
    cone_diameter : array_like
        Mean cone diameter. [m]
    n_cones : array_like
        Number of cones. [-]
    """
    veh, syn = params.vehicle, params.synchronizer
    ratios = np.asarray(params.gearbox.ratios, dtype=float)
    i_from = np.asarray(shift_from, dtype=np.int64) - 1
    i_to = np.asarray(shift_to, dtype=np.int64) - 1
    r_from = ratios[i_from]
    r_to = ratios[i_to]
    direction = np.where(i_to > i_from, 1.0, -1.0)
    omega_hub0 = np.asarray(engine_speed, dtype=float) / r_from
    gap0 = direction * np.asarray(speed_deficit, dtype=float) / r_to
    omega_gear0 = omega_hub0 + gap0
    a_g, b_g = physics.reflected_engine_drag_coefficients(
        veh.engine_coulomb_drag, veh.engine_viscous_drag, r_to, veh.engine_drag_reflection)
    j_h, k2, k1, k0 = veh.hub_terms()
    per_force = physics.synchronization_torque_per_force(
        mu_cone, np.asarray(cone_diameter, dtype=float) / 2.0, syn.cone_angle, n_cones,
        syn.generatrix_half_length)
    return ShiftCoefficients(
        omega_gear0=omega_gear0, omega_hub0=omega_hub0, gap0=gap0, direction=direction,
        ratio_from=r_from, ratio_to=r_to,
        gear_inertia=physics.reflected_engine_inertia(veh.engine_inertia, r_to),
        gear_drag_linear=a_g, gear_drag_constant=b_g,
        hub_inertia=j_h, hub_drag_quadratic=k2, hub_drag_linear=k1, hub_drag_constant=k0,
        sync_torque_per_force=direction * per_force,
        fork_torque_per_force=per_row(physics.fork_torque(1.0, syn.mu_fork, syn.sleeve_radius)),
    )


def per_row(x):
    """A parameter's value as a model takes it: a float, or an array where the set holds a value per row
    (parameter tolerances, :func:`synchrosim.analyses.robust.row_params`)."""
    return float(x) if np.ndim(x) == 0 else np.asarray(x, dtype=float)


def sync_torque_per_force(params: ParameterSet, mu_cone=None, cone_diameter=None, n_cones=None):
    """Synchronization torque per newton of fork force for a parameter set (Eqs. 3-4). [N m / N]

    Uses the synchronizer's own values unless given (``cone_diameter`` in m),
    and includes the generatrix correction of Eq. (3) when the set has one.
    """
    syn = params.synchronizer
    return physics.synchronization_torque_per_force(
        syn.mu_cone if mu_cone is None else mu_cone,
        (syn.cone_diameter if cone_diameter is None else cone_diameter) / 2.0, syn.cone_angle,
        syn.n_cones if n_cones is None else n_cones, syn.generatrix_half_length)
