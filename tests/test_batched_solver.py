"""The batched event solver (synchrosim.solvers.batched) against an independent reference.

The reference is tests/reference_model.py: the thesis's Appendix C model typed
in again from the thesis (A. Antonini, MIT 2016, Table 3, Appendix C),
integrated with scipy DOP853 at rtol 1e-13, piecewise with every kink of the
force (the ramp's end, each table point) as a step boundary, and its events
polished by Newton iteration on error-controlled steps. For the consistent
engine-drag reflection (SEED_NOTES 1: tau_D,g = c1 r^2 w_g + c0 r) its gear
drag slope is set to c1 r^2. A force rise time of 0 must reproduce the closed
form (solvers/closed_form.py) bit for bit.

Run: .venv/bin/python -m pytest -q -x -p no:cacheprovider tests/test_batched_solver.py
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from reference_model import THESIS, ReferenceShift, energy_floor, random_cases, rel_err  # noqa: E402

from synchrosim.errors import InputError  # noqa: E402
from synchrosim.model import RPM, shift_coefficients  # noqa: E402
from synchrosim.params import load_params  # noqa: E402
from synchrosim.solvers import batched  # noqa: E402
from synchrosim.solvers.closed_form import STATUS_NAMES, solve_constant_force  # noqa: E402

#: t_sync within 1e-9 relative of the reference (issue 9); energies within 1e-8 (as test_reference.py).
T_TOL = 1e-9
E_TOL = 1e-8
LONG = 1.0e4            # the reference's first event decides every status (reference_model.compare_with_library)
REFLECTIONS = ("thesis", "consistent")
ENERGIES = {"cone_friction_energy": "cone_friction_energy", "fork_loss_energy": "fork_loss_energy",
            "engine_drag_energy": "engine_drag_energy", "car_drag_energy": "car_drag_energy"}


def params_for(reflection):
    p = load_params()
    return p if reflection == "thesis" else p.replace(vehicle={"engine_drag_reflection": reflection})


def coefficients(cases, reflection):
    col = {k: np.array([c[k] for c in cases], dtype=float) for k in cases[0]}
    return shift_coefficients(params_for(reflection), col["shift_from"].astype(int), col["shift_to"].astype(int),
                              col["engine_rpm"] * RPM, col["delta_rpm"] * RPM, col["mu_cone"],
                              col["cone_diameter_mm"] * 1e-3, col["n_cones"])


def coefficient_args(c):
    """The solver's coefficient arguments, from ShiftCoefficients."""
    return batched.coefficient_arrays(c)


def reference(case, force_fn, breakpoints, horizon, reflection):
    m = ReferenceShift(case["shift_from"], case["shift_to"], engine_rpm=case["engine_rpm"],
                       delta_rpm=case["delta_rpm"], fork_force_n=force_fn, mu_cone=case["mu_cone"],
                       cone_diameter_mm=case["cone_diameter_mm"], n_cones=case["n_cones"])
    if reflection == "consistent":
        m.cg1 = THESIS["c_eng_lin"] * m.r_et ** 2          # SEED_NOTES 1
    return m.run(horizon, breakpoints=breakpoints)


def expected_status(first, horizon):
    """Status at ``horizon`` from the reference's first event over a long run."""
    if first.status == "synced" and first.t_event <= horizon:
        return "synced"
    if first.status == "horizon":
        return None                                # undecided by the reference (not expected here)
    if first.t_event <= horizon:
        return "never_synchronizes"
    return "not_synced_within_horizon" if first.status == "synced" else "never_synchronizes"


def ramp_cases(n, seed):
    cases = random_cases(n, seed=seed)
    rng = np.random.default_rng(seed + 1)
    rise = rng.uniform(0.5e-3, 40e-3, n)
    return cases, rise


