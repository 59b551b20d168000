"""The page's downloads (corrcore_app.export) from the state's results: every plot's data as CSV, the
growth map as the core's NPZ result file, the wear run as JSON.

References: the state's own arrays (the CSV holds them to 10 significant digits, the format's
precision); GrowthResult.load of the NPZ equals the map's result exactly (the results base is lossless,
docs/results.md).
"""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from corrcore_app import export as X
from corrcore_app.state import ExplorerState


@pytest.fixture(scope="module")
def state(paper_model):
    return ExplorerState(show_growth=True).initialise()


def table(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], rows[1:]


def test_campbell_csv_holds_every_branch(state):
    header, rows = table(X.campbell_csv(state))
    assert header == ["branch", "direction", "harmonic_n", "speed_kmh", "frequency_hz"]
    assert len(rows) == len(state.campbell.branches) * len(state.campbell.speed_kmh)
    first = state.campbell.branches[5]
    mine = [float(r[4]) for r in rows if r[0] == state.branch_labels[5]]
    assert np.allclose(mine, first.frequency_hz, rtol=1e-9, atol=1e-12)


def test_receptance_and_track_csv(state):
    header, rows = table(X.receptance_csv(state))
    assert header[0] == "frequency_hz" and len(rows) == len(state.receptance_now["f"])
    assert np.allclose([float(r[1]) for r in rows], state.receptance_now["zz"], rtol=1e-9)
    header, rows = table(X.track_csv(state))
    assert np.allclose([float(r[2]) for r in rows], state.track_curves["sleeper"], rtol=1e-9)


def test_growth_csv_and_npz(state, tmp_path):
    from corrcore.growth.results import GrowthResult
    g = state.growth.result
    header, rows = table(X.growth_csv(state))
    assert len(rows) == g["growth"].size and header[2] == "growth_nm_per_um_per_1000_passages"
    values = np.array([float(r[2]) for r in rows]).reshape(g["growth"].shape)
    assert np.allclose(values, g["growth"], rtol=1e-9, equal_nan=True)
    path = tmp_path / "map.npz"
    path.write_bytes(X.growth_npz(state))
    loaded = GrowthResult.load(path)
    assert np.array_equal(loaded.growth_rate_per_passage, g["result"].growth_rate_per_passage)


def test_nothing_to_export_before_a_run(state):
    for make in (X.wear_json, X.wear_csv, X.forces_csv, X.study_csv):
        with pytest.raises(X.NothingToExport):
            make(state)


def test_wear_json_after_a_run(state, monkeypatch):
    """The JSON holds the run's pieces as the run shows them (the run itself is tested elsewhere:
    here its parameters are set as a finished run sets them)."""
    x = np.linspace(0, 1.2, 5)
    state.wear.param.update(forces={"x": x, "longitudinal": x, "lateral": x, "vertical": x},
                            profiles=[{"x": x, "change": -x * 1e-9, "passages": 1000.0}])
    data = json.loads(X.wear_json(state))
    assert data["inputs"]["speed_kmh"] == state.speed_kmh and data["profiles"][0]["passages"] == 1000.0
    assert data["forces"]["x"] == pytest.approx(list(x))
    header, rows = table(X.wear_csv(state))
    assert header == ["passages", "x_m", "profile_change_m"] and len(rows) == 5
