"""Batched event solver for a piecewise-linear fork force (thesis Eqs. 1-2, Appendix C).

Many shifts at once, each with its own coefficients and its own force
profile, integrated by a compiled embedded Runge-Kutta pair with adaptive
steps, error control and dense output, in parallel over the scenarios (numba
``prange``). Two pairs are compiled: DOP853 (Dormand-Prince 8(5,3), Hairer's
combined error estimate, 7th-order dense output; the default) and
Dormand-Prince 5(4) (``method="RK45"``, 4th-order dense output). Measured
(benchmarks/bench_event.py, docs/solvers.md), DOP853 crosses a ramp in about
2 steps at rtol 1e-10 where 5(4) needs about 18, and is 3-4 times faster.
The equations are the closed form's (:mod:`synchrosim.solvers.closed_form`),
for either engine-drag reflection (that is in the coefficients):

    J_g w_g' = -tau_s(t) - (a_g w_g + b_g)                         (Eq. 2)
    J_h w_h' =  tau_s(t) - tau_f(t) - (k2 w_h^2 + k1 w_h + k0)     (Eq. 1)

with tau_s = s F(t) and tau_f = f F(t) (s signed: positive in an upshift).
The states are the speed *changes* dw_g, dw_h (as in the ODE solver, so a tiny
deficit keeps its precision) and two quadratures, Q_gap = int F (w_g - w_h) dt
and Q_hub = int F w_h dt, from which the energies follow exactly as the closed
form derives them (cone heat s Q_gap, fork loss f Q_hub, and each side's drag
energy by its work-energy identity, Eqs. 18-19).

Force profiles
--------------
* ramp: F rises linearly from 0 to ``fork_force`` in ``rise_time`` and is then
  held (``rise_time`` = 0 is a step: the closed form itself runs, so the
  result is identical to :func:`~synchrosim.solvers.closed_form.solve_constant_force`);
* table: times and forces shared by all rows, linear between the points, held
  before the first and after the last, optionally scaled per row.

Every kink of the profile (the ramp's end, each table point) and the horizon
are step boundaries: a step never crosses them. From the last kink on the
force is constant, and the remaining state is handed to the closed form's
exact kernel, which finishes the run (sync time, end state, energies) and
decides later-vs-never exactly, with the closed form's statuses and reasons
(:data:`~synchrosim.solvers.closed_form.STATUS_NAMES`, ``REASON_TEXT``).

Events
------
Within the integrated part, three events end the run: the speed gap
w_g - w_h reaches zero (``synced``), the gear speed reaches zero (the engine
stalls) or the hub speed reaches zero (the car stops) (``never_synchronizes``;
the drag laws hold for forward rotation only). A sign change at a step end,
or a dip of the event's cubic Hermite interpolant inside the step (a
double crossing), is bracketed and solved on the dense output (Illinois
iteration), then polished by Newton iteration on freshly computed steps from
the last accepted step point, so the event time has the integrator's
accuracy, not the interpolant's. If the horizon falls inside the varying part and no
event fired before it, the run is reported at the horizon and integration
continues (without output) to the last kink so that the closed form can
decide whether the speeds meet later (``not_synced_within_horizon``) or
never (``never_synchronizes``).

Error control: the weighted RMS norm of the local error of all four states,
with weights ``atol + rtol max(|gap0|, |dw|)`` [rad/s] for the speed changes
and ``rtol |Q|`` for the quadratures (each is monotone from 0, so this holds
them to rtol relative). The default ``rtol = 1e-10`` keeps t_sync within 1e-9 relative of a DOP853 reference at rtol 1e-13
(tests/test_batched_solver.py; measured: 1e-13 for t_sync and the energies
over 600 random ramp shifts, both reflections, rtol 1e-10 to 1e-8). The first
step follows Hairer, Norsett & Wanner (II.4) with the initial gap as the size
of the state.

A row whose integration needs more than ``MAX_STEPS`` steps comes back
``invalid`` (reason "invalid input"); finite inputs of the thesis's ranges
need a few tens.

Inputs and outputs are SI.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import closed_form as _cf
from .event_roots import hermite_dip
from .closed_form import INVALID, NEVER, NOT_WITHIN_HORIZON, REASON_TEXT, STATUS_NAMES, SYNCED

__all__ = ["solve_ramp_batch", "solve_table_batch", "solve_piecewise_traces", "ramp_table", "coefficient_arrays",
           "STATUS_NAMES", "REASON_TEXT", "DEFAULT_RTOL", "DEFAULT_ATOL", "MAX_STEPS", "OUTPUT_KEYS", "METHODS"]

#: Default relative tolerance of the local error of the speed changes. [-]
DEFAULT_RTOL = 1e-10
#: Default absolute tolerance of the local error of the speed changes. [rad/s]
DEFAULT_ATOL = 1e-12
#: Step budget per row (accepted plus rejected steps).
MAX_STEPS = 100_000
#: Below this many rows the serial kernel is used.
PARALLEL_THRESHOLD = 256

#: Output arrays besides status and reason, in the closed form's order and units.
OUTPUT_KEYS = ("t_sync", "t_end", "omega_gear_end", "omega_hub_end", "cone_friction_energy",
               "fork_loss_energy", "engine_drag_energy", "car_drag_energy", "engine_kinetic_change",
               "car_kinetic_change")

_INF = math.inf
_EPS = 2.220446049250313e-16

# --------------------------------------------------------------------------- Dormand-Prince 5(4)
# Dormand & Prince (1980); dense output of Hairer, Norsett & Wanner, Solving ODEs I, II.6 (dopri5).
_C2, _C3, _C4, _C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
                                -5103.0 / 18656.0)
_B1, _B3, _B4, _B5, _B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_E1, _E3, _E4, _E5, _E6, _E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                                22.0 / 525.0, -1.0 / 40.0)
_D1, _D3, _D4, _D5, _D6, _D7 = (-12715105075.0 / 11282082432.0, 87487479700.0 / 32700410799.0,
                                -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0,
                                -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0)


@njit(cache=True)
def _rhs(t, y0, y1, a):
    """Derivatives of (dw_g, dw_h, Q_gap, Q_hub) with F(t) = f_a + slope (t - t_a).

    ``a`` = (f_a, t_a, slope, g0, wg0, wh0, a_g/J_g, b_g/J_g, s/J_g, (s-f)/J_h, k2/J_h, k1/J_h, k0/J_h).
    """
    f_a, t_a, slope, g0, wg0, wh0, ag_j, bg_j, sg_j, sh_j, k2_j, k1_j, k0_j = a
    f = f_a + slope * (t - t_a)
    wg = wg0 + y0
    wh = wh0 + y1
    return (-(sg_j * f + ag_j * wg + bg_j),
            sh_j * f - ((k2_j * wh + k1_j) * wh + k0_j),
            f * (g0 + y0 - y1),
            f * wh)


@njit(cache=True)
def _step(t, h, y0, y1, y2, y3, k10, k11, k12, k13, a):
    """One Dormand-Prince step from t with step h and FSAL derivative k1.

    Returns the new state (4), its derivative k7 (4), the local error
    estimate of the state (4), and the dense-output coefficient r5 of dw_g and dw_h.
    """
    k20, k21, k22, k23 = _rhs(t + _C2 * h, y0 + h * _A21 * k10, y1 + h * _A21 * k11, a)
    k30, k31, k32, k33 = _rhs(t + _C3 * h, y0 + h * (_A31 * k10 + _A32 * k20),
                              y1 + h * (_A31 * k11 + _A32 * k21), a)
    k40, k41, k42, k43 = _rhs(t + _C4 * h, y0 + h * (_A41 * k10 + _A42 * k20 + _A43 * k30),
                              y1 + h * (_A41 * k11 + _A42 * k21 + _A43 * k31), a)
    k50, k51, k52, k53 = _rhs(t + _C5 * h, y0 + h * (_A51 * k10 + _A52 * k20 + _A53 * k30 + _A54 * k40),
                              y1 + h * (_A51 * k11 + _A52 * k21 + _A53 * k31 + _A54 * k41), a)
    k60, k61, k62, k63 = _rhs(t + h,
                              y0 + h * (_A61 * k10 + _A62 * k20 + _A63 * k30 + _A64 * k40 + _A65 * k50),
                              y1 + h * (_A61 * k11 + _A62 * k21 + _A63 * k31 + _A64 * k41 + _A65 * k51), a)
    n0 = y0 + h * (_B1 * k10 + _B3 * k30 + _B4 * k40 + _B5 * k50 + _B6 * k60)
    n1 = y1 + h * (_B1 * k11 + _B3 * k31 + _B4 * k41 + _B5 * k51 + _B6 * k61)
    n2 = y2 + h * (_B1 * k12 + _B3 * k32 + _B4 * k42 + _B5 * k52 + _B6 * k62)
    n3 = y3 + h * (_B1 * k13 + _B3 * k33 + _B4 * k43 + _B5 * k53 + _B6 * k63)
    k70, k71, k72, k73 = _rhs(t + h, n0, n1, a)
    e0 = h * (_E1 * k10 + _E3 * k30 + _E4 * k40 + _E5 * k50 + _E6 * k60 + _E7 * k70)
    e1 = h * (_E1 * k11 + _E3 * k31 + _E4 * k41 + _E5 * k51 + _E6 * k61 + _E7 * k71)
    e2 = h * (_E1 * k12 + _E3 * k32 + _E4 * k42 + _E5 * k52 + _E6 * k62 + _E7 * k72)
    e3 = h * (_E1 * k13 + _E3 * k33 + _E4 * k43 + _E5 * k53 + _E6 * k63 + _E7 * k73)
    r50 = h * (_D1 * k10 + _D3 * k30 + _D4 * k40 + _D5 * k50 + _D6 * k60 + _D7 * k70)
    r51 = h * (_D1 * k11 + _D3 * k31 + _D4 * k41 + _D5 * k51 + _D6 * k61 + _D7 * k71)
    return n0, n1, n2, n3, k70, k71, k72, k73, e0, e1, e2, e3, r50, r51


# --------------------------------------------------------------------------- DOP853 (generated)
# Dormand & Prince 8(5,3) with its 7th-order dense output: the coefficients of Hairer, Norsett &
# Wanner's dop853 as scipy.integrate.DOP853 carries them (benchmarks/bench_event.py measures the pair).

@njit(cache=True)
def _step8(t, h, y0, y1, y2, y3, k0_0, k0_1, k0_2, k0_3, a):
    """One DOP853 step: new state (4), f at the new point (4), the 5th- and 3rd-order error
    estimates of the state divided by h (4 + 4)."""
    k1_0, k1_1, k1_2, k1_3 = _rhs(t + 0.05260015195876773 * h, y0 + h * (0.05260015195876773 * k0_0), y1 + h * (0.05260015195876773 * k0_1), a)
    k2_0, k2_1, k2_2, k2_3 = _rhs(t + 0.0789002279381516 * h, y0 + h * (0.0197250569845379 * k0_0 + 0.0591751709536137 * k1_0), y1 + h * (0.0197250569845379 * k0_1 + 0.0591751709536137 * k1_1), a)
    k3_0, k3_1, k3_2, k3_3 = _rhs(t + 0.1183503419072274 * h, y0 + h * (0.02958758547680685 * k0_0 + 0.08876275643042054 * k2_0), y1 + h * (0.02958758547680685 * k0_1 + 0.08876275643042054 * k2_1), a)
    k4_0, k4_1, k4_2, k4_3 = _rhs(t + 0.2816496580927726 * h, y0 + h * (0.2413651341592667 * k0_0 + -0.8845494793282861 * k2_0 + 0.924834003261792 * k3_0), y1 + h * (0.2413651341592667 * k0_1 + -0.8845494793282861 * k2_1 + 0.924834003261792 * k3_1), a)
    k5_0, k5_1, k5_2, k5_3 = _rhs(t + 0.3333333333333333 * h, y0 + h * (0.037037037037037035 * k0_0 + 0.17082860872947386 * k3_0 + 0.12546768756682242 * k4_0), y1 + h * (0.037037037037037035 * k0_1 + 0.17082860872947386 * k3_1 + 0.12546768756682242 * k4_1), a)
    k6_0, k6_1, k6_2, k6_3 = _rhs(t + 0.25 * h, y0 + h * (0.037109375 * k0_0 + 0.17025221101954405 * k3_0 + 0.06021653898045596 * k4_0 + -0.017578125 * k5_0), y1 + h * (0.037109375 * k0_1 + 0.17025221101954405 * k3_1 + 0.06021653898045596 * k4_1 + -0.017578125 * k5_1), a)
    k7_0, k7_1, k7_2, k7_3 = _rhs(t + 0.3076923076923077 * h, y0 + h * (0.03709200011850479 * k0_0 + 0.17038392571223998 * k3_0 + 0.10726203044637328 * k4_0 + -0.015319437748624402 * k5_0 + 0.008273789163814023 * k6_0), y1 + h * (0.03709200011850479 * k0_1 + 0.17038392571223998 * k3_1 + 0.10726203044637328 * k4_1 + -0.015319437748624402 * k5_1 + 0.008273789163814023 * k6_1), a)
    k8_0, k8_1, k8_2, k8_3 = _rhs(t + 0.6512820512820513 * h, y0 + h * (0.6241109587160757 * k0_0 + -3.3608926294469414 * k3_0 + -0.868219346841726 * k4_0 + 27.59209969944671 * k5_0 + 20.154067550477894 * k6_0 + -43.48988418106996 * k7_0), y1 + h * (0.6241109587160757 * k0_1 + -3.3608926294469414 * k3_1 + -0.868219346841726 * k4_1 + 27.59209969944671 * k5_1 + 20.154067550477894 * k6_1 + -43.48988418106996 * k7_1), a)
    k9_0, k9_1, k9_2, k9_3 = _rhs(t + 0.6 * h, y0 + h * (0.47766253643826434 * k0_0 + -2.4881146199716677 * k3_0 + -0.590290826836843 * k4_0 + 21.230051448181193 * k5_0 + 15.279233632882423 * k6_0 + -33.28821096898486 * k7_0 + -0.020331201708508627 * k8_0), y1 + h * (0.47766253643826434 * k0_1 + -2.4881146199716677 * k3_1 + -0.590290826836843 * k4_1 + 21.230051448181193 * k5_1 + 15.279233632882423 * k6_1 + -33.28821096898486 * k7_1 + -0.020331201708508627 * k8_1), a)
    k10_0, k10_1, k10_2, k10_3 = _rhs(t + 0.8571428571428571 * h, y0 + h * (-0.9371424300859873 * k0_0 + 5.186372428844064 * k3_0 + 1.0914373489967295 * k4_0 + -8.149787010746927 * k5_0 + -18.52006565999696 * k6_0 + 22.739487099350505 * k7_0 + 2.4936055526796523 * k8_0 + -3.0467644718982196 * k9_0), y1 + h * (-0.9371424300859873 * k0_1 + 5.186372428844064 * k3_1 + 1.0914373489967295 * k4_1 + -8.149787010746927 * k5_1 + -18.52006565999696 * k6_1 + 22.739487099350505 * k7_1 + 2.4936055526796523 * k8_1 + -3.0467644718982196 * k9_1), a)
    k11_0, k11_1, k11_2, k11_3 = _rhs(t + 1.0 * h, y0 + h * (2.273310147516538 * k0_0 + -10.53449546673725 * k3_0 + -2.0008720582248625 * k4_0 + -17.9589318631188 * k5_0 + 27.94888452941996 * k6_0 + -2.8589982771350235 * k7_0 + -8.87285693353063 * k8_0 + 12.360567175794303 * k9_0 + 0.6433927460157636 * k10_0), y1 + h * (2.273310147516538 * k0_1 + -10.53449546673725 * k3_1 + -2.0008720582248625 * k4_1 + -17.9589318631188 * k5_1 + 27.94888452941996 * k6_1 + -2.8589982771350235 * k7_1 + -8.87285693353063 * k8_1 + 12.360567175794303 * k9_1 + 0.6433927460157636 * k10_1), a)
    n0 = y0 + h * (0.054293734116568765 * k0_0 + 4.450312892752409 * k5_0 + 1.8915178993145003 * k6_0 + -5.801203960010585 * k7_0 + 0.3111643669578199 * k8_0 + -0.1521609496625161 * k9_0 + 0.20136540080403034 * k10_0 + 0.04471061572777259 * k11_0)
    n1 = y1 + h * (0.054293734116568765 * k0_1 + 4.450312892752409 * k5_1 + 1.8915178993145003 * k6_1 + -5.801203960010585 * k7_1 + 0.3111643669578199 * k8_1 + -0.1521609496625161 * k9_1 + 0.20136540080403034 * k10_1 + 0.04471061572777259 * k11_1)
    n2 = y2 + h * (0.054293734116568765 * k0_2 + 4.450312892752409 * k5_2 + 1.8915178993145003 * k6_2 + -5.801203960010585 * k7_2 + 0.3111643669578199 * k8_2 + -0.1521609496625161 * k9_2 + 0.20136540080403034 * k10_2 + 0.04471061572777259 * k11_2)
    n3 = y3 + h * (0.054293734116568765 * k0_3 + 4.450312892752409 * k5_3 + 1.8915178993145003 * k6_3 + -5.801203960010585 * k7_3 + 0.3111643669578199 * k8_3 + -0.1521609496625161 * k9_3 + 0.20136540080403034 * k10_3 + 0.04471061572777259 * k11_3)
    k12_0, k12_1, k12_2, k12_3 = _rhs(t + h, n0, n1, a)
    e5_0 = 0.01312004499419488 * k0_0 + -1.2251564463762044 * k5_0 + -0.4957589496572502 * k6_0 + 1.6643771824549864 * k7_0 + -0.35032884874997366 * k8_0 + 0.3341791187130175 * k9_0 + 0.08192320648511571 * k10_0 + -0.022355307863886294 * k11_0
    e3_0 = -0.18980075407240762 * k0_0 + 4.450312892752409 * k5_0 + 1.8915178993145003 * k6_0 + -5.801203960010585 * k7_0 + -0.4226823213237919 * k8_0 + -0.1521609496625161 * k9_0 + 0.20136540080403034 * k10_0 + 0.02265179219836082 * k11_0
    e5_1 = 0.01312004499419488 * k0_1 + -1.2251564463762044 * k5_1 + -0.4957589496572502 * k6_1 + 1.6643771824549864 * k7_1 + -0.35032884874997366 * k8_1 + 0.3341791187130175 * k9_1 + 0.08192320648511571 * k10_1 + -0.022355307863886294 * k11_1
    e3_1 = -0.18980075407240762 * k0_1 + 4.450312892752409 * k5_1 + 1.8915178993145003 * k6_1 + -5.801203960010585 * k7_1 + -0.4226823213237919 * k8_1 + -0.1521609496625161 * k9_1 + 0.20136540080403034 * k10_1 + 0.02265179219836082 * k11_1
    e5_2 = 0.01312004499419488 * k0_2 + -1.2251564463762044 * k5_2 + -0.4957589496572502 * k6_2 + 1.6643771824549864 * k7_2 + -0.35032884874997366 * k8_2 + 0.3341791187130175 * k9_2 + 0.08192320648511571 * k10_2 + -0.022355307863886294 * k11_2
    e3_2 = -0.18980075407240762 * k0_2 + 4.450312892752409 * k5_2 + 1.8915178993145003 * k6_2 + -5.801203960010585 * k7_2 + -0.4226823213237919 * k8_2 + -0.1521609496625161 * k9_2 + 0.20136540080403034 * k10_2 + 0.02265179219836082 * k11_2
    e5_3 = 0.01312004499419488 * k0_3 + -1.2251564463762044 * k5_3 + -0.4957589496572502 * k6_3 + 1.6643771824549864 * k7_3 + -0.35032884874997366 * k8_3 + 0.3341791187130175 * k9_3 + 0.08192320648511571 * k10_3 + -0.022355307863886294 * k11_3
    e3_3 = -0.18980075407240762 * k0_3 + 4.450312892752409 * k5_3 + 1.8915178993145003 * k6_3 + -5.801203960010585 * k7_3 + -0.4226823213237919 * k8_3 + -0.1521609496625161 * k9_3 + 0.20136540080403034 * k10_3 + 0.02265179219836082 * k11_3
    return (n0, n1, n2, n3, k12_0, k12_1, k12_2, k12_3, e5_0, e5_1, e5_2, e5_3, e3_0, e3_1, e3_2, e3_3)


@njit(cache=True)
def _dense8(t, h, y0, y1, y2, y3, k0_0, k0_1, k0_2, k0_3, a):
    """Dense-output coefficients F0..F6 of dw_g and dw_h over the step [t, t + h] (scipy's
    Dop853DenseOutput): the step's stages again plus three extra ones."""
    k1_0, k1_1, k1_2, k1_3 = _rhs(t + 0.05260015195876773 * h, y0 + h * (0.05260015195876773 * k0_0), y1 + h * (0.05260015195876773 * k0_1), a)
    k2_0, k2_1, k2_2, k2_3 = _rhs(t + 0.0789002279381516 * h, y0 + h * (0.0197250569845379 * k0_0 + 0.0591751709536137 * k1_0), y1 + h * (0.0197250569845379 * k0_1 + 0.0591751709536137 * k1_1), a)
    k3_0, k3_1, k3_2, k3_3 = _rhs(t + 0.1183503419072274 * h, y0 + h * (0.02958758547680685 * k0_0 + 0.08876275643042054 * k2_0), y1 + h * (0.02958758547680685 * k0_1 + 0.08876275643042054 * k2_1), a)
    k4_0, k4_1, k4_2, k4_3 = _rhs(t + 0.2816496580927726 * h, y0 + h * (0.2413651341592667 * k0_0 + -0.8845494793282861 * k2_0 + 0.924834003261792 * k3_0), y1 + h * (0.2413651341592667 * k0_1 + -0.8845494793282861 * k2_1 + 0.924834003261792 * k3_1), a)
    k5_0, k5_1, k5_2, k5_3 = _rhs(t + 0.3333333333333333 * h, y0 + h * (0.037037037037037035 * k0_0 + 0.17082860872947386 * k3_0 + 0.12546768756682242 * k4_0), y1 + h * (0.037037037037037035 * k0_1 + 0.17082860872947386 * k3_1 + 0.12546768756682242 * k4_1), a)
    k6_0, k6_1, k6_2, k6_3 = _rhs(t + 0.25 * h, y0 + h * (0.037109375 * k0_0 + 0.17025221101954405 * k3_0 + 0.06021653898045596 * k4_0 + -0.017578125 * k5_0), y1 + h * (0.037109375 * k0_1 + 0.17025221101954405 * k3_1 + 0.06021653898045596 * k4_1 + -0.017578125 * k5_1), a)
    k7_0, k7_1, k7_2, k7_3 = _rhs(t + 0.3076923076923077 * h, y0 + h * (0.03709200011850479 * k0_0 + 0.17038392571223998 * k3_0 + 0.10726203044637328 * k4_0 + -0.015319437748624402 * k5_0 + 0.008273789163814023 * k6_0), y1 + h * (0.03709200011850479 * k0_1 + 0.17038392571223998 * k3_1 + 0.10726203044637328 * k4_1 + -0.015319437748624402 * k5_1 + 0.008273789163814023 * k6_1), a)
    k8_0, k8_1, k8_2, k8_3 = _rhs(t + 0.6512820512820513 * h, y0 + h * (0.6241109587160757 * k0_0 + -3.3608926294469414 * k3_0 + -0.868219346841726 * k4_0 + 27.59209969944671 * k5_0 + 20.154067550477894 * k6_0 + -43.48988418106996 * k7_0), y1 + h * (0.6241109587160757 * k0_1 + -3.3608926294469414 * k3_1 + -0.868219346841726 * k4_1 + 27.59209969944671 * k5_1 + 20.154067550477894 * k6_1 + -43.48988418106996 * k7_1), a)
    k9_0, k9_1, k9_2, k9_3 = _rhs(t + 0.6 * h, y0 + h * (0.47766253643826434 * k0_0 + -2.4881146199716677 * k3_0 + -0.590290826836843 * k4_0 + 21.230051448181193 * k5_0 + 15.279233632882423 * k6_0 + -33.28821096898486 * k7_0 + -0.020331201708508627 * k8_0), y1 + h * (0.47766253643826434 * k0_1 + -2.4881146199716677 * k3_1 + -0.590290826836843 * k4_1 + 21.230051448181193 * k5_1 + 15.279233632882423 * k6_1 + -33.28821096898486 * k7_1 + -0.020331201708508627 * k8_1), a)
    k10_0, k10_1, k10_2, k10_3 = _rhs(t + 0.8571428571428571 * h, y0 + h * (-0.9371424300859873 * k0_0 + 5.186372428844064 * k3_0 + 1.0914373489967295 * k4_0 + -8.149787010746927 * k5_0 + -18.52006565999696 * k6_0 + 22.739487099350505 * k7_0 + 2.4936055526796523 * k8_0 + -3.0467644718982196 * k9_0), y1 + h * (-0.9371424300859873 * k0_1 + 5.186372428844064 * k3_1 + 1.0914373489967295 * k4_1 + -8.149787010746927 * k5_1 + -18.52006565999696 * k6_1 + 22.739487099350505 * k7_1 + 2.4936055526796523 * k8_1 + -3.0467644718982196 * k9_1), a)
    k11_0, k11_1, k11_2, k11_3 = _rhs(t + 1.0 * h, y0 + h * (2.273310147516538 * k0_0 + -10.53449546673725 * k3_0 + -2.0008720582248625 * k4_0 + -17.9589318631188 * k5_0 + 27.94888452941996 * k6_0 + -2.8589982771350235 * k7_0 + -8.87285693353063 * k8_0 + 12.360567175794303 * k9_0 + 0.6433927460157636 * k10_0), y1 + h * (2.273310147516538 * k0_1 + -10.53449546673725 * k3_1 + -2.0008720582248625 * k4_1 + -17.9589318631188 * k5_1 + 27.94888452941996 * k6_1 + -2.8589982771350235 * k7_1 + -8.87285693353063 * k8_1 + 12.360567175794303 * k9_1 + 0.6433927460157636 * k10_1), a)
    n0 = y0 + h * (0.054293734116568765 * k0_0 + 4.450312892752409 * k5_0 + 1.8915178993145003 * k6_0 + -5.801203960010585 * k7_0 + 0.3111643669578199 * k8_0 + -0.1521609496625161 * k9_0 + 0.20136540080403034 * k10_0 + 0.04471061572777259 * k11_0)
    n1 = y1 + h * (0.054293734116568765 * k0_1 + 4.450312892752409 * k5_1 + 1.8915178993145003 * k6_1 + -5.801203960010585 * k7_1 + 0.3111643669578199 * k8_1 + -0.1521609496625161 * k9_1 + 0.20136540080403034 * k10_1 + 0.04471061572777259 * k11_1)
    k12_0, k12_1, k12_2, k12_3 = _rhs(t + h, n0, n1, a)
    k13_0, k13_1, k13_2, k13_3 = _rhs(t + 0.1 * h, y0 + h * (0.056167502283047954 * k0_0 + 0.25350021021662483 * k6_0 + -0.2462390374708025 * k7_0 + -0.12419142326381637 * k8_0 + 0.15329179827876568 * k9_0 + 0.00820105229563469 * k10_0 + 0.007567897660545699 * k11_0 + -0.008298 * k12_0), y1 + h * (0.056167502283047954 * k0_1 + 0.25350021021662483 * k6_1 + -0.2462390374708025 * k7_1 + -0.12419142326381637 * k8_1 + 0.15329179827876568 * k9_1 + 0.00820105229563469 * k10_1 + 0.007567897660545699 * k11_1 + -0.008298 * k12_1), a)
    k14_0, k14_1, k14_2, k14_3 = _rhs(t + 0.2 * h, y0 + h * (0.03183464816350214 * k0_0 + 0.028300909672366776 * k5_0 + 0.053541988307438566 * k6_0 + -0.05492374857139099 * k7_0 + -0.00010834732869724932 * k10_0 + 0.0003825710908356584 * k11_0 + -0.00034046500868740456 * k12_0 + 0.1413124436746325 * k13_0), y1 + h * (0.03183464816350214 * k0_1 + 0.028300909672366776 * k5_1 + 0.053541988307438566 * k6_1 + -0.05492374857139099 * k7_1 + -0.00010834732869724932 * k10_1 + 0.0003825710908356584 * k11_1 + -0.00034046500868740456 * k12_1 + 0.1413124436746325 * k13_1), a)
    k15_0, k15_1, k15_2, k15_3 = _rhs(t + 0.7777777777777778 * h, y0 + h * (-0.42889630158379194 * k0_0 + -4.697621415361164 * k5_0 + 7.683421196062599 * k6_0 + 4.06898981839711 * k7_0 + 0.3567271874552811 * k8_0 + -0.0013990241651590145 * k12_0 + 2.9475147891527724 * k13_0 + -9.15095847217987 * k14_0), y1 + h * (-0.42889630158379194 * k0_1 + -4.697621415361164 * k5_1 + 7.683421196062599 * k6_1 + 4.06898981839711 * k7_1 + 0.3567271874552811 * k8_1 + -0.0013990241651590145 * k12_1 + 2.9475147891527724 * k13_1 + -9.15095847217987 * k14_1), a)
    dy0 = n0 - y0
    f0_0 = dy0
    f1_0 = h * k0_0 - dy0
    f2_0 = 2.0 * dy0 - h * (k12_0 + k0_0)
    f3_0 = h * (-8.428938276109013 * k0_0 + 0.5667149535193777 * k5_0 + -3.0689499459498917 * k6_0 + 2.38466765651207 * k7_0 + 2.117034582445028 * k8_0 + -0.871391583777973 * k9_0 + 2.2404374302607883 * k10_0 + 0.6315787787694688 * k11_0 + -0.08899033645133331 * k12_0 + 18.148505520854727 * k13_0 + -9.194632392478356 * k14_0 + -4.436036387594894 * k15_0)
    f4_0 = h * (10.427508642579134 * k0_0 + 242.28349177525817 * k5_0 + 165.20045171727028 * k6_0 + -374.5467547226902 * k7_0 + -22.113666853125306 * k8_0 + 7.733432668472264 * k9_0 + -30.674084731089398 * k10_0 + -9.332130526430229 * k11_0 + 15.697238121770845 * k12_0 + -31.139403219565178 * k13_0 + -9.35292435884448 * k14_0 + 35.81684148639408 * k15_0)
    f5_0 = h * (19.985053242002433 * k0_0 + -387.0373087493518 * k5_0 + -189.17813819516758 * k6_0 + 527.8081592054236 * k7_0 + -11.57390253995963 * k8_0 + 6.8812326946963 * k9_0 + -1.0006050966910838 * k10_0 + 0.7777137798053443 * k11_0 + -2.778205752353508 * k12_0 + -60.19669523126412 * k13_0 + 84.32040550667716 * k14_0 + 11.99229113618279 * k15_0)
    f6_0 = h * (-25.69393346270375 * k0_0 + -154.18974869023643 * k5_0 + -231.5293791760455 * k6_0 + 357.6391179106141 * k7_0 + 93.40532418362432 * k8_0 + -37.45832313645163 * k9_0 + 104.0996495089623 * k10_0 + 29.8402934266605 * k11_0 + -43.53345659001114 * k12_0 + 96.32455395918828 * k13_0 + -39.17726167561544 * k14_0 + -149.72683625798564 * k15_0)
    dy1 = n1 - y1
    f0_1 = dy1
    f1_1 = h * k0_1 - dy1
    f2_1 = 2.0 * dy1 - h * (k12_1 + k0_1)
    f3_1 = h * (-8.428938276109013 * k0_1 + 0.5667149535193777 * k5_1 + -3.0689499459498917 * k6_1 + 2.38466765651207 * k7_1 + 2.117034582445028 * k8_1 + -0.871391583777973 * k9_1 + 2.2404374302607883 * k10_1 + 0.6315787787694688 * k11_1 + -0.08899033645133331 * k12_1 + 18.148505520854727 * k13_1 + -9.194632392478356 * k14_1 + -4.436036387594894 * k15_1)
    f4_1 = h * (10.427508642579134 * k0_1 + 242.28349177525817 * k5_1 + 165.20045171727028 * k6_1 + -374.5467547226902 * k7_1 + -22.113666853125306 * k8_1 + 7.733432668472264 * k9_1 + -30.674084731089398 * k10_1 + -9.332130526430229 * k11_1 + 15.697238121770845 * k12_1 + -31.139403219565178 * k13_1 + -9.35292435884448 * k14_1 + 35.81684148639408 * k15_1)
    f5_1 = h * (19.985053242002433 * k0_1 + -387.0373087493518 * k5_1 + -189.17813819516758 * k6_1 + 527.8081592054236 * k7_1 + -11.57390253995963 * k8_1 + 6.8812326946963 * k9_1 + -1.0006050966910838 * k10_1 + 0.7777137798053443 * k11_1 + -2.778205752353508 * k12_1 + -60.19669523126412 * k13_1 + 84.32040550667716 * k14_1 + 11.99229113618279 * k15_1)
    f6_1 = h * (-25.69393346270375 * k0_1 + -154.18974869023643 * k5_1 + -231.5293791760455 * k6_1 + 357.6391179106141 * k7_1 + 93.40532418362432 * k8_1 + -37.45832313645163 * k9_1 + 104.0996495089623 * k10_1 + 29.8402934266605 * k11_1 + -43.53345659001114 * k12_1 + 96.32455395918828 * k13_1 + -39.17726167561544 * k14_1 + -149.72683625798564 * k15_1)
    return (f0_0, f1_0, f2_0, f3_0, f4_0, f5_0, f6_0, f0_1, f1_1, f2_1, f3_1, f4_1, f5_1, f6_1)


