"""Built-in meshes: tetrahedralised boxes of analytic fields, one tetrahedron, non-convex
shapes, and the default scene of the quick start (the combustion chamber).

The hexahedron splits (:func:`hex_grid_cells`, :func:`structured_tets`) live in
:mod:`celproj.mesh.structured` and are importable from here too.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .structured import (hex_grid_cells, inverted_split_cells, orient_positive,
                         structured_tets)
from .tetmesh import TetMesh

__all__ = ["hex_grid_cells", "structured_tets", "inverted_split_cells", "box",
           "single_tetrahedron", "hollow_box", "notched_box", "default_scene", "FIELDS",
           "orient_positive"]

def _radial(x, y, z):
    return np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2)


def _sine(x, y, z):
    return 0.5 + 0.5 * np.sin(2 * np.pi * x) * np.sin(2 * np.pi * y) * np.sin(2 * np.pi * z)


def _linear(x, y, z):
    return (x + y + z) / 3.0


def _marschner_lobb(x, y, z, fm=6.0, alpha=0.25):
    # Marschner & Lobb (1994) test signal on [0,1]^3 (mapped from [-1,1]^3); range [0, 1].
    X, Y, Z = 2 * x - 1, 2 * y - 1, 2 * z - 1
    r = np.sqrt(X * X + Y * Y)
    rho = np.cos(2 * np.pi * fm * np.cos(np.pi * r / 2))
    return (1 - np.sin(np.pi * Z / 2) + alpha * (1 + rho)) / (2 * (1 + alpha))


#: Analytic fields on the unit cube, ``f(x, y, z) -> s`` (vectorised).
FIELDS: dict[str, Callable] = {"radial": _radial, "sine": _sine, "linear": _linear,
                               "marschner_lobb": _marschner_lobb}


def _grid(n, bounds, jitter, seed):
    if np.isscalar(n):
        n = (int(n),) * 3
    n = tuple(int(v) for v in n)
    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    axes = [np.linspace(lo[a], hi[a], n[a] + 1) for a in range(3)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")   # i fastest
    pts = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    if jitter:
        rng = np.random.default_rng(seed)
        h = (hi - lo) / np.array(n)
        # Interior points only, so the box keeps its faces flat.
        inner = np.all((pts > lo + 0.5 * h) & (pts < hi - 0.5 * h), axis=1)
        pts[inner] += rng.uniform(-jitter, jitter, size=(int(inner.sum()), 3)) * h
    return pts, (n[0] + 1, n[1] + 1, n[2] + 1), lo, hi


def _field_values(field, pts, lo, hi):
    u = (pts - lo) / np.where(hi > lo, hi - lo, 1.0)
    if callable(field):
        return np.asarray(field(pts[:, 0], pts[:, 1], pts[:, 2]), dtype=np.float64), getattr(field, "__name__", "field")
    if field not in FIELDS:
        raise ValueError(f"unknown field {field!r}; built-in fields: {', '.join(FIELDS)}")
    return FIELDS[field](u[:, 0], u[:, 1], u[:, 2]), field


def _compact(points, cells, scalars, name, desc):
    used = np.zeros(points.shape[0], bool)
    used[cells.ravel()] = True
    remap = np.cumsum(used) - 1
    return TetMesh(points[used], remap[cells], scalars[used], {}, name, desc)


def box(n=8, *, cells: int | None = None, field="radial", bounds=((0, 0, 0), (1, 1, 1)),
        split: int = 5, jitter: float = 0.0, seed: int = 0) -> TetMesh:
    """A tetrahedralised box carrying an analytic scalar field.

    Parameters
    ----------
    n : int or (nx, ny, nz)
        Hexahedra per axis (the mesh has ``split * nx * ny * nz`` cells).
    cells : int, optional
        Instead of ``n``: about this many cells (cube with ``n = round((cells/split)^(1/3))``).
    field : str or callable
        A name in :data:`FIELDS` (evaluated on coordinates mapped to the unit cube) or
        ``f(x, y, z)`` on the actual coordinates.
    bounds : ((x0, y0, z0), (x1, y1, z1))
    split : {5, 6}
    jitter : float
        Random displacement of interior vertices, as a fraction of the grid spacing
        (keep below about 0.2 to avoid inverted cells).
    seed : int

    Returns
    -------
    TetMesh
        Positively oriented, convex.
    """
    if cells is not None:
        n = max(1, int(round((cells / split) ** (1.0 / 3.0))))
    pts, shape, lo, hi = _grid(n, bounds, jitter, seed)
    s, name = _field_values(field, pts, lo, hi)
    c = structured_tets(pts, shape, split)
    return TetMesh(pts, c, s, {}, name, f"box(n={n}, field={name}, split={split})")


def single_tetrahedron(scalars=(0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0)) -> TetMesh:
    """One positively oriented tetrahedron on ``(0,0,0), (1,0,0), (0,1,0), (0,0,1)``."""
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    return TetMesh(pts, np.array([[0, 1, 2, 3]]), np.asarray(scalars, dtype=np.float64), {},
                   "scalar", "single tetrahedron")


def hollow_box(n=8, *, hole=0.5, field="radial", split: int = 5) -> TetMesh:
    """A box with a closed cubic cavity in its middle (non-convex: two boundary surfaces).

    ``hole`` is the cavity's edge as a fraction of the box edge; ``n`` (even for a centred
    cavity) hexahedra per axis.
    """
    pts, shape, lo, hi = _grid(n, ((0, 0, 0), (1, 1, 1)), 0.0, 0)
    nh = np.array(shape) - 1
    centres = [(np.arange(k) + 0.5) / k for k in nh]
    cx, cy, cz = np.meshgrid(*centres, indexing="ij")
    inside = (np.abs(cx - 0.5) < hole / 2) & (np.abs(cy - 0.5) < hole / 2) & (np.abs(cz - 0.5) < hole / 2)
    if not inside.any() or inside.all():
        raise ValueError(f"hole={hole} with n={n} leaves no cavity or no cells")
    s, name = _field_values(field, pts, lo, hi)
    c = structured_tets(pts, shape, split, ~inside)
    return _compact(pts, c, s, name, f"hollow_box(n={n}, hole={hole})")


def notched_box(n=8, *, notch=0.5, field="radial", split: int = 5) -> TetMesh:
    """A box with a slot cut from the top through its whole depth (a U shape; non-convex).

    The slot spans the middle ``notch`` fraction in x and the upper half in z, for all y, so
    rays along x re-enter the mesh.
    """
    pts, shape, lo, hi = _grid(n, ((0, 0, 0), (1, 1, 1)), 0.0, 0)
    nh = np.array(shape) - 1
    centres = [(np.arange(k) + 0.5) / k for k in nh]
    cx, cy, cz = np.meshgrid(*centres, indexing="ij")
    cut = (np.abs(cx - 0.5) < notch / 2) & (cz > 0.5)
    s, name = _field_values(field, pts, lo, hi)
    c = structured_tets(pts, shape, split, ~cut)
    return _compact(pts, c, s, name, f"notched_box(n={n}, notch={notch})")


def default_scene(scalar: str = "density") -> TetMesh:
    """The quick start's scene: the shipped combustion chamber, 215,040 tetrahedra."""
    from .readers import load_combustion_chamber
    return load_combustion_chamber(scalar=scalar)
