"""Structured hexahedral grids split into conforming tetrahedra.

Hexahedral grids are split into tetrahedra with :func:`hex_grid_cells`:

``split=5``
    five tetrahedra per hexahedron: a central tetrahedron on the four corners whose *global*
    index parity ``(i + j + k) mod 2`` is even, and four corner tetrahedra. Because the choice
    follows the global parity, the diagonals of a face shared by two hexahedra agree, so the
    tetrahedral mesh conforms.
``split=6``
    six tetrahedra around the main diagonal (Kuhn / Freudenthal split: one per axis
    permutation); every face gets the diagonal from its lowest to its highest corner, which
    conforms too.

The 5-split has two conforming variants, ``parity=0`` (central tetrahedron on the even
corners) and ``parity=1`` (on the odd corners). A curvilinear grid may have hexahedra that are
folded at a corner (negative Jacobian there); a corner tetrahedron at such a corner is
inverted, and orienting it positively makes it overlap its neighbours (a *folded* face, see
:func:`celproj.mesh.validate.folded_faces`). :func:`structured_tets` with ``parity="auto"`` takes
the variant with fewer inverted tetrahedra (``0`` on a tie): the shipped combustion chamber
has two such hexahedra and no inverted tetrahedron with ``parity=1``.
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError

__all__ = ["hex_grid_cells", "structured_tets", "inverted_split_cells", "orient_positive"]

# Corner c of a hexahedron is (di, dj, dk) = (c & 1, (c >> 1) & 1, (c >> 2) & 1).
_SPLIT5_EVEN = np.array([[0, 3, 5, 6], [1, 0, 3, 5], [2, 0, 3, 6], [4, 0, 5, 6], [7, 3, 5, 6]])
_SPLIT5_ODD = np.array([[1, 2, 4, 7], [0, 1, 2, 4], [3, 1, 2, 7], [5, 1, 4, 7], [6, 2, 4, 7]])
_SPLIT6 = np.array([[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]])


def orient_positive(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Swap vertices 2 and 3 of negatively oriented cells (used by the grid splitters)."""
    p = points[cells]
    e1, e2, e3 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    neg = np.einsum("ij,ij->i", e1, np.cross(e2, e3)) < 0
    if np.any(neg):
        cells = cells.copy()
        cells[neg] = cells[neg][:, [0, 1, 3, 2]]
    return cells


def hex_grid_cells(shape: tuple[int, int, int], split: int = 5, mask: np.ndarray | None = None,
                   parity: int = 0) -> np.ndarray:
    """Tetrahedra of a structured grid of ``ni x nj x nk`` points (i fastest).

    Parameters
    ----------
    shape : (ni, nj, nk)
        Number of grid points per axis; point ``(i, j, k)`` has index ``i + ni*(j + nj*k)``.
    split : {5, 6}
        Tetrahedra per hexahedron (module docstring).
    mask : ndarray of bool, shape (ni-1, nj-1, nk-1) indexed [i, j, k], optional
        Hexahedra to keep (all if None).
    parity : {0, 1}
        ``split=5`` only: the central tetrahedron sits on the corners with
        ``(i + j + k + parity) mod 2 == 0`` (global indices); both variants conform.

    Returns
    -------
    ndarray, shape (n_hex * split, 4), int64
        Unoriented cells (see :func:`orient_positive`).
    """
    ni, nj, nk = (int(v) for v in shape)
    if min(ni, nj, nk) < 2:
        raise MeshError(f"a hexahedral grid needs at least 2 points per axis, got {shape}")
    if split not in (5, 6):
        raise ValueError(f"split must be 5 or 6 tetrahedra per hexahedron, got {split}")
    if parity not in (0, 1):
        raise ValueError(f"parity must be 0 or 1, got {parity!r}")
    # Hexahedra numbered with i fastest, like the points.
    kk, jj, ii = (a.ravel() for a in np.meshgrid(np.arange(nk - 1), np.arange(nj - 1), np.arange(ni - 1),
                                                 indexing="ij"))
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (ni - 1, nj - 1, nk - 1):
            raise ValueError(f"mask must have shape {(ni - 1, nj - 1, nk - 1)}, got {mask.shape}")
        keep = mask[ii, jj, kk]
        ii, jj, kk = ii[keep], jj[keep], kk[keep]
    base = ii + ni * (jj + nj * kk)
    c = np.arange(8)
    off = (c & 1) + ni * (((c >> 1) & 1) + nj * ((c >> 2) & 1))
    corners = base[:, None] + off[None, :]                      # (n_hex, 8)
    if split == 6:
        return corners[:, _SPLIT6].reshape(-1, 4).astype(np.int64)
    odd = ((ii + jj + kk + parity) & 1).astype(bool)
    tets = np.where(odd[:, None, None], _SPLIT5_ODD[None], _SPLIT5_EVEN[None])   # (n_hex, 5, 4)
    rows = np.arange(corners.shape[0])[:, None, None]
    return corners[rows, tets].reshape(-1, 4).astype(np.int64)


