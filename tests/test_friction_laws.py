"""Friction laws mu(v, p, T) of the cone (issue 12): the built-in laws on the two-inertia model with its
thermal nodes, users' laws, the [friction] section, the stick check, the batch's cone loads.

References: the closed form (thesis Appendix C, synchrosim.solvers.closed_form) where mu is constant;
scipy's Radau/DOP853 at rtol 1e-12 on the same equations written out here (Eqs. 1-2 and the two-node
heat balance of synchrosim.physics.heat) where it is not; exact bookkeeping (heat in = heat out).
"""

from __future__ import annotations

import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from reference_model import random_cases  # noqa: E402

import synchrosim as ss  # noqa: E402
from synchrosim import status as st  # noqa: E402
from synchrosim.errors import InputError, ParameterError  # noqa: E402
from synchrosim.model import RPM, shift_coefficients  # noqa: E402
from synchrosim.models import fit_friction_law, law_for  # noqa: E402
from synchrosim.models.two_inertia import GENERAL_MODEL  # noqa: E402
from synchrosim.params import load_params  # noqa: E402
from synchrosim.params.friction_laws import friction_spec  # noqa: E402
from synchrosim.params.phase_sets import load_thermal  # noqa: E402
from synchrosim.solvers import closed_form, generic  # noqa: E402

FIG54 = dict(engine_rpm=9000, delta_rpm=500, fork_force_n=1500)       # thesis Fig. 5-4
STRIBECK = {"mu_static": 0.13, "stribeck_speed": 0.5}


def _columns(cases):
    col = {k: np.array([c[k] for c in cases], dtype=float) for k in cases[0]}
    args = (col["shift_from"].astype(int), col["shift_to"].astype(int), col["engine_rpm"] * RPM,
            col["delta_rpm"] * RPM, col["mu_cone"], col["cone_diameter_mm"] * 1e-3, col["n_cones"])
    return col, args


def _constant(force):
    f = np.asarray(force, dtype=float)
    return np.zeros((f.size, 1)), f.reshape(-1, 1)


# --------------------------------------------------------------------------- constant laws change nothing

@pytest.mark.parametrize("law, extra", [("constant", {}), ("fitted", {"reference_temperature": 60.0}),
                                        ("stribeck", {"stribeck_speed": 2.0})])
def test_a_constant_law_gives_todays_results_to_the_bit(law, extra):
    """Every built-in law whose terms are zero is the constant mu_cone: the closed form runs, every
    number of the result is today's (issue 12: "with constant mu every result is identical")."""
    base = ss.simulate_shift(1, 2, **FIG54)
    again = ss.simulate_shift(1, 2, **FIG54, friction_law=law, friction_parameters=extra)
    a, b = base.to_dict(), again.to_dict()
    assert again.solver == "closed_form" and b.pop("friction_law")["law"] == law
    a.pop("friction_law")
    assert a == b
    np.testing.assert_array_equal(base.omega_gear, again.omega_gear)
    cases = {"shift_from": [1, 2, 3], "shift_to": [2, 1, 4], "engine_rpm": [9000, 2000, 5000],
             "delta_rpm": [500, 300, 200], "fork_force_n": [1500, 2500, 800]}
    d0 = ss.solve_batch(cases)
    d1 = ss.solve_batch(cases, friction_law=law, friction_parameters=extra)
    assert d0.equals(d1)


def test_general_model_with_constant_coefficients_is_the_closed_form():
    """The built-in laws' model with every term zero: 300 random shifts, both directions, all gear pairs;
    statuses the closed form's, t_sync within 1e-9 relative (issue 9's tolerance)."""
    cases = random_cases(300, seed=1201)
    col, args = _columns(cases)
    pset = load_params()
    law, vals = law_for("constant")
    P = GENERAL_MODEL.scenario_parameters(pset, *args, **vals)
    run = generic.solve(GENERAL_MODEL, P, _constant(col["fork_force_n"]), 10.0)
    c = shift_coefficients(pset, *args)
    ref = closed_form.solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(col["fork_force_n"]), 10.0)
    synced = ref["status"] == st.SYNCED
    assert synced.sum() > 200
    np.testing.assert_array_equal(run.status_code[synced], ref["status"][synced])
    assert np.max(np.abs(run.t_sync[synced] / ref["t_sync"][synced] - 1.0)) <= 1e-9


