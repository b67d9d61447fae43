"""The blending tables of :mod:`gpuemu.pipeline.blending` are the one definition: the NumPy
executor and the generated kernels (staged Numba, fused engine) take every row from them.

Each test replaces one table row by another row's content and checks that both paths then
compute the other row's values (the NumPy executor against a float64 reference written
here; the generator by printing exactly the other row's kernel). A private copy of a row in
either path would keep the old result and fail.
"""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.pipeline import blending as bl
from gpuemu.pipeline import fragment_ops as fo
from gpuemu.pipeline.fragment_ops import apply_fragment_ops
from gpuemu.pipeline.fragments import Fragments
from gpuemu.pipeline.framebuffer import Framebuffer
from gpuemu.pipeline.state import BLEND_EQUATIONS, BLEND_FACTORS, FragmentOpsState

N = 16
CONST = (0.25, 0.5, 0.75, 0.375)


def _setup(fmt, seed=0):
    rng = np.random.default_rng(seed)
    fb = Framebuffer(N, 1, color=fmt, depth=False)
    dst = rng.random((N, 4)).astype(np.float32)
    fb.color[0] = fb.encode_color(dst)
    src = rng.random((N, 4)).astype(np.float32)
    x = np.arange(N, dtype=np.int32)
    fr = Fragments(x, np.zeros(N, np.int32), np.full(N, 0.5, np.float32),
                   np.arange(N, dtype=np.int32), np.ones(N, bool))
    s = fb.decode_color(fb.encode_color(src)).astype(np.float64)
    d = fb.decode_color(fb.color[0]).astype(np.float64)
    return fb, fr, src, s, d


def _state(eq, sf, df):
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(sf, df)
    st.blend.equation = eq
    st.blend.set_color(*CONST)
    return st


def _ref_factor(f, ch, s, d, c):
    """Table 4.1 in float64, written independently of the tables under test."""
    one = np.ones(s.shape[0])
    return {
        gl.ZERO: 0 * one, gl.ONE: one, gl.SRC_COLOR: s[:, ch], gl.ONE_MINUS_SRC_COLOR: 1 - s[:, ch],
        gl.DST_COLOR: d[:, ch], gl.ONE_MINUS_DST_COLOR: 1 - d[:, ch], gl.SRC_ALPHA: s[:, 3],
        gl.ONE_MINUS_SRC_ALPHA: 1 - s[:, 3], gl.DST_ALPHA: d[:, 3],
        gl.ONE_MINUS_DST_ALPHA: 1 - d[:, 3], gl.CONSTANT_COLOR: c[ch] * one,
        gl.ONE_MINUS_CONSTANT_COLOR: (1 - c[ch]) * one, gl.CONSTANT_ALPHA: c[3] * one,
        gl.ONE_MINUS_CONSTANT_ALPHA: (1 - c[3]) * one,
        gl.SRC_ALPHA_SATURATE: one if ch == 3 else np.minimum(s[:, 3], 1 - d[:, 3]),
    }[f]


def _ref(eq, sf, df, s, d, c):
    out = np.empty_like(s)
    for ch in range(4):
        if eq == gl.MIN:
            out[:, ch] = np.minimum(s[:, ch], d[:, ch])
        elif eq == gl.MAX:
            out[:, ch] = np.maximum(s[:, ch], d[:, ch])
        else:
            ts = s[:, ch] * _ref_factor(sf, ch, s, d, c)
            td = d[:, ch] * _ref_factor(df, ch, s, d, c)
            out[:, ch] = {gl.FUNC_ADD: ts + td, gl.FUNC_SUBTRACT: ts - td,
                          gl.FUNC_REVERSE_SUBTRACT: td - ts}[eq]
    return np.clip(out, 0.0, 1.0)


def _check_numpy(fmt, eq, sf, df, ref_eq, ref_sf, ref_df):
    fb, fr, src, s, d = _setup(fmt, seed=sf * 7 + df + eq)
    c = np.asarray(CONST, np.float32).astype(np.float64)
    apply_fragment_ops(fb, fr, src, _state(eq, sf, df), engine="numpy")
    want = _ref(ref_eq, ref_sf, ref_df, s, d, c)
    got = fb.decode_color(fb.color[0]).astype(np.float64)
    if fmt == "rgba8":
        # the result is the 8-bit value nearest the float32 computation (within 1e-5 of the
        # float64 reference before rounding)
        assert np.all(np.abs(got * 255.0 - want * 255.0) <= 0.5 + 1e-4)
    else:
        np.testing.assert_allclose(got, want, rtol=0, atol=4e-7)


