"""The clutchless shift with speed control: an electric motor or the engine drives the gear side toward
the hub's speed, then the synchronizer closes the residual (thesis Section 7: "the electric motor or
the engine must do most of the speed matching").

The two inertias are the thesis's (Eqs. 1-2, Appendix C: J_g w_g' = -tau_s - tau_D,g + T_a,
J_h w_h' = tau_s - tau_f - tau_D,h), with a torque source T_a on the gear side, all on the gear side's
shaft (an engine-shaft torque T times the target gear's ratio r_to; an engine-shaft speed is
r_to w_g):

- the source's torque follows its command with a first-order lag tau_a (an electric machine's current
  loop, a few ms; the engine's torque path, tens of ms) and, if given, a rate limit R [N m/s]; the
  command is held within [-T_neg(w), T_pos(w)]: T_pos, T_neg up to the base speed w_b, then constant
  power (T w = T w_b above it); an engine gives T_neg = 0 (ignition cut: only its drag, already in
  tau_D,g, slows it);
- the speed controller sees the speed gap g = w_g - w_h through a sensor lag tau_s (gs' = (g - gs) /
  tau_s) and commands either a PI law, T_cmd = -(K_p gs + K_i I), whose integral I tracks the limit the
  command is held at (anti-windup by back-calculation: I' = gs + (T_held - T_cmd) / K_p),
  or the time-optimal law for a torque that can fall at the rate R: T_cmd = -sign(gs) min(T_lim,
  sqrt(2 R J_g |gs|)) (full torque, then the braking curve that reaches zero torque as the gap
  closes);
- modes: ``speed_match`` (no fork force, no cone torque) until the handover, when the sensed gap's
  magnitude falls to ``handover_gap`` (event ``handover``) or at ``handover_time`` (``handover_at_time``);
  then ``sync``: the fork force F presses the cone (tau_s = |lever| mu F, signed to close the gap the
  handover left, which an overshoot of the speed control may have turned round; tau_f = f F), and the source
  either keeps its controller (``assist_in_sync`` 1) or hands over at once (0: torque and command 0);
  the run ends when the speeds meet (``sync``, status ``synced``), or with ``gear_stop`` /
  ``hub_stop`` as the cone phase's model.

States: the speed changes, the source's torque, the controller's integral, the sensed gap, the energy
integrals (cone heat, fork loss, the two drags, the source's work int T_a w_g dt), and the gap and
time at the handover (written by its reset).
"""

from __future__ import annotations

import math

from numba import njit

from .base import Event, Mode, Model, Output, Parameter, State
from .two_inertia import BASE_PARAMETERS

__all__ = ["AssistedShift", "assisted_shift_model", "ASSIST_PARAMETERS", "MOTOR", "ENGINE", "PI", "TIME_OPTIMAL"]

#: Source kinds and controller kinds (the parameters ``source`` and ``controller``).
MOTOR, ENGINE = 1.0, 2.0
PI, TIME_OPTIMAL = 0.0, 1.0

ASSIST_PARAMETERS = BASE_PARAMETERS + (
    Parameter("mu_cone", "-", "cone friction coefficient (constant)"),
    Parameter("source", "-", "torque source: 1 electric motor, 2 engine"),
    Parameter("torque_pos", "N m", "largest positive torque up to the base speed, on the gear side"),
    Parameter("torque_neg", "N m", "largest negative torque (magnitude) up to the base speed, on the gear side"),
    Parameter("base_speed", "rad/s", "gear-side speed above which the torque limits fall as constant power"),
    Parameter("time_constant", "s", "first-order lag of the source's torque"),
    Parameter("rate_limit", "N m/s", "largest rate of change of the source's torque (0: none)"),
    Parameter("controller", "-", "0 PI with anti-windup, 1 time-optimal with the rate limit"),
    Parameter("kp", "N m s/rad", "proportional gain on the sensed gap"),
    Parameter("ki", "N m/rad", "integral gain on the sensed gap"),
    Parameter("sensor_lag", "s", "first-order lag of the speed measurement"),
    Parameter("handover_gap", "rad/s", "sensed gap magnitude at which the synchronizer takes over"),
    Parameter("handover_time", "s", "time at which the synchronizer takes over (0: by the gap only)"),
    Parameter("assist_in_sync", "-", "1: the controller keeps acting during synchronization; 0: hands over at once"),
    Parameter("engine_ratio", "-", "engine-shaft speed per gear-side speed (the target gear's ratio r_to)"),
)
(G0, WH0, SGN, JG, AG, BG, JH, K2, K1, K0, LEVER, FPF, NPF, AREA, MU, SRC, TPOS, TNEG, WB, TAU, RATE, CTRL, KP,
 KI, TSEN, HGAP, HTIME, KEEP, RATIO) = range(len(ASSIST_PARAMETERS))

