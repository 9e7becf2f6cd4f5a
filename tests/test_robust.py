"""Tolerances and Monte Carlo (issue 14, analyses/robust.py): the samples, their results against an
independent run of the same samples, the failure probabilities against closed forms."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats

import synchrosim as ss
from synchrosim.analyses.robust import monte_carlo, parse_distribution, sample_inputs, wilson_interval
from synchrosim.errors import InputError
from synchrosim.params import load_params

FIG54 = dict(engine_rpm=9000, delta_rpm=500, fork_force_n=1500)


def test_quantiles_agree_with_an_independent_run_of_the_same_samples():
    """The issue's 'must show': the Monte Carlo's quantiles are those of the same samples solved by
    solve_batch on their own (drawn again from the seed), to the bit."""
    r = monte_carlo(1, 2, vary=["mu_cone=normal:0.10:0.01", "fork_force_n=uniform:1200:1800"], n=5000, seed=7,
                    engine_rpm=9000, delta_rpm=500)
    s = sample_inputs([parse_distribution("mu_cone=normal:0.10:0.01"),
                       parse_distribution("fork_force_n=uniform:1200:1800")], 5000, seed=7)
    df = ss.solve_batch({"shift_from": np.full(5000, 1), "shift_to": np.full(5000, 2), "engine_rpm": np.full(5000, 9000.0),
                         "delta_rpm": np.full(5000, 500.0), **s})
    q = r.quantiles()
    for key in ("t_sync_s", "specific_power_w_mm2", "cone_friction_energy_j"):
        v = df[key].to_numpy()
        ref = np.quantile(v, [0.05, 0.5, 0.95])
        assert [q[key]["p05"], q[key]["p50"], q[key]["p95"]] == list(ref)
        assert q[key]["mean"] == v.mean()


def test_failure_probabilities_match_their_closed_forms():
    """mu_cone ~ N(0.10, 0.02): P(self-locking) = P(mu >= tan alpha) (Eq. 5), the normal tail; P(blocking
    fails) = P(mu <= mu*), mu* where tau_s = tau_I (Eq. 6, linear in mu). Both within 4 binomial standard
    deviations of 20000 samples, and inside their Wilson interval's reach."""
    ps = load_params()
    n = 20000
    r = monte_carlo(1, 2, vary=["mu_cone=normal:0.10:0.02"], n=n, seed=3, **FIG54)
    fp = r.failure_probability()
    p_lock = 1.0 - stats.norm.cdf((math.tan(ps.synchronizer.cone_angle) - 0.10) / 0.02)
    from synchrosim import physics
    from synchrosim.model import sync_torque_per_force

    syn = ps.synchronizer
    tau_i = float(physics.index_torque(1500.0, syn.sleeve_radius, syn.flank_angle, syn.mu_flank))
    mu_star = tau_i / (float(sync_torque_per_force(ps, mu_cone=1.0)) * 1500.0)
    p_block = stats.norm.cdf((mu_star - 0.10) / 0.02)
    for name, p in (("self_locking", p_lock), ("blocking_safety", p_block)):
        got = fp[name]["probability"]
        assert abs(got - p) <= 4.0 * math.sqrt(p * (1 - p) / n), (name, got, p)
        assert fp[name]["ci95_low"] <= got <= fp[name]["ci95_high"]
    assert fp["full_engagement"]["probability"] == 1.0            # 1500 N is below Eq. 7's 3397 N for every mu


def test_wilson_interval_and_sampling_methods():
    lo, hi = wilson_interval(0, 100)
    assert lo == 0.0 and hi == pytest.approx(0.036995, abs=1e-5)     # 3.84 / (100 + 3.84): the rule of three's cousin
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.40383, abs=1e-5) and hi == pytest.approx(0.59617, abs=1e-5)
    d = [parse_distribution("mu_cone=truncnorm:0.10:0.02:0.08:0.11")]
    for method in ("random", "sobol", "lhs"):
        x = sample_inputs(d, 4096, seed=2, method=method)["mu_cone"]
        assert x.min() >= 0.08 and x.max() <= 0.11
        ref = stats.truncnorm.mean(-1.0, 0.5, loc=0.10, scale=0.02)
        assert abs(x.mean() - ref) < (2e-4 if method != "random" else 6e-4)
    tri = sample_inputs([parse_distribution("delta_rpm=triangular:100:200:500")], 20000, seed=1)["delta_rpm"]
    assert abs(tri.mean() - (100 + 200 + 500) / 3) < 3.0


