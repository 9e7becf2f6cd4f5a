"""Warnings for values far outside what cars and synchronizers have.

A parameter file may hold any value inside its allowed range: a study may go
beyond today's designs on purpose. A value far outside the ranges of
:data:`schema.PLAUSIBLE` (a cone diameter of metres, a car of 15 t) is
usually a wrong unit, so it is named rather than refused.
"""

from __future__ import annotations

import math

from . import schema
from .units import from_si

__all__ = ["plausibility_warnings"]


def _shown(value, f: schema.Field) -> float:
    return from_si(float(value), f.si_unit, f.display_unit) if f.display_unit else float(value)


def _text(x: float, unit: str) -> str:
    return f"{x:.6g} {unit}".rstrip()


def plausibility_warnings(params) -> list:
    """One sentence per value of a shift parameter set outside :data:`schema.PLAUSIBLE`.

    Parameters
    ----------
    params : str, path or ParameterSet
        Loaded with :func:`synchrosim.params.load_params` when not a set.

    Returns
    -------
    list of str
        Empty when every value is within what road cars and synchronizers
        have; otherwise e.g. ``synchronizer.cone_diameter = 95000 mm is far
        outside what synchronizers have (30-200 mm): check its unit``.
    """
    from .sets import load_params

    ps = load_params(params)
    out = []
    for (section, key), (lo, hi) in schema.PLAUSIBLE.items():
        f = schema.SECTIONS[section][key]
        value = getattr(getattr(ps, section), key)
        if value is None:
            continue
        what = {"vehicle": "road cars have", "gearbox": "car gearboxes have"}.get(section, "synchronizers have")
        if section in ("scenario", "design"):
            what = "car shifts have"
        unit = f.display_unit
        rng = f"{lo:g}-{hi:g} {unit}".rstrip()
        values = list(enumerate(value, 1)) if f.kind == "ratios" else [(None, value)]
        for i, v in values:
            x = _shown(v, f)
            if not math.isfinite(x) or lo <= x <= hi:
                continue
            name = f"{section}.{key}" + (f"[{i}]" if i is not None else "")
            hint = "check its unit" if unit else "check the value"
            out.append(f"{name} = {_text(x, unit)} is outside what {what} (typically {rng}): {hint}")
    syn = ps.synchronizer
    if syn.sleeve_diameter <= syn.cone_diameter:
        out.append(f"synchronizer.sleeve_diameter = {syn.sleeve_diameter * 1e3:.6g} mm is not larger than "
                   f"the cone diameter {syn.cone_diameter * 1e3:.6g} mm: the sleeve sits outside the cones")
    area = syn.area()
    if syn.friction_area_source == "geometry" and area is not None:
        lo, hi = schema.PLAUSIBLE[("synchronizer", "friction_area")]
        if not lo <= area * 1e6 <= hi:
            out.append(f"the friction area n_cones pi D_m b_w = {area * 1e6:.4g} mm^2 is outside what "
                       f"synchronizers have (typically {lo:g}-{hi:g} mm^2): check cone_width and cone_diameter")
    return out