# --------------------------------------------------------------------------- one step of either pair

#: Integration methods: Dormand-Prince 5(4) and DOP853 (8(5,3)).
RK45, DOP853 = 0, 1
METHODS = {"RK45": RK45, "DOP853": DOP853}


@njit(cache=True)
def _advance(method, t, h, y0, y1, y2, y3, k10, k11, k12, k13, a, g0, rtol, atol):
    """One step of the chosen pair: new state (4), f there (4) and the weighted error norm.

    Weights: atol + rtol max(|gap0|, |dw|) for the speed changes [rad/s], rtol |Q| for the
    quadratures (monotone from 0). RMS norm over the four states (DOP853: Hairer's combined
    5th/3rd-order estimate).
    """
    if method == DOP853:
        (n0, n1, n2, n3, f0, f1, f2, f3, e50, e51, e52, e53, e30, e31, e32, e33) = _step8(
            t, h, y0, y1, y2, y3, k10, k11, k12, k13, a)
    else:
        n0, n1, n2, n3, f0, f1, f2, f3, e50, e51, e52, e53, _r0, _r1 = _step(
            t, h, y0, y1, y2, y3, k10, k11, k12, k13, a)
    s0 = atol + rtol * max(abs(g0), abs(y0), abs(n0))
    s1 = atol + rtol * max(abs(g0), abs(y1), abs(n1))
    s2 = 1e-300 + rtol * max(abs(y2), abs(n2))
    s3 = 1e-300 + rtol * max(abs(y3), abs(n3))
    q5 = (e50 / s0) ** 2 + (e51 / s1) ** 2 + (e52 / s2) ** 2 + (e53 / s3) ** 2
    if method == DOP853:
        q3 = (e30 / s0) ** 2 + (e31 / s1) ** 2 + (e32 / s2) ** 2 + (e33 / s3) ** 2
        if q5 == 0.0 and q3 == 0.0:
            err = 0.0
        else:
            err = abs(h) * q5 / math.sqrt((q5 + 0.01 * q3) * 4.0)
    else:
        err = math.sqrt(0.25 * q5)
    return n0, n1, n2, n3, f0, f1, f2, f3, err


