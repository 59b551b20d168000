"""Moving-contact receptance of the cyclic track: the rail rows in ring harmonics, Hill form.

The contact moves at speed V over the ring of N bays (length L = N d). The rail rows of the coupled
run (:func:`corrcore.simulation.kinematics.creepage.rail_rows`) are sums of cos / sin of the ring
wavenumbers; in complex coordinates z_c = (q_cos -+ i q_sin) / sqrt(2) of every cosine / sine pair
each row is rho_c exp(i kappa_c x), kappa_c = 2 pi p_c / L (p_c signed). A force f exp(i w' t) at
x = V t forces z_c at the frequency w' - p_c Omega_L (Omega_L = 2 pi V / L); the pads of the N
identical bays couple z_c only with the z_c' of p_c' = p_c (mod N) (Bloch phase), and their output
rho_c' exp(i kappa_c' V t) comes back at w' + (p_c' - p_c) Omega_L: the sleeper-passing sidebands
w' + j Omega_s, Omega_s = N Omega_L = 2 pi V / d. With input sideband m' (w' = w + m' Omega_s) and
output sideband m, the coordinates meet at the frequency Omega_n = w + n Omega_L with
p_in = m' N - n, p_out = m N - n, so

    H[m, m'](w) = sum_n  rho_{p_out} [S_b(Omega_n)^-1]_{p_out, p_in} rho_{p_in}^H,   b = -n mod N,   (1)

S_b the dynamic stiffness of Bloch block b: rail coordinates (diagonal: w_c^2 - W^2 + 2 i zeta w_c W)
plus sleepers, coupled by the pads. The pads are condensed on the 3 seat motions (vertical, lateral
at the foot, twist) of one bay (Woodbury):

    S_b^-1 = D^-1 - D^-1 B^H W B D^-1,   W = Z (I + G Z)^-1,   G = B D^-1 B^H + G_sleeper,        (2)

Z = k_pad + i W c_pad (the pads in series with the rail residual, as in the coupled run). The track
is mirror-symmetric about y = 0: a load pattern symmetric (antisymmetric) between the two rails
excites the even (odd) sleeper modes only, so (1)-(2) are solved per parity on ONE rail with the
sleeper seat rows times sqrt(2); the two-rail receptance is their sum / difference (:func:`two_rail`).

Rows and columns, in the contact frame of rail 0 (n the contact normal, t2 the lateral tangent):
inputs (f_x, f_n, f_t2, m_n) = force and moment ON THE RAIL; outputs (u_n, u_t2, v_x, v_t2, w_n) =
displacement, material velocity (R(x_c) q_t', i.e. i Omega_n times the displacement row: the rail
does not move with the contact) and rotation rate about n. Rigid rail modes (w_c = 0) get a floor
frequency OMEGA_FLOOR so that (2) holds at Omega_n = 0 (it changes the track's static stiffness by
< 1e-9). Everything is the track of :func:`corrcore.track.build_track` with the coupled run's modal
truncation; the residual flexibility of the left-out modes enters at the contact (normal direction)
in series with Hertz, as in the time simulation (:mod:`corrcore.growth.model`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from corrcore.errors import InputError

OMEGA_FLOOR = 2 * np.pi * 1e-2
"""Frequency given to the rigid rail modes (rad/s), see the module docstring."""

N_OUT, N_IN = 5, 4
OUTPUTS = ("u_n", "u_t2", "v_x", "v_t2", "omega_n")
INPUTS = ("f_x", "f_n", "f_t2", "m_n")


class MovingTrack(NamedTuple):
    """Precomputed arrays of the cyclic track for (1)-(2); two parity problems (0: even, 1: odd).
    A NamedTuple, immutable, that the numba kernel :func:`corrcore.growth._kernels.track_hill`
    takes as it is.

    Rail coordinates (one rail, complex), sorted by p: p (nc,), w2 = w_c^2, cd = 2 zeta_c w_c,
    foot (nc, 3) = sqrt(N) x the seat rows (vertical, lateral at the foot, twist), rho (nc, 4) the
    contact base rows (u_x, u_n, u_t2, theta_n) of rail 0; p_start (2 P + 2,) first coordinate of each
    p + P; p_rows (2 P + 1,) 1 where harmonic p has torsion coordinates only (they touch the base rows
    u_n, u_t2 only); blocks: coordinate indices sorted by Bloch block b = p mod N, block_start (N + 1,).
    Sleeper seat receptance per parity q: G_s(W) = sum_r residues[q, r] / (i W - poles[q, r]), the six
    entries (00, 11, 22, 01, 02, 12) of the symmetric 3 x 3. kp, cp: pad stiffness and damping
    (vertical, lateral, rotational). FR, RF, RR: per coordinate foot conj(rho)^T, rho foot^T,
    rho conj(rho)^T."""

    n_bays: int
    length: float
    spacing: float
    p_max: int
    p: np.ndarray
    w2: np.ndarray
    cd: np.ndarray
    foot: np.ndarray
    rho: np.ndarray
    p_start: np.ndarray
    p_rows: np.ndarray
    blocks: np.ndarray
    block_start: np.ndarray
    poles: np.ndarray
    residues: np.ndarray
    kp: np.ndarray
    cp: np.ndarray
    FR: np.ndarray
    RF: np.ndarray
    RR: np.ndarray

    @property
    def n_coordinates(self) -> int:
        return int(self.p.size)

    def n_range(self, sidebands: int) -> int:
        """Largest |n| of (1) that meets a coordinate: p_max + sidebands N."""
        return int(self.p_max + sidebands * self.n_bays)


def _complex_rail_coordinates(track, frame, h_head, h_c):
    """(p, w2, cd, foot (3), rho (4)) of every complex coordinate of one rail (module docstring)."""
    zeta = track.params.rail.loss_factor / 2.0
    h_f = track.rail.section.foot_below_shear_centre
    N = track.n_bays
    ny, nz, e = frame.ny, frame.nz, frame.e
    out = []
    for motion, m in enumerate(track.rail.motions):
        for j in range(m.count):
            n, fam = int(m.n[j]), int(m.family[j])
            amp, rot, om = float(m.amplitude[j]), float(m.rotation[j]), float(m.omega[j])
            if n == 0:
                terms = [(0, amp if fam == 0 else 0.0, 0.0 if fam == 0 else -rot)]
            elif fam == 0:           # one complex pair per cosine / sine pair (the sine member is skipped)
                s2 = np.sqrt(2.0)
                terms = [(+n, amp / s2, -1j * rot / s2), (-n, amp / s2, 1j * rot / s2)]
            else:
                continue
            for p, s, r in terms:
                u = np.zeros(5, complex)          # u_x, u_y, u_z, theta_y, theta_z
                foot = np.zeros(3)
                if motion == 0:
                    u[0], u[2], u[3] = -h_c * r, s, -r
                    foot[0] = np.real(s)
                elif motion == 1:
                    u[0], u[1], u[4] = -e * r, s, r
                    foot[1] = np.real(s)
                else:
                    u[1], u[2] = -h_head * s, e * s
                    foot[1], foot[2] = h_f * np.real(s), np.real(s)
                rho = np.array([u[0], ny * u[1] + nz * u[2], nz * u[1] - ny * u[2], ny * u[3] + nz * u[4]])
                w = max(om, OMEGA_FLOOR)
                out.append((p, w * w, 2 * zeta * om, np.sqrt(N) * foot, rho))
    return out


def sleeper_parity_basis(sleeper):
    """Orthogonal basis Q (n, n) of the sleeper's modal coordinates and parity (+1 / -1) of each
    column under the mirror y -> -y (the two rigid modes, bounce and roll, are degenerate and come
    mixed out of the eigensolver). The lateral rigid mode is odd."""
    w = sleeper.shapes_w                                 # (n_nodes, n_vertical)
    y = sleeper.y_nodes
    if not np.allclose(y, -y[::-1], atol=1e-12):
        raise InputError("the sleeper mesh is not symmetric about the track centre line")
    mirror = np.linalg.lstsq(w, w[::-1], rcond=None)[0]  # w(-y) = w(y) mirror
    mirror = 0.5 * (mirror + mirror.T)
    lam, vec = np.linalg.eigh(mirror)
    par = np.where(lam > 0, 1.0, -1.0)
    if np.max(np.abs(np.abs(lam) - 1.0)) > 1e-6:
        raise InputError("the sleeper modes are not mirror-symmetric about the track centre line")
    nv = sleeper.n_vertical
    Q = np.zeros((sleeper.count, sleeper.count))
    Q[:nv, :nv] = vec
    Q[nv:, nv:] = np.eye(sleeper.count - nv)
    return Q, np.concatenate([par, -np.ones(sleeper.count - nv)])


def _sleeper_poles(sleeper, parity: float):
    """Poles and 3 x 3 residues of 2 T0 S_s(W)^-1 T0^T over the sleeper modes of one parity."""
    Q, par = sleeper_parity_basis(sleeper)
    keep = par == parity
    Qk = Q[:, keep]
    K = Qk.T @ sleeper.K @ Qk
    C = Qk.T @ sleeper.C @ Qk
    T = sleeper.seat_rows[0] @ Qk                      # (3, n_k)
    n = K.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -K
    A[n:, n:] = -C
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    left = T @ V[:n]                                   # (3, 2n)
    right = Vi[:, n:] @ T.T                            # (2n, 3)
    res = 2.0 * np.einsum("ir,rj->rij", left, right)
    return lam.astype(complex), np.ascontiguousarray(res)


def check_mirror_symmetry(track, frames) -> None:
    """InputError unless the two rails and their contacts are mirror images (y -> -y)."""
    f0, f1 = frames
    if not (np.isclose(f0.ny, -f1.ny) and np.isclose(f0.nz, f1.nz) and np.isclose(f0.e, -f1.e)):
        raise InputError("the two contacts are not mirror images about the track centre line")
    Q, par = sleeper_parity_basis(track.sleeper)
    T0, T1 = track.sleeper.seat_rows[0] @ Q, track.sleeper.seat_rows[1] @ Q
    m3 = np.array([1.0, -1.0, -1.0])
    if not np.allclose(T1, m3[:, None] * T0 * par[None, :], atol=1e-9 * np.abs(T0).max()):
        raise InputError("the sleeper seats are not mirror images about the track centre line")
    for M in (track.sleeper.K, track.sleeper.C):
        Mq = Q.T @ M @ Q
        if np.abs(Mq[np.ix_(par > 0, par < 0)]).max(initial=0.0) > 1e-9 * np.abs(Mq).max():
            raise InputError("the sleeper's ballast couples its even and odd modes")


def build_moving_track(track, frames, h_head: float, h_c: float) -> MovingTrack:
    """The arrays of (1)-(2) for a TrackModel and the contact frames of the coupled run; h_head, h_c:
    running surface above the shear centre and above the neutral axis, m (the coupled run's rail rows)."""
    check_mirror_symmetry(track, frames)
    coords = _complex_rail_coordinates(track, frames[0], h_head, h_c)
    coords.sort(key=lambda c: c[0])
    p = np.array([c[0] for c in coords], np.int64)
    P = int(np.abs(p).max())
    p_start = np.searchsorted(p, np.arange(-P, P + 2)).astype(np.int64)
    N = track.n_bays
    order = np.argsort(np.mod(p, N), kind="stable").astype(np.int64)
    block_start = np.searchsorted(np.mod(p, N)[order], np.arange(N + 1)).astype(np.int64)
    kp, cp = track.pad_coefficients()
    poles, residues = _pack_sleeper([_sleeper_poles(track.sleeper, s) for s in (1.0, -1.0)])
    foot = np.ascontiguousarray([c[3] for c in coords])
    rho = np.ascontiguousarray([c[4] for c in coords])
    nonzero = np.abs(rho) > 0
    p_rows = np.array([int(not nonzero[p == q][:, [0, 3]].any()) for q in range(-P, P + 1)], np.int64)
    return MovingTrack(int(N), float(track.length), float(track.spacing), P, p,
                       np.array([c[1] for c in coords]), np.array([c[2] for c in coords]), foot, rho,
                       p_start, p_rows, order, block_start, poles, residues, np.asarray(kp, float),
                       np.asarray(cp, float),
                       np.ascontiguousarray(foot[:, :, None] * rho.conj()[:, None, :]),
                       np.ascontiguousarray(rho[:, :, None] * foot[:, None, :]),
                       np.ascontiguousarray(rho[:, :, None] * rho.conj()[:, None, :]))


SYM6 = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _pack_sleeper(parts):
    """(poles (2, n), residues (2, n, 6)) padded with zero residues to a common length."""
    n = max(lam.size for lam, _ in parts)
    poles = -np.ones((2, n), complex)
    res = np.zeros((2, n, 6), complex)
    for q, (lam, r) in enumerate(parts):
        poles[q, :lam.size] = lam
        for k, (i, j) in enumerate(SYM6):
            res[q, :lam.size, k] = 0.5 * (r[:, i, j] + r[:, j, i])
    return poles, res


def hill(mt: MovingTrack, speed: float, omega, sidebands: int, parities: int = 2, band: int | None = None,
         p_pad: int | None = None):
    """H_q[i, m + M, m' + M] (5 x 4) of (1) for the parities q < ``parities`` (0 even, 1 odd) at
    ``speed`` (m/s) and the roughness frequencies ``omega`` (rad/s): (parities, n_w, 2M+1, 2M+1, 5, 4).
    ``band``: only the blocks |m - m'| <= band are computed (None: all). ``p_pad``: ring harmonics
    above it keep only their free-rail term in their own sideband (None: all, exact)."""
    from corrcore.growth._kernels import track_hill
    omega = np.ascontiguousarray(np.atleast_1d(omega), float)
    K = 2 * sidebands + 1
    acc = np.zeros((parities, omega.size, K, K, 2, 4, 4), complex)
    band = 2 * sidebands if band is None else int(band)
    p_pad = mt.p_max if p_pad is None else int(p_pad)
    track_hill(omega, float(speed), int(sidebands), band, p_pad, mt.n_range(sidebands), int(parities),
               mt, acc)
    out = np.empty((parities, omega.size, K, K, N_OUT, N_IN), complex)
    D, V = acc[..., 0, :, :], 1j * acc[..., 1, :, :]
    out[..., 0, :], out[..., 1, :], out[..., 2, :] = D[..., 1, :], D[..., 2, :], V[..., 0, :]
    out[..., 3, :], out[..., 4, :] = V[..., 2, :], V[..., 3, :]
    return out


def parity_receptance(mt: MovingTrack, speed: float, omega, sidebands: int, parity: int):
    """The parity ``parity`` of :func:`hill`: (n_w, 2M+1, 2M+1, 5, 4)."""
    return hill(mt, speed, omega, sidebands, 2)[parity]


MIRROR = np.array([1.0, 1.0, -1.0, -1.0])
"""Contact-frame components (x, n, t2, theta_n) of the mirror image: the lateral and spin parts flip."""
MIRROR_OUT = np.array([1.0, -1.0, 1.0, -1.0, -1.0])
"""The same for the outputs (u_n, u_t2, v_x, v_t2, omega_n)."""


def two_rail(h_even, h_odd):
    """(..., 2, 5, 2, 4) two-contact receptance from the parity ones (..., 5, 4): contact c responds
    to the force on contact c' (contact 1's components in its own, mirrored, frame)."""
    s_out, s_in = MIRROR_OUT[:, None], MIRROR[None, :]
    plus, minus = 0.5 * (h_even + h_odd), 0.5 * (h_even - h_odd)
    shape = h_even.shape[:-2] + (2, N_OUT, 2, N_IN)
    H = np.empty(shape, complex)
    H[..., 0, :, 0, :] = plus
    H[..., 0, :, 1, :] = minus * s_in
    H[..., 1, :, 0, :] = s_out * minus
    H[..., 1, :, 1, :] = s_out * plus * s_in
    return H
