"""Tier 3: invariants of the rotating model (paper eqs. 4, 39, 40, 42) and the stress stiffening."""

from __future__ import annotations

import numpy as np
import pytest

from corrcore.wheelset.campbell import campbell
from corrcore.wheelset.receptance import modal_response, receptance
from corrcore.wheelset.spectrum import block_kind


def _state(system, spin, form):
    d, k = system.eulerian(spin) if form == "eulerian" else system.lagrangian(spin)
    n = system.size
    return np.block([[np.zeros((n, n)), np.eye(n)], [-k, -d]])


def test_matrix_symmetries(paper_model):
    s = paper_model.system()
    scale = np.max(np.abs(s.G))
    assert np.max(np.abs(s.G + s.G.T)) <= 1e-12 * scale      # Gt antisymmetric (docs/theory.md, section 4)
    assert np.max(np.abs(s.J + s.J.T)) <= 1e-12 * scale      # Jt antisymmetric
    assert np.max(np.abs(s.C - s.C.T)) <= 1e-12 * np.max(np.abs(s.C))   # Ct symmetric
    assert np.max(np.abs(s.E - s.E.T)) <= 1e-12
    assert np.max(np.abs(s.K_sigma - s.K_sigma.T)) <= 1e-12 * np.max(np.abs(s.K_sigma))


def test_G_plus_J_is_n_times_the_quarter_turn(paper_model):
    # B' B^T = Omega (Gt + Jt) (paper eq. 30) rotates each c/s pair at n Omega: Gt + Jt = -n [[0, I], [-I, 0]]
    s = paper_model.system()
    for b, (i, j) in enumerate(s.blocks):
        n, m = block_kind(s, b)
        if n == 0:
            continue
        eye = np.eye(m)
        expected = -n * np.block([[0 * eye, eye], [-eye, 0 * eye]])
        np.testing.assert_allclose((s.G + s.J)[i:j, i:j], expected, atol=1e-9)


def test_G_and_J_against_direct_volume_quadrature(disc_model):
    # Independent of the harmonic forms: Gt = int rho D[Phi]^T Phi dV with D[Phi] = dPhi/dphi at
    # fixed Cartesian components (finite difference), Jt = int rho Phi^T J Phi dV, quadrature over
    # the FE Gauss points (r, y) times a uniform phi rule (exact for these trigonometric polynomials).
    m = disc_model
    from corrcore.wheelset.elements import ElementQuadrature
    quad = ElementQuadrature(*m.mesh.element_bounds())
    r = quad.r.ravel()
    y0, y1 = m.mesh.element_bounds()[2:]
    from corrcore.wheelset.elements import gauss_points_3x3
    eta = gauss_points_3x3()[1]
    y = (y0[:, None] + 0.5 * (eta[None] + 1) * (y1 - y0)[:, None]).ravel()
    w = quad.dv.ravel() * m.geometry.material.density
    n_phi, delta = 16, 1e-6
    s = m.system()
    g = np.zeros_like(s.G)
    j = np.zeros_like(s.J)
    jmat = np.array([[0, 0, 1], [0, 0, 0], [-1, 0, 0.0]])
    for phi in 2 * np.pi * np.arange(n_phi) / n_phi:
        p0 = m.Phi(r, y, phi)                          # (P, 3, N)
        dp = (m.Phi(r, y, phi + delta) - m.Phi(r, y, phi - delta)) / (2 * delta)
        wt = w * 2 * np.pi / n_phi
        g += np.einsum("p,pia,pib->ab", wt, dp, p0)
        j += np.einsum("p,pia,ij,pjb->ab", wt, p0, jmat, p0)
    np.testing.assert_allclose(g, s.G, atol=1e-6)     # tolerance: finite difference in phi
    np.testing.assert_allclose(j, s.J, atol=1e-9)


