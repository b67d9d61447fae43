"""Meshes in the forms users have, made tetrahedral: ``meshio.Mesh``, VTK / PyVista
unstructured grids, and cell blocks of hexahedra, wedges and pyramids.

* **Splitting** (:func:`split_cells`), conforming across shared faces: every quadrilateral
  face is cut along the diagonal through its vertex of smallest global index (the rule of
  Dompierre et al. 1999, which two cells sharing the face apply alike, so their triangles
  match). A pyramid is then two tetrahedra (its base's triangles with the apex); a wedge and a
  hexahedron get one new point at their vertex mean, joined to each triangle of their faces
  (8 and 12 tetrahedra: valid for every convex cell, with no diagonal configuration that
  cannot be tetrahedralized). The new point carries the mean of the cell's vertex values,
  which is the trilinear (hexahedron) and the linear-times-linear (wedge) interpolant's value
  there; a constant field stays constant. Quadratic cells keep their corner vertices.
  The vertex orders are VTK's (= meshio's): hexahedron 0-1-2-3 bottom, 4-7 above them; wedge
  0-1-2 and 3-4-5; pyramid 0-1-2-3 base, 4 apex; voxel 0-1-3-2 / 4-5-7-6.
* **Cell data** (:func:`cell_to_point`) becomes point data as vtkCellDataToPointData does by
  default: each point gets the mean of the values of all cells that use it (every cell of the
  data set counts, surface cells too, as VTK's "all cells" option). The mesh's ``notes`` say
  which arrays were converted; a render's ``stats["notes"]`` repeats them.
"""
from __future__ import annotations

import warnings

import numpy as np

from ..errors import MeshError, MeshRepairWarning
from .tetmesh import TetMesh

__all__ = ["split_cells", "cell_to_point", "from_meshio", "from_vtk", "is_meshio_mesh",
           "is_vtk_dataset", "VOLUME_CORNERS", "CELL_TYPE_NAMES"]

#: Volume cell types (meshio's names) and their corner-vertex counts.
VOLUME_CORNERS = {"tetra": 4, "tetra10": 4, "hexahedron": 8, "hexahedron20": 8,
                  "hexahedron27": 8, "wedge": 6, "wedge15": 6, "wedge18": 6, "pyramid": 5,
                  "pyramid13": 5, "pyramid14": 5, "voxel": 8}
_LINEAR = {"tetra10": "tetra", "hexahedron20": "hexahedron", "hexahedron27": "hexahedron",
           "wedge15": "wedge", "wedge18": "wedge", "pyramid13": "pyramid",
           "pyramid14": "pyramid"}
#: VTK cell type ids -> meshio's names (the ones celproj reads; others are listed in errors).
CELL_TYPE_NAMES = {1: "vertex", 2: "poly_vertex", 3: "line", 4: "poly_line", 5: "triangle",
                   6: "triangle_strip", 7: "polygon", 8: "pixel", 9: "quad", 10: "tetra",
                   11: "voxel", 12: "hexahedron", 13: "wedge", 14: "pyramid",
                   21: "line3", 22: "triangle6", 23: "quad8", 24: "tetra10",
                   25: "hexahedron20", 26: "wedge15", 27: "pyramid13", 29: "hexahedron27",
                   42: "polyhedron"}
_SURFACE = {"vertex", "poly_vertex", "line", "poly_line", "triangle", "triangle_strip",
            "polygon", "pixel", "quad", "line3", "triangle6", "quad8", "quad9", "triangle7",
            "line4"}

_HEX_FACES = ((0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6),
              (3, 0, 4, 7))
_WEDGE_TRIS = ((0, 1, 2), (3, 5, 4))
_WEDGE_QUADS = ((0, 3, 4, 1), (1, 4, 5, 2), (2, 5, 3, 0))


def _quad_triangles(q: np.ndarray) -> np.ndarray:
    """``(n, 4)`` quads (global vertex indices, in cyclic order) -> ``(n, 2, 3)`` triangles
    cut along the diagonal through each quad's smallest vertex index."""
    k = np.argmin(q, axis=1)
    idx = (k[:, None] + np.arange(4)[None, :]) % 4
    r = np.take_along_axis(q, idx, axis=1)           # rotated: the smallest first
    return np.stack([r[:, [0, 1, 2]], r[:, [0, 2, 3]]], axis=1)


