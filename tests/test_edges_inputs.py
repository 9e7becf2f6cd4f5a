"""Issue 8, the input edges: CSV files, force tables, force bound, batch data and coercions.

Each test here failed before the change it covers: it gave a wrong number, a
silent coercion, a traceback or a message with Python internals.
"""

from __future__ import annotations

import csv
import datetime
import inspect
import io
import json

import numpy as np
import pandas as pd
import pytest

from synchrosim import InputError, simulate_shift, solve_batch
from synchrosim.api import MAX_FORK_FORCE_N, OUTPUT_COLUMNS
from synchrosim.cli.main import main
from synchrosim.tables import read_csv_strict

FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=500)
T_FIG_5_4 = 0.0336495  # s, thesis Fig. 5-4 at 1500 N (the closed form gives 33.6495 ms)
FORCE_RANGE = "[0, 100000] N"
INTERNALS = ("codec", "can't decode", "index out of range", "np.", "inhomogeneous",
             "Traceback", "Error tokenizing", "C error", "dtype")


def assert_mentions(message: str, *parts: str) -> None:
    for part in parts:
        assert part in message, f"{part!r} not in message {message!r}"
    for internal in INTERNALS:
        assert internal not in message, f"Python internals {internal!r} in message {message!r}"


def run(capsys, *args):
    """``synchrosim ARGS`` in-process: (exit code, stdout, stderr)."""
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def assert_cli_error(rc, err, *parts):
    assert rc == 2, (rc, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err           # one line, no traceback
    assert lines[0].startswith("synchrosim: error: ")
    assert_mentions(lines[0], *parts)


def read_rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        return reader.fieldnames, list(reader)


# --------------------------------------------------------------------------- read_csv_strict

def test_read_csv_strict_signature_is_stable():
    sig = inspect.signature(read_csv_strict).parameters
    assert list(sig)[0] == "source"
    for name in ("what", "dtype", "comments", "keep_default_na", "skipinitialspace"):
        assert sig[name].kind is inspect.Parameter.KEYWORD_ONLY, name
    assert sig["dtype"].default is None and sig["comments"].default is False


def test_extra_field_is_refused_naming_line_and_counts(tmp_path):
    # pandas read this as 99 N at t = 1500 s (the extra leading field became the index)
    path = tmp_path / "ramp.csv"
    path.write_text("time_s,force_n\n0,1500\n1,1500,99\n", encoding="utf-8")
    with pytest.raises(InputError) as e:
        read_csv_strict(path, what="force table")
    assert_mentions(str(e.value), "force table", "ramp.csv", "line 3", "3 field(s)", "header (line 1) has 2")


def test_trailing_comma_counts_as_a_field():
    with pytest.raises(InputError) as e:
        read_csv_strict(io.StringIO("shift_from,shift_to\n1,2,\n"), what="cases file")
    assert_mentions(str(e.value), "line 2", "3 field(s)", "has 2", "trailing comma")


def test_missing_field_is_refused():
    # pandas padded the row with NaN silently
    with pytest.raises(InputError) as e:
        read_csv_strict(io.StringIO("shift_from,shift_to\n1,2\n1\n"), what="cases file")
    assert_mentions(str(e.value), "line 3", "1 field(s)", "has 2")


def test_line_numbers_count_blank_and_comment_lines():
    text = "# synthetic: true\ntime_s,force_n\n\n0,1\n# note\n1,2,3\n"
    with pytest.raises(InputError) as e:
        read_csv_strict(io.StringIO(text), what="record", comments=True)
    assert_mentions(str(e.value), "line 6")
    df = read_csv_strict(io.StringIO(text.replace("1,2,3", "1,2")), what="record", comments=True)
    assert list(df.columns) == ["time_s", "force_n"]
    assert df["force_n"].tolist() == [1, 2]
    assert df.attrs["lines"].tolist() == [4, 6]


def test_comment_lines_are_refused_unless_allowed():
    with pytest.raises(InputError):
        read_csv_strict(io.StringIO("# a, b, c\ntime_s,force_n\n0,1\n"), what="record")


def test_duplicate_column_names_are_refused():
    # pandas renamed the second copy 'shift_to.1' silently
    with pytest.raises(InputError) as e:
        read_csv_strict(io.StringIO("shift_from,shift_to,shift_to\n1,2,3\n"), what="cases file")
    assert_mentions(str(e.value), "shift_to", "twice", "columns 2 and 3")


@pytest.mark.parametrize("text, parts", [
    ("shift_from;shift_to\n1;2\n", ("semicolon-separated", "';'")),
    ("time_s;force_n\n0,5;1500,0\n", ("semicolon-separated with decimal commas",)),
    ("shift_from\tshift_to\n1\t2\n", ("tab-separated",)),
    ("force_n\n1,5\n", ("decimal mark",)),
])
def test_other_separators_are_named(text, parts):
    with pytest.raises(InputError) as e:
        read_csv_strict(io.StringIO(text), what="cases file")
    assert_mentions(str(e.value), *parts)


def test_not_utf8_says_so_without_codec_internals(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes("shift_from,shift_to,label\n1,2,Gänge\n".encode("latin-1"))
    with pytest.raises(InputError) as e:
        read_csv_strict(path, what="cases file")
    assert_mentions(str(e.value), "latin1.csv", "not UTF-8 text", "line 2")


@pytest.mark.parametrize("content, parts", [
    (None, ("does not exist",)),
    ("", ("is empty", "shift_from")),
    ("\n  \n", ("is empty",)),
    ('shift_from,shift_to\n"1,2\n', ("line 2", "quoting")),
])
def test_unreadable_files(tmp_path, content, parts):
    path = tmp_path / "cases.csv"
    if content is not None:
        path.write_text(content, encoding="utf-8")
    with pytest.raises(InputError) as e:
        read_csv_strict(path, what="cases file", expected=("shift_from", "shift_to"))
    assert_mentions(str(e.value), "cases.csv", *parts)


def test_text_cells_are_kept_verbatim():
    df = read_csv_strict(io.StringIO("id,x\n007,NA\n010,\n"), what="t", dtype=str, keep_default_na=False)
    assert df["id"].tolist() == ["007", "010"]
    assert df["x"].tolist() == ["NA", ""]


# --------------------------------------------------------------------------- synchrosim batch / shift files

def test_batch_row_with_extra_field_exits_2_naming_the_line(tmp_path, capsys):
    # before: the row 1,2,3,4 was solved as a 3 -> 4 shift
    cases = tmp_path / "cases.csv"
    cases.write_text("shift_from,shift_to\n1,2\n1,2,3,4\n", encoding="utf-8")
    out = tmp_path / "r.csv"
    rc, _, err = run(capsys, "batch", cases, "-o", out)
    assert_cli_error(rc, err, "cases.csv", "line 3", "4 field(s)", "has 2")
    assert not out.exists()


def test_batch_duplicate_column_exits_2(tmp_path, capsys):
    cases = tmp_path / "cases.csv"
    cases.write_text("shift_from,shift_to,shift_to\n1,2,3\n", encoding="utf-8")
    rc, _, err = run(capsys, "batch", cases, "-o", tmp_path / "r.csv")
    assert_cli_error(rc, err, "shift_to", "twice")


def test_batch_semicolon_file_exits_2(tmp_path, capsys):
    cases = tmp_path / "cases.csv"
    cases.write_text("shift_from;shift_to;fork_force_n\n1;2;1500,5\n", encoding="utf-8")
    rc, _, err = run(capsys, "batch", cases, "-o", tmp_path / "r.csv")
    assert_cli_error(rc, err, "semicolon-separated", "decimal commas")


def test_batch_not_utf8_exits_2_without_codec_internals(tmp_path, capsys):
    cases = tmp_path / "cases.csv"
    cases.write_bytes(b"shift_from,shift_to,label\n1,2,\xe9\n")
    rc, _, err = run(capsys, "batch", cases, "-o", tmp_path / "r.csv")
    assert_cli_error(rc, err, "not UTF-8 text")


def test_force_table_with_extra_field_exits_2(tmp_path, capsys):
    # before: 0,1500,99 was read as 99 N at t = 1500 s
    table = tmp_path / "ramp.csv"
    table.write_text("time_s,force_n\n0,1500,99\n", encoding="utf-8")
    rc, _, err = run(capsys, "shift", "--force-table", table)
    assert_cli_error(rc, err, "ramp.csv", "line 2", "3 field(s)", "has 2")


def test_force_table_non_number_names_line(tmp_path, capsys):
    table = tmp_path / "ramp.csv"
    table.write_text("time_s,force_n\n0,1500\n0.5,x\n", encoding="utf-8")
    rc, _, err = run(capsys, "shift", "--force-table", table)
    assert_cli_error(rc, err, "ramp.csv", "line 3", "force_n", "'x'")


def test_two_row_force_table_file_is_read_as_rows(tmp_path, capsys):
    # a file names its columns, so two rows are unambiguous: 0 -> 3000 N over 10 ms
    table = tmp_path / "ramp.csv"
    table.write_text("time_s,force_n\n0,0\n0.01,3000\n", encoding="utf-8")
    rc, out, err = run(capsys, "shift", "--force-table", table, "--json", *sum(
        ([f"--{k.replace('_', '-')}", str(v)] for k, v in
         {"from": 1, "to": 2, "engine_rpm": 9000, "delta_rpm": 500}.items()), []))
    assert rc == 0, err
    r = simulate_shift(**FIG_5_4, fork_force_n={"time_s": [0, 0.01], "force_n": [0, 3000]}, traces=False)
    assert json.loads(out)["t_sync_s"] == pytest.approx(r.t_sync, rel=1e-9)


def test_batch_pass_through_columns_are_verbatim(tmp_path, capsys):
    # before: '007' -> 7, 'NA' -> empty, n_cones '1' -> '1.0'
    cases = tmp_path / "cases.csv"
    cases.write_text("case_id,shift_from,shift_to,n_cones,fork_force_n,note,count\n"
                     "007,1,2,1,1500,NA,3\n"
                     "010,1,2,3,2000,,4\n", encoding="utf-8")
    out = tmp_path / "r.csv"
    rc, _, err = run(capsys, "batch", cases, "-o", out)
    assert rc == 0, err
    columns, rows = read_rows(out)
    assert [r["case_id"] for r in rows] == ["007", "010"]
    assert [r["note"] for r in rows] == ["NA", ""]
    assert [r["n_cones"] for r in rows] == ["1", "3"]
    assert [r["count"] for r in rows] == ["3", "4"]
    assert [r["fork_force_n"] for r in rows] == ["1500", "2000"]
    assert [r["status"] for r in rows] == ["synced", "synced"]
    # the input columns are still read as numbers: more cones, shorter shift
    assert float(rows[1]["t_sync_s"]) < float(rows[0]["t_sync_s"])


def test_batch_reason_column_beside_status(tmp_path, capsys):
    cases = tmp_path / "cases.csv"
    cases.write_text("shift_from,shift_to,fork_force_n\n1,2,1500\n1,2,abc\n", encoding="utf-8")
    out = tmp_path / "r.csv"
    rc, _, err = run(capsys, "batch", cases, "-o", out, "--horizon", "0.01")
    assert rc == 0, err
    columns, rows = read_rows(out)
    assert columns.index("reason") == columns.index("status") + 1
    assert rows[0]["status"] == "not_synced_within_horizon"
    assert rows[0]["reason"] == "the speeds meet only after the horizon"
    assert rows[1]["status"] == "invalid" and rows[1]["reason"] == "invalid input"
    assert "fork_force_n" in rows[1]["error"]
    assert OUTPUT_COLUMNS[:2] == ("status", "reason")


def test_batch_and_shift_outputs_have_no_negative_zero(tmp_path, capsys):
    # delta_rpm = 0: synced at t = 0 with no energy; before, several energies read -0.0
    cases = tmp_path / "cases.csv"
    cases.write_text("shift_from,shift_to,engine_rpm,delta_rpm,fork_force_n\n"
                     "1,2,9000,0,1500\n2,1,2000,0,0\n1,2,9000,500,0\n", encoding="utf-8")
    out = tmp_path / "r.csv"
    rc, _, err = run(capsys, "batch", cases, "-o", out)
    assert rc == 0, err
    assert "-0.0" not in out.read_text(encoding="utf-8")
    _, rows = read_rows(out)
    assert rows[0]["status"] == "synced" and float(rows[0]["t_sync_s"]) == 0.0
    rc, text, err = run(capsys, "shift", "--delta-rpm", "-0", "--force", "-0.0", "--json")
    assert rc == 0, err
    assert "-0.0" not in text
    data = json.loads(text)
    assert all(not (isinstance(v, float) and v == 0 and str(v).startswith("-")) for v in data.values())


# --------------------------------------------------------------------------- force tables in Python

@pytest.mark.parametrize("table", [
    [(0, 1500), (1, 1500)],          # two (time, force) rows, or times (0, 1500) and forces (1, 1500)?
    ((0.0, 0.01), (0.0, 1500.0)),
    np.array([[0.0, 1500.0], [1.0, 1500.0]]),
])
def test_ambiguous_two_point_tables_are_refused(table):
    # before: [(0, 1500), (1, 1500)] was read as times (0, 1500) s and forces (1, 1500) N
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, fork_force_n=table, traces=False)
    assert_mentions(str(e.value), "ambiguous", "'time_s'", "'force_n'", "(n, 2)", "pair")


def test_unambiguous_table_forms_agree():
    times, forces = [0.0, 0.01, 1.0], [0.0, 1500.0, 1500.0]
    readme = simulate_shift(**FIG_5_4, fork_force_n=(times, forces), traces=False)  # README's example
    named = simulate_shift(**FIG_5_4, fork_force_n={"time_s": times, "force_n": forces}, traces=False)
    rows = simulate_shift(**FIG_5_4, fork_force_n=np.column_stack([times, forces]), traces=False)
    frame = simulate_shift(**FIG_5_4, fork_force_n=pd.DataFrame({"time_s": times, "force_n": forces}),
                           traces=False)
    assert readme.status == "synced" and readme.t_sync > T_FIG_5_4   # the ramp is slower than 1500 N at once
    for r in (named, rows, frame):
        assert r.t_sync == pytest.approx(readme.t_sync, rel=1e-12)


def test_two_point_table_in_named_form():
    step = {"time_s": [0.0, 1e-9], "force_n": [1500.0, 1500.0]}
    r = simulate_shift(**FIG_5_4, fork_force_n=step, traces=False)
    assert r.solver == "batched"       # issue 9: a table runs the batched event solver (was the ODE solver)
    assert r.t_sync == pytest.approx(T_FIG_5_4, rel=1e-6)


@pytest.mark.parametrize("table, parts", [
    ({"time_s": [0, 1], "forces_n": [1, 2]}, ("forces_n", "did you mean 'force_n'")),
    ({"time_s": [0, 1, 2]}, ("force_n",)),
    ({"time_s": ["0", "1", "2"], "force_n": [1, 2, 3]}, ("time_s", "text")),
    ({"time_s": [0, 1, 2], "force_n": [True, False, True]}, ("force_n", "boolean")),
    (np.zeros((3, 3)), ("shape (3, 3)", "(n, 2)")),
    ([1.0, 2.0, 3.0], ("not a force table",)),
])
def test_bad_table_shapes_and_types(table, parts):
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, fork_force_n=table, traces=False)
    assert_mentions(str(e.value), *parts)


