"""Corrugation evolution (issue 4, item 7; paper Fig. 1 loop and section 4).

    for k in 1 .. K:  simulate one passage on the current profile -> wear depth w_k(x)
                      profile <- profile - factor * w_k(x)       (the wear along the rail: the
                      maximum across the railhead, where the wheel's contact line runs)

e.g. K = 100 simulations x factor 1000 = 100,000 passages (paper: 10 x 100 gave the same as 1 x 1000).
Each simulation continues from the state at the end of the previous one (the profile changes by a
small step), so only the first one needs the start-up lead-in. The profile is saved after every
simulation (``save_path``, .npz) so nothing is lost if the run stops; ``progress(k, K, result)`` is
called after each one and may return False (or raise KeyboardInterrupt) to cancel; ``cancel`` may also be
a threading.Event-like object with ``is_set()``.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from corrcore.errors import InputError, check_range
from corrcore.simulation.integrator import build, lead_in_cycles
from corrcore.simulation.parameters import SimulationParameters
from corrcore.simulation.roughness import RailProfile
from corrcore.simulation.wear_passage import record_passage


@dataclass
class EvolutionResult:
    """Railhead profiles of both rails: x (n,), initial (2, n), final (2, n), after each simulation
    ``history`` (k, 2, n) if kept; passages = simulations done x factor; per-simulation summaries."""

    params: SimulationParameters
    x: np.ndarray
    profile_initial: np.ndarray
    profile_final: np.ndarray
    simulations_done: int
    factor: float
    history: np.ndarray
    summaries: list = field(default_factory=list)
    cancelled: bool = False
    elapsed_s: float = 0.0

    @property
    def passages(self) -> float:
        return self.simulations_done * self.factor

    def to_dict(self, rail: int = 0) -> dict:
        """The CLI answer for ``rail`` (0: the wheel at y = +0.75 m)."""
        return {"x_m": self.x.tolist(), "profile_initial_m": self.profile_initial[rail].tolist(),
                "profile_final_m": self.profile_final[rail].tolist(), "passages": self.passages}

    def save(self, path) -> None:
        np.savez_compressed(path, x=self.x, profile_initial=self.profile_initial, profile_final=self.profile_final,
                            history=self.history, simulations_done=self.simulations_done, factor=self.factor,
                            passages=self.passages, cancelled=self.cancelled,
                            params=json.dumps(self.params.to_dict()), summaries=json.dumps(self.summaries))


def terminal_progress(stream=None, width: int = 30):
    """A progress callback drawing ``[#####     ] k/K  eta`` on stderr (one line, redrawn)."""
    stream = stream or sys.stderr
    t0 = time.perf_counter()

    def callback(k, total, result):
        frac = k / total
        el = time.perf_counter() - t0
        eta = el / k * (total - k) if k else float("nan")
        bar = "#" * int(round(width * frac))
        stream.write(f"\r[{bar:<{width}}] {k}/{total} simulations  {el:6.1f} s  eta {eta:6.1f} s")
        if k == total:
            stream.write("\n")
        stream.flush()
        return True
    return callback


def evolve(params: SimulationParameters, profile: RailProfile, simulations: int, factor: float,
           progress=None, cancel=None, save_path=None, keep_history: bool = True,
           wheelset_model=None, track=None) -> EvolutionResult:
    """Run the evolution loop (module docstring). Returns the profile after the simulations done."""
    simulations = int(check_range("simulations", simulations, 1, 100000))
    factor = check_range("factor", factor, 0.0, 1e7, low_open=True)
    if not isinstance(profile, RailProfile):
        raise InputError(f"profile must be a RailProfile, got {type(profile).__name__}")
    prof = profile.copy()
    st = build(params, prof, wheelset_model, track)
    n_lead = int(round(lead_in_cycles(params, st.profile, st.system.length) * st.steps_per_passage))
    if n_lead:
        st.run(n_lead, record_every=n_lead)
    history, summaries = [], []
    cancelled = False
    done = 0
    t0 = time.perf_counter()
    result = None
    for k in range(1, simulations + 1):
        if cancel is not None and cancel.is_set():
            cancelled = True
            break
        try:
            res = record_passage(st, 1, record_every=max(params.record_every, 10))
        except KeyboardInterrupt:
            cancelled = True
            break
        wear = np.vstack([res.wear_along(0), res.wear_along(1)])
        prof = RailProfile(prof.length, prof.height - factor * wear)
        st.set_profile(prof)
        done = k
        s = res.summary()
        summaries.append({"simulation": k, "wear_max_m": [s["wheel0"]["wear_max_m"], s["wheel1"]["wear_max_m"]],
                          "normal_amplitude_N": [s["wheel0"]["normal_amplitude_N"], s["wheel1"]["normal_amplitude_N"]]})
        if keep_history:
            history.append(prof.height.copy())
        result = EvolutionResult(params, prof.x, profile.height.copy(), prof.height.copy(), done, factor,
                                 np.zeros((0, 2, prof.n)), summaries, False, time.perf_counter() - t0)
        if k == simulations and history:
            result.history = np.array(history)
        if save_path is not None:   # the current profile (history only at the end: O(K) not O(K^2))
            _checkpoint(result, save_path, with_history=(k == simulations))
        if progress is not None:
            try:
                go = progress(k, simulations, result)
            except KeyboardInterrupt:
                go = False
            if go is False:
                cancelled = k < simulations
                break
    if result is None:
        result = EvolutionResult(params, prof.x, profile.height.copy(), prof.height.copy(), 0, factor,
                                 np.zeros((0, 2, prof.n)), [], cancelled, time.perf_counter() - t0)
    result.cancelled = cancelled
    result.elapsed_s = time.perf_counter() - t0
    if history and result.history.shape[0] != len(history):
        result.history = np.array(history)
    if save_path is not None and done and done < simulations:
        _checkpoint(result, save_path, with_history=True)
    return result


def _checkpoint(result: EvolutionResult, path, with_history: bool) -> None:
    tmp = os.fspath(path) + ".tmp.npz"
    if with_history:
        result.save(tmp)
    else:
        history = result.history
        result.history = np.zeros((0,) + result.profile_final.shape)
        try:
            result.save(tmp)
        finally:
            result.history = history
    os.replace(tmp, path)