def test_samples_from_a_file(tmp_path):
    f = tmp_path / "mu.csv"
    f.write_text("mu_cone\n0.09\n0.10\n0.11\n")
    x = sample_inputs([parse_distribution(f"mu_cone=file:{f}")], 3000, seed=0)["mu_cone"]
    assert set(np.unique(x)) == {0.09, 0.10, 0.11} and abs(x.mean() - 0.10) < 0.002


@pytest.mark.parametrize("text, message", [
    ("mu_cone=normal:0.1", "normal takes 2 finite numbers"), ("mu=normal:0.1:0.01", "not an input"),
    ("mu_cone=gauss:0.1:0.01", "unknown distribution 'gauss'"), ("mu_cone=normal:0.1:-1", "must be > 0"),
    ("fork_force_n=uniform:2000:1000", "must be below"), ("mu_cone", "give NAME=KIND:ARGS")])
def test_bad_distributions_say_why(text, message):
    with pytest.raises(InputError, match=message):
        parse_distribution(text)


def test_samples_outside_the_inputs_range_are_refused():
    with pytest.raises(InputError, match="outside the inputs' ranges .*truncnorm"):
        monte_carlo(1, 2, vary=["mu_cone=normal:0.02:0.05"], n=1000, seed=0, **FIG54)


