"""Adjacency, boundary faces and per-cell planes and linear scalar functions.

Two face-numbering conventions are provided (``convention=`` argument everywhere):

``"standard"`` (default)
    Face ``i`` of a tetrahedron is the face *opposite* its vertex ``i``
    (faces ``(1,2,3), (0,3,2), (0,1,3), (0,2,1)``, listed counter-clockwise seen from outside
    for a positively oriented cell).

``"seed"``
    The ray-casting report's convention (seed 000, Figure 2): vertex ``v_{t,i}`` lies *in*
    face ``i``. The report does not say which two vertices complete the face; we take face ``i``
    = vertices ``i, i+1, i+2 (mod 4)``, i.e. the face opposite vertex ``(i+3) mod 4``, listed
    starting with vertex ``i``: ``(0,2,1), (1,2,3), (2,0,3), (3,0,1)``. So ``v_{t,i}`` is a
    point of plane ``i`` and the report's ray parameter
    ``lambda_i = (v_{t,i} - e) . n_{t,i} / (r . n_{t,i})`` can be evaluated directly.

For cell ``t`` and face ``i``: ``neighbor[t, i]`` is the cell ``a_{t,i}`` sharing the face
(``-1`` on the boundary) and ``neighbor_face[t, i]`` is ``f_{t,i}``, the index of that face in
the neighbour (same convention). ``normals[t, i]`` is the outward unit normal ``n_{t,i}`` and
``offsets[t, i]`` the plane offset ``a`` with ``n_{t,i} . x = a`` on the face (the slides'
``V[OPOS].w``). ``gradient[t]`` is ``g_t`` and ``gradient_constant[t]`` is the report's
``\\dot g_t`` so that ``s_t(x) = g_t . x + \\dot g_t``.

Everything is computed in float64, vectorised; faces are matched by sorting integer keys
(no Python dictionaries per face), so 10^6 cells take about a second.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from gpuemu.runtime import jit
import numpy as np

from ..errors import MeshError, format_indices

if TYPE_CHECKING:                   # annotations only: TetMesh.connectivity imports this module
    from .tetmesh import TetMesh

__all__ = ["Connectivity", "compute_connectivity", "face_table", "match_faces",
           "STANDARD_FACES", "SEED_FACES"]

STANDARD_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=np.int64)
STANDARD_OPPOSITE = np.array([0, 1, 2, 3], dtype=np.int64)
SEED_FACES = np.array([[0, 2, 1], [1, 2, 3], [2, 0, 3], [3, 0, 1]], dtype=np.int64)
SEED_OPPOSITE = np.array([3, 0, 1, 2], dtype=np.int64)


def face_table(convention: str = "standard") -> tuple[np.ndarray, np.ndarray]:
    """Local face vertices ``(4, 3)`` and opposite vertex ``(4,)`` of a convention.

    Faces are listed so that ``(b - a) x (c - a)`` points outward for a positively oriented
    cell (``det[v1-v0, v2-v0, v3-v0] > 0``).
    """
    if convention == "standard":
        return STANDARD_FACES, STANDARD_OPPOSITE
    if convention == "seed":
        return SEED_FACES, SEED_OPPOSITE
    raise ValueError(f"unknown face convention {convention!r} (use 'standard' or 'seed')")


def _sorted_face_keys(cells: np.ndarray, n_points: int, faces: np.ndarray):
    """Per (cell, face) a sortable key of its vertex set; returns (keys or rows, order)."""
    fv = np.sort(cells[:, faces].reshape(-1, 3), axis=1)
    if n_points < (1 << 21):
        key = (fv[:, 0] << 42) | (fv[:, 1] << 21) | fv[:, 2]
        order = np.argsort(key, kind="stable")
        ks = key[order]
        same = ks[1:] == ks[:-1]
    else:
        order = np.lexsort((fv[:, 2], fv[:, 1], fv[:, 0]))
        s = fv[order]
        same = np.all(s[1:] == s[:-1], axis=1)
    return fv, order, same


def match_faces(cells: np.ndarray, n_points: int, convention: str = "standard"):
    """Pair the faces of all cells.

    Parameters
    ----------
    cells : ndarray, shape (n_cells, 4), int64
    n_points : int
    convention : str

    Returns
    -------
    neighbor, neighbor_face : ndarray, shape (n_cells, 4), int64
        ``a_{t,i}`` and ``f_{t,i}``, ``-1`` where the face is on the boundary.

    Raises
    ------
    MeshError
        If a face is shared by more than two cells (non-manifold), naming the cells.
    """
    faces, _ = face_table(convention)
    m = cells.shape[0]
    neighbor = np.full(4 * m, -1, dtype=np.int64)
    if m == 0:
        return neighbor.reshape(0, 4), neighbor.reshape(0, 4).copy()
    fv, order, same = _sorted_face_keys(cells, n_points, faces)
    # Runs of equal keys: a run of 3+ is a non-manifold face.
    triple = same[1:] & same[:-1]
    if np.any(triple):
        j = int(np.flatnonzero(triple)[0])
        bad = order[j:j + 3]
        k = j + 3
        while k < order.size and k - 1 < same.size and same[k - 1]:
            k += 1
        run = order[j:k]
        verts = fv[bad[0]]
        raise MeshError(
            f"non-manifold mesh: face with vertices ({verts[0]}, {verts[1]}, {verts[2]}) is shared by "
            f"{run.size} cells ({format_indices(np.sort(run // 4))}); a face may belong to at most two "
            f"cells ({int(np.count_nonzero(triple))} such face entries in all)")
    j = np.flatnonzero(same)
    a, b = order[j], order[j + 1]
    neighbor[a] = b // 4
    neighbor[b] = a // 4
    nface = np.full(4 * m, -1, dtype=np.int64)
    nface[a] = b % 4
    nface[b] = a % 4
    return neighbor.reshape(m, 4), nface.reshape(m, 4)


@dataclass(eq=False)
class Connectivity:
    """Adjacency and per-cell geometry of a tetrahedral mesh (see the module docstring).

    Attributes
    ----------
    convention : str
        ``"standard"`` or ``"seed"``.
    face_vertices : ndarray, shape (4, 3), int64
        Local vertex indices of each face.
    opposite_vertex : ndarray, shape (4,), int64
        Local vertex not in each face.
    neighbor : ndarray, shape (n_cells, 4), int64
        ``a_{t,i}``; ``-1`` on the boundary.
    neighbor_face : ndarray, shape (n_cells, 4), int64
        ``f_{t,i}``; ``-1`` on the boundary.
    normals : ndarray, shape (n_cells, 4, 3), float64
        Outward unit normals ``n_{t,i}`` (zero for a face of zero area).
    offsets : ndarray, shape (n_cells, 4), float64
        Plane offsets ``a_{t,i}`` with ``n_{t,i} . x = offsets[t, i]`` on face ``i``.
    face_areas : ndarray, shape (n_cells, 4), float64
    gradient : ndarray, shape (n_cells, 3), float64
        ``g_t``; minimum-norm least-squares solution on (near-)degenerate cells.
    gradient_constant : ndarray, shape (n_cells,), float64
        ``\\dot g_t``.
    boundary_faces : ndarray, shape (n_boundary, 2), int64
        ``(cell, face)`` of every face without neighbour.
    degenerate_gradient : ndarray, shape (n_cells,), bool
        Cells whose gradient came from the least-squares fallback.
    """

    convention: str
    face_vertices: np.ndarray
    opposite_vertex: np.ndarray
    neighbor: np.ndarray
    neighbor_face: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    face_areas: np.ndarray
    gradient: np.ndarray
    gradient_constant: np.ndarray
    boundary_faces: np.ndarray
    degenerate_gradient: np.ndarray
    _mesh: TetMesh | None = None
    _convex: bool | None = None

    @property
    def n_cells(self) -> int:
        return int(self.neighbor.shape[0])

    def scalar_at(self, cell: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``s_t(x) = g_t . x + \\dot g_t`` for cells ``(k,)`` and points ``(k, 3)``."""
        return np.einsum("ij,ij->i", self.gradient[cell], x) + self.gradient_constant[cell]

    def boundary_vertex_indices(self, mesh: TetMesh) -> np.ndarray:
        """``(n_boundary, 3)`` int64 global vertex indices of the boundary faces (outward order)."""
        c, f = self.boundary_faces[:, 0], self.boundary_faces[:, 1]
        return mesh.cells[c[:, None], self.face_vertices[f]]

    def is_convex(self, rel_tol: float = 1e-9) -> bool:
        """Whether the mesh's domain is convex.

        The boundary must be one connected closed surface that is convex at every boundary
        edge (the third vertex of each of the two faces at an edge lies on or inside the
        other face's plane, within ``rel_tol`` times the bounding-box diagonal). A connected
        closed surface that is locally convex everywhere bounds a convex body.
        """
        if self._convex is None:
            self._convex = _is_convex(self, self._mesh, rel_tol)
        return self._convex