# --------------------------------------------------------------------------- fork force upper bound

@pytest.mark.parametrize("solver", ["closed_form", "ode"])
@pytest.mark.parametrize("force", [1e18, 1e160, 100001.0])
def test_constant_force_above_bound_is_refused_by_both_solvers(solver, force):
    # before: 1e18 N gave t = 0 and E = -0 (ODE); 1e160 N gave negative drag energies (closed form)
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, fork_force_n=force, solver=solver, traces=False)
    assert_mentions(str(e.value), "fork_force_n", FORCE_RANGE)


def test_solvers_agree_at_the_bound():
    # the bound itself is a valid input and both solvers still agree there (solver cross-check)
    cf = simulate_shift(**FIG_5_4, fork_force_n=MAX_FORK_FORCE_N, solver="closed_form", traces=False)
    ode = simulate_shift(**FIG_5_4, fork_force_n=MAX_FORK_FORCE_N, solver="ode", traces=False)
    assert MAX_FORK_FORCE_N == 100e3
    assert cf.status == ode.status == "synced"
    assert cf.t_sync > 0 and ode.t_sync == pytest.approx(cf.t_sync, rel=1e-9)
    for e in (cf.energies, ode.energies):
        assert e.engine_drag_energy > 0 and e.car_drag_energy > 0 and e.cone_friction_energy > 0
    assert ode.energies.energy_dissipated == pytest.approx(cf.energies.energy_dissipated, rel=1e-9)


