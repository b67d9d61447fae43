"""Mesh preparation, camera rays and the entry search (coverage) of the reference ray caster.

Part of :mod:`celproj.reference` (the package docstring describes the method).
"""
from __future__ import annotations

import math
import weakref

import numpy as np
from gpuemu.runtime import jit

from ..mesh.tetmesh import TetMesh
from ..projection.camera import Camera
from .quadrature import TIE_REL


# ------------------------------------------------------------------ mesh preparation
class ReferenceSetup:
    """View-independent arrays of a mesh for the walk (built once per mesh, cached).

    Cells of (near-)zero volume (``connectivity.degenerate_gradient``: ``|V| <= 1e-10 l_max^3``)
    are removed first: they have no thickness to contribute, and a flat cell has no inside or
    outside to orient its faces by; the faces they leave open become boundary faces, which the
    entry search re-enters through.

    Attributes
    ----------
    normals : (m, 4, 3) float64, offsets : (m, 4) float64
        Outward unit normals and plane offsets ``n . x = a`` (standard convention).
    neighbor, neighbor_face : (m, 4) int64
    gradient : (m, 3) float64, gradient_constant : (m,) float64
    tie_tol : (m,) float64
        Exit-face tie tolerance per cell (``TIE_REL`` times its longest edge).
    boundary_vertices : (k, 3) int64
        Global vertex ids of the boundary faces, counter-clockwise seen from outside.
    boundary_cell, boundary_face : (k,) int64
    points : (n, 3) float64
    n_removed : int
        Degenerate cells removed.
    n_folded_faces : int
        Shared faces whose two cells lie on the same side of it (a folded mesh; the walk
        treats crossing one as leaving the mesh).
    diagonal : float
        Bounding-box diagonal of the mesh.
    """

    def __init__(self, mesh: TetMesh):
        conn = mesh.connectivity("standard")
        keep = ~conn.degenerate_gradient
        self.n_removed = int(np.count_nonzero(~keep))
        if self.n_removed:
            sub = TetMesh(mesh.points, mesh.cells[keep], mesh.scalars, {}, mesh.scalar_name, mesh.name)
            conn = sub.connectivity("standard")
            cells = sub.cells
            lmax = sub.max_edge_lengths()
            vol = sub.signed_volumes()
        else:
            cells = mesh.cells
            lmax = mesh.max_edge_lengths()
            vol = mesh.signed_volumes()
        self.n_cells = int(cells.shape[0])
        self.points = mesh.points
        self.normals = np.ascontiguousarray(conn.normals)
        self.offsets = np.ascontiguousarray(conn.offsets)
        self.neighbor = np.ascontiguousarray(conn.neighbor)
        self.neighbor_face = np.ascontiguousarray(conn.neighbor_face)
        self.gradient = np.ascontiguousarray(conn.gradient)
        self.gradient_constant = np.ascontiguousarray(conn.gradient_constant)
        self.tie_tol = np.ascontiguousarray(TIE_REL * lmax)
        # shared faces whose two cells lie on the same side (a folded, self-overlapping mesh)
        tt, ff = np.nonzero(self.neighbor >= 0)
        dots = np.einsum("ij,ij->i", self.normals[tt, ff],
                         self.normals[self.neighbor[tt, ff], self.neighbor_face[tt, ff]])
        self.n_folded_faces = int(np.count_nonzero(dots > 0.0)) // 2
        bc = conn.boundary_faces[:, 0].copy()
        bf = conn.boundary_faces[:, 1].copy()
        bv = cells[bc[:, None], conn.face_vertices[bf]]
        # face_vertices are outward for positively oriented cells; flip the others
        neg = vol[bc] < 0
        bv[neg] = bv[neg][:, [0, 2, 1]]
        self.boundary_vertices = np.ascontiguousarray(bv, dtype=np.int64)
        self.boundary_cell = bc.astype(np.int64)
        self.boundary_face = bf.astype(np.int64)
        b = mesh.corners
        self.diagonal = float(np.linalg.norm(b[1] - b[0])) if mesh.n_points else 0.0


_SETUPS: "weakref.WeakKeyDictionary[TetMesh, ReferenceSetup]" = weakref.WeakKeyDictionary()


