"""Multi-pass ray casting in tetrahedral meshes on emulated programmable pixel shading.

The ray caster of Kraus's technical report (seed 000), built as the report sketches it and run
on the emulated GL: ARB_fragment_program 1.0 programs (``programs/kraus2002/*.fp``), float
textures (ATI_texture_float ``RGBA_FLOAT32_ATI``), a float render target (NV_float_buffer) with
auxiliary colour buffers, CopyTexSubImage2D as the render-to-texture, an occlusion query
(ARB_occlusion_query) for "whether any new intersection points have been computed", and the
context's early depth test for rays that have left the mesh.

>>> from celproj import generators, raycast
>>> res = raycast.render_raycast(generators.box(3), size=(64, 64))   # doctest: +SKIP
>>> res.stats["raycast"]["passes"]                                   # doctest: +SKIP

Data (the report's Table 1), built once per mesh by :func:`encode_mesh`:

* constant 3D textures of ``W x H x 4`` texels, cell ``t`` at column ``t mod W``, row
  ``t div W`` (the cell index "encoded in two texture coordinates"), face ``i`` on the third
  axis: vertices ``v_{t,i}``, face normals ``n_{t,i}``, neighbour data (``a_{t,i}`` over two
  components, ``f_{t,i}``), the linear scalar function ``(g_t, g^_t)``; faces in the seed
  convention (vertex ``v_{t,i}`` lies in face ``i``; :mod:`celproj.connectivity`);
* per-ray RECT textures of the window's size: ray origins ``e`` and directions ``r`` (constant
  per view), the entered cells ``(t_col, t_row, f, flag)``, two intersection-point maps
  ``(lambda, s, face, 0)`` (previous and new) and a copy of the accumulated colour.

A frame (:func:`render_raycast`):

1. clear the maps; draw the front-facing boundary faces with ``enter_cell.fp`` (depth test
   LESS: the nearest; fold edges moved out by two subpixel units, :func:`widened_boundary`,
   so that no entry just after a reflex edge is lost to the vertex snapping), then
   ``enter_point.fp`` over the window;
2. ``advance.fp`` (under an occlusion query): the exit point of the entered cell;
3. ``composite.fp``: the pre-integrated segment between the previous and the new point,
   blended front to back; ``update_cell.fp``: the neighbour entered (and early ray
   termination); with the early depth test, ``mask_dead.fp`` marks the stopped rays in the
   depth buffer;
4. repeat from 2 until no ray advanced (the query counts 0), the pass limit or the time limit;
   with re-entry on (non-convex meshes), restart the rays that left the mesh at the next
   boundary face behind their exit (``enter_cell.fp`` again, which peels the boundary faces in
   depth order) and go on.

Every rendering pass draws into one auxiliary buffer of the float render target and is copied
into its texture (CopyTexSubImage2D), so a pass reads what the previous one wrote; killed
fragments leave the buffer as it was. See docs/ray_casting.md.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from gpuemu import gl

from .camera import Camera, look_rotation
from .mesh import TetMesh
from .render import RenderError

__all__ = ["CellTextures", "encode_mesh", "ray_maps", "perspective_camera", "render_raycast", "widened_boundary",
           "boundary_edge_neighbours",
           "PROGRAMS", "load_programs", "RaycastError", "UNITS", "BIG", "decode_cells",
           "RaycastFrame", "add_arguments", "options_from_args", "render_for_path"]

#: The programs, in the order of a frame.
PROGRAMS = ("enter_cell", "enter_point", "advance", "composite", "update_cell", "mask_dead")

#: Texture image units of the maps (the same binding for every program).
UNITS = {"vertices": 0, "normals": 1, "neighbours": 2, "scalar": 3, "origins": 4,
         "directions": 5, "cells": 6, "points_prev": 7, "points_new": 8, "accum": 9,
         "table": 10}

#: The report's "appropriately large number" for faces that cannot be the exit.
BIG = 1.0e30
#: MAX_3D_TEXTURE_SIZE of the emulated GL: at most 512 x 512 cells (262,144).
MAX_CELL_TEXTURE = 512

# Auxiliary buffers of the float render target.
_AUX_POINTS, _AUX_CELLS, _AUX_ACCUM = gl.AUX0, gl.AUX1, gl.AUX2
# Flags of the entered-cells map.
ALIVE, LEFT, TERMINATED, STUCK = 1.0, -1.0, -2.0, -3.0
#: Steps in a row without progress after which a ray is stopped as stuck (update_cell.fp).
STUCK_STEPS = 16


class RaycastError(RenderError):
    """Bad arguments for the ray caster (a RenderError: the CLI's exit status 2)."""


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
    # float64 before float32 (as celproj.attributes does for the cell projection): float32
    # positions near 1e6 keep 0.0625, raw scalars 1 + 1e-9 s keep nothing of s.
    org = (np.asarray(mesh.bounds, np.float64).mean(axis=0) if origin is None else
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
    b = np.asarray(bounds, np.float64).reshape(2, 3)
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


# ------------------------------------------------------------------------------ programs
_PROGRAM_CACHE: dict = {}


def load_programs(limits: str | None = None) -> dict:
    """The assembled programs by name (cached per limits profile).

    Raises
    ------
    gpuemu.ProgramError
        If a program does not assemble under ``limits`` (e.g. ``"minimum"``: two texture
        image units).
    """
    from gpuemu import arbfp, programs

    key = limits or "radeon9700"
    hit = _PROGRAM_CACHE.get(key)
    if hit is None:
        hit = {n: arbfp.assemble(programs.read(f"kraus2002/{n}.fp"), f"kraus2002/{n}.fp",
                                 limits=key) for n in PROGRAMS}
        _PROGRAM_CACHE[key] = hit
    return hit


# ------------------------------------------------------------------------------ the frame
@dataclass
class RaycastFrame:
    """What a per-pass callback sees (``on_pass(frame)`` after each pass of steps 2-3).

    Attributes
    ----------
    passes : int
        Passes of steps 2-3 done so far.
    alive : int
        Rays that computed a new intersection in this pass (the occlusion query).
    elapsed : float
        Seconds since the frame started.
    """

    passes: int
    alive: int
    elapsed: float
    _ctx: object = field(repr=False, default=None)

    def image(self) -> np.ndarray:
        """The accumulated image so far: float32 (H, W, 4) premultiplied RGBA, GL order
        (row 0 at the bottom), read from the accumulation buffer (ReadPixels)."""
        ctx = self._ctx
        ctx.ReadBuffer(_AUX_ACCUM)
        return ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.RGBA, gl.FLOAT)

    def cells(self) -> np.ndarray:
        """The entered-cells map: float32 (H, W, 4) ``(t_col, t_row, f, flag)``."""
        ctx = self._ctx
        ctx.ReadBuffer(_AUX_CELLS)
        return ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.RGBA, gl.FLOAT)


