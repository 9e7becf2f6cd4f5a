"""Accuracy of synchrosim against an independent reference (tests/reference_model.py).

The reference integrates the thesis's Appendix C model with scipy DOP853 at
rtol 1e-13 and polishes every event by Newton iteration on error-controlled
steps; it imports nothing from synchrosim. Here the library's closed form
(``solve_batch`` / ``simulate_shift``) and its ODE solver are held to it, and
both to the numbers printed in the thesis (A. Antonini, MIT 2016) and derived
in shared/SEED_NOTES.md.

Run: .venv/bin/python -m pytest -q tests/test_reference.py -p no:cacheprovider
(Larger sets: .venv/bin/python benchmarks/accuracy_report.py --n 20000.)
"""

from __future__ import annotations

import math
import pathlib
import sys
from decimal import Decimal, getcontext

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import synchrosim  # noqa: E402
from reference_model import (  # noqa: E402
    APPENDIX_C_HORIZON,
    THESIS,
    compare_with_library,
    energy_floor,
    figure_grids,
    random_cases,
    reference_shift,
    rel_err,
    status_at,
)

#: Tolerances of the brief: t_sync (and the ODE) 1e-9 relative, closed-form energies 1e-8.
T_TOL = 1e-9
E_TOL = 1e-8
HORIZONS = (APPENDIX_C_HORIZON, 10.0)
N_RANDOM = 150

ENERGY_FIELDS = ("energy_dissipated", "cone_friction_energy", "fork_loss_energy",
                 "engine_drag_energy", "car_drag_energy", "engine_kinetic_change", "car_kinetic_change")


def shift(*args, **kw):
    kw.setdefault("traces", False)
    return synchrosim.simulate_shift(*args, **kw)


# --------------------------------------------------------------------------- the reference itself

def _series_sync_time(delta_rpm, engine_rpm=9000, force=1500):
    """t_sync of an upshift 1->2 with a tiny deficit, from a 3rd-order Taylor
    series of the gap solved by Newton in 50-digit decimals: exact to ~1e-12
    relative for t_sync < 1 ms (the next term is O((t / 0.7 s)^3))."""
    getcontext().prec = 50
    pi = Decimal("3.14159265358979323846264338327950288419716939937510")
    x = Decimal("6.55") * pi / 180
    sin_a, term, k = Decimal(0), x, 1
    while abs(term) > Decimal("1e-45"):
        sin_a += term
        term = -term * x * x / ((k + 1) * (k + 2))
        k += 2
    r_to, r_from = Decimal("2.185"), Decimal("3.077")
    wh0 = Decimal(engine_rpm) * pi / 30 / r_from
    g0 = Decimal(str(delta_rpm)) * pi / 30 / r_to
    wg0 = wh0 + g0
    f = Decimal(force)
    ts = 3 * Decimal("0.1") * Decimal("0.04205") * f / sin_a
    tf = Decimal("0.12") * f * Decimal("0.056085")
    jg, jh = Decimal("0.1052") * r_to ** 2, Decimal("7.2028")
    k2, k1, k0 = Decimal("0.000137"), Decimal("0.01045"), Decimal("9.5982")
    cg = Decimal("0.1526") * r_to / jg
    a1 = (-ts - (Decimal("0.1526") * r_to * wg0 + Decimal("35.0141") * r_to)) / jg
    a2, a3 = -cg * a1, cg * cg * a1
    b1 = (ts - (k2 * wh0 ** 2 + k1 * wh0 + k0) - tf) / jh
    dfh = -(2 * k2 * wh0 + k1) / jh
    b2 = dfh * b1
    b3 = dfh * b2 - 2 * k2 / jh * b1 * b1
    g1, g2, g3 = a1 - b1, a2 - b2, a3 - b3
    t = -g0 / g1
    for _ in range(60):
        t -= (g0 + g1 * t + g2 * t * t / 2 + g3 * t ** 3 / 6) / (g1 + g2 * t + g3 * t * t / 2)
    return float(t)


