"""Long runs in steps, off the event loop, with progress, cancel and a cache of finished runs.

A run is a generator (``steps()``, no arguments) that yields one partial result per step. A
:class:`StudyRunner` calls ``next()`` in a worker thread (``asyncio.to_thread``), so the loop awaiting
:meth:`StudyRunner.run` keeps serving while a step computes, and hands each partial result to
``on_step`` on that loop. ``on_step`` must not touch a page itself: the run objects of
:mod:`corrcore_app.runs` pass their changes through the state's engine. :meth:`StudyRunner.cancel`
is checked between steps, and a generator may poll :meth:`StudyRunner.cancelled` inside a long step
(the app's generators do, while they wait for their Dask tasks, and cancel them). Finished runs are
kept by their inputs in a :class:`RunCache` (shareable between sessions): asking again replays a copy
at once. The app's track what-if study and wear simulation run through this.
"""

from __future__ import annotations

import asyncio
import copy
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator

import numpy as np

_DONE = object()
DEFAULT_MAX_ENTRIES = 16
DEFAULT_MAX_BYTES = 256 * 2**20


def estimate_bytes(obj, _depth: int = 0) -> int:
    """Rough size in bytes of a run's results: numpy ``nbytes`` plus the containers and scalars."""
    if isinstance(obj, np.ndarray):
        return int(obj.nbytes) + 112
    if _depth > 20:
        return sys.getsizeof(obj)
    if isinstance(obj, dict):
        return sys.getsizeof(obj) + sum(estimate_bytes(k, _depth + 1) + estimate_bytes(v, _depth + 1)
                                        for k, v in obj.items())
    if isinstance(obj, (list, tuple)):
        return sys.getsizeof(obj) + sum(estimate_bytes(v, _depth + 1) for v in obj)
    return sys.getsizeof(obj)


class RunCache:
    """Finished runs by key, thread-safe: at most ``max_entries`` and ``max_bytes`` (estimated with
    :func:`estimate_bytes`), least recently used first out (a replay counts as a use). Stores and
    hands out deep copies, so no caller's mutation reaches another caller (or session)."""

    def __init__(self, max_entries: int = DEFAULT_MAX_ENTRIES, max_bytes: int = DEFAULT_MAX_BYTES):
        self.max_entries, self.max_bytes = int(max_entries), int(max_bytes)
        self._entries: OrderedDict = OrderedDict()     # key -> (results, size)
        self._lock = threading.Lock()
        self.nbytes = 0

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key) -> bool:
        with self._lock:
            return key in self._entries

    def get(self, key) -> list | None:
        """A copy of the cached results of ``key`` (refreshing it), or None."""
        with self._lock:
            if key not in self._entries:
                return None
            self._entries.move_to_end(key)
            results = self._entries[key][0]
        return copy.deepcopy(results)

    def put(self, key, results: list) -> None:
        """Keep a copy of ``results``; evict the least recently used beyond the bounds. A run larger
        than ``max_bytes`` on its own is not kept."""
        size = estimate_bytes(results)
        if size > self.max_bytes:
            return
        kept = copy.deepcopy(results)
        with self._lock:
            if key in self._entries:
                self.nbytes -= self._entries.pop(key)[1]
            self._entries[key] = (kept, size)
            self.nbytes += size
            while len(self._entries) > self.max_entries or self.nbytes > self.max_bytes:
                self.nbytes -= self._entries.popitem(last=False)[1][1]

    def keys(self) -> list:
        with self._lock:
            return list(self._entries)


class Cancelled(Exception):
    """Raised inside a run when the user cancelled it."""


class StudyRunner:
    """Runs one run at a time (one per run object of a session); thread-safe cancel; results cached by key."""

    def __init__(self, cache: RunCache | None = None):
        """``cache``: share one (e.g. process-wide, so sessions reuse each other's finished runs)."""
        self._cache = RunCache() if cache is None else cache
        self._cancel = threading.Event()
        self._closed = False
        self.running = False

    def cancel(self) -> None:
        self._cancel.set()

    def close(self) -> None:
        """Cancel the current run and every later one (the session has ended)."""
        self._closed = True
        self._cancel.set()

    def cancelled(self) -> bool:
        """True once cancel() was called for the current run (long steps may poll it)."""
        return self._cancel.is_set()

    def cached(self, key) -> list | None:
        """A copy of the cached results of ``key``, or None."""
        return self._cache.get(key)

    async def run(self, key, steps: Callable[[], Iterator], total: int,
                  on_step: Callable[[int, int, object], None]) -> list:
        """Run ``steps()`` (a generator of ``total`` partial results) in a worker thread.

        ``on_step(done, total, partial)`` is called on the event loop after each step. Returns the
        list of partial results; raises :class:`Cancelled` if cancelled. A cached key replays (a copy
        of the cached results)."""
        if self.running:
            raise RuntimeError("a run is already in progress")
        if self._closed:
            raise Cancelled()
        self.running = True
        self._cancel.clear()
        try:
            results = self._cache.get(key)
            if results is not None:
                for i, part in enumerate(results):
                    on_step(i + 1, total, part)
                return results
            iterator = iter(steps())
            results = []
            try:
                await self._drain(iterator, results, total, on_step)
            finally:
                close = getattr(iterator, "close", None)
                if close is not None:   # a generator: release what it holds (e.g. its Dask tasks)
                    close()
            self._cache.put(key, results)
            return results
        finally:
            self.running = False

    async def _drain(self, iterator, results, total, on_step) -> None:
        while True:
            if self._cancel.is_set():
                raise Cancelled()
            part = await asyncio.to_thread(next, iterator, _DONE)
            if part is _DONE:
                break
            results.append(part)
            on_step(len(results), total, part)
        if self._cancel.is_set() and len(results) < total:
            raise Cancelled()
