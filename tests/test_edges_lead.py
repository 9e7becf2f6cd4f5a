"""Issue 8 items closed at integration: sweep design-check warnings, --plot-variable alone."""

import pytest

from synchrosim.cli.main import main


def _run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_sweep_says_when_a_design_check_fails(tmp_path, capsys):
    """`sweep --mu 2` breaks self-locking (Eq. 5: mu_c <= tan 6.55 deg = 0.1148) at every point."""
    rc, out, err = _run(capsys, "sweep", "--mu", "2", "--vary", "fork_force_n=500:3000:3",
                        "-o", str(tmp_path / "s.csv"), "--no-progress")
    assert rc == 0
    assert "warning: self_locking FAILS on this sweep's grid" in err
    assert "tan(6.55 deg) = 0.1148" in err


def test_sweep_names_the_corner_where_a_check_fails(tmp_path, capsys):
    """mu from 0.08 to 0.14 crosses tan 6.55 deg: self-locking fails at the mu = 0.14 corner only;
    20 kN exceeds the 17.81 kN ring-yield force (SEED_NOTES, 400 MPa)."""
    rc, out, err = _run(capsys, "sweep", "--vary", "mu_cone=0.08:0.14:4", "--vary", "fork_force_n=500:20000:3",
                        "-o", str(tmp_path / "s.csv"), "--no-progress")
    assert rc == 0
    lines = [l for l in err.splitlines() if l.startswith("warning: self_locking")]
    assert len(lines) == 1 and "mu_cone = 0.14" in lines[0]
    assert any(l.startswith("warning: ring_yield") and "fork_force_n = 20000" in l for l in err.splitlines())


def test_sweep_within_the_limits_warns_of_nothing(tmp_path, capsys):
    rc, out, err = _run(capsys, "sweep", "--from", "2", "--to", "3", "--engine-rpm", "6000", "--delta-rpm", "200",
                        "--vary", "fork_force_n=2500:2700:2", "-o", str(tmp_path / "s.csv"), "--no-progress")
    assert rc == 0
    assert "warning:" not in err


def test_plot_variable_without_plot_is_refused_before_the_work(tmp_path, capsys):
    rc, out, err = _run(capsys, "sweep", "--vary", "fork_force_n=500:3000:3", "-o", str(tmp_path / "s.csv"),
                        "--plot-variable", "t_sync_s")
    assert rc == 2
    assert "--plot-variable" in err and "--plot FILE" in err
    assert not (tmp_path / "s.csv").exists()
    assert "Traceback" not in err


def test_batch_and_sweep_results_carry_the_friction_area(tmp_path):
    """The output says which friction area the specific powers used: A = n_cones pi D_m b_w per row
    (b_w = 7250 mm^2 / (3 pi 84.1 mm), so the thesis geometry gives Table 4's 7250 mm^2)."""
    import math

    import numpy as np

    import synchrosim
    from synchrosim.analyses.sweep import sweep

    b_w = 7250.0 / (3 * math.pi * 84.1)
    out = synchrosim.solve_batch({"shift_from": 1, "shift_to": 2, "n_cones": np.array([1, 4, 3]),
                                  "cone_diameter_mm": np.array([60.0, 100.0, 84.1])})
    assert np.allclose(out["friction_area_mm2"], [math.pi * 60 * b_w, 4 * math.pi * 100 * b_w, 7250.0], rtol=1e-12)
    ds = sweep({"shift_from": 1, "shift_to": 2}, {"n_cones": [1, 2, 3]})
    assert np.allclose(ds["friction_area_mm2"].values, [7250 / 3, 2 * 7250 / 3, 7250], rtol=1e-12)
    assert ds["friction_area_mm2"].attrs.get("units") == "mm^2"
    # the lowest engine speed is a sweep result too (an upshift's engine falls: it ends lowest)
    assert np.array_equal(ds["engine_rpm_min"].values, ds["engine_rpm_end"].values)
