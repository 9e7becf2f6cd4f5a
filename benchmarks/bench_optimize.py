"""The optimizer's evaluation: a population of designs judged at every shift and tolerance corner in one
batch, against a baseline that runs ``design_checks`` (what ``synchrosim check`` runs) on each design and
corner in turn, measured in the same run; then a whole ``optimize`` run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_optimize.py [--designs 400] [--baseline-designs 40]

What is measured
----------------
1. ``evaluate_designs`` of ``--designs`` random designs (within the default bounds) at 3000 N, a 100 rpm
   deficit and mu_cone 0.10 +- 0.02 (3 corners), every shift of the thesis's gearbox (12): wall time
   (best of 3, after a warm-up), designs/s and shifts/s.
2. The baseline: the first ``--baseline-designs`` designs, each through ``design_checks`` on its own
   parameter set at each corner: designs/s and the ratio.
3. The two agree: every design's feasibility is the same, and each check's worst relative margin agrees to
   1e-9 where both are finite.
4. ``optimize(fork_force_n=3000, delta_rpm=100)`` (the issue's example): wall time, evaluations, the area.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=400)
    ap.add_argument("--baseline-designs", type=int, default=40)
    a = ap.parse_args(argv)
    from synchrosim.analyses.optimize import design_problem, evaluate_designs, optimize, worst_case_checks

    problem = design_problem(fork_force_n=3000, delta_rpm=100, tolerances=["mu_cone=0.02"])
    rng = np.random.default_rng(1)
    lo, hi = np.array(problem.lower), np.array(problem.upper)
    X = lo + rng.random((a.designs, lo.size)) * (hi - lo)
    X[:, problem.integer] = np.round(X[:, problem.integer])
    evaluate_designs(problem, X[:4])                                   # warm-up: kernels loaded
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        ev = evaluate_designs(problem, X)
        best = min(best, time.perf_counter() - t0)
    rows = a.designs * len(problem.corners) * len(problem.shifts)
    rate = a.designs / best
    print(f"batched evaluation: {a.designs} designs x {len(problem.corners)} corners x {len(problem.shifts)} shifts "
          f"= {rows} shifts in {best * 1e3:.1f} ms: {rate:,.0f} designs/s ({rows / best:,.0f} shifts/s)")

    nb = min(a.baseline_designs, a.designs)
    worst_case_checks(problem, X[0])                                   # warm-up
    t0 = time.perf_counter()
    base = [worst_case_checks(problem, x) for x in X[:nb]]
    tb = time.perf_counter() - t0
    print(f"baseline design_checks one design and corner at a time: {nb} designs in {tb:.2f} s: "
          f"{nb / tb:,.0f} designs/s")
    print(f"ratio: {rate / (nb / tb):.1f}x")

    worst_diff, agree = 0.0, 0
    for i, per in enumerate(base):
        g = {}
        ok = True
        for _, checks in per:
            for c in checks:
                ok &= c.status != "FAIL"
                if math.isfinite(c.margin) and c.limit:
                    g[c.name] = max(g.get(c.name, -math.inf), -c.margin / abs(c.limit))
        agree += ok == bool(ev.feasible[i])
        for k, v in g.items():
            got = ev.constraints[k][i]
            if math.isfinite(v) and math.isfinite(got) and abs(v) < 1.0:
                worst_diff = max(worst_diff, abs(got - v) / max(abs(v), 1e-300) if v else abs(got))
    print(f"agreement: feasibility {agree}/{nb}; worst relative difference of a check's margin {worst_diff:.1e}")

    t0 = time.perf_counter()
    r = optimize(fork_force_n=3000, delta_rpm=100)
    t = time.perf_counter() - t0
    print(f"optimize --force 3000 --delta-rpm 100: {t:.2f} s, {r.evaluations} designs evaluated, area "
          f"{r.objectives['area']:.0f} mm^2, feasible {r.feasible}")
    return 0 if agree == nb and worst_diff < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
