"""Real-browser test of the explorer's Engagement page: Playwright drives Debian's Chromium.

The server, the browser and the page come from the fixtures of tests/test_browser.py (the explorer
started as `synchrosim serve` starts it, on a free loopback port, stopped by its id at the end); the
browser must log no console error and send no request off 127.0.0.1. Every expected number is the
library's (simulate_engagement, engagement_monte_carlo) for the thesis's Fig. 5-4 shift (1->2,
9000 rpm, deficit 500 rpm, 1500 N). Skipped, with the reason, when /usr/bin/chromium is absent
(`.ci/run` installs it).
"""

from __future__ import annotations


import pytest

from test_browser import BROWSER_MARKS, context, metric, page, screenshot, server, settle, sidebar_number  # noqa: F401

pytestmark = BROWSER_MARKS

SCENARIO = dict(engine_rpm=9000, delta_rpm=500, fork_force_n=1500)


@pytest.fixture(scope="module")
def expected():
    """The library's engagement at the start's dog angle (0 deg); also compiles the model's kernel into the
    disk cache the server loads it from, so that the page's first run does not wait for the compiler."""
    from synchrosim.engagement import simulate_engagement

    return simulate_engagement(1, 2, traces=True, **SCENARIO)


def open_engagement(pg):
    pg.get_by_role("link", name="Engagement", exact=True).click()
    pg.get_by_role("heading", name="Engagement", exact=True).wait_for()
    settle(pg)


def main_table(pg, has_text):
    return pg.locator('[data-testid="stMain"] [data-testid="stTable"]').filter(has_text=has_text)


def test_engagement_page(page, expected):
    """Status 'engaged' with the phase table; a dog angle outside [-360, 360] deg is refused with its reason;
    a small Monte Carlo over dog angles shows the library's percentile table and its plot."""
    from playwright.sync_api import expect

    from synchrosim.engagement import engagement_monte_carlo

    pg, watch = page
    assert expected.status == "engaged"
    open_engagement(pg)
    main = pg.locator('[data-testid="stMain"]')
    main.get_by_text("engaged", exact=True).wait_for()               # the status, as the library names it
    assert main.get_by_text(expected.reason).first.is_visible()
    assert metric(pg, "Sync time t_sync") == f"{expected.t_sync_s:.5f}"
    assert metric(pg, "Engaged at t_engaged") == f"{expected.t_engaged_s:.5f}"
    assert metric(pg, "First bump") == f"{expected.first_bump_n:.1f}"
    assert metric(pg, "Dog impulse") == f"{expected.dog_impulse_n_s:.3g}"
    phases = main_table(pg, "start [ms]")
    expect(phases).to_be_visible()
    rows = phases.locator("tbody tr")
    expect(rows).to_have_count(len(expected.phases))
    expect(rows.nth(1)).to_contain_text("blocking")
    expect(rows.nth(1)).to_contain_text(f"{expected.phases[1]['t_end_s'] * 1e3:.3f}")
    assert pg.locator('[data-testid="stMain"] [data-testid="stImage"] img').count() == 2
    assert pg.get_by_role("button", name="Engagement JSON").is_visible()
    screenshot(pg, "engagement")

    # a dog angle outside its range is not applied, and the page says so
    angle = sidebar_number(pg, "Dog angle at start [deg]")
    expect(angle).to_have_value("0")
    angle.fill("400")
    angle.press("Enter")
    settle(pg)
    pg.get_by_text("Dog angle at start [deg] = 400 was not applied").first.wait_for()
    expect(angle).to_have_value("0")
    expect(pg.locator('[data-testid="stMain"] [data-testid="stAlert"]').filter(
        has_text="Input not applied")).to_be_visible()                # waits for the rerun to draw it
    assert metric(pg, "Engaged at t_engaged") == f"{expected.t_engaged_s:.5f}"
    screenshot(pg, "engagement_rejected_angle")

    # a small Monte Carlo over dog angles
    samples = pg.locator('[data-testid="stMain"] [data-testid="stNumberInput"]').filter(
        has_text="Samples").locator("input")
    samples.fill("8")
    samples.press("Enter")
    settle(pg)
    pg.get_by_role("button", name="Run Monte Carlo").click()
    mc = engagement_monte_carlo(1, 2, samples=8, seed=0, **SCENARIO)
    table = main_table(pg, "percentile [%]")
    table.wait_for()
    settle(pg)
    rows = table.locator("tbody tr")
    expect(rows).to_have_count(5)
    expect(rows.nth(2)).to_contain_text(f"{mc['t_engaged_s']['50'] * 1e3:.3f}")
    expect(rows.nth(4)).to_contain_text(f"{mc['t_engaged_s']['100'] * 1e3:.3f}")
    pg.get_by_text(f"8 engagements (seed 0): {mc['statuses'].get('engaged', 0)} engaged").wait_for()
    assert pg.locator('[data-testid="stMain"] [data-testid="stImage"] img').count() == 3
    screenshot(pg, "engagement_monte_carlo")
    watch.assert_clean()
