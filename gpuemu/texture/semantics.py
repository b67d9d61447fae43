"""The texture sampler's rules, each defined once (GL 1.4 sections 3.8.7-3.8.9, 3.8.14).

Three samplers read these definitions and give the same bits:

* :mod:`gpuemu.texture.sampling`, the NumPy reference: the element functions on arrays of
  lanes, with the state (wrap, filter) of the texture as Python values;
* :mod:`gpuemu.texture.kernels`, the per-lane Numba sampler that compiled fragment kernels
  call: the same element functions compiled for scalars, the rows of the tables read at run
  time from constant arrays indexed by the packed state's codes;
* :mod:`gpuemu.texture.codegen`, the lookup printed for one static sampler state (fused
  engine): calls of the same element functions with the row's values as constants, so that
  Numba leaves out what the state does not use.

The element functions (:func:`gpuemu._elementwise.element`) use only float32 ``+ - * /``,
comparisons, ``np.floor`` / ``np.ceil`` and the two-binding primitives of
:mod:`gpuemu._elementwise` (``select``, ``minimum``, ``maximum``, ``to_f32``, ``to_i64``),
plus ``if`` on flags that are Python values in the NumPy sampler and constants or run-time
scalars in the compiled ones (never on per-lane values).

Tables
------
:data:`WRAPS`, one :class:`Wrap` per WRAP_* code: whether the coordinate is reduced to its
fractional part (``fold``), mirrored on odd periods (``mirror``), the range u is clamped to
(``lo`` .. ``n + hi``, or none), and whether LINEAR's two indices are taken modulo the size
(``index_mod``). :func:`wrap_coord` applies a row.

:data:`FILTERS`, one :class:`Filter` per FILTER_* code: LINEAR or NEAREST within a level and
the mipmap rule (none, the nearest level, or a blend of the two nearest); the level rules are
:func:`nearest_level` and :func:`linear_levels`, the filters :func:`nearest_index`,
:func:`linear_axis`, the weight products :func:`weights2` / :func:`weights3` and the
weighted sums :func:`filter1` / :func:`filter2` / :func:`filter3`, :func:`mix_levels`.

Texel fetch with border: :func:`texel_row` is the row of texel (i, j, k) in the packed texel
array, or -1 where 3.8.8 reads the border color instead; every sampler reads
``texels[row, c] if row >= 0 else border[c]``. Depth comparison (ARB_shadow):
:func:`compare_reference`, :func:`compare_sign`, :func:`compare_texel`.

Adding a wrap mode: its code in :mod:`gpuemu.texture.packed` (and ``WRAP_CODES``) and one
:data:`WRAPS` row; a filter: its code and one :data:`FILTERS` row (a new mipmap rule also
needs its element function and its branch in the three samplers' level selection).
``tests/gpuemu/texture/test_semantics.py`` checks that all three samplers follow every row.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba.extending import register_jitable

from .._elementwise import element, maximum, minimum, select, to_f32, to_i64
from ..runtime.quantizers import quantize_weight as _quantize_weight
from .packed import (
    COMPARE_GEQUAL, FILTER_LINEAR, FILTER_LINEAR_MIPMAP_LINEAR, FILTER_LINEAR_MIPMAP_NEAREST,
    FILTER_NEAREST, FILTER_NEAREST_MIPMAP_LINEAR, FILTER_NEAREST_MIPMAP_NEAREST, WRAP_CLAMP,
    WRAP_CLAMP_TO_BORDER, WRAP_CLAMP_TO_EDGE, WRAP_MIRRORED_REPEAT, WRAP_REPEAT,
)

__all__ = ["cube_face", "Wrap", "WRAPS", "Filter", "FILTERS", "MIP_NONE", "MIP_NEAREST", "MIP_LINEAR",
           "WRAP_FOLD", "WRAP_MIRROR", "WRAP_CLAMPS", "WRAP_LO", "WRAP_HI", "WRAP_INDEX_MOD",
           "FILTER_IS_LINEAR", "FILTER_MIPMAP", "ENV",
           "wrap_coord", "nearest_index", "quantize_weight", "linear_axis", "texel_row",
           "texel_offset", "weights2", "weights3", "filter1", "filter2", "filter3",
           "mix_levels", "clamp_lambda", "nearest_level", "linear_levels",
           "compare_reference", "compare_sign", "compare_texel"]

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F2 = np.float32(2.0)
FHALF = np.float32(0.5)
_FM1 = np.float32(-1.0)
_FLT_MAX = np.float32(np.finfo(np.float32).max)


# ------------------------------------------------------------------ wrap modes (3.8.7)
@dataclass(frozen=True)
class Wrap:
    """A texture wrap mode: u = clamp(2^n * fold(s)) per the row's flags."""

    name: str
    fold: bool          # s reduced to its fractional part (infinite s taken as 0)
    mirror: bool        # ... and mirrored on odd periods (1 - frac)
    clamp: bool         # u clamped to [lo, n + hi]
    lo: np.float32
    hi: np.float32
    index_mod: bool     # LINEAR's i0, i1 taken modulo n


