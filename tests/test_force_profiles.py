"""Force profiles where a user meets them: force_rise_ms (a ramp) and a shared force table in
solve_batch, the batch and sweep commands, sweeps and simulate_shift.

The reference is tests/reference_model.py: the thesis's Appendix C model typed in again from the
thesis (A. Antonini, MIT 2016, Table 3, Appendix C), integrated by scipy's DOP853 at rtol 1e-13,
piecewise with the ramp's end (each table point) as a step boundary, events polished by Newton
iteration. It imports nothing from synchrosim. A rise time of 0 must give today's closed-form
results bit for bit.

Run: .venv/bin/python -m pytest -q -x -p no:cacheprovider tests/test_force_profiles.py
"""

from __future__ import annotations

import csv
import json
import math
import pathlib
import sys

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from reference_model import ReferenceShift, random_cases, rel_err  # noqa: E402

import synchrosim.analyses.sweep as sweep_module  # noqa: E402
from synchrosim import simulate_shift, solve_batch  # noqa: E402
from synchrosim.analyses.sweep import sweep  # noqa: E402
from synchrosim.api import OUTPUT_COLUMNS  # noqa: E402
from cli_helpers import call  # noqa: E402
from synchrosim.errors import InputError  # noqa: E402
from synchrosim.model import RPM, shift_coefficients  # noqa: E402
from synchrosim.params import load_params  # noqa: E402
from synchrosim.solvers.closed_form import REASON_TEXT, STATUS_NAMES, solve_constant_force  # noqa: E402

HORIZON = 0.51           # Appendix C's horizon (the command)
LONG = 1.0e4             # the reference's first event over a long run decides every status
COLUMNS = ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n", "force_rise_ms", "mu_cone",
           "cone_diameter_mm", "n_cones")
FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0)
FLOAT_OUTPUTS = [k for k in OUTPUT_COLUMNS if k not in ("status", "reason", "error")]


def ramp(force, rise_s):
    return (lambda t: force * min(t / rise_s, 1.0)) if rise_s > 0 else (lambda t: force)


def reference(case, force_fn, breakpoints, horizon=LONG):
    m = ReferenceShift(case["shift_from"], case["shift_to"], engine_rpm=case["engine_rpm"],
                       delta_rpm=case["delta_rpm"], fork_force_n=force_fn, mu_cone=case["mu_cone"],
                       cone_diameter_mm=case["cone_diameter_mm"], n_cones=case["n_cones"])
    return m.run(horizon, breakpoints=breakpoints)


def expected_status(first, horizon):
    """The status at ``horizon`` from the reference's first event (synced / a speed reaches 0)."""
    if first.status == "synced":
        return "synced" if first.t_event <= horizon else "not_synced_within_horizon"
    return "never_synchronizes"


def ramp_cases(n, seed):
    cases = random_cases(n, seed=seed)
    rng = np.random.default_rng(seed + 1)
    for i, c in enumerate(cases):
        c["force_rise_ms"] = 0.0 if i % 10 == 0 else float(rng.uniform(0.5, 40.0))   # every 10th a step
    return cases


