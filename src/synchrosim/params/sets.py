"""Parameter sets: frozen, validated data named after their source.

A parameter file is TOML with the sections of :data:`schema.SECTIONS`. A
quantity with a unit is written with it ("84.1 mm", "6.55 deg"); a bare
number is refused for it (``cone_diameter = 95`` would otherwise be 95 m),
except 0. Dimensionless values (ratios, friction coefficients, n_cones) are
bare numbers. A file may start from a built-in set with
``base = "antonini2016"`` and override only some keys; :func:`load_params_text`
reads a file's text (an upload). :func:`plausibility_warnings` lists values
far outside what cars and synchronizers have.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Optional

from ..errors import ParameterError, describe_range, nearest_key
from . import schema
from .toml_files import read_toml
from .units import from_si, to_si

__all__ = ["Vehicle", "Gearbox", "Synchronizer", "Scenario", "Design", "ParameterSet", "RigConfiguration",
           "LatheParameters", "load_params", "load_params_text", "load_lathe", "builtin_sets", "DEFAULT_SET",
           "parameter_set_kind", "load_rig_configuration_toml", "check_field_range"]

DEFAULT_SET = "antonini2016"
DEFAULT_LATHE_SET = "antonini2016_lathe"
#: Engine idle speed used when a parameter file gives none [rad/s] (800 rpm).
#: ASSUMPTION: the thesis gives no idle speed; 800 rpm is typical of a petrol engine.
DEFAULT_ENGINE_IDLE_SPEED = 800.0 * 2.0 * math.pi / 60.0


@dataclass(frozen=True)
class Vehicle:
    """Car and engine, with Table 3's reflected terms. All SI."""

    mass: float
    wheel_radius: float
    final_drive_ratio: float
    rolling_resistance_constant: float
    rolling_resistance_slope: float
    drag_area: float
    air_density: float
    gravity: float
    engine_inertia: float
    engine_coulomb_drag: float
    engine_viscous_drag: float
    engine_drag_reflection: str
    car_terms: str
    car_reflected_inertia: float
    car_drag_quadratic: float
    car_drag_linear: float
    car_drag_constant: float
    tire_slip_wheel_torque: Optional[float] = None
    #: Engine idle speed [rad/s]. ASSUMPTION: the thesis gives none; 800 rpm by default.
    engine_idle_speed: float = DEFAULT_ENGINE_IDLE_SPEED

    def hub_terms(self):
        """(J_h [kg m^2], k2 [N m s^2], k1 [N m s], k0 [N m]) used on the hub side."""
        if self.car_terms == "published":
            return (self.car_reflected_inertia, self.car_drag_quadratic, self.car_drag_linear,
                    self.car_drag_constant)
        from ..physics import reflected_car_drag_coefficients, reflected_car_inertia

        j = reflected_car_inertia(self.mass, self.wheel_radius, self.final_drive_ratio)
        k2, k1, k0 = reflected_car_drag_coefficients(
            self.mass, self.wheel_radius, self.final_drive_ratio, self.rolling_resistance_constant,
            self.rolling_resistance_slope, self.drag_area, self.air_density, self.gravity)
        return float(j), float(k2), float(k1), float(k0)


@dataclass(frozen=True)
class Gearbox:
    """Gear ratios r_ET (engine to transmission output), 1st gear first."""

    ratios: tuple
    skip_shifts: tuple = ()

    @property
    def n_gears(self) -> int:
        return len(self.ratios)

    def ratio(self, gear: int) -> float:
        return self.ratios[gear - 1]


