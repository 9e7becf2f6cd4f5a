"""The constant-force closed form across SIMD lanes (solvers/vector.py, issue 10).

The reference of every comparison here is the exact scalar kernel (solvers/closed_form.py, through
``api.solve_arrays(..., _vector=False)``), itself checked against an independent DOP853 solution at
rtol 1e-13 in test_reference.py: the same statuses and reasons, and every number equal to rounding.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from synchrosim import api, scenario, solve_batch  # noqa: E402
from synchrosim.params import load_params  # noqa: E402
from synchrosim.solvers import interpreted, vector  # noqa: E402
from lane_helpers import exact as _exact, lanes as _lanes, valid as _valid  # noqa: E402

PARAMS = load_params()
PAIRS = np.array([(a, b) for a in range(1, 8) for b in range(1, 8) if a != b])
FLOATS = [k for k in api.OUTPUT_COLUMNS if k not in ("status", "reason", "error")]
# absolute floors of the comparison where a value crosses zero (a speed at a stall, an energy of 0)
ATOL = {"omega_gear_end_rad_s": 1e-9, "omega_hub_end_rad_s": 1e-9, "engine_rpm_end": 1e-8, "engine_rpm_min": 1e-8,
        "engine_drag_energy_j": 1e-9, "car_drag_energy_j": 1e-9, "cone_friction_energy_j": 1e-9,
        "fork_loss_energy_j": 1e-9, "energy_dissipated_j": 1e-9}


def _cases(n, seed=11, wide=True):
    """Random scenarios over all 42 gear pairs; ``wide``: forces down to 50 N and deficits to 2000 rpm, so
    that both speeds move the same way in many rows (the gap first widens, the engine stalls, the
    speeds meet only after the horizon)."""
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(PAIRS), n)
    return {"shift_from": PAIRS[k, 0], "shift_to": PAIRS[k, 1],
            "engine_rpm": rng.uniform(1000.0, 9500.0, n),
            "delta_rpm": rng.uniform(1.0, 2000.0 if wide else 800.0, n),
            "fork_force_n": rng.uniform(50.0 if wide else 200.0, 6000.0, n),
            "mu_cone": rng.uniform(0.03, 0.25, n), "cone_diameter_mm": rng.uniform(30.0, 150.0, n),
            "n_cones": rng.integers(1, 6, n)}


def _agree(got, want):
    np.testing.assert_array_equal(got["status"], want["status"])
    np.testing.assert_array_equal(got["reason"], want["reason"])
    assert list(got["error"]) == list(want["error"])
    for k in FLOATS:
        np.testing.assert_allclose(got[k], want[k], rtol=1e-12, atol=ATOL.get(k, 0.0), equal_nan=True, err_msg=k)


@pytest.mark.parametrize("horizon_s", [10.0, 0.05, math.inf])
def test_lanes_give_the_kernels_statuses_and_numbers(horizon_s):
    cols = _valid(_cases(30_000))
    got, want = _lanes(cols, horizon_s), _exact(cols, horizon_s)
    _agree(got, want)
    # every outcome is present, so that each branch of the lanes' reasoning is exercised
    assert set(np.unique(want["status"])) >= ({0, 1, 2} if horizon_s == 10.0 else {0, 2})


def test_lanes_decide_nearly_every_row_themselves(monkeypatch):
    """The certificates decide the rows: only a few go to the exact kernel (fallback)."""
    cols = _valid(_cases(20_000, seed=5, wide=False))
    columns = [cols.get(k, float(v)) for k, v in scenario.defaults(PARAMS).items()]
    ranges = vector.input_ranges(scenario.INPUTS, PARAMS.gearbox.n_gears)
    n = len(cols["shift_from"])
    _, _, _, fallback = vector.solve_chunked(columns, n, PARAMS, 10.0, ranges)
    assert fallback.size < 0.01 * n
    _agree(_lanes(cols), _exact(cols))


def test_results_do_not_depend_on_the_batch():
    """A row gives the same bits alone, among 20 rows, or at any place of a batch of several chunks,
    interpreted (a few rows, before numba loads) or compiled: numpy's ufuncs and the IEEE operations
    do not depend on the array's length or on the lane."""
    cols = _valid(_cases(3 * vector.CHUNK + 123, seed=8))
    n = len(cols["shift_from"])
    columns = [cols.get(k, float(v)) for k, v in scenario.defaults(PARAMS).items()]
    ranges = vector.input_ranges(scenario.INPUTS, PARAMS.gearbox.n_gears)
    big = vector.solve_chunked(columns, n, PARAMS, 10.0, ranges)
    rows = np.r_[0:7, vector.CHUNK - 3:vector.CHUNK + 3, n - 5:n]
    sub = [c[rows] if isinstance(c, np.ndarray) else c for c in columns]
    for solver in (vector, interpreted.vector()):
        small = solver.solve_chunked(sub, rows.size, PARAMS, 10.0, ranges)
        for a, b in zip(small[:3], big[:3]):
            a, b = np.ascontiguousarray(a), np.ascontiguousarray(np.asarray(b)[..., rows])
            assert np.array_equal(a.view(np.uint8), b.view(np.uint8))
        one = solver.solve_chunked([c[:1] if isinstance(c, np.ndarray) else c for c in sub], 1, PARAMS, 10.0,
                                   ranges)
        assert np.array_equal(one[2][:, 0], big[2][:, rows[0]], equal_nan=True)


