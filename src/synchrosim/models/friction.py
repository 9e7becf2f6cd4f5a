"""Friction laws of the cone: mu(sliding_speed [rad/s], normal_force [N], q) -> mu [-].

A law is a numba @njit function of the sliding speed |w_g - w_h|, the normal
force on the cone and its own parameters ``q`` (a slice of the scenario's
parameter array, declared as :class:`~synchrosim.models.base.Parameter`
objects). The thesis uses a constant coefficient (Eq. 4, Table 3), the default.

Adding a law::

    from numba import njit
    from synchrosim.models import FrictionLaw, Parameter, TwoInertiaConePhase

    @njit(cache=True)
    def _linear(v, normal_force, q):            # mu = mu_0 + c v
        return q[0] + q[1] * v

    linear = FrictionLaw("linear_in_speed", _linear,
                         (Parameter("mu_cone", "-"), Parameter("mu_slope", "s/rad")))
    model = TwoInertiaConePhase(friction=linear)
"""

from __future__ import annotations

from numba import njit

from .base import FrictionLaw, Parameter

__all__ = ["constant_friction", "scaled_constant_friction"]


@njit(cache=True)
def _mu_constant(sliding_speed, normal_force, q):
    return q[0]


@njit(cache=True)
def _mu_scaled(sliding_speed, normal_force, q):
    return q[0] * q[1]


#: The thesis's constant cone friction coefficient mu_cone [-] (Eq. 4, Table 3).
constant_friction = FrictionLaw("constant", _mu_constant, (Parameter("mu_cone", "-", "cone friction coefficient"),),
                                constant=True)

#: mu = k mu_cone: a constant coefficient scaled by a factor k [-] (a law with an exact reference:
#: at constant force it is the closed form with k times the synchronization torque).
scaled_constant_friction = FrictionLaw(
    "scaled_constant", _mu_scaled,
    (Parameter("mu_cone", "-", "cone friction coefficient"), Parameter("mu_factor", "-", "factor on mu_cone")),
    constant=True)