#: Section 3.8.7 and ARB_texture_border_clamp / ARB_texture_mirrored_repeat.
WRAPS = {
    WRAP_REPEAT: Wrap("REPEAT", True, False, False, F0, F0, True),
    WRAP_CLAMP: Wrap("CLAMP", False, False, True, F0, F0, False),
    WRAP_CLAMP_TO_EDGE: Wrap("CLAMP_TO_EDGE", False, False, True, FHALF, -FHALF, False),
    WRAP_CLAMP_TO_BORDER: Wrap("CLAMP_TO_BORDER", False, False, True, -FHALF, FHALF, False),
    WRAP_MIRRORED_REPEAT: Wrap("MIRRORED_REPEAT", True, True, True, FHALF, -FHALF, False),
}


def _column(table: dict, field: str, dtype) -> np.ndarray:
    out = np.zeros(max(table) + 1, dtype)
    for code, row in table.items():
        out[code] = getattr(row, field)
    out.setflags(write=False)
    return out


#: The :data:`WRAPS` columns indexed by WRAP_* code (the compiled sampler's run-time rows).
WRAP_FOLD = _column(WRAPS, "fold", np.bool_)
WRAP_MIRROR = _column(WRAPS, "mirror", np.bool_)
WRAP_CLAMPS = _column(WRAPS, "clamp", np.bool_)
WRAP_LO = _column(WRAPS, "lo", np.float32)
WRAP_HI = _column(WRAPS, "hi", np.float32)
WRAP_INDEX_MOD = _column(WRAPS, "index_mod", np.bool_)


@element
def wrap_coord(s, nf, fold, mirror, clamp, lo, hi, rect):
    """A coordinate wrapped and scaled to texel space, u = 2^n s (3.8.7), float32.

    ``nf`` is the image size along the axis as float32; ``fold`` .. ``hi`` a :class:`Wrap`
    row; ``rect``: a rectangle texture, whose s is already in texels. NaN coordinates are
    taken as 0, infinite ones as 0 where the row folds."""
    s = select(s != s, F0, s)
    u = s
    if not rect:
        if fold:
            s = select(abs(s) <= _FLT_MAX, s, F0)
            fl = np.floor(s)
            f = s - fl
            if mirror:
                odd = fl - F2 * np.floor(fl * FHALF)
                f = select(odd != F0, F1 - f, f)
            s = f
        u = s * nf
    if clamp:
        u = minimum(maximum(u, lo), nf + hi)
    return u


# ------------------------------------------------------------------ cube maps (3.8.6)
@element
def cube_face(rx, ry, rz):
    """Table 3.20: (face 0..5, s, t) of the direction (rx, ry, rz). The major axis is the
    largest magnitude, ties going to x, then y; a zero component's sign counts as positive
    (``>= 0``: -0.0 selects the positive face). Face: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z;
    (sc, tc) per face as the table gives them; s = (sc / |ma| + 1) / 2, t likewise (a zero
    direction gives NaN, IEEE). On arrays the face comes back as int64."""
    ax = abs(rx)
    ay = abs(ry)
    az = abs(rz)
    is_x = (ax >= ay) & (ax >= az)
    is_y = select(is_x, False, ay >= az)
    px = rx >= F0
    py = ry >= F0
    pz = rz >= F0
    face = select(is_x, select(px, 0, 1), select(is_y, select(py, 2, 3), select(pz, 4, 5)))
    sc = select(is_x, select(px, -rz, rz), select(is_y, rx, select(pz, rx, -rx)))
    tc = select(is_x, -ry, select(is_y, select(py, rz, -rz), -ry))
    ma = select(is_x, ax, select(is_y, ay, az))
    s = (sc / ma + F1) * FHALF
    t = (tc / ma + F1) * FHALF
    return to_i64(face), s, t


