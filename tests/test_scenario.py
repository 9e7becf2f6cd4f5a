"""The scenario schema (synchrosim.scenario) is the single source of every scenario input.

Each input of ``scenario.INPUTS`` must appear, with its unit, as a keyword of
simulate_shift, a batch column, a command-line option, a sweep axis and a plot
label; values are converted to SI once (and back exactly), and validated once
with messages that name the input, the value and the allowed range.
"""

from __future__ import annotations

import inspect
import math
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

import synchrosim
from synchrosim import InputError, scenario, simulate_shift, solve_batch
from synchrosim.analyses.plots import LABELS
from synchrosim.analyses.sweep import UNITS, sweep
from synchrosim.api import INPUT_COLUMNS, MAX_FORK_FORCE_N
from synchrosim.cli.main import build_parser, main

PS = synchrosim.load_params()
FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
NEW_COLUMNS = ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n", "force_rise_ms", "mu_cone",
               "cone_diameter_mm", "n_cones")            # the columns of issue 9's "must show" batch


def _input_ids():
    return [i.name for i in scenario.INPUTS]


# --------------------------------------------------------------------------- the table itself

def test_inputs_are_the_issue_columns_in_order():
    assert scenario.NAMES == NEW_COLUMNS
    assert INPUT_COLUMNS == scenario.NAMES              # the API's columns are the schema's
    assert scenario.REQUIRED == ("shift_from", "shift_to")
    assert MAX_FORK_FORCE_N == scenario.MAX_FORK_FORCE_N == 100e3


def test_force_rise_ms_is_declared():
    i = scenario.get("force_rise_ms")
    assert (i.si_name, i.si_unit, i.unit, i.factor) == ("force_rise_s", "s", "ms", 1e-3)
    assert (i.lo, i.hi, i.lo_open, i.hi_open, i.default) == (0.0, 10000.0, False, False, 0.0)
    assert i.flags == ("--force-rise-ms",)
    assert i.range_text() == "[0, 10000] ms"


def test_every_input_is_fully_declared():
    for i in scenario.INPUTS:
        assert i.label and i.help and i.flags and i.metavar, i.name
        assert i.label_with_unit.endswith(f"[{i.unit or '-'}]"), i.name
        if isinstance(i.default, str):                  # a parameter-set path that exists
            section, key = i.default.split(".")
            assert getattr(getattr(PS, section), key) is not None, i.name
        if i.integer:
            assert i.counts, i.name
    assert scenario.get("shift_from").hi == scenario.GEARBOX_GEARS
    assert scenario.get("fork_force_n").hi == MAX_FORK_FORCE_N


def test_unknown_input_names_the_nearest():
    with pytest.raises(InputError, match="did you mean 'force_rise_ms'"):
        scenario.get("force_rise")


# --------------------------------------------------------------------------- defaults and units

def test_defaults_come_from_the_parameter_set():
    # antonini2016 is the thesis's Fig. 5-4 case: 1 -> 2, 9000 rpm, 500 rpm, 1500 N, mu 0.1, 84.1 mm, 3 cones
    d = scenario.defaults(PS)
    assert d == {"shift_from": 1, "shift_to": 2, "engine_rpm": pytest.approx(9000.0),
                 "delta_rpm": pytest.approx(500.0), "fork_force_n": 1500.0, "force_rise_ms": 0.0,
                 "mu_cone": 0.1, "cone_diameter_mm": 84.1, "n_cones": 3}
    si = scenario.defaults_si(PS)
    assert si["engine_speed"] == PS.scenario.engine_speed and si["cone_diameter"] == PS.synchronizer.cone_diameter
    assert si["force_rise_s"] == 0.0 and si["fork_force"] == PS.scenario.fork_force
    other = PS.replace(scenario={"fork_force": 2500.0}, synchronizer={"mu_cone": 0.08})
    assert scenario.defaults(other)["fork_force_n"] == 2500.0 and scenario.defaults(other)["mu_cone"] == 0.08


