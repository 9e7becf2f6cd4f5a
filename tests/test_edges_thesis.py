"""Where the thesis and synchrosim must agree at the edges (issue 8, thesis 7.2, SEED_NOTES 10).

- The lowest engine speed of a shift (``engine_rpm_min``): a downshift below
  the force threshold "synchronizes" only after the engine has fallen far
  below any idle speed.
- The design check ``engine_idle``.
- The threshold force F* below which the speed gap first grows, exactly from
  the torque balance at t = 0 (Eqs. 1-2), checked against a numerical root of
  the initial gap rate of the independent reference model
  (``tests/reference_model.py``, typed from the thesis) and of synchrosim's own
  exact speed traces.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

sys.path.insert(0, os.path.dirname(__file__))
from reference_model import ReferenceShift, reference_shift  # noqa: E402

from synchrosim import design_checks, simulate_shift, solve_batch  # noqa: E402
from synchrosim.analyses.threshold import initial_gap_rate, threshold_force, threshold_force_from  # noqa: E402
from synchrosim.api import OUTPUT_COLUMNS  # noqa: E402
from synchrosim.errors import InputError  # noqa: E402
from synchrosim.model import RPM, shift_coefficients  # noqa: E402
from synchrosim.params import load_params  # noqa: E402
from synchrosim.solvers.closed_form import speed_traces  # noqa: E402

R1, R2 = 3.077, 2.185      # Appendix C: ratios of 1st and 2nd gear


# --------------------------------------------------------------------------- lowest engine speed

def test_below_threshold_downshift_reports_its_lowest_engine_speed():
    # issue 8: the 2->1 shift from 2000 rpm at 1000 N "synced at 4.46 s after the engine has fallen to ~490 rpm"
    r = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=1000, traces=False)
    assert r.status == "synced" and round(r.t_sync, 2) == 4.46
    assert 480.0 < r.engine_rpm_min < 500.0
    # constant force: the gear speed is monotone, so the minimum is the end (it falls all the way)
    assert r.engine_rpm_min == pytest.approx(r.engine_rpm_end, rel=1e-12)
    # independent reference model (Appendix C typed again, solve_ivp): the speed at the sync instant
    ref = reference_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=1000)
    assert ref.status == "synced"
    assert r.engine_rpm_min == pytest.approx(ref.omega_gear_end * R1 / RPM, rel=1e-7)
    # the default idle speed is an assumption: 800 rpm (thesis gives none)
    assert r.engine_idle_rpm == pytest.approx(800.0, rel=1e-12)
    assert r.engine_below_idle is True
    d = r.to_dict()
    assert d["engine_rpm_min"] == pytest.approx(r.engine_rpm_min) and d["engine_below_idle"] is True
    assert d["engine_idle_rpm"] == pytest.approx(800.0)
    json.dumps(d, allow_nan=False)
    text = r.summary()
    assert "lowest engine speed" in text and "488.8 rpm" in text
    assert "engine below idle (800 rpm) before sync" in text


@pytest.mark.parametrize("case, where", [
    ((1, 2, 9000.0, 500.0, 1500.0), "end"),      # upshift: the engine is braked down to the hub (Fig. 5-4)
    ((2, 1, 2000.0, 100.0, 2000.0), "start"),    # case-study downshift: the engine is accelerated
    ((2, 1, 2000.0, 500.0, 1000.0), "end"),      # below the threshold: it falls until the speeds meet
])
def test_constant_force_minimum_is_min_of_start_and_end(case, where):
    a, b, rpm, delta, force = case
    r = simulate_shift(a, b, engine_rpm=rpm, delta_rpm=delta, fork_force_n=force, n_points=2000)
    direction = 1.0 if b > a else -1.0
    start = rpm * [R1, R2][b - 1] / [R1, R2][a - 1] + direction * delta    # w_g0 r_to (Appendix C)
    expected = start if where == "start" else r.engine_rpm_end
    assert r.engine_rpm_min == pytest.approx(min(start, r.engine_rpm_end), rel=1e-12)
    assert r.engine_rpm_min == pytest.approx(expected, rel=1e-12)
    # and it is the minimum of the trace (a 1-D autonomous ODE is monotone)
    trace = r.omega_gear * [R1, R2][b - 1] / RPM
    assert r.engine_rpm_min == pytest.approx(trace.min(), rel=1e-9)
    # the ODE solver agrees
    o = simulate_shift(a, b, engine_rpm=rpm, delta_rpm=delta, fork_force_n=force, solver="ode", traces=False)
    assert o.engine_rpm_min == pytest.approx(r.engine_rpm_min, rel=1e-7)


def test_time_varying_force_minimum_comes_from_the_trajectory():
    # force ramps from 0: the engine first falls under its drag, then the cone torque lifts it
    times, forces = [0.0, 0.5, 1.0], [0.0, 3000.0, 1000.0]
    r = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=(times, forces), n_points=2)
    assert r.status == "synced"
    start = 2000.0 * R1 / R2 - 100.0
    # the minimum is inside the run, below both ends: min(start, end) would be wrong here
    assert r.engine_rpm_min < min(start, r.engine_rpm_end) - 100.0
    # oracle: the reference model (thesis constants typed again) integrated densely with scipy
    m = ReferenceShift(2, 1, engine_rpm=2000, delta_rpm=100,
                       fork_force_n=lambda t: float(np.interp(t, times, forces)))
    sol = solve_ivp(m._rhs_speeds, (0.0, 0.5), [m.wg0, m.wh0, 0, 0, 0, 0], method="DOP853", rtol=1e-12,
                    atol=1e-10, dense_output=True, max_step=1e-3)
    grid = np.linspace(0.0, 0.5, 500_001)
    ref_min = sol.sol(grid)[0].min() * R1 / RPM
    assert r.engine_rpm_min == pytest.approx(ref_min, abs=1e-6 * ref_min)
    # at the minimum the gear's rate is zero: c_s F(t) = tau_D,g(w_g) (Eq. 2), here about 2242 rpm
    assert 2200.0 < r.engine_rpm_min < 2300.0
    # a dense trace of the same run agrees too (the value does not depend on n_points)
    dense = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=(times, forces), n_points=100_001)
    assert dense.engine_rpm_min == pytest.approx(r.engine_rpm_min, rel=1e-12)
    assert dense.omega_gear.min() * R1 / RPM >= r.engine_rpm_min - 1e-6


def test_batch_reports_the_lowest_engine_speed():
    assert "engine_rpm_min" in OUTPUT_COLUMNS
    assert OUTPUT_COLUMNS.index("engine_rpm_min") == OUTPUT_COLUMNS.index("engine_rpm_end") + 1
    cases = {"shift_from": [2, 2, 1, 2], "shift_to": [1, 1, 2, 1], "engine_rpm": [2000.0, 2000.0, 9000.0, 2000.0],
             "delta_rpm": [100.0, 100.0, 500.0, 100.0], "fork_force_n": [1000.0, 2000.0, 1500.0, 0.0]}
    df = solve_batch(cases)
    for i in range(3):
        r = simulate_shift(cases["shift_from"][i], cases["shift_to"][i], engine_rpm=cases["engine_rpm"][i],
                           delta_rpm=cases["delta_rpm"][i], fork_force_n=cases["fork_force_n"][i], traces=False)
        assert df["engine_rpm_min"][i] == pytest.approx(r.engine_rpm_min, rel=1e-12)
    # at 0 N the engine stalls before the speeds meet: its lowest speed is 0 (and never -0.0)
    assert df["status"][3] == "never_synchronizes"
    assert df["engine_rpm_min"][3] == 0.0 and math.copysign(1.0, df["engine_rpm_min"][3]) == 1.0


def test_cli_batch_has_the_engine_rpm_min_column(tmp_path):
    src = tmp_path / "cases.csv"
    src.write_text("shift_from,shift_to,engine_rpm,delta_rpm,fork_force_n\n2,1,2000,100,1000\n", encoding="utf-8")
    out = tmp_path / "out.csv"
    r = subprocess.run([sys.executable, "-m", "synchrosim.cli", "batch", str(src), "-o", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    assert 480.0 < df["engine_rpm_min"][0] < 500.0


# --------------------------------------------------------------------------- design check

def _idle(checks, shift):
    found = [c for c in checks if c.name == "engine_idle" and c.shift == shift]
    assert len(found) == 1, (shift, len(found))
    return found[0]


def test_engine_idle_check_fails_below_the_threshold_force():
    checks = design_checks(fork_force_n=1000.0, delta_rpm=100.0)
    c = _idle(checks, "2->1")
    assert c.status == "FAIL" and c.unit == "rpm"
    assert c.limit == pytest.approx(800.0, rel=1e-12)
    r = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=1000, traces=False)
    assert c.value == pytest.approx(r.engine_rpm_min, rel=1e-12)
    assert c.margin == pytest.approx(c.value - 800.0)
    assert c.extra["threshold_force_n"] == pytest.approx(threshold_force(2, 1, engine_rpm=2000, delta_rpm=100))
    assert "below the threshold" in c.detail and "idle" in c.detail
    # downshifts only (the design downshift speed, 2000 rpm, section 5.2); upshifts have no such check
    assert {x.shift for x in checks if x.name == "engine_idle"} == {f"{g + 1}->{g}" for g in range(1, 7)}


def test_engine_idle_check_passes_at_the_design_force_and_follows_the_idle_parameter(tmp_path):
    # at the design 1500 N the 2->1 shift from 2000 rpm never falls below its start, 2816 - 500 rpm
    c = _idle(design_checks(), "2->1")
    assert c.status == "PASS"
    assert c.value == pytest.approx(2000.0 * R1 / R2 - 500.0, rel=1e-9)
    path = tmp_path / "idle.toml"
    path.write_text(textwrap.dedent("""\
        base = "antonini2016"
        [vehicle]
        engine_idle_speed = "2400 rpm"
    """), encoding="utf-8")
    c = _idle(design_checks(path), "2->1")
    assert c.limit == pytest.approx(2400.0, rel=1e-12) and c.status == "FAIL"


# --------------------------------------------------------------------------- threshold force

FIG5_6 = [(2, 1, 2000.0, d) for d in (10.0, 100.0, 500.0)]
FIG5_7 = [(2, 1, rpm, d) for rpm in (1000.0, 2500.0, 4000.0) for d in (10.0, 500.0)]


def _reference_gap_rate(a, b, rpm, delta, force):
    """d(w_g - w_h)/dt at t = 0 from the independent reference model's right-hand side (Eqs. 1-2)."""
    m = ReferenceShift(a, b, engine_rpm=rpm, delta_rpm=delta, fork_force_n=force)
    d = m._rhs_speeds(0.0, [m.wg0, m.wh0, 0.0, 0.0, 0.0, 0.0])
    return d[0] - d[1]


