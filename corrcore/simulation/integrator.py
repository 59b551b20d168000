"""Time integration of the coupled system: explicit central differences (leapfrog) in numba.

Choice (measured; tests/test_simulation_integrator.py, benchmarks/bench_simulation.py): the track has
582 coordinates (rail modes to 6 kHz + 11 flexible sleepers); its stiffness and damping are
block-diagonal (rail modes, sleepers) plus the railpad coupling B^T k B (66 rows of B), all kept in
CSR, so the track part of an explicit step costs O(non-zeros), ~20 us, against ~440 us for an implicit Newmark step
with a dense inverse. The scheme (see corrcore.simulation._kernels):

    v_n* = v_{n-1/2} + dt/2 a_{n-1};  a_n = f(t_n, q_n, v_n*);  v_{n+1/2} = v_{n-1/2} + dt a_n;  q_{n+1} = q_n + dt v_{n+1/2}

second order; stable for dt < 2 / omega_max (omega_max of the track 2 pi x 6 kHz: dt < 5.3e-5 s; the
Hertz spring in series with the rail's residual flexibility stays below that). Only the creep forces
are stiff: their damping G a b C22 / V ~ 2e5 N s/m on the railhead's light torsion modes exceeds 2 / dt,
so they are implicit in the contact-point velocity (trapezoidal, Newton with a Broyden Jacobian,
2.0 FASTSIM calls per wheel and step on average). Default dt = 1e-5 s, adjusted so that one passage
is a whole number of steps. Measured on simulation 1 (rotating): halving dt changes the peak forces by
< 0.03 % and the wear per passage by < 0.05 %.

Start-up: the run starts from the static equilibrium (:func:`corrcore.simulation.coupled.static_equilibrium`)
at x = 0 with zero velocities; ``params.lead_in`` cyclic lengths (default: :func:`lead_in_cycles`,
3 / (zeta omega) at the excitation frequency, 8 rings for simulation 1) are run and discarded before
the recorded passage(s). Successive simulations of the evolution loop continue from the previous state.
"""

from __future__ import annotations

import math

import numpy as np

from corrcore.simulation import _kernels as KN
from corrcore.simulation.coupled import CoupledSystem, assemble, static_equilibrium


