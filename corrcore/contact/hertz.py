"""Hertz normal contact of wheel and rail from their principal curvatures.

Axes: x along the track (rolling direction), y lateral, z vertical. The rail is straight along x
(no curvature in x) with crown radius R_rail in the y-z plane; the wheel has rolling radius R_w
(curvature in the x-z plane) and transverse profile radius R_wt (infinite for a conical tread).
Principal directions are x and y for both bodies, so the relative curvatures are (Johnson,
*Contact Mechanics*, 1985, eq. 4.2)::

    A = 1/(2 R_w),    B = (1/R_wt + 1/R_rail) / 2        [1/m]

Contact ellipse with semi-axes alpha >= beta (alpha along the direction of the smaller of A, B),
eccentricity e^2 = 1 - (beta/alpha)^2, complete elliptic integrals K(e), E(e) of modulus e
(scipy's parameter m = e^2), pressure p = p0 sqrt(1 - x^2/a^2 - y^2/b^2) (Johnson eqs. 3.65-3.68)::

    larger/smaller curvature = [E/(1 - e^2) - K] / [K - E]       (fixes e from the geometry)
    alpha^3 = 3 N (K - E) / (2 pi E* A_small e^2)
    delta   = 3 N K / (2 pi alpha E*)                          (approach of distant points)
    p0      = 3 N / (2 pi a b)
    1/E*    = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 = 2 (1 - nu^2)/E   (same steel for wheel and rail)

For fixed curvatures e is fixed, so a, b, p0 scale as N^(1/3) and N = c_force delta^(3/2): the
constants are computed once (:class:`HertzLaw`) and the per-step evaluation is a few flops
(numba kernels in :mod:`corrcore.contact._kernels`). Negative penetration gives N = 0: no tension.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from corrcore.errors import InputError, check_range
from corrcore.results import Result

MAX_NORMAL_FORCE = 1e7
"""Largest normal load of one contact, N (a 10 t axle load is 5e4 N per wheel; 1e7 N is 200 times
that and keeps every Hertz quantity finite). See docs/limits.md."""

YOUNGS_MODULUS_RANGE = (1e6, 1e13)
"""Young's modulus, Pa: soft rubber to beyond diamond (steel 2.1e11), as for the wheelset's material."""

RADIUS_RANGE = (1e-3, 1e6)
"""Principal radii, m (1 mm to 1000 km; inf is also accepted for the transverse and crown radii)."""


@dataclass(frozen=True)
class ContactMaterial:
    """Elastic constants of wheel and rail (both the same steel; paper Table 1).

    youngs_modulus: E, Pa.  poisson_ratio: nu, dimensionless, 0 <= nu <= 0.5.
    """

    youngs_modulus: float = 2.1e11
    poisson_ratio: float = 0.3

    def __post_init__(self):
        check_range("youngs_modulus", self.youngs_modulus, *YOUNGS_MODULUS_RANGE, unit="Pa")
        check_range("poisson_ratio", self.poisson_ratio, 0.0, 0.5)

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)), Pa (Kalker's combined G for identical materials)."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def contact_modulus(self) -> float:
        """E* = E / (2 (1 - nu^2)), Pa (Johnson eq. 4.22 with two identical bodies)."""
        return self.youngs_modulus / (2.0 * (1.0 - self.poisson_ratio ** 2))


@dataclass(frozen=True)
class ContactGeometry:
    """Principal radii at the contact point, m (paper: rolling radius 0.5 m, conical tread).

    wheel_transverse_radius = inf is a conical tread; rail_crown_radius = inf a flat railhead.
    """

    wheel_rolling_radius: float = 0.5
    wheel_transverse_radius: float = math.inf
    rail_crown_radius: float = 0.3

    def __post_init__(self):
        check_range("wheel_rolling_radius", self.wheel_rolling_radius, *RADIUS_RANGE, unit="m")
        for name in ("wheel_transverse_radius", "rail_crown_radius"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and v == math.inf):
                check_range(name, v, *RADIUS_RANGE, unit="m")

    def curvatures(self) -> tuple[float, float]:
        """Relative curvatures (A along x, B along y), 1/m: A = 1/(2 R_w), B = (1/R_wt + 1/R_r)/2."""
        return (0.5 / self.wheel_rolling_radius,
                0.5 * (1.0 / self.wheel_transverse_radius + 1.0 / self.rail_crown_radius))


def _k_minus_e_over_m(m: float) -> float:
    """(K(m) - E(m)) / m, with its series for small m (K - E = pi/2 (m/2 + 3m^2/16 + 15m^3/128 + ...))."""
    if m < 1e-4:
        return 0.25 * math.pi * (1.0 + 0.375 * m + 15.0 / 64.0 * m * m)
    return (ellipk(m) - ellipe(m)) / m


def _curvature_ratio(m: float) -> float:
    """Ratio larger/smaller relative curvature for an ellipse of parameter m = e^2 (Johnson eq. 3.68)."""
    if m < 1e-4:  # [E/(1-m) - K]/m = pi/2 (1/2 + 9m/16 + ...), over (K-E)/m
        return (0.5 + 0.5625 * m) / (0.5 + 0.1875 * m)
    return (ellipe(m) / (1.0 - m) - ellipk(m)) / (ellipk(m) - ellipe(m))


@dataclass(frozen=True)
class HertzLaw:
    """Shape constants of one wheel-rail contact (fixed curvatures): everything per unit load.

    a = c_a N^(1/3), b = c_b N^(1/3), p0 = c_p N^(1/3), N = c_force delta^(3/2)  (SI: m, Pa, N).
    a is along x (rolling), b along y.
    """

    geometry: ContactGeometry
    material: ContactMaterial
    eccentricity_squared: float
    c_a: float
    c_b: float
    c_p: float
    c_force: float

    @property
    def a_over_b(self) -> float:
        return self.c_a / self.c_b

    def normal_force(self, penetration):
        """N(delta) = c_force max(delta, 0)^(3/2), N; zero (no tension) for delta <= 0. Array-friendly."""
        d = np.maximum(np.asarray(penetration, dtype=float), 0.0)
        out = self.c_force * d * np.sqrt(d)
        return float(out) if out.ndim == 0 else out

    def penetration(self, normal_force):
        """Inverse law delta(N) = (N / c_force)^(2/3), m; N must be >= 0."""
        n = np.asarray(normal_force, dtype=float)
        if np.any(n < 0) or not np.all(np.isfinite(n)):
            raise InputError(f"normal_force = {normal_force!r} is outside the valid range [0, inf) N")
        out = (n / self.c_force) ** (2.0 / 3.0)
        return float(out) if out.ndim == 0 else out

    def contact(self, normal_force: float) -> HertzContact:
        """The contact ellipse for a normal load N in [0, MAX_NORMAL_FORCE] (N); N = 0: the empty contact."""
        n = check_range("normal_force", normal_force, 0.0, MAX_NORMAL_FORCE, unit="N")
        s = n ** (1.0 / 3.0)
        return HertzContact(normal_force=n, a=self.c_a * s, b=self.c_b * s,
                            approach=self.penetration(n), p0=self.c_p * s, law=self)

    def as_array(self) -> np.ndarray:
        """[c_force, c_a, c_b, c_p] for the numba kernels."""
        return np.array([self.c_force, self.c_a, self.c_b, self.c_p])


def hertz_law(geometry: ContactGeometry = ContactGeometry(),
              material: ContactMaterial = ContactMaterial()) -> HertzLaw:
    """Solve the Hertz ellipse shape once for fixed curvatures (Johnson 1985, section 4.2)."""
    curv_x, curv_y = geometry.curvatures()
    small, large = min(curv_x, curv_y), max(curv_x, curv_y)
    if small <= 0.0:
        raise InputError(f"relative curvatures A = {curv_x:g} 1/m, B = {curv_y:g} 1/m: both must be > 0 "
                         "(a finite contact ellipse needs curvature in both directions)")
    ratio = large / small
    if ratio - 1.0 < 1e-12:
        m = 0.0
    else:
        hi = 1.0 - 1e-16
        if _curvature_ratio(hi) < ratio:
            raise InputError(f"curvature ratio B/A = {ratio:g} is too large for a Hertz ellipse")
        m = brentq(lambda mm: _curvature_ratio(mm) - ratio, 0.0, hi, xtol=1e-16, rtol=1e-15, maxiter=200)
    e_star = material.contact_modulus
    k_over_m = _k_minus_e_over_m(m)                      # (K - E)/e^2
    major = (3.0 * k_over_m / (2.0 * math.pi * e_star * small)) ** (1.0 / 3.0)   # per N^(1/3)
    minor = major * math.sqrt(1.0 - m)
    kk = float(ellipk(m))
    approach = 3.0 * kk / (2.0 * math.pi * major * e_star)                        # delta / N^(2/3)
    c_a, c_b = (major, minor) if curv_x <= curv_y else (minor, major)
    return HertzLaw(geometry=geometry, material=material, eccentricity_squared=float(m),
                    c_a=float(c_a), c_b=float(c_b), c_p=float(3.0 / (2.0 * math.pi * c_a * c_b)),
                    c_force=float(approach ** -1.5))


@dataclass(frozen=True)
class HertzContact(Result):
    """Hertz solution for one load (N): semi-axes a (along x), b (along y), m; approach, m; p0, Pa; the
    law it came from. to_dict / save / load: :class:`corrcore.results.Result`; :meth:`summary`: the
    named scalars."""

    normal_force: float
    a: float
    b: float
    approach: float
    p0: float
    law: HertzLaw = dataclasses.field(repr=False)

    def pressure(self, x, y):
        """Hertz pressure p0 sqrt(1 - x^2/a^2 - y^2/b^2), Pa (zero outside the ellipse)."""
        if self.normal_force == 0.0:
            return np.zeros(np.broadcast(np.asarray(x), np.asarray(y)).shape)
        r = 1.0 - (np.asarray(x) / self.a) ** 2 - (np.asarray(y) / self.b) ** 2
        return self.p0 * np.sqrt(np.maximum(r, 0.0))

    def summary(self) -> dict:
        """Load (N), semi-axes (m), approach (m) and peak pressure (Pa) by name."""
        return {"normal_force_N": self.normal_force, "a_m": self.a, "b_m": self.b,
                "approach_m": self.approach, "p0_Pa": self.p0}


def hertz_contact(normal_force: float, geometry: ContactGeometry = ContactGeometry(),
                  material: ContactMaterial = ContactMaterial()) -> HertzContact:
    """Hertz contact ellipse for a normal load (N) between the given wheel and rail."""
    return hertz_law(geometry, material).contact(normal_force)
