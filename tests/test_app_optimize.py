"""The explorer's Optimize page: the optimizer of issue 14 (`synchrosim.analyses.optimize.optimize`) in the browser.

The page's answer must be the library's: every expected value is `optimize(...)` called here with the same
inputs (the texts `synchrosim optimize` takes). The downloaded parameter file must be one that
`synchrosim check` passes at the same conditions (issue 14: "the answer is a parameter file that
`synchrosim check --strict` passes"), and bad inputs show the library's InputError message.
"""

from __future__ import annotations

import json
import re

import pytest

pytest.importorskip("streamlit")

from streamlit.testing.v1 import AppTest  # noqa: E402

from synchrosim import load_params  # noqa: E402
from synchrosim.analyses.design_checks import design_checks  # noqa: E402
from synchrosim.analyses.optimize import VARIABLES, optimize  # noqa: E402
from synchrosim.app import logic  # noqa: E402
from synchrosim.errors import InputError  # noqa: E402

# The issue's conditions (`synchrosim optimize --force 3000 --delta-rpm 100`) with the thesis's mu = 0.10 +- 0.02
# and the CLI help's examples of --bound and --fix; a small search (20 x 10 designs, about a second).
ISSUE = dict(fork_force_n=3000.0, delta_rpm=100.0, tolerances=["mu_cone=0.02"], bounds=["cone_diameter_mm=60:110"],
             fix=["n_cones=3"], pop_size=20, generations=10, seed=1)
PAGE_ISSUE = dict(fork_force_n=3000.0, delta_rpm=100.0, tolerances=[("mu_cone", 0.02, False)],
                  bounds={"cone_diameter_mm": (60.0, 110.0)}, fix={"n_cones": 3}, pop_size=20, generations=10, seed=1)
SMALL = dict(op_pop=20, op_gens=10)


def plain(text):
    return re.sub(r"\\(.)", r"\1", text)


@pytest.fixture(scope="module")
def direct():
    return optimize(None, **ISSUE)


@pytest.fixture(scope="module")
def page_outcome():
    calls = []
    out = logic.run_optimize(load_params(), logic.optimize_arguments(**PAGE_ISSUE),
                             progress=lambda *a: calls.append(a))
    return out, calls


def optimize_app():
    at = AppTest.from_string("from synchrosim.app.ui import main\nmain('optimize')", default_timeout=120)
    at.run()
    assert not at.exception, [e.value for e in at.exception]
    return at


def run_small(at, **numbers):
    for key, value in {**SMALL, **numbers}.items():
        at.number_input(key=key).set_value(value).run()
    at.button(key="op_run").click().run()
    assert not at.exception, [e.value for e in at.exception]
    return at


# --------------------------------------------------------------------------- logic

def test_the_page_is_registered_after_robust_design():
    from synchrosim.app import ui

    assert ui.PAGES["optimize"] is ui.optimize_page
    assert ui._TITLES["optimize"] == "Optimize"
    keys = list(ui.PAGES)
    assert keys.index("optimize") == keys.index("robust") + 1


def test_inputs_become_the_texts_the_command_line_takes():
    a = logic.optimize_arguments(**PAGE_ISSUE)
    assert a["tolerances"] == ["mu_cone=0.02"]
    assert a["bounds"] == ["cone_diameter_mm=60.0:110.0"]
    assert a["fix"] == ["n_cones=3.0"]
    assert a["objective"] == "area" and a["fork_force_n"] == 3000.0 and a["reliability"] is None
    rel = logic.optimize_arguments(tolerances=[("fork_force_n", 5.0, True)], objectives=("area", "shift_time"),
                                   bounds={"n_cones": (1, 3)}, fix={"n_cones": 2})
    assert rel["tolerances"] == ["fork_force_n=5.0%"]
    assert rel["objective"] == "area,shift_time"
    assert rel["bounds"] == [] and rel["fix"] == ["n_cones=2.0"]        # a fixed variable takes no bounds
    # the variables and their units are the library's
    v = logic.optimize_variables()
    assert list(v) == list(VARIABLES)
    assert v["cone_diameter_mm"][1:4] == ("mm", VARIABLES["cone_diameter_mm"].lo, VARIABLES["cone_diameter_mm"].hi)
    assert logic.optimize_tolerances()["fork_force_n"] == "N"
    assert logic.optimize_objectives()["specific_power"][1] == "W/mm²"
    # the thesis's synchronizer (Table 4): 3 cones, D_m 84.1 mm, 1500 N
    own = logic.optimize_set_values(load_params())
    assert own["n_cones"] == 3 and own["cone_diameter_mm"] == 84.1 and own["fork_force_n"] == 1500.0


