"""Per-lane texture lookups as ``numba.njit`` functions, for compiled fragment kernels.

The rules are the element functions and tables of :mod:`gpuemu.texture.semantics` (GL 1.4
sections 3.8.6-3.8.9), compiled for scalars, the tables' rows read at run time from the
packed state's codes; :mod:`gpuemu.texture.sampling` evaluates the same functions on arrays,
so both give bit-identical results. A kernel calls::

    sample(texels, levels, iparams, fparams, s, t, r, lod, out)

with the four arrays of :meth:`Texture.packed() <gpuemu.texture.Texture.packed>`, float32
coordinates (unused ones ignored: 1D reads s, 2D and rectangles s and t, 3D and cube maps
s, t and r), a float32 lambda (NaN means "no lambda": lambda = 0, as for points) and a
float32 ``out`` of at least C elements that receives the texel's C components. A depth
texture that compares (GL 1.4 3.8.14) takes r as the reference R: pass it even for 1D
lookups (``sample_1d`` passes 0).

All functions are compiled with ``fastmath=False``; every constant is float32 so no
operation is silently promoted to float64.
"""

from __future__ import annotations

import numba
import numpy as np

from .. import _deprecation
from ..runtime import jit
from ..runtime import quantizers as _quantize

from . import semantics as _sem
from .packed import (
    COMPARE_GEQUAL, COMPARE_NONE, FP_BORDER, FP_C, FP_MAX_LOD, FP_MIN_LOD, IP_BASE, IP_BORDER, IP_COMPARE,
    IP_CUBE, IP_DIMS, IP_MAG_FILTER, IP_MIN_FILTER, IP_NCOMP, IP_NLEVELS, IP_Q, IP_RECT,
    IP_WEIGHT_BITS, IP_WRAP_R, IP_WRAP_S, IP_WRAP_T,
)

F0 = np.float32(0.0)
F1 = np.float32(1.0)
FHALF = np.float32(0.5)
F2 = np.float32(2.0)

# error_model="numpy": a zero-length cube direction divides 0 by 0 to NaN, as in NumPy,
# instead of raising ZeroDivisionError.
# jit: numba.njit plus gpuemu's disk cache (gpuemu.runtime), so that a new kernel that
# calls sample() loads sample's machine code instead of compiling it again (about 2 s).
_jit = jit(fastmath=False, nogil=True, error_model="numpy")


_WRAP_FOLD = _sem.WRAP_FOLD
_WRAP_MIRROR = _sem.WRAP_MIRROR
_WRAP_CLAMPS = _sem.WRAP_CLAMPS
_WRAP_LO = _sem.WRAP_LO
_WRAP_HI = _sem.WRAP_HI
_WRAP_INDEX_MOD = _sem.WRAP_INDEX_MOD
_FILTER_IS_LINEAR = _sem.FILTER_IS_LINEAR
_FILTER_MIPMAP = _sem.FILTER_MIPMAP
_MIP_NONE = _sem.MIP_NONE
_MIP_NEAREST = _sem.MIP_NEAREST
_wrap_coord = _sem.wrap_coord
_clamp_lambda = _sem.clamp_lambda
_nearest_level = _sem.nearest_level
_linear_levels = _sem.linear_levels
_compare_texel = _sem.compare_texel
_weights2 = _sem.weights2
_weights3 = _sem.weights3
_filter1 = _sem.filter1
_filter2 = _sem.filter2
_filter3 = _sem.filter3
_mix_levels = _sem.mix_levels
_linear_axis = _sem.linear_axis
_texel_row = _sem.texel_row


@_jit
def texel_coord(s, n, wrap, rect):
    """Wrap one coordinate and scale it to texel space (3.8.7, u = 2^n s), float32: the
    :data:`~gpuemu.texture.semantics.WRAPS` row of the WRAP_* code ``wrap``."""
    return _wrap_coord(s, np.float32(n), _WRAP_FOLD[wrap], _WRAP_MIRROR[wrap],
                       _WRAP_CLAMPS[wrap], _WRAP_LO[wrap], _WRAP_HI[wrap], rect)


