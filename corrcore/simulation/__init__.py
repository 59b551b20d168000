"""Coupled wheelset-track simulation, Archard wear per passage and corrugation evolution.

Typical use::

    from corrcore.simulation import SimulationParameters, sinusoid, simulate, evolve
    params = SimulationParameters(speed=142 * KMH, wheelset_model="rotating")
    profile = sinusoid(11 * sleeper_spacing(), 0.11, 100e-6)   # periodic on the 11-bay cyclic track
    result = simulate(params, profile)                  # SimulationResult: forces, creepages, wear
    evo = evolve(params, profile, 100, 1000.0)          # EvolutionResult: profile after 1e5 passages
    from corrcore.simulation.paper_cases import reproduce   # the paper's simulations 1 and 2

Modules: parameters (SimulationParameters, PrimarySuspension), roughness (RailProfile, sinusoid,
from_array, periodic_bays), kinematics.creepage (contact frame, wheel/rail rows, creepages),
coupled (assembly, static equilibrium), integrator (Stepper: the explicit time loop), _kernels
(numba), wear_passage (simulate, SimulationResult), evolution (evolve, EvolutionResult,
terminal_progress), paper_cases (simulation 1 and 2, reproduce).
Axes: x along the track, y lateral (rail 0 and wheel 0 at y = +0.75 m), z up; SI units throughout.
"""

from corrcore.simulation.evolution import EvolutionResult, evolve, terminal_progress
from corrcore.simulation.parameters import PrimarySuspension, SimulationParameters
from corrcore.simulation.roughness import MIN_BAYS, RailProfile, from_array, periodic_bays, sinusoid, sleeper_spacing
from corrcore.simulation.wear_passage import SimulationResult, record_passage, simulate

__all__ = ["EvolutionResult", "PrimarySuspension", "RailProfile", "SimulationParameters", "SimulationResult",
           "evolve", "from_array", "periodic_bays", "record_passage", "simulate", "sinusoid", "sleeper_spacing",
           "terminal_progress", "MIN_BAYS"]
