"""Pure functions behind the explorer's pages: no Streamlit here.

The pages pass plain dictionaries of input values in the units shown on the
screen (rpm, N, mm, deg, ...) and get back the library's own objects
(:class:`~synchrosim.result.ShiftResult`, the checks of
:func:`~synchrosim.analyses.design_checks.design_checks`, the Dataset of
:func:`~synchrosim.analyses.sweep.sweep`), figures drawn by the library's
plotting functions, and download payloads. Every number on the screen comes
from those functions; nothing here evaluates user text.
"""

from __future__ import annotations

import io
import json
import math
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .. import scenario
from ..errors import InputError, ParameterError, SynchrosimError
from ..params import ParameterSet, builtin_sets, load_params, load_params_text, schema
from ..params.toml_files import toml_string
from ..params.units import factor as _factor, from_si
from ..params.friction_laws import BUILTIN_LAWS as _BUILTIN_LAWS, LAW_DEFAULTS as _LAW_DEFAULTS, \
    LAW_FIELDS as _LAW_FIELDS

__all__ = [
    "InputSpec", "SCENARIO_INPUTS", "SYNCHRONIZER_INPUTS", "ALL_INPUTS", "input_defaults", "input_specs",
    "params_for", "ShiftOutcome", "run_shift", "shift_checks", "shift_figure_png", "shift_force_trace",
    "force_profile_text", "scenario_json", "ForceTableUpload", "load_uploaded_force_table",
    "MAX_FORCE_TABLE_UPLOAD_BYTES",
    "scenario_csv", "traces_csv", "FRICTION_LAWS", "FRICTION_LAW_TEXT", "LAW_INPUTS", "law_inputs",
    "law_defaults", "friction_law_options", "friction_arguments", "mu_frame", "friction_text", "stick_text",
    "ASSIST_SOURCES", "ASSIST_CONTROLLERS", "ASSIST_INPUTS", "assist_defaults", "assist_torque_default",
    "assist_of", "assist_arguments", "full_speed_change", "assist_metrics", "assist_frame",
    "CHECK_LABELS", "checks_frame", "checks_matrix", "run_checks",
    "SweepDim", "sweepable", "sweep_label", "output_label", "SWEEP_OUTPUTS", "MAX_SWEEP_POINTS",
    "MAX_SWEEP_COUNT", "sweep_points", "run_sweep", "sweep_base", "sweep_figure_png", "sweep_csv", "sweep_summary",
    "MAX_PARAM_UPLOAD_BYTES", "load_uploaded_params", "shift_param_sets", "fmt",
    "DOG_ANGLE_RANGE_DEG", "MAX_ENGAGEMENT_SAMPLES", "ENGAGEMENT_STATUS", "engagement_dog_angle_default",
    "engagement_summary", "engagement_pngs", "engagement_monte_carlo_summary", "monte_carlo_png",
    "MAX_ROBUST_SAMPLES", "ROBUST_METHODS", "ROBUST_KINDS", "ROBUST_RESULTS", "robust_variables", "robust_value",
    "robust_defaults", "tolerance_text", "robust_fixed", "RobustOutcome", "run_monte_carlo", "quantiles_frame",
    "failures_frame", "robust_png", "robust_json",
    "COMPARE_OVERRIDES", "COMPARE_CONDITIONS", "COMPARE_POINTS", "COMPARE_SUMMARY", "override_help",
    "design_overrides", "design_params", "compare_condition_defaults", "overrides_text", "DesignOutcome",
    "Comparison", "compare_designs", "compare_summary", "compare_summary_frame", "status_differences",
    "compare_figure", "compare_png", "compare_json",
    "MAX_OPTIMIZE_DESIGNS", "MAX_OPTIMIZE_WORK", "OPTIMIZE_TOLERANCE_DEFAULTS", "OPTIMIZE_SEARCH_DEFAULTS",
    "OPTIMIZE_RELIABILITY_DEFAULTS", "optimize_variables", "optimize_objectives", "optimize_tolerances",
    "optimize_set_values", "optimize_arguments", "OptimizeOutcome", "optimize_work", "run_optimize",
    "optimize_toml", "optimize_json", "optimize_design_frame", "optimize_objectives_frame",
    "optimize_binding_frame", "optimize_nominal_checks", "optimize_png",
]

RPM = 2.0 * math.pi / 60.0

_POWERS = __import__("re").compile(r"(?<=[A-Za-z])\^([23])(?![0-9])")
_PRODUCT = __import__("re").compile(r"\b(N|kg|W|J|m|s|Pa|MPa|Mg)\*(?=[A-Za-z])")
_SPACED = ((__import__("re").compile(r"\bkg m(?![A-Za-z])"), "kg·m"),
           (__import__("re").compile(r"\bN m s(?![A-Za-z])"), "N·m·s"),
           (__import__("re").compile(r"\bN m(?![A-Za-z])|\bNm\b"), "N·m"))


def pretty_units(text) -> str:
    """Units written one way on every page: W/mm², mm², kg·m², N·m (``W/mm^2``, ``N*m``, ``N m``, ``Nm``
    rewritten).

    >>> pretty_units("tau = 3.1 N m, 0.7 W/mm^2, 2 kg*m^2, J = 0.04 kg m^2, D [N m s], c_1 [N*m*s], 1500 N must")
    'tau = 3.1 N·m, 0.7 W/mm², 2 kg·m², J = 0.04 kg·m², D [N·m·s], c_1 [N·m·s], 1500 N must'
    """
    text = _POWERS.sub(lambda m: "²" if m.group(1) == "2" else "³", str(text))
    text = _PRODUCT.sub(r"\1·", text)
    for pattern, unit in _SPACED:
        text = pattern.sub(unit, text)
    return text


# --------------------------------------------------------------------------- inputs

@dataclass(frozen=True)
class InputSpec:
    """One input of the Shift page: label with unit, widget kind and range (display units)."""

    name: str
    label: str
    unit: str              # "-" for dimensionless
    widget: str            # slider | number | gear
    lo: Optional[float] = None
    hi: Optional[float] = None
    step: Optional[float] = None
    fmt: str = "%g"
    integer: bool = False
    optional: bool = False
    help: str = ""
    section: str = "scenario"   # scenario | synchronizer
    si_unit: str = ""           # for synchronizer fields set through ParameterSet.replace
    lo_open: bool = False       # the allowed range excludes lo / hi
    hi_open: bool = False

    @property
    def full_label(self) -> str:
        return f"{self.label} [{self.unit}]"


def _sync_field(key: str, step: float, label: Optional[str] = None, widget: str = "number", lo=None, hi=None,
                fmt: str = "%g") -> InputSpec:
    f = schema.SYNCHRONIZER[key]
    unit = pretty_units(f.display_unit) or "-"
    sym = f" {f.symbol}" if f.symbol and widget != "slider" else ""
    rng = _describe(f)
    doc = pretty_units(f"{f.doc}{sym}. Allowed range {rng}." +
                       ("" if f.required else " Optional: leave empty if unknown."))
    return InputSpec(key, label or f.doc, unit, widget, lo=lo if lo is not None else f.lo,
                     hi=hi if hi is not None else f.hi, step=step, fmt=fmt, integer=f.kind == "int",
                     optional=not f.required, help=doc, section="synchronizer", si_unit=f.si_unit,
                     lo_open=f.lo_open if lo is None else False, hi_open=f.hi_open if hi is None else False)


def _describe(f) -> str:
    from ..errors import describe_range

    return describe_range(f.lo, f.hi, f.lo_open, f.hi_open, f.display_unit)


def _scenario_field(name: str) -> InputSpec:
    """A scenario input's widget as :func:`synchrosim.scenario.widget_spec` declares it."""
    w = scenario.widget_spec(name)
    return InputSpec(name, w["label"], pretty_units(w["unit"]), w["widget"], lo=w["lo"], hi=w["hi"], step=w["step"],
                     fmt=w["fmt"], integer=w["integer"], help=pretty_units(w["help"]))


#: Scenario inputs of the Shift page (the others, mu_cone, cone diameter and n_cones, are set as
#: synchronizer parameters), from :data:`synchrosim.scenario.INPUTS`.
_PAGE_SCENARIO = ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n", "force_rise_ms")

#: The scenario: gears, speeds, force and its rise, and the horizon (the batch columns' names and units).
SCENARIO_INPUTS = tuple(_scenario_field(n) for n in _PAGE_SCENARIO) + (
    InputSpec("horizon_s", "Horizon", "s", "number", 0.0, 100.0, 0.5, "%g", lo_open=True,
              help="Longest time simulated; a shift not synchronized by then is reported as such."),
)


def _schema_slider(key: str) -> dict:
    """The slider range and format of the scenario input whose default is ``synchronizer.key``."""
    w = scenario.widget_spec(scenario.sweep_aliases()[key])
    return dict(lo=w["lo"], hi=w["hi"], fmt=w["fmt"])


def _page_key(name: str) -> str:
    """The Shift page's key of a scenario input: its name, or the synchronizer key it is read from."""
    default = scenario.get(name).default
    return default.split(".", 1)[1] if isinstance(default, str) and default.startswith("synchronizer.") else name

#: Every synchronizer parameter, in the units of the parameter files.
SYNCHRONIZER_INPUTS = (
    _sync_field("mu_cone", 0.005, scenario.get("mu_cone").label, "slider", **_schema_slider("mu_cone")),
    _sync_field("cone_diameter", 0.1, scenario.get("cone_diameter_mm").label, "slider",
                **_schema_slider("cone_diameter")),
    _sync_field("n_cones", 1, scenario.get("n_cones").label, "slider", **_schema_slider("n_cones")),
    _sync_field("cone_angle", 0.05, "Cone angle"),
    _sync_field("generatrix_half_length", 0.1, "Half length of the cone generatrix"),
    _sync_field("sleeve_diameter", 0.1, "Mean sleeve diameter"),
    _sync_field("flank_angle", 0.5, "Spline flank angle"),
    _sync_field("mu_flank", 0.005, "Flank friction coefficient"),
    _sync_field("mu_fork", 0.005, "Fork friction coefficient"),
    _sync_field("cone_width", 0.1, "Width of one cone's friction surface"),
    _sync_field("friction_area", 10.0, "Total friction area"),
    _sync_field("ring_stress_per_force", 0.0001, "Ring stress per fork force", fmt="%.5f"),
    _sync_field("ring_yield_strength", 1.0, "Ring yield strength"),
)

ALL_INPUTS = SCENARIO_INPUTS + SYNCHRONIZER_INPUTS
_SPEC = {s.name: s for s in ALL_INPUTS}


# --------------------------------------------------------------------------- friction law inputs

#: The friction laws the Shift page offers (:data:`synchrosim.params.friction_laws.BUILTIN_LAWS`).
FRICTION_LAWS = tuple(_BUILTIN_LAWS)

#: Each law in one line (mu of the sliding speed v, the cone pressure p and the ring temperature T).
FRICTION_LAW_TEXT = {
    "constant": "μ = μ_cone whatever the speed: the thesis's (Eq. 4, Table 3).",
    "stribeck": "μ = μ_cone + (μ_static − μ_cone) exp(−(v/v_s)²): rises to μ_static as the sliding speed v "
                "falls to 0.",
    "log_speed": "μ = μ_cone + a ln(max(v, v_floor)/v_ref): logarithmic in the sliding speed v.",
    "fitted": "μ = μ_cone + (μ_static − μ_cone) exp(−(v/v_s)²) + a ln(max(v, v_floor)/v_ref) "
              "+ c_p (p − p_ref) + c_T (T − T_ref): every term, in the sliding speed v, the cone pressure p and "
              "the ring temperature T.",
}

_LAW_LABELS = {"mu_static": "Static friction coefficient", "stribeck_speed": "Stribeck speed",
               "speed_log_slope": "Speed log slope", "reference_speed": "Reference speed",
               "speed_floor": "Speed floor", "pressure_slope": "Pressure slope",
               "reference_pressure": "Reference pressure", "temperature_slope": "Temperature slope",
               "reference_temperature": "Reference temperature"}
_LAW_STEPS = {"mu_static": 0.005, "stribeck_speed": 0.05, "speed_log_slope": 0.001, "reference_speed": 0.1,
              "speed_floor": 0.005, "pressure_slope": 0.001, "reference_pressure": 0.5,
              "temperature_slope": 0.0005, "reference_temperature": 5.0}


def _law_unit(display_unit: str) -> str:
    """A coefficient's unit as the page writes it: '-' for none, °C for degC."""
    return {"": "-", "degC": "°C"}.get(display_unit, pretty_units(display_unit))


def _law_field(key: str) -> InputSpec:
    from ..errors import describe_range

    f = _LAW_FIELDS[key]
    unit = _law_unit(f.display_unit)
    rng = describe_range(f.lo, f.hi, f.lo_open, f.hi_open, "" if unit == "-" else unit)
    extra = " It starts at μ_cone (no rise at rest) until you set it." if key == "mu_static" else ""
    doc = "μ_static, the " + f.doc.split(";")[0] if key == "mu_static" else f.doc.replace("mu", "μ")
    return InputSpec(f"law_{key}", _LAW_LABELS[key], unit, "number", lo=f.lo, hi=f.hi, step=_LAW_STEPS[key],
                     help=f"{doc}. Allowed range {rng}.{extra}", section="friction",
                     si_unit=f.si_unit, lo_open=f.lo_open, hi_open=f.hi_open)


#: Every coefficient of the built-in laws, in display units (key ``law_<name>`` in the page's values).
LAW_INPUTS = {k: _law_field(k) for k in _LAW_FIELDS}


def law_inputs(law: str) -> tuple:
    """The coefficient inputs of ``law`` (none for ``constant`` or a law of the user's own)."""
    return tuple(LAW_INPUTS[k] for k in _BUILTIN_LAWS.get(law, ()))


def _law_display(key: str, si_value):
    f = _LAW_FIELDS[key]
    if si_value is None:
        return None
    if f.si_unit in ("", "degC"):
        return _round(float(si_value))
    return _round(float(si_value) / _factor(f.display_unit, f.si_unit))


def _law_si(key: str, value) -> float:
    """A coefficient typed in display units, in SI (temperatures stay degC)."""
    f = _LAW_FIELDS[key]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"friction.{key} = {value!r} is not a number")
    if f.si_unit in ("", "degC"):
        return float(value)
    return float(value) * _factor(f.display_unit, f.si_unit)


def law_defaults(params: ParameterSet) -> dict:
    """The friction law inputs at the parameter set's values (its ``[friction]`` section, else the constant
    law), coefficients in display units; ``law_mu_static`` None: μ_static is μ_cone."""
    spec = getattr(params, "friction", None)
    law = "constant" if spec is None else spec.law
    values = {**_LAW_DEFAULTS, **(spec.values if spec is not None and spec.builtin else {})}
    return {"friction_law": law, **{f"law_{k}": _law_display(k, values.get(k)) for k in _LAW_FIELDS}}


def friction_law_options(params: ParameterSet) -> list:
    """The laws to choose from: the built-in ones, and the parameter set's own law if it names one."""
    spec = getattr(params, "friction", None)
    return list(FRICTION_LAWS) + ([spec.law] if spec is not None and not spec.builtin else [])


