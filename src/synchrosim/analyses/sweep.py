"""Parameter sweeps over any scenario, synchronizer or vehicle parameter.

A sweep varies some inputs over a grid of any dimension and solves every grid
point with the exact batch solver. Scenario inputs (the batch columns) are
vectorized; a synchronizer or vehicle parameter makes one batch per value.
Results are an :class:`xarray.Dataset` with the varied inputs as coordinates.

Long sweeps run in chunks with a progress bar. With a checkpoint folder every
finished chunk is saved, so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import shutil
from pathlib import Path

import numpy as np

from ..api import INPUT_COLUMNS, _defaults, solve_arrays
from ..errors import InputError, ParameterError, check_scalar, nearest_key
from ..params import ParameterSet, load_params
from ..params import schema
from ..params.sets import _check_range
from ..params.units import _factor

__all__ = ["sweep", "parse_range", "sweep_to_frame", "write_sweep", "RESULT_VARIABLES", "UNITS"]

#: Units of the batch columns when swept.
UNITS = {"shift_from": "", "shift_to": "", "engine_rpm": "rpm", "delta_rpm": "rpm", "fork_force_n": "N",
         "mu_cone": "", "cone_diameter_mm": "mm", "n_cones": ""}

#: Result variables of a sweep and their units.
RESULT_VARIABLES = {
    "t_sync_s": "s", "omega_gear_end_rad_s": "rad/s", "omega_hub_end_rad_s": "rad/s",
    "energy_dissipated_j": "J", "cone_friction_energy_j": "J", "fork_loss_energy_j": "J",
    "specific_power_w_mm2": "W/mm^2", "cone_specific_power_w_mm2": "W/mm^2",
    "engine_drag_energy_j": "J", "car_drag_energy_j": "J", "t_end_s": "s", "engine_rpm_end": "rpm",
}

_PARAM_SECTIONS = ("synchronizer", "vehicle")
_CHUNK = 262_144


def parse_range(text: str, name: str = "value"):
    """Parse ``start:stop:count`` (inclusive, linear) or ``a,b,c`` into an array.

    >>> parse_range("0:3000:7").tolist()
    [0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0]
    >>> parse_range("1,2,4").tolist()
    [1.0, 2.0, 4.0]
    """
    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        else:
            values = np.array([float(v) for v in text.split(",") if v.strip() != ""])
    except ValueError:
        raise InputError(f"{name} = '{text}': expected start:stop:count (e.g. 0:3000:7) or a,b,c") from None
    if ":" in text:
        if count < 1:
            raise InputError(f"{name} = '{text}': the count must be >= 1")
        return np.linspace(start, stop, count)
    if values.size == 0:
        raise InputError(f"{name} = '{text}': no values")
    return values


#: Synchronizer keys that are also batch columns: sweeping them sweeps the column.
_COLUMN_ALIASES = {"mu_cone": "mu_cone", "cone_diameter": "cone_diameter_mm", "n_cones": "n_cones"}


def _resolve(name: str):
    """Return ('column', column name) or ('param', section, key, field) for a varied input."""
    if name in INPUT_COLUMNS:
        return ("column", name)
    key = name.split(".", 1)[1] if name.startswith("synchronizer.") else name
    if key in _COLUMN_ALIASES:
        return ("column", _COLUMN_ALIASES[key])
    if "." in name:
        section, key = name.split(".", 1)
        if section in _PARAM_SECTIONS and key in schema.SECTIONS[section]:
            return ("param", section, key, schema.SECTIONS[section][key])
    else:
        for section in _PARAM_SECTIONS:
            if name in schema.SECTIONS[section]:
                return ("param", section, name, schema.SECTIONS[section][name])
    valid = sorted(set(INPUT_COLUMNS) | {k for s in _PARAM_SECTIONS for k in schema.SECTIONS[s]})
    raise InputError(f"cannot vary '{name}': {nearest_key(name.split('.')[-1], valid)}")


_PHYSICAL_CAR = ("mass", "wheel_radius", "final_drive_ratio", "rolling_resistance_constant",
                 "rolling_resistance_slope", "drag_area", "air_density", "gravity")
_PUBLISHED_CAR = ("car_reflected_inertia", "car_drag_quadratic", "car_drag_linear", "car_drag_constant")


def _unused_vehicle_keys(vehicle) -> tuple:
    """Vehicle keys that no shift result depends on, given ``car_terms``."""
    unused = ("tire_slip_wheel_torque",)
    return unused + (_PHYSICAL_CAR if vehicle.car_terms == "published" else _PUBLISHED_CAR)


def _param_variant(params: ParameterSet, section: str, key: str, field, value) -> ParameterSet:
    if field.kind not in ("float", "int"):
        raise InputError(f"cannot sweep '{section}.{key}': it is not a number")
    si = float(value) * (_factor(field.display_unit, field.si_unit) if field.display_unit else 1.0)
    try:
        _check_range(f"{section}.{key}", si, field, f"{value:g} {field.display_unit}".strip())
    except ParameterError as e:
        raise InputError(str(e)) from None
    if field.kind == "int":
        si = int(round(si))
    return params.replace(**{section: {key: si}})


def _spec_hash(base, vary, params, horizon_s, chunk_size) -> str:
    spec = {"base": base, "vary": {k: np.asarray(v).tolist() for k, v in vary.items()},
            "params": repr(params), "horizon_s": horizon_s, "chunk_size": chunk_size}
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


def sweep(base=None, vary=None, *, params=None, horizon_s=10.0, progress=None, checkpoint=None,
          chunk_size=_CHUNK):
    """Solve a grid of shifts; return an xarray Dataset labelled by the varied inputs.

    Parameters
    ----------
    base : dict, optional
        Fixed scenario inputs, by batch column name (``shift_from``,
        ``engine_rpm`` [rpm], ``fork_force_n`` [N], ...); the parameter set's
        scenario fills the rest.
    vary : dict
        ``{name: values}``. A name is a batch column (values in its unit:
        rpm, N, mm) or a synchronizer or vehicle parameter, as ``key`` or
        ``section.key`` (values in the unit of the parameter files, e.g.
        ``cone_angle`` in deg). The grid is the Cartesian product, in order.
    params : str, path or ParameterSet, optional
    horizon_s : float
        Longest time simulated. [s]
    progress : bool, optional
        Show a progress bar (default: when the sweep has more than 4 chunks).
    checkpoint : path, optional
        Folder for finished chunks; an interrupted sweep with the same
        specification resumes from it. It is removed when the sweep completes.
    chunk_size : int
        Grid points per chunk.

    Returns
    -------
    xarray.Dataset
        Data variables :data:`RESULT_VARIABLES` and ``status`` (int8 codes,
        names in its ``flag_meanings`` attribute), dimensions in the order of
        ``vary``. ``attrs["n_invalid"]`` counts invalid points and
        ``attrs["invalid_examples"]`` quotes a few messages.

    Examples
    --------
    >>> ds = sweep({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000},
    ...            {"fork_force_n": [1000, 2000], "delta_rpm": [100, 500]})
    >>> ds["t_sync_s"].sel(fork_force_n=2000, delta_rpm=100).item() < 0.01
    True
    """
    import xarray as xr

    params = load_params(params)
    horizon_s = check_scalar("horizon_s", horizon_s, lo=0.0, lo_open=True, unit="s")
    if not vary:
        raise InputError("vary must name at least one input to sweep, e.g. {'fork_force_n': [0, 1500, 3000]}")
    base = dict(base or {})
    for k in base:
        if k not in INPUT_COLUMNS:
            raise InputError(f"unknown scenario input '{k}': {nearest_key(k, INPUT_COLUMNS)}")
        try:
            base[k] = float(base[k])
        except (TypeError, ValueError):
            raise InputError(f"{k} = {base[k]!r} is not a number") from None
    names = list(vary)
    values = {}
    for k in names:
        try:
            v = np.asarray(vary[k], dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError(f"vary['{k}'] must hold numbers, got {vary[k]!r}") from None
        if v.size == 0:
            raise InputError(f"vary['{k}'] has no values")
        values[k] = v
    kinds = {k: _resolve(k) for k in names}
    for k in names:
        if kinds[k][0] == "param" and kinds[k][1] == "vehicle":
            unused = _unused_vehicle_keys(params.vehicle)
            if kinds[k][2] in unused:
                raise InputError(f"vehicle.{kinds[k][2]} has no effect on a shift with "
                                 f"car_terms = '{params.vehicle.car_terms}'"
                                 + (" (set car_terms = 'derived' to use the physical car quantities)"
                                    if params.vehicle.car_terms == "published" else ""))
    cols_seen = {}
    for k in names:
        if kinds[k][0] == "column":
            col = kinds[k][1]
            if col in base:
                raise InputError(f"'{k}' is both fixed in base and varied")
            if col in cols_seen:
                raise InputError(f"'{k}' and '{cols_seen[col]}' vary the same input")
            cols_seen[col] = k
    col_dims = [k for k in names if kinds[k][0] == "column"]
    par_dims = [k for k in names if kinds[k][0] == "param"]
    shape = tuple(values[k].size for k in names)
    n_total = int(np.prod(shape))
    defaults = _defaults(params)
    fixed = {k: float(base.get(k, defaults[k])) for k in INPUT_COLUMNS}

    # the column grid (same for every parameter variant), flattened in C order
    col_shape = tuple(values[k].size for k in col_dims)
    n_col = int(np.prod(col_shape)) if col_dims else 1
    par_combos = list(itertools.product(*[range(values[k].size) for k in par_dims]))
    variants = []
    for combo in par_combos:
        ps = params
        for k, idx in zip(par_dims, combo):
            _, section, key, field = kinds[k]
            ps = _param_variant(ps, section, key, field, values[k][idx])
        variants.append(ps)

    ckpt = Path(checkpoint) if checkpoint else None
    chunk_size = max(1, int(chunk_size))
    spec = _spec_hash(fixed, values, params, horizon_s, chunk_size)
    if ckpt is not None:
        manifest = ckpt / "manifest.json"
        if manifest.exists():
            old = json.loads(manifest.read_text())
            if old.get("spec") != spec:
                shutil.rmtree(ckpt)
        ckpt.mkdir(parents=True, exist_ok=True)
        (ckpt / "manifest.json").write_text(json.dumps({"spec": spec, "shape": shape, "names": names}))

    jobs = [(v, lo, min(lo + chunk_size, n_col)) for v in range(len(variants))
            for lo in range(0, n_col, chunk_size)]
    show = progress if progress is not None else len(jobs) > 4
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=n_total, unit="pt", desc="sweep", unit_scale=True, leave=False)

    out = {k: np.empty(n_total) for k in RESULT_VARIABLES}
    status = np.empty(n_total, dtype=np.int8)
    examples = []
    n_invalid = 0
    try:
        for v, lo, hi in jobs:
            dest = slice(v * n_col + lo, v * n_col + hi)
            part = ckpt / f"chunk_{v}_{lo}.npz" if ckpt is not None else None
            if part is not None and part.exists():
                with np.load(part, allow_pickle=False) as z:
                    for k in RESULT_VARIABLES:
                        out[k][dest] = z[k]
                    status[dest] = z["status"]
                    msgs = [str(m) for m in z["errors"]]
            else:
                idx = np.unravel_index(np.arange(lo, hi), col_shape) if col_dims else ()
                cols = {k: np.full(hi - lo, fixed[k]) for k in INPUT_COLUMNS}
                for d, k in enumerate(col_dims):
                    cols[kinds[k][1]] = values[k][idx[d]]
                res = solve_arrays(cols, horizon_s=horizon_s, params=variants[v])
                for k in RESULT_VARIABLES:
                    out[k][dest] = res[k]
                status[dest] = res["status"]
                bad = np.flatnonzero(res["status"] == 3)
                msgs = [f"point {v * n_col + lo + i}: {res['error'][i]}" for i in bad[:5]]
                if part is not None:
                    tmp = part.with_suffix(".tmp.npz")
                    np.savez(tmp, status=res["status"], errors=np.array(msgs, dtype=str),
                             **{k: res[k] for k in RESULT_VARIABLES})
                    os.replace(tmp, part)
            n_bad = int(np.count_nonzero(status[dest] == 3))
            n_invalid += n_bad
            if len(examples) < 5:
                examples.extend(msgs[: 5 - len(examples)])
            if bar is not None:
                bar.update(hi - lo)
    finally:
        if bar is not None:
            bar.close()

    # flat order is (parameter dims..., column dims...); reorder to the order of `vary`
    flat_dims = par_dims + col_dims
    flat_shape = tuple(values[k].size for k in flat_dims)
    perm = [flat_dims.index(k) for k in names]

    def shaped(a):
        return np.transpose(a.reshape(flat_shape), perm)

    from ..solvers.closed_form import STATUS_NAMES

    data = {k: (names, shaped(out[k]), {"units": u}) for k, u in RESULT_VARIABLES.items()}
    data["status"] = (names, shaped(status), {
        "flag_values": np.arange(len(STATUS_NAMES), dtype=np.int8),
        "flag_meanings": " ".join(STATUS_NAMES)})
    coords = {}
    for k in names:
        kind = kinds[k]
        unit = UNITS[kind[1]] if kind[0] == "column" else kind[3].display_unit
        coords[k] = (k, values[k], {"units": unit or "1"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": "synchrosim sweep",
        "parameter_set": params.name,
        "horizon_s": float(horizon_s),
        "fixed_inputs": json.dumps({k: fixed[k] for k in INPUT_COLUMNS if k not in cols_seen}),
        "n_invalid": n_invalid,
        "invalid_examples": "; ".join(examples),
    })
    if ckpt is not None:
        shutil.rmtree(ckpt, ignore_errors=True)
    return ds


def sweep_to_frame(ds):
    """Tidy DataFrame of a sweep: one row per grid point, status as names."""
    import pandas as pd

    from ..solvers.closed_form import STATUS_NAMES

    frame = ds.to_dataframe().reset_index()
    frame["status"] = pd.Categorical.from_codes(frame["status"].to_numpy(), categories=list(STATUS_NAMES))
    return frame


def write_sweep(ds, path) -> None:
    """Write a sweep atomically: ``.nc`` (NetCDF4 via h5netcdf) or ``.csv`` (tidy)."""
    from ..io import atomic_path, atomic_to_csv

    path = Path(path)
    if path.suffix == ".nc":
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
    elif path.suffix == ".csv":
        atomic_to_csv(sweep_to_frame(ds), path)
    else:
        raise InputError(f"output '{path}': use a .nc or .csv file name")