def test_to_si_closed_forms():
    # 30 rpm = pi rad/s (1 rpm = 2 pi / 60 rad/s); 84.1 mm = 0.0841 m; 5 ms = 0.005 s
    si = scenario.to_si({"engine_rpm": 30.0, "delta_rpm": 60.0, "cone_diameter_mm": 84.1, "force_rise_ms": 5.0,
                         "fork_force_n": 1500.0, "mu_cone": 0.1, "n_cones": 3, "shift_from": 1, "shift_to": 2})
    assert si["engine_speed"] == pytest.approx(math.pi, rel=1e-15)
    assert si["speed_deficit"] == pytest.approx(2 * math.pi, rel=1e-15)
    assert si["cone_diameter"] == pytest.approx(0.0841, rel=1e-15)
    assert si["force_rise_s"] == pytest.approx(0.005, rel=1e-15)
    assert (si["fork_force"], si["mu_cone"], si["n_cones"], si["shift_from"]) == (1500.0, 0.1, 3, 1)
    with pytest.raises(InputError, match="unknown scenario input 'engine_speed'"):
        scenario.to_si({"engine_speed": 1.0})          # SI names are not user names


def test_si_and_back_is_exact_for_the_thesis_values():
    values = {"engine_rpm": np.array([9000.0, 2000.0, 1.0]), "delta_rpm": np.array([500.0, 100.0, 0.0]),
              "cone_diameter_mm": np.array([84.1, 60.0, 100.0]), "force_rise_ms": np.array([0.5, 40.0, 0.0])}
    back = scenario.from_si(scenario.to_si(values))
    for k, v in values.items():
        np.testing.assert_allclose(back[k], v, rtol=1e-15, atol=0)
    # a default read from the set in SI and shown in mm is the set's value as written (84.1, not 84.10000000000001)
    assert scenario.defaults(PS)["cone_diameter_mm"] == 84.1


# --------------------------------------------------------------------------- validation

@pytest.mark.parametrize("name, value, parts", [
    ("force_rise_ms", -1.0, ("force_rise_ms = -1 ms", "outside the allowed range [0, 10000] ms")),
    ("force_rise_ms", 10000.5, ("force_rise_ms = 10000.5 ms", "[0, 10000] ms")),
    ("force_rise_ms", np.nan, ("force_rise_ms = nan", "[0, 10000] ms")),
    ("fork_force_n", 100001.0, ("fork_force_n = 100001 N", "[0, 100000] N")),
    ("engine_rpm", 0.0, ("engine_rpm = 0 rpm", "(0, 100000] rpm")),
    ("delta_rpm", -1.0, ("delta_rpm = -1 rpm", "[0, 100000] rpm")),
    ("mu_cone", 0.0, ("mu_cone = 0 ", "> 0")),
    ("cone_diameter_mm", -1.0, ("cone_diameter_mm = -1 mm", "> 0 mm")),
    ("n_cones", 9.0, ("n_cones = 9 ", "[1, 8] (a whole number)")),
    ("n_cones", 2.5, ("n_cones = 2.5 is not a whole number", "[1, 8]")),
    ("shift_from", 8.0, ("shift_from = 8 ", "[1, 7] (a whole number)")),
])
def test_validate_names_input_value_and_range(name, value, parts):
    cols = {k: np.array([float(v)]) for k, v in FIG_5_4.items()}
    cols[name] = np.array([value])
    invalid, messages = scenario.validate(cols, PS)
    assert invalid.tolist() == [True]
    for p in parts:
        assert p in messages[0], (p, messages[0])


def test_validate_gear_bound_comes_from_the_gearbox():
    five = PS.replace(gearbox={"ratios": [3.0, 2.0, 1.5, 1.0, 0.8]})
    cols = {"shift_from": np.array([6.0, 5.0]), "shift_to": np.array([2.0, 4.0]), "engine_rpm": np.array([3000.0] * 2)}
    invalid, messages = scenario.validate(cols, five)
    assert invalid.tolist() == [True, False]
    assert "shift_from = 6 is outside the allowed range [1, 5]" in messages[0] and messages[1] == ""


