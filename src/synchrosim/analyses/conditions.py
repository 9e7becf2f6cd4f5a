"""The conditions of the design checks: the shifts ``synchrosim check`` judges (and duty cycles run), in
boundary units, with where each comes from. A module of its own so that the checks and the duty cycles
(which the ring-temperature check runs) both read them without importing each other."""

from __future__ import annotations

import math

from .. import scenario
from ..errors import check_scalar
from ..model import RPM
from ..params import load_params

__all__ = ["check_conditions", "condition", "gearbox_shifts", "design_start"]


def condition(name, value) -> float:
    """A check condition (fork_force_n [N], mu_cone [-], delta_rpm [rpm]) validated against its range in
    the scenario schema (:data:`synchrosim.scenario.INPUTS`), the range every other input path uses."""
    i = scenario.get(name)
    return check_scalar(name, value, lo=i.lo, hi=i.upper(), lo_open=i.lo_open, hi_open=i.hi_open, unit=i.unit)


def check_conditions(params=None, *, fork_force_n=None, mu_cone=None, delta_rpm=None) -> dict:
    """The conditions :func:`design_checks` uses, in boundary units, with where each comes from.

    Returns a JSON-ready dict: the engine speeds at which upshifts and
    downshifts start, the speed deficit, the fork force, mu_c, the cone
    geometry, the friction area (mm^2) and its source, and the idle speed.
    """
    params = load_params(params)
    syn, des, sc, veh = params.synchronizer, params.design, params.scenario, params.vehicle
    force = sc.fork_force if fork_force_n is None else condition("fork_force_n", fork_force_n)
    mu = syn.mu_cone if mu_cone is None else condition("mu_cone", mu_cone)
    delta = sc.speed_deficit / RPM if delta_rpm is None else condition("delta_rpm", delta_rpm)
    area = syn.area()
    idle = getattr(veh, "engine_idle_speed", None)
    return {
        "upshift_engine_rpm": des.upshift_engine_speed / RPM,
        "downshift_engine_rpm": des.downshift_engine_speed / RPM,
        "delta_rpm": delta,
        "fork_force_n": force,
        "mu_cone": mu,
        "n_cones": syn.n_cones,
        "cone_diameter_mm": syn.cone_diameter * 1e3,
        "cone_angle_deg": math.degrees(syn.cone_angle),
        "cone_width_mm": None if syn.cone_width is None else syn.cone_width * 1e3,
        "friction_area_mm2": None if area is None else area * 1e6,
        "friction_area_source": syn.friction_area_source,
        "engine_idle_rpm": None if idle is None else idle / RPM,
        "given": {"fork_force_n": "given" if fork_force_n is not None else "scenario.fork_force",
                  "mu_cone": "given" if mu_cone is not None else "synchronizer.mu_cone",
                  "delta_rpm": "given" if delta_rpm is not None else "scenario.speed_deficit"},
    }


def design_start(params, shift_from, shift_to) -> float:
    """The engine speed a shift starts from in the design checks [rad/s]: the design upshift speed for an
    upshift, the downshift speed for a downshift (``design.upshift_engine_speed`` / ``downshift_...``)."""
    des = params.design
    return des.upshift_engine_speed if shift_to > shift_from else des.downshift_engine_speed


def gearbox_shifts(params):
    """All adjacent shifts up and down, then the listed skip shifts, as (from, to)."""
    n = params.gearbox.n_gears
    shifts = [(g, g + 1) for g in range(1, n)] + [(g + 1, g) for g in range(1, n)]
    for a, b in params.gearbox.skip_shifts:
        if (a, b) not in shifts:
            shifts.append((a, b))
    return shifts
