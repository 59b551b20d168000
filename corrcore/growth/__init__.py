"""Linear (frequency-domain) corrugation growth on the coupled wheelset-track-contact model.

    from corrcore.growth import GrowthModel
    model = GrowthModel(n_bays=11)                      # the time simulation's matrices and defaults
    result = model.map(speeds_m_s, wavelengths_m)       # GrowthResult: growth rate per passage, ...

Modules: moving_track (moving-contact receptance of the cyclic track, Hill form over the
sleeper-passing sidebands), wheel (Eulerian wheelset receptance at the contacts), contact_linear
(Hertz + FASTSIM Jacobian, linearised Archard wear of the patch), model (the Hill system and the
map), results (GrowthResult). Method and validation: docs/growth.md.
"""

from corrcore.growth.model import DEFAULT_BAND, DEFAULT_SIDEBANDS, GrowthModel
from corrcore.growth.results import GrowthResult

__all__ = ["DEFAULT_BAND", "DEFAULT_SIDEBANDS", "GrowthModel", "GrowthResult"]
