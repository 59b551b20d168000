"""The rigid wheelset's receptance at the contact (model_kind='rigid').

Checks: a free rigid body is a pure inertia, so H_zz(omega) omega^2 is the same at every frequency
(to rounding, 1e-9); far below the first elastic mode (first bending about 100 Hz, Table 3) the flexible
wheelset answers like the rigid one: at 3 Hz the elastic modes add about (3 / 100)^2 of their modal
participation, so within 1 %.
"""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def model():
    from corrcore.wheelset import load_model
    return load_model("paper")


def test_rigid_receptance_is_a_mass_line(model):
    from corrcore.wheelset import receptance
    f = np.array([3.0, 30.0, 300.0])
    h = receptance(model, 0.0, f, pairs=("zz",), model_kind="rigid").H["Hzz"]
    inertance = h * (2 * np.pi * f) ** 2
    assert np.allclose(inertance, inertance[0], rtol=1e-9, atol=0)    # pure inertia: no frequency dependence
    assert inertance[0].real < 0                                      # mass-like: H = -1 / (m omega^2)


def test_rigid_matches_flexible_far_below_the_first_mode(model):
    from corrcore.wheelset import receptance
    f = np.array([3.0])
    rigid = receptance(model, 0.0, f, pairs=("zz",), model_kind="rigid").H["Hzz"]
    flexible = receptance(model, 0.0, f, pairs=("zz",), model_kind="nonrotating").H["Hzz"]
    assert abs(flexible - rigid) / abs(rigid) < 0.01                  # (3 Hz / 100 Hz)^2 scale, see the doc
