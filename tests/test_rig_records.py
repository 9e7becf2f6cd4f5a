"""Rig records (synchrosim.rig.records): the thesis's MAT layout, CSV, validation, atomic writing.

Appendices A and B: ``data = [time force angle omega]`` in a MAT file, time
not starting at 0, the rotary sensor's speed times the diameter ratio 0.3429
for the spindle, input torque = force x 0.16002 m / 2.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io

from synchrosim.errors import InputError
from synchrosim.rig.records import RigRecord, load_record, record_from_arrays, write_record
from synchrosim.rig.synthetic import synth_pull

RATIO = 0.3429      # Appendix A: ratio of diameter of sensor to that of spindle
DIA = 0.16002       # Appendix A: spindle diameter [m]


def thesis_matrix(n=50, t0=12.5):
    t = t0 + 0.02 * np.arange(n)
    force = np.where(np.arange(n) < 20, 15.0, 0.0)
    omega_sensor = np.linspace(0.0, 30.0, n)
    angle = np.cumsum(omega_sensor) * 0.02
    return np.column_stack([t, force, angle, omega_sensor])


def test_mat_in_the_thesis_layout(tmp_path):
    data = thesis_matrix()
    path = tmp_path / "data0307_24.mat"
    scipy.io.savemat(path, {"data": data})
    rec = load_record(path)
    assert isinstance(rec, RigRecord)
    assert rec.time_s[0] == 0.0 and rec.time_offset_s == pytest.approx(12.5)      # tspan = data(:,1)-data(1,1)
    assert np.allclose(rec.time_s, data[:, 0] - 12.5)
    assert np.allclose(rec.omega_rad_s, data[:, 3] * RATIO)                       # vel = data(:,4)*vel_factor
    assert np.allclose(rec.angle_rad, data[:, 2] * RATIO)
    assert np.allclose(rec.torque_nm, data[:, 1] * DIA / 2)                       # f_torque = force*dia_spdl/2
    assert rec.sensor_ratio == RATIO and rec.spindle_diameter == pytest.approx(DIA)
    assert not rec.synthetic and rec.n_samples == 50
    assert rec.sample_rate_hz == pytest.approx(50.0)


def test_mat_factors_can_be_given(tmp_path):
    path = tmp_path / "run.mat"
    scipy.io.savemat(path, {"data": thesis_matrix()})
    rec = load_record(path, sensor_ratio=0.5, spindle_diameter=0.1)
    assert np.allclose(rec.omega_rad_s, thesis_matrix()[:, 3] * 0.5)
    assert np.allclose(rec.torque_nm, thesis_matrix()[:, 1] * 0.05)
    again = load_record(path).with_geometry(sensor_ratio=0.5, spindle_diameter=0.1)
    assert np.allclose(again.omega_rad_s, rec.omega_rad_s) and np.allclose(again.torque_nm, rec.torque_nm)


def test_csv_with_named_columns(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(
        f"{3 + 0.02 * i},{10.0 if i < 5 else 0.0},{0.1 * i}" for i in range(20)) + "\n")
    rec = load_record(path)
    assert rec.time_s[0] == 0.0 and rec.time_offset_s == pytest.approx(3.0)
    assert np.allclose(rec.omega_rad_s, 0.1 * np.arange(20))        # the spindle's speed: no ratio
    assert rec.angle_rad is None
    assert rec.torque_nm[0] == pytest.approx(10.0 * DIA / 2)


def test_csv_with_the_sensor_speed_takes_the_ratio(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("# a comment\ntime_s, force_n, sensor_omega_rad_s, sensor_angle_rad\n" + "\n".join(
        f"{0.02 * i},1.0,{i},{0.01 * i}" for i in range(12)) + "\n")
    rec = load_record(path)
    assert np.allclose(rec.omega_rad_s, np.arange(12) * RATIO)
    assert np.allclose(rec.angle_rad, 0.01 * np.arange(12) * RATIO)
    assert np.allclose(load_record(path, sensor_ratio=1.0).omega_rad_s, np.arange(12))


@pytest.mark.parametrize("fmt", ["mat", "csv"])
def test_round_trip_keeps_data_offset_and_synthetic_label(tmp_path, fmt):
    rec = synth_pull("low", seed=3)
    path = write_record(rec, tmp_path / f"synthetic_run.{fmt}")
    back = load_record(path)
    assert back.synthetic and back.kind == "pull"
    assert back.metadata["truth"]["inertia_kg_m2"] == 0.0429                 # Table 1, low
    assert back.time_offset_s == pytest.approx(rec.time_offset_s, rel=1e-9)
    assert np.allclose(back.time_s, rec.time_s, atol=1e-7)
    assert np.allclose(back.omega_rad_s, rec.omega_rad_s, rtol=1e-8, atol=1e-8)
    assert np.allclose(back.force_n, rec.force_n, rtol=1e-8, atol=1e-8)
    assert np.allclose(back.angle_rad, rec.angle_rad, rtol=1e-8, atol=1e-8)
    assert back.label.endswith("[SYNTHETIC]")
    if fmt == "mat":
        raw = scipy.io.loadmat(path)
        assert raw["data"].shape == (rec.n_samples, 4)
        assert np.allclose(raw["data"][:, 3] * RATIO, rec.omega_rad_s)          # sensor speed stored
        assert int(raw["synthetic"][0, 0]) == 1 and "SYNTHETIC" in str(raw["note"][0])
    else:
        assert path.read_text().startswith("# SYNTHETIC")


def test_record_without_angle_writes_an_integrated_angle(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    rec = record_from_arrays(t, np.zeros(11), np.full(11, 2.0))
    back = load_record(write_record(rec, tmp_path / "x.mat"))
    assert np.allclose(back.angle_rad, 2.0 * t)
    assert np.allclose(back.omega_rad_s, 2.0)          # the file names the ratio it was written with (1.0)


def test_write_is_atomic_and_leaves_no_temporary_file(tmp_path):
    rec = synth_pull("low", seed=1)
    write_record(rec, tmp_path / "a.csv")
    write_record(rec, tmp_path / "a.mat")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "a.mat"]
    with pytest.raises(InputError, match="unknown format 'txt'"):
        write_record(rec, tmp_path / "a.txt")


# --------------------------------------------------------------------------- validation errors

def _mat(tmp_path, name="r.mat", **variables):
    path = tmp_path / name
    scipy.io.savemat(path, variables)
    return path


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_record(tmp_path / "nope.mat")


def test_unknown_suffix(tmp_path):
    p = tmp_path / "run.txt"
    p.write_text("x")
    with pytest.raises(InputError, match=r"unknown file type '\.txt'.*\.mat.*\.csv"):
        load_record(p)


def test_mat_without_data_names_the_variables(tmp_path):
    with pytest.raises(InputError, match=r"no matrix 'data'.*variables in the file: measurements"):
        load_record(_mat(tmp_path, measurements=thesis_matrix()))


@pytest.mark.parametrize("shape,hint", [((50, 3), r"shape \(50, 3\); expected \(n, 4\)"),
                                        ((4, 50), "transposed")])
def test_mat_wrong_shape(tmp_path, shape, hint):
    with pytest.raises(InputError, match=hint):
        load_record(_mat(tmp_path, data=np.ones(shape)))


def test_mat_not_numeric(tmp_path):
    with pytest.raises(InputError, match="numeric matrix"):
        load_record(_mat(tmp_path, data="hello"))


def test_not_a_mat_file(tmp_path):
    p = tmp_path / "broken.mat"
    p.write_bytes(b"this is not a MATLAB file at all" * 10)
    with pytest.raises(InputError, match="not a readable MAT file"):
        load_record(p)


def test_mat_v73_is_named(tmp_path):
    # MATLAB v7.3 files are HDF5: a 128-byte header with version 0x0200
    p = tmp_path / "v73.mat"
    header = b"MATLAB 7.3 MAT-file".ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02" + b"IM"
    p.write_bytes(header + b"\x00" * 512)
    with pytest.raises(InputError, match="v7.3"):
        load_record(p)


def test_too_few_samples(tmp_path):
    with pytest.raises(InputError, match=r"5 sample\(s\); a record needs at least 10"):
        load_record(_mat(tmp_path, data=thesis_matrix(5)))


def test_nan_names_the_column_and_row(tmp_path):
    data = thesis_matrix()
    data[7, 3] = np.nan
    with pytest.raises(InputError, match=r"column 'omega \(column 4 of 'data'\)' has 1 missing.*row 8"):
        load_record(_mat(tmp_path, data=data))


@pytest.mark.parametrize("how,word", [("repeat", "repeats"), ("back", "goes back")])
def test_time_not_increasing(tmp_path, how, word):
    data = thesis_matrix()
    data[10, 0] = data[9, 0] if how == "repeat" else data[9, 0] - 0.5
    with pytest.raises(InputError, match=rf"time is not increasing: it {word} at row 11"):
        load_record(_mat(tmp_path, data=data))


def test_csv_missing_column(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("time_s,force_n\n" + "\n".join(f"{i},{i}" for i in range(12)))
    with pytest.raises(InputError, match=r"lacks column\(s\) omega_rad_s.*it has: time_s, force_n"):
        load_record(p)


def test_csv_non_numeric_value(tmp_path):
    p = tmp_path / "r.csv"
    rows = [f"{0.1 * i},1.0,{'fast' if i == 4 else i}" for i in range(12)]
    p.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(rows))
    with pytest.raises(InputError, match=r"column 'omega_rad_s' has a non-numeric value 'fast' at row 5"):
        load_record(p)


def test_csv_nan_and_empty(tmp_path):
    p = tmp_path / "r.csv"
    rows = [f"{0.1 * i},{'' if i == 2 else 1.0},{i}" for i in range(12)]
    p.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(rows))
    with pytest.raises(InputError, match=r"column 'force_n' has 1 missing.*row 3"):
        load_record(p)
    e = tmp_path / "empty.csv"
    e.write_text("")
    with pytest.raises(InputError, match="is empty"):
        load_record(e)


def test_sensor_ratio_with_spindle_speed_csv_is_refused(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(f"{0.1 * i},1,{i}" for i in range(12)))
    with pytest.raises(InputError, match="sensor ratio .* does not apply"):
        load_record(p, sensor_ratio=0.3429)


@pytest.mark.parametrize("kw,name", [({"sensor_ratio": 0.0}, "sensor_ratio"),
                                     ({"spindle_diameter": -1.0}, "spindle_diameter")])
def test_bad_factors(tmp_path, kw, name):
    with pytest.raises(InputError, match=rf"{name} = .* outside the allowed range > 0"):
        load_record(_mat(tmp_path, data=thesis_matrix()), **kw)


def test_arrays_of_different_lengths():
    with pytest.raises(InputError, match="different lengths"):
        record_from_arrays(np.arange(12.0), np.zeros(12), np.zeros(11))
