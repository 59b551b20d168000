"""The served page's timing (docs/limits.md, "Latency"): how a session's results reach its page, a
speed slider whose moves reach the browser as one patch, and the browser's word that it has drawn the
first receptance and each later step of the page.
"""

from __future__ import annotations

import functools
import inspect
import logging

import panel as pn
from bokeh.models import CustomJS

from corrcore_app import render_budget

FIRST_DRAWN = "corrcore-first-drawn"
"""The tag the page puts on the receptance's source once it has drawn its first data."""
FIRST_DRAWN_WAIT_MS = 30000
"""How long (ms) :func:`when_first_drawn` waits for the tag before it goes on anyway (an error)."""
FIRST_DRAWN_JS = f"""
if (source.data.f.length > 0 && !source.tags.includes("{FIRST_DRAWN}"))
  requestAnimationFrame(() => requestAnimationFrame(() => {{
    if (!source.tags.includes("{FIRST_DRAWN}")) source.tags = [...source.tags, "{FIRST_DRAWN}"];
  }}));
"""
"""The page's side of :func:`when_first_drawn` (``source``: the receptance's), run when the source's
data changes and once the document is ready (data that came with the document)."""


log = logging.getLogger(__name__)


def _update_page(callback) -> None:
    """``callback()``, a failure logged: one update of the page does not stop the next."""
    try:
        callback()
    except Exception:
        log.exception("updating the Corrugation Explorer page failed")


class PageDelivery:
    """How one session's results reach its page: each callback on the session's next tick, with its
    document current and its changes held into one patch; nothing once the session has ended (close()).

    A result that comes before the browser has connected is put in the document at once, and the page
    pulls it with the document: its first plots come with it, not a round trip after the page has
    loaded (measured: the first receptance 0.23 - 0.35 s after the document when every result waited
    for the load; docs/limits.md, "Latency"). One that comes once the browser has connected, before
    the page has loaded (``pn.state.onload``), waits for the load, in order: until then Panel drops
    what a hold changes (``panel.io.document.hold`` counts on the document's full serialisation at the
    load), and a page that has already pulled the document would never get it (seen: a first
    session's Campbell diagram never came)."""

    def __init__(self, doc):
        self.doc = doc
        self.session_id = doc.session_context.id    # the key of the page's load (render_budget.page_loading)
        self.closed = False                        # the session has ended: no more page updates
        self._loaded = False                       # the page has loaded in the browser
        self._early: list = []                     # deliveries waiting for the page to load

    def deliver(self, callback) -> None:
        """``callback`` on the session's next tick: then, if the browser has connected and the page
        has not loaded yet, once it has (what the state's engine hands in). Callable from any thread."""
        self.next_tick(lambda: self._now_or_at_load(callback))

    def _now_or_at_load(self, callback) -> None:
        """On the session's tick (where Bokeh also connects a browser and answers its pull). What comes
        while earlier results still wait joins them, so that results reach the page in order."""
        if self._early or (not self._loaded and self.browser_connected()):
            self._early.append(callback)
        else:
            callback()

    def browser_connected(self) -> bool:
        """Whether a browser has connected to the session (it pulls the document as it connects).
        Without Bokeh's session at hand, True: the result then waits for the load."""
        session = getattr(self.doc.session_context, "_session", None)
        return session is None or session.connection_count > 0

    def hold_3d_for_load(self) -> None:
        """Every 3D animation holds its frame for the page's load (render_budget.page_loading), until its
        first plots are drawn (release_3d_hold), the session ends (close), or, if no browser has
        connected by then, render_budget.PAGE_CONNECT_WAIT_S from now (release_if_unconnected)."""
        render_budget.page_loading(self.session_id)
        self.next_tick(self.release_if_unconnected, delay_ms=int(1000 * render_budget.PAGE_CONNECT_WAIT_S))

    def release_3d_hold(self) -> None:
        """The page's load holds the 3D animations no longer (idempotent)."""
        render_budget.page_loaded(self.session_id)

    def release_if_unconnected(self) -> None:
        """If no browser has connected to the session (a request without one: curl, a health check),
        release_3d_hold."""
        if not self.browser_connected():
            self.release_3d_hold()

    def page_loaded(self) -> None:
        """The page has loaded (``pn.state.onload``): what waited, in order, on the next tick."""
        self._loaded = True
        self.next_tick(self._run_early)

    def _run_early(self) -> None:
        while self._early:
            _update_page(self._early.pop(0))

    def next_tick(self, callback, delay_ms: int | None = None) -> None:
        """``callback()`` on the session's next tick (or ``delay_ms`` later), held into one patch."""
        if self.closed:
            return
        from panel.io.document import hold
        from panel.io.state import set_curdoc
        doc = self.doc

        def run():
            if self.closed:
                return
            with set_curdoc(doc), hold(doc):        # what one result changes reaches the browser as one patch
                _update_page(callback)
        try:
            if delay_ms is None:
                doc.add_next_tick_callback(run)
            else:
                doc.add_timeout_callback(run, delay_ms)
        except Exception:
            if not self.closed:        # the document went away under us only if the session ended
                raise

    def close(self) -> None:
        """The session has ended: no more page updates, and its load holds the 3D animations no longer."""
        self.closed = True
        self.release_3d_hold()