@pytest.mark.parametrize("delta_rpm", [0.01, 1.0, 5.0])
def test_reference_matches_exact_series_for_short_syncs(delta_rpm):
    exact = _series_sync_time(delta_rpm)
    ref = reference_shift(1, 2, engine_rpm=9000, delta_rpm=delta_rpm, fork_force_n=1500)
    assert ref.synced and exact < 1e-3
    assert rel_err(ref.t_sync, exact) <= 1e-12


def test_reference_forms_agree_and_conserve_energy():
    """The reference's two state choices agree; its Eq. (20) equals cone + fork heat."""
    cases = random_cases(20, seed=7) + [
        dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500),
        dict(shift_from=2, shift_to=1, engine_rpm=2000, delta_rpm=100, fork_force_n=2000)]
    for c in cases:
        a = reference_shift(**c, horizon_s=10.0)
        b = reference_shift(**c, horizon_s=10.0, form="speeds")
        assert a.status == b.status, c
        if a.status != "horizon":
            assert rel_err(b.t_event, a.t_event) <= 1e-11, c
        if a.synced:
            heat = a.cone_friction_energy + a.fork_loss_energy
            assert rel_err(a.energy_dissipated, heat) <= 1e-11, c
            assert a.cone_friction_energy > 0


# --------------------------------------------------------------------------- 1. thesis figure grids

def _assert_agreement(cmp, horizons, *, energies=True):
    for h in horizons:
        assert cmp.undetermined == [], "reference could not decide some cases"
        assert cmp.class_mismatch[h] == [], f"synced/not-synced differs at horizon {h} s"
        assert cmp.status_mismatch[h] == [], f"status differs at horizon {h} s"
        assert cmp.horizon_as_tsync[h] == [], f"a not-synced row reports a t_sync at horizon {h} s"
        assert cmp.tsync_err[h].size > 0
        assert cmp.max_tsync_err(h) <= T_TOL
        if cmp.stop_time_err[h].size:
            assert cmp.stop_time_err[h].max() <= T_TOL
        if energies:
            for col, errs in cmp.energy_err[h].items():
                if errs.size:
                    assert errs.max() <= E_TOL, (h, col, errs.max())
            for col, errs in cmp.end_state_err[h].items():
                if errs.size:
                    assert errs.max() <= E_TOL, (h, col, errs.max())


GRIDS = figure_grids(deficit_step=25.0)   # 21 deficits 0..500 rpm (the report runs 10 rpm steps)


@pytest.mark.parametrize("fig", sorted(GRIDS))
def test_figure_grid_matches_reference(fig):
    cmp = compare_with_library(GRIDS[fig], synchrosim.solve_batch, horizons=(APPENDIX_C_HORIZON,))
    _assert_agreement(cmp, (APPENDIX_C_HORIZON,))


def test_figure_grids_cover_both_outcomes():
    """The downshift grids include shifts the synchronizer cannot finish by 0.51 s."""
    refs = [reference_shift(**c, horizon_s=APPENDIX_C_HORIZON) for c in GRIDS["fig5_6"]]
    outcomes = {r.status for r in refs}
    assert "synced" in outcomes and outcomes - {"synced"}


# --------------------------------------------------------------------------- 2. random shifts

@pytest.fixture(scope="module")
def random_comparison():
    return compare_with_library(random_cases(N_RANDOM), synchrosim.solve_batch, horizons=HORIZONS)


@pytest.mark.parametrize("horizon", HORIZONS)
def test_random_shifts_match_reference(random_comparison, horizon):
    _assert_agreement(random_comparison, (horizon,))


def test_random_shifts_cover_all_outcomes(random_comparison):
    cases = random_comparison.cases
    assert {(c["shift_from"], c["shift_to"]) for c in cases} >= {(1, 2), (2, 1)}
    assert any(c["shift_to"] < c["shift_from"] for c in cases)
    assert any(c["shift_to"] > c["shift_from"] for c in cases)
    final = {r.status for r in random_comparison.refs}
    assert {"synced", "gear_stopped"} <= final
    # some shifts meet only between 0.51 s and 10 s, some after 10 s
    t = np.array([r.t_event for r in random_comparison.refs if r.synced])
    assert np.any((t > 0.51) & (t <= 10.0)) and np.any(t > 10.0)


