"""Throughput of synchrosim against a scipy ``solve_ivp`` loop, measured in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_batch.py [--n 1000000] [--baseline-n 200] [--json out.json]

What is measured
----------------
1. ``synchrosim.solve_batch`` on N random constant-force scenarios given as
   arrays (all 42 gear pairs of the 7-speed box, up and down; forces
   200-5000 N, mu 0.05-0.2, cone diameters 40-120 mm, 1-4 cones, deficits
   5-800 rpm, engine 1500-9000 rpm; seeded). One warm-up call (numba JIT
   compile or cache load, first-touch of the arrays), then ``--repeats``
   timed calls: best and median scenarios/s.
2. The baseline: thesis Appendix C written here from scratch (not from the
   library) and integrated one scenario at a time with
   ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-10, terminal event on
   w_g - w_h, horizon 10 s) on the first ``--baseline-n`` of the same
   scenarios. The drag laws hold for forward rotation only, so the baseline
   also stops when a speed reaches zero (two more terminal events), as the
   library does; this costs nothing for the scenarios that synchronize.
3. The ratio batch / baseline and the agreement of both on status and
   t_sync over the baseline subset.
4. One ``simulate_shift`` call with traces (the thesis's Fig. 5-4 case),
   timed over many calls after warm-up, against one baseline scenario.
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

# --------------------------------------------------------------------------- the model (Appendix C)

RATIOS = np.array([3.077, 2.185, 1.626, 1.286, 1.028, 0.839, 0.69])
RPM = math.pi / 30.0
SIN_CONE = math.sin(math.radians(6.55))
MU_FORK, R_SLEEVE = 0.12, 0.056085
J_ENGINE, C1_ENGINE, C0_ENGINE = 0.1052, 0.1526, 35.0141
J_HUB, K2_HUB, K1_HUB, K0_HUB = 7.2028, 0.000137, 0.01045, 9.5982
HORIZON = 10.0
RTOL = 1e-10

FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0,
               mu_cone=0.10, cone_diameter_mm=84.1, n_cones=3)


def make_scenarios(n: int, seed: int) -> dict:
    """N random constant-force scenarios (all gear pairs, up and down)."""
    rng = np.random.default_rng(seed)
    pairs = np.array([(a, b) for a in range(1, 8) for b in range(1, 8) if a != b])
    k = rng.integers(0, len(pairs), n)
    return {
        "shift_from": pairs[k, 0].astype(np.int64),
        "shift_to": pairs[k, 1].astype(np.int64),
        "engine_rpm": rng.uniform(1500.0, 9000.0, n),
        "delta_rpm": rng.uniform(5.0, 800.0, n),
        "fork_force_n": rng.uniform(200.0, 5000.0, n),
        "mu_cone": rng.uniform(0.05, 0.2, n),
        "cone_diameter_mm": rng.uniform(40.0, 120.0, n),
        "n_cones": rng.integers(1, 5, n).astype(np.int64),
    }


def baseline_one(shift_from, shift_to, engine_rpm, delta_rpm, fork_force_n, mu_cone, cone_diameter_mm,
                 n_cones, horizon=HORIZON):
    """Appendix C with solve_ivp (RK45). Returns (synced, t_sync or nan, t_end)."""
    from scipy.integrate import solve_ivp

    r_from = RATIOS[int(shift_from) - 1]
    r = RATIOS[int(shift_to) - 1]
    direction = 1.0 if shift_to > shift_from else -1.0
    wh0 = engine_rpm * RPM / r_from
    wg0 = wh0 + direction * delta_rpm * RPM / r
    ts = direction * n_cones * mu_cone * (cone_diameter_mm / 2000.0) * fork_force_n / SIN_CONE
    tf = MU_FORK * fork_force_n * R_SLEEVE
    jg = J_ENGINE * r * r
    a_g, b_g = C1_ENGINE * r, C0_ENGINE * r

    def rhs(t, y):
        wg, wh = y
        return ((-ts - (a_g * wg + b_g)) / jg,
                (ts - ((K2_HUB * wh + K1_HUB) * wh + K0_HUB) - tf) / J_HUB)

    def gap(t, y):
        return y[0] - y[1]

    def gear_stop(t, y):
        return y[0]

    def hub_stop(t, y):
        return y[1]

    for ev in (gap, gear_stop, hub_stop):
        ev.terminal = True
    gear_stop.direction = hub_stop.direction = -1.0
    if wg0 == wh0:
        return True, 0.0, 0.0
    sol = solve_ivp(rhs, (0.0, horizon), [wg0, wh0], method="RK45", rtol=RTOL, atol=RTOL * abs(wh0),
                    events=[gap, gear_stop, hub_stop])
    if sol.t_events[0].size:
        t = float(sol.t_events[0][0])
        return True, t, t
    return False, math.nan, float(sol.t[-1])


# --------------------------------------------------------------------------- timing helpers

def _best_median(times):
    return min(times), statistics.median(times)


def bench_batch(cases, repeats):
    import synchrosim

    n = len(cases["shift_from"])
    t0 = time.perf_counter()
    df = synchrosim.solve_batch(cases)          # JIT compile / cache load, first touch
    warm = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        df = synchrosim.solve_batch(cases)
        times.append(time.perf_counter() - t0)
    best, med = _best_median(times)
    return df, {"n": n, "warmup_s": warm, "repeats": repeats, "times_s": times,
                "best_s": best, "median_s": med, "best_per_s": n / best, "median_per_s": n / med}


def bench_baseline(cases, m):
    cols = [cases[k][:m] for k in ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n",
                                  "mu_cone", "cone_diameter_mm", "n_cones")]
    baseline_one(*[c[0] for c in cols])         # import scipy, warm caches
    synced = np.zeros(m, dtype=bool)
    t_sync = np.full(m, math.nan)
    tty = sys.stderr.isatty()
    t0 = time.perf_counter()
    for i in range(m):
        synced[i], t_sync[i], _ = baseline_one(*[c[i] for c in cols])
        if (i + 1) % 10 == 0 or i + 1 == m:
            msg = f"baseline: {i + 1}/{m} scenarios ({time.perf_counter() - t0:.1f} s)"
            print(("\r" + msg) if tty else msg, end="" if tty else "\n", file=sys.stderr, flush=True)
    elapsed = time.perf_counter() - t0
    if tty:
        print(file=sys.stderr)
    return synced, t_sync, {"n": m, "elapsed_s": elapsed, "per_s": m / elapsed,
                            "mean_ms": 1e3 * elapsed / m}


def _time_single(repeats, sf, st, args):
    import synchrosim

    times = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        r = synchrosim.simulate_shift(sf, st, traces=True, **args)
        times[i] = time.perf_counter() - t0
    assert r.time is not None and r.time.size > 1
    return r, times


def bench_single(repeats):
    """simulate_shift with traces on the Fig. 5-4 case, with numba's default
    thread count and with one thread (the kernel is a parallel one even for a
    single scenario; waking the worker threads costs time on a busy machine)."""
    import numba

    import synchrosim

    args = dict(FIG_5_4)
    sf, st = args.pop("shift_from"), args.pop("shift_to")
    for _ in range(50):                         # warm-up: compile traces kernel, load params
        synchrosim.simulate_shift(sf, st, traces=True, **args)
    r, times = _time_single(repeats, sf, st, args)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        _time_single(50, sf, st, args)
        _r1, times1 = _time_single(repeats, sf, st, args)
    finally:
        numba.set_num_threads(threads)
    # the baseline for the same case
    b_rep = max(20, repeats // 50)
    baseline_one(**FIG_5_4)
    bt = np.empty(b_rep)
    for i in range(b_rep):
        t0 = time.perf_counter()
        ok, tb, _ = baseline_one(**FIG_5_4)
        bt[i] = time.perf_counter() - t0
    return r, tb, {"repeats": repeats, "threads": threads, "mean_ms": 1e3 * times.mean(),
                   "best_ms": 1e3 * times.min(), "median_ms": 1e3 * float(np.median(times)),
                   "p99_ms": 1e3 * float(np.percentile(times, 99)),
                   "one_thread_mean_ms": 1e3 * times1.mean(), "one_thread_best_ms": 1e3 * times1.min(),
                   "one_thread_median_ms": 1e3 * float(np.median(times1)),
                   "t_sync_s": r.t_sync, "baseline_repeats": b_rep, "baseline_mean_ms": 1e3 * bt.mean(),
                   "baseline_best_ms": 1e3 * bt.min(), "baseline_t_sync_s": tb}


# --------------------------------------------------------------------------- report

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="batch size (default 1,000,000)")
    ap.add_argument("--baseline-n", type=int, default=200, help="baseline subset (default 200)")
    ap.add_argument("--repeats", type=int, default=5, help="timed batch repeats (default 5)")
    ap.add_argument("--single-repeats", type=int, default=2000, help="timed simulate_shift calls")
    ap.add_argument("--seed", type=int, default=20160601)
    ap.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    a = ap.parse_args(argv)
    if a.n < 1 or a.baseline_n < 1 or a.repeats < 1 or a.single_repeats < 1:
        ap.error("--n, --baseline-n, --repeats and --single-repeats must be >= 1")
    m = min(a.baseline_n, a.n)

    import numba
    import scipy

    import synchrosim

    cases = make_scenarios(a.n, a.seed)
    df, batch = bench_batch(cases, a.repeats)
    b_synced, b_tsync, base = bench_baseline(cases, m)
    single_r, single_tb, single = bench_single(a.single_repeats)

    # agreement on the baseline subset
    sub = df.iloc[:m]
    lib_synced = (sub["status"] == "synced").to_numpy()
    lib_t = sub["t_sync_s"].to_numpy()
    both = lib_synced & b_synced
    rel = np.abs(lib_t[both] - b_tsync[both]) / b_tsync[both].clip(min=1e-300)
    rel = rel[b_tsync[both] > 0]
    status_agree = int((lib_synced == b_synced).sum())
    max_rel = float(rel.max()) if rel.size else math.nan
    fig_rel = abs(single_r.t_sync - single_tb) / single_tb

    speedup_best = batch["best_per_s"] / base["per_s"]
    speedup_med = batch["median_per_s"] / base["per_s"]
    single_vs_base = base["mean_ms"] / single["mean_ms"]
    single_vs_fig = single["baseline_mean_ms"] / single["mean_ms"]
    counts = df["status"].value_counts()

    def ok(flag):
        return "PASS" if flag else "FAIL"

    w = sys.stdout.write
    w("synchrosim batch benchmark\n")
    w(f"  synchrosim {synchrosim.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
      f"numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} threads), "
      f"python {platform.python_version()}, {os.cpu_count()} CPUs\n")
    w(f"  scenarios: N = {a.n:,} (seed {a.seed}); statuses: "
      + ", ".join(f"{k} {int(v):,}" for k, v in counts.items() if v) + "\n\n")
    rows = [
        ("solve_batch warm-up (1st call)", f"{batch['warmup_s']:.3f} s", ""),
        (f"solve_batch, best of {a.repeats}", f"{batch['best_s']:.4f} s", f"{batch['best_per_s']:,.0f} /s"),
        (f"solve_batch, median of {a.repeats}", f"{batch['median_s']:.4f} s", f"{batch['median_per_s']:,.0f} /s"),
        (f"baseline solve_ivp RK45 loop, {m} scen.", f"{base['elapsed_s']:.3f} s", f"{base['per_s']:,.1f} /s"),
        ("  baseline per scenario (mean)", f"{base['mean_ms']:.3f} ms", ""),
        ("speed-up batch/baseline (best)", f"{speedup_best:,.0f} x", ok(speedup_best >= 1000) + " (>= 1000x)"),
        ("speed-up batch/baseline (median)", f"{speedup_med:,.0f} x", ok(speedup_med >= 1000) + " (>= 1000x)"),
        ("throughput target 2e6/s (best)", f"{batch['best_per_s']:.3g} /s",
         ok(batch["best_per_s"] >= 2e6) + ("; goal 1e7/s " + ("met" if batch["best_per_s"] >= 1e7 else "not met"))),
        ("status agreement on subset", f"{status_agree}/{m}", ok(status_agree == m)),
        (f"max rel. diff t_sync ({int(both.sum())} synced)", f"{max_rel:.2e}", ok(max_rel <= 1e-7) + " (<= 1e-7)"),
        ("simulate_shift Fig 5-4 + traces, mean", f"{single['mean_ms']:.4f} ms",
         ok(single["mean_ms"] <= 1.0) + f" (<= 1 ms; numba threads = {single['threads']})"),
        (f"  best / median / p99 of {a.single_repeats}",
         f"{single['best_ms']:.4f} ms", f"{single['median_ms']:.4f} / {single['p99_ms']:.4f} ms"),
        ("  same, numba threads = 1: mean", f"{single['one_thread_mean_ms']:.4f} ms",
         ok(single["one_thread_mean_ms"] <= 1.0) + f"; best {single['one_thread_best_ms']:.4f}, "
         f"median {single['one_thread_median_ms']:.4f} ms"),
        ("  t_sync (closed form)", f"{single['t_sync_s']:.9f} s", f"rel. diff to baseline {fig_rel:.1e}"),
        ("baseline Fig 5-4 scenario, mean", f"{single['baseline_mean_ms']:.3f} ms",
         f"of {single['baseline_repeats']} calls"),
        ("simulate_shift speed-up vs Fig 5-4 baseline", f"{single_vs_fig:,.1f} x", "(mean / mean)"),
        ("simulate_shift speed-up vs mean baseline", f"{single_vs_base:,.1f} x", "(subset mean / mean)"),
    ]
    wl = max(len(r[0]) for r in rows)
    wv = max(len(r[1]) for r in rows)
    line = "-" * (wl + wv + 36) + "\n"
    w(line)
    w(f"{'measurement':<{wl}}  {'value':>{wv}}  rate / check\n")
    w(line)
    for label, value, note in rows:
        w(f"{label:<{wl}}  {value:>{wv}}  {note}\n")
    w(line)

    if a.json:
        out = {"n": a.n, "seed": a.seed, "batch": batch, "baseline": base, "single": single,
               "speedup_best": speedup_best, "speedup_median": speedup_med,
               "status_agreement": status_agree, "baseline_synced": int(both.sum()),
               "max_rel_diff_t_sync": max_rel, "statuses": {k: int(v) for k, v in counts.items()},
               "versions": {"synchrosim": synchrosim.__version__, "numpy": np.__version__,
                            "scipy": scipy.__version__, "numba": numba.__version__,
                            "python": platform.python_version()}}
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=2)
        w(f"wrote {a.json}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
