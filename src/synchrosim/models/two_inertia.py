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

The friction law mu(v, p, T) (:mod:`synchrosim.models.friction`) sees the
sliding speed v = |w_g - w_h| R_m [m/s], the cone's mean normal pressure
p = F / (sin alpha_c pi D_m b) [Pa] and the ring's bulk temperature T [degC].
The ring and the gear cone are the two lumped nodes of
:mod:`synchrosim.physics.heat`: C dT/dt = eta P - G (T - T_oil), P the cone
friction power, eta the ring's share (Blok's partition).

States: the speed *changes* dw_gear, dw_hub (so a tiny deficit keeps its
precision; their error weight is scaled by the initial gap), four energy
integrals: cone heat int tau_s (w_g - w_h) dt, fork loss int tau_f w_h dt and
the drag energies int tau_D,g w_g dt (Eq. 18), int tau_D,h w_h dt (Eq. 19);
the two nodes' temperature rises and the heat each has given the oil
(``heat_balance`` closes: C_r dT_r + C_c dT_c + the heat to oil = the cone heat).

After the speeds meet, ``hold_torque`` is the torque the cone must carry to
keep them together, and ``static_torque`` what it can carry at rest,
|lever| mu(0, p, T) F: the static coefficient of the stick phase is the law's
value at zero sliding speed.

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
from .friction import constant_friction, general_friction

__all__ = ["TwoInertiaConePhase", "two_inertia_cone_phase", "BASE_PARAMETERS", "CONTACT_PARAMETERS", "GENERAL_MODEL",
           "contact_columns"]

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

#: The cone's contact and the two thermal nodes (synchrosim.physics.heat), after the base parameters.
CONTACT_PARAMETERS = (
    Parameter("sliding_radius", "m", "mean cone radius R_m: sliding speed = |w_g - w_h| R_m"),
    Parameter("pressure_per_force", "1/m^2", "cone normal pressure per newton of fork force, "
                                             "1 / (sin alpha_c pi D_m b) (NaN: the cone width is unknown)"),
    Parameter("oil_temperature", "degC", "oil temperature T_oil"),
    Parameter("ring_temperature0", "degC", "ring bulk temperature at the start"),
    Parameter("cone_temperature0", "degC", "gear cone bulk temperature at the start"),
    Parameter("ring_share", "-", "share of the friction heat entering the ring (Blok's partition)"),
    Parameter("ring_capacity", "J/K", "ring heat capacity m c"),
    Parameter("ring_cooling", "W/K", "ring-to-oil conductance h A"),
    Parameter("cone_capacity", "J/K", "gear cone heat capacity m c"),
    Parameter("cone_cooling", "W/K", "cone-to-oil conductance h A"),
)
(RM, PPF, TOIL, TR0, TC0, ETA, CR, GR, CC, GC) = range(N_BASE, N_BASE + len(CONTACT_PARAMETERS))
N_MODEL = N_BASE + len(CONTACT_PARAMETERS)

STATES = (
    State("dw_gear", "rad/s", "gear speed change w_g - w_g0", scale="gap0"),
    State("dw_hub", "rad/s", "hub speed change w_h - w_h0", scale="gap0"),
    State("cone_friction_energy", "J", "cone heat, int tau_s (w_g - w_h) dt", atol=0.0, energy=True),
    State("fork_loss_energy", "J", "fork loss, int tau_f w_h dt", atol=0.0, energy=True),
    State("engine_drag_energy", "J", "Eq. 18, int tau_D,g w_g dt", atol=0.0, energy=True),
    State("car_drag_energy", "J", "Eq. 19, int tau_D,h w_h dt", atol=0.0, energy=True),
    State("ring_heating", "K", "ring bulk temperature rise T_r - T_r0", atol=1e-9),
    State("cone_heating", "K", "gear cone bulk temperature rise T_c - T_c0", atol=1e-9),
    State("ring_heat_to_oil", "J", "int G_r (T_r - T_oil) dt", atol=0.0, energy=True),
    State("cone_heat_to_oil", "J", "int G_c (T_c - T_oil) dt", atol=0.0, energy=True),
)