def _coefficients(ps, a, b, rpm, delta):
    """synchrosim's Eqs. (1)-(2) coefficients for one shift of the production synchronizer (5.1.2)."""
    one = lambda v: np.array([v], dtype=float)  # noqa: E731
    return shift_coefficients(ps, np.array([a]), np.array([b]), one(rpm * RPM), one(delta * RPM), one(0.10),
                              one(0.0841), one(3))


def _trace_gap_rate(c, force, h=1e-5):
    """The same from synchrosim's exact constant-force speed traces, by a one-sided 3-point difference."""
    t = np.array([0.0, h, 2.0 * h])
    wg, wh = speed_traces(t, c.omega_gear0[0], c.omega_hub0[0], *[float(np.ravel(x)[0]) for x in c.kernel_args(force)])
    g = wg - wh
    return (-3.0 * g[0] + 4.0 * g[1] - g[2]) / (2.0 * h)


@pytest.mark.parametrize("scenario", FIG5_6 + FIG5_7)
def test_threshold_force_is_the_root_of_the_initial_gap_rate(scenario):
    a, b, rpm, delta = scenario
    f_star = threshold_force(a, b, engine_rpm=rpm, delta_rpm=delta)
    assert 900.0 < f_star < 1600.0
    # numerical root of the reference model's initial gap rate (brentq on [0, 10 kN])
    root = brentq(lambda f: _reference_gap_rate(a, b, rpm, delta, f), 0.0, 10_000.0, xtol=1e-10, rtol=1e-14)
    assert f_star == pytest.approx(root, rel=1e-9)
    # and of the initial rate of synchrosim's own speed traces (finite differences: looser)
    ps = load_params()
    c = _coefficients(ps, a, b, rpm, delta)
    root2 = brentq(lambda f: _trace_gap_rate(c, f), 0.0, 10_000.0, xtol=1e-8)
    assert f_star == pytest.approx(root2, rel=1e-5)
    # the closed form's rate is linear in F and agrees with the reference
    for f in (0.0, 1000.0, 3000.0):
        assert float(initial_gap_rate(c, f)[0]) == pytest.approx(_reference_gap_rate(a, b, rpm, delta, f),
                                                                 rel=1e-10, abs=1e-9)
    # sign: a downshift's gap w_g - w_h < 0 grows (rate < 0) just below F*, shrinks (rate > 0) just above
    below, above = f_star * (1 - 1e-6), f_star * (1 + 1e-6)
    assert _reference_gap_rate(a, b, rpm, delta, below) < 0.0 < _reference_gap_rate(a, b, rpm, delta, above)
    assert float(initial_gap_rate(c, below)[0]) < 0.0 < float(initial_gap_rate(c, above)[0])


