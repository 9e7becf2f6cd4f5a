"""Real-browser smoke tests of the explorer: Playwright drives Debian's Chromium.

The server is started as `synchrosim serve` starts it, on a free loopback
port, and stopped by its id at the end. Every test checks that the browser
logged no console error and sent no request off 127.0.0.1. Screenshots of
each page (1280x800, and the whole page) go to artifacts/screenshots/.
The issue-8 tests repeat in the browser what tests/test_edges_app.py checks
with AppTest: Reset moves the fields back, inputs survive page switches, a
unitless or wrong upload is refused with a visible reason, a rejected number
says so, start = stop is reported, and a downloaded scenario loads again;
an uploaded fork-force table is solved, and a bad one is refused with its message; the speed control
before the synchronizer (a clutchless shift) is solved and charted.
The Robust design page's Monte Carlo shows the library's self-locking probability.
Waits are on page content (Playwright's auto-waiting expect and wait_for).
Skipped, with the reason, when /usr/bin/chromium is absent (`.ci/run`
installs it).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from urllib.parse import urlsplit

import pytest

CHROMIUM = "/usr/bin/chromium"
ROOT = Path(__file__).resolve().parents[1]
SHOTS = ROOT / "artifacts" / "screenshots"
VIEWPORT = {"width": 1280, "height": 800}
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--disable-default-apps", "--disable-extensions", "--metrics-recording-only", "--no-pings"]

#: The marks of every real-browser test file: ``browser``, and skipped, with the reason, without Chromium.
BROWSER_MARKS = [
    pytest.mark.browser,
    pytest.mark.skipif(not Path(CHROMIUM).exists(), reason=f"{CHROMIUM} is absent: install Debian's chromium "
                                                           "(apt-get install chromium; .ci/run does) to run "
                                                           "the real-browser tests"),
]
pytestmark = BROWSER_MARKS

NAV = {"shift": "Shift", "sweep": "Sweep", "check": "Design check", "rig": "Rig", "robust": "Robust design"}


@pytest.fixture(scope="module")
def server():
    from synchrosim.app import server as srv

    port = srv.free_port()
    log = tempfile.TemporaryFile()
    proc = srv.start(port, log=log)
    try:
        url = srv.wait_until_ready(proc, port, timeout=90)
        yield url
    except RuntimeError:
        log.seek(0)
        pytest.fail(f"the explorer did not start:\n{log.read().decode(errors='replace')[-3000:]}")
    finally:
        srv.stop(proc)
        log.close()
    assert proc.poll() is not None, "the server is still running"


@pytest.fixture(scope="module")
def context():
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    profile = tempfile.mkdtemp(prefix="synchrosim-chromium-")
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True, args=ARGS,
                                                   viewport=VIEWPORT)
        ctx.set_default_timeout(60_000)
        try:
            yield ctx
        finally:
            ctx.close()
            shutil.rmtree(profile, ignore_errors=True)


class Watch:
    """Console errors, page errors and every request URL of one page."""

    def __init__(self, ctx, page):
        self.errors, self.requests = [], []
        page.on("console", lambda m: self.errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))
        ctx.on("request", lambda r: self.requests.append(r.url))

    def assert_clean(self):
        assert not self.errors, "the browser logged errors:\n" + "\n".join(self.errors)
        off = [u for u in self.requests
               if urlsplit(u).scheme not in ("data", "blob", "about") and urlsplit(u).hostname != "127.0.0.1"]
        assert not off, "requests left 127.0.0.1:\n" + "\n".join(off)
        assert self.requests, "no request was recorded"


@pytest.fixture
def page(context, server):
    pg = context.new_page()
    watch = Watch(context, pg)
    pg.goto(server, wait_until="networkidle")
    settle(pg)
    yield pg, watch
    pg.close()


def settle(pg, timeout=60_000):
    """Wait until the script run is over, every image has loaded and the browser has painted the result."""
    pg.wait_for_selector('[data-testid="stApp"][data-test-script-state="notRunning"]', timeout=timeout)
    pg.wait_for_function("() => !document.querySelector('[data-testid=\"stSkeleton\"]') && "
                         "Array.from(document.images).every(i => i.complete && i.naturalWidth > 0)", timeout=timeout)
    painted(pg)


def painted(pg, frames=3):
    """Wait for a few animation frames: the layout of the last change is on the screen."""
    pg.evaluate("n => new Promise(done => { const step = k => k ? requestAnimationFrame(() => step(k - 1)) "
                ": done(); step(n); })", frames)


def goto(pg, name):
    pg.get_by_role("link", name=NAV[name], exact=True).click()
    pg.get_by_role("heading", name=NAV[name], exact=True).wait_for()
    settle(pg)


def screenshot(pg, name):
    """The 1280x800 view, and the whole page (Streamlit scrolls inside its main container)."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    settle(pg)                   # the run that changed the page is over (a metric updates before the figure)
    pg.screenshot(path=str(SHOTS / f"{name}.png"))
    height = pg.evaluate("() => Math.max(...Array.from(document.querySelectorAll("
                         "'[data-testid=stMain], [data-testid=stMainBlockContainer], [data-testid=stSidebarContent]'))"
                         ".map(e => e.scrollHeight))")
    pg.set_viewport_size({"width": VIEWPORT["width"], "height": max(VIEWPORT["height"], int(height) + 40)})
    settle(pg)
    pg.screenshot(path=str(SHOTS / f"{name}_full.png"), full_page=True)
    pg.set_viewport_size(VIEWPORT)
    settle(pg)


