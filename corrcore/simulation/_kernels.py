"""Numba kernels of the coupled simulation: the NamedTuples of :mod:`corrcore.simulation.arrays` in,
the state updated in place.

The time loop :func:`run_steps` advances the wheelset (dense modal matrices) and the cyclic track
(block-diagonal local matrices plus the railpad coupling B^T k B, all in CSR) with the explicit
central-difference (leapfrog) scheme, a second-order velocity predictor for the damping and
gyroscopic forces, and the mean of the half-step velocities for the creep velocities:

    v_n*    = v_{n-1/2} + dt/2 a_{n-1}                  (damping, gyroscopic forces)
    a_n     = f(t_n, q_n, v_n*, F_n)
    creep velocities from v_n = v_{n-1/2} + dt/2 a_n    (implicit in the creep forces F_n)
    v_{n+1/2} = v_{n-1/2} + dt a_n,     q_{n+1} = q_n + dt v_{n+1/2}

Contact forces at t_n come from Hertz (with the track's residual flexibility in series, solved by
Newton per step) and FASTSIM (:func:`corrcore.contact._kernels.contact_step`). The creep velocities
use this step's accelerations (springs at q_n, the normal forces of both contacts, the other
contact's and the spin moment's last values), and this contact's creep forces implicitly
(:func:`corrcore.simulation._creep_kernels.creep_forces`): an explicit creep force is unstable on
the railhead's light torsion modes, and creep velocities from the last step's accelerations (v_n*)
are unstable for dt >~ 2e-5 s once the creep damping is strong (low speed) - the mean of the
half-step velocities is stable up to the leapfrog's own limit dt < 2 / omega_max. Archard wear is deposited with
:func:`corrcore.contact._kernels.archard_deposit`. The railhead rows are the track's
(:func:`corrcore.track._kernels.railhead_rows`). Conventions: :mod:`corrcore.simulation.kinematics.creepage`.

numba's on-disk cache (cache=True) is invalidated by a change of this file only, not of the kernels
it calls from other modules (corrcore.simulation._creep_kernels, corrcore.track._kernels,
corrcore.contact._kernels) or of the constants it imports: after editing one of those, delete
corrcore/simulation/__pycache__/*.nb? (or point NUMBA_CACHE_DIR elsewhere).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from corrcore.contact._kernels import I_CFORCE, PatchFields, RailMesh, archard_deposit
from corrcore.simulation._creep_kernels import creep_forces
from corrcore.simulation.arrays import MEM_FX, MEM_FY, MEM_MZ, MEM_N, ContactWork, StepArrays
from corrcore.track._kernels import railhead_rows

# columns of the per-step record of each contact
REC_N, REC_FX, REC_FY, REC_MZ, REC_XI, REC_ETA, REC_PHI, REC_DELTA, REC_A, REC_B, REC_X, REC_CALLS = range(12)
N_REC = 12


@njit(cache=True, nogil=True)
def csr_matvec_sub(A, q, v, out):
    """out -= K q + C v for the two matrices of one CSR pattern A (A.stiffness, A.damping)."""
    indptr, indices, k, c = A.indptr, A.indices, A.stiffness, A.damping
    for i in range(indptr.size - 1):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            acc += k[p] * q[j] + c[p] * v[j]
        out[i] -= acc


@njit(cache=True, nogil=True)
def pad_forces_sub(pads, q, v, work, out):
    """out -= B^T (k_pad (B q) + c_pad (B v)) of the SeatCoupling ``pads``; work (7, 3, N) scratch."""
    n_rail = pads.coef.shape[1]
    n_fold, n_bays = pads.cos_table.shape
    n_sl = pads.seat_rows.shape[2]
    cos_t, sin_t = pads.cos_table, pads.sin_table
    for r in range(2):
        off = r * n_rail
        for k in range(4):
            for p in range(3):
                for rho in range(n_fold):
                    work[k, p, rho] = 0.0
        for m in range(n_rail):              # rail modes summed per residue: cos (0, 2) and sin (1, 3) parts
            rho = pads.fold[m]
            qm = q[off + m]
            vm = v[off + m]
            k = pads.family[m]
            for p in range(3):
                c = pads.coef[p, m]
                if c != 0.0:
                    c *= pads.sign[m]
                    work[k, p, rho] += c * qm
                    work[2 + k, p, rho] += c * vm
        for j in range(n_bays):
            base = pads.sleeper_start + j * n_sl
            for p in range(3):
                dq = 0.0
                dv = 0.0
                for rho in range(n_fold):
                    dq += work[0, p, rho] * cos_t[rho, j] + work[1, p, rho] * sin_t[rho, j]
                    dv += work[2, p, rho] * cos_t[rho, j] + work[3, p, rho] * sin_t[rho, j]
                for i in range(n_sl):
                    sr = pads.seat_rows[r, p, i]
                    dq -= sr * q[base + i]
                    dv -= sr * v[base + i]
                f = pads.stiffness[p] * dq + pads.damping[p] * dv
                work[4, p, j] = f
                for i in range(n_sl):
                    out[base + i] += pads.seat_rows[r, p, i] * f
        for p in range(3):                   # seat forces back onto the residues
            for rho in range(n_fold):
                fc = 0.0
                fs = 0.0
                for j in range(n_bays):
                    fc += work[4, p, j] * cos_t[rho, j]
                    fs += work[4, p, j] * sin_t[rho, j]
                work[5, p, rho] = fc
                work[6, p, rho] = fs
        for m in range(n_rail):
            rho = pads.fold[m]
            k = 5 + pads.family[m]
            acc = 0.0
            for p in range(3):
                acc += pads.coef[p, m] * work[k, p, rho]
            out[off + m] -= pads.sign[m] * acc


@njit(cache=True, nogil=True)
def pad_work(track):
    """Scratch for :func:`pad_forces_sub`."""
    return np.empty((7, 3, track.pads.cos_table.shape[1]))


@njit(cache=True, nogil=True)
def track_accel(track, q, v, work, out):
    """out = -K q - C v of the track (TrackMatrices); work: scratch of :func:`pad_forces_sub`."""
    for j in range(out.size):
        out[j] = 0.0
    csr_matvec_sub(track.local, q, v, out)
    pad_forces_sub(track.pads, q, v, work, out)


@njit(cache=True, nogil=True)
def profile_height(height, rail, length, x):
    """Periodic linear interpolation of height[rail, :] (samples at i L / n) at x, m."""
    n = height.shape[1]
    s = (x / length - math.floor(x / length)) * n
    i = int(math.floor(s))
    f = s - i
    if i >= n:
        i -= n
    j = i + 1
    if j >= n:
        j = 0
    return (1.0 - f) * height[rail, i] + f * height[rail, j]


@njit(cache=True, nogil=True)
def normal_force_series(delta_geo, c_force, res, n_guess):
    """Solve N = c (delta_geo - res N)^(3/2) (Hertz in series with a static flexibility res, m/N).

    Returns (N, delta_eff). Newton on g(N) = N - c (delta_geo - res N)^1.5, monotone: converges from
    any 0 <= N0 <= c delta_geo^1.5."""
    if delta_geo <= 0.0:
        return 0.0, delta_geo
    if res <= 0.0:
        return c_force * delta_geo * math.sqrt(delta_geo), delta_geo
    n_max = delta_geo / res
    n = min(max(n_guess, 0.0), 0.999 * n_max)
    for _ in range(50):
        d = delta_geo - res * n
        if d <= 0.0:
            n = 0.5 * n
            continue
        sq = math.sqrt(d)
        g = n - c_force * d * sq
        dg = 1.0 + 1.5 * c_force * res * sq
        step = g / dg
        n -= step
        if n < 0.0:
            n = 0.0
        if abs(step) <= 1e-12 * (n + 1.0):
            break
    return n, delta_geo - res * n


@njit(cache=True, nogil=True)
def wheelset_accel(wheelset, q, v, out):
    """out = f - D v - K q of WheelsetArrays ``wheelset`` (dense)."""
    D, K, f = wheelset.D, wheelset.K, wheelset.f
    n = q.size
    for i in range(n):
        acc = f[i]
        for j in range(n):
            acc -= D[i, j] * v[j] + K[i, j] * q[j]
        out[i] = acc


@njit(cache=True, nogil=True)
def normal_contact(c, x_c, wheelset, contact, rows, railhead, qw, qt, memory):
    """Normal force of contact c from the displacements: (N, delta_eff, dy), dy = u_w,y - u_r,y the
    relative lateral displacement (rolling-radius difference on the cone). rows (5, n_rail): the
    railhead rows at (x_c, e_c)."""
    ws = wheelset
    off = contact.rail_offset[c]
    uw1 = 0.0
    uw2 = 0.0
    for j in range(qw.size):
        uw1 += ws.P[c, 1, j] * qw[j]
        uw2 += ws.P[c, 2, j] * qw[j]
    ur1 = 0.0
    ur2 = 0.0
    for j in range(rows.shape[1]):
        ur1 += rows[1, j] * qt[off + j]
        ur2 += rows[2, j] * qt[off + j]
    ny = contact.ny[c]
    nz = contact.nz[c]
    z_rail = profile_height(railhead.height, c, railhead.length, x_c)
    delta_geo = ny * (ur1 - uw1) + nz * (ur2 - uw2) + nz * z_rail
    n_force, delta = normal_force_series(delta_geo, contact.law[I_CFORCE], contact.residual[c], memory[c, MEM_N])
    return n_force, delta, uw1 - ur1


@njit(cache=True, nogil=True)
def contact_force_vector(c, contact, n_force, fx, fy, mz, out):
    """out (5,) = the force on the wheel N n + Fx e_x + Fy t2 (x, y, z) and the moment Mz n (y, z)."""
    ny = contact.ny[c]
    nz = contact.nz[c]
    out[0] = fx
    out[1] = n_force * ny + fy * nz
    out[2] = n_force * nz - fy * ny
    out[3] = ny * mz
    out[4] = nz * mz


@njit(cache=True, nogil=True)
def relative_velocity(c, wheelset, contact, rows, step, h, force, out):
    """Velocity of the wheel relative to the rail at contact c at t_n (out (5,): x, y, z, rotation
    rates y, z) and the tangential mobility (m11, m12, m22) in (e_x, t2), returned.

    Velocities at t_n = v_{n-1/2} + h a_n (h = dt/2: the mean of the half-step velocities), a_n the
    accelerations of step n: step.aw, step.at without the contact forces, plus the contact forces
    force (2, 5) (contact_force_vector of both contacts: this step's normal forces, the last step's
    creep forces; the implicit creep solve corrects its own creep forces): wheel h W[c, c'] force[c'],
    W the wheelset's contact mobility; rail -h R R^T force[c] (unit modal masses)."""
    ws = wheelset
    qw = step.qw
    vw, vt = step.vw_half, step.vt_half
    aw, at = step.aw, step.at
    off = contact.rail_offset[c]
    ny = contact.ny[c]
    nz = contact.nz[c]
    for d in range(5):
        out[d] = 0.0
    for j in range(qw.size):            # wheel: [P; Theta] (v + h a) + Omega P_phi q
        vj = vw[j] + h * aw[j]
        for d in range(3):
            out[d] += ws.P[c, d, j] * vj + ws.P_conv[c, d, j] * qw[j]
        out[3] += ws.Theta[c, 0, j] * vj
        out[4] += ws.Theta[c, 1, j] * vj
    for cc in range(2):
        for d in range(5):
            acc = 0.0
            for e in range(5):
                acc += ws.mobility[c, cc, d, e] * force[cc, e]
            out[d] += h * acc
    m11 = ws.mobility[c, c, 0, 0]
    m12 = nz * ws.mobility[c, c, 0, 1] - ny * ws.mobility[c, c, 0, 2]
    m22 = (nz * nz * ws.mobility[c, c, 1, 1] - 2.0 * ny * nz * ws.mobility[c, c, 1, 2]
           + ny * ny * ws.mobility[c, c, 2, 2])
    for j in range(rows.shape[1]):       # rail: R (v + h (a - R^T force)), minus
        r0 = rows[0, j]
        r1 = rows[1, j]
        r2 = rows[2, j]
        r3 = rows[3, j]
        r4 = rows[4, j]
        fj = r0 * force[c, 0] + r1 * force[c, 1] + r2 * force[c, 2] + r3 * force[c, 3] + r4 * force[c, 4]
        vj = vt[off + j] + h * (at[off + j] - fj)
        out[0] -= r0 * vj
        out[1] -= r1 * vj
        out[2] -= r2 * vj
        out[3] -= r3 * vj
        out[4] -= r4 * vj
        p2 = nz * r1 - ny * r2
        m11 += r0 * r0
        m12 += r0 * p2
        m22 += p2 * p2
    return m11, m12, m22