def prepare_mesh(mesh: TetMesh) -> ReferenceSetup:
    """The cached :class:`ReferenceSetup` of ``mesh`` (treat meshes as immutable)."""
    s = _SETUPS.get(mesh)
    if s is None:
        s = ReferenceSetup(mesh)
        _SETUPS[mesh] = s
    return s


# ------------------------------------------------------------------ camera and rays
def pixel_rays(camera: Camera):
    """Ray geometry of every pixel of the camera's viewport.

    Returns
    -------
    origin : ndarray, shape (H, W, 3), float64
        Model-space point of pixel ``(i, j)`` (``origin[j, i]``) on the near plane
        (normalised device ``z = -1``), through window ``(vx + i + 0.5, vy + j + 0.5)``.
    direction : ndarray, shape (3,), float64
        Unit ray direction (model space), the same for all pixels.
    length : float
        Ray parameter of the far plane (model-space distance near to far).
    """
    mvp, (vx, vy, vw, vh), persp = _check_camera(camera, with_kind=True)
    if persp:
        raise ValueError("pixel_rays is the orthographic camera's (one direction); "
                         "pixel_ray_field gives a perspective camera's rays")
    inv = np.linalg.inv(mvp)
    xn = 2.0 * (np.arange(vw) + 0.5) / vw - 1.0
    yn = 2.0 * (np.arange(vh) + 0.5) / vh - 1.0
    ndc = np.empty((vh, vw, 4))
    ndc[..., 0] = xn[None, :]
    ndc[..., 1] = yn[:, None]
    ndc[..., 2] = -1.0
    ndc[..., 3] = 1.0
    o = ndc @ inv.T
    origin = o[..., :3] / o[..., 3:4]
    d = inv[:3, :3] @ np.array([0.0, 0.0, 2.0])
    length = float(np.linalg.norm(d))
    return np.ascontiguousarray(origin), d / length, length


def pixel_ray_field(camera: Camera):
    """Every pixel's ray, orthographic or perspective: from the near plane to the far plane
    through the pixel centre.

    Returns
    -------
    origin : (H, W, 3) float64
        The ray's point on the near plane (normalised device ``z = -1``).
    direction : (H, W, 3) float64
        Unit direction towards the pixel's point on the far plane (``z = +1``): the same for
        every pixel of an orthographic camera, from the eye through the pixel for a
        perspective one.
    length : (H, W) float64
        Model-space distance from the near to the far point.
    """
    mvp, (vx, vy, vw, vh), persp = _check_camera(camera, with_kind=True)
    if not persp:
        origin, d, length = pixel_rays(camera)
        return (origin, np.ascontiguousarray(np.broadcast_to(d, origin.shape)),
                np.full(origin.shape[:2], length))
    inv = np.linalg.inv(mvp)
    xn = 2.0 * (np.arange(vw) + 0.5) / vw - 1.0
    yn = 2.0 * (np.arange(vh) + 0.5) / vh - 1.0
    ends = []
    for z in (-1.0, 1.0):
        ndc = np.empty((vh, vw, 4))
        ndc[..., 0] = xn[None, :]
        ndc[..., 1] = yn[:, None]
        ndc[..., 2] = z
        ndc[..., 3] = 1.0
        o = ndc @ inv.T
        if not np.all(np.abs(o[..., 3]) > 0.0):
            raise ValueError("the perspective projection's near and far planes must be at "
                             "finite distances in front of the eye")
        ends.append(o[..., :3] / o[..., 3:4])
    d = ends[1] - ends[0]
    length = np.linalg.norm(d, axis=-1)
    return (np.ascontiguousarray(ends[0]), np.ascontiguousarray(d / length[..., None]),
            np.ascontiguousarray(length))


