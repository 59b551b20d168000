"""The run list: finished wear runs and studies kept with their inputs, growth figures and a colour, and
their curves overlaid (corrcore_app.run_list, corrcore_app.compare_view).

The first tests build records from hand-made pieces (the wear module's piece format) and check the
bookkeeping: numbering, colours, the same run kept once, the oldest dropped, the table's columns are the
inputs that differ. The last one runs the railpad what-if of a user through the state on the app's Dask
workers (two B-F wear runs, 350 against 1000 MN/m, one simulation of 1000 passages each) and checks that
both are kept, compared, overlaid and exported, and that a run's first-passage growth rate agrees with
the change of its roughness component after the passages (two measures of the same growth).
"""

from __future__ import annotations

import asyncio
import csv
import dataclasses
import io

import numpy as np
import pytest

from corrcore_app import compute as C
from corrcore_app.compare_view import ComparePlots, table_html
from corrcore_app.export import runs_csv
from corrcore_app.run_list import MAX_RUNS, PALETTE, RunList, study_record, wear_record
from corrcore_app.wear import WearInputs

X = np.linspace(0.0, 0.6, 60, endpoint=False)


def _inputs(pad=350.0, speed_m_s=142 / 3.6, simulations=2):
    return WearInputs("paper", "rotating", True, 0.001, speed_m_s, 0.11, 100e-6,
                      C.TrackInputs(pad_stiffness_MN_m=pad), simulations, 1000.0)


def _pieces(inputs, profiles=None):
    growth = {"roughness_1x_change_percent": 3.0, "troughs_over_crests": 1.8}
    forces = {"x": X, "longitudinal": 1e3 * np.sin(X), "lateral": 0 * X, "vertical": 1e5 + 1e3 * np.cos(X)}
    passage = {"wear_mean_m": 2e-10, "wear_1x_m": 1e-11, "wear_1x_phase_deg": 180.0}
    n = inputs.simulations if profiles is None else profiles
    return ([("forces", forces), ("rigid", forces), ("passage", passage)]
            + [("profile", {"x": X, "change": -1e-9 * (k + 1) * np.ones_like(X), "spacing": 0.6,
                            "passages": 1000.0 * (k + 1), "growth": growth}) for k in range(n)])


def test_a_finished_wear_run_is_a_record_with_its_inputs_and_figures():
    inputs = _inputs()
    record = wear_record(1, inputs, _pieces(inputs), "paper", "rotating flexible")
    assert record.colour == PALETTE[0] and record.kind == "wear"
    assert record.inputs["speed (km/h)"] == pytest.approx(142.0) and record.inputs["railpad stiffness (MN/m)"] == 350
    # -(W / A) cos(phi) = 1e-11 / 1e-4 at phi = 180 deg (wear at the troughs): 1e-7 per passage = 0.1 nm/um
    # per 1000 passages (GROWTH_SCALE 1e6), exact
    growth = next(v for k, v in record.figures.items() if k.startswith("first-passage growth"))
    assert growth == pytest.approx(0.1, rel=1e-12)
    assert record.figures["roughness change (%)"] == 3.0 and record.figures["mean wear per passage (nm)"] == 0.2
    assert np.allclose(record.curves["profile"]["change"], -2e-9)           # the last simulation's profile
    smooth = dataclasses.replace(inputs, amplitude_m=0.0)             # no roughness: no rate, shown blank
    assert np.isnan(next(v for k, v in wear_record(1, smooth, _pieces(smooth), "paper", "rotating flexible")
                         .figures.items() if k.startswith("first-passage growth")))
    # a run that did not finish (one of two simulations) is no record
    assert wear_record(2, inputs, _pieces(inputs, profiles=1), "paper", "rotating flexible") is None


def test_the_list_numbers_colours_dedups_and_keeps_the_newest():
    runs = RunList()
    first = runs.add(wear_record(runs.next_number(), _inputs(), _pieces(_inputs()), "paper", "rotating flexible"))
    again = runs.add(wear_record(runs.next_number(), _inputs(), _pieces(_inputs()), "paper", "rotating flexible"))
    assert again is first and len(runs.runs) == 1             # the same inputs (a replay) are kept once
    for k in range(MAX_RUNS + 2):
        inputs = _inputs(pad=400.0 + 10 * k)
        runs.add(wear_record(runs.next_number(), inputs, _pieces(inputs), "paper", "rotating flexible"))
    assert len(runs.runs) == MAX_RUNS and runs.runs[-1].number == MAX_RUNS + 3 and runs.runs[0].number == 4
    assert runs.shown == [r.number for r in runs.runs]         # a new run is shown; a dropped one is not
    assert len({r.colour for r in runs.runs}) == len(PALETTE)
    runs.shown = runs.shown[:2]
    assert [r.number for r in runs.shown_runs()] == [4, 5]
    runs.clear()
    assert runs.runs == [] and runs.shown == []


