"""The cells of a source mesh: where a grid node lies, and which source values to fit there.

A mesh-based source (an OpenFOAM case, a VTK file with volume cells) knows its cells, so the
resampling need not guess: a grid node is in the air if it lies inside a source cell (every
face plane of the convex cell has it on the inner side), and the fit at the node uses that
cell's stencil: the cell and its face neighbours for cell-centred values (as OpenFOAM's
leastSquares gradient does), the cell's vertices for point values. Unlike k nearest
neighbours, such stencils reach across the long side of stretched cells, so the fit stays
second order on anisotropic meshes.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from vortexfiber.flow.base import FloatArray

__all__ = ["VTK_FACES", "SourceCells", "cells_from_faces", "vtk_cells"]

IntArray = NDArray[np.int64]

#: Faces of the VTK linear volume cells (vertex positions in VTK order).
VTK_FACES: dict[str, tuple[tuple[int, ...], ...]] = {
    "tetra": ((0, 1, 2), (0, 1, 3), (1, 2, 3), (0, 2, 3)),
    "hexahedron": (
        (0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7),
    ),
    "wedge": ((0, 1, 2), (3, 4, 5), (0, 1, 4, 3), (1, 2, 5, 4), (2, 0, 3, 5)),
    "pyramid": ((0, 1, 2, 3), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)),
}  # fmt: skip
#: Candidate cells (nearest centres) tested for each grid node.
CANDIDATES = 16


@dataclass(frozen=True)
class SourceCells:
    """Convex cells of a source mesh.

    Attributes
    ----------
    centres
        (n_c, 3) m: cell centres (used to find candidate cells).
    planes
        (n_c, F, 4): outward unit normal n and offset d of each face plane; a point x is inside
        if ``n . x - d <= tol`` for every face. Unused slots hold n = 0, d = 1.
    stencil
        (n_c, S) indices into the source's values for the fit in the cell, -1 padded.
    tolerance
        Slack of the inside test, m.
    radius
        (n_c,) m: largest distance from a cell's centre to its vertices.
    points
        (n_p, 3) m: the mesh points (the extent of the mesh).
    """

    centres: FloatArray
    planes: FloatArray
    stencil: IntArray
    tolerance: float
    radius: FloatArray
    points: FloatArray

    @cached_property
    def tree(self) -> Any:
        """KD-tree of the cell centres."""
        return cKDTree(self.centres)

    @cached_property
    def _reach_max(self) -> float:
        return float(self.radius.max()) * (1.0 + 1e-9) + self.tolerance

    def transformed(self, rotation: FloatArray, scale: float, origin: FloatArray) -> SourceCells:
        """The cells after ``x' = R (x scale - origin)`` (R a rotation)."""
        n = self.planes[..., :3] @ rotation.T
        d = self.planes[..., 3] * scale - self.planes[..., :3] @ origin
        pad = ~self.planes[..., :3].any(axis=-1)
        d = np.where(pad, 1.0, d)
        return SourceCells(
            (self.centres * scale - origin) @ rotation.T,
            np.concatenate([n, d[..., None]], axis=-1),
            self.stencil,
            self.tolerance * scale,
            self.radius * scale,
            (self.points * scale - origin) @ rotation.T,
        )

    def locate(self, q: FloatArray) -> IntArray:
        """Index of the cell holding each point of q (m, 3); -1 outside every cell."""
        out = np.full(q.shape[0], -1, dtype=np.int64)
        todo = np.arange(q.shape[0])
        k = min(CANDIDATES, self.centres.shape[0])
        while todo.size:
            found, kth, reach = self._search(q[todo], k)
            out[todo] = found
            # a stretched cell's centre can be farther than the k nearest ones: look again
            # with more candidates where a cell of the size of those nearby could still reach
            if k >= min(self.centres.shape[0], 1024):
                break
            todo = todo[(found < 0) & (kth <= 2.0 * reach)]
            k = min(8 * k, self.centres.shape[0], 1024)
        return out

    def _search(self, q: FloatArray, k: int) -> tuple[IntArray, FloatArray, FloatArray]:
        """Containing cell among the k nearest centres (-1: none), the k-th distance and the
        largest radius of the candidates."""
        out = np.full(q.shape[0], -1, dtype=np.int64)
        kth = np.empty(q.shape[0])
        reach = np.empty(q.shape[0])
        step = max(1, 320_000 // k)
        for a in range(0, q.shape[0], step):
            b = min(a + step, q.shape[0])
            # no cell reaches farther than the largest radius: the bound ends far queries early
            dist, idx = self.tree.query(
                q[a:b], k=k, distance_upper_bound=self._reach_max, workers=-1
            )
            if k == 1:
                dist, idx = dist[:, None], idx[:, None]
            missing = idx >= self.centres.shape[0]
            idx = np.where(missing, 0, idx)
            kth[a:b] = dist[:, -1]
            reach[a:b] = np.where(missing, 0.0, self.radius[idx]).max(axis=1)
            # only cells whose bounding sphere reaches the point can hold it
            near = (dist <= self.radius[idx] + self.tolerance) & ~missing
            # most points lie in the cell of the nearest centre: test that one first
            first_in = near[:, 0] & self._inside(idx[:, 0], q[a:b])
            out[a:b][first_in] = idx[first_in, 0]
            near[first_in] = False
            near[:, 0] = False
            rows, cols = np.nonzero(near)
            if rows.size == 0:
                continue
            cand = idx[rows, cols]
            inside = self._inside(cand, q[a:b][rows])
            # the nearest containing candidate of each row (rows, cols come sorted by row)
            hit_rows, first = np.unique(rows[inside], return_index=True)
            out[a + hit_rows] = cand[inside][first]
        return out, kth, reach

    def _inside(self, cells: IntArray, q: FloatArray) -> np.ndarray:
        """Whether each point q[i] (n, 3) lies in cell cells[i] (n,)."""
        p = self.planes[cells]  # (n, F, 4)
        side = np.einsum("nfi,ni->nf", p[..., :3], q) - p[..., 3]
        return np.asarray((side <= self.tolerance).all(axis=1))


def _face_geometry(points: FloatArray, faces: IntArray) -> tuple[FloatArray, FloatArray]:
    """Centroids (vertex means) and unit normals (Newell) of padded polygons (n_f, V)."""
    valid = faces >= 0
    idx = np.where(valid, faces, 0)
    xyz = points[idx]  # (n_f, V, 3)
    cnt = valid.sum(axis=1)
    centre = (xyz * valid[..., None]).sum(axis=1) / cnt[:, None]
    # Newell's normal: the sum of (v_i - c) x (v_next - c) over the polygon's edges
    pos = np.arange(faces.shape[1])[None, :]
    nxt = np.where(pos + 1 < cnt[:, None], pos + 1, 0)
    nxt_idx = np.take_along_axis(idx, nxt, axis=1)
    a = xyz - centre[:, None, :]
    b = points[nxt_idx] - centre[:, None, :]
    area = (np.cross(a, b) * valid[..., None]).sum(axis=1)
    norm = np.linalg.norm(area, axis=1)
    return centre, area / np.where(norm > 0, norm, 1.0)[:, None]


def cells_from_faces(
    points: FloatArray,
    faces: IntArray,
    cell_faces: IntArray,
    centres: FloatArray,
    stencil: IntArray,
) -> SourceCells:
    """Build :class:`SourceCells` from polygons and the faces of each cell.

    Parameters
    ----------
    points
        (n_p, 3) mesh points.
    faces
        (n_f, V) point indices of every face, -1 padded.
    cell_faces
        (n_c, F) face indices of every cell, -1 padded.
    centres
        (n_c, 3) cell centres; each face's normal is turned away from its cell's centre.
    stencil
        (n_c, S) value indices of the fit in each cell, -1 padded.
    """
    fc, fn = _face_geometry(points, faces)
    valid = cell_faces >= 0
    fi = np.where(valid, cell_faces, 0)
    n = fn[fi]  # (n_c, F, 3)
    c = fc[fi]
    outward = np.einsum("cfi,cfi->cf", n, c - centres[:, None, :])
    n = np.where((outward < 0.0)[..., None], -n, n)
    d = np.einsum("cfi,cfi->cf", n, c)
    n = np.where(valid[..., None], n, 0.0)
    d = np.where(valid, d, 1.0)
    extent = float(np.ptp(points, axis=0).max()) if points.shape[0] else 1.0
    # bounding spheres: the farthest vertex of each cell's faces
    verts = faces[fi]  # (n_c, F, V)
    ok = valid[..., None] & (verts >= 0)
    dv = np.linalg.norm(points[np.where(ok, verts, 0)] - centres[:, None, None, :], axis=-1)
    radius = np.where(ok, dv, 0.0).max(axis=(1, 2))
    return SourceCells(
        np.ascontiguousarray(centres),
        np.concatenate([n, d[..., None]], axis=-1),
        stencil,
        1e-7 * extent,
        radius,
        np.asarray(points, dtype=float),
    )


def _padded(rows: list[np.ndarray]) -> IntArray:
    width = max(len(r) for r in rows)
    out = np.full((len(rows), width), -1, dtype=np.int64)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


def openfoam_cells(
    points: FloatArray,
    faces: list[np.ndarray],
    owner: IntArray,
    neighbour: IntArray,
    centres: FloatArray,
) -> SourceCells:
    """Cells of an OpenFOAM polyMesh with cell-centred values (stencil: cell + neighbours)."""
    poly = _padded([np.asarray(f) for f in faces])
    n_c = centres.shape[0]
    n_int = neighbour.shape[0]
    face_ids = np.concatenate([np.arange(owner.shape[0]), np.arange(n_int)])
    cells = np.concatenate([owner, neighbour])
    cell_faces = _group(cells, face_ids, n_c)
    nb_cells = np.concatenate([owner[:n_int], neighbour])
    nb_other = np.concatenate([neighbour, owner[:n_int]])
    neigh = _group(nb_cells, nb_other, n_c)
    stencil = np.concatenate([np.arange(n_c)[:, None], neigh], axis=1)
    return cells_from_faces(points, poly, cell_faces, centres, stencil)


def _group(keys: IntArray, values: IntArray, n: int) -> IntArray:
    """values grouped by key into a (n, max count) array, -1 padded."""
    order = np.argsort(keys, kind="stable")
    k, v = keys[order], values[order]
    counts = np.bincount(k, minlength=n)
    width = int(counts.max()) if counts.size else 0
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pos = np.arange(k.shape[0]) - start[k]
    out = np.full((n, max(width, 1)), -1, dtype=np.int64)
    out[k, pos] = v
    return out


def vtk_cells(
    points: FloatArray, blocks: list[tuple[str, IntArray]], point_values: bool
) -> tuple[SourceCells, FloatArray] | None:
    """Cells of the VTK linear volume blocks (tetra, hexahedron, wedge, pyramid).

    Returns the cells and the cell centroids (vertex means), or None if the mesh has no such
    cells. With ``point_values`` the stencil of a cell is its vertices (values at mesh points);
    otherwise it is the cell and the cells that share a face with it (values per cell, in the
    order of the blocks).
    """
    polys, cell_faces, centres, verts = [], [], [], []
    n_faces = 0
    for kind, conn in blocks:
        table = VTK_FACES.get(kind)
        if table is None:
            continue
        conn = np.asarray(conn, dtype=np.int64)
        nv = max(len(f) for f in table)
        for f in table:
            face = np.full((conn.shape[0], nv), -1, dtype=np.int64)
            face[:, : len(f)] = conn[:, list(f)]
            polys.append(face)
        nf = len(table)
        ids = n_faces + np.arange(nf)[None, :] * conn.shape[0] + np.arange(conn.shape[0])[:, None]
        cell_faces.append(ids)
        n_faces += nf * conn.shape[0]
        centres.append(points[conn].mean(axis=1))
        verts.append(conn)
    if not polys:
        return None
    width_v = max(p.shape[1] for p in polys)
    poly = np.concatenate(
        [np.pad(p, ((0, 0), (0, width_v - p.shape[1])), constant_values=-1) for p in polys]
    )
    width_f = max(c.shape[1] for c in cell_faces)
    cf = np.concatenate(
        [np.pad(c, ((0, 0), (0, width_f - c.shape[1])), constant_values=-1) for c in cell_faces]
    )
    cent = np.concatenate(centres)
    if point_values:
        width = max(v.shape[1] for v in verts)
        stencil = np.concatenate(
            [np.pad(v, ((0, 0), (0, width - v.shape[1])), constant_values=-1) for v in verts]
        )
    else:
        # cells sharing a face: match faces by their sorted vertex sets
        n_c = cent.shape[0]
        owner = np.repeat(np.arange(n_c), cf.shape[1])[cf.ravel() >= 0]
        fid = cf.ravel()[cf.ravel() >= 0]
        key = np.sort(np.where(poly[fid] >= 0, poly[fid], np.iinfo(np.int64).max), axis=1)
        _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        inv = inv.ravel()
        shared = counts[inv] == 2
        order = np.argsort(inv[shared], kind="stable")
        pair_cells = owner[shared][order].reshape(-1, 2)
        a, b = pair_cells[:, 0], pair_cells[:, 1]
        neigh = _group(np.concatenate([a, b]), np.concatenate([b, a]), n_c)
        stencil = np.concatenate([np.arange(n_c)[:, None], neigh], axis=1)
    return cells_from_faces(points, poly, cf, cent, stencil), cent
