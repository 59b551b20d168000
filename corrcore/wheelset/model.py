"""The rotating flexible wheelset (or any free solid of revolution) as a modal model.

Build with :func:`build_model`. Modal coordinates are ordered block by block in increasing
harmonic n (see :mod:`corrcore.wheelset.modal_matrices`): n = 0 [axial..., torsion...], then for
each n >= 1 [c-family..., s-family...]. ``RotatingModel.coords`` describes every coordinate.

Equations (Omega = spin speed, rad/s; q Eulerian modal coordinates, p Lagrangian ones):
    Eulerian   q'' + (D - 2 Omega Gt) q' + (Kt + Omega^2 (Ct + s Kt_sigma)) q = Phi(v_c)^T F + Omega^2 Lt
                                                                              (paper eq. 39)
    Lagrangian p'' + (D + 2 Omega Jt) p' + (Kt + Omega^2 (s Kt_sigma - Et)) p = Q_p + Omega^2 Lt
                                                                              (paper eq. 4)
with s = 1 for the stress-stiffened form (default) and s = 0 for the paper's form, and the modal
damping D = diag(2 zeta omega_k) that we add (the paper gives none).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import block_diag

from corrcore.errors import InputError, check_range
from corrcore.units import KMH
from corrcore.wheelset.modal_matrices import HarmonicBlock
from corrcore.wheelset.modes import HarmonicModes

MAX_RIM_SPEED = 1000 * KMH
"""Highest rim speed Omega r_outer, m/s (1000 km/h): there the hoop stress rho v^2 of a steel ring
is 600 MPa, the yield stress of wheel steel, beyond which the linear prestressed model (eq. 39 with
the stress stiffening) means nothing. See docs/limits.md."""


MODEL_KINDS = ("rotating", "nonrotating", "rigid")
"""The wheelset model kinds of :meth:`RotatingModel.system` (the coupled run's ``wheelset_model``)."""


def max_spin(geometry) -> float:
    """Highest spin speed Omega the model supports, rad/s: MAX_RIM_SPEED / r_outer."""
    return MAX_RIM_SPEED / geometry.r_outer


DEFAULT_DAMPING_RATIO = 0.001
"""Modal damping ratio of every elastic mode (0.1 %); rigid-body modes get none. The paper gives no
value. Railway wheel modes are very lightly damped: Thompson (Railway Noise and Vibration, Elsevier
2009, ch. 5) uses modal damping ratios of about 1e-4 for the wheel's axial modes with n >= 2 nodal
diameters and 1e-3 to 1e-2 for the n = 0 and n = 1 modes that involve the axle (measured on free
wheelsets, before the rail adds its damping through the contact). 1e-3 is the one value for every mode
within that range; the growth of the paper cases against 0.05 - 1 % is in docs/simulation.md. The
coupled simulation, the receptances and the growth map all use this default."""


@dataclass(frozen=True)
class Coordinates:
    """Per-coordinate description (arrays of length N, the number of modal coordinates)."""

    harmonic: np.ndarray        # n
    family: np.ndarray          # "axial", "torsion", "c" or "s"
    shape_index: np.ndarray     # column of the meridional shape in its HarmonicModes
    omega: np.ndarray           # natural frequency, rad/s
    rigid: np.ndarray           # rigid-body mode
    name: np.ndarray            # mode name (Table 3 words for a wheelset)

    def __len__(self):
        return len(self.harmonic)

    def subset(self, mask) -> Coordinates:
        return Coordinates(*(getattr(self, f)[mask] for f in
                             ("harmonic", "family", "shape_index", "omega", "rigid", "name")))


@dataclass(frozen=True)
class ModalSystem:
    """Plain-array second-order modal system of one wheelset model (all arrays dense, SI).

    K: modal stiffness diag(omega^2), (rad/s)^2.  G, J: antisymmetric, E, C: symmetric, K_sigma:
    stress stiffening per (rad/s)^2 (zeros in the paper's form).  L: centrifugal load vector.
    D: modal damping, 1/s.  rotating: False for the non-rotating flexible model (Omega only rolls).
    blocks: (start, stop) coordinate slices of the harmonic blocks (the matrices are block-diagonal).
    """

    coords: Coordinates
    K: np.ndarray
    G: np.ndarray
    J: np.ndarray
    E: np.ndarray
    C: np.ndarray
    K_sigma: np.ndarray
    L: np.ndarray
    D: np.ndarray
    blocks: tuple[tuple[int, int], ...]
    rotating: bool = True

    @property
    def size(self) -> int:
        return len(self.coords)

    def eulerian(self, spin: float) -> tuple[np.ndarray, np.ndarray]:
        """(damping + gyroscopic, stiffness) of paper eq. 39 at spin speed ``spin`` (rad/s)."""
        if not self.rotating:
            return self.D.copy(), self.K.copy()
        return self.D - 2 * spin * self.G, self.K + spin ** 2 * (self.C + self.K_sigma)

    def lagrangian(self, spin: float) -> tuple[np.ndarray, np.ndarray]:
        """(damping + gyroscopic, stiffness) of paper eq. 4 at spin speed ``spin`` (rad/s)."""
        if not self.rotating:
            return self.D.copy(), self.K.copy()
        return self.D + 2 * spin * self.J, self.K + spin ** 2 * (self.K_sigma - self.E)

    def block_system(self, spin: float, b: int, form: str = "eulerian"):
        """(damping, stiffness) restricted to harmonic block ``b``."""
        i, j = self.blocks[b]
        sub = self._sub(slice(i, j))
        return sub.eulerian(spin) if form == "eulerian" else sub.lagrangian(spin)

    def _sub(self, idx) -> ModalSystem:
        return replace(self, coords=self.coords.subset(idx),
                       **{k: getattr(self, k)[idx][:, idx] for k in ("K", "G", "J", "E", "C", "K_sigma", "D")},
                       L=self.L[idx], blocks=((0, len(self.L[idx])),))

    def select(self, mask: np.ndarray) -> ModalSystem:
        """The system restricted to the coordinates where ``mask`` is True (blocks kept)."""
        mask = np.asarray(mask, bool)
        idx = np.flatnonzero(mask)
        new_blocks, start = [], 0
        for i, j in self.blocks:
            k = int(mask[i:j].sum())
            if k:
                new_blocks.append((start, start + k))
                start += k
        sub = self._sub(idx)
        return replace(sub, blocks=tuple(new_blocks))


@dataclass(frozen=True)
class RotatingModel:
    """Free modes and constant rotating-model matrices of a solid of revolution.

    harmonics: the HarmonicModes of every harmonic and family (meridional shapes on the FE nodes).
    blocks: the HarmonicBlock of every harmonic. coords: description of the global coordinates.
    mesh: the meridional mesh (for evaluating shapes at points). f_max_hz: modal truncation, Hz.
    """

    harmonics: tuple[HarmonicModes, ...]
    blocks: tuple[HarmonicBlock, ...]
    coords: Coordinates
    mesh: object
    f_max_hz: float
    info: dict = field(default_factory=dict)

    @property
    def geometry(self):
        return self.mesh.geometry

    @property
    def size(self) -> int:
        return len(self.coords)

    def _block_slices(self):
        out, i = [], 0
        for b in self.blocks:
            out.append((i, i + len(b.omega)))
            i += len(b.omega)
        return tuple(out)

    def system(self, model: str = "rotating", stress_stiffening: bool = True,
               damping_ratio: float = DEFAULT_DAMPING_RATIO) -> ModalSystem:
        """Plain-array modal system for ``model`` in {"rotating", "nonrotating", "rigid"}.

        rotating: eq. 39 with (default) or without stress stiffening; nonrotating: flexible, Omega = 0
        in the matrices (spin only as rolling); rigid: the 6 rigid-body coordinates, rotating terms kept.
        """
        check_range("damping_ratio", damping_ratio, 0.0, 1.0)
        if model not in MODEL_KINDS:
            raise InputError(f"model = {model!r} must be one of {', '.join(MODEL_KINDS)}")

        def diag_blocks(attr):
            return block_diag(*[getattr(b, attr) for b in self.blocks])

        omega = self.coords.omega
        d = np.diag(np.where(self.coords.rigid, 0.0, 2 * damping_ratio * omega))
        k_sigma = diag_blocks("K_sigma") if stress_stiffening else np.zeros((self.size,) * 2)
        system = ModalSystem(self.coords, np.diag(omega ** 2), diag_blocks("G"), diag_blocks("J"),
                             diag_blocks("E"), diag_blocks("C"), k_sigma,
                             np.concatenate([b.L for b in self.blocks]), d, self._block_slices(),
                             rotating=(model != "nonrotating"))
        if model == "rigid":
            system = system.select(self.coords.rigid)
        return system

    def Phi(self, r, y, phi) -> np.ndarray:
        """Mode vectors at spatial points: (n_points, 3, N) Cartesian (x, y, z) per unit coordinate.

        Point in cylindrical coordinates (r, y, phi): x = r sin(phi), z = r cos(phi); the bottom of
        a wheel (contact point) is phi = pi. Implements the c/s forms of docs/theory.md, section 4.
        """
        r = np.atleast_1d(np.asarray(r, float))
        y = np.atleast_1d(np.asarray(y, float))
        phi = np.broadcast_to(np.asarray(phi, float), r.shape)
        interp = self.mesh.interpolation_matrix(r, y)
        e_rho = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], axis=-1)   # (P, 3)
        e_phi = np.stack([np.cos(phi), np.zeros_like(phi), -np.sin(phi)], axis=-1)
        e_y = np.broadcast_to(np.array([0.0, 1.0, 0.0]), e_rho.shape)
        columns = []
        for hm in self.harmonics:
            ur, uf, uy = (interp @ hm.shapes[c::3] for c in range(3))   # (P, m)
            n = hm.harmonic
            if hm.family == "axial":
                columns.append(ur[:, None] * e_rho[..., None] + uy[:, None] * e_y[..., None])
            elif hm.family == "torsion":
                columns.append(uf[:, None] * e_phi[..., None])
            else:
                cn, sn = np.cos(n * phi)[:, None, None], np.sin(n * phi)[:, None, None]
                er, ef, ey = e_rho[..., None], e_phi[..., None], e_y[..., None]
                c_mode = cn * ur[:, None] * er + sn * uf[:, None] * ef + cn * uy[:, None] * ey
                s_mode = sn * ur[:, None] * er - cn * uf[:, None] * ef + sn * uy[:, None] * ey
                columns.append(np.concatenate([c_mode, s_mode], axis=-1))
        return np.concatenate(columns, axis=-1)

    def modes_table(self, f_max_hz: float | None = None) -> list[dict]:
        """Free modes sorted by frequency, a double (c, s) mode once with multiplicity 2:
        dicts with frequency_hz, harmonic, multiplicity, rigid, name."""
        rows = []
        for hm in self.harmonics:
            for k, f in enumerate(hm.frequency_hz):
                if f_max_hz is None or f <= f_max_hz:
                    rows.append({"frequency_hz": float(f), "harmonic": hm.harmonic,
                                 "multiplicity": hm.multiplicity, "rigid": bool(hm.rigid[k]),
                                 "name": hm.names[k]})
        rows.sort(key=lambda row: (row["frequency_hz"], row["harmonic"]))
        return rows

    def contact_Phi(self) -> np.ndarray:
        """Phi at the contact points (bottom of each wheel, phi = pi): (n_contacts, 3, N)."""
        pts = np.array(self.geometry.contact_points())
        return self.Phi(pts[:, 0], pts[:, 1], np.pi)
