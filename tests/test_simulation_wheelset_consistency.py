"""One wheelset everywhere: the coupled run's own wheelset matrices against Table 3 and the crossings.

The coupled simulation builds its wheelset with :func:`corrcore.simulation.coupled.wheelset_matrices`
(journal masses, suspension, static load). Here those matrices, free of the track and of the
suspension, are solved directly (a quadratic eigenproblem per speed, no Campbell machinery) and
the modes are identified by their modal coordinates: harmonic n and, for n >= 1, the travelling
direction from w = q_c + i q_s (forward when |q_c + i q_s| > |q_c - i q_s| at the root +i omega).
"""

from __future__ import annotations

import numpy as np
import pytest

from corrcore.simulation.coupled import wheelset_matrices
from corrcore.simulation.parameters import SimulationParameters
from corrcore.wheelset.calibration import CROSSINGS, TABLE3_HZ

R0 = 0.5


def _free_system(model, speed_kmh, **overrides):
    params = SimulationParameters(speed=max(speed_kmh, 1e-3) / 3.6, **overrides)
    return wheelset_matrices(model, params, damped=False, suspension=False)


def _roots(model, speed_kmh, harmonic, **overrides):
    """Fixed-frame frequencies (Hz) and eigenvectors (m, k) of the free coupled wheelset restricted
    to one harmonic (its matrices are block-diagonal by harmonic: checked), and the coordinates."""
    ws = _free_system(model, speed_kmh, **overrides)
    coords = ws.system.coords
    sel = coords.harmonic == harmonic
    for A in (ws.M, ws.K, ws.D):
        assert np.abs(A[np.ix_(sel, ~sel)]).max(initial=0.0) <= 1e-9 * np.abs(A).max()
    M, K, D = (A[np.ix_(sel, sel)] for A in (ws.M, ws.K, ws.D))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ D
    lam, vec = np.linalg.eig(A)
    keep = lam.imag > 2 * np.pi * 1.0            # elastic roots (rigid modes are free: zero)
    return lam[keep].imag / (2 * np.pi), vec[:n, keep], coords.subset(sel)


def _identify(vec, coords):
    """(direction, name) of each eigenvector of one harmonic by its largest modal weight."""
    out = []
    c = np.flatnonzero(coords.family == "c")
    s = np.flatnonzero(coords.family == "s")
    for q in vec.T:
        name = str(coords.name[int(np.argmax(np.abs(q)))])
        if coords.harmonic[0] == 0:
            out.append(("single", name))
            continue
        fwd = np.linalg.norm(q[c] + 1j * q[s])
        bwd = np.linalg.norm(q[c] - 1j * q[s])
        out.append(("forward" if fwd > bwd else "backward", name))
    return out


def _branch(model, speeds, harmonic, direction, name_part, **overrides):
    f = []
    for v in speeds:
        freqs, vec, coords = _roots(model, v, harmonic, **overrides)
        f.append([fr for fr, (d, nm) in zip(freqs, _identify(vec, coords)) if d == direction and name_part in nm])
    return f


def _crossing(speeds, a, b):
    d = np.asarray(a) - np.asarray(b)
    k = np.flatnonzero(d[:-1] * d[1:] <= 0)[0]
    t = d[k] / (d[k] - d[k + 1])
    return speeds[k] + t * (speeds[k + 1] - speeds[k]), b[k] + t * (b[k + 1] - b[k])


def _modes_at_rest(model, **overrides):
    found = {}
    for n in (0, 1, 2):
        freqs, vec, coords = _roots(model, 0.0, n, **overrides)
        for f, (_, name) in zip(freqs, _identify(vec, coords)):
            key = "wheel mode, two nodal diameters" if name.startswith("first wheel mode, two nodal") else name
            found.setdefault(key, []).append(f)
    return found


def test_coupled_wheelset_at_rest_has_table3_within_1_percent(paper_model):
    found = _modes_at_rest(paper_model)
    for key, target in TABLE3_HZ.items():
        assert np.mean(found[key]) == pytest.approx(target, rel=0.01), key      # issue: Table 3 within 1 %


@pytest.fixture(scope="module")
def branches(paper_model):
    speeds = np.arange(120.0, 221.0, 1.0)                            # km/h
    wheel = _branch(paper_model, speeds, 2, "backward", "first wheel mode, two nodal diameters")
    fwd = _branch(paper_model, speeds, 1, "forward", "third bending")
    bwd = _branch(paper_model, speeds, 1, "backward", "third bending")
    wheel_mean = np.array([np.mean(w) for w in wheel])     # symmetric / antisymmetric wheel patterns
    return speeds, wheel_mean, np.array([f[0] for f in fwd]), np.array([b[0] for b in bwd])


@pytest.mark.parametrize("key, partner", [("B-F", 2), ("B-B", 3)])
def test_coupled_wheelset_has_the_paper_crossings(branches, key, partner):
    """The backward wheel mode crosses the forward (B-F) and the backward (B-B) third bending."""
    speeds, wheel = branches[0], branches[1]
    v, f = _crossing(speeds, wheel, branches[partner])
    v0, f0 = CROSSINGS[key]
    assert abs(v - v0) <= 2.0                   # issue: within 2 km/h of 142 (B-F) / 198 km/h (B-B)
    assert abs(f - f0) <= 0.5                   # and 0.5 Hz of 360.8 / 352.5 Hz


def test_table2_journal_masses_detune_the_wheelset(paper_model):
    """The explicit option: 607 kg per journal moves third bending from 357 to ~312 Hz and first
    bending from 102 to ~85 Hz at rest (docs/simulation.md). Measured 312.2 / 84.8 Hz; tolerance 2 %.
    (The lumped masses mix the bending shapes, so the modes are taken in order within n = 1.)"""
    freqs, _, _ = _roots(paper_model, 0.0, 1, journal_mass="table2")
    bending = np.unique(np.round(np.sort(freqs), 3))
    assert bending[0] == pytest.approx(84.0, rel=0.02)
    assert bending[2] == pytest.approx(313.0, rel=0.02)
    free = _modes_at_rest(paper_model)
    assert np.mean(free["third bending"]) > 350.0 and np.mean(free["first bending"]) > 100.0