@njit(cache=True)
def _dense_coeffs(method, t, h, y0, y1, y2, y3, k10, k11, k12, k13, a):
    """Dense output of dw_g and dw_h over [t, t + h] as F0..F6 of each (see ``_dense``)."""
    if method == DOP853:
        return _dense8(t, h, y0, y1, y2, y3, k10, k11, k12, k13, a)
    n0, n1, _n2, _n3, f0, f1, _f2, _f3, _e0, _e1, _e2, _e3, r50, r51 = _step(
        t, h, y0, y1, y2, y3, k10, k11, k12, k13, a)
    # dopri5's contd5 in the same nested form
    d0 = n0 - y0
    b0 = h * k10 - d0
    d1 = n1 - y1
    b1 = h * k11 - d1
    return (d0, b0, d0 - h * f0 - b0, r50, 0.0, 0.0, 0.0, d1, b1, d1 - h * f1 - b1, r51, 0.0, 0.0, 0.0)


@njit(cache=True, inline="always")
def _dense(x, ya, c0, c1, c2, c3, c4, c5, c6):
    """ya + x (F0 + (1-x)(F1 + x(F2 + (1-x)(F3 + x(F4 + (1-x)(F5 + x F6)))))), x in [0, 1]."""
    x1 = 1.0 - x
    return ya + x * (c0 + x1 * (c1 + x * (c2 + x1 * (c3 + x * (c4 + x1 * (c5 + x * c6))))))