def test_validate_cross_rules_and_first_problem_only():
    cols = {"shift_from": np.array([3.0, 2.0, 1.0]), "shift_to": np.array([3.0, 1.0, 2.0]),
            "engine_rpm": np.array([9000.0, 1000.0, 0.0]), "delta_rpm": np.array([0.0, 1500.0, 1.0]),
            "n_cones": np.array([3.0, 3.0, 0.5])}
    invalid, messages = scenario.validate(cols, PS)
    assert invalid.all()
    assert "shift_from = shift_to = 3" in messages[0]
    # 2 -> 1 at 1000 rpm: the target engine speed is 1000 * 3.077 / 2.185 = 1408.24 rpm (Table 3 ratios)
    assert "delta_rpm = 1500 rpm" in messages[1] and "[0, 1408.24) rpm" in messages[1]
    assert messages[2].startswith("engine_rpm = 0 rpm") and messages[2].count(" = ") == 1


def test_validate_keeps_earlier_messages_and_fills_defaults():
    messages = np.array(["fork_force_n = 'abc' is not a number", ""], dtype=object)
    invalid, out = scenario.validate({"fork_force_n": np.array([np.nan, 1500.0])}, PS, messages)
    assert out is messages and invalid.tolist() == [True, False]
    assert messages[0] == "fork_force_n = 'abc' is not a number"


# --------------------------------------------------------------------------- the API

def test_every_input_is_a_simulate_shift_keyword():
    sig = inspect.signature(simulate_shift).parameters
    for name in scenario.NAMES:
        assert name in sig, name


def test_simulate_shift_force_rise_is_validated():
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, force_rise_ms=-2)
    assert "force_rise_ms = -2 ms is outside the allowed range [0, 10000] ms" in str(e.value)
    with pytest.raises(InputError, match="force_rise_ms = 'fast' is text"):
        simulate_shift(**FIG_5_4, force_rise_ms="fast")
    table = {"time_s": [0.0, 0.01], "force_n": [0.0, 1500.0]}
    with pytest.raises(InputError, match="force_rise_ms = 5 ms .* fork_force_n varies in time"):
        simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=table, force_rise_ms=5)


def test_simulate_shift_rise_reaches_the_solver_in_seconds():
    # the ramp F(t) = 1500 N min(t / 5 ms, 1) as a function of time, solved by the ODE solver: the same shift
    ramp = simulate_shift(**FIG_5_4, force_rise_ms=5.0, traces=False)
    ref = simulate_shift(**{**FIG_5_4, "fork_force_n": lambda t: 1500.0 * min(t / 0.005, 1.0)}, solver="ode",
                         traces=False)
    step = simulate_shift(**FIG_5_4, traces=False)
    assert ramp.status == ref.status == "synced"
    assert ramp.t_sync == pytest.approx(ref.t_sync, rel=1e-6)
    # a 5 ms ramp loses about half the rise time of full force: t_sync grows by ~2.5 ms, not by ~2.5 s
    assert 1e-3 < ramp.t_sync - step.t_sync < 5e-3
    assert ramp.inputs["force_rise_ms"] == 5.0


def test_zero_rise_is_todays_step():
    a = simulate_shift(**FIG_5_4, traces=False)
    b = simulate_shift(**FIG_5_4, force_rise_ms=0.0, traces=False)
    assert a.t_sync == b.t_sync and a.energies == b.energies and a.solver == b.solver == "closed_form"
    assert a.inputs == b.inputs and "force_rise_ms" not in a.inputs   # a step's inputs are today's
    x = solve_batch({**{k: [v] for k, v in FIG_5_4.items()}})
    y = solve_batch({**{k: [v] for k, v in FIG_5_4.items()}, "force_rise_ms": [0.0]})
    for col in ("status", "t_sync_s", "energy_dissipated_j", "specific_power_w_mm2"):
        assert x[col].tolist() == y[col].tolist(), col


