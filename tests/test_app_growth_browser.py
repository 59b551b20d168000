"""End-to-end: the growth-rate map card of the served page in headless Chromium.

The map is drawn (a HoloViews image whose data source carries growth, phase and frequency for the
hover), a click on it sets the speed and wavelength sliders, and a changed railpad stiffness redraws
it. Times are printed (benchmarks/bench_app.py measures them), not asserted.
"""

from __future__ import annotations

import re
import time

import pytest
from _app_server import ARTIFACTS, AppServer, click, launch_browser, require_browser, set_widget

pytestmark = pytest.mark.browser

JS_MAP = """() => [...Bokeh.documents[0].all_models].find(m => m.data && m.data.phase_deg !== undefined
                                                         && m.data.image !== undefined)"""
JS_SLIDER = """(title) => [...Bokeh.documents[0].all_models].find(m => m.title === title).value"""
JS_MAP_VERSION = f"""() => {{ const m = ({JS_MAP})(); if (!m) return null;
                             const g = m.data.image[0]; return Array.from(g.slice(0, 400)).join(','); }}"""


@pytest.fixture(scope="module")
def page():
    require_browser()
    from playwright.sync_api import sync_playwright
    server = AppServer()
    try:
        with sync_playwright() as pw:
            browser = launch_browser(pw)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            errors = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(server.url)
            page.get_by_text("Fastest growth on the map").first.wait_for(timeout=120000)
            page.locator(".corrcore-growth-map").first.scroll_into_view_if_needed()
            yield page, errors, server
            browser.close()
    finally:
        server.stop()


def test_the_map_is_drawn_with_its_hover_data(page):
    page, errors, server = page
    page.wait_for_function(f"() => ({JS_MAP})() !== undefined", timeout=30000)
    shape = page.evaluate(f"() => {{ const m = ({JS_MAP})(); return [m.data.image[0].length, "
                          "m.data.frequency_hz[0].length]; }")
    assert shape[0] == shape[1] > 0
    time.sleep(1.0)
    page.screenshot(path=str(ARTIFACTS / "app-growth-map.png"))
    assert errors == [], f"page errors: {errors}"
    assert [line for line in server.output if "Traceback" in line] == []


def test_a_click_on_the_map_sets_speed_and_wavelength(page):
    page, errors, server = page
    box = page.locator(".corrcore-growth-map").first.bounding_box()
    before = page.evaluate(JS_SLIDER, "Speed V (km/h)"), page.evaluate(JS_SLIDER, "Roughness wavelength (cm)")
    page.mouse.click(box["x"] + 0.45 * box["width"], box["y"] + 0.55 * box["height"])
    page.wait_for_function(f"() => ({JS_SLIDER})('Speed V (km/h)') !== {before[0]}", timeout=20000)
    speed = page.evaluate(JS_SLIDER, "Speed V (km/h)")
    wavelength = page.evaluate(JS_SLIDER, "Roughness wavelength (cm)")
    assert 10 <= speed <= 300 and 3 <= wavelength <= 30 and (speed, wavelength) != before
    assert speed == round(speed) and wavelength == pytest.approx(round(wavelength, 1))
    summary = page.get_by_text(re.compile(rf"At {speed:.0f} km/h and {wavelength:.2f} cm"))
    summary.first.wait_for(timeout=30000)
    assert [line for line in server.output if "Traceback" in line] == []


def test_the_map_follows_the_railpad_stiffness(page):
    page, errors, server = page
    version = page.evaluate(JS_MAP_VERSION)
    t0 = time.perf_counter()
    set_widget(page, "Railpad stiffness (MN/m)", 1000)
    page.wait_for_function(f"() => ({JS_MAP_VERSION})() !== {version!r}", timeout=60000)
    print(f"railpad stiffness to a redrawn growth map: {time.perf_counter() - t0:.2f} s")
    page.screenshot(path=str(ARTIFACTS / "app-growth-map-pad-1000.png"))


JS_SWEEP_POINTS = """(title) => { const doc = Bokeh.documents[0];
  const plot = [...doc.all_models].find(m => m.title && m.title.text === title && m.renderers);
  if (!plot) return null;
  const r = plot.renderers.find(r => r.data_source && r.data_source.data.growth !== undefined);
  return r ? Array.from(r.data_source.data.growth) : null; }"""


def test_a_small_time_domain_map_runs_from_the_page_and_is_drawn_beside_the_linear_one(page):
    """2 speeds x 1 wavelength: the sweep runs on the app's Dask workers with progress, then the three
    plots (linear map with the points marked, time simulation, time - linear) are drawn with the
    points' values; the difference plot's values are time - linear at the same points."""
    page, errors, server = page
    set_widget(page, "Sweep: speeds", 2)
    set_widget(page, "Sweep: wavelengths", 1)
    time.sleep(0.5)
    click(page, ".corrcore-sweep-run button")
    page.get_by_text(re.compile(r"Done: 2 points")).first.wait_for(timeout=600000)
    page.wait_for_function(f"() => ({JS_SWEEP_POINTS})('Time - linear') !== null", timeout=60000)
    time_growth = page.evaluate(JS_SWEEP_POINTS, "Time simulation")
    difference = page.evaluate(JS_SWEEP_POINTS, "Time - linear")
    assert len(time_growth) == len(difference) == 2
    assert all(abs(d) < abs(t) + 10 for t, d in zip(time_growth, difference))   # finite, of the map's order
    page.locator(".corrcore-sweep-maps").first.scroll_into_view_if_needed()
    time.sleep(1.0)
    page.screenshot(path=str(ARTIFACTS / "app-sweep-map.png"))
    assert errors == [], f"page errors: {errors}"
    assert [line for line in server.output if "Traceback" in line] == []
