"""The model interface: what a model declares so that a generic solver can run it.

A model is a set of ordinary differential equations in one or more *modes*,
with *events* that end the run or switch the mode:

* ``states``: the state variables, each with a name and an SI unit (the state
  vector ``y`` holds them in this order);
* ``parameters``: per-scenario constants, with names and SI units; a run of n
  scenarios takes an (n, len(parameters)) float64 array ``p`` (one row each);
* ``modes``: each with its right-hand side ``rhs(t, y, p, force, dydt)``, which
  writes dy/dt into ``dydt``, and its events. A one-mode model (the common
  case) gives ``rhs`` and ``events`` directly;
* ``events``: a guard ``guard(t, y, p, force) -> float`` whose zero crossing
  in ``direction`` (-1: from positive to non-positive, +1: from negative to
  non-negative, 0: either) fires the event (an ``immediate`` event also fires on
  entering its mode if its guard is already there). A terminal event ends the run with
  a status and a reason (:mod:`synchrosim.status`); otherwise its
  ``reset(t, y, p, force, y_new)`` maps the state and the run continues in the
  mode ``target``;
* ``outputs``: quantities derived from the state, ``fn(t, y, p, force) ->
  float``, with names and units (torques, powers, energies);
* optional ``initial(p, y)`` (writes the initial state; default zeros),
  ``valid(p) -> bool`` (rows for which it is false are ``invalid``) and
  ``outlook(t, y, p, force) -> (status, reason)``: for a run still going at the
  horizon, the outcome from state ``y`` at ``t`` if ``force`` stays constant
  from then on (a terminal ``synced`` means "meets later"). Without it such a
  run ends ``not_synced_within_horizon`` with reason ``horizon_reached``.

``t`` is time [s], ``force`` the fork force [N] of the scenario's
piecewise-linear profile at ``t`` (its breakpoints are step boundaries of the
solver). Every function is a numba ``@njit`` function, so that the solver
(:func:`synchrosim.solvers.generic.compile_model`) compiles one kernel with
all of them inlined.
"""

from __future__ import annotations

import difflib
import inspect
import math
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from ..errors import InputError
from ..status import REASON_NAMES, STATUS_NAMES, reason_code, status_code

__all__ = ["State", "Parameter", "Output", "Event", "Mode", "Model", "FrictionLaw", "ModelError", "check_njit"]


class ModelError(InputError):
    """A model declaration is invalid (names the model, the item and what is wrong)."""


def is_njit(fn) -> bool:
    from numba.core import config
    from numba.core.dispatcher import Dispatcher

    if config.DISABLE_JIT:                    # NUMBA_DISABLE_JIT=1 (debugging): plain functions
        return callable(fn)
    return isinstance(fn, Dispatcher)


def check_njit(fn, n_args: int, what: str, arg_names: str):
    """Raise ModelError unless ``fn`` is a numba @njit function taking ``n_args`` arguments."""
    if not is_njit(fn):
        kind = "None" if fn is None else type(fn).__name__
        raise ModelError(f"{what} must be a numba @njit function {arg_names}, got {kind}; "
                         f"decorate it with @numba.njit")
    try:
        sig = inspect.signature(getattr(fn, "py_func", fn))
        params = list(sig.parameters.values())
    except (TypeError, ValueError):           # pragma: no cover - njit functions have signatures
        return
    if any(q.kind in (q.VAR_POSITIONAL, q.VAR_KEYWORD) for q in params):
        return
    if len(params) != n_args:
        raise ModelError(f"{what} must take {n_args} arguments {arg_names}, "
                         f"but {getattr(fn, 'py_func', fn).__name__} takes {len(params)}")


def _check_name(name, what):
    if not isinstance(name, str) or not name.isidentifier():
        raise ModelError(f"{what} name = {name!r}: names must be identifiers (letters, digits, _)")


def _check_unit(unit, what):
    if not isinstance(unit, str):
        raise ModelError(f"{what}: unit = {unit!r} must be a string such as 'rad/s', 'N m' or '-'")


@dataclass(frozen=True)
class State:
    """A state variable.

    ``scale`` names a parameter whose magnitude is the typical size of this
    state (the error weight is atol + rtol max(|y|, |p[scale]|)), for states
    that start at 0 but stand for a change of a larger quantity. ``atol``
    overrides the solver's absolute tolerance for this state (in its unit;
    0 makes the control purely relative). ``energy`` marks an energy [J]
    reported among the result's energies.
    """

    name: str
    unit: str
    label: str = ""
    scale: Optional[str] = None
    atol: Optional[float] = None
    energy: bool = False


