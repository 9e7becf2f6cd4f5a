"""Issue 8, parameter edges: idle speed, text loading, gear ratios, bad TOML values, units,
plausibility, the friction area from the geometry, and what ``check`` / ``shift`` say.

References: thesis Table 4 (specific powers 0.47-0.93 W/mm^2 at 1.0-2.0 kN with the
Fig. 5-4 shift, SEED_NOTES 6: A = 7250 mm^2), Eq. (5) (self-locking mu_c <= tan alpha_c,
tan 6.55 deg = 0.1148), Eq. (7) / thesis 6.4 (full engagement needs about 3397 N into 2nd
at 6391 rpm), and the closed form A = n_cones pi D_m b_w of a cone band's lateral area.
"""

from __future__ import annotations

import dataclasses
import json
import math
import textwrap

import numpy as np
import pytest

from synchrosim import InputError, simulate_shift
from synchrosim.analyses.design_checks import (CHECK_MEANINGS, check_conditions, design_checks, scenario_warnings,
                                        unavailable_checks)
from synchrosim.api import solve_batch
from synchrosim.errors import ParameterError
from synchrosim.model import RPM
from synchrosim.params import (builtin_sets, load_lathe, load_params, load_params_text, plausibility_warnings,
                               schema)
from synchrosim.params.describe import describe
from cli_helpers import call as _call

BASE = 'base = "antonini2016"\n'
#: Table 4 of the thesis: specific power [W/mm^2] at fork forces 1.0 ... 2.0 kN.
TABLE_4 = dict(zip(range(1000, 2001, 100), (0.47, 0.51, 0.56, 0.61, 0.65, 0.70, 0.75, 0.79, 0.84, 0.89, 0.93)))
#: b_w that gives the 7250 mm^2 of SEED_NOTES 6 with 3 cones of 84.1 mm: 7250 / (3 pi 84.1) mm.
B_W_MM = 7250.0 / (3.0 * math.pi * 84.1)
#: Words that betray Python internals in a message.
INTERNALS = ("Traceback", "ValueError", "TypeError", "KeyError", "invalid literal", "np.float64", "codec",
             "index out of range", "NoneType", "object has no attribute")


def _err(text, name="user.toml") -> str:
    with pytest.raises(ParameterError) as e:
        load_params_text(text, name=name)
    msg = str(e.value)
    for word in INTERNALS:
        assert word not in msg, msg
    return msg


# --------------------------------------------------------------------------- engine idle speed

def test_engine_idle_speed_default_is_800_rpm_and_documented_as_an_assumption():
    ps = load_params()
    assert ps.vehicle.engine_idle_speed == pytest.approx(800.0 * RPM, rel=1e-12)
    f = schema.VEHICLE["engine_idle_speed"]
    assert f.display_unit == "rpm" and "ASSUMPTION" in f.doc and "thesis gives none" in f.doc
    assert "engine_idle_speed" in describe() and "800 rpm" in describe()


def test_engine_idle_speed_is_read_and_validated():
    ps = load_params_text(BASE + '[vehicle]\nengine_idle_speed = "650 rpm"\n')
    assert ps.vehicle.engine_idle_speed == pytest.approx(650.0 * RPM)
    for bad in ('"50 rpm"', '"9000 rpm"', '"-800 rpm"'):
        msg = _err(BASE + f"[vehicle]\nengine_idle_speed = {bad}\n")
        assert "vehicle.engine_idle_speed" in msg and "[100, 5000] rpm" in msg, msg


def test_engine_idle_speed_may_be_left_out():
    text = "\n".join(ln for ln in _builtin_text().splitlines() if not ln.startswith("engine_idle_speed"))
    ps = load_params_text(text)
    assert ps.vehicle.engine_idle_speed == pytest.approx(800.0 * RPM)


def _builtin_text(name="antonini2016") -> str:
    from importlib import resources

    return resources.files("synchrosim.params").joinpath("data", name + ".toml").read_text(encoding="utf-8")


# --------------------------------------------------------------------------- load_params_text

def test_load_params_text_str_and_bytes_equal_the_file(tmp_path):
    text = BASE + '[synchronizer]\nmu_cone = 0.11\ncone_diameter = "90 mm"\n'
    path = tmp_path / "up.toml"
    path.write_text(text, encoding="utf-8")
    from_file = load_params(path)
    from_str = load_params_text(text, name="up")
    from_bytes = load_params_text(text.encode("utf-8"), name="up")
    assert from_str == from_file == from_bytes
    assert from_str.name == "up" and from_str.synchronizer.mu_cone == 0.11
    assert load_params_text(_builtin_text()) == dataclasses.replace(load_params(), name="<text>")
    # a byte-order mark from an editor is not an error
    assert load_params_text(b"\xef\xbb\xbf" + text.encode()).synchronizer.mu_cone == 0.11


