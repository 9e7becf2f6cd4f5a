"""The ``synchrosim`` command line.

Only argparse is imported at start-up; numpy, numba, pandas, matplotlib and
pint load inside the command that needs them, so ``synchrosim --help``
answers at once. A user's mistake prints one line and exits with code 2.
"""

from __future__ import annotations

import argparse
import json
import sys

from .. import scenario

__all__ = ["main", "build_parser"]

from .common import EXIT_USAGE, add_cluster_options, add_friction_options, emit_result, friction_args
from .common import Parser as _Parser


#: Library parameter names and the options that set them, for error messages (the scenario inputs'
#: options come from :mod:`synchrosim.scenario`).
_OPTIONS = {**{n: scenario.option_for(n) for n in scenario.NAMES}, "horizon_s": "--horizon",
            "dog_angle_deg": "--dog-angle", "interval_s": "--interval-s", "repeat": "--repeat",
            "sequence": "--sequence", "oil_temperature": "--oil-temperature", "duty_repeat": "--duty-repeat",
            "duty_interval_s": "--duty-interval-s"}


def _with_option(message: str) -> str:
    """Name the command-line option in a message that starts with a library parameter name."""
    for name, option in _OPTIONS.items():
        if message.startswith(name + " ") and option:
            return f"{option} ({name}){message[len(name):]}"
    return message


def _add_scenario_options(p, force_table=True):
    """One option per scenario input (:func:`synchrosim.scenario.add_cli_options`: flag, unit, range,
    default), stored under the input's name (``args.fork_force_n``); then ``--force-table``."""
    scenario.add_cli_options(p)
    if force_table:
        p.add_argument("--force-table", metavar="CSV",
                       help="time-varying fork force: CSV with columns time_s, force_n (linear between rows)")


def _add_shared_table_options(p):
    """``--force-table`` and ``--scale-by-force`` of batch and sweep: one table for every row."""
    p.add_argument("--force-table", metavar="CSV",
                   help="one fork-force table for every row: CSV with columns time_s [s], force_n [N] (linear "
                        "between rows, held after the last); the rows then take no fork_force_n and need "
                        "force_rise_ms 0")
    p.add_argument("--scale-by-force", action="store_true",
                   help="with --force-table: the table's second column is force_fraction [-], multiplied by each "
                        "row's fork_force_n [N] (e.g. 0 -> 1 in 10 ms ramps every row to its own force)")


def _shared_table(args):
    """The force table of batch/sweep (or None), read and checked; --scale-by-force without a table is refused."""
    from ..errors import InputError

    if args.force_table is None:
        if args.scale_by_force:
            raise InputError("--scale-by-force scales a force table: give --force-table CSV too")
        return None
    from ..api import force_table_from

    column = "force_fraction" if args.scale_by_force else "force_n"
    table = _read_force_table(args.force_table, force_column=column)
    return force_table_from({"time_s": table["time_s"], "force_n": table[column]},
                            "fork_force_n" if args.scale_by_force else None)


def _add_run_options(p, horizon=True):
    if horizon:
        p.add_argument("--horizon", type=float, default=10.0, metavar="S",
                       help="longest time simulated [s] (default 10)")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name")


def _add_assist_options(p):
    g = p.add_argument_group("clutchless shift with speed control (docs/assist.md)")
    g.add_argument("--assist", choices=("motor", "engine"),
                   help="the motor or the engine matches the speed first; the synchronizer closes the residual "
                        "(--delta-rpm then defaults to the shift's whole engine speed change)")
    g.add_argument("--assist-torque-nm", type=float, metavar="NM",
                   help="the source's torque limit up to its base speed [N m, engine shaft] (default the assist file's)")
    g.add_argument("--handover-rpm", type=float, metavar="RPM",
                   help="the residual engine speed at which the synchronizer takes over [rpm] (default 100)")
    g.add_argument("--handover-time-ms", type=float, metavar="MS", help="hand over at this time instead [ms]")
    g.add_argument("--controller", choices=("pi", "time_optimal"), help="the speed controller (default pi)")
    g.add_argument("--assist-in-sync", action="store_true",
                   help="the source keeps acting during synchronization (default: it hands over at once)")
    g.add_argument("--assist-file", metavar="FILE", help="TOML over the built-in speed-control values "
                                                         "(params/data/phases/assist.toml)")