@dataclass(frozen=True)
class Parameter:
    """A per-scenario parameter: one column of the parameter array. A ``derived`` parameter is computed
    from the others by the model's ``derive`` before every solve (a value given for it is replaced)."""

    name: str
    unit: str
    label: str = ""
    derived: bool = False


@dataclass(frozen=True)
class Output:
    """A quantity derived from the state: ``fn(t, y, p, force) -> float`` in ``unit``."""

    name: str
    unit: str
    fn: Callable
    label: str = ""
    energy: bool = False


@dataclass(frozen=True)
class Event:
    """A zero crossing of ``guard(t, y, p, force)``.

    Terminal (``reset`` None): the run ends with ``status`` and ``reason``
    (names or codes of :mod:`synchrosim.status`). Otherwise ``reset(t, y, p,
    force, y_new)`` writes the state after the event and the run continues in
    mode ``target`` (a mode name; default: the same mode).
    """

    name: str
    guard: Callable
    direction: int = 0
    status: Optional[object] = None
    reason: Optional[object] = None
    reset: Optional[Callable] = None
    target: Optional[str] = None
    #: Fire at once on entering the mode (at t = 0 in the initial mode, or after the reset that
    #: switched to it) if the guard is already at or past zero in its direction (<= 0 falling,
    #: >= 0 rising, == 0 either): a condition that holds from the start, such as a blocking
    #: margin that is negative from the first instant, needs no crossing.
    immediate: bool = False
    #: The mode's right-hand side is not smooth on the guard's surface (a kink of a force): the
    #: state at the event comes from a fresh step to it, since the step across the kink and its dense
    #: output are not accurate there. Otherwise the state of an event the run goes on from is the
    #: dense output's, on the guard's surface. (The event that ends a run is always polished on
    #: fresh steps.)
    kink: bool = False

    @property
    def terminal(self) -> bool:
        return self.reset is None


@dataclass(frozen=True)
class Mode:
    """One mode of a (hybrid) model: its right-hand side and the events watched in it."""

    name: str
    rhs: Callable
    events: Sequence[Event] = ()


@dataclass(frozen=True)
class FrictionLaw:
    """A friction law mu(sliding_speed [m/s], pressure [Pa], temperature [degC], q) -> mu [-].

    The sliding speed is at the mean cone radius, the pressure the cone's mean normal pressure
    F / (sin alpha_c pi D_m b), the temperature the ring's bulk temperature. ``q`` is the law's slice of
    the parameter array, its columns ``parameters``. ``constant`` declares that mu depends on none of
    them (then exact constant-force results apply, e.g. the closed form's later-vs-never decision).
    """

    name: str
    fn: Callable
    parameters: Sequence[Parameter] = ()
    constant: bool = False

    def __post_init__(self):
        _check_name(self.name, "friction law")
        check_njit(self.fn, 4, f"friction law {self.name!r}", "mu(sliding_speed, pressure, temperature, q)")
        for q in self.parameters:
            if not isinstance(q, Parameter):
                raise ModelError(f"friction law {self.name!r}: parameters must be Parameter objects, got {q!r}")


