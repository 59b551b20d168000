"""Cyclic rail modes in closed form: Timoshenko bending (vertical, lateral) and St Venant torsion.

A rail of length L with periodic boundary conditions (the cyclic track, paper section 2.1 and
docs/theory.md, section 5) has modes of wavenumber k_n = 2 pi n / L, n = 0, 1, 2, ... For each n there is
a cosine family and a sine family with the same frequency (n >= 1).

Timoshenko beam (deflection w, section rotation psi, shear strain w' - psi):
    rho A  w'' _tt = kappa G A (w'' - psi')
    rho I psi'' _tt = E I psi'' + kappa G A (w' - psi)
With w = W cos(kx), psi = Psi sin(kx) the dispersion relation is (Timoshenko 1921; e.g.
Graff, "Wave motion in elastic solids", 1975, ch. 3)

    (kappa G A k^2 - rho A w^2) (E I k^2 + kappa G A - rho I w^2) - (kappa G A k)^2 = 0,

a quadratic in w^2 with a lower (bending) and an upper (shear) root. Mode amplitudes:
    Psi = -(kappa G A k^2 - rho A w^2) W / (kappa G A k)
    cosine family: w = W cos kx, psi =  Psi sin kx;   sine family: w = W sin kx, psi = -Psi cos kx
normalised to unit modal mass  (rho A W^2 + rho I Psi^2) L / 2 = 1  (L for n = 0).
n = 0 gives the rigid translation (w^2 = 0) and the uniform section rotation (w^2 = kappa G A / rho I,
sine family, psi = -Psi).

Torsion (St Venant, no warping): rho I_p phi_tt = G J phi'',  w = k sqrt(G J / (rho I_p)).

Rail kinematics (section axes: v lateral displacement of the shear-centre axis, w vertical,
phi twist about x, right-handed). A point of the section at lateral offset e and height h above the
shear centre moves by
    u_y = v - h phi,     u_z = w + e phi.
At the railhead point (x, e) of the running surface (h = h_head above the shear centre, h_c above
the neutral axis of vertical bending) the five rows of :func:`railhead_rows` (the one statement of
the railhead kinematics; the numba kernel :func:`corrcore.track._kernels.railhead_rows` is its
transcription) are
    u_x = -h_c psi_v - e psi_l     (Timoshenko section rotations of vertical and lateral bending)
    u_y = v - h_head phi,  u_z = w + e phi
    theta_y = -psi_v,  theta_z = psi_l    (section rotations; torsion has no component on them)
with psi = Psi sin kx (cosine family) or -Psi cos kx (sine family).
Neglected: the inertial coupling of lateral bending and torsion through the offset of centroid and
shear centre, warping stiffness (no u_x from torsion), and the rail's cant. Lateral and vertical
rail motions are independent; they couple only through the pads and sleepers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from corrcore.track.parameters import RailSection

VERTICAL, LATERAL, TORSION = 0, 1, 2
MOTIONS = ("vertical", "lateral", "torsion")


def timoshenko_omega2(k, E, G, kappa, rho, A, I):
    """Both roots w^2 (rad^2/s^2) of the Timoshenko dispersion relation at wavenumbers k (rad/m).

    Returns an array of shape (2, len(k)): row 0 the lower (bending) branch, row 1 the upper (shear)
    branch. See the module docstring for the relation.
    """
    k = np.asarray(k, dtype=float)
    kGA = kappa * G * A
    a = rho * A * rho * I
    b = rho * A * (E * I * k**2 + kGA) + rho * I * kGA * k**2
    c = kGA * E * I * k**4
    disc = np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))
    lower = 2 * c / (b + disc)          # stable form of (b - disc) / (2a)
    upper = (b + disc) / (2 * a)
    return np.vstack([lower, upper])


@dataclass(frozen=True)
class BeamModes:
    """Mass-normalised modes of one motion of a cyclic rail.

    n          int     harmonic index; wavenumber = 2 pi n / L
    wavenumber rad/m
    family     0 = cosine, 1 = sine
    branch     0 = lower (bending / torsion), 1 = upper (Timoshenko shear branch)
    omega      rad/s   natural frequency
    amplitude  m/sqrt(kg) (rad/sqrt(kg m^2) for torsion) of the translation (or twist)
    rotation   rad/sqrt(kg) amplitude of the section rotation psi (0 for torsion)
    """

    length: float
    n: np.ndarray
    wavenumber: np.ndarray
    family: np.ndarray
    branch: np.ndarray
    omega: np.ndarray
    amplitude: np.ndarray
    rotation: np.ndarray

    @property
    def count(self) -> int:
        return int(self.omega.size)

    def values(self, x, derivative: int = 0) -> np.ndarray:
        """Translation (or twist) of every mode at points x: array (len(x), count).

        ``derivative`` = 1 gives d/dx (per metre), useful for convective terms of moving points.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))[:, None]
        arg = self.wavenumber[None, :] * x
        if derivative == 0:
            shape = np.where(self.family == 0, np.cos(arg), np.sin(arg))
        elif derivative == 1:
            shape = self.wavenumber * np.where(self.family == 0, -np.sin(arg), np.cos(arg))
        else:
            raise ValueError("derivative must be 0 or 1")
        return shape * self.amplitude[None, :]