def check_against_reference(cases, force_fns, breakpoints, out_by_h, reflection):
    """Compare batch outputs (one dict per horizon) with the reference on every row."""
    n_synced = 0
    statuses = set()
    for i, case in enumerate(cases):
        first = reference(case, force_fns[i], breakpoints[i], LONG, reflection)
        assert first.status != "horizon", (i, case)
        for h, out in out_by_h.items():
            if abs(first.t_event - h) <= 1e-9 * h:
                continue                           # ambiguous at the horizon
            exp = expected_status(first, h)
            got = STATUS_NAMES[out["status"][i]]
            statuses.add(got)
            assert got == exp, (i, h, case, got, exp, first.status, first.t_event)
            if exp == "synced":
                n_synced += 1
                assert rel_err(out["t_sync"][i], first.t_event) <= T_TOL, (i, h, out["t_sync"][i], first.t_event)
                assert out["t_end"][i] == out["t_sync"][i]
                for key, attr in ENERGIES.items():
                    assert rel_err(out[key][i], getattr(first, attr), floor=energy_floor(first, key)) <= E_TOL, \
                        (i, key, out[key][i], getattr(first, attr))
                assert rel_err(out["omega_hub_end"][i], first.omega_hub_end) <= 1e-9
            else:
                assert math.isnan(out["t_sync"][i])
                if first.t_event <= h:             # a speed reached zero within the horizon
                    assert rel_err(out["t_end"][i], first.t_event) <= T_TOL
                else:
                    assert out["t_end"][i] == h
                    at_h = reference(case, force_fns[i], breakpoints[i], h, reflection)
                    assert at_h.status == "horizon"
                    assert rel_err(out["omega_gear_end"][i], at_h.omega_gear_end) <= 1e-9
                    assert rel_err(out["omega_hub_end"][i], at_h.omega_hub_end) <= 1e-9
                    for key, attr in ENERGIES.items():
                        assert rel_err(out[key][i], getattr(at_h, attr), floor=energy_floor(at_h, key)) <= E_TOL
    return n_synced, statuses


# --------------------------------------------------------------------------- ramp

@pytest.mark.parametrize("reflection", REFLECTIONS)
def test_ramp_matches_dop853_reference(reflection):
    """150 random shifts per reflection over all gear pairs, forces 200-5000 N, rise 0.5-40 ms:
    same status on every row at 0.51 s and 10 s, t_sync within 1e-9, energies within 1e-8."""
    cases, rise = ramp_cases(150, seed=9 if reflection == "thesis" else 10)
    c = coefficients(cases, reflection)
    force = np.array([k["fork_force_n"] for k in cases])
    out_by_h = {h: batched.solve_ramp_batch(*coefficient_args(c), force, rise, h) for h in (0.51, 10.0)}
    fns = [(lambda t, f=f, r=r: f * min(t / r, 1.0)) for f, r in zip(force, rise)]
    n_synced, statuses = check_against_reference(cases, fns, [(r,) for r in rise], out_by_h, reflection)
    assert n_synced >= 150
    assert "synced" in statuses and "not_synced_within_horizon" in statuses


def test_ramp_statuses_stall_and_horizon_inside_ramp():
    """Rows chosen to end every way: a weak downshift whose engine stalls, a horizon inside
    the ramp (later sync or never decided after the ramp), a sync inside the ramp."""
    base = dict(mu_cone=0.1, cone_diameter_mm=84.1, n_cones=3)
    cases = [
        dict(base, shift_from=2, shift_to=1, engine_rpm=2000.0, delta_rpm=1000.0, fork_force_n=200.0),
        dict(base, shift_from=2, shift_to=1, engine_rpm=1500.0, delta_rpm=900.0, fork_force_n=300.0),
        dict(base, shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0),
        dict(base, shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=5.0, fork_force_n=5000.0),
        dict(base, shift_from=3, shift_to=2, engine_rpm=3000.0, delta_rpm=50.0, fork_force_n=2000.0),
        dict(base, shift_from=2, shift_to=1, engine_rpm=1500.0, delta_rpm=900.0, fork_force_n=250.0),
        dict(base, shift_from=2, shift_to=1, engine_rpm=1500.0, delta_rpm=900.0, fork_force_n=300.0),
    ]
    rise = np.array([40e-3, 30e-3, 40e-3, 40e-3, 20e-3, 10e-3, 1.0])   # the last: the engine stalls mid-ramp
    for reflection in REFLECTIONS:
        c = coefficients(cases, reflection)
        force = np.array([k["fork_force_n"] for k in cases])
        out_by_h = {h: batched.solve_ramp_batch(*coefficient_args(c), force, rise, h)
                    for h in (2e-3, 15e-3, 0.51, 10.0)}
        fns = [(lambda t, f=f, r=r: f * min(t / r, 1.0)) for f, r in zip(force, rise)]
        _, statuses = check_against_reference(cases, fns, [(r,) for r in rise], out_by_h, reflection)
        assert statuses == {"synced", "not_synced_within_horizon", "never_synchronizes"}
        long = out_by_h[10.0]
        assert long["reason"][6] == 2 and long["t_end"][6] < rise[6]        # engine stops during the ramp
        assert long["reason"][0] == 2 and long["t_end"][0] > rise[0]        # ... after it (closed form)
        assert out_by_h[2e-3]["reason"][2] == 1                              # meets later, decided after the ramp
        assert long["reason"][3] == 0 and long["t_sync"][3] < rise[3]        # meets during the ramp


