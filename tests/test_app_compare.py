"""The explorer's Compare designs page: two designs (a parameter set each, with synchronizer overrides) at
the same shift, their traces overlaid and their design-check tables side by side.

The logic (synchrosim.app.logic.compare_designs and its helpers) is tested directly, every expected
number computed here with the library's own functions (simulate_shift, design_checks) or a closed form;
the page is driven with Streamlit's AppTest. The shift is the thesis's Fig. 5-4 (1->2, 9000 rpm, deficit
500 rpm, 1500 N, t_sync = 33.649 ms).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import synchrosim
from synchrosim import load_params
from synchrosim.analyses.design_checks import design_checks
from synchrosim.app import logic

FIG54 = dict(engine_rpm=9000, delta_rpm=500, fork_force_n=1500)


@pytest.fixture(scope="module")
def ps():
    return load_params()


@pytest.fixture(scope="module")
def wider(ps):
    """Design B with a mean cone diameter of 95 mm instead of 84.1 mm (Table 3)."""
    return logic.compare_designs(ps, {}, ps, {"cone_diameter": 95.0})


# --------------------------------------------------------------------------- logic

def test_conditions_default_to_the_sets_scenario(ps):
    assert logic.compare_condition_defaults(ps) == {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0,
                                                    "delta_rpm": 500.0, "fork_force_n": 1500.0}
    assert [s.name for s in logic.COMPARE_OVERRIDES] == ["n_cones", "cone_diameter", "cone_width", "cone_angle",
                                                         "flank_angle", "mu_cone"]
    assert [s.unit for s in logic.COMPARE_OVERRIDES] == ["-", "mm", "mm", "deg", "deg", "-"]


def test_overrides_go_through_replace_in_si(ps):
    p = logic.design_params(ps, {"cone_diameter": 95.0, "cone_width": 10.0, "cone_angle": 7.0, "flank_angle": 35.0,
                                 "n_cones": 2, "mu_cone": 0.09})
    s = p.synchronizer
    assert s.cone_diameter == pytest.approx(0.095, rel=1e-15) and s.cone_width == pytest.approx(0.010, rel=1e-15)
    assert s.cone_angle == pytest.approx(math.radians(7.0), rel=1e-15)
    assert s.flank_angle == pytest.approx(math.radians(35.0), rel=1e-15)
    assert s.n_cones == 2 and s.mu_cone == 0.09
    # empty fields keep the set's values; no override is the set itself
    assert logic.design_params(ps, {"cone_diameter": None}) is ps
    assert logic.design_params(ps, {}) is ps
    assert ps.synchronizer.cone_diameter == 0.0841          # never edited in place


def test_a_larger_cone_diameter_synchronizes_faster(ps, wider):
    a, b = wider.a, wider.b
    assert a.error is None and b.error is None
    # design A is the thesis's shift (Fig. 5-4); design B is the library's shift at D = 95 mm
    lib_a = synchrosim.simulate_shift(1, 2, **FIG54)
    lib_b = synchrosim.simulate_shift(1, 2, cone_diameter_mm=95.0, **FIG54)
    assert f"{a.result.t_sync * 1e3:.3f}" == "33.649"
    assert a.result.t_sync == lib_a.t_sync
    assert b.result.t_sync == pytest.approx(lib_b.t_sync, rel=1e-12)
    assert b.result.t_sync < a.result.t_sync
    # the friction area follows the geometry: A = n_cones pi D_m b_w (schema, cone_width), so it grows as D
    assert a.friction_area_mm2 == pytest.approx(7250.0, rel=1e-12)              # Table 4
    assert b.friction_area_mm2 == pytest.approx(3 * math.pi * 95.0 * 9.146835809879043, rel=1e-12)
    rows = {r["quantity"]: r for r in logic.compare_summary(wider)}
    t = rows["Sync time t_sync [ms]"]
    assert t["A"] == a.result.t_sync * 1e3 and t["B"] == b.result.t_sync * 1e3 and t["B − A"] < 0
    area = rows["Friction area [mm²]"]
    assert area["B − A"] == pytest.approx(7250.0 * (95.0 / 84.1 - 1.0), rel=1e-12)
    # tau_s is proportional to R_c (Eq. 4) and A to D_m: the peak friction power per area does not change
    assert rows["Peak friction power [W/mm²]"]["B − A"] == 0.0
    assert rows["Checks FAIL [-]"]["A"] == sum(c.status == "FAIL" for c in design_checks(ps, fork_force_n=1500,
                                                                                         delta_rpm=500))


def test_the_check_tables_are_synchrosim_checks(ps, wider):
    """Each design's table is design_checks at the comparison's force and deficit (`synchrosim check`)."""
    expected_a = design_checks(ps, fork_force_n=1500, delta_rpm=500)
    expected_b = design_checks(ps.replace(synchronizer={"cone_diameter": 0.095}), fork_force_n=1500, delta_rpm=500)
    assert [c.to_dict() for c in wider.a.checks] == [c.to_dict() for c in expected_a]
    assert [c.to_dict() for c in wider.b.checks] == [c.to_dict() for c in expected_b]
    assert wider.a.counts() == {s: sum(c.status == s for c in expected_a) for s in ("PASS", "WARN", "FAIL")}


def test_identical_designs_give_identical_tables(ps):
    cmp = logic.compare_designs(ps, {}, ps, {})
    assert [c.to_dict() for c in cmp.a.checks] == [c.to_dict() for c in cmp.b.checks]
    assert cmp.a.result.to_dict() == cmp.b.result.to_dict()
    assert logic.checks_matrix(cmp.a.checks).equals(logic.checks_matrix(cmp.b.checks))
    assert logic.status_differences(cmp) == []
    assert all(r["B − A"] == 0 for r in logic.compare_summary(cmp))
    # the same set given as an override of its own value is the same design
    same = logic.compare_designs(ps, {}, ps, {"cone_diameter": 84.1, "n_cones": 3})
    assert [c.to_dict() for c in same.b.checks] == [c.to_dict() for c in cmp.a.checks]


def test_a_higher_mu_makes_the_ring_self_lock(ps):
    """mu_cone 0.12 self-locks the thesis's ring (Eq. 5; design_checks' own example): the differences name it."""
    cmp = logic.compare_designs(ps, {}, ps, {"mu_cone": 0.12})
    changed = logic.status_differences(cmp)
    self_locking = [d for d in changed if d["check"] == "Self-locking (Eq. 5)"]
    assert len(self_locking) == len({c.shift for c in cmp.a.checks})          # every shift
    assert all(d["A"] == "PASS" and d["B"] == "FAIL" for d in self_locking)
    rows = {r["quantity"]: r for r in logic.compare_summary(cmp)}
    assert rows["Checks FAIL [-]"]["B − A"] >= len(self_locking)
    assert cmp.b.result.t_sync < cmp.a.result.t_sync                         # more torque, shorter shift


@pytest.mark.parametrize("overrides, message", [
    ({"cone_angle": 95.0}, "design B: synchronizer.cone_angle = '95 deg' is outside the allowed range (0, 90) deg"),
    ({"cone_diameter": -5.0}, "design B: synchronizer.cone_diameter = '-5 mm' is outside the allowed range > 0 mm"),
    ({"n_cones": 2.5}, "design B: synchronizer.n_cones = 2.5 is not a whole number; allowed: whole numbers in [1, 8]"),
    ({"mu_cone": 0.0}, "design B: synchronizer.mu_cone = '0' is outside the allowed range > 0"),
    ({"flank_angle": 90.0}, "design B: synchronizer.flank_angle = '90 deg' is outside the allowed range (0, 90) deg"),
    ({"cone_width": "abc"}, "design B: cone_width = 'abc' is not a number"),
])
def test_a_bad_override_gives_the_librarys_message(ps, overrides, message):
    cmp = logic.compare_designs(ps, {}, ps, overrides)
    assert cmp.b.error == message
    assert cmp.b.result is None and cmp.b.checks == ()
    assert cmp.a.error is None and f"{cmp.a.result.t_sync * 1e3:.3f}" == "33.649"     # A is still solved
    rows = {r["quantity"]: r for r in logic.compare_summary(cmp)}
    assert rows["Sync time t_sync [ms]"]["B"] is None and rows["Sync time t_sync [ms]"]["B − A"] is None
    with pytest.raises(synchrosim.errors.SynchrosimError):
        logic.design_params(ps, overrides)
    with pytest.raises(synchrosim.errors.InputError, match="'diameter' is not a synchronizer override"):
        logic.design_params(ps, {"diameter": 95.0})


def test_shared_conditions_apply_to_both_designs(ps):
    cmp = logic.compare_designs(ps, {}, ps, {"cone_diameter": 95.0}, {"fork_force_n": 3000.0, "delta_rpm": 100.0})
    assert cmp.conditions == {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 100.0,
                              "fork_force_n": 3000.0}
    lib = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=100, fork_force_n=3000, cone_diameter_mm=95.0)
    assert cmp.b.result.t_sync == pytest.approx(lib.t_sync, rel=1e-12)
    assert [c.to_dict() for c in cmp.a.checks] == [c.to_dict() for c in design_checks(ps, fork_force_n=3000,
                                                                                      delta_rpm=100)]
    bad = logic.compare_designs(ps, {}, ps, {}, {"engine_rpm": -5.0})
    assert bad.a.error == "design A: engine_rpm = -5 rpm is outside the allowed range (0, 100000] rpm"
    same = logic.compare_designs(ps, {}, ps, {}, {"shift_from": 2, "shift_to": 2})
    assert same.b.error == "design B: shift_from = shift_to = 2: a shift needs two different gears in [1, 7]"
    with pytest.raises(synchrosim.errors.InputError, match="'force' is not a shift condition"):
        logic.compare_designs(ps, {}, ps, {}, {"force": 3000.0})


def test_a_design_from_a_parameter_file(ps):
    """Design B from a TOML file (as uploaded or pasted) that changes the cone diameter is the override's."""
    text = 'base = "antonini2016"\n\n[synchronizer]\ncone_diameter = "95 mm"\n'
    pb = logic.load_uploaded_params("design_b.toml", text.encode("utf-8"))
    cmp = logic.compare_designs(ps, {}, pb, {})
    over = logic.compare_designs(ps, {}, ps, {"cone_diameter": 95.0})
    assert cmp.b.parameter_set == "design_b" and cmp.b.title == "Design B: design_b"
    assert cmp.b.result.t_sync == over.b.result.t_sync
    assert [c.to_dict() for c in cmp.b.checks] == [c.to_dict() for c in over.b.checks]