@njit(cache=True, inline="always")
def _event_value(k, y0, y1, g0, wg0, wh0):
    """Event k (0 gap, 1 gear speed, 2 hub speed) as a function of the state."""
    if k == 0:
        return g0 + (y0 - y1)
    if k == 1:
        return wg0 + y0
    return wh0 + y1


@njit(cache=True)
def _dense_event(k, s, x, y0, y1, c, g0, wg0, wh0):
    return s * _event_value(k, _dense(x, y0, c[0], c[1], c[2], c[3], c[4], c[5], c[6]),
                            _dense(x, y1, c[7], c[8], c[9], c[10], c[11], c[12], c[13]), g0, wg0, wh0)


@njit(cache=True)
def _dense_root(k, s, lo, hi, y0, y1, c, g0, wg0, wh0):
    """Root in theta of event k (s e > 0 at lo, <= 0 at hi) on the dense output, by Illinois iteration."""
    fa = _dense_event(k, s, lo, y0, y1, c, g0, wg0, wh0)
    fb = _dense_event(k, s, hi, y0, y1, c, g0, wg0, wh0)
    if fb > 0.0:
        return -1.0
    side = 0
    for _ in range(100):
        if hi - lo <= 1e-15:
            break
        den = fa - fb
        th = (fa * hi - fb * lo) / den if den != 0.0 else 0.5 * (lo + hi)
        if not (lo < th < hi):
            th = 0.5 * (lo + hi)
        ft = _dense_event(k, s, th, y0, y1, c, g0, wg0, wh0)
        if ft == 0.0:
            return th
        if ft > 0.0:
            lo, fa = th, ft
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            hi, fb = th, ft
            if side == -1:
                fa *= 0.5
            side = -1
    return hi