def _extreme_cases():
    """Corners beyond the random ranges: every gear pair; engine 500 and 12000 rpm;
    downshift deficits a hair below the target engine speed (the gear starts
    almost at rest); upshift deficits of 0.001 rpm and 5000 rpm; forces 0, 1 N
    and 20 kN."""
    r = THESIS["ratios"]
    out = []
    for a in range(1, 8):
        for b in range(1, 8):
            if a == b:
                continue
            for rpm in (500.0, 12000.0):
                target = rpm * r[b - 1] / r[a - 1]
                deficits = (target * (1 - 1e-6), target * 0.999) if b < a else (1e-3, 5000.0)
                for d in deficits:
                    for f in (0.0, 1.0, 20000.0):
                        out.append(dict(shift_from=a, shift_to=b, engine_rpm=rpm, delta_rpm=float(d),
                                        fork_force_n=f))
    return out[::3]


def test_extreme_shifts_match_reference():
    cmp = compare_with_library(_extreme_cases(), synchrosim.solve_batch, horizons=HORIZONS)
    _assert_agreement(cmp, HORIZONS)


# --------------------------------------------------------------------------- 3. the thesis's numbers

def test_fig5_4_sync_time():
    # Fig. 5-4 text: "around 34 ms"; SEED_NOTES: t_sync = 0.0336495 s.
    r = shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
    ref = reference_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
    assert r.status == "synced"
    # "0.0336495 s" is t_sync to 7 decimal places (0.03364949494... s)
    assert f"{r.t_sync:.7f}" == "0.0336495" and abs(r.t_sync - 0.0336495) < 5e-8
    assert round(ref.t_sync, 7) == 0.0336495
    assert rel_err(r.t_sync, ref.t_sync) <= T_TOL


def test_case_study_6_4():
    # Section 6.4 (SEED_NOTES): upshift 100 rpm / 2000 N -> 5.82 ms ("under 10 ms");
    # downshift 2->1 from 2000 rpm, 100 rpm / 2000 N -> 32.7 ms ("under 50 ms").
    up = shift(1, 2, engine_rpm=9000, delta_rpm=100, fork_force_n=2000)
    down = shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=2000)
    assert round(up.t_sync * 1e3, 2) == 5.82 and up.t_sync < 0.010
    assert round(down.t_sync * 1e3, 1) == 32.7 and down.t_sync < 0.050
    for r, args in ((up, (1, 2, 9000)), (down, (2, 1, 2000))):
        ref = reference_shift(args[0], args[1], engine_rpm=args[2], delta_rpm=100, fork_force_n=2000)
        assert rel_err(r.t_sync, ref.t_sync) <= T_TOL


#: Thesis Table 4: specific energy dissipation rate [W/mm^2] at 1.0 .. 2.0 kN
#: (upshift 1->2 from 9000 rpm; 500 rpm deficit and 7250 mm^2, SEED_NOTES 6).
TABLE_4 = dict(zip(range(1000, 2001, 100), (0.47, 0.51, 0.56, 0.61, 0.65, 0.70, 0.75, 0.79, 0.84, 0.89, 0.93)))


def test_table_4_specific_power():
    df = synchrosim.solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                                 "fork_force_n": np.array(sorted(TABLE_4), dtype=float)},
                                horizon_s=APPENDIX_C_HORIZON)
    for force, sp in zip(df["fork_force_n"], df["specific_power_w_mm2"]):
        assert abs(sp - TABLE_4[int(force)]) <= 0.01 + 1e-12, (force, sp)
        ref = reference_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=force)
        assert abs(ref.specific_power(THESIS["friction_area_mm2"]) - TABLE_4[int(force)]) <= 0.01 + 1e-12
        assert rel_err(sp, ref.specific_power()) <= E_TOL


