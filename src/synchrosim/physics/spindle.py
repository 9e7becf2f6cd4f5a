"""The lathe spindle of the thesis's test rig (Sections 2-4, Eq. 9), as pure vectorized functions.

The spindle equation, Eq. (9) extended with a friction torque,

    J w' = tau_in(t) - D w - sgn(w) (tau_C + tau_fr(t)),

with the Coulomb law set-valued at rest (a spindle at rest sticks while
|tau_in| <= tau_C + tau_fr). The identification rig drives it with a pulled
string (tau_in = F d_spdl / 2, Appendix A); the engagement experiment brakes it
with a synchronizer (tau_fr = tau_s(F) + tau_f(F), Eqs. 4 and 8; SEED_NOTES 3).

Every function takes and returns SI quantities (numpy arrays or scalars) and
names the equation it implements; nothing here validates or reads records
(that is :mod:`synchrosim.rig.records`), and the exact integration of the
equation over sampled inputs is :func:`synchrosim.rig.models.simulate_spindle`.

Symbols (thesis nomenclature): J = J_spdl spindle inertia [kg m^2], D = D_spdl
linear drag coefficient [N m s], tau_C = tau_C,spdl Coulomb torque [N m],
w = w_spdl spindle speed [rad/s]. Reference: A. Antonini, *Characterization of
Synchronizer Performance for a Clutchless Transmission*, B.Sc. thesis, MIT, 2016.
"""

from __future__ import annotations

import numpy as np

from .synchronizer import fork_torque, synchronization_torque_per_force

__all__ = [
    "SPINDLE_PARAMETERS", "input_torque", "spindle_speed", "spindle_acceleration", "steady_state_speed",
    "coast_down_speed", "coast_down_stop_time", "braking_torque_per_force", "engagement_acceleration",
]

#: The parameters of Eq. (9): (name, SI unit, JSON key) of each.
SPINDLE_PARAMETERS = (("inertia", "kg m^2", "inertia_kg_m2"),
                      ("viscous_drag", "N m s", "viscous_drag_n_m_s"),
                      ("coulomb_torque", "N m", "coulomb_torque_n_m"))


# --------------------------------------------------------------------------- measurement conversions

def input_torque(force, spindle_diameter):
    r"""Torque of the pulled string on the spindle, Appendix A: tau_in = F d_spdl / 2.

    Parameters
    ----------
    force : array_like
        String force measured by the force sensor. [N]
    spindle_diameter : array_like
        Diameter the string is wound on. [m]

    Returns
    -------
    tau_in : Input torque. [N m]

    Examples
    --------
    Appendix A's spindle, 160.02 mm: 10 N of pull is 0.8001 N m.

    >>> round(float(input_torque(10.0, 0.16002)), 6)
    0.8001
    """
    return np.asarray(force, dtype=float) * np.asarray(spindle_diameter, dtype=float) / 2.0


def spindle_speed(sensor_speed, sensor_ratio):
    r"""Spindle speed from the rotary sensor's, Appendix A: w_spdl = w_sensor d_sensor / d_spdl.

    The sensor wheel rolls on the spindle, so the speeds are in the inverse
    ratio of the diameters.

    Parameters
    ----------
    sensor_speed : array_like
        Speed reported by the rotary motion sensor. [rad/s]
    sensor_ratio : array_like
        Sensor to spindle diameter ratio (0.3429 in Appendices A and B). [-]

    Returns
    -------
    Spindle speed. [rad/s]

    Examples
    --------
    >>> round(float(spindle_speed(10.0, 0.3429)), 4)
    3.429
    """
    return np.asarray(sensor_speed, dtype=float) * np.asarray(sensor_ratio, dtype=float)


# --------------------------------------------------------------------------- Eq. 9

