"""The clutchless shift with speed control (issue 13): models/assist.py and assist.py against exact
references: the closed form of the cone phase (no torque source), the kinetic energy of two inertias
(drag-free), the linear loop's matrix exponential (the controller below its torque limit), the energy
balance."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import expm

import synchrosim as ss
from synchrosim.assist import assist_parameters, full_speed_change_rpm, simulate_assisted_shift
from synchrosim.errors import InputError
from synchrosim.model import RPM, shift_coefficients
from synchrosim.params import load_params
from synchrosim.params.assist_set import load_assist
from synchrosim.solvers import generic


def _coefficients(ps, a, b, rpm, delta):
    syn = ps.synchronizer
    return shift_coefficients(ps, np.array([a]), np.array([b]), np.array([rpm * RPM]), np.array([delta * RPM]),
                              np.array([syn.mu_cone]), np.array([syn.cone_diameter]), np.array([syn.n_cones]))


def _drag_free():
    return load_params().replace(vehicle={"engine_coulomb_drag": 0.0, "engine_viscous_drag": 0.0,
                                          "car_drag_quadratic": 0.0, "car_drag_linear": 0.0,
                                          "car_drag_constant": 0.0},
                                 synchronizer={"mu_fork": 0.0})


@pytest.mark.parametrize("gears, rpm, delta, force", [((1, 2), 9000, 500, 1500), ((2, 1), 2000, 500, 2500),
                                                      ((3, 4), 7000, 300, 800)])
def test_a_handover_at_the_start_is_the_cone_phase(gears, rpm, delta, force):
    """A residual above the whole deficit hands over at t = 0 and the source lets go: the run is the
    thesis's cone phase (Appendix C), t_sync and the energies the closed form's to 1e-9."""
    ref = ss.simulate_shift(*gears, engine_rpm=rpm, delta_rpm=delta, fork_force_n=force)
    r = simulate_assisted_shift(*gears, engine_rpm=rpm, delta_rpm=delta, fork_force_n=force, handover_rpm=10000)
    assert r.assist["t_speed_match_s"] == 0.0 and r.assist["assist_energy_j"] == 0.0
    assert r.assist["residual_rpm_at_handover"] == pytest.approx(delta, rel=1e-12)
    assert r.t_sync == pytest.approx(ref.t_sync, rel=1e-9)
    for k in ("cone_friction_energy", "fork_loss_energy", "engine_drag_energy", "car_drag_energy"):
        assert getattr(r.energies, k) == pytest.approx(getattr(ref.energies, k), rel=1e-8), k


@pytest.mark.parametrize("source, gears, rpm", [("motor", (1, 2), 9000), ("motor", (2, 1), 2000),
                                                ("engine", (2, 1), 3000)])
def test_drag_free_friction_energy_is_the_kinetic_energy_of_the_residual(source, gears, rpm):
    """Drag-free, fork-loss-free inertias, constant cone torque: the cone's friction energy is
    1/2 J_eq dw^2, J_eq = J_g J_h / (J_g + J_h), dw the gap at the handover (the source lets go there),
    within 1e-9 (issue 13)."""
    ps = _drag_free()
    r = simulate_assisted_shift(*gears, engine_rpm=rpm, fork_force_n=1500, params=ps, assist=source,
                                handover_rpm=80)
    assert r.synced and r.assist["t_speed_match_s"] > 0.0
    c = _coefficients(ps, *gears, rpm, 100)
    jg, jh = float(c.gear_inertia[0]), float(c.hub_inertia)
    dw = r.assist["residual_rpm_at_handover"] * RPM / float(c.ratio_to[0])
    assert r.energies.cone_friction_energy == pytest.approx(0.5 * jg * jh / (jg + jh) * dw * dw, rel=1e-9)
    assert r.energies.fork_loss_energy == 0.0
    assert abs(r.assist["energy_residual_j"]) <= 1e-9 * abs(r.assist["assist_energy_j"])


def test_the_controller_follows_the_linear_loop_below_its_limit():
    """Drag-free, the PI controller far from its torque limit: the gap, the torque, the integral and the
    sensed gap are x' = A x with A the loop's (gap' = T / J_g; T' = (-K_p gs - K_i I - T) / tau; I' = gs;
    gs' = (g - gs) / tau_s): the trace equals expm(A t) x0 within 1e-9 of the initial gap."""
    ps = _drag_free()
    c = _coefficients(ps, 1, 2, 3000, 20)                   # a small gap: the torque stays far below 1e5 N m
    values = load_assist()
    values["motor"]["base_speed"] = 3000.0                  # constant torque over the run
    model, P, _ = assist_parameters(ps, c, np.array([0.1]), "motor", values, torque_max=1e5, handover_rpm=1e-3)
    p = {n: float(P[0, model.parameter_index(n)]) for n in ("gear_inertia", "kp", "ki", "time_constant",
                                                            "sensor_lag", "gap0")}
    t = np.linspace(0.0, 0.08, 81)
    run = generic.solve(model, P, 0.0, 0.08, trace_times=t)
    assert run.status[0] == "not_synced_within_horizon"     # still matching at the horizon: linear all along
    A = np.array([[0.0, 1.0 / p["gear_inertia"], 0.0, 0.0],
                  [0.0, -1.0 / p["time_constant"], -p["ki"] / p["time_constant"], -p["kp"] / p["time_constant"]],
                  [0.0, 0.0, 0.0, 1.0],
                  [1.0 / p["sensor_lag"], 0.0, 0.0, -1.0 / p["sensor_lag"]]])
    x0 = np.array([p["gap0"], 0.0, 0.0, p["gap0"]])
    ref = np.array([expm(A * tk) @ x0 for tk in t])
    tr = run.traces
    assert np.max(np.abs(tr["gap"][0] - ref[:, 0])) <= 1e-9 * p["gap0"]
    assert np.max(np.abs(tr["sensed_gap"][0] - ref[:, 3])) <= 1e-9 * p["gap0"]
    assert np.max(np.abs(tr["assist_torque"][0] - ref[:, 1])) <= 1e-9 * np.max(np.abs(ref[:, 1]))
    assert np.max(np.abs(ref[:, 1])) < 1e4 and abs(ref[-1, 0]) < 0.2 * p["gap0"]   # it acts, unsaturated


def test_torque_limit_and_base_speed_bound_the_source():
    """The source's torque never exceeds its limit, which falls as constant power above the base speed."""
    r = simulate_assisted_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist_torque_nm=120, n_points=2000)
    tq = r.assist_traces["assist_torque_nm"]
    n = r.assist_traces["engine_rpm"]
    base = load_assist()["motor"]["base_speed"] / RPM
    limit = 120.0 * np.minimum(1.0, base / n)
    assert np.all(np.abs(tq) <= limit * (1 + 1e-9) + 1e-9)
    assert np.max(np.abs(tq) / limit) > 0.99                    # it saturates: the upshift needs full torque
    # less torque, a longer speed matching
    weak = simulate_assisted_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist_torque_nm=60)
    assert weak.assist["t_speed_match_s"] > r.assist["t_speed_match_s"]


