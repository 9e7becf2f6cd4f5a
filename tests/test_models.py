"""The model interface (synchrosim.models), the status vocabulary and the generic event solver.

References:
* constant force: the closed form (solvers/closed_form.py, exact solution of thesis
  Eqs. 1-2 at constant force; docs/model.md), both engine-drag reflections;
* ramps and tables: the specialized batched kernel (solvers/batched.py), itself held to an
  independent DOP853 reference at rtol 1e-13 in tests/test_batched_solver.py;
* the bouncing ball: its exact solution (free fall, t1 = sqrt(2 h0 / g), each bounce e v);
* a friction law mu = k mu_cone: at constant force it is the closed form with the
  synchronization torque times k (Eq. 4 is linear in mu), the fork torque unchanged.

Each model is compiled once per module (module-scoped fixtures; serial kernels except one
parallel-vs-serial check): the first solve of a model costs numba compilation (tens of seconds
on a loaded 2-core machine).

Run: .venv/bin/python -m pytest -q -x -p no:cacheprovider tests/test_models.py
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
import pytest
from numba import njit

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from reference_model import random_cases  # noqa: E402

from synchrosim import status as st  # noqa: E402
from synchrosim.errors import InputError  # noqa: E402
from synchrosim.model import RPM, shift_coefficients  # noqa: E402
from synchrosim.models import (Event, FrictionLaw, Mode, Model, ModelError, Output, Parameter, State,  # noqa: E402
                               TwoInertiaConePhase, bouncing_ball, scaled_constant_friction,
                               two_inertia_cone_phase)
from synchrosim.params import load_params  # noqa: E402
from synchrosim.solvers import batched, closed_form, generic  # noqa: E402

T_TOL = 1e-9          # issue 9: t_sync within 1e-9 relative
E_TOL = 1e-8          # energies (as tests/test_batched_solver.py)
REFLECTIONS = ("thesis", "consistent")
ENERGIES = ("cone_friction_energy", "fork_loss_energy", "engine_drag_energy", "car_drag_energy",
            "engine_kinetic_change", "car_kinetic_change")


def params_for(reflection):
    p = load_params()
    return p if reflection == "thesis" else p.replace(vehicle={"engine_drag_reflection": reflection})


def scenario(cases, reflection, model):
    col = {k: np.array([c[k] for c in cases], dtype=float) for k in cases[0]}
    args = (col["shift_from"].astype(int), col["shift_to"].astype(int), col["engine_rpm"] * RPM,
            col["delta_rpm"] * RPM, col["mu_cone"], col["cone_diameter_mm"] * 1e-3, col["n_cones"])
    pset = params_for(reflection)
    return shift_coefficients(pset, *args), model.scenario_parameters(pset, *args), col["fork_force_n"]


def rel(a, b, floor=0.0):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.abs(a - b) / np.maximum(np.abs(b), floor)


def constant(force):
    """A per-row constant force table."""
    f = np.asarray(force, dtype=float)
    return np.zeros((f.size, 1)), f.reshape(-1, 1)


@pytest.fixture(scope="module")
def model():
    return two_inertia_cone_phase()


@pytest.fixture(scope="module")
def ball():
    return bouncing_ball()


# --------------------------------------------------------------------------- status vocabulary

def test_status_vocabulary_is_defined_once():
    """closed_form and batched use synchrosim.status's tuples; codes 0-7 keep their meaning."""
    assert closed_form.STATUS_NAMES is st.STATUS_NAMES
    assert closed_form.REASON_TEXT is st.REASON_TEXT
    assert batched.REASON_TEXT is st.REASON_TEXT
    # the cone phase's four statuses keep codes 0-3 (tables written before keep their meaning); the
    # whole engagement's outcomes follow them
    assert st.STATUS_NAMES[:4] == st.CONE_STATUS_NAMES == ("synced", "not_synced_within_horizon",
                                                           "never_synchronizes", "invalid")
    assert st.STATUS_NAMES[4:] == ("engaged", "clash", "hang_up", "not_engaged_within_horizon")
    assert all(st.REASONS[c].status == st.STATUS_CODES[n] for n, c in
               (("engaged", st.END_STOP_REACHED), ("clash", st.BLOCKING_LOST), ("hang_up", st.STOPPED_AT_DOGS)))
    assert (closed_form.SYNCED, closed_form.NOT_WITHIN_HORIZON, closed_form.NEVER, closed_form.INVALID) == (0, 1, 2, 3)
    before = ("the speeds met", "the speeds meet only after the horizon",
              "the engine (gear side) stops before the speeds meet",
              "the vehicle (hub side) stops before the speeds meet",
              "the speed difference grows: the synchronizer cannot close it",
              "the speeds settle at different values and never meet", "invalid input",
              "the speeds had not met at the horizon (the force varies beyond it: the later outcome is not decided)")
    assert st.REASON_TEXT[:8] == before
    assert len(set(st.REASON_NAMES)) == len(st.REASONS) == len(set(st.REASON_TEXT))
    assert st.reason_code("engine_stalls") == 2 and st.status_code("synced") == 0
    with pytest.raises(InputError, match="not a status; choose one of: synced"):
        st.status_code("sincd")
    with pytest.raises(InputError, match="not a reason"):
        st.reason_code(99)