def friction_arguments(params: ParameterSet, values: dict) -> dict:
    """``friction_law`` and ``friction_parameters`` (SI, temperatures in degC) of
    :func:`synchrosim.simulate_shift` for the page's values; {} without a law in them (the set's own).

    >>> from synchrosim import load_params
    >>> friction_arguments(load_params(), {"friction_law": "stribeck", "law_mu_static": 0.13,
    ...                                    "law_stribeck_speed": 0.5, "law_pressure_slope": -0.002})
    {'friction_law': 'stribeck', 'friction_parameters': {'mu_static': 0.13, 'stribeck_speed': 0.5}}
    """
    law = values.get("friction_law")
    spec = getattr(params, "friction", None)
    if law is None:
        return {}
    if law == "constant":          # the thesis's; it replaces a law of the parameter set
        return {} if spec is None else {"friction_law": "constant"}
    if law in _BUILTIN_LAWS:
        coef = {k: _law_si(k, values[f"law_{k}"]) for k in _BUILTIN_LAWS[law]
                if values.get(f"law_{k}") is not None}
        return {"friction_law": law, "friction_parameters": coef}
    if spec is not None and spec.law == law:
        return {"friction_law": spec}
    raise InputError(f"friction law = {law!r}: choose one of {', '.join(friction_law_options(params))}")


def _law_key(key: str) -> str:
    """A coefficient's key in the scenario file, with its unit (as ``FrictionSpec.to_dict`` names it)."""
    f = _LAW_FIELDS[key]
    if f.si_unit == "degC":
        return key + "_c"
    u = f.display_unit
    return key + ("_" + u.replace("1/", "per_").replace("/", "_").lower() if u else "")


def _friction_with_units(values: dict) -> Optional[dict]:
    """The law and its coefficients (display units, the units in the keys) for the scenario file."""
    law = values.get("friction_law")
    if law is None:
        return None
    return {"law": law, **{_law_key(k): values.get(f"law_{k}") for k in _BUILTIN_LAWS.get(law, ())}}


def _friction_from_json(filename: str, raw) -> dict:
    """The page's law values from a scenario file's ``friction`` object (checked by the library)."""
    where = f"scenario file '{filename}'"
    if not isinstance(raw, dict) or not isinstance(raw.get("law"), str) or not raw["law"].strip():
        raise InputError(f"{where}: \"friction\" must hold a \"law\" ({', '.join(FRICTION_LAWS)}) and its "
                         f"coefficients")
    law = raw["law"].strip()
    out = {"friction_law": law}
    from ..params.friction_laws import friction_spec

    if law not in _BUILTIN_LAWS:       # the parameter set's own law, its coefficients in its file
        try:
            friction_spec(law)
        except SynchrosimError as e:
            raise InputError(f"{where}: {e}") from None
        if len(raw) > 1:
            raise InputError(f"{where}: friction law {law!r} is not built in; its coefficients come from the "
                             f"parameter set's [friction] section, not from the scenario")
        return out
    keys = {_law_key(k): k for k in _BUILTIN_LAWS[law]}
    unknown = sorted(set(raw) - set(keys) - {"law"})
    if unknown:
        takes = ", ".join(keys) if keys else "no coefficients"
        raise InputError(f"{where}: friction {unknown[0]} is not a coefficient of the law {law!r} (it takes "
                         f"{takes})")
    si = {}
    for key, name in keys.items():
        v = raw.get(key)
        if v is None:
            if name != "mu_static" and key in raw:
                raise InputError(f"{where}: friction {key} = null; give a number")
            if name == "mu_static":        # null or left out: mu_static is mu_cone
                out["law_mu_static"] = None
            continue                           # left out: the parameter set's value
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise InputError(f"{where}: friction {key} = {v!r} is not a number")
        out[f"law_{name}"] = float(v)
        si[name] = _law_si(name, float(v))
    try:
        friction_spec(law, **si)
    except SynchrosimError as e:
        raise InputError(f"{where}: {e}") from None
    return out


# --------------------------------------------------------------------------- speed control (clutchless shift)

#: The Shift page's choices of speed control before the synchronizer: none (the synchronizer alone, the
#: thesis's) or a source on the engine shaft (:func:`synchrosim.assist.simulate_assisted_shift`).
ASSIST_SOURCES = ("none", "motor", "engine")
ASSIST_SOURCE_TEXT = {"none": "none: the synchronizer alone (the thesis's)",
                      "motor": "motor: an electric machine on the crankshaft",
                      "engine": "engine: the engine's own torque (it cannot brake beyond its drag)"}
#: The speed controllers (:data:`synchrosim.params.assist_set.CONTROLLERS`).
ASSIST_CONTROLLERS = ("pi", "time_optimal")
ASSIST_CONTROLLER_TEXT = {"pi": "PI with anti-windup", "time_optimal": "time-optimal (needs a rate limit)"}

#: The speed control's number inputs (display units), keys of the page's values.
ASSIST_INPUTS = {
    "assist_torque_nm": InputSpec("assist_torque_nm", "Source torque limit", "N·m", "number", lo=0.0, hi=1e5,
                                  step=10.0, section="assist",
                                  help="The source's torque limit up to its base speed, on the engine shaft "
                                       "(`assist_torque_nm`); it starts at the assist file's value for the source "
                                       "(params/data/phases/assist.toml, an assumption). Allowed range "
                                       "[0, 100000] N·m."),
    "assist_handover_rpm": InputSpec("assist_handover_rpm", "Handover residual", "rpm", "number", lo=0.0, hi=1e5,
                                     step=10.0, lo_open=True, section="assist",
                                     help="The engine-speed residual at which the synchronizer takes over from "
                                          "the speed control (`handover_rpm`). Allowed range (0, 100000] rpm."),
}


def assist_torque_default(source: str) -> float:
    """The source's torque limit of the built-in assist file [N·m, engine shaft] (``motor`` 200, ``engine`` 250)."""
    from ..params.assist_set import load_assist

    return _round(float(load_assist()[source]["torque_max"]))


def assist_defaults() -> dict:
    """The speed-control inputs at the built-in assist file's values: no speed control, and for a source
    the file's handover residual [rpm], controller and whether the source keeps acting during
    synchronization; ``assist_torque_nm`` None: the chosen source's limit (:func:`assist_torque_default`)."""
    from ..params.assist_set import load_assist

    ctrl = load_assist()["controller"]
    return {"assist": "none", "assist_torque_nm": None, "assist_handover_rpm": _round(ctrl["handover_rpm"] / RPM),
            "assist_controller": ctrl["kind"], "assist_in_sync": bool(ctrl["assist_in_sync"])}


def assist_of(values: dict) -> str:
    """The page's speed-control choice: "none", "motor" or "engine"."""
    return values.get("assist") or "none"


def assist_arguments(values: dict) -> dict:
    """The keywords of :func:`synchrosim.simulate_shift` for the page's speed control ({} for none);
    with a source, ``delta_rpm`` None: the shift's whole engine speed change.

    >>> assist_arguments({"assist": "motor", "assist_torque_nm": 150.0, "assist_handover_rpm": 100.0,
    ...                   "assist_controller": "pi", "assist_in_sync": False})
    {'assist': 'motor', 'assist_torque_nm': 150.0, 'handover_rpm': 100.0, 'assist_options': {'controller': 'pi', \
'assist_in_sync': False}, 'delta_rpm': None}
    """
    source = assist_of(values)
    if source == "none":
        return {}
    if source not in ASSIST_SOURCES:
        raise InputError(f"speed control = {source!r}; choose one of: {', '.join(ASSIST_SOURCES)}")
    d = assist_defaults()
    torque = values.get("assist_torque_nm")
    return {"assist": source, "assist_torque_nm": assist_torque_default(source) if torque is None else torque,
            "handover_rpm": values.get("assist_handover_rpm", d["assist_handover_rpm"]),
            "assist_options": {"controller": values.get("assist_controller") or d["assist_controller"],
                               "assist_in_sync": bool(values.get("assist_in_sync", d["assist_in_sync"]))},
            "delta_rpm": None}


def full_speed_change(params: ParameterSet, values: dict) -> Optional[float]:
    """The shift's whole engine speed change |n_E (1 - r_to / r_from)| [rpm], what the speed control starts
    from (:func:`synchrosim.assist.full_speed_change_rpm`); None for gears the set does not have."""
    from ..assist import full_speed_change_rpm

    a, b, n = values.get("shift_from"), values.get("shift_to"), params.gearbox.n_gears
    try:
        if not (1 <= int(a) <= n and 1 <= int(b) <= n and a != b) or not _positive(values.get("engine_rpm")):
            return None
        return float(full_speed_change_rpm(params, int(a), int(b), float(values["engine_rpm"])))
    except (TypeError, ValueError):
        return None


def _assist_with_units(values: dict) -> dict:
    """The speed control for the scenario file, with the library's names (``ShiftResult.to_dict``'s)."""
    source = assist_of(values)
    if source == "none":
        return {"source": "none"}
    d = assist_defaults()
    return {"source": source, "assist_torque_nm": values.get("assist_torque_nm"),
            "handover_rpm": values.get("assist_handover_rpm", d["assist_handover_rpm"]),
            "controller": values.get("assist_controller") or d["assist_controller"],
            "assist_in_sync": bool(values.get("assist_in_sync", d["assist_in_sync"]))}


def _assist_from_json(filename: str, raw) -> dict:
    """The page's speed-control values from a scenario file's ``assist`` object."""
    where = f"scenario file '{filename}'"
    keys = ("source", "assist_torque_nm", "handover_rpm", "controller", "assist_in_sync")
    if not isinstance(raw, dict) or raw.get("source") not in ASSIST_SOURCES:
        got = raw.get("source") if isinstance(raw, dict) else raw
        raise InputError(f"{where}: \"assist\" must hold a \"source\" ({', '.join(ASSIST_SOURCES)}); it has "
                         f"{got!r}")
    unknown = sorted(set(raw) - set(keys))
    if unknown:
        raise InputError(f"{where}: assist {unknown[0]} is not a speed-control value (it takes "
                         f"{', '.join(keys)})")
    out = {**assist_defaults(), "assist": raw["source"]}
    if raw["source"] == "none":
        if len(raw) > 1:
            raise InputError(f"{where}: assist source 'none' takes no other values")
        return out
    for key, name in (("assist_torque_nm", "assist_torque_nm"), ("handover_rpm", "assist_handover_rpm")):
        if key not in raw:
            continue
        v = raw[key]
        spec = ASSIST_INPUTS[name]
        if v is None and key == "assist_torque_nm":          # null: the source's own limit
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(f"{where}: assist {key} = {v!r} is not a number")
        problem = number_problem(v, lo=spec.lo, hi=spec.hi, lo_open=spec.lo_open, unit=spec.unit)
        if problem:
            raise InputError(f"{where}: assist {key} = {v!r} {spec.unit}: {problem}")
        out[name] = float(v)
    if "controller" in raw:
        if raw["controller"] not in ASSIST_CONTROLLERS:
            raise InputError(f"{where}: assist controller = {raw['controller']!r}; choose one of: "
                             f"{', '.join(ASSIST_CONTROLLERS)}")
        out["assist_controller"] = raw["controller"]
    if "assist_in_sync" in raw:
        if not isinstance(raw["assist_in_sync"], bool):
            raise InputError(f"{where}: assist assist_in_sync = {raw['assist_in_sync']!r}: give true or false")
        out["assist_in_sync"] = raw["assist_in_sync"]
    return out


def assist_metrics(result) -> tuple:
    """The timeline of an assisted shift (``ShiftResult.assist``) as the page shows it: (label with unit,
    text, help) tuples; () for a shift without speed control."""
    a = getattr(result, "assist", None)
    if not a:
        return ()

    def ms(key, spec):
        return fmt(None if a.get(key) is None else a[key] * 1e3, spec)

    return (
        ("Speed matching [ms]", ms("t_speed_match_s", "{:.1f}"),
         f"The {a['assist']} matches the speed, from the old gear's opening to the handover."),
        ("Synchronizer time [ms]", ms("t_sync_s", "{:.3f}"),
         "t_sync: the synchronizer closes the residual, from the handover to sync."),
        ("Whole shift [ms]", ms("t_total_s", "{:.1f}"),
         f"Torque ramp-down ({a['t_ramp_down_s'] * 1e3:g} ms), speed matching, synchronization and torque "
         f"ramp-up ({a['t_ramp_up_s'] * 1e3:g} ms; the ramps are assumptions of the assist file)."),
        ("Residual at handover [rpm]", fmt(a.get("residual_rpm_at_handover"), "{:.1f}"),
         "The engine-speed difference the synchronizer takes over (the speed control hands over below "
         f"{a['handover_rpm']:g} rpm; its sensor lags)."),
        ("Torque hole [N·m·s]", fmt(a.get("torque_hole_nms"), "{:.3g}"),
         f"The drive torque missing at the wheels over the shift: {a['drive_torque_nm']:g} N·m times the "
         "interruption, the ramps counted half."),
        ("Source's work [J]", fmt(a.get("assist_energy_j"), "{:.0f}"),
         f"The {a['assist']}'s work on the engine shaft during the shift (negative: it braked)."),
    )


def assist_frame(result):
    """The source's torque [N·m, engine shaft] and the engine speed [rpm] against time [ms]
    (``ShiftResult.assist_traces``) for the Shift page's charts (a DataFrame), or None without speed
    control or traces."""
    import pandas as pd

    tr = getattr(result, "assist_traces", None)
    if result.time is None or not tr:
        return None
    return pd.DataFrame({"time [ms]": np.asarray(result.time, dtype=float) * 1e3,
                         "source torque [N·m]": np.asarray(tr["assist_torque_nm"], dtype=float),
                         "engine speed [rpm]": np.asarray(tr["engine_rpm"], dtype=float)})


def input_specs(params: ParameterSet, values: Optional[dict] = None) -> dict:
    """The input specifications with slider ranges widened to hold the set's (and given) values."""
    d = input_defaults(params)
    if values:
        d.update({k: v for k, v in values.items() if v is not None})
    out = {}
    for s in ALL_INPUTS:
        lo, hi = s.lo, s.hi
        v = d.get(s.name)
        if s.widget == "slider" and v is not None:
            lo = min(lo, v)
            hi = max(hi, v)
        out[s.name] = InputSpec(**{**s.__dict__, "lo": lo, "hi": hi})
    return out


def input_defaults(params: ParameterSet) -> dict:
    """Every Shift-page input at the parameter set's value, in display units."""
    syn = params.synchronizer
    d = {k: v for k, v in scenario.defaults(params).items() if k in _PAGE_SCENARIO}
    d["horizon_s"] = 10.0
    for s in SYNCHRONIZER_INPUTS:
        v = getattr(syn, s.name)
        if v is None:
            d[s.name] = None
        elif s.integer:
            d[s.name] = int(v)
        else:
            f = schema.SYNCHRONIZER[s.name]
            d[s.name] = _round(from_si(float(v), f.si_unit, f.display_unit) if f.display_unit else float(v))
    d.update(law_defaults(params))
    d.update(assist_defaults())
    return d


def _round(x: float) -> float:
    """Undo unit-conversion noise (84.10000000000001 mm -> 84.1 mm)."""
    return float(f"{x:.12g}")


