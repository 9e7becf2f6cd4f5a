"""Issue 8, the test-rig workflow (thesis Sections 2-4): no silent wrong answer at its edges.

A record that cannot identify the spindle ends with ``success`` False and the
reason in the user's terms (never an interval of +- 0); extreme records and
starts give a clear error or a graceful failure; messages name the real cause;
the report's text follows its numbers; legends stay clear of the data.
"""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest
import scipy.io
import scipy.sparse

from synchrosim.errors import InputError
from synchrosim.rig import (identify, identify_runs, load_record, record_from_arrays, synth_engagement, synth_pull,
                            validate_engagement, write_record)
from synchrosim.rig import identification as ident_mod
from cli_helpers import call

INTERNALS = re.compile(r"np\.float64|np\.int64|array\(|index out of range|codec|Traceback|dtype\(|<U\d|"
                       r"\[\('|NoneType|object has no attribute")


def assert_no_internals(text):
    assert not INTERNALS.search(text), text


@pytest.fixture(scope="module")
def pull():
    return synth_pull("low", seed=1)


def _like(rec, force=None, omega=None, time=None):
    return record_from_arrays(rec.time_s if time is None else time, rec.force_n if force is None else force,
                              rec.omega_rad_s if omega is None else omega, spindle_diameter=rec.spindle_diameter)


def _not_identified(fit, match):
    assert fit.success is False, fit.summary()
    assert re.search(match, fit.message), fit.message
    assert np.all(np.isnan(fit.estimates)) and np.all(np.isnan(fit.half_widths))
    text = fit.summary()
    assert "NOT IDENTIFIED" in text and "+-" not in text and "± 0" not in text
    d = fit.to_dict()
    assert d["success"] is False and d["message"] == fit.message
    assert d["inertia_kg_m2"] is None and d["inertia_ci95_kg_m2"] is None
    json.dumps(d)
    assert_no_internals(fit.message)


# --------------------------------------------------------------------------- identification that cannot identify

@pytest.mark.parametrize("level", [5.0, 0.0])
def test_constant_speed_record_is_not_identified(pull, level):
    # a stuck speed sensor: used to report inertia 6.5e11 +- 0 with success true
    fit = identify(_like(pull, omega=np.full(pull.n_samples, level)))
    _not_identified(fit, "no speed change")


@pytest.mark.parametrize("n", [100, 10_000])
def test_constant_speed_with_sensor_noise_is_not_identified(n):
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, n)
    rec = record_from_arrays(t, 10.0 + rng.standard_normal(n), 12.0 + 0.05 * rng.standard_normal(n))
    _not_identified(identify(rec), r"no speed change: the measured speed stays at 12(\.\d+)? rad/s")


def test_a_noisy_pull_is_still_identified_with_honest_intervals():
    # speed noise of 4 rad/s on a 25 rad/s pull: wide intervals, not a refusal; the Coulomb torque
    # driven to zero keeps a finite interval (its sensitivity is taken in natural units)
    fit = identify(synth_pull("low", seed=1, speed_noise_rad_s=4.0))
    assert fit.success, fit.message
    assert np.all(np.isfinite(fit.half_widths)) and np.all(fit.half_widths > 0)
    assert abs(fit.inertia - 0.0429) <= fit.inertia_ci95 * 1.5            # Table 1, gearbox disengaged


def test_reversed_force_sign_is_not_identified(pull):
    # used to report J = 1.9e13 and '+- 0'
    _not_identified(identify(_like(pull, force=-pull.force_n)), "force and speed of opposite sign")


def test_both_signs_reversed_is_the_same_spindle(pull):
    # Eq. (9) is odd in (tau, w): pulling and turning the other way identifies the same J, D, tau_C
    good = identify(pull)
    both = identify(_like(pull, force=-pull.force_n, omega=-pull.omega_rad_s))
    assert both.success
    assert np.allclose(both.estimates, good.estimates, rtol=1e-6)


