"""The app survives its users, in Python without a browser.

New wheelset models are built in a child process under memory and time limits and reach the app
through the model cache; a refused or failed build sets the state's error (the page's alert), keeps
the last good model and puts the geometry input back on the geometry shown. Only InputError reads as the user's
mistake. The process-wide run cache is bounded in bytes, least recently used first out, and hands
out copies. Ending a session ends its wear run at once. tests/test_app_browser.py drives the same
through the served page.
"""

from __future__ import annotations

import asyncio
import json
import logging
import time

import numpy as np
import pytest
from _app_server import child_processes

from corrcore.errors import InputError
from corrcore_app import compute as C
from corrcore_app.runner import RunCache, StudyRunner, estimate_bytes

STEEL = {"youngs_modulus": 2.1e11, "poisson_ratio": 0.3, "density": 7850}


def shaft(radius: float, length: float = 0.8) -> bytes:
    """An uploaded steel shaft; each test takes its own radius so its model is not in the cache yet."""
    return json.dumps({"material": STEEL, "rectangles": [
        {"y_min": -length / 2, "y_max": length / 2, "r_min": 0.0, "r_max": radius}]}).encode()


@pytest.fixture()
def state(paper_model):
    from corrcore_app.state import ExplorerState
    return ExplorerState().initialise()


def _shown(state):
    return state.campbell, state.receptance_now, state.model_key


# -- builds outside the server process -----------------------------------------------------------

def test_a_new_model_is_built_in_a_child_process_and_read_from_the_cache(state, monkeypatch):
    """The server process never builds: with build_model broken here, an upload still gets its model
    (built by the child into the model cache, then read from the .npz)."""
    import corrcore.wheelset.build as build
    import corrcore.wheelset.cache as cache

    def no_build_here(*args, **kwargs):
        raise AssertionError("the server process built a model")
    monkeypatch.setattr(build, "build_model", no_build_here)
    monkeypatch.setattr(cache, "build_model", no_build_here)
    state.upload(shaft(0.061))
    assert state.error == "" and state.geometry == "uploaded"
    assert state.model_key == C.geometry_key("uploaded", json.loads(shaft(0.061)))
    assert list(cache.cache_dir().glob("wheelset-*.npz"))


def test_an_upload_over_the_element_limit_is_refused_and_the_shown_geometry_stays(state):
    """Refused before any process starts; the error names the limit, the geometry input reads the
    geometry the results show and the results are unchanged."""
    state.geometry = "ring"
    before = _shown(state)
    t0 = time.perf_counter()
    state.upload(json.dumps({"material": STEEL, "rectangles": [
        {"y_min": -100, "y_max": 100, "r_min": 0, "r_max": 100}]}).encode())
    assert time.perf_counter() - t0 < 3.0
    assert "exceeds the limit" in state.error
    assert state.geometry == "ring" and "uploaded" not in state.param.geometry.objects
    assert _shown(state) == before


def test_a_build_over_the_time_limit_is_stopped(state, monkeypatch):
    monkeypatch.setenv("CORRCORE_APP_BUILD_SECONDS", "1")
    before = _shown(state)
    t0 = time.perf_counter()
    state.upload(shaft(0.5, 0.85))        # about 1000 elements: 10 s
    assert time.perf_counter() - t0 < 4.0
    assert "time limit (CORRCORE_APP_BUILD_SECONDS) of 1 s" in state.error
    assert state.geometry == "paper" and _shown(state) == before


def test_a_build_over_the_memory_limit_is_stopped(state, monkeypatch):
    """RLIMIT_AS in the child: the allocation fails there (MemoryError), the server is untouched."""
    monkeypatch.setenv("CORRCORE_APP_BUILD_MEMORY_MB", "500")
    before = _shown(state)
    state.upload(shaft(0.5, 0.81))        # about 1000 elements: like the paper wheelset, 0.8 GB
    assert "memory limit (CORRCORE_APP_BUILD_MEMORY_MB) of 0.488 GiB" in state.error
    assert state.geometry == "paper" and _shown(state) == before


def test_after_a_failed_upload_a_good_one_still_shows(state, monkeypatch):
    state.upload(shaft(0.067))
    good = state.model_key
    monkeypatch.setenv("CORRCORE_APP_BUILD_SECONDS", "1")
    state.upload(shaft(0.5, 0.87))
    assert "time limit" in state.error
    assert state.geometry == "uploaded" and state.model_key == good          # the good upload, still shown
    assert state.uploaded == json.loads(shaft(0.067))


# -- only InputError is the user's mistake ---------------------------------------------------------

def test_wheelset_model_lets_bugs_through(monkeypatch):
    import corrcore_app.builds as builds

    def bug(*args, **kwargs):
        raise ValueError("a bug in the solver")
    monkeypatch.setattr(builds, "model_for", bug)
    C._model_from_key.cache_clear()
    with pytest.raises(ValueError, match="a bug in the solver"):
        C.wheelset_model(json.dumps({"material": STEEL, "rectangles": [
            {"y_min": -0.1, "y_max": 0.1, "r_min": 0.0, "r_max": 0.071}]}, sort_keys=True))