@njit(cache=True)
def _pick_event(method, t, h, y0, y1, y2, y3, n0, n1, k10, k11, k12, k13, f0, f1, a, g0, wg0, wh0, sgn):
    """The first event inside the step [t, t + h]: (k, theta) or (-1, 0).

    Cheap test first (sign at the step end, dip of the cubic Hermite interpolant);
    only a candidate step pays for the dense output and the root search.
    """
    his = (-1.0, -1.0, -1.0)
    any_c = False
    for k in range(3):
        s = sgn if k == 0 else 1.0
        ea = s * _event_value(k, y0, y1, g0, wg0, wh0)
        eb = s * _event_value(k, n0, n1, g0, wg0, wh0)
        if k == 0:
            da, db = s * h * (k10 - k11), s * h * (f0 - f1)
        elif k == 1:
            da, db = h * k10, h * f0
        else:
            da, db = h * k11, h * f1
        hi = -1.0
        if eb <= 0.0:
            hi = 1.0
        else:
            hi = hermite_dip(ea, eb, da, db)
        if hi > 0.0:
            any_c = True
            if k == 0:
                his = (hi, his[1], his[2])
            elif k == 1:
                his = (his[0], hi, his[2])
            else:
                his = (his[0], his[1], hi)
    if not any_c:
        return -1, 0.0
    c = _dense_coeffs(method, t, h, y0, y1, y2, y3, k10, k11, k12, k13, a)
    best_k = -1
    best_th = 2.0
    for k in range(3):
        hi = his[k]
        if hi <= 0.0:
            continue
        s = sgn if k == 0 else 1.0
        th = _dense_root(k, s, 0.0, hi, y0, y1, c, g0, wg0, wh0)
        if th < 0.0 and hi < 1.0:
            continue                    # the Hermite dip is not confirmed by the dense output
        if th < 0.0:
            th = 1.0                    # sign change at the step end (dense output rounding)
        if th < best_th:
            best_th = th
            best_k = k
    return best_k, best_th


@njit(cache=True)
def _polish(method, k, t, h_max, th, y0, y1, y2, y3, k10, k11, k12, k13, a, g0, wg0, wh0, rtol, atol):
    """Newton iteration for the event time on fresh steps from the accepted point t.

    Returns (t_event, state at t_event (4)).
    """
    hs = th * h_max
    if hs <= 0.0:
        hs = 1e-3 * h_max
    n0, n1, n2, n3 = y0, y1, y2, y3
    for _ in range(8):
        n0, n1, n2, n3, d0, d1, _d2, _d3, _err = _advance(method, t, hs, y0, y1, y2, y3, k10, k11, k12, k13, a,
                                                           g0, rtol, atol)
        e = _event_value(k, n0, n1, g0, wg0, wh0)
        if k == 0:
            de = d0 - d1
        elif k == 1:
            de = d0
        else:
            de = d1
        if e == 0.0 or de == 0.0 or not math.isfinite(de):
            break
        hn = min(max(hs - e / de, 0.0), h_max)
        if abs(hn - hs) <= 4.0 * _EPS * (t + hs):
            break
        hs = hn
    return t + hs, n0, n1, n2, n3


@njit(cache=True)
def _force_segment(j, tt, ff, scale):
    """Segment j of a piecewise-linear table: (start, end, F at start, slope) [s], [s], [N], [N/s].

    Segment 0 is (-inf, tt[0]] (held at ff[0]; its start is given as tt[0], where the
    constant is anchored); segment j is [tt[j-1], tt[j]].
    """
    if j == 0:
        return tt[0], tt[0], ff[0] * scale, 0.0
    t_a, t_b = tt[j - 1], tt[j]
    f_a = ff[j - 1] * scale
    return t_a, t_b, f_a, (ff[j] * scale - f_a) / (t_b - t_a)


#: Columns of a recorded step: t, h, dw_g at t, its F0..F6, dw_h at t, its F0..F6.
REC_COLUMNS = 18


