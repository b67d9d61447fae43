"""Compiled kernel: specialisation, cache key, dead-code removal, bit identity with NumPy."""
import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from gpuemu import gl
from gpuemu.ts import TextureShader, assemble, ir
from gpuemu.ts.compiler import cache_info, compile_plan, kernel_source
from gpuemu.ts.consistency import analyse
from celproj.projection.mintex import make_min_texture
from gpuemu.ts.plan import build_plan

from .helpers import ramp_2d, ramp_3d

SLIDES = ("!!TS1.0 texture_3d(); dot_product_3d_1of3(tex0); dot_product_3d_2of3(tex0); "
          "dot_product_3d_3of3(tex0);")


def _plans(shader, textures, outputs=None):
    return build_plan(shader.program, analyse(shader.program, textures), outputs)


def test_source_leaves_out_unused_work():
    sh = assemble(SLIDES)
    tex = {0: make_min_texture(8, gl.NEAREST), 3: ramp_3d(4)}
    src, fetch_units = kernel_source(_plans(sh, tex, outputs=[3]))
    assert fetch_units == [0, 3]
    assert "rgba_out0[" not in src and "rgba_out3[i, 0]" in src
    # unit 3's table inconsistent (2D texture on a 3D op): no fetch code for unit 3
    src2, units2 = kernel_source(_plans(sh, {0: make_min_texture(8, gl.NEAREST), 3: ramp_2d(4)}, [3]))
    assert units2 == [] and "sample(" not in src2 and "dot3" not in src2  # unit 0 and the dots are dead too
    # NONE stages emit nothing
    src3, _ = kernel_source(_plans(assemble("!!TS1.0 nop(); nop();"), {}))
    assert "pass" in src3 and "tc0[" not in src3 and "tc1[" not in src3


def test_cache_key_is_the_plan_not_the_data():
    a = TextureShader(ir.Program.from_stages([ir.Stage("TEXTURE_2D"), ir.Stage("OFFSET_TEXTURE_2D",
                                               offset_matrix=(1, 0, 0, 1))]))
    b = TextureShader(ir.Program.from_stages([ir.Stage("TEXTURE_2D"), ir.Stage("OFFSET_TEXTURE_2D",
                                               offset_matrix=(0.5, 2, -1, 3))]))
    from .helpers import const_texture
    t0 = const_texture(gl.TEXTURE_2D, gl.DSDT8_NV, "DSDT", [0.5, -0.5])
    t1, t1b = ramp_2d(8), ramp_2d(16)
    k1 = compile_plan(_plans(a, {0: t0, 1: t1}))
    before = cache_info()
    k2 = compile_plan(_plans(b, {0: t0, 1: t1b}))
    assert k1 is k2 and cache_info() == before
    tc = {0: np.full((5, 4), 0.5, np.float32), 1: np.full((5, 4), 0.5, np.float32)}
    ra = a.run(tc, {0: t0, 1: t1}, engine="numba")
    rb = b.run(tc, {0: t0, 1: t1b}, engine="numba")
    assert not np.array_equal(ra.rgba[1], rb.rgba[1])   # the matrix and texture are data


# Every value an array strategy draws must be a float32 exactly: hypothesis (6.175 and later)
# rejects an element that changes when stored, and 1e-38 is not a float32 (it rounds to the
# denormal 0x006ce3ee). The denormals here are exact float32 values (2^-130, the smallest
# normal's neighbour 2^-126 - 2^-149), so every hypothesis release accepts them.
SPECIALS = [0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, np.nan, 2.0 ** -130, -(2.0 ** -130),
            2.0 ** -126 - 2.0 ** -149, 2.0 ** -126, 3.4028234663852886e38]
finite = st.floats(-4, 4, width=32)
special = st.sampled_from(SPECIALS)
value = st.one_of(finite, special)


def test_special_values_are_float32_exact():
    for v in SPECIALS:
        if v == v:
            assert float(np.float32(v)) == v, v


@settings(max_examples=30, deadline=None)
@given(hnp.arrays(np.float32, (16, 4, 4), elements=value))
def test_engines_bit_identical_on_special_values(arr):
    tex = {0: ramp_2d(8), 1: ramp_2d(8), 3: ramp_3d(4)}
    configs = [
        TextureShader(ir.Program.from_stages([ir.Stage("TEXTURE_2D"), ir.Stage("PASS_THROUGH"),
                                              ir.Stage("CULL_FRAGMENT", cull_modes=("LESS", "GEQUAL", "LESS", "GEQUAL"))])),
        TextureShader(ir.Program.from_stages([ir.Stage("TEXTURE_2D"), ir.Stage("DOT_PRODUCT", mapping="EXPAND_NORMAL"),
                                              ir.Stage("DOT_PRODUCT"), ir.Stage("DOT_PRODUCT_TEXTURE_3D")])),
    ]
    tc = {u: arr[:, u, :] for u in range(4)}
    for sh in configs:
        x = sh.run(tc, tex, engine="numpy")
        y = sh.run(tc, tex, engine="numba")
        for u in x.rgba:
            np.testing.assert_array_equal(x.rgba[u], y.rgba[u])
        for u in x.shader:
            np.testing.assert_array_equal(x.shader[u], y.shader[u])
        np.testing.assert_array_equal(x.keep, y.keep)