@dataclass(frozen=True)
class Synchronizer:
    """Cone synchronizer geometry and friction. All SI."""

    n_cones: int
    cone_diameter: float
    cone_angle: float
    sleeve_diameter: float
    mu_cone: float
    mu_fork: float
    flank_angle: Optional[float] = None
    mu_flank: Optional[float] = None
    generatrix_half_length: float = 0.0
    friction_area: Optional[float] = None
    ring_stress_per_force: Optional[float] = None
    ring_yield_strength: Optional[float] = None
    cone_width: Optional[float] = None

    @property
    def cone_radius(self) -> float:
        return self.cone_diameter / 2.0

    @property
    def friction_area_source(self) -> Optional[str]:
        """Where the friction area comes from: ``"explicit"`` (``friction_area`` given, it wins),
        ``"geometry"`` (A = n_cones pi D_m b_w from ``cone_width``) or None (no area)."""
        if self.friction_area:
            return "explicit"
        if self.cone_width:
            return "geometry"
        return None

    def area(self, n_cones=None, cone_diameter=None):
        """Friction area [m^2] of this synchronizer, or of its variant with ``n_cones`` cones of mean
        diameter ``cone_diameter`` [m] (scalars or arrays).

        An explicit ``friction_area`` is returned as is (it does not follow the geometry); otherwise
        A = n_cones pi D_m b_w. None when the set has neither.
        """
        if self.friction_area:
            return self.friction_area
        if self.cone_width is None or (not hasattr(self.cone_width, "shape") and not self.cone_width):
            return None            # (an array: a width per row, parameter tolerances)
        from ..physics import cone_friction_area

        a = cone_friction_area(self.n_cones if n_cones is None else n_cones,
                               self.cone_diameter if cone_diameter is None else cone_diameter, self.cone_width)
        return float(a) if a.ndim == 0 else a

    @property
    def sleeve_radius(self) -> float:
        return self.sleeve_diameter / 2.0


@dataclass(frozen=True)
class Scenario:
    """A default shift: gears, engine speed, speed deficit, fork force. All SI."""

    shift_from: int
    shift_to: int
    engine_speed: float
    speed_deficit: float
    fork_force: float


@dataclass(frozen=True)
class Design:
    """Conditions and limits of the design checks. All SI."""

    upshift_engine_speed: float
    downshift_engine_speed: float
    specific_power_literature_low: float
    specific_power_literature_high: float
    specific_power_max: float


@dataclass(frozen=True)
class ParameterSet:
    """Everything a shift simulation needs, named after its source."""

    name: str
    vehicle: Vehicle
    gearbox: Gearbox
    synchronizer: Synchronizer
    scenario: Scenario
    design: Design
    source: dict = field(default_factory=dict, compare=False)
    #: The cone's friction law from the file's [friction] section
    #: (:class:`synchrosim.params.friction_laws.FrictionSpec`), or None: the constant mu_cone.
    friction: Optional[object] = None

    def replace(self, **sections) -> "ParameterSet":
        """Validated copy with keys changed (SI values), e.g. ``replace(synchronizer={"mu_cone": 0.12})``.

        A section may also be replaced whole by an object of its type. Every
        changed section is validated as a parameter file would be.
        """
        changes = {}
        if "friction" in sections:
            from .friction_laws import FrictionSpec, friction_spec, parse_friction_section

            value = sections.pop("friction")
            changes["friction"] = (None if value is None else value if isinstance(value, FrictionSpec)
                                   else parse_friction_section(value) if isinstance(value, dict)
                                   else friction_spec(value))
        for key, value in sections.items():
            if key not in schema.SECTIONS:
                raise ParameterError(f"unknown section '{key}': {nearest_key(key, schema.SECTIONS)}")
            current = getattr(self, key)
            if isinstance(value, dict):
                for k in value:
                    if k not in schema.SECTIONS[key]:
                        raise ParameterError(f"unknown key '{key}.{k}': {nearest_key(k, schema.SECTIONS[key])}")
                value = dataclasses.replace(current, **{k: _whole_if_int(schema.SECTIONS[key][k], _plain(v))
                                                        for k, v in value.items()})
            _validate_object(key, value)
            changes[key] = value
        new = dataclasses.replace(self, **changes)
        _validate_set(new)
        return new


