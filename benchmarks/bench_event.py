"""The batched event solver (ramp force) against a scipy ``solve_ivp`` loop, measured in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_event.py [--n 100000] [--baseline-n 200] [--rtol 1e-10] [--json out.json]

What is measured
----------------
1. ``synchrosim.solvers.batched.solve_ramp_batch`` on N random scenarios
   (all 42 gear pairs of the 7-speed box, up and down; forces 200-5000 N,
   mu 0.05-0.2, cone diameters 40-120 mm, 1-4 cones, deficits 5-800 rpm,
   engine 1500-9000 rpm, force rise time uniform 0.5-40 ms; horizon 10 s;
   seeded). Coefficients are assembled once (``shift_coefficients``, timed
   apart); one warm-up call (numba JIT compile or cache load), then
   ``--repeats`` timed calls: best and median scenarios/s.
2. The baseline: the same equations integrated one scenario at a time with
   ``scipy.integrate.solve_ivp`` (DOP853, the same rtol, atol scaled as the
   solver's, the same four states), piecewise with the ramp's end as a step
   boundary, terminal events on the gap and on each speed reaching zero, up to
   the horizon, on the first ``--baseline-n`` scenarios; the time per
   scenario is extrapolated. Status (synced or not) and t_sync of both are
   compared on that subset.
3. One scenario (the thesis's Fig. 5-4 shift with a 10 ms ramp) with 400
   trace points from one solve (``solve_piecewise_traces``), timed over many
   calls after warm-up.
4. ``--orders``: scipy's RK45 (Dormand-Prince 5(4), the pair compiled here)
   against DOP853 (8(5,3)): right-hand-side evaluations per scenario for the
   ramp phase at the same rtol, the measure that decides which pair is worth
   compiling.

Measurements (2-core machine shared with other jobs; numba 0.68, scipy 1.17, rtol 1e-10)
------------------------------------------------------------------------------------------
``.venv/bin/python benchmarks/bench_event.py --n 100000 --baseline-n 200 --orders --repeats 7``::

    DOP853 (compiled, default)       806,746 scenarios/s (best of 7)
    Dormand-Prince 5(4) (compiled)   325,874 scenarios/s
    scipy solve_ivp DOP853 loop        1,035 scenarios/s (0.97 ms each)  -> ratio 780x
    agreement with the loop: 200/200 synced-or-not, t_sync within 8.3e-11 (the loop's own error)
    constant force: closed form 2,083,891/s, rise time 0 through this solver 2,209,532/s, identical
    one scenario, 400 trace points: 0.028 ms median
    RHS evaluations over the ramp (scipy): RK45 114, DOP853 46 -> DOP853 compiled

At a load average of 7 (other jobs) the same run gave 218,462/s (DOP853),
92,246/s (5(4)), 325/s for the loop: ratio 672x.

Libraries measured (in a separate venv under /tmp: jax 0.10.2, diffrax 0.7.2,
scikit-sundae 1.2.0; random ramp scenarios from the same distributions,
thesis reflection, rtol 1e-10, horizon 10 s, events on the gap and on both
speeds, the ramp's end as a boundary by integrating in two phases; timed after
JIT compilation, at a load average of about 5; throughput only, their event
results were not checked against the reference):

    diffrax, jax.vmap over 2000 scenarios, CPU:  Dopri8 1,951/s   Tsit5 4,711/s
      (the ramp phase alone: Dopri8 3,413/s with 1.7 steps per scenario, Tsit5 5,611/s)
    scikit-sundae CVODE (Adams, root finding), one scenario at a time: 323/s

Neither reaches 100,000/s on this machine (no GPU here, where diffrax might do
better), so the solver is a compiled pair (numba), as the issue allows.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time

import numpy as np

HORIZON = 10.0


def make_scenarios(n: int, seed: int) -> dict:
    """N random ramp scenarios (all gear pairs, up and down)."""
    rng = np.random.default_rng(seed)
    pairs = np.array([(a, b) for a in range(1, 8) for b in range(1, 8) if a != b])
    k = rng.integers(0, len(pairs), n)
    return {
        "shift_from": pairs[k, 0].astype(np.int64),
        "shift_to": pairs[k, 1].astype(np.int64),
        "engine_rpm": rng.uniform(1500.0, 9000.0, n),
        "delta_rpm": rng.uniform(5.0, 800.0, n),
        "fork_force_n": rng.uniform(200.0, 5000.0, n),
        "force_rise_ms": rng.uniform(0.5, 40.0, n),
        "mu_cone": rng.uniform(0.05, 0.2, n),
        "cone_diameter_mm": rng.uniform(40.0, 120.0, n),
        "n_cones": rng.integers(1, 5, n).astype(np.int64),
    }


def coefficients(cases):
    from synchrosim.model import RPM, shift_coefficients
    from synchrosim.params import load_params

    params = load_params()
    # a downshift's deficit must stay below its target engine speed (the gear would start at <= 0)
    ratios = np.asarray(params.gearbox.ratios)
    target = cases["engine_rpm"] * ratios[cases["shift_to"] - 1] / ratios[cases["shift_from"] - 1]
    delta = np.where(cases["shift_to"] < cases["shift_from"], np.minimum(cases["delta_rpm"], 0.9 * target),
                     cases["delta_rpm"])
    return shift_coefficients(params, cases["shift_from"], cases["shift_to"], cases["engine_rpm"] * RPM,
                              delta * RPM, cases["mu_cone"], cases["cone_diameter_mm"] * 1e-3, cases["n_cones"])


def coefficient_args(c):
    from synchrosim.solvers.batched import coefficient_arrays

    return coefficient_arrays(c)


# --------------------------------------------------------------------------- the scipy baseline

def baseline_one(g0, wh0, a_g, b_g, j_g, sp, j_h, k2, k1, k0, fp, force, rise, horizon, rtol, method="DOP853",
                 ramp_only=False):
    """One ramp scenario with solve_ivp: returns (synced, t_sync or nan, t_end, nfev)."""
    from scipy.integrate import solve_ivp

    wg0 = wh0 + g0

    def rhs(t, y):
        f = force * min(t / rise, 1.0)
        wg = wg0 + y[0]
        wh = wh0 + y[1]
        return [-(sp * f + a_g * wg + b_g) / j_g, ((sp - fp) * f - ((k2 * wh + k1) * wh + k0)) / j_h,
                f * (g0 + y[0] - y[1]), f * wh]

    def gap(t, y):
        return g0 + y[0] - y[1]

    def gear_stop(t, y):
        return wg0 + y[0]

    def hub_stop(t, y):
        return wh0 + y[1]

    for ev in (gap, gear_stop, hub_stop):
        ev.terminal = True
    gear_stop.direction = hub_stop.direction = -1.0
    sc = abs(g0)
    atol = np.array([rtol * sc, rtol * sc, 1e-12, 1e-12])
    y = np.zeros(4)
    nfev = 0
    edges = [0.0, rise] if ramp_only else ([0.0, rise, horizon] if rise < horizon else [0.0, horizon])
    for a, b in zip(edges[:-1], edges[1:]):
        sol = solve_ivp(rhs, (a, b), y, method=method, rtol=rtol, atol=atol, events=[gap, gear_stop, hub_stop])
        nfev += sol.nfev
        if sol.t_events[0].size:
            t = float(sol.t_events[0][0])
            return True, t, t, nfev
        if sol.t_events[1].size or sol.t_events[2].size:
            return False, math.nan, float(sol.t[-1]), nfev
        y = sol.y[:, -1]
    return False, math.nan, edges[-1], nfev


def bench_baseline(args_rows, m, rtol):
    baseline_one(*[a[0] for a in args_rows], HORIZON, rtol)      # import scipy, warm caches
    synced = np.zeros(m, dtype=bool)
    t_sync = np.full(m, math.nan)
    t0 = time.perf_counter()
    for i in range(m):
        synced[i], t_sync[i], _, _ = baseline_one(*[float(a[i]) for a in args_rows], HORIZON, rtol)
    elapsed = time.perf_counter() - t0
    return synced, t_sync, {"n": m, "elapsed_s": elapsed, "per_s": m / elapsed, "mean_ms": 1e3 * elapsed / m}


def bench_orders(args_rows, m, rtol):
    """RHS evaluations per scenario over the ramp phase: RK45 vs DOP853 (scipy, same rtol)."""
    out = {}
    for method in ("RK45", "DOP853"):
        nf = [baseline_one(*[float(a[i]) for a in args_rows], HORIZON, rtol, method=method, ramp_only=True)[3]
              for i in range(m)]
        out[method] = {"mean_nfev": float(np.mean(nf)), "median_nfev": float(np.median(nf))}
    return out


# --------------------------------------------------------------------------- the batched solver

def _timed(fn, repeats):
    t0 = time.perf_counter()
    out = fn()
    warm = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, warm, times


def bench_solver(c, force, rise_s, repeats, rtol, method="DOP853"):
    from synchrosim.solvers.batched import solve_ramp_batch

    args = coefficient_args(c)
    out, warm, times = _timed(lambda: solve_ramp_batch(*args, force, rise_s, HORIZON, rtol=rtol, method=method),
                              repeats)
    n = len(force)
    best, med = min(times), statistics.median(times)
    return out, {"n": n, "warmup_s": warm, "times_s": times, "best_s": best, "median_s": med,
                 "best_per_s": n / best, "median_per_s": n / med}


def bench_constant(c, force, repeats):
    """Constant force (rise time 0): the closed form alone vs the batched solver's step path."""
    from synchrosim.solvers.batched import solve_ramp_batch
    from synchrosim.solvers.closed_form import solve_constant_force

    n = len(force)

    def closed():
        return solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), HORIZON)

    def batched():
        return solve_ramp_batch(*coefficient_args(c), force, 0.0, HORIZON)

    ref, out = closed(), batched()
    t_cf, t_b = [], []
    for _ in range(repeats):            # interleaved, so that a busy moment hits both alike
        t0 = time.perf_counter()
        ref = closed()
        t_cf.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        out = batched()
        t_b.append(time.perf_counter() - t0)
    same = all(np.array_equal(out[k], v, equal_nan=True) for k, v in ref.items())
    return {"closed_form_best_per_s": n / min(t_cf), "batched_rise0_best_per_s": n / min(t_b),
            "closed_form_median_per_s": n / statistics.median(t_cf),
            "batched_rise0_median_per_s": n / statistics.median(t_b), "identical": bool(same)}


