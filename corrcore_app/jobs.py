"""Heavy work of the app in a child process, with memory and time limits: the app's job runner.

The numba kernels and the FE eigensolves hold the GIL (and memory) for seconds to minutes, so the
app runs them outside the Panel server: ``python -m corrcore_app.jobs`` reads ``(job, payload,
limits)`` pickled on its stdin (from us: trusted) and sends messages back on a pipe, framed and
pickled by :class:`multiprocessing.connection.Connection` (our own child's output, never a file).
Jobs (:data:`JOBS`): ``"wear"`` (:func:`corrcore_app.wear.wear_job`, the coupled simulation) and
``"build"`` (:func:`corrcore_app.builds.build_job`, a new wheelset model into the model cache).

Limits (:class:`JobLimits`) are applied in the child before anything heavy is imported:
``RLIMIT_AS`` (address space: a failed allocation raises MemoryError there) and a CPU-time backstop
(``RLIMIT_CPU``, for a child whose parent died); the wall-clock limit is kept by the parent, which
kills the child. :func:`run_job` is a generator: it yields the job's messages and ends the child when
it is closed, cancelled or over time. Errors arrive as InputError (the user's input or an app
limit, one line) or :class:`JobError` (a bug: one line plus the child's traceback for the log).
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import pickle
import subprocess
import sys
import time
import traceback

JOBS = {"wear": ("corrcore_app.wear", "wear_job"), "build": ("corrcore_app.builds", "build_job")}
ROOT = pathlib.Path(__file__).resolve().parent.parent


@dataclasses.dataclass(frozen=True)
class JobLimits:
    """Limits of one job: address space (bytes) and wall-clock time (s); None = unlimited.

    ``names`` are what the messages call the limits (the environment variables that set them)."""

    memory_bytes: int | None = None
    seconds: float | None = None
    names: tuple[str, str] = ("memory limit", "time limit")


class JobError(RuntimeError):
    """A job failed for a reason that is not the user's: ``child_traceback`` is for the log."""

    def __init__(self, message: str, child_traceback: str = ""):
        super().__init__(message)
        self.child_traceback = child_traceback


# -- the parent side ----------------------------------------------------------------------------

def run_job(name: str, payload, limits: JobLimits | None = None, cancelled=lambda: False,
            what: str = "the background job", poll_s: float = 0.1):
    """Generator of the messages ``(kind, data)`` of job ``name`` run in a child process.

    Ends when the job sends ``("done", None)``, or returns early when ``cancelled()`` turns True
    (polled every ``poll_s``); closing the generator ends the child too. Raises InputError for the
    user's mistakes and for exceeding ``limits`` (the message names the limit), JobError otherwise.
    ``what`` names the job in messages ("the wheelset build")."""
    from multiprocessing.connection import Connection
    if name not in JOBS:
        raise ValueError(f"unknown job {name!r}")
    limits = limits or JobLimits()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-m", "corrcore_app.jobs"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, env=env, cwd=ROOT)
    try:
        conn = Connection(os.dup(proc.stdout.fileno()), writable=False)
        proc.stdout.close()
        proc.stdin.write(pickle.dumps((name, payload, limits)))
        proc.stdin.close()
    except BaseException:
        _end(proc)
        raise
    deadline = None if limits.seconds is None else time.monotonic() + limits.seconds
    try:
        while True:
            if cancelled():
                return
            if deadline is not None and time.monotonic() > deadline:
                from corrcore.errors import InputError
                raise InputError(f"{what} takes longer than the app's {limits.names[1]} of {limits.seconds:g} s; "
                                 "it was stopped (a smaller or coarser solid builds faster)")
            if not conn.poll(poll_s):
                continue
            try:
                kind, data = conn.recv()
            except EOFError:
                raise JobError(_ended_message(what, proc.wait(), limits)) from None
            if kind == "done":
                return
            if kind == "error":
                raise _error(data, what, limits)
            yield kind, data
    finally:
        conn.close()
        _end(proc)


def _end(proc: subprocess.Popen) -> None:
    """Stop the child (SIGTERM, then SIGKILL after 2 s) and reap it."""
    if proc.poll() is None:
        proc.terminate()
    try:
        proc.wait(2)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _ended_message(what: str, code: int, limits: JobLimits) -> str:
    hint = (f"; it may have reached the app's {limits.names[0]} of {_gib(limits.memory_bytes)}"
            if limits.memory_bytes is not None and code != 0 else "")
    return f"{what} process ended without a result (exit code {code}){hint}"


def _gib(n: int) -> str:
    return f"{n / 2**30:.3g} GiB"


def _error(data: dict, what: str, limits: JobLimits) -> Exception:
    from corrcore.errors import InputError
    if data["input"]:
        return InputError(data["message"])
    if data["type"] == "MemoryError" and limits.memory_bytes is not None:
        return InputError(f"{what} needs more memory than the app's {limits.names[0]} of "
                          f"{_gib(limits.memory_bytes)}; it was stopped (a smaller or coarser solid needs less)")
    return JobError(f"{what} failed: {data['type']}: {data['message']}", data["traceback"])


# -- the child side -----------------------------------------------------------------------------

def apply_limits(limits: JobLimits) -> None:
    """In the child: address-space limit, and a CPU-time backstop of the wall-clock limit."""
    import resource
    if limits.memory_bytes is not None:
        resource.setrlimit(resource.RLIMIT_AS, (int(limits.memory_bytes), int(limits.memory_bytes)))
    if limits.seconds is not None:
        cpu = int(math.ceil(limits.seconds * (os.cpu_count() or 1))) + 30
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu))


def _child_main() -> None:
    from multiprocessing.connection import Connection
    conn = Connection(os.dup(1), readable=False)
    os.dup2(2, 1)                 # a stray print (Python or C) must not corrupt the channel
    sys.stdout = sys.stderr
    name, payload, limits = pickle.load(sys.stdin.buffer)
    try:
        apply_limits(limits)
        import importlib
        module, function = JOBS[name]
        getattr(importlib.import_module(module), function)(payload, conn.send)
        conn.send(("done", None))
    except BaseException as exc:  # reported to the parent; the process ends here anyway
        conn.send(("error", _describe(exc)))


def _describe(exc: BaseException) -> dict:
    try:
        from corrcore.errors import InputError
        user = isinstance(exc, InputError)
    except BaseException:     # e.g. MemoryError while importing
        user = False
    return {"input": user, "type": type(exc).__name__, "message": str(exc),
            "traceback": "".join(traceback.format_exception(exc))}


if __name__ == "__main__":
    _child_main()
