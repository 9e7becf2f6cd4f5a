"""``synchrosim optimize``: the smallest (or fastest) synchronizer that passes every design check of every
shift at the worst case of the given tolerances, written as a parameter file. Only argparse at import."""

from __future__ import annotations

import json
import sys

__all__ = ["add_optimize_parser"]


def add_optimize_parser(sub) -> None:
    from .common import add_cluster_options

    p = sub.add_parser("optimize", help="optimize the synchronizer over every shift: the smallest design that passes "
                                        "every check, at the worst case of the tolerances",
                       description="Search the design variables (number of cones, mean cone diameter, cone width, "
                                   "cone angle, chamfer angle, and the fork force unless --force fixes it) for the "
                                   "design that minimizes --objective while every design check of every shift, up "
                                   "and down, passes at the conditions of `synchrosim check` (--force, --delta-rpm, "
                                   "the set's design engine speeds), at the nominal values and at every corner of "
                                   "the --tolerance box. One objective: a genetic algorithm (pymoo), SLSQP, then "
                                   "each variable pushed to the check that stops it, so `check --strict` passes the "
                                   "written design and a step beyond it fails. Several objectives "
                                   "(--objective area,shift_time): NSGA-II and the Pareto front (docs/optimize.md).")
    p.add_argument("--force", type=float, dest="fork_force_n", metavar="N",
                   help="fork force [N], as check --force takes it (default: a design variable)")
    p.add_argument("--delta-rpm", type=float, metavar="RPM", help="speed deficit [rpm] (default: the set's)")
    p.add_argument("--mu", type=float, dest="mu_cone", metavar="MU", help="nominal cone friction coefficient [-]")
    p.add_argument("--objective", default="area", metavar="NAME[,NAME]",
                   help="area [mm^2], shift_time [ms], specific_power [W/mm^2] or temperature (the ring's peak "
                        "surface temperature [degC]); two or more give the Pareto front (default area)")
    p.add_argument("--tolerance", action="append", default=[], metavar="NAME=HALF_WIDTH",
                   help="judge every check at both ends of NAME +- HALF_WIDTH (its unit, or P%%): mu_cone, mu_flank, "
                        "fork_force_n, cone_angle_deg, flank_angle_deg, cone_diameter_mm, cone_width_mm (repeat)")
    p.add_argument("--material", metavar="NAME[,NAME...]",
                   help="the ring's friction material (a preset or a TOML file): its limits become checks and its "
                        "mu the nominal mu_cone; several (brass,molybdenum,carbon) make it a design variable")
    p.add_argument("--reliability", type=float, metavar="P",
                   help="instead of the worst case: the tolerances as normals (half-width = --sigmas standard "
                        "deviations) and every check of every shift passing with probability P, e.g. 0.99")
    p.add_argument("--samples", type=int, default=512, metavar="N",
                   help="with --reliability: the common samples each design is judged over (default 512)")
    p.add_argument("--sigmas", type=float, default=3.0, metavar="K",
                   help="with --reliability: standard deviations in a tolerance's half-width (default 3)")
    p.add_argument("--bound", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="a design variable's bounds in its unit, e.g. cone_diameter_mm=60:110 (repeat)")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a design variable, e.g. n_cones=3 (repeat)")
    p.add_argument("--max-shift-time-ms", type=float, metavar="MS",
                   help="also require every shift to synchronize within MS [ms]")
    p.add_argument("--max-specific-power", type=float, dest="max_specific_power_w_mm2", metavar="W_MM2",
                   help="also require every shift's specific power below this [W/mm^2]")
    p.add_argument("--pop-size", type=int, default=40, metavar="N", help="population (default 40)")
    p.add_argument("--generations", type=int, default=40, metavar="N", help="generations (default 40)")
    p.add_argument("--seed", type=int, default=1, metavar="K", help="random seed (default 1)")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name")
    p.add_argument("--out", "-o", metavar="FILE.toml", help="write the design as a parameter file")
    p.add_argument("--front", metavar="FILE.csv", help="write the Pareto front (several objectives) as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="plot the Pareto front, or the search's history")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_cluster_options(p, "populations", verb="evaluate")
    p.set_defaults(func=_cmd_optimize)


def _cmd_optimize(args) -> int:
    from ..analyses.optimize import optimize
    from ..cluster import cluster_client
    from ..errors import InputError
    from ..io import check_output_path, check_plot_path

    if args.plot:
        check_plot_path(args.plot)
    for path in (args.out, args.front):
        if path:
            check_output_path(path)
    if args.reliability is None and (args.samples != 512 or args.sigmas != 3.0):
        raise InputError("--samples and --sigmas go with --reliability P")
    if args.front and "," not in args.objective:
        raise InputError("--front: the Pareto front needs two or more objectives, e.g. --objective area,shift_time")
    bar = None
    if not args.no_progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=args.generations, desc="optimize", unit="gen", file=sys.stderr, leave=False)

    def progress(gen, total, best):
        if bar is not None:
            bar.update(1)
            if best == best:
                bar.set_postfix_str(f"best {best:.6g}")

    try:
        with cluster_client(args.dask, args.scheduler) as client:
            r = optimize(args.params, fork_force_n=args.fork_force_n, delta_rpm=args.delta_rpm, mu_cone=args.mu_cone,
                         objective=args.objective, tolerances=args.tolerance, bounds=args.bound, fix=args.fix,
                         max_shift_time_ms=args.max_shift_time_ms,
                         max_specific_power_w_mm2=args.max_specific_power_w_mm2, pop_size=args.pop_size,
                         generations=args.generations, seed=args.seed, client=client, progress=progress,
                         reliability=args.reliability, samples=args.samples, sigmas=args.sigmas,
                         material=args.material)
    finally:
        if bar is not None:
            bar.close()
    written = {"out": None, "front": None, "plot": None}
    if args.out and r.feasible:
        r.write(args.out)
        written["out"] = args.out
    if args.front and r.front:
        _write_front(r, args.front)
        written["front"] = args.front
    if args.plot:
        r.plot(args.plot)
        written["plot"] = args.plot
    d = r.to_json()
    if args.json:
        d["written"] = written
        if written["out"]:
            from ..analyses.optimize import check_command

            d["check_command"] = check_command(r, args.out)
        print(json.dumps(d, indent=2))
        return 0 if r.feasible else 1
    _print(r, d)
    if args.out:
        if written["out"]:
            from ..analyses.optimize import check_command

            print(f"design written to {args.out}; judge it with: {check_command(r, args.out)}")
        else:
            print(f"nothing written to {args.out}: no feasible design")
    if args.front and not written["front"]:
        print(f"nothing written to {args.front}: no Pareto front")
    for what, key in (("Pareto front", "front"), ("plot", "plot")):
        if written[key]:
            print(f"{what} written to {written[key]}")
    return 0 if r.feasible else 1


