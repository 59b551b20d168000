"""Rail roughness on the cyclic track: periodicity (paper section 4) and input checks."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from corrcore.errors import InputError
from corrcore.simulation.roughness import MIN_BAYS, RailProfile, check_periodic, from_array, periodic_bays, sinusoid


def test_paper_wavelengths_give_the_paper_bays():
    """Paper section 4: 11 bays of 0.6 m hold 60 x 0.11 m; 13 bays hold 50 x 0.156 m (exact)."""
    assert periodic_bays(0.11) == 11
    assert periodic_bays(0.156) == 13
    assert periodic_bays(0.1) == MIN_BAYS == 8      # the shortest ring allowed (docs/simulation.md, "Ring length")
    assert periodic_bays(0.1, min_bays=2) == 2
    assert check_periodic(0.11, 6.6) == 60
    assert check_periodic(0.156, 7.8) == 50


def test_non_periodic_wavelength_gives_a_clear_error():
    with pytest.raises(InputError, match=r"wavelength = 0.1234.*cannot be made periodic"):
        periodic_bays(0.12345678)
    with pytest.raises(InputError, match=r"not periodic on the cyclic length 6.6 m"):
        sinusoid(6.6, 0.156, 1e-4)


def test_sinusoid_is_periodic_and_exact_at_the_samples():
    """z(x + L) = z(x) (periodic interpolation) and z(x_i) = A sin(2 pi x_i / lambda) to 1e-15 m."""
    p = sinusoid(6.6, 0.11, 100e-6, dx=1e-3)
    assert p.n == 6600
    np.testing.assert_allclose(p.height[0], 100e-6 * np.sin(2 * np.pi * p.x / 0.11), atol=1e-15)
    x = np.linspace(0, 6.6, 777)
    np.testing.assert_allclose(p.at(0, x + 6.6), p.at(0, x), rtol=0, atol=1e-16)
    # linear interpolation between 1 mm samples: error <= A (pi dx / lambda)^2 / 2 = 4e-8 m
    xm = x + 0.37e-3
    assert np.abs(p.at(0, xm) - 100e-6 * np.sin(2 * np.pi * xm / 0.11)).max() < 4.1e-8


def test_measured_array_wraps_and_resamples():
    """A measured array is one period: resampling a periodic signal keeps it (to interpolation error)."""
    L = 1.2
    x = np.arange(240) * L / 240
    h = 5e-5 * np.cos(2 * np.pi * 3 * x / L)
    p = from_array(L, h, dx=1e-3)
    assert p.n == 1200
    np.testing.assert_allclose(p.height[1], 5e-5 * np.cos(2 * np.pi * 3 * p.x / L), atol=5e-5 * (np.pi * 6 / 240) ** 2)
    assert p.at(0, L - 1e-9) == pytest.approx(p.at(0, 0.0), abs=1e-12)


@pytest.mark.parametrize("bad, match", [((np.ones(3),), "shape"), ((np.full((2, 10), 2e-3),), "amplitude"),
                                        ((np.full((2, 10), np.nan),), "finite")])
def test_bad_arrays_are_rejected(bad, match):
    with pytest.raises(InputError, match=match):
        RailProfile(1.2, *bad)


def test_profile_of_another_length_than_the_track_is_refused(paper_model):
    """No silent stretching: a 1.0 m profile on a 1.2 m (2-bay) track is an InputError."""
    sys.path.insert(0, str(Path(__file__).parent))
    from _simulation_fixtures import small_track

    from corrcore.simulation.integrator import build
    from corrcore.simulation.parameters import SimulationParameters
    with pytest.raises(InputError, match=r"profile length = 1 m is not the cyclic track length 1.2 m"):
        build(SimulationParameters(), sinusoid(1.0, 0.1, 1e-5), paper_model, small_track())
    with pytest.raises(InputError, match=r"profile length = 1 m is not a whole number of sleeper bays"):
        build(SimulationParameters(), sinusoid(1.0, 0.1, 1e-5), paper_model)
