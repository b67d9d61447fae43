"""Primitive assembly, clipping, perspective division, viewport transform, facing and culling.

GL 1.4 §2.6.1 (assembly), §2.11 (clipping), §2.13.8 (attribute clipping), §2.10.1 (window
transform), §3.5.1 eq. 2.6 (facing), §3.5.1 CullFace/FrontFace.

All stages work on a whole draw at once:

* vertices are rows of float32 arrays: clip coordinates ``(V, 4)`` and attributes
  ``name -> (V, 4)``;
* triangles are rows of vertex indices ``(T, 3)`` with, per triangle, the index of the GL
  primitive (polygon, quad, strip triangle...) that produced it.

Quads, quad strips and polygons are decomposed into triangle fans from their first vertex
before clipping (documented choice, docs/pipeline.md). Facing is decided per GL primitive from
the signed area of the whole (clipped) polygon, which is the sum of the areas of its fan
triangles, so a quad's two halves always agree.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import gl
from ..runtime import jit

__all__ = [
    "TRIANGLE_MODES",
    "Assembly",
    "assemble",
    "clip_triangles",
    "window_transform",
    "signed_area",
    "primitive_facing",
    "cull",
]

TRIANGLE_MODES = (gl.TRIANGLES, gl.TRIANGLE_STRIP, gl.TRIANGLE_FAN, gl.QUADS, gl.QUAD_STRIP,
                  gl.POLYGON)


@dataclass
class Assembly:
    """Triangles of one Begin/End (or DrawArrays/DrawElements) sequence.

    Attributes
    ----------
    tris : int64 (T, 3)
        Positions in the vertex sequence (0-based) of each triangle's vertices, in the order
        that decides facing.
    prim : int64 (T,)
        Index of the GL primitive that produced each triangle.
    provoking : int64 (P,)
        Per GL primitive, the position of the vertex whose colors flat shading uses
        (GL 1.4 Table 2.9).
    """

    tris: np.ndarray
    prim: np.ndarray
    provoking: np.ndarray

    @property
    def n_primitives(self) -> int:
        return int(self.provoking.shape[0])


def _fan(first: np.ndarray, ring: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangles (v0, v_k, v_k+1) of polygons whose vertices are the rows of ``ring``."""
    P, n = ring.shape
    k = np.arange(1, n - 1)
    tris = np.stack([np.repeat(ring[:, :1], n - 2, axis=1), ring[:, k], ring[:, k + 1]], axis=2)
    prim = np.repeat(first, n - 2)
    return tris.reshape(-1, 3), prim


def assemble(mode: int, count: int) -> Assembly:
    """Primitive assembly of ``count`` vertices in one of the polygon modes.

    Parameters
    ----------
    mode : gl.TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN, QUADS, QUAD_STRIP or POLYGON
    count : int

    Returns
    -------
    Assembly

    Raises
    ------
    ValueError
        For a mode that is not a polygon mode (points and lines are not rasterized here).
    """
    n = int(count)
    e = np.zeros((0, 3), np.int64)
    z = np.zeros(0, np.int64)
    if mode == gl.TRIANGLES:
        t = n // 3
        tris = np.arange(3 * t, dtype=np.int64).reshape(t, 3)
        return Assembly(tris, np.arange(t, dtype=np.int64), 3 * np.arange(t, dtype=np.int64) + 2)
    if mode == gl.TRIANGLE_STRIP:
        t = max(n - 2, 0)
        i = np.arange(t, dtype=np.int64)
        # Vertex A/B toggling (§2.6.1): odd triangles are (i+1, i, i+2), keeping the winding.
        odd = (i & 1).astype(bool)
        a = np.where(odd, i + 1, i)
        b = np.where(odd, i, i + 1)
        return Assembly(np.stack([a, b, i + 2], axis=1), i, i + 2)
    if mode == gl.TRIANGLE_FAN:
        t = max(n - 2, 0)
        i = np.arange(t, dtype=np.int64)
        return Assembly(np.stack([np.zeros_like(i), i + 1, i + 2], axis=1), i, i + 2)
    if mode == gl.QUADS:
        q = n // 4
        ring = np.arange(4 * q, dtype=np.int64).reshape(q, 4)
        tris, prim = _fan(np.arange(q, dtype=np.int64), ring)
        return Assembly(tris, prim, 4 * np.arange(q, dtype=np.int64) + 3)
    if mode == gl.QUAD_STRIP:
        q = max(n // 2 - 1, 0)
        i = np.arange(q, dtype=np.int64)
        ring = np.stack([2 * i, 2 * i + 1, 2 * i + 3, 2 * i + 2], axis=1)
        tris, prim = _fan(i, ring)
        return Assembly(tris, prim, 2 * i + 3)
    if mode == gl.POLYGON:
        if n < 3:
            return Assembly(e, z, z)
        tris, prim = _fan(np.zeros(1, np.int64), np.arange(n, dtype=np.int64)[None, :])
        return Assembly(tris, prim, np.zeros(1, np.int64))
    raise ValueError(f"primitive mode {gl.name(mode) if hasattr(gl, 'name') else mode} "
                     "is not a polygon mode")


# The six planes of the view volume, -w <= x, y, z <= w, as (axis, sign): d = w + sign*coord.
_PLANES = ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0))


