"""Campbell diagram: fixed-frame frequencies of the spinning wheelset against speed (paper Fig. 5).

Branches are followed across speeds by eigenvector similarity (and a frequency predictor), not by
sorting, and labelled by their identity at the first speed: forward / backward for harmonics
n >= 1 (see :mod:`corrcore.wheelset.spectrum` for the sign convention), single for n = 0.
A backward branch that passes through zero (a thin disc's critical speed) keeps its label; its
frequency is reported as |omega|. Speeds in rad/s inside; km/h at the edges (V = Omega r0).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from corrcore.errors import InputError, check_range
from corrcore.results import Result
from corrcore.units import KMH
from corrcore.wheelset.model import MAX_RIM_SPEED, ModalSystem, RotatingModel, max_spin
from corrcore.wheelset.spectrum import block_kind, block_roots

MAX_SPEEDS = 10_000
"""Most speeds of one Campbell diagram (the app draws 151; paper Fig. 5 needs about 100). The paper
wheelset takes about 2.6 s for 10 000 speeds; see docs/limits.md."""

CHUNK_SPEEDS = 512
"""Speeds whose eigenproblems are solved in one batch (bounds memory)."""


UNSTABLE_GROWTH_RATE = 1e-3
"""Growth rate -Im omega (1/s) above which a branch is reported unstable: an e-folding time under
1000 s. The eigen-solver leaves up to about 2e-5 1/s on the rigid-body roots of a stable system; the
false tilt instability of eq. 39 as printed (docs/theory.md section 3) is tens of 1/s at 250 km/h."""


@dataclass(frozen=True)
class Branch(Result):
    """One line of the Campbell diagram.

    frequency_hz: fixed-frame frequency |Re omega| / 2 pi at every speed, Hz. growth_rate: -Im omega
    where positive (an unstable root), 1/s. coordinate: index of the mode (c-family or n = 0
    coordinate) the branch starts from at the first speed.
    """

    name: str
    harmonic: int
    direction: str
    rigid: bool
    coordinate: int
    frequency_hz: np.ndarray
    growth_rate: np.ndarray

    @property
    def label(self) -> str:
        return self.name if self.direction == "single" else f"{self.name} ({self.direction})"

    @property
    def unstable(self) -> np.ndarray:
        """(n_speeds,) bool: growth_rate above :data:`UNSTABLE_GROWTH_RATE`."""
        return self.growth_rate > UNSTABLE_GROWTH_RATE

    def cli_dict(self) -> dict:
        """The branch in ``corrcore campbell --json``: label, mode, harmonic, direction, rigid,
        frequency_hz (Hz) and growth_rate_1_per_s (-Im omega where positive, 1/s) at every speed."""
        return {"name": self.label, "mode": self.name, "harmonic": self.harmonic,
                "direction": self.direction, "rigid": self.rigid,
                "frequency_hz": self.frequency_hz.tolist(), "growth_rate_1_per_s": self.growth_rate.tolist()}


@dataclass(frozen=True)
class Crossing(Result):
    """Two branches crossing: speed (rad/s and km/h), frequency (Hz) and the branch labels."""

    speed_rad_s: float
    speed_kmh: float
    frequency_hz: float
    branches: tuple[str, str]

    def cli_dict(self) -> dict:
        return {"speed_kmh": self.speed_kmh, "speed_rad_s": self.speed_rad_s,
                "frequency_hz": self.frequency_hz, "branches": list(self.branches)}


@dataclass(frozen=True)
class CampbellResult(Result):
    """Campbell diagram: speeds (rad/s), rolling radius (m), branches and their crossings.

    stress_stiffening False is eq. 39 as printed (``--paper-form``), whose spinning rigid tilt is
    unstable: see :meth:`instabilities`. to_dict / save / load: :class:`corrcore.results.Result`.
    """

    speed_rad_s: np.ndarray
    rolling_radius: float
    branches: tuple[Branch, ...]
    crossings: tuple[Crossing, ...] = field(default=())
    stress_stiffening: bool = True

    @property
    def speed_kmh(self) -> np.ndarray:
        return self.speed_rad_s * self.rolling_radius / KMH

    def branch(self, label: str) -> Branch:
        for b in self.branches:
            if b.label == label:
                return b
        raise KeyError(label)

    def instabilities(self) -> list[dict]:
        """The unstable branches (growth rate above :data:`UNSTABLE_GROWTH_RATE`): label, the first
        unstable speed (km/h), the largest growth rate (1/s), the speed (km/h) and frequency (Hz) there."""
        out = []
        v = self.speed_kmh
        for b in self.branches:
            bad = b.unstable
            if bad.any():
                k = int(np.argmax(b.growth_rate))
                out.append({"branch": b.label, "from_speed_kmh": float(v[np.argmax(bad)]),
                            "max_growth_rate_1_per_s": float(b.growth_rate[k]), "at_speed_kmh": float(v[k]),
                            "frequency_hz": float(b.frequency_hz[k])})
        return out

    def cli_dict(self) -> dict:
        """The answer of ``corrcore campbell --json``: speeds (km/h, rad/s), branches (Branch.cli_dict),
        crossings, whether stress stiffening is on, and the unstable branches (:meth:`instabilities`)."""
        return {"speed_kmh": self.speed_kmh.tolist(), "speed_rad_s": self.speed_rad_s.tolist(),
                "stress_stiffening": self.stress_stiffening,
                "branches": [b.cli_dict() for b in self.branches],
                "crossings": [c.cli_dict() for c in self.crossings], "unstable": self.instabilities()}


def _chunks(spins: np.ndarray, size: int = CHUNK_SPEEDS):
    for start in range(0, len(spins), size):
        yield start, spins[start:start + size]


def _track_block(system: ModalSystem, b: int, spins: np.ndarray):
    """Roots of block b followed across ``spins``: omega (n_speeds, k), initial W (m, k), k branches.

    The roots are computed :data:`CHUNK_SPEEDS` speeds at a time, so memory does not grow with the
    number of speeds (only the tracked frequencies are kept)."""
    n, m = block_kind(system, b)
    keep = slice(m, 2 * m) if n == 0 else slice(0, 2 * m)   # n = 0: the +- pairs, keep the upper half
    scale = 2 * np.pi * 2.0  # rad/s: frequency misfit equivalent to a full loss of similarity
    tracked = None
    for start, chunk in _chunks(spins):
        vals, vecs = block_roots(system, b, chunk)
        vals, vecs = vals[:, keep], vecs[:, :, keep]
        if tracked is None:
            tracked = np.empty((len(spins), vals.shape[1]), complex)
            tracked[0] = vals[0]
            first_vec = vecs[0]
            prev_vec, prev_val, prev2_val = vecs[0], vals[0], vals[0]
        for c in range(1 if start == 0 else 0, len(chunk)):
            s = start + c
            predicted = 2 * prev_val.real - prev2_val.real if s >= 2 else prev_val.real
            overlap = np.abs(prev_vec.conj().T @ vecs[c])                     # (k_prev, k_new)
            cost = (1 - overlap) + np.abs(vals[c].real[None, :] - predicted[:, None]) / scale
            _, cols = linear_sum_assignment(cost)
            prev2_val = prev_val
            prev_val, prev_vec = vals[c][cols], vecs[c][:, cols]
            tracked[s] = prev_val
    return tracked, first_vec, n, m


def _speeds(model: RotatingModel, speeds_rad_s) -> np.ndarray:
    """The spin speeds as a checked 1-D array (rad/s): 1 to MAX_SPEEDS finite, increasing values in
    [0, max_spin(geometry)]."""
    spins = np.atleast_1d(np.asarray(speeds_rad_s, float))
    if spins.ndim != 1 or not 1 <= spins.size <= MAX_SPEEDS:
        raise InputError(f"speeds: {spins.size} values; give 1 to {MAX_SPEEDS} spin speeds (docs/limits.md)")
    top = max_spin(model.geometry)
    if np.any(~np.isfinite(spins)) or np.any(spins < 0) or np.any(spins > top):
        raise InputError(f"speeds must be finite and within [0, {top:.4g}] rad/s (rim speed up to "
                         f"{MAX_RIM_SPEED / KMH:g} km/h; docs/limits.md); got {spins.min():g} .. {spins.max():g}")
    if np.any(np.diff(spins) < 0):
        raise InputError("speeds must be increasing")
    return spins


def campbell(model: RotatingModel, speeds_rad_s, f_max_hz: float | None = None,
             stress_stiffening: bool = True, model_kind: str = "rotating") -> CampbellResult:
    """Campbell diagram of ``model`` at spin speeds ``speeds_rad_s`` (rad/s, increasing).

    f_max_hz bounds the zero-speed frequencies of the branches kept (default: the model's
    truncation). Rigid-body branches are included (they carry the nutation).
    """
    spins = _speeds(model, speeds_rad_s)
    f_max = model.f_max_hz if f_max_hz is None else check_range("fmax", f_max_hz, 0.0, None,
                                                               low_open=True, unit="Hz")
    system = model.system(model_kind, stress_stiffening=stress_stiffening, damping_ratio=0.0)
    coords = system.coords
    branches = []
    for b, (i0, _) in enumerate(system.blocks):
        omega, w0, n, m = _track_block(system, b, spins)
        for col in range(omega.shape[1]):
            local = int(np.argmax(np.abs(w0[:, col])))
            idx = i0 + local
            if coords.omega[idx] / (2 * np.pi) > f_max:
                continue
            direction = "single" if n == 0 else ("backward" if col < m else "forward")
            branches.append(Branch(str(coords.name[idx]), n, direction, bool(coords.rigid[idx]), idx,
                                   np.abs(omega[:, col].real) / (2 * np.pi),
                                   np.maximum(0.0, -omega[:, col].imag)))
    branches.sort(key=lambda br: (br.frequency_hz[0], br.harmonic, br.direction))
    r0 = model.geometry.contact_points()[0][0]
    result = CampbellResult(spins, r0, tuple(branches), stress_stiffening=stress_stiffening)
    return replace(result, crossings=find_crossings(result))


def find_crossings(result: CampbellResult, min_separation_hz: float = 0.5) -> tuple[Crossing, ...]:
    """Speeds where two branches cross (strict sign change of their difference, linear interpolation).

    Pairs that never separate by more than ``min_separation_hz`` (near-coincident lines such as the
    symmetric and antisymmetric wheel modes) are skipped, as are pairs of rigid-body branches and
    the split of two branches that start together at the first speed.
    """
    out = []
    br = result.branches
    v = result.speed_rad_s
    for a in range(len(br)):
        for b in range(a + 1, len(br)):
            if br[a].rigid and br[b].rigid:
                continue
            d = br[a].frequency_hz - br[b].frequency_hz
            if np.max(np.abs(d)) < min_separation_hz:
                continue
            starts_together = abs(d[0]) < 1e-6 * max(1.0, br[a].frequency_hz[0])
            for k in np.flatnonzero(d[:-1] * d[1:] < 0):
                if k == 0 and starts_together:
                    continue  # a double mode splitting at rest, not a crossing
                t = d[k] / (d[k] - d[k + 1])
                spin = v[k] + t * (v[k + 1] - v[k])
                f = br[a].frequency_hz[k] + t * (br[a].frequency_hz[k + 1] - br[a].frequency_hz[k])
                out.append(Crossing(float(spin), float(spin * result.rolling_radius / KMH), float(f),
                                    (br[a].label, br[b].label)))
    out.sort(key=lambda c: (c.speed_rad_s, c.frequency_hz))
    return tuple(out)
