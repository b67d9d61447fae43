"""Non-antialiased point rasterization (GL 1.4 §3.3.1).

The width is the point size rounded to the nearest integer (halves up), at least 1, at most
the implementation maximum. Window coordinates are snapped to the same fixed-point grid as
triangle and line vertices (``subpixel_bits``); then

* odd width w: the centre is (floor(xw) + 1/2, floor(yw) + 1/2) and the fragments are the w x w
  pixels around it;
* even width w: the centre is (floor(xw + 1/2), floor(yw + 1/2)), a pixel corner, and the
  fragments are the w x w pixels whose centres lie in the square of side w around it.

Every fragment of a point carries the data of its vertex. Only fragments inside the window
are produced (pixel ownership would remove the others; points have no stipple counter).

Two executors, bit-identical (integers only): vectorised NumPy and a ``numba.njit`` kernel.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..runtime import jit
import numpy as np

from .raster import snap

__all__ = ["PointFragments", "point_width", "rasterize_points"]


@dataclass
class PointFragments:
    """x, y int64 (N,) window pixels; point int64 (N,) the point (index into the batch) of
    each fragment. Points in batch order, each one's fragments bottom to top, left to
    right."""

    x: np.ndarray
    y: np.ndarray
    point: np.ndarray

    def __len__(self) -> int:
        return int(self.x.shape[0])


def point_width(size, max_width: float) -> np.ndarray:
    """§3.3.1: round the size to the nearest integer (halves up), 0 -> 1, clamp to the
    maximum; int64 array of the shape of ``size``."""
    s = np.minimum(np.asarray(size, np.float64), float(max_width))
    w = np.floor(np.nan_to_num(s, nan=1.0) + 0.5)
    return np.maximum(w, 1.0).astype(np.int64)


def _corners(xw, yw, width, bits):
    """Lower-left pixel of each point's square (shared by both executors)."""
    one = 1 << bits
    half = one >> 1
    X = snap(xw, bits)
    Y = snap(yw, bits)
    odd = (width & 1) == 1
    x0 = np.where(odd, (X >> bits) - (width - 1) // 2, ((X + half) >> bits) - width // 2)
    y0 = np.where(odd, (Y >> bits) - (width - 1) // 2, ((Y + half) >> bits) - width // 2)
    return x0, y0


@jit(fastmath=False, nogil=True)
def _fill_kernel(x0, y0, width, W, H, offsets, ox, oy, op):
    for p in range(x0.shape[0]):
        o = offsets[p]
        for j in range(max(y0[p], 0), min(y0[p] + width[p], H)):
            for i in range(max(x0[p], 0), min(x0[p] + width[p], W)):
                ox[o] = i
                oy[o] = j
                op[o] = p
                o += 1


def rasterize_points(xw: np.ndarray, yw: np.ndarray, width, window: tuple[int, int], *,
                     subpixel_bits: int = 8, engine: str = "numba") -> PointFragments:
    """Fragments of square points.

    Parameters
    ----------
    xw, yw : float32 (P,)
        Window coordinates of the points.
    width : int or int (P,)
        Point widths from :func:`point_width`.
    window : (width, height)
    subpixel_bits : int
    engine : {"numba", "numpy"}
        Identical results.

    Returns
    -------
    PointFragments
    """
    if engine not in ("numba", "numpy"):
        raise ValueError(f"unknown engine {engine!r} (use 'numba' or 'numpy')")
    xw = np.asarray(xw).reshape(-1)
    w = np.broadcast_to(np.asarray(width, np.int64), xw.shape).copy()
    x0, y0 = _corners(xw, np.asarray(yw).reshape(-1), w, int(subpixel_bits))
    W, H = int(window[0]), int(window[1])
    nx = np.clip(np.minimum(x0 + w, W) - np.maximum(x0, 0), 0, None)
    ny = np.clip(np.minimum(y0 + w, H) - np.maximum(y0, 0), 0, None)
    count = nx * ny
    if engine == "numba":
        offsets = np.zeros(count.shape[0], np.int64)
        if count.shape[0] > 1:
            offsets[1:] = np.cumsum(count)[:-1]
        total = int(count.sum())
        ox, oy, op = (np.empty(total, np.int64) for _ in range(3))
        _fill_kernel(x0, y0, w, W, H, offsets, ox, oy, op)
        return PointFragments(ox, oy, op)
    pt = np.repeat(np.arange(xw.shape[0], dtype=np.int64), count)
    r = np.arange(int(count.sum()), dtype=np.int64) - np.repeat(np.cumsum(count) - count, count)
    nxp = np.maximum(nx[pt], 1)
    x = np.maximum(x0[pt], 0) + r % nxp
    y = np.maximum(y0[pt], 0) + r // nxp
    return PointFragments(x, y, pt)