@njit(cache=True, nogil=True)
def apply_contact_force(c, wheelset, contact, rows, force, aw, at):
    """Add the contact force (5,) (on the wheel) of contact c to aw and its reaction to at."""
    ws = wheelset
    for j in range(aw.size):
        aw[j] += (ws.G[c, 0, j] * force[0] + ws.G[c, 1, j] * force[1] + ws.G[c, 2, j] * force[2]
                  + ws.G_theta[c, 0, j] * force[3] + ws.G_theta[c, 1, j] * force[4])
    off = contact.rail_offset[c]
    for j in range(rows.shape[1]):
        at[off + j] -= (rows[0, j] * force[0] + rows[1, j] * force[1] + rows[2, j] * force[2]
                        + rows[3, j] * force[3] + rows[4, j] * force[4])


@njit(cache=True, nogil=True)
def contact_forces(x_c, stepping, wheelset, contact, rows, railhead, step, memory, fields, work):
    """Both contacts at x_c: normal forces, creepages, Hertz + FASTSIM with the implicit creep forces,
    all added to step.aw (wheel) and step.at (rails); work.record (2, N_REC) gets this step's record
    and work.semi_b the lateral semi-axes b (0 out of contact) for the wear deposit.

    rows: the railhead rows (5, n_rail) of both contacts; memory: RunState.contact_memory; fields: the
    FASTSIM fields of both contacts (a PatchFields each, :func:`contact_fields`); work: a ContactWork."""
    h = 0.5 * stepping.dt
    speed = stepping.speed
    spin = wheelset.spin
    force, final, dv = work.force, work.final, work.velocity
    normal, delta, dy, semi_b = work.normal, work.delta, work.dy, work.semi_b
    for c in range(2):
        normal[c], delta[c], dy[c] = normal_contact(c, x_c, wheelset, contact, rows[c], railhead, step.qw, step.qt,
                                                    memory)
        contact_force_vector(c, contact, normal[c], memory[c, MEM_FX], memory[c, MEM_FY], memory[c, MEM_MZ],
                             force[c])
    for c in range(2):
        ny = contact.ny[c]
        nz = contact.nz[c]
        mobility = relative_velocity(c, wheelset, contact, rows[c], step, h, force, dv)
        s1 = dv[0] + spin * (ny / nz) * dy[c]          # creep velocities at t_n with the last creep forces
        s2 = nz * dv[1] - ny * dv[2]
        phi = (spin * ny + ny * dv[3] + nz * dv[4]) / speed
        a, b, fx, fy, mz, xi, eta, calls = creep_forces((s1, s2, phi), h, mobility, speed, delta[c], contact.law,
                                                        memory[c], fields[c])
        contact_force_vector(c, contact, normal[c], fx, fy, mz, final[c])
        memory[c, MEM_N] = normal[c]
        memory[c, MEM_FX] = fx
        memory[c, MEM_FY] = fy
        memory[c, MEM_MZ] = mz
        semi_b[c] = b if normal[c] > 0.0 else 0.0
        r = work.record[c]
        r[REC_N] = normal[c]
        r[REC_FX] = fx
        r[REC_FY] = fy
        r[REC_MZ] = mz
        r[REC_XI] = xi
        r[REC_ETA] = eta
        r[REC_PHI] = phi
        r[REC_DELTA] = delta[c]
        r[REC_A] = a
        r[REC_B] = b
        r[REC_X] = x_c
        r[REC_CALLS] = calls
    for c in range(2):
        apply_contact_force(c, wheelset, contact, rows[c], final[c], step.aw, step.at)


