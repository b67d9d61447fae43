"""Lookups printed for a static sampler state (gpuemu.texture.codegen) give the generic
sampler's bits (kernels.sample) for every dimension, filter, wrap, weight quantization and
texel storage, on random and edge coordinates and lambdas."""

import numba
import numpy as np
import pytest

from gpuemu import gl
from gpuemu.pipeline.lanes import indent
from gpuemu.texture import Texture, codegen, kernels

from .test_kernels import RECT_WRAPS, WRAPS, lanes, numba_sample, same_bits

UB = gl.UNSIGNED_BYTE


def build(target, rng, fmt=gl.RGBA8, size=None):
    t = Texture(target)
    dims = {gl.TEXTURE_1D: 1, gl.TEXTURE_3D: 3}.get(target, 2)
    size = size or ([5, 3] if target == gl.TEXTURE_RECTANGLE_NV else [8, 4, 2][:dims])
    full = list(size) + [1] * (3 - dims)
    data = rng.integers(0, 256, size=full[0] * full[1] * full[2] * 4, dtype=np.uint8)
    if dims == 1:
        t.tex_image_1d(target, 0, fmt, full[0], 0, gl.RGBA, UB, data)
    elif dims == 2:
        t.tex_image_2d(target, 0, fmt, full[0], full[1], 0, gl.RGBA, UB, data)
    else:
        t.tex_image_3d(target, 0, fmt, full[0], full[1], full[2], 0, gl.RGBA, UB, data)
    t.tex_parameter(gl.TEXTURE_BORDER_VALUES_NV, rng.uniform(-1, 1, 4))
    return t


class Printed:
    """Many lookups of ``codegen.lookup_lane``, one branch per key, compiled as one kernel
    (one compilation for the whole test instead of one per sampler state)."""

    def __init__(self):
        self.cases = []

    def add(self, t, coords, lods, lod_constant=False):
        pk = t.packed()
        texels, storage = codegen.texel_storage(pk.texels)
        key = codegen.sampler_key(pk, storage, lod_constant)
        assert key is not None
        if lod_constant:
            lods = np.full_like(lods, np.nan)
        want = numba_sample(t, coords, lods)
        self.cases.append((key, pk, texels, coords, lods, want))
        return key

    def check(self):
        src = ["def kern(which, coords, lods, out, txu, txf, lv, fp):"]
        for n, (key, *_rest) in enumerate(self.cases):
            outs = [f"o{c}" for c in range(key.ncomp)]
            setup, body, args = codegen.lookup_lane(key, "k_", "cs", "ct", "cr", "lod", outs)
            tx = "txu" if key.storage == "u8" else "txf"
            src.append(f"    {'if' if n == 0 else 'elif'} which == {n}:")
            src += indent([f"k_tx = {tx}", "k_lv = lv", "k_fp = fp"] + setup, 2)
            src += ["        for i in range(coords.shape[0]):"]
            src += indent(["cs = coords[i, 0]", "ct = coords[i, 1]", "cr = coords[i, 2]",
                           "lod = lods[i]"] + body + [f"out[i, {c}] = o{c}" for c in
                                                      range(key.ncomp)], 3)
        ns = dict(codegen.ENV)
        exec(compile("\n".join(src) + "\n", "<codegen test>", "exec"), ns)
        kern = numba.njit(fastmath=False, error_model="numpy")(ns["kern"])
        none_u8, none_f32 = np.zeros((1, 4), np.uint8), np.zeros((1, 4), np.float32)
        for n, (key, pk, texels, coords, lods, want) in enumerate(self.cases):
            out = np.zeros((coords.shape[0], key.ncomp), np.float32)
            u8 = texels if key.storage == "u8" else none_u8[:, :key.ncomp].copy()
            f32 = texels if key.storage == "f32" else none_f32[:, :key.ncomp].copy()
            kern(n, coords, lods, out, np.ascontiguousarray(u8), np.ascontiguousarray(f32),
                 pk.levels, pk.fparams)
            assert same_bits(want, out), key


TARGETS = [gl.TEXTURE_1D, gl.TEXTURE_2D, gl.TEXTURE_3D, gl.TEXTURE_RECTANGLE_NV]


_FILTERS = ((gl.LINEAR, gl.LINEAR), (gl.NEAREST, gl.NEAREST), (gl.NEAREST, gl.LINEAR))