_STATE_LIST = (
    ("dw_gear", "rad/s", "gear speed change w_g - w_g0", None, "gap0", False),
    ("dw_hub", "rad/s", "hub speed change w_h - w_h0", None, "gap0", False),
    ("assist_torque", "N m", "the source's torque on the gear side", 1e-9, None, False),
    ("gap_integral", "rad", "the controller's integral of the sensed gap", 1e-12, None, False),
    ("sensed_gap", "rad/s", "the measured speed gap", None, "gap0", False),
    ("cone_friction_energy", "J", "cone heat, int tau_s (w_g - w_h) dt", 0.0, None, True),
    ("fork_loss_energy", "J", "fork loss, int tau_f w_h dt", 0.0, None, True),
    ("engine_drag_energy", "J", "Eq. 18, int tau_D,g w_g dt", 0.0, None, True),
    ("car_drag_energy", "J", "Eq. 19, int tau_D,h w_h dt", 0.0, None, True),
    ("assist_energy", "J", "the source's work, int T_a w_g dt", 0.0, None, True),
    ("handover_gap_state", "rad/s", "the speed gap at the handover", 1e-12, None, False),
    ("handover_t", "s", "the time of the handover", 1e-12, None, False),
)
STATES = tuple(State(n, u, lab, atol=a, scale=s, energy=e) for n, u, lab, a, s, e in _STATE_LIST)
(DG, DH, TA, INT, GS, ECONE, EFORK, EDG, EDH, EAS, HG, HT) = range(len(STATES))


@njit
def _speeds(y, p):
    wg = p[WH0] + p[G0] + y[DG]
    wh = p[WH0] + y[DH]
    return wg, wh, p[G0] + (y[DG] - y[DH])


@njit
def _limits(wg, p):
    """(lowest, highest) torque the source can give at gear speed wg [N m]: constant up to the base speed,
    then constant power."""
    w = abs(wg)
    f = 1.0 if w <= p[WB] else p[WB] / w
    return -p[TNEG] * f, p[TPOS] * f


@njit
def _command(y, p, wg):
    """(held command [N m], the integral's rate [rad/s]) of the controller at the state. The PI's integral
    tracks the limit it is held at (back-calculation: I' = gs + (u_held - u) / K_p, the tracking time the
    integral time K_p / K_i; Astrom and Hagglund, *Advanced PID Control*, ISA 2006, 3.5): continuous in the
    state, so the solver does not chatter on the limit as conditional integration would."""
    lo, hi = _limits(wg, p)
    gs = y[GS]
    if p[CTRL] == 1.0:
        mag = hi if gs < 0.0 else -lo
        if p[RATE] > 0.0:
            mag = min(mag, math.sqrt(2.0 * p[RATE] * p[JG] * abs(gs)))
        return (-mag if gs > 0.0 else (mag if gs < 0.0 else 0.0)), 0.0
    raw = -(p[KP] * gs + p[KI] * y[INT])
    held = min(max(raw, lo), hi)
    track = (held - raw) / p[KP] if p[KP] > 0.0 else 0.0
    return held, gs - track if p[KI] > 0.0 else 0.0