@pytest.mark.parametrize("name", _input_ids())
def test_every_input_is_a_validated_batch_column(name):
    # before issue 9, force_rise_ms was an unknown column passed through silently
    i = scenario.get(name)
    bad = i.lo - 1.0
    cases = {**{k: [v, v] for k, v in FIG_5_4.items()}, name: [scenario.defaults(PS)[name], bad]}
    if name == "shift_from":
        cases["shift_to"] = [2, 2]
    out = solve_batch(cases)
    assert out["status"].astype(str).tolist()[1] == "invalid"
    msg = out["error"].iloc[1]
    assert msg.startswith(f"{name} = {bad:g}"), msg
    assert i.range_text(PS.gearbox.n_gears) in msg
    assert out["status"].astype(str).tolist()[0] == "synced"


def test_batch_with_the_issue_columns(tmp_path, capsys):
    csv = tmp_path / "cases.csv"
    pd.DataFrame({"shift_from": [1, 2], "shift_to": [2, 1], "engine_rpm": [9000, 2000], "delta_rpm": [500, 100],
                  "fork_force_n": [1500, 2000], "force_rise_ms": [0, 0], "mu_cone": [0.1, 0.1],
                  "cone_diameter_mm": [84.1, 84.1], "n_cones": [3, 3]}).to_csv(csv, index=False)
    out_csv = tmp_path / "out.csv"
    assert main(["batch", str(csv), "-o", str(out_csv), "--horizon", "0.51"]) == 0
    out = pd.read_csv(out_csv)
    assert list(out.columns[:9]) == list(NEW_COLUMNS)
    r = simulate_shift(**FIG_5_4, horizon_s=0.51, traces=False)
    assert out["t_sync_s"].iloc[0] == pytest.approx(r.t_sync, rel=1e-12)
    assert out["status"].tolist() == ["synced", "synced"]


# --------------------------------------------------------------------------- command line

def _option_help(parser_help: str, flag: str) -> str:
    """The help entry of ``flag`` in an argparse help text (up to the next option)."""
    lines = parser_help.splitlines()
    start = next(k for k, line in enumerate(lines) if line.strip().startswith(flag + " "))
    entry = [lines[start]]
    for line in lines[start + 1:]:
        if line.strip().startswith("-"):
            break
        entry.append(line)
    return " ".join(" ".join(entry).split())


@pytest.mark.parametrize("command", ["shift", "sweep"])
def test_every_input_is_an_option_with_its_unit(command, monkeypatch):
    monkeypatch.setenv("COLUMNS", "300")
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    text = sub.format_help()
    for i in scenario.INPUTS:
        entry = _option_help(text, i.flags[0])
        assert f"[{i.unit or '-'}]" in entry, (i.name, entry)
        assert i.range_text() in entry, (i.name, entry)
        assert ("parameter set's " + i.default) in entry if isinstance(i.default, str) else "default: 0 ms" in entry
        args = sub.parse_args([i.flags[0], "2"] + (["--vary", "x=1", "-o", "a.nc"] if command == "sweep" else []))
        assert getattr(args, i.name) == 2                  # stored under the input's name
    batch = build_parser()._subparsers._group_actions[0].choices["batch"].format_help()
    for name in scenario.NAMES[2:]:
        assert name in " ".join(batch.split()), name       # the batch help lists every optional column