@njit(cache=True)
def _solve_piecewise(tt, ff, scale, g0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol,
                     method, rec, max_rec):
    """One shift with the piecewise-linear force ``scale * interp(t, tt, ff)`` (held outside).

    Returns (status, reason, t_sync, t_end, dw_g, dw_h, Q_gap, Q_hub, t_last, dw_g(t_last),
    dw_h(t_last), n_rec, Ts, Tf, Theta_gap, Theta_h, Theta_g): t_last and the speed changes
    there say where the closed form took over (t_last = -1 if it did not); Q are the
    quadratures up to t_last, the Theta the angle integrals of the constant-force tail
    after it [rad], and Ts, Tf its torques [N m]. ``rec`` (max_rec x REC_COLUMNS)
    receives each accepted step's dense output, for traces.
    """
    m = tt.shape[0]
    wg0 = wh0 + g0
    ag_j, bg_j, sg_j = a_g / j_g, b_g / j_g, sp / j_g
    sh_j, k2_j, k1_j, k0_j = (sp - fp) / j_h, k2 / j_h, k1 / j_h, k0 / j_h
    sgn = 1.0 if g0 > 0.0 else -1.0
    expo = -0.125 if method == DOP853 else -0.2
    y0 = y1 = y2 = y3 = 0.0
    t = 0.0
    n_rec = 0
    if g0 == 0.0:
        return SYNCED, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0, 0.0, 0.0, 0.0, 0.0, 0.0
    past = False                         # the horizon has been passed (classification only)
    h_out = (0.0, 0.0, 0.0, 0.0)         # state at the horizon
    h = -1.0
    steps = 0
    t_last = tt[m - 1]
    j = 0
    while j < m and t < t_last:
        t_a, t_b, f_a, slope = _force_segment(j, tt, ff, scale)
        j += 1
        if t_b <= t:
            continue
        seg_end = t_b
        while t < seg_end:
            t_stop = seg_end
            if not past and horizon < t_stop:
                t_stop = horizon
            a = (f_a, t_a, slope, g0, wg0, wh0, ag_j, bg_j, sg_j, sh_j, k2_j, k1_j, k0_j)
            k10, k11, k12, k13 = _rhs(t, y0, y1, a)
            if h <= 0.0:
                # initial step (Hairer, Norsett & Wanner II.4), with the gap as the size of the state
                # (the speed changes start at 0)
                sc0 = atol + rtol * abs(g0)
                d0 = abs(g0) / sc0
                d1 = math.sqrt(0.5 * ((k10 / sc0) ** 2 + (k11 / sc0) ** 2))
                h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
                h0 = min(h0, t_stop - t)
                e0, e1, _, _ = _rhs(t + h0, y0 + h0 * k10, y1 + h0 * k11, a)
                d2 = math.sqrt(0.5 * (((e0 - k10) / sc0) ** 2 + ((e1 - k11) / sc0) ** 2)) / h0
                dm = max(d1, d2)
                h1 = max(1e-6, h0 * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** (-expo)
                h = min(100.0 * h0, h1)
            while t < t_stop:
                last = False
                if t + 1.01 * h >= t_stop:
                    hh = t_stop - t
                    last = True
                else:
                    hh = h
                n0, n1, n2, n3, f0, f1, f2, f3, err = _advance(method, t, hh, y0, y1, y2, y3, k10, k11, k12, k13,
                                                               a, g0, rtol, atol)
                steps += 1
                if steps > MAX_STEPS:
                    return INVALID, 6, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, -1.0, 0.0, \
                        0.0, n_rec, 0.0, 0.0, 0.0, 0.0, 0.0
                if not (err <= 1.0):
                    fac = 0.2 if not (err < _INF) else max(0.2, 0.9 * err ** expo)
                    h = hh * fac
                    continue
                # accepted: events inside [t, t + hh]?
                kev, th = _pick_event(method, t, hh, y0, y1, y2, y3, n0, n1, k10, k11, k12, k13, f0, f1, a,
                                      g0, wg0, wh0, sgn)
                if n_rec < max_rec:
                    c = _dense_coeffs(method, t, hh, y0, y1, y2, y3, k10, k11, k12, k13, a)
                    rec[n_rec, 0] = t
                    rec[n_rec, 1] = hh
                    rec[n_rec, 2] = y0
                    rec[n_rec, 10] = y1
                    for q in range(7):
                        rec[n_rec, 3 + q] = c[q]
                        rec[n_rec, 11 + q] = c[7 + q]
                    n_rec += 1
                if kev >= 0:
                    te, p0, p1, p2, p3 = _polish(method, kev, t, hh, th, y0, y1, y2, y3, k10, k11, k12, k13, a,
                                                 g0, wg0, wh0, rtol, atol)
                    if past:
                        if kev == 0:
                            return NOT_WITHIN_HORIZON, 1, math.nan, horizon, h_out[0], h_out[1], h_out[2], \
                                h_out[3], -1.0, 0.0, 0.0, n_rec, 0.0, 0.0, 0.0, 0.0, 0.0
                        return NEVER, 1 + kev, math.nan, horizon, h_out[0], h_out[1], h_out[2], h_out[3], \
                            -1.0, 0.0, 0.0, n_rec, 0.0, 0.0, 0.0, 0.0, 0.0
                    if kev == 0:
                        return SYNCED, 0, te, te, p0, p1, p2, p3, -1.0, 0.0, 0.0, n_rec, 0.0, 0.0, 0.0, 0.0, 0.0
                    return NEVER, 1 + kev, math.nan, te, p0, p1, p2, p3, -1.0, 0.0, 0.0, n_rec, 0.0, 0.0, 0.0, \
                        0.0, 0.0
                # the next step (Hairer's controller: safety 0.9, factor in [0.2, 10])
                fac = 10.0 if err == 0.0 else min(10.0, max(0.2, 0.9 * err ** expo))
                if not (last and hh < h):
                    h = hh * fac
                else:
                    h = max(h, hh * fac)     # a step shortened to land on a boundary says little
                t = t_stop if last else t + hh
                y0, y1, y2, y3 = n0, n1, n2, n3
                k10, k11, k12, k13 = f0, f1, f2, f3
            if not past and t >= horizon:
                past = True
                h_out = (y0, y1, y2, y3)
    # from t_last on the force is constant: the closed form finishes the run
    f_c = ff[m - 1] * scale
    ts_c = sp * f_c
    tf_c = fp * f_c
    t0 = max(t_last, 0.0)
    gap_c = g0 + (y0 - y1)
    wh_c = wh0 + y1
    if past:
        st, rs, _ts, _te, _pg, _ph, _dg, _dh = _cf.solve_one(gap_c, wh_c, a_g, b_g, j_g, ts_c, j_h, k2, k1, k0,
                                                              tf_c, _INF)
        if st == SYNCED:
            return NOT_WITHIN_HORIZON, 1, math.nan, horizon, h_out[0], h_out[1], h_out[2], h_out[3], \
                -1.0, 0.0, 0.0, n_rec, 0.0, 0.0, 0.0, 0.0, 0.0
        return NEVER, rs, math.nan, horizon, h_out[0], h_out[1], h_out[2], h_out[3], -1.0, 0.0, 0.0, n_rec, \
            0.0, 0.0, 0.0, 0.0, 0.0
    st, rs, ts_rel, te_rel, psig, psih, dg, dh = _cf.solve_one(gap_c, wh_c, a_g, b_g, j_g, ts_c, j_h, k2, k1,
                                                                k0, tf_c, horizon - t0)
    # angle integrals of the constant-force tail, as the closed form forms them
    th_gap = gap_c * te_rel + psig - psih
    th_h = wh_c * te_rel + psih
    th_g = (wh0 + g0 + y0) * te_rel + psig
    t_sync = t0 + ts_rel if st == SYNCED else math.nan
    t_end = t0 + te_rel
    if st == NOT_WITHIN_HORIZON:
        t_end = horizon
    return st, rs, t_sync, t_end, y0 + dg, y1 + dh, y2, y3, t0, y0, y1, n_rec, ts_c, tf_c, th_gap, th_h, th_g


@njit(cache=True)
def _energies(sp, fp, j_g, j_h, wg0, wh0, dwg, dwh, q_gap, q_hub, ts_c, tf_c, th_gap, th_h, th_g):
    """End speeds and energies (the closed form's identities, Eqs. 18-20) from the quadratures
    of the varying part and the angle integrals of the constant tail.

    Returns (w_g, w_h, cone, fork, engine drag, car drag, dE_k engine, dE_k car).
    With no varying part (Q = 0) every expression reduces to the closed form's own.
    """
    wg1 = wg0 + dwg
    wh1 = wh0 + dwh
    dekg = 0.5 * j_g * dwg * (wg1 + wg0)
    dekh = 0.5 * j_h * dwh * (wh1 + wh0)
    cone = max(sp * q_gap + ts_c * th_gap, 0.0)
    fork = fp * q_hub + tf_c * th_h
    # J_g w_g w_g' = (-tau_s - tau_D,g) w_g and J_h w_h w_h' = (tau_s - tau_f - tau_D,h) w_h, integrated
    drag_g = -dekg - (sp * (q_gap + q_hub) + ts_c * th_g) + 0.0
    drag_h = ((sp - fp) * q_hub + (ts_c - tf_c) * th_h) - dekh + 0.0
    return wg1, wh1, cone, fork, drag_g, drag_h, dekg, dekh


@njit(cache=True)
def _finite(x):
    return x == x and abs(x) != _INF


@njit(cache=True)
def _row(i, tt, ff, scale, gap0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol, method, rec,
         status, reason, out):
    """Solve row i and write status, reason and the OUTPUT_KEYS columns of ``out``."""
    ok = status[i] != INVALID and horizon[i] > 0.0 and scale == scale and abs(scale) != _INF
    for x in (gap0[i], wh0[i], a_g[i], b_g[i], j_g[i], sp[i], j_h[i], k2[i], k1[i], k0[i], fp[i]):
        if not _finite(x):
            ok = False
    for k in range(tt.shape[0]):
        if not (_finite(tt[k]) and _finite(ff[k] * scale)):
            ok = False
    if not ok:
        status[i] = INVALID
        reason[i] = 6
        for k in range(out.shape[0]):
            out[k, i] = math.nan
        return
    st, rs, t_sync, t_end, dwg, dwh, q_gap, q_hub, _t0, _y0, _y1, _n, ts_c, tf_c, th_gap, th_h, th_g = \
        _solve_piecewise(tt, ff, scale, gap0[i], wh0[i], a_g[i], b_g[i], j_g[i], sp[i], j_h[i], k2[i], k1[i],
                         k0[i], fp[i], horizon[i], rtol, atol, method, rec, 0)
    status[i] = st
    reason[i] = rs
    if st == INVALID:
        for k in range(out.shape[0]):
            out[k, i] = math.nan
        return
    e = _energies(sp[i], fp[i], j_g[i], j_h[i], wh0[i] + gap0[i], wh0[i], dwg, dwh, q_gap, q_hub, ts_c, tf_c,
                  th_gap, th_h, th_g)
    out[0, i] = t_sync
    out[1, i] = t_end
    for k in range(8):
        out[2 + k, i] = e[k]


@njit(cache=True)
def _ramp_row(i, gap0, wh0, a_g, b_g, j_g, sp, ts, j_h, k2, k1, k0, fp, tf, force, rise, horizon, rtol, atol,
              method, status, reason, out, outs, rec, tables):
    if rise[i] == 0.0:
        # a step: the closed form's own row, so the result is identical to it (``outs``: the rows
        # of ``out``, made once per call: a view per row would cost reference counting per row)
        _cf.solve_row(i, gap0, wh0, a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf, horizon, status, reason,
                       outs[0], outs[1], outs[2], outs[3], outs[4], outs[5], outs[6], outs[7], outs[8], outs[9])
        return
    if not (rise[i] > 0.0 and rise[i] < _INF):
        status[i] = INVALID
        reason[i] = 6
        for k in range(out.shape[0]):
            out[k, i] = math.nan
        return
    # this row's two-point table (times, forces) in preallocated rows: no allocation per row
    tt = tables[2 * i]
    ff = tables[2 * i + 1]
    tt[0] = 0.0
    tt[1] = rise[i]
    ff[0] = 0.0
    ff[1] = force[i]
    _row(i, tt, ff, 1.0, gap0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol, method, rec,
         status, reason, out)


@njit(cache=True, parallel=True)
def _ramp_parallel(gap0, wh0, a_g, b_g, j_g, sp, ts, j_h, k2, k1, k0, fp, tf, force, rise, horizon, rtol, atol,
                   method, status, reason, out):
    rec = np.empty((0, REC_COLUMNS))
    tables = np.empty((2 * gap0.shape[0], 2))
    outs = (out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7], out[8], out[9])
    for i in prange(gap0.shape[0]):
        _ramp_row(i, gap0, wh0, a_g, b_g, j_g, sp, ts, j_h, k2, k1, k0, fp, tf, force, rise, horizon, rtol, atol,
                  method, status, reason, out, outs, rec, tables)


