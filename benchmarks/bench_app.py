"""App figures: how fast refusals and stops are, start to first render, slider-to-redraw latency in
the browser, a warm page reload and a second session's load, a preset's first build (in the only
tab, and in a second one just loaded while the first animates), a closed tab's wear run, Viser frame
rate.

Refusals and stops (no browser; the tests check that they happen, these figures how soon): the
slowest refusal of the hostile-input tables of tests/test_hostile_inputs.py (command line and API),
an upload over the element limit, a build stopped at a 1 s time limit, a wear run after its session
ended (ExplorerState in this process, as tests/test_app_safety.py).

The browser figures need Chromium (/usr/bin/chromium) and Playwright; they start ``panel serve app``
on free ports and stop it. Latency = from setting the speed slider's value in the page to the
animation frame after the new data arrived (measured with performance.now() in the page), median of
several moves on the whole page (every card built, the first computations done: the status line says
no "Computing"), with the 3D animation playing (the usual state; served, it holds its frame while the
speed moves) and paused. Warm page: a reload of the page (the only tab, the whole page built, its 3D
view playing) to its first plot drawn, median of 3; a second session's request (a new browser
context, the first tab's 3D view playing beside it) to its first plot drawn, and to its last card
built. Tab closed: from closing the page's browser context to its wear tasks leaving the app's Dask
scheduler (as tests/test_app_sessions_browser.py). The frame rate is the number of vertex updates
per second the animation thread sustains with one browser client connected.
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

from _app_server import (  # noqa: E402
    JS_IDLE,
    JS_SET_AND_TIME,
    AppServer,
    app_page,
    browser_missing_reason,
    launch_browser,
    served_in_process,
    wear_tasks,
)

READY = ("() => window.Bokeh && Bokeh.documents.length > 0 && Bokeh.documents[0].get_model_by_name('receptance_now')"
         " && Bokeh.documents[0].get_model_by_name('receptance_now').data.f.length > 0")


def _next_frames(page) -> None:
    """Until the page's second animation frame from now: what was applied has been drawn."""
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


def _first_plot_drawn(page, timeout: float = 120000) -> None:
    """Until the page's first receptance has data (READY) and has been drawn."""
    page.wait_for_function(READY, timeout=timeout)
    _next_frames(page)


def _load_time(page, url: str | None = None) -> float:
    """s from the page's request (of ``url``, or a reload) to its first plot drawn."""
    t0 = time.perf_counter()
    if url is None:
        page.reload()
    else:
        page.goto(url)
    _first_plot_drawn(page)
    return time.perf_counter() - t0


def _wait_built(page) -> None:
    """Until the whole page is built: no card still shows its "Loading ..." hint (the page's later
    parts; a Playwright locator, which sees into the components' shadow roots)."""
    page.locator(".corrcore-lower-loading").first.wait_for(state="detached", timeout=180000)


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


def _hostile_refusals():
    """(slowest command-line refusal, slowest API refusal) of the tables of tests/test_hostile_inputs.py, s."""
    import contextlib
    import io
    import json
    import tempfile

    import test_hostile_inputs as H

    from corrcore.cli import main
    from corrcore.wheelset import build_model
    from corrcore.wheelset.presets import ring
    with tempfile.TemporaryDirectory() as tmp:
        d = pathlib.Path(tmp)
        for name, data in H.FILES.items():
            (d / name).write_text(json.dumps(data))
        for name, data in H.RAW.items():
            (d / name).write_bytes(data)
        os.mkfifo(d / "fifo")
        (d / "adir").mkdir()
        cli = []
        for _, argv, _ in H.CLI:
            t0 = time.perf_counter()
            with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
                main(H._argv(argv, d))
            cli.append(time.perf_counter() - t0)
    model = build_model(ring(), 0.025, 3000.0, n_max=2)
    api = []
    for _, call, _ in H.API:
        t0 = time.perf_counter()
        with contextlib.suppress(Exception):
            call(model)
        api.append(time.perf_counter() - t0)
    return max(cli), max(api)


