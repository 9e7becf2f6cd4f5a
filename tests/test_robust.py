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
    processes give the same frame, quantiles and failure probabilities, to the bit, as one process."""
    import warnings

    from synchrosim.cluster import cluster_client

    kw = dict(engine_rpm=9000, delta_rpm=500, vary=["mu_cone=normal:0.10:0.01", "fork_force_n=uniform:1200:1800"],
              n=20000, seed=5)
    ref = monte_carlo(1, 2, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with cluster_client("local:2") as c:
            got = monte_carlo(1, 2, **kw, client=c, chunks=7)
    assert got.frame["t_sync_s"].equals(ref.frame["t_sync_s"])
    assert got.quantiles() == ref.quantiles() and got.failure_probability() == ref.failure_probability()
    with pytest.raises(InputError, match="give local:N"):
        with cluster_client("local:zero"):
            pass
