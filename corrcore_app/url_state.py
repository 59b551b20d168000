"""The sidebar's inputs in the page's URL query, both ways, so that a link reopens the same view.

Panel's ``Location.sync`` keeps a Parameterized and the query in step. It is given here a loose copy
of the state's inputs (:class:`UrlLink`): the same names and types, without bounds or choices, so
that the state stays the one that validates (a link's invalid value is reported and skipped, input by
input). The state's changes reach the copy, and so the query, once they have settled for
``URL_DELAY_MS``: a drag of the speed slider is one history entry, not one per step, and the steps do
not each pay a round trip of the URL (the browser reports every new query back to the server).
Measured on the served page: 20 - 60 ms of a step's 200 - 280 ms slider-to-redraw time
(docs/limits.md, "Latency"). No Panel import here: the location and the timer are handed in.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import param

from corrcore_app.settle import SETTLE_MS, Settled

URL_DELAY_MS = SETTLE_MS
"""How long (ms) the inputs stay still before the URL follows them."""


def loose(parameter: param.Parameter) -> param.Parameter:
    """A parameter of ``parameter``'s value type with no bounds or choices (None allowed)."""
    default = parameter.default
    if isinstance(parameter, param.Boolean):
        return param.Boolean(default, allow_None=True)
    if isinstance(parameter, param.Integer):
        return param.Integer(default, allow_None=True)
    if isinstance(parameter, param.Number):
        return param.Number(default, allow_None=True)
    return param.String(None if default is None else str(default), allow_None=True)


class UrlLink:
    """``names`` of ``state`` in the query of ``location`` (a Panel Location): the link's values go to
    the state now (those it refuses to ``refused(values)``, and the query is then rewritten), later
    changes of the query at once; the state's changes to the query ``URL_DELAY_MS`` after the last.
    ``later(callback, ms)`` runs ``callback`` after ``ms`` (the session's timer)."""

    def __init__(self, state: param.Parameterized, names: Iterable[str], location,
                 later: Callable[[Callable[[], None], int], None], refused: Callable[[dict], None],
                 delay_ms: int = URL_DELAY_MS):
        self.state, self.names, self._refused = state, list(names), refused
        self._writing = False
        self._settle = Settled(self._write, later, delay_ms)
        cls = type("UrlInputs", (param.Parameterized,), {n: loose(state.param[n]) for n in self.names})
        self.query = cls(**{n: getattr(state, n) for n in self.names})
        self.query.param.watch(self._to_state, self.names)
        location.sync(self.query, {n: n for n in self.names}, on_error=refused)
        state.param.watch(self._from_state, self.names)

    def _to_state(self, *events) -> None:
        """The query changed (the link, the browser's history): the state follows, input by input."""
        if self._writing:
            return
        new, bad = {e.name: e.new for e in events}, {}
        for name in (n for n in self.names if n in new):   # in order: the geometry before the speed it bounds
            try:
                self.state.param.update({name: new[name]})
            except Exception:
                bad[name] = new[name]
        if bad:
            self._refused(bad)
            self._write()                           # the query shows what the state took

    def _from_state(self, *events) -> None:
        self._settle.poke()                         # the query follows once the inputs have settled

    def _write(self) -> None:
        self._writing = True
        try:
            self.query.param.update({n: getattr(self.state, n) for n in self.names})
        finally:
            self._writing = False