@njit(error_model="numpy")
def _contact(y, p, force):
    """(gap [rad/s], sliding speed [m/s], cone pressure [Pa], ring temperature [degC]) of the state."""
    gap = p[G0] + (y[0] - y[1])
    return gap, abs(gap) * p[RM], p[PPF] * force, p[TR0] + y[6]


@njit(error_model="numpy")
def _rhs_at(y, p, force, dydt, mu):
    """Eqs. 1-2 with the synchronization torque lever mu F, and the two thermal nodes."""
    wh = p[WH0] + y[1]
    wg = p[WH0] + p[G0] + y[0]
    gap = p[G0] + (y[0] - y[1])
    ts = p[LEVER] * mu * force
    tf = p[FPF] * force
    tdg = p[AG] * wg + p[BG]
    tdh = (p[K2] * wh + p[K1]) * wh + p[K0]
    dydt[0] = (-ts - tdg) / p[JG]
    dydt[1] = (ts - tf - tdh) / p[JH]
    power = ts * gap
    dydt[2] = power
    dydt[3] = tf * wh
    dydt[4] = tdg * wg
    dydt[5] = tdh * wh
    qr = p[GR] * (p[TR0] + y[6] - p[TOIL])
    qc = p[GC] * (p[TC0] + y[7] - p[TOIL])
    dydt[6] = (p[ETA] * power - qr) / p[CR]
    dydt[7] = ((1.0 - p[ETA]) * power - qc) / p[CC]
    dydt[8] = qr
    dydt[9] = qc


@njit(error_model="numpy")
def _hold_torque(y, p, force):
    """The synchronization torque that keeps the two speeds together (w_g' = w_h'), J* (-tau_D,g / J_g +
    (tau_f + tau_D,h) / J_h), J* = J_g J_h / (J_g + J_h). [N m]"""
    wh = p[WH0] + y[1]
    wg = p[WH0] + p[G0] + y[0]
    tdg = p[AG] * wg + p[BG]
    tdh = (p[K2] * wh + p[K1]) * wh + p[K0]
    js = p[JG] * p[JH] / (p[JG] + p[JH])
    return js * (-tdg / p[JG] + (p[FPF] * force + tdh) / p[JH])