def write_cases(path, cases, columns=COLUMNS):
    """The cases as a CSV, every float written exactly (repr)."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for c in cases:
            w.writerow({k: repr(c[k]) if isinstance(c[k], float) else c[k] for k in columns})


# --------------------------------------------------------------------------- must show 1

def test_batch_command_with_ramps_matches_the_dop853_reference(tmp_path, capsys):
    """`synchrosim batch cases.csv -o out.csv --horizon 0.51` with a force_rise_ms column: same status
    on every row as the reference, t_sync within 1e-8 relative (issue 9, must show)."""
    cases = ramp_cases(90, seed=91)
    write_cases(tmp_path / "cases.csv", cases)
    rc, out, err = call(capsys, "batch", tmp_path / "cases.csv", "-o", tmp_path / "out.csv", "--horizon", HORIZON)
    assert rc == 0, err
    df = pd.read_csv(tmp_path / "out.csv")
    assert len(df) == len(cases)
    seen = set()
    n_synced = 0
    for i, case in enumerate(cases):
        rise_s = case["force_rise_ms"] * 1e-3
        first = reference(case, ramp(case["fork_force_n"], rise_s), (rise_s,) if rise_s else ())
        assert first.status != "horizon", (i, case)
        assert abs(first.t_event - HORIZON) > 1e-6                     # no row undecided at the horizon
        exp = expected_status(first, HORIZON)
        got = df.at[i, "status"]
        seen.add(got)
        assert got == exp, (i, case, got, first.status, first.t_event)
        if exp == "synced":
            n_synced += 1
            assert rel_err(df.at[i, "t_sync_s"], first.t_event) <= 1e-8, (i, df.at[i, "t_sync_s"], first.t_event)
        else:
            assert math.isnan(df.at[i, "t_sync_s"])
    assert n_synced >= 40 and {"synced", "not_synced_within_horizon"} <= seen


def test_ramp_statuses_never_synchronizes_exactly():
    """A downshift whose force cannot overcome the engine drag stalls the engine (never), also when the
    stop comes long after the horizon; the same shift with enough force is 'not synced within' 0.51 s.
    Reference: the DOP853 model's first event."""
    base = dict(shift_from=3, shift_to=2, engine_rpm=3000.0, delta_rpm=300.0, mu_cone=0.1,
                cone_diameter_mm=84.1, n_cones=3)
    rows = [dict(base, fork_force_n=50.0, force_rise_ms=20.0), dict(base, fork_force_n=800.0, force_rise_ms=30.0)]
    df = solve_batch(pd.DataFrame(rows), horizon_s=HORIZON)
    for i, row in enumerate(rows):
        first = reference(row, ramp(row["fork_force_n"], row["force_rise_ms"] * 1e-3), (row["force_rise_ms"] * 1e-3,))
        assert df["status"][i] == expected_status(first, HORIZON)
    assert list(df["status"]) == ["never_synchronizes", "not_synced_within_horizon"]


# --------------------------------------------------------------------------- must show 2: rise 0 is today

def _closed_form_today(cases, horizon):
    """Today's constant-force path, written out: coefficients, then the closed-form kernel."""
    p = load_params()
    col = {k: np.array([c[k] for c in cases], dtype=float) for k in cases[0]}
    c = shift_coefficients(p, col["shift_from"].astype(int), col["shift_to"].astype(int), col["engine_rpm"] * RPM,
                           col["delta_rpm"] * RPM, col["mu_cone"], col["cone_diameter_mm"] * 1e-3, col["n_cones"])
    return c, solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(col["fork_force_n"]), horizon)


def test_zero_rise_is_the_closed_form_bit_for_bit(tmp_path, capsys):
    cases = random_cases(300, seed=92)
    for c in cases:
        c["force_rise_ms"] = 0.0
    no_rise = [{k: v for k, v in c.items() if k != "force_rise_ms"} for c in cases]
    c, raw = _closed_form_today(no_rise, HORIZON)
    df = solve_batch(pd.DataFrame(cases), horizon_s=HORIZON)

    def same_closed_form(got, want, atol):
        # a batch runs the closed form across SIMD lanes (solvers/vector.py): numpy's vectorized tanh,
        # tan and expm1 against the scalar kernel's libm, the same formulas, so equal to rounding
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=atol, equal_nan=True)

    same_closed_form(df["t_sync_s"].to_numpy(), raw["t_sync"], 0.0)
    same_closed_form(df["t_end_s"].to_numpy(), raw["t_end"], 0.0)
    same_closed_form(df["omega_gear_end_rad_s"].to_numpy(), raw["omega_gear_end"], 1e-9)  # [rad/s], 0 at a stall
    same_closed_form(df["cone_friction_energy_j"].to_numpy(), raw["cone_friction_energy"], 1e-9)   # [J]
    assert list(df["status"]) == [STATUS_NAMES[s] for s in raw["status"]]
    assert list(df["reason"]) == [REASON_TEXT[s] for s in raw["reason"]]
    # the engine speeds: min(start, end) as a constant force has always reported them
    rpm_min = np.minimum(c.omega_gear0, raw["omega_gear_end"]) * c.ratio_to / RPM + 0.0
    same_closed_form(df["engine_rpm_min"].to_numpy(), rpm_min, 1e-8)
    # without the column, and with a mixed batch (ramps in other rows), every output is the same bits
    same = solve_batch(pd.DataFrame(no_rise), horizon_s=HORIZON)
    mixed_cases = [dict(cc, force_rise_ms=(5.0 if i % 2 else 0.0)) for i, cc in enumerate(cases)]
    mixed = solve_batch(pd.DataFrame(mixed_cases), horizon_s=HORIZON)
    steps = np.arange(len(cases)) % 2 == 0
    for k in FLOAT_OUTPUTS:
        assert np.array_equal(df[k].to_numpy(), same[k].to_numpy(), equal_nan=True), k
        assert np.array_equal(df[k].to_numpy()[steps], mixed[k].to_numpy()[steps], equal_nan=True), k
    assert (mixed["t_sync_s"][~steps].dropna() != df["t_sync_s"][~steps].dropna()).all()   # ramps differ
    # the command line: the output columns of a file with force_rise_ms 0 equal those of one without it
    write_cases(tmp_path / "a.csv", cases)
    write_cases(tmp_path / "b.csv", no_rise, [k for k in COLUMNS if k != "force_rise_ms"])
    for name in ("a", "b"):
        rc, _, err = call(capsys, "batch", tmp_path / f"{name}.csv", "-o", tmp_path / f"{name}_out.csv",
                          "--horizon", HORIZON)
        assert rc == 0, err
    a, b = pd.read_csv(tmp_path / "a_out.csv"), pd.read_csv(tmp_path / "b_out.csv")
    pd.testing.assert_frame_equal(a[list(OUTPUT_COLUMNS)], b[list(OUTPUT_COLUMNS)])
    # one shift
    r0 = simulate_shift(**FIG_5_4, force_rise_ms=0.0)
    r = simulate_shift(**FIG_5_4)
    assert r0.solver == r.solver == "closed_form"
    assert r0.to_dict() == r.to_dict() and np.array_equal(r0.omega_gear, r.omega_gear)


