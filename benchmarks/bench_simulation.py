"""Coupled simulation benchmarks (issue 4, item 10): one passage of simulation 1 (rotating flexible),
cold and after JIT, the 100-simulation evolution (extrapolated from a few simulations unless
CORRCORE_BENCH_FULL_EVOLUTION=1), peak memory, and where the time of a step goes."""

from __future__ import annotations

import os
import pathlib
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from _timing import best_of  # noqa: E402

_COLD = r"""
import time, sys
t0 = time.perf_counter()
from corrcore.simulation.paper_cases import run_case
r = run_case("simulation_1", "rotating")
print(time.perf_counter() - t0)
"""


def _cold_seconds(empty_numba_cache: bool) -> float:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(pathlib.Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    with tempfile.TemporaryDirectory() as tmp:
        if empty_numba_cache:
            env["NUMBA_CACHE_DIR"] = tmp
        out = subprocess.run([sys.executable, "-c", _COLD], capture_output=True, text=True, env=env, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def run():
    from corrcore.simulation import _kernels as KN
    from corrcore.simulation.evolution import evolve
    from corrcore.simulation.integrator import build
    from corrcore.simulation.paper_cases import case_inputs
    from corrcore.simulation.wear_passage import record_passage
    from corrcore.wheelset import load_model

    yield ("simulate(), simulation 1 rotating, new process, numba cache warm (build + static + lead-in "
           "+ passage)"), _cold_seconds(False), "s"
    yield "simulate(), simulation 1 rotating, new process, empty numba cache (compiles)", _cold_seconds(True), "s"

    ws = load_model("paper")
    params, profile = case_inputs("simulation_1", "rotating")
    t0 = time.perf_counter()
    st = build(params, profile, ws)
    yield "build: track (11 bays, rail modes to 6 kHz) + assembly + static equilibrium", time.perf_counter() - t0, "s"
    yield "coupled size: wheelset coordinates", st.system.n_wheelset, "dof"
    yield "coupled size: track coordinates", st.system.n_track, "dof"
    st.run(200)
    n = st.steps_per_passage
    yield "steps per passage (6.6 m at 142 km/h)", n, "steps"
    t_pass = best_of(lambda: record_passage(st), 2)
    yield "one passage of simulation 1, rotating flexible, after JIT (forces + wear)", t_pass, "s"
    t_nowear = best_of(lambda: st.run(n, record_every=n), 2)
    yield "one passage without recording / wear (time loop only)", t_nowear, "s"
    yield "time step, all included", t_pass / n * 1e6, "us"

    # where the time goes: kernels called from Python in loops (includes ~0.3 us call overhead each)
    from corrcore.track._kernels import railhead_rows
    s = st.system
    state = st.state
    m = 2000
    nt, nw = s.n_track, s.n_wheelset
    at = np.zeros(nt)
    work = np.empty(s.track_matrices.B.indptr.size - 1)

    def track_forces():
        for _ in range(m):
            KN.track_accel(s.track_matrices, state.qt, state.vt, work, at)
    track_forces()
    yield "per step: track forces (CSR local + railpad coupling)", best_of(track_forces, 3) / m * 1e6, "us"
    aw = np.zeros(nw)

    def wheelset_forces():
        for _ in range(m):
            KN.wheelset_accel(st.wheelset, state.qw, state.vw, aw)
    wheelset_forces()
    yield "per step: wheelset forces (dense, 47 modes)", best_of(wheelset_forces, 3) / m * 1e6, "us"
    rows = np.empty((5, s.n_rail))

    def rail_rows():
        for i in range(m):
            railhead_rows(s.rail, 0.3 + 1e-4 * i, 0.0, rows)
    rail_rows()
    yield "per step and wheel: railhead rows at the moving contact", best_of(rail_rows, 3) / m * 1e6, "us"
    from corrcore.contact._kernels import contact_step
    f = [np.zeros((s.contact.grid[1], s.contact.grid[0])) for _ in range(8)]

    def fastsim_calls():
        for _ in range(m):
            contact_step(1.0e-4, 1e-4, 2e-4, -0.05, s.consts, *f)
    fastsim_calls()
    t_fs = best_of(fastsim_calls, 3) / m * 1e6
    yield "per call: Hertz + FASTSIM (48 x 16 grid)", t_fs, "us"
    rec, _, _ = st.run(2000)
    calls = float(rec[:, :, KN.REC_CALLS].mean())
    yield "FASTSIM calls per wheel and step (implicit creep, Newton/Broyden)", calls, "calls"
    yield "per step: Hertz + FASTSIM, both wheels", 2 * calls * t_fs, "us"
    yield "rest of the step (contact kinematics, mobility, Newton, state update) by difference", \
        t_nowear / n * 1e6 - best_of(track_forces, 1) / m * 1e6 - best_of(wheelset_forces, 1) / m * 1e6 \
        - 2 * best_of(rail_rows, 1) / m * 1e6 - 2 * calls * t_fs, "us"
    yield "wear deposit (Archard on the rail mesh), per step, both wheels, by difference", \
        (t_pass - t_nowear) / n * 1e6, "us"

    k = 3
    t0 = time.perf_counter()
    ev = evolve(params, profile, k, 1000, wheelset_model=ws)
    t_ev = time.perf_counter() - t0
    yield f"evolution: {k} simulations (build + lead-in + {k} passages)", t_ev, "s"
    from corrcore.simulation.integrator import lead_in_cycles
    lead = lead_in_cycles(params, profile, profile.length)
    per = t_ev / (k + lead)
    yield "evolution: 100 simulations x 1000, EXTRAPOLATED from the run above", per * (100 + lead), "s"
    if os.environ.get("CORRCORE_BENCH_FULL_EVOLUTION") == "1":
        t0 = time.perf_counter()
        evolve(params, profile, 100, 1000, wheelset_model=ws)
        yield "evolution: 100 simulations x 1000, measured", time.perf_counter() - t0, "s"
    yield "peak memory (max RSS of this process)", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "MB"
    del ev, rec