def _source(fmt, eq, sf, df):
    fb = Framebuffer(N, 1, color=fmt, depth=False)
    return fo._kernel_source(fo.state_key(fb, _state(eq, sf, df)))


def test_tables_cover_the_gl_enumerants():
    assert set(bl.FACTORS) == {
        gl.ZERO, gl.ONE, gl.SRC_COLOR, gl.ONE_MINUS_SRC_COLOR, gl.DST_COLOR,
        gl.ONE_MINUS_DST_COLOR, gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.DST_ALPHA,
        gl.ONE_MINUS_DST_ALPHA, gl.CONSTANT_COLOR, gl.ONE_MINUS_CONSTANT_COLOR,
        gl.CONSTANT_ALPHA, gl.ONE_MINUS_CONSTANT_ALPHA, gl.SRC_ALPHA_SATURATE}
    assert bl.SOURCE_ONLY_FACTORS == (gl.SRC_ALPHA_SATURATE,)
    assert set(bl.EQUATIONS) == {gl.FUNC_ADD, gl.FUNC_SUBTRACT, gl.FUNC_REVERSE_SUBTRACT,
                                 gl.MIN, gl.MAX}
    assert BLEND_FACTORS == tuple(bl.FACTORS) and BLEND_EQUATIONS == tuple(bl.EQUATIONS)
    assert set(bl.COLOR_FORMATS) == set(Framebuffer.FORMATS)


@pytest.mark.parametrize("fmt", ["rgba8", "float32"])
@pytest.mark.parametrize("f", list(bl.FACTORS), ids=gl.name)
def test_every_factor_row_is_read_by_both_paths(monkeypatch, fmt, f):
    other = gl.CONSTANT_ALPHA if f != gl.CONSTANT_ALPHA else gl.ONE_MINUS_DST_COLOR
    # the other factor of the pair: a row that is not replaced
    mate = gl.ONE_MINUS_SRC_ALPHA if f != gl.ONE_MINUS_SRC_ALPHA else gl.SRC_COLOR
    # unchanged, the row gives its own value and its own kernel
    _check_numpy(fmt, gl.FUNC_ADD, f, mate, gl.FUNC_ADD, f, mate)
    assert _source(fmt, gl.FUNC_ADD, f, mate) != _source(fmt, gl.FUNC_ADD, other, mate)
    monkeypatch.setitem(bl.FACTORS, f, bl.FACTORS[other])
    _check_numpy(fmt, gl.FUNC_ADD, f, mate, gl.FUNC_ADD, other, mate)
    assert _source(fmt, gl.FUNC_ADD, f, mate) == _source(fmt, gl.FUNC_ADD, other, mate)
    if f != gl.SRC_ALPHA_SATURATE:        # as a destination factor too
        _check_numpy(fmt, gl.FUNC_ADD, mate, f, gl.FUNC_ADD, mate, other)
        assert _source(fmt, gl.FUNC_SUBTRACT, mate, f) == \
            _source(fmt, gl.FUNC_SUBTRACT, mate, other)


@pytest.mark.parametrize("fmt", ["rgba8", "float32"])
@pytest.mark.parametrize("eq", list(bl.EQUATIONS), ids=gl.name)
def test_every_equation_row_is_read_by_both_paths(monkeypatch, fmt, eq):
    other = gl.MAX if eq != gl.MAX else gl.FUNC_REVERSE_SUBTRACT
    sf, df = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA
    _check_numpy(fmt, eq, sf, df, eq, sf, df)
    assert _source(fmt, eq, sf, df) != _source(fmt, other, sf, df)
    monkeypatch.setitem(bl.EQUATIONS, eq, bl.EQUATIONS[other])
    _check_numpy(fmt, eq, sf, df, other, sf, df)
    assert _source(fmt, eq, sf, df) == _source(fmt, other, sf, df)


