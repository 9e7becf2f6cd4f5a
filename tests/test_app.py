"""The explorer's logic through streamlit.testing.v1.AppTest: change an input, check what is shown.

Every expected number is computed here with the library's own functions;
the page must show the same. The pure helpers of synchrosim.app.logic are
tested directly (uploads, downloads, sweep bounds, the serve command).
"""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys

import pytest

pytest.importorskip("streamlit")

from streamlit.testing.v1 import AppTest  # noqa: E402

import synchrosim  # noqa: E402
from synchrosim.app import logic  # noqa: E402
from synchrosim.errors import InputError, ParameterError  # noqa: E402

TIMEOUT = 60


def app(page="shift"):
    at = AppTest.from_string(f"from synchrosim.app.ui import main\nmain({page!r})", default_timeout=TIMEOUT)
    at.run()
    assert not at.exception, [e.value for e in at.exception]
    return at


def metric(at, start):
    found = [m.value for m in at.metric if m.label.startswith(start)]
    assert found, f"no metric '{start}': {[m.label for m in at.metric]}"
    return found[0]


def ms(result):
    return f"{result.t_sync * 1e3:.3f}"


def plain(text):
    """Markdown source as shown: the page escapes the special characters of file names and messages."""
    return re.sub(r"\\(.)", r"\1", text)


def markdown_text(at):
    return plain("\n".join(m.value for m in at.markdown))


# --------------------------------------------------------------------------- Shift page

def test_shift_page_shows_the_thesis_case():
    at = app()
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, traces=False)
    assert metric(at, "Sync time") == ms(r) == "33.649"
    assert metric(at, "Specific power") == f"{r.energies.specific_power:.3f}" == "0.700"
    assert metric(at, "Energy dissipated") == f"{r.energies.energy_dissipated:.1f}"
    assert metric(at, "Cone friction") == f"{r.energies.cone_friction_energy:.1f}"
    assert metric(at, "Fork loss") == f"{r.energies.fork_loss_energy:.1f}"
    assert "Synchronized" in markdown_text(at)
    assert len(at.get("image")) == 1
    assert {b.label for b in at.get("download_button")} == {"Scenario JSON", "Scenario CSV", "Speed traces CSV"}


@pytest.mark.parametrize("force", [800.0, 2000.0, 4000.0])
def test_force_change_updates_t_sync_to_the_library_value(force):
    at = app()
    at.slider(key="in_fork_force_n").set_value(force).run()
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=force, traces=False)
    assert metric(at, "Sync time") == ms(r)
    assert metric(at, "Specific power") == f"{r.energies.specific_power:.3f}"
    # more force, shorter shift
    assert (float(metric(at, "Sync time")) < 33.649) == (force > 1500)


def test_every_main_input_reaches_the_library():
    at = app()
    at.slider(key="in_delta_rpm").set_value(300.0).run()
    at.slider(key="in_cone_diameter").set_value(95.0).run()
    at.slider(key="in_n_cones").set_value(2).run()
    at.slider(key="in_mu_cone").set_value(0.08).run()
    at.slider(key="in_engine_rpm").set_value(8000.0).run()
    at.selectbox(key="in_shift_to").set_value(3).run()
    at.selectbox(key="in_shift_from").set_value(2).run()
    r = synchrosim.simulate_shift(2, 3, engine_rpm=8000, delta_rpm=300, fork_force_n=1500, mu_cone=0.08,
                                  cone_diameter_mm=95, n_cones=2, traces=False)
    assert metric(at, "Sync time") == ms(r)
    assert metric(at, "Engine speed at end") == f"{r.engine_rpm_end:.0f}"


def test_other_synchronizer_parameters_go_through_the_parameter_set():
    at = app()
    at.expander  # the extra inputs are inside an expander, still widgets
    at.number_input(key="in_cone_angle").set_value(8.0).run()
    at.number_input(key="in_friction_area").set_value(6000.0).run()
    base = synchrosim.load_params()
    p = base.replace(synchronizer={"cone_angle": 8.0 * 3.141592653589793 / 180, "friction_area": 6000e-6})
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, params=p, traces=False)
    assert metric(at, "Sync time") == ms(r)
    assert metric(at, "Specific power") == f"{r.energies.specific_power:.3f}"


def test_check_strip_follows_the_force():
    at = app()
    text = markdown_text(at)
    assert "FAIL · Engagement" in text and "WARN · Spec. power" in text and "PASS · Self-locking" in text
    at.slider(key="in_fork_force_n").set_value(4000.0).run()
    text = markdown_text(at)
    checks = synchrosim.design_checks(fork_force_n=4000, delta_rpm=500, shifts=[(1, 2)])
    for c in checks:
        assert f"{c.status} · {logic.CHECK_SHORT[c.name]}" in text
    assert "PASS · Engagement" in text        # above the Eq. 7 minimum of about 3.4 kN


def test_check_strip_uses_the_shown_shift_speed():
    """The specific-power check reads the same value as the metric, at the page's engine speed."""
    at = app()
    at.slider(key="in_engine_rpm").set_value(6000.0).run()
    values = logic.input_defaults(synchrosim.load_params())
    values["engine_rpm"] = 6000.0
    out = logic.run_shift(synchrosim.load_params(), values)
    sp = [c for c in out.checks if c.name == "specific_power"][0]
    assert sp.value == pytest.approx(out.result.energies.specific_power, rel=1e-12)
    assert metric(at, "Specific power") == f"{sp.value:.3f}"


def test_invalid_shift_shows_the_library_message():
    at = app()
    at.selectbox(key="in_shift_to").set_value(1).run()
    assert not at.exception
    assert at.error and "shift_from = shift_to = 1" in plain(at.error[0].value)
    assert not at.metric


def test_not_synchronizing_shift_has_no_t_sync():
    at = app()
    at.selectbox(key="in_shift_from").set_value(3).run()
    at.selectbox(key="in_shift_to").set_value(2).run()
    at.slider(key="in_engine_rpm").set_value(2000.0).run()
    at.slider(key="in_delta_rpm").set_value(100.0).run()
    at.slider(key="in_fork_force_n").set_value(0.0).run()
    r = synchrosim.simulate_shift(3, 2, engine_rpm=2000, delta_rpm=100, fork_force_n=0, traces=False)
    assert r.status == "never_synchronizes"
    assert metric(at, "Sync time") == "—"
    text = markdown_text(at)
    assert "Never synchronizes" in text and r.reason in text
    assert "FAIL · Spec. power" in text


def test_downshift():
    at = app()
    at.selectbox(key="in_shift_from").set_value(3).run()
    at.selectbox(key="in_shift_to").set_value(2).run()
    at.slider(key="in_engine_rpm").set_value(2000.0).run()
    at.slider(key="in_delta_rpm").set_value(100.0).run()
    r = synchrosim.simulate_shift(3, 2, engine_rpm=2000, delta_rpm=100, fork_force_n=1500, traces=False)
    assert metric(at, "Sync time") == ms(r)
    assert "downshift 3→2" in plain(at.caption[0].value)


def test_reset_button_restores_the_parameter_set():
    at = app()
    at.slider(key="in_fork_force_n").set_value(2500.0).run()
    assert metric(at, "Sync time") != "33.649"
    at.button(key="reset_inputs").click().run()
    assert metric(at, "Sync time") == "33.649"
    assert at.slider(key="in_fork_force_n").value == 1500.0