def _assist_args(args) -> dict:
    from ..errors import InputError

    opts = {k: getattr(args, k) for k in ("controller", "handover_time_ms", "assist_file") if getattr(args, k) is not None}
    if args.assist_in_sync:
        opts["assist_in_sync"] = True
    if args.assist is None:
        given = [k for k in ("assist_torque_nm", "handover_rpm") if getattr(args, k) is not None] + list(opts)
        if given:
            raise InputError(f"--{given[0].replace('_', '-')} goes with --assist motor|engine")
        return {}
    return {"assist": args.assist, "assist_torque_nm": args.assist_torque_nm, "handover_rpm": args.handover_rpm,
            "assist_options": opts}


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = _Parser(
        prog="synchrosim",
        description="Simulate and design cone (baulk-ring) synchronizers. Physics and parameters "
                    "from Antonini (MIT, 2016); units are named on every option.")
    parser.add_argument("--version", action="version", version=f"synchrosim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("shift", help="simulate one shift and print what happened",
                       description="Simulate one shift (thesis Eqs. 1-2, Appendix C). Defaults come from "
                                   "the parameter set (the thesis's Fig. 5-4 case).")
    _add_scenario_options(p)
    _add_run_options(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="write both speed traces (as thesis Fig. 5-4)")
    p.add_argument("--material", metavar="NAME|FILE",
                   help="the ring's friction material (brass, molybdenum, carbon, sintered, or a TOML file): its "
                        "sliding coefficient unless --mu is given, and its lining for the temperatures")
    add_friction_options(p)
    _add_assist_options(p)
    p.set_defaults(func=_cmd_shift)

    p = sub.add_parser("batch", help="solve a CSV of shifts (a step, a ramp or a shared force table)",
                       description=f"Solve every row of CASES.csv. Required columns: "
                                   f"{', '.join(scenario.REQUIRED)}. Optional: "
                                   f"{scenario.columns_text([n for n in scenario.NAMES if n not in scenario.REQUIRED])}"
                                   f"; a missing column takes the parameter set's value (force_rise_ms: 0, a "
                                   f"step). A row with bad values gets status 'invalid' and a message "
                                   f"in the 'error' column.")
    p.add_argument("cases", metavar="CASES.csv")
    p.add_argument("-o", "--output", required=True, metavar="RESULTS.csv", help="output CSV (written atomically)")
    _add_shared_table_options(p)
    _add_run_options(p)
    p.add_argument("--model", choices=("cone", "engagement"), default="cone",
                   help="cone: the thesis's cone phase (default); engagement: the whole engagement, phases 1-6 "
                        "(an optional column dog_angle_deg [deg]; use --horizon 1 or so)")
    p.add_argument("--design", metavar="FILE", help="with --model engagement: a TOML file with a [design] table")
    add_friction_options(p)
    p.add_argument("--cone-loads", action="store_true",
                   help="add the cone loads and temperatures per row: max_cone_pressure_mpa, "
                        "friction_energy_per_area_j_mm2, peak_friction_power_w_mm2, ring_temperature_end_c, "
                        "peak_surface_temperature_c (docs/heat.md)")
    p.add_argument("--material", metavar="NAME|FILE", help="with --cone-loads: the ring's friction material, whose "
                                                          "lining sets the heat's split and the flash temperature")
    add_cluster_options(p, "rows")
    p.set_defaults(func=_cmd_batch, horizon=None)     # --horizon: 10 s for the cone phase, 1 s for engagements

    p = sub.add_parser("sweep", help="solve a grid of shifts over any inputs",
                       description=f"Vary scenario inputs ({scenario.columns_text()}) or synchronizer/vehicle "
                                   "parameters (e.g. cone_angle [deg], engine_inertia [kg*m^2], in the units of "
                                   "the parameter files) over a grid, START:STOP:COUNT or a,b,c (gears and "
                                   "n_cones: whole values). Finished chunks are kept in OUTPUT.partial/ until the "
                                   "output is written: an interrupted sweep resumes when run again with the same "
                                   "arguments, and a second sweep on the same output is refused while one runs.")
    _add_scenario_options(p, force_table=False)
    _add_shared_table_options(p)
    p.add_argument("--vary", action="append", default=[], metavar="NAME=RANGE", required=True,
                   help="input to vary, e.g. fork_force_n=0:3000:7 (repeat for more dimensions)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.nc|FILE.csv|FILE.zarr",
                   help="results: NetCDF (.nc), tidy CSV (.csv) or a chunked Zarr store (.zarr, for results too "
                        "large for one file), written atomically")
    p.add_argument("--plot", metavar="FILE.png", help="plot t_sync over the sweep (1-D or 2-D sweeps only)")
    p.add_argument("--plot-variable", default=None, metavar="NAME",
                   help="output to plot (default t_sync_s)")
    _add_run_options(p)
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--restart", action="store_true",
                   help="discard the checkpoint (OUTPUT.partial) of an earlier run and solve every point")
    add_cluster_options(p, "sweep's chunks")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("check", help="design checks of every shift (PASS/WARN/FAIL)",
                       description="Check every shift of the gearbox (adjacent up and down, plus the parameter "
                                   "set's skip shifts): self-locking (Eq. 5), blocking safety, full engagement "
                                   "(Eq. 7), tire slip, ring yield and specific power. Exit code 0 even when a "
                                   "check fails, unless --strict.")
    _add_run_options(p, horizon=False)
    # the conditions of every shift, as the scenario schema declares them (flag, unit, range, default)
    scenario.add_cli_options(p, ("fork_force_n", "mu_cone", "delta_rpm"),
                             extra_help={"delta_rpm": " (the deficit of the specific-power check)"})
    p.add_argument("--json", action="store_true", help="print {\"checks\": [...]} as JSON")
    p.add_argument("--strict", action="store_true", help="exit with code 1 if any check fails")
    p.add_argument("--simulate", action="store_true",
                   help="also simulate every shift's whole engagement (phases 1-6) and report its outcome "
                        "beside the static checks (check simulated_engagement)")
    p.add_argument("--material", metavar="NAME|FILE",
                   help="friction material (brass, molybdenum, carbon, sintered, or a TOML file): check the cone "
                        "pressure, friction energy per area, surface temperature and the ring temperature over a "
                        "duty cycle against its limits (docs/materials.md)")
    p.add_argument("--duty-repeat", type=int, default=20, metavar="N",
                   help="duty cycles of the ring-temperature check, every gear up and back (default 20)")
    p.add_argument("--duty-interval-s", type=float, default=2.0, metavar="S",
                   help="time between the duty cycle's shifts [s] (default 2)")
    g = p.add_argument_group("clutchless shift with speed control (docs/assist.md)")
    g.add_argument("--assist", choices=("motor", "engine"),
                   help="also check every shift with the source matching its whole speed change first: the "
                        "synchronizer's specific power after the handover (check assisted_specific_power)")
    g.add_argument("--assist-torque-nm", type=float, metavar="NM", help="the source's torque limit [N m, engine shaft]")
    g.add_argument("--handover-rpm", type=float, metavar="RPM", help="the residual at the handover [rpm]")
    g.add_argument("--max-shift-time-ms", type=float, metavar="MS",
                   help="with --assist: check every whole shift's time against it (check shift_time)")
    g.add_argument("--assist-file", metavar="FILE", help="TOML over the built-in speed-control values")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("reproduce", help="regenerate the thesis's Section 5-6 results as a report",
                       description="Regenerate every quantitative result of the thesis's Sections 5 and 6 "
                                   "(Figs. 5-3 to 5-10, 6-2, 6-3, 6-6, Tables 3 and 4, case study 6.4) into DIR: "
                                   "index.html, summary.json, figures/ (PNG, SVG) and data/ (CSV).")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("params", help="print a parameter set with units",
                       description="Print a parameter set (validated) with its units and source.")
    p.add_argument("name", nargs="?", default=None, metavar="FILE|NAME",
                   help="parameter file or built-in set (default antonini2016)")
    p.add_argument("--list", action="store_true", help="list the built-in parameter sets")
    p.set_defaults(func=_cmd_params)

    p = sub.add_parser("serve", help="start the browser design explorer (Streamlit)",
                       description="Start the interactive design explorer (pages Shift, Sweep, Design check, "
                                   "Rig) in a Streamlit server on 127.0.0.1, and print its URL. Ctrl-C stops it.")
    p.add_argument("--port", type=int, default=8501, metavar="PORT", help="port to listen on (default 8501)")
    p.add_argument("--address", default="127.0.0.1", metavar="ADDR",
                   help="address to listen on (default 127.0.0.1, this machine only)")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name to start with")
    p.set_defaults(func=_cmd_serve)
    from ..rig.cli import add_rig_parser  # the test-rig workflow (thesis Sections 2-4)
    add_rig_parser(sub)
    from .engage import add_engage_parsers  # the whole engagement and published benchmarks
    add_engage_parsers(sub)
    from .duty import add_duty_parser  # duty cycles: the synchronizers' temperatures
    add_duty_parser(sub)
    from .assist import add_assist_parser  # the clutchless shift with speed control
    add_assist_parser(sub)
    from .robust import add_robust_parser  # tolerances: Monte Carlo over a shift's inputs
    add_robust_parser(sub)
    from .optimize import add_optimize_parser  # the optimizer over every shift
    add_optimize_parser(sub)
    return parser