def test_the_table_shows_the_inputs_that_differ_and_the_legend_names_them():
    runs = RunList()
    for pad in (350.0, 1000.0):
        inputs = _inputs(pad=pad)
        runs.add(wear_record(runs.next_number(), inputs, _pieces(inputs), "paper", "rotating flexible"))
    columns, rows = runs.table()
    assert "railpad stiffness (MN/m)" in columns and "railpad damping (kN s/m)" not in columns
    assert {"speed (km/h)", "wavelength (cm)", "roughness change (%)", "troughs / crests"} <= set(columns)
    pad = columns.index("railpad stiffness (MN/m)")
    assert [row[pad] for row in rows] == ["350", "1000"]
    assert [runs.legend(r) for r in runs.runs] == ["#1 railpad stiffness (MN/m) 350",
                                                   "#2 railpad stiffness (MN/m) 1000"]
    html = table_html(runs)
    assert html.count("<tr>") == 3 and PALETTE[0] in html and PALETTE[1] in html
    base = C.TrackInputs()
    f = np.logspace(1, 3, 50)
    results = [{"value": 350.0 * x, "f": f, "midspan": 1e-9 / (1 + (f / (300 * x)) ** 2)} for x in (0.5, 1.0)]
    study = runs.add(study_record(runs.next_number(), base, "railpad stiffness (MN/m)", (0.5, 1.0), results))
    assert study.number == 3 and study.kind == "study" and "study" in runs.table()[0]
    assert study_record(4, base, "railpad stiffness (MN/m)", (0.5, 1.0), results[:1]) is None   # unfinished
    plots = ComparePlots()
    plots.show(runs)
    assert len(plots.sources["profile"].data["xs"]) == 2 and len(plots.sources["track"].data["xs"]) == 2
    assert plots.sources["profile"].data["color"] == [PALETTE[0], PALETTE[1]]
    assert plots.sources["track"].data["label"] == ["#3 railpad stiffness (MN/m) = 175", "#3 railpad stiffness "
                                                    "(MN/m) = 350"]


@pytest.mark.slow
def test_a_railpad_what_if_is_kept_compared_overlaid_and_exported(paper_model):
    """Two B-F wear runs through the state, railpad 350 and 1000 MN/m: both in the list, the pad the
    one differing input, their profiles overlaid, the table exported; and the growth the list reports
    agrees with the profile: after N passages of one simulation the roughness component changes by
    100 N (-(W / A) cos phi) % to first order in that change (it is ~3e-4 of the amplitude, so the
    second-order term is below 1e-3 of it; tolerance 2 % for the wear's band average in the profile
    against the centre-line wear of the figure)."""
    from corrcore_app.runner import RunCache
    from corrcore_app.state import ExplorerState
    state = ExplorerState(wear_cache=RunCache()).initialise()
    state.choose_case("B-F: 0.11 m at 142 km/h")
    for pad in (350.0, 1000.0):
        state.param.update(pad_stiffness_MN_m=pad, n_simulations=1, wear_factor=1000.0)
        asyncio.run(state.run_wear())
        assert state.error == "", state.error
    runs = state.runs.runs
    assert [r.inputs["railpad stiffness (MN/m)"] for r in runs] == [350.0, 1000.0]
    assert state.runs.differing() == ["railpad stiffness (MN/m)"]
    for record in runs:
        growth = next(v for k, v in record.figures.items() if k.startswith("first-passage growth"))
        change = record.figures["roughness change (%)"]
        assert change == pytest.approx(100 * 1000 * growth / 1e6, rel=0.02)
    assert runs[0].figures["vertical force range (kN)"] != runs[1].figures["vertical force range (kN)"]
    plots = ComparePlots()
    plots.show(state.runs)
    assert plots.sources["profile"].data["color"] == [runs[0].colour, runs[1].colour]
    assert len(plots.sources["track"].data["xs"]) == 2                  # each run's own track
    rows = list(csv.reader(io.StringIO(runs_csv(state))))
    assert len(rows) == 3 and rows[1][rows[0].index("railpad stiffness (MN/m)")] == "350"
    assert dataclasses.replace(state.wear_inputs()) == runs[1].key
