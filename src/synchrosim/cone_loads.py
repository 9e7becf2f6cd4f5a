"""Cone loads and temperatures of one shift: what MASTA-style synchronizer reports give beside the
thesis's mean specific power.

For a :class:`synchrosim.result.ShiftResult` with its traces:

- the mean normal pressure on a cone face, p = F / (sin alpha_c pi D_m b) with pi D_m b = A / n_cones
  (every cone carries the whole axial force), at its largest over the shift [MPa];
- the cone friction energy per friction area [J/mm^2];
- the friction power per area, tau_s |w_g - w_h| / A, at its peak [W/mm^2];
- the ring's bulk temperature at the shift's end, from the oil's temperature (the ring node of
  :mod:`synchrosim.physics.heat`; the thermal file's values) [degC];
- the peak surface temperature: the bulk temperature plus the flash temperature of the ring's surface
  under its share of the friction flux (Duhamel's integral, :func:`synchrosim.physics.thermal.
  flash_temperature_rise`, with the ring's material properties) [degC].
"""

from __future__ import annotations

import numpy as np

from .errors import ParameterError

__all__ = ["shift_loads", "shift_load_traces", "friction_power", "ring_share_of", "thermal_for", "LOAD_KEYS"]

#: The keys :func:`shift_loads` returns, with their units in the names.
LOAD_KEYS = ("max_cone_pressure_mpa", "friction_energy_per_area_j_mm2", "peak_friction_power_w_mm2",
             "ring_temperature_end_c", "peak_surface_temperature_c")


def thermal_for(material=None, thermal=None) -> dict:
    """The heat model's values (``thermal``, default the thermal file's) with the ring's surface material
    replaced by ``material``'s lining (a :class:`synchrosim.params.materials.Material`, a preset's name or
    a file): its conductivity, density and specific heat set the heat's split and the flash temperature.
    The ring's heat capacity (its body's mass and specific heat) stays the thermal file's."""
    from .params.phase_sets import load_thermal

    th = dict(load_thermal() if thermal is None else thermal)
    if material is None:
        return th
    from .params.materials import load_material

    material = load_material(material)
    pairs = (("ring_conductivity", "conductivity"), ("ring_density", "density"), ("ring_specific_heat", "specific_heat"))
    given = [f for _, f in pairs if getattr(material, f) is not None]
    if given and len(given) < 3:
        missing = [f for _, f in pairs if getattr(material, f) is None]
        raise ParameterError(f"material {material.name!r}: its lining gives {', '.join(given)} but not "
                             f"{', '.join(missing)}; the effusivity sqrt(k rho c) needs all three of one material "
                             f"(or none: the thermal file's ring then stands)")
    for key, field in pairs:
        value = getattr(material, field)
        if value is not None:
            th[key] = float(value)
    th["surface_material"] = material.name
    return th


def friction_power(result) -> tuple:
    """(force [N], power [W]) at a shift's trace points: the fork force and the cone friction power
    tau_s |w_g - w_h|, tau_s by Eqs. 3-4 at that force with the shift's mu (the friction law's at each
    point when it is not constant), cone diameter and cones."""
    from .physics import synchronization_torque_per_force

    if result.time is None:
        raise ValueError("the cone loads need the shift's traces: simulate with traces=True")
    syn = result.params.synchronizer
    inp = result.inputs
    t = np.asarray(result.time, dtype=float)
    force = (np.full(t.shape, float(inp["fork_force_n"])) if result.fork_force is None
             else np.asarray(result.fork_force, dtype=float))
    n_cones = int(inp.get("n_cones", syn.n_cones))
    radius = float(inp.get("cone_diameter_mm", syn.cone_diameter * 1e3)) * 1e-3 / 2.0
    # the law's mu at each point, else the scenario's (the same operations as always: the same bits)
    mu = float(inp["mu_cone"]) if result.mu_trace is None else np.asarray(result.mu_trace, dtype=float)
    per_force = synchronization_torque_per_force(mu, radius, syn.cone_angle, n_cones, syn.generatrix_half_length)
    per_force = float(per_force) if result.mu_trace is None else np.asarray(per_force, dtype=float)
    return force, per_force * force * np.abs(np.asarray(result.omega_gear) - np.asarray(result.omega_hub))


def ring_share_of(thermal) -> float:
    """The ring's share of the friction heat for the heat model's values (``load_thermal``'s dict):
    Blok's effusivity partition of the ring's surface material against the gear cone's."""
    from .physics.heat import effusivity, ring_share

    th = thermal
    return float(ring_share(effusivity(th["ring_conductivity"], th["ring_density"], th["ring_specific_heat"]),
                            effusivity(th["cone_conductivity"], th["cone_density"], th["cone_specific_heat"])))


