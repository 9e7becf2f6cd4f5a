"""The explorer's edges (issue 8): Reset, page switches, uploads, rejected numbers, empty sweeps, units, scenarios.

Driven with Streamlit's AppTest, which runs the pages as a browser session
would; tests/test_browser.py repeats Reset, page switching and the unitless
upload in a real browser. Expected numbers come from the library.
"""

from __future__ import annotations

import json
import re

import pytest

pytest.importorskip("streamlit")

from streamlit.testing.v1 import AppTest  # noqa: E402

import synchrosim  # noqa: E402
from synchrosim.app import logic  # noqa: E402
from synchrosim.errors import ParameterError  # noqa: E402

TIMEOUT = 60
TITLES = {"shift": "Shift", "sweep": "Sweep", "check": "Design check", "rig": "Rig"}


def app(page="shift"):
    at = AppTest.from_string(f"from synchrosim.app.ui import main\nmain({page!r})", default_timeout=TIMEOUT)
    at.run()
    assert not at.exception, [e.value for e in at.exception]
    return at


def visit(at, page):
    """Switch page as the navigation bar does: the next run asks for that page's script hash.

    (AppTest.switch_page takes file pages only; the explorer's pages are functions, so the
    hash registered by st.navigation is requested directly.)
    """
    hashes = [h for h, info in at._registered_pages.items() if info.get("page_name") == TITLES[page]]
    assert hashes, at._registered_pages
    at._page_hash = hashes[0]
    at.run()
    assert not at.exception, [e.value for e in at.exception]
    assert any(h.value == TITLES[page] for h in at.subheader), [h.value for h in at.subheader]
    return at


def plain(text):
    return re.sub(r"\\(.)", r"\1", text)


def texts(at, kind):
    return [plain(e.value) for e in getattr(at, kind)]


def metric(at, start):
    found = [m.value for m in at.metric if m.label.startswith(start)]
    assert found, f"no metric '{start}': {[m.label for m in at.metric]}"
    return found[0]


def ms(result):
    return f"{result.t_sync * 1e3:.3f}"


# --------------------------------------------------------------------------- Reset

def test_reset_moves_the_widgets_back():
    """The fields are set to the set's values (set_value reaches the browser), not only the numbers behind them."""
    at = app()
    at.slider(key="in_fork_force_n").set_value(2500.0).run()
    at.number_input(key="in_cone_angle").set_value(8.0).run()
    at.selectbox(key="in_shift_to").set_value(3).run()
    assert metric(at, "Sync time") != "33.649"
    at.button(key="reset_inputs").click().run()
    assert not at.exception
    assert metric(at, "Sync time") == "33.649"        # thesis Fig. 5-4 case, as tests/test_app.py
    ps = synchrosim.load_params()
    defaults = logic.input_defaults(ps)
    for w in (at.slider(key="in_fork_force_n"), at.number_input(key="in_cone_angle"), at.selectbox(key="in_shift_to")):
        name = w.key[len("in_"):]
        assert w.value == defaults[name], name
        # the widget message tells the browser to show this value (without it the field keeps the old one)
        assert w.proto.set_value, f"{w.key}: the browser is not told to move the field back"
    assert "back at the values of 'antonini2016'" in " ".join(texts(at, "success"))


# --------------------------------------------------------------------------- pages keep their inputs

def test_each_page_keeps_its_inputs_across_page_visits():
    at = app("sweep")
    at.selectbox(key="sw_dim1").set_value("mu_cone").run()
    at.number_input(key="sw1_mu_cone_count").set_value(4).run()
    at.checkbox(key="sw_two").uncheck().run()
    at.selectbox(key="sw_output").set_value("energy_dissipated_j").run()
    visit(at, "check")
    at.number_input(key="ck_force").set_value(3000.0).run()
    visit(at, "rig")
    at.selectbox(key="rig_config").set_value("high").run()
    at.number_input(key="rig_seed").set_value(5).run()
    visit(at, "shift")
    at.slider(key="in_fork_force_n").set_value(2000.0).run()
    visit(at, "sweep")
    assert at.selectbox(key="sw_dim1").value == "mu_cone"
    assert at.number_input(key="sw1_mu_cone_count").value == 4
    assert at.checkbox(key="sw_two").value is False
    assert at.selectbox(key="sw_output").value == "energy_dissipated_j"
    visit(at, "check")
    assert at.number_input(key="ck_force").value == 3000.0
    checks = synchrosim.design_checks(fork_force_n=3000)
    matrix = at.dataframe[0].value
    for c in checks:
        assert matrix.loc[c.shift, logic.CHECK_LABELS[c.name]] == c.status
    visit(at, "rig")
    assert at.selectbox(key="rig_config").value == "high" and at.number_input(key="rig_seed").value == 5
    visit(at, "shift")
    assert at.slider(key="in_fork_force_n").value == 2000.0
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=2000, traces=False)
    assert metric(at, "Sync time") == ms(r)