@dataclass(frozen=True)
class RigConfiguration:
    """Lathe spindle dynamics (Table 1). All SI."""

    inertia: float
    viscous_drag: float
    coulomb_torque: float
    inertia_ci95: Optional[float] = None
    viscous_drag_ci95: Optional[float] = None
    coulomb_torque_ci95: Optional[float] = None


@dataclass(frozen=True)
class LatheParameters:
    """The lathe test rig: geometry, two configurations, two synchronizers."""

    name: str
    spindle_diameter: float
    sensor_ratio: float
    configurations: dict
    synchronizers: dict
    source: dict = field(default_factory=dict, compare=False)


# --------------------------------------------------------------------------- parsing

def check_field_range(name: str, value: float, f: schema.Field, raw) -> None:
    """Raise ParameterError unless the SI ``value`` of field ``f`` lies in its range (given in ``f.display_unit``);
    ``raw`` is the value as the user wrote it, quoted in the message."""
    shown = from_si(value, f.si_unit, f.display_unit) if f.display_unit else value
    rng = describe_range(f.lo, f.hi, f.lo_open, f.hi_open, f.display_unit)
    bad = not math.isfinite(value)
    if not bad and f.lo is not None:
        bad = shown <= f.lo if f.lo_open else shown < f.lo - 1e-12 * abs(f.lo)
    if not bad and f.hi is not None:
        bad = shown >= f.hi if f.hi_open else shown > f.hi
    if bad:
        given = repr(raw)
        if f.display_unit and not isinstance(raw, str) and f.display_unit != f.si_unit and math.isfinite(value):
            # a bare number is SI: say what it means in the unit of the range
            given += f" ({f.si_unit or 'SI'}, = {shown:.6g} {f.display_unit})"
        raise ParameterError(f"{name} = {given} is outside the allowed range {rng}")