# ------------------------------------------------------------------ filters (3.8.8, 3.8.9)
MIP_NONE = 0        # one level (the base)
MIP_NEAREST = 1     # the nearest level
MIP_LINEAR = 2      # a blend of the two nearest levels


@dataclass(frozen=True)
class Filter:
    """A minification / magnification filter: within a level, and between levels."""

    name: str
    linear: bool        # LINEAR (else NEAREST) within a level
    mipmap: int         # MIP_* rule


FILTERS = {
    FILTER_NEAREST: Filter("NEAREST", False, MIP_NONE),
    FILTER_LINEAR: Filter("LINEAR", True, MIP_NONE),
    FILTER_NEAREST_MIPMAP_NEAREST: Filter("NEAREST_MIPMAP_NEAREST", False, MIP_NEAREST),
    FILTER_LINEAR_MIPMAP_NEAREST: Filter("LINEAR_MIPMAP_NEAREST", True, MIP_NEAREST),
    FILTER_NEAREST_MIPMAP_LINEAR: Filter("NEAREST_MIPMAP_LINEAR", False, MIP_LINEAR),
    FILTER_LINEAR_MIPMAP_LINEAR: Filter("LINEAR_MIPMAP_LINEAR", True, MIP_LINEAR),
}

#: The :data:`FILTERS` columns indexed by FILTER_* code.
FILTER_IS_LINEAR = _column(FILTERS, "linear", np.bool_)
FILTER_MIPMAP = _column(FILTERS, "mipmap", np.int64)

#: Filter weights rounded to ``bits`` fraction bits (FAITHFULNESS 81): the one definition of
#: :mod:`gpuemu.runtime.quantizers`, also an element function here.
quantize_weight = register_jitable(_quantize_weight)


@element
def nearest_index(u, n):
    """Equation 3.19: floor(u), and n - 1 where u = n (s = 1)."""
    return select(u == to_f32(n), n - 1, to_i64(np.floor(u)))


@element
def linear_axis(u, n, index_mod, bits):
    """LINEAR along one axis: (i0, i1, alpha) with i0 = floor(u - 1/2), i1 = i0 + 1 (both
    modulo n where the wrap row says so), alpha = frac(u - 1/2) rounded to ``bits``."""
    a0 = u - FHALF
    fi = np.floor(a0)
    alpha = quantize_weight(a0 - fi, bits)
    i0 = to_i64(fi)
    if index_mod:
        i0 = i0 % n
        i1 = (i0 + 1) % n
    else:
        i1 = i0 + 1
    return i0, i1, alpha


@element
def weights2(alpha, beta):
    """Bilinear weights (ab00, ab10, ab01, ab11) of equation 3.22."""
    return ((F1 - alpha) * (F1 - beta), alpha * (F1 - beta), (F1 - alpha) * beta,
            alpha * beta)


@element
def weights3(ab00, ab10, ab01, ab11, gamma):
    """Trilinear weights w_ijk, i fastest, of equation 3.23, from the bilinear ones."""
    g1 = F1 - gamma
    return (ab00 * g1, ab10 * g1, ab01 * g1, ab11 * g1,
            ab00 * gamma, ab10 * gamma, ab01 * gamma, ab11 * gamma)


@element
def filter1(alpha, t0, t1):
    """Equation 3.21: (1 - alpha) t0 + alpha t1."""
    return (F1 - alpha) * t0 + alpha * t1


@element
def filter2(ab00, ab10, ab01, ab11, t00, t10, t01, t11):
    """Equation 3.22: the weighted sum of four texels, in this order."""
    return ab00 * t00 + ab10 * t10 + ab01 * t01 + ab11 * t11


