"""Tetrahedral meshes: vertices, cells, per-vertex scalars and named point fields.

A :class:`TetMesh` holds

- ``points``: ``(n_points, 3)`` float64 vertex positions,
- ``cells``: ``(n_cells, 4)`` int64 vertex indices, positively oriented after validation
  (``det[v1 - v0, v2 - v0, v3 - v0] > 0``),
- ``scalars``: ``(n_points,)`` float64, the field that is rendered,
- ``point_data``: optional further named ``(n_points,)`` float64 fields (``with_scalar(name)``
  selects one of them as the rendered scalar).

Errors about a mesh are :class:`MeshError` (a ``ValueError``) naming the offending cells or
vertices; repairs are announced with :class:`MeshRepairWarning` (``warnings`` module) saying
what was done (both defined in :mod:`celproj.errors`). Readers live in
:mod:`celproj.mesh.readers`, generators in :mod:`celproj.mesh.generators`, the checks in
:mod:`celproj.mesh.validate`, adjacency and per-cell planes in :mod:`celproj.mesh.connectivity`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import MeshError, MeshQualityWarning, MeshRepairWarning, format_indices

__all__ = ["TetMesh", "MeshError", "MeshRepairWarning", "MeshQualityWarning",
           "TET_EDGES", "format_indices", "as_vtk_bounds", "as_corner_bounds", "VtkBounds"]

#: The six edges of a tetrahedron as local vertex pairs.
#: Cells per pass of the per-cell geometry (signed volumes, edge lengths): bounded temporaries.
_CHUNK = 1 << 16

TET_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]], dtype=np.int64)


class VtkBounds(np.ndarray):
    """A ``(6,)`` float64 array of bounds in VTK's order (:attr:`TetMesh.bounds`) that warns
    when reshaped to ``(2, 3)``: that was how callers read the corners when
    :attr:`TetMesh.bounds` was the ``(2, 3)`` array, and with VTK's order it mixes the axes
    (use :attr:`TetMesh.corners` or :func:`as_corner_bounds`)."""

    def __new__(cls, values):
        return np.asarray(values, dtype=np.float64).reshape(6).view(cls)

    def reshape(self, *shape, **kw):
        want = shape[0] if len(shape) == 1 and isinstance(shape[0], tuple) else shape
        if tuple(want) in ((2, 3), (2, -1), (-1, 3)):
            import warnings
            warnings.warn("TetMesh.bounds is in VTK's order (xmin, xmax, ymin, ymax, zmin, "
                          "zmax) now: reshape(2, 3) does not give the min and max corners; "
                          "use TetMesh.corners (or celproj.mesh.tetmesh.as_corner_bounds)",
                          FutureWarning, stacklevel=2)
        return np.asarray(self).reshape(*shape, **kw)


def as_corner_bounds(bounds) -> np.ndarray:
    """Bounds as the ``(2, 3)`` min and max corners, float64.

    Accepts VTK's order, 6 numbers ``(xmin, xmax, ymin, ymax, zmin, zmax)`` (what
    :attr:`TetMesh.bounds`, vtkDataSet::GetBounds and PyVista's ``bounds`` give), or the
    ``(2, 3)`` corners (:attr:`TetMesh.corners`); the shape tells them apart.
    """
    b = np.asarray(bounds, dtype=np.float64)
    if b.shape == (2, 3):
        return b.copy()
    if b.shape == (6,):
        return np.stack([b[0::2], b[1::2]])
    raise ValueError(f"bounds want VTK's 6 numbers (xmin, xmax, ymin, ymax, zmin, zmax) or "
                     f"the (2, 3) min and max corners, got shape {b.shape}")


def as_vtk_bounds(bounds) -> np.ndarray:
    """Bounds in VTK's order ``(xmin, xmax, ymin, ymax, zmin, zmax)`` (6,) float64, from
    either form :func:`as_corner_bounds` accepts."""
    c = as_corner_bounds(bounds)
    return np.stack([c[0], c[1]], axis=1).reshape(6)


@dataclass(eq=False)
class TetMesh:
    """A tetrahedral mesh with a scalar field on its vertices.

    Parameters
    ----------
    points : array_like, shape (n_points, 3)
        Vertex positions, stored as float64.
    cells : array_like, shape (n_cells, 4)
        Vertex indices of each tetrahedron, stored as int64.
    scalars : array_like, shape (n_points,)
        The rendered scalar field, stored as float64.
    point_data : dict of str to array_like, optional
        Further named per-vertex fields, each ``(n_points,)``; stored as float64.
    scalar_name : str
        Name of the rendered field (``"scalar"`` unless a reader chose one).
    name : str
        Free-form description (file name, generator call).
    notes : tuple of str
        What was done to the data on its way in (cells split, cell data converted); a
        render's ``stats["notes"]`` repeats them.

    Notes
    -----
    The arrays are not copied when they already have the right dtype and shape; treat a mesh
    as immutable (connectivity is cached on first use). Shapes are checked here; value rules
    (finite coordinates, indices in range, orientation, manifoldness) are checked by
    :func:`celproj.mesh.validate.validate`.
    """

    points: np.ndarray
    cells: np.ndarray
    scalars: np.ndarray
    point_data: dict = field(default_factory=dict)
    scalar_name: str = "scalar"
    name: str = ""
    notes: tuple = ()

    def __post_init__(self):
        self.points = np.ascontiguousarray(self.points, dtype=np.float64)
        if self.points.ndim != 2 or self.points.shape[1] != 3:
            raise MeshError(f"points must have shape (n_points, 3), got {self.points.shape}")
        cells = np.asarray(self.cells)
        if cells.size == 0:
            cells = cells.reshape(0, 4)
        if cells.ndim != 2 or cells.shape[1] != 4:
            raise MeshError(f"cells must have shape (n_cells, 4), got {cells.shape}")
        if cells.dtype.kind not in "iu":
            if cells.dtype.kind == "f" and np.all(np.isfinite(cells)) and np.all(cells == np.round(cells)):
                cells = cells.astype(np.int64)
            else:
                raise MeshError(f"cells must hold integer vertex indices, got dtype {cells.dtype}")
        self.cells = np.ascontiguousarray(cells, dtype=np.int64)
        self.scalars = np.ascontiguousarray(self.scalars, dtype=np.float64).reshape(-1)
        if self.scalars.shape[0] != self.points.shape[0]:
            raise MeshError(f"scalars must have one value per point ({self.points.shape[0]}), "
                            f"got {self.scalars.shape[0]}")
        pd = {}
        for k, v in dict(self.point_data).items():
            v = np.ascontiguousarray(v, dtype=np.float64).reshape(-1)
            if v.shape[0] != self.points.shape[0]:
                raise MeshError(f"point field {k!r} must have one value per point "
                                f"({self.points.shape[0]}), got {v.shape[0]}")
            pd[str(k)] = v
        self.point_data = pd
        self.notes = tuple(str(n) for n in self.notes)
        self._cache = {}

    # ------------------------------------------------------------------ sizes
    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])

    def __repr__(self) -> str:
        return (f"TetMesh({self.n_points} points, {self.n_cells} cells, scalar={self.scalar_name!r}"
                f", fields={sorted(self.point_data)}{', ' + self.name if self.name else ''})")

    # ------------------------------------------------------------- derived data
    @property
    def bounds(self) -> np.ndarray:
        """``(6,)`` float64 in VTK's order: ``(xmin, xmax, ymin, ymax, zmin, zmax)`` (as
        vtkDataSet::GetBounds and PyVista's ``bounds``).

        Until celproj 0.x this was the ``(2, 3)`` array of the min and max corners, now
        :attr:`corners`. Every celproj function that takes bounds accepts either form
        (:func:`as_corner_bounds`); ``mesh.bounds.reshape(2, 3)``, the old way to be sure of
        the corners, now warns (FutureWarning), since it would mix the axes.
        """
        return VtkBounds(as_vtk_bounds(self.corners))

    @property
    def corners(self) -> np.ndarray:
        """``(2, 3)`` float64: minimum and maximum corner of the bounding box (what
        :attr:`bounds` was before it took VTK's order)."""
        return np.stack([self.points.min(axis=0), self.points.max(axis=0)])

    @property
    def scalar_range(self) -> tuple[float, float]:
        """(min, max) of the rendered scalar."""
        return float(self.scalars.min()), float(self.scalars.max())

    def cell_points(self) -> np.ndarray:
        """``(n_cells, 4, 3)`` float64: the vertex positions of every cell."""
        return self.points[self.cells]

    def signed_volumes(self) -> np.ndarray:
        """``(n_cells,)`` float64: ``det[v1-v0, v2-v0, v3-v0] / 6`` (positive = positive orientation)."""
        out = np.empty(self.n_cells)
        for c0 in range(0, self.n_cells, _CHUNK):     # row by row: the temporaries stay small
            p = self.points[self.cells[c0:c0 + _CHUNK]]
            e1, e2, e3 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
            out[c0:c0 + _CHUNK] = np.einsum("ij,ij->i", e1, np.cross(e2, e3)) / 6.0
        return out

    def edge_lengths(self) -> np.ndarray:
        """``(n_cells, 6)`` float64: lengths of the edges :data:`TET_EDGES` of every cell."""
        out = np.empty((self.n_cells, 6))
        for c0 in range(0, self.n_cells, _CHUNK):
            out[c0:c0 + _CHUNK] = self._edge_lengths(c0)
        return out

    def _edge_lengths(self, c0: int) -> np.ndarray:
        """:meth:`edge_lengths` of the cells ``c0 .. c0 + _CHUNK``."""
        p = self.points[self.cells[c0:c0 + _CHUNK]]
        d = p[:, TET_EDGES[:, 1]] - p[:, TET_EDGES[:, 0]]
        d *= d
        return np.sqrt(d[..., 0] + d[..., 1] + d[..., 2])

    def max_edge_lengths(self) -> np.ndarray:
        """``(n_cells,)`` float64: the longest edge of each cell (the slides' per-tet ``scale``)."""
        if "max_edge" not in self._cache:
            out = np.empty(self.n_cells)
            for c0 in range(0, self.n_cells, _CHUNK):
                out[c0:c0 + _CHUNK] = self._edge_lengths(c0).max(axis=1)
            self._cache["max_edge"] = out
        return self._cache["max_edge"]

    def max_edge_length(self) -> float:
        """The longest edge of the whole mesh (the global length normalisation)."""
        return float(self.max_edge_lengths().max()) if self.n_cells else 0.0

    def centroids(self) -> np.ndarray:
        """``(n_cells, 3)`` float64 cell centroids (cached; do not modify)."""
        if "centroids" not in self._cache:
            p = self.points
            c = self.cells
            self._cache["centroids"] = 0.25 * (p[c[:, 0]] + p[c[:, 1]] + p[c[:, 2]] + p[c[:, 3]])
        return self._cache["centroids"]

    # ---------------------------------------------------------------- variants
    def with_scalar(self, name: str) -> "TetMesh":
        """The same mesh rendering the point field ``name`` instead.

        Raises
        ------
        MeshError
            If there is no such field (the message lists the available ones).
        """
        fields = dict(self.point_data)
        fields.setdefault(self.scalar_name, self.scalars)
        if name not in fields:
            raise MeshError(f"no point field {name!r}; available: {', '.join(sorted(fields))}")
        m = TetMesh(self.points, self.cells, fields[name], fields, name, self.name, self.notes)
        m._cache = {k: v for k, v in self._cache.items() if k in ("max_edge",)}
        return m

    def with_cells(self, cells: np.ndarray) -> "TetMesh":
        """The same points and fields with another cell array."""
        return TetMesh(self.points, cells, self.scalars, self.point_data, self.scalar_name,
                       self.name, self.notes)

    def connectivity(self, convention: str = "standard"):
        """Cached :class:`celproj.mesh.connectivity.Connectivity` of this mesh (see that module)."""
        key = ("conn", convention)
        if key not in self._cache:
            from .connectivity import compute_connectivity
            self._cache[key] = compute_connectivity(self, convention=convention)
        return self._cache[key]
