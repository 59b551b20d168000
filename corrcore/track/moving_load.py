"""The track in the time domain: a steppable modal system and the moving-load analysis.

The coupled wheelset-track integrator needs, per time step, the railhead displacement and velocity
at the contact points and the generalised forces of the contact forces. With the modal model of
:mod:`corrcore.track.model` (q'' + C q' + K q = Q, unit mass, coordinate ordering documented there):

    u_c = R(x_c, e) q [+ residual_flexibility(e, e) F],   u_c' (material) = R(x_c, e) q',
    Q   = R(x_c, e)^T F,

with R from ``TrackModel.head_rows_local`` (or the numba kernel ``_kernels.railhead_rows`` on the
rail arrays of :class:`TrackArrays`); ``TrackModel.point_forces`` sums several contact forces into Q,
``TrackModel.rail_displacement`` / ``rail_velocity`` evaluate the railhead state. :class:`NewmarkStepper`
advances the track alone with the
average-acceleration rule; :func:`run_moving_load` drives it with a constant moving force.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg

from corrcore.errors import InputError, check_range
from corrcore.results import Result
from corrcore.track import _kernels
from corrcore.track.model import TrackModel, _check_rail
from corrcore.track.rail import RailheadModes


@dataclass(frozen=True)
class TrackArrays:
    """Plain arrays of the track for numba kernels: ``rail`` the modes of one rail (the same for both
    rails; :class:`corrcore.track.rail.RailheadModes`), rail_offsets: first index of rail 0 / rail 1
    in q; K, C: (n_dof, n_dof)."""

    rail: RailheadModes
    rail_offsets: tuple[int, int]
    K: np.ndarray
    C: np.ndarray


class MovingLoad(NamedTuple):
    """A constant railhead force for :func:`corrcore.track._kernels.moving_load_loop`: first index
    rail_offset of the loaded rail's block in q, start x0 (m), speed (m/s), force (force_y, force_z) (N)
    at the lateral offset y_offset (m) on the head."""

    rail_offset: int
    x0: float
    speed: float
    force_y: float
    force_z: float
    y_offset: float


def track_arrays(model: TrackModel, damped: bool = True) -> TrackArrays:
    """The model as plain arrays; ``damped=False`` zeroes C (for energy checks)."""
    K, C = model.matrices
    return TrackArrays(model.railhead_modes, (0, model.n_rail), K, C if damped else np.zeros_like(C))


class NewmarkStepper:
    """Average-acceleration Newmark integration of the track alone, time step ``dt`` (s).

    ``step(Q)`` advances (q, v, a) by one step with the generalised force Q at the new time.
    Unconditionally stable; conserves the energy 1/2 v.v + 1/2 q.K.q exactly when undamped.
    """

    def __init__(self, model: TrackModel, dt: float, damped: bool = True):
        self.dt = check_range("dt", dt, 0.0, 1.0, low_open=True, unit="s")
        self.arrays = track_arrays(model, damped)
        K, C = self.arrays.K, self.arrays.C
        n = K.shape[0]
        self.S = np.ascontiguousarray(scipy.linalg.inv(K + 2.0 / dt * C + 4.0 / dt**2 * np.eye(n)))
        self.q = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)

    def set_state(self, q, v, Q) -> None:
        """Set displacement, velocity and the force at this time (the acceleration follows)."""
        K, C = self.arrays.K, self.arrays.C
        self.q = np.array(q, float)
        self.v = np.array(v, float)
        self.a = np.asarray(Q, float) - K @ self.q - C @ self.v

    def step(self, Q) -> None:
        n = self.q.size
        q1, v1, a1 = np.empty(n), np.empty(n), np.empty(n)
        _kernels.newmark_step(self.S, self.arrays.C, self.q, self.v, self.a,
                              np.ascontiguousarray(Q, dtype=float), self.dt, q1, v1, a1)
        self.q, self.v, self.a = q1, v1, a1

    def energy(self) -> float:
        return float(0.5 * self.v @ self.v + 0.5 * self.q @ self.arrays.K @ self.q)


@dataclass
class MovingLoadResult(Result):
    """Constant force moving along a railhead: time histories under the load.

    t (s), x (m, position of the load), u, v (nt, 2): railhead (u_y, u_z) displacement (m; includes
    the static residual of the truncated rail modes) and velocity (m/s) under the load;
    energy (J) stored, work (J) of the force (discrete and continuous forms); speed (m/s), force
    (F_y, F_z) (N). to_dict / save / load: :class:`corrcore.results.Result`.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    v: np.ndarray
    energy: np.ndarray
    work: np.ndarray
    work_continuous: np.ndarray
    speed: float
    force: tuple
    description: dict = dataclasses.field(default_factory=dict)

    def cli_dict(self) -> dict:
        """Time histories as named lists (s, m, m/s, J, N) and the description's entries."""
        return {"t_s": self.t.tolist(), "x_m": self.x.tolist(), "u_lateral_m": self.u[:, 0].tolist(),
                "u_vertical_m": self.u[:, 1].tolist(), "v_lateral_m_s": self.v[:, 0].tolist(),
                "v_vertical_m_s": self.v[:, 1].tolist(), "energy_J": self.energy.tolist(),
                "work_J": self.work.tolist(), "speed_m_s": self.speed, "force_N": list(self.force),
                **self.description}

    def spectrum(self, component: int = 1, t_from: float = 0.0):
        """(frequency_hz, amplitude) of the displacement under the load after ``t_from`` (mean removed)."""
        sel = self.t >= t_from
        y = self.u[sel, component] - self.u[sel, component].mean()
        dt = self.t[1] - self.t[0]
        amp = np.abs(np.fft.rfft(y)) * 2 / y.size
        return np.fft.rfftfreq(y.size, dt), amp


