"""The thesis's two-inertia cone phase (Eqs. 1-2, Appendix C) as a model.

    J_g w_g' = -tau_s - tau_D,g(w_g),   tau_D,g = a_g w_g + b_g             (Eq. 2)
    J_h w_h' =  tau_s - tau_f - tau_D,h(w_h),   tau_D,h = k2 w_h^2 + k1 w_h + k0   (Eq. 1)

with tau_s = lever mu(|w_g - w_h|, N) F the synchronization torque (lever =
dir N_c R_c / sin(alpha_c) times the generatrix correction, Eqs. 3-4; dir = +1
upshift, -1 downshift), N = F / sin(alpha_c) the normal force on each cone,
and tau_f = f F the fork friction torque. The engine-drag reflection (the
thesis's Appendix C form or the consistent one, SEED_NOTES 1) is folded into
a_g and b_g by :func:`synchrosim.model.shift_coefficients`, as for every
solver; :meth:`TwoInertiaConePhase.scenario_parameters` takes it from the
parameter set.

States: the speed *changes* dw_gear, dw_hub (so a tiny deficit keeps its
precision; their error weight is scaled by the initial gap) and four energy
integrals: cone heat int tau_s (w_g - w_h) dt, fork loss int tau_f w_h dt and
the drag energies int tau_D,g w_g dt (Eq. 18), int tau_D,h w_h dt (Eq. 19).

Events (all terminal): ``sync`` (the gap reaches 0: ``synced``), ``gear_stop``
and ``hub_stop`` (a speed reaches 0: ``never_synchronizes``, reasons
``engine_stalls`` / ``vehicle_stops``; the drag laws hold for forward rotation
only), as the closed form and the batched kernels decide them. With a constant
friction law the model's outlook is the closed form
(:func:`synchrosim.solvers.closed_form.solve_one`): a run still going at the
horizon, with the force constant from then on, is decided exactly as meeting
later (``not_synced_within_horizon``) or never.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import InputError
from ..solvers.closed_form import solve_one
from .base import Event, FrictionLaw, Model, Output, Parameter, State
from .friction import constant_friction

__all__ = ["TwoInertiaConePhase", "two_inertia_cone_phase", "BASE_PARAMETERS"]

#: The model's own parameters; the friction law's follow them.
BASE_PARAMETERS = (
    Parameter("gap0", "rad/s", "initial speed gap w_g0 - w_h0"),
    Parameter("omega_hub0", "rad/s", "initial hub speed"),
    Parameter("gap_sign", "-", "sign of the initial gap (+1 upshift, -1 downshift)"),
    Parameter("gear_inertia", "kg m^2", "J_g"),
    Parameter("gear_drag_linear", "N m s", "a_g"),
    Parameter("gear_drag_constant", "N m", "b_g"),
    Parameter("hub_inertia", "kg m^2", "J_h"),
    Parameter("hub_drag_quadratic", "N m s^2", "k2"),
    Parameter("hub_drag_linear", "N m s", "k1"),
    Parameter("hub_drag_constant", "N m", "k0"),
    Parameter("sync_lever", "m", "signed synchronization torque per unit mu and fork force"),
    Parameter("fork_torque_per_force", "N m / N", "fork friction torque per newton"),
    Parameter("normal_force_per_force", "N / N", "cone normal force per newton of fork force, 1/sin(alpha_c)"),
    Parameter("friction_area", "m^2", "friction area A for the specific power (NaN: unknown)"),
)
(G0, WH0, SGN, JG, AG, BG, JH, K2, K1, K0, LEVER, FPF, NPF, AREA) = range(len(BASE_PARAMETERS))
N_BASE = len(BASE_PARAMETERS)

STATES = (
    State("dw_gear", "rad/s", "gear speed change w_g - w_g0", scale="gap0"),
    State("dw_hub", "rad/s", "hub speed change w_h - w_h0", scale="gap0"),
    State("cone_friction_energy", "J", "cone heat, int tau_s (w_g - w_h) dt", atol=0.0, energy=True),
    State("fork_loss_energy", "J", "fork loss, int tau_f w_h dt", atol=0.0, energy=True),
    State("engine_drag_energy", "J", "Eq. 18, int tau_D,g w_g dt", atol=0.0, energy=True),
    State("car_drag_energy", "J", "Eq. 19, int tau_D,h w_h dt", atol=0.0, energy=True),
)


def _build(law: FrictionLaw):
    """The model's njit functions, closed over the friction law."""
    mu_law = law.fn
    nb = N_BASE

    @njit(error_model="numpy")
    def rhs(t, y, p, force, dydt):
        wh = p[WH0] + y[1]
        wg = p[WH0] + p[G0] + y[0]
        gap = p[G0] + (y[0] - y[1])
        mu = mu_law(abs(gap), p[NPF] * force, p[nb:])
        ts = p[LEVER] * mu * force
        tf = p[FPF] * force
        tdg = p[AG] * wg + p[BG]
        tdh = (p[K2] * wh + p[K1]) * wh + p[K0]
        dydt[0] = (-ts - tdg) / p[JG]
        dydt[1] = (ts - tf - tdh) / p[JH]
        dydt[2] = ts * gap
        dydt[3] = tf * wh
        dydt[4] = tdg * wg
        dydt[5] = tdh * wh

    @njit(error_model="numpy")
    def sync_guard(t, y, p, force):
        return p[SGN] * (p[G0] + (y[0] - y[1]))

    @njit(error_model="numpy")
    def gear_guard(t, y, p, force):
        return p[WH0] + p[G0] + y[0]

    @njit(error_model="numpy")
    def hub_guard(t, y, p, force):
        return p[WH0] + y[1]

    @njit(error_model="numpy")
    def valid(p):
        for k in range(p.shape[0]):
            if k != AREA and not (p[k] == p[k] and abs(p[k]) != math.inf):
                return False
        return (p[JG] > 0.0 and p[JH] > 0.0 and p[WH0] > 0.0 and p[WH0] + p[G0] > 0.0
                and (p[SGN] == 1.0 or p[SGN] == -1.0) and p[NPF] >= 0.0)

    @njit(error_model="numpy")
    def outlook(t, y, p, force):
        gap = p[G0] + (y[0] - y[1])
        wh = p[WH0] + y[1]
        mu = mu_law(abs(gap), p[NPF] * force, p[nb:])
        st, rs, _ts, _te, _pg, _ph, _dg, _dh = solve_one(gap, wh, p[AG], p[BG], p[JG], p[LEVER] * mu * force,
                                                         p[JH], p[K2], p[K1], p[K0], p[FPF] * force, math.inf)
        return st, rs

    @njit(error_model="numpy")
    def omega_gear(t, y, p, force):
        return p[WH0] + p[G0] + y[0]

    @njit(error_model="numpy")
    def omega_hub(t, y, p, force):
        return p[WH0] + y[1]

    @njit(error_model="numpy")
    def gap(t, y, p, force):
        return p[G0] + (y[0] - y[1])

    @njit(error_model="numpy")
    def fork_force(t, y, p, force):
        return force

    @njit(error_model="numpy")
    def mu_cone(t, y, p, force):
        return mu_law(abs(p[G0] + (y[0] - y[1])), p[NPF] * force, p[nb:])

    @njit(error_model="numpy")
    def sync_torque(t, y, p, force):
        return p[LEVER] * mu_law(abs(p[G0] + (y[0] - y[1])), p[NPF] * force, p[nb:]) * force

    @njit(error_model="numpy")
    def fork_torque(t, y, p, force):
        return p[FPF] * force

    @njit(error_model="numpy")
    def gear_drag_torque(t, y, p, force):
        return p[AG] * (p[WH0] + p[G0] + y[0]) + p[BG]

    @njit(error_model="numpy")
    def hub_drag_torque(t, y, p, force):
        wh = p[WH0] + y[1]
        return (p[K2] * wh + p[K1]) * wh + p[K0]

    @njit(error_model="numpy")
    def cone_power(t, y, p, force):
        g = p[G0] + (y[0] - y[1])
        return p[LEVER] * mu_law(abs(g), p[NPF] * force, p[nb:]) * force * g

    @njit(error_model="numpy")
    def engine_kinetic_change(t, y, p, force):
        return 0.5 * p[JG] * y[0] * (2.0 * (p[WH0] + p[G0]) + y[0])

    @njit(error_model="numpy")
    def car_kinetic_change(t, y, p, force):
        return 0.5 * p[JH] * y[1] * (2.0 * p[WH0] + y[1])

    @njit(error_model="numpy")
    def energy_dissipated(t, y, p, force):
        return y[2] + y[3]

    outputs = (
        Output("omega_gear", "rad/s", omega_gear, "gear speed w_g"),
        Output("omega_hub", "rad/s", omega_hub, "hub speed w_h"),
        Output("gap", "rad/s", gap, "speed gap w_g - w_h"),
        Output("fork_force", "N", fork_force, "fork force F"),
        Output("mu_cone", "-", mu_cone, "cone friction coefficient of the law"),
        Output("sync_torque", "N m", sync_torque, "synchronization torque tau_s (signed)"),
        Output("fork_torque", "N m", fork_torque, "fork friction torque tau_f"),
        Output("gear_drag_torque", "N m", gear_drag_torque, "tau_D,g"),
        Output("hub_drag_torque", "N m", hub_drag_torque, "tau_D,h"),
        Output("cone_power", "W", cone_power, "cone friction power tau_s (w_g - w_h)"),
        Output("engine_kinetic_change", "J", engine_kinetic_change, "dE_k,E", energy=True),
        Output("car_kinetic_change", "J", car_kinetic_change, "dE_k,C", energy=True),
        Output("energy_dissipated", "J", energy_dissipated, "Eq. 20: cone heat plus fork loss", energy=True),
    )
    events = (
        Event("sync", sync_guard, -1, status="synced", reason="speeds_met"),
        Event("gear_stop", gear_guard, -1, status="never_synchronizes", reason="engine_stalls"),
        Event("hub_stop", hub_guard, -1, status="never_synchronizes", reason="vehicle_stops"),
    )
    return rhs, events, outputs, valid, (outlook if law.constant else None)


