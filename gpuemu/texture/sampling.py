"""Vectorised NumPy texture lookups over a :class:`PackedTexture` (GL 1.4 3.8.6-3.8.9): the
reference sampler.

The rules (wrap modes, texel fetch with border, NEAREST / LINEAR, level selection, depth
comparison) are the element functions and tables of :mod:`gpuemu.texture.semantics`,
evaluated here on arrays of lanes with the texture's state as Python values; the compiled
samplers (:mod:`gpuemu.texture.kernels`, :mod:`gpuemu.texture.codegen`) compile the same
functions. Lanes are split by what their lookup needs (NEAREST lanes never compute weights;
only lanes between two mipmap levels fetch a second level).
"""

from __future__ import annotations

import numpy as np

from .._deprecation import renamed
from ..runtime.quantizers import quantize_weight

from . import semantics as sem
from .packed import (
    COMPARE_NONE, FP_BORDER, FP_C, FP_MAX_LOD, FP_MIN_LOD, IP_BASE, IP_BORDER, IP_COMPARE,
    IP_CUBE, IP_DIMS, IP_MAG_FILTER, IP_MIN_FILTER, IP_NCOMP, IP_NLEVELS, IP_Q, IP_RECT,
    IP_WEIGHT_BITS, IP_WRAP_R, IP_WRAP_S, IP_WRAP_T,
    PackedTexture,
)

F0 = np.float32(0.0)
F1 = np.float32(1.0)
FHALF = np.float32(0.5)
F2 = np.float32(2.0)


def texel_coord(s: np.ndarray, n: np.ndarray, wrap: int, rect: bool) -> np.ndarray:
    """Wrap coordinates and scale them to texel space (3.8.7; u = 2^n s).

    Parameters
    ----------
    s : float32 (N,)
        Coordinates.
    n : int64 (N,)
        Image size along the axis (without border) per lane.
    wrap : int
        WRAP_* code.
    rect : bool
        Rectangle texture: s is already in texels.

    Returns
    -------
    float32 (N,)
        NaN coordinates are taken as 0; infinite ones as 0 under REPEAT and MIRRORED_REPEAT.
    """
    row = sem.WRAPS[wrap]
    with np.errstate(over="ignore"):
        return sem.wrap_coord(s, n.astype(np.float32), row.fold, row.mirror, row.clamp,
                              row.lo, row.hi, bool(rect))