def test_a_record_without_a_pull_is_not_identified(pull):
    # the coast-down alone: Eq. (9) with tau_in = 0 depends on D/J and tau_C/J only
    n = pull.n_samples
    tail = slice(2 * n // 3, n)
    rec = record_from_arrays(pull.time_s[tail], pull.force_n[tail], pull.omega_rad_s[tail])
    _not_identified(identify(rec), "no pull")


def test_a_record_that_leaves_the_inertia_undetermined_is_not_identified(pull):
    # the last instants of the release and the coast-down: the 95 % interval of J reaches below zero
    k = int(np.flatnonzero(pull.force_n > 1.0)[-1])               # the last sample with the string taut
    rec = record_from_arrays(pull.time_s[k:], pull.force_n[k:], pull.omega_rad_s[k:])
    _not_identified(identify(rec), "does not determine the inertia")


def test_rank_deficient_and_ill_conditioned_jacobians_are_named():
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal(200), rng.standard_normal(200)
    dead = np.column_stack([a, b, np.zeros(200)])
    assert "Coulomb torque" in ident_mod._conditioning_problem(dead, False)
    tied = np.column_stack([a, b, a + 1e-7 * rng.standard_normal(200)])
    msg = ident_mod._conditioning_problem(tied, False)
    assert "cannot tell the inertia and the Coulomb torque apart" in msg and "condition number" in msg
    assert ident_mod._conditioning_problem(np.column_stack([a, b, rng.standard_normal(200)]), False) is None


def test_zero_standard_errors_end_the_fit(pull, monkeypatch):
    real = ident_mod._covariance

    def zero(*args, **kw):
        cov, sv, sn = real(*args, **kw)
        return np.zeros_like(cov), sv, sn

    monkeypatch.setattr(ident_mod, "_covariance", zero)
    _not_identified(identify(pull), "standard error is zero")


def test_non_finite_standard_errors_end_the_fit(pull, monkeypatch):
    real = ident_mod._covariance

    def inf(*args, **kw):
        cov, sv, sn = real(*args, **kw)
        return np.full_like(cov, np.inf), sv, sn

    monkeypatch.setattr(ident_mod, "_covariance", inf)
    _not_identified(identify(pull), "standard error is not finite")


def test_a_fit_that_does_not_converge_says_so(pull):
    _not_identified(identify(pull, max_nfev=2), "did not converge within 2 model evaluations")


def test_runs_summary_leaves_out_the_runs_not_identified(pull):
    stuck = _like(pull, omega=np.full(pull.n_samples, 5.0))
    good = identify(pull)
    s = identify_runs([stuck, pull])
    assert not s.success and len(s.identified) == 1
    assert np.allclose(s.estimates, good.estimates) and np.allclose(s.half_widths, good.half_widths)
    d = s.to_dict()["summary"]
    assert d["success"] is False and d["n_identified"] == 1 and "left out" in d["ci_method"]
    none = identify_runs([stuck, stuck])
    assert np.all(np.isnan(none.estimates)) and "none could be identified" in none.summary()


def test_identical_runs_never_give_an_interval_of_zero(pull, tmp_path, capsys):
    path = write_record(pull, tmp_path / "run.csv")
    s = identify_runs([pull, pull])
    assert np.all(s.half_widths > 0) and np.allclose(s.half_widths, s.runs[0].half_widths)
    assert "agree exactly" in s.method
    rc, out, _ = call(capsys, "rig", "identify", path, path)
    assert rc == 0 and not re.search(r"\+- 0(\s|$)", out)


def test_engagement_refuses_an_identification_that_failed(pull):
    failed = identify(_like(pull, omega=np.full(pull.n_samples, 5.0)))
    with pytest.raises(InputError, match="did not identify the spindle.*no speed change"):
        validate_engagement(synth_engagement("low", 1, seed=2), 1, failed)


# --------------------------------------------------------------------------- the command line

def test_cli_constant_speed_record_exits_2_and_its_json_says_success_false(pull, tmp_path, capsys):
    path = write_record(_like(pull, omega=np.full(pull.n_samples, 5.0)), tmp_path / "stuck.csv")
    rc, out, err = call(capsys, "rig", "identify", path, "--json")
    assert rc == 2
    data = json.loads(out)
    run = data["runs"][0]
    assert run["success"] is False and "no speed change" in run["message"]
    assert run["inertia_kg_m2"] is None and run["inertia_ci95_kg_m2"] is None
    assert data["summary"]["success"] is False and data["summary"]["n_identified"] == 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "could not be identified: no speed change" in lines[0]
    assert_no_internals(err)
    rc, out, err = call(capsys, "rig", "identify", path)
    assert rc == 2 and "NOT IDENTIFIED" in out and "+-" not in out and "± 0" not in out


def test_cli_reports_the_good_runs_and_exits_2_for_the_bad_one(pull, tmp_path, capsys):
    bad = write_record(_like(pull, force=-pull.force_n), tmp_path / "reversed.mat")
    good = write_record(pull, tmp_path / "good.csv")
    rc, out, err = call(capsys, "rig", "identify", bad, good, "--json")
    assert rc == 2
    runs = json.loads(out)["runs"]
    assert [r["success"] for r in runs] == [False, True]
    assert "opposite sign" in runs[0]["message"] and runs[1]["inertia_kg_m2"] > 0
    assert "reversed.mat" in err and "good.csv" not in err


def test_cli_tiny_initial_guess_is_only_a_start(pull, tmp_path, capsys):
    # --initial 1e-100: used to overflow inside the optimizer (traceback, RuntimeWarning spam)
    path = write_record(pull, tmp_path / "run.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rc, out, err = call(capsys, "rig", "identify", path, "--json", "--initial", 1e-100, 1e-100, 1e-100)
    assert rc == 0, err
    assert err == ""
    run = json.loads(out)["runs"][0]
    ref = identify(load_record(path))
    assert run["success"] is True and run["start_source"].startswith("data")
    assert run["inertia_kg_m2"] == pytest.approx(ref.inertia, rel=1e-6)


@pytest.mark.parametrize("initial", [(1e-300, 1e-300, 1e-300), (1e300, 1e300, 1e300), (1e-100, 1.0, 1e100)])
def test_extreme_starts_give_the_data_optimum_without_warnings(pull, initial):
    ref = identify(pull)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = identify(pull, initial=initial)
    assert fit.success and np.allclose(fit.estimates, ref.estimates, rtol=1e-6)


@pytest.mark.parametrize("force_scale,speed_scale", [(1e5, 1e4), (1e-150, 1.0), (1.0, 1e-6)])
def test_covariance_of_extreme_records_does_not_overflow(pull, force_scale, speed_scale):
    # Eq. (9) scaled: tau -> a tau, w -> b w gives J, D, tau_C -> (a/b) J, (a/b) D, a tau_C, with the
    # same relative intervals; the covariance used to overflow to NaN (or underflow to +- 0)
    ref = identify(pull)
    rec = _like(pull, force=pull.force_n * force_scale, omega=pull.omega_rad_s * speed_scale)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = identify(rec)
    assert fit.success, fit.message
    ratio = force_scale / speed_scale
    expected = ref.estimates * np.array([ratio, ratio, force_scale])
    assert np.allclose(fit.estimates, expected, rtol=1e-4)
    assert np.allclose(fit.half_widths / fit.estimates, ref.half_widths / ref.estimates, rtol=1e-3)


def test_records_beyond_any_rig_are_refused_naming_the_column(pull):
    with pytest.raises(InputError, match=r"column 'force_n' holds \S+ N at row \d+, beyond the 1e\+07 N"):
        _like(pull, force=pull.force_n * 1e150)
    with pytest.raises(InputError, match="column 'omega_rad_s' holds .* rad/s .* beyond the 1e\\+06 rad/s"):
        _like(pull, omega=pull.omega_rad_s * 1e150)


@pytest.mark.parametrize("opt,value,match", [("--spindle-diameter", 1e300, "not a plausible spindle diameter"),
                                             ("--sensor-ratio", 1e-300, "not a plausible sensor-to-spindle")])
def test_absurd_rig_geometry_is_refused(pull, tmp_path, capsys, opt, value, match):
    path = write_record(pull, tmp_path / "run.mat")
    rc, _, err = call(capsys, "rig", "identify", path, opt, value)
    assert rc == 2 and match in err and "Traceback" not in err


def test_plot_folder_that_is_a_file_is_refused_before_the_fit(pull, tmp_path, capsys):
    path = write_record(pull, tmp_path / "run.csv")
    rc, _, err = call(capsys, "rig", "identify", path, "--plot", path)
    assert rc == 2 and "is a file; give a folder" in err


# --------------------------------------------------------------------------- messages naming the real cause

def test_sparse_mat_matrix_is_named(pull, tmp_path):
    data = np.column_stack([pull.time_s, pull.force_n, np.zeros(pull.n_samples), pull.omega_rad_s / 0.3429])
    scipy.io.savemat(tmp_path / "sparse.mat", {"data": scipy.sparse.csc_matrix(data)})
    with pytest.raises(InputError, match=r"'data' is a sparse matrix; save it as a full one .*full\(data\)"):
        load_record(tmp_path / "sparse.mat")


def test_absurdly_small_time_step_is_named(pull, tmp_path):
    with pytest.raises(InputError, match=r"the time step is 2e-11 s .*is the time column in seconds"):
        _like(pull, time=pull.time_s * 1e-9)
    p = tmp_path / "ns.csv"
    p.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(f"{i * 1e-9},1,{i}" for i in range(12)) + "\n")
    with pytest.raises(InputError, match=r"record '.*ns\.csv': the time step is 1e-09 s"):
        load_record(p)


@pytest.mark.parametrize("name,near", [("lwo", "low"), ("hihg", "high"), ("medium", None)])
def test_unknown_lathe_configuration_lists_table_1(name, near):
    for fn in (lambda: synth_pull(name), lambda: validate_engagement(synth_engagement("low", 1, seed=1), 1, name)):
        with pytest.raises(InputError) as e:
            fn()
        msg = str(e.value)
        assert f"'{name}'" in msg and "low = gearbox disengaged" in msg and "high = gearbox engaged" in msg
        assert (f"did you mean '{near}'?" in msg) if near else ("did you mean" not in msg)


@pytest.mark.parametrize("value", [5, None, [1], {"a": 1}, 1.5])
def test_configuration_that_is_not_a_name_is_an_input_error(value):
    for fn in (lambda: synth_pull(value), lambda: validate_engagement(synth_engagement("low", 1, seed=1), 1, value)):
        with pytest.raises(InputError, match="not a Table 1 configuration"):
            fn()


def test_configuration_names_ignore_case_and_blanks():
    rec = synth_engagement("high", 1, seed=1)
    a = validate_engagement(rec, 1, "high")
    b = validate_engagement(rec, 1, " HIGH ")
    assert a.t_sync_simulated == b.t_sync_simulated and b.configuration_name == "high"


def test_csv_record_row_with_an_extra_field_names_file_line_and_counts(tmp_path):
    p = tmp_path / "extra.csv"
    rows = [f"{0.02 * i:.2f},{1.0 + i},{0.5 * i}" for i in range(12)]
    rows[4] = "0.08,1500,99,4"                       # used to shift the values by one column
    p.write_text("# a comment\ntime_s,force_n,omega_rad_s\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match=r"record '.*extra\.csv', line 7: 4 field\(s\), but the header \(line 2\) "
                                         r"has 3"):
        load_record(p)
    rows[4] = "0.08,1500"
    p.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match=r"line 6: 2 field\(s\), but the header \(line 1\) has 3"):
        load_record(p)