# --------------------------------------------------------------------------- must show 3: sweeps

def test_sweep_over_force_rise_ms_equals_the_batch():
    rises = [0.0, 2.0, 10.0, 40.0]
    ds = sweep({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "fork_force_n": 1500.0},
               {"force_rise_ms": rises, "delta_rpm": [100.0, 500.0]}, progress=False)
    assert ds["force_rise_ms"].attrs["units"] == "ms"
    df = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "fork_force_n": 1500.0,
                      "force_rise_ms": np.repeat(rises, 2), "delta_rpm": np.tile([100.0, 500.0], 4)})
    assert np.array_equal(ds["t_sync_s"].values.ravel(), df["t_sync_s"].to_numpy())
    t = ds["t_sync_s"].sel(delta_rpm=500.0).values
    assert np.all(np.diff(t) > 0)                                 # a slower rise synchronizes later
    # rise 0 is the constant-force sweep
    const = sweep({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "fork_force_n": 1500.0},
                  {"delta_rpm": [100.0, 500.0]}, progress=False)
    assert np.array_equal(ds["t_sync_s"].sel(force_rise_ms=0.0).values, const["t_sync_s"].values)


def test_cli_sweep_force_rise_axis_and_force_table(tmp_path, capsys):
    rc, _, err = call(capsys, "sweep", "--vary", "force_rise_ms=0:20:3", "--from", "1", "--to", "2",
                      "-o", tmp_path / "rise.csv", "--no-progress")
    assert rc == 0, err
    rise = pd.read_csv(tmp_path / "rise.csv")
    assert list(rise["force_rise_ms"]) == [0.0, 10.0, 20.0]
    one = simulate_shift(1, 2, force_rise_ms=10.0, traces=False)
    assert rise["t_sync_s"][1] == one.t_sync
    # a table in newtons shared by every point
    (tmp_path / "table.csv").write_text("time_s,force_n\n0,0\n0.005,2500\n0.02,1500\n", encoding="utf-8")
    rc, _, err = call(capsys, "sweep", "--vary", "delta_rpm=100,500", "--from", "1", "--to", "2",
                      "--force-table", tmp_path / "table.csv", "-o", tmp_path / "table_out.csv", "--no-progress")
    assert rc == 0, err
    swept = pd.read_csv(tmp_path / "table_out.csv")
    table = {"time_s": [0.0, 0.005, 0.02], "force_n": [0.0, 2500.0, 1500.0]}
    for i, d in enumerate((100.0, 500.0)):
        r = simulate_shift(1, 2, delta_rpm=d, fork_force_n=table, traces=False)
        assert r.solver == "batched" and swept["t_sync_s"][i] == r.t_sync
        ref = reference(dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=d, mu_cone=0.1,
                             cone_diameter_mm=84.1, n_cones=3),
                        lambda t: float(np.interp(t, table["time_s"], table["force_n"])), table["time_s"])
        assert rel_err(swept["t_sync_s"][i], ref.t_event) <= 1e-8
    # a table of fractions scaled by each point's fork force
    (tmp_path / "frac.csv").write_text("time_s,force_fraction\n0,0\n0.01,1\n", encoding="utf-8")
    rc, _, err = call(capsys, "sweep", "--vary", "fork_force_n=1000,1500", "--from", "1", "--to", "2",
                      "--force-table", tmp_path / "frac.csv", "--scale-by-force", "-o", tmp_path / "frac_out.csv",
                      "--no-progress")
    assert rc == 0, err
    frac = pd.read_csv(tmp_path / "frac_out.csv")
    assert frac["t_sync_s"][1] == one.t_sync                      # 0 -> 1500 N in 10 ms is the 10 ms ramp
    # a table in newtons with fork_force_n varied is refused (the table is the force)
    rc, _, err = call(capsys, "sweep", "--vary", "fork_force_n=1000,1500", "--force-table", tmp_path / "table.csv",
                      "-o", tmp_path / "bad.csv", "--no-progress")
    assert rc == 2 and "fork_force_n" in err and "--scale-by-force" in err and "Traceback" not in err