def test_the_page_search_is_the_librarys(direct, page_outcome):
    out, calls = page_outcome
    assert out.error is None
    r = out.result
    assert r.feasible and direct.feasible
    assert r.design == direct.design                  # bit for bit: the same search
    assert r.objectives == direct.objectives
    assert r.limited_by == direct.limited_by and r.binding == direct.binding
    assert r.design["n_cones"] == 3 and 60.0 <= r.design["cone_diameter_mm"] <= 110.0
    # the progress callback saw every generation
    assert [c[0] for c in calls] == list(range(1, 11)) and {c[1] for c in calls} == {10}
    assert calls[-1][2] == pytest.approx(min(h["best"] for h in direct.history if h["best"] == h["best"]))
    doc = json.loads(out.json)
    assert doc["parameter_set"] == "antonini2016"
    assert doc["design"] == json.loads(json.dumps(direct.to_json()))["design"]


def test_the_downloaded_file_passes_check_and_a_smaller_cone_fails(direct, page_outcome, tmp_path):
    out, _ = page_outcome
    written = tmp_path / "optimum.toml"
    direct.write(written, base="antonini2016")                # what `synchrosim optimize --out` writes
    assert out.toml == written.read_text(encoding="utf-8")
    path = tmp_path / "optimum.toml"
    path.write_text(out.toml, encoding="utf-8")
    ps = load_params(str(path))
    assert ps.synchronizer == direct.params.synchronizer
    for mu in (0.08, 0.10, 0.12):                             # the nominal value and both ends of the tolerance
        checks = design_checks(ps, fork_force_n=3000, delta_rpm=100, mu_cone=mu)
        assert not [c for c in checks if c.status == "FAIL"], mu
    # the optimum is on its constraint: the cone diameter 2 % smaller fails at the tolerance's worst end
    assert "specific_power" in direct.limited_by["cone_diameter_mm"]
    smaller = ps.replace(synchronizer={"cone_diameter": ps.synchronizer.cone_diameter * 0.98})
    fails = [c for c in design_checks(smaller, fork_force_n=3000, delta_rpm=100, mu_cone=0.12) if c.status == "FAIL"]
    assert {c.name for c in fails} == {"specific_power"}
    # the nominal checks the page shows are those of `check` on the file
    shown = logic.optimize_nominal_checks(out.result)
    assert [(c.name, c.shift, c.status, c.value) for c in shown] == \
        [(c.name, c.shift, c.status, c.value) for c in design_checks(ps, fork_force_n=3000, delta_rpm=100)]


def test_an_uploaded_set_gives_a_file_that_stands_alone(tmp_path):
    text = ('base = "antonini2016"\n\n[source]\ntitle = "A heavier car"\n\n[vehicle]\nmass = "1500 kg"\n')
    ps = logic.load_uploaded_params("heavy.toml", text.encode())
    r = optimize(ps, **ISSUE)
    assert r.feasible
    # with no file to name as its base the library writes the whole set, which stands alone too
    bare = logic.optimize_toml(r)
    assert "base =" not in bare
    whole = logic.load_uploaded_params("bare.toml", bare.encode())
    assert whole.vehicle.mass == 1500.0 and whole.synchronizer == r.params.synchronizer
    own = logic.optimize_toml(r, parameter_file=("heavy.toml", text))
    back = logic.load_uploaded_params("optimum.toml", own.encode())       # as the Compare page's paste loads it
    assert back.vehicle.mass == 1500.0 != load_params().vehicle.mass
    assert back.synchronizer == r.params.synchronizer and back.scenario.fork_force == 3000.0
    assert not [c for c in design_checks(back, fork_force_n=3000, delta_rpm=100) if c.status == "FAIL"]
    assert own.startswith("# synchrosim parameter set written by `synchrosim optimize`")


@pytest.mark.parametrize("change, message", [
    (dict(bounds={"cone_diameter_mm": (110.0, 60.0)}), "bound 'cone_diameter_mm=110.0:60.0': give "
                                                       "cone_diameter_mm=LOW:HIGH with LOW < HIGH in mm"),
    (dict(bounds={"cone_width_mm": (10.0, 10.0)}), "with LOW < HIGH in mm"),
    (dict(tolerances=[("mu_cone", -0.01, False)]), "tolerance mu_cone=-0.01: the half-width must be in [0, inf)"),
    (dict(tolerances=[("mu_cone", 0.02, False), ("mu_cone", 0.01, False)]), "tolerance mu_cone is given twice"),
    (dict(fix={"n_cones": 2.5}), "n_cones = 2.5 is not a whole number"),
    (dict(objectives=()), "objective: give one or more of area, shift_time, specific_power"),     # each once
    (dict(pop_size=2), "pop_size = 2 is outside the allowed range"),
])
def test_bad_inputs_give_the_librarys_message(change, message):
    args = logic.optimize_arguments(**{**PAGE_ISSUE, **change})
    out = logic.run_optimize(load_params(), args)
    assert out.result is None and message in out.error
    with pytest.raises(InputError) as e:                      # the library's own words, without the CLI's "--"
        optimize(None, **args)
    assert out.error == str(e.value).replace("--bound ", "bound ").replace("--tolerance ", "tolerance ")
    assert "Traceback" not in out.error and "--" not in out.error


