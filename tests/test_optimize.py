"""The optimizer (issue 14): its evaluation against design_checks, the answer on its constraints and passed by
``synchrosim check --strict``, the worst case of tolerances, the Pareto front, integers, bounds and errors."""

import json
import math
import re

import numpy as np
import pytest

from cli_helpers import assert_user_error, call
from synchrosim import load_params
from synchrosim.analyses.design_checks import design_checks
from synchrosim.analyses.optimize import (VARIABLES, design_params, design_problem, evaluate_designs, optimize,
                                          parse_tolerance, passing_fraction, worst_case_checks)


def _random_designs(problem, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(problem.lower), np.array(problem.upper)
    X = lo + rng.random((n, lo.size)) * (hi - lo)
    X[:, problem.integer] = np.round(X[:, problem.integer])
    return X


def test_the_batched_evaluation_is_design_checks_at_every_corner():
    """Every constraint of evaluate_designs (one batch of designs x corners x shifts, the cone angle as an
    equivalent mu) equals the worst -margin/limit that design_checks gives the same design, run shift by shift
    on its own parameter set, at every tolerance corner (to 1e-9: the two differ only in rounding)."""
    problem = design_problem(fork_force_n=2500, delta_rpm=300, tolerances=["mu_cone=0.02", "fork_force_n=5%"])
    assert len(problem.corners) == 5                       # the nominal design and the 2^2 corners
    best = optimize(fork_force_n=2500, delta_rpm=300, tolerances=["mu_cone=0.02", "fork_force_n=5%"], pop_size=16,
                    generations=6)
    assert best.feasible
    X = np.vstack([_random_designs(problem, 12, seed=3), best.x])   # random designs and one that passes
    ev = evaluate_designs(problem, X)
    n_fail_seen = 0
    for i, x in enumerate(X):
        worst = {}
        for corner, checks in worst_case_checks(problem, x):
            assert not isinstance(checks, Exception), checks
            for c in checks:
                g = -c.margin / abs(c.limit) if math.isfinite(c.margin) else 1.0
                if c.status == "FAIL" and not math.isfinite(c.value):
                    g = 1.0
                worst[c.name] = max(worst.get(c.name, -math.inf), g)
        assert set(worst) == set(ev.constraints)
        for name, g in worst.items():
            got = ev.constraints[name][i]
            if g >= 1.0 or got >= 1.0:                     # a shift that does not synchronize: both fail
                assert got >= 0 and g >= 0, (name, got, g)
            else:
                assert got == pytest.approx(g, rel=1e-9, abs=1e-12), (i, name)
        n_fail_seen += any(g >= 0 for g in worst.values())
        assert bool(ev.feasible[i]) == all(g < 0 for g in worst.values())
    assert 0 < n_fail_seen < len(X)                        # the sample holds passing and failing designs


def test_the_cone_angle_as_an_equivalent_mu_is_exact():
    """A design's cone angle reaches the batch as an equivalent mu_cone: its t_sync equals simulate_shift's on
    the design's own parameter set (cone angle and width set) to 1e-12."""
    from synchrosim import simulate_shift

    problem = design_problem(fork_force_n=2000, delta_rpm=200)
    X = _random_designs(problem, 4, seed=11)
    ev = evaluate_designs(problem, X)
    synced = 0
    for i, x in enumerate(X):
        ps, F, mu = design_params(problem, x)
        ts = [simulate_shift(a, b, engine_rpm=(9000 if b > a else 2000), delta_rpm=200, fork_force_n=F, mu_cone=mu,
                             params=ps).t_sync for a, b in problem.shifts]
        expected = math.inf if None in ts else max(ts) * 1e3      # a shift that does not synchronize: no time
        assert ev.detail["t_sync_max_ms"][i] == pytest.approx(expected, rel=1e-12)
        synced += expected < math.inf
    assert synced >= 2


def _toml_with_diameter(text, factor):
    m = re.search(r'cone_diameter = "([0-9.e+-]+) m"', text)
    return text.replace(m.group(0), f'cone_diameter = "{float(m.group(1)) * factor!r} m"')


def test_issue_must_show_the_optimum_passes_check_and_a_2_percent_smaller_diameter_fails(tmp_path, capsys):
    """Issue 14: `optimize --force 3000 --delta-rpm 100 --out best.toml` gives a design that `check --params
    best.toml --force 3000 --delta-rpm 100 --strict` passes; the same design with a 2 % smaller cone diameter
    fails it (the optimum is on its constraint)."""
    best = tmp_path / "best.toml"
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--out", best, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["feasible"] and d["written"]["out"] == str(best)
    assert d["conditions"]["fork_force_n"] == 3000 and d["conditions"]["delta_rpm"] == 100
    assert "cone_diameter_mm" in d["limited_by"] and d["binding"]
    rc, out, err = call(capsys, "check", "--params", best, "--force", 3000, "--delta-rpm", 100, "--strict")
    assert rc == 0, out
    assert " 0 FAIL" in out
    smaller = tmp_path / "smaller.toml"
    smaller.write_text(_toml_with_diameter(best.read_text(), 0.98))
    rc, out, err = call(capsys, "check", "--params", smaller, "--force", 3000, "--delta-rpm", 100, "--strict")
    assert rc == 1
    assert "FAIL" in out
    # the file holds the optimizer's design to the last bit
    ps = load_params(str(best))
    assert ps.synchronizer.cone_diameter == d["design"]["cone_diameter_mm"] * 1e-3 or \
        ps.synchronizer.cone_diameter == pytest.approx(d["design"]["cone_diameter_mm"] * 1e-3, rel=1e-15)
    assert ps.synchronizer.n_cones == d["design"]["n_cones"]


def test_every_continuous_variable_that_changes_the_area_is_stopped_by_a_check():
    """With one objective, each variable the area depends on sits where a check stops it: 0.1 % further in the
    area's favour fails design_checks, the design itself passes at every corner."""
    r = optimize(fork_force_n=2000, delta_rpm=300, tolerances=["mu_cone=0.02"], pop_size=24, generations=15, seed=2)
    assert r.feasible
    for corner, checks in r.checks:
        assert not any(c.status == "FAIL" for c in checks), corner
    p = r.problem
    for name in ("cone_diameter_mm", "cone_width_mm"):
        j = p.free.index(name)
        if "bound" in r.limited_by[name] and "fails" not in r.limited_by[name]:     # its bound stops it instead
            continue
        x = r.x.copy()
        x[j] *= 0.999
        assert evaluate_designs(p, x[None, :]).objectives[0, 0] < r.objectives["area"]
        fails = [c for _, cs in worst_case_checks(p, x) for c in cs if c.status == "FAIL"]
        assert fails, name
    assert r.binding and all(b["relative_margin"] < 0.01 for b in r.binding)


def test_the_worst_case_of_a_tolerance_is_what_check_passes_at_both_ends(tmp_path, capsys):
    """--tolerance mu_cone=0.02: the written design passes `check --strict` at mu 0.08, 0.10 and 0.12; the binding
    check is at one end of the tolerance, not at the nominal value."""
    best = tmp_path / "best.toml"
    rc, out, err = call(capsys, "optimize", "--force", 2000, "--delta-rpm", 300, "--tolerance", "mu_cone=0.02",
                        "--generations", 15, "--pop-size", 24, "--out", best, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["tolerances"] == {"mu_cone": "+-0.02"}
    assert all(b["corner"] for b in d["binding"][:1])              # the tightest check is at a corner
    for mu in (0.08, 0.10, 0.12):
        rc, out, _ = call(capsys, "check", "--params", best, "--force", 2000, "--delta-rpm", 300, "--mu", mu,
                          "--strict")
        assert rc == 0, (mu, out)


def test_the_pareto_front_is_non_dominated_and_feasible(tmp_path, capsys):
    """--objective area,shift_time: every front design passes the checks (the batched evaluation), none
    dominates another, the CSV names its units and the figure is written."""
    front, png = tmp_path / "front.csv", tmp_path / "front.png"
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--objective", "area,shift_time",
                        "--generations", 25, "--front", front, "--plot", png, "--json")
    assert rc == 0, err
    d = json.loads(out)
    pts = np.array([[f["objectives"]["area"], f["objectives"]["shift_time"]] for f in d["pareto_front"]])
    assert len(pts) >= 5
    for i in range(len(pts)):
        dominated = np.all(pts <= pts[i], axis=1) & np.any(pts < pts[i], axis=1)
        assert not dominated.any()
    assert pts[:, 1].max() > 1.2 * pts[:, 1].min()                 # a real trade-off, not one point
    import pandas as pd

    df = pd.read_csv(front)
    assert {"cone_diameter_mm", "cone_width_mm", "friction_area_mm2", "shift_time_ms"} <= set(df.columns)
    problem = design_problem(fork_force_n=3000, delta_rpm=100, objectives="area,shift_time")
    X = df[list(problem.free)].to_numpy()
    assert evaluate_designs(problem, X).feasible.all()
    assert png.stat().st_size > 10_000


def test_integers_fixes_and_bounds_are_kept():
    r = optimize(fork_force_n=3000, delta_rpm=100, fix=["n_cones=2"], bounds=["cone_angle_deg=6:8"],
                 pop_size=16, generations=8)
    assert r.design["n_cones"] == 2 and isinstance(r.design["n_cones"], int)
    assert 6.0 <= r.design["cone_angle_deg"] <= 8.0
    assert "n_cones" not in r.problem.free
    r = optimize(delta_rpm=300, pop_size=24, generations=25)            # no --force: the force is a design variable
    assert r.feasible
    assert "fork_force_n" in r.problem.free and "fork_force_n" in r.limited_by
    assert r.to_json()["conditions"]["fork_force_n"] is None
    # the design's own force is what check needs: the written file's scenario holds it
    assert r.params.scenario.fork_force == r.design["fork_force_n"]


def test_no_feasible_design_says_what_fails_and_writes_nothing(tmp_path, capsys):
    best = tmp_path / "best.toml"
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--fix", "cone_width_mm=4",
                        "--fix", "n_cones=1", "--bound", "cone_diameter_mm=40:45", "--generations", 5,
                        "--pop-size", 12, "--out", best)
    assert rc == 1
    assert "no design within the bounds passes every check" in out and "specific_power" in out
    assert not best.exists()