def test_load_params_text_errors_are_clear():
    msg = _err(b"\xff\xfe\x00junk", name="upload.toml")
    assert "upload.toml" in msg and "not UTF-8 text" in msg
    msg = _err("this is = = not toml", name="upload.toml")
    assert "upload.toml" in msg and "not valid TOML" in msg
    with pytest.raises(ParameterError, match="must be str or bytes"):
        load_params_text(12)


# --------------------------------------------------------------------------- gear ratios

@pytest.mark.parametrize("ratios, first", [
    ("[3.0, 2.0, 2.5, 1.0]", ("gearbox.ratios[2] = 2", "gearbox.ratios[3] = 2.5")),
    ("[3.0, 2.0, 2.0, 1.0]", ("gearbox.ratios[2] = 2", "gearbox.ratios[3] = 2")),
    ("[1.0, 2.0, 3.0]", ("gearbox.ratios[1] = 1", "gearbox.ratios[2] = 2")),
])
def test_gear_ratios_must_decrease_strictly(ratios, first):
    msg = _err(BASE + f"[gearbox]\nratios = {ratios}\n[scenario]\nshift_from = 1\nshift_to = 2\n")
    assert "gearbox.ratios" in msg and "decrease strictly" in msg, msg
    for part in first:
        assert part in msg, msg


def test_gear_ratios_must_decrease_in_replace_too():
    ps = load_params()
    with pytest.raises(ParameterError, match="decrease strictly"):
        ps.replace(gearbox={"ratios": (3.077, 2.185, 2.185, 1.286, 1.028, 0.839, 0.69)})


def test_cli_params_refuses_rising_ratios(tmp_path, capsys):
    path = tmp_path / "up.toml"
    path.write_text(BASE + "[gearbox]\nratios = [3.0, 2.0, 2.5, 1.0]\n", encoding="utf-8")
    rc, out, err = _call(capsys, "params", path)
    assert rc == 2 and "gearbox.ratios" in err and "Traceback" not in err


# --------------------------------------------------------------------------- bad TOML values

@pytest.mark.parametrize("text, parts", [
    ("base = 5\n", ("base = 5", "built-in set", "in quotes")),
    ("base = [1]\n", ("base = [1]", "built-in set")),
    (BASE + '[gearbox]\nskip_shifts = [["a", 3]]\n', ("gearbox.skip_shifts[1]", "'a'", "not a gear")),
    (BASE + "[gearbox]\nskip_shifts = [[1.5, 3]]\n", ("gearbox.skip_shifts[1]", "1.5", "not a whole number")),
    (BASE + "[gearbox]\nskip_shifts = [[1, 3, 4]]\n", ("gearbox.skip_shifts[1]", "[from, to] pair")),
    (BASE + "[gearbox]\nskip_shifts = 4\n", ("gearbox.skip_shifts", "list of [from, to] gear pairs")),
    (BASE + "[gearbox]\nskip_shifts = [[true, 3]]\n", ("gearbox.skip_shifts[1]", "not a gear")),
])
def test_bad_toml_values_give_clear_errors(text, parts):
    msg = _err(text)
    for part in parts:
        assert part in msg, msg


@pytest.mark.parametrize("value", ["2.5", '"2.5"', "8.5"])
def test_n_cones_not_whole_says_so(value):
    msg = _err(BASE + f"[synchronizer]\nn_cones = {value}\n")
    assert "synchronizer.n_cones" in msg and "not a whole number" in msg and "outside" not in msg, msg


def test_n_cones_not_whole_in_replace_and_in_the_api():
    with pytest.raises(ParameterError, match="not a whole number"):
        load_params().replace(synchronizer={"n_cones": 2.5})
    with pytest.raises(InputError) as e:
        simulate_shift(n_cones=2.5, traces=False)
    assert "not a whole number" in str(e.value) and "outside" not in str(e.value)
    out = solve_batch({"shift_from": [1], "shift_to": [2], "n_cones": [2.5]})
    assert "not a whole number" in out.at[0, "error"]


