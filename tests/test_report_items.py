"""A report item computes its data, draws it, then writes it, in separate steps (issue 9).

``<item>_data(params)`` needs no output folder, ``draw_<item>(data)`` draws
from the data alone, and the report's writer saves what those two give: the
explorer can show the same figure from the same data without writing a report.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from synchrosim.analyses import thesis_report as tr
from synchrosim.errors import ParameterError


@pytest.fixture
def in_empty_dir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_fig5_3_data_then_draw_writes_nothing(in_empty_dir):
    d = tr.fig5_3_data("antonini2016")
    # SEED_NOTES 2 / Eq. 16: asymptote -c0/c1 = -35.0141/0.1526 = -229.45 rad/s, tau = J_E/c1 = 0.1052/0.1526
    assert d["asymptote_rad_s"] == pytest.approx(-35.0141 / 0.1526, rel=1e-9)
    assert d["time_constant_s"] == pytest.approx(0.1052 / 0.1526, rel=1e-9)
    assert d["time_s"].shape == d["engine_rpm"].shape == (400,)
    assert d["engine_rpm"][0] == pytest.approx(9000.0)
    fig = tr.draw_fig5_3(d)
    assert isinstance(fig, Figure)
    assert fig.axes[0].get_title() == "Fig. 5-3: engine slowing down by itself from 9000 rpm"
    (line, printed) = fig.axes[0].lines[:2]
    assert np.array_equal(line.get_ydata(), d["engine_rpm"])
    assert os.listdir(in_empty_dir) == []            # computing and drawing write no file


def test_fig5_4_data_is_the_shift_of_fig5_4(in_empty_dir):
    d = tr.fig5_4_data()
    # SEED_NOTES: t_sync of Fig. 5-4 = 0.0336495 s
    assert round(d["result"].t_sync, 7) == 0.0336495
    fig = tr.draw_fig5_4(d)
    assert "Fig. 5-4" in fig.axes[0].get_title()
    assert os.listdir(in_empty_dir) == []


def test_fig6_6_data_drawn_with_every_gear():
    d = tr.fig6_6_data()
    n = tr.load_params().gearbox.n_gears
    assert len(d["ratios"]) == n and list(d["forces"]) == ["target_engine_rpm"] + [
        f"min_force_gear{g}_n" for g in range(1, n + 1)]
    # the case-study targets: 9000 rpm x r2/r1 and 2000 rpm x r1/r2 (thesis 6.4)
    r1, r2 = d["ratios"][:2]
    assert d["upshift_target_rpm"] == pytest.approx(9000.0 * r2 / r1)
    assert d["downshift_target_rpm"] == pytest.approx(2000.0 * r1 / r2)
    fig = tr.draw_fig6_6(d)
    assert [ln.get_label() for ln in fig.axes[0].lines[:n]] == [
        f"into gear {g} (r = {r:g})" for g, r in enumerate(d["ratios"], 1)]


def test_sweep_item_data_draw_and_csv_agree(tmp_path):
    d = tr.fig5_8_data()
    assert dict(d["sweep"].sizes) == {"cone_diameter_mm": 5, "delta_rpm": 51}
    # reduction 60 -> 100 mm, per deficit > 0, from the grid itself
    t = d["sweep"]["t_sync_s"]
    red = (1 - t.sel(cone_diameter_mm=100.0).values[1:] / t.sel(cone_diameter_mm=60.0).values[1:]) * 100
    assert np.array_equal(d["time_reduction_pct"], red)
    fig = tr.draw_fig5_8(d)
    assert fig.axes[0].get_title() == tr.FIG5_TITLES["fig5_8"]
    item = tr._grid_item("fig5_8", "t", "w", "th", "o", "", d["sweep"], fig, tmp_path)
    csv = pd.read_csv(tmp_path / item.data[0])
    assert len(csv) == 5 * 51 and (tmp_path / item.figure).is_file()


def test_writer_writes_what_the_data_step_gives(tmp_path, monkeypatch):
    ps = tr.load_params()
    real = tr.fig5_3_data(ps)
    fake = dict(real, engine_rpm=real["engine_rpm"] * 0 + 1234.0, asymptote_rad_s=-1.0)
    monkeypatch.setattr(tr, "fig5_3_data", lambda params=None: fake)
    summary = {}
    item = tr._fig5_3(ps, tmp_path, summary)
    assert summary["engine_coast_down"]["asymptote_rad_s"] == -1.0
    assert (pd.read_csv(tmp_path / item.data[0])["engine_rpm"] == 1234.0).all()


def test_data_step_refuses_a_set_without_the_optional_data(tmp_path):
    # a full copy of antonini2016 without the ring data and the friction area (``base =`` cannot remove keys)
    src = Path(__file__).resolve().parents[1] / "src" / "synchrosim" / "params" / "data" / "antonini2016.toml"
    lines = [ln for ln in src.read_text(encoding="utf-8").splitlines()
             if not ln.startswith(("ring_stress_per_force =", "ring_yield_strength =", "friction_area =",
                                   "cone_width ="))]
    path = tmp_path / "no_ring.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="fig6_2 needs synchronizer.ring_stress_per_force"):
        tr.fig6_2_data(path)
    with pytest.raises(ParameterError, match="table4 needs synchronizer.friction_area"):
        tr.table4_data(path)
    d = tr.fig6_3_data(path)                       # the tire-slip half needs no ring data
    assert d["ring_yield_force_n"] is None and d["tire_slip_sync_torque_nm"] > 0
    fig = tr.draw_fig6_3(d)
    assert not any("ring yield" in ln.get_label() for ln in fig.axes[0].lines)


def test_table_data():
    t3 = tr.table3_data()
    # Table 3 as printed: J_h = 7.2028 kg m^2 (Eq. 10), constant drag 9.5982 N m (Eq. 14), within 0.1 %
    assert t3["car_reflected_inertia_kg_m2"] == pytest.approx(7.2028, rel=1e-3)
    assert t3["car_drag_constant_nm"] == pytest.approx(9.5982, rel=1e-3)
    t4 = tr.table4_data()
    # Table 4 (thesis 6.2.1), to its two decimals
    assert np.max(np.abs(t4["specific_power_w_mm2"] - np.array(tr.TABLE4_THESIS))) <= 0.01
    assert math.isclose(t4["fork_force_kn"][0], 1.0) and len(t4["fork_force_kn"]) == 11


def test_rig_engagement_data_then_draw(in_empty_dir):
    from synchrosim.rig import rig_report

    runs = rig_report.engagement_data(seed=2016)
    assert [c["figure"] for c in runs] == ["4_1", "4_2", "4_3", "4_4"]
    for c in runs:
        assert c["validation"].synced and c["record"].synthetic
        assert c["t_sync_true_s"] > 0
    fig = rig_report.draw_rig_engagement(runs[3])
    title = fig.axes[0].get_title()
    assert title.startswith("SYNTHETIC record, as thesis Fig. 4-4") and "synchronizer #2" in title
    assert os.listdir(in_empty_dir) == []


def test_case_study_data():
    d = tr.case_study_data()
    ps = tr.load_params()
    r1, r2 = ps.gearbox.ratio(1), ps.gearbox.ratio(2)
    assert d["upshift"]["target_engine_rpm"] == pytest.approx(9000.0 * r2 / r1)       # thesis 6.4: 6391 rpm
    assert d["downshift"]["min_engagement_force_n"] == pytest.approx(2905.0, abs=1.0)  # as tests/test_report.py
    assert d["upshift"]["at_min_force"].inputs["fork_force_n"] == pytest.approx(d["upshift"]["min_engagement_force_n"])
    # SEED_NOTES 9: Table 4's shift at 3.3 kN gives 1.54 W/mm^2
    assert round(d["upshift"]["table4_shift_w_mm2"], 2) == 1.54
