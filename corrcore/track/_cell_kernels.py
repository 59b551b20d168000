"""Numba kernels of the infinite periodic track (:mod:`corrcore.track.infinite`): the rails' Timoshenko
(or torsion) dispersion and the Bloch unit cell's receptance; plain float64 / complex arrays in,
outputs filled in place. The batched small solve they share with the cyclic track is
:func:`corrcore.track._kernels.solve_inplace`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from corrcore.track._kernels import solve_inplace

# A rail motion is described by par = (is_torsion, E I, kappa G A, rho A, rho I); for torsion
# (1, 0, G J, rho I_p, 0). cut[motion, branch] = largest kept |k| (rad/m), < 0 if the branch is absent.

@njit(cache=True, nogil=True)
def rail_dispersion(par, branch, k):
    """(omega_b^2, w_b) at wavenumber |k| (rad/m): Timoshenko (or torsion) dispersion root of
    ``branch`` and the inverse modal mass per length w_b = 1 / m_b (see corrcore.track.infinite)."""
    k = abs(k)
    if par[0] > 0.5:
        return par[2] / par[3] * k * k, 1.0 / par[3]
    EI, kGA, rA, rI = par[1], par[2], par[3], par[4]
    k2 = k * k
    b = rA * (EI * k2 + kGA) + rI * kGA * k2
    c = kGA * EI * k2 * k2
    disc = np.sqrt(max(b * b - 4.0 * rA * rI * c, 0.0))
    w2 = 2.0 * c / (b + disc) if branch == 0 else (b + disc) / (2.0 * rA * rI)
    if k == 0.0:
        return w2, (1.0 / rA if branch == 0 else 0.0)
    num = (kGA * k) ** 2
    s = kGA * k2 - rA * w2
    return w2, num / (rA * num + rI * s * s)


@njit(cache=True, nogil=True)
def rail_dispersion_many(par, branch, k, w2, wt):
    """rail_dispersion at every wavenumber of k (rad/m); fills w2 and wt."""
    for i in range(k.size):
        w2[i], wt[i] = rail_dispersion(par, branch, k[i])


class UnitCell(NamedTuple):
    """The unit cell of the infinite periodic track (corrcore.track.infinite.BlochCell), fixed:
    par (3, 5) and cut (3, 2) per rail motion (above), n_harm (3,) the largest |m| of the Bloch
    harmonics kept per motion, zeta the rails' modal damping ratio, spacing d (m), foot (3, 3) the
    foot coefficients Phi (3 components, 3 motions) and foot_inv its inverse."""

    par: np.ndarray
    cut: np.ndarray
    n_harm: np.ndarray
    zeta: float
    spacing: float
    foot: np.ndarray
    foot_inv: np.ndarray


class CellFrequencies(NamedTuple):
    """The frequencies of one receptance and what depends on them alone: omega (n_f,) rad/s, the
    sleeper's seat receptance (n_f, 6, 6) (m/N, rad/(N m)) and the pads' impedance (n_f, 6)."""

    omega: np.ndarray
    seat_receptance: np.ndarray
    pad_impedance: np.ndarray


class CellPoints(NamedTuple):
    """Output and input of one receptance on the railheads (corrcore.track.infinite.Points):
    positions xs = (x_in, x_out, x_out - x_in) (m), harmonics[p, m + M] = exp(2 pi i m xs[p] / d)
    for |m| <= M, head coefficients c_out, c_in (3,), and the output and input rails (0 or 1)."""

    harmonics: np.ndarray
    xs: np.ndarray
    c_out: np.ndarray
    c_in: np.ndarray
    rail: int
    rail_in: int


@njit(cache=True, nogil=True)
def bloch_cell(cell, frequencies, points, fidx, mu, out):
    """out[i] = (H(mu_i) + H(-mu_i)) / 2, the unit-cell receptance of eq. (6) of
    corrcore.track.infinite at omega[fidx[i]] (rad/s) and Bloch phase mu_i in [0, pi], m/N, for
    the UnitCell ``cell``, the CellFrequencies ``frequencies`` and the CellPoints ``points``.

    G_s (n_f, 6, 6), Z (n_f, 6): sleeper seat receptance and pad impedance per frequency;
    E[p, m + M] = exp(2 pi i m x_p / d) for the points xs = (x_in, x_out, x_out - x_in), |m| <= M;
    Phi, Pinv: foot coefficients (3 comps, 3 motions) and their inverse. K0 is block diagonal
    and g, beta (h, alpha) live on the input (output) rail only, which the loops exploit."""
    par, cut, n_harm, zeta, d = cell.par, cell.cut, cell.n_harm, cell.zeta, cell.spacing
    Phi, Pinv = cell.foot, cell.foot_inv
    omega, G_s, Z = frequencies.omega, frequencies.seat_receptance, frequencies.pad_impedance
    E, xs, c_out, c_in = points.harmonics, points.xs, points.c_out, points.c_in
    rail, rail_in = points.rail, points.rail_in
    M_max = (E.shape[1] - 1) // 2
    sums = np.zeros((3, 7), dtype=np.complex128)          # per motion: S, (C, S) at x_in, x_out, dx
    kap = np.zeros(3, dtype=np.complex128)
    ph = np.zeros(3, dtype=np.complex128)
    e_m = np.zeros(3, dtype=np.complex128)
    G = np.zeros((6, 6), dtype=np.complex128)
    Kb = np.zeros((3, 3), dtype=np.complex128)            # the 3 x 3 block of K0 (same on both rails)
    A = np.zeros((6, 6), dtype=np.complex128)
    g = np.zeros((3, 2), dtype=np.complex128)             # input rail block
    h = np.zeros((3, 2), dtype=np.complex128)             # output rail block
    al = np.zeros((3, 2), dtype=np.complex128)
    R = np.zeros((6, 2), dtype=np.complex128)
    t = np.zeros(2, dtype=np.complex128)
    beta = np.zeros(3, dtype=np.complex128)
    ri, ro = 3 * rail_in, 3 * rail
    two_pi = 2.0 * np.pi
    for i in range(mu.size):
        f = fidx[i]
        w = omega[f]
        x = mu[i]
        for p in range(3):
            a = x * xs[p] / d
            ph[p] = complex(np.cos(a), np.sin(a))
        # ---- rail sums (2) over the regular harmonics; kappa of the explicit one
        for mo in range(3):
            for j in range(7):
                sums[mo, j] = 0.0
            for m in range(-n_harm[mo], n_harm[mo] + 1):
                k = (x + two_pi * m) / d
                first = True
                for b in range(2):
                    if cut[mo, b] < 0.0 or abs(k) > cut[mo, b] or (b == 0 and m == 0):
                        continue
                    if first:
                        for p in range(3):
                            e_m[p] = ph[p] * E[p, m + M_max]
                        first = False
                    w2, wt = rail_dispersion(par[mo], b, k)
                    re, im = w2 - w * w, 2.0 * zeta * np.sqrt(w2) * w
                    s_ = wt / (re * re + im * im)
                    q = complex(re * s_, -im * s_)                  # wt / D without complex division
                    sums[mo, 0] += q
                    for p in range(3):
                        sums[mo, 1 + 2 * p] += q * e_m[p].real
                        sums[mo, 2 + 2 * p] += q * e_m[p].imag
            w2, wt = rail_dispersion(par[mo], 0, x / d)
            kap[mo] = d * (w2 - w * w + 2j * zeta * np.sqrt(w2) * w) / wt
        # ---- G = rail (regular, per rail) + sleeper; Kb = Phi^-T diag(kappa) Phi^-1
        for r in range(6):
            for c in range(6):
                G[r, c] = G_s[f, r, c]
        for r in range(3):
            for c in range(3):
                sg = 0.0j
                sk = 0.0j
                for mo in range(3):
                    sg += Phi[r, mo] * sums[mo, 0] * Phi[c, mo]
                    sk += Pinv[mo, r] * kap[mo] * Pinv[mo, c]
                G[r, c] += sg / d
                G[3 + r, 3 + c] += sg / d
                Kb[r, c] = sk
        # ---- A = K0 + Z + K0 G Z
        for blk in range(2):
            o = 3 * blk
            for r in range(3):
                for c in range(6):
                    acc = 0.0j
                    for k in range(3):
                        acc += Kb[r, k] * G[o + k, c]
                    A[o + r, c] = acc * Z[f, c]
                for c in range(3):
                    A[o + r, o + c] += Kb[r, c]
                A[o + r, o + r] += Z[f, o + r]
        # ---- right-hand sides K0 g + beta for +mu (column 0) and -mu (column 1); h, alpha, t
        a_in, a_out = x / d * xs[0], x / d * xs[1]
        for s in range(2):
            sg = 1.0 if s == 0 else -1.0
            e0_in = complex(np.cos(a_in), -sg * np.sin(a_in))
            e0_out = complex(np.cos(a_out), sg * np.sin(a_out))
            t[s] = 0.0
            for c in range(3):
                g[c, s] = 0.0
                h[c, s] = 0.0
                al[c, s] = 0.0
            for c in range(3):
                beta[c] = 0.0
            for mo in range(3):
                e_in = (sums[mo, 1] - 1j * sg * sums[mo, 2]) / d
                e_out = (sums[mo, 3] + 1j * sg * sums[mo, 4]) / d
                if rail == rail_in:
                    t[s] += c_out[mo] * c_in[mo] * (sums[mo, 5] + 1j * sg * sums[mo, 6]) / d
                for c in range(3):
                    g[c, s] += Phi[c, mo] * e_in * c_in[mo]
                    h[c, s] += c_out[mo] * e_out * Phi[c, mo]
                    beta[c] += Pinv[mo, c] * e0_in * c_in[mo]
                    al[c, s] += Pinv[mo, c] * e0_out * c_out[mo]
            for r in range(6):
                R[r, s] = 0.0
            for r in range(3):
                acc = beta[r]
                for k in range(3):
                    acc += Kb[r, k] * g[k, s]
                R[ri + r, s] = acc
        solve_inplace(A, R)                                  # R = delta
        # ---- H = t - h Z delta + alpha (delta + G Z delta - g), output rail rows only
        res = 0.0j
        for s in range(2):
            acc = t[s]
            for r in range(3):
                gzd = 0.0j
                for k in range(6):
                    gzd += G[ro + r, k] * Z[f, k] * R[k, s]
                gin = g[r, s] if rail == rail_in else 0.0j
                acc += -h[r, s] * Z[f, ro + r] * R[ro + r, s] + al[r, s] * (R[ro + r, s] + gzd - gin)
            res += acc
        out[i] = 0.5 * res
