"""Triangle rasterization (GL 1.4 §3.5.1): coverage, barycentrics and attribute interpolation.

Coverage is decided exactly, in integers: window coordinates are snapped to a fixed-point grid
of ``subpixel_bits`` fraction bits (8 by default, like the hardware of 2002), the three edge
functions are evaluated in int64 at the pixel centres (i + 1/2, j + 1/2), and a fragment centre
lying exactly on an edge belongs to the triangle for which that edge is a *left* or *top* edge
(FAITHFULNESS 75). Two triangles that share an edge therefore cover each pixel centre of that
edge exactly once, whatever their order or orientation.

Two executors produce the same fragments, bit for bit: :func:`_raster_numpy` (vectorised NumPy,
the reference) and :func:`_raster_numba` (a ``numba.njit`` kernel, the hot path). Both only do
integer arithmetic plus one IEEE float64 division per barycentric, so they cannot differ.

Interpolation (:func:`interpolate`) follows eq. 3.6 with alpha = 1 for every component
(s, t, r and q separately, FAITHFULNESS 76), in float64, rounded once to float32; window depth is
interpolated linearly in window space.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..runtime import jit, run_lanes

__all__ = [
    "DEFAULT_SUBPIXEL_BITS",
    "RasterResult",
    "TriangleSetup",
    "setup_triangles",
    "snap",
    "rasterize",
    "interpolate",
    "perspective_weights",
    "interpolate_weighted",
    "interpolate_vertices",
    "interpolate_depth",
    "texture_lod",
]

#: Fraction bits of the window-coordinate grid on which coverage is decided.
DEFAULT_SUBPIXEL_BITS = 8


@dataclass
class RasterResult:
    """The fragments of a batch of triangles, before attribute interpolation.

    Attributes
    ----------
    x, y : int32 (N,)
        Window pixel of each fragment (centre at x + 1/2, y + 1/2).
    tri : int32 (N,)
        Index of the triangle (into the batch given to :func:`rasterize`) of each fragment.
        Fragments are ordered by triangle, then bottom-to-top rows, then left to right.
    bary : float64 (N, 3)
        Window-space barycentrics (a0, a1, a2) of the fragment centre with respect to the
        snapped vertices; they sum to 1 up to rounding.
    dbdx, dbdy : float64 (T, 3)
        Per triangle, the derivative of each barycentric per pixel step in x and in y
        (used for texture level of detail).
    """

    x: np.ndarray
    y: np.ndarray
    tri: np.ndarray
    bary: np.ndarray
    dbdx: np.ndarray
    dbdy: np.ndarray

    def __len__(self) -> int:
        return int(self.x.shape[0])


def snap(xw: np.ndarray, subpixel_bits: int = DEFAULT_SUBPIXEL_BITS) -> np.ndarray:
    """Window coordinates to the fixed-point grid: round(x * 2^bits), halves rounded up.

    Parameters
    ----------
    xw : float32 or float64 array
    subpixel_bits : int

    Returns
    -------
    int64 array of the same shape
    """
    scale = float(1 << subpixel_bits)
    v = np.floor(np.asarray(xw, np.float64) * scale + 0.5)
    # Coordinates beyond the int range (impossible after clipping, but a huge viewport could
    # ask for them) are clamped so the int64 edge products cannot overflow.
    lim = float(1 << 40)
    return np.clip(np.nan_to_num(v, nan=0.0), -lim, lim).astype(np.int64)


def _setup(X: np.ndarray, Y: np.ndarray, one: int):
    """Per-triangle setup shared by both executors (vectorised; int64 exact)."""
    x0, x1, x2 = X[:, 0], X[:, 1], X[:, 2]
    y0, y1, y2 = Y[:, 0], Y[:, 1], Y[:, 2]
    area = (x2 - x1) * (y0 - y1) - (y2 - y1) * (x0 - x1)
    sgn = np.where(area < 0, -1, 1).astype(np.int64)
    # Edge k is the edge opposite vertex k, directed so that the interior is on its left
    # after normalising to counter-clockwise (positive) orientation.
    ex = np.stack([x2 - x1, x0 - x2, x1 - x0], axis=1) * sgn[:, None]
    ey = np.stack([y2 - y1, y0 - y2, y1 - y0], axis=1) * sgn[:, None]
    # Top-left rule, y up: a left edge runs downwards (dy < 0); a top edge is horizontal with
    # the interior below it (dy == 0, dx < 0). Ties on those edges are inside.
    topleft = (ey < 0) | ((ey == 0) & (ex < 0))
    bias = topleft.astype(np.int64)  # E + bias > 0  <=>  E > 0, or E == 0 on a top-left edge
    return area * sgn, ex, ey, bias


def _bbox(X, Y, bounds, half, one, bits):
    bx0, by0, bx1, by1 = bounds
    # element-wise over the three columns: the same integers as X.min(axis=1), several times
    # faster for (T, 3) than a reduction along the short axis
    minx = np.minimum(np.minimum(X[:, 0], X[:, 1]), X[:, 2])
    maxx = np.maximum(np.maximum(X[:, 0], X[:, 1]), X[:, 2])
    miny = np.minimum(np.minimum(Y[:, 0], Y[:, 1]), Y[:, 2])
    maxy = np.maximum(np.maximum(Y[:, 0], Y[:, 1]), Y[:, 2])
    # pixel i is a candidate iff its centre i*one + half lies in [min, max]
    i0 = np.maximum(-((-(minx - half)) >> bits), bx0)
    i1 = np.minimum((maxx - half) >> bits, bx1 - 1)
    j0 = np.maximum(-((-(miny - half)) >> bits), by0)
    j1 = np.minimum((maxy - half) >> bits, by1 - 1)
    return i0, i1, j0, j1


@jit(fastmath=False, nogil=True)
def _count_kernel(X, Y, ex, ey, bias, area, i0, i1, j0, j1, one, half, counts):
    for t in range(X.shape[0]):
        if area[t] == 0:
            counts[t] = 0
            continue
        c = 0
        for j in range(j0[t], j1[t] + 1):
            py = j * one + half
            # edge function E_k(P) = ex_k*(Py - Ay_k) - ey_k*(Px - Ax_k), A_k the edge start
            for i in range(i0[t], i1[t] + 1):
                px = i * one + half
                e0 = ex[t, 0] * (py - Y[t, 1]) - ey[t, 0] * (px - X[t, 1]) + bias[t, 0]
                e1 = ex[t, 1] * (py - Y[t, 2]) - ey[t, 1] * (px - X[t, 2]) + bias[t, 1]
                e2 = ex[t, 2] * (py - Y[t, 0]) - ey[t, 2] * (px - X[t, 0]) + bias[t, 2]
                if e0 > 0 and e1 > 0 and e2 > 0:
                    c += 1
        counts[t] = c


@jit(fastmath=False, nogil=True)
def _fill_kernel(X, Y, ex, ey, bias, area, i0, i1, j0, j1, one, half, offsets,
                 ox, oy, otri, obary, tbase):
    # the triangles given are tbase, tbase + 1, ...; offsets index the whole output
    for t in range(X.shape[0]):
        if area[t] == 0:
            continue
        k = offsets[t]
        a = np.float64(area[t])
        for j in range(j0[t], j1[t] + 1):
            py = j * one + half
            for i in range(i0[t], i1[t] + 1):
                px = i * one + half
                e0 = ex[t, 0] * (py - Y[t, 1]) - ey[t, 0] * (px - X[t, 1])
                e1 = ex[t, 1] * (py - Y[t, 2]) - ey[t, 1] * (px - X[t, 2])
                e2 = ex[t, 2] * (py - Y[t, 0]) - ey[t, 2] * (px - X[t, 0])
                if e0 + bias[t, 0] > 0 and e1 + bias[t, 1] > 0 and e2 + bias[t, 2] > 0:
                    ox[k] = i
                    oy[k] = j
                    otri[k] = t + tbase
                    obary[k, 0] = np.float64(e0) / a
                    obary[k, 1] = np.float64(e1) / a
                    obary[k, 2] = np.float64(e2) / a
                    k += 1


#: Fewest triangles per thread for the two raster kernels (a triangle covers many pixels).
MIN_TRIANGLES_PER_THREAD = 2048


def _raster_numba(X, Y, ex, ey, bias, area, i0, i1, j0, j1, one, half):
    T = X.shape[0]
    per_tri = (X, Y, ex, ey, bias, area, i0, i1, j0, j1)
    counts = np.zeros(T, np.int64)
    # Triangles are independent: contiguous ranges on threads count, then fill their own
    # output rows (offsets from the prefix sum), so the result is the one-thread result.
    run_lanes(lambda a, b: _count_kernel(*[x[a:b] for x in per_tri], one, half, counts[a:b]),
              T, min_lanes=MIN_TRIANGLES_PER_THREAD)
    offsets = np.zeros(T, np.int64)
    if T:
        np.cumsum(counts[:-1], out=offsets[1:])
    n = int(counts.sum())
    ox = np.empty(n, np.int32)
    oy = np.empty(n, np.int32)
    otri = np.empty(n, np.int32)
    obary = np.empty((n, 3), np.float64)
    run_lanes(lambda a, b: _fill_kernel(*[x[a:b] for x in per_tri], one, half, offsets[a:b],
                                        ox, oy, otri, obary, a),
              T, min_lanes=MIN_TRIANGLES_PER_THREAD)
    return ox, oy, otri, obary


def _raster_numpy(X, Y, ex, ey, bias, area, i0, i1, j0, j1, one, half):
    """Reference executor: every candidate pixel of every bounding box at once."""
    nw = np.maximum(i1 - i0 + 1, 0)
    nh = np.maximum(j1 - j0 + 1, 0)
    nw = np.where(area == 0, 0, nw)
    nh = np.where(area == 0, 0, nh)
    cnt = nw * nh
    total = int(cnt.sum())
    tri = np.repeat(np.arange(X.shape[0], dtype=np.int64), cnt)
    start = np.repeat(np.cumsum(cnt) - cnt, cnt)
    local = np.arange(total, dtype=np.int64) - start
    w = nw[tri]
    i = i0[tri] + local % np.maximum(w, 1)
    j = j0[tri] + local // np.maximum(w, 1)
    px = i * one + half
    py = j * one + half
    ax = X[tri][:, [1, 2, 0]]
    ay = Y[tri][:, [1, 2, 0]]
    e = ex[tri] * (py[:, None] - ay) - ey[tri] * (px[:, None] - ax)
    inside = np.all(e + bias[tri] > 0, axis=1)
    e = e[inside]
    t = tri[inside]
    bary = e.astype(np.float64) / area[t].astype(np.float64)[:, None]
    return (i[inside].astype(np.int32), j[inside].astype(np.int32), t.astype(np.int32), bary)


@dataclass
class TriangleSetup:
    """The integer setup of a batch of triangles that both rasterizers (the staged one here
    and the fused engine's, :mod:`gpuemu.pipeline.fused`) walk: snapped vertices, edge
    functions with the top-left bias, twice the area, candidate pixel ranges.

    Attributes
    ----------
    X, Y : int64 (T, 3)
        Window coordinates on the grid of ``subpixel_bits`` fraction bits.
    ex, ey, bias : int64 (T, 3)
        Edge k (opposite vertex k, oriented counter-clockwise): E_k(P) = ex_k (Py - Ay_k) -
        ey_k (Px - Ax_k) with A_k its start vertex; a pixel centre is inside iff
        E_k + bias_k > 0 for all k (FAITHFULNESS 75).
    area : int64 (T,)
        Twice the triangle's area on the grid (>= 0; 0 for a degenerate triangle).
    i0, i1, j0, j1 : int64 (T,)
        Candidate pixels i0 <= x <= i1, j0 <= y <= j1 (inside ``bounds``).
    one, half : int
        1 and 1/2 pixel on the grid.
    """

    X: np.ndarray
    Y: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    bias: np.ndarray
    area: np.ndarray
    i0: np.ndarray
    i1: np.ndarray
    j0: np.ndarray
    j1: np.ndarray
    one: int
    half: int

    def args(self) -> tuple:
        return (self.X, self.Y, self.ex, self.ey, self.bias, self.area, self.i0, self.i1,
                self.j0, self.j1, self.one, self.half)


def setup_triangles(xw: np.ndarray, yw: np.ndarray, width: int, height: int,
                    subpixel_bits: int = DEFAULT_SUBPIXEL_BITS,
                    bounds: tuple[int, int, int, int] | None = None) -> TriangleSetup:
    """The :class:`TriangleSetup` of triangles with window coordinates ``xw``, ``yw`` (T, 3)
    (see :func:`rasterize` for the parameters)."""
    one = 1 << subpixel_bits
    half = one >> 1
    X = np.ascontiguousarray(snap(xw, subpixel_bits))
    Y = np.ascontiguousarray(snap(yw, subpixel_bits))
    area, ex, ey, bias = _setup(X, Y, one)
    b = (0, 0, int(width), int(height)) if bounds is None else bounds
    b = (max(int(b[0]), 0), max(int(b[1]), 0), min(int(b[2]), int(width)),
         min(int(b[3]), int(height)))
    i0, i1, j0, j1 = _bbox(X, Y, b, half, one, subpixel_bits)
    return TriangleSetup(X, Y, np.ascontiguousarray(ex), np.ascontiguousarray(ey),
                         np.ascontiguousarray(bias), area, i0, i1, j0, j1, one, half)


def rasterize(xw: np.ndarray, yw: np.ndarray, width: int, height: int, *,
              subpixel_bits: int = DEFAULT_SUBPIXEL_BITS, engine: str = "numba",
              bounds: tuple[int, int, int, int] | None = None) -> RasterResult:
    """Rasterize triangles given in window coordinates.

    Parameters
    ----------
    xw, yw : float32 (T, 3)
        Window x and y of the three vertices of each triangle (either orientation).
    width, height : int
        Size of the window; fragments outside [0, width) x [0, height) are not produced.
    subpixel_bits : int
        Fraction bits of the fixed-point grid (1..16).
    engine : {"numba", "numpy"}
        The executor; both give identical results.
    bounds : (x0, y0, x1, y1), optional
        Only pixels x0 <= x < x1, y0 <= y < y1 (further limited to the window) are produced:
        the viewport, when clipping used a guard band.

    Returns
    -------
    RasterResult
    """
    if not 1 <= subpixel_bits <= 16:
        raise ValueError(f"subpixel_bits must be in 1..16, not {subpixel_bits}")
    xw = np.asarray(xw)
    yw = np.asarray(yw)
    if xw.ndim != 2 or xw.shape[1:] != (3,) or yw.shape != xw.shape:
        raise ValueError(f"xw and yw must both have shape (T, 3), got {xw.shape} and {yw.shape}")
    ts = setup_triangles(xw, yw, width, height, subpixel_bits, bounds)
    X, Y, ex, ey, bias, area, i0, i1, j0, j1, one, half = args = ts.args()
    if engine == "numba":
        ox, oy, otri, obary = _raster_numba(*args)
    elif engine == "numpy":
        ox, oy, otri, obary = _raster_numpy(*args)
    else:
        raise ValueError(f"unknown engine {engine!r} (use 'numba' or 'numpy')")
    # d(a_k)/dx per pixel: E_k changes by -ey_k * one per pixel step in x, ex_k * one in y.
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(area != 0, float(one) / np.where(area != 0, area, 1).astype(np.float64), 0.0)
    dbdx = -ey.astype(np.float64) * inv[:, None]
    dbdy = ex.astype(np.float64) * inv[:, None]
    return RasterResult(ox, oy, otri, obary, dbdx, dbdy)


@jit(fastmath=False, nogil=True)
def _weights_kernel(bary, tri, inv_w, out):
    for n in range(bary.shape[0]):
        t = tri[n]
        w0 = bary[n, 0] * inv_w[t, 0]
        w1 = bary[n, 1] * inv_w[t, 1]
        w2 = bary[n, 2] * inv_w[t, 2]
        s = (w0 + w1) + w2
        out[n, 0] = w0 / s
        out[n, 1] = w1 / s
        out[n, 2] = w2 / s


@jit(fastmath=False, nogil=True)
def _weighted_kernel(p, tri, values, out):
    for n in range(p.shape[0]):
        t = tri[n]
        for c in range(values.shape[2]):
            acc = p[n, 0] * np.float64(values[t, 0, c])
            acc += p[n, 1] * np.float64(values[t, 1, c])
            acc += p[n, 2] * np.float64(values[t, 2, c])
            out[n, c] = np.float32(acc)


def perspective_weights(bary: np.ndarray, tri: np.ndarray, inv_w: np.ndarray,
                        engine: str = "numba") -> np.ndarray:
    """The weights of eq. 3.6 with alpha_i = 1: p_i = (a_i / w_i) / sum_j (a_j / w_j).

    Parameters
    ----------
    bary : float64 (N, 3)
    tri : int (N,)
    inv_w : float64 (T, 3)
        1 / w_c of each triangle vertex.
    engine : {"numba", "numpy"}
        Identical results (same float64 operations in the same order).

    Returns
    -------
    float64 (N, 3)
    """
    if engine == "numba":
        out = np.empty((bary.shape[0], 3), np.float64)
        bary, tri = np.ascontiguousarray(bary), np.ascontiguousarray(tri)
        inv_w = np.ascontiguousarray(inv_w, np.float64)
        run_lanes(lambda a, b: _weights_kernel(bary[a:b], tri[a:b], inv_w, out[a:b]),
                  bary.shape[0])
        return out
    wb = bary * inv_w[tri]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (wb[:, 0] + wb[:, 1]) + wb[:, 2]
        return wb / s[:, None]


def interpolate_weighted(p: np.ndarray, tri: np.ndarray, values: np.ndarray,
                         engine: str = "numba") -> np.ndarray:
    """sum_i p_i f_i in float64, rounded once to float32.

    Parameters
    ----------
    p : float64 (N, 3)
        From :func:`perspective_weights` (or the window barycentrics for linear interpolation).
    tri : int (N,)
    values : float32 (T, 3, C)
    engine : {"numba", "numpy"}
        Identical results.

    Returns
    -------
    float32 (N, C)
    """
    if engine == "numba":
        out = np.empty((p.shape[0], values.shape[2]), np.float32)
        p, tri = np.ascontiguousarray(p), np.ascontiguousarray(tri)
        values = np.ascontiguousarray(values, np.float32)
        run_lanes(lambda a, b: _weighted_kernel(p[a:b], tri[a:b], values, out[a:b]),
                  p.shape[0])
        return out
    v = values[tri].astype(np.float64)              # (N, 3, C)
    out = p[:, 0:1] * v[:, 0]
    out += p[:, 1:2] * v[:, 1]
    out += p[:, 2:3] * v[:, 2]
    return out.astype(np.float32)


@jit(fastmath=False, nogil=True)
def _vertices4_kernel(p, tri, tris, vals, out):
    # _weighted_kernel's arithmetic for one 4-component attribute, reading the vertex rows
    # through the triangles' vertex indices (no (T, 3, 4) copy). A triangle's fragments are
    # consecutive, so its twelve values are converted to float64 once, when the triangle
    # changes, and held in registers (exact conversions: the same products and sums).
    last = -1
    a0 = a1 = a2 = a3 = b0 = b1 = b2 = b3 = c0 = c1 = c2 = c3 = 0.0
    for n in range(p.shape[0]):
        t = tri[n]
        if t != last:
            last = t
            v0 = tris[t, 0]
            v1 = tris[t, 1]
            v2 = tris[t, 2]
            a0, a1 = np.float64(vals[v0, 0]), np.float64(vals[v0, 1])
            a2, a3 = np.float64(vals[v0, 2]), np.float64(vals[v0, 3])
            b0, b1 = np.float64(vals[v1, 0]), np.float64(vals[v1, 1])
            b2, b3 = np.float64(vals[v1, 2]), np.float64(vals[v1, 3])
            c0, c1 = np.float64(vals[v2, 0]), np.float64(vals[v2, 1])
            c2, c3 = np.float64(vals[v2, 2]), np.float64(vals[v2, 3])
        p0 = p[n, 0]
        p1 = p[n, 1]
        p2 = p[n, 2]
        out[n, 0] = np.float32((p0 * a0 + p1 * b0) + p2 * c0)
        out[n, 1] = np.float32((p0 * a1 + p1 * b1) + p2 * c1)
        out[n, 2] = np.float32((p0 * a2 + p1 * b2) + p2 * c2)
        out[n, 3] = np.float32((p0 * a3 + p1 * b3) + p2 * c3)


@jit(fastmath=False, nogil=True)
def _vertices_kernel(p, tri, tris, vals, out):
    # The same for any component count.
    for n in range(p.shape[0]):
        t = tri[n]
        v0 = tris[t, 0]
        v1 = tris[t, 1]
        v2 = tris[t, 2]
        for c in range(vals.shape[1]):
            acc = p[n, 0] * np.float64(vals[v0, c])
            acc += p[n, 1] * np.float64(vals[v1, c])
            acc += p[n, 2] * np.float64(vals[v2, c])
            out[n, c] = np.float32(acc)


def interpolate_vertices(p: np.ndarray, tri: np.ndarray, tris: np.ndarray, values,
                         engine: str = "numba") -> list:
    """:func:`interpolate_weighted` of per-vertex attributes, bit for bit:
    attribute k of fragment n is sum_i p[n, i] values[k][tris[tri[n], i]] in float64, rounded
    once to float32.

    Parameters
    ----------
    p : float64 (N, 3)
        From :func:`perspective_weights`.
    tri : int (N,)
        Triangle of each fragment.
    tris : int (T, 3)
        Vertex rows of each triangle.
    values : sequence of float32 (V, C_k)
        The attributes per vertex.
    engine : {"numba", "numpy"}
        Identical results.

    Returns
    -------
    list of float32 (N, C_k), one per attribute
    """
    values = [np.ascontiguousarray(v, np.float32) for v in values]
    if not values:
        return []
    if engine == "numba":
        n = p.shape[0]
        p, tri = np.ascontiguousarray(p), np.ascontiguousarray(tri)
        tris = np.ascontiguousarray(tris, np.int64)
        outs = []
        for v in values:
            # one pass per attribute: its output is written as one stream (a pass over all
            # attributes at once, seven output streams, measured 1.4-1.8x slower on real batches)
            out = np.empty((n, v.shape[1]), np.float32)
            kern = _vertices4_kernel if v.shape[1] == 4 else _vertices_kernel
            run_lanes(lambda a, b, v=v, out=out, kern=kern:
                      kern(p[a:b], tri[a:b], tris, v, out[a:b]), n)
            outs.append(out)
        return outs
    if engine != "numpy":
        raise ValueError(f"unknown engine {engine!r} (use 'numba' or 'numpy')")
    rows = np.asarray(tris)[tri]                   # (N, 3) vertex rows of each fragment
    res = []
    for v in values:
        f = v[rows].astype(np.float64)             # (N, 3, C); as interpolate_weighted
        out = p[:, 0:1] * f[:, 0]
        out += p[:, 1:2] * f[:, 1]
        out += p[:, 2:3] * f[:, 2]
        res.append(out.astype(np.float32))
    return res


def interpolate(bary: np.ndarray, tri: np.ndarray, inv_w: np.ndarray,
                values: np.ndarray, engine: str = "numba") -> np.ndarray:
    """Perspective-correct interpolation, eq. 3.6 with alpha_i = 1 for every component.

    f = sum(a_i f_i / w_i) / sum(a_i / w_i), computed in float64 and rounded once to float32.

    Parameters
    ----------
    bary : float64 (N, 3)
    tri : int (N,)
        Triangle of each fragment.
    inv_w : float64 (T, 3)
        1 / w_c of each triangle vertex.
    values : float32 (T, 3, C)
        The attribute at each triangle vertex.
    engine : {"numba", "numpy"}

    Returns
    -------
    float32 (N, C)
    """
    return interpolate_weighted(perspective_weights(bary, tri, inv_w, engine), tri, values,
                                engine)


def interpolate_depth(bary: np.ndarray, tri: np.ndarray, zw: np.ndarray) -> np.ndarray:
    """Window depth, interpolated linearly in window space (GL 1.4 §3.5.1).

    Parameters
    ----------
    bary : float64 (N, 3)
    tri : int (N,)
    zw : float32 (T, 3)

    Returns
    -------
    float32 (N,), clamped to [0, 1] (the depth range is inside [0, 1]; rounding cannot leave it)
    """
    # Summed left to right, as every other interpolation here (np.einsum's order depends on
    # the array length and the SIMD width, so a compiled per-fragment loop could not match it).
    zt = zw[tri].astype(np.float64)
    z = (bary[:, 0] * zt[:, 0] + bary[:, 1] * zt[:, 1]) + bary[:, 2] * zt[:, 2]
    return np.clip(z, 0.0, 1.0).astype(np.float32)


@jit(fastmath=False, nogil=True)
def _rho_kernel(bary, tri, wq, ct, dbdx, dbdy, scale, out):
    dims = ct.shape[2]
    for n in range(bary.shape[0]):
        t = tri[n]
        D = (bary[n, 0] * wq[t, 0] + bary[n, 1] * wq[t, 1]) + bary[n, 2] * wq[t, 2]
        best = 0.0
        for dirn in range(2):
            db = dbdx if dirn == 0 else dbdy
            Dd = (db[t, 0] * wq[t, 0] + db[t, 1] * wq[t, 1]) + db[t, 2] * wq[t, 2]
            r2 = 0.0
            for c in range(dims):
                N = (bary[n, 0] * ct[t, 0, c] + bary[n, 1] * ct[t, 1, c]) + \
                    bary[n, 2] * ct[t, 2, c]
                Nd = (db[t, 0] * ct[t, 0, c] + db[t, 1] * ct[t, 1, c]) + db[t, 2] * ct[t, 2, c]
                d = (Nd * D - N * Dd) / (D * D) * scale[c]
                r2 = r2 + d * d
            if dirn == 0 or r2 > best:
                best = r2
        out[n] = np.sqrt(best)


def _rho_numpy(bary, tri, wq, ct, dbdx, dbdy, scale):
    b = bary
    w = wq[tri]
    D = (b[:, 0] * w[:, 0] + b[:, 1] * w[:, 1]) + b[:, 2] * w[:, 2]
    c = ct[tri]
    best = None
    for db_t in (dbdx, dbdy):
        db = db_t[tri]
        Dd = (db[:, 0] * w[:, 0] + db[:, 1] * w[:, 1]) + db[:, 2] * w[:, 2]
        r2 = np.zeros(b.shape[0])
        for k in range(c.shape[2]):
            N = (b[:, 0] * c[:, 0, k] + b[:, 1] * c[:, 1, k]) + b[:, 2] * c[:, 2, k]
            Nd = (db[:, 0] * c[:, 0, k] + db[:, 1] * c[:, 1, k]) + db[:, 2] * c[:, 2, k]
            with np.errstate(divide="ignore", invalid="ignore"):
                d = (Nd * D - N * Dd) / (D * D) * scale[k]
            r2 = r2 + d * d
        # NaN-propagating like the kernel: the first direction, replaced where the second is
        # larger
        best = r2 if best is None else np.where(r2 > best, r2, best)
    return np.sqrt(best)


def texture_lod(r: RasterResult, inv_w: np.ndarray, tex: np.ndarray,
                size: tuple[int, int, int], dims: int, engine: str = "numba") -> np.ndarray:
    """Level-of-detail lambda = log2(rho) of one texture unit at every fragment (GL 1.4 §3.8.8).

    The derivatives of the conventional coordinates s/q, t/q, r/q with respect to window x and
    y are computed analytically from the perspective-correct interpolation (eq. 3.6), i.e. the
    exact derivative at the fragment centre, not a finite difference over a 2x2 quad.
    rho = max(sqrt(ux^2 + vx^2 + wx^2), sqrt(uy^2 + vy^2 + wy^2)) with u = width * s/q etc.
    rho is computed by either executor (bit-identical: + - * / and sqrt only); the log2 is
    one shared NumPy call.

    Parameters
    ----------
    r : RasterResult
    inv_w : float64 (T, 3)
    tex : float32 (T, 3, 4)
        (s, t, r, q) at the triangle vertices.
    size : (width, height, depth) of the texture's base level
    dims : 1, 2 or 3 (how many of u, v, w take part)
    engine : {"numba", "numpy"}

    Returns
    -------
    float32 (N,); -inf where rho = 0
    """
    wq = np.ascontiguousarray(inv_w * tex[:, :, 3].astype(np.float64))          # q_i / w_i
    ct = np.ascontiguousarray(tex[:, :, :dims].astype(np.float64) * inv_w[:, :, None])
    scale = np.asarray(size[:dims], np.float64)
    if engine == "numba":
        rho = np.empty(len(r), np.float64)
        _rho_kernel(np.ascontiguousarray(r.bary), np.ascontiguousarray(r.tri), wq, ct,
                    np.ascontiguousarray(r.dbdx), np.ascontiguousarray(r.dbdy), scale, rho)
    else:
        rho = _rho_numpy(r.bary, r.tri, wq, ct, r.dbdx, r.dbdy, scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log2(rho).astype(np.float32)
