"""Track receptance H(omega) = u_out / F_in (m/N) of the cyclic track, vectorised over frequency.

Method (exact for the modal model of :mod:`corrcore.track.model`, fast): substructure coupling at
the railpads. For a cyclic rail the cosine and sine modes of each wavenumber add up to a function of
the distance only, so the rail receptance between two points on the same rail is

    T_m(dx, omega) = sum_p  W_p^2 cos(k_p dx) / (omega_p^2 - omega^2 + 2 i zeta omega_p omega)

for each motion m (vertical w, lateral v, twist phi; module :mod:`corrcore.track.rail`). The sleeper
receptance at its two rail seats follows from its modal matrices. With the pad relative displacements
delta (3 per rail seat: vertical, lateral at the foot, twist) and pad impedances Z_p = k + i omega c,

    (I + (G_rail + G_sleeper) Z_p) delta = G_rail,in F,   pad forces on the rails f = -Z_p delta,
    u_out = G_out,in F + G_out,rail f   (+ static residual of the truncated rail modes).

All sleepers are identical and equally spaced on the ring, so the (6N x 6N) operator is block-
circulant in the sleeper index: a DFT over the sleepers (Bloch waves of the periodic track, e.g.
Mead, J. Sound Vib. 1996) splits it into N independent 6 x 6 solves per frequency. :func:`receptance_direct`
solves the assembled modal
system instead and is used as the slow reference in the tests.

The ring phases 2 pi j / N sample the Bloch phase of the infinite periodic track; ``track='infinite'``
integrates over it instead (:mod:`corrcore.track.infinite`): the receptance of the real track,
the limit N -> infinity of the ring.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from corrcore.errors import InputError, check_range
from corrcore.results import Result
from corrcore.track import _kernels
from corrcore.track.model import TrackModel, _check_rail
from corrcore.track.rail import foot_coefficients, head_coefficients
from corrcore.track.sleeper import SleeperModes

_CHUNK = 256
_F_DIRECT = 0.5      # Hz; below it the assembled system is solved directly (see track_receptance)


@dataclass
class TrackReceptance(Result):
    """Result of :func:`track_receptance`: complex H (m/N) at frequency_hz (Hz), and the points used.

    description: the points, directions and track (JSON-ready values); n_phase: the Bloch phases used
    per frequency (infinite track) or None (ring). to_dict / save / load: :class:`corrcore.results.Result`.
    """

    frequency_hz: np.ndarray
    H: np.ndarray
    description: dict = field(default_factory=dict)
    n_phase: np.ndarray | None = None      # infinite track: Bloch phases used per frequency

    def cli_dict(self) -> dict:
        """``frequency_hz`` (Hz), ``H_abs`` (m/N), ``H_phase_deg`` (degrees), the description's entries
        and, for the infinite track, ``n_phase``."""
        extra = {} if self.n_phase is None else {"n_phase": self.n_phase.tolist()}
        return {"frequency_hz": self.frequency_hz.tolist(), "H_abs": np.abs(self.H).tolist(),
                "H_phase_deg": np.degrees(np.angle(self.H)).tolist(), **self.description, **extra}

    def peaks(self, f_min: float = 0.0, f_max: float = np.inf) -> np.ndarray:
        """Frequencies (Hz) of the local maxima of |H| in [f_min, f_max], refined by a parabola in
        log|H| through the three samples around each maximum."""
        return _peaks(self.frequency_hz, np.abs(self.H), f_min, f_max)


def _solve(A, B):
    """Batched small complex solve (numba kernel, see _kernels.solve_batched)."""
    A = np.ascontiguousarray(A, dtype=complex)
    B = np.ascontiguousarray(B, dtype=complex)
    X = np.empty_like(B)
    _kernels.solve_batched(A, B, X)
    return X


def _peaks(f, a, f_min, f_max, minima=False):
    y = np.log(a) * (-1 if minima else 1)
    out = []
    for i in range(1, len(f) - 1):
        if y[i] > y[i - 1] and y[i] >= y[i + 1] and f_min <= f[i] <= f_max:
            d = y[i - 1] - 2 * y[i] + y[i + 1]
            s = 0.5 * (y[i - 1] - y[i + 1]) / d if d != 0 else 0.0
            out.append(f[i] + s * 0.5 * (f[i + 1] - f[i - 1]))
    return np.array(out)


def position_x(model: TrackModel, position) -> float:
    """x (m) of 'midspan' (middle of bay 0), 'sleeper' (above sleeper 0) or a number."""
    if position == "midspan":
        return 0.5 * model.spacing
    if position == "sleeper":
        return 0.0
    try:
        return float(position)
    except (TypeError, ValueError):
        raise InputError(f"position = {position!r}: use 'midspan', 'sleeper' or x in metres") from None


class _Coupled:
    """Per-model frequency-independent data of the pad coupling."""

    def __init__(self, model: TrackModel):
        self.model = model
        rail = model.rail
        self.zeta = model.params.rail.loss_factor / 2.0
        self.pairs = []
        for m in rail.motions:
            cos = m.family == 0
            self.pairs.append((m.wavenumber[cos], m.omega[cos], m.amplitude[cos] ** 2))
        self.foot = np.array(foot_coefficients(rail.section))               # (3 comps, 3 motions)
        self.kp, self.cp = model.pad_coefficients()

    def T(self, dx, omega):
        """(3 motions, n_omega, len(dx)) rail transfer functions."""
        out = []
        for k, om, w in self.pairs:
            D = om[None, :] ** 2 - omega[:, None] ** 2 + 2j * self.zeta * om[None, :] * omega[:, None]
            out.append(np.einsum("fp,pd->fd", w[None, :] / D, np.cos(np.outer(k, dx))))   # no BLAS threads
        return np.array(out)

    def sleeper_G(self, omega):
        """(n_omega, 6, 6) sleeper receptance at its seats (rail 0: z, y, beta; rail 1: z, y, beta)."""
        return sleeper_seat_receptance(self.model.sleeper, omega)


def sleeper_seat_receptance(sleeper: SleeperModes, omega) -> np.ndarray:
    """(n_omega, 6, 6) receptance (m/N, rad/(N m)) of one sleeper on its ballast at its two rail
    seats (rail 0: z, y, beta; rail 1: z, y, beta) at angular frequencies ``omega`` (rad/s)."""
    S = sleeper.seat_rows.reshape(6, sleeper.count)
    out = np.empty((omega.size, 6, 6), complex)
    for lo in range(0, omega.size, 1024):                      # chunks: bounded memory
        om = omega[lo:lo + 1024, None, None]
        Z = sleeper.K[None] + 1j * om * sleeper.C[None] - om**2 * np.eye(sleeper.count)[None]
        X = _solve(Z, np.broadcast_to(S.T.astype(complex), (om.shape[0],) + S.T.shape))
        out[lo:lo + 1024] = np.einsum("ik,fkj->fij", S, X)
    return out


TRACKS = ("ring", "infinite")


def track_receptance(model: TrackModel, frequency_hz, position="midspan", direction: str = "vertical",
                     rail: int = 0, y_offset: float = 0.0, position_in=None, direction_in: str | None = None,
                     rail_in: int | None = None, y_offset_in: float | None = None,
                     residual: bool = True, track: str = "ring", rtol: float | None = None,
                     n_phase: int | None = None) -> TrackReceptance:
    """Receptance (m/N) of the railhead of ``rail`` at ``position`` in ``direction`` ('vertical' or
    'lateral') to a force on the railhead. The input defaults to the same point and direction
    (point receptance); give ``*_in`` for cross receptances (other direction, point or rail).

    ``y_offset``: lateral offset (m) on the head from the rail centre line; torsion makes it move.
    ``residual``: add the static flexibility of the rail modes above the truncation frequency.
    ``track``: 'ring' = the cyclic track of ``model.n_bays`` bays (the model itself); 'infinite' =
    the infinite periodic track with the same rails, pads and sleepers (Bloch-wave integral over
    the phase, :mod:`corrcore.track.infinite`; ``model.n_bays`` is not used). For the infinite
    track, ``rtol`` (default 1e-4) sets the adaptive phase quadrature, or ``n_phase`` a fixed rule;
    ``n_phase`` of the result gives the phases used per frequency.
    """
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise InputError("frequency_hz must be a non-empty 1-D array of finite values >= 0 Hz")
    if track not in TRACKS:
        raise InputError(f"track = {track!r}: use 'ring' (cyclic track of n_bays bays) or 'infinite'")
    _check_rail(rail)
    rail_in = rail if rail_in is None else rail_in
    _check_rail(rail_in)
    direction_in = direction if direction_in is None else direction_in
    for name, d in (("direction", direction), ("direction_in", direction_in)):
        if d not in ("vertical", "lateral"):
            raise InputError(f"{name} = {d!r}: use 'vertical' or 'lateral'")
    y_in = y_offset if y_offset_in is None else y_offset_in
    check_range("y_offset", y_offset, -0.05, 0.05, unit="m")
    check_range("y_offset_in", y_in, -0.05, 0.05, unit="m")
    x_out = position_x(model, position)
    x_in = x_out if position_in is None else position_x(model, position_in)
    desc = {"position_m": x_out, "direction": direction, "rail": rail, "y_offset_m": y_offset,
            "position_in_m": x_in, "direction_in": direction_in, "rail_in": rail_in,
            "y_offset_in_m": y_in, "flexible_sleepers": model.params.sleeper.flexible}
    if track == "infinite":
        return _infinite(model, f, x_out, direction, rail, y_offset, x_in, direction_in, rail_in, y_in,
                         residual, rtol, n_phase, desc)
    if rtol is not None or n_phase is not None:
        raise InputError("rtol and n_phase set the phase quadrature of track='infinite'; "
                         "the ring sums its n_bays phases exactly")
    H = _ring(model, f, x_out, direction, rail, y_offset, x_in, direction_in, rail_in, y_in, residual)
    desc.update({"track": f"ring of {model.n_bays} bays", "n_bays": model.n_bays})
    return TrackReceptance(f, H, desc)


def _infinite(model, f, x_out, direction, rail, y_offset, x_in, direction_in, rail_in, y_in, residual,
              rtol, n_phase, desc) -> TrackReceptance:
    """track_receptance of the infinite periodic track (corrcore.track.infinite)."""
    from corrcore.track.infinite import RTOL, BlochCell, Points, infinite_receptance
    rtol = RTOL if rtol is None else check_range("rtol", rtol, 1e-12, 0.1)
    if n_phase is not None:
        if isinstance(n_phase, bool) or not float(n_phase).is_integer():
            raise InputError(f"n_phase = {n_phase!r} must be an integer in [8, 1000000]")
        n_phase = int(check_range("n_phase", n_phase, 8, 1_000_000))
    sec = model.rail.section
    pts = Points(x_out, x_in, np.array(head_coefficients(sec, direction, y_offset)),
                 np.array(head_coefficients(sec, direction_in, y_in)), rail, rail_in)
    H, used, conv = infinite_receptance(BlochCell(model.params, model.sleeper), f, pts, rtol, n_phase, residual)
    desc.update({"track": "infinite periodic", "n_bays": None,
                 "quadrature": ("adaptive Gauss-Kronrod in the Bloch phase" if n_phase is None
                                else "composite Gauss-Legendre in the Bloch phase"),
                 "phase_rtol": rtol if n_phase is None else None,
                 "n_phase_min": int(used.min()), "n_phase_max": int(used.max()),
                 "converged": bool(conv.all())})
    return TrackReceptance(f, H, desc, n_phase=used)


def _ring(model, f, x_out, direction, rail, y_offset, x_in, direction_in, rail_in, y_in, residual) -> np.ndarray:
    """Receptance of the N-bay ring: Bloch waves of the ring, one 6 x 6 solve per ring phase."""
    cp = _Coupled(model)
    sec = model.rail.section
    c_out = np.array(head_coefficients(sec, direction, y_offset))
    c_in = np.array(head_coefficients(sec, direction_in, y_in))
    N = model.n_bays
    xs = model.sleeper_positions
    H = np.empty(f.size, complex)
    f_sub = np.where(f < _F_DIRECT, 1.0, f)                      # placeholder, replaced below
    for lo in range(0, f.size, _CHUNK):
        om = 2 * np.pi * f_sub[lo:lo + _CHUNK]
        nf = om.size
        T_seats = cp.T(np.arange(N) * model.spacing, om)            # (3, nf, N lags), T(l d)
        T_in = cp.T(xs - x_in, om)                                  # seat - input
        T_out = cp.T(x_out - xs, om)                                # output - seat
        T_oi = cp.T(np.array([x_out - x_in]), om)[:, :, 0]          # (3, nf)
        # rail seat receptance G(l)_cc' = sum_m foot[c, m] foot[c', m] T_m(l d), block-circulant in
        # the sleeper index; the DFT over l block-diagonalises the whole coupled problem (Bloch waves)
        Grail = np.fft.fft(np.einsum("cm,dm,mfl->flcd", cp.foot, cp.foot, T_seats), axis=1)  # (nf, N, 3, 3)
        Ghat = np.zeros((nf, N, 6, 6), complex)
        Ghat[:, :, :3, :3] = Grail
        Ghat[:, :, 3:, 3:] = Grail
        Ghat += cp.sleeper_G(om)[:, None]                           # same sleeper under every seat
        Zp = np.tile(cp.kp[None, :] + 1j * om[:, None] * cp.cp[None, :], (1, 2))      # (nf, 6)
        A = np.eye(6)[None, None] + Ghat * Zp[:, None, None, :]
        g = np.zeros((nf, N, 6), complex)                           # rail-side seat displacement by F
        g[:, :, 3 * rail_in:3 * rail_in + 3] = np.einsum("cm,m,mfj->fjc", cp.foot, c_in, T_in)
        h = np.zeros((nf, N, 6), complex)                           # output per unit seat force
        h[:, :, 3 * rail:3 * rail + 3] = np.einsum("m,cm,mfj->fjc", c_out, cp.foot, T_out)
        delta_hat = _solve(A.reshape(nf * N, 6, 6), np.fft.fft(g, axis=1).reshape(nf * N, 6, 1)).reshape(nf, N, 6)
        delta = np.fft.ifft(delta_hat, axis=1)
        fp = -Zp[:, None, :] * delta                                # pad forces on the rails
        H0 = np.einsum("m,m,mf->f", c_out, c_in, T_oi) if rail == rail_in else 0.0
        H[lo:lo + nf] = H0 + np.einsum("fjc,fjc->f", h, fp)
    if residual and rail == rail_in:
        R = model.residual_motion([x_out - x_in])[:, 0]
        H = H + float(np.sum(c_out * c_in * R))
    # the free-rail rigid modes make the substructure receptances singular at 0 Hz (cancelled by the
    # pads); below 0.5 Hz solve the assembled system instead
    low = f < _F_DIRECT
    if np.any(low):
        H[low] = receptance_direct(model, f[low], x_out, direction, rail, y_offset, x_in, direction_in,
                                   rail_in, y_in, residual)
    return H


def receptance_direct(model: TrackModel, frequency_hz, position="midspan", direction="vertical", rail=0,
                      y_offset=0.0, position_in=None, direction_in=None, rail_in=None, y_offset_in=None,
                      residual=True) -> np.ndarray:
    """Slow reference: solve (K + i omega C - omega^2 I) q = R_in^T at each frequency (tests only)."""
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    rail_in = rail if rail_in is None else rail_in
    direction_in = direction if direction_in is None else direction_in
    y_in = y_offset if y_offset_in is None else y_offset_in
    x_out = position_x(model, position)
    x_in = x_out if position_in is None else position_x(model, position_in)
    K, C = model.matrices
    idx = {"lateral": 0, "vertical": 1}
    r_out = model.head_rows(rail, x_out, y_offset)[idx[direction]]
    r_in = model.head_rows(rail_in, x_in, y_in)[idx[direction_in]]
    I = np.eye(model.n_dof)
    H = np.array([r_out @ np.linalg.solve(K + 1j * w * C - w * w * I, r_in) for w in 2 * np.pi * f])
    if residual and rail == rail_in:
        H = H + model.residual_flexibility(y_offset, y_in, x_out - x_in)[idx[direction], idx[direction_in]]
    return H