def _build(law: FrictionLaw, export: str = ""):
    """The model's njit functions, closed over the friction law. With ``export`` (the built-in law's),
    each function is also made this module's global ``_<export>_<name>``, so the model's kernel can be
    kept on disk (synchrosim.solvers.kernel_cache imports a model's functions by name)."""
    mu_law = law.fn
    nb = N_MODEL

    @njit(error_model="numpy")
    def mu_at(y, p, force):
        gap, v, pr, temp = _contact(y, p, force)
        return mu_law(v, pr, temp, p[nb:])

    @njit(error_model="numpy")
    def rhs(t, y, p, force, dydt):
        _rhs_at(y, p, force, dydt, mu_at(y, p, force))

    @njit(error_model="numpy")
    def sync_guard(t, y, p, force):
        return p[SGN] * (p[G0] + (y[0] - y[1]))

    @njit(error_model="numpy")
    def valid(p):
        for k in range(p.shape[0]):
            if k != AREA and k != PPF and not (p[k] == p[k] and abs(p[k]) != math.inf):
                return False
        return (p[JG] > 0.0 and p[JH] > 0.0 and p[WH0] > 0.0 and p[WH0] + p[G0] > 0.0
                and (p[SGN] == 1.0 or p[SGN] == -1.0) and p[NPF] >= 0.0 and p[RM] > 0.0
                and p[CR] > 0.0 and p[CC] > 0.0 and p[GR] >= 0.0 and p[GC] >= 0.0
                and 0.0 <= p[ETA] <= 1.0)

    @njit(error_model="numpy")
    def outlook(t, y, p, force):
        gap = p[G0] + (y[0] - y[1])
        wh = p[WH0] + y[1]
        st, rs, _ts, _te, _pg, _ph, _dg, _dh = solve_one(gap, wh, p[AG], p[BG], p[JG],
                                                         p[LEVER] * mu_at(y, p, force) * force,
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
        return mu_at(y, p, force)

    @njit(error_model="numpy")
    def sync_torque(t, y, p, force):
        return p[LEVER] * mu_at(y, p, force) * force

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
        return p[LEVER] * mu_at(y, p, force) * force * (p[G0] + (y[0] - y[1]))

    @njit(error_model="numpy")
    def sliding_speed(t, y, p, force):
        return abs(p[G0] + (y[0] - y[1])) * p[RM]

    @njit(error_model="numpy")
    def cone_pressure(t, y, p, force):
        return p[PPF] * force

    @njit(error_model="numpy")
    def ring_temperature(t, y, p, force):
        return p[TR0] + y[6]

    @njit(error_model="numpy")
    def cone_temperature(t, y, p, force):
        return p[TC0] + y[7]

    @njit(error_model="numpy")
    def hold_torque(t, y, p, force):
        return _hold_torque(y, p, force)

    @njit(error_model="numpy")
    def static_torque(t, y, p, force):
        gap, v, pr, temp = _contact(y, p, force)
        return abs(p[LEVER]) * mu_law(0.0, pr, temp, p[nb:]) * force

    @njit(error_model="numpy")
    def engine_kinetic_change(t, y, p, force):
        return 0.5 * p[JG] * y[0] * (2.0 * (p[WH0] + p[G0]) + y[0])

    @njit(error_model="numpy")
    def car_kinetic_change(t, y, p, force):
        return 0.5 * p[JH] * y[1] * (2.0 * p[WH0] + y[1])

    @njit(error_model="numpy")
    def energy_dissipated(t, y, p, force):
        return y[2] + y[3]

    @njit(error_model="numpy")
    def heat_balance(t, y, p, force):
        return p[CR] * y[6] + p[CC] * y[7] + y[8] + y[9] - y[2]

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
        Output("sliding_speed", "m/s", sliding_speed, "sliding speed at the mean cone radius"),
        Output("cone_pressure", "Pa", cone_pressure, "cone mean normal pressure"),
        Output("ring_temperature", "degC", ring_temperature, "ring bulk temperature"),
        Output("cone_temperature", "degC", cone_temperature, "gear cone bulk temperature"),
        Output("hold_torque", "N m", hold_torque, "synchronization torque that would keep the speeds together"),
        Output("static_torque", "N m", static_torque, "cone torque at rest, |lever| mu(0, p, T) F (stick phase)"),
        Output("engine_kinetic_change", "J", engine_kinetic_change, "dE_k,E", energy=True),
        Output("car_kinetic_change", "J", car_kinetic_change, "dE_k,C", energy=True),
        Output("energy_dissipated", "J", energy_dissipated, "Eq. 20: cone heat plus fork loss", energy=True),
        Output("heat_balance", "J", heat_balance, "heat in ring, cone and oil less the cone friction energy"),
    )
    events = (
        Event("sync", sync_guard, -1, status="synced", reason="speeds_met"),
        # a speed reaching 0: the guards are the speeds themselves
        Event("gear_stop", omega_gear, -1, status="never_synchronizes", reason="engine_stalls"),
        Event("hub_stop", omega_hub, -1, status="never_synchronizes", reason="vehicle_stops"),
    )
    out = rhs, events, outputs, valid, (outlook if law.constant else None)
    if export:
        fns = {rhs, valid, *(e.guard for e in events), *(o.fn for o in outputs)}
        for fn in fns:
            name = f"_{export}_{fn.py_func.__name__}"
            fn.py_func.__qualname__ = name
            globals()[name] = fn
    return out