def _read_force_table(path, force_column="force_n"):
    """The CSV ``path`` (columns time_s [s], force_n [N]) as ``{"time_s": [...], "force_n": [...]}``
    (``force_column="force_fraction"``: a table of fractions [-] of each row's fork force).

    The file is read strictly (every row has the header's field count, no
    repeated columns, comma-separated, UTF-8); a cell that is not a number is
    named with its line.
    """
    from ..errors import InputError
    from ..tables import number_columns, read_csv_strict

    columns = ("time_s", force_column)
    df = read_csv_strict(path, what="force table", dtype=str, keep_default_na=False, expected=columns)
    other = {"force_n": "force_fraction", "force_fraction": "force_n"}[force_column]
    if force_column not in df.columns and other in df.columns:
        raise InputError(f"force table '{path}' has the column {other}, and "
                         + ("--scale-by-force reads force_fraction [-] (fractions of each row's fork_force_n): "
                            "rename the column, or leave out --scale-by-force for forces in N"
                            if force_column == "force_fraction" else
                            "a table of fractions of each row's fork_force_n needs --scale-by-force (batch, "
                            "sweep); a table in N has the column force_n"))
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputError(f"force table '{path}' lacks column(s) {', '.join(missing)}; "
                         f"it has: {', '.join(map(str, df.columns))}")
    if len(df) == 0:
        raise InputError(f"force table '{path}' has a header but no rows: give at least one (time_s, force_n) row")
    return number_columns(df, columns, label=f"force table '{path}'",
                          units={"time_s": "s", "force_n": "N", "force_fraction": "-"})


