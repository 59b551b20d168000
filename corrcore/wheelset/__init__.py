"""Rotating flexible wheelset: solid-of-revolution FE, Eulerian modal model, Campbell, receptances.

Typical use::

    from corrcore.wheelset import load_model, campbell, receptance
    model = load_model()                      # the paper's wheelset (cached on disk)
    diagram = campbell(model, speeds_rad_s)   # CampbellResult
    h = receptance(model, spin, freqs_hz)     # ReceptanceResult (Hzz, Hxz at the contact point)
"""

from corrcore.wheelset.build import DEFAULT_ELEMENT_SIZE, DEFAULT_F_MAX_HZ, build_model
from corrcore.wheelset.cache import cached_model
from corrcore.wheelset.campbell import CampbellResult, campbell, find_crossings
from corrcore.wheelset.geometry import (
    Material,
    Rectangle,
    SolidGeometry,
    WheelsetGeometry,
    geometry_from_dict,
    load_geometry,
)
from corrcore.wheelset.model import ModalSystem, RotatingModel
from corrcore.wheelset.presets import paper_wheelset, preset_geometry
from corrcore.wheelset.receptance import ReceptanceResult, receptance


def load_model(geometry=None, element_size: float = DEFAULT_ELEMENT_SIZE,
               f_max_hz: float = DEFAULT_F_MAX_HZ) -> RotatingModel:
    """The rotating model of ``geometry`` (a SolidGeometry, a preset name or None = ``paper``)."""
    if geometry is None or isinstance(geometry, str):
        geometry = preset_geometry(geometry or "paper")
    return cached_model(geometry, element_size, f_max_hz)


__all__ = ["CampbellResult", "Material", "ModalSystem", "ReceptanceResult", "Rectangle",
           "RotatingModel", "SolidGeometry", "WheelsetGeometry", "build_model", "cached_model",
           "campbell", "find_crossings", "geometry_from_dict", "load_geometry", "load_model",
           "paper_wheelset", "preset_geometry", "receptance"]