# --------------------------------------------------------------------------- two-inertia model

def test_two_inertia_model_declares_itself(model):
    assert model.state_names == ("dw_gear", "dw_hub", "cone_friction_energy", "fork_loss_energy",
                                 "engine_drag_energy", "car_drag_energy", "ring_heating", "cone_heating",
                                 "ring_heat_to_oil", "cone_heat_to_oil")
    u = model.units()
    assert u["dw_gear"] == "rad/s" and u["cone_friction_energy"] == "J" and u["sync_torque"] == "N m"
    assert u["gear_inertia"] == "kg m^2" and u["mu_cone"] == "-" and u["cone_power"] == "W"
    assert model.event_names == ("sync", "gear_stop", "hub_stop")
    assert [ev.terminal for ev in model.events] == [True, True, True]
    assert model.event_status == (st.SYNCED, st.NEVER, st.NEVER)
    assert model.event_reason == (st.SPEEDS_MET, st.ENGINE_STALLS, st.VEHICLE_STOPS)
    assert model.parameter_names[-1] == "mu_cone"           # the friction law's parameter
    assert model.outlook is not None                        # constant law: the closed form decides later-vs-never
    assert two_inertia_cone_phase() is model                # one instance per law: compiled once


@pytest.mark.parametrize("reflection", REFLECTIONS)
def test_constant_force_matches_closed_form(model, reflection):
    """300 random shifts over all gear pairs (forces 200-5000 N), horizons 0.51 s and 10 s:
    every status and reason is the closed form's, t_sync within 1e-9, stall times, end speeds and
    energies within 1e-8 (measured: 3e-13 for t_sync, 1e-12 for the energies)."""
    cases = random_cases(300, seed=91 if reflection == "thesis" else 92)
    c, P, force = scenario(cases, reflection, model)
    seen = set()
    for h in (0.51, 10.0):
        ref = closed_form.solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), h)
        run = generic.solve(model, P, constant(force), h, parallel=False)
        np.testing.assert_array_equal(run.status_code, ref["status"])
        np.testing.assert_array_equal(run.reason_code, ref["reason"])
        seen.update(run.status)
        synced = ref["status"] == st.SYNCED
        assert synced.sum() >= 150
        assert np.max(rel(run.t_sync[synced], ref["t_sync"][synced])) <= T_TOL
        assert np.all(np.isnan(run.t_sync[~synced]))
        np.testing.assert_array_equal(run.t_end[synced], run.t_sync[synced])
        at_h = ref["t_end"] == h
        np.testing.assert_array_equal(run.t_end[at_h], h)
        # a stall integrated over up to 10 s: its time to 1e-8 (measured 1.3e-9 at rtol 1e-10; the
        # closed form is exact, the integration's global error grows with the length of the run)
        assert np.max(rel(run.t_end[~at_h], ref["t_end"][~at_h])) <= 1e-8
        assert np.max(rel(run.final["omega_hub"], ref["omega_hub_end"])) <= 1e-8
        for key in ENERGIES:
            floor = 1e-6 * np.max(np.abs(ref[key]))
            assert np.max(rel(run.final[key], ref[key], floor)) <= E_TOL, key
        # the derived outputs agree with the states
        np.testing.assert_allclose(run.final["gap"], run.final["omega_gear"] - run.final["omega_hub"], atol=1e-9)
        np.testing.assert_allclose(run.final["energy_dissipated"],
                                   run.final["cone_friction_energy"] + run.final["fork_loss_energy"], rtol=1e-15)
        ev = run.terminal_event
        assert set(np.unique(ev[synced])) == {0}
        np.testing.assert_array_equal(run.t_event[synced], run.t_sync[synced])
    assert seen == {"synced", "not_synced_within_horizon", "never_synchronizes"}


