"""FASTSIM: Kalker's simplified theory of rolling contact on a Hertz ellipse.

Source: J. J. Kalker, "A fast algorithm for the simplified theory of rolling contact",
Vehicle System Dynamics 11 (1982) 1-13; J. J. Kalker, *Three-dimensional elastic bodies in rolling
contact*, 1990, ch. 3. The kernel is :func:`corrcore.contact._kernels.fastsim_kernel`.

Conventions
-----------
Axes: x the rolling direction (the wheel and its contact patch move towards +x; material enters
at the leading edge x = +a(y)), y lateral, z up; origin at the ellipse centre.
Creepages of the wheel relative to the rail, V the rolling speed (m/s)::

    xi  = (v_wheel,x - v_rail,x) / V        longitudinal, dimensionless
    eta = (v_wheel,y - v_rail,y) / V        lateral, dimensionless
    phi = (omega_wheel,z - omega_rail,z) / V   spin, 1/m

so that the rigid slip of wheel on rail at (x, y), per unit rolling distance, is
c = (xi - phi y, eta + phi x). Tractions px, py (Pa) and the forces Fx, Fy (N), Mz (N m, about +z
through the patch centre) act ON THE WHEEL FROM THE RAIL and oppose the creepage, as in Kalker's
linear theory for small creepage (c = sqrt(ab)): Fx = -G c^2 C11 xi, Fy = -G c^2 (C22 eta + c C23 phi),
Mz = -G c^3 (-C23 eta + c C33 phi) (FASTSIM gets Mz's sign but not its size: see below).

Flexibilities (Kalker 1982, eq. 8; same as CONTACT's ``simpflex``), m/Pa::

    L1 = 8 a / (3 C11 G),   L2 = 8 a / (3 C22 G),   L3 = pi a sqrt(a/b) / (4 C23 G)

chosen so that the no-slip simplified theory reproduces Kalker's exact linear-theory Fx (xi),
Fy (eta) and Fy (phi). The Mz of the simplified theory is not exact (a known property of FASTSIM).

Discretisation and accuracy (tests/test_contact_fastsim.py): points at element centres (second
order for the forces; Kalker's 1982 code uses element edges, first order). At the default grid the
total force is within 1 % of the converged solution and within 0.35 % of the analytic simplified
theory for pure longitudinal creepage.

Known approximations
--------------------
* Three flexibilities: with combined creepage the traction in full sliding points along
  -(C11 xi, C22 eta) rather than -(xi, eta) (2.6 deg for xi:eta = 3:4), and the local slip, defined
  through L_eff = |c|/|w| (kernel docstring), balances the frictional power exactly only for a
  single creepage (measured -14 % for (1e-3, 1e-3, 0.3 1/m), a few % with the small spin of a
  conical tread). CONTACT's blend towards one flexibility at large creepage is not implemented.
* Spin-dominated saturated cases converge as 1/nx (the traction direction update is first order):
  0.8 % at the default grid for phi = 1 1/m.
* The slip zone at the trailing edge is thinner than an element at very small creepage; the
  traction is released over the last element, so the slip (and wear) there are smeared over it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from corrcore.contact import _kernels as K
from corrcore.contact.creep_coefficients import kalker_coefficients
from corrcore.contact.hertz import HertzContact
from corrcore.errors import InputError, check_range, check_work
from corrcore.results import Result

DEFAULT_GRID = (48, 16)
"""Default (nx, ny): elements per strip, strips. Tangential force within 1 % of the converged
(1024 x 512) value over the creepage cases of tests/test_contact_fastsim.py::test_grid_convergence;
the x direction gets more points because the slip zone at the trailing edge is thin at small creepage."""

BOUNDS = ("parabolic", "elliptic")

MAX_CREEPAGE = 10.0
"""Largest |xi|, |eta| (dimensionless): a locked wheel has |xi| = 1; traction saturates near 0.01."""

MAX_SPIN_CREEPAGE = 100.0
"""Largest |phi|, 1/m: about 40 times a flange contact's sin(70 deg) / 0.4 m."""

FRICTION_RANGE = (0.0, 2.0)
"""Coulomb friction coefficient mu: dry steel 0.3 - 0.6; 2 bounds anything physical (as the track's)."""

MAX_GRID_POINTS = 1024 * 1024
"""Most FASTSIM elements nx * ny (the convergence reference is 1024 x 512; 64 MB of fields)."""

MAX_SPEED = 1000.0
"""Largest rolling speed V, m/s (it only scales the slip velocity)."""