def test_shift_force_rise_option(capsys):
    rc = main(["shift", "--from", "1", "--to", "2", "--engine-rpm", "9000", "--delta-rpm", "500", "--force",
               "1500", "--force-rise-ms", "5", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    import json

    data = json.loads(out)
    ref = simulate_shift(**FIG_5_4, force_rise_ms=5.0, traces=False)
    assert data["t_sync_s"] == pytest.approx(ref.t_sync, rel=1e-12)
    rc = main(["shift", "--force-rise-ms", "-1"])
    _, err = capsys.readouterr()
    assert rc == 2 and "Traceback" not in err
    assert "--force-rise-ms (force_rise_ms) = -1 ms is outside the allowed range [0, 10000] ms" in err


def test_scenario_module_loads_no_heavy_modules(tmp_path):
    code = textwrap.dedent("""
        import sys
        import argparse
        from synchrosim import scenario
        p = argparse.ArgumentParser()
        scenario.add_cli_options(p)
        scenario.widget_spec("engine_rpm"), scenario.plot_label("fork_force_n"), scenario.sweep_axis("n_cones")
        print("HEAVY=" + ",".join(k for k in ("numpy", "pandas", "numba", "pint") if k in sys.modules))
    """)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "HEAVY=\n" in r.stdout, r.stdout


# --------------------------------------------------------------------------- sweeps, plots, widgets

def test_every_input_is_a_sweep_axis_with_unit_and_wholeness():
    for i in scenario.INPUTS:
        axis = scenario.sweep_axis(i.name)
        assert (axis.column, axis.unit, axis.integer) == (i.name, i.unit, i.integer)
        assert UNITS[i.name] == i.unit
    # synchronizer keys whose values are inputs sweep the input
    assert scenario.sweep_axis("cone_diameter").column == "cone_diameter_mm"
    assert scenario.sweep_axis("synchronizer.mu_cone").column == "mu_cone"
    assert scenario.sweep_axis("cone_angle") is None


def test_sweep_over_force_rise_and_units():
    base = {"shift_from": 1, "shift_to": 2, "engine_rpm": 9000.0, "delta_rpm": 500.0, "fork_force_n": 1500.0}
    ds = sweep(base, {"force_rise_ms": [0.0, 5.0], "n_cones": [1, 3]}, progress=False)
    assert ds["force_rise_ms"].attrs["units"] == "ms" and ds["n_cones"].attrs["units"] == "1"
    t = ds["t_sync_s"].sel(n_cones=3)
    assert t.sel(force_rise_ms=0.0).item() == simulate_shift(**FIG_5_4, traces=False).t_sync
    assert t.sel(force_rise_ms=5.0).item() == pytest.approx(
        simulate_shift(**FIG_5_4, force_rise_ms=5.0, traces=False).t_sync, rel=1e-9)
    with pytest.raises(InputError, match="'n_cones' takes whole values only .*a number of cones"):
        sweep(base, {"n_cones": [1.5]}, progress=False)
    with pytest.raises(InputError, match="'shift_to' takes whole values only .*a gear number"):
        sweep({"shift_from": 1}, {"shift_to": [2.5]}, progress=False)


def test_every_input_has_a_plot_label_with_unit():
    for i in scenario.INPUTS:
        assert LABELS[i.name] == scenario.plot_label(i.name) == i.label_with_unit
        assert LABELS[i.name].endswith(f"[{i.unit or '-'}]")
    assert LABELS["fork_force_n"] == "Fork force [N]"
    assert LABELS["force_rise_ms"] == "Fork force rise time [ms]"


def test_widget_specs():
    for i in scenario.INPUTS:
        w = scenario.widget_spec(i.name)
        assert w["label"] == i.label and w["unit"] == (i.unit or "-") and w["integer"] == i.integer
        assert i.range_text() in w["help"]
        if w["widget"] == "slider":    # the slider lies inside the allowed range
            assert w["lo"] >= i.lo and (i.hi is None or w["hi"] <= i.hi) and w["step"] > 0
    w = scenario.widget_spec("force_rise_ms")
    assert (w["allowed_lo"], w["allowed_hi"], w["unit"]) == (0.0, 10000.0, "ms")


def test_check_values_and_design_check_inputs_use_the_schema():
    from synchrosim.analyses.design_checks import scenario_warnings

    assert scenario.check_values({"engine_rpm": 9000, "n_cones": 3}, PS) == {"engine_rpm": 9000.0, "n_cones": 3.0}
    with pytest.raises(InputError, match=r"engine_rpm = True is not a real number; allowed range \(0, 100000\] rpm"):
        scenario.check_values({"engine_rpm": True}, PS)
    # before, the shift's design checks took any gear >= 1: now the gearbox's bound, named with the range
    with pytest.raises(InputError, match=r"shift_from = 9 is outside the allowed range \[1, 7\]"):
        scenario_warnings(shift_from=9, shift_to=2)
    with pytest.raises(InputError, match=r"n_cones = 9 is outside the allowed range \[1, 8\]"):
        scenario_warnings(n_cones=9)


def test_sweep_cli_fixes_and_varies_force_rise(tmp_path, capsys):
    out = tmp_path / "s.csv"
    rc = main(["sweep", "--from", "1", "--to", "2", "--engine-rpm", "9000", "--delta-rpm", "500", "--force", "1500",
               "--vary", "force_rise_ms=0,5", "-o", str(out), "--no-progress"])
    _, err = capsys.readouterr()
    assert rc == 0, err
    df = pd.read_csv(out).sort_values("force_rise_ms")
    assert df["force_rise_ms"].tolist() == [0.0, 5.0]
    assert df["t_sync_s"].iloc[1] == pytest.approx(
        simulate_shift(**FIG_5_4, force_rise_ms=5.0, traces=False).t_sync, rel=1e-9)
    rc = main(["sweep", "--from", "1", "--to", "2", "--force-rise-ms", "5", "--vary", "fork_force_n=1500",
               "-o", str(tmp_path / "t.csv"), "--no-progress"])
    _, err = capsys.readouterr()
    assert rc == 0, err
    assert pd.read_csv(tmp_path / "t.csv")["t_sync_s"].iloc[0] == pytest.approx(
        simulate_shift(1, 2, fork_force_n=1500, force_rise_ms=5.0, traces=False).t_sync, rel=1e-9)


def test_explorer_widgets_derive_from_the_schema():
    from synchrosim.app import logic

    specs = {s.name: s for s in logic.ALL_INPUTS}
    for name in ("shift_from", "shift_to", "engine_rpm", "delta_rpm", "fork_force_n", "force_rise_ms"):
        w, s = scenario.widget_spec(name), specs[name]
        assert (s.label, s.unit, s.widget, s.lo, s.hi, s.step, s.integer) == \
            (w["label"], w["unit"], w["widget"], w["lo"], w["hi"], w["step"], w["integer"]), name
        assert s.full_label == logic.pretty_units(scenario.plot_label(name))
    for key, name in (("mu_cone", "mu_cone"), ("cone_diameter", "cone_diameter_mm"), ("n_cones", "n_cones")):
        w, s = scenario.widget_spec(name), specs[key]          # set as synchronizer parameters, same slider
        assert (s.label, s.lo, s.hi, s.fmt) == (w["label"], w["lo"], w["hi"], w["fmt"]), key
    assert specs["fork_force_n"].full_label == "Fork force [N]"
    values = logic.input_defaults(PS)
    assert values["force_rise_ms"] == 0.0
    out = logic.run_shift(PS, {**values, "force_rise_ms": 5.0}, n_points=50)
    assert out.error is None
    assert out.result.t_sync == pytest.approx(simulate_shift(**FIG_5_4, force_rise_ms=5.0, traces=False).t_sync,
                                              rel=1e-12)
    assert list(pd.read_csv(__import__("io").StringIO(logic.scenario_csv(out))).columns[:9]) == list(NEW_COLUMNS)
    assert logic.sweep_base(values) == {**scenario.defaults(PS)}
    dim = logic.sweepable(PS)["force_rise_ms"]
    assert (dim.label, dim.unit) == ("Fork force rise time", "ms")
