"""One wheel-rail contact, set up once and evaluated at every time step of an integrator.

The curvatures do not change during a simulation, so the Hertz shape constants, a/b and Kalker's
creep coefficients are computed once here. Per step only the numba kernel
:func:`corrcore.contact._kernels.contact_step` runs (penetration -> N, a, b -> FASTSIM)::

    contact = WheelRailContact()                       # paper defaults: R_w 0.5 m, rail crown 0.3 m
    consts = contact.constants()                       # float64[10]
    fields = contact.allocate()                        # PatchFields: (ny, nx) work arrays, reused every step
    mesh = RailWearMesh(x_nodes, y_nodes, periodic_length=L)
    rail = RailMesh(mesh.depth, mesh.x_nodes[0], mesh.hx, mesh.y_nodes[0], mesh.hy, mesh.period, k_over_h)
    # inside the @njit time loop, per wheel and step (~6.5 us + ~8 us on this machine):
    n, a, b, fx, fy, mz = contact_step(delta, xi, eta, phi, consts, *fields)
    archard_deposit(rail, x_patch, y_patch, b, fields, speed, dt)

Units SI; sign conventions as in :mod:`corrcore.contact.fastsim` (forces on the wheel from the rail).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from corrcore.contact import _kernels as K
from corrcore.contact.creep_coefficients import kalker_coefficients
from corrcore.contact.fastsim import (
    BOUNDS,
    DEFAULT_GRID,
    FRICTION_RANGE,
    MAX_SPEED,
    FastsimResult,
    allocate_fields,
    check_creepages,
    check_grid,
)
from corrcore.contact.hertz import MAX_NORMAL_FORCE, ContactGeometry, ContactMaterial, HertzLaw, hertz_law
from corrcore.errors import InputError, check_range


@dataclass(frozen=True)
class WheelRailContact:
    """Hertz + FASTSIM contact model with precomputed constants.

    geometry, material: see :mod:`corrcore.contact.hertz`; friction: mu (paper Table 1: 0.3);
    grid: FASTSIM (nx, ny); bound: "parabolic" (Kalker) or "elliptic" (Hertz) traction bound.
    """

    geometry: ContactGeometry = ContactGeometry()
    material: ContactMaterial = ContactMaterial()
    friction: float = 0.3
    grid: tuple = DEFAULT_GRID
    bound: str = "parabolic"
    law: HertzLaw = field(init=False, repr=False)
    creep_coefficients: tuple = field(init=False)

    def __post_init__(self):
        check_range("friction", self.friction, *FRICTION_RANGE)
        object.__setattr__(self, "grid", check_grid(self.grid))
        if self.bound not in BOUNDS:
            raise InputError(f"bound = {self.bound!r} is not one of {BOUNDS}")
        law = hertz_law(self.geometry, self.material)
        object.__setattr__(self, "law", law)
        object.__setattr__(self, "creep_coefficients",
                           kalker_coefficients(law.a_over_b, self.material.poisson_ratio))

    def constants(self) -> np.ndarray:
        """Float64 array for :func:`~corrcore.contact._kernels.contact_step` (indices ``I_*`` there)."""
        c = np.zeros(K.N_CONSTANTS)
        c[K.I_CFORCE], c[K.I_CA], c[K.I_CB], c[K.I_CP] = self.law.as_array()
        c[K.I_C11], c[K.I_C22], c[K.I_C23] = self.creep_coefficients
        c[K.I_G] = self.material.shear_modulus
        c[K.I_MU] = self.friction
        c[K.I_BOUND] = 1.0 if self.bound == "elliptic" else 0.0
        return c

    def allocate(self) -> tuple[np.ndarray, ...]:
        """Work arrays (x, y, area, px, py, pz, sx, sy), each (ny, nx), reused at every step."""
        return allocate_fields(self.grid)

    def evaluate(self, penetration: float, xi: float = 0.0, eta: float = 0.0, phi: float = 0.0,
                 speed: float = 1.0) -> FastsimResult:
        """Python-level step: penetration delta (m) and creepages -> FastsimResult (fresh arrays).

        delta in [-1 m, the penetration of MAX_NORMAL_FORCE]; creepages as in :func:`fastsim`."""
        fields = self.allocate()
        v = check_range("speed", speed, 0.0, MAX_SPEED, low_open=True, unit="m/s")
        xi, eta, phi = check_creepages(xi, eta, phi)
        delta = check_range("penetration", penetration, -1.0, self.law.penetration(MAX_NORMAL_FORCE), unit="m")
        n, a, b, fx, fy, mz = K.contact_step(delta, float(xi), float(eta), float(phi),
                                             self.constants(), *fields)
        return FastsimResult(fx, fy, mz, n, a, b, self.friction, v, *fields)