@pytest.mark.parametrize("args, parts", [
    (("--tolerance", "mu_con=0.02"), ("--tolerance 'mu_con'", "mu_cone")),
    (("--tolerance", "mu_cone=-1"), ("mu_cone=-1", "[0, inf)")),
    (("--bound", "cone_diameter_mm=90:80"), ("--bound", "LOW < HIGH", "mm")),
    (("--fix", "n_cone=3"), ("--fix 'n_cone'", "n_cones")),
    (("--objective", "weight"), ("objective 'weight'",)),
    (("--bound", "cone_width_mm=0:10"), ("cone_width_mm (lower bound)", "0")),
    (("--fix", "n_cones=2.5"), ("n_cones", "2.5")),
    (("--front", "f.csv"), ("--front", "two or more objectives")),
])
def test_bad_inputs_exit_2_naming_the_parameter(capsys, args, parts):
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--generations", 2, *args)
    assert_user_error(rc, err, *parts)


def test_a_set_with_an_explicit_friction_area_is_refused(tmp_path, capsys):
    f = tmp_path / "area.toml"
    f.write_text('base = "antonini2016"\n[synchronizer]\nfriction_area = "7250 mm^2"\n')
    rc, out, err = call(capsys, "optimize", "--params", f, "--force", 3000)
    assert_user_error(rc, err, "synchronizer.friction_area", "cone_width")


