"""A readable listing of a parameter set, every value in its display unit."""

from __future__ import annotations


from . import schema
from .sets import load_lathe, load_params
from .units import from_si

__all__ = ["describe", "nomenclature_markdown"]


def _show(value, f: schema.Field) -> str:
    if value is None:
        return "(not given)"
    if f.kind in ("choice", "ratios", "pairs", "int"):
        return str(list(value) if isinstance(value, tuple) else value)
    shown = from_si(value, f.si_unit, f.display_unit) if f.display_unit else value
    return f"{shown:.6g} {f.display_unit}".rstrip()


def _row(key, value, doc) -> str:
    return f"  {key:<31} {value:<26} {doc}" if len(value) <= 26 else f"  {key:<31} {value}\n  {'':<31} {'':<26} {doc}"


def describe(source=None) -> str:
    """Text listing of a parameter set (section, key, value with unit, meaning).

    Shift sets and lathe-rig sets (``antonini2016_lathe``) are both listed.
    """
    from .sets import parameter_set_kind

    if parameter_set_kind(source) == "lathe":
        lathe = load_lathe(source)
        lines = [f"parameter set: {lathe.name} (lathe test rig)"]
        lines += [f"{k}: {lathe.source[k]}" for k in ("title", "citation") if k in lathe.source]
        objs = {"rig": {"spindle_diameter": lathe.spindle_diameter, "sensor_ratio": lathe.sensor_ratio},
                "rig_low": lathe.configurations["low"], "rig_high": lathe.configurations["high"],
                "synchronizer_1": lathe.synchronizers[1], "synchronizer_2": lathe.synchronizers[2]}
        sections = schema.LATHE_SECTIONS
        friction = None
    else:
        ps = load_params(source)
        lines = [f"parameter set: {ps.name}"]
        lines += [f"{k}: {ps.source[k]}" for k in ("title", "citation") if k in ps.source]
        objs = {sec: getattr(ps, sec) for sec in schema.SECTIONS}
        sections = schema.SECTIONS
        friction = ps.friction
    for section, fields in sections.items():
        obj = objs[section]
        lines.append(f"\n[{section}]")
        for key, f in fields.items():
            value = obj[key] if isinstance(obj, dict) else getattr(obj, key)
            shown = _show(value, f)
            if key == "friction_area" and value is None and hasattr(obj, "area") and obj.area() is not None:
                shown = f"{obj.area() * 1e6:.6g} mm^2 (from the geometry)"
            lines.append(_row(key, shown, f.doc))
    if friction is not None:
        from .friction_laws import LAW_FIELDS

        lines.append("\n[friction]")
        lines.append(_row("law", friction.law, "the cone's friction law (docs/friction.md)"))
        for k, v in friction.to_dict().items():
            if k == "law":
                continue
            name = next((n for n in LAW_FIELDS if k == n or k.startswith(n + "_")), k)
            lines.append(_row(k, f"{v:g}" if isinstance(v, float) else str(v),
                              LAW_FIELDS[name].doc if name in LAW_FIELDS else "a parameter of the law"))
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