def test_stribeck_with_a_huge_speed_is_the_closed_form_at_mu_static():
    """v_s = 1e7 m/s: exp(-(v/v_s)^2) = 1 within 1e-11 at v < 30 m/s, so mu = mu_static throughout: the
    closed form with the synchronization torque scaled by mu_static / mu_cone (Eq. 4 is linear in mu)."""
    cases = random_cases(120, seed=1202)
    col, args = _columns(cases)
    pset = load_params()
    k = 1.3
    law, vals = law_for(friction_spec("stribeck", mu_static=0.1, stribeck_speed=1.0))
    vals["mu_static"] = k * col["mu_cone"]
    vals["stribeck_speed"] = 1e7               # beyond a file's range (100 m/s): the model takes any
    P = GENERAL_MODEL.scenario_parameters(pset, *args, **vals)
    run = generic.solve(GENERAL_MODEL, P, _constant(col["fork_force_n"]), 10.0)
    c = shift_coefficients(pset, *args)
    a_g, b_g, j_g, ts, j_h, k2, k1, k0, tf = c.kernel_args(col["fork_force_n"])
    ref = closed_form.solve_constant_force(c.gap0, c.omega_hub0, a_g, b_g, j_g, k * ts, j_h, k2, k1, k0, tf, 10.0)
    synced = (ref["status"] == st.SYNCED) & (run.status_code == st.SYNCED)
    assert synced.sum() > 80 and np.array_equal(run.status_code == st.SYNCED, ref["status"] == st.SYNCED)
    assert np.max(np.abs(run.t_sync[synced] / ref["t_sync"][synced] - 1.0)) <= 1e-8


# --------------------------------------------------------------------------- an independent solver

def _scipy_reference(params, gears, engine_rpm, delta_rpm, force, mu_fn, thermal):
    """Eqs. 1-2 with tau_s = lever mu(v, p, T) F and the ring node C dT/dt = eta P - G (T - T_oil),
    written out and integrated by scipy's DOP853 at rtol 1e-12 to the sync event."""
    from synchrosim.physics.heat import effusivity, ring_share

    syn = params.synchronizer
    c = shift_coefficients(params, np.array([gears[0]]), np.array([gears[1]]), np.array([engine_rpm * RPM]),
                           np.array([delta_rpm * RPM]), np.array([syn.mu_cone]), np.array([syn.cone_diameter]),
                           np.array([syn.n_cones]))
    lever = float(c.sync_torque_per_force[0]) / syn.mu_cone
    a_g, b_g, j_g = float(c.gear_drag_linear[0]), float(c.gear_drag_constant[0]), float(c.gear_inertia[0])
    j_h, k2, k1, k0 = float(c.hub_inertia), float(c.hub_drag_quadratic), float(c.hub_drag_linear), \
        float(c.hub_drag_constant)
    tf = float(c.fork_torque_per_force) * force
    pressure = force / (math.sin(syn.cone_angle) * math.pi * syn.cone_diameter * syn.cone_width)
    th = thermal
    eta = float(ring_share(effusivity(th["ring_conductivity"], th["ring_density"], th["ring_specific_heat"]),
                           effusivity(th["cone_conductivity"], th["cone_density"], th["cone_specific_heat"])))
    oil = th["oil_temperature"]

    def rhs(t, y):
        wg, wh, temp, e = y
        gap = wg - wh
        ts = lever * mu_fn(abs(gap) * syn.cone_diameter / 2.0, pressure, temp) * force
        tdg = a_g * wg + b_g
        tdh = (k2 * wh + k1) * wh + k0
        power = ts * gap
        return [(-ts - tdg) / j_g, (ts - tf - tdh) / j_h,
                (eta * power - th["ring_cooling"] * (temp - oil)) / th["ring_capacity"], power]

    def sync(t, y):
        return (y[0] - y[1]) * (1.0 if c.gap0[0] > 0 else -1.0)
    sync.terminal, sync.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 10.0), [float(c.omega_gear0[0]), float(c.omega_hub0[0]), oil, 0.0],
                    method="DOP853", rtol=1e-12, atol=1e-12, events=sync)
    return float(sol.t_events[0][0]), sol.y_events[0][0]


