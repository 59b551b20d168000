"""Process-wide hooks of the ``panel serve app`` directory app.

Each browser session starts its own Viser 3D server (corrcore_app.viewer3d.open_hub) and stops it
when the session ends; here the server announces where they listen, builds the paper wheelset in
the background (a child process, corrcore_app.builds) if it is not in the model cache yet, so the
first page does not wait for it, and stops any 3D server left at the end.
"""

import _path  # noqa: F401  (corrcore_app importable from a plain checkout)


def _warm_up():
    import logging

    from corrcore_app import compute
    try:
        compute.wheelset_model("paper")
    except Exception:       # the first page reports it again
        logging.getLogger("corrcore_app").exception("building the paper wheelset at start-up failed")


def on_server_loaded(server_context):
    import threading

    from corrcore_app.viewer3d import announce
    print(announce(), flush=True)
    threading.Thread(target=_warm_up, name="corrcore-warm-up", daemon=True).start()


def on_server_unloaded(server_context):
    from corrcore_app.viewer3d import stop_all_hubs
    stop_all_hubs()
