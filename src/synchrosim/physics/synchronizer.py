"""Cone synchronizer torques and conditions, thesis Eqs. (3)-(8).

Symbols (thesis nomenclature): F_f fork force, mu_c cone friction, R_c mean
cone radius, alpha_c cone angle from the shaft axis, b_c half length of the
cone generatrix, N_c number of cones, R_s mean sleeve radius, beta_s sleeve
flank angle, mu_s flank friction, mu_f fork/sleeve friction.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "synchronization_torque", "synchronization_torque_per_force", "self_locking_margin",
    "is_self_locking", "index_torque", "blocking_safety_margin", "fork_torque",
    "full_engagement_margin", "minimum_engagement_force", "cone_friction_area",
]


def cone_friction_area(n_cones, cone_diameter, cone_width):
    """Total friction area of the cones, A = N_c pi D_m b_w. [m^2]

    Each cone's friction surface is a band of the cone of mean diameter D_m
    and width b_w measured along the generatrix; its lateral area is
    pi D_m b_w exactly (a frustum's lateral area is pi (R1 + R2) L = pi D_m L).
    The thesis gives no area: 7250 mm^2 reproduces its Table 4 (SEED_NOTES 6),
    i.e. b_w = 7250 / (3 pi 84.1) mm = 9.14684 mm for its synchronizer.

    Parameters
    ----------
    n_cones : array_like
        Number of cones N_c. [-]
    cone_diameter : array_like
        Mean cone diameter D_m. [m]
    cone_width : array_like
        Width b_w of one cone's friction surface along the generatrix. [m]
    """
    return np.asarray(n_cones, dtype=float) * np.pi * np.asarray(cone_diameter, dtype=float) \
        * np.asarray(cone_width, dtype=float)


def synchronization_torque_per_force(mu_cone, cone_radius, cone_angle, n_cones=1,
                                     generatrix_half_length=0.0):
    r"""Synchronization torque per newton of fork force, Eqs. (3)-(4).

    .. math:: \tau_s / F_f = \frac{N_c \mu_c R_c}{\sin\alpha_c}
              \left(1 + \tfrac13 (b_c/R_c)^2 \sin^2\alpha_c\right)

    With ``generatrix_half_length = 0`` the correction factor is 1 and this is
    Eq. (4), as the thesis and its Appendix C use it.

    Parameters
    ----------
    mu_cone : array_like
        Cone friction coefficient mu_c. [-]
    cone_radius : array_like
        Mean cone radius R_c. [m]
    cone_angle : array_like
        Cone angle alpha_c, measured from the shaft axis. [rad]
    n_cones : array_like
        Number of friction cones N_c. [-]
    generatrix_half_length : array_like
        Half length of the cone generatrix b_c; 0 neglects the correction. [m]

    Returns
    -------
    Torque per unit fork force. [N m / N]

    Examples
    --------
    Production synchronizer of thesis 5.1.2 (3 cones, 84.1 mm, 6.55 deg, mu 0.10):

    >>> round(float(synchronization_torque_per_force(0.10, 0.04205, np.radians(6.55), 3)), 5)
    0.11059
    """
    s = np.sin(cone_angle)
    correction = 1.0 + (np.asarray(generatrix_half_length) / cone_radius) ** 2 * s * s / 3.0
    return n_cones * mu_cone * cone_radius / s * correction


def synchronization_torque(fork_force, mu_cone, cone_radius, cone_angle, n_cones=1,
                           generatrix_half_length=0.0):
    r"""Synchronization (cone friction) torque tau_s, Eqs. (3)-(4).

    .. math:: \tau_s = F_f \frac{N_c \mu_c R_c}{\sin\alpha_c}
              \left(1 + \tfrac13 (b_c/R_c)^2 \sin^2\alpha_c\right)

    Parameters
    ----------
    fork_force : array_like
        Axial fork force on the sleeve F_f. [N]
    mu_cone, cone_radius, cone_angle, n_cones, generatrix_half_length
        As in :func:`synchronization_torque_per_force`. [-], [m], [rad], [-], [m]

    Returns
    -------
    tau_s : Synchronization torque. [N m]

    Examples
    --------
    Thesis 6.1.1: a fork force of 7382 N on the production synchronizer gives
    the tire-slip torque of about 816.4 N m:

    >>> round(float(synchronization_torque(7382.0, 0.10, 0.04205, np.radians(6.55), 3)), 1)
    816.4
    """
    return fork_force * synchronization_torque_per_force(
        mu_cone, cone_radius, cone_angle, n_cones, generatrix_half_length)


def self_locking_margin(mu_cone, cone_angle):
    r"""Self-locking margin tan(alpha_c) - mu_c, Eq. (5).

    Eq. (5) requires :math:`\tan\alpha_c \ge \mu_c`: a negative margin means the
    ring can lock permanently on the gear cone.

    Parameters
    ----------
    mu_cone : array_like
        Cone friction coefficient. [-]
    cone_angle : array_like
        Cone angle from the shaft axis. [rad]

    Returns
    -------
    Margin tan(alpha_c) - mu_c. [-]

    Examples
    --------
    The 6.55 deg cone: tan(6.55 deg) = 0.1148, so mu = 0.10 is safe and 0.12 is not:

    >>> round(float(np.tan(np.radians(6.55))), 4)
    0.1148
    >>> bool(self_locking_margin(0.10, np.radians(6.55)) > 0), bool(self_locking_margin(0.12, np.radians(6.55)) > 0)
    (True, False)
    """
    return np.tan(cone_angle) - mu_cone


def is_self_locking(mu_cone, cone_angle):
    """True where Eq. (5), tan(alpha_c) >= mu_c, is violated.

    >>> bool(is_self_locking(0.12, np.radians(6.55)))
    True
    """
    return self_locking_margin(mu_cone, cone_angle) < 0


def index_torque(fork_force, sleeve_radius, flank_angle, mu_flank):
    r"""Index torque tau_I on the blocker ring, Eq. (6).

    .. math:: \tau_I = F_f R_s \frac{1 - \mu_s \tan\beta_s}{\tan\beta_s + \mu_s}

    Parameters
    ----------
    fork_force : array_like
        Fork force F_f. [N]
    sleeve_radius : array_like
        Mean sleeve radius R_s. [m]
    flank_angle : array_like
        Sleeve spline flank angle beta_s. [rad]
    mu_flank : array_like
        Friction coefficient between the teeth flanks mu_s. [-]

    Returns
    -------
    tau_I : Index torque. [N m]

    Examples
    --------
    Production sleeve (112.17 mm, 40 deg, mu_s 0.12): 0.0525886 N m per newton.

    >>> round(float(index_torque(1.0, 0.056085, np.radians(40.0), 0.12)), 7)
    0.0525886
    """
    t = np.tan(flank_angle)
    return fork_force * sleeve_radius * (1.0 - mu_flank * t) / (t + mu_flank)


def blocking_safety_margin(sync_torque, idx_torque):
    """Blocking safety margin tau_s - tau_I (thesis 1.2.3, after Eq. 5).

    Blocking safety holds while the margin is positive (tau_I < tau_s).

    Parameters
    ----------
    sync_torque : array_like
        Synchronization torque tau_s. [N m]
    idx_torque : array_like
        Index torque tau_I. [N m]

    Returns
    -------
    tau_s - tau_I. [N m]

    >>> bool(blocking_safety_margin(165.9, 78.9) > 0)
    True
    """
    return np.asarray(sync_torque) - np.asarray(idx_torque)


def fork_torque(fork_force, mu_fork, sleeve_radius):
    r"""Fork (sleeve/fork friction) torque tau_f, Eq. (8).

    .. math:: \tau_f = \mu_f F_f R_s

    Parameters
    ----------
    fork_force : array_like
        Fork force F_f. [N]
    mu_fork : array_like
        Friction coefficient between fork and sleeve mu_f. [-]
    sleeve_radius : array_like
        Mean sleeve radius at the fork contact R_s. [m]

    Returns
    -------
    tau_f : Fork torque. [N m]

    Examples
    --------
    Appendix C: 1500 N, mu_f = 0.12, R_s = 56.085 mm:

    >>> round(float(fork_torque(1500.0, 0.12, 0.056085)), 4)
    10.0953
    """
    return mu_fork * fork_force * sleeve_radius


def full_engagement_margin(idx_torque, gear_drag_torque):
    """Full-engagement margin tau_I - tau_D,g, Eq. (7); positive means it holds.

    Parameters
    ----------
    idx_torque : array_like
        Index torque tau_I. [N m]
    gear_drag_torque : array_like
        Engine drag reflected on the gear tau_D,g. [N m]

    Returns
    -------
    tau_I - tau_D,g. [N m]

    >>> float(full_engagement_margin(100.0, 150.0))
    -50.0
    """
    return np.asarray(idx_torque) - np.asarray(gear_drag_torque)


def minimum_engagement_force(gear_drag_torque, sleeve_radius, flank_angle, mu_flank):
    r"""Smallest fork force meeting Eq. (7), tau_I(F) = tau_D,g (Fig. 6-6).

    .. math:: F_{min} = \tau_{D,g} \Big/ \left(R_s \frac{1-\mu_s\tan\beta_s}{\tan\beta_s+\mu_s}\right)

    Parameters
    ----------
    gear_drag_torque : array_like
        Engine drag reflected on the target gear at the target speed. [N m]
    sleeve_radius, flank_angle, mu_flank
        As in :func:`index_torque`. [m], [rad], [-]

    Returns
    -------
    Minimum fork force. [N]

    Examples
    --------
    Case study 6.4, upshift into 2nd (r = 2.185) at 6391 rpm, thesis drag form
    tau_D,g = 0.1526 r w_g + 35.0141 r with w_g = w_E / r: about 3.4 kN.

    >>> w_E = 6391 * np.pi / 30
    >>> round(float(minimum_engagement_force(0.1526 * w_E + 35.0141 * 2.185, 0.056085, np.radians(40), 0.12)))
    3397
    """
    per_newton = index_torque(1.0, sleeve_radius, flank_angle, mu_flank)
    return np.asarray(gear_drag_torque) / per_newton