#: Equation 3.19 (:func:`gpuemu.texture.semantics.nearest_index`), compiled.
nearest_index = _jit(_sem.nearest_index)

#: Filter weights rounded to ``bits`` fraction bits (FAITHFULNESS 81): the one definition of
#: :mod:`gpuemu.runtime.quantizers`, compiled.
quantize_weight = _jit(_quantize.quantize_weight)

#: Row of a texel or -1 for the border (:func:`gpuemu.texture.semantics.texel_row`), compiled.
texel_row = _jit(_sem.texel_row)


@_jit
def linear_axis(u, n, wrap, bits):
    """LINEAR along one axis (:func:`gpuemu.texture.semantics.linear_axis` for the WRAP_*
    code ``wrap``): (i0, i1, alpha)."""
    return _linear_axis(u, n, _WRAP_INDEX_MOD[wrap], bits)


#: Table 3.20 (:func:`gpuemu.texture.semantics.cube_face`, compiled for scalars here).
cube_face = _sem.cube_face


@_jit
def sample(texels, levels, iparams, fparams, s, t, r, lod, out):
    """One texture lookup with level selection (3.8.8 mipmapping, 3.8.9 switch-over).

    Parameters
    ----------
    texels, levels, iparams, fparams : arrays of :class:`PackedTexture`
    s, t, r : float32
        Texture coordinates (after division by q; rectangles: in texels).
    lod : float32
        lambda before clamping to [lodmin, lodmax]; NaN means lambda = 0.
    out : float32 array, length >= C
        Receives the C components.

    Notes
    -----
    One function with no array-taking helpers: Numba does not inline calls that pass arrays
    and pays reference counting on each, which made a lookup several times slower.
    """
    face = 0
    if iparams[IP_CUBE] != 0:
        face, s, t = cube_face(s, t, r)
    first = face * iparams[IP_NLEVELS]
    lam = _clamp_lambda(lod, fparams[FP_MIN_LOD], fparams[FP_MAX_LOD])
    bits = iparams[IP_WEIGHT_BITS]

    # which image(s) and filter (the FILTERS rows): magnification, single level, or a pair
    # of levels
    nimg = 1
    f = F0
    if lam <= fparams[FP_C]:
        image = first
        linear = _FILTER_IS_LINEAR[iparams[IP_MAG_FILTER]]
    else:
        minf = iparams[IP_MIN_FILTER]
        linear = _FILTER_IS_LINEAR[minf]
        mip = _FILTER_MIPMAP[minf]
        if mip == _MIP_NONE:
            image = first
        else:
            base = iparams[IP_BASE]
            q = iparams[IP_Q]
            if mip == _MIP_NEAREST:
                image = first + _nearest_level(lam, base, q) - base
            else:
                # at or above q: d1 = d2 = q, the blend of a level with itself is that level
                d1, two, f = _linear_levels(lam, base, q, bits)
                image = first + d1 - base
                if two:
                    nimg = 2

    dims = iparams[IP_DIMS]
    rect = iparams[IP_RECT] != 0
    bs = iparams[IP_BORDER]
    bsy = bs if dims >= 2 else 0
    bsz = bs if dims == 3 else 0
    ncomp = iparams[IP_NCOMP]
    ws = iparams[IP_WRAP_S]
    wt = iparams[IP_WRAP_T]
    wr = iparams[IP_WRAP_R]
    # Depth comparison (3.8.14): each texel read becomes 1.0 or 0.0 before any weighting.
    # Depth textures are 1D, 2D or rectangles, so r is free to carry R = clamp(r, 0, 1) (NaN
    # as 0). R >= Dt is written -R <= -Dt (exact for these finite values), one expression
    # for both functions. This exact form and order is measured to keep the other lookups
    # as fast as before the comparison existed: helper calls, or sgn computed before ref,
    # made every lookup about twice as slow (LLVM's choices on the whole function). So R and
    # the sign stay written out here: they are semantics.compare_reference and compare_sign
    # (the bit-identity tests of test_shadow.py compare them with the NumPy sampler); the
    # element functions in their place looked 5-10 % slower in (noisy) measurements.
    cmp = iparams[IP_COMPARE] if dims < 3 else COMPARE_NONE
    ref = min(r, F1) if r > F0 else F0
    sgn = np.float32(-1.0) if cmp == COMPARE_GEQUAL else F1
    sref = sgn * ref
    for level_pass in range(nimg):
        img = image + level_pass
        off = levels[img, 0]
        w = levels[img, 1]
        h = levels[img, 2]
        d = levels[img, 3]
        uu = texel_coord(s, w, ws, rect)
        vv = texel_coord(t, h, wt, rect) if dims >= 2 else F0
        xx = texel_coord(r, d, wr, False) if dims == 3 else F0
        if not linear:
            i = nearest_index(uu, w)
            j = nearest_index(vv, h) if dims >= 2 else np.int64(0)
            k = nearest_index(xx, d) if dims == 3 else np.int64(0)
            row = texel_row(off, w, h, d, bs, bsy, bsz, i, j, k)
            if cmp != COMPARE_NONE:
                # a depth texture has one component
                dt = texels[row, 0] if row >= 0 else fparams[FP_BORDER]
                tau = _compare_texel(sref, sgn, dt)
                out[0] = tau if level_pass == 0 else _mix_levels(f, out[0], tau)
                continue
            for c in range(ncomp):
                tau = texels[row, c] if row >= 0 else fparams[FP_BORDER + c]
                if level_pass == 0:
                    out[c] = tau
                else:
                    out[c] = _mix_levels(f, out[c], tau)
            continue
        i0, i1, alpha = linear_axis(uu, w, ws, bits)
        if dims == 1:
            r0 = texel_row(off, w, h, d, bs, bsy, bsz, i0, 0, 0)
            r1 = texel_row(off, w, h, d, bs, bsy, bsz, i1, 0, 0)
            if cmp != COMPARE_NONE:
                b = fparams[FP_BORDER]
                t0 = _compare_texel(sref, sgn, texels[r0, 0] if r0 >= 0 else b)
                t1 = _compare_texel(sref, sgn, texels[r1, 0] if r1 >= 0 else b)
                tau = _filter1(alpha, t0, t1)
                out[0] = tau if level_pass == 0 else _mix_levels(f, out[0], tau)
                continue
            for c in range(ncomp):
                b = fparams[FP_BORDER + c]
                t0 = texels[r0, c] if r0 >= 0 else b
                t1 = texels[r1, c] if r1 >= 0 else b
                tau = _filter1(alpha, t0, t1)
                if level_pass == 0:
                    out[c] = tau
                else:
                    out[c] = _mix_levels(f, out[c], tau)
            continue
        j0, j1, beta = linear_axis(vv, h, wt, bits)
        ab00, ab10, ab01, ab11 = _weights2(alpha, beta)
        if dims == 2:
            r00 = texel_row(off, w, h, d, bs, bsy, bsz, i0, j0, 0)
            r10 = texel_row(off, w, h, d, bs, bsy, bsz, i1, j0, 0)
            r01 = texel_row(off, w, h, d, bs, bsy, bsz, i0, j1, 0)
            r11 = texel_row(off, w, h, d, bs, bsy, bsz, i1, j1, 0)
            if cmp != COMPARE_NONE:
                b = fparams[FP_BORDER]
                t00 = _compare_texel(sref, sgn, texels[r00, 0] if r00 >= 0 else b)
                t10 = _compare_texel(sref, sgn, texels[r10, 0] if r10 >= 0 else b)
                t01 = _compare_texel(sref, sgn, texels[r01, 0] if r01 >= 0 else b)
                t11 = _compare_texel(sref, sgn, texels[r11, 0] if r11 >= 0 else b)
                tau = _filter2(ab00, ab10, ab01, ab11, t00, t10, t01, t11)
                out[0] = tau if level_pass == 0 else _mix_levels(f, out[0], tau)
                continue
            for c in range(ncomp):
                b = fparams[FP_BORDER + c]
                t00 = texels[r00, c] if r00 >= 0 else b
                t10 = texels[r10, c] if r10 >= 0 else b
                t01 = texels[r01, c] if r01 >= 0 else b
                t11 = texels[r11, c] if r11 >= 0 else b
                tau = _filter2(ab00, ab10, ab01, ab11, t00, t10, t01, t11)
                if level_pass == 0:
                    out[c] = tau
                else:
                    out[c] = _mix_levels(f, out[c], tau)
            continue
        k0, k1, gamma = linear_axis(xx, d, wr, bits)
        w000, w100, w010, w110, w001, w101, w011, w111 = _weights3(ab00, ab10, ab01, ab11,
                                                                   gamma)
        r000 = texel_row(off, w, h, d, bs, bsy, bsz, i0, j0, k0)
        r100 = texel_row(off, w, h, d, bs, bsy, bsz, i1, j0, k0)
        r010 = texel_row(off, w, h, d, bs, bsy, bsz, i0, j1, k0)
        r110 = texel_row(off, w, h, d, bs, bsy, bsz, i1, j1, k0)
        r001 = texel_row(off, w, h, d, bs, bsy, bsz, i0, j0, k1)
        r101 = texel_row(off, w, h, d, bs, bsy, bsz, i1, j0, k1)
        r011 = texel_row(off, w, h, d, bs, bsy, bsz, i0, j1, k1)
        r111 = texel_row(off, w, h, d, bs, bsy, bsz, i1, j1, k1)
        for c in range(ncomp):
            b = fparams[FP_BORDER + c]
            acc = _filter3(w000, w100, w010, w110, w001, w101, w011, w111,
                           texels[r000, c] if r000 >= 0 else b,
                           texels[r100, c] if r100 >= 0 else b,
                           texels[r010, c] if r010 >= 0 else b,
                           texels[r110, c] if r110 >= 0 else b,
                           texels[r001, c] if r001 >= 0 else b,
                           texels[r101, c] if r101 >= 0 else b,
                           texels[r011, c] if r011 >= 0 else b,
                           texels[r111, c] if r111 >= 0 else b)
            if level_pass == 0:
                out[c] = acc
            else:
                out[c] = _mix_levels(f, out[c], acc)