def split_cells(n_points: int, blocks) -> tuple:
    """Split volume cells into conforming tetrahedra.

    Parameters
    ----------
    n_points : int
    blocks : sequence of (type, (n, k) int array)
        meshio's cell type names; only volume types (:data:`VOLUME_CORNERS`).

    Returns
    -------
    tets : (m, 4) int64
        Vertex indices; indices ``>= n_points`` are new points.
    parent : (m,) int64
        Which input cell (counted over the blocks in order) each tetrahedron comes from.
    new_points : (p, k) int64 with -1 padding
        The vertices whose mean each new point is (new point ``n_points + i`` is the mean of
        ``new_points[i][new_points[i] >= 0]``).
    """
    tets, parents, centres = [], [], []
    base, n_new = 0, 0
    for ctype, conn in blocks:
        conn = np.asarray(conn, dtype=np.int64)
        if conn.ndim != 2:
            raise MeshError(f"{ctype} cells must be an (n, k) array, got shape {conn.shape}")
        n = conn.shape[0]
        if ctype not in VOLUME_CORNERS:
            raise MeshError(f"cannot split {ctype!r} cells into tetrahedra")
        k = VOLUME_CORNERS[ctype]
        if conn.shape[1] < k:
            raise MeshError(f"{ctype} cells need {k} vertices, got {conn.shape[1]}")
        c = conn[:, :k]
        if ctype == "voxel":                        # VTK's voxel order -> the hexahedron's
            c = c[:, [0, 1, 3, 2, 4, 5, 7, 6]]
        ctype = "hexahedron" if ctype == "voxel" else _LINEAR.get(ctype, ctype)
        ids = base + np.arange(n)
        if ctype == "tetra":
            tets.append(c)
            parents.append(ids)
        elif ctype == "pyramid":
            tri = _quad_triangles(c[:, :4])                         # (n, 2, 3)
            apex = np.repeat(c[:, 4:5], 2, axis=1)[..., None]
            tets.append(np.concatenate([tri, apex], axis=2).reshape(-1, 4))
            parents.append(np.repeat(ids, 2))
        else:
            faces = _HEX_FACES if ctype == "hexahedron" else _WEDGE_QUADS
            tri = [_quad_triangles(c[:, list(f)]) for f in faces]          # (n, 2, 3) each
            if ctype == "wedge":
                tri += [c[:, list(t)][:, None, :] for t in _WEDGE_TRIS]
            tri = np.concatenate(tri, axis=1)                              # (n, f, 3)
            centre = n_points + n_new + np.arange(n)
            f = tri.shape[1]
            cen = np.repeat(centre[:, None], f, axis=1)[..., None]
            tets.append(np.concatenate([tri, cen], axis=2).reshape(-1, 4))
            parents.append(np.repeat(ids, f))
            pad = np.full((n, 8), -1, np.int64)
            pad[:, :k] = c
            centres.append(pad)
            n_new += n
        base += n
    tets = np.concatenate(tets) if tets else np.zeros((0, 4), np.int64)
    parent = np.concatenate(parents) if parents else np.zeros(0, np.int64)
    new = np.concatenate(centres) if centres else np.zeros((0, 8), np.int64)
    return tets.astype(np.int64), parent.astype(np.int64), new


def _means(values: np.ndarray, new_points: np.ndarray) -> np.ndarray:
    """Values at the new points: the mean over their source vertices (``-1`` = padding)."""
    if new_points.shape[0] == 0:
        return values[:0]
    ok = new_points >= 0
    v = values[np.where(ok, new_points, 0)]
    w = ok.astype(np.float64)
    if values.ndim == 2:
        return (v * w[..., None]).sum(axis=1) / w.sum(axis=1)[:, None]
    return (v * w).sum(axis=1) / w.sum(axis=1)


def cell_to_point(n_points: int, cells, values) -> np.ndarray:
    """vtkCellDataToPointData: the mean of ``values`` over the cells using each point.

    Parameters
    ----------
    cells : sequence of (n_i, k_i) int arrays
        Every cell of the data set (blocks), the vertices each uses.
    values : sequence of (n_i,) or (n_i, c) arrays
        The cell array, one per block.

    Points no cell uses get 0 (VTK's value for them).
    """
    total = None
    count = np.zeros(n_points)
    for conn, val in zip(cells, values):
        conn = np.asarray(conn, np.int64)
        val = np.asarray(val, np.float64)
        if val.shape[0] != conn.shape[0]:
            raise MeshError(f"cell array has {val.shape[0]} values for {conn.shape[0]} cells")
        if total is None:
            total = np.zeros((n_points,) + val.shape[1:])
        # a point used twice by one cell (degenerate cells) counts once, as in VTK's point
        # cell lists
        for j in range(conn.shape[1]):
            first = np.all(conn[:, :j] != conn[:, j:j + 1], axis=1) if j else \
                np.ones(conn.shape[0], bool)
            np.add.at(total, conn[first, j], val[first])
            np.add.at(count, conn[first, j], 1.0)
    if total is None:
        return np.zeros(n_points)
    used = count > 0
    out = np.zeros_like(total)
    out[used] = total[used] / (count[used][:, None] if total.ndim == 2 else count[used])
    return out


