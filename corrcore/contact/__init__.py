"""Wheel-rail contact: Hertz normal contact, FASTSIM tangential contact, Archard wear.

Axes: x along the track (rolling direction, the patch moves towards +x), y lateral, z up.
Creepages xi, eta (dimensionless) and spin phi (1/m) of the wheel relative to the rail; tractions
and forces act on the wheel from the rail and oppose the creepage (Kalker's convention).
SI units throughout. Hot loops are numba kernels in :mod:`corrcore.contact._kernels`.

Modules: :mod:`.hertz` (normal contact), :mod:`.creep_coefficients` (Kalker's table),
:mod:`.fastsim` (tangential contact), :mod:`.model` (per-time-step model), :mod:`.wear` (Archard).
"""

from corrcore.contact.creep_coefficients import kalker_coefficients
from corrcore.contact.fastsim import DEFAULT_GRID, FastsimResult, allocate_fields, fastsim
from corrcore.contact.hertz import ContactGeometry, ContactMaterial, HertzContact, HertzLaw, hertz_contact, hertz_law
from corrcore.contact.model import WheelRailContact
from corrcore.contact.wear import ARCHARD_K_OVER_H, RailWearMesh, archard_rate

__all__ = ["ARCHARD_K_OVER_H", "ContactGeometry", "ContactMaterial", "DEFAULT_GRID", "FastsimResult",
           "HertzContact", "HertzLaw", "RailWearMesh", "WheelRailContact", "allocate_fields",
           "archard_rate", "fastsim", "hertz_contact", "hertz_law", "kalker_coefficients"]