def test_parse_tolerance_percent():
    assert parse_tolerance("fork_force_n=5%") == ("fork_force_n", 0.05, True)
    p = design_problem(fork_force_n=2000, tolerances=["fork_force_n=5%"])
    ps, F, _ = design_params(p, np.array([3, 84.1, 9.0, 6.55, 40.0]), {"fork_force_n": -1.0})
    assert F == pytest.approx(1900.0, rel=1e-15)


def test_populations_on_a_local_dask_cluster_are_identical():
    """The population's evaluation in chunks on two Dask workers equals one process's, bit for bit."""
    pytest.importorskip("dask.distributed")
    from synchrosim.cluster import cluster_client

    problem = design_problem(fork_force_n=2500, delta_rpm=200, tolerances=["mu_cone=0.02"])
    X = _random_designs(problem, 30, seed=5)
    one = evaluate_designs(problem, X)
    with cluster_client("local:2") as client:
        two = evaluate_designs(problem, X, client=client, chunks=3)
    assert np.array_equal(one.objectives, two.objectives, equal_nan=True)
    for k in one.constraints:
        assert np.array_equal(one.constraints[k], two.constraints[k], equal_nan=True)


def test_the_reliability_is_the_fraction_of_samples_design_checks_passes():
    """With --reliability, a design's passing fraction (one batch over the samples) equals the fraction of the
    same samples at which design_checks, run on each sample's own parameter set, has no FAIL."""
    import dataclasses

    problem = design_problem(fork_force_n=3000, delta_rpm=100, tolerances=["mu_cone=0.02", "cone_angle_deg=0.3"],
                             reliability=0.9, samples=48, sigmas=1.0, seed=4)
    assert len(problem.corners) == 49 and problem.check_corners == ({},)
    best = optimize(fork_force_n=3000, delta_rpm=100, tolerances=["mu_cone=0.02", "cone_angle_deg=0.3"],
                    pop_size=16, generations=6)
    x = best.x          # on its constraints at the box's corners; samples of sigma = half-width go beyond it
    every = dataclasses.replace(problem, corners=problem.corners[1:], reliability=None)
    passes = [not any(c.status == "FAIL" for c in checks) for _, checks in worst_case_checks(every, x)]
    frac = float(passing_fraction(problem, x)[0])
    assert frac == pytest.approx(np.mean(passes), abs=1e-12)
    assert 0.0 < frac < 1.0


