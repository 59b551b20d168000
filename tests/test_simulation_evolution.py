"""The evolution loop: progress, cancel, checkpoint, and the paper's factor check."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))   # test helpers (_simulation_*.py)

import threading

import numpy as np
import pytest
from _simulation_fixtures import small_track  # noqa: E402

from corrcore.errors import InputError
from corrcore.simulation.evolution import EvolutionResult, evolve
from corrcore.simulation.parameters import SimulationParameters
from corrcore.simulation.roughness import sinusoid

PARAMS = SimulationParameters(speed=142 / 3.6, dt=2e-5, lead_in=0.2)


def _profile():
    return sinusoid(1.2, 0.1, 100e-6)


def test_progress_is_called_and_can_cancel(paper_model, tmp_path):
    calls = []

    def progress(k, total, result):
        calls.append((k, total, result.passages))
        return k < 2                                      # stop after the second simulation

    path = tmp_path / "evo.npz"
    r = evolve(PARAMS, _profile(), 5, 100.0, progress=progress, save_path=path, wheelset_model=paper_model,
               track=small_track())
    assert calls == [(1, 5, 100.0), (2, 5, 200.0)]
    assert r.cancelled and r.simulations_done == 2 and r.passages == 200.0
    saved = EvolutionResult.load(path)                    # the checkpoint is an EvolutionResult file
    assert saved.simulations_done == 2 and saved.cancelled and saved.state is not None
    np.testing.assert_array_equal(saved.profile_final, r.profile_final)
    assert saved.history.shape == (2, 2, 1200)


def test_cancel_event_before_start(paper_model):
    ev = threading.Event()
    ev.set()
    r = evolve(PARAMS, _profile(), 3, 10.0, cancel=ev, wheelset_model=paper_model, track=small_track())
    assert r.cancelled and r.simulations_done == 0
    np.testing.assert_array_equal(r.profile_final, r.profile_initial)


def test_two_half_steps_equal_one_full_step(paper_model):
    """Paper section 4: 10 simulations x 100 gave the same profile as 1 x 1000. Here 2 x 500 vs 1 x 1000
    passages: the worn depth agrees within 2 % of its maximum (the wear is linear in this range). A lead-in
    of 8 passages of the 1.2 m ring (0.24 s) lets the start-up transient decay first."""
    kw = dict(wheelset_model=paper_model, track=small_track())
    params = PARAMS.replace(lead_in=8.0)
    a = evolve(params, _profile(), 1, 1000.0, **kw)
    b = evolve(params, _profile(), 2, 500.0, **kw)
    wa = a.profile_initial - a.profile_final
    wb = b.profile_initial - b.profile_final
    assert wa.max() > 0
    assert np.abs(wa - wb).max() < 0.02 * wa.max()


def test_bad_arguments():
    with pytest.raises(InputError, match="simulations"):
        evolve(PARAMS, _profile(), 0, 10.0)
    with pytest.raises(InputError, match="factor"):
        evolve(PARAMS, _profile(), 1, 0.0)
    with pytest.raises(InputError, match="RailProfile"):
        evolve(PARAMS, np.zeros(10), 1, 10.0)


def test_resume_ends_bit_for_bit_where_an_uninterrupted_run_ends(paper_model, tmp_path):
    """Issue: a stopped evolution continues from its checkpoint and ends exactly (bit for bit) where
    an uninterrupted run ends; a checkpoint of other inputs is refused."""
    kw = dict(wheelset_model=paper_model, track=small_track())
    full = evolve(PARAMS, _profile(), 3, 500.0, save_path=tmp_path / "full.npz", **kw)
    path = tmp_path / "part.npz"
    part = evolve(PARAMS, _profile(), 3, 500.0, progress=lambda k, n, r: k < 1, save_path=path, **kw)
    assert part.cancelled and part.simulations_done == 1
    resumed = evolve(PARAMS, _profile(), 3, 500.0, save_path=path, resume=True, **kw)
    assert resumed.simulations_done == 3 and not resumed.cancelled
    np.testing.assert_array_equal(resumed.profile_final, full.profile_final)
    np.testing.assert_array_equal(resumed.history, full.history)
    assert not list(tmp_path.glob("*.tmp*"))                       # no orphan temporary files
    with pytest.raises(InputError, match="the parameters differ"):
        evolve(PARAMS.replace(speed=150 / 3.6), _profile(), 3, 500.0, save_path=path, resume=True, **kw)
    with pytest.raises(InputError, match="--factor = 100 differs"):
        evolve(PARAMS, _profile(), 3, 100.0, save_path=path, resume=True, **kw)


def test_a_factor_that_drives_the_profile_out_of_range_says_so(paper_model):
    with pytest.raises(InputError, match=r"factor = 1e\+07: after simulation \d the profile leaves the model's range"):
        evolve(PARAMS, _profile(), 2, 1e7, wheelset_model=paper_model, track=small_track())