def test_timeline_and_json():
    r = simulate_assisted_shift(2, 1, engine_rpm=2000, fork_force_n=1500)
    a = r.assist
    assert a["t_total_s"] == pytest.approx(a["t_ramp_down_s"] + a["t_speed_match_s"] + a["t_sync_s"]
                                           + a["t_ramp_up_s"], rel=1e-12)
    assert a["torque_hole_nms"] == pytest.approx(a["drive_torque_nm"] * (a["t_ramp_down_s"] / 2 + a["t_speed_match_s"]
                                                                        + a["t_sync_s"] + a["t_ramp_up_s"] / 2))
    assert r.inputs["delta_rpm"] == pytest.approx(full_speed_change_rpm(load_params(), 2, 1, 2000), rel=1e-12)
    out = subprocess.run([sys.executable, "-m", "synchrosim.cli", "shift", "--from", "2", "--to", "1",
                          "--engine-rpm", "2000", "--force", "1500", "--assist", "motor", "--json"],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    for k in ("t_speed_match_s", "t_sync_s", "t_total_s", "residual_rpm_at_handover", "cone_friction_energy_j",
              "energy_dissipated_j"):
        assert d[k] == pytest.approx(r.to_dict()[k], rel=1e-12), k
    bad = subprocess.run([sys.executable, "-m", "synchrosim.cli", "shift", "--assist", "motor", "--handover-rpm",
                          "-5"], capture_output=True, text=True)
    assert bad.returncode == 2 and "handover_rpm = -5 rpm is outside the allowed range" in bad.stderr
    with pytest.raises(InputError, match="goes with assist|go with assist"):
        ss.simulate_shift(1, 2, handover_rpm=50)
    with pytest.raises(InputError, match="rate limit"):
        simulate_assisted_shift(1, 2, controller="time_optimal")


def test_time_optimal_controller_with_a_rate_limit(tmp_path):
    """The time-optimal law matches faster than the PI at the same torque limit, and its torque (engine
    shaft) never changes faster than the rate limit while it matches the speed (and reaches it)."""
    f = tmp_path / "a.toml"
    f.write_text('[motor]\nrate_limit = "5000 N*m/s"\n')
    pi = simulate_assisted_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist_file=str(f))
    to = simulate_assisted_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist_file=str(f),
                                 controller="time_optimal", n_points=4000)
    assert to.synced and to.assist["t_speed_match_s"] < pi.assist["t_speed_match_s"]
    tq, t = to.assist_traces["assist_torque_nm"], to.time
    match = t < to.assist["t_speed_match_s"]                 # at the handover the source lets go at once
    rate = np.abs(np.diff(tq[match]) / np.diff(t[match]))
    assert np.max(rate) <= 5000.0 * (1 + 1e-6) and np.max(rate) > 0.9 * 5000.0


