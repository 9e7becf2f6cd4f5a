"""Real-browser test of the explorer's Compare designs page: Playwright drives Debian's Chromium.

The server, the browser and the page come from the fixtures of tests/test_browser.py (the explorer
started as `synchrosim serve` starts it, on a free loopback port, stopped by its id at the end); the
browser must log no console error and send no request off 127.0.0.1. Every expected number is the
library's (simulate_shift, design_checks) for the thesis's Fig. 5-4 shift (1->2, 9000 rpm, deficit
500 rpm, 1500 N) with design B's mean cone diameter at 95 mm instead of 84.1 mm. Skipped, with the
reason, when /usr/bin/chromium is absent (`.ci/run` installs it).
"""

from __future__ import annotations


import pytest

from test_browser import BROWSER_MARKS, context, page, screenshot, server, settle, type_number  # noqa: F401

pytestmark = BROWSER_MARKS

SCENARIO = dict(engine_rpm=9000, delta_rpm=500, fork_force_n=1500)


def open_compare(pg):
    pg.get_by_role("link", name="Compare designs", exact=True).click()
    pg.get_by_role("heading", name="Compare designs", exact=True).wait_for()
    settle(pg)


def test_compare_two_designs(page):
    """Design B with a 95 mm cone: both check tables side by side, the summary with both t_sync, the chart of
    both shifts and the JSON download; a cone angle out of its range is refused with the library's message."""
    from playwright.sync_api import expect

    import synchrosim
    from synchrosim.analyses.design_checks import design_checks

    pg, watch = page
    open_compare(pg)
    main = pg.locator('[data-testid="stMain"]')
    main.get_by_text("Press Compare for both designs' traces and design checks.").wait_for()
    diameter = pg.locator(".st-key-cmp_b_cone_diameter input")
    expect(diameter).to_have_value("")                        # empty: the set's value
    expect(diameter).to_have_attribute("placeholder", "set: 84.1")
    type_number(pg, diameter, "95")
    expect(diameter).to_have_value("95")
    pg.get_by_role("button", name="Compare", exact=True).click()
    summary = main.locator('[data-testid="stTable"]').filter(has_text="Sync time t_sync [ms]")
    summary.wait_for()
    settle(pg)

    a = synchrosim.simulate_shift(1, 2, traces=False, **SCENARIO)
    b = synchrosim.simulate_shift(1, 2, cone_diameter_mm=95.0, traces=False, **SCENARIO)
    assert b.t_sync < a.t_sync
    row = summary.locator("tbody tr").filter(has_text="Sync time t_sync [ms]").locator("td")
    expect(row.nth(1)).to_have_text(f"{a.t_sync * 1e3:.3f}")
    expect(row.nth(1)).to_have_text("33.649")                      # thesis Fig. 5-4
    expect(row.nth(2)).to_have_text(f"{b.t_sync * 1e3:.3f}")
    expect(row.nth(3)).to_have_text(f"{(b.t_sync - a.t_sync) * 1e3:+.3f}")
    area = summary.locator("tbody tr").filter(has_text="Friction area [mm²]").locator("td")
    expect(area.nth(1)).to_have_text("7250")                       # Table 4
    expect(area.nth(2)).to_have_text(f"{7250 * 95 / 84.1:.0f}")     # A = n_cones pi D_m b_w
    fails = sum(c.status == "FAIL" for c in design_checks(fork_force_n=1500, delta_rpm=500))
    expect(summary.locator("tbody tr").filter(has_text="Checks FAIL [-]").locator("td").nth(1)).to_have_text(
        str(fails))

    tables = main.locator('[data-testid="stTable"]').filter(has_text="Self-locking")
    expect(tables).to_have_count(2)                                # the two check tables
    for t in (tables.nth(0), tables.nth(1)):
        expect(t.locator("tbody tr")).to_have_count(12)             # every shift of the 7-speed gearbox
    box_a, box_b = tables.nth(0).bounding_box(), tables.nth(1).bounding_box()
    assert box_b["x"] > box_a["x"] + box_a["width"] * 0.9 and abs(box_b["y"] - box_a["y"]) < 5   # side by side
    main.get_by_text("Design A: antonini2016", exact=True).wait_for()
    main.get_by_text("Design B: antonini2016, D = 95 mm", exact=True).wait_for()
    main.get_by_text(f"t_sync = {b.t_sync * 1e3:.3f} ms").wait_for()
    assert main.locator('[data-testid="stImage"] img').count() == 1
    main.get_by_text("design A solid, B dashed").first.wait_for()
    assert pg.get_by_role("button", name="Comparison JSON").is_visible()
    screenshot(pg, "compare")

    # a cone angle outside (0, 90) deg: the library's message on the page, design A still solved
    angle = pg.locator(".st-key-cmp_b_cone_angle input")
    type_number(pg, angle, "95")
    main.get_by_text("The inputs changed since this comparison ran").wait_for()
    pg.get_by_role("button", name="Compare", exact=True).click()
    main.get_by_text("synchronizer.cone_angle = '95 deg' is outside the allowed range (0, 90) deg").wait_for()
    settle(pg)
    expect(main.locator('[data-testid="stTable"]').filter(has_text="Self-locking")).to_have_count(1)
    assert not main.get_by_text("Traceback").count()
    watch.assert_clean()