def test_force_table_and_function_above_bound_are_refused():
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, fork_force_n=([0.0, 0.01, 1.0], [0.0, 2e5, 1500.0]), traces=False)
    assert_mentions(str(e.value), "200000 N", "t = 0.01 s", FORCE_RANGE)
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, fork_force_n=lambda t: 1e18, traces=False)
    assert_mentions(str(e.value), "function", "1e+18", FORCE_RANGE)


def test_batch_force_above_bound_is_invalid():
    out = solve_batch({"shift_from": 1, "shift_to": 2, "fork_force_n": [1500.0, 1e18]})
    assert list(out["status"].astype(str)) == ["synced", "invalid"]
    assert_mentions(out["error"].iloc[1], "fork_force_n", "1e+18", FORCE_RANGE)


# --------------------------------------------------------------------------- batch data ownership

def test_batch_result_does_not_share_memory_with_the_input():
    rpm = np.array([9000.0, 8000.0])
    label = np.array([1, 2])
    out = solve_batch({"shift_from": 1, "shift_to": 2, "engine_rpm": rpm, "label": label})
    for name, arr in (("engine_rpm", rpm), ("label", label)):
        assert not np.shares_memory(out[name].to_numpy(), arr), name
    out.loc[0, "engine_rpm"] = 1.0
    out.loc[0, "label"] = 7
    assert rpm.tolist() == [9000.0, 8000.0] and label.tolist() == [1, 2]


