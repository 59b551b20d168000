"""Wheelset benchmarks: model build (cold and from the disk cache), Campbell diagram, receptances."""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np
from _timing import best_of


def run():
    from corrcore.wheelset import campbell, receptance
    from corrcore.wheelset.cache import cached_model
    from corrcore.wheelset.presets import paper_wheelset

    solid = paper_wheelset().to_solid()
    with tempfile.TemporaryDirectory() as folder:
        os.environ["CORRCORE_CACHE_DIR"] = folder
        t0 = time.perf_counter()
        model = cached_model(solid)          # mesh, all harmonics up to 2 kHz, matrices; cold
        yield "wheelset_build_cold", time.perf_counter() - t0, "s"
        yield "wheelset_build_from_cache", best_of(lambda: cached_model(solid), 3), "s"
    yield "wheelset_modal_coordinates", model.size, "count"
    yield "wheelset_fe_dofs_per_harmonic", 3 * model.mesh.n_nodes, "count"
    spins = np.linspace(0, 300, 301) / 3.6 / 0.5
    campbell(model, spins[:3])
    yield "campbell_301_speeds", best_of(lambda: campbell(model, spins), 3), "s"
    freqs = np.linspace(1, 2000, 4000)
    yield "receptance_4000_freqs_Hzz_Hxz", best_of(lambda: receptance(model, 80.0, freqs), 3), "s"
