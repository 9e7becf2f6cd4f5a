"""Force profiles through the public API (solve_batch, simulate_shift), against baselines measured in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_profiles.py [--n 100000] [--baseline-n 200] [--json out.json]

What is measured
----------------
1. ``synchrosim.solve_batch`` on N random ramp scenarios given as arrays (all
   42 gear pairs of the 7-speed box, up and down; forces 200-5000 N, mu
   0.05-0.2, cone diameters 40-120 mm, 1-4 cones, deficits 5-800 rpm (a
   downshift's kept below 90 % of its target engine speed), engine 1500-9000
   rpm, ``force_rise_ms`` uniform 0.5-40 ms; horizon 10 s; seeded: the
   scenarios of benchmarks/bench_event.py). Everything a user pays is timed:
   validation, conversion, coefficients, the batched event solver, the
   DataFrame. One warm-up call (numba JIT compile or cache load), then
   ``--repeats`` timed calls: best and median scenarios/s.
2. The baseline: the same equations integrated one scenario at a time by
   ``scipy.integrate.solve_ivp`` (DOP853, the same rtol 1e-10), piecewise
   with the ramp's end as a step boundary, terminal events on the gap and on
   each speed reaching zero (benchmarks/bench_event.py ``baseline_one``), on
   the first ``--baseline-n`` scenarios. The ratio solve_batch / loop, and
   their agreement (synced or not, t_sync) on that subset.
3. One ``simulate_shift`` with traces (400 points from one solve) for the
   thesis's Fig. 5-4 shift with a 10 ms ramp and with a 3-point force table:
   mean, median, p99 over many calls after warm-up, with numba's default
   thread count and with one thread.
4. The constant-force path: ``solve_batch`` on the same N scenarios without
   ``force_rise_ms`` (the closed form), against the same call of the library
   as it was before force profiles were wired in (``--baseline-ref``, default
   3f8a214, the last commit before the batched solver, extracted with ``git archive`` into a temporary folder), both in
   fresh processes, alternated ``--rounds`` times; best of each.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_event import baseline_one, coefficient_args, coefficients, make_scenarios  # noqa: E402

HORIZON = 10.0
RTOL = 1e-10
FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0)
TABLE = {"time_s": [0.0, 0.005, 0.02], "force_n": [0.0, 2500.0, 1500.0]}


def valid_cases(n, seed):
    """bench_event's scenarios, with a downshift's deficit kept below 90 % of its target engine speed."""
    from synchrosim.params import load_params

    cases = make_scenarios(n, seed)
    ratios = np.asarray(load_params().gearbox.ratios)
    target = cases["engine_rpm"] * ratios[cases["shift_to"] - 1] / ratios[cases["shift_from"] - 1]
    cases["delta_rpm"] = np.where(cases["shift_to"] < cases["shift_from"],
                                  np.minimum(cases["delta_rpm"], 0.9 * target), cases["delta_rpm"])
    return cases


def timed(fn, repeats):
    t0 = time.perf_counter()
    out = fn()
    warm = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, warm, times


def bench_ramp_batch(cases, repeats):
    import synchrosim

    df, warm, times = timed(lambda: synchrosim.solve_batch(cases, horizon_s=HORIZON), repeats)
    n = len(df)
    return df, {"n": n, "warmup_s": warm, "times_s": times, "best_per_s": n / min(times),
                "median_per_s": n / float(np.median(times))}


def bench_loop(cases, m):
    c = coefficients(cases)
    args = [np.broadcast_to(np.asarray(a, dtype=float), c.gap0.shape) for a in coefficient_args(c)]
    rows = args + [cases["fork_force_n"], cases["force_rise_ms"] * 1e-3]
    baseline_one(*[float(a[0]) for a in rows], HORIZON, RTOL)        # import scipy, warm caches
    synced = np.zeros(m, dtype=bool)
    t_sync = np.full(m, math.nan)
    t0 = time.perf_counter()
    for i in range(m):
        synced[i], t_sync[i], _, _ = baseline_one(*[float(a[i]) for a in rows], HORIZON, RTOL)
    elapsed = time.perf_counter() - t0
    return synced, t_sync, {"n": m, "elapsed_s": elapsed, "per_s": m / elapsed, "mean_ms": 1e3 * elapsed / m}


def bench_single(repeats, **force):
    import numba

    import synchrosim

    def run():
        return synchrosim.simulate_shift(**FIG_5_4 | force, traces=True)

    for _ in range(50):
        r = run()
    assert r.time.size == 400 and r.solver == "batched"
    out = {}
    threads = numba.get_num_threads()
    for label, nt in (("", threads), ("one_thread_", 1)):
        numba.set_num_threads(nt)
        try:
            times = np.empty(repeats)
            for i in range(repeats):
                t0 = time.perf_counter()
                run()
                times[i] = time.perf_counter() - t0
        finally:
            numba.set_num_threads(threads)
        out.update({f"{label}mean_ms": 1e3 * times.mean(), f"{label}median_ms": 1e3 * float(np.median(times)),
                    f"{label}p99_ms": 1e3 * float(np.percentile(times, 99))})
    out["threads"] = threads
    out["t_sync_s"] = r.t_sync
    return out


_CHILD = r"""
import json, sys, time
import numpy as np
import synchrosim
z = np.load(sys.argv[1])
cases = {k: z[k] for k in z.files if k != "force_rise_ms"}
repeats = int(sys.argv[2])
synchrosim.solve_batch(cases, horizon_s=10.0)
times = []
for _ in range(repeats):
    t0 = time.perf_counter()
    df = synchrosim.solve_batch(cases, horizon_s=10.0)
    times.append(time.perf_counter() - t0)