def cyclic_timoshenko_modes(length: float, E: float, G: float, kappa: float, rho: float, A: float,
                            I: float, max_frequency_hz: float) -> BeamModes:
    """Modes of a cyclic Timoshenko beam of length L (m) with natural frequency <= max_frequency_hz.

    Both branches, both families; rigid translation (n = 0) always included.
    """
    w_max2 = (2 * np.pi * max_frequency_hz) ** 2
    # the lower branch grows monotonically with k: find n_max where it exceeds w_max
    n_all = np.arange(0, 1 + _n_limit(length, E, G, kappa, rho, A, I, w_max2))
    k_all = 2 * np.pi * n_all / length
    om2 = timoshenko_omega2(k_all, E, G, kappa, rho, A, I)
    rows = []
    kGA = kappa * G * A
    for branch in (0, 1):
        for n, k, w2 in zip(n_all, k_all, om2[branch]):
            if w2 > w_max2 and not (n == 0 and branch == 0):
                continue
            if n == 0:
                if branch == 0:   # rigid translation, cosine family
                    rows.append((n, k, 0, 0, 0.0, 1 / np.sqrt(rho * A * length), 0.0))
                else:             # uniform section rotation psi = -Psi (sine family convention)
                    rows.append((n, k, 1, 1, np.sqrt(w2), 0.0, 1 / np.sqrt(rho * I * length)))
                continue
            ratio = -(kGA * k * k - rho * A * w2) / (kGA * k)          # Psi / W
            W = np.sqrt(2.0 / (length * (rho * A + rho * I * ratio**2)))
            for family in (0, 1):
                rows.append((n, k, family, branch, np.sqrt(w2), W, W * ratio))
    return _pack(length, rows)


def _n_limit(length, E, G, kappa, rho, A, I, w_max2):
    """Largest n whose lower-branch frequency is still below w_max (bisection on the monotone branch)."""
    lo, hi = 0, 16
    while timoshenko_omega2([2 * np.pi * hi / length], E, G, kappa, rho, A, I)[0, 0] <= w_max2:
        hi *= 2
        if hi > 10**7:
            raise ValueError("too many rail modes below the frequency limit")
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if timoshenko_omega2([2 * np.pi * mid / length], E, G, kappa, rho, A, I)[0, 0] <= w_max2:
            lo = mid
        else:
            hi = mid
    return lo


def cyclic_torsion_modes(length: float, GJ: float, rho_Ip: float, max_frequency_hz: float) -> BeamModes:
    """St Venant torsion modes of a cyclic rod: w = k sqrt(GJ / rho I_p), twist amplitude normalised."""
    c = np.sqrt(GJ / rho_Ip)
    n_max = int(np.floor(2 * np.pi * max_frequency_hz * length / (2 * np.pi * c)))
    rows = [(0, 0.0, 0, 0, 0.0, 1 / np.sqrt(rho_Ip * length), 0.0)]
    for n in range(1, n_max + 1):
        k = 2 * np.pi * n / length
        T = np.sqrt(2.0 / (rho_Ip * length))
        for family in (0, 1):
            rows.append((n, k, family, 0, c * k, T, 0.0))
    return _pack(length, rows)