def _split_signs(split: int, parity: int) -> np.ndarray:
    """Orientation sign of every tetrahedron of the split on the unit cube, ``(2 or 1, split)``:
    row 0 for hexahedra of even ``i + j + k``, row 1 for odd ones."""
    c = np.arange(8)
    cube = np.stack([c & 1, (c >> 1) & 1, (c >> 2) & 1], axis=1).astype(np.float64)
    tabs = [_SPLIT6] if split == 6 else ([_SPLIT5_EVEN, _SPLIT5_ODD] if parity == 0 else [_SPLIT5_ODD, _SPLIT5_EVEN])
    out = []
    for tab in tabs:
        p = cube[tab]
        out.append(np.sign(np.linalg.det(p[:, 1:] - p[:, :1])))
    return np.array(out)


def inverted_split_cells(points: np.ndarray, shape, split: int = 5, mask=None, parity: int = 0) -> np.ndarray:
    """Tetrahedra of :func:`hex_grid_cells` whose orientation disagrees with the grid's.

    A tetrahedron of the split is inverted when its signed volume has the opposite sign of
    the same tetrahedron on the unit cube times the grid's handedness (the sign of the
    volume-weighted majority). Only a hexahedron with a non-positive Jacobian somewhere (folded
    in the data) has one; orienting it positively makes it overlap its neighbours.

    Returns
    -------
    ndarray of int64
        Indices into ``hex_grid_cells(shape, split, mask, parity)``.
    """
    cells = hex_grid_cells(shape, split, mask, parity)
    p = points[cells]
    e1, e2, e3 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    vol = np.einsum("ij,ij->i", e1, np.cross(e2, e3))
    ni, nj, nk = (int(v) for v in shape)
    kk, jj, ii = (a.ravel() for a in np.meshgrid(np.arange(nk - 1), np.arange(nj - 1), np.arange(ni - 1),
                                                 indexing="ij"))
    if mask is not None:
        keep = np.asarray(mask, dtype=bool)[ii, jj, kk]
        ii, jj, kk = ii[keep], jj[keep], kk[keep]
    signs = _split_signs(split, parity)
    row = ((ii + jj + kk) & 1) if split == 5 else np.zeros(ii.size, np.int64)
    ref = signs[row].reshape(-1)                                 # (n_hex * split,)
    w = vol * ref
    hand = 1.0 if w.sum() >= 0 else -1.0
    return np.flatnonzero(w * hand < 0).astype(np.int64)


def structured_tets(points: np.ndarray, shape, split: int = 5, mask=None, parity=0):
    """Split a structured grid whose ``points`` are ``(ni*nj*nk, 3)`` (i fastest); cells oriented.

    ``parity`` is 0, 1 or ``"auto"`` (``split=5``: the variant with fewer inverted tetrahedra,
    :func:`inverted_split_cells`; 0 on a tie). Inverted tetrahedra that remain are oriented
    positively like all others and show up as folded faces in :func:`celproj.mesh.validate.validate`.
    """
    if parity == "auto":
        parity = 0
        if split == 5:
            n0 = inverted_split_cells(points, shape, split, mask, 0).size
            if n0 and inverted_split_cells(points, shape, split, mask, 1).size < n0:
                parity = 1
    cells = hex_grid_cells(shape, split, mask, parity)
    return orient_positive(points, cells)
