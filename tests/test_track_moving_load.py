"""Time domain: numba kernels vs slow references, moving constant load checks."""

from __future__ import annotations

import numpy as np
import pytest

from corrcore.track import (
    NewmarkStepper,
    _kernels,
    build_track,
    quasi_static_deflection,
    run_moving_load,
    table1,
    track_arrays,
)
from corrcore.track.parameters import Ballast, RailPad, RailSection, Sleeper, TrackParameters


@pytest.fixture(scope="module")
def model():
    return build_track(table1())


@pytest.fixture(scope="module")
def undamped():
    p = TrackParameters(rail=RailSection(loss_factor=0.0), sleeper=Sleeper(loss_factor=0.0),
                        pad=RailPad(damping_vertical=0.0, damping_lateral=0.0, damping_rotational=0.0),
                        ballast=Ballast(damping_per_rail_seat=0.0, lateral_damping=0.0))
    return build_track(p)


def test_railhead_rows_kernel_matches_model(model):
    # numba kernel vs the numpy rows of TrackModel.railhead_rows (the one statement of the railhead
    # kinematics) and their (u_y, u_z) rows vs TrackModel.head_rows_local; tolerance 1e-13 (round-off)
    arr = track_arrays(model)
    out = np.empty((5, model.n_rail))
    for x, e in [(0.0, 0.0), (0.37, 0.012), (5.99, -0.03)]:
        _kernels.railhead_rows(arr.rail, x, e, out)
        ref = model.railhead_rows(x, e)
        assert np.allclose(out, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        assert np.allclose(ref[1:3], model.head_rows_local([x], e)[0], rtol=0, atol=1e-13)


def test_newmark_kernel_matches_slow_reference(model):
    # one step of the kernel vs the textbook average-acceleration formulas with numpy solves;
    # tolerance 1e-10 relative
    dt = 2e-5
    st = NewmarkStepper(model, dt)
    rng = np.random.default_rng(1)
    n = model.n_dof
    q, v = rng.normal(size=n) * 1e-6, rng.normal(size=n) * 1e-4
    Q1 = rng.normal(size=n)
    st.set_state(q, v, np.zeros(n))
    a = st.a.copy()
    st.step(Q1)
    K, C = model.matrices
    A = K + 2 / dt * C + 4 / dt**2 * np.eye(n)
    q1 = np.linalg.solve(A, Q1 + 4 / dt**2 * q + 4 / dt * v + a + C @ (2 / dt * q + v))
    v1 = 2 / dt * (q1 - q) - v
    assert np.allclose(st.q, q1, rtol=1e-10, atol=1e-10 * np.abs(q1).max())
    assert np.allclose(st.v, v1, rtol=1e-10, atol=1e-10 * np.abs(v1).max())


def test_stepper_and_moving_load_loop_agree(model):
    # the Python-level stepper (what a coupled integrator would call) and the whole-loop kernel
    # give the same deflection under a moving load; tolerance 1e-12 relative
    V, dt, F = 20.0, 1e-4, np.array([0.0, -1e5])
    res = run_moving_load(model, V, F, duration=50 * dt, dt=dt, start="rest")
    st = NewmarkStepper(model, dt)
    st.set_state(np.zeros(model.n_dof), np.zeros(model.n_dof), model.generalised_force(0, 0.0, F))
    for i in range(1, 51):
        st.step(model.generalised_force(0, V * dt * i, F))
    u = model.rail_displacement(st.q, 0, V * dt * 50, force=F)
    assert np.allclose(u, res.u[-1], rtol=1e-12, atol=1e-18)


def test_low_speed_gives_quasi_static_deflection(model):
    # 2 m/s: the sleeper-passing frequency 3.3 Hz is far below the full-track resonance (112 Hz),
    # dynamic amplification (3.3/112)^2 ~ 1e-3; deflection under the load within 0.3 % of the
    # static solution at every position over one bay (measured 0.013 %)
    F = (0.0, -100e3)
    res = run_moving_load(model, 2.0, F, duration=0.3, dt=5e-4)
    xs = res.x[::25]
    qs = quasi_static_deflection(model, xs, F)
    assert np.max(np.abs(res.u[::25, 1] - qs[:, 1])) < 3e-3 * np.max(np.abs(qs[:, 1]))
    # the static deflection itself varies along the bay: above the sleeper less than at midspan
    assert abs(qs[0, 1]) < abs(qs[np.argmin(np.abs(xs - 0.3)), 1])


def test_sleeper_passing_frequency_in_response(model):
    # 30 m/s over 0.6 m bays: parametric excitation at V/d = 50 Hz. After 0.04 s (transient decayed,
    # full-track mode zeta ~ 0.7) the strongest non-DC line of the deflection spectrum is at 50 Hz
    # within one bin (1 / 0.2 s = 5 Hz)
    V = 30.0
    res = run_moving_load(model, V, (0.0, -100e3), duration=0.24, dt=1e-4)
    f, amp = res.spectrum(1, t_from=0.04)
    k = 1 + np.argmax(amp[1:])
    assert abs(f[k] - V / 0.6) <= f[1] - f[0]


def test_undamped_energy_balance(undamped):
    # no damping anywhere: the energy stored equals the work of the moving force. Discrete work
    # (trapezoid on dq, exact for the average-acceleration rule): 1e-9 relative; continuous work
    # int F . du/dt dt at the material point: 1e-3 relative (O(dt^2), measured 2e-5)
    res = run_moving_load(undamped, 30.0, (0.0, -100e3), duration=0.05, dt=1e-4, start="rest",
                          damped=False, with_energy=True)
    stored = res.energy - res.energy[0]
    assert np.allclose(stored, res.work, rtol=0, atol=1e-9 * np.abs(stored).max())
    assert abs(res.work_continuous[-1] / stored[-1] - 1) < 1e-3
    assert stored[-1] > 0


def test_lateral_load_moves_head_laterally_and_twists(model):
    # a lateral force at the head excites lateral bending and torsion; the vertical response at the
    # centre line stays small (coupling only through the sleeper roll), static check
    q, u = model.static_deflection(0, 0.3, (10e3, 0.0))
    assert u[0] > 0 and abs(u[1]) < 0.1 * abs(u[0])
    # an offset vertical load adds the torque e F_z: the lateral head response is linear and odd in
    # the offset e (superposition, exact to round-off: tolerance 1e-9 relative) and non-zero
    _, u0 = model.static_deflection(0, 0.3, (0.0, -100e3), y_offset=0.0)
    _, up = model.static_deflection(0, 0.3, (0.0, -100e3), y_offset=0.02)
    _, um = model.static_deflection(0, 0.3, (0.0, -100e3), y_offset=-0.02)
    assert abs((up[0] - u0[0]) + (um[0] - u0[0])) < 1e-9 * abs(up[0] - u0[0])
    assert abs(up[0] - u0[0]) > 1e-3 * abs(u0[1])


def test_bad_inputs(model):
    from corrcore.errors import InputError
    with pytest.raises(InputError, match="speed"):
        run_moving_load(model, -1.0)
    with pytest.raises(InputError, match="rail"):
        run_moving_load(model, 10.0, rail=2)
    with pytest.raises(InputError, match="dt"):
        NewmarkStepper(model, 0.0)


def test_point_forces_and_head_state(model):
    # Q of two contact forces is the sum of R^T F; the head velocity is R q' (exact, 1e-14)
    pts = [(0, 1.234, 0.01, (2e3, -9e4)), (1, 1.234, -0.005, (-1e3, -1.1e5))]
    Q = model.point_forces(pts)
    ref = sum(model.generalised_force(r, x, F, e) for r, x, e, F in pts)
    assert np.allclose(Q, ref, rtol=0, atol=1e-14 * np.abs(ref).max())
    qd = np.random.default_rng(0).normal(size=model.n_dof)
    v = model.rail_velocity(qd, 1, 2.0, 0.01)
    assert np.allclose(v, model.head_rows(1, 2.0, 0.01) @ qd, rtol=1e-14)
    # twist rows: the head lateral row is v - h phi, so lateral(e) - lateral row without torsion
    tw = model.twist_rows_local([2.0])[0]
    lat = model.head_rows_local([2.0])[0][0]
    h = model.rail.section.head_above_shear_centre
    sl = model.rail.slices[2]
    assert np.allclose(lat[sl], -h * tw[sl], rtol=1e-14)


def test_batched_small_solver_kernel():
    # numba Gaussian elimination vs numpy.linalg.solve on random complex systems (including a
    # zero leading pivot, which needs the row exchange); tolerance 1e-12 relative
    rng = np.random.default_rng(3)
    A = rng.normal(size=(50, 6, 6)) + 1j * rng.normal(size=(50, 6, 6))
    A[0, 0, 0] = 0.0
    B = rng.normal(size=(50, 6, 2)) + 1j * rng.normal(size=(50, 6, 2))
    X = np.empty_like(B)
    _kernels.solve_batched(A, B, X)
    assert np.allclose(X, np.linalg.solve(A, B), rtol=1e-12, atol=1e-12)
