"""Slow pure-numpy reference of one time step of corrcore.simulation._kernels.run_steps (tests only).

Same algorithm, written with dense matrices and the Python-level contact API
(WheelRailContact.evaluate), so the numba kernel is checked against an independent transcription.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from corrcore.contact._kernels import I_C11, I_C22, I_CFORCE, I_G
from corrcore.simulation._kernels import CREEP_TOL, MAX_CREEP_CALLS
from corrcore.simulation.arrays import (MEM_FX, MEM_FX_BEFORE, MEM_FY, MEM_FY_BEFORE, MEM_J11, MEM_J12, MEM_J21,
                                        MEM_J22, MEM_N)
from corrcore.track.rail import railhead_rows


def normal_force(delta_geo, c_force, res):
    if delta_geo <= 0:
        return 0.0, delta_geo
    n = brentq(lambda n: n - c_force * max(delta_geo - res * n, 0.0) ** 1.5, 0.0, delta_geo / res)
    return n, delta_geo - res * n


JAC = [MEM_J11, MEM_J12, MEM_J21, MEM_J22]


def reference_steps(stepper, n_steps):
    """Advance a copy of the stepper's state by n_steps; returns (qw, qt, records)."""
    s = stepper.system
    dt, V, spin = stepper.dt, s.params.speed, s.spin
    st = stepper.state
    qw, vw, aw_prev = st.qw.copy(), st.vw.copy(), st.aw.copy()
    qt, vt, at_prev = st.qt.copy(), st.vt.copy(), st.at.copy()
    prev = st.contact_memory.copy()
    fw = s.constant_force(stepper.u_ref)
    K, C = s.K_track, s.C_track
    recs = []
    for step in range(n_steps):
        i = stepper.step_index + step
        vws = vw + 0.5 * dt * aw_prev
        vts = vt + 0.5 * dt * at_prev
        aw = fw - s.Dw @ vws - s.Kw @ qw          # physical forces; M^-1 applied below
        at = -K @ qt - C @ vts
        x = V * dt * i
        rec = []
        for c, fr in enumerate(s.frames):
            R = railhead_rows(s.rail, x, fr.e)
            blk = slice(s.rail_off[c], s.rail_off[c] + s.n_rail)
            uw, vwc = s.Pw[c] @ qw, s.Pw[c] @ vws + s.Pphi[c] @ qw
            ow = s.Th[c] @ vws
            ur, vr = R @ qt[blk], R @ vts[blk]
            n = np.array([0.0, fr.ny, fr.nz])
            t2 = np.array([0.0, fr.nz, -fr.ny])
            z = stepper.profile.at(c, x)
            dgeo = n @ (ur[:3] - uw) + fr.nz * z
            N, delta = normal_force(dgeo, s.consts[I_CFORCE], s.res_nn[c])
            T = np.column_stack([[1.0, 0, 0], t2])                # (3, 2)
            Mob = s.Pw[c] @ s.Minv @ s.Pw[c].T + R[:3] @ R[:3].T
            M2 = T.T @ Mob @ T
            s0 = np.array([vwc[0] - vr[0] + spin * fr.ny / fr.nz * (uw[1] - ur[1]),
                           t2 @ (vwc - vr[:3])])
            phi = (spin * fr.ny + fr.ny * (ow[0] - vr[3]) + fr.nz * (ow[1] - vr[4])) / V
            Fp = prev[c, [MEM_FX, MEM_FY]]
            F = 2 * Fp - prev[c, [MEM_FX_BEFORE, MEM_FY_BEFORE]]             # extrapolated start
            J = prev[c, JAC].reshape(2, 2)           # dF/dw carried over, Broyden-updated
            w_old = f_old = None
            for it in range(MAX_CREEP_CALLS):
                w = s0 + 0.5 * dt * M2 @ (F - Fp)
                res = s.contact.evaluate(delta, w[0] / V, w[1] / V, phi, V)
                f = np.array([res.fx, res.fy])
                g = F - f
                if res.normal_force <= 0 or np.abs(g).sum() <= CREEP_TOL * res.normal_force:
                    break
                if it > 0:
                    dw = w - w_old
                    if dw @ dw > 0:
                        J = J + np.outer((f - f_old) - J @ dw, dw) / (dw @ dw)
                if J[0, 0] >= 0 or J[1, 1] >= 0 or (it == 0 and J[0, 0] == 0):
                    k = s.consts[I_G] * res.a * res.b / V * np.array([s.consts[I_C11], s.consts[I_C22]])
                    lin = np.hypot(k[0] * w[0], k[1] * w[1])
                    kap = min(1.0, np.hypot(*f) / lin) if lin > 0 else 1.0
                    J = np.diag(-kap * k)
                w_old, f_old = w, f
                H = np.eye(2) - 0.5 * dt * J @ M2
                F = F - np.linalg.solve(H, g)
            prev[c, [MEM_FX_BEFORE, MEM_FY_BEFORE]] = Fp
            prev[c, JAC] = J.ravel()
            Fw = N * n + f[0] * np.array([1.0, 0, 0]) + f[1] * t2
            mz = res.mz
            aw += s.Pw[c].T @ Fw + (fr.ny * s.Th[c, 0] + fr.nz * s.Th[c, 1]) * mz
            at[blk] -= R[:3].T @ Fw + (fr.ny * R[3] + fr.nz * R[4]) * mz
            prev[c, [MEM_N, MEM_FX, MEM_FY]] = (N, f[0], f[1])
            rec.append((N, f[0], f[1], mz))
        aw = s.Minv @ aw
        vw = vw + dt * aw
        qw = qw + dt * vw
        aw_prev = aw
        vt = vt + dt * at
        qt = qt + dt * vt
        at_prev = at
        recs.append(rec)
    return qw, qt, np.array(recs)