@pytest.mark.parametrize("gears, rpm, law, values, mu_fn", [
    ((1, 2), 9000, "stribeck", STRIBECK,
     lambda v, p, T: 0.1 + (0.13 - 0.1) * math.exp(-(v / 0.5) ** 2)),
    ((2, 1), 2000, "log_speed", {"speed_log_slope": 0.008, "reference_speed": 1.0, "speed_floor": 0.05},
     lambda v, p, T: 0.1 + 0.008 * math.log(max(v, 0.05) / 1.0)),
    ((1, 2), 9000, "fitted", {"pressure_slope": -2e-9, "reference_pressure": 5e6, "temperature_slope": -0.02,
                              "reference_temperature": 80.0, "speed_log_slope": 0.004},
     lambda v, p, T: 0.1 + 0.004 * math.log(max(v, 0.01)) - 2e-9 * (p - 5e6) - 0.02 * (T - 80.0)),
])
def test_laws_match_an_independent_solver(gears, rpm, law, values, mu_fn):
    """Each built-in law against the equations integrated by scipy at rtol 1e-12: t_sync and the cone
    friction energy within 1e-8 (2e-8 for log_speed, whose floor is a kink of the right-hand side that the
    solver steps across without an event: measured 1.2e-8 on this 1.06 s downshift), mu at sync within
    1e-9. (The fitted case's temperature slope is exaggerated, -0.02/K, so that mu(T) within the shift
    shows.)"""
    pset = load_params()
    r = ss.simulate_shift(*gears, engine_rpm=rpm, delta_rpm=500, fork_force_n=1500, friction_law=law,
                          friction_parameters=values, n_points=50)
    t_ref, y_ref = _scipy_reference(pset, gears, rpm, 500, 1500.0, mu_fn, load_thermal())
    assert r.solver == "batched" and r.synced
    tol = 2e-8 if law == "log_speed" else 1e-8
    assert abs(r.t_sync / t_ref - 1.0) <= tol
    assert abs(r.energies.cone_friction_energy / y_ref[3] - 1.0) <= tol
    assert abs(r.mu_trace[-1] - mu_fn(0.0, 1500.0 / (math.sin(pset.synchronizer.cone_angle) * math.pi
                                                       * pset.synchronizer.cone_diameter
                                                       * pset.synchronizer.cone_width), y_ref[2])) <= 1e-9
    # the law's mu(T) moved: a constant law gives a different t_sync
    assert abs(r.t_sync / ss.simulate_shift(*gears, engine_rpm=rpm, delta_rpm=500, fork_force_n=1500).t_sync
               - 1.0) > 1e-4


def test_heat_is_conserved_and_the_ring_temperature_matches_the_traced_node():
    """Heat into ring, cone and oil equals the cone friction energy within 1e-9 relative (issue 12); the
    ring's bulk temperature at sync equals the node of synchrosim.physics.heat under the traced power
    (its exact piecewise-linear solution on 4000 points) within 1e-6 K."""
    pset = load_params()
    law, vals = law_for(friction_spec("stribeck", **STRIBECK))
    for gears, rpm, force in (((1, 2), 9000, 1500.0), ((2, 1), 2000, 2800.0), ((4, 5), 6000, 600.0)):
        args = (np.array([gears[0]]), np.array([gears[1]]), np.array([rpm * RPM]), np.array([400 * RPM]),
                np.array([0.1]), np.array([0.0841]), np.array([3]))
        P = GENERAL_MODEL.scenario_parameters(pset, *args, **vals)
        run = generic.solve(GENERAL_MODEL, P, force, 10.0)
        e = run.final["cone_friction_energy"][0]
        assert run.status[0] == "synced" and e > 1.0
        assert abs(run.final["heat_balance"][0]) <= 1e-9 * e
    r = ss.simulate_shift(1, 2, **FIG54, friction_law="stribeck", friction_parameters=STRIBECK, n_points=4000)
    tr = ss.cone_loads.shift_load_traces(r)
    from synchrosim.law_shift import solve_law_rows
    from synchrosim import scenario
    si = scenario.to_si({k: np.array([float(v)]) for k, v in r.inputs.items() if k != "friction_law"})
    run = solve_law_rows(friction_spec("stribeck", **STRIBECK), pset, si, 1500.0, 10.0)
    assert abs(tr["ring_bulk_temperature_c"][-1] - run.final["ring_temperature"][0]) <= 1e-6