def test_inputs_have_units():
    at = app()
    labels = [w.label for kind in ("slider", "number_input", "selectbox") for w in getattr(at, kind)]
    # every input, and the choices of the friction law and of the speed control (names, the inputs without a
    # unit)
    choices = ("Friction law", "Speed control before the synchronizer")
    assert len(labels) == len(logic.ALL_INPUTS) + 2 and all(labels.count(c) == 1 for c in choices)
    for label in labels:
        assert label in choices or label.endswith("]") and "[" in label, label
    for m in at.metric:
        assert "[" in m.label and m.label.endswith("]"), m.label
    for law in ("stribeck", "log_speed", "fitted"):        # each law's coefficients, and its results
        at.selectbox(key="in_friction_law").set_value(law).run()
        coefficients = [w.label for w in at.number_input if w.key.startswith("in_law_")]
        assert len(coefficients) == len(synchrosim.params.friction_laws.BUILTIN_LAWS[law]), law
        for label in coefficients:
            assert label.endswith("]") and "[" in label, label
        for m in at.metric:
            assert "[" in m.label and m.label.endswith("]"), m.label
    at.selectbox(key="in_friction_law").set_value("constant").run()
    at.selectbox(key="in_assist").set_value("motor").run()        # the speed control's numbers and results
    numbers = [w.label for w in at.number_input if w.key.startswith("in_assist_")]
    assert numbers == ["Source torque limit [N·m]", "Handover residual [rpm]"]
    for m in at.metric:
        assert "[" in m.label and m.label.endswith("]"), m.label


# --------------------------------------------------------------------------- downloads

def test_scenario_downloads_round_trip_through_the_library():
    ps = synchrosim.load_params()
    values = logic.input_defaults(ps)
    values["fork_force_n"] = 1800.0
    out = logic.run_shift(ps, values)
    doc = json.loads(logic.scenario_json(out))
    assert doc["inputs"]["fork_force_n"] == 1800.0 and doc["inputs"]["cone_diameter_mm"] == 84.1
    assert doc["result"]["t_sync_s"] == out.result.t_sync
    assert {c["name"] for c in doc["checks"]} >= {"self_locking", "specific_power"}
    import pandas as pd

    row = pd.read_csv(io.StringIO(logic.scenario_csv(out)))
    again = synchrosim.solve_batch(row[list(synchrosim.api.INPUT_COLUMNS)])
    assert again["t_sync_s"].iloc[0] == pytest.approx(out.result.t_sync, rel=1e-12)
    traces = pd.read_csv(io.StringIO(logic.traces_csv(out.result)))
    assert list(traces.columns) == ["time_s", "omega_gear_rad_s", "omega_hub_rad_s", "fork_force_n"]


# --------------------------------------------------------------------------- Sweep page

def test_sweep_page_runs_a_sweep_like_the_library():
    at = app("sweep")
    assert any(c.value.startswith("336 points: 336 synced") for c in at.caption)   # the default, at once
    at.number_input(key="sw1_fork_force_n_count").set_value(4).run()
    at.number_input(key="sw2_delta_rpm_count").set_value(3).run()
    at.button(key="sw_run").click().run()
    assert not at.exception
    assert any(c.value.startswith("12 points: 12 synced") for c in at.caption)
    assert len(at.get("image")) == 1
    ds = synchrosim.sweep({"shift_from": 1, "shift_to": 2, "engine_rpm": 9000, "mu_cone": 0.1,
                           "cone_diameter_mm": 84.1, "n_cones": 3},
                          {"fork_force_n": [250, 1500, 2750, 4000], "delta_rpm": [0, 500, 1000]})
    frame = at.dataframe[0].value
    assert len(frame) == 12
    assert frame["t_sync_s"].to_numpy() == pytest.approx(synchrosim.sweep_to_frame(ds)["t_sync_s"].to_numpy(),
                                                         rel=1e-12)


def test_sweep_bound_is_clear():
    at = app("sweep")
    at.number_input(key="sw1_fork_force_n_count").set_value(1000).run()
    at.number_input(key="sw2_delta_rpm_count").set_value(1000).run()
    assert at.error and "1,000,000 points requested" in plain(at.error[0].value)
    assert "at most 20,000" in plain(at.error[0].value)
    assert at.button(key="sw_run").disabled
    with pytest.raises(InputError, match="at most 20,000 points"):
        logic.run_sweep(synchrosim.load_params(), {}, [("fork_force_n", 0, 1, 1000), ("delta_rpm", 0, 1, 1000)])


def test_one_dimensional_sweep_of_a_synchronizer_parameter():
    at = app("sweep")
    at.checkbox(key="sw_two").uncheck().run()
    at.selectbox(key="sw_dim1").set_value("cone_angle").run()
    at.number_input(key="sw1_cone_angle_count").set_value(5).run()
    at.selectbox(key="sw_output").set_value("specific_power_w_mm2").run()
    at.button(key="sw_run").click().run()
    assert not at.exception and not at.error
    assert any(c.value.startswith("5 points") for c in at.caption)
    assert "Cone angle [deg]" in logic.sweep_label(logic.sweepable(synchrosim.load_params())["cone_angle"])


def test_sweep_labels_have_units():
    specs = logic.sweepable(synchrosim.load_params())
    for dim in specs.values():
        assert logic.sweep_label(dim).endswith("]")
    for name in logic.SWEEP_OUTPUTS:
        assert logic.output_label(name).endswith("]"), name


# --------------------------------------------------------------------------- Design check page

def test_check_page_matches_synchrosim_check():
    at = app("check")
    checks = synchrosim.design_checks()
    matrix = at.dataframe[0].value
    assert len(matrix) == 12
    for c in checks:
        assert matrix.loc[c.shift, logic.CHECK_LABELS[c.name]] == c.status
    counts = {s: sum(c.status == s for c in checks) for s in ("PASS", "WARN", "FAIL")}
    assert f"{counts['FAIL']} FAIL" in markdown_text(at)
    at.number_input(key="ck_force").set_value(4000.0).run()
    checks = synchrosim.design_checks(fork_force_n=4000)
    matrix = at.dataframe[0].value
    for c in checks:
        assert matrix.loc[c.shift, logic.CHECK_LABELS[c.name]] == c.status


GOOD_FILE = b"""base = "antonini2016"

[synchronizer]
n_cones = 2
cone_diameter = "95 mm"

[scenario]
fork_force = "2000 N"
"""


def test_parameter_upload_is_used_on_every_page():
    at = app("check")
    at.file_uploader(key="param_file").set_value(("my_car.toml", GOOD_FILE, "application/toml")).run()
    assert not at.exception
    assert at.success and "my_car.toml" in plain(at.success[0].value)
    ps = logic.load_uploaded_params("my_car.toml", GOOD_FILE)
    checks = synchrosim.design_checks(ps)
    matrix = at.dataframe[0].value
    for c in checks:
        assert matrix.loc[c.shift, logic.CHECK_LABELS[c.name]] == c.status
    assert "my_car" in plain(at.caption[0].value) and "uploaded file my_car.toml" in plain(at.caption[0].value)
    # the same session's Shift page now starts from the uploaded set
    r = synchrosim.simulate_shift(params=ps, traces=False)
    out = logic.run_shift(at.session_state["ps"], at.session_state["values"])
    assert out.result.t_sync == r.t_sync
    assert at.session_state["values"]["n_cones"] == 2 and at.session_state["values"]["fork_force_n"] == 2000.0


@pytest.mark.parametrize("data, message", [
    (b"base = \"antonini2016\"\n[synchronizer]\nn_cone = 2\n", "did you mean 'n_cones'"),
    (b"base = \"antonini2016\"\n[synchronizer]\ncone_angle = \"95 deg\"\n", "outside the allowed range (0, 90) deg"),
    (b"this is not toml", "is not valid TOML"),
    (b"base = \"/etc/passwd\"\n", "may only start from a built-in set"),
    (b"\xff\xfe\x00", "is not UTF-8 text"),
])
def test_bad_parameter_files_show_their_errors(data, message):
    at = app("check")
    at.file_uploader(key="param_file").set_value(("bad.toml", data, "application/toml")).run()
    assert not at.exception
    assert at.error and message in plain(at.error[0].value) and "bad.toml" in plain(at.error[0].value)
    assert "antonini2016" in plain(at.caption[0].value)     # the set in use did not change
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        logic.load_uploaded_params("bad.toml", data)


def test_parameter_upload_is_bounded():
    big = b"# " + b"x" * logic.MAX_PARAM_UPLOAD_BYTES + b"\n"
    with pytest.raises(ParameterError, match="the explorer accepts at most 1 MB"):
        logic.load_uploaded_params("big.toml", big)


