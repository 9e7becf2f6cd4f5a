"""Edges of the constant-force lanes (solvers/vector.py): parameter sets, extreme scenarios, batch shapes.

The reference of every comparison is the exact scalar kernel (solvers/closed_form.py, through
``api.solve_arrays(..., _vector=False)``), checked against DOP853 in test_reference.py. The lanes must
give its statuses, reasons and messages, and its numbers to rounding: rtol 1e-12, with the absolute
floors of tests/test_vector.py where a value crosses zero. Two floors follow from the arithmetic:

* the specific powers E / (A t_sync) divide Eq. (20)'s energy, whose floor (1e-9 J, as in test_vector)
  they carry: E is a difference of the drag and kinetic energies, and where those are large against E
  (a small deficit at a high speed) its last digits are rounding on both paths;
* t_sync is the root of the gap g(t) = g0 + dw_g(t) - dw_h(t). Where the gap crosses zero almost
  tangentially (it first widens and then returns), rounding of dw_g - dw_h moves the root by
  eps (|dw_g| + |dw_h|) / |g'(t_sync)|, far more than 1e-12 t_sync. Such rows (``_ill_conditioned``)
  are held to 1e-10 relative, the threshold beyond which a difference is not rounding.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from synchrosim import api, model, scenario, solve_batch  # noqa: E402
from synchrosim.params import load_params  # noqa: E402
from synchrosim.params.schema import PLAUSIBLE  # noqa: E402
from synchrosim.solvers import vector  # noqa: E402
from lane_helpers import exact as _exact, lanes as _lanes, valid as _valid  # noqa: E402

PARAMS = load_params()
FLOATS = [k for k in api.OUTPUT_COLUMNS if k not in ("status", "reason", "error")]
ATOL = {"omega_gear_end_rad_s": 1e-9, "omega_hub_end_rad_s": 1e-9, "engine_rpm_end": 1e-8, "engine_rpm_min": 1e-8,
        "engine_drag_energy_j": 1e-9, "car_drag_energy_j": 1e-9, "cone_friction_energy_j": 1e-9,
        "fork_loss_energy_j": 1e-9, "energy_dissipated_j": 1e-9}
SPECIFIC = ("specific_power_w_mm2", "cone_specific_power_w_mm2")
EPS = np.finfo(float).eps
HORIZONS = [10.0, 0.01, math.inf]


# ------------------------------------------------------------------ helpers

def _plausible(rng, section, key, log=False):
    lo, hi = PLAUSIBLE[(section, key)]
    if log:
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return float(rng.uniform(lo, hi))


def _random_params(rng, k):
    """A parameter set drawn across schema.PLAUSIBLE (SI values; mm and deg converted). ``k`` even: the
    thesis's engine-drag reflection, odd: the consistent one; three sets in four use the car terms
    derived from mass, wheel radius, final drive, drag area and rolling resistance (Eqs. 10, 14)."""
    veh = {"engine_inertia": _plausible(rng, "vehicle", "engine_inertia", log=True),
           "engine_coulomb_drag": _plausible(rng, "vehicle", "engine_coulomb_drag"),
           "engine_viscous_drag": float(rng.uniform(0.0, 1.0)),          # N m s (0.1526; no PLAUSIBLE range)
           "engine_drag_reflection": ("thesis", "consistent")[k % 2]}
    if k % 4 != 3:
        veh.update(car_terms="derived",
                   mass=_plausible(rng, "vehicle", "mass"), wheel_radius=_plausible(rng, "vehicle", "wheel_radius"),
                   final_drive_ratio=_plausible(rng, "vehicle", "final_drive_ratio"),
                   drag_area=_plausible(rng, "vehicle", "drag_area"),
                   air_density=_plausible(rng, "vehicle", "air_density"),
                   rolling_resistance_constant=float(rng.uniform(0.0, 20e-3)),   # kg/kg (9.266 kg/Mg)
                   rolling_resistance_slope=float(rng.uniform(0.0, 0.5e-3)))     # s/m (0.148 kg/Mg s/m)
    n_gears = int(rng.integers(2, 11))
    lo, hi = PLAUSIBLE[("gearbox", "ratios")]
    ratios = tuple(float(r) for r in sorted(set(rng.uniform(lo, hi, n_gears)), reverse=True))
    syn = {"cone_angle": math.radians(_plausible(rng, "synchronizer", "cone_angle")),
           "mu_fork": _plausible(rng, "synchronizer", "mu_fork"),
           "sleeve_diameter": _plausible(rng, "synchronizer", "sleeve_diameter") * 1e-3,
           "generatrix_half_length": (_plausible(rng, "synchronizer", "generatrix_half_length") * 1e-3
                                      if rng.random() < 0.5 else 0.0)}
    if rng.random() < 0.3:
        syn["friction_area"] = _plausible(rng, "synchronizer", "friction_area") * 1e-6
    else:
        syn["cone_width"] = _plausible(rng, "synchronizer", "cone_width") * 1e-3
    return PARAMS.replace(vehicle=veh, synchronizer=syn, gearbox={"ratios": ratios})


def _pairs(params):
    n = params.gearbox.n_gears
    return np.array([(a, b) for a in range(1, n + 1) for b in range(1, n + 1) if a != b])


def _scenarios(rng, n, params):
    """Random scenarios over every gear pair of the set: engine 500-12000 rpm, deficits 0.01-3000 rpm
    (log-uniform), forces 0-20000 N, mu 0.01-0.4, diameters 20-250 mm, 1-8 cones."""
    pairs = _pairs(params)
    k = rng.integers(0, len(pairs), n)
    cols = {"shift_from": pairs[k, 0], "shift_to": pairs[k, 1],
            "engine_rpm": rng.uniform(500.0, 12000.0, n),
            "delta_rpm": np.exp(rng.uniform(math.log(0.01), math.log(3000.0), n)),
            "fork_force_n": rng.uniform(0.0, 20000.0, n),
            "mu_cone": rng.uniform(0.01, 0.4, n), "cone_diameter_mm": rng.uniform(20.0, 250.0, n),
            "n_cones": rng.integers(1, 9, n)}
    return _valid(cols, params)


def _coefficients(cols, params):
    """Eqs. (1)-(2) of every row (model.shift_coefficients) and its SI inputs; a column left out takes the
    set's value."""
    full = {**{k: float(v) for k, v in scenario.defaults(params).items()}, **cols}
    si = scenario.to_si({k: np.asarray(v, dtype=float) for k, v in full.items()})
    return model.shift_coefficients(params, cols["shift_from"], cols["shift_to"], si["engine_speed"],
                                    si["speed_deficit"], si["mu_cone"], si["cone_diameter"], si["n_cones"]), si


