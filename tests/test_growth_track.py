"""Moving-contact receptance of the cyclic track (corrcore.growth.moving_track) against a brute-force
Hill computation with the full track matrices, and its stationary limit."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from corrcore.growth.moving_track import MIRROR, MIRROR_OUT, build_moving_track, hill, sleeper_parity_basis, two_rail


@functools.cache
def small_system(n_bays=8, fmax=1500.0):
    """A coupled system on a short, coarsely truncated ring (brute force stays cheap)."""
    from corrcore.simulation.coupled import assemble
    from corrcore.simulation.parameters import SimulationParameters
    from corrcore.track import build_track, table1
    from corrcore.wheelset import load_model
    params = SimulationParameters(rail_max_frequency_hz=fmax)
    track = build_track(table1(n_bays, rail_max_frequency_hz=fmax, friction_coefficient=params.friction))
    return assemble(load_model("paper"), track, params)


def moving(system):
    return build_moving_track(system.track, system.frames, system.rail.h_head, system.rail.h_c)


def base_rows(system, x, c):
    """(4, n_dof) contact base rows (u_x, u_n, u_t2, theta_n) of contact c at x over the track."""
    fr = system.frames[c]
    T = np.array([[1, 0, 0, 0, 0], [0, fr.ny, fr.nz, 0, 0], [0, fr.nz, -fr.ny, 0, 0], [0, 0, 0, fr.ny, fr.nz]], float)
    out = np.zeros((4, system.track.n_dof))
    out[:, system.track.rail_block(c)] = T @ system.rail_rows(x, c)
    return out


def brute_force(system, speed, omega, M):
    """H[m, m'] (2, 5, 2, 4) by solving the full track at every Doppler-shifted frequency:
    sum_p R_{jN - p} S(w' + p Omega_L)^-1 R_p^T with R(x) = sum_p R_p exp(i 2 pi p x / L)."""
    tr = system.track
    K, C = tr.matrices
    L, N = tr.length, tr.n_bays
    P = int(max(m.n.max() for m in tr.rail.motions))
    nx = 4 * P + 8
    R = np.array([np.vstack([base_rows(system, x, 0), base_rows(system, x, 1)]) for x in np.arange(nx) * L / nx])
    Rh = np.fft.fft(R, axis=0) / nx
    om_l = 2 * np.pi * speed / L
    Kk = 2 * M + 1
    H = np.zeros((2, Kk, Kk, 8, 8), complex)
    for a2 in range(Kk):
        for p in range(-P, P + 1):
            Om = omega + (a2 - M) * N * om_l + p * om_l
            X = np.linalg.solve(K - Om ** 2 * np.eye(K.shape[0]) + 1j * Om * C, Rh[p % nx].T)
            for a in range(Kk):
                pp = (a - a2) * N - p
                if abs(pp) <= P:
                    Y = Rh[pp % nx] @ X
                    H[0, a, a2] += Y
                    H[1, a, a2] += 1j * Om * Y
    out = np.zeros((Kk, Kk, 2, 5, 2, 4), complex)
    for c in range(2):
        for c2 in range(2):
            d = H[0, :, :, 4 * c:4 * c + 4, 4 * c2:4 * c2 + 4]
            v = H[1, :, :, 4 * c:4 * c + 4, 4 * c2:4 * c2 + 4]
            out[:, :, c, 0, c2], out[:, :, c, 1, c2] = d[:, :, 1], d[:, :, 2]
            out[:, :, c, 2, c2], out[:, :, c, 3, c2], out[:, :, c, 4, c2] = v[:, :, 0], v[:, :, 2], v[:, :, 3]
    return out


@pytest.mark.parametrize("f_hz", [150.0, 620.0, 1043.0])
def test_hill_equals_brute_force(f_hz):
    # the Bloch-seat condensation per mirror parity reproduces the full-track Hill blocks to round-off
    # (measured 1e-9 at 150 Hz, from the rigid rail modes' floor frequency; 1e-11 above)
    s = small_system()
    mt = moving(s)
    V, om = 142 / 3.6, 2 * np.pi * f_hz
    h = hill(mt, V, [om], 1, 2)
    H = two_rail(h[0][0], h[1][0])
    B = brute_force(s, V, om, 1)
    assert np.abs(H - B).max() <= 1e-7 * np.abs(B).max()
    assert np.abs(B[0, 1]).max() > 1e-3 * np.abs(B[1, 1]).max()       # the sidebands are there


def test_band_and_pad_limits_are_exact_when_open():
    s = small_system()
    mt = moving(s)
    om = 2 * np.pi * np.array([300.0, 900.0])
    full = hill(mt, 40.0, om, 2, 2)
    assert np.array_equal(hill(mt, 40.0, om, 2, 2, band=4, p_pad=mt.p_max), full)
    banded = hill(mt, 40.0, om, 2, 2, band=1)
    far = np.abs(np.subtract.outer(np.arange(5), np.arange(5))) > 1
    assert np.all(banded[:, :, far] == 0) and np.allclose(banded[:, :, ~far], full[:, :, ~far])


def test_slow_motion_is_the_position_average_of_the_stationary_receptance():
    # V -> 0: the m = m' = 0 block is the average over the contact position of the point receptance
    from corrcore.track import track_receptance
    s = small_system()
    mt = moving(s)
    f = np.array([100.0, 361.0, 800.0])
    fr = s.frames[0]
    xs = np.arange(24) * s.track.spacing / 24
    Hs = np.mean([track_receptance(s.track, f, position=x, direction="vertical", y_offset=fr.e, residual=False).H
                  for x in xs], axis=0)
    h = hill(mt, 1e-3, 2 * np.pi * f, 0, 2)
    H = two_rail(h[0][:, 0, 0], h[1][:, 0, 0])
    # u_n / f_n of the tilted contact against u_z / f_z: the same to n_y^2 = 6e-4 (plus the torsion's e)
    assert np.allclose(H[:, 0, 0, 0, 1], Hs, rtol=3e-2)


def test_mirror_parities():
    s = small_system()
    Q, par = sleeper_parity_basis(s.track.sleeper)
    assert np.allclose(Q.T @ Q, np.eye(Q.shape[0]))
    assert set(par) == {1.0, -1.0}
    # the two-rail receptance is mirror-symmetric: contact 1 answers like contact 0, mirrored
    mt = moving(s)
    h = hill(mt, 50.0, [2 * np.pi * 400.0], 1, 2)
    H = two_rail(h[0][0], h[1][0])
    mo, mi = MIRROR_OUT[:, None], MIRROR[None, :]
    assert np.allclose(H[:, :, 1, :, 1], mo * H[:, :, 0, :, 0] * mi)
    assert np.allclose(H[:, :, 1, :, 0], mo * H[:, :, 0, :, 1] * mi)
