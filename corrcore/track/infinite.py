"""Receptance of the infinite periodic track: Bloch-wave (Floquet) integral over the propagation phase.

The real track is an infinite rail pair on identical sleepers at x_l = l d (l in Z, d = sleeper
spacing). Its ingredients are those of the cyclic model (:mod:`corrcore.track.model`, paper section
2.1): Timoshenko rails (vertical, lateral), St Venant torsion, modal sleepers on ballast, discrete
pads in series with the residual of the truncated rail modes. Only the rail is infinite.

Rail. For one rail motion (vertical w, lateral v, twist phi) and dispersion branch b, let w_b(k) =
1 / m_b(k) be the inverse modal mass per length of the translation (twist) of the wave k
(m_b = rho A + rho I (Psi/W)^2 in bending, rho I_p in torsion; :mod:`corrcore.track.rail`). With the
modal damping of the ring, zeta = loss_factor / 2, the rail receptance between x' and x is

    T(x - x', omega) = 1/(2 pi) int dk g(k) exp(i k (x - x')),
    g(k, omega) = sum_b w_b(k) / D_b,    D_b = omega_b(k)^2 - omega^2 + 2 i zeta omega_b omega.   (1)

Bloch phase. Sampled at the sleepers, Poisson's summation gives, for the phase mu in [-pi, pi) and
the Bloch harmonics k_m = (mu + 2 pi m) / d, m in Z,

    sum_l T(l d - x) exp(-i mu l) = (1/d) sum_m g(k_m) exp(-i k_m x).                         (2)

Unit cell. The pad deflections delta_l (3 per rail seat: vertical, lateral at the foot, twist) of a
Bloch wave delta_l = delta(mu) exp(i mu l) solve ONE 6 x 6 system per phase, with the rail seat
receptance G_rail(mu) = Phi diag((1/d) sum_m g_mo(k_m)) Phi^T (Phi: foot coefficients, 3 x 3 per
rail), the sleeper seat receptance G_s and the pad impedance Z = k_eff + i omega c_eff:

    (I + (G_rail + G_s) Z) delta(mu) = g_in(mu),       g_in: (2) at x = x_in, through Phi,    (3)
    H(mu) = t(mu) - h_out(mu) Z delta(mu),              t, h_out: (2) at x_out - x_in and x_out,

and the receptance of the infinite track is the phase average

    H = 1/(2 pi) int_{-pi}^{pi} H(mu) dmu  +  R(x_out - x_in)  (residual of the left-out modes).  (4)

(3)-(4) are the Fourier transform over the sleepers of the pad coupling of
:mod:`corrcore.track.receptance`: nothing else is approximated. The N-bay ring is the same
integrand sampled at mu_j = 2 pi j / N with weight 1/N, i.e. the N-point trapezoidal rule of (4)
(its rail modes k_p = 2 pi p / (N d) are exactly the Bloch harmonics of those phases): the ring
tends to the infinite track as N grows, and an odd N misses the pinned-pinned wave mu = pi.
:func:`trapezoid` reproduces the ring to round-off (tests/test_track_receptance.py).

Truncation, as on the ring: harmonic (m, b) is kept when omega_b(|k_m|) <= rail_max_frequency_hz
(the lower branch always for |k| <= pi/d). The left-out modes enter as the static residual

    R(dx) = 1/pi int_0^inf cos(k dx) sum_{b left out at k} w_b(k) / omega_b(k)^2 dk.           (5)

Above both branch cut-offs the two branches add up to the static compliance 1/(E I k^4) +
1/(kappa G A k^2) (1/(G J k^2) in torsion), integrated in closed form with the sine integral;
between the cut-offs one branch is left out, integrated by Gauss-Legendre. R(0) is put in series
with the pads (:func:`corrcore.track.model.pad_in_series`) and R(dx) added to H, as on the ring.

Regular form. The lower-branch harmonic m = 0 (k_0 = mu / d) makes G_rail, t, g_in and h_out
singular for mu -> 0, omega -> 0 (free rail). With P = Phi diag(p) Phi^T its part of G_rail
(p_mo = w_0 / (d D_0)), K0 = P^-1 = Phi^-T diag(kappa) Phi^-1, kappa = d D_0 / w_0, G = G_rail - P
+ G_s and the regular parts g_r, h_r, t_r of the vectors, multiplying (3) by K0 gives the form that
is solved here, regular down to 0 Hz:

    (K0 + Z + K0 G Z) delta = K0 g_r + beta,
    H(mu) = t_r - h_r Z delta + alpha^T (delta + G Z delta - g_r),                            (6)

beta = Phi^-T (exp(-i k_0 x_in) c_in), alpha = Phi^-T (exp(i k_0 x_out) c_out) on the input and
output rails (c: railhead coefficients, :func:`corrcore.track.rail.head_coefficients`).

Quadrature. G_rail(-mu) = G_rail(mu), so one factorisation serves +mu and -mu and (4) becomes
(1/pi) int_0^pi (H(mu) + H(-mu)) / 2 dmu. The integrand is analytic in mu (damped track) except
where a Bloch harmonic crosses its truncation wavenumber: it jumps there, at phases known in closed
form (:meth:`BlochCell.breakpoints`), so a trapezoidal rule would converge only like 1/n. The
integral is therefore split at those phases into panels (at most pi/4 long) and each is integrated
by adaptive Gauss-Kronrod quadrature (7-point Kronrod rule with its embedded 3-point Gauss rule;
intervals are bisected until |K7 - G3| <= rtol |H| (length / pi)), vectorised over frequency.
The Kronrod value converges much faster than this estimate: with the default rtol = 1e-4 the
Table 1 curves 20 Hz - 3 kHz are within 1e-6 of an rtol = 1e-9 result, with 84 - 550 phases per
frequency (``n_phase`` of the result, counting +mu and -mu; the ring with that number of bays
would be the trapezoidal rule on as many phases). Lightly damped band edges (the pinned-pinned
wave near mu = pi) are where the bisection works hardest. A fixed composite Gauss-Legendre rule
(``n_phase`` given) is available for convergence checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.special import sici

from corrcore.track import _cell_kernels
from corrcore.track.model import pad_in_series
from corrcore.track.parameters import RailSection, TrackParameters
from corrcore.track.rail import foot_coefficients
from corrcore.track.sleeper import SleeperModes

RTOL = 1e-4                 # target of the estimated relative error of the phase average (4)
N_PHASE_MAX = 16384         # phases per frequency at most (adaptive rule); then flagged not converged
MAX_PANEL = np.pi / 4       # longest initial panel of the adaptive rule, rad


# ---- rail dispersion of one motion ----------------------------------------------------------------
@dataclass(frozen=True)
class RailMotion:
    """Dispersion of one motion of the infinite rail, ``par`` = (is_torsion, E I (N m^2),
    kappa G A (N), rho A (kg/m), rho I (kg m)); for torsion (1, 0, G J (N m^2), rho I_p (kg m), 0).
    Branch 0: bending (or torsion); branch 1: the Timoshenko shear branch."""

    par: tuple

    @property
    def torsion(self) -> bool:
        return self.par[0] > 0.5

    @property
    def n_branches(self) -> int:
        return 1 if self.torsion else 2

    def dispersion(self, k, branch: int) -> tuple[np.ndarray, np.ndarray]:
        """(omega_b^2 in rad^2/s^2, w_b = 1/m_b) at wavenumbers k (rad/m); numba kernel."""
        k = np.ascontiguousarray(np.atleast_1d(k), dtype=float)
        w2, wt = np.empty_like(k), np.empty_like(k)
        _cell_kernels.rail_dispersion_many(np.asarray(self.par, dtype=float), branch, k, w2, wt)
        return w2, wt

    def static_compliance_tail(self, dx, K: float) -> np.ndarray:
        """1/pi int_K^inf cos(k dx) (1/(E I k^4) + 1/(kappa G A k^2)) dk (1/(G J k^2) in torsion):
        both branches' static weights above K (rad/m), in closed form with the sine integral Si:
        int_K^inf cos(a k)/k^2 dk = cos(a K)/K - a (pi/2 - Si(a K)), and by parts for k^-4."""
        a = np.abs(np.asarray(dx, dtype=float))
        si, _ = sici(a * K)
        f2 = np.cos(a * K) / K - a * (np.pi / 2 - si)
        if self.torsion:
            return f2 / (np.pi * self.par[2])
        f4 = np.cos(a * K) / (3 * K**3) - a / 3 * (np.sin(a * K) / (2 * K**2) + a / 2 * f2)
        return (f4 / self.par[1] + f2 / self.par[2]) / np.pi

    def cutoff(self, branch: int, omega_max: float) -> float:
        """Wavenumber (rad/m) where omega_b reaches omega_max (0 if the branch starts above it);
        both branches grow monotonically with |k|."""
        def above(k):
            return self.dispersion(k, branch)[0][0] > omega_max**2
        if above(0.0):
            return 0.0
        lo, hi = 0.0, 1.0
        while not above(hi):
            lo, hi = hi, 2 * hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if above(mid) else (mid, hi)
        return 0.5 * (lo + hi)


def rail_motions(section: RailSection) -> tuple[RailMotion, RailMotion, RailMotion]:
    """(vertical, lateral, torsion) of the rail, the data of :func:`corrcore.track.rail.rail_modes`."""
    s = section
    E, G, rho, A = s.youngs_modulus, s.shear_modulus, s.density, s.area
    vert = RailMotion((0.0, E * s.second_moment_vertical, s.shear_coefficient_vertical * G * A, rho * A,
                       rho * s.second_moment_vertical))
    lat = RailMotion((0.0, E * s.second_moment_lateral, s.shear_coefficient_lateral * G * A, rho * A,
                      rho * s.second_moment_lateral))
    tor = RailMotion((1.0, 0.0, G * s.torsion_constant, rho * s.polar_moment, 0.0))
    return vert, lat, tor


# ---- the unit cell ---------------------------------------------------------------------------------
class BlochCell:
    """One bay of the infinite track (two rails, one sleeper, the pads of its two rail seats):
    frequency-independent data of (5)-(6).

    ``kp``, ``cp``: pad stiffness and damping in series with R(0); ``residual(dx)``: (5). Both are
    plain attributes so that a test can put the ring's values in (then :func:`trapezoid` with N
    phases is the N-bay ring exactly)."""

    def __init__(self, params: TrackParameters, sleeper: SleeperModes):
        self.params = params
        self.sleeper = sleeper
        self.d = params.sleeper.spacing
        self.zeta = params.rail.loss_factor / 2.0
        self.omega_max = 2 * np.pi * params.rail_max_frequency_hz
        self.motions = rail_motions(params.rail)
        # largest kept |k| per motion and branch; the lower branch always up to pi/d
        self.cut = [[max(m.cutoff(0, self.omega_max), np.pi / self.d)] +
                    [m.cutoff(b, self.omega_max) for b in range(1, m.n_branches)] for m in self.motions]
        self.foot = np.array(foot_coefficients(params.rail), dtype=float)      # Phi (3 comps, 3 motions)
        self.foot_inv = np.linalg.inv(self.foot)
        self.residual = self.infinite_residual
        self.kp, self.cp = pad_in_series(params.pad, params.rail, self.residual([0.0])[:, 0])

    def infinite_residual(self, dx) -> np.ndarray:
        """R_m(dx) of (5), array (3 motions, len(dx)): m/N (vertical, lateral), rad/(N m) (twist)."""
        dx = np.atleast_1d(np.asarray(dx, dtype=float))
        out = np.zeros((3, dx.size))
        for i, (m, cut) in enumerate(zip(self.motions, self.cut)):
            k_hi = max(cut)
            out[i] = m.static_compliance_tail(dx, k_hi)
            for b, kc in enumerate(cut):
                if kc < k_hi:                                   # branch b left out on (kc, k_hi)
                    out[i] += _band_integral(m, b, kc, k_hi, dx)
        return out

    @cached_property
    def kernel_data(self) -> _cell_kernels.UnitCell:
        """The cell for _cell_kernels.bloch_cell: par (3, 5), cut (3, 2) (cut < 0: no branch), n_harm (3,),
        damping, spacing and foot coefficients."""
        par = np.array([m.par for m in self.motions], dtype=float)
        cut = -np.ones((3, 2))
        n_harm = np.zeros(3, np.int64)
        for i, c in enumerate(self.cut):
            cut[i, :len(c)] = c
            n_harm[i] = int(np.ceil((max(c) * self.d + np.pi) / (2 * np.pi)))   # all |k_m| <= cut
        return _cell_kernels.UnitCell(par, cut, n_harm, float(self.zeta), float(self.d), self.foot, self.foot_inv)

    def breakpoints(self) -> np.ndarray:
        """Phases in (0, pi) where a Bloch harmonic crosses its cut-off, |mu + 2 pi m| = cut d:
        the integrand of (4) jumps there (mode truncation)."""
        out = []
        for c in self.cut:
            for kc in c:
                r = (kc * self.d) % (2 * np.pi)
                r = min(r, 2 * np.pi - r)
                if 1e-12 < r < np.pi - 1e-12:
                    out.append(r)
        return np.unique(out)

    def pad_impedance(self, omega) -> np.ndarray:
        """(n_omega, 6) Z = k_eff + i omega c_eff at the two rail seats (N/m, N m/rad)."""
        return np.tile(self.kp[None, :] + 1j * omega[:, None] * self.cp[None, :], (1, 2))


def _band_integral(m: RailMotion, branch: int, k_lo: float, k_hi: float, dx, nodes: int = 24) -> np.ndarray:
    """1/pi int_{k_lo}^{k_hi} cos(k dx) w_b / omega_b^2 dk, composite Gauss-Legendre (panels short
    enough for the oscillation cos(k dx))."""
    panels = int(np.ceil((k_hi - k_lo) * (1.0 + np.max(np.abs(dx))) / np.pi)) + 4
    t, wt = leggauss(nodes)
    edges = np.linspace(k_lo, k_hi, panels + 1)
    h = 0.5 * np.diff(edges)
    k = ((edges[:-1] + h)[:, None] + h[:, None] * t[None]).ravel()
    w = (h[:, None] * wt[None]).ravel()
    w2, wb = m.dispersion(k, branch)
    return np.cos(np.outer(dx, k)) @ (w * wb / w2) / np.pi


@dataclass(frozen=True)
class Points:
    """Output and input on the railheads: x (m), coefficients (c_v, c_l, c_t) of
    :func:`corrcore.track.rail.head_coefficients`, rail (0 or 1)."""

    x_out: float
    x_in: float
    c_out: np.ndarray
    c_in: np.ndarray
    rail: int
    rail_in: int


class Integrand:
    """(H(mu) + H(-mu)) / 2 of (6) (m/N) at (frequency, phase) pairs: numba kernel."""

    def __init__(self, cell: BlochCell, omega, pts: Points):
        from corrcore.track.receptance import sleeper_seat_receptance
        self.cell, self.pts = cell, pts
        self.omega = np.ascontiguousarray(omega, dtype=float)
        self.frequencies = _cell_kernels.CellFrequencies(
            self.omega, np.ascontiguousarray(sleeper_seat_receptance(cell.sleeper, self.omega)),
            np.ascontiguousarray(cell.pad_impedance(self.omega)))
        n_harm = cell.kernel_data.n_harm
        xs = np.array([pts.x_in, pts.x_out, pts.x_out - pts.x_in])
        m = np.arange(-n_harm.max(), n_harm.max() + 1)
        self.points = _cell_kernels.CellPoints(np.exp(2j * np.pi * np.outer(xs, m) / cell.d), xs,
                                          np.asarray(pts.c_out, dtype=float), np.asarray(pts.c_in, dtype=float),
                                          int(pts.rail), int(pts.rail_in))

    def __call__(self, fidx, mu) -> np.ndarray:
        """Values at omega[fidx[i]], phase mu[i] in [0, pi]."""
        fidx = np.ascontiguousarray(fidx, dtype=np.int64)
        mu = np.ascontiguousarray(mu, dtype=float)
        out = np.empty(mu.size, complex)
        _cell_kernels.bloch_cell(self.cell.kernel_data, self.frequencies, self.points, fidx, mu, out)
        return out

    def grid(self, mu) -> np.ndarray:
        """(n_omega, len(mu)): every frequency at every phase of ``mu``."""
        nf = self.omega.size
        return self(np.repeat(np.arange(nf), mu.size), np.tile(mu, nf)).reshape(nf, mu.size)


# ---- quadrature of (4) -------------------------------------------------------------------------------
# 7-point Kronrod rule on [-1, 1] and its embedded 3-point Gauss rule (Kronrod nodes +-0.9605,
# +-0.4342 added to the Gauss nodes 0, +-sqrt(3/5)); exact for polynomials of degree 11 and 5.
KRONROD_NODES = np.array([-0.9604912687080202, -0.7745966692414834, -0.4342437493468026, 0.0,
                          0.4342437493468026, 0.7745966692414834, 0.9604912687080202])
KRONROD_WEIGHTS = np.array([0.1046562260264673, 0.2684880898683334, 0.4013974147759622, 0.4509165386584741,
                            0.4013974147759622, 0.2684880898683334, 0.1046562260264673])
GAUSS_WEIGHTS = np.array([0.0, 5 / 9, 0.0, 8 / 9, 0.0, 5 / 9, 0.0])


def panels(cell: BlochCell, max_length: float = np.pi) -> np.ndarray:
    """Edges of the panels of [0, pi]: the break points of the integrand, and evenly in between
    so that no panel is longer than ``max_length`` (rad)."""
    edges = np.concatenate([[0.0], cell.breakpoints(), [np.pi]])
    out = [edges[:1]]
    for a, b in zip(edges[:-1], edges[1:]):
        out.append(np.linspace(a, b, int(np.ceil((b - a) / max_length - 1e-12)) + 1)[1:])
    return np.concatenate(out)


def adaptive(integrand: Integrand, cell: BlochCell, rtol: float = RTOL, max_nodes: int = N_PHASE_MAX // 2):
    """(1/pi) int_0^pi integrand dmu at every frequency by adaptive Gauss-Kronrod quadrature on
    :func:`panels`: each interval is bisected until |K7 - G3| <= rtol |H| (length / pi), |H| the
    running estimate. Returns (H, phases in [0, pi] used, converged) per frequency."""
    nf = integrand.omega.size
    nq = KRONROD_NODES.size
    edges = panels(cell, MAX_PANEL)
    fi = np.repeat(np.arange(nf), edges.size - 1)
    a, b = np.tile(edges[:-1], nf), np.tile(edges[1:], nf)
    total = np.zeros(nf, complex)
    nodes = np.zeros(nf, np.int64)
    conv = np.ones(nf, bool)
    while fi.size:
        half = 0.5 * (b - a)
        mu = (a + half)[:, None] + half[:, None] * KRONROD_NODES[None, :]
        v = integrand(np.repeat(fi, nq), mu.ravel()).reshape(fi.size, nq)
        K, G = half * (v @ KRONROD_WEIGHTS), half * (v @ GAUSS_WEIGHTS)
        nodes += nq * np.bincount(fi, minlength=nf)
        est = np.abs(total + _bincount_complex(fi, K, nf))[fi]
        good = np.abs(K - G) <= rtol * est * (b - a) / np.pi
        stop = nodes[fi] >= max_nodes
        conv[fi[stop & ~good]] = False
        done = good | stop
        total += _bincount_complex(fi[done], K[done], nf)
        fi, a, b = fi[~done], a[~done], b[~done]
        mid = 0.5 * (a + b)
        fi, a, b = np.concatenate([fi, fi]), np.concatenate([a, mid]), np.concatenate([mid, b])
    return total / np.pi, nodes, conv


def gauss_legendre(integrand: Integrand, cell: BlochCell, n_nodes: int):
    """(1/pi) int_0^pi integrand dmu by a fixed composite Gauss-Legendre rule of about ``n_nodes``
    nodes shared out over :func:`panels` by length (at least 2 per panel). Returns (H, nodes)."""
    edges = panels(cell)
    lengths = np.diff(edges)
    mus, ws = [], []
    for a, L, n in zip(edges[:-1], lengths, np.maximum(2, np.round(n_nodes * lengths / np.pi).astype(int))):
        t, w = leggauss(n)
        mus.append(a + 0.5 * L * (t + 1))
        ws.append(0.5 * L * w)
    mu, w = np.concatenate(mus), np.concatenate(ws)
    return integrand.grid(mu) @ w / np.pi, int(mu.size)


def trapezoid(integrand: Integrand, n_phase: int) -> np.ndarray:
    """The n_phase-point trapezoidal rule of (4), phases 2 pi j / n_phase: what the ring of
    n_phase bays computes (without the residual R)."""
    j = np.arange(n_phase // 2 + 1)
    weight = np.where((j == 0) | (2 * j == n_phase), 1.0, 2.0) / n_phase          # +-mu pairs
    return integrand.grid(2 * np.pi * j / n_phase) @ weight


def _bincount_complex(idx, values, n):
    return np.bincount(idx, values.real, n) + 1j * np.bincount(idx, values.imag, n)


def infinite_receptance(cell: BlochCell, frequency_hz, pts: Points, rtol: float = RTOL,
                        n_phase: int | None = None, residual: bool = True):
    """Receptance (m/N) of the infinite periodic track, eq. (4), at ``frequency_hz`` (1-D, Hz).

    Adaptive in the phase (``rtol``) unless ``n_phase`` (phases on the circle, +mu and -mu) fixes a
    composite Gauss-Legendre rule. Returns (H, n_phase used, converged), the last two per frequency."""
    f = np.asarray(frequency_hz, dtype=float)
    integrand = Integrand(cell, 2 * np.pi * f, pts)
    if n_phase is None:
        H, nodes, conv = adaptive(integrand, cell, rtol)
    else:
        H, n = gauss_legendre(integrand, cell, max(1, int(n_phase) // 2))
        nodes, conv = np.full(f.size, n), np.ones(f.size, bool)
    if residual and pts.rail == pts.rail_in:
        R = cell.residual([pts.x_out - pts.x_in])[:, 0]
        H = H + float(np.sum(pts.c_out * pts.c_in * R))
    return H, 2 * nodes, conv
