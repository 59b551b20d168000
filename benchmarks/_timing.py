"""Small timing helpers for the benchmarks."""

from __future__ import annotations

import time


def best_of(func, repeat: int = 5, clock=time.perf_counter) -> float:
    """Smallest time in seconds of ``repeat`` calls of ``func()``: wall time by default, or any
    ``clock`` (``time.thread_time``: the CPU time of this thread, which another load on the machine
    does not inflate)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = clock()
        func()
        best = min(best, clock() - t0)
    return best
