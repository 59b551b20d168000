"""The Corrugation Explorer: a ``pn.viewable.Viewer`` whose ``param`` state drives every view.

Set parameters (in Python, or through the sidebar widgets) and the views follow:
``explorer.speed_kmh = 142`` moves the Campbell speed line and recomputes the receptance only.
Without a server (tests, notebooks) every update runs synchronously; in a served session the
slow ones (a new wheelset model, a new track model) run in a worker thread and are applied to the
session's document when done, so one session never blocks another; a new wheelset model is built in
a child process with memory and time limits (:mod:`corrcore_app.builds`). An input the solver
rejects (:class:`corrcore.errors.InputError`, the user's mistake) shows its message; anything else
is logged with its traceback and shown as "Internal error: ... (logged)". Either way a notification
and the alert above the plots appear, the last good result stays on screen and the wheelset
selectors return to what the plots show.
"""

from __future__ import annotations

import functools
import logging
import panel as pn
import param

from corrcore.wheelset.model import DEFAULT_DAMPING_RATIO

from corrcore.errors import InputError
from corrcore_app import compute as C
from corrcore_app.plots import CampbellPlot, ReceptancePlot, StudyPlot, TrackPlot, WearPlots
from corrcore_app.layout import CASES, ExplorerLayout, simulation_available  # noqa: F401 (re-exported)
from corrcore_app.runner import RunCache, StudyRunner
from corrcore_app.runs import STUDY_FACTORS, ExplorerRuns  # noqa: F401 (re-exported)
from corrcore_app.viewer3d import DISPLAY_HZ

log = logging.getLogger(__name__)

# finished runs, shared by every session of the process (keys hold every parameter of a run);
# a track study is about 7 x 10 kB, a 100-simulation wear run about 10 MB
_SHARED_STUDIES = RunCache(max_entries=32, max_bytes=32 * 2**20)
_SHARED_WEAR = RunCache(max_entries=16, max_bytes=256 * 2**20)


@functools.lru_cache(maxsize=4)
def _animator(key: str):
    from corrcore.wheelset.shapes3d import ModeAnimator
    from corrcore_app.viewer3d import surface_vertices
    model = C.wheelset_model(key)
    vertices, faces = surface_vertices(model, key)
    return ModeAnimator(model, vertices), faces


