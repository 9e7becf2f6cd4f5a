"""Design checks of every shift (``synchrosim.analyses.design_checks``) and ``synchrosim check``.

References: thesis Eq. (5) (self-locking, tan alpha_c >= mu_c), Eq. (6)-(7)
(index torque, full engagement), 6.1 / 6.1.1 (ring yield, tire slip), 6.2.1
and Table 4 (specific power), 6.4 (case study) and SEED_NOTES "Numbers that
follow from the thesis".
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from synchrosim import InputError
from synchrosim.analyses.design_checks import (Check, checks_table, checks_to_json, design_checks, gearbox_shifts,
                                        minimum_engagement_force_at, unavailable_checks)
from synchrosim.model import RPM
from synchrosim.params import load_params
from cli_helpers import call as _call

NAMES = ("self_locking", "blocking_safety", "full_engagement", "tire_slip", "ring_yield", "specific_power")
#: Downshifts also check that the engine stays above idle (issue 8, thesis 7.2).
DOWN_NAMES = NAMES + ("engine_idle",)
STATUSES = {"PASS", "WARN", "FAIL"}
TAN_6_55 = 0.1148   # SEED_NOTES: tan(6.55 deg) = 0.1148 (cone angle of thesis 5.1.2)

_SCRIPT = Path(sys.executable).with_name("synchrosim")
CLI = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "synchrosim.cli.main"]


@pytest.fixture(scope="module")
def checks():
    return design_checks()


def pick(checks, name, shift):
    found = [c for c in checks if c.name == name and c.shift == shift]
    assert len(found) == 1, (name, shift, len(found))
    return found[0]


# --------------------------------------------------------------------------- self-locking (Eq. 5)

def test_tan_of_the_cone_angle():
    ps = load_params()
    assert math.degrees(ps.synchronizer.cone_angle) == pytest.approx(6.55)
    assert round(math.tan(ps.synchronizer.cone_angle), 4) == TAN_6_55


@pytest.mark.parametrize("mu, status", [
    (0.10, "PASS"),    # the thesis's nominal mu (5.1.2)
    (0.12, "FAIL"),    # the top of its range 0.10 +- 0.02 crosses tan(6.55 deg) (SEED_NOTES)
    (0.114, "WARN"),   # just inside the limit
    (0.1149, "FAIL"),  # just above 0.11482
])
def test_self_locking_against_eq5(mu, status):
    checks = design_checks(mu_cone=mu, shifts=[(1, 2), (2, 1)])
    sl = [c for c in checks if c.name == "self_locking"]
    assert len(sl) == 2
    for c in sl:
        assert c.status == status, (mu, c)
        assert c.value == mu
        assert c.limit == pytest.approx(0.1148197, abs=1e-7)
        assert c.margin == pytest.approx(c.limit - mu)


# --------------------------------------------------------------------------- full engagement (Eq. 7, Fig. 6-6)

def test_full_engagement_minimum_forces_of_the_case_study(checks):
    # SEED_NOTES: into 2nd at 6391 rpm -> 3397 N ("about 3.3 kN", thesis 6.4)
    up = pick(checks, "full_engagement", "1->2")
    assert up.limit == pytest.approx(3397.0, abs=1.0)
    assert abs(up.limit - 3300.0) / 3300.0 < 0.05
    # thesis 6.4: 9000 rpm * 2.185 / 3.077 = 6391 rpm
    assert up.extra["target_engine_rpm"] == pytest.approx(6391.0, abs=0.5)
    # SEED_NOTES: into 1st at 2816 rpm -> 2905 N ("about 2800 N", thesis 6.4)
    down = pick(checks, "full_engagement", "2->1")
    assert down.limit == pytest.approx(2905.0, abs=1.0)
    assert abs(down.limit - 2800.0) / 2800.0 < 0.05
    assert down.extra["target_engine_rpm"] == pytest.approx(2816.5, abs=0.5)
    # the scenario's 1500 N is below both: FAIL with a negative margin
    for c in (up, down):
        assert c.value == 1500.0
        assert c.status == "FAIL"
        assert c.margin == pytest.approx(1500.0 - c.limit)


def test_full_engagement_passes_above_the_minimum_force():
    checks = design_checks(fork_force_n=4000.0, shifts=[(1, 2), (2, 1)])
    for shift in ("1->2", "2->1"):
        c = pick(checks, "full_engagement", shift)
        assert c.status == "PASS" and c.margin > 0
    # 3500 N is within 10 % above 3397 N: a warning
    c = pick(design_checks(fork_force_n=3500.0, shifts=[(1, 2)]), "full_engagement", "1->2")
    assert c.status == "WARN" and c.margin == pytest.approx(103.2, abs=0.5)


def test_minimum_engagement_force_index_torque_per_newton():
    # SEED_NOTES: index torque 0.0525886 N m per N (R_s = 56.085 mm, beta = 40 deg, mu_s = 0.12);
    # at the minimum force it equals the reflected drag at the target speed (Eq. 7)
    ps = load_params()
    f = float(minimum_engagement_force_at(ps, 2, 6390.965 * RPM))
    r = ps.gearbox.ratio(2)
    w_g = 6390.965 * RPM / r
    drag = 0.1526 * r * w_g + 35.0141 * r          # Table 3 reflection (the thesis's)
    assert f * 0.0525886 == pytest.approx(drag, rel=1e-5)


# --------------------------------------------------------------------------- tire slip, ring yield (6.1, 6.1.1)

def test_tire_slip_limit(checks):
    c = pick(checks, "tire_slip", "1->2")
    # thesis 6.1.1: 816.4 N m at the synchronizer <-> 7382.0 N; SEED_NOTES 7382.2 N
    assert c.limit == pytest.approx(7382.0, abs=1.0)
    assert c.extra["sync_torque_limit_nm"] == pytest.approx(816.4, abs=0.05)
    # SEED_NOTES: 4371 / 816.4 = 5.354, the final drive
    assert 4371.0 / c.extra["sync_torque_limit_nm"] == pytest.approx(5.354, abs=5e-4)
    assert c.status == "PASS" and c.margin == pytest.approx(7382.2 - 1500.0, abs=1.0)
    assert pick(design_checks(fork_force_n=7400.0, shifts=[(1, 2)]), "tire_slip", "1->2").status == "FAIL"


def test_ring_yield(checks):
    c = pick(checks, "ring_yield", "1->2")
    # thesis 6.1: 33.69 MPa at 1500 N, yield strength about 400 MPa; SEED_NOTES: limit 17.81 kN
    assert c.value == pytest.approx(33.69, abs=0.005)
    assert c.limit == pytest.approx(400.0)
    assert c.unit == "MPa"
    assert c.extra["yield_force_n"] / 1e3 == pytest.approx(17.81, abs=0.01)
    assert abs(c.extra["yield_force_n"] - 17800.0) < 50.0      # thesis: "around 17,800 N"
    assert c.status == "PASS"
    assert pick(design_checks(fork_force_n=18000.0, shifts=[(1, 2)]), "ring_yield", "1->2").status == "FAIL"


# --------------------------------------------------------------------------- specific power (Table 4)

def test_specific_power_at_1500_n_is_table4(checks):
    # Table 4: 0.70 W/mm^2 at 1.5 kN for the upshift 1->2 from 9000 rpm (500 rpm, SEED_NOTES 6)
    c = pick(checks, "specific_power", "1->2")
    assert c.value == pytest.approx(0.70, abs=0.01)
    # the limit is the parameter set's 1.0 W/mm^2 failure threshold (7.3: 0.47-0.93 W/mm^2 still healthy);
    # 6.2.1's literature range 0.09-0.45 W/mm^2 is kept beside it, and above its high end the check warns
    assert c.limit == pytest.approx(1.0)
    assert c.extra["literature_range_w_mm2"] == pytest.approx([0.09, 0.45])
    assert "0.09-0.45 W/mm^2" in c.detail
    assert c.margin == pytest.approx(c.limit - c.value) and c.margin > 0
    # Fig. 5-4: t_sync = 0.0336495 s for this shift
    assert round(c.extra["t_sync_s"], 7) == 0.0336495
    # above the literature value but below the failure threshold: WARN, inside the limit
    assert c.status == "WARN"
    # Table 4 at 1.0 and 2.0 kN
    lo = pick(design_checks(fork_force_n=1000.0, shifts=[(1, 2)]), "specific_power", "1->2")
    hi = pick(design_checks(fork_force_n=2000.0, shifts=[(1, 2)]), "specific_power", "1->2")
    assert lo.value == pytest.approx(0.47, abs=0.01)
    assert hi.value == pytest.approx(0.93, abs=0.01)
    assert lo.status == hi.status == "WARN"
    # at or below the literature high end it passes; above the failure threshold it fails
    ok = pick(design_checks(fork_force_n=500.0, shifts=[(1, 2)]), "specific_power", "1->2")
    assert ok.value <= 0.45 and ok.status == "PASS" and ok.margin == pytest.approx(1.0 - ok.value)
    bad = pick(design_checks(fork_force_n=3000.0, shifts=[(1, 2)]), "specific_power", "1->2")
    assert bad.value > 1.0 and bad.status == "FAIL" and bad.margin < 0


def test_specific_power_of_a_shift_that_never_synchronizes_fails():
    # Fig. 5-6 / thesis 5.2.1: a downshift below a force threshold does not synchronize
    c = pick(design_checks(fork_force_n=0.0, shifts=[(2, 1)]), "specific_power", "2->1")
    assert c.status == "FAIL"
    assert "does not synchronize" in c.detail


# --------------------------------------------------------------------------- optional data

OPTIONAL_KEYS = ("friction_area", "cone_width", "ring_stress_per_force", "ring_yield_strength",
                 "tire_slip_wheel_torque")


def write_params_without(tmp_path, keys=OPTIONAL_KEYS):
    """A full copy of the antonini2016 set without the given optional keys (``base =`` cannot remove keys)."""
    src = Path(__file__).resolve().parents[1] / "src" / "synchrosim" / "params" / "data" / "antonini2016.toml"
    lines = [ln for ln in src.read_text(encoding="utf-8").splitlines()
             if not any(ln.startswith(f"{k} =") for k in keys)]
    path = tmp_path / "minimal.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    ps = load_params(path)
    for k in keys:
        sec = ps.vehicle if k == "tire_slip_wheel_torque" else ps.synchronizer
        assert getattr(sec, k) is None, k
    return path


def test_checks_without_optional_data_are_omitted(tmp_path):
    path = write_params_without(tmp_path)
    assert set(unavailable_checks(path)) == {"tire_slip", "ring_yield", "specific_power"}
    assert "friction_area" in unavailable_checks(path)["specific_power"]
    assert unavailable_checks(None) == {}
    checks = design_checks(path)
    assert len(checks) == 12 * 3 + 6
    assert {c.name for c in checks} == {"self_locking", "blocking_safety", "full_engagement", "engine_idle"}
    # the rest are evaluated as with the full set
    full = design_checks()
    for c in checks:
        f = pick(full, c.name, c.shift)
        assert (c.status, c.value, c.limit) == (f.status, f.value, f.limit)


def test_each_optional_datum_omits_only_its_check(tmp_path):
    for keys, gone in [(("tire_slip_wheel_torque",), {"tire_slip"}), (("ring_yield_strength",), {"ring_yield"}),
                       (("friction_area", "cone_width"), {"specific_power"})]:
        sub = tmp_path / gone.copy().pop()
        sub.mkdir()
        checks = design_checks(write_params_without(sub, keys), shifts=[(1, 2)])
        assert {c.name for c in checks} == set(NAMES) - gone, keys


def test_cli_check_without_optional_data(tmp_path):
    path = write_params_without(tmp_path)
    r = run_cli("check", "--json", "--params", path, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    names = {c["name"] for c in doc["checks"]}
    assert names == {"self_locking", "blocking_safety", "full_engagement", "engine_idle"}
    assert all(c["value"] is not None for c in doc["checks"] if c["name"] == "self_locking")


# --------------------------------------------------------------------------- coverage of the gearbox

def test_every_adjacent_shift_up_and_down_has_every_check(checks):
    ps = load_params()
    assert ps.gearbox.n_gears == 7                      # Appendix C: seven ratios
    shifts = [f"{g}->{g + 1}" for g in range(1, 7)] + [f"{g + 1}->{g}" for g in range(1, 7)]
    assert sorted({c.shift for c in checks}) == sorted(shifts)
    assert len(checks) == 12 * 6 + 6
    for s in shifts:
        up = int(s[0]) < int(s[-1])
        assert sorted(c.name for c in checks if c.shift == s) == sorted(NAMES if up else DOWN_NAMES), s
    assert gearbox_shifts(ps) == [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7),
                                  (2, 1), (3, 2), (4, 3), (5, 4), (6, 5), (7, 6)]


def test_skip_shifts_from_a_parameter_file(tmp_path):
    path = tmp_path / "skip.toml"
    path.write_text(textwrap.dedent("""\
        base = "antonini2016"
        [gearbox]
        skip_shifts = [[1, 3]]
    """), encoding="utf-8")
    checks = design_checks(path)
    assert len(checks) == 13 * 6 + 6
    skip = [c for c in checks if c.shift == "1->3"]
    assert sorted(c.name for c in skip) == sorted(NAMES)
    fe = pick(checks, "full_engagement", "1->3")
    # target = 9000 rpm * r3 / r1 (thesis 6.4's rule) with r = 3.077, 1.626 (Appendix C)
    assert fe.extra["target_engine_rpm"] == pytest.approx(9000.0 * 1.626 / 3.077, rel=1e-9)
    # the base's ratios were kept
    assert pick(checks, "full_engagement", "1->2").limit == pytest.approx(3397.0, abs=1.0)


def test_explicit_shifts_and_bad_shifts():
    checks = design_checks(shifts=[(3, 1)])
    assert {c.shift for c in checks} == {"3->1"} and len(checks) == 7
    for bad in ([(1, 1)], [(0, 2)], [(1, 8)]):
        with pytest.raises(InputError, match="gears must be different"):
            design_checks(shifts=bad)
    for bad in ([1], [(1, 2, 3)], [(1,)], 12, "12", [(1.5, 2)], [("1", "2")]):
        with pytest.raises(InputError, match="shifts"):
            design_checks(shifts=bad)
    with pytest.raises(InputError, match="empty"):
        design_checks(shifts=[])
    assert {c.shift for c in design_checks(shifts=[[2, 3]])} == {"2->3"}     # lists as pairs
    with pytest.raises(InputError, match="fork_force_n"):
        design_checks(fork_force_n=-1.0)
    with pytest.raises(InputError, match="mu_cone"):
        design_checks(mu_cone=0.0)


@pytest.mark.parametrize("kwargs", [{}, {"mu_cone": 0.12}, {"fork_force_n": 3500.0, "mu_cone": 0.09},
                                    {"fork_force_n": 0.0}, {"fork_force_n": 20000.0, "delta_rpm": 100.0}])
def test_statuses_and_the_sign_of_margins(kwargs):
    checks = design_checks(**kwargs)
    assert checks and all(isinstance(c, Check) for c in checks)
    for c in checks:
        assert c.status in STATUSES, c
        if c.status == "FAIL":
            # a failed check is not inside its limit (NaN: no value, e.g. a shift that never synchronizes)
            assert not c.margin > 0, c
        else:
            # PASS and WARN are inside the limit, for every check
            assert c.margin >= 0, c
    # the table and the JSON cover every check
    table = checks_table(checks)
    assert len(table.splitlines()) == len(checks) + 3
    counts = {s: sum(c.status == s for c in checks) for s in STATUSES}
    assert f"{counts['PASS']} PASS, {counts['WARN']} WARN, {counts['FAIL']} FAIL" in table
    doc = checks_to_json(checks)
    json.dumps(doc, allow_nan=False)          # NaN/inf become null: strict JSON
    assert len(doc["checks"]) == len(checks)


# --------------------------------------------------------------------------- CLI

def run_cli(*args, cwd):
    return subprocess.run(CLI + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "MPLBACKEND": "Agg"})


def test_cli_check_json_exits_0_even_with_failures(tmp_path):
    r = run_cli("check", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    checks = doc["checks"]
    assert isinstance(checks, list) and len(checks) == 78
    for c in checks:
        assert {"name", "shift", "status", "value", "limit", "unit", "margin"} <= set(c), c
        assert c["status"] in STATUSES
    assert {c["name"] for c in checks} == set(DOWN_NAMES)
    # thesis 6.4: 1500 N is below the minimum force for full engagement -> there are failures
    assert any(c["status"] == "FAIL" for c in checks)
    fe = [c for c in checks if c["name"] == "full_engagement" and c["shift"] == "1->2"][0]
    assert fe["limit"] == pytest.approx(3397.0, abs=1.0)
    assert fe["status"] == "FAIL"
    sl = [c for c in checks if c["name"] == "self_locking"]
    assert all(c["status"] == "PASS" for c in sl)       # mu 0.10 < tan(6.55 deg)


def test_cli_check_strict_exits_1_on_failure(tmp_path):
    r = run_cli("check", "--strict", cwd=tmp_path)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert "FAIL" in r.stdout


def test_cli_check_mu_012_fails_self_locking(capsys):
    rc, out, err = _call(capsys, "check", "--mu", "0.12", "--json")
    assert rc == 0, err
    doc = json.loads(out)
    assert doc["mu_cone"] == 0.12
    sl = [c for c in doc["checks"] if c["name"] == "self_locking"]
    assert len(sl) == 12
    assert all(c["status"] == "FAIL" for c in sl)     # Eq. 5: 0.12 > tan(6.55 deg) = 0.1148
    assert all(c["margin"] < 0 for c in sl)


def test_cli_check_strict_exits_0_when_nothing_fails(tmp_path, capsys):
    # a much bigger friction area brings every specific power below 1.0 W/mm^2 at 3500 N (above the 3397 N
    # minimum of Eq. 7); mu 0.09 keeps the Eq. 5 check away from its warning band
    path = tmp_path / "big.toml"
    path.write_text(textwrap.dedent("""\
        base = "antonini2016"
        [synchronizer]
        friction_area = "60000 mm^2"
    """), encoding="utf-8")
    rc, out, err = _call(capsys, "check", "--params", path, "--force", "3500", "--mu", "0.09", "--strict")
    assert rc == 0, (out, err)
    assert " 0 FAIL" in out
    rc, out, err = _call(capsys, "check", "--params", path, "--force", "3000", "--mu", "0.09", "--strict")
    assert rc == 1                                   # 3000 N < 3397 N into 2nd


def test_cli_check_bad_input_exits_2(capsys):
    rc, out, err = _call(capsys, "check", "--mu", "-0.1")
    assert rc == 2 and "Traceback" not in err and "mu_cone" in err


def test_specific_power_passes_a_shift_with_no_speed_deficit():
    """A zero deficit synchronizes at t = 0 (SEED_NOTES 7): nothing is dissipated, so the
    specific-power check passes at 0 W/mm^2 instead of failing with 'does not synchronize'."""
    from synchrosim.analyses.design_checks import design_checks

    checks = [c for c in design_checks(delta_rpm=0.0) if c.name == "specific_power"]
    assert checks
    for c in checks:
        assert c.status == "PASS", c.detail
        assert c.value == 0.0
        assert "does not synchronize" not in c.detail


def test_design_checks_solve_without_pandas_as_solve_batch_does(tmp_path):
    """Issue 10: the design checks solve their shifts through solve_arrays on plain arrays (no DataFrame,
    no pandas), with the very numbers solve_batch gives for the same rows at the design conditions."""
    import numpy as np

    from synchrosim.api import solve_batch

    code = textwrap.dedent("""
        import sys
        from synchrosim.analyses.design_checks import design_checks, scenario_warnings
        design_checks(shifts=[(1, 2), (3, 2)])
        scenario_warnings(mu_cone=2.0)
        print("PANDAS=" + str("pandas" in sys.modules))
    """)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "PANDAS=False" in r.stdout, r.stdout

    p = load_params()
    shifts = gearbox_shifts(p)
    checks = design_checks(p)
    des = p.design
    starts = [des.upshift_engine_speed if b > a else des.downshift_engine_speed for a, b in shifts]
    df = solve_batch({"shift_from": np.array([a for a, _ in shifts]), "shift_to": np.array([b for _, b in shifts]),
                      "engine_rpm": np.array(starts) / RPM, "delta_rpm": p.scenario.speed_deficit / RPM,
                      "fork_force_n": p.scenario.fork_force, "mu_cone": p.synchronizer.mu_cone}, params=p)
    sp = {c.shift: c for c in checks if c.name == "specific_power"}
    idle = {c.shift: c for c in checks if c.name == "engine_idle"}
    assert len(sp) == len(shifts) and idle
    for k, (a, b) in enumerate(shifts):
        c = sp[f"{a}->{b}"]
        assert c.extra["t_sync_s"] == float(df["t_sync_s"][k])
        if c.value != 0.0:     # 0: no deficit, nothing dissipated (set so by the check itself)
            assert c.value == float(df["specific_power_w_mm2"][k])
        if f"{a}->{b}" in idle:
            assert idle[f"{a}->{b}"].value == float(df["engine_rpm_min"][k])
            assert idle[f"{a}->{b}"].extra["shift_status"] == str(df["status"][k])