def _plane_distances(clip: np.ndarray, guard: float = 1.0) -> np.ndarray:
    """float32 (V, 6): g w +- x, g w +- y, w +- z (g = guard-band factor); a vertex is inside
    a plane where d >= 0."""
    w = clip[:, 3]
    gw = w * np.float32(guard) if guard != 1.0 else w
    d = np.empty((clip.shape[0], 6), np.float32)
    for j, (a, s) in enumerate(_PLANES):
        # float32 (a float32 array plus a Python float times one), written into its column
        d[:, j] = (gw if a < 2 else w) + s * clip[:, a]
    return d


@jit(fastmath=False, nogil=True)
def _all_inside(clip, guard):
    """Whether every vertex lies inside every plane: ``(_plane_distances(clip, guard) >=
    0).all()`` without the (V, 6) array, stopping at the first vertex outside. The same
    float32 operations (g w rounded to float32, then +- x); a NaN compares False as there."""
    g = np.float32(guard)
    for v in range(clip.shape[0]):
        w = clip[v, 3]
        gw = w * g if guard != 1.0 else w
        for a in range(3):
            b = gw if a < 2 else w
            x = clip[v, a]
            if not (np.float32(b + x) >= 0) or not (np.float32(b - x) >= 0):
                return False
    return True


def _clip_polygon(poly: list[np.ndarray], guard: float = 1.0) -> list[np.ndarray]:
    """Sutherland-Hodgman against the six planes; rows are [x, y, z, w, attrs...] float32.

    A new vertex is always computed from the *inside* end of the edge,
    P = P_in + t (P_out - P_in) with t = d_in / (d_in - d_out), in float32, so the two
    triangles sharing an edge produce bit-identical clipped vertices (no cracks).
    """
    for a, s in _PLANES:
        if not poly:
            break
        out: list[np.ndarray] = []
        m = len(poly)
        g = np.float32(guard if a < 2 else 1.0)
        d = [np.float32((p[3] * g if g != 1 else p[3]) + np.float32(s) * p[a]) for p in poly]
        for k in range(m):
            cur, nxt = poly[k], poly[(k + 1) % m]
            dc, dn = d[k], d[(k + 1) % m]
            cin, nin = dc >= 0, dn >= 0
            if cin:
                out.append(cur)
            # A vertex exactly on the plane (d = 0) is already emitted as inside: no new one.
            if cin != nin and dc != 0 and dn != 0:
                pin, pout, din, dout = (cur, nxt, dc, dn) if cin else (nxt, cur, dn, dc)
                t = np.float32(din / np.float32(din - dout))
                out.append((pin + t * (pout - pin)).astype(np.float32))
        poly = out
    return poly


