"""Bad input through the Python API: every mistake gets a clear message.

A message must name the parameter, the value given and the allowed range.
``simulate_shift`` raises :class:`synchrosim.InputError` (a ``ValueError``);
``solve_batch`` marks a bad row ``invalid`` with a message in ``error`` and
still solves the other rows.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pandas as pd
import pytest

import synchrosim
from synchrosim import InputError, ParameterError, SynchrosimError, simulate_shift, solve_batch
from synchrosim.api import INPUT_COLUMNS, OUTPUT_COLUMNS

NAN = float("nan")
FIG_5_4 = dict(shift_from=1, shift_to=2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500)
T_FIG_5_4 = 0.0336495  # s, thesis Fig. 5-4 (the closed form gives 33.6495 ms)


def _message(exc_info) -> str:
    return str(exc_info.value)


def assert_mentions(message: str, *parts: str) -> None:
    for part in parts:
        assert part in message, f"{part!r} not in message {message!r}"


# --------------------------------------------------------------------------- error classes

def test_error_classes_are_value_errors():
    assert issubclass(InputError, ValueError)
    assert issubclass(ParameterError, ValueError)
    assert issubclass(InputError, SynchrosimError)
    assert issubclass(ParameterError, SynchrosimError)
    assert synchrosim.InputError is InputError


# --------------------------------------------------------------------------- simulate_shift

def test_zero_force_is_valid():
    r = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=0)
    # with no fork force only the drags act; the speeds still meet (engine drag is larger)
    assert r.status == "synced"
    assert r.t_sync > T_FIG_5_4
    assert r.inputs["fork_force_n"] == 0.0


def test_reference_case_is_valid():
    r = simulate_shift(**FIG_5_4)
    assert r.status == "synced"
    assert r.t_sync == pytest.approx(T_FIG_5_4, rel=1e-6)


@pytest.mark.parametrize("kwargs, parts", [
    # name, value, allowed range
    (dict(fork_force_n=-5), ("fork_force_n", "-5", "[0, 100000] N")),
    (dict(fork_force_n=-1e-9), ("fork_force_n", "-1e-09", "[0, 100000] N")),
    (dict(fork_force_n=NAN), ("fork_force_n", "nan", "[0, 100000] N")),
    (dict(fork_force_n=math.inf), ("fork_force_n", "inf", "[0, 100000] N")),
    (dict(cone_diameter_mm=0), ("cone_diameter_mm", "0", "> 0 mm")),
    (dict(cone_diameter_mm=-84.1), ("cone_diameter_mm", "-84.1", "> 0 mm")),
    (dict(cone_diameter_mm=NAN), ("cone_diameter_mm", "nan", "> 0 mm")),
    (dict(mu_cone=0), ("mu_cone", "0", "> 0")),
    (dict(mu_cone=-0.1), ("mu_cone", "-0.1", "> 0")),
    (dict(mu_cone=NAN), ("mu_cone", "nan", "> 0")),
    (dict(engine_rpm=0), ("engine_rpm", "0", "(0, 100000] rpm")),
    (dict(engine_rpm=-9000), ("engine_rpm", "-9000", "(0, 100000] rpm")),
    (dict(engine_rpm=math.inf), ("engine_rpm", "inf", "(0, 100000] rpm")),
    (dict(delta_rpm=-1), ("delta_rpm", "-1", "[0, 100000] rpm")),
    (dict(delta_rpm=NAN), ("delta_rpm", "nan", "[0, 100000] rpm")),
    (dict(n_cones=0), ("n_cones", "0", "[1, 8]")),
    (dict(n_cones=2.5), ("n_cones", "2.5", "[1, 8]")),
    (dict(shift_from=9, shift_to=2), ("shift_from", "9", "[1, 7]")),
    (dict(shift_from=0, shift_to=2), ("shift_from", "0", "[1, 7]")),
    (dict(shift_from=-1, shift_to=2), ("shift_from", "-1", "[1, 7]")),
    (dict(shift_from=1, shift_to=8), ("shift_to", "8", "[1, 7]")),
    (dict(shift_from=1.5, shift_to=2), ("shift_from", "1.5", "[1, 7]")),
    (dict(horizon_s=0), ("horizon_s", "0", "> 0 s")),
    (dict(horizon_s=-1), ("horizon_s", "-1", "> 0 s")),
    (dict(horizon_s=NAN), ("horizon_s", "nan", "> 0 s")),
])
def test_simulate_shift_out_of_range(kwargs, parts):
    args = {**FIG_5_4, **kwargs}
    with pytest.raises(InputError) as e:
        simulate_shift(**args)
    assert_mentions(_message(e), *parts)


def test_same_gear_twice():
    with pytest.raises(InputError) as e:
        simulate_shift(2, 2, engine_rpm=5000, delta_rpm=200, fork_force_n=1000)
    assert_mentions(_message(e), "shift_from", "shift_to", "2", "[1, 7]")


def test_downshift_deficit_at_or_above_target_speed():
    # 2 -> 1 at 1000 rpm: the target engine speed is 1000 * 3.077 / 2.185 = 1408.24 rpm
    with pytest.raises(InputError) as e:
        simulate_shift(2, 1, engine_rpm=1000, delta_rpm=1500, fork_force_n=1000)
    assert_mentions(_message(e), "delta_rpm", "1500", "1408.24")


@pytest.mark.parametrize("kwargs, name, shown", [
    (dict(shift_from="1"), "shift_from", "'1'"),
    (dict(engine_rpm="9000"), "engine_rpm", "'9000'"),
    (dict(mu_cone=None, n_cones=True), "n_cones", "True"),
    (dict(fork_force_n="abc"), "fork_force_n", "'abc'"),
    (dict(fork_force_n=True), "fork_force_n", "True"),
    (dict(horizon_s="abc"), "horizon_s", "'abc'"),
])
def test_simulate_shift_non_numeric(kwargs, name, shown):
    with pytest.raises(InputError) as e:
        simulate_shift(**{**FIG_5_4, **kwargs})
    assert_mentions(_message(e), name, shown)


def test_unknown_solver():
    with pytest.raises(InputError) as e:
        simulate_shift(**FIG_5_4, solver="rk4")
    assert_mentions(_message(e), "solver", "'rk4'", "closed_form", "ode")


@pytest.mark.parametrize("table, parts", [
    (([0.0, 0.1], [1.0, 2.0, 3.0]), ("2 times", "3 forces")),
    # two-point tables must be named: a pair of two 2-point sequences is ambiguous (issue 8)
    ({"time_s": [0.0, 0.1], "force_n": [1500.0, -2.0]}, ("-2", "[0, 100000] N")),
    ({"time_s": [0.0, 0.0], "force_n": [1500.0, 1500.0]}, ("times_s", "increasing")),
    ({"time_s": [0.0, NAN], "force_n": [1500.0, 1500.0]}, ("NaN",)),
    (([], []), ("empty",)),
])
def test_bad_force_table(table, parts):
    with pytest.raises(InputError) as e:
        simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=table)
    assert_mentions(_message(e), "force", *parts)


def test_force_function_returning_negative_value():
    with pytest.raises(InputError) as e:
        simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=lambda t: -1.0)
    assert_mentions(_message(e), "-1", "[0, 100000] N")


def test_unknown_parameter_set_name():
    with pytest.raises(ParameterError) as e:
        simulate_shift(**FIG_5_4, params="antonini2017")
    assert_mentions(_message(e), "antonini2017", "did you mean 'antonini2016'")


# --------------------------------------------------------------------------- solve_batch

CASES_CSV = """\
shift_from,shift_to,engine_rpm,delta_rpm,fork_force_n,mu_cone,cone_diameter_mm,label
1,2,9000,500,1500,0.1,84.1,good
1,2,9000,500,abc,0.1,84.1,text force
1,2,9000,500,-1,0.1,84.1,negative force
1,2,9000,500,,0.1,84.1,empty force
9,2,9000,500,1500,0.1,84.1,gear 9
3,3,9000,500,1500,0.1,84.1,same gear
1,2,9000,500,1500,0,84.1,zero mu
1,2,9000,500,1500,0.1,-84.1,negative diameter
1,2,9000,500,1500,0.1,nan,nan diameter
2,1,2000,100,2000,0.1,84.1,good downshift
"""


@pytest.fixture(scope="module")
def mixed_batch():
    cases = pd.read_csv(io.StringIO(CASES_CSV))
    return cases, solve_batch(cases)


def test_batch_one_row_per_case_and_columns(mixed_batch):
    cases, out = mixed_batch
    assert len(out) == len(cases)
    assert list(out.columns) == list(cases.columns) + list(OUTPUT_COLUMNS)
    assert list(out["label"]) == list(cases["label"])  # pass-through column kept, in order


def test_batch_invalid_rows_are_marked_and_others_solved(mixed_batch):
    _, out = mixed_batch
    status = list(out["status"].astype(str))
    assert status == ["synced"] + ["invalid"] * 8 + ["synced"]
    good = out.iloc[[0, -1]]
    assert (good["error"] == "").all()
    assert good["t_sync_s"].iloc[0] == pytest.approx(T_FIG_5_4, rel=1e-6)
    # the good rows agree with simulate_shift
    r = simulate_shift(2, 1, engine_rpm=2000, delta_rpm=100, fork_force_n=2000, traces=False)
    assert good["t_sync_s"].iloc[1] == pytest.approx(r.t_sync, rel=1e-9)
    bad = out.iloc[1:-1]
    assert (bad["error"].str.len() > 0).all()
    for col in ("t_sync_s", "omega_gear_end_rad_s", "energy_dissipated_j"):
        assert bad[col].isna().all(), col


@pytest.mark.parametrize("row, parts", [
    (1, ("fork_force_n", "abc")),
    (2, ("fork_force_n", "-1", "[0, 100000] N")),
    (3, ("fork_force_n",)),
    (4, ("shift_from", "9", "[1, 7]")),
    (5, ("shift_from", "shift_to", "3")),
    (6, ("mu_cone", "0", "> 0")),
    (7, ("cone_diameter_mm", "-84.1", "> 0 mm")),
    (8, ("cone_diameter_mm", "nan", "> 0 mm")),
])
def test_batch_error_messages(mixed_batch, row, parts):
    _, out = mixed_batch
    assert_mentions(out["error"].iloc[row], *parts)


def test_batch_non_numeric_cell_message_gives_range(mixed_batch):
    # "every bad input gets a message naming the parameter, the value and the allowed range"
    _, out = mixed_batch
    assert_mentions(out["error"].iloc[1], "fork_force_n", "'abc'", "[0, 100000] N")


def test_batch_non_numeric_cell_from_mapping_is_shown_plainly():
    # the message must show the cell as the user wrote it, not numpy's repr np.str_('abc')
    out = solve_batch({"shift_from": [1, 1], "shift_to": [2, 2], "fork_force_n": ["1500", "abc"]})
    assert list(out["status"].astype(str)) == ["synced", "invalid"]
    msg = out["error"].iloc[1]
    assert_mentions(msg, "fork_force_n", "'abc'")
    assert "np.str_" not in msg


def test_batch_numeric_strings_are_accepted():
    out = solve_batch({"shift_from": ["1", "1"], "shift_to": [2, 2], "fork_force_n": ["1500", " 1.5e3 "],
                       "engine_rpm": 9000, "delta_rpm": 500})
    assert list(out["status"].astype(str)) == ["synced", "synced"]
    assert out["t_sync_s"].to_numpy() == pytest.approx([T_FIG_5_4, T_FIG_5_4], rel=1e-6)


def test_batch_mismatched_lengths_raise():
    with pytest.raises(InputError) as e:
        solve_batch({"shift_from": [1, 2], "shift_to": [2, 3, 4]})
    assert_mentions(_message(e), "shift_from", "2", "shift_to", "3")


def test_batch_mismatched_optional_column_raises():
    with pytest.raises(InputError) as e:
        solve_batch({"shift_from": [1, 1, 1], "shift_to": [2, 2, 2], "fork_force_n": [1000.0, 2000.0]})
    assert_mentions(_message(e), "fork_force_n", "2", "3")


def test_batch_length_one_column_broadcasts_or_is_rejected_cleanly():
    # A scalar broadcasts; a length-1 list must either broadcast too or raise InputError,
    # never an internal pandas error.
    cases = {"shift_from": [1], "shift_to": [2, 2, 2], "fork_force_n": [1000.0, 1500.0, 2000.0]}
    try:
        out = solve_batch(cases)
    except InputError as e:
        assert_mentions(str(e), "shift_from")
    else:
        assert len(out) == 3
        assert (out["status"].astype(str) == "synced").all()


def test_batch_scalar_broadcasts():
    out = solve_batch({"shift_from": 1, "shift_to": [2, 2], "fork_force_n": [1500.0, 3000.0],
                       "engine_rpm": 9000, "delta_rpm": 500})
    assert len(out) == 2
    assert out["t_sync_s"].iloc[0] == pytest.approx(T_FIG_5_4, rel=1e-6)
    assert out["t_sync_s"].iloc[1] < out["t_sync_s"].iloc[0]


def test_batch_missing_required_column():
    with pytest.raises(InputError) as e:
        solve_batch({"shift_to": [2], "fork_force_n": [1500]})
    assert_mentions(_message(e), "shift_from")


def test_batch_two_dimensional_column():
    with pytest.raises(InputError) as e:
        solve_batch({"shift_from": [[1, 1]], "shift_to": [[2, 2]]})
    assert_mentions(_message(e), "shift_from", "one-dimensional")


def test_batch_wrong_container_type():
    with pytest.raises(InputError) as e:
        solve_batch([[1, 2], [2, 3]])
    assert_mentions(_message(e), "DataFrame", "list")


@pytest.mark.parametrize("horizon, shown", [(0, "0"), (-1, "-1"), (NAN, "nan")])
def test_batch_bad_horizon(horizon, shown):
    with pytest.raises(InputError) as e:
        solve_batch({"shift_from": [1], "shift_to": [2]}, horizon_s=horizon)
    assert_mentions(_message(e), "horizon_s", shown, "> 0 s")


def test_batch_all_rows_invalid_still_returns_a_table():
    out = solve_batch({"shift_from": [0, 9], "shift_to": [2, 2], "fork_force_n": [-1.0, NAN]})
    assert len(out) == 2
    assert (out["status"].astype(str) == "invalid").all()
    assert out["t_sync_s"].isna().all()
    assert (out["error"].str.len() > 0).all()


def test_batch_only_first_problem_reported_per_row():
    out = solve_batch({"shift_from": [9], "shift_to": [2], "fork_force_n": [-1.0]})
    msg = out["error"].iloc[0]
    assert msg.count(" = ") == 1  # one clear message, not a pile
    assert msg


def test_batch_empty_table():
    out = solve_batch(pd.DataFrame({"shift_from": pd.Series([], dtype=int),
                                    "shift_to": pd.Series([], dtype=int)}))
    assert len(out) == 0
    assert list(out.columns) == ["shift_from", "shift_to"] + list(OUTPUT_COLUMNS)


def test_input_columns_are_the_simulate_shift_keywords():
    # the batch columns and simulate_shift's keywords must stay the same names
    import inspect

    sig = inspect.signature(simulate_shift).parameters
    for name in INPUT_COLUMNS:
        assert name in sig, name
