"""``synchrosim rig``: identify the spindle, validate the engagement model, make synthetic records.

Registered by :func:`synchrosim.cli.main.build_parser` through
:func:`add_rig_parser`. Only argparse is imported here at start-up; numpy,
scipy and matplotlib load inside the command that runs.
"""

from __future__ import annotations

import json
import sys

__all__ = ["add_rig_parser"]

_RECORD_HELP = ("MAT file in the thesis's layout (matrix 'data' = [time force angle omega], sensor speed "
                "[rad/s]) or CSV with columns time_s [s], force_n [N], omega_rad_s [rad/s] (spindle) and "
                "optionally angle_rad [rad]")


def _add_geometry(p):
    p.add_argument("--sensor-ratio", type=float, metavar="R",
                   help="rotary-sensor to spindle diameter ratio the sensor's speed is multiplied by [-] "
                        "(default 0.3429, Appendix A; MAT files and CSV column sensor_omega_rad_s)")
    p.add_argument("--spindle-diameter", type=float, metavar="M",
                   help="diameter the string is wound on: input torque = force x diameter / 2 [m] "
                        "(default 0.16002, Appendix A)")


def add_rig_parser(subparsers) -> None:
    """Add ``rig identify``, ``rig engage`` and ``rig synth`` to the ``synchrosim`` command line."""
    rig = subparsers.add_parser(
        "rig", help="test-rig workflow: identify J, D, tau_C; validate the engagement model (Sections 2-4)",
        description="The lathe test rig of the thesis (Sections 2-4, Appendices A-B): identify the spindle's "
                    "inertia, drag and Coulomb torque from string-pull runs (Eq. 9, Table 1), validate the "
                    "synchronizer engagement model on a braking run (Figs. 4-1 to 4-4), and make synthetic "
                    "records to try it on.")
    sub = rig.add_subparsers(dest="rig_command", metavar="RIG_COMMAND", parser_class=type(rig))
    rig.set_defaults(func=_cmd_rig_help, rig_parser=rig)

    p = sub.add_parser(
        "identify", help="fit J, D and tau_C of Eq. (9) to string-pull runs",
        description="Fit the spindle's inertia J [kg m^2], linear drag D [N m s = kg m^2/s] and Coulomb torque "
                    "tau_C [N m] of Eq. (9) to each run by least squares on the simulated response driven by the "
                    "measured torque (no initial guess needed), with standard errors and 95 % intervals; "
                    "several runs are summarized as Table 1 (mean +- 95 % CI across runs).")
    p.add_argument("runs", nargs="+", metavar="RUN", help=_RECORD_HELP)
    _add_geometry(p)
    p.add_argument("--initial", nargs=3, type=float, metavar=("J", "D", "TAU_C"),
                   help="start of the fit: inertia [kg m^2], drag [N m s], Coulomb torque [N m] "
                        "(default: derived from the data)")
    p.add_argument("--covariance", choices=("propagated", "white"), default="propagated",
                   help="standard errors: 'propagated' (speed noise plus the force-sensor noise driving the "
                        "model; default) or 'white' (s^2 (J^T J)^-1)")
    p.add_argument("--interpolation", choices=("fourth-order", "linear"), default="fourth-order",
                   help="input torque between samples: 'fourth-order' (default; the samples corrected by a twelfth of "
                        "their second difference) or 'linear' (Appendix A's interp1)")
    p.add_argument("--plot", metavar="DIR", help="write each run's fit (as Fig. 3-2) and the runs summary into DIR")
    p.add_argument("--json", action="store_true",
                   help='print {"runs": [...], "summary": {...}} as JSON (SI units in the key names); a run that '
                        'cannot be identified has "success": false, its reason in "message" and null estimates, '
                        'and the exit status is 2')
    p.set_defaults(func=_cmd_identify)

    p = sub.add_parser(
        "engage", help="simulate a synchronizer braking the spindle and compare with the measured speed",
        description="Drive the lathe engagement model J w' = -tau_s(F) - tau_f(F) - D w - tau_C (Eqs. 4 and 8, "
                    "Table 2 geometry; SEED_NOTES 3) with the measured fork force [N] and compare with the "
                    "measured spindle speed [rad/s]: synchronization times from the force onset [s], their "
                    "error [%], the RMS speed error [rad/s], and the effect of leaving out the fork torque [%].")
    p.add_argument("run", metavar="RUN", help=_RECORD_HELP + "; the fork force in the force column")
    p.add_argument("--synchronizer", required=True, choices=("1", "2"), help="Table 2 synchronizer")
    p.add_argument("--config", required=True, metavar="low|high|FILE",
                   help="spindle parameters: Table 1 'low' (gearbox disengaged) or 'high' (engaged), or a file: "
                        "the JSON of 'rig identify --json' or a TOML with inertia [kg*m^2], viscous_drag "
                        "[N*m*s], coulomb_torque [N*m]")
    p.add_argument("--sensor-ratio", type=float, metavar="R",
                   help="rotary-sensor to spindle diameter ratio [-] (default 0.3429, Appendix A)")
    p.add_argument("--plot", metavar="FILE.png", help="write the speeds and the fork force (as Figs. 4-1 to 4-4)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON (units in the key names)")
    p.set_defaults(func=_cmd_engage)

    p = sub.add_parser(
        "synth", help="write SYNTHETIC rig records (MAT and CSV) with known parameters",
        description="Write synthetic records, labelled synthetic in their names, contents and metadata: "
                    "string pulls for identification or synchronizer engagements, sampled like a LabPro "
                    "(50 Hz), with force and speed noise and quantization, hand-pulled force profiles and "
                    "Coulomb sticking. The true parameters are stored in each file and printed.")
    p.add_argument("kind", choices=("pull", "engagement"), help="string pull (identification) or engagement")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--config", default="low", choices=("low", "high"), help="Table 1 spindle (default low)")
    p.add_argument("--synchronizer", default="1", choices=("1", "2"), help="Table 2 synchronizer (engagement)")
    p.add_argument("--runs", type=int, default=1, metavar="N", help="number of records (default 1)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed of the first record (default 0)")
    p.add_argument("--format", choices=("mat", "csv", "both"), default="both", help="file format (default both)")
    p.add_argument("--sample-rate", type=float, metavar="HZ", help="sampling rate [Hz] (default 50)")
    p.add_argument("--force-noise", type=float, metavar="N", help="force-sensor noise, standard deviation [N] "
                                                                   "(default 0.15)")
    p.add_argument("--speed-noise", type=float, metavar="RAD_S",
                   help="spindle-speed noise, standard deviation [rad/s] (default 0.05)")
    p.add_argument("--peak-force", type=float, metavar="N", help="plateau force of the pull or the fork [N]")
    p.add_argument("--omega0", type=float, metavar="RAD_S",
                   help="spindle speed when the fork engages [rad/s] (engagement; default 30)")
    p.add_argument("--json", action="store_true", help="print the files written and the true parameters as JSON")
    p.set_defaults(func=_cmd_synth)