#: :func:`sample` inlined into its caller at Numba IR level (``inline="always"``): no call
#: and no reference counting of the four arrays per lookup, at some compile time per caller.
sample_inline = numba.njit(fastmath=False, cache=False, nogil=True, error_model="numpy",
                           inline="always")(sample.py_func)


@_jit
def sample_1d(texels, levels, iparams, fparams, s, lod, out):
    """:func:`sample` for TEXTURE_1D: coordinate s."""
    sample(texels, levels, iparams, fparams, s, F0, F0, lod, out)


@_jit
def sample_2d(texels, levels, iparams, fparams, s, t, lod, out):
    """:func:`sample` for TEXTURE_2D and TEXTURE_RECTANGLE_NV: coordinates s, t."""
    sample(texels, levels, iparams, fparams, s, t, F0, lod, out)


@_jit
def sample_3d(texels, levels, iparams, fparams, s, t, r, lod, out):
    """:func:`sample` for TEXTURE_3D and TEXTURE_CUBE_MAP: coordinates s, t, r."""
    sample(texels, levels, iparams, fparams, s, t, r, lod, out)


@_jit
def sample_many(texels, levels, iparams, fparams, coords, lods, out):
    """Loop :func:`sample` over lanes: coords float32 (N, 3), lods float32 (N,), out (N, C)."""
    n = coords.shape[0]
    tmp = np.empty(4, dtype=np.float32)
    ncomp = iparams[IP_NCOMP]
    for lane in range(n):
        sample(texels, levels, iparams, fparams, coords[lane, 0], coords[lane, 1],
               coords[lane, 2], lods[lane], tmp)
        for c in range(ncomp):
            out[lane, c] = tmp[c]


__all__ = ["sample", "sample_inline", "sample_1d", "sample_2d", "sample_3d", "sample_many",
           "cube_face",
           "texel_coord", "nearest_index", "linear_axis", "texel_row", "quantize_weight"]

__getattr__ = _deprecation.renamed(__name__,
                                  {"quantise_weight": "gpuemu.texture.kernels:quantize_weight"})