# --------------------------------------------------------------------------- the stick phase

def test_stick_check_is_the_torque_that_keeps_the_speeds_together():
    """At sync both sides must decelerate alike: tau = J* (-tau_D,g / J_g + (tau_f + tau_D,h) / J_h)
    (Eqs. 1-2 with w_g' = w_h'); the cone holds it up to |lever| mu(0) F = |lever| mu_static F."""
    pset = load_params()
    r = ss.simulate_shift(1, 2, **FIG54, friction_law="stribeck", friction_parameters=STRIBECK)
    c = shift_coefficients(pset, np.array([1]), np.array([2]), np.array([9000 * RPM]), np.array([500 * RPM]),
                           np.array([0.1]), np.array([0.0841]), np.array([3]))
    w = r.omega_gear_end
    tdg = float(c.gear_drag_linear[0]) * w + float(c.gear_drag_constant[0])
    tdh = (float(c.hub_drag_quadratic) * w + float(c.hub_drag_linear)) * w + float(c.hub_drag_constant)
    jg, jh = float(c.gear_inertia[0]), float(c.hub_inertia)
    hold = jg * jh / (jg + jh) * (-tdg / jg + (float(c.fork_torque_per_force) * 1500 + tdh) / jh)
    assert r.stick["hold_torque_nm"] == pytest.approx(abs(hold), rel=1e-9)
    static = abs(float(c.sync_torque_per_force[0])) / 0.1 * 0.13 * 1500
    assert r.stick["static_torque_nm"] == pytest.approx(static, rel=1e-12)
    assert r.stick["holds"] is (abs(hold) <= static)
    weak = ss.simulate_shift(1, 2, **FIG54, friction_law="stribeck",
                             friction_parameters={"mu_static": 0.05, "stribeck_speed": 0.5})
    assert weak.stick["static_torque_nm"] < weak.stick["hold_torque_nm"] and weak.stick["holds"] is False
    assert "slips again" in weak.summary()


# --------------------------------------------------------------------------- users' laws

