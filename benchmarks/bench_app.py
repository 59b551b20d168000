"""App figures: start to first render, slider-to-redraw latency in the browser, Viser frame rate.

Needs Chromium (/usr/bin/chromium) and Playwright; starts ``panel serve app`` on free ports and
stops it. Latency = from setting the speed slider's value in the page to the animation frame after
the new data arrived (measured with performance.now() in the page), median of several moves, with
the 3D animation playing (the usual state) and paused. The frame rate is the number of vertex
updates per second the animation thread sustains with one browser client connected.
"""

from __future__ import annotations

import os
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))             # corrcore_app from this checkout

from _app_server import JS_SET_AND_TIME, AppServer, browser_missing_reason, launch_browser  # noqa: E402

READY = ("() => window.Bokeh && Bokeh.documents.length > 0 && Bokeh.documents[0].get_model_by_name('receptance_now')"
         " && Bokeh.documents[0].get_model_by_name('receptance_now').data.f.length > 0")
SPEEDS = (120, 150, 180, 210, 240, 90, 60)


def _latencies(page):
    """(median speed line, median receptance, worst receptance) in ms; one warm-up move not counted."""
    page.evaluate(JS_SET_AND_TIME, ["Speed V (km/h)", 101])
    spans, recs = [], []
    for v in SPEEDS:
        t_span, t_rec = page.evaluate(JS_SET_AND_TIME, ["Speed V (km/h)", v])
        spans.append(t_span)
        recs.append(t_rec)
        time.sleep(0.2)
    return statistics.median(spans), statistics.median(recs), max(recs)


def _set_playing(page, playing: bool):
    page.evaluate("(p) => { const m = [...Bokeh.documents[0].all_models].find(m => m.label === 'Play'"
                  " || (m.labels && m.labels.includes('Play'))); if (m) { if ('active' in m && Array.isArray(m.active))"
                  " m.active = p ? [0] : []; else m.active = p; } }", playing)


def run():
    reason = browser_missing_reason()
    if reason:
        raise RuntimeError(reason)
    from playwright.sync_api import sync_playwright
    server = AppServer()
    try:
        yield "app: server start (process to accepting requests)", time.perf_counter() - server.started, "s"
        with sync_playwright() as pw:
            browser = launch_browser(pw)
            page = browser.new_page(viewport={"width": 1500, "height": 1300})
            t0 = time.perf_counter()
            page.goto(server.url)
            page.wait_for_function(READY, timeout=60000)
            page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
            yield "app: page request to first render (plots drawn)", time.perf_counter() - t0, "s"
            page.wait_for_selector("iframe.corrcore-viser")
            time.sleep(3.0)
            span, rec, worst = _latencies(page)
            yield "app: slider to redraw, Campbell speed line (3D playing, median)", span, "ms"
            yield "app: slider to redraw, receptance (3D playing, median)", rec, "ms"
            yield "app: slider to redraw, receptance (3D playing, worst of 7)", worst, "ms"
            _set_playing(page, False)
            time.sleep(1.0)
            span, rec, worst = _latencies(page)
            yield "app: slider to redraw, Campbell speed line (3D paused, median)", span, "ms"
            yield "app: slider to redraw, receptance (3D paused, median)", rec, "ms"
            browser.close()
    finally:
        server.stop()
    yield "viser: frames per second sustained, one client, pair of waves", _viser_fps(), "frames/s"


def _viser_fps(seconds: float = 4.0) -> float:
    """Frame rate of the animation thread with a headless browser connected to the viser server."""
    from _app_server import free_port
    from playwright.sync_api import sync_playwright
    os.environ["CORRCORE_VISER_PORT"] = str(free_port())
    from corrcore_app import create_app
    from corrcore_app.viewer3d import stop_viser_hub
    app = create_app().initialise()
    app.view3d()
    try:
        with sync_playwright() as pw:
            browser = launch_browser(pw)
            page = browser.new_page(viewport={"width": 800, "height": 600})
            page.goto(f"http://127.0.0.1:{app._hub.port}/")
            page.wait_for_selector("canvas", timeout=30000)
            time.sleep(1.0)
            fps = app._hub.scene.frame_rate(seconds)
            browser.close()
    finally:
        stop_viser_hub()
    return fps


if __name__ == "__main__":
    for name, value, unit in run():
        print(f"{name}: {value:.4g} {unit}", flush=True)
