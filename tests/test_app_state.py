"""The app's state driven as a user would, in Python: set parameters of ExplorerState, assert on its results.

No browser and no server here (tests/test_app_browser.py drives the served page). Only public parameters
and methods: inputs are set, results (``campbell``, ``receptance_now``, ``track_curves``, ``scene``,
``error``, the runs' parameters ...) are read. The last section checks that the view
(CorrugationExplorer) shows what the state holds. Reference values come from the solver itself or
from the paper (Fig. 5 crossings: B-F 142 km/h / 360.8 Hz, B-B 198 km/h / 352.5 Hz; the paper preset
matches them within 1.5 km/h and 1 Hz, see the wheelset tests).
"""

from __future__ import annotations

import asyncio
import json
import queue
import subprocess
import sys
import threading

import numpy as np
import pytest

from corrcore_app import compute as C
from corrcore_app.engine import ManualEngine, ThreadEngine
from corrcore_app.inputs import CASES, STUDY_FACTORS
from corrcore_app.state import ExplorerState


@pytest.fixture()
def state(paper_model):
    return ExplorerState().initialise()


def test_import_is_light():
    """Importing the app package runs nothing heavy and pulls no HoloViz or viser module; the state, its
    runs and its engine import no Panel or Bokeh either."""
    code = ("import sys, corrcore_app, corrcore_app.compute; "
            "print(sorted(m for m in ('panel', 'bokeh', 'holoviews', 'viser') if m in sys.modules)); "
            "import corrcore_app.state, corrcore_app.runs, corrcore_app.engine, corrcore_app.inputs; "
            "print(sorted(m for m in ('panel', 'bokeh', 'holoviews', 'viser') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["[]", "[]"]


def test_first_results(state):
    lines = C.campbell_lines(state.campbell)
    assert len(state.branch_labels) == len(state.campbell.branches) >= 15
    assert set(lines["direction"]) == {"forward", "backward", "single"}
    assert len(state.receptance_now["f"]) == len(C.RECEPTANCE_FREQS_HZ)
    assert len(state.track_curves["midspan"]) == len(C.TRACK_FREQS_HZ)
    assert state.error == "" and not state.busy and state.computing == []
    assert state.model_key == "paper" and "crossings: B-F" in state.status
    # the paper's crossings, marked and named (tolerance: 1.5 km/h, 1 Hz, see module docstring)
    cross = C.crossing_points(state.campbell)
    for name, v, f in (("B-F", 142.0, 360.8), ("B-B", 198.0, 352.5)):
        i = cross["name"].index(name)
        assert abs(cross["speed_kmh"][i] - v) < 1.5 and abs(cross["frequency_hz"][i] - f) < 1.0


def test_nothing_is_computed_before_initialise(paper_model):
    fresh = ExplorerState(speed_kmh=142.0)
    fresh.geometry = "thin-disc"
    assert fresh.campbell is None and fresh.receptance_now is None and fresh.track_curves is None
    fresh.initialise()
    assert fresh.model_key == "thin-disc" and fresh.receptance_inputs["speed_kmh"] == 142.0


def test_speed_recomputes_the_receptance_only(state):
    diagram, rest = state.campbell, state.receptance_rest
    before = np.array(state.receptance_now["xz"])
    state.speed_kmh = 198.0
    assert state.campbell is diagram and state.receptance_rest is rest
    assert not np.allclose(before, state.receptance_now["xz"], rtol=1e-3, atol=0)
    assert state.receptance_inputs["speed_kmh"] == 198.0
    assert state.excitation_hz == pytest.approx(198.0 / 3.6 / 0.11)       # f = V / lambda


def test_hxz_vanishes_at_rest_and_not_when_spinning(state):
    rest, now = state.receptance_rest, state.receptance_now
    assert np.max(rest["xz"]) < 1e-6 * np.max(rest["zz"])      # zero by symmetry (paper Fig. 4)
    assert np.max(now["xz"]) > 1e-3 * np.max(now["zz"])


def test_damping_recomputes_both_receptances(state):
    rest = state.receptance_rest
    state.damping_percent = 1.0
    assert state.receptance_rest is not rest and state.receptance_inputs["damping_percent"] == 1.0
    resonant = rest["f"] > 100.0                             # above the rigid-body quasi-static part
    assert np.max(state.receptance_rest["zz"][resonant]) < np.max(rest["zz"][resonant])   # lower peaks


def test_excitation_line_follows_the_wavelength(state):
    state.wavelength_cm = 15.6
    x, y = state.excitation["x"], state.excitation["y"]
    assert y[-1] == pytest.approx(x[-1] / 3.6 / 0.156)
    assert state.n_bays == 13                      # 13 x 0.6 m = 50 x 0.156 m (paper section 4)


def test_paper_case_presets(state):
    for name, bays in zip(CASES, (11, 13)):
        state.choose_case(name)
        assert (state.wavelength_cm, state.speed_kmh) == CASES[name]
        assert state.n_bays == bays and state.paper_case() == name
    state.speed_kmh = 150.0
    assert state.paper_case() is None


def test_every_wavelength_works_and_the_wear_run_snaps_to_a_periodic_one(state):
    """Every position of the wavelength slider (2 - 30 cm, 1 mm steps) is accepted: the plots take it as
    it is; the wear run takes the nearest wavelength that its cyclic track (at most MAX_BAYS bays) holds a
    whole number of times, and says so."""
    state.wavelength_cm = 13.7                    # needs 137 bays of 0.6 m
    assert state.error == "" and state.excitation_hz == pytest.approx(state.speed_kmh / 3.6 / 0.137)
    assert state.wear_wavelength_cm != 13.7 and abs(state.wear_wavelength_cm - 13.7) <= 0.3
    n, k = C.periodic_bays(state.wear_wavelength_cm, 0.6)
    assert state.n_bays == n <= C.MAX_BAYS and "takes" in state.wear_wavelength_note()
    assert state.wear_inputs().wavelength_m == pytest.approx(state.wear_wavelength_cm / 100)
    state.wavelength_cm = 12.0                    # periodic: taken as it is
    assert state.wear_wavelength_cm == 12.0 and state.wear_wavelength_note() == ""
    for mm in range(20, 301):
        wavelength_cm, bays = C.nearest_periodic(mm / 10, 0.6)
        n, k = C.periodic_bays(wavelength_cm, 0.6)
        assert bays == n <= C.MAX_BAYS and abs(n * 0.6 - k * wavelength_cm / 100) < 1e-9
        # measured on this grid: at most 0.5 cm away (at 24.5 cm) and 3.2 % (3.1 -> 3.2 cm)
        assert abs(wavelength_cm - mm / 10) <= 0.5 + 1e-9 and abs(wavelength_cm / (mm / 10) - 1) <= 0.033


def test_track_slider_updates_the_track_receptance(state):
    before = np.array(state.track_curves["midspan"])
    state.pad_stiffness_MN_m = 1000.0
    assert state.track_shown.pad_stiffness_MN_m == 1000.0
    after = np.array(state.track_curves["midspan"])
    assert not np.allclose(before, after, rtol=1e-3, atol=0)
    # a stiffer pad couples the rail more tightly: the low-frequency receptance drops
    assert after[0] < before[0]


def test_model_kind_and_stiffening_switch(state):
    state.model_kind = "flexible non-rotating"
    flat = [np.ptp(b.frequency_hz) for b in state.campbell.branches if not b.rigid]
    assert max(flat) < 1e-6
    assert np.max(state.receptance_now["xz"]) < 1e-6 * np.max(state.receptance_now["zz"])
    state.model_kind = "rotating flexible"
    stiffened = state.campbell
    state.stress_stiffening = False
    assert state.campbell is not stiffened and not state.campbell.stress_stiffening


def test_geometry_choice_and_upload(state):
    state.geometry = "thin-disc"
    assert state.error == "" and any("two nodal diameters" in lb for lb in state.branch_labels)
    state.upload(json.dumps({"rectangles": []}).encode())
    assert "rectangles" in state.error and state.geometry == "thin-disc"
    shaft = {"material": {"youngs_modulus": 2.1e11, "poisson_ratio": 0.3, "density": 7850},
             "rectangles": [{"y_min": -0.5, "y_max": 0.5, "r_min": 0.0, "r_max": 0.05}]}
    state.upload(json.dumps(shaft).encode())
    assert state.error == "" and state.geometry == "uploaded" and state.model_key == C.geometry_key("uploaded", shaft)


def test_failed_computation_keeps_the_last_good_result(state, monkeypatch):
    diagram = state.campbell

    def broken(*args, **kwargs):
        raise RuntimeError("solver blew up")
    monkeypatch.setattr(C, "campbell_diagram", broken)
    state.stress_stiffening = False
    assert "solver blew up" in state.error and state.campbell is diagram
    assert state.stress_stiffening is True                  # the input is back on what is shown


def test_mode_choices_are_ordered_by_harmonic_and_frequency_with_n_in_each_name(state):
    for geometry in ("paper", "thin-disc"):
        state.geometry = geometry
        choices = state.param.mode.objects
        index = [state.mode_names.index(c) for c in choices]
        keys = [(state.campbell.branches[i].harmonic, round(float(state.campbell.branches[i].frequency_hz[0]), 6))
                for i in index]
        assert keys == sorted(keys) and all(c.startswith(f"n={k[0]}: ") for c, k in zip(choices, keys))
        assert not any(state.campbell.branches[i].rigid for i in index)


def test_selecting_a_campbell_branch_selects_its_mode(state):
    index = next(i for i, b in enumerate(state.campbell.branches) if b.harmonic == 1 and not b.rigid)
    state.select_branch(index)
    assert state.mode == state.mode_names[index] and state.mode_index() == index


def test_scene_shows_waves_running_in_opposite_directions(state):
    state.speed_kmh = 100.0
    assert state.scene is None                              # no 3D view asked for: nothing computed
    state.show_3d = True
    state.mode = next(lb for lb, b in zip(state.mode_names, state.campbell.branches) if b.harmonic == 2)
    back, fwd = state.scene.views
    assert back.sign == -1 and fwd.sign == 1 and back.omega < 0 < fwd.omega
    assert abs(fwd.omega) > abs(back.omega)       # forward above backward in the fixed frame
    assert state.scene.spin == pytest.approx(100 / 3.6 / 0.5)
    assert state.scene_mesh.key == "paper" and state.scene_mesh.vertices.shape[1] == 3
    state.both_waves = False
    assert len(state.scene.views) == 1 and state.scene_spec().caption == state.scene.caption


# -- where the work runs ---------------------------------------------------------------------------

def test_slider_moves_only_schedule_work_and_the_newest_wins(paper_model, monkeypatch):
    """Four speed moves while the engine is held: nothing is computed by the setter, the cheap
    excitation follows at once, and only the first and the newest receptance are computed (the
    first's result is dropped, being stale)."""
    engine = ManualEngine()
    state = ExplorerState(engine=engine).initialise()
    assert state.campbell is None and state.busy and set(state.computing) == {"wheelset", "track"}
    engine.run_pending()
    assert state.campbell is not None and not state.busy
    calls = []
    real = C.wheel_receptance
    monkeypatch.setattr(C, "wheel_receptance", lambda key, speed, *a: calls.append(speed) or real(key, speed, *a))
    for speed in (120.0, 130.0, 140.0, 150.0):
        state.speed_kmh = speed
    assert calls == [] and state.computing == ["receptance"]
    assert state.excitation_hz == pytest.approx(150.0 / 3.6 / 0.11)
    engine.run_pending()
    assert calls == [120.0, 150.0] and state.receptance_inputs["speed_kmh"] == 150.0 and not state.busy


def test_a_geometry_switch_while_another_is_pending_is_not_overwritten(paper_model):
    """Ring asked for (pending), then the shown paper again: the ring result must not replace the paper."""
    engine = ManualEngine()
    state = ExplorerState(engine=engine).initialise()
    engine.run_pending()
    state.geometry = "ring"
    state.geometry = "paper"
    assert state.computing == []
    engine.run_pending()
    assert state.model_key == "paper" and state.geometry == "paper" and state.error == ""


def test_a_thread_engine_computes_off_the_callers_thread(paper_model, monkeypatch):
    """With a ThreadEngine (the served page's) the computations run on worker threads, and results are
    applied only where the engine delivers them (here: this thread, draining the queue)."""
    delivered: queue.Queue = queue.Queue()
    engine = ThreadEngine(delivered.put, {"wheelset": "wheelset"})
    threads = set()
    real = C.campbell_diagram
    monkeypatch.setattr(C, "campbell_diagram", lambda *a: threads.add(threading.current_thread().name) or real(*a))
    try:
        state = ExplorerState(engine=engine).initialise()
        assert state.campbell is None
        while state.campbell is None or state.track_curves is None:
            delivered.get(timeout=120)()
        assert threads and threading.current_thread().name not in threads
        assert all(name.startswith("corrcore-session-wheelset") for name in threads)   # its lane
    finally:
        engine.close()


# -- runs ----------------------------------------------------------------------------------------

def test_study_runs_in_the_background_with_progress_and_cache(state):
    results = asyncio.run(state.run_study())
    assert len(results) == len(state.study.results) == len(STUDY_FACTORS) == 7
    assert state.study.progress == 1.0 and not state.study.running and "Done: 7 track models" in state.study.status
    values = [r["value"] for r in results]
    assert values == sorted(values)
    cached = state.study.runner.cached((state.track_inputs(), state.study_parameter, STUDY_FACTORS))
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


def test_wear_run_in_the_background(state):
    """A short wear run (1 simulation x 1000 passages, B-F case) through the app's runner: forces of
    the flexible and the rigid wheelset, wear after one passage, the profile after the passages.
    Paper Figs. 8/9: the rotating flexible wheelset gives higher longitudinal forces than the rigid one."""
    state.param.update(wavelength_cm=11.0, speed_kmh=142.0, n_simulations=1, wear_factor=1000.0)
    results = asyncio.run(state.run_wear())
    wear = state.wear
    assert [kind for kind, _ in results] == ["forces", "rigid", "passage", "profile"]
    assert state.error == "" and wear.progress == 1.0 and "Done" in wear.status and not wear.running
    flexible, rigid = (np.ptp(forces["longitudinal"]) for forces in (wear.forces, wear.rigid))
    assert flexible > rigid > 0
    assert np.mean(wear.forces["vertical"]) == pytest.approx(100e3, rel=0.05)     # N per wheel
    assert np.max(wear.passage["wear"]) > 0 and len(wear.profiles) == 1
    cached = wear.runner.cached(state.wear_inputs())
    assert [kind for kind, _ in cached] == [kind for kind, _ in results] and cached is not results
    # the verdict a user needs: the roughness component's change and troughs against crests
    assert "Roughness component at its wavelength: 100.00 ->" in wear.growth_text
    assert "troughs / crests" in wear.growth_text
    assert list(wear.case_growth) == ["B-F: 0.11 m at 142 km/h"]


@pytest.mark.slow
def test_wear_panel_compares_the_two_paper_cases(state):
    """Once both paper cases have run, the wear panel shows B-F against B-B (paper Figs. 10-13)."""
    for name in CASES:
        state.choose_case(name)
        state.param.update(n_simulations=1, wear_factor=1000.0)
        asyncio.run(state.run_wear())
        assert state.error == ""
    assert len(state.wear.case_growth) == 2
    assert "B-F against B-B" in state.wear.growth_text
    assert "mean wear per passage B-F / B-B" in state.wear.growth_text


def test_wear_run_refuses_a_wheelset_at_rest(state):
    state.speed_kmh = 0.0
    assert asyncio.run(state.run_wear()) == [] and "speed = 0 km/h" in state.error
    assert state.wear.progress is None and not state.wear.running


# -- the view shows the state ----------------------------------------------------------------------

def test_the_view_shows_the_state_and_sets_its_inputs(state):
    from corrcore_app.explorer import CorrugationExplorer
    view = CorrugationExplorer(state=state, viewer3d=False)
    lines = view.campbell.lines.data
    assert len(lines["xs"]) == len(state.campbell.branches)
    assert view.receptance.rest.data["zz"] is state.receptance_rest["zz"]
    assert len(view.track.source.data["midspan"]) == len(C.TRACK_FREQS_HZ)
    state.speed_kmh = 173.0
    assert view.campbell.speed.location == 173.0
    assert view.receptance.excitation.location == pytest.approx(173.0 / 3.6 / 0.11)
    assert view.track.excitation.location == pytest.approx(173.0 / 3.6 / 0.11)
    assert np.array_equal(view.receptance.now.data["xz"], state.receptance_now["xz"])
    index = next(i for i, b in enumerate(state.campbell.branches) if b.harmonic == 1 and not b.rigid)
    view.campbell.lines.selected.indices = [index]          # what the TapTool does in the browser
    assert state.mode == state.mode_names[index]
    assert view._study_plot is None and view._wear_plots is None   # the lower cards' figures: built on first use
    asyncio.run(state.run_study())
    assert len(view.study_plot.source.data["xs"]) == 7               # built after the run: it shows the run


def test_the_mode_widget_and_the_scene_agree_after_a_geometry_change(paper_model):
    """The page's Mode selector, the state's mode and the 3D scene show the same mode, at the start and
    after a new geometry (the selector once showed one mode, the scene another)."""
    import panel as pn

    from corrcore_app.explorer import CorrugationExplorer
    engine = ManualEngine()
    view = CorrugationExplorer(state=ExplorerState(engine=engine), viewer3d=True)
    try:
        page = view.page()
        engine.run_pending()
        state = view.state
        select = next(w for w in page.main[0].select(pn.widgets.Select) if w.name.startswith("Mode"))
        first = state.mode
        assert first == C.default_mode(state.campbell, state.param.mode.objects) and select.value == first
        assert first.startswith("n=2: first wheel mode") and first.endswith("(backward)")   # of B-F
        label = lambda: state.branch_labels[state.mode_index()]                              # noqa: E731
        assert state.scene.views[0].label.startswith(label().rsplit(" (", 1)[0])
        assert view.campbell.lines.selected.indices == [state.mode_index()]      # highlighted on the diagram
        state.geometry = "thin-disc"
        engine.run_pending()
        assert state.model_key == "thin-disc" and select.value == state.mode
        assert list(select.values) == state.param.mode.objects and state.scene_mesh.key == "thin-disc"
        assert state.scene.views[0].label.startswith(label().rsplit(" (", 1)[0])
        assert view.campbell.lines.selected.indices == [state.mode_index()]
    finally:
        view.end_session()


def test_the_3d_view_says_it_is_computing_while_a_new_model_builds(paper_model):
    """While a new geometry's model and solid are computed, the 3D view shows the last one (its animation
    holds its frame: tests/test_app_latency.py) and says so, over the solid and in its caption; once the
    new solid is on show, it says nothing more."""
    import time

    import panel as pn

    from corrcore_app.explorer import CorrugationExplorer
    from corrcore_app.status import SCENE_BUSY, SCENE_BUSY_LABEL
    engine = ManualEngine()
    view = CorrugationExplorer(state=ExplorerState(engine=engine), viewer3d=True)
    try:
        page = view.page()
        engine.run_pending()
        state, scene = view.state, view.hub.scene
        caption = next(p for p in page.main[0].select(pn.pane.Markdown) if "corrcore-scene-caption" in p.css_classes)

        def label_is(text):
            deadline = time.monotonic() + 5.0        # the animation thread takes requests up within 0.2 s
            while scene.busy_text != text and time.monotonic() < deadline:
                time.sleep(0.02)
            return scene.busy_text == text
        assert not state.scene_busy and SCENE_BUSY not in caption.object and label_is("")
        state.geometry = "thin-disc"                           # submitted, not yet computed
        assert state.scene_busy and state.scene_mesh.key == "paper" and state.scene is not None
        assert caption.object.startswith(f"**{SCENE_BUSY} ...**") and label_is(SCENE_BUSY_LABEL)
        seen = []
        state.param.watch(lambda e: seen.append((e.new, state.model_key, state.scene_mesh.key)), "scene_busy")
        engine.run_pending()
        assert state.scene_mesh.key == state.model_key == "thin-disc"
        # one change, when the new solid is on show: no "done" between the model's end and the scene's
        assert seen == [(False, "thin-disc", "thin-disc")] and not state.scene_busy
        assert SCENE_BUSY not in caption.object and label_is("")
        state.stress_stiffening = False                         # same solid, new modes: busy while they compute
        assert state.scene_busy and label_is(SCENE_BUSY_LABEL)
        engine.run_pending()
        assert not state.scene_busy and label_is("")
    finally:
        view.end_session()


def test_scene_busy_follows_the_model_and_the_solid():
    from corrcore_app.status import scene_busy
    assert scene_busy(["wheelset"], "paper", "paper")           # new modes of the same solid
    assert scene_busy(["scene"], "thin-disc", "paper")          # the diagram is new, the solid not yet
    assert not scene_busy(["receptance", "scene"], "paper", "paper")    # a speed step: no message
    assert not scene_busy([], "paper", None)                    # no 3D view


def test_the_status_line_says_computing_until_the_results_are_shown():
    """A track change (0.1 - 2 s) and a growth map are named in the status line while they compute, until
    their results are applied; a speed step's receptance (tens of ms) is not (corrcore_app/status.py)."""
    from corrcore_app.status import status_markdown
    engine = ManualEngine()
    state = ExplorerState(engine=engine, show_growth=True).initialise()
    engine.run_pending()
    shown = state.status
    assert status_markdown(state.status, state.computing) == shown and state.computing == []
    state.pad_stiffness_MN_m = 1000.0
    line = status_markdown(state.status, state.computing)
    assert line.startswith("Computing: ") and "track receptance" in line and "growth-rate map" in line
    before = state.track_curves
    engine.run_pending()
    assert state.track_curves is not before and status_markdown(state.status, state.computing) == shown
    state.speed_kmh = 150.0
    assert "receptance" in state.computing and status_markdown(state.status, state.computing) == shown
    engine.run_pending()