def test_just_below_the_threshold_the_gap_first_grows():
    f_star = threshold_force(2, 1, engine_rpm=2000, delta_rpm=100)
    gap0 = 100.0 * RPM / R1
    for force, grows in ((f_star - 5.0, True), (f_star + 5.0, False)):
        r = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=force, n_points=1001, horizon_s=10.0)
        k = np.searchsorted(r.time, 0.01)
        gap = abs(r.omega_gear[k] - r.omega_hub[k])
        assert bool(gap > gap0) is grows, (force, gap, gap0)
    # the example: 1000 N is below F* = 1179 N, so the engine falls before the speeds meet
    assert 1000.0 < f_star and round(f_star) == 1179


def test_threshold_force_closed_form_in_coefficients():
    # F* = -A/B, A = -tau_Dg(w_g0)/J_g + tau_Dh(w_h0)/J_h, B = -dir c_s (1/J_g + 1/J_h) + c_f/J_h,
    # typed from Eqs. 1-2, 4, 8 and Table 3 (thesis reflection)
    wh0 = 2000.0 * RPM / R2
    wg0 = wh0 - 100.0 * RPM / R1
    jg, jh = 0.1052 * R1 ** 2, 7.2028
    tdg = 0.1526 * R1 * wg0 + 35.0141 * R1
    tdh = 0.000137 * wh0 ** 2 + 0.01045 * wh0 + 9.5982
    c_s = 3 * 0.10 * 0.0841 / 2 / math.sin(math.radians(6.55))
    c_f = 0.12 * 0.11217 / 2
    a_ = -tdg / jg + tdh / jh
    b_ = c_s * (1 / jg + 1 / jh) + c_f / jh
    assert threshold_force(2, 1, engine_rpm=2000, delta_rpm=100) == pytest.approx(-a_ / b_, rel=1e-12)


