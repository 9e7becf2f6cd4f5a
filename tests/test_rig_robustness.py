"""Rig records and fits that used to be misread or misreported (code review findings)."""

import numpy as np
import pytest
import scipy.io

from synchrosim.errors import InputError
from synchrosim.rig import identify, load_record, record_from_arrays, synth_engagement, synth_pull, write_record
from synchrosim.rig import records as records_mod
from synchrosim.rig.engage import validate_engagement


def test_identifying_an_engagement_record_is_refused(tmp_path):
    # the fork force of a braking run does not drive the spindle as the string pull of Eq. (9) does
    path = write_record(synth_engagement("low", 1, seed=3), tmp_path / "eng.csv")
    with pytest.raises(InputError, match="engagement"):
        identify(load_record(path))


def test_a_poor_user_start_still_finds_the_data_optimum():
    rec = synth_pull("low", seed=0)
    good = identify(rec)
    poor = identify(rec, initial=(1e6, 1e6, 1e6))
    # Table 1 low configuration: the same optimum, not a local minimum with D ~ 0
    assert poor.inertia == pytest.approx(good.inertia, rel=1e-6)
    assert poor.viscous_drag == pytest.approx(good.viscous_drag, rel=1e-6)
    assert poor.coulomb_torque == pytest.approx(good.coulomb_torque, rel=1e-6)


def test_metadata_that_is_not_an_object_is_ignored(tmp_path):
    rec = synth_pull("low", seed=1)
    path = write_record(rec, tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    lines = ['# synchrosim-record: "x"' if line.startswith("# synchrosim-record:") else line for line in lines]
    path.write_text("\n".join(lines) + "\n")
    loaded = load_record(path)
    assert loaded.synthetic is False and loaded.time_s.size == rec.time_s.size


def test_synthetic_flag_must_say_true(tmp_path):
    rec = synth_pull("low", seed=2)
    data = np.column_stack([rec.time_s, rec.force_n, np.zeros_like(rec.time_s), rec.omega_rad_s / 0.3429])
    path = tmp_path / "m.mat"
    scipy.io.savemat(path, {"data": data, "synchrosim_metadata": '{"synthetic": "no"}'})
    assert load_record(path).synthetic is False


def test_oversized_mat_variable_is_refused_before_loading(tmp_path, monkeypatch):
    path = tmp_path / "big.mat"
    scipy.io.savemat(path, {"data": np.zeros((1000, 4))}, do_compression=True)
    monkeypatch.setattr(records_mod, "MAX_MAT_ELEMENTS", 100)
    with pytest.raises(InputError, match="at most 100"):
        load_record(path)


def test_reversed_speed_sign_is_named_in_an_engagement_record():
    r = synth_engagement("low", 1, seed=4)
    flipped = record_from_arrays(r.time_s, r.force_n, -r.omega_rad_s, spindle_diameter=r.spindle_diameter)
    with pytest.raises(InputError, match="sign reversed"):
        validate_engagement(flipped, synchronizer=1, config="low")


def test_reversed_force_sign_is_named_in_an_engagement_record():
    r = synth_engagement("low", 1, seed=5)
    flipped = record_from_arrays(r.time_s, -r.force_n, r.omega_rad_s, spindle_diameter=r.spindle_diameter)
    with pytest.raises(InputError, match="force sensor"):
        validate_engagement(flipped, synchronizer=1, config="low")
