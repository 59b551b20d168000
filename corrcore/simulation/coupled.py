"""Assembly of the coupled wheelset-track-contact system (issue 4, item 4) as plain arrays.

Wheelset (paper eq. 39, Eulerian coordinates q_w; unit modal mass plus optional journal masses
M = I + m_j sum_j Phi_j^T Phi_j, m_j = 0 by default: the wheelset of the Campbell diagram):
    M q_w'' + (D - 2 Omega G + D_s) q_w' + (K + Omega^2 (C + K_sigma) + K_s) q_w
        = Omega^2 L + sum_j Phi_j^T (-P/2 e_z + k_s u_ref,j) + sum_c [Phi_c^T F_c + Theta_n,c^T M_c]
with the primary suspension K_s = sum_j Phi_j^T diag(k) Phi_j, D_s likewise, at the journals j
(r = 0, y = +-journal_y), u_ref the frame attachment (the static journal position: the springs carry
no static load). 'nonrotating': Omega = 0 in the matrices; 'rigid': the 6 rigid-body modes with the
rotating terms (corrcore.wheelset ModalSystem).
Track (corrcore.track, unit modal mass): q_t'' + C q_t' + K q_t = -sum_c R_c(x_c)^T F_c, with
K = K_local + B^T k_pad B (K_local block-diagonal: rail modes and sleepers; B the rail-seat operator),
C likewise; both parts are kept in CSR for the time loop.
Contacts c = 0 (rail 0, y = +a) and 1 (rail 1, y = -a): :mod:`corrcore.simulation.kinematics.creepage`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse

from corrcore.contact import WheelRailContact
from corrcore.simulation.kinematics.creepage import (ContactFrame, RailRows, contact_frame, rail_arrays, rail_rows,
                                                     wheel_rows)
from corrcore.simulation.parameters import SimulationParameters


@dataclass
class CoupledSystem:
    """Everything the time loop needs (arrays), plus the models it came from."""

    params: SimulationParameters
    spin: float
    wheelset_names: np.ndarray
    Dw: np.ndarray
    Kw: np.ndarray
    fw_load: np.ndarray          # Omega^2 L + journal loads (without the spring reference term)
    Pj: np.ndarray               # (2, 3, Nw) journal rows
    susp_k: np.ndarray           # (3,)
    u_ref: np.ndarray            # (2, 3) frame attachment of the journal springs
    Pw: np.ndarray               # (2, 3, Nw)
    Pphi: np.ndarray             # (2, 3, Nw), already times Omega (convective term)
    Th: np.ndarray               # (2, 2, Nw)
    K_track: np.ndarray          # dense (for the static solve, tests)
    C_track: np.ndarray
    k_csr: tuple
    c_csr: tuple
    b_csr: tuple
    kp: np.ndarray
    cp: np.ndarray
    rail: RailRows
    rail_off: np.ndarray
    n_rail: int
    frames: tuple[ContactFrame, ContactFrame]
    res_nn: np.ndarray
    contact: WheelRailContact
    consts: np.ndarray
    length: float
    track: object
    Minv: np.ndarray             # inverse wheelset mass matrix (identity without journal masses)
    M: np.ndarray

    @property
    def loop_matrices(self):
        """(Dw, Kw, Gw, Gth) premultiplied by M^-1 for the time loop (Gw: force rows M^-1 Phi_c^T)."""
        Gw = np.ascontiguousarray(np.einsum("ij,cdj->cdi", self.Minv, self.Pw))
        Gth = np.ascontiguousarray(np.einsum("ij,cdj->cdi", self.Minv, self.Th))
        return (np.ascontiguousarray(self.Minv @ self.Dw), np.ascontiguousarray(self.Minv @ self.Kw), Gw, Gth)

    @property
    def fw(self) -> np.ndarray:
        """Constant generalised force on the wheelset, including the spring reference k u_ref."""
        f = self.fw_load.copy()
        for j in range(2):
            f += self.Pj[j].T @ (self.susp_k * self.u_ref[j])
        return f

    @property
    def n_wheelset(self) -> int:
        return self.Kw.shape[0]

    @property
    def n_track(self) -> int:
        return self.K_track.shape[0]

    def rail_rows(self, x: float, c: int) -> np.ndarray:
        return rail_rows(self.rail, x, self.frames[c].e)


def _csr(A, rel_tol=1e-13):
    A = np.array(A, dtype=float)
    A[np.abs(A) <= rel_tol * np.abs(A).max()] = 0.0
    m = scipy.sparse.csr_matrix(A)
    return (m.indptr.astype(np.int64), m.indices.astype(np.int64), m.data.astype(float))


def assemble(wheelset_model, track, params: SimulationParameters, contact: WheelRailContact | None = None,
             damped: bool = True) -> CoupledSystem:
    """Build the coupled system of ``params`` on a wheelset RotatingModel and a TrackModel.

    ``damped=False`` removes all viscous damping (wheelset, suspension, track) for energy checks."""
    p = params
    kind = p.wheelset_model
    ws = wheelset_matrices(wheelset_model, p, damped=damped)
    spin, Dw, Kw, fw, M, Pj, k = ws.spin, ws.D, ws.K, ws.f, ws.M, ws.Pj, ws.suspension_stiffness
    r0 = float(wheelset_model.geometry.contact_points()[0][0])
    sys = ws.system
    mask = np.asarray(wheelset_model.coords.rigid, bool) if kind == "rigid" else np.ones(wheelset_model.size, bool)
    contact = contact or WheelRailContact(friction=p.friction,
                                          **({"grid": p.fastsim_grid} if p.fastsim_grid else {}))
    a = track.params.sleeper.rail_seat_half_distance
    frames = tuple(contact_frame(c, p.conicity, contact.geometry.rail_crown_radius, a) for c in (0, 1))
    Pw, Pphi, Th = [], [], []
    rigid = np.asarray(sys.coords.rigid, bool)
    for fr in frames:
        rows = wheel_rows(wheelset_model, r0, fr.y_wheel, mask)
        Pw.append(rows.P)
        conv = rows.P_phi.copy() if kind != "nonrotating" else rows.P_phi * rigid[None, :]
        conv[2] = 0.0        # the lowest point's label shift cancels the vertical convective part
        Pphi.append(spin * conv)
        Th.append(rows.Theta)
    K, C = track.matrices
    kp, cp = track.pad_coefficients()
    B = track.seat_operator().reshape(-1, track.n_dof)
    kp_rows = np.tile(kp, B.shape[0] // 3)
    cp_rows = np.tile(cp, B.shape[0] // 3) if damped else np.zeros(B.shape[0])
    K_local = K - B.T @ (kp_rows[:, None] * B)
    C_local = (C - B.T @ (np.tile(cp, B.shape[0] // 3)[:, None] * B)) if damped else np.zeros_like(C)
    C_dense = C if damped else np.zeros_like(C)
    res_nn = []
    for fr in frames:
        R = track.residual_flexibility(fr.e, fr.e)
        nv = np.array([fr.ny, fr.nz])
        res_nn.append(float(nv @ R @ nv))
    return CoupledSystem(p, spin, np.asarray(sys.coords.name), np.ascontiguousarray(Dw), np.ascontiguousarray(Kw),
                         fw, np.ascontiguousarray(Pj), k, np.zeros((2, 3)), np.ascontiguousarray(np.array(Pw)),
                         np.ascontiguousarray(np.array(Pphi)), np.ascontiguousarray(np.array(Th)),
                         K, C_dense, _csr(K_local), _csr(C_local), _csr(B), kp_rows, cp_rows, rail_arrays(track),
                         np.array([track.rail_block(0).start, track.rail_block(1).start], np.int64), track.n_rail,
                         frames, np.array(res_nn), contact, contact.constants(), float(track.length), track,
                         np.linalg.inv(M), M)


@dataclass
class WheelsetMatrices:
    """The wheelset part of the coupled system (module docstring), SI: M q'' + D q' + K q = f.

    system: the wheelset ModalSystem (the matrices the Campbell diagram and the receptances use);
    spin: Omega, rad/s; journal_mass: kg per journal; Pj: (2, 3, Nw) journal rows;
    suspension_stiffness: (3,) N/m per journal (x, y, z), already in K (zeros without suspension)."""

    system: object
    spin: float
    journal_mass: float
    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    f: np.ndarray
    Pj: np.ndarray
    suspension_stiffness: np.ndarray


def wheelset_matrices(wheelset_model, params: SimulationParameters, damped: bool = True,
                      suspension: bool = True) -> WheelsetMatrices:
    """Wheelset matrices of the coupled run of ``params`` (paper eq. 39 plus journal masses, primary
    suspension and the static load on the journals). ``suspension=False`` gives the free wheelset
    (the one of the Campbell diagram), e.g. to check its frequencies and crossings."""
    p = params
    kind = p.wheelset_model
    r0 = float(wheelset_model.geometry.contact_points()[0][0])
    spin = p.speed / r0
    system = wheelset_model.system(kind, stress_stiffening=p.stress_stiffening,
                                   damping_ratio=p.wheelset_damping_ratio if damped else 0.0)
    mask = np.asarray(wheelset_model.coords.rigid, bool) if kind == "rigid" else np.ones(wheelset_model.size, bool)
    D, K = system.eulerian(spin)
    f = spin**2 * system.L if kind != "nonrotating" else np.zeros(system.size)
    s = p.suspension
    yj = np.array([s.journal_y, -s.journal_y])
    Pj = wheelset_model.Phi(np.zeros(2), yj, np.pi)[:, :, mask]
    k = np.array([s.stiffness_x, s.stiffness_y, s.stiffness_z]) if suspension else np.zeros(3)
    c = np.array([s.damping_x, s.damping_y, s.damping_z]) if (damped and suspension) else np.zeros(3)
    m_j = table2_journal_mass(wheelset_model) if p.journal_mass == "table2" else float(p.journal_mass)
    M = np.eye(K.shape[0])
    for j in range(2):
        M = M + m_j * Pj[j].T @ Pj[j]
        K = K + Pj[j].T @ (k[:, None] * Pj[j])
        D = D + Pj[j].T @ (c[:, None] * Pj[j])
        f = f + Pj[j].T @ np.array([0.0, 0.0, -0.5 * p.static_load])
    return WheelsetMatrices(system, spin, m_j, M, D, K, f, np.ascontiguousarray(Pj), k)


def table2_journal_mass(wheelset_model, total_mass: float = 2700.0) -> float:
    """Mass per journal (kg) that brings the FE wheelset to the Table 2 mass (2700 kg): half the
    difference; the FE mass is 1 / Phi^2 of the rigid vertical translation (unit modal mass).
    0 for a solid that is not a wheelset (geometry kind 'generic') or already heavier."""
    if getattr(wheelset_model.geometry, "kind", "wheelset") != "wheelset":
        return 0.0
    rigid = np.asarray(wheelset_model.coords.rigid, bool)
    P = wheelset_model.Phi(np.zeros(1), np.zeros(1), np.pi)[0][:, rigid]
    fe_mass = 1.0 / np.max(np.abs(P[2])) ** 2
    return max(0.5 * (total_mass - fe_mass), 0.0)


def static_equilibrium(system: CoupledSystem, profile, x0: float = 0.0, tol: float = 1e-12, max_iter: int = 50):
    """Static state (q_w, q_t, N) under the static load at contact position x0 (normal forces only).

    The linear part is condensed on the two contacts (one LU of the wheelset + track stiffness):
    z = z_F - sum_c N_c X_c with K X_c = a_c, a_c the gradient of the penetration delta_c = a_c . z + n_z z_rail;
    then the 2 x 2 Hertz problem N_c = Hertz-in-series(delta_c(N)) is solved by Newton. An outer loop
    places the suspension frame at the static journal position (springs unloaded), so that the normal
    forces carry the whole static load. The rigid rotation about the axle (no stiffness) is held at 0
    by a tiny regularisation.
    """
    import scipy.linalg

    from corrcore.simulation._kernels import normal_force_series
    s = system
    nw, nt = s.n_wheelset, s.n_track
    n = nw + nt
    c_force = s.consts[0]
    P_half = 0.5 * s.params.static_load
    a_vec = np.zeros((2, n))
    for c, fr in enumerate(s.frames):
        R = s.rail_rows(x0, c)
        a_vec[c, :nw] = -(fr.ny * s.Pw[c, 1] + fr.nz * s.Pw[c, 2])
        blk = slice(nw + s.rail_off[c], nw + s.rail_off[c] + s.n_rail)
        a_vec[c, blk] = fr.ny * R[1] + fr.nz * R[2]
    z_rail = np.array([profile.at(c, x0) * s.frames[c].nz for c in (0, 1)])
    Klin = np.zeros((n, n))
    Klin[:nw, :nw] = 0.5 * (s.Kw + s.Kw.T)
    Klin[nw:, nw:] = s.K_track
    d = np.abs(np.diag(Klin))
    reg = 1e-9 * d.max()
    Klin[np.diag_indices(n)] += np.where(d < reg, reg, 0.0)
    lu = scipy.linalg.lu_factor(Klin)
    X = scipy.linalg.lu_solve(lu, a_vec.T)            # (n, 2)
    A = a_vec @ X                                     # 2x2 compliance of the condensed system
    N = np.full(2, P_half)
    for _outer in range(30):
        F_const = np.zeros(n)
        F_const[:nw] = s.fw
        zF = scipy.linalg.lu_solve(lu, F_const)
        d0 = a_vec @ zF + z_rail
        for _ in range(max_iter):
            dgeo = d0 - A @ N
            g = np.zeros(2)
            Jg = np.eye(2)
            for c in range(2):
                Nc, deff = normal_force_series(dgeo[c], c_force, s.res_nn[c], N[c])
                g[c] = N[c] - Nc
                kh = 1.5 * c_force * np.sqrt(max(deff, 0.0))
                kt = kh / (1.0 + s.res_nn[c] * kh)
                Jg[c] += kt * A[c]
            dN = np.linalg.solve(Jg, g)
            N = np.maximum(N - dN, 0.0)
            if np.abs(dN).max() <= tol * P_half:
                break
        z = zF - X @ N
        u_j = np.einsum("jdk,k->jd", s.Pj, z[:nw])
        change = np.abs(u_j - s.u_ref).max()
        s.u_ref = u_j
        if change <= 1e-10 * max(np.abs(u_j).max(), 1e-12):
            break
    return z[:nw].copy(), z[nw:].copy(), N