def run_moving_load(model: TrackModel, speed: float, force=(0.0, -100e3), duration: float | None = None,
                    dt: float = 1e-4, rail: int = 0, y_offset: float = 0.0, x0: float = 0.0,
                    start: str = "static", damped: bool = True, with_energy: bool = False) -> MovingLoadResult:
    """Move a constant railhead force F = (F_y, F_z) (N) at ``speed`` (m/s) from x0 along ``rail``.

    ``start``: 'static' starts from the static deflection under the load at x0 (no transient from a
    sudden load); 'rest' starts from rest with the full load applied at t = 0.
    ``duration`` defaults to the time to cross one bay.
    """
    check_range("speed", speed, 0.0, 200.0, unit="m/s")
    _check_rail(rail)
    if start not in ("static", "rest"):
        raise InputError(f"start = {start!r}: use 'static' or 'rest'")
    duration = model.spacing / max(speed, 1e-9) if duration is None else duration
    check_range("duration", duration, 0.0, 100.0, low_open=True, unit="s")
    n_steps = int(round(duration / dt))
    if n_steps < 1 or n_steps > 5_000_000:
        raise InputError(f"duration / dt = {n_steps} steps is outside the valid range [1, 5000000]")
    F = np.asarray(force, dtype=float)
    st = NewmarkStepper(model, dt, damped)
    arr = st.arrays
    if start == "static":
        q = np.linalg.solve(arr.K, model.generalised_force(rail, x0, F, y_offset))
    else:
        q = np.zeros(model.n_dof)
    Q0 = model.generalised_force(rail, x0, F, y_offset)
    st.set_state(q, np.zeros(model.n_dof), Q0)
    nt = n_steps + 1
    u, v = np.zeros((nt, 2)), np.zeros((nt, 2))
    energy, work, work_c = np.zeros(nt), np.zeros(nt), np.zeros(nt)
    q_, v_, a_ = st.q.copy(), st.v.copy(), st.a.copy()
    load = MovingLoad(int(arr.rail_offsets[rail]), float(x0), float(speed), float(F[0]), float(F[1]),
                      float(y_offset))
    _kernels.moving_load_loop(st.S, arr.C, arr.K, arr.rail, load, float(dt), bool(with_energy), q_, v_, a_,
                              u, v, energy, work, work_c)
    u += (model.residual_flexibility(y_offset, y_offset) @ F)[None, :]
    t = np.arange(nt) * dt
    return MovingLoadResult(t, x0 + speed * t, u, v, energy, work, work_c, float(speed), tuple(F),
                            {"rail": rail, "y_offset_m": y_offset, "dt_s": dt, "damped": damped,
                             "start": start, "n_bays": model.n_bays})


def quasi_static_deflection(model: TrackModel, x, force=(0.0, -100e3), rail: int = 0,
                            y_offset: float = 0.0) -> np.ndarray:
    """Static railhead deflection (u_y, u_z) under a load F standing at each x: (len(x), 2)."""
    K, _ = model.matrices
    lu = scipy.linalg.lu_factor(K)
    F = np.asarray(force, dtype=float)
    rows = model.head_rows_local(np.atleast_1d(x), y_offset)               # (nx, 2, n_rail)
    blk = model.rail_block(rail)
    out = []
    for R in rows:
        Q = np.zeros(model.n_dof)
        Q[blk] = R.T @ F
        q = scipy.linalg.lu_solve(lu, Q)
        out.append(R @ q[blk])
    return np.array(out) + (model.residual_flexibility(y_offset, y_offset) @ F)[None, :]
