"""Numba kernels of the growth model (plain arrays in, results written in place).

:func:`track_hill` evaluates eqs. (1)-(2) of :mod:`corrcore.growth.moving_track` for one speed and
an array of roughness frequencies, for one or both mirror parities at once (the rail coordinates'
terms are shared; only the sleeper and hence the pad condensation differ). nogil: the speeds of a
map run in threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _pad_condensation(G, z, W):
    """W = Z (I + G Z)^-1 for a complex symmetric 3 x 3 G and diagonal Z = z (cofactor inverse)."""
    a00 = 1.0 + G[0] * z[0]
    a01 = G[3] * z[1]
    a02 = G[4] * z[2]
    a10 = G[3] * z[0]
    a11 = 1.0 + G[1] * z[1]
    a12 = G[5] * z[2]
    a20 = G[4] * z[0]
    a21 = G[5] * z[1]
    a22 = 1.0 + G[2] * z[2]
    b00 = a11 * a22 - a12 * a21
    b01 = a02 * a21 - a01 * a22
    b02 = a01 * a12 - a02 * a11
    b10 = a12 * a20 - a10 * a22
    b11 = a00 * a22 - a02 * a20
    b12 = a02 * a10 - a00 * a12
    b20 = a10 * a21 - a11 * a20
    b21 = a01 * a20 - a00 * a21
    b22 = a00 * a11 - a01 * a10
    inv = 1.0 / (a00 * b00 + a01 * b10 + a02 * b20)
    W[0, 0] = z[0] * b00 * inv
    W[0, 1] = z[0] * b01 * inv
    W[0, 2] = z[0] * b02 * inv
    W[1, 0] = z[1] * b10 * inv
    W[1, 1] = z[1] * b11 * inv
    W[1, 2] = z[1] * b12 * inv
    W[2, 0] = z[2] * b20 * inv
    W[2, 1] = z[2] * b21 * inv
    W[2, 2] = z[2] * b22 * inv


@njit(cache=True, nogil=True)
def _d(w2, cd, Om, om2):
    dre = w2 - om2
    dim = cd * Om
    den = 1.0 / (dre * dre + dim * dim)
    return (dre - 1j * dim) * den


@njit(cache=True, nogil=True)
def track_hill(omega, speed, M, band, p_pad, n_max, n_par, arrays, out):
    """out[q, i, a, a', 0] += sum_n P_n and out[q, i, a, a', 1] += sum_n Omega_n P_n, P_n (4 x 4) the
    term of eq. (1) of corrcore.growth.moving_track between the base rows (u_x, u_n, u_t2, theta_n)
    of the output and input coordinates, at omega[i], for parity q < n_par (0 even, 1 odd),
    m = a - M, m' = a' - M, |m - m'| <= band (other blocks stay 0).

    Per coordinate c: FR = foot conj(rho)^T (3 x 4), RF = rho foot^T (4 x 3), RR = rho conj(rho)^T;
    p_rows[p + P] = 1 if the coordinates of harmonic p touch the base rows 1, 2 only (torsion),
    else 0. residues (n_par, n_pole, 6): the sleeper seat receptance entries (00, 11, 22, 01, 02, 12).
    Coordinates with |p| > p_pad keep their direct (free-rail) term and their share of the block's
    seat receptance but not the pad term of their own sideband (p_pad >= P: exact).
    ``arrays``: the cyclic track's corrcore.growth.moving_track.MovingTrack; n_max the largest |n| of
    the sum."""
    N, length, P = arrays.n_bays, arrays.length, arrays.p_max
    w2, cd, foot, FR, RF, RR = arrays.w2, arrays.cd, arrays.foot, arrays.FR, arrays.RF, arrays.RR
    p_start, p_rows, blocks, block_start = arrays.p_start, arrays.p_rows, arrays.blocks, arrays.block_start
    poles, residues, kp, cp = arrays.poles, arrays.residues, arrays.kp, arrays.cp
    K = 2 * M + 1
    om_l = 2.0 * np.pi * speed / length
    nw = omega.size
    G = np.empty(6, np.complex128)
    z = np.empty(3, np.complex128)
    W = np.empty((3, 3), np.complex128)
    X = np.zeros((K, 3, 4), np.complex128)
    Y = np.zeros((K, 4, 3), np.complex128)
    Dd = np.zeros((K, 4, 4), np.complex128)
    WX = np.zeros((K, 3, 4), np.complex128)
    has = np.zeros(K, np.bool_)
    pad = np.zeros(K, np.bool_)
    lo = np.zeros(K, np.int64)
    hi = np.zeros(K, np.int64)
    Gr = np.empty(6, np.complex128)
    for n in range(-n_max, n_max + 1):
        anyc = False
        anyp = False
        for a in range(K):
            pa = (a - M) * N - n
            has[a] = pa >= -P and pa <= P and p_start[pa + P + 1] > p_start[pa + P]
            pad[a] = has[a] and pa >= -p_pad and pa <= p_pad
            anyc = anyc or has[a]
            anyp = anyp or pad[a]
            if has[a]:
                lo[a] = 1 if p_rows[pa + P] == 1 else 0
                hi[a] = 3 if p_rows[pa + P] == 1 else 4
        if not anyc:
            continue
        for i in range(nw):
            Om = omega[i] + n * om_l
            iOm = 1j * Om
            om2 = Om * Om
            # rail-coordinate parts of the sidebands (shared by both parities)
            for a in range(K):
                if not has[a]:
                    continue
                pa = (a - M) * N - n
                for s in range(3):
                    for t in range(4):
                        X[a, s, t] = 0.0
                        Y[a, t, s] = 0.0
                for s in range(4):
                    for t in range(4):
                        Dd[a, s, t] = 0.0
                for c in range(p_start[pa + P], p_start[pa + P + 1]):
                    d = _d(w2[c], cd[c], Om, om2)
                    if pad[a]:
                        for s in range(3):
                            if foot[c, s] != 0.0:
                                for t in range(lo[a], hi[a]):
                                    X[a, s, t] += FR[c, s, t] * d
                                    Y[a, t, s] += RF[c, t, s] * d
                    for s in range(lo[a], hi[a]):
                        for t in range(lo[a], hi[a]):
                            Dd[a, s, t] += RR[c, s, t] * d
            if not anyp:        # free-rail terms only
                for a in range(K):
                    if has[a]:
                        for s in range(lo[a], hi[a]):
                            for t in range(lo[a], hi[a]):
                                for par in range(n_par):
                                    out[par, i, a, a, 0, s, t] += Dd[a, s, t]
                                    out[par, i, a, a, 1, s, t] += Om * Dd[a, s, t]
                continue
            b = (-n) % N
            for s in range(6):
                Gr[s] = 0.0
            for q in range(block_start[b], block_start[b + 1]):
                c = blocks[q]
                d = _d(w2[c], cd[c], Om, om2)
                f0, f1, f2 = foot[c, 0], foot[c, 1], foot[c, 2]
                Gr[0] += f0 * f0 * d
                Gr[1] += f1 * f1 * d
                Gr[2] += f2 * f2 * d
                Gr[3] += f0 * f1 * d
                Gr[4] += f0 * f2 * d
                Gr[5] += f1 * f2 * d
            for s in range(3):
                z[s] = kp[s] + iOm * cp[s]
            for par in range(n_par):
                for s in range(6):
                    G[s] = Gr[s]
                for r in range(poles.shape[1]):
                    g = 1.0 / (iOm - poles[par, r])
                    for s in range(6):
                        G[s] += residues[par, r, s] * g
                _pad_condensation(G, z, W)
                for a in range(K):
                    if pad[a]:
                        for s in range(3):
                            for t in range(lo[a], hi[a]):
                                WX[a, s, t] = W[s, 0] * X[a, 0, t] + W[s, 1] * X[a, 1, t] + W[s, 2] * X[a, 2, t]
                for a in range(K):
                    if not has[a]:
                        continue
                    for a2 in range(max(0, a - band), min(K, a + band + 1)):
                        if not has[a2]:
                            continue
                        o = out[par, i, a, a2]
                        if pad[a] and pad[a2]:
                            for r in range(lo[a], hi[a]):
                                y0 = Y[a, r, 0]
                                y1 = Y[a, r, 1]
                                y2 = Y[a, r, 2]
                                for t in range(lo[a2], hi[a2]):
                                    acc = -(y0 * WX[a2, 0, t] + y1 * WX[a2, 1, t] + y2 * WX[a2, 2, t])
                                    if a == a2:
                                        acc += Dd[a, r, t]
                                    o[0, r, t] += acc
                                    o[1, r, t] += Om * acc
                        elif a == a2:
                            for r in range(lo[a], hi[a]):
                                for t in range(lo[a], hi[a]):
                                    o[0, r, t] += Dd[a, r, t]
                                    o[1, r, t] += Om * Dd[a, r, t]
    return out


@njit(cache=True, nogil=True)
def modal_sum(omega, poles, A, B, out):
    """out[i, o] = sum_r (A[r, o] + i omega_i B[r, o]) / (i omega_i - poles[r]) (the wheelset's
    receptance from its modes; a loop, not BLAS: small products, no thread pool)."""
    nr, no = A.shape
    for i in range(omega.size):
        iw = 1j * omega[i]
        for o in range(no):
            out[i, o] = 0.0
        for r in range(nr):
            g = 1.0 / (iw - poles[r])
            gb = iw * g
            for o in range(no):
                out[i, o] += g * A[r, o] + gb * B[r, o]
    return out
