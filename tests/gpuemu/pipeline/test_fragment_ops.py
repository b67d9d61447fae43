"""Per-fragment operations against GL 1.4 chapter 4.1, with float64 references written here.

Numba kernels are specialised per state key; the tests keep the number of distinct keys
modest (about 30) so compilation stays a few seconds.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as hs

from gpuemu import gl
from gpuemu.pipeline.fragment_ops import apply_fragment_ops, kernel_cache_size, state_key
from gpuemu.pipeline.fragments import Fragments
from gpuemu.pipeline.framebuffer import Framebuffer
from gpuemu.pipeline.state import BLEND_FACTORS, FragmentOpsState

ENGINES = ["numpy", "numba"]
SRC_FACTORS = list(BLEND_FACTORS)
DST_FACTORS = [f for f in BLEND_FACTORS if f != gl.SRC_ALPHA_SATURATE]


def frags(x, y, z=None):
    x = np.asarray(x, np.int32)
    n = x.shape[0]
    z = np.full(n, 0.5, np.float32) if z is None else np.asarray(z, np.float32)
    return Fragments(x, np.asarray(y, np.int32), z, np.arange(n, dtype=np.int32),
                     np.ones(n, bool))


def q8(v):
    """Reference round-to-nearest of float64 values in [0, 1] to 8 bits."""
    return np.floor(np.clip(v, 0.0, 1.0) * 255.0 + 0.5)


# ----------------------------------------------------------------------------- references
def ref_factor(f, ch, s, d, c):
    """Table 4.1, float64, for component ch of (n, 4) arrays s, d and constant c."""
    one = np.ones(s.shape[0])
    table = {
        gl.ZERO: 0 * one, gl.ONE: one, gl.SRC_COLOR: s[:, ch], gl.ONE_MINUS_SRC_COLOR: 1 - s[:, ch],
        gl.DST_COLOR: d[:, ch], gl.ONE_MINUS_DST_COLOR: 1 - d[:, ch], gl.SRC_ALPHA: s[:, 3],
        gl.ONE_MINUS_SRC_ALPHA: 1 - s[:, 3], gl.DST_ALPHA: d[:, 3],
        gl.ONE_MINUS_DST_ALPHA: 1 - d[:, 3], gl.CONSTANT_COLOR: c[ch] * one,
        gl.ONE_MINUS_CONSTANT_COLOR: (1 - c[ch]) * one, gl.CONSTANT_ALPHA: c[3] * one,
        gl.ONE_MINUS_CONSTANT_ALPHA: (1 - c[3]) * one,
        gl.SRC_ALPHA_SATURATE: one if ch == 3 else np.minimum(s[:, 3], 1 - d[:, 3]),
    }
    return table[f]


def ref_blend(eq, sf, df, s, d, c, sfa=None, dfa=None):
    sfa = sf if sfa is None else sfa
    dfa = df if dfa is None else dfa
    out = np.empty_like(s)
    for ch in range(4):
        if eq == gl.MIN:
            out[:, ch] = np.minimum(s[:, ch], d[:, ch])
            continue
        if eq == gl.MAX:
            out[:, ch] = np.maximum(s[:, ch], d[:, ch])
            continue
        ts = s[:, ch] * ref_factor(sfa if ch == 3 else sf, ch, s, d, c)
        td = d[:, ch] * ref_factor(dfa if ch == 3 else df, ch, s, d, c)
        out[:, ch] = {gl.FUNC_ADD: ts + td, gl.FUNC_SUBTRACT: ts - td,
                      gl.FUNC_REVERSE_SUBTRACT: td - ts}[eq]
    return np.clip(out, 0.0, 1.0)


def assert_rgba8_matches(got_k, ref_value):
    """got 8-bit values must be the rounding of the float64 reference; only where the
    reference lies within 1e-4 of a rounding tie may float32 arithmetic land on the other
    side."""
    want = q8(ref_value)
    diff = np.abs(got_k.astype(np.int64) - want)
    near_tie = np.abs(np.clip(ref_value, 0, 1) * 255.0 - np.floor(ref_value * 255.0) - 0.5) < 1e-4
    assert ((diff == 0) | ((diff == 1) & near_tie)).all(), np.argwhere(diff != 0)[:5]


def random_setup(fmt, n, seed, alpha=True):
    rng = np.random.default_rng(seed)
    w = n
    fb = Framebuffer(w, 1, color=fmt, alpha=alpha)
    dst = rng.random((1, w, 4)).astype(np.float32)
    fb.color[...] = fb.encode_color(dst.reshape(-1, 4)).reshape(1, w, 4)
    if not alpha:
        fb.color[..., 3] = 255 if fmt == "rgba8" else 1.0
    src = rng.random((n, 4)).astype(np.float32)
    return fb, frags(np.arange(n), np.zeros(n)), src


def stored_values(fb, rows):
    """float64 values of the stored components (k/255 for rgba8)."""
    return fb.decode_color(rows).astype(np.float64)


# ----------------------------------------------------------------------------- blending
@pytest.mark.parametrize("sf", SRC_FACTORS, ids=gl.name)
def test_every_factor_pair_numpy_rgba8(sf):
    # All 15 x 14 (src, dst) pairs, one fragment per pixel, on the NumPy executor.
    for df in DST_FACTORS:
        fb, fr, src = random_setup("rgba8", 64, seed=sf * 31 + df)
        st = FragmentOpsState()
        st.blend.enabled = True
        st.blend.set_func(sf, df)
        st.blend.set_color(0.3, 0.6, 0.2, 0.7)
        d = stored_values(fb, fb.color[0])
        s = fb.decode_color(fb.encode_color(src)).astype(np.float64)  # quantized first
        c = np.asarray(st.blend.color, np.float64).astype(np.float32).astype(np.float64)
        apply_fragment_ops(fb, fr, src, st, engine="numpy")
        assert_rgba8_matches(fb.color[0], ref_blend(gl.FUNC_ADD, sf, df, s, d, c))


@pytest.mark.parametrize("fmt", ["rgba8", "float32"])
@pytest.mark.parametrize("i", range(len(SRC_FACTORS)))
def test_factors_both_engines_bit_identical(fmt, i):
    # Each factor once as a source and once as a destination (15 kernels per format),
    # through BlendFuncSeparate so that RGB and alpha factors differ.
    sf = SRC_FACTORS[i]
    df = DST_FACTORS[(i * 5 + 3) % len(DST_FACTORS)]
    sfa = SRC_FACTORS[(i + 7) % len(SRC_FACTORS)]
    dfa = DST_FACTORS[(i + 2) % len(DST_FACTORS)]
    eq = [gl.FUNC_ADD, gl.FUNC_SUBTRACT, gl.FUNC_REVERSE_SUBTRACT][i % 3]
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func_separate(sf, df, sfa, dfa)
    st.blend.equation = eq
    st.blend.set_color(0.25, 0.5, 0.9, 0.4)
    results = []
    for be in ENGINES:
        fb, fr, src = random_setup(fmt, 200, seed=100 + i)
        d = stored_values(fb, fb.color[0])
        s = fb.decode_color(fb.encode_color(src)).astype(np.float64)
        c = np.asarray(st.blend.color, np.float32).astype(np.float64)
        cnt = apply_fragment_ops(fb, fr, src, st, engine=be)
        assert cnt.blended == 200 and cnt.passed == 200
        ref = ref_blend(eq, sf, df, s, d, c, sfa, dfa)
        if fmt == "rgba8":
            assert_rgba8_matches(fb.color[0], ref)
        else:
            np.testing.assert_allclose(fb.color[0], ref, rtol=0, atol=4e-7)
        results.append(fb.color.copy())
    assert results[0].tobytes() == results[1].tobytes()


@pytest.mark.parametrize("be", ENGINES)
@pytest.mark.parametrize("eq", [gl.MIN, gl.MAX])
def test_min_max_ignore_factors(be, eq):
    fb, fr, src = random_setup("rgba8", 50, seed=7)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(gl.ZERO, gl.ZERO)  # would give 0 under FUNC_ADD
    st.blend.equation = eq
    d = fb.color[0].copy()
    s = fb.encode_color(src)
    apply_fragment_ops(fb, fr, src, st, engine=be)
    want = np.minimum(s, d) if eq == gl.MIN else np.maximum(s, d)
    assert np.array_equal(fb.color[0], want)
    st2 = FragmentOpsState()
    st2.blend.enabled = True
    st2.blend.set_func(gl.SRC_ALPHA, gl.ONE)
    st2.blend.equation = eq
    assert state_key(fb, st) == state_key(fb, st2)


@pytest.mark.parametrize("be", ENGINES)
def test_colors_quantized_before_and_after_blending(be):
    # src alpha 0.5 becomes 128/255 before blending: r = 1 * 128/255 -> 128,
    # b = 1 * (1 - 128/255) = 127/255 -> 127 (not 127.5 -> 128).
    fb = Framebuffer(1, 1)
    fb.color[0, 0] = (0, 0, 255, 255)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    apply_fragment_ops(fb, frags([0], [0]), np.array([[1, 0, 0, 0.5]], np.float32), st,
                       engine=be)
    # alpha: (128/255)^2 + 1 * 127/255 = (64.25 + 127) / 255 -> 191.
    assert fb.color[0, 0].tolist() == [128, 0, 127, 191]


def test_blend_disabled_writes_rounded_color():
    fb = Framebuffer(2, 1)
    st = FragmentOpsState()
    cnt = apply_fragment_ops(fb, frags([0, 1], [0, 0]),
                             np.array([[0.5, 0.25, 1.2, -1], [1 / 3, 2 / 3, 0, 1]], np.float32),
                             st, engine="numba")
    assert fb.color[0, 0].tolist() == [128, 64, 255, 0]  # 63.75 -> 64; clamped
    assert fb.color[0, 1].tolist() == [85, 170, 0, 255]
    assert cnt.blended == 0 and cnt.color_writes == 2


def test_float32_buffer_clamps_not_quantizes():
    fb = Framebuffer(1, 1, color="float32")
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(gl.ONE, gl.ONE)
    for be in ENGINES:
        fb.color[...] = 0.0
        rgba = np.array([[0.3, 0.6, 0.7, 0.2], [0.3, 0.6, 0.7, 0.2]], np.float32)
        apply_fragment_ops(fb, frags([0, 0], [0, 0]), rgba, st, engine=be)
        want = np.minimum(np.float32(0.3) + np.float32(0.3), 1), 1.0, 1.0, np.float32(0.4)
        assert fb.color[0, 0].tolist() == [np.float32(want[0]), 1.0, 1.0, np.float32(0.4)]


@pytest.mark.parametrize("be", ENGINES)
def test_src_alpha_saturate_without_destination_alpha(be):
    # No alpha in the buffer: Ad = 1, so f = min(As, 1 - 1) = 0; the alpha factor is 1 but
    # alpha is not stored.
    fb = Framebuffer(1, 1, alpha=False)
    fb.color[0, 0] = (10, 20, 30, 255)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(gl.SRC_ALPHA_SATURATE, gl.ONE)
    apply_fragment_ops(fb, frags([0], [0]), np.array([[1, 1, 1, 0.5]], np.float32), st,
                       engine=be)
    assert fb.color[0, 0].tolist() == [10, 20, 30, 255]


# ----------------------------------------------------------------------------- order
def sequential_reference(fmt, w, h, x, y, zq, src_k, dst_k, depth0, blend, depth_func,
                         depth_write):
    """A plain Python loop over fragments in order, float64 arithmetic."""
    color = dst_k.astype(np.float64).copy()
    depth = depth0.copy()
    cmp = {gl.LESS: np.less, gl.LEQUAL: np.less_equal, gl.GREATER: np.greater,
           gl.ALWAYS: lambda a, b: True}
    for i in range(len(x)):
        p = (y[i], x[i])
        if depth_func is not None:
            if not cmp[depth_func](zq[i], depth[p]):
                continue
            if depth_write:
                depth[p] = zq[i]
        s = (src_k[i] / 255.0)[None]
        d = (color[p] / 255.0)[None]
        eq, sf, df, c = blend
        color[p] = q8(ref_blend(eq, sf, df, s, d, c))[0]
    return color, depth


@pytest.mark.parametrize("be", ENGINES)
def test_three_overlapping_fragments_non_commutative(be):
    # "Over" compositing of red, green, blue halves onto white, in that order.
    fb = Framebuffer(1, 1)
    fb.color[0, 0] = (255, 255, 255, 255)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    rgba = np.array([[1, 0, 0, 0.5], [0, 1, 0, 0.5], [0, 0, 1, 0.5]], np.float32)
    apply_fragment_ops(fb, frags([0, 0, 0], [0, 0, 0]), rgba, st, engine=be)
    c = np.array([255.0, 255, 255, 255])
    a = 128 / 255
    for k in range(3):
        s = np.array([0.0, 0, 0, a])
        s[k] = 1.0
        c = q8(s * a + c / 255 * (1 - a))
    assert fb.color[0, 0].tolist() == c.astype(int).tolist()
    # Order matters: red on top is not blue on top.
    assert fb.color[0, 0, 2] > fb.color[0, 0, 0]


@pytest.mark.parametrize("case", [
    (gl.FUNC_ADD, gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.LEQUAL, True),
    (gl.FUNC_REVERSE_SUBTRACT, gl.DST_COLOR, gl.ONE, gl.GREATER, False),
    (gl.FUNC_ADD, gl.ONE_MINUS_DST_ALPHA, gl.CONSTANT_COLOR, None, False),
    (gl.MAX, None, None, gl.LESS, True),
])
def test_many_overlapping_fragments_match_sequential_loop(case):
    eq, sf, df, dfunc, dwrite = case
    rng = np.random.default_rng(11)
    w, h, n = 5, 4, 1500  # ~75 fragments per pixel
    x = rng.integers(0, w, n)
    y = rng.integers(0, h, n)
    z = rng.random(n).astype(np.float32)
    src = rng.random((n, 4)).astype(np.float32)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.equation = eq
    if sf is not None:
        st.blend.set_func(sf, df)
    st.blend.set_color(0.1, 0.2, 0.3, 0.4)
    if dfunc is not None:
        st.depth.enabled = True
        st.depth.func = dfunc
        st.depth.mask = dwrite
    dst0 = rng.integers(0, 256, (h, w, 4)).astype(np.uint8)
    out = {}
    for be in ENGINES:
        fb = Framebuffer(w, h)
        fb.color[...] = dst0
        fb.depth[...] = fb.encode_depth(np.full((h, w), 0.7, np.float32))
        cnt = apply_fragment_ops(fb, frags(x, y, z), src, st, engine=be)
        out[be] = (fb.color.copy(), fb.depth.copy(), cnt)
    assert out["numpy"][0].tobytes() == out["numba"][0].tobytes()
    assert np.array_equal(out["numpy"][1], out["numba"][1])
    assert out["numpy"][2] == out["numba"][2]
    fb = Framebuffer(w, h)
    c = np.asarray(st.blend.color, np.float32).astype(np.float64)
    ref_c, ref_d = sequential_reference(
        "rgba8", w, h, x, y, fb.encode_depth(z), fb.encode_color(src), dst0,
        fb.encode_depth(np.full((h, w), 0.7, np.float32)), (eq, sf, df, c), dfunc, dwrite)
    # float32 arithmetic could in principle land on the other side of a rounding tie than
    # float64; with these data it never does, so the sequential result must be exact.
    assert np.array_equal(out["numba"][0], ref_c.astype(np.uint8))
    assert np.array_equal(out["numba"][1], ref_d)


def test_float32_many_overlaps_bit_identical():
    rng = np.random.default_rng(5)
    n = 3000
    x, y = rng.integers(0, 3, n), rng.integers(0, 3, n)
    src = rng.random((n, 4)).astype(np.float32)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(gl.ONE_MINUS_DST_COLOR, gl.SRC_ALPHA)
    res = []
    for be in ENGINES:
        fb = Framebuffer(3, 3, color="float32", depth=False)
        apply_fragment_ops(fb, frags(x, y), src, st, engine=be)
        res.append(fb.color.tobytes())
    assert res[0] == res[1]


@pytest.mark.parametrize("be", ENGINES)
def test_last_fragment_wins_without_depth_and_blend(be):
    fb = Framebuffer(2, 1)
    rgba = np.array([[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [1, 1, 1, 1]], np.float32)
    apply_fragment_ops(fb, frags([0, 0, 0, 1], [0, 0, 0, 0]), rgba, FragmentOpsState(),
                       engine=be)
    assert fb.color[0, 0].tolist() == [0, 0, 255, 255]


# ----------------------------------------------------------------------------- alpha test
ALPHA_FUNCS = {gl.NEVER: lambda a, r: False, gl.LESS: np.less, gl.EQUAL: np.equal,
               gl.LEQUAL: np.less_equal, gl.GREATER: np.greater, gl.NOTEQUAL: np.not_equal,
               gl.GEQUAL: np.greater_equal, gl.ALWAYS: lambda a, r: True}


@pytest.mark.parametrize("func", list(ALPHA_FUNCS), ids=gl.name)
def test_alpha_test_fixed_point(func):
    # ref 0.5 -> 128. Fragment alphas: 0.4990 -> 127, 0.5 -> 128, 0.5015 -> 128 (!), 0.51 -> 130.
    alphas = np.array([0.4990, 0.5, 0.5015, 0.51, 0.0, 1.0], np.float32)
    k = np.floor(alphas.astype(np.float64) * 255 + 0.5)
    st = FragmentOpsState()
    st.alpha_test.enabled = True
    st.alpha_test.set_func(func, 0.5)
    fb = Framebuffer(6, 1)
    rgba = np.zeros((6, 4), np.float32)
    rgba[:, 3] = alphas
    rgba[:, 0] = 1.0
    cnt = apply_fragment_ops(fb, frags(np.arange(6), np.zeros(6)), rgba, st, engine="numpy")
    want = np.array([bool(ALPHA_FUNCS[func](kk, 128.0)) for kk in k])
    assert (fb.color[0, :, 0] == 255).tolist() == want.tolist()
    assert cnt.killed_alpha == int((~want).sum())


def test_alpha_test_ref_clamped_and_float32_compares_floats():
    st = FragmentOpsState()
    st.alpha_test.enabled = True
    st.alpha_test.set_func(gl.EQUAL, 7.0)  # clamped to 1
    fb = Framebuffer(2, 1)
    rgba = np.array([[1, 1, 1, 1.0], [1, 1, 1, 0.999]], np.float32)  # 0.999 -> 255 too
    cnt = apply_fragment_ops(fb, frags([0, 1], [0, 0]), rgba, st)
    assert cnt.killed_alpha == 0
    fbf = Framebuffer(2, 1, color="float32")
    cnt = apply_fragment_ops(fbf, frags([0, 1], [0, 0]), rgba, st)
    assert cnt.killed_alpha == 1 and fbf.color[0, 1, 0] == 0.0


# ----------------------------------------------------------------------------- depth test
DEPTH_FUNCS = dict(ALPHA_FUNCS)


@pytest.mark.parametrize("be", ENGINES)
def test_depth_functions(be):
    # Stored 0.5; incoming below, equal, above. Eight functions; one kernel each.
    zs = np.array([0.25, 0.5, 0.75], np.float32)
    for func, op in DEPTH_FUNCS.items():
        fb = Framebuffer(3, 1, depth_bits=24)
        fb.depth[...] = fb.encode_depth(np.float32(0.5))
        st = FragmentOpsState()
        st.depth.enabled = True
        st.depth.func = func
        cnt = apply_fragment_ops(fb, frags([0, 1, 2], [0, 0, 0], zs), np.ones((3, 4), np.float32),
                                 st, engine=be)
        want = np.array([bool(op(z, 0.5)) for z in zs])
        assert (fb.color[0, :, 0] == 255).tolist() == want.tolist(), gl.name(func)
        stored = np.where(want, fb.encode_depth(zs), fb.encode_depth(np.float32(0.5)))
        assert fb.depth[0].tolist() == stored.tolist()
        assert cnt.killed_depth == int((~want).sum()) and cnt.depth_writes == int(want.sum())


@pytest.mark.parametrize("be", ENGINES)
def test_depth_compared_at_buffer_precision(be):
    # Two fragments at one pixel, z differing by 1e-6: at 16 bits both round to the same
    # value so LESS rejects the second; at 24 bits (1 step = 6e-8) it passes.
    z = np.array([0.3001, 0.3001 - 1e-6], np.float32)  # 19667.05 and 19666.99 at 16 bits
    for bits, second_passes in ((16, False), (24, True)):
        fb = Framebuffer(1, 1, depth_bits=bits)
        st = FragmentOpsState()
        st.depth.enabled = True
        rgba = np.array([[1, 0, 0, 1], [0, 1, 0, 1]], np.float32)
        cnt = apply_fragment_ops(fb, frags([0, 0], [0, 0], z), rgba, st, engine=be)
        assert (cnt.killed_depth == 0) == second_passes
        assert fb.color[0, 0, 1] == (255 if second_passes else 0)
        assert fb.depth[0, 0] == np.floor(np.float64(z[1 if second_passes else 0]) *
                                          (2 ** bits - 1) + 0.5)


@pytest.mark.parametrize("be", ENGINES)
def test_depth_mask_and_disabled_test(be):
    fb = Framebuffer(1, 1)
    st = FragmentOpsState()
    st.depth.enabled = True
    st.depth.mask = False
    rgba = np.array([[1, 0, 0, 1], [0, 1, 0, 1]], np.float32)
    z = np.array([0.4, 0.6], np.float32)
    cnt = apply_fragment_ops(fb, frags([0, 0], [0, 0], z), rgba, st, engine=be)
    # Depth not written, so the farther second fragment still passes against 1.0.
    assert fb.depth[0, 0] == 2 ** 24 - 1 and fb.color[0, 0, 1] == 255
    assert cnt.depth_writes == 0 and cnt.killed_depth == 0
    st.depth.enabled = False
    st.depth.mask = True
    fb.depth[...] = 0  # everything would fail LESS, but the test is off
    cnt = apply_fragment_ops(fb, frags([0], [0], [0.5]), rgba[:1], st, engine=be)
    assert fb.depth[0, 0] == 0 and fb.color[0, 0, 0] == 255 and cnt.depth_writes == 0


def test_no_depth_buffer_depth_test_passes():
    fb = Framebuffer(1, 1, depth=False)
    st = FragmentOpsState()
    st.depth.enabled = True
    st.depth.func = gl.NEVER
    cnt = apply_fragment_ops(fb, frags([0], [0]), np.ones((1, 4), np.float32), st)
    assert cnt.passed == 1 and fb.color[0, 0, 0] == 255


# ----------------------------------------------------------------------------- scissor etc.
@pytest.mark.parametrize("be", ENGINES)
def test_ownership_scissor_keep_and_counters(be):
    fb = Framebuffer(4, 4)
    st = FragmentOpsState()
    st.scissor.enabled = True
    st.scissor.box = (1, 1, 2, 2)
    x = np.array([-1, 4, 0, 1, 2, 3, 1, 2, 2])
    y = np.array([0, 0, 0, 1, 2, 3, 2, 1, 1])
    keep = np.ones(9, bool)
    keep[-1] = False
    cnt = apply_fragment_ops(fb, frags(x, y), np.ones((9, 4), np.float32), st, keep=keep,
                             engine=be)
    assert (cnt.killed_shader, cnt.killed_ownership, cnt.killed_scissor, cnt.passed) == (1, 2, 2, 4)
    d = cnt.as_dict()
    assert d["fragments_in"] == sum(d[k] for k in d if k.startswith("killed")) + d["passed"]
    lit = fb.color[..., 0] == 255
    assert lit.sum() == 4 and lit[1:3, 1:3].all()


@pytest.mark.parametrize("be", ENGINES)
def test_color_mask(be):
    fb = Framebuffer(1, 1)
    fb.color[0, 0] = (10, 20, 30, 40)
    st = FragmentOpsState()
    st.color_mask = (False, True, False, True)
    st.blend.enabled = True
    st.blend.set_func(gl.ONE, gl.ONE)
    apply_fragment_ops(fb, frags([0], [0]), np.full((1, 4), 0.5, np.float32), st, engine=be)
    assert fb.color[0, 0].tolist() == [10, 20 + 128, 30, 40 + 128]


# ----------------------------------------------------------------------------- specialisation
def test_state_key_and_kernel_cache():
    fb = Framebuffer(2, 1)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.set_func(gl.CONSTANT_COLOR, gl.ZERO)
    st.blend.set_color(0.2, 0.2, 0.2, 0.2)
    rgba = np.ones((2, 4), np.float32)
    apply_fragment_ops(fb, frags([0, 1], [0, 0]), rgba, st)
    n = kernel_cache_size()
    st.blend.set_color(0.8, 0.8, 0.8, 0.8)  # data, not code
    apply_fragment_ops(fb, frags([0, 1], [0, 0]), rgba, st)
    assert kernel_cache_size() == n
    assert fb.color[0, 0, 0] == 204  # 0.8 -> 204
    # Depth off + depth mask on: no depth work in the key.
    assert state_key(fb, st)[1:3] == (None, False)
    st.color_mask = (False,) * 4
    assert state_key(fb, st)[3] is None  # nothing to blend into


def test_errors():
    fb = Framebuffer(1, 1)
    st = FragmentOpsState()
    with pytest.raises(ValueError, match="engine"):
        apply_fragment_ops(fb, frags([0], [0]), np.ones((1, 4), np.float32), st, engine="gpu")
    with pytest.raises(ValueError, match="shape"):
        apply_fragment_ops(fb, frags([0], [0]), np.ones((2, 4), np.float32), st)
    with pytest.raises(ValueError, match="SRC_ALPHA_SATURATE"):
        st.blend.set_func(gl.ONE, gl.SRC_ALPHA_SATURATE)
    st.blend.equation = gl.LESS
    with pytest.raises(ValueError, match="BlendEquation"):
        apply_fragment_ops(fb, frags([0], [0]), np.ones((1, 4), np.float32), st)


def test_empty_batch():
    fb = Framebuffer(1, 1)
    for be in ENGINES:
        cnt = apply_fragment_ops(fb, Fragments.empty(), np.zeros((0, 4), np.float32),
                                 FragmentOpsState(), engine=be)
        assert cnt.fragments_in == 0 and cnt.passed == 0


# ----------------------------------------------------------------------------- property
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fmt=hs.sampled_from(["rgba8", "float32"]),
       eq=hs.sampled_from([gl.FUNC_ADD, gl.FUNC_SUBTRACT, gl.FUNC_REVERSE_SUBTRACT, gl.MIN,
                           gl.MAX]),
       factors=hs.tuples(hs.sampled_from(SRC_FACTORS), hs.sampled_from(DST_FACTORS),
                         hs.sampled_from(SRC_FACTORS), hs.sampled_from(DST_FACTORS)),
       depth=hs.sampled_from([None] + list(DEPTH_FUNCS)), depth_mask=hs.booleans(),
       color_mask=hs.tuples(hs.booleans(), hs.booleans(), hs.booleans(), hs.booleans()),
       alpha=hs.booleans(), seed=hs.integers(0, 2 ** 31))
def test_random_states_engines_bit_identical(fmt, eq, factors, depth, depth_mask, color_mask,
                                              alpha, seed):
    rng = np.random.default_rng(seed)
    w, h, n = 4, 3, 600
    x = rng.integers(-1, w + 1, n)
    y = rng.integers(0, h, n)
    z = rng.choice(np.linspace(0, 1, 7), n).astype(np.float32)  # many equal depths
    src = rng.random((n, 4)).astype(np.float32)
    st = FragmentOpsState()
    st.blend.enabled = True
    st.blend.equation = eq
    st.blend.set_func_separate(*factors)
    st.blend.set_color(*rng.random(4))
    st.depth.enabled = depth is not None
    st.depth.func = depth if depth is not None else gl.LESS
    st.depth.mask = depth_mask
    st.color_mask = color_mask
    st.alpha_test.enabled = True
    st.alpha_test.set_func(gl.GEQUAL, 0.1)
    init_c = rng.random((h, w, 4)).astype(np.float32)
    outs = []
    for be in ENGINES:
        fb = Framebuffer(w, h, color=fmt, alpha=alpha)
        fb.color[...] = fb.encode_color(init_c.reshape(-1, 4)).reshape(h, w, 4)
        if not alpha:
            fb.color[..., 3] = 255 if fmt == "rgba8" else 1.0
        fb.depth[...] = fb.encode_depth(np.float32(0.5))
        cnt = apply_fragment_ops(fb, frags(x, y, z), src, st, engine=be)
        outs.append((fb.color.tobytes(), fb.depth.tobytes(), cnt))
    assert outs[0] == outs[1]
