"""Parameter sets and parameter files (TOML with units).

Built-in values come from the thesis: section 5.1.2 and Appendix C (the
synchronizer and gearbox), Table 3 (the car and engine terms), Tables 1-2
(the lathe rig).
"""

from __future__ import annotations

import dataclasses
import math
from importlib import resources
from pathlib import Path

import pytest

import synchrosim
from synchrosim import ParameterError, ParameterSet, SynchrosimError, load_lathe, load_params, simulate_shift
from synchrosim.params import builtin_sets

RPM = math.pi / 30.0
TABLE_3_HUB = (7.2028, 0.000137, 0.01045, 9.5982)  # J_h, k2, k1, k0
FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)


def write(tmp_path: Path, text: str, name: str = "user.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def load_text(tmp_path: Path, text: str, name: str = "user.toml") -> ParameterSet:
    return load_params(write(tmp_path, text, name))


BASE = 'base = "antonini2016"\n'


def builtin_text(name="antonini2016") -> str:
    return resources.files("synchrosim.params").joinpath("data", name + ".toml").read_text(encoding="utf-8")


def assert_mentions(message: str, *parts: str) -> None:
    for part in parts:
        assert part in message, f"{part!r} not in message {message!r}"


# --------------------------------------------------------------------------- built-in sets

def test_builtin_sets_listed():
    names = builtin_sets()
    assert "antonini2016" in names
    assert "antonini2016_lathe" in names


def test_default_set_is_antonini2016():
    ps = load_params()
    assert isinstance(ps, ParameterSet)
    assert ps.name == "antonini2016"
    assert load_params("antonini2016") == ps
    assert load_params(ps) is ps  # an already loaded set is returned as is
    assert "Antonini" in ps.source["citation"]


def test_default_synchronizer_values():
    syn = load_params().synchronizer
    assert syn.n_cones == 3
    assert isinstance(syn.n_cones, int)
    assert syn.cone_diameter == pytest.approx(0.0841, rel=1e-12)    # 84.1 mm
    assert syn.cone_radius == pytest.approx(0.04205, rel=1e-12)
    assert syn.cone_angle == pytest.approx(math.radians(6.55), rel=1e-12)
    assert syn.sleeve_diameter == pytest.approx(0.11217, rel=1e-12)  # 112.17 mm
    assert syn.flank_angle == pytest.approx(math.radians(40.0), rel=1e-12)
    assert syn.mu_cone == pytest.approx(0.10)
    assert syn.mu_flank == pytest.approx(0.12)
    assert syn.mu_fork == pytest.approx(0.12)
    assert syn.generatrix_half_length == 0.0
    # 7250 mm^2 (SEED_NOTES 6) from the geometry: b_w = 7250 / (3 pi 84.1) mm
    assert syn.friction_area is None and syn.friction_area_source == "geometry"
    assert syn.cone_width == pytest.approx(7250.0 / (3 * math.pi * 84.1) * 1e-3, rel=1e-11)
    assert syn.area() == pytest.approx(7250e-6, rel=1e-12)


def test_default_vehicle_gearbox_scenario_values():
    ps = load_params()
    veh, gb, sc = ps.vehicle, ps.gearbox, ps.scenario
    assert gb.ratios == (3.077, 2.185, 1.626, 1.286, 1.028, 0.839, 0.69)  # Appendix C
    assert gb.n_gears == 7
    assert gb.ratio(1) == 3.077 and gb.ratio(7) == 0.69
    assert veh.engine_inertia == pytest.approx(0.1052)      # Table 3: J_g = 0.1052 r^2
    assert veh.engine_viscous_drag == pytest.approx(0.1526)
    assert veh.engine_coulomb_drag == pytest.approx(35.0141)
    assert (veh.car_reflected_inertia, veh.car_drag_quadratic, veh.car_drag_linear,
            veh.car_drag_constant) == pytest.approx(TABLE_3_HUB, rel=1e-12)
    assert veh.engine_drag_reflection == "thesis"
    assert veh.car_terms == "published"
    assert veh.hub_terms() == pytest.approx(TABLE_3_HUB, rel=1e-12)
    assert veh.rolling_resistance_constant == pytest.approx(9.266e-3, rel=1e-12)  # 9.266 kg/Mg
    assert (sc.shift_from, sc.shift_to) == (1, 2)                              # Fig. 5-4
    assert sc.engine_speed == pytest.approx(9000 * RPM, rel=1e-12)
    assert sc.speed_deficit == pytest.approx(500 * RPM, rel=1e-12)
    assert sc.fork_force == pytest.approx(1500.0)


def test_defaults_drive_simulate_shift():
    # simulate_shift() with no scenario arguments is the Fig. 5-4 case of the set
    r = simulate_shift(traces=False)
    assert r.inputs == {"shift_from": 1, "shift_to": 2, "engine_rpm": pytest.approx(9000.0),
                        "delta_rpm": pytest.approx(500.0), "fork_force_n": 1500.0, "mu_cone": 0.1,
                        "cone_diameter_mm": pytest.approx(84.1), "n_cones": 3}
    assert r.t_sync == pytest.approx(0.0336495, rel=1e-6)


def test_lathe_table_1():
    lathe = load_lathe()
    assert lathe.name == "antonini2016_lathe"
    low, high = lathe.configurations["low"], lathe.configurations["high"]
    assert (low.inertia, low.viscous_drag, low.coulomb_torque) == pytest.approx((0.0429, 0.026, 0.18))
    assert (low.inertia_ci95, low.viscous_drag_ci95, low.coulomb_torque_ci95) == pytest.approx(
        (0.0002, 0.002, 0.01))
    assert (high.inertia, high.viscous_drag, high.coulomb_torque) == pytest.approx((0.0895, 0.220, 2.07))
    assert (high.inertia_ci95, high.viscous_drag_ci95, high.coulomb_torque_ci95) == pytest.approx(
        (0.0184, 0.003, 0.06))
    assert lathe.spindle_diameter == pytest.approx(0.16002)
    assert lathe.sensor_ratio == pytest.approx(0.3429)


@pytest.mark.parametrize("number, cone_mm, sleeve_mm", [(1, 49.1, 71.0), (2, 43.4, 65.0)])
def test_lathe_table_2(number, cone_mm, sleeve_mm):
    syn = load_lathe().synchronizers[number]
    assert syn.cone_diameter == pytest.approx(cone_mm * 1e-3, rel=1e-12)
    assert syn.cone_angle == pytest.approx(math.radians(6.7), rel=1e-12)
    assert syn.mu_cone == pytest.approx(0.13)
    assert syn.n_cones == 1
    assert syn.sleeve_diameter == pytest.approx(sleeve_mm * 1e-3, rel=1e-12)
    assert syn.mu_flank == pytest.approx(0.12)
    assert syn.flank_angle is None  # Table 2 gives none


# --------------------------------------------------------------------------- frozen, replace

def test_parameter_set_is_frozen():
    ps = load_params()
    with pytest.raises(dataclasses.FrozenInstanceError):
        ps.name = "mine"
    with pytest.raises(dataclasses.FrozenInstanceError):
        ps.synchronizer.mu_cone = 0.2
    with pytest.raises(dataclasses.FrozenInstanceError):
        ps.vehicle.engine_inertia = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        ps.scenario.fork_force = 1.0
    with pytest.raises(TypeError):
        ps.gearbox.ratios[0] = 1.0  # a tuple
    assert load_params().synchronizer.mu_cone == 0.1


def test_replace_makes_a_changed_copy():
    ps = load_params()
    q = ps.replace(synchronizer={"mu_cone": 0.12})
    assert q is not ps
    assert isinstance(q, ParameterSet)
    assert q.synchronizer.mu_cone == 0.12
    assert ps.synchronizer.mu_cone == 0.1          # the original is untouched
    assert load_params().synchronizer.mu_cone == 0.1  # and so is the cached built-in
    assert q.synchronizer.cone_diameter == ps.synchronizer.cone_diameter
    assert q.vehicle == ps.vehicle and q.gearbox == ps.gearbox and q.scenario == ps.scenario
    # the copy is used by the simulation: more friction, faster sync
    t_q = simulate_shift(**FIG_5_4, params=q, traces=False).t_sync
    t_p = simulate_shift(**FIG_5_4, params=ps, traces=False).t_sync
    assert t_q < t_p


def test_replace_whole_section():
    ps = load_params()
    syn = dataclasses.replace(ps.synchronizer, n_cones=1)
    q = ps.replace(synchronizer=syn)
    assert q.synchronizer is syn
    assert ps.synchronizer.n_cones == 3


@pytest.mark.parametrize("section, change, key", [
    ("synchronizer", {"cone_angle": 0.0}, "cone_angle"),
    ("synchronizer", {"cone_angle": math.radians(95)}, "cone_angle"),
    ("synchronizer", {"mu_fork": -0.1}, "mu_fork"),
    ("vehicle", {"engine_inertia": -1.0}, "engine_inertia"),
])
def test_replace_with_bad_value_is_reported(section, change, key):
    # A set changed in code must be checked like a file: a clear error naming the key,
    # not a division by zero, a numba SystemError or a silent wrong answer.
    with pytest.raises(SynchrosimError) as e:
        q = load_params().replace(**{section: change})
        simulate_shift(**FIG_5_4, params=q, traces=False)
    assert key in str(e.value)


# --------------------------------------------------------------------------- model options

def test_derived_car_terms_match_table_3():
    ps = load_params().replace(vehicle={"car_terms": "derived"})
    derived = ps.vehicle.hub_terms()
    assert derived == pytest.approx(TABLE_3_HUB, rel=1e-3)
    assert derived != pytest.approx(TABLE_3_HUB, rel=1e-9)  # computed, not copied


def test_derived_car_terms_from_a_file(tmp_path):
    ps = load_text(tmp_path, BASE + '[vehicle]\ncar_terms = "derived"\n')
    assert ps.vehicle.car_terms == "derived"
    assert ps.vehicle.hub_terms() == pytest.approx(TABLE_3_HUB, rel=1e-3)
    t = simulate_shift(**FIG_5_4, params=ps, traces=False).t_sync
    assert t == pytest.approx(0.0336495, rel=1e-3)


def test_consistent_engine_drag_reflection_changes_result(tmp_path):
    thesis = simulate_shift(**FIG_5_4, traces=False)
    ps = load_text(tmp_path, BASE + '[vehicle]\nengine_drag_reflection = "consistent"\n')
    assert ps.vehicle.engine_drag_reflection == "consistent"
    consistent = simulate_shift(**FIG_5_4, params=ps, traces=False)
    assert consistent.status == thesis.status == "synced"
    assert abs(consistent.t_sync - thesis.t_sync) > 1e-3 * thesis.t_sync
    via_replace = simulate_shift(**FIG_5_4, traces=False,
                                 params=load_params().replace(vehicle={"engine_drag_reflection": "consistent"}))
    assert via_replace.t_sync == pytest.approx(consistent.t_sync, rel=1e-12)


# --------------------------------------------------------------------------- user files

def test_user_file_overrides_base(tmp_path):
    ps = load_text(tmp_path, BASE + '[synchronizer]\ncone_angle = "10 deg"\nmu_cone = 0.12\n', "mine.toml")
    base = load_params()
    assert ps.name == "mine"
    assert ps.synchronizer.cone_angle == pytest.approx(math.radians(10.0), rel=1e-12)
    assert ps.synchronizer.mu_cone == 0.12
    # everything else comes from the base
    assert ps.synchronizer.cone_diameter == base.synchronizer.cone_diameter
    assert ps.synchronizer.n_cones == 3
    assert ps.vehicle == base.vehicle and ps.gearbox == base.gearbox and ps.scenario == base.scenario
    # the base set is not changed by loading an override
    assert load_params().synchronizer.cone_angle == pytest.approx(math.radians(6.55))


def test_user_file_as_string_path(tmp_path):
    p = write(tmp_path, BASE + '[synchronizer]\nn_cones = 2\n')
    assert load_params(str(p)).synchronizer.n_cones == 2
    assert load_params(p).synchronizer.n_cones == 2


def test_relative_path_without_toml_suffix(tmp_path, monkeypatch):
    # `synchrosim shift --params myparams.cfg` in the file's folder: an existing file is a file,
    # not the name of a built-in set
    write(tmp_path, BASE + '[synchronizer]\nn_cones = 2\n', "myparams.cfg")
    monkeypatch.chdir(tmp_path)
    assert load_params("myparams.cfg").synchronizer.n_cones == 2


def test_relative_toml_path(tmp_path, monkeypatch):
    write(tmp_path, BASE + '[synchronizer]\nn_cones = 2\n', "mine.toml")
    monkeypatch.chdir(tmp_path)
    assert load_params("mine.toml").synchronizer.n_cones == 2


def test_base_chain_of_user_files(tmp_path):
    write(tmp_path, BASE + '[synchronizer]\nmu_cone = 0.12\nn_cones = 2\n', "parent.toml")
    child = write(tmp_path, f'base = "{tmp_path / "parent.toml"}"\n[synchronizer]\nn_cones = 1\n', "child.toml")
    ps = load_params(child)
    assert ps.synchronizer.mu_cone == 0.12
    assert ps.synchronizer.n_cones == 1


def test_relative_base_is_resolved_next_to_the_file(tmp_path, monkeypatch):
    folder = tmp_path / "configs"
    folder.mkdir()
    write(folder, BASE + '[synchronizer]\nmu_cone = 0.12\n', "parent.toml")
    child = write(folder, 'base = "parent.toml"\n[synchronizer]\nn_cones = 2\n', "child.toml")
    monkeypatch.chdir(tmp_path)  # not the folder of the files
    ps = load_params(child)
    assert ps.synchronizer.mu_cone == 0.12
    assert ps.synchronizer.n_cones == 2


def test_base_loop_is_an_error(tmp_path):
    p = tmp_path / "loop.toml"
    p.write_text(f'base = "{p}"\n', encoding="utf-8")
    with pytest.raises(ParameterError) as e:
        load_params(p)
    assert "base" in str(e.value)


def test_complete_file_without_base(tmp_path):
    ps = load_text(tmp_path, builtin_text(), "copy.toml")
    assert ps.name == "copy"
    assert ps == dataclasses.replace(load_params(), name="copy")


@pytest.mark.parametrize("text, expected", [
    ('cone_diameter = "84.1 mm"', 0.0841),
    ('cone_diameter = "8.41 cm"', 0.0841),
    ('cone_diameter = "0.0841 m"', 0.0841),
    ('cone_diameter = "84100 um"', 0.0841),
    ('cone_angle = "6.55 deg"', math.radians(6.55)),
    ('cone_angle = "0.2 rad"', 0.2),
    ('friction_area = "72.5 cm^2"', 7250e-6),
    ('ring_yield_strength = "0.4 GPa"', 400e6),
])
def test_units_are_converted_to_si(tmp_path, text, expected):
    ps = load_text(tmp_path, BASE + "[synchronizer]\n" + text + "\n")
    key = text.split("=")[0].strip()
    assert getattr(ps.synchronizer, key) == pytest.approx(expected, rel=1e-9)


def test_scenario_units(tmp_path):
    ps = load_text(tmp_path, BASE + '[scenario]\nengine_speed = "6000 rpm"\nspeed_deficit = "300 rpm"\n'
                                    'fork_force = "1.2 kN"\n')
    assert ps.scenario.engine_speed == pytest.approx(6000 * RPM)
    assert ps.scenario.speed_deficit == pytest.approx(300 * RPM)
    assert ps.scenario.fork_force == pytest.approx(1200.0)


def test_zero_fork_force_in_file_is_valid(tmp_path):
    assert load_text(tmp_path, BASE + '[scenario]\nfork_force = "0 N"\n').scenario.fork_force == 0.0


# --------------------------------------------------------------------------- bad files

def _error(tmp_path, text, name="user.toml") -> str:
    with pytest.raises(ParameterError) as e:
        load_text(tmp_path, text, name)
    return str(e.value)


@pytest.mark.parametrize("section, line, parts", [
    ("synchronizer", 'cone_angle = "95 deg"', ("synchronizer.cone_angle", "95 deg", "(0, 90) deg")),
    ("synchronizer", 'cone_angle = "90 deg"', ("cone_angle", "90 deg", "(0, 90) deg")),
    ("synchronizer", 'cone_angle = "0 deg"', ("cone_angle", "0 deg", "(0, 90) deg")),
    ("synchronizer", 'cone_angle = "-5 deg"', ("cone_angle", "-5 deg", "(0, 90) deg")),
    ("synchronizer", 'mu_cone = 0', ("synchronizer.mu_cone", "0", "> 0")),
    ("synchronizer", 'mu_cone = -0.1', ("synchronizer.mu_cone", "-0.1", "> 0")),
    ("synchronizer", 'mu_cone = nan', ("synchronizer.mu_cone", "nan", "> 0")),
    ("synchronizer", 'cone_diameter = "0 mm"', ("synchronizer.cone_diameter", "0 mm", "> 0 mm")),
    ("synchronizer", 'cone_diameter = "-84.1 mm"', ("cone_diameter", "-84.1 mm", "> 0 mm")),
    ("synchronizer", 'cone_diameter = "nan mm"', ("cone_diameter", "nan", "> 0 mm")),
    ("synchronizer", 'sleeve_diameter = 0', ("sleeve_diameter", "0", "> 0 mm")),
    ("synchronizer", 'n_cones = 0', ("synchronizer.n_cones", "0", "[1, 8]")),
    ("synchronizer", 'n_cones = 9', ("synchronizer.n_cones", "9", "[1, 8]")),
    ("synchronizer", 'n_cones = 2.5', ("synchronizer.n_cones", "2.5", "whole number")),
    ("synchronizer", 'flank_angle = "90 deg"', ("flank_angle", "90 deg", "(0, 90) deg")),
    ("vehicle", 'engine_inertia = "0 kg*m^2"', ("vehicle.engine_inertia", "0 kg*m^2", "> 0 kg*m^2")),
    ("vehicle", 'engine_inertia = "-0.1 kg*m^2"', ("vehicle.engine_inertia", "-0.1", "> 0 kg*m^2")),
    ("vehicle", 'car_reflected_inertia = 0', ("vehicle.car_reflected_inertia", "0", "> 0 kg*m^2")),
    ("vehicle", 'mass = "-1548 kg"', ("vehicle.mass", "-1548 kg", "> 0 kg")),
    ("vehicle", 'engine_coulomb_drag = "-1 N*m"', ("engine_coulomb_drag", "-1 N*m", ">= 0 N*m")),
    ("scenario", 'fork_force = "-5 N"', ("scenario.fork_force", "-5 N", ">= 0 N")),
    ("scenario", 'shift_from = 9', ("scenario.shift_from", "9", "[1, 7]")),
    ("scenario", 'shift_to = 0', ("scenario.shift_to", "0")),
    ("scenario", 'shift_to = 1', ("shift_from", "shift_to", "1")),
])
def test_value_out_of_range(tmp_path, section, line, parts):
    assert_mentions(_error(tmp_path, f"{BASE}[{section}]\n{line}\n"), *parts)


def test_bare_number_out_of_range_is_shown_in_the_unit_of_the_range(tmp_path):
    # cone_angle = 2.0 was read as 2 rad = 114.6 deg; a bare number for an angle is now refused (issue 8)
    msg = _error(tmp_path, BASE + "[synchronizer]\ncone_angle = 2.0\n")
    assert_mentions(msg, "cone_angle", "2.0", "no unit", '"2.0 deg"')


@pytest.mark.parametrize("line, parts", [
    ('cone_diameter = "84.1 kg"', ("synchronizer.cone_diameter", "84.1 kg", "'kg'")),
    ('cone_diameter = "84.1 s"', ("synchronizer.cone_diameter", "'s'")),
    ('cone_angle = "6.55 mm"', ("synchronizer.cone_angle", "'mm'")),
    ('mu_cone = "0.1 N"', ("synchronizer.mu_cone", "'N'")),
])
def test_wrong_unit_dimension(tmp_path, line, parts):
    assert_mentions(_error(tmp_path, BASE + "[synchronizer]\n" + line + "\n"), *parts)


def test_wrong_unit_dimension_engine_speed(tmp_path):
    msg = _error(tmp_path, BASE + '[scenario]\nengine_speed = "9000 rad"\n')
    assert_mentions(msg, "scenario.engine_speed", "9000 rad", "rad/s")


def test_unknown_unit(tmp_path):
    msg = _error(tmp_path, BASE + '[synchronizer]\ncone_diameter = "84.1 furlongz"\n')
    assert_mentions(msg, "synchronizer.cone_diameter", "furlongz", "unknown unit")


@pytest.mark.parametrize("line, parts", [
    ('cone_diameter = "abc mm"', ("synchronizer.cone_diameter", "'abc mm'")),
    ('mu_cone = "abc"', ("synchronizer.mu_cone", "'abc'")),
    ('mu_cone = true', ("synchronizer.mu_cone", "True")),
    ('mu_cone = [0.1]', ("synchronizer.mu_cone", "[0.1]")),
])
def test_not_a_number(tmp_path, line, parts):
    assert_mentions(_error(tmp_path, BASE + "[synchronizer]\n" + line + "\n"), *parts)


@pytest.mark.parametrize("section, typo, suggestion", [
    ("synchronizer", "cone_diamter", "cone_diameter"),
    ("synchronizer", "mu_cones", "mu_cone"),
    ("vehicle", "engine_inertai", "engine_inertia"),
    ("scenario", "fork_forc", "fork_force"),
])
def test_unknown_key_names_nearest_valid_key(tmp_path, section, typo, suggestion):
    msg = _error(tmp_path, f'{BASE}[{section}]\n{typo} = 1\n')
    assert_mentions(msg, typo, f"did you mean '{suggestion}'")


def test_unknown_key_without_close_match_lists_valid_keys(tmp_path):
    msg = _error(tmp_path, BASE + "[scenario]\nxyzzy = 1\n")
    assert_mentions(msg, "xyzzy", "fork_force", "shift_from")


def test_unknown_section(tmp_path):
    msg = _error(tmp_path, BASE + "[synchronizr]\nmu_cone = 0.1\n")
    assert_mentions(msg, "synchronizr", "did you mean 'synchronizer'")


def test_unknown_source_key(tmp_path):
    msg = _error(tmp_path, BASE + '[source]\ntitl = "mine"\n')
    assert_mentions(msg, "titl", "did you mean 'title'")


def test_unknown_base(tmp_path):
    msg = _error(tmp_path, 'base = "antonini2017"\n')
    assert_mentions(msg, "antonini2017", "did you mean 'antonini2016'")


def test_bad_choice(tmp_path):
    msg = _error(tmp_path, BASE + '[vehicle]\nengine_drag_reflection = "weird"\n')
    assert_mentions(msg, "vehicle.engine_drag_reflection", "'weird'", "thesis", "consistent")


def test_missing_required_key_without_base(tmp_path):
    text = "\n".join(line for line in builtin_text().splitlines() if not line.startswith("mu_cone"))
    msg = _error(tmp_path, text)
    assert_mentions(msg, "synchronizer", "missing", "mu_cone")


def test_missing_section_without_base(tmp_path):
    msg = _error(tmp_path, "[synchronizer]\nmu_cone = 0.1\n")
    assert_mentions(msg, "missing", "vehicle")


def test_empty_file_without_base_is_an_error(tmp_path):
    assert "missing" in _error(tmp_path, "")


def test_optional_key_may_be_missing(tmp_path):
    text = "\n".join(line for line in builtin_text().splitlines()
                     if not line.startswith(("friction_area", "cone_width", "ring_", "tire_slip")))
    ps = load_text(tmp_path, text)
    assert ps.synchronizer.friction_area is None
    assert ps.vehicle.tire_slip_wheel_torque is None
    r = simulate_shift(**FIG_5_4, params=ps, traces=False)
    assert r.status == "synced"
    assert math.isnan(r.energies.specific_power)  # no area, no specific power


@pytest.mark.parametrize("line, parts", [
    ("ratios = [3.0]", ("gearbox.ratios", "at least 2")),
    ("ratios = [3.0, -1.0]", ("gearbox.ratios[2]", "-1", "> 0")),
    ("ratios = [3.0, 0]", ("gearbox.ratios[2]", "0", "> 0")),
    ('ratios = "3.0, 2.0"', ("gearbox.ratios",)),
    ("skip_shifts = [[1, 9]]", ("gearbox.skip_shifts", "[1, 9]", "[1, 7]")),
    ("skip_shifts = [[2, 2]]", ("gearbox.skip_shifts", "[2, 2]")),
])
def test_bad_gearbox(tmp_path, line, parts):
    assert_mentions(_error(tmp_path, BASE + "[gearbox]\n" + line + "\n"), *parts)


def test_fewer_gears_shrink_the_allowed_range(tmp_path):
    ps = load_text(tmp_path, BASE + "[gearbox]\nratios = [3.077, 2.185, 1.626]\n")
    assert ps.gearbox.n_gears == 3
    with pytest.raises(synchrosim.InputError) as e:
        simulate_shift(4, 3, engine_rpm=5000, delta_rpm=100, fork_force_n=1000, params=ps)
    assert_mentions(str(e.value), "shift_from", "4", "[1, 3]")


def test_invalid_toml(tmp_path):
    msg = _error(tmp_path, "this is = = not toml\n", "broken.toml")
    assert_mentions(msg, "broken.toml", "TOML")


def test_missing_file(tmp_path):
    with pytest.raises(ParameterError) as e:
        load_params(tmp_path / "nope.toml")
    assert_mentions(str(e.value), "nope.toml", "does not exist")


def test_non_utf8_file(tmp_path):
    p = tmp_path / "latin1.toml"
    p.write_bytes(b'base = "antonini2016"\n# caf\xe9\n')
    with pytest.raises(ParameterError) as e:
        load_params(p)
    assert_mentions(str(e.value), "latin1.toml")


def test_unknown_builtin_name():
    with pytest.raises(ParameterError) as e:
        load_params("antonini")
    assert_mentions(str(e.value), "antonini", "antonini2016")


def test_simulate_shift_with_bad_file(tmp_path):
    p = write(tmp_path, BASE + '[synchronizer]\ncone_angle = "95 deg"\n')
    with pytest.raises(ParameterError) as e:
        simulate_shift(**FIG_5_4, params=p)
    assert_mentions(str(e.value), "cone_angle", "95 deg", "(0, 90) deg")
    with pytest.raises(ValueError):  # ParameterError is a ValueError
        synchrosim.solve_batch({"shift_from": [1], "shift_to": [2]}, params=p)


# --------------------------------------------------------------------------- units without pint's registry

def test_known_unit_factors_equal_pints():
    """Every conversion taken without pint (params.units.KNOWN_FACTORS) is pint's own, to the last bit,
    and covers each unit the built-in parameter files use and each display unit of the schema."""
    import pint

    from synchrosim.params import schema
    from synchrosim.params.units import KNOWN_FACTORS

    ureg = pint.UnitRegistry()
    for (unit, si_unit), value in KNOWN_FACTORS.items():
        expected = float(ureg.Quantity(1.0, unit or "dimensionless").to(si_unit or "dimensionless").magnitude)
        assert value == expected, (unit, si_unit, value, expected)
    fields = [f for name in dir(schema) if name.isupper() and isinstance(getattr(schema, name), dict)
              for f in getattr(schema, name).values() if isinstance(f, schema.Field)]
    assert fields
    for f in fields:
        if f.display_unit:
            assert (f.display_unit, f.si_unit) in KNOWN_FACTORS, f


def test_loading_parameter_sets_needs_no_pint(tmp_path):
    """Issue 10: the built-in sets (and their plausibility notes) load without importing pint; a unit
    outside the known ones still converts through pint, and a wrong one is still named."""
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent("""
        import sys
        from synchrosim.params import builtin_sets, load_lathe, load_params, plausibility_warnings
        plausibility_warnings(load_params("antonini2016"))
        load_lathe()
        print("PINT=" + str("pint" in sys.modules))
    """)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "PINT=False" in r.stdout, r.stdout

    from synchrosim.params.units import to_si

    assert to_si("2 in", "m", "x") == pytest.approx(0.0508, rel=1e-15)   # 1 in = 0.0254 m exactly (NIST)
    assert to_si("84.1 mm", "m", "x") == 84.1 * 0.001
    with pytest.raises(ParameterError, match="unit 'kg' cannot be converted to 'm'"):
        to_si("3 kg", "m", "synchronizer.cone_diameter")
    with pytest.raises(ParameterError, match="unknown unit 'furlongz'"):
        to_si("3 furlongz", "m", "synchronizer.cone_diameter")
