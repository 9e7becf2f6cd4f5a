"""Small models with exact solutions: worked examples of the interface and solver tests.

``bouncing_ball()``: a hybrid model with two modes and resets. A ball falls
from height ``h0`` [m] under gravity ``g`` [m/s^2] (mode ``falling``); at the
floor (height 0, falling) its speed is reversed and multiplied by the
restitution ``e`` [-] and it rises (mode ``rising``) until its speed is 0
(apex), where it switches back to ``falling``. It comes to rest after
infinitely many bounces in finite time (a Zeno model: the solver's event
budget stops it; run it to a horizon before the limit 2 v1 / (g (1 - e)) after
the first impact). Exact: the first impact at t1 = sqrt(2 h0 / g) with speed
v1 = g t1, the k-th bounce leaves at e^k v1 and peaks e^k v1 / g later.
"""

from __future__ import annotations

from numba import njit

from .base import Event, Mode, Model, Output, Parameter, State

__all__ = ["bouncing_ball"]


@njit(cache=True)
def _ball_rhs(t, y, p, force, dydt):
    dydt[0] = y[1]
    dydt[1] = -p[1]


@njit(cache=True)
def _height(t, y, p, force):
    return y[0]


@njit(cache=True)
def _speed(t, y, p, force):
    return y[1]


@njit(cache=True)
def _bounce(t, y, p, force, y_new):
    y_new[0] = 0.0
    y_new[1] = -p[2] * y[1]


@njit(cache=True)
def _apex(t, y, p, force, y_new):
    y_new[0] = y[0]
    y_new[1] = 0.0


@njit(cache=True)
def _ball_initial(p, y):
    y[0] = p[0]
    y[1] = 0.0


@njit(cache=True)
def _energy(t, y, p, force):
    return 0.5 * y[1] * y[1] + p[1] * y[0]


def bouncing_ball() -> Model:
    """The bouncing ball (see the module docstring). Parameters: h0 [m], g [m/s^2], e [-]."""
    falling = Mode("falling", _ball_rhs, (
        Event("impact", _height, -1, reset=_bounce, target="rising"),
    ))
    rising = Mode("rising", _ball_rhs, (
        Event("apex", _speed, -1, reset=_apex, target="falling"),
    ))
    return Model(
        "bouncing_ball",
        (State("height", "m"), State("velocity", "m/s")),
        (Parameter("h0", "m"), Parameter("g", "m/s^2"), Parameter("e", "-")),
        modes=(falling, rising), initial=_ball_initial,
        outputs=(Output("specific_energy", "J/kg", _energy),),
        description="a ball bouncing on a floor: two modes with resets")
