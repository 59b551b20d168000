"""Centrifugal prestress and its geometric stiffness (the stress stiffening that eq. 39 omits).

A body spinning at Omega about y carries the body force rho Omega^2 r e_r. Its static, axisymmetric
(n = 0) response at unit Omega^2 gives the stress field sigma_1 (Pa per (rad/s)^2). The geometric
stiffness of that field, per harmonic (:func:`corrcore.wheelset.elements.geometric_stiffness_matrices`),
projected on the free modes, is Kt_sigma: the stiffness of the rotating model becomes
Kt + Omega^2 (Ct + Kt_sigma) (Eulerian) or Kt + Omega^2 (Kt_sigma - Et) (Lagrangian).
It is the same for the c and s families of a harmonic, so it commutes with the Eulerian
transformation B(t) and keeps the Eulerian/Lagrangian equivalence (docs/theory.md, section 4).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from corrcore.wheelset import elements as el
from corrcore.wheelset.assembly import HarmonicFE, assemble, axis_transformation


def centrifugal_load(fe: HarmonicFE) -> np.ndarray:
    """Consistent nodal load (3 n_nodes,) of the body force rho r e_r at Omega = 1 rad/s, N."""
    q = fe.quadrature
    fe_r = 2 * np.pi * fe.material.density * np.einsum("ega,eg->ea", q.N, q.r * q.dv)
    f = np.zeros(fe.n_dofs)
    np.add.at(f, 3 * fe.mesh.elements, fe_r)
    return f


def centrifugal_displacement(fe: HarmonicFE) -> np.ndarray:
    """Static n = 0 displacement (3 n_nodes,) under the unit-Omega^2 centrifugal load, m per (rad/s)^2.

    The load has no axial resultant, so fixing the axial translation (one U_y) changes nothing
    but removes the rigid-body singularity.
    """
    t = axis_transformation(fe.mesh, 0)
    keep_rows = np.flatnonzero(np.arange(fe.n_dofs) % 3 != 1)  # axisymmetric family: U_r, U_y
    t = t[:, np.unique(t[keep_rows].indices)]
    pinned_dof = 2  # U_y of node 0
    col = t[pinned_dof].indices[0]
    t = t[:, np.setdiff1d(np.arange(t.shape[1]), [col])]
    k = (t.T @ fe.stiffness(0) @ t).tocsc()
    u_red = spla.spsolve(k, t.T @ centrifugal_load(fe))
    return t @ u_red


def centrifugal_stress(fe: HarmonicFE) -> np.ndarray:
    """Prestress (rr, phiphi, yy, ry) at the Gauss points (n_el, 9, 4), Pa per (rad/s)^2."""
    return fe.stress(centrifugal_displacement(fe), n=0)


def geometric_stiffness(fe: HarmonicFE, n: int, stress: np.ndarray) -> sp.csr_matrix:
    """Full geometric stiffness of harmonic n for ``stress`` at the Gauss points, N/m per (rad/s)^2."""
    kg = el.geometric_stiffness_matrices(fe.quadrature, n, stress)
    return assemble(fe.dof_map, kg, fe.n_dofs)
