"""The served page's timing (docs/limits.md, "Latency"): how a session's results reach its page, a
speed slider whose moves reach the browser as one patch, and the browser's word that it has drawn the
first receptance and each later step of the page.
"""

from __future__ import annotations

import logging
import threading

import panel as pn
from bokeh.models import CustomJS

FIRST_DRAWN = "corrcore-first-drawn"
"""The tag the page puts on the receptance's source once it has drawn its first data."""
FIRST_DRAWN_WAIT_MS = 30000
"""How long (ms) :func:`when_first_drawn` waits for the tag before it goes on anyway (an error)."""
FIRST_DRAWN_JS = f"""
if (cb_obj.data.f.length > 0 && !cb_obj.tags.includes("{FIRST_DRAWN}"))
  requestAnimationFrame(() => requestAnimationFrame(() => {{
    if (!cb_obj.tags.includes("{FIRST_DRAWN}")) cb_obj.tags = [...cb_obj.tags, "{FIRST_DRAWN}"];
  }}));
"""


log = logging.getLogger(__name__)


class PageDelivery:
    """How one session's results reach its page: each callback on the session's next tick, with its
    document current and its changes held into one patch; what comes before the page has loaded waits
    for it, in order; nothing once the session has ended (close())."""

    def __init__(self, doc):
        self.doc = doc
        self.closed = False                        # the session has ended: no more page updates
        self._loaded = False                       # the page has loaded in the browser
        self._early: list = []                     # deliveries waiting for the page to load
        self._lock = threading.Lock()

    def deliver(self, callback) -> None:
        """``callback`` on the next tick once the page has loaded (what the state's engine hands in).
        Callable from any thread."""
        with self._lock:
            if not self._loaded:
                self._early.append(callback)
                return
            self.next_tick(callback)

    def page_loaded(self) -> None:
        """The page has loaded (``pn.state.onload``): what came early, then what comes now."""
        with self._lock:
            self._loaded = True
            early, self._early = self._early, []
            for callback in early:
                self.next_tick(callback)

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
                try:
                    callback()
                except Exception:
                    log.exception("updating the Corrugation Explorer page failed")
        try:
            if delay_ms is None:
                doc.add_next_tick_callback(run)
            else:
                doc.add_timeout_callback(run, delay_ms)
        except Exception:
            if not self.closed:        # the document went away under us only if the session ended
                raise

    def close(self) -> None:
        self.closed = True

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
    after it came: the page tags ``source`` with FIRST_DRAWN), or FIRST_DRAWN_WAIT_MS after this call
    if that never comes. The server cannot know when the page has drawn: the page's lower cards, sent
    as soon as the first results were, reached a loaded browser before it had drawn them and held the
    first plots up by 3 - 7 s (measured on a second tab)."""
    source.js_on_change("data", CustomJS(code=FIRST_DRAWN_JS))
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