def test_an_uploaded_record_stays_in_use_after_a_page_visit(tmp_path):
    from synchrosim.rig.identification import identify
    from synchrosim.rig.records import load_record, write_record
    from synchrosim.rig.synthetic import synth_pull

    path = tmp_path / "run.csv"
    write_record(synth_pull("high", seed=4), path)
    at = app("rig")
    at.radio(key="rig_source").set_value("Upload a record").run()
    at.file_uploader(key="rig_file").set_value((path.name, path.read_bytes(), "text/csv")).run()
    visit(at, "shift")
    visit(at, "rig")
    assert at.radio(key="rig_source").value == "Upload a record"
    assert "run.csv" in " ".join(texts(at, "caption")) and "uploaded before" in " ".join(texts(at, "caption"))
    ident = identify(load_record(path))
    assert at.dataframe[0].value["estimate"].iloc[0] == pytest.approx(ident.inertia, rel=1e-12)


# --------------------------------------------------------------------------- unitless and implausible uploads

UNITLESS = b'base = "antonini2016"\n[synchronizer]\ncone_diameter = 95\n'


def test_a_unitless_length_in_an_uploaded_file_is_refused():
    """`cone_diameter = 95` would be read as 95 m: refused on the page, naming the key and the unit to write."""
    at = app("check")
    at.file_uploader(key="param_file").set_value(("car.toml", UNITLESS, "application/toml")).run()
    assert not at.exception and not at.success
    err = " ".join(texts(at, "error"))
    assert "car.toml" in err and "synchronizer.cone_diameter = 95 has no unit" in err and '"95 mm"' in err
    assert "antonini2016" in plain(at.caption[0].value)          # the set in use did not change
    assert at.session_state["ps"].synchronizer.cone_diameter == pytest.approx(0.0841)   # Table 2: 84.1 mm
    with pytest.raises(ParameterError, match="has no unit"):
        logic.load_uploaded_params("car.toml", UNITLESS)


def test_a_value_far_outside_synchronizers_is_warned_about_with_its_unit():
    data = b'base = "antonini2016"\n[synchronizer]\ncone_diameter = "2 m"\n'
    at = app("check")
    at.file_uploader(key="param_file").set_value(("huge.toml", data, "application/toml")).run()
    assert not at.exception and at.success
    warn = " ".join(texts(at, "warning"))
    assert "cone_diameter" in warn and "2000 mm" in warn
    visit(at, "shift")                                          # shown on every page while the set is in use
    assert "cone_diameter" in " ".join(texts(at, "warning"))
    assert logic.upload_warnings(synchrosim.load_params()) == []  # the thesis's set is plausible


# --------------------------------------------------------------------------- rejected numbers

def test_a_rejected_number_says_it_was_not_applied():
    at = app("check")
    at.number_input(key="ck_force").set_value(-5.0).run()
    assert not at.exception
    err = " ".join(texts(at, "error"))
    # the range is the scenario schema's: [0, 100000] N (the fork-force bound of issue 8)
    assert "Fork force [N] = -5 was not applied" in err and "[0, 100000] N" in err and "back at 1500" in err
    assert at.number_input(key="ck_force").value == 1500.0
    assert "not applied" in " ".join(texts(at, "warning"))     # in the main area too
    checks = synchrosim.design_checks()                          # still the set's 1500 N
    matrix = at.dataframe[0].value
    for c in checks:
        assert matrix.loc[c.shift, logic.CHECK_LABELS[c.name]] == c.status
    at.number_input(key="ck_force").set_value(3000.0).run()     # a valid value clears the message
    assert not any("not applied" in e for e in texts(at, "error"))


