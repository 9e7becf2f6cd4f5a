"""The clutchless shift's design questions (issue 13): how much speed control and how much synchronizer
each shift needs.

- :func:`assist_map`: the synchronizer's time, friction energy and specific power over a grid of the
  source's torque limit and the residual at the handover, for one shift, in one batched solve (an
  xarray Dataset; NetCDF and a figure).
- :func:`minimum_assist_torque`: the smallest torque limit with which a shift meets a whole-shift time
  and keeps the synchronizer's specific power within the design limit.
(:func:`synchrosim.analyses.design_checks.assist_checks` judges every shift of the gearbox with them.)
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model import RPM

__all__ = ["assist_map", "solve_assisted_rows", "minimum_assist_torque", "minimum_assist_torques", "plot_assist_map",
           "write_assist_map",
           "default_torque", "default_handover"]

#: The map's result variables and their units.
MAP_VARIABLES = {"t_speed_match_s": "s", "t_sync_s": "s", "t_total_s": "s", "residual_rpm_at_handover": "rpm",
                 "cone_friction_energy_j": "J", "energy_dissipated_j": "J", "specific_power_w_mm2": "W/mm^2",
                 "assist_energy_j": "J"}


def solve_assisted_rows(params, shift_from, shift_to, engine_rpm, fork_force_n, torques_nm, handover_rpms, *,
                        assist="motor", mu_cone=None, delta_rpm=None, assist_file=None, controller=None,
                        assist_in_sync=None, horizon_s=10.0) -> dict:
    """Assisted shifts, one per row of the equal-length (or scalar) ``torques_nm`` [N m, engine shaft] and
    ``handover_rpms`` [rpm] (and per row ``engine_rpm``, ``fork_force_n``, ``shift_from``/``shift_to`` if
    arrays), solved in one call of the batched event solver. Returns {name: array} of
    :data:`MAP_VARIABLES` and ``status`` (names)."""
    from ..api import load_params
    from ..assist import assist_parameters, full_speed_change_rpm
    from ..model import shift_coefficients
    from ..params.assist_set import SOURCES, load_assist
    from ..solvers import generic

    if assist not in SOURCES:
        raise InputError(f"assist = {assist!r}; choose one of: {', '.join(SOURCES)}")
    params = load_params(params)
    values = load_assist(assist_file)
    arrays = np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in
                                   (shift_from, shift_to, engine_rpm, fork_force_n, torques_nm, handover_rpms)])
    a, b, rpm, force, tq, hand = (x.ravel() for x in arrays)
    for name, v, lo, hi, unit in (("assist_torque_nm", tq, 0.0, 1e5, "N m"), ("handover_rpm", hand, 0.0, 1e5, "rpm"),
                                  ("fork_force_n", force, 0.0, 1e5, "N")):
        bad = ~((v >= lo) & (v <= hi))
        if bad.any():
            raise InputError(f"{name} = {v[bad][0]:g} {unit} is outside the allowed range [{lo:g}, {hi:g}] {unit}")
    if np.any(hand == 0.0):
        raise InputError("handover_rpm = 0 rpm never hands over (the residual only reaches 0 by crossing it): give "
                         "a residual > 0 rpm")
    n = a.size
    syn = params.synchronizer
    mu = np.full(n, syn.mu_cone if mu_cone is None else float(mu_cone))
    if delta_rpm is None:
        delta = np.array([full_speed_change_rpm(params, int(x), int(y), r) for x, y, r in zip(a, b, rpm)])
    else:
        delta = np.full(n, float(delta_rpm))
    c = shift_coefficients(params, a.astype(int), b.astype(int), rpm * RPM, delta * RPM, mu,
                           np.full(n, syn.cone_diameter), np.full(n, syn.n_cones))
    area = syn.area()
    model, P, _ = assist_parameters(params, c, mu, assist, values, torque_max=tq, handover_rpm=hand,
                                    controller=controller, assist_in_sync=assist_in_sync,
                                    area=math.nan if area is None else area)
    run = generic.solve(model, P, (np.zeros((n, 1)), force.reshape(-1, 1)), horizon_s, log_size=8)
    names = model.event_names
    log_k, log_t = run._log[0], run._log[1]
    hand_k = [names.index("handover"), names.index("handover_at_time")]
    is_hand = np.isin(log_k, hand_k)
    t_h = np.where(is_hand.any(axis=1), np.where(is_hand, log_t, np.inf).min(axis=1), np.nan)
    synced = run.status == "synced"
    t_end = run.t_end
    t_sync = np.where(synced, t_end - t_h, np.nan)
    tl = values["timeline"]
    fin = run.final
    e_dis = fin["cone_friction_energy"] + fin["fork_loss_energy"]
    with np.errstate(divide="ignore", invalid="ignore"):
        sp = np.where(synced & (t_sync > 0), e_dis / ((area or np.nan) * 1e6 * t_sync), np.nan)
    return {"status": np.asarray(run.status), "t_speed_match_s": t_h, "t_sync_s": t_sync,
            "t_total_s": np.where(synced, t_end + tl["ramp_down"] + tl["ramp_up"], np.nan),
            "residual_rpm_at_handover": np.abs(fin["handover_gap_state"]) * np.asarray(c.ratio_to) / RPM,
            "cone_friction_energy_j": np.where(synced, fin["cone_friction_energy"], np.nan),
            "energy_dissipated_j": np.where(synced, e_dis, np.nan), "specific_power_w_mm2": sp,
            "assist_energy_j": fin["assist_energy"]}


def assist_map(shift_from=1, shift_to=2, *, torques_nm=None, handover_rpms=None, engine_rpm=None, fork_force_n=None,
               assist="motor", params=None, **options):
    """The synchronizer's time, energies and specific power over (the source's torque limit [N m, engine
    shaft], the handover residual [rpm]) for one shift (:func:`solve_assisted_rows`'s ``options``); an
    xarray Dataset with dimensions ``assist_torque_nm`` and ``handover_rpm``. Defaults: 25-300 N m
    (12 values), 20-500 rpm (13 values); the shift's engine speed the design's (upshifts from
    ``design.upshift_engine_speed``, downshifts from its downshift speed) and the scenario's force."""
    import xarray as xr

    from ..api import load_params

    params = load_params(params)
    if engine_rpm is None:
        from .conditions import design_start

        engine_rpm = design_start(params, shift_from, shift_to) / RPM
    force = params.scenario.fork_force if fork_force_n is None else float(fork_force_n)
    tq = np.linspace(25.0, 300.0, 12) if torques_nm is None else np.asarray(torques_nm, dtype=float).ravel()
    hand = np.linspace(20.0, 500.0, 13) if handover_rpms is None else np.asarray(handover_rpms, dtype=float).ravel()
    for name, v, lo, hi in (("assist_torque_nm", tq, 0.0, 1e5), ("handover_rpm", hand, 0.0, 1e5)):
        if v.size == 0 or not np.all((v > lo) & (v <= hi)):
            bad = v[~((v > lo) & (v <= hi))][0] if v.size else None
            raise InputError(f"{name} = {bad:g} is outside the allowed range ({lo:g}, {hi:g}]" if v.size
                             else f"{name}: no values")
    T, H = np.meshgrid(tq, hand, indexing="ij")
    res = solve_assisted_rows(params, shift_from, shift_to, engine_rpm, force, T.ravel(), H.ravel(), assist=assist,
                              **options)
    shape = T.shape
    data = {k: (("assist_torque_nm", "handover_rpm"), np.asarray(v).reshape(shape), {"units": MAP_VARIABLES[k]})
            for k, v in res.items() if k in MAP_VARIABLES}
    data["status"] = (("assist_torque_nm", "handover_rpm"), np.asarray(res["status"]).astype(str).reshape(shape))
    ds = xr.Dataset(data, coords={"assist_torque_nm": ("assist_torque_nm", tq, {"units": "N*m"}),
                                  "handover_rpm": ("handover_rpm", hand, {"units": "rpm"})})
    ds.attrs.update(shift=f"{shift_from}->{shift_to}", engine_rpm=float(engine_rpm), fork_force_n=float(force),
                    assist=assist, parameter_set=params.name,
                    specific_power_max_w_mm2=params.design.specific_power_max,
                    specific_power_literature_high_w_mm2=params.design.specific_power_literature_high,
                    description="synchrosim assist map: the synchronizer's work after speed control "
                                "(models/assist.py)")
    return ds


def write_assist_map(ds, path) -> None:
    """The map as NetCDF (``.nc``) or CSV, written atomically."""
    from ..io import atomic_path, atomic_to_csv, check_output_path

    path = check_output_path(path, "map.nc")
    if path.suffix == ".nc":
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
    else:
        atomic_to_csv(ds.to_dataframe().reset_index(), path)


def plot_assist_map(ds, path=None):
    """Two panels over (torque limit, handover residual): the synchronizer's time [ms] and its specific
    power [W/mm^2], the design limit drawn; returns the figure (written atomically with ``path``)."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    x, y = ds["handover_rpm"].values, ds["assist_torque_nm"].values
    for ax, var, scale, label in ((ax1, "t_sync_s", 1e3, "synchronizer time [ms]"),
                                  (ax2, "specific_power_w_mm2", 1.0, "specific power E_dis/(A t_sync) [W/mm^2]")):
        z = ds[var].values * scale
        m = ax.pcolormesh(x, y, z, shading="auto", cmap="viridis")
        fig.colorbar(m, ax=ax, label=label)
        ax.set_xlabel("residual at handover [rpm]")
        ax.set_ylabel(f"{ds.attrs.get('assist', 'motor')} torque limit [N m]")
        if var == "specific_power_w_mm2" and np.isfinite(z).any():
            lim = ds.attrs["specific_power_max_w_mm2"]
            if np.nanmin(z) < lim < np.nanmax(z):
                cs = ax.contour(x, y, z, levels=[lim], colors="w", linewidths=1.2)
                ax.clabel(cs, fmt=f"limit {lim:g}", fontsize=8)
    fig.suptitle(f"Clutchless shift {ds.attrs['shift']} from {ds.attrs['engine_rpm']:.0f} rpm, "
                 f"{ds.attrs['fork_force_n']:g} N: the synchronizer after speed control", fontsize=10)
    if path is not None:
        from ..io import atomic_savefig

        atomic_savefig(fig, path)
        plt.close(fig)
    return fig


def minimum_assist_torque(params, shift_from, shift_to, engine_rpm, fork_force_n, *, max_shift_time_s,
                          handover_rpm=100.0, assist="motor", torque_max_nm=2000.0, rel_tol=1e-3, **options):
    """The smallest torque limit [N m, engine shaft] with which the shift synchronizes, its whole time
    (ramps, speed matching, synchronization) is at most ``max_shift_time_s`` and the synchronizer's specific
    power at most ``design.specific_power_max``; None if even ``torque_max_nm`` does not. A grid of 32
    torques in one batch, then bisection to ``rel_tol``. Returns (torque, the row's results)."""
    from ..api import load_params

    params = load_params(params)
    sp_max = params.design.specific_power_max

    def ok(res):
        return ((res["status"] == "synced") & (res["t_total_s"] <= max_shift_time_s)
                & ~(res["specific_power_w_mm2"] > sp_max))

    grid = np.geomspace(1.0, torque_max_nm, 32)
    res = solve_assisted_rows(params, shift_from, shift_to, engine_rpm, fork_force_n, grid, handover_rpm,
                              assist=assist, **options)
    good = ok(res)
    if not good.any():
        return None, None
    k = int(np.argmax(good))
    hi = grid[k]
    lo = grid[k - 1] if k > 0 else 0.0
    best = {key: v[k] for key, v in res.items()}
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        one = solve_assisted_rows(params, shift_from, shift_to, engine_rpm, fork_force_n, mid, handover_rpm,
                                  assist=assist, **options)
        if ok(one)[0]:
            hi, best = mid, {key: v[0] for key, v in one.items()}
        else:
            lo = mid
    return float(hi), best


def minimum_assist_torques(params=None, *, max_shift_time_s, handover_rpm=100.0, assist="motor", fork_force_n=None,
                           shifts=None, **options) -> list:
    """For every shift of the gearbox (the check's shifts and start speeds: upshifts from
    ``design.upshift_engine_speed``, downshifts from its downshift speed, over the whole speed change) the
    smallest torque limit of :func:`minimum_assist_torque`. Rows: ``shift``, ``engine_rpm``,
    ``min_torque_nm`` (None where no torque up to 2000 N m will do) and that row's results."""
    from ..api import load_params
    from .conditions import design_start, gearbox_shifts

    params = load_params(params)
    force = params.scenario.fork_force if fork_force_n is None else float(fork_force_n)
    out = []
    for a, b in (gearbox_shifts(params) if shifts is None else shifts):
        w = design_start(params, a, b)
        tq, row = minimum_assist_torque(params, a, b, w / RPM, force, max_shift_time_s=max_shift_time_s,
                                        handover_rpm=handover_rpm, assist=assist, **options)
        out.append({"shift": f"{a}->{b}", "engine_rpm": w / RPM, "min_torque_nm": tq,
                    **({k: (float(v) if k != "status" else str(v)) for k, v in row.items()} if row else {})})
    return out


def default_torque(assist, assist_file):
    from ..params.assist_set import load_assist

    return load_assist(assist_file)[assist]["torque_max"]


def default_handover(assist_file):
    from ..params.assist_set import load_assist

    return load_assist(assist_file)["controller"]["handover_rpm"] / RPM
