"""``synchrosim assist-map``: the synchronizer's work after speed control, over the source's torque and the
handover residual. Only argparse at import; the work loads numpy, numba and xarray when it runs."""

from __future__ import annotations

import json

__all__ = ["add_assist_parser"]


def add_assist_parser(sub) -> None:
    p = sub.add_parser("assist-map", help="the clutchless shift: synchronizer time and specific power over "
                                          "(motor torque, handover residual)",
                       description="One shift of a clutchless transmission: the motor (or the engine) matches the "
                                   "speed until the handover residual, then the synchronizer closes it "
                                   "(docs/assist.md). Solves a grid of the source's torque limit and the residual "
                                   "in one batch; writes NetCDF (.nc) or CSV, and a figure.")
    p.add_argument("--from", dest="shift_from", type=int, default=1, metavar="G", help="gear shifted from (default 1)")
    p.add_argument("--to", dest="shift_to", type=int, default=2, metavar="G", help="gear shifted to (default 2)")
    p.add_argument("--engine-rpm", type=float, metavar="RPM",
                   help="engine speed at the start [rpm] (default: the design's up- or downshift speed)")
    p.add_argument("--force", type=float, dest="fork_force_n", metavar="N", help="fork force [N] (default: the set's)")
    p.add_argument("--assist", choices=("motor", "engine"), default="motor", help="the torque source (default motor)")
    p.add_argument("--torque-nm", default="25:300:12", metavar="START:STOP:COUNT",
                   help="torque limits [N m, engine shaft] (default 25:300:12; or a,b,c)")
    p.add_argument("--handover-rpm", default="20:500:13", metavar="START:STOP:COUNT",
                   help="residuals at the handover [rpm] (default 20:500:13; or a,b,c)")
    p.add_argument("--controller", choices=("pi", "time_optimal"), help="the speed controller (default pi)")
    p.add_argument("--assist-in-sync", action="store_true", help="the source keeps acting during synchronization")
    p.add_argument("--assist-file", metavar="FILE", help="TOML over the built-in speed-control values")
    p.add_argument("--params", metavar="FILE", help="parameter file (TOML) or built-in set name")
    p.add_argument("-o", "--output", metavar="MAP.nc", help="write the map: NetCDF (.nc) or CSV")
    p.add_argument("--plot", metavar="FILE.png", help="write the figure")
    p.add_argument("--json", action="store_true", help="print the map's summary as JSON")
    p.add_argument("--max-shift-time-ms", type=float, metavar="MS",
                   help="instead of a map: for every shift of the gearbox (the check's start speeds, the whole speed "
                        "change), the smallest torque limit that meets this whole-shift time with the "
                        "synchronizer's specific power within the design limit (--handover-rpm one value)")
    p.set_defaults(func=_cmd_assist_map)


def _cmd_assist_map(args) -> int:
    import numpy as np

    from ..analyses.assist_map import assist_map, plot_assist_map, write_assist_map
    from ..analyses.sweep import parse_range
    from ..io import check_output_path, check_plot_path

    if args.plot:
        check_plot_path(args.plot)
    if args.output:
        check_output_path(args.output, "map.nc")
    opts = {k: getattr(args, k) for k in ("controller", "assist_file") if getattr(args, k) is not None}
    if args.assist_in_sync:
        opts["assist_in_sync"] = True
    if args.max_shift_time_ms is not None:
        return _minimum_torques(args, opts)
    ds = assist_map(args.shift_from, args.shift_to, torques_nm=parse_range(args.torque_nm, "--torque-nm"),
                    handover_rpms=parse_range(args.handover_rpm, "--handover-rpm"), engine_rpm=args.engine_rpm,
                    fork_force_n=args.fork_force_n, assist=args.assist, params=args.params, **opts)
    if args.output:
        write_assist_map(ds, args.output)
    if args.plot:
        plot_assist_map(ds, args.plot)
    sp = ds["specific_power_w_mm2"].values
    t = ds["t_sync_s"].values
    ok = np.isfinite(sp)
    summary = {**{k: v for k, v in ds.attrs.items() if k != "description"},
               "points": int(sp.size), "synced": int((ds["status"].values == "synced").sum()),
               "t_sync_ms_range": [float(np.nanmin(t) * 1e3), float(np.nanmax(t) * 1e3)] if ok.any() else None,
               "specific_power_w_mm2_range": [float(np.nanmin(sp)), float(np.nanmax(sp))] if ok.any() else None,
               "output": args.output, "plot": args.plot}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"assist map {summary['shift']} from {summary['engine_rpm']:.0f} rpm, {summary['fork_force_n']:g} N, "
              f"{args.assist}: {summary['synced']} of {summary['points']} points synchronize")
        if ok.any():
            print(f"  synchronizer time {summary['t_sync_ms_range'][0]:.2f}-{summary['t_sync_ms_range'][1]:.2f} ms, "
                  f"specific power {summary['specific_power_w_mm2_range'][0]:.3g}-"
                  f"{summary['specific_power_w_mm2_range'][1]:.3g} W/mm^2 "
                  f"(limit {summary['specific_power_max_w_mm2']:g})")
        for label, path in (("map", args.output), ("plot", args.plot)):
            if path:
                print(f"{label} written to {path}")
    return 0


def _minimum_torques(args, opts) -> int:
    from ..analyses.assist_map import minimum_assist_torques
    from ..analyses.sweep import parse_range
    from ..errors import InputError

    t = args.max_shift_time_ms
    if not (t > 0.0 and t <= 1e5):
        raise InputError(f"--max-shift-time-ms = {t:g} ms is outside the allowed range (0, 100000] ms")
    hand = parse_range(args.handover_rpm, "--handover-rpm") if args.handover_rpm != "20:500:13" else [100.0]
    if len(hand) != 1:
        raise InputError("--max-shift-time-ms takes one --handover-rpm value (e.g. --handover-rpm 100)")
    if args.output or args.plot:
        raise InputError("--max-shift-time-ms prints a table (and --json): -o and --plot are the map's")
    rows = minimum_assist_torques(args.params, max_shift_time_s=t * 1e-3, handover_rpm=float(hand[0]),
                                  assist=args.assist, fork_force_n=args.fork_force_n, **opts)
    if args.json:
        print(json.dumps({"max_shift_time_ms": t, "handover_rpm": float(hand[0]), "assist": args.assist,
                          "shifts": rows}, indent=2))
        return 0
    print(f"smallest {args.assist} torque for a whole shift of at most {t:g} ms (handover at {hand[0]:g} rpm):")
    for r in rows:
        if r["min_torque_nm"] is None:
            print(f"  {r['shift']:>5}  from {r['engine_rpm']:5.0f} rpm   none up to 2000 N m")
        else:
            print(f"  {r['shift']:>5}  from {r['engine_rpm']:5.0f} rpm   {r['min_torque_nm']:7.1f} N m   shift "
                  f"{r['t_total_s'] * 1e3:5.0f} ms, synchronizer {r['t_sync_s'] * 1e3:6.2f} ms at "
                  f"{r['specific_power_w_mm2']:.3g} W/mm^2")
    return 0
