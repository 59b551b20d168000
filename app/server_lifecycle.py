"""Process-wide hooks of the ``panel serve app`` directory app.

Each browser session starts its own Viser 3D server (corrcore_app.viewer3d.open_hub) and stops it
when the session ends; here the server announces where they listen, starts the app's Dask client
(corrcore_app.dask_engine: a local cluster on loopback, or $CORRCORE_DASK_SCHEDULER) and builds the
paper wheelset on it if it is not in the model cache yet, both in the background so the first page
does not wait for them; the pages go without the BokehJS bundles the app does not use
(corrcore_app.served_page) and Panel's theme lookups are memoised (corrcore_app.server_speedups); a
session's load holds the 3D animations from its creation (corrcore_app.render_budget); at exit it
stops any 3D server left and closes the client and its cluster.
"""

import _path  # noqa: F401  (corrcore_app importable from a plain checkout)


def _warm_up():
    import logging
    import time

    from corrcore_app import compute, dask_engine
    log = logging.getLogger("corrcore_app")
    try:
        t0 = time.perf_counter()
        client = dask_engine.client()
        log.info("Dask client of the app started in %.1f s; dashboard %s", time.perf_counter() - t0,
                 client.dashboard_link)
        compute.wheelset_model("paper")
    except Exception:       # the first page reports it again
        log.exception("starting the Dask client or building the paper wheelset at start-up failed")


def on_server_loaded(server_context):
    import threading

    from corrcore_app import server_speedups
    from corrcore_app.served_page import leave_out_unused_bundles
    from corrcore_app.viewer3d import announce
    leave_out_unused_bundles()
    server_speedups.install()
    print(announce(), flush=True)
    threading.Thread(target=_warm_up, name="corrcore-warm-up", daemon=True).start()


def on_session_created(session_context):
    """The session's page is loading: every 3D animation holds its frame from now, before the server
    builds the session's document, until the page has drawn its first plots (explorer.page()) or the
    session ends (corrcore_app.render_budget)."""
    from corrcore_app import render_budget
    render_budget.page_loading(session_context.id)


def on_session_destroyed(session_context):
    from corrcore_app import render_budget
    render_budget.page_loaded(session_context.id)


def on_server_unloaded(server_context):
    from corrcore_app.dask_engine import shutdown
    from corrcore_app.viewer3d import stop_all_hubs
    stop_all_hubs()
    shutdown()
