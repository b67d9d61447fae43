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

from ..mesh.tetmesh import TetMesh

__all__ = ["CellProjectionArrays", "build_arrays", "recentre_origin", "recentre_mode",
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
    points : float32 (n_points, 3), optional
        The mesh points as ``position`` holds them (relative to ``origin``).
    face_points : int32 (n_cells, 4, 3), optional
        The point of each vertex: vertex ``12 t + 3 f + j`` is point ``face_points[t, f, j]``
        (the culling before the vertex stage, :mod:`celproj.projection.precull`, evaluates
        the position per point).
    """

    position: np.ndarray
    color: np.ndarray
    texcoord: np.ndarray
    cell: np.ndarray
    face_normal: np.ndarray
    scalar_range: tuple
    max_scale: float
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    points: np.ndarray | None = None
    face_points: np.ndarray | None = None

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
    faces = conn.face_vertices                           # (4, 3) local vertices of face f
    # Wind each triangle counter-clockwise seen from outside (negatively oriented cells flip).
    local = np.broadcast_to(faces, (n, 4, 3)).copy()
    neg = mesh.signed_volumes() < 0
    local[neg] = local[neg][:, :, [0, 2, 1]]
    rows = np.arange(n)[:, None, None]
    glob = mesh.cells[rows, local]                       # (n, 4, 3) global vertex ids
    # Standard convention: face k is opposite local vertex k, so the plane opposite the
    # triangle's vertex with local index j is face j.
    opp_n = conn.normals[rows, local]                    # (n, 4, 3, 3)
    opp_a = conn.offsets[rows, local]                    # (n, 4, 3)
    flip = opp_n[..., 2] < 0
    opp_n = np.where(flip[..., None], -opp_n, opp_n)
    opp_a = np.where(flip, -opp_a, opp_a)

    if np.any(origin):
        # the plane n . x = a is n . (x - o) = a - n . o in the arrays' coordinates
        opp_a = opp_a - opp_n @ origin
    scale = mesh.max_edge_lengths()                      # (n,)
    s = (mesh.scalars[glob] - lo) * inv                  # (n, 4, 3)
    g = conn.gradient * inv                              # (n, 3)

    m = n * VERTICES_PER_CELL
    position = np.empty((n, 4, 3, 4), np.float64)
    position[..., :3] = mesh.points[glob] - origin
    position[..., 3] = opp_a
    color = np.empty((n, 4, 3, 4), np.float64)
    color[..., :3] = g[:, None, None, :]
    color[..., 3] = s
    texcoord = np.empty((n, 4, 3, 4), np.float64)
    texcoord[..., :2] = opp_n[..., :2]
    texcoord[..., 2] = np.arange(3)[None, None, :]
    texcoord[..., 3] = scale[:, None, None]
    return CellProjectionArrays(
        position.reshape(m, 4).astype(np.float32),
        color.reshape(m, 4).astype(np.float32),
        texcoord.reshape(m, 4).astype(np.float32),
        np.repeat(np.arange(n, dtype=np.int64), VERTICES_PER_CELL),
        conn.normals,
        (lo, hi),
        # the mesh's longest edge (the same number for a TetMesh; a sort-last brick answers
        # with the whole mesh's, so its table's length axis is the whole mesh's)
        mesh.max_edge_length() if n else 0.0,
        origin,
        (mesh.points - origin).astype(np.float32),
        glob.astype(np.int32),
    )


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
