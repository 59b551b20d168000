"""Tier 2: the `paper` wheelset against the paper's Table 3 and Campbell crossings (Fig. 5)."""

from __future__ import annotations

import numpy as np
import pytest

from corrcore.wheelset.calibration import CROSSINGS, TABLE3_HZ, modal_targets
from corrcore.wheelset.campbell import campbell
from corrcore.wheelset.presets import paper_calibration


@pytest.fixture(scope="module")
def targets(paper_model):
    return modal_targets(paper_model)


@pytest.mark.parametrize("mode", list(TABLE3_HZ))
def test_table3_frequency_within_2_percent(targets, mode):
    assert targets[mode] == pytest.approx(TABLE3_HZ[mode], rel=0.02)   # calibration target: within 2 %


@pytest.mark.parametrize("key", list(CROSSINGS))
def test_crossings_within_10_kmh_and_1p5_percent(targets, key):
    v, f = CROSSINGS[key]
    assert abs(targets[key][0] - v) <= 10.0            # calibration target: within 10 km/h
    assert targets[key][1] == pytest.approx(f, rel=0.015)  # and 1.5 % in frequency


def test_stored_calibration_record_matches_the_model(targets):
    rec = paper_calibration()
    for mode, row in rec["table3"].items():
        assert targets[mode] == pytest.approx(row["model_hz"], rel=1e-6)


def test_campbell_directions_and_crossings(paper_model):
    speeds = np.linspace(0, 250, 126) / 3.6 / 0.5
    c = campbell(paper_model, speeds, f_max_hz=450.0)
    for b in c.branches:
        if b.rigid:
            continue
        rise = b.frequency_hz[-1] - b.frequency_hz[0]
        if b.direction == "forward":
            assert rise > 0                      # paper: forward frequencies rise with speed
        elif b.direction == "backward":
            assert rise < 0                      # backward frequencies fall
    names = {frozenset(x.branches): x for x in c.crossings}
    bf = [x for k, x in names.items() if any("third bending (forward)" in s for s in k)
          and any("two nodal diameters" in s and "backward" in s for s in k)]
    bb = [x for k, x in names.items() if any("third bending (backward)" in s for s in k)
          and any("two nodal diameters" in s and "backward" in s for s in k)]
    assert bf and bb
    assert min(abs(x.speed_kmh - 142) for x in bf) <= 10
    assert min(abs(x.speed_kmh - 198) for x in bb) <= 10


def test_names_follow_table3(paper_model):
    names = {str(n) for n in paper_model.coords.name}
    for expected in ("first torsional", "first bending", "second bending", "third bending",
                     "first umbrella", "second umbrella"):
        assert expected in names


def test_cross_receptance_at_100_kmh_shows_the_ten_peaks_of_fig4(paper_model):
    # Paper Fig. 4 (Hxz at 100 km/h): 1 torsion; 2/3 first bending B/F; 4/5 second bending B/F;
    # 6 umbrella; 7/8 third bending B/F; 9/10 wheel modes B/F. With light damping (0.2 %, so that
    # the peaks 7-9 within 14 Hz stay apart) exactly these ten, each at its Campbell frequency.
    from scipy.signal import find_peaks

    from corrcore.wheelset.receptance import receptance
    spin = 100 / 3.6 / 0.5
    f = np.linspace(40, 420, 20000)
    h = np.abs(receptance(paper_model, spin, f, pairs=("xz",), damping_ratio=0.002).H["Hxz"])
    peaks, _ = find_peaks(np.log(h), prominence=0.1)
    c = campbell(paper_model, [0.0, spin], f_max_hz=420.0)
    expected = {}
    for b in c.branches:
        if not b.rigid and b.frequency_hz[1] < 420:
            expected.setdefault(round(b.frequency_hz[1], 1), b.label)  # the two wheel patterns coincide
    assert len(peaks) == 10 == len(expected)
    np.testing.assert_allclose(f[peaks], sorted(expected), rtol=2e-3)   # 0.2 %: peak vs undamped root
