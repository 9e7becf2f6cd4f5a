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