def _validate_object(section: str, obj) -> None:
    """Check every field of a section object (SI values) against the schema."""
    defaults = {d.name: d.default for d in dataclasses.fields(obj)}
    for key, f in schema.SECTIONS[section].items():
        value = getattr(obj, key)
        if value is None:
            if f.required or defaults.get(key, None) not in (None, dataclasses.MISSING):
                raise ParameterError(f"{section}.{key} is required")
            continue
        if f.kind == "choice":
            if value not in f.choices:
                raise ParameterError(f"{section}.{key} = {value!r} is not allowed; choose one of: "
                                     f"{', '.join(f.choices)}")
        elif f.kind == "ratios":
            if not isinstance(value, (tuple, list)) or len(value) < 2:
                raise ParameterError(f"{section}.{key} must hold at least 2 gear ratios, got {value!r}")
            for k, r in enumerate(value, 1):
                if isinstance(r, bool) or not isinstance(r, (int, float)):
                    raise ParameterError(f"{section}.{key}[{k}] = {_plain(r)!r} is not a number")
                if not (math.isfinite(r) and r > 0):
                    raise ParameterError(f"{section}.{key}[{k}] = {float(r)!r} is outside the allowed range > 0")
            _check_decreasing(f"{section}.{key}", value)
        elif f.kind == "pairs":
            if not isinstance(value, (tuple, list)) or not all(
                    isinstance(p, (tuple, list)) and len(p) == 2 and all(isinstance(g, int) for g in p)
                    for p in value):
                raise ParameterError(f"{section}.{key} must be a list of (from, to) gear pairs, got {value!r}")
        elif f.kind in ("float", "int"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{section}.{key} = {_plain(value)!r} is not a number")
            if f.kind == "int" and math.isfinite(value) and value != int(value):
                rng = describe_range(f.lo, f.hi, f.lo_open, f.hi_open, f.display_unit)
                raise ParameterError(f"{section}.{key} = {float(value):g} is not a whole number; "
                                     f"allowed: whole numbers in {rng}")
            shown = from_si(float(value), f.si_unit, f.display_unit) if f.display_unit else float(value)
            check_field_range(f"{section}.{key}", float(value), f,
                         f"{shown:g} {f.display_unit}".strip() if math.isfinite(shown) else float(value))


def _whole_if_int(f: schema.Field, value):
    """2.0 for a whole-number field is stored as 2 (n_cones, gears)."""
    if f.kind == "int" and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _plain(value):
    """A numpy scalar as the Python number it holds (for values and messages); anything else as is."""
    if type(value).__module__ == "numpy" and getattr(value, "ndim", None) == 0 and hasattr(value, "item"):
        return value.item()
    return value


def _toml(raw) -> str:
    """A value of a file as messages show it."""
    if hasattr(raw, "isoformat"):
        return raw.isoformat()
    if isinstance(raw, bool):        # TOML's spelling, not Python's
        return "true" if raw else "false"
    if isinstance(raw, list):
        return "[" + ", ".join(_toml(x) for x in raw) + "]"
    return repr(raw)


def _check_decreasing(name: str, ratios) -> None:
    """Gear ratios must fall strictly from 1st gear up: the shift direction is taken from the gear index."""
    for k in range(1, len(ratios)):
        if not ratios[k] < ratios[k - 1]:
            raise ParameterError(
                f"{name} must decrease strictly from 1st gear to the top gear: {name}[{k}] = {ratios[k - 1]:g} "
                f"(gear {k}) is followed by {name}[{k + 1}] = {ratios[k]:g} (gear {k + 1}), which is not smaller")


def _gear(name: str, pair, raw) -> int:
    """A gear of a [from, to] pair written in a file (3 or 3.0), else a clear error."""
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise ParameterError(f"{name} = {_toml(pair)}: {_toml(raw)} is not a gear; gears are whole numbers, "
                             f"e.g. [[1, 3], [3, 1]]")
    if not math.isfinite(raw) or raw != int(raw):
        raise ParameterError(f"{name} = {_toml(pair)}: {_toml(raw)} is not a whole number; gears are whole "
                             f"numbers, e.g. [[1, 3], [3, 1]]")
    return int(raw)


def _has_unit(f: schema.Field) -> bool:
    return bool(f.si_unit or f.display_unit)


def _parse_field(name: str, raw, f: schema.Field, *, require_units: bool = True):
    if f.kind == "choice":
        if raw not in f.choices:
            raise ParameterError(f"{name} = {_toml(raw)} is not allowed; choose one of: {', '.join(f.choices)}")
        return raw
    if f.kind == "ratios":
        if not isinstance(raw, list) or len(raw) < 2:
            raise ParameterError(f"{name} must be a list of at least 2 gear ratios, 1st gear first, "
                                 f"e.g. [3.077, 2.185, 1.626]; got {_toml(raw)}")
        out = []
        for i, r in enumerate(raw, 1):
            v = to_si(r, "", f"{name}[{i}]")
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"{name}[{i}] = {_toml(r)} is outside the allowed range > 0")
            out.append(v)
        _check_decreasing(name, out)
        return tuple(out)
    if f.kind == "pairs":
        if not isinstance(raw, list):
            raise ParameterError(f"{name} must be a list of [from, to] gear pairs, e.g. [[1, 3], [3, 1]]; "
                                 f"got {_toml(raw)}")
        out = []
        for i, p in enumerate(raw, 1):
            if not isinstance(p, list) or len(p) != 2:
                raise ParameterError(f"{name}[{i}] = {_toml(p)} is not a [from, to] pair of gears, "
                                     f"e.g. [[1, 3], [3, 1]]")
            out.append(tuple(_gear(f"{name}[{i}]", p, g) for g in p))
        return tuple(out)
    if require_units and _has_unit(f):
        bare = not isinstance(raw, bool) and isinstance(raw, (int, float))
        if isinstance(raw, str) and len(raw.split()) == 1:
            try:
                float(raw)
                bare = True
            except ValueError:
                pass
        number = float(raw) if bare else None
        if bare and number != 0.0:     # zero is zero in any unit
            unit = f.display_unit or f.si_unit
            shown = raw if isinstance(raw, str) else _toml(raw)
            raise ParameterError(f"{name} = {_toml(raw)} has no unit; write it with one, e.g. \"{shown} {unit}\"")
    value = to_si(raw, f.si_unit, name)
    if f.kind == "int":
        if math.isfinite(value) and value != int(value):
            rng = describe_range(f.lo, f.hi, f.lo_open, f.hi_open, f.display_unit)
            raise ParameterError(f"{name} = {_toml(raw)} is not a whole number; allowed: whole numbers in {rng}")
        check_field_range(name, value, f, raw)
        return int(value)
    check_field_range(name, value, f, raw)
    return value