@element
def filter3(w000, w100, w010, w110, w001, w101, w011, w111,
            t000, t100, t010, t110, t001, t101, t011, t111):
    """Equation 3.23: the weighted sum of eight texels, in this order."""
    acc = w000 * t000
    acc = acc + w100 * t100
    acc = acc + w010 * t010
    acc = acc + w110 * t110
    acc = acc + w001 * t001
    acc = acc + w101 * t101
    acc = acc + w011 * t011
    return acc + w111 * t111


@element
def mix_levels(f, tau1, tau2):
    """Equation 3.24: (1 - f) tau1 + f tau2 (MIP_LINEAR)."""
    return (F1 - f) * tau1 + f * tau2


@element
def clamp_lambda(lam, lmin, lmax):
    """lambda clamped to [lodmin, lodmax]; NaN (no lambda, as for points) taken as 0."""
    lam = select(lam != lam, F0, lam)
    return minimum(maximum(lam, lmin), lmax)


@element
def nearest_level(lam, base, q):
    """MIP_NEAREST (3.8.8): the level d nearest lambda, in [base, q] (lam clamped)."""
    x = to_f32(base) + lam
    qf = to_f32(q)
    # the minimum only keeps the unused choice castable
    near = to_i64(np.ceil(minimum(x, qf + FHALF) + FHALF)) - 1
    return select(lam <= FHALF, base, select(x <= qf + FHALF, near, q))


@element
def linear_levels(lam, base, q, bits):
    """MIP_LINEAR (3.8.8): (d1, two, f): the first level, whether a second one (d1 + 1) is
    blended in with weight f (rounded to ``bits``); at or above q, the level q alone."""
    x = to_f32(base) + lam
    top = x >= to_f32(q)
    # the top lanes' values are not used: 0 keeps them finite (lambda may be +inf)
    lo = select(top, F0, lam)
    d1 = select(top, q, to_i64(np.floor(select(top, F0, x))))
    f = quantize_weight(lo - np.floor(lo), bits)
    return d1, x < to_f32(q), f


# ------------------------------------------------------------------ texel fetch (3.8.8)
@element
def texel_offset(off, w, h, bs, bsy, bsz, i, j, k):
    """Row of texel (i, j, k) of an image starting at row ``off`` (border included)."""
    return off + ((k + bsz) * (h + 2 * bsy) + (j + bsy)) * (w + 2 * bs) + (i + bs)


@element
def texel_row(off, w, h, d, bs, bsy, bsz, i, j, k):
    """:func:`texel_offset`, or -1 where 3.8.8 uses the border color instead (i < -bs,
    i >= w + bs, and likewise for j, k on the axes the image has)."""
    outside = ((i < -bs) | (i >= w + bs) | (j < -bsy) | (j >= h + bsy) | (k < -bsz)
               | (k >= d + bsz))
    return select(outside, to_i64(-1), texel_offset(off, w, h, bs, bsy, bsz, i, j, k))


# ------------------------------------------------------------------ depth comparison (3.8.14)
@element
def compare_reference(r):
    """R: the r coordinate clamped to [0, 1], NaN taken as 0."""
    return select(r > F0, minimum(r, F1), F0)


@element
def compare_sign(mode):
    """-1 for GEQUAL (R >= Dt is evaluated as -R <= -Dt, exact for these finite values),
    else 1."""
    return select(mode == COMPARE_GEQUAL, _FM1, F1)


@element
def compare_texel(sref, sgn, dt):
    """1.0 where sgn R <= sgn Dt, else 0.0 (``sref`` = sgn R)."""
    return select(sref <= sgn * dt, F1, F0)


#: Globals of printed lookups (:mod:`gpuemu.texture.codegen`).
ENV = {"F0": F0, "F1": F1, "F2": F2, "FHALF": FHALF, "np": np,
       "tx_wrap_coord": wrap_coord, "tx_nearest_index": nearest_index,
       "tx_linear_axis": linear_axis, "tx_weights2": weights2, "tx_weights3": weights3,
       "tx_filter1": filter1, "tx_filter2": filter2, "tx_filter3": filter3,
       "tx_clamp_lambda": clamp_lambda, "tx_texel_row": texel_row,
       "tx_texel_offset": texel_offset}