def _cmd_shift(args) -> int:
    from ..api import simulate_shift
    from ..errors import InputError

    if args.fork_force_n is not None and args.force_table is not None:
        raise InputError("give either --force or --force-table, not both")
    if args.plot:
        from ..io import check_plot_path

        check_plot_path(args.plot)
    force = _read_force_table(args.force_table) if args.force_table else args.fork_force_n
    given = {**scenario.cli_values(args), "fork_force_n": force}
    # traces: the plot, and the cone loads and temperatures of the output
    result = simulate_shift(**given, horizon_s=args.horizon, params=args.params, traces=True, material=args.material,
                            **friction_args(args), **_assist_args(args))
    from ..analyses.design_checks import scenario_warnings
    from ..params import plausibility_warnings

    inp = result.inputs
    # a force table is checked at the force it ends on and holds (the one that engages the sleeve)
    held = float(force["force_n"][-1]) if args.force_table else inp["fork_force_n"]
    from ..errors import SynchrosimError

    # with speed control the synchronizer's deficit is the residual the handover left it
    deficit = (inp["delta_rpm"] if not result.assist or result.assist["residual_rpm_at_handover"] is None
               else result.assist["residual_rpm_at_handover"])
    try:
        failing = scenario_warnings(result.params, shift_from=inp["shift_from"], shift_to=inp["shift_to"],
                                    engine_rpm=inp["engine_rpm"], delta_rpm=deficit, fork_force_n=held,
                                    mu_cone=inp["mu_cone"], cone_diameter_mm=inp["cone_diameter_mm"],
                                    n_cones=inp["n_cones"])
        unchecked = []
    except SynchrosimError as e:      # the shift ran, but its inputs do not make a design check
        failing, unchecked = [], [f"the design checks could not be run for these inputs: {e}"]
    if args.force_table and failing:
        failing = [f"{w} (checked at the table's final force {held:g} N)" for w in failing]
    odd = plausibility_warnings(result.params)
    notes = [f"warning: design check {w}" for w in failing] + [f"warning: {w}" for w in odd + unchecked]
    emit_result(result, args, notes=notes,
                json_extra={"design_check_failures": failing, "plausibility_warnings": odd})
    return 0


