"""``synchrosim benchmark`` (published benchmarks run on synchrosim's models) and ``synchrosim engage``
(the whole engagement). Only argparse at import; the work loads numpy and numba when it runs."""

from __future__ import annotations

import json

__all__ = ["add_engage_parsers"]


def add_engage_parsers(sub) -> None:
    _add_engage_parser(sub)
    p = sub.add_parser("benchmark", help="run a published benchmark on synchrosim's models",
                       description="Published benchmarks run on synchrosim's models. arch-gearbox: the "
                                   "ARCH-COMP gearbox benchmark (GRBX01/GRBX02; Chen, Mitra and Tian 2015), "
                                   "the dog-tooth engagement as a configuration of the phase-5 impact model.")
    bsub = p.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    b = bsub.add_parser("arch-gearbox", help="the ARCH-COMP gearbox benchmark (dog-tooth engagement)",
                        description="One run from the sleeve tooth's initial position (--px, --py, at rest), or "
                                    "with --grid every point of an N x N grid over both instances' initial sets "
                                    "(GRBX01, GRBX02) and whether the properties hold (meshes before 0.2 s, "
                                    "impulse below 20 N s).")
    b.add_argument("--px", type=float, metavar="M", help="initial axial position of the tooth tip [m] "
                   "(the chamfers' apex is 0; the gap's mouth at -0.01376 m)")
    b.add_argument("--py", type=float, metavar="M", help="initial tangential offset [m], |py| <= 0.01 m")
    b.add_argument("--sleeve-mass", type=float, metavar="KG", help="sleeve mass [kg] (default 3.2, the benchmark's)")
    b.add_argument("--grid", type=int, metavar="N", help="run an N x N grid over each instance's initial set "
                   "(at least 41 for the benchmark's report)")
    b.add_argument("--json", action="store_true", help="print the result as JSON")
    b.set_defaults(func=_cmd_arch)
    p.set_defaults(func=_cmd_benchmark_help, _parser=p)


def _add_engage_parser(sub) -> None:
    from .. import scenario

    p = sub.add_parser("engage", help="simulate a whole engagement (phases 1-6, the second bump)",
                       description="Simulate the whole engagement of the synchronizer: sleeve travel and "
                                   "pre-synchronization, blocking (the cone phase), unblocking, free fly, the "
                                   "dog-tooth engagement and the end stop. Statuses: engaged, clash, hang_up, "
                                   "not_engaged_within_horizon (and never_synchronizes). Defaults: the "
                                   "parameter set's shift; the engagement's design from Modelica_TDL's "
                                   "synchronizer (params/data/phases/engagement.toml).")
    scenario.add_cli_options(p)
    p.add_argument("--dog-angle", type=float, metavar="DEG", dest="dog_angle_deg",
                   help="angle of the gear's dog gap to the sleeve's tooth at the start [deg] (default 0)")
    p.add_argument("--design", metavar="FILE", help="TOML file with a [design] table of engagement values "
                   "(keys of params/data/phases/engagement.toml, with units)")
    p.add_argument("--actuator-stiffness", type=float, metavar="N/M",
                   help="drive the fork by a position actuator of this stiffness [N/m] (--force is then its "
                        "force limit); default: the design's (0: the fork force is --force)")
    p.add_argument("--actuator-speed", type=float, metavar="M/S",
                   help="the position actuator's commanded speed [m/s] (default: the design's, 0.2)")
    p.add_argument("--horizon", type=float, default=1.0, metavar="S", help="longest time simulated [s] (default 1)")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name")
    p.add_argument("--samples", type=int, metavar="N", help="Monte Carlo over N random dog angles (one pitch): "
                   "the spread of t_engaged and of the dog impulse")
    p.add_argument("--seed", type=int, default=0, metavar="K", help="random seed of --samples (default 0)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="DIR", help="write force_travel.png and engagement.png into DIR "
                   "(with --samples: monte_carlo.png)")
    from .common import add_friction_options

    add_friction_options(p)
    p.set_defaults(func=_cmd_engage)


