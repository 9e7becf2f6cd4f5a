"""The generic model solver against the specialized batched kernel, measured in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_generic.py [--n 100000] [--repeats 3] [--rtol 1e-10] [--json out.json]

What is measured
----------------
1. Compile time of the generic solver for the two-inertia model
   (``synchrosim.solvers.generic``: the kernel closes over the model's njit
   functions, so numba cannot cache it on disk; the serial and the parallel
   kernels compile separately at their first use).
2. N random ramp scenarios (the distributions of benchmarks/bench_event.py:
   all gear pairs, forces 200-5000 N, rise 0.5-40 ms, horizon 10 s, seeded):
   ``batched.solve_ramp_batch`` (specialized: DOP853 over the ramp, the closed
   form after it) and ``generic.solve`` with ``TwoInertiaConePhase`` (DOP853
   over the whole run, per-row ramp tables); best of ``--repeats``
   scenarios/s each, their ratio, and their agreement (statuses, t_sync).
3. The same at constant force: the closed form against the generic solver.
4. One scenario with 400 trace points: ``batched.solve_piecewise_traces``
   against ``generic.solve(..., trace_times=...)``.

Measurements (2-core machine shared with other jobs; numba 0.68; rtol 1e-10)
-----------------------------------------------------------------------------
See docs/solvers.md ("Generic model solver") for the numbers of the last run.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from bench_event import HORIZON, coefficients, make_scenarios  # noqa: E402


def _best(fn, repeats):
    times = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--seed", type=int, default=2016)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)

    from synchrosim.models import two_inertia_cone_phase
    from synchrosim.params import load_params
    from synchrosim.solvers import batched, closed_form, generic

    cases = make_scenarios(a.n, a.seed)
    c = coefficients(cases)
    params = load_params()
    model = two_inertia_cone_phase()
    # the same (clipped) deficits as bench_event.coefficients, via the coefficients themselves
    P = model.from_coefficients(c, cases["mu_cone"], params.synchronizer.cone_angle)
    force = cases["fork_force_n"]
    rise = cases["force_rise_ms"] * 1e-3
    n = a.n
    table = (np.stack([np.zeros(n), rise], 1), np.stack([np.zeros(n), force], 1))
    res = {"n": n, "rtol": a.rtol, "cpus": os.cpu_count(), "load_average": os.getloadavg()[0]}

    # 1. compile time
    t0 = time.perf_counter()
    generic.solve(model, P[:4], (table[0][:4], table[1][:4]), HORIZON, rtol=a.rtol, parallel=False)
    res["compile_serial_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    generic.solve(model, P[:4], (table[0][:4], table[1][:4]), HORIZON, rtol=a.rtol, parallel=True)
    res["compile_parallel_s"] = time.perf_counter() - t0
    batched.solve_ramp_batch(*batched.coefficient_arrays(c), force, rise, HORIZON, rtol=a.rtol)   # warm-up

    # 2. ramp throughput, same run
    tb, tb_med, ref = _best(lambda: batched.solve_ramp_batch(*batched.coefficient_arrays(c), force, rise, HORIZON,
                                                             rtol=a.rtol), a.repeats)
    tg, tg_med, run = _best(lambda: generic.solve(model, P, table, HORIZON, rtol=a.rtol), a.repeats)
    synced = ref["status"] == 0
    res.update({
        "ramp_specialized_per_s": n / tb, "ramp_generic_per_s": n / tg, "ramp_ratio_specialized_over_generic": tg / tb,
        "ramp_status_agreement": float(np.mean(run.status_code == ref["status"])),
        "ramp_status_disagreements": int(np.sum(run.status_code != ref["status"])),
        "ramp_t_sync_max_rel_diff": float(np.max(np.abs(run.t_sync[synced] - ref["t_sync"][synced])
                                                 / ref["t_sync"][synced])),
        "generic_steps_median": float(np.median(run.n_steps)),
    })

    # 3. constant force
    args_cf = (c.gap0, c.omega_hub0, *c.kernel_args(force), HORIZON)
    closed_form.solve_constant_force(*args_cf)
    tc, _m, cref = _best(lambda: closed_form.solve_constant_force(*args_cf), a.repeats)
    const = (np.zeros((n, 1)), force.reshape(-1, 1))
    tgc, _m, crun = _best(lambda: generic.solve(model, P, const, HORIZON, rtol=a.rtol), a.repeats)
    cs = cref["status"] == 0
    res.update({
        "constant_closed_form_per_s": n / tc, "constant_generic_per_s": n / tgc,
        "constant_status_agreement": float(np.mean(crun.status_code == cref["status"])),
        "constant_status_disagreements": int(np.sum(crun.status_code != cref["status"])),
        "constant_t_sync_max_rel_diff": float(np.max(np.abs(crun.t_sync[cs] - cref["t_sync"][cs])
                                                     / cref["t_sync"][cs])),
    })

    # 4. one scenario with 400 trace points
    i = 0
    coef = [np.ravel(x)[i] if np.ndim(x) else x for x in batched.coefficient_arrays(c)]
    tt, ff = table[0][i], table[1][i]
    one = batched.solve_piecewise_traces(*coef, tt, ff, 0.51, rtol=a.rtol)
    grid = np.linspace(0.0, one["t_end"], 400)
    reps = 200
    times_b, times_g = [], []
    for _ in range(reps):
        t0 = time.perf_counter()
        batched.solve_piecewise_traces(*coef, tt, ff, 0.51, rtol=a.rtol, trace_times=grid)
        times_b.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        generic.solve(model, P[i], (tt, ff), 0.51, rtol=a.rtol, trace_times=grid)
        times_g.append(time.perf_counter() - t0)
    res["traces_specialized_ms"] = 1e3 * statistics.median(times_b)
    res["traces_generic_ms"] = 1e3 * statistics.median(times_g)

    print(f"generic solver, two-inertia model, n = {n}, rtol {a.rtol:g}, load average {res['load_average']:.1f}")
    print(f"  compile: serial {res['compile_serial_s']:.1f} s, parallel {res['compile_parallel_s']:.1f} s "
          f"(once per model and process)")
    print(f"  ramp: specialized {res['ramp_specialized_per_s']:,.0f}/s, generic {res['ramp_generic_per_s']:,.0f}/s "
          f"-> ratio {res['ramp_ratio_specialized_over_generic']:.1f}x "
          f"(generic median {res['generic_steps_median']:.0f} steps per scenario)")
    print(f"    agreement: {res['ramp_status_disagreements']} of {n} statuses differ, t_sync within "
          f"{res['ramp_t_sync_max_rel_diff']:.1e}")
    print(f"  constant force: closed form {res['constant_closed_form_per_s']:,.0f}/s, generic "
          f"{res['constant_generic_per_s']:,.0f}/s; {res['constant_status_disagreements']} statuses differ, "
          f"t_sync within {res['constant_t_sync_max_rel_diff']:.1e}")
    print(f"  one scenario, 400 trace points: specialized {res['traces_specialized_ms']:.3f} ms, generic "
          f"{res['traces_generic_ms']:.3f} ms (median of {reps})")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(res, fh, indent=2)
    return res


if __name__ == "__main__":
    main()