def _to_si(spec: InputSpec, value):
    f = schema.SYNCHRONIZER[spec.name]
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{spec.name} = {value!r} is not a number")
    if spec.integer:
        return int(value) if float(value) == int(value) else float(value)
    factor = _factor(f.display_unit, f.si_unit) if f.display_unit else 1.0
    return float(value) * factor


def params_for(params: ParameterSet, values: dict) -> ParameterSet:
    """The parameter set with the page's synchronizer values, and its design speed at the shift's start.

    The design checks of a shift run at the set's design engine speed; the
    Shift page checks the shift it shows, so the design speed of its
    direction (upshift or downshift) is set to the page's engine speed.
    Raises ParameterError/InputError with the library's messages.
    """
    syn = {}
    for s in SYNCHRONIZER_INPUTS:
        if s.name in values:
            syn[s.name] = _to_si(s, values[s.name])
    p = params.replace(synchronizer=syn) if syn else params
    a, b = values.get("shift_from"), values.get("shift_to")
    rpm = values.get("engine_rpm")
    if a is not None and b is not None and rpm is not None and a != b and _positive(rpm):
        key = "upshift_engine_speed" if b > a else "downshift_engine_speed"
        p = p.replace(design={key: float(rpm) * RPM})
    return p


def number_problem(value, *, lo=None, hi=None, lo_open=False, hi_open=False, integer=False, optional=False,
                   unit="") -> Optional[str]:
    """Why a number typed into a field cannot be used (None when it can): the allowed range, in the field's unit.

    >>> number_problem(-5.0, lo=0.0, unit="N")
    'allowed range >= 0 N'
    >>> number_problem(2.5, lo=1, integer=True) is None, number_problem(2.5, lo=1, integer=True)[:5]
    (False, 'whole')
    """
    from ..errors import describe_range

    rng = "allowed range " + describe_range(lo, hi, lo_open, hi_open, pretty_units(unit) if unit != "-" else "")
    if value is None:
        return None if optional else "a value is needed; " + rng
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "not a number; " + rng
    bad = not math.isfinite(v)
    if not bad and lo is not None:
        bad = v <= lo if lo_open else v < lo
    if not bad and hi is not None:
        bad = v >= hi if hi_open else v > hi
    if bad:
        return rng
    if integer and v != int(v):
        return "whole numbers only; " + rng
    return None


def _positive(x) -> bool:
    try:
        return math.isfinite(float(x)) and float(x) > 0
    except (TypeError, ValueError):
        return False


# --------------------------------------------------------------------------- shift page

@dataclass(frozen=True)
class ShiftOutcome:
    """What the Shift page shows: the result and the checks, or the error that stopped them."""

    result: object = None          # ShiftResult
    checks: tuple = ()
    error: Optional[str] = None
    check_error: Optional[str] = None
    values: dict = field(default_factory=dict)
    parameter_set: str = ""
    force_table: Optional["ForceTableUpload"] = None    # the uploaded fork-force table the shift was solved with


def run_shift(params: ParameterSet, values: dict, n_points: int = 400,
              force_table: Optional["ForceTableUpload"] = None) -> ShiftOutcome:
    """Simulate the page's shift and run its design checks (all through the library).

    ``force_table`` (an uploaded table, :func:`load_uploaded_force_table`)
    replaces the page's fork force and rise time: the shift is solved with
    ``fork_force_n=force_table.mapping()``, and the design checks run at the
    force the table ends on and holds (the one that engages the sleeve), as
    ``synchrosim shift --force-table`` does.

    ``values["friction_law"]`` and the ``law_*`` coefficients (display units, :data:`LAW_INPUTS`) choose
    the cone's friction law (:func:`friction_arguments`); without them the parameter set's applies.

    ``values["assist"]`` "motor" or "engine" (:func:`assist_arguments`) adds the speed control before the
    synchronizer: ``delta_rpm`` is then the shift's whole engine speed change (the page's deficit does not
    apply), and the design checks run at the residual the synchronizer takes over at the handover.
    """
    from ..api import simulate_shift

    name = params.name
    if force_table is not None:
        force = {"fork_force_n": force_table.mapping()}
        checked = {**values, "fork_force_n": force_table.held_n}
    else:
        force = {"fork_force_n": values["fork_force_n"], "force_rise_ms": values.get("force_rise_ms", 0.0)}
        checked = values
    try:
        assist = {"delta_rpm": values["delta_rpm"], **assist_arguments(values)}
        p = params_for(params, values)
        result = simulate_shift(int(values["shift_from"]), int(values["shift_to"]), engine_rpm=values["engine_rpm"],
                                **force, horizon_s=values.get("horizon_s", 10.0), params=p, n_points=n_points,
                                **friction_arguments(p, values), **assist)
    except SynchrosimError as e:
        return ShiftOutcome(error=str(e), values=dict(values), parameter_set=name, force_table=force_table)
    if result.assist:           # the synchronizer closes the residual at the handover
        a = result.assist
        residual = a.get("residual_rpm_at_handover")
        checked = {**checked, "delta_rpm": residual if residual is not None else a["handover_rpm"]}
    try:
        checks = tuple(shift_checks(p, checked))
        check_error = None
    except SynchrosimError as e:
        checks, check_error = (), str(e)
    return ShiftOutcome(result=result, checks=checks, check_error=check_error, values=dict(values),
                        parameter_set=name, force_table=force_table)


#: Largest fork-force table accepted by upload. [bytes]
MAX_FORCE_TABLE_UPLOAD_BYTES = 1024 * 1024
_TABLE_COLUMNS = ("time_s", "force_n")


@dataclass(frozen=True)
class ForceTableUpload:
    """An uploaded fork-force table, checked by the library: file name, times [s] and forces [N]."""

    name: str
    time_s: tuple
    force_n: tuple

    def mapping(self) -> dict:
        """The table as ``simulate_shift(fork_force_n=...)`` takes it."""
        return {"time_s": list(self.time_s), "force_n": list(self.force_n)}

    @property
    def held_n(self) -> float:
        """The force the table ends on, held after its last time [N]."""
        return float(self.force_n[-1])

    def text(self) -> str:
        """One line: points, time span [ms], force range [N] and the held force.

        >>> ForceTableUpload("f.csv", (0.0, 0.02), (0.0, 1500.0)).text()
        '2 points over 0–20 ms, 0–1500 N, held at 1500 N after 20 ms'
        """
        n = len(self.time_s)
        t0, t1 = self.time_s[0] * 1e3, self.time_s[-1] * 1e3
        return (f"{n} point{'s' if n != 1 else ''} over {t0:g}–{t1:g} ms, {min(self.force_n):g}–"
                f"{max(self.force_n):g} N, held at {self.held_n:g} N after {t1:g} ms")


def _table_message(filename: str, e: Exception) -> str:
    """The library's message about a table, naming the uploaded file once."""
    text = str(e)
    for head in ("fork force table: ", "fork force table "):
        if text.startswith(head):
            return f"force table '{filename}'" + (": " if head.endswith(": ") else " ") + text[len(head):]
    return text if f"'{filename}'" in text else f"force table '{filename}': {text}"


def force_table_from_columns(filename: str, time_s, force_n) -> ForceTableUpload:
    """Check (times [s], forces [N]) with :func:`synchrosim.api.force_table_from` (strictly increasing times,
    finite values, forces in [0, 100000] N). Raises InputError naming ``filename``."""
    from ..api import force_table_from

    try:
        table = force_table_from({"time_s": time_s, "force_n": force_n})
    except InputError as e:
        raise InputError(_table_message(filename, e)) from None
    return ForceTableUpload(str(filename), tuple(float(t) for t in table.time_s),
                            tuple(float(f) for f in table.force))


def load_uploaded_force_table(filename: str, data: bytes) -> ForceTableUpload:
    """Read an uploaded fork-force CSV (columns ``time_s`` [s], ``force_n`` [N]) as ``synchrosim shift
    --force-table`` does: strictly (:func:`synchrosim.tables.read_csv_strict`: UTF-8, comma-separated,
    every row with the header's field count), then checked by the library.

    Raises InputError naming the file, the line or the value and the allowed range.
    """
    from ..tables import number_columns, read_csv_strict

    if Path(filename).suffix.lower() != ".csv":
        suffix = Path(filename).suffix.lower()
        raise InputError(f"'{filename}' is not a force table: the explorer takes CSV files (.csv) with the columns "
                         f"time_s [s] and force_n [N], this one is "
                         + (f"a {suffix} file" if suffix else "a file without extension"))
    if len(data) > MAX_FORCE_TABLE_UPLOAD_BYTES:
        raise InputError(f"force table '{filename}' is {len(data):,} bytes; the explorer accepts at most "
                         f"{MAX_FORCE_TABLE_UPLOAD_BYTES // 1024 ** 2} MB")
    buf = io.BytesIO(bytes(data))
    buf.name = filename
    df = read_csv_strict(buf, what="force table", dtype=str, keep_default_na=False, expected=_TABLE_COLUMNS)
    columns = list(map(str, df.columns))
    if "force_fraction" in columns and "force_n" not in columns:
        raise InputError(f"force table '{filename}' has the column force_fraction: the Shift page takes forces in "
                         f"N, in a column force_n")
    missing = [c for c in _TABLE_COLUMNS if c not in columns]
    if missing:
        raise InputError(f"force table '{filename}' lacks column(s) {', '.join(missing)}; it has: "
                         f"{', '.join(columns)} (expected columns time_s [s], force_n [N])")
    extra = [c for c in columns if c not in _TABLE_COLUMNS]
    if extra:
        raise InputError(f"force table '{filename}' has column(s) {', '.join(extra)} besides time_s and force_n; "
                         f"a force table has exactly the columns time_s [s] and force_n [N]")
    if len(df) == 0:
        raise InputError(f"force table '{filename}' has a header but no rows: give at least one (time_s, force_n) "
                         f"row")
    cols = number_columns(df, _TABLE_COLUMNS, label=f"force table '{filename}'", units={"time_s": "s", "force_n": "N"},
                          finite=True)
    return force_table_from_columns(filename, cols["time_s"], cols["force_n"])


def shift_checks(params: ParameterSet, values: dict) -> list:
    """The design checks of this one shift, at its engine speed, deficit and force."""
    from ..analyses.design_checks import design_checks

    return design_checks(params, fork_force_n=values["fork_force_n"], delta_rpm=values["delta_rpm"],
                         shifts=[(int(values["shift_from"]), int(values["shift_to"]))])


def shift_figure_png(result, dpi: int = 110) -> bytes:
    """Both speed traces (as thesis Fig. 5-4), drawn by ``ShiftResult.plot``, and the fork force on a
    right-hand axis [N] (a step, or its rise to the held force), as PNG bytes."""
    from matplotlib.figure import Figure

    force = result.fork_force is not None and result.time is not None
    fig = Figure(figsize=(8.4, 3.9 if force else 3.5))
    # fixed: constrained layout costs ~40 %; with the force, the legend goes below the axes
    fig.subplots_adjust(left=0.075, right=0.925 if force else 0.985, top=0.92 if force else 0.91,
                        bottom=0.235 if force else 0.135)
    ax = fig.add_subplot()
    result.plot(ax=ax)
    if getattr(result, "assist", None):
        _assist_marks(ax, result)
    if force:
        _force_axis(ax, result)
    _pretty_figure(fig)
    return _png(fig, dpi)


def _assist_marks(ax, result) -> None:
    """An assisted shift's figure: ``ShiftResult.plot``'s marks of the handover and of sync give way to the
    page's, which say the residual and both times, and the title names the speed control."""
    a = result.assist
    t_h = a.get("t_speed_match_s")
    for line in list(ax.lines):               # the library's vertical marks (two equal x values)
        x = np.asarray(line.get_xdata(), dtype=float)
        if x.size == 2 and x[0] == x[1]:
            line.remove()
    for text in list(ax.texts):
        if text.get_text().startswith("t_sync =") or text.get_text() == "handover":
            text.remove()
    if t_h is not None:
        ax.axvline(t_h * 1e3, color="tab:purple", lw=0.8, ls=":")
        ax.annotate(f"handover, {a['residual_rpm_at_handover']:.1f} rpm left", (t_h * 1e3, ax.get_ylim()[1]),
                    textcoords="offset points", xytext=(-4, -14), ha="right", fontsize=9, color="tab:purple")
    if result.synced and t_h is not None:
        t_end = (t_h + result.t_sync) * 1e3
        ax.axvline(t_end, color="0.5", lw=0.8)
        ax.annotate(f"sync at {t_end:.1f} ms (synchronizer {result.t_sync * 1e3:.2f} ms)",
                    (t_end, result.omega_hub_end), textcoords="offset points", xytext=(-10, 22), ha="right",
                    fontsize=9)
    inp = result.inputs
    kind = "Upshift" if inp["shift_to"] > inp["shift_from"] else "Downshift"
    ax.set_title(f"{kind} {inp['shift_from']}\u2192{inp['shift_to']}: {inp['engine_rpm']:g} rpm, speed change "
                 f"{inp['delta_rpm']:.0f} rpm, {a['assist']} {a['assist_torque_nm']:g} N m, "
                 f"{inp['fork_force_n']:g} N  [{result.status}]", fontsize=10)


def shift_force_trace(result):
    """The fork force the figure draws: time [ms] and force [N], with the step at t = 0 drawn as a jump.

    >>> import numpy as np, types
    >>> r = types.SimpleNamespace(time=np.array([0.0, 0.01]), fork_force=np.array([1500.0, 1500.0]))
    >>> shift_force_trace(r)
    ([0.0, 0.0, 10.0], [0.0, 1500.0, 1500.0])
    """
    t_ms = [float(t) * 1e3 for t in result.time]
    f = [float(x) for x in result.fork_force]
    profile = getattr(result, "force_profile", None) or {}
    if profile.get("kind") == "table" and t_ms:    # a table: its own points (corners) between the samples
        pts = sorted({*zip(t_ms, f), *((float(t) * 1e3, float(x)) for t, x in zip(profile["time_s"],
                                                                               profile["force_n"])
                                       if t_ms[0] <= float(t) * 1e3 <= t_ms[-1])})
        t_ms, f = [p[0] for p in pts], [p[1] for p in pts]
    if f and f[0] != 0.0:          # a step: the force jumps from 0 at t = 0
        t_ms, f = [t_ms[0]] + t_ms, [0.0] + f
    a = getattr(result, "assist", None)
    if a and a.get("t_speed_match_s") is not None and t_ms:    # speed control: the step at the handover
        t_h, held = a["t_speed_match_s"] * 1e3, profile.get("fork_force_n", max(f))
        before = [(t, x) for t, x in zip(t_ms, f) if t < t_h]
        after = [(t, x) for t, x in zip(t_ms, f) if t > t_h]
        pts = before + [(t_h, 0.0), (t_h, held)] + after
        t_ms, f = [p[0] for p in pts], [p[1] for p in pts]
    return t_ms, f


