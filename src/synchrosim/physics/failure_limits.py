"""Failure limits of thesis section 6: ring yield and tire slip."""

from __future__ import annotations

import numpy as np

__all__ = ["ring_stress", "ring_yield_force", "tire_slip_hub_torque"]


def ring_stress(fork_force, stress_per_force):
    """Maximum blocker-ring stress, linear in fork force (FEA, Fig. 6-2).

    Parameters
    ----------
    fork_force : array_like
        Fork force. [N]
    stress_per_force : array_like
        Maximum von Mises stress per newton (33.69 MPa at 1500 N). [Pa/N]

    Returns
    -------
    Maximum ring stress. [Pa]

    >>> round(float(ring_stress(1500.0, 33.69e6 / 1500)) / 1e6, 2)
    33.69
    """
    return np.asarray(fork_force) * stress_per_force


def ring_yield_force(yield_strength, stress_per_force):
    """Fork force at which the ring starts to yield (thesis 6.1: about 17.8 kN).

    Parameters
    ----------
    yield_strength : array_like
        Ring yield strength (400 MPa estimated from a Rockwell test). [Pa]
    stress_per_force : array_like
        Maximum stress per newton of fork force. [Pa/N]

    Returns
    -------
    Fork force at yield. [N]

    >>> round(float(ring_yield_force(400e6, 33.69e6 / 1500)))
    17809
    """
    return np.asarray(yield_strength) / stress_per_force


def tire_slip_hub_torque(wheel_slip_torque, final_drive_ratio):
    """Synchronizer (hub) torque that makes the tires slip (thesis 6.1.1).

    The wheel torque is reflected through the final drive, neglecting the
    drivetrain inertia: tau_hub = tau_wheel / r_FD.

    Parameters
    ----------
    wheel_slip_torque : array_like
        Wheel torque at which the tires slip (4371 N m). [N m]
    final_drive_ratio : array_like
        r_FD. [-]

    Returns
    -------
    Hub torque. [N m]

    >>> round(float(tire_slip_hub_torque(4371.0, 5.354)), 1)
    816.4
    """
    return np.asarray(wheel_slip_torque) / final_drive_ratio
