"""``corrcore campbell``: fixed-frame frequencies against speed, with branch crossings and instabilities.

``--json`` prints ``{"speed_kmh", "speed_rad_s", "stress_stiffening", "branches", "crossings",
"unstable"}``; every branch has ``frequency_hz`` (Hz) and ``growth_rate_1_per_s`` (-Im omega where
positive, 1/s) at every speed, and ``unstable`` lists the branches growing faster than
corrcore.wheelset.campbell.UNSTABLE_GROWTH_RATE: with ``--paper-form`` (eq. 39 as printed, no stress
stiffening) the spinning rigid tilt (docs/theory.md section 3).
"""

from __future__ import annotations

from corrcore.cli._common import parse_range
from corrcore.cli._wheelset_args import (
    add_geometry_args,
    geometry_from_args,
    load_from_args,
    max_speed_kmh,
    spin_from_kmh,
)


def register(sub):
    p = sub.add_parser("campbell", help="Campbell diagram (paper Fig. 5)")
    add_geometry_args(p, fmax_help="highest zero-speed frequency of the branches kept, Hz (default 2000)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--speeds-kmh", metavar="A:B:N",
                   help="vehicle speeds, km/h (V = Omega r0); rim speed up to 1000 km/h, N up to 10000")
    g.add_argument("--speeds-rad-s", metavar="A:B:N", help="spin speeds Omega, rad/s; N up to 10000")
    p.set_defaults(run=run, format_text=format_text)


def run(args) -> dict:
    from corrcore.wheelset.campbell import MAX_SPEEDS, campbell
    from corrcore.wheelset.model import max_spin

    geometry = geometry_from_args(args)
    if args.speeds_kmh is not None:
        speeds = parse_range(args.speeds_kmh, "--speeds-kmh", low=0.0, high=max_speed_kmh(geometry),
                             max_count=MAX_SPEEDS, unit="km/h")
    else:
        speeds = parse_range(args.speeds_rad_s, "--speeds-rad-s", low=0.0, high=max_spin(geometry),
                             max_count=MAX_SPEEDS, unit="rad/s")
    model, fmax = load_from_args(args, geometry)
    spins = [spin_from_kmh(model, v) for v in speeds] if args.speeds_kmh is not None else speeds
    return campbell(model, spins, f_max_hz=fmax, stress_stiffening=not args.paper_form).cli_dict()


def format_text(result) -> str:
    lines = [f"{len(result['branches'])} branches over {len(result['speed_kmh'])} speeds "
             f"({result['speed_kmh'][0]:.1f} .. {result['speed_kmh'][-1]:.1f} km/h)"]
    for c in result["crossings"]:
        lines.append(f"  crossing at {c['speed_kmh']:7.1f} km/h, {c['frequency_hz']:7.1f} Hz: "
                     f"{c['branches'][0]} x {c['branches'][1]}")
    for u in result["unstable"]:
        lines.append(f"  unstable from {u['from_speed_kmh']:7.1f} km/h: {u['branch']} (growth rate up to "
                     f"{u['max_growth_rate_1_per_s']:.4g} 1/s at {u['at_speed_kmh']:.1f} km/h, "
                     f"{u['frequency_hz']:.2f} Hz)")
    if not result["unstable"]:
        lines.append("  no unstable branch" + ("" if result["stress_stiffening"] else " (paper form, eq. 39)"))
    return "\n".join(lines)
