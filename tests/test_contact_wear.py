"""Archard wear mapped onto the rail mesh: volume conservation and a moving patch against the hand integral."""

import dataclasses
import math

import numpy as np
import pytest

from corrcore.contact import ARCHARD_K_OVER_H, RailWearMesh, archard_rate, fastsim, hertz_law
from corrcore.errors import InputError

LAW = hertz_law()
CONTACT = LAW.contact(1e5)


def element_volumes(result, dt, k_over_h=ARCHARD_K_OVER_H):
    """Worn volume of every element over dt: (k/H) p |V s| dA dt, m^3 (Archard, paper section 7)."""
    return archard_rate(result.pz, result.slip_velocity, k_over_h) * result.area * dt


def test_archard_rate():
    # w' = (k/H) p s: 1 GPa and 0.1 m/s with the paper's k/H = 3.4e-14 m2/N -> 3.4e-6 m/s (exact).
    assert archard_rate(1e9, 0.1) == pytest.approx(3.4e-6, rel=1e-15)
    assert archard_rate(1e9, -0.1, 1e-13) == pytest.approx(1e-5, rel=1e-15)


@pytest.mark.parametrize("periodic", [False, True])
def test_volume_conservation(periodic):
    # Every element's worn volume lands on the mesh (or is counted as lost outside it): the volume
    # under the bilinear depth surface equals the deposited volume, and deposited + lost equals the
    # sum of (k/H) p |v_s| dA dt. Tolerance 1e-12 relative (rounding).
    r = fastsim(CONTACT, 2e-3, 1e-3, 0.2, speed=40.0)
    length = 0.6
    x_nodes = np.arange(300) * (length / 300) if periodic else np.linspace(0.0, length, 301)
    mesh = RailWearMesh(x_nodes, np.linspace(-0.01, 0.012, 45), periodic_length=length if periodic else None)
    rng = np.random.default_rng(4)
    total = 0.0
    for xc, yc in zip(rng.uniform(-0.05, length + 0.05, 40), rng.uniform(-0.012, 0.012, 40)):
        mesh.add_patch(xc, yc, r, 1e-5)
        total += element_volumes(r, 1e-5).sum()
    assert mesh.volume() == pytest.approx(mesh.deposited_volume, rel=1e-12)
    assert mesh.deposited_volume + mesh.lost_volume == pytest.approx(total, rel=1e-12)
    assert mesh.lost_volume > 0          # some patches hang over the lateral edges
    if not periodic:
        assert mesh.lost_volume > 0.05 * total   # and over the rail ends


def test_periodic_wrap():
    # A fully sliding patch centred on the seam x = L of a cyclic rail wears nodes at both ends
    # (within a = 7.5 mm of the seam), nothing is lost.
    r = fastsim(CONTACT, 0.1, speed=40.0)
    length = 0.6
    mesh = RailWearMesh(np.arange(600) * 1e-3, np.linspace(-0.01, 0.01, 41), periodic_length=length)
    mesh.add_patch(length, 0.0, r, 1e-5)
    along = mesh.max_depth_along_rail()
    assert along[:5].min() > 0 and along[-5:].min() > 0 and along[20:-20].max() == 0
    assert mesh.lost_volume == 0.0


