"""Texture lookups specialised by their static sampler state, as inline lane code.

:func:`gpuemu.texture.kernels.sample` reads the target, filters, wraps and border from the
packed parameters at run time, per lookup, and is called (not inlined) by the kernels. A fused
draw knows each sampler's state when it builds its kernel, so :func:`lookup_lane` prints the
statements of one lookup for that state: no run-time dispatch on the filter or the wraps, the
texel fetches straight from the texel array, the results in locals instead of an ``out``
array. The statements call the element functions of :mod:`gpuemu.texture.semantics` (the
ones :func:`~gpuemu.texture.kernels.sample` and the NumPy sampler use) with the rows of its
``WRAPS`` / ``FILTERS`` tables printed as constants, which Numba folds: the same float32
operations in the same order, the same index arithmetic, the same border rule, so the results
are the same bits; ``tests/gpuemu/texture/test_codegen.py`` checks it against the generic
sampler for every wrap, filter, dimension and format, ``test_semantics.py`` that the printed
text follows every row.

What is specialised (:class:`SamplerKey`): dimensions (1D, 2D, 3D, rectangle), the number of
components, the wraps, the weight quantisation, the texel storage and the filter, where
lambda cannot change it (no mipmaps, and the same minification and magnification filter, or a
lambda known to be constant, as for dependent fetches). Cube maps, mipmapped filters,
bordered images and depth comparison (ARB_shadow) use the generic sampler
(:func:`sampler_key` returns None).

Texel storage: 8-bit unsigned formats hold exactly ``k / 255``; their texels are stored as
``uint8 k`` (a quarter of the float32 bytes, so a 64^3 RGBA table takes 1 MiB of cache instead
of 4) and decoded through the 256-entry table ``k -> float32(k / 255)``, which gives the
stored float32 value exactly.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from . import semantics as _sem
from .semantics import FHALF
from .packed import (
    COMPARE_NONE, FP_BORDER, FP_C, FP_MAX_LOD, FP_MIN_LOD, IP_BORDER, IP_COMPARE, IP_CUBE,
    IP_DIMS, IP_MAG_FILTER, IP_MIN_FILTER, IP_NCOMP, IP_RECT, IP_WEIGHT_BITS, IP_WRAP_R,
    IP_WRAP_S, IP_WRAP_T, N_IPARAMS,
)

__all__ = ["SamplerKey", "sampler_key", "lookup_lane", "texel_storage", "UNORM8_LUT"]

#: uint8 k -> float32(k / 255), the value an 8-bit unsigned texel holds.
UNORM8_LUT = (np.arange(256, dtype=np.float64) / 255.0).astype(np.float32)

_U8: dict = {}           # id(texels) -> (weak reference to texels, result)


def texel_storage(texels: np.ndarray) -> tuple[np.ndarray, str]:
    """The texels in their smallest exact storage: ``(uint8 k, "u8")`` when every value is
    exactly ``k / 255`` (8-bit unsigned formats), else ``(float32, "f32")``. Cached per texel
    array."""
    hit = _U8.get(id(texels))
    if hit is not None and hit[0]() is texels:
        return hit[1]
    res = (texels, "f32")
    if texels.size and np.all(texels >= 0) and np.all(texels <= 1):
        k = np.rint(texels.astype(np.float64) * 255.0)
        u8 = k.astype(np.uint8)
        if np.array_equal(UNORM8_LUT[u8].view(np.uint32), texels.view(np.uint32)):
            res = (np.ascontiguousarray(u8), "u8")
    key = id(texels)
    _U8[key] = (weakref.ref(texels, lambda _r, key=key, cache=_U8: cache.pop(key, None)), res)
    return res


@dataclass(frozen=True)
class SamplerKey:
    """The static state of one lookup (what changes the code of :func:`lookup_lane`)."""

    dims: int                 # 1, 2, 3
    rect: bool
    ncomp: int
    wraps: tuple              # WRAP_* codes of s, t, r
    weight_bits: int
    storage: str              # "u8" or "f32"
    linear: bool | None       # the filter when fixed; None: chosen per lookup from lambda
    mag_linear: bool
    min_linear: bool
    border_finite: bool = True


def sampler_key(pk, storage: str, lod_constant: bool) -> SamplerKey | None:
    """The :class:`SamplerKey` of a packed texture, or None where the generic sampler must
    serve it (cube maps, mipmapped minification, a border, unknown parameters).

    ``lod_constant``: lambda is always NaN (lambda = 0) for this lookup (dependent fetches,
    a configuration that passes no lambda), so the filter follows from the texture's
    parameters alone."""
    ip, fp = pk.iparams, pk.fparams
    if ip.shape[0] != N_IPARAMS or ip[IP_CUBE] or ip[IP_BORDER] or \
            ip[IP_COMPARE] != COMPARE_NONE:
        return None
    minf = _sem.FILTERS.get(int(ip[IP_MIN_FILTER]))
    magf = _sem.FILTERS.get(int(ip[IP_MAG_FILTER]))
    if minf is None or magf is None or minf.mipmap != _sem.MIP_NONE or \
            magf.mipmap != _sem.MIP_NONE:
        return None
    mag_linear, min_linear = magf.linear, minf.linear
    if mag_linear == min_linear:
        linear = mag_linear
    elif lod_constant:
        # sample(): lam = NaN -> 0, clamped to [lodmin, lodmax] in float32; lam <= c -> mag
        lam = _sem.clamp_lambda(np.float32(np.nan), fp[FP_MIN_LOD], fp[FP_MAX_LOD])
        linear = mag_linear if lam <= fp[FP_C] else min_linear
    else:
        linear = None
    ncomp = int(ip[IP_NCOMP])
    finite = bool(np.isfinite(fp[FP_BORDER:FP_BORDER + ncomp]).all())
    return SamplerKey(int(ip[IP_DIMS]), bool(ip[IP_RECT]), ncomp,
                      (int(ip[IP_WRAP_S]), int(ip[IP_WRAP_T]), int(ip[IP_WRAP_R])),
                      int(ip[IP_WEIGHT_BITS]), storage, linear, mag_linear, min_linear, finite)


def _inside(key: SamplerKey) -> bool:
    """Whether every texel a lookup reads lies inside the image, so the border rule of
    texel_row can be left out with the same bits.

    Per axis, REPEAT wraps both indices into [0, n); CLAMP_TO_EDGE and MIRRORED_REPEAT clamp
    u to [1/2, n - 1/2], so NEAREST picks [0, n) and LINEAR's i0 lies in [0, n) while i1 = n
    happens only at u = n - 1/2 exactly, where its weight alpha is +0: the term is +0 * the
    border value, and +0 * the texel at n - 1 gives the same sum when the texels are
    non-negative (uint8 storage: the sum is never -0) and the border finite (no 0 * inf).
    CLAMP and CLAMP_TO_BORDER reach the border with non-zero weights: kept."""
    def inner(row):
        # REPEAT-like index wrapping, or u clamped to [1/2, n - 1/2] (CLAMP_TO_EDGE, ...)
        return row.index_mod or (row.clamp and row.lo >= FHALF and row.hi <= -FHALF)
    if not all(inner(_sem.WRAPS[w]) for w in key.wraps[:key.dims]):
        return False
    if key.linear is False:
        return True
    return key.storage == "u8" and key.border_finite


def _texel_coord(S, L, P, axis, coord, n, wrap, rect):
    """The :data:`~gpuemu.texture.semantics.WRAPS` row of a static wrap, printed: a
    statement assigning ``{P}u{axis}`` (the row's flags as constants: Numba leaves out what
    the row does not do) and, in the setup ``S``, the row's clamp bounds."""
    row = _sem.WRAPS[wrap]
    lo, hi = f"{P}wlo{axis}", f"{P}whi{axis}"
    S += [f"{lo} = np.float32({float(row.lo)!r})", f"{hi} = np.float32({float(row.hi)!r})"]
    L.append(f"{P}u{axis} = tx_wrap_coord({coord}, {n}f, {row.fold}, {row.mirror}, "
             f"{row.clamp}, {lo}, {hi}, {bool(rect)})")


