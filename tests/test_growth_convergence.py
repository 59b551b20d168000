"""The default ring of the growth map is long enough: against much longer rings the map changes by
about 2 % of its largest |growth| (docs/growth.md, "Track length"), and short rings do not."""

from __future__ import annotations

import functools

import numpy as np

from corrcore.growth import GrowthModel
from corrcore.growth.model import DEFAULT_BAYS

SPEEDS = np.array([100.0, 140.0, 180.0, 220.0, 250.0]) / 3.6
LAMS = np.linspace(0.04, 0.2, 41)


@functools.cache
def growth(bays):
    from corrcore.simulation.parameters import SimulationParameters
    from corrcore.wheelset import load_model
    m = GrowthModel(SimulationParameters(), bays, wheelset_model=load_model("paper"))
    return m.map(SPEEDS, LAMS).growth_rate_per_passage


def change(bays, ref=88):
    a, b = growth(bays), growth(ref)
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_default_ring_is_converged():
    # measured 1.4 % (33 bays against 88); 66 bays against 88: 0.2 %
    assert change(DEFAULT_BAYS) < 0.025
    assert change(66) < 0.5 * change(DEFAULT_BAYS)


def test_short_rings_are_not():
    # the paper's 11 bays are 14 % off the long ring (measured); the model is still exact for them,
    # they are the time simulation's track
    assert change(11) > 4 * change(DEFAULT_BAYS)
