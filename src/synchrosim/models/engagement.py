"""The whole engagement of a baulk-ring synchronizer: sleeve travel, pre-synchronization, blocking,
unblocking, free fly, the dog-tooth engagement (the second bump) and the end stop, as one hybrid model.

The two inertias are the thesis's (Eqs. 1-2, Appendix C: the gear side J_g with the engine's drag
a_g w_g + b_g, the hub side J_h with the car's drag k2 w_h^2 + k1 w_h + k0, the fork torque
tau_f = f F of Eq. 8 on the hub); the sleeve adds its axial motion. Phases (thesis Section 1.2.2) and the
model's modes:

The fork force F is the given force, or, with a position actuator (``actuator_stiffness`` k > 0), the
force of the fork's stiffness k (v_a t - x) toward the actuator's commanded travel at ``actuator_speed``
v_a, limited to [0, the given force].

1. ``travel``: the sleeve (mass m_s) moves from neutral under the fork force F, less an axial loss L and
   the detent's force F_d(x) (peak ``detent_peak_force`` at a quarter of ``detent_width``, zero at the
   notch's centre and edge, with zero slope there (or a table of up to 8 points, linear between
   them): F_d = F_p sin^2(2 pi x / w) for
   0 <= x <= w / 2, a shape with the properties Simscape's Translational Detent documents; an
   assumption, its exact curve is not published). The detent presses the ring onto the cone: the
   pre-synchronization torque is the cone torque of Eq. 4 at the force F_d. The ring turns with the gear
   until it reaches its index stop (``ring_clearance`` from its centre). At ``free_travel`` the sleeve's
   chamfers meet the ring's: an indexed ring stops the sleeve (``blocking``; the sleeve's kinetic energy
   is lost), a ring not yet indexed lets it pass (``clash``, reason ``ring_not_indexed``).
2. ``blocking``: the full fork force presses the cone: the cone torque of Eqs. 3-4 closes the gap while
   it holds the index torque of Eq. 6; if Eq. 6's blocking safety fails the sleeve turns the ring back
   and passes with the speeds apart (``clash``, ``blocking_lost``). With the sleeve stopped, this phase is
   the thesis's two-inertia cone phase exactly: the event ``sync`` gives t_sync.
3. ``unblocking``: the speeds met; the ring sticks to the gear cone (the thesis's phase 4: the cone's
   static torque exceeds the index torque whenever Eq. 6 holds) and the sleeve's chamfer turns ring and
   gear back, relative to the hub, by tan(beta) R_s^-1 per metre of travel: one constrained motion of
   the sleeve and the two inertias (effective mass m_s + J* tan(beta) / (R_s tau_I'), J* = 1 / (1/J_g +
   1/J_h), tau_I' the index torque per newton of Eq. 6), driven by F less the drag that resists the
   turn. If the index torque cannot turn the gear against the gear side's drag (Eq. 7 at the ring), the
   sleeve stops: ``hang_up``, ``stopped_at_ring``. After ``ring_chamfer_depth`` the ring is out of the way.
4. ``free_fly``: the sleeve travels ``free_fly_travel`` to the dog teeth; no cone torque: the drags
   re-open the speed gap.
5. ``dog``, ``slide_upper``, ``slide_lower``: the tooth tip in the plane of the dog-tooth gap it meets
   (:mod:`synchrosim.models.dogs`: impacts with restitution, sliding on the chamfers), the tangential
   motion that of the relative angle of gear and hub (effective mass J* / R_d^2). The gap met follows
   from the relative angle: ``dog_angle0`` (the angle of the gear's gap to the sleeve's tooth at the
   start, given or drawn at random) plus the integral of the speed gap. A tip that stops on a chamfer is
   a ``hang_up`` (``stopped_at_dogs``); at ``dog_mesh_position`` it has meshed: gear and hub lock
   (a plastic impact: the residual slip's energy is lost).
6. ``engaging``: the sleeve travels ``end_travel`` to its end stop: ``engaged`` (``end_stop_reached``).

The cone's friction coefficient is one of the built-in friction laws (:func:`synchrosim.models.friction.
mu_terms`: constant by default, the thesis's) of the sliding speed at the mean cone radius, the cone's
pressure under the force pressing it (the detent's in phase 1, the fork's in phase 2) and the ring's
temperature, held at its start value over the engagement (tens of milliseconds: the bulk warms by a
few kelvin at most; the cone phase's model carries the temperatures).

A run still going at the horizon is ``not_engaged_within_horizon``. The state ``phase`` (1-6) and
``contact`` (+1 upper flank, -1 lower, 0 none) let the outputs name the phase's torques and forces.
Energies: the fork's axial work, the cone heat, the fork loss, the two drags' energies, the axial loss,
the chamfer friction, the impact losses and the detent's potential energy; ``energy_residual`` is the
fork's work and the change of the kinetic energies less all of them (0 to rounding: the balance closes).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..params.friction_laws import GENERAL_ORDER, LAW_DEFAULTS, LAW_FIELDS
from .base import Event, Mode, Model, Output, Parameter, State
from .dogs import MAX_BOUNCES, flank_frame_sc, flank_impact, slide_accel
from .friction import mu_terms
from .two_inertia import BASE_PARAMETERS

__all__ = ["Engagement", "engagement_model", "ENGAGEMENT_PARAMETERS", "PHASE_NAMES"]

#: The phases, by the value of the state ``phase``.
PHASE_NAMES = {1: "travel", 2: "blocking", 3: "unblocking", 4: "free_fly", 5: "dog_engagement", 6: "engaging"}

ENGAGEMENT_PARAMETERS = BASE_PARAMETERS + (
    Parameter("mu_cone", "-", "cone friction coefficient (constant)"),
    Parameter("sleeve_mass", "kg", "sleeve (and fork) mass moving axially"),
    Parameter("axial_loss", "N", "force lost on the sleeve's axial motion"),
    Parameter("detent_peak_force", "N", "detent peak force"),
    Parameter("detent_width", "m", "detent notch width (the force acts over half of it)"),
    Parameter("ring_clearance", "rad", "ring rotation from its centre to the index stop"),
    Parameter("ring_angle0", "rad", "ring angle at the start, from its centre, toward the gap's sign"),
    Parameter("index_torque_per_force", "m", "Eq. 6: R_s (1 - mu_s tan beta) / (tan beta + mu_s)"),
    Parameter("chamfer_tan", "-", "tan(beta_s), the ring chamfer's flank angle from the axis"),
    Parameter("chamfer_radius", "m", "R_s, radius of the chamfer contact"),
    Parameter("chamfer_mu", "-", "friction coefficient of the chamfer flanks mu_s"),
    Parameter("free_travel", "m", "sleeve travel from neutral to the ring chamfers"),
    Parameter("ring_chamfer_depth", "m", "axial travel along the ring chamfers to clear the ring"),
    Parameter("free_fly_travel", "m", "travel from the cleared ring to the dog teeth's tips"),
    Parameter("dog_radius", "m", "radius of the dog teeth R_d"),
    Parameter("dog_half_width", "m", "half the tangential width of a dog gap's mouth (half a pitch)"),
    Parameter("dog_chamfer_angle", "rad", "dog chamfer angle from the axis"),
    Parameter("dog_mesh_position", "m", "position, from the chamfers' apex, at which the tooth has meshed (< 0)"),
    Parameter("restitution", "-", "coefficient of restitution of the dog chamfer impacts"),
    Parameter("slide_speed", "m/s", "normal approach speed below which a dog contact slides"),
    Parameter("dog_flank_mu", "-", "friction coefficient of the dog chamfers while sliding"),
    Parameter("dog_angle0", "rad", "angle of the gear's dog gap to the sleeve's tooth at the start"),
    Parameter("end_travel", "m", "travel from meshed to the sleeve's end stop"),
    Parameter("actuator_stiffness", "N/m", "fork stiffness of a position actuator (0: the fork force is given)"),
    Parameter("actuator_speed", "m/s", "speed of the position actuator's commanded travel"),
    Parameter("actuator_damping_ratio", "-", "damping ratio of the fork's stiffness with the sleeve's mass"),
    Parameter("detent_table_points", "-", "points of the detent's force table (0: peak force and width)"),
    Parameter("fork_force_max", "N", "the largest fork force of the run's profile (the detent's hang-up test; "
                                     "0: the force at each instant)"),
) + tuple(Parameter(f"detent_x{k}", "m", f"detent table: travel of point {k}") for k in range(8)) \
  + tuple(Parameter(f"detent_f{k}", "N", f"detent table: force against the travel at point {k}") for k in range(8)) \
  + (Parameter("dog_chamfer_tan", "-", "tan of dog_chamfer_angle", derived=True),
     Parameter("dog_chamfer_sin", "-", "sin of dog_chamfer_angle", derived=True),
     Parameter("dog_chamfer_cos", "-", "cos of dog_chamfer_angle", derived=True),
     Parameter("dog_apex", "m", "sleeve travel at which the tooth's tip is at the dog chamfers' apex", derived=True),
     Parameter("chamfer_cos", "-", "cos(beta_s) of the ring chamfer", derived=True),
     Parameter("chamfer_sin", "-", "sin(beta_s) of the ring chamfer", derived=True)) \
  + tuple(Parameter(k, LAW_FIELDS[k].si_unit or "-", "friction law: " + LAW_FIELDS[k].doc) for k in GENERAL_ORDER) \
  + (Parameter("sliding_radius", "m", "mean cone radius R_m: sliding speed = |w_g - w_h| R_m"),
     Parameter("pressure_per_force", "1/m^2", "cone normal pressure per newton pressing it, "
                                              "1 / (sin alpha_c pi D_m b) (NaN: the cone width is unknown)"),
     Parameter("ring_temperature", "degC", "ring temperature the friction law sees (held over the engagement)"))
#: Points of a detent force table at most.
DETENT_TABLE_MAX = 8
(G0, WH0, SGN, JG, AG, BG, JH, K2, K1, K0, LEVER, FPF, NPF, AREA, MU, MS, LOSS, DPK, DW, RC, R0, ITPF, TANB, RS,
 MUS, FREE, DEPTH, FLY, RD, HALF, THETA, PMESH, REST, VSLIDE, MUD, PSI0, ENDT, KACT, VACT, ZACT, DTN, FMAX) = \
    range(len(ENGAGEMENT_PARAMETERS) - 34)   # less the detent table (16), the derived (6), the law's (12)
DTX = FMAX + 1            # the detent table's travels [m], then its forces [N]
DTF = FMAX + 9
# derived (computed from the others by _derive before every solve)
DTAN, DSIN, DCOS, APEX, CB, SB = range(DTF + 8, DTF + 14)
# the friction law's coefficients after mu_cone (synchrosim.params.friction_laws.GENERAL_ORDER), the contact
(LMS, LVS, LA, LVR, LVF, LCP, LPR, LCT, LTR, SRAD, PPFC, TRING) = range(SB + 1, SB + 13)

#: Absolute tolerance of the energy states [J]: far below the energy balance's 1e-9 of a shift's joules;
#: it keeps the error control from chasing the relative accuracy of energies that start at 0.
ENERGY_ATOL = 1e-12

_STATE_LIST = (
    ("x", "m", "sleeve travel from neutral", 1e-15, None),
    ("v", "m/s", "sleeve speed", 1e-13, None),
    ("dw_gear", "rad/s", "gear speed change w_g - w_g0", None, "gap0"),
    ("dw_hub", "rad/s", "hub speed change w_h - w_h0", None, "gap0"),
    ("psi", "rad", "angle of the gear's dog gap to the sleeve's tooth", 1e-14, None),
    ("ring", "rad", "ring angle from its centre (relative to the hub)", 1e-14, None),
    ("indexed", "-", "1 once the ring is at its index stop", 0.0, None),
    ("phase", "-", "phase 1-6 (PHASE_NAMES)", 0.0, None),
    ("contact", "-", "dog flank in sliding contact: +1 upper, -1 lower, 0 none", 0.0, None),
    ("fork_work", "J", "axial work of the fork, int F v dt", ENERGY_ATOL, None),
    ("cone_friction_energy", "J", "cone heat, int tau_s (w_g - w_h) dt", ENERGY_ATOL, None),
    ("fork_loss_energy", "J", "fork loss, int tau_f w_h dt", ENERGY_ATOL, None),
    ("engine_drag_energy", "J", "Eq. 18, int tau_D,g w_g dt", ENERGY_ATOL, None),
    ("car_drag_energy", "J", "Eq. 19, int tau_D,h w_h dt", ENERGY_ATOL, None),
    ("axial_loss_energy", "J", "int L v dt", ENERGY_ATOL, None),
    ("chamfer_friction_energy", "J", "friction on the ring and dog chamfers", ENERGY_ATOL, None),
    ("impact_loss_energy", "J", "kinetic energy lost at the ring stop, dog impacts and the mesh lock", ENERGY_ATOL, None),
    ("dog_impulse", "N s", "normal impulse on the dog chamfers (impacts and sliding)", 1e-12, None),
    ("bounces", "-", "impacts in a row on one dog flank (+ upper, - lower)", 0.0, None),
    ("detent_points", "-", "kinks of the detent's force passed (the solver's steps end at each)", 0.0, None),
)
(X, V, DG, DH, PSI, RING, IDX, PH, CT, WF, EC, EF, EDG, EDH, EAX, EFL, EIM, IMP, NB, DP) = range(len(_STATE_LIST))


_STATES = tuple(State(n, u, lab, scale=sc, atol=at, energy=(u == "J")) for n, u, lab, at, sc in _STATE_LIST)


# ------------------------------------------------------------------ pieces

@njit
def _fork(t, y, p, force):
    """The fork force on the sleeve [N]: the given force, or with a position actuator (stiffness k > 0)
    k (v_a t - x) + c (v_a - v), the actuator's commanded travel less the sleeve's through the fork's
    stiffness and damping (c = 2 zeta sqrt(k m_s)), between 0 and the given force (the actuator's
    force limit)."""
    k = p[KACT]
    if k <= 0.0:
        return force
    c = 2.0 * p[ZACT] * math.sqrt(k * p[MS])
    return min(force, max(k * (p[VACT] * t - y[X]) + c * (p[VACT] - y[V]), 0.0))


@njit
def _mu(p, gap, pressing):
    """The cone's friction coefficient (the built-in laws, synchrosim.models.friction.mu_terms) at the speed
    gap [rad/s] with ``pressing`` [N] on the cone, at the ring temperature of the run. [-]"""
    return mu_terms(p[MU], p[LMS], p[LVS], p[LA], p[LVR], p[LVF], p[LCP], p[LPR], p[LCT], p[LTR],
                    abs(gap) * p[SRAD], p[PPFC] * pressing, p[TRING])


@njit
def _speeds(y, p):
    wg = p[WH0] + p[G0] + y[DG]
    wh = p[WH0] + y[DH]
    return wg, wh, p[G0] + (y[DG] - y[DH])


@njit
def _drags(wg, wh, p, force):
    return p[AG] * wg + p[BG], (p[K2] * wh + p[K1]) * wh + p[K0], p[FPF] * force


@njit
def _detent(x, p):
    """Detent force against the travel [N]: the table's, linear between its points and zero outside
    them, or the peak-and-width shape (zero outside 0 <= x <= w / 2)."""
    n = int(p[DTN])
    if n >= 2:
        if x <= p[DTX] or x >= p[DTX + n - 1]:
            return 0.0
        for k in range(n - 1):
            if x <= p[DTX + k + 1]:
                x0 = p[DTX + k]
                u = (x - x0) / (p[DTX + k + 1] - x0)
                return p[DTF + k] + u * (p[DTF + k + 1] - p[DTF + k])
        return 0.0
    w = p[DW]
    if w <= 0.0 or x <= 0.0 or x >= 0.5 * w:
        return 0.0
    s = math.sin(2.0 * math.pi * x / w)          # (1 - cos 2u) / 2 = sin^2 u: no cancellation near x = 0
    return p[DPK] * s * s


@njit
def _detent_kink(k, p):
    """Travel of the detent force's k-th kink [m] (its table's points, or the end of the shape at w / 2);
    inf past the last."""
    n = int(p[DTN])
    if n >= 2:
        return p[DTX + k] if k < n else math.inf
    return 0.5 * p[DW] if k == 0 and p[DW] > 0.0 else math.inf


@njit
def _g_detent_kink(t, y, p, force):
    b = _detent_kink(int(y[DP]), p)
    return b - y[X] if b < math.inf else 1.0


@njit
def _r_detent_kink(t, y, p, force, y_new):
    _copy(y, y_new)
    y_new[DP] = y[DP] + 1.0


@njit
def _detent_energy(x, p):
    """Potential energy stored by the detent at travel x [J] (the integral of _detent)."""
    n = int(p[DTN])
    if n >= 2:
        e = 0.0
        for k in range(n - 1):
            x0 = p[DTX + k]
            x1 = p[DTX + k + 1]
            if x <= x0:
                break
            xe = min(x, x1)
            f0 = p[DTF + k]
            fe = f0 + (xe - x0) / (x1 - x0) * (p[DTF + k + 1] - f0)
            e += 0.5 * (f0 + fe) * (xe - x0)
        return e
    w = p[DW]
    if w <= 0.0 or x <= 0.0:
        return 0.0
    xe = min(x, 0.5 * w)
    return 0.5 * p[DPK] * (xe - w / (4.0 * math.pi) * math.sin(4.0 * math.pi * xe / w))


@njit
def _axial(y, p, force, fd):
    """Sleeve acceleration under F, the detent force fd and the axial loss L (Coulomb: a sleeve at rest
    moves only if |F - fd| exceeds L)."""
    drive = force - fd
    v = y[V]
    if v > 0.0:
        return (drive - p[LOSS]) / p[MS]
    if v < 0.0:
        return (drive + p[LOSS]) / p[MS]
    if drive > p[LOSS]:
        return (drive - p[LOSS]) / p[MS]
    if drive < -p[LOSS]:
        return (drive + p[LOSS]) / p[MS]
    return 0.0


@njit
def _jstar(p):
    return 1.0 / (1.0 / p[JG] + 1.0 / p[JH])


@njit
def _common(y, p, force, dydt, ts, tc, fd):
    """Speeds with the cone torque ts (signed as in the two-inertia model) and a torque tc turning the
    gear relative to the hub (+ on the gear, - on the hub); energies; sleeve with detent force fd."""
    wg, wh, gap = _speeds(y, p)
    tdg, tdh, tf = _drags(wg, wh, p, force)
    dydt[DG] = (-ts + tc - tdg) / p[JG]
    dydt[DH] = (ts - tc - tf - tdh) / p[JH]
    dydt[PSI] = gap
    dydt[RING] = 0.0
    dydt[IDX] = 0.0
    dydt[PH] = 0.0
    dydt[CT] = 0.0
    dydt[WF] = force * y[V]
    dydt[EC] = ts * gap
    dydt[EF] = tf * wh
    dydt[EDG] = tdg * wg
    dydt[EDH] = tdh * wh
    dydt[EAX] = p[LOSS] * abs(y[V]) if y[V] != 0.0 else 0.0
    dydt[EFL] = 0.0
    dydt[EIM] = 0.0
    dydt[IMP] = 0.0
    dydt[NB] = 0.0
    dydt[DP] = 0.0


# ------------------------------------------------------------------ phase 1: travel

@njit
def _presync(y, p, fd):
    """The pre-synchronization torque: the detent presses the ring on the cone; a ring not yet at its
    index stop turns with the gear (no slip, no torque)."""
    if y[IDX] == 0.0:
        return 0.0
    wg, wh, gap = _speeds(y, p)
    # the cone torque at the detent's force, closing the gap (regularized within 1e-3 rad/s of zero)
    return p[LEVER] * _mu(p, gap, fd) * fd * math.tanh(p[SGN] * gap / 1e-3)


@njit
def _travel(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    fd = _detent(y[X], p)
    _common(y, p, force, dydt, _presync(y, p, fd), 0.0, fd)
    dydt[X] = y[V]
    dydt[V] = _axial(y, p, force, fd)
    if y[IDX] == 0.0:
        dydt[RING] = p[G0] + (y[DG] - y[DH])


@njit
def _g_indexed(t, y, p, force):
    return p[RC] - p[SGN] * y[RING] if y[IDX] == 0.0 else 1.0


@njit
def _r_indexed(t, y, p, force, y_new):
    _copy(y, y_new)
    y_new[IDX] = 1.0
    y_new[RING] = p[SGN] * p[RC]


@njit
def _g_ring_contact(t, y, p, force):
    return p[FREE] - y[X] if y[IDX] == 1.0 else 1.0


@njit
def _g_ring_passed(t, y, p, force):
    return p[FREE] - y[X] if y[IDX] == 0.0 else 1.0


@njit
def _r_ring_contact(t, y, p, force, y_new):
    _copy(y, y_new)
    y_new[X] = p[FREE]
    y_new[EIM] = y[EIM] + 0.5 * p[MS] * y[V] * y[V]
    y_new[V] = 0.0
    y_new[PH] = 2.0


@njit
def _g_detent_holds(t, y, p, force):
    """The sleeve stops in the detent: its speed falls to 0 where the fork force cannot move it on (a
    sleeve still at neutral has not started: a force that rises from 0 moves it later). With a position
    actuator, or a force that rises later, the force that counts is the profile's largest
    (``fork_force_max``): a sleeve that pauses is pushed on later."""
    if y[X] <= 0.0 and y[V] <= 0.0:
        return 1.0
    # the largest force still to come (a ramp or a table rises later): the profile's maximum
    limit = p[FMAX] if p[FMAX] > 0.0 else force
    return max(y[V], limit - _detent(y[X], p) - p[LOSS])


@njit
def _copy(y, y_new):
    for j in range(y.shape[0]):
        y_new[j] = y[j]


# ------------------------------------------------------------------ phase 2: blocking

@njit
def _blocking(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    _common(y, p, force, dydt, p[LEVER] * _mu(p, p[G0] + (y[DG] - y[DH]), force) * force, 0.0, 0.0)
    dydt[X] = 0.0
    dydt[V] = 0.0


@njit
def _g_sync(t, y, p, force):
    return p[SGN] * (p[G0] + (y[DG] - y[DH]))


@njit
def _r_sync(t, y, p, force, y_new):
    _copy(y, y_new)
    y_new[PH] = 3.0


@njit
def _g_blocking_lost(t, y, p, force):
    """Eq. 6's margin per newton of fork force: cone torque less index torque (<= 0: blocking fails), at the
    friction law's mu of the moment."""
    return abs(p[LEVER]) * _mu(p, p[G0] + (y[DG] - y[DH]), _fork(t, y, p, force)) - p[ITPF]


