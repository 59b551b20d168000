"""The assembled cyclic track: two modal rails and N modal sleepers coupled by discrete railpads.

Geometry. Sleeper j (j = 0 .. N-1) lies at x_j = j * d (d = sleeper spacing), so midspan of bay j is
at x = (j + 1/2) d; the cyclic length is L = N d and x is understood modulo L. Rail 0 is at
y = +a (left, looking along +x), rail 1 at y = -a.

Generalised coordinates q (all substructure modes are mass-normalised, so the mass matrix is I):

    q = [ rail 0: vertical | lateral | torsion ,  rail 1: vertical | lateral | torsion ,
          sleeper 0: vertical modes | lateral ,  sleeper 1: ... ,  sleeper N-1: ... ]

Within each rail motion the modes are sorted by frequency (see ``TrackModel.rail_modes``); the
sleeper's vertical modes start with the two rigid ones (bounce, roll), then the flexible ones.

Equations of motion (substructuring of paper section 2, docs/theory.md, section 1):

    q'' + C q' + K q = Q,      K = diag(omega^2) + K_pad + K_ballast,   C likewise,

with railpad forces from the relative displacement rail foot - sleeper seat at every rail seat,
delta = B q, delta = (u_z, u_y at the foot, twist) - (u_z, u_y, beta) of the sleeper, and
K_pad = sum_seats B^T diag(k_z, k_y, k_phi) B (pads in series with the residual flexibility of the
truncated rail modes, :meth:`TrackModel.pad_coefficients`). A force F = (F_y, F_z) on the railhead of rail r at
(x, lateral offset e) enters as Q = R(x, e)^T F with R from :meth:`TrackModel.head_rows`.
The railhead displacement there is R q plus the static residual of the truncated rail modes,
``residual_flexibility() @ F``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from corrcore.errors import InputError
from corrcore.results import Result
from corrcore.track.parameters import RailPad, RailSection, TrackParameters
from corrcore.track.rail import (
    LATERAL,
    TORSION,
    VERTICAL,
    RailheadModes,
    RailModes,
    foot_coefficients,
    head_coefficients,
    rail_modes,
    railhead_modes,
    railhead_rows,
    residual_pairs,
)
from corrcore.track.sleeper import SleeperModes, sleeper_modes


@dataclass
class TrackModel:
    """Modal model of the cyclic track. Build with :func:`build_track`."""

    params: TrackParameters
    rail: RailModes
    sleeper: SleeperModes

    # ---- sizes and index blocks ----------------------------------------------------------------
    @property
    def n_bays(self) -> int:
        return self.params.n_bays

    @property
    def spacing(self) -> float:
        return self.params.sleeper.spacing

    @property
    def length(self) -> float:
        return self.params.cyclic_length

    @property
    def n_rail(self) -> int:
        return self.rail.count

    @property
    def n_sleeper(self) -> int:
        return self.sleeper.count

    @property
    def n_dof(self) -> int:
        return 2 * self.n_rail + self.n_bays * self.n_sleeper

    def rail_block(self, rail: int) -> slice:
        """Slice of q holding the modal coordinates of rail 0 or 1."""
        _check_rail(rail)
        return slice(rail * self.n_rail, (rail + 1) * self.n_rail)

    def sleeper_block(self, j: int) -> slice:
        start = 2 * self.n_rail + j * self.n_sleeper
        return slice(start, start + self.n_sleeper)

    @property
    def sleeper_positions(self) -> np.ndarray:
        """x of the sleepers (rail seats), m."""
        return np.arange(self.n_bays) * self.spacing

    # ---- rows at points of the railhead --------------------------------------------------------
    def head_rows_local(self, x, y_offset: float = 0.0, derivative: int = 0) -> np.ndarray:
        """Rows over ONE rail's modal coordinates: array (len(x), 2, n_rail) giving the railhead
        (lateral u_y, vertical u_z) displacement at x (m) and lateral offset y_offset (m) on the head.
        ``derivative`` = 1 gives their x-derivatives."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        lat = self.rail.rows(x, head_coefficients(self.rail.section, "lateral", y_offset), derivative)
        ver = self.rail.rows(x, head_coefficients(self.rail.section, "vertical", y_offset), derivative)
        return np.stack([lat, ver], axis=1)

    @cached_property
    def railhead_modes(self) -> RailheadModes:
        """One rail's modes as plain arrays (the same for both rails) for :meth:`railhead_rows` and
        the numba kernel :func:`corrcore.track._kernels.railhead_rows`."""
        return railhead_modes(self.rail)

    def railhead_rows(self, x: float, y_offset: float = 0.0) -> np.ndarray:
        """Rows (5, n_rail) over ONE rail's modal coordinates of the railhead point (x, y_offset):
        (u_x, u_y, u_z, theta_y, theta_z), corrcore.track.rail "Rail kinematics"."""
        return railhead_rows(self.railhead_modes, float(x), float(y_offset))

    def head_rows(self, rail: int, x: float, y_offset: float = 0.0) -> np.ndarray:
        """Rows (2, n_dof): railhead (u_y, u_z) of ``rail`` at x, offset y_offset, in terms of q."""
        out = np.zeros((2, self.n_dof))
        out[:, self.rail_block(rail)] = self.head_rows_local([x], y_offset)[0]
        return out

    def generalised_force(self, rail: int, x: float, force, y_offset: float = 0.0) -> np.ndarray:
        """Q = R^T F for a railhead force F = (F_y, F_z) (N) on ``rail`` at (x, y_offset)."""
        return self.head_rows(rail, x, y_offset).T @ np.asarray(force, dtype=float)

    def rail_displacement(self, q, rail: int, x: float, y_offset: float = 0.0, force=None) -> np.ndarray:
        """Railhead displacement (u_y, u_z) in m; with ``force`` (the force acting there), the
        residual flexibility of the truncated rail modes is added."""
        u = self.head_rows_local([x], y_offset)[0] @ np.asarray(q)[self.rail_block(rail)]
        if force is not None:
            u = u + self.residual_flexibility(y_offset, y_offset) @ np.asarray(force, dtype=float)
        return u

    def rail_velocity(self, qdot, rail: int, x: float, y_offset: float = 0.0) -> np.ndarray:
        """Railhead velocity (u_y', u_z') in m/s of the material point at (x, y_offset), from q'."""
        return self.head_rows_local([x], y_offset)[0] @ np.asarray(qdot)[self.rail_block(rail)]

    def twist_rows_local(self, x) -> np.ndarray:
        """Rows (len(x), n_rail) of the rail twist phi (rad, about +x) over one rail's coordinates."""
        return self.rail.rows(np.atleast_1d(x), (0.0, 0.0, 1.0))

    def point_forces(self, points) -> np.ndarray:
        """Generalised force Q (n_dof) of several railhead forces.

        ``points``: iterable of (rail, x, y_offset, (F_y, F_z)), forces in N at positions in m,
        e.g. the two wheel-rail contact forces of a wheelset at x_c(t)."""
        Q = np.zeros(self.n_dof)
        for rail, x, e, F in points:
            blk = self.rail_block(rail)
            Q[blk] += self.head_rows_local([x], e)[0].T @ np.asarray(F, dtype=float)
        return Q

    # ---- residual flexibility of the truncated rail modes --------------------------------------
    @cached_property
    def _residual_pairs(self):
        p = self.params
        return [residual_pairs(p.rail, self.length, p.rail_max_frequency_hz, m) for m in (VERTICAL, LATERAL, TORSION)]

    def residual_motion(self, dx) -> np.ndarray:
        """Static residual R_m(dx) (per motion: vertical, lateral, torsion) of the left-out modes."""
        dx = np.atleast_1d(np.asarray(dx, dtype=float))
        return np.array([np.cos(np.outer(dx, k)) @ w for k, w in self._residual_pairs])

    def residual_flexibility(self, y_offset_out: float = 0.0, y_offset_in: float = 0.0,
                             dx: float = 0.0) -> np.ndarray:
        """2x2 static flexibility (m/N), rows (u_y, u_z) at the output, columns (F_y, F_z) at the
        input, of the rail modes above ``rail_max_frequency_hz``; dx = x_out - x_in on one rail."""
        R = self.residual_motion([dx])[:, 0]
        sec = self.rail.section
        out = np.zeros((2, 2))
        for i, d_out in enumerate(("lateral", "vertical")):
            co = head_coefficients(sec, d_out, y_offset_out)
            for j, d_in in enumerate(("lateral", "vertical")):
                ci = head_coefficients(sec, d_in, y_offset_in)
                out[i, j] = sum(a * b * r for a, b, r in zip(co, ci, R))
        return out

    def pad_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Effective railpad stiffness and damping (vertical, lateral, rotational) in N/m, N s/m,
        N m/rad, N m s/rad: each pad in series with the static residual flexibility R of the
        truncated rail modes at the rail seat (its own point), k_eff = k / (1 + R k),
        c_eff = c / (1 + R k)^2 (first order in omega R c, which is < 0.05 up to 3 kHz for Table 1).
        This is the static (residual-flexibility) correction of the rail truncation at the pads."""
        return pad_in_series(self.params.pad, self.rail.section, self.residual_motion([0.0])[:, 0])

    # ---- assembled matrices ------------------------------------------------------------------
    def seat_operator(self) -> np.ndarray:
        """B: (2 rails, N sleepers, 3, n_dof), pad relative displacement (z, y, twist) = B q."""
        N, nr = self.n_bays, self.n_rail
        B = np.zeros((2, N, 3, self.n_dof))
        x = self.sleeper_positions
        foot = foot_coefficients(self.rail.section)
        rows = np.stack([self.rail.rows(x, c) for c in foot], axis=1)      # (N, 3, n_rail)
        for r in range(2):
            for j in range(N):
                B[r, j, :, r * nr:(r + 1) * nr] = rows[j]
                B[r, j, :, self.sleeper_block(j)] = -self.sleeper.seat_rows[r]
        return B

    @cached_property
    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(K, C) of q'' + C q' + K q = Q; the mass matrix is the identity."""
        kp, cp = self.pad_coefficients()
        B = self.seat_operator().reshape(-1, 3, self.n_dof)
        Bf = B.reshape(-1, self.n_dof)
        K = Bf.T @ (np.tile(kp, B.shape[0])[:, None] * Bf)
        C = Bf.T @ (np.tile(cp, B.shape[0])[:, None] * Bf)
        zeta = self.params.rail.loss_factor / 2.0
        om = self.rail.omega
        for r in range(2):
            s = self.rail_block(r)
            K[s, s] += np.diag(om**2)
            C[s, s] += np.diag(2 * zeta * om)
        for j in range(self.n_bays):
            s = self.sleeper_block(j)
            K[s, s] += self.sleeper.K
            C[s, s] += self.sleeper.C
        return 0.5 * (K + K.T), 0.5 * (C + C.T)

    def state_space(self) -> np.ndarray:
        """A of x' = A x + [0; Q] with x = [q; q'] (2 n_dof)."""
        K, C = self.matrices
        n = self.n_dof
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -K
        A[n:, n:] = -C
        return A

    def static_deflection(self, rail: int, x: float, force, y_offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Static solution K q = R^T F for a railhead force F = (F_y, F_z) N at (x, y_offset).

        Returns (q, u) with u = (u_y, u_z) under the load including the residual flexibility."""
        K, _ = self.matrices
        q = np.linalg.solve(K, self.generalised_force(rail, x, force, y_offset))
        return q, self.rail_displacement(q, rail, x, y_offset, force=force)

    def undamped_modes(self) -> TrackModes:
        """Natural frequencies (Hz) of the assembled undamped track, the equivalent viscous damping
        ratio of each mode zeta = phi^T C phi / (2 omega) (uncoupled-mode estimate) and the modes
        (columns). Used to locate resonances the damping hides, e.g. the full-track resonance.
        Unpacks as ``f, zeta, shapes = model.undamped_modes()``."""
        K, C = self.matrices
        lam, vec = np.linalg.eigh(K)
        om = np.sqrt(np.maximum(lam, 0.0))
        zeta = np.einsum("ij,ik,kj->j", vec, C, vec) / np.where(om > 0, 2 * om, np.inf)
        return TrackModes(om / (2 * np.pi), zeta, vec)

    def summary(self) -> dict:
        v, l, t = self.rail.motions
        return {"n_bays": self.n_bays, "cyclic_length_m": self.length, "n_dof": self.n_dof,
                "rail_modes": {"vertical": v.count, "lateral": l.count, "torsion": t.count},
                "sleeper_modes": self.n_sleeper, "flexible_sleepers": self.params.sleeper.flexible}


@dataclass
class TrackModes(Result):
    """Undamped modes of the assembled track: frequency_hz (Hz), damping_ratio (estimate, -), shapes
    (columns in q). to_dict / save / load: :class:`corrcore.results.Result`."""

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray

    def __iter__(self):
        return iter((self.frequency_hz, self.damping_ratio, self.shapes))


def pad_in_series(pad: RailPad, section: RailSection, residual) -> tuple[np.ndarray, np.ndarray]:
    """Pad stiffness and damping (vertical, lateral, rotational) in series with the static residual
    ``residual`` = (R_v, R_l, R_t) of the truncated rail modes at the rail seat (m/N, m/N,
    rad/(N m)): R_seat = (R_v, R_l + h_f^2 R_t, R_t) at the foot, k_eff = k / (1 + R k),
    c_eff = c / (1 + R k)^2 (see :meth:`TrackModel.pad_coefficients`)."""
    k = np.array([pad.stiffness_vertical, pad.stiffness_lateral, pad.stiffness_rotational])
    c = np.array([pad.damping_vertical, pad.damping_lateral, pad.damping_rotational])
    Rv, Rl, Rt = residual
    h_f = section.foot_below_shear_centre
    g = 1.0 + np.array([Rv, Rl + h_f**2 * Rt, Rt]) * k
    return k / g, c / g**2


def _check_rail(rail):
    if rail not in (0, 1):
        raise InputError(f"rail = {rail!r} is not valid: use 0 (at y = +a, left) or 1 (at y = -a, right)")


def build_track(params: TrackParameters | None = None) -> TrackModel:
    """Build the cyclic track model (rail modes in closed form, sleeper modes by FE)."""
    p = TrackParameters() if params is None else params
    if not isinstance(p, TrackParameters):
        raise InputError(f"params must be a TrackParameters, got {type(p).__name__}")
    rail = rail_modes(p.rail, p.cyclic_length, p.rail_max_frequency_hz)
    sl = sleeper_modes(p.sleeper, p.ballast, p.sleeper_max_frequency_hz)
    return TrackModel(p, rail, sl)
