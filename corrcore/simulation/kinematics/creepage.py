"""Creepages of a wheel on a rail from the Eulerian wheelset and the modal track.

Axes: x along the track (direction of travel), y lateral, z up; rail 0 at y = +a, rail 1 at y = -a.
The wheel spins with Omega = V / r0 about +y (spin increases phi; the bottom point phi = pi moves
towards -x, which cancels V: rolling without slip).

Contact frame (conical tread of conicity gamma on a crowned rail): the normal from the rail into
the wheel is n = (0, n_y, n_z) = (0, -+gamma, 1) / sqrt(1 + gamma^2) (- for rail 0, + for rail 1: the
tread radius grows towards the flange, i.e. towards the track centre), t1 = e_x, t2 = (0, n_z, -n_y).
The contact point on the rail crown (radius R) is where the crown's normal equals n: lateral
offset e = R n_y / n_z from the rail centre line; on the wheel at y = +-a + e.

Wheel material velocity at the fixed spatial contact point v_c (Eulerian, paper eqs. 13-39):
    v_w = V e_x + Omega J v_c + Phi(v_c) q' + Omega Phi_phi(v_c) q,    V e_x + Omega J v_c = 0 at r = r0,
Phi_phi = dPhi/dphi at fixed Cartesian components (the convective term; for the 'nonrotating'
model it is kept for the rigid-body modes only: rolling kinematics, e.g. yaw -> lateral creepage).
That is the velocity of the material point LABELLED v_c. The contact is at the lowest point of the
deformed tread, whose label is shifted along the rim by dphi = -(Phi_phi q)_z / r0 (dz/dphi = 0
there); the rigid rotation velocity of the shifted label adds Omega r0 dphi e_z = -Omega (Phi_phi q)_z e_z,
which cancels the vertical component of the convective term (e.g. a rigid extra rotation angle about
the axle, which leaves the lowest point in place, then gives no vertical velocity, as it must). So the
convective term acts on the longitudinal and lateral components only (the coupled assembly zeroes
its z row); without this a steady spin correction would give a growing vertical velocity.
Wheel angular velocity there: Omega e_y + Theta(v_c) q', Theta = (1/2) curl Phi (rows theta_y, theta_z).

Rail (modal track): the railhead point (x_c, e) moves with R(x_c, e) q_t, R the five rows
(u_x, u_y, u_z, theta_y, theta_z) of :func:`corrcore.track.rail.railhead_rows` (the track's railhead
kinematics: Timoshenko section rotations for u_x, theta_y, theta_z; lateral bending and torsion for
u_y, u_z), material velocity R(x_c, e) q_t'.

Creepages of the wheel relative to the rail (Kalker; corrcore.contact conventions), with the
relative lateral displacement dy = u_w,y - u_r,y moving the contact across the cone (rolling radius
r0 - (n_y / n_z) dy):
    xi  = (dv . e_x) / V + Omega (n_y / n_z) dy / V
    eta = (dv . t2) / V
    phi = (Omega n_y + n . (omega_w - omega_r)) / V            (1/m; kinematic part -+gamma/r0)
Penetration (m, > 0 in contact): delta = n . (u_r - u_w) + n_z (z_rail(x_c)) with z_rail the railhead
height (roughness minus wear).
Neglected (second order): the change of the contact geometry with the deformation, the convective
term of the wheel's rotation rows, the rail's warping (no u_x from torsion) and the tangential part
of the rail's residual flexibility (only the normal part n.R.n is in series with Hertz).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ContactFrame:
    """Unit normal n = (0, ny, nz), lateral tangent t2 = (0, nz, -ny), rail offset e (m) of one contact."""

    ny: float
    nz: float
    e: float
    y_wheel: float


def contact_frame(rail: int, conicity: float, rail_crown_radius: float, half_gauge: float) -> ContactFrame:
    s = np.sqrt(1.0 + conicity**2)
    ny = (-conicity if rail == 0 else conicity) / s
    nz = 1.0 / s
    e = rail_crown_radius * ny / nz
    y_rail = half_gauge if rail == 0 else -half_gauge
    return ContactFrame(float(ny), float(nz), float(e), float(y_rail + e))


@dataclass(frozen=True)
class WheelRows:
    """Rows over the wheelset coordinates at one contact point (3 x N, 3 x N, 2 x N)."""

    P: np.ndarray          # Phi(v_c): displacement (x, y, z)
    P_phi: np.ndarray      # dPhi/dphi at fixed Cartesian components (convective term, times Omega)
    Theta: np.ndarray      # (theta_y, theta_z) = rotation about y and z (1/2 curl)


def wheel_rows(model, r0: float, y: float, coordinate_mask=None, h: float = 1e-4) -> WheelRows:
    """Wheel rows at the spatial point (r0, y, phi = pi) from ``model.Phi`` (finite differences).

    x = r sin phi, z = r cos phi: at phi = pi, d/dx = -(1/r) d/dphi and d/dz = -d/dr (one-sided
    second-order difference inwards, r0 being the tread surface). ``coordinate_mask`` selects columns.
    """
    def Phi(r, yy, ph):
        return model.Phi(np.array([r]), np.array([yy]), ph)[0]

    P = Phi(r0, y, np.pi)
    P_phi = (Phi(r0, y, np.pi + h) - Phi(r0, y, np.pi - h)) / (2 * h)
    dy = (Phi(r0, y + h, np.pi) - Phi(r0, y - h, np.pi)) / (2 * h)
    hr = 1e-3 * r0
    dr = (3 * P - 4 * Phi(r0 - hr, y, np.pi) + Phi(r0 - 2 * hr, y, np.pi)) / (2 * hr)
    dx = -P_phi / r0
    dz = -dr
    theta_y = 0.5 * (dz[0] - dx[2])          # (1/2)(du_x/dz - du_z/dx)
    theta_z = 0.5 * (dx[1] - dy[0])          # (1/2)(du_y/dx - du_x/dy)
    Theta = np.vstack([theta_y, theta_z])
    if coordinate_mask is not None:
        m = np.asarray(coordinate_mask, bool)
        P, P_phi, Theta = P[:, m], P_phi[:, m], Theta[:, m]
    return WheelRows(np.ascontiguousarray(P), np.ascontiguousarray(P_phi), np.ascontiguousarray(Theta))


def creepages(frame: ContactFrame, speed: float, spin: float, u_w, v_w, omega_w, u_r, v_r, omega_r):
    """(xi, eta, phi) of the wheel relative to the rail (module docstring). Vectors: u, v (x, y, z)
    perturbation displacement / material velocity (rigid rolling removed), omega (y, z) rotation rates."""
    ny, nz = frame.ny, frame.nz
    dv = np.asarray(v_w) - np.asarray(v_r)
    dy = u_w[1] - u_r[1]
    xi = dv[0] / speed + spin * (ny / nz) * dy / speed
    eta = (nz * dv[1] - ny * dv[2]) / speed
    dw = np.asarray(omega_w) - np.asarray(omega_r)
    phi = (spin * ny + ny * dw[0] + nz * dw[1]) / speed
    return float(xi), float(eta), float(phi)


def penetration(frame: ContactFrame, u_w, u_r, z_rail: float) -> float:
    """Geometric penetration delta = n . (u_r - u_w) + n_z z_rail, m (module docstring)."""
    d = np.asarray(u_r) - np.asarray(u_w)
    return float(frame.ny * d[1] + frame.nz * d[2] + frame.nz * z_rail)
