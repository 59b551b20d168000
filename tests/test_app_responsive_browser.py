"""The server's event loop never computes, driven in headless Chromium.

The app is served in this process (_app_server.served_in_process) so a test can hold a computation:
a *gate* wraps one of the state's compute functions and blocks the worker thread that calls it until
the test opens the gate. Nothing here asserts how fast the machine is; the assertions are about order:
while the first session's first computation is held, a second page is served, painted and answers a
slider, and the first page shows a light page that says it is computing. With the old design (the
first render computed on the event loop) the second page would not arrive until the gate opened.
Timings are printed for the record.
"""

from __future__ import annotations

import re
import threading
import time

import pytest
from _app_server import ARTIFACTS, app_page, launch_browser, require_browser, served_in_process, set_widget

from corrcore_app import compute as C

pytestmark = pytest.mark.browser

PAINTED = ("() => window.Bokeh && Bokeh.documents.length > 0 && "
           "Bokeh.documents[0].get_model_by_name('campbell_lines') != null")
N_BRANCHES = "() => Bokeh.documents[0].get_model_by_name('campbell_lines').data.xs.length"
READY = f"() => ({PAINTED})() && ({N_BRANCHES})() > 0"
EXCITATION_END = "() => Bokeh.documents[0].get_model_by_name('campbell_excitation').data.y.slice(-1)[0]"
SPAN = "() => Bokeh.documents[0].get_model_by_name('campbell_speed').location"
RECEPTANCE_XZ0 = "() => Bokeh.documents[0].get_model_by_name('receptance_now').data.xz[600]"


class Gate:
    """Wraps a compute function: each call waits (in its worker thread) until :attr:`release` is set."""

    def __init__(self, function):
        self.function = function
        self.release = threading.Event()
        self.entered = threading.Event()
        self.threads: set[str] = set()

    def __call__(self, *args, **kwargs):
        self.threads.add(threading.current_thread().name)
        self.entered.set()
        if not self.release.wait(180):
            raise TimeoutError("the test never opened the gate")
        return self.function(*args, **kwargs)


@pytest.fixture()
def browser_and_gates(paper_model, monkeypatch):
    require_browser()
    from playwright.sync_api import sync_playwright
    page = app_page(viewer3d=False)
    campbell = Gate(C.campbell_diagram)
    monkeypatch.setattr(C, "campbell_diagram", campbell)
    with served_in_process(page) as url, sync_playwright() as pw:
        browser = launch_browser(pw)
        try:
            yield browser, url, campbell, monkeypatch
        finally:
            campbell.release.set()
            browser.close()


def _open(browser, url, wait_for=PAINTED):
    page = browser.new_page(viewport={"width": 1400, "height": 1200})
    t0 = time.perf_counter()
    page.goto(url, timeout=120000)
    page.wait_for_function(wait_for, timeout=120000)
    page.locator(".corrcore-status").first.wait_for(state="visible", timeout=60000)
    return page, time.perf_counter() - t0


def test_a_second_session_is_served_while_the_first_computes(browser_and_gates):
    browser, url, campbell, _ = browser_and_gates
    a, paint_a = _open(browser, url)
    assert campbell.entered.wait(60), "the first session's computation did not start"
    # a light page: painted, empty plots, and it says it is computing
    assert a.evaluate(N_BRANCHES) == 0
    a.get_by_text(re.compile(r"Computing: wheelset model")).first.wait_for(state="visible", timeout=10000)
    a.screenshot(path=str(ARTIFACTS / "responsive-first-page-computing.png"), full_page=True)
    # while A's computation is held, B is served and painted, and a slider round trip is answered
    b, paint_b = _open(browser, url)
    t0 = time.perf_counter()
    set_widget(b, "Roughness wavelength (cm)", 15.6)
    b.wait_for_function(f"() => Math.abs(({EXCITATION_END})() - 300 / 3.6 / 0.156) < 1e-6", timeout=60000)
    round_trip = time.perf_counter() - t0
    assert not campbell.release.is_set() and a.evaluate(N_BRANCHES) == 0 and b.evaluate(N_BRANCHES) == 0
    assert campbell.threads and all(name.startswith("corrcore-session") for name in campbell.threads)
    # the gate opens: both pages fill in
    t0 = time.perf_counter()
    campbell.release.set()
    for page in (a, b):
        page.wait_for_function(READY, timeout=120000)
    filled = time.perf_counter() - t0
    print(f"first page painted in {paint_a:.2f} s; with its computation held, a second page painted in "
          f"{paint_b:.2f} s and answered a slider in {1000 * round_trip:.0f} ms; plots {filled:.2f} s after release")
    a.close()
    b.close()


def test_a_slider_only_schedules_its_computation(browser_and_gates):
    """With the receptance held, the speed slider still moves the Campbell speed line (a server round
    trip) and another session still answers; the receptance follows when the computation is let go."""
    browser, url, campbell, monkeypatch = browser_and_gates
    campbell.release.set()
    a, _ = _open(browser, url, READY)
    receptance = Gate(C.wheel_receptance)
    monkeypatch.setattr(C, "wheel_receptance", receptance)
    before = a.evaluate(RECEPTANCE_XZ0)
    set_widget(a, "Speed V (km/h)", 187)
    a.wait_for_function(f"() => ({SPAN})() === 187", timeout=60000)
    assert receptance.entered.wait(60) and not receptance.release.is_set()
    assert a.evaluate(RECEPTANCE_XZ0) == before
    b, paint_b = _open(browser, url)                       # another session is served meanwhile
    receptance.release.set()
    a.wait_for_function(f"() => ({RECEPTANCE_XZ0})() !== {before!r}", timeout=60000)
    print(f"with a receptance held, a second page painted in {paint_b:.2f} s")
    a.close()
    b.close()