def _force_axis(ax, result) -> None:
    """The fork force on a twin axis; one legend for the speeds and the force, below the axes (it covers
    no trace)."""
    t_ms, f = shift_force_trace(result)
    right = ax.twinx()
    line, = right.plot(t_ms, f, "-", color="tab:green", lw=1.4, alpha=0.85, label="Fork force (right axis)")
    top = max(f) if f and max(f) > 0 else 1.0
    right.set_ylim(0.0, 1.12 * top)
    right.set_ylabel("Fork force [N]", color="tab:green")
    right.tick_params(axis="y", colors="tab:green")
    handles, labels = ax.get_legend_handles_labels()
    if ax.get_legend() is not None:
        ax.get_legend().remove()
    ax.figure.legend(handles + [line], labels + [line.get_label()], loc="lower center", ncol=3, fontsize=9,
                     frameon=False, bbox_to_anchor=(0.5, 0.0))


def force_profile_text(result) -> str:
    """The fork force's profile in words (``ShiftResult.force_profile``), units the explorer's way.

    >>> import types
    >>> force_profile_text(types.SimpleNamespace(force_profile={"kind": "ramp", "description":
    ...     "ramp from 0 to 1500 N in 10 ms, then held"}))
    'Fork force: ramp from 0 to 1500 N in 10 ms, then held'
    """
    profile = getattr(result, "force_profile", None) or {}
    text = profile.get("description")
    return f"Fork force: {pretty_units(text)}" if text else ""


def _png(fig, dpi) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def scenario_json(outcome: ShiftOutcome, parameter_file: Optional[tuple] = None) -> str:
    """The scenario (every input, with units in the key names) and its result, as JSON.

    ``parameter_file`` is ``(file name, TOML text)`` of an uploaded parameter
    set: it goes into the file, so that :func:`scenario_from_json` restores
    the set too (a built-in set is restored by its name). The cone's friction law goes into ``friction``:
    ``{"law": "stribeck", "mu_static": 0.13, "stribeck_speed_m_s": 0.5}`` (``mu_static`` null: μ_cone). The
    speed control goes into ``assist``: ``{"source": "motor", "assist_torque_nm": 150.0, "handover_rpm": 100.0,
    "controller": "pi", "assist_in_sync": false}`` (``assist_torque_nm`` null: the source's limit), or
    ``{"source": "none"}``; with a source, the input ``delta_rpm`` does not apply (the whole speed change).
    """
    doc = {"synchrosim_scenario": 1, "parameter_set": outcome.parameter_set,
           "inputs": _inputs_with_units(outcome.values)}
    friction = _friction_with_units(outcome.values)
    if friction is not None:        # the law and its coefficients, in the units of the keys
        doc["friction"] = friction
    if parameter_file is not None:
        doc["parameter_file"] = {"name": str(parameter_file[0]), "toml": str(parameter_file[1])}
    if "assist" in outcome.values:        # the speed control before the synchronizer
        doc["assist"] = _assist_with_units(outcome.values)
    if outcome.force_table is not None:       # it replaces the inputs fork_force_n and force_rise_ms
        ft = outcome.force_table
        doc["force_table"] = {"name": ft.name, "time_s": list(ft.time_s), "force_n": list(ft.force_n)}
    if outcome.result is not None:
        doc["result"] = outcome.result.to_dict()
        doc["checks"] = [c.to_dict() for c in outcome.checks]
    else:
        doc["error"] = outcome.error
    return json.dumps(doc, indent=2)


def _inputs_with_units(values: dict) -> dict:
    out = {}
    for s in ALL_INPUTS:
        if s.name in values:
            unit = "" if s.unit == "-" else s.unit
            key = s.name if s.section == "scenario" else f"{s.name}{'_' + _slug(unit) if unit else ''}"
            out[key] = values[s.name]
    return out


def _slug(unit: str) -> str:
    return (unit.replace("^", "").replace("²", "2").replace("³", "3").replace("*", "_").replace("·", "_")
            .replace("/", "_per_").lower())


#: Largest scenario file accepted by upload. [bytes]
MAX_SCENARIO_UPLOAD_BYTES = 2 * 1024 * 1024


@dataclass(frozen=True)
class Scenario:
    """A scenario read back from its JSON: the page's inputs and where its parameter set comes from."""

    values: dict
    parameter_set: str
    parameter_file: Optional[tuple] = None      # (file name, TOML text) of an uploaded set
    missing: tuple = ()
    force_table: Optional[ForceTableUpload] = None     # the uploaded fork-force table, if the shift used one                         # inputs the file lacks (left at the set's values)


def scenario_from_json(filename: str, data: bytes) -> Scenario:
    """Read a file written by :func:`scenario_json` (the Shift page's "Scenario JSON").

    Raises InputError naming the file and the problem (not JSON, not a
    scenario, an input that is not a number, ...). The values are checked
    again by the library when the page runs them.
    """
    if Path(filename).suffix.lower() != ".json":
        raise InputError(f"'{filename}' is not a scenario file: the explorer takes the .json files of its "
                         f"\"Scenario JSON\" download")
    if len(data) > MAX_SCENARIO_UPLOAD_BYTES:
        raise InputError(f"scenario file '{filename}' is {len(data):,} bytes; the explorer accepts at most "
                         f"{MAX_SCENARIO_UPLOAD_BYTES // 1024 ** 2} MB")
    try:
        doc = json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"scenario file '{filename}' is not UTF-8 text") from None
    except json.JSONDecodeError as e:
        raise InputError(f"scenario file '{filename}' is not valid JSON (line {e.lineno}, column {e.colno}: "
                         f"{e.msg})") from None
    if not isinstance(doc, dict) or doc.get("synchrosim_scenario") != 1 or not isinstance(doc.get("inputs"), dict):
        raise InputError(f"'{filename}' is not a synchrosim scenario: it lacks \"synchrosim_scenario\": 1 and "
                         f"an \"inputs\" object (download one with \"Scenario JSON\" on the Shift page)")
    inputs = doc["inputs"]
    keys = {k: s for s, k in ((s, next(iter(_inputs_with_units({s.name: 0})))) for s in ALL_INPUTS)}
    unknown = sorted(set(inputs) - set(keys))
    if unknown:
        raise InputError(f"scenario file '{filename}': unknown input(s) {', '.join(unknown)}")
    values, missing = {}, []
    for key, spec in keys.items():
        if key not in inputs:
            missing.append(key)
            continue
        v = inputs[key]
        if v is None and spec.optional:
            values[spec.name] = None
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise InputError(f"scenario file '{filename}': {key} = {v!r} is not a number")
        if spec.integer:
            if float(v) != int(v):
                raise InputError(f"scenario file '{filename}': {key} = {v!r} must be a whole number")
            v = int(v)
        else:
            v = float(v)
        values[spec.name] = v
    name = doc.get("parameter_set")
    if not isinstance(name, str) or not name:
        raise InputError(f"scenario file '{filename}': \"parameter_set\" must name the parameter set")
    pf = doc.get("parameter_file")
    if pf is not None:
        if not (isinstance(pf, dict) and isinstance(pf.get("name"), str) and isinstance(pf.get("toml"), str)):
            raise InputError(f"scenario file '{filename}': \"parameter_file\" must hold a \"name\" and the "
                             f"\"toml\" text")
        pf = (pf["name"], pf["toml"])
    ft = doc.get("force_table")
    if ft is not None:
        if not (isinstance(ft, dict) and isinstance(ft.get("name"), str) and isinstance(ft.get("time_s"), list)
                and isinstance(ft.get("force_n"), list)):
            raise InputError(f"scenario file '{filename}': \"force_table\" must hold a \"name\" and the lists "
                             f"\"time_s\" [s] and \"force_n\" [N]")
        for key in ("time_s", "force_n"):
            bad = [v for v in ft[key] if isinstance(v, bool) or not isinstance(v, (int, float))]
            if bad:
                raise InputError(f"scenario file '{filename}': force_table {key} holds {bad[0]!r}, which is not a "
                                 f"number")
        try:
            ft = force_table_from_columns(ft["name"], ft["time_s"], ft["force_n"])
        except InputError as e:
            raise InputError(f"scenario file '{filename}': {e}") from None
    if doc.get("friction") is not None:
        values.update(_friction_from_json(filename, doc["friction"]))
    if doc.get("assist") is not None:
        values.update(_assist_from_json(filename, doc["assist"]))
    return Scenario(values=values, parameter_set=name, parameter_file=pf, missing=tuple(missing), force_table=ft)


def scenario_csv(outcome: ShiftOutcome) -> str:
    """The scenario as one row in the format of ``synchrosim batch`` (plus its result if solved)."""
    import pandas as pd

    v = outcome.values
    row = {n: v.get(_page_key(n)) for n in scenario.NAMES}       # the batch columns, in order
    if row["force_rise_ms"] is None:
        row["force_rise_ms"] = 0.0          # a page without the rise: a step
    if outcome.result is not None:
        d = outcome.result.to_dict()
        row.update({"status": d["status"], "t_sync_s": d["t_sync_s"],
                    "energy_dissipated_j": d["energy_dissipated_j"],
                    "cone_friction_energy_j": d["cone_friction_energy_j"],
                    "fork_loss_energy_j": d["fork_loss_energy_j"],
                    "specific_power_w_mm2": d["specific_power_w_mm2"]})
    return pd.DataFrame([row]).to_csv(index=False)


def traces_csv(result) -> str:
    """The traces (``ShiftResult.to_pandas``: with ``mu_cone`` [-] under a friction law that varies, and
    ``assist_torque_nm`` [N·m, engine shaft] and ``engine_rpm`` [rpm] with speed control) as CSV."""
    return result.to_pandas().to_csv(index=False)


def temperature_frame(result):
    """The ring's bulk and surface temperatures against time [ms] for the Shift page's chart (a DataFrame),
    or None without traces or a friction area."""
    import pandas as pd

    from ..cone_loads import shift_load_traces

    if result.time is None:
        return None
    tr = shift_load_traces(result, None if result.material is None else _thermal_of(result))
    if tr["ring_surface_temperature_c"] is None:
        return None
    return pd.DataFrame({"time [ms]": tr["time_s"] * 1e3, "ring bulk [°C]": tr["ring_bulk_temperature_c"],
                         "ring surface [°C]": tr["ring_surface_temperature_c"]})


def mu_frame(result):
    """The cone's friction coefficient against time [ms] for the Shift page's chart (a DataFrame), or None
    without a friction law that varies (``ShiftResult.mu_trace``) or without traces."""
    import pandas as pd

    if result.time is None or getattr(result, "mu_trace", None) is None:
        return None
    return pd.DataFrame({"time [ms]": np.asarray(result.time, dtype=float) * 1e3,
                         "μ [-]": np.asarray(result.mu_trace, dtype=float)})


def friction_text(friction) -> str:
    """The law a shift was solved with (``ShiftResult.friction``) in words, coefficients with their units.

    >>> friction_text({"law": "stribeck", "mu_static": 0.13, "stribeck_speed_m_s": 0.5})
    'Friction law stribeck: static friction coefficient 0.13, Stribeck speed 0.5 m/s'
    """
    friction = dict(friction or {"law": "constant"})
    law = friction.pop("law")
    names = {_law_key(k): k for k in _LAW_FIELDS}
    parts = []
    for key, v in friction.items():
        spec = LAW_INPUTS.get(names[key]) if key in names else None
        if spec is None:
            parts.append(f"{key} {v:g}" if isinstance(v, (int, float)) else f"{key} {v}")
            continue
        label = spec.label if spec.label.startswith("Stribeck") else spec.label.lower()
        parts.append(f"{label} {v:g}" + ("" if spec.unit == "-" else f" {spec.unit}"))
    return f"Friction law {law}" + (": " + ", ".join(parts) if parts else "")


def stick_text(stick) -> str:
    """The stick check at sync in words (``ShiftResult.stick``).

    >>> stick_text({"hold_torque_nm": 164.9, "static_torque_nm": 215.7, "holds": True})
    'holds: 164.9 N·m needed to hold the speeds together, 215.7 N·m at rest'
    """
    if not stick:
        return ""
    word = "holds" if stick["holds"] else "slips"
    return (f"{word}: {stick['hold_torque_nm']:.4g} N·m needed to hold the speeds together, "
            f"{stick['static_torque_nm']:.4g} N·m at rest")


def _thermal_of(result):
    from ..cone_loads import thermal_for

    return thermal_for(result.material)


def fmt(x, spec: str = "{:.4g}", none: str = "—") -> str:
    """Format a number for display; None and NaN show as a dash."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return none
    return spec.format(x)


# --------------------------------------------------------------------------- design checks

#: Readable names of the checks.
CHECK_SHORT = {"self_locking": "Self-locking", "blocking_safety": "Blocking", "full_engagement": "Engagement",
               "engine_idle": "Above idle", "tire_slip": "Tire slip", "ring_yield": "Ring yield",
               "specific_power": "Spec. power"}
CHECK_LABELS = {
    "self_locking": "Self-locking (Eq. 5)", "blocking_safety": "Blocking safety", "full_engagement":
        "Full engagement (Eq. 7)", "engine_idle": "Engine above idle", "tire_slip": "Tire slip",
    "ring_yield": "Ring yield", "specific_power": "Specific power",
}


def run_checks(params: ParameterSet, fork_force_n=None, mu_cone=None, delta_rpm=None) -> list:
    """All shifts of ``synchrosim check`` for the parameter set."""
    from ..analyses.design_checks import design_checks

    return design_checks(params, fork_force_n=fork_force_n, mu_cone=mu_cone, delta_rpm=delta_rpm)


def checks_frame(checks):
    """One row per check: shift, check, status, value, limit, margin, unit, detail."""
    import pandas as pd

    return pd.DataFrame([{"shift": c.shift, "check": CHECK_LABELS.get(c.name, c.name), "status": c.status,
                          "value": c.value, "limit": c.limit, "margin": c.margin, "unit": pretty_units(c.unit),
                          "detail": pretty_units(c.detail)} for c in checks])


def checks_matrix(checks):
    """Status of every check (columns) for every shift (rows), in the order the checks ran."""
    import pandas as pd

    shifts, names = [], []
    for c in checks:
        if c.shift not in shifts:
            shifts.append(c.shift)
        if c.name not in names:
            names.append(c.name)
    table = pd.DataFrame("—", index=shifts, columns=[CHECK_LABELS.get(n, n) for n in names])  # — : not checked
    for c in checks:
        table.loc[c.shift, CHECK_LABELS.get(c.name, c.name)] = c.status
    table.index.name = "shift"
    return table


# --------------------------------------------------------------------------- sweep page

#: Most grid points the explorer solves in one request (``synchrosim sweep`` has no such bound).
MAX_SWEEP_POINTS = 20_000
#: Most values along one swept input.
MAX_SWEEP_COUNT = 2_000

#: Sweep outputs and their units (t_sync and t_end are plotted in ms by the library).
SWEEP_OUTPUTS = ("t_sync_s", "energy_dissipated_j", "cone_friction_energy_j", "fork_loss_energy_j",
                 "specific_power_w_mm2", "cone_specific_power_w_mm2", "engine_rpm_end", "t_end_s",
                 "omega_gear_end_rad_s", "omega_hub_end_rad_s", "engine_drag_energy_j", "car_drag_energy_j")


@dataclass(frozen=True)
class SweepDim:
    """A swept input: name (as ``sweep`` takes it), label, unit and a default range."""

    name: str
    label: str
    unit: str
    start: float
    stop: float
    count: int
    integer: bool = False


def sweepable(params: ParameterSet) -> dict:
    """Inputs the Sweep page can vary: the scenario, the synchronizer and the vehicle's numbers."""
    d = scenario.defaults(params)
    out = {}

    def label(name):        # a scenario input's label and unit, as the schema declares them
        i = scenario.get(name)
        return i.label, i.unit_text

    def add(name, label, unit, value, integer=False, lo=None, hi=None):
        if integer:
            a, b = lo, hi
            n = int(b - a + 1)
        else:
            v = float(value)
            a, b = (0.5 * v, 1.5 * v) if v > 0 else (0.0, 1.0)
            a, b, n = float(f"{a:.3g}"), float(f"{b:.3g}"), 21
        out[name] = SweepDim(name, label, unit, a, b, n, integer)

    out["fork_force_n"] = SweepDim("fork_force_n", *label("fork_force_n"), 250.0, 4000.0, 16)
    out["delta_rpm"] = SweepDim("delta_rpm", *label("delta_rpm"), 0.0, 1000.0, 21)
    add("engine_rpm", *label("engine_rpm"), d["engine_rpm"])
    add("mu_cone", *label("mu_cone"), d["mu_cone"])
    add("cone_diameter_mm", *label("cone_diameter_mm"), d["cone_diameter_mm"])
    add("n_cones", *label("n_cones"), d["n_cones"], integer=True, lo=1, hi=4)
    n = params.gearbox.n_gears
    out["shift_to"] = SweepDim("shift_to", *label("shift_to"), 1, n, n, True)
    out["force_rise_ms"] = SweepDim("force_rise_ms", *label("force_rise_ms"), 0.0, 40.0, 21)
    for section in ("synchronizer", "vehicle"):
        obj = getattr(params, section)
        for key, f in schema.SECTIONS[section].items():
            if f.kind not in ("float", "int") or key in ("mu_cone", "cone_diameter", "n_cones"):
                continue
            if key in ("ring_stress_per_force", "ring_yield_strength", "tire_slip_wheel_torque"):
                continue  # no sweep output depends on them
            v = getattr(obj, key)
            if v is None:
                continue
            shown = from_si(float(v), f.si_unit, f.display_unit) if f.display_unit else float(v)
            unit = pretty_units(f.display_unit) or "-"
            if section == "synchronizer":
                add(key, _SPEC[key].label if key in _SPEC else f.doc, unit, _round(shown))
            else:
                add(f"vehicle.{key}", "Vehicle " + key.replace("_", " "), unit, _round(shown))
    return out


