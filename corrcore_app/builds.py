"""New wheelset models for the app: built in a child process with limits, handed over by the model cache.

A geometry the app has not seen (an upload, or a preset not yet in the cache) is built by the
``"build"`` job of :mod:`corrcore_app.jobs`, under a memory limit (address space,
``$CORRCORE_APP_BUILD_MEMORY_MB``, default :data:`DEFAULT_MEMORY_MB`) and a time limit
(``$CORRCORE_APP_BUILD_SECONDS``, default :data:`DEFAULT_SECONDS`). The child writes the model into
the model cache (:mod:`corrcore.wheelset.cache`: ``.npz`` arrays and JSON, read without pickle) and
the server loads it from there, so the server process never builds and never unpickles a model.
With ``CORRCORE_CACHE_DIR=off`` a private temporary folder of this process does the hand-over.

The sizes the core refuses (``corrcore.wheelset.build.estimate_build``) are refused here before any
process starts. At most :data:`MAX_CONCURRENT` builds run at once; two sessions asking for the same
geometry share one build. Panel-free.
"""

from __future__ import annotations

import atexit
import os
import pathlib
import shutil
import tempfile
import threading

from corrcore_app.jobs import JobError, JobLimits, run_job

DEFAULT_MEMORY_MB = 4096
"""Address space of a build (MiB). The paper wheelset at the app's h = 20 mm peaks at 0.8 GB of address
space (0.3 GB resident, 10 s); a 1.4 m solid of 4900 elements at 2.9 GB (1.3 GB resident, 63 s)."""
DEFAULT_SECONDS = 180.0
"""Wall-clock limit of a build (s)."""
MAX_CONCURRENT = 2
"""Builds running at the same time in one server (each may use the memory limit)."""

_slots = threading.BoundedSemaphore(MAX_CONCURRENT)
_key_locks: dict[str, threading.Lock] = {}
_locks_guard = threading.Lock()
_handover: pathlib.Path | None = None


def build_limits() -> JobLimits:
    """The limits of a build, from the environment (module docstring)."""
    from corrcore.errors import InputError
    values = {}
    for name, default in (("CORRCORE_APP_BUILD_MEMORY_MB", DEFAULT_MEMORY_MB),
                          ("CORRCORE_APP_BUILD_SECONDS", DEFAULT_SECONDS)):
        text = os.environ.get(name)
        try:
            values[name] = float(text) if text else float(default)
        except ValueError:
            raise InputError(f"{name} = {text!r} is not a number") from None
        if not values[name] > 0:
            raise InputError(f"{name} = {text!r} must be positive")
    return JobLimits(int(values["CORRCORE_APP_BUILD_MEMORY_MB"] * 2**20), values["CORRCORE_APP_BUILD_SECONDS"],
                     ("memory limit (CORRCORE_APP_BUILD_MEMORY_MB)", "time limit (CORRCORE_APP_BUILD_SECONDS)"))


def handover_folder() -> pathlib.Path:
    """The model cache folder, or with the cache off a private temporary one (removed at exit)."""
    global _handover
    from corrcore.wheelset.cache import cache_dir
    folder = cache_dir()
    if folder is not None:
        return folder
    with _locks_guard:
        if _handover is None:
            _handover = pathlib.Path(tempfile.mkdtemp(prefix="corrcore-app-models-"))
            atexit.register(shutil.rmtree, _handover, True)
        return _handover


def _key_lock(key: str) -> threading.Lock:
    with _locks_guard:
        return _key_locks.setdefault(key, threading.Lock())


def model_for(geometry, element_size: float | None = None, f_max_hz: float | None = None):
    """The RotatingModel of ``geometry`` (a SolidGeometry): from the model cache, else built by a
    child process under :func:`build_limits` and then read from the cache.

    InputError for a refused size (at once), for the limits and for the user's geometry; JobError
    for anything else."""
    from corrcore.wheelset.build import DEFAULT_ELEMENT_SIZE, DEFAULT_F_MAX_HZ, estimate_build
    from corrcore.wheelset.cache import find_cached_model, model_key
    h = DEFAULT_ELEMENT_SIZE if element_size is None else float(element_size)
    f = DEFAULT_F_MAX_HZ if f_max_hz is None else float(f_max_hz)
    folder = handover_folder()
    model = find_cached_model(geometry, h, f, folder=folder)
    if model is not None:
        return model
    estimate_build(geometry, h, f)                    # a refused size: no process at all
    limits = build_limits()
    key = model_key(geometry, h, f, None)
    with _key_lock(key), _slots:
        model = find_cached_model(geometry, h, f, folder=folder)     # built meanwhile by another session
        if model is None:
            messages = list(run_job("build", (geometry.to_dict(), h, f, str(folder)), limits,
                                    what="the wheelset build"))
            model = find_cached_model(geometry, h, f, folder=folder)
    if model is None:
        built = dict(messages).get("built")
        why = ("the solver's source files changed since the server started: restart it" if built != key
               else "full or unwritable?")
        raise JobError(f"the wheelset built in the background is not in the model cache {str(folder)!r} ({why})")
    return model


def build_job(payload, send) -> None:
    """The ``"build"`` job, in the child: build the model into the cache folder of the payload."""
    geometry, h, f, folder = payload
    os.environ["CORRCORE_CACHE_DIR"] = folder
    from corrcore.wheelset import cached_model, geometry_from_dict
    from corrcore.wheelset.cache import model_key
    solid = geometry_from_dict(geometry)
    cached_model(solid, h, f)
    send(("built", model_key(solid, h, f, None)))      # the key it is stored under