def test_parallel_kernel_equals_serial(model):
    cases = random_cases(300, seed=93)
    _, P, force = scenario(cases, "thesis", model)
    a = generic.solve(model, P, constant(force), 0.51, parallel=False)
    b = generic.solve(model, P, constant(force), 0.51, parallel=True)
    np.testing.assert_array_equal(a.status_code, b.status_code)
    np.testing.assert_array_equal(a.t_end, b.t_end)
    for k in a.final:
        np.testing.assert_array_equal(a.final[k], b.final[k])


@pytest.mark.parametrize("reflection", REFLECTIONS)
def test_ramp_matches_specialized_kernel(model, reflection):
    """200 random ramp shifts (rise 0.5-40 ms, per-row tables), horizons 0.51 s and 10 s: the
    batched kernel's status and reason on every row, t_sync within 1e-9, energies within 1e-8
    (measured: 8e-12 and 1e-10)."""
    n = 200
    cases = random_cases(n, seed=94 if reflection == "thesis" else 95)
    rise = np.random.default_rng(96).uniform(0.5e-3, 40e-3, n)
    c, P, force = scenario(cases, reflection, model)
    table = (np.stack([np.zeros(n), rise], 1), np.stack([np.zeros(n), force], 1))
    seen = set()
    for h in (0.51, 10.0):
        ref = batched.solve_ramp_batch(*batched.coefficient_arrays(c), force, rise, h)
        run = generic.solve(model, P, table, h, parallel=False)
        np.testing.assert_array_equal(run.status_code, ref["status"])
        np.testing.assert_array_equal(run.reason_code, ref["reason"])
        seen.update(run.status)
        synced = ref["status"] == st.SYNCED
        assert np.max(rel(run.t_sync[synced], ref["t_sync"][synced])) <= T_TOL
        assert np.max(rel(run.t_end, ref["t_end"])) <= T_TOL
        for key in ENERGIES:
            floor = 1e-6 * np.max(np.abs(ref[key]))
            assert np.max(rel(run.final[key], ref[key], floor)) <= E_TOL, key
    assert seen == {"synced", "not_synced_within_horizon", "never_synchronizes"}


def test_a_crossing_and_recrossing_inside_one_step_is_found(model):
    """Two downshifts from benchmarks/bench_event.py's scenarios (seed 2016) whose gap reaches zero
    inside a long step (a few steps of ~0.3 s) and would be back on its side at the step's end:
    the guard's cubic Hermite dip finds them (the batched kernel's t_sync within 1e-9)."""
    cases = [dict(shift_from=3, shift_to=2, engine_rpm=7551.181307971232, delta_rpm=312.52857451295637,
                  fork_force_n=2201.082238192059, mu_cone=0.08668932714240268, cone_diameter_mm=77.7888912048561,
                  n_cones=3),
             dict(shift_from=5, shift_to=4, engine_rpm=6214.736683478644, delta_rpm=286.4540243416986,
                  fork_force_n=2125.0038677993857, mu_cone=0.05363057152347107, cone_diameter_mm=79.61810176546533,
                  n_cones=4)]
    rise = np.array([14.097551832033844e-3, 39.618561731338936e-3])
    c, P, force = scenario(cases, "thesis", model)
    ref = batched.solve_ramp_batch(*batched.coefficient_arrays(c), force, rise, 10.0)
    run = generic.solve(model, P, (np.stack([np.zeros(2), rise], 1), np.stack([np.zeros(2), force], 1)), 10.0)
    assert list(ref["status"]) == [st.SYNCED, st.SYNCED]
    assert list(run.status) == ["synced", "synced"]
    assert np.max(rel(run.t_sync, ref["t_sync"])) <= T_TOL
    assert np.all(run.n_steps <= 20)


