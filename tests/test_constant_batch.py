"""Large constant-force batches: the compiled finishing pass, the compiled validation screen and the
chunked solve give the results of the plain numpy path bit for bit, and memory stays near the
inputs plus the outputs (issue 10)."""

from __future__ import annotations

import os
import sys
import tracemalloc

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from synchrosim import api, scenario, solve_batch  # noqa: E402
from synchrosim.params import load_params  # noqa: E402

PARAMS = load_params()
PAIRS = np.array([(a, b) for a in range(1, 8) for b in range(1, 8) if a != b])


def _cases(n, seed=3):
    """Random constant-force scenarios over all 42 gear pairs, with tiny deficits, zero forces and bad rows."""
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(PAIRS), n)
    cols = {"shift_from": PAIRS[k, 0].astype(float), "shift_to": PAIRS[k, 1].astype(float),
            "engine_rpm": rng.uniform(1500.0, 9000.0, n), "delta_rpm": rng.uniform(5.0, 800.0, n),
            "fork_force_n": rng.uniform(200.0, 5000.0, n), "force_rise_ms": np.zeros(n),
            "mu_cone": rng.uniform(0.05, 0.2, n), "cone_diameter_mm": rng.uniform(40.0, 120.0, n),
            "n_cones": rng.integers(1, 5, n).astype(float)}
    cols["delta_rpm"][:300] = np.geomspace(1e-12, 1e-3, 300)       # deficits down to rounding
    cols["fork_force_n"][300:350] = 0.0                            # no force: never synchronizes
    cols["engine_rpm"][350:360] = -5.0                             # invalid rows
    cols["n_cones"][360:365] = 2.5
    cols["delta_rpm"][365:370] = np.nan
    cols["shift_to"][370:375] = cols["shift_from"][370:375]
    return cols


def _same(a, b):
    """Every result column equal to the last bit (NaNs included); the messages equal."""
    assert a.keys() == b.keys()
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if k == "error":
            assert (x == y).all(), k
            continue
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), k


def _solve(cols, monkeypatch, fused=True, screen=True, chunk=None, horizon_s=10.0, params=PARAMS):
    monkeypatch.setattr(api, "_FUSED_ROWS", 2048 if fused else 10 ** 12)
    monkeypatch.setattr(scenario, "SCREEN_ROWS", 2048 if screen else 10 ** 12)
    monkeypatch.setattr(api, "CHUNK_ROWS", chunk if chunk else 10 ** 12)
    # the exact path (the reference and the fallback of solvers/vector.py): _vector=False
    return api.solve_arrays({k: v.copy() for k, v in cols.items()}, horizon_s=horizon_s, params=params,
                            _vector=False)


@pytest.mark.parametrize("horizon_s", [10.0, 0.01])
def test_compiled_finishing_pass_is_the_numpy_path_bit_for_bit(monkeypatch, horizon_s):
    cols = _cases(20_000)
    fused = _solve(cols, monkeypatch, fused=True, horizon_s=horizon_s)
    plain = _solve(cols, monkeypatch, fused=False, horizon_s=horizon_s)
    _same(fused, plain)
    assert (fused["status"] == 3).sum() == 25
    for k, v in fused.items():                 # no negative zeros either way
        if k != "error" and v.dtype.kind == "f":
            assert not np.any((v == 0.0) & np.signbit(v)), k


@pytest.mark.parametrize("area", ["explicit", "none"])
def test_compiled_finishing_pass_with_a_set_area_or_none(monkeypatch, area):
    import dataclasses

    syn = PARAMS.synchronizer
    syn2 = (dataclasses.replace(syn, friction_area=1.2e-3) if area == "explicit"
            else dataclasses.replace(syn, friction_area=None, cone_width=None))
    params = dataclasses.replace(PARAMS, synchronizer=syn2)
    cols = _cases(5_000)
    fused = _solve(cols, monkeypatch, fused=True, params=params)
    _same(fused, _solve(cols, monkeypatch, fused=False, params=params))
    if area == "none":
        assert np.isnan(fused["specific_power_w_mm2"]).all() and np.isnan(fused["friction_area_mm2"]).all()
    else:
        assert (fused["friction_area_mm2"] == 1.2e-3 * 1e6).all()


def test_validation_screen_gives_the_same_rows_and_messages():
    n = 50_000
    cols = _cases(n)
    rng = np.random.default_rng(11)
    for k in cols:                                   # every kind of bad value in every column
        idx = rng.integers(0, n, 120)
        cols[k][idx[:20]] = np.nan
        cols[k][idx[20:40]] = np.inf
        cols[k][idx[40:60]] = -1.0
        cols[k][idx[60:80]] = 2.5
        cols[k][idx[80:100]] = 1e9
        cols[k][idx[100:]] = 0.0
    cols["delta_rpm"][rng.integers(0, n, 500)] = 20000.0     # downshifts whose deficit exceeds the target speed

    def run(screen):
        messages = scenario.empty_messages(n)
        messages[7] = "a message written before"
        return scenario.validate(cols, PARAMS, messages, screen=screen)

    bad_s, msg_s = run(True)
    bad_p, msg_p = run(False)
    assert np.array_equal(bad_s, bad_p) and (msg_s == msg_p).all()
    assert bad_p[7] and msg_s[7] == "a message written before"
    assert 500 < bad_p.sum() < n
    assert all(m != "" for m in msg_s[bad_s]) and all(m == "" for m in msg_s[~bad_s])


def test_chunked_solve_is_the_whole_solve_bit_for_bit(monkeypatch):
    cols = _cases(30_000)
    cols["engine_rpm"][20_000:20_005] = np.nan         # bad rows in a later chunk
    chunked = _solve(cols, monkeypatch, chunk=4096)
    whole = _solve(cols, monkeypatch)
    _same(chunked, whole)
    assert "engine_rpm = nan" in chunked["error"][20_002]


def test_empty_messages_are_those_of_np_full():
    m = scenario.empty_messages(1000)
    assert m.dtype == object and m.shape == (1000,) and all(x == "" for x in m)


def test_batch_peak_memory_is_near_inputs_plus_outputs(monkeypatch):
    """The peak of what solve_batch allocates, plus its inputs, is at most 1.2 x inputs + outputs
    (1.29 x and more before the chunked solve and the early release of the float copies of the
    inputs). Chunks of 16384 rows here, so that a test-sized batch holds many chunks, as 1e7 rows
    hold many of the default size."""
    monkeypatch.setattr(api, "CHUNK_ROWS", 16384)
    n = 300_000
    rng = np.random.default_rng(5)
    k = rng.integers(0, len(PAIRS), n)
    cases = {"shift_from": PAIRS[k, 0], "shift_to": PAIRS[k, 1], "engine_rpm": rng.uniform(1500.0, 9000.0, n),
             "delta_rpm": rng.uniform(5.0, 800.0, n), "fork_force_n": rng.uniform(200.0, 5000.0, n),
             "mu_cone": rng.uniform(0.05, 0.2, n), "cone_diameter_mm": rng.uniform(40.0, 120.0, n),
             "n_cones": rng.integers(1, 5, n)}
    solve_batch({k: v[:5000] for k, v in cases.items()})     # numba cache load outside the measurement
    inputs = sum(v.nbytes for v in cases.values())
    tracemalloc.start()
    try:
        df = solve_batch(cases)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    outputs = int(df.memory_usage(index=False, deep=False).sum())
    assert (inputs + peak) <= 1.2 * (inputs + outputs), (inputs + peak) / (inputs + outputs)