# ------------------------------------------------------------------ phase 3: unblocking

@njit
def _unblock_terms(y, p, force):
    """(sleeve acceleration, axial contact force F_a, the drive numerator) of the constrained motion."""
    wg, wh, gap = _speeds(y, p)
    tdg, tdh, tf = _drags(wg, wh, p, force)
    q = -p[SGN]
    js = _jstar(p)
    d = q * (-tdg / p[JG] + (tf + tdh) / p[JH])       # relative acceleration the drags give, along the turn
    loss = p[LOSS] if y[V] > 0.0 else 0.0
    num = force - p[LOSS] + js * d / p[ITPF]
    meff = p[MS] + js * p[TANB] / (p[RS] * p[ITPF])
    a = (force - loss + js * d / p[ITPF]) / meff
    if y[V] <= 0.0 and num <= 0.0:
        a = 0.0
    fa = js * (p[TANB] / p[RS] * a - d) / p[ITPF]
    return a, fa, num


@njit
def _unblocking(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    a, fa, num = _unblock_terms(y, p, force)
    tc = -p[SGN] * p[ITPF] * fa
    _common(y, p, force, dydt, 0.0, tc, 0.0)
    dydt[X] = y[V]
    dydt[V] = a
    # the chamfer's friction: mu_s N times the sliding speed v / cos(beta), N = F_a / (sin b + mu_s cos b)
    cb = p[CB]
    sb = p[SB]
    dydt[EFL] = p[MUS] * max(fa, 0.0) / (sb + p[MUS] * cb) * abs(y[V]) / cb


@njit
def _g_ring_cleared(t, y, p, force):
    return p[FREE] + p[DEPTH] - y[X]


@njit
def _r_free_fly(t, y, p, force, y_new):
    _copy(y, y_new)
    y_new[PH] = 4.0
    y_new[CT] = 0.0


@njit
def _g_stopped_at_ring(t, y, p, force):
    force = _fork(t, y, p, force)
    a, fa, num = _unblock_terms(y, p, force)
    return max(y[V], num)


@njit
def _g_ring_released(t, y, p, force):
    force = _fork(t, y, p, force)
    a, fa, num = _unblock_terms(y, p, force)
    return fa if y[V] > 0.0 or num > 0.0 else 1.0


# ------------------------------------------------------------------ phase 4: free fly

@njit
def _free_fly(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    _common(y, p, force, dydt, 0.0, 0.0, 0.0)
    dydt[X] = y[V]
    dydt[V] = _axial(y, p, force, 0.0)


@njit
def _mouth(p):
    return p[FREE] + p[DEPTH] + p[FLY]


@njit
def _apex(p):
    return p[APEX]


@njit
def _g_dog_contact(t, y, p, force):
    return _mouth(p) - y[X]


@njit
def _r_dog_contact(t, y, p, force, y_new):
    """The tip meets the gap it is in front of: psi wrapped to (-half pitch, half pitch]."""
    _copy(y, y_new)
    pitch = 2.0 * p[HALF] / p[RD]
    ps = y[PSI] - pitch * math.floor(y[PSI] / pitch + 0.5)
    y_new[PSI] = ps
    y_new[PH] = 5.0
    y_new[CT] = 0.0
    y_new[NB] = 0.0


# ------------------------------------------------------------------ phase 5: the dog teeth

@njit
def _tip(y, p):
    """(px, y_t, vx, vy) of the tip in the gap's plane."""
    wg, wh, gap = _speeds(y, p)
    return y[X] - _apex(p), p[RD] * y[PSI], y[V], p[RD] * gap


@njit
def _free_gap_accel(y, p, force):
    wg, wh, gap = _speeds(y, p)
    tdg, tdh, tf = _drags(wg, wh, p, force)
    return -tdg / p[JG] + (tf + tdh) / p[JH]


@njit
def _dog(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    _free_fly(t, y, p, force, dydt)


@njit
def _slide_terms(y, p, force, upper):
    px, yt, vx, vy = _tip(y, p)
    nx, ny, tx, ty = flank_frame_sc(p[DSIN], p[DCOS], upper)
    vt = tx * vx + ty * vy
    sgn = 1.0 if vt > 0.0 else (-1.0 if vt < 0.0 else 0.0)
    my = _jstar(p) / (p[RD] * p[RD])
    ax = _axial(y, p, force, 0.0)                   # the axial loss against the sleeve's motion
    ay = p[RD] * _free_gap_accel(y, p, force)
    axx, ayy, lam = slide_accel(ax, ay, p[MS], my, nx, ny, tx, ty, p[MUD], sgn)
    fy = lam * (ny - p[MUD] * sgn * ty)            # tangential contact force on the relative coordinate
    return axx, lam, fy, vt, nx - p[MUD] * sgn * tx


@njit
def _slide(y, p, force, dydt, upper):
    axx, lam, fy, vt, fxn = _slide_terms(y, p, force, upper)
    _common(y, p, force, dydt, 0.0, fy * p[RD], 0.0)
    dydt[X] = y[V]
    dydt[V] = axx
    dydt[EFL] = p[MUD] * max(lam, 0.0) * abs(vt)
    dydt[IMP] = max(lam, 0.0)


@njit
def _slide_upper(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    _slide(y, p, force, dydt, True)


@njit
def _slide_lower(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    _slide(y, p, force, dydt, False)


@njit
def _flank_gap(y, p, upper):
    px, yt, vx, vy = _tip(y, p)
    return -p[DTAN] * px - yt if upper else -p[DTAN] * px + yt


@njit
def _approach(y, p, upper):
    px, yt, vx, vy = _tip(y, p)
    nx, ny, tx, ty = flank_frame_sc(p[DSIN], p[DCOS], upper)
    return -(nx * vx + ny * vy)            # > 0: moving into the flank


@njit
def _bounces(y, p, upper):
    """Whether a contact on this flank now is an impact (else the tip lands and slides)."""
    run = y[NB] if upper else -y[NB]
    return _approach(y, p, upper) >= p[VSLIDE] and run < MAX_BOUNCES


@njit
def _g_upper_impact(t, y, p, force):
    return _flank_gap(y, p, True) if _bounces(y, p, True) else 1.0


@njit
def _g_lower_impact(t, y, p, force):
    return _flank_gap(y, p, False) if _bounces(y, p, False) else 1.0


@njit
def _g_upper_land(t, y, p, force):
    return _flank_gap(y, p, True) if not _bounces(y, p, True) else 1.0


@njit
def _g_lower_land(t, y, p, force):
    return _flank_gap(y, p, False) if not _bounces(y, p, False) else 1.0


@njit
def _impact(y, p, y_new, upper, e):
    """The impact law of :func:`synchrosim.models.dogs.flank_impact` on the sleeve and the two inertias."""
    _copy(y, y_new)
    px, yt, vx, vy = _tip(y, p)
    nx, ny, tx, ty = flank_frame_sc(p[DSIN], p[DCOS], upper)
    js = _jstar(p)
    if nx * vx + ny * vy >= 0.0:
        vx2, vy2, P = vx, vy, 0.0                   # not moving into the flank: no impulse (it cannot pull)
    else:
        vx2, vy2, P = flank_impact(vx, vy, p[MS], js / (p[RD] * p[RD]), nx, ny, e)
    # on the flank exactly, a hair inside (rounding left the guard of either sign): the next contact is
    # a crossing from inside
    line = -p[DTAN] * px
    y_new[PSI] = (line if upper else -line) / p[RD] * (1.0 - 1e-13)
    dgap = (vy2 - vy) / p[RD]
    y_new[V] = vx2
    y_new[DG] = y[DG] + js * dgap / p[JG]
    y_new[DH] = y[DH] - js * dgap / p[JH]
    wg, wh, gap = _speeds(y, p)
    wg2, wh2, gap2 = _speeds(y_new, p)
    y_new[EIM] = y[EIM] + 0.5 * p[MS] * (vx * vx - vx2 * vx2) + 0.5 * p[JG] * (wg * wg - wg2 * wg2) \
        + 0.5 * p[JH] * (wh * wh - wh2 * wh2)
    y_new[IMP] = y[IMP] + P


@njit
def _r_upper_impact(t, y, p, force, y_new):
    _impact(y, p, y_new, True, p[REST])
    y_new[NB] = y[NB] + 1.0 if y[NB] > 0.0 else 1.0


@njit
def _r_lower_impact(t, y, p, force, y_new):
    _impact(y, p, y_new, False, p[REST])
    y_new[NB] = y[NB] - 1.0 if y[NB] < 0.0 else -1.0


@njit
def _landed(y_new, p, upper):
    """contact = +-1 sliding toward the apex, +-2 landed moving away from it (a stop is looked for only
    once it turns toward the apex)."""
    px, yt, vx, vy = _tip(y_new, p)
    nx, ny, tx, ty = flank_frame_sc(p[DSIN], p[DCOS], upper)
    side = 1.0 if upper else -1.0
    y_new[CT] = side if tx * vx + ty * vy >= 0.0 else 2.0 * side
    y_new[NB] = 0.0


@njit
def _r_upper_land(t, y, p, force, y_new):
    _impact(y, p, y_new, True, 0.0)
    _landed(y_new, p, True)


@njit
def _r_lower_land(t, y, p, force, y_new):
    _impact(y, p, y_new, False, 0.0)
    _landed(y_new, p, False)


@njit
def _g_mesh(t, y, p, force):
    return (y[X] - _apex(p)) - p[PMESH]


@njit
def _r_mesh(t, y, p, force, y_new):
    """Meshed: gear and hub lock (a plastic impact conserving their angular momentum)."""
    _copy(y, y_new)
    wg, wh, gap = _speeds(y, p)
    w = (p[JG] * wg + p[JH] * wh) / (p[JG] + p[JH])
    y_new[DG] = w - p[WH0] - p[G0]
    y_new[DH] = w - p[WH0]
    y_new[EIM] = y[EIM] + 0.5 * _jstar(p) * gap * gap
    y_new[PH] = 6.0
    y_new[CT] = 0.0


@njit
def _g_backed_out(t, y, p, force):
    return y[X] - _mouth(p)


@njit
def _r_backed_out(t, y, p, force, y_new):
    """Back behind the mouth: in free fly, a hair (1e-12 of the mouth's travel) behind it, so that the
    free fly's dog contact waits for the tip to come back rather than firing again at once."""
    _copy(y, y_new)
    y_new[X] = _mouth(p) * (1.0 - 1e-12)
    y_new[PH] = 4.0
    y_new[CT] = 0.0
    y_new[NB] = 0.0


@njit
def _g_lift_upper(t, y, p, force):
    force = _fork(t, y, p, force)
    return _slide_terms(y, p, force, True)[1]


@njit
def _g_lift_lower(t, y, p, force):
    force = _fork(t, y, p, force)
    return _slide_terms(y, p, force, False)[1]


@njit
def _r_lift(t, y, p, force, y_new):
    _copy(y, y_new)
    y_new[CT] = 0.0
    y_new[NB] = 0.0


@njit
def _g_stick_upper(t, y, p, force):
    force = _fork(t, y, p, force)
    return _slide_terms(y, p, force, True)[3] if abs(y[CT]) == 1.0 else 1.0


@njit
def _g_stick_lower(t, y, p, force):
    force = _fork(t, y, p, force)
    return _slide_terms(y, p, force, False)[3] if abs(y[CT]) == 1.0 else 1.0


@njit
def _slides_in(y, p, force, upper):
    """Whether a tip at rest on the flank would slide toward the apex: its acceleration along the flank
    with the friction opposing that motion is positive (else the friction holds it: it sticks)."""
    px, yt, vx, vy = _tip(y, p)
    nx, ny, tx, ty = flank_frame_sc(p[DSIN], p[DCOS], upper)
    my = _jstar(p) / (p[RD] * p[RD])
    ax = (force - p[LOSS]) / p[MS]
    ay = p[RD] * _free_gap_accel(y, p, force)
    axx, ayy, lam = slide_accel(ax, ay, p[MS], my, nx, ny, tx, ty, p[MUD], 1.0)
    return tx * axx + ty * ayy > 0.0


@njit
def _landed_out_vt(y, p, force, upper, slides):
    """The sliding speed toward the apex of a tip that landed moving away from it, when the flank's
    friction lets it slide on toward the apex (``slides``) or holds it at rest (not ``slides``);
    -1 otherwise (the guard disarmed)."""
    if abs(y[CT]) == 2.0 and _slides_in(y, p, force, upper) == slides:
        return _slide_terms(y, p, force, upper)[3]
    return -1.0


@njit
def _g_turn_in_upper(t, y, p, force):
    """A tip that landed moving away from the apex turns toward it and slides on ..."""
    return _landed_out_vt(y, p, _fork(t, y, p, force), True, True)


@njit
def _g_turn_in_lower(t, y, p, force):
    return _landed_out_vt(y, p, _fork(t, y, p, force), False, True)


@njit
def _g_held_upper(t, y, p, force):
    """... or, where the flank's friction holds it at rest, it stops there: a hang-up."""
    return _landed_out_vt(y, p, _fork(t, y, p, force), True, False)


@njit
def _g_held_lower(t, y, p, force):
    return _landed_out_vt(y, p, _fork(t, y, p, force), False, False)


@njit
def _r_turn_in(t, y, p, force, y_new):
    _copy(y, y_new)
    y_new[CT] = 1.0 if y[CT] > 0.0 else -1.0


# ------------------------------------------------------------------ phase 6: to the end stop

@njit
def _engaging(t, y, p, force, dydt):
    force = _fork(t, y, p, force)
    wg, wh, gap = _speeds(y, p)
    tdg, tdh, tf = _drags(wg, wh, p, force)
    _common(y, p, force, dydt, 0.0, 0.0, 0.0)
    acc = (-tdg - tf - tdh) / (p[JG] + p[JH])       # locked: one inertia
    dydt[DG] = acc
    dydt[DH] = acc
    dydt[X] = y[V]
    dydt[V] = _axial(y, p, force, 0.0)


@njit
def _g_end_stop(t, y, p, force):
    return _apex(p) + p[PMESH] + p[ENDT] - y[X]


# ------------------------------------------------------------------ set-up, checks, outputs

@njit
def _initial(p, y):
    for j in range(y.shape[0]):
        y[j] = 0.0
    y[PSI] = p[PSI0]
    y[RING] = p[SGN] * p[R0]        # ring_angle0 is counted toward the gap's sign (the side it indexes to)
    y[PH] = 1.0
    if p[R0] >= p[RC]:
        y[IDX] = 1.0
        y[RING] = p[SGN] * p[RC]


@njit
def _valid(p):
    for k in range(p.shape[0]):
        if k != AREA and k != PPFC and not (p[k] == p[k] and abs(p[k]) != math.inf):
            return False
    return (p[JG] > 0.0 and p[JH] > 0.0 and p[WH0] > 0.0 and p[WH0] + p[G0] > 0.0
            and (p[SGN] == 1.0 or p[SGN] == -1.0) and p[MU] > 0.0 and p[MS] > 0.0 and p[LOSS] >= 0.0
            and p[LMS] >= 0.0 and p[SRAD] > 0.0 and (p[LMS] == p[MU] or p[LVS] > 0.0)
            and (p[LA] == 0.0 or (p[LVR] > 0.0 and p[LVF] > 0.0))
            and p[DPK] >= 0.0 and p[DW] >= 0.0 and p[RC] >= 0.0 and abs(p[R0]) <= p[RC] and p[ITPF] > 0.0
            and p[TANB] > 0.0 and p[RS] > 0.0 and p[MUS] >= 0.0 and p[FREE] >= 0.0 and p[DEPTH] > 0.0
            and p[FLY] >= 0.0 and p[RD] > 0.0 and p[HALF] > 0.0 and 0.0 < p[THETA] < 0.5 * math.pi
            and p[PMESH] < 0.0 and -p[PMESH] < p[HALF] / math.tan(p[THETA]) and 0.0 <= p[REST] <= 1.0
            and p[VSLIDE] >= 0.0 and p[MUD] >= 0.0 and p[ENDT] >= 0.0 and p[KACT] >= 0.0
            and (p[KACT] == 0.0 or p[VACT] > 0.0) and p[ZACT] >= 0.0 and _table_ok(p))


@njit
def _table_ok(p):
    n = p[DTN]
    if not (n == 0.0 or (n >= 2.0 and n <= 8.0 and n == int(n))):
        return False
    for k in range(int(n) - 1):
        if not p[DTX + k + 1] > p[DTX + k]:
            return False
    return True


@njit
def o_omega_gear(t, y, p, force):
    return p[WH0] + p[G0] + y[DG]


@njit
def o_omega_hub(t, y, p, force):
    return p[WH0] + y[DH]


@njit
def o_gap(t, y, p, force):
    return p[G0] + (y[DG] - y[DH])


@njit
def o_fork_force(t, y, p, force):
    force = _fork(t, y, p, force)
    return force


@njit
def o_detent_force(t, y, p, force):
    return _detent(y[X], p) if y[PH] == 1.0 else 0.0


@njit
def o_cone_torque(t, y, p, force):
    force = _fork(t, y, p, force)
    if y[PH] == 1.0:
        return _presync(y, p, _detent(y[X], p))
    if y[PH] == 2.0:
        return p[LEVER] * _mu(p, p[G0] + (y[DG] - y[DH]), force) * force
    return 0.0


@njit
def o_index_torque(t, y, p, force):
    force = _fork(t, y, p, force)
    if y[PH] == 2.0:
        return p[ITPF] * force
    if y[PH] == 3.0:
        return p[ITPF] * max(_unblock_terms(y, p, force)[1], 0.0)
    return 0.0


@njit
def o_contact_force(t, y, p, force):
    """Axial force of the ring or a dog chamfer on the sleeve (the bumps of the force-travel curve). [N]"""
    force = _fork(t, y, p, force)
    if y[PH] == 2.0:
        return force
    if y[PH] == 3.0:
        return max(_unblock_terms(y, p, force)[1], 0.0)
    if y[PH] == 5.0 and y[CT] != 0.0:
        axx, lam, fy, vt, fxn = _slide_terms(y, p, force, y[CT] > 0.0)
        return -lam * fxn
    return 0.0


@njit
def o_fork_torque(t, y, p, force):
    force = _fork(t, y, p, force)
    return p[FPF] * force


@njit
def o_gear_drag_torque(t, y, p, force):
    return p[AG] * (p[WH0] + p[G0] + y[DG]) + p[BG]


@njit
def o_hub_drag_torque(t, y, p, force):
    wh = p[WH0] + y[DH]
    return (p[K2] * wh + p[K1]) * wh + p[K0]


@njit
def o_detent_energy(t, y, p, force):
    return _detent_energy(y[X], p)


@njit
def o_sleeve_kinetic(t, y, p, force):
    return 0.5 * p[MS] * y[V] * y[V]


@njit
def o_engine_kinetic_change(t, y, p, force):
    return 0.5 * p[JG] * y[DG] * (2.0 * (p[WH0] + p[G0]) + y[DG])


@njit
def o_car_kinetic_change(t, y, p, force):
    return 0.5 * p[JH] * y[DH] * (2.0 * p[WH0] + y[DH])


@njit
def o_energy_dissipated(t, y, p, force):
    return y[EC] + y[EF] + y[EAX] + y[EFL] + y[EIM]


@njit
def o_energy_residual(t, y, p, force):
    """Fork work less the kinetic energy changes, the drags' energies, the losses and the detent's
    stored energy: 0 when the balance closes. [J]"""
    force = _fork(t, y, p, force)
    return (y[WF] - o_sleeve_kinetic(t, y, p, force) - o_engine_kinetic_change(t, y, p, force)
            - o_car_kinetic_change(t, y, p, force) - y[EDG] - y[EDH] - o_energy_dissipated(t, y, p, force)
            - _detent_energy(y[X], p))


_OUTPUTS = (
    Output("omega_gear", "rad/s", o_omega_gear, "gear speed w_g"),
    Output("omega_hub", "rad/s", o_omega_hub, "hub speed w_h"),
    Output("gap", "rad/s", o_gap, "speed gap w_g - w_h"),
    Output("fork_force", "N", o_fork_force, "fork force F"),
    Output("detent_force", "N", o_detent_force, "detent force against the travel"),
    Output("contact_force", "N", o_contact_force, "axial force of the ring or a dog chamfer on the sleeve"),
    Output("cone_torque", "N m", o_cone_torque, "cone friction torque tau_s (signed; pre-sync in travel)"),
    Output("index_torque", "N m", o_index_torque, "index torque of the ring chamfer (Eq. 6)"),
    Output("fork_torque", "N m", o_fork_torque, "fork friction torque tau_f (Eq. 8)"),
    Output("gear_drag_torque", "N m", o_gear_drag_torque, "tau_D,g"),
    Output("hub_drag_torque", "N m", o_hub_drag_torque, "tau_D,h"),
    Output("detent_energy", "J", o_detent_energy, "potential energy stored by the detent", energy=True),
    Output("sleeve_kinetic_energy", "J", o_sleeve_kinetic, "1/2 m_s v^2", energy=True),
    Output("engine_kinetic_change", "J", o_engine_kinetic_change, "dE_k,E", energy=True),
    Output("car_kinetic_change", "J", o_car_kinetic_change, "dE_k,C", energy=True),
    Output("energy_dissipated", "J", o_energy_dissipated, "cone heat, fork, axial, chamfer and impact losses",
           energy=True),
    Output("energy_residual", "J", o_energy_residual, "energy balance residual (0 when it closes)", energy=True),
)


class Engagement(Model):
    """The whole engagement (phases 1-6) as one hybrid model (see the module docstring)."""

    #: The solver's relative tolerance for this model. The drags' energies and the kinetic energy
    #: changes nearly cancel in the energy balance (tens of joules each in a few milliseconds); with
    #: the detent's kinks as events (a step across one was the balance's worst error) 1e-10 keeps the
    #: balance within 2.1e-11 of its terms over 6000 random rows (1e-11: 1.7e-11).
    default_rtol = 1e-10

    def __init__(self):
        def stops(where):
            # a speed reaching 0: the guards are the speed outputs themselves
            return (Event(f"gear_stop_{where}", o_omega_gear, -1, status="never_synchronizes",
                          reason="engine_stalls"),
                    Event(f"hub_stop_{where}", o_omega_hub, -1, status="never_synchronizes", reason="vehicle_stops"))

        modes = (
            Mode("travel", _travel, (
                Event("ring_indexed", _g_indexed, -1, reset=_r_indexed, immediate=True),
                Event("ring_contact", _g_ring_contact, -1, reset=_r_ring_contact, target="blocking", immediate=True),
                Event("ring_passed", _g_ring_passed, -1, status="clash", reason="ring_not_indexed", immediate=True),
                Event("detent_holds", _g_detent_holds, -1, status="hang_up", reason="detent_holds"),
                # the detent force's kinks (continuous force, discontinuous slope): a step ends at each
                Event("detent_kink", _g_detent_kink, -1, reset=_r_detent_kink, kink=True),
            ) + stops("travel")),
            Mode("blocking", _blocking, (
                Event("blocking_lost", _g_blocking_lost, -1, status="clash", reason="blocking_lost", immediate=True),
                Event("sync", _g_sync, -1, reset=_r_sync, target="unblocking", immediate=True),
            ) + stops("blocking")),
            Mode("unblocking", _unblocking, (
                Event("stopped_at_ring", _g_stopped_at_ring, -1, status="hang_up", reason="stopped_at_ring",
                      immediate=True),
                Event("ring_released", _g_ring_released, -1, reset=_r_free_fly, target="free_fly", immediate=True),
                Event("ring_cleared", _g_ring_cleared, -1, reset=_r_free_fly, target="free_fly", immediate=True),
            )),
            Mode("free_fly", _free_fly, (
                Event("dog_contact", _g_dog_contact, -1, reset=_r_dog_contact, target="dog", immediate=True),
            )),
            Mode("dog", _dog, (
                Event("mesh", _g_mesh, +1, reset=_r_mesh, target="engaging", immediate=True),
                Event("upper_impact", _g_upper_impact, -1, reset=_r_upper_impact),
                Event("lower_impact", _g_lower_impact, -1, reset=_r_lower_impact),
                Event("upper_land", _g_upper_land, -1, reset=_r_upper_land, target="slide_upper"),
                Event("lower_land", _g_lower_land, -1, reset=_r_lower_land, target="slide_lower"),
                Event("backed_out", _g_backed_out, -1, reset=_r_backed_out, target="free_fly"),
            )),
            Mode("slide_upper", _slide_upper, (
                Event("mesh_upper", _g_mesh, +1, reset=_r_mesh, target="engaging", immediate=True),
                Event("lift_off_upper", _g_lift_upper, -1, reset=_r_lift, target="dog", immediate=True),
                Event("stuck_upper", _g_stick_upper, -1, status="hang_up", reason="stopped_at_dogs"),
                Event("turn_in_upper", _g_turn_in_upper, +1, reset=_r_turn_in),
                Event("held_upper", _g_held_upper, +1, status="hang_up", reason="stopped_at_dogs"),
                Event("backed_out_upper", _g_backed_out, -1, reset=_r_backed_out, target="free_fly"),
            )),
            Mode("slide_lower", _slide_lower, (
                Event("mesh_lower", _g_mesh, +1, reset=_r_mesh, target="engaging", immediate=True),
                Event("lift_off_lower", _g_lift_lower, -1, reset=_r_lift, target="dog", immediate=True),
                Event("stuck_lower", _g_stick_lower, -1, status="hang_up", reason="stopped_at_dogs"),
                Event("turn_in_lower", _g_turn_in_lower, +1, reset=_r_turn_in),
                Event("held_lower", _g_held_lower, +1, status="hang_up", reason="stopped_at_dogs"),
                Event("backed_out_lower", _g_backed_out, -1, reset=_r_backed_out, target="free_fly"),
            )),
            Mode("engaging", _engaging, (
                Event("end_stop", _g_end_stop, -1, status="engaged", reason="end_stop_reached", immediate=True),
            )),
        )
        super().__init__("engagement", _STATES, ENGAGEMENT_PARAMETERS, modes, outputs=_OUTPUTS, initial=_initial,
                         valid=_valid, dissipated_energy="energy_dissipated", area_parameter="friction_area",
                         horizon_outcome=("not_engaged_within_horizon", "engagement_horizon"), derive=_derive,
                         description="the whole engagement, phases 1-6: travel and pre-synchronization, "
                                     "blocking, unblocking, free fly, dog teeth, end stop")


    def scenario_parameters(self, params, shift_from, shift_to, engine_speed, speed_deficit, mu_cone,
                            cone_diameter, n_cones, design=None, **overrides) -> np.ndarray:
        """The parameter array from a ParameterSet, (validated) SI scenario inputs as
        :func:`synchrosim.model.shift_coefficients` takes them, and the engagement ``design`` (a dict of
        :data:`synchrosim.params.phase_sets.ENGAGEMENT_KEYS` in SI; default the built-in file).
        ``overrides``: any engagement parameter by name (SI), e.g. ``dog_angle0`` per row."""
        from ..errors import InputError
        from ..params.phase_sets import load_engagement_design
        from .two_inertia import two_inertia_cone_phase

        d = load_engagement_design() if design is None else design
        syn = params.synchronizer
        if syn.flank_angle is None or syn.mu_flank is None:
            raise InputError("the parameter set's synchronizer has no flank_angle / mu_flank (Eq. 6): the whole "
                             "engagement needs the ring chamfer")
        ti = two_inertia_cone_phase()
        P2 = ti.scenario_parameters(params, shift_from, shift_to, engine_speed, speed_deficit, mu_cone, cone_diameter,
                                    n_cones)
        own = set(self.parameter_names)
        cols = {name: P2[:, k] for k, name in enumerate(ti.parameter_names) if name in own}
        from ..model import per_row
        from ..physics import index_torque

        rs = syn.sleeve_radius
        theta = d["dog_chamfer_angle"]
        half = math.pi * rs / d["dog_teeth"]
        cols.update(
            sleeve_mass=d["sleeve_mass"], axial_loss=d["axial_loss"], detent_peak_force=d["detent_peak_force"],
            detent_width=d["detent_width"], ring_clearance=d["ring_clearance"], ring_angle0=d["ring_angle0"],
            index_torque_per_force=per_row(index_torque(1.0, rs, syn.flank_angle, syn.mu_flank)),
            chamfer_tan=math.tan(syn.flank_angle) if np.ndim(syn.flank_angle) == 0 else np.tan(syn.flank_angle),
            chamfer_radius=rs, chamfer_mu=syn.mu_flank,
            free_travel=d["free_travel"], ring_chamfer_depth=d["ring_chamfer_depth"],
            free_fly_travel=d["free_fly_travel"], dog_radius=rs, dog_half_width=half, dog_chamfer_angle=theta,
            dog_mesh_position=-d["dog_mesh_share"] * half / math.tan(theta), restitution=d["restitution"],
            slide_speed=d["slide_speed"], dog_flank_mu=d["dog_flank_mu"], dog_angle0=d["dog_angle0"],
            end_travel=d["end_travel"], actuator_stiffness=d["actuator_stiffness"],
            actuator_speed=d["actuator_speed"], actuator_damping_ratio=d["actuator_damping_ratio"])
        cols["fork_force_max"] = 0.0
        # the friction law: the constant mu_cone unless overridden (mu_static follows mu_cone); the ring at
        # the oil's temperature of the thermal file
        for k in GENERAL_ORDER:
            cols[k] = LAW_DEFAULTS[k]
        cols["mu_static"] = cols["mu_cone"]
        from ..params.phase_sets import load_thermal

        cols["ring_temperature"] = load_thermal()["oil_temperature"]
        tx, tf = d.get("detent_table_travel"), d.get("detent_table_force")
        cols["detent_table_points"] = 0.0 if tx is None else float(len(tx))
        for k in range(DETENT_TABLE_MAX):
            cols[f"detent_x{k}"] = float(tx[k]) if tx is not None and k < len(tx) else 0.0
            cols[f"detent_f{k}"] = float(tf[k]) if tf is not None and k < len(tf) else 0.0
        for k, v in overrides.items():
            if k == "mu_static" and v is None:
                continue
            if k not in cols:
                raise InputError(f"the engagement model has no parameter {k!r}; parameters: "
                                 f"{', '.join(self.parameter_names)}")
            cols[k] = v
        return self.parameter_array(**cols)


def _each(fn, column):
    """fn (a math function) of every value of a column, computed once per distinct value."""
    u, inv = np.unique(column, return_inverse=True)
    return np.array([fn(float(v)) for v in u])[inv.ravel()]


def _derive(P):
    """The derived parameters of a (n, parameters) array, in place: the dog chamfer angle's tan, sin and
    cos, the travel at the chamfers' apex, and the ring chamfer's cos and sin (constants the model's
    functions would otherwise recompute at every call; the same IEEE operations as computing them there)."""
    theta = P[:, THETA]
    P[:, DTAN] = _each(math.tan, theta)
    P[:, DSIN] = _each(math.sin, theta)
    P[:, DCOS] = _each(math.cos, theta)
    P[:, APEX] = (P[:, FREE] + P[:, DEPTH] + P[:, FLY]) + P[:, HALF] / P[:, DTAN]
    P[:, CB] = 1.0 / np.sqrt(1.0 + P[:, TANB] * P[:, TANB])
    P[:, SB] = P[:, TANB] * P[:, CB]


_MODEL = []


def engagement_model() -> Engagement:
    """The engagement model (one instance, so that its compiled solver is reused)."""
    if not _MODEL:
        _MODEL.append(Engagement())
    return _MODEL[0]
