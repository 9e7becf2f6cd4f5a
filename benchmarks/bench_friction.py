"""Shifts under a friction law that is not constant: a batch on the batched event solver against a
baseline that simulates each shift on its own, measured in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_friction.py [--rows 20000] [--baseline-rows 300]

What is measured
----------------
1. ``solve_batch`` of ``--rows`` random shifts (all gear pairs up and down, 3000-9000 rpm, 50-800 rpm
   deficits, 800-4000 N, mu 0.08-0.14) under the built-in Stribeck-like law (mu_static 0.13, v_s
   0.5 m/s): wall time (best of 3, after one warm-up call that loads the kernel), shifts/s.
2. The same with ``loads=True`` (the cone loads and temperatures per row).
3. The baseline: the first ``--baseline-rows`` rows, each by ``simulate_shift(..., traces=False)``
   with the same law: shifts/s and the ratio.
4. The two agree: every baseline row's t_sync equals the batch's (the same model and solver).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src"))

LAW = ("stribeck", {"mu_static": 0.13, "stribeck_speed": 0.5})


def cases(n, seed=12):
    rng = np.random.default_rng(seed)
    a = rng.integers(1, 8, n)
    b = np.where(rng.random(n) < 0.5, a + 1, a - 1)
    b = np.where(b < 1, 2, np.where(b > 7, 6, b))
    return {"shift_from": a, "shift_to": b, "engine_rpm": rng.uniform(3000, 9000, n),
            "delta_rpm": rng.uniform(50, 800, n), "fork_force_n": rng.uniform(800, 4000, n),
            "mu_cone": rng.uniform(0.08, 0.14, n)}


def best(fn, repeats=3):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=20000)
    ap.add_argument("--baseline-rows", type=int, default=300)
    a = ap.parse_args(argv)
    from synchrosim import simulate_shift, solve_batch

    c = cases(a.rows)
    law, values = LAW
    t0 = time.perf_counter()
    solve_batch({k: v[:10] for k, v in c.items()}, friction_law=law, friction_parameters=values)
    print(f"warm-up (kernel load or compile): {time.perf_counter() - t0:.2f} s")
    t_batch, df = best(lambda: solve_batch(c, friction_law=law, friction_parameters=values))
    t_loads, _ = best(lambda: solve_batch(c, friction_law=law, friction_parameters=values, loads=True))
    nb = a.baseline_rows
    t0 = time.perf_counter()
    base = [simulate_shift(int(c["shift_from"][i]), int(c["shift_to"][i]), engine_rpm=float(c["engine_rpm"][i]),
                           delta_rpm=float(c["delta_rpm"][i]), fork_force_n=float(c["fork_force_n"][i]),
                           mu_cone=float(c["mu_cone"][i]), friction_law=law, friction_parameters=values,
                           traces=False) for i in range(nb)]
    t_base = time.perf_counter() - t0
    rate, rate_loads, rate_base = a.rows / t_batch, a.rows / t_loads, nb / t_base
    ts = np.array([np.nan if r.t_sync is None else r.t_sync for r in base])
    agree = np.allclose(ts, df["t_sync_s"].to_numpy()[:nb], rtol=0, atol=0, equal_nan=True)
    synced = (df["status"] == "synced").mean()
    print(f"batch, {a.rows} shifts under '{law}' {values}: {t_batch:.3f} s, {rate:,.0f} shifts/s "
          f"({synced:.0%} synced)")
    print(f"batch with loads=True: {t_loads:.3f} s, {rate_loads:,.0f} shifts/s")
    print(f"baseline, simulate_shift one by one ({nb} shifts): {rate_base:,.0f} shifts/s")
    print(f"ratio batch / baseline: {rate / rate_base:.1f}x; t_sync identical: {agree}")
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