def _cmd_rig_help(args) -> int:
    args.rig_parser.print_help()
    return 2


def _check_options(args):
    from pathlib import Path

    from ..errors import InputError
    from .records import check_spindle_diameter, check_sensor_ratio

    if getattr(args, "sensor_ratio", None) is not None:
        check_sensor_ratio(args.sensor_ratio, "--sensor-ratio")
    if getattr(args, "spindle_diameter", None) is not None:
        check_spindle_diameter(args.spindle_diameter, "--spindle-diameter")
    if args.rig_command == "identify" and args.plot and Path(args.plot).exists() and not Path(args.plot).is_dir():
        raise InputError(f"--plot '{args.plot}' is a file; give a folder for the plots (it is created if missing)")


def _cmd_identify(args) -> int:
    from pathlib import Path

    from ._checks import check_scalar
    from .identification import identify_runs
    from .records import load_record

    _check_options(args)
    initial = None
    if args.initial is not None:
        names = (("J", "kg m^2"), ("D", "N m s"), ("TAU_C", "N m"))
        initial = [check_scalar(f"--initial {n}", v, lo=0.0, lo_open=True, unit=u)
                   for (n, u), v in zip(names, args.initial)]
    records = [load_record(r, sensor_ratio=args.sensor_ratio, spindle_diameter=args.spindle_diameter)
               for r in args.runs]
    summary = identify_runs(records, initial=initial, covariance=args.covariance, interpolation=args.interpolation)
    plots = []
    if args.plot:
        out = Path(args.plot)
        used = set()
        for fit in summary.runs:
            src = Path(fit.record.source)
            name = f"{src.stem}_fit.png"
            if name in used:                      # run.csv and run.mat: keep both plots
                name = f"{src.stem}_{src.suffix.lstrip('.')}_fit.png"
            used.add(name)
            path = out / name
            fit.plot(path=path)
            plots.append(str(path))
        if summary.n_runs > 1:
            path = out / "runs_summary.png"
            summary.plot(path=path)
            plots.append(str(path))
    if args.json:
        print(json.dumps(summary.to_dict(), indent=2))
    else:
        for fit in summary.runs:
            print(fit.summary())
        if summary.n_runs > 1:
            print()
            print(summary.summary())
        if any(f.record.synthetic for f in summary.runs):
            print("\nnote: SYNTHETIC record(s): generated by synchrosim, not measured data")
        for p in plots:
            print(f"plot written to {p}")
    # a run that could not be identified is an error (exit 2) after the others are reported
    bad = [f for f in summary.runs if not f.success]
    for f in bad:
        print(f"synchrosim: error: record '{f.record.source}' could not be identified: {f.message}", file=sys.stderr)
    return 2 if bad else 0


