"""The scenario schema: every input of a shift, declared once.

Each scenario input (the keyword of :func:`synchrosim.simulate_shift`, the
column of a batch, the axis of a sweep, the option of the command line, the
widget of the explorer) is one :class:`Input` of :data:`INPUTS`: the name users
write (``engine_rpm``), its SI name (``engine_speed``) and SI unit, the unit
it is written in (its display unit) and the factor between the two, the
allowed range, whether it is a whole number, where its default comes from (a
parameter-set path such as ``scenario.engine_speed`` or a literal), its label
and its command-line option. Everything else is derived from this table:

* :func:`defaults` -- every input at a parameter set's value, in display units;
* :func:`to_si` / :func:`from_si` -- the one conversion at the boundary;
* :func:`validate` (columns) and :func:`check_values` (single values) -- the
  one validation, with messages that name the input, the value and the
  allowed range;
* :func:`add_cli_options` / :func:`cli_values` / :func:`option_for` /
  :func:`columns_text` -- the command-line options and help texts;
* :func:`sweep_axis` / :func:`sweep_aliases` -- sweep axes (unit, whole
  values);
* :func:`plot_label` / :func:`legend_symbol` -- plot labels with units;
* :func:`widget_spec` -- the explorer's widgets.

Only the standard library loads with this module (the command line builds
its options from it before numpy is needed); numpy loads inside the
functions that work on columns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Union

from .errors import InputError, describe_range

__all__ = ["Input", "INPUTS", "NAMES", "REQUIRED", "MAX_FORK_FORCE_N", "MAX_FORCE_RISE_MS", "GEARBOX_GEARS",
           "get", "defaults", "defaults_si", "to_si", "from_si", "validate", "empty_messages", "check_values",
           "range_text",
           "add_cli_options", "cli_values", "option_for", "columns_text", "SweepAxis", "sweep_axis",
           "sweep_aliases", "plot_label", "legend_symbol", "widget_spec"]

#: Largest fork force accepted, in every form (a constant, a table, a function of time) and by every
#: solver [N]. No synchronizer comes near it (the thesis's blocker ring yields at about 17.8 kN); far
#: above it a shift lasts less than a microsecond and rounding, not physics, sets the energies.
MAX_FORK_FORCE_N = 100e3
#: Longest rise of the fork force accepted [ms]: ten seconds, far beyond any actuator.
MAX_FORCE_RISE_MS = 10e3
#: Marks an upper bound that is the parameter set's number of gears.
GEARBOX_GEARS = "gearbox.n_gears"

#: rad/s per rpm (the factor of :data:`synchrosim.model.RPM`).
_RPM = math.pi / 30.0


@dataclass(frozen=True)
class Input:
    """One scenario input: names, units, allowed range, default, label and command-line option.

    ``factor`` takes the display unit to the SI unit: ``si = value * factor``.
    The range (``lo``, ``hi``, open or closed) is in the display unit; ``hi``
    is a number, None (no upper bound) or :data:`GEARBOX_GEARS` (the parameter
    set's number of gears). ``default`` is a parameter-set path
    (``"scenario.engine_speed"``, ``"synchronizer.mu_cone"``: the value is read
    there, in SI) or a literal number in the display unit.
    """

    name: str                       # as users write it (keyword, column, axis): engine_rpm
    si_name: str                    # inside the library (and in the parameter files): engine_speed
    si_unit: str                    # "" for dimensionless
    unit: str                       # display unit, "" for dimensionless
    factor: float                   # si = value * factor
    lo: float
    hi: Union[float, str, None]
    default: Union[str, float]
    label: str                      # for plots and widgets, without the unit
    symbol: str                     # short name in legends
    flags: tuple                    # command-line option(s)
    metavar: str
    help: str                       # one phrase: what the input is
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    counts: str = ""                # what a whole value counts, for messages ("a gear number")
    required: bool = False          # a batch without this column is refused
    widget: str = "number"          # gear | slider | number (the explorer)
    slider: Optional[tuple] = None  # (lo, hi, step, format) of the explorer's slider, display units

    # ------------------------------------------------------------------ units
    @property
    def unit_text(self) -> str:
        """The display unit as written in brackets: ``rpm``, or ``-`` for a dimensionless input."""
        return self.unit or "-"

    @property
    def label_with_unit(self) -> str:
        """``"Fork force [N]"``: the label of plots and widgets."""
        return f"{self.label} [{self.unit_text}]"

    def to_si(self, value):
        """The value (a number or an array) in the SI unit."""
        return value * self.factor if self.factor != 1.0 else value

    def from_si(self, value):
        """An SI value (a number or an array) in the display unit (the exact inverse factor when it
        is a whole number, e.g. 1000 for mm, so that 84.1 mm comes back as 84.1)."""
        if self.factor == 1.0:
            return value
        inverse = 1.0 / self.factor
        return value * inverse if inverse == round(inverse) else value / self.factor

    # ------------------------------------------------------------------ range
    def upper(self, n_gears=None):
        """The upper bound, with the number of gears filled in."""
        return n_gears if self.hi == GEARBOX_GEARS else self.hi

    def range_text(self, n_gears=None) -> str:
        """The allowed range as shown in messages: ``(0, 100000] rpm``, ``[1, 7] (a whole number)``."""
        hi = self.upper(n_gears)
        if hi is None and self.hi == GEARBOX_GEARS:
            text = f"[{self.lo:g}, number of gears]"
        else:
            text = describe_range(self.lo, hi, self.lo_open, self.hi_open, self.unit)
        return text + (" (a whole number)" if self.integer else "")

    @property
    def default_text(self) -> str:
        """Where the default comes from, in words."""
        if isinstance(self.default, str):
            return f"the parameter set's {self.default}"
        return f"{self.default:g}{(' ' + self.unit) if self.unit else ''}"


#: Every scenario input, in the order of a batch's columns and of simulate_shift's keywords.
INPUTS = (
    Input("shift_from", "shift_from", "", "", 1.0, 1, GEARBOX_GEARS, "scenario.shift_from",
          "Gear before the shift", "from", ("--from",), "GEAR", "gear engaged before the shift (1 = first gear)",
          integer=True, counts="a gear number", required=True, widget="gear"),
    Input("shift_to", "shift_to", "", "", 1.0, 1, GEARBOX_GEARS, "scenario.shift_to",
          "Target gear", "to", ("--to",), "GEAR", "target gear: the one the synchronizer engages",
          integer=True, counts="a gear number", required=True, widget="gear"),
    Input("engine_rpm", "engine_speed", "rad/s", "rpm", _RPM, 0.0, 1e5, "scenario.engine_speed",
          "Engine speed at the start of the shift", "engine", ("--engine-rpm",), "RPM",
          "engine speed at the start of the shift", lo_open=True, widget="slider",
          slider=(500.0, 12000.0, 50.0, "%.0f")),
    Input("delta_rpm", "speed_deficit", "rad/s", "rpm", _RPM, 0.0, 1e5, "scenario.speed_deficit",
          "Speed deficit to synchronize", "Δ", ("--delta-rpm",), "RPM",
          "engine speed still to synchronize when the fork engages", widget="slider",
          slider=(0.0, 3000.0, 10.0, "%.0f")),
    Input("fork_force_n", "fork_force", "N", "N", 1.0, 0.0, MAX_FORK_FORCE_N, "scenario.fork_force",
          "Fork force", "F", ("--force",), "N",
          "fork force (held constant, or reached at the end of the rise time)", widget="slider",
          slider=(0.0, 5000.0, 10.0, "%.0f")),
    Input("force_rise_ms", "force_rise_s", "s", "ms", 1e-3, 0.0, MAX_FORCE_RISE_MS, 0.0,
          "Fork force rise time", "rise", ("--force-rise-ms",), "MS",
          "rise time of the fork force: linear from 0 to the fork force, which is then held (0: a step)",
          widget="slider", slider=(0.0, 50.0, 0.5, "%.1f")),
    Input("mu_cone", "mu_cone", "", "", 1.0, 0.0, None, "synchronizer.mu_cone",
          "Cone friction coefficient", "μ", ("--mu",), "MU", "cone friction coefficient", lo_open=True,
          widget="slider", slider=(0.01, 0.30, 0.005, "%.3f")),
    Input("cone_diameter_mm", "cone_diameter", "m", "mm", 1e-3, 0.0, None, "synchronizer.cone_diameter",
          "Mean cone diameter", "D", ("--cone-diameter",), "MM", "mean cone diameter", lo_open=True,
          widget="slider", slider=(30.0, 200.0, 0.1, "%.1f")),
    Input("n_cones", "n_cones", "", "", 1.0, 1, 8, "synchronizer.n_cones",
          "Number of cones", "cones", ("--cones",), "N", "number of friction cones", integer=True,
          counts="a number of cones", widget="slider", slider=(1, 8, 1, "%d")),
)

#: The names of :data:`INPUTS`, in order.
NAMES = tuple(i.name for i in INPUTS)
#: Inputs a batch must have as columns.
REQUIRED = tuple(i.name for i in INPUTS if i.required)
_BY_NAME = {i.name: i for i in INPUTS}
_BY_SI = {i.si_name: i for i in INPUTS}


def get(name: str) -> Input:
    """The :class:`Input` called ``name`` (its user name or its SI name); InputError naming the
    nearest one otherwise."""
    found = _BY_NAME.get(name) or _BY_SI.get(name)
    if found is None:
        from .errors import nearest_key

        raise InputError(f"unknown scenario input '{name}': {nearest_key(str(name), NAMES)}")
    return found


def range_text(name: str, n_gears=None) -> str:
    """The allowed range of the input ``name`` as shown in messages."""
    return get(name).range_text(n_gears)


# --------------------------------------------------------------------------- defaults and units

def _n_gears(params) -> int:
    return params.gearbox.n_gears


def defaults_si(params) -> dict:
    """Every input at the parameter set's value (or its literal default), by SI name, in SI units."""
    out = {}
    for i in INPUTS:
        if isinstance(i.default, str):
            section, key = i.default.split(".", 1)
            v = getattr(getattr(params, section), key)
        else:
            v = i.to_si(i.default)
        out[i.si_name] = int(v) if i.integer else v
    return out


def defaults(params) -> dict:
    """Every input at the parameter set's value (or its literal default), by name, in display units.

    >>> from synchrosim.params import load_params
    >>> d = defaults(load_params())
    >>> d["engine_rpm"], d["cone_diameter_mm"], d["force_rise_ms"], d["n_cones"]
    (9000.0, 84.1, 0.0, 3)
    """
    out = {}
    for i in INPUTS:
        if isinstance(i.default, str):
            section, key = i.default.split(".", 1)
            v = i.from_si(getattr(getattr(params, section), key))
        else:
            v = float(i.default)
        out[i.name] = int(v) if i.integer else v
    return out


def to_si(columns) -> dict:
    """The given inputs (by name, in display units; numbers or arrays) by SI name, in SI units.

    Only the inputs present are converted; other keys are refused.

    >>> to_si({"engine_rpm": 30.0, "cone_diameter_mm": 84.0, "force_rise_ms": 5.0})
    {'engine_speed': 3.141592653589793, 'cone_diameter': 0.084, 'force_rise_s': 0.005}
    """
    out = {}
    for k, v in columns.items():
        i = _BY_NAME.get(k)
        if i is None:
            _unknown(k)
        out[i.si_name] = i.to_si(v)
    return out


def from_si(columns) -> dict:
    """SI columns (by SI name) back in display units, by name: the inverse of :func:`to_si`."""
    out = {}
    for k, v in columns.items():
        i = _BY_SI.get(k)
        if i is None:
            _unknown(k)
        out[i.name] = i.from_si(v)
    return out


def _unknown(name):
    from .errors import nearest_key

    raise InputError(f"unknown scenario input '{name}': {nearest_key(str(name), NAMES)}")


# --------------------------------------------------------------------------- validation

def _fmt(x) -> str:
    x = float(x)
    return repr(x) if not math.isfinite(x) else f"{x:g}"


def empty_messages(n):
    """An object array of ``n`` empty messages (``""``), the ``messages`` of :func:`validate`.

    Filled in place after ``np.empty``: a tenth of the time of ``np.full(n, "", dtype=object)``,
    with the same contents.
    """
    import numpy as np

    messages = np.empty(n, dtype=object)
    messages.fill("")
    return messages


#: From this many rows on, :func:`validate` first marks the rows that may fail in one compiled pass
#: (:func:`synchrosim.solvers.screen.suspects`) and runs its checks on those rows only.
SCREEN_ROWS = 2048


def validate(columns, params, messages=None, *, screen=True):
    """Check every row of the scenario ``columns`` (by name, display units, float arrays of one length).

    An input left out takes the parameter set's value. Returns ``(invalid,
    messages)``: a boolean mask of the rows that fail, and an object array
    with the first problem of each row (``""`` for a good row), a sentence
    that names the input, the value and the allowed range. ``messages``, if
    given, is filled in place; a row that already has a message counts as
    invalid and keeps it.

    Beyond each input's own range: the two gears must differ, and a
    downshift's deficit must be below its target engine speed (else the gear
    would have to start at or below zero speed).

    ``screen`` (for :data:`SCREEN_ROWS` rows or more) looks for the failing
    rows with a compiled pass first; the messages are the same either way.
    """
    import numpy as np

    unknown = [k for k in columns if k not in _BY_NAME]
    if unknown:
        _unknown(unknown[0])
    n = len(next(iter(columns.values()))) if columns else 1
    fresh = messages is None
    if fresh:
        messages = empty_messages(n)
    d = None
    cols = {}
    for i in INPUTS:
        if i.name in columns:
            cols[i.name] = np.asarray(columns[i.name], dtype=float)
        else:
            d = d if d is not None else defaults(params)
            cols[i.name] = np.full(n, float(d[i.name]))
    n_gears = _n_gears(params)
    bad_any = np.zeros(n, dtype=bool) if fresh else messages != ""
    suspect = None
    if screen and n >= SCREEN_ROWS:
        from .solvers.screen import suspects

        suspect = suspects([cols[i.name] for i in INPUTS], INPUTS, n_gears, params.gearbox.ratios)
    if suspect is not None:
        # each row is checked on its own: check only the rows that may fail, and write their messages back
        rows = np.flatnonzero(bad_any | suspect)
        invalid = np.zeros(n, dtype=bool)
        if rows.size:
            sub = messages[rows]
            invalid[rows] = validate({k: v[rows] for k, v in cols.items()}, params, sub, screen=False)[0]
            messages[rows] = sub
        return invalid, messages
    for i in INPUTS:
        v = cols[i.name]
        lo, hi = i.lo, i.upper(n_gears)
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(v) | ((v <= lo) if i.lo_open else (v < lo))
            if hi is not None:
                bad |= (v >= hi) if i.hi_open else (v > hi)
            if i.integer:
                bad |= np.isfinite(v) & (v != np.round(v))
        new = bad & ~bad_any
        if new.any():
            rng = i.range_text(n_gears)
            u = f" {i.unit}" if i.unit else ""
            for k in np.flatnonzero(new):
                x = v[k]
                if np.isnan(x):
                    messages[k] = f"{i.name} = nan (missing or not a number); allowed range {rng}"
                elif i.integer and np.isfinite(x) and x != np.round(x):
                    messages[k] = f"{i.name} = {_fmt(x)}{u} is not a whole number; allowed range {rng}"
                else:
                    messages[k] = f"{i.name} = {_fmt(x)}{u} is outside the allowed range {rng}"
            bad_any |= new
    same = ~bad_any & (cols["shift_from"] == cols["shift_to"])
    for k in np.flatnonzero(same):
        messages[k] = (f"shift_from = shift_to = {_fmt(cols['shift_to'][k])}: a shift needs two "
                       f"different gears in [1, {n_gears}]")
    bad_any |= same
    # a downshift must not ask the gear to start at or below zero speed
    ok = ~bad_any
    if ok.any():
        ratios = np.asarray(params.gearbox.ratios)
        f = np.where(ok, cols["shift_from"], 1).astype(np.int64) - 1
        t = np.where(ok, cols["shift_to"], 2).astype(np.int64) - 1
        target_rpm = cols["engine_rpm"] * ratios[t] / ratios[f]
        down = ok & (t < f) & (cols["delta_rpm"] >= target_rpm)
        for k in np.flatnonzero(down):
            messages[k] = (f"delta_rpm = {_fmt(cols['delta_rpm'][k])} rpm is outside the allowed range "
                           f"[0, {target_rpm[k]:.6g}) rpm: a downshift's deficit must be below its "
                           f"target engine speed")
        bad_any |= down
    return bad_any, messages


def check_values(values, params) -> dict:
    """Validate single values (by name, display units) as :func:`validate` does; return them as floats.

    A value that is not a real number (a boolean, text, a complex number, None)
    is refused naming the input and its allowed range; the first problem
    raises :class:`InputError`.
    """
    import numbers

    import numpy as np

    from .errors import show_value

    n_gears = _n_gears(params)
    cols = {}
    for k, v in values.items():
        i = get(k)
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            raise InputError(f"{k} = {show_value(v)} is not a real number; allowed range {i.range_text(n_gears)}")
        cols[i.name] = np.array([float(v)])
    invalid, messages = validate(cols, params)
    if invalid[0]:
        raise InputError(messages[0])
    return {k: float(c[0]) for k, c in cols.items()}


# --------------------------------------------------------------------------- command line

def _option_help(i: Input, extra: str = "") -> str:
    rng = i.range_text()
    return f"{i.help} [{i.unit_text}], allowed {rng}; default: {i.default_text}{extra}"


def add_cli_options(parser, names=NAMES, extra_help=None) -> None:
    """Add one option per input in ``names`` to an argparse ``parser``: its flag(s), its type (int
    for whole inputs), its metavar and a help text with the unit, the allowed range and where the
    default comes from. The parsed value is stored under the input's name (``args.engine_rpm``)."""
    extra_help = extra_help or {}
    for name in names:
        i = get(name)
        parser.add_argument(*i.flags, dest=i.name, type=int if i.integer else float, metavar=i.metavar,
                            default=None, help=_option_help(i, extra_help.get(i.name, "")))


def cli_values(args, names=NAMES) -> dict:
    """The inputs given on the command line (parsed by :func:`add_cli_options`), by name."""
    return {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}


def columns_text(names=None) -> str:
    """The inputs with their units, for help texts: ``engine_rpm [rpm], ..., n_cones [-]``."""
    return ", ".join(f"{n} [{get(n).unit_text}]" for n in (NAMES if names is None else names))


def option_for(name: str) -> Optional[str]:
    """The command-line option of the input ``name`` (``--engine-rpm``), or None."""
    i = _BY_NAME.get(name)
    return i.flags[0] if i is not None else None


# --------------------------------------------------------------------------- sweeps and plots

@dataclass(frozen=True)
class SweepAxis:
    """A sweep axis over a scenario input: the column it varies, its unit, whether values must be whole."""

    column: str
    unit: str          # display unit ("" for dimensionless)
    integer: bool
    counts: str        # what a whole value counts ("a gear number"), "" when not whole


def sweep_aliases() -> dict:
    """Parameter keys that are also inputs (their default is read there): sweeping one sweeps the input.

    ``{"mu_cone": "mu_cone", "synchronizer.mu_cone": "mu_cone", "cone_diameter": "cone_diameter_mm", ...}``
    """
    out = {}
    for i in INPUTS:
        if isinstance(i.default, str) and i.default.startswith("synchronizer."):
            key = i.default.split(".", 1)[1]
            out[key] = i.name
            out[i.default] = i.name
    return out


def sweep_axis(name: str) -> Optional[SweepAxis]:
    """The sweep axis of a varied ``name`` if it is a scenario input (or one of its
    :func:`sweep_aliases`), else None (a parameter of the set)."""
    column = name if name in _BY_NAME else sweep_aliases().get(name)
    if column is None:
        return None
    i = _BY_NAME[column]
    return SweepAxis(i.name, i.unit, i.integer, i.counts if i.integer else "")


def plot_label(name: str) -> str:
    """The axis label of an input with its unit: ``"Fork force [N]"``."""
    return get(name).label_with_unit


def legend_symbol(name: str) -> tuple:
    """(short name, display unit) of an input, for legends such as ``F = 1500 N``."""
    i = get(name)
    return i.symbol, i.unit


def widget_spec(name: str) -> dict:
    """What the explorer needs to draw the input's widget, in display units.

    Keys: ``name``, ``label`` (without unit), ``unit`` (``-`` when
    dimensionless), ``widget`` (gear | slider | number), the slider's ``lo``,
    ``hi``, ``step`` and ``fmt`` (None for gears: the set's gears), the
    allowed range (``allowed_lo``, ``allowed_hi``, ``lo_open``, ``hi_open``,
    the upper bound of gears being the set's number of gears), ``integer``
    and ``help`` (a sentence with the allowed range and the default's source).
    """
    i = get(name)
    lo, hi, step, fmt = i.slider if i.slider is not None else (None, None, None, "%g")
    allowed = i.range_text()
    sentence = i.help[0].upper() + i.help[1:]
    return {"name": i.name, "label": i.label, "unit": i.unit_text, "widget": i.widget, "lo": lo, "hi": hi,
            "step": step, "fmt": fmt, "integer": i.integer, "allowed_lo": i.lo,
            "allowed_hi": None if i.hi == GEARBOX_GEARS else i.hi, "lo_open": i.lo_open, "hi_open": i.hi_open,
            "help": f"{sentence}. Allowed range {allowed}; default: {i.default_text}."}
