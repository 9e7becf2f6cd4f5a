"""Public seams between modules: loading from text or bytes, unit factors, defaults, the CLI's shared printing.

Each replaces an import of another module's private name (see
tests/test_architecture.py); each is checked against the path it stands in for.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from synchrosim.errors import InputError, ParameterError


# --------------------------------------------------------------------------- rig records from bytes or text

@pytest.fixture(scope="module")
def pull_files(tmp_path_factory):
    from synchrosim.rig.records import write_record
    from synchrosim.rig.synthetic import synth_pull

    rec = synth_pull("low", seed=3)
    out = tmp_path_factory.mktemp("records")
    return rec, write_record(rec, out / "run.csv"), write_record(rec, out / "run.mat")


@pytest.mark.parametrize("suffix", ["csv", "mat"])
def test_record_from_bytes_is_the_record_from_the_file(pull_files, suffix):
    from synchrosim.rig.records import load_record, load_record_bytes

    _, csv_path, mat_path = pull_files
    path = csv_path if suffix == "csv" else mat_path
    from_file = load_record(path)
    from_bytes = load_record_bytes(path.read_bytes(), f"upload.{suffix}")
    assert from_bytes.source == f"upload.{suffix}"
    for name in ("time_s", "force_n", "omega_rad_s", "torque_nm"):
        assert np.array_equal(getattr(from_bytes, name), getattr(from_file, name)), name
    assert dataclasses.replace(from_bytes, source=from_file.source).synthetic is from_file.synthetic is True
    assert from_bytes.metadata == from_file.metadata
    assert (from_bytes.sensor_ratio, from_bytes.spindle_diameter) == (from_file.sensor_ratio,
                                                                      from_file.spindle_diameter)


def test_record_from_text_and_its_errors_name_the_upload(pull_files):
    from synchrosim.rig.records import load_record, load_record_bytes, load_record_text

    _, csv_path, _ = pull_files
    rec = load_record_text(csv_path.read_text(encoding="utf-8"), "pasted.csv")
    assert np.array_equal(rec.omega_rad_s, load_record(csv_path).omega_rad_s)
    with pytest.raises(InputError, match=r"record 'bad\.csv' lacks column\(s\) omega_rad_s"):
        load_record_text("time_s,force_n\n0,1\n0.02,1\n", "bad.csv")
    with pytest.raises(InputError, match=r"record 'x\.mat' is not a readable MAT file"):
        load_record_bytes(b"not a mat file at all", "x.mat")
    with pytest.raises(InputError, match=r"record 'x\.txt': unknown file type '\.txt'"):
        load_record_bytes(b"1,2", "x.txt")
    with pytest.raises(InputError, match=r"record 'x\.csv' is empty"):
        load_record_bytes(b"", "x.csv")
    with pytest.raises(InputError, match=r"sensor_ratio = -1 is outside the allowed range"):
        load_record_bytes(b"1", "x.mat", sensor_ratio=-1)


# --------------------------------------------------------------------------- parameter files

def test_parameter_set_kind():
    from synchrosim.params.sets import parameter_set_kind

    assert parameter_set_kind(None) == parameter_set_kind("antonini2016") == "shift"
    assert parameter_set_kind("antonini2016_lathe") == "lathe"


def test_rig_configuration_from_toml_text_bytes_and_file(tmp_path):
    from synchrosim.params.sets import load_rig_configuration_toml
    from synchrosim.rig.engage import load_rig_configuration

    text = '[spindle]\ninertia = "0.0429 kg*m^2"\nviscous_drag = 0.026\ncoulomb_torque = "0.18 N*m"\n'
    p = tmp_path / "spindle.toml"
    p.write_text(text, encoding="utf-8")
    # Table 1, gearbox disengaged (thesis p. 19): J = 0.0429 kg m^2, D = 0.026 N m s, tau_C = 0.18 N m
    want = (0.0429, 0.026, 0.18)
    for cfg in (load_rig_configuration_toml("upload.toml", text), load_rig_configuration_toml("u.toml", text.encode()),
                load_rig_configuration_toml(p), load_rig_configuration(p)):
        assert (cfg.inertia, cfg.viscous_drag, cfg.coulomb_torque) == pytest.approx(want)
    with pytest.raises(ParameterError, match=r"upload\.toml: spindle\.inertia = -1\.0 is outside the allowed range"):
        load_rig_configuration_toml("upload.toml", "inertia = -1.0\nviscous_drag = 0.026\ncoulomb_torque = 0.18\n")
    with pytest.raises(ParameterError, match="is not UTF-8 text"):
        load_rig_configuration_toml("upload.toml", b"\xff\xfe")


def test_unit_factor_is_public():
    from synchrosim.params.units import factor, from_si

    assert factor("mm", "m") == pytest.approx(1e-3)
    assert factor("rpm", "rad/s") == pytest.approx(2 * math.pi / 60)
    assert from_si(0.0841, "m", "mm") == pytest.approx(84.1)


def test_file_kind_is_public():
    import stat

    from synchrosim.io import file_kind

    assert file_kind(stat.S_IFIFO) == "named pipe (FIFO)"
    assert file_kind(stat.S_IFSOCK) == "socket"


# --------------------------------------------------------------------------- the CLI's shared layer

def test_both_command_lines_print_results_through_cli_common(capsys):
    from synchrosim.cli import common, main
    from synchrosim.rig import cli as rig_cli

    assert main.emit_result is common.emit_result
    assert "cli.main" not in (rig_cli.__doc__ or "").split("Registered")[0]

    class Result:
        def to_dict(self):
            return {"t_sync_s": 0.0336}

        def summary(self):
            return "t_sync 33.6 ms"

    common.emit_result(Result(), SimpleNamespace(plot=None, json=True), json_extra={"x": 1})
    assert '"t_sync_s": 0.0336' in capsys.readouterr().out
    common.emit_result(Result(), SimpleNamespace(plot=None, json=False), notes=["note: n"])
    assert capsys.readouterr().out == "t_sync 33.6 ms\nnote: n\n"
    with pytest.raises(SystemExit) as e:
        common.Parser(prog="p").parse_args(["--nope"])
    assert e.value.code == common.EXIT_USAGE == 2