def test_uploaded_error_does_not_name_the_temporary_path():
    with pytest.raises(ParameterError) as e:
        logic.load_uploaded_params("x.toml", b"[vehicle]\nmass = \"-3 kg\"\n")
    assert "synchrosim-upload-" not in str(e.value)


# --------------------------------------------------------------------------- serve command

def test_help_does_not_import_streamlit():
    code = ("import sys; from synchrosim.cli.main import main\n"
            "try:\n    main(['serve', '--help'])\nexcept SystemExit:\n    pass\n"
            "print('streamlit' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().endswith("False")
    assert "--port" in out.stdout and "127.0.0.1" in out.stdout


def test_serve_refuses_a_port_in_use(capsys):
    import socket

    from synchrosim.cli.main import main

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["serve", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert f"port {port} on 127.0.0.1 is in use" in err and "--port" in err


def test_serve_rejects_a_bad_parameter_file(tmp_path, capsys):
    from synchrosim.app import server
    from synchrosim.cli.main import main

    bad = tmp_path / "bad.toml"
    bad.write_text("base = \"antonini2016\"\n[synchronizer]\nmu_con = 0.1\n")
    assert main(["serve", "--port", str(server.free_port()), "--params", str(bad)]) == 2
    assert "did you mean 'mu_cone'" in capsys.readouterr().err


def test_server_command_is_local_and_quiet():
    from synchrosim.app import server

    cmd = server.streamlit_command(8601)
    opts = dict(zip(cmd[5::2], cmd[6::2]))
    assert opts["--server.address"] == "127.0.0.1" and opts["--server.port"] == "8601"
    assert opts["--server.headless"] == "true" and opts["--browser.gatherUsageStats"] == "false"


# --------------------------------------------------------------------------- Rig page

def _ident_table_matches(frame, ident):
    for (name, _, _, _), (_, row) in zip(logic.RIG_PARAMETERS, frame.iterrows()):
        assert row["estimate"] == pytest.approx(getattr(ident, name), rel=1e-12)
        assert row["± 95 %"] == pytest.approx(getattr(ident, name + "_ci95"), rel=1e-12)
        lo, hi = ident.interval(name)
        assert row["95 % low"] == pytest.approx(lo, rel=1e-12) and row["95 % high"] == pytest.approx(hi, rel=1e-12)


def test_rig_page_identifies_a_synthetic_record():
    rig = _RigAPI

    at = app("rig")
    assert at.warning and "SYNTHETIC" in plain(at.warning[0].value)
    ident = rig.identify(rig.synth_pull("low", seed=1))
    _ident_table_matches(at.dataframe[0].value, ident)
    assert metric(at, "Residual RMS") == f"{ident.residual_rms:.3g}"
    assert at.dataframe[0].value["inside 95 %"].all()     # the truth is known for a synthetic record
    assert len(at.get("image")) == 1
    at.selectbox(key="rig_config").set_value("high").run()
    ident = rig.identify(rig.synth_pull("high", seed=1))
    _ident_table_matches(at.dataframe[0].value, ident)


@pytest.mark.parametrize("fmt", ["mat", "csv"])
def test_rig_page_identifies_an_uploaded_record(fmt, tmp_path):
    rig = _RigAPI

    path = tmp_path / f"run.{fmt}"
    rig.write_record(rig.synth_pull("high", seed=4), path)
    at = app("rig")
    at.radio(key="rig_source").set_value("Upload a record").run()
    assert at.info and "Upload a rig record" in plain(at.info[0].value)
    at.file_uploader(key="rig_file").set_value((path.name, path.read_bytes(), "application/octet-stream")).run()
    assert not at.exception and not at.error
    ident = rig.identify(rig.load_record(path))
    _ident_table_matches(at.dataframe[0].value, ident)
    assert f"run.{fmt} [SYNTHETIC]" in markdown_text(at)


def test_rig_page_geometry_applies_to_mat_records(tmp_path):
    rig = _RigAPI

    path = tmp_path / "run.mat"
    rig.write_record(rig.synth_pull("low", seed=2), path)
    at = app("rig")
    at.radio(key="rig_source").set_value("Upload a record").run()
    at.file_uploader(key="rig_file").set_value((path.name, path.read_bytes(), "application/octet-stream")).run()
    at.number_input(key="rig_dia").set_value(150.0).run()
    ident = rig.identify(rig.load_record(path, spindle_diameter=0.150))
    _ident_table_matches(at.dataframe[0].value, ident)


@pytest.mark.parametrize("name, data, message", [
    ("run.csv", b"time_s,force_n\n0,1\n", "lacks column(s) omega_rad_s"),
    ("run.mat", b"not a mat file at all", "is not a readable MAT file"),
    ("run.csv", b"", "is empty"),
])
def test_bad_rig_records_show_their_errors(name, data, message):
    at = app("rig")
    at.radio(key="rig_source").set_value("Upload a record").run()
    at.file_uploader(key="rig_file").set_value((name, data, "application/octet-stream")).run()
    assert not at.exception
    assert at.error and message in plain(at.error[0].value)
    assert "synchrosim-upload-" not in plain(at.error[0].value)
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)").replace(".", r"\.")):
        logic.load_uploaded_record(name, data)


def test_rig_upload_file_type_is_checked():
    # the uploader itself refuses other types; the logic checks again
    with pytest.raises(InputError, match="unknown file type '.txt'"):
        logic.load_uploaded_record("run.txt", b"1,2,3")


def test_rig_upload_is_bounded():
    with pytest.raises(InputError, match="at most 8 MB"):
        logic.load_uploaded_record("big.csv", b"0" * (logic.MAX_RECORD_UPLOAD_BYTES + 1))


class _RigAPI:
    """The rig functions from their modules (imported from their modules)."""

    from synchrosim.rig.identification import identify
    from synchrosim.rig.records import load_record, write_record
    from synchrosim.rig.synthetic import synth_pull

    identify = staticmethod(identify)
    load_record = staticmethod(load_record)
    write_record = staticmethod(write_record)
    synth_pull = staticmethod(synth_pull)


def test_file_names_and_messages_are_shown_literally():
    """A file name or key written as Markdown (a link, a colour directive) is not rendered as one."""
    at = app("check")
    name = "[see](http://example.invalid) :red[x].toml"
    at.file_uploader(key="param_file").set_value((name, b"base = \"antonini2016\"\n[vehicle]\n\"**bold**\" = 1\n",
                                                  "application/toml")).run()
    raw = at.error[0].value
    assert "\\[see\\]\\(http\\:" in raw and "\\:red\\[x\\]" in raw and "\\*\\*bold\\*\\*" in raw
    assert "unknown key 'vehicle.**bold**'" in plain(raw)


# --------------------------------------------------------------------------- Engagement page

def _engagement_at(angle=0.0, **kw):
    from synchrosim.engagement import simulate_engagement

    args = dict(engine_rpm=9000, delta_rpm=500, fork_force_n=1500, dog_angle_deg=angle)
    args.update(kw)
    return simulate_engagement(1, 2, traces=True, **args)


def test_engagement_summary_of_the_thesis_shift():
    """The thesis's Fig. 5-4 shift (1->2, 9000 rpm, 500 rpm deficit, 1500 N) engages; the phases are in order
    and contiguous; the speeds meet near the Shift page's t_sync (33.649 ms, Fig. 5-4: about 34 ms) plus the
    travel to the ring; every number is the library's."""
    ps = synchrosim.load_params()
    out = logic.engagement_summary(ps, logic.input_defaults(ps), 0.0)
    assert out["error"] is None and out["status"] == "engaged" and out["colour"] == "green"
    names = [p["phase"] for p in out["phases"]]
    assert names[:3] == ["travel", "blocking", "unblocking"] and names[-1] == "engaging"
    assert "dog engagement" in names
    for a, b in zip(out["phases"], out["phases"][1:]):
        assert b["start [ms]"] == a["end [ms]"] and a["start [ms]"] <= a["end [ms]"]
    r = _engagement_at(0.0)
    shift = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, traces=False)
    assert abs(r.t_sync_s - shift.t_sync) < 1e-3
    assert r.t_engaged_s > r.t_sync_s
    shown = dict((m[0], m[1]) for m in out["metrics"])
    assert shown == {"Sync time t_sync [s]": f"{r.t_sync_s:.5f}", "Engaged at t_engaged [s]": f"{r.t_engaged_s:.5f}",
                     "First bump [N]": f"{r.first_bump_n:.1f}", "Second bump [N]": f"{r.second_bump_n:.1f}",
                     "Dog impulse [N·s]": f"{r.dog_impulse_n_s:.3g}",
                     "Residual slip [rpm]": f"{r.residual_slip_rpm:.1f}"}
    assert [p["end [ms]"] for p in out["phases"]] == [p["t_end_s"] * 1e3 for p in r.phases]
    doc = json.loads(out["json"])
    assert doc["parameter_set"] == "antonini2016"
    assert doc["status"] == "engaged" and doc["t_engaged_s"] == r.t_engaged_s
    assert [p["name"] for p in doc["phases"]] == [p["name"] for p in r.phases]
    force, travel = logic.engagement_pngs(out["result"])
    assert force[:8] == b"\x89PNG\r\n\x1a\n" and travel[:8] == b"\x89PNG\r\n\x1a\n"


