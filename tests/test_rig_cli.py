"""``synchrosim rig``: identify, engage, synth (synchrosim.rig.cli).

The main paths run the installed script (exit codes, stderr, no traceback);
the error cases call ``synchrosim.cli.main.main`` in-process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from synchrosim.cli.main import main
from cli_helpers import call, assert_user_error

_SCRIPT = Path(sys.executable).with_name("synchrosim")
CLI = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "synchrosim.cli.main"]
TABLE1_LOW = (0.0429, 0.026, 0.18)            # Table 1, gearbox disengaged
RUN_KEYS = {"file", "inertia_kg_m2", "viscous_drag_n_m_s", "coulomb_torque_n_m", "inertia_se_kg_m2",
            "viscous_drag_se_n_m_s", "coulomb_torque_se_n_m"}
SUMMARY_KEYS = {"inertia_kg_m2", "viscous_drag_n_m_s", "coulomb_torque_n_m", "inertia_ci95_kg_m2",
                "viscous_drag_ci95_n_m_s", "coulomb_torque_ci95_n_m"}


def run_cli(*args, cwd):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(CLI + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=120,
                          env=env)


@pytest.fixture(scope="module")
def pulls(tmp_path_factory):
    d = tmp_path_factory.mktemp("pulls")
    r = run_cli("rig", "synth", "pull", "--out", d, "--runs", 3, "--seed", 7, cwd=d)
    assert r.returncode == 0, r.stderr
    return d, r.stdout


def test_synth_writes_labelled_files(pulls):
    d, out = pulls
    names = sorted(p.name for p in d.iterdir())
    assert len(names) == 6 and all(n.startswith("synthetic_pull_low_seed7_") for n in names)
    assert {Path(n).suffix for n in names} == {".mat", ".csv"}
    assert "SYNTHETIC" in out and "0.0429" in out
    raw = scipy.io.loadmat(d / "synthetic_pull_low_seed7_000.mat")
    assert raw["data"].shape[1] == 4 and int(raw["synthetic"][0, 0]) == 1
    assert (d / "synthetic_pull_low_seed7_000.csv").read_text().startswith("# SYNTHETIC")


def test_identify_json_from_the_cli_without_a_guess(pulls):
    d, _ = pulls
    mats = sorted(str(p) for p in d.glob("*.mat"))
    r = run_cli("rig", "identify", *mats, "--json", cwd=d)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert set(data) == {"runs", "summary"}
    assert len(data["runs"]) == 3
    for run, path in zip(data["runs"], mats):
        assert RUN_KEYS <= set(run)
        assert run["file"] == path and run["synthetic"] is True and run["start_source"] == "data"
        est = np.array([run["inertia_kg_m2"], run["viscous_drag_n_m_s"], run["coulomb_torque_n_m"]])
        assert np.all(np.abs(est / TABLE1_LOW - 1) < [0.03, 0.05, 0.05])     # the accuracy
    assert SUMMARY_KEYS <= set(data["summary"])
    s = data["summary"]
    assert s["n_runs"] == 3 and s["synthetic"] is True
    assert abs(s["inertia_kg_m2"] - 0.0429) < 0.03 * 0.0429


def test_identify_text_and_plots(pulls, tmp_path):
    d, _ = pulls
    csvs = sorted(d.glob("*.csv"))[:2]
    r = run_cli("rig", "identify", *csvs, "--plot", tmp_path / "plots", cwd=d)
    assert r.returncode == 0, r.stderr
    assert "inertia" in r.stdout and "kg m^2" in r.stdout and "SYNTHETIC" in r.stdout
    pngs = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert pngs == ["runs_summary.png", "synthetic_pull_low_seed7_000_fit.png", "synthetic_pull_low_seed7_001_fit.png"]


def test_identify_with_factors_and_initial(pulls, capsys):
    d, _ = pulls
    mat = d / "synthetic_pull_low_seed7_000.mat"
    rc, out, err = call(capsys, "rig", "identify", mat, "--json", "--initial", 0.1, 0.15, 0.5)
    assert rc == 0, err
    run = json.loads(out)["runs"][0]
    assert run["start_source"] == "user" and run["interpolation"] == "fourth-order"
    rc, out_lin, _ = call(capsys, "rig", "identify", mat, "--json", "--interpolation", "linear")
    assert json.loads(out_lin)["runs"][0]["interpolation"] == "linear"
    rc, out2, _ = call(capsys, "rig", "identify", mat, "--json", "--sensor-ratio", 0.3429 * 2,
                       "--spindle-diameter", 0.16002)
    run2 = json.loads(out2)["runs"][0]
    # twice the speed for the same torque: half the inertia (Eq. 9 is linear in J w)
    assert run2["inertia_kg_m2"] == pytest.approx(run["inertia_kg_m2"] / 2, rel=1e-3)


@pytest.fixture(scope="module")
def engagement(tmp_path_factory):
    d = tmp_path_factory.mktemp("engage")
    rc = main(["rig", "synth", "engagement", "--out", str(d), "--config", "high", "--synchronizer", "2",
               "--format", "mat", "--json"])
    assert rc == 0
    return d / "synthetic_engagement_high_sync2_seed0_000.mat"


def test_engage_json_and_plot(engagement, tmp_path, capsys):
    rc, out, err = call(capsys, "rig", "engage", engagement, "--synchronizer", 2, "--config", "high", "--json",
                        "--plot", tmp_path / "fig4_4.png")
    assert rc == 0, err
    d = json.loads(out)
    assert d["synced"] and abs(d["sync_time_error_pct"]) < 1.0
    assert d["fork_torque_effect_pct"] > 0
    assert abs(d["t_sync_simulated_s"] / d["truth_t_sync_from_onset_s"] - 1) < 0.01
    assert (tmp_path / "fig4_4.png").read_bytes()[:4] == b"\x89PNG"


def test_engage_text(engagement, capsys):
    rc, out, err = call(capsys, "rig", "engage", engagement, "--synchronizer", 2, "--config", "high")
    assert rc == 0 and "synchronization time" in out and "SYNTHETIC" in out


def test_engage_with_an_identified_config(pulls, engagement, tmp_path, capsys):
    d, _ = pulls
    rc, out, _ = call(capsys, "rig", "identify", d / "synthetic_pull_low_seed7_000.mat", "--json")
    cfg = tmp_path / "low.json"
    cfg.write_text(out)
    rc, out, err = call(capsys, "rig", "engage", engagement, "--synchronizer", 2, "--config", cfg, "--json")
    assert rc == 0, err
    # the record was braking the high-drag spindle: with the low spindle the model is far off
    assert json.loads(out)["sync_time_error_pct"] > 10


# --------------------------------------------------------------------------- bad input: exit 2, one line

def test_missing_run(capsys, tmp_path):
    assert_user_error(*call(capsys, "rig", "identify", tmp_path / "none.mat")[::2], "does not exist")


def test_bad_sensor_ratio(pulls, capsys):
    d, _ = pulls
    rc, _, err = call(capsys, "rig", "identify", d / "synthetic_pull_low_seed7_000.mat", "--sensor-ratio", -1)
    assert_user_error(rc, err, "--sensor-ratio", "> 0")


def test_bad_spindle_diameter(pulls, capsys):
    d, _ = pulls
    rc, _, err = call(capsys, "rig", "identify", d / "synthetic_pull_low_seed7_000.mat", "--spindle-diameter", 0)
    assert_user_error(rc, err, "--spindle-diameter", "> 0 m")


def test_bad_initial(pulls, capsys):
    d, _ = pulls
    rc, _, err = call(capsys, "rig", "identify", d / "synthetic_pull_low_seed7_000.mat", "--initial", 0.1, -1, 1)
    assert_user_error(rc, err, "--initial D")


def test_wrong_matrix_shape(capsys, tmp_path):
    p = tmp_path / "bad.mat"
    scipy.io.savemat(p, {"data": np.ones((40, 3))})
    assert_user_error(*call(capsys, "rig", "identify", p)[::2], "shape (40, 3)")


def test_time_not_increasing(capsys, tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(f"{[0, 1, 2, 3, 2, 5, 6, 7, 8, 9, 10, 11][i]},1,1"
                                                            for i in range(12)))
    assert_user_error(*call(capsys, "rig", "identify", p)[::2], "time is not increasing")


def test_engage_bad_config(engagement, capsys):
    rc, _, err = call(capsys, "rig", "engage", engagement, "--synchronizer", 1, "--config", "medium")
    assert_user_error(rc, err, "medium", "low, high")


def test_engage_bad_synchronizer_is_a_usage_error(engagement, capsys):
    rc, _, err = call(capsys, "rig", "engage", engagement, "--synchronizer", 3, "--config", "low")
    assert rc == 2 and "invalid choice: '3'" in err and "Traceback" not in err


def test_engage_bad_plot_suffix(engagement, capsys):
    rc, _, err = call(capsys, "rig", "engage", engagement, "--synchronizer", 1, "--config", "low", "--plot", "x.doc")
    assert_user_error(rc, err, "unknown format 'doc'")


def test_engage_a_pull_record(pulls, capsys):
    d, _ = pulls
    rc, _, err = call(capsys, "rig", "engage", d / "synthetic_pull_low_seed7_000.mat", "--synchronizer", 1,
                      "--config", "low")
    assert_user_error(rc, err, "at rest at the start")


@pytest.mark.parametrize("args,part", [(["--runs", "0"], "--runs"), (["--force-noise", "-1"], "--force-noise"),
                                       (["--omega0", "5"], "--omega0 applies to engagement"),
                                       (["--sample-rate", "0"], "--sample-rate")])
def test_synth_bad_options(capsys, tmp_path, args, part):
    rc, _, err = call(capsys, "rig", "synth", "pull", "--out", tmp_path, *args)
    assert_user_error(rc, err, part)


def test_rig_without_subcommand_prints_help(capsys):
    rc, out, _ = call(capsys, "rig")
    assert rc == 2 and "identify" in out and "engage" in out and "synth" in out


def test_help_is_lazy(tmp_path):
    code = ("import sys, synchrosim.cli.main as m\n"
            "try:\n    m.main(['rig', 'identify', '--help'])\nexcept SystemExit:\n    pass\n"
            "heavy = [k for k in ('numpy', 'pandas', 'scipy', 'numba', 'matplotlib', 'pint') if k in sys.modules]\n"
            "print('HEAVY', heavy)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert "HEAVY []" in r.stdout, r.stdout + r.stderr
    assert "[kg m^2]" in r.stdout and "--sensor-ratio" in r.stdout


def test_identify_a_plain_thesis_layout_mat(tmp_path, capsys):
    # a MAT file as Appendix A asks for it: only 'data' = [time force angle omega], sensor speed, clock offset
    from synchrosim.rig.synthetic import synth_pull

    rec = synth_pull("low", seed=99)
    data = np.column_stack([rec.time_s + 37.25, rec.force_n, rec.angle_rad / 0.3429, rec.omega_rad_s / 0.3429])
    path = tmp_path / "data0307_24.mat"
    scipy.io.savemat(path, {"data": data})
    rc, out, err = call(capsys, "rig", "identify", path, "--json")
    assert rc == 0, err
    run = json.loads(out)["runs"][0]
    assert run["synthetic"] is False                      # nothing in the file says otherwise
    est = np.array([run["inertia_kg_m2"], run["viscous_drag_n_m_s"], run["coulomb_torque_n_m"]])
    assert np.all(np.abs(est / TABLE1_LOW - 1) < [0.03, 0.05, 0.05])
    # with another ratio the speeds, and so J, scale: the flag is applied
    rc, out, _ = call(capsys, "rig", "identify", path, "--json", "--sensor-ratio", 0.3429 / 2)
    assert json.loads(out)["runs"][0]["inertia_kg_m2"] == pytest.approx(2 * run["inertia_kg_m2"], rel=1e-3)