def _cmd_batch(args) -> int:
    from ..api import solve_batch
    from ..errors import InputError
    from ..io import atomic_to_csv
    from ..tables import read_csv_strict

    # every cell as its text: pass-through columns come back exactly as written ('007', 'NA', '1');
    # solve_batch converts the known input columns to numbers
    cases = read_csv_strict(args.cases, what="cases file", dtype=str, keep_default_na=False,
                            expected=("shift_from", "shift_to"))
    # the file line of each row, for the messages; taken off the frame (pandas would copy it along)
    lines = cases.attrs.pop("lines", None)
    from ..status import CONE_STATUS_NAMES, STATUS_NAMES

    table = _shared_table(args)
    if args.design is not None and args.model != "engagement":
        raise InputError("--design is the whole engagement's: give --model engagement with it")
    extra = friction_args(args)
    if (args.cone_loads or args.material) and args.model != "cone":
        raise InputError("--cone-loads and --material are the cone phase's: use --model cone")
    if args.material and not args.cone_loads:
        raise InputError("--material sets the heat of the cone loads: give --cone-loads with it")
    from ..cluster import cluster_client

    with cluster_client(args.dask, args.scheduler) as client:
        out = solve_batch(cases, horizon_s=args.horizon, params=args.params, force_table=table, model=args.model,
                          design=args.design, loads=args.cone_loads, material=args.material, client=client, **extra)
    atomic_to_csv(out, args.output)
    if args.model == "cone":
        STATUS_NAMES = CONE_STATUS_NAMES         # noqa: N806 - the cone phase's four
    else:
        counts = out["status"].value_counts()
        print(f"solved {len(out)} engagement(s): " + ", ".join(f"{int(counts.get(k, 0))} {k}" for k in STATUS_NAMES
                                                              if counts.get(k, 0)) + f" -> {args.output}")
        _batch_invalid_rows(out, lines)
        return 0
    counts = out["status"].value_counts()
    parts = [f"{int(counts.get(k, 0))} {k}" for k in
             STATUS_NAMES]
    print(f"solved {len(out)} case(s): " + ", ".join(parts) + f" -> {args.output}")
    if table is not None:
        print(f"  fork force of every row: {table.describe()}")
    from ..params import load_params

    syn = load_params(args.params).synchronizer     # which friction area the specific powers used
    source = syn.friction_area_source
    print("  friction area of the specific powers: " + (
        f"{syn.friction_area * 1e6:g} mm^2 for every row (synchronizer.friction_area, given explicitly)"
        if source == "explicit" else
        f"each row's n_cones pi D_m b_w, b_w = {syn.cone_width * 1e3:.4g} mm (from the geometry)"
        if source == "geometry" else "none (no synchronizer.friction_area or cone_width): no specific powers"))
    _batch_invalid_rows(out, lines)
    return 0


def _batch_invalid_rows(out, lines) -> None:
    """The first five invalid rows' messages (with their file lines) on stderr."""
    bad = out.index[out["status"] == "invalid"]
    for i in bad[:5]:
        where = f" (line {lines[i]})" if lines is not None and i < len(lines) else ""
        print(f"  row {i + 1}{where}: {out.at[i, 'error']}", file=sys.stderr)
    if len(bad) > 5:
        print(f"  ... and {len(bad) - 5} more invalid row(s); see the 'error' column", file=sys.stderr)


