"""Fourier-harmonic axisymmetric Q9 elements (solid of revolution, harmonic n).

A c-family displacement of harmonic n (docs/theory.md, section 4), in cylindrical components about the
spin axis y:

    u_r = U_r(r, y) cos(n phi),   u_phi = U_phi(r, y) sin(n phi),   u_y = U_y(r, y) cos(n phi)

Degrees of freedom per node, in this order: (U_r, U_phi, U_y). For n = 0 the same formulas hold with
every trigonometric factor replaced by 1 (U_phi is then the torsional displacement along e_phi).

The displacement gradient in the local orthonormal basis (e_r, e_phi, e_y), H[i, j] = du_i/dx_j, with
the trigonometric factors taken out, is

    H_rr = dU_r/dr          H_rphi = (-n U_r - U_phi)/r    H_ry = dU_r/dy
    H_phir = dU_phi/dr      H_phiphi = (n U_phi + U_r)/r   H_phiy = dU_phi/dy
    H_yr = dU_y/dr          H_yphi = -n U_y / r            H_yy = dU_y/dy

Strains (engineering shear) are its symmetric part; the geometric stiffness of a prestress sigma
(axisymmetric: sigma_rr, sigma_phiphi, sigma_yy, sigma_ry) is sum_k H[k, :] sigma H[k, :]^T.
Circumferential integration gives the weight pi for n >= 1 and 2 pi for n = 0.
"""

from __future__ import annotations

import numpy as np

# Local node positions (xi along r, eta along y) as integer offsets: corners, mid-sides, centre.
Q9_LOCAL = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, -1], [1, 0], [0, 1], [-1, 0], [0, 0]])

_G3 = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_W3 = np.array([5.0, 8.0, 5.0]) / 9.0


def _lagrange2(s):
    """Quadratic Lagrange polynomials at nodes -1, 0, 1 and their derivatives; shape (3, ...)."""
    s = np.asarray(s, float)
    values = np.stack([0.5 * s * (s - 1), 1 - s * s, 0.5 * s * (s + 1)])
    derivs = np.stack([s - 0.5, -2 * s, s + 0.5])
    return values, derivs


def shape_functions(xi, eta):
    """Q9 shape functions N and their local derivatives dN/dxi, dN/deta at points; each (..., 9)."""
    lx, dlx = _lagrange2(xi)
    ly, dly = _lagrange2(eta)
    a = Q9_LOCAL[:, 0] + 1
    b = Q9_LOCAL[:, 1] + 1
    n = np.moveaxis(lx[a] * ly[b], 0, -1)
    n_xi = np.moveaxis(dlx[a] * ly[b], 0, -1)
    n_eta = np.moveaxis(lx[a] * dly[b], 0, -1)
    return n, n_xi, n_eta


def gauss_points_3x3():
    """3 x 3 Gauss-Legendre points (xi, eta) and weights, 9 each."""
    xi, eta = np.meshgrid(_G3, _G3, indexing="ij")
    w = np.outer(_W3, _W3)
    return xi.ravel(), eta.ravel(), w.ravel()


def harmonic_weight(n: int) -> float:
    """Integral of cos^2(n phi) over a turn: 2 pi for n = 0, pi otherwise."""
    return 2 * np.pi if n == 0 else np.pi