def _table_texels(table) -> np.ndarray:
    """(n_l, n_s, n_s, 4) float32 texels: width s_f, height s_b, depth l."""
    return np.ascontiguousarray(np.transpose(table.data, (2, 1, 0, 3)), np.float32)


def _check_pow2(name, v, lo, hi):
    if not (lo <= int(v) <= hi) or int(v) & (int(v) - 1):
        raise RaycastError(f"{name} must be a power of two between {lo} and {hi} (TEXTURE_3D), "
                           f"got {v}")


def render_raycast(mesh=None, *, camera: Camera | None = None, size=(256, 256),
                   view=(30.0, 20.0), zoom: float = 1.0, perspective: float | None = None,
                   tf=None, model: str = "ea", table_size: int = 64,
                   length_size: int | None = None, table_format: str = "rgba8",
                   max_passes: int | None = None, time_limit: float | None = None,
                   opacity_threshold: float | None = None, reentry: bool = True,
                   early_depth_test: bool = True, conservative_entry: bool = True,
                   engine: str = "fused", limits: str | None = None, cells_per_row: int | None = None,
                   on_pass=None, scalar: str | None = None, encoded: CellTextures | None = None):
    """Render a tetrahedral mesh by multi-pass ray casting on the emulated GL.

    Parameters
    ----------
    mesh : TetMesh, path or None
        None: the default scene (as :func:`celproj.render.render`).
    camera : Camera, optional
        Orthographic or perspective matrices and the viewport (overrides size/view/zoom).
    size : (int, int) or "WxH"
    view : (azimuth, elevation)
    zoom : float
    perspective : float, optional
        Vertical field of view in degrees: a perspective camera (:func:`perspective_camera`)
        instead of :meth:`Camera.orbit`'s orthographic one.
    tf : TransferFunction, preset name or ParaView JSON, optional
    model : {"ea"}
        Emission-absorption (the only model composited front to back here).
    table_size, length_size : int
        Pre-integration table nodes per scalar axis and along the length axis (powers of
        two; ``celproj.preintegration.build_table``, nodes on the texel centres).
    table_format : {"rgba8", "float32"}
        Texture format of the table: RGBA8 as the 2002 hardware filtered 3D textures (the
        cell projection's), or RGBA_FLOAT32_ATI (filtered by the emulator; the cards of 2002
        did not filter float textures).
    max_passes : int, optional
        Stop after this many passes of steps 2-3 (the report's pass limit).
    time_limit : float, optional
        Stop when this many seconds (wall clock of the emulation) have passed since the frame
        started (the report's constant-frame-rate stop), checked after each pass.
    opacity_threshold : float, optional
        Early ray termination: stop rays whose accumulated opacity reaches this (e.g. 0.99);
        None: off (every ray runs to the end of the mesh).
    reentry : bool
        Restart rays that left a non-convex mesh at the next boundary face (beyond the
        report, which notes that re-entry breaks its scheme); False: the report's scheme.
    early_depth_test : bool
        Mask stopped rays in the depth buffer and let the context test depth before shading.
    conservative_entry : bool
        Draw the boundary faces of step 1 (and re-entry) with their fold edges moved out by
        two subpixel units (:func:`widened_boundary`), so that a ray that re-enters the mesh
        just after a reflex edge of the boundary gets its entry also where the snapped
        rasterization leaves the pixel centre just outside the face; False: the faces as
        they are (such a ray is not restarted and misses the rest of the mesh).
    engine : {"fused", "numba", "numpy"}
        Executors of the context and of the fragment programs (bit-identical images).
    limits : str, optional
        ARB_fragment_program limits profile (default ``"radeon9700"``).
    cells_per_row : int, optional
        Width of the cell textures (:func:`encode_mesh`).
    on_pass : callable(RaycastFrame), optional
        Called after every pass of steps 2-3 (e.g. to record the image after k passes).
    scalar : str, optional
        Point field to render.
    encoded : CellTextures, optional
        A prepared :func:`encode_mesh` of ``mesh`` (reused across frames).

    Returns
    -------
    celproj.render.RenderResult
        ``pixels`` float32 (H, W, 4) premultiplied RGBA, row 0 at the bottom;
        ``stats["raycast"]``: passes, rendering passes, rays alive per pass, instructions
        executed per program, stop reason, re-entry rounds.
    """
    from gpuemu import Context

    from .preintegration import build_table
    from .render import RenderResult, _size, default_tf, load_mesh, load_tf

    t_start = time.perf_counter()
    times = {}
    if isinstance(mesh, TetMesh) and scalar is None:
        m = mesh
    else:
        m = load_mesh(mesh, scalar)
    if model not in ("ea", "emission_absorption"):
        raise RaycastError(f"the ray caster composites emission-absorption only (model 'ea'), "
                           f"got {model!r}")
    if engine not in ("fused", "numba", "numpy"):
        raise RaycastError(f"engine must be 'fused', 'numba' or 'numpy', got {engine!r}")
    if table_format not in ("rgba8", "float32"):
        raise RaycastError(f"table_format must be 'rgba8' or 'float32', got {table_format!r}")
    if max_passes is not None and int(max_passes) < 0:
        raise RaycastError(f"max_passes must be >= 0, got {max_passes}")
    if time_limit is not None and not float(time_limit) >= 0:
        raise RaycastError(f"time_limit must be >= 0 seconds, got {time_limit}")
    _check_pow2("table size", table_size, 2, 512)
    n_l = int(length_size or table_size)
    _check_pow2("length size", n_l, 2, 512)

    if camera is None:
        w, h = _size(size)
        az, el = (float(v) for v in view)
        if perspective is not None:
            cam = perspective_camera(m.bounds, w, h, az, el, float(perspective))
            if zoom != 1.0:
                cam.projection = cam.projection @ np.diag([zoom, zoom, 1.0, 1.0])
        else:
            cam = Camera.orbit(m.bounds, w, h, az, el, zoom)
    else:
        cam = camera if isinstance(camera, Camera) else Camera.load(camera)
    vx, vy, w, h = (int(v) for v in cam.viewport)
    if (vx, vy) != (0, 0):
        raise RaycastError("the ray caster renders the viewport at the window origin")
    if not (1 <= w <= 4096 and 1 <= h <= 4096):
        raise RaycastError(f"size must be at most 4096x4096 (MAX_RECTANGLE_TEXTURE_SIZE), "
                           f"got {w}x{h}")
    tf_obj = load_tf(tf, m) if tf is not None else default_tf(m)

    t0 = time.perf_counter()
    tex = encoded if encoded is not None else \
        encode_mesh(m, cells_per_row, s_range=tf_obj.domain)
    times["encode"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    table = build_table(tf_obj, "emission_absorption", n_s=int(table_size), n_l=n_l,
                        l_max=tex.l_max, s_range=tf_obj.domain)
    times["table"] = time.perf_counter() - t0
    progs = load_programs(limits)

    # ---- the context: a float render target with three auxiliary buffers
    t0 = time.perf_counter()
    ctx = Context(w, h, color="float_nv", depth=True, aux_buffers=3, engine=engine,
                  early_depth_test=bool(early_depth_test))
    ctx.Viewport(0, 0, w, h)
    names = {k: int(v) for k, v in zip(UNITS, ctx.GenTextures(len(UNITS)))}

    def image3d(unit, name, texels, internal, filt):
        ctx.ActiveTexture(gl.TEXTURE0 + unit)
        ctx.BindTexture(gl.TEXTURE_3D, name)
        d, hh, ww = texels.shape[:3]
        ctx.TexImage3D(gl.TEXTURE_3D, 0, internal, ww, hh, d, 0, gl.RGBA, gl.FLOAT, texels)
        for p, v in ((gl.TEXTURE_MIN_FILTER, filt), (gl.TEXTURE_MAG_FILTER, filt),
                     (gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE), (gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE),
                     (gl.TEXTURE_WRAP_R, gl.CLAMP_TO_EDGE)):
            ctx.TexParameteri(gl.TEXTURE_3D, p, v)

    def rect(unit, name, texels):
        ctx.ActiveTexture(gl.TEXTURE0 + unit)
        ctx.BindTexture(gl.TEXTURE_RECTANGLE_NV, name)
        ctx.TexImage2D(gl.TEXTURE_RECTANGLE_NV, 0, gl.RGBA_FLOAT32_ATI, w, h, 0, gl.RGBA,
                       gl.FLOAT, texels)
        for p in (gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER):
            ctx.TexParameteri(gl.TEXTURE_RECTANGLE_NV, p, gl.NEAREST)

    for key in ("vertices", "normals", "neighbours", "scalar"):
        image3d(UNITS[key], names[key], getattr(tex, key), gl.RGBA_FLOAT32_ATI, gl.NEAREST)
    image3d(UNITS["table"], names["table"], _table_texels(table),
            gl.RGBA8 if table_format == "rgba8" else gl.RGBA_FLOAT32_ATI, gl.LINEAR)
    origins, dirs = ray_maps(cam, tex.origin)

    def four(a):
        return np.concatenate([a, np.zeros(a.shape[:2] + (1,))], -1).astype(np.float32)

    rect(UNITS["origins"], names["origins"], four(origins))
    rect(UNITS["directions"], names["directions"], four(dirs))
    cleared_cells = np.full((h, w, 4), -1.0, np.float32)           # no cell, flag -1 (outside)
    cleared_points = np.zeros((h, w, 4), np.float32)
    cleared_points[..., 0] = -BIG
    cleared_points[..., 2] = -1.0
    rect(UNITS["cells"], names["cells"], cleared_cells)
    rect(UNITS["points_prev"], names["points_prev"], cleared_points)
    rect(UNITS["points_new"], names["points_new"], cleared_points)
    rect(UNITS["accum"], names["accum"], np.zeros((h, w, 4), np.float32))
    ping = [names["points_prev"], names["points_new"]]    # [previous, new]: swapped per pass

    # ---- program parameters (env, shared by all programs)
    env = np.zeros((8, 4), np.float32)
    env[0] = (1.0 / tex.width, 1.0 / tex.height, 0.0, 0.0)
    for i in range(4):
        env[1 + i] = (0.5 / tex.width, 0.5 / tex.height, (i + 0.5) / 4.0, 0.0)
    # The maps hold sn = (s - lo) / ds; the table's texel coordinate of s is
    # ((s - s0) (ns - 1) / (s1 - s0) + 0.5) / ns = a sn + b (in float64: exactly the
    # [0, 1] -> texel-centre mapping when (lo, hi) is the table's range).
    s0, s1 = (float(v) for v in table.s_range)
    ns = table.n_s
    lo, ds = float(tex.s_range[0]), tex.s_scale
    a_s = (ns - 1) * ds / ((s1 - s0) * ns)
    env[5] = (a_s, ((lo - s0) * (ns - 1) / (s1 - s0) + 0.5) / ns,
              (n_l - 1) / (table.l_max * n_l), 0.5 / n_l)
    thr = 2.0 if opacity_threshold is None else float(opacity_threshold)
    env[6] = (thr, BIG, 1e-6 * tex.l_max, float(STUCK_STEPS))
    # The float render target (NV_float_buffer) keeps result.color unclamped: the [0, 1]
    # clamp of ARB_fragment_program 3.11.4.4 is the fixed-point buffers' conversion. None of
    # the programs writes result.depth, so the context may test depth before shading.
    # the programs' own (staged) kernels: Numba's behind the fused engine
    shaders = {k: fp.bind(env=env, engine="numba" if engine == "fused" else engine,
                          clamp_color=False) for k, fp in progs.items()}
    n_instr = {k: len(fp.program.instructions) for k, fp in progs.items()}

    # The boundary faces are in the maps' coordinates (x - origin): the translation is
    # folded into the modelview in float64 before LoadMatrixf.
    shift = np.eye(4)
    shift[:3, 3] = tex.origin
    mvp_rows = (np.asarray(cam.projection, np.float64).T.ravel(),
                (np.asarray(cam.modelview, np.float64) @ shift).T.ravel())
    quad_xy = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float32)
    # Step 1 rasterizes the boundary faces with their fold edges moved out by two subpixel
    # units (widened_boundary: no pixel centre a face covers is lost to the vertex snapping
    # at a reflex edge between a front- and a back-facing boundary face).
    entry_positions = (widened_boundary(tex, cam, 2.0 / (1 << ctx.subpixel_bits))
                       if conservative_entry else tex.boundary_positions)
    query = int(ctx.GenQueriesARB(1)[0])
    instr = {k: 0 for k in PROGRAMS}
    shaded = {k: 0 for k in PROGRAMS}
    counts = {"rendering_passes": 0, "copies": 0}

    def use_camera(on: bool):
        ctx.MatrixMode(gl.PROJECTION)
        if on:
            ctx.LoadMatrixf(mvp_rows[0])
        else:
            ctx.LoadIdentity()
        ctx.MatrixMode(gl.MODELVIEW)
        if on:
            ctx.LoadMatrixf(mvp_rows[1])
        else:
            ctx.LoadIdentity()

    def run_pass(name, buffer, *, z=0.0, boundary=False, counted=False):
        ctx.set_fragment_shader(shaders[name])
        ctx.DrawBuffer(buffer)
        if counted:
            ctx.BeginQueryARB(gl.SAMPLES_PASSED_ARB, query)
        if boundary:
            st = ctx.draw(gl.TRIANGLES, entry_positions,
                          texcoord={0: tex.boundary_cell, 1: tex.boundary_plane})
        else:
            q = np.zeros((4, 3), np.float32)
            q[:, :2] = quad_xy
            q[:, 2] = z
            st = ctx.draw(gl.QUADS, q)
        n = 0
        if counted:
            ctx.EndQueryARB(gl.SAMPLES_PASSED_ARB)
            n = int(ctx.GetQueryObjectuivARB(query, gl.QUERY_RESULT_ARB))
        k = int(st.counters.get("shaded", 0))
        shaded[name] += k
        instr[name] += k * n_instr[name]
        counts["rendering_passes"] += 1
        return n

    def copy(buffer, unit, name):
        ctx.ReadBuffer(buffer)
        ctx.ActiveTexture(gl.TEXTURE0 + unit)
        ctx.BindTexture(gl.TEXTURE_RECTANGLE_NV, name)
        ctx.CopyTexSubImage2D(gl.TEXTURE_RECTANGLE_NV, 0, 0, 0, 0, 0, w, h)
        counts["copies"] += 1

    def bind_points():
        for unit, name in ((UNITS["points_prev"], ping[0]), (UNITS["points_new"], ping[1])):
            ctx.ActiveTexture(gl.TEXTURE0 + unit)
            ctx.BindTexture(gl.TEXTURE_RECTANGLE_NV, name)

    def clear_buffer(buffer, value):
        ctx.DrawBuffer(buffer)
        ctx.ClearColor(*value)
        ctx.Clear(gl.COLOR_BUFFER_BIT)

    def mask_stopped():
        """Depth 0 where a ray has stopped (window depth 0 rectangle, LESS, writes)."""
        if not early_depth_test:
            return
        ctx.Enable(gl.DEPTH_TEST)
        ctx.DepthFunc(gl.LESS)
        ctx.DepthMask(True)
        run_pass("mask_dead", gl.NONE, z=-1.0)
        ctx.DepthMask(False)

    def enter(counted: bool) -> int:
        """enter_cell over the front-facing boundary faces (nearest beyond each ray's last
        point), then enter_point over the window; returns the rays (re)started."""
        use_camera(True)
        ctx.Enable(gl.CULL_FACE)
        ctx.CullFace(gl.BACK)
        ctx.FrontFace(gl.CCW)
        ctx.Enable(gl.DEPTH_TEST)
        ctx.DepthFunc(gl.LESS)
        ctx.DepthMask(True)
        ctx.ClearDepth(1.0)
        ctx.Clear(gl.DEPTH_BUFFER_BIT)
        run_pass("enter_cell", _AUX_CELLS, boundary=True)
        ctx.Disable(gl.CULL_FACE)
        use_camera(False)
        copy(_AUX_CELLS, UNITS["cells"], names["cells"])
        # The boundary depths are not a mask: enter_point runs without the depth test. It
        # kills the rays without an entered cell, so its query counts the rays (re)started
        # (enter_cell's count would include farther faces drawn before nearer ones).
        ctx.Disable(gl.DEPTH_TEST)
        started = run_pass("enter_point", _AUX_POINTS, counted=counted)
        copy(_AUX_POINTS, UNITS["points_prev"], ping[0])
        ctx.Clear(gl.DEPTH_BUFFER_BIT)
        mask_stopped()
        return started

    # ---- step 1
    bind_points()
    clear_buffer(_AUX_CELLS, (-1.0, -1.0, -1.0, -1.0))
    clear_buffer(_AUX_POINTS, (-BIG, 0.0, -1.0, 0.0))
    clear_buffer(_AUX_ACCUM, (0.0, 0.0, 0.0, 0.0))
    for unit, name in ((UNITS["accum"], names["accum"]),):
        copy(_AUX_ACCUM, unit, name)
    entered = enter(counted=True)
    times["setup"] = time.perf_counter() - t_start
    alive_per_pass = []
    reentered = [entered]
    passes = 0
    stop = None
    t_loop = time.perf_counter()
    while True:
        if max_passes is not None and passes >= int(max_passes):
            stop = "pass limit"
            break
        if time_limit is not None and time.perf_counter() - t_start >= float(time_limit):
            stop = "time limit"
            break
        bind_points()
        depth_on = bool(early_depth_test)
        if depth_on:
            ctx.Enable(gl.DEPTH_TEST)
            ctx.DepthFunc(gl.LESS)
            ctx.DepthMask(False)
        else:
            ctx.Disable(gl.DEPTH_TEST)
        # step 2, first pass: the next intersection, counted by the occlusion query
        n_adv = run_pass("advance", _AUX_POINTS, counted=True)
        if n_adv == 0:
            # No ray computed a new intersection: the frame is complete, unless rays that
            # left a non-convex mesh enter it again further on.
            if reentry and not tex.convex:
                started = enter(counted=True)
                if started:
                    reentered.append(started)
                    continue
            stop = "complete"
            break
        passes += 1
        alive_per_pass.append(n_adv)
        copy(_AUX_POINTS, UNITS["points_new"], ping[1])
        # step 3: composite the segment front to back
        run_pass("composite", _AUX_ACCUM)
        copy(_AUX_ACCUM, UNITS["accum"], names["accum"])
        # step 2, second pass: the cell entered at the new point
        run_pass("update_cell", _AUX_CELLS)
        copy(_AUX_CELLS, UNITS["cells"], names["cells"])
        mask_stopped()
        ping.reverse()
        if on_pass is not None:
            on_pass(RaycastFrame(passes, n_adv, time.perf_counter() - t_start, ctx))
    times["passes"] = time.perf_counter() - t_loop
    ctx.ReadBuffer(_AUX_ACCUM)
    pixels = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)
    # For the statistics only (the frame itself needs no read-back): how the rays ended.
    ctx.ReadBuffer(_AUX_CELLS)
    flags = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)[..., 3]
    ctx.ReadBuffer(_AUX_POINTS)
    hit = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)[..., 0] > -0.5 * BIG
    ended = {"unfinished": int(np.count_nonzero(flags == ALIVE)),
             "left_mesh": int(np.count_nonzero((flags == LEFT) & hit)),
             "terminated": int(np.count_nonzero(flags == TERMINATED)),
             "stuck": int(np.count_nonzero(flags == STUCK)),
             "missed": int(np.count_nonzero(~hit))}
    if ctx.GetError():
        raise RaycastError("GL error: " + "; ".join(str(e) for e in ctx.error_log))
    times["total"] = time.perf_counter() - t_start
    stats = {
        "settings": {"mesh": m.name or "TetMesh", "scalar": m.scalar_name, "path": "raycast",
                     "model": "ea", "tf": getattr(tf_obj, "name", None), "size": f"{w}x{h}",
                     "view": None if camera is not None else [float(v) for v in view],
                     "zoom": float(zoom), "perspective": perspective,
                     "table_size": int(table_size), "length_size": n_l,
                     "table_format": table_format, "max_passes": max_passes,
                     "time_limit": time_limit, "opacity_threshold": opacity_threshold,
                     "reentry": bool(reentry), "early_depth_test": bool(early_depth_test),
                     "conservative_entry": bool(conservative_entry),
                     "engine": engine, "limits": limits or "radeon9700",
                     "framebuffer": "float_nv", "camera": cam.to_dict(),
                     "cell_textures": [tex.width, tex.height, 4]},
        "counts": {"cells": int(m.n_cells), "boundary_faces": int(tex.boundary_cell.shape[0] // 3),
                   "rays_entered": int(entered)},
        "raycast": {"passes": passes, "stop": stop, "alive_per_pass": alive_per_pass,
                    "reentry_rounds": len(reentered) - 1, "rays_reentered": reentered[1:],
                    "rendering_passes": counts["rendering_passes"],
                    "copies": counts["copies"], "fragments_shaded": shaded,
                    "instructions_executed": instr,
                    "instructions_total": int(sum(instr.values())),
                    "program_instructions": dict(n_instr),
                    "convex": tex.convex, "rays": ended},
        "times": {k: round(v, 6) for k, v in times.items()},
        "left_out": [] if reentry or tex.convex else
        ["re-entry of rays into the non-convex mesh (reentry=False)"],
        "notes": [],
    }
    if ended["stuck"]:
        stats["notes"].append(f"{ended['stuck']} rays stopped after {STUCK_STEPS} steps in a "
                              "row without progress (running along an edge or grazing a "
                              "boundary face)")
    if opacity_threshold is not None:
        stats["notes"].append(f"early ray termination at accumulated opacity "
                              f"{float(opacity_threshold):g}")
    return RenderResult(np.ascontiguousarray(pixels, np.float32), stats, cam, "float32")


# ------------------------------------------------------------------------------ the CLI path
def add_arguments(parser) -> None:
    """The ``celproj render --path raycast`` options (argparse), next to the common ones."""
    g = parser.add_argument_group("ray casting (--path raycast)")
    g.add_argument("--max-passes", type=int, default=None, metavar="N",
                   help="stop after N passes of steps 2-3 (default: until no ray advances)")
    g.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="stop when the frame has taken SECONDS (constant frame rate)")
    g.add_argument("--opacity-threshold", type=float, default=None, metavar="A",
                   help="early ray termination at accumulated opacity A (default off)")
    g.add_argument("--perspective", type=float, default=None, metavar="FOV",
                   help="perspective camera with this vertical field of view (degrees)")
    g.add_argument("--table-format", default="rgba8", choices=("rgba8", "float32"),
                   help="pre-integration table texture format (default rgba8)")
    g.add_argument("--no-reentry", action="store_true",
                   help="no re-entry into non-convex meshes (the report's scheme)")
    g.add_argument("--no-early-depth", action="store_true",
                   help="no early depth test for stopped rays")