def test_shared_table_scaled_per_row_matches_specialized_kernel(model):
    """One force table for all rows, scaled per row by the fork force (batched.solve_table_batch)."""
    n = 60
    cases = random_cases(n, seed=97)
    c, P, force = scenario(cases, "thesis", model)
    times = np.array([0.0, 2e-3, 5e-3, 12e-3, 30e-3])
    shape = np.array([0.0, 0.6, 0.4, 1.0, 0.8])        # normalized to 1
    for h in (0.02, 0.51):
        ref = batched.solve_table_batch(*batched.coefficient_arrays(c), times, shape, h, scale=force)
        run = generic.solve(model, P, (times, shape), h, scale=force, parallel=False)
        np.testing.assert_array_equal(run.status_code, ref["status"])
        np.testing.assert_array_equal(run.reason_code, ref["reason"])
        synced = ref["status"] == st.SYNCED
        assert synced.any()
        assert np.max(rel(run.t_sync[synced], ref["t_sync"][synced])) <= T_TOL


def test_traces_by_name_match_the_specialized_kernel(model):
    """One ramp shift with 400 trace points: speeds and force within 1e-9 of batched's traces;
    every output is traced, NaN after the end of the run."""
    cases = [dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0, mu_cone=0.1,
                  cone_diameter_mm=84.1, n_cones=3)]                # thesis 5.1.2's production synchronizer
    c, P, force = scenario(cases, "thesis", model)
    tt, ff = np.array([0.0, 20e-3]), np.array([0.0, force[0]])
    coef = [np.ravel(a)[0] if np.ndim(a) else a for a in batched.coefficient_arrays(c)]
    ref = batched.solve_piecewise_traces(*coef, tt, ff, 0.51)
    assert ref["status"] == "synced"
    grid = np.linspace(0.0, ref["t_sync"] * (1 - 1e-9), 400)
    grid = np.append(grid, ref["t_sync"] * 1.01)       # one point after the end
    ref = batched.solve_piecewise_traces(*coef, tt, ff, 0.51, trace_times=grid[:-1])
    run = generic.solve(model, P, (tt, ff), 0.51, trace_times=grid)
    assert set(run.traces) == set(model.state_names + model.output_names)
    for name, key in (("omega_gear", "omega_gear"), ("omega_hub", "omega_hub"), ("fork_force", "fork_force")):
        v = run.traces[name][0]
        assert np.all(np.isfinite(v[:-1])) and np.isnan(v[-1])
        np.testing.assert_allclose(v[:-1], ref[key], rtol=1e-9, atol=1e-9)
    t, gap = run.trace("gap")
    assert t.size == 400 and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(gap, run.traces["omega_gear"][0][:-1] - run.traces["omega_hub"][0][:-1], atol=1e-9)
    ts = run.traces["sync_torque"][0][:-1]
    np.testing.assert_allclose(ts, P[0, model.parameter_index("sync_lever")] * P[0, model.parameter_index("mu_cone")]
                               * run.traces["fork_force"][0][:-1], rtol=1e-14)
    log = run.events(0)
    assert len(log) == 1 and log[0].name == "sync" and log[0].time == run.t_sync[0]
    assert abs(log[0].before["dw_gear"] - log[0].before["dw_hub"] + P[0, 0]) <= 1e-9 * abs(P[0, 0])


def test_specific_power_is_dissipated_energy_over_area_and_time(model):
    cases = random_cases(20, seed=99)
    _, P, force = scenario(cases, "thesis", model)
    run = generic.solve(model, P, constant(force), 0.51, parallel=False)
    area = P[:, model.parameter_index("friction_area")]
    assert np.all(area > 0)                 # the thesis set has a cone width: A = n pi D b
    sp = run.specific_power
    ok = run.status_code == st.SYNCED
    np.testing.assert_allclose(sp[ok], run.final["energy_dissipated"][ok] / (area[ok] * run.t_sync[ok]), rtol=1e-15)
    assert np.all(np.isnan(sp[~ok]))
    assert set(run.energies) == {"cone_friction_energy", "fork_loss_energy", "engine_drag_energy", "car_drag_energy",
                                 "engine_kinetic_change", "car_kinetic_change", "energy_dissipated",
                                 "ring_heat_to_oil", "cone_heat_to_oil"}


