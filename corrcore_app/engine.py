"""The background engine of the app state: computations by kind, off the caller's thread, newest request wins.

:class:`corrcore_app.state.ExplorerState` never computes on the thread that changed a parameter: it hands
``compute`` (runs anywhere, touches no state) and ``finish(value, error)`` (applies the result to the state)
to an engine, under a *kind* ("wheelset", "receptance", "track", "scene"). Per kind:

- at most one computation runs; a request made while one runs waits, and a newer request replaces the
  waiting one unseen (a slider dragged over 20 positions computes the first and the last);
- ``finish`` is called only for the newest request of its kind (checked again on the thread that applies
  it), so a slow old result never overwrites a newer one; :meth:`Engine.cancel` drops a kind's requests.

Where the work runs and where ``finish`` runs are injected: ``spawn(job)`` starts a job and
``deliver(callback)`` runs a callback where the state may be changed. Three engines:

- :class:`Engine` (the default): both at once, on the caller's thread (tests, notebooks, scripts);
- :class:`ManualEngine`: jobs wait in a list until :meth:`ManualEngine.run_pending` (tests of ordering);
- :class:`ThreadEngine`: jobs on worker threads (one per lane of kinds), results delivered by a callable
  the caller gives (the served page hands in "on the session's next tick, under the document lock",
  corrcore_app.explorer).

No Panel or Bokeh here. The wear simulation, the track study and the wheelset builds run as tasks on
the app's Dask client (:mod:`corrcore_app.dask_engine`); the threads here only wait for them.
"""

from __future__ import annotations

import concurrent.futures
import logging
import threading
from collections.abc import Callable
from typing import Any

log = logging.getLogger(__name__)

Finish = Callable[[Any, "BaseException | None"], None]


class Engine:
    """Coalescing computations by kind; ``spawn`` and ``deliver`` default to "now, on this thread"."""

    def __init__(self, spawn: Callable[[Callable[[], None]], None] | None = None,
                 deliver: Callable[[Callable[[], None]], None] | None = None):
        self._spawn = spawn or (lambda job: job())
        self._deliver_to = deliver or (lambda callback: callback())
        self._lock = threading.Lock()
        self._newest: dict[str, int] = {}          # kind -> number of its newest request
        self._running: set[str] = set()            # kinds with a computation under way
        self._waiting: dict[str, tuple] = {}       # kind -> the request to start when the running one ends
        self.closed = False

    def submit(self, kind: str, compute: Callable[[], Any], finish: Finish) -> None:
        """Compute ``compute()`` in the background, then ``finish(value, error)`` via ``deliver`` if this is
        still the newest request of ``kind``."""
        if self.closed:
            return
        with self._lock:
            number = self._newest[kind] = self._newest.get(kind, 0) + 1
            request = (kind, number, compute, finish)
            if kind in self._running:
                self._waiting[kind] = request       # replaces an older waiting one: it never runs
                return
            self._running.add(kind)
        self._start(request)

    def cancel(self, kind: str) -> None:
        """Drop every request of ``kind`` made so far: none of them will ``finish``."""
        with self._lock:
            self._newest[kind] = self._newest.get(kind, 0) + 1
            self._waiting.pop(kind, None)

    def pending(self) -> set[str]:
        """Kinds with a computation running or waiting."""
        with self._lock:
            return set(self._running) | set(self._waiting)

    def deliver(self, callback: Callable[[], None]) -> None:
        """Run ``callback`` where the state may be changed (a served page's ``deliver`` drops it once the
        session has ended)."""
        self._deliver_to(callback)

    def close(self) -> None:
        """No more computations (the session has ended); running ones are not applied."""
        self.closed = True
        with self._lock:
            self._waiting.clear()

    # -- inside ---------------------------------------------------------------------------------
    def _start(self, request) -> None:
        try:
            self._spawn(lambda: self._work(*request))
        except RuntimeError:                       # the pool was shut down: the session ended
            if not self.closed:
                raise

    def _work(self, kind: str, number: int, compute, finish) -> None:
        try:
            value, error = compute(), None
        except Exception as exc:                   # handed to finish on the state's thread
            value, error = None, exc
        with self._lock:
            following = self._waiting.pop(kind, None)
            if following is None:
                self._running.discard(kind)
            current = self._newest.get(kind) == number
        if current and not self.closed:
            self.deliver(lambda: self._finish(kind, number, finish, value, error))
        if following is not None and not self.closed:
            self._start(following)

    def _finish(self, kind, number, finish, value, error) -> None:
        with self._lock:
            current = self._newest.get(kind) == number     # a newer request may have come meanwhile
        if current:
            finish(value, error)


class ManualEngine(Engine):
    """Jobs wait in :attr:`jobs` until :meth:`run_pending`; results are applied at once (tests)."""

    def __init__(self):
        self.jobs: list[Callable[[], None]] = []
        super().__init__(spawn=self.jobs.append)

    def run_pending(self) -> int:
        """Run the waiting jobs (and the ones they start) in order; returns how many ran."""
        n = 0
        while self.jobs:
            self.jobs.pop(0)()
            n += 1
        return n


class ThreadEngine(Engine):
    """Jobs on worker threads, one thread per *lane*; ``deliver`` is given by the caller (e.g. the
    session's next tick).

    ``lanes`` maps a kind to its lane (kinds not named share the lane ``"default"``). Jobs of one lane
    run one after the other, in the order they were asked for; lanes run in parallel. So a wheelset
    build of minutes does not hold up a slider, and the quick kinds do not run side by side, where
    the GIL would make each of them wait for the others (measured: a 20 ms receptance took 60 - 330 ms
    next to the 3D scene's job)."""

    def __init__(self, deliver: Callable[[Callable[[], None]], None], lanes: dict[str, str] | None = None,
                 name: str = "corrcore-session"):
        self._lanes = dict(lanes or {})
        self._pools: dict[str, concurrent.futures.ThreadPoolExecutor] = {}
        self._name = name
        super().__init__(deliver=deliver)

    def _start(self, request) -> None:
        lane = self._lanes.get(request[0], "default")
        with self._lock:
            if self.closed:
                return
            pool = self._pools.get(lane)
            if pool is None:
                pool = self._pools[lane] = concurrent.futures.ThreadPoolExecutor(
                    max_workers=1, thread_name_prefix=f"{self._name}-{lane}")
        try:
            pool.submit(self._work, *request).add_done_callback(_log_failure)
        except RuntimeError:                       # shut down meanwhile: the session ended
            if not self.closed:
                raise

    def close(self) -> None:
        super().close()
        with self._lock:
            pools = list(self._pools.values())
        for pool in pools:
            pool.shutdown(wait=False, cancel_futures=True)


def _log_failure(future: concurrent.futures.Future) -> None:
    if not future.cancelled() and future.exception() is not None:
        log.error("background job of the Corrugation Explorer failed", exc_info=future.exception())
