"""The report's robust-design section (analyses/robust_report.py): its items, files and numbers."""

from __future__ import annotations

import math

from synchrosim.analyses.robust import monte_carlo
from synchrosim.analyses.robust_report import MU_TOLERANCE, SAMPLES, robust_step
from synchrosim.model import RPM
from synchrosim.params import load_params


def test_robust_section_items_files_and_numbers(tmp_path):
    ps = load_params()
    summary = {"skipped": []}
    items = robust_step(ps, tmp_path, summary)
    assert [it.key for it in items] == ["robust_checks", "robust_tornado"]
    assert all((tmp_path / it.figure).stat().st_size > 10_000 for it in items)
    rows = {d["shift"]: d for d in summary["robust"]["shifts"]}
    assert len(rows) == 12
    # the 1->2 row is monte_carlo's at the check's conditions
    r = monte_carlo(1, 2, vary=[MU_TOLERANCE], n=SAMPLES, seed=1, engine_rpm=ps.design.upshift_engine_speed / RPM,
                    delta_rpm=ps.scenario.speed_deficit / RPM, fork_force_n=ps.scenario.fork_force)
    assert rows["1->2"]["p_fail_self_locking"] == r.failure_probability()["self_locking"]["probability"]
    # self-locking does not depend on the shift (Eq. 5: mu against tan alpha only)
    assert len({round(d["p_fail_self_locking"], 12) for d in rows.values()}) == 1
    assert 0.0 < rows["1->2"]["p_fail_self_locking"] < 0.2
    st = summary["robust"]["sensitivity_t_sync"]
    assert all(math.isfinite(v["ST"]) for v in st.values()) and abs(sum(v["S1"] for v in st.values()) - 1) < 0.1