def _scalar_fields(arrays: dict, prefix: str = "") -> dict:
    """(n,) float64 fields from named arrays: scalars as they are, vectors as ``<name>_magnitude``."""
    out = {}
    for k, v in arrays.items():
        v = np.asarray(v, dtype=np.float64)
        if v.ndim == 1 or (v.ndim == 2 and v.shape[1] == 1):
            out[prefix + k] = v.reshape(-1)
        elif v.ndim == 2:
            out[prefix + f"{k}_magnitude"] = np.sqrt((v * v).sum(axis=1))
    return out


def _build(points, blocks, point_data: dict, cell_data: dict, scalar, name, validate,
           label) -> TetMesh:
    """The TetMesh of volume ``blocks`` (all cell blocks given; surface ones only feed the
    cell-to-point averaging), converted cell data, the notes."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise MeshError(f"{label}: points must be (n, 3), got shape {pts.shape}")
    if pts.shape[1] == 2:
        raise MeshError(f"{label}: 2D points; a tetrahedral mesh needs 3D points")
    n = pts.shape[0]
    unknown = sorted({t for t, _ in blocks if t not in VOLUME_CORNERS and t not in _SURFACE})
    if unknown:
        raise MeshError(f"{label}: cell types {', '.join(unknown)} cannot be split into "
                        f"tetrahedra (celproj splits tetra, hexahedron, voxel, wedge, pyramid "
                        f"and their quadratic forms)")
    volume = [(t, c) for t, c in blocks if t in VOLUME_CORNERS]
    if not volume:
        raise MeshError(f"{label}: no volume cells (tetrahedra, hexahedra, wedges, pyramids)")
    notes = []
    fields = _scalar_fields(point_data)
    converted = []
    conn = [np.asarray(c, np.int64) for _, c in blocks]
    for k, vals in cell_data.items():
        per_block = []
        for c, v in zip(conn, vals):
            v = np.asarray(v, np.float64).reshape(len(c), -1)
            per_block.append(v[:, 0] if v.shape[1] == 1 else np.sqrt((v * v).sum(axis=1)))
        key = k if v.shape[1] == 1 else f"{k}_magnitude"
        key = key if key not in fields else f"{key}_cells"
        fields[key] = cell_to_point(n, conn, per_block)
        converted.append(key)
    if converted:
        notes.append(f"cell data {', '.join(repr(c) for c in converted)} converted to point "
                     f"data: the mean over the cells at each point (as VTK's "
                     f"CellDataToPointData)")
    tets, parent, new = split_cells(n, volume)
    counts = {}
    for t, c in volume:
        counts[t] = counts.get(t, 0) + len(c)
    split = {t: m for t, m in counts.items() if t not in ("tetra", "tetra10")}
    if split:
        notes.append(f"{', '.join(f'{m} {t}' for t, m in split.items())} cells split into "
                     f"tetrahedra conformingly ({tets.shape[0]} tetrahedra, "
                     f"{new.shape[0]} points added at cell centres)")
    if new.shape[0]:
        pts = np.concatenate([pts, _means(pts, new)])
        fields = {k: np.concatenate([v, _means(v, new)]) for k, v in fields.items()}
    if split:
        # the split is ours: its tetrahedra are oriented silently (as the grid splitters
        # do); the file's own tetrahedra are left to validate, which says what it fixed
        from .structured import orient_positive
        made = np.ones(tets.shape[0], bool)
        first = 0
        for t, c in volume:
            if t in ("tetra", "tetra10"):
                made[(parent >= first) & (parent < first + len(c))] = False
            first += len(c)
        tets = tets.copy()
        tets[made] = orient_positive(pts, tets[made])
    if scalar is None:
        if not fields:
            warnings.warn(f"{label}: no point data: rendering a constant zero field "
                          f"'zero' (the image shows only the mesh's extent)", MeshRepairWarning,
                          stacklevel=3)
            fields["zero"] = np.zeros(pts.shape[0])
        scalar = next(iter(fields))
    if scalar not in fields:
        raise MeshError(f"{label}: no field {scalar!r}; available: {', '.join(fields) or 'none'}")
    mesh = TetMesh(pts, tets, fields[scalar], fields, scalar, name, notes=tuple(notes))
    if validate:
        from .validate import validate as _validate
        mesh = _validate(mesh)
    return mesh


def is_meshio_mesh(obj) -> bool:
    return type(obj).__module__.split(".")[0] == "meshio" and hasattr(obj, "cells") and \
        hasattr(obj, "points")


def is_vtk_dataset(obj) -> bool:
    """A VTK data object (PyVista's grids are VTK's classes)."""
    return hasattr(obj, "GetNumberOfCells") and hasattr(obj, "GetPointData")


def from_meshio(m, scalar: str | None = None, *, name: str = "meshio.Mesh",
                validate: bool = True) -> TetMesh:
    """A TetMesh from a ``meshio.Mesh``: its volume cells split (module docstring), point data
    as fields (vectors as ``<name>_magnitude``), cell data converted to point data."""
    blocks = [(b.type, np.asarray(b.data)) for b in m.cells]
    cell_data = {k: list(v) for k, v in (getattr(m, "cell_data", None) or {}).items()
                 if len(v) == len(blocks)}
    # meshio keeps per-block arrays that are not numbers (gmsh tags are ints: fine)
    cell_data = {k: v for k, v in cell_data.items()
                 if all(np.asarray(a).dtype.kind in "iuf" for a in v)}
    return _build(m.points, blocks, dict(m.point_data), cell_data, scalar, name, validate,
                  name)


def _vtk_at_least(major: int, minor: int) -> bool:
    from vtkmodules.vtkCommonCore import vtkVersion
    return (vtkVersion.GetVTKMajorVersion(), vtkVersion.GetVTKMinorVersion()) >= (major, minor)


def from_vtk(grid, scalar: str | None = None, *, name: str | None = None,
             validate: bool = True) -> TetMesh:
    """A TetMesh from a vtkUnstructuredGrid (a PyVista ``UnstructuredGrid`` is one); other VTK
    data sets are refused with the way to convert them."""
    cls = grid.GetClassName() if hasattr(grid, "GetClassName") else type(grid).__name__
    label = name or cls
    if not (hasattr(grid, "GetCellTypesArray") and hasattr(grid, "GetCells")):
        raise MeshError(f"{label}: celproj reads unstructured grids; convert the {cls} first "
                        f"(PyVista: grid.cast_to_unstructured_grid(); VTK: "
                        f"vtkDataSetTriangleFilter or vtkAppendFilter)")
    from vtkmodules.util.numpy_support import vtk_to_numpy

    n = grid.GetNumberOfPoints()
    pts = vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64) if n else \
        np.zeros((0, 3))
    # GetCellTypes() is the array from VTK 9.6 on (GetCellTypesArray deprecated there); before
    # it GetCellTypes fills a vtkCellTypes object
    ct = grid.GetCellTypes() if _vtk_at_least(9, 6) else grid.GetCellTypesArray()
    types = vtk_to_numpy(ct).astype(np.int64)
    cells = grid.GetCells()
    offsets = vtk_to_numpy(cells.GetOffsetsArray()).astype(np.int64)
    conn = vtk_to_numpy(cells.GetConnectivityArray()).astype(np.int64)
    sizes = np.diff(offsets)
    blocks, order = [], []
    for t in np.unique(types):
        tname = CELL_TYPE_NAMES.get(int(t), f"VTK cell type {int(t)}")
        sel = np.flatnonzero(types == t)
        k = np.unique(sizes[sel])
        if tname in _SURFACE and k.size != 1:
            continue                     # polygons of mixed sizes: surface cells, not used
        if k.size != 1:
            raise MeshError(f"{label}: {tname} cells with {k.tolist()} vertices")
        idx = offsets[sel][:, None] + np.arange(int(k[0]))[None, :]
        blocks.append((tname, conn[idx]))
        order.append(sel)

    def arrays(data, per_block):
        out = {}
        for i in range(data.GetNumberOfArrays()):
            a = data.GetArray(i)
            if a is None or a.GetName() is None:
                continue
            v = vtk_to_numpy(a)
            if v.dtype.kind not in "iuf":
                continue
            out[a.GetName()] = [v[s] for s in order] if per_block else v
        return out
    return _build(pts, blocks, arrays(grid.GetPointData(), False),
                  arrays(grid.GetCellData(), True), scalar, label, validate, label)
