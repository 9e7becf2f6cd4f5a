"""Identification of J, D and tau_C (synchrosim.rig.identify), thesis Section 3, Eq. (9), Appendix A, Table 1.

Synthetic records (synchrosim.rig.synthetic) carry the truth: Table 1's
values. The fit must recover them inside its stated intervals, from the data
alone or from poor starts (among them Appendix A's own fminsearch guess),
handle Coulomb sticking, and summarize several runs as Table 1 does.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import t as student_t

from synchrosim.errors import InputError
from synchrosim.rig.identification import identify, identify_runs, initial_estimate, torque_noise, white_noise_sd
from synchrosim.rig.records import record_from_arrays
from synchrosim.rig.synthetic import synth_pull

TABLE1 = {"low": (0.0429, 0.026, 0.18), "high": (0.0895, 0.220, 2.07)}   # Table 1 means
APPENDIX_A_X0 = (0.1, 0.15, 0.5)                                         # Appendix A: x0 = [0.1, 0.15, 0.5]


def truth(rec):
    t = rec.metadata["truth"]
    return np.array([t["inertia_kg_m2"], t["viscous_drag_n_m_s"], t["coulomb_torque_n_m"]])


@pytest.mark.parametrize("cfg", ["low", "high"])
def test_truth_of_synthetic_records_is_table1(cfg):
    assert tuple(truth(synth_pull(cfg, seed=0))) == TABLE1[cfg]


@pytest.mark.parametrize("cfg", ["low", "high"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_table1_within_its_intervals_and_the_accuracy_of_the_issue(cfg, seed):
    rec = synth_pull(cfg, seed=seed)
    fit = identify(rec)
    assert fit.success and fit.start_source == "data"
    err = fit.estimates / truth(rec) - 1
    assert abs(err[0]) < 0.03 and abs(err[1]) < 0.05 and abs(err[2]) < 0.05
    assert np.all(fit.covers(truth(rec))), (fit.estimates, fit.half_widths)
    assert fit.residual_rms == pytest.approx(0.05, rel=0.25)          # the 0.05 rad/s sensor noise
    assert fit.n_samples == rec.n_samples and fit.dof == rec.n_samples - 3
    lo, hi = fit.interval("inertia")
    assert lo < fit.inertia < hi and hi - lo == pytest.approx(2 * fit.inertia_ci95)


def test_half_widths_are_t_quantiles_of_the_standard_errors():
    fit = identify(synth_pull("low", seed=4))
    q = student_t.ppf(0.975, fit.dof)
    assert np.allclose(fit.half_widths, q * fit.standard_errors)
    assert np.allclose(np.diag(fit.correlation), 1.0)


def test_exact_data_are_fitted_exactly():
    # no noise, force linear between samples (oversample 1): Eq. (9) with Appendix A's linear input is exact
    rec = synth_pull("high", seed=5, force_noise_n=0, speed_noise_rad_s=0, oversample=1, force_resolution_n=0,
                     sensor_speed_resolution_rad_s=0)
    fit = identify(rec, interpolation="linear")
    assert np.allclose(fit.estimates, TABLE1["high"], rtol=1e-6)
    assert fit.residual_rms < 1e-7


def test_fourth_order_input_removes_the_bias_of_a_force_varying_within_samples():
    # at 20 Hz the hand's tremor varies within a sample interval: linear interpolation biases J low
    lin, fourth = [], []
    for seed in range(8):
        rec = synth_pull("high", seed=40 + seed, sample_rate_hz=20.0)
        lin.append(identify(rec, interpolation="linear").inertia / 0.0895 - 1)
        fourth.append(identify(rec).inertia / 0.0895 - 1)
    assert np.mean(lin) < -0.003                       # about -0.5 %
    assert abs(np.mean(fourth)) < 0.3 * abs(np.mean(lin))


def test_intervals_cover_the_truth_about_95_percent():
    # 40 seeded runs (the benchmark runs 100): each parameter covered at least 34 times (P < 2 % by chance)
    hits = np.zeros(3)
    for seed in range(40):
        rec = synth_pull("low", seed=1000 + seed)
        hits += identify(rec).covers(truth(rec))
    assert np.all(hits >= 34), hits
    assert np.all(hits <= 40)


def test_white_covariance_undercovers_with_force_noise():
    # the textbook s^2 (J^T J)^-1 ignores the force noise driving the model: intervals too narrow
    rec = synth_pull("low", seed=7)
    white = identify(rec, covariance="white")
    prop = identify(rec)
    assert np.all(white.half_widths < 0.7 * prop.half_widths)
    assert np.allclose(white.estimates, prop.estimates)                # same fit, other covariance


@pytest.mark.parametrize("factors", [(10, 0.1, 3), (0.1, 10, 0.2), (5, 5, 5), (0.2, 0.2, 0.2), (100, 100, 0.01)])
def test_poor_starts_reach_the_same_optimum(factors):
    rec = synth_pull("low", seed=8)
    ref = identify(rec)
    fit = identify(rec, initial=np.array(TABLE1["low"]) * factors)
    assert fit.start_source == "user"
    assert np.allclose(fit.estimates, ref.estimates, rtol=1e-5)


@pytest.mark.parametrize("cfg", ["low", "high"])
def test_appendix_a_start_reaches_the_same_optimum(cfg):
    rec = synth_pull(cfg, seed=9)
    assert np.allclose(identify(rec, initial=APPENDIX_A_X0).estimates, identify(rec).estimates, rtol=1e-5)


def test_start_with_coulomb_torque_above_the_pull_is_lowered():
    # tau_C = 50 N m would keep the spindle at rest (no gradient); the start is lowered below the pull
    rec = synth_pull("low", seed=10)
    fit = identify(rec, initial=(0.04, 0.03, 50.0))
    assert fit.start[2] <= 0.55 * np.max(rec.torque_nm)
    assert np.allclose(fit.estimates, identify(rec).estimates, rtol=1e-5)


def test_initial_estimate_from_the_data_is_close():
    for cfg in ("low", "high"):
        rec = synth_pull(cfg, seed=11)
        assert np.allclose(initial_estimate(rec), TABLE1[cfg], rtol=0.05)


def test_coulomb_sticking_at_start_and_end():
    # high configuration: the pull must exceed tau_C = 2.07 N m (25.9 N) before the spindle moves
    rec = synth_pull("high", seed=12, pre_trigger_s=0.5)
    fit = identify(rec)
    below = np.flatnonzero(rec.torque_nm > TABLE1["high"][2])[0]
    assert below > 10
    assert np.all(fit.omega_simulated[:below] == 0.0)                   # at rest while the pull < tau_C
    assert fit.omega_simulated[-1] == 0.0 and rec.omega_rad_s.max() > 10  # and after the coast-down
    assert np.all(fit.omega_simulated >= 0.0)                           # never turned backwards


def test_record_starting_in_motion_fits_the_initial_speed():
    rec = synth_pull("low", seed=13, pre_trigger_s=0.3)
    start = np.searchsorted(rec.time_s, 0.8)                            # cut during the pull
    cut = record_from_arrays(rec.time_s[start:], rec.force_n[start:], rec.omega_rad_s[start:], synthetic=True,
                             metadata=rec.metadata)
    fit = identify(cut)
    assert fit.initial_speed_fitted
    assert fit.initial_speed == pytest.approx(rec.omega_rad_s[start], abs=0.1)
    assert np.all(fit.covers(truth(rec)))
    assert np.all(np.abs(fit.estimates / truth(rec) - 1) < [0.03, 0.05, 0.05])
    # forcing the start at rest instead makes a poor fit of the same data
    assert identify(cut, initial_speed=0.0).residual_rms > 3 * fit.residual_rms
    fixed = identify(rec)
    assert not fixed.initial_speed_fitted and fixed.initial_speed == 0.0


def test_noise_estimates():
    rng = np.random.default_rng(0)
    x = np.sin(np.linspace(0, 3, 2000)) + 0.1 * rng.standard_normal(2000)
    assert white_noise_sd(x) == pytest.approx(0.1, rel=0.1)
    rec = synth_pull("high", seed=14)
    # 0.15 N of force noise on a 80 mm arm (Appendix A), despite the hand's tremor in the pull
    assert torque_noise(rec.torque_nm) == pytest.approx(0.15 * 0.08001, rel=0.25)


def test_identify_accepts_a_path(tmp_path):
    from synchrosim.rig.records import write_record

    rec = synth_pull("low", seed=15)
    path = write_record(rec, tmp_path / "synthetic_pull.mat")
    assert np.allclose(identify(path).estimates, identify(rec).estimates, rtol=1e-6)


# --------------------------------------------------------------------------- several runs (Table 1)

def test_runs_summary_is_mean_and_t_interval():
    recs = [synth_pull("high", seed=20 + i) for i in range(5)]
    s = identify_runs(recs)
    est = np.array([r.estimates for r in s.runs])
    assert s.n_runs == 5
    assert np.allclose(s.estimates, est.mean(axis=0))
    hw = student_t.ppf(0.975, 4) * est.std(axis=0, ddof=1) / math.sqrt(5)
    assert np.allclose(s.half_widths, hw)
    assert np.all(np.abs(s.estimates - TABLE1["high"]) <= np.maximum(s.half_widths, 0.01 * np.array(TABLE1["high"])))
    d = s.to_dict()
    assert set(d) == {"runs", "summary"} and len(d["runs"]) == 5
    assert d["summary"]["n_runs"] == 5 and d["summary"]["synthetic"] is True


def test_single_run_summary_uses_the_run_interval():
    s = identify_runs([synth_pull("low", seed=30)])
    assert np.allclose(s.half_widths, s.runs[0].half_widths)
    assert "single run" in s.method


def test_plots_are_marked_synthetic(tmp_path):
    s = identify_runs([synth_pull("low", seed=31 + i) for i in range(2)])
    fig = s.runs[0].plot(path=tmp_path / "fit.png")
    assert (tmp_path / "fit.png").read_bytes()[:4] == b"\x89PNG"
    assert "SYNTHETIC" in fig.axes[0].get_title()
    assert [a.get_ylabel() for a in fig.axes] == ["Input torque [N m]", "Spindle speed [rad/s]", "Residual [rad/s]"]
    fig = s.plot(path=tmp_path / "runs.svg")
    assert "SYNTHETIC" in fig._suptitle.get_text() and (tmp_path / "runs.svg").stat().st_size > 1000


# --------------------------------------------------------------------------- bad input

# (issue 8: a record that cannot identify ends with success False and the reason, not an exception,
# so that the other runs of `rig identify` are still reported and its --json says success: false)

def _not_identified(fit, match):
    import re

    assert fit.success is False and re.search(match, fit.message), fit.message
    assert np.all(np.isnan(fit.estimates)) and np.all(np.isnan(fit.half_widths))
    assert "+-" not in fit.summary()


def test_spindle_that_never_turns():
    t = np.linspace(0, 2, 100)
    rec = record_from_arrays(t, np.full(100, 1.0), 0.01 * np.random.default_rng(0).standard_normal(100))
    _not_identified(identify(rec), "never turns clearly")


def test_reversed_speed_sign_is_named():
    rec = synth_pull("low", seed=0)
    flipped = record_from_arrays(rec.time_s, rec.force_n, -rec.omega_rad_s)
    _not_identified(identify(flipped), "turns backwards against the pull")


def test_zero_force():
    t = np.linspace(0, 2, 100)
    _not_identified(identify(record_from_arrays(t, np.zeros(100), np.linspace(5, 0, 100))),
                    "force is zero throughout")


@pytest.mark.parametrize("initial,match", [((0.1, 0.2), "expected 3 values"), ((0.1, -1.0, 0.2), "initial viscous_drag"),
                                           ("abc", "expected")])
def test_bad_initial(initial, match):
    with pytest.raises(InputError, match=match):
        identify(synth_pull("low", seed=0), initial=initial)


def test_bad_covariance_name():
    with pytest.raises(InputError, match="covariance"):
        identify(synth_pull("low", seed=0), covariance="sandwich")