REAL_SOLVE_ARRAYS = sweep_module.solve_arrays


class Interrupt:
    """Stand-in for the sweep's solve_arrays that counts calls and interrupts after ``after`` of them."""

    def __init__(self, after=None):
        self.after, self.calls, self.real = after, 0, REAL_SOLVE_ARRAYS

    def __call__(self, *args, **kwargs):
        if self.after is not None and self.calls >= self.after:
            raise KeyboardInterrupt
        self.calls += 1
        return self.real(*args, **kwargs)


def test_sweep_checkpoint_belongs_to_its_force_table(tmp_path, monkeypatch):
    """Chunks solved under one table are not reused under another (the checkpoint hash includes the
    table), and are reused under the same one."""
    base = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}
    vary = {"delta_rpm": [100.0, 200.0, 300.0, 400.0, 500.0, 600.0]}
    table_a = {"time_s": [0.0, 0.01, 1.0], "force_n": [0.0, 1.0, 1.0]}
    table_b = {"time_s": [0.0, 0.02, 1.0], "force_n": [0.0, 1.0, 1.0]}
    kw = dict(progress=False, checkpoint=tmp_path / "ckpt", chunk_size=1, force_table_scale="fork_force_n")
    monkeypatch.setattr(sweep_module, "solve_arrays", Interrupt(after=2))
    with pytest.raises(KeyboardInterrupt):
        sweep(base, vary, force_table=table_a, **kw)
    counter = Interrupt()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    ds_b = sweep(base, vary, force_table=table_b, **kw)
    assert counter.calls == 6                                      # table B: every point solved again
    monkeypatch.setattr(sweep_module, "solve_arrays", Interrupt(after=2))
    with pytest.raises(KeyboardInterrupt):
        sweep(base, vary, force_table=table_a, **kw)
    counter = Interrupt()
    monkeypatch.setattr(sweep_module, "solve_arrays", counter)
    ds_a = sweep(base, vary, force_table=table_a, **kw)
    assert counter.calls == 4                                      # table A again: resumed
    monkeypatch.undo()
    full_a = sweep(base, vary, force_table=table_a, force_table_scale="fork_force_n", progress=False)
    assert np.array_equal(ds_a["t_sync_s"].values, full_a["t_sync_s"].values)
    assert not np.array_equal(ds_a["t_sync_s"].values, ds_b["t_sync_s"].values)
    assert json.loads(ds_a.attrs["force_table"])["scale_by"] == "fork_force_n"


# --------------------------------------------------------------------------- must show 4: one shift