def _ill_conditioned(cols, res, params):
    """Synced rows whose root moves by more than 1e-12 t_sync under rounding of the gap: 64 eps
    (|dw_g| + |dw_h| + |g0|) / |g'(t_sync)| > 1e-12 t_sync, with g' = w_g' - w_h' from Eqs. (1)-(2)
    at the end speeds."""
    c, si = _coefficients(cols, params)
    ts = c.sync_torque_per_force * si["fork_force"]
    tf = c.fork_torque_per_force * si["fork_force"]
    wg1, wh1 = res["omega_gear_end_rad_s"], res["omega_hub_end_rad_s"]
    rate_g = -(ts + c.gear_drag_linear * wg1 + c.gear_drag_constant) / c.gear_inertia
    rate_h = (ts - tf - (c.hub_drag_quadratic * wh1 + c.hub_drag_linear) * wh1 - c.hub_drag_constant) / c.hub_inertia
    scale = np.abs(wg1 - c.omega_gear0) + np.abs(wh1 - c.omega_hub0) + np.abs(c.gap0)
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = 64.0 * EPS * scale / np.abs(rate_g - rate_h)
    return (res["status"] == 0) & (shift > 1e-12 * res["t_sync_s"])


def _close(got, want, rtol, atol, name):
    """np.testing.assert_allclose with a per-row absolute floor; names the rows that differ."""
    got, want = np.asarray(got), np.asarray(want)
    ok = np.isclose(got, want, rtol=rtol, atol=atol, equal_nan=True)
    if not ok.all():
        rows = np.flatnonzero(~ok)[:5]
        raise AssertionError(f"{name}: {int((~ok).sum())} rows differ beyond rtol={rtol:g}; rows {rows.tolist()}: "
                             f"got {got[rows].tolist()}, want {want[rows].tolist()}")