def test_zero_rise_time_is_the_closed_form_bit_for_bit():
    """force_rise_ms = 0 gives exactly the closed form's arrays (same kernel), serial and parallel."""
    for n in (50, 3000):
        cases = random_cases(n, seed=n)
        for reflection in REFLECTIONS:
            c = coefficients(cases, reflection)
            force = np.array([k["fork_force_n"] for k in cases])
            for h in (0.51, 10.0):
                ref = solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), h)
                got = batched.solve_ramp_batch(*coefficient_args(c), force, 0.0, h)
                for k, v in ref.items():
                    np.testing.assert_array_equal(got[k], v, err_msg=k)


def test_zero_force_ramp_is_the_zero_force_closed_form():
    """With fork_force 0 the ramp is no force at all: the run is the closed form's at F = 0."""
    cases, rise = ramp_cases(100, seed=5)
    c = coefficients(cases, "thesis")
    zero = np.zeros(len(cases))
    ref = solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(zero), 10.0)
    got = batched.solve_ramp_batch(*coefficient_args(c), zero, rise, 10.0)
    np.testing.assert_array_equal(got["status"], ref["status"])
    np.testing.assert_array_equal(got["reason"], ref["reason"])
    np.testing.assert_allclose(got["t_end"], ref["t_end"], rtol=1e-12)
    np.testing.assert_allclose(got["omega_gear_end"], ref["omega_gear_end"], rtol=1e-12, atol=1e-9)   # stalls: 0


def test_hermite_dip_finds_a_double_crossing():
    """A step whose end values are both positive but whose cubic dips below zero (two crossings)."""
    from synchrosim.solvers.event_roots import hermite_dip

    # p(x) = 1 - 5x + 5x^2: p(0) = p(1) = 1, p'(0) = -5, p'(1) = 5, minimum -0.25 at x = 0.5
    assert hermite_dip(1.0, 1.0, -5.0, 5.0) == pytest.approx(0.5)
    # p(x) = 1 - 3x + 3x^2 stays positive (minimum 0.25)
    assert hermite_dip(1.0, 1.0, -3.0, 3.0) == -1.0
    assert hermite_dip(1.0, 2.0, 1.0, 1.0) == -1.0      # monotone


def test_mixed_rows_and_invalid_inputs():
    cases, rise = ramp_cases(40, seed=3)
    c = coefficients(cases, "thesis")
    force = np.array([k["fork_force_n"] for k in cases])
    rise[::2] = 0.0
    rise[1] = np.nan
    rise[3] = -1e-3
    args = list(coefficient_args(c))
    args[0] = args[0].copy()
    args[0][5] = np.inf
    out = batched.solve_ramp_batch(*args, force, rise, 10.0)
    invalid = STATUS_NAMES.index("invalid")
    assert out["status"][1] == out["status"][3] == out["status"][5] == invalid
    assert np.isnan(out["t_end"][[1, 3, 5]]).all()
    ok = np.setdiff1d(np.arange(40), [1, 3, 5])
    assert (out["status"][ok] != invalid).all()
    ref = solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), 10.0)
    even = ok[ok % 2 == 0]
    for k, v in ref.items():                # rows with rise 0 in a mixed batch: the closed form's row kernel
        np.testing.assert_array_equal(out[k][even], v[even], err_msg=k)
    with pytest.raises(InputError, match="rtol = 0.1"):
        batched.solve_ramp_batch(*coefficient_args(c), force, rise, 10.0, rtol=0.1)
    with pytest.raises(InputError, match="atol = -1"):
        batched.solve_ramp_batch(*coefficient_args(c), force, rise, 10.0, atol=-1.0)


# --------------------------------------------------------------------------- table

TABLE_T = np.array([0.0, 2e-3, 5e-3, 12e-3, 20e-3, 35e-3])
TABLE_F = np.array([0.0, 0.25, 1.0, 0.7, 0.7, 1.0])     # normalized: scaled per row by fork_force_n


@pytest.mark.parametrize("reflection", REFLECTIONS)
def test_table_scaled_per_row_matches_reference(reflection):
    """A table shared by all rows, scaled per row by the fork force, every point a step boundary."""
    cases = random_cases(60, seed=21 if reflection == "thesis" else 22)
    c = coefficients(cases, reflection)
    force = np.array([k["fork_force_n"] for k in cases])
    out_by_h = {h: batched.solve_table_batch(*coefficient_args(c), TABLE_T, TABLE_F, h, scale=force)
                for h in (10e-3, 0.51, 10.0)}
    fns = [(lambda t, f=f: f * float(np.interp(t, TABLE_T, TABLE_F))) for f in force]
    n_synced, _ = check_against_reference(cases, fns, [tuple(TABLE_T)] * len(cases), out_by_h, reflection)
    assert n_synced >= 60