def nudge_force(pg, steps):
    """Move the Fork force slider ``steps`` x 10 N with the keyboard, one step per completed run.

    Each key press starts a run; waiting for its result (the library's t_sync at that force) before
    the next press keeps runs from overlapping, so no figure is replaced while the browser loads it.
    Returns the slider's <input>.
    """
    import synchrosim
    from playwright.sync_api import expect

    slider = pg.locator('[data-testid="stSlider"]').filter(has_text="Fork force [N]").locator('input[type="range"]')
    force = float(slider.input_value())
    slider.focus()
    for _ in range(steps):
        force += 10.0
        pg.keyboard.press("ArrowRight")
        expect(slider).to_have_value(f"{force:g}")
        r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=force, traces=False)
        pg.locator('[data-testid="stMetricValue"]').filter(has_text=f"{r.t_sync * 1e3:.3f}").wait_for()
        settle(pg)
        slider.focus()
    return slider


def nudge_rise(pg, target_ms):
    """Move the Fork force rise time slider to ``target_ms`` with the keyboard, one 0.5 ms step per completed run
    (each run's result, the library's t_sync at that rise, is waited for before the next press).
    Returns the slider's <input>."""
    import synchrosim
    from playwright.sync_api import expect

    slider = pg.locator('[data-testid="stSlider"]').filter(has_text="Fork force rise time [ms]").locator(
        'input[type="range"]')
    rise = float(slider.input_value())
    slider.focus()
    while rise < target_ms:
        rise += 0.5
        pg.keyboard.press("ArrowRight")
        expect(slider).to_have_value(f"{rise:g}")
        r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, force_rise_ms=rise,
                                      traces=False)
        pg.locator('[data-testid="stMetricValue"]').filter(has_text=f"{r.t_sync * 1e3:.3f}").wait_for()
        settle(pg)
        slider.focus()
    return slider


def metric(pg, label_start):
    box = pg.locator('[data-testid="stMetric"]').filter(has_text=label_start)
    return box.locator('[data-testid="stMetricValue"]').inner_text().strip()