def _parse_section(section: str, data, fields: dict, *, partial=False, require_units=False) -> dict:
    """Parse one table of a file. ``require_units`` refuses a bare number for a quantity with a unit
    (the parameter sets do; rig configuration files still read bare numbers as SI)."""
    if not isinstance(data, dict):
        raise ParameterError(f"[{section}] must be a table of key = value pairs")
    out = {}
    for key, raw in data.items():
        if key not in fields:
            raise ParameterError(f"unknown key '{section}.{key}': {nearest_key(key, fields)}")
        out[key] = _parse_field(f"{section}.{key}", raw, fields[key], require_units=require_units)
    if not partial:
        missing = [k for k, f in fields.items() if f.required and k not in out]
        if missing:
            raise ParameterError(f"[{section}] is missing required key(s): {', '.join(missing)}")
    return out


def _read_toml(path: Path, text: Optional[str] = None) -> dict:
    return read_toml(path, "parameter file", text)


def builtin_sets() -> list:
    """Names of the parameter sets shipped with synchrosim."""
    return sorted(p.name[:-5] for p in resources.files(__package__).joinpath("data").iterdir()
                  if p.name.endswith(".toml"))


def _builtin_text(name: str) -> str:
    if name not in builtin_sets():
        raise ParameterError(f"no built-in parameter set '{name}': {nearest_key(name, builtin_sets())}")
    return resources.files(__package__).joinpath("data", name + ".toml").read_text(encoding="utf-8")


@dataclass(frozen=True)
class _TextSource:
    """A parameter file given as its text (an upload), not as a path."""

    name: str
    text: str


def _resolve(source, relative_to: Optional[Path] = None) -> tuple:
    """Return (name, raw dict, folder or None) for a built-in name or a file path.

    A string is a built-in set if it names one; otherwise it is a path,
    relative to ``relative_to`` (the folder of the file that names it as its
    ``base``) when given.
    """
    if isinstance(source, _TextSource):
        return source.name, _read_toml(Path(source.name), source.text), None
    if not isinstance(source, (str, Path)):
        raise ParameterError(f"base = {source!r}: give the name of a built-in set (e.g. base = \"{DEFAULT_SET}\") "
                             f"or the path of a parameter file, in quotes")
    if isinstance(source, str) and source in builtin_sets():
        return source, _read_toml(Path(f"<built-in {source}>"), _builtin_text(source)), None
    path = Path(source)
    if relative_to is not None and not path.is_absolute():
        path = relative_to / path
    if not path.exists() and isinstance(source, str) and path.suffix == "" and os.sep not in source:
        close = nearest_key(source, builtin_sets())
        hint = close if close.startswith("did you mean") else f"built-in sets: {', '.join(builtin_sets())}"
        raise ParameterError(f"'{source}' is neither a built-in parameter set nor a file: {hint}")
    return path.stem, _read_toml(path), path.parent