def test_engagement_summary_says_why_it_cannot_run():
    ps = synchrosim.load_params()
    v = {**logic.input_defaults(ps), "shift_to": 1}
    out = logic.engagement_summary(ps, v, 0.0)
    assert out["error"] == "shift_from = shift_to = 1: a shift needs two different gears in [1, 7]"
    out = logic.engagement_summary(ps, logic.input_defaults(ps), 400.0)
    assert out["error"].startswith("dog_angle_deg = 400") and out["error"].endswith(
        "deg is outside the allowed range [-360, 360] deg")
    assert logic.engagement_monte_carlo_summary(ps, logic.input_defaults(ps), 0)["error"].startswith(
        "samples = 0: allowed range [1, 2000]")


def test_engagement_monte_carlo_summary_is_the_librarys():
    from synchrosim.engagement import engagement_monte_carlo

    ps = synchrosim.load_params()
    out = logic.engagement_monte_carlo_summary(ps, logic.input_defaults(ps), 12, seed=3)
    mc = engagement_monte_carlo(1, 2, samples=12, seed=3, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
    assert out["error"] is None and out["mc"]["statuses"] == mc["statuses"]
    assert [row["percentile [%]"] for row in out["table"]] == [0, 5, 50, 95, 100]
    for row in out["table"]:
        q = str(row["percentile [%]"])
        assert row["t_engaged [ms]"] == pytest.approx(mc["t_engaged_s"][q] * 1e3, rel=1e-12)
        assert row["dog impulse [N·s]"] == pytest.approx(mc["dog_impulse_n_s"][q], rel=1e-12, abs=1e-12)
    assert logic.monte_carlo_png(out["mc"])[:4] == b"\x89PNG"


def test_engagement_page_shows_the_library_values():
    at = app("engagement")
    r = _engagement_at(0.0)
    assert metric(at, "Sync time t_sync") == f"{r.t_sync_s:.5f}"
    assert metric(at, "Engaged at t_engaged") == f"{r.t_engaged_s:.5f}"
    assert metric(at, "Dog impulse [N·s]") == f"{r.dog_impulse_n_s:.3g}"
    assert "Engaged" in markdown_text(at) and "`engaged`" in markdown_text(at)
    assert list(at.table[0].value["phase"])[:2] == ["travel", "blocking"]
    assert len(at.get("image")) == 2
    assert "Engagement JSON" in {b.label for b in at.get("download_button")}
    # another dog angle reaches the library
    at.number_input(key="eg_dog_angle").set_value(3.0).run()
    r3 = _engagement_at(3.0)
    assert f"{r3.t_engaged_s:.5f}" != f"{r.t_engaged_s:.5f}"
    assert metric(at, "Engaged at t_engaged") == f"{r3.t_engaged_s:.5f}"
    # a value outside [-360, 360] deg is not applied, and the page says so
    at.number_input(key="eg_dog_angle").set_value(400.0).run()
    assert at.number_input(key="eg_dog_angle").value == 3.0
    assert any("Dog angle at start [deg] = 400 was not applied" in plain(e.value) for e in at.error)
    assert metric(at, "Engaged at t_engaged") == f"{r3.t_engaged_s:.5f}"
    # the sidebar's scenario is the Shift page's: the force reaches the engagement
    at.slider(key="in_fork_force_n").set_value(2000.0).run()
    r2 = _engagement_at(3.0, fork_force_n=2000)
    assert metric(at, "Engaged at t_engaged") == f"{r2.t_engaged_s:.5f}"


def test_engagement_page_runs_the_monte_carlo():
    from synchrosim.engagement import engagement_monte_carlo

    at = app("engagement")
    assert len(at.table) == 1                       # the Monte Carlo runs on request only
    at.number_input(key="eg_samples").set_value(8).run()
    at.button(key="eg_mc_run").click().run()
    assert not at.exception
    mc = engagement_monte_carlo(1, 2, samples=8, seed=0, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
    table = at.table[1].value
    assert list(table["percentile [%]"]) == [0, 5, 50, 95, 100]
    assert table["t_engaged [ms]"].iloc[2] == pytest.approx(mc["t_engaged_s"]["50"] * 1e3, rel=1e-12)
    assert len(at.get("image")) == 3


# --------------------------------------------------------------------------- friction laws (Shift page)

from synchrosim.params.friction_laws import BUILTIN_LAWS  # noqa: E402

STRIBECK = {"mu_static": 0.13, "stribeck_speed": 0.5}        # SI: [-], [m/s]


def _law_values(law, **coefficients):
    """The Shift page's values of the thesis case (Fig. 5-4) under ``law``; coefficients in display units."""
    ps = synchrosim.load_params()
    return {**logic.input_defaults(ps), "friction_law": law, **{f"law_{k}": v for k, v in coefficients.items()}}


def _library(**kw):
    return synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, **kw)


def test_run_shift_with_a_friction_law_is_simulate_shifts():
    ps = synchrosim.load_params()
    out = logic.run_shift(ps, _law_values("stribeck", **STRIBECK))
    assert out.error is None, out.error
    r = _library(friction_law="stribeck", friction_parameters=STRIBECK)
    assert out.result.t_sync == r.t_sync and out.result.friction == r.friction
    assert out.result.t_sync != _library(traces=False).t_sync     # the law reached the solver (33.649 ms constant)
    assert out.result.stick == r.stick and out.result.mu_trace[-1] == pytest.approx(0.13, abs=1e-4)  # at rest
    # display units to SI: a pressure slope of -0.02 1/MPa is -2e-8 1/Pa; temperatures stay degC
    shown = dict(pressure_slope=-0.02, reference_pressure=3.0, temperature_slope=-0.001, reference_temperature=60.0)
    si = dict(pressure_slope=-0.02e-6, reference_pressure=3.0e6, temperature_slope=-0.001, reference_temperature=60.0)
    out = logic.run_shift(ps, _law_values("fitted", **shown))
    r = _library(friction_law="fitted", friction_parameters=si)
    assert out.error is None and out.result.t_sync == pytest.approx(r.t_sync, rel=1e-12)
    assert out.result.t_sync != _library(traces=False).t_sync
    # the constant law is the thesis's, and overrides a law of the parameter set
    own = ps.replace(friction={"law": "stribeck", "mu_static": 0.13, "stribeck_speed": "0.5 m/s"})
    assert logic.law_defaults(own) == {**logic.law_defaults(ps), "friction_law": "stribeck", "law_mu_static": 0.13,
                                       "law_stribeck_speed": 0.5}
    assert logic.run_shift(own, logic.input_defaults(own)).result.t_sync == pytest.approx(
        _library(friction_law="stribeck", friction_parameters=STRIBECK).t_sync, rel=1e-12)
    values = {**logic.input_defaults(own), "friction_law": "constant"}
    assert f"{logic.run_shift(own, values).result.t_sync * 1e3:.3f}" == "33.649"     # thesis Fig. 5-4


def test_a_refused_coefficient_shows_the_librarys_message():
    out = logic.run_shift(synchrosim.load_params(), _law_values("log_speed", speed_log_slope=3.0))
    assert out.result is None
    assert "friction.speed_log_slope = 3" in out.error and "[-1, 1]" in out.error


def test_mu_frame_is_the_mu_trace_in_ms():
    ps = synchrosim.load_params()
    r = logic.run_shift(ps, _law_values("stribeck", **STRIBECK)).result
    frame = logic.mu_frame(r)
    assert list(frame.columns) == ["time [ms]", "μ [-]"]
    assert frame["time [ms]"].tolist() == pytest.approx((r.time * 1e3).tolist(), rel=1e-15)
    assert frame["μ [-]"].tolist() == r.mu_trace.tolist()
    assert frame["μ [-]"].iloc[0] == pytest.approx(r.to_dict()["mu_cone_start"], rel=1e-15)
    import pandas as pd

    traces = pd.read_csv(io.StringIO(logic.traces_csv(r)))          # the download has mu too
    assert list(traces.columns) == ["time_s", "omega_gear_rad_s", "omega_hub_rad_s", "fork_force_n", "mu_cone"]
    assert traces["mu_cone"].tolist() == pytest.approx(r.mu_trace.tolist(), rel=1e-15)
    assert logic.mu_frame(logic.run_shift(ps, logic.input_defaults(ps)).result) is None    # constant: no trace


def test_scenario_json_carries_the_friction_law():
    ps = synchrosim.load_params()
    out = logic.run_shift(ps, _law_values("stribeck", **STRIBECK))
    doc = json.loads(logic.scenario_json(out))
    assert doc["friction"] == {"law": "stribeck", "mu_static": 0.13, "stribeck_speed_m_s": 0.5}
    assert doc["friction"] == doc["result"]["friction_law"]          # the library's names and units
    sc = logic.scenario_from_json("s.json", json.dumps(doc).encode())
    assert (sc.values["friction_law"], sc.values["law_mu_static"], sc.values["law_stribeck_speed"]) == \
        ("stribeck", 0.13, 0.5)
    again = logic.run_shift(ps, {**logic.input_defaults(ps), **sc.values})
    assert again.result.t_sync == out.result.t_sync
    # the fitted law's coefficients in their display units; mu_static null: mu_cone
    values = _law_values("fitted", pressure_slope=-0.02, reference_pressure=3.0, reference_temperature=60.0)
    doc = json.loads(logic.scenario_json(logic.run_shift(ps, values)))
    assert doc["friction"]["pressure_slope_per_mpa"] == -0.02 and doc["friction"]["reference_temperature_c"] == 60.0
    assert doc["friction"]["mu_static"] is None
    sc = logic.scenario_from_json("s.json", json.dumps(doc).encode())
    assert {k: v for k, v in sc.values.items() if k.startswith("law_") or k == "friction_law"} == \
        {k: values[k] for k in ["friction_law"] + [f"law_{n}" for n in BUILTIN_LAWS["fitted"]]}
    # a file of the constant law, and one from before the laws (the set's law, constant here)
    doc = json.loads(logic.scenario_json(logic.run_shift(ps, logic.input_defaults(ps))))
    assert doc["friction"] == {"law": "constant"}
    assert logic.scenario_from_json("s.json", json.dumps(doc).encode()).values["friction_law"] == "constant"
    del doc["friction"]
    assert "friction_law" not in logic.scenario_from_json("s.json", json.dumps(doc).encode()).values


@pytest.mark.parametrize("friction, message", [
    ({"law": "stribeck", "stribeck_speed_m_s": 0.0}, "friction.stribeck_speed = 0 m/s is outside the allowed range"),
    ({"law": "stribeck", "pressure_slope_per_mpa": 0.1}, "friction pressure_slope_per_mpa is not a coefficient of "
                                                         "the law 'stribeck'"),
    ({"law": "stribeck", "mu_static": "high"}, "friction mu_static = 'high' is not a number"),
    ({"law": "stribek"}, "friction.law = 'stribek' is neither a built-in law"),
    ({"law": "my_laws:mu", "mu_static": 0.1}, "friction law 'my_laws:mu' is not built in"),
    ({"law": ""}, "\"friction\" must hold a \"law\""),
])
def test_a_bad_friction_law_in_a_scenario_file_says_why(friction, message):
    ps = synchrosim.load_params()
    doc = json.loads(logic.scenario_json(logic.run_shift(ps, logic.input_defaults(ps))))
    doc["friction"] = friction
    with pytest.raises(InputError) as e:
        logic.scenario_from_json("s.json", json.dumps(doc).encode())
    assert "scenario file 's.json'" in str(e.value) and message in str(e.value), str(e.value)


def test_shift_page_friction_law():
    at = app()
    assert not [m for m in at.metric if m.label.startswith("μ")]         # the constant law: none
    at.selectbox(key="in_friction_law").set_value("stribeck").run()
    # mu_static shows mu_cone until set: the law is then the constant one, solved as the thesis's
    assert at.number_input(key="in_law_mu_static").value == 0.1
    assert at.number_input(key="in_law_stribeck_speed").label == "Stribeck speed [m/s]"
    assert metric(at, "Sync time") == "33.649"
    assert any("with these coefficients μ is the constant μ_cone" in c.value for c in at.caption)
    at.number_input(key="in_law_mu_static").set_value(0.13).run()
    at.number_input(key="in_law_stribeck_speed").set_value(0.5).run()
    assert not at.exception
    r = _library(friction_law="stribeck", friction_parameters=STRIBECK)
    assert metric(at, "Sync time") == ms(r)
    assert metric(at, "μ at start") == f"{r.mu_trace[0]:.4f}" and metric(at, "μ at end") == f"{r.mu_trace[-1]:.4f}"
    assert metric(at, "Torque to hold at sync") == f"{r.stick['hold_torque_nm']:.1f}"
    assert metric(at, "Static torque at sync") == f"{r.stick['static_torque_nm']:.1f}"
    assert metric(at, "Stick at sync") == ("holds" if r.stick["holds"] else "slips")
    assert "Friction coefficient over the shift" in [e.label for e in at.expander]
    # a coefficient outside its range is not applied, and the page says so
    at.number_input(key="in_law_stribeck_speed").set_value(0.0).run()
    assert at.number_input(key="in_law_stribeck_speed").value == 0.5
    assert any("Stribeck speed [m/s] = 0 was not applied" in plain(e.value) for e in at.error)
    assert metric(at, "Sync time") == ms(r)
    # mu_static left unset follows the mu_cone slider
    at.selectbox(key="in_friction_law").set_value("log_speed").run()
    at.selectbox(key="in_friction_law").set_value("stribeck").run()
    assert at.number_input(key="in_law_mu_static").value == 0.13                 # the value set stays
    at.button(key="reset_inputs").click().run()
    at.selectbox(key="in_friction_law").set_value("stribeck").run()
    at.slider(key="in_mu_cone").set_value(0.09).run()
    assert at.number_input(key="in_law_mu_static").value == 0.09
    # a law the library refuses shows its message as the page's error (here: named by a scenario file)
    at.session_state["values"]["friction_law"] = "my_laws:mu"
    at.run()
    assert any(plain(e.value).startswith("Cannot simulate this shift: friction law = 'my_laws:mu'") for e in at.error)
    # Reset goes back to the set's law, the constant one
    at.button(key="reset_inputs").click().run()
    assert at.selectbox(key="in_friction_law").value == "constant" and metric(at, "Sync time") == "33.649"
    assert not [m for m in at.metric if m.label.startswith("μ")]


def test_the_engagement_takes_the_law_and_the_sweep_says_it_does_not():
    from synchrosim.engagement import simulate_engagement

    at = app("engagement")
    r0 = metric(at, "Engaged at t_engaged")
    at.selectbox(key="in_friction_law").set_value("stribeck").run()     # the sidebar's scenario is the Shift page's
    at.number_input(key="in_law_mu_static").set_value(0.13).run()
    assert not at.exception and not at.error
    dog = logic.engagement_dog_angle_default()
    r = simulate_engagement(1, 2, dog_angle_deg=dog, engine_rpm=9000, delta_rpm=500, fork_force_n=1500,
                            friction_law="stribeck", friction_parameters={"mu_static": 0.13})
    assert metric(at, "Sync time") == f"{r.t_sync_s:.5f}" and metric(at, "Engaged at t_engaged") == \
        f"{r.t_engaged_s:.5f}" != r0
    out = logic.engagement_summary(synchrosim.load_params(), _law_values("stribeck", mu_static=0.13), dog)
    assert json.loads(out["json"])["friction_law"] == r.to_dict()["friction_law"]
    at = app("sweep")
    at.session_state["values"]["friction_law"] = "stribeck"
    at.run()
    assert any("friction law (stribeck) is not used here" in plain(i.value) for i in at.info)


# --------------------------------------------------------------------------- speed control (Shift page, issue 13)

from synchrosim.assist import ASSIST_KEYS  # noqa: E402


def _assist_values(source="motor", **kw):
    """The Shift page's values of the thesis case with speed control; the page's deficit (500 rpm) does not
    apply to it."""
    ps = synchrosim.load_params()
    return {**logic.input_defaults(ps), "assist": source, **kw}


def _assisted(**kw):
    return synchrosim.simulate_shift(1, 2, engine_rpm=9000, fork_force_n=1500, **kw)


def test_run_shift_with_speed_control_is_simulate_shifts():
    ps = synchrosim.load_params()
    out = logic.run_shift(ps, _assist_values("motor", assist_torque_nm=150.0))
    assert out.error is None, out.error
    r = _assisted(assist="motor", assist_torque_nm=150, handover_rpm=100,
                  assist_options={"controller": "pi", "assist_in_sync": False})
    assert out.result.t_sync == r.t_sync and out.result.assist == r.assist
    shown = {"t_speed_match_s", "t_sync_s", "t_total_s", "residual_rpm_at_handover", "torque_hole_nms",
             "assist_energy_j"}                    # what the page shows, keys of ASSIST_KEYS
    assert shown <= set(ASSIST_KEYS) and shown <= set(out.result.assist)
    assert f"{out.result.t_sync * 1e3:.3f}" != "33.649"            # before: the synchronizer alone (Fig. 5-4)
    # delta_rpm None: the whole speed change |n_E (1 - r_2 / r_1)|, not the page's 500 rpm
    g = ps.gearbox
    assert out.result.inputs["delta_rpm"] == pytest.approx(9000 * (1 - g.ratio(2) / g.ratio(1)), rel=1e-12)
    assert logic.full_speed_change(ps, out.values) == pytest.approx(out.result.inputs["delta_rpm"], rel=1e-12)
    # the design checks run at the residual the synchronizer takes over
    from synchrosim.analyses.design_checks import design_checks

    want = design_checks(logic.params_for(ps, out.values), fork_force_n=1500,
                         delta_rpm=r.assist["residual_rpm_at_handover"], shifts=[(1, 2)])
    assert [(c.name, c.value) for c in out.checks] == [(c.name, c.value) for c in want]
    # the other inputs reach the library: the engine, its own torque limit (None), a residual, keeping on
    out = logic.run_shift(ps, _assist_values("engine", assist_handover_rpm=50.0, assist_in_sync=True))
    r = _assisted(assist="engine", handover_rpm=50, assist_options={"assist_in_sync": True})
    assert out.result.t_sync == r.t_sync and out.result.assist == r.assist
    assert r.assist["assist_torque_nm"] == logic.assist_torque_default("engine") == 250.0   # assist.toml's
    assert logic.assist_torque_default("motor") == 200.0
    assert logic.assist_defaults() == {"assist": "none", "assist_torque_nm": None, "assist_handover_rpm": 100.0,
                                       "assist_controller": "pi", "assist_in_sync": False}
    # none: the synchronizer alone, as before
    assert f"{logic.run_shift(ps, _assist_values('none')).result.t_sync * 1e3:.3f}" == "33.649"


def test_speed_control_the_library_refuses_shows_its_message():
    ps = synchrosim.load_params()
    out = logic.run_shift(ps, {**_assist_values("motor"), "friction_law": "stribeck", "law_mu_static": 0.13})
    assert out.result is None and out.error.startswith("friction_law does not go with assist")
    out = logic.run_shift(ps, _assist_values("motor", assist_controller="time_optimal"))
    assert out.result is None and "motor.rate_limit = 0" in out.error
    out = logic.run_shift(ps, _assist_values("motor", force_rise_ms=10.0))
    assert out.result is None and out.error.startswith("force_rise_ms does not go with assist")
    out = logic.run_shift(ps, _assist_values("motor", assist_torque_nm=-5.0))
    assert out.result is None and "assist_torque_nm = -5 N m is outside the allowed range [0, 100000] N m" in out.error


def test_speed_control_metrics_frame_and_figure():
    ps = synchrosim.load_params()
    r = logic.run_shift(ps, _assist_values("motor", assist_torque_nm=150.0)).result
    a = r.assist
    shown = {label: text for label, text, _ in logic.assist_metrics(r)}
    assert shown == {"Speed matching [ms]": f"{a['t_speed_match_s'] * 1e3:.1f}",
                     "Synchronizer time [ms]": f"{r.t_sync * 1e3:.3f}",
                     "Whole shift [ms]": f"{a['t_total_s'] * 1e3:.1f}",
                     "Residual at handover [rpm]": f"{a['residual_rpm_at_handover']:.1f}",
                     "Torque hole [N·m·s]": f"{a['torque_hole_nms']:.3g}",
                     "Source's work [J]": f"{a['assist_energy_j']:.0f}"}
    # the timeline adds up: ramp-down + speed matching + synchronizer + ramp-up
    assert a["t_total_s"] == pytest.approx(a["t_ramp_down_s"] + a["t_speed_match_s"] + r.t_sync + a["t_ramp_up_s"],
                                           rel=1e-12)
    frame = logic.assist_frame(r)
    assert list(frame.columns) == ["time [ms]", "source torque [N·m]", "engine speed [rpm]"]
    assert frame["time [ms]"].tolist() == pytest.approx((r.time * 1e3).tolist(), rel=1e-15)
    assert frame["source torque [N·m]"].tolist() == r.assist_traces["assist_torque_nm"].tolist()
    assert frame["engine speed [rpm]"].tolist() == r.assist_traces["engine_rpm"].tolist()
    assert frame["engine speed [rpm]"].iloc[0] == 9000.0                      # the shift starts at 9000 rpm
    assert frame["source torque [N·m]"].min() >= -150.0 - 1e-9                # its limit, braking an upshift
    import pandas as pd

    traces = pd.read_csv(io.StringIO(logic.traces_csv(r)))
    assert traces["assist_torque_nm"].tolist() == pytest.approx(r.assist_traces["assist_torque_nm"].tolist())
    # the fork force steps at the handover; the figure marks the handover and sync at t_h + t_sync
    t_ms, f = logic.shift_force_trace(r)
    t_h = a["t_speed_match_s"] * 1e3
    assert max(x for t, x in zip(t_ms, f) if t < t_h) == 0.0 and (t_h, 1500.0) in set(zip(t_ms, f))
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    r.plot(ax=ax)
    logic._assist_marks(ax, r)
    assert [ln.get_xdata()[0] for ln in ax.lines[2:]] == pytest.approx([t_h, t_h + r.t_sync * 1e3], rel=1e-12)
    assert logic.shift_figure_png(r)[:8] == b"\x89PNG\r\n\x1a\n"
    plain_shift = logic.run_shift(ps, logic.input_defaults(ps)).result
    assert logic.assist_frame(plain_shift) is None and logic.assist_metrics(plain_shift) == ()


def test_scenario_json_carries_the_speed_control():
    ps = synchrosim.load_params()
    out = logic.run_shift(ps, _assist_values("engine", assist_torque_nm=220.0, assist_handover_rpm=80.0,
                                             assist_in_sync=True))
    doc = json.loads(logic.scenario_json(out))
    assert doc["assist"] == {"source": "engine", "assist_torque_nm": 220.0, "handover_rpm": 80.0,
                             "controller": "pi", "assist_in_sync": True}
    # the library's names and units (ShiftResult.to_dict), the source named "assist" there
    assert {k: doc["result"][k] for k in ("assist_torque_nm", "handover_rpm", "controller", "assist_in_sync")} == \
        {k: v for k, v in doc["assist"].items() if k != "source"} and doc["result"]["assist"] == "engine"
    sc = logic.scenario_from_json("s.json", json.dumps(doc).encode())
    assert {k: sc.values[k] for k in logic.assist_defaults()} == {
        "assist": "engine", "assist_torque_nm": 220.0, "assist_handover_rpm": 80.0, "assist_controller": "pi",
        "assist_in_sync": True}
    again = logic.run_shift(ps, {**logic.input_defaults(ps), **sc.values})
    assert again.result.t_sync == out.result.t_sync and again.result.assist == out.result.assist
    # the source's own limit (null) and no speed control round-trip too; a file from before has none
    doc = json.loads(logic.scenario_json(logic.run_shift(ps, _assist_values("motor"))))
    assert doc["assist"]["assist_torque_nm"] is None
    assert logic.scenario_from_json("s.json", json.dumps(doc).encode()).values["assist_torque_nm"] is None
    doc = json.loads(logic.scenario_json(logic.run_shift(ps, logic.input_defaults(ps))))
    assert doc["assist"] == {"source": "none"}
    assert logic.scenario_from_json("s.json", json.dumps(doc).encode()).values["assist"] == "none"
    del doc["assist"]
    assert "assist" not in logic.scenario_from_json("s.json", json.dumps(doc).encode()).values


@pytest.mark.parametrize("assist, message", [
    ({"source": "turbo"}, "\"assist\" must hold a \"source\" (none, motor, engine); it has 'turbo'"),
    ({"source": "motor", "assist_torque_nm": -1.0}, "assist assist_torque_nm = -1.0 N·m: allowed range [0, 100000] N·m"),
    ({"source": "motor", "handover_rpm": 0}, "assist handover_rpm = 0 rpm: allowed range (0, 100000] rpm"),
    ({"source": "motor", "handover_rpm": "fast"}, "assist handover_rpm = 'fast' is not a number"),
    ({"source": "motor", "controller": "bang_bang"}, "assist controller = 'bang_bang'; choose one of: pi, "
                                                     "time_optimal"),
    ({"source": "motor", "assist_in_sync": "yes"}, "assist assist_in_sync = 'yes': give true or false"),
    ({"source": "motor", "torque": 100}, "assist torque is not a speed-control value"),
    ({"source": "none", "handover_rpm": 100}, "assist source 'none' takes no other values"),
])
def test_a_bad_speed_control_in_a_scenario_file_says_why(assist, message):
    ps = synchrosim.load_params()
    doc = json.loads(logic.scenario_json(logic.run_shift(ps, logic.input_defaults(ps))))
    doc["assist"] = assist
    with pytest.raises(InputError) as e:
        logic.scenario_from_json("s.json", json.dumps(doc).encode())
    assert "scenario file 's.json'" in str(e.value) and message in str(e.value), str(e.value)


def test_shift_page_speed_control():
    at = app()
    assert not [m for m in at.metric if m.label.startswith("Speed matching")]       # none: the thesis's shift
    assert not [k for k in ("in_assist_torque_nm", "in_assist_handover_rpm") if
                any(n.key == k for n in at.number_input)]
    at.selectbox(key="in_assist").set_value("motor").run()
    assert not at.exception and not at.error
    assert at.number_input(key="in_assist_torque_nm").value == 200.0                 # assist.toml's motor
    assert at.number_input(key="in_assist_torque_nm").label == "Source torque limit [N·m]"
    assert at.number_input(key="in_assist_handover_rpm").label == "Handover residual [rpm]"
    at.number_input(key="in_assist_torque_nm").set_value(150.0).run()
    r = _assisted(assist="motor", assist_torque_nm=150)
    a = r.assist
    assert metric(at, "Synchronizer time") == ms(r) and metric(at, "Speed matching") == \
        f"{a['t_speed_match_s'] * 1e3:.1f}"
    assert metric(at, "Whole shift") == f"{a['t_total_s'] * 1e3:.1f}"
    assert metric(at, "Residual at handover") == f"{a['residual_rpm_at_handover']:.1f}"
    assert metric(at, "Torque hole") == f"{a['torque_hole_nms']:.3g}"
    assert not [m for m in at.metric if m.label.startswith("Sync time")]              # shown once, as the above
    assert at.slider(key="in_delta_rpm").disabled
    full = logic.full_speed_change(synchrosim.load_params(), logic.input_defaults(synchrosim.load_params()))
    assert any(f"whole engine speed change, {full:.0f} rpm" in c.value for c in at.caption)
    assert "Speed control over the shift" in [e.label for e in at.expander]
    assert [b for b in at.get("download_button") if b.proto.label == "Scenario CSV"][0].proto.disabled
    # the checkbox and the controller reach the library
    at.checkbox(key="in_assist_in_sync").check().run()
    r2 = _assisted(assist="motor", assist_torque_nm=150, assist_options={"assist_in_sync": True})
    assert metric(at, "Synchronizer time") == ms(r2)
    at.selectbox(key="in_assist_controller").set_value("time_optimal").run()
    assert any(plain(e.value).startswith("Cannot simulate this shift: controller = 'time_optimal'") for e in at.error)
    at.selectbox(key="in_assist_controller").set_value("pi").run()
    # a new source starts at its own limit; a friction law with it is refused with the library's message
    at.selectbox(key="in_assist").set_value("engine").run()
    assert at.number_input(key="in_assist_torque_nm").value == 250.0
    at.selectbox(key="in_friction_law").set_value("stribeck").run()
    at.number_input(key="in_law_mu_static").set_value(0.13).run()
    assert any(plain(e.value).startswith("Cannot simulate this shift: friction_law does not go with assist")
               for e in at.error)
    # Reset: no speed control, the thesis's shift
    at.button(key="reset_inputs").click().run()
    assert at.selectbox(key="in_assist").value == "none" and metric(at, "Sync time") == "33.649"
    assert not at.slider(key="in_delta_rpm").disabled
    for page in ("sweep", "engagement"):           # the other pages say they solve the synchronizer alone
        at = app(page)
        at.session_state["values"]["assist"] = "motor"
        at.run()
        assert any("speed control (motor) is not used here" in plain(i.value) for i in at.info), page


def test_a_shift_the_solver_gives_up_on_shows_its_status():
    """The motor's downshift 2->1 from 5000 rpm ends 'invalid' in the library (its step budget); the page shows
    the status and the library's reason instead of failing on a status it did not know."""
    r = synchrosim.simulate_shift(2, 1, engine_rpm=5000, fork_force_n=1500, assist="motor", traces=False)
    at = app()
    at.session_state["values"].update(shift_from=2, shift_to=1, engine_rpm=5000.0, assist="motor")
    at.run()
    assert not at.exception, [e.value for e in at.exception]
    shown = {"synced": "Synchronized", "invalid": "Not solved", "never_synchronizes": "Never synchronizes",
             "not_synced_within_horizon": "Not synchronized within the horizon"}[r.status]
    assert shown in markdown_text(at) and r.reason in markdown_text(at)
    assert metric(at, "Synchronizer time") == (ms(r) if r.t_sync is not None else "—")


# --------------------------------------------------------------------------- Robust design page

MU_TOL = [("mu_cone", "normal", (0.10, 0.01))]       # the thesis's mu = 0.10 (Table 3) with SD 0.01 (docs/robust.md)


def _library_mc(n=5000, seed=1, method="random", **kw):
    """monte_carlo called directly on Fig. 5-4's shift (1->2, 9000 rpm, deficit 500 rpm, 1500 N)."""
    from synchrosim.analyses.robust import monte_carlo

    return monte_carlo(1, 2, vary=kw.pop("vary", ["mu_cone=normal:0.10:0.01"]), n=n, seed=seed, method=method,
                       engine_rpm=9000, delta_rpm=500, fork_force_n=1500, **kw)


@pytest.mark.parametrize("method", ["random", "sobol", "lhs"])
def test_run_monte_carlo_is_the_librarys(method):
    ps = synchrosim.load_params()
    out = logic.run_monte_carlo(ps, logic.input_defaults(ps), MU_TOL, 4096, 1, method)
    assert out.error is None
    lib = _library_mc(4096, 1, method)
    assert out.result.failure_probability() == lib.failure_probability()       # the same samples, the same counts
    mine, theirs = out.result.quantiles(), lib.quantiles()
    assert set(mine) == set(theirs)
    for k, q in theirs.items():
        for c in ("p05", "p50", "p95", "mean", "std"):
            # the page's synchronizer goes through the parameter set (mm^2 <-> m^2): equal to rounding
            assert mine[k][c] == pytest.approx(q[c], rel=1e-12), (k, c)
        assert mine[k]["n"] == q["n"]


def test_robust_frames_have_units_and_the_librarys_numbers():
    ps = synchrosim.load_params()
    r = logic.run_monte_carlo(ps, logic.input_defaults(ps), MU_TOL, 5000, 1).result
    lib = _library_mc()
    q = logic.quantiles_frame(r)
    assert list(q.columns) == ["result", "unit", "p05", "p50", "p95", "mean", "std", "samples [-]"]
    assert list(q["result"]) == ["Sync time t_sync [ms]", "Cone friction energy [J]", "Energy dissipated [J]",
                                 "Specific power [W/mm²]", "Cone specific power [W/mm²]", "Lowest engine speed [rpm]"]
    t = lib.quantiles()["t_sync_s"]
    row = q.iloc[0]
    assert row["unit"] == "ms" and row["samples [-]"] == t["n"] == 5000
    for c in ("p05", "p50", "p95", "mean", "std"):
        assert row[c] == pytest.approx(t[c] * 1e3, rel=1e-12)
    f = logic.failures_frame(r)
    assert list(f.columns) == ["check", "probability [%]", "95 % low [%]", "95 % high [%]", "failures [-]",
                               "samples [-]"]
    sl = f[f["check"] == "Self-locking (Eq. 5)"].iloc[0]
    want = lib.failure_probability()["self_locking"]
    assert sl["failures [-]"] == want["failures"] and sl["samples [-]"] == 5000
    assert sl["probability [%]"] == pytest.approx(want["probability"] * 100, rel=1e-12)
    assert sl["95 % low [%]"] == pytest.approx(want["ci95_low"] * 100, rel=1e-12)
    assert sl["95 % high [%]"] == pytest.approx(want["ci95_high"] * 100, rel=1e-12)
    # Eq. 7 asks 3397 N at the target speed: 1500 N fails in every sample (docs/robust.md)
    assert f[f["check"] == "Full engagement (Eq. 7)"].iloc[0]["probability [%]"] == 100.0
    assert logic.robust_png(r)[:4] == b"\x89PNG"
    doc = json.loads(logic.robust_json(ps, r))
    assert doc["parameter_set"] == ps.name and doc["n"] == 5000 and doc["seed"] == 1
    assert doc["failure_probability"]["self_locking"]["failures"] == want["failures"]
    assert doc["varied"] == {"mu_cone": "normal(0.1, 0.01)"}


def test_run_monte_carlo_says_why_it_cannot_run():
    ps = synchrosim.load_params()
    v = logic.input_defaults(ps)
    out = logic.run_monte_carlo(ps, v, [("mu_cone", "normal", (0.10, 0.0))], 100)
    assert out.result is None
    assert out.error == "tolerance mu_cone=normal:0.1:0.0: the standard deviation 0 must be > 0"
    out = logic.run_monte_carlo(ps, v, [("mu_cone", "normal", (0.10, 0.1))], 1000, 1)
    assert out.error.endswith("samples are outside the inputs' ranges (e.g. mu_cone = " +
                              out.error.split("mu_cone = ")[1].split(" ")[0] +
                              " is outside the allowed range > 0); narrow the distributions or truncate them "
                              "(truncnorm)")
    assert logic.run_monte_carlo(ps, v, [], 100).error.startswith("vary: give at least one input")
    assert logic.run_monte_carlo(ps, v, MU_TOL * 2, 100).error == "vary: mu_cone is given twice"
    assert logic.run_monte_carlo(ps, v, MU_TOL, 200_001).error == (
        "samples n = 200001: allowed range [1, 200000] (`synchrosim montecarlo --n` takes more)")
    assert logic.run_monte_carlo(ps, v, MU_TOL, 100, method="grid").error == (
        "sampling = 'grid'; choose one of: random, sobol, lhs")


def test_robust_tolerance_inputs_have_units():
    from synchrosim.analyses.robust import VARIABLE

    variables = logic.robust_variables()
    assert list(variables) == list(VARIABLE)
    assert variables["cone_diameter_mm"][1] == "mm" and variables["mu_cone"][1] == "-"
    ps = synchrosim.load_params()
    v = logic.input_defaults(ps)
    assert logic.robust_value(v, "mu_cone") == 0.1 and logic.robust_value(v, "cone_diameter_mm") == v["cone_diameter"]
    assert logic.robust_defaults("normal", 0.1) == (0.1, 0.01)
    assert logic.robust_defaults("triangular", 500.0) == (450.0, 500.0, 550.0)
    assert logic.tolerance_text("mu_cone", "normal", (0.1, 0.01)) == "mu_cone=normal:0.1:0.01"


def test_robust_page_is_registered():
    from synchrosim.app import ui

    assert list(ui.PAGES) == ["shift", "sweep", "check", "rig", "engagement", "robust", "optimize", "compare"]
    assert ui._TITLES["robust"] == "Robust design"


def test_robust_page_runs_the_librarys_monte_carlo():
    at = app("robust")
    assert len(at.table) == 0                                 # it runs on request only
    labels = {n.key: n.label for n in at.number_input}
    assert labels["rb_0_mu_cone_normal_0"] == "Mean [-]" and labels["rb_0_mu_cone_normal_1"] == "SD [-]"
    at.number_input(key="rb_n").set_value(5000).run()
    at.number_input(key="rb_seed").set_value(1).run()
    at.button(key="rb_run").click().run()
    assert not at.exception, [e.value for e in at.exception]
    lib = _library_mc()
    q, f = at.table[0].value, at.table[1].value
    assert q["p50"].iloc[0] == pytest.approx(lib.quantiles()["t_sync_s"]["p50"] * 1e3, rel=1e-12)
    sl = f[f["check"] == "Self-locking (Eq. 5)"].iloc[0]
    assert sl["failures [-]"] == lib.failure_probability()["self_locking"]["failures"]
    assert len(at.get("image")) == 1
    assert "Monte Carlo JSON" in {b.label for b in at.get("download_button")}
    # a second tolerance, on the cone diameter in mm
    at.button(key="rb_add").click().run()
    assert at.selectbox(key="rb_1_input").value == "cone_diameter_mm"
    assert at.number_input(key="rb_1_cone_diameter_mm_normal_0").label == "Mean [mm]"
    assert any("inputs changed since this Monte Carlo ran" in c.value for c in at.caption)
    # a refused tolerance shows the library's message as the other pages do
    at.number_input(key="rb_1_cone_diameter_mm_normal_1").set_value(80.0).run()
    at.button(key="rb_run").click().run()
    assert any(plain(e.value).startswith("Cannot run the Monte Carlo: ") and "samples are outside the inputs' "
               "ranges" in plain(e.value) for e in at.error)
    # removed again: one tolerance
    at.button(key="rb_1_remove").click().run()
    assert "rb_1_input" not in {s.key for s in at.selectbox}
