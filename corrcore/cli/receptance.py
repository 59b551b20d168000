"""``corrcore receptance``: Hzz and Hxz at the contact point (paper eq. 42, Figs. 3, 4).

``--json`` prints ``{"frequency_hz", "speed_rad_s", "Hzz_abs", "Hzz_phase_deg", "Hxz_abs", "Hxz_phase_deg"}``
(m/N and degrees; ReceptanceResult.cli_dict).
"""

from __future__ import annotations

from corrcore.cli._common import parse_range
from corrcore.cli._wheelset_args import (
    add_geometry_args,
    geometry_from_args,
    load_from_args,
    max_speed_kmh,
    model_options,
    spin_from_kmh,
)
from corrcore.errors import check_range


def register(sub):
    p = sub.add_parser("receptance", help="wheelset receptances at the contact point")
    add_geometry_args(p, fmax_help="modal truncation, Hz (default 2000)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--speed-kmh", type=float, metavar="V", help="vehicle speed, km/h")
    g.add_argument("--speed-rad-s", type=float, metavar="W", help="spin speed Omega, rad/s")
    p.add_argument("--freqs-hz", required=True, metavar="A:B:N",
                   help="frequencies, Hz, up to the model's f_max (2000, or 1.5 x --fmax); N up to 100000")
    p.add_argument("--damping-ratio", type=float, default=None,
                   help="modal damping ratio of the elastic modes (default 0.001, the coupled run's)")
    p.set_defaults(run=run, format_text=format_text)


def run(args) -> dict:
    from corrcore.wheelset.model import DEFAULT_DAMPING_RATIO, max_spin
    from corrcore.wheelset.receptance import MAX_FREQUENCIES, receptance

    geometry = geometry_from_args(args)
    _, f_model, _ = model_options(args)
    freqs = parse_range(args.freqs_hz, "--freqs-hz", low=0.0, low_open=True, high=f_model,
                        max_count=MAX_FREQUENCIES, unit="Hz")
    if args.speed_kmh is not None:
        check_range("--speed-kmh", args.speed_kmh, 0.0, max_speed_kmh(geometry), unit="km/h")
    else:
        check_range("--speed-rad-s", args.speed_rad_s, 0.0, max_spin(geometry), unit="rad/s")
    zeta = DEFAULT_DAMPING_RATIO if args.damping_ratio is None else check_range(
        "--damping-ratio", args.damping_ratio, 0.0, 1.0)
    model, _ = load_from_args(args, geometry)
    spin = spin_from_kmh(model, args.speed_kmh) if args.speed_kmh is not None else args.speed_rad_s
    res = receptance(model, spin, freqs, ("zz", "xz"), damping_ratio=zeta,
                     stress_stiffening=not args.paper_form)
    return res.cli_dict()


def format_text(result) -> str:
    lines = [f"{'f (Hz)':>9}  {'|Hzz| (m/N)':>12}  {'arg Hzz (deg)':>13}  {'|Hxz| (m/N)':>12}  {'arg Hxz (deg)':>13}"]
    for f, a, pa, b, pb in zip(result["frequency_hz"], result["Hzz_abs"], result["Hzz_phase_deg"],
                               result["Hxz_abs"], result["Hxz_phase_deg"]):
        lines.append(f"{f:9.2f}  {a:12.4e}  {pa:13.2f}  {b:12.4e}  {pb:13.2f}")
    return "\n".join(lines)
