"""3D surface mesh of the solid of revolution and the displacement of its vertices for a mode.

The meridional outline (the outer boundary of the section, the axis r = 0 excluded) is resampled
with points no further apart than ``spacing`` and revolved about the spin axis with trimesh.
trimesh revolves about its z axis: its (X, Y, Z) = (r cos t, r sin t, h) is mapped to the paper's
axes as (x, y, z) = (Y, Z, X), i.e. phi = t, x = r sin(phi), z = r cos(phi), y = h (a proper
rotation, so the face orientation is kept).

Travelling waves: at spin speed Omega, a double mode of harmonic n splits into a forward and a
backward wave (see :mod:`corrcore.wheelset.spectrum`); :class:`ModeAnimator` gives the fixed-frame
displacement of every vertex at time t for either, from the eigenvector of the spinning model.
"""

from __future__ import annotations

import pathlib

import numpy as np

from corrcore.errors import InputError
from corrcore.wheelset.model import RotatingModel
from corrcore.wheelset.spectrum import block_roots


def _outline_chains(mesh) -> list[np.ndarray]:
    """Ordered (r, y) polylines of the section outline (corner nodes of the boundary edges)."""
    edges = [(a, b) for a, _, b in mesh.boundary_edges()]
    nxt = {}
    for a, b in edges:
        nxt[a] = b
    starts = set(nxt) - set(nxt.values())
    chains, seen = [], set()
    for s in list(starts) + list(nxt):
        if s in seen or s not in nxt:
            continue
        chain = [s]
        seen.add(s)
        while chain[-1] in nxt and nxt[chain[-1]] not in seen:
            chain.append(nxt[chain[-1]])
            seen.add(chain[-1])
        if chain[-1] in nxt and nxt[chain[-1]] == s:
            chain.append(s)  # closed loop (a ring)
        chains.append(mesh.nodes[chain])
    return chains


def _simplify(points: np.ndarray, spacing: float) -> np.ndarray:
    """Keep the corners of a rectilinear polyline, and points no further apart than ``spacing``."""
    d = np.diff(points, axis=0)
    keep = [0]
    for i in range(1, len(points) - 1):
        turn = abs(d[i - 1, 0] * d[i, 1] - d[i - 1, 1] * d[i, 0]) > 1e-12
        if turn or np.linalg.norm(points[i] - points[keep[-1]]) + np.linalg.norm(d[i]) > spacing + 1e-12:
            keep.append(i)
    keep.append(len(points) - 1)
    return points[keep]


def surface_mesh(model_or_mesh, sections: int = 48, spacing: float = 0.05):
    """trimesh.Trimesh of the solid's surface, vertices in the paper's axes (m)."""
    import trimesh

    mesh = getattr(model_or_mesh, "mesh", model_or_mesh)
    parts = []
    for chain in _outline_chains(mesh):
        line = _simplify(chain, spacing)
        if np.allclose(line[0], line[-1]):  # closed outline: trimesh wants it open, last = first
            line = np.vstack([line[:-1], line[:1]])
        # trimesh revolves (radius, height) about its z axis; our outline runs axis -> axis
        part = trimesh.creation.revolve(line[:, [0, 1]], sections=sections)
        part.vertices = part.vertices[:, [1, 2, 0]]
        parts.append(part)
    surf = trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]
    surf.merge_vertices()
    return surf


def cylindrical(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r, y, phi) of vertices in the paper's axes: x = r sin(phi), z = r cos(phi)."""
    x, y, z = vertices.T
    return np.hypot(x, z), y, np.arctan2(x, z)


class ModeAnimator:
    """Displacement of surface vertices for a standing mode or a travelling wave of the model."""

    def __init__(self, model: RotatingModel, vertices: np.ndarray):
        self.model = model
        self.vertices = np.asarray(vertices, float)
        r, y, phi = cylindrical(self.vertices)
        scale = model.geometry.r_outer
        r = np.minimum(r, scale)  # round-off from the revolution
        self._phi_all = model.Phi(r, y, phi)   # (V, 3, N): every coordinate, computed once

    def standing(self, coordinate: int) -> np.ndarray:
        """(V, 3) displacement of modal coordinate ``coordinate`` (unit amplitude)."""
        return self._phi_all[:, :, coordinate]

    def wave(self, harmonic: int, shape_index: int, direction: str, spin: float,
             stress_stiffening: bool = True):
        """(omega, q): signed fixed-frame root (rad/s; > 0 forward, < 0 backward) and complex
        coordinates (N,), largest |q| = 1, of the wave of meridional shape ``shape_index`` of
        ``harmonic`` at ``spin``; the displacement is Re(Phi q e^{i omega t})."""
        if direction not in ("forward", "backward"):
            raise InputError(f"direction = {direction!r} must be 'forward' or 'backward'")
        system = self.model.system(stress_stiffening=stress_stiffening, damping_ratio=0.0)
        c = system.coords
        for b, (i, j) in enumerate(system.blocks):  # noqa: B007 (b, j are used after the break)
            if int(c.harmonic[i]) == harmonic:
                break
        else:
            raise InputError(f"harmonic = {harmonic} is not in the model (0 .. {int(c.harmonic.max())})")
        if harmonic == 0:
            raise InputError("harmonic 0 modes are single: they have no forward/backward waves")
        m = (j - i) // 2
        vals, vecs = block_roots(system, b, [spin])
        vals, vecs = vals[0], vecs[0]
        sign = vals.real > 0 if direction == "forward" else vals.real < 0
        if spin == 0:
            sign = np.arange(2 * m) >= m if direction == "forward" else np.arange(2 * m) < m
        cand = np.flatnonzero(sign)
        best = cand[np.argmax(np.abs(vecs[shape_index, cand]))]
        w = vecs[:, best]
        q = np.zeros(system.size, complex)
        q[i:i + m] = 0.5 * w            # Q_c = W+ / 2,  Q_s = W+ / (2 i)
        q[i + m:j] = w / 2j
        q /= np.max(np.abs(q))
        return float(vals[best].real), q

    def displacement(self, q: np.ndarray, omega: float, t: float) -> np.ndarray:
        """(V, 3) fixed-frame displacement Re(Phi(v) q e^{i omega t}) at time t (s), m per unit q."""
        return np.real(self._phi_all @ (q * np.exp(1j * omega * t)))


def export_mesh(model: RotatingModel, folder, name: str = "wheelset", **kwargs) -> pathlib.Path:
    """Write the surface mesh as ``<folder>/<name>.ply``; returns the path."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.ply"
    surface_mesh(model, **kwargs).export(path)
    return path
