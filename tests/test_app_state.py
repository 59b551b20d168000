"""The app driven as a user would, in Python: set parameters of the Viewer, assert on what it shows.

No browser and no server here (tests/test_app_browser.py drives the served page). Reference values
come from the solver itself or from the paper (Fig. 5 crossings: B-F 142 km/h / 360.8 Hz, B-B
198 km/h / 352.5 Hz; the paper preset matches them within 1.5 km/h and 1 Hz, see the wheelset tests).
"""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys

import numpy as np
import pytest

from corrcore_app import compute as C


@pytest.fixture()
def app(paper_model):
    from corrcore_app import create_app
    return create_app(viewer3d=False).initialise()


def test_import_is_light():
    """Importing the app package runs nothing heavy and pulls no HoloViz or viser module."""
    code = ("import sys, corrcore_app, corrcore_app.compute; "
            "print(sorted(m for m in ('panel', 'bokeh', 'holoviews', 'viser') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_first_render_has_every_view(app):
    lines = app.campbell.lines.data
    assert len(lines["xs"]) == len(app.campbell_result.branches) >= 15
    assert set(lines["direction"]) == {"forward", "backward", "single"}
    assert len(app.receptance.now.data["f"]) == len(C.RECEPTANCE_FREQS_HZ)
    assert len(app.track.source.data["midspan"]) == len(C.TRACK_FREQS_HZ)
    assert app.error == ""
    # the paper's crossings, marked and named (tolerance: 1.5 km/h, 1 Hz, see module docstring)
    cross = app.campbell.crossings.data
    for name, v, f in (("B-F", 142.0, 360.8), ("B-B", 198.0, 352.5)):
        i = cross["name"].index(name)
        assert abs(cross["speed_kmh"][i] - v) < 1.5 and abs(cross["frequency_hz"][i] - f) < 1.0


def test_speed_moves_the_line_without_recomputing_the_diagram(app):
    diagram, lines, rest = app.campbell_result, app.campbell.lines.data, app.receptance.rest.data
    before = np.array(app.receptance.now.data["xz"])
    app.speed_kmh = 198.0
    assert app.campbell.speed.location == 198.0
    assert app.campbell_result is diagram and app.campbell.lines.data is lines
    assert app.receptance.rest.data is rest
    after = np.array(app.receptance.now.data["xz"])
    assert not np.allclose(before, after, rtol=1e-3, atol=0)
    # excitation marker f = V / lambda on both receptance plots
    f = 198.0 / 3.6 / 0.11
    assert app.receptance.excitation.location == pytest.approx(f)
    assert app.track.excitation.location == pytest.approx(f)


def test_hxz_vanishes_at_rest_and_not_when_spinning(app):
    rest, now = app.receptance_rest, app.receptance_now
    assert np.max(rest["xz"]) < 1e-6 * np.max(rest["zz"])      # zero by symmetry (paper Fig. 4)
    assert np.max(now["xz"]) > 1e-3 * np.max(now["zz"])


def test_excitation_line_follows_the_wavelength(app):
    app.wavelength_cm = 15.6
    x, y = app.campbell.excitation.data["x"], app.campbell.excitation.data["y"]
    assert y[-1] == pytest.approx(x[-1] / 3.6 / 0.156)
    assert app.n_bays == 13                      # 13 x 0.6 m = 50 x 0.156 m (paper section 4)


def test_paper_case_presets(app):
    for wavelength, speed, bays in ((11.0, 142.0, 11), (15.6, 198.0, 13)):
        app.param.update(wavelength_cm=wavelength, speed_kmh=speed)
        assert app.n_bays == bays and app.campbell.speed.location == speed


def test_impossible_wavelength_shows_an_error_and_keeps_the_last_result(app):
    track, bays = app.track_curves, app.n_bays
    app.wavelength_cm = 13.7                    # needs 137 bays of 0.6 m
    assert "cannot be made periodic" in app.error and "13.7" in app.error
    assert app._alert.visible and app.n_bays == bays and app.track_curves is track
    app.wavelength_cm = 12.0                    # fine again: the error goes away
    assert app.error == "" and not app._alert.visible


def test_track_slider_updates_the_track_receptance(app):
    before = np.array(app.track.source.data["midspan"])
    app.pad_stiffness_MN_m = 1000.0
    after = np.array(app.track.source.data["midspan"])
    assert not np.allclose(before, after, rtol=1e-3, atol=0)
    # a stiffer pad couples the rail more tightly: the low-frequency receptance drops
    assert after[0] < before[0]


def test_model_kind_and_stiffening_switch(app):
    app.model_kind = "flexible non-rotating"
    flat = [np.ptp(y) for y, b in zip(app.campbell.lines.data["ys"], app.campbell_result.branches) if not b.rigid]
    assert max(flat) < 1e-6
    assert np.max(app.receptance_now["xz"]) < 1e-6 * np.max(app.receptance_now["zz"])
    app.model_kind = "rotating flexible"
    stiffened = app.campbell_result
    app.stress_stiffening = False
    assert app.campbell_result is not stiffened and not app.campbell_result.stress_stiffening


def test_geometry_choice_and_upload(app):
    app.geometry = "thin-disc"
    assert app.error == "" and any("n=2" in lb for lb in app.campbell.lines.data["label"])
    bad = json.dumps({"rectangles": []}).encode()
    app._on_upload(type("E", (), {"new": bad})())
    assert "rectangles" in app.error and app.geometry == "thin-disc"
    shaft = {"material": {"youngs_modulus": 2.1e11, "poisson_ratio": 0.3, "density": 7850},
             "rectangles": [{"y_min": -0.5, "y_max": 0.5, "r_min": 0.0, "r_max": 0.05}]}
    app._on_upload(type("E", (), {"new": json.dumps(shaft).encode()})())
    assert app.error == "" and app.geometry == "uploaded" and app._model_key != "thin-disc"


def test_failed_computation_keeps_the_last_good_result(app, monkeypatch):
    diagram = app.campbell_result

    def broken(*args, **kwargs):
        raise RuntimeError("solver blew up")
    monkeypatch.setattr(C, "campbell_diagram", broken)
    app.stress_stiffening = False
    assert "solver blew up" in app.error and app.campbell_result is diagram


def test_clicking_a_campbell_branch_selects_its_mode(app):
    index = next(i for i, b in enumerate(app.campbell_result.branches) if b.harmonic == 1 and not b.rigid)
    app.campbell.lines.selected.indices = [index]          # what the TapTool does in the browser
    assert app.mode == app._labels[index]


def test_scene_spec_shows_waves_running_in_opposite_directions(app):
    app.speed_kmh = 100.0
    label = next(lb for lb, b in zip(app._labels, app.campbell_result.branches) if b.harmonic == 2)
    app.mode = label
    spec = app.scene_spec()
    (back, fwd) = spec.views
    assert back.sign == -1 and fwd.sign == 1 and back.omega < 0 < fwd.omega
    assert abs(fwd.omega) > abs(back.omega)       # forward above backward in the fixed frame
    assert spec.spin == pytest.approx(100 / 3.6 / 0.5)
    app.both_waves = False
    assert len(app.scene_spec().views) == 1


def test_study_runs_in_the_background_with_progress_and_cache(app):
    results = asyncio.run(app.run_study())
    assert len(results) == len(app.study.source.data["xs"]) == 7
    assert app._progress.value == 100
    values = [r["value"] for r in results]
    assert values == sorted(values)
    cached = app.runner.cached((app.track_inputs(), app.study_parameter, (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0)))
    assert cached is not results and [r["value"] for r in cached] == values
    assert all(np.array_equal(c["midspan"], r["midspan"]) for c, r in zip(cached, results))


def test_runner_cancel_between_steps():
    from corrcore_app.runner import Cancelled, StudyRunner
    runner = StudyRunner()
    seen = []

    def on_step(done, total, part):
        seen.append(part["value"])
        runner.cancel()
    steps = lambda: C.track_study_steps(C.TrackInputs(), "sleeper mass (kg)", (0.9, 1.1, 1.3))  # noqa: E731
    with pytest.raises(Cancelled):
        asyncio.run(runner.run("k", steps, 3, on_step))
    assert len(seen) == 1 and runner.cached("k") is None and not runner.running


def test_periodic_bays():
    assert C.periodic_bays(11.0, 0.6) == (11, 60)
    assert C.periodic_bays(15.6, 0.6) == (13, 50)
    n, k = C.periodic_bays(12.0, 0.6)
    assert n >= C.MIN_BAYS and abs(n * 0.6 - k * 0.12) < 1e-9


def test_wear_run_in_the_background(app):
    """A short wear run (1 simulation x 1000 passages, B-F case) through the app's runner: forces of
    the flexible and the rigid wheelset, wear after one passage, the profile after the passages.
    Paper Figs. 8/9: the rotating flexible wheelset gives higher longitudinal forces than the rigid one."""
    app.param.update(wavelength_cm=11.0, speed_kmh=142.0, n_simulations=1, wear_factor=1000.0)
    results = asyncio.run(app.run_wear())
    assert [kind for kind, _ in results] == ["forces", "rigid", "passage", "profile"]
    assert app.error == "" and app._wear_progress.value == 100 and "Done" in app._wear_status.object
    flexible, rigid = (np.ptp(src.data["longitudinal"]) for src in (app.wear.forces, app.wear.rigid))
    assert flexible > rigid > 0
    assert np.mean(app.wear.forces.data["vertical"]) == pytest.approx(100.0, rel=0.05)   # kN per wheel
    assert np.max(app.wear.passage.data["wear"]) > 0
    assert len(app.wear.profiles.data["xs"]) == 1
    cached = app.wear_runner.cached(app.wear_inputs())
    assert [kind for kind, _ in cached] == [kind for kind, _ in results] and cached is not results
    # the verdict a user needs: the roughness component's change and troughs against crests
    text = app._wear_growth.object
    assert "Roughness component at its wavelength: 100.00 ->" in text and "troughs / crests" in text
    assert list(app.case_growth) == ["B-F: 0.11 m at 142 km/h"]


@pytest.mark.slow
def test_wear_panel_compares_the_two_paper_cases(app):
    """Once both paper cases have run, the wear panel shows B-F against B-B (paper Figs. 10-13)."""
    for wavelength, speed in ((11.0, 142.0), (15.6, 198.0)):
        app.param.update(wavelength_cm=wavelength, speed_kmh=speed, n_simulations=1, wear_factor=1000.0)
        asyncio.run(app.run_wear())
        assert app.error == ""
    assert len(app.case_growth) == 2
    assert "B-F against B-B" in app._wear_growth.object and "mean wear per passage B-F / B-B" in app._wear_growth.object


def test_wear_run_refuses_a_non_periodic_roughness(app):
    app.wavelength_cm = 13.7
    assert asyncio.run(app.run_wear()) == [] and "cannot be made periodic" in app.error