def test_table_starting_after_zero_holds_its_first_value():
    """Before its first point a table holds the first value (as numpy.interp)."""
    cases = random_cases(30, seed=23)
    c = coefficients(cases, "thesis")
    force = np.array([k["fork_force_n"] for k in cases])
    times, forces = np.array([5e-3, 15e-3]), np.array([0.4, 1.0])
    out = {10.0: batched.solve_table_batch(*coefficient_args(c), times, forces, 10.0, scale=force)}
    assert np.isfinite(out[10.0]["t_end"]).all()
    fns = [(lambda t, f=f: f * float(np.interp(t, times, forces))) for f in force]
    n_synced, _ = check_against_reference(cases, fns, [tuple(times)] * len(cases), out, "thesis")
    assert n_synced >= 20


def test_table_of_a_ramp_equals_the_ramp_and_constant_table_the_closed_form():
    cases, rise = ramp_cases(30, seed=5)
    c = coefficients(cases, "thesis")
    force = np.array([k["fork_force_n"] for k in cases])
    for r in (1e-3, 25e-3):
        ramp = batched.solve_ramp_batch(*coefficient_args(c), force, r, 10.0)
        table = batched.solve_table_batch(*coefficient_args(c), *batched.ramp_table(1.0, r), 10.0, scale=force)
        for k in ramp:
            np.testing.assert_allclose(table[k], ramp[k], rtol=1e-14, atol=0, err_msg=k)
    # a table held from t <= 0 on is a constant force: the closed form decides alone
    ref = solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force * 0.5), 10.0)
    const = batched.solve_table_batch(*coefficient_args(c), [-1.0, 0.0], [0.2, 0.5], 10.0, scale=force)
    for k in ref:
        np.testing.assert_array_equal(const[k], ref[k], err_msg=k)


def test_method_rk45_matches_reference_too():
    """The Dormand-Prince 5(4) pair (``method="RK45"``) meets the same accuracy."""
    cases, rise = ramp_cases(40, seed=31)
    c = coefficients(cases, "thesis")
    force = np.array([k["fork_force_n"] for k in cases])
    out_by_h = {10.0: batched.solve_ramp_batch(*coefficient_args(c), force, rise, 10.0, method="RK45")}
    fns = [(lambda t, f=f, r=r: f * min(t / r, 1.0)) for f, r in zip(force, rise)]
    n_synced, _ = check_against_reference(cases, fns, [(r,) for r in rise], out_by_h, "thesis")
    assert n_synced >= 20
    with pytest.raises(InputError, match="method = 'Euler'; choose one of: RK45, DOP853"):
        batched.solve_ramp_batch(*coefficient_args(c), force, rise, 10.0, method="Euler")


def test_infinite_horizon():
    cases, rise = ramp_cases(30, seed=41)
    c = coefficients(cases, "thesis")
    force = np.array([k["fork_force_n"] for k in cases])
    inf = batched.solve_ramp_batch(*coefficient_args(c), force, rise, np.inf)
    ten = batched.solve_ramp_batch(*coefficient_args(c), force, rise, 1e4)
    assert not np.isin(inf["status"], [STATUS_NAMES.index("not_synced_within_horizon"),
                                       STATUS_NAMES.index("invalid")]).any()
    np.testing.assert_array_equal(inf["status"], ten["status"])
    np.testing.assert_allclose(inf["t_end"], ten["t_end"], rtol=1e-12)


def test_table_errors_name_the_problem():
    c = coefficients(random_cases(2, seed=1), "thesis")
    with pytest.raises(InputError, match="strictly increasing"):
        batched.solve_table_batch(*coefficient_args(c), [0.0, 0.0], [1.0, 2.0], 1.0)
    with pytest.raises(InputError, match="-5 N is outside the allowed range"):
        batched.solve_table_batch(*coefficient_args(c), [0.0, 1.0], [1.0, -5.0], 1.0)
    with pytest.raises(InputError, match="2 times but 3 forces"):
        batched.solve_table_batch(*coefficient_args(c), [0.0, 1.0], [1.0, 2.0, 3.0], 1.0)


# --------------------------------------------------------------------------- traces

