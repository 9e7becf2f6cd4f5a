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
    assert [it.key for it in items] == ["robust_checks", "robust_tornado", "robust_optimum"]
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


def test_the_optimum_in_the_report_passes_check_at_both_ends_of_the_tolerance(tmp_path, capsys):
    """The report's optimum (robust_optimum.toml) passes `synchrosim check --strict` at mu 0.08, 0.10 and 0.12
    with its own fork force, and is smaller than every design on the front it is drawn with."""
    import json

    from cli_helpers import call
    from synchrosim.analyses.robust_report import optimize_item

    ps = load_params()
    summary = {}
    item = optimize_item(ps, tmp_path, summary)
    assert item.figure == "figures/robust_pareto_front.png" and (tmp_path / item.figure).stat().st_size > 10_000
    opt = summary["optimize"]
    assert opt["feasible"] and opt["front_points"] >= 5
    best = tmp_path / "data" / "robust_optimum.toml"
    force = opt["design"]["fork_force_n"]
    for mu in (0.08, 0.10, 0.12):
        rc, out, _ = call(capsys, "check", "--params", best, "--force", repr(force), "--delta-rpm", 500, "--mu", mu,
                          "--strict")
        assert rc == 0, (mu, out)
    import pandas as pd

    front = pd.read_csv(tmp_path / "data" / "robust_pareto_front.csv")
    assert opt["objectives"]["area"] <= front["friction_area_mm2"].min() * (1 + 1e-9)
    assert json.loads((tmp_path / "data" / "robust_optimum.json").read_text())["feasible"]
