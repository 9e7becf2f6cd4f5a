"""The thesis report (``synchrosim.analyses.thesis_report.reproduce``).

``reproduce`` runs once for the whole module (it takes a few seconds); each
test reads what it wrote. The headline numbers are checked against the thesis
(A. Antonini, MIT 2016, Sections 5-6) within the precision it states, and
against SEED_NOTES "Numbers that follow from the thesis".
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from synchrosim.analyses import thesis_report as report_module
from synchrosim.analyses.thesis_report import reproduce
from synchrosim.analyses.threshold import threshold_force

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FIGURES = ["fig5_3", "fig5_4", "fig5_5", "fig5_6", "fig5_7", "fig5_8", "fig5_9", "fig5_10",
           "fig6_2", "fig6_3", "fig6_6"]
DATA = FIGURES + ["table3", "table4", "case_study"]
# Table 4 (thesis 6.2.1): specific energy dissipation rate [W/mm^2] at 1.0, 1.1, ... 2.0 kN
TABLE4 = [0.47, 0.51, 0.56, 0.61, 0.65, 0.70, 0.75, 0.79, 0.84, 0.89, 0.93]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    messages = []
    figures.clear()
    save = report_module._save

    def keep(fig, out_dir, name):          # keep each figure object to inspect its artists
        figures[name] = fig
        return save(fig, out_dir, name)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(report_module, "_save", keep)
        summary = reproduce(out, progress=messages.append)
    return out, summary, messages


#: name -> matplotlib Figure of the report run (filled by the ``report`` fixture)
figures = {}


@pytest.fixture(scope="module")
def out(report):
    return report[0]


@pytest.fixture(scope="module")
def summary(report):
    return report[1]


@pytest.fixture(scope="module")
def html(out):
    return (out / "index.html").read_text(encoding="utf-8")


# --------------------------------------------------------------------------- files

def test_index_html_exists_and_references_every_figure(out, html):
    assert html.lstrip().lower().startswith("<!doctype html>")
    assert html.rstrip().endswith("</html>")
    for name in FIGURES:
        assert f"figures/{name}.png" in html, name
        assert f"figures/{name}.svg" in html, name
    # and every figure file written is referenced
    for p in (out / "figures").iterdir():
        assert f"figures/{p.name}" in html, p.name


def test_every_link_of_index_html_resolves(out, html):
    links = re.findall(r"(?:src|href)='([^'#][^']*)'", html)
    assert len(links) >= 2 * len(FIGURES) + len(DATA)
    for link in links:
        assert (out / link).is_file(), link


@pytest.mark.parametrize("name", FIGURES)
def test_figure_written_as_png_and_svg(out, name):
    png = out / "figures" / f"{name}.png"
    svg = out / "figures" / f"{name}.svg"
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert png.stat().st_size > 10_000       # a drawn figure, not an empty canvas
    text = svg.read_text(encoding="utf-8")
    assert "<svg" in text[:2000] and text.rstrip().endswith("</svg>")


@pytest.mark.parametrize("name", DATA)
def test_data_csv_written_and_linked(out, html, name):
    path = out / "data" / f"{name}.csv"
    df = pd.read_csv(path)
    assert len(df) > 0 and len(df.columns) > 1
    assert f"data/{name}.csv" in html


def test_data_csvs_hold_the_figure_grids(out):
    # Figs. 5-5 and 5-6 (thesis 5.2.1): 7 forces 0-3000 N x 51 deficits 0-500 rpm
    for name in ("fig5_5", "fig5_6"):
        df = pd.read_csv(out / "data" / f"{name}.csv")
        assert len(df) == 7 * 51
        assert sorted(df["fork_force_n"].unique()) == [0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0]
        assert df["delta_rpm"].min() == 0.0 and df["delta_rpm"].max() == 500.0
    # Fig. 5-8 (thesis 5.2.3): 60 ... 100 mm
    df = pd.read_csv(out / "data" / "fig5_8.csv")
    assert sorted(df["cone_diameter_mm"].unique()) == [60.0, 70.0, 80.0, 90.0, 100.0]
    # Table 4: 11 forces, the thesis column as printed
    t4 = pd.read_csv(out / "data" / "table4.csv")
    assert t4["thesis_w_mm2"].tolist() == TABLE4
    assert t4["fork_force_kn"].round(1).tolist() == [round(1.0 + 0.1 * i, 1) for i in range(11)]


def test_summary_json_is_the_returned_summary(out, summary):
    on_disk = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert on_disk == json.loads(json.dumps(summary, default=float))
    assert on_disk["parameter_set"] == "antonini2016"


def test_progress_messages(report):
    messages = report[2]
    assert messages and all(isinstance(m, str) for m in messages)
    assert messages[0].startswith("[1/")


def test_summary_keys(summary):
    assert set(summary["fig5_4"]) >= {"t_sync_s", "engine_rpm_end"}
    for case in ("upshift", "downshift"):
        assert set(summary["case_study"][case]) >= {"t_sync_s", "min_engagement_force_n", "specific_power_w_mm2"}
    assert set(summary["tire_slip"]) >= {"sync_torque_nm", "fork_force_n"}
    assert set(summary["ring_yield"]) >= {"fork_force_n", "sync_torque_nm"}
    assert isinstance(summary["table4"], list) and len(summary["table4"]) == 11
    for row in summary["table4"]:
        assert set(row) >= {"fork_force_kn", "specific_power_w_mm2"}
    assert "cone_diameter_60_to_100_time_reduction_pct" in summary
    assert set(summary["engine_coast_down"]) >= {"asymptote_rad_s", "time_constant_s"}
    for v in _numbers(summary):
        assert math.isfinite(v)


def _numbers(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _numbers(v)
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield float(obj)


# --------------------------------------------------------------------------- headline numbers

def test_fig5_4(summary):
    f = summary["fig5_4"]
    # SEED_NOTES: 0.0336495 s (7 significant digits); thesis 5.2: "until around 34 ms"
    assert round(f["t_sync_s"], 7) == 0.0336495
    assert round(f["t_sync_s"] * 1e3) == 34
    # thesis 5.2: "the engine speed is slightly above 6,400rpm"
    assert 6400.0 < f["engine_rpm_end"] < 6450.0


def test_case_study(summary):
    up, down = summary["case_study"]["upshift"], summary["case_study"]["downshift"]
    # thesis 6.4: upshift, 100 rpm at 2000 N "under 10ms"; SEED_NOTES 5.82 ms
    assert round(up["t_sync_s"] * 1e3, 2) == 5.82
    assert up["t_sync_s"] < 0.010
    # thesis 6.4: downshift, 100 rpm at 2000 N "under 50ms"; SEED_NOTES 32.7 ms
    assert round(down["t_sync_s"] * 1e3, 1) == 32.7
    assert down["t_sync_s"] < 0.050
    # SEED_NOTES: 3397 N ("about 3.3 kN") and 2905 N ("about 2800 N")
    assert up["min_engagement_force_n"] == pytest.approx(3397.0, abs=1.0)
    assert down["min_engagement_force_n"] == pytest.approx(2905.0, abs=1.0)
    # thesis 6.4: "which would make the synchronization time even lower"
    assert up["t_sync_at_min_force_s"] < up["t_sync_s"]
    assert down["t_sync_at_min_force_s"] < down["t_sync_s"]
    for case in (up, down):
        assert case["specific_power_w_mm2"] > 0


def test_table4(summary):
    rows = summary["table4"]
    assert [round(r["fork_force_kn"], 10) for r in rows] == [round(1.0 + 0.1 * i, 10) for i in range(11)]
    for row, thesis in zip(rows, TABLE4):
        # Table 4 prints two decimals
        assert abs(row["specific_power_w_mm2"] - thesis) <= 0.01, (row, thesis)
    sp = [r["specific_power_w_mm2"] for r in rows]
    assert sp == sorted(sp)
    # SEED_NOTES 5: the cone part alone is lower than Eq. (20)'s total
    for r in rows:
        if "cone_specific_power_w_mm2" in r:
            assert 0 < r["cone_specific_power_w_mm2"] < r["specific_power_w_mm2"]


def test_tire_slip(summary):
    ts = summary["tire_slip"]
    # thesis 6.1.1: "816.4Nm ... corresponds to 7382.0N of fork force"; SEED_NOTES 816.4 N m -> 7382.2 N
    assert ts["sync_torque_nm"] == pytest.approx(816.4, abs=0.05)
    assert ts["fork_force_n"] == pytest.approx(7382.0, abs=1.0)


def test_ring_yield(summary):
    ry = summary["ring_yield"]
    # thesis 6.1: "would not yield unless the force is around 17,800N"; SEED_NOTES 17.81 kN
    assert ry["fork_force_n"] / 1e3 == pytest.approx(17.81, abs=0.01)
    assert round(ry["fork_force_n"] / 1e3, 1) == 17.8
    # the torque is the force times the synchronization torque per newton (Eq. 4 at mu 0.10, 84.1 mm,
    # 3 cones, 6.55 deg); with the thesis's rounded 17.8 kN that gives its 1968.5 N m (Fig. 6-3 caption)
    per_n = 3 * 0.10 * 0.04205 / math.sin(math.radians(6.55))
    assert ry["sync_torque_nm"] == pytest.approx(ry["fork_force_n"] * per_n, rel=1e-9)
    assert 17800.0 * per_n == pytest.approx(1968.5, abs=0.1)
    # and it agrees with the tire-slip pair (816.4 N m / 7382 N)
    ts = summary["tire_slip"]
    assert ts["sync_torque_nm"] / ts["fork_force_n"] == pytest.approx(per_n, rel=1e-9)


def test_engine_coast_down(summary):
    cd = summary["engine_coast_down"]
    # Eq. (16): asymptote 229.45 rad/s = 35.0141 / 0.1526 (with the sign of SEED_NOTES 2)
    assert cd["asymptote_rad_s"] == pytest.approx(-229.45, abs=0.005)
    # Table 3: J_E / c1 = 0.1052 / 0.1526 = 0.689 s (not the printed 1.38 s; SEED_NOTES 2)
    assert cd["time_constant_s"] == pytest.approx(0.689, abs=0.0005)
    assert cd["time_constant_s"] == pytest.approx(0.1052 / 0.1526, rel=1e-9)


def test_cone_diameter_reduction(summary):
    # SEED_NOTES: 60 -> 100 mm cuts the upshift time by 21.6-21.8 % (the thesis reads "23 %" off Fig. 5-8)
    red = summary["cone_diameter_60_to_100_time_reduction_pct"]
    assert 21.5 < red < 21.9
    lo, hi = summary["cone_diameter_60_to_100_time_reduction_range_pct"]
    assert 21.5 < lo <= red <= hi < 21.9


def test_minimum_engagement_force_of_fig6_6(summary, out):
    m = summary["minimum_engagement_force"]
    assert m["upshift_1_2_n"] == pytest.approx(3397.0, abs=1.0)
    assert m["downshift_2_1_n"] == pytest.approx(2905.0, abs=1.0)
    # thesis 6.4: 9000 * 2.185 / 3.077 = 6391 rpm; 2000 * 3.077 / 2.185 = 2816 ("about 2800")
    assert m["upshift_target_rpm"] == pytest.approx(6391.0, abs=0.5)
    assert m["downshift_target_rpm"] == pytest.approx(2816.5, abs=0.5)
    df = pd.read_csv(out / "data" / "fig6_6.csv")
    assert [c for c in df.columns if c.startswith("min_force_gear")] == [f"min_force_gear{g}_n" for g in range(1, 8)]


def test_table3_within_a_tenth_of_a_percent(summary):
    # Table 3 as printed: J_h = 7.2028, 0.000137, 0.01045, 9.5982 (SEED_NOTES: back-calculated car)
    t3 = summary["table3"]
    for key, printed in [("car_reflected_inertia_kg_m2", 7.2028), ("car_drag_quadratic", 0.000137),
                         ("car_drag_linear", 0.01045), ("car_drag_constant_nm", 9.5982)]:
        assert t3[key] == pytest.approx(printed, rel=1e-3), key


def test_html_sets_thesis_beside_ours(html):
    # every item names the thesis's statement and ours
    assert html.count("<b>Thesis</b>") == html.count("<b>synchrosim</b>") >= len(FIGURES) + 3
    assert "0.689" in html and "1.38" in html           # SEED_NOTES 2 is explained
    assert "21.6" in html and "23 %" in html            # Fig. 5-8's 23 % against the model


def test_html_statements_follow_the_results(html, summary):
    # Fig. 5-6: the non-synchronizing forces and why, from the sweep's status and the shift's reason
    assert "Forces 0, 500 N never synchronize (never_synchronizes: the engine (gear side) stops" in html
    assert "the slowest synchronizing curve, 1000 N, takes up to 4.58 s" in html
    # Fig. 5-7: the ordering is checked, not asserted
    assert summary["fig5_7_time_increases_with_engine_speed"] is True
    assert "Reproduced: every curve lies above the one for a lower starting speed" in html
    # Table 3 names the reflection the set uses
    assert "(thesis reflection)" in html
    assert summary["skipped"] == [] and "id='skipped'" not in html


# --------------------------------------------------------------------------- a set without the optional data

OPTIONAL_KEYS = ("friction_area", "cone_width", "ring_stress_per_force", "ring_yield_strength",
                 "tire_slip_wheel_torque")


@pytest.fixture(scope="module")
def minimal_report(tmp_path_factory):
    # a full copy of antonini2016 without the optional keys (``base =`` cannot remove keys)
    src = Path(__file__).resolve().parents[1] / "src" / "synchrosim" / "params" / "data" / "antonini2016.toml"
    lines = [ln for ln in src.read_text(encoding="utf-8").splitlines()
             if not any(ln.startswith(f"{k} =") for k in OPTIONAL_KEYS)]
    tmp = tmp_path_factory.mktemp("minimal")
    path = tmp / "min.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = tmp / "report"
    summary = reproduce(out, params=path)
    return out, summary, (out / "index.html").read_text(encoding="utf-8")


def test_report_without_optional_data_skips_what_needs_it(minimal_report):
    out, summary, html = minimal_report
    skipped = {e["item"]: e for e in summary["skipped"]}
    assert set(skipped) == {"fig6_2", "fig6_3", "table4", "case_study", "heat_shifts", "heat_friction_laws",
                            "assist_case_study", "robust_optimum"}
    assert skipped["robust_optimum"]["missing"] == ["synchronizer.cone_width"]      # the optimizer sizes the width
    assert not (out / "figures" / "robust_pareto_front.png").exists()
    assert skipped["heat_shifts"]["missing"] == ["synchronizer.friction_area"]     # the cone loads are per area
    assert skipped["fig6_2"]["missing"] == ["synchronizer.ring_stress_per_force", "synchronizer.ring_yield_strength"]
    assert "vehicle.tire_slip_wheel_torque" in skipped["fig6_3"]["missing"]
    assert skipped["table4"]["missing"] == ["synchronizer.friction_area"]
    assert skipped["case_study"]["skipped"] == "the specific powers"
    # the note is visible in index.html, and the skipped items are neither drawn nor linked
    assert "id='skipped'" in html and "the parameter set has no synchronizer.friction_area" in html
    for name in ("fig6_2", "fig6_3"):
        assert not (out / "figures" / f"{name}.png").exists()
        assert f"figures/{name}.png" not in html
    assert not (out / "data" / "table4.csv").exists()
    assert "tire_slip" not in summary and "ring_yield" not in summary and "table4" not in summary
    # what does not need the data is still there, with the same numbers
    assert round(summary["fig5_4"]["t_sync_s"], 7) == 0.0336495
    assert summary["fig5_4"]["specific_power_w_mm2"] is None
    assert summary["case_study"]["downshift"]["min_engagement_force_n"] == pytest.approx(2905.0, abs=1.0)
    assert summary["case_study"]["upshift"]["specific_power_at_min_force_w_mm2"] is None
    on_disk = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert on_disk["skipped"] == summary["skipped"]
    for link in re.findall(r"(?:src|href)='([^'#][^']*)'", html):
        assert (out / link).is_file(), link


# --------------------------------------------------------------------------- issue 8: thesis and report agree

def _line_points(line):
    """Display coordinates of a plotted line, densified along its segments (about one per pixel)."""
    xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
    pts = [xy[np.all(np.isfinite(xy), axis=1)]]
    if line.get_linestyle() not in ("None", "none", "", " "):
        for p, q in zip(xy[:-1], xy[1:]):
            if np.all(np.isfinite(p)) and np.all(np.isfinite(q)):
                n = int(min(np.hypot(*(q - p)), 5000)) + 2
                pts.append(p + np.linspace(0.0, 1.0, n)[:, None] * (q - p))
    return np.concatenate(pts) if pts else np.empty((0, 2))


def covered(fig):
    """What a legend or a label covers: [(label, line)] for lines with a point inside a legend or text box,
    and [(label, label)] for overlapping boxes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text

    canvas = FigureCanvasAgg(fig)          # the report closed the figure: give it a canvas again
    canvas.draw()
    renderer = canvas.get_renderer()
    found = []
    for ax in fig.axes:
        boxes = []
        leg = ax.get_legend()
        if leg is not None:
            boxes.append(("legend", leg.get_window_extent(renderer)))
        for t in ax.texts:
            if t.get_text().strip():   # the text's own box (an annotation's arrow may cross lines)
                boxes.append((t.get_text(), Text.get_window_extent(t, renderer)))
        view = ax.get_window_extent(renderer)
        for line in ax.lines:
            pts = _line_points(line)
            pts = pts[(pts[:, 0] >= view.x0) & (pts[:, 0] <= view.x1) & (pts[:, 1] >= view.y0) & (pts[:, 1] <= view.y1)]
            for name, b in boxes:
                inside = ((pts[:, 0] > b.x0 + 1) & (pts[:, 0] < b.x1 - 1) & (pts[:, 1] > b.y0 + 1)
                          & (pts[:, 1] < b.y1 - 1))
                if inside.any():
                    found.append((name, line.get_label()))
        for i, (n1, b1) in enumerate(boxes):
            for n2, b2 in boxes[i + 1:]:
                if b1.overlaps(b2):
                    found.append((n1, n2))
    return found


