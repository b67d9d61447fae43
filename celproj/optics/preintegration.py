"""Pre-integration tables of the volume rendering integral of ray segments.

A table holds the RGBA value (:mod:`celproj.optics.optical`) of the segment ``(s_f, s_b, l)`` at
grid nodes

- scalar axes: ``n_s`` nodes ``s_i = s_min + i (s_max - s_min) / (n_s - 1)`` covering the TF
  domain (or a given range),
- length axis: ``n_l`` nodes, ``"linear"``: ``l_k = k l_max / (n_l - 1)``; ``"log"``:
  ``l_0 = 0`` and ``n_l - 1`` nodes geometrically spaced from ``l_max * log_min`` to ``l_max``,

and is looked up (:meth:`PreintegrationTable.lookup`) by trilinear (bilinear) interpolation
between nodes, clamped at the ends, in float64. Texture coordinates of a texture holding the
table with texel centres on the nodes are ``(i + 0.5) / n`` (:meth:`texcoords`).

Builds (``method=``):

``"exact"``
    Every entry is :func:`celproj.optics.optical.segment_integral` of its node: no approximation of
    the attenuation inside the segment (piecewise-analytic optical depth and 8-point
    Gauss-Legendre on sub-pieces of optical depth 1/2, relative error < 1e-13); O(n_s^2)
    segment evaluations per length slice, each costing O(pieces) -- numerically robust for
    stiff extinction (no overflow or NaN at large ``tau l``; ``s_f = s_b`` is a plain
    constant segment).
``"engel"``
    Engel, Kraus & Ertl (2001)'s fast approximation through integral functions
    ``T(s) = int tau``, ``K(s) = int E``: ``alpha = 1 - exp(-l (T(s_b) - T(s_f)) / (s_b - s_f))``
    (exact for linear ``s``), ``C = l (K(s_b) - K(s_f)) / (s_b - s_f)`` (neglects the
    attenuation inside the segment, so it overestimates the colour of thick segments), O(1)
    per entry; for comparison.

Only the table a model needs is built (``table_kind`` of the model: 3D for emission-absorption
and absorption only, 2D per unit length for emission only and depth cueing, 2D for MIP and
isosurfaces), and tables are cached by (transfer function, model, resolution, range, method).

Lengths: the renderer addresses the length axis with physical segment lengths divided by
``l_max``; :func:`length_scales` gives the per-cell normalisation the slides use (each
tetrahedron's longest edge, the ``scale`` vertex attribute) or the global one, and
:func:`table_for_mesh` chooses ``l_max`` = the mesh's longest edge.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .optical import EmissionAbsorption, OpticalModel, _piece_table, get_model, segment_integral
from .transfer import TransferFunction

__all__ = ["PreintegrationTable", "build_table", "table_for_mesh", "length_scales", "clear_cache",
           "table_error", "cache_info"]

_CACHE: dict = {}
_CACHE_MAX = 16


@dataclass(eq=False)
class PreintegrationTable:
    """A pre-integrated RGBA table.

    Attributes
    ----------
    data : ndarray, float64
        ``(n_s, n_s, n_l, 4)`` for ``kind == "3d"``, ``(n_s, n_s, 4)`` otherwise, indexed
        ``[i_f, i_b, (k,) channel]``.
    kind : str
        ``"3d"``, ``"2d"`` or ``"2d_per_length"`` (entries are per unit length; lookup
        multiplies by ``l``).
    s_range : (float, float)
    l_max : float
    length_axis : str
        ``"linear"`` or ``"log"``.
    log_min : float
        First non-zero log node as a fraction of ``l_max``.
    method : str
    model : OpticalModel
    """

    data: np.ndarray
    kind: str
    s_range: tuple
    l_max: float
    length_axis: str
    log_min: float
    method: str
    model: OpticalModel

    @property
    def n_s(self) -> int:
        return int(self.data.shape[0])

    @property
    def n_l(self) -> int:
        return int(self.data.shape[2]) if self.kind == "3d" else 1

    def s_nodes(self) -> np.ndarray:
        return np.linspace(self.s_range[0], self.s_range[1], self.n_s)

    def l_nodes(self) -> np.ndarray:
        return _l_nodes(self.n_l, self.l_max, self.length_axis, self.log_min)

    def _s_index(self, s):
        s0, s1 = self.s_range
        return np.clip((np.asarray(s, np.float64) - s0) / (s1 - s0) * (self.n_s - 1), 0, self.n_s - 1)

    def _l_index(self, l):
        l = np.asarray(l, np.float64)
        n = self.n_l
        if self.length_axis == "linear":
            return np.clip(l / self.l_max * (n - 1), 0, n - 1)
        lmin = self.l_max * self.log_min
        with np.errstate(divide="ignore"):
            li = 1.0 + np.log(np.maximum(l, lmin) / lmin) / np.log(self.l_max / lmin) * (n - 2)
        return np.clip(np.where(l < lmin, l / lmin, li), 0, n - 1)

    def texcoords(self, sf, sb, l=None):
        """Texture coordinates ``(u, v[, w])`` in [0, 1] with texel centres on the nodes."""
        out = [(self._s_index(sf) + 0.5) / self.n_s, (self._s_index(sb) + 0.5) / self.n_s]
        if self.kind == "3d":
            out.append((self._l_index(l) + 0.5) / self.n_l)
        return tuple(out)

    def lookup(self, sf, sb, l=None) -> np.ndarray:
        """Trilinear (3D) or bilinear (2D) interpolation in float64.

        Parameters
        ----------
        sf, sb, l : array_like
            Broadcast together; ``l`` is required for ``"3d"`` and ``"2d_per_length"``.

        Returns
        -------
        ndarray, shape (broadcast shape) + (4,), float64
        """
        if self.kind != "2d" and l is None:
            raise ValueError(f"a {self.kind} table needs the segment length l")
        arrs = np.broadcast_arrays(*(np.asarray(a, np.float64) for a in ((sf, sb, l) if l is not None else (sf, sb))))
        shape = arrs[0].shape
        fi = self._s_index(arrs[0].ravel())
        bi = self._s_index(arrs[1].ravel())
        idx = [fi, bi]
        if self.kind == "3d":
            idx.append(self._l_index(arrs[2].ravel()))
        res = np.zeros((fi.size, 4))
        lo = [np.minimum(np.floor(x).astype(np.int64), d - 2 if d > 1 else 0) for x, d in zip(idx, self.data.shape)]
        fr = [x - i for x, i in zip(idx, lo)]
        dims = len(idx)
        for corner in range(1 << dims):
            w = np.ones(fi.size)
            ii = []
            for a in range(dims):
                bit = (corner >> a) & 1
                w = w * (fr[a] if bit else 1.0 - fr[a])
                ii.append(np.minimum(lo[a] + bit, self.data.shape[a] - 1))
            res += w[:, None] * self.data[tuple(ii)]
        if self.kind == "2d_per_length":
            res = res * arrs[2].ravel()[:, None]
        return res.reshape(shape + (4,))


def _l_nodes(n_l, l_max, axis, log_min):
    if axis == "linear":
        return np.linspace(0.0, l_max, n_l)
    if axis == "log":
        if n_l < 3:
            raise ValueError("a log length axis needs n_l >= 3")
        return np.r_[0.0, np.geomspace(l_max * log_min, l_max, n_l - 1)]
    raise ValueError(f"length_axis must be 'linear' or 'log', got {axis!r}")


def _engel(tf, model, s, ln):
    """Engel et al. 2001 approximation: ``(n_s, n_s, n_l, 4)`` from the exact integral functions
    of ``tau`` and of the emission over [s_f, s_b] (computed once per (s_f, s_b))."""
    SF, SB = np.meshgrid(s, s, indexing="ij")
    mt, mct, mc = _piece_table(tf, SF.ravel(), SB.ravel())
    sep = getattr(model, "emission", "associated") == "separate"
    e = (mc * model.emission_scale if sep else mct).reshape(s.size, s.size, 1, 3)
    mt = mt.reshape(s.size, s.size, 1)
    alpha = -np.expm1(-mt * ln[None, None, :])
    C = e * ln[None, None, :, None]
    return np.concatenate([C, alpha[..., None]], axis=-1)


def build_table(tf: TransferFunction | None, model="emission_absorption", *, n_s: int = 64, n_l: int = 32,
                l_max: float = 1.0, s_range=None, length_axis: str = "linear", log_min: float = 1e-3,
                method: str = "exact", cache: bool = True) -> PreintegrationTable:
    """Build (or fetch from the cache) the table a model needs.

    Parameters
    ----------
    tf : TransferFunction or None
        None only for :class:`~celproj.optics.optical.Isosurface`.
    model : OpticalModel or str
    n_s : int
        Nodes per scalar axis (e.g. 32 to 512).
    n_l : int
        Nodes on the length axis (e.g. 16 to 256); ignored by 2D tables.
    l_max : float
        Longest segment (mesh units): the mesh's longest edge.
    s_range : (float, float), optional
        Default: the TF's domain (for isosurfaces: the iso-values padded by 1).
    length_axis : {"linear", "log"}
    log_min : float
    method : {"exact", "engel"}
        ``"engel"`` only for emission-absorption.
    cache : bool

    Returns
    -------
    PreintegrationTable
    """
    model = get_model(model)
    if n_s < 2:
        raise ValueError("n_s must be >= 2")
    if not (l_max > 0 and np.isfinite(l_max)):
        raise ValueError(f"l_max must be positive and finite, got {l_max}")
    if method not in ("exact", "engel"):
        raise ValueError(f"method must be 'exact' or 'engel', got {method!r}")
    if method == "engel" and not isinstance(model, EmissionAbsorption):
        raise ValueError("the Engel approximation is an emission-absorption build")
    if s_range is None:
        if tf is not None:
            s_range = tf.domain
        else:
            iso = np.asarray(model.isovalues)
            s_range = (float(iso.min()) - 1.0, float(iso.max()) + 1.0)
    s_range = (float(s_range[0]), float(s_range[1]))
    if not s_range[1] > s_range[0]:
        raise ValueError(f"scalar range must have s_max > s_min, got {s_range}")
    kind = model.table_kind
    n_l_eff = n_l if kind == "3d" else 1
    key = (tf.key if tf is not None else None, model.key, n_s, n_l_eff, float(l_max), s_range, length_axis,
           float(log_min), method)
    if cache and key in _CACHE:
        return _CACHE[key]
    s = np.linspace(s_range[0], s_range[1], n_s)
    if kind == "3d":
        ln = _l_nodes(n_l, l_max, length_axis, log_min)
        if method == "engel":
            data = _engel(tf, model, s, ln)
        else:
            S_f, S_b, L = np.meshgrid(s, s, ln, indexing="ij")
            data = segment_integral(tf, S_f, S_b, L, model)
    else:
        S_f, S_b = np.meshgrid(s, s, indexing="ij")
        one = np.ones_like(S_f)
        data = segment_integral(tf, S_f, S_b, one, model)
    tab = PreintegrationTable(np.ascontiguousarray(data), kind, s_range, float(l_max), length_axis,
                              float(log_min), method, model)
    if cache:
        if len(_CACHE) >= _CACHE_MAX:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = tab
    return tab


def clear_cache() -> None:
    """Forget all cached tables."""
    _CACHE.clear()


def cache_info() -> int:
    """Number of cached tables."""
    return len(_CACHE)


def length_scales(mesh, mode: str = "global") -> np.ndarray:
    """``(n_cells,)`` float64 length normalisation per cell.

    ``"per_cell"``: each tetrahedron's longest edge (the slides' ``scale`` attribute, which
    normalises the ray parameters to [0, 1] for the minimum texture); ``"global"``: the
    mesh's longest edge for every cell (the table's ``l_max``).
    """
    if mode == "per_cell":
        return mesh.max_edge_lengths().copy()
    if mode == "global":
        return np.full(mesh.n_cells, mesh.max_edge_length())
    raise ValueError(f"mode must be 'global' or 'per_cell', got {mode!r}")


def table_for_mesh(mesh, tf, model="emission_absorption", **kw) -> PreintegrationTable:
    """:func:`build_table` with ``l_max`` = the mesh's longest edge and the TF's domain."""
    kw.setdefault("l_max", mesh.max_edge_length())
    return build_table(tf, model, **kw)


def table_error(table: PreintegrationTable, tf, n: int = 2000, seed: int = 0) -> dict:
    """Error of table lookups against :func:`~celproj.optics.optical.segment_integral` for ``n``
    random segments (scalars uniform in the table's range, lengths uniform in [0, l_max]).

    Returns
    -------
    dict
        ``max`` and ``rms`` absolute error over all four channels.
    """
    rng = np.random.default_rng(seed)
    s0, s1 = table.s_range
    sf = rng.uniform(s0, s1, n)
    sb = rng.uniform(s0, s1, n)
    l = rng.uniform(0, table.l_max, n)
    ref = segment_integral(tf, sf, sb, l, table.model)
    got = table.lookup(sf, sb, l if table.kind != "2d" else None)
    err = np.abs(got - ref)
    return {"max": float(err.max()), "rms": float(np.sqrt(np.mean(err ** 2)))}
