"""Numba kernels of the track model: plain float64 arrays and scalars in, outputs filled in place.

Rail modes of one rail: :class:`corrcore.track.rail.RailheadModes` (ordering [vertical | lateral |
torsion], see corrcore.track.model); :func:`railhead_rows` is the numba transcription of
:func:`corrcore.track.rail.railhead_rows`, the railhead kinematics of the track and of the coupled
simulation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def railhead_rows(rail, x, e, out):
    """out (5, n_rail): rows of (u_x, u_y, u_z, theta_y, theta_z) at the railhead point (x, offset e)
    over one rail's modal coordinates (``rail`` a RailheadModes; corrcore.track.rail, "Rail kinematics").

    The ring's modes have k = 2 pi n / L: cos(k x), sin(k x) come from one cosine and sine of
    theta = 2 pi x / L (x reduced to the ring) and the rotation recurrence over n, gathered per mode
    (round-off ~ n_max x 1e-16, against ~2 us of sines and cosines per call)."""
    h_head = rail.h_head
    h_c = rail.h_c
    n_max = rail.max_harmonic
    cos_n = np.empty(n_max + 1)
    sin_n = np.empty(n_max + 1)
    f = x / rail.length
    theta = 2.0 * math.pi * (f - math.floor(f))
    c1 = math.cos(theta)
    s1 = math.sin(theta)
    cos_n[0] = 1.0
    sin_n[0] = 0.0
    for n in range(1, n_max + 1):
        cos_n[n] = cos_n[n - 1] * c1 - sin_n[n - 1] * s1
        sin_n[n] = sin_n[n - 1] * c1 + cos_n[n - 1] * s1
    for j in range(rail.wavenumber.size):
        n = rail.harmonic[j]
        c = cos_n[n]
        s = sin_n[n]
        if rail.family[j] == 0:
            shape = rail.amplitude[j] * c
            psi = rail.rotation[j] * s
        else:
            shape = rail.amplitude[j] * s
            psi = -rail.rotation[j] * c
        m = rail.motion[j]
        if m == 0:
            out[0, j] = -h_c * psi
            out[1, j] = 0.0
            out[2, j] = shape
            out[3, j] = -psi
            out[4, j] = 0.0
        elif m == 1:
            out[0, j] = -e * psi
            out[1, j] = shape
            out[2, j] = 0.0
            out[3, j] = 0.0
            out[4, j] = psi
        else:
            out[0, j] = 0.0
            out[1, j] = -h_head * shape
            out[2, j] = e * shape
            out[3, j] = 0.0
            out[4, j] = 0.0


@njit(cache=True, nogil=True, fastmath=True)
def newmark_step(S, C, q, v, a, Q, h, q_new, v_new, a_new):
    """One step of the Newmark average-acceleration rule (gamma = 1/2, beta = 1/4) for
    q'' + C q' + K q = Q with unit mass matrix; S = (K + 2/h C + 4/h^2 I)^-1, Q at the new time.
    Unconditionally stable and energy-conserving for linear undamped systems. fastmath lets LLVM
    vectorise the two dense mat-vec products (2x faster; only the summation order changes)."""
    n = q.size
    w = np.empty(n)
    for i in range(n):
        w[i] = 2.0 / h * q[i] + v[i]
    rhs = np.empty(n)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += C[i, j] * w[j]
        rhs[i] = Q[i] + 4.0 / (h * h) * q[i] + 4.0 / h * v[i] + a[i] + acc
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += S[i, j] * rhs[j]
        q_new[i] = acc
    for i in range(n):
        dq = q_new[i] - q[i]
        v_new[i] = 2.0 / h * dq - v[i]
        a_new[i] = 4.0 / (h * h) * dq - 4.0 / h * v[i] - a[i]


@njit(cache=True, nogil=True)
def moving_load_loop(S, C, K, rail, load, dt, with_energy, q, v, a, out_u, out_v, out_energy, out_work, out_work_c):
    """March a constant railhead force moving at x0 + speed t over the track.

    ``rail``: RailheadModes
    ``load``: corrcore.track.moving_load.MovingLoad (rail offset = first index
    of the loaded rail's block in q, x0, speed, force F_y, F_z, lateral offset on the head).
    q, v, a: initial state (overwritten with the final one). Outputs per time level i = 0..n (length
    n+1): railhead (u_y, u_z) and velocities under the load (modal part), stored energy
    1/2 v.v + 1/2 q.K.q, work of the force (discrete trapezoid on dq, exactly balanced by the scheme)
    and continuous work int F.u_t dt. The O(n^2) energy is only computed when ``with_energy``.
    """
    n_rail = rail.wavenumber.size
    n = q.size
    offset = load.rail_offset
    Fy = load.force_y
    Fz = load.force_z
    rows = np.empty((5, n_rail))
    Q = np.zeros(n)
    q1 = np.empty(n)
    v1 = np.empty(n)
    a1 = np.empty(n)
    nt = out_u.shape[0]
    railhead_rows(rail, load.x0, load.y_offset, rows)
    Q_old = np.zeros(n)
    for j in range(n_rail):
        Q_old[offset + j] = rows[1, j] * Fy + rows[2, j] * Fz
    power_old = 0.0
    for i in range(nt):
        x = load.x0 + load.speed * dt * i
        railhead_rows(rail, x, load.y_offset, rows)
        if i > 0:
            for j in range(n):
                Q[j] = 0.0
            for j in range(n_rail):
                Q[offset + j] = rows[1, j] * Fy + rows[2, j] * Fz
            newmark_step(S, C, q, v, a, Q, dt, q1, v1, a1)
            dw = 0.0
            for j in range(n):
                dw += 0.5 * (q1[j] - q[j]) * (Q[j] + Q_old[j])
                q[j] = q1[j]
                v[j] = v1[j]
                a[j] = a1[j]
                Q_old[j] = Q[j]
            out_work[i] = out_work[i - 1] + dw
        uy = 0.0
        uz = 0.0
        vy = 0.0
        vz = 0.0
        for j in range(n_rail):
            uy += rows[1, j] * q[offset + j]
            uz += rows[2, j] * q[offset + j]
            vy += rows[1, j] * v[offset + j]
            vz += rows[2, j] * v[offset + j]
        out_u[i, 0] = uy
        out_u[i, 1] = uz
        out_v[i, 0] = vy
        out_v[i, 1] = vz
        power = Fy * vy + Fz * vz
        if i > 0:
            out_work_c[i] = out_work_c[i - 1] + 0.5 * dt * (power + power_old)
        power_old = power
        if not with_energy:
            continue
        e = 0.0
        for r in range(n):
            kq = 0.0
            for c in range(n):
                kq += K[r, c] * q[c]
            e += 0.5 * v[r] * v[r] + 0.5 * q[r] * kq
        out_energy[i] = e


@njit(cache=True, nogil=True)
def solve_batched(A, B, X):
    """Solve A[i] X[i] = B[i] for a batch of small complex systems (:func:`solve_inplace` on a copy
    of each), A (n_batch, n, n), B and X (n_batch, n, m). A and B are not modified.

    Used for the many 6 x 6 Bloch-wave and 18 x 18 sleeper systems of the receptance: a plain loop is
    faster than LAPACK on such tiny matrices and never waits on BLAS threads."""
    nb, n, _ = A.shape
    m = B.shape[2]
    M = np.empty((n, n), dtype=A.dtype)
    R = np.empty((n, m), dtype=A.dtype)
    for b in range(nb):
        for i in range(n):
            for j in range(n):
                M[i, j] = A[b, i, j]
            for j in range(m):
                R[i, j] = B[b, i, j]
        solve_inplace(M, R)
        for i in range(n):
            for j in range(m):
                X[b, i, j] = R[i, j]


@njit(cache=True, nogil=True)
def solve_inplace(M, R):
    """Solve M X = R in place (R becomes X, M is overwritten) by Gaussian elimination with partial
    pivoting on the 1-norm |Re| + |Im| (no hypot); M (n, n), R (n, m), complex."""
    n, m = R.shape
    for c in range(n):
        p = c
        big = abs(M[c, c].real) + abs(M[c, c].imag)
        for r in range(c + 1, n):
            v = abs(M[r, c].real) + abs(M[r, c].imag)
            if v > big:
                big = v
                p = r
        if p != c:
            for j in range(n):
                M[c, j], M[p, j] = M[p, j], M[c, j]
            for j in range(m):
                R[c, j], R[p, j] = R[p, j], R[c, j]
        inv = 1.0 / M[c, c]
        for r in range(c + 1, n):
            fac = M[r, c] * inv
            if fac != 0:
                for j in range(c + 1, n):
                    M[r, j] -= fac * M[c, j]
                for j in range(m):
                    R[r, j] -= fac * R[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / M[c, c]
        for j in range(m):
            s = R[c, j]
            for k in range(c + 1, n):
                s -= M[c, k] * R[k, j]
            R[c, j] = s * inv
