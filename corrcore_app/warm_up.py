"""A worker plugin of the app's Dask client (:mod:`corrcore_app.dask_engine`): each worker, as it starts
(a restarted one too), loads what a wheelset build needs, so that the first model a user asks for
builds at the speed of the next ones.

Measured on this machine (2 process workers, thin disc at h = 20 mm): the first build on a cold
worker took 0.70 s of task time, on a warm one 0.26 s, the build itself 0.24 s. The warm-up builds
the ring preset up to n = 2 (not cached) in a thread of the worker: 0.3 - 1 s of its start, while it
already takes tasks.
"""

from __future__ import annotations

import logging
import threading

from distributed.diagnostics.plugin import WorkerPlugin

log = logging.getLogger(__name__)
DONE = threading.Event()
"""Set in a worker once its warm-up build has finished."""


class WarmUp(WorkerPlugin):
    """Start :func:`warm_up` in a thread of each worker as it starts."""

    name = "corrcore-warm-up"
    idempotent = True

    def setup(self, worker) -> None:
        threading.Thread(target=warm_up, name="corrcore-warm-up", daemon=True).start()


def warm_up() -> None:
    """Build the ring preset (harmonics n <= 2, not cached): the modules of a build (the FE assembly,
    scipy's sparse eigen solvers) are imported and run once. A failure is only logged: the build it
    prepares would meet it again and report it."""
    try:
        from corrcore.wheelset import preset_geometry
        from corrcore.wheelset.build import build_model
        build_model(preset_geometry("ring"), n_max=2)
        DONE.set()
    except Exception:           # e.g. MemoryError under a running build's address-space limit
        log.debug("the worker's warm-up build failed", exc_info=True)