SENT, DRAWN = "corrcore-sent-", "corrcore-drawn-"
"""Tag prefixes of :func:`when_drawn`: the server's "sent" and the page's "drawn" of one step."""
DRAWN_JS = f"""
for (const tag of cb_obj.tags) {{
  if (typeof tag !== "string" || !tag.startsWith("{SENT}")) continue;
  const drawn = "{DRAWN}" + tag.slice({len(SENT)});
  if (!cb_obj.tags.includes(drawn))
    requestAnimationFrame(() => requestAnimationFrame(() => {{
      if (!cb_obj.tags.includes(drawn)) cb_obj.tags = [...cb_obj.tags, drawn];
    }}));
}}
"""


class HeldFloatSlider(pn.widgets.FloatSlider):
    """A FloatSlider whose moves are processed under ``pn.io.hold``: what one speed step changes (lines,
    markers, readouts) reaches the browser as one patch and one repaint, not a message per change (a
    served Panel widget event is processed unheld; measured: ten messages per step), and at once: Panel
    waits ``_debounce`` (50 ms) before it processes a browser's change, to gather a burst of them; the
    state's engine already lets only the newest request of a kind wait (measured: each step's
    receptance started 48 ms later with the wait)."""

    _debounce = 0

    def _process_events(self, events: dict) -> None:
        with pn.io.hold():
            super()._process_events(events)


def when_first_drawn(doc, source, callback) -> None:
    """``callback()`` once, when the browser has drawn ``source``'s first data (two animation frames
    after it came, or after the document was ready if it came with the document: the page tags
    ``source`` with FIRST_DRAWN), or FIRST_DRAWN_WAIT_MS after this call if that never comes. The
    server cannot know when the page has drawn: the page's lower cards, sent as soon as the first
    results were, reached a loaded browser before it had drawn them and held the first plots up by
    3 - 7 s (measured on a second tab)."""
    drawn = CustomJS(args=dict(source=source), code=FIRST_DRAWN_JS)
    source.js_on_change("data", drawn)
    doc.js_on_event("document_ready", drawn)
    source.js_on_change("tags", CustomJS(code=DRAWN_JS))         # the page's side of when_drawn()
    _once_tagged(doc, source, FIRST_DRAWN, callback)


def when_drawn(doc, source, callback) -> None:
    """``callback()`` once the browser has drawn what the current tick sends (two animation frames after
    it applied the tick's patch), or FIRST_DRAWN_WAIT_MS after this call if that never comes. Call it in
    the tick that changes the page; ``source``: a model the page has, passed to when_first_drawn()
    before (which installed the page's side). The page's steps then reach the browser one after the
    other: sent together, a loaded browser drew the 3D view and the track receptance only once it had
    built the lower cards too (8 s after the first plot on a second tab, against ~2 s one after the
    other)."""
    step = f"{sum(str(t).startswith(SENT) for t in source.tags)}"
    _once_tagged(doc, source, DRAWN + step, callback)
    source.tags = [*source.tags, SENT + step]