# --------------------------------------------------------------------------- the design questions

def test_assist_map_rows_are_single_shifts_and_the_file_round_trips(tmp_path):
    """Every point of the map is simulate_assisted_shift at its torque and residual (same solver: 1e-12);
    the NetCDF file holds the same numbers with their units."""
    import xarray as xr

    from synchrosim.analyses.assist_map import assist_map, write_assist_map

    ds = assist_map(1, 2, torques_nm=[60.0, 200.0], handover_rpms=[50.0, 300.0], engine_rpm=9000,
                    fork_force_n=1500)
    for i, tq in enumerate([60.0, 200.0]):
        for j, h in enumerate([50.0, 300.0]):
            one = simulate_assisted_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist_torque_nm=tq,
                                          handover_rpm=h, traces=False)
            assert float(ds["t_sync_s"][i, j]) == pytest.approx(one.t_sync, rel=1e-12)
            assert float(ds["specific_power_w_mm2"][i, j]) == pytest.approx(one.energies.specific_power, rel=1e-12)
            assert float(ds["t_total_s"][i, j]) == pytest.approx(one.assist["t_total_s"], rel=1e-12)
    # a larger residual leaves the synchronizer more to do
    assert float(ds["cone_friction_energy_j"][1, 1]) > float(ds["cone_friction_energy_j"][1, 0])
    path = tmp_path / "map.nc"
    write_assist_map(ds, path)
    back = xr.open_dataset(path, engine="h5netcdf")
    np.testing.assert_array_equal(back["t_sync_s"].values, ds["t_sync_s"].values)
    assert back["specific_power_w_mm2"].attrs["units"] == "W/mm^2" and back.attrs["shift"] == "1->2"


def test_minimum_assist_torque_is_the_boundary():
    """The torque found meets the shift time; 2 % less does not (bisection to 1e-3)."""
    from synchrosim.analyses.assist_map import minimum_assist_torque

    ps = load_params()
    tq, row = minimum_assist_torque(ps, 1, 2, 9000, 1500, max_shift_time_s=0.36)
    assert row["t_total_s"] <= 0.36
    less = simulate_assisted_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist_torque_nm=0.98 * tq,
                                   traces=False)
    assert less.assist["t_total_s"] > 0.36
    assert minimum_assist_torque(ps, 1, 2, 9000, 1500, max_shift_time_s=0.2)[0] is None   # ramps alone take 0.2 s


