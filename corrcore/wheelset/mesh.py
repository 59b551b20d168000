"""Structured mesh of 9-node quadrilaterals (Q9) on the meridional section of a solid of revolution.

The breakpoints of all rectangles in r and y form a tensor grid; each interval is divided into
equal parts no longer than the element size; the grid cells inside the union of the rectangles are
the elements. The mesh is therefore conforming, aligned with every edge of the geometry, and point
location is a pair of binary searches.

Node coordinates: ``nodes[:, 0] = r`` (m), ``nodes[:, 1] = y`` (m). Element connectivity
``elements[e]`` lists the 9 nodes in the order of :data:`corrcore.wheelset.elements.Q9_LOCAL`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from corrcore.errors import InputError, check_range, check_work
from corrcore.wheelset.elements import Q9_LOCAL, shape_functions
from corrcore.wheelset.geometry import SolidGeometry


def _subdivide(breaks: np.ndarray, size: float) -> np.ndarray:
    """Element edges: each interval of ``breaks`` cut into equal parts no longer than ``size``."""
    edges = [breaks[:1]]
    for a, b in zip(breaks[:-1], breaks[1:]):
        n = max(1, int(np.ceil((b - a) / size - 1e-9)))
        edges.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(edges)


def _unique_breaks(values, tol=1e-9) -> np.ndarray:
    v = np.unique(np.asarray(values, float))
    keep = np.concatenate([[True], np.diff(v) > tol])
    return v[keep]


@dataclass(frozen=True)
class MeridionalMesh:
    """Q9 mesh of the meridional section.

    r_edges, y_edges: element edges of the tensor grid (m). cells: (n_el, 2) grid indices (i_r, i_y)
    of each element. nodes: (n_nodes, 2) coordinates (r, y). elements: (n_el, 9) node indices.
    node_grid: (2 n_r + 1, 2 n_y + 1) map from the fine node grid to node index (-1 where absent).
    """

    geometry: SolidGeometry
    element_size: float
    r_edges: np.ndarray
    y_edges: np.ndarray
    cells: np.ndarray
    nodes: np.ndarray
    elements: np.ndarray
    node_grid: np.ndarray

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_elements(self) -> int:
        return len(self.elements)

    def element_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(r0, r1, y0, y1) of every element, m."""
        i, j = self.cells[:, 0], self.cells[:, 1]
        return self.r_edges[i], self.r_edges[i + 1], self.y_edges[j], self.y_edges[j + 1]

    def locate(self, r, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element index and local coordinates (xi, eta) in [-1, 1] of points (r, y).

        Points on an element edge go to the element on either side that exists; points up to 1 um
        outside (round-off, float32 meshes) go to the nearest element. Raises :class:`InputError`
        for a point outside the solid.
        """
        r = np.atleast_1d(np.asarray(r, float))
        y = np.atleast_1d(np.asarray(y, float))
        n_r, n_y = len(self.r_edges) - 1, len(self.y_edges) - 1
        cell_of = -np.ones((n_r, n_y), int)
        cell_of[self.cells[:, 0], self.cells[:, 1]] = np.arange(self.n_elements)
        tol = 1e-6 * max(1.0, self.geometry.r_outer)  # 1 um: points stored in float32 are accepted
        i0 = np.searchsorted(self.r_edges, r, side="right") - 1
        j0 = np.searchsorted(self.y_edges, y, side="right") - 1
        out = -np.ones(len(r), int)
        for di, dj in ((0, 0), (-1, 0), (0, -1), (-1, -1), (1, 0), (0, 1), (1, 1), (1, -1), (-1, 1)):
            # a point on an edge or corner (to round-off) may belong to any neighbouring cell
            i, j = np.clip(i0 + di, 0, n_r - 1), np.clip(j0 + dj, 0, n_y - 1)
            inside = ((r >= self.r_edges[i] - tol) & (r <= self.r_edges[i + 1] + tol)
                      & (y >= self.y_edges[j] - tol) & (y <= self.y_edges[j + 1] + tol))
            take = (out < 0) & inside & (cell_of[i, j] >= 0)
            out[take] = cell_of[i[take], j[take]]
        if np.any(out < 0):
            k = int(np.flatnonzero(out < 0)[0])
            raise InputError(f"point (r = {r[k]:g} m, y = {y[k]:g} m) lies outside the solid")
        r0, r1, y0, y1 = (a[out] for a in self.element_bounds())
        xi = np.clip(2 * (r - r0) / (r1 - r0) - 1, -1, 1)
        eta = np.clip(2 * (y - y0) / (y1 - y0) - 1, -1, 1)
        return out, xi, eta

    def interpolation_matrix(self, r, y) -> sp.csr_matrix:
        """Sparse (n_points, n_nodes) matrix mapping nodal values to values at points (r, y)."""
        el, xi, eta = self.locate(r, y)
        n = shape_functions(xi, eta)[0]  # (n_points, 9)
        rows = np.repeat(np.arange(len(el)), 9)
        return sp.csr_matrix((n.ravel(), (rows, self.elements[el].ravel())), shape=(len(el), self.n_nodes))

    def boundary_edges(self) -> list[tuple[int, int, int]]:
        """Outer edges of the section as (corner, mid, corner) node triples, excluding the axis r = 0."""
        occupied = set(map(tuple, self.cells))
        grid = self.node_grid
        edges = []
        for i, j in self.cells:
            for di, dj, a, b, m in ((0, -1, (2 * i, 2 * j), (2 * i + 2, 2 * j), (2 * i + 1, 2 * j)),
                                    (1, 0, (2 * i + 2, 2 * j), (2 * i + 2, 2 * j + 2), (2 * i + 2, 2 * j + 1)),
                                    (0, 1, (2 * i + 2, 2 * j + 2), (2 * i, 2 * j + 2), (2 * i + 1, 2 * j + 2)),
                                    (-1, 0, (2 * i, 2 * j + 2), (2 * i, 2 * j), (2 * i, 2 * j + 1))):
                if (i + di, j + dj) in occupied:
                    continue
                if di == -1 and i == 0 and self.r_edges[0] == 0.0:
                    continue  # the axis is not a surface
                edges.append((grid[a], grid[m], grid[b]))
        return edges


MAX_ELEMENTS = 20_000
"""Most Q9 elements of a mesh. The paper wheelset at h = 5 mm has 11 768 (2.5 GB, 75 s to build with
the default f_max on this machine); peak memory grows by about 0.2 MB per element (docs/limits.md)."""

MAX_GRID_CELLS = 2_000_000
"""Most cells of the tensor grid (inside the solid or not): bounds the node-grid arrays (docs/limits.md)."""


@dataclass(frozen=True)
class MeshEstimate:
    """Size of the mesh of a geometry, counted from its breakpoints before anything is allocated.

    r_counts, y_counts: elements per breakpoint interval in r and y. block_inside: which breakpoint
    blocks lie inside the solid. n_elements: exact element count. n_grid_cells: tensor-grid cells.
    """

    r_breaks: np.ndarray
    y_breaks: np.ndarray
    r_counts: np.ndarray
    y_counts: np.ndarray
    block_inside: np.ndarray | None
    n_elements: int
    n_grid_cells: int


def _interval_counts(breaks: np.ndarray, size: float) -> np.ndarray:
    """Elements per interval of ``breaks``: equal parts no longer than ``size`` (as :func:`_subdivide`)."""
    return np.maximum(1, np.ceil(np.diff(breaks) / size - 1e-9)).astype(np.int64)


def _block_inside(geometry: SolidGeometry, r_breaks: np.ndarray, y_breaks: np.ndarray) -> np.ndarray:
    """(n_r blocks, n_y blocks) bool: breakpoint blocks whose centre lies in a rectangle.

    Every rectangle edge is a breakpoint, so a block is wholly inside or outside; index ranges from
    binary searches mark each rectangle's blocks without testing every block against every rectangle."""
    rc = 0.5 * (r_breaks[:-1] + r_breaks[1:])
    yc = 0.5 * (y_breaks[:-1] + y_breaks[1:])
    inside = np.zeros((len(rc), len(yc)), bool)
    for rect in geometry.rectangles:
        i0, i1 = np.searchsorted(rc, rect.r_min, "left"), np.searchsorted(rc, rect.r_max, "right")
        j0, j1 = np.searchsorted(yc, rect.y_min, "left"), np.searchsorted(yc, rect.y_max, "right")
        inside[i0:i1, j0:j1] = True
    return inside


def estimate_mesh(geometry: SolidGeometry, element_size: float = 0.02, name: str = "element_size") -> MeshEstimate:
    """Count the elements of :func:`build_mesh` (element size in m); InputError above the limits.

    ``name`` is the parameter named in the message (the CLI passes ``--element-size``). Cost:
    O(number of rectangles + breakpoint blocks); nothing of the size of the mesh is allocated.
    """
    h = check_range(name, element_size, 1e-4, 1.0, unit="m")
    rects = geometry.rectangles
    r_breaks = _unique_breaks([v for rc in rects for v in (rc.r_min, rc.r_max)])
    y_breaks = _unique_breaks([v for rc in rects for v in (rc.y_min, rc.y_max)])
    r_counts, y_counts = _interval_counts(r_breaks, h), _interval_counts(y_breaks, h)
    n_cells = int(r_counts.sum()) * int(y_counts.sum())
    hint = "use a larger element size or a smaller solid"
    param = f"meshing the geometry at {name} = {h:g} m"
    check_work(param, "tensor-grid cells", n_cells, MAX_GRID_CELLS, hint)
    inside = _block_inside(geometry, r_breaks, y_breaks)
    n_el = int(r_counts @ inside.astype(np.int64) @ y_counts)
    check_work(param, "FE elements", n_el, MAX_ELEMENTS, hint)
    return MeshEstimate(r_breaks, y_breaks, r_counts, y_counts, inside, n_el, n_cells)


def build_mesh(geometry: SolidGeometry, element_size: float = 0.02) -> MeridionalMesh:
    """Mesh ``geometry`` with Q9 elements no larger than ``element_size`` (m) in r and y.

    The size is estimated first (:func:`estimate_mesh`): a mesh above :data:`MAX_ELEMENTS` is
    refused before it is allocated. Raises :class:`InputError` if the section falls apart into
    several pieces.
    """
    est = estimate_mesh(geometry, element_size)
    r_edges = _subdivide(est.r_breaks, element_size)
    y_edges = _subdivide(est.y_breaks, element_size)
    rc = 0.5 * (r_edges[:-1] + r_edges[1:])
    yc = 0.5 * (y_edges[:-1] + y_edges[1:])
    inside = np.repeat(np.repeat(est.block_inside, est.r_counts, axis=0), est.y_counts, axis=1)
    cells = np.argwhere(inside)  # (i_r, i_y), sorted by i_r then i_y

    # Fine node grid: corners at even indices, mid-side and centre nodes at odd ones.
    n_r, n_y = len(r_edges) - 1, len(y_edges) - 1
    used = np.zeros((2 * n_r + 1, 2 * n_y + 1), bool)
    ii = 2 * cells[:, 0][:, None] + Q9_LOCAL[:, 0][None, :] + 1
    jj = 2 * cells[:, 1][:, None] + Q9_LOCAL[:, 1][None, :] + 1
    used[ii, jj] = True
    node_grid = -np.ones(used.shape, int)
    node_grid[used] = np.arange(used.sum())
    r_fine = np.empty(2 * n_r + 1)
    r_fine[0::2] = r_edges
    r_fine[1::2] = rc
    y_fine = np.empty(2 * n_y + 1)
    y_fine[0::2] = y_edges
    y_fine[1::2] = yc
    gi, gj = np.nonzero(used)
    nodes = np.column_stack([r_fine[gi], y_fine[gj]])
    elements = node_grid[ii, jj]

    n_el = len(cells)
    if n_el == 0:
        raise InputError("the geometry has no area: every rectangle is degenerate")
    rows = np.repeat(np.arange(n_el), 9)
    incidence = sp.csr_matrix((np.ones(rows.size), (rows, elements.ravel())), shape=(n_el, len(nodes)))
    shared = incidence @ incidence.T
    shared.data = (shared.data >= 3).astype(float)  # neighbours share a whole edge (3 nodes)
    n_parts, _ = connected_components(shared, directed=False)
    if n_parts > 1:
        raise InputError(f"rectangles form a solid in {n_parts} separate pieces: the rectangles of a "
                         "solid of revolution must overlap or share an edge (touching at a corner "
                         "does not join them)")
    return MeridionalMesh(geometry, float(element_size), r_edges, y_edges, cells, nodes, elements, node_grid)