class CorrugationExplorer(ExplorerLayout, ExplorerRuns, pn.viewable.Viewer):
    """Campbell diagram, receptances, track receptance, 3D modes and background runs."""

    speed_kmh = param.Number(100.0, bounds=C.SPEED_RANGE_KMH, step=1.0, label="Speed V (km/h)")
    wavelength_cm = param.Number(11.0, bounds=(2.0, 30.0), step=0.1, label="Roughness wavelength (cm)")
    amplitude_um = param.Number(100.0, bounds=(0.0, 1000.0), step=1.0, label="Roughness amplitude (um)")
    pad_stiffness_MN_m = param.Number(350.0, bounds=(20.0, 2000.0), step=10.0, label="Railpad stiffness (MN/m)")
    pad_damping_kNs_m = param.Number(50.0, bounds=(0.0, 500.0), step=5.0, label="Railpad damping (kN s/m)")
    ballast_stiffness_MN_m = param.Number(100.0, bounds=(10.0, 1000.0), step=5.0,
                                          label="Ballast stiffness per rail seat (MN/m)")
    ballast_damping_kNs_m = param.Number(200.0, bounds=(0.0, 1000.0), step=10.0,
                                         label="Ballast damping per rail seat (kN s/m)")
    sleeper_spacing_m = param.Number(C.TABLE1.sleeper.spacing, bounds=(0.4, 0.9), step=0.01, label="Sleeper spacing (m)")
    sleeper_mass_kg = param.Number(324.0, bounds=(100.0, 600.0), step=2.0, label="Sleeper mass (kg)")
    model_kind = param.Selector(objects=list(C.MODEL_KINDS), default="rotating flexible", label="Wheelset model")
    damping_percent = param.Number(100 * DEFAULT_DAMPING_RATIO, bounds=(0.0, 5.0), step=0.01,
                                   label="Modal damping (% of critical)")
    stress_stiffening = param.Boolean(True, label="Stress stiffening (off: paper eq. 39 as printed)")
    geometry = param.Selector(objects=list(C.PRESETS), default="paper", label="Geometry")
    uploaded = param.Dict(default=None, precedence=-1, doc="uploaded geometry (JSON form)")
    n_simulations = param.Integer(100, bounds=(1, 1000), label="Wear: number of simulations")
    wear_factor = param.Number(1000.0, bounds=(1.0, 1e5), label="Wear: factor per simulation (passages)")
    mode = param.Selector(objects=[], label="Mode (or click a Campbell branch)")
    both_waves = param.Boolean(True, label="Backward and forward waves side by side")
    amplitude_percent = param.Number(4.0, bounds=(0.0, 20.0), step=0.5, label="3D amplitude (% of radius)")
    playing = param.Boolean(True, label="Play")
    color_by_displacement = param.Boolean(True, label="Colour by |displacement|")
    study_parameter = param.Selector(objects=list(C.TRACK_STUDY_PARAMETERS), label="Study: track parameter")
    n_bays = param.Integer(11, constant=True, label="Cyclic track bays (from wavelength and spacing)")
    error = param.String("", constant=False, doc="last error message shown ('' when the last input was good)")
    busy = param.Boolean(False, doc="a background computation is running")

    def __init__(self, viewer3d: bool = True, **params):
        super().__init__(**params)
        self._use_3d = viewer3d
        self._hub = None
        self._doc = None
        self._pool = None
        self._versions: dict[str, int] = {}
        self.campbell = CampbellPlot()
        self.receptance = ReceptancePlot()
        self.track = TrackPlot()
        self.study = StudyPlot(title="Track what-if: midspan receptance as the parameter varies")
        self.runner = StudyRunner(cache=_SHARED_STUDIES)
        self.wear = WearPlots()
        self.wear_runner = StudyRunner(cache=_SHARED_WEAR)
        self.wear_results: list = []
        self.campbell_result = None
        self.receptance_now = self.receptance_rest = self.track_curves = None
        self.study_results: list = []
        self._labels: list[str] = []
        self._model_key: str | None = None
        self._shown_selection: tuple | None = None     # (geometry, uploaded, model_kind, stress) on screen
        self._closed = False                           # the session has ended: no more page updates
        self.campbell.lines.selected.on_change("indices", self._on_branch_tap)
        self._scene_caption = pn.pane.Markdown("", css_classes=["corrcore-scene-caption"], sizing_mode="stretch_width")
        self._alert = pn.pane.Alert("", alert_type="danger", visible=False, css_classes=["corrcore-error"])
        self._status = pn.pane.Markdown("", css_classes=["corrcore-status"])
        self._progress = pn.indicators.Progress(value=0, max=100, visible=False, sizing_mode="stretch_width",
                                                css_classes=["corrcore-progress"])
        self._run_button = pn.widgets.Button(label="Run track study", color="success",
                                             css_classes=["corrcore-run"])
        self._cancel_button = pn.widgets.Button(label="Cancel", color="warning", disabled=True,
                                                css_classes=["corrcore-cancel"])
        self._run_button.on_click(self.run_study)
        self._cancel_button.on_click(self.cancel_study)
        self._study_status = pn.pane.Markdown("", css_classes=["corrcore-study-status"])
        self._wear_button = pn.widgets.Button(label="Run wear simulation", color="success",
                                              css_classes=["corrcore-wear-run"])
        self._wear_cancel = pn.widgets.Button(label="Cancel", color="warning", disabled=True,
                                              css_classes=["corrcore-wear-cancel"])
        self._wear_button.on_click(self.run_wear)
        self._wear_cancel.on_click(lambda e: self.wear_runner.cancel())
        self._wear_progress = pn.indicators.Progress(value=0, max=100, visible=False, sizing_mode="stretch_width",
                                                     css_classes=["corrcore-wear-progress"])
        self._wear_status = pn.pane.Markdown("", css_classes=["corrcore-wear-status"])
        self._wear_growth = pn.pane.Markdown("", css_classes=["corrcore-wear-growth"], sizing_mode="stretch_width")
        self.case_growth: dict = {}          # paper-case label -> growth figures of its last finished run
        self.param.watch(self._update_wheelset, ["geometry", "uploaded", "model_kind", "stress_stiffening"])
        self.param.watch(self._update_speed, ["speed_kmh"])
        self.param.watch(self._update_damping, ["damping_percent"])
        self.param.watch(self._update_wavelength, ["wavelength_cm"])
        self.param.watch(self._update_track, ["pad_stiffness_MN_m", "pad_damping_kNs_m", "ballast_stiffness_MN_m",
                                              "ballast_damping_kNs_m", "sleeper_spacing_m", "sleeper_mass_kg"])
        self.param.watch(self._update_mode, ["mode", "both_waves"])
        self.param.watch(self._update_scene_options, ["amplitude_percent", "playing", "color_by_displacement"])
        self._last_track_inputs = None
        self._initialised = False

    # -- plumbing -----------------------------------------------------------------------------
    def _run(self, kind: str, compute, apply, on_error=None) -> None:
        """compute() then apply(result); in a served session compute runs in a worker thread and
        only the newest request of each kind is applied. Errors keep the last good result (and call
        ``on_error()``)."""
        if self._doc is None:
            try:
                apply(compute())
                self._clear_error()
            except Exception as exc:
                self._report(exc)
                if on_error is not None:
                    on_error()
            return
        version = self._versions[kind] = self._versions.get(kind, 0) + 1
        self.busy = True

        def work():
            try:
                result, exc = compute(), None
            except Exception as e:  # reported on the session's thread
                result, exc = None, e
            self._schedule(functools.partial(self._finish, kind, version, apply, result, exc, on_error))
        self._pool.submit(work)

    def _finish(self, kind, version, apply, result, exc, on_error=None) -> None:
        self.busy = False
        if self._versions.get(kind) != version:
            return  # superseded by a newer request
        if exc is None:
            try:
                apply(result)
                self._clear_error()
                return
            except Exception as e:
                exc = e
        self._report(exc)
        if on_error is not None:
            on_error()

    def _report(self, exc: Exception) -> None:
        """Show an error: an InputError's message is the user's; anything else is a bug, logged with
        its traceback (and the child process's) and shown as an internal error."""
        if isinstance(exc, InputError):
            msg = str(exc)
        else:
            child = getattr(exc, "child_traceback", "")
            log.error("internal error in the Corrugation Explorer%s", f"; in the child process:\n{child}" if child else "",
                      exc_info=exc)
            what = str(exc) if hasattr(exc, "child_traceback") else f"{type(exc).__name__}: {exc}"
            msg = f"Internal error: {what} (logged); the last good result is kept."
        self.error = msg
        self._alert.object = msg
        self._alert.visible = True
        if pn.state.notifications is not None and self._doc is not None and not self._closed:
            pn.state.notifications.error(msg, duration=8000)

    def _clear_error(self) -> None:
        if self.error:
            self.error = ""
            self._alert.visible = False

    def initialise(self) -> "CorrugationExplorer":
        """Compute every view once (called by the page, or by hand without a server)."""
        if not self._initialised:
            self._initialised = True
            self.campbell.set_excitation(C.excitation_line(self.wavelength_cm))
            self._update_wheelset()
            self._update_wavelength()
        return self

    # -- wheelset ---------------------------------------------------------------------------
    def _key(self) -> str:
        return C.geometry_key(self.geometry, self.uploaded)

    def _update_wheelset(self, *events) -> None:
        try:
            key = self._key()
        except InputError as exc:
            self._report(exc)
            self._revert_wheelset()
            return
        kind, stress = self.model_kind, self.stress_stiffening
        selection = (self.geometry, self.uploaded, kind, stress)
        if self._model_key is not None and self._shown_selection is not None and \
                (key, kind, stress) == (self._model_key, *self._shown_selection[2:]):
            self._versions["wheelset"] = self._versions.get("wheelset", 0) + 1   # drop a pending other one
            return                       # already on screen (e.g. the selectors were reverted)
        speed, damping = self.speed_kmh, self.damping_percent

        def compute():
            result = C.campbell_diagram(key, kind, stress)
            now = C.wheel_receptance(key, speed, kind, stress, damping)
            rest = C.wheel_receptance(key, 0.0, kind, stress, damping)
            return key, result, now, rest

        def apply(out):
            key, result, now, rest = out
            self._model_key, self.campbell_result = key, result
            self._shown_selection = selection
            self.receptance_now, self.receptance_rest = now, rest
            self._labels = C.branch_labels(result)
            self.campbell.set_diagram(C.campbell_lines(result), C.crossing_points(result))
            self.campbell.set_speed(self.speed_kmh)
            self.receptance.set_curves(now, rest)
            choices = [lb for lb, b in zip(self._labels, result.branches) if not b.rigid] or self._labels
            keep = self.mode if self.mode in choices else choices[min(len(choices) - 1, 2 * 5)]
            self.param.mode.objects = choices
            with param.discard_events(self):
                self.mode = keep
            self._status.object = self._describe()
            self._update_mode()
        self._run("wheelset", compute, apply, on_error=self._revert_wheelset)

    def _revert_wheelset(self) -> None:
        """After a failed wheelset update: the selectors show again what the plots show (the
        geometry choice offers "uploaded" only while a good upload is on hand)."""
        if self._shown_selection is None:
            return
        geometry, uploaded, kind, stress = self._shown_selection
        self.param.update(geometry=geometry, uploaded=uploaded, model_kind=kind, stress_stiffening=stress)
        self.param.geometry.objects = list(C.PRESETS) + (["uploaded"] if uploaded is not None else [])

    def _update_speed(self, *events) -> None:
        self.campbell.set_speed(self.speed_kmh)
        self._update_excitation_markers()
        if self._model_key is None:
            return
        key, speed = self._model_key, self.speed_kmh
        args = (self.model_kind, self.stress_stiffening, self.damping_percent)

        def apply(now):
            self.receptance_now = now
            self.receptance.set_curves(now=now)
            self._ui(self._update_mode)      # after the plots' update has gone out
        self._run_now(lambda: C.wheel_receptance(key, speed, *args), apply)

    def _run_now(self, compute, apply) -> None:
        """Fast updates (tens of ms) run on the session's thread: no round trip through a worker."""
        try:
            apply(compute())
            self._clear_error()
        except Exception as exc:
            self._report(exc)

    def _update_damping(self, *events) -> None:
        if self._model_key is None:
            return
        key, speed = self._model_key, self.speed_kmh
        args = (self.model_kind, self.stress_stiffening, self.damping_percent)

        def apply(out):
            self.receptance_now, self.receptance_rest = out
            self.receptance.set_curves(*out)
        self._run_now(lambda: (C.wheel_receptance(key, speed, *args), C.wheel_receptance(key, 0.0, *args)), apply)

    def _on_branch_tap(self, attr, old, new) -> None:
        if new and self.campbell_result is not None:
            label = self._labels[new[0]]
            if label in self.param.mode.objects:
                self.mode = label

    # -- roughness and track ------------------------------------------------------------------
    def _update_excitation_markers(self) -> None:
        try:
            f = C.excitation_hz(self.speed_kmh, self.wavelength_cm)
        except InputError as exc:
            self._report(exc)
            return
        self.receptance.set_excitation(f)
        self.track.set_excitation(f)

    def _update_wavelength(self, *events) -> None:
        try:
            line = C.excitation_line(self.wavelength_cm)
            self.campbell.set_excitation(line)
            self._update_excitation_markers()
        except InputError as exc:
            self._report(exc)
            return
        if not self._sync_bays():
            return
        self._clear_error()
        self._update_track()

    def _sync_bays(self) -> bool:
        """Set n_bays so the roughness is periodic on the cyclic track; False (reported) if impossible."""
        try:
            n_bays, _ = C.periodic_bays(self.wavelength_cm, self.sleeper_spacing_m)
        except InputError as exc:
            self._report(exc)
            return False
        with param.edit_constant(self):
            self.n_bays = n_bays
        return True

    def track_inputs(self) -> C.TrackInputs:
        return C.TrackInputs(self.pad_stiffness_MN_m, self.pad_damping_kNs_m, self.ballast_stiffness_MN_m,
                             self.ballast_damping_kNs_m, self.sleeper_spacing_m, self.sleeper_mass_kg, self.n_bays)

    def _update_track(self, *events) -> None:
        if events and any(e.name == "sleeper_spacing_m" for e in events) and not self._sync_bays():
            return
        inputs = self.track_inputs()
        if inputs == self._last_track_inputs:
            return

        def apply(curves):
            self._last_track_inputs, self.track_curves = inputs, curves
            self.track.set_curves(curves)
            self.track.figure.title.text = (f"Track receptance (vertical, railhead), infinite periodic track, "
                                            f"sleepers every {inputs.sleeper_spacing_m:g} m")
        self._run("track", lambda: C.track_receptance_curves(inputs), apply)

    # -- 3D view --------------------------------------------------------------------------------
    def _branch(self):
        if self.campbell_result is None or self.mode not in self._labels:
            return None
        return self.campbell_result.branches[self._labels.index(self.mode)]

    def scene_spec(self):
        """The SceneSpec of the selected mode at the current speed (None without a diagram)."""
        from corrcore_app.viewer3d import wave_views
        branch = self._branch()
        if branch is None:
            return None
        animator, _ = _animator(self._model_key)
        model = animator.model
        return wave_views(animator, branch, self.campbell_result.speed_rad_s, C.spin_rad_s(model, self.speed_kmh),
                          self.stress_stiffening, self.both_waves)

    def _update_mode(self, *events) -> None:
        if self._hub is None:
            return
        try:
            animator, faces = _animator(self._model_key)
            if self._hub.geometry_key != self._model_key:
                model = animator.model
                self._hub.scene.set_geometry(animator.vertices, faces, model.geometry.r_outer,
                                             max(model.geometry.contact_points(), key=lambda p: p[1]))
                self._hub.geometry_key = self._model_key
            spec = self.scene_spec()
            self._hub.scene.show(spec)
            if spec is not None:
                self._scene_caption.object = (f"{spec.caption}. Seen from the fixed frame, slowed down so the wave "
                                              f"does {DISPLAY_HZ:g} cycle per second; the orange ball is a point of "
                                              f"the wheel, turning at the spin {spec.spin:.1f} rad/s on the same "
                                              f"time scale.")
        except Exception as exc:
            self._report(exc)

    def _update_scene_options(self, *events) -> None:
        if self._hub is None:
            return
        scene = self._hub.scene
        scene.amplitude = self.amplitude_percent / 100.0
        scene.playing = self.playing
        scene.color_by_displacement = self.color_by_displacement
        scene.redraw()

    # -- background runs ---------------------------------------------------------------------
    def _ui(self, fn, *args) -> None:
        """Apply a change to the page: directly without a server, else on the session's document
        (with its lock; callable from any thread or coroutine); nothing once the session has ended."""
        if self._doc is None:
            fn(*args)
        else:
            self._schedule(functools.partial(fn, *args))

    def _schedule(self, callback) -> None:
        """``callback`` on the session's next tick, unless the session has ended (a closed tab)."""
        if self._closed:
            return
        try:
            self._doc.add_next_tick_callback(callback)
        except Exception:
            if not self._closed:       # the document went away under us only if the session ended
                raise