def _cmd_engage(args) -> int:
    import os

    from .. import scenario
    from ..engagement import engagement_monte_carlo, simulate_engagement
    from ..errors import InputError

    given = scenario.cli_values(args)
    design = args.design
    act = {k: v for k, v in (("actuator_stiffness", args.actuator_stiffness),
                             ("actuator_speed", args.actuator_speed)) if v is not None}
    if act:
        from ..params.phase_sets import load_engagement_design

        for k, v in act.items():
            if not (v >= 0.0 and v < 1e12):
                raise InputError(f"--{k.replace('_', '-')} = {v:g} is outside the allowed range [0, 1e12)")
        design = {**load_engagement_design(design), **act}
        if design["actuator_stiffness"] > 0.0 and not design["actuator_speed"] > 0.0:
            raise InputError("--actuator-speed must be > 0 m/s with a position actuator (--actuator-stiffness > 0)")
    from .common import friction_args

    kw = dict(given, horizon_s=args.horizon, params=args.params, design=design, **friction_args(args))
    if args.plot and os.path.exists(args.plot) and not os.path.isdir(args.plot):
        raise InputError(f"--plot {args.plot}: names a file; give a directory for the engagement's plots")
    if args.samples is not None:
        if args.dog_angle_deg is not None:
            raise InputError("--samples draws the dog angle at random: leave out --dog-angle")
        mc = engagement_monte_carlo(samples=args.samples, seed=args.seed, **kw)
        if args.plot:
            from ..analyses.engagement_plots import plot_monte_carlo

            mc["plots"] = [plot_monte_carlo(mc, args.plot)]
        out = {k: v for k, v in mc.items() if not k.endswith("_all") and "_all_" not in k}
        if args.json:
            print(json.dumps(out, indent=2))
            return 0
        t, imp = mc["t_engaged_s"], mc["dog_impulse_n_s"]
        print(f"{mc['samples']} engagements over random dog angles (seed {mc['seed']}): "
              + ", ".join(f"{n} {k}" for k, n in mc["statuses"].items()))
        if t:
            print(f"t_engaged [ms]: min {t['0'] * 1e3:.3f}, 5% {t['5'] * 1e3:.3f}, median {t['50'] * 1e3:.3f}, "
                  f"95% {t['95'] * 1e3:.3f}, max {t['100'] * 1e3:.3f}")
        if imp:
            print(f"dog impulse [N s]: min {imp['0']:.4g}, 5% {imp['5']:.4g}, median {imp['50']:.4g}, "
                  f"95% {imp['95']:.4g}, max {imp['100']:.4g}")
        for p in mc.get("plots", []):
            print(f"plot: {p}")
        return 0
    r = simulate_engagement(traces=bool(args.plot), dog_angle_deg=args.dog_angle_deg, **kw)
    plots = r.plot(args.plot) if args.plot else []
    if args.json:
        d = r.to_dict()
        d["plots"] = plots
        print(json.dumps(d, indent=2))
        return 0
    print(r.summary())
    for p in plots:
        print(f"plot: {p}")
    return 0


def _cmd_benchmark_help(args) -> int:
    from .common import EXIT_USAGE

    args._parser.print_help()
    return EXIT_USAGE


def _cmd_arch(args) -> int:
    from ..analyses.arch_gearbox import arch_grid, arch_run
    from ..errors import InputError

    if args.grid is not None:
        if args.px is not None or args.py is not None or args.sleeve_mass is not None:
            raise InputError("--grid runs the benchmark's own initial sets and sleeve mass: leave out --px, --py "
                             "and --sleeve-mass")
        out = {name: arch_grid(name, args.grid) for name in ("GRBX01", "GRBX02")}
        if args.json:
            print(json.dumps(out, indent=2))
            return 0
        for name, g in out.items():
            t = g["t_mesh_s"]
            print(f"{name}: {args.grid} x {args.grid} initial points, px {g['px_m'][0]:g}..{g['px_m'][1]:g} m, "
                  f"py {g['py_m'][0]:g}..{g['py_m'][1]:g} m: all meshed {g['all_meshed']}; t_mesh "
                  + (f"{t[0]:.6f}..{t[1]:.6f} s" if t else "-")
                  + f"; impulse {g['impulse_n_s'][0]:.4f}..{g['impulse_n_s'][1]:.4f} N s; impacts "
                  f"{g['impacts'][0]}..{g['impacts'][1]}; meshes before {g['meshes_before_s']:g} s: "
                  f"{'holds' if g['property_time_holds'] else 'FAILS'}; impulse below {g['impulse_limit_n_s']:g} N s: "
                  f"{'holds' if g['property_impulse_holds'] else 'FAILS'}")
        return 0
    if args.px is None or args.py is None:
        raise InputError("give --px and --py (the tooth tip's initial position [m]), or --grid N")
    r = arch_run(args.px, args.py, sleeve_mass=args.sleeve_mass)
    if args.json:
        print(json.dumps({k: r[k] for k in ("meshed", "t_mesh_s", "impulse_n_s", "impacts", "status",
                                             "sleeve_mass_kg", "events")}, indent=2))
        return 0
    when = f"at t_mesh = {r['t_mesh_s']:.9f} s" if r["meshed"] else "not within the horizon"
    print(f"meshed: {r['meshed']} ({when}); impulse {r['impulse_n_s']:.6f} N s over {r['impacts']} chamfer "
          f"impact(s); sleeve mass {r['sleeve_mass_kg']:g} kg")
    return 0
