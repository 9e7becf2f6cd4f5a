"""Response time of the explorer's Shift page to an input change (not a test: never gates CI).

Run from the repository root::

    .venv/bin/python benchmarks/bench_app.py [--n 30] [--no-browser] [--json out.json]

What is measured
----------------
1. The library's work behind one Shift-page answer, measured alone:
   ``simulate_shift`` (closed form, 400-point traces) + ``design_checks`` of
   that shift + the Fig. 5-4 plot drawn to PNG (``synchrosim.app.logic``).
   This is the baseline the page's own cost is compared with.
2. AppTest (``streamlit.testing.v1``, no browser): move the fork-force
   slider to a value not seen before and rerun the script; the time of
   ``.run()`` until the new t_sync is in the element tree. Each step is a
   new force, so nothing comes from the cache; a second pass over the same
   forces shows the cached answer.
3. A real browser (Playwright driving /usr/bin/chromium, skipped if absent)
   against ``synchrosim serve``'s server on a free loopback port: focus the
   force slider, press the arrow key (+10 N) and time until the page shows
   the new t_sync. This is what a user waits for: websocket round trip,
   script rerun, rendering and the new plot image.

Median, 90th percentile and maximum over ``--n`` steps, after two warm-up
steps (numba cache load, first plot, first rerun).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path


def _stats(xs):
    xs = sorted(xs)
    return {"median_s": statistics.median(xs), "p90_s": xs[min(len(xs) - 1, int(0.9 * len(xs)))],
            "max_s": xs[-1], "n": len(xs)}


def bench_library(n):
    from synchrosim import load_params
    from synchrosim.app import logic

    ps = load_params()
    values = logic.input_defaults(ps)
    times = []
    for i in range(n + 2):
        values = {**values, "fork_force_n": 1000.0 + 10.0 * i}
        t0 = time.perf_counter()
        out = logic.run_shift(ps, values)
        logic.shift_figure_png(out.result)
        times.append(time.perf_counter() - t0)
    return _stats(times[2:])


def bench_apptest(n):
    from streamlit.testing.v1 import AppTest

    at = AppTest.from_string("from synchrosim.app.ui import main\nmain('shift')", default_timeout=60)
    at.run()
    forces = [1000.0 + 10.0 * i for i in range(n + 2)]
    cold, warm = [], []
    for f in forces:
        t0 = time.perf_counter()
        at.slider(key="in_fork_force_n").set_value(f).run()
        cold.append(time.perf_counter() - t0)
        assert not at.exception
    for f in forces[2:]:
        t0 = time.perf_counter()
        at.slider(key="in_fork_force_n").set_value(f).run()
        warm.append(time.perf_counter() - t0)
    return {"new_value": _stats(cold[2:]), "cached_value": _stats(warm)}


def bench_browser(n):
    chromium = "/usr/bin/chromium"
    if not Path(chromium).exists():
        return {"skipped": f"{chromium} is absent"}
    from playwright.sync_api import sync_playwright

    from synchrosim.app import server

    port = server.free_port()
    log = tempfile.TemporaryFile()
    proc = server.start(port, log=log)
    args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    try:
        url = server.wait_until_ready(proc, port, timeout=90)
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(tempfile.mkdtemp(), executable_path=chromium, headless=True,
                                                       args=args, viewport={"width": 1280, "height": 800})
            pg = ctx.pages[0]
            pg.goto(url, wait_until="networkidle")
            pg.wait_for_selector('[data-testid="stMetricValue"]', timeout=90_000)
            value = pg.locator('[data-testid="stMetric"]').filter(has_text="Sync time").locator(
                '[data-testid="stMetricValue"]')
            slider = pg.locator('[data-testid="stSlider"]').filter(has_text="Fork force [N]").locator(
                'input[type="range"]')
            slider.focus()
            times = []
            for _ in range(n + 2):
                before = value.inner_text()
                t0 = time.perf_counter()
                pg.keyboard.press("ArrowRight")
                pg.wait_for_function(
                    "(old) => { const e = Array.from(document.querySelectorAll('[data-testid=stMetric]'))"
                    ".find(m => m.innerText.startsWith('Sync time'));"
                    " return e && e.querySelector('[data-testid=stMetricValue]').innerText !== old; }",
                    arg=before, timeout=30_000)
                pg.wait_for_function("() => Array.from(document.images).every(i => i.complete)")
                times.append(time.perf_counter() - t0)
                pg.wait_for_timeout(150)   # let the slider's own debounce settle before the next press
            ctx.close()
        return _stats(times[2:])
    finally:
        server.stop(proc)
        log.close()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30, help="timed steps per measurement")
    ap.add_argument("--no-browser", action="store_true", help="skip the real-browser measurement")
    ap.add_argument("--json", metavar="FILE", help="write the results as JSON")
    args = ap.parse_args(argv)
    res = {"python": sys.version.split()[0], "machine": platform.machine(), "n": args.n}
    res["library_s"] = bench_library(args.n)
    res["apptest_s"] = bench_apptest(args.n)
    res["browser_s"] = {"skipped": "--no-browser"} if args.no_browser else bench_browser(args.n)

    def line(name, s):
        if "skipped" in s:
            print(f"{name:<44} skipped: {s['skipped']}")
        else:
            print(f"{name:<44} median {s['median_s'] * 1e3:7.1f} ms   p90 {s['p90_s'] * 1e3:7.1f} ms   "
                  f"max {s['max_s'] * 1e3:7.1f} ms")

    print(f"Shift page: response to a fork-force change ({args.n} steps each)")
    line("library alone (simulate + checks + plot)", res["library_s"])
    line("AppTest rerun, new value", res["apptest_s"]["new_value"])
    line("AppTest rerun, cached value", res["apptest_s"]["cached_value"])
    line("browser: key press -> new t_sync shown", res["browser_s"])
    lib = res["library_s"]["median_s"]
    print(f"page overhead over the library (AppTest, new value): "
          f"{res['apptest_s']['new_value']['median_s'] / lib:.2f}x")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