@njit(cache=True, nogil=True)
def contact_fields(fields, c):
    """The FASTSIM fields (FastsimFields) of contact c as the contact kernels' PatchFields, (ny, nx) each."""
    return PatchFields(fields.element_x[c], fields.element_y[c], fields.element_area[c], fields.traction_x[c],
                       fields.traction_y[c], fields.pressure[c], fields.slip_x[c], fields.slip_y[c])


@njit(cache=True, nogil=True)
def deposit_wear(c, x_c, stepping, contact, railhead, wear, fields, b):
    """Archard wear of contact c over one step onto wear.depth[c] (the ring's periodic mesh from x = 0),
    with the PatchFields ``fields`` of its last FASTSIM call and the lateral semi-axis b (m):
    (deposited, lost) volume, m^3."""
    mesh = RailMesh(wear.depth[c], 0.0, wear.hx, wear.y0, wear.hy, railhead.length, wear.k_over_h)
    return archard_deposit(mesh, x_c, contact.e[c], b, fields, stepping.speed, stepping.dt)


@njit(cache=True, nogil=True)
def run_steps(n_steps, i_start, stepping, wheelset, track, rail, contact, railhead, fields, wear, state,
              rec_every, rec):
    """Advance the coupled system by n_steps from step index i_start (x_c = V dt i).

    The NamedTuples of corrcore.simulation.arrays: stepping (Stepping), wheelset (WheelsetArrays),
    track (TrackMatrices), rail (corrcore.track.rail.RailheadModes), contact (ContactConstants),
    railhead (Railhead), fields (FastsimFields), wear (WearMesh), state (RunState, updated in place:
    q, v_{n-1/2}, a_{n-1} of wheelset and track and the contact memory of the implicit creep).
    rec (n_rec, 2, N_REC) gets the contact record of every rec_every-th step
    (n_rec >= ceil(n_steps / rec_every)). With wear.record, the Archard wear of both contacts over
    each step is added to wear.depth. Returns the worn volume deposited (m^3) and the volume
    outside the mesh.
    """
    dt = stepping.dt
    qw, vw, aw_prev, qt, vt, at_prev, memory = state
    nw = qw.size
    nt = qt.size
    step = StepArrays(qw, np.empty(nw), qt, np.empty(nt), np.empty(nw), np.empty(nt), vw, vt)
    vws, vts, aw, at = step.vw, step.vt, step.aw, step.at
    work = pad_work(track)
    rows_all = np.empty((2, 5, rail.wavenumber.size))
    rows = (rows_all[0], rows_all[1])
    fields_c = (contact_fields(fields, 0), contact_fields(fields, 1))
    cwork = ContactWork(np.zeros((2, 5)), np.zeros((2, 5)), np.zeros(5), np.zeros(2), np.zeros(2), np.zeros(2),
                        np.zeros(2), np.zeros((2, N_REC)))
    vol = 0.0
    lost = 0.0
    for k in range(n_steps):
        i = i_start + k
        for j in range(nw):
            vws[j] = vw[j] + 0.5 * dt * aw_prev[j]
        for j in range(nt):
            vts[j] = vt[j] + 0.5 * dt * at_prev[j]
        wheelset_accel(wheelset, qw, vws, aw)
        track_accel(track, qt, vts, work, at)
        x_c = stepping.speed * dt * i
        for c in range(2):
            railhead_rows(rail, x_c, contact.e[c], rows[c])
        contact_forces(x_c, stepping, wheelset, contact, rows, railhead, step, memory, fields_c, cwork)
        if (k % rec_every) == 0:
            for c in range(2):
                for r in range(N_REC):
                    rec[k // rec_every, c, r] = cwork.record[c, r]
        if wear.record:
            for c in range(2):
                if cwork.semi_b[c] > 0.0:
                    d1, d2 = deposit_wear(c, x_c, stepping, contact, railhead, wear, fields_c[c], cwork.semi_b[c])
                    vol += d1
                    lost += d2
        for j in range(nw):
            vw[j] += dt * aw[j]
            qw[j] += dt * vw[j]
            aw_prev[j] = aw[j]
        for j in range(nt):
            vt[j] += dt * at[j]
            qt[j] += dt * vt[j]
            at_prev[j] = at[j]
    return vol, lost