def sweep_label(dim: SweepDim) -> str:
    return f"{dim.label} [{dim.unit}]"


def output_label(name: str) -> str:
    """The library's axis label of a sweep output, with its unit."""
    from ..analyses.plots import LABELS
    from ..analyses.sweep import RESULT_VARIABLES

    if name in LABELS:
        return pretty_units(LABELS[name])
    extra = {"omega_gear_end_rad_s": "Gear speed at end", "omega_hub_end_rad_s": "Hub speed at end",
             "engine_drag_energy_j": "Engine drag energy", "car_drag_energy_j": "Car drag energy"}
    return pretty_units(f"{extra.get(name, name)} [{RESULT_VARIABLES[name]}]")


def sweep_points(dims) -> int:
    """Number of grid points of ``[(name, start, stop, count), ...]``."""
    n = 1
    for _, _, _, count in dims:
        n *= int(count)
    return n


def _grid(dim_name, start, stop, count, integer):
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError(f"{dim_name}: start and stop must be finite numbers")
    count = int(count)
    if count < 1:
        raise InputError(f"{dim_name}: the number of points must be at least 1")
    if count > MAX_SWEEP_COUNT:
        raise InputError(f"{dim_name}: {count} points; the explorer takes at most {MAX_SWEEP_COUNT} "
                         f"values per input")
    values = np.linspace(float(start), float(stop), count)
    if integer:
        values = np.unique(np.round(values))
    return values


def sweep_problems(dims, specs: Optional[dict] = None) -> list:
    """Why a requested grid has nothing to draw, in the user's terms ([] when it is fine).

    ``dims`` is ``[(name, start, stop, count), ...]`` as on the page; ``specs``
    (from :func:`sweepable`) gives the labels and units.
    """
    specs = specs or {}
    out = []
    for i, (name, start, stop, count) in enumerate(dims):
        dim = specs.get(name)
        label = dim.label if dim else name
        unit = "" if dim is None or dim.unit in ("", "-") else f" {dim.unit}"
        if not (math.isfinite(float(start)) and math.isfinite(float(stop))):
            out.append(f"{label}: start and stop must be finite numbers")
            continue
        if int(count) > 1 and float(start) == float(stop):
            out.append(f"{label}: start = stop = {float(start):g}{unit}, so its {int(count)} points are one value. "
                       f"Set a stop different from the start, or 1 point.")
        elif i == 0 and (int(count) < 2 or float(start) == float(stop)):
            out.append(f"{label} is the x axis but has a single value ({float(start):g}{unit}): there is no curve "
                       f"to draw. Give it at least 2 points and a stop different from the start.")
        elif dim is not None and dim.integer and int(count) > 1:
            values = np.unique(np.round(np.linspace(float(start), float(stop), int(count))))
            if len(values) < 2 and i == 0:
                out.append(f"{label} takes whole values only: {float(start):g} to {float(stop):g} holds one, "
                           f"nothing to draw along the x axis.")
    return out


def drawable_points(ds, variable: str) -> int:
    """Grid points at which ``variable`` has a finite value (the rest are left out of the plot)."""
    return int(np.isfinite(np.asarray(ds[variable].values, dtype=float)).sum())


def run_sweep(params: ParameterSet, base: dict, dims, horizon_s: float = 10.0):
    """Solve the grid with :func:`synchrosim.sweep`; ``dims`` is ``[(name, start, stop, count), ...]``.

    Raises InputError with a clear message past :data:`MAX_SWEEP_POINTS`.
    """
    from ..analyses.sweep import sweep

    if not 1 <= len(dims) <= 2:
        raise InputError("choose one or two inputs to sweep")
    names = [d[0] for d in dims]
    if len(set(names)) != len(names):
        raise InputError(f"'{names[0]}' is chosen twice: choose two different inputs")
    n = sweep_points(dims)
    if n > MAX_SWEEP_POINTS:
        raise InputError(f"{n:,} points requested: the explorer solves at most {MAX_SWEEP_POINTS:,} points per "
                         f"request. Use fewer points, or `synchrosim sweep` on the command line for larger grids.")
    specs = sweepable(params)
    vary = {}
    for name, start, stop, count in dims:
        integer = specs[name].integer if name in specs else False
        vary[name] = _grid(name, start, stop, count, integer)
    columns = set(scenario.NAMES)
    fixed = {k: v for k, v in base.items() if k in columns and k not in vary}
    return sweep(fixed, vary, params=params, horizon_s=horizon_s, progress=False)


def sweep_base(values: dict) -> dict:
    """The fixed scenario of a sweep: the Shift page's inputs as batch columns."""
    out = {}
    for n in scenario.NAMES:
        v = values.get(_page_key(n))
        if v is None and n == "force_rise_ms":
            v = 0.0                           # a page without the rise: a step
        out[n] = int(v) if scenario.get(n).integer else float(v)
    return out


def sweep_figure_png(ds, variable: str, x: Optional[str] = None, title: Optional[str] = None,
                     dpi: int = 110) -> bytes:
    """The sweep drawn by the library's ``plot_sweep`` (curves, or a heatmap past 12 curves), as PNG."""
    from matplotlib.figure import Figure

    from ..analyses.plots import plot_sweep

    fig = Figure(figsize=(8.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    plot_sweep(ds, variable, x=x, ax=ax, title=title)
    _pretty_figure(fig)
    return _png(fig, dpi)


def _pretty_figure(fig) -> None:
    """Axis labels, titles and legends of a library figure in the explorer's unit spelling."""
    for ax in fig.axes:
        ax.set_xlabel(pretty_units(ax.get_xlabel()))
        ax.set_ylabel(pretty_units(ax.get_ylabel()))
        ax.set_title(pretty_units(ax.get_title()), fontsize=10)
        legend = ax.get_legend()
        texts = list(ax.texts) + (list(legend.get_texts()) if legend is not None else [])
        for t in texts:
            t.set_text(pretty_units(t.get_text()))


def sweep_csv(ds) -> str:
    """The sweep as a tidy CSV (``sweep_to_frame``), one row per grid point."""
    from ..analyses.sweep import sweep_to_frame

    return sweep_to_frame(ds).to_csv(index=False)


def sweep_summary(ds) -> dict:
    """Counts of each status over the grid, and the library's invalid-point examples."""
    from ..status import CONE_STATUS_NAMES as STATUS_NAMES

    counts = np.bincount(ds["status"].values.ravel().astype(np.int64), minlength=len(STATUS_NAMES))
    return {"points": int(ds["status"].size), **{n: int(c) for n, c in zip(STATUS_NAMES, counts)},
            "invalid_examples": ds.attrs.get("invalid_examples", "")}


# --------------------------------------------------------------------------- parameter files

#: Largest parameter file accepted by upload. [bytes]
MAX_PARAM_UPLOAD_BYTES = 1024 * 1024


def shift_param_sets() -> list:
    """Built-in sets that are shift parameter sets (the lathe rig set is not)."""
    out = []
    for name in builtin_sets():
        try:
            load_params(name)
        except SynchrosimError:
            continue
        out.append(name)
    return out


PARAM_TYPES = ("toml",)


def load_uploaded_params(filename: str, data: bytes) -> ParameterSet:
    """Validate an uploaded TOML parameter file and load it with :func:`load_params`.

    The file may start from a built-in set (``base = "antonini2016"``) but not
    from another file on the server. A number without a unit for a quantity
    that has one (``cone_diameter = 95``) is refused by the loader: the file
    must say ``"95 mm"``. Raises ParameterError with a message that names the
    problem.
    """
    suffix = Path(filename).suffix.lower().lstrip(".")
    if suffix not in PARAM_TYPES:
        raise ParameterError(f"'{filename}' is not a parameter file: the explorer takes TOML files (.toml), "
                             f"this one is " + (f"a .{suffix} file" if suffix else "a file without extension"))
    if len(data) > MAX_PARAM_UPLOAD_BYTES:
        raise ParameterError(f"parameter file '{filename}' is {len(data):,} bytes; the explorer accepts at most "
                             f"{MAX_PARAM_UPLOAD_BYTES // 1024 ** 2} MB")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ParameterError(f"parameter file '{filename}' is not UTF-8 text") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"parameter file '{filename}' is not valid TOML: {e}") from None
    base = raw.get("base")
    if base is not None and (not isinstance(base, str) or base not in builtin_sets()):
        raise ParameterError(f"parameter file '{filename}': base = {base!r}; an uploaded file may only start from "
                             f"a built-in set ({', '.join(shift_param_sets())})")
    stem = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in Path(filename).stem)[:64] or "uploaded"
    return load_params_text(text, name=stem)


def upload_warnings(params: ParameterSet) -> list:
    """Values far outside what synchronizers and cars have (a cone diameter of metres), as sentences
    (:func:`synchrosim.params.plausibility_warnings`, units written the explorer's way)."""
    from ..params import plausibility_warnings

    return [pretty_units(w) for w in plausibility_warnings(params)]


# --------------------------------------------------------------------------- rig page

#: Largest rig record accepted by upload. [bytes] (a 50 Hz run of a minute is ~150 kB)
MAX_RECORD_UPLOAD_BYTES = 8 * 1024 * 1024
RECORD_TYPES = ("mat", "csv")


def rig_geometry_defaults() -> tuple:
    """(sensor ratio [-], spindle diameter [mm]) of the thesis's lathe (Appendix A)."""
    from ..rig.records import default_rig_geometry

    ratio, dia = default_rig_geometry()
    return float(ratio), _round(float(dia) * 1e3)


def load_uploaded_record(filename: str, data: bytes, sensor_ratio=None, spindle_diameter_mm=None):
    """Validate an uploaded MAT or CSV rig record and load it with :func:`synchrosim.rig.load_record`.

    ``sensor_ratio`` [-] applies to the sensor's readings (MAT files, CSV
    columns ``sensor_*``); ``spindle_diameter_mm`` [mm] to the string torque.
    Raises InputError with the library's message, naming the uploaded file.
    """
    import dataclasses

    from ..rig.records import load_record

    suffix = Path(filename).suffix.lower().lstrip(".")
    if suffix not in RECORD_TYPES:
        raise InputError(f"record '{filename}': unknown file type '.{suffix}'; use .mat (thesis layout "
                         f"[time force angle omega]) or .csv (columns time_s, force_n, omega_rad_s)")
    if len(data) > MAX_RECORD_UPLOAD_BYTES:
        raise InputError(f"record '{filename}' is {len(data):,} bytes; the explorer accepts at most "
                         f"{MAX_RECORD_UPLOAD_BYTES // 1024 ** 2} MB")
    if not data:
        raise InputError(f"record '{filename}' is empty")
    dia = None if spindle_diameter_mm is None else float(spindle_diameter_mm) * 1e-3
    stem = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in Path(filename).stem)[:64] or "record"
    with tempfile.TemporaryDirectory(prefix="synchrosim-upload-") as tmp:
        path = Path(tmp) / f"{stem}.{suffix}"
        path.write_bytes(data)
        try:
            if suffix == "mat":
                record = load_record(path, sensor_ratio=sensor_ratio, spindle_diameter=dia)
            else:  # a CSV of the spindle's speed takes no sensor ratio; one of the sensor's does
                record = load_record(path, spindle_diameter=dia)
                if sensor_ratio is not None and record.sensor_ratio != 1.0:
                    record = record.with_geometry(sensor_ratio=sensor_ratio)
        except SynchrosimError as e:
            raise type(e)(str(e).replace(str(path), filename)) from None
    return dataclasses.replace(record, source=filename)


def synthetic_record(config: str = "low", seed: int = 0):
    """A SYNTHETIC string-pull record of the lathe (:func:`synchrosim.rig.synth_pull`), known truth."""
    from ..rig.synthetic import synth_pull
    from ..rig.synthetic import synthetic_file_name

    import dataclasses

    rec = synth_pull(config, seed=int(seed))
    return dataclasses.replace(rec, source=synthetic_file_name("pull", config, 1, int(seed), "csv"))


def record_file(record, fmt: str = "csv") -> bytes:
    """The record as a file (:func:`synchrosim.rig.write_record`), e.g. to download and upload again."""
    from ..rig.records import write_record

    with tempfile.TemporaryDirectory(prefix="synchrosim-record-") as tmp:
        path = Path(tmp) / f"record.{fmt}"
        write_record(record, path)
        return path.read_bytes()


def identify_record(record):
    """Identify J, D and tau_C (Eq. 9) with :func:`synchrosim.rig.identify`."""
    from ..rig.identification import identify

    return identify(record)


#: (attribute, label, symbol, unit) of the identified parameters, in the units of Table 1.
RIG_PARAMETERS = (("inertia", "Spindle inertia", "J_spdl", "kg·m²"),
                  ("viscous_drag", "Viscous drag coefficient", "D_spdl", "kg·m²/s"),
                  ("coulomb_torque", "Coulomb torque", "τ_C,spdl", "N·m"))


