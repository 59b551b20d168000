"""Time integration of the coupled system: explicit central differences (leapfrog) in numba.

Choice (measured; tests/test_simulation_integrator.py, benchmarks/bench_simulation.py): the track has
582 coordinates (rail modes to 6 kHz + 11 flexible sleepers); its stiffness and damping are
block-diagonal (rail modes, sleepers) plus the railpad coupling B^T k B (66 pad rows), the first in
CSR and the pads through the ring's structure (a DFT over the seats), so the track part of an
explicit step costs ~10 us, against ~440 us for an implicit Newmark step with a dense inverse.
The scheme (see corrcore.simulation._kernels):

    v_n* = v_{n-1/2} + dt/2 a_{n-1};  a_n = f(t_n, q_n, v_n*, F_n)
    v_{n+1/2} = v_{n-1/2} + dt a_n;  q_{n+1} = q_n + dt v_{n+1/2}

with the creep velocities at v_{n-1/2} + dt/2 a_n (the mean of the half-step velocities), implicit
in the creep forces F_n (Newton on FASTSIM started from the Jacobian model of the last two steps,
1.0 - 1.4 calls per wheel and step; a bracketed solve where Newton does not converge, at impacts).
Second order; stable for dt < 2 / omega_max (omega_max of the track 2 pi x 6 kHz: dt < 5.3e-5 s;
the Hertz spring in series with the rail's residual flexibility stays below that), whatever the
creep damping (G a b C22 / V ~ 2e5 N s/m on the railhead's light torsion modes, more at low speed).
Default dt = 2e-5 s, adjusted so that one passage is a whole number of steps: against 5e-6 s the
paper cases' forces change by < 0.3 %, their wear per passage by < 0.4 % and its 1x component by
< 1 % (docs/simulation.md, "Integrator and its convergence").

Start-up: the run starts from the static equilibrium (:func:`corrcore.simulation.coupled.static_equilibrium`)
at x = 0 with zero velocities; ``params.lead_in`` cyclic lengths (default: :func:`lead_in_cycles`,
3 / (zeta omega) at the excitation frequency, 8 rings for simulation 1) are run and discarded before
the recorded passage(s). Successive simulations of the evolution loop continue from the previous state.
"""

from __future__ import annotations

import math

import numpy as np

from corrcore.contact._kernels import I_CFORCE
from corrcore.simulation import _kernels as KN
from corrcore.simulation.arrays import MEM_N, N_MEMORY, Railhead, RunState, Stepping, WearMesh, fastsim_fields
from corrcore.simulation.coupled import CoupledSystem, StaticState, assemble, static_equilibrium
from corrcore.units import KMH

NO_WEAR = WearMesh(np.zeros((2, 2, 2)), 1.0, 0.0, 1.0, 0.0, False)


