"""Bokeh figures of the app (no Panel here): built once, then updated by replacing source data.

Fast path (measured on this machine): one ``multi_line`` for every Campbell branch with its
ColumnDataSource.data replaced paints in 150-260 ms after a slider move; the speed is a ``Span``
whose location alone changes. Every model the browser tests look up has a ``name``.
"""

from __future__ import annotations

import numpy as np
from bokeh.models import ColumnDataSource, HoverTool, LabelSet, Legend, LegendItem, Span, TapTool
from bokeh.plotting import figure

from corrcore_app.compute import SPEED_RANGE_KMH

# What a speed step moves (the speed and excitation lines, the growth map's operating point) is drawn
# on the figures' overlay layer: BokehJS then repaints that layer alone and keeps the rest (axes, grids,
# legends, curves) as painted. A figure's primary layer, its axes' labels above all, took most of a
# step's paint (see docs/limits.md, "Latency"). Only the receptance figure, whose curves at V change,
# repaints its primary layer in a step.
MOVING = "overlay"

DIRECTION_COLORS = {"forward": "#d62728", "backward": "#1f77b4", "single": "#444444"}
TOOLS = "pan,wheel_zoom,box_zoom,reset,save"


def _colors(directions):
    return [DIRECTION_COLORS.get(d, "#888888") for d in directions]


class CampbellPlot:
    """Campbell diagram: branches (one multi_line), speed line, excitation line, crossings."""

    def __init__(self, height: int = 440):
        self.lines = ColumnDataSource(dict(xs=[], ys=[], label=[], direction=[], harmonic=[], f0_hz=[],
                                           color=[]), name="campbell_lines")
        self.excitation = ColumnDataSource(dict(x=[], y=[]), name="campbell_excitation")
        self.crossings = ColumnDataSource(dict(speed_kmh=[], frequency_hz=[], name=[], branches=[], dy=[]),
                                          name="campbell_crossings")
        fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, name="campbell_figure",
                     x_range=SPEED_RANGE_KMH, y_range=(0, 460), x_axis_label="speed V (km/h)",
                     y_axis_label="frequency, fixed frame (Hz)")
        self.branches = fig.multi_line("xs", "ys", source=self.lines, line_color="color", line_width=2,
                                       legend_field="direction",
                                       hover_line_width=4, hover_line_color="color",
                                       selection_line_width=4, nonselection_line_alpha=0.5)
        fig.line("x", "y", source=self.excitation, line_color="#2ca02c", line_dash="dashed", line_width=2,
                 legend_label="f = V / wavelength")
        marks = fig.scatter("speed_kmh", "frequency_hz", source=self.crossings, size=11, marker="circle",
                            fill_color="white", line_color="black", line_width=2)
        fig.add_layout(LabelSet(x="speed_kmh", y="frequency_hz", text="name", source=self.crossings,
                                x_offset=6, y_offset="dy", text_font_size="11px"))
        self.speed = Span(location=0, dimension="height", line_color="#ff7f0e", line_width=2, name="campbell_speed",
                          level=MOVING)
        fig.add_layout(self.speed)
        fig.add_tools(HoverTool(renderers=[self.branches], tooltips=[("mode", "@label"), ("n", "@harmonic"),
                                                                     ("f at rest", "@f0_hz{0.0} Hz")],
                                line_policy="interp"),
                      HoverTool(renderers=[marks], tooltips=[("crossing", "@name"), ("V", "@speed_kmh{0.0} km/h"),
                                                             ("f", "@frequency_hz{0.0} Hz"), ("of", "@branches")]),
                      TapTool(renderers=[self.branches]))
        legend = fig.legend[0]
        legend.label_text_font_size = "11px"
        fig.add_layout(legend, "below")               # outside the data
        legend.orientation = "horizontal"
        self.figure = fig

    def set_diagram(self, lines: dict, crossings: dict) -> None:
        """The branches and crossings; the frequency axis follows the branches (to 5 % above the highest
        frequency over the speed range)."""
        self.lines.selected.indices = []
        self.lines.data = {**lines, "color": _colors(lines["direction"])}
        self.crossings.data = {**crossings, "dy": label_offsets(crossings["speed_kmh"], crossings["frequency_hz"])}
        top = max((float(np.max(y)) for y in lines["ys"] if len(y)), default=460.0)
        self.figure.y_range.start, self.figure.y_range.end = 0.0, 1.05 * top
        right = max((float(np.max(x)) for x in lines["xs"] if len(x)), default=SPEED_RANGE_KMH[1])
        self.figure.x_range.start, self.figure.x_range.end = 0.0, right

    def set_speed(self, speed_kmh: float) -> None:
        self.speed.location = float(speed_kmh)

    def set_excitation(self, line: dict) -> None:
        self.excitation.data = {"x": list(line["x"]), "y": list(line["y"])}