def shift_load_traces(result, thermal=None) -> dict:
    """The shift's loads over time, at its trace points: ``time_s``, ``friction_power_w_mm2``,
    ``ring_bulk_temperature_c``, ``ring_surface_temperature_c`` (bulk plus flash), plus ``force_n``,
    ``area_m2``, ``n_cones`` and the thermal values used (``thermal``). Without a friction area the per-area
    power and the surface temperature are None (the bulk needs none). ``result`` needs its traces."""
    from .physics.heat import node_history
    from .physics.thermal import flash_temperature_rise

    t = np.asarray(result.time, dtype=float) if result.time is not None else None
    force, power = friction_power(result)
    area = None if result.friction_area_mm2 is None else result.friction_area_mm2 * 1e-6
    n_cones = int(result.inputs.get("n_cones", result.params.synchronizer.n_cones))
    th = thermal_for(None, thermal)
    eta = ring_share_of(th)
    bulk, _, _ = node_history(t, power, eta, th["ring_capacity"], th["ring_cooling"], 0.0)
    oil = th["oil_temperature"]
    out = {"time_s": t, "friction_power_w_mm2": None, "ring_bulk_temperature_c": oil + bulk,
           "ring_surface_temperature_c": None, "force_n": force, "area_m2": area, "n_cones": n_cones,
           "ring_share": eta, "thermal": th}
    if area is None:
        return out                      # the bulk needs no area; the per-area values and the flash do
    flash = (flash_temperature_rise(t, eta * power / area, t, th["ring_conductivity"], th["ring_density"],
                                    th["ring_specific_heat"]) if t.size > 1 else np.zeros(t.shape))
    out["friction_power_w_mm2"] = power / (area * 1e6)
    out["ring_surface_temperature_c"] = oil + bulk + flash
    return out


def shift_loads(result, thermal=None) -> dict:
    """The cone loads and temperatures of a shift (see the module docstring); without a friction area only
    the ring's bulk temperature (the rest None). ``result`` needs its traces (``simulate_shift(traces=True)``)."""
    tr = shift_load_traces(result, thermal)
    if tr["area_m2"] is None:
        return {**dict.fromkeys(LOAD_KEYS), "ring_temperature_end_c": float(tr["ring_bulk_temperature_c"][-1])}
    syn = result.params.synchronizer
    face = tr["area_m2"] / tr["n_cones"]                      # pi D_m b of one cone
    pressure = float(np.max(tr["force_n"])) / (np.sin(syn.cone_angle) * face)
    return {
        "max_cone_pressure_mpa": float(pressure) / 1e6,
        "friction_energy_per_area_j_mm2": float(result.energies.cone_friction_energy) / (tr["area_m2"] * 1e6),
        "peak_friction_power_w_mm2": float(np.max(tr["friction_power_w_mm2"])),
        "ring_temperature_end_c": float(tr["ring_bulk_temperature_c"][-1]),
        "peak_surface_temperature_c": float(np.max(tr["ring_surface_temperature_c"])),
    }


