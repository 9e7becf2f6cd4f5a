"""Accuracy of synchrosim against the independent reference model (tests/reference_model.py).

Run from the repository root::

    .venv/bin/python benchmarks/accuracy_report.py [--n 2000] [--seed 20160516]
        [--deficit-step 10] [--ode-n 200] [--json out.json]

What is compared
----------------
1. The thesis's figure grids (Figs. 5-5 .. 5-10; deficits 0..500 rpm in
   ``--deficit-step``) and ``--n`` random shifts (all gear pairs 1..7 up and
   down, forces 200-5000 N, mu 0.05-0.2, cone diameters 40-120 mm, 1-4 cones,
   deficits 5-800 rpm, engine 1500-9000 rpm; seeded), solved by
   ``synchrosim.solve_batch`` (closed form) at horizons 0.51 s (Appendix C)
   and 10 s, against the reference (scipy DOP853, rtol 1e-13, Newton-polished
   events; one run per case to 1e4 s decides the status at every horizon).
2. ``--ode-n`` of the random shifts through ``simulate_shift(solver="ode")``
   at 10 s, against the same reference.

Printed: number of cases, max and median relative t_sync error over synced
cases, status mismatches (synced / not synced, and the full three-way status)
at 0.51 s and 10 s, the worst stop-time and energy errors, and the cases
whose sync time lies within 1e-9 of a horizon (not classified).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import synchrosim  # noqa: E402
from reference_model import (  # noqa: E402
    APPENDIX_C_HORIZON,
    compare_with_library,
    figure_grids,
    random_cases,
    reference_shift,
    rel_err,
)

HORIZONS = (APPENDIX_C_HORIZON, 10.0)


def _max(a):
    a = np.asarray(a, dtype=float)
    return float(a.max()) if a.size else float("nan")


def summarize(name, cmp, seconds):
    all_t = np.concatenate([cmp.tsync_err[h] for h in cmp.horizons])
    row = {
        "set": name, "cases": cmp.n, "seconds": round(seconds, 2),
        "synced_at": {str(h): int(cmp.tsync_err[h].size) for h in cmp.horizons},
        "max_rel_tsync_err": _max(all_t),
        "median_rel_tsync_err": float(np.median(all_t)) if all_t.size else float("nan"),
        "class_mismatches": {str(h): len(cmp.class_mismatch[h]) for h in cmp.horizons},
        "status_mismatches": {str(h): len(cmp.status_mismatch[h]) for h in cmp.horizons},
        "horizon_reported_as_tsync": {str(h): len(cmp.horizon_as_tsync[h]) for h in cmp.horizons},
        "max_rel_stop_time_err": _max(np.concatenate([cmp.stop_time_err[h] for h in cmp.horizons])),
        "max_rel_energy_err": {
            col: _max(np.concatenate([cmp.energy_err[h][col] for h in cmp.horizons]))
            for col in cmp.energy_err[cmp.horizons[0]]},
        "max_rel_end_state_err": _max(np.concatenate(
            [v for h in cmp.horizons for v in cmp.end_state_err[h].values()])),
        "ambiguous": {str(h): len(cmp.ambiguous[h]) for h in cmp.horizons},
        "undetermined": len(cmp.undetermined),
        "examples": {str(h): cmp.status_mismatch[h][:3] for h in cmp.horizons},
    }
    return row


def ode_check(cases, horizon=10.0):
    t0 = time.perf_counter()
    t_err, bal, mism = [], [], 0
    for c in cases:
        ref = reference_shift(**c, horizon_s=horizon)
        r = synchrosim.simulate_shift(**c, horizon_s=horizon, solver="ode", traces=False)
        if r.synced != ref.synced:
            mism += 1
            continue
        if ref.synced:
            t_err.append(rel_err(r.t_sync, ref.t_sync))
            e = r.energies
            bal.append(rel_err(e.energy_dissipated, e.cone_friction_energy + e.fork_loss_energy, floor=1e-9))
    t_err = np.array(t_err)
    return {"set": f"random via solver='ode' ({horizon:g} s)", "cases": len(cases),
            "seconds": round(time.perf_counter() - t0, 2), "synced": int(t_err.size),
            "max_rel_tsync_err": _max(t_err),
            "median_rel_tsync_err": float(np.median(t_err)) if t_err.size else float("nan"),
            "class_mismatches": mism, "max_rel_eq20_balance_err": _max(bal)}


def print_row(row):
    print(f"\n== {row['set']}: {row['cases']} cases ({row['seconds']} s)")
    if "synced_at" in row:
        print(f"   synced cases          : " + ", ".join(f"{v} at {k} s" for k, v in row["synced_at"].items()))
        print(f"   t_sync rel. error     : max {row['max_rel_tsync_err']:.3e}, "
              f"median {row['median_rel_tsync_err']:.3e}")
        for key, label in (("class_mismatches", "synced/not mismatches "),
                           ("status_mismatches", "3-way status mismatch "),
                           ("horizon_reported_as_tsync", "horizon as t_sync     "),
                           ("ambiguous", "within 1e-9 of horizon")):
            print(f"   {label}: " + ", ".join(f"{v} at {k} s" for k, v in row[key].items()))
        print(f"   stop-time rel. error  : max {row['max_rel_stop_time_err']:.3e}")
        print("   energy rel. error     : " + ", ".join(
            f"{k.removesuffix('_j')} {v:.2e}" for k, v in row["max_rel_energy_err"].items()))
        print(f"   end state (not synced): max rel. error {row['max_rel_end_state_err']:.3e}")
        if row["undetermined"]:
            print(f"   UNDETERMINED by the reference: {row['undetermined']}")
        for h, ex in row["examples"].items():
            for i, lib, exp in ex:
                print(f"   mismatch at {h} s: case {i}: library {lib}, expected {exp}")
    else:
        print(f"   synced cases          : {row['synced']}")
        print(f"   t_sync rel. error     : max {row['max_rel_tsync_err']:.3e}, "
              f"median {row['median_rel_tsync_err']:.3e}")
        print(f"   synced/not mismatches : {row['class_mismatches']}")
        print(f"   Eq.20 vs cone+fork    : max rel. error {row['max_rel_eq20_balance_err']:.3e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=2000, help="random cases (default 2000)")
    ap.add_argument("--seed", type=int, default=20160516)
    ap.add_argument("--deficit-step", type=float, default=10.0, help="figure-grid deficit step [rpm]")
    ap.add_argument("--ode-n", type=int, default=200, help="random cases through solver='ode' (0: skip)")
    ap.add_argument("--json", type=pathlib.Path, help="also write the summary as JSON")
    args = ap.parse_args(argv)

    synchrosim.solve_batch({"shift_from": [1], "shift_to": [2]})     # JIT / cache warm-up
    rows = []
    grids = figure_grids(args.deficit_step)
    t0 = time.perf_counter()
    grid_cases = [c for cases in grids.values() for c in cases]
    cmp = compare_with_library(grid_cases, synchrosim.solve_batch, horizons=HORIZONS)
    rows.append(summarize("figure grids 5-5..5-10 (" + ", ".join(f"{k} {len(v)}" for k, v in grids.items())
                          + ")", cmp, time.perf_counter() - t0))
    t0 = time.perf_counter()
    rnd = random_cases(args.n, seed=args.seed)
    cmp = compare_with_library(rnd, synchrosim.solve_batch, horizons=HORIZONS)
    rows.append(summarize(f"random shifts (seed {args.seed})", cmp, time.perf_counter() - t0))
    if args.ode_n > 0:
        rows.append(ode_check(rnd[:args.ode_n]))

    print(f"synchrosim {synchrosim.__version__} vs reference (scipy DOP853 rtol 1e-13); "
          f"horizons {', '.join(f'{h:g} s' for h in HORIZONS)}")
    for row in rows:
        print_row(row)
    total = {"cases": sum(r["cases"] for r in rows[:2]),
             "max_rel_tsync_err": max(r["max_rel_tsync_err"] for r in rows[:2]),
             "class_mismatches": {str(h): sum(r["class_mismatches"][str(h)] for r in rows[:2]) for h in HORIZONS},
             "status_mismatches": {str(h): sum(r["status_mismatches"][str(h)] for r in rows[:2]) for h in HORIZONS}}
    print(f"\n== total (closed form): {total['cases']} cases, max rel. t_sync error "
          f"{total['max_rel_tsync_err']:.3e}, synced/not mismatches "
          + ", ".join(f"{v} at {k} s" for k, v in total["class_mismatches"].items())
          + "; 3-way status mismatches "
          + ", ".join(f"{v} at {k} s" for k, v in total["status_mismatches"].items()))
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "total": total}, indent=2, default=str))
    bad = any(v for v in total["class_mismatches"].values()) or total["max_rel_tsync_err"] > 1e-9
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