def label_offsets(speeds, frequencies, near_kmh: float = 25.0, near_hz: float = 20.0) -> list[float]:
    """Vertical offsets (px) of the crossing labels: a label near the previous one (by speed) goes below
    its mark instead of above, so neighbouring names ("B-F", "F-F") do not overlap."""
    order = np.argsort(np.asarray(speeds, float))
    dy = [6.0] * len(order)
    for a, b in zip(order[:-1], order[1:]):
        if abs(speeds[b] - speeds[a]) < near_kmh and abs(frequencies[b] - frequencies[a]) < near_hz:
            dy[b] = -18.0 if dy[a] > 0 else 6.0
    return dy


class ReceptancePlot:
    """|Hzz| and |Hxz| (log) at the current speed, the zero-speed curves, the excitation frequency."""

    def __init__(self, height: int = 440):
        self.now = ColumnDataSource(dict(f=[], zz=[], xz=[]), name="receptance_now")
        self.rest = ColumnDataSource(dict(f=[], zz=[], xz=[]), name="receptance_rest")
        fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, y_axis_type="log",
                     x_range=(0, 500), y_range=(1e-11, 1e-5), name="receptance_figure",
                     x_axis_label="frequency (Hz)", y_axis_label="|H| (m/N) at the contact point")
        items = []
        for col, color, text in (("zz", "#1f77b4", "|Hzz|"), ("xz", "#d62728", "|Hxz|")):
            r_rest = fig.line("f", col, source=self.rest, line_color=color, line_dash="dotted", line_alpha=0.8)
            # the curves at V stay on the primary layer: an overlay is not clipped to the frame (a
            # resonance's dip then crossed the axis) and would be drawn over the legend
            r_now = fig.line("f", col, source=self.now, line_color=color, line_width=2)
            items += [LegendItem(label=f"{text} at V", renderers=[r_now]),
                      LegendItem(label=f"{text} at rest", renderers=[r_rest])]
        self.excitation = Span(location=0, dimension="height", line_color="#2ca02c", line_dash="dashed",
                               line_width=2, name="receptance_excitation", level=MOVING)
        fig.add_layout(self.excitation)
        fig.add_layout(Legend(items=items, location="bottom_right", click_policy="hide"))
        fig.add_tools(HoverTool(tooltips=[("f", "@f{0.0} Hz"), ("|Hzz|", "@zz{0.00e}"), ("|Hxz|", "@xz{0.00e}")],
                                mode="vline", renderers=fig.renderers[1:2]))
        self.figure = fig

    def set_curves(self, now: dict | None = None, rest: dict | None = None) -> None:
        if now is not None:
            self.now.data = {k: now[k] for k in ("f", "zz", "xz")}
        if rest is not None:
            self.rest.data = {k: rest[k] for k in ("f", "zz", "xz")}

    def set_excitation(self, f_hz: float) -> None:
        self.excitation.location = float(f_hz)


