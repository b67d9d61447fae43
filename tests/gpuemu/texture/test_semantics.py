"""The sampler rules of :mod:`gpuemu.texture.semantics` are the one definition: the NumPy
sampler and the printed per-state lookup take every wrap and filter row from the tables, and
the compiled generic sampler's run-time columns are the tables' rows.

Each test replaces one row by another row's content and checks that the NumPy sampler then
gives the other row's result and that the printed lookup is the other row's text; a private
copy of a row in either path would keep the old result and fail. (The values themselves are
checked against independent references in test_sampling.py, and the three samplers against
each other in test_kernels.py and test_codegen.py.)
"""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.texture import Texture, codegen, sampling
from gpuemu.texture import semantics as sem
from gpuemu.texture.packed import FILTER_CODES, WRAP_CODES

from .test_kernels import lanes

UB = gl.UNSIGNED_BYTE
GL_WRAP = {code: name for name, code in WRAP_CODES.items()}
GL_FILTER = {code: name for name, code in FILTER_CODES.items()}


def _texture(dims, wrap, minf=gl.LINEAR, magf=gl.LINEAR, mip=False, seed=0):
    rng = np.random.default_rng(seed)
    target = {1: gl.TEXTURE_1D, 2: gl.TEXTURE_2D, 3: gl.TEXTURE_3D}[dims]
    t = Texture(target)
    size = [8, 4, 2][:dims]
    for lv in range(max(size).bit_length() if mip else 1):
        full = list(size) + [1] * (3 - dims)
        data = rng.integers(0, 256, size=full[0] * full[1] * full[2] * 4, dtype=np.uint8)
        if dims == 1:
            t.tex_image_1d(target, lv, gl.RGBA8, full[0], 0, gl.RGBA, UB, data)
        elif dims == 2:
            t.tex_image_2d(target, lv, gl.RGBA8, full[0], full[1], 0, gl.RGBA, UB, data)
        else:
            t.tex_image_3d(target, lv, gl.RGBA8, full[0], full[1], full[2], 0, gl.RGBA, UB,
                           data)
        size = [max(n // 2, 1) for n in size]
    for pname in (gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R):
        t.tex_parameter(pname, wrap)
    t.tex_parameter(gl.TEXTURE_MIN_FILTER, minf)
    t.tex_parameter(gl.TEXTURE_MAG_FILTER, magf)
    t.tex_parameter(gl.TEXTURE_BORDER_VALUES_NV, np.array([0.25, -0.5, 0.75, 1.0]))
    return t


def _numpy(t, seed=1):
    coords, lods = lanes(t, np.random.default_rng(seed))
    return sampling.sample(t.packed(), coords, lods)


def _printed(t, lod_constant=False):
    pk = t.packed()
    _, storage = codegen.texel_storage(pk.texels)
    key = codegen.sampler_key(pk, storage, lod_constant)
    assert key is not None
    setup, body, _ = codegen.lookup_lane(key, "k_", "cs", "ct", "cr", "lod",
                                         [f"o{c}" for c in range(key.ncomp)])
    return "\n".join(setup + body)


def test_compiled_columns_are_the_rows():
    assert set(sem.WRAPS) == set(WRAP_CODES.values())
    assert set(sem.FILTERS) == set(FILTER_CODES.values())
    for code, row in sem.WRAPS.items():
        assert (sem.WRAP_FOLD[code], sem.WRAP_MIRROR[code], sem.WRAP_CLAMPS[code],
                sem.WRAP_LO[code], sem.WRAP_HI[code], sem.WRAP_INDEX_MOD[code]) == \
            (row.fold, row.mirror, row.clamp, row.lo, row.hi, row.index_mod)
    for code, row in sem.FILTERS.items():
        assert (sem.FILTER_IS_LINEAR[code], sem.FILTER_MIPMAP[code]) == (row.linear, row.mipmap)


def test_wrap_rows_are_the_spec():
    # Section 3.8.7 and the extensions, written out: (fold, mirror, clamp range, index mod)
    want = {gl.REPEAT: (True, False, None, True), gl.CLAMP: (False, False, (0, 0), False),
            gl.CLAMP_TO_EDGE: (False, False, (0.5, -0.5), False),
            gl.CLAMP_TO_BORDER: (False, False, (-0.5, 0.5), False),
            gl.MIRRORED_REPEAT: (True, True, (0.5, -0.5), False)}
    for name, (fold, mirror, rng, mod) in want.items():
        row = sem.WRAPS[WRAP_CODES[name]]
        assert (row.fold, row.mirror, row.index_mod) == (fold, mirror, mod)
        assert row.clamp == (rng is not None)
        if rng is not None:
            assert (float(row.lo), float(row.hi)) == rng


@pytest.mark.parametrize("dims", [1, 2, 3])
@pytest.mark.parametrize("wrap", sorted(sem.WRAPS), ids=lambda c: gl.name(GL_WRAP[c]))
def test_every_wrap_row_is_read_by_both_paths(monkeypatch, dims, wrap):
    other = sem.WRAPS[(wrap + 1) % len(sem.WRAPS)]
    other_code = (wrap + 1) % len(sem.WRAPS)
    t = _texture(dims, GL_WRAP[wrap])
    t_other = _texture(dims, GL_WRAP[other_code])
    mine, theirs = _numpy(t), _numpy(t_other)
    assert mine.tobytes() != theirs.tobytes()
    assert _printed(t) != _printed(t_other)
    monkeypatch.setitem(sem.WRAPS, wrap, other)
    assert _numpy(t).tobytes() == theirs.tobytes()
    assert _printed(t) == _printed(t_other)


@pytest.mark.parametrize("pair", [(gl.LINEAR, gl.NEAREST), (gl.NEAREST, gl.LINEAR)],
                         ids=["LINEAR", "NEAREST"])
def test_every_level_filter_row_is_read_by_both_paths(monkeypatch, pair):
    f, other = pair
    t = _texture(2, gl.CLAMP_TO_EDGE, f, f)
    t_other = _texture(2, gl.CLAMP_TO_EDGE, other, other)
    theirs = _numpy(t_other)
    assert _numpy(t).tobytes() != theirs.tobytes()
    monkeypatch.setitem(sem.FILTERS, FILTER_CODES[f], sem.FILTERS[FILTER_CODES[other]])
    assert _numpy(t).tobytes() == theirs.tobytes()
    assert _printed(t) == _printed(t_other)


MIPMAPPED = [gl.NEAREST_MIPMAP_NEAREST, gl.LINEAR_MIPMAP_NEAREST, gl.NEAREST_MIPMAP_LINEAR,
             gl.LINEAR_MIPMAP_LINEAR]


@pytest.mark.parametrize("f", MIPMAPPED, ids=gl.name)
def test_every_mipmap_filter_row_is_read_by_the_numpy_sampler(monkeypatch, f):
    other = MIPMAPPED[(MIPMAPPED.index(f) + 1) % 4]
    # magnification NEAREST: the switch-over point c is 0 for both (with LINEAR it depends
    # on the minification filter, 3.8.9)
    t = _texture(2, gl.REPEAT, f, gl.NEAREST, mip=True)
    t_other = _texture(2, gl.REPEAT, other, gl.NEAREST, mip=True)
    theirs = _numpy(t_other)
    assert _numpy(t).tobytes() != theirs.tobytes()
    monkeypatch.setitem(sem.FILTERS, FILTER_CODES[f], sem.FILTERS[FILTER_CODES[other]])
    assert _numpy(t).tobytes() == theirs.tobytes()
    # a mipmapped minification is served by the generic sampler, not printed
    pk = t.packed()
    assert codegen.sampler_key(pk, codegen.texel_storage(pk.texels)[1], False) is None


def test_a_mipmap_free_row_is_printed(monkeypatch):
    # The printed sampler's choice of what it can specialise also reads the rows.
    t = _texture(2, gl.REPEAT, gl.NEAREST_MIPMAP_NEAREST, gl.NEAREST, mip=True)
    pk = t.packed()
    assert codegen.sampler_key(pk, "u8", False) is None
    monkeypatch.setitem(sem.FILTERS, FILTER_CODES[gl.NEAREST_MIPMAP_NEAREST],
                        sem.FILTERS[FILTER_CODES[gl.LINEAR]])
    key = codegen.sampler_key(pk, "u8", False)
    assert key is not None and key.min_linear and not key.mag_linear
