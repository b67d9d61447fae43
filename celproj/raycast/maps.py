"""The data of the multi-pass ray caster (Kraus's report, seed 000): its Table 1 and the
rays.

Data (the report's Table 1), built once per mesh by :func:`encode_mesh`:

* constant 3D textures of ``W x H x 4`` texels, cell ``t`` at column ``t mod W``, row
  ``t div W`` (the cell index "encoded in two texture coordinates"), face ``i`` on the third
  axis: vertices ``v_{t,i}``, face normals ``n_{t,i}``, neighbour data (``a_{t,i}`` over two
  components, ``f_{t,i}``), the linear scalar function ``(g_t, g^_t)``; faces in the seed
  convention (vertex ``v_{t,i}`` lies in face ``i``; :mod:`celproj.mesh.connectivity`);
* per-ray RECT textures of the window's size: ray origins ``e`` and directions ``r`` (constant
  per view), the entered cells ``(t_col, t_row, f, flag)``, two intersection-point maps
  ``(lambda, s, face, 0)`` (previous and new) and a copy of the accumulated colour.

The frame that runs over them is :mod:`celproj.raycast.caster`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import RaycastError
from ..mesh.tetmesh import TetMesh
from ..projection.camera import Camera, look_rotation

__all__ = ["CellTextures", "encode_mesh", "decode_cells", "perspective_camera",
           "is_perspective", "ray_maps", "boundary_edge_neighbours", "widened_boundary",
           "UNITS", "BIG", "MAX_CELL_TEXTURE"]

#: Texture image units of the maps (the same binding for every program).
UNITS = {"vertices": 0, "normals": 1, "neighbours": 2, "scalar": 3, "origins": 4,
         "directions": 5, "cells": 6, "points_prev": 7, "points_new": 8, "accum": 9,
         "table": 10}

#: The report's "appropriately large number" for faces that cannot be the exit.
BIG = 1.0e30
#: MAX_3D_TEXTURE_SIZE of the emulated GL: at most 512 x 512 cells (262,144).
MAX_CELL_TEXTURE = 512


# ------------------------------------------------------------------------------ Table 1
@dataclass(eq=False)
class CellTextures:
    """The constant texture maps of the report's Table 1.

    Attributes
    ----------
    width, height : int
        Cells per texture row and rows (powers of two; ``width * height >= n_cells``).
    vertices, normals : float32 (4, height, width, 4)
        TexImage3D texels: ``[i, row, col]`` holds ``(v_{t,i}, 0)`` / ``(n_{t,i}, 0)``.
    neighbours : float32 (4, height, width, 4)
        ``(a_col, a_row, f_{t,i}, 0)`` of ``a_{t,i}``; ``(-1, -1, -1, 0)`` on the boundary.
    scalar : float32 (4, height, width, 4)
        ``(g_t, g^_t)`` (the same for the four faces).
    boundary_positions : float32 (3 n_b, 3)
        The boundary faces as triangles (outward, counter-clockwise from outside).
    boundary_cell : float32 (3 n_b, 4)
        Per vertex ``(t_col, t_row, f, 1)`` of its face (texture coordinate set 0).
    boundary_plane : float32 (3 n_b, 4)
        Per vertex ``(n_{t,f}, n_{t,f} . v_{t,f})`` (texture coordinate set 1).
    n_cells : int
    l_max : float
        Longest edge (the longest segment a ray can have in one cell).
    convex : bool
    origin : float64 (3,)
        The centre of the mesh's bounding box: every position in the maps is ``x - origin``
        (in float64, then float32), so float32 keeps the mesh's own detail however far it is
        from the origin; :func:`ray_maps` and the camera take the same shift.
    s_range : (float, float)
        ``(lo, hi)``: the maps hold the normalised scalar ``(s - lo) / (hi - lo)`` (its
        gradient and constant mapped in float64; ``hi - lo`` replaced by 1 where it is 0),
        so float32 keeps the variation of scalars whatever their range and offset.
    boundary_edges : int64 (n_b, 3) or None
        Per boundary triangle and edge ``j`` (vertex ``j`` to ``j + 1``), the boundary
        triangle across it (:func:`boundary_edge_neighbours`), for :func:`widened_boundary`.
    """

    width: int
    height: int
    vertices: np.ndarray
    normals: np.ndarray
    neighbours: np.ndarray
    scalar: np.ndarray
    boundary_positions: np.ndarray
    boundary_cell: np.ndarray
    boundary_plane: np.ndarray
    n_cells: int
    l_max: float
    convex: bool
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    s_range: tuple = (0.0, 1.0)
    boundary_edges: np.ndarray | None = None

    @property
    def s_scale(self) -> float:
        """``hi - lo`` of :attr:`s_range` (1 where the range is empty)."""
        d = float(self.s_range[1]) - float(self.s_range[0])
        return d if d > 0 else 1.0

    def cell_of(self, col, row) -> np.ndarray:
        """Cell indices of (column, row) pairs (int64; -1 where col < 0)."""
        col = np.asarray(col)
        t = np.asarray(row).astype(np.int64) * self.width + col.astype(np.int64)
        return np.where(col < 0, -1, t)


def _pow2_at_least(n: int) -> int:
    return 1 << max(int(n) - 1, 0).bit_length()


def encode_mesh(mesh: TetMesh, cells_per_row: int | None = None,
                s_range=None, origin=None) -> CellTextures:
    """Table 1's constant maps and the boundary faces of ``mesh``.

    Parameters
    ----------
    mesh : TetMesh
        Valid (positively oriented, manifold) tetrahedra.
    cells_per_row : int, optional
        Width of the cell textures (a power of two); default the smallest power of two with
        ``width^2 >= n_cells`` (at most 512).
    s_range : (float, float), optional
        ``(lo, hi)`` of the normalised scalar ``(s - lo) / (hi - lo)`` the maps hold (default
        the mesh's scalar range; :func:`render_raycast` uses the transfer function's domain).
    origin : float64 (3,), optional
        Subtracted from every position before the float32 conversion (default the centre of
        the mesh's bounding box).

    Raises
    ------
    RaycastError
        If the mesh needs more than 512 x 512 cells (MAX_3D_TEXTURE_SIZE) or
        ``cells_per_row`` is not a power of two of at most 512.
    """
    n = mesh.n_cells
    if n == 0:
        raise RaycastError("the mesh has no cells")
    if cells_per_row is None:
        w = min(_pow2_at_least(int(np.ceil(np.sqrt(n)))), MAX_CELL_TEXTURE)
    else:
        w = int(cells_per_row)
        if w < 1 or w > MAX_CELL_TEXTURE or w & (w - 1):
            raise RaycastError(f"cells_per_row must be a power of two of at most "
                               f"{MAX_CELL_TEXTURE}, got {cells_per_row}")
    h = _pow2_at_least(-(-n // w))
    if h > MAX_CELL_TEXTURE:
        raise RaycastError(f"{n} cells need {w} x {h} texels per cell texture layer; "
                           f"MAX_3D_TEXTURE_SIZE is {MAX_CELL_TEXTURE} (at most "
                           f"{MAX_CELL_TEXTURE ** 2} cells)")
    conn = mesh.connectivity("seed")
    # Positions relative to the mesh centre and the scalar mapped to [0, 1] of s_range, in
    # float64 before float32 (as celproj.projection.attributes does for the cell projection): float32
    # positions near 1e6 keep 0.0625, raw scalars 1 + 1e-9 s keep nothing of s.
    org = (mesh.corners.mean(axis=0) if origin is None else
           np.asarray(origin, np.float64).reshape(3))
    lo, hi = (mesh.scalar_range if s_range is None else
              (float(s_range[0]), float(s_range[1])))
    ds = hi - lo if hi - lo > 0 else 1.0
    P = mesh.points - org
    t = np.arange(n)
    col, row = t % w, t // w

    def layers(values):                       # (n, 4, 4) -> (4, h, w, 4)
        out = np.zeros((4, h, w, 4), np.float32)
        out[:, row, col] = np.transpose(values, (1, 0, 2)).astype(np.float32)
        return out

    v = np.zeros((n, 4, 4))
    v[..., :3] = P[mesh.cells]                                   # v_{t,i} = vertex i
    a = conn.neighbor
    nrm = np.zeros((n, 4, 4))
    nrm[..., :3] = conn.normals
    # The two cells of an interior face get exactly opposite normals (the lower cell
    # index's, negated for the other), so r . n has opposite signs on the two sides and
    # no face is an exit from both of its cells.
    tt, ii = np.nonzero((a >= 0) & (a > np.arange(n)[:, None]))
    nrm[a[tt, ii], conn.neighbor_face[tt, ii], :3] = -conn.normals[tt, ii]
    nb = np.zeros((n, 4, 4))
    nb[..., 0] = np.where(a >= 0, a % w, -1)
    nb[..., 1] = np.where(a >= 0, a // w, -1)
    nb[..., 2] = conn.neighbor_face
    sc = np.zeros((n, 4, 4))
    # (s - lo) / ds = (g / ds) . (x - org) + c': c' from the cell's vertex scalars (mean of
    # the four), not from g^_t + g . org - lo, which cancels catastrophically.
    g = conn.gradient / ds
    sv = (mesh.scalars[mesh.cells] - lo) / ds                      # (n, 4)
    c = np.mean(sv - np.einsum("ij,ikj->ik", g, P[mesh.cells]), axis=1)
    sc[..., :3] = g[:, None, :]
    sc[..., 3] = c[:, None]

    bc, bf = conn.boundary_faces[:, 0], conn.boundary_faces[:, 1]
    tri = conn.boundary_vertex_indices(mesh)                       # (n_b, 3)
    pos = P[tri].reshape(-1, 3).astype(np.float32)
    cell_tc = np.zeros((bc.size, 4))
    cell_tc[:, 0], cell_tc[:, 1], cell_tc[:, 2], cell_tc[:, 3] = bc % w, bc // w, bf, 1.0
    plane = np.zeros((bc.size, 4))
    plane[:, :3] = conn.normals[bc, bf]
    # n . v_{t,f}: v_{t,f} (vertex f) lies in face f (seed convention)
    plane[:, 3] = np.einsum("ij,ij->i", conn.normals[bc, bf], P[mesh.cells[bc, bf]])
    rep = lambda x: np.repeat(x, 3, axis=0).astype(np.float32)  # noqa: E731
    return CellTextures(w, h, layers(v), layers(nrm), layers(nb), layers(sc), pos,
                        rep(cell_tc), rep(plane), n, float(mesh.max_edge_length()),
                        bool(conn.is_convex()), org, (lo, hi), boundary_edge_neighbours(tri))


def decode_cells(cells_map: np.ndarray, tex: CellTextures) -> tuple:
    """The entered-cells map (H, W, 4) as (cell index int64 (H, W), face int64, flag)."""
    c = np.asarray(cells_map)
    t = tex.cell_of(np.round(c[..., 0]), np.round(c[..., 1]))
    return t, np.round(c[..., 2]).astype(np.int64), c[..., 3].copy()


# ------------------------------------------------------------------------------ cameras
def perspective_camera(bounds, width: int, height: int, azimuth: float = 30.0,
                       elevation: float = 20.0, fov_y: float = 40.0,
                       distance: float | None = None) -> Camera:
    """A perspective view (glFrustum) of the box ``bounds`` from the orbit direction of
    :meth:`Camera.orbit`, at ``distance`` from the centre (default: the bounding sphere fits
    the vertical field of view ``fov_y`` degrees)."""
    from ..mesh.tetmesh import as_corner_bounds
    b = as_corner_bounds(bounds)
    centre = b.mean(axis=0)
    radius = 0.5 * float(np.linalg.norm(b[1] - b[0])) or 1.0
    half = np.radians(fov_y) / 2.0
    dist = float(distance) if distance is not None else radius / np.sin(half) * 1.05
    rot = look_rotation(azimuth, elevation)
    mv = np.eye(4)
    mv[:3, :3] = rot
    mv[:3, 3] = -rot @ centre - np.array([0.0, 0.0, dist])
    near = max(dist - radius * 1.1, dist * 1e-3)
    far = dist + radius * 1.1
    top = near * np.tan(half)
    right = top * width / float(height)
    p = np.zeros((4, 4))
    p[0, 0], p[1, 1] = near / right, near / top
    p[2, 2], p[2, 3] = -(far + near) / (far - near), -2 * far * near / (far - near)
    p[3, 2] = -1.0
    return Camera(mv, p, (0, 0, int(width), int(height)))


def is_perspective(camera: Camera) -> bool:
    pr = np.asarray(camera.projection, np.float64)
    return not (abs(pr[3, 3] - 1.0) < 1e-12 and np.all(np.abs(pr[3, :3]) < 1e-12))


def ray_maps(camera: Camera, origin=None) -> tuple[np.ndarray, np.ndarray]:
    """Ray origins ``e`` and unit directions ``r`` (model coordinates) of every pixel.

    ``origin`` (float64 (3,), optional) is subtracted from ``e`` (the maps' coordinates,
    :attr:`CellTextures.origin`).

    Orthographic cameras: ``e`` on the near plane through the pixel centre, ``r`` the view
    direction (as :func:`celproj.reference.pixel_rays`). Perspective cameras: ``e`` the eye
    point (the report's), ``r`` towards the pixel centre on the near plane.

    Returns
    -------
    origins, directions : float64 (H, W, 3)
        Rows bottom to top, pixel ``(x, y)`` at ``[y, x]``.
    """
    mv = np.asarray(camera.modelview, np.float64)
    pr = np.asarray(camera.projection, np.float64)
    vx, vy, vw, vh = (int(v) for v in camera.viewport)
    inv = np.linalg.inv(pr @ mv)
    xn = 2.0 * (np.arange(vw) + 0.5) / vw - 1.0
    yn = 2.0 * (np.arange(vh) + 0.5) / vh - 1.0

    def unproject(zn):
        ndc = np.empty((vh, vw, 4))
        ndc[..., 0], ndc[..., 1], ndc[..., 2], ndc[..., 3] = xn[None, :], yn[:, None], zn, 1.0
        o = ndc @ inv.T
        return o[..., :3] / o[..., 3:4]

    near, far = unproject(-1.0), unproject(1.0)
    if is_perspective(camera):
        eye = np.linalg.inv(mv) @ np.array([0.0, 0.0, 0.0, 1.0])
        origins = np.broadcast_to(eye[:3] / eye[3], near.shape).copy()
        d = near - origins
    else:
        origins = near
        d = far - near
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    if origin is not None:
        origins = origins - np.asarray(origin, np.float64).reshape(3)
    return np.ascontiguousarray(origins), np.ascontiguousarray(d)


def boundary_edge_neighbours(tri: np.ndarray) -> np.ndarray:
    """For each edge ``j`` (vertex ``j`` to ``j + 1``) of each boundary triangle, the boundary
    triangle on the other side of it.

    Parameters
    ----------
    tri : int64 (n_b, 3)
        Vertex indices of the boundary triangles.

    Returns
    -------
    int64 (n_b, 3)
        -1 where no other boundary triangle, or more than one (a non-manifold edge), has it.
    """
    tri = np.asarray(tri, np.int64)
    nb = tri.shape[0]
    a, b = tri, np.roll(tri, -1, axis=1)
    lo, hi = np.minimum(a, b).ravel(), np.maximum(a, b).ravel()
    key = lo * (int(tri.max(initial=0)) + 1) + hi
    order = np.argsort(key, kind="stable")
    k = key[order]
    out = np.full(3 * nb, -1, np.int64)
    # an edge shared by exactly two triangles: equal neighbours in the sorted keys, and not a
    # third one on either side
    pair = np.flatnonzero(k[1:] == k[:-1])
    if pair.size:
        lone = np.ones(pair.size, bool)
        lone &= (pair == 0) | (k[np.maximum(pair - 1, 0)] != k[pair])
        lone &= (pair + 2 >= k.size) | (k[np.minimum(pair + 2, k.size - 1)] != k[pair])
        i, j = order[pair[lone]], order[pair[lone] + 1]
        out[i], out[j] = j // 3, i // 3
    return out.reshape(nb, 3)


def widened_boundary(tex: CellTextures, camera: Camera, delta: float,
                     max_miter: float = 8.0) -> np.ndarray:
    """The boundary triangles of ``tex`` with their fold edges moved outwards by ``delta``
    pixels in window space, in their own planes (the positions step 1 draws).

    The rasterizer decides coverage with vertices snapped to its subpixel grid, the rays of
    :func:`ray_maps` go through the exact pixel centres. Where two front-facing boundary
    faces meet, a pixel centre that the snapping moves across their edge is covered by the
    other face, but at a *fold* - a reflex edge of the boundary between a front-facing and a
    back-facing face - nothing else covers it: the ray leaves the mesh through the
    back-facing face just before the edge and should re-enter through the front-facing one
    just after it, and without the entry it loses the whole rest of its path. (At a convex
    silhouette the same miss loses a chord of the snapping's length, a negligible part.)
    Moving the fold edges of the front-facing face outwards by more than the snapping can
    move an edge makes its rasterization cover every pixel centre the exact face covers. The
    pixels it covers in addition have rays that pass the reflex edge inside the mesh, so
    their fragments are behind the nearer entry of step 1 (depth test LESS) or not beyond the
    ray's last point on re-entry (enter_cell.fp kills them): they change nothing. Other edges
    are left as they are (widening every edge would let a face steal pixels just outside its
    silhouette from the true entry behind it). The fragment program intersects the ray with
    the face's plane, so the entry point does not depend on the triangle's outline.

    Parameters
    ----------
    tex : CellTextures
        ``boundary_positions`` float32 (3 n_b, 3) in the maps' coordinates and
        ``boundary_edges`` (:func:`boundary_edge_neighbours`).
    camera : Camera
        Its modelview is applied to ``x + tex.origin`` (as step 1's LoadMatrixf).
    delta : float
        Pixels a fold edge moves outwards.
    max_miter : float
        A vertex moves at most ``max_miter * delta`` (the corner of a thin triangle is cut
        there, so coverage of pixel centres within ``delta`` of such a corner is not
        guaranteed).

    Returns
    -------
    float32 (3 n_b, 3)
        Triangles with a clip w <= 0 at a vertex or without area in window space, and
        triangles without a fold edge, are returned as they were.
    """
    p = np.asarray(tex.boundary_positions, np.float64).reshape(-1, 3, 3)
    nbr = tex.boundary_edges
    if nbr is None:
        # a CellTextures made without it: shared vertices have identical positions
        _, inv = np.unique(np.asarray(tex.boundary_positions), axis=0, return_inverse=True)
        nbr = boundary_edge_neighbours(inv.reshape(-1, 3))
    shift = np.eye(4)
    shift[:3, 3] = tex.origin
    M = np.asarray(camera.projection, np.float64) @ np.asarray(camera.modelview, np.float64) \
        @ shift
    vw, vh = float(camera.viewport[2]), float(camera.viewport[3])
    clip = np.concatenate([p, np.ones(p.shape[:2] + (1,))], -1) @ M.T       # (n, 3, 4)
    cw = clip[..., 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[..., :3] / cw[..., None]
    xy = np.stack([(ndc[..., 0] + 1) * 0.5 * vw, (ndc[..., 1] + 1) * 0.5 * vh], -1)
    a, b, c = xy[:, 0], xy[:, 1], xy[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    ok = np.all(cw > 0, axis=1) & np.isfinite(area)
    front = ok & (area > 1e-12)
    back = ok & (area < -1e-12)
    # fold edges: front-facing here, back-facing across the edge, and reflex (the far vertex
    # of the other face lies outside this face's plane)
    nrm3 = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    size = np.linalg.norm(nrm3, axis=1)
    other = np.where(nbr >= 0, nbr, 0)
    fold = front[:, None] & (nbr >= 0) & back[other]
    j0 = np.arange(3)
    ea, eb = p[:, j0], p[:, (j0 + 1) % 3]                                   # (n, 3, 3)
    q = p[other]                                                            # (n, 3, 3, 3)
    # the other face's vertex that is on neither end of the edge
    dist = np.minimum(np.linalg.norm(q - ea[:, :, None], axis=-1),
                      np.linalg.norm(q - eb[:, :, None], axis=-1))          # (n, 3, 3)
    far = q[np.arange(len(p))[:, None], j0[None, :], np.argmax(dist, axis=-1)]
    height = np.einsum("ij,ikj->ik", nrm3, far - ea)
    fold &= height > 1e-9 * size[:, None] * np.sqrt(size)[:, None]
    move_any = np.any(fold, axis=1)
    out = p.copy()
    if not move_any.any():
        return out.reshape(-1, 3).astype(np.float32)
    d = np.roll(xy, -1, axis=1) - xy                     # edge j: vertex j -> j + 1
    with np.errstate(divide="ignore", invalid="ignore"):
        n2 = np.stack([d[..., 1], -d[..., 0]], -1)       # outward for counter-clockwise
        n2 /= np.linalg.norm(n2, axis=-1, keepdims=True)
    off = np.where(fold, float(delta), 0.0)
    inv = np.linalg.inv(M)
    for k in range(3):
        ein, eout = (k - 1) % 3, k                      # the edges that meet at vertex k
        A = np.stack([n2[:, ein], n2[:, eout]], 1)      # (n, 2, 2)
        rhs = np.stack([off[:, ein], off[:, eout]], 1)
        det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            mv = np.stack([(rhs[:, 0] * A[:, 1, 1] - rhs[:, 1] * A[:, 0, 1]) / det,
                           (A[:, 0, 0] * rhs[:, 1] - A[:, 1, 0] * rhs[:, 0]) / det], -1)
        ln = np.linalg.norm(mv, axis=-1, keepdims=True)
        cap = max_miter * float(delta)
        with np.errstate(divide="ignore", invalid="ignore"):
            mv = np.where(ln > cap, mv * (cap / ln), mv)
        sel = move_any & np.all(np.isfinite(mv), axis=1) & (ln[:, 0] > 0)
        qx = xy[:, k] + mv
        # window z is affine in window x, y over a plane (in perspective too): the moved
        # vertex's barycentric coordinates give its depth; then unproject
        with np.errstate(divide="ignore", invalid="ignore"):
            wa = ((b[:, 0] - qx[:, 0]) * (c[:, 1] - qx[:, 1]) -
                  (b[:, 1] - qx[:, 1]) * (c[:, 0] - qx[:, 0])) / area
            wb = ((c[:, 0] - qx[:, 0]) * (a[:, 1] - qx[:, 1]) -
                  (c[:, 1] - qx[:, 1]) * (a[:, 0] - qx[:, 0])) / area
        z = wa * ndc[:, 0, 2] + wb * ndc[:, 1, 2] + (1.0 - wa - wb) * ndc[:, 2, 2]
        nd = np.stack([qx[:, 0] / vw * 2 - 1, qx[:, 1] / vh * 2 - 1, z, np.ones(len(z))], -1)
        h = nd @ inv.T
        with np.errstate(divide="ignore", invalid="ignore"):
            x = h[:, :3] / h[:, 3:4]
        sel &= np.all(np.isfinite(x), axis=1)
        out[sel, k] = x[sel]
    return out.reshape(-1, 3).astype(np.float32)