@njit
def _source(y, p, wg, dydt, active):
    """The source's torque and controller derivatives; ``active`` False: the command is 0."""
    if active:
        cmd, rate_i = _command(y, p, wg)
    else:
        cmd, rate_i = 0.0, 0.0
    rate = (cmd - y[TA]) / p[TAU]
    if p[RATE] > 0.0:
        rate = min(max(rate, -p[RATE]), p[RATE])
    dydt[TA] = rate
    dydt[INT] = rate_i


@njit
def _common(y, p, dydt, ts, tf):
    wg, wh, gap = _speeds(y, p)
    tdg = p[AG] * wg + p[BG]
    tdh = (p[K2] * wh + p[K1]) * wh + p[K0]
    dydt[DG] = (-ts - tdg + y[TA]) / p[JG]
    dydt[DH] = (ts - tf - tdh) / p[JH]
    dydt[GS] = (gap - y[GS]) / p[TSEN]
    dydt[ECONE] = ts * gap
    dydt[EFORK] = tf * wh
    dydt[EDG] = tdg * wg
    dydt[EDH] = tdh * wh
    dydt[EAS] = y[TA] * wg
    dydt[HG] = 0.0
    dydt[HT] = 0.0
    return wg


@njit
def _speed_match(t, y, p, force, dydt):
    wg = _common(y, p, dydt, 0.0, 0.0)
    _source(y, p, wg, dydt, True)


@njit
def _handover_sign(y):
    """The sign of the gap the handover left (0 if it left none)."""
    return 1.0 if y[HG] > 0.0 else (-1.0 if y[HG] < 0.0 else 0.0)


@njit
def _sync_torque(y, p, force):
    """The cone torque closing the gap the handover left (the speed control may have overshot: the gap's
    sign is then the other one). [N m]"""
    return abs(p[LEVER]) * p[MU] * force * _handover_sign(y)


@njit
def _sync(t, y, p, force, dydt):
    wg = _common(y, p, dydt, _sync_torque(y, p, force), p[FPF] * force)
    _source(y, p, wg, dydt, p[KEEP] == 1.0)


@njit
def _initial(p, y):
    for j in range(y.shape[0]):
        y[j] = 0.0
    y[GS] = p[G0]               # the sensor has read the gap before the speed control starts


@njit
def _g_handover(t, y, p, force):
    return abs(y[GS]) - p[HGAP]


@njit
def _g_handover_time(t, y, p, force):
    return (p[HTIME] - t) if p[HTIME] > 0.0 else 1.0


@njit
def _r_handover(t, y, p, force, y_new):
    for j in range(y.shape[0]):
        y_new[j] = y[j]
    y_new[HG] = p[G0] + (y[DG] - y[DH])
    y_new[HT] = t
    if p[KEEP] != 1.0:          # hand over at once: the source lets go
        y_new[TA] = 0.0


@njit
def _g_sync(t, y, p, force):
    """The gap, signed as the handover left it: it falls to 0 as the speeds meet."""
    return _handover_sign(y) * (p[G0] + (y[DG] - y[DH]))


@njit
def _valid(p):
    for k in range(p.shape[0]):
        if k != AREA and not (p[k] == p[k] and abs(p[k]) != math.inf):
            return False
    return (p[JG] > 0.0 and p[JH] > 0.0 and p[WH0] > 0.0 and p[WH0] + p[G0] > 0.0
            and (p[SGN] == 1.0 or p[SGN] == -1.0) and p[MU] > 0.0 and (p[SRC] == MOTOR or p[SRC] == ENGINE)
            and p[TPOS] >= 0.0 and p[TNEG] >= 0.0 and p[WB] > 0.0 and p[TAU] > 0.0 and p[RATE] >= 0.0
            and (p[CTRL] == PI or p[CTRL] == TIME_OPTIMAL) and p[KP] >= 0.0 and p[KI] >= 0.0
            and p[TSEN] > 0.0 and p[HGAP] >= 0.0 and p[HTIME] >= 0.0 and (p[KEEP] == 0.0 or p[KEEP] == 1.0)
            and p[RATIO] > 0.0)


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
def o_engine_rpm(t, y, p, force):
    return (p[WH0] + p[G0] + y[DG]) * p[RATIO] * 30.0 / math.pi


