"""A process that keeps solving single shifts moves to the compiled kernels (issue 10: answer at once,
and stay fast): the first shifts run interpreted, without loading numba."""

import subprocess
import sys

CODE = r"""
import sys
import synchrosim
from synchrosim.solvers import interpreted
r0 = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
first = "numba" in sys.modules
for _ in range(interpreted.MAX_CALLS):
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
later = "numba" in sys.modules
print(first, later, r0.t_sync == r.t_sync, list(r0.omega_gear) == list(r.omega_gear))
"""


def test_single_shifts_start_interpreted_then_switch_to_the_compiled_kernel():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    first, later, same_t, same_traces = out.stdout.split()
    assert first == "False"          # the first shift needs no numba
    assert later == "True"           # after MAX_CALLS interpreted calls the compiled kernel takes over
    assert same_t == "True" and same_traces == "True"   # bit for bit the same answer either way


BATCH = r"""
import sys
import numpy as np
import synchrosim
from synchrosim.solvers import interpreted
rng = np.random.default_rng(4)
n = 1000
pairs = np.array([(a, b) for a in range(1, 8) for b in range(1, 8) if a != b])
k = rng.integers(0, len(pairs), n)
cases = {"shift_from": pairs[k, 0], "shift_to": pairs[k, 1], "engine_rpm": rng.uniform(1500, 9000, n),
         "delta_rpm": rng.uniform(5, 800, n), "fork_force_n": rng.uniform(100, 5000, n)}
first = synchrosim.solve_batch(cases)
loaded_first = "numba" in sys.modules
calls = 0
while "numba" not in sys.modules and calls < 500:    # the budget runs out: numba loads
    later = synchrosim.solve_batch(cases)
    calls += 1
later = synchrosim.solve_batch(cases)
same = all(np.array_equal(first[c].to_numpy(), later[c].to_numpy(), equal_nan=True)
           for c in first.columns if first[c].dtype.kind == "f")
print(loaded_first, "numba" in sys.modules, 0 < calls < 500, same, interpreted.BUDGET_S)
"""


def test_a_first_batch_runs_the_lanes_interpreted_within_a_budget_then_compiled():
    """Before numba is loaded a batch that fits the interpreter's budget runs the lanes of
    solvers/vector.py interpreted; when the budget is spent the compiled lanes take over, with the same
    bits (the same IEEE operations and numpy ufuncs)."""
    out = subprocess.run([sys.executable, "-c", BATCH], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    loaded_first, loaded_later, switched, same, _ = out.stdout.split()
    assert loaded_first == "False"
    assert loaded_later == "True" and switched == "True"
    assert same == "True"