def test_a_changed_row_changes_the_compiled_result(monkeypatch):
    # The compiled kernel of a changed row computes the changed row (one kernel: the one of
    # the other row, which the generator then prints).
    monkeypatch.setattr(fo, "_KERNELS", {})
    monkeypatch.setitem(bl.FACTORS, gl.DST_ALPHA, bl.FACTORS[gl.ONE_MINUS_SRC_ALPHA])
    outs = []
    for engine in ("numpy", "numba"):
        fb, fr, src, s, d = _setup("rgba8", seed=3)
        apply_fragment_ops(fb, fr, src, _state(gl.FUNC_ADD, gl.SRC_ALPHA, gl.DST_ALPHA),
                           engine=engine)
        outs.append(fb.color.copy())
    want = _ref(gl.FUNC_ADD, gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, s, d, np.zeros(4))
    assert np.all(np.abs(outs[1][0].astype(np.float64) - want * 255.0) <= 0.5 + 1e-4)
    assert outs[0].tobytes() == outs[1].tobytes()


@pytest.mark.parametrize("fmt", ["rgba8", "float32"])
def test_every_store_rule_row_is_read_by_both_paths(monkeypatch, fmt):
    src = _source(fmt, gl.FUNC_ADD, gl.ONE, gl.ONE)
    row = bl.COLOR_FORMATS[fmt]
    assert f"{row.store_name}(r0)" in src
    other = bl.COLOR_FORMATS["float32" if fmt == "rgba8" else "rgba8"]
    called = []

    def spy(v):
        called.append(v.shape)
        return row.store(v)
    monkeypatch.setitem(bl.COLOR_FORMATS, fmt, bl.ColorFormat(
        fmt, row.blends, row.logic_op, row.unorm8, other.store))
    assert f"{other.store_name}(r0)" in _source(fmt, gl.FUNC_ADD, gl.ONE, gl.ONE)
    monkeypatch.setitem(bl.COLOR_FORMATS, fmt, bl.ColorFormat(
        fmt, row.blends, row.logic_op, row.unorm8, spy))
    fb, fr, srcc, s, d = _setup(fmt)
    apply_fragment_ops(fb, fr, srcc, _state(gl.FUNC_ADD, gl.ONE, gl.ONE), engine="numpy")
    assert called == [(N,)] * 4


def test_float_nv_does_not_blend_and_logic_ops_follow_the_table(monkeypatch):
    fb = Framebuffer(N, 1, color="float_nv", depth=False)
    assert fo.state_key(fb, _state(gl.FUNC_ADD, gl.ONE, gl.ONE))[3] is None
    st = FragmentOpsState()
    st.logic_op.enabled = True
    st.logic_op.op = gl.XOR
    fb = Framebuffer(N, 1, depth=False)
    key = fo.state_key(fb, st)
    assert key[6] == gl.XOR and f"({bl.LOGIC_OP_SOURCE[gl.XOR]}) & 255" in \
        fo._kernel_source(key)
    monkeypatch.setitem(bl.LOGIC_OP_SOURCE, gl.XOR, bl.LOGIC_OP_SOURCE[gl.AND])
    assert "(s & d) & 255" in fo._kernel_source(key)
    fb, fr, src, s, d = _setup("rgba8", seed=5)
    before = fb.color[0].astype(np.int64)
    apply_fragment_ops(fb, fr, src, st, engine="numpy")
    assert np.array_equal(fb.color[0], before & fb.encode_color(src).astype(np.int64))


# ----------------------------------------------------------------------------- store rules
_VALUES = np.array([np.nan, -np.inf, -1.0, -0.0, 0.0, 1e-30, 0.5 / 255, 0.5 / 255 + 1e-9,
                    1.5 / 255, 0.25, 0.5, 254.5 / 255, 1.0, 1.0 + 1e-6, 7.0, np.inf],
                   np.float32)


def _ref_store(fmt, v):
    v = np.where(np.isnan(v.astype(np.float64)), 0.0, np.clip(v.astype(np.float64), 0, 1))
    if fmt == "rgba8":
        return np.floor(v * 255.0 + 0.5)
    return v


@pytest.mark.parametrize("fmt", ["rgba8", "float32"])
def test_store_rules_array_and_compiled_bindings(fmt):
    import numba
    store = bl.COLOR_FORMATS[fmt].store
    arr = store(_VALUES)
    want = _ref_store(fmt, _VALUES)
    assert np.array_equal(arr.astype(np.float64), want)
    assert arr.dtype == (np.uint8 if fmt == "rgba8" else np.float32)

    @numba.njit
    def run(v, out):
        for i in range(v.shape[0]):
            out[i] = store(v[i])
    out = np.empty_like(arr)
    run(_VALUES, out)
    assert out.tobytes() == arr.tobytes()