def clip_triangles(clip: np.ndarray, attrs: dict[str, np.ndarray], tris: np.ndarray,
                   prim: np.ndarray, guard_band: float = 1.0, engine: str = "vectorized"):
    """Clip triangles to the view volume -w <= x, y, z <= w (GL 1.4 §2.11, §2.13.8).

    Triangles wholly inside pass unchanged; triangles wholly outside one plane are dropped; the
    others are clipped as polygons and fanned back into triangles. New vertices get every
    attribute by linear interpolation in clip space with the same parameter t.

    Parameters
    ----------
    clip : float32 (V, 4)
    attrs : dict str -> float32 (V, 4)
    tris : int64 (T, 3)
    prim : int64 (T,)
    guard_band : float >= 1
        1 clips exactly to -w <= x, y <= w as the spec writes it. g > 1 clips x and y only
        against -g w <= x, y <= g w (a guard band, as the hardware did): the rasterizer
        discards what lies outside the window, so coverage is the same and the attributes
        differ only by rounding (the clipped and unclipped triangles are the same plane).
        z is always clipped exactly.
    engine : {"vectorized", "loop"}
        All clipped triangles at once, or one by one (the reference); bit-identical.

    Returns
    -------
    clip : float32 (V', 4)
    attrs : dict str -> float32 (V', 4)
    tris : int64 (T', 3)
    prim : int64 (T',)
        Triangles in the original order; the pieces of a clipped triangle take its place.
    n_clipped : int
        How many input triangles needed clipping.
    """
    clip = np.asarray(clip, np.float32)
    if tris.shape[0] == 0:
        return clip, attrs, tris, prim, 0
    if not guard_band >= 1.0:
        raise ValueError(f"guard_band must be >= 1, not {guard_band}")
    if _all_inside(np.ascontiguousarray(clip), float(guard_band)):
        # Every vertex inside every plane (the usual case): every triangle is wholly inside,
        # and the (T, 3, 6) tests below would all say so.
        return clip, attrs, tris, prim, 0
    d = _plane_distances(clip, guard_band)
    inside = d >= 0                                       # (V, 6)
    tin = inside[tris]                                    # (T, 3, 6)
    all_in = tin.all(axis=(1, 2))
    some_plane_all_out = (~tin).all(axis=1).any(axis=1)
    need = ~all_in & ~some_plane_all_out
    keep = all_in
    idx = np.flatnonzero(need)
    if idx.size == 0:
        return clip, attrs, tris[keep], prim[keep], 0
    names = list(attrs)
    rows = np.concatenate([clip] + [np.asarray(attrs[k], np.float32) for k in names], axis=1)
    base = rows.shape[0]
    if engine == "vectorized":
        polys, counts = _clip_polygons(rows[tris[idx]], guard_band)
    elif engine == "loop":
        polys = np.zeros((idx.size, _MAX_POLY, rows.shape[1]), np.float32)
        counts = np.zeros(idx.size, np.int64)
        for j, t in enumerate(idx):
            poly = _clip_polygon([rows[v] for v in tris[t]], guard_band)
            counts[j] = len(poly)
            if poly:
                polys[j, :len(poly)] = np.stack(poly)
    else:
        raise ValueError(f"unknown clipping engine {engine!r}")
    # New vertices: the clipped polygons' vertices, polygon after polygon.
    counts = np.where(counts >= 3, counts, 0)
    slot = np.arange(_MAX_POLY)[None, :] < counts[:, None]
    first = base + np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    new_rows = polys[slot]
    # Fan triangles (v0, v_k, v_k+1) of each polygon, k = 1 .. count-2.
    ntri = np.maximum(counts - 2, 0)
    owner = np.repeat(np.arange(idx.size), ntri)
    k = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
    f = first[owner]
    piece = np.stack([f, f + k, f + k + 1], axis=1).astype(np.int64)
    # Rebuild the triangle list in the original order (pieces take their triangle's place).
    key = np.concatenate([np.flatnonzero(keep).astype(np.float64),
                          idx[owner] + k / (_MAX_POLY + 1.0)])
    order = np.argsort(key, kind="stable")
    all_tris = np.concatenate([tris[keep], piece])[order]
    all_prim = np.concatenate([prim[keep], prim[idx[owner]]])[order]
    rows = np.concatenate([rows, new_rows.astype(np.float32)])
    clip2 = np.ascontiguousarray(rows[:, :4])
    attrs2 = {k: np.ascontiguousarray(rows[:, 4 + 4 * i: 8 + 4 * i]) for i, k in enumerate(names)}
    return clip2, attrs2, all_tris, all_prim, int(idx.size)


#: A triangle clipped by six planes has at most 3 + 6 vertices.
_MAX_POLY = 9


