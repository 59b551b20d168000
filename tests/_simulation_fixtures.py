"""Shared small coupled cases for the simulation tests (imported by tests/test_simulation_*.py)."""

from __future__ import annotations

import functools


@functools.cache
def small_track(n_bays: int = 2, rail_max_frequency_hz: float = 3000.0, friction: float = 0.3):
    from corrcore.track import build_track, table1
    return build_track(table1(n_bays, rail_max_frequency_hz=rail_max_frequency_hz, friction_coefficient=friction))


def stepper_factory(paper_model):
    """Steppers of a short coupled case: 2 bays (1.2 m), roughness 0.1 m on both rails, 142 km/h
    (the ``small_stepper_factory`` fixture of tests/conftest.py)."""
    from corrcore.simulation.integrator import build
    from corrcore.simulation.parameters import SimulationParameters
    from corrcore.simulation.roughness import sinusoid

    def make(model="rotating", amplitude=100e-6, damped=True, **overrides):
        overrides.setdefault("speed", 142 / 3.6)
        params = SimulationParameters(wheelset_model=model, **overrides)
        return build(params, sinusoid(1.2, 0.1, amplitude, dx=params.wear_dx), paper_model,
                     small_track(friction=params.friction), damped=damped)
    return make