def test_the_figure_overlays_both_designs_with_units(wider):
    fig = logic.compare_figure(wider)
    top, bottom = fig.axes
    assert top.get_ylabel() == "Speed [rpm]" and bottom.get_ylabel() == "Cone friction power [kW]"
    assert bottom.get_xlabel() == "Time [ms]"
    labels = [line.get_label() for line in top.lines if not line.get_label().startswith("_")]
    assert labels == ["A: gear (engine side)", "A: hub (wheel side)", "B: gear (engine side)", "B: hub (wheel side)"]
    assert [line.get_label() for line in bottom.lines if not line.get_label().startswith("_")] == [
        "A: cone friction power", "B: cone friction power"]
    b = wider.b.result
    gear_b = top.lines[[ln.get_label() for ln in top.lines].index("B: gear (engine side)")]
    assert np.allclose(gear_b.get_xdata(), b.time * 1e3, rtol=1e-15)
    assert np.allclose(gear_b.get_ydata(), b.omega_gear * 60.0 / (2.0 * math.pi), rtol=1e-12)
    # the power at t = 0: tau_s |w_g - w_h| with tau_s of Eq. 4 at 1500 N (synchrosim.physics)
    from synchrosim.physics import synchronization_torque_per_force

    syn = wider.b.params.synchronizer
    tau = synchronization_torque_per_force(0.1, 0.095 / 2, syn.cone_angle, 3, 0.0) * 1500.0
    p0 = tau * abs(b.omega_gear[0] - b.omega_hub[0]) / 1e3
    power_b = bottom.lines[[ln.get_label() for ln in bottom.lines].index("B: cone friction power")]
    assert power_b.get_ydata()[0] == pytest.approx(p0, rel=1e-12)
    assert any(t.get_text() == f"B: t_sync = {b.t_sync * 1e3:.2f} ms" for t in bottom.texts)
    assert logic.compare_png(wider)[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_json_holds_both_designs(wider):
    doc = json.loads(logic.compare_json(wider))
    assert doc["synchrosim_comparison"] == 1
    assert doc["conditions"] == {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0,
                                 "fork_force_n": 1500.0}
    a, b = doc["designs"]["A"], doc["designs"]["B"]
    assert a["overrides"] == {} and b["overrides"] == {"cone_diameter_mm": 95.0}
    assert b["synchronizer"]["cone_diameter_mm"] == 95.0 and a["synchronizer"]["cone_diameter_mm"] == 84.1
    assert b["result"]["t_sync_s"] == wider.b.result.t_sync and a["result"]["t_sync_s"] == wider.a.result.t_sync
    assert len(b["checks"]) == len(wider.b.checks) and b["check_counts"] == wider.b.counts()
    assert [r["quantity"] for r in doc["summary"]][0] == "Sync time t_sync [ms]"
    bad = json.loads(logic.compare_json(logic.compare_designs(load_params(), {}, load_params(), {"mu_cone": -1.0})))
    assert bad["designs"]["B"]["error"].startswith("design B: synchronizer.mu_cone = '-1' is outside")
    assert "result" not in bad["designs"]["B"]


def test_summary_text_has_each_rows_format(wider):
    text = logic.compare_summary_frame(wider, text=True)
    row = text[text["quantity"] == "Sync time t_sync [ms]"].iloc[0]
    assert (row["A"], row["B"]) == ("33.649", f"{wider.b.result.t_sync * 1e3:.3f}")
    assert row["B − A"] == f"{(wider.b.result.t_sync - wider.a.result.t_sync) * 1e3:+.3f}"
    assert text[text["quantity"] == "Friction area [mm²]"].iloc[0]["A"] == "7250"


# --------------------------------------------------------------------------- the page (AppTest)

pytest.importorskip("streamlit")
from streamlit.testing.v1 import AppTest  # noqa: E402


def plain(text):
    """Markdown source as shown: the page escapes the special characters of file names and messages."""
    return re.sub(r"\\(.)", r"\1", text)


def compare_app():
    at = AppTest.from_string("from synchrosim.app.ui import main\nmain('compare')", default_timeout=60)
    at.run()
    assert not at.exception, [e.value for e in at.exception]
    return at


def test_the_page_is_registered():
    from synchrosim.app import ui

    assert ui.PAGES["compare"] is ui.compare_page
    assert ui._TITLES["compare"] == "Compare designs"


def test_the_page_compares_two_designs():
    at = compare_app()
    assert len(at.table) == 0                                     # it runs on request
    labels = {n.key: n.label for n in at.number_input}
    assert labels["cmp_b_cone_diameter"] == "Mean cone diameter [mm]"
    assert labels["cmp_b_cone_angle"] == "Cone angle [deg]" and labels["cmp_b_flank_angle"] == "Spline flank angle [deg]"
    assert labels["cmp_fork_force_n"] == "Fork force [N]"
    assert at.number_input(key="cmp_b_cone_diameter").value is None          # empty: the set's value
    at.number_input(key="cmp_b_cone_diameter").set_value(95.0).run()
    at.button(key="cmp_run").click().run()
    assert not at.exception, [e.value for e in at.exception]
    lib_b = synchrosim.simulate_shift(1, 2, cone_diameter_mm=95.0, **FIG54)
    summary = at.table[0].value
    row = summary[summary["quantity"] == "Sync time t_sync [ms]"].iloc[0]
    assert (row["A"], row["B"]) == ("33.649", f"{lib_b.t_sync * 1e3:.3f}")
    matrices = [t.value for t in at.table[1:]]
    assert len(matrices) == 2 and all(m.shape == (12, 7) for m in matrices)       # 7 gears: 12 shifts
    assert matrices[0].loc["1->2", "Self-locking"] == "PASS"
    text = plain("\n".join(m.value for m in at.markdown))
    assert "Design A: antonini2016" in text and "Design B: antonini2016, D = 95 mm" in text
    assert f"t_sync = {lib_b.t_sync * 1e3:.3f} ms" in text
    assert len(at.get("image")) == 1
    assert "Comparison JSON" in {b.label for b in at.get("download_button")}
    # a changed input: the comparison says it is out of date until Compare is pressed again
    at.number_input(key="cmp_fork_force_n").set_value(3000.0).run()
    assert any("inputs changed since this comparison ran" in c.value for c in at.caption)
    at.button(key="cmp_run").click().run()
    lib = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=3000, traces=False)
    assert at.table[0].value.iloc[0]["A"] == f"{lib.t_sync * 1e3:.3f}"
    at.button(key="cmp_cond_reset").click().run()
    assert at.number_input(key="cmp_fork_force_n").value == 1500.0