def bench_traces(repeats, rtol):
    from synchrosim.model import RPM, shift_coefficients
    from synchrosim.params import load_params
    from synchrosim.solvers.batched import ramp_table, solve_piecewise_traces

    c = shift_coefficients(load_params(), np.array([1]), np.array([2]), np.array([9000.0 * RPM]),
                           np.array([500.0 * RPM]), np.array([0.10]), np.array([0.0841]), np.array([3]))
    one = [float(np.ravel(x)[0]) for x in coefficient_args(c)]
    table = ramp_table(1500.0, 10e-3)
    for _ in range(50):
        r = solve_piecewise_traces(*one, *table, HORIZON, n_points=400, rtol=rtol)
    times = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        r = solve_piecewise_traces(*one, *table, HORIZON, n_points=400, rtol=rtol)
        times[i] = time.perf_counter() - t0
    assert r["time"].size == 400 and r["status"] == "synced"
    return {"repeats": repeats, "mean_ms": 1e3 * times.mean(), "median_ms": 1e3 * float(np.median(times)),
            "best_ms": 1e3 * times.min(), "t_sync_s": r["t_sync"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--baseline-n", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--orders", action="store_true", help="also count RHS evaluations of RK45 vs DOP853")
    ap.add_argument("--methods", default="DOP853,RK45",
                    help="compiled pairs to time (the first is compared with the baseline)")
    ap.add_argument("--json", help="write the measurements here")
    a = ap.parse_args(argv)

    import numba

    cases = make_scenarios(a.n, a.seed)
    coefficients(make_scenarios(10, a.seed))          # load the parameter set, first calls
    t0 = time.perf_counter()
    c = coefficients(cases)
    t_coef = time.perf_counter() - t0
    force = cases["fork_force_n"]
    rise_s = cases["force_rise_ms"] * 1e-3
    methods = [m.strip() for m in a.methods.split(",") if m.strip()]
    per_method = {}
    print(f"batched event solver: {a.n} ramp scenarios, {numba.get_num_threads()} threads, rtol {a.rtol:g}, "
          f"horizon {HORIZON:g} s")
    for meth in methods:
        o, r = bench_solver(c, force, rise_s, a.repeats, a.rtol, meth)
        per_method[meth] = r
        if meth == methods[0]:
            out, sol = o, r
        print(f"  {meth:>6}: warm-up {r['warmup_s']:.2f} s; best {r['best_s'] * 1e3:.1f} ms = "
              f"{r['best_per_s']:,.0f} scenarios/s; median {r['median_per_s']:,.0f} scenarios/s")
    print(f"  (coefficient assembly, not included: {t_coef * 1e3:.1f} ms)")
    from synchrosim.solvers.closed_form import STATUS_NAMES

    counts = np.bincount(out["status"].astype(np.int64), minlength=len(STATUS_NAMES))
    print("  statuses: " + ", ".join(f"{k} {v}" for k, v in zip(STATUS_NAMES, counts)))

    m = min(a.baseline_n, a.n)
    rows = [np.asarray(x, dtype=float) * np.ones(a.n) for x in coefficient_args(c)] + [force, rise_s]
    rows = [r[:m] for r in rows]
    b_synced, b_t, base = bench_baseline(rows, m, a.rtol)
    per_batch = 1.0 / sol["best_per_s"]
    per_base = base["elapsed_s"] / m
    ratio = per_base / per_batch
    lib_synced = out["status"][:m] == 0
    agree = int(np.sum(lib_synced == b_synced))
    both = lib_synced & b_synced
    t_err = np.abs(out["t_sync"][:m][both] - b_t[both]) / b_t[both] if both.any() else np.array([0.0])
    print(f"scipy solve_ivp DOP853 loop (same rtol): {m} scenarios in {base['elapsed_s']:.2f} s = "
          f"{base['mean_ms']:.3f} ms/scenario ({base['per_s']:,.0f}/s)")
    print(f"  ratio batched / scipy loop: {ratio:,.0f}x")
    print(f"  agreement on synced-or-not: {agree}/{m}; t_sync max rel diff {t_err.max():.2e}, "
          f"median {np.median(t_err):.2e} (the baseline's own error is ~rtol)")
    const = bench_constant(c, force, a.repeats)
    print(f"constant force, same {a.n} scenarios: closed form {const['closed_form_best_per_s']:,.0f}/s, "
          f"batched solver with rise time 0 {const['batched_rise0_best_per_s']:,.0f}/s (best of {a.repeats}); "
          f"identical results: {const['identical']}")
    tr = bench_traces(2000, a.rtol)
    print(f"one scenario with 400 trace points (Fig. 5-4 with a 10 ms ramp): mean {tr['mean_ms']:.4f} ms, "
          f"median {tr['median_ms']:.4f} ms, best {tr['best_ms']:.4f} ms")
    orders = None
    if a.orders:
        orders = bench_orders(rows, min(m, 200), a.rtol)
        print("RHS evaluations over the ramp phase (scipy, same rtol): "
              + ", ".join(f"{k} mean {v['mean_nfev']:.1f} / median {v['median_nfev']:.0f}" for k, v in orders.items()))
    goals = {"scenarios_per_s>=1e5": sol["best_per_s"] >= 1e5, "ratio>=300": ratio >= 300,
             "traces<=1ms": tr["median_ms"] <= 1.0}
    print("goals: " + ", ".join(f"{k}: {'met' if v else 'NOT met'}" for k, v in goals.items()))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                                   "numba": numba.__version__}, "args": vars(a), "solver": sol,
                       "methods": per_method, "constant_force": const,
                       "baseline": base, "ratio": ratio, "agreement": agree, "t_sync_max_rel_diff": float(t_err.max()),
                       "traces": tr, "orders": orders, "goals": goals}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
