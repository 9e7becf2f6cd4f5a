"""A readable listing of a parameter set, every value in its display unit."""

from __future__ import annotations


from . import schema
from .sets import load_params
from .units import from_si

__all__ = ["describe", "nomenclature_markdown"]


def _show(value, f: schema.Field) -> str:
    if value is None:
        return "(not given)"
    if f.kind in ("choice", "ratios", "pairs", "int"):
        return str(list(value) if isinstance(value, tuple) else value)
    shown = from_si(value, f.si_unit, f.display_unit) if f.display_unit else value
    return f"{shown:.6g} {f.display_unit}".rstrip()


def describe(source=None) -> str:
    """Text listing of a shift parameter set (section, key, value with unit, meaning)."""
    ps = load_params(source)
    lines = [f"parameter set: {ps.name}"]
    for key in ("title", "citation"):
        if key in ps.source:
            lines.append(f"{key}: {ps.source[key]}")
    for section, fields in schema.SECTIONS.items():
        obj = getattr(ps, section)
        lines.append(f"\n[{section}]")
        for key, f in fields.items():
            value = getattr(obj, key)
            lines.append(f"  {key:<30}{_show(value, f):<24}{f.doc}")
    return "\n".join(lines)


def nomenclature_markdown() -> str:
    """The nomenclature table (symbol, key, unit, meaning) for the docs."""
    rows = ["| section | key | symbol | unit in files | meaning |", "|---|---|---|---|---|"]
    seen = set()
    for section, fields in {**schema.SECTIONS, **schema.LATHE_SECTIONS}.items():
        if id(fields) in seen:      # synchronizer_2 / rig_high repeat synchronizer_1 / rig_low
            continue
        seen.add(id(fields))
        for key, f in fields.items():
            rows.append(f"| {section} | `{key}` | {f.symbol} | {f.display_unit or '-'} | {f.doc} |")
    return "\n".join(rows)


