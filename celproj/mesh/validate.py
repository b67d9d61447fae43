"""Checks of a tetrahedral mesh, with clear errors or explicit, announced repairs.

=====================================  ============================================  ==========
rule                                   default action                                switch
=====================================  ============================================  ==========
NaN/Inf coordinates                    :class:`MeshError` naming the vertices         --
coordinates so large that edge         :class:`MeshError` naming the cells            --
lengths or volumes overflow float64
NaN/Inf scalars (or point fields)      :class:`MeshError` naming the vertices         --
vertex index out of range              :class:`MeshError` naming the cells            --
repeated vertex in a cell              :class:`MeshError`; dropped with a warning     ``drop_degenerate``
inverted cell (negative volume)        two vertices swapped, :class:`MeshRepairWarning`  ``fix_orientation``
zero-volume cell                       kept, :class:`MeshQualityWarning`; or dropped  ``drop_degenerate``
every cell of zero volume (flat mesh)  :class:`MeshError` (nothing has volume)        --
near-degenerate cell (sliver)          listed in the report; or dropped               ``drop_degenerate``
the same cell twice                    :class:`MeshError` naming the cells            --
face shared by more than two cells     :class:`MeshError` (non-manifold), always     --
folded face (both cells on one side)   kept, :class:`MeshQualityWarning` naming them  ``folded``
unused vertices                        removed, :class:`MeshRepairWarning`            ``remove_unused``
=====================================  ============================================  ==========

Zero volume means ``|V| <= zero_tol * l_max^3`` (``l_max`` the cell's longest edge);
near-degenerate means the normalised quality ``q = 6 sqrt(2) |V| / l_rms^3`` (1 for a regular
tetrahedron, 0 for a flat one) is below ``quality_tol``.

A *folded* interior face is one whose two cells lie on the same side of it: the vertices
opposite the face in the two cells have the same orientation sign with respect to the face
plane. The cells then overlap (every cell may be positively oriented and of good quality), and
a ray walking from cell to cell across the face enters a cell it is not in. The sign of
``det[b - a, c - a, p - a]`` is computed in float64 from coordinate differences and counts
as zero (coplanar, not a fold: that is the zero-volume rule's business) when
``|det| <= fold_tol * |b - a| |c - a| |p - a|``; with ``fold_tol`` far above the rounding
error bound of the determinant (a few 1e-16 of that product) every sign that counts is exact.
``folded="warn"`` (default) keeps the cells, ``"error"`` raises, ``"drop"`` removes a small set
of cells that touches every folded face (greedily: the cell in most folded faces first, the
smaller one on ties), ``"ignore"`` only lists them in the report.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .connectivity import STANDARD_FACES, match_faces
from ..errors import MeshError, MeshQualityWarning, MeshRepairWarning, format_indices
from .tetmesh import TetMesh

__all__ = ["validate", "ValidationReport", "cell_quality", "folded_faces"]


@dataclass
class ValidationReport:
    """What :func:`validate` found and did.

    Attributes
    ----------
    flipped : ndarray of int64
        Cells (indices into the input) whose orientation was fixed.
    zero_volume : ndarray of int64
        Cells (input indices) of zero volume, including those with a repeated vertex.
    near_degenerate : ndarray of int64
        Cells (input indices) with quality below ``quality_tol`` but not zero volume.
    dropped : ndarray of int64
        Cells (input indices) removed.
    removed_vertices : ndarray of int64
        Unused vertices (input indices) removed.
    folded : ndarray of int64, shape (n_folded, 2)
        Cell pairs (input indices, smaller first, sorted) sharing a folded face (module
        docstring), found among the cells kept after dropping degenerate cells.
    min_quality : float
        Smallest quality of the kept cells.
    actions : list of str
        One line per repair made.
    """

    flipped: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    zero_volume: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    near_degenerate: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    dropped: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    removed_vertices: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    folded: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    min_quality: float = float("nan")
    actions: list = field(default_factory=list)

    @property
    def n_folded(self) -> int:
        """Number of folded interior faces."""
        return int(self.folded.shape[0])


def cell_quality(mesh: TetMesh) -> np.ndarray:
    """``(n_cells,)`` float64 normalised volume ``6 sqrt(2) |V| / l_rms^3`` (1 = regular)."""
    vol, _, l2sum = _cell_measures(mesh.points, mesh.cells)
    return _quality(vol, l2sum)


def _cell_measures(points: np.ndarray, cells: np.ndarray):
    """Signed volume, longest edge and sum of squared edge lengths per cell, ``(n_cells,)`` each.

    Component columns instead of ``(n, 6, 3)`` fancy indexing: several times faster on 10^5+
    cells (``validate`` of the 215,040-cell combustion chamber is dominated by these passes).
    """
    X, Y, Z = (np.ascontiguousarray(points[:, c]) for c in range(3))
    v = [cells[:, j] for j in range(4)]
    cx = [X[i] for i in v]
    cy = [Y[i] for i in v]
    cz = [Z[i] for i in v]
    d = {}
    for a, b in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        d[a, b] = (cx[b] - cx[a], cy[b] - cy[a], cz[b] - cz[a])
    (ax, ay, az), (bx, by, bz), (qx, qy, qz) = d[0, 1], d[0, 2], d[0, 3]
    vol = (ax * (by * qz - bz * qy) - ay * (bx * qz - bz * qx) + az * (bx * qy - by * qx)) / 6.0
    l2 = [ex * ex + ey * ey + ez * ez for ex, ey, ez in d.values()]
    l2max = np.maximum(np.maximum(np.maximum(l2[0], l2[1]), np.maximum(l2[2], l2[3])), np.maximum(l2[4], l2[5]))
    return vol, np.sqrt(l2max), l2[0] + l2[1] + l2[2] + l2[3] + l2[4] + l2[5]


def _quality(vol: np.ndarray, l2sum: np.ndarray) -> np.ndarray:
    lrms = np.sqrt(l2sum / 6.0)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        q = 6.0 * np.sqrt(2.0) * np.abs(vol) / lrms ** 3
    return np.where(lrms > 0, q, 0.0)


def _folded_pairs(points: np.ndarray, cells: np.ndarray, neighbor: np.ndarray, nface: np.ndarray,
                  fold_tol: float) -> np.ndarray:
    """``(k, 2)`` int64 cell pairs (smaller first, sorted) of the folded interior faces.

    ``neighbor``/``nface`` are :func:`match_faces`'s standard-convention output for ``cells``.
    """
    flat = cells.ravel()
    nbf = neighbor.ravel()
    # Each interior face once, from its lower-numbered cell (a boundary face has -1 < t).
    sel = np.flatnonzero(nbf > np.arange(nbf.size) // 4)
    t, f = sel // 4, sel % 4
    u = nbf[sel]
    ug = 4 * u + nface.ravel()[sel]
    # Standard convention: face f of cell t is opposite its vertex f; 1-D gathers are cheap.
    X, Y, Z = (np.ascontiguousarray(points[:, c]) for c in range(3))
    i0, i1, i2 = (flat[4 * t + STANDARD_FACES[f, k]] for k in range(3))
    ax, ay, az = X[i0], Y[i0], Z[i0]
    ux, uy, uz = X[i1] - ax, Y[i1] - ay, Z[i1] - az
    vx, vy, vz = X[i2] - ax, Y[i2] - ay, Z[i2] - az
    nx = uy * vz - uz * vy
    ny = uz * vx - ux * vz
    nz = ux * vy - uy * vx
    # |u| |v| as a product of roots: the product of the squares overflows for coordinates
    # (1e100) whose volumes float64 still holds.
    scale = fold_tol * (np.sqrt(ux * ux + uy * uy + uz * uz) * np.sqrt(vx * vx + vy * vy + vz * vz))
    side = []
    for opp in (flat[sel], flat[ug]):                # vertex opposite the face in t, in u
        wx, wy, wz = X[opp] - ax, Y[opp] - ay, Z[opp] - az
        det = nx * wx + ny * wy + nz * wz
        tol = scale * np.sqrt(wx * wx + wy * wy + wz * wz)
        side.append((det > tol).astype(np.int8) - (det < -tol).astype(np.int8))
    bad = side[0] * side[1] > 0
    pairs = np.stack([t[bad], u[bad]], axis=1).astype(np.int64)
    if pairs.shape[0] > 1:
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    return pairs


def folded_faces(mesh: TetMesh, fold_tol: float = 1e-10) -> np.ndarray:
    """Cell pairs sharing a folded interior face (both cells on the same side of it).

    Parameters
    ----------
    mesh : TetMesh
        Indices in range; the test does not depend on the cells' orientation.
    fold_tol : float
        Relative tolerance below which a vertex counts as in the face plane (module docstring).

    Returns
    -------
    ndarray, shape (n_folded, 2), int64
        ``(t, u)`` with ``t < u``, rows sorted.

    Raises
    ------
    MeshError
        For a non-manifold face (see :func:`celproj.mesh.connectivity.match_faces`).
    """
    neighbor, nface = match_faces(mesh.cells, mesh.n_points)
    return _folded_pairs(mesh.points, mesh.cells, neighbor, nface, fold_tol)


def _fold_cover(pairs: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Greedy set of cells touching every pair: most pairs first, the smaller ``size`` on ties."""
    drop = []
    rest = pairs
    while rest.shape[0]:
        cand, cnt = np.unique(rest, return_counts=True)
        best = cand[np.lexsort((size[cand], -cnt))[0]]
        drop.append(int(best))
        rest = rest[np.all(rest != best, axis=1)]
    return np.sort(np.array(drop, dtype=np.int64))