def test_invalid_rows_and_zero_gap(model):
    """A row that valid() rejects is ``invalid`` (reason invalid input); a zero gap syncs at t = 0,
    as the closed form."""
    cases = random_cases(3, seed=100)
    c, P, force = scenario(cases, "thesis", model)
    P = P.copy()
    P[1, model.parameter_index("gear_inertia")] = -1.0
    P[2, model.parameter_index("gap0")] = 0.0
    run = generic.solve(model, P, constant(force), 0.51, parallel=False)
    assert list(run.status) == ["synced", "invalid", "synced"]
    assert run.reason[1] == "invalid input" and math.isnan(run.t_end[1])
    assert run.t_sync[2] == 0.0 and run.events(2)[0].name == "sync"


# --------------------------------------------------------------------------- friction law seam

@pytest.fixture(scope="module")
def scaled_model():
    return TwoInertiaConePhase(friction=scaled_constant_friction)


def test_friction_law_scaled_mu_is_the_closed_form_with_scaled_sync_torque(scaled_model):
    """mu = k mu_cone at constant force: the closed form with tau_s k times larger (Eq. 4 is linear
    in mu; the fork torque does not change), for k in [0.5, 2], both reflections: same statuses,
    t_sync within 1e-9; with k = 1 the default model's results."""
    k = np.random.default_rng(101).uniform(0.5, 2.0, 200)
    for reflection in REFLECTIONS:
        cases = random_cases(200, seed=102)
        pset = params_for(reflection)
        col = {key: np.array([cc[key] for cc in cases], dtype=float) for key in cases[0]}
        args = (col["shift_from"].astype(int), col["shift_to"].astype(int), col["engine_rpm"] * RPM,
                col["delta_rpm"] * RPM, col["mu_cone"], col["cone_diameter_mm"] * 1e-3, col["n_cones"])
        c = shift_coefficients(pset, *args)
        force = col["fork_force_n"]
        P = scaled_model.scenario_parameters(pset, *args, mu_factor=k)
        a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf = c.kernel_args(force)
        ref = closed_form.solve_constant_force(c.gap0, c.omega_hub0, a_g, b_g, j_g, k * ts, j_h, k2, k1, k0, tf,
                                               0.51)
        run = generic.solve(scaled_model, P, constant(force), 0.51, parallel=False)
        np.testing.assert_array_equal(run.status_code, ref["status"])
        np.testing.assert_array_equal(run.reason_code, ref["reason"])
        synced = ref["status"] == st.SYNCED
        assert synced.sum() > 100
        assert np.max(rel(run.t_sync[synced], ref["t_sync"][synced])) <= T_TOL
        np.testing.assert_allclose(run.final["mu_cone"], k * col["mu_cone"], rtol=1e-15)
        # the factor changes t_sync the way the closed form says: not the unscaled result
        plain = closed_form.solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), 0.51)
        both = synced & (plain["status"] == st.SYNCED) & (np.abs(k - 1) > 0.05)
        assert np.all(rel(run.t_sync[both], plain["t_sync"][both]) > 1e-3)
    P1 = scaled_model.scenario_parameters(pset, *args, mu_factor=1.0)
    one = generic.solve(scaled_model, P1, constant(force), 0.51, parallel=False)
    plain = closed_form.solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), 0.51)
    synced = plain["status"] == st.SYNCED
    assert np.max(rel(one.t_sync[synced], plain["t_sync"][synced])) <= T_TOL


def test_speed_dependent_law_has_no_closed_form_outlook():
    @njit
    def linear(v, pressure, temperature, q):
        return q[0] + q[1] * v

    law = FrictionLaw("linear_in_speed", linear, (Parameter("mu_cone", "-"), Parameter("mu_slope", "s/m")))
    m = TwoInertiaConePhase(friction=law)
    assert m.outlook is None and m.parameter_names[-2:] == ("mu_cone", "mu_slope")
    with pytest.raises(InputError, match="no parameter 'mu_slop'"):
        m.scenario_parameters(load_params(), 1, 2, 900.0, 50.0, 0.1, 0.0841, 3, mu_slop=0.0)


# --------------------------------------------------------------------------- a hybrid model

