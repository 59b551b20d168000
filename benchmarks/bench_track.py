"""Track model benchmarks: receptance at 2000 frequencies, model build, one time step."""

from __future__ import annotations

import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from _timing import best_of  # noqa: E402


def run():
    from corrcore.track import NewmarkStepper, build_track, table1, track_receptance

    p = table1()
    build_track(p)                                           # warm-up (imports, caches)
    yield "track build, default (11 bays, flexible sleepers)", best_of(lambda: build_track(p).matrices, 5), "s"
    model = build_track(p)
    yield "track model size (n_dof)", model.n_dof, "dof"
    f = np.linspace(10.0, 3000.0, 2000)
    track_receptance(model, f)
    yield "track receptance, 2000 frequencies", best_of(lambda: track_receptance(model, f), 5), "s"
    m13 = build_track(table1(n_bays=13))
    yield "track receptance, 2000 frequencies, 13 bays", best_of(lambda: track_receptance(m13, f), 3), "s"

    dt = 2e-5
    st = NewmarkStepper(model, dt)
    Q = model.generalised_force(0, 0.3, (0.0, -1e5))
    st.set_state(np.zeros(model.n_dof), np.zeros(model.n_dof), Q)
    st.step(Q)                                               # compile / load the numba cache
    n = 200

    def steps():
        for _ in range(n):
            st.step(Q)
    yield "track time step (Newmark, track alone, given generalised force)", best_of(steps, 3) / n * 1e6, "us"

    from corrcore.track import _kernels
    from corrcore.track.moving_load import track_arrays
    arr = track_arrays(model)
    rows = np.empty((5, model.n_rail))
    _kernels.railhead_rows(arr.rail, 0.3, 0.0, rows)          # compile / load the numba cache

    def rows_eval():
        for i in range(n):
            _kernels.railhead_rows(arr.rail, 0.3 + 1e-4 * i, 0.0, rows)
    yield "railhead rows at a moving point (numba)", best_of(rows_eval, 3) / n * 1e6, "us"
