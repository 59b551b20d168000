"""The status line's words: what each kind of background computation of the state computes, which kinds
are slow enough to name while they run, and the engine lanes they run on. No Panel or Bokeh here."""

from __future__ import annotations

COMPUTING = {"wheelset": "wheelset model and Campbell diagram", "receptance": "wheelset receptance",
             "track": "track receptance", "scene": "3D scene", "growth": "growth-rate map",
             "growth_fine": "growth-rate map (fine grid)", "growth_point": "growth at the operating point"}
"""What each kind of background computation computes, in the user's words."""
LANES = {"wheelset": "wheelset", "track": "track", "growth": "growth", "growth_fine": "growth",
         "growth_point": "growth"}
"""Lanes of a ThreadEngine (corrcore_app.engine): the wheelset (seconds to minutes when a model is built),
the track (0.1 - 2 s) and the growth map (0.3 - 2 s; its kinds share one growth model, so one thread)
each have a thread; the quick kinds (receptance, scene) share one, in order."""
SLOW = ("wheelset", "track", "growth", "growth_fine")
"""Kinds that take a second or more (a new model may be built; the track's Bloch integral 0.1 - 2 s; the
growth map 0.3 - 2 s): the status line names them while they run, until their results are shown. They
follow a change of the wheelset, damping or track, never a speed step. The others (the receptance, the
3D scene, the growth at the operating point) follow the speed slider and take tens to hundreds of
milliseconds: their plots follow as the results come, and the status line is not rewritten at every
slider step (which would re-lay out the page in the browser each time: measured, the speed line's redraw
went from 150 to 430 ms when a spinner followed every receptance)."""


def slow_computing(computing: list) -> bool:
    """True while a slow kind (SLOW) computes."""
    return any(k in SLOW for k in computing)


def status_markdown(status: str, computing: list) -> str:
    """The status line: what is being computed while a slow kind runs (or before the first results),
    else the description of what is shown."""
    if computing and (not status or slow_computing(computing)):
        return "Computing: " + ", ".join(COMPUTING.get(k, k) for k in computing) + " ..."
    return status


SCENE_BUSY = "Computing the new wheelset model: the 3D view shows the last one until it is ready"
"""What the 3D view's caption says while its model is being replaced."""
SCENE_BUSY_LABEL = "Computing the new wheelset model ..."
"""The label over the solid meanwhile (short: it sits in the scene)."""


def scene_busy(computing: list, model_key: str | None, scene_key: str | None) -> bool:
    """True while the 3D view shows an older model than the one asked for: a wheelset computation (a new
    geometry, model kind or stress stiffening) is under way, or the diagram already shows a new geometry
    whose 3D solid (``scene_key``, the key of the scene's SceneMesh) is still being computed."""
    return "wheelset" in computing or (scene_key is not None and scene_key != model_key)