def test_cli_refuses_a_csv_record_with_an_extra_field(tmp_path, capsys):
    p = tmp_path / "extra.csv"
    rows = [f"{0.02 * i:.2f},{1.0 + i},{0.5 * i}" for i in range(12)]
    rows[2] += ","                                   # a trailing comma is a field
    p.write_text("time_s,force_n,omega_rad_s\n" + "\n".join(rows) + "\n")
    rc, out, err = call(capsys, "rig", "identify", p, "--json")
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "extra.csv', line 4: 4 field(s), but the header (line 1) has 3" in lines[0]


def test_csv_messages_name_the_file_line(tmp_path):
    p = tmp_path / "nan.csv"
    rows = [f"{0.02 * i:.2f},{'nan' if i == 3 else 1.0},{i}" for i in range(12)]
    p.write_text("# comment\n# comment\ntime_s,force_n,omega_rad_s\n" + "\n".join(rows) + "\n")
    with pytest.raises(InputError, match=r"column 'force_n' has 1 missing .* row 4 \(line 7\): missing \(NaN\)"):
        load_record(p)


@pytest.mark.parametrize("make", [
    lambda p: p.write_bytes(scipy.io.savemat.__doc__.encode()[:0] + b"MATLAB 5.0 MAT-file" + bytes(120)),
    lambda p: p.write_bytes(b"\x00" * 10),
])
def test_damaged_mat_files_do_not_show_scipy_internals(tmp_path, make):
    p = tmp_path / "bad.mat"
    make(p)
    with pytest.raises(InputError) as e:
        load_record(p)
    assert "not a readable MAT file (damaged, truncated" in str(e.value)
    assert_no_internals(str(e.value))