@pytest.mark.parametrize("spin", [40.0, 110.0])
def test_eulerian_equals_lagrangian_shifted_by_n_omega(paper_model, spin):
    # Fixed-frame frequencies = rotating-frame ones +- n Omega (docs/theory.md, section 4), to solver precision.
    s = paper_model.system(damping_ratio=0.0)
    for b, (i, j) in enumerate(s.blocks):
        n, _ = block_kind(s, b)
        sub = s.select(np.isin(np.arange(s.size), np.arange(i, j)))
        eul = np.sort(np.linalg.eigvals(_state(sub, spin, "eulerian")).imag)
        lag = np.linalg.eigvals(_state(sub, spin, "lagrangian")).imag
        shifted = np.sort(np.concatenate([lag + n * spin, lag - n * spin])) if n else np.sort(lag)
        if n:  # each Lagrangian root appears exactly once in the fixed frame, shifted by +n or -n Omega:
            # a one-to-one matching (both directions), each pair within solver precision
            from scipy.optimize import linear_sum_assignment
            cost = np.minimum(np.abs(eul[:, None] - (lag[None, :] + n * spin)),
                              np.abs(eul[:, None] - (lag[None, :] - n * spin)))
            rows, cols = linear_sum_assignment(cost)
            assert len(rows) == len(eul) == len(lag), f"harmonic {n}"
            assert np.max(cost[rows, cols]) < 1e-6 * max(1.0, np.max(np.abs(eul))), f"harmonic {n}"
        else:
            np.testing.assert_allclose(eul, shifted, atol=1e-6 * np.max(np.abs(eul)))


def test_thin_disc_out_of_plane_modes_split_by_two_n_omega(disc_model):
    # Pure out-of-plane fields: Jt vanishes on them, so forward - backward = 2 n Omega in the
    # fixed frame (docs/theory.md, section 4). Tolerance 0.5 %: the n = 2 mode has a small in-plane part.
    spin = 30.0
    c = campbell(disc_model, [0.0, spin])
    fwd = next(b for b in c.branches if b.harmonic == 2 and b.direction == "forward" and not b.rigid)
    bwd = next(b for b in c.branches if b.harmonic == 2 and b.direction == "backward" and not b.rigid)
    split = 2 * np.pi * (fwd.frequency_hz[1] - bwd.frequency_hz[1])
    assert split == pytest.approx(2 * 2 * spin, rel=5e-3)


def _inertia(model):
    rho = model.geometry.material.density
    from corrcore.wheelset.elements import ElementQuadrature
    q = ElementQuadrature(*model.mesh.element_bounds())
    y0, y1 = model.mesh.element_bounds()[2:]
    from corrcore.wheelset.elements import gauss_points_3x3
    eta = gauss_points_3x3()[1]
    y = y0[:, None] + 0.5 * (eta[None] + 1) * (y1 - y0)[:, None]
    dv = 2 * np.pi * q.dv * rho
    mass = dv.sum()
    y_cm = (dv * y).sum() / mass
    ip = (dv * q.r ** 2).sum()
    it = (dv * ((y - y_cm) ** 2 + 0.5 * q.r ** 2)).sum()
    return mass, ip, it


@pytest.mark.parametrize("which", ["shaft_model", "paper_model"])
def test_nutation_and_no_instability_with_stress_stiffening(which, request):
    model = request.getfixturevalue(which)
    _, ip, it = _inertia(model)
    spin = 80.0
    c = campbell(model, [0.0, spin / 2, spin])
    rigid1 = [b for b in c.branches if b.rigid and b.harmonic == 1]
    assert len(rigid1) == 4
    nut = [b for b in rigid1 if b.frequency_hz[-1] > 1e-3]
    # exactly one non-zero rigid root: the forward nutation at Omega Ip / It (within 1 %);
    # the other three (translation forward/backward, tilt precession) stay at zero frequency
    assert len(nut) == 1 and nut[0].direction == "forward"
    assert 2 * np.pi * nut[0].frequency_hz[-1] == pytest.approx(spin * ip / it, rel=1e-2)
    for b in rigid1:
        if b is not nut[0]:
            assert b.frequency_hz[-1] < 1e-4
    s = model.system(damping_ratio=0.0)
    lam = np.linalg.eigvals(_state(s, 120.0, "eulerian"))
    assert np.max(lam.real) < 1e-6 * np.max(np.abs(lam))    # no eigenvalue with Re > 0