def _cmd_sweep(args) -> int:
    import numpy as np

    from ..analyses.sweep import RESULT_VARIABLES, check_output, checkpoint_for, parse_range, sweep
    from ..errors import InputError, nearest_key

    out = check_output(args.output)
    base = scenario.cli_values(args)
    vary = {}
    for item in args.vary:
        if "=" not in item:
            raise InputError(f"--vary '{item}': expected NAME=START:STOP:COUNT or NAME=a,b,c")
        name, text = item.split("=", 1)
        name = name.strip()
        if name in vary:
            raise InputError(f"--vary {name} given twice")
        if name in base:
            raise InputError(f"{name} is both varied (--vary) and fixed by its own option; give one of them")
        vary[name] = parse_range(text, f"--vary {name}")
    if args.plot_variable is not None and not args.plot:
        raise InputError(f"--plot-variable {args.plot_variable} chooses what --plot draws; give --plot FILE too")
    if args.plot_variable is None:
        args.plot_variable = "t_sync_s"
    if args.plot:  # everything the plot needs is checked before the work
        from ..io import check_plot_path

        check_plot_path(args.plot)
        plottable = list(RESULT_VARIABLES) + ["status"]
        if args.plot_variable not in plottable:
            raise InputError(f"--plot-variable '{args.plot_variable}' is not a sweep output: "
                             f"{nearest_key(args.plot_variable, plottable)}")
        if len(vary) > 2:
            raise InputError(f"--plot draws 1-D or 2-D sweeps; this one has {len(vary)} dimensions "
                             f"({', '.join(vary)}): leave out --plot or vary at most two inputs")
    table = _shared_table(args)
    # a table in N is checked at the force it ends on and holds (the one that engages the sleeve), as shift does
    checked = base if table is None or table.scaled else {**base, "fork_force_n": float(table.force[-1])}
    ckpt = checkpoint_for(out)
    from ..cluster import cluster_client

    try:
        with cluster_client(args.dask, args.scheduler) as client:
            ds = sweep(base, vary, params=args.params, horizon_s=args.horizon, force_table=table,
                       progress=False if args.no_progress else None, checkpoint=ckpt, restart=args.restart,
                       output=out, notes=lambda m: print(f"synchrosim: {m}", file=sys.stderr), client=client)
    except KeyboardInterrupt:
        print(f"synchrosim: interrupted; finished chunks are kept in {ckpt}: run the same command to resume",
              file=sys.stderr)
        return 130
    from ..status import CONE_STATUS_NAMES as STATUS_NAMES

    counts = np.bincount(ds["status"].values.ravel(), minlength=len(STATUS_NAMES))
    print(f"swept {ds['status'].size} point(s) over {', '.join(vary)}: "
          + ", ".join(f"{int(c)} {n}" for c, n in zip(counts, STATUS_NAMES)) + f" -> {out}")
    if ds.attrs.get("n_invalid"):
        print(f"  invalid points, e.g.: {ds.attrs['invalid_examples']}", file=sys.stderr)
    from ..analyses.design_checks import grid_warnings

    for line in grid_warnings(args.params, checked, vary):
        print(f"warning: {line}", file=sys.stderr)
    if args.plot:
        from ..analyses.plots import plot_sweep

        plot_sweep(ds, args.plot_variable, path=args.plot)
        print(f"plot written to {args.plot}")
    return 0


