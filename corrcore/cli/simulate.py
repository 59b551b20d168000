"""``corrcore simulate``: one passage of the wheelset over a rough cyclic track: contact forces and wear.

    corrcore simulate --speed-kmh V --wavelength-m W --amplitude-m A [--model rotating|nonrotating|rigid]
        [--bays N] [--dt S] [--lead-in L] [--out FILE.npz] --json

prints ``{"x_m", "force_longitudinal_N", "force_lateral_N", "force_vertical_N", "wear_x_m",
"wear_depth_m", "contact_loss_fraction", "largest_gap_m"}`` for the wheel at y = +0.75 m over one recorded
passage: contact forces on the
wheel from the rail (contact frame) at every time step, and the Archard wear depth along the rail
(the maximum across the railhead) after the passage. Sinusoidal roughness on both rails. A loss of
contact is reported (fraction of samples, largest gap) and warned about on stderr.
"""

from __future__ import annotations

from corrcore.cli._simulation_args import add_case_arguments, case_from_args, models_from_args


def run(args) -> dict:
    from corrcore.simulation.wear_passage import simulate

    params, profile = case_from_args(args)
    result = simulate(params, profile, *models_from_args(args, params, profile))
    if args.out:
        result.save(args.out)
    warn_contact_loss(result.summary())
    out = result.cli_dict(0)
    out.update(result.contact_loss(0))
    return out


def warn_contact_loss(summary: dict, where: str = "") -> None:
    """One line on stderr per wheel that lost contact (the Hertz spring does not pull)."""
    import sys
    for w in (0, 1):
        s = summary[f"wheel{w}"]
        if s["contact_loss_fraction"] > 0:
            print(f"corrcore: warning: wheel {w} lost contact on {100 * s['contact_loss_fraction']:.1f} % of the "
                  f"samples{where} (largest gap {s['largest_gap_m'] * 1e6:.1f} um): the roughness is too large "
                  "for a continuous contact", file=sys.stderr)


def format_text(result: dict) -> str:
    import numpy as np
    lines = [f"{'quantity':<24}{'min':>14}{'max':>14}"]
    for key in ("force_longitudinal_N", "force_lateral_N", "force_vertical_N", "wear_depth_m"):
        v = np.asarray(result[key])
        lines.append(f"{key:<24}{v.min():>14.5g}{v.max():>14.5g}")
    return "\n".join(lines)


def register(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="one passage: contact forces and wear per passage",
                              description=__doc__.splitlines()[0])
    add_case_arguments(p)
    p.set_defaults(run=run, format_text=format_text)
