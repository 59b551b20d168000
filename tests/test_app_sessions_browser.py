"""Browser sessions are separate and end cleanly, driven in headless Chromium.

The app is served in this process (``pn.serve``, threaded; _app_server.served_in_process) so the tests
can look at the server's objects: each session's own viser server and the clients connected to it, and
the wear tasks on the app's Dask scheduler. Sessions are discarded 10 s after their tab closes (Bokeh's
default is 15 - 32 s), so the tests also see what happens when the session is destroyed; a closed tab's
work ends before that, on the websocket's ConnectionLost (how soon: benchmarks/bench_app.py).
"""

from __future__ import annotations

import logging
import time

import pytest
from _app_server import (
    ARTIFACTS,
    app_page,
    click,
    launch_browser,
    require_browser,
    served_in_process,
    set_widget,
    viser_port_of,
    wear_tasks,
)

pytestmark = pytest.mark.browser

SESSION_LIFETIME_MS = 10000
READY = ("() => window.Bokeh && Bokeh.documents.length > 0 && Bokeh.documents[0].get_model_by_name('campbell_lines')"
         " && Bokeh.documents[0].get_model_by_name('campbell_lines').data.xs.length > 0")


class _Errors(logging.Handler):
    """Every ERROR record of the process (a traceback on a dead document would be one)."""

    def __init__(self):
        super().__init__(logging.ERROR)
        self.records: list[logging.LogRecord] = []

    def emit(self, record):
        self.records.append(record)


def _wait(predicate, timeout: float, what: str, step: float = 0.05):
    deadline = time.perf_counter() + timeout
    while time.perf_counter() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(step)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="module")
def served(paper_model):
    require_browser()
    from playwright.sync_api import sync_playwright
    errors = _Errors()
    logging.getLogger().addHandler(errors)
    try:
        with served_in_process(app_page(), SESSION_LIFETIME_MS) as url, sync_playwright() as pw:
            browser = launch_browser(pw)
            yield browser, url, errors
            browser.close()
    finally:
        logging.getLogger().removeHandler(errors)


def _open(browser, url):
    context = browser.new_context(viewport={"width": 1500, "height": 1400})
    page = context.new_page()
    page.goto(url, timeout=120000)
    page.wait_for_function(READY, timeout=120000)
    # attached is enough (its port is read from it); two software-rendered 3D views can keep a loaded
    # page's main thread from answering a visibility poll for a while
    page.wait_for_selector("iframe.corrcore-viser", state="attached", timeout=180000)
    return context, page


def _hub_of(page):
    from corrcore_app.viewer3d import open_hubs
    port = viser_port_of(page)
    return next((h for h in open_hubs() if h.port == port), None)


def test_each_session_has_its_own_scene(served):
    """Two browser contexts, two geometries: each session's viser server has one client, its own
    solid on show; one tab's choice never reaches the other's scene."""
    browser, url, errors = served
    (ctx_a, a), (ctx_b, b) = _open(browser, url), _open(browser, url)
    try:
        hub_a, hub_b = _hub_of(a), _hub_of(b)
        assert hub_a is not None and hub_b is not None and hub_a is not hub_b and hub_a.port != hub_b.port
        set_widget(b, "Geometry", "thin-disc")
        _wait(lambda: hub_b.geometry_key == "thin-disc", 120, "the thin disc in tab B's scene")
        _wait(lambda: len(hub_a.server.get_clients()) == 1 and len(hub_b.server.get_clients()) == 1, 30,
              "one 3D client per session")
        # the scene's animation thread takes the new solid up within a frame or two
        _wait(lambda: 0 < hub_a.scene.n_vertices != hub_b.scene.n_vertices > 0, 10, "both solids drawn")
        assert hub_a.geometry_key == "paper"
        time.sleep(1.0)
        a.screenshot(path=str(ARTIFACTS / "sessions-a-paper.png"))
        b.screenshot(path=str(ARTIFACTS / "sessions-b-thin-disc.png"))
        assert hub_a.geometry_key == "paper"           # still: B's choice did not reach A's scene
    finally:
        ctx_a.close()
        ctx_b.close()