class TrackPlot:
    """Vertical point receptance of the railhead at midspan and above a sleeper (log-log)."""

    def __init__(self, height: int = 320, title: str = "Vertical, railhead"):
        self.source = ColumnDataSource(dict(f=[], midspan=[], sleeper=[]), name="track_receptance")
        fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, x_axis_type="log",
                     y_axis_type="log", name="track_figure", y_range=(1e-11, 3e-8), x_axis_label="frequency (Hz)",
                     y_axis_label="|H| (m/N)", title=title)
        a = fig.line("f", "midspan", source=self.source, line_color="#9467bd", line_width=2)
        b = fig.line("f", "sleeper", source=self.source, line_color="#8c564b", line_width=2, line_dash="dashed")
        self.excitation = Span(location=1, dimension="height", line_color="#2ca02c", line_dash="dashed",
                               line_width=2, name="track_excitation", level=MOVING)
        fig.add_layout(self.excitation)
        fig.add_layout(Legend(items=[LegendItem(label="midspan", renderers=[a]),
                                     LegendItem(label="above sleeper", renderers=[b])], location="bottom_left"))
        fig.add_tools(HoverTool(tooltips=[("f", "@f{0.0} Hz"), ("midspan", "@midspan{0.00e}"),
                                          ("above sleeper", "@sleeper{0.00e}")], mode="vline", renderers=[a]))
        self.figure = fig

    def set_curves(self, curves: dict) -> None:
        self.source.data = {k: curves[k] for k in ("f", "midspan", "sleeper")}

    def set_excitation(self, f_hz: float) -> None:
        self.excitation.location = max(float(f_hz), 1e-3)


class StudyPlot:
    """Curves that arrive one by one from a background run (the plot grows while it runs)."""

    def __init__(self, height: int = 320, title: str = "", x_label: str = "frequency (Hz)",
                 y_label: str = "|H| (m/N)", log_x: bool = True, log_y: bool = True):
        self.source = ColumnDataSource(dict(xs=[], ys=[], label=[], color=[]), name="study_lines")
        fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, title=title,
                     x_axis_type="log" if log_x else "linear", y_axis_type="log" if log_y else "linear",
                     x_axis_label=x_label, y_axis_label=y_label, name="study_figure")
        r = fig.multi_line("xs", "ys", source=self.source, line_color="color", line_width=2, legend_field="label")
        fig.add_tools(HoverTool(renderers=[r], tooltips=[("", "@label")]))
        fig.legend.location, fig.legend.label_text_font_size = "bottom_left", "10px"   # the factors' values
        self.figure = fig

    def clear(self) -> None:
        self.source.data = dict(xs=[], ys=[], label=[], color=[])

    def set_lines(self, xs, ys, labels) -> None:
        from bokeh.palettes import Viridis256
        n = max(len(labels), 1)
        colors = [Viridis256[int(i * 255 / max(n - 1, 1))] for i in range(len(labels))]
        self.source.data = dict(xs=[np.asarray(x) for x in xs], ys=[np.asarray(y) for y in ys],
                                label=list(labels), color=colors)