def _check_camera(camera: Camera, with_kind: bool = False):
    mv = np.asarray(camera.modelview, np.float64)
    pr = np.asarray(camera.projection, np.float64)
    if mv.shape != (4, 4) or pr.shape != (4, 4):
        raise ValueError("camera matrices must be 4x4")
    if not (np.all(np.isfinite(mv)) and np.all(np.isfinite(pr))):
        raise ValueError("camera matrices must be finite")
    if np.any(np.abs(mv[3, :3]) > 1e-12) or abs(mv[3, 3] - 1.0) > 1e-12:
        raise ValueError("the modelview's last row must be (0, 0, 0, 1)")
    persp = abs(pr[3, 3] - 1.0) > 1e-12 or bool(np.any(np.abs(pr[3, :3]) > 1e-12))
    if persp and abs(np.linalg.det(pr)) == 0.0:
        raise ValueError("the camera's projection is singular")
    vx, vy, vw, vh = (int(v) for v in camera.viewport)
    if vw <= 0 or vh <= 0:
        raise ValueError(f"viewport must have positive width and height, got {camera.viewport}")
    mvp = pr @ mv
    if abs(np.linalg.det(mvp if persp else mvp[:3, :3])) == 0.0:
        raise ValueError("the camera's modelview-projection is singular")
    if with_kind:
        return mvp, (vx, vy, vw, vh), persp
    return mvp, (vx, vy, vw, vh)


# ------------------------------------------------------------------ entry search (coverage)
@jit(fastmath=False)
def _edge(ia, ib, xw, yw, px, py):
    """Edge function of the directed edge ia -> ib at (px, py), with the symbolic perturbation
    p + (eps, -eps^2) deciding exact zeros (the emulated rasterizer's top-left rule, y up: a
    centre on a left or a top edge is inside, docs/pipeline.md). The value is computed from the edge's vertices in a
    canonical order (lower vertex id first), so the two triangles sharing an edge get exactly
    opposite values and every point is covered by exactly one of them."""
    if ia < ib:
        u, v, sg = ia, ib, 1.0
    else:
        u, v, sg = ib, ia, -1.0
    dx = xw[v] - xw[u]
    dy = yw[v] - yw[u]
    e = dx * (py - yw[u]) - dy * (px - xw[u])
    if e == 0.0:
        # e at p + (eps, -eps^2) is -dy eps - dx eps^2: the sign of -dy, or of -dx where
        # dy == 0 (a horizontal edge: the point moves down)
        if dy != 0.0:
            s = -1.0 if dy > 0.0 else 1.0
        else:
            s = -1.0 if dx > 0.0 else 1.0
        return 0.0, sg * s
    return sg * e, (sg if e > 0.0 else -sg)


@jit(fastmath=False)
def _entries(bv, bcell, bface, xw, yw, lamv, orient, W, H, count_only, ptr, e_lam, e_cell, e_face,
             persp, wv, P, org, rdir):
    """Front-facing boundary triangles covering each pixel centre (two passes: count, fill).

    Orthographic: the entry's ray parameter is the window-space barycentric interpolation of
    the vertices' (``lamv``, exact: it is affine there). Perspective (``persp``): the
    barycentrics are made perspective-correct (each divided by its vertex's clip ``w``), which
    gives the entry point's barycentrics on the model-space triangle exactly; the point is
    then projected on the pixel's ray (``org``, ``rdir``)."""
    fill = np.zeros(W * H, np.int64)
    total = 0
    for k in range(bv.shape[0]):
        a, b, c = bv[k, 0], bv[k, 1], bv[k, 2]
        A2 = (xw[b] - xw[a]) * (yw[c] - yw[a]) - (yw[b] - yw[a]) * (xw[c] - xw[a])
        if not (A2 * orient < 0.0):
            continue                   # back-facing or edge-on
        sgn = 1.0 if A2 > 0.0 else -1.0
        xmin = min(xw[a], min(xw[b], xw[c]))
        xmax = max(xw[a], max(xw[b], xw[c]))
        ymin = min(yw[a], min(yw[b], yw[c]))
        ymax = max(yw[a], max(yw[b], yw[c]))
        # clamp before converting: a huge projected triangle must not overflow the int
        xmin = max(xmin, -2.0)
        ymin = max(ymin, -2.0)
        xmax = min(xmax, W + 2.0)
        ymax = min(ymax, H + 2.0)
        if not (xmin <= xmax and ymin <= ymax):
            continue
        i0 = max(0, int(math.ceil(xmin - 0.5)) - 1)
        i1 = min(W - 1, int(math.floor(xmax - 0.5)) + 1)
        j0 = max(0, int(math.ceil(ymin - 0.5)) - 1)
        j1 = min(H - 1, int(math.floor(ymax - 0.5)) + 1)
        for j in range(j0, j1 + 1):
            py = j + 0.5
            for i in range(i0, i1 + 1):
                px = i + 0.5
                eab, sab = _edge(a, b, xw, yw, px, py)
                if sab != sgn:
                    continue
                ebc, sbc = _edge(b, c, xw, yw, px, py)
                if sbc != sgn:
                    continue
                eca, sca = _edge(c, a, xw, yw, px, py)
                if sca != sgn:
                    continue
                pid = j * W + i
                if count_only:
                    ptr[pid + 1] += 1
                else:
                    if persp:
                        ba = ebc / wv[a]
                        bb = eca / wv[b]
                        bc = eab / wv[c]
                        ssum = ba + bb + bc
                        if ssum != 0.0:
                            ba /= ssum
                            bb /= ssum
                            bc /= ssum
                        else:
                            ba = 1.0 / 3.0
                            bb = 1.0 / 3.0
                            bc = 1.0 / 3.0
                        lam = 0.0
                        for q3 in range(3):
                            x = ba * P[a, q3] + bb * P[b, q3] + bc * P[c, q3]
                            lam += (x - org[pid, q3]) * rdir[pid, q3]
                    else:
                        ssum = eab + ebc + eca
                        if ssum != 0.0:
                            lam = (ebc * lamv[a] + eca * lamv[b] + eab * lamv[c]) / ssum
                        else:
                            lam = (lamv[a] + lamv[b] + lamv[c]) / 3.0
                    q = ptr[pid] + fill[pid]
                    fill[pid] += 1
                    e_lam[q] = lam
                    e_cell[q] = bcell[k]
                    e_face[q] = bface[k]
                total += 1
    return total