class Model:
    """A model: states, parameters, modes with events, outputs (see the module docstring).

    Parameters
    ----------
    name : str
    states : sequence of State
    parameters : sequence of Parameter
    modes : sequence of Mode, optional
        For a hybrid model. Otherwise give ``rhs`` and ``events``.
    rhs : njit function (t, y, p, force, dydt), optional
    events : sequence of Event, optional
    outputs : sequence of Output, optional
    initial : njit function (p, y), optional
        Writes the initial state (default: all zeros).
    initial_mode : str, optional
        The mode the run starts in (default: the first).
    valid : njit function (p) -> bool, optional
    outlook : njit function (t, y, p, force) -> (status, reason), optional
    dissipated_energy : str, optional
        Name of the state or output that is the energy dissipated [J] (for the specific power).
    area_parameter : str, optional
        Name of the parameter that is the friction area [m^2] (for the specific power).
    horizon_outcome : (status, reason), optional
        How a run still going at the horizon ends when the model has no outlook (default
        ``not_synced_within_horizon``, ``horizon_reached``).
    derive : function (P) -> None, optional
        Fills the ``derived`` parameter columns of a (n, parameters) float array in place from the
        others (constants the model's functions would otherwise recompute at every call, such as
        trigonometric functions of an angle). The solver calls it on its own copy of the parameters.
    """

    def __init__(self, name, states, parameters, modes=None, *, rhs=None, events=(), outputs=(), initial=None,
                 initial_mode=None, valid=None, outlook=None, dissipated_energy=None, area_parameter=None,
                 description="", horizon_outcome=None, derive=None):
        self.name = str(name)
        self.description = description
        self.states = tuple(states)
        self.parameters = tuple(parameters)
        if modes is None:
            if rhs is None:
                raise ModelError(f"model {self.name!r}: give either rhs (one mode) or modes")
            modes = (Mode("main", rhs, tuple(events)),)
        elif rhs is not None or tuple(events):
            raise ModelError(f"model {self.name!r}: give either rhs and events (one mode) or modes, not both")
        self.modes = tuple(modes)
        self.outputs = tuple(outputs)
        self.initial = initial
        self.valid = valid
        self.outlook = outlook
        self.dissipated_energy = dissipated_energy
        self.area_parameter = area_parameter
        self.derive = derive
        #: (status, reason) of a run still going at the horizon without an outlook (default
        #: not_synced_within_horizon / horizon_reached)
        self.horizon_outcome = None if horizon_outcome is None else (status_code(horizon_outcome[0]),
                                                                     reason_code(horizon_outcome[1]))
        self._validate()
        names = [m.name for m in self.modes]
        self.initial_mode = 0 if initial_mode is None else self._mode_index(initial_mode, "initial_mode")
        # events numbered over the whole model, grouped by mode
        self.events = tuple(ev for m in self.modes for ev in m.events)
        self.event_mode = tuple(k for k, m in enumerate(self.modes) for _ in m.events)
        self.event_target = tuple(
            (self.event_mode[j] if ev.target is None else names.index(ev.target)) if not ev.terminal else -1
            for j, ev in enumerate(self.events))
        self.event_status = tuple(status_code(ev.status) if ev.terminal else -1 for ev in self.events)
        self.event_reason = tuple(reason_code(ev.reason) if ev.terminal else -1 for ev in self.events)

    # ------------------------------------------------------------------ names
    @property
    def state_names(self):
        return tuple(s.name for s in self.states)

    @property
    def parameter_names(self):
        return tuple(q.name for q in self.parameters)

    @property
    def output_names(self):
        return tuple(o.name for o in self.outputs)

    @property
    def mode_names(self):
        return tuple(m.name for m in self.modes)

    @property
    def event_names(self):
        return tuple(ev.name for ev in self.events)

    def units(self) -> dict:
        """Unit of every state, output and parameter, by name."""
        out = {q.name: q.unit for q in self.parameters}
        out.update({s.name: s.unit for s in self.states})
        out.update({o.name: o.unit for o in self.outputs})
        return out

    def parameter_index(self, name) -> int:
        names = self.parameter_names
        if name not in names:
            raise InputError(f"model {self.name!r} has no parameter {name!r}; {_hint(name, names)}")
        return names.index(name)

    def parameter_array(self, **columns) -> np.ndarray:
        """The (n, n_parameters) float64 array from one value or array per parameter name (SI units); the
        derived parameters are computed (the model's ``derive``)."""
        names = self.parameter_names
        for key in columns:
            if key not in names:
                raise InputError(f"model {self.name!r} has no parameter {key!r}; {_hint(key, names)}")
        columns = {**{q.name: 0.0 for q in self.parameters if q.derived}, **columns}
        missing = [q for q in names if q not in columns]
        if missing:
            raise InputError(f"model {self.name!r}: parameter(s) {', '.join(missing)} missing "
                             f"(units: {', '.join(self.units()[q] for q in missing)})")
        if not names:
            return np.empty((1, 0))
        try:
            cols = np.broadcast_arrays(*[np.asarray(columns[q], dtype=np.float64).ravel() for q in names])
        except ValueError:
            sizes = {q: np.size(columns[q]) for q in names}
            raise InputError(f"model {self.name!r}: parameter columns differ in length: {sizes}") from None
        except TypeError:
            raise InputError(f"model {self.name!r}: parameters must be numbers") from None
        P = np.ascontiguousarray(np.stack(cols, axis=1))
        if self.derive is not None:
            with np.errstate(all="ignore"):
                self.derive(P)
        return P

    def __repr__(self):
        return (f"Model({self.name!r}: {len(self.states)} states, {len(self.parameters)} parameters, "
                f"{len(self.modes)} mode(s), {len(self.events)} events, {len(self.outputs)} outputs)")

    # ------------------------------------------------------------------ checks
    def _mode_index(self, name, what):
        names = [m.name for m in self.modes]
        if name not in names:
            raise ModelError(f"model {self.name!r}: {what} = {name!r} is not a mode; modes: {', '.join(names)}")
        return names.index(name)

    def _validate(self):
        who = f"model {self.name!r}"
        if not self.states:
            raise ModelError(f"{who} declares no states")
        derived = [q.name for q in self.parameters if isinstance(q, Parameter) and q.derived]
        if derived and not callable(self.derive):
            raise ModelError(f"{who}: parameters {', '.join(derived)} are derived but no derive function is given")
        if self.derive is not None and not derived:
            raise ModelError(f"{who}: a derive function is given but no parameter is declared derived")
        for kind, items, cls in (("state", self.states, State), ("parameter", self.parameters, Parameter),
                                 ("output", self.outputs, Output), ("mode", self.modes, Mode)):
            seen = set()
            for it in items:
                if not isinstance(it, cls):
                    raise ModelError(f"{who}: each {kind} must be a {cls.__name__}, got {it!r}")
                _check_name(it.name, f"{who}: {kind}")
                if it.name in seen:
                    raise ModelError(f"{who}: {kind} {it.name!r} is declared twice")
                seen.add(it.name)
                if kind in ("state", "parameter", "output"):
                    _check_unit(it.unit, f"{who}: {kind} {it.name!r}")
        clash = set(self.state_names) & set(self.output_names)
        if clash:
            raise ModelError(f"{who}: {', '.join(sorted(clash))} is both a state and an output")
        pnames = self.parameter_names
        for s in self.states:
            if s.scale is not None and s.scale not in pnames:
                raise ModelError(f"{who}: state {s.name!r} has scale = {s.scale!r}, which is not a parameter; "
                                 f"{_hint(s.scale, pnames)}")
            if s.atol is not None and not (isinstance(s.atol, (int, float)) and 0.0 <= s.atol < math.inf):
                raise ModelError(f"{who}: state {s.name!r} has atol = {s.atol!r}; allowed: [0, inf)")
        if not self.modes:
            raise ModelError(f"{who} declares no modes")
        mode_names = [m.name for m in self.modes]
        ev_names = set()
        for m in self.modes:
            check_njit(m.rhs, 5, f"{who}, mode {m.name!r}: rhs", "(t, y, p, force, dydt)")
            for ev in m.events:
                if not isinstance(ev, Event):
                    raise ModelError(f"{who}, mode {m.name!r}: each event must be an Event, got {ev!r}")
                _check_name(ev.name, f"{who}: event")
                if ev.name in ev_names:
                    raise ModelError(f"{who}: event {ev.name!r} is declared twice")
                ev_names.add(ev.name)
                w = f"{who}, event {ev.name!r}"
                check_njit(ev.guard, 4, f"{w}: guard", "(t, y, p, force) -> float")
                if ev.direction not in (-1, 0, 1):
                    raise ModelError(f"{w}: direction = {ev.direction!r}; allowed: -1 (falling), 0 (either), "
                                     f"+1 (rising)")
                if ev.terminal:
                    if ev.target is not None:
                        raise ModelError(f"{w}: a terminal event (no reset) cannot have target = {ev.target!r}; "
                                         f"give a reset to switch modes")
                    if ev.status is None or ev.reason is None:
                        raise ModelError(f"{w}: a terminal event needs a status (one of {', '.join(STATUS_NAMES)}) "
                                         f"and a reason (one of {', '.join(REASON_NAMES)})")
                    try:
                        status_code(ev.status)
                        reason_code(ev.reason)
                    except InputError as exc:
                        raise ModelError(f"{w}: {exc}") from None
                else:
                    check_njit(ev.reset, 5, f"{w}: reset", "(t, y, p, force, y_new)")
                    if ev.status is not None or ev.reason is not None:
                        raise ModelError(f"{w}: an event with a reset continues the run; it takes no status or "
                                         f"reason")
                    if ev.target is not None and ev.target not in mode_names:
                        raise ModelError(f"{w}: target = {ev.target!r} is not a mode; modes: "
                                         f"{', '.join(mode_names)}")
        for o in self.outputs:
            check_njit(o.fn, 4, f"{who}, output {o.name!r}", "(t, y, p, force) -> float")
        if self.initial is not None:
            check_njit(self.initial, 2, f"{who}: initial", "(p, y)")
        if self.valid is not None:
            check_njit(self.valid, 1, f"{who}: valid", "(p) -> bool")
        if self.outlook is not None:
            check_njit(self.outlook, 4, f"{who}: outlook", "(t, y, p, force) -> (status, reason)")
        known = set(self.state_names) | set(self.output_names)
        if self.dissipated_energy is not None and self.dissipated_energy not in known:
            raise ModelError(f"{who}: dissipated_energy = {self.dissipated_energy!r} is not a state or output")
        if self.area_parameter is not None and self.area_parameter not in pnames:
            raise ModelError(f"{who}: area_parameter = {self.area_parameter!r} is not a parameter")


def _hint(name, valid):
    close = difflib.get_close_matches(str(name), list(valid), n=1, cutoff=0.5)
    if close:
        return f"did you mean {close[0]!r}?"
    return "parameters: " + ", ".join(valid)

