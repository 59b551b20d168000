"""Corrugation Explorer app: a Panel page with Bokeh plots and a Viser 3D view around :mod:`corrcore`.

Layers (nothing heavy runs at import; the arrows are imports):

- :mod:`~corrcore_app.compute` (what is shown, from the solver), :mod:`~corrcore_app.growth` (the
  growth map), :mod:`~corrcore_app.export` (downloads), :mod:`~corrcore_app.wear` and
  :mod:`~corrcore_app.builds` (the wear simulation and new wheelset models as tasks on the app's Dask
  client, :mod:`~corrcore_app.dask_engine`): no HoloViz;
- :mod:`~corrcore_app.inputs` and :mod:`~corrcore_app.state` (``ExplorerState``: inputs and results as
  ``param`` parameters), :mod:`~corrcore_app.runs` (the wear run and the track study as ``param``
  objects), :mod:`~corrcore_app.sweep_run` (the time-domain map), :mod:`~corrcore_app.engine` (where
  the state's computations run) and :mod:`~corrcore_app.runner` (steps of a run, cancel, cache):
  ``param`` only, no Panel or Bokeh;
- :mod:`~corrcore_app.plots` (Bokeh figures), :mod:`~corrcore_app.growth_view` and
  :mod:`~corrcore_app.sweep_view` (HoloViews maps), :mod:`~corrcore_app.viewer3d` (viser server and scene);
- :mod:`~corrcore_app.explorer` (``CorrugationExplorer``, the ``pn.viewable.Viewer`` that binds a state
  to the figures) and :mod:`~corrcore_app.layout` (its page).

``create_app()`` builds one explorer (and state) per browser session.
"""


def create_app(**params):
    """A new :class:`corrcore_app.explorer.CorrugationExplorer` (one per browser session): ``viewer3d``,
    ``state`` or the state's inputs (``speed_kmh=142`` ...)."""
    from corrcore_app.explorer import CorrugationExplorer
    return CorrugationExplorer(**params)


__all__ = ["create_app"]