@njit
def o_assist_torque_engine(t, y, p, force):
    return y[TA] / p[RATIO]


@njit
def o_energy_dissipated(t, y, p, force):
    return y[ECONE] + y[EFORK]


@njit
def o_engine_kinetic_change(t, y, p, force):
    return 0.5 * p[JG] * y[DG] * (2.0 * (p[WH0] + p[G0]) + y[DG])


@njit
def o_car_kinetic_change(t, y, p, force):
    return 0.5 * p[JH] * y[DH] * (2.0 * p[WH0] + y[DH])


@njit
def o_energy_residual(t, y, p, force):
    """The source's work less the kinetic energy changes, the drags, the cone heat and the fork loss
    (0 to rounding: the balance closes). [J]"""
    ek = o_engine_kinetic_change(t, y, p, force) + o_car_kinetic_change(t, y, p, force)
    return y[EAS] - ek - y[EDG] - y[EDH] - y[ECONE] - y[EFORK]


_OUTPUTS = (
    Output("omega_gear", "rad/s", o_omega_gear, "gear speed w_g"),
    Output("omega_hub", "rad/s", o_omega_hub, "hub speed w_h"),
    Output("gap", "rad/s", o_gap, "speed gap w_g - w_h"),
    Output("engine_rpm", "rpm", o_engine_rpm, "engine speed r_to w_g"),
    Output("assist_torque_engine", "N m", o_assist_torque_engine, "the source's torque on the engine shaft"),
    Output("energy_dissipated", "J", o_energy_dissipated, "cone heat plus fork loss", energy=True),
    Output("engine_kinetic_change", "J", o_engine_kinetic_change, "dE_k,E", energy=True),
    Output("car_kinetic_change", "J", o_car_kinetic_change, "dE_k,C", energy=True),
    Output("energy_residual", "J", o_energy_residual, "the energy balance's residual", energy=True),
)


class AssistedShift(Model):
    """The clutchless shift with a torque source and a speed controller (see the module docstring)."""

    def __init__(self):
        def stops(suffix):      # a speed reaching 0: the guards are the speeds themselves
            return (Event("gear_stop" + suffix, o_omega_gear, -1, status="never_synchronizes", reason="engine_stalls"),
                    Event("hub_stop" + suffix, o_omega_hub, -1, status="never_synchronizes", reason="vehicle_stops"))

        modes = (
            Mode("speed_match", _speed_match, (
                Event("handover", _g_handover, -1, reset=_r_handover, target="sync", immediate=True),
                Event("handover_at_time", _g_handover_time, -1, reset=_r_handover, target="sync",
                      immediate=True),
            ) + stops("_matching")),
            Mode("sync", _sync, (Event("sync", _g_sync, -1, status="synced", reason="speeds_met", immediate=True),)
                 + stops("")),
        )
        super().__init__("assisted_shift", STATES, ASSIST_PARAMETERS, modes, outputs=_OUTPUTS, valid=_valid,
                         initial=_initial,
                         dissipated_energy="energy_dissipated", area_parameter="friction_area",
                         description="the clutchless shift: speed matching by a motor or the engine, then the "
                                     "cone phase (thesis Eqs. 1-2 with a gear-side torque source)")
        self.default_rtol = 1e-10


_MODEL = []


def assisted_shift_model() -> AssistedShift:
    """The assisted shift's model (one instance, so that its compiled solver is reused)."""
    if not _MODEL:
        _MODEL.append(AssistedShift())
    return _MODEL[0]