def compute_connectivity(mesh: TetMesh, convention: str = "standard") -> Connectivity:
    """Neighbours, face planes and the linear scalar function of every cell.

    Parameters
    ----------
    mesh : TetMesh
        Indices must be in range (see :func:`celproj.mesh.validate.validate`); negatively
        oriented cells still get outward normals.
    convention : {"standard", "seed"}
        Face numbering (module docstring).

    Returns
    -------
    Connectivity

    Raises
    ------
    MeshError
        For a non-manifold face (shared by more than two cells).
    """
    faces, opposite = face_table(convention)
    cells = mesh.cells
    m = cells.shape[0]
    if m and (cells.min() < 0 or cells.max() >= mesh.n_points):
        raise MeshError("vertex index out of range; run celproj.mesh.validate.validate first")
    neighbor, nface = match_faces(cells, mesh.n_points, convention)

    normals = np.empty((m, 4, 3))
    offsets = np.empty((m, 4))
    area = np.empty((m, 4))
    grad = np.empty((m, 3))
    gconst = np.empty(m)
    emax = np.empty(m)
    degenerate = np.empty(m, np.bool_)
    _cell_geometry(mesh.points, cells, mesh.scalars, faces, opposite, normals, offsets, area, grad, gconst,
                   emax, degenerate)
    mesh._cache.setdefault("max_edge", emax)
    if np.any(degenerate):
        # Minimum-norm least-squares gradient where the volume is (nearly) zero.
        idx = np.flatnonzero(degenerate)
        p = mesh.points[cells[idx]]
        s = mesh.scalars[cells[idx]]
        E = p[:, 1:] - p[:, :1]                                     # (k, 3, 3)
        ds = (s[:, 1:] - s[:, :1])[..., None]                       # (k, 3, 1)
        grad[idx] = (np.linalg.pinv(E, rcond=1e-8) @ ds)[..., 0]
        gconst[idx] = np.mean(s - np.einsum("ik,ijk->ij", grad[idx], p), axis=1)

    bmask = neighbor < 0
    bc, bf = np.nonzero(bmask)
    conn = Connectivity(convention, faces, opposite, neighbor, nface, normals, offsets, area,
                        grad, gconst, np.stack([bc, bf], axis=1).astype(np.int64), degenerate,
                        _mesh=mesh)
    return conn