def _find_entries(setup: ReferenceSetup, mvp, vw, vh, length, persp=False, origin=None,
                  rdir=None):
    P = setup.points
    if persp:
        clip = P @ mvp[:3, :3].T + mvp[:3, 3]
        w = P @ mvp[3, :3] + mvp[3, 3]
        used = np.unique(setup.boundary_vertices)
        if used.size and not np.all(w[used] > 0.0):
            raise ValueError("perspective: part of the mesh is at or behind the eye; the "
                             "reference renders perspective views with the whole mesh in "
                             "front of the eye (move the camera out, or use a parallel one)")
        wv = np.ascontiguousarray(np.where(w > 0.0, w, 1.0))
        xw = np.ascontiguousarray((clip[:, 0] / wv + 1.0) * (0.5 * vw))
        yw = np.ascontiguousarray((clip[:, 1] / wv + 1.0) * (0.5 * vh))
        lamv = np.zeros(P.shape[0])
        # the map x -> (M x) / w has Jacobian determinant det(M) / w^4: its sign is det(M)'s
        orient = 1.0 if np.linalg.det(mvp) > 0 else -1.0
        org = np.ascontiguousarray(origin.reshape(-1, 3))
        rd = np.ascontiguousarray(rdir.reshape(-1, 3))
    else:
        lin, tr = mvp[:3, :3], mvp[:3, 3]
        clip = P @ lin.T + tr
        xw = np.ascontiguousarray((clip[:, 0] + 1.0) * (0.5 * vw))
        yw = np.ascontiguousarray((clip[:, 1] + 1.0) * (0.5 * vh))
        lamv = np.ascontiguousarray((clip[:, 2] + 1.0) * (0.5 * length))
        orient = 1.0 if np.linalg.det(lin) > 0 else -1.0
        wv = np.ones(P.shape[0])
        org = np.zeros((1, 3))
        rd = np.zeros((1, 3))
    ptr = np.zeros(vw * vh + 1, np.int64)
    dummy_f = np.empty(0)
    dummy_i = np.empty(0, np.int64)
    _entries(setup.boundary_vertices, setup.boundary_cell, setup.boundary_face, xw, yw, lamv, orient,
             vw, vh, True, ptr, dummy_f, dummy_i, dummy_i, persp, wv, P, org, rd)
    np.cumsum(ptr, out=ptr)
    n = int(ptr[-1])
    e_lam = np.empty(n)
    e_cell = np.empty(n, np.int64)
    e_face = np.empty(n, np.int64)
    _entries(setup.boundary_vertices, setup.boundary_cell, setup.boundary_face, xw, yw, lamv, orient,
             vw, vh, False, ptr, e_lam, e_cell, e_face, persp, wv, P, org, rd)
    return ptr, e_lam, e_cell, e_face


