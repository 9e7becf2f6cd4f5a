"""Monte Carlo and sweeps on a Dask cluster: the same work in one process and on a local cluster of 1 and 2
workers, measured in the same run, with the results compared bit for bit.

Run from the repository root::

    .venv/bin/python benchmarks/bench_dask.py [--n 2000000] [--side 1000] [--repeats 2] [--skip-montecarlo]

What is measured, each in one process (``solve_batch``/``sweep`` on both cores) and with ``client=`` a
LocalCluster of 1 and 2 single-threaded worker processes (after a warm-up run on each cluster), with the
1 -> 2 worker scaling and whether the results are identical (sweep times: the shortest of ``--repeats``
runs; Monte Carlo: one run):

- ``monte_carlo`` of Fig. 5-4's shift, mu and the fork force varied (``--n`` samples);
- a sweep of the upshift from 9,000 rpm over fork force x deficit (``--side`` squared points) with a 5 ms
  force ramp (the batched event solver, the costly kind of point), and the same grid as a step (the closed
  form, the cheap kind);
- the cost of a piece of work on the cluster: a sweep cut into one-point pieces, against the same sweep
  in one process with one-point chunks (the difference is the cluster's overhead per piece);
- the ramp sweep again with each worker pinned to one core, so that the 1 -> 2 worker scaling is the
  cluster's own (otherwise each worker's solver runs one thread per core of the machine, and one worker
  already keeps both cores of a 2-core machine busy).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src"))


REPEATS = 1


def _timed(fn, repeats=None):
    """(the shortest wall time of ``repeats`` runs, the last result): on a shared machine the shortest run
    is the one least disturbed."""
    best, out = None, None
    for _ in range(repeats or REPEATS):
        t0 = time.perf_counter()
        out = fn()
        t = time.perf_counter() - t0
        best = t if best is None else min(best, t)
    return best, out


def bench_montecarlo(n):
    from synchrosim.analyses.robust import monte_carlo
    from synchrosim.cluster import cluster_client

    kw = dict(engine_rpm=9000, delta_rpm=500, vary=["mu_cone=normal:0.10:0.01", "fork_force_n=uniform:1200:1800"],
              n=n, seed=1)
    monte_carlo(1, 2, **{**kw, "n": 1000})
    t_one, ref = _timed(lambda: monte_carlo(1, 2, **kw), 1)
    print(f"Monte Carlo, one process (solve_batch on both cores): {t_one:.2f} s for {n} samples")
    times = {}
    same = True
    for w in (1, 2):
        with cluster_client(f"local:{w}") as c:
            monte_carlo(1, 2, **{**kw, "n": 1000}, client=c)
            times[w], r = _timed(lambda: monte_carlo(1, 2, **kw, client=c), 1)
        same &= r.quantiles() == ref.quantiles() and r.failure_probability() == ref.failure_probability()
        print(f"  local cluster, {w} worker(s): {times[w]:.2f} s")
    print(f"  scaling 1 -> 2 workers: {times[1] / times[2]:.2f}x; 2 workers vs one process: "
          f"{t_one / times[2]:.2f}x; identical to one process: {same}")
    return same


def bench_sweep(side):
    import numpy as np

    from synchrosim.analyses.sweep import sweep
    from synchrosim.cluster import cluster_client

    up = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}
    grid = {"fork_force_n": np.linspace(500.0, 3000.0, side), "delta_rpm": np.linspace(50.0, 800.0, side)}
    n = side * side
    cases = {"ramp 5 ms (batched event solver)": dict(up, force_rise_ms=5.0), "step (closed form)": up}
    tiny = {"fork_force_n": np.linspace(500.0, 3000.0, 100), "delta_rpm": [100.0, 500.0]}
    same = True
    one = {}
    for name, base in cases.items():
        sweep(base, {k: v[:50] for k, v in grid.items()}, progress=False)
        one[name] = _timed(lambda: sweep(base, grid, progress=False))
    t_tiny_one, ref_tiny = _timed(lambda: sweep(up, tiny, progress=False, chunk_size=1))
    times = {}
    tiny_times = {}
    for w in (1, 2):
        with cluster_client(f"local:{w}") as c:
            c.wait_for_workers(w)
            for name, base in cases.items():
                sweep(base, {k: v[:50] for k, v in grid.items()}, progress=False, client=c)
                times[name, w], ds = _timed(lambda: sweep(base, grid, progress=False, client=c))
                same &= ds.identical(one[name][1])
            tiny_times[w], ds = _timed(lambda: sweep(up, tiny, progress=False, chunk_size=1, client=c))
            same &= ds.identical(ref_tiny)
    for name in cases:
        t1, t2, t0 = times[name, 1], times[name, 2], one[name][0]
        print(f"sweep of {n} points, {name}: one process {t0:.2f} s ({t0 / n * 1e6:.2f} us/point); "
              f"1 worker {t1:.2f} s; 2 workers {t2:.2f} s; scaling 1 -> 2 workers {t1 / t2:.2f}x; "
              f"2 workers vs one process {t0 / t2:.2f}x")
    k = len(tiny["fork_force_n"]) * len(tiny["delta_rpm"])
    per_one = t_tiny_one / k
    print(f"a piece of work: {k} one-point pieces in one process {per_one * 1e3:.2f} ms each; on 1 worker "
          f"{tiny_times[1] / k * 1e3:.2f} ms each, on 2 workers {tiny_times[2] / k * 1e3:.2f} ms each "
          f"(cluster overhead per piece about {(tiny_times[1] / k - per_one) * 1e3:.2f} ms)")
    print(f"sweeps identical to one process: {same}")
    return same


def _pin(core):
    """On a worker: every thread of the process on ``core`` only (threads made later inherit it), so the
    solver's pool, made on first use, has one thread."""
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), {core})
        except OSError:
            pass
    return os.sched_getaffinity(0)