class TwoInertiaConePhase(Model):
    """The two-inertia cone phase (thesis Eqs. 1-2, Appendix C) with a pluggable friction law and the ring's
    and gear cone's bulk temperatures (the two nodes of :mod:`synchrosim.physics.heat`, which a law may
    depend on).

    Parameters
    ----------
    friction : FrictionLaw, optional
        The cone friction law (default: the thesis's constant mu_cone). Its
        parameters follow :data:`BASE_PARAMETERS` and :data:`CONTACT_PARAMETERS` in the parameter array.

    Build the parameter array with :meth:`scenario_parameters` (from a
    parameter set and scenario inputs) or :meth:`from_coefficients` (from
    :class:`synchrosim.model.ShiftCoefficients`).
    """

    def __init__(self, friction: FrictionLaw = constant_friction, *, _export: str = ""):
        if not isinstance(friction, FrictionLaw):
            raise InputError(f"friction = {friction!r} must be a synchrosim.models.FrictionLaw")
        names = {q.name for q in BASE_PARAMETERS + CONTACT_PARAMETERS}
        for q in friction.parameters:
            if q.name in names:
                raise InputError(f"friction law {friction.name!r}: parameter {q.name!r} clashes with a parameter "
                                 f"of the two-inertia model")
        self.friction = friction
        rhs, events, outputs, valid, outlook = _build(friction, _export)
        super().__init__(
            "two_inertia_cone_phase" + ("" if friction is constant_friction else "_" + friction.name), STATES,
            BASE_PARAMETERS + CONTACT_PARAMETERS + tuple(friction.parameters), rhs=rhs,
            events=events, outputs=outputs, valid=valid, outlook=outlook, dissipated_energy="energy_dissipated",
            area_parameter="friction_area",
            description="thesis Eqs. 1-2 (Appendix C), cone phase, friction law " + friction.name)

    def from_coefficients(self, c, mu_cone, cone_angle, *, friction_area=math.nan, cone_diameter=None,
                          cone_width=None, n_cones=None, thermal=None, **law_parameters):
        """The parameter array from :class:`synchrosim.model.ShiftCoefficients` (either reflection).

        ``mu_cone`` [-] is the coefficient the coefficients were assembled
        with (the lever is c.sync_torque_per_force / mu_cone, so it must be
        > 0); ``cone_angle`` [rad]; ``friction_area`` [m^2]; the cone's mean diameter [m], width [m] and
        number (default the thesis's synchronizer's) for the sliding speed and the pressure; ``thermal``
        the heat model's values (:func:`synchrosim.params.phase_sets.load_thermal`'s dict, default the
        built-in file's); the friction law's parameters other than ``mu_cone`` by name.
        """
        mu = np.asarray(mu_cone, dtype=np.float64)
        if np.any(~(mu > 0.0)):
            raise InputError(f"mu_cone = {float(np.min(mu)):g} is outside the allowed range > 0 "
                             f"(the lever is the torque per force divided by mu_cone)")
        lever = np.asarray(c.sync_torque_per_force, dtype=np.float64) / mu
        from ..params import load_params

        syn = load_params().synchronizer
        contact = contact_columns(cone_angle, syn.cone_diameter if cone_diameter is None else cone_diameter,
                                  syn.cone_width if cone_width is None else cone_width, thermal)
        return self._pack(c, lever, mu, cone_angle, friction_area, contact, law_parameters)

    def scenario_parameters(self, params, shift_from, shift_to, engine_speed, speed_deficit, mu_cone,
                            cone_diameter, n_cones, *, thermal=None, **law_parameters):
        """The parameter array from a ParameterSet and (validated) SI scenario inputs, as
        :func:`synchrosim.model.shift_coefficients` takes them; the set's engine-drag reflection applies.
        ``friction_area`` follows the scenario's geometry (``params.synchronizer.area``); ``thermal`` as
        :meth:`from_coefficients`'s."""
        from .. import physics
        from ..model import shift_coefficients

        c = shift_coefficients(params, shift_from, shift_to, engine_speed, speed_deficit, mu_cone, cone_diameter,
                               n_cones)
        syn = params.synchronizer
        unit = physics.synchronization_torque_per_force(1.0, np.asarray(cone_diameter, dtype=float) / 2.0,
                                                        syn.cone_angle, n_cones, syn.generatrix_half_length)
        area = syn.area(n_cones, np.asarray(cone_diameter, dtype=float))
        contact = contact_columns(syn.cone_angle, cone_diameter, syn.cone_width, thermal)
        return self._pack(c, c.direction * unit, mu_cone, syn.cone_angle, math.nan if area is None else area,
                          contact, law_parameters)

    def _pack(self, c, lever, mu, cone_angle, area, contact, law_parameters):
        law_names = [q.name for q in self.friction.parameters]
        cols = {k: v for k, v in law_parameters.items() if v is not None or k != "mu_static"}
        if "mu_cone" in law_names:
            cols.setdefault("mu_cone", mu)
        if "mu_static" in law_names:            # the built-in laws' coefficient at rest: mu_cone unless given
            cols.setdefault("mu_static", cols.get("mu_cone", mu))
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
            normal_force_per_force=1.0 / _sin(cone_angle), friction_area=area, **contact, **cols)


