"""Invariants of the shift model over its parameter space (thesis Figs. 5-5 to 5-10, Appendix C).

Two kinds of tests:

* monotone trends on sorted grids (solve_batch), which follow from a
  comparison argument on Eqs. (1)-(2): each side is a scalar ODE, the gear
  speed falls pointwise as the synchronization torque grows and the hub speed
  rises with tau_s - tau_f (upshift; mirrored for a downshift), so the gap
  closes strictly earlier with more torque and strictly later with a larger
  initial gap;
* hypothesis properties over random scenarios (statuses, t_sync, horizons,
  energies, batch == single, closed form == ODE, tiny and zero deficits).

The model is written out here once more (``gap_rate``) to state tolerances and
expected values independently of the library.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

import synchrosim

STATUSES = ("synced", "not_synced_within_horizon", "never_synchronizes")
HORIZON = 10.0
GEAR_PAIRS = [(a, b) for a in range(1, 8) for b in range(1, 8) if a != b]
RATIOS = np.array([3.077, 2.185, 1.626, 1.286, 1.028, 0.839, 0.69])   # Appendix C
EPS = np.finfo(float).eps

FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000.0, delta_rpm=500.0, fork_force_n=1500.0,
               mu_cone=0.10, cone_diameter_mm=84.1, n_cones=3)
# base cases for the trends: Fig. 5-4, case study 6.4's downshift, a mid-box upshift and downshift
BASES = {
    "up_1_2_fig5_4": FIG_5_4,
    "down_2_1_cs6_4": dict(FIG_5_4, shift_from=2, shift_to=1, engine_rpm=2000.0, delta_rpm=100.0,
                           fork_force_n=2000.0),
    "up_4_5": dict(FIG_5_4, shift_from=4, shift_to=5, engine_rpm=6000.0, delta_rpm=300.0),
    "down_6_3": dict(FIG_5_4, shift_from=6, shift_to=3, engine_rpm=3000.0, delta_rpm=700.0,
                     fork_force_n=2500.0),
}


# --------------------------------------------------------------------------- helpers

def grid(base: dict, name: str, values) -> dict:
    """A batch that varies one input over ``values`` and keeps the others at ``base``."""
    values = np.asarray(values)
    n = values.size
    cases = {k: np.full(n, v) for k, v in base.items()}
    cases[name] = values
    return cases


def synced_times(cases: dict, horizon=HORIZON) -> np.ndarray:
    """t_sync of a batch that must synchronize in every row."""
    df = synchrosim.solve_batch(cases, horizon_s=horizon)
    status = df["status"].astype(str).to_numpy()
    assert np.all(status == "synced"), dict(zip(*np.unique(status, return_counts=True)))
    t = df["t_sync_s"].to_numpy()
    assert np.all(np.isfinite(t)) and np.all(t > 0)
    return t


def check_trend(cases: dict, sign: int, min_synced: int = 2):
    """Along a sorted grid: where the trend helps (sign -1) a synced row stays synced; t_sync
    moves strictly with ``sign`` over the synced rows. Returns the synced t_sync."""
    df = synchrosim.solve_batch(cases, horizon_s=HORIZON)
    ok = (df["status"] == "synced").to_numpy()
    t = df["t_sync_s"].to_numpy()
    # the synced rows form one contiguous end of the grid
    helped = ok if sign < 0 else ok[::-1]
    first = int(np.argmax(helped)) if helped.any() else helped.size
    assert np.all(helped[first:]), ("a larger input lost synchronization", df["status"].tolist())
    assert ok.sum() >= min_synced, df["status"].value_counts().to_dict()
    ts = t[ok]
    assert np.all(np.isfinite(ts)) and np.all(ts > 0)
    d = np.diff(ts)
    assert np.all(np.sign(d) == sign), (np.flatnonzero(np.sign(d) != sign), ts)
    return ts


def single(case: dict, **kw):
    c = dict(case)
    sf, st_ = c.pop("shift_from"), c.pop("shift_to")
    return synchrosim.simulate_shift(sf, st_, traces=False, **c, **kw)


def gap_rate(case: dict, w: float) -> float:
    """d(w_g - w_h)/dt when both speeds equal w [rad/s] (Appendix C, written out here)."""
    r = RATIOS[case["shift_to"] - 1]
    d = 1.0 if case["shift_to"] > case["shift_from"] else -1.0
    f = case["fork_force_n"]
    ts = d * case["n_cones"] * case["mu_cone"] * case["cone_diameter_mm"] / 2000.0 * f / math.sin(
        math.radians(6.55))
    tf = 0.12 * f * 0.056085
    wg_dot = (-ts - (0.1526 * r * w + 35.0141 * r)) / (0.1052 * r * r)
    wh_dot = (ts - (0.000137 * w * w + 0.01045 * w + 9.5982) - tf) / 7.2028
    return wg_dot - wh_dot


def t_sync_noise(case: dict, t_sync: float, w_sync: float) -> float:
    """Absolute t_sync uncertainty from float64 alone [s]: the gap w_g - w_h is known to about
    eps |w| (already in the initial gap w_g0 - w_h0), and an error in the gap moves its root by
    that error over the gap's slope at the root. It matters for tiny deficits and near-tangential
    crossings; elsewhere it is far below the tolerances used."""
    w0 = case["engine_rpm"] * math.pi / 30.0 / RATIOS[case["shift_from"] - 1]
    slope = abs(gap_rate(case, w_sync))
    return math.inf if slope == 0.0 else 16.0 * EPS * max(abs(w0), abs(w_sync)) / slope


def batch_row(case: dict, horizon=HORIZON):
    df = synchrosim.solve_batch({k: np.array([v]) for k, v in case.items()}, horizon_s=horizon)
    return df.iloc[0]


# --------------------------------------------------------------------------- monotone trends

TRENDS = [
    # input, sorted grid, expected sign of diff(t_sync)
    ("fork_force_n", np.linspace(200.0, 6000.0, 60), -1),          # Fig. 5-5 / 5-6
    ("mu_cone", np.linspace(0.03, 0.3, 55), -1),                    # Fig. 5-7
    ("n_cones", np.array([1, 2, 3, 4]), -1),                        # Fig. 5-8
    ("cone_diameter_mm", np.linspace(30.0, 150.0, 61), -1),         # Fig. 5-9
    ("delta_rpm", np.linspace(5.0, 1000.0, 80), +1),                # Fig. 5-10
]


@pytest.mark.parametrize("base", list(BASES), ids=list(BASES))
@pytest.mark.parametrize("name,values,sign", TRENDS, ids=[t[0] for t in TRENDS])
def test_t_sync_strictly_monotone(base, name, values, sign):
    check_trend(grid(BASES[base], name, values), sign, min_synced=max(2, values.size // 3))


@pytest.mark.parametrize("name,values,sign", TRENDS, ids=[t[0] for t in TRENDS])
def test_monotone_over_all_gear_pairs(name, values, sign):
    """The same trend for every one of the 42 gear pairs, each starting so that the engine
    must end at 4000 rpm (a realistic operating point for every pair)."""
    n_synced = []
    for sf, st_ in GEAR_PAIRS:
        base = dict(FIG_5_4, shift_from=sf, shift_to=st_, delta_rpm=300.0, fork_force_n=2000.0,
                    engine_rpm=4000.0 * RATIOS[sf - 1] / RATIOS[st_ - 1])
        n_synced.append(check_trend(grid(base, name, values), sign, min_synced=0).size)
    # the trend was seen (>= 2 synced points) for almost every pair
    assert sum(k >= 2 for k in n_synced) >= 40, dict(zip(GEAR_PAIRS, n_synced))


def test_cone_diameter_60_to_100_cuts_time():
    """SEED_NOTES: 60 -> 100 mm at 1500 N cuts the Fig. 5-4 upshift time by 21.6-21.8 %."""
    t = synced_times(grid(FIG_5_4, "cone_diameter_mm", [60.0, 100.0]))
    cut = 1.0 - t[1] / t[0]
    assert 0.215 < cut < 0.219


# --------------------------------------------------------------------------- random scenarios

@st.composite
def scenarios(draw, min_deficit=0.0):
    sf, st_ = draw(st.sampled_from(GEAR_PAIRS))
    f = st.floats
    return dict(
        shift_from=sf, shift_to=st_,
        engine_rpm=draw(f(1000.0, 9500.0)),
        delta_rpm=draw(f(min_deficit, 1000.0)),
        fork_force_n=draw(f(0.0, 6000.0)),
        mu_cone=draw(f(0.03, 0.3)),
        cone_diameter_mm=draw(f(30.0, 150.0)),
        n_cones=draw(st.integers(1, 4)),
    )


PROPS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _sync_torque_per_force(case):
    return case["n_cones"] * case["mu_cone"] * case["cone_diameter_mm"] / 2000.0 / math.sin(math.radians(6.55))


@PROPS
@given(scenarios(), st.sampled_from(["fork_force_n", "mu_cone", "n_cones", "cone_diameter_mm", "delta_rpm"]),
       st.floats(1.001, 3.0))
def test_monotone_random_pairs(case, name, factor):
    """Anywhere in the space: more synchronization torque syncs no later (and strictly sooner),
    a larger deficit syncs no sooner (and strictly later); and the better of the two syncs
    whenever the worse one does. For the fork force the comparison argument needs
    tau_s/F > tau_f/F (the hub side then gains from more force too)."""
    lo = case[name]
    hi = lo + 1 if name == "n_cones" else lo * factor
    if name == "n_cones" and hi > 4 or lo == 0.0:
        return
    if name == "fork_force_n" and _sync_torque_per_force(case) <= 0.12 * 0.056085:
        return
    if name == "delta_rpm" and case["shift_to"] < case["shift_from"]:
        target = case["engine_rpm"] * RATIOS[case["shift_to"] - 1] / RATIOS[case["shift_from"] - 1]
        if hi >= target:
            return
    cases = {k: np.array([v, v]) for k, v in case.items()}
    cases[name] = np.array([lo, hi])
    df = synchrosim.solve_batch(cases, horizon_s=HORIZON)
    ok = (df["status"] == "synced").to_numpy()
    t = df["t_sync_s"].to_numpy()
    better, worse = (1, 0) if name != "delta_rpm" else (0, 1)
    if case["delta_rpm"] == 0.0:                       # synced at t = 0 whatever the rest
        assert ok.all() and np.all(t == 0.0)
        return
    if case["fork_force_n"] == 0.0 and name != "delta_rpm":   # no cone torque: nothing changes
        assert df["status"].iloc[0] == df["status"].iloc[1]
        assert np.array_equal(t[:1], t[1:], equal_nan=True)
        return
    event(f"{name}: " + ("both synced" if ok.all() else "one synced" if ok.any() else "none synced"))
    if ok[worse]:
        assert ok[better], (name, df["status"].tolist())
    if ok.all():
        w = df["omega_hub_end_rad_s"].to_numpy()
        row = lambda i: {k: v[i].item() for k, v in cases.items()}  # noqa: E731
        noise = max(t_sync_noise(row(i), t[i], w[i]) for i in (0, 1))
        assert t[better] <= t[worse] + noise, (name, t, noise)
        # strictly, unless the change is lost in rounding (a force of 1e-70 N, say)
        if case["fork_force_n"] >= 1.0 and case["delta_rpm"] >= 0.01 and noise <= 1e-9 * t[worse]:
            assert t[better] < t[worse], (name, t)


@PROPS
@given(scenarios())
def test_single_shift_invariants(case):
    r = single(case, horizon_s=HORIZON)
    event(f"status: {r.status}")
    assert r.status in STATUSES
    e = r.energies
    for name in ("energy_dissipated", "cone_friction_energy", "fork_loss_energy", "engine_drag_energy",
                 "car_drag_energy", "engine_kinetic_change", "car_kinetic_change"):
        assert math.isfinite(getattr(e, name)), name
    assert e.cone_friction_energy >= 0.0
    assert e.fork_loss_energy >= 0.0
    assert math.isfinite(r.t_end) and 0.0 <= r.t_end <= HORIZON
    if r.status == "synced":
        assert r.t_sync is not None and math.isfinite(r.t_sync)
        assert 0.0 <= r.t_sync < HORIZON
        assert r.t_end == r.t_sync
        assert math.isclose(r.omega_gear_end, r.omega_hub_end, rel_tol=1e-9, abs_tol=0.0)
    else:
        assert r.t_sync is None
        assert r.omega_gear_end != r.omega_hub_end
    if r.status == "not_synced_within_horizon":
        assert r.t_end == HORIZON


@PROPS
@given(scenarios())
def test_batch_equals_single(case):
    row = batch_row(case)
    r = single(case, horizon_s=HORIZON)
    assert row["status"] == r.status
    if r.status == "synced":
        assert math.isclose(row["t_sync_s"], r.t_sync, rel_tol=1e-12, abs_tol=0.0)
        assert row["omega_gear_end_rad_s"] == pytest.approx(row["omega_hub_end_rad_s"], rel=1e-9, abs=0)
    else:
        assert math.isnan(row["t_sync_s"])
    assert math.isclose(row["cone_friction_energy_j"], r.energies.cone_friction_energy, rel_tol=1e-12,
                        abs_tol=1e-12)
    assert math.isclose(row["energy_dissipated_j"], r.energies.energy_dissipated, rel_tol=1e-12,
                        abs_tol=1e-9)


@PROPS
@given(scenarios())
def test_horizon_consistency(case):
    """The outcome does not depend on the horizon except through t_sync < horizon."""
    horizons = np.array([1e-3, 0.05, 1.0, HORIZON, 1e3])
    n = horizons.size
    results = [synchrosim.solve_batch({k: np.full(1, v) for k, v in case.items()}, horizon_s=h).iloc[0]
               for h in horizons]
    status = [str(r["status"]) for r in results]
    ts = np.array([r["t_sync_s"] for r in results])
    event("outcome: " + ("never" if "never_synchronizes" in status else
                         "synced at some horizon" if "synced" in status else "later than 1000 s"))
    if "never_synchronizes" in status:
        assert status == ["never_synchronizes"] * n
        return
    synced = [i for i in range(n) if status[i] == "synced"]
    if not synced:
        assert status == ["not_synced_within_horizon"] * n   # meets only after 1000 s
        return
    t = ts[synced[0]]
    # the root is refined from horizon-dependent brackets: allow the float64 noise of the gap
    tol = 1e-12 * t + t_sync_noise(case, t, results[synced[0]]["omega_hub_end_rad_s"])
    for i, h in enumerate(horizons):
        if t < h:
            assert status[i] == "synced", (h, t, status)
            assert abs(ts[i] - t) <= tol, (h, ts[i], t)
        else:
            assert status[i] == "not_synced_within_horizon", (h, t, status)
            assert math.isnan(ts[i])


@PROPS
@given(scenarios(min_deficit=0.01), st.floats(0.0, 0.99))
def test_shrinking_horizon_below_t_sync(case, frac):
    r = single(case, horizon_s=HORIZON)
    event("checked" if r.synced and r.t_sync > 0.0 else "not applicable")
    if r.status != "synced" or r.t_sync == 0.0:
        return
    h = r.t_sync * frac
    if h <= 0.0:
        h = r.t_sync * 0.5
    short = single(case, horizon_s=h)
    assert short.status == "not_synced_within_horizon", (h, r.t_sync, short.status)
    assert short.t_sync is None
    assert short.t_end == h
    row = batch_row(case, horizon=h)
    assert row["status"] == "not_synced_within_horizon" and math.isnan(row["t_sync_s"])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_closed_form_agrees_with_ode(case):
    cf = single(case, horizon_s=HORIZON)
    event(f"closed form: {cf.status}" + (" (t_sync >= 2 s)" if cf.synced and cf.t_sync >= 2.0 else ""))
    if cf.status != "synced" or cf.t_sync >= 2.0:
        return
    ode = single(case, horizon_s=HORIZON, solver="ode")
    assert ode.status == "synced"
    # 1e-7 relative; for shifts of picoseconds (deficits ~1e-7 rpm) the ODE solver's absolute
    # tolerance on speeds, 1e-12 max(|w|, 1) rad/s, over the gap's slope bounds what it can resolve
    w0 = case["engine_rpm"] * math.pi / 30.0 / RATIOS[case["shift_from"] - 1]
    ode_resolution = 1e-12 * max(abs(w0), 1.0) / abs(gap_rate(case, cf.omega_hub_end))
    tol = 1e-7 * cf.t_sync + t_sync_noise(case, cf.t_sync, cf.omega_hub_end) + ode_resolution
    assert abs(ode.t_sync - cf.t_sync) <= tol, (ode.t_sync, cf.t_sync, tol)
    # energies: independent integrals in the ODE solver, closed forms here
    for name in ("cone_friction_energy", "fork_loss_energy", "engine_drag_energy", "car_drag_energy"):
        a, b = getattr(cf.energies, name), getattr(ode.energies, name)
        assert math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-6), (name, a, b)


@PROPS
@given(scenarios(), st.floats(-300.0, -6.0))
# the Fig. 5-4 case with a 1e-104 rpm deficit (monotone branch of the closed-form kernel)
@example(FIG_5_4, -104.0)
# both sides decelerate (no fork force): the bracketing branch of the kernel
@example(dict(FIG_5_4, engine_rpm=1000.0, fork_force_n=0.0, mu_cone=0.25, cone_diameter_mm=30.0,
              n_cones=1), -14.0)
# the same branch with a gap that opens (downshift, no force): never synchronizes, not "at t = 0"
@example(dict(FIG_5_4, shift_from=6, shift_to=1, engine_rpm=1000.0, fork_force_n=0.0, mu_cone=0.25,
              cone_diameter_mm=30.0, n_cones=1), -20.0)
def test_tiny_deficit_t_sync_is_gap_over_rate(case, log10_deficit):
    """A deficit of 1e-300 .. 1e-6 rpm closes at the initial rate: t_sync = |g0| / |g'(0)| to
    1e-6 (the curvature term is g'' t / g' < 1e-6 for t < 1e-8 s), and the shift is synced
    whenever g'(0) closes the gap. The cone energy is then >= 0 too. A gap that opens at
    t = 0 is not synced at t = 0 (a nonzero deficit is not a zero one)."""
    case = dict(case, delta_rpm=10.0 ** log10_deficit)
    up = case["shift_to"] > case["shift_from"]
    w0 = case["engine_rpm"] * math.pi / 30.0 / RATIOS[case["shift_from"] - 1]
    g0 = (1.0 if up else -1.0) * case["delta_rpm"] * math.pi / 30.0 / RATIOS[case["shift_to"] - 1]
    rate = gap_rate(case, w0)
    closing = rate * g0 < 0.0 and abs(rate) > 1e-3
    opening = rate * g0 > 0.0 and abs(rate) > 1e-3
    event("closing" if closing else "opening" if opening else "tangential")
    if opening:
        r = single(case, horizon_s=HORIZON)
        row = batch_row(case)
        assert not (r.synced and r.t_sync == 0.0), ("simulate_shift", r.status, r.t_sync)
        assert not (row["status"] == "synced" and row["t_sync_s"] == 0.0), ("solve_batch", row["t_sync_s"])
    if not closing:
        return
    t_lin = abs(g0) / abs(rate)
    r = single(case, horizon_s=HORIZON)
    row = batch_row(case)
    for where, status, t, cone in [
            ("simulate_shift", r.status, r.t_sync, r.energies.cone_friction_energy),
            ("solve_batch", str(row["status"]), row["t_sync_s"], row["cone_friction_energy_j"])]:
        assert status == "synced", where
        assert abs(t - t_lin) <= 1e-6 * t_lin, (where, t, t_lin)
        assert cone >= 0.0, (where, cone)


@settings(max_examples=60, deadline=None)
@given(scenarios())
def test_zero_deficit_syncs_at_zero(case):
    case = dict(case, delta_rpm=0.0)
    r = single(case, horizon_s=HORIZON)
    assert r.status == "synced" and r.t_sync == 0.0
    assert r.energies.cone_friction_energy == 0.0
    row = batch_row(case)
    assert row["status"] == "synced" and row["t_sync_s"] == 0.0


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_vectorized_batch_invariants(seed):
    """Many random scenarios at once: statuses, t_sync, energies and the energy identity."""
    rng = np.random.default_rng(seed)
    n = 20_000
    pairs = np.array(GEAR_PAIRS)
    k = rng.integers(0, len(pairs), n)
    cases = {"shift_from": pairs[k, 0], "shift_to": pairs[k, 1],
             "engine_rpm": rng.uniform(1000.0, 9500.0, n), "delta_rpm": rng.uniform(0.0, 1000.0, n),
             "fork_force_n": rng.uniform(0.0, 6000.0, n), "mu_cone": rng.uniform(0.03, 0.3, n),
             "cone_diameter_mm": rng.uniform(30.0, 150.0, n), "n_cones": rng.integers(1, 5, n)}
    df = synchrosim.solve_batch(cases, horizon_s=HORIZON)
    status = df["status"].astype(str).to_numpy()
    assert set(np.unique(status)) <= set(STATUSES)
    t = df["t_sync_s"].to_numpy()
    ok = status == "synced"
    assert np.all(np.isfinite(t[ok])) and np.all((t[ok] >= 0) & (t[ok] < HORIZON))
    assert np.all(np.isnan(t[~ok]))
    wg, wh = df["omega_gear_end_rad_s"].to_numpy(), df["omega_hub_end_rad_s"].to_numpy()
    assert np.all(np.abs(wg[ok] - wh[ok]) <= 1e-9 * np.abs(wh[ok]))
    for col in ("energy_dissipated_j", "cone_friction_energy_j", "fork_loss_energy_j",
                "engine_drag_energy_j", "car_drag_energy_j"):
        assert np.all(np.isfinite(df[col].to_numpy())), col
    cone = df["cone_friction_energy_j"].to_numpy()
    fork = df["fork_loss_energy_j"].to_numpy()
    assert np.all(cone >= 0.0) and np.all(fork >= 0.0)
    # SEED_NOTES 5: Eq. (20)'s E_dis is cone heat plus fork loss
    e_dis = df["energy_dissipated_j"].to_numpy()
    scale = np.abs(df["engine_drag_energy_j"].to_numpy()) + np.abs(df["car_drag_energy_j"].to_numpy()) \
        + cone + fork + 1.0
    assert np.all(np.abs(e_dis - (cone + fork)) <= 1e-9 * scale)