def _app_stops():
    """(upload over the element limit refused, build stopped at a 1 s limit, wear run ended after its
    session ended), s: the cases of tests/test_app_safety.py, timed."""
    import asyncio
    import json

    from corrcore_app.explorer import CorrugationExplorer
    from corrcore_app.state import ExplorerState
    steel = {"youngs_modulus": 2.1e11, "poisson_ratio": 0.3, "density": 7850}
    state = ExplorerState().initialise()
    t0 = time.perf_counter()
    state.upload(json.dumps({"material": steel, "rectangles": [
        {"y_min": -100, "y_max": 100, "r_min": 0, "r_max": 100}]}).encode())
    refused = time.perf_counter() - t0
    os.environ["CORRCORE_APP_BUILD_SECONDS"] = "1"
    try:
        t0 = time.perf_counter()                           # about 1000 elements: 10 s to build
        state.upload(json.dumps({"material": steel, "rectangles": [
            {"y_min": -0.425, "y_max": 0.425, "r_min": 0.0, "r_max": 0.5}]}).encode())
        stopped = time.perf_counter() - t0
    finally:
        del os.environ["CORRCORE_APP_BUILD_SECONDS"]
    view = CorrugationExplorer(state=state, viewer3d=False)
    state.param.update(wavelength_cm=11.0, speed_kmh=142.0, n_simulations=50, wear_factor=1000.0)

    async def scenario():
        run = asyncio.ensure_future(state.run_wear())
        while not wear_tasks():
            await asyncio.sleep(0.05)
        await asyncio.sleep(1.0)
        t0 = time.perf_counter()
        view.end_session()
        await run
        return time.perf_counter() - t0
    ended = asyncio.run(scenario())
    return refused, stopped, ended



def _tab_closed(timeout: float = 60.0) -> float:
    """Seconds from closing a tab with a wear run going to its wear tasks leaving the scheduler (the
    app served in this process, as tests/test_app_sessions_browser.py)."""
    from playwright.sync_api import sync_playwright
    with served_in_process(app_page()) as url, sync_playwright() as pw:
        browser = launch_browser(pw)
        context = browser.new_context(viewport={"width": 1500, "height": 1400})
        tab = context.new_page()
        tab.goto(url, timeout=120000)
        tab.wait_for_function(READY, timeout=120000)
        tab.locator(".corrcore-wear-run button").click()
        deadline = time.perf_counter() + timeout
        while not wear_tasks() and time.perf_counter() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)
        t0 = time.perf_counter()
        context.close()
        while wear_tasks() and time.perf_counter() - t0 < timeout:
            time.sleep(0.02)
        ended = time.perf_counter() - t0
        browser.close()
    return ended


def run():
    cli, api = _hostile_refusals()
    yield "hostile inputs: slowest command-line refusal", cli * 1e3, "ms"
    yield "hostile inputs: slowest Python API refusal", api * 1e3, "ms"
    refused, stopped, ended = _app_stops()
    yield "app: upload over the element limit, refused after", refused * 1e3, "ms"
    yield "app: build over a 1 s time limit, stopped after", stopped, "s"
    yield "app: wear run ended after its session ended", ended, "s"
    reason = browser_missing_reason()
    if reason:
        raise RuntimeError(reason)
    import shutil
    import tempfile

    from playwright.sync_api import sync_playwright
    cache = tempfile.mkdtemp(prefix="corrcore-bench-cache-")     # empty: the presets' first builds are timed
    server = AppServer(env={"CORRCORE_CACHE_DIR": cache})
    try:
        yield "app: server start (process to accepting requests)", time.perf_counter() - server.started, "s"
        with sync_playwright() as pw:
            browser = launch_browser(pw)
            context = browser.new_context(viewport={"width": 1500, "height": 1300})
            page = context.new_page()
            t0 = time.perf_counter()
            page.goto(server.url)
            _first_plot_drawn(page, timeout=300000)
            yield ("app: first page request to first render, empty model cache (the paper wheelset built first)",
                   time.perf_counter() - t0, "s")
            # the slider is timed on the whole page: its later parts (the 3D view, the lower cards) come
            # after the first plots, and a loaded headless Chromium builds them 10 - 35 s later
            page.wait_for_selector("iframe.corrcore-viser", state="attached", timeout=180000)
            _wait_built(page)
            # and its first computations done: the growth map's fine grid comes 4 - 8 s after the last card,
            # and the page's frames stop for 2 - 5 s around its arrival (docs/limits.md, "Latency")
            page.wait_for_function(JS_IDLE, timeout=180000)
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
            _set_playing(page, True)
            time.sleep(3.0)
            yield "app: warm page reload, the only tab, request to first plot drawn (median of 3)", _reloads(page), "s"
            yield ("app: ring first built (empty model cache), the only tab, 3D playing, choice to its Campbell "
                   "drawn"), _first_build(page, "ring"), "s"
            yield ("app: warm page load, request to first plot drawn (a second tab of the same browser, median of 3)",
                   _second_tabs(context, server.url), "s")
            warm, whole, built = _warm_page_and_first_build(browser, server.url)
            yield "app: warm page load, request to first plot drawn (a second session, new browser context)", warm, "s"
            yield "app: warm page load, request to the whole page built (a second session)", whole, "s"
            yield "app: thin disc first built (empty model cache), choice to its Campbell drawn", built, "s"
            browser.close()
    finally:
        server.stop()
        shutil.rmtree(cache, ignore_errors=True)
    yield "app: tab closed to its wear tasks gone from the scheduler", _tab_closed(), "s"
    yield "viser: frames per second sustained, one client, pair of waves", _viser_fps(), "frames/s"