def _cmd_engage(args) -> int:
    from .engage import validate_engagement
    from .records import load_record

    _check_options(args)
    if args.plot:
        from ..io import check_plot_path

        check_plot_path(args.plot)
    record = load_record(args.run, sensor_ratio=args.sensor_ratio)
    result = validate_engagement(record, synchronizer=int(args.synchronizer), config=args.config)
    from ..cli.common import emit_result

    emit_result(result, args, notes=["note: SYNTHETIC record: generated by synchrosim, not measured data"]
                if record.synthetic else ())
    return 0


def _cmd_synth(args) -> int:
    from pathlib import Path

    from ._checks import check_scalar
    from .records import write_record
    from .synthetic import synth_engagement, synth_pull, synthetic_file_name

    check_scalar("--runs", args.runs, lo=1, hi=10000, integer=True)
    kw = {}
    if args.sample_rate is not None:
        kw["sample_rate_hz"] = check_scalar("--sample-rate", args.sample_rate, lo=1.0, hi=1e5, unit="Hz")
    if args.force_noise is not None:
        kw["force_noise_n"] = check_scalar("--force-noise", args.force_noise, lo=0.0, unit="N")
    if args.speed_noise is not None:
        kw["speed_noise_rad_s"] = check_scalar("--speed-noise", args.speed_noise, lo=0.0, unit="rad/s")
    if args.peak_force is not None:
        kw["peak_force_n"] = check_scalar("--peak-force", args.peak_force, lo=0.0, lo_open=True, unit="N")
    if args.omega0 is not None:
        if args.kind != "engagement":
            from ..errors import InputError

            raise InputError("--omega0 applies to engagement records only")
        kw["omega0_rad_s"] = check_scalar("--omega0", args.omega0, lo=0.0, lo_open=True, unit="rad/s")
    out = Path(args.out)
    formats = ("mat", "csv") if args.format == "both" else (args.format,)
    written = []
    for i in range(args.runs):
        seed = args.seed + i
        if args.kind == "pull":
            rec = synth_pull(args.config, seed=seed, **kw)
            sync = None
        else:
            rec = synth_engagement(args.config, int(args.synchronizer), seed=seed, **kw)
            sync = args.synchronizer
        files = []
        for fmt in formats:
            path = out / synthetic_file_name(args.kind, args.config, i, args.seed, fmt, sync)
            write_record(rec, path)
            files.append(str(path))
        written.append({"files": files, "seed": seed, "truth": rec.metadata["truth"], "synthetic": True})
    if args.json:
        print(json.dumps({"synthetic": True, "kind": args.kind, "records": written}, indent=2))
    else:
        truth = written[0]["truth"]
        print(f"wrote {args.runs} SYNTHETIC {args.kind} record(s) ({', '.join(formats)}) to {out}/ "
              f"(generated by synchrosim, not measured data)")
        print(f"  true parameters: J = {truth['inertia_kg_m2']:g} kg m^2, D = {truth['viscous_drag_n_m_s']:g} "
              f"N m s, tau_C = {truth['coulomb_torque_n_m']:g} N m (Table 1, '{args.config}')")
        for w in written:
            extra = (f"  t_sync = {w['truth']['t_sync_s']:.4f} s from the start of the record"
                     if "t_sync_s" in w["truth"] else "")
            print(f"  {', '.join(w['files'])}{extra}")
    return 0