def test_truncated_mat_file_does_not_say_index_out_of_range(pull, tmp_path):
    p = write_record(pull, tmp_path / "run.mat")
    p.write_bytes(p.read_bytes()[:100])
    with pytest.raises(InputError) as e:
        load_record(p)
    assert_no_internals(str(e.value))


@pytest.mark.parametrize("content,what", [({"a": 1}, "a struct"), ("hello", "text"), (np.zeros((20, 4)) + 1j,
                                                                                        "complex numbers")])
def test_mat_variable_of_the_wrong_kind_says_what_it_is(tmp_path, content, what):
    p = tmp_path / "x.mat"
    scipy.io.savemat(p, {"data": content})
    with pytest.raises(InputError, match=f"real numeric matrix .* the file holds {what}") as e:
        load_record(p)
    assert_no_internals(str(e.value))


@pytest.mark.parametrize("kw,name", [({"spindle_diameter": np.float64("nan")}, "spindle_diameter = nan m"),
                                     ({"initial_speed": np.float64("nan")}, "initial_speed = nan rad/s"),
                                     ({"initial": np.array([np.nan, 1.0, 1.0])}, "initial inertia = nan")])
def test_numpy_values_are_shown_as_numbers(pull, tmp_path, kw, name):
    path = write_record(pull, tmp_path / "run.mat")
    with pytest.raises(InputError) as e:
        identify(path if "spindle_diameter" in kw else pull, **kw)
    assert name in str(e.value)
    assert_no_internals(str(e.value))


