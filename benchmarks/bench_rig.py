"""The rig workflow's "Must show" numbers (thesis Sections 2-4), measured on SYNTHETIC records.

Run from the repository root::

    .venv/bin/python benchmarks/bench_rig.py [--coverage-runs 100] [--cli-runs 20] [--engage-runs 25] [--json out.json]

What is measured (every record is SYNTHETIC: synchrosim.rig.synthetic, 50 Hz,
0.05 rad/s speed noise, 0.15 N force noise, 0.01 N / 0.01 rad/s
quantization, a hand pull of about 1 s, a coast-down and Coulomb sticking;
truth = Table 1):

1. Accuracy from the command line, no initial guess: ``synchrosim rig synth
   pull --runs N`` then ``synchrosim rig identify *.mat --json`` (two
   subprocesses per configuration); the largest error of J, D and tau_C over
   the runs against the 3 % / 5 % / 5 % of the issue.
2. Coverage of the stated 95 % intervals over ``--coverage-runs`` records per
   configuration (in-process), with the default covariance (speed noise plus
   the force noise propagated through Eq. 9) and, as the baseline, the
   textbook s^2 (J^T J)^-1. A binomial 95 % range for a true 95 % coverage
   is printed beside.
3. Time to fit a 10,000-sample record (2 kHz sampling), best and median of
   repeats after one warm-up call, and the first call in a fresh process
   (numba cache load included). Baseline in the same run: the thesis's
   Appendix A method written here from scratch (Nelder-Mead from x0 = [0.1,
   0.15, 0.5] on an RK45 integration with linear interpolation of the
   force, Coulomb torque always subtracted) on a 50 Hz record.
4. Engagement validation on ``--engage-runs`` synthetic engagement records for
   each of Figs. 4-1 to 4-4: the simulated synchronization time against the
   measured one and against the truth.

It prints numbers and ratios; it asserts nothing (benchmarks never gate CI).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

KEYS = ("inertia_kg_m2", "viscous_drag_n_m_s", "coulomb_torque_n_m")
LIMITS = np.array([0.03, 0.05, 0.05])          # the issue: J within 3 %, D and tau_C within 5 %
_SCRIPT = Path(sys.executable).with_name("synchrosim")
CLI = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "synchrosim.cli.main"]


def _truth(rec_or_dict):
    t = rec_or_dict.metadata["truth"] if hasattr(rec_or_dict, "metadata") else rec_or_dict
    return np.array([t[k] for k in KEYS])


def cli_accuracy(cfg: str, n: int, seed: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-rig-") as tmp:
        t0 = time.perf_counter()
        r = subprocess.run(CLI + ["rig", "synth", "pull", "--config", cfg, "--runs", str(n), "--seed", str(seed),
                                  "--format", "mat", "--out", tmp, "--json"], capture_output=True, text=True)
        if r.returncode:
            raise SystemExit(r.stderr)
        written = json.loads(r.stdout)["records"]
        files = [w["files"][0] for w in written]
        t1 = time.perf_counter()
        r = subprocess.run(CLI + ["rig", "identify", *files, "--json"], capture_output=True, text=True)
        t2 = time.perf_counter()
        if r.returncode:
            raise SystemExit(r.stderr)
        runs = json.loads(r.stdout)["runs"]
    err = np.array([[run[k] for k in KEYS] for run in runs]) / np.array([_truth(w["truth"]) for w in written]) - 1
    within = np.all(np.abs(err) < LIMITS, axis=1)
    return {"config": cfg, "runs": n, "max_abs_error_pct": (np.abs(err).max(axis=0) * 100).tolist(),
            "rms_error_pct": (np.sqrt((err ** 2).mean(axis=0)) * 100).tolist(),
            "runs_within_limits": int(within.sum()), "all_started_from_data": all(r["start_source"] == "data"
                                                                                   for r in runs),
            "synth_s": t1 - t0, "identify_cli_s": t2 - t1}


def coverage(cfg: str, n: int, seed: int) -> dict:
    from synchrosim.rig.identification import identify
    from synchrosim.rig.synthetic import synth_pull

    hits = {"propagated": np.zeros(3), "white": np.zeros(3)}
    errs = []
    t0 = time.perf_counter()
    for i in range(n):
        rec = synth_pull(cfg, seed=seed + i)
        tr = _truth(rec)
        for cov in hits:
            fit = identify(rec, covariance=cov)
            hits[cov] += fit.covers(tr)
        errs.append(fit.estimates / tr - 1)
    errs = np.array(errs)
    return {"config": cfg, "runs": n, "coverage_propagated": (hits["propagated"] / n).tolist(),
            "coverage_white": (hits["white"] / n).tolist(),
            "max_abs_error_pct": (np.abs(errs).max(axis=0) * 100).tolist(),
            "runs_within_limits": int(np.all(np.abs(errs) < LIMITS, axis=1).sum()),
            "elapsed_s": time.perf_counter() - t0}


def binomial_range(n: int, p: float = 0.95) -> tuple:
    from scipy.stats import binom

    return binom.ppf(0.025, n, p) / n, binom.ppf(0.975, n, p) / n


def appendix_a_baseline(rec) -> dict:
    """Appendix A, rewritten: fminsearch(sumSquares, [0.1 0.15 0.5]) with ode45 and interp1; tau_C always subtracted."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize

    t, w, tau = rec.time_s, rec.omega_rad_s, rec.torque_nm
    nfev = [0]

    def sum_squares(x):
        nfev[0] += 1
        J, D, C = x
        if J <= 0:
            return 1e9

        def rhs(s, u):
            return [(np.interp(s, t, tau) - D * u[0] - C) / J]

        sol = solve_ivp(rhs, (t[0], t[-1]), [w[0]], t_eval=t, method="RK45")
        if not sol.success or sol.y.shape[1] != t.size:
            return 1e9
        return float(np.linalg.norm(sol.y[0] - w))

    t0 = time.perf_counter()
    res = minimize(sum_squares, [0.1, 0.15, 0.5], method="Nelder-Mead", options={"maxfev": 3000})
    return {"elapsed_s": time.perf_counter() - t0, "nfev": nfev[0], "estimates": res.x.tolist(),
            "error_pct": ((res.x / _truth(rec) - 1) * 100).tolist()}


