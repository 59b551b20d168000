"""What the 3D view costs the machine that draws it, and when it gives way to other work.

Without a GPU (a headless or virtual machine, some lab computers), Chromium renders the viser
client's WebGL in software, in its GPU process, which also composites every page's own frames. A
playing animation then takes about a core of that machine whatever its update rate: viser's client
draws continuously for 250 ms after each update it gets. Two things keep that cost down here: a
scene lit without what costs most to draw (:func:`light_scene`), and the animations holding their
frames while a page of the server loads (:func:`page_loading`). Figures: docs/limits.md, "Latency".
"""

from __future__ import annotations

import threading
import time

PAGE_LOAD_YIELD_S = 8.0
"""How long (s) at most the playing animations hold their frames for one page's load (:func:`page_loading`)."""
PAGE_CONNECT_WAIT_S = 4.0
"""How long (s) after its document is built a page's load holds the animations if no browser has
connected to its session: a request without a browser (curl, a link preview, a health check) would
otherwise hold them for PAGE_LOAD_YIELD_S. A browser connects 0.3 - 1.0 s after the page's answer
here (docs/limits.md, "Latency"); one released late only lets the animations play during its load."""
_page_loads: dict[object, float] = {}        # a loading page's session id -> perf_counter() deadline
_page_loads_lock = threading.Lock()


def page_loading(owner) -> None:
    """A page of this server is loading, until :func:`page_loaded` (``owner``: hashable, the page's
    session id) or PAGE_LOAD_YIELD_S from now: every scene's animation holds its frame meanwhile. Called
    as the server creates the session (``app/server_lifecycle.py``), before it builds its document, and
    again by the page's build (for a server that runs no such hook: ``pn.serve``, the tests'). Without
    a GPU the viewer's software rendering of a playing animation takes a core of the browser's machine
    whatever the frame rate (it draws as fast as it can while updates come), and the server's animation
    threads share the interpreter with the new page's build: a second tab's first plot beside a playing
    3D view came in 4.0 - 4.5 s, 2.6 s for an empty page (docs/limits.md, "Latency")."""
    with _page_loads_lock:
        _page_loads[owner] = time.perf_counter() + PAGE_LOAD_YIELD_S


def page_loaded(owner) -> None:
    """The page of ``owner`` has drawn its first plots (or is gone): the animations may play (idempotent)."""
    with _page_loads_lock:
        _page_loads.pop(owner, None)


def pages_loading() -> bool:
    """True while a page's load holds the animations (:func:`page_loading`)."""
    now = time.perf_counter()
    with _page_loads_lock:
        for key in [k for k, deadline in _page_loads.items() if deadline <= now]:
            del _page_loads[key]
        return bool(_page_loads)


def light_scene(scene) -> None:
    """Light the scene without what costs most to draw: viser's default lights without their shadow
    maps (no solid here casts or receives a shadow) and a hemisphere light instead of the default
    image-based environment map (a look close to it; compared on screenshots). Without a GPU, a frame
    of the paper wheelset's pair of copies took 0.37 s of Chromium's software rendering with viser's
    defaults and 0.12 s so (docs/limits.md, "Latency")."""
    scene.configure_default_lights(enabled=True, cast_shadow=False)
    scene.configure_environment_map(None)
    scene.add_light_hemisphere("/light", sky_color=(255, 255, 255), ground_color=(120, 120, 130), intensity=2.0)
