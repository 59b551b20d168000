"""The app's time-domain growth map: a small sweep of :mod:`corrcore.sweeps` on the app's Dask client.

:class:`SweepRun` is a run object like those of :mod:`corrcore_app.runs` (params ``progress``,
``status``, ``running``, ``result``; ``async run``, ``cancel``, ``close``; finished sweeps kept in a
RunCache by their inputs). A run submits one task per point (``corrcore.sweeps.compute_point`` on the
one-point spec, as ``corrcore sweep`` does; the wheelset model and tracks are built once per worker),
collects the points as they complete and fills the sweep's Dataset (``corrcore.sweeps.empty_dataset``
and ``set_point``: the file layout of docs/sweeps.md, kept in memory, not written).

The result adds, on the sweep's points (speed_kmh x wavelength_m, the swept damping squeezed out),
in ``corrcore_app.growth.GROWTH_UNIT`` (1e6 x growth rate per passage):

- ``time_growth``: the time simulation's growth_rate_per_passage x GROWTH_SCALE;
- ``linear_growth``: the linear model of the app's growth map computed at the same points
  (``corrcore_app.growth.growth_model``: the same wheelset, damping and track; its converged ring);
- ``difference``: time_growth - linear_growth.

:func:`sweep_spec` gives the default grid: :data:`SPEEDS` x :data:`WAVELENGTHS` points spanning
+-:data:`SPAN` of the operating point, each wavelength snapped to one periodic on a ring of at most
``compute.MAX_BAYS`` bays, amplitude :data:`AMPLITUDE_M`. No Panel import.
"""

from __future__ import annotations

import asyncio
import time
import warnings

import numpy as np
import param

from corrcore_app import compute as C
from corrcore_app import growth as G
from corrcore_app.runner import Cancelled, RunCache
from corrcore_app.runs import _Run, time_left

SPEEDS, WAVELENGTHS = 4, 5
"""Default grid: speeds x wavelengths (20 points: 10 - 30 s a point on one worker for the paper cases)."""
SPAN = 0.2
"""Default grid: +-20 % of the operating speed and wavelength."""
AMPLITUDE_M = 10e-6
"""Roughness amplitude of the sweep (m): small, so the contact stays closed and the linear model applies."""
SHARED_SWEEPS = RunCache(max_entries=8, max_bytes=8 * 2**20)
"""Finished sweeps of the process (a 20-point sweep's answers are a few kB)."""


def sweep_spec(inputs: G.GrowthInputs, speed_kmh: float, wavelength_cm: float, speeds: int = SPEEDS,
               wavelengths: int = WAVELENGTHS, span: float = SPAN, amplitude_m: float = AMPLITUDE_M,
               lead_in: float | None = None):
    """The SweepSpec (SI) of the grid around (speed_kmh, wavelength_cm) for the app's wheelset and
    track ``inputs``; the modal damping is its one swept value. ``lead_in`` in rings (None: 3 / (zeta omega))."""
    from corrcore.sweeps import SweepSpec
    from corrcore.units import KMH
    v = np.linspace(1 - span, 1 + span, speeds) * speed_kmh if speeds > 1 else np.array([speed_kmh])
    v = np.clip(v, 10.0, C.SPEED_RANGE_KMH[1])
    lam = np.linspace(1 - span, 1 + span, wavelengths) * wavelength_cm if wavelengths > 1 else np.array([wavelength_cm])
    track = inputs.track.si()
    snapped = sorted({C.nearest_periodic(float(x), track.sleeper.spacing)[0] for x in lam})
    geometry = C.geometry_of_key(inputs.geometry_key).to_dict()
    return SweepSpec(speeds=tuple(float(x) * KMH for x in np.unique(v)),
                     wavelengths=tuple(x / 100 for x in snapped), amplitude=float(amplitude_m),
                     model=C.MODEL_KINDS[inputs.model_kind], lead_in=lead_in, track=track.to_dict(),
                     geometry=geometry, parameter="wheelset_damping_ratio",
                     values=(float(inputs.damping_percent) / 100.0,))


def point_steps(spec, cancelled=lambda: False):
    """Generator of ((i, j, k), figures) of every point of ``spec``, one Dask task each, in the order
    they complete; closing it or ``cancelled()`` cancels what is left and frees its workers."""
    import time

    from corrcore.sweeps import compute_point
    from corrcore_app import dask_engine as E
    c = E.client()
    n, m, p = spec.shape
    todo = [(i, j, k) for j in range(m) for k in range(p) for i in range(n)]   # one ring's points together
    pending = {c.submit(compute_point, spec.point(i, j, k), pure=False): (i, j, k) for i, j, k in todo}
    try:
        while pending:
            if cancelled():
                return
            done = [f for f in pending if f.done()]
            if not done:
                time.sleep(E.POLL_SECONDS)
                continue
            for future in done:
                at = pending.pop(future)
                try:
                    figures = future.result()
                except Exception as exc:  # the task failed on its worker (e.g. a worker lost): a failed point
                    figures = {"error": f"{type(exc).__name__}: {exc}"[:400]}
                future.release()
                yield at, figures
    finally:
        E.cancel(list(pending), c)