def options_from_args(args) -> dict:
    """:func:`render_raycast` keywords from parsed :func:`add_arguments` options."""
    get = lambda k, d=None: getattr(args, k, d)  # noqa: E731
    return {"max_passes": get("max_passes"), "time_limit": get("time_limit"),
            "opacity_threshold": get("opacity_threshold"), "perspective": get("perspective"),
            "table_format": get("table_format", "rgba8"), "reentry": not get("no_reentry", False),
            "early_depth_test": not get("no_early_depth", False)}


def render_for_path(renderer, *, size=(256, 256), model: str = "ea", tf=None, view=(30.0, 20.0),
                    zoom: float = 1.0, camera=None, table_size: int = 64,
                    length_size: int | None = None, engine: str = "fused", **options):
    """``Renderer.render(path="raycast", ...)``: the ray caster with the cell projection's
    options (the mesh of ``renderer``, size, model, tf, view, zoom, camera, table size,
    engine) plus :func:`render_raycast`'s own (``max_passes``, ``time_limit``, ...). Options
    the ray caster has no use for (``iso``, ``lights``, ``progress``, ``edge_fix``,
    ``precision``, ``batch_cells``, ``ordering``, ``min_texture_size``) are accepted and
    ignored when they are unset, refused otherwise.

    Returns
    -------
    celproj.render.RenderResult
        With ``stats["counts"]`` also giving ``front_faces`` (boundary faces drawn in step 1)
        and ``fragments`` (fragments shaded), as the cell projection's summary prints them.
    """
    ignored = ("iso", "lights", "progress", "edge_fix", "precision", "batch_cells", "ordering",
               "min_texture_size", "model_options")
    own = {k: options.pop(k) for k in list(options) if k not in ignored}
    for k, v in options.items():
        if v not in (None, (), [], {}, False, "off", "auto", 32, 20000, "hardware"):
            raise RaycastError(f"--path raycast does not use {k.replace('_', '-')}")
    if camera is not None and size in (None, (256, 256)):
        size = None
    res = render_raycast(renderer.mesh, camera=camera, size=size or (256, 256), view=view,
                         zoom=zoom, tf=tf, model=model, table_size=table_size,
                         length_size=length_size, engine=engine, **own)
    c = res.stats["counts"]
    c["front_faces"] = c["boundary_faces"]
    c["fragments"] = int(sum(res.stats["raycast"]["fragments_shaded"].values()))
    res.stats["settings"]["mesh"] = getattr(renderer, "mesh_label", res.stats["settings"]["mesh"])
    return res