def test_a_rejected_shift_page_number_keeps_the_old_value_visibly():
    at = app()
    at.number_input(key="in_cone_angle").set_value(95.0).run()
    assert not at.exception
    assert any("Cone angle [deg] = 95 was not applied" in e and "(0, 90) deg" in e for e in texts(at, "error"))
    assert metric(at, "Sync time") == "33.649"
    assert at.number_input(key="in_cone_angle").value == logic.input_defaults(synchrosim.load_params())["cone_angle"]


def test_a_rejected_sweep_count_is_shown():
    at = app("sweep")
    at.number_input(key="sw1_fork_force_n_count").set_value(0).run()
    assert any("Points [-] = 0 was not applied" in e for e in texts(at, "error"))
    assert at.number_input(key="sw1_fork_force_n_count").value == 16


# --------------------------------------------------------------------------- rejected uploads say why

def test_uploaders_leave_type_and_size_to_the_page():
    """The browser refuses a file with only a tooltip: the uploaders take any file and the page says why."""
    from synchrosim.app.server import MAX_UPLOAD_MB

    at = app("check")
    up = at.file_uploader(key="param_file")
    assert list(up.proto.type) == []
    assert up.proto.max_upload_size_mb == MAX_UPLOAD_MB > logic.MAX_PARAM_UPLOAD_BYTES / 1024 ** 2
    up.set_value(("car.txt", b"anything", "text/plain")).run()
    err = " ".join(texts(at, "error"))
    assert "'car.txt' is not a parameter file" in err and ".toml" in err
    big = b"# " + b"x" * logic.MAX_PARAM_UPLOAD_BYTES + b"\n"
    at.file_uploader(key="param_file").set_value(("big.toml", big, "application/toml")).run()
    assert "at most 1 MB" in " ".join(texts(at, "error"))
    rig = app("rig")
    rig.radio(key="rig_source").set_value("Upload a record").run()
    up = rig.file_uploader(key="rig_file")
    assert list(up.proto.type) == [] and up.proto.max_upload_size_mb > logic.MAX_RECORD_UPLOAD_BYTES / 1024 ** 2
    up.set_value(("run.txt", b"1,2,3", "text/plain")).run()
    assert "unknown file type '.txt'" in " ".join(texts(rig, "error"))


# --------------------------------------------------------------------------- sweeps with nothing to draw

def test_a_sweep_with_start_equal_to_stop_says_so():
    at = app("sweep")
    at.number_input(key="sw1_fork_force_n_start").set_value(1500.0).run()
    at.number_input(key="sw1_fork_force_n_stop").set_value(1500.0).run()
    err = " ".join(texts(at, "error"))
    assert "start = stop = 1500 N" in err and "16 points are one value" in err
    assert at.button(key="sw_run").disabled
    assert logic.sweep_problems([("fork_force_n", 0.0, 4000.0, 16)]) == []


def test_a_sweep_with_nothing_to_draw_says_so():
    """A 3->2 downshift from 2000 rpm at 0-1 N never synchronizes (thesis 7.2): t_sync has no value, and the
    page says so instead of drawing empty axes."""
    at = app()
    at.selectbox(key="in_shift_from").set_value(3).run()
    at.selectbox(key="in_shift_to").set_value(2).run()
    at.slider(key="in_engine_rpm").set_value(2000.0).run()
    visit(at, "sweep")
    at.number_input(key="sw1_fork_force_n_start").set_value(0.0).run()
    at.number_input(key="sw1_fork_force_n_stop").set_value(1.0).run()
    at.number_input(key="sw1_fork_force_n_count").set_value(2).run()
    at.number_input(key="sw2_delta_rpm_start").set_value(100.0).run()
    at.number_input(key="sw2_delta_rpm_stop").set_value(200.0).run()
    at.number_input(key="sw2_delta_rpm_count").set_value(2).run()
    at.button(key="sw_run").click().run()
    assert not at.exception
    ds = synchrosim.sweep({"shift_from": 3, "shift_to": 2, "engine_rpm": 2000, "mu_cone": 0.1,
                           "cone_diameter_mm": 84.1, "n_cones": 3},
                          {"fork_force_n": [0.0, 1.0], "delta_rpm": [100.0, 200.0]})
    assert logic.drawable_points(ds, "t_sync_s") == 0
    warn = " ".join(texts(at, "warning"))
    assert "Nothing to draw: none of the 4 points has a value of Synchronization time [ms]" in warn
    assert len(at.get("image")) == 0