def test_a_users_function_and_a_module_law(tmp_path, monkeypatch):
    """A plain function of (v, p, T) and "module:name" naming a FrictionLaw with a parameter give the
    built-in law's results when they compute the same mu (same model, same solver: to 1e-12)."""
    ref = ss.simulate_shift(1, 2, **FIG54, friction_law="stribeck", friction_parameters=STRIBECK)
    fn = ss.simulate_shift(1, 2, **FIG54, friction_law=lambda v, p, T: 0.1 + 0.03 * math.exp(-(v / 0.5) ** 2))
    assert fn.t_sync == pytest.approx(ref.t_sync, rel=1e-12) and fn.friction == {"law": "<lambda>"} or \
        fn.friction["law"] == "user"
    (tmp_path / "my_laws.py").write_text(
        "import math\nfrom numba import njit\nfrom synchrosim.models import FrictionLaw, Parameter\n"
        "@njit\ndef _mu(v, p, T, q):\n    return q[0] + (q[1] - q[0]) * math.exp(-(v / 0.5) ** 2)\n"
        "law = FrictionLaw('mine', _mu, (Parameter('mu_cone', '-'), Parameter('mu_rest', '-')))\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = ss.simulate_shift(1, 2, **FIG54, friction_law="my_laws:law", friction_parameters={"mu_rest": 0.13})
    assert mod.t_sync == pytest.approx(ref.t_sync, rel=1e-12)
    with pytest.raises(InputError, match="law 'my_laws:law' has no such parameter; its parameters: "
                                         "mu_rest"):
        ss.simulate_shift(1, 2, **FIG54, friction_law="my_laws:law", friction_parameters={"mu_rst": 0.13})
    with pytest.raises(InputError, match="module 'nowhere_xyz' cannot be imported"):
        ss.simulate_shift(1, 2, **FIG54, friction_law="nowhere_xyz:law")


# --------------------------------------------------------------------------- files, CLI, errors

def test_friction_section_of_a_parameter_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('base = "antonini2016"\n[friction]\nlaw = "stribeck"\nmu_static = 0.13\n'
                 'stribeck_speed = "0.5 m/s"\n')
    r = ss.simulate_shift(1, 2, **FIG54, params=str(f))
    ref = ss.simulate_shift(1, 2, **FIG54, friction_law="stribeck", friction_parameters=STRIBECK)
    assert r.t_sync == ref.t_sync and r.to_dict()["friction_law"] == {"law": "stribeck", "mu_static": 0.13,
                                                                       "stribeck_speed_m_s": 0.5}
    for body, message in (('[friction]\nmu_static = 0.13\n', "needs law"),
                          ('[friction]\nlaw = "stribeck"\nstribeck_speed = 0.5\n', "needs its unit"),
                          ('[friction]\nlaw = "stribeck"\nmu_statc = 0.1\n', "did you mean 'mu_static'"),
                          ('[friction]\nlaw = "stribeck"\nstribeck_speed = "-1 m/s"\n', "outside the allowed range"),
                          ('[friction]\nlaw = "log_speed"\npressure_slope = "1 1/MPa"\n', "'fitted' takes every")):
        f.write_text('base = "antonini2016"\n' + body)
        with pytest.raises(ParameterError, match=message):
            load_params(str(f))


def test_shift_and_batch_commands_with_a_law(tmp_path):
    exe = [sys.executable, "-m", "synchrosim.cli"]
    out = subprocess.run(exe + ["shift", "--force", "1500", "--friction-law", "stribeck", "--law-param",
                                "mu_static=0.13", "--law-param", "stribeck_speed=0.5 m/s", "--json"],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    ref = ss.simulate_shift(1, 2, **FIG54, friction_law="stribeck", friction_parameters=STRIBECK)
    assert d["t_sync_s"] == ref.t_sync and d["stick_holds"] is True and d["mu_cone_end"] == pytest.approx(0.13)
    for key in ("max_cone_pressure_mpa", "friction_energy_per_area_j_mm2", "peak_friction_power_w_mm2",
                "ring_temperature_end_c", "peak_surface_temperature_c"):
        assert d[key] == pytest.approx(ref.cone_loads()[key], rel=1e-12)
    for args, message in ((["--friction-law", "strbeck"], "did you mean 'stribeck'"),
                          (["--law-param", "mu_static=0.1"], "needs --friction-law"),
                          (["--friction-law", "stribeck", "--law-param", "stribeck_speed=0.5"], "needs its unit")):
        bad = subprocess.run(exe + ["shift"] + args, capture_output=True, text=True)
        assert bad.returncode == 2 and message in bad.stderr and "Traceback" not in bad.stderr
    cases = tmp_path / "c.csv"
    cases.write_text("shift_from,shift_to,engine_rpm,delta_rpm,fork_force_n\n1,2,9000,500,1500\n"
                     "2,1,2000,500,2500\n1,2,9000,500,-5\n")
    res = tmp_path / "r.csv"
    subprocess.run(exe + ["batch", str(cases), "-o", str(res), "--friction-law", "stribeck", "--law-param",
                          "mu_static=0.13", "--law-param", "stribeck_speed=0.5 m/s", "--cone-loads"],
                   capture_output=True, text=True, check=True)
    import pandas as pd
    df = pd.read_csv(res)
    assert list(df["status"]) == ["synced", "synced", "invalid"]
    assert df["t_sync_s"][0] == pytest.approx(ref.t_sync, rel=1e-12)
    assert df["ring_temperature_end_c"][0] == pytest.approx(ref.cone_loads()["ring_temperature_end_c"], abs=1e-6)
    assert np.isnan(df["max_cone_pressure_mpa"][2])


def test_batch_cone_loads_against_the_traced_loads():
    """Steps under constant mu: the pressure, the energy per area and the peak power (at t = 0, the gap
    closing monotonically) are the traced loads' to 1e-9; the ring's end temperature within 1e-3 K and the
    peak surface temperature within 0.2 K of the traced Duhamel integral (the batch takes the power as a
    straight line with the run's peak and energy; measured at most 0.14 K over these shifts)."""
    cases = {"shift_from": [1, 2, 1, 3, 5], "shift_to": [2, 1, 2, 2, 6], "engine_rpm": [9000, 2000, 9000, 4000, 7000],
             "delta_rpm": [500, 500, 100, 300, 400], "fork_force_n": [1500, 2500, 1500, 2000, 900]}
    df = ss.solve_batch(cases, loads=True)
    for i in range(5):
        r = ss.simulate_shift(*(cases[k][i] for k in ("shift_from", "shift_to")), engine_rpm=cases["engine_rpm"][i],
                              delta_rpm=cases["delta_rpm"][i], fork_force_n=cases["fork_force_n"][i], n_points=4000)
        lo = r.cone_loads()
        for key in ("max_cone_pressure_mpa", "friction_energy_per_area_j_mm2", "peak_friction_power_w_mm2"):
            assert df[key][i] == pytest.approx(lo[key], rel=1e-9)
        assert abs(df["ring_temperature_end_c"][i] - lo["ring_temperature_end_c"]) <= 1e-3
        assert abs(df["peak_surface_temperature_c"][i] - lo["peak_surface_temperature_c"]) <= 0.2
    with pytest.raises(InputError, match="give loads=True"):
        ss.solve_batch(cases, material="carbon")


def test_fit_friction_law_recovers_its_coefficients():
    """Points made by the fitted form itself: least squares gives back its coefficients to 1e-12."""
    rng = np.random.default_rng(5)
    v, p, T = rng.uniform(0.05, 5, 40), rng.uniform(1e6, 1e7, 40), rng.uniform(60, 140, 40)
    mu = 0.11 + 0.006 * np.log(v / 1.0) - 3e-9 * (p - 0.0) - 0.0015 * (T - 80.0)
    spec, mu0 = fit_friction_law(v, p, T, mu)
    assert mu0 == pytest.approx(0.11, abs=1e-12)
    assert spec.values["speed_log_slope"] == pytest.approx(0.006, abs=1e-12)
    assert spec.values["pressure_slope"] == pytest.approx(-3e-9, abs=1e-18)
    assert spec.values["temperature_slope"] == pytest.approx(-0.0015, abs=1e-12)
    with pytest.raises(InputError, match="singular"):
        fit_friction_law(v, p, np.full(40, 80.0), mu)


# --------------------------------------------------------------------------- the whole engagement

def test_engagement_blocking_phase_under_a_law_is_the_cone_phase():
    """With a massless start (no travel, no detent, the ring indexed) the blocking phase is the cone phase
    from t = 0 (tests/test_engagement.py's case for constant mu): under the Stribeck law too, t_sync
    equals simulate_shift's under the same law to 1e-9, and differs from the constant law's."""
    from synchrosim.params.phase_sets import load_engagement_design

    design = {"free_travel": 0.0, "detent_peak_force": 0.0,
              "ring_angle0": load_engagement_design()["ring_clearance"]}
    for gears, rpm, force in (((1, 2), 9000, 1500), ((2, 1), 4000, 3000)):
        kw = dict(engine_rpm=rpm, delta_rpm=500, fork_force_n=force, friction_law="stribeck",
                  friction_parameters=STRIBECK)
        e = ss.simulate_engagement(*gears, traces=False, design=design, horizon_s=5.0, **kw)
        s = ss.simulate_shift(*gears, traces=False, **kw)
        assert e.t_sync_s == pytest.approx(s.t_sync, rel=1e-9, abs=0)
        assert e.to_dict()["friction_law"]["law"] == "stribeck"
        plain = ss.simulate_engagement(*gears, traces=False, design=design, horizon_s=5.0, engine_rpm=rpm,
                                       delta_rpm=500, fork_force_n=force)
        assert abs(plain.t_sync_s / e.t_sync_s - 1.0) > 1e-3
    with pytest.raises(InputError, match="built-in friction laws"):
        ss.simulate_engagement(1, 2, friction_law=lambda v, p, T: 0.1)
    cases = {"shift_from": [1, 2], "shift_to": [2, 1], "engine_rpm": [9000, 4000], "delta_rpm": [500, 500],
             "fork_force_n": [1500, 3000]}
    df = ss.solve_batch(cases, model="engagement", friction_law="stribeck", friction_parameters=STRIBECK)
    for i in range(2):
        one = ss.simulate_engagement(cases["shift_from"][i], cases["shift_to"][i], traces=False,
                                     engine_rpm=cases["engine_rpm"][i], delta_rpm=500,
                                     fork_force_n=cases["fork_force_n"][i], friction_law="stribeck",
                                     friction_parameters=STRIBECK)
        assert df["status"][i] == one.status and df["t_sync_s"][i] == pytest.approx(one.t_sync_s, rel=1e-9)


def test_users_law_mistakes_are_clear(tmp_path, monkeypatch):
    (tmp_path / "bad_laws.py").write_text(
        "import math\nfrom numba import njit\nfrom synchrosim.models import FrictionLaw, Parameter\n"
        "@njit\ndef _mu(v, p, T, q):\n    return q[0] + q[1] * (T - 80.0)\n"
        "law = FrictionLaw('hot', _mu, (Parameter('mu_cone', '-'), Parameter('fade', '1/K')))\n"
        "def negative(v, p, T):\n    return -0.1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(InputError, match="takes mu_cone from the scenario"):
        ss.simulate_shift(1, 2, **FIG54, friction_law="bad_laws:law", friction_parameters={"mu_cone": 0.12})
    with pytest.raises(InputError, match="mu = -0.1 .* must be a finite number >= 0"):
        ss.simulate_shift(1, 2, **FIG54, friction_law="bad_laws:negative")
    with pytest.raises(InputError, match="numba can compile"):
        ss.simulate_shift(1, 2, **FIG54, friction_law="os:getcwd")
    # a parameter of a user's law may carry its unit; a number is in the law's own unit
    a = ss.simulate_shift(1, 2, **FIG54, friction_law="bad_laws:law", friction_parameters={"fade": "-0.01 1/K"})
    b = ss.simulate_shift(1, 2, **FIG54, friction_law="bad_laws:law", friction_parameters={"fade": -0.01})
    assert a.t_sync == b.t_sync and a.t_sync > ss.simulate_shift(1, 2, **FIG54).t_sync
    no_width = load_params().replace(synchronizer={"cone_width": None, "friction_area": 0.00725})
    with pytest.raises(InputError, match="synchronizer.cone_width"):
        ss.simulate_shift(1, 2, **FIG54, params=no_width, friction_law="fitted",
                          friction_parameters={"pressure_slope": -1e-9})


def test_a_law_batch_does_not_report_a_lowest_engine_speed_it_does_not_know():
    """Under a friction law the gear speed is not the solution of its own one-way equation (mu follows the gap):
    on this downshift below its threshold force it dips inside the run, for a step as for a ramp
    (simulate_shift's traces show it). The batch does not trace the run: its engine_rpm_min is NaN, not the
    end speed it used to report."""
    import math

    from synchrosim import simulate_shift, solve_batch

    law = dict(friction_law="stribeck", friction_parameters={"mu_static": 0.13, "stribeck_speed": 0.5})
    df = solve_batch({"shift_from": [3, 3], "shift_to": [2, 2], "engine_rpm": 2500.0, "delta_rpm": 500.0,
                      "fork_force_n": 800.0, "force_rise_ms": [0.0, 300.0]}, **law)
    for k, rise in enumerate((0.0, 300.0)):
        one = simulate_shift(3, 2, engine_rpm=2500, delta_rpm=500, fork_force_n=800, force_rise_ms=rise, **law)
        assert one.engine_rpm_min < df["engine_rpm_end"][k] - 1.0      # the dip the end speed would hide
        assert math.isnan(df["engine_rpm_min"][k])
    # the constant law keeps its exact lowest speed (its gear speed moves one way)
    const = solve_batch({"shift_from": [3], "shift_to": [2], "engine_rpm": 2500.0, "delta_rpm": 500.0,
                         "fork_force_n": 800.0})
    assert const["engine_rpm_min"][0] == pytest.approx(
        simulate_shift(3, 2, engine_rpm=2500, delta_rpm=500, fork_force_n=800).engine_rpm_min, rel=1e-9)


def test_batch_material_without_cone_loads_exits_2(tmp_path, capsys):
    from cli_helpers import assert_user_error, call

    cases = tmp_path / "c.csv"
    cases.write_text("shift_from,shift_to\n1,2\n")
    rc, out, err = call(capsys, "batch", cases, "-o", tmp_path / "o.csv", "--material", "brass")
    assert_user_error(rc, err, "--material", "--cone-loads")
    rc, out, err = call(capsys, "batch", cases, "-o", tmp_path / "o.csv", "--cone-loads", "--model", "engagement")
    assert_user_error(rc, err, "--cone-loads", "--model cone")
