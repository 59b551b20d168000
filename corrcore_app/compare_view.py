"""The run list's view: a table of the kept runs and their curves overlaid, one colour per run.

:class:`ComparePlots` are three Bokeh figures built once and updated by replacing source data (as
:mod:`corrcore_app.plots`): the railhead profile change after each wear run (nm), its vertical contact
force over two sleeper bays (kN), and the midspan track receptance of every run (a study's curves in
its colour, lighter as its factor grows; a wear run's track in its colour). Legends name each run by
the inputs that differ between the runs (:meth:`corrcore_app.run_list.RunList.legend`).
:func:`runs_card` is the Panel part: the table (HTML, a colour swatch per run), the choice of runs
shown, Clear, and the figures. It only draws: :class:`corrcore_app.run_list.RunList` holds the runs.
"""

from __future__ import annotations

import html

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool
from bokeh.plotting import figure

from corrcore_app.plots import TOOLS

EMPTY = dict(xs=[], ys=[], label=[], color=[], alpha=[])


class ComparePlots:
    """Profile change, vertical force and track receptance of the shown runs, overlaid."""

    def __init__(self, height: int = 420):
        self.sources = {name: ColumnDataSource(dict(EMPTY), name=f"compare_{name}")
                        for name in ("profile", "vertical", "track")}
        specs = {"profile": ("Profile change after the run (nm)", "x along the rail (m)", "nm (negative: worn)",
                             "linear"),
                 "vertical": ("Vertical contact force (kN)", "contact position x (m), two sleeper bays", "kN",
                              "linear"),
                 "track": ("Midspan track receptance (m/N)", "frequency (Hz)", "|H| (m/N)", "log")}
        self.figures = {}
        for name, (title, x_label, y_label, axis) in specs.items():
            x_range = {} if name == "track" else {"x_range": (0.0, 1.2)}     # two bays (set by show())
            fig = figure(height=height, sizing_mode="stretch_width", tools=TOOLS, title=title, x_axis_label=x_label,
                         y_axis_label=y_label, x_axis_type=axis, y_axis_type=axis, name=f"compare_{name}_figure",
                         **x_range)
            r = fig.multi_line("xs", "ys", source=self.sources[name], line_color="color", line_alpha="alpha",
                               line_width=2, legend_field="label")
            fig.add_tools(HoverTool(renderers=[r], tooltips=[("", "@label")]))
            legend = fig.legend[0]
            legend.label_text_font_size = "10px"
            fig.add_layout(legend, "below")                      # outside the data
            self.figures[name] = fig

    def show(self, run_list) -> None:
        """The shown runs of ``run_list`` (a RunList) in the figures."""
        lines = {name: {k: [] for k in EMPTY} for name in self.sources}

        def add(name, record, x, y, label=None, alpha=1.0):
            part = lines[name]
            part["xs"].append(np.asarray(x, float))
            part["ys"].append(np.asarray(y, float))
            part["label"].append(label or run_list.legend(record))
            part["color"].append(record.colour)
            part["alpha"].append(alpha)
        spacing = 0.0
        for record in run_list.shown_runs():
            c = record.curves
            if record.kind == "wear":
                profile = c["profile"]
                spacing = max(spacing, profile["spacing"])
                add("profile", record, profile["x"], 1e9 * profile["change"])
                add("vertical", record, c["vertical"]["x"], c["vertical"]["force"] / 1e3)
                if "track" in c:
                    add("track", record, c["track"]["f"], c["track"]["midspan"])
            else:
                curves = c["study"]
                for i, curve in enumerate(curves):
                    add("track", record, curve["f"], curve["midspan"], label=f"#{record.number} {curve['label']}",
                        alpha=1.0 - 0.75 * i / max(len(curves) - 1, 1))
        for name, source in self.sources.items():
            source.data = lines[name]
        if spacing:
            fig = self.figures["profile"]
            fig.x_range.start, fig.x_range.end = 0.0, 2 * spacing       # two bays, as the wear panel


def table_html(run_list) -> str:
    """The run list's table (RunList.table) as HTML, with each run's colour."""
    columns, rows = run_list.table()
    if not rows:
        return ""
    colours = {f"#{r.number}": r.colour for r in run_list.runs}
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = []
    for row in rows:
        swatch = (f'<span style="display:inline-block;width:12px;height:12px;background:{colours[row[0]]};'
                  'margin-right:4px;vertical-align:middle"></span>')
        cells = [f"<td>{swatch}{html.escape(row[0])}</td>"] + [f"<td>{html.escape(v)}</td>" for v in row[1:]]
        body.append("<tr>" + "".join(cells) + "</tr>")
    return ('<div style="overflow-x:auto;max-width:100%"><table class="corrcore-runs-table" '
            'style="font-size:12px;border-collapse:collapse">'
            f"<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"
            "<style>.corrcore-runs-table td,.corrcore-runs-table th{padding:2px 8px;border-bottom:1px solid #ddd;"
            "text-align:left}</style>")


def runs_card(run_list, plots: ComparePlots, buttons=()):
    """The run list's card content: hint or table, shown runs, Clear, the overlaid figures; ``buttons``:
    download buttons (the table as CSV)."""
    def table(runs):
        return table_html(run_list)

    def options(runs):
        return {run_list.legend(r): r.number for r in runs}
    choice = pn.widgets.CheckBoxGroup(options=options(run_list.runs), value=list(run_list.shown), inline=True,
                                      css_classes=["corrcore-runs-shown"])

    def follow(*events):
        choice.options, choice.value = options(run_list.runs), list(run_list.shown)
        plots.show(run_list)
    run_list.param.watch(follow, ["runs", "shown"])
    choice.param.watch(lambda event: setattr(run_list, "shown", list(event.new)), "value")
    clear = pn.widgets.Button(label="Clear the list", color="light", css_classes=["corrcore-runs-clear"],
                              disabled=run_list.param.runs.rx.not_())
    clear.on_click(lambda event: run_list.clear())
    plots.show(run_list)
    hint = pn.pane.Alert("No finished run yet: every wear run and track study that finishes joins this list, with "
                         "its inputs, its growth figures and a colour, so what-ifs (e.g. railpad 350 against "
                         "1000 MN/m) overlay here.", alert_type="light", css_classes=["corrcore-hint"],
                         visible=run_list.param.runs.rx.not_(), sizing_mode="stretch_width")
    shown = pn.Column(pn.pane.HTML(pn.bind(table, run_list.param.runs), sizing_mode="stretch_width",
                                   styles={"overflow-x": "auto"}, css_classes=["corrcore-runs-table-pane"]),
                      pn.Row(choice, clear, *buttons),
                      pn.Row(*[pn.pane.Bokeh(f, sizing_mode="stretch_width") for f in plots.figures.values()],
                             sizing_mode="stretch_width"),
                      visible=run_list.param.runs.rx.bool(), sizing_mode="stretch_width")
    return pn.Column(hint, shown, sizing_mode="stretch_width")