def test_check_with_the_assist(tmp_path):
    """check --assist adds each shift's synchronizer after the handover and, with a maximum, the whole
    shift's time; the values are simulate_assisted_shift's at the design's start speeds."""
    out = subprocess.run([sys.executable, "-m", "synchrosim.cli", "check", "--assist", "motor",
                          "--max-shift-time-ms", "400", "--json"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    rows = {(c["name"], c["shift"]): c for c in d["checks"]}
    ps = load_params()
    one = simulate_assisted_shift(2, 1, engine_rpm=ps.design.downshift_engine_speed / RPM, traces=False)
    assert rows[("assisted_specific_power", "2->1")]["value"] == pytest.approx(one.energies.specific_power, rel=1e-9)
    assert rows[("shift_time", "2->1")]["value"] == pytest.approx(one.assist["t_total_s"], rel=1e-9)
    assert rows[("shift_time", "2->1")]["status"] == ("PASS" if one.assist["t_total_s"] < 0.4 * 0.9 else "WARN")
    bad = subprocess.run([sys.executable, "-m", "synchrosim.cli", "check", "--max-shift-time-ms", "400"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "goes with --assist" in bad.stderr


def test_assist_map_command(tmp_path):
    out = subprocess.run([sys.executable, "-m", "synchrosim.cli", "assist-map", "--from", "1", "--to", "2",
                          "--torque-nm", "50,150", "--handover-rpm", "50:250:3", "-o", str(tmp_path / "m.nc"),
                          "--plot", str(tmp_path / "m.png"), "--json"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert d["points"] == 6 and d["synced"] == 6 and (tmp_path / "m.png").stat().st_size > 10_000
    bad = subprocess.run([sys.executable, "-m", "synchrosim.cli", "assist-map", "--torque-nm=-5,10"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "assist_torque_nm = -5 is outside the allowed range" in bad.stderr


def test_a_saturated_pi_does_not_chatter_on_its_limit():
    """Regression: a 2->1 downshift from 5000 rpm held the PI at its (constant-power) limit for 0.6 s;
    conditional integration switched the integral on and off there and the solver ran out of steps
    (status invalid). With back-calculation it synchronizes, and the integral stays bounded: the command
    tracks the limit within a few per cent when the gap is small."""
    r = simulate_assisted_shift(2, 1, engine_rpm=5000, fork_force_n=1500, traces=False)
    assert r.synced and r.assist["t_speed_match_s"] > 0.3
    ps = load_params()
    c = _coefficients(ps, 2, 1, 5000, full_speed_change_rpm(ps, 2, 1, 5000))
    model, P, _ = assist_parameters(ps, c, np.array([0.1]), "motor", load_assist())
    run = generic.solve(model, P, 1500.0, 10.0)
    assert run.status[0] == "synced" and run.n_steps[0] < 2000


def test_minimum_torque_for_every_shift_and_its_command():
    from synchrosim.analyses.assist_map import minimum_assist_torque, minimum_assist_torques

    ps = load_params()
    rows = minimum_assist_torques(ps, max_shift_time_s=0.4, shifts=[(1, 2), (2, 1), (6, 7)])
    one, _ = minimum_assist_torque(ps, 1, 2, ps.design.upshift_engine_speed / RPM, ps.scenario.fork_force,
                                   max_shift_time_s=0.4)
    assert rows[0]["min_torque_nm"] == one and rows[0]["t_total_s"] <= 0.4
    assert rows[2]["min_torque_nm"] is None            # 6->7: Eq. 20's fork loss alone exceeds the limit
    out = subprocess.run([sys.executable, "-m", "synchrosim.cli", "assist-map", "--max-shift-time-ms", "400",
                          "--handover-rpm", "100", "--json"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    got = {r["shift"]: r["min_torque_nm"] for r in d["shifts"]}
    assert got["1->2"] == pytest.approx(one, rel=1e-12) and len(got) == 12
