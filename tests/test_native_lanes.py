"""One compiled call a chunk (solvers/native.py, solvers/vector.py's ``_chunk``) and the interpreted lanes on
arrays (solvers/array_lanes.py): issue 10.

The reference of every comparison is the lanes' own other path, to the last bit: numpy's loops called from
compiled code against the ufuncs called from Python; a column of any dtype against its float64 conversion
by numpy; the passes run on arrays by the interpreter against the compiled passes; a translated function
against the same function run by Python value by value. The lanes themselves are checked against the
exact kernel in test_vector.py.
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from synchrosim import scenario, solve_batch  # noqa: E402
from synchrosim.params import load_params  # noqa: E402
from synchrosim.solvers import array_lanes, interpreted, native, vector  # noqa: E402

PARAMS = load_params()
PAIRS = np.array([(a, b) for a in range(1, 8) for b in range(1, 8) if a != b])
RANGES = vector.input_ranges(scenario.INPUTS, PARAMS.gearbox.n_gears)


def _cases(n, seed):
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(PAIRS), n)
    return {"shift_from": PAIRS[k, 0], "shift_to": PAIRS[k, 1], "engine_rpm": rng.uniform(1000.0, 9500.0, n),
            "delta_rpm": rng.uniform(1.0, 2000.0, n), "fork_force_n": rng.uniform(50.0, 6000.0, n),
            "mu_cone": rng.uniform(0.03, 0.25, n), "cone_diameter_mm": rng.uniform(30.0, 150.0, n),
            "n_cones": rng.integers(1, 6, n)}


def _columns(cols):
    return [cols.get(k, float(v)) for k, v in scenario.defaults(PARAMS).items()]


def _solve(solver, cols, n):
    return solver.solve_chunked(_columns(cols), n, PARAMS, 10.0, RANGES)


def _same_bits(a, b):
    for x, y in zip(a, b):
        x, y = np.ascontiguousarray(x), np.ascontiguousarray(y)
        assert x.shape == y.shape and np.array_equal(x.view(np.uint8), y.view(np.uint8))


def _rough(n, seed):
    """Scenarios with rows the lanes leave to the exact kernel: out of range, not finite, whole numbers that are
    not, the same gear twice, no deficit, no force, a ramp, deficits down to rounding."""
    cols = {k: np.asarray(v, dtype=float) for k, v in _cases(n, seed).items()}
    cols["force_rise_ms"] = np.zeros(n)
    cols["engine_rpm"][:5] = [-5.0, np.nan, np.inf, 0.0, 2e5]
    cols["n_cones"][5:8] = [2.5, 0.0, 9.0]
    cols["shift_to"][8:10] = cols["shift_from"][8:10]
    cols["delta_rpm"][10:20] = 0.0
    cols["fork_force_n"][20:30] = 0.0
    cols["force_rise_ms"][30:40] = 7.5
    cols["delta_rpm"][40:45] = np.geomspace(1e-12, 1e-6, 5)
    return cols


def test_numpys_own_loops_are_found_and_give_the_ufuncs_bits():
    lp = native.loop_table(vector.UFUNCS)
    assert lp is not None and lp.shape == (2 * len(vector.UFUNCS),) and (lp[::2] != 0).all()
    # through the compiled passes: the same bits as the ufuncs called from Python between the same passes
    cols = _cases(3 * vector.CHUNK + 77, seed=3)
    n = len(cols["shift_from"])
    native_run = _solve(vector, cols, n)
    lp_ = vector._loops
    try:
        vector._loops = lambda: None
        python_run = _solve(vector, cols, n)
    finally:
        vector._loops = lp_
    _same_bits(native_run[:3], python_run[:3])
    assert np.array_equal(native_run[3], python_run[3])


def test_a_ufunc_whose_loop_cannot_be_checked_is_refused():
    assert native.loop_table(("add",)) is None         # two inputs: not a d->d loop
    assert native.loop_table(("isnan",)) is None       # d->? : no d->d loop


def test_rows_left_to_the_exact_kernel_are_the_same_on_every_path():
    cols = _rough(2 * vector.CHUNK + 500, seed=5)
    n = len(cols["shift_from"])
    compiled = _solve(vector, cols, n)
    arrays = _solve(interpreted.vector(), cols, n)
    # the refused rows, the ramps and rows decided elsewhere by the exact kernel, in order
    assert set(range(10)) | set(range(30, 40)) <= set(compiled[3].tolist()) and np.all(np.diff(compiled[3]) > 0)
    assert np.array_equal(compiled[3], arrays[3])
    keep = np.setdiff1d(np.arange(n), compiled[3])        # the rows the lanes decide
    _same_bits([compiled[0][keep], compiled[1][keep], np.asarray(compiled[2])[:, keep]],
               [arrays[0][keep], arrays[1][keep], np.asarray(arrays[2])[:, keep]])


@pytest.mark.parametrize("dtype", ["float32", "int64", "int32", "int16", "int8", "uint64", "uint32", "uint16",
                                   "uint8", ">f8", "float16"])
def test_a_column_of_any_dtype_reads_as_numpy_converts_it(dtype):
    cols = _cases(vector.CHUNK + 33, seed=7)
    n = len(cols["shift_from"])
    conv = dict(cols)
    for k in ("shift_from", "shift_to", "n_cones") + (("engine_rpm", "fork_force_n") if "f" in dtype else ()):
        conv[k] = cols[k].astype(dtype)
    as_float = {k: np.asarray(v, dtype=np.float64) for k, v in conv.items()}
    _same_bits(_solve(vector, conv, n)[:3], _solve(vector, as_float, n)[:3])


def test_a_strided_column_reads_as_its_copy():
    cols = _cases(2 * (vector.CHUNK + 9), seed=8)
    strided = {k: v[::2] for k, v in cols.items()}
    assert strided["engine_rpm"].strides[0] == 16
    copied = {k: np.ascontiguousarray(v) for k, v in strided.items()}
    n = len(copied["shift_from"])
    _same_bits(_solve(vector, strided, n)[:3], _solve(vector, copied, n)[:3])


def test_the_result_copies_every_input_column_with_its_dtype():
    """The result's input columns are made inside the compiled chunks (contiguous, plain dtypes) or by numpy
    (text, a strided view): equal to the inputs, the same dtypes, no shared memory."""
    cols = _cases(2 * vector.CHUNK + 5, seed=9)
    n = len(cols["shift_from"])
    cases = {"shift_from": cols["shift_from"].astype(np.int16), "shift_to": cols["shift_to"].astype(np.uint8),
             "engine_rpm": cols["engine_rpm"].astype(np.float32), "delta_rpm": np.repeat(cols["delta_rpm"], 2)[::2],
             "fork_force_n": cols["fork_force_n"], "label": np.array([f"case {i}" for i in range(n)], dtype=object),
             "run": np.arange(n, dtype=np.int64)}
    df = solve_batch(cases)
    for k, v in cases.items():
        got = df[k].to_numpy()
        assert got.dtype == v.dtype, k
        assert np.array_equal(got, v), k
        assert not np.shares_memory(got, v), k
    plain = solve_batch({k: np.ascontiguousarray(v, dtype=np.float64) for k, v in cases.items() if k != "label"})
    for k in ("status", "reason"):
        assert list(df[k]) == list(plain[k]), k
    for k in ("t_sync_s", "energy_dissipated_j"):
        assert np.array_equal(df[k].to_numpy(), plain[k].to_numpy(), equal_nan=True), k


# ------------------------------------------------------------------ the translation to arrays

SOURCE = '''
ARRAY_LANES = ("pick", "count", "choose", "clamp")

def pick(x, y):
    a = x if x > 0.0 else -x
    b = min(a, y) if (a < 1.0 and not y > 2.0) or y < -1.0 else max(a, y)
    return b + (1.0 if 0.0 < x < 0.5 else 0.0) + float(2)

def choose(s, x):
    if s == 0.0:
        return x, 1.0
    if s == 1.0:
        return -x, 2.0
    return 0.0 * x, 3.0

def count(m, b, out):
    n = 0
    for j in range(m):
        v = b[j]
        n += 1 if v > 0.5 else 0
        out[j] = v
        if v < 0.25:
            out[j] = -1.0
    return n

def clamp(m, b, steps):
    for j in range(m):
        for _ in range(steps):
            v = b[j]
            if not (v > 1.0):
                break
            b[j] = v * 0.5 if v > 1.0 else v      # a step leaves a lane that is done as it is
'''


def _run(source, translate):
    code = compile(array_lanes.transform(source, "<test>", ("pick", "count", "choose", "clamp")), "<test>", "exec") \
        if translate else compile(source, "<test>", "exec")
    ns = dict(array_lanes.HELPERS)
    exec(code, ns)
    return ns


def test_a_translated_function_on_arrays_gives_pythons_values_for_every_element():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-3, 3, 400), [0.0, -0.0, 0.25, 0.5, 1.0, 2.0, np.nan, np.inf]])
    y = np.concatenate([rng.uniform(-3, 3, 400), [np.nan, 1.0, 2.0, -1.0, 0.5, 3.0, 0.0, np.nan]])
    arr, ref = _run(SOURCE, True), _run(SOURCE, False)
    got = arr["pick"](x, y)
    want = np.array([ref["pick"](a, b) for a, b in zip(x, y)])
    assert np.array_equal(got, want, equal_nan=True)
    s = rng.integers(0, 3, x.size).astype(float)
    with np.errstate(invalid="ignore"):                  # 0 * inf, in both
        g1, g2 = arr["choose"](s, x)
        w = [ref["choose"](a, b) for a, b in zip(s, x)]
    assert np.array_equal(g1, [v[0] for v in w], equal_nan=True) and np.array_equal(g2, [v[1] for v in w])
    b = rng.uniform(0, 1, 300)
    out_a, out_r = np.zeros(300), np.zeros(300)
    assert arr["count"](300, b, out_a) == ref["count"](300, b, out_r) == int((b > 0.5).sum())
    assert np.array_equal(out_a, out_r)
    c_a = rng.uniform(0, 40, 200)
    c_r = c_a.copy()
    arr["clamp"](200, c_a, 3)
    ref["clamp"](200, c_r, 3)
    assert np.array_equal(c_a, c_r)


@pytest.mark.parametrize("body, what", [
    ("    while x > 0:\n        x -= 1\n    return x", "while"),
    ("    if x > 0:\n        x = 1\n    else:\n        x = 2\n    return x", "else"),
    ("    return min(x, 1.0, 2.0)", "min"),
    ("    if x > 0:\n        y = 1\n    return x", "if statement"),
    # constructs whose meaning would change on arrays
    ("    for j in range(m):\n        x = b[j]\n        x += 0.5\n        b[j] = x", "augmented assignment"),
    ("    for j in range(m):\n        b[j] = b[j] or 7.0", "and/or of a value"),
    ("    for j in range(m):\n        b[j] = 1.0\n    else:\n        pass", "with else"),
])
def test_a_construct_without_an_elementwise_translation_is_refused(body, what):
    with pytest.raises(array_lanes.LaneSourceError, match=what):
        array_lanes.transform(f"def f(x, m, b):\n{body}\n", "<test>", ("f",))


def test_a_listed_function_that_is_missing_is_refused():
    with pytest.raises(array_lanes.LaneSourceError, match="not found"):
        array_lanes.transform("def f(x):\n    return x\n", "<test>", ("f", "g"))


def test_every_listed_pass_of_the_lanes_translates():
    with open(vector.__file__) as f:
        source = f.read()
    tree = array_lanes.transform(source, vector.__file__, vector.ARRAY_LANES)
    names = {n.name for n in tree.body if hasattr(n, "name")}
    assert set(vector.ARRAY_LANES) <= names


def test_the_translated_module_is_kept_on_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("SYNCHROSIM_KERNEL_CACHE", str(tmp_path))
    with open(vector.__file__) as f:
        source = f.read()
    first = array_lanes.code_for(source, vector.__file__)
    kept = list(tmp_path.glob("array_lanes_*.marshal"))
    assert len(kept) == 1

    def refuse(*args, **kwargs):
        raise AssertionError("translated again")

    monkeypatch.setattr(array_lanes, "transform", refuse)
    assert array_lanes.code_for(source, vector.__file__) == first
    # another source: another file (a stale translation is never used)
    with pytest.raises(AssertionError, match="translated again"):
        array_lanes.code_for(source + "\n# changed\n", vector.__file__)


def test_native_loops_can_be_turned_off_with_the_same_results(monkeypatch):
    """``SYNCHROSIM_NATIVE_LOOPS=0`` (and a numpy whose ufunc struct is not known) keeps the ufuncs called
    from Python: the same bits."""
    cols = _cases(vector.CHUNK + 11, seed=12)
    n = len(cols["shift_from"])
    on = _solve(vector, cols, n)
    native.loop_table.cache_clear()
    monkeypatch.setenv("SYNCHROSIM_NATIVE_LOOPS", "0")
    try:
        assert native.loop_table(vector.UFUNCS) is None
        _same_bits(_solve(vector, cols, n)[:3], on[:3])
        monkeypatch.delenv("SYNCHROSIM_NATIVE_LOOPS")
        native.loop_table.cache_clear()
        monkeypatch.setattr(native.np, "__version__", "3.0.0")
        assert native.loop_table(vector.UFUNCS) is None
    finally:
        native.loop_table.cache_clear()


def test_an_error_in_one_thread_stops_the_others_before_the_call_returns(monkeypatch):
    """The compiled chunks hold the columns' addresses, not the arrays: when one chunk fails (or the caller
    is interrupted), no chunk may still run once solve_chunked has raised, or it would read freed memory."""
    import threading
    import time

    if vector._threads() < 2:
        pytest.skip("one core: the chunks run on one thread")
    real = vector._chunk
    starts, ends = [], []

    def chunk(lo, *args):
        starts.append(time.perf_counter())
        if lo == vector.CHUNK:                     # the second chunk fails
            raise MemoryError("chunk failed")
        time.sleep(0.002)
        try:
            return real(lo, *args)
        finally:
            ends.append(time.perf_counter())

    monkeypatch.setattr(vector, "_chunk", chunk)
    cols = _cases(60 * vector.CHUNK, seed=13)
    cols["engine_rpm"] = np.repeat(cols["engine_rpm"], 2)[::2]          # strided: converted, held by the call
    n = len(cols["shift_from"])
    with pytest.raises(MemoryError, match="chunk failed"):
        _solve(vector, cols, n)
    raised = time.perf_counter()
    time.sleep(0.05)
    assert len(starts) < 60 and max(ends) <= raised and threading.active_count() >= 1


def test_a_column_of_another_length_is_refused_not_read_past_its_end():
    cols = _cases(5000, seed=14)
    cols["engine_rpm"] = cols["engine_rpm"][:10]
    with pytest.raises(ValueError, match="has shape"):
        _solve(vector, cols, 5000)


def test_a_lane_loop_inside_a_loop_over_steps_translates():
    src = "def f(m, b, steps):\n    for _ in range(steps):\n        for j in range(m):\n            b[j] = b[j] * 0.5\n"
    ns = dict(array_lanes.HELPERS)
    exec(compile(array_lanes.transform(src, "<test>", ("f",)), "<test>", "exec"), ns)
    b = np.arange(8.0)
    ns["f"](8, b, 3)
    assert np.array_equal(b, np.arange(8.0) / 8.0)


def test_a_damaged_cache_file_is_made_again(tmp_path, monkeypatch):
    import marshal

    monkeypatch.setenv("SYNCHROSIM_KERNEL_CACHE", str(tmp_path))
    with open(vector.__file__) as f:
        source = f.read()
    first = array_lanes.code_for(source, vector.__file__)
    (path,) = tmp_path.glob("array_lanes_*.marshal")
    for damage in (marshal.dumps(None), path.read_bytes()[:-7], b"", marshal.dumps(compile("x = 1", "x", "exec"))):
        path.write_bytes(damage)
        assert array_lanes.code_for(source, vector.__file__) == first
        assert array_lanes.code_for(source, vector.__file__) == first        # and the file is whole again
    assert not list(tmp_path.glob(".array_lanes_*"))                        # no temporary file left