def test_batch_dataframe_pass_through_columns_are_writable():
    # before: writing a pass-through column raised "assignment destination is read-only"
    cases = pd.DataFrame({"shift_from": [1, 1], "shift_to": [2, 2], "label": [5, 6],
                          "n": pd.array([1, None], dtype="Int64")})
    out = solve_batch(cases)
    out.loc[0, "label"] = 7
    out.loc[0, "shift_from"] = 3
    assert out["label"].tolist() == [7, 6]
    assert cases["label"].tolist() == [5, 6] and cases["shift_from"].tolist() == [1, 1]
    assert out["label"].dtype == np.int64 and str(out["n"].dtype) == "Int64"   # dtypes kept


# --------------------------------------------------------------------------- silent coercions

@pytest.mark.parametrize("kwargs, parts", [
    (dict(engine_rpm=9000 + 0j), ("engine_rpm", "complex")),
    (dict(engine_rpm=np.complex128(9000)), ("engine_rpm", "complex")),
    (dict(delta_rpm=np.timedelta64(500, "s")), ("delta_rpm", "time span")),
    (dict(fork_force_n=np.timedelta64(1500)), ("fork_force_n", "time span")),
    (dict(fork_force_n=datetime.timedelta(seconds=1)), ("fork_force_n", "time span")),
    (dict(fork_force_n=np.bool_(True)), ("fork_force_n", "boolean")),
    (dict(mu_cone=np.True_), ("mu_cone", "boolean")),
    (dict(horizon_s=True), ("horizon_s", "boolean")),
    (dict(horizon_s=np.timedelta64(5, "s")), ("horizon_s", "time span")),
])
def test_simulate_shift_refuses_coercible_non_numbers(kwargs, parts):
    with pytest.raises(InputError) as e:
        simulate_shift(**{**FIG_5_4, "fork_force_n": 1500, **kwargs}, traces=False)
    assert_mentions(str(e.value), *parts)


