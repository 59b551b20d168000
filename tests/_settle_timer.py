"""A session timer run by hand, for what follows an input once it has settled (corrcore_app.settle:
the URL, the 3D scene at a new speed)."""

from __future__ import annotations

from corrcore_app.settle import SETTLE_MS


class SettleTimer:
    """``later(callback, ms)`` that keeps the callbacks until :meth:`run` (a Bokeh timeout, by hand);
    every wait asked for is the settling delay."""

    def __init__(self):
        self.waiting = []

    def later(self, callback, ms):
        assert ms == SETTLE_MS
        self.waiting.append(callback)

    def run(self) -> int:
        """Run the callbacks waiting now (not those they schedule); how many ran."""
        ready, self.waiting = self.waiting, []
        for callback in ready:
            callback()
        return len(ready)