def test_every_page_loads_clean(page):
    pg, watch = page
    assert pg.get_by_role("heading", name="Shift", exact=True).is_visible()
    assert metric(pg, "Sync time") == "33.649"          # thesis Fig. 5-4: around 34 ms
    # the cone loads and temperatures: the library's for the same shift (docs/heat.md)
    import synchrosim

    loads = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500).cone_loads()
    assert metric(pg, "Cone pressure") == f"{loads['max_cone_pressure_mpa']:.2f}" == "5.44"
    assert metric(pg, "Peak surface") == f"{loads['peak_surface_temperature_c']:.2f}"
    pg.get_by_text("Ring temperature over the shift").click()
    pg.get_by_text("Bulk: the ring node from the oil's temperature").wait_for()
    screenshot(pg, "shift")
    for name in ("sweep", "check", "rig", "robust"):
        goto(pg, name)
        screenshot(pg, name)
    watch.assert_clean()


def test_force_changes_t_sync_to_the_library_value(page):
    import synchrosim

    pg, watch = page
    assert metric(pg, "Sync time") == "33.649"
    slider = nudge_force(pg, 5)
    force = float(slider.input_value())
    assert force == 1550.0
    expected = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=force, traces=False)
    text = f"{expected.t_sync * 1e3:.3f}"
    assert text != "33.649"
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=text).wait_for()
    settle(pg)
    assert metric(pg, "Sync time") == text
    assert metric(pg, "Specific power") == f"{expected.energies.specific_power:.3f}"
    watch.assert_clean()


def test_small_sweep(page):
    pg, watch = page
    goto(pg, "sweep")
    first = pg.locator('[data-testid="stSidebar"] [data-testid="stNumberInput"]').filter(has_text="Points")
    counts = first.locator("input")
    counts.nth(0).fill("5")
    counts.nth(0).press("Enter")
    settle(pg)
    counts.nth(1).fill("3")
    counts.nth(1).press("Enter")
    settle(pg)
    pg.get_by_text("15 points (at most 20,000 per request)").wait_for()
    pg.get_by_role("button", name="Run sweep").click()
    pg.get_by_text("15 points: 15 synced").wait_for()
    settle(pg)
    assert pg.locator('[data-testid="stMain"] [data-testid="stImage"] img').count() == 1
    assert pg.get_by_role("button", name="Sweep CSV").is_visible()
    screenshot(pg, "sweep_small")
    # the bound: 2000 x 2000 points is refused with a clear message, and the button is disabled
    counts.nth(0).fill("2000")
    counts.nth(0).press("Enter")
    settle(pg)
    counts.nth(1).fill("2000")
    counts.nth(1).press("Enter")
    settle(pg)
    pg.get_by_text("4,000,000 points requested: the explorer solves at most 20,000 points").wait_for()
    assert pg.get_by_role("button", name="Run sweep").is_disabled()
    watch.assert_clean()


def test_upload_a_synthetic_rig_record(page, tmp_path):
    rig = _RigAPI

    pg, watch = page
    record = rig.synth_pull("low", seed=7)
    path = tmp_path / "synthetic_pull_low_seed7_001.mat"
    rig.write_record(record, path)
    expected = rig.identify(rig.load_record(path))
    goto(pg, "rig")
    assert pg.get_by_text("SYNTHETIC record: generated by synchrosim").is_visible()   # the default view
    pg.locator('[data-testid="stSidebar"]').get_by_text("Upload a record").click()
    pg.get_by_text("Upload a rig record (MAT or CSV) in the sidebar").wait_for()
    pg.locator('[data-testid="stSidebar"] input[type="file"]').set_input_files(str(path))
    pg.get_by_text(f"{path.name} [SYNTHETIC]").wait_for()
    settle(pg)
    assert metric(pg, "Residual RMS") == f"{expected.residual_rms:.3g}"
    assert metric(pg, "Samples fitted") == str(expected.n_samples)
    assert pg.locator('[data-testid="stMain"] [data-testid="stImage"] img').count() == 1
    assert pg.get_by_role("button", name="Identification JSON").is_visible()
    screenshot(pg, "rig_upload")
    watch.assert_clean()


