"""The two data fits of thesis 5.1.1: rolling resistance and engine drag."""

from __future__ import annotations

import numpy as np

__all__ = ["fit_rolling_resistance", "fit_engine_drag"]


def _as_pairs(x, y, xname, yname, minimum=2):
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"{xname} has {x.size} values but {yname} has {y.size}; they must match")
    if x.size < minimum:
        raise ValueError(f"need at least {minimum} points to fit, got {x.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{xname} and {yname} must be finite numbers")
    return x, y


def fit_rolling_resistance(car_speed, coefficient):
    """Fit C_rr(v) = constant + slope v by least squares (Fig. 5-2).

    Parameters
    ----------
    car_speed : array_like
        Car speeds. [m/s]
    coefficient : array_like
        Rolling resistance coefficients at those speeds (front/rear mean),
        as fractions. [-]

    Returns
    -------
    (constant [-], slope [s/m])

    Examples
    --------
    Points on the thesis's line 9.266 + 0.148 v kg/Mg are recovered:

    >>> v = np.array([10.0, 20.0, 30.0, 40.0, 50.0])
    >>> c0, c1 = fit_rolling_resistance(v, (9.266 + 0.148 * v) / 1000)
    >>> round(c0 * 1000, 3), round(c1 * 1000, 3)
    (9.266, 0.148)
    """
    v, c = _as_pairs(car_speed, coefficient, "car_speed", "coefficient")
    slope, constant = np.polyfit(v, c, 1)
    return float(constant), float(slope)


def fit_engine_drag(engine_speed, friction_power, cylinders_measured=4, cylinders_engine=8):
    r"""Fit the engine's Coulomb and linear drag from friction power (thesis 5.1.1).

    The friction power is P = tau omega with tau = c0 + c1 omega, so
    P = c0 omega + c1 omega^2 is fitted by least squares. Friction is taken as
    proportional to the number of cylinders: both coefficients are scaled by
    ``cylinders_engine / cylinders_measured`` (the thesis scales a 4-cylinder
    measurement to its 8-cylinder engine).

    Parameters
    ----------
    engine_speed : array_like
        Engine speeds of the measurements. [rad/s]
    friction_power : array_like
        Measured friction power at those speeds. [W]
    cylinders_measured : int
        Cylinders of the measured engine. [-]
    cylinders_engine : int
        Cylinders of the engine modelled. [-]

    Returns
    -------
    (c0 Coulomb drag [N m], c1 linear drag coefficient [N m s])

    Examples
    --------
    A 4-cylinder friction power with half of Table 3's drag, scaled to 8
    cylinders, gives Table 3's 35.0141 N m and 0.1526 N m s:

    >>> w = np.linspace(100.0, 700.0, 7)
    >>> P = (35.0141 / 2 + 0.1526 / 2 * w) * w
    >>> c0, c1 = fit_engine_drag(w, P)
    >>> round(c0, 4), round(c1, 4)
    (35.0141, 0.1526)
    """
    w, p = _as_pairs(engine_speed, friction_power, "engine_speed", "friction_power")
    if cylinders_measured <= 0 or cylinders_engine <= 0:
        raise ValueError("cylinder counts must be positive")
    design = np.column_stack([w, w * w])
    (c0, c1), *_ = np.linalg.lstsq(design, p, rcond=None)
    scale = cylinders_engine / cylinders_measured
    return float(c0 * scale), float(c1 * scale)