def fit_time(repeats: int) -> dict:
    from synchrosim.rig.identification import identify
    from synchrosim.rig.synthetic import synth_pull

    rec = synth_pull("low", seed=1, sample_rate_hz=2000.0, oversample=4, tail_s=1.3)
    identify(synth_pull("low", seed=2))                   # warm-up: numba cache, scipy imports
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fit = identify(rec)
        times.append(time.perf_counter() - t0)
    code = ("import time, sys\nt0 = time.perf_counter()\nfrom synchrosim.rig.identification import identify\n"
            "from synchrosim.rig.synthetic import synth_pull\n"
            "rec = synth_pull('low', seed=1, sample_rate_hz=2000.0, oversample=4, tail_s=1.3)\n"
            "t1 = time.perf_counter()\nidentify(rec)\nprint(time.perf_counter() - t1, t1 - t0)\n")
    cold = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    first_fit, imports = (float(x) for x in cold.stdout.split())
    from synchrosim.rig.records import record_from_arrays

    small = synth_pull("low", seed=3)
    t0 = time.perf_counter()
    fit_small = identify(small)
    t_small = time.perf_counter() - t0
    # Appendix A's model has no sticking: give it also the moving part only, as trimmed by hand
    i0, i1 = np.flatnonzero(small.omega_rad_s > 0.3)[[0, -1]]
    moving = record_from_arrays(small.time_s[i0:i1 + 1], small.force_n[i0:i1 + 1], small.omega_rad_s[i0:i1 + 1],
                                metadata=small.metadata)
    return {"n_samples": rec.n_samples, "best_s": min(times), "median_s": statistics.median(times),
            "nfev": fit.nfev, "first_call_fresh_process_s": first_fit, "imports_and_synth_s": imports,
            "error_pct": ((fit.estimates / _truth(rec) - 1) * 100).tolist(),
            "small_record": {"n_samples": small.n_samples, "fit_s": t_small,
                             "error_pct": ((fit_small.estimates / _truth(small) - 1) * 100).tolist()},
            "baseline_appendix_a_whole_record": appendix_a_baseline(small),
            "baseline_appendix_a_moving_part": {**appendix_a_baseline(moving), "n_samples": moving.n_samples}}


