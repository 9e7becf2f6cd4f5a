"""The speed control of a clutchless shift as data: the motor, the engine as a torque source, the
speed controller and the shift's timeline (``params/data/phases/assist.toml``, or a user's TOML file
with the same tables over it). SI throughout; torques and speeds on the engine shaft."""

from __future__ import annotations

import math
from importlib import resources

from ..errors import ParameterError, nearest_key
from .toml_files import read_toml
from .units import to_si

__all__ = ["load_assist", "ASSIST_TABLES", "SOURCES", "CONTROLLERS"]

#: The tables and their keys: (SI unit, low, high, low open) of each number; ``kind``/``assist_in_sync``
#: are a choice and a boolean.
ASSIST_TABLES = {
    "motor": {"torque_max": ("N*m", 0.0, 1e5, False), "base_speed": ("rad/s", 0.0, 3e3, True),
              "time_constant": ("s", 0.0, 10.0, True), "rate_limit": ("N*m/s", 0.0, 1e9, False)},
    "engine": {"torque_max": ("N*m", 0.0, 1e5, False), "base_speed": ("rad/s", 0.0, 3e3, True),
               "time_constant": ("s", 0.0, 10.0, True), "rate_limit": ("N*m/s", 0.0, 1e9, False)},
    "controller": {"kind": None, "bandwidth": ("Hz", 0.0, 1e4, True), "sensor_lag": ("s", 0.0, 1.0, True),
                   "handover_rpm": ("rad/s", 0.0, 1e4, False), "assist_in_sync": None},
    "timeline": {"ramp_down": ("s", 0.0, 10.0, False), "ramp_up": ("s", 0.0, 10.0, False),
                 "drive_torque": ("N*m", -1e5, 1e5, False)},
}
SOURCES = ("motor", "engine")
CONTROLLERS = ("pi", "time_optimal")

_DISPLAY = {"rad/s": ("rpm", 30.0 / math.pi), "s": ("ms", 1e3)}


def _builtin() -> dict:
    text = resources.files(__package__).joinpath("data", "phases", "assist.toml").read_text(encoding="utf-8")
    return read_toml("assist.toml", "assist file", text)


def _number(where, raw, unit, lo, hi, lo_open):
    v = to_si(raw, unit, where)
    if not (v == v and (v > lo if lo_open else v >= lo) and v <= hi):
        shown, f = _DISPLAY.get(unit, (unit, 1.0))
        raise ParameterError(f"{where} = {raw!r} is outside the allowed range {'(' if lo_open else '['}"
                             f"{lo * f:g}, {hi * f:g}] {shown}")
    return v


def load_assist(path=None, **overrides) -> dict:
    """The speed control's values: {table: {key: SI value}} from the built-in file, the TOML file ``path``
    over it, and ``overrides`` (``table__key`` = SI value, e.g. ``motor__torque_max=150.0``), checked;
    plus ``source`` (the [source] table)."""
    base = _builtin()
    where = "assist.toml"
    merged = {t: dict(base[t]) for t in ASSIST_TABLES}
    source = dict(base["source"])
    if path is not None:
        raw = read_toml(path, "assist file")
        where = str(path)
        for t, table in raw.items():
            if t == "source":
                source = table
                continue
            if t not in ASSIST_TABLES or not isinstance(table, dict):
                raise ParameterError(f"{where}: unknown table [{t}]; {nearest_key(t, list(ASSIST_TABLES) + ['source'])}")
            merged[t].update(table)
    out = {"source": source}
    for t, keys in ASSIST_TABLES.items():
        unknown = set(merged[t]) - set(keys)
        if unknown:
            k = sorted(unknown)[0]
            raise ParameterError(f"{where}: unknown key {t}.{k}; {nearest_key(k, keys)}")
        vals = {}
        for k, spec in keys.items():
            raw = merged[t][k]
            label = f"{where}.{t}.{k}"
            if k == "kind":
                if raw not in CONTROLLERS:
                    raise ParameterError(f"{label} = {raw!r}; choose one of: {', '.join(CONTROLLERS)}")
                vals[k] = raw
            elif k == "assist_in_sync":
                if not isinstance(raw, bool):
                    raise ParameterError(f"{label} = {raw!r}: give true or false")
                vals[k] = raw
            else:
                vals[k] = _number(label, raw, *spec)
        out[t] = vals
    for key, v in overrides.items():
        t, _, k = key.partition("__")
        if t not in ASSIST_TABLES or k not in ASSIST_TABLES[t]:
            raise ParameterError(f"assist: unknown value {key!r}; give table__key, e.g. motor__torque_max")
        spec = ASSIST_TABLES[t][k]
        if spec is None:
            out[t][k] = v
        else:
            out[t][k] = _number(f"{t}.{k}", float(v), *spec)
    return out