def _print(r, d) -> None:
    from ..analyses.optimize import OBJECTIVES, VARIABLES

    c = d["conditions"]
    tol = ", ".join(f"{k} {v}" for k, v in d["tolerances"].items()) or "none"
    print(f"optimize {', '.join(d['objective'])} over {len(c['shifts'])} shifts at fork force "
          f"{c['fork_force_n'] if c['fork_force_n'] is not None else '(free)'} N, deficit {c['delta_rpm']:g} rpm, "
          f"mu_cone {c['mu_cone']:g}; tolerances: {tol}")
    print(f"  {d['evaluations']} designs evaluated in {d['seconds']:.1f} s")
    if not r.feasible:
        print(f"  {r.message}")
        return
    print("design:")
    for k, var in VARIABLES.items():
        v = r.design[k]
        where = "free" if k in r.problem.free else "fixed"
        stop = r.limited_by.get(k)
        why = f"; {stop}" if stop else ""
        print(f"  {k:<18}{v:>12.6g} {var.unit:<4} ({where}{why})")
    print(f"  {'friction_area_mm2':<18}{r.design['friction_area_mm2']:>12.6g} mm^2")
    print("objectives:")
    for k, v in r.objectives.items():
        print(f"  {k:<18}{v:>12.6g} {OBJECTIVES[k][1]:<7} {OBJECTIVES[k][0]}")
    if r.binding:
        print("binding checks (within 1 % of their limits):")
        seen = set()
        for b in r.binding:
            corner = ", ".join(f"{k} {s}" for k, s in b["corner"].items()) or "nominal"
            key = (b["check"], corner)
            shifts = [x["shift"] for x in r.binding if (x["check"], ", ".join(f"{k} {s}" for k, s in
                                                                              x["corner"].items()) or "nominal") == key]
            if key in seen:
                continue
            seen.add(key)
            print(f"  {b['check']:<18} {b['relative_margin'] * 100:8.2g} % margin at {corner}: {', '.join(shifts)}")
    if d["materials"]:
        print("materials (one search each):")
        for m in d["materials"]:
            o = m["objectives"]
            first = d["objective"][0]
            print(f"  {m['material']:<12} " + (f"mu {m['mu_cone']:g}: {first} {o[first]:.6g} {OBJECTIVES[first][1]}"
                                              if m["feasible"] else f"no design: {m['message']}")
                  + ("   <- the design written" if m["material"] == d["material"] else ""))
    elif d["material"]:
        print(f"material: {d['material']} (its limits are checks; judge the file with check --material {d['material']})")
    rel = d["reliability"]
    if rel:
        lo, hi = rel["independent_ci95"]
        print(f"reliability: {rel['achieved_on_samples']:.4f} of the {rel['samples']} samples pass every check "
              f"(required {rel['required']:g}; tolerances as normals of half-width {rel['sigmas']:g} sigma); "
              f"{rel['independent_samples']} fresh samples: {rel['independent_estimate']:.4f} "
              f"(95 % interval {lo:.4f}-{hi:.4f})")
    if d["pareto_front"]:
        print(f"Pareto front: {len(d['pareto_front'])} designs (--front FILE.csv, --plot FILE.png)")


def _write_front(r, path) -> None:
    import pandas as pd

    from ..analyses.optimize import OBJECTIVE_COLUMNS
    from ..io import atomic_to_csv

    rows = [{**f["design"], **{OBJECTIVE_COLUMNS[o]: v for o, v in f["objectives"].items()}} for f in r.front]
    atomic_to_csv(pd.DataFrame(rows), path)