def test_cli_bad_toml_exits_2_without_traceback(tmp_path, capsys):
    for k, text in enumerate(["base = 5\n", BASE + '[gearbox]\nskip_shifts = [["a", 3]]\n',
                              BASE + "[synchronizer]\ncone_diameter = 95\n"]):
        path = tmp_path / f"bad{k}.toml"
        path.write_text(text, encoding="utf-8")
        for cmd in ("params", "check", "shift"):
            argv = [cmd, path] if cmd == "params" else [cmd, "--params", path]
            rc, out, err = _call(capsys, *argv)
            assert rc == 2, (cmd, text, out, err)
            assert err.startswith("synchrosim: error:") and all(w not in err for w in INTERNALS), err


# --------------------------------------------------------------------------- units

UNIT_FIELDS = [(sec, key) for sec, fields in schema.SECTIONS.items() for key, f in fields.items()
               if f.kind in ("float", "int") and (f.si_unit or f.display_unit)]
BARE_FIELDS = [(sec, key) for sec, fields in schema.SECTIONS.items() for key, f in fields.items()
               if f.kind in ("float", "int") and not (f.si_unit or f.display_unit)]


def test_cone_diameter_without_unit_is_refused():
    # was read as 95 m
    msg = _err(BASE + "[synchronizer]\ncone_diameter = 95\n")
    assert msg == 'synchronizer.cone_diameter = 95 has no unit; write it with one, e.g. "95 mm"'
    msg = _err(BASE + '[synchronizer]\ncone_diameter = "95"\n')
    assert "no unit" in msg and '"95 mm"' in msg


@pytest.mark.parametrize("section, key", UNIT_FIELDS)
def test_every_quantity_with_a_unit_refuses_a_bare_number(section, key):
    f = schema.SECTIONS[section][key]
    msg = _err(BASE + f"[{section}]\n{key} = 1.5\n")
    assert f"{section}.{key} = 1.5 has no unit" in msg and f'"1.5 {f.display_unit}"' in msg, msg


@pytest.mark.parametrize("section, key", BARE_FIELDS)
def test_dimensionless_quantities_stay_bare(section, key):
    assert key in ("final_drive_ratio", "n_cones", "mu_cone", "mu_flank", "mu_fork", "shift_from", "shift_to")
    value = 2 if key in ("n_cones", "shift_to") else (1 if key == "shift_from" else 0.1)
    ps = load_params_text(BASE + f"[{section}]\n{key} = {value}\n")
    assert getattr(getattr(ps, section), key) == pytest.approx(value)


def test_zero_needs_no_unit_and_units_still_convert():
    ps = load_params_text(BASE + "[synchronizer]\ngeneratrix_half_length = 0\n[scenario]\nspeed_deficit = 0\n")
    assert ps.synchronizer.generatrix_half_length == 0.0 and ps.scenario.speed_deficit == 0.0
    ps = load_params_text(BASE + '[synchronizer]\ncone_diameter = "9.5 cm"\n')
    assert ps.synchronizer.cone_diameter == pytest.approx(0.095)


def test_every_builtin_set_still_loads():
    for name in builtin_sets():
        if name.endswith("_lathe"):
            lathe = load_lathe(name)
            assert lathe.synchronizers[1].cone_diameter == pytest.approx(0.0491)   # Table 2: 49.1 mm
        else:
            assert load_params(name).synchronizer.cone_diameter == pytest.approx(0.0841)


def test_lathe_file_refuses_bare_lengths(tmp_path):
    text = _builtin_text("antonini2016_lathe").replace('spindle_diameter = "160.02 mm"', "spindle_diameter = 160")
    path = tmp_path / "lathe.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match='rig.spindle_diameter = 160 has no unit; write it with one, e.g. "160 mm"'):
        load_lathe(path)


# --------------------------------------------------------------------------- plausibility

def test_thesis_set_is_plausible():
    assert plausibility_warnings("antonini2016") == []


