"""What follows an input once it has been still for a while: one callback after a drag's last step,
not one per step. No Panel import here: the session's timer is handed in.

Used for what a slider step does not need at once and what costs the page a round trip or a redraw:
the URL (corrcore_app/url_state.py) and the 3D scene at a new speed (corrcore_app/state.py): without a
GPU, the viser client's software rendering of each new scene took the cores the next step needed.
Measured on the served page with the 3D view paused, steps every ~0.4 s (docs/limits.md, "Latency"):
the slider's median step to the new receptance 210 - 277 ms with the scene following every step,
112 - 117 ms with the scene following once the speed has settled.
"""

from __future__ import annotations

from collections.abc import Callable

SETTLE_MS = 400
"""How long (ms) an input stays still before what follows it at leisure follows."""


class Settled:
    """``callback()`` once the calls of :meth:`poke` have stopped: ``delay_ms`` after a poke, if none came
    since, else ``delay_ms`` later again. ``later(callback, ms)`` runs ``callback`` after ``ms`` (a
    served session's timer); without one (notebooks, tests, the command line) a poke calls back at once."""

    def __init__(self, callback: Callable[[], None], later: Callable[[Callable[[], None], int], None] | None = None,
                 delay_ms: int = SETTLE_MS):
        self.callback, self.later, self.delay_ms = callback, later, delay_ms
        self._pokes = 0                    # pokes since a check was scheduled (0: none scheduled)

    def poke(self) -> None:
        if self.later is None:
            self.callback()
            return
        self._pokes += 1
        if self._pokes == 1:
            self.later(self._check, self.delay_ms)

    def _check(self) -> None:
        if self._pokes > 1:
            self._pokes = 1
            self.later(self._check, self.delay_ms)
            return
        self._pokes = 0
        self.callback()
