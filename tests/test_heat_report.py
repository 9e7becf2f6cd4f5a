"""The report's "Friction and heat" section (analyses/heat_report.py): its items, files and numbers, the
numbers recomputed from the functions they come from."""

from __future__ import annotations

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "src"))

from synchrosim import simulate_shift  # noqa: E402
from synchrosim.analyses.heat_report import heat_cases, heat_step  # noqa: E402
from synchrosim.cone_loads import shift_loads  # noqa: E402
from synchrosim.params import load_params  # noqa: E402


def test_heat_section_items_files_and_numbers(tmp_path):
    ps = load_params()
    summary = {}
    items = heat_step(ps, tmp_path, summary)
    assert [it.key for it in items] == ["heat_shifts", "heat_duty_cycle", "heat_mu_of_temperature",
                                        "heat_friction_laws"]
    for it in items:
        assert it.title.startswith("Friction and heat: ")
        assert (tmp_path / it.figure).stat().st_size > 10_000
        for d in it.data:
            assert (tmp_path / d).stat().st_size > 100
    cases = heat_cases(ps)
    assert len(cases) == 3 and cases[1][1]["delta_rpm"] == 100.0
    for name, kw in cases:
        ref = shift_loads(simulate_shift(**kw, n_points=1000))
        got = summary["heat_shifts"][name]
        for k, v in ref.items():
            assert got[k] == pytest.approx(v, rel=1e-12), (name, k)
    duty = summary["heat_duty_cycle"]
    assert duty["shifts"] == 12 * 20 and abs(duty["heat_balance_rel"]) < 1e-12
    assert max(duty["peak_ring_temperature_c"].values()) > duty["conditions"]["oil_temperature_c"]
    # mu(T): the hotter ring's 2->1 shifts take longer from the first cycle on, and the ring runs warmer
    hot = summary["heat_mu_of_temperature"]
    assert hot["t_sync_2_1_first_last_s"][1] > hot["t_sync_2_1_first_last_s"][0]
    assert hot["peak_ring_c"]["gear 1"] > duty["peak_ring_temperature_c"]["gear 1"]
    # the friction law: the report's numbers are simulate_shift's under the same law; mu rising toward
    # rest shortens the shift
    fl = summary["heat_friction_laws"]
    law = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, friction_law="stribeck",
                         friction_parameters=fl["stribeck"])
    assert fl["t_sync_stribeck_s"] == law.t_sync and fl["stick"] == law.stick
    assert fl["t_sync_stribeck_s"] < fl["t_sync_constant_s"] == pytest.approx(0.0336495, rel=1e-6)


def test_heat_cases_are_the_case_studys_shifts():
    from synchrosim.analyses.thesis_report import CASE_STUDY_SHIFTS, case_study_data

    ps = load_params()
    d = case_study_data(ps)
    cases = dict(heat_cases(ps)[1:])
    for name, (a, b, rpm) in CASE_STUDY_SHIFTS.items():
        (kw,) = [v for k, v in cases.items() if k.startswith(f"case study 6.4 {name}")]
        assert (kw["shift_from"], kw["shift_to"], kw["engine_rpm"]) == (a, b, rpm)
        assert kw["fork_force_n"] == pytest.approx(d[name]["min_engagement_force_n"], rel=1e-15)