@njit(cache=True)
def _ramp_serial(gap0, wh0, a_g, b_g, j_g, sp, ts, j_h, k2, k1, k0, fp, tf, force, rise, horizon, rtol, atol,
                 method, status, reason, out):
    rec = np.empty((0, REC_COLUMNS))
    tables = np.empty((2 * gap0.shape[0], 2))
    outs = (out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7], out[8], out[9])
    for i in range(gap0.shape[0]):
        _ramp_row(i, gap0, wh0, a_g, b_g, j_g, sp, ts, j_h, k2, k1, k0, fp, tf, force, rise, horizon, rtol, atol,
                  method, status, reason, out, outs, rec, tables)


@njit(cache=True, parallel=True)
def _table_parallel(tt, ff, scale, gap0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol,
                    method, status, reason, out):
    rec = np.empty((0, REC_COLUMNS))
    for i in prange(gap0.shape[0]):
        _row(i, tt, ff, scale[i], gap0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol, method,
             rec, status, reason, out)


@njit(cache=True)
def _table_serial(tt, ff, scale, gap0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol,
                  method, status, reason, out):
    rec = np.empty((0, REC_COLUMNS))
    for i in range(gap0.shape[0]):
        _row(i, tt, ff, scale[i], gap0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol, method,
             rec, status, reason, out)


# --------------------------------------------------------------------------- public API

def _broadcast(*values):
    arrays = [np.asarray(x, dtype=np.float64) for x in values]
    n = int(np.prod(np.broadcast_shapes(*[a.shape for a in arrays])))
    return n, [np.ascontiguousarray(a.ravel()) if a.size == n else np.full(n, a.ravel()[0]) for a in arrays]


def _check_tolerances(rtol, atol, method="DOP853"):
    from ..errors import InputError

    if method not in METHODS:
        raise InputError(f"method = {method!r}; choose one of: {', '.join(METHODS)}")
    rtol, atol = float(rtol), float(atol)
    if not (1e-15 <= rtol <= 1e-3):
        raise InputError(f"rtol = {rtol:g} is outside the allowed range [1e-15, 1e-3]")
    if not (0.0 <= atol < math.inf):
        raise InputError(f"atol = {atol:g} rad/s is outside the allowed range [0, inf) rad/s")
    return rtol, atol, METHODS[method]


def _pack(status, reason, out):
    result = {"status": status, "reason": reason}
    result.update(zip(OUTPUT_KEYS, out))
    return result


def solve_ramp_batch(gap0, wh0, a_g, b_g, j_g, sync_torque_per_force, j_h, k2, k1, k0, fork_torque_per_force,
                     fork_force, rise_time, horizon, *, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, method="DOP853",
                     invalid=None):
    """Solve many shifts whose fork force rises linearly to a constant.

    F(t) = fork_force min(t / rise_time, 1); ``rise_time`` = 0 is a step (the
    closed form runs: identical to :func:`closed_form.solve_constant_force`).

    Parameters
    ----------
    gap0, wh0 : array_like
        Initial gap w_g0 - w_h0 and initial hub speed. [rad/s]
    a_g, b_g : array_like
        Gear-side drag, tau_D,g = a_g w_g + b_g. [N m s], [N m]
    j_g : array_like
        Gear-side inertia J_g. [kg m^2]
    sync_torque_per_force : array_like
        Signed synchronization torque per newton (positive in an upshift). [N m / N]
    j_h : array_like
        Hub-side inertia J_h. [kg m^2]
    k2, k1, k0 : array_like
        Car drag on the hub, tau_D,h = k2 w^2 + k1 w + k0. [N m s^2], [N m s], [N m]
    fork_torque_per_force : array_like
        Fork friction torque per newton. [N m / N]
    fork_force : array_like
        Force reached at the end of the ramp and then held. [N]
    rise_time : array_like
        Duration of the ramp (>= 0). [s]
    horizon : array_like
        Longest time simulated (> 0, may be inf). [s]
    rtol : float
        Relative tolerance of the local error of the speed changes. [-]
    atol : float
        Absolute tolerance of the same. [rad/s]
    method : {"DOP853", "RK45"}
        The Runge-Kutta pair: Dormand-Prince 8(5,3) (default: fewer steps at tight
        tolerances, see benchmarks/bench_event.py) or 5(4).
    invalid : array_like of bool, optional
        Rows to skip (status ``invalid``).

    Returns
    -------
    dict of arrays
        ``status``, ``reason`` (int8 codes into :data:`STATUS_NAMES` and
        :data:`REASON_TEXT`), and ``t_sync`` [s] (NaN unless synced), ``t_end``
        [s], ``omega_gear_end``, ``omega_hub_end`` [rad/s],
        ``cone_friction_energy``, ``fork_loss_energy``, ``engine_drag_energy``,
        ``car_drag_energy``, ``engine_kinetic_change``, ``car_kinetic_change``
        [J], as :func:`closed_form.solve_constant_force`.
    """
    rtol, atol, meth = _check_tolerances(rtol, atol, method)
    n, (g0, w0, ag, bg, jg, sp, jh, c2, c1, c0, fp, force, rise, hor) = _broadcast(
        gap0, wh0, a_g, b_g, j_g, sync_torque_per_force, j_h, k2, k1, k0, fork_torque_per_force, fork_force,
        rise_time, horizon)
    ts = sp * force          # the closed form's coefficients at the held force, as ShiftCoefficients.kernel_args
    tf = fp * force
    if not np.any(rise != 0.0):
        # every row a step: the closed form itself (rows with rise 0 in a mixed batch run its row kernel)
        return _cf.solve_constant_force(g0, w0, ag, bg, jg, ts, jh, c2, c1, c0, tf, hor, invalid=invalid)
    status = np.zeros(n, dtype=np.int8)
    if invalid is not None:
        status[np.ravel(np.broadcast_to(invalid, (n,)))] = INVALID
    reason = np.zeros(n, dtype=np.int8)
    out = np.empty((len(OUTPUT_KEYS), n))
    kernel = _ramp_parallel if n >= PARALLEL_THRESHOLD else _ramp_serial
    kernel(g0, w0, ag, bg, jg, sp, ts, jh, c2, c1, c0, fp, tf, force, rise, hor, rtol, atol, meth, status, reason,
           out)
    return _pack(status, reason, out)


def _table_arrays(times, forces):
    from ..errors import InputError

    try:
        tt = np.ascontiguousarray(np.asarray(times, dtype=np.float64).ravel())
        ff = np.ascontiguousarray(np.asarray(forces, dtype=np.float64).ravel())
    except (TypeError, ValueError):
        raise InputError("fork force table: times [s] and forces [N] must be numbers") from None
    if tt.size != ff.size:
        raise InputError(f"fork force table: {tt.size} times but {ff.size} forces; they must match")
    if tt.size < 1:
        raise InputError("fork force table is empty")
    if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(ff))):
        raise InputError("fork force table contains NaN or infinite values")
    if np.any(np.diff(tt) <= 0):
        raise InputError("fork force table: times must be strictly increasing")
    if np.any(ff < 0):
        raise InputError(f"fork force table: force {ff.min():g} N is outside the allowed range >= 0 N")
    return tt, ff


