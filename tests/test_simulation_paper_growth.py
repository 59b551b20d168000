"""The paper's Figs. 12-13 with the default model: B-F grows, deeper at the troughs; B-B is neutral.

100,000 passages as 20 simulations x 5000 (the wear of one simulation is linear in the small profile
change: 20 x 5000 ends within 0.015 um of 100 x 1000 for B-F, docs/simulation.md). The thresholds are
the issue's; the measured figures (docs/simulation.md) are +3.27 % and troughs / crests 1.88 for B-F,
+0.23 % for B-B.
"""

from __future__ import annotations

import pytest

from corrcore.simulation.evolution import evolve
from corrcore.simulation.paper_cases import CASES, case_inputs, growth_figures

pytestmark = pytest.mark.slow


def _growth(name, model):
    params, profile = case_inputs(name)
    ev = evolve(params, profile, 20, 5000.0, wheelset_model=model, keep_history=False)
    return growth_figures(ev.x, ev.profile_initial[0], ev.profile_final[0], CASES[name]["wavelength_m"])


def test_BF_roughness_grows_and_wears_deeper_at_the_troughs(paper_model):
    g = _growth("simulation_1", paper_model)
    assert g["roughness_1x_change_percent"] >= 1.0          # issue: grows by at least 1 %
    assert g["troughs_over_crests"] >= 1.3                  # issue: troughs >= 1.3 x crests


def test_BB_roughness_is_almost_unchanged(paper_model):
    g = _growth("simulation_2", paper_model)
    assert abs(g["roughness_1x_change_percent"]) <= 1.0     # issue: changes by at most 1 %
