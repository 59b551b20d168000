"""Numba kernels of the contact subpackage: Hertz law, FASTSIM, Archard wear deposit.

Only float64 arrays and scalars in and out, grouped in the NamedTuples below (numba takes them; a
swapped argument fails by name); FASTSIM allocates nothing, the wear deposit two scratch vectors of
a few entries per call. The Python wrappers in
:mod:`~corrcore.contact.hertz`, :mod:`~corrcore.contact.fastsim` and :mod:`~corrcore.contact.wear`
validate inputs and allocate; a time integrator written with numba can call these directly. Every
kernel releases the GIL (nogil): the contacts of independent runs evaluate in parallel threads.

Conventions (see :mod:`corrcore.contact.fastsim`): x rolling direction (the patch moves towards +x,
the leading edge is x = +a(y)), y lateral, z up; creepages xi, eta (dimensionless) and spin phi (1/m)
of the wheel relative to the rail; tractions and forces act on the wheel, from the rail.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

# Index of each constant in the array passed to contact_step (built by WheelRailContact).
I_CFORCE, I_CA, I_CB, I_CP, I_C11, I_C22, I_C23, I_G, I_MU, I_BOUND = range(10)
N_CONSTANTS = 10


class Patch(NamedTuple):
    """One contact patch at one instant: the Hertz ellipse's semi-axes a (rolling direction) and
    b (lateral), m, its normal force N, and FASTSIM's flexibilities L1, L2, L3, m/Pa (Kalker 1982,
    eq. 8: :func:`flexibilities`)."""

    a: float
    b: float
    normal_force: float
    l1: float
    l2: float
    l3: float


class TractionBound(NamedTuple):
    """The traction bound of FASTSIM, fixed for a run: Coulomb friction mu (dimensionless) and its
    shape, elliptic (Hertz's pressure) if ``elliptic``, else parabolic (Kalker's)."""

    friction: float
    elliptic: bool


class PatchFields(NamedTuple):
    """FASTSIM's element fields of one patch, each (ny, nx), filled at every call (scratch): element
    centres x, y relative to the patch centre (m) and areas (m^2), tractions px, py on the wheel
    (Pa), Hertz pressure pz (Pa), slip sx, sy per unit rolling distance (dimensionless). The names
    of :class:`corrcore.contact.fastsim.FastsimResult`."""

    x: np.ndarray
    y: np.ndarray
    area: np.ndarray
    px: np.ndarray
    py: np.ndarray
    pz: np.ndarray
    sx: np.ndarray
    sy: np.ndarray


class RailMesh(NamedTuple):
    """The regular rail mesh that takes the wear, fixed for a run but for ``depth`` (updated in
    place): depth (nx, ny) worn at the nodes (x0 + i hx, y0 + j hy), m; periodic in x with period
    ``period`` (m) if it is > 0 (then hx = period / nx); Archard's k/H, m^2/N."""

    depth: np.ndarray
    x0: float
    hx: float
    y0: float
    hy: float
    period: float
    k_over_h: float


@nb.njit(cache=True, nogil=True)
def hertz_normal_force(penetration, c_force):
    """N = c_force delta^(3/2) for delta > 0, else 0 (no tension). N."""
    if penetration <= 0.0:
        return 0.0
    return c_force * penetration * math.sqrt(penetration)


@nb.njit(cache=True, nogil=True)
def hertz_stiffness(penetration, c_force):
    """dN/d delta = 3/2 c_force delta^(1/2), N/m (0 without contact): for implicit integrators."""
    if penetration <= 0.0:
        return 0.0
    return 1.5 * c_force * math.sqrt(penetration)


@nb.njit(cache=True, nogil=True)
def hertz_penetration(normal_force, c_force):
    """Inverse law delta = (N / c_force)^(2/3), m; 0 for N <= 0."""
    if normal_force <= 0.0:
        return 0.0
    return (normal_force / c_force) ** (2.0 / 3.0)


@nb.njit(cache=True, nogil=True)
def hertz_semi_axes(normal_force, c_a, c_b):
    """(a, b) = (c_a, c_b) N^(1/3), m; (0, 0) for N <= 0."""
    if normal_force <= 0.0:
        return 0.0, 0.0
    s = normal_force ** (1.0 / 3.0)
    return c_a * s, c_b * s


