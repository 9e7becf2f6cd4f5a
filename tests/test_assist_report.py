"""The report's section "The clutchless shift" (analyses/assist_report.py): its items and files, its numbers
recomputed from the functions they come from."""

from __future__ import annotations

import pytest

from synchrosim import simulate_shift
from synchrosim.analyses.assist_report import TRADEOFF_SIZES, TRADEOFF_TORQUES_NM, assist_step
from synchrosim.assist import full_speed_change_rpm
from synchrosim.params import load_params


def test_assist_section_items_files_and_numbers(tmp_path):
    ps = load_params()
    summary = {"skipped": []}
    items = assist_step(ps, tmp_path, summary)
    assert [it.key for it in items] == ["assist_case_study", "assist_tradeoff"]
    for it in items:
        assert it.title.startswith("The clutchless shift: ")
        assert (tmp_path / it.figure).stat().st_size > 10_000
        assert all((tmp_path / d).stat().st_size > 100 for d in it.data)
    up, down = summary["assist_case_study"]
    # the synchronizer alone over the whole change is simulate_shift's at the Eq. 7 force
    alone = simulate_shift(1, 2, engine_rpm=9000, delta_rpm=full_speed_change_rpm(ps, 1, 2, 9000),
                           fork_force_n=up["eq7_force_n"])
    assert up["alone_t_sync_s"] == alone.t_sync
    motor = simulate_shift(1, 2, engine_rpm=9000, fork_force_n=up["eq7_force_n"], assist="motor")
    assert up["motor_t_sync_s"] == pytest.approx(motor.t_sync, rel=1e-12)
    # the motor leaves the synchronizer a small residual: far less time than alone
    assert up["motor_t_sync_s"] < 0.1 * up["alone_t_sync_s"] and down["motor_t_sync_s"] < down["alone_t_sync_s"]
    # the force found meets the thesis's downshift time, and 5 % less does not
    f = down["force_for_target_with_motor_n"]
    at = simulate_shift(2, 1, engine_rpm=2000, fork_force_n=f, assist="motor", traces=False)
    below = simulate_shift(2, 1, engine_rpm=2000, fork_force_n=0.95 * f, assist="motor", traces=False)
    assert at.t_sync <= 0.05 < below.t_sync
    trade = summary["assist_tradeoff"]
    assert len(trade) == len(TRADEOFF_SIZES) * len(TRADEOFF_TORQUES_NM)
    for n, d in TRADEOFF_SIZES[1:]:
        times = [r["t_total_s"] for r in trade if r["n_cones"] == n and r["cone_diameter_mm"] == d]
        assert all(t is not None for t in times) and times[-1] < times[0]      # more torque, a shorter shift
    assert all(r["specific_power_w_mm2"] <= ps.design.specific_power_max for r in trade if r["t_total_s"] is not None)
    # the single cone of 60 mm cannot keep the specific power at any torque: Eq. 20's fork loss alone exceeds it
    assert all(r["t_total_s"] is None for r in trade if r["n_cones"] == 1)