def test_a_reliability_design_reaches_its_probability_and_passes_check_at_nominal(tmp_path, capsys):
    """--reliability 0.99 with mu_cone +- 0.02 as three sigma: at least 99 % of the search's samples pass every
    check; 4096 fresh samples agree within the search's sampling error (4 sigma of a 512-sample estimate);
    check --strict passes the written design at the nominal mu; its area is no larger than the worst case's
    (the worst case is the more demanding requirement, and seeds the search)."""
    best = tmp_path / "best.toml"
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--tolerance", "mu_cone=0.02",
                        "--reliability", 0.99, "--generations", 20, "--out", best, "--json")
    assert rc == 0, err
    d = json.loads(out)
    rel = d["reliability"]
    assert rel["achieved_on_samples"] >= 0.99 and rel["samples"] == 512
    assert rel["independent_estimate"] >= 0.99            # stepped back until the fresh samples reach it
    assert rel["independent_ci95"][0] < rel["independent_estimate"] < rel["independent_ci95"][1]
    rc, out, _ = call(capsys, "check", "--params", best, "--force", 3000, "--delta-rpm", 100, "--strict")
    assert rc == 0, out
    worst = optimize(fork_force_n=3000, delta_rpm=100, tolerances=["mu_cone=0.02"], generations=20)
    assert d["objectives"]["area"] <= worst.objectives["area"] * (1 + 1e-6)


