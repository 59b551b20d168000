"""Arguments shared by the wheelset sub-commands (geometry, truncation, stress stiffening).

The cost of the model is checked from the arguments before anything is built (limits in
docs/limits.md): the mesh size from the geometry and ``--element-size``, the solve from the
elements and the model's f_max.
"""

from __future__ import annotations

from corrcore.errors import check_range
from corrcore.wheelset.build import MAX_F_MAX_HZ
from corrcore.wheelset.campbell import KMH

F_MODEL_FACTOR = 1.5
"""The model keeps modes up to 1.5 x --fmax (at least the default 2 kHz), so that the branches or
receptances shown up to --fmax are not distorted by the truncation."""

MAX_FMAX_HZ = MAX_F_MAX_HZ / F_MODEL_FACTOR


def add_geometry_args(p, fmax_help="highest zero-speed frequency kept, Hz"):
    p.add_argument("--geometry", metavar="FILE", help="geometry JSON file (default: the paper wheelset)")
    p.add_argument("--fmax", type=float, default=None, metavar="HZ",
                   help=f"{fmax_help}; at most {MAX_FMAX_HZ:.0f}")
    p.add_argument("--element-size", type=float, default=None, metavar="M",
                   help="largest FE element edge, m (default 0.02; the mesh may have at most 20000 elements)")
    p.add_argument("--paper-form", action="store_true",
                   help="eq. 39 as printed: no centrifugal stress stiffening")
    p.add_argument("--json", action="store_true", help="JSON on stdout")


def geometry_from_args(args):
    """The SolidGeometry of ``--geometry`` (a checked JSON file) or the paper wheelset."""
    from corrcore.wheelset import load_geometry
    from corrcore.wheelset.presets import preset_geometry
    return load_geometry(args.geometry) if args.geometry else preset_geometry("paper")


def model_options(args) -> tuple[float, float, float | None]:
    """(element size in m, the model's f_max in Hz, --fmax in Hz or None), checked."""
    from corrcore.wheelset import DEFAULT_ELEMENT_SIZE, DEFAULT_F_MAX_HZ
    fmax = None
    if args.fmax is not None:
        fmax = check_range("--fmax", args.fmax, 0.0, MAX_FMAX_HZ, low_open=True, unit="Hz")
    h = DEFAULT_ELEMENT_SIZE if args.element_size is None else check_range(
        "--element-size", args.element_size, 1e-3, 0.2, unit="m")
    return h, max(DEFAULT_F_MAX_HZ, F_MODEL_FACTOR * (fmax or 0.0)), fmax


def load_from_args(args, geometry=None):
    """(model, f_max for display) from --geometry / --fmax / --element-size; cost checked first."""
    from corrcore.wheelset import cached_model
    from corrcore.wheelset.build import estimate_build

    geometry = geometry_from_args(args) if geometry is None else geometry
    h, f_model, fmax = model_options(args)
    estimate_build(geometry, h, f_model, names=("--element-size", "the model's f_max (max(2000, 1.5 x --fmax))"))
    return cached_model(geometry, h, f_model), fmax


def max_speed_kmh(geometry) -> float:
    """Highest vehicle speed V = Omega r0 the model supports, km/h (rim speed limit, docs/limits.md)."""
    from corrcore.wheelset.model import max_spin
    return max_spin(geometry) * geometry.contact_points()[0][0] / KMH


def spin_from_kmh(model, speed_kmh: float) -> float:
    """Spin speed Omega = V / r0, rad/s, from a speed in km/h."""
    r0 = model.geometry.contact_points()[0][0]
    return speed_kmh * KMH / r0