def test_complex_and_boolean_arrays_are_refused(pull):
    with pytest.raises(InputError, match="force_n holds complex values"):
        _like(pull, force=pull.force_n + 1j)
    with pytest.raises(InputError, match=r"omega_rad_s holds true/false \(boolean\) values"):
        _like(pull, omega=pull.omega_rad_s > 1)


def test_config_json_that_is_not_utf8_says_so(tmp_path):
    p = tmp_path / "cfg.json"
    p.write_bytes(b"\xff\xfe{}")
    with pytest.raises(InputError, match="is not UTF-8 text") as e:
        validate_engagement(synth_engagement("low", 1, seed=1), 1, p)
    assert_no_internals(str(e.value))


@pytest.mark.parametrize("seed,match", [("a", "seed = 'a' is not a number"), (1.5, "seed = 1.5 is not a whole number"),
                                        (-1, "seed = -1 is outside")])
def test_bad_seeds_are_input_errors(seed, match):
    with pytest.raises(InputError, match=match):
        synth_pull("low", seed=seed)


def test_api_misuse_is_named(pull, tmp_path):
    with pytest.raises(InputError, match="expected a RigRecord"):
        write_record("run.csv", tmp_path / "x.csv")
    with pytest.raises(InputError, match="for one record use identify"):
        identify_runs(str(tmp_path / "run.csv"))


