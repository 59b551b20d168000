"""Eulerian wheelset receptance at the two contacts, with the suspension (paper eqs. 39, 42).

The wheelset of the coupled run (:func:`corrcore.simulation.coupled.wheelset_matrices`, through
:func:`corrcore.simulation.coupled.assemble`): M q'' + D(V) q' + K(V) q = B f, with
D(V) = D_ref - 2 (Omega - Omega_ref) G and K(V) = K_ref + (Omega^2 - Omega_ref^2)(C + K_sigma)
(the rotating and rigid kinds; the non-rotating one is speed independent), Omega = V / r0.
f = (Fx, N, Fy, Mz) per contact, on the wheel, in the contact frame (x, normal n, lateral tangent t2,
moment about n). Outputs per contact (u_n, u_t2, v_x, v_t2, w_n): displacement, material velocity of
the point at the contact (i W Phi q + Omega Phi_phi q, the convective term of the coupled run, its
vertical part removed as there) and rotation rate about n.

Per speed the state matrix of every uncoupled block (harmonics; the suspension and the journal
masses couple only the n = 0 and n = 1 blocks within themselves) is diagonalised once; the receptance
at any number of frequencies is then a modal sum. The wheelset's rotation about its axle has no
stiffness (no traction torque): it gets the same tiny stiffness as the static solve
(1e-9 x the largest diagonal of K, a frequency below 0.1 Hz) so that the eigenvectors stay regular;
at the roughness frequencies (> 10 Hz) that changes nothing measurable.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph


def _blocks(*mats):
    """Connected components of the coupling pattern of the matrices: list of index arrays."""
    pattern = sum(np.abs(m) for m in mats) > 0
    n, labels = scipy.sparse.csgraph.connected_components(scipy.sparse.csr_matrix(pattern), directed=False)
    return [np.flatnonzero(labels == i) for i in range(n)]


class WheelsetReceptance:
    """The wheelset part of a CoupledSystem; :meth:`modes` per speed, :meth:`evaluate` per frequency."""

    def __init__(self, system, modal_system):
        """``system``: the CoupledSystem; ``modal_system``: its wheelset ModalSystem
        (:func:`corrcore.simulation.coupled.wheelset_matrices` ``.system``) for G, C and K_sigma."""
        s = system
        self.kind = s.params.wheelset_model
        self.spin_ref = float(s.spin)
        self.r0 = float(s.params.speed / s.spin)
        self.M = np.asarray(s.M, float)
        self.D_ref = np.asarray(s.Dw, float)
        self.K_ref = np.asarray(s.Kw, float)
        self.rotating = self.kind != "nonrotating"
        self.G = np.asarray(modal_system.G, float)
        self.CK = np.asarray(modal_system.C + modal_system.K_sigma, float)
        rows_in, rows_d, rows_v = [], [], []
        for c, fr in enumerate(s.frames):
            P, Pp, Th = s.Pw[c], s.Pphi[c] / self.spin_ref, s.Th[c]
            px, pn, pt = P[0], fr.ny * P[1] + fr.nz * P[2], fr.nz * P[1] - fr.ny * P[2]
            th = fr.ny * Th[0] + fr.nz * Th[1]
            rows_in.append(np.vstack([px, pn, pt, th]))
            zero = np.zeros_like(px)
            # convective rows per unit spin (Pphi / Omega); vertical part already removed by assemble
            cx, ct = Pp[0], fr.nz * Pp[1] - fr.ny * Pp[2]
            rows_d.append((np.vstack([pn, pt, zero, zero, zero]), np.vstack([zero, zero, cx, ct, zero])))
            rows_v.append(np.vstack([zero, zero, px, pt, th]))
        self.B = np.hstack([r.T for r in rows_in])                       # (Nw, 8)
        self.C_disp = np.vstack([d for d, _ in rows_d])                  # (10, Nw)
        self.C_conv = np.vstack([cv for _, cv in rows_d])                # (10, Nw), per unit spin
        self.C_vel = np.vstack(rows_v)                                   # (10, Nw), times i W

    def matrices(self, speed: float):
        """(M, D, K, spin) at ``speed`` (m/s)."""
        spin = speed / self.r0
        D, K = self.D_ref.copy(), self.K_ref.copy()
        if self.rotating:
            D -= 2.0 * (spin - self.spin_ref) * self.G
            K += (spin ** 2 - self.spin_ref ** 2) * self.CK
        d = np.abs(np.diag(K))
        reg = 1e-9 * d.max()
        K[np.diag_indices_from(K)] += np.where(d < reg, reg, 0.0)
        return self.M, D, K, spin

    def eigen(self, speed: float):
        """(poles (nr,), a (10, nr), b (10, nr), inputs (nr, 8)) at ``speed``: the state matrix of every
        uncoupled block diagonalised, H(W) = sum_r (a_r + i W b_r) inputs_r / (i W - pole_r)."""
        M, D, K, spin = self.matrices(speed)
        Cd = self.C_disp + spin * self.C_conv
        poles, A, Bv, IN = [], [], [], []
        for idx in _blocks(M - np.diag(np.diag(M)), D, K):
            m = idx.size
            Mi = np.linalg.inv(M[np.ix_(idx, idx)])
            S = np.zeros((2 * m, 2 * m))
            S[:m, m:] = np.eye(m)
            S[m:, :m] = -Mi @ K[np.ix_(idx, idx)]
            S[m:, m:] = -Mi @ D[np.ix_(idx, idx)]
            lam, V = np.linalg.eig(S)
            Vi = np.linalg.inv(V)
            top = V[:m]
            poles.append(lam)
            A.append(Cd[:, idx] @ top)
            Bv.append(self.C_vel[:, idx] @ top)
            IN.append(Vi[:, m:] @ Mi @ self.B[idx])
        return np.concatenate(poles), np.hstack(A), np.hstack(Bv), np.vstack(IN)

    def modes(self, speed: float, symmetric: bool = False, eigen=None):
        """Modal data at ``speed`` for :meth:`evaluate`: (poles (nr,), A (nr, n_out), B (nr, n_out),
        symmetric) with H(W) = sum_r (A_r + i W B_r) / (i W - pole_r), the columns of A and B the
        entries of (2, 5, 2, 4) (contact, output, contact, input) flattened, or with ``symmetric`` the
        (5, 4) response of contact 0 to the mirror-symmetric pair of forces (contact 1's = MIRROR f).
        ``eigen``: :meth:`eigen` at that speed, if already computed."""
        from corrcore.growth.moving_track import MIRROR
        lam, a, b, inp = eigen if eigen is not None else self.eigen(speed)
        if symmetric:
            inp = inp[:, :4] + inp[:, 4:] * MIRROR[None, :]
            a, b = a[:5], b[:5]
        outer = lambda rows: (rows.T[:, :, None] * inp[:, None, :]).reshape(lam.size, -1)   # noqa: E731
        return lam, np.ascontiguousarray(outer(a)), np.ascontiguousarray(outer(b)), symmetric

    @staticmethod
    def evaluate(modes, omega) -> np.ndarray:
        """H at the frequencies ``omega`` (rad/s) from :meth:`modes`: (n_w, 2, 5, 2, 4), or
        (n_w, 5, 4) for the symmetric form."""
        from corrcore.growth._kernels import modal_sum
        poles, A, B, symmetric = modes
        w = np.ascontiguousarray(np.asarray(omega, float).reshape(-1))
        H = modal_sum(w, poles, A, B, np.empty((w.size, A.shape[1]), complex))
        return H.reshape((w.size, 5, 4) if symmetric else (w.size, 2, 5, 2, 4))
