"""What a teacher reads off the page: the forward/backward split of the selected pair
(corrcore_app.compute.split_readout) against the thin-disc value 2 n Omega.

References: an out-of-plane field of a thin disc splits exactly +- n Omega in the fixed frame, so the
thin-disc preset's n = 1 and n = 2 pairs split 2 n Omega within 1 % (measured 0.9997: the disc's
finite thickness); a slender shaft's bending pairs split only by the gyroscopic effect of the sections'
rotary inertia (paper eq. 1, Rayleigh beam: Delta omega = 2 k^2 pi^2 Omega / (k^2 pi^2 + lambda^2),
small for a large slenderness lambda): below 5 % of 2 Omega (measured 1 - 2 %).
"""

from __future__ import annotations

import pytest

from corrcore_app import compute as C


def readouts(geometry, speed_kmh=200.0):
    result = C.campbell_diagram(geometry)
    r0 = C.rolling_radius(C.wheelset_model(geometry))
    names = C.mode_names(result)
    out = [C.split_readout(result, names.index(c), speed_kmh, r0) for c in C.mode_choices(result)]
    return [r for r in out if r is not None]


def test_thin_disc_splits_two_n_omega():
    pairs = [r for r in readouts("thin-disc") if r["harmonic"] in (1, 2)]
    assert {r["harmonic"] for r in pairs} == {1, 2}
    for r in pairs:
        assert r["ratio"] == pytest.approx(1.0, abs=0.01)
        assert r["split_hz"] == pytest.approx(r["forward_hz"] - r["backward_hz"])


def test_slender_shaft_splits_little():
    pairs = [r for r in readouts("slender-shaft") if r["harmonic"] == 1]
    assert pairs and all(0 < r["ratio"] < 0.05 for r in pairs)


def test_single_modes_have_no_split_and_say_so():
    result = C.campbell_diagram("paper")
    names = C.mode_names(result)
    single = next(i for i, b in enumerate(result.branches) if b.direction == "single" and not b.rigid)
    assert C.split_readout(result, single, 100.0, 0.46) is None
    assert "does not split" in C.split_text(result, single, 100.0, 0.46)
    pair = names.index(next(c for c in C.mode_choices(result) if c.startswith("n=2")))
    assert "Split of the n = 2 pair" in C.split_text(result, pair, 100.0, 0.46)


def test_the_speed_range_follows_the_geometry(paper_model):
    """The thin disc's critical speed (its n = 2 backward wave stands still in the fixed frame at about
    471 km/h) is inside its speed range; the paper wheelset keeps 0 - 300 km/h."""
    import numpy as np

    from corrcore_app.state import ExplorerState
    state = ExplorerState().initialise()
    assert state.param.speed_kmh.bounds == (0.0, 300.0)
    state.speed_kmh = 250.0
    state.geometry = "thin-disc"
    top = state.param.speed_kmh.bounds[1]
    assert top == C.speed_top_kmh("thin-disc") > 471 and state.campbell.speed_kmh[-1] == pytest.approx(top)
    assert state.excitation["x"][-1] == pytest.approx(top) and state.speed_kmh == 250.0
    back = next(b for b in state.campbell.branches if b.harmonic == 2 and b.direction == "backward")
    f = np.abs(np.asarray(back.frequency_hz))
    v_zero = float(state.campbell.speed_kmh[int(np.argmin(f))])
    assert 440 < v_zero < 500 and f.min() < 5.0   # the diagram's own critical speed, about 471 km/h
    state.speed_kmh = 600.0
    state.geometry = "paper"
    assert state.param.speed_kmh.bounds == (0.0, 300.0) and state.speed_kmh == 300.0