def _pairs_text(pairs: np.ndarray, limit: int = 6) -> str:
    shown = ", ".join(f"({int(a)}, {int(b)})" for a, b in pairs[:limit])
    more = f", ... {pairs.shape[0] - limit} more" if pairs.shape[0] > limit else ""
    return shown + more


def _check_finite(arr: np.ndarray, what: str):
    bad = ~np.isfinite(arr)
    if bad.ndim > 1:
        bad = bad.any(axis=1)
    if np.any(bad):
        idx = np.flatnonzero(bad)
        raise MeshError(f"{what} of {idx.size} vertices are NaN or infinite (vertices {format_indices(idx)})")


def validate(mesh: TetMesh, *, fix_orientation: bool = True, drop_degenerate: bool = False,
             remove_unused: bool = True, zero_tol: float = 1e-12, quality_tol: float = 1e-3,
             folded: str = "warn", fold_tol: float = 1e-10, return_report: bool = False):
    """Check a mesh and repair what may be repaired.

    Parameters
    ----------
    mesh : TetMesh
    fix_orientation : bool
        Swap vertices 2 and 3 of negatively oriented cells (with a :class:`MeshRepairWarning`);
        if False, inverted cells are a :class:`MeshError`.
    drop_degenerate : bool
        Remove zero-volume cells (including cells with a repeated vertex) and near-degenerate
        cells (with a :class:`MeshRepairWarning`). If False, repeated vertices are an error,
        zero-volume cells are kept with a :class:`MeshQualityWarning`, near-degenerate cells
        are only listed in the report.
    remove_unused : bool
        Remove vertices no cell uses (with a :class:`MeshRepairWarning`); if False they stay.
    zero_tol, quality_tol : float
        Thresholds of the module docstring.
    folded : {"warn", "error", "drop", "ignore"}
        Interior faces whose two cells lie on the same side (overlapping cells): keep them
        with a :class:`MeshQualityWarning` naming the cell pairs, raise a :class:`MeshError`,
        drop a greedy cover of them (with a :class:`MeshRepairWarning`), or only list them
        in the report. Always listed in ``ValidationReport.folded``.
    fold_tol : float
        Relative coplanarity tolerance of the fold test (module docstring).
    return_report : bool
        Also return the :class:`ValidationReport`.

    Returns
    -------
    TetMesh or (TetMesh, ValidationReport)
        The input object itself when nothing changed.

    Raises
    ------
    MeshError
        For the rules the module docstring lists as errors.
    """
    if folded not in ("warn", "error", "drop", "ignore"):
        raise ValueError(f"folded must be 'warn', 'error', 'drop' or 'ignore', got {folded!r}")
    rep = ValidationReport()
    _check_finite(mesh.points, "coordinates")
    _check_finite(mesh.scalars, f"scalar values ({mesh.scalar_name})")
    for k, v in mesh.point_data.items():
        if k != mesh.scalar_name:
            _check_finite(v, f"point field {k!r} values")
    cells = mesh.cells
    m = cells.shape[0]
    if m == 0:
        raise MeshError("mesh has no cells")
    out = (cells < 0) | (cells >= mesh.n_points)
    if np.any(out):
        bad = np.flatnonzero(out.any(axis=1))
        t = int(bad[0])
        raise MeshError(f"vertex index out of range [0, {mesh.n_points}) in {bad.size} cells "
                        f"(cells {format_indices(bad)}; cell {t} = {cells[t].tolist()})")
    sc = np.sort(cells, axis=1)
    repeated = np.any(sc[:, 1:] == sc[:, :-1], axis=1)
    if np.any(repeated) and not drop_degenerate:
        bad = np.flatnonzero(repeated)
        t = int(bad[0])
        raise MeshError(f"repeated vertex in {bad.size} cells (cells {format_indices(bad)}; cell {t} = "
                        f"{cells[t].tolist()}); pass drop_degenerate=True to drop them")

    keep = np.ones(m, dtype=bool)
    work = mesh
    with np.errstate(over="ignore", invalid="ignore"):
        vol, emax, l2sum = _cell_measures(mesh.points, cells)
        huge = ~(np.isfinite(vol) & np.isfinite(l2sum))
        if np.any(huge):
            bad = np.flatnonzero(huge)
            raise MeshError(f"coordinates too large: the edge lengths or volumes of {bad.size} cells "
                            f"overflow float64 (cells {format_indices(bad)}; coordinates up to "
                            f"{float(np.abs(mesh.points).max()):.3g}); scale the mesh down")
        zero = (np.abs(vol) <= zero_tol * emax ** 3) | repeated
        q = _quality(vol, l2sum)
    if np.all(zero):
        span = mesh.corners[1] - mesh.corners[0]
        flat = [a for a, d in zip("xyz", span) if d == 0]
        if len(flat) == 3:
            how = "the vertices coincide"
        elif flat:
            how = f"its points all have the same {' and '.join(flat)}"
        elif np.all(emax == 0):
            how = (f"the mesh spans {float(span.max()):.3g}: its edge lengths underflow "
                   f"float64; scale it up")
        else:
            how = "every cell is flat"
        raise MeshError(f"all {m} cells have zero volume ({how}): a tetrahedral mesh needs "
                        f"cells with volume")
    near = (q < quality_tol) & ~zero
    rep.zero_volume = np.flatnonzero(zero)
    rep.near_degenerate = np.flatnonzero(near)
    if drop_degenerate and (np.any(zero) or np.any(near)):
        keep &= ~(zero | near)
        rep.dropped = np.flatnonzero(~keep)
        msg = (f"dropped {rep.dropped.size} degenerate cells ({int(zero.sum())} of zero volume, "
               f"{int(near.sum())} with quality < {quality_tol:g}): cells {format_indices(rep.dropped)}")
        rep.actions.append(msg)
        warnings.warn(msg, MeshRepairWarning, stacklevel=2)
    elif np.any(zero):
        warnings.warn(f"{int(zero.sum())} cells have zero volume (cells {format_indices(rep.zero_volume)}); "
                      f"kept (pass drop_degenerate=True to drop them)", MeshQualityWarning, stacklevel=2)

    inverted = (vol < 0) & keep & ~zero
    new_cells = cells
    if np.any(inverted):
        bad = np.flatnonzero(inverted)
        if not fix_orientation:
            raise MeshError(f"{bad.size} cells are inverted (negative volume): cells {format_indices(bad)}; "
                            f"pass fix_orientation=True to swap their vertices 2 and 3")
        new_cells = cells.copy()
        new_cells[bad] = new_cells[bad][:, [0, 1, 3, 2]]
        rep.flipped = bad
        msg = f"fixed the orientation of {bad.size} inverted cells (swapped vertices 2 and 3): cells {format_indices(bad)}"
        rep.actions.append(msg)
        warnings.warn(msg, MeshRepairWarning, stacklevel=2)
    if not np.all(keep):
        new_cells = new_cells[keep]
    if new_cells.shape[0] == 0:
        raise MeshError("no cells left after dropping degenerate cells")
    kept_idx = np.flatnonzero(keep)

    # Duplicated cells: the same vertex set twice gives faces that pair up wrongly.
    sk = np.sort(new_cells, axis=1)
    o = np.lexsort(sk.T[::-1])
    dup = np.all(sk[o][1:] == sk[o][:-1], axis=1)
    if np.any(dup):
        j = int(np.flatnonzero(dup)[0])
        pair = kept_idx[np.sort(o[j:j + 2])]
        raise MeshError(f"cells {int(pair[0])} and {int(pair[1])} have the same vertices "
                        f"{sk[o[j]].tolist()} ({int(dup.sum())} duplicated cells in all)")
    # Non-manifold faces (the error message names input cell indices).
    try:
        neighbor, nface = match_faces(new_cells, mesh.n_points)
    except MeshError as e:
        if np.all(keep):
            raise
        raise MeshError(f"{e} [cell indices after dropping {rep.dropped.size} degenerate cells]") from None

    # Folded faces: overlapping cells that every per-cell check passes.
    pairs = _folded_pairs(mesh.points, new_cells, neighbor, nface, fold_tol)
    rep.folded = kept_idx[pairs]
    if pairs.shape[0]:
        what = (f"{pairs.shape[0]} interior faces are folded: their two cells lie on the same side of "
                f"the shared face, so the cells overlap (cell pairs {_pairs_text(rep.folded)})")
        if folded == "error":
            raise MeshError(f"{what}; pass folded='drop' to drop them or folded='warn' to keep them")
        if folded == "warn":
            warnings.warn(f"{what}; kept (pass folded='drop' to drop them, folded='error' to refuse)",
                          MeshQualityWarning, stacklevel=2)
        elif folded == "drop":
            local = _fold_cover(pairs, np.abs(vol[kept_idx]))
            gone = kept_idx[local]
            msg = (f"dropped {gone.size} cells to remove {pairs.shape[0]} folded faces (cells on the same side "
                   f"of their shared face; pairs {_pairs_text(rep.folded)}): cells {format_indices(gone)}")
            rep.actions.append(msg)
            warnings.warn(msg, MeshRepairWarning, stacklevel=2)
            keep[gone] = False
            rep.dropped = np.flatnonzero(~keep)
            sel = np.ones(new_cells.shape[0], dtype=bool)
            sel[local] = False
            new_cells = new_cells[sel]
            kept_idx = kept_idx[sel]
            if new_cells.shape[0] == 0:
                raise MeshError("no cells left after dropping folded cells")

    rep.min_quality = float(q[keep].min())
    points, scalars, pdata = mesh.points, mesh.scalars, mesh.point_data
    used = np.zeros(mesh.n_points, dtype=bool)
    used[new_cells.ravel()] = True
    if remove_unused and not np.all(used):
        rep.removed_vertices = np.flatnonzero(~used)
        remap = np.cumsum(used) - 1
        new_cells = remap[new_cells]
        points, scalars = points[used], scalars[used]
        pdata = {k: v[used] for k, v in pdata.items()}
        msg = f"removed {rep.removed_vertices.size} unused vertices (vertices {format_indices(rep.removed_vertices)})"
        rep.actions.append(msg)
        warnings.warn(msg, MeshRepairWarning, stacklevel=2)
    if new_cells is cells and points is mesh.points:
        work = mesh
    else:
        work = TetMesh(points, new_cells, scalars, pdata, mesh.scalar_name, mesh.name,
                       mesh.notes)
    return (work, rep) if return_report else work