def test_force_rise_time_changes_t_sync_to_the_library_value(page):
    """A 10 ms rise of the fork force shows simulate_shift(..., force_rise_ms=10)'s t_sync (the batched event
    solver), not the step's 33.649 ms, and the page says how the force rose; the plot draws it in newtons."""
    import synchrosim

    pg, watch = page
    assert metric(pg, "Sync time") == "33.649"
    pg.get_by_text("Fork force: step to 1500 N, held").wait_for()
    slider = nudge_rise(pg, 10.0)
    assert float(slider.input_value()) == 10.0
    step = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, traces=False)
    ramp = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, force_rise_ms=10,
                                     traces=False)
    assert ramp.solver == "batched"
    text = f"{ramp.t_sync * 1e3:.3f}"
    assert text != f"{step.t_sync * 1e3:.3f}"
    settle(pg)
    assert metric(pg, "Sync time") == text
    assert metric(pg, "Specific power") == f"{ramp.energies.specific_power:.3f}"
    pg.get_by_text("Fork force: ramp from 0 to 1500 N in 10 ms, then held").wait_for()
    assert pg.get_by_text("1500 N reached in 10 ms").first.is_visible()
    assert pg.locator('[data-testid="stMain"] [data-testid="stImage"] img').count() == 1
    screenshot(pg, "shift_force_rise")
    watch.assert_clean()


# --------------------------------------------------------------------------- issue 8: the explorer's edges

def sidebar_number(pg, label):
    """The <input> of the sidebar number field whose label starts with ``label``."""
    return pg.locator('[data-testid="stSidebar"] [data-testid="stNumberInput"]').filter(has_text=label).locator("input")


def type_number(pg, field, text):
    field.fill(text)
    field.press("Enter")
    settle(pg)


def test_reset_moves_the_fields_back(page):
    """Reset moves every field to the set's value (it used to reset only the numbers behind the fields)."""
    from playwright.sync_api import expect

    import synchrosim
    from synchrosim.app import logic

    pg, watch = page
    angle0 = logic.input_defaults(synchrosim.load_params())["cone_angle"]
    slider = nudge_force(pg, 5)
    expect(slider).to_have_value("1550")
    pg.locator('[data-testid="stSidebar"] [data-testid="stExpander"] summary').filter(
        has_text="More synchronizer parameters").click()
    angle = sidebar_number(pg, "Cone angle [deg]")
    expect(angle).to_have_value(f"{angle0:g}")
    type_number(pg, angle, "8")
    p = synchrosim.load_params().replace(synchronizer={"cone_angle": 8 * 3.141592653589793 / 180})
    moved = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1550, params=p,
                                      traces=False)
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=f"{moved.t_sync * 1e3:.3f}").wait_for()
    screenshot(pg, "reset_before")
    pg.get_by_role("button", name="Reset to the parameter set").click()
    pg.locator('[data-testid="stMetricValue"]').filter(has_text="33.649").wait_for()
    settle(pg)
    expect(slider).to_have_value("1500")                 # the fields moved back, not only the result
    expect(angle).to_have_value(f"{angle0:g}")
    assert metric(pg, "Sync time") == "33.649"
    pg.get_by_text("Every input is back at the values of 'antonini2016'").wait_for()
    screenshot(pg, "reset_after")
    watch.assert_clean()


def test_pages_keep_their_inputs(page):
    """Inputs of the Sweep, Design check and Shift pages survive visits to the other pages."""
    from playwright.sync_api import expect

    pg, watch = page
    slider = nudge_force(pg, 3)
    expect(slider).to_have_value("1530")
    goto(pg, "sweep")
    counts = sidebar_number(pg, "Points")
    type_number(pg, counts.nth(0), "5")
    pg.get_by_text("105 points (at most 20,000 per request)").wait_for()     # 5 forces x 21 deficits
    goto(pg, "check")
    force = sidebar_number(pg, "Fork force [N]")
    type_number(pg, force, "3000")
    pg.get_by_text("fork force 3000 N").wait_for()
    goto(pg, "rig")
    goto(pg, "sweep")
    expect(counts.nth(0)).to_have_value("5")
    pg.get_by_text("105 points (at most 20,000 per request)").wait_for()
    goto(pg, "check")
    expect(force).to_have_value("3000")
    pg.get_by_text("fork force 3000 N").wait_for()
    goto(pg, "shift")
    expect(slider).to_have_value("1530")
    pg.get_by_text("1530 N").first.wait_for()
    screenshot(pg, "pages_keep_inputs")
    watch.assert_clean()


