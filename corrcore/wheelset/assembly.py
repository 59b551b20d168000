"""Sparse assembly of the harmonic FE matrices and the axis conditions.

DOF numbering of the full system: node-major, 3 DOFs per node (U_r, U_phi, U_y), so DOF
3 * node + component. The axis conditions on r = 0 (docs/theory.md, section 4) are imposed by a sparse
transformation u_full = T u_reduced:

    n = 0:  U_r = U_phi = 0;     n = 1:  U_y = 0 and U_phi = -U_r;     n >= 2:  U_r = U_phi = U_y = 0.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from corrcore.wheelset import elements as el
from corrcore.wheelset.mesh import MeridionalMesh

N_COMPONENTS = 3  # U_r, U_phi, U_y


def assemble(connectivity: np.ndarray, element_matrices: np.ndarray, size: int) -> sp.csr_matrix:
    """Sum element matrices (n_el, k, k) into a (size, size) sparse matrix by DOF map (n_el, k)."""
    k = connectivity.shape[1]
    rows = np.repeat(connectivity, k, axis=1).ravel()
    cols = np.tile(connectivity, (1, k)).ravel()
    return sp.csr_matrix((element_matrices.ravel(), (rows, cols)), shape=(size, size))


def axis_transformation(mesh: MeridionalMesh, n: int) -> sp.csr_matrix:
    """T (3 n_nodes, n_reduced): full DOFs from the free DOFs of harmonic n (module docstring)."""
    n_full = N_COMPONENTS * mesh.n_nodes
    on_axis = np.isclose(mesh.nodes[:, 0], 0.0, atol=1e-12)
    keep = np.ones((mesh.n_nodes, N_COMPONENTS), bool)
    if n == 0:
        keep[on_axis, 0:2] = False
    elif n == 1:
        keep[on_axis, 1:3] = False  # U_phi follows U_r; U_y = 0
    else:
        keep[on_axis, :] = False
    free = np.flatnonzero(keep.ravel())
    rows, cols, vals = list(free), list(range(len(free))), [1.0] * len(free)
    if n == 1:
        col_of = -np.ones(n_full, int)
        col_of[free] = np.arange(len(free))
        axis_nodes = np.flatnonzero(on_axis)
        rows += list(3 * axis_nodes + 1)
        cols += list(col_of[3 * axis_nodes])
        vals += [-1.0] * len(axis_nodes)
    return sp.csr_matrix((vals, (rows, cols)), shape=(n_full, len(free)))


class HarmonicFE:
    """FE matrices of a meshed solid of revolution, per circumferential harmonic.

    ``stiffness(n)`` and ``mass(n)`` are the full 3-DOF-per-node matrices (weight pi or 2 pi
    included), ``scalar_mass`` the (n_nodes, n_nodes) matrix of <f, g> = int rho f g r dr dy.
    """

    def __init__(self, mesh: MeridionalMesh):
        self.mesh = mesh
        self.material = mesh.geometry.material
        self.quadrature = el.ElementQuadrature(*mesh.element_bounds())
        self._d = el.elasticity_matrix(self.material.youngs_modulus, self.material.poisson_ratio)
        self._stiffness: dict[int, sp.csr_matrix] = {}
        self._element_stiffness: dict[int, np.ndarray] = {}
        self.dof_map = (N_COMPONENTS * mesh.elements[:, :, None] + np.arange(N_COMPONENTS)).reshape(
            mesh.n_elements, 9 * N_COMPONENTS)

    @property
    def n_dofs(self) -> int:
        return N_COMPONENTS * self.mesh.n_nodes

    @cached_property
    def scalar_mass(self) -> sp.csr_matrix:
        me = el.scalar_mass_matrices(self.quadrature, self.material.density)
        return assemble(self.mesh.elements, me, self.mesh.n_nodes)

    def mass(self, n: int) -> sp.csr_matrix:
        """Consistent mass matrix of harmonic n (3 DOFs per node), kg (per unit modal amplitude)."""
        return el.harmonic_weight(n) * sp.kron(self.scalar_mass, sp.identity(N_COMPONENTS), format="csr")

    def element_stiffness(self, n: int) -> np.ndarray:
        """Element stiffness matrices of harmonic n, (n_el, 27, 27), N/m (cached)."""
        if n not in self._element_stiffness:
            self._element_stiffness[n] = el.stiffness_matrices(self.quadrature, n, self._d)
        return self._element_stiffness[n]

    def stiffness(self, n: int) -> sp.csr_matrix:
        """Stiffness matrix of harmonic n (3 DOFs per node), N/m (cached)."""
        if n not in self._stiffness:
            self._stiffness[n] = assemble(self.dof_map, self.element_stiffness(n), self.n_dofs)
        return self._stiffness[n]

    def strain_energy_by_element(self, n: int, shapes: np.ndarray) -> np.ndarray:
        """Strain energy of each element for each shape column: (n_el, m), J per unit amplitude^2."""
        ue = shapes[self.dof_map]  # (n_el, 27, m)
        return 0.5 * np.einsum("eam,eab,ebm->em", ue, self.element_stiffness(n), ue, optimize=True)

    def stress(self, u_full: np.ndarray, n: int = 0) -> np.ndarray:
        """Stresses (rr, phiphi, yy, ry) at the Gauss points (n_el, 9, 4), Pa, of an n = 0 field."""
        b = el.strain_from_gradient(self.quadrature.gradient_operator(n))  # (n_el, 9, 6, 27)
        eps = np.einsum("egib,eb->egi", b, u_full[self.dof_map])
        sig = eps @ self._d.T
        return sig[..., [0, 1, 2, 3]]
