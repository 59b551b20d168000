"""Growth map benchmarks: a 61 speeds x 121 wavelengths map after the model is
built (the default ring and the paper's 11-bay ring), the model build, and the whole
``corrcore growth`` process for that map (warm: numba cache and wheelset model cache filled)."""

from __future__ import annotations

import pathlib
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from _timing import best_of  # noqa: E402

SPEEDS_KMH = np.linspace(100.0, 250.0, 61)
WAVELENGTHS = np.linspace(0.04, 0.2, 121)


def run():
    from corrcore.growth import GrowthModel
    from corrcore.growth.model import DEFAULT_BAYS
    from corrcore.simulation.parameters import SimulationParameters
    from corrcore.wheelset import load_model

    ws = load_model("paper")
    v = SPEEDS_KMH / 3.6
    for bays, label in ((DEFAULT_BAYS, f"default ring, {DEFAULT_BAYS} bays"), (11, "11 bays")):
        t0 = time.perf_counter()
        model = GrowthModel(SimulationParameters(), bays, wheelset_model=ws)
        yield f"growth model build, {label}", time.perf_counter() - t0, "s"
        model.map(v[:2], WAVELENGTHS[:3])                    # compile / load the numba cache
        yield f"growth map 61 x 121 after build, {label}", best_of(lambda m=model: m.map(v, WAVELENGTHS), 3), "s"
        u0 = model.steady_state(v[30])
        lin = model.linearise(u0, 2 * np.pi / WAVELENGTHS)
        one = best_of(lambda m=model, li=lin, u=u0: m.solve(v[30], WAVELENGTHS, lin=li, u0=u), 3)
        yield f"growth one speed x 121 wavelengths (Hill system, one thread), {label}", one * 1e3, "ms"

    cmd = [sys.executable, "-m", "corrcore.cli", "growth", "--speeds-kmh", "100:250:61",
           "--wavelengths-m", "0.04:0.2:121", "--json"]
    subprocess.run(cmd, capture_output=True, check=True)            # warm the caches
    yield "corrcore growth process, 61 x 121, default ring, warm", best_of(
        lambda: subprocess.run(cmd, capture_output=True, check=True), 2), "s"
    cmd_b = cmd + ["--bays", "11"]
    yield "corrcore growth process, 61 x 121, --bays 11, warm", best_of(
        lambda: subprocess.run(cmd_b, capture_output=True, check=True), 2), "s"

    # the app's growth map after a track change (corrcore_app.growth: a new model, then the coarse
    # grid shown, then the fine grid): what "follows the parameters" costs on the server
    import dataclasses

    from corrcore_app import compute as C
    from corrcore_app import growth as G
    base = G.GrowthInputs("paper", "rotating flexible", True, 0.1, C.TrackInputs())
    G.growth_map(base, "coarse")                                     # the wheelset model in memory
    changed = dataclasses.replace(base, track=dataclasses.replace(base.track, pad_stiffness_MN_m=777.0))
    t0 = time.perf_counter()
    G.growth_model(changed)
    t1 = time.perf_counter()
    G.growth_map(changed, "coarse")
    t2 = time.perf_counter()
    G.growth_map(changed, "fine")
    t3 = time.perf_counter()
    yield "app growth map after a railpad change: new growth model", t1 - t0, "s"
    yield "app growth map after a railpad change: coarse map shown (30 x 55)", t2 - t0, "s"
    yield "app growth map after a railpad change: fine map (59 x 109)", t3 - t2, "s"
