"""``corrcore evolve``: the corrugation evolution loop: simulate, add factor x wear to the profile, repeat.

    corrcore evolve --speed-kmh V --wavelength-m W --amplitude-m A [--simulations K] [--factor F]
        [--model ...] [--bays N] [--dt S] [--lead-in L] [--damping-ratio Z] [--conicity G]
        [--journal-mass KG|table2] [--out FILE.npz] --json

Defaults: the paper's 100 simulations x 1000 passages and the model defaults of
corrcore.simulation.parameters (the paper cases of docs/simulation.md). Prints ``{"x_m",
"profile_initial_m", "profile_final_m", "passages", "growth"}`` (rail under the wheel at y = +0.75 m;
``growth``: the roughness component at the roughness wavenumber before and after, wear at crests and
troughs: corrcore.simulation.paper_cases.growth_figures); progress on stderr. With ``--out`` the
state is saved after every simulation; ``--resume`` continues from it, bit for bit. Ctrl-C stops after
the current simulation, saves, and exits 130. The --out file is an EvolutionResult file
(``EvolutionResult.load``; docs/results.md) that also holds the run's state.
"""

from __future__ import annotations

import signal
import sys
import threading

from corrcore.cli._simulation_args import add_case_arguments, case_from_args, models_from_args
from corrcore.errors import InputError, check_range


def run(args) -> dict:
    from corrcore.simulation.evolution import evolve, terminal_progress
    from corrcore.simulation.paper_cases import growth_figures

    params, profile = case_from_args(args)
    models = models_from_args(args, params, profile)
    k = check_range("--simulations", args.simulations, 1, 100000)
    f = check_range("--factor", args.factor, 0.0, 1e7, low_open=True)
    if args.resume and not args.out:
        raise InputError("--resume needs --out FILE.npz (the checkpoint to continue from)")
    stop = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: stop.set())   # finish the current simulation
    try:
        result = evolve(params, profile, int(k), f, progress=terminal_progress(), save_path=args.out,
                        resume=args.resume, cancel=stop, wheelset_model=models[0], track=models[1])
    finally:
        signal.signal(signal.SIGINT, previous)
    if result.cancelled:                     # Ctrl-C: the checkpoint holds every finished simulation
        where = f"; saved in {args.out} (continue with --resume)" if args.out else ""
        print(f"\nstopped after {result.simulations_done} of {int(k)} simulations{where}", file=sys.stderr)
        raise KeyboardInterrupt
    lost = [x for x in result.summaries if max(x["contact_loss_fraction"]) > 0]
    if lost:
        worst = max(lost, key=lambda x: max(x["contact_loss_fraction"]))
        print(f"corrcore: warning: contact was lost in {len(lost)} of {len(result.summaries)} simulations "
              f"(at most {100 * max(worst['contact_loss_fraction']):.1f} % of the samples, largest gap "
              f"{max(worst['largest_gap_m']) * 1e6:.1f} um)", file=sys.stderr)
    out = result.cli_dict(0)
    out["growth"] = growth_figures(result.x, result.profile_initial[0], result.profile_final[0], args.wavelength_m)
    return out


def format_text(result: dict) -> str:
    import numpy as np
    d = np.asarray(result["profile_final_m"]) - np.asarray(result["profile_initial_m"])
    g = result["growth"]
    return (f"passages: {result['passages']:g}\n"
            f"profile change (m): min {d.min():.4g}, max {d.max():.4g}\n"
            f"roughness component at the roughness wavenumber: {g['roughness_1x_initial_m'] * 1e6:.3f} -> "
            f"{g['roughness_1x_final_m'] * 1e6:.3f} um ({g['roughness_1x_change_percent']:+.2f} %)\n"
            f"mean wear at troughs / crests: {g['wear_at_troughs_m'] * 1e6:.3f} / {g['wear_at_crests_m'] * 1e6:.3f} um "
            f"(ratio {g['troughs_over_crests']:.3f})")


def register(subparsers) -> None:
    p = subparsers.add_parser("evolve", help="corrugation evolution over many passages",
                              description=__doc__.splitlines()[0])
    add_case_arguments(p)
    p.add_argument("--simulations", type=int, default=100, metavar="K",
                   help="simulations to run [1, 100000]; default 100 (the paper's)")
    p.add_argument("--factor", type=float, default=1000.0, metavar="F",
                   help="passages represented by each simulation (wear multiplier), (0, 1e7]; default 1000")
    p.add_argument("--resume", action="store_true",
                   help="continue from the checkpoint in --out (same inputs), e.g. after a crash or Ctrl-C")
    p.set_defaults(run=run, format_text=format_text)
