"""Tier 1: the Fourier-harmonic FE against closed forms (rods, beams, plates) and mesh convergence."""

from __future__ import annotations

import numpy as np
import pytest

from corrcore.wheelset import Material, Rectangle, SolidGeometry, build_model
from corrcore.wheelset.assembly import HarmonicFE
from corrcore.wheelset.mesh import build_mesh
from corrcore.wheelset.modes import solve_harmonic

STEEL = Material()


def _elastic_hz(model, n, family):
    for hm in model.harmonics:
        if hm.harmonic == n and hm.family == family:
            return hm.frequency_hz[~hm.rigid]
    raise AssertionError(f"no harmonic {n} {family}")


def test_torsion_of_free_cylinder_is_k_c_over_2L(shaft_model):
    # Exact: f_k = k c_t / (2 L), c_t = sqrt(G / rho) (torsion of a circular bar has no dispersion).
    c_t = np.sqrt(STEEL.shear_modulus / STEEL.density)
    f = _elastic_hz(shaft_model, 0, "torsion")[:2]
    exact = np.arange(1, 3) * c_t / (2 * 1.0)
    np.testing.assert_allclose(f, exact, rtol=2e-4)  # tolerance: Q9 in y, h = L/40


def test_extension_of_free_rod_with_love_correction(shaft_model):
    # Love's rod theory: f_k = k c0 / 2L * (1 - (nu k pi r_g / L)^2 / 2), r_g = R / sqrt(2),
    # valid to O((kR/L)^4): 0.05 % for L/R = 20 and k <= 2 (Graff, Wave Motion in Elastic Solids, 2.6).
    c0 = np.sqrt(STEEL.youngs_modulus / STEEL.density)
    k = 1
    love = k * c0 / 2 * (1 - 0.5 * (STEEL.poisson_ratio * k * np.pi * 0.05 / np.sqrt(2)) ** 2)
    assert _elastic_hz(shaft_model, 0, "axial")[0] == pytest.approx(love, rel=5e-4)


def _timoshenko_free_free_hz(length, radius, material, n_el=200, n_modes=3):
    """Independent 1D Timoshenko beam FE (linear elements, reduced-integration shear)."""
    e, g, rho = material.youngs_modulus, material.shear_modulus, material.density
    nu = material.poisson_ratio
    area, inertia = np.pi * radius ** 2, np.pi * radius ** 4 / 4
    kappa = 6 * (1 + nu) / (7 + 6 * nu)          # Cowper's shear coefficient, solid circle
    le = length / n_el
    ndof = 2 * (n_el + 1)
    kk = np.zeros((ndof, ndof))
    mm = np.zeros((ndof, ndof))
    kb = e * inertia / le * np.array([[0, 0, 0, 0], [0, 1, 0, -1], [0, 0, 0, 0], [0, -1, 0, 1]])
    bs = np.array([-1 / le, -0.5, 1 / le, -0.5])  # shear strain w' - theta at mid-element
    ks = kappa * g * area * le * np.outer(bs, bs)
    mw = rho * area * le / 6 * np.array([[2, 1], [1, 2]])
    mt = rho * inertia * le / 6 * np.array([[2, 1], [1, 2]])
    for i in range(n_el):
        d = [2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3]
        kk[np.ix_(d, d)] += kb + ks
        mm[np.ix_(d[0::2], d[0::2])] += mw
        mm[np.ix_(d[1::2], d[1::2])] += mt
    import scipy.linalg
    vals = scipy.linalg.eigh(kk, mm, eigvals_only=True)
    return np.sqrt(np.abs(vals[2:2 + n_modes])) / (2 * np.pi)


def test_bending_of_free_cylinder_matches_timoshenko(shaft_model):
    # 3D elasticity vs Timoshenko beam with Cowper's kappa: within 1 % for L/R = 20, first 3 modes
    # (Hutchinson, J. Appl. Mech. 2001: Timoshenko is within ~1 % of 3D for these slenderness).
    f_beam = _timoshenko_free_free_hz(1.0, 0.05, STEEL)
    f_fe = _elastic_hz(shaft_model, 1, "c")[:3]
    np.testing.assert_allclose(f_fe, f_beam, rtol=1e-2)


@pytest.mark.parametrize("n, lambda2", [(2, 5.358), (0, 9.003)])
def test_thin_disc_modes_match_kirchhoff_plate(disc_model, n, lambda2):
    # Free circular Kirchhoff plate, nu = 0.3: lambda^2 = 5.358 (n = 2, no nodal circle) and
    # 9.003 (n = 0, one nodal circle) (Itao & Crandall 1979, as tabulated in Leissa's
    # "Vibration of Plates" for nu = 0.3); omega = lambda^2 / a^2 sqrt(D / rho h).
    h, a = 0.01, 0.5
    d = STEEL.youngs_modulus * h ** 3 / (12 * (1 - STEEL.poisson_ratio ** 2))
    exact = lambda2 / a ** 2 * np.sqrt(d / (STEEL.density * h)) / (2 * np.pi)
    f = _elastic_hz(disc_model, n, "axial" if n == 0 else "c")[0]
    assert f == pytest.approx(exact, rel=5e-3)  # 0.5 %: thin-plate theory error at h/a = 0.02