@nb.njit(cache=True, nogil=True, error_model="numpy")
def fastsim_kernel(patch, xi, eta, phi, bound, fields):
    """Kalker's FASTSIM (VSD 11, 1982) on the ellipse of ``patch`` (a Patch) at the creepages xi, eta
    (dimensionless) and spin phi (1/m) under the TractionBound ``bound``; fills the (ny, nx)
    PatchFields ``fields`` and returns (Fx, Fy, Mz), N and N m.

    Strips at y_j = -b + (j + 1/2) dy, dy = 2b/ny, each cut into nx elements of length
    dx_j = 2 a_j / nx, a_j = a sqrt(1 - y_j^2/b^2). Tractions live at the element centres
    x_i = a_j - (i + 1/2) dx_j and march from the leading edge (p = 0 at x = a_j; first step dx_j/2,
    then dx_j) towards the trailing edge:

        p_trial(x_i) = p(x_{i-1}) - step (xi/L1 - phi y/L3,  eta/L2 + phi (x_i + step/2)/L3)
        p(x_i) = p_trial                    if |p_trial| <= g(x_i)   (adhesion)
               = g p_trial / |p_trial|      otherwise                (slip)

    with the bound g = mu 2N/(pi a b) (1 - x^2/a^2 - y^2/b^2) (Kalker's parabolic pressure) or, if
    bound.elliptic, mu p0 sqrt(1 - x^2/a^2 - y^2/b^2) (Hertz). Slip per unit rolling distance over a
    step: s = L_eff (p - p_trial)/step, L_eff = |c|/|w| (rigid slip c = (xi - phi y, eta + phi x) over
    the traction rate w above, clipped to [min L, max L]); for a single creepage this is Kalker's
    s = c - L dp/dx. A last half step from the last centre to the trailing edge (g = 0 there)
    releases the traction; each element's slip is the mean of the steps into and out of its centre. pz is the
    Hertz pressure p0 sqrt(1 - x^2/a^2 - y^2/b^2) at the centre
    (for Archard wear; the paper's p_z); area = dx_j dy.
    Forces: sums of traction x area; Mz = sum (x py - y px) area about the patch centre.

    Kalker's 1982 code puts the points on the downstream element edges instead, which makes the
    last point of every strip sit on the trailing edge (g = 0) and the forces first-order accurate
    (-1/nx in the linear limit); centres make the force quadrature the midpoint rule (second order).
    """
    a, b, normal_force = patch.a, patch.b, patch.normal_force
    l1, l2, l3 = patch.l1, patch.l2, patch.l3
    mu, elliptic_bound = bound.friction, bound.elliptic
    x, y, area = fields.x, fields.y, fields.area
    px, py, pz, sx, sy = fields.px, fields.py, fields.pz, fields.sx, fields.sy
    ny, nx = px.shape
    if a <= 0.0 or b <= 0.0 or normal_force <= 0.0:
        for j in range(ny):
            for i in range(nx):
                x[j, i] = 0.0
                y[j, i] = 0.0
                area[j, i] = 0.0
                px[j, i] = 0.0
                py[j, i] = 0.0
                pz[j, i] = 0.0
                sx[j, i] = 0.0
                sy[j, i] = 0.0
        return 0.0, 0.0, 0.0
    p0 = 1.5 * normal_force / (math.pi * a * b)
    g_peak = mu * (p0 if elliptic_bound else 2.0 * normal_force / (math.pi * a * b))
    l_min = min(l1, min(l2, l3))
    l_max = max(l1, max(l2, l3))
    dy = 2.0 * b / ny
    inv_a2 = 1.0 / (a * a)
    fx = 0.0
    fy = 0.0
    mz = 0.0
    for j in range(ny):
        yj = -b + (j + 0.5) * dy
        ry = 1.0 - (yj / b) ** 2
        aj = a * math.sqrt(ry)
        dx = 2.0 * aj / nx
        da = dx * dy
        wx = xi / l1 - phi * yj / l3          # traction rate along x, constant on the strip
        tx_prev = 0.0
        ty_prev = 0.0
        cx = xi - phi * yj
        sx_in = 0.0
        sy_in = 0.0
        for k in range(nx + 1):
            # step k ends at centre k (k < nx) or at the trailing edge (k = nx, where g = 0)
            step = 0.5 * dx if (k == 0 or k == nx) else dx
            xk = aj - (k + 0.5) * dx if k < nx else -aj
            wy = eta / l2 + phi * (xk + 0.5 * step) / l3   # at mid-step: exact for the linear rate
            tx = tx_prev - wx * step
            ty = ty_prev - wy * step
            r = ry - xk * xk * inv_a2 if k < nx else 0.0
            g = g_peak * (math.sqrt(r) if elliptic_bound else r)
            t2 = tx * tx + ty * ty
            if t2 > g * g:
                f = g / math.sqrt(t2)
                cy = eta + phi * xk
                w = math.sqrt(wx * wx + wy * wy)
                l_eff = math.sqrt(cx * cx + cy * cy) / w if w > 0.0 else l_max
                l_eff = min(max(l_eff, l_min), l_max)
                sx_step = l_eff * (f - 1.0) * tx / step
                sy_step = l_eff * (f - 1.0) * ty / step
                tx *= f
                ty *= f
            else:
                sx_step = 0.0
                sy_step = 0.0
            if k > 0:  # element k-1 holds half of the step into it and half of the step out of it
                sx[j, k - 1] = 0.5 * (sx_in + sx_step)
                sy[j, k - 1] = 0.5 * (sy_in + sy_step)
            if k == nx:
                break
            x[j, k] = xk
            y[j, k] = yj
            area[j, k] = da
            px[j, k] = tx
            py[j, k] = ty
            pz[j, k] = p0 * math.sqrt(r)
            fx += tx * da
            fy += ty * da
            mz += (xk * ty - yj * tx) * da
            tx_prev = tx
            ty_prev = ty
            sx_in = sx_step
            sy_in = sy_step
    return fx, fy, mz


