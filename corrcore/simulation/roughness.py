"""Rail roughness on the cyclic track: a sinusoid per rail or any measured array, periodic on L.

The cyclic track has length L = n_bays * d (d = sleeper spacing). A roughness of wavelength lambda
is periodic on the ring only if L / lambda is an integer (paper section 4: 11 bays of 0.6 m hold 60
wavelengths of 0.11 m, 13 bays hold 50 of 0.156 m). :func:`periodic_bays` finds the smallest such
ring, :class:`RailProfile` holds the railhead height of both rails on a regular periodic grid.

Convention: ``height[r, i]`` is the height (m, up) of the running surface of rail r (0 at y = +a,
1 at y = -a) at x_i = i * dx, i = 0 .. n-1, dx = L / n; wear lowers it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from corrcore.errors import InputError, check_range

MAX_AMPLITUDE = 1e-3
"""Largest roughness amplitude accepted, m (1 mm): beyond it the wheel leaves the railhead's
contact range of the linear kinematics (the static Hertz approach under 100 kN is ~0.1 mm, so a
deeper trough than that only means loss of contact; more than 1 mm is outside the model)."""


MIN_BAYS = 8
"""Fewest sleeper bays of a cyclic track in a coupled run. A ring of N bays carries only the Bloch
waves of phase 2 pi j / N of the periodic track; below 8 bays the force and wear of a passage differ
from the long-ring value by more than a few % (docs/simulation.md, "Ring length")."""


def sleeper_spacing() -> float:
    """The sleeper spacing of the Table 1 track, m (the one source: corrcore.track.Sleeper)."""
    from corrcore.track import table1
    return table1().sleeper.spacing


def periodic_bays(wavelength: float, spacing: float | None = None, max_bays: int = 60, tol: float = 1e-9,
                  min_bays: int = MIN_BAYS) -> int:
    """Smallest number of bays (>= min_bays) whose length n * spacing holds a whole number of wavelengths.

    ``spacing`` defaults to the Table 1 sleeper spacing. Raises InputError naming the wavelength when
    no n <= max_bays works (to a relative tolerance tol).
    """
    lam = check_range("wavelength", wavelength, 0.0, None, low_open=True, unit="m")
    d = check_range("spacing", sleeper_spacing() if spacing is None else spacing, 0.0, None, low_open=True, unit="m")
    for n in range(int(min_bays), int(max_bays) + 1):
        ratio = n * d / lam
        if abs(ratio - round(ratio)) <= tol * ratio and round(ratio) >= 1:
            return n
    raise InputError(f"wavelength = {lam:g} m cannot be made periodic on a cyclic track of at most {max_bays} "
                     f"bays of {d:g} m: no n <= {max_bays} makes n * {d:g} / {lam:g} an integer. Choose a "
                     f"wavelength that divides n * {d:g} m (e.g. 0.11 m: 11 bays, 0.156 m: 13 bays) or pass "
                     f"the number of bays explicitly with a wavelength dividing its length")


def check_periodic(wavelength: float, length: float, tol: float = 1e-9) -> int:
    """Number of wavelengths in ``length``; InputError if it is not an integer."""
    ratio = length / wavelength
    if abs(ratio - round(ratio)) > tol * ratio or round(ratio) < 1:
        raise InputError(f"wavelength = {wavelength:g} m is not periodic on the cyclic length {length:g} m "
                         f"({ratio:.6g} wavelengths): use a number of bays whose length is a multiple of it")
    return int(round(ratio))


@dataclass
class RailProfile:
    """Running-surface height of both rails on a periodic grid (see module docstring)."""

    length: float
    height: np.ndarray            # (2, n), m

    def __post_init__(self):
        self.height = np.ascontiguousarray(np.array(self.height, dtype=float))
        if self.height.ndim != 2 or self.height.shape[0] != 2 or self.height.shape[1] < 4:
            raise InputError(f"roughness array must have shape (2, n >= 4), got {self.height.shape}")
        if not np.all(np.isfinite(self.height)):
            raise InputError("roughness array must be finite")
        peak = float(np.abs(self.height).max())
        if peak > MAX_AMPLITUDE:
            raise InputError(f"amplitude = {peak:g} m is outside the valid range [0, {MAX_AMPLITUDE:g}] m "
                             "of the contact model")

    @property
    def n(self) -> int:
        return self.height.shape[1]

    @property
    def dx(self) -> float:
        return self.length / self.n

    @property
    def x(self) -> np.ndarray:
        return np.arange(self.n) * self.dx

    def at(self, rail: int, x) -> np.ndarray:
        """Height of ``rail`` at x (m, any value; periodic linear interpolation)."""
        xp = np.concatenate([self.x, [self.length]])
        hp = np.concatenate([self.height[rail], self.height[rail, :1]])
        return np.interp(np.mod(x, self.length), xp, hp)

    def copy(self) -> RailProfile:
        return RailProfile(self.length, self.height.copy())


def sinusoid(length: float, wavelength: float, amplitude: float, dx: float = 1e-3, phase: float = 0.0,
             rails=(0, 1)) -> RailProfile:
    """z(x) = amplitude sin(2 pi x / wavelength + phase) on the listed rails (others smooth).

    The grid spacing is adjusted to L / round(L / dx). InputError if not periodic on ``length``.
    """
    lam = check_range("wavelength", wavelength, 0.0, None, low_open=True, unit="m")
    amp = check_range("amplitude", amplitude, 0.0, MAX_AMPLITUDE, unit="m")
    check_periodic(lam, length)
    n = max(int(round(length / dx)), 4)
    x = np.arange(n) * (length / n)
    h = np.zeros((2, n))
    for r in rails:
        h[r] = amp * np.sin(2 * np.pi * x / lam + phase)
    return RailProfile(length, h)


def from_array(length: float, heights, dx: float | None = None) -> RailProfile:
    """A measured roughness: heights (n,) for both rails or (2, n), samples at x_i = i L / n.

    The array is taken as one period of the ring (its end joins its start); ``dx`` resamples it
    (periodic linear interpolation) to the simulation grid.
    """
    h = np.asarray(heights, dtype=float)
    if h.ndim == 1:
        h = np.vstack([h, h])
    prof = RailProfile(length, h)
    if dx is None:
        return prof
    n = max(int(round(length / dx)), 4)
    x = np.arange(n) * (length / n)
    return RailProfile(length, np.vstack([prof.at(0, x), prof.at(1, x)]))