def test_free_solid_has_six_rigid_body_modes(paper_model):
    # 2 at n = 0 (lateral translation, spin rotation) + 2 x 2 at n = 1 (c and s families).
    n_rigid = sum(int(hm.rigid.sum()) * hm.multiplicity for hm in paper_model.harmonics)
    assert n_rigid == 6
    assert all(np.all(hm.omega[hm.rigid] == 0) for hm in paper_model.harmonics)
    first_elastic = min(hm.frequency_hz[~hm.rigid].min() for hm in paper_model.harmonics
                        if np.any(~hm.rigid))
    assert first_elastic > 10.0


def test_rigid_modes_are_in_the_stiffness_null_space(paper_model):
    fe = HarmonicFE(paper_model.mesh)
    for hm in paper_model.harmonics:
        if not np.any(hm.rigid):
            continue
        k = fe.stiffness(hm.harmonic)
        u = hm.shapes[:, hm.rigid]
        # strain energy of exact rigid fields: zero to round-off relative to an elastic mode's
        assert np.max(np.abs(np.einsum("ij,ij->j", u, k @ u))) < 1e-8 * (2 * np.pi * 100) ** 2


@pytest.mark.slow
def test_mesh_convergence_of_the_paper_wheelset():
    from corrcore.wheelset.presets import paper_wheelset
    solid = paper_wheelset().to_solid()
    f = []
    for h in (0.04, 0.02, 0.01):
        model = build_model(solid, h, 500.0, n_max=2)
        f.append(np.sort(np.concatenate([hm.frequency_hz[~hm.rigid] for hm in model.harmonics]))[:8])
    e_coarse = np.max(np.abs(f[0] / f[2] - 1))
    e_prod = np.max(np.abs(f[1] / f[2] - 1))
    assert e_prod < e_coarse              # frequencies converge as the mesh shrinks
    assert e_prod < 5e-3                  # the production mesh (h = 0.02) within 0.5 % of h = 0.01
    assert np.all(f[1] >= f[2] * (1 - 1e-9))  # conforming FE: frequencies converge from above


def test_shift_invert_solver_finds_every_mode_below_fmax():
    # Against a dense generalized eigen-solve of the same (coarse) FE matrices.
    import scipy.linalg

    from corrcore.wheelset.assembly import axis_transformation
    solid = SolidGeometry((Rectangle(-0.5, 0.5, 0.0, 0.05),))
    fe = HarmonicFE(build_mesh(solid, 0.05))
    omega_max = 2 * np.pi * 8000
    found = solve_harmonic(fe, 1, "c", omega_max).omega
    t = axis_transformation(fe.mesh, 1)
    k = (t.T @ fe.stiffness(1) @ t).toarray()
    m = (t.T @ fe.mass(1) @ t).toarray()
    dense = np.sqrt(np.abs(scipy.linalg.eigh(k, m, eigvals_only=True)))
    dense = dense[dense <= omega_max]
    dense[:2] = 0.0  # the two rigid-body modes (exact fields in the solver)
    np.testing.assert_allclose(found, dense, rtol=1e-7, atol=1e-3)


@pytest.mark.parametrize("n", [2, 3])
def test_ring_in_plane_flexure_matches_thin_ring_theory(n):
    # Thin ring, in-plane flexure: omega_n = sqrt(E I / (rho A R^4)) n (n^2 - 1) / sqrt(n^2 + 1)
    # (Hoppe 1871; Blevins, Formulas for Natural Frequency, table 9-1). The ring preset has
    # t / R = 0.11: shear and rotary inertia lower the frequency by O(n^2 (t/R)^2 / 12), about 1.5 %
    # at n = 3, so the tolerance is 2 %. Its in-plane mode is the lower of the harmonic's two.
    from corrcore.wheelset.presets import ring
    model = build_model(ring(), 0.0125, 800.0, n_max=3)
    t, radius = 0.05, 0.45
    exact = (np.sqrt(STEEL.youngs_modulus * t ** 2 / 12 / (STEEL.density * radius ** 4))
             * n * (n * n - 1) / np.sqrt(n * n + 1) / (2 * np.pi))
    assert _elastic_hz(model, n, "c")[0] == pytest.approx(exact, rel=2e-2)


def test_convergence_rate_of_the_torsion_frequencies():
    """Quadratic (Q9) elements: the eigenvalue error falls as h^(2p) = h^4 (Strang & Fix, An Analysis of
    the Finite Element Method, 1973, ch. 6). Free steel bar L = 1 m, R = 0.05 m, second torsion mode
    (exact k c_t / 2L, radially exact in the element): the slope of log error against log h, from
    h = L/4 to L/16, must be at least 3.5 (4 expected)."""
    solid = SolidGeometry((Rectangle(-0.5, 0.5, 0.0, 0.05),))
    exact = 2 * np.sqrt(STEEL.shear_modulus / STEEL.density) / 2.0
    hs = np.array([0.25, 0.125, 0.0625])
    err = []
    for h in hs:
        model = build_model(solid, h, 6000.0, n_max=0)
        err.append(abs(_elastic_hz(model, 0, "torsion")[1] / exact - 1))
    slopes = np.diff(np.log(err)) / np.diff(np.log(hs))
    assert np.all(slopes >= 3.5), slopes