@pytest.mark.parametrize("line, parts", [
    ('[synchronizer]\ncone_diameter = "95 m"', ("synchronizer.cone_diameter = 95000 mm", "30-200 mm", "unit")),
    ('[synchronizer]\ncone_diameter = "1 furlong"', ("synchronizer.cone_diameter", "30-200 mm")),
    ('[vehicle]\nmass = "15 t"', ("vehicle.mass = 15000 kg", "500-5000 kg")),
    ('[synchronizer]\nmu_cone = 0.9', ("synchronizer.mu_cone = 0.9", "0.03-0.3")),
    ('[synchronizer]\ncone_width = "9 m"', ("synchronizer.cone_width = 9000 mm", "friction area")),
    ('[gearbox]\nratios = [30.0, 2.185, 1.626, 1.286, 1.028, 0.839, 0.69]', ("gearbox.ratios[1] = 30",)),
])
def test_far_outside_values_are_named(line, parts):
    warnings = plausibility_warnings(load_params_text(BASE + line + "\n"))
    text = " | ".join(warnings)
    for part in parts:
        assert part in text, text


def test_every_plausible_range_names_a_schema_key_and_holds_the_thesis_value():
    ps = load_params()
    for (section, key), (lo, hi) in schema.PLAUSIBLE.items():
        f = schema.SECTIONS[section][key]
        assert lo < hi, key
        v = getattr(getattr(ps, section), key)
        if v is None:
            continue
        values = v if f.kind == "ratios" else [v]
        for x in values:
            from synchrosim.params.units import from_si

            shown = from_si(float(x), f.si_unit, f.display_unit) if f.display_unit else float(x)
            assert lo <= shown <= hi, (key, shown)


def test_cli_check_and_params_print_plausibility_warnings(tmp_path, capsys):
    path = tmp_path / "odd.toml"
    path.write_text(BASE + '[vehicle]\nmass = "15 t"\n', encoding="utf-8")
    rc, out, err = _call(capsys, "params", path)
    assert rc == 0 and "warning: vehicle.mass = 15000 kg" in out
    rc, out, err = _call(capsys, "check", "--params", path, "--json")
    assert rc == 0 and any("vehicle.mass" in w for w in json.loads(out)["plausibility_warnings"])


# --------------------------------------------------------------------------- friction area from the geometry

def test_thesis_cone_width_gives_7250_mm2():
    syn = load_params().synchronizer
    assert syn.cone_width * 1e3 == pytest.approx(B_W_MM, rel=1e-11)        # 9.14684 mm
    assert round(syn.cone_width * 1e3, 2) == 9.15                          # "about 9.15 mm" (issue 8)
    assert syn.area() * 1e6 == pytest.approx(7250.0, rel=1e-11)            # SEED_NOTES 6
    assert syn.friction_area is None and syn.friction_area_source == "geometry"


def test_thesis_set_still_reproduces_table_4():
    forces = np.array(sorted(TABLE_4), dtype=float)
    df = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                      "fork_force_n": forces})
    for f, sp in zip(forces, df["specific_power_w_mm2"]):
        assert abs(sp - TABLE_4[int(f)]) <= 0.01, (f, sp)


def _areas(df):
    """The friction area each row used [mm^2]: Eq. (20)'s E_dis / (A t_sync) solved for A."""
    return (df["energy_dissipated_j"] / (df["specific_power_w_mm2"] * df["t_sync_s"])).to_numpy()


def test_batch_friction_area_follows_n_cones_and_diameter():
    n = np.array([1, 2, 3, 4, 1, 3, 4])
    d = np.array([84.1, 84.1, 84.1, 84.1, 60.0, 100.0, 100.0])
    df = solve_batch({"shift_from": 1, "shift_to": 2, "n_cones": n, "cone_diameter_mm": d, "fork_force_n": 2000.0})
    assert (df["status"] == "synced").all()
    expected = n * math.pi * d * B_W_MM                                   # A = n_cones pi D_m b_w
    np.testing.assert_allclose(_areas(df), expected, rtol=1e-9)
    # proportional: four 100 mm cones have 400/60 times the area of one 60 mm cone
    a = dict(zip(zip(n, d), _areas(df)))
    assert a[(4, 100.0)] / a[(1, 60.0)] == pytest.approx(400.0 / 60.0, rel=1e-9)
    assert a[(2, 84.1)] / a[(1, 84.1)] == pytest.approx(2.0, rel=1e-9)


def test_simulate_shift_area_follows_geometry_and_says_so():
    r = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, n_cones=1,
                       cone_diameter_mm=60.0, traces=False)
    assert r.friction_area_source == "geometry"
    assert r.friction_area_mm2 == pytest.approx(math.pi * 60.0 * B_W_MM, rel=1e-12)
    d = r.to_dict()
    assert d["friction_area_source"] == "geometry" and d["friction_area_mm2"] == pytest.approx(r.friction_area_mm2)
    assert r.energies.specific_power == pytest.approx(
        r.energies.energy_dissipated / (r.friction_area_mm2 * r.t_sync), rel=1e-12)
    assert "friction area A (geometry)" in r.summary()