def test_a_material_adds_its_limits_and_several_make_it_a_design_variable(tmp_path, capsys):
    """--material carbon: its sliding coefficient is the nominal mu and its limits (surface temperature) are
    checks; the written design passes `check --material carbon --strict`. Several materials: one search each,
    the smallest kept; a material without a friction coefficient is reported, not fatal."""
    best = tmp_path / "best.toml"
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--material", "carbon",
                        "--generations", 10, "--pop-size", 20, "--out", best, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["material"] == "carbon" and d["conditions"]["mu_cone"] == 0.085      # materials.toml: carbon 0.085
    rc, out, _ = call(capsys, "check", "--params", best, "--force", 3000, "--delta-rpm", 100, "--material", "carbon",
                      "--strict")
    assert rc == 0, out
    assert "surface_temperature" in out
    r = optimize(fork_force_n=3000, delta_rpm=100, material=["brass", "carbon", "sintered"], pop_size=20,
                 generations=10)
    table = {m["material"]: m for m in r.materials}
    assert table["brass"]["feasible"] and table["carbon"]["feasible"]
    assert not table["sintered"]["feasible"] and "mu_dynamic" in table["sintered"]["message"]
    assert r.problem.material.name == min(("brass", "carbon"), key=lambda k: table[k]["objectives"]["area"])


def test_the_temperature_objective_is_the_batch_loads_peak_surface_temperature():
    """--objective temperature: the objective is the highest peak surface temperature over every shift, as
    solve_batch(loads=True) gives it for the design's own parameter set."""
    from synchrosim import solve_batch

    r = optimize(fork_force_n=3000, delta_rpm=100, objective="temperature", pop_size=12, generations=4)
    assert r.feasible
    p = r.problem
    cases = {"shift_from": [a for a, _ in p.shifts], "shift_to": [b for _, b in p.shifts],
             "engine_rpm": [(9000.0 if b > a else 2000.0) for a, b in p.shifts], "delta_rpm": 100.0,
             "fork_force_n": 3000.0}
    df = solve_batch(cases, params=r.params, loads=True)
    assert r.objectives["temperature"] == pytest.approx(df["peak_surface_temperature_c"].max(), rel=1e-9)


def test_the_command_on_a_local_dask_cluster_gives_the_same_design_to_the_bit(tmp_path):
    """`optimize --dask local:2` in a fresh process writes the same design, to the last bit, as without it (the
    cluster's thread settings must not reach this process's own SLSQP)."""
    pytest.importorskip("dask.distributed")
    import os
    import subprocess
    import sys

    def run(*extra):
        out = subprocess.run([sys.executable, "-m", "synchrosim.cli", "optimize", "--force", "3000", "--delta-rpm",
                              "100", "--generations", "10", "--json", *extra], capture_output=True, text=True,
                             cwd=tmp_path, env={**os.environ}, timeout=300)
        assert out.returncode == 0, out.stderr
        d = json.loads(out.stdout)
        return d["design"], d["objectives"]

    assert run() == run("--dask", "local:2")


@pytest.mark.parametrize("tol, parts", [
    ("mu_cone=0.2", ("--tolerance mu_cone=0.2", "-0.1", "below 0.1")),
    ("mu_flank=0.2", ("--tolerance mu_flank=0.2", ">= 0")),
    ("fork_force_n=4000", ("--tolerance fork_force_n=4000", "below 3000")),
])
def test_a_tolerance_whose_end_leaves_the_range_is_refused(capsys, tol, parts):
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--tolerance", tol,
                        "--generations", 2, "--pop-size", 8)
    assert_user_error(rc, err, *parts)


def test_a_design_whose_tolerance_corner_leaves_a_range_fails_there():
    """cone_width_mm +- 30 mm takes every width of its bounds (4-25 mm) below 0 at one corner: no design is
    feasible, in the batch as in design_checks (a negative area is not a passing specific power)."""
    p = design_problem(fork_force_n=3000, delta_rpm=100, tolerances=["cone_width_mm=30"])
    x = np.array([3, 105.04, 25.0, 12.0, 35.9])
    assert not evaluate_designs(p, x[None, :]).feasible[0]
    assert any(isinstance(checks, Exception) for _, checks in worst_case_checks(p, x))


