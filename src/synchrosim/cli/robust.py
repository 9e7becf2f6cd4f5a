"""``synchrosim montecarlo``: tolerances on a shift's inputs, the distribution of its results and the
probability that each design check fails. Only argparse at import."""

from __future__ import annotations

import json

__all__ = ["add_robust_parser"]


def add_robust_parser(sub) -> None:
    from .common import add_cluster_options

    p = sub.add_parser("montecarlo", help="tolerances: the distribution of a shift's results and the probability "
                                          "that each design check fails",
                       description="Draw the --vary inputs from their distributions --n times (plain or "
                                   "quasi-random sampling, --seed), solve every sample in one batch, and report each "
                                   "result's 5th, 50th and 95th percentiles and mean, and the probability that each "
                                   "design check a sample changes fails, with its 95 %% Wilson interval "
                                   "(docs/robust.md). Inputs: the scenario's (mu_cone, cone_diameter_mm, "
                                   "fork_force_n, engine_rpm, delta_rpm, force_rise_ms) and the set's parameters "
                                   "(cone_angle_deg, flank_angle_deg, mu_flank, mu_fork, cone_width_mm, "
                                   "sleeve_diameter_mm, generatrix_half_length_mm, engine_inertia_kg_m2, "
                                   "engine_coulomb_drag_nm, engine_viscous_drag_nms, car_reflected_inertia_kg_m2, "
                                   "car_drag_quadratic_nms2, car_drag_linear_nms, car_drag_constant_nm). "
                                   "Distributions, in the input's unit: normal:MEAN:SD, "
                                   "truncnorm:MEAN:SD:LOW:HIGH, uniform:LOW:HIGH, triangular:LOW:MODE:HIGH, "
                                   "file:PATH.csv[:COLUMN].")
    p.add_argument("--from", dest="shift_from", type=int, metavar="G", help="gear shifted from (default: the set's)")
    p.add_argument("--to", dest="shift_to", type=int, metavar="G", help="gear shifted to (default: the set's)")
    p.add_argument("--engine-rpm", type=float, metavar="RPM", help="engine speed [rpm]")
    p.add_argument("--delta-rpm", type=float, metavar="RPM", help="speed deficit [rpm]")
    p.add_argument("--force", type=float, dest="fork_force_n", metavar="N", help="fork force [N]")
    p.add_argument("--mu", type=float, dest="mu_cone", metavar="MU", help="cone friction coefficient [-]")
    p.add_argument("--vary", action="append", default=[], required=True, metavar="NAME=KIND:ARGS",
                   help="an input or parameter and its distribution, e.g. mu_cone=normal:0.10:0.01 or "
                        "cone_angle_deg=normal:6.55:0.1 (repeat for more)")
    p.add_argument("--n", type=int, default=10000, metavar="N", help="samples (default 10000)")
    p.add_argument("--seed", type=int, default=0, metavar="K", help="random seed (default 0)")
    p.add_argument("--sampling", choices=("random", "sobol", "lhs"), default="random",
                   help="plain random, scrambled Sobol' or Latin hypercube (scipy.stats.qmc; default random)")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="write histograms and the failure probabilities")
    p.add_argument("--model", choices=("cone", "engagement"), default="cone",
                   help="cone: the cone phase (default); engagement: the whole engagement, its times, dog impacts "
                        "and energies, and the probability of each outcome (clash, hang-up, ...)")
    p.add_argument("--cone-loads", action="store_true", dest="loads",
                   help="add the cone pressure, friction energy and power per area and the ring temperatures "
                        "(cone phase)")
    p.add_argument("--material", metavar="NAME", help="with --cone-loads: the ring's friction material (a preset or "
                                                      "a file); adds the checks of its limits")
    add_cluster_options(p, "samples")
    p.set_defaults(func=_cmd_montecarlo)

    p = sub.add_parser("sensitivity", help="Sobol' indices of a shift's results with respect to its varied inputs",
                       description="Global sensitivity (SALib): Saltelli's sampling of the --vary inputs, n (d + 2) "
                                   "shifts in one batch, and the first-order (S1) and total (ST) Sobol' indices of "
                                   "t_sync, the specific power and the cone friction energy with their 95 %% "
                                   "confidence half-widths (docs/robust.md). --vary as montecarlo takes it.")
    for flag, kw in (("--from", dict(dest="shift_from", type=int, metavar="G")),
                     ("--to", dict(dest="shift_to", type=int, metavar="G")),
                     ("--engine-rpm", dict(type=float, metavar="RPM")), ("--delta-rpm", dict(type=float, metavar="RPM")),
                     ("--force", dict(dest="fork_force_n", type=float, metavar="N")),
                     ("--mu", dict(dest="mu_cone", type=float, metavar="MU"))):
        p.add_argument(flag, **kw, help="as montecarlo's")
    p.add_argument("--vary", action="append", default=[], required=True, metavar="NAME=KIND:ARGS",
                   help="an input or parameter and its distribution (at least two), e.g. mu_cone=normal:0.10:0.01")
    p.add_argument("--n", type=int, default=1024, metavar="N", help="base samples, a power of 2 (default 1024)")
    p.add_argument("--seed", type=int, default=0, metavar="K", help="random seed (default 0)")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name")
    p.add_argument("--json", action="store_true", help="print the indices as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="write the tornado figure of t_sync's indices")
    p.set_defaults(func=_cmd_sensitivity)


def _cmd_montecarlo(args) -> int:
    from ..analyses.robust import monte_carlo
    from ..io import check_plot_path

    if args.plot:
        check_plot_path(args.plot)
    fixed = {k: getattr(args, k) for k in ("engine_rpm", "delta_rpm", "fork_force_n", "mu_cone")
             if getattr(args, k) is not None}
    from ..cluster import cluster_client

    with cluster_client(args.dask, args.scheduler) as client:
        r = monte_carlo(args.shift_from, args.shift_to, vary=args.vary, n=args.n, seed=args.seed,
                        method=args.sampling, params=args.params, client=client, model=args.model,
                        loads=args.loads, material=args.material, **fixed)
    if args.plot:
        r.plot(args.plot)
    d = r.to_json()
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    print(f"Monte Carlo{' of the whole engagement' if d['model'] == 'engagement' else ''}: {d['n']} samples "
          f"({d['sampling']}, seed {d['seed']}); varied: "
          + "; ".join(f"{k} {v}" for k, v in d["varied"].items()))
    print(f"  {'result':<32}{'p05':>12}{'p50':>12}{'p95':>12}{'mean':>12}")
    for k, q in d["results"].items():
        if q["n"]:
            print(f"  {k:<32}{q['p05']:>12.5g}{q['p50']:>12.5g}{q['p95']:>12.5g}{q['mean']:>12.5g}")
    print(f"  {'check':<32}{'P(fail)':>12}   95 % interval")
    for k, f in d["failure_probability"].items():
        print(f"  {k:<32}{f['probability']:>12.4g}   [{f['ci95_low']:.4g}, {f['ci95_high']:.4g}]")
    if args.plot:
        print(f"plot written to {args.plot}")
    return 0


def _cmd_sensitivity(args) -> int:
    from ..analyses.robust import plot_tornado, sensitivity
    from ..io import check_plot_path

    if args.plot:
        check_plot_path(args.plot)
    fixed = {k: getattr(args, k) for k in ("engine_rpm", "delta_rpm", "fork_force_n", "mu_cone")
             if getattr(args, k) is not None}
    s = sensitivity(args.shift_from, args.shift_to, vary=args.vary, n=args.n, seed=args.seed, params=args.params,
                    **fixed)
    if args.plot:
        plot_tornado(s, "t_sync_s", args.plot)
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    print(f"Sobol' indices ({s['n_model_runs']} shifts); varied: " + "; ".join(f"{k} {v}" for k, v in s["inputs"].items()))
    for key in [k for k in s if k not in ("n_model_runs", "inputs")]:
        print(f"  {key}")
        for name, v in sorted(s[key].items(), key=lambda kv: -kv[1]["ST"]):
            print(f"    {name:<20} S1 {v['S1']:6.3f} +- {v['S1_conf']:.3f}   ST {v['ST']:6.3f} +- {v['ST_conf']:.3f}")
    if args.plot:
        print(f"plot written to {args.plot}")
    return 0
