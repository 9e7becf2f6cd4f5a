"""Real-browser smoke tests of the explorer: Playwright drives Debian's Chromium.

The server is started as `synchrosim serve` starts it, on a free loopback
port, and stopped by its id at the end. Every test checks that the browser
logged no console error and sent no request off 127.0.0.1. Screenshots of
each page (1280x800, and the whole page) go to artifacts/screenshots/.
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

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not Path(CHROMIUM).exists(), reason=f"{CHROMIUM} is absent: install Debian's chromium "
                                                           "(apt-get install chromium; .ci/run does) to run "
                                                           "the real-browser tests"),
]

NAV = {"shift": "Shift", "sweep": "Sweep", "check": "Design check", "rig": "Rig"}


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
    """Wait until the script run is over and every image has loaded."""
    pg.wait_for_selector('[data-testid="stApp"][data-test-script-state="notRunning"]', timeout=timeout)
    pg.wait_for_function("() => !document.querySelector('[data-testid=\"stSkeleton\"]') && "
                         "Array.from(document.images).every(i => i.complete && i.naturalWidth > 0)", timeout=timeout)
    pg.wait_for_timeout(300)


def goto(pg, name):
    pg.get_by_role("link", name=NAV[name], exact=True).click()
    pg.get_by_role("heading", name=NAV[name], exact=True).wait_for()
    settle(pg)


def screenshot(pg, name):
    """The 1280x800 view, and the whole page (Streamlit scrolls inside its main container)."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    pg.screenshot(path=str(SHOTS / f"{name}.png"))
    height = pg.evaluate("() => Math.max(...Array.from(document.querySelectorAll("
                         "'[data-testid=stMain], [data-testid=stMainBlockContainer], [data-testid=stSidebarContent]'))"
                         ".map(e => e.scrollHeight))")
    pg.set_viewport_size({"width": VIEWPORT["width"], "height": max(VIEWPORT["height"], int(height) + 40)})
    pg.wait_for_timeout(400)
    pg.screenshot(path=str(SHOTS / f"{name}_full.png"), full_page=True)
    pg.set_viewport_size(VIEWPORT)
    pg.wait_for_timeout(200)


def metric(pg, label_start):
    box = pg.locator('[data-testid="stMetric"]').filter(has_text=label_start)
    return box.locator('[data-testid="stMetricValue"]').inner_text().strip()


def test_every_page_loads_clean(page):
    pg, watch = page
    assert pg.get_by_role("heading", name="Shift", exact=True).is_visible()
    assert metric(pg, "Sync time") == "33.649"          # thesis Fig. 5-4: around 34 ms
    screenshot(pg, "shift")
    for name in ("sweep", "check", "rig"):
        goto(pg, name)
        screenshot(pg, name)
    watch.assert_clean()


def test_force_changes_t_sync_to_the_library_value(page):
    import synchrosim

    pg, watch = page
    assert metric(pg, "Sync time") == "33.649"
    slider = pg.locator('[data-testid="stSlider"]').filter(has_text="Fork force [N]").locator('input[type="range"]')
    slider.focus()
    for _ in range(5):
        pg.keyboard.press("ArrowRight")
    pg.wait_for_timeout(300)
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


class _RigAPI:
    """The rig functions from their modules (imported from their modules)."""

    from synchrosim.rig.identification import identify
    from synchrosim.rig.records import load_record, write_record
    from synchrosim.rig.synthetic import synth_pull

    identify = staticmethod(identify)
    load_record = staticmethod(load_record)
    write_record = staticmethod(write_record)
    synth_pull = staticmethod(synth_pull)