@nb.njit(cache=True, nogil=True)
def flexibilities(a, b, c11, c22, c23, shear_modulus):
    """Kalker's FASTSIM flexibilities (m/Pa): L1 = 8a/(3 C11 G), L2 = 8a/(3 C22 G), L3 = pi a sqrt(a/b)/(4 C23 G)."""
    g = shear_modulus
    return (8.0 * a / (3.0 * c11 * g), 8.0 * a / (3.0 * c22 * g),
            math.pi * a * math.sqrt(a / b) / (4.0 * c23 * g))


@nb.njit(cache=True, nogil=True)
def contact_step(penetration, xi, eta, phi, constants, x, y, area, px, py, pz, sx, sy):
    """Hertz + FASTSIM for one wheel at one time step: returns (N, a, b, Fx, Fy, Mz) in N, m, N m.

    ``constants`` is :meth:`WheelRailContact.constants` (indices I_* of this module); the field
    arrays (ny, nx) are filled as in :func:`fastsim_kernel`.
    """
    n = hertz_normal_force(penetration, constants[I_CFORCE])
    a, b = hertz_semi_axes(n, constants[I_CA], constants[I_CB])
    if n > 0.0:
        l1, l2, l3 = flexibilities(a, b, constants[I_C11], constants[I_C22], constants[I_C23], constants[I_G])
    else:
        l1 = l2 = l3 = 1.0
    fx, fy, mz = fastsim_kernel(Patch(a, b, n, l1, l2, l3), xi, eta, phi,
                                TractionBound(constants[I_MU], constants[I_BOUND] != 0.0),
                                PatchFields(x, y, area, px, py, pz, sx, sy))
    return n, a, b, fx, fy, mz


@nb.njit(cache=True, nogil=True)
def _hat_integral(t):
    """Integral of the unit hat function max(0, 1 - |u|) from -inf to t."""
    if t <= -1.0:
        return 0.0
    if t <= 0.0:
        return 0.5 * (t + 1.0) ** 2
    if t <= 1.0:
        return 1.0 - 0.5 * (1.0 - t) ** 2
    return 1.0


