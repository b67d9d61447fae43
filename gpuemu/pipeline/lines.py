"""Line segment rasterization (GL 1.4 §3.4): the exact diamond-exit rule, wide lines, line
stipple, and the segment parameter t of eq. 3.3.

Endpoints are snapped to the same fixed-point grid as triangle vertices (``subpixel_bits``
fraction bits, :func:`gpuemu.pipeline.raster.snap`); everything after that is exact integer
arithmetic, the spec's perturbation (pa, pb) - (eps, eps^2) included, evaluated symbolically:

* The diamond R_f = {|x - xf| + |y - yf| < 1/2} of fragment f meets an x-major segment (slope
  in [-1, 1]) that passes through it exactly where the segment crosses the diamond's vertical
  diagonal x = xf (for |slope| <= 1, the point of the line at x = xf lies in R_f whenever any
  point of the line does). So the fragments are: one per column whose centre xf the
  perturbed segment crosses (pa_x - eps < xf < pb_x - eps, i.e. pa_x <= xf < pb_x after
  ordering), the row being the one whose diamond holds the crossing point; plus the diamond
  holding the perturbed start point, if any; minus the diamond holding the perturbed end point
  (the "exit" condition). y-major segments use the horizontal diagonal.
* With V = (py - yf) dx + (xf - px) dy, the crossing lies inside R_f iff
  |V + eps dy - eps^2 dx| < dx / 2 (dx > 0): the ties V = +-dx/2 are decided by the sign of
  the first non-zero coefficient of eps, eps^2, which never vanishes. A point (x, y) lies in
  the perturbed diamond iff |u| + |v| < 1/2 with u = x - xf, v = y - yf, or |u| + |v| = 1/2
  and u > 0.

Wide lines (§3.4.2): the segment is offset by -(w-1)/2 in the minor direction and each
fragment of the width-1 rasterization becomes a column (x-major) or row (y-major) of w
fragments; stippling acts on the width-1 fragments.

Two executors produce the same fragments, bit for bit: a vectorised NumPy one and a
``numba.njit`` one (count pass, prefix sum, fill pass). The per-segment setup is shared
NumPy code; both then evaluate the same integer formulas.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..runtime import jit
import numpy as np

from .raster import snap

__all__ = ["LineFragments", "rasterize_lines", "line_parameter", "stipple_mask",
           "stipple_counters"]


@dataclass
class LineFragments:
    """Fragments of a batch of segments.

    Attributes
    ----------
    x, y : int64 (N,)
        Window pixels (centre x + 1/2, y + 1/2), in segment order, then from the start point
        towards the end point, then bottom to top (x-major) / left to right (y-major) within
        a column / row of a wide line.
    seg : int64 (N,)
        Segment of each fragment.
    k : int64 (N,)
        Index of the width-1 fragment (its column or row) within its segment, 0 at the start:
        the stipple counter's increment.
    count : int64 (L,)
        Width-1 fragments per segment (what the stipple counter s advances by).
    X, Y : int64 (L, 2)
        The snapped endpoints (before the wide-line offset), for :func:`line_parameter`.
    """

    x: np.ndarray
    y: np.ndarray
    seg: np.ndarray
    k: np.ndarray
    count: np.ndarray
    X: np.ndarray
    Y: np.ndarray

    def __len__(self) -> int:
        return int(self.x.shape[0])


def _in_diamond(x, y, i, j, one, half):
    """Whether the perturbed point (x, y) - (eps, eps^2) lies in R of pixel (i, j)."""
    u = x - (i * one + half)
    v = y - (j * one + half)
    base = np.abs(u) + np.abs(v) - half
    return (base < 0) | ((base == 0) & (u > 0))


def _setup(X: np.ndarray, Y: np.ndarray, width: int, one: int, half: int):
    """Per-segment integers shared by both executors (vectorised, int64 exact)."""
    ax, bx = X[:, 0].copy(), X[:, 1].copy()
    ay, by = Y[:, 0].copy(), Y[:, 1].copy()
    dx, dy = bx - ax, by - ay
    xmaj = np.abs(dx) >= np.abs(dy)
    off = (width - 1) * half                       # (w - 1) / 2 pixels in grid units
    if off:
        ay = np.where(xmaj, ay - off, ay)
        by = np.where(xmaj, by - off, by)
        ax = np.where(xmaj, ax, ax - off)
        bx = np.where(xmaj, bx, bx - off)
    # Major / minor coordinates of the start and end points.
    a_maj, a_min = np.where(xmaj, ax, ay), np.where(xmaj, ay, ax)
    b_maj, b_min = np.where(xmaj, bx, by), np.where(xmaj, by, bx)
    swap = a_maj > b_maj
    p_maj, p_min = np.where(swap, b_maj, a_maj), np.where(swap, b_min, a_min)
    q_maj, q_min = np.where(swap, a_maj, b_maj), np.where(swap, a_min, b_min)
    d_maj, d_min = q_maj - p_maj, q_min - p_min
    lo = -((half - p_maj) // one)                  # ceil((p - half) / one)
    hi = -((half - q_maj) // one) - 1
    step = np.where(swap, -1, 1).astype(np.int64)
    # x-major ties go by the sign of dy (the eps coefficient); y-major ones never include.
    tie = xmaj & (d_min > 0)
    den = np.maximum(one * d_maj, 1)
    ncross = np.maximum(hi - lo + 1, 0)

    def minor(c):
        n = (p_min - half) * d_maj + (c * one + half - p_maj) * d_min + half * d_maj
        return np.where(tie, n // den, (n - 1) // den)

    ia, ja = (ax - 1) // one, (ay - 1) // one       # pixels holding the perturbed ends
    ib, jb = (bx - 1) // one, (by - 1) // one
    in_a = _in_diamond(ax, ay, ia, ja, one, half)
    in_b = _in_diamond(bx, by, ib, jb, one, half)
    a_cmaj, a_cmin = np.where(xmaj, ia, ja), np.where(xmaj, ja, ia)
    b_cmaj, b_cmin = np.where(xmaj, ib, jb), np.where(xmaj, jb, ib)
    first = np.where(swap, hi, lo)
    dup = (ncross > 0) & (a_cmaj == first) & (minor(first) == a_cmin)
    same_ab = (ia == ib) & (ja == jb)
    start = in_a & ~dup & ~(in_b & same_ab)
    b_crossed = in_b & (b_cmaj >= lo) & (b_cmaj <= hi) & (minor(b_cmaj) == b_cmin)
    skip = np.where(b_crossed, np.where(swap, hi - b_cmaj, b_cmaj - lo), -1)
    count = ncross - (skip >= 0) + start
    return dict(xmaj=xmaj, lo=lo, hi=hi, step=step, p_maj=p_maj, p_min=p_min, d_maj=d_maj,
                d_min=d_min, tie=tie, den=den, ncross=ncross, start=start, sx=ia, sy=ja,
                skip=skip, count=count.astype(np.int64))


@jit(fastmath=False, nogil=True)
def _fill_kernel(xmaj, lo, hi, step, p_maj, p_min, d_maj, d_min, tie, den, ncross, start, sx,
                 sy, skip, offsets, width, one, half, ox, oy, oseg, ok):
    for s in range(lo.shape[0]):
        o = offsets[s]
        k = 0
        if start[s]:
            for r in range(width):
                if xmaj[s]:
                    ox[o] = sx[s]
                    oy[o] = sy[s] + r
                else:
                    ox[o] = sx[s] + r
                    oy[o] = sy[s]
                oseg[o] = s
                ok[o] = k
                o += 1
            k += 1
        for m in range(ncross[s]):
            if m == skip[s]:
                continue
            c = lo[s] + m if step[s] > 0 else hi[s] - m
            n = (p_min[s] - half) * d_maj[s] + (c * one + half - p_maj[s]) * d_min[s] \
                + half * d_maj[s]
            if tie[s]:
                mn = n // den[s]
            else:
                mn = (n - 1) // den[s]
            for r in range(width):
                if xmaj[s]:
                    ox[o] = c
                    oy[o] = mn + r
                else:
                    ox[o] = mn + r
                    oy[o] = c
                oseg[o] = s
                ok[o] = k
                o += 1
            k += 1


def _emit_numba(p, width, one, half):
    count = p["count"]
    offsets = np.zeros(count.shape[0], np.int64)
    if count.shape[0] > 1:
        offsets[1:] = np.cumsum(count * width)[:-1]
    total = int((count * width).sum())
    ox = np.empty(total, np.int64)
    oy = np.empty(total, np.int64)
    oseg = np.empty(total, np.int64)
    ok = np.empty(total, np.int64)
    _fill_kernel(p["xmaj"], p["lo"], p["hi"], p["step"], p["p_maj"], p["p_min"], p["d_maj"],
                 p["d_min"], p["tie"], p["den"], p["ncross"], p["start"], p["sx"], p["sy"],
                 p["skip"], offsets, int(width), int(one), int(half), ox, oy, oseg, ok)
    return ox, oy, oseg, ok


def _emit_numpy(p, width, one, half):
    L = p["lo"].shape[0]
    ncross = p["ncross"]
    seg_c = np.repeat(np.arange(L, dtype=np.int64), ncross)
    m = np.arange(int(ncross.sum()), dtype=np.int64) - np.repeat(np.cumsum(ncross) - ncross,
                                                                 ncross)
    keep = m != p["skip"][seg_c]
    seg_c, m = seg_c[keep], m[keep]
    g = {k: v[seg_c] for k, v in p.items()}
    c = np.where(g["step"] > 0, g["lo"] + m, g["hi"] - m)
    n = (g["p_min"] - half) * g["d_maj"] + (c * one + half - g["p_maj"]) * g["d_min"] \
        + half * g["d_maj"]
    mn = np.where(g["tie"], n // g["den"], (n - 1) // g["den"])
    cx = np.where(g["xmaj"], c, mn)
    cy = np.where(g["xmaj"], mn, c)
    # The crossing fragments' index k: after the start fragment (if any), skipping none.
    kc = np.arange(seg_c.shape[0], dtype=np.int64)
    first = np.searchsorted(seg_c, np.arange(L), side="left")
    kc = kc - first[seg_c] + p["start"][seg_c]
    ss = np.flatnonzero(p["start"])
    x = np.concatenate([p["sx"][ss], cx])
    y = np.concatenate([p["sy"][ss], cy])
    seg = np.concatenate([ss, seg_c])
    k = np.concatenate([np.zeros(ss.shape[0], np.int64), kc])
    order = np.lexsort((k, seg))
    x, y, seg, k = x[order], y[order], seg[order], k[order]
    if width > 1:
        r = np.tile(np.arange(width, dtype=np.int64), x.shape[0])
        xm = np.repeat(p["xmaj"][seg], width)
        x, y, seg, k = (np.repeat(v, width) for v in (x, y, seg, k))
        x = np.where(xm, x, x + r)
        y = np.where(xm, y + r, y)
    return x, y, seg, k


def rasterize_lines(xw: np.ndarray, yw: np.ndarray, width: int = 1, *,
                    subpixel_bits: int = 8, engine: str = "numba") -> LineFragments:
    """Rasterize segments with the diamond-exit rule (§3.4.1) and width ``width`` (§3.4.2).

    Parameters
    ----------
    xw, yw : float32 (L, 2)
        Window coordinates of each segment's start and end point.
    width : int >= 1
        The rounded, clamped line width.
    subpixel_bits : int
    engine : {"numba", "numpy"}
        Identical results.

    Returns
    -------
    LineFragments
        Every fragment, also those outside the window (the stipple counter counts them;
        pixel ownership removes them).
    """
    if engine not in ("numba", "numpy"):
        raise ValueError(f"unknown engine {engine!r} (use 'numba' or 'numpy')")
    width = int(width)
    if width < 1:
        raise ValueError(f"rasterize_lines: width must be >= 1, got {width}")
    one = 1 << int(subpixel_bits)
    half = one >> 1
    X = snap(np.asarray(xw).reshape(-1, 2), subpixel_bits)
    Y = snap(np.asarray(yw).reshape(-1, 2), subpixel_bits)
    # The setup multiplies two coordinates: keep them below 2^30 grid units so int64 is exact
    # (clipped segments lie within the viewport, at most 4096 pixels wide, so only a viewport
    # placed far outside the window gets here).
    if X.size and max(int(np.abs(X).max()), int(np.abs(Y).max())) >= 1 << 30:
        raise ValueError("rasterize_lines: window coordinates beyond 2^30 sub-pixel units "
                         f"({2 ** (30 - int(subpixel_bits))} pixels) cannot be rasterized "
                         "exactly; move the viewport closer to the window")
    p = _setup(X, Y, width, one, half)
    emit = _emit_numba if engine == "numba" else _emit_numpy
    x, y, seg, k = emit(p, width, one, half)
    return LineFragments(x, y, seg, k, p["count"], X, Y)


def line_parameter(lf: LineFragments, subpixel_bits: int = 8) -> np.ndarray:
    """t of eq. 3.3 at each fragment centre: (pr - pa).(pb - pa) / |pb - pa|^2, with the
    snapped endpoints, float64 (N,). The integer dot products are exact in float64; one
    division. (Wide-line fragments use their own centres.)"""
    one = 1 << int(subpixel_bits)
    half = one >> 1
    s = lf.seg
    ax, ay = lf.X[s, 0], lf.Y[s, 0]
    dx, dy = lf.X[s, 1] - ax, lf.Y[s, 1] - ay
    num = (lf.x * one + half - ax) * dx + (lf.y * one + half - ay) * dy
    den = dx * dx + dy * dy
    return num.astype(np.float64) / np.maximum(den, 1).astype(np.float64)


def stipple_counters(count: np.ndarray, group: np.ndarray) -> np.ndarray:
    """The stipple counter s at the start of each segment (int64 (L,)): the width-1
    fragments of the earlier segments of the same group (groups are consecutive runs)."""
    count = np.asarray(count, np.int64)
    if count.shape[0] == 0:
        return count.copy()
    before = np.cumsum(count) - count
    new = np.ones(count.shape[0], bool)
    new[1:] = group[1:] != group[:-1]
    base = np.maximum.accumulate(np.where(new, np.arange(count.shape[0]), 0))
    return before - before[base]


def stipple_mask(s: np.ndarray, repeat: int, pattern: int) -> np.ndarray:
    """Line stipple (§3.4.2): bool, bit floor(s / r) mod 16 of the pattern is set."""
    b = (np.asarray(s, np.int64) // int(repeat)) % 16
    return ((int(pattern) >> b) & 1).astype(bool)