def bench_sweep_one_core_per_worker(side):
    """The ramp sweep on workers pinned to one core each (fresh clusters, pinned before any solve): the
    scaling of the cluster itself, without the solver's own thread per core."""
    import numpy as np

    from synchrosim.analyses.sweep import sweep
    from synchrosim.cluster import cluster_client

    if not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2:
        print("one core per worker: skipped (needs Linux and 2 cores)")
        return True
    base = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "force_rise_ms": 5.0}
    grid = {"fork_force_n": np.linspace(500.0, 3000.0, side), "delta_rpm": np.linspace(50.0, 800.0, side)}
    ref = sweep(base, grid, progress=False)
    cores = sorted(os.sched_getaffinity(0))
    times = {}
    same = True
    for w in (1, 2):
        with cluster_client(f"local:{w}") as c:
            c.wait_for_workers(w)
            for i, addr in enumerate(sorted(c.scheduler_info()["workers"])):
                c.run(_pin, cores[i], workers=[addr])
            sweep(base, {k: v[:50] for k, v in grid.items()}, progress=False, client=c)
            times[w], ds = _timed(lambda: sweep(base, grid, progress=False, client=c))
            same &= ds.identical(ref)
    print(f"sweep of {side * side} points, ramp 5 ms, one core per worker: 1 worker {times[1]:.2f} s, 2 workers "
          f"{times[2]:.2f} s, scaling 1 -> 2 workers {times[1] / times[2]:.2f}x; identical: {same}")
    return same


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2_000_000, help="Monte Carlo samples (default 2000000)")
    ap.add_argument("--side", type=int, default=1000, help="sweep points per dimension (default 1000 -> 1e6)")
    ap.add_argument("--repeats", type=int, default=2, help="runs of each sweep timing, the shortest kept")
    ap.add_argument("--skip-montecarlo", action="store_true")
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    global REPEATS
    REPEATS = max(1, a.repeats)
    same = True
    if not a.skip_montecarlo:
        same &= bench_montecarlo(a.n)
    same &= bench_sweep(a.side)
    same &= bench_sweep_one_core_per_worker(a.side)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