def test_a_search_too_large_for_the_explorer_is_refused():
    out = logic.run_optimize(load_params(), logic.optimize_arguments(pop_size=200, generations=200))
    assert out.error.startswith("population x generations = 200 x 200 = 40,000 designs: the explorer searches at "
                                "most 20,000")
    out = logic.run_optimize(load_params(), logic.optimize_arguments(
        tolerances=[("mu_cone", 0.02, False)], reliability=0.99, samples=4096, pop_size=40, generations=40))
    assert "the explorer judges at most 2,000,000" in out.error


def test_the_pareto_front_and_a_reliability():
    pareto = logic.optimize_arguments(**{**PAGE_ISSUE, "objectives": ("area", "shift_time"), "bounds": {}, "fix": {},
                                         "pop_size": 40})
    out = logic.run_optimize(load_params(), pareto)
    direct = optimize(None, **pareto)
    assert out.result.front == direct.front and len(out.result.front) >= 2
    fig = out.result.plot()
    assert fig.axes[0].get_xlabel().startswith("area") and fig.axes[0].get_ylabel().startswith("shift_time")
    assert logic.optimize_png(out.result)[:4] == b"\x89PNG"
    rel = logic.optimize_arguments(**{**PAGE_ISSUE, "reliability": 0.99, "samples": 64})
    out = logic.run_optimize(load_params(), rel)
    assert out.result.reliability == optimize(None, **rel).reliability
    assert out.result.reliability["required"] == 0.99 and out.result.reliability["samples"] == 64


def test_frames_have_units_and_the_librarys_numbers(direct):
    d = logic.optimize_design_frame(direct).set_index("variable")
    row = d.loc["cone_diameter_mm: mean cone diameter D_m"]
    assert row["value"] == f"{direct.design['cone_diameter_mm']:.6g}" and row["unit"] == "mm" and row["role"] == "free"
    assert row["limited by"] == direct.limited_by["cone_diameter_mm"]
    assert d.loc["n_cones: number of cones", "role"] == "fixed"
    assert d.loc["fork_force_n: fork force F_f", "role"] == "condition"
    assert d.loc["friction_area_mm2: n_cones π D_m b_w", "unit"] == "mm²"
    o = logic.optimize_objectives_frame(direct).set_index("objective")
    assert o.loc["area", "value"] == f"{direct.objectives['area']:.6g}" and o.loc["area", "minimized"] == "yes"
    assert o.loc["shift_time", "unit"] == "ms"
    b = logic.optimize_binding_frame(direct)
    assert b.iloc[0]["margin [%]"] == pytest.approx(direct.binding[0]["relative_margin"] * 100)
    assert set(b.columns) == {"check", "corner", "shifts", "margin [%]"}


# --------------------------------------------------------------------------- the page (AppTest)

def _page_conditions(at, narrow=False):
    """The issue's conditions on the page (fork force 3000 N fixed, deficit 100 rpm); ``narrow``: the
    diameter bounded to 60-110 mm and the number of cones fixed, as PAGE_ISSUE has them."""
    at.checkbox(key="op_force_free").uncheck().run()
    at.number_input(key="op_force").set_value(3000.0).run()
    at.number_input(key="op_delta").set_value(100.0).run()
    if narrow:
        at.number_input(key="op_lo_cone_diameter_mm").set_value(60.0).run()
        at.number_input(key="op_hi_cone_diameter_mm").set_value(110.0).run()
        at.checkbox(key="op_fix_n_cones").check().run()