JS_LABELS = "() => Bokeh.documents[0].get_model_by_name('campbell_lines').data.label.join('|')"


def _reloads(page, n: int = 3) -> float:
    """Median s from a reload of the page (its 3D view playing, the whole page built and idle) to its
    first plot drawn."""
    times = []
    for _ in range(n):
        times.append(_load_time(page))
        _wait_built(page)
        page.wait_for_function(JS_IDLE, timeout=180000)
        time.sleep(3.0)
    return statistics.median(times)


def _second_tabs(context, url, n: int = 3) -> float:
    """Median s from a second tab's page request to its first plot drawn, the first tab's 3D view
    playing: a tab of the first one's browser (``context``), whose cache holds the page's scripts."""
    times = []
    for _ in range(n):
        page = context.new_page()
        times.append(_load_time(page, url))
        _wait_built(page)
        page.close()
        time.sleep(3.0)
    return statistics.median(times)


def _warm_page_and_first_build(browser, url):
    """(s from a second session's page request to its first plot drawn, to its last card built, s from
    choosing the thin disc, not yet in the model cache, to its Campbell diagram drawn). The session is
    a page of a new browser context: its cache is empty, the page's scripts are fetched and compiled
    anew."""
    page = browser.new_page(viewport={"width": 1500, "height": 1300})
    t0 = time.perf_counter()
    warm = _load_time(page, url)
    _wait_built(page)
    whole = time.perf_counter() - t0
    time.sleep(3.0)
    built = _first_build(page, "thin-disc")
    page.close()
    return warm, whole, built


def _first_build(page, geometry: str) -> float:
    """s from choosing ``geometry`` in the page to its Campbell diagram drawn."""
    before = page.evaluate(JS_LABELS)
    t0 = time.perf_counter()
    page.evaluate("(g) => { const s = [...Bokeh.documents[0].all_models].find(m => m.title === 'Geometry');"
                  " s.value = g; }", geometry)
    page.wait_for_function(f"() => ({JS_LABELS})() !== {before!r}", timeout=300000)
    _next_frames(page)
    return time.perf_counter() - t0


def _viser_fps(seconds: float = 4.0) -> float:
    """Frame rate of the animation thread with a headless browser connected to the viser server."""
    from _app_server import free_port
    from playwright.sync_api import sync_playwright
    os.environ["CORRCORE_VISER_PORT"] = str(free_port())
    from corrcore_app import create_app
    from corrcore_app.viewer3d import stop_all_hubs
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
        stop_all_hubs()
    return fps


if __name__ == "__main__":
    for name, value, unit in run():
        print(f"{name}: {value:.4g} {unit}", flush=True)