@pytest.mark.parametrize("returned, kind", [("1500", "text"), (True, "boolean"), (1500 + 0j, "complex")])
def test_force_function_must_return_a_number(returned, kind):
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, fork_force_n=lambda t: returned, traces=False)
    assert_mentions(str(e.value), "function", kind, FORCE_RANGE)


@pytest.mark.parametrize("column, kind", [
    (np.array([1500 + 0j, 2000 + 0j]), "complex"),
    (np.array([1500, 2000], dtype="timedelta64[ns]"), "time span"),
    (np.array([True, False]), "boolean"),
    (np.array([1500.0, True], dtype=object), "boolean"),
    (np.array([1500.0, datetime.timedelta(seconds=1)], dtype=object), "time span"),
    (np.array([1500.0, 2000 + 0j], dtype=object), "complex"),
])
def test_batch_refuses_coercible_non_numbers(column, kind):
    out = solve_batch({"shift_from": 1, "shift_to": 2, "fork_force_n": column})
    bad = out["status"].astype(str) == "invalid"
    assert bad.iloc[1]
    assert_mentions(out["error"].iloc[1], "fork_force_n", kind)
    if column.dtype != object:     # a typed column is wrong in every row
        assert bad.all()
    else:
        assert out["status"].iloc[0] == "synced"