def test_moving_constant_slip_patch_against_hand_integral():
    # A patch with the Hertz pressure and a constant slip s0 (dimensionless) rolling at speed V over the
    # rail. Depth at a rail point (X, Y) = int (k/H) p(X - V t, Y) V s0 dt = (k/H) s0 int p dx
    #   = (k/H) s0 p0 (pi/2) a (1 - Y^2/b^2)       (int_{-a'}^{a'} p0 sqrt(1 - Y^2/b^2 - x^2/a^2) dx).
    # Discretisation: FASTSIM elements (96 x 32; the pressure is constant over each element's
    # rectangle) spread on a 0.25 mm mesh; measured deviation 0.25 % for |Y| <= 0.6 b; tolerance 0.5 %.
    s0, speed, dt = 2e-3, 40.0, 2.5e-6           # 0.1 mm of travel per step
    r = fastsim(CONTACT, 1e-3, friction=0.3, speed=speed, grid=(96, 32))
    r = dataclasses.replace(r, sx=np.full_like(r.sx, s0), sy=np.zeros_like(r.sy))
    mesh = RailWearMesh(np.linspace(0.0, 0.1, 401), np.linspace(-0.008, 0.008, 65))
    for step in range(int(round(0.08 / (speed * dt))) + 1):
        mesh.add_patch(0.01 + speed * dt * step, 0.0, r, dt)
    a, b = CONTACT.a, CONTACT.b
    mid = (mesh.x_nodes > 0.03) & (mesh.x_nodes < 0.07)
    inner = np.abs(mesh.y_nodes) <= 0.6 * b
    expected = ARCHARD_K_OVER_H * s0 * CONTACT.p0 * math.pi / 2 * a * (1 - (mesh.y_nodes[inner] / b) ** 2)
    depth = mesh.depth[np.ix_(mid, inner)]
    assert np.allclose(depth, expected[None, :], rtol=5e-3, atol=0)
    # Uniform along the rail between the start and the end of the run (steps of 0.1 mm vs 0.25 mm
    # nodes): relative spread below 1e-3 (measured 4e-5).
    assert np.ptp(depth, axis=0).max() < 1e-3 * depth.max()


def test_wheel_lift_wears_nothing():
    r = fastsim(LAW.contact(0.0), 1e-3, speed=40.0)
    mesh = RailWearMesh(np.linspace(0, 1, 11), np.linspace(-0.01, 0.01, 5))
    assert mesh.add_patch(0.5, 0.0, r, 1e-5) == 0.0 and mesh.depth.max() == 0.0


def test_bad_mesh():
    with pytest.raises(InputError, match="x_nodes"):
        RailWearMesh([0.0, 0.1, 0.3], [0.0, 0.1])
    with pytest.raises(InputError, match="periodic_length"):
        RailWearMesh(np.arange(10) * 0.1, [0.0, 0.1], periodic_length=0.9)
    with pytest.raises(InputError, match="y_nodes"):
        RailWearMesh([0.0, 0.1], [0.0])


def test_kernels_are_callable_from_an_njit_time_loop():
    # The integrator's contract: contact_step and archard_deposit called inside @njit code give the
    # same forces and wear as the Python path (to rounding, 1e-12).
    import numba as nb

    from corrcore.contact import WheelRailContact
    from corrcore.contact._kernels import RailMesh, archard_deposit, contact_step

    @nb.njit
    def loop(n_steps, delta, consts, fields, mesh, speed, dt):
        x, y, area, px, py, pz, sx, sy = fields
        fx_sum = 0.0
        for k in range(n_steps):
            n, a, b, fx, fy, mz = contact_step(delta, 1e-3, 2e-4, 0.05, consts, x, y, area, px, py, pz, sx, sy)
            archard_deposit(mesh, 0.1 + speed * dt * k, 0.0, b, fields, speed, dt)
            fx_sum += fx
        return fx_sum

    model = WheelRailContact()
    delta = model.law.penetration(1e5)
    mesh_a = RailWearMesh(np.arange(600) * 1e-3, np.linspace(-0.01, 0.01, 21), periodic_length=0.6)
    mesh_b = RailWearMesh(np.arange(600) * 1e-3, np.linspace(-0.01, 0.01, 21), periodic_length=0.6)
    rail = RailMesh(mesh_a.depth, mesh_a.x_nodes[0], mesh_a.hx, mesh_a.y_nodes[0], mesh_a.hy, mesh_a.period, 3.4e-14)
    fx_sum = loop(5, delta, model.constants(), model.allocate(), rail, 40.0, 1e-5)
    r = model.evaluate(delta, 1e-3, 2e-4, 0.05, speed=40.0)
    for k in range(5):
        mesh_b.add_patch(0.1 + 40.0 * 1e-5 * k, 0.0, r, 1e-5)
    assert fx_sum == pytest.approx(5 * r.fx, rel=1e-12)
    assert np.allclose(mesh_a.depth, mesh_b.depth, rtol=1e-12, atol=0)