# --------------------------------------------------------------------------- units one way

BAD_UNITS = re.compile(r"W/mm\^2|\^2|N\*m|\bN m(?![A-Za-z])|\bNm\b|kg\*m|\bkg m(?![A-Za-z])|N\.m\b")


def _all_text(at):
    out = []
    for kind in ("markdown", "caption", "error", "warning", "success", "info", "code", "subheader"):
        out += [e.value for e in getattr(at, kind)]
    for m in at.metric:
        out += [m.label, m.value, m.help or ""]
    for kind in ("slider", "number_input", "selectbox", "checkbox", "radio"):
        for w in getattr(at, kind):
            out += [w.label, w.help or ""]
            out += [str(o) for o in getattr(w, "options", [])]
    for df in at.dataframe:
        frame = df.value
        out += [str(c) for c in frame.columns]
        out += [str(v) for v in frame.astype(str).to_numpy().ravel()]
    return [plain(t) for t in out]


def test_units_are_written_one_way_on_every_page():
    seen = []
    for page in TITLES:
        at = app(page)
        if page == "shift":
            at.number_input(key="in_friction_area")   # present on the page
        bad = [t for t in _all_text(at) if BAD_UNITS.search(t)]
        assert not bad, f"{page}: {bad[:5]}"
        seen += _all_text(at)
    joined = "\n".join(seen)
    assert "W/mm²" in joined and "N·m" in joined and "mm²" in joined
    assert logic.pretty_units("3 N m, 4 Nm, 5 N*m*s, 0.7 W/mm^2, 6 kg m^2, 7 N m s") == \
        "3 N·m, 4 N·m, 5 N·m·s, 0.7 W/mm², 6 kg·m², 7 N·m·s"
    for name in logic.SWEEP_OUTPUTS:
        assert not BAD_UNITS.search(logic.output_label(name)), name
    from matplotlib.figure import Figure      # figures drawn by the library get the same spelling

    fig = Figure()
    ax = fig.add_subplot()
    ax.set_xlabel("J [kg m^2]")
    ax.set_ylabel("tau [N m]")
    ax.text(0, 0, "D = 0.026 N m s")
    logic._pretty_figure(fig)
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.texts[0].get_text()) == \
        ("J [kg·m²]", "tau [N·m]", "D = 0.026 N·m·s")


# --------------------------------------------------------------------------- scenario JSON round trip

def _download(at):
    """The Scenario JSON the page offers (the download button's payload, built by the same function)."""
    out = logic.run_shift(at.session_state["ps"], at.session_state["values"])
    return logic.scenario_json(out, at.session_state["ps_text"]).encode("utf-8")


def test_a_downloaded_scenario_restores_the_page():
    at = app()
    at.selectbox(key="in_shift_to").set_value(3).run()
    at.selectbox(key="in_shift_from").set_value(2).run()
    at.slider(key="in_fork_force_n").set_value(2200.0).run()
    at.slider(key="in_engine_rpm").set_value(7000.0).run()
    at.number_input(key="in_cone_angle").set_value(7.5).run()
    shown = metric(at, "Sync time")
    data = _download(at)
    fresh = app()
    assert metric(fresh, "Sync time") == "33.649"
    fresh.file_uploader(key="scenario_file").set_value(("shift_2-3.json", data, "application/json")).run()
    assert not fresh.exception
    assert "Scenario 'shift_2-3.json' restored" in " ".join(texts(fresh, "success"))
    assert metric(fresh, "Sync time") == shown
    assert fresh.selectbox(key="in_shift_from").value == 2 and fresh.selectbox(key="in_shift_to").value == 3
    assert fresh.slider(key="in_fork_force_n").value == 2200.0 and fresh.slider(key="in_engine_rpm").value == 7000.0
    assert fresh.number_input(key="in_cone_angle").value == 7.5
    assert fresh.slider(key="in_fork_force_n").proto.set_value       # the fields move, not only the numbers
    p = synchrosim.load_params().replace(synchronizer={"cone_angle": 7.5 * 3.141592653589793 / 180})
    r = synchrosim.simulate_shift(2, 3, engine_rpm=7000, delta_rpm=500, fork_force_n=2200, params=p, traces=False)
    assert shown == ms(r)


