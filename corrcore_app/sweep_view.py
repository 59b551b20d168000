"""The sweep panel: the time-domain growth map of a SweepRun beside the linear map, on one colour scale.

Three HoloViews plots over speed (km/h) x wavelength (cm), side by side, redrawn when the sweep's result
or the linear map changes: the linear map (``growth_map.result``, an ``hv.Image``) with the sweep's
points marked; the sweep's time-simulation growth at its points (``hv.Points`` coloured by it); and the
difference time - linear at those points. All three in ``corrcore_app.growth.GROWTH_UNIT`` with the
linear map's colour limit (``growth_map.result["colour_limit"]``), diverging colours with 0 neutral,
on the same axes. Also the grid's size (speeds x wavelengths), Run / Cancel, progress with the time
left, and the status line. This only draws: :class:`corrcore_app.sweep_run.SweepRun` computes.
"""

from __future__ import annotations

import holoviews as hv
import numpy as np
import panel as pn

from corrcore_app import growth as G
from corrcore_app.growth_view import GROWTH, SPEED, WAVELENGTH  # and its HoloViews set-up

HEIGHT = 340
WIDTH = 290


def colour_limit(growth_result) -> float:
    """The linear map's colour limit (GROWTH_UNIT), 1 before the first map."""
    return float(growth_result["colour_limit"]) if growth_result else 1.0


def sweep_points(ds, variable: str) -> dict:
    """Columns speed_kmh, wavelength_cm and ``variable`` of every computed point of the sweep ``ds``."""
    if ds is None or variable not in ds:
        return {SPEED.name: [], WAVELENGTH.name: [], GROWTH.name: []}
    v, lam = np.meshgrid(ds["speed_kmh"].values, 100 * ds["wavelength_m"].values, indexing="ij")
    values = ds[variable].values
    keep = np.isfinite(values)
    return {SPEED.name: v[keep], WAVELENGTH.name: lam[keep], GROWTH.name: values[keep]}


def _linear(growth_result, ds):
    limit = colour_limit(growth_result)
    if growth_result is None:
        grid = np.full((2, 2), np.nan)
        image = hv.Image(((10.0, 300.0), (3.0, 30.0), grid), kdims=[SPEED, WAVELENGTH], vdims=[GROWTH])
    else:
        image = hv.Image((growth_result["speed_kmh"], growth_result["wavelength_cm"], growth_result["growth"]),
                         kdims=[SPEED, WAVELENGTH], vdims=[GROWTH])
    image = image.opts(cmap="RdBu_r", clim=(-limit, limit), colorbar=False, tools=["hover"],
                       clipping_colors={"NaN": "#eeeeee"}, title="Linear model")
    marks = hv.Points(sweep_points(ds, "time_growth"), kdims=[SPEED, WAVELENGTH], vdims=[GROWTH]).opts(
        marker="x", size=8, color="black")
    return image * marks


def _points(ds, growth_result, variable: str, title: str):
    limit = colour_limit(growth_result)
    return hv.Points(sweep_points(ds, variable), kdims=[SPEED, WAVELENGTH], vdims=[GROWTH]).opts(
        color=GROWTH.name, cmap="RdBu_r", clim=(-limit, limit), size=18, marker="square", line_color="black",
        colorbar=True, clabel=f"Growth ({G.GROWTH_UNIT})", tools=["hover"], title=title, padding=0.15)


def sweep_panel(sweep_run, growth_map, start=None):
    """The sweep card's content for ``sweep_run`` (a SweepRun) and ``growth_map`` (a GrowthMap):
    Run / Cancel (``start``: what the Run button calls, e.g. the state's run_sweep; without it no
    buttons), progress, status and the three plots (module docstring)."""
    def plots(ds, growth_result):
        limits = dict(xlim=(10.0, 300.0), ylim=(3.0, 30.0), width=WIDTH, height=HEIGHT, responsive=False)
        return (_linear(growth_result, ds).opts(hv.opts.Image(**limits)),
                _points(ds, growth_result, "time_growth", "Time simulation").opts(**limits),
                _points(ds, growth_result, "difference", "Time - linear").opts(**limits))
    # three panes side by side, their objects replaced when a sweep or the linear map changes, hidden
    # until the first sweep. (Measured in the served page: one hv.Layout of the three, or a pane rebuilt
    # by pn.bind, drew its figures at zero size when it came after the page had loaded; and the panes'
    # own `visible` is not set, as Panel 1.9 fails to pass it on to the plot's Bokeh pane.)
    maps = [pn.pane.HoloViews(None, css_classes=["corrcore-sweep-maps"]) for _ in range(3)]
    box = pn.Row(*maps, visible=False, sizing_mode="stretch_width")

    def show(*events):
        ds = sweep_run.result
        if ds is not None:
            for pane, plot in zip(maps, plots(ds, growth_map.result)):
                pane.object = plot
        box.visible = ds is not None
    sweep_run.param.watch(show, "result")
    growth_map.param.watch(lambda *e: sweep_run.result is not None and show(), "result")
    show()
    hint = pn.pane.Alert("No time-domain map yet: *Run time-domain map* runs a coupled time simulation at each "
                         "point of a small grid around the operating point.", alert_type="light",
                         css_classes=["corrcore-hint"], sizing_mode="stretch_width",
                         visible=sweep_run.param.result.rx.is_(None))
    about = pn.pane.Markdown(
        "**Time-domain growth map** (`corrcore.sweeps`, docs/sweeps.md): one coupled time simulation per point "
        "(lead-in and one passage over a 10 um roughness) on the app's Dask workers, beside the linear model "
        f"at the same points, on the linear map's colour scale ({G.GROWTH_UNIT}).", sizing_mode="stretch_width")
    progress = pn.indicators.Progress(value=sweep_run.param.progress.rx.pipe(lambda p: int(100 * (p or 0.0))),
                                      max=100, visible=sweep_run.param.progress.rx.is_not(None),
                                      sizing_mode="stretch_width", css_classes=["corrcore-sweep-progress"])
    status = pn.pane.Markdown(sweep_run.param.status, css_classes=["corrcore-sweep-status"])
    parts = [about]
    if start is not None:
        run = pn.widgets.Button(label="Run time-domain map", color="success", css_classes=["corrcore-sweep-run"],
                                disabled=sweep_run.param.running)
        cancel = pn.widgets.Button(label="Cancel", color="warning", css_classes=["corrcore-sweep-cancel"],
                                   disabled=sweep_run.param.running.rx.not_())
        run.on_click(start)
        cancel.on_click(sweep_run.cancel)
        grid = [pn.widgets.IntInput.from_param(sweep_run.param[name], width=130, css_classes=[f"corrcore-sweep-{name}"])
                for name in ("speeds", "wavelengths")]
        parts.append(pn.Row(*grid, run, cancel))
    return pn.Column(*parts, progress, status, hint, box, sizing_mode="stretch_width")
