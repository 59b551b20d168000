"""The time loop: one-DOF oscillator, energy conservation, dt convergence, start-up and wear."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))   # test helpers (_simulation_*.py)

import numpy as np
import pytest
import scipy.linalg

from corrcore.simulation import _kernels as KN


@pytest.mark.parametrize("journal_mass", [0.0, "table2"])
def test_suspension_bounce_matches_exact_solution(small_stepper_factory, paper_model, journal_mass):
    """Rigid wheelset lifted 5 mm off the rails (no load): free oscillation on the primary suspension,
    a damped oscillator per mode. Compared with the exact solution x(t) = expm(A t) x0 of the same
    linear 6-DOF system (scipy.linalg.expm), 1e-5 of the amplitude; its bounce frequency is
    sqrt(2 k_z / m) with m = 1 / Phi_z^2 + 2 m_journal (1e-9; with journal_mass="table2" m is Table 2's
    2700 kg). The run starts from a given state (Stepper start / set_state), nothing else is reset."""
    import dataclasses

    from corrcore.simulation.coupled import StaticState, table2_journal_mass
    from corrcore.simulation.integrator import Stepper
    loaded = small_stepper_factory("rigid", amplitude=0.0, journal_mass=journal_mass)
    s = dataclasses.replace(loaded.system, fw_load=np.zeros_like(loaded.system.fw_load))     # no load
    u_ref = np.zeros((2, 3))
    u_ref[:, 2] = 0.005                                       # the suspension frame 5 mm up
    fw = s.constant_force(u_ref)
    j = int(np.argmax(np.abs(s.Pj[0, 2] + s.Pj[1, 2])))   # vertical rigid translation (symmetric)
    phi_z = s.Pj[0, 2, j]
    qw0 = np.zeros(s.n_wheelset)
    qw0[j] = 0.006 / phi_z
    st = Stepper(s, loaded.profile, start=StaticState(qw0, np.zeros(s.n_track), np.zeros(2), u_ref))
    omega2 = s.Kw[j, j] / s.M[j, j]
    m_j = table2_journal_mass(paper_model) if journal_mass == "table2" else journal_mass
    mass = 1 / phi_z**2 + 2 * m_j
    assert omega2 == pytest.approx(2 * s.params.suspension.stiffness_z / mass, rel=1e-9)
    if journal_mass:
        assert mass == pytest.approx(2700.0, rel=1e-3)
    n = s.n_wheelset
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-s.Minv @ s.Kw, -s.Minv @ s.Dw]])
    q_eq = np.linalg.solve(s.Kw, fw)
    x0 = np.concatenate([qw0 - q_eq, np.zeros(n)])
    # leapfrog stores v_{n-1/2}: start it at v(-dt/2) of the exact solution (second-order start)
    st.set_state(qw0, np.zeros(s.n_track), vw=(scipy.linalg.expm(-A * st.dt / 2) @ x0)[n:], u_ref=u_ref)
    chunk = 2000
    errs = []
    for k in range(1, 6):
        rec, _, _ = st.run(chunk)
        assert np.all(rec[:, :, KN.REC_N] == 0.0)              # never touches the rail
        exact = scipy.linalg.expm(A * st.dt * chunk * k) @ x0
        errs.append(np.abs(st.state.qw - q_eq - exact[:n]).max())
    assert max(errs) < 1e-5 * np.abs(x0).max()


def test_energy_conserved_without_damping_and_friction(small_stepper_factory):
    """Undamped wheelset, suspension and track, frictionless contact (mu = 0), contact point almost still
    (V = 1 mm/s), dt = 2.5e-6 s: after a kick of the wheelset the mechanical energy (kinetic + strain - load work +
    Hertz and residual-flexibility potentials) stays within 1e-3 of the kick energy over 5000 steps
    (leapfrog: bounded O(dt^2) energy error, no drift)."""
    st = small_stepper_factory("nonrotating", amplitude=0.0, damped=False, friction=0.0, speed=1e-3, dt=2.5e-6)
    s = st.system
    j = int(np.argmax(np.abs(s.Pj[0, 2] + s.Pj[1, 2])))
    e0 = st.energy()["total"]
    kick = 0.05 / s.Pj[0, 2, j]
    vw = st.state.vw.copy()
    vw[j] += kick
    st.set_state(st.state.qw, st.state.qt, vw=vw, contact_memory=st.state.contact_memory)
    e_kick = 0.5 * kick**2 * s.M[j, j]
    e1 = st.energy()["total"]
    assert e1 - e0 == pytest.approx(e_kick, rel=1e-3)
    worst = 0.0
    for _ in range(10):
        rec, _, _ = st.run(500)
        worst = max(worst, abs(st.energy()["total"] - e1))
    assert rec[:, :, KN.REC_N].min() > 0.0
    assert worst < 1e-3 * e_kick


def _passage(factory, dt):
    from corrcore.simulation.wear_passage import simulate
    st = factory("rotating", dt=dt, lead_in=1.0)
    return simulate(st.system.params, st.profile, stepper=st)


def test_dt_convergence(small_stepper_factory):
    """The default dt (2e-5 s) against a quarter of it (5e-6 s) changes the peak contact forces by
    < 1 % and the wear per passage by < 2 % (docs/simulation.md, convergence), on the short rough
    case (2 bays, 0.1 m, 100 um, 142 km/h)."""
    from corrcore.simulation.parameters import SimulationParameters
    a = _passage(small_stepper_factory, SimulationParameters().dt)
    b = _passage(small_stepper_factory, 5e-6)
    for w in (0, 1):
        for f in (a.normal_force, a.longitudinal_force, a.lateral_force):
            name = f.__name__
            pa = np.abs(getattr(a, name)(w)).max()
            pb = np.abs(getattr(b, name)(w)).max()
            assert pa == pytest.approx(pb, rel=0.01), name
        assert a.wear_along(w).sum() == pytest.approx(b.wear_along(w).sum(), rel=0.02)
        assert a.wear_along(w).max() == pytest.approx(b.wear_along(w).max(), rel=0.02)


def test_wear_volume_matches_archard_integral(small_stepper_factory):
    """The volume under the wear mesh equals the deposited Archard volume (conservation of the
    contact module's mapping, 1e-9) and nothing falls off the mesh across the railhead."""
    from corrcore.simulation.wear_passage import simulate
    st = small_stepper_factory("rigid", lead_in=0.2)
    r = simulate(st.system.params, st.profile, stepper=st)
    hx = r.wear_x[1] - r.wear_x[0]
    hy = r.wear_y[1] - r.wear_y[0]
    wy = np.ones(r.wear_y.size)
    wy[[0, -1]] = 0.5
    vol = (r.wear_depth * wy[None, None, :]).sum() * hx * hy
    assert vol == pytest.approx(r.info["worn_volume_m3"], rel=1e-9)
    assert r.info["volume_off_mesh_m3"] == 0.0
    assert r.wear_depth.min() >= 0.0


def test_creep_power_is_dissipative_and_result_round_trips(small_stepper_factory, tmp_path):
    """Power balance of the contact: the creep forces (on the wheel, opposing creepage) dissipate,
    Fx xi + Fy eta + Mz phi <= 0 at every step (Kalker; FASTSIM's friction work), on a rough rail;
    and SimulationResult.save / load round-trip exactly."""
    from corrcore.simulation.wear_passage import SimulationResult, simulate
    st = small_stepper_factory("rotating", lead_in=0.5)
    r = simulate(st.system.params, st.profile, stepper=st)
    rec = r.record
    power = (rec[:, :, KN.REC_FX] * rec[:, :, KN.REC_XI] + rec[:, :, KN.REC_FY] * rec[:, :, KN.REC_ETA]
             + rec[:, :, KN.REC_MZ] * rec[:, :, KN.REC_PHI])
    scale = np.abs(rec[:, :, KN.REC_FX] * rec[:, :, KN.REC_XI]).max()
    assert power.max() <= 1e-9 * scale
    assert power.min() < 0
    path = tmp_path / "r.npz"
    r.save(path)
    back = SimulationResult.load(path)
    np.testing.assert_array_equal(back.record, r.record)
    np.testing.assert_array_equal(back.wear_depth, r.wear_depth)
    assert back.params == r.params and back.to_dict() == r.to_dict()
