"""Cyclic rail and sleeper substructures against closed forms."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from corrcore.track import RailSection, Sleeper, pinned_pinned_frequency, table1
from corrcore.track.parameters import Ballast
from corrcore.track.rail import cyclic_timoshenko_modes, cyclic_torsion_modes, rail_modes, timoshenko_omega2
from corrcore.track.sleeper import sleeper_modes

R = RailSection()
L = 6.6


def _vertical():
    return cyclic_timoshenko_modes(L, R.youngs_modulus, R.shear_modulus, R.shear_coefficient_vertical,
                                   R.density, R.area, R.second_moment_vertical, 6000.0)


def test_modes_satisfy_timoshenko_dispersion():
    # source: Timoshenko dispersion relation (rail.py docstring); residual relative to the product
    # of the diagonal terms, tolerance 1e-9 (round-off)
    m = _vertical()
    kGA = R.shear_coefficient_vertical * R.shear_modulus * R.area
    EI, rA, rI = R.youngs_modulus * R.second_moment_vertical, R.density * R.area, R.density * R.second_moment_vertical
    k, w2 = m.wavenumber, m.omega**2
    a, b = kGA * k**2 - rA * w2, EI * k**2 + kGA - rI * w2
    det = a * b - (kGA * k) ** 2
    scale = (kGA * k**2 + rA * w2) * (EI * k**2 + kGA + rI * w2)      # size of the terms that cancel
    assert np.all(np.abs(det) <= 1e-12 * scale)
    # wavenumbers are 2 pi n / L (cyclic), frequencies up to the limit, both families paired
    assert np.allclose(m.wavenumber * L / (2 * np.pi), m.n, atol=1e-12)
    assert m.omega.max() <= 2 * np.pi * 6000.0
    for n in range(1, 6):
        assert np.sum((m.n == n) & (m.branch == 0)) == 2


def test_modes_mass_normalised_and_orthogonal():
    # numerical quadrature of int (rho A w_i w_j + rho I psi_i psi_j) dx on 20000 points of the ring
    # (trapezoid = exact for trigonometric polynomials of this degree); tolerance 1e-10
    m = _vertical()
    x = np.linspace(0, L, 20000, endpoint=False)
    w = m.values(x)
    arg = m.wavenumber[None, :] * x[:, None]
    psi = np.where(m.family == 0, np.sin(arg), -np.cos(arg)) * m.rotation[None, :]
    G = (R.density * R.area * w.T @ w + R.density * R.second_moment_vertical * psi.T @ psi) * (L / x.size)
    assert np.allclose(G, np.eye(m.count), atol=1e-10)


def test_euler_limit_and_torsion_closed_forms():
    # very stiff shear and no rotary inertia: lower branch -> Euler-Bernoulli w = k^2 sqrt(EI / rho A)
    k = np.array([1.0, 5.0, 10.0])
    w2 = timoshenko_omega2(k, 2.1e11, 1e20, 1.0, 7850.0, 7.69e-3, 1e-12)[0]
    # rotary inertia of I = 1e-12 m^4 makes a relative change below 1e-6 at these k
    euler = k**4 * 2.1e11 * 1e-12 / (7850 * 7.69e-3)
    assert np.allclose(w2, euler, rtol=1e-6)
    # torsion: w = c k exactly, c = sqrt(G J / rho I_p)
    t = cyclic_torsion_modes(L, R.shear_modulus * R.torsion_constant, R.density * R.polar_moment, 3000.0)
    c = np.sqrt(R.shear_modulus * R.torsion_constant / (R.density * R.polar_moment))
    assert np.allclose(t.omega, c * t.wavenumber, rtol=1e-14)


def test_pinned_pinned_closed_form():
    # Timoshenko span of one sleeper spacing at k = pi/d; Euler estimate (pi / 2 d^2) sqrt(EI/m) is
    # higher because the shear flexibility (kappa = 0.4) lowers it. Recorded values: 1068.7 Hz
    # (Timoshenko) vs 1422.4 Hz (Euler); tolerance 0.1 Hz (closed forms).
    f_t = pinned_pinned_frequency(R, 0.6)
    f_e = np.pi / (2 * 0.6**2) * np.sqrt(R.youngs_modulus * R.second_moment_vertical / (R.density * R.area))
    assert f_t == pytest.approx(1068.7, abs=0.1)
    assert f_e == pytest.approx(1422.4, abs=0.1)


def test_rail_mode_count_grows_with_length():
    # cyclic modes per motion scale with L: doubling the bays doubles the count within +-2 (n = 0 and
    # rounding of the last wavenumber)
    a = rail_modes(R, 6.6, 6000.0)
    b = rail_modes(R, 13.2, 6000.0)
    for ma, mb in zip(a.motions, b.motions):
        assert abs(mb.count - 2 * ma.count) <= 3


def test_sleeper_free_free_against_euler_beam():
    # free-free Euler-Bernoulli beam: beta L = 4.7300, 7.8532, 10.9956 (Blevins, "Formulas for natural
    # frequency and mode shape", free-free beam); Timoshenko FE with stiff shear and no rotary inertia,
    # 104 linear elements: tolerance 0.5 %
    s = Sleeper(shear_stiffness=1e11, rotary_inertia_per_length=1e-6)   # shear/rotary effects < 1e-4
    sm = sleeper_modes(s, Ballast(), 1500.0)
    m_per = s.mass / s.length
    f_exact = (np.array([4.7300, 7.8532, 10.9956]) ** 2 / (2 * np.pi * s.length**2)
               * np.sqrt(s.bending_stiffness / m_per))
    flex = sm.omega[2:sm.n_vertical] / (2 * np.pi)
    assert np.allclose(flex[:3], f_exact, rtol=5e-3)
    # two rigid modes (bounce, roll) plus the lateral rigid mode, exactly zero frequency
    assert np.count_nonzero(sm.omega == 0.0) == 3


def test_rigid_sleeper_keeps_rigid_modes_only():
    p = table1()
    sm = sleeper_modes(dataclasses.replace(p.sleeper, flexible=False), p.ballast, 6000.0)
    assert sm.count == 3 and sm.n_vertical == 2
    # bounce: total vertical stiffness 2 k_b over the sleeper mass; roll: 2 k_b L^2/12 over
    # J = m L^2/12 + rho I L (uniform Winkler support, exact for rigid modes; tolerance 1e-9)
    w2 = np.sort(np.linalg.eigvalsh(sm.K[:2, :2]))
    s, kb = p.sleeper, p.ballast.stiffness_per_rail_seat
    J = s.mass * s.length**2 / 12 + s.rotary_inertia_per_length * s.length
    assert w2[1] == pytest.approx(2 * kb / s.mass, rel=1e-9)
    assert w2[0] == pytest.approx(2 * kb * s.length**2 / 12 / J, rel=1e-9)
