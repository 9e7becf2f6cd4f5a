"""Monte Carlo on a Dask cluster: the same samples in one process and on a local cluster of 1 and 2
workers, measured in the same run, with the results compared bit for bit.

Run from the repository root::

    .venv/bin/python benchmarks/bench_dask.py [--n 2000000]

What is measured: wall time of ``monte_carlo`` (Fig. 5-4's shift, mu and the fork force varied) in one
process (``solve_batch`` on both cores) and with ``client=`` a LocalCluster of 1 and 2 single-threaded worker
processes (after a warm-up run on each cluster), the 1 -> 2 worker scaling, and whether every quantile and
failure probability is identical.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2_000_000)
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from synchrosim.analyses.robust import monte_carlo
    from synchrosim.cluster import cluster_client

    kw = dict(engine_rpm=9000, delta_rpm=500, vary=["mu_cone=normal:0.10:0.01", "fork_force_n=uniform:1200:1800"],
              n=a.n, seed=1)
    monte_carlo(1, 2, **{**kw, "n": 1000})
    t0 = time.perf_counter()
    ref = monte_carlo(1, 2, **kw)
    t_one = time.perf_counter() - t0
    print(f"one process (solve_batch on both cores): {t_one:.2f} s for {a.n} samples")
    times = {}
    same = True
    for w in (1, 2):
        with cluster_client(f"local:{w}") as c:
            monte_carlo(1, 2, **{**kw, "n": 1000}, client=c)
            t0 = time.perf_counter()
            r = monte_carlo(1, 2, **kw, client=c)
            times[w] = time.perf_counter() - t0
        same &= r.quantiles() == ref.quantiles() and r.failure_probability() == ref.failure_probability()
        print(f"local cluster, {w} worker(s): {times[w]:.2f} s")
    print(f"scaling 1 -> 2 workers: {times[1] / times[2]:.2f}x; identical to one process: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