def test_closed_form_with_time_varying_force_is_an_error():
    # before: solver="closed_form" switched silently to the ODE solver
    for force in (([0.0, 0.01, 1.0], [0.0, 1500.0, 1500.0]), lambda t: 1500.0):
        with pytest.raises(InputError) as e:
            simulate_shift(**FIG_5_4, fork_force_n=force, solver="closed_form", traces=False)
        assert_mentions(str(e.value), "closed_form", "constant", "'ode'")


@pytest.mark.parametrize("cases", [
    {"shift_from": [[1, 2], [3]], "shift_to": [2, 3]},
    {"shift_from": [1, 1], "shift_to": [2, 2], "fork_force_n": [1500, [1, 2]]},
])
def test_batch_ragged_lists_are_a_clear_error(cases):
    with pytest.raises(InputError) as e:
        solve_batch(cases)
    assert_mentions(str(e.value), "ragged", "one number per case")


def test_batch_empty_cell_is_named_as_empty(tmp_path, capsys):
    # before: "shift_from = nan (missing or not a number)"
    cases = tmp_path / "cases.csv"
    cases.write_text("shift_from,shift_to\n1,2\n,2\n", encoding="utf-8")
    out = tmp_path / "r.csv"
    rc, _, err = run(capsys, "batch", cases, "-o", out)
    assert rc == 0
    assert "row 2 (line 3): shift_from is empty" in err
    _, rows = read_rows(out)
    assert rows[1]["status"] == "invalid" and rows[1]["shift_from"] == ""
    assert_mentions(rows[1]["error"], "shift_from is empty", "[1, 7]")


def test_numpy_scalars_are_numbers():
    r = simulate_shift(shift_from=np.int64(1), shift_to=2, engine_rpm=np.float32(9000), delta_rpm=500,
                       fork_force_n=np.array(1500.0), horizon_s=np.float64(10.0), traces=False)
    assert r.t_sync == pytest.approx(T_FIG_5_4, rel=1e-6)


def test_check_scalar_shows_numpy_values_as_numbers():
    """Messages never show numpy internals such as ``np.float64(nan)`` (issue 8, Messages)."""
    import numpy as np

    from synchrosim.errors import InputError, check_scalar

    with pytest.raises(InputError) as e:
        check_scalar("horizon_s", np.float64("nan"), lo=0.0, lo_open=True, unit="s")
    assert "np." not in str(e.value) and "horizon_s = nan s" in str(e.value)
    with pytest.raises(InputError) as e:
        check_scalar("n_points", np.float64(2.5), lo=2, integer=True)
    assert "np." not in str(e.value) and "2.5 is not a whole number" in str(e.value)
    for bad in (True, 1 + 2j, np.bool_(True), np.complex128(1)):
        with pytest.raises(InputError, match="is not a number"):
            check_scalar("x", bad, lo=0.0)
    assert check_scalar("x", np.int64(3), lo=0) == 3.0