def _merged_raw(source, sections: dict, depth=0, relative_to=None) -> tuple:
    name, raw, folder = _resolve(source, relative_to)
    if not isinstance(raw, dict):
        raise ParameterError(f"parameter set '{name}' must be a TOML table")
    allowed = set(sections) | {"source", "base", "friction"}
    for key in raw:
        if key not in allowed:
            raise ParameterError(f"unknown section '{key}' in parameter set '{name}': "
                                 f"{nearest_key(key, allowed)}")
    base = raw.get("base")
    merged = {}
    if base is not None:
        if depth > 5:
            raise ParameterError(f"parameter set '{name}': 'base' chain is too deep")
        _, merged = _merged_raw(base, sections, depth + 1, folder)
    for key, value in raw.items():
        if key == "base":
            continue
        if isinstance(value, dict):
            merged.setdefault(key, {})
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return name, merged


def _source_info(raw: dict, name: str) -> dict:
    src = raw.get("source", {})
    if not isinstance(src, dict):
        raise ParameterError("[source] must be a table")
    for key in src:
        if key not in schema.SOURCE_KEYS:
            raise ParameterError(f"unknown key 'source.{key}': {nearest_key(key, schema.SOURCE_KEYS)}")
    return {"name": name, **src}


def _build_synchronizer(values: dict) -> Synchronizer:
    return Synchronizer(**values)


@functools.lru_cache(maxsize=32)
def _load_builtin(name: str) -> ParameterSet:
    return _load(name)


def _load(source) -> ParameterSet:
    name, raw = _merged_raw(source, schema.SECTIONS)
    info = _source_info(raw, name)
    parsed = {sec: _parse_section(sec, raw.get(sec, {}), fields, require_units=True)
              for sec, fields in schema.SECTIONS.items()}
    ps = ParameterSet(name=name, vehicle=Vehicle(**parsed["vehicle"]), gearbox=Gearbox(**parsed["gearbox"]),
                      synchronizer=_build_synchronizer(parsed["synchronizer"]),
                      scenario=Scenario(**parsed["scenario"]), design=Design(**parsed["design"]), source=info,
                      friction=_friction(raw.get("friction")))
    _validate_set(ps)
    return ps


def _friction(raw):
    if raw is None:
        return None
    from .friction_laws import parse_friction_section

    return parse_friction_section(raw)


def _validate_set(ps: "ParameterSet") -> None:
    """Checks that involve more than one section (gears against the gearbox)."""
    gearbox, scenario = ps.gearbox, ps.scenario
    n = gearbox.n_gears
    for key in ("shift_from", "shift_to"):
        g = getattr(scenario, key)
        if not 1 <= g <= n:
            raise ParameterError(f"scenario.{key} = {g} is outside the gearbox: allowed range [1, {n}]")
    if scenario.shift_from == scenario.shift_to:
        raise ParameterError(f"scenario.shift_from = scenario.shift_to = {scenario.shift_to}: "
                             f"a shift needs two different gears")
    for a, b in gearbox.skip_shifts:
        if not (1 <= a <= n and 1 <= b <= n) or a == b:
            raise ParameterError(f"gearbox.skip_shifts contains [{a}, {b}]: gears must be different and in [1, {n}]")


def load_params(source=None) -> ParameterSet:
    """Load and validate a shift parameter set.

    Parameters
    ----------
    source : str, pathlib.Path, ParameterSet or None
        A built-in set name (default ``"antonini2016"``), a path to a TOML
        file in the same format, or an already loaded set (returned as is).

    Raises
    ------
    ParameterError
        For an unknown key (naming the nearest valid key), a value outside its
        range (naming the range), a unit that does not convert, or a missing key.
    """
    if isinstance(source, ParameterSet):
        return source
    if source is None:
        source = DEFAULT_SET
    if not isinstance(source, (str, Path)):
        raise ParameterError(f"params = {source!r}: give a built-in set name, a TOML file path or a ParameterSet")
    if isinstance(source, str) and source == DEFAULT_LATHE_SET:
        raise ParameterError(f"'{source}' is the lathe test-rig parameter set; shift simulations need a vehicle "
                             f"set such as '{DEFAULT_SET}' (the rig commands use '{source}')")
    if isinstance(source, str) and source in builtin_sets():
        return _load_builtin(source)
    return _load(source)


