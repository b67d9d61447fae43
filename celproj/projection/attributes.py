"""View-independent vertex arrays of the cell projection (slide "Vertex Attributes").

Every face of every tetrahedron becomes one triangle with its own three vertices (the
attributes differ per face, so vertices are not shared). The arrays are built once per mesh
and reused for every view: a view changes only program parameters, the culling of back faces
(GL's CullFace(BACK) keeps the front faces of each cell, since the triangles are wound
counter-clockwise seen from outside) and, where the optical model needs it, the order of cells.

Per vertex ``w_j`` (``idx = j``) of face ``F`` of tetrahedron ``T``:

* ``glVertex4f(vx, vy, vz, a)``: position, and the offset ``a`` of the plane ``n . x = a`` of the
  face of ``T`` opposite ``w_j``;
* ``glColor4f(gx, gy, gz, s)``: gradient of the (mapped) scalar in ``T``; scalar at ``w_j``;
* ``glTexCoord4f(nx, ny, idx, scale)``: x and y of the unit normal of that plane, stored with
  ``nz >= 0`` (``(n, a)`` and ``(-n, -a)`` are the same plane, and the ray parameter does not
  depend on the choice; programs/weiler2002/README.md), and the maximum edge length of ``T``.

The arrays are expanded from a :class:`CellTable` (:func:`build_table`): the float32 values
they hold, per mesh point and per cell, about 70 bytes a cell where the arrays take 576; the
renderer expands each draw's cells only, :func:`build_arrays` every cell.

Scalars are mapped to the pre-integration table's [0, 1] range by ``(s - lo) / (hi - lo)``
(and the gradient by ``1 / (hi - lo)``).

Positions far from the origin (``recentre``): float32 keeps 24 bits, so a mesh of extent 1 at
1e6 from the origin keeps only 0.0625 of its coordinates, and the plane offsets ``a`` cancel
catastrophically in the program's ``(a - n . v) / (n . r)``. As applications of the time did
before uploading, the arrays can be built relative to an ``origin`` ``o`` in float64
(``v - o``, ``a - n . o``), the translation going into the modelview in float64
(:func:`program_parameters`, ``Renderer.render``). :func:`recentre_origin` picks ``o`` on a
power-of-two grid as fine as the mesh's extent, so ``v - o`` is exact in float64 and
coordinates that float32 held exactly (multiples of fine powers of two) stay exact; ``"auto"``
re-centres only where the offset costs more than :data:`RECENTRE_BITS` bits, so meshes near the
origin are drawn with their own coordinates, as the slides' application draws them.

Float32 range: the arrays (and the programs' products of positions, ray parameters, ``1/D``
and gradients) are float32, whose normal numbers span about 1.2e-38 to 3.4e38. :func:`build_arrays`
refuses a mesh whose coordinates (relative to the origin) exceed :data:`FLOAT32_LIMIT` or
whose longest edge ``D`` is below ``1 / FLOAT32_LIMIT``, leaving eight orders of magnitude
for those products, rather than filling the arrays with infinities or flushed zeros.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gpuemu.runtime import jit

from ..mesh.tetmesh import TetMesh

__all__ = ["CellProjectionArrays", "CellTable", "build_table", "build_arrays", "recentre_origin", "recentre_mode",
           "translation", "check_float32_range",
           "VERTICES_PER_CELL", "RECENTRE_BITS", "FLOAT32_LIMIT"]

VERTICES_PER_CELL = 12  # 4 faces x 3 vertices

#: ``recentre="auto"`` re-centres an axis whose offset from the origin exceeds
#: ``2**RECENTRE_BITS`` times the grid step (the power of two at least the mesh's extent), i.e.
#: where float32 positions would lose more than this many of their 24 bits to the offset.
RECENTRE_BITS = 4

#: The largest coordinate (relative to the arrays' origin), and the reciprocal of the smallest
#: longest edge, :func:`build_arrays` accepts (module docstring, "Float32 range").
FLOAT32_LIMIT = 1e30


def check_float32_range(mesh: TetMesh, origin) -> None:
    """Raise ValueError if ``mesh``, relative to ``origin``, does not fit the float32 vertex
    arrays (coordinates beyond :data:`FLOAT32_LIMIT`, or a longest edge below its reciprocal:
    module docstring)."""
    b = mesh.corners - np.asarray(origin, np.float64)
    far = float(np.abs(b).max())
    d = mesh.max_edge_length()
    if not far <= FLOAT32_LIMIT:
        at = ", ".join(f"{float(v):g}" for v in np.asarray(origin).reshape(3))
        raise ValueError(f"coordinates up to {far:.3g} (from the origin ({at})) exceed "
                         f"what the float32 vertex arrays hold ({FLOAT32_LIMIT:g}); scale the "
                         f"mesh down, or render it with path 'reference' (float64)")
    if not d >= 1.0 / FLOAT32_LIMIT:
        raise ValueError(f"the longest cell edge is {d:.3g}, too small for the float32 vertex "
                         f"arrays (at least {1.0 / FLOAT32_LIMIT:g}); scale the mesh up, or "
                         f"render it with path 'reference' (float64)")


def recentre_mode(mode) -> str:
    """The name of a ``recentre`` mode: ``"auto"``, ``"on"`` or ``"off"`` (True / False name
    ``"on"`` / ``"off"``); ValueError for anything else."""
    if mode is True or mode is False:
        return "on" if mode else "off"
    if mode not in ("auto", "on", "off"):
        raise ValueError(f"recentre must be 'auto', 'on' or 'off', got {mode!r}")
    return mode


def recentre_origin(bounds, mode="auto") -> np.ndarray:
    """The float64 origin ``o`` (3,) the vertex arrays are built relative to.

    Parameters
    ----------
    bounds : (2, 3) array_like
        The mesh's bounding box.
    mode : {"auto", "on", "off"} or bool
        ``"off"`` (or False): ``o = 0``. ``"on"`` (or True): the box centre rounded to a
        multiple of ``g``, the smallest power of two at least the box's largest side, per
        axis. ``"auto"``: as ``"on"``, but an axis whose centre lies within
        ``2**RECENTRE_BITS * g`` of 0 keeps ``o = 0`` (the offset costs at most that many bits).

    Raises
    ------
    ValueError
        An unknown mode, or non-finite bounds.
    """
    from ..mesh.tetmesh import as_corner_bounds
    mode = recentre_mode(mode)
    b = as_corner_bounds(bounds)
    if not np.all(np.isfinite(b)):
        raise ValueError("recentre: the mesh bounds are not finite")
    if mode == "off":
        return np.zeros(3)
    extent = float(np.max(b[1] - b[0]))
    step = 2.0 ** math.ceil(math.log2(extent)) if extent > 0 else 1.0
    centre = 0.5 * (b[0] + b[1])
    o = step * np.floor(centre / step + 0.5)
    if mode == "auto":
        o = np.where(np.abs(centre) > step * 2.0 ** RECENTRE_BITS, o, 0.0)
    return o + 0.0                                   # no -0.0


def translation(origin) -> np.ndarray:
    """The float64 4x4 matrix ``T(o)`` that maps array coordinates ``v - o`` back to ``v``."""
    t = np.eye(4)
    t[:3, 3] = np.asarray(origin, np.float64).reshape(3)
    return t


@dataclass(eq=False)
class CellProjectionArrays:
    """Vertex arrays of all faces of all cells.

    Attributes
    ----------
    position : float32 (12 n_cells, 4)
        ``(vx, vy, vz, a)``.
    color : float32 (12 n_cells, 4)
        ``(gx, gy, gz, s)`` of the mapped scalar.
    texcoord : float32 (12 n_cells, 4)
        ``(nx, ny, idx, scale)``.
    cell : int64 (12 n_cells,)
        The cell each vertex belongs to (vertices of cell ``t`` are ``12 t .. 12 t + 11``).
    face_normal : float64 (n_cells, 4, 3)
        Outward normal of each face (the face the triangle draws), for culling statistics.
    scalar_range : (float, float)
        ``(lo, hi)`` of the mapping to [0, 1].
    max_scale : float
        Largest ``scale`` (maximum edge length) of all cells.
    origin : float64 (3,)
        What ``position`` (and the plane offsets) are relative to (:func:`recentre_origin`);
        model coordinates are ``position[:, :3] + origin``.
    """

    position: np.ndarray
    color: np.ndarray
    texcoord: np.ndarray
    cell: np.ndarray
    face_normal: np.ndarray
    scalar_range: tuple
    max_scale: float
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def n_cells(self) -> int:
        return int(self.face_normal.shape[0])

    def indices(self, order=None) -> np.ndarray:
        """Vertex indices (uint32) drawing the cells in ``order`` (default: mesh order)."""
        n = self.n_cells
        cells = np.arange(n, dtype=np.int64) if order is None else np.asarray(order, np.int64)
        return (cells[:, None] * VERTICES_PER_CELL + np.arange(VERTICES_PER_CELL)).reshape(-1).astype(np.uint32)

    def front_face_mask(self, towards_viewer) -> np.ndarray:
        """``(n_cells, 4)`` bool: faces whose outward normal points towards the viewer."""
        v = np.asarray(towards_viewer, dtype=np.float64)
        return self.face_normal @ v > 0.0


@dataclass(eq=False)
class CellTable:
    """The view-independent data of every cell, from which :meth:`arrays` expands the vertex
    arrays of any cells and faces (all of them: :func:`build_arrays`; a batch of cells per
    draw: the renderer, so that the 12-vertex arrays of a large mesh never exist at once).

    Every value is the float32 the arrays hold, so an expansion is a gather: the arrays of a
    batch are bit for bit the rows of the arrays of the whole mesh.

    Attributes
    ----------
    points : float32 (n_points, 3)
        Mesh points relative to ``origin`` (``position[:, :3]``).
    point_scalar : float32 (n_points,)
        The mapped scalar (``color[:, 3]``).
    cells : int (n_cells, 4)
        The mesh's cells (not copied).
    flipped : bool (n_cells,)
        Negatively oriented cells, whose faces are wound with their last two vertices swapped.
    plane : float32 (n_cells, 4, 3)
        Per local vertex ``k``: ``(nx, ny, a)`` of the plane of the face opposite ``k``, with
        ``nz >= 0`` (``texcoord[:, :2]``, ``position[:, 3]``).
    gradient : float32 (n_cells, 3)
        ``color[:, :3]``.
    scale : float32 (n_cells,)
        The longest edge of each cell (``texcoord[:, 3]``).
    face_normal, scalar_range, max_scale, origin
        As :class:`CellProjectionArrays`.
    faces : int64 (4, 3)
        The local vertices of each face (the connectivity's convention).
    """

    points: np.ndarray
    point_scalar: np.ndarray
    cells: np.ndarray
    flipped: np.ndarray
    plane: np.ndarray
    gradient: np.ndarray
    scale: np.ndarray
    face_normal: np.ndarray
    scalar_range: tuple
    max_scale: float
    origin: np.ndarray
    faces: np.ndarray
    _edge_normals: np.ndarray | None = None

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])

    def nbytes(self) -> int:
        """Bytes of the arrays the table holds itself (not the mesh's cells and normals)."""
        return sum(int(a.nbytes) for a in (self.points, self.point_scalar, self.flipped,
                                           self.plane, self.gradient, self.scale))

    def edge_normals(self) -> np.ndarray:
        """float32 (n_cells, 4, 3): per local vertex ``k`` the outward unit normal of the face
        opposite ``k`` (cached), the values the edge fix's attributes 9-11 carry
        (:func:`celproj.projection.edges.outward_normals`: the same float64 operations on the
        same float32 values)."""
        if self._edge_normals is None:
            out = np.empty((self.n_cells, 4, 3), np.float32)
            step = 1 << 16
            for c0 in range(0, self.n_cells, step):
                pl = self.plane[c0:c0 + step].astype(np.float64)
                pos = self.points[self.cells[c0:c0 + step]].astype(np.float64)   # (b, 4, 3)
                nx, ny = pl[..., 0], pl[..., 1]
                nz = np.sqrt(np.maximum(1.0 - nx * nx - ny * ny, 0.0))
                n = np.stack([nx, ny, nz], axis=-1)
                side = n[..., 0] * pos[..., 0] + n[..., 1] * pos[..., 1] \
                    + n[..., 2] * pos[..., 2] - pl[..., 2]
                out[c0:c0 + step] = np.where((side > 0)[..., None], -n, n)
            self._edge_normals = out
        return self._edge_normals

    def edge_fix_arrays(self, cells, faces) -> dict:
        """The edge fix's attributes 9-11 (:func:`celproj.projection.edges.edge_fix_attributes`)
        of the vertices :meth:`arrays` gives for ``cells`` and ``faces``: int -> float32 (V, 4)."""
        cells = np.asarray(cells, np.int64)
        keep = np.ascontiguousarray(faces, np.bool_).reshape(cells.size, 4)
        m = 3 * int(np.count_nonzero(keep))
        out = np.zeros((3, m, 4), np.float32)
        _expand_edges(cells, keep, self.flipped, self.faces, self.edge_normals(), out)
        return {9 + j: out[j] for j in range(3)}

    def local(self, cells) -> np.ndarray:
        """int64 (B, 4, 3): the local vertex of each face vertex of ``cells``."""
        flip = self.flipped[cells]
        loc = np.broadcast_to(self.faces, (flip.shape[0], 4, 3)).copy()
        loc[flip] = loc[flip][:, :, [0, 2, 1]]
        return loc

    def face_points(self, cells) -> np.ndarray:
        """int (B, 4, 3): the mesh point of each vertex of each face of ``cells``."""
        cells = np.asarray(cells, np.int64)
        return self.cells[cells[:, None, None], self.local(cells)]

    def arrays(self, cells=None, faces=None) -> "CellProjectionArrays":
        """The vertex arrays of ``cells`` (default all, in mesh order), and of each only the
        faces where ``faces`` (bool (B, 4)) is True, triangle after triangle.

        ``n_cells``, ``face_normal`` and :meth:`CellProjectionArrays.indices` of the result
        describe whole cells, so they hold only where ``faces`` is None."""
        every = cells is None
        cells = np.arange(self.n_cells, dtype=np.int64) if every else \
            np.asarray(cells, np.int64)
        keep = np.ones((cells.size, 4), np.bool_) if faces is None else \
            np.ascontiguousarray(faces, np.bool_).reshape(cells.size, 4)
        m = 3 * int(np.count_nonzero(keep))
        position = np.empty((m, 4), np.float32)
        color = np.empty((m, 4), np.float32)
        texcoord = np.empty((m, 4), np.float32)
        vcell = np.empty(m, np.int64)
        _expand(cells, keep, self.cells, self.flipped, self.faces, self.points,
                self.point_scalar, self.plane, self.gradient, self.scale,
                position, color, texcoord, vcell)
        whole = faces is None
        return CellProjectionArrays(
            position, color, texcoord, vcell,
            self.face_normal if every else
            (self.face_normal[cells] if whole else self.face_normal[:0]),
            self.scalar_range, self.max_scale, self.origin)


@jit(fastmath=False, nogil=True)
def _expand(cells, keep, mesh_cells, flipped, faces, points, point_scalar, plane, gradient,
            scale, position, color, texcoord, vcell):
    """The rows of :meth:`CellTable.arrays`: float32 values copied, nothing computed."""
    v = 0
    for b in range(cells.shape[0]):
        t = cells[b]
        for f in range(4):
            if not keep[b, f]:
                continue
            for j in range(3):
                jj = j
                if flipped[t] and j > 0:
                    jj = 3 - j                      # (0, 1, 2) -> (0, 2, 1)
                k = faces[f, jj]                    # local vertex: the plane opposite it
                p = mesh_cells[t, k]
                position[v, 0] = points[p, 0]
                position[v, 1] = points[p, 1]
                position[v, 2] = points[p, 2]
                position[v, 3] = plane[t, k, 2]
                color[v, 0] = gradient[t, 0]
                color[v, 1] = gradient[t, 1]
                color[v, 2] = gradient[t, 2]
                color[v, 3] = point_scalar[p]
                texcoord[v, 0] = plane[t, k, 0]
                texcoord[v, 1] = plane[t, k, 1]
                texcoord[v, 2] = np.float32(j)
                texcoord[v, 3] = scale[t]
                vcell[v] = t
                v += 1


@jit(fastmath=False, nogil=True)
def _expand_edges(cells, keep, flipped, faces, normals, out):
    """Attribute ``9 + j`` of every vertex of a triangle: the outward normal of the face
    opposite its vertex ``j`` (w = 0)."""
    v = 0
    for b in range(cells.shape[0]):
        t = cells[b]
        for f in range(4):
            if not keep[b, f]:
                continue
            for j in range(3):
                jj = j
                if flipped[t] and j > 0:
                    jj = 3 - j
                k = faces[f, jj]
                for r in range(3):
                    for c in range(3):
                        out[j, v + r, c] = normals[t, k, c]
            v += 3


def build_table(mesh: TetMesh, scalar_range=None, recentre="auto") -> CellTable:
    """The :class:`CellTable` of ``mesh`` (parameters as :func:`build_arrays`).

    Raises
    ------
    ValueError
        The mesh does not fit float32 (:func:`check_float32_range`).
    """
    origin = recentre_origin(mesh.bounds, recentre)
    check_float32_range(mesh, origin)
    conn = mesh.connectivity("standard")
    lo, hi = mesh.scalar_range if scalar_range is None else map(float, scalar_range)
    span = hi - lo
    inv = 1.0 / span if span > 0 else 0.0
    n = mesh.n_cells
    # Face k is opposite local vertex k (standard convention): the plane opposite a
    # triangle's vertex with local index j is face j. Stored with nz >= 0 ((n, a) and
    # (-n, -a) are the same plane).
    plane = np.empty((n, 4, 3), np.float32)
    step = 1 << 16
    for c0 in range(0, n, step):
        nrm = conn.normals[c0:c0 + step]
        off = conn.offsets[c0:c0 + step]
        flip = nrm[..., 2] < 0
        nrm = np.where(flip[..., None], -nrm, nrm)
        off = np.where(flip, -off, off)
        if np.any(origin):
            # the plane n . x = a is n . (x - o) = a - n . o in the arrays' coordinates
            off = off - nrm @ origin
        plane[c0:c0 + step, :, :2] = nrm[..., :2]
        plane[c0:c0 + step, :, 2] = off
    return CellTable(
        points=(mesh.points - origin).astype(np.float32),
        point_scalar=((mesh.scalars - lo) * inv).astype(np.float32),
        cells=mesh.cells, flipped=mesh.signed_volumes() < 0, plane=plane,
        gradient=(conn.gradient * inv).astype(np.float32),
        scale=mesh.max_edge_lengths().astype(np.float32),
        face_normal=conn.normals, scalar_range=(lo, hi),
        # the mesh's longest edge (the same number for a TetMesh; a sort-last brick answers
        # with the whole mesh's, so its table's length axis is the whole mesh's)
        max_scale=mesh.max_edge_length() if n else 0.0,
        origin=origin, faces=np.asarray(conn.face_vertices, np.int64))


def build_arrays(mesh: TetMesh, scalar_range=None, recentre="auto") -> CellProjectionArrays:
    """Build the vertex arrays of ``mesh`` (see the module docstring).

    Parameters
    ----------
    mesh : TetMesh
    scalar_range : (float, float), optional
        Scalar values mapped to 0 and 1; default the mesh's range (a constant field maps to 0).
    recentre : {"auto", "on", "off"}
        The origin of the arrays' coordinates (:func:`recentre_origin`); the arrays keep it as
        ``origin``.

    Returns
    -------
    CellProjectionArrays
        :meth:`CellTable.arrays` of :func:`build_table` for every cell.

    Raises
    ------
    ValueError
        The mesh does not fit float32 (:func:`check_float32_range`).
    """
    return build_table(mesh, scalar_range, recentre).arrays()


def program_parameters(camera, thickness_range: float, invalid: float = 1000.0,
                       origin=None) -> np.ndarray:
    """The program parameters ``c[0..95]`` of ``programs/weiler2002/cellproj.vp``.

    Parameters
    ----------
    camera : celproj.projection.camera.Camera
        Orthographic camera; ``c[0..3]`` get the rows of its modelview-projection matrix (what
        TrackMatrixNV(MODELVIEW_PROJECTION_NV, IDENTITY_NV) stores), ``c[12]`` its unit vector
        towards the viewer in model coordinates.
    thickness_range : float
        ``D``, the largest length the pre-integration table covers (``c[8].y = 1/D``).
    invalid : float
        The value that overwrites non-leaving ray parameters (``c[8].x``, the slides' 1000);
        it must exceed every cell's maximum edge length.
    origin : float64 (3,), optional
        The arrays' origin (:attr:`CellProjectionArrays.origin`): ``c[0..3]`` become the rows
        of ``MVP T(origin)``, formed in float64.

    Returns
    -------
    float32 (96, 4)

    Raises
    ------
    ValueError
        ``thickness_range`` is not a positive finite number whose reciprocal float32 holds.
    """
    inv_d = 1.0 / thickness_range if thickness_range > 0 else float("inf")
    if not (np.isfinite(thickness_range) and inv_d <= float(np.finfo(np.float32).max)):
        raise ValueError(f"thickness_range (the longest cell edge D) must be positive and "
                         f"finite with 1/D in float32, got {thickness_range!r}")
    c = np.zeros((96, 4), np.float64)
    c[0:4] = camera.mvp if origin is None else camera.mvp @ translation(origin)
    c[8] = (invalid, inv_d, 0.0, 0.0)
    c[11] = (-1.0, -1.0, 1.0, 0.0)
    c[12, :3] = camera.towards_viewer()
    c[18] = (1, 0, 0, 0)
    c[19] = (0, 1, 0, 0)
    c[20] = (0, 0, 1, 0)
    return c.astype(np.float32)