def identification_frame(ident):
    """Estimates with standard errors and 95 % intervals (and the truth of a synthetic record)."""
    import pandas as pd

    rec = ident.record
    truth = rec.metadata.get("truth", {}) if rec is not None and rec.synthetic else {}
    keys = {"inertia": "inertia_kg_m2", "viscous_drag": "viscous_drag_n_m_s", "coulomb_torque": "coulomb_torque_n_m"}
    rows = []
    for name, label, sym, unit in RIG_PARAMETERS:
        est, hw, se = getattr(ident, name), getattr(ident, name + "_ci95"), getattr(ident, name + "_se")
        lo, hi = ident.interval(name)
        row = {"parameter": f"{label} {sym}", "estimate": est, "± 95 %": hw, "95 % low": lo, "95 % high": hi,
               "std. error": se, "unit": unit}
        if truth:
            t = truth.get(keys[name])
            row["true (synthetic)"] = t
            row["inside 95 %"] = None if t is None else bool(lo <= t <= hi)
        rows.append(row)
    return pd.DataFrame(rows)


def identification_png(ident, dpi: int = 100) -> bytes:
    """The library's fit plot (``Identification.plot``, as thesis Fig. 3-2) as PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = ident.plot()
    try:
        _pretty_figure(fig)
        return _png(fig, dpi)
    finally:
        plt.close(fig)


def record_summary(record) -> dict:
    return {"name": record.label, "samples": record.n_samples, "duration_s": record.duration_s,
            "sample_rate_hz": record.sample_rate_hz, "kind": record.kind, "synthetic": bool(record.synthetic),
            "sensor_ratio": record.sensor_ratio, "spindle_diameter_mm": record.spindle_diameter * 1e3,
            "peak_force_n": float(np.max(np.abs(record.force_n))),
            "peak_speed_rad_s": float(np.max(np.abs(record.omega_rad_s)))}


# --------------------------------------------------------------------------- engagement page

#: Allowed dog angle at the start [deg], as :func:`synchrosim.simulate_engagement` checks it.
DOG_ANGLE_RANGE_DEG = (-360.0, 360.0)
#: Most engagements of one Monte Carlo request of the explorer (`synchrosim engage --samples N` takes more).
MAX_ENGAGEMENT_SAMPLES = 2000

#: (status, colour, text) of a whole engagement's status.
ENGAGEMENT_STATUS = {"engaged": ("green", "Engaged"), "clash": ("red", "Clash"), "hang_up": ("red", "Hang-up"),
                     "not_engaged_within_horizon": ("orange", "Not engaged within the horizon"),
                     "never_synchronizes": ("red", "Never synchronizes"), "invalid": ("red", "Invalid")}


def engagement_dog_angle_default() -> float:
    """The design's dog angle at the start [deg] (the built-in engagement set's ``dog_angle0``)."""
    from ..params.phase_sets import load_engagement_design

    return _round(math.degrees(float(load_engagement_design()["dog_angle0"])))


def _engagement_kwargs(params: ParameterSet, values: dict, force_table=None) -> dict:
    """The Shift page's inputs as :func:`synchrosim.simulate_engagement`'s keywords (display units), the
    friction law included (:func:`friction_arguments`)."""
    if force_table is not None:
        force = {"fork_force_n": force_table.mapping()}
    else:
        force = {"fork_force_n": values["fork_force_n"], "force_rise_ms": values.get("force_rise_ms") or 0.0}
    p = params_for(params, values)
    return dict(engine_rpm=values["engine_rpm"], delta_rpm=values["delta_rpm"], **force,
                mu_cone=values["mu_cone"], cone_diameter_mm=values["cone_diameter"], n_cones=values["n_cones"],
                horizon_s=values.get("horizon_s", 10.0), params=p, **friction_arguments(p, values))


def engagement_summary(params: ParameterSet, values: dict, dog_angle_deg: float, force_table=None) -> dict:
    """One whole engagement (:func:`synchrosim.simulate_engagement`) of the page's scenario, as the page shows it.

    ``values`` are the Shift page's inputs (display units), ``dog_angle_deg`` the dog angle at the start
    [deg]; ``force_table`` an uploaded fork-force table that replaces the force and its rise. Returns
    ``{"error": message}`` when the library refuses the inputs, else ``result`` (the EngagementResult),
    ``status``, ``colour``, ``status_text``, ``reason``, ``metrics`` ((label with unit, text, help) tuples),
    ``phases`` (rows phase, start [ms], end [ms]) and ``json`` (``result.to_dict()`` with the parameter set).
    """
    from ..engagement import simulate_engagement

    try:
        r = simulate_engagement(int(values["shift_from"]), int(values["shift_to"]), dog_angle_deg=dog_angle_deg,
                                traces=True, **_engagement_kwargs(params, values, force_table))
    except SynchrosimError as e:
        return {"error": str(e)}
    colour, text = ENGAGEMENT_STATUS.get(r.status, ("gray", r.status))
    slip = r.residual_slip_rpm
    metrics = (
        ("Sync time t_sync [s]", fmt(r.t_sync_s, "{:.5f}"), "End of blocking: gear and hub speeds met."),
        ("Engaged at t_engaged [s]", fmt(r.t_engaged_s, "{:.5f}"), "The sleeve reached its end stop."),
        ("First bump [N]", fmt(r.first_bump_n, "{:.1f}"),
         "Peak axial contact force on the sleeve at the ring (blocking and unblocking)."),
        ("Second bump [N]", fmt(r.second_bump_n, "{:.1f}"),
         "Peak axial contact force at the dog teeth in sliding contact (none when the dog contact was impacts "
         "only)."),
        ("Dog impulse [N·s]", fmt(r.dog_impulse_n_s, "{:.3g}"),
         f"Normal impulse on the dog chamfers over {r.dog_impacts} impact(s)."),
        ("Residual slip [rpm]", fmt(slip, "{:.1f}"), "Speed difference of gear and hub when the dog teeth met."),
    )
    phases = [{"phase": p["name"].replace("_", " "), "start [ms]": p["t_start_s"] * 1e3,
               "end [ms]": p["t_end_s"] * 1e3} for p in r.phases]
    doc = {"parameter_set": params.name, **r.to_dict()}
    return {"error": None, "result": r, "status": r.status, "colour": colour, "status_text": text,
            "reason": pretty_units(r.reason), "metrics": metrics, "phases": phases,
            "json": json.dumps(doc, indent=2, default=_json_default)}


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"{type(x).__name__} is not JSON")


def _pngs_of(write) -> list:
    """PNG bytes of the files ``write(directory)`` returns (one path or a list)."""
    with tempfile.TemporaryDirectory(prefix="synchrosim-plot-") as tmp:
        paths = write(tmp)
        return [Path(p).read_bytes() for p in ([paths] if isinstance(paths, (str, Path)) else paths)]


def engagement_pngs(result) -> tuple:
    """(force-travel PNG, engagement PNG) drawn by :func:`synchrosim.analyses.engagement_plots.plot_engagement`."""
    from ..analyses.engagement_plots import plot_engagement

    return tuple(_pngs_of(lambda d: plot_engagement(result, d)))


def engagement_monte_carlo_summary(params: ParameterSet, values: dict, samples: int, seed: int = 0,
                                   force_table=None) -> dict:
    """Engagements over ``samples`` random dog angles (:func:`synchrosim.engagement_monte_carlo`).

    Returns ``{"error": message}`` when refused (more than :data:`MAX_ENGAGEMENT_SAMPLES`, or inputs the
    library refuses), else ``mc`` (the library's dict), ``statuses`` (text) and ``table`` (rows: percentile
    [%], t_engaged [ms], dog impulse [N·s]; None where no engagement reached the end stop).
    """
    from ..engagement import engagement_monte_carlo

    problem = number_problem(samples, lo=1, hi=MAX_ENGAGEMENT_SAMPLES, integer=True, unit="-")
    if problem:
        return {"error": f"samples = {_g(samples)}: {problem} (`synchrosim engage --samples N` takes more)"}
    try:
        mc = engagement_monte_carlo(int(values["shift_from"]), int(values["shift_to"]), samples=int(samples),
                                    seed=int(seed), **_engagement_kwargs(params, values, force_table))
    except SynchrosimError as e:
        return {"error": str(e)}
    t, imp = mc["t_engaged_s"] or {}, mc["dog_impulse_n_s"] or {}
    table = [{"percentile [%]": int(q), "t_engaged [ms]": None if q not in t else t[q] * 1e3,
              "dog impulse [N·s]": imp.get(q)} for q in ("0", "5", "50", "95", "100")]
    statuses = ", ".join(f"{n} {ENGAGEMENT_STATUS.get(k, (None, k))[1].lower()}" for k, n in mc["statuses"].items())
    return {"error": None, "mc": mc, "table": table, "statuses": statuses}


def _g(x) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) and not isinstance(x, bool) else str(x)


def monte_carlo_png(mc) -> bytes:
    """The Monte Carlo's histograms and scatter, drawn by
    :func:`synchrosim.analyses.engagement_plots.plot_monte_carlo`, as PNG bytes."""
    from ..analyses.engagement_plots import plot_monte_carlo

    return _pngs_of(lambda d: plot_monte_carlo(mc, d))[0]


# --------------------------------------------------------------------------- robust design page

#: Most samples of one Monte Carlo request of the explorer (`synchrosim montecarlo --n` takes more).
MAX_ROBUST_SAMPLES = 200_000
#: Sampling schemes of :func:`synchrosim.analyses.robust.sample_inputs`.
ROBUST_METHODS = ("random", "sobol", "lhs")
#: Distributions a tolerance row offers, and the names of their numbers.
ROBUST_KINDS = {"normal": ("Mean", "SD"), "truncnorm": ("Mean", "SD", "Low", "High"),
                "uniform": ("Low", "High"), "triangular": ("Low", "Mode", "High")}
#: (label, unit, factor from the library's unit) of each result of the quantile table.
ROBUST_RESULTS = {"t_sync_s": ("Sync time t_sync", "ms", 1e3),
                  "cone_friction_energy_j": ("Cone friction energy", "J", 1.0),
                  "energy_dissipated_j": ("Energy dissipated", "J", 1.0),
                  "specific_power_w_mm2": ("Specific power", "W/mm²", 1.0),
                  "cone_specific_power_w_mm2": ("Cone specific power", "W/mm²", 1.0),
                  "engine_rpm_min": ("Lowest engine speed", "rpm", 1.0)}
_ROBUST_CHECKS = {"synchronizes": "Synchronizes", **CHECK_LABELS}


def robust_variables() -> dict:
    """{input: (label, unit)} of the inputs that take a tolerance
    (:data:`synchrosim.analyses.robust.VARIABLE`)."""
    from ..analyses.robust import VARIABLE

    return {k: (scenario.get(k).label, pretty_units(u)) for k, u in VARIABLE.items()}


def robust_value(values: dict, name: str) -> float:
    """The page's current value of tolerance input ``name`` (display units)."""
    v = values.get(_page_key(name))
    return 0.0 if v is None else float(v)


def robust_defaults(kind: str, value: float) -> tuple:
    """A tolerance row's starting numbers around the input's value: a spread of 10 % (1 unit at 0)."""
    s = abs(value) * 0.1 or 1.0
    args = {"normal": (value, s), "truncnorm": (value, s, value - 2 * s, value + 2 * s),
            "uniform": (value - s, value + s), "triangular": (value - s, value, value + s)}[kind]
    return tuple(float(f"{x:.6g}") for x in args)


def tolerance_text(name: str, kind: str, args) -> str:
    """The tolerance as the library's ``NAME=KIND:ARGS`` (numbers written exactly)."""
    return f"{name}={kind}:" + ":".join(repr(float(x)) for x in args)


def robust_fixed(values: dict, varied=()) -> dict:
    """The shift's inputs that are not varied, as :func:`monte_carlo`'s keywords (display units)."""
    from ..analyses.robust import VARIABLE

    out = {}
    for name in VARIABLE:
        if name in varied:
            continue
        v = values.get(_page_key(name))
        out[name] = 0.0 if v is None and name == "force_rise_ms" else v
    return out


@dataclass(frozen=True)
class RobustOutcome:
    """The Monte Carlo of the Robust design page (a MonteCarloResult), or why it could not run."""

    result: object = None
    error: Optional[str] = None


def run_monte_carlo(params: ParameterSet, values: dict, tolerances, n: int, seed: int = 0,
                    method: str = "random") -> RobustOutcome:
    """The page's shift (``values``, the Shift page's inputs in display units) with ``tolerances``
    (``[(input, kind, (numbers...)), ...]`` in the inputs' units) drawn ``n`` times
    (:func:`synchrosim.analyses.robust.monte_carlo`). An error is the library's message (with at most
    :data:`MAX_ROBUST_SAMPLES` samples)."""
    from ..analyses.robust import monte_carlo

    problem = number_problem(n, lo=1, hi=MAX_ROBUST_SAMPLES, integer=True, unit="-")
    if problem:
        return RobustOutcome(error=f"samples n = {_g(n)}: {problem} (`synchrosim montecarlo --n` takes more)")
    problem = number_problem(seed, lo=0, hi=2 ** 31 - 1, integer=True, unit="-")
    if problem:
        return RobustOutcome(error=f"seed = {_g(seed)}: {problem}")
    try:
        vary = [tolerance_text(name, kind, args) for name, kind, args in tolerances]
        p = params_for(params, values)
        result = monte_carlo(int(values["shift_from"]), int(values["shift_to"]), vary=vary, n=int(n),
                             seed=int(seed), method=method, params=p,
                             **robust_fixed(values, {t[0] for t in tolerances}))
    except SynchrosimError as e:
        return RobustOutcome(error=str(e).replace("--vary ", "tolerance "))
    return RobustOutcome(result=result)


def quantiles_frame(result):
    """One row per result: result, unit, p05, p50, p95, mean, std (in the unit) and samples [-]."""
    import pandas as pd

    rows = []
    for key, q in result.quantiles().items():
        label, unit, k = ROBUST_RESULTS.get(key, (key, "", 1.0))
        rows.append({"result": f"{label} [{unit}]", "unit": unit,
                     **{c: (None if q[c] is None else q[c] * k) for c in ("p05", "p50", "p95", "mean", "std")},
                     "samples [-]": q["n"]})
    return pd.DataFrame(rows)


def failures_frame(result):
    """One row per check: check, probability [%], its 95 % Wilson interval [%], failures [-], samples [-]."""
    import pandas as pd

    return pd.DataFrame([{"check": _ROBUST_CHECKS.get(k, k), "probability [%]": f["probability"] * 100,
                          "95 % low [%]": f["ci95_low"] * 100, "95 % high [%]": f["ci95_high"] * 100,
                          "failures [-]": f["failures"], "samples [-]": f["n"]}
                         for k, f in result.failure_probability().items()])


def robust_png(result, dpi: int = 100) -> bytes:
    """The histograms and failure bars of :meth:`MonteCarloResult.plot`, as PNG bytes."""
    import matplotlib.pyplot as plt

    fig = result.plot()
    try:
        _pretty_figure(fig)
        fig.suptitle(pretty_units(fig.get_suptitle()), fontsize=9)
        return _png(fig, dpi)
    finally:
        plt.close(fig)