class WearPlots:
    """Wear panel: contact forces over two sleeper bays (model and rigid overlaid), wear depth after
    one passage with the roughness (scaled) behind it, and the railhead profile as passages accumulate."""

    FORCES = (("longitudinal", "Longitudinal force Fx"), ("lateral", "Lateral force Fy"),
              ("vertical", "Vertical (normal) force N"))

    def __init__(self, height: int = 230):
        self.forces = ColumnDataSource(dict(x=[], longitudinal=[], lateral=[], vertical=[]), name="wear_forces")
        self.rigid = ColumnDataSource(dict(x=[], longitudinal=[], lateral=[], vertical=[]), name="wear_forces_rigid")
        self.passage = ColumnDataSource(dict(x=[], wear=[], roughness=[]), name="wear_passage")
        self.profiles = ColumnDataSource(dict(xs=[], ys=[], label=[], color=[]), name="wear_profiles")
        self.force_figures = []
        for col, title in self.FORCES:
            fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, title=f"{title} (kN)",
                         x_axis_label="contact position x (m)", y_axis_label="kN", name=f"wear_{col}")
            a = fig.line("x", col, source=self.forces, line_color="#d62728", line_width=1.5)
            b = fig.line("x", col, source=self.rigid, line_color="#444444", line_dash="dashed", line_width=1.5)
            fig.add_layout(Legend(items=[LegendItem(label="chosen model", renderers=[a]),
                                         LegendItem(label="rigid wheelset", renderers=[b])],
                                  location="top_right", label_text_font_size="10px"))
            self.force_figures.append(fig)
        fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, name="wear_depth", x_range=(0, 1.2),
                     title="Wear depth after one passage (nm), roughness scaled behind",
                     x_axis_label="x along the rail (m)", y_axis_label="nm")
        fig.line("x", "roughness", source=self.passage, line_color="#bbbbbb", line_width=2,
                 legend_label="roughness (scaled)")
        fig.line("x", "wear", source=self.passage, line_color="#9467bd", line_width=1.5, legend_label="wear")
        fig.legend.location = "top_right"
        self.wear_figure = fig
        fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, name="wear_profile", x_range=(0, 1.2),
                     title="Railhead profile change as passages accumulate (nm; negative = worn)",
                     x_axis_label="x along the rail (m)", y_axis_label="nm")
        r = fig.multi_line("xs", "ys", source=self.profiles, line_color="color", line_width=1.5)
        fig.add_tools(HoverTool(renderers=[r], tooltips=[("", "@label")]))
        self.profile_figure = fig

    def clear(self) -> None:
        self.set_forces(None)
        self.set_forces(None, rigid=True)
        self.set_passage(None)
        self.set_profiles([])

    def set_forces(self, data: dict | None, rigid: bool = False) -> None:
        """Forces (N) of a run, shown in kN; None clears them."""
        src = self.rigid if rigid else self.forces
        if data is None:
            src.data = dict(x=[], longitudinal=[], lateral=[], vertical=[])
            return
        src.data = {"x": data["x"], **{k: np.asarray(data[k]) / 1e3 for k, _ in self.FORCES}}

    def set_passage(self, data: dict | None) -> None:
        """Wear (m) after one passage, shown in nm with the roughness scaled behind; None clears it."""
        if data is None:
            self.passage.data = dict(x=[], wear=[], roughness=[])
            return
        wear = np.asarray(data["wear"]) * 1e9
        rough = np.asarray(data["roughness"])
        scale = (np.max(np.abs(wear)) or 1.0) / (np.max(np.abs(rough)) or 1.0)
        self.passage.data = {"x": np.asarray(data["x"]), "wear": wear, "roughness": rough * scale}
        self._two_bays(self.wear_figure, data)

    @staticmethod
    def _two_bays(fig, data) -> None:
        """Show two sleeper bays (as the force plots); pan or zoom out for the whole cyclic track."""
        fig.x_range.start, fig.x_range.end = 0.0, 2 * float(data["spacing"])

    def set_profiles(self, profiles: list) -> None:
        """profiles: list of {"x", "change" (m), "passages"}; shows at most 8, spread over the run."""
        from bokeh.palettes import Viridis256
        if len(profiles) > 8:
            idx = np.unique(np.linspace(0, len(profiles) - 1, 8).round().astype(int))
            profiles = [profiles[i] for i in idx]
        n = max(len(profiles) - 1, 1)
        self.profiles.data = dict(xs=[np.asarray(p["x"]) for p in profiles],
                                  ys=[np.asarray(p["change"]) * 1e9 for p in profiles],
                                  label=[f"after {p['passages']:.0f} passages" for p in profiles],
                                  color=[Viridis256[int(i * 255 / n)] for i in range(len(profiles))])
        if profiles:
            self._two_bays(self.profile_figure, profiles[-1])
