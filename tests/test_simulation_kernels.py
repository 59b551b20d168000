"""Numba kernels of corrcore.simulation against slow references (STYLE rule 5)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))   # test helpers (_simulation_*.py)

import numpy as np
import pytest

from corrcore.simulation import _kernels as KN
from corrcore.track._kernels import railhead_rows as railhead_rows_kernel
from corrcore.track.rail import railhead_rows


@pytest.fixture(scope="module")
def track3():
    from corrcore.track import build_track, table1
    return build_track(table1(3, rail_max_frequency_hz=3000.0))


def test_railhead_rows_kernel_matches_numpy_and_track(track3):
    """The coupled run's railhead rows are the track's: kernel == numpy reference (1e-12); u_y, u_z
    rows == the track's head_rows_local (1e-12); h_c is the rail section's head_above_neutral_axis."""
    arr = track3.railhead_modes
    assert arr.h_c == pytest.approx(0.172 - 0.0809, rel=1e-12)
    out = np.empty((5, track3.n_rail))
    for x, e in ((0.0, 0.0), (0.37, -0.0075), (1.71, 0.0075)):
        railhead_rows_kernel(arr, x, e, out)
        ref = railhead_rows(arr, x, e)
        np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
        head = track3.head_rows_local([x], e)[0]
        np.testing.assert_allclose(ref[1:3], head, rtol=0, atol=1e-12 * np.abs(head).max())


def test_longitudinal_row_is_section_rotation_times_height(track3):
    """u_x = -h_c psi with the Timoshenko amplitude relation Psi/W = -(kGA k^2 - rho A w^2)/(kGA k)
    (Timoshenko 1921; corrcore.track.rail docstring), recomputed here from k and w (1e-9); and the
    Euler-Bernoulli limit psi -> dw/dx on a long ring (11 bays, n = 1: EI k^2 / kGA = 2.3 %, so 3 %)."""
    from corrcore.track import build_track, table1
    sec = track3.rail.section
    kGA = sec.shear_coefficient_vertical * sec.shear_modulus * sec.area
    rhoA = sec.density * sec.area
    arr = track3.railhead_modes
    vert = track3.rail.vertical
    x = 0.41
    rows = railhead_rows(arr, x, 0.0)
    for j in np.flatnonzero(vert.n > 0):
        k, w = vert.wavenumber[j], vert.omega[j]
        Psi = -(kGA * k**2 - rhoA * w**2) / (kGA * k) * vert.amplitude[j]
        psi = Psi * (np.sin(k * x) if vert.family[j] == 0 else -np.cos(k * x))
        assert rows[0, j] == pytest.approx(-arr.h_c * psi, rel=1e-9, abs=1e-12)
    long_track = build_track(table1(11, rail_max_frequency_hz=500.0))
    arr11 = long_track.railhead_modes
    rows11 = railhead_rows(arr11, x, 0.0)
    dw = long_track.rail.rows([x], (1.0, 0.0, 0.0), derivative=1)[0]
    v11 = long_track.rail.vertical
    for j in np.flatnonzero((v11.n == 1) & (v11.branch == 0)):
        assert rows11[0, j] == pytest.approx(-arr11.h_c * dw[j], rel=0.03)


def test_normal_force_series_matches_root_finder():
    """Newton of Hertz in series with a flexibility == brentq root (1e-9 relative)."""
    from _simulation_reference import normal_force
    c = 1.0e11
    for dgeo, res in ((1e-4, 1.3e-10), (5e-5, 7e-10), (2e-6, 1e-9), (1e-4, 0.0)):
        n, d = KN.normal_force_series(dgeo, c, res, 1e4)
        if res == 0.0:
            assert n == pytest.approx(c * dgeo ** 1.5, rel=1e-12)
            continue
        n_ref, d_ref = normal_force(dgeo, c, res)
        assert n == pytest.approx(n_ref, rel=1e-9)
        assert d == pytest.approx(d_ref, rel=1e-8)
    assert KN.normal_force_series(-1e-6, c, 1e-10, 1e4)[0] == 0.0       # no tension


def test_profile_height_matches_periodic_interpolation():
    from corrcore.simulation.roughness import from_array
    rng = np.random.default_rng(1)
    prof = from_array(1.2, rng.normal(size=(2, 97)) * 1e-5)
    for x in (0.0, 0.3333, 1.19999, 1.2, 2.5, -0.1):
        for r in (0, 1):
            assert KN.profile_height(prof.height, r, prof.length, x) == pytest.approx(float(prof.at(r, x)), abs=1e-15)


@pytest.mark.parametrize("n_bays", [3, 8, 11])
def test_track_forces_equal_dense(n_bays):
    """K_local and C_local (CSR) + the seat coupling through the ring's DFT == dense K q + C v of the track
    (1e-10 relative), on rings of odd and even bays (the residue folding)."""
    from corrcore.simulation.arrays import TrackMatrices
    from corrcore.simulation.coupled import _csr, seat_coupling
    from corrcore.track import build_track, table1
    track = build_track(table1(n_bays, rail_max_frequency_hz=3000.0))
    K, C = track.matrices
    kp, cp = track.pad_coefficients()
    B = track.seat_operator().reshape(-1, track.n_dof)
    kr, cr = np.tile(kp, B.shape[0] // 3), np.tile(cp, B.shape[0] // 3)
    tm = TrackMatrices(local=_csr(K - B.T @ (kr[:, None] * B), C - B.T @ (cr[:, None] * B)),
                       pads=seat_coupling(track, kp, cp))
    rng = np.random.default_rng(0)
    q, v = rng.normal(size=K.shape[0]), rng.normal(size=K.shape[0])
    out = np.zeros(K.shape[0])
    KN.track_accel(tm, q, v, KN.pad_work(tm), out)
    ref = -(K @ q + C @ v)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("journal_mass", [0.0, 616.0])
def test_time_loop_matches_slow_reference(small_stepper_factory, journal_mass):
    """30 steps of the numba loop == the numpy transcription (tests/_simulation_reference.py), on a rough
    rail with the rotating model, without and with lumped journal masses (M != I): states to 1e-8
    relative, forces to 1e-6 N."""
    from _simulation_reference import reference_steps
    st = small_stepper_factory("rotating", amplitude=100e-6, journal_mass=journal_mass)
    st.run(200)                        # leave the static state, so that creep forces are non-trivial
    qw_ref, qt_ref, rec_ref = reference_steps(st, 30)
    rec, _, _ = st.run(30)
    np.testing.assert_allclose(st.state.qw, qw_ref, rtol=0, atol=1e-8 * np.abs(qw_ref).max())
    np.testing.assert_allclose(st.state.qt, qt_ref, rtol=0, atol=1e-8 * np.abs(qt_ref).max())
    np.testing.assert_allclose(rec[:, :, [KN.REC_N, KN.REC_FX, KN.REC_FY, KN.REC_MZ]], rec_ref, rtol=1e-7, atol=1e-6)
    assert np.abs(rec_ref[:, :, 1]).max() > 10.0        # the creep forces were exercised


def test_creep_solve_converges_at_an_impact():
    """An impact step (1 mm roughness at 40 km/h, dt = 2e-5 s, N = 57 kN): h M times the creep
    stiffness is ~ 20 and g(F) = F - f(w(F)) is step-like, where Newton / Broyden alone cycled between
    the two saturated sides. The solve returns F = f(w(F)) to its tolerance (checked at the returned
    forces' own creep velocity, inside the traction bound), and the bracketed solve alone, from the
    edge of the traction bound, to CREEP_TOL N."""
    from corrcore.contact import WheelRailContact
    from corrcore.simulation import _creep_kernels as CK
    from corrcore.simulation.arrays import (
        MEM_FX,
        MEM_FX_BEFORE,
        MEM_FY,
        MEM_FY_BEFORE,
        MEM_J11,
        MEM_J12,
        MEM_J21,
        MEM_J22,
        N_MEMORY,
    )
    contact = WheelRailContact()
    law = contact.constants()
    speed, h = 40 / 3.6, 1e-5
    creep = (0.01968211318191961, 0.032597378295536696, -0.033919347559327614)        # s1, s2 (m/s), phi (1/m)
    mobility = (0.049062497865973755, 0.0, 1.1386431972444855)                         # 1/kg
    delta = 6.898712935761049e-05
    memory = np.zeros(N_MEMORY)
    memory[[MEM_FX, MEM_FY, MEM_FX_BEFORE, MEM_FY_BEFORE, MEM_J11, MEM_J12, MEM_J21, MEM_J22]] = [
        -1182.1099017405377, -10831.06187071745, -358.09200662495994, -5812.40774808273, -57545.82337978164,
        10308.516731040181, 6274.706371043528, -1152.6093339283518]
    f_last = (memory[MEM_FX], memory[MEM_FY])
    n = contact.law.normal_force(delta)
    M = np.array([[mobility[0], mobility[1]], [mobility[1], mobility[2]]])

    def solved(fx, fy, xi, eta):
        # the creep forces F of the returned creep velocity, from (xi, eta): w = s + h M (F - F_last)
        return np.asarray(f_last) + np.linalg.solve(h * M, np.array([xi, eta]) * speed - np.array(creep[:2]))

    def residual(fx, fy, xi, eta):
        F = solved(fx, fy, xi, eta)
        return abs(F[0] - fx) + abs(F[1] - fy)
    a, b, fx, fy, mz, xi, eta, calls = CK.creep_forces(creep, h, mobility, speed, delta, law, memory.copy(),
                                                       contact.allocate())
    step = np.abs(solved(fx, fy, xi, eta) - np.asarray(f_last)).sum()
    assert residual(fx, fy, xi, eta) <= max(CK.CREEP_TOL * n, CK.CREEP_STEP_TOL * step)
    assert np.hypot(fx, fy) <= 0.3 * n * (1 + 1e-9)
    bound = 0.3 * n
    F1, F2, calls, a, b, fx, fy, mz, xi, eta = CK.creep_forces_bracketed(-bound, bound, bound, creep, h, mobility,
                                                                         f_last, speed, delta, law,
                                                                         contact.allocate())
    assert calls <= 2 * CK.BRACKET_SWEEPS * CK.BRACKET_CALLS
    assert abs(F1 - fx) + abs(F2 - fy) <= CK.CREEP_TOL * n
    assert residual(fx, fy, xi, eta) <= CK.CREEP_TOL * n