@nb.njit(cache=True, nogil=True)
def _hat_share(lo, hi, node, lim_lo, lim_hi):
    """int of the unit hat of ``node`` over [lo, hi] clipped to [lim_lo, lim_hi], over (hi - lo)."""
    a = max(lo, lim_lo)
    b = min(hi, lim_hi)
    if b <= a:
        return 0.0
    return (_hat_integral(b - node) - _hat_integral(a - node)) / (hi - lo)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def archard_deposit(mesh, x_patch, y_patch, b, fields, speed, dt):
    """Add Archard wear of one patch over dt (s) to the nodes of the RailMesh ``mesh``, conserving the
    worn volume: the patch centred at (x_patch, y_patch) on the rail (m), of lateral semi-axis b (m),
    rolling at ``speed`` V (m/s), with the PatchFields ``fields`` of its last FASTSIM call.

    Worn volume of an element: dV = (k/H) pz |s| V area dt, m^3 (Archard; paper section 7), spread
    uniformly over the element's rectangle (centre (x_patch + x, y_patch + y) on the rail, size
    dx_j = area/dy by dy = 2b/ny; the rectangles tile the patch). Node n of the regular mesh
    (x0 + i hx, y0 + j hy) takes the fraction w_n = (1/area) int hat_n dA of it, hat_n the bilinear
    hat of the node; its depth grows by w_n dV / A_n, A_n = int hat_n dA its tributary area (hx hy,
    halved on each non-periodic edge). Hence sum_n depth_n A_n, the volume under the bilinear depth
    surface, grows by exactly the deposited dV; the part of a rectangle outside the mesh is lost.
    If period > 0 the mesh is periodic in x with nx = depth.shape[0] nodes and hx = period / nx.
    Returns (deposited volume, volume that fell outside the mesh), m^3.
    """
    depth, x0, hx, y0, hy = mesh.depth, mesh.x0, mesh.hx, mesh.y0, mesh.hy
    period, k_over_h = mesh.period, mesh.k_over_h
    x, y, area, pz, sx, sy = fields.x, fields.y, fields.area, fields.pz, fields.sx, fields.sy
    nxr, nyr = depth.shape
    periodic = period > 0.0
    deposited = 0.0
    lost = 0.0
    ny, nx = pz.shape
    if b <= 0.0:
        return 0.0, 0.0
    dy = 2.0 * b / ny
    scale = k_over_h * abs(speed) * dt
    x_lim_lo = -1e300 if periodic else 0.0      # hats are cut at the mesh edges
    x_lim_hi = 1e300 if periodic else nxr - 1.0
    wy = np.empty(int(dy / hy) + 3)             # y weights of one strip (the same for all its elements)
    cy_inv_area = np.empty(int(dy / hy) + 3)
    for j in range(ny):
        yl = (y_patch + y[j, 0] - 0.5 * dy - y0) / hy
        yh = yl + dy / hy
        j_lo = max(int(math.floor(yl)), 0)
        j_hi = min(int(math.ceil(yh)), nyr - 1)
        wy_sum = 0.0
        for jj in range(j_lo, j_hi + 1):
            wy[jj - j_lo] = _hat_share(yl, yh, float(jj), 0.0, nyr - 1.0)
            wy_sum += wy[jj - j_lo]
            # 1 / tributary area (halved on the lateral edges of the mesh)
            cy_inv_area[jj - j_lo] = (2.0 if (jj == 0 or jj == nyr - 1) else 1.0) / (hx * hy)
        shift = 0.0
        if periodic:   # one wrap per strip: from its trailing element, so that xl >= 0 on the strip
            shift = nxr * math.floor((x_patch + x[j, nx - 1] - 0.5 * area[j, nx - 1] / dy - x0) / hx / nxr)
        for i in range(nx):
            dv = scale * pz[j, i] * math.sqrt(sx[j, i] ** 2 + sy[j, i] ** 2) * area[j, i]
            if dv == 0.0:
                continue
            if wy_sum == 0.0:
                lost += dv
                continue
            dx = area[j, i] / dy
            xl = (x_patch + x[j, i] - 0.5 * dx - x0) / hx   # element rectangle in node units
            xh = xl + dx / hx
            if periodic:
                xl -= shift
                xh -= shift
            i_lo = int(math.floor(xl))
            i_hi = int(math.ceil(xh))
            if not periodic:
                i_lo = max(i_lo, 0)
                i_hi = min(i_hi, nxr - 1)
            placed = 0.0
            for ii in range(i_lo, i_hi + 1):
                wx = _hat_share(xl, xh, float(ii), x_lim_lo, x_lim_hi)
                if wx == 0.0:
                    continue
                node_i = ii
                while node_i >= nxr:                     # periodic wrap (xl >= 0)
                    node_i -= nxr
                cx = 1.0 if (periodic or (node_i != 0 and node_i != nxr - 1)) else 2.0
                wdv = wx * dv
                for jj in range(j_lo, j_hi + 1):
                    w = wdv * wy[jj - j_lo]
                    depth[node_i, jj] += w * cx * cy_inv_area[jj - j_lo]
                    placed += w
            deposited += placed
            if placed < dv * (1.0 - 1e-12):   # not just rounding: part of the rectangle is off the mesh
                lost += dv - placed
    return deposited, lost