def test_a_scenario_of_an_uploaded_set_restores_the_set():
    good = b'base = "antonini2016"\n[synchronizer]\nn_cones = 2\ncone_diameter = "95 mm"\n'
    at = app("check")
    at.file_uploader(key="param_file").set_value(("my_car.toml", good, "application/toml")).run()
    visit(at, "shift")
    data = _download(at)
    assert json.loads(data)["parameter_file"]["name"] == "my_car.toml"
    fresh = app()
    fresh.file_uploader(key="scenario_file").set_value(("s.json", data, "application/json")).run()
    assert fresh.session_state["ps"].name == "my_car"
    assert fresh.slider(key="in_n_cones").value == 2
    r = synchrosim.simulate_shift(params=logic.load_uploaded_params("my_car.toml", good), traces=False)
    assert metric(fresh, "Sync time") == ms(r)


@pytest.mark.parametrize("name, data, message", [
    ("s.json", b"{not json", "is not valid JSON"),
    ("s.json", b'{"a": 1}', "is not a synchrosim scenario"),
    ("s.txt", b"{}", "is not a scenario file"),
    ("s.json", b'{"synchrosim_scenario": 1, "parameter_set": "antonini2016", "inputs": {"fork_force_n": "x"}}',
     "fork_force_n = 'x' is not a number"),
    ("s.json", b'{"synchrosim_scenario": 1, "parameter_set": "antonini2016", "inputs": {"shift_to": 9}}',
     "shift_to = 9 is not a gear"),
])
def test_a_bad_scenario_file_says_why(name, data, message):
    at = app()
    at.file_uploader(key="scenario_file").set_value((name, data, "application/json")).run()
    assert not at.exception
    assert any(message in e for e in texts(at, "error")), texts(at, "error")
    assert metric(at, "Sync time") == "33.649"                   # the page is unchanged


# --------------------------------------------------------------------------- fork force rise time

def test_the_rise_time_slider_reaches_the_batched_solver_and_is_described():
    """A 10 ms rise shows simulate_shift(..., force_rise_ms=10)'s t_sync (not the step's), and the page and its
    Scenario JSON say how the force rose; the plot's force trace is the library's ramp, F t / t_rise."""
    at = app()
    step = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, traces=False)
    assert metric(at, "Sync time") == ms(step) == "33.649"
    assert "Fork force: step to 1500 N, held" in " ".join(texts(at, "caption"))
    at.slider(key="in_force_rise_ms").set_value(10.0).run()
    assert not at.exception
    ramp = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, force_rise_ms=10)
    assert ramp.solver == "batched"
    assert metric(at, "Sync time") == ms(ramp) != ms(step)
    assert ramp.t_sync > step.t_sync              # less impulse in the first 10 ms: a later sync
    shown = " ".join(texts(at, "caption"))
    assert "Fork force: ramp from 0 to 1500 N in 10 ms, then held" in shown
    assert "reached in 10 ms" in shown            # the page caption names the rise too
    doc = json.loads(_download(at))
    assert doc["inputs"]["force_rise_ms"] == 10.0
    assert doc["result"]["force_profile"] == {"kind": "ramp", "fork_force_n": 1500.0, "force_rise_ms": 10.0,
                                              "description": "ramp from 0 to 1500 N in 10 ms, then held"}
    assert doc["result"]["t_sync_s"] == pytest.approx(ramp.t_sync, rel=1e-12)
    t_ms, force = logic.shift_force_trace(ramp)
    import numpy as np

    assert np.interp(5.0, t_ms, force) == pytest.approx(750.0, rel=1e-6)    # F t / t_rise at half the rise
    assert max(force) == 1500.0 and force[-1] == 1500.0
    assert logic.shift_force_trace(synchrosim.simulate_shift(1, 2))[1][:2] == [0.0, 1500.0]   # a step: a jump
    assert logic.shift_figure_png(ramp)[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_sweep_over_the_rise_time_runs_like_the_library():
    at = app("sweep")
    at.checkbox(key="sw_two").uncheck().run()
    at.selectbox(key="sw_dim1").set_value("force_rise_ms").run()
    assert at.number_input(key="sw1_force_rise_ms_start").label == "Start [ms]"
    at.number_input(key="sw1_force_rise_ms_count").set_value(5).run()
    at.button(key="sw_run").click().run()
    assert not at.exception and not at.error
    assert any(c.value.startswith("5 points: 5 synced") for c in at.caption), [c.value for c in at.caption]
    assert len(at.get("image")) == 1
    frame = at.dataframe[0].value
    rises = [0.0, 10.0, 20.0, 30.0, 40.0]
    ds = synchrosim.sweep({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000, "delta_rpm": 500,
                           "fork_force_n": 1500, "mu_cone": 0.1, "cone_diameter_mm": 84.1, "n_cones": 3},
                          {"force_rise_ms": rises})
    t = frame["t_sync_s"].to_numpy()
    assert t == pytest.approx(synchrosim.sweep_to_frame(ds)["t_sync_s"].to_numpy(), rel=1e-12)
    for rise, t_sync in zip(rises, t):                   # each point as one shift of the Shift page
        r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, force_rise_ms=rise,
                                      traces=False)
        assert t_sync == pytest.approx(r.t_sync, rel=1e-9)
    assert all(b > a for a, b in zip(t, t[1:]))           # a slower rise, a later sync