def test_the_page_shows_the_librarys_optimum(direct):
    at = optimize_app()
    assert len(at.table) == 0                                    # it runs on request
    labels = {n.key: n.label for n in at.number_input}
    assert labels["op_0_mu_cone_abs"] == "Half-width ± [-]"
    assert labels["op_lo_cone_diameter_mm"] == "Low [mm]" and labels["op_hi_flank_angle_deg"] == "High [deg]"
    assert at.number_input(key="op_lo_cone_diameter_mm").value == VARIABLES["cone_diameter_mm"].lo
    assert at.number_input(key="op_fixv_cone_diameter_mm").value == 84.1          # the set's, Table 4
    _page_conditions(at, narrow=True)
    assert "op_lo_fork_force_n" not in {n.key for n in at.number_input}   # the force is a condition
    run_small(at)
    design = at.table[0].value.set_index("variable")
    assert design.loc["cone_diameter_mm: mean cone diameter D_m", "value"] == f"{direct.design['cone_diameter_mm']:.6g}"
    assert design.loc["cone_width_mm: cone width b_w", "value"] == f"{direct.design['cone_width_mm']:.6g}"
    assert design.loc["n_cones: number of cones", "role"] == "fixed"
    objectives = at.table[1].value.set_index("objective")
    assert objectives.loc["area", "value"] == f"{direct.objectives['area']:.6g}"
    assert len(at.get("image")) == 1
    assert {b.label for b in at.get("download_button")} == {"Parameter file (TOML)", "Optimization JSON"}
    text = plain("\n".join(m.value for m in at.markdown))
    n_pass = sum(c.status == "PASS" for c in direct.checks[0][1])
    assert f"{n_pass} PASS" in text and "0 FAIL" in text
    assert at.dataframe[0].value.shape[0] == 12                       # every shift of the 7-speed gearbox
    # the inputs changed: the page says so, and the result stays
    at.number_input(key="op_seed").set_value(2).run()
    assert any("inputs changed since this search ran" in c.value for c in at.caption)


def test_a_bad_bound_shows_the_librarys_message():
    at = optimize_app()
    at.number_input(key="op_lo_cone_width_mm").set_value(25.0).run()        # = the upper bound
    run_small(at)
    errors = [plain(e.value) for e in at.error]
    assert any(e.startswith("Cannot optimize: bound 'cone_width_mm=25.0:25.0': give cone_width_mm=LOW:HIGH with "
                            "LOW < HIGH in mm") for e in errors), errors
    assert len(at.table) == 0
    at.number_input(key="op_lo_cone_width_mm").set_value(4.0).run()
    at.number_input(key="op_0_mu_cone_abs").set_value(-0.02).run()
    at.button(key="op_run").click().run()
    assert any("tolerance mu_cone=-0.02: the half-width must be in [0, inf)" in plain(e.value) for e in at.error)
    assert not at.exception


def test_the_optimum_goes_to_the_compare_page(direct):
    at = optimize_app()
    _page_conditions(at)
    run_small(at)
    at.button(key="op_compare").click().run()
    assert not at.exception, [e.value for e in at.exception]
    assert [s.value for s in at.subheader] == ["Compare designs"]
    text = at.text_area(key="cmp_b_text").value
    assert text.startswith("# synchrosim parameter set written by `synchrosim optimize`")
    b = logic.load_uploaded_params("design_b.toml", text.encode())
    assert b.scenario.fork_force == 3000.0 and b.synchronizer.n_cones in (1, 2, 3)
    assert at.selectbox(key="cmp_a_source").value == "in use"


def test_no_feasible_design_says_what_fails():
    """1500 N (the thesis's force, Table 3) held: Eq. 7 asks 3397 N on the 1->2 upshift at 9000 rpm
    (docs/robust.md), so no synchronizer within the bounds passes; the page shows the library's message."""
    direct = optimize(None, fork_force_n=1500.0, delta_rpm=500.0, mu_cone=0.1, tolerances=["mu_cone=0.02"],
                      pop_size=20, generations=10, seed=1)
    assert not direct.feasible and "full_engagement (1->2" in direct.message
    at = optimize_app()
    at.checkbox(key="op_force_free").uncheck().run()
    assert at.number_input(key="op_force").value == 1500.0               # the set's scenario
    run_small(at)
    errors = [plain(e.value) for e in at.error]
    assert f"No feasible design: {direct.message}" in errors, errors
    assert len(at.table) == 0 and len(at.get("image")) == 1              # the search's history
    assert {b.label for b in at.get("download_button")} == {"Optimization JSON"}


def test_the_page_judges_with_a_probability():
    rel = logic.optimize_arguments(**{**PAGE_ISSUE, "reliability": 0.99, "samples": 64})
    direct = optimize(None, **rel)
    assert direct.feasible
    at = optimize_app()
    _page_conditions(at, narrow=True)
    at.radio(key="op_mode").set_value("reliability").run()
    assert at.number_input(key="op_p").value == 0.99 and at.number_input(key="op_sigmas").value == 3.0
    run_small(at, op_samples=64)
    design = at.table[0].value.set_index("variable")
    assert design.loc["cone_diameter_mm: mean cone diameter D_m", "value"] == f"{direct.design['cone_diameter_mm']:.6g}"
    text = plain("\n".join(m.value for m in at.markdown))
    r = direct.reliability
    assert f"with probability {r['achieved_on_samples']:.4g} over 64 samples (required 0.99" in text