def spindle_acceleration(omega, drive_torque, inertia, viscous_drag, coulomb_torque, friction_torque=0.0):
    r"""Spindle acceleration, Eq. (9) with set-valued Coulomb friction.

    .. math:: J \dot\omega = \tau_{in} - D \omega - \mathrm{sgn}(\omega)(\tau_C + \tau_{fr})

    At rest (w = 0) the spindle sticks (acceleration 0) while
    ``|tau_in| <= tau_C + tau_fr``; beyond, it starts in the direction of tau_in.

    Parameters
    ----------
    omega : array_like
        Spindle speed w_spdl. [rad/s]
    drive_torque : array_like
        Input torque tau_in (the pulled string). [N m]
    inertia : array_like
        Spindle inertia J_spdl. [kg m^2]
    viscous_drag : array_like
        Linear drag coefficient D_spdl. [N m s]
    coulomb_torque : array_like
        Coulomb torque tau_C,spdl. [N m]
    friction_torque : array_like
        Further friction opposing the rotation (the synchronizer's torque). [N m]

    Returns
    -------
    Angular acceleration. [rad/s^2]

    Examples
    --------
    Table 1, gearbox disengaged: at 10 rad/s with no input the spindle slows
    down at (0.026 * 10 + 0.18) / 0.0429 = 10.26 rad/s^2; at rest 1.0 N m
    starts it, 0.1 N m (below tau_C = 0.18 N m) does not.

    >>> round(float(spindle_acceleration(10.0, 0.0, 0.0429, 0.026, 0.18)), 2)
    -10.26
    >>> [round(float(a), 2) for a in spindle_acceleration(0.0, np.array([1.0, 0.1]), 0.0429, 0.026, 0.18)]
    [19.11, 0.0]
    """
    w = np.asarray(omega, dtype=float)
    tau = np.asarray(drive_torque, dtype=float)
    fr = coulomb_torque + np.asarray(friction_torque, dtype=float)
    moving = w != 0.0
    sign = np.where(moving, np.sign(w), np.sign(tau))
    net = np.where(moving | (np.abs(tau) > fr), tau - viscous_drag * w - sign * fr, 0.0)
    return net / inertia


def steady_state_speed(drive_torque, viscous_drag, coulomb_torque):
    r"""Speed the spindle settles at under a constant drive torque, from Eq. (9).

    .. math:: \omega_\infty = \max(\tau_{in} - \tau_C, 0) / D

    Parameters
    ----------
    drive_torque : array_like
        Constant input torque tau_in. [N m]
    viscous_drag, coulomb_torque : float
        D_spdl [N m s], tau_C,spdl [N m].

    Returns
    -------
    Steady spindle speed. [rad/s]

    Examples
    --------
    Table 1, gearbox disengaged: 1 N m holds the spindle at (1 - 0.18) / 0.026 = 31.54 rad/s.

    >>> round(float(steady_state_speed(1.0, 0.026, 0.18)), 2)
    31.54
    """
    return np.maximum(np.asarray(drive_torque, dtype=float) - coulomb_torque, 0.0) / viscous_drag


def coast_down_speed(t, omega0, inertia, viscous_drag, coulomb_torque):
    r"""Speed of the spindle coasting from w0 with no input, Eq. (9) solved.

    .. math:: \omega(t) = (\omega_0 + \tau_C/D)\, e^{-t D/J} - \tau_C/D \quad (t < t_{stop}),
              \qquad 0 \text{ after}

    Parameters
    ----------
    t : array_like
        Time since the input stopped. [s]
    omega0 : float
        Speed at t = 0 (>= 0). [rad/s]
    inertia, viscous_drag, coulomb_torque : float
        J_spdl [kg m^2], D_spdl [N m s], tau_C,spdl [N m].

    Returns
    -------
    Spindle speed. [rad/s]

    Examples
    --------
    Table 1, gearbox engaged, from 20 rad/s after 0.2 s:

    >>> round(float(coast_down_speed(0.2, 20.0, 0.0895, 0.220, 2.07)), 3)
    8.579
    """
    t = np.asarray(t, dtype=float)
    lam = viscous_drag / inertia
    # w(t) = w0 e^(-lam t) - (tau_C / J) t phi1(-lam t), written to survive D -> 0
    z = -lam * t
    phi1 = np.where(z == 0.0, 1.0, np.expm1(z) / np.where(z == 0.0, 1.0, z))
    w = omega0 * np.exp(z) - coulomb_torque / inertia * t * phi1
    return np.maximum(w, 0.0)