def test_simulate_shift_with_a_ramp_equals_the_batch_and_the_reference():
    cases = ramp_cases(30, seed=93)
    df = solve_batch(pd.DataFrame(cases), horizon_s=10.0)
    for i, case in enumerate(cases):
        r = simulate_shift(**case, horizon_s=10.0)
        assert r.solver == ("batched" if case["force_rise_ms"] else "closed_form")
        assert r.status == df["status"][i] and r.reason == df["reason"][i]
        for attr, col in (("t_end", "t_end_s"), ("omega_gear_end", "omega_gear_end_rad_s"),
                          ("omega_hub_end", "omega_hub_end_rad_s"), ("engine_rpm_min", "engine_rpm_min")):
            assert rel_err(getattr(r, attr), df[col][i]) <= 1e-13, (i, attr)
        for attr, col in (("cone_friction_energy", "cone_friction_energy_j"),
                          ("fork_loss_energy", "fork_loss_energy_j"),
                          ("energy_dissipated", "energy_dissipated_j")):
            assert rel_err(getattr(r.energies, attr), df[col][i], floor=1e-9) <= 1e-12, (i, attr)
        if r.synced:
            assert rel_err(r.t_sync, df["t_sync_s"][i]) <= 1e-13
            assert r.time[-1] == r.t_end and r.omega_gear[-1] == r.omega_hub[-1]
        rise_s = case["force_rise_ms"] * 1e-3
        # the trace of the force is the ramp
        expected_f = case["fork_force_n"] * np.minimum(r.time / rise_s, 1.0) if rise_s else case["fork_force_n"]
        assert np.allclose(r.fork_force, expected_f, rtol=1e-12, atol=1e-9)
    # the speed traces follow the reference's trajectory
    case = dict(FIG_5_4, mu_cone=0.1, cone_diameter_mm=84.1, n_cones=3, force_rise_ms=10.0)
    r = simulate_shift(**case)
    ode = simulate_shift(**case, solver="ode")
    assert r.solver == "batched" and ode.solver == "ode"
    assert rel_err(r.t_sync, ode.t_sync) <= 1e-8
    first = reference(case, ramp(1500.0, 0.01), (0.01,))
    assert rel_err(r.t_sync, first.t_event) <= 1e-9
    for k in (50, 200, 399):
        at = ReferenceShift(1, 2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=ramp(1500.0, 0.01)).run(
            r.time[k], breakpoints=(0.01,))
        assert rel_err(r.omega_gear[k], at.omega_gear_end) <= 1e-10
        assert rel_err(r.omega_hub[k], at.omega_hub_end) <= 1e-10


def test_lowest_engine_speed_of_a_downshift_ramp_is_inside_the_run():
    """Under a ramp the gear of a downshift first slows (engine drag) and then is pulled up, so the
    lowest engine speed lies inside the run, below both the start and the end. Reference: the gear
    side (Eq. 2) integrated by the DOP853 reference, minimum over a fine grid."""
    case = dict(shift_from=5, shift_to=4, engine_rpm=3000.0, delta_rpm=300.0, fork_force_n=3000.0,
                mu_cone=0.08, cone_diameter_mm=70.0, n_cones=2, force_rise_ms=20.0)
    r = simulate_shift(**case)
    df = solve_batch(pd.DataFrame([case]))
    start_rpm = 3000.0 * 1.286 / 1.028 - 300.0     # the engine at the target gear's ratio, the deficit below
    assert r.engine_rpm_min < min(start_rpm, r.engine_rpm_end) - 5.0
    assert df["engine_rpm_min"][0] == pytest.approx(r.engine_rpm_min, rel=1e-13)
    m = ReferenceShift(5, 4, engine_rpm=3000.0, delta_rpm=300.0, fork_force_n=ramp(3000.0, 0.02), mu_cone=0.08,
                       cone_diameter_mm=70.0, n_cones=2)
    grid = np.linspace(0.0, 0.02, 2001)[1:]
    w = [m.run(t, breakpoints=(0.02,)).omega_gear_end for t in grid[::40]]
    coarse = int(np.argmin(w)) * 40
    fine = [m.run(t, breakpoints=(0.02,)).omega_gear_end for t in grid[max(coarse - 40, 0):coarse + 41]]
    ref_rpm = min(fine) * 1.286 / RPM            # gear speed times the target ratio (4th gear 1.286)
    assert r.engine_rpm_min <= ref_rpm * (1 + 1e-12)
    assert rel_err(r.engine_rpm_min, ref_rpm) <= 1e-8
    # the ODE path (its own trajectory minimum) agrees
    ode = simulate_shift(**case, solver="ode")
    assert rel_err(ode.engine_rpm_min, r.engine_rpm_min) <= 1e-6