def _printed_target(target, every_filter: bool):
    """Printed lookups of one target: every wrap on every axis (rotated); each wrap with every
    filter choice (``every_filter``) or with one, in turn (every choice still met)."""
    printed = Printed()
    keys = set()
    rng = np.random.default_rng(target)
    t = build(target, rng)
    coords, lods = lanes(t, rng, n=400)
    wraps = RECT_WRAPS if t.rect else WRAPS
    for k, wrap in enumerate(wraps):
        for axis, pname in enumerate((gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T,
                                      gl.TEXTURE_WRAP_R)):
            t.tex_parameter(pname, wraps[(k + axis) % len(wraps)])
        filters = _FILTERS if every_filter else (_FILTERS[k % len(_FILTERS)],)
        for minf, magf in filters:
            t.tex_parameter(gl.TEXTURE_MIN_FILTER, minf)
            t.tex_parameter(gl.TEXTURE_MAG_FILTER, magf)
            t.weight_bits = 8 if (k + minf) % 2 else None
            keys.add(printed.add(t, coords, lods))
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.LINEAR)
    t.tex_parameter(gl.TEXTURE_MAG_FILTER, gl.NEAREST)
    keys.add(printed.add(t, coords, lods, lod_constant=True))
    printed.check()
    return keys


# one kernel per target (the kernel of every branch at once compiles for many minutes)
@pytest.mark.parametrize("target", TARGETS, ids=[gl.name(t) for t in TARGETS])
def test_printed_lookup_is_the_generic_sampler(target):
    keys = _printed_target(target, every_filter=False)
    # every filter choice was exercised (LINEAR, NEAREST, and chosen per lookup)
    assert {k.linear for k in keys} == {True, False, None}
    assert {k.storage for k in keys} == {"u8"}
    assert {k.dims for k in keys} == {1 if target == gl.TEXTURE_1D else
                                      3 if target == gl.TEXTURE_3D else 2}
    assert {k.rect for k in keys} == {target == gl.TEXTURE_RECTANGLE_NV}


@pytest.mark.slow
@pytest.mark.parametrize("target", TARGETS, ids=[gl.name(t) for t in TARGETS])
def test_printed_lookup_is_the_generic_sampler_every_wrap_and_filter(target):
    keys = _printed_target(target, every_filter=True)
    assert {k.linear for k in keys} == {True, False, None}


def test_printed_lookup_of_signed_and_float_storage():
    printed = Printed()
    keys = set()
    rng = np.random.default_rng(3)
    for fmt, typ in ((gl.SIGNED_RGBA8_NV, gl.UNSIGNED_BYTE), (gl.RGBA_FLOAT32_ATI, gl.FLOAT)):
        t = Texture(gl.TEXTURE_3D)
        if typ == gl.FLOAT:
            data = rng.uniform(-2, 2, 4 * 4 * 4 * 4).astype(np.float32)
        else:
            data = rng.integers(0, 256, 4 * 4 * 4 * 4, dtype=np.uint8)
        t.tex_image_3d(gl.TEXTURE_3D, 0, fmt, 4, 4, 4, 0, gl.RGBA, typ, data)
        t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.LINEAR)
        coords, lods = lanes(t, rng, n=300)
        key = printed.add(t, coords, lods)
        assert key.storage == "f32"
        keys.add(key)
    printed.check()
    assert {k.dims for k in keys} == {3}


def test_uint8_storage_holds_the_stored_values():
    rng = np.random.default_rng(4)
    t = build(gl.TEXTURE_2D, rng, gl.RGB8)
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.NEAREST)     # one level: complete
    pk = t.packed()
    u8, storage = codegen.texel_storage(pk.texels)
    assert storage == "u8" and u8.dtype == np.uint8 and u8.nbytes * 4 == pk.texels.nbytes
    np.testing.assert_array_equal(codegen.UNORM8_LUT[u8].view(np.uint32),
                                  pk.texels.view(np.uint32))
    assert codegen.texel_storage(pk.texels)[0] is u8          # cached per texel array


def test_generic_sampler_keeps_what_is_not_specialised():
    rng = np.random.default_rng(5)
    t = build(gl.TEXTURE_2D, rng, size=[4, 4])
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR)
    t.tex_image_2d(gl.TEXTURE_2D, 1, gl.RGBA8, 2, 2, 0, gl.RGBA, UB, np.zeros(16, np.uint8))
    t.tex_image_2d(gl.TEXTURE_2D, 2, gl.RGBA8, 1, 1, 0, gl.RGBA, UB, np.zeros(4, np.uint8))
    assert t.is_complete()
    assert codegen.sampler_key(t.packed(), "u8", False) is None      # mipmapped
    assert kernels.sample is not None