def coast_down_stop_time(omega0, inertia, viscous_drag, coulomb_torque):
    r"""Time for the coasting spindle to stop, Eq. (9) solved.

    .. math:: t_{stop} = \frac{J}{D} \ln\left(1 + \frac{D \omega_0}{\tau_C}\right)

    Parameters
    ----------
    omega0 : array_like
        Speed when the input stops (>= 0). [rad/s]
    inertia, viscous_drag, coulomb_torque : float
        J_spdl [kg m^2], D_spdl [N m s], tau_C,spdl > 0 [N m].

    Returns
    -------
    Time to stop. [s]

    Examples
    --------
    Table 1, gearbox disengaged, from 20 rad/s: 2.241 s.

    >>> round(float(coast_down_stop_time(20.0, 0.0429, 0.026, 0.18)), 3)
    2.241
    """
    x = viscous_drag * np.asarray(omega0, dtype=float) / coulomb_torque
    return inertia / coulomb_torque * np.asarray(omega0, dtype=float) * _log1p_over_x(x)


def _log1p_over_x(x):
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-8
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 - x / 2.0, np.log1p(safe) / safe)


# --------------------------------------------------------------------------- engagement (Section 4)

def braking_torque_per_force(mu_cone, cone_radius, cone_angle, n_cones, mu_fork, sleeve_radius,
                             include_fork=True):
    r"""Torque braking the spindle per newton of fork force, Eqs. (4) and (8).

    .. math:: (\tau_s + \tau_f) / F_f = \frac{N_c \mu_c R_c}{\sin\alpha_c} + \mu_f R_s

    Parameters
    ----------
    mu_cone, cone_radius, cone_angle, n_cones
        Cone friction [-], mean cone radius [m], cone angle [rad], number of cones [-].
    mu_fork, sleeve_radius
        Fork/sleeve friction [-], mean sleeve radius [m].
    include_fork : bool
        False leaves out the fork torque (thesis 4.2: worth about 5 % of t_sync).

    Returns
    -------
    Braking torque per unit force. [N m / N]

    Examples
    --------
    Table 2, synchronizer #1 (49.1 mm, 6.7 deg, mu 0.13, one cone; sleeve 71.0 mm, 0.12):
    0.02735 N m/N from the cone and 0.00426 N m/N from the fork.

    >>> k_all = braking_torque_per_force(0.13, 0.02455, np.radians(6.7), 1, 0.12, 0.0355)
    >>> k_cone = braking_torque_per_force(0.13, 0.02455, np.radians(6.7), 1, 0.12, 0.0355, include_fork=False)
    >>> round(float(k_cone), 5), round(float(k_all - k_cone), 5)
    (0.02735, 0.00426)
    """
    k = synchronization_torque_per_force(mu_cone, cone_radius, cone_angle, n_cones)
    if include_fork:
        k = k + fork_torque(1.0, mu_fork, sleeve_radius)
    return k


def engagement_acceleration(omega, fork_force, inertia, viscous_drag, coulomb_torque, torque_per_force):
    r"""Spindle deceleration while the synchronizer brakes it: Eq. (9) with Eqs. (4) and (8) (Section 4, SEED_NOTES 3).

    .. math:: J \dot\omega = -\tau_s(F) - \tau_f(F) - D \omega - \tau_C \qquad (\omega > 0)

    with tau_s + tau_f = k F (:func:`braking_torque_per_force`); 0 once the
    spindle has stopped (synchronized with the clamped gear).

    Parameters
    ----------
    omega : array_like
        Spindle speed. [rad/s]
    fork_force : array_like
        Fork force F (negative readings count as zero). [N]
    inertia, viscous_drag, coulomb_torque : float
        J_spdl [kg m^2], D_spdl [N m s], tau_C,spdl [N m].
    torque_per_force : float
        k = (tau_s + tau_f) / F. [N m / N]

    Returns
    -------
    Angular acceleration. [rad/s^2]

    Examples
    --------
    Table 1 (gearbox disengaged) with synchronizer #1 at 100 N and 20 rad/s:

    >>> k = braking_torque_per_force(0.13, 0.02455, np.radians(6.7), 1, 0.12, 0.0355)
    >>> round(float(engagement_acceleration(20.0, 100.0, 0.0429, 0.026, 0.18, k)), 1)
    -90.0
    """
    w = np.asarray(omega, dtype=float)
    fr = torque_per_force * np.maximum(np.asarray(fork_force, dtype=float), 0.0)
    return spindle_acceleration(w, 0.0, inertia, viscous_drag, coulomb_torque, fr)
