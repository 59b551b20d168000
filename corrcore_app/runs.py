"""The explorer's long runs as ``param`` objects: the track what-if study and the wear simulation.

Each run object holds what a run has shown so far as parameters (curves, forces, profiles, progress in
[0, 1], a status line, ``running``) and one ``async run(...)``. The steps come from a
:class:`corrcore_app.runner.StudyRunner` (a generator drained in a worker thread, cancel, cache by
inputs); the generators wait for Dask tasks on the app's client (:mod:`corrcore_app.dask_engine`):
one task per track model of the study (:func:`study_steps`), three per wear run
(:func:`corrcore_app.wear.wear_steps`). Cancel and close cancel the tasks and free their workers. Every change of a
parameter goes through ``engine.deliver`` (:mod:`corrcore_app.engine`), so on a served page it reaches
the document under its lock, and without a server it happens at once. Errors go to ``report`` (the
state's error line). No Panel or Bokeh here.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import param

from corrcore_app import compute as C
from corrcore_app.engine import Engine
from corrcore_app.runner import Cancelled, RunCache, StudyRunner


class _Run(param.Parameterized):
    progress = param.Number(None, bounds=(0.0, 1.0), allow_None=True,
                            doc="fraction of the current or last run done (None before the first run)")
    status = param.String("", doc="one line on the current or last run (Markdown)")
    running = param.Boolean(False, doc="a run is under way")

    def __init__(self, engine: Engine | None = None, cache: RunCache | None = None,
                 report: Callable[[BaseException], None] | None = None, **params):
        super().__init__(**params)
        self.engine = engine or Engine()
        self.runner = StudyRunner(cache=cache)
        self._report = report or (lambda exc: None)

    def _show(self, **values) -> None:
        self.engine.deliver(lambda: self.param.update(**values))

    def cancel(self, *events) -> None:
        """Stop the run now: its tasks are cancelled within a poll (dask_engine.POLL_SECONDS)."""
        self.runner.cancel()

    def close(self) -> None:
        """Cancel this run (its tasks) and refuse every later one (the session has ended)."""
        self.runner.close()


def time_left(elapsed_s: float, done: float, total: float) -> str:
    """", about 1 min 20 s left": the time left of a run whose ``done`` of ``total`` equal steps took
    ``elapsed_s`` (the CLI's ETA, corrcore.sweeps.engine.eta_seconds, in words); '' before the first
    step and at the end."""
    from corrcore.sweeps.engine import eta_seconds
    if done <= 0 or total <= done:
        return ""
    s = round(eta_seconds(elapsed_s, done / total))
    text = f"{s // 60} min {s % 60:02d} s" if s >= 60 else f"{s} s"
    return f", about {text} left"


def study_curve(base: C.TrackInputs, parameter: str, factor: float) -> dict:
    """Task: one curve of the track what-if study (compute.track_study_steps at one factor)."""
    return next(C.track_study_steps(base, parameter, (factor,)))


def study_steps(base: C.TrackInputs, parameter: str, factors, cancelled=lambda: False):
    """Generator of the study's curves, one Dask task per factor (submitted together, so the workers
    share them), in the order of ``factors``; closing it or ``cancelled()`` cancels what is left."""
    from corrcore.errors import InputError
    from corrcore_app import dask_engine as E
    if parameter not in C.TRACK_STUDY_PARAMETERS:
        raise InputError(f"study parameter = {parameter!r}; choose one of {', '.join(C.TRACK_STUDY_PARAMETERS)}")
    c = E.client()
    yield from E.in_order([c.submit(study_curve, base, parameter, float(f), pure=False) for f in factors], cancelled)


class TrackStudy(_Run):
    """Midspan track receptance for one track parameter scaled by each factor (one curve per step)."""

    results = param.List([], doc="the curves so far: dicts value, f (Hz), midspan and sleeper (m/N)")
    parameter = param.String("", doc="the parameter the curves vary (a key of compute.TRACK_STUDY_PARAMETERS)")

    async def run(self, base: C.TrackInputs, parameter: str, factors: tuple) -> list:
        """Run (or replay from the cache) the study of ``parameter`` around ``base``; returns the curves."""
        key = (base, parameter, tuple(factors))
        shown: list = []
        self._show(results=[], parameter=parameter, progress=0.0, status="Running ...", running=True)

        def on_step(done, total, part):
            shown.append(part)
            self._show(results=list(shown), progress=done / total)
        results, message = [], ""
        try:
            results = await self.runner.run(key, lambda: study_steps(base, parameter, factors, self.runner.cancelled),
                                            len(factors), on_step)
            message = f"Done: {len(results)} track models ({parameter})."
        except Cancelled:
            message = f"Cancelled after {len(shown)} of {len(factors)} models."
        except Exception as exc:
            self.engine.deliver(lambda exc=exc: self._report(exc))
            message = "Failed (see the message above)."
        self._show(status=message, running=False)
        return results


class WearRun(_Run):
    """Forces over two sleeper bays, wear after one passage, the railhead profile as passages accumulate,
    and the growth verdict (paper Figs. 8-13)."""

    forces = param.Dict(None, doc="contact forces of the chosen model: x (m), longitudinal, lateral, vertical (N)")
    rigid = param.Dict(None, doc="the same with the rigid wheelset (None for a rigid run)")
    passage = param.Dict(None, doc="wear after one passage: x, wear (m), roughness (m), spacing, figures")
    profiles = param.List([], doc="railhead profile change after each simulation: x, change (m), passages")
    growth_text = param.String("", doc="the verdict (Markdown): grows or decays; B-F against B-B when both ran")
    case_growth = param.Dict({}, doc="paper-case name -> growth figures of its last finished run")
    results = param.List([], doc="every (kind, data) piece of the last run (wear module docstring)")

    async def run(self, inputs, case: str | None = None) -> list:
        """Run (or replay) the wear simulation of ``inputs`` (a WearInputs); ``case`` names the paper case
        it is, if any, for the B-F / B-B comparison. Returns the pieces."""
        from corrcore_app.wear import total_steps, wear_steps
        pieces: list = []
        profiles: list = []
        seen: dict = {}
        self._show(forces=None, rigid=None, passage=None, profiles=[], growth_text="", results=[], progress=0.0,
                   running=True, status="Running: building the coupled model and letting it settle over the "
                                        "lead-in (3 / (zeta omega): 10 - 20 s for the paper cases) ...")

        def on_step(done, total, part):
            pieces.append(part)
            kind, data = part
            values = self._piece(kind, data, profiles, seen)
            if kind == "passage":
                seen["evolution_t0"] = time.perf_counter()        # the evolution starts: simulations from now
            elif kind == "profile":                               # the ETA of the simulations (the CLI's)
                values["status"] += time_left(time.perf_counter() - seen["evolution_t0"], data["k"], data["total"])
            self._show(progress=done / total, results=list(pieces), **values)
        message = ""
        try:
            results = await self.runner.run(inputs, lambda: wear_steps(inputs, self.runner.cancelled),
                                            total_steps(inputs), on_step)
            message = (f"Done: {inputs.simulations} simulations x {inputs.factor:g} = "
                       f"{inputs.simulations * inputs.factor:g} passages.")
            if case and "profile" in seen and "passage" in seen:
                figures = {"growth": seen["profile"]["growth"], "passage": seen["passage"]}
                self._show(case_growth={**self.case_growth, case: figures})
        except Cancelled:
            results = pieces
            message = f"Cancelled after {len(profiles)} of {inputs.simulations} simulations."
        except Exception as exc:
            results = pieces
            self.engine.deliver(lambda exc=exc: self._report(exc))
            message = "Failed (see the message above); the plots show what was computed."
        self.engine.deliver(lambda: self._finished(message))
        return results

    @staticmethod
    def _piece(kind: str, data: dict, profiles: list, seen: dict) -> dict:
        """The parameter values one piece of a wear run sets."""
        from corrcore_app.wear import growth_text
        if kind in ("forces", "rigid"):
            return {kind: data, "status": "Running: one passage recorded" + (" (rigid)" if kind == "rigid" else "")}
        if kind == "passage":
            seen["passage"] = data
            return {"passage": data}
        if kind == "profile":
            profiles.append(data)
            seen["profile"] = data
            return {"profiles": list(profiles),
                    "status": f"Running: simulation {data['k']} of {data['total']} ({data['passages']:g} passages)",
                    "growth_text": growth_text(data["growth"], data["passages"], seen.get("passage"))}
        return {}

    def _finished(self, message: str) -> None:
        from corrcore_app.wear import comparison_text
        comparison = comparison_text(self.case_growth)
        text = self.growth_text
        if comparison and comparison not in text:
            text = (text + "\n\n" + comparison).strip()
        self.param.update(status=message, growth_text=text, running=False)
