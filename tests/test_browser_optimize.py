"""Real-browser test of the explorer's Optimize page: Playwright drives Debian's Chromium.

The server, the browser and the page come from the fixtures of tests/test_browser.py (the explorer
started as `synchrosim serve` starts it, on a free loopback port, stopped by its id at the end); the
browser must log no console error and send no request off 127.0.0.1. The expected design is the library's
(`synchrosim.analyses.optimize.optimize`) for the page's defaults (the thesis's set, the fork force free, the
set's deficit of 500 rpm, mu_cone 0.10 +- 0.02) with a small search of 20 x 10 designs; the downloaded parameter
file must pass `design_checks` at those conditions. Skipped, with the reason, when /usr/bin/chromium is absent
(`.ci/run` installs it).
"""

from __future__ import annotations


import pytest

from test_browser import (BROWSER_MARKS, context, page, screenshot, server, settle,  # noqa: F401
                          sidebar_number, type_number)

pytestmark = BROWSER_MARKS

SEARCH = dict(delta_rpm=500.0, mu_cone=0.1, tolerances=["mu_cone=0.02"], pop_size=20, generations=10, seed=1)


def open_optimize(pg):
    pg.get_by_role("link", name="Optimize", exact=True).click()
    pg.get_by_role("heading", name="Optimize", exact=True).wait_for()
    settle(pg)


def test_optimize_shows_the_librarys_design_and_its_file_passes_check(page, tmp_path):
    """A small search: the design table with the library's mean cone diameter and width, the objectives, the
    search's figure, the checks of the optimum (no FAIL), a parameter file that design_checks passes; a lower
    bound equal to the upper one shows the library's message; the optimum goes to the Compare designs page."""
    from playwright.sync_api import expect

    from synchrosim import load_params
    from synchrosim.analyses.design_checks import design_checks
    from synchrosim.analyses.optimize import optimize

    pg, watch = page
    open_optimize(pg)
    main = pg.locator('[data-testid="stMain"]')
    main.get_by_text("Press Run for the optimum").wait_for()
    for label, text in (("Population [-]", "20"), ("Generations [-]", "10")):
        type_number(pg, sidebar_number(pg, label), text)
        expect(sidebar_number(pg, label)).to_have_value(text)
    pg.get_by_role("button", name="Run", exact=True).click()
    design = main.locator(".st-key-op_design [data-testid='stTable']")
    design.wait_for()
    settle(pg)

    lib = optimize(None, **SEARCH)
    assert lib.feasible
    for name, value in (("cone_diameter_mm", lib.design["cone_diameter_mm"]),
                        ("cone_width_mm", lib.design["cone_width_mm"]),
                        ("fork_force_n", lib.design["fork_force_n"])):
        row = design.locator("tbody tr").filter(has_text=f"{name}:")
        expect(row.locator("td").nth(1)).to_have_text(f"{value:.6g}")
    expect(design.locator("tbody tr").filter(has_text="cone_diameter_mm:").locator("td").nth(3)).to_have_text("free")
    objectives = main.locator('[data-testid="stTable"]').filter(has_text="minimized")
    expect(objectives.locator("tbody tr").filter(has_text="area").locator("td").nth(1)).to_have_text(
        f"{lib.objectives['area']:.6g}")
    expect(main.locator(".st-key-op_figure [data-testid='stImage'] img")).to_have_count(1)
    main.get_by_text("The best feasible objective of each generation").wait_for()
    main.get_by_text("0 FAIL").first.wait_for()
    main.get_by_text("Feasible").first.wait_for()
    screenshot(pg, "optimize")

    with pg.expect_download() as info:
        pg.get_by_role("button", name="Parameter file (TOML)").click()
    path = tmp_path / "optimum.toml"
    info.value.save_as(path)
    ps = load_params(str(path))
    assert ps.synchronizer == lib.params.synchronizer
    assert not [c for c in design_checks(ps, fork_force_n=lib.design["fork_force_n"], delta_rpm=500)
                if c.status == "FAIL"]

    # a lower bound equal to the upper one: the library's message, no traceback
    low = main.locator(".st-key-op_lo_cone_width_mm input")
    type_number(pg, low, "25")
    main.get_by_text("The inputs changed since this search ran").wait_for()
    pg.get_by_role("button", name="Run", exact=True).click()
    main.get_by_text("bound 'cone_width_mm=25.0:25.0': give cone_width_mm=LOW:HIGH with LOW < HIGH in mm").wait_for()
    settle(pg)
    assert not main.get_by_text("Traceback").count()
    type_number(pg, low, "4")
    pg.get_by_role("button", name="Run", exact=True).click()
    design.wait_for()
    settle(pg)

    # the optimum as design B of the Compare designs page
    pg.get_by_role("button", name="Compare with the set in use").click()
    pg.get_by_role("heading", name="Compare designs", exact=True).wait_for()
    settle(pg)
    text = pg.locator(".st-key-cmp_b_text textarea")
    expect(text).to_have_value(path.read_text(encoding="utf-8"))
    watch.assert_clean()