# --------------------------------------------------------------------------- fork force table

TABLE = {"time_s": [0.0, 0.005, 0.02], "force_n": [0.0, 1000.0, 2000.0]}
TABLE_CSV = b"time_s,force_n\n0,0\n0.005,1000\n0.02,2000\n"


def table_uploader(at):
    found = [u for u in at.get("file_uploader") if u.label == "Fork force table (CSV: time_s, force_n)"]
    assert len(found) == 1, [u.label for u in at.get("file_uploader")]
    return found[0]


def upload_table(at, name, data):
    table_uploader(at).set_value((name, data, "text/csv")).run()
    assert not at.exception, [e.value for e in at.exception]
    return at


def test_an_uploaded_force_table_is_solved_like_simulate_shift():
    """The page's t_sync is simulate_shift(fork_force_n=table)'s; the sliders are disabled, the page, the profile
    caption, the plot's force trace and the Scenario JSON show the table; 'Use a constant force' goes back."""
    at = app()
    assert metric(at, "Sync time") == "33.649"
    upload_table(at, "ramp.csv", TABLE_CSV)
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=TABLE)
    assert r.t_sync != synchrosim.simulate_shift(1, 2, traces=False).t_sync
    assert metric(at, "Sync time") == ms(r) == "33.106"
    assert at.slider(key="in_fork_force_n").disabled and at.slider(key="in_force_rise_ms").disabled
    assert any("Force table **ramp.csv** in use" in i and "sliders do not apply" in i for i in texts(at, "info"))
    shown = " ".join(texts(at, "caption"))
    assert f"Fork force: {r.force_profile['description']}" in shown and "force table ramp.csv" in shown
    assert "table of 3 point(s) over 0-20 ms, 0-2000 N" in shown
    assert "Design checks at the force the table holds, 2000 N" in shown
    table = logic.load_uploaded_force_table("ramp.csv", TABLE_CSV)
    out = logic.run_shift(at.session_state["ps"], at.session_state["values"], force_table=table)
    t_ms, force = logic.shift_force_trace(out.result)
    import numpy as np

    assert 5.0 in t_ms and np.interp(5.0, t_ms, force) == 1000.0        # the table's corner, drawn exactly
    assert np.interp(12.5, t_ms, force) == pytest.approx(1500.0)         # linear between its points
    doc = json.loads(logic.scenario_json(out))
    assert doc["force_table"] == {"name": "ramp.csv", **TABLE}
    assert doc["result"]["force_profile"]["kind"] == "table"
    assert doc["result"]["t_sync_s"] == pytest.approx(r.t_sync, rel=1e-12)
    csv = [b for b in at.get("download_button") if b.proto.label == "Scenario CSV"]
    assert csv and csv[0].proto.disabled                  # a batch row cannot carry the table
    visit(at, "sweep")
    assert any("force table (ramp.csv) is not used here" in i for i in texts(at, "info")), texts(at, "info")
    visit(at, "shift")
    assert metric(at, "Sync time") == "33.106"            # the table is still in use after a page visit
    at.button(key="force_table_off").click().run()
    assert metric(at, "Sync time") == "33.649" and not at.slider(key="in_fork_force_n").disabled
    assert table_uploader(at).value is None                              # the uploader is emptied too


