"""Creepages from the kinematics: rigid-wheelset textbook cases on the Eulerian rows.

Source of the expected values: classic wheelset kinematics (e.g. Knothe & Stichel, "Rail Vehicle
Dynamics", Springer 2017, ch. 4; Iwnicki, "Handbook of Railway Vehicle Dynamics", 2006, ch. 4):
    xi  = (r0 dTheta/dt ...)  longitudinal: rigid spin perturbation -r0 w / V, rolling radius -+gamma dy / r0
    eta = dy/dt / V - psi     (lateral velocity and yaw angle)
    phi = -+sin(gamma) / r0   (spin from the contact angle)
"""

from __future__ import annotations

import numpy as np
import pytest

from corrcore.simulation.kinematics.creepage import contact_frame, creepages, penetration, wheel_rows


@pytest.fixture(scope="module")
def rows(paper_model):
    fr = [contact_frame(c, 0.025, 0.3, 0.75) for c in (0, 1)]
    mask = np.asarray(paper_model.coords.rigid, bool)
    return fr, [wheel_rows(paper_model, 0.5, f.y_wheel, mask) for f in fr], np.asarray(paper_model.coords.name)[mask]


def _col(rows_c, names, name, comp, which=0):
    idx = [i for i, n in enumerate(names) if n == name]
    return idx[which]


def _creep(fr, rw, q, v, V=40.0, spin=80.0):
    u_w = rw.P @ q
    conv = rw.P_phi.copy()
    conv[2] = 0.0                     # as in the coupled assembly (creepage module docstring)
    v_w = rw.P @ v + spin * conv @ q
    om = rw.Theta @ v
    return creepages(fr, V, spin, u_w, v_w, om, np.zeros(3), np.zeros(3), np.zeros(2))


def test_pure_rolling_gives_only_the_conicity_spin(rows):
    """q = 0: xi = eta = 0, phi = -gamma/r0 on rail 0 and +gamma/r0 on rail 1 (gamma = 0.025: 1e-3 relative
    for sin(gamma) vs gamma)."""
    frames, wr, names = rows
    for c, sign in ((0, -1), (1, 1)):
        xi, eta, phi = _creep(frames[c], wr[c], np.zeros(6), np.zeros(6), V=40.0, spin=80.0)
        assert xi == 0.0 and eta == 0.0
        assert phi == pytest.approx(sign * 0.025 / 0.5, rel=1e-3)


def test_yaw_angle_gives_lateral_creepage(rows):
    """A rigid yaw psi (rotation about z) gives eta = -psi on both wheels (1 %), through the convective
    term Omega Phi_phi q of the Eulerian description, with V = Omega r0."""
    frames, wr, names = rows
    yaw_cols = [i for i, n in enumerate(names) if n == "rigid rotation (roll, yaw)"]
    for j in yaw_cols:   # find the yaw one: longitudinal motion of opposite sign at the two wheels
        if abs(wr[0].P[0, j]) > 1e-6:
            break
    psi = 1e-3
    q = np.zeros(6)
    # rotation about z by psi moves the contact point of rail 0 (y = +0.7425) by -psi y along x
    q[j] = -psi * 0.7425 / wr[0].P[0, j]
    for c in (0, 1):
        xi, eta, phi = _creep(frames[c], wr[c], q, np.zeros(6), V=40.0, spin=80.0)
        assert eta == pytest.approx(-psi, rel=0.01)


def test_lateral_velocity_and_radius_difference(rows):
    """Lateral rigid velocity dy/dt: eta = dy/dt / V (1e-3); the lateral offset dy of the wheel on its cone
    gives xi = -gamma dy / r0 on rail 0 and +gamma dy / r0 on rail 1 (1e-3)."""
    frames, wr, names = rows
    j = list(names).index("rigid lateral translation")
    ydot = 0.04
    v = np.zeros(6)
    v[j] = ydot / wr[0].P[1, j]
    q = np.zeros(6)
    dy = 1e-3
    q[j] = dy / wr[0].P[1, j]
    for c, sign in ((0, -1), (1, 1)):
        xi, eta, phi = _creep(frames[c], wr[c], np.zeros(6), v)
        assert eta == pytest.approx(ydot / 40.0 * frames[c].nz, rel=1e-3)
        xi, eta, phi = _creep(frames[c], wr[c], q, np.zeros(6), V=40.0, spin=80.0)
        assert xi == pytest.approx(sign * 0.025 * dy / 0.5, rel=2e-3)


def test_spin_perturbation_gives_longitudinal_creepage(rows):
    """A rigid spin-rate perturbation w about the axle: the bottom point moves by -r0 w along x, so
    xi = -r0 w / V (1e-3) on both wheels (a faster wheel slides backwards on the rail)."""
    frames, wr, names = rows
    j = list(names).index("rigid rotation about the axle")
    w = 0.1
    v = np.zeros(6)
    # rows at the bottom point: P[0, j] = -r0 * (rotation per unit coordinate)
    v[j] = w * (-0.5) / wr[0].P[0, j]
    for c in (0, 1):
        xi, eta, phi = _creep(frames[c], wr[c], np.zeros(6), v)
        assert xi == pytest.approx(-0.5 * w / 40.0, rel=1e-3)


def test_penetration_sign():
    """The wheel moving down by d (or the rail rising by z) increases the penetration by d n_z."""
    fr = contact_frame(0, 0.025, 0.3, 0.75)
    assert penetration(fr, np.array([0, 0, -1e-5]), np.zeros(3), 0.0) == pytest.approx(1e-5 * fr.nz)
    assert penetration(fr, np.zeros(3), np.zeros(3), 2e-5) == pytest.approx(2e-5 * fr.nz)


def test_extra_rotation_angle_gives_no_creepage(rows):
    """A constant extra rigid rotation angle about the axle leaves the rolling unchanged: no creepage
    (the lowest point of the rotated wheel stays in place; creepage module docstring). 1e-12."""
    frames, wr, names = rows
    j = list(names).index("rigid rotation about the axle")
    q = np.zeros(6)
    q[j] = 0.3
    for c in (0, 1):
        xi, eta, phi = _creep(frames[c], wr[c], q, np.zeros(6))
        assert abs(xi) < 1e-12 and abs(eta) < 1e-12
