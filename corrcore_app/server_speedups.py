"""Panel's theme lookups answered from memory on the server (installed at the server's start: ``install``).

Each Panel component asks its design for the theme's modifiers (``Design._get_modifiers``) every time
it makes a Bokeh model and every time one of its properties changes. Each time, the theme's
``base_css`` and ``css`` are read, and they are ``param.Filename`` parameters: every read resolves its
path on disk (``os.path.isfile``). Measured: 0.20 ms a lookup, 477 lookups to build the whole page
(about 95 ms of the server's event loop for each new session), and a lookup for each property a speed
step changes; memoised, 2 us a lookup (docs/limits.md, "Latency").

The modifiers depend only on the design, the component's type, the theme (its files, which the app
never changes), whether the styles are isolated and whether the document is served: they are worked
out once per such key. Panel copies the outer dictionary it returns and replaces its stylesheet list
(``Design._patch_modifiers``), so each call gets its own copy of that dictionary; the values are the
ones Panel's own cache (``Design._resolve_modifiers``) already shares between calls.
"""

from __future__ import annotations

_MAX_KEYS = 4096
"""Bound of the memo (a page has a few dozen component types)."""


def install() -> None:
    """Memoise ``panel.theme.base.Design._get_modifiers`` by (design, component type, theme, isolated,
    served). Process-wide; idempotent."""
    from panel.io.state import state
    from panel.theme.base import Design

    lookup = Design.__dict__["_get_modifiers"].__func__
    if getattr(lookup, "corrcore_memoised", False):
        return
    memo: dict = {}                  # a race computes a key twice, harmlessly: no lock

    def get_modifiers(cls, viewable, theme=None, isolated=True):
        served = bool(state.curdoc.session_context) if not state._is_pyodide and state.curdoc else False
        key = (cls, type(viewable), theme, isolated, served)
        try:
            found = memo.get(key)
        except TypeError:                       # an unhashable theme: Panel's own lookup
            return lookup(cls, viewable, theme, isolated)
        if found is None:
            found = lookup(cls, viewable, theme, isolated)
            if len(memo) < _MAX_KEYS:
                memo[key] = found
        modifiers, child_modifiers = found
        return dict(modifiers), child_modifiers

    get_modifiers.corrcore_memoised = True
    Design._get_modifiers = classmethod(get_modifiers)