def _pack(length, rows) -> BeamModes:
    arr = list(zip(*rows))
    order = np.argsort(np.asarray(arr[4]), kind="stable")
    n, k, fam, br, om, amp, rot = (np.asarray(a)[order] for a in arr)
    return BeamModes(length, n.astype(np.int64), k.astype(float), fam.astype(np.int64),
                     br.astype(np.int64), om.astype(float), amp.astype(float), rot.astype(float))


@dataclass(frozen=True)
class RailModes:
    """Modes of one cyclic rail. Modal coordinates of a rail are ordered [vertical | lateral | torsion]."""

    section: RailSection
    vertical: BeamModes
    lateral: BeamModes
    torsion: BeamModes

    @property
    def motions(self) -> tuple[BeamModes, BeamModes, BeamModes]:
        return (self.vertical, self.lateral, self.torsion)

    @property
    def count(self) -> int:
        return self.vertical.count + self.lateral.count + self.torsion.count

    @property
    def slices(self) -> tuple[slice, slice, slice]:
        a, b = self.vertical.count, self.vertical.count + self.lateral.count
        return slice(0, a), slice(a, b), slice(b, self.count)

    @property
    def omega(self) -> np.ndarray:
        return np.concatenate([m.omega for m in self.motions])

    def rows(self, x, coefficients, derivative: int = 0) -> np.ndarray:
        """Rows (len(x), count) of the observation c_v w + c_l v + c_t phi at points x.

        ``coefficients`` = (c_v, c_l, c_t); see :func:`head_coefficients`, :func:`foot_coefficients`.
        """
        parts = [c * m.values(x, derivative) for c, m in zip(coefficients, self.motions)]
        return np.concatenate(parts, axis=1)


def head_coefficients(section: RailSection, direction: str, y_offset: float = 0.0) -> tuple:
    """(c_v, c_l, c_t) of a railhead point at lateral offset ``y_offset`` (m, along +y) from the
    rail centre line, on the running surface: u_z = w + e phi, u_y = v - h_head phi."""
    if direction == "vertical":
        return (1.0, 0.0, float(y_offset))
    if direction == "lateral":
        return (0.0, 1.0, -section.head_above_shear_centre)
    raise ValueError(f"direction = {direction!r}: expected 'vertical' or 'lateral'")


def foot_coefficients(section: RailSection) -> tuple:
    """Pad-side observations of the rail at a seat: vertical, lateral at the foot underside, twist."""
    h_f = section.foot_below_shear_centre
    return ((1.0, 0.0, 0.0), (0.0, 1.0, h_f), (0.0, 0.0, 1.0))


def rail_modes(section: RailSection, length: float, max_frequency_hz: float) -> RailModes:
    """All modes of one cyclic rail of length ``length`` (m) up to ``max_frequency_hz``."""
    s = section
    vert = cyclic_timoshenko_modes(length, s.youngs_modulus, s.shear_modulus, s.shear_coefficient_vertical,
                                   s.density, s.area, s.second_moment_vertical, max_frequency_hz)
    lat = cyclic_timoshenko_modes(length, s.youngs_modulus, s.shear_modulus, s.shear_coefficient_lateral,
                                  s.density, s.area, s.second_moment_lateral, max_frequency_hz)
    tor = cyclic_torsion_modes(length, s.shear_modulus * s.torsion_constant, s.density * s.polar_moment,
                               max_frequency_hz)
    return RailModes(s, vert, lat, tor)


def pinned_pinned_frequency(section: RailSection, spacing: float) -> float:
    """Closed-form pinned-pinned estimate, Hz: the first mode of a simply supported Timoshenko span
    of one sleeper spacing, i.e. the lower dispersion branch at k = pi / spacing (Grassie et al.,
    J. Mech. Eng. Sci. 1982; Knothe & Grassie, VSD 1993)."""
    s = section
    w2 = timoshenko_omega2([np.pi / spacing], s.youngs_modulus, s.shear_modulus, s.shear_coefficient_vertical,
                           s.density, s.area, s.second_moment_vertical)[0, 0]
    return float(np.sqrt(w2) / (2 * np.pi))


