"""Synthetic rig records (synchrosim.rig.synthetic) and the rig section of the report (synchrosim.rig.rig_report).

No measured data ships with the thesis: the generators must be realistic
(50 Hz, sensor noise and quantization, a hand pull, Coulomb sticking) and
labelled synthetic wherever they appear.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from synchrosim.errors import InputError
from synchrosim.rig.identification import white_noise_sd
from synchrosim.rig.models import coast_down_stop_time
from synchrosim.rig.rig_report import rig_items
from synchrosim.rig.synthetic import synth_engagement, synth_pull, synthetic_file_name


def test_pull_is_realistic():
    rec = synth_pull("low", seed=1)
    assert rec.synthetic and rec.kind == "pull" and "SYNTHETIC" in rec.metadata["label"]
    assert rec.sample_rate_hz == pytest.approx(50.0)
    assert rec.time_offset_s > 0                                 # the clock does not start at 0
    # a pull of about 1 s, then the string is slack (force ~ 0 within the noise)
    pulling = rec.force_n > 2.0
    span = rec.time_s[pulling][-1] - rec.time_s[pulling][0]
    assert 0.8 < span < 1.1
    after = rec.time_s > rec.time_s[pulling][-1] + 0.1
    assert np.std(rec.force_n[after]) == pytest.approx(0.15, rel=0.2)
    # speed noise of 0.05 rad/s; quantized force (0.01 N)
    assert white_noise_sd(rec.omega_rad_s) == pytest.approx(0.05, rel=0.3)
    assert np.allclose(rec.force_n * 100, np.round(rec.force_n * 100), atol=1e-6)
    # sticking: at rest before the pull and after the coast-down
    truth = rec.metadata["truth"]
    assert np.all(np.abs(rec.omega_rad_s[rec.time_s < 0.1]) < 0.3)
    assert np.all(np.abs(rec.omega_rad_s[rec.time_s > truth["t_stop_s"] + 0.1]) < 0.3)
    assert rec.duration_s == pytest.approx(truth["t_stop_s"] + 1.0, abs=0.03)


def test_pull_coast_down_follows_eq9():
    rec = synth_pull("high", seed=2, speed_noise_rad_s=0.0, sensor_speed_resolution_rad_s=0.0)
    t = rec.metadata["truth"]
    i = int(np.argmax(rec.omega_rad_s))
    # once the string is slack the stop comes after (J/D) ln(1 + D w / tau_C) (Table 1 high)
    slack = np.flatnonzero((rec.force_n < 0.5) & (rec.time_s > rec.time_s[i]))[0]
    expected = rec.time_s[slack] + coast_down_stop_time(rec.omega_rad_s[slack], 0.0895, 0.220, 2.07)
    assert t["t_stop_s"] == pytest.approx(float(expected), abs=0.01)


def test_seeds_reproduce_and_differ():
    a, b, c = synth_pull("low", seed=3), synth_pull("low", seed=3), synth_pull("low", seed=4)
    assert np.array_equal(a.omega_rad_s, b.omega_rad_s)
    assert a.n_samples != c.n_samples or not np.array_equal(a.force_n, c.force_n)


def test_engagement_record():
    rec = synth_engagement("high", 2, seed=1)
    t = rec.metadata["truth"]
    assert rec.synthetic and rec.kind == "engagement" and t["synchronizer"] == 2
    assert rec.omega_rad_s[0] == pytest.approx(t["omega0_rad_s"], abs=0.3)
    assert np.all(np.abs(rec.omega_rad_s[rec.time_s > t["t_sync_s"] + 0.05]) < 0.3)   # locked
    assert 0.1 < t["t_sync_s"] - t["force_onset_s"] < 0.6


def test_file_names_say_synthetic():
    assert synthetic_file_name("pull", "low", 3, 7, "mat") == "synthetic_pull_low_seed7_003.mat"
    assert synthetic_file_name("engagement", "high", 0, 1, "csv", 2) == "synthetic_engagement_high_sync2_seed1_000.csv"


@pytest.mark.parametrize("kw,name", [({"sample_rate_hz": 0.0}, "sample_rate_hz"),
                                     ({"force_noise_n": -1.0}, "force_noise_n"),
                                     ({"pull_duration_s": 0.0}, "pull_duration_s")])
def test_bad_generator_settings(kw, name):
    with pytest.raises(InputError, match=name):
        synth_pull("low", **kw)


def test_unknown_configuration():
    with pytest.raises(InputError, match="not a Table 1 configuration; choose one of: low, high"):
        synth_pull("medium")


# --------------------------------------------------------------------------- report section

@pytest.fixture(scope="module")
def section(tmp_path_factory):
    out = tmp_path_factory.mktemp("rigreport")
    summary = {}
    items = rig_items(out, summary, runs_per_config=3)
    return out, summary, items


def test_report_items_and_files(section):
    out, summary, items = section
    keys = [it.key for it in items]
    assert keys == ["rig_fig3_2", "rig_table1", "rig_fig4_1", "rig_fig4_2", "rig_fig4_3", "rig_fig4_4"]
    for it in items:
        assert "SYNTHETIC" in it.title
        png = out / it.figure
        assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 10_000
        assert (out / it.figure.replace(".png", ".svg")).exists()
        for d in it.data:
            assert (out / d).stat().st_size > 100
    assert "Table 1" in items[1].title and "0.0429 \u00b1 0.0002" in items[1].table_html   # as printed


def test_report_summary(section):
    _, summary, _ = section
    rig = summary["rig"]
    assert rig["synthetic"] is True
    json.dumps(rig)
    assert abs(rig["table1_low"]["inertia_kg_m2"] / 0.0429 - 1) < 0.03
    for fig in ("fig4_1", "fig4_2", "fig4_3", "fig4_4"):
        r = rig[fig]
        assert abs(r["t_sync_simulated_s"] / r["t_sync_true_s"] - 1) < 0.01
        assert abs(r["sync_time_error_pct"]) < 1.0 and r["fork_torque_effect_pct"] > 0
