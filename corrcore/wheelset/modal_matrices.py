"""Constant modal matrices of the rotating solid of revolution, one harmonic block at a time.

Implements the cylindrical-harmonic forms of docs/theory.md, section 4 for the paper's
    Jt = int rho Phi^T J Phi dV                          (paper eq. 5)
    Et = int rho Phi^T E Phi dV                          (paper eq. 8)
    Lt = int rho Phi^T E u dV                            (paper eq. 11)
    Gt = int rho sum_i (dPhi^T/du_i)(J u)_i Phi dV       (paper eq. 29)
    Ct = Gt Gt + Gt Jt - Jt Gt - Jt Jt - Et              (paper eq. 40)
with <f, g> = int rho f g r dr dy over the meridional section.

Block ordering: harmonic n = 0 holds [axial-family modes..., torsion-family modes...];
a harmonic n >= 1 holds [c-family modes..., s-family modes...] with the same meridional shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg import block_diag

from corrcore.wheelset.modes import HarmonicModes


def _components(shapes: np.ndarray):
    return shapes[0::3], shapes[1::3], shapes[2::3]  # U_r, U_phi, U_y: (n_nodes, m)


def inner_products(ms: sp.spmatrix, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """P[i, j] = <U_i^a, U_j^b> for components i, j in (r, phi, y): array (3, 3, m_a, m_b)."""
    ca = _components(a)
    msb = [ms @ c for c in _components(b)]
    return np.array([[ai.T @ bj for bj in msb] for ai in ca])


@dataclass(frozen=True)
class HarmonicBlock:
    """Modal matrices of one harmonic (square, size = number of modal coordinates of the block).

    omega: natural frequencies (rad/s) of the block's coordinates; K = diag(omega^2);
    G, J antisymmetric; E, C symmetric; L the centrifugal load vector; K_sigma the stress stiffening
    per (rad/s)^2 (zero if not computed).
    """

    harmonic: int
    omega: np.ndarray
    G: np.ndarray
    J: np.ndarray
    E: np.ndarray
    L: np.ndarray
    K_sigma: np.ndarray

    @property
    def K(self) -> np.ndarray:
        """Modal stiffness Kt = diag(omega_k^2), (rad/s)^2."""
        return np.diag(self.omega ** 2)

    @property
    def C(self) -> np.ndarray:
        """Ct = Gt Gt + Gt Jt - Jt Gt - Jt Jt - Et (paper eq. 40)."""
        g, j = self.G, self.J
        return g @ g + g @ j - j @ g - j @ j - self.E


def block_n0(ms, axial: HarmonicModes, torsion: HarmonicModes, radius: np.ndarray) -> dict:
    """G, J, E, L of the n = 0 block [axial..., torsion...] (weight 2 pi)."""
    w = 2 * np.pi
    pa = inner_products(ms, axial.shapes, axial.shapes)
    pt = inner_products(ms, torsion.shapes, torsion.shapes)
    pat = inner_products(ms, axial.shapes, torsion.shapes)
    ma, mt = axial.shapes.shape[1], torsion.shapes.shape[1]
    size = ma + mt
    g = np.zeros((size, size))
    g[:ma, ma:] = w * pat[0, 1]          # Gt[a, t] = 2 pi <U_r^a, T^t>
    g[ma:, :ma] = -g[:ma, ma:].T
    j = np.zeros((size, size))
    j[:ma, ma:] = -w * pat[0, 1]         # Jt[a, t] = -2 pi <U_r^a, T^t>
    j[ma:, :ma] = -j[:ma, ma:].T
    e = np.zeros((size, size))
    e[:ma, :ma] = w * pa[0, 0]
    e[ma:, ma:] = w * pt[1, 1]
    lt = np.zeros(size)
    lt[:ma] = w * (_components(axial.shapes)[0].T @ (ms @ radius))   # Lt[a] = 2 pi <U_r^a, r>
    return dict(G=g, J=j, E=e, L=lt)


def block_n(ms, modes: HarmonicModes) -> dict:
    """G, J, E, L of a harmonic n >= 1 block [c..., s...] (weight pi)."""
    n, w = modes.harmonic, np.pi
    p = inner_products(ms, modes.shapes, modes.shapes)
    m = modes.shapes.shape[1]
    g_cs = -w * (n * p[0, 0] + p[1, 0] + p[0, 1] + n * p[1, 1] + n * p[2, 2])
    j_cs = w * (p[0, 1] + p[1, 0])
    e_cc = w * (p[0, 0] + p[1, 1])
    z = np.zeros((m, m))
    g = np.block([[z, g_cs], [-g_cs.T, z]])
    j = np.block([[z, j_cs], [-j_cs.T, z]])
    e = np.block([[e_cc, z], [z, e_cc]])
    return dict(G=g, J=j, E=e, L=np.zeros(2 * m))


def stress_stiffening_block(kg_full: sp.spmatrix, shapes_list: list[np.ndarray]) -> np.ndarray:
    """Block-diagonal projection Phi^T K_sigma Phi over the families of one harmonic block."""
    blocks = [s.T @ (kg_full @ s) for s in shapes_list]
    return block_diag(*blocks)
