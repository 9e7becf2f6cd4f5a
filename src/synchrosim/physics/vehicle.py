"""Vehicle and engine inertia and drag reflected onto the synchronizer, Eqs. (10)-(16).

The hub (output) side carries the car: its mass reflected through the wheel
radius R_w and final drive r_FD, with rolling resistance and air drag. The gear
side carries the engine, reflected through the ratio r_ET of the target gear.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "reflected_car_inertia", "rolling_resistance_coefficient", "rolling_resistance_force",
    "air_drag_force", "reflected_car_drag", "reflected_car_drag_coefficients",
    "reflected_engine_inertia", "reflected_engine_drag", "reflected_engine_drag_coefficients",
    "engine_coast_down", "engine_coast_down_constants",
]

#: Engine drag reflection laws (SEED_NOTES 1). ``"thesis"`` is Table 3 / Appendix C:
#: tau_D,g = c1 r w_g + c0 r. ``"consistent"`` reflects c0 + c1 w_E through r:
#: tau_D,g = c1 r^2 w_g + c0 r.
ENGINE_DRAG_REFLECTIONS = ("thesis", "consistent")


def reflected_car_inertia(car_mass, wheel_radius, final_drive_ratio):
    r"""Car inertia reflected on the synchronizer hub J_h, Eq. (10).

    .. math:: J_h = m_{car} (R_w / r_{FD})^2

    Parameters
    ----------
    car_mass : array_like
        Vehicle mass m_car. [kg]
    wheel_radius : array_like
        Wheel radius R_w. [m]
    final_drive_ratio : array_like
        Final drive ratio r_FD. [-]

    Returns
    -------
    J_h. [kg m^2]

    Examples
    --------
    Table 3 follows from m = 1548 kg, R_w = 0.36521 m, r_FD = 5.354 (SEED_NOTES):

    >>> round(float(reflected_car_inertia(1548.0, 0.36521, 5.354)), 4)
    7.2028
    """
    return car_mass * (wheel_radius / final_drive_ratio) ** 2


def rolling_resistance_coefficient(car_speed, constant, slope):
    """Rolling resistance coefficient, linear in speed (Fig. 5-2).

    C_rr(v) = constant + slope * v, as a plain fraction (the thesis quotes it in
    kg/Mg, i.e. thousandths: 9.266 kg/Mg = 0.009266).

    Parameters
    ----------
    car_speed : array_like
        Car speed v_car. [m/s]
    constant : array_like
        C_rr at standstill. [-]
    slope : array_like
        Change of C_rr with speed. [s/m]

    Returns
    -------
    C_rr. [-]

    >>> round(float(rolling_resistance_coefficient(10.0, 9.266e-3, 0.148e-3)) * 1000, 3)  # kg/Mg
    10.746
    """
    return constant + slope * car_speed


def rolling_resistance_force(car_speed, car_mass, constant, slope, gravity=9.81):
    """Rolling resistance force of the tires, Eq. (11): F = C_rr(v) m g.

    Parameters
    ----------
    car_speed : array_like
        Car speed. [m/s]
    car_mass : array_like
        Vehicle mass. [kg]
    constant, slope : array_like
        C_rr(v) = constant + slope v. [-], [s/m]
    gravity : array_like
        Gravitational acceleration. [m/s^2]

    Returns
    -------
    F_D,rr. [N]

    >>> round(float(rolling_resistance_force(0.0, 1548.0, 9.266e-3, 0.148e-3)), 2)
    140.71
    """
    return rolling_resistance_coefficient(car_speed, constant, slope) * car_mass * gravity


def air_drag_force(car_speed, drag_area, air_density=1.2):
    r"""Aerodynamic drag, Eq. (12): :math:`F = \tfrac12 C_x \rho A v^2`.

    Parameters
    ----------
    car_speed : array_like
        Car speed. [m/s]
    drag_area : array_like
        Drag coefficient times frontal area C_x A_car. [m^2]
    air_density : array_like
        Air density rho. [kg/m^3]

    Returns
    -------
    F_D,air. [N]

    >>> round(float(air_drag_force(30.0, 0.719, 1.2)), 1)
    388.3
    """
    return 0.5 * drag_area * air_density * car_speed ** 2


def reflected_car_drag_coefficients(car_mass, wheel_radius, final_drive_ratio, rolling_constant,
                                    rolling_slope, drag_area, air_density=1.2, gravity=9.81):
    r"""Coefficients (k2, k1, k0) of the car drag on the hub, Eq. (14).

    .. math:: \tau_{D,h} = k_2 \omega_h^2 + k_1 \omega_h + k_0,\quad
              k_2 = \tfrac12 C_x\rho A (R_w/r_{FD})^3,\;
              k_1 = c_{rr,1} m g (R_w/r_{FD})^2,\;
              k_0 = c_{rr,0} m g (R_w/r_{FD})

    Returns
    -------
    (k2 [N m s^2], k1 [N m s], k0 [N m])

    Examples
    --------
    Table 3's car drag, 0.000137 w^2 + 0.01045 w + 9.5982, to within its
    printed rounding (0.1 %):

    >>> k2, k1, k0 = reflected_car_drag_coefficients(1548, 0.36521, 5.354, 9.266e-3, 0.148e-3, 0.719)
    >>> [bool(abs(k / ref - 1) < 1e-3) for k, ref in zip((k2, k1, k0), (0.000137, 0.01045, 9.5982))]
    [True, True, True]
    """
    r = wheel_radius / final_drive_ratio
    weight = car_mass * gravity
    k2 = 0.5 * drag_area * air_density * r ** 3
    k1 = rolling_slope * weight * r ** 2
    k0 = rolling_constant * weight * r
    return k2, k1, k0


def reflected_car_drag(hub_speed, quadratic, linear, constant):
    """Car drag torque on the hub, Eqs. (13)-(14): k2 w_h^2 + k1 w_h + k0.

    Parameters
    ----------
    hub_speed : array_like
        Hub angular speed w_h. [rad/s]
    quadratic, linear, constant : array_like
        k2 [N m s^2], k1 [N m s], k0 [N m] (Table 3 or
        :func:`reflected_car_drag_coefficients`).

    Returns
    -------
    tau_D,h. [N m]

    >>> round(float(reflected_car_drag(306.4, 0.000137, 0.01045, 9.5982)), 3)
    25.662
    """
    return (quadratic * hub_speed + linear) * hub_speed + constant


def reflected_engine_inertia(engine_inertia, ratio):
    """Engine inertia reflected on the gear, Eq. (15): J_g = r_ET^2 J_E.

    Parameters
    ----------
    engine_inertia : array_like
        J_E. [kg m^2]
    ratio : array_like
        Engine-to-output ratio of the gear r_ET. [-]

    Returns
    -------
    J_g. [kg m^2]

    >>> round(float(reflected_engine_inertia(0.1052, 2.185)), 4)
    0.5022
    """
    return ratio * ratio * engine_inertia


def reflected_engine_drag_coefficients(coulomb_drag, viscous_drag, ratio, reflection="thesis"):
    """Linear and constant coefficients (a_g, b_g) of the gear-side engine drag.

    tau_D,g = a_g w_g + b_g. The engine's own drag is c0 + c1 w_E (Coulomb plus
    linear, thesis 5.1.1).

    * ``"thesis"`` (Table 3, Appendix C): a_g = c1 r, b_g = c0 r.
    * ``"consistent"``: w_E = r w_g, so a_g = c1 r^2, b_g = c0 r. The thesis form
      lacks one factor r on the linear term (SEED_NOTES 1); for r > 1 it
      under-states the drag.

    Parameters
    ----------
    coulomb_drag : array_like
        Engine Coulomb drag c0. [N m]
    viscous_drag : array_like
        Engine linear drag coefficient c1. [N m s]
    ratio : array_like
        r_ET of the gear. [-]
    reflection : {"thesis", "consistent"}

    Returns
    -------
    (a_g [N m s], b_g [N m])

    >>> [round(float(x), 4) for x in reflected_engine_drag_coefficients(35.0141, 0.1526, 3.077)]
    [0.4696, 107.7384]
    >>> [round(float(x), 4) for x in reflected_engine_drag_coefficients(35.0141, 0.1526, 3.077, "consistent")]
    [1.4448, 107.7384]
    """
    if reflection == "thesis":
        a = viscous_drag * ratio
    elif reflection == "consistent":
        a = viscous_drag * ratio * ratio
    else:
        raise ValueError(f"reflection = {reflection!r}; allowed: {', '.join(ENGINE_DRAG_REFLECTIONS)}")
    return a, coulomb_drag * ratio


def reflected_engine_drag(gear_speed, coulomb_drag, viscous_drag, ratio, reflection="thesis"):
    """Engine drag torque reflected on the gear tau_D,g (Table 3).

    Parameters
    ----------
    gear_speed : array_like
        Gear speed w_g. [rad/s]
    coulomb_drag, viscous_drag, ratio, reflection
        See :func:`reflected_engine_drag_coefficients`.

    Returns
    -------
    tau_D,g. [N m]

    >>> round(float(reflected_engine_drag(100.0, 35.0141, 0.1526, 2.185)), 3)
    109.849
    """
    a, b = reflected_engine_drag_coefficients(coulomb_drag, viscous_drag, ratio, reflection)
    return a * gear_speed + b


def engine_coast_down_constants(engine_inertia, coulomb_drag, viscous_drag):
    """Asymptote and time constant of the free engine coast-down, Eq. (16).

    J_E w' = -c0 - c1 w gives w -> -c0/c1 with time constant J_E/c1.

    Returns
    -------
    (asymptote [rad/s] (negative), time constant [s])

    Examples
    --------
    Table 3 engine: the asymptote is -229.45 rad/s as printed, but the time
    constant is 0.689 s, not the printed 1.38 s (SEED_NOTES 2).

    >>> a, tau = engine_coast_down_constants(0.1052, 35.0141, 0.1526)
    >>> round(a, 2), round(tau, 3)
    (-229.45, 0.689)
    """
    return -coulomb_drag / viscous_drag, engine_inertia / viscous_drag


def engine_coast_down(time, initial_speed, engine_inertia, coulomb_drag, viscous_drag):
    r"""Engine speed coasting under its own drag, Eq. (16), in closed form.

    .. math:: \omega(t) = -\frac{c_0}{c_1} + \left(\omega_0 + \frac{c_0}{c_1}\right) e^{-t c_1/J_E}

    (The thesis prints a minus sign inside the bracket; the plus follows from
    the equation of motion, SEED_NOTES 2.) Valid while the engine turns
    (omega > 0): the Coulomb drag holds it at rest once it stops.

    Parameters
    ----------
    time : array_like
        Time from release. [s]
    initial_speed : array_like
        omega_0. [rad/s]
    engine_inertia, coulomb_drag, viscous_drag
        J_E [kg m^2], c0 [N m], c1 [N m s].

    Returns
    -------
    Engine speed, clipped at 0 once stopped. [rad/s]

    Examples
    --------
    From 9000 rpm (Fig. 5-3) the engine stops after about 1.12 s:

    >>> w0 = 9000 * np.pi / 30
    >>> [round(float(engine_coast_down(t, w0, 0.1052, 35.0141, 0.1526)), 1) for t in (0.0, 1.0, 1.2)]
    [942.5, 45.3, 0.0]
    """
    a, tau = engine_coast_down_constants(engine_inertia, coulomb_drag, viscous_drag)
    w = a + (initial_speed - a) * np.exp(-np.asarray(time) / tau)
    return np.maximum(w, 0.0)
