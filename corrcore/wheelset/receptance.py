"""Receptances of the spinning wheelset between surface points (paper eq. 42, damping added).

    H(omega) = Phi(v_out)^T [ -omega^2 I + i omega (D - 2 Omega Gt) + Kt + Omega^2 (Ct + s Kt_sigma) ]^-1 Phi(v_in)

Solved block by block. For a harmonic n >= 1 the c/s block splits exactly into two complex
systems for W+- = Q_c +- i Q_s (see :mod:`corrcore.wheelset.spectrum`):

    (Z -+ 2 omega g) W+- = F_c +- i F_s,     Z = Kc - omega^2 + i omega d,   g = Omega Gt[c, s]

which halves the size of every solve. Vectorised over frequency (batched LAPACK solves).
Hzz: vertical response to a vertical force at the contact point; Hxz: longitudinal response to
the same force (zero at Omega = 0 by symmetry, paper Fig. 4). Units m/N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from corrcore.errors import InputError
from corrcore.results import Result
from corrcore.units import KMH
from corrcore.wheelset.model import DEFAULT_DAMPING_RATIO, MAX_RIM_SPEED, ModalSystem, RotatingModel, max_spin
from corrcore.wheelset.spectrum import block_kind

AXES = {"x": 0, "y": 1, "z": 2}

MAX_FREQUENCIES = 100_000
"""Most frequencies of one receptance (the app uses 1200). The paper wheelset takes 2.5 s for
100 000; see docs/limits.md."""

CHUNK_FREQUENCIES = 2048
"""Frequencies solved in one batch (bounds memory: about 0.1 MB per frequency at the largest model)."""


@dataclass(frozen=True)
class ReceptanceResult(Result):
    """Complex receptances H[name] (m/N) at ``frequency_hz`` (Hz) for spin speed ``spin`` (rad/s).

    H maps "Hab" (a: response direction, b: force direction, in x, y, z) to a complex array (n_freq,).
    :meth:`to_dict`, :meth:`save` and :meth:`load` come from :class:`corrcore.results.Result` (lossless,
    the complex values kept); :meth:`cli_dict` is the answer of ``corrcore receptance --json``.
    """

    frequency_hz: np.ndarray
    spin: float
    H: dict

    def cli_dict(self) -> dict:
        """``frequency_hz`` (Hz), ``speed_rad_s``, and for every receptance ``Hab_abs`` (m/N) and
        ``Hab_phase_deg`` (degrees, the response's phase lead on the force, in (-180, 180])."""
        out = {"frequency_hz": self.frequency_hz.tolist(), "speed_rad_s": self.spin}
        for name, h in self.H.items():
            out[f"{name}_abs"] = np.abs(h).tolist()
            out[f"{name}_phase_deg"] = np.degrees(np.angle(h)).tolist()
        return out


def modal_response(system: ModalSystem, spin: float, omega: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Complex modal amplitudes Q (n_freq, N) for generalized force amplitudes ``force`` (N,)."""
    omega = np.asarray(omega, float)
    q = np.zeros((len(omega), system.size), complex)
    w2 = omega[:, None, None] ** 2
    iw = 1j * omega[:, None, None]
    for b, (i, j) in enumerate(system.blocks):
        n, m = block_kind(system, b)
        d_full, k_full = system.block_system(spin, b)
        f = force[i:j]
        if n == 0:
            z = k_full[None] - w2 * np.eye(j - i)[None] + iw * d_full[None]
            q[:, i:j] = np.linalg.solve(z, np.broadcast_to(f, (len(omega), j - i))[..., None])[..., 0]
            continue
        # d_full = D - 2 Omega G: its c-c block is the damping d, its c-s block is -2 Omega g
        d, g = d_full[:m, :m], -0.5 * d_full[:m, m:]
        z = k_full[None, :m, :m] - w2 * np.eye(m)[None] + iw * d[None]
        two_wg = 2 * omega[:, None, None] * g[None]
        rhs_p = np.broadcast_to(f[:m] + 1j * f[m:], (len(omega), m))[..., None]
        rhs_m = np.broadcast_to(f[:m] - 1j * f[m:], (len(omega), m))[..., None]
        w_plus = np.linalg.solve(z - two_wg, rhs_p)[..., 0]
        w_minus = np.linalg.solve(z + two_wg, rhs_m)[..., 0]
        q[:, i:i + m] = 0.5 * (w_plus + w_minus)
        q[:, i + m:j] = (w_plus - w_minus) / 2j
    return q


def receptance(model: RotatingModel, spin: float, frequency_hz, pairs=("zz", "xz"),
               point_in=None, point_out=None, damping_ratio: float = DEFAULT_DAMPING_RATIO,
               stress_stiffening: bool = True, model_kind: str = "rotating") -> ReceptanceResult:
    """Receptances H_ab (a: response direction, b: force direction in x, y, z) at ``spin`` (rad/s).

    point_in / point_out: (r, y, phi) of the force and response points; default the contact point
    of the wheel at the largest y (bottom of the wheel, phi = pi). frequency_hz: array, Hz, in
    (0, model.f_max_hz] (above the modal truncation the model has no modes to answer with); at most
    :data:`MAX_FREQUENCIES` of them. spin at most MAX_RIM_SPEED / r_outer (docs/limits.md).
    """
    f = _frequencies(model, frequency_hz)
    top = max_spin(model.geometry)
    if isinstance(spin, bool) or not np.isfinite(spin) or not 0 <= spin <= top:
        raise InputError(f"speed = {spin!r} rad/s must be finite and within [0, {top:.4g}] rad/s "
                         f"(rim speed up to {MAX_RIM_SPEED / KMH:g} km/h; docs/limits.md)")
    for p in pairs:
        if len(p) != 2 or any(c not in AXES for c in p):
            raise InputError(f"receptance pair {p!r} must be two letters of x, y, z (response, force)")
    r_c, y_c = max(model.geometry.contact_points(), key=lambda pt: pt[1])
    p_in = (r_c, y_c, np.pi) if point_in is None else point_in
    p_out = p_in if point_out is None else point_out
    system = model.system(model_kind, stress_stiffening=stress_stiffening, damping_ratio=damping_ratio)
    phi_in = model.Phi(*[[v] for v in p_in])[0]     # (3, N)
    phi_out = phi_in if point_out is None else model.Phi(*[[v] for v in p_out])[0]
    if model_kind == "rigid":                        # the system holds the rigid-body coordinates only
        keep = np.asarray(model.coords.rigid, bool)
        phi_in, phi_out = phi_in[:, keep], phi_out[:, keep]
    omega = 2 * np.pi * f
    out = {f"H{a}{b}": np.empty(len(f), complex) for a, b in pairs}
    for start in range(0, len(f), CHUNK_FREQUENCIES):   # memory bounded by the chunk, not by len(f)
        part = slice(start, start + CHUNK_FREQUENCIES)
        by_force = {}
        for a, b in pairs:
            if b not in by_force:
                by_force[b] = modal_response(system, spin, omega[part], phi_in[AXES[b]])
            out[f"H{a}{b}"][part] = by_force[b] @ phi_out[AXES[a]]
    return ReceptanceResult(f, float(spin), out)


def _frequencies(model: RotatingModel, frequency_hz) -> np.ndarray:
    """Frequencies as a checked 1-D array, Hz: 1 to MAX_FREQUENCIES finite values in (0, f_max]."""
    f = np.atleast_1d(np.asarray(frequency_hz, float))
    if f.ndim != 1 or not 1 <= f.size <= MAX_FREQUENCIES:
        raise InputError(f"frequencies: {f.size} values; give 1 to {MAX_FREQUENCIES} (docs/limits.md)")
    if np.any(~np.isfinite(f)) or np.any(f <= 0) or np.any(f > model.f_max_hz):
        raise InputError(f"frequencies must be finite and within (0, {model.f_max_hz:g}] Hz, the model's "
                         f"modal truncation f_max (build it with a higher f_max for more); got "
                         f"{np.nanmin(f):g} .. {np.nanmax(f):g} Hz")
    return f
