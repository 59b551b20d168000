"""Two pieces of the served page's timing (docs/limits.md, "Latency"): a speed slider whose moves
reach the browser as one patch, and the browser's word that it has drawn the first receptance.
"""

from __future__ import annotations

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


class HeldFloatSlider(pn.widgets.FloatSlider):
    """A FloatSlider whose moves are processed under ``pn.io.hold``: what one speed step changes (lines,
    markers, readouts) reaches the browser as one patch and one repaint, not a message per change (a
    served Panel widget event is processed unheld; measured: ten messages per step)."""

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
    done = []

    def first() -> None:
        if not done:
            done.append(True)
            callback()

    def tagged(attr, old, new) -> None:
        if FIRST_DRAWN in new:
            first()
    source.on_change("tags", tagged)
    doc.add_timeout_callback(first, FIRST_DRAWN_WAIT_MS)
