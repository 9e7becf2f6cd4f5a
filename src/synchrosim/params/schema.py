"""The fields of every parameter-file section: unit, allowed range, meaning.

A field's range is given in its display unit (the unit people write in the
files, e.g. mm or deg); values are stored in SI. This table is the single
source for validation, error messages and the nomenclature in the docs.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

__all__ = ["Field", "SECTIONS", "SOURCE_KEYS", "PLAUSIBLE"]


@dataclass(frozen=True)
class Field:
    """One parameter: SI unit, display unit, allowed range and description."""

    si_unit: str                 # pint unit the value is stored in ("" = dimensionless)
    display_unit: str            # unit used in files, messages and tables
    doc: str
    lo: Optional[float] = None   # range bounds in display units
    hi: Optional[float] = None
    lo_open: bool = False
    hi_open: bool = False
    kind: str = "float"          # float | int | choice | ratios | pairs
    choices: tuple = ()
    required: bool = True
    symbol: str = ""


_pos = dict(lo=0.0, lo_open=True)
_nonneg = dict(lo=0.0)

SOURCE_KEYS = ("title", "citation", "notes")

VEHICLE = {
    "mass": Field("kg", "kg", "Vehicle mass", symbol="m_car", **_pos),
    "wheel_radius": Field("m", "m", "Wheel radius", symbol="R_w", **_pos),
    "final_drive_ratio": Field("", "", "Final drive ratio, transmission output to wheels", symbol="r_FD", **_pos),
    "rolling_resistance_constant": Field("", "kg/Mg", "Rolling resistance coefficient at standstill", symbol="C_rr,0", **_nonneg),
    "rolling_resistance_slope": Field("s/m", "kg/Mg*s/m", "Change of rolling resistance coefficient with speed", symbol="C_rr,1", **_nonneg),
    "drag_area": Field("m^2", "m^2", "Air drag coefficient times frontal area", symbol="C_x A_car", **_nonneg),
    "air_density": Field("kg/m^3", "kg/m^3", "Air density", symbol="rho_air", **_pos),
    "gravity": Field("m/s^2", "m/s^2", "Gravitational acceleration", symbol="g", **_pos),
    "engine_inertia": Field("kg*m^2", "kg*m^2", "Engine inertia", symbol="J_E", **_pos),
    "engine_coulomb_drag": Field("N*m", "N*m", "Engine Coulomb (constant) drag torque", symbol="c_0", **_nonneg),
    "engine_viscous_drag": Field("N*m*s", "N*m*s", "Engine linear drag coefficient", symbol="c_1", **_nonneg),
    "engine_drag_reflection": Field("", "", "How engine drag is reflected onto the gear: 'thesis' (Table 3, c1 r w_g + c0 r) or 'consistent' (c1 r^2 w_g + c0 r)", kind="choice", choices=("thesis", "consistent")),
    "car_terms": Field("", "", "Car terms on the hub: 'published' (Table 3 as printed) or 'derived' (Eqs. 10 and 14 from the physical quantities)", kind="choice", choices=("published", "derived")),
    "car_reflected_inertia": Field("kg*m^2", "kg*m^2", "Car inertia reflected on the hub (Table 3)", symbol="J_h", **_pos),
    "car_drag_quadratic": Field("N*m*s^2", "N*m*s^2", "Quadratic car drag coefficient on the hub (Table 3)", symbol="k_2", **_nonneg),
    "car_drag_linear": Field("N*m*s", "N*m*s", "Linear car drag coefficient on the hub (Table 3)", symbol="k_1", **_nonneg),
    "car_drag_constant": Field("N*m", "N*m", "Constant car drag torque on the hub (Table 3)", symbol="k_0", **_nonneg),
    "tire_slip_wheel_torque": Field("N*m", "N*m", "Wheel torque at which the tires slip (thesis 6.1.1)", required=False, **_pos),
    "engine_idle_speed": Field("rad/s", "rpm", "Engine idle speed; the engine must stay above it until sync. ASSUMPTION: the thesis gives none, default 800 rpm (a typical petrol engine)", lo=100.0, hi=5000.0, required=False, symbol="w_idle"),
}

GEARBOX = {
    "ratios": Field("", "", "Engine-to-output ratio of each gear, 1st first", kind="ratios", symbol="r_ET"),
    "skip_shifts": Field("", "", "Non-adjacent shifts to check, as [from, to] pairs", kind="pairs", required=False),
}

SYNCHRONIZER = {
    "n_cones": Field("", "", "Number of friction cones", lo=1, hi=8, kind="int", symbol="N_c"),
    "cone_diameter": Field("m", "mm", "Mean cone diameter", symbol="2 R_c", **_pos),
    "cone_angle": Field("rad", "deg", "Cone angle from the shaft axis", lo=0.0, hi=90.0, lo_open=True, hi_open=True, symbol="alpha_c"),
    "generatrix_half_length": Field("m", "mm", "Half length of the cone generatrix (0 neglects the Eq. 3 correction)", required=False, symbol="b_c", **_nonneg),
    "sleeve_diameter": Field("m", "mm", "Mean sleeve diameter at the fork contact", symbol="2 R_s", **_pos),
    "flank_angle": Field("rad", "deg", "Sleeve spline flank angle", lo=0.0, hi=90.0, lo_open=True, hi_open=True, symbol="beta_s"),
    "mu_cone": Field("", "", "Cone friction coefficient", symbol="mu_c", **_pos),
    "mu_flank": Field("", "", "Friction coefficient between the teeth flanks", symbol="mu_s", **_nonneg),
    "mu_fork": Field("", "", "Friction coefficient between fork and sleeve", symbol="mu_f", **_nonneg),
    "cone_width": Field("m", "mm", "Width of one cone's friction surface along the generatrix; the friction area is A = n_cones pi D_m b_w", required=False, symbol="b_w", **_pos),
    "friction_area": Field("m^2", "mm^2", "Total friction area of the cones; when given it is used instead of n_cones pi D_m b_w", required=False, symbol="A", **_pos),
    "ring_stress_per_force": Field("Pa/N", "MPa/N", "Maximum ring stress per newton of fork force (FEA, Fig. 6-2)", required=False, **_pos),
    "ring_yield_strength": Field("Pa", "MPa", "Yield strength of the blocker ring", required=False, **_pos),
}

SCENARIO = {
    "shift_from": Field("", "", "Gear engaged before the shift", lo=1, kind="int"),
    "shift_to": Field("", "", "Target gear", lo=1, kind="int"),
    "engine_speed": Field("rad/s", "rpm", "Engine speed at the start of the shift", **_pos),
    "speed_deficit": Field("rad/s", "rpm", "Engine speed still to synchronize when the fork engages", **_nonneg),
    "fork_force": Field("N", "N", "Constant fork force", **_nonneg),
}

DESIGN = {
    "upshift_engine_speed": Field("rad/s", "rpm", "Engine speed at the start of an upshift in the design checks (thesis 5.2)", **_pos),
    "downshift_engine_speed": Field("rad/s", "rpm", "Engine speed at the start of a downshift in the design checks (thesis 5.2)", **_pos),
    "specific_power_literature_low": Field("W/mm^2", "W/mm^2", "Lowest specific power of the thesis's literature range (ref. [21])", **_nonneg),
    "specific_power_literature_high": Field("W/mm^2", "W/mm^2", "Highest specific power of the literature range; above it the check warns", **_pos),
    "specific_power_max": Field("W/mm^2", "W/mm^2", "Specific power above which the check fails", **_pos),
}

RIG = {
    "spindle_diameter": Field("m", "mm", "Spindle diameter the string is wound on (Appendix A)", **_pos),
    "sensor_ratio": Field("", "", "Rotary sensor to spindle diameter ratio (Appendix A)", **_pos),
}

RIG_CONFIG = {
    "inertia": Field("kg*m^2", "kg*m^2", "Spindle inertia (Table 1)", symbol="J_spdl", **_pos),
    "inertia_ci95": Field("kg*m^2", "kg*m^2", "95 % half-width of the inertia (Table 1)", required=False, **_nonneg),
    "viscous_drag": Field("N*m*s", "kg*m^2/s", "Spindle linear drag coefficient (Table 1)", symbol="D_spdl", **_nonneg),
    "viscous_drag_ci95": Field("N*m*s", "kg*m^2/s", "95 % half-width of the drag coefficient", required=False, **_nonneg),
    "coulomb_torque": Field("N*m", "N*m", "Spindle Coulomb torque (Table 1)", symbol="tau_C,spdl", **_nonneg),
    "coulomb_torque_ci95": Field("N*m", "N*m", "95 % half-width of the Coulomb torque", required=False, **_nonneg),
}

#: Sections of a shift parameter set (vehicle + gearbox + synchronizer + scenario).
SECTIONS = {
    "vehicle": VEHICLE,
    "gearbox": GEARBOX,
    "synchronizer": SYNCHRONIZER,
    "scenario": SCENARIO,
    "design": DESIGN,
}

#: Table 2 gives no flank angle: the lathe synchronizers' index torque is unknown.
LATHE_SYNCHRONIZER = {k: (replace(f, required=False) if k in ("flank_angle", "mu_flank") else f)
                      for k, f in SYNCHRONIZER.items()}

#: Sections of a lathe test-rig parameter set (thesis Tables 1 and 2).
LATHE_SECTIONS = {
    "rig": RIG,
    "rig_low": RIG_CONFIG,
    "rig_high": RIG_CONFIG,
    "synchronizer_1": LATHE_SYNCHRONIZER,
    "synchronizer_2": LATHE_SYNCHRONIZER,
}

#: Ranges of what road cars and their synchronizers have, in display units, per (section, key).
#: A value outside is not refused (a study may go there on purpose) but
#: :func:`synchrosim.params.plausibility_warnings` names it: far outside usually means a wrong unit
#: (a cone diameter of metres). Chosen wide around the thesis's values (Table 3, 5.1.2, Appendix C)
#: and common passenger-car and light-truck practice.
PLAUSIBLE = {
    ("vehicle", "mass"): (500.0, 5000.0),                    # kg: small car to light truck (thesis 1548)
    ("vehicle", "wheel_radius"): (0.2, 0.6),                 # m: 13" to 24" wheels with tires (0.365)
    ("vehicle", "final_drive_ratio"): (1.5, 8.0),            # (5.354)
    ("vehicle", "drag_area"): (0.2, 2.0),                    # m^2 (0.719)
    ("vehicle", "air_density"): (0.7, 1.5),                  # kg/m^3: high altitude to cold sea level (1.2)
    ("vehicle", "gravity"): (9.7, 9.9),                      # m/s^2 on Earth (9.81)
    ("vehicle", "engine_inertia"): (0.01, 1.0),              # kg m^2 (0.1052)
    ("vehicle", "engine_coulomb_drag"): (0.0, 200.0),        # N m (35)
    ("vehicle", "engine_idle_speed"): (500.0, 1500.0),       # rpm (assumed 800)
    ("vehicle", "tire_slip_wheel_torque"): (500.0, 20000.0),  # N m (4371)
    ("gearbox", "ratios"): (0.3, 7.0),                       # each gear (0.69 to 3.077)
    ("synchronizer", "n_cones"): (1, 4),                     # single, double, triple cone (3); 4 is rare
    ("synchronizer", "cone_diameter"): (30.0, 200.0),        # mm (84.1)
    ("synchronizer", "cone_angle"): (4.0, 15.0),             # deg (6.55)
    ("synchronizer", "cone_width"): (2.0, 25.0),             # mm (9.15)
    ("synchronizer", "generatrix_half_length"): (0.0, 15.0),  # mm (0, neglected)
    ("synchronizer", "sleeve_diameter"): (40.0, 250.0),      # mm (112.17)
    ("synchronizer", "flank_angle"): (20.0, 70.0),           # deg (40)
    ("synchronizer", "mu_cone"): (0.03, 0.3),                # brass to carbon linings (0.10)
    ("synchronizer", "mu_flank"): (0.02, 0.3),               # (0.12)
    ("synchronizer", "mu_fork"): (0.02, 0.3),                # (0.12)
    ("synchronizer", "friction_area"): (200.0, 40000.0),     # mm^2 (7250)
    ("scenario", "engine_speed"): (500.0, 12000.0),          # rpm (9000)
    ("scenario", "speed_deficit"): (0.0, 5000.0),            # rpm (500)
    ("scenario", "fork_force"): (0.0, 10000.0),              # N (1500; the ring yields at 17.8 kN)
    ("design", "upshift_engine_speed"): (500.0, 12000.0),    # rpm (9000)
    ("design", "downshift_engine_speed"): (500.0, 12000.0),  # rpm (2000)
}