class Stepper:
    """The state of a coupled run and the calls of the numba time loop."""

    def __init__(self, system: CoupledSystem, profile):
        self.system = system
        self.profile = profile
        p = system.params
        self.steps_per_passage = max(int(math.ceil(system.length / (p.speed * p.dt))), 1)
        self.dt = system.length / (p.speed * self.steps_per_passage)
        nx, ny = system.contact.grid
        self.fields = [np.zeros((2, ny, nx)) for _ in range(8)]
        qw, qt, N = static_equilibrium(system, profile)
        self.static = (qw.copy(), qt.copy(), N.copy())
        self.qw, self.qt = qw, qt
        self.vw, self.vt = np.zeros_like(qw), np.zeros_like(qt)
        self.aw, self.at = np.zeros_like(qw), np.zeros_like(qt)
        self.n_prev = np.zeros((2, KN.N_PREV))
        self.n_prev[:, 0] = N
        self.step_index = 0
        self.fw = system.Minv @ system.fw
        self.loop = system.loop_matrices
        self.height = np.ascontiguousarray(profile.height)

    def set_profile(self, profile) -> None:
        self.profile = profile
        self.height = np.ascontiguousarray(profile.height)

    def run(self, n_steps: int, record_every: int = 1, depth=None, wear_mesh=None):
        """Advance n_steps; returns (record (n_rec, 2, N_REC), deposited volume, lost volume)."""
        s = self.system
        n_rec = -(-n_steps // record_every)
        rec = np.zeros((max(n_rec, 1), 2, KN.N_REC))
        record_wear = depth is not None
        if depth is None:
            depth = np.zeros((2, 2, 2))
            hx, y0, hy = 1.0, 0.0, 1.0
        else:
            hx, y0, hy = wear_mesh
        r = s.rail
        vol, lost = KN.run_steps(int(n_steps), self.step_index, self.dt, s.params.speed, s.spin, 0.0,
                                 self.loop[0], self.loop[1], self.fw, s.Pw, s.Pphi, s.Th, self.loop[2], self.loop[3],
                                 *s.k_csr, *s.c_csr, *s.b_csr, s.kp, s.cp,
                                 r.k, r.family, r.amplitude, r.rotation, r.motion, r.h_head, r.h_c,
                                 s.rail_off, s.n_rail,
                                 np.array([f.ny for f in s.frames]), np.array([f.nz for f in s.frames]),
                                 np.array([f.e for f in s.frames]), s.res_nn, s.consts, self.height, s.length,
                                 *self.fields, record_wear, depth, hx, y0, hy, s.params.k_over_h,
                                 self.qw, self.vw, self.aw, self.qt, self.vt, self.at, self.n_prev,
                                 int(record_every), rec)
        self.step_index += int(n_steps)
        return rec[:n_rec], vol, lost

    def energy(self, profile_height_at=None) -> dict:
        """Mechanical energy parts (J) at the current step (velocities v_{n-1/2} + dt/2 a_{n-1})."""
        s = self.system
        vw = self.vw + 0.5 * self.dt * self.aw
        vt = self.vt + 0.5 * self.dt * self.at
        kin = 0.5 * vw @ s.M @ vw + 0.5 * vt @ vt
        Kw_sym = 0.5 * (s.Kw + s.Kw.T)
        strain = 0.5 * self.qw @ Kw_sym @ self.qw - s.fw @ self.qw + 0.5 * self.qt @ s.K_track @ self.qt
        x_c = s.params.speed * self.dt * self.step_index
        contact = 0.0
        for c, fr in enumerate(s.frames):
            R = s.rail_rows(x_c, c)
            blk = slice(s.rail_off[c], s.rail_off[c] + s.n_rail)
            ur = R[:3] @ self.qt[blk]
            uw = s.Pw[c] @ self.qw
            z = self.profile.at(c, x_c)
            dgeo = fr.ny * (ur[1] - uw[1]) + fr.nz * (ur[2] - uw[2]) + fr.nz * z
            N, deff = KN.normal_force_series(dgeo, s.consts[0], s.res_nn[c], self.n_prev[c, 0])
            contact += 0.4 * s.consts[0] * max(deff, 0.0) ** 2.5 + 0.5 * s.res_nn[c] * N**2
        return {"kinetic": float(kin), "strain": float(strain), "contact": float(contact),
                "total": float(kin + strain + contact)}


def lead_in_cycles(params, profile, length: float) -> float:
    """Start-up length, in cyclic lengths, for ``params.lead_in = None``: the time 3 / (zeta omega)
    in which a free mode of damping ratio zeta (the wheelset's modal damping) at the roughness
    excitation frequency omega = V k decays to e^-3 = 5 % of its amplitude, k the wavenumber of the
    profile's largest harmonic. At least 1 ring; at most MAX_LEAD_IN rings (zeta = 0, or a flat rail:
    the ring length itself sets nothing, so 1). Simulation 1 at zeta = 0.1 %: 8 rings (1.33 s).

    The coupled modes are damped further by creep and the track (about 0.6 % for B-F even with an
    undamped wheelset), so this bound is on the safe side: docs/simulation.md, "Lead-in", measures
    the wear of the recorded passage against the lead-in."""
    from corrcore.simulation.parameters import MAX_LEAD_IN
    if params.lead_in is not None:
        return float(params.lead_in)
    h = np.asarray(profile.height, float)
    spec = np.abs(np.fft.rfft(h - h.mean(axis=1, keepdims=True), axis=1)).max(axis=0)
    if spec.size < 2 or spec[1:].max() <= 0.0:
        return 1.0
    m = int(np.argmax(spec[1:])) + 1
    omega = params.speed * 2 * np.pi * m / length
    zeta = params.wheelset_damping_ratio
    if zeta <= 0.0:
        return MAX_LEAD_IN
    rings = 3.0 / (zeta * omega) / (length / params.speed)
    return float(min(max(math.ceil(rings), 1), MAX_LEAD_IN))


MAX_STEPS = 5e6
"""Most time steps of one simulate() or evolve() call (lead-in + recorded passages): about 5 min at
the measured ~60 us per step. The paper cases: 1.5e5 (one passage), 1.8e6 (100-simulation evolution)."""
MAX_COUPLED_BAYS = 60
"""Most sleeper bays of the ring in a coupled run: the track's dense matrices grow as the square of
the coordinates (about 53 per bay with rail modes to 6 kHz): 60 bays ~ 3200 coordinates, 3 x 80 MB."""


def check_work(params, profile, passages: int) -> int:
    """Estimate the time steps of a run of ``passages`` recorded passages after the lead-in and refuse,
    before anything is built, a ring or a step count beyond the limits (InputError naming the
    parameters, the estimate and the limit). Returns the estimated number of steps."""
    from corrcore.errors import InputError
    from corrcore.simulation.roughness import sleeper_spacing
    bays = profile.length / sleeper_spacing()
    if bays > MAX_COUPLED_BAYS + 1e-9:
        raise InputError(f"bays = {bays:.0f}: a coupled run on more than {MAX_COUPLED_BAYS} bays "
                         f"({MAX_COUPLED_BAYS * sleeper_spacing():g} m) needs too much memory; use a shorter ring")
    per_passage = profile.length / (params.speed * params.dt)
    lead = lead_in_cycles(params, profile, profile.length)
    steps = (lead + passages) * per_passage
    if steps > MAX_STEPS:
        raise InputError(f"the run needs {steps:.3g} time steps ({lead:g} rings of lead-in + {passages} passages of "
                         f"{per_passage:.3g} steps at speed {params.speed * 3.6:g} km/h, dt {params.dt:g} s), more than "
                         f"the limit of {MAX_STEPS:.3g} (about 5 min): raise the speed or dt, or shorten the ring, "
                         "the lead-in or the run")
    return int(steps)


def check_profile_on_track(profile, length: float) -> None:
    """InputError unless the profile's cyclic length is the track's (no silent stretching)."""
    from corrcore.errors import InputError
    if abs(profile.length - length) > 1e-9 * length:
        raise InputError(f"profile length = {profile.length:g} m is not the cyclic track length {length:g} m: "
                         "make the roughness on the track's ring (n_bays x sleeper spacing)")


def build(params, profile, wheelset_model=None, track=None, damped: bool = True) -> Stepper:
    """A Stepper for ``params`` on ``profile``, models built if not given. Without ``track`` the Table 1
    track is built with the number of bays whose length is the profile's (InputError if none is);
    with one, the profile must have the track's cyclic length."""
    from corrcore.errors import InputError
    from corrcore.track import build_track, table1
    from corrcore.wheelset import load_model

    model = wheelset_model or load_model("paper")
    if track is None:
        spacing = table1().sleeper.spacing
        n_bays = int(round(profile.length / spacing))
        if n_bays < 1 or abs(n_bays * spacing - profile.length) > 1e-9 * profile.length:
            raise InputError(f"profile length = {profile.length:g} m is not a whole number of sleeper bays of "
                             f"{spacing:g} m: make the roughness on n_bays x {spacing:g} m")
        track = build_track(table1(n_bays, rail_max_frequency_hz=params.rail_max_frequency_hz,
                                   friction_coefficient=params.friction))
    check_profile_on_track(profile, float(track.length))
    system = assemble(model, track, params, damped=damped)
    return Stepper(system, profile)