def test_bouncing_ball_event_log_matches_the_exact_solution(ball):
    """Two modes with resets: impacts at t1 + 2 v1 (e + ... + e^(k-1)) / g, apexes between them at
    height (e^k v1)^2 / (2 g); every logged state before and after to 1e-12."""
    g, h0, e = 9.81, 1.0, 0.5
    P = ball.parameter_array(h0=h0, g=g, e=e)
    t1 = math.sqrt(2.0 * h0 / g)
    v1 = g * t1
    horizon = t1 + 2.0 * v1 * (e + e ** 2 + e ** 3) / g + 0.5 * e ** 4 * v1 / g   # after the 4th impact, rising
    run = generic.solve(ball, P, None, horizon, trace_times=np.linspace(0.0, horizon, 101))
    assert run.status[0] == "not_synced_within_horizon"
    assert run.reason[0] == st.REASON_TEXT[st.HORIZON_REACHED]
    log = run.events(0)
    assert [x.name for x in log] == ["impact", "apex"] * 3 + ["impact"]
    assert [x.mode_before for x in log] == ["falling", "rising"] * 3 + ["falling"]
    assert [x.mode_after for x in log] == ["rising", "falling"] * 3 + ["rising"]
    t = t1
    for k in range(4):
        imp = log[2 * k]
        v = e ** k * v1                                      # speed at this impact
        assert imp.time == pytest.approx(t, rel=1e-13, abs=1e-13)
        assert imp.before["velocity"] == pytest.approx(-v, rel=1e-12)
        assert abs(imp.before["height"]) <= 1e-12
        assert imp.after == {"height": 0.0, "velocity": pytest.approx(e * v, rel=1e-12)}
        if k < 3:
            apex = log[2 * k + 1]
            assert apex.time == pytest.approx(t + e * v / g, rel=1e-13)
            assert apex.before["height"] == pytest.approx((e * v) ** 2 / (2 * g), rel=1e-12)
            assert apex.after["velocity"] == 0.0
        t += 2.0 * e * v / g
    assert run.mode_end[0] == ball.mode_names.index("rising")
    # traces: the exact height at every grid time
    tq, hq = run.trace("height")
    assert tq.size == 101

    def exact_height(tau):
        if tau <= t1:
            return h0 - 0.5 * g * tau ** 2
        s, v = t1, v1
        while True:
            v *= e
            flight = 2.0 * v / g
            if tau <= s + flight:
                d = tau - s
                return v * d - 0.5 * g * d * d
            s += flight

    np.testing.assert_allclose(hq, [exact_height(x) for x in tq], atol=1e-12)
    np.testing.assert_allclose(run.trace("specific_energy")[1][tq < t1], g * h0, rtol=1e-13)


def test_bouncing_ball_event_budget_stops_the_zeno_limit(ball):
    """Bounces accumulate at t1 + 2 e v1 / (g (1 - e)): the event budget ends the run there as invalid."""
    g, h0, e = 9.81, 1.0, 0.5
    run = generic.solve(ball, ball.parameter_array(h0=h0, g=g, e=e), None, 10.0, max_events=200)
    t1 = math.sqrt(2.0 * h0 / g)
    assert run.status[0] == "invalid" and run.reason[0] == st.REASON_TEXT[st.EVENT_BUDGET]
    assert run.t_end[0] == pytest.approx(t1 + 2.0 * e * g * t1 / (g * (1.0 - e)), rel=1e-9)
    assert len(run.events(0)) == 64 and run.n_events[0] == 201       # the log keeps the first 64


# --------------------------------------------------------------------------- invalid models and inputs

@njit
def _rhs1(t, y, p, force, dydt):
    dydt[0] = -y[0]


@njit
def _guard1(t, y, p, force):
    return y[0] - 0.5


@njit
def _reset1(t, y, p, force, y_new):
    y_new[0] = 1.0


def _plain_rhs(t, y, p, force, dydt):
    dydt[0] = 0.0


@njit
def _rhs_three(t, y, p):
    pass