@pytest.mark.parametrize("name", ["fig5_5", "fig5_6", "fig5_7", "fig5_10", "fig6_2", "fig6_6"])
def test_legends_and_labels_cover_no_data(report, name):
    # issue 8: "Figs. 6-2, 6-6 ...: legends and labels must not cover data" (and the figures changed for it)
    assert covered(figures[name]) == []


def _legend_texts(fig):
    return [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def _lines_labelled(fig, start):
    return [ln for ln in fig.axes[0].lines if ln.get_label().startswith(start)]


def test_fig5_6_marks_the_curve_whose_engine_falls_below_idle(report, summary):
    fig = figures["fig5_6"]
    # issue 8: the 1000 N downshift syncs only after the engine has fallen to ~490 rpm (< 800 rpm idle, assumed)
    assert summary["fig5_6_below_idle_forces_n"] == [1000.0]
    lines = _lines_labelled(fig, "1000 N")
    assert len(lines) == 1 and "engine below idle before sync" in lines[0].get_label()
    assert lines[0].get_linestyle() not in ("-", "solid")                 # a distinct line style
    for f in ("1500 N", "2000 N", "3000 N"):
        (ln,) = _lines_labelled(fig, f)
        assert ln.get_linestyle() == "-" and "idle" not in ln.get_label()
    texts = _legend_texts(fig)
    assert "engine below idle before sync" in texts                         # the style key
    assert "F < F*: the speed gap first grows" in texts
    notes = " ".join(t.get_text() for t in fig.axes[0].texts)
    assert "threshold F*" in notes and "idle speed 800 rpm (assumed)" in notes
    df = pd.read_csv(report[0] / "data" / "fig5_6.csv")
    row = df[(df["fork_force_n"] == 1000.0) & (df["delta_rpm"] == 100.0)].iloc[0]
    assert 480.0 < row["engine_rpm_min"] < 500.0
    assert row["threshold_force_n"] == pytest.approx(threshold_force(2, 1, engine_rpm=2000, delta_rpm=100))
    ex = summary["downshift_below_threshold"]
    assert ex["status"] == "synced" and round(ex["t_sync_s"], 2) == 4.46 and ex["engine_below_idle"] is True
    assert summary["engine_idle_rpm"] == pytest.approx(800.0)


def test_threshold_force_in_summary_and_figures(report, summary, html):
    th = summary["threshold_force"]
    assert "F* = -A/B" in th["equation"]
    f6 = th["fig5_6"]
    assert f6["engine_rpm"] == 2000.0 and len(f6["delta_rpm"]) == 51
    assert f6["threshold_force_n"] == pytest.approx(
        list(threshold_force(2, 1, engine_rpm=2000.0, delta_rpm=np.array(f6["delta_rpm"]))), rel=1e-12)
    f7 = th["fig5_7"]
    assert f7["fork_force_n"] == 1500.0 and f7["engine_rpm"] == [1000.0 + 500.0 * k for k in range(7)]
    grid = np.array(f7["threshold_force_n"])
    assert grid.shape == (7, 51)
    assert grid[-1, 0] == pytest.approx(threshold_force(2, 1, engine_rpm=4000.0, delta_rpm=0.0), rel=1e-12)
    # 1500 N lies below F* for the 4000 rpm curve at small deficits only: those points are circled
    assert grid[-1, 0] > 1500.0 > grid[-1, -1] and grid[:-1].max() < 1500.0
    fig7 = figures["fig5_7"]
    texts = _legend_texts(fig7)
    assert any(t.startswith("4000 rpm, F* 1478-1541 N") for t in texts)
    assert "F < F*: the speed gap first grows" in texts
    assert summary["fig5_7_below_idle_engine_rpm"] == []
    assert "the threshold force below which the speed gap first grows is F* = 1129-1192 N" in html
    assert "1000 N synchronizes only after the engine has fallen to 425-504 rpm" in html
    assert "1500 N is below it from 4000 rpm at deficits 10-320 rpm" in html


def test_fig5_10_draws_self_locking_curves_differently(report, summary):
    fig = figures["fig5_10"]
    # Eq. (5): tan(6.55 deg) = 0.1148 (SEED_NOTES): mu 0.12 and 0.14 self-lock
    for mu, locks in (("0.06", False), ("0.08", False), ("0.10", False), ("0.12", True), ("0.14", True)):
        (ln,) = _lines_labelled(fig, mu)
        assert ("self-locking" in ln.get_label()) is locks, mu
        assert (ln.get_linestyle() == "-.") is locks, mu
    assert "tan 6.55\u00b0 = 0.1148" in fig.axes[0].get_legend().get_title().get_text()


def test_case_study_specific_powers_thesis_reading_beside_ours(summary, html):
    cs = summary["case_study"]
    # SEED_NOTES 9: the thesis extends Table 4 linearly to 3.3 kN and 2.8 kN: 1.54 and 1.31 W/mm^2
    for case, force, thesis, ext in (("upshift", 3300.0, 1.5, 1.54), ("downshift", 2800.0, 1.3, 1.31)):
        c = cs[case]
        assert c["thesis_specific_power_w_mm2"] == thesis and c["table4_extension_force_n"] == force
        assert round(c["table4_linear_extension_w_mm2"], 2) == ext
        assert round(c["table4_shift_at_extension_force_w_mm2"], 2) == ext     # simulating Table 4's shift
        # synchrosim's own value simulates the case-study shift itself (100 rpm, its minimum force): lower
        assert c["specific_power_at_min_force_w_mm2"] < ext
        assert 0 < c["cone_specific_power_at_min_force_w_mm2"] < c["specific_power_at_min_force_w_mm2"]
    assert cs["upshift"]["specific_power_at_min_force_w_mm2"] == pytest.approx(1.09, abs=0.005)
    assert cs["downshift"]["specific_power_at_min_force_w_mm2"] == pytest.approx(0.333, abs=0.001)
    assert "extended linearly" in cs["specific_power_readings"]["thesis"]
    assert "Table 4 extended linearly to 3.3 kN (the thesis&#x27;s reading)" in html
    assert "specific power of this shift, simulated at the minimum force (synchrosim)" in html
    assert "are Table 4 extended linearly to 3.3 kN and 2.8 kN (1.54 and 1.31" in html
    assert "They differ because a 100 rpm deficit leaves less cone heat" in html


# --------------------------------------------------------------------------- beyond the thesis: force rise

def test_force_rise_item_starts_at_fig5_4_and_delays_by_the_closed_form_share(out, summary, html):
    """A step (0 ms) is Fig. 5-4's t_sync = 0.0336495 s (SEED_NOTES); when sync follows the ramp's end,
    a linear ramp loses half its impulse, so the delay per ms of rise is 0.5 x the fork force's share of
    the closing rate at t = 0 (torque balance of Eqs. 1-2), within the drift of the drag torques."""
    fr = summary["force_rise"]
    assert fr["t_sync_step_1500n_s"] == pytest.approx(0.0336495, abs=5e-8)
    assert fr["t_sync_20ms_1500n_s"] > fr["t_sync_step_1500n_s"]
    share = fr["force_share_of_closing_rate_1500n"]
    assert 0.0 < share < 1.0
    assert fr["delay_per_rise"] == pytest.approx(0.5 * share, rel=0.03)
    assert (out / "figures" / "force_rise.png").exists() and (out / "data" / "force_rise.csv").exists()
    assert "Beyond the thesis: a fork force that rises" in html
    assert "force_rise" in figures


def test_reproduce_runs_extra_steps(tmp_path):
    """A report item added by a user runs after the built-in ones and lands in index.html."""
    from synchrosim.report_items import Item

    seen = {}

    def my_step(ps, out_dir, summ):
        seen["params"] = ps.name
        summ["my_item"] = {"ok": True}
        return Item("my_item", "My item", "what", "thesis", "ours")

    with pytest.MonkeyPatch.context() as mp:   # only the extra step matters here: skip the built-in ones
        for name in ("_fig5_3", "_fig5_4", "_fig5_5_to_10", "_force_rise", "_fig6_2", "_fig6_3", "_fig6_6",
                     "_table3", "_table4", "_case_study"):
            mp.setattr(report_module, name, lambda ps, o, s: [])
        import synchrosim.rig.rig_report as rr
        mp.setattr(rr, "rig_step", lambda ps, o, s: [])
        summ = reproduce(tmp_path, extra_steps=[my_step])
    assert summ["my_item"] == {"ok": True} and seen["params"] == "antonini2016"
    assert "My item" in (tmp_path / "index.html").read_text(encoding="utf-8")