def robust_json(params: ParameterSet, result) -> str:
    """:meth:`MonteCarloResult.to_json` with the parameter set's name, as text."""
    return json.dumps({"parameter_set": params.name, **result.to_json()}, indent=2, default=_json_default)


# --------------------------------------------------------------------------- compare designs page

#: The synchronizer geometry a designer changes between two designs (the Compare designs page's overrides),
#: in the units of the parameter files (:data:`SYNCHRONIZER_INPUTS`).
COMPARE_OVERRIDES = tuple(_SPEC[k] for k in ("n_cones", "cone_diameter", "cone_width", "cone_angle", "flank_angle",
                                               "mu_cone"))
#: The shift conditions both designs are compared at (scenario inputs, display units).
COMPARE_CONDITIONS = ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n")
#: Trace points of each design's shift.
COMPARE_POINTS = 400


def override_help(spec: InputSpec, params: ParameterSet) -> str:
    """The help of an override field: what it is, its allowed range and the set's own value."""
    v = input_defaults(params).get(spec.name)
    own = "not set" if v is None else f"{v:g}" + ("" if spec.unit == "-" else f" {spec.unit}")
    return f"{spec.help} Empty: the set's value ({own})."


def design_overrides(overrides: Optional[dict]) -> dict:
    """The overrides that change something: ``{name: value}`` without the empty (None) fields, in the order
    of :data:`COMPARE_OVERRIDES`. Raises InputError for a name that is not an override."""
    overrides = dict(overrides or {})
    names = [s.name for s in COMPARE_OVERRIDES]
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        raise InputError(f"'{unknown[0]}' is not a synchronizer override: choose among {', '.join(names)}")
    return {n: overrides[n] for n in names if overrides.get(n) is not None}


def design_params(params: ParameterSet, overrides: Optional[dict] = None) -> ParameterSet:
    """The parameter set with the design's synchronizer overrides (display units: mm, deg; ``None`` keeps the
    set's value), through ``ParameterSet.replace(synchronizer={...})`` in SI.

    Raises ParameterError/InputError with the library's message, which names the parameter, the value and
    its allowed range:

    >>> from synchrosim import load_params
    >>> design_params(load_params(), {"cone_diameter": 90.0}).synchronizer.cone_diameter
    0.09
    >>> design_params(load_params(), {"cone_diameter": -5.0})
    Traceback (most recent call last):
    ...
    synchrosim.errors.ParameterError: synchronizer.cone_diameter = '-5 mm' is outside the allowed range > 0 mm
    """
    changes = design_overrides(overrides)
    if not changes:
        return params
    return params.replace(synchronizer={k: _to_si(_SPEC[k], v) for k, v in changes.items()})


def compare_condition_defaults(params: ParameterSet) -> dict:
    """The shift conditions of the Compare designs page at the set's scenario (display units: rpm, N)."""
    d = scenario.defaults(params)
    return {k: d[k] for k in COMPARE_CONDITIONS}


def overrides_text(overrides: Optional[dict]) -> str:
    """The overrides in a few words with their units, e.g. ``'D = 90 mm, 2 cones'`` ('' for none)."""
    short = {"n_cones": "cones", "cone_diameter": "D", "cone_width": "b_w", "cone_angle": "α",
             "flank_angle": "β", "mu_cone": "μ"}
    parts = []
    for k, v in design_overrides(overrides).items():
        spec = _SPEC[k]
        if k == "n_cones":
            parts.append(f"{_g(v)} cones")
        else:
            parts.append(f"{short[k]} = {_g(v)}" + ("" if spec.unit == "-" else f" {spec.unit}"))
    return ", ".join(parts)


@dataclass(frozen=True)
class DesignOutcome:
    """One design of a comparison: its parameter set with the overrides, the shift's result and the design
    checks (``synchrosim check``'s, at the comparison's force and deficit), or the message that stopped them."""

    label: str                                   # "A" or "B"
    parameter_set: str
    overrides: dict = field(default_factory=dict)   # display units (mm, deg), only the fields that were set
    params: Optional[ParameterSet] = field(default=None, repr=False)
    result: object = field(default=None, repr=False)    # ShiftResult with traces
    checks: tuple = ()
    error: Optional[str] = None                  # the parameters or the shift were refused
    check_error: Optional[str] = None

    @property
    def title(self) -> str:
        """``Design B: antonini2016, D = 90 mm``."""
        extra = overrides_text(self.overrides)
        return f"Design {self.label}: {self.parameter_set}" + (f", {extra}" if extra else "")

    @property
    def friction_area_mm2(self) -> Optional[float]:
        """The design's friction area [mm²] (the set's, or n_cones π D_m b_w of the geometry); None without."""
        if self.params is None:
            return None
        a = self.params.synchronizer.area()
        return None if a is None else float(a) * 1e6

    def counts(self) -> dict:
        """Number of checks with each status: ``{"PASS": n, "WARN": n, "FAIL": n}``."""
        return {s: sum(c.status == s for c in self.checks) for s in ("PASS", "WARN", "FAIL")}

    def to_dict(self) -> dict:
        """The design for the JSON download: set, overrides with units in the keys, result, checks."""
        doc = {"label": self.label, "parameter_set": self.parameter_set,
               "overrides": _inputs_with_units(self.overrides), "friction_area_mm2": self.friction_area_mm2}
        if self.params is not None:
            syn = self.params.synchronizer
            doc["synchronizer"] = _inputs_with_units({s.name: input_defaults(self.params)[s.name]
                                                      for s in COMPARE_OVERRIDES})
            doc["synchronizer"]["friction_area_source"] = syn.friction_area_source
        if self.error is not None:
            doc["error"] = self.error
            return doc
        doc["result"] = self.result.to_dict()
        if self.check_error is not None:
            doc["check_error"] = self.check_error
        doc["checks"] = [c.to_dict() for c in self.checks]
        doc["check_counts"] = self.counts()
        return doc


@dataclass(frozen=True)
class Comparison:
    """Two designs of the Compare designs page, solved at the same shift conditions (``conditions``: gears,
    engine speed [rpm], deficit [rpm], fork force [N])."""

    a: DesignOutcome
    b: DesignOutcome
    conditions: dict = field(default_factory=dict)
    error: Optional[str] = None                  # the conditions themselves were refused

    @property
    def designs(self) -> tuple:
        return (self.a, self.b)


def _solve_design(label: str, params: ParameterSet, overrides: Optional[dict], conditions: dict,
                  n_points: int) -> DesignOutcome:
    from ..analyses.design_checks import design_checks
    from ..api import simulate_shift

    name = params.name
    try:
        changes = design_overrides(overrides)
        p = design_params(params, changes)
    except SynchrosimError as e:
        return DesignOutcome(label, name, dict(overrides or {}), error=f"design {label}: {e}")
    c = conditions
    try:
        result = simulate_shift(int(c["shift_from"]), int(c["shift_to"]), engine_rpm=c["engine_rpm"],
                                delta_rpm=c["delta_rpm"], fork_force_n=c["fork_force_n"], params=p,
                                n_points=n_points)
    except SynchrosimError as e:
        return DesignOutcome(label, name, changes, params=p, error=f"design {label}: {e}")
    except (TypeError, ValueError):
        return DesignOutcome(label, name, changes, params=p,
                             error=f"design {label}: the gears must be whole numbers (shift_from = "
                                   f"{_g(c['shift_from'])}, shift_to = {_g(c['shift_to'])})")
    try:
        checks = tuple(design_checks(p, fork_force_n=c["fork_force_n"], delta_rpm=c["delta_rpm"]))
        check_error = None
    except SynchrosimError as e:
        checks, check_error = (), str(e)
    return DesignOutcome(label, name, changes, params=p, result=result, checks=checks, check_error=check_error)


def compare_designs(params_a: ParameterSet, overrides_a: Optional[dict], params_b: ParameterSet,
                    overrides_b: Optional[dict], conditions: Optional[dict] = None,
                    n_points: int = COMPARE_POINTS) -> Comparison:
    """Design A and design B side by side: each a parameter set with optional synchronizer overrides
    (:data:`COMPARE_OVERRIDES`, display units: mm, deg; :func:`design_params`), both solved at the same
    shift (``conditions``: ``shift_from``, ``shift_to``, ``engine_rpm`` [rpm], ``delta_rpm`` [rpm],
    ``fork_force_n`` [N]; default and missing keys: design A's scenario) with
    :func:`synchrosim.simulate_shift`, and checked with
    :func:`synchrosim.analyses.design_checks.design_checks` at that force and deficit (every shift of the
    gearbox, at the set's design engine speeds, as ``synchrosim check --force F --delta-rpm R``).

    A design the library refuses carries the library's message in ``error`` (prefixed ``design A:`` or
    ``design B:``); the other design is still solved.

    >>> from synchrosim import load_params
    >>> ps = load_params()
    >>> cmp = compare_designs(ps, {}, ps, {"cone_diameter": 95.0})
    >>> cmp.b.result.t_sync < cmp.a.result.t_sync
    True
    """
    conditions = {**compare_condition_defaults(params_a), **{k: v for k, v in (conditions or {}).items()
                                                              if v is not None}}
    unknown = sorted(set(conditions) - set(COMPARE_CONDITIONS))
    if unknown:
        raise InputError(f"'{unknown[0]}' is not a shift condition of the comparison: choose among "
                         f"{', '.join(COMPARE_CONDITIONS)}")
    a = _solve_design("A", params_a, overrides_a, conditions, n_points)
    b = _solve_design("B", params_b, overrides_b, conditions, n_points)
    return Comparison(a, b, conditions)


#: (key, label with unit, format) of the summary rows of a comparison.
COMPARE_SUMMARY = (("t_sync_ms", "Sync time t_sync [ms]", "{:.3f}"),
                   ("cone_friction_energy_j", "Cone friction energy [J]", "{:.1f}"),
                   ("energy_dissipated_j", "Energy dissipated [J]", "{:.1f}"),
                   ("specific_power_w_mm2", "Specific power [W/mm²]", "{:.3f}"),
                   ("peak_friction_power_w_mm2", "Peak friction power [W/mm²]", "{:.3f}"),
                   ("max_cone_pressure_mpa", "Cone pressure [MPa]", "{:.2f}"),
                   ("friction_area_mm2", "Friction area [mm²]", "{:.0f}"),
                   ("fail", "Checks FAIL [-]", "{:.0f}"), ("warn", "Checks WARN [-]", "{:.0f}"),
                   ("pass", "Checks PASS [-]", "{:.0f}"))


def _design_numbers(d: DesignOutcome) -> dict:
    out = dict.fromkeys(k for k, _, _ in COMPARE_SUMMARY)
    out["friction_area_mm2"] = d.friction_area_mm2
    if d.result is None:
        return out
    r, e = d.result, d.result.energies
    loads = r.cone_loads() if r.time is not None else {}

    def finite(x):
        return None if x is None or not math.isfinite(float(x)) else float(x)

    out.update(t_sync_ms=None if r.t_sync is None else r.t_sync * 1e3,
               cone_friction_energy_j=finite(e.cone_friction_energy), energy_dissipated_j=finite(e.energy_dissipated),
               specific_power_w_mm2=finite(e.specific_power),
               peak_friction_power_w_mm2=finite(loads.get("peak_friction_power_w_mm2")),
               max_cone_pressure_mpa=finite(loads.get("max_cone_pressure_mpa")))
    if d.check_error is None:
        n = d.counts()
        out.update(fail=n["FAIL"], warn=n["WARN"], **{"pass": n["PASS"]})
    return out


def compare_summary(cmp: Comparison) -> list:
    """The differences of the two designs in a few rows: ``{"quantity", "A", "B", "B − A"}`` (numbers in the
    unit of the quantity's label; None where a design has no value; a difference within rounding, 1e-12 of
    the values, is 0): t_sync, energies, specific and peak friction power, cone pressure, friction area and
    the number of checks of each status."""
    a, b = _design_numbers(cmp.a), _design_numbers(cmp.b)
    rows = []
    for key, label, _ in COMPARE_SUMMARY:
        va, vb = a[key], b[key]
        diff = None
        if va is not None and vb is not None:
            diff = vb - va
            if abs(diff) <= 1e-12 * max(abs(va), abs(vb)):
                diff = 0 if isinstance(diff, int) else 0.0
        rows.append({"quantity": label, "A": va, "B": vb, "B − A": diff})
    return rows


def compare_summary_frame(cmp: Comparison, text: bool = False):
    """:func:`compare_summary` as a DataFrame; ``text``: the numbers written in each row's format ("—": none,
    a difference with its sign)."""
    import pandas as pd

    rows = compare_summary(cmp)
    if text:
        spec = {label: f for _, label, f in COMPARE_SUMMARY}
        rows = [{"quantity": r["quantity"], **{k: fmt(r[k], spec[r["quantity"]]) for k in ("A", "B")},
                 "B − A": fmt(r["B − A"], spec[r["quantity"]].replace("{:", "{:+"))} for r in rows]
    return pd.DataFrame(rows)


def status_differences(cmp: Comparison) -> list:
    """The checks whose status differs between A and B: ``{"shift", "check", "A", "B"}`` rows ("—": the
    design has no such check); [] when a design has no checks at all (it was refused)."""
    if not cmp.a.checks or not cmp.b.checks:
        return []
    ka = {(c.shift, c.name): c.status for c in cmp.a.checks}
    kb = {(c.shift, c.name): c.status for c in cmp.b.checks}
    keys = list(ka) + [k for k in kb if k not in ka]
    return [{"shift": s, "check": CHECK_LABELS.get(n, n), "A": ka.get((s, n), "—"), "B": kb.get((s, n), "—")}
            for s, n in keys if ka.get((s, n)) != kb.get((s, n))]


_DESIGN_STYLE = {"A": dict(color="tab:blue", ls="-"), "B": dict(color="tab:orange", ls="--")}


