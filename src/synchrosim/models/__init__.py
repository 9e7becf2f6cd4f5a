"""Models: what a solver integrates, declared once (states, parameters, modes, events, outputs).

* :mod:`.base`: the interface (:class:`Model`, :class:`State`, :class:`Parameter`,
  :class:`Event`, :class:`Mode`, :class:`Output`, :class:`FrictionLaw`);
* :mod:`.two_inertia`: the thesis's two-inertia cone phase (Eqs. 1-2,
  Appendix C), the first model, with a pluggable friction law;
* :mod:`.friction`: friction laws (the constant coefficient is the default);
* :mod:`.examples`: small models with exact solutions (a hybrid bouncing ball).

Run a model with :func:`synchrosim.solvers.generic.solve`.
"""

from __future__ import annotations

from .base import Event, FrictionLaw, Mode, Model, ModelError, Output, Parameter, State, check_njit
from .examples import bouncing_ball
from .friction import constant_friction, fit_friction_law, general_friction, law_for, scaled_constant_friction, user_law
from .two_inertia import TwoInertiaConePhase, two_inertia_cone_phase

__all__ = ["Model", "State", "Parameter", "Output", "Event", "Mode", "FrictionLaw", "ModelError", "check_njit",
           "TwoInertiaConePhase", "two_inertia_cone_phase", "constant_friction", "scaled_constant_friction",
           "general_friction", "law_for", "user_law", "fit_friction_law",
           "bouncing_ball"]