UNITLESS = b'base = "antonini2016"\n[synchronizer]\ncone_diameter = 95\n'


def test_uploads_say_why_on_the_page(page):
    """A unitless length is refused, a wrong type is explained, an implausible value is warned about: as text."""
    pg, watch = page
    goto(pg, "check")
    upload = pg.locator('[data-testid="stMain"] input[type="file"]')
    upload.set_input_files(files=[{"name": "car.toml", "mimeType": "application/toml", "buffer": UNITLESS}])
    pg.get_by_text("synchronizer.cone_diameter = 95 has no unit").wait_for()
    settle(pg)
    alert = pg.locator('[data-testid="stMain"] [data-testid="stAlert"]').filter(has_text="has no unit")
    assert alert.is_visible() and '"95 mm"' in alert.inner_text()
    assert pg.get_by_text("Parameter set antonini2016").is_visible()          # the set in use did not change
    screenshot(pg, "upload_unitless")
    upload.set_input_files(files=[{"name": "car.txt", "mimeType": "text/plain", "buffer": b"mass = 1"}])
    pg.get_by_text("'car.txt' is not a parameter file").wait_for()
    settle(pg)
    big = b"# " + b"x" * (2 * 1024 * 1024) + b"\n"                # over the page's 1 MB, under the server's bound
    upload.set_input_files(files=[{"name": "big.toml", "mimeType": "application/toml", "buffer": big}])
    pg.get_by_text("the explorer accepts at most 1 MB").wait_for()
    settle(pg)
    screenshot(pg, "upload_too_large")
    upload.set_input_files(files=[{"name": "huge.toml", "mimeType": "application/toml",
                                   "buffer": b'base = "antonini2016"\n[synchronizer]\ncone_diameter = "2 m"\n'}])
    pg.get_by_text("'huge.toml' is valid").wait_for()
    settle(pg)
    assert pg.locator('[data-testid="stAlert"]').filter(has_text="cone_diameter = 2000 mm").first.is_visible()
    screenshot(pg, "upload_implausible")
    watch.assert_clean()


def test_a_rejected_number_is_shown_not_ignored(page):
    from playwright.sync_api import expect

    pg, watch = page
    goto(pg, "check")
    force = sidebar_number(pg, "Fork force [N]")
    type_number(pg, force, "-5")
    pg.get_by_text("Fork force [N] = -5 was not applied").first.wait_for()
    expect(force).to_have_value("1500")
    assert pg.get_by_text("fork force 1500 N").is_visible()
    screenshot(pg, "rejected_number")
    watch.assert_clean()


def test_a_sweep_with_start_equal_to_stop_says_so(page):
    pg, watch = page
    goto(pg, "sweep")
    start = pg.locator('[data-testid="stSidebar"] [data-testid="stNumberInput"]').filter(has_text="Start [N]")
    stop = pg.locator('[data-testid="stSidebar"] [data-testid="stNumberInput"]').filter(has_text="Stop [N]")
    type_number(pg, start.locator("input"), "1500")
    type_number(pg, stop.locator("input"), "1500")
    pg.get_by_text("start = stop = 1500 N").wait_for()
    assert pg.get_by_role("button", name="Run sweep").is_disabled()
    screenshot(pg, "sweep_start_equals_stop")
    watch.assert_clean()


def test_a_downloaded_scenario_restores_the_page(page, tmp_path, server):
    """The Scenario JSON download, uploaded in a new session, restores the inputs and the result."""
    import synchrosim

    pg, watch = page
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1550, traces=False)
    shown = f"{r.t_sync * 1e3:.3f}"
    slider = nudge_force(pg, 5)
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=shown).wait_for()    # 1550 N
    with pg.expect_download() as info:
        pg.get_by_role("button", name="Scenario JSON", exact=True).click()
    path = tmp_path / "scenario.json"
    info.value.save_as(path)
    pg.goto(server, wait_until="networkidle")          # a new session starts from the parameter set
    settle(pg)
    assert metric(pg, "Sync time") == "33.649"
    sidebar_upload(pg, "Scenario file").set_input_files(str(path))
    pg.get_by_text("Scenario 'scenario.json' restored").wait_for()
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=shown).wait_for()
    settle(pg)
    assert slider.input_value() == "1550"
    screenshot(pg, "scenario_restored")
    watch.assert_clean()


