"""Review of issue 8's edges: defects found by trying the commands as a new user.

- Sweep results (NetCDF, CSV, the report's data files) had -0.0 where a shift
  with no speed deficit dissipates no energy ("No -0.0 anywhere", issue 8).
- A unit conversion of the parameter files must not fail for valid units.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from synchrosim import sweep
from synchrosim.cli.main import main
from synchrosim.io import atomic_to_csv
from synchrosim.params.units import to_si


def _negative_zeros(values) -> int:
    v = np.asarray(values, dtype=float)
    return int(np.count_nonzero(np.signbit(v) & (v == 0)))


def test_sweep_result_has_no_negative_zero():
    # a zero deficit: synced at t = 0 with no energy; E_dis of Eq. 20 came out as -0.0
    ds = sweep({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0}, {"delta_rpm": [0.0, 100.0]}, progress=False)
    assert ds["t_sync_s"].sel(delta_rpm=0.0).item() == 0.0
    for name, var in ds.data_vars.items():
        if var.dtype.kind == "f":
            assert _negative_zeros(var.values) == 0, name


def test_cli_sweep_csv_has_no_negative_zero(tmp_path, capsys):
    out = tmp_path / "s.csv"
    rc = main(["sweep", "--vary", "delta_rpm=0,100", "--no-progress", "-o", str(out)])
    capsys.readouterr()
    assert rc == 0
    text = out.read_text(encoding="utf-8")
    assert "-0.0" not in text and ",-0," not in text
    df = pd.read_csv(out)
    assert all(_negative_zeros(df[c]) == 0 for c in df.columns if df[c].dtype.kind == "f")


def test_atomic_to_csv_writes_negative_zero_as_zero(tmp_path):
    frame = pd.DataFrame({"a": [-0.0, 1.5], "b": ["x", "-0.0"], "c": [0, -1]})
    path = tmp_path / "f.csv"
    atomic_to_csv(frame, path)
    assert path.read_text(encoding="utf-8").splitlines() == ["a,b,c", "0.0,x,0", "1.5,-0.0,-1"]
    assert np.signbit(frame["a"].iloc[0])          # the caller's frame is left as it was


@pytest.mark.parametrize("text, si, expected", [("1548 kg", "kg", 1548.0), ("84.1 mm", "m", 0.0841),
                                                ("2 t", "kg", 2000.0)])
def test_units_convert(text, si, expected):
    assert to_si(text, si, "x") == pytest.approx(expected, rel=1e-12)


def test_a_toml_boolean_is_shown_as_the_file_wrote_it(tmp_path, capsys):
    # before: "gearbox.skip_shifts[1] = [True, 3]: True is not a gear" (Python's spelling)
    path = tmp_path / "p.toml"
    path.write_text('base = "antonini2016"\n[gearbox]\nskip_shifts = [[true, 3]]\n', encoding="utf-8")
    rc = main(["params", str(path)])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    assert "gearbox.skip_shifts[1] = [true, 3]: true is not a gear" in err and "True" not in err


def test_checkpoint_in_the_way_names_the_option_for_the_command_line(tmp_path, capsys):
    out = tmp_path / "s.csv"
    (tmp_path / "s.csv.partial").write_text("x", encoding="utf-8")
    rc = main(["sweep", "--vary", "delta_rpm=0,100", "--no-progress", "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    assert "run again with --restart" in err and "(restart=True)" not in err


def test_a_record_not_identified_reports_no_initial_speed(tmp_path, capsys):
    # before: "initial_speed_rad_s": 0.0 for a record whose speed reads 5 rad/s throughout
    import json

    t = np.arange(0.0, 2.0, 0.02)
    rec = tmp_path / "stuck.csv"
    pd.DataFrame({"time_s": t, "force_n": np.where(t < 1.0, 20.0, 0.0),
                  "omega_rad_s": np.full_like(t, 5.0)}).to_csv(rec, index=False)
    rc = main(["rig", "identify", "--json", str(rec)])
    out, err = capsys.readouterr()
    assert rc == 2 and "Traceback" not in err
    run = json.loads(out)["runs"][0]
    assert run["success"] is False and "no speed change" in run["message"]
    assert run["initial_speed_rad_s"] is None and run["inertia_kg_m2"] is None


@pytest.mark.parametrize("extra, expected", [
    ("", "each row's n_cones pi D_m b_w, b_w = 9.147 mm (from the geometry)"),   # 7250 / (3 pi 84.1) mm
    ('[synchronizer]\nfriction_area = "6000 mm^2"\n',
     "6000 mm^2 for every row (synchronizer.friction_area, given explicitly)"),
])
def test_cli_batch_says_which_friction_area_was_used(tmp_path, capsys, extra, expected):
    # issue 8: "A parameter file may still give an explicit friction area, which then wins,
    # and the output says which was used" -- batch said nothing about it
    cases = tmp_path / "cases.csv"
    cases.write_text("shift_from,shift_to,n_cones\n1,2,1\n1,2,3\n", encoding="utf-8")
    params = tmp_path / "p.toml"
    params.write_text('base = "antonini2016"\n' + extra, encoding="utf-8")
    rc = main(["batch", str(cases), "-o", str(tmp_path / "r.csv"), "--params", str(params)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert f"  friction area of the specific powers: {expected}" in out.splitlines()
