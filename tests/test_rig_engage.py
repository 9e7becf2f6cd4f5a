"""Engagement validation (synchrosim.rig.engage), thesis Section 4, Figs. 4-1 to 4-4.

The model is J w' = -tau_s(F) - tau_f(F) - D w - tau_C (SEED_NOTES 3) with
Table 2's synchronizers and Table 1's spindle. On synthetic engagement
records made with that model, the validation must recover the
synchronization time within 1 %.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from synchrosim.errors import InputError
from synchrosim.rig.engage import force_onset, load_rig_configuration, measured_sync_time, validate_engagement
from synchrosim.rig.identification import identify_runs
from synchrosim.rig.records import record_from_arrays
from synchrosim.rig.synthetic import synth_engagement, synth_pull

CASES = [("low", 1), ("low", 2), ("high", 1), ("high", 2)]          # Figs. 4-1, 4-2, 4-3, 4-4


@pytest.mark.parametrize("cfg,sync", CASES)
def test_sync_time_recovered_within_one_percent(cfg, sync):
    for seed in range(3):
        rec = synth_engagement(cfg, sync, seed=seed)
        v = validate_engagement(rec, sync, cfg)
        true = rec.metadata["truth"]["t_sync_s"] - v.force_onset
        assert v.synced
        assert abs(v.t_sync_simulated / true - 1) < 0.01                 # the model reproduces the event
        assert abs(v.t_sync_measured / true - 1) < 0.01                  # the record shows it
        assert abs(v.sync_time_error_pct) < 1.0
        assert v.rms_speed_error < 0.15                                  # about the 0.05 rad/s noise
        assert v.rms_speed_error_without_fork > v.rms_speed_error
        assert v.sync_detection == "angle"


def test_fork_torque_effect():
    # leaving out tau_f (Eq. 8) lengthens the synchronization; thesis 4.2: "an extra 5 %" for Fig. 4-4 (high, #2)
    v = validate_engagement(synth_engagement("high", 2, seed=1), 2, "high")
    assert v.t_sync_without_fork > v.t_sync_simulated
    assert 3.0 < v.fork_torque_effect_pct < 8.0
    # with little drag (gearbox disengaged) the fork torque's share of the braking is larger
    low = validate_engagement(synth_engagement("low", 2, seed=1), 2, "low")
    assert low.fork_torque_effect_pct > v.fork_torque_effect_pct
    # tau_f / tau_s per newton, Table 2 #2: 0.12 * 32.5 mm against 0.13 * 21.7 mm / sin 6.7 deg
    assert v.fork_torque_per_force / v.cone_torque_per_force == pytest.approx(
        0.12 * 0.0325 / (0.13 * 0.0217 / np.sin(np.radians(6.7))))


def test_wrong_synchronizer_is_detected():
    # the smaller synchronizer #2 brakes less: simulated with #2 the record of #1 synchronizes late
    rec = synth_engagement("low", 1, seed=2)
    v = validate_engagement(rec, 2, "low")
    assert v.sync_time_error_pct > 5.0


def test_config_from_an_identification(tmp_path):
    runs = identify_runs([synth_pull("high", seed=i) for i in range(3)])
    rec = synth_engagement("high", 1, seed=4)
    v = validate_engagement(rec, 1, runs)
    assert abs(v.sync_time_error_pct) < 1.0
    path = tmp_path / "identified.json"
    path.write_text(json.dumps(runs.to_dict()))
    cfg = load_rig_configuration(path)
    assert cfg.inertia == pytest.approx(runs.inertia) and cfg.coulomb_torque == pytest.approx(runs.coulomb_torque)
    v2 = validate_engagement(rec, 1, str(path))
    assert v2.t_sync_simulated == pytest.approx(v.t_sync_simulated)
    assert v2.configuration_name == "identified.json"


def test_config_from_toml_with_units(tmp_path):
    p = tmp_path / "spindle.toml"
    p.write_text('[spindle]\ninertia = "0.0429 kg*m^2"\nviscous_drag = "0.026 kg*m^2/s"\ncoulomb_torque = 0.18\n')
    cfg = load_rig_configuration(p)
    assert (cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque) == pytest.approx((0.0429, 0.026, 0.18))
    bad = tmp_path / "bad.toml"
    bad.write_text("inertia = -1.0\nviscous_drag = 0.026\ncoulomb_torque = 0.18\n")
    with pytest.raises(InputError, match="inertia = -1.0 is outside the allowed range"):
        load_rig_configuration(bad)


@pytest.mark.parametrize("source,match", [("medium", "neither a Table 1 configuration"),
                                          ("x.json", "neither")])
def test_bad_config(source, match):
    with pytest.raises(InputError, match=match):
        load_rig_configuration(source)


def test_bad_json_config(tmp_path):
    p = tmp_path / "c.json"
    p.write_text('{"summary": {"inertia_kg_m2": 0.04}}')
    with pytest.raises(InputError, match="lacks inertia_kg_m2, viscous_drag_n_m_s, coulomb_torque_n_m"):
        load_rig_configuration(p)


@pytest.mark.parametrize("sync", [3, "x", 0])
def test_bad_synchronizer(sync):
    with pytest.raises(InputError, match="not a Table 2 synchronizer"):
        validate_engagement(synth_engagement("low", 1, seed=0), sync, "low")


def test_record_at_rest_is_refused():
    rec = synth_pull("low", seed=0)           # a string pull starts at rest
    with pytest.raises(InputError, match="at rest at the start"):
        validate_engagement(rec, 1, "low")


def test_no_force_is_refused():
    t = np.linspace(0, 1, 50)
    with pytest.raises(InputError, match="never rises"):
        validate_engagement(record_from_arrays(t, np.zeros(50), np.linspace(20, 10, 50)), 1, "low")


def test_record_ending_before_synchronization():
    rec = synth_engagement("low", 1, seed=5)
    keep = rec.time_s < rec.metadata["truth"]["t_sync_s"] - 0.1
    cut = record_from_arrays(rec.time_s[keep], rec.force_n[keep], rec.omega_rad_s[keep])
    v = validate_engagement(cut, 1, "low")
    assert not v.synced and v.t_sync_measured is None and v.t_sync_simulated is None
    assert v.sync_time_error_pct is None and v.to_dict()["synced"] is False


def test_speed_only_record_uses_the_speed():
    rec = synth_engagement("high", 2, seed=6)
    no_angle = record_from_arrays(rec.time_s, rec.force_n, rec.omega_rad_s)
    v = validate_engagement(no_angle, 2, "high")
    assert v.sync_detection == "speed"
    true = rec.metadata["truth"]["t_sync_s"] - v.force_onset
    assert abs(v.t_sync_measured / true - 1) < 0.02


def test_measured_sync_time_of_a_clean_ramp():
    t = np.arange(0.0, 1.0, 0.02)
    w = np.maximum(10.0 - 30.0 * t, 0.0)                  # stops at 1/3 s
    ts, how = measured_sync_time(t, w)
    assert ts == pytest.approx(1.0 / 3.0, abs=1e-9) and how == "speed"
    assert measured_sync_time(t, np.full(t.size, 5.0))[0] is None


def test_force_onset_interpolates():
    t = np.arange(0.0, 2.0, 0.02)
    f = np.clip((t - 0.5) * 100.0, 0.0, 50.0)              # 5 % of 50 N = 2.5 N at t = 0.525 s
    assert force_onset(t, f) == pytest.approx(0.525)


def test_result_dict_and_plot(tmp_path):
    rec = synth_engagement("high", 2, seed=7)
    v = validate_engagement(rec, 2, "high")
    d = v.to_dict()
    for key in ("t_sync_measured_s", "t_sync_simulated_s", "sync_time_error_pct", "rms_speed_error_rad_s",
                "t_sync_without_fork_s", "fork_torque_effect_pct", "synthetic", "truth_t_sync_from_onset_s"):
        assert key in d
    assert d["synthetic"] is True and d["config"] == "high" and d["synchronizer"] == "2"
    json.dumps(d)
    fig = v.plot(path=tmp_path / "fig4_4.png")
    assert "SYNTHETIC" in fig.axes[0].get_title()
    assert fig.axes[0].get_ylabel() == "Spindle speed [rad/s]" and fig.axes[1].get_ylabel() == "Fork force [N]"
    assert (tmp_path / "fig4_4.png").stat().st_size > 10_000
    assert "synchronization time" in v.summary()
