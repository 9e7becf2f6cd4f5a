"""Clutchless shifts with speed control: a map of many (torque limit, handover residual) points in one
batch against a baseline that simulates each point on its own, measured in the same run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_assist.py [--grid 40] [--baseline-points 200]

What is measured
----------------
1. ``assist_map`` of the upshift 1->2 from 9000 rpm over a ``--grid`` x ``--grid`` grid of the motor's
   torque limit (25-300 N m) and the handover residual (20-500 rpm): wall time (best of 3, after a
   warm-up that loads the kernel), points/s.
2. The baseline: the first ``--baseline-points`` points, each by ``simulate_assisted_shift(...,
   traces=False)``: points/s and the ratio.
3. The two agree: each baseline point's synchronizer time equals the map's.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=40)
    ap.add_argument("--baseline-points", type=int, default=200)
    a = ap.parse_args(argv)
    from synchrosim.analyses.assist_map import assist_map
    from synchrosim.assist import simulate_assisted_shift

    tq = np.linspace(25.0, 300.0, a.grid)
    hand = np.linspace(20.0, 500.0, a.grid)
    t0 = time.perf_counter()
    assist_map(1, 2, torques_nm=tq[:2], handover_rpms=hand[:2], engine_rpm=9000, fork_force_n=1500)
    print(f"warm-up (kernel load or compile): {time.perf_counter() - t0:.2f} s")
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        ds = assist_map(1, 2, torques_nm=tq, handover_rpms=hand, engine_rpm=9000, fork_force_n=1500)
        times.append(time.perf_counter() - t0)
    n = tq.size * hand.size
    T, H = np.meshgrid(tq, hand, indexing="ij")
    nb = min(a.baseline_points, n)
    t0 = time.perf_counter()
    base = [simulate_assisted_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist_torque_nm=float(T.flat[i]),
                                    handover_rpm=float(H.flat[i]), traces=False).t_sync for i in range(nb)]
    t_base = time.perf_counter() - t0
    got = ds["t_sync_s"].values.ravel()[:nb]
    agree = np.allclose(np.array(base, dtype=float), got, rtol=1e-12, atol=0.0)
    rate, rate_base = n / min(times), nb / t_base
    print(f"assist_map, {n} points: {min(times):.3f} s (best of 3), {rate:,.0f} points/s")
    print(f"baseline, simulate_assisted_shift one by one ({nb} points): {rate_base:,.0f} points/s")
    print(f"ratio map / baseline: {rate / rate_base:.1f}x; synchronizer times identical: {agree}")
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
