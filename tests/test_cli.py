"""The ``synchrosim`` command line: shift, batch, params.

The main paths run the installed script as a subprocess (that is what users
run: exit codes, stderr, no traceback). The many small error cases call
``synchrosim.cli.main.main(argv)`` in-process, which is what the script calls.
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from synchrosim.api import OUTPUT_COLUMNS
from synchrosim.cli.main import main
from cli_helpers import call, assert_user_error

T_FIG_5_4 = 0.0336495  # s
FIG_5_4_ARGS = ["--from", "1", "--to", "2", "--engine-rpm", "9000", "--delta-rpm", "500", "--force", "1500"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

_SCRIPT = Path(sys.executable).with_name("synchrosim")
CLI = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "synchrosim.cli.main"]


def run_cli(*args, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(CLI + [str(a) for a in args], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env=env)


def umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_cases(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- help, start-up

def test_help_exits_zero(tmp_path):
    r = run_cli("--help", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for command in ("shift", "batch", "params"):
        assert command in r.stdout
    assert r.stderr == ""


def test_help_does_not_import_heavy_modules(tmp_path):
    code = textwrap.dedent("""
        import sys
        import synchrosim.cli.main as m
        parser = m.build_parser()
        parser.parse_args(["shift", "--force", "1500", "--from", "1", "--to", "2"])
        for argv in (["--help"], ["shift", "--help"], ["batch", "--help"], ["--version"]):
            try:
                m.main(argv)
            except SystemExit as e:
                assert e.code == 0, (argv, e.code)
        heavy = [k for k in ("numpy", "pandas", "scipy", "numba", "matplotlib", "pint") if k in sys.modules]
        print("HEAVY=" + ",".join(heavy))
    """)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "HEAVY=\n" in r.stdout, r.stdout


def test_shift_does_not_import_heavy_modules(tmp_path):
    """Issue 10: one shift, its design-check warnings and plausibility notes, and the first simulate_shift
    of a process load neither pandas, pint's registry, matplotlib, scipy nor numba's kernels."""
    code = textwrap.dedent("""
        import sys
        import synchrosim
        import synchrosim.cli.main as m
        assert m.main(["shift", "--force", "1500"]) == 0
        assert m.main(["shift", "--force", "1500", "--mu", "2", "--json"]) == 0     # self-locking fails
        assert m.main(["shift", "--from", "3", "--to", "2", "--force", "300"]) == 0  # a downshift's checks
        r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
        heavy = [k for k in ("pandas", "pint", "matplotlib", "scipy", "numba") if k in sys.modules]
        print("HEAVY=" + ",".join(heavy))
    """)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "HEAVY=\n" in r.stdout, r.stdout[-500:]
    assert '"self_locking FAILS for these inputs' in r.stdout                          # in the JSON
    assert "warning: design check engine_idle FAILS for these inputs" in r.stdout


def test_interpreted_closed_form_matches_the_compiled_kernel():
    """The few-row path (the closed form's own source, interpreted) gives the compiled kernel's results
    to the last bit, for every status, on random scenarios (issue 10: same results without numba)."""
    import numpy as np

    from synchrosim.model import RPM, shift_coefficients
    from synchrosim.params import load_params
    from synchrosim.solvers import closed_form, interpreted

    p = load_params()
    rng = np.random.default_rng(10)
    n, ng = 400, p.gearbox.n_gears
    a = rng.integers(1, ng + 1, n)
    b = np.where(rng.random(n) < 0.5, a + 1, a - 1)
    b = np.where(b < 1, 2, np.where(b > ng, ng - 1, b))
    w = rng.uniform(1000, 12000, n) * RPM
    d = rng.choice([0.0, 1.0, 50.0, 500.0, 5000.0], n) * RPM * rng.uniform(0, 1, n)
    mu, dia = rng.uniform(0.02, 0.3, n), rng.uniform(0.04, 0.12, n)
    cones = rng.integers(1, 4, n).astype(float)
    force = rng.choice([0.0, 1.0, 100.0, 1500.0, 50000.0], n) * rng.uniform(0.5, 1, n)
    horizon = rng.choice([10.0, 0.01, 1e-4], n)
    c = shift_coefficients(p, a, b, w, d, mu, dia, cones)
    ref = closed_form.solve_constant_force(c.gap0, c.omega_hub0, *c.kernel_args(force), horizon)
    assert set(ref["status"].tolist()) == {0, 1, 2}          # synced, not within the horizon, never
    for i in range(n):
        ci = shift_coefficients(p, a[i:i + 1], b[i:i + 1], w[i:i + 1], d[i:i + 1], mu[i:i + 1], dia[i:i + 1],
                                cones[i:i + 1])
        one = interpreted.solve_constant_force(ci.gap0, ci.omega_hub0, *ci.kernel_args(force[i:i + 1]),
                                               horizon[i:i + 1])
        for k, v in one.items():
            assert v.tobytes() == ref[k][i:i + 1].tobytes(), (i, k, v, ref[k][i])
    assert "numba" not in vars(interpreted.closed_form())       # the interpreted module never saw numba


def test_version_and_subcommand_help(capsys):
    rc, out, _ = call(capsys, "--version")
    assert rc == 0 and out.startswith("synchrosim ")
    rc, out, _ = call(capsys, "shift", "--help")
    assert rc == 0
    for option in ("--from", "--to", "--engine-rpm", "--delta-rpm", "--force", "--force-table", "--mu",
                   "--cone-diameter", "--cones", "--horizon", "--params", "--json", "--plot"):
        assert option in out, option


# --------------------------------------------------------------------------- shift

def test_shift_prints_table(tmp_path):
    r = run_cli("shift", *FIG_5_4_ARGS, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "synced" in r.stdout
    assert "33.6495 ms" in r.stdout
    assert "not_synced" not in r.stdout


def test_shift_json(tmp_path):
    r = run_cli("shift", *FIG_5_4_ARGS, "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["status"] == "synced"
    assert data["t_sync_s"] == pytest.approx(T_FIG_5_4, rel=1e-6)
    assert data["inputs"]["shift_from"] == 1 and data["inputs"]["shift_to"] == 2
    assert data["inputs"]["fork_force_n"] == 1500.0
    assert data["parameter_set"] == "antonini2016"
    for key in ("omega_gear_end_rad_s", "omega_hub_end_rad_s", "energy_dissipated_j",
                "cone_friction_energy_j", "fork_loss_energy_j", "specific_power_w_mm2"):
        assert isinstance(data[key], float) and math.isfinite(data[key]), key
    assert data["omega_gear_end_rad_s"] == pytest.approx(data["omega_hub_end_rad_s"], rel=1e-9)


def test_shift_plot_writes_png(tmp_path):
    out = tmp_path / "plots" / "fig54.png"
    r = run_cli("shift", *FIG_5_4_ARGS, "--plot", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = out.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > 1000
    assert sorted(p.name for p in out.parent.iterdir()) == ["fig54.png"]  # no temp file left
    assert "33.6495 ms" in r.stdout


def test_shift_options(tmp_path):
    from synchrosim import simulate_shift

    r = run_cli("shift", *FIG_5_4_ARGS, "--mu", "0.12", "--cone-diameter", "90", "--cones", "2", "--json",
                cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["inputs"]["mu_cone"] == 0.12
    assert data["inputs"]["cone_diameter_mm"] == 90.0
    assert data["inputs"]["n_cones"] == 2
    expected = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, mu_cone=0.12,
                              cone_diameter_mm=90, n_cones=2, traces=False).t_sync
    assert data["t_sync_s"] == pytest.approx(expected, rel=1e-9)
    assert data["t_sync_s"] != pytest.approx(T_FIG_5_4, rel=1e-3)


def test_shift_horizon_too_short(tmp_path):
    r = run_cli("shift", *FIG_5_4_ARGS, "--horizon", "0.01", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["status"] == "not_synced_within_horizon"
    assert data["t_sync_s"] is None
    assert data["t_end_s"] == pytest.approx(0.01)


def test_shift_params_file(tmp_path):
    from synchrosim import simulate_shift

    (tmp_path / "mine.toml").write_text('base = "antonini2016"\n[synchronizer]\nmu_cone = 0.12\n'
                                        'cone_diameter = "9 cm"\n', encoding="utf-8")
    r = run_cli("shift", *FIG_5_4_ARGS, "--params", "mine.toml", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["parameter_set"] == "mine"
    assert data["inputs"]["mu_cone"] == 0.12
    assert data["inputs"]["cone_diameter_mm"] == pytest.approx(90.0)
    expected = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, mu_cone=0.12,
                              cone_diameter_mm=90, traces=False).t_sync
    assert data["t_sync_s"] == pytest.approx(expected, rel=1e-9)


def test_shift_force_table_uses_the_batched_solver(tmp_path):
    (tmp_path / "force.csv").write_text("time_s,force_n\n0,1500\n0.1,1500\n", encoding="utf-8")
    r = run_cli("shift", "--from", "1", "--to", "2", "--engine-rpm", "9000", "--delta-rpm", "500",
                "--force-table", "force.csv", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["solver"] == "batched"      # issue 9: a table runs the batched event solver (was "ode")
    assert data["status"] == "synced"
    assert data["t_sync_s"] == pytest.approx(T_FIG_5_4, rel=1e-5)  # same as the constant force


def test_shift_force_table_ramp_differs(tmp_path, capsys):
    table = tmp_path / "ramp.csv"
    table.write_text("time_s,force_n\n0,0\n0.02,1500\n", encoding="utf-8")
    rc, out, err = call(capsys, "shift", "--from", "1", "--to", "2", "--engine-rpm", "9000",
                        "--delta-rpm", "500", "--force-table", table, "--json")
    assert rc == 0, err
    data = json.loads(out)
    assert data["solver"] == "batched"      # issue 9: a table runs the batched event solver (was "ode")
    assert data["t_sync_s"] > T_FIG_5_4 * 1.01  # a slower force build-up takes longer


@pytest.mark.parametrize("args, parts", [
    (["--force", "-5"], (("--force", "fork_force"), "-5", "[0, 100000] N")),
    (["--from", "9"], (("--from", "shift_from"), "9", "[1, 7]")),
    (["--mu", "0"], (("--mu", "mu_cone"), "0", "> 0")),
])
def test_shift_bad_value_subprocess(tmp_path, args, parts):
    base = dict(zip(FIG_5_4_ARGS[::2], FIG_5_4_ARGS[1::2]))
    base.update(dict(zip(args[::2], args[1::2])))
    argv = [x for kv in base.items() for x in kv]
    r = run_cli("shift", *argv, cwd=tmp_path)
    assert_user_error(r.returncode, r.stderr, *parts)
    assert r.stdout == ""


@pytest.mark.parametrize("args, parts", [
    (["--force", "nan"], (("--force", "fork_force"), "nan", "[0, 100000] N")),
    (["--cones", "0"], (("--cones", "n_cones"), "0", "[1, 8]")),
    (["--cone-diameter", "-1"], (("--cone-diameter", "cone_diameter"), "-1", "> 0 mm")),
    (["--cone-diameter", "0"], (("--cone-diameter", "cone_diameter"), "0", "> 0 mm")),
    (["--horizon", "0"], (("--horizon", "horizon"), "0", "> 0 s")),
    (["--engine-rpm", "0"], (("--engine-rpm", "engine_rpm"), "0", "(0, 100000] rpm")),
    (["--delta-rpm", "-1"], (("--delta-rpm", "delta_rpm"), "-1", "[0, 100000] rpm")),
    (["--to", "0"], (("--to", "shift_to"), "0", "[1, 7]")),
    (["--from", "2", "--to", "2"], (("--from", "shift_from"), "2")),
    (["--mu", "-0.1"], (("--mu", "mu_cone"), "-0.1", "> 0")),
    (["--params", "nope.toml"], ("nope.toml",)),
    (["--params", "antonini2017"], ("antonini2017", "antonini2016")),
])
def test_shift_bad_value(tmp_path, capsys, monkeypatch, args, parts):
    monkeypatch.chdir(tmp_path)
    base = dict(zip(FIG_5_4_ARGS[::2], FIG_5_4_ARGS[1::2]))
    base.update(dict(zip(args[::2], args[1::2])))
    rc, out, err = call(capsys, "shift", *[x for kv in base.items() for x in kv])
    assert_user_error(rc, err, *parts)


def test_shift_bad_params_file(tmp_path, capsys):
    p = tmp_path / "typo.toml"
    p.write_text('base = "antonini2016"\n[synchronizer]\ncone_diamter = "80 mm"\n', encoding="utf-8")
    rc, _, err = call(capsys, "shift", "--params", p)
    assert_user_error(rc, err, "cone_diamter", "did you mean 'cone_diameter'")
    p.write_text('base = "antonini2016"\n[synchronizer]\ncone_angle = "95 deg"\n', encoding="utf-8")
    rc, _, err = call(capsys, "shift", "--params", p)
    assert_user_error(rc, err, "cone_angle", "95 deg", "(0, 90) deg")


def test_shift_non_numeric_option(capsys):
    rc, _, err = call(capsys, "shift", "--from", "x")
    assert rc == 2
    assert "Traceback" not in err
    assert "--from" in err and "'x'" in err


@pytest.mark.parametrize("content, parts", [
    (None, ("missing.csv", "does not exist")),
    ("time,force\n0,1\n", ("time_s", "force_n")),
    ("time_s,force_n\n0,abc\n", ("abc",)),
    ("time_s,force_n\n0,1500\n0.1,-5\n", ("-5", "[0, 100000] N")),
    ("time_s,force_n\n0.1,1500\n0,1500\n", ("increasing",)),
])
def test_shift_bad_force_table(tmp_path, capsys, content, parts):
    path = tmp_path / "missing.csv"
    if content is not None:
        path.write_text(content, encoding="utf-8")
    rc, _, err = call(capsys, "shift", "--force-table", path)
    assert_user_error(rc, err, *parts)


def test_shift_force_and_force_table_conflict(tmp_path, capsys):
    table = tmp_path / "f.csv"
    table.write_text("time_s,force_n\n0,1500\n", encoding="utf-8")
    rc, _, err = call(capsys, "shift", "--force", "1500", "--force-table", table)
    assert_user_error(rc, err, "--force", "--force-table")


def test_shift_plot_unsupported_format(tmp_path):
    r = run_cli("shift", *FIG_5_4_ARGS, "--plot", "out.xyz", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    assert "out.xyz" in r.stderr or "xyz" in r.stderr
    assert not any(p.name.startswith(".out.xyz") for p in tmp_path.iterdir())


def test_plot_file_permissions_follow_umask(tmp_path, capsys):
    out = tmp_path / "fig.png"
    rc, _, err = call(capsys, "shift", *FIG_5_4_ARGS, "--plot", out)
    assert rc == 0, err
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask()


# --------------------------------------------------------------------------- batch

CASES = """\
    shift_from,shift_to,engine_rpm,delta_rpm,fork_force_n,label
    1,2,9000,500,1500,fig54
    1,2,9000,500,abc,text
    1,2,9000,500,-1,negative
    2,1,2000,100,2000,down
"""


def read_rows(path: Path):
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        return reader.fieldnames, list(reader)


def test_batch_subprocess(tmp_path):
    cases = write_cases(tmp_path / "cases.csv", CASES)
    out_dir = tmp_path / "results"
    out_dir.mkdir()
    out = out_dir / "results.csv"
    r = run_cli("batch", cases, "-o", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    columns, rows = read_rows(out)
    assert columns == ["shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n", "label",
                       *OUTPUT_COLUMNS]
    for col in ("status", "t_sync_s", "omega_gear_end_rad_s", "omega_hub_end_rad_s", "energy_dissipated_j",
                "cone_friction_energy_j", "fork_loss_energy_j", "specific_power_w_mm2", "error"):
        assert col in columns
    assert len(rows) == 4
    assert [row["label"] for row in rows] == ["fig54", "text", "negative", "down"]
    assert [row["status"] for row in rows] == ["synced", "invalid", "invalid", "synced"]
    assert float(rows[0]["t_sync_s"]) == pytest.approx(T_FIG_5_4, rel=1e-6)
    assert float(rows[3]["t_sync_s"]) > 0
    assert rows[0]["error"] == "" and rows[3]["error"] == ""
    assert rows[1]["t_sync_s"] == "" and rows[2]["t_sync_s"] == ""
    assert "fork_force_n" in rows[1]["error"] and "abc" in rows[1]["error"]
    assert "fork_force_n" in rows[2]["error"] and "-1" in rows[2]["error"] and "[0, 100000] N" in rows[2]["error"]
    for key in ("energy_dissipated_j", "cone_friction_energy_j", "fork_loss_energy_j", "specific_power_w_mm2",
                "omega_gear_end_rad_s", "omega_hub_end_rad_s"):
        assert float(rows[0][key]) > 0, key
    assert float(rows[0]["omega_gear_end_rad_s"]) == pytest.approx(float(rows[0]["omega_hub_end_rad_s"]))
    assert sorted(p.name for p in out_dir.iterdir()) == ["results.csv"]  # atomic: no temp file left
    assert "row 2" in r.stderr and "row 3" in r.stderr  # the invalid rows are pointed out
    assert "4" in r.stdout


def test_batch_horizon_and_params(tmp_path, capsys):
    cases = write_cases(tmp_path / "cases.csv", CASES)
    out = tmp_path / "r.csv"
    rc, _, err = call(capsys, "batch", cases, "-o", out, "--horizon", "0.01")
    assert rc == 0, err
    _, rows = read_rows(out)
    assert [row["status"] for row in rows] == ["not_synced_within_horizon", "invalid", "invalid",
                                               "not_synced_within_horizon"]
    assert rows[0]["t_sync_s"] == "" and rows[3]["t_sync_s"] == ""  # empty unless synced
    assert float(rows[0]["t_end_s"]) == pytest.approx(0.01)

    params = tmp_path / "p.toml"
    params.write_text('base = "antonini2016"\n[synchronizer]\nmu_cone = 0.12\n', encoding="utf-8")
    rc, _, err = call(capsys, "batch", cases, "-o", out, "--params", params)
    assert rc == 0, err
    _, rows = read_rows(out)
    assert rows[0]["status"] == "synced"
    assert float(rows[0]["t_sync_s"]) < T_FIG_5_4 * 0.95  # more friction, faster


def test_batch_missing_defaults_columns(tmp_path, capsys):
    # only the required columns: the rest comes from the parameter set (Fig. 5-4 scenario)
    cases = write_cases(tmp_path / "cases.csv", "shift_from,shift_to\n1,2\n")
    out = tmp_path / "r.csv"
    rc, _, err = call(capsys, "batch", cases, "-o", out)
    assert rc == 0, err
    columns, rows = read_rows(out)
    assert columns == ["shift_from", "shift_to", *OUTPUT_COLUMNS]
    assert float(rows[0]["t_sync_s"]) == pytest.approx(T_FIG_5_4, rel=1e-6)


def test_batch_missing_file_subprocess(tmp_path):
    r = run_cli("batch", "nope.csv", "-o", "r.csv", cwd=tmp_path)
    assert_user_error(r.returncode, r.stderr, "nope.csv")
    assert not (tmp_path / "r.csv").exists()


def _bad_cases(tmp_path, kind):
    path = tmp_path / f"{kind}.csv"
    if kind == "empty":
        path.write_text("", encoding="utf-8")
    elif kind == "binary":
        path.write_bytes(b"\xff\xfe\x00\x01\x80garbage\n\x00\x00")
    elif kind == "nocols":
        path.write_text("a,b\n1,2\n", encoding="utf-8")
    elif kind == "no_shift_to":
        path.write_text("shift_from,fork_force_n\n1,1500\n", encoding="utf-8")
    elif kind == "directory":
        path.mkdir()
    elif kind == "unterminated":
        path.write_text('shift_from,shift_to\n1,2\n"1,2\n', encoding="utf-8")
    return path


@pytest.mark.parametrize("kind, parts", [
    ("empty", ("empty.csv", "empty")),
    ("binary", ("binary.csv",)),
    ("nocols", ("shift_from", "shift_to")),
    ("no_shift_to", ("shift_to",)),
    ("directory", ("directory.csv",)),
    ("unterminated", ("unterminated.csv",)),
])
def test_batch_bad_cases_file_keeps_existing_output(tmp_path, capsys, kind, parts):
    cases = _bad_cases(tmp_path, kind)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "results.csv"
    out.write_text("precious\n", encoding="utf-8")
    rc, stdout, err = call(capsys, "batch", cases, "-o", out)
    assert_user_error(rc, err, *parts)
    assert out.read_text(encoding="utf-8") == "precious\n"  # not clobbered
    assert sorted(p.name for p in out_dir.iterdir()) == ["results.csv"]


def test_batch_bad_params_keeps_existing_output(tmp_path, capsys):
    cases = write_cases(tmp_path / "cases.csv", CASES)
    params = tmp_path / "bad.toml"
    params.write_text('base = "antonini2016"\n[synchronizer]\nmu_cone = 0\n', encoding="utf-8")
    out = tmp_path / "results.csv"
    out.write_text("precious\n", encoding="utf-8")
    rc, _, err = call(capsys, "batch", cases, "-o", out, "--params", params)
    assert_user_error(rc, err, "mu_cone", "0", "> 0")
    rc, _, err = call(capsys, "batch", cases, "-o", out, "--horizon", "-1")
    assert_user_error(rc, err, "horizon", "-1", "> 0 s")
    assert out.read_text(encoding="utf-8") == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "cases.csv", "results.csv"]


def test_batch_write_failure_leaves_no_partial_output(tmp_path, capsys, monkeypatch):
    # a failure while writing must neither leave a temp file nor touch the existing output
    import pandas as pd

    cases = write_cases(tmp_path / "cases.csv", CASES)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "results.csv"
    out.write_text("precious\n", encoding="utf-8")
    real_to_csv = pd.DataFrame.to_csv

    def failing_to_csv(self, path, *a, **k):
        real_to_csv(self.head(1), path, *a, **k)  # part of the file is written ...
        raise OSError(28, "No space left on device")  # ... then the disk fills up

    monkeypatch.setattr(pd.DataFrame, "to_csv", failing_to_csv)
    try:
        rc, _, _ = call(capsys, "batch", cases, "-o", out)
    except OSError:
        pass
    else:
        assert rc != 0
    assert out.read_text(encoding="utf-8") == "precious\n"
    assert sorted(p.name for p in out_dir.iterdir()) == ["results.csv"]


def test_batch_output_replaces_existing_file(tmp_path, capsys):
    cases = write_cases(tmp_path / "cases.csv", CASES)
    out = tmp_path / "results.csv"
    out.write_text("old\n", encoding="utf-8")
    rc, _, err = call(capsys, "batch", cases, "-o", out)
    assert rc == 0, err
    _, rows = read_rows(out)
    assert len(rows) == 4


def test_batch_output_file_permissions_follow_umask(tmp_path, capsys):
    # writing atomically (mkstemp + rename) must not leave the result readable by its owner only
    cases = write_cases(tmp_path / "cases.csv", CASES)
    out = tmp_path / "results.csv"
    rc, _, err = call(capsys, "batch", cases, "-o", out)
    assert rc == 0, err
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask()


@pytest.mark.parametrize("target", ["cases.csv/out.csv", "existing_dir"])
def test_batch_unwritable_output_is_a_user_error(tmp_path, target):
    write_cases(tmp_path / "cases.csv", CASES)
    (tmp_path / "existing_dir").mkdir()
    r = run_cli("batch", "cases.csv", "-o", target, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    assert target.split("/")[0] in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cases.csv", "existing_dir"]
    assert list((tmp_path / "existing_dir").iterdir()) == []


# --------------------------------------------------------------------------- params

def test_params_prints_set_with_units(tmp_path):
    r = run_cli("params", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "antonini2016" in out
    for section in ("[vehicle]", "[gearbox]", "[synchronizer]", "[scenario]"):
        assert section in out
    for shown in ("84.1 mm", "6.55 deg", "112.17 mm", "40 deg", "7250 mm^2", "9000 rpm", "500 rpm",
                  "1500 N", "7.2028 kg*m^2", "0.1052 kg*m^2", "1548 kg"):
        assert shown in out, shown


def test_params_list(tmp_path):
    r = run_cli("params", "--list", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "antonini2016" in r.stdout.split()


def test_params_user_file(tmp_path, capsys):
    p = tmp_path / "mine.toml"
    p.write_text('base = "antonini2016"\n[synchronizer]\ncone_angle = "10 deg"\ncone_diameter = "9 cm"\n',
                 encoding="utf-8")
    rc, out, err = call(capsys, "params", p)
    assert rc == 0, err
    assert "mine" in out
    assert "10 deg" in out and "90 mm" in out
    assert "6.55 deg" not in out


def test_params_every_listed_set_can_be_shown(capsys):
    rc, out, _ = call(capsys, "params", "--list")
    assert rc == 0
    names = out.split()
    assert names
    for name in names:
        rc, out, err = call(capsys, "params", name)
        assert rc == 0, (name, err)
        assert name in out


def test_params_value_and_description_are_separated(capsys):
    rc, out, _ = call(capsys, "params")
    assert rc == 0
    lines = out.splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip().startswith("ratios"))
    # the longest value must not run into its description: it ends its line, the text follows below
    assert lines[k].rstrip().endswith("0.69]"), lines[k]
    assert "Engine-to-output ratio" in lines[k + 1], lines[k + 1]


def test_params_unknown_name(capsys):
    rc, _, err = call(capsys, "params", "antonini2017")
    assert_user_error(rc, err, "antonini2017", "antonini2016")


def test_params_bad_file(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text('base = "antonini2016"\n[synchronizer]\ncone_diamter = "84.1 mm"\n', encoding="utf-8")
    rc, _, err = call(capsys, "params", p)
    assert_user_error(rc, err, "cone_diamter", "did you mean 'cone_diameter'")