@jit(fastmath=False)
def _cell_geometry(P, cells, S, faces, opposite, normals, offsets, area, grad, gconst, emax, degenerate):
    """Per cell: outward unit normals, plane offsets, face areas, gradient, constant term,
    longest edge and the degenerate flag (|V| <= 1e-10 l_max^3), in one pass."""
    m = cells.shape[0]
    x = np.empty((4, 3))
    N = np.empty((4, 3))
    for t in range(m):
        for j in range(4):
            for c in range(3):
                x[j, c] = P[cells[t, j], c]
        e1x, e1y, e1z = x[1, 0] - x[0, 0], x[1, 1] - x[0, 1], x[1, 2] - x[0, 2]
        e2x, e2y, e2z = x[2, 0] - x[0, 0], x[2, 1] - x[0, 1], x[2, 2] - x[0, 2]
        e3x, e3y, e3z = x[3, 0] - x[0, 0], x[3, 1] - x[0, 1], x[3, 2] - x[0, 2]
        det = e1x * (e2y * e3z - e2z * e3y) - e1y * (e2x * e3z - e2z * e3x) + e1z * (e2x * e3y - e2y * e3x)
        flip = det < 0.0
        lmax2 = 0.0
        for a in range(4):
            for b in range(a + 1, 4):
                d0 = x[b, 0] - x[a, 0]
                d1 = x[b, 1] - x[a, 1]
                d2 = x[b, 2] - x[a, 2]
                dd = d0 * d0 + d1 * d1 + d2 * d2
                if dd > lmax2:
                    lmax2 = dd
        lmax = np.sqrt(lmax2)
        emax[t] = lmax
        for i in range(4):
            ia = faces[i, 0]
            ib = faces[i, 1]
            ic = faces[i, 2]
            if flip:
                ib, ic = ic, ib
            ux, uy, uz = x[ib, 0] - x[ia, 0], x[ib, 1] - x[ia, 1], x[ib, 2] - x[ia, 2]
            vx, vy, vz = x[ic, 0] - x[ia, 0], x[ic, 1] - x[ia, 1], x[ic, 2] - x[ia, 2]
            nx = 0.5 * (uy * vz - uz * vy)
            ny = 0.5 * (uz * vx - ux * vz)
            nz = 0.5 * (ux * vy - uy * vx)
            o = opposite[i]
            N[o, 0] = nx
            N[o, 1] = ny
            N[o, 2] = nz
            ar = np.sqrt(nx * nx + ny * ny + nz * nz)
            area[t, i] = ar
            if ar > 0.0:
                nx /= ar
                ny /= ar
                nz /= ar
            else:
                nx = 0.0
                ny = 0.0
                nz = 0.0
            normals[t, i, 0] = nx
            normals[t, i, 1] = ny
            normals[t, i, 2] = nz
            cx = (x[ia, 0] + x[ib, 0] + x[ic, 0]) / 3.0
            cy = (x[ia, 1] + x[ib, 1] + x[ic, 1]) / 3.0
            cz = (x[ia, 2] + x[ib, 2] + x[ic, 2]) / 3.0
            offsets[t, i] = nx * cx + ny * cy + nz * cz
        absdet = abs(det)
        degenerate[t] = absdet / 6.0 <= 1e-10 * lmax * lmax2
        smean = 0.25 * (S[cells[t, 0]] + S[cells[t, 1]] + S[cells[t, 2]] + S[cells[t, 3]])
        gx = 0.0
        gy = 0.0
        gz = 0.0
        if not degenerate[t]:
            # g = -sum_i (s_i - s_mean) N_i / (3 V), N_i outward area vector opposite vertex i
            for j in range(4):
                w = S[cells[t, j]] - smean
                gx -= w * N[j, 0]
                gy -= w * N[j, 1]
                gz -= w * N[j, 2]
            inv = 2.0 / absdet
            gx *= inv
            gy *= inv
            gz *= inv
        grad[t, 0] = gx
        grad[t, 1] = gy
        grad[t, 2] = gz
        acc = 0.0
        for j in range(4):
            acc += S[cells[t, j]] - (gx * x[j, 0] + gy * x[j, 1] + gz * x[j, 2])
        gconst[t] = 0.25 * acc