# --------------------------------------------------------------------------- the report and its figures

def test_fork_share_sentence_follows_the_numbers():
    from synchrosim.rig.rig_report import fork_share_sentence

    low_larger = fork_share_sentence({("low", 1): 11.2, ("low", 2): 12.3, ("high", 1): 5.5, ("high", 2): 5.7})
    assert "larger with the gearbox disengaged" in low_larger
    assert "11.2 % (#1) and 12.3 % (#2) with the gearbox disengaged" in low_larger
    high_larger = fork_share_sentence({("low", 1): 3.0, ("low", 2): 3.1, ("high", 1): 5.5, ("high", 2): 5.7})
    assert "larger with the gearbox engaged" in high_larger and "disengaged," not in high_larger
    same = fork_share_sentence({("low", 1): 5.5, ("high", 1): 5.52})
    assert "about the same" in same


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from synchrosim.rig.rig_report import rig_items

    out = tmp_path_factory.mktemp("rigreport")
    summary = {}
    items = rig_items(out, summary, runs_per_config=2)
    return out, summary["rig"], items


def test_report_text_matches_its_numbers(report):
    # thesis 4.2 quotes the fork torque's 5 % for the gearbox engaged (Fig. 4-4); on the synthetic records
    # the share is larger with the gearbox disengaged, where the spindle's own braking is smaller (Table 1)
    _, rig, items = report
    eff = {fig: rig[fig]["fork_torque_effect_pct"] for fig in ("fig4_1", "fig4_2", "fig4_3", "fig4_4")}
    low, high = (eff["fig4_1"] + eff["fig4_2"]) / 2, (eff["fig4_3"] + eff["fig4_4"]) / 2
    assert low > high                                       # what the computed numbers say
    for it in items[2:]:
        assert "larger with the gearbox disengaged" in it.why
        assert "large with the gearbox engaged" not in it.why
        for fig, pct in eff.items():
            assert f"{pct:.1f} %" in it.why
    assert rig["fork_torque_share"] == items[2].why.split("cone friction. ", 1)[1]


def _overlaps_data(fig):
    """Legends and boxed texts whose drawn extent overlaps any axes' data area."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [leg.get_window_extent(renderer) for leg in fig.legends]
    for ax in fig.axes:
        if ax.get_legend() is not None:
            boxes.append(ax.get_legend().get_window_extent(renderer))
        boxes += [t.get_bbox_patch().get_window_extent(renderer) for t in ax.texts if t.get_bbox_patch()]
    areas = [ax.get_window_extent(renderer) for ax in fig.axes]
    return [(b, a) for b in boxes for a in areas if b.overlaps(a)]


def test_rig_figures_keep_legends_and_labels_off_the_data(pull, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fit = identify(pull)
    runs = identify_runs([synth_pull("high", seed=s) for s in (1, 2)])
    eng = validate_engagement(synth_engagement("high", 2, seed=3), 2, "high")
    failed = identify(_like(pull, omega=np.full(pull.n_samples, 5.0)))
    for fig in (fit.plot(), runs.plot(), eng.plot(), failed.plot()):      # Figs. 3-2, Table 1, 4-1 to 4-4
        assert _overlaps_data(fig) == []
        plt.close(fig)


def test_plot_of_a_fit_that_did_not_identify_shows_the_reason(pull, tmp_path):
    failed = identify(_like(pull, force=-pull.force_n))
    fig = failed.plot(path=tmp_path / "failed.png")
    texts = " ".join(t.get_text() for ax in fig.axes for t in ax.texts)
    assert "NOT IDENTIFIED" in texts and "opposite" in texts and "±" not in texts
    assert (tmp_path / "failed.png").read_bytes()[:4] == b"\x89PNG"