def _clip_polygons(tri_rows: np.ndarray, guard: float = 1.0):
    """Vectorised Sutherland-Hodgman of many triangles at once, bit-identical to
    :func:`_clip_polygon` (the same float32 operations per vertex).

    Parameters
    ----------
    tri_rows : float32 (P, 3, D)
        Rows [x, y, z, w, attrs...] of the triangles' vertices.

    Returns
    -------
    polys : float32 (P, 9, D)
    counts : int64 (P,)
        Vertices of each clipped polygon (fewer than 3: nothing left).
    """
    P, _, D = tri_rows.shape
    poly = np.zeros((P, _MAX_POLY, D), np.float32)
    poly[:, :3] = tri_rows
    count = np.full(P, 3, np.int64)
    ar = np.arange(P)
    for a, s in _PLANES:
        g = np.float32(guard if a < 2 else 1.0)
        w = poly[:, :, 3] * g if g != 1 else poly[:, :, 3]
        d = (w + np.float32(s) * poly[:, :, a]).astype(np.float32)          # (P, 9)
        out = np.zeros_like(poly)
        oc = np.zeros(P, np.int64)
        for k in range(_MAX_POLY):
            valid = k < count
            if not valid.any():
                break
            nk = np.where(k + 1 < count, k + 1, 0)
            cur, nxt = poly[:, k], poly[ar, nk]
            dc, dn = d[:, k], d[ar, nk]
            cin, nin = dc >= 0, dn >= 0
            emit = valid & cin
            out[ar[emit], oc[emit]] = cur[emit]
            oc += emit
            cross = valid & (cin != nin) & (dc != 0) & (dn != 0)
            if cross.any():
                sel = ar[cross]
                ci = cin[sel][:, None]
                pin = np.where(ci, cur[sel], nxt[sel])
                pout = np.where(ci, nxt[sel], cur[sel])
                din = np.where(cin[sel], dc[sel], dn[sel])
                dout = np.where(cin[sel], dn[sel], dc[sel])
                t = (din / (din - dout).astype(np.float32)).astype(np.float32)
                out[sel, oc[sel]] = (pin + t[:, None] * (pout - pin)).astype(np.float32)
                oc += cross
        poly, count = out, oc
    return poly, count


def window_transform(clip: np.ndarray, viewport: tuple[int, int, int, int],
                     depth_range: tuple[float, float]):
    """Perspective division and the viewport / depth-range transform (GL 1.4 §2.10.1).

    xw = (px/2) xd + ox, yw = (py/2) yd + oy, zw = ((f-n)/2) zd + (n+f)/2, in float32,
    with ox = x + px/2, oy = y + py/2 and xd = xc / wc.

    Parameters
    ----------
    clip : float32 (V, 4)
    viewport : (x, y, width, height)
    depth_range : (n, f), already clamped to [0, 1]

    Returns
    -------
    xw, yw, zw : float32 (V,)
    inv_w : float64 (V,)
        1 / wc, for perspective-correct interpolation.
    """
    f32 = np.float32
    x, y, w, h = viewport
    n, f = depth_range
    wc = clip[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        xd = clip[:, 0] / wc
        yd = clip[:, 1] / wc
        zd = clip[:, 2] / wc
        inv_w = 1.0 / wc.astype(np.float64)
    px, py = f32(w), f32(h)
    ox, oy = f32(x) + px / f32(2), f32(y) + py / f32(2)
    xw = (px / f32(2)) * xd + ox
    yw = (py / f32(2)) * yd + oy
    zw = ((f32(f) - f32(n)) / f32(2)) * zd + (f32(n) + f32(f)) / f32(2)
    return xw.astype(np.float32), yw.astype(np.float32), zw.astype(np.float32), inv_w


def signed_area(xw: np.ndarray, yw: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Twice the signed window-space area of each triangle, eq. 2.6 (float64, (T,)).

    Positive for counter-clockwise vertices in window coordinates (y up).
    """
    x = xw[tris].astype(np.float64)
    y = yw[tris].astype(np.float64)
    return (x[:, 0] * y[:, 1] - x[:, 1] * y[:, 0] + x[:, 1] * y[:, 2] - x[:, 2] * y[:, 1]
            + x[:, 2] * y[:, 0] - x[:, 0] * y[:, 2])


def primitive_facing(area2: np.ndarray, prim: np.ndarray, n_prims: int,
                     front_face: int = gl.CCW) -> np.ndarray:
    """Front-facing flag per GL primitive (GL 1.4 §3.5.1).

    The polygon's area is the sum of its (clipped) fan triangles' areas; with FrontFace(CCW)
    a positive area is front facing, with CW a negative one (an area of 0 counts as positive;
    such a polygon produces no fragments anyway).

    Returns
    -------
    bool (n_prims,)
    """
    a = np.bincount(prim, weights=area2, minlength=n_prims)
    front = a >= 0
    return front if front_face == gl.CCW else ~front


def cull(front: np.ndarray, enabled: bool, cull_face: int) -> np.ndarray:
    """Which GL primitives survive face culling (bool (P,)); CullFace FRONT, BACK or
    FRONT_AND_BACK."""
    if not enabled:
        return np.ones(front.shape, bool)
    if cull_face == gl.BACK:
        return front.copy()
    if cull_face == gl.FRONT:
        return ~front
    return np.zeros(front.shape, bool)