print(json.dumps({"times_s": times, "t_sync_sum": float(np.nansum(df["t_sync_s"].to_numpy()))}))
"""


def baseline_tree(ref):
    """The library at git ``ref``, extracted once into a temporary folder; None if git cannot give it."""
    root = Path(tempfile.gettempdir()) / f"synchrosim-bench-{ref}"
    if (root / "src" / "synchrosim" / "__init__.py").exists():
        return root
    root.mkdir(parents=True, exist_ok=True)
    try:
        archive = subprocess.run(["git", "-C", str(HERE.parent), "archive", ref, "src"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(root)], input=archive, check=True, capture_output=True)
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"constant-force baseline skipped: git archive {ref} failed ({e})", file=sys.stderr)
        return None
    return root


def bench_constant(cases, repeats, rounds, ref):
    """solve_batch at constant force: this tree against ``ref``, alternated, each in a fresh process."""
    trees = {"current": HERE.parent}
    base = baseline_tree(ref)
    if base is not None:
        trees["baseline"] = base
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "cases.npz")
        np.savez(path, **cases)
        best = {k: math.inf for k in trees}
        sums = {}
        for _ in range(rounds):
            for name, tree in trees.items():
                env = dict(os.environ, PYTHONPATH=str(tree / "src"))
                r = subprocess.run([sys.executable, "-c", _CHILD, path, str(repeats)], cwd=str(tree), env=env,
                                   capture_output=True, text=True)
                if r.returncode != 0:
                    raise RuntimeError(f"{name} run failed: {r.stderr[-2000:]}")
                data = json.loads(r.stdout.strip().splitlines()[-1])
                best[name] = min(best[name], min(data["times_s"]))
                sums[name] = data["t_sync_sum"]
    n = len(cases["shift_from"])
    out = {f"{k}_best_per_s": n / v for k, v in best.items()}
    if "baseline" in best:
        out["ratio_current_over_baseline"] = best["baseline"] / best["current"]
        out["same_results"] = sums["current"] == sums["baseline"]
    out["baseline_ref"] = ref
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100_000, help="ramp scenarios (default 100,000)")
    ap.add_argument("--baseline-n", type=int, default=200, help="scipy loop subset (default 200)")
    ap.add_argument("--repeats", type=int, default=5, help="timed solve_batch repeats (default 5)")
    ap.add_argument("--single-repeats", type=int, default=2000, help="timed simulate_shift calls (default 2000)")
    ap.add_argument("--rounds", type=int, default=2, help="alternated constant-force rounds (default 2)")
    ap.add_argument("--baseline-ref", default="3f8a214",
                    help="git commit of the constant-force baseline (default 3f8a214, before issue 9)")
    ap.add_argument("--seed", type=int, default=20160601)
    ap.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    a = ap.parse_args(argv)
    if min(a.n, a.baseline_n, a.repeats, a.single_repeats, a.rounds) < 1:
        ap.error("--n, --baseline-n, --repeats, --single-repeats and --rounds must be >= 1")
    m = min(a.baseline_n, a.n)

    import numba
    import scipy

    import synchrosim

    cases = valid_cases(a.n, a.seed)
    df, batch = bench_ramp_batch(cases, a.repeats)
    synced, t_loop, loop = bench_loop(cases, m)
    ramp = bench_single(a.single_repeats, force_rise_ms=10.0)
    table = bench_single(a.single_repeats, fork_force_n=TABLE)
    const = bench_constant(cases, a.repeats, a.rounds, a.baseline_ref)

    sub = df.iloc[:m]
    lib_synced = (sub["status"] == "synced").to_numpy()
    both = lib_synced & synced
    rel = np.abs(sub["t_sync_s"].to_numpy()[both] - t_loop[both]) / t_loop[both]
    agree = int((lib_synced == synced).sum())
    max_rel = float(rel.max()) if rel.size else math.nan
    ratio_best = batch["best_per_s"] / loop["per_s"]
    ratio_med = batch["median_per_s"] / loop["per_s"]
    counts = df["status"].value_counts()

    def ok(flag):
        return "PASS" if flag else "FAIL"

    w = sys.stdout.write
    w("synchrosim force-profile benchmark (solve_batch and simulate_shift)\n")
    w(f"  synchrosim {synchrosim.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
      f"numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} threads), python {platform.python_version()}, "
      f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}\n")
    w(f"  ramp scenarios: N = {a.n:,} (seed {a.seed}), rise 0.5-40 ms; statuses: "
      + ", ".join(f"{k} {int(v):,}" for k, v in counts.items() if v) + "\n\n")
    rows = [
        ("solve_batch ramps, warm-up (1st call)", f"{batch['warmup_s']:.3f} s", ""),
        (f"solve_batch ramps, best of {a.repeats}", f"{min(batch['times_s']):.4f} s",
         f"{batch['best_per_s']:,.0f} /s  " + ok(batch["best_per_s"] >= 1e5) + " (>= 100,000/s)"),
        (f"solve_batch ramps, median of {a.repeats}", f"{float(np.median(batch['times_s'])):.4f} s",
         f"{batch['median_per_s']:,.0f} /s"),
        (f"scipy solve_ivp DOP853 loop, {m} scen.", f"{loop['elapsed_s']:.3f} s",
         f"{loop['per_s']:,.1f} /s ({loop['mean_ms']:.3f} ms each)"),
        ("ratio solve_batch / loop (best)", f"{ratio_best:,.0f} x", ok(ratio_best >= 300) + " (>= 300x)"),
        ("ratio solve_batch / loop (median)", f"{ratio_med:,.0f} x", ok(ratio_med >= 300) + " (>= 300x)"),
        ("agreement with the loop: synced or not", f"{agree}/{m}", ok(agree == m)),
        (f"  max rel. diff t_sync ({int(both.sum())} synced)", f"{max_rel:.1e}", ok(max_rel <= 1e-8) + " (<= 1e-8)"),
        ("simulate_shift 10 ms ramp + 400-pt traces", f"{ramp['mean_ms']:.4f} ms",
         ok(ramp["mean_ms"] <= 1.0) + f" (<= 1 ms, mean); median {ramp['median_ms']:.4f}, p99 {ramp['p99_ms']:.4f}"),
        ("  same, numba threads = 1", f"{ramp['one_thread_mean_ms']:.4f} ms",
         f"median {ramp['one_thread_median_ms']:.4f} ms"),
        ("simulate_shift 3-pt table + 400-pt traces", f"{table['mean_ms']:.4f} ms",
         ok(table["mean_ms"] <= 1.0) + f" (<= 1 ms, mean); median {table['median_ms']:.4f}, p99 {table['p99_ms']:.4f}"),
        ("constant force solve_batch, this tree", f"{const['current_best_per_s']:,.0f} /s", "best, fresh process"),
    ]
    if "baseline_best_per_s" in const:
        rows += [
            (f"constant force solve_batch at {a.baseline_ref}", f"{const['baseline_best_per_s']:,.0f} /s",
             "best, fresh process"),
            ("  ratio this tree / baseline", f"{const['ratio_current_over_baseline']:.3f}",
             ok(const["ratio_current_over_baseline"] >= 0.95) + " (>= 0.95: no slower, within timing noise); "
             + ("identical t_sync" if const["same_results"] else "t_sync DIFFER")),
        ]
    wl = max(len(r[0]) for r in rows)
    wv = max(len(r[1]) for r in rows)
    line = "-" * (wl + wv + 40) + "\n"
    w(line)
    w(f"{'measurement':<{wl}}  {'value':>{wv}}  rate / check\n")
    w(line)
    for label, value, note in rows:
        w(f"{label:<{wl}}  {value:>{wv}}  {note}\n")
    w(line)
    if a.json:
        out = {"n": a.n, "seed": a.seed, "ramp_batch": batch, "loop": loop, "ratio_best": ratio_best,
               "ratio_median": ratio_med, "agreement": agree, "max_rel_t_sync": max_rel,
               "simulate_shift_ramp": ramp, "simulate_shift_table": table, "constant_force": const,
               "statuses": {k: int(v) for k, v in counts.items()}}
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=2)
        w(f"wrote {a.json}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