class Stepper:
    """The state of a coupled run and the calls of the numba time loop.

    Starts from ``start`` (a StaticState; default: :func:`static_equilibrium` at x = 0, kept as
    ``static``) at rest; :meth:`set_state` starts it from any other state. ``state`` (a RunState)
    and ``step_index`` are the whole state of the run, with the profile and the suspension frame
    position ``u_ref``."""

    def __init__(self, system: CoupledSystem, profile, start: StaticState | None = None):
        self.system = system
        p = system.params
        self.steps_per_passage = max(int(math.ceil(system.length / (p.speed * p.dt))), 1)
        self.dt = system.length / (p.speed * self.steps_per_passage)
        self.stepping = Stepping(float(self.dt), float(p.speed))
        self.fields = fastsim_fields(system.contact.grid)
        self.contact = system.contact_constants()
        self.set_profile(profile)
        self.static = static_equilibrium(system, profile) if start is None else start
        self.set_state(self.static.qw, self.static.qt, u_ref=self.static.u_ref,
                       normal_force=self.static.normal_force)

    def set_state(self, qw, qt, vw=None, vt=None, aw=None, at=None, u_ref=None, normal_force=None,
                  contact_memory=None, step_index: int = 0) -> None:
        """Start the run from this state (copied): displacements qw, qt; velocities v_{n-1/2} and
        accelerations a_{n-1} (zero if not given); the suspension frame u_ref (2, 3), m (default: the
        one in use); the contact memory of the implicit creep (2, N_MEMORY), or only its normal forces
        ``normal_force`` (2,) (Newton start); the step index (x_c = V dt step_index)."""
        s = self.system
        nw, nt = s.n_wheelset, s.n_track

        def vector(x, n):
            return np.zeros(n) if x is None else np.array(x, float).reshape(n)
        memory = np.zeros((2, N_MEMORY))
        if contact_memory is not None:
            memory[...] = contact_memory
        elif normal_force is not None:
            memory[:, MEM_N] = normal_force
        self.state = RunState(vector(qw, nw), vector(vw, nw), vector(aw, nw), vector(qt, nt), vector(vt, nt),
                              vector(at, nt), memory)
        if u_ref is not None:
            self.u_ref = np.array(u_ref, float).reshape(2, 3)
        self.wheelset = s.wheelset_arrays(self.u_ref, self.dt)
        self.step_index = int(step_index)

    def set_profile(self, profile) -> None:
        self.profile = profile
        self.railhead = Railhead(np.ascontiguousarray(profile.height, float), float(self.system.length))

    def run(self, n_steps: int, record_every: int = 1, wear: WearMesh | None = None):
        """Advance n_steps; returns (record (n_rec, 2, N_REC), deposited volume, lost volume).
        With ``wear`` (a WearMesh) the Archard wear is added to wear.depth."""
        s = self.system
        n_rec = -(-n_steps // record_every)
        rec = np.zeros((max(n_rec, 1), 2, KN.N_REC))
        vol, lost = KN.run_steps(int(n_steps), self.step_index, self.stepping, self.wheelset, s.track_matrices,
                                 s.rail, self.contact, self.railhead, self.fields, wear or NO_WEAR, self.state,
                                 int(record_every), rec)
        self.step_index += int(n_steps)
        return rec[:n_rec], vol, lost

    def energy(self) -> dict:
        """Mechanical energy parts (J) at the current step (velocities v_{n-1/2} + dt/2 a_{n-1})."""
        s = self.system
        st = self.state
        vw = st.vw + 0.5 * self.dt * st.aw
        vt = st.vt + 0.5 * self.dt * st.at
        kin = 0.5 * vw @ s.M @ vw + 0.5 * vt @ vt
        Kw_sym = 0.5 * (s.Kw + s.Kw.T)
        strain = (0.5 * st.qw @ Kw_sym @ st.qw - s.constant_force(self.u_ref) @ st.qw
                  + 0.5 * st.qt @ s.K_track @ st.qt)
        x_c = s.params.speed * self.dt * self.step_index
        c_force = s.consts[I_CFORCE]
        contact = 0.0
        for c, fr in enumerate(s.frames):
            R = s.rail_rows(x_c, c)
            blk = slice(s.rail_off[c], s.rail_off[c] + s.n_rail)
            ur = R[:3] @ st.qt[blk]
            uw = s.Pw[c] @ st.qw
            z = self.profile.at(c, x_c)
            dgeo = fr.ny * (ur[1] - uw[1]) + fr.nz * (ur[2] - uw[2]) + fr.nz * z
            N, deff = KN.normal_force_series(dgeo, c_force, s.res_nn[c], st.contact_memory[c, MEM_N])
            contact += 0.4 * c_force * max(deff, 0.0) ** 2.5 + 0.5 * s.res_nn[c] * N**2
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
"""Most time steps of one simulate() or evolve() call (lead-in + recorded passages): about 4 min at
the measured ~45 us per step. The paper cases at dt = 2e-5 s: 7.5e4 (lead-in and one passage),
9e5 (100-simulation evolution)."""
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
                         f"{per_passage:.3g} steps at speed {params.speed / KMH:g} km/h, dt {params.dt:g} s), more "
                         f"than the limit of {MAX_STEPS:.3g} (about 4 min): raise the speed or dt, or shorten the "
                         "ring, the lead-in or the run")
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