def test_closing_a_tab_ends_its_wear_run_and_its_scene(served, monkeypatch):
    """Closing the tab ends its work on the connection loss, while Bokeh still holds the session: its
    wear tasks leave the scheduler and its viser server stops before the session is discarded; the
    other session keeps its scene; when Bokeh discards the session later, nothing is logged as an
    error."""
    from corrcore_app.explorer import CorrugationExplorer
    from corrcore_app.viewer3d import open_hubs
    discarded = []                                     # the hubs of the sessions Bokeh has discarded
    session_closed = CorrugationExplorer._session_closed

    def record(self, context):
        discarded.append(self._hub)
        session_closed(self, context)
    monkeypatch.setattr(CorrugationExplorer, "_session_closed", record)
    browser, url, errors = served
    context, page = _open(browser, url)
    keep_context, keep = _open(browser, url)           # another session, which must keep its scene
    try:
        hub, other = _hub_of(page), _hub_of(keep)
        # both 3D views connected first (an attached iframe's client may connect seconds later on a loaded machine)
        _wait(lambda: len(hub.server.get_clients()) == len(other.server.get_clients()) == 1, 120, "the 3D views")
        click(page, ".corrcore-wear-run button")
        _wait(wear_tasks, 30, "the wear tasks")
        time.sleep(1.0)
        n_errors = len(errors.records)
        context.close()
        _wait(lambda: not wear_tasks(), 60, "the wear tasks to leave the scheduler")
        _wait(lambda: hub not in open_hubs(), 60, "the tab's viser server to stop")
        assert hub not in discarded, "the tab's work ended only when Bokeh discarded its session"
        assert other in open_hubs() and len(other.server.get_clients()) == 1
        _wait(lambda: hub in discarded, SESSION_LIFETIME_MS / 1000 + 30, "Bokeh to discard the closed session")
        time.sleep(1.0)
        # a cancel restarts the workers that ran the tab's tasks on purpose (a task cannot be interrupted:
        # docs/limits.md), and distributed reports the forced close and the restart at ERROR level
        restart = ("did not shut down within", "to reconnect after restarting")
        logged = [f"{r.name}: {r.getMessage()}" for r in errors.records[n_errors:]
                  if not (r.name.startswith("distributed.") and any(m in r.getMessage() for m in restart))]
        assert logged == [], f"errors logged after the tab closed: {logged}"
        assert other in open_hubs()
    finally:
        keep_context.close()


def test_a_page_about_to_go_lets_its_3d_view_go_first(served):
    """On ``beforeunload`` (a reload, another address, the tab closed) the page removes its 3D iframe at
    once, so its software-rendered animation stops before the next page's request is answered
    (served_page.release_3d_on_unload): the session's viser server loses its client. A
    ``beforeunload`` that is not followed by an unload gives the 3D view back RESTORE_3D_MS later."""
    from corrcore_app.served_page import RESTORE_3D_MS
    browser, url, errors = served
    context, page = _open(browser, url)
    try:
        hub = _hub_of(page)
        _wait(lambda: len(hub.server.get_clients()) == 1, 120, "the 3D view's client")
        page.evaluate("() => window.dispatchEvent(new Event('beforeunload'))")
        assert page.locator("iframe.corrcore-viser").count() == 0
        _wait(lambda: len(hub.server.get_clients()) == 0, 30, "the 3D client to leave")
        # back within the restore delay, plus a loaded machine's reconnection (tens of seconds at worst)
        page.locator("iframe.corrcore-viser").first.wait_for(state="attached", timeout=RESTORE_3D_MS + 10000)
        _wait(lambda: len(hub.server.get_clients()) == 1, 120, "the 3D view's client back")
    finally:
        context.close()


def test_a_loading_page_holds_the_3d_animations_until_its_first_plots(served, monkeypatch):
    """A served page's load holds every session's 3D animation (render_budget.page_loading, from the page's
    build) until the browser has drawn its first receptance (render_budget.page_loaded), not to the time
    limit: the frames of a playing 3D view beside it are software rendering on the cores the load needs."""
    from corrcore_app import render_budget
    browser, url, errors = served
    calls = []
    loading, loaded = render_budget.page_loading, render_budget.page_loaded
    monkeypatch.setattr(render_budget, "page_loading", lambda owner: (calls.append(("loading", owner)), loading(owner)))
    monkeypatch.setattr(render_budget, "page_loaded", lambda owner: (calls.append(("loaded", owner)), loaded(owner)))
    context = browser.new_context(viewport={"width": 1500, "height": 1400})
    try:
        page = context.new_page()
        page.goto(url, timeout=120000)
        page.wait_for_function(READY, timeout=120000)
        # the session is open: its page_loaded comes from the first plots drawn, not from its end
        # (the calls of the earlier tests' sessions, ending now, are left out)
        owner = next(o for kind, o in calls if kind == "loading")
        _wait(lambda: ("loaded", owner) in calls, 60, "the page's first plots to release the hold")
        assert calls.index(("loading", owner)) < calls.index(("loaded", owner))
        assert not render_budget.pages_loading()
    finally:
        context.close()