def test_cone_diameter_60_to_100_mm_cut():
    # Section 5.2.3 reads "23 %" off Fig. 5-8; the model gives 21.6-21.8 % (SEED_NOTES)
    # "for any starting engine speed difference".
    deficits = np.arange(10.0, 500.0 + 1e-9, 10.0)
    n = deficits.size
    df = synchrosim.solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0,
                                 "delta_rpm": np.tile(deficits, 2), "fork_force_n": 1500.0,
                                 "cone_diameter_mm": np.repeat([60.0, 100.0], n)})
    t60, t100 = df["t_sync_s"].to_numpy()[:n], df["t_sync_s"].to_numpy()[n:]
    cut = 100.0 * (1.0 - t100 / t60)
    assert np.all(np.round(cut, 1) >= 21.6) and np.all(np.round(cut, 1) <= 21.8), cut
    for d in (10.0, 500.0):
        r60 = reference_shift(1, 2, engine_rpm=9000, delta_rpm=d, fork_force_n=1500, cone_diameter_mm=60)
        r100 = reference_shift(1, 2, engine_rpm=9000, delta_rpm=d, fork_force_n=1500, cone_diameter_mm=100)
        i = int(np.flatnonzero(deficits == d)[0])
        assert abs(cut[i] - 100.0 * (1.0 - r100.t_sync / r60.t_sync)) <= 1e-7


# --------------------------------------------------------------------------- 4./5. ODE solver

ODE_CASES = {
    "fig5_4": dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500),
    "case6_4_up": dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=100, fork_force_n=2000),
    "case6_4_down": dict(shift_from=2, shift_to=1, engine_rpm=2000, delta_rpm=100, fork_force_n=2000),
    "sub_ms": dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=0.01, fork_force_n=1500),
    "seconds": dict(shift_from=2, shift_to=1, engine_rpm=1500, delta_rpm=100, fork_force_n=1000),
    "zero_force": dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=300, fork_force_n=0),
    "top_gears": dict(shift_from=6, shift_to=7, engine_rpm=7000, delta_rpm=400, fork_force_n=3500,
                      mu_cone=0.15, cone_diameter_mm=110, n_cones=4),
    "down_7_3": dict(shift_from=7, shift_to=3, engine_rpm=2500, delta_rpm=600, fork_force_n=4500,
                     mu_cone=0.08, cone_diameter_mm=70, n_cones=2),
}


@pytest.fixture(scope="module")
def ode_pairs():
    out = {}
    for name, c in ODE_CASES.items():
        out[name] = (shift(**c, solver="ode"), shift(**c, solver="closed_form"),
                     reference_shift(**c, horizon_s=10.0))
    return out


def test_ode_cases_are_what_they_claim(ode_pairs):
    assert all(p[1].status == "synced" for p in ode_pairs.values())
    assert ode_pairs["sub_ms"][1].t_sync < 1e-3
    assert ode_pairs["seconds"][1].t_sync > 1.0


@pytest.mark.parametrize("name", sorted(ODE_CASES))
def test_ode_matches_closed_form(ode_pairs, name):
    """solver="ode" vs "closed_form": t_sync, end speeds and the integrated energies
    to 1e-9 relative (Eq. (20)'s energy_dissipated is checked in the energy-balance test)."""
    ode, cf, ref = ode_pairs[name]
    assert ode.status == cf.status == "synced"
    assert rel_err(ode.t_sync, cf.t_sync) <= T_TOL
    assert rel_err(ode.omega_gear_end, cf.omega_gear_end) <= T_TOL
    assert rel_err(ode.omega_hub_end, cf.omega_hub_end) <= T_TOL
    for k in ("cone_friction_energy", "fork_loss_energy", "engine_drag_energy", "car_drag_energy"):
        a, b = getattr(ode.energies, k), getattr(cf.energies, k)
        assert rel_err(a, b, floor=1e-12) <= T_TOL, (k, a, b)
    # both against the reference
    assert rel_err(cf.t_sync, ref.t_sync) <= T_TOL
    assert rel_err(ode.t_sync, ref.t_sync) <= T_TOL