def test_the_page_shows_a_bad_override_as_a_message():
    at = compare_app()
    at.number_input(key="cmp_b_cone_angle").set_value(95.0).run()
    at.button(key="cmp_run").click().run()
    assert not at.exception, [e.value for e in at.exception]
    errors = [plain(e.value) for e in at.error]
    assert "Cannot solve: design B: synchronizer.cone_angle = '95 deg' is outside the allowed range (0, 90) deg" \
        in errors
    assert not any("Traceback" in e for e in errors)
    assert len(at.table) == 2                    # the summary and design A's checks; B has none
    assert at.table[0].value.iloc[0]["B"] == "—"
    at.button(key="cmp_b_clear").click().run()
    assert at.number_input(key="cmp_b_cone_angle").value is None


def test_a_pasted_parameter_set_is_design_b():
    at = compare_app()
    at.selectbox(key="cmp_b_source").set_value("paste").run()
    assert at.button(key="cmp_run").disabled                        # nothing pasted yet
    at.text_area(key="cmp_b_text").input('base = "antonini2016"\n[synchronizer]\ncone_diameter = 95\n').run()
    errors = [plain(e.value) for e in at.error]
    assert any("design_b.toml" in e and "cone_diameter" in e for e in errors), errors     # a number without its unit
    assert at.button(key="cmp_run").disabled
    at.text_area(key="cmp_b_text").input('base = "antonini2016"\n[synchronizer]\ncone_diameter = "95 mm"\n').run()
    assert not at.error
    at.button(key="cmp_run").click().run()
    assert not at.exception, [e.value for e in at.exception]
    lib_b = synchrosim.simulate_shift(1, 2, cone_diameter_mm=95.0, **FIG54)
    assert at.table[0].value.iloc[0]["B"] == f"{lib_b.t_sync * 1e3:.3f}"
    assert "Design B: design_b" in plain("\n".join(m.value for m in at.markdown))
