"""Assembly and clip-space clipping of points and line segments (GL 1.4 §2.6.1, §2.11,
§2.13.8).

* A point is passed if its vertex lies inside the view volume -w <= x, y, z <= w and
  discarded otherwise (§2.11); a wide point that survives is rasterized whole, even where its
  square leaves the viewport.
* A line segment is clipped one plane after the other. A new endpoint is always computed from
  the *inside* end, P = P_in + t (P_out - P_in), t = d_in / (d_in - d_out) in float32, exactly
  as the polygon clipper of :mod:`gpuemu.pipeline.geometry`, so segments sharing a clipped
  vertex (a strip, the edges of neighbouring polygons in LINE mode) get bit-identical
  endpoints. Every attribute uses the same t.
* Points and lines always clip exactly against the spec's volume (no guard band): a guard
  band would move where a clipped line's last diamond lies, and wide lines and points reach
  outside the viewport by definition.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import gl

__all__ = ["LINE_MODES", "LineAssembly", "assemble_points", "assemble_lines", "clip_points",
           "clip_lines", "inside_volume"]

LINE_MODES = (gl.LINES, gl.LINE_STRIP, gl.LINE_LOOP)

# The six planes of the view volume as (axis, sign): d = w + sign * coord >= 0 inside.
_PLANES = ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0))


@dataclass
class LineAssembly:
    """The segments of one line primitive sequence.

    Attributes
    ----------
    seg : int64 (L, 2)
        Positions in the vertex sequence of each segment's start and end vertex.
    group : int64 (L,)
        The stipple group of each segment: the counter s runs on through the segments of a
        group and is reset at the start of each group (one group per LINES segment, one
        per strip or loop, §3.4.2).
    provoking : int64 (L,)
        The vertex whose colors flat shading uses (Table 2.9).
    """

    seg: np.ndarray
    group: np.ndarray
    provoking: np.ndarray


def assemble_points(count: int) -> np.ndarray:
    """POINTS: every vertex is a point; int64 (count,) positions."""
    return np.arange(max(int(count), 0), dtype=np.int64)


def assemble_lines(mode: int, count: int) -> LineAssembly:
    """Primitive assembly of LINES, LINE_STRIP and LINE_LOOP (§2.6.1).

    LINES pairs vertices 2i, 2i+1 (a last odd vertex is ignored); LINE_STRIP joins i, i+1;
    LINE_LOOP adds the segment from the last vertex back to the first. Table 2.9's provoking
    vertices (1-based 2i, i+1, and 1 for the loop's closing segment) in 0-based positions.
    """
    n = int(count)
    if mode == gl.LINES:
        k = n // 2
        i = np.arange(k, dtype=np.int64)
        seg = np.stack([2 * i, 2 * i + 1], axis=1)
        return LineAssembly(seg, i, 2 * i + 1)
    if mode in (gl.LINE_STRIP, gl.LINE_LOOP):
        k = max(n - 1, 0)
        i = np.arange(k, dtype=np.int64)
        seg = np.stack([i, i + 1], axis=1)
        prov = i + 1
        if mode == gl.LINE_LOOP and n >= 2:
            seg = np.concatenate([seg, [[n - 1, 0]]]).astype(np.int64)
            prov = np.concatenate([prov, [0]]).astype(np.int64)
        return LineAssembly(seg.reshape(-1, 2), np.zeros(seg.shape[0], np.int64), prov)
    raise ValueError(f"{gl.name(mode)} is not a line mode")


def _distances(clip: np.ndarray, axis: int, sign: float) -> np.ndarray:
    return (clip[..., 3] + np.float32(sign) * clip[..., axis]).astype(np.float32)


def inside_volume(clip: np.ndarray) -> np.ndarray:
    """bool (V,): the vertex lies inside -w <= x, y, z <= w (float32 distances, as the
    polygon clipper computes them)."""
    clip = np.asarray(clip, np.float32)
    ok = np.ones(clip.shape[0], bool)
    for a, s in _PLANES:
        ok &= _distances(clip, a, s) >= 0
    return ok


def clip_points(clip: np.ndarray) -> np.ndarray:
    """Indices (int64) of the points that survive clipping (§2.11)."""
    return np.flatnonzero(inside_volume(clip))


def clip_lines(rows_a: np.ndarray, rows_b: np.ndarray):
    """Clip segments to the view volume (§2.11, §2.13.8).

    Parameters
    ----------
    rows_a, rows_b : float32 (L, D)
        Rows [x, y, z, w, attributes...] of each segment's start and end vertex.

    Returns
    -------
    keep : bool (L,)
        Segments with a part inside the volume.
    rows_a, rows_b : float32 (L, D)
        The clipped endpoints (rows of dropped segments are left as they were).
    clipped : bool (L,)
        Segments that needed clipping.
    """
    a = np.array(rows_a, np.float32, copy=True)
    b = np.array(rows_b, np.float32, copy=True)
    keep = np.ones(a.shape[0], bool)
    clipped = np.zeros(a.shape[0], bool)
    for axis, sign in _PLANES:
        da = _distances(a, axis, sign)
        db = _distances(b, axis, sign)
        ina, inb = da >= 0, db >= 0
        keep &= ina | inb
        for out_end, in_end, dout, din, cut in ((a, b, da, db, keep & ~ina & inb),
                                                (b, a, db, da, keep & ina & ~inb)):
            if not cut.any():
                continue
            clipped |= cut
            pin, pout = in_end[cut], out_end[cut]
            t = (din[cut] / (din[cut] - dout[cut]).astype(np.float32)).astype(np.float32)
            out_end[cut] = (pin + t[:, None] * (pout - pin)).astype(np.float32)
    return keep, a, b, clipped


def polygon_rings(mode: int, count: int, tris: np.ndarray) -> list[np.ndarray]:
    """The vertex ring (sequence positions, int64) of every GL primitive of a polygon mode,
    in the order that decides facing: separate triangles / quads / the polygon as given;
    each triangle of a strip or fan as assembled (``tris`` of
    :func:`gpuemu.pipeline.geometry.assemble`); quad-strip quad i as v2i, v2i+1, v2i+3, v2i+2
    (§2.6.1)."""
    n = int(count)
    if mode == gl.QUADS:
        return list(np.arange(4 * (n // 4), dtype=np.int64).reshape(-1, 4))
    if mode == gl.QUAD_STRIP:
        i = np.arange(max(n // 2 - 1, 0), dtype=np.int64)
        return list(np.stack([2 * i, 2 * i + 1, 2 * i + 3, 2 * i + 2], axis=1))
    if mode == gl.POLYGON:
        return [np.arange(n, dtype=np.int64)] if n >= 3 else []
    return list(np.asarray(tris, np.int64))     # TRIANGLES, strips and fans


def edge_flags_apply(mode: int) -> bool:
    """Edge flags tag the edges of polygons, separate triangles and separate quads only;
    every edge of a strip or fan primitive is a boundary edge (§2.6.2)."""
    return mode in (gl.TRIANGLES, gl.QUADS, gl.POLYGON)


def clip_polygon_edges(rows: np.ndarray, flags: np.ndarray):
    """Sutherland-Hodgman clipping of one polygon that keeps edge flags (§2.11).

    A new vertex is computed from the inside end of its edge as in
    :mod:`gpuemu.pipeline.geometry` (bit-identical vertices); the edge that leaves a new
    vertex along the clip boundary is flagged boundary (TRUE), and the remaining part of a cut
    original edge keeps the original flag.

    Parameters
    ----------
    rows : float32 (n, D)
        Rows [x, y, z, w, attributes...] of the polygon's vertices in order.
    flags : bool (n,)
        Edge flag of each vertex (the edge from it to the next vertex).

    Returns
    -------
    rows : float32 (m, D)
    flags : bool (m,)
        The clipped polygon (m may be 0).
    """
    poly = [np.asarray(r, np.float32) for r in rows]
    fl = [bool(f) for f in flags]
    for a, s in _PLANES:
        if not poly:
            break
        out, ofl = [], []
        m = len(poly)
        d = [np.float32(p[3] + np.float32(s) * p[a]) for p in poly]
        for k in range(m):
            cur, nxt = poly[k], poly[(k + 1) % m]
            dc, dn = d[k], d[(k + 1) % m]
            cin, nin = dc >= 0, dn >= 0
            if cin:
                out.append(cur)
                ofl.append(fl[k])
            if cin != nin and dc != 0 and dn != 0:
                pin, pout, din, dout = (cur, nxt, dc, dn) if cin else (nxt, cur, dn, dc)
                t = np.float32(din / np.float32(din - dout))
                out.append((pin + t * (pout - pin)).astype(np.float32))
                # leaving: the new edge runs along the clip plane (boundary); entering: the
                # rest of the original edge keeps its flag.
                ofl.append(True if cin else fl[k])
        poly, fl = out, ofl
    if not poly:
        return np.zeros((0, len(rows[0]) if len(rows) else 4), np.float32), np.zeros(0, bool)
    return np.stack(poly).astype(np.float32), np.asarray(fl, bool)