def compare_figure(cmp: Comparison):
    """Both designs' shifts overlaid (a matplotlib Figure): the gear (engine side) and hub (wheel side) speeds
    [rpm] against time [ms] above, the cone friction power τ_s |ω_g − ω_h| [kW] below
    (:func:`synchrosim.cone_loads.friction_power`); design A solid, B dashed, sync marked."""
    from matplotlib.figure import Figure

    from ..cone_loads import friction_power

    fig = Figure(figsize=(8.4, 5.6))
    fig.subplots_adjust(left=0.09, right=0.985, top=0.93, bottom=0.09, hspace=0.12)
    top, bottom = fig.add_subplot(2, 1, 1), None
    bottom = fig.add_subplot(2, 1, 2, sharex=top)
    for d in cmp.designs:
        r = d.result
        if r is None or r.time is None:
            continue
        style = _DESIGN_STYLE[d.label]
        t_ms = np.asarray(r.time, dtype=float) * 1e3
        top.plot(t_ms, np.asarray(r.omega_gear, dtype=float) / RPM, lw=1.6, label=f"{d.label}: gear (engine side)",
                 **style)
        top.plot(t_ms, np.asarray(r.omega_hub, dtype=float) / RPM, lw=1.0, alpha=0.7,
                 label=f"{d.label}: hub (wheel side)", color=style["color"], ls=":")
        _, power = friction_power(r)
        bottom.plot(t_ms, np.asarray(power, dtype=float) / 1e3, lw=1.6, label=f"{d.label}: cone friction power",
                    **style)
        if r.synced:
            for ax in (top, bottom):
                ax.axvline(r.t_sync * 1e3, color=style["color"], lw=0.8, alpha=0.6)
            bottom.annotate(f"{d.label}: t_sync = {r.t_sync * 1e3:.2f} ms", (r.t_sync * 1e3, 1.0),
                            xycoords=("data", "axes fraction"), textcoords="offset points",
                            xytext=(-4, -14 if d.label == "A" else -28), ha="right", fontsize=9,
                            color=style["color"])
    c = cmp.conditions
    kind = "Upshift" if c["shift_to"] > c["shift_from"] else "Downshift"
    top.set_title(f"{kind} {c['shift_from']}\u2192{c['shift_to']}: {c['engine_rpm']:g} rpm, deficit "
                  f"{c['delta_rpm']:g} rpm, {c['fork_force_n']:g} N — design A solid, B dashed", fontsize=10)
    top.set_ylabel("Speed [rpm]")
    bottom.set_ylabel("Cone friction power [kW]")
    bottom.set_xlabel("Time [ms]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc="best", fontsize=8, ncol=2)
    top.tick_params(labelbottom=False)
    return fig


def compare_png(cmp: Comparison, dpi: int = 100) -> bytes:
    """:func:`compare_figure` as PNG bytes."""
    return _png(compare_figure(cmp), dpi)


def compare_json(cmp: Comparison) -> str:
    """Both designs' results as JSON: the shared conditions (units in the keys), each design's set,
    overrides, result (``ShiftResult.to_dict``) and checks (``Check.to_dict``), and the summary rows."""
    c = cmp.conditions
    doc = {"synchrosim_comparison": 1,
           "conditions": {"shift_from": c["shift_from"], "shift_to": c["shift_to"], "engine_rpm": c["engine_rpm"],
                          "delta_rpm": c["delta_rpm"], "fork_force_n": c["fork_force_n"]},
           "checks_at": "every shift of the gearbox at the set's design engine speeds, at fork_force_n and "
                        "delta_rpm (synchrosim check --force --delta-rpm)",
           "designs": {d.label: d.to_dict() for d in cmp.designs},
           "summary": compare_summary(cmp), "status_differences": status_differences(cmp)}
    return json.dumps(doc, indent=2, default=_json_default)


# --------------------------------------------------------------------------- optimize page

#: Most designs (population x generations) of one search of the explorer (`synchrosim optimize` has no such bound).
MAX_OPTIMIZE_DESIGNS = 20_000
#: Most judged points (designs x tolerance corners or reliability samples) of one search of the explorer.
MAX_OPTIMIZE_WORK = 2_000_000
#: A tolerance row's starting half-width, in the quantity's unit (mu: the thesis's 0.10 +- 0.02).
OPTIMIZE_TOLERANCE_DEFAULTS = {"mu_cone": 0.02, "mu_flank": 0.02, "fork_force_n": 50.0, "cone_angle_deg": 0.1,
                               "flank_angle_deg": 0.5, "cone_diameter_mm": 0.05, "cone_width_mm": 0.05}
#: The search's defaults (`synchrosim optimize`'s): population, generations, seed.
OPTIMIZE_SEARCH_DEFAULTS = {"pop_size": 40, "generations": 40, "seed": 1}
#: The reliability's defaults: probability, standard deviations per half-width, samples.
OPTIMIZE_RELIABILITY_DEFAULTS = {"reliability": 0.99, "sigmas": 3.0, "samples": 512}


def optimize_variables() -> dict:
    """{design variable: (label, unit, default low, default high, whole number)} in display units
    (:data:`synchrosim.analyses.optimize.VARIABLES`)."""
    from ..analyses.optimize import VARIABLES

    return {k: (v.label, pretty_units(v.unit), float(v.lo), float(v.hi), bool(v.integer)) for k, v in VARIABLES.items()}


def optimize_objectives() -> dict:
    """{objective: (what it is, unit)} (:data:`synchrosim.analyses.optimize.OBJECTIVES`), units the page's way."""
    from ..analyses.optimize import OBJECTIVES

    return {k: (pretty_units(what), "°C" if unit == "degC" else pretty_units(unit)) for k, (what, unit) in OBJECTIVES.items()}


def optimize_tolerances() -> dict:
    """{quantity: unit} of the quantities that take a tolerance (:data:`synchrosim.analyses.optimize.TOLERANCES`)."""
    from ..analyses.optimize import TOLERANCES

    return {k: pretty_units(u) for k, u in TOLERANCES.items()}


def optimize_set_values(params: ParameterSet) -> dict:
    """The parameter set's value of every design variable, in its display unit (a fixed variable's start)."""
    from ..analyses.optimize import VARIABLES

    out = {}
    for k, v in VARIABLES.items():
        x = float(getattr(getattr(params, v.section), v.key)) / v.factor
        out[k] = int(round(x)) if v.integer else float(f"{x:.6g}")
    return out


def optimize_arguments(*, fork_force_n=None, delta_rpm=None, mu_cone=None, objectives=("area",), tolerances=(),
                       bounds=None, fix=None, max_shift_time_ms=None, max_specific_power_w_mm2=None,
                       reliability=None, samples=512, sigmas=3.0, pop_size=40, generations=40, seed=1) -> dict:
    """The page's inputs as :func:`synchrosim.analyses.optimize.optimize`'s keywords, the texts the command line
    takes (``--tolerance mu_cone=0.02``, ``--bound cone_diameter_mm=60:110``, ``--fix n_cones=3``), so that the
    library judges them. ``tolerances``: [(quantity, half-width, relative)], a relative one in % ; ``bounds``:
    {variable: (low, high)} of the free variables; ``fix``: {variable: value}; display units throughout.
    ``fork_force_n`` None: the fork force is a design variable."""
    def num(x):
        return repr(float(x)) if x is not None else "nan"

    tol = [f"{name}={num(w)}{'%' if rel else ''}" for name, w, rel in tolerances]
    fixed = dict(fix or {})
    bound = [f"{name}={num(lo)}:{num(hi)}" for name, (lo, hi) in (bounds or {}).items() if name not in fixed]
    return dict(fork_force_n=fork_force_n, delta_rpm=delta_rpm, mu_cone=mu_cone,
                objective=",".join(objectives) if objectives else (), tolerances=tol, bounds=bound,
                fix=[f"{name}={num(v)}" for name, v in fixed.items()],
                max_shift_time_ms=max_shift_time_ms, max_specific_power_w_mm2=max_specific_power_w_mm2,
                pop_size=pop_size, generations=generations, seed=seed, reliability=reliability,
                samples=samples, sigmas=sigmas)


@dataclass(frozen=True)
class OptimizeOutcome:
    """The optimizer's answer (an OptimizationResult) with its downloads, or why it could not run."""

    result: object = None
    error: Optional[str] = None
    toml: Optional[str] = None          # the parameter file of the optimum (a feasible design only)
    json: Optional[str] = None


def _cli_words(text: str) -> str:
    """A library message about an option, in the page's words (``--bound X`` -> ``bound X``)."""
    for flag in ("tolerance", "bound", "fix"):
        text = text.replace(f"--{flag} ", f"{flag} ")
    return text


def optimize_work(arguments: dict) -> Optional[str]:
    """Why a search is too large for the explorer (:data:`MAX_OPTIMIZE_DESIGNS`, :data:`MAX_OPTIMIZE_WORK`), or
    None. Numbers that are not whole or out of range are left to the library's message."""
    try:
        pop, gens = int(arguments["pop_size"]), int(arguments["generations"])
        points = (int(arguments["samples"]) + 1 if arguments.get("reliability") is not None
                  else 2 ** len([t for t in arguments["tolerances"]]) + 1)
    except (TypeError, ValueError, OverflowError):
        return None
    if pop * gens > MAX_OPTIMIZE_DESIGNS:
        return (f"population x generations = {pop:,} x {gens:,} = {pop * gens:,} designs: the explorer searches at "
                f"most {MAX_OPTIMIZE_DESIGNS:,} designs per request (`synchrosim optimize` takes more)")
    if pop * gens * points > MAX_OPTIMIZE_WORK:
        return (f"{pop * gens:,} designs x {points:,} tolerance points = {pop * gens * points:,}: the explorer judges "
                f"at most {MAX_OPTIMIZE_WORK:,} per request; use fewer samples or designs (`synchrosim optimize` "
                f"takes more)")
    return None


def run_optimize(params: ParameterSet, arguments: dict, progress=None, parameter_file: Optional[tuple] = None,
                 base=None) -> OptimizeOutcome:
    """The Optimize page's search: :func:`synchrosim.analyses.optimize.optimize` of the set in use with
    ``arguments`` (:func:`optimize_arguments`), ``progress(generation, generations, best)`` after each
    generation. An error is the library's message; a feasible answer comes with its parameter file
    (:func:`optimize_toml`) and JSON (:func:`optimize_json`)."""
    from ..analyses.optimize import optimize

    too_large = optimize_work(arguments)
    if too_large:
        return OptimizeOutcome(error=too_large)
    try:
        r = optimize(params, progress=progress, **arguments)
    except SynchrosimError as e:
        return OptimizeOutcome(error=_cli_words(str(e)))
    toml = optimize_toml(r, parameter_file=parameter_file, base=base) if r.feasible else None
    return OptimizeOutcome(result=r, toml=toml, json=optimize_json(params, r))


def optimize_toml(result, parameter_file: Optional[tuple] = None, base=None) -> str:
    """The optimum as the parameter file ``synchrosim optimize --out`` writes (:meth:`OptimizationResult.write`),
    as text. ``parameter_file``: ``(file name, TOML text)`` of an uploaded set: the file is then that text with
    the optimizer's values over it (its own ``base``, a built-in set, kept), so that it stands alone.
    ``base``: the set's file or built-in name, as ``write`` takes it."""
    with tempfile.TemporaryDirectory(prefix="synchrosim-optimize-") as d:
        path = Path(d) / "optimum.toml"
        result.write(path, base=base)
        text = path.read_text(encoding="utf-8")
    if parameter_file is None:
        return text
    own = tomllib.loads(str(parameter_file[1]).lstrip("\ufeff"))
    written = tomllib.loads(text)
    written.pop("base", None)
    for section, table in written.items():
        if isinstance(table, dict) and isinstance(own.get(section), dict):
            own[section] = {**own[section], **table}
        else:
            own[section] = table
    head = [line for line in text.splitlines() if line.startswith("#")]
    head.append(f"# over the uploaded parameter file '{parameter_file[0]}' (its values, with the optimizer's "
                f"synchronizer and scenario)")
    return "\n".join(head) + "\n" + _toml_text(own)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, (int, float)):
        return repr(v) if math.isfinite(v) or isinstance(v, int) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if hasattr(v, "isoformat"):
        return v.isoformat()
    raise ParameterError(f"a value of type {type(v).__name__} cannot be written to a parameter file")


def _toml_key(k: str) -> str:
    """A key bare when TOML allows it (letters, digits, _ and -), quoted otherwise."""
    k = str(k)
    return k if k and all(ch.isascii() and (ch.isalnum() or ch in "_-") for ch in k) else toml_string(k)


def _toml_text(raw: dict, prefix: str = "") -> str:
    """A parsed TOML document written back (tables as [section], values as TOML writes them)."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in raw.items() if not isinstance(v, dict)]
    for k, v in raw.items():
        if isinstance(v, dict):
            name = f"{prefix}{_toml_key(k)}"
            lines += ["", f"[{name}]", _toml_text(v, prefix=name + ".").strip("\n")]
    return "\n".join(lines) + "\n"


def optimize_json(params: ParameterSet, result) -> str:
    """:meth:`OptimizationResult.to_json` with the parameter set's name, as text."""
    return json.dumps({"parameter_set": params.name, **result.to_json()}, indent=2, default=_json_default)


def optimize_design_frame(result):
    """One row per design variable and the friction area: variable, value, unit, role (free, fixed, condition)
    and what stops it (:attr:`OptimizationResult.limited_by`)."""
    import pandas as pd

    from ..analyses.optimize import VARIABLES

    p = result.problem
    rows = []
    for k, var in VARIABLES.items():
        if k in p.free:
            role = "free"
        elif k == "fork_force_n":
            role = "condition"          # given, as `check --force` takes it
        else:
            role = "fixed"
        v = result.design[k]
        rows.append({"variable": f"{k}: {var.label}", "value": f"{v:d}" if var.integer else f"{v:.6g}",
                     "unit": pretty_units(var.unit), "role": role,
                     "limited by": pretty_units(result.limited_by.get(k, "") or "—")})
    rows.append({"variable": "friction_area_mm2: n_cones π D_m b_w", "value": f"{result.design['friction_area_mm2']:.6g}",
                 "unit": "mm²", "role": "result", "limited by": "—"})
    return pd.DataFrame(rows)


def optimize_objectives_frame(result):
    """One row per objective: objective, value, unit, what it is, and whether the search minimized it."""
    import pandas as pd

    objectives = optimize_objectives()
    chosen = result.problem.objectives
    return pd.DataFrame([{"objective": k, "value": f"{v:.6g}", "unit": objectives[k][1],
                          "minimized": "yes" if k in chosen else "no (a result)", "what": objectives[k][0]}
                         for k, v in result.objectives.items()])


def optimize_binding_frame(result):
    """The checks within 1 % of their limits (:attr:`OptimizationResult.binding`), one row per check and
    tolerance corner: check, corner, shifts, smallest margin [%] (as ``synchrosim optimize`` prints them)."""
    import pandas as pd

    groups = {}
    for b in result.binding:
        corner = ", ".join(f"{k} {s}" for k, s in b["corner"].items()) or "nominal"
        g = groups.setdefault((b["check"], corner), {"shifts": [], "margin": b["relative_margin"]})
        g["shifts"].append(b["shift"])
        g["margin"] = min(g["margin"], b["relative_margin"])
    return pd.DataFrame([{"check": CHECK_LABELS.get(c, c), "corner": corner, "shifts": ", ".join(g["shifts"]),
                          "margin [%]": g["margin"] * 100} for (c, corner), g in groups.items()],
                        columns=["check", "corner", "shifts", "margin [%]"])


def optimize_nominal_checks(result) -> list:
    """The design checks of the optimum at the nominal values (the first of :attr:`OptimizationResult.checks`),
    as ``synchrosim check`` judges the written file; an exception if they could not run."""
    for corner, checks in result.checks:
        if not corner:
            return checks
    return []


def optimize_png(result, dpi: int = 100) -> bytes:
    """The search's figure (:meth:`OptimizationResult.plot`: the Pareto front, or the best objective per
    generation), as PNG bytes."""
    import matplotlib.pyplot as plt

    fig = result.plot()
    try:
        _pretty_figure(fig)
        for ax in fig.axes:
            ax.set_title(pretty_units(ax.get_title()), fontsize=8)
            ax.set_xlabel(ax.get_xlabel().replace("[degC]", "[°C]"))
            ax.set_ylabel(ax.get_ylabel().replace("[degC]", "[°C]"))
        return _png(fig, dpi)
    finally:
        plt.close(fig)
