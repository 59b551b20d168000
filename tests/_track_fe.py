"""Independent long finite-element track for the tests (does not use corrcore.track's modal code).

Two finite rails of n_bays sleeper bays with free ends, meshed with 2-node Timoshenko beam elements
(exact static stiffness with the shear parameter Phi = 12 EI / (kappa G A l^2), Przemieniecki,
"Theory of matrix structural analysis", 1968; consistent Hermite translational mass,
linearly interpolated rotary inertia of the section rotation), for vertical bending (w, theta_y), lateral
bending (v, theta_z) and
St Venant torsion (phi, linear elements). Each sleeper is its own Timoshenko FE beam on a Winkler
foundation, dynamically condensed at each frequency onto its rail-seat DOFs (w, beta at both seats)
plus a rigid lateral DOF. Pads are discrete spring-dampers at every rail seat between the rail
(w, v + h_f phi, phi) and the sleeper seat (w, u_y, beta). Damping: rail and sleeper loss factors
as hysteretic (complex) stiffness, pads and ballast viscous. Frequency-domain direct solution.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def timoshenko_element(EI, kGA, rhoA, rhoI, l):
    """(K, M) 4x4 for DOFs (w1, theta1, w2, theta2)."""
    P = 12 * EI / (kGA * l * l)
    K = EI / (l**3 * (1 + P)) * np.array([
        [12, 6 * l, -12, 6 * l],
        [6 * l, (4 + P) * l * l, -6 * l, (2 - P) * l * l],
        [-12, -6 * l, 12, -6 * l],
        [6 * l, (2 - P) * l * l, -6 * l, (4 + P) * l * l]])
    Mt = rhoA * l / 420 * np.array([
        [156, 22 * l, 54, -13 * l],
        [22 * l, 4 * l * l, 13 * l, -3 * l * l],
        [54, 13 * l, 156, -22 * l],
        [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
    # rotary inertia of the section rotation theta itself (linear interpolation of theta); the
    # Hermite form rhoI/(30 l)[36 ...] would put it on the slope w', i.e. a Rayleigh beam, which is
    # wrong for this strongly shear-flexible rail (kappa = 0.4)
    Mr = np.zeros((4, 4))
    Mr[np.ix_([1, 3], [1, 3])] = rhoI * l / 6 * np.array([[2, 1], [1, 2]])
    return K, Mt + Mr


def hermite_foundation(kf, l):
    """Winkler foundation matrix for the Hermite-interpolated deflection, 4x4."""
    return kf * l / 420 * np.array([
        [156, 22 * l, 54, -13 * l],
        [22 * l, 4 * l * l, 13 * l, -3 * l * l],
        [54, 13 * l, 156, -22 * l],
        [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])


class FESleeper:
    """Free-free Timoshenko FE sleeper on a Winkler foundation (matrices on its own DOFs).

    DOFs: (w, beta) per node, then one rigid lateral DOF u_y last."""

    def __init__(self, p, n_elements=52):
        s, b = p.sleeper, p.ballast
        half, a, yi = s.length / 2, s.rail_seat_half_distance, b.support_inner_half_width
        breaks = sorted({-half, -a, a, half} | ({-yi, yi} if yi > 0 else set()))
        y = [breaks[0]]
        for lo, hi in zip(breaks[:-1], breaks[1:]):
            m = max(1, int(round((hi - lo) / (s.length / n_elements))))
            y.extend(np.linspace(lo, hi, m + 1)[1:])
        y = np.array(y)
        nd = 2 * y.size + 1
        K = np.zeros((nd, nd)); M = np.zeros((nd, nd)); F = np.zeros((nd, nd))
        mpl = s.mass / s.length
        sup_len = 0.0
        for e in range(y.size - 1):
            l = y[e + 1] - y[e]
            Ke, Me = timoshenko_element(s.bending_stiffness, s.shear_stiffness, mpl, s.rotary_inertia_per_length, l)
            idx = np.arange(2 * e, 2 * e + 4)
            K[np.ix_(idx, idx)] += Ke
            M[np.ix_(idx, idx)] += Me
            if abs(0.5 * (y[e] + y[e + 1])) >= yi:
                F[np.ix_(idx, idx)] += hermite_foundation(1.0, l)
                sup_len += l
        M[-1, -1] = s.mass
        self.n_dof = nd
        self.K = K                                                   # structural (gets the loss factor)
        self.M = M
        self.Kf = F * 2 * b.stiffness_per_rail_seat / sup_len
        self.Cf = F * 2 * b.damping_per_rail_seat / sup_len
        self.Kf[-1, -1] = b.lateral_stiffness
        self.Cf[-1, -1] = b.lateral_damping
        self.eta = s.loss_factor
        ia = int(np.argmin(abs(y - a))); ib = int(np.argmin(abs(y + a)))
        assert abs(y[ia] - a) < 1e-12 and abs(y[ib] + a) < 1e-12
        # (w, beta) of the seat of rail 0 (y = +a) and rail 1 (y = -a); lateral DOF
        self.seat = {0: (2 * ia, 2 * ia + 1), 1: (2 * ib, 2 * ib + 1)}
        self.lateral = nd - 1


class FETrack:
    """Long two-rail FE track of ``n_bays`` bays, sleepers at x_j = j d, j = 0..n_bays-1 (free rail ends
    half a bay beyond the end sleepers). ``cyclic=True`` closes the rails into a ring instead (the
    cyclic track of the modal model, built independently)."""

    def __init__(self, p, n_bays=100, elements_per_bay=8, cyclic=False):
        r, d = p.rail, p.sleeper.spacing
        self.p, self.d, self.ne = p, d, elements_per_bay
        self.n_sleepers = n_bays
        if cyclic:   # ring of n_bays bays: the last element closes on node 0
            self.x = np.arange(n_bays * elements_per_bay) * d / elements_per_bay
        else:        # rail from x = -d/2 to x = (n_bays - 1/2) d; sleepers at j d
            self.x = -d / 2 + np.arange(n_bays * elements_per_bay + 1) * d / elements_per_bay
        nn = self.x.size
        n_el = nn if cyclic else nn - 1
        self.nn = nn
        self.n_rail_dof = 5 * nn
        self.sleeper = FESleeper(p)
        ns_dof = self.sleeper.n_dof
        self.n_dof = 2 * self.n_rail_dof + ns_dof * n_bays
        l = d / elements_per_bay
        E, G = r.youngs_modulus, r.shear_modulus
        Kv, Mv = timoshenko_element(E * r.second_moment_vertical, r.shear_coefficient_vertical * G * r.area,
                                    r.density * r.area, r.density * r.second_moment_vertical, l)
        Kl, Ml = timoshenko_element(E * r.second_moment_lateral, r.shear_coefficient_lateral * G * r.area,
                                    r.density * r.area, r.density * r.second_moment_lateral, l)
        GJ, rIp = G * r.torsion_constant, r.density * r.polar_moment
        Kt = GJ / l * np.array([[1, -1], [-1, 1]])
        # mean of consistent and lumped mass: 4th-order accurate wave speed for linear elements
        # on a uniform mesh (a classical result, e.g. Cook et al., "Concepts and applications of FEA")
        Mt = rIp * l * np.array([[5, 1], [1, 5]]) / 12
        rows, cols, kv, mv = [], [], [], []
        for rail in range(2):
            base = rail * self.n_rail_dof
            for e in range(n_el):
                n0, n1 = base + 5 * e, base + 5 * ((e + 1) % nn)
                for idx, Ke, Me in (([n0, n0 + 1, n1, n1 + 1], Kv, Mv), ([n0 + 2, n0 + 3, n1 + 2, n1 + 3], Kl, Ml),
                                    ([n0 + 4, n1 + 4], Kt, Mt)):
                    ii, jj = np.meshgrid(idx, idx, indexing="ij")
                    rows += list(ii.ravel()); cols += list(jj.ravel()); kv += list(Ke.ravel()); mv += list(Me.ravel())
        shape = (self.n_dof, self.n_dof)
        self.K_rail = sp.csc_matrix((kv, (rows, cols)), shape=shape)
        M_rail = sp.csc_matrix((mv, (rows, cols)), shape=shape)
        sl = self.sleeper
        blocks = sp.block_diag([sl.K] * n_bays), sp.block_diag([sl.M] * n_bays), \
            sp.block_diag([sl.Kf] * n_bays), sp.block_diag([sl.Cf] * n_bays)
        z = sp.csc_matrix((2 * self.n_rail_dof, 2 * self.n_rail_dof))
        self.K_sleeper, M_sl, self.K_found, self.C_found = (sp.block_diag([z, b]).tocsc() for b in blocks)
        self.M = (M_rail + M_sl).tocsc()
        # pads: relative displacement rows (sparse), per seat 3 rows
        h_f = r.shear_centre_height
        pr, pc, pv = [], [], []
        k = 0
        self.seat_node = []
        for j in range(n_bays):
            node = int(np.argmin(abs(self.x - j * d)))
            assert abs(self.x[node] - j * d) < 1e-9
            self.seat_node.append(node)
            sb = 2 * self.n_rail_dof + ns_dof * j
            for rail in range(2):
                rb = rail * self.n_rail_dof + 5 * node
                sw, sbeta = (sb + self.sleeper.seat[rail][0], sb + self.sleeper.seat[rail][1])
                # vertical
                pr += [k, k]; pc += [rb, sw]; pv += [1, -1]; k += 1
                # lateral at the foot
                pr += [k, k, k]; pc += [rb + 2, rb + 4, sb + self.sleeper.lateral]; pv += [1, h_f, -1]; k += 1
                # twist
                pr += [k, k]; pc += [rb + 4, sbeta]; pv += [1, -1]; k += 1
        B = sp.csc_matrix((pv, (pr, pc)), shape=(k, self.n_dof))
        pad = p.pad
        kp = np.tile([pad.stiffness_vertical, pad.stiffness_lateral, pad.stiffness_rotational], k // 3)
        cp = np.tile([pad.damping_vertical, pad.damping_lateral, pad.damping_rotational], k // 3)
        self.K_pad = (B.T @ sp.diags(kp) @ B).tocsc()
        self.C_pad = (B.T @ sp.diags(cp) @ B).tocsc()
        self.eta_rail = r.loss_factor

    def head_vector(self, rail, x, direction, y_offset=0.0):
        """Load/observation vector of the railhead point (rail, x) in 'vertical' or 'lateral'."""
        node = int(np.argmin(abs(self.x - x)))
        assert abs(self.x[node] - x) < 1e-9, "x must be a mesh node"
        v = np.zeros(self.n_dof)
        b = rail * self.n_rail_dof + 5 * node
        if direction == "vertical":
            v[b] = 1.0; v[b + 4] = y_offset
        else:
            v[b + 2] = 1.0; v[b + 4] = -self.p.rail.head_above_shear_centre
        return v

    def solve(self, frequency_hz, loads):
        """Displacement fields for each load vector (columns of ``loads``, shape (n_dof, n_loads))."""
        out = []
        K0 = (self.K_rail * (1 + 1j * self.eta_rail) + self.K_sleeper * (1 + 1j * self.sleeper.eta)
              + self.K_found + self.K_pad).tocsc()
        C0 = (self.C_found + self.C_pad).tocsc()
        for f in np.atleast_1d(frequency_hz):
            w = 2 * np.pi * f
            A = (K0 + 1j * w * C0 - w * w * self.M).tocsc()
            out.append(spla.splu(A).solve(loads.astype(complex)))
        return np.array(out)