def test_explicit_friction_area_wins(tmp_path):
    ps = load_params_text(BASE + '[synchronizer]\nfriction_area = "6000 mm^2"\n')
    assert ps.synchronizer.friction_area_source == "explicit"
    df = solve_batch({"shift_from": 1, "shift_to": 2, "n_cones": [1, 2, 4], "fork_force_n": 2000.0}, params=ps)
    np.testing.assert_allclose(_areas(df), 6000.0, rtol=1e-9)
    r = simulate_shift(n_cones=4, params=ps, traces=False)
    assert r.to_dict()["friction_area_source"] == "explicit" and r.friction_area_mm2 == pytest.approx(6000.0)
    sp = [c for c in design_checks(ps, shifts=[(1, 2)]) if c.name == "specific_power"][0]
    assert sp.extra["friction_area_source"] == "explicit" and sp.extra["friction_area_mm2"] == pytest.approx(6000.0)


def test_no_area_without_width_or_explicit_area():
    text = "\n".join(ln for ln in _builtin_text().splitlines() if not ln.startswith("cone_width"))
    ps = load_params_text(text)
    assert ps.synchronizer.area() is None and ps.synchronizer.friction_area_source is None
    assert "cone_width" in unavailable_checks(ps)["specific_power"]
    r = simulate_shift(params=ps, traces=False)
    assert math.isnan(r.energies.specific_power) and r.to_dict()["friction_area_mm2"] is None


def test_design_check_says_which_area():
    sp = [c for c in design_checks(shifts=[(1, 2)]) if c.name == "specific_power"][0]
    assert sp.extra["friction_area_source"] == "geometry"
    assert sp.extra["friction_area_mm2"] == pytest.approx(7250.0, rel=1e-11)
    assert "7250 mm^2 from the geometry" in sp.detail


# --------------------------------------------------------------------------- synchrosim check

SHARED = ("self_locking", "blocking_safety", "tire_slip", "ring_yield")


def test_cli_check_prints_conditions_meanings_and_shared_checks_once(capsys):
    rc, out, err = _call(capsys, "check")
    assert rc == 0, err
    for part in ("conditions of the checks", "9000 rpm", "2000 rpm", "speed deficit            500 rpm",
                 "fork force               1500 N", "7250 mm^2 from the geometry", "800 rpm"):
        assert part in out, part
    rows = [ln.split() for ln in out.splitlines() if ln.split()]
    for name in SHARED:   # geometry-only checks: one table row, not one per shift
        assert sum(1 for r in rows if r[0] == name and r[1] in ("PASS", "WARN", "FAIL")) == 1, name
    assert sum(1 for r in rows if len(r) > 1 and r[1] == "full_engagement") == 12   # one per shift
    for name in ("self_locking", "full_engagement", "specific_power"):
        assert f"  {name:<16} value: {CHECK_MEANINGS[name]['value_means']}" in out
        assert CHECK_MEANINGS[name]["limit_means"] in out


def test_cli_check_json_has_conditions_and_stays_complete(capsys):
    rc, out, err = _call(capsys, "check", "--json", "--force", "2000")
    assert rc == 0, err
    doc = json.loads(out)
    c = doc["conditions"]
    assert (c["upshift_engine_rpm"], c["downshift_engine_rpm"], c["delta_rpm"], c["fork_force_n"]) == \
        pytest.approx((9000.0, 2000.0, 500.0, 2000.0))
    assert c["friction_area_mm2"] == pytest.approx(7250.0) and c["friction_area_source"] == "geometry"
    assert c["given"]["fork_force_n"] == "given" and c["given"]["mu_cone"] == "synchronizer.mu_cone"
    assert len(doc["checks"]) == len(design_checks(fork_force_n=2000))    # every shift, every check
    for chk in doc["checks"]:
        assert {"value_means", "limit_means", "holds_when", "scope"} <= set(chk), chk
    assert set(doc["meanings"]) == {chk["name"] for chk in doc["checks"]}
    json.dumps(doc, allow_nan=False)


def test_check_conditions_library():
    c = check_conditions(mu_cone=0.12, delta_rpm=300)
    assert c["mu_cone"] == 0.12 and c["delta_rpm"] == 300 and c["given"]["delta_rpm"] == "given"
    with pytest.raises(InputError, match="fork_force_n"):
        check_conditions(fork_force_n=-1)