def sidebar_upload(pg, label):
    """The <input type=file> of the sidebar uploader whose label starts with ``label`` (the Shift page has two)."""
    return pg.locator('[data-testid="stSidebar"] [data-testid="stFileUploader"]').filter(has_text=label).locator(
        'input[type="file"]')


def test_a_force_table_upload_is_solved_and_a_bad_one_says_why(page, tmp_path, server):
    """An uploaded fork-force table gives simulate_shift(fork_force_n=table)'s t_sync, greys out the force and
    rise-time sliders and is named on the page; a table with a force over 100 kN is refused with the library's
    message as text; the Scenario JSON carries the table into a new session; 'Use a constant force' goes back."""
    import synchrosim
    from playwright.sync_api import expect

    pg, watch = page
    table = {"time_s": [0.0, 0.005, 0.02], "force_n": [0.0, 1000.0, 2000.0]}
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=table, traces=False)
    shown = f"{r.t_sync * 1e3:.3f}"
    assert metric(pg, "Sync time") == "33.649" != shown
    csv = b"time_s,force_n\n0,0\n0.005,1000\n0.02,2000\n"
    sidebar_upload(pg, "Fork force table").set_input_files(
        files=[{"name": "ramp.csv", "mimeType": "text/csv", "buffer": csv}])
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=shown).wait_for()
    settle(pg)
    assert metric(pg, "Sync time") == shown
    pg.get_by_text("Force table ramp.csv in use").wait_for()
    pg.get_by_text("Fork force: table of 3 point(s) over 0-20 ms, 0-2000 N").wait_for()
    for label in ("Fork force [N]", "Fork force rise time [ms]"):
        expect(pg.locator('[data-testid="stSlider"]').filter(has_text=label).locator('input[type="range"]')
               ).to_be_disabled()
    screenshot(pg, "shift_force_table")
    with pg.expect_download() as info:
        pg.get_by_role("button", name="Scenario JSON", exact=True).click()
    path = tmp_path / "scenario.json"
    info.value.save_as(path)
    bad = b"time_s,force_n\n0,0\n0.01,150000\n"
    sidebar_upload(pg, "Fork force table").set_input_files(
        files=[{"name": "huge.csv", "mimeType": "text/csv", "buffer": bad}])
    msg = "force table 'huge.csv': force 150000 N at t = 0.01 s is outside the allowed range [0, 100000] N"
    pg.get_by_text(msg).wait_for()
    settle(pg)
    alert = pg.locator('[data-testid="stSidebar"] [data-testid="stAlert"]').filter(has_text=msg)
    assert alert.is_visible() and "The force table 'ramp.csv' is still in use" in alert.inner_text()
    assert metric(pg, "Sync time") == shown
    screenshot(pg, "shift_force_table_refused")
    pg.get_by_role("button", name="Use a constant force").click()
    pg.locator('[data-testid="stMetricValue"]').filter(has_text="33.649").wait_for()
    settle(pg)
    expect(pg.locator('[data-testid="stSlider"]').filter(has_text="Fork force [N]").locator('input[type="range"]')
           ).to_be_enabled()
    pg.goto(server, wait_until="networkidle")          # a new session: the scenario brings the table back
    settle(pg)
    sidebar_upload(pg, "Scenario file").set_input_files(str(path))
    pg.get_by_text("Scenario 'scenario.json' restored").wait_for()
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=shown).wait_for()
    settle(pg)
    pg.get_by_text("Force table ramp.csv in use").wait_for()
    watch.assert_clean()