def _cmd_check(args) -> int:
    from ..analyses.design_checks import checks_to_json, design_checks
    from ..params import load_params

    params = load_params(args.params)
    from ..params.materials import material_and_mu

    mat, mu_given = material_and_mu(args.material, args.mu_cone)   # the checks run at the material's friction
    from ..errors import InputError

    given = [k for k in ("assist_torque_nm", "handover_rpm", "max_shift_time_ms", "assist_file")
             if getattr(args, k) is not None]
    if args.assist is None and given:
        raise InputError(f"--{given[0].replace('_', '-')} goes with --assist motor|engine")
    assist = None
    if args.assist is not None:
        assist = {"source": args.assist, "assist_torque_nm": args.assist_torque_nm,
                  "handover_rpm": args.handover_rpm, "assist_file": args.assist_file,
                  "max_shift_time_s": None if args.max_shift_time_ms is None else args.max_shift_time_ms * 1e-3}
    checks = design_checks(params, fork_force_n=args.fork_force_n, mu_cone=mu_given, delta_rpm=args.delta_rpm,
                           simulate=args.simulate, material=mat, duty_repeat=args.duty_repeat,
                           duty_interval_s=args.duty_interval_s, assist=assist)
    force = params.scenario.fork_force if args.fork_force_n is None else args.fork_force_n
    mu = params.synchronizer.mu_cone if mu_given is None else mu_given
    from ..analyses.design_checks import CHECK_MEANINGS, check_conditions, checks_report, unavailable_checks
    from ..params import plausibility_warnings

    left_out = unavailable_checks(params)
    if mat is not None:
        from ..analyses.design_checks import unavailable_material_checks

        left_out.update(unavailable_material_checks(mat))
    conditions = check_conditions(params, fork_force_n=args.fork_force_n, mu_cone=mu_given,
                                  delta_rpm=args.delta_rpm)
    odd = plausibility_warnings(params)
    if args.json:
        names = list(dict.fromkeys(c.name for c in checks))
        print(json.dumps(checks_to_json(checks, parameter_set=params.name, fork_force_n=force, mu_cone=mu,
                                        unavailable=left_out, conditions=conditions,
                                        meanings={n: CHECK_MEANINGS[n] for n in names if n in CHECK_MEANINGS},
                                        plausibility_warnings=odd), indent=2))
    else:
        print(f"design checks: parameter set {params.name}\n")
        print(checks_report(checks, conditions))
        for name, why in left_out.items():
            print(f"not checked: {name} ({why})")
        for w in odd:
            print(f"warning: {w}")
    failed = any(c.status == "FAIL" for c in checks)
    return 1 if (args.strict and failed) else 0


def _cmd_reproduce(args) -> int:
    import os
    from pathlib import Path

    from ..analyses.thesis_report import reproduce
    from ..errors import InputError

    out = Path(args.out)
    for p in (out, *out.parents):  # the report is a folder: no file may stand at it or above it
        if os.path.lexists(p):
            if not p.is_dir():
                where = "" if p == out else f" ('{p}' is a file)"
                raise InputError(f"--out '{args.out}'{where}: reproduce writes a folder (index.html, figures/, "
                                 f"data/), and a file stands there: give a folder name")
            break
    summary = reproduce(args.out, params=args.params, progress=lambda m: print(m, file=sys.stderr))
    print(f"report written to {args.out}/index.html in {summary['elapsed_s']:.1f} s")
    f54 = summary["fig5_4"]
    print(f"  Fig. 5-4: t_sync = {f54['t_sync_s'] * 1e3:.4f} ms (thesis: around 34 ms)")
    cs = summary["case_study"]
    print(f"  case study: upshift {cs['upshift']['t_sync_s'] * 1e3:.2f} ms, min force "
          f"{cs['upshift']['min_engagement_force_n']:.0f} N; downshift {cs['downshift']['t_sync_s'] * 1e3:.2f} ms, "
          f"min force {cs['downshift']['min_engagement_force_n']:.0f} N")
    return 0


def _cmd_params(args) -> int:
    from ..params import builtin_sets
    from ..params.describe import describe

    if args.list:
        print("\n".join(builtin_sets()))
        return 0
    print(describe(args.name))
    from ..params import plausibility_warnings

    if (args.name or "antonini2016") != "antonini2016_lathe":
        from ..params.sets import parameter_set_kind

        if parameter_set_kind(args.name) == "shift":    # shift sets only
            for w in plausibility_warnings(args.name):
                print(f"warning: {w}")
    return 0


def _cmd_serve(args) -> int:
    from ..app.server import serve

    return serve(port=args.port, address=args.address, params=args.params)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return EXIT_USAGE
    from ..errors import SynchrosimError

    try:
        return args.func(args)
    except SynchrosimError as e:
        msg = str(e)
        if args.command in ("shift", "sweep", "check", "batch", "engage", "duty"):
            msg = _with_option(msg)
        print(f"synchrosim: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("synchrosim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