def test_rows_the_lanes_leave_are_the_exact_paths():
    """Invalid rows, force rises and degenerate rows go to the exact path: their statuses, numbers and
    messages are its own, and the other rows are unaffected."""
    cols = {k: np.asarray(v, dtype=float) for k, v in _valid(_cases(5_000, seed=2)).items()}
    cols["force_rise_ms"] = np.zeros(len(cols["shift_from"]))
    cols["engine_rpm"][:5] = [-5.0, np.nan, np.inf, 0.0, 2e5]
    cols["n_cones"][5:8] = [2.5, 0.0, 9.0]
    cols["shift_to"][8:10] = cols["shift_from"][8:10]
    cols["delta_rpm"][10:20] = 0.0                             # synced at once
    cols["fork_force_n"][20:30] = 0.0                          # no cone torque
    cols["force_rise_ms"][30:40] = 7.5                         # a ramp: the batched event solver
    cols["delta_rpm"][40:45] = np.geomspace(1e-12, 1e-6, 5)    # deficits down to rounding
    got, want = _lanes(cols), _exact(cols)
    _agree(got, want)
    assert (got["status"][:10] == 3).all() and all(m for m in got["error"][:10])
    assert (got["t_sync_s"][10:20] == 0.0).all()


def test_a_set_with_explicit_area_or_none_and_the_consistent_drag():
    import dataclasses

    cols = _valid(_cases(4_000, seed=4))
    no_area = dataclasses.replace(PARAMS, synchronizer=dataclasses.replace(PARAMS.synchronizer, friction_area=None,
                                                                           cone_width=None))
    for params in (PARAMS.replace(synchronizer={"friction_area": 0.005}), no_area,
                   PARAMS.replace(vehicle={"engine_drag_reflection": "consistent"})):
        got = _lanes(cols, params=params)
        _agree(got, _exact(cols, params=params))
    assert np.isnan(got["friction_area_mm2"]).sum() == 0 and np.isnan(_lanes(cols, params=no_area)["friction_area_mm2"]).all()


def test_solve_batch_takes_the_lanes_for_plain_columns_and_keeps_its_contract():
    cols = _valid(_cases(3_000, seed=6))
    df = solve_batch(cols)
    want = _exact(cols)
    for k in FLOATS:
        np.testing.assert_allclose(df[k].to_numpy(), want[k], rtol=1e-12, atol=ATOL.get(k, 0.0), equal_nan=True)
    # the inputs are copies with their dtypes, the results own no memory of the inputs
    assert df["shift_from"].dtype == cols["shift_from"].dtype
    assert not np.shares_memory(df["engine_rpm"].to_numpy(), cols["engine_rpm"])
    assert (df["error"] == "").all()


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork")
def test_a_forked_child_solves_large_batches():
    """The thread pool of the parent does not exist in a forked child: the child gets its own."""
    import multiprocessing as mp

    cols = _valid(_cases(3 * vector.CHUNK, seed=9, wide=False))
    want = _lanes(cols)                   # the parent's pool is made here
    ctx = mp.get_context("fork")
    with ctx.Pool(1) as pool:
        got = pool.apply_async(_lanes, (cols,)).get(timeout=120)
    np.testing.assert_array_equal(got["t_sync_s"], want["t_sync_s"])


def test_rows_left_to_the_exact_path_run_interpreted_with_the_compiled_bits():
    """While the scalar kernel is not loaded the few rows the lanes leave run its source interpreted
    (a cold cache then compiles the lanes only); the results are the compiled kernel's to the last bit."""
    cols = {k: np.asarray(v, dtype=float) for k, v in _valid(_cases(300, seed=12)).items()}
    cols["delta_rpm"][:20] = np.geomspace(1e-12, 1e-3, 20)
    compiled = _exact(cols)
    with interpreted.preferred():
        assert interpreted.use_interpreted(10 ** 6)
        interp = _exact(cols)
    assert not interpreted.use_interpreted(10 ** 6)      # outside the block: the size decides again
    for k, v in compiled.items():
        if k == "error":
            assert list(v) == list(interp[k])
        else:
            assert np.array_equal(np.asarray(v).view(np.uint8), np.asarray(interp[k]).view(np.uint8)), k


def test_a_table_of_text_that_is_all_numbers_takes_the_lanes(monkeypatch):
    """`synchrosim batch` reads every cell as text; a file whose input cells are all numbers is solved by
    the lanes, with the bits of the same batch given as arrays (a bad cell sends the batch the exact way)."""
    import pandas as pd

    cols = _valid(_cases(2_000, seed=13))
    calls = []
    real = vector.solve_chunked
    monkeypatch.setattr(vector, "solve_chunked", lambda *a, **k: calls.append(1) or real(*a, **k))
    text = pd.DataFrame({k: [repr(float(x)) if k not in ("shift_from", "shift_to", "n_cones") else str(int(x))
                             for x in v] for k, v in cols.items()})
    got = solve_batch(text)
    assert calls, "the lanes were not used"
    want = solve_batch(cols)
    for k in FLOATS:
        np.testing.assert_array_equal(got[k].to_numpy(), want[k].to_numpy(), err_msg=k)
    calls.clear()
    bad = text.copy()
    bad.loc[3, "engine_rpm"] = "fast"
    out = solve_batch(bad)
    assert not calls and out["status"][3] == "invalid" and "engine_rpm" in out["error"][3]
    np.testing.assert_array_equal(out["status"].to_numpy()[4:], want["status"].to_numpy()[4:])


def test_strict_csv_line_numbers_are_an_array():
    """read_csv_strict keeps each row's file line as an int64 array in attrs: pandas deep-copies attrs into
    every frame and column derived from the table, and a list of a million ints made that take seconds."""
    import io

    from synchrosim.tables import read_csv_strict

    df = read_csv_strict(io.StringIO("a,b\n1,2\n\n3,4\n"), what="cases file")
    assert isinstance(df.attrs["lines"], np.ndarray) and df.attrs["lines"].dtype == np.int64
    assert df.attrs["lines"].tolist() == [2, 4]