def _sin(angle):
    """sin of an angle [rad]: math's for a number, numpy's for a value per row (parameter tolerances)."""
    return math.sin(float(angle)) if np.ndim(angle) == 0 else np.sin(np.asarray(angle, dtype=np.float64))


def contact_columns(cone_angle, cone_diameter, cone_width, thermal=None) -> dict:
    """The :data:`CONTACT_PARAMETERS` columns: the sliding radius D_m / 2 [m], the pressure per force
    1 / (sin alpha_c pi D_m b) [1/m^2] (NaN without a cone width) and the thermal nodes (``thermal``, the
    heat model's values, default the built-in file's; both bodies start at the oil's temperature unless
    it gives ``ring_temperature0`` / ``cone_temperature0`` [degC])."""
    from ..params.phase_sets import load_thermal
    from ..physics.heat import effusivity, ring_share

    th = load_thermal() if thermal is None else thermal
    d = np.asarray(cone_diameter, dtype=np.float64)
    width = (math.nan if cone_width is None else float(cone_width) if np.ndim(cone_width) == 0
             else np.asarray(cone_width, dtype=np.float64))
    share = ring_share(effusivity(th["ring_conductivity"], th["ring_density"], th["ring_specific_heat"]),
                       effusivity(th["cone_conductivity"], th["cone_density"], th["cone_specific_heat"]))
    oil = th["oil_temperature"]
    return dict(sliding_radius=d / 2.0, pressure_per_force=1.0 / (_sin(cone_angle) * math.pi * d * width),
                oil_temperature=oil, ring_temperature0=th.get("ring_temperature0", oil),
                cone_temperature0=th.get("cone_temperature0", oil), ring_share=float(share),
                ring_capacity=th["ring_capacity"], ring_cooling=th["ring_cooling"],
                cone_capacity=th["cone_capacity"], cone_cooling=th["cone_cooling"])


_DEFAULT = {}


def two_inertia_cone_phase(friction: FrictionLaw = constant_friction) -> TwoInertiaConePhase:
    """The two-inertia model for ``friction``, one instance per law (so its compiled solver is reused)."""
    if friction is general_friction:
        return GENERAL_MODEL
    key = id(friction)
    model = _DEFAULT.get(key)
    if model is None or model.friction is not friction:
        model = _DEFAULT[key] = TwoInertiaConePhase(friction)
    return model


#: The model of every built-in law (synchrosim.models.friction.general_friction): its functions are this
#: module's globals, so its kernel is compiled once and kept on disk.
GENERAL_MODEL = TwoInertiaConePhase(general_friction, _export="general")