def test_simulate_shift_with_a_table_equals_the_batch_with_the_shared_table():
    table = {"time_s": [0.0, 0.004, 0.015], "force_n": [200.0, 3000.0, 1800.0]}
    cases = random_cases(12, seed=94)
    no_force = [{k: v for k, v in c.items() if k != "fork_force_n"} for c in cases]
    df = solve_batch(pd.DataFrame(no_force), force_table=table, horizon_s=HORIZON)
    scaled = solve_batch(pd.DataFrame([dict(c, fork_force_n=3000.0) for c in no_force]), horizon_s=HORIZON,
                         force_table={"time_s": table["time_s"], "force_n": np.array(table["force_n"]) / 3000.0},
                         force_table_scale="fork_force_n")
    for i, c in enumerate(no_force):
        r = simulate_shift(**c, fork_force_n=table, horizon_s=HORIZON, traces=False)
        assert r.solver == "batched" and r.status == df["status"][i]
        assert r.force_profile["kind"] == "table" and r.force_profile["force_n"] == table["force_n"]
        if r.synced:
            assert rel_err(r.t_sync, df["t_sync_s"][i]) <= 1e-13
            assert rel_err(scaled["t_sync_s"][i], df["t_sync_s"][i]) <= 1e-9
            first = reference(c, lambda t: float(np.interp(t, table["time_s"], table["force_n"])), table["time_s"])
            assert rel_err(r.t_sync, first.t_event) <= 1e-8
        assert scaled["status"][i] == df["status"][i]


# --------------------------------------------------------------------------- solvers and errors

def test_solver_choice():
    assert simulate_shift(**FIG_5_4, traces=False).solver == "closed_form"
    assert simulate_shift(**FIG_5_4, force_rise_ms=5, traces=False).solver == "batched"
    assert simulate_shift(**FIG_5_4, solver="batched", traces=False).t_sync == pytest.approx(
        simulate_shift(**FIG_5_4, traces=False).t_sync, rel=1e-12)          # a constant through the event solver
    assert simulate_shift(**dict(FIG_5_4, fork_force_n=lambda t: 1500.0), traces=False).solver == "ode"
    with pytest.raises(InputError, match="closed_form.*force_rise_ms = 5 ms.*'batched'"):
        simulate_shift(**FIG_5_4, force_rise_ms=5, solver="closed_form")
    with pytest.raises(InputError, match="'batched'.*function of time.*'ode'"):
        simulate_shift(**dict(FIG_5_4, fork_force_n=lambda t: 1500.0), solver="batched")
    with pytest.raises(InputError, match="force_rise_ms = 5 ms.*varies in time"):
        simulate_shift(**dict(FIG_5_4, fork_force_n={"time_s": [0, 1], "force_n": [0, 1]}), force_rise_ms=5)
    with pytest.raises(InputError, match="solver = 'events'; choose one of: auto, closed_form, batched, ode"):
        simulate_shift(**FIG_5_4, solver="events")


def test_one_shift_with_traces_takes_under_a_millisecond():
    """Issue 9: one simulate_shift with a ramp and traces at most 1 ms (measured in benchmarks/; here a
    generous bound so a loaded machine does not fail it)."""
    import time

    for _ in range(20):
        simulate_shift(**FIG_5_4, force_rise_ms=10.0)
    t0 = time.perf_counter()
    for _ in range(200):
        r = simulate_shift(**FIG_5_4, force_rise_ms=10.0)
    per_call = (time.perf_counter() - t0) / 200
    assert r.time.size == 400 and per_call < 5e-3