class ElementQuadrature:
    """Shape functions at the Gauss points of every element of a mesh of axis-aligned rectangles.

    Attributes (n_el elements, 9 Gauss points, 9 nodes): ``N``, ``N_r``, ``N_y`` (n_el, 9, 9),
    ``r`` radius at the Gauss points (n_el, 9) in m, ``dv`` = r * |J| * weight (n_el, 9) in m^3 per
    radian (the meridional volume element times r).
    """

    def __init__(self, r0, r1, y0, y1):
        xi, eta, w = gauss_points_3x3()
        n, n_xi, n_eta = shape_functions(xi, eta)  # (9 gp, 9 nodes)
        hr = (np.asarray(r1) - np.asarray(r0))[:, None]
        hy = (np.asarray(y1) - np.asarray(y0))[:, None]
        self.N = np.broadcast_to(n, (len(hr),) + n.shape)
        self.N_r = n_xi[None] * (2.0 / hr)[..., None]
        self.N_y = n_eta[None] * (2.0 / hy)[..., None]
        self.r = np.asarray(r0)[:, None] + 0.5 * (xi[None] + 1) * hr
        self.dv = self.r * (0.25 * hr * hy) * w[None]

    def gradient_operator(self, n: int) -> np.ndarray:
        """H as a linear map of the element DOFs: array (n_el, 9 gp, 9 components, 27 DOFs).

        Components in the order rr, rphi, ry, phir, phiphi, phiy, yr, yphi, yy (module docstring).
        """
        n_el = self.N.shape[0]
        h = np.zeros((n_el, 9, 9, 27))
        ur, uf, uy = slice(0, 27, 3), slice(1, 27, 3), slice(2, 27, 3)
        n_over_r = self.N / self.r[..., None]
        h[:, :, 0, ur] = self.N_r
        h[:, :, 1, ur] = -n * n_over_r
        h[:, :, 1, uf] = -n_over_r
        h[:, :, 2, ur] = self.N_y
        h[:, :, 3, uf] = self.N_r
        h[:, :, 4, uf] = n * n_over_r
        h[:, :, 4, ur] = n_over_r
        h[:, :, 5, uf] = self.N_y
        h[:, :, 6, uy] = self.N_r
        h[:, :, 7, uy] = -n * n_over_r
        h[:, :, 8, uy] = self.N_y
        return h


def strain_from_gradient(h: np.ndarray) -> np.ndarray:
    """Engineering strains (rr, phiphi, yy, ry, rphi, phiy) from the gradient operator (..., 9, k)."""
    return np.stack([h[..., 0, :], h[..., 4, :], h[..., 8, :],
                     h[..., 2, :] + h[..., 6, :], h[..., 1, :] + h[..., 3, :],
                     h[..., 5, :] + h[..., 7, :]], axis=-2)


def elasticity_matrix(youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """Isotropic 6 x 6 elasticity matrix for strains (rr, phiphi, yy, ry, rphi, phiy), Pa."""
    e, nu = youngs_modulus, poisson_ratio
    lam = e * nu / ((1 + nu) * (1 - 2 * nu))
    mu = e / (2 * (1 + nu))
    d = np.zeros((6, 6))
    d[:3, :3] = lam
    d[np.arange(3), np.arange(3)] += 2 * mu
    d[np.arange(3, 6), np.arange(3, 6)] = mu
    return d


def stiffness_matrices(quad: ElementQuadrature, n: int, d: np.ndarray) -> np.ndarray:
    """Element stiffness matrices (n_el, 27, 27) of harmonic n: w_n sum B^T D B dv."""
    b = strain_from_gradient(quad.gradient_operator(n))  # (n_el, 9, 6, 27)
    n_el = b.shape[0]
    b = b.reshape(n_el * 9, 6, 27)
    db = (d @ b) * quad.dv.reshape(-1, 1, 1)
    ke = np.matmul(b.transpose(0, 2, 1), db).reshape(n_el, 9, 27, 27).sum(axis=1)
    return harmonic_weight(n) * ke


def scalar_mass_matrices(quad: ElementQuadrature, density: float) -> np.ndarray:
    """Element matrices (n_el, 9, 9) of <f, g> = int rho f g r dr dy (no circumferential weight)."""
    return density * np.einsum("ega,egb,eg->eab", quad.N, quad.N, quad.dv, optimize=True)


def geometric_stiffness_matrices(quad: ElementQuadrature, n: int, stress: np.ndarray) -> np.ndarray:
    """Element geometric stiffness (n_el, 27, 27) of harmonic n for a prestress at the Gauss points.

    stress: (n_el, 9, 4) components (rr, phiphi, yy, ry), Pa. Implements
    w_n int sum_k H[k, i] sigma_ij H[k, j] dv, the stress-stiffening term of the centrifugal field.
    """
    h = quad.gradient_operator(n).reshape(quad.N.shape[0], 9, 3, 3, 27)  # [e, g, k, j, dof]
    s = np.zeros(stress.shape[:2] + (3, 3))
    s[..., 0, 0] = stress[..., 0]
    s[..., 1, 1] = stress[..., 1]
    s[..., 2, 2] = stress[..., 2]
    s[..., 0, 2] = s[..., 2, 0] = stress[..., 3]
    sh = np.einsum("egij,egkjb->egkib", s, h)
    return harmonic_weight(n) * np.einsum("egkia,egkib,eg->eab", h, sh, quad.dv, optimize=True)