@pytest.mark.parametrize("name", sorted(ODE_CASES))
def test_ode_energy_balance_eq20(ode_pairs, name):
    """ODE result: Eq. (20) energy_dissipated = cone friction + fork loss to 1e-9 relative.

    Eq. (20) is a difference of kinetic energies of ~3e5 J; the balance holds to
    1e-9 relative only if the speed changes are kept to better than 1e-9 of
    E_dis / (J w). The closed form and the reference (which integrates speed
    increments) meet it for every case here, including the 0.01 rpm shift.
    Zero-force shifts dissipate nothing (checked absolutely, to 1e-9 J).
    """
    ode, cf, ref = ode_pairs[name]
    for r in (ode, cf):
        e = r.energies
        heat = e.cone_friction_energy + e.fork_loss_energy
        if ODE_CASES[name]["fork_force_n"] == 0:
            assert heat == 0.0 and abs(e.energy_dissipated) <= 1e-9
        else:
            assert rel_err(e.energy_dissipated, heat) <= T_TOL, (r.solver, e.energy_dissipated, heat)


@pytest.mark.parametrize("name", sorted(ODE_CASES))
def test_closed_form_energies_match_reference(ode_pairs, name):
    """Closed-form energies vs the reference's integrated energies, 1e-8 relative."""
    _, cf, ref = ode_pairs[name]
    for k in ENERGY_FIELDS:
        a, b = getattr(cf.energies, k), getattr(ref, k)
        assert rel_err(a, b, floor=energy_floor(ref, k)) <= E_TOL, (k, a, b)
    # Eq. (20) also against the reference's cone + fork heat (no cancellation)
    assert rel_err(cf.energies.energy_dissipated, ref.heat,
                   floor=energy_floor(ref, "energy_dissipated")) <= E_TOL
    assert rel_err(cf.energies.cone_friction_energy + cf.energies.fork_loss_energy, ref.heat,
                   floor=1e-9) <= E_TOL
    if ref.t_sync > 0 and ODE_CASES[name]["fork_force_n"] > 0:
        assert rel_err(cf.energies.specific_power, ref.specific_power()) <= E_TOL
        assert rel_err(cf.energies.cone_specific_power,
                       ref.cone_friction_energy / (ref.friction_area_mm2 * ref.t_sync)) <= E_TOL


def test_ode_time_varying_force_matches_reference():
    """The ODE path with a force table (kinks at the points) and a callable, vs the reference."""
    times, forces = [0.0, 0.005, 0.02], [0.0, 2500.0, 1200.0]

    def table(t):
        return float(np.interp(t, times, forces))

    def smooth(t):
        return 1500.0 * (1.0 - math.exp(-t / 0.004))

    for fn, given, bps in ((table, (times, forces), times), (smooth, smooth, ())):
        r = shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=given)
        ref = reference_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=fn, breakpoints=bps)
        # issue 9: a table runs the batched event solver, a function the ODE solver (both were "ode")
        assert r.solver == ("ode" if fn is smooth else "batched") and r.status == ref.status == "synced"
        assert rel_err(r.t_sync, ref.t_sync) <= T_TOL
        for k in ("cone_friction_energy", "fork_loss_energy", "engine_drag_energy", "car_drag_energy"):
            assert rel_err(getattr(r.energies, k), getattr(ref, k)) <= T_TOL, k


def test_ode_status_agrees_with_closed_form_beyond_horizon():
    """A constant-force shift that can never synchronize is 'never_synchronizes' whichever
    solver runs it, also when the stop comes after the horizon.

    Downshift 2->1 from 2000 rpm, 500 rpm, no fork force: the engine (gear side)
    stops at 0.6265 s without meeting the hub. At Appendix C's 0.51 s horizon
    the closed form says never_synchronizes; by the documented statuses
    ('not_synced_within_horizon' = the speeds meet only after the horizon) so
    must the ODE solver.
    """
    c = dict(shift_from=2, shift_to=1, engine_rpm=2000, delta_rpm=500, fork_force_n=0)
    ref = reference_shift(**c, horizon_s=1e4)
    assert ref.status == "gear_stopped" and 0.51 < ref.t_event < 0.63
    cf = shift(**c, horizon_s=APPENDIX_C_HORIZON, solver="closed_form")
    ode = shift(**c, horizon_s=APPENDIX_C_HORIZON, solver="ode")
    assert cf.status == "never_synchronizes"
    assert ode.status == cf.status, (ode.status, ode.reason)