# --------------------------------------------------------------------------- shift warnings

def test_scenario_warnings_mu_2_breaks_self_locking():
    w = scenario_warnings(mu_cone=2.0)
    assert any(x.startswith("self_locking FAILS") and "tan(6.55 deg) = 0.1148" in x for x in w), w
    # 3500 N is above the 3397 N of Eq. 7 into 2nd, mu 0.10 below tan 6.55 deg: those two hold
    w = scenario_warnings(fork_force_n=3500, mu_cone=0.10)
    assert not any(x.startswith(("self_locking", "full_engagement")) for x in w), w
    # the geometry counts: eight cones multiply tau_s (Eqs. 3-4) past the tire-slip limit (6.1.1)
    assert not any(x.startswith("tire_slip") for x in scenario_warnings(fork_force_n=3500))
    assert any(x.startswith("tire_slip") for x in scenario_warnings(fork_force_n=3500, n_cones=8,
                                                                     cone_diameter_mm=200))


def test_scenario_warnings_bad_input_is_an_input_error():
    with pytest.raises(InputError, match="mu_cone"):
        scenario_warnings(mu_cone=-1)
    with pytest.raises(InputError, match="n_cones"):
        scenario_warnings(n_cones=2.5)


def test_cli_shift_says_when_a_design_check_fails(capsys):
    rc, out, err = _call(capsys, "shift", "--mu", "2")
    assert rc == 0, err
    assert "warning: design check self_locking FAILS for these inputs" in out
    rc, out, err = _call(capsys, "shift", "--mu", "2", "--json")
    doc = json.loads(out)
    assert any(w.startswith("self_locking FAILS") for w in doc["design_check_failures"])
    assert doc["friction_area_source"] == "geometry" and doc["plausibility_warnings"] == []
    rc, out, err = _call(capsys, "shift", "--mu", "0.1", "--force", "3500", "--json")
    doc = json.loads(out)
    assert not any(w.startswith(("self_locking", "full_engagement")) for w in doc["design_check_failures"])


def test_cli_shift_with_force_table_is_checked_at_the_final_force(tmp_path, capsys):
    table = tmp_path / "f.csv"
    table.write_text("time_s,force_n\n0,0\n0.01,3500\n", encoding="utf-8")
    rc, out, err = _call(capsys, "shift", "--force-table", table, "--mu", "2", "--json")
    assert rc == 0, err
    doc = json.loads(out)
    sl = [w for w in doc["design_check_failures"] if w.startswith("self_locking")]
    assert sl and "final force 3500 N" in sl[0]
    assert not any(w.startswith("full_engagement") for w in doc["design_check_failures"])


def test_sets_from_text_file_run_through_checks():
    ps = load_params_text(textwrap.dedent("""\
        base = "antonini2016"
        [synchronizer]
        n_cones = 1
        cone_diameter = "60 mm"
    """), name="small")
    sp = [c for c in design_checks(ps, shifts=[(1, 2)]) if c.name == "specific_power"][0]
    assert sp.extra["friction_area_mm2"] == pytest.approx(math.pi * 60.0 * B_W_MM, rel=1e-11)


def test_number_glued_to_its_unit_is_read():
    ps = load_params_text(BASE + '[synchronizer]\ncone_diameter = "95mm"\ncone_angle = "7deg"\n')
    assert ps.synchronizer.cone_diameter == pytest.approx(0.095)
    assert ps.synchronizer.cone_angle == pytest.approx(math.radians(7.0))


def test_replace_with_numpy_scalars_shows_no_numpy_repr():
    ps = load_params()
    assert type(ps.replace(synchronizer={"n_cones": np.int64(2)}).synchronizer.n_cones) is int
    assert type(ps.replace(synchronizer={"n_cones": 2.0}).synchronizer.n_cones) is int
    with pytest.raises(ParameterError) as e:
        ps.replace(synchronizer={"mu_cone": np.float64("nan")})
    assert "np.float64" not in str(e.value) and "synchronizer.mu_cone = nan" in str(e.value)


def test_keys_with_a_default_cannot_be_set_to_none():
    with pytest.raises(ParameterError, match="vehicle.engine_idle_speed is required"):
        load_params().replace(vehicle={"engine_idle_speed": None})
    assert load_params().replace(synchronizer={"cone_width": None}).synchronizer.area() is None