def test_montecarlo_command(tmp_path):
    out = subprocess.run([sys.executable, "-m", "synchrosim.cli", "montecarlo", "--from", "1", "--to", "2",
                          "--engine-rpm", "9000", "--delta-rpm", "500", "--force", "1500", "--vary",
                          "mu_cone=normal:0.10:0.01", "--n", "20000", "--seed", "1", "--json", "--plot",
                          str(tmp_path / "mc.png")], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert set(d["results"]["t_sync_s"]) >= {"p05", "p50", "p95", "mean"}
    assert d["results"]["t_sync_s"]["p05"] < 0.0336495 < d["results"]["t_sync_s"]["p95"]   # Fig. 5-4's t_sync
    assert set(d["failure_probability"]) >= {"self_locking", "blocking_safety", "full_engagement", "specific_power"}
    assert (tmp_path / "mc.png").stat().st_size > 10_000
    bad = subprocess.run([sys.executable, "-m", "synchrosim.cli", "montecarlo", "--vary", "mu_cone=normal:0.1"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "normal takes 2 finite numbers" in bad.stderr and "Traceback" not in bad.stderr


def test_sobol_indices_match_the_linearized_variance_shares():
    """Narrow distributions: t_sync is close to linear in the inputs, so each first-order index is the
    share (dt/dx_i)^2 Var(x_i) / sum of the shares, with the derivatives from simulate_shift by central
    differences (an independent route); within 0.05. S1 sums to about 1 (an additive model) and ST >= S1
    within the confidence half-widths."""
    from synchrosim.analyses.robust import sensitivity

    vary = ["mu_cone=normal:0.10:0.005", "fork_force_n=uniform:1450:1550", "delta_rpm=uniform:480:520"]
    s = sensitivity(1, 2, engine_rpm=9000, vary=vary, n=2048, seed=4)
    var = {"mu_cone": 0.005 ** 2, "fork_force_n": 100.0 ** 2 / 12, "delta_rpm": 40.0 ** 2 / 12}
    base = dict(mu_cone=0.10, fork_force_n=1500.0, delta_rpm=500.0)
    share = {}
    for k, v in var.items():
        h = {"mu_cone": 1e-4, "fork_force_n": 1.0, "delta_rpm": 0.5}[k]
        up = ss.simulate_shift(1, 2, engine_rpm=9000, **{**base, k: base[k] + h}, traces=False).t_sync
        dn = ss.simulate_shift(1, 2, engine_rpm=9000, **{**base, k: base[k] - h}, traces=False).t_sync
        share[k] = ((up - dn) / (2 * h)) ** 2 * v
    total = sum(share.values())
    for k in var:
        idx = s["t_sync_s"][k]
        assert abs(idx["S1"] - share[k] / total) < 0.05, (k, idx, share[k] / total)
        assert idx["ST"] >= idx["S1"] - idx["S1_conf"] - idx["ST_conf"]
    assert abs(sum(v["S1"] for v in s["t_sync_s"].values()) - 1.0) < 0.08
    with pytest.raises(InputError, match="power of 2"):
        sensitivity(1, 2, vary=vary, n=1000)
    with pytest.raises(InputError, match="at least two"):
        sensitivity(1, 2, vary=vary[:1], n=64)


def test_sensitivity_command(tmp_path):
    out = subprocess.run([sys.executable, "-m", "synchrosim.cli", "sensitivity", "--from", "1", "--to", "2",
                          "--engine-rpm", "9000", "--delta-rpm", "500", "--vary", "mu_cone=normal:0.10:0.01", "--vary",
                          "fork_force_n=uniform:1200:1800", "--n", "256", "--json", "--plot", str(tmp_path / "t.png")],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert d["n_model_runs"] == 256 * 4 and set(d["t_sync_s"]) == {"mu_cone", "fork_force_n"}
    assert (tmp_path / "t.png").stat().st_size > 5_000
    bad = subprocess.run([sys.executable, "-m", "synchrosim.cli", "sensitivity", "--force", "1500", "--vary",
                          "fork_force_n=uniform:1200:1800", "--vary", "mu_cone=normal:0.1:0.01"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "given twice" in bad.stderr


def test_a_bad_gear_and_a_sobol_count_that_is_not_a_power_of_two(recwarn):
    """A gear outside the gearbox is the user's mistake, said once (it was an IndexError); Sobol' sampling
    of 1000 points (not a power of 2) works without a warning leaking to the user."""
    with pytest.raises(InputError, match="every sample is invalid: shift_to = 9 is outside the allowed range"):
        monte_carlo(1, 9, vary=["mu_cone=normal:0.10:0.01"], n=100, seed=0)
    x = sample_inputs([parse_distribution("mu_cone=uniform:0.08:0.12")], 1000, seed=0, method="sobol")["mu_cone"]
    assert x.size == 1000 and abs(x.mean() - 0.10) < 1e-3
    assert not [w for w in recwarn if "power of 2" in str(w.message)]


def test_monte_carlo_on_a_local_dask_cluster_is_identical():
    """The issue's 'must show' for the cluster: the samples solved in chunks on a local cluster of two worker
    processes give the same frame, quantiles and failure probabilities, to the bit, as one process; also with
    parameter tolerances in the whole engagement (each chunk carries its rows' parameters)."""
    import warnings

    from synchrosim.cluster import cluster_client

    kw = dict(engine_rpm=9000, delta_rpm=500, vary=["mu_cone=normal:0.10:0.01", "fork_force_n=uniform:1200:1800"],
              n=20000, seed=5)
    ref = monte_carlo(1, 2, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with cluster_client("local:2") as c:
            got = monte_carlo(1, 2, **kw, client=c, chunks=7)
            # parameter tolerances and the whole engagement: each chunk takes its rows' parameters
            pkw = dict(vary=["cone_angle_deg=normal:6.55:0.2", "flank_angle_deg=uniform:15:45"], n=600, seed=5,
                       model="engagement", **FIG54)
            got_p = monte_carlo(1, 2, **pkw, client=c, chunks=5)
    assert got.frame["t_sync_s"].equals(ref.frame["t_sync_s"])
    assert got.quantiles() == ref.quantiles() and got.failure_probability() == ref.failure_probability()
    ref_p = monte_carlo(1, 2, **pkw)
    assert got_p.frame["t_engaged_s"].equals(ref_p.frame["t_engaged_s"])
    assert got_p.quantiles() == ref_p.quantiles() and got_p.failure_probability() == ref_p.failure_probability()
    with pytest.raises(InputError, match="give local:N"):
        with cluster_client("local:zero"):
            pass


# --- tolerances on the parameter set's synchronizer and vehicle (issue 14) ---------------------------------

#: Every parameter that takes a tolerance, each with a distribution wide enough that the checks it feeds go
#: both ways over 20 samples at 3400 N (Eq. 7's minimum is about 3.4 kN at 40 deg; a flank angle below about
#: 20 deg makes the index torque reach the cone torque, Eq. 6; a cone angle below 5.71 deg = atan 0.10
#: self-locks at mu 0.10, Eq. 5; at 3400 N a cone narrower than about 15 mm has a specific power above
#: 1 W/mm^2, Eq. 20).
PARAM_VARY = ["cone_angle_deg=uniform:5.2:7.0", "flank_angle_deg=uniform:15:45", "mu_flank=uniform:0.08:0.16",
              "mu_fork=uniform:0.08:0.16", "cone_width_mm=uniform:8:22", "sleeve_diameter_mm=uniform:105:118",
              "generatrix_half_length_mm=uniform:0:6", "engine_inertia_kg_m2=uniform:0.09:0.12",
              "engine_coulomb_drag_nm=uniform:30:40", "engine_viscous_drag_nms=uniform:0.12:0.18",
              "car_reflected_inertia_kg_m2=uniform:6.5:8", "car_drag_quadratic_nms2=uniform:0.0001:0.0002",
              "car_drag_linear_nms=uniform:0.008:0.013", "car_drag_constant_nm=uniform:8:11"]
PARAM_SI = {"cone_angle_deg": ("synchronizer", "cone_angle", math.pi / 180),
            "flank_angle_deg": ("synchronizer", "flank_angle", math.pi / 180),
            "mu_flank": ("synchronizer", "mu_flank", 1.0), "mu_fork": ("synchronizer", "mu_fork", 1.0),
            "cone_width_mm": ("synchronizer", "cone_width", 1e-3),
            "sleeve_diameter_mm": ("synchronizer", "sleeve_diameter", 1e-3),
            "generatrix_half_length_mm": ("synchronizer", "generatrix_half_length", 1e-3),
            "engine_inertia_kg_m2": ("vehicle", "engine_inertia", 1.0),
            "engine_coulomb_drag_nm": ("vehicle", "engine_coulomb_drag", 1.0),
            "engine_viscous_drag_nms": ("vehicle", "engine_viscous_drag", 1.0),
            "car_reflected_inertia_kg_m2": ("vehicle", "car_reflected_inertia", 1.0),
            "car_drag_quadratic_nms2": ("vehicle", "car_drag_quadratic", 1.0),
            "car_drag_linear_nms": ("vehicle", "car_drag_linear", 1.0),
            "car_drag_constant_nm": ("vehicle", "car_drag_constant", 1.0)}


def _replaced(ps, sample):
    """The parameter set with one sample's values, through ParameterSet.replace (validated, SI)."""
    sections = {}
    for name, value in sample.items():
        if name in PARAM_SI:
            sec, field, factor = PARAM_SI[name]
            sections.setdefault(sec, {})[field] = float(value) * factor
    return ps.replace(**sections)


def test_parameter_tolerances_agree_with_shifts_solved_one_by_one():
    """Every synchronizer and vehicle parameter that takes a tolerance, varied at once: each of 20 samples
    solved on its own by simulate_shift on params.replace(...) with that sample's values gives the Monte
    Carlo's t_sync, energy and specific power (1e-9 relative), and design_checks on that replaced set
    fails exactly the checks the Monte Carlo counts as failed for the sample."""
    from synchrosim.analyses.design_checks import design_checks

    ps = load_params()
    n = 20
    r = monte_carlo(1, 2, vary=PARAM_VARY, n=n, seed=1, engine_rpm=9000, delta_rpm=500, fork_force_n=3400)
    assert set(r.samples) == set(PARAM_SI)
    seen = {k: set() for k in r.failures}
    for i in range(n):
        q = _replaced(ps, {k: v[i] for k, v in r.samples.items()})
        one = ss.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=3400, params=q, traces=False)
        assert one.status == r.frame["status"][i] == "synced"
        for got, ref in ((r.frame["t_sync_s"][i], one.t_sync),
                         (r.frame["cone_friction_energy_j"][i], one.energies.cone_friction_energy),
                         (r.frame["energy_dissipated_j"][i], one.energies.energy_dissipated),
                         (r.frame["specific_power_w_mm2"][i], one.energies.specific_power)):
            assert got == pytest.approx(ref, rel=1e-9, abs=0.0), (i, got, ref)
        checks = {c.name: c.status for c in design_checks(q, fork_force_n=3400, mu_cone=0.10, delta_rpm=500,
                                                           shifts=[(1, 2)])}
        for name in ("self_locking", "blocking_safety", "full_engagement", "specific_power"):
            assert bool(r.failures[name][i]) == (checks[name] == "FAIL"), (i, name, checks[name])
            seen[name].add(bool(r.failures[name][i]))
    for name in ("self_locking", "blocking_safety", "full_engagement", "specific_power"):
        assert seen[name] == {True, False}, name          # the comparison saw both outcomes of every check


def test_cone_geometry_tolerances_move_t_sync_as_eq_4_says():
    """The cone angle enters the cone phase through tau_s / F = N mu R / sin(alpha) (Eq. 4): t_sync rises with
    the angle, and as the drags close the gap too (t ~ J dw / (tau_s + tau_D)), t / t0 lies between 1 and
    sin(alpha) / sin(alpha0). A longer generatrix half-length lengthens the lever (Eq. 3): a shorter t_sync."""
    r = monte_carlo(1, 2, vary=["cone_angle_deg=uniform:6.0:7.1"], n=50, seed=2, **FIG54)
    nominal = ss.simulate_shift(1, 2, traces=False, **FIG54).t_sync
    alpha = np.radians(r.samples["cone_angle_deg"])
    ratio = np.sin(alpha) / math.sin(load_params().synchronizer.cone_angle)
    t = r.frame["t_sync_s"].to_numpy() / nominal
    assert np.all(np.diff(t[np.argsort(alpha)]) > 0)
    assert np.all(np.sign(t - 1.0) == np.sign(ratio - 1.0)) and np.all(np.abs(t - 1.0) < np.abs(ratio - 1.0))
    g = monte_carlo(1, 2, vary=["generatrix_half_length_mm=uniform:1:10"], n=50, seed=2, **FIG54)
    assert (g.frame["t_sync_s"].to_numpy() < nominal).all()


@pytest.mark.parametrize("vary, message", [
    ("mu_fork=normal:0.02:0.05", r"mu_fork: \d+ of 1000 samples are outside synchronizer.mu_fork's allowed range "
                                 r">= 0 \(e.g. -0.0\d+\)"),
    ("cone_angle_deg=uniform:80:100", r"cone_angle_deg: \d+ of 1000 samples are outside synchronizer.cone_angle's "
                                      r"allowed range \(0, 90\) deg \(e.g. 9\d.\d+ deg\)"),
    ("engine_inertia_kg_m2=normal:0.01:0.02", r"engine_inertia_kg_m2: \d+ of 1000 samples .* > 0 kg\*m\^2"),
])
def test_a_parameter_sampled_outside_its_range_is_refused(vary, message):
    with pytest.raises(InputError, match=message):
        monte_carlo(1, 2, vary=[vary], n=1000, seed=0, **FIG54)


def test_parameters_the_set_does_not_use_are_refused():
    ps = load_params()
    derived = ps.replace(vehicle={"car_terms": "derived"})
    with pytest.raises(InputError, match="car_drag_constant_nm: the parameter set derives the car's terms"):
        monte_carlo(1, 2, vary=["car_drag_constant_nm=uniform:8:11"], n=10, params=derived, **FIG54)
    explicit = ps.replace(synchronizer={"friction_area": 7250e-6})
    with pytest.raises(InputError, match="cone_width_mm: the parameter set gives synchronizer.friction_area"):
        monte_carlo(1, 2, vary=["cone_width_mm=uniform:8:10"], n=10, params=explicit, **FIG54)
    with pytest.raises(InputError, match="cone_angle_deg is not an input of the shift.*a parameter of the set"):
        monte_carlo(1, 2, vary=["mu_cone=normal:0.1:0.01"], n=10, cone_angle_deg=6.0, **FIG54)
    bad = subprocess.run([sys.executable, "-m", "synchrosim.cli", "montecarlo", "--vary",
                          "flank_angle_deg=uniform:60:100", "--n", "100"], capture_output=True, text=True)
    assert bad.returncode == 2 and "flank_angle_deg:" in bad.stderr and "(0, 90) deg" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_sensitivity_takes_parameter_tolerances():
    """Sobol' indices with a parameter varied beside a scenario input: t_sync ~ sin(alpha) / F (Eq. 4,
    drags small), so with both narrow it is close to additive in them: S1 sums to about 1, and each S1 is
    the linearized share from simulate_shift on params.replace (central differences), within 0.05."""
    from synchrosim.analyses.robust import sensitivity

    ps = load_params()
    vary = ["cone_angle_deg=uniform:6.3:6.8", "fork_force_n=uniform:1450:1550"]
    s = sensitivity(1, 2, engine_rpm=9000, delta_rpm=500, vary=vary, n=512, seed=1)
    a0 = math.degrees(ps.synchronizer.cone_angle)

    def t(angle, force):
        q = ps.replace(synchronizer={"cone_angle": math.radians(angle)})
        return ss.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=force, params=q, traces=False).t_sync

    share = {"cone_angle_deg": ((t(6.55 + 0.01, 1500) - t(6.55 - 0.01, 1500)) / 0.02) ** 2 * 0.5 ** 2 / 12,
             "fork_force_n": ((t(a0, 1501) - t(a0, 1499)) / 2.0) ** 2 * 100.0 ** 2 / 12}
    total = sum(share.values())
    for k, v in share.items():
        assert abs(s["t_sync_s"][k]["S1"] - v / total) < 0.05, (k, s["t_sync_s"][k], v / total)
    assert abs(sum(v["S1"] for v in s["t_sync_s"].values()) - 1.0) < 0.08


# --- the whole engagement and the cone loads under tolerances (issue 14) ------------------------------------

def test_engagement_monte_carlo_agrees_with_an_independent_batch():
    """model="engagement": the quantiles of the whole engagement's results are those of the same samples
    solved by solve_batch(model="engagement") on their own (to the bit), and each outcome's probability is
    its share of that batch's statuses."""
    from synchrosim.analyses.robust import ENGAGEMENT_RESULTS

    vary = ["mu_cone=normal:0.10:0.01", "fork_force_n=uniform:600:1800"]
    n = 300
    r = monte_carlo(1, 2, vary=vary, n=n, seed=4, engine_rpm=9000, delta_rpm=500, model="engagement")
    s = sample_inputs([parse_distribution(v) for v in vary], n, seed=4)
    df = ss.solve_batch({"shift_from": np.full(n, 1), "shift_to": np.full(n, 2), "engine_rpm": np.full(n, 9000.0),
                         "delta_rpm": np.full(n, 500.0), **s}, model="engagement")
    q = r.quantiles()
    assert set(q) == set(ENGAGEMENT_RESULTS)
    for key in ("t_sync_s", "t_engaged_s", "dog_impulse_n_s", "chamfer_friction_energy_j", "dog_impacts"):
        v = df[key].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        assert [q[key]["p05"], q[key]["p50"], q[key]["p95"], q[key]["mean"]] == \
            [*np.quantile(v, [0.05, 0.5, 0.95]), v.mean()], key
    fp = r.failure_probability()
    status = df["status"].astype(str).to_numpy()
    assert fp["engages"]["probability"] == np.mean(status != "engaged")
    for s_name in ("clash", "hang_up", "not_engaged_within_horizon", "never_synchronizes"):
        assert fp[s_name]["probability"] == np.mean(status == s_name)
    assert "specific_power" not in fp and r.to_json()["model"] == "engagement"


def test_engagement_monte_carlo_with_parameter_tolerances_agrees_with_one_by_one_runs():
    """The chamfer's flank angle and friction, the sleeve diameter and the cone angle varied in the whole
    engagement: each of 8 samples run on its own by simulate_engagement on params.replace(...) has the
    Monte Carlo's status, t_sync and t_engaged (1e-9 relative)."""
    ps = load_params()
    vary = ["flank_angle_deg=uniform:30:50", "mu_flank=uniform:0.08:0.16", "sleeve_diameter_mm=uniform:108:116",
            "cone_angle_deg=uniform:6.2:6.9", "engine_inertia_kg_m2=uniform:0.095:0.115"]
    r = monte_carlo(1, 2, vary=vary, n=8, seed=3, model="engagement", **FIG54)
    for i in range(8):
        q = _replaced(ps, {k: v[i] for k, v in r.samples.items()})
        e = ss.simulate_engagement(1, 2, params=q, traces=False, **FIG54)
        assert e.status == r.frame["status"][i]
        assert r.frame["t_sync_s"][i] == pytest.approx(e.t_sync_s, rel=1e-9, abs=0.0)
        if e.t_engaged_s is not None:
            assert r.frame["t_engaged_s"][i] == pytest.approx(e.t_engaged_s, rel=1e-9, abs=0.0)


def test_cone_loads_and_material_limits_agree_with_an_independent_batch():
    """loads=True with the sintered lining (max 5.5 MPa on a cone face, Tribology Handbook B8): the loads'
    quantiles are those of solve_batch(loads=True, material=...) on the same samples, and P(cone_pressure
    fails) is the share of samples at or above 5.5 MPa (the force at 1500 N gives 5.44 MPa, so some fail);
    with the cone angle varied the pressure of each sample is that of solve_batch on params.replace."""
    from synchrosim.cone_loads import LOAD_KEYS

    vary = ["mu_cone=normal:0.10:0.01", "fork_force_n=normal:1500:30"]
    n = 2000
    r = monte_carlo(1, 2, vary=vary, n=n, seed=6, engine_rpm=9000, delta_rpm=500, loads=True, material="sintered")
    s = sample_inputs([parse_distribution(v) for v in vary], n, seed=6)
    df = ss.solve_batch({"shift_from": np.full(n, 1), "shift_to": np.full(n, 2), "engine_rpm": np.full(n, 9000.0),
                         "delta_rpm": np.full(n, 500.0), **s}, loads=True, material="sintered")
    q = r.quantiles()
    for key in (*LOAD_KEYS, "t_sync_s"):
        v = df[key].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        assert [q[key]["p05"], q[key]["p50"], q[key]["p95"], q[key]["mean"]] == \
            [*np.quantile(v, [0.05, 0.5, 0.95]), v.mean()], key
    fp = r.failure_probability()
    share = np.mean(df["max_cone_pressure_mpa"].to_numpy() >= 5.5)
    assert fp["cone_pressure"]["probability"] == share and 0.2 < share < 0.8
    assert fp["surface_temperature"]["probability"] == np.mean(~(df["peak_surface_temperature_c"].to_numpy() < 650.0))
    assert "friction_energy_per_area" not in fp          # sintered gives no energy limit: not judged

    ps = load_params()
    g = monte_carlo(1, 2, vary=["cone_angle_deg=uniform:6.0:7.0", "cone_width_mm=uniform:8:10"], n=5, seed=1,
                    loads=True, **FIG54)
    for i in range(5):
        qs = _replaced(ps, {k: v[i] for k, v in g.samples.items()})
        one = ss.solve_batch({"shift_from": [1], "shift_to": [2], "engine_rpm": [9000.0], "delta_rpm": [500.0],
                              "fork_force_n": [1500.0]}, params=qs, loads=True)
        for key in LOAD_KEYS:
            assert g.frame[key][i] == pytest.approx(one[key][0], rel=1e-9, abs=0.0), (i, key)
    with pytest.raises(InputError, match="give loads=True"):
        monte_carlo(1, 2, vary=vary, n=10, material="sintered")
    with pytest.raises(InputError, match="cone phase's"):
        monte_carlo(1, 2, vary=vary, n=10, model="engagement", loads=True)


def test_montecarlo_command_engagement_and_cone_loads():
    base = [sys.executable, "-m", "synchrosim.cli", "montecarlo", "--from", "1", "--to", "2", "--engine-rpm", "9000",
            "--delta-rpm", "500", "--force", "1500", "--n", "200", "--seed", "1", "--json"]
    d = json.loads(subprocess.run(base + ["--vary", "flank_angle_deg=normal:40:2", "--model", "engagement"],
                                  capture_output=True, text=True, check=True).stdout)
    assert d["model"] == "engagement" and {"p05", "p50", "p95", "mean"} <= set(d["results"]["t_engaged_s"])
    assert {"engages", "clash", "hang_up"} <= set(d["failure_probability"])
    d = json.loads(subprocess.run(base + ["--vary", "mu_cone=normal:0.10:0.01", "--cone-loads", "--material",
                                          "sintered"], capture_output=True, text=True, check=True).stdout)
    assert d["results"]["max_cone_pressure_mpa"]["p50"] == pytest.approx(5.4413, rel=1e-4)  # 1500 N / (sin a A / 3)
    assert {"cone_pressure", "surface_temperature", "self_locking"} <= set(d["failure_probability"])