def _nearest(L, P, axis, n):
    L.append(f"{P}i{axis} = tx_nearest_index({P}u{axis}, {n})")


def _linear(L, P, axis, n, wrap, bits, inside=False):
    L.append(f"{P}i{axis}0, {P}i{axis}1, {P}al{axis} = tx_linear_axis({P}u{axis}, {n}, "
             f"{_sem.WRAPS[wrap].index_mod}, {int(bits)})")
    if inside and not _sem.WRAPS[wrap].index_mod:
        # i1 = n only where its weight is +0 (see _inside): read texel n - 1 instead
        L.append(f"{P}i{axis}1 = min({P}i{axis}1, {n} - 1)")


def lookup_lane(key: SamplerKey, P: str, s: str, t: str, r: str, lod: str | None,
                outs: list[str]) -> tuple[list, list, list]:
    """Statements of one lookup with static state ``key``.

    Parameters
    ----------
    key : SamplerKey
    P : str
        Prefix of every name the statements use.
    s, t, r : str
        Expressions of the float32 coordinates (after division by q).
    lod : str or None
        Expression of the float32 lambda (NaN = none); only read when ``key.linear`` is
        None.
    outs : list of str
        Locals that receive the ``key.ncomp`` components.

    Returns
    -------
    setup, body : list of str
        Statements before the lane loop (image size, border values, decode table) and of the
        lookup.
    args : list of str
        Data arguments: ``{P}tx`` (texels, uint8 or float32 (T, C)), ``{P}lv`` (levels),
        ``{P}fp`` (fparams).
    """
    setup = [f"{P}off = {P}lv[0, 0]", f"{P}w = {P}lv[0, 1]", f"{P}h = {P}lv[0, 2]",
             f"{P}d = {P}lv[0, 3]", f"{P}wf = np.float32({P}w)", f"{P}hf = np.float32({P}h)",
             f"{P}df = np.float32({P}d)"]
    setup += [f"{P}bc{c} = {P}fp[{FP_BORDER + c}]" for c in range(key.ncomp)]
    L: list = []
    dims, rect = key.dims, key.rect
    ws, wt, wr = key.wraps
    sizes = (f"{P}w", f"{P}h", f"{P}d")
    _texel_coord(setup, L, P, 0, s, sizes[0], ws, rect)
    if dims >= 2:
        _texel_coord(setup, L, P, 1, t, sizes[1], wt, rect)
    if dims == 3:
        _texel_coord(setup, L, P, 2, r, sizes[2], wr, False)

    inside = _inside(key)

    def fetch(idx):
        """Row of texel (i, j, k) (kernels.texel_row, border 0) and its components."""
        i, j, k = idx
        if inside:
            row = f"{P}row{len(rows)}"
            rows.append(row)
            # a non-negative row: an unsigned index needs no wraparound test
            out = [f"{row} = np.uint64(tx_texel_offset({P}off, {P}w, {P}h, 0, 0, 0, {i}, {j}, "
                   f"{k}))"]
            vals = []
            for c in range(key.ncomp):
                stored = f"{P}tx[{row}, {c}]"
                vals.append(f"TEX_UNORM8[{stored}]" if key.storage == "u8" else stored)
            return out, vals
        row = f"{P}row{len(rows)}"
        rows.append(row)
        out = [f"{row} = tx_texel_row({P}off, {P}w, {P}h, {P}d, 0, 0, 0, {i}, {j}, {k})"]
        vals = []
        for c in range(key.ncomp):
            stored = f"{P}tx[{row}, {c}]"
            if key.storage == "u8":
                stored = f"TEX_UNORM8[{stored}]"
            vals.append(f"({stored} if {row} >= 0 else {P}bc{c})")
        return out, vals

    def filtered(linear: bool) -> list:
        rows.clear()
        B: list = []
        if not linear:
            _nearest(B, P, 0, sizes[0])
            if dims >= 2:
                _nearest(B, P, 1, sizes[1])
            else:
                B.append(f"{P}i1 = np.int64(0)")
            if dims == 3:
                _nearest(B, P, 2, sizes[2])
            else:
                B.append(f"{P}i2 = np.int64(0)")
            st, vals = fetch((f"{P}i0", f"{P}i1", f"{P}i2"))
            B += st
            B += [f"{outs[c]} = {vals[c]}" for c in range(key.ncomp)]
            return B
        _linear(B, P, 0, sizes[0], ws, key.weight_bits, inside)
        if dims == 1:
            s0, v0 = fetch((f"{P}i00", "0", "0"))
            s1, v1 = fetch((f"{P}i01", "0", "0"))
            B += s0 + s1
            B += [f"{outs[c]} = tx_filter1({P}al0, {v0[c]}, {v1[c]})" for c in range(key.ncomp)]
            return B
        _linear(B, P, 1, sizes[1], wt, key.weight_bits, inside)
        B.append(f"{P}ab00, {P}ab10, {P}ab01, {P}ab11 = tx_weights2({P}al0, {P}al1)")
        if dims == 2:
            corners = [("0", "0"), ("1", "0"), ("0", "1"), ("1", "1")]
            fetched = []
            for a, b in corners:
                st, vals = fetch((f"{P}i0{a}", f"{P}i1{b}", "0"))
                B += st
                fetched.append(vals)
            for c in range(key.ncomp):
                B.append(f"{outs[c]} = tx_filter2({P}ab00, {P}ab10, {P}ab01, {P}ab11, "
                         + ", ".join(v[c] for v in fetched) + ")")
            return B
        _linear(B, P, 2, sizes[2], wr, key.weight_bits, inside)
        corners = [("0", "0", "0"), ("1", "0", "0"), ("0", "1", "0"), ("1", "1", "0"),
                   ("0", "0", "1"), ("1", "0", "1"), ("0", "1", "1"), ("1", "1", "1")]
        wts = [f"{P}w{n}" for n in range(8)]
        B.append(", ".join(wts) + f" = tx_weights3({P}ab00, {P}ab10, {P}ab01, {P}ab11, "
                 f"{P}al2)")
        fetched = []
        for a, b, cc in corners:
            st, vals = fetch((f"{P}i0{a}", f"{P}i1{b}", f"{P}i2{cc}"))
            B += st
            fetched.append(vals)
        for c in range(key.ncomp):
            B.append(f"{outs[c]} = tx_filter3(" + ", ".join(wts) + ", "
                     + ", ".join(v[c] for v in fetched) + ")")
        return B

    rows: list = []
    if key.linear is not None:
        L += filtered(key.linear)
    else:
        setup += [f"{P}lc = {P}fp[{FP_C}]", f"{P}lmin = {P}fp[{FP_MIN_LOD}]",
                  f"{P}lmax = {P}fp[{FP_MAX_LOD}]"]
        L += [f"{P}lam = tx_clamp_lambda({lod}, {P}lmin, {P}lmax)", f"if {P}lam <= {P}lc:"]
        L += ["    " + x for x in filtered(key.mag_linear)]
        L.append("else:")
        L += ["    " + x for x in filtered(key.min_linear)]
    # ({n}f above is the float32 size local {P}wf / {P}hf / {P}df: nf = np.float32(n))
    return setup, L, [f"{P}tx", f"{P}lv", f"{P}fp"]


#: Globals the statements of :func:`lookup_lane` use: the element functions and row
#: constants of :mod:`gpuemu.texture.semantics` and the 8-bit decode table.
ENV = {**_sem.ENV, "TEX_UNORM8": UNORM8_LUT, "math": math}