def test_a_bug_is_shown_as_an_internal_error_and_logged(state, monkeypatch, caplog):
    def bug(*args, **kwargs):
        raise KeyError("harmonic 3")
    monkeypatch.setattr(C, "campbell_diagram", bug)
    with caplog.at_level(logging.ERROR, logger="corrcore_app.state"):
        state.geometry = "thin-disc"
    assert state.error.startswith("Internal error: KeyError: 'harmonic 3' (logged)")
    assert state.geometry == "paper"
    record = next(r for r in caplog.records if r.name == "corrcore_app.state")
    assert record.exc_info is not None and "Traceback" in caplog.text


def test_a_user_error_is_shown_as_it_is(state):
    state.upload(json.dumps({"rectangles": []}).encode())
    assert "rectangles" in state.error and not state.error.startswith("Internal error")


def test_a_child_failure_names_the_job_and_keeps_the_traceback():
    from corrcore_app.jobs import JobError, JobLimits, _error
    limits = JobLimits(2**30, 10.0, ("memory limit (M)", "time limit (T)"))
    exc = _error({"input": False, "type": "ZeroDivisionError", "message": "division by zero",
                  "traceback": "Traceback (most recent call last): ..."}, "the wheelset build", limits)
    assert isinstance(exc, JobError) and "the wheelset build failed: ZeroDivisionError" in str(exc)
    assert exc.child_traceback.startswith("Traceback")
    user = _error({"input": True, "type": "InputError", "message": "density = 0", "traceback": ""}, "x", limits)
    assert isinstance(user, InputError) and str(user) == "density = 0"


# -- the process-wide run cache ----------------------------------------------------------------------

def _run(n_floats: int, value: float = 1.0) -> list:
    return [{"x": np.full(n_floats, value)}]


def test_run_cache_is_bounded_in_bytes():
    cache = RunCache(max_entries=100, max_bytes=3 * 8_000 + 2_000)
    for key in "abcd":
        cache.put(key, _run(1000))                       # 8 kB each
    assert cache.keys() == ["b", "c", "d"] and cache.nbytes <= cache.max_bytes
    assert cache.nbytes == sum(estimate_bytes(_run(1000)) for _ in range(3))
    cache.put("huge", _run(10_000))                      # larger than the bound on its own: not kept
    assert "huge" not in cache and cache.keys() == ["b", "c", "d"]


def test_run_cache_keeps_what_is_replayed():
    cache = RunCache(max_entries=2)
    cache.put("a", _run(10))
    cache.put("b", _run(10))
    cache.get("a")                                       # replayed: now the most recent
    cache.put("c", _run(10))
    assert cache.keys() == ["a", "c"]


def test_run_cache_hands_out_copies():
    cache = RunCache()
    original = _run(5)
    cache.put("k", original)
    original[0]["x"][:] = -1.0                           # the producer's later change
    first = cache.get("k")
    first[0]["x"][:] = 99.0                              # one session changes what it got
    first.append("junk")
    again = cache.get("k")
    assert len(again) == 1 and np.all(again[0]["x"] == 1.0)


def test_a_replayed_run_is_a_copy_per_session():
    cache = RunCache()
    a, b = StudyRunner(cache=cache), StudyRunner(cache=cache)
    steps = lambda: iter([{"x": np.zeros(3)}])           # noqa: E731
    first = asyncio.run(a.run("k", steps, 1, lambda *args: None))
    replay = asyncio.run(b.run("k", steps, 1, lambda *args: None))
    replay[0]["x"][0] = 5.0
    assert first[0]["x"][0] == 0.0 and cache.get("k")[0]["x"][0] == 0.0


# -- a session's end ends its runs ---------------------------------------------------------------

def test_ending_the_session_ends_its_wear_run_at_once(state):
    """What a closed tab does (the websocket's ConnectionLost calls the view's end_session): the wear
    process ends within a poll, and the state computes nothing more."""
    from corrcore_app.explorer import CorrugationExplorer
    view = CorrugationExplorer(state=state, viewer3d=False)
    state.param.update(wavelength_cm=11.0, speed_kmh=142.0, n_simulations=50, wear_factor=1000.0)
    timing = {}

    async def scenario():
        run = asyncio.ensure_future(state.run_wear())
        while not child_processes():                      # the wear process is up and working
            await asyncio.sleep(0.05)
        await asyncio.sleep(1.0)
        timing["t0"] = time.perf_counter()
        view.end_session()
        results = await run
        timing["dt"] = time.perf_counter() - timing["t0"]
        return results
    asyncio.run(scenario())
    print(f"wear run ended {timing['dt']:.2f} s after the session ended")
    assert timing["dt"] < 2.0, f"the wear run took {timing['dt']:.1f} s to end"
    assert child_processes() == []
    assert "Cancelled after 0 of 50" in state.wear.status and not state.wear.running
    assert asyncio.run(state.run_wear()) == [] and "Cancelled" in state.wear.status   # refused: ended
    receptance = state.receptance_now
    state.speed_kmh = 120.0
    assert state.receptance_now is receptance                # no computation after the end
