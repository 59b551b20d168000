"""The explorer's page: sidebar widgets, cards for the plots, the 3D view and the runs.

``page()`` builds the served BootstrapTemplate (no CDN or font request); ``__panel__`` is the
compact view used in notebooks. Mixed into :class:`corrcore_app.explorer.CorrugationExplorer`.
"""

from __future__ import annotations

import concurrent.futures

import panel as pn
import param

from corrcore.errors import InputError
from corrcore_app import compute as C

CASES = {"B-F: 0.11 m at 142 km/h": (11.0, 142.0), "B-B: 0.156 m at 198 km/h": (15.6, 198.0)}


def simulation_available() -> bool:
    """True when the coupled wheelset-track simulation (corrcore.simulation) is installed."""
    import importlib.util
    return importlib.util.find_spec("corrcore.simulation") is not None


class ExplorerLayout:
    """Widgets and page layout of the explorer."""

    def _describe(self) -> str:
        r = self.campbell_result
        cross = C.crossing_points(r)
        marks = "; ".join(f"{n} at {v:.0f} km/h, {f:.1f} Hz" for n, v, f in
                          zip(cross["name"], cross["speed_kmh"], cross["frequency_hz"]))
        return (f"**{self.geometry}** wheelset, {self.model_kind}, "
                f"{'stress-stiffened' if self.stress_stiffening else 'paper eq. 39'}: "
                f"{len(r.branches)} branches; crossings: {marks or 'none'}")

    def _on_upload(self, event) -> None:
        if event.new is None:   # cleared; an empty file (b"") is parsed and refused with a message
            return
        try:
            data = C.parse_geometry(event.new)
        except InputError as exc:
            self._report(exc)
            return
        if "uploaded" not in self.param.geometry.objects:
            self.param.geometry.objects = list(C.PRESETS) + ["uploaded"]
        self.param.update(uploaded=data, geometry="uploaded")

    def _case_button(self, name):
        wavelength, speed = CASES[name]
        button = pn.widgets.Button(label=name, color="primary", sizing_mode="stretch_width")
        button.on_click(lambda e: self.param.update(wavelength_cm=wavelength, speed_kmh=speed))
        return button

    def sidebar(self):
        def widgets(names, throttled=False):
            return pn.Param(self.param, parameters=names, show_name=False, sizing_mode="stretch_width",
                            widgets={n: {"throttled": True} for n in names if throttled and
                                     isinstance(self.param[n], param.Number)})
        upload = pn.widgets.FileInput(accept=".json", sizing_mode="stretch_width", label="Upload geometry (JSON)")
        upload.param.watch(self._on_upload, "value")
        return [
            pn.pane.Markdown("### Operating point"),
            widgets(["speed_kmh"]), widgets(["wavelength_cm", "amplitude_um"], throttled=True),
            pn.pane.Markdown("Paper cases:"), *[self._case_button(n) for n in CASES],
            pn.pane.Markdown("### Wheelset"),
            widgets(["geometry", "model_kind", "stress_stiffening"]), widgets(["damping_percent"], throttled=True),
            pn.pane.Markdown("Upload a geometry (JSON, format of `corrcore/wheelset/geometry.py`):"), upload,
            pn.pane.Markdown("### Track"),
            widgets(["pad_stiffness_MN_m", "pad_damping_kNs_m", "ballast_stiffness_MN_m", "ballast_damping_kNs_m",
                     "sleeper_spacing_m", "sleeper_mass_kg"], throttled=True),
            pn.widgets.IntInput.from_param(self.param.n_bays, disabled=True, sizing_mode="stretch_width"),
            pn.pane.Markdown("### Wear"),
            widgets(["n_simulations", "wear_factor"]),
        ]

    @staticmethod
    def _page_host() -> str:
        try:
            return pn.state.location.hostname or "localhost"
        except Exception:
            return "localhost"

    def view3d(self):
        """The session's own 3D view: a viser server of its own (corrcore_app.viewer3d.open_hub)."""
        from corrcore_app.viewer3d import open_hub, viser_url
        if self._hub is None:
            self._hub = open_hub()
        url = viser_url(self._page_host(), self._hub.port)
        frame = pn.pane.HTML(f'<iframe src="{url}" title="3D view" '
                             f'style="width:100%;height:440px;border:0" class="corrcore-viser"></iframe>',
                             sizing_mode="stretch_width", height=450)
        controls = pn.Param(self.param, parameters=["mode", "both_waves", "amplitude_percent", "playing",
                                                    "color_by_displacement"], show_name=False,
                            sizing_mode="stretch_width")
        self._update_scene_options()
        self._update_mode()
        return pn.Column(frame, self._scene_caption, controls, sizing_mode="stretch_width")

    def runs_panel(self):
        if simulation_available():
            wear = pn.Column(
                pn.pane.Markdown("**Wear accumulation** (coupled wheelset-track simulation, FASTSIM, Archard; "
                                 "runs in a separate process): contact forces over two sleeper bays, wear depth "
                                 "after one passage, railhead profile as the passages accumulate."),
                pn.Row(self._wear_button, self._wear_cancel), self._wear_progress, self._wear_status,
                self._wear_growth,
                pn.Row(*[pn.pane.Bokeh(f, sizing_mode="stretch_width") for f in self.wear.force_figures],
                       sizing_mode="stretch_width"),
                pn.Row(pn.pane.Bokeh(self.wear.wear_figure, sizing_mode="stretch_width"),
                       pn.pane.Bokeh(self.wear.profile_figure, sizing_mode="stretch_width"),
                       sizing_mode="stretch_width"), sizing_mode="stretch_width")
        else:
            wear = pn.pane.Markdown("**Wear accumulation** needs the coupled simulation (`corrcore.simulation`), "
                                    "which is not installed.")
        return pn.Column(wear, pn.layout.Divider(),
                         pn.Row(pn.widgets.Select.from_param(self.param.study_parameter), self._run_button,
                                self._cancel_button),
                         self._progress, self._study_status, self.study.figure, sizing_mode="stretch_width")

    def __panel__(self):
        self.initialise()
        return pn.Column(self._alert, self._status,
                         pn.Row(pn.pane.Bokeh(self.campbell.figure, sizing_mode="stretch_width"),
                                sizing_mode="stretch_width"),
                         pn.pane.Bokeh(self.receptance.figure, sizing_mode="stretch_width"),
                         pn.pane.Bokeh(self.track.figure, sizing_mode="stretch_width"),
                         sizing_mode="stretch_width")

    def page(self):
        """The served page: BootstrapTemplate (no font or CDN request), sidebar, plots, 3D, runs."""
        self._doc = pn.state.curdoc
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="corrcore-session")
        if self._doc is not None:
            from bokeh.events import ConnectionLost
            self._doc.on_session_destroyed(self._session_closed)
            self._doc.on_event(ConnectionLost, self._connection_lost)
        self._doc_sync_initialise()
        spinner = pn.indicators.LoadingSpinner(value=False, size=20, name="computing", visible=False)
        self.param.watch(lambda e: setattr(spinner, "visible", e.new) or setattr(spinner, "value", e.new), "busy")
        main = [
            pn.Column(self._alert, pn.Row(spinner, self._status), sizing_mode="stretch_width"),
            pn.Row(pn.Card(pn.pane.Bokeh(self.campbell.figure, sizing_mode="stretch_width"), title="Campbell diagram",
                           sizing_mode="stretch_width", collapsible=False),
                   pn.Card(self.view3d() if self._use_3d else pn.pane.Markdown("3D view off"), title="3D modes (viser)",
                           sizing_mode="stretch_width", collapsible=False), sizing_mode="stretch_width"),
            pn.Row(pn.Card(pn.pane.Bokeh(self.receptance.figure, sizing_mode="stretch_width"),
                           title="Wheelset receptance", sizing_mode="stretch_width", collapsible=False),
                   pn.Card(pn.pane.Bokeh(self.track.figure, sizing_mode="stretch_width"), title="Track receptance",
                           sizing_mode="stretch_width", collapsible=False), sizing_mode="stretch_width"),
            pn.Card(self.runs_panel(), title="Runs: wear and what-if studies", sizing_mode="stretch_width",
                    collapsible=False),
        ]
        return pn.template.BootstrapTemplate(title="Corrugation Explorer", sidebar=self.sidebar(), main=main,
                                             sidebar_width=330)

    def _connection_lost(self, event) -> None:
        """The tab closed (its websocket): end the session's work now, not when Bokeh discards the
        session (15 - 30 s later). The app does not enable Panel's reconnect."""
        self.end_session()

    def _session_closed(self, context) -> None:
        self.end_session()

    def end_session(self) -> None:
        """Stop the session's runs (a wear process ends within a poll), its 3D scene and viser server,
        and its worker thread; no page update after this. Idempotent."""
        self._closed = True
        self.runner.close()
        self.wear_runner.close()
        if self._hub is not None:
            from corrcore_app.viewer3d import close_hub
            close_hub(self._hub)
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)

    def _doc_sync_initialise(self) -> None:
        """First render: compute synchronously so the page arrives with its plots."""
        doc, self._doc = self._doc, None
        try:
            self.initialise()
        finally:
            self._doc = doc