def load_params_text(text, *, name: str = "<text>") -> ParameterSet:
    """Load and validate a shift parameter set from the text of a TOML file.

    For an uploaded file: no temporary file is needed. ``text`` may be ``str``
    or UTF-8 ``bytes``; ``name`` names the set in messages and results. A
    ``base`` it names is a built-in set or a path (a relative path is taken
    from the current folder: the text has no folder of its own).

    Raises
    ------
    ParameterError
        As :func:`load_params`, and for bytes that are not UTF-8 text.
    """
    if isinstance(text, (bytes, bytearray, memoryview)):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError:
            raise ParameterError(f"parameter file '{name}' is not UTF-8 text") from None
    if not isinstance(text, str):
        raise ParameterError(f"parameter text of '{name}' must be str or bytes, got {type(text).__name__}")
    if text.startswith("\ufeff"):
        text = text[1:]          # a byte-order mark written by some editors
    return _load(_TextSource(str(name), text))


def parameter_set_kind(source=None) -> str:
    """'lathe' for a lathe test-rig set (sections rig, rig_low, ...), else 'shift'.

    ``source`` is a built-in name (default ``"antonini2016"``) or a file path;
    the file is read (and its ``base`` chain followed) but not validated.
    """
    _, raw = _merged_raw(source or DEFAULT_SET, {**schema.SECTIONS, **schema.LATHE_SECTIONS})
    return "lathe" if any(k in schema.LATHE_SECTIONS for k in raw) else "shift"


def load_rig_configuration_toml(path, text=None) -> RigConfiguration:
    """Spindle parameters J, D, tau_C (Table 1's form) from a TOML file or its text.

    The keys ``inertia`` [kg*m^2], ``viscous_drag`` [N*m*s] and
    ``coulomb_torque`` [N*m] stand in a ``[spindle]`` table or at the top
    level; a value may carry its unit ("0.0429 kg*m^2"), a bare number is SI.
    ``text`` (str or UTF-8 bytes), when given, is read instead of the file;
    ``path`` then only names it in messages.

    Raises
    ------
    ParameterError
        The file cannot be read, is not TOML, or a key is unknown, missing or out of range.
    """
    path = Path(path)
    if isinstance(text, (bytes, bytearray, memoryview)):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError:
            raise ParameterError(f"parameter file '{path}' is not UTF-8 text") from None
    raw = _read_toml(path, text)
    table = raw.get("spindle", raw)
    return RigConfiguration(**_parse_section(f"{path.name}: spindle", table, schema.RIG_CONFIG))


def load_lathe(source=None) -> LatheParameters:
    """Load the lathe test-rig parameter set (thesis Tables 1-2, Appendix A)."""
    name, raw = _merged_raw(source or DEFAULT_LATHE_SET, schema.LATHE_SECTIONS)
    info = _source_info(raw, name)
    parsed = {sec: _parse_section(sec, raw.get(sec, {}), fields, require_units=True)
              for sec, fields in schema.LATHE_SECTIONS.items()}
    return LatheParameters(
        name=name, spindle_diameter=parsed["rig"]["spindle_diameter"],
        sensor_ratio=parsed["rig"]["sensor_ratio"],
        configurations={"low": RigConfiguration(**parsed["rig_low"]),
                        "high": RigConfiguration(**parsed["rig_high"])},
        synchronizers={1: _build_synchronizer(parsed["synchronizer_1"]),
                       2: _build_synchronizer(parsed["synchronizer_2"])},
        source=info)