def test_a_friction_law_is_solved_shown_and_saved(page, tmp_path, server):
    """The Stribeck law with mu_static 0.13: the page shows simulate_shift's t_sync under it, mu at start and
    end, the stick check and the chart of mu; its Scenario JSON, loaded in a new session, brings the law back."""
    from playwright.sync_api import expect

    import synchrosim

    pg, watch = page
    assert metric(pg, "Sync time") == "33.649"
    law = pg.locator('[data-testid="stSidebar"] [data-testid="stSelectbox"]').filter(has_text="Friction law")
    law.scroll_into_view_if_needed()                         # a scroll closes the list of laws
    painted(pg)
    law.get_by_role("button", name="Open").click()
    pg.get_by_role("option", name="stribeck", exact=True).click()
    settle(pg)
    mu_static = sidebar_number(pg, "Static friction coefficient [-]")
    expect(mu_static).to_have_value("0.1")                    # mu_cone until set
    assert sidebar_number(pg, "Stribeck speed [m/s]").is_visible()
    type_number(pg, mu_static, "0.13")
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, delta_rpm=500, fork_force_n=1500, friction_law="stribeck",
                                  friction_parameters={"mu_static": 0.13})
    shown = f"{r.t_sync * 1e3:.3f}"
    assert shown != "33.649"
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=shown).wait_for()
    settle(pg)
    assert metric(pg, "Sync time") == shown
    assert metric(pg, "μ at start") == f"{r.mu_trace[0]:.4f}" and metric(pg, "μ at end") == f"{r.mu_trace[-1]:.4f}"
    assert metric(pg, "Torque to hold at sync") == f"{r.stick['hold_torque_nm']:.1f}"
    assert metric(pg, "Stick at sync") == ("holds" if r.stick["holds"] else "slips")
    pg.get_by_text("Friction coefficient over the shift").click()
    pg.get_by_text("μ of the friction law at each moment's sliding speed").wait_for()
    pg.locator('[data-testid="stMain"] [data-testid="stExpander"]').filter(
        has_text="Friction coefficient over the shift").locator('[data-testid="stVegaLiteChart"]').wait_for()
    screenshot(pg, "shift_friction_law")
    with pg.expect_download() as info:
        pg.get_by_role("button", name="Scenario JSON", exact=True).click()
    path = tmp_path / "scenario.json"
    info.value.save_as(path)
    pg.goto(server, wait_until="networkidle")          # a new session starts from the set's constant law
    settle(pg)
    assert metric(pg, "Sync time") == "33.649"
    sidebar_upload(pg, "Scenario file").set_input_files(str(path))
    pg.get_by_text("Scenario 'scenario.json' restored").wait_for()
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=shown).wait_for()
    settle(pg)
    expect(law.get_by_role("combobox")).to_have_value("stribeck")
    expect(sidebar_number(pg, "Static friction coefficient [-]")).to_have_value("0.13")
    watch.assert_clean()