def _agree(got, want, ill=None):
    """The lanes' result ``got`` is the exact path's ``want``: statuses, reasons and messages equal, numbers
    to rtol 1e-12 (rows of ``ill``: 1e-10) with the floors of the module docstring."""
    np.testing.assert_array_equal(got["status"], want["status"])
    np.testing.assert_array_equal(got["reason"], want["reason"])
    assert list(got["error"]) == list(want["error"])
    rtol = np.full(len(want["status"]), 1e-12)
    if ill is not None:
        rtol[ill] = 1e-10
    with np.errstate(divide="ignore", invalid="ignore"):
        # the energy floor through E / (A t_sync): [J] / ([s] [mm^2]) = [W/mm^2]
        sp_floor = ATOL["energy_dissipated_j"] / (want["t_sync_s"] * want["friction_area_mm2"])
    sp_floor = np.where(np.isfinite(sp_floor), sp_floor, 0.0)    # no t_sync or no area: NaN on both paths
    for k in FLOATS:
        if ill is None and k not in SPECIFIC:
            np.testing.assert_allclose(got[k], want[k], rtol=1e-12, atol=ATOL.get(k, 0.0), equal_nan=True, err_msg=k)
        else:
            _close(got[k], want[k], rtol, sp_floor if k in SPECIFIC else ATOL.get(k, 0.0), k)


def _fallback_share(cols, params, horizon_s):
    """The share of rows the lanes hand to the exact kernel (the rest they decide themselves)."""
    columns = [cols.get(k, float(v)) for k, v in scenario.defaults(params).items()]
    ranges = vector.input_ranges(scenario.INPUTS, params.gearbox.n_gears)
    n = len(cols["shift_from"])
    _, _, _, fallback = vector.solve_chunked(columns, n, params, horizon_s, ranges)
    return fallback.size / n


# ------------------------------------------------------------------ 1. parameter sets

SETS = [_random_params(np.random.default_rng(1000 + k), k) for k in range(20)]


def test_random_parameter_sets_are_valid_and_varied():
    """The 20 sets pass the set's own validation (ParameterSet.replace), use both engine-drag reflections
    and both car-term forms, and gearboxes of 2 to 10 gears."""
    assert {p.vehicle.engine_drag_reflection for p in SETS} == {"thesis", "consistent"}
    assert {p.vehicle.car_terms for p in SETS} == {"published", "derived"}
    assert len({p.gearbox.n_gears for p in SETS}) >= 5
    assert all(vector.applies(p) for p in SETS)


@pytest.mark.parametrize("horizon_s", HORIZONS)
def test_random_parameter_sets_give_the_kernels_results(horizon_s):
    """20 parameter sets across schema.PLAUSIBLE, 2000 random scenarios each."""
    statuses = set()
    decided = 0
    total = 0
    for k, params in enumerate(SETS):
        cols = _scenarios(np.random.default_rng(2000 + k), 2000, params)
        got, want = _lanes(cols, horizon_s, params), _exact(cols, horizon_s, params)
        _agree(got, want)
        statuses |= set(np.unique(want["status"]).tolist())
        if k % 5 == 0:
            n = len(cols["shift_from"])
            decided += n * (1.0 - _fallback_share(cols, params, horizon_s))
            total += n
    # the lanes decide the rows themselves (otherwise the comparison would be the kernel's with itself).
    # At 0.01 s they leave a tenth to the kernel: the rows that never sync because a speed stops after
    # the horizon (status never, reason engine/vehicle stopped), which no branch of vector._finish decides
    assert decided > (0.85 if horizon_s == 0.01 else 0.99) * total
    assert statuses >= ({0, 1, 2} if horizon_s == 0.01 else {0, 2})