def test_batch_force_table_errors(tmp_path, capsys):
    base = {"shift_from": [1, 2], "shift_to": [2, 1]}
    with pytest.raises(InputError, match="fork_force_n column.*force_table_scale='fork_force_n'"):
        solve_batch(dict(base, fork_force_n=[1000, 2000]), force_table={"time_s": [0, 1], "force_n": [0, 1]})
    with pytest.raises(InputError, match="force_table_scale = 'fork'; choose None"):
        solve_batch(base, force_table={"time_s": [0, 1], "force_n": [0, 1]}, force_table_scale="fork")
    with pytest.raises(InputError, match="no force_table"):
        solve_batch(base, force_table_scale="fork_force_n")
    with pytest.raises(InputError, match="function of time is taken by simulate_shift"):
        solve_batch(base, force_table=lambda t: 1000.0)
    with pytest.raises(InputError, match="ambiguous"):
        solve_batch(base, force_table=([0, 1], [0, 1]))
    with pytest.raises(InputError, match="outside the allowed range"):
        solve_batch(base, force_table={"time_s": [0, 1], "force_n": [0, 2e5]})
    # per row: a rise with a table, a scaled force above the bound
    df = solve_batch(dict(base, fork_force_n=[1000, 90000], force_rise_ms=[5, 0]),
                     force_table={"time_s": [0, 0.01, 1], "force_n": [0, 1.5, 1]}, force_table_scale="fork_force_n")
    assert list(df["status"]) == ["invalid", "invalid"]
    assert "force_rise_ms = 5 ms" in df["error"][0] and "135000 N" in df["error"][1]
    # the command line
    (tmp_path / "c.csv").write_text("shift_from,shift_to\n1,2\n", encoding="utf-8")
    (tmp_path / "frac.csv").write_text("time_s,force_fraction\n0,0\n0.01,1\n", encoding="utf-8")
    (tmp_path / "n.csv").write_text("time_s,force_n\n0,0\n0.01,1500\n", encoding="utf-8")
    for args, words in (((), ("--scale-by-force", "--force-table")),
                        (("--force-table", tmp_path / "frac.csv"), ("force_fraction", "--scale-by-force")),
                        (("--force-table", tmp_path / "n.csv", "--scale-by-force"), ("force_n", "force_fraction"))):
        extra = ("--scale-by-force",) if not args else ()
        rc, _, err = call(capsys, "batch", tmp_path / "c.csv", "-o", tmp_path / "o.csv", *args, *extra)
        assert rc == 2 and "Traceback" not in err and all(w in err for w in words), err
    rc, out, err = call(capsys, "batch", tmp_path / "c.csv", "-o", tmp_path / "o.csv", "--force-table",
                        tmp_path / "n.csv")
    assert rc == 0, err
    got = pd.read_csv(tmp_path / "o.csv")
    assert got["t_sync_s"][0] == simulate_shift(1, 2, force_rise_ms=10.0, fork_force_n=1500.0, traces=False).t_sync


def test_cli_shift_prints_the_force_profile_with_units(capsys):
    rc, out, err = call(capsys, "shift", "--from", "1", "--to", "2", "--force", "1500", "--force-rise-ms", "10")
    assert rc == 0, err
    assert "fork force ramp from 0 to 1500 N in 10 ms, then held" in out and "solver: batched" in out
    rc, out, err = call(capsys, "shift", "--force-rise-ms", "10", "--json")
    data = json.loads(out)
    assert data["solver"] == "batched" and data["inputs"]["force_rise_ms"] == 10.0
    assert data["force_profile"] == {"kind": "ramp", "fork_force_n": 1500.0, "force_rise_ms": 10.0,
                                     "description": "ramp from 0 to 1500 N in 10 ms, then held"}
    assert data["t_sync_s"] == simulate_shift(force_rise_ms=10.0, traces=False).t_sync
    rc, out, err = call(capsys, "shift", "--json")
    assert json.loads(out)["force_profile"]["kind"] == "step"
    rc, _, err = call(capsys, "shift", "--force-rise-ms", "-1")
    assert rc == 2 and "--force-rise-ms" in err and "[0, 10000] ms" in err and "Traceback" not in err


def test_the_event_solver_uses_only_public_names_of_the_closed_form():
    """batched.py and profiles.py reach the closed form's compiled blocks by their public names
    (closed_form.solve_one, solve_row, sides, delta_speed), not by private ones."""
    import ast

    import synchrosim.solvers.closed_form as cf

    root = pathlib.Path(cf.__file__).parent
    for name in ("batched.py", "profiles.py"):
        tree = ast.parse((root / name).read_text(encoding="utf-8"))
        private = [n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
                   and n.value.id in ("_cf", "closed_form", "cf") and n.attr.startswith("_")]
        imported = [a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
                    and n.module.endswith("closed_form") for a in n.names if a.name.startswith("_")]
        assert private == [] and imported == [], (name, private, imported)
    for public in ("solve_one", "solve_row", "sides", "delta_speed"):
        assert public in cf.__all__ and hasattr(getattr(cf, public), "py_func")     # the numba functions