def solve_table_batch(gap0, wh0, a_g, b_g, j_g, sync_torque_per_force, j_h, k2, k1, k0, fork_torque_per_force,
                      times, forces, horizon, *, scale=1.0, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, method="DOP853",
                      invalid=None):
    """Solve many shifts under one force table, optionally scaled per row.

    F_i(t) = scale_i interp(t, times, forces): linear between the points,
    held at the first value before the first point and at the last value
    after the last. Every table point is a step boundary; after the last one
    the closed form finishes the run exactly.

    Parameters
    ----------
    gap0 ... fork_torque_per_force : array_like
        As :func:`solve_ramp_batch`.
    times : array_like
        Table times, strictly increasing. [s]
    forces : array_like
        Table forces (>= 0); newtons when ``scale`` is 1. [N] (or [-] with a scale in N)
    horizon : array_like
        Longest time simulated. [s]
    scale : array_like
        Per-row factor on the table forces, e.g. ``fork_force_n`` for a table
        normalized to 1. [-] (or [N])
    rtol, atol, method, invalid
        As :func:`solve_ramp_batch`.

    Returns
    -------
    dict of arrays, as :func:`solve_ramp_batch`.
    """
    rtol, atol, meth = _check_tolerances(rtol, atol, method)
    tt, ff = _table_arrays(times, forces)
    n, (g0, w0, ag, bg, jg, sp, jh, c2, c1, c0, fp, sc, hor) = _broadcast(
        gap0, wh0, a_g, b_g, j_g, sync_torque_per_force, j_h, k2, k1, k0, fork_torque_per_force, scale, horizon)
    status = np.zeros(n, dtype=np.int8)
    if invalid is not None:
        status[np.ravel(np.broadcast_to(invalid, (n,)))] = INVALID
    reason = np.zeros(n, dtype=np.int8)
    out = np.empty((len(OUTPUT_KEYS), n))
    kernel = _table_parallel if n >= PARALLEL_THRESHOLD else _table_serial
    kernel(tt, ff, sc, g0, w0, ag, bg, jg, sp, jh, c2, c1, c0, fp, hor, rtol, atol, meth, status, reason, out)
    return _pack(status, reason, out)


def coefficient_arrays(c):
    """The coefficient arguments of the solvers here, in order, from a
    :class:`synchrosim.model.ShiftCoefficients`: gap0, wh0, a_g, b_g, j_g,
    sync_torque_per_force, j_h, k2, k1, k0, fork_torque_per_force (SI)."""
    return (c.gap0, c.omega_hub0, c.gear_drag_linear, c.gear_drag_constant, c.gear_inertia,
            c.sync_torque_per_force, c.hub_inertia, c.hub_drag_quadratic, c.hub_drag_linear,
            c.hub_drag_constant, c.fork_torque_per_force)


def ramp_table(fork_force, rise_time):
    """The (times [s], forces [N]) table of a ramp to ``fork_force`` [N] in ``rise_time`` [s] (> 0)."""
    return np.array([0.0, float(rise_time)]), np.array([0.0, float(fork_force)])


@njit(cache=True)
def _traces_kernel(tt, ff, scale, g0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol, method, rec,
                   n_points, times_in, out_sc, out_t, out_g, out_h, out_f):
    st, rs, t_sync, t_end, dwg, dwh, q_gap, q_hub, t0, y0c, y1c, n_rec, ts_c, tf_c, th_gap, th_h, th_g = \
        _solve_piecewise(tt, ff, scale, g0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, horizon, rtol, atol,
                         method, rec, rec.shape[0])
    out_sc[0] = st
    out_sc[1] = rs
    out_sc[2] = t_sync
    out_sc[3] = t_end
    e = _energies(sp, fp, j_g, j_h, wh0 + g0, wh0, dwg, dwh, q_gap, q_hub, ts_c, tf_c, th_gap, th_h, th_g)
    for k in range(8):
        out_sc[4 + k] = e[k]
    npt = out_t.shape[0]
    if st == INVALID:
        for k in range(npt):
            out_t[k] = out_g[k] = out_h[k] = out_f[k] = math.nan
        return
    if times_in.shape[0] == npt:
        for k in range(npt):
            out_t[k] = times_in[k]
    else:
        for k in range(npt):
            out_t[k] = t_end * k / (npt - 1) if npt > 1 else 0.0
        if npt > 1:
            out_t[npt - 1] = t_end
    wg0 = wh0 + g0
    m = tt.shape[0]
    # closed-form tail from t0 (if reached)
    ts_c = sp * (ff[m - 1] * scale)
    tf_c = fp * (ff[m - 1] * scale)
    wg_c = wg0 + y0c
    wh_c = wh0 + y1c
    _ag, _bg, _cg, qg, pg, s2g, _ah, _bh, _ch, qh, ph, s2h = _cf.sides(wg_c, wh_c, a_g, b_g, j_g, ts_c, j_h,
                                                                      k2, k1, k0, tf_c)
    r = 0
    for k in range(npt):
        t = out_t[k]
        # force
        if t <= tt[0]:
            out_f[k] = ff[0] * scale
        elif t >= tt[m - 1]:
            out_f[k] = ff[m - 1] * scale
        else:
            jj = np.searchsorted(tt, t) - 1
            out_f[k] = (ff[jj] + (ff[jj + 1] - ff[jj]) * (t - tt[jj]) / (tt[jj + 1] - tt[jj])) * scale
        if t0 >= 0.0 and t >= t0:
            out_g[k] = wg_c + _cf.delta_speed(qg, pg, s2g, t - t0)
            out_h[k] = wh_c + _cf.delta_speed(qh, ph, s2h, t - t0)
            continue
        while r + 1 < n_rec and rec[r + 1, 0] <= t:
            r += 1
        if n_rec == 0:
            out_g[k] = wg0
            out_h[k] = wh0
            continue
        h = rec[r, 1]
        th = (t - rec[r, 0]) / h if h > 0.0 else 0.0
        th = min(max(th, 0.0), 1.0)
        out_g[k] = wg0 + _dense(th, rec[r, 2], rec[r, 3], rec[r, 4], rec[r, 5], rec[r, 6], rec[r, 7], rec[r, 8],
                                rec[r, 9])
        out_h[k] = wh0 + _dense(th, rec[r, 10], rec[r, 11], rec[r, 12], rec[r, 13], rec[r, 14], rec[r, 15],
                                rec[r, 16], rec[r, 17])
    if st == SYNCED and npt > 1:
        out_h[npt - 1] = out_g[npt - 1]


def solve_piecewise_traces(gap0, wh0, a_g, b_g, j_g, sync_torque_per_force, j_h, k2, k1, k0,
                           fork_torque_per_force, times, forces, horizon, *, scale=1.0, n_points=400,
                           trace_times=None, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, method="DOP853",
                           max_steps=20_000):
    """One shift under a force table (a ramp: :func:`ramp_table`), with speed traces from one solve.

    Coefficients are scalars, as :func:`solve_ramp_batch`. The traces are
    sampled at ``n_points`` equally spaced times from 0 to the end of the run
    (or at ``trace_times`` [s], sorted, within [0, t_end]) from the integrator's
    dense output and, after the last table point, from the closed form. Up to
    ``max_steps`` steps are recorded for the traces.

    Returns
    -------
    dict
        The scalars of :func:`solve_ramp_batch` (``status`` and ``reason`` as
        names and texts, ``status_code``, ``reason_code``) and the arrays
        ``time`` [s], ``omega_gear``, ``omega_hub`` [rad/s] and ``fork_force`` [N].
    """
    rtol, atol, meth = _check_tolerances(rtol, atol, method)
    tt, ff = _table_arrays(times, forces)
    if trace_times is not None:
        grid = np.ascontiguousarray(np.asarray(trace_times, dtype=np.float64).ravel())
        npt = grid.size
    else:
        npt = int(n_points)
        grid = np.empty(0)
    rec = np.empty((int(max_steps), REC_COLUMNS))
    out_sc = np.empty(12)
    out_t, out_g, out_h, out_f = (np.empty(npt) for _ in range(4))
    sp, fp = float(sync_torque_per_force), float(fork_torque_per_force)
    g0, w0 = float(gap0), float(wh0)
    _traces_kernel(tt, ff, float(scale), g0, w0, float(a_g), float(b_g), float(j_g), sp, float(j_h),
                   float(k2), float(k1), float(k0), fp, float(horizon), rtol, atol, meth, rec, npt, grid, out_sc,
                   out_t, out_g, out_h, out_f)
    st, rs = int(out_sc[0]), int(out_sc[1])
    res = {"status": STATUS_NAMES[st], "reason": REASON_TEXT[rs], "status_code": st, "reason_code": rs}
    res.update(zip(OUTPUT_KEYS, (float(x) for x in out_sc[2:12])))
    res.update({"time": out_t, "omega_gear": out_g, "omega_hub": out_h, "fork_force": out_f})
    return res