def test_paper_form_gives_the_false_tilt_instability(shaft_model):
    # Without the prestress, spin softening destabilises the free shaft's tilt (docs/theory.md, section 4):
    # a root with growth rate ~0.09 Omega appears. It is the reason the stiffened form is the default.
    c = campbell(shaft_model, [0.0, 100.0], stress_stiffening=False)
    growth = max(b.growth_rate[-1] for b in c.branches if b.rigid)
    assert growth > 0.05 * 100.0


def test_slender_shaft_bending_has_no_spin_squared_drift(shaft_model):
    # The mean of the forward and backward bending frequencies stays put (gyroscopic splitting
    # only): drift below 0.1 % at Omega = 300 rad/s; the paper's form drifts.
    spin = 300.0
    for stiff, limit in ((True, 1e-3), (False, None)):
        c = campbell(shaft_model, [0.0, spin], stress_stiffening=stiff)
        f = [b for b in c.branches if b.harmonic == 1 and not b.rigid][:2]
        mean = 0.5 * (f[0].frequency_hz[1] + f[1].frequency_hz[1])
        drift = abs(mean / f[0].frequency_hz[0] - 1)
        if limit:
            assert drift < limit
        else:
            assert drift > 1e-5  # the unstiffened form shows a spin-squared shift


def test_receptance_block_solves_match_a_dense_solve_of_eq_42(paper_model):
    spin = 100 / 3.6 / 0.5
    s = paper_model.system()
    f = np.array([55.0, 150.0, 362.0])
    omega = 2 * np.pi * f
    phi = paper_model.contact_Phi()[-1]
    d, k = s.eulerian(spin)
    direct = np.array([phi[0] @ np.linalg.solve(-w ** 2 * np.eye(s.size) + 1j * w * d + k, phi[2])
                       for w in omega])
    q = modal_response(s, spin, omega, phi[2])
    np.testing.assert_allclose(q @ phi[0], direct, rtol=1e-9)
    res = receptance(paper_model, spin, f)
    np.testing.assert_allclose(res.H["Hxz"], direct, rtol=1e-9)


def test_cross_receptance_vanishes_at_rest_and_appears_when_spinning(paper_model):
    f = np.linspace(20, 450, 400)
    rest = receptance(paper_model, 0.0, f)
    moving = receptance(paper_model, 100 / 3.6 / 0.5, f)
    # Fig. 4: Hxz = 0 by symmetry at Omega = 0; non-zero when spinning
    assert np.max(np.abs(rest.H["Hxz"])) < 1e-12 * np.max(np.abs(rest.H["Hzz"]))
    assert np.max(np.abs(moving.H["Hxz"])) > 1e-3 * np.max(np.abs(moving.H["Hzz"]))


def test_receptance_at_rest_is_the_modal_sum(paper_model):
    # One-DOF oscillators summed: H = sum phi_k^2 / (w_k^2 - w^2 + 2 i zeta w_k w), rigid modes 1/(-w^2)
    zeta = 0.02
    f = np.array([40.0, 100.0, 300.0, 383.0])
    w = 2 * np.pi * f
    phi = paper_model.contact_Phi()[-1][2]
    wk = paper_model.coords.omega
    zk = np.where(paper_model.coords.rigid, 0.0, zeta)
    expected = (phi[None] ** 2 / (wk[None] ** 2 - w[:, None] ** 2 + 2j * zk * wk[None] * w[:, None])).sum(1)
    res = receptance(paper_model, 0.0, f, pairs=("zz",), damping_ratio=zeta)
    np.testing.assert_allclose(res.H["Hzz"], expected, rtol=1e-10)