def test_threshold_force_arrays_upshifts_and_errors():
    d = np.array([0.0, 100.0, 500.0])
    f = threshold_force(2, 1, engine_rpm=2000, delta_rpm=d)
    assert f.shape == (3,) and np.all(np.diff(f) < 0)         # a larger deficit needs less force (tau_Dg falls)
    # F* is linear in the deficit (tau_D,g is linear in w_g)
    assert f[1] - f[0] == pytest.approx((f[2] - f[0]) / 5.0, rel=1e-9)
    # an upshift closes from the start at any force: F* <= 0
    assert threshold_force(1, 2, engine_rpm=9000, delta_rpm=500) < 0.0
    c = _coefficients(load_params(), 1, 2, 9000.0, 500.0)
    assert float(initial_gap_rate(c, 0.0)[0]) < 0.0                 # gap > 0 shrinks at F = 0 already
    assert np.isfinite(threshold_force_from(c)).all()
    with pytest.raises(InputError, match="shift_from"):
        threshold_force(9, 1, engine_rpm=2000, delta_rpm=100)
    with pytest.raises(InputError, match="engine_rpm"):
        threshold_force(2, 1, engine_rpm="fast", delta_rpm=100)
    with pytest.raises(InputError, match="delta_rpm"):
        threshold_force(2, 1, engine_rpm=2000, delta_rpm=-1.0)