def test_traces_from_one_solve_match_batch_and_reference():
    """400 trace points from one solve: the end equals the batch result, and interior points
    (dense output during the ramp, closed form after it) match the reference's speeds."""
    case = dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0,
                mu_cone=0.10, cone_diameter_mm=84.1, n_cones=3)       # the thesis's Fig. 5-4 shift
    rise = 10e-3
    c = coefficients([case], "thesis")
    one = [float(np.ravel(x)[0]) for x in coefficient_args(c)]
    tr = batched.solve_piecewise_traces(*one, *batched.ramp_table(1500.0, rise), 10.0, n_points=400)
    batch = batched.solve_ramp_batch(*coefficient_args(c), 1500.0, rise, 10.0)
    assert tr["status"] == "synced"
    assert tr["t_sync"] == batch["t_sync"][0]
    assert tr["time"].size == 400 and tr["time"][-1] == tr["t_sync"]
    assert tr["omega_hub"][-1] == tr["omega_gear"][-1]
    np.testing.assert_allclose(tr["fork_force"], 1500.0 * np.minimum(tr["time"] / rise, 1.0), rtol=1e-12)
    fn = lambda t: 1500.0 * min(t / rise, 1.0)  # noqa: E731
    for k in (37, 100, 150, 399):            # inside the ramp (k < 117) and after it
        t = float(tr["time"][k])
        ref = reference(case, fn, (rise,), t, "thesis")
        assert rel_err(tr["omega_gear"][k], ref.omega_gear_end) <= 1e-9, k
        if k < 399:
            assert rel_err(tr["omega_hub"][k], ref.omega_hub_end) <= 1e-9, k
    # the gap closes monotonically in this upshift
    assert np.all(np.diff(tr["omega_gear"] - tr["omega_hub"]) < 0)
    at = batched.solve_piecewise_traces(*one, *batched.ramp_table(1500.0, rise), 10.0,
                                        trace_times=[0.0, 5e-3, 20e-3])
    np.testing.assert_allclose(at["omega_gear"], np.interp([0.0, 5e-3, 20e-3], tr["time"], tr["omega_gear"]),
                               rtol=1e-6)
    assert at["omega_gear"][0] == c.omega_gear0[0]
    # the 5(4) pair's dense output gives the same traces
    rk = batched.solve_piecewise_traces(*one, *batched.ramp_table(1500.0, rise), 10.0, n_points=400,
                                        method="RK45")
    np.testing.assert_allclose(rk["time"], tr["time"], rtol=1e-12)
    np.testing.assert_allclose(rk["omega_gear"], tr["omega_gear"], rtol=1e-9)
    np.testing.assert_allclose(rk["omega_hub"], tr["omega_hub"], rtol=1e-9)


def test_table_traces_and_horizon_inside_the_table():
    """Traces under a table: dense output between the points, closed form after the last;
    with the horizon inside the table the traces end at the horizon."""
    case = dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0,
                mu_cone=0.10, cone_diameter_mm=84.1, n_cones=3)
    c = coefficients([case], "thesis")
    one = [float(np.ravel(x)[0]) for x in coefficient_args(c)]
    fn = lambda t: 1500.0 * float(np.interp(t, TABLE_T, TABLE_F))  # noqa: E731
    tr = batched.solve_piecewise_traces(*one, TABLE_T, TABLE_F, 10.0, scale=1500.0, n_points=300)
    batch = batched.solve_table_batch(*coefficient_args(c), TABLE_T, TABLE_F, 10.0, scale=1500.0)
    assert tr["status"] == "synced" and tr["t_sync"] == batch["t_sync"][0] > TABLE_T[-1]
    for k in (10, 60, 120, 250):
        t = float(tr["time"][k])
        ref = reference(case, fn, tuple(TABLE_T), t, "thesis")
        assert rel_err(tr["omega_gear"][k], ref.omega_gear_end) <= 1e-9, k
        assert rel_err(tr["omega_hub"][k], ref.omega_hub_end) <= 1e-9, k
    np.testing.assert_allclose(tr["fork_force"], [fn(t) for t in tr["time"]], rtol=1e-12)
    short = batched.solve_piecewise_traces(*one, TABLE_T, TABLE_F, 8e-3, scale=1500.0, n_points=50)
    assert short["status"] == "not_synced_within_horizon" and short["t_end"] == 8e-3
    assert short["time"][-1] == 8e-3
    ref = reference(case, fn, tuple(TABLE_T), 8e-3, "thesis")
    assert rel_err(short["omega_gear"][-1], ref.omega_gear_end) <= 1e-9
    assert rel_err(short["omega_gear_end"], ref.omega_gear_end) <= 1e-9