def test_degenerate_drag_terms_go_to_the_exact_kernel():
    """No engine drag (b_g = 0), no Coulomb drag, no air drag (a_h = 0), no rolling resistance: valid
    sets whose degenerate coefficients the lanes leave to the exact kernel, or decide alike."""
    rng = np.random.default_rng(31)
    derived = {"car_terms": "derived"}
    sets = [PARAMS.replace(vehicle={"engine_coulomb_drag": 0.0, "engine_viscous_drag": 0.0}),
            PARAMS.replace(vehicle={"engine_coulomb_drag": 0.0}),
            PARAMS.replace(vehicle={"engine_viscous_drag": 0.0, "engine_drag_reflection": "consistent"}),
            PARAMS.replace(vehicle={**derived, "drag_area": 0.0}),
            PARAMS.replace(vehicle={**derived, "rolling_resistance_constant": 0.0, "rolling_resistance_slope": 0.0}),
            PARAMS.replace(vehicle={"car_drag_quadratic": 0.0, "car_drag_linear": 0.0, "car_drag_constant": 0.0})]
    for params in sets:
        cols = _scenarios(rng, 1500, params)
        for horizon_s in HORIZONS:
            _agree(_lanes(cols, horizon_s, params), _exact(cols, horizon_s, params))


# ------------------------------------------------------------------ 2. extreme scenarios

def _extreme_grid(params, rng):
    """Every gear pair x engine 1e-6, 1e-3, 500, 12000, 1e5 rpm x deficits 1e-12 .. 3000 rpm (downshifts also
    just below the target engine speed: 1 - 1e-3, 1 - 1e-9 of it and the float below it) x forces 0,
    1e-6, 1, 1500, 1e5 N; mu, diameter and cones random."""
    r = np.asarray(params.gearbox.ratios)
    rows = []
    for a, b in _pairs(params):
        for rpm in (1e-6, 1e-3, 500.0, 12000.0, 1e5):
            target = rpm * r[b - 1] / r[a - 1]
            deficits = [1e-12, 1e-9, 0.01, 100.0, 3000.0]
            if b < a:
                deficits += [target * 0.5, target * (1 - 1e-3), target * (1 - 1e-9), float(np.nextafter(target, 0))]
            for d in deficits:
                if (b < a and d >= target) or d > 1e5:          # invalid: the deficit's range is [0, 1e5] rpm
                    continue
                for f in (0.0, 1e-6, 1.0, 1500.0, 1e5):
                    rows.append((a, b, rpm, d, f))
    a = np.array(rows)
    n = len(a)
    return {"shift_from": a[:, 0].astype(np.int64), "shift_to": a[:, 1].astype(np.int64), "engine_rpm": a[:, 2],
            "delta_rpm": a[:, 3], "fork_force_n": a[:, 4], "mu_cone": rng.uniform(0.01, 0.4, n),
            "cone_diameter_mm": rng.uniform(20.0, 250.0, n), "n_cones": rng.integers(1, 9, n)}


@pytest.mark.parametrize("horizon_s", HORIZONS + [1e-9])
def test_extreme_scenarios_give_the_kernels_results(horizon_s):
    """Tiny deficits (1e-12 rpm), zero and largest forces (1e5 N), engine speeds from 1e-6 to 1e5 rpm (the
    input's range is (0, 1e5]), downshifts to just below the target engine speed; the thesis's set
    and three random ones."""
    ill_rows = 0
    n_rows = 0
    for k in range(4):
        rng = np.random.default_rng(3000 + k)
        params = PARAMS if k == 0 else SETS[k]
        cols = _extreme_grid(params, rng)
        got, want = _lanes(cols, horizon_s, params), _exact(cols, horizon_s, params)
        ill = _ill_conditioned(cols, want, params)
        _agree(got, want, ill)
        ill_rows += int(ill.sum())
        n_rows += ill.size
        # every row is valid and solved: the extremes are inside the inputs' ranges
        assert (want["status"] != 3).all() and all(m == "" for m in want["error"])
        if horizon_s == 10.0:
            assert set(np.unique(want["status"]).tolist()) >= {0, 2}
    assert ill_rows < 0.01 * n_rows