@pytest.mark.parametrize("name, data, message", [
    ("f.csv", b"time,force\n0,0\n", "force table 'f.csv' lacks column(s) time_s, force_n; it has: time, force"),
    ("f.csv", b"time_s,force_n\n0,0\n0.01,1500,3\n", "force table 'f.csv', line 3: 3 field(s), but the header"),
    ("f.csv", b"time_s,force_n\n0,0\n0.01,15\xe900\n", "force table 'f.csv' is not UTF-8 text"),
    ("f.csv", b"time_s,force_n\n0,0\n0.01,150000\n",
     "force table 'f.csv': force 150000 N at t = 0.01 s is outside the allowed range [0, 100000] N"),
    ("f.csv", b"time_s,force_n\n0,0\n0,1500\n", "times_s must be strictly increasing"),
    ("f.csv", b"time_s,force_n\n0,lots\n", "line 2: force_n = 'lots' is not a finite number [N]"),
    ("f.csv", b"time_s,force_n,note\n0,0,a\n", "has column(s) note besides time_s and force_n"),
    ("f.txt", TABLE_CSV, "'f.txt' is not a force table"),
])
def test_a_bad_force_table_shows_its_message(name, data, message):
    """Refused with the library's message shown on the page (an error element, not a tooltip); the force stays."""
    at = app()
    upload_table(at, name, data)
    errors = texts(at, "error")
    assert any(message in e for e in errors), errors
    assert not any("codec" in e or "Traceback" in e for e in errors)
    assert metric(at, "Sync time") == "33.649"                  # the constant force is still in use
    assert not at.slider(key="in_fork_force_n").disabled
    with pytest.raises(synchrosim.errors.InputError, match=re.escape(message)):
        logic.load_uploaded_force_table(name, data)
    upload_table(at, "ramp.csv", TABLE_CSV)                     # a bad file after a good one keeps the good one
    upload_table(at, name, data)
    assert any("The force table 'ramp.csv' is still in use" in e for e in texts(at, "error"))
    assert metric(at, "Sync time") == "33.106"


def test_a_scenario_with_a_force_table_restores_the_table():
    at = app()
    upload_table(at, "ramp.csv", TABLE_CSV)
    shown = metric(at, "Sync time")
    out = logic.run_shift(at.session_state["ps"], at.session_state["values"],
                          force_table=at.session_state["force_table"])
    data = logic.scenario_json(out).encode("utf-8")
    fresh = app()
    fresh.file_uploader(key="scenario_file").set_value(("s.json", data, "application/json")).run()
    assert not fresh.exception
    assert "fork force from its table 'ramp.csv'" in " ".join(texts(fresh, "success"))
    assert metric(fresh, "Sync time") == shown == "33.106"
    assert fresh.slider(key="in_fork_force_n").disabled
    # a scenario without a table goes back to the constant force
    plain_doc = json.loads(data)
    del plain_doc["force_table"]
    fresh.file_uploader(key="scenario_file").set_value(("p.json", json.dumps(plain_doc).encode(),
                                                         "application/json")).run()
    assert metric(fresh, "Sync time") == "33.649" and not fresh.slider(key="in_fork_force_n").disabled
    bad = json.loads(data)
    bad["force_table"]["force_n"][-1] = 2.0e5
    fresh.file_uploader(key="scenario_file").set_value(("b.json", json.dumps(bad).encode(), "application/json")).run()
    assert any("scenario file 'b.json': force table 'ramp.csv': force 200000 N" in e for e in texts(fresh, "error"))
