"""Benchmark: a 2-D sweep of 1,000,000 points against the batch solver on the same points.

The baseline is ``solve_batch`` on the flattened grid, measured in the same
run; the sweep should take about as long, plus its output. Prints ratios.

    .venv/bin/python benchmarks/bench_sweep.py [--n-side 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

import synchrosim
from synchrosim.analyses.sweep import sweep, write_sweep


def best_of(fn, repeats):
    times = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n-side", type=int, default=1000, help="points per dimension (default 1000 -> 1e6)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n = args.n_side
    forces = np.linspace(0.0, 5000.0, n)
    deltas = np.linspace(0.0, 800.0, n)
    base = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}
    ff, dd = np.meshgrid(forces, deltas, indexing="ij")
    cases = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "fork_force_n": ff.ravel(),
             "delta_rpm": dd.ravel()}

    synchrosim.solve_batch({k: (v[:10] if np.ndim(v) else v) for k, v in cases.items()})  # JIT warm-up
    sweep(base, {"fork_force_n": forces[:3], "delta_rpm": deltas[:3]}, progress=False)
    tb, tb_med, df = best_of(lambda: synchrosim.solve_batch(cases), args.repeats)
    ts, ts_med, ds = best_of(lambda: sweep(base, {"fork_force_n": forces, "delta_rpm": deltas}, progress=False),
                             args.repeats)
    same = np.array_equal(ds["t_sync_s"].values.ravel(), df["t_sync_s"].to_numpy(), equal_nan=True)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "sweep.nc")
        tw, _, _ = best_of(lambda: write_sweep(ds, path), 1)
        size = os.path.getsize(path) / 1e6
        tc, _, _ = best_of(lambda: sweep(base, {"fork_force_n": forces, "delta_rpm": deltas}, progress=False,
                                         checkpoint=os.path.join(tmp, "ckpt")), 1)

    pts = n * n
    print("synchrosim sweep benchmark")
    print(f"  grid {n} x {n} = {pts:,} points (upshift 1->2, 9000 rpm; fork force 0-5000 N x deficit 0-800 rpm)")
    print(f"  solve_batch on the flattened grid : best {tb:.3f} s, median {tb_med:.3f} s  ({pts / tb:,.0f} points/s)")
    print(f"  sweep -> xarray.Dataset           : best {ts:.3f} s, median {ts_med:.3f} s  ({pts / ts:,.0f} points/s)")
    print(f"  ratio sweep / batch (best)        : {ts / tb:.2f}")
    print(f"  sweep with checkpointing          : {tc:.3f} s  (ratio to batch {tc / tb:.2f})")
    print(f"  write NetCDF ({size:.0f} MB)         : {tw:.3f} s")
    print(f"  sweep + output / batch            : {(ts + tw) / tb:.2f}")
    print(f"  identical t_sync to solve_batch   : {same}")


if __name__ == "__main__":
    main()