@dataclass(frozen=True)
class FastsimResult(Result):
    """FASTSIM solution. Scalars in N, N m; fields (ny, nx) at element centres, SI.

    x, y: element centres relative to the patch centre, m; area: element areas, m^2;
    px, py: tangential traction on the wheel, Pa; pz: Hertz normal pressure, Pa;
    sx, sy: local slip of wheel on rail per unit rolling distance (dimensionless);
    speed: rolling speed V, m/s, so that the local slip velocity is V |s| (m/s).
    to_dict / save / load: :class:`corrcore.results.Result`; :meth:`summary`: the named scalars.
    """

    fx: float
    fy: float
    mz: float
    normal_force: float
    a: float
    b: float
    friction: float
    speed: float
    x: np.ndarray
    y: np.ndarray
    area: np.ndarray
    px: np.ndarray
    py: np.ndarray
    pz: np.ndarray
    sx: np.ndarray
    sy: np.ndarray

    @property
    def slip_velocity(self) -> np.ndarray:
        """Local slip speed |v_wheel - v_rail| = V |s| at each element, m/s."""
        return self.speed * np.hypot(self.sx, self.sy)

    @property
    def slip_fraction(self) -> float:
        """Area fraction of elements with non-zero slip (always includes the last element of each
        strip, where the traction is released at the trailing edge)."""
        tot = self.area.sum()
        return float(self.area[np.hypot(self.sx, self.sy) > 0].sum() / tot) if tot > 0 else 0.0

    def summary(self, fields: bool = False) -> dict:
        """The forces (N, N m), patch (m), friction and speed (m/s) by name; with ``fields`` the element
        fields as nested lists too."""
        out = {"Fx_N": self.fx, "Fy_N": self.fy, "Mz_Nm": self.mz, "normal_force_N": self.normal_force,
               "a_m": self.a, "b_m": self.b, "friction": self.friction, "speed_m_s": self.speed}
        if fields:
            for name in ("x", "y", "area", "px", "py", "pz", "sx", "sy"):
                out[name] = getattr(self, name).tolist()
        return out


def check_grid(grid) -> tuple[int, int]:
    """(nx, ny) as positive integers, 1..2000 each."""
    try:
        nx, ny = (int(v) for v in grid)
        if any(float(v) != int(v) for v in grid):
            raise ValueError
    except (TypeError, ValueError):
        raise InputError(f"grid = {grid!r} is malformed: expected two integers NX,NY, e.g. 32,32") from None
    for name, v in (("grid NX", nx), ("grid NY", ny)):
        if not 1 <= v <= 2000:
            raise InputError(f"{name} = {v} is outside the valid range [1, 2000]")
    check_work(f"grid = {nx},{ny}", "FASTSIM elements", nx * ny, MAX_GRID_POINTS)
    return nx, ny


def check_creepages(xi, eta, phi, names=("xi", "eta", "phi")) -> tuple[float, float, float]:
    """(xi, eta, phi) checked: |xi|, |eta| <= MAX_CREEPAGE, |phi| <= MAX_SPIN_CREEPAGE (1/m)."""
    return (check_range(names[0], xi, -MAX_CREEPAGE, MAX_CREEPAGE),
            check_range(names[1], eta, -MAX_CREEPAGE, MAX_CREEPAGE),
            check_range(names[2], phi, -MAX_SPIN_CREEPAGE, MAX_SPIN_CREEPAGE, unit="1/m"))


def allocate_fields(grid=DEFAULT_GRID) -> K.PatchFields:
    """Eight (ny, nx) float64 work arrays (x, y, area, px, py, pz, sx, sy) for the kernels, as the
    NamedTuple :class:`corrcore.contact._kernels.PatchFields` (a tuple: ``*fields`` unpacks it)."""
    nx, ny = check_grid(grid)
    return K.PatchFields(*(np.zeros((ny, nx)) for _ in K.PatchFields._fields))


def fastsim(contact: HertzContact, xi: float = 0.0, eta: float = 0.0, phi: float = 0.0, *,
            friction: float = 0.3, speed: float = 1.0, grid=DEFAULT_GRID,
            bound: str = "parabolic") -> FastsimResult:
    """Tangential contact by FASTSIM on the Hertz ellipse ``contact``.

    xi, eta dimensionless, phi in 1/m (module docstring); friction mu in [0, 2]; speed V > 0 in m/s
    (only scales the slip velocity); grid (nx, ny); bound "parabolic" (Kalker's) or "elliptic".
    Ranges: the constants above (docs/limits.md).
    Material and a/b come from ``contact.law``: C11, C22, C23 from Kalker's table.
    """
    xi, eta, phi = check_creepages(xi, eta, phi)
    mu = check_range("friction", friction, *FRICTION_RANGE)
    v = check_range("speed", speed, 0.0, MAX_SPEED, low_open=True, unit="m/s")
    if bound not in BOUNDS:
        raise InputError(f"bound = {bound!r} is not one of {BOUNDS}")
    fields = allocate_fields(grid)
    mat = contact.law.material
    c11, c22, c23 = kalker_coefficients(contact.law.a_over_b, mat.poisson_ratio)
    if contact.normal_force > 0:
        l1, l2, l3 = K.flexibilities(contact.a, contact.b, c11, c22, c23, mat.shear_modulus)
    else:
        l1 = l2 = l3 = 1.0
    patch = K.Patch(float(contact.a), float(contact.b), float(contact.normal_force), l1, l2, l3)
    fx, fy, mz = K.fastsim_kernel(patch, xi, eta, phi, K.TractionBound(mu, bound == "elliptic"), fields)
    return FastsimResult(float(fx), float(fy), float(mz), contact.normal_force, contact.a, contact.b,
                         mu, v, *fields)