def engagement(n: int, seed: int) -> list:
    from synchrosim.rig.engage import validate_engagement
    from synchrosim.rig.synthetic import synth_engagement

    out = []
    for fig, cfg, sync in (("4-1", "low", 1), ("4-2", "low", 2), ("4-3", "high", 1), ("4-4", "high", 2)):
        vs_meas, vs_true, meas_true, fork = [], [], [], []
        for i in range(n):
            rec = synth_engagement(cfg, sync, seed=seed + i)
            v = validate_engagement(rec, sync, cfg)
            true = rec.metadata["truth"]["t_sync_s"] - v.force_onset
            vs_meas.append(abs(v.sync_time_error_pct))
            vs_true.append(abs(v.t_sync_simulated / true - 1) * 100)
            meas_true.append(abs(v.t_sync_measured / true - 1) * 100)
            fork.append(v.fork_torque_effect_pct)
        out.append({"figure": fig, "config": cfg, "synchronizer": sync, "runs": n,
                    "sim_vs_measured_max_pct": max(vs_meas), "sim_vs_measured_median_pct": statistics.median(vs_meas),
                    "sim_vs_true_max_pct": max(vs_true), "measured_vs_true_max_pct": max(meas_true),
                    "within_1pct": sum(x < 1.0 for x in vs_meas), "fork_torque_effect_mean_pct": statistics.mean(fork)})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--coverage-runs", type=int, default=100)
    ap.add_argument("--cli-runs", type=int, default=20)
    ap.add_argument("--engage-runs", type=int, default=25)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=20160)
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args(argv)
    report = {"machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                          "platform": platform.platform()}, "synthetic": True}
    print("synchrosim rig benchmark - every record is SYNTHETIC (synchrosim.rig.synthetic; truth = Table 1)\n")

    print("1. accuracy from the CLI, no initial guess (synchrosim rig synth pull | synchrosim rig identify --json)")
    report["cli_accuracy"] = []
    for k, cfg in enumerate(("low", "high")):
        r = cli_accuracy(cfg, args.cli_runs, args.seed + 1000 * k)
        report["cli_accuracy"].append(r)
        e = r["max_abs_error_pct"]
        print(f"   {cfg:<4}: {r['runs_within_limits']}/{r['runs']} runs within 3/5/5 %; largest error J {e[0]:.2f} %, "
              f"D {e[1]:.2f} %, tau_C {e[2]:.2f} % (limits 3, 5, 5 %); identify of {r['runs']} files "
              f"{r['identify_cli_s']:.1f} s")

    lo, hi = binomial_range(args.coverage_runs)
    print(f"\n2. coverage of the 95 % intervals over {args.coverage_runs} runs per configuration "
          f"(a true 95 % gives {lo:.2f}-{hi:.2f} 95 % of the time)")
    report["coverage"] = []
    for k, cfg in enumerate(("low", "high")):
        r = coverage(cfg, args.coverage_runs, args.seed + 5000 + 1000 * k)
        report["coverage"].append(r)
        p, w = r["coverage_propagated"], r["coverage_white"]
        print(f"   {cfg:<4}: J {p[0]:.2f}, D {p[1]:.2f}, tau_C {p[2]:.2f}   (baseline s^2 (J^T J)^-1: J {w[0]:.2f}, "
              f"D {w[1]:.2f}, tau_C {w[2]:.2f});  {r['runs_within_limits']}/{r['runs']} within 3/5/5 %")
    report["coverage_binomial_range"] = [lo, hi]

    print("\n3. fit time")
    r = fit_time(args.repeats)
    report["fit_time"] = r
    sm = r["small_record"]
    print(f"   {r['n_samples']} samples (2 kHz): best {r['best_s'] * 1e3:.0f} ms, median {r['median_s'] * 1e3:.0f} ms "
          f"({r['nfev']} model evaluations), errors " + ", ".join(f"{x:+.2f} %" for x in r["error_pct"]))
    print(f"   first call in a fresh process {r['first_call_fresh_process_s']:.2f} s (numba cache load and scipy "
          f"imports; after {r['imports_and_synth_s']:.2f} s of imports and synthesis)")
    print(f"   {sm['n_samples']} samples (50 Hz): {sm['fit_s'] * 1e3:.1f} ms, errors "
          + ", ".join(f"{x:+.2f} %" for x in sm["error_pct"]))
    for name, b in (("whole record", r["baseline_appendix_a_whole_record"]),
                    ("moving part only", r["baseline_appendix_a_moving_part"])):
        print(f"   baseline, Appendix A method (Nelder-Mead from [0.1, 0.15, 0.5] + RK45), {name}: "
              f"{b['elapsed_s']:.2f} s ({b['elapsed_s'] / sm['fit_s']:.0f}x), {b['nfev']} evaluations, errors "
              + ", ".join(f"{x:+.1f} %" for x in b["error_pct"]))

    print(f"\n4. engagement validation, {args.engage_runs} synthetic records per figure")
    report["engagement"] = engagement(args.engage_runs, args.seed + 9000)
    for e in report["engagement"]:
        print(f"   Fig. {e['figure']} ({e['config']}, #{e['synchronizer']}): simulated vs measured t_sync max "
              f"{e['sim_vs_measured_max_pct']:.2f} % (median {e['sim_vs_measured_median_pct']:.2f} %, "
              f"{e['within_1pct']}/{e['runs']} within 1 %); simulated vs true max {e['sim_vs_true_max_pct']:.2f} %; "
              f"fork torque worth {e['fork_torque_effect_mean_pct']:.1f} %")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2, default=float))
        print(f"\nwritten to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