def nearest_index(u: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Equation 3.19: floor(u), and n - 1 where u = n (s = 1). int64 (N,)."""
    return sem.nearest_index(u, n)


def compare_reference(r: np.ndarray) -> np.ndarray:
    """R of 3.8.14: the r coordinate clamped to [0, 1], NaN taken as 0. float32 (N,)."""
    return sem.compare_reference(np.asarray(r, np.float32)).astype(np.float32)


def shadow_compare(dt: np.ndarray, ref: np.ndarray, mode: int) -> np.ndarray:
    """3.8.14 per texel: 1.0 where R <= Dt (LEQUAL) or R >= Dt (GEQUAL), else 0.0.

    dt float32 (N, 1), ref float32 (N,), mode a COMPARE_* code other than NONE. As in the
    kernels, R >= Dt is evaluated as -R <= -Dt (exact: both are finite, in [0, 1])."""
    sgn = sem.compare_sign(mode)
    return sem.compare_texel((sgn * ref)[:, None], sgn, dt)


def _fetch(p: PackedTexture, off, w, h, d, bs, bsy, bsz, i, j, k, ref=None) -> np.ndarray:
    """Texels (N, C) at integer (i, j, k) per lane, border values outside the image; each
    compared with ``ref`` (float32 (N,)) unless it is None (see :mod:`.packed`)."""
    row = sem.texel_row(off, w, h, d, bs, bsy, bsz, i, j, k)
    outside = row < 0
    row = np.where(outside, 0, row)
    ncomp = int(p.iparams[IP_NCOMP])
    vals = p.texels[row]
    if outside.any():
        border = p.fparams[FP_BORDER:FP_BORDER + ncomp]
        vals = np.where(outside[:, None], border[None, :], vals)
    if ref is not None:
        vals = shadow_compare(vals, ref, int(p.iparams[IP_COMPARE]))
    return vals


def sample_image(p: PackedTexture, image: np.ndarray, linear: bool, s: np.ndarray,
                 t: np.ndarray, r: np.ndarray) -> np.ndarray:
    """NEAREST or LINEAR lookups, one image index (face * L + level) per lane.

    Parameters
    ----------
    p : PackedTexture
    image : int64 (N,)
    linear : bool
    s, t, r : float32 (N,)
        r: the third coordinate of 3D textures, else the depth comparison's reference.

    Returns
    -------
    float32 (N, C)
        With a depth comparison, the filter weights apply to the compared texels.
    """
    ip = p.iparams
    off = p.levels[image, 0]
    w = p.levels[image, 1]
    h = p.levels[image, 2]
    d = p.levels[image, 3]
    dims = int(ip[IP_DIMS])
    rect = bool(ip[IP_RECT])
    bs = int(ip[IP_BORDER])
    bsy = bs if dims >= 2 else 0
    bsz = bs if dims == 3 else 0
    ws, wt, wr = int(ip[IP_WRAP_S]), int(ip[IP_WRAP_T]), int(ip[IP_WRAP_R])
    zero_i = np.zeros(image.shape[0], dtype=np.int64)
    # depth textures are 1D, 2D or rectangles: r is free to carry the reference
    compare = int(ip[IP_COMPARE]) != COMPARE_NONE and dims < 3
    ref = compare_reference(r) if compare else None
    u = texel_coord(s, w, ws, rect)
    if dims >= 2:
        v = texel_coord(t, h, wt, rect)
    if dims == 3:
        x = texel_coord(r, d, wr, False)
    if not linear:
        i = nearest_index(u, w)
        j = nearest_index(v, h) if dims >= 2 else zero_i
        k = nearest_index(x, d) if dims == 3 else zero_i
        return _fetch(p, off, w, h, d, bs, bsy, bsz, i, j, k, ref)

    bits = int(ip[IP_WEIGHT_BITS])
    i0, i1, alpha = sem.linear_axis(u, w, sem.WRAPS[ws].index_mod, bits)
    alpha = alpha[:, None]

    def tex(i, j, k):
        return _fetch(p, off, w, h, d, bs, bsy, bsz, i, j, k, ref)

    if dims == 1:
        return sem.filter1(alpha, tex(i0, zero_i, zero_i), tex(i1, zero_i, zero_i))
    j0, j1, beta = sem.linear_axis(v, h, sem.WRAPS[wt].index_mod, bits)
    ab = sem.weights2(alpha, beta[:, None])
    if dims == 2:
        return sem.filter2(*ab, tex(i0, j0, zero_i), tex(i1, j0, zero_i), tex(i0, j1, zero_i),
                           tex(i1, j1, zero_i))
    k0, k1, gamma = sem.linear_axis(x, d, sem.WRAPS[wr].index_mod, bits)
    wts = sem.weights3(*ab, gamma[:, None])
    return sem.filter3(*wts, tex(i0, j0, k0), tex(i1, j0, k0), tex(i0, j1, k0),
                       tex(i1, j1, k0), tex(i0, j0, k1), tex(i1, j0, k1), tex(i0, j1, k1),
                       tex(i1, j1, k1))


def cube_face(rx: np.ndarray, ry: np.ndarray, rz: np.ndarray):
    """Table 3.20 per lane: (face int64 (N,), s float32 (N,), t float32 (N,)); the rule is
    :func:`gpuemu.texture.semantics.cube_face`, evaluated on arrays."""
    with np.errstate(divide="ignore", invalid="ignore"):
        face, s, t = sem.cube_face(np.asarray(rx, np.float32), np.asarray(ry, np.float32),
                                    np.asarray(rz, np.float32))
    return np.asarray(face, np.int64), np.asarray(s, np.float32), np.asarray(t, np.float32)


def sample(p: PackedTexture, coords: np.ndarray, lod: np.ndarray | None = None) -> np.ndarray:
    """Texture lookups with level selection (3.8.8 mipmapping, 3.8.9 switch-over point c).

    Parameters
    ----------
    p : PackedTexture
    coords : float32 (N, k)
        k >= the coordinates the target reads (1D: s; 2D and rectangles: s, t; 3D and cube
        maps: s, t, r).
    lod : float32 (N,) or None
        lambda before clamping to [lodmin, lodmax]; None or NaN means lambda = 0.

    Returns
    -------
    float32 (N, C)
    """
    coords = np.asarray(coords, dtype=np.float32)
    if coords.ndim == 1:
        coords = coords[:, None]
    n = coords.shape[0]
    ip, fp = p.iparams, p.fparams
    ncomp = int(ip[IP_NCOMP])
    cols = [coords[:, c] if c < coords.shape[1] else np.zeros(n, np.float32) for c in range(3)]
    s, t, r = cols
    face = np.zeros(n, dtype=np.int64)
    if ip[IP_CUBE]:
        face, s, t = cube_face(s, t, r)
    nlev = int(ip[IP_NLEVELS])
    first = face * nlev
    if lod is None:
        lam = np.zeros(n, dtype=np.float32)
    else:
        lam = np.asarray(lod, dtype=np.float32).reshape(n)
    lam = sem.clamp_lambda(lam, fp[FP_MIN_LOD], fp[FP_MAX_LOD])
    out = np.empty((n, ncomp), dtype=np.float32)

    mag = lam <= fp[FP_C]
    minf = sem.FILTERS[int(ip[IP_MIN_FILTER])]
    # (lanes, image index, linear?) groups, and lanes blended between two levels
    groups: list[tuple[np.ndarray, np.ndarray, bool]] = []
    if mag.any():
        idx = np.nonzero(mag)[0]
        groups.append((idx, first[idx], sem.FILTERS[int(ip[IP_MAG_FILTER])].linear))
    mini = np.nonzero(~mag)[0]
    blend = None
    if mini.size:
        base, q = int(ip[IP_BASE]), int(ip[IP_Q])
        if minf.mipmap == sem.MIP_NONE:
            groups.append((mini, first[mini], minf.linear))
        elif minf.mipmap == sem.MIP_NEAREST:
            dlev = sem.nearest_level(lam[mini], base, q)
            groups.append((mini, first[mini] + dlev - base, minf.linear))
        else:
            d1, two, f = sem.linear_levels(lam[mini], base, q, int(ip[IP_WEIGHT_BITS]))
            ti = mini[~two]
            if ti.size:
                groups.append((ti, first[ti] + q - base, minf.linear))
            bi = mini[two]
            if bi.size:
                blend = (bi, first[bi] + d1[two] - base, minf.linear, f[two][:, None])
    for idx, image, linear in groups:
        out[idx] = sample_image(p, image, linear, s[idx], t[idx], r[idx])
    if blend is not None:
        bi, img1, linear, f = blend
        tau1 = sample_image(p, img1, linear, s[bi], t[bi], r[bi])
        tau2 = sample_image(p, img1 + 1, linear, s[bi], t[bi], r[bi])
        out[bi] = sem.mix_levels(f, tau1, tau2)
    return out


__all__ = ["sample", "sample_image", "cube_face", "texel_coord", "nearest_index",
           "quantize_weight", "compare_reference", "shadow_compare"]

__getattr__ = renamed(__name__,
                      {"quantise_weight": "gpuemu.runtime.quantizers:quantize_weight"})