class TwoInertiaConePhase(Model):
    """The two-inertia cone phase (thesis Eqs. 1-2, Appendix C) with a pluggable friction law.

    Parameters
    ----------
    friction : FrictionLaw, optional
        The cone friction law (default: the thesis's constant mu_cone). Its
        parameters follow :data:`BASE_PARAMETERS` in the parameter array.

    Build the parameter array with :meth:`scenario_parameters` (from a
    parameter set and scenario inputs) or :meth:`from_coefficients` (from
    :class:`synchrosim.model.ShiftCoefficients`).
    """

    def __init__(self, friction: FrictionLaw = constant_friction):
        if not isinstance(friction, FrictionLaw):
            raise InputError(f"friction = {friction!r} must be a synchrosim.models.FrictionLaw")
        names = {q.name for q in BASE_PARAMETERS}
        for q in friction.parameters:
            if q.name in names:
                raise InputError(f"friction law {friction.name!r}: parameter {q.name!r} clashes with a parameter "
                                 f"of the two-inertia model")
        self.friction = friction
        rhs, events, outputs, valid, outlook = _build(friction)
        super().__init__(
            "two_inertia_cone_phase", STATES, BASE_PARAMETERS + tuple(friction.parameters), rhs=rhs,
            events=events, outputs=outputs, valid=valid, outlook=outlook, dissipated_energy="energy_dissipated",
            area_parameter="friction_area",
            description="thesis Eqs. 1-2 (Appendix C), cone phase, friction law " + friction.name)

    def from_coefficients(self, c, mu_cone, cone_angle, *, friction_area=math.nan, **law_parameters):
        """The parameter array from :class:`synchrosim.model.ShiftCoefficients` (either reflection).

        ``mu_cone`` [-] is the coefficient the coefficients were assembled
        with (the lever is c.sync_torque_per_force / mu_cone, so it must be
        > 0); ``cone_angle`` [rad]; ``friction_area`` [m^2]; the friction
        law's parameters other than ``mu_cone`` by name.
        """
        mu = np.asarray(mu_cone, dtype=np.float64)
        if np.any(~(mu > 0.0)):
            raise InputError(f"mu_cone = {float(np.min(mu)):g} is outside the allowed range > 0 "
                             f"(the lever is the torque per force divided by mu_cone)")
        lever = np.asarray(c.sync_torque_per_force, dtype=np.float64) / mu
        return self._pack(c, lever, mu, cone_angle, friction_area, law_parameters)

    def scenario_parameters(self, params, shift_from, shift_to, engine_speed, speed_deficit, mu_cone,
                            cone_diameter, n_cones, **law_parameters):
        """The parameter array from a ParameterSet and (validated) SI scenario inputs, as
        :func:`synchrosim.model.shift_coefficients` takes them; the set's engine-drag reflection applies.
        ``friction_area`` follows the scenario's geometry (``params.synchronizer.area``)."""
        from .. import physics
        from ..model import shift_coefficients

        c = shift_coefficients(params, shift_from, shift_to, engine_speed, speed_deficit, mu_cone, cone_diameter,
                               n_cones)
        syn = params.synchronizer
        unit = physics.synchronization_torque_per_force(1.0, np.asarray(cone_diameter, dtype=float) / 2.0,
                                                        syn.cone_angle, n_cones, syn.generatrix_half_length)
        area = syn.area(n_cones, np.asarray(cone_diameter, dtype=float))
        return self._pack(c, c.direction * unit, mu_cone, syn.cone_angle, math.nan if area is None else area,
                          law_parameters)

    def _pack(self, c, lever, mu, cone_angle, area, law_parameters):
        law_names = [q.name for q in self.friction.parameters]
        cols = dict(law_parameters)
        if "mu_cone" in law_names:
            cols.setdefault("mu_cone", mu)
        unknown = set(cols) - set(law_names)
        if unknown:
            raise InputError(f"friction law {self.friction.name!r} has no parameter {sorted(unknown)[0]!r}; "
                             f"its parameters: {', '.join(law_names) or 'none'}")
        gap0 = np.asarray(c.gap0, dtype=np.float64)
        return self.parameter_array(
            gap0=gap0, omega_hub0=c.omega_hub0, gap_sign=np.where(gap0 < 0.0, -1.0, 1.0),
            gear_inertia=c.gear_inertia, gear_drag_linear=c.gear_drag_linear,
            gear_drag_constant=c.gear_drag_constant, hub_inertia=c.hub_inertia,
            hub_drag_quadratic=c.hub_drag_quadratic, hub_drag_linear=c.hub_drag_linear,
            hub_drag_constant=c.hub_drag_constant, sync_lever=lever, fork_torque_per_force=c.fork_torque_per_force,
            normal_force_per_force=1.0 / math.sin(float(cone_angle)), friction_area=area, **cols)


_DEFAULT = {}


def two_inertia_cone_phase(friction: FrictionLaw = constant_friction) -> TwoInertiaConePhase:
    """The two-inertia model for ``friction``, one instance per law (so its compiled solver is reused)."""
    key = id(friction)
    model = _DEFAULT.get(key)
    if model is None or model.friction is not friction:
        model = _DEFAULT[key] = TwoInertiaConePhase(friction)
    return model