def test_speed_control_is_solved_and_shown(page):
    """The motor's speed control at a 150 N·m limit: the page shows simulate_shift(assist="motor")'s
    synchronizer and speed-matching times (as it formats them), greys out the deficit slider and charts the
    motor's torque and the engine speed in its expander."""
    from playwright.sync_api import expect

    import synchrosim

    pg, watch = page
    assert metric(pg, "Sync time") == "33.649"
    box = pg.locator('[data-testid="stSidebar"] [data-testid="stSelectbox"]').filter(
        has_text="Speed control before the synchronizer")
    box.scroll_into_view_if_needed()                         # a scroll closes the list
    painted(pg)
    box.get_by_role("button", name="Open").click()
    pg.get_by_role("option", name="motor: an electric machine on the crankshaft", exact=True).click()
    settle(pg)
    torque = sidebar_number(pg, "Source torque limit [N·m]")
    expect(torque).to_have_value("200")                      # assist.toml's motor
    type_number(pg, torque, "150")
    r = synchrosim.simulate_shift(1, 2, engine_rpm=9000, fork_force_n=1500, assist="motor", assist_torque_nm=150)
    sync, match = f"{r.t_sync * 1e3:.3f}", f"{r.assist['t_speed_match_s'] * 1e3:.1f}"
    pg.locator('[data-testid="stMetricValue"]').filter(has_text=sync).wait_for()
    settle(pg)
    assert metric(pg, "Synchronizer time") == sync and metric(pg, "Speed matching") == match
    assert metric(pg, "Whole shift") == f"{r.assist['t_total_s'] * 1e3:.1f}"
    expect(pg.locator('[data-testid="stSlider"]').filter(has_text="Speed deficit").locator('input[type="range"]')
           ).to_be_disabled()
    pg.get_by_text("With speed control the deficit is the shift's whole engine speed change").wait_for()
    pg.get_by_text("Speed control over the shift").click()
    pg.get_by_text("The motor's torque on the engine shaft").wait_for()
    charts = pg.locator('[data-testid="stMain"] [data-testid="stExpander"]').filter(
        has_text="Speed control over the shift").locator('[data-testid="stVegaLiteChart"]')
    charts.first.wait_for()
    assert charts.count() == 2
    assert pg.locator('[data-testid="stMain"] [data-testid="stImage"] img').count() == 1
    screenshot(pg, "shift_speed_control")
    watch.assert_clean()


class _RigAPI:
    """The rig functions from their modules (imported from their modules)."""

    from synchrosim.rig.identification import identify
    from synchrosim.rig.records import load_record, write_record
    from synchrosim.rig.synthetic import synth_pull

    identify = staticmethod(identify)
    load_record = staticmethod(load_record)
    write_record = staticmethod(write_record)
    synth_pull = staticmethod(synth_pull)


# --------------------------------------------------------------------------- Robust design page

def test_robust_design_monte_carlo_shows_the_librarys_probability(page):
    """mu_cone normal 0.10 / 0.01 (the thesis's mu, Table 3, with SD 0.01) on Fig. 5-4's shift, 5000 samples,
    seed 1: the page shows monte_carlo's self-locking probability (Eq. 5) and its 95 % interval, as it
    formats them, the histograms and the JSON download."""
    from playwright.sync_api import expect

    from synchrosim.analyses.robust import monte_carlo

    pg, watch = page
    goto(pg, "robust")
    main = pg.locator('[data-testid="stMain"]')

    def field(label):
        return main.locator('[data-testid="stNumberInput"]').filter(has_text=label).locator("input")

    for label, text in (("Mean [-]", "0.1"), ("SD [-]", "0.01"), ("Samples n [-]", "5000"),
                        ("Random seed [-]", "1")):
        type_number(pg, field(label), text)
        expect(field(label)).to_have_value(text)
    pg.get_by_role("button", name="Run", exact=True).click()
    table = main.locator('[data-testid="stTable"]').filter(has_text="probability [%]")
    table.wait_for()
    settle(pg)
    lib = monte_carlo(1, 2, vary=["mu_cone=normal:0.10:0.01"], n=5000, seed=1, engine_rpm=9000, delta_rpm=500,
                      fork_force_n=1500).failure_probability()["self_locking"]
    row = table.locator("tbody tr").filter(has_text="Self-locking (Eq. 5)")
    cells = row.locator("td")
    expect(cells.nth(1)).to_have_text(f"{lib['probability'] * 100:.2f}")
    expect(cells.nth(2)).to_have_text(f"{lib['ci95_low'] * 100:.2f}")
    expect(cells.nth(3)).to_have_text(f"{lib['ci95_high'] * 100:.2f}")
    expect(cells.nth(4)).to_have_text(str(lib["failures"]))
    pg.get_by_text("5,000 samples (random, seed 1)").wait_for()
    assert main.locator('[data-testid="stTable"]').filter(has_text="Sync time t_sync [ms]").is_visible()
    assert main.locator('[data-testid="stImage"] img').count() == 1
    assert pg.get_by_role("button", name="Monte Carlo JSON").is_visible()
    screenshot(pg, "robust")
    watch.assert_clean()