def test_invalid_models_give_clear_errors():
    s = (State("x", "m"),)
    cases = [
        (dict(rhs=_plain_rhs), "rhs must be a numba @njit function"),
        (dict(rhs=_rhs_three), "must take 5 arguments"),
        (dict(rhs=_rhs1, events=[Event("e", _guard1, 2, status="synced", reason="speeds_met")]),
         "direction = 2; allowed: -1"),
        (dict(rhs=_rhs1, events=[Event("e", _guard1, -1)]), "needs a status"),
        (dict(rhs=_rhs1, events=[Event("e", _guard1, -1, status="done", reason="speeds_met")]),
         "'done' is not a status"),
        (dict(rhs=_rhs1, events=[Event("e", _guard1, -1, reset=_reset1, target="flying")]),
         "target = 'flying' is not a mode"),
        (dict(rhs=_rhs1, events=[Event("e", _guard1, -1, status="synced", reason="speeds_met"),
                                 Event("e", _guard1, 1, status="synced", reason="speeds_met")]),
         "event 'e' is declared twice"),
        (dict(rhs=_rhs1, outputs=[Output("x", "m", _guard1)]), "both a state and an output"),
        (dict(), "give either rhs"),
    ]
    for kw, msg in cases:
        with pytest.raises(ModelError, match=msg):
            Model("m", s, (Parameter("a", "1/s"),), **kw)
    with pytest.raises(ModelError, match="declares no states"):
        Model("m", (), (), rhs=_rhs1)
    with pytest.raises(ModelError, match="unit = 3"):
        Model("m", (State("x", 3),), (), rhs=_rhs1)
    with pytest.raises(ModelError, match="scale = 'b', which is not a parameter"):
        Model("m", (State("x", "m", scale="b"),), (Parameter("a", "1/s"),), rhs=_rhs1)
    with pytest.raises(ModelError, match="rhs and events .* or modes, not both"):
        Model("m", s, (), modes=(Mode("a", _rhs1),), rhs=_rhs1)
    with pytest.raises(ModelError, match="friction law 'bad'"):
        FrictionLaw("bad", lambda v, p, t, q: 0.1)
    assert issubclass(ModelError, InputError)


def test_invalid_solver_inputs_give_clear_errors(model, ball):
    P = ball.parameter_array(h0=1.0, g=9.81, e=0.5)
    with pytest.raises(InputError, match=r"has shape \(1, 2\); expected \(n, 3\) with columns h0, g, e"):
        generic.solve(ball, P[:, :2])
    with pytest.raises(InputError, match="no parameter 'g0'; did you mean 'g'"):
        ball.parameter_array(h0=1.0, g0=9.81, e=0.5)
    with pytest.raises(InputError, match="parameter\\(s\\) e missing"):
        ball.parameter_array(h0=1.0, g=9.81)
    with pytest.raises(InputError, match="rtol = 0.1 is outside the allowed range"):
        generic.solve(ball, P, rtol=0.1)
    with pytest.raises(InputError, match="horizon = -1 s is outside the allowed range > 0 s"):
        generic.solve(ball, P, horizon=-1.0)
    with pytest.raises(InputError, match="times must be strictly increasing"):
        generic.solve(ball, P, ([0.0, 0.0], [1.0, 2.0]))
    with pytest.raises(InputError, match="force_table has 3 rows for 1 scenarios"):
        generic.solve(ball, P, (np.zeros((3, 1)), np.ones((3, 1))))
    with pytest.raises(InputError, match="NaN or infinite"):
        generic.solve(ball, P, ([0.0], [math.nan]))
    with pytest.raises(InputError, match="trace_times"):
        generic.solve(ball, P, None, 1.0, trace_times=[0.2, 0.1])
    with pytest.raises(InputError, match="not a synchrosim.models.Model"):
        generic.solve("ball", P)
    with pytest.raises(InputError, match="mu_cone = 0 is outside the allowed range > 0"):
        model.from_coefficients(shift_coefficients(load_params(), 1, 2, 900.0, 50.0, 0.0, 0.0841, 3), 0.0, 0.1)


def test_a_row_whose_right_hand_side_is_nan_ends_invalid_at_once(ball):
    """A NaN parameter the model does not check: every step size gives NaN, so the row is invalid with
    the reason non_finite after 61 rejected steps, not after the whole step budget."""
    P = ball.parameter_array(h0=[1.0, 1.0], g=[9.81, math.nan], e=0.5)
    run = generic.solve(ball, P, None, 1.0)
    assert list(run.status) == ["not_synced_within_horizon", "invalid"]
    assert run.reason[1] == st.REASON_TEXT[st.NON_FINITE] and run.n_steps[1] == 61