def residual_pairs(section: RailSection, length: float, max_frequency_hz: float, motion: int,
                   n_max: int = 20000):
    """Wavenumbers and static weights W^2 / w^2 of the modes LEFT OUT by the truncation, summed over
    the cosine and sine families (translation-invariant): used for the residual flexibility."""
    s = section
    n = np.arange(1, n_max + 1)
    k = 2 * np.pi * n / length
    w_max2 = (2 * np.pi * max_frequency_hz) ** 2
    if motion == TORSION:
        GJ, rIp = s.shear_modulus * s.torsion_constant, s.density * s.polar_moment
        w2 = GJ / rIp * k**2
        weight = 2.0 / (rIp * length) / w2
        keep = w2 > w_max2
        return k[keep], weight[keep]
    kappa, I = ((s.shear_coefficient_vertical, s.second_moment_vertical) if motion == VERTICAL
                else (s.shear_coefficient_lateral, s.second_moment_lateral))
    E, G, rho, A = s.youngs_modulus, s.shear_modulus, s.density, s.area
    kGA = kappa * G * A
    om2 = timoshenko_omega2(k, E, G, kappa, rho, A, I)
    ks, ws = [], []
    for br in (0, 1):
        w2 = om2[br]
        ratio = -(kGA * k * k - rho * A * w2) / (kGA * k)
        W2 = 2.0 / (length * (rho * A + rho * I * ratio**2))
        keep = w2 > w_max2
        ks.append(k[keep])
        ws.append(W2[keep] / w2[keep])
    return np.concatenate(ks), np.concatenate(ws)


class RailheadModes(NamedTuple):
    """One rail's modes as plain arrays for the railhead rows (numba takes this NamedTuple).

    wavenumber (rad/m), family (0 cos, 1 sin), amplitude (translation / twist), rotation (Timoshenko
    psi amplitude), motion (0 vertical, 1 lateral, 2 torsion), harmonic n (k = 2 pi n / length),
    max_harmonic its largest value; h_head: running surface above the shear centre, m; h_c: above
    the neutral axis, m; length: ring, m.
    Ordering [vertical | lateral | torsion] as in :class:`RailModes`."""

    wavenumber: np.ndarray
    family: np.ndarray
    amplitude: np.ndarray
    rotation: np.ndarray
    motion: np.ndarray
    harmonic: np.ndarray
    max_harmonic: int
    h_head: float
    h_c: float
    length: float


def railhead_modes(modes: RailModes) -> RailheadModes:
    """The :class:`RailheadModes` of a rail's modes."""
    ms = modes.motions
    sec = modes.section
    return RailheadModes(np.ascontiguousarray(np.concatenate([m.wavenumber for m in ms]), float),
                         np.concatenate([m.family for m in ms]).astype(np.int64),
                         np.ascontiguousarray(np.concatenate([m.amplitude for m in ms]), float),
                         np.ascontiguousarray(np.concatenate([m.rotation for m in ms]), float),
                         np.concatenate([np.full(m.count, i, np.int64) for i, m in enumerate(ms)]),
                         np.concatenate([m.n for m in ms]).astype(np.int64),
                         int(max(int(m.n.max(initial=0)) for m in ms)), float(sec.head_above_shear_centre),
                         float(sec.head_above_neutral_axis), float(ms[0].length))


def railhead_rows(modes: RailheadModes, x: float, e: float) -> np.ndarray:
    """Rows (5, n_rail) of (u_x, u_y, u_z, theta_y, theta_z) at the railhead point (x, offset e)
    over one rail's modal coordinates (module docstring, "Rail kinematics")."""
    a = modes
    arg = a.wavenumber * x
    shape = np.where(a.family == 0, np.cos(arg), np.sin(arg)) * a.amplitude
    psi = np.where(a.family == 0, np.sin(arg), -np.cos(arg)) * a.rotation
    out = np.zeros((5, a.wavenumber.size))
    v, lat, tor = a.motion == VERTICAL, a.motion == LATERAL, a.motion == TORSION
    out[0, v] = -a.h_c * psi[v]
    out[0, lat] = -e * psi[lat]
    out[1, lat] = shape[lat]
    out[1, tor] = -a.h_head * shape[tor]
    out[2, v] = shape[v]
    out[2, tor] = e * shape[tor]
    out[3, v] = -psi[v]
    out[4, lat] = psi[lat]
    return out