def _once_tagged(doc, source, tag: str, callback) -> None:
    """``callback()`` once: when the page puts ``tag`` on ``source``, or FIRST_DRAWN_WAIT_MS from now."""
    done = []

    def once() -> None:
        if not done:
            done.append(True)
            callback()

    def tagged(attr, old, new) -> None:
        if tag in new:
            once()
    source.on_change("tags", tagged)
    doc.add_timeout_callback(once, FIRST_DRAWN_WAIT_MS)


VISER_FRAME_CLASS = "corrcore-viser"
"""The CSS class of the page's 3D iframe (explorer.view3d)."""
RESTORE_3D_MS = 3000
"""How long (ms) after a ``beforeunload`` that did not unload the page its 3D view comes back."""
RELEASE_3D_JS = f"""
if (!window.__corrcore_release_3d) {{
  window.__corrcore_release_3d = true;
  window.addEventListener("beforeunload", () => {{
    const frames = [];
    const walk = (root) => {{
      for (const frame of root.querySelectorAll("iframe.{VISER_FRAME_CLASS}"))
        frames.push([frame, frame.parentNode, frame.nextSibling]);
      for (const el of root.querySelectorAll("*")) if (el.shadowRoot) walk(el.shadowRoot);
    }};
    walk(document);
    for (const [frame] of frames) frame.remove();
    setTimeout(() => {{
      for (const [frame, parent, next] of frames) if (!frame.isConnected) parent.insertBefore(frame, next);
    }}, {RESTORE_3D_MS});
  }});
}}
"""


def release_3d_on_unload(doc) -> None:
    """The page removes its 3D iframe when it is about to go (``beforeunload``: a reload, another
    address, the tab closed), and puts it back RESTORE_3D_MS later if it is still there. A reload's
    request is sent before the old page unloads, and the old page's 3D view went on animating in
    software WebGL until the new page's answer came, on the cores the server needs to build it
    (docs/limits.md, "Latency")."""
    doc.js_on_event("document_ready", CustomJS(code=RELEASE_3D_JS))


UNUSED_BUNDLES = ("bokeh-gl",)
"""BokehJS's bundles the served pages go without, besides MathJax's: WebGL's (the app's plots draw on
canvas: corrcore_app.growth_view; a browser test checks the whole page's plots). Not ``bokeh-tables``,
though the app shows no table: Panel's own bundle needs it (without it no page loads)."""


def leave_out_unused_bundles() -> None:
    """Served pages without the BokehJS bundles the app never uses. MathJax's (``bokeh-mathjax.min.js``,
    1.8 MB): Panel adds it to every page that has a Markdown or HTML pane, in case its text holds TeX;
    the app's text holds none (a test reads it). Measured on a reload of the page, the browser's time
    from the page's answer to its scripts run: 0.26 - 0.90 s with the bundle, 0.23 - 0.34 s without.
    UNUSED_BUNDLES (194 kB of the 2.9 MB of scripts left): Panel adds every one of BokehJS's bundles
    (docs/limits.md, "Latency"). Process-wide (the server's start); idempotent."""
    import panel.io.server as panel_server
    bundle = panel_server.bundle_resources
    if getattr(bundle, "corrcore_trimmed", False):
        return
    if "enable_mathjax" not in inspect.signature(bundle).parameters:
        raise RuntimeError("panel.io.server.bundle_resources takes no enable_mathjax: this Panel is not the one "
                           "environment.txt pins")

    @functools.wraps(bundle)
    def trimmed(roots, resources, *args, **kwargs):
        if resources is not None:
            resources = resources.clone()
            resources.components[:] = [c for c in resources.components if c not in UNUSED_BUNDLES]
        return bundle(roots, resources, *args, **{**kwargs, "enable_mathjax": False})

    trimmed.corrcore_trimmed = True
    panel_server.bundle_resources = trimmed