# --------------------------------------------------------------------------- 6. edge cases

@pytest.mark.parametrize("solver", ["closed_form", "ode"])
def test_zero_deficit_is_synced_at_time_zero(solver):
    # SEED_NOTES 7: Appendix C never fires its event here; the answer is 0 s.
    for c in (dict(shift_from=1, shift_to=2, engine_rpm=9000), dict(shift_from=2, shift_to=1, engine_rpm=2000)):
        r = shift(**c, delta_rpm=0.0, fork_force_n=1500, solver=solver)
        assert r.status == "synced" and r.t_sync == 0.0 and r.t_end == 0.0
        assert r.energies.cone_friction_energy == 0.0 and r.energies.energy_dissipated == 0.0
        assert math.isnan(r.energies.specific_power)
    df = synchrosim.solve_batch({"shift_from": [1, 2], "shift_to": [2, 1], "engine_rpm": [9000.0, 2000.0],
                                 "delta_rpm": 0.0, "fork_force_n": 1500.0})
    assert list(df["status"]) == ["synced", "synced"] and list(df["t_sync_s"]) == [0.0, 0.0]


@pytest.mark.parametrize("delta_rpm", [0.01, 0.5, 3.0, 7.0])
def test_sync_inside_first_millisecond_is_found(delta_rpm):
    # SEED_NOTES 4: Appendix C in Octave misses an event inside its first 1 ms output step.
    ref = reference_shift(1, 2, engine_rpm=9000, delta_rpm=delta_rpm, fork_force_n=1500)
    assert ref.synced and 0 < ref.t_sync < 1e-3
    for solver in ("closed_form", "ode"):
        r = shift(1, 2, engine_rpm=9000, delta_rpm=delta_rpm, fork_force_n=1500,
                  horizon_s=APPENDIX_C_HORIZON, solver=solver)
        assert r.status == "synced" and rel_err(r.t_sync, ref.t_sync) <= T_TOL
    df = synchrosim.solve_batch({"shift_from": [1], "shift_to": [2], "engine_rpm": [9000.0],
                                 "delta_rpm": [delta_rpm], "fork_force_n": [1500.0]},
                                horizon_s=APPENDIX_C_HORIZON)
    assert df["status"].iloc[0] == "synced" and rel_err(df["t_sync_s"].iloc[0], ref.t_sync) <= T_TOL


def test_horizon_is_never_reported_as_t_sync():
    seconds = ODE_CASES["seconds"]                      # meets after ~2.75 s
    never = dict(shift_from=2, shift_to=1, engine_rpm=2000, delta_rpm=500, fork_force_n=0)
    t_true = reference_shift(**seconds, horizon_s=10.0).t_sync
    assert t_true > APPENDIX_C_HORIZON
    for solver in ("closed_form", "ode"):
        r = shift(**seconds, horizon_s=APPENDIX_C_HORIZON, solver=solver)
        assert r.status == "not_synced_within_horizon" and r.t_sync is None
        assert r.t_end == APPENDIX_C_HORIZON
        r = shift(**never, horizon_s=APPENDIX_C_HORIZON, solver=solver)
        assert r.status != "synced" and r.t_sync is None
        # just before / just after the true sync time
        r = shift(**seconds, horizon_s=t_true * (1 - 1e-7), solver=solver)
        assert r.status == "not_synced_within_horizon" and r.t_sync is None
        r = shift(**seconds, horizon_s=t_true * (1 + 1e-7), solver=solver)
        assert r.status == "synced" and rel_err(r.t_sync, t_true) <= T_TOL
    df = synchrosim.solve_batch(pd.DataFrame([seconds, never]), horizon_s=APPENDIX_C_HORIZON)
    assert list(df["status"]) == ["not_synced_within_horizon", "never_synchronizes"]
    assert df["t_sync_s"].isna().all()
    assert status_at(reference_shift(**seconds, horizon_s=10.0), APPENDIX_C_HORIZON) == "horizon"