def test_the_written_file_names_the_check_that_judges_it_with_a_material_and_its_own_mu(tmp_path, capsys):
    """--material carbon --mu 0.12: the file's header gives the check command (with --mu: check --material
    otherwise takes the material's 0.085); that command passes."""
    best = tmp_path / "best.toml"
    rc, out, err = call(capsys, "optimize", "--force", 2000, "--delta-rpm", 300, "--material", "carbon", "--mu", 0.12,
                        "--generations", 10, "--pop-size", 16, "--out", best, "--json")
    assert rc == 0, err
    cmd = json.loads(out)["check_command"]
    assert "--material carbon" in cmd and "--mu 0.12" in cmd
    header = [ln for ln in best.read_text().splitlines() if ln.startswith("# judge it with: ")][0]
    assert "--mu 0.12" in header
    argv = cmd.split()[1:]
    rc, out, _ = call(capsys, *argv)
    assert rc == 0, out


def test_a_set_without_a_cone_width_is_refused(tmp_path, capsys):
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "src" / "synchrosim" / "params" / "data" / "antonini2016.toml"
    f = tmp_path / "nowidth.toml"
    f.write_text("\n".join(ln for ln in src.read_text().splitlines() if not ln.startswith("cone_width")) + "\n")
    rc, out, err = call(capsys, "optimize", "--params", f, "--force", 3000)
    assert_user_error(rc, err, "synchronizer.cone_width")


def test_a_parameter_set_object_is_written_whole_and_loads(tmp_path, capsys):
    """optimize(ParameterSet) has no file to name as base: the whole set is written, in SI to the last digit, and
    check passes it."""
    ps = load_params().replace(vehicle={"engine_inertia": 0.12})
    r = optimize(ps, fork_force_n=3000, delta_rpm=100, pop_size=16, generations=8)
    assert r.feasible
    path = tmp_path / "whole.toml"
    r.write(path)
    assert "base =" not in path.read_text()
    back = load_params(str(path))
    assert back.vehicle == r.params.vehicle and back.synchronizer == r.params.synchronizer
    assert back.gearbox == ps.gearbox and back.design == ps.design
    rc, out, _ = call(capsys, "check", "--params", path, "--force", 3000, "--delta-rpm", 100, "--strict")
    assert rc == 0, out


def test_no_design_gives_valid_json_and_writes_nothing(tmp_path, capsys):
    """A search with no feasible design: valid JSON (no Infinity), exit 1, neither the file nor the front written
    nor claimed; the API refuses to write it."""
    best, front = tmp_path / "best.toml", tmp_path / "front.csv"
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 1000, "--fix", "cone_width_mm=4",
                        "--fix", "n_cones=1", "--fix", "cone_angle_deg=5", "--bound", "cone_diameter_mm=40:45",
                        "--objective", "area,shift_time", "--generations", 2, "--pop-size", 8, "--out", best,
                        "--front", front, "--json")
    assert rc == 1
    d = json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
    assert not d["feasible"] and d["written"] == {"out": None, "front": None, "plot": None}
    assert not best.exists() and not front.exists()
    r = optimize(fork_force_n=3000, delta_rpm=1000, fix=["cone_width_mm=4", "n_cones=1"],
                 bounds=["cone_diameter_mm=40:45"], pop_size=8, generations=2)
    with pytest.raises(Exception, match="not written"):
        r.write(best)
    assert not best.exists()


@pytest.mark.parametrize("args, parts", [
    (("--fix", "cone_width_mm=9", "--bound", "cone_width_mm=5:10"), ("cone_width_mm", "both bounded")),
    (("--bound", "fork_force_n=100:200"), ("--bound fork_force_n", "without --force")),
    (("--bound", "n_cones=1.2:1.8"), ("n_cones", "1.2:1.8", "no whole number")),
    (("--samples", 64), ("--samples", "--reliability")),
    (("--reliability", 1.0, "--tolerance", "mu_cone=0.01"), ("reliability", "1")),
])
def test_more_bad_inputs_exit_2(capsys, args, parts):
    rc, out, err = call(capsys, "optimize", "--force", 3000, "--delta-rpm", 100, "--generations", 2, *args)
    assert_user_error(rc, err, *parts)