def assemble(spec, points, inputs: G.GrowthInputs | None):
    """The sweep's Dataset of ``points`` ((i, j, k), figures), with time_growth, linear_growth and
    difference (module docstring) on speed_kmh x wavelength_m. ``inputs``: the linear map's (None:
    no linear_growth)."""
    from corrcore.sweeps import check_spec, empty_dataset
    from corrcore.sweeps.dataset import set_point
    from corrcore.sweeps.point import FIGURES
    ds = empty_dataset(spec, check_spec(spec))
    for (i, j, k), figures in points:
        set_point(ds, spec, i, j, k, {**dict.fromkeys(FIGURES, np.nan), **figures})
    if spec.parameter is not None:
        ds = ds.isel({spec.parameter.replace(".", "_"): 0})
    unit = {"units": G.GROWTH_UNIT}
    ds["time_growth"] = ds["growth_rate_per_passage"] * G.GROWTH_SCALE
    ds["time_growth"].attrs.update(unit, long_name="growth per passage of the time simulation")
    if inputs is not None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")         # the map shows the model's warning already
            result = G.growth_model(inputs).map(ds["speed_m_s"].values, ds["wavelength_m"].values)
        ds["linear_growth"] = (("speed_kmh", "wavelength_m"), G.GROWTH_SCALE * result.growth_rate_per_passage,
                               {**unit, "long_name": "growth per passage of the linear model"})
        ds["difference"] = ds["time_growth"] - ds["linear_growth"]
        ds["difference"].attrs.update(unit, long_name="time simulation - linear model")
    return ds


class SweepRun(_Run):
    """A time-domain growth map over a small grid, with the linear model at the same points."""

    result = param.Parameter(None, doc="the sweep's xarray Dataset (module docstring), None before the first")
    speeds = param.Integer(SPEEDS, bounds=(1, 8), label="Sweep: speeds", doc="speeds of the default grid")
    wavelengths = param.Integer(WAVELENGTHS, bounds=(1, 8), label="Sweep: wavelengths",
                                doc="wavelengths of the default grid (before snapping to the ring; equal ones merge)")

    def __init__(self, engine=None, cache: RunCache | None = None, report=None, **params):
        super().__init__(engine, SHARED_SWEEPS if cache is None else cache, report, **params)

    async def run(self, inputs: G.GrowthInputs | None, speed_kmh: float = 0.0, wavelength_cm: float = 0.0,
                  spec=None):
        """Run (or replay) the sweep ``spec`` (default: :func:`sweep_spec` of ``speeds`` x ``wavelengths``
        points around speed_kmh, wavelength_cm for ``inputs``) and compare with the linear model of
        ``inputs``; returns the Dataset (None if cancelled or failed)."""
        from corrcore.sweeps import check_spec
        self._show(progress=0.0, running=True, status="Running: starting the sweep ...")
        ds, message = None, ""
        try:
            if spec is None:
                spec = await asyncio.to_thread(sweep_spec, inputs, speed_kmh, wavelength_cm, self.speeds,
                                               self.wavelengths)
            await asyncio.to_thread(check_spec, spec)
            total = spec.size

            t0 = time.perf_counter()

            def on_step(done, total, part):
                failed = "; a point failed" if part[1].get("error") else ""
                left = time_left(time.perf_counter() - t0, done, total)
                self._show(progress=done / total, status=f"Running: {done} of {total} points{left}{failed}")
            points = await self.runner.run(spec.input_hash(), lambda: point_steps(spec, self.runner.cancelled),
                                           total, on_step)
            ds = await asyncio.to_thread(assemble, spec, points, inputs)
            failed = int((ds["point_status"].values == 2).sum())
            message = (f"Done: {total} points ({len(spec.speeds)} speeds x {len(spec.wavelengths)} wavelengths, "
                       f"{spec.amplitude * 1e6:g} um)" + (f"; {failed} failed (see their error)" if failed else "")
                       + ".")
            self._show(result=ds)
        except Cancelled:
            message = "Cancelled."
        except Exception as exc:
            self.engine.deliver(lambda exc=exc: self._report(exc))
            message = "Failed (see the message above); the last map is kept."
        self._show(status=message, running=False)
        return ds
