"""Process-wide hooks of the ``panel serve app`` directory app.

Each browser session starts its own Viser 3D server (corrcore_app.viewer3d.open_hub) and stops it
when the session ends; here the server announces where they listen and stops any left at the end.
"""

import _path  # noqa: F401  (corrcore_app importable from a plain checkout)


def on_server_loaded(server_context):
    from corrcore_app.viewer3d import announce
    print(announce(), flush=True)


def on_server_unloaded(server_context):
    from corrcore_app.viewer3d import stop_all_hubs
    stop_all_hubs()