def batch_loads(cols, results, params, *, table=None, material=None, power_start=None,
                ring_temperature_end=None, area=None, sin_cone_angle=None) -> dict:
    """The cone loads of every row of a batch (:data:`LOAD_KEYS`), from its inputs ``cols`` (the
    scenario's columns in their display units, arrays of the batch's length) and its ``results``
    (:func:`synchrosim.api.solve_arrays`'s columns), without traces:

    - ``max_cone_pressure_mpa``: F_max / (sin alpha_c A / n_cones), F_max the row's force (a table's
      largest, scaled) — exact;
    - ``friction_energy_per_area_j_mm2``: the cone friction energy over A — exact;
    - ``peak_friction_power_w_mm2``: a step's power at t = 0 (the gap closes monotonically under a
      constant torque, so that is its peak; under a friction law, the power at t = 0 the solver gives,
      a lower bound if mu rises as the speeds meet); NaN for a ramp or a table, whose peak lies inside
      the run;
    - ``ring_temperature_end_c``: under a friction law the solver's bulk temperature (exact); otherwise
      the ring node (:func:`synchrosim.physics.heat.node_step`) under the straight-line power with the
      step's start value and the run's exact energy;
    - ``peak_surface_temperature_c``: that straight line's bulk temperature plus its flash temperature at
      the flash's peak (Duhamel's integral of a linear flux in closed form; the peak of the sum lies
      slightly later). NaN for a ramp or a table.

    Rows that are invalid or not synced get the values their run supports (NaN where none).

    ``area`` [m^2] and ``sin_cone_angle`` (arrays of the batch's length) give each row its own friction
    area and cone angle instead of the parameter set's (the optimizer's designs)."""
    from .model import shift_coefficients
    from .physics.heat import node_step
    from .status import INVALID
    from .physics.thermal import flash_temperature_constant_flux
    from . import scenario

    si = scenario.to_si({k: np.asarray(v, dtype=float) for k, v in cols.items()})
    n = len(results["t_sync_s"])
    syn = params.synchronizer
    n_cones = np.asarray(si["n_cones"], dtype=float)
    if area is None:
        area = syn.area(si["n_cones"], si["cone_diameter"])
    nan = np.full(n, np.nan)
    if area is None:
        out = {k: nan.copy() for k in LOAD_KEYS}
        return out
    area = np.broadcast_to(np.asarray(area, dtype=float), (n,))
    force = np.asarray(si["fork_force"], dtype=float)
    rise = np.asarray(si.get("force_rise_s", np.zeros(n)), dtype=float)
    if table is not None:
        fmax = float(np.max(table.forces)) * (force if table.scaled else 1.0)
        step = np.zeros(n, dtype=bool)
    else:
        fmax = force
        step = rise == 0.0
    fmax = np.broadcast_to(np.asarray(fmax, dtype=float), (n,))
    sin_a = np.sin(syn.cone_angle) if sin_cone_angle is None else np.asarray(sin_cone_angle, dtype=float)
    pressure = fmax / (sin_a * area / n_cones)
    energy = np.asarray(results["cone_friction_energy_j"], dtype=float)
    t_end = np.asarray(results["t_end_s"], dtype=float)
    th = thermal_for(material)
    eta = ring_share_of(th)
    bad = np.asarray(results["status"]) == INVALID
    if power_start is None:
        # invalid rows take the parameter set's scenario, as the solver does (their loads are NaN below)
        d = scenario.defaults_si(params)
        safe = {k: np.where(bad, d[k], v) if k in d else v for k, v in si.items()}
        c = shift_coefficients(params, safe["shift_from"], safe["shift_to"], safe["engine_speed"],
                               safe["speed_deficit"], safe["mu_cone"], safe["cone_diameter"], safe["n_cones"])
        power_start = np.abs(np.asarray(c.sync_torque_per_force, dtype=float) * force * np.asarray(c.gap0))
    p0 = np.where(step, np.asarray(power_start, dtype=float), np.nan)
    with np.errstate(all="ignore"):
        # the straight line from p0 with the run's energy: p1 = 2 E / t - p0
        p1 = np.where(t_end > 0, 2.0 * energy / t_end - p0, 0.0)
        bulk_end = node_step(0.0, t_end, p0, p1, eta, th["ring_capacity"], th["ring_cooling"])
        # the flash of the linear flux q(t) = q0 + (q1 - q0) t / T: (2 / e sqrt(pi)) sqrt(t) (q0 + (2/3)(q1 - q0) t / T)
        q0, q1 = eta * p0 / area, eta * p1 / area
        b = (2.0 / 3.0) * (q1 - q0) / np.where(t_end > 0, t_end, np.nan)
        t_star = np.where(b < 0, np.minimum(-q0 / (3.0 * b), t_end), t_end)
        flash = flash_temperature_constant_flux(q0 + b * t_star, t_star, th["ring_conductivity"], th["ring_density"],
                                                th["ring_specific_heat"])
        p_star = p0 + (p1 - p0) * t_star / np.where(t_end > 0, t_end, np.nan)
        bulk_star = node_step(0.0, t_star, p0, p_star, eta, th["ring_capacity"], th["ring_cooling"])
    oil = th["oil_temperature"]
    ring_end = oil + bulk_end
    if ring_temperature_end is not None:
        ring_end = np.asarray(ring_temperature_end, dtype=float)
    else:
        # a ramp or a table: the bulk takes the energy whatever its history (cooling over the run ignored)
        ring_end = np.where(step, ring_end, oil + eta * energy / th["ring_capacity"])
    if bad.any():
        pressure, energy, p0, ring_end, flash = (np.where(bad, np.nan, x) for x in (pressure, energy, p0, ring_end,
                                                                                     flash))
    return {
        "max_cone_pressure_mpa": pressure / 1e6,
        "friction_energy_per_area_j_mm2": energy / (area * 1e6),
        "peak_friction_power_w_mm2": p0 / (area * 1e6),
        "ring_temperature_end_c": ring_end,
        "peak_surface_temperature_c": np.where(step, oil + bulk_star + flash, np.nan),
    }