def _is_convex(conn: Connectivity, mesh: TetMesh, rel_tol: float) -> bool:
    if mesh is None:
        raise ValueError("connectivity has no mesh attached")
    bfaces = conn.boundary_vertex_indices(mesh)                   # (F, 3)
    F = bfaces.shape[0]
    if F == 0:
        return False
    # Edges of boundary faces, paired by sorting.
    e = np.stack([bfaces[:, [0, 1]], bfaces[:, [1, 2]], bfaces[:, [2, 0]]], axis=1).reshape(-1, 2)
    third = np.stack([bfaces[:, 2], bfaces[:, 0], bfaces[:, 1]], axis=1).reshape(-1)
    face_of = np.repeat(np.arange(F), 3)
    es = np.sort(e, axis=1)
    key = es[:, 0] * np.int64(mesh.n_points) + es[:, 1]
    order = np.argsort(key, kind="stable")
    ks = key[order]
    # Each boundary edge of a closed 2-manifold surface appears exactly twice.
    counts = np.diff(np.flatnonzero(np.r_[True, ks[1:] != ks[:-1], True]))
    if np.any(counts != 2):
        return False
    i0, i1 = order[0::2], order[1::2]
    f0, f1 = face_of[i0], face_of[i1]
    c, f = conn.boundary_faces[:, 0], conn.boundary_faces[:, 1]
    n = conn.normals[c, f]
    d = conn.offsets[c, f]
    c = mesh.corners
    diag = float(np.linalg.norm(c[1] - c[0]))
    tol = rel_tol * diag
    P = mesh.points
    h01 = np.einsum("ij,ij->i", n[f0], P[third[i1]]) - d[f0]
    h10 = np.einsum("ij,ij->i", n[f1], P[third[i0]]) - d[f1]
    if np.any(h01 > tol) or np.any(h10 > tol):
        return False
    # One connected boundary surface (a cavity gives a second one).
    return _n_components(F, f0, f1) == 1


def _n_components(n: int, u: np.ndarray, v: np.ndarray) -> int:
    """Number of connected components of a graph on ``n`` nodes (vectorised label propagation)."""
    label = np.arange(n)
    while True:
        m = np.minimum(label[u], label[v])
        new = label.copy()
        np.minimum.at(new, u, m)
        np.minimum.at(new, v, m)
        new = new[new]  # pointer jumping
        if np.array_equal(new, label):
            break
        label = new
    return int(np.unique(label).size)