def test_zero_force_and_zero_deficit_rows():
    """A zero deficit is synced at t = 0 with no energy; a zero force never synchronizes a deficit
    (no cone torque: the engine's drag and the car's act alone), exactly as the kernel says."""
    rng = np.random.default_rng(41)
    cols = _scenarios(rng, 400, PARAMS)
    n = len(cols["shift_from"])
    cols["delta_rpm"] = cols["delta_rpm"].copy()
    cols["fork_force_n"] = cols["fork_force_n"].copy()
    cols["delta_rpm"][: n // 2] = 0.0
    cols["fork_force_n"][n // 2:] = 0.0
    got, want = _lanes(cols), _exact(cols)
    _agree(got, want)
    assert (got["t_sync_s"][: n // 2] == 0.0).all() and (got["energy_dissipated_j"][: n // 2] == 0.0).all()
    assert (got["cone_friction_energy_j"][n // 2:] == 0.0).all()


def test_downshift_deficit_just_below_the_target_engine_speed():
    """The engine starts the shift at a fraction of an rpm on the target gear: it stalls (status never,
    reason: the engine stopped) unless the cone torque syncs first; lanes and kernel agree on which."""
    r = np.asarray(PARAMS.gearbox.ratios)
    pairs = _pairs(PARAMS)
    down = pairs[pairs[:, 1] < pairs[:, 0]]
    rows = []
    for a, b in down:
        for rpm in (500.0, 9000.0, 12000.0):
            target = rpm * r[b - 1] / r[a - 1]
            for d in (target * (1 - 1e-6), target * (1 - 1e-12), float(np.nextafter(target, 0))):
                for f in (0.0, 10.0, 1500.0, 1e5):
                    rows.append((a, b, rpm, d, f))
    a = np.array(rows)
    cols = {"shift_from": a[:, 0].astype(int), "shift_to": a[:, 1].astype(int), "engine_rpm": a[:, 2],
            "delta_rpm": a[:, 3], "fork_force_n": a[:, 4]}
    for horizon_s in HORIZONS:
        got, want = _lanes(cols, horizon_s), _exact(cols, horizon_s)
        _agree(got, want, _ill_conditioned(cols, want, PARAMS))
        assert (want["status"] != 3).all()
        assert (want["status"] == 2).any()          # some stall


# ------------------------------------------------------------------ 3. batch sizes, dtypes, frames

@pytest.mark.parametrize("size", [vector.CHUNK - 1, vector.CHUNK, vector.CHUNK + 1, 2 * vector.CHUNK + 5])
def test_batches_around_the_chunk_size(size):
    """Batches one row short of a chunk, a chunk, one row over, two chunks and a bit (threads)."""
    rng = np.random.default_rng(size)
    cols = _scenarios(rng, size + size // 4, PARAMS)
    cols = {k: v[:size] for k, v in cols.items()}
    assert len(cols["shift_from"]) == size
    got, want = _lanes(cols), _exact(cols)
    _agree(got, want)
    # a row's result does not depend on its place: the last rows alone give the same bits
    tail = {k: v[-7:] for k, v in cols.items()}
    alone = _lanes(tail)
    for k in FLOATS:
        assert np.array_equal(alone[k], got[k][-7:], equal_nan=True), k


def _dtype_cases(n=3000, seed=51):
    """Scenarios whose values are exact in float32 and in int32 (so that every dtype holds the same numbers)."""
    cols = _scenarios(np.random.default_rng(seed), n, PARAMS)
    out = {}
    for k, v in cols.items():
        if v.dtype.kind == "f":
            out[k] = v.astype(np.float32).astype(np.float64)
        else:
            out[k] = v.astype(np.int64)
    return _valid(out, PARAMS)


def test_float32_and_integer_columns_give_the_float64_results():
    """The lanes accept any real dtype (api._vector_columns: kinds f, i, u) and widen each chunk to float64,
    the exact path widens the columns: float32, int32, int8 and uint16 columns give the bits of the same
    numbers as float64 (and as int64 for the whole-number columns), and the exact path's results."""
    base = _dtype_cases()
    want = _exact(base)
    variants = {
        "float64": base,
        "float32": {k: (v.astype(np.float32) if v.dtype.kind == "f" else v) for k, v in base.items()},
        "int32": {k: (v.astype(np.int32) if v.dtype.kind == "i" else v) for k, v in base.items()},
        "small ints": {**base, "shift_from": base["shift_from"].astype(np.int8),
                       "shift_to": base["shift_to"].astype(np.uint16), "n_cones": base["n_cones"].astype(np.uint8)},
        "all float": {k: v.astype(np.float64) for k, v in base.items()},
        "whole rpm as int": {**base, "engine_rpm": np.round(base["engine_rpm"]).astype(np.int32)},
    }
    ref64 = _lanes(base)
    _agree(ref64, want)
    for name, cols in variants.items():
        got = _lanes(cols)
        ref = ref64 if name != "whole rpm as int" else _lanes({**base, "engine_rpm": cols["engine_rpm"].astype(float)})
        for k in FLOATS:
            assert np.array_equal(np.asarray(got[k]).view(np.uint8), np.asarray(ref[k]).view(np.uint8)), (name, k)
        np.testing.assert_array_equal(got["status"], ref["status"], err_msg=name)
        np.testing.assert_array_equal(got["reason"], ref["reason"], err_msg=name)
        _agree(got, _exact(cols))


def test_columns_given_as_numbers_shared_by_every_row():
    """A column given as one number (Python int or float) fills every row, on the lanes as on the exact path."""
    cols = _dtype_cases(2000, seed=52)
    shared = {**cols, "n_cones": 2, "mu_cone": 0.2, "fork_force_n": 1200, "cone_diameter_mm": 95.0}
    got = _lanes(shared)
    full = {**cols, "n_cones": np.full(len(cols["shift_from"]), 2), "mu_cone": np.full(len(cols["shift_from"]), 0.2),
            "fork_force_n": np.full(len(cols["shift_from"]), 1200.0),
            "cone_diameter_mm": np.full(len(cols["shift_from"]), 95.0)}
    _agree(got, _exact(full))
    _agree(got, _exact(shared))


def test_solve_batch_with_a_dataframe_of_mixed_dtypes():
    """solve_batch on a pandas DataFrame (float32, int32 and float64 columns, a non-default index) gives
    the exact path's results for the float64 values of the columns."""
    import pandas as pd

    base = _dtype_cases(4000, seed=53)
    frame = pd.DataFrame({"shift_from": base["shift_from"].astype(np.int32),
                          "shift_to": base["shift_to"].astype(np.int32),
                          "engine_rpm": base["engine_rpm"].astype(np.float32),
                          "delta_rpm": base["delta_rpm"].astype(np.float32),
                          "fork_force_n": base["fork_force_n"],
                          "mu_cone": base["mu_cone"].astype(np.float32),
                          "cone_diameter_mm": base["cone_diameter_mm"],
                          "n_cones": base["n_cones"].astype(np.int32)},
                         index=np.arange(len(base["shift_from"]))[::-1] * 3)
    for horizon_s in (10.0, 0.01, 1e4):               # solve_batch takes a finite horizon only
        df = solve_batch(frame, horizon_s=horizon_s)
        got = {k: df[k].to_numpy() for k in FLOATS}
        got["status"] = df["status"].cat.codes.to_numpy()
        got["reason"] = df["reason"].cat.codes.to_numpy()
        got["error"] = list(df["error"])
        _agree(got, _exact(base, horizon_s))
        # and the bits of the lanes on the float64 columns
        lanes = _lanes(base, horizon_s)
        for k in FLOATS:
            assert np.array_equal(got[k], lanes[k], equal_nan=True), k
    # the input columns come back with their dtypes
    for k in frame.columns:
        assert df[k].dtype == frame[k].dtype, k


# ------------------------------------------------------------------ 4. physical sanity of the lanes' results

def _energy_residual(res):
    """|E - (E_cone + E_fork)| over max(|E|, |E_drag,engine| + |E_drag,car|): Eq. (20) as the kernel computes
    E = (-dEk_g - E_Dg) - (dEk_h + E_Dh) = T_s theta_g - (T_s - tau_f) theta_h, against the cone's and the
    fork's work T_s (theta_g - theta_h) + tau_f theta_h; the two differ by rounding of the large terms."""
    ed, ec, ef = res["energy_dissipated_j"], res["cone_friction_energy_j"], res["fork_loss_energy_j"]
    scale = np.maximum(np.abs(ed), np.abs(res["engine_drag_energy_j"]) + np.abs(res["car_drag_energy_j"]))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(scale > 0, np.abs(ed - (ec + ef)) / scale, 0.0)


@pytest.mark.parametrize("horizon_s", HORIZONS)
def test_physical_sanity_of_the_lanes_results(horizon_s):
    """On the lanes' results, as on the exact path's: Eq. (20)'s energy equals the cone's plus the fork's
    work to 1e-12 of the energies involved (measured on both paths: at most 1e-13 here); the engine's
    lowest speed is at most its end speed and its speed at the fork's engagement (the gear's speed is
    monotone at constant force); t_end = t_sync when synced, t_sync NaN otherwise; t_end <= horizon."""
    for k in range(0, 20, 4):
        params = SETS[k]
        cols = _scenarios(np.random.default_rng(4000 + k), 2000, params)
        c, _ = _coefficients(cols, params)
        start_rpm = c.omega_gear0 * c.ratio_to * 30.0 / math.pi
        for res in (_lanes(cols, horizon_s, params), _exact(cols, horizon_s, params)):
            synced = res["status"] == 0
            assert synced.any() and (~synced).any()
            assert _energy_residual(res)[synced].max() <= 1e-12
            assert (res["cone_friction_energy_j"] >= 0.0).all() and (res["fork_loss_energy_j"] >= 0.0).all()
            rpm_min, rpm_end = res["engine_rpm_min"], res["engine_rpm_end"]
            assert (rpm_min <= rpm_end).all()
            assert (rpm_min <= start_rpm * (1 + 4 * EPS)).all()
            np.testing.assert_allclose(rpm_min, np.minimum(start_rpm, rpm_end), rtol=1e-12, atol=1e-8)
            np.testing.assert_array_equal(res["t_end_s"][synced], res["t_sync_s"][synced])
            # synced: the speeds have met, to rounding of the speed changes
            wg1, wh1 = res["omega_gear_end_rad_s"], res["omega_hub_end_rad_s"]
            scale = np.abs(wg1 - c.omega_gear0) + np.abs(wh1 - c.omega_hub0) + np.abs(c.gap0) + np.abs(wh1)
            assert (np.abs(wg1 - wh1)[synced] <= 64 * EPS * scale[synced]).all()
            assert np.isnan(res["t_sync_s"][~synced]).all()
            assert (res["t_end_s"] <= horizon_s).all() and (res["t_end_s"] >= 0.0).all()
            assert np.isfinite(res["energy_dissipated_j"]).all()
            not_within = res["status"] == 1
            assert (res["t_end_s"][not_within] == horizon_s).all()


# ------------------------------------------------------------------ 5. ties at rounding level: the lanes' labels differ

# Rows where the gap crosses zero within rounding of the horizon or of the hub's zero-speed time t_dom (found
# by bisecting the fork force to the kernel's change of status, thesis set, every other input as printed).
# (shift_from, shift_to, engine_rpm, delta_rpm, fork_force_n, mu_cone, cone_diameter_mm, n_cones, horizon_s)
# The root lies at the horizon: the lanes say synced (t_sync = the horizon or one ulp below), the
# kernel not within the horizon, or the other way round.
AT_HORIZON = [
    (2, 7, 3511.8373590399765, 63.35627248737901, 3.1827779476413385, 0.28320350114556586, 246.33391274234833, 6, 0.01),
    (1, 2, 8013.661108937805, 341.0160475243283, 2239.1799091728044, 0.3074114932345585, 101.189153374108, 2, 0.01),
    (5, 3, 4175.184210838421, 67.29197997603306, 203.4969678261353, 0.3831757771465507, 158.24004714118502, 5, 0.01),
    (7, 5, 9303.89924366677, 1464.384571853597, 1305.4821273704579, 0.35165479514486764, 185.90176971847305, 5, 0.01),
    (1, 7, 8498.31537353923, 611.0750341403242, 326.9751006257568, 0.29061771582364093, 241.51440511776596, 4, 0.01),
    (2, 5, 7523.837347221215, 154.0523834147609, 152.4276455125982, 0.24458163582025838, 122.28652026571748, 4, 0.01),
    (4, 2, 7805.101114846701, 0.10166805662526739, 2487.634878929541, 0.03412751308098592, 114.64886940453422, 6, 1.0),
]
# The root lies at the vehicle's stop t_dom (the cone torque just balances the engine's Coulomb drag, so
# that the engine speed decays to 0 with the car's): the lanes say synced one ulp before t_dom and the
# kernel "the vehicle stops", or the other way round.
AT_STOP = [
    (7, 4, 2187.075950749513, 397.14723705612624, 367.3645262074773, 0.3188419876493673, 29.234269922620385, 3,
     math.inf),
    (6, 3, 8301.454180744804, 0.04034744016465364, 150.65069160709686, 0.08618894884853141, 200.06590674363676, 5,
     math.inf),
    (7, 5, 11130.818925343501, 0.025639640349092156, 31.083336731289783, 0.18170792379932393, 207.7011202833834, 7,
     math.inf),
]
# The same tie after the horizon (the engine's drag balanced as above, or engine and car stopping together,
# t_zero,gear = t_zero,hub to 1e-11): the lanes say the speeds meet after the horizon, the kernel that the
# vehicle stops first (g(t_dom) is of the order of 1e-14 rad/s, on opposite sides of 0 on the two paths).
AFTER_HORIZON_AT_STOP = [
    (6, 1, 1773.348071455231, 39.4184117930624, 33.3017754324879, 0.396037907522905, 232.516530840973, 8, 1.0),
    (2, 1, 9503.565482305583, 7.490725420981063, 81.70909438196756, 0.35113030290960606, 122.38569194534747, 7, 0.01),
    (5, 4, 8591.624537040283, 666.6232627760673, 283.0789994402285, 0.0838767812824159, 72.10835260144843, 6, 10.0),
    (6, 3, 6398.08825924714, 0.012653737728639293, 49.464529304823984, 0.2924092588816426, 179.60184752474274, 5, 10.0),
]
TIES = {"at_horizon": AT_HORIZON, "at_stop": AT_STOP, "after_horizon_at_stop": AFTER_HORIZON_AT_STOP}


def _tie_results(rows):
    """Each row alone (its own horizon) through the lanes and the exact path."""
    names = ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n", "mu_cone", "cone_diameter_mm",
             "n_cones")
    out = []
    for row in rows:
        cols = {k: np.array([v]) for k, v in zip(names, row[:8])}
        out.append((dict(zip(names, row[:8])), row[8], _lanes(cols, row[8]), _exact(cols, row[8])))
    return out


@pytest.mark.parametrize("kind", sorted(TIES))
def test_ties_differ_only_in_the_label(kind):
    """At such a tie the two paths end at the same instant with the same end state and energies (rtol 1e-12):
    only the label (and t_sync, set or NaN) differs, the root being the horizon or t_dom to rounding."""
    for row, horizon_s, got, want in _tie_results(TIES[kind]):
        assert want["status"][0] != 3 and got["status"][0] != 3
        for k in FLOATS:
            if k in ("t_sync_s",) + SPECIFIC:
                continue
            np.testing.assert_allclose(got[k], want[k], rtol=1e-12, atol=ATOL.get(k, 0.0), err_msg=f"{k} {row}")
        t_end = want["t_end_s"][0]
        for res in (got, want):
            if res["status"][0] == 0:
                np.testing.assert_allclose(res["t_sync_s"], t_end, rtol=1e-12)


@pytest.mark.parametrize("kind", sorted(TIES))
def test_ties_get_the_kernels_status(kind):
    """The lanes' status and reason at a tie are the kernel's: a root within 8 eps of the horizon or of a
    stop, or a gap within 64 eps of zero there, goes to the exact kernel (vector._finish's tie margins);
    the message lists every row that differs with its inputs and both labels."""
    differ = []
    for row, horizon_s, got, want in _tie_results(TIES[kind]):
        if (got["status"][0], got["reason"][0]) != (want["status"][0], want["reason"][0]):
            differ.append(f"{row} horizon_s={horizon_s}: lanes status {got['status'][0]} reason {got['reason'][0]} "
                          f"t_sync {got['t_sync_s'][0]!r} t_end {got['t_end_s'][0]!r}; exact status "
                          f"{want['status'][0]} reason {want['reason'][0]} t_sync {want['t_sync_s'][0]!r} "
                          f"t_end {want['t_end_s'][0]!r}")
    print("\n".join(differ))
    assert not differ, "\n".join(differ)
