"""The conventional texture environment's lane code (gpuemu.pipeline.texenv_lane) gives
texenv_shade's bits.

The scalar twins are checked against the NumPy expressions of texenv.py on special values
(+-0, NaN, +-inf, denormals, the clamp bounds and their neighbours) over arrays long enough for
NumPy's SIMD loops, in the memory layouts texenv.py applies them to. The lanes are compiled
as a staged loop over fragment arrays (several lanes in one Numba function, their locals
renamed apart, so the test compiles few functions) and compared bit for bit with
``texenv_shade`` on real textures, with attributes and texels that hold special values.
"""
from __future__ import annotations

import re

import numba
import numpy as np
import pytest

from gpuemu import gl
from gpuemu.pipeline import texenv, texenv_lane
from gpuemu.pipeline.fragments import Fragments
from gpuemu.pipeline.fused import Unsupported
from gpuemu.pipeline.state import FogState, TexUnitState
from gpuemu.texture import Texture

F32 = np.float32
TINY = np.finfo(np.float32).smallest_subnormal
BIG = np.finfo(np.float32).max
EPS = np.finfo(np.float32).eps
SPECIAL = np.array([0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, TINY, -TINY, 1e-40, -1e-40,
                    np.finfo(np.float32).tiny, 1.0, -1.0, 1 + EPS, 1 - EPS / 2, -1 - EPS,
                    -1 + EPS / 2, 0.5, -0.5, 2.0, -3.0, BIG, -BIG], np.float32)


def same_bits(a, b) -> bool:
    a, b = np.asarray(a, np.float32), np.asarray(b, np.float32)
    return a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))


def same_or_both_nan(a, b) -> bool:
    """Bit-identical, except that any NaN matches any NaN (texenv clamps every NaN to 0
    before a result leaves a unit, so no payload is ever observed)."""
    a, b = np.asarray(a, np.float32), np.asarray(b, np.float32)
    nan = np.isnan(a)
    return bool(np.array_equal(nan, np.isnan(b))) and same_bits(a[~nan], b[~nan])


def _elementwise(fn):
    @numba.njit(fastmath=False)
    def run(x):
        out = np.empty_like(x)
        for i in range(x.size):
            out[i] = fn(x[i])
        return out
    return run


_MAX0 = _elementwise(texenv_lane.max0_s)
_SCLAMP = _elementwise(texenv_lane.clamp_signed_s)
_CLAMP01 = _elementwise(texenv.clamp01_s)


def _layouts(n):
    """Special values in the layouts texenv.py's NumPy operations see: a contiguous (n, 4)
    array, its (n, 3) colour view, its alpha column, a stride-0 broadcast."""
    rng = np.random.default_rng(n)
    full = rng.choice(SPECIAL, size=(n, 4)).astype(np.float32)
    yield "contiguous", full
    yield "rgb view", full[:, :3]
    yield "alpha column", full[:, 3]
    yield "broadcast", np.broadcast_to(full[0], (n, 4))


@pytest.mark.parametrize("n", [1, 7, 16, 33, 1031])
def test_max0_twin_is_numpy_maximum(n):
    # np.maximum(x, 0): NaN propagates; on a tie of zeros NumPy returns its second operand
    for what, x in _layouts(n):
        want = np.maximum(x, F32(0.0))
        got = _MAX0(np.ascontiguousarray(x).reshape(-1)).reshape(x.shape)
        assert same_or_both_nan(got, want), what
        assert not np.signbit(got[got == 0]).any(), what       # -0 and +0 give +0
    assert np.isnan(texenv_lane.max0_s(F32(np.nan)))
    assert np.signbit(np.maximum(F32(-0.0), F32(0.0))) == np.signbit(texenv_lane.max0_s(
        F32(-0.0)))


@pytest.mark.parametrize("n", [1, 7, 16, 33, 1031])
def test_clamp_twins_are_the_numpy_clamps(n):
    for what, x in _layouts(n):
        xc = np.ascontiguousarray(x).reshape(-1)
        assert same_bits(_SCLAMP(xc).reshape(x.shape), texenv._clamp_signed(x)), what
        assert same_bits(_CLAMP01(xc).reshape(x.shape), texenv._clamp01(x)), what
    # np.clip keeps -0; NaN -> +0 in both clamps
    assert np.signbit(texenv_lane.clamp_signed_s(F32(-0.0)))
    assert not np.signbit(texenv_lane.clamp_signed_s(F32(np.nan)))
    assert texenv_lane.clamp_signed_s(F32(-np.inf)) == -1.0


def test_source_color_table_is_table_3_21():
    rng = np.random.default_rng(3)
    for name, table in texenv_lane.SOURCE_COLOR.items():
        nc = texenv._ALL_NCOMP[name]
        v = rng.random((5, nc)).astype(np.float32)
        want = texenv.texture_source_color(v, name)
        const = {"F0": 0.0, "F1": 1.0}
        got = np.stack([np.full(5, const[t], np.float32) if isinstance(t, str) else v[:, t]
                        for t in table], 1)
        assert same_bits(got, want), name


# ------------------------------------------------------------------ textures and lanes
N = 257          # fragments per lane

#: internal formats with special values (float), signed texels, and 8-bit unsigned ones
FORMATS = {
    "ALPHA": (gl.ALPHA_FLOAT32_ATI, gl.SIGNED_ALPHA8_NV, gl.ALPHA8),
    "LUMINANCE": (gl.LUMINANCE_FLOAT32_ATI, gl.SIGNED_LUMINANCE8_NV, gl.LUMINANCE8),
    "LUMINANCE_ALPHA": (gl.LUMINANCE_ALPHA_FLOAT32_ATI, gl.SIGNED_LUMINANCE8_ALPHA8_NV,
                        gl.LUMINANCE8_ALPHA8),
    "INTENSITY": (gl.INTENSITY_FLOAT32_ATI, gl.SIGNED_INTENSITY8_NV, gl.INTENSITY8),
    "RGB": (gl.RGB_FLOAT32_ATI, gl.SIGNED_RGB8_NV, gl.RGB8),
    "RGBA": (gl.RGBA_FLOAT32_ATI, gl.SIGNED_RGBA8_NV, gl.RGBA8),
    "DSDT_MAG_INTENSITY": (gl.DSDT8_MAG8_INTENSITY8_NV,),
    "HILO": (gl.SIGNED_HILO16_NV,),
}
_PIXEL = {1: gl.LUMINANCE, 2: gl.LUMINANCE_ALPHA, 3: gl.RGB, 4: gl.RGBA}
_PIXEL_FORMAT = {gl.ALPHA_FLOAT32_ATI: gl.ALPHA, gl.SIGNED_ALPHA8_NV: gl.ALPHA,
                 gl.ALPHA8: gl.ALPHA, gl.INTENSITY_FLOAT32_ATI: gl.LUMINANCE,
                 gl.SIGNED_INTENSITY8_NV: gl.LUMINANCE, gl.INTENSITY8: gl.LUMINANCE,
                 gl.DSDT8_MAG8_INTENSITY8_NV: gl.DSDT_MAG_VIB_NV,
                 gl.SIGNED_HILO16_NV: gl.HILO_NV}


def make_texture(rng, fmt, target=gl.TEXTURE_2D, size=(4, 2, 2), filters=(gl.NEAREST,) * 2,
                 wraps=(gl.REPEAT,) * 3, specials=True):
    """A texture of random texels (with SPECIAL values where the format stores them)."""
    tex = Texture(target)
    tex.tex_parameter(gl.TEXTURE_MIN_FILTER, filters[0])
    tex.tex_parameter(gl.TEXTURE_MAG_FILTER, filters[1])
    for p, w in zip((gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R), wraps):
        tex.tex_parameter(p, w)
    w, h, d = size
    pf = _PIXEL_FORMAT.get(fmt)
    from gpuemu.texture.formats import internal_format
    nc = internal_format(fmt).ncomp
    if pf is None:
        pf = _PIXEL[nc]
    elems = {gl.ALPHA: 1, gl.LUMINANCE: 1, gl.DSDT_MAG_VIB_NV: 4, gl.HILO_NV: 2}.get(pf, nc)

    def data(shape):
        v = rng.uniform(-1.5, 2.0, shape).astype(np.float32)
        if specials:
            m = rng.random(shape) < 0.25
            v[m] = rng.choice(SPECIAL, size=int(m.sum()))
        return v

    if target == gl.TEXTURE_CUBE_MAP:
        for f in range(6):
            tex.tex_image_2d(gl.TEXTURE_CUBE_MAP_POSITIVE_X + f, 0, fmt, w, w, 0, pf,
                             gl.FLOAT, data((w, w, elems)))
    elif target == gl.TEXTURE_1D:
        tex.tex_image_1d(target, 0, fmt, w, 0, pf, gl.FLOAT, data((w, elems)))
    elif target == gl.TEXTURE_3D:
        tex.tex_image_3d(target, 0, fmt, w, h, d, 0, pf, gl.FLOAT, data((d, h, w, elems)))
    else:
        tex.tex_image_2d(target, 0, fmt, w, h, 0, pf, gl.FLOAT, data((h, w, elems)))
    assert tex.is_complete()
    return tex


def make_attrs(rng, n=N):
    """COL0 / COL1 / FOGC and eight texture coordinate sets, special values included."""
    attrs = {}
    for k in ("COL0", "COL1"):
        v = rng.uniform(-0.5, 1.5, (n, 4)).astype(np.float32)
        v[rng.random((n, 4)) < 0.1] = np.float32(np.nan)
        v[rng.random((n, 4)) < 0.05] = np.float32(-0.0)
        attrs[k] = v
    attrs["FOGC"] = rng.uniform(-1, 4, (n, 4)).astype(np.float32)
    for u in range(8):
        tc = rng.uniform(-2.0, 3.0, (n, 4)).astype(np.float32)
        tc[:, 3] = rng.choice([1.0, 1.0, 0.5, 2.0, -1.5, 0.0, -0.0, 3.0], n)
        sp = rng.random((n, 4)) < 0.03
        tc[sp] = rng.choice(SPECIAL, size=int(sp.sum()))
        attrs[f"TEX{u}"] = tc
    return attrs


def make_frags(attrs, lod=None):
    n = attrs["COL0"].shape[0]
    z = np.zeros(n, np.int32)
    return Fragments(z, z, np.zeros(n, np.float32), z, np.ones(n, bool), dict(attrs),
                     dict(lod or {}))


_NAME = re.compile(r"(?<![\w.])(te_\w+|c_\d|col_\d|ff|dcf|fog_p)\b")


def run_lanes(stages, attrs):
    """Compile the stages' lanes into one loop kernel (lane j's locals and data renamed to
    ``j``'s own) and run it over ``attrs``; float32 (J, N, 4)."""
    from gpuemu.pipeline.lanes import indent, merge_env

    env = merge_env(*[s.lane.env for s in stages])

    def rename(j, text):
        return _NAME.sub(lambda m: m.group(1) if m.group(1) in env else f"L{j}_{m.group(1)}",
                         text)

    inputs = sorted({name for s in stages for name in s.lane.inputs})
    setup, body, args, values = [], [], [], []
    for j, s in enumerate(stages):
        setup += [rename(j, x) for x in s.lane.setup]
        body += [rename(j, x) for x in s.lane.body]
        body += [f"out[{j}, i, {k}] = {rename(j, f'col_{k}')}" for k in range(4)]
        for a in s.lane.args:
            args.append(rename(j, a))
            values.append(s.values[a])
    attr_names = sorted({name[2:].rsplit("_", 1)[0] for name in inputs})
    loads = []
    for name in inputs:
        attr, c = name[2:].rsplit("_", 1)
        loads.append(f"{name} = A_{attr}[i, {c}]")
    src = [f"def kernel({', '.join([f'A_{a}' for a in attr_names] + args + ['out'])}):"]
    src += indent(setup, 1) + ["    for i in range(out.shape[1]):"]
    src += indent(loads + body, 2)
    ns = dict(env)
    exec("\n".join(src) + "\n", ns)
    fn = numba.njit(fastmath=False, error_model="numpy")(ns["kernel"])
    n = attrs["COL0"].shape[0]
    out = np.zeros((len(stages), n, 4), np.float32)
    fn(*[np.ascontiguousarray(attrs[a]) for a in attr_names], *values, out)
    return out


def staged(units, textures, attrs, fog=None, csum=False, lod=None):
    # texenv._lookup divides by q = 0 without silencing NumPy's warning (the lane is IEEE)
    with np.errstate(all="ignore"):
        return texenv.texenv_shade(make_frags(attrs, lod), units, textures,
                                   fog or FogState(), csum)


def tex_unit(mode, target=gl.TEXTURE_2D, **kw):
    u = TexUnitState(enabled_targets=frozenset({target}), mode=mode, **kw)
    return u


def check(cases, attrs):
    """cases: list of (units, textures[, fog, color_sum]); one kernel for all of them."""
    cases = [tuple(c) + (None, False)[len(c) - 2:] for c in cases]
    stages = [texenv_lane.texenv_stage(units, textures, fog or FogState(), csum, False)
              for units, textures, fog, csum in cases]
    got = run_lanes(stages, attrs)
    for j, (units, textures, fog, csum) in enumerate(cases):
        want = staged(units, textures, attrs, fog, csum)
        assert same_bits(got[j], want), (j, [(u.mode, u.combine_rgb) for u in units])
    return stages


LEGACY = (gl.REPLACE, gl.MODULATE, gl.DECAL, gl.BLEND, gl.ADD)


@pytest.fixture
def generic_lookups(monkeypatch):
    """Every lookup through the generic sampler (a call: the lanes compile several times
    faster than with printed lookups, whose bits are the same, tests/gpuemu/texture/
    test_codegen.py; test_lookups_of_every_target_and_sampler_kind prints them)."""
    from gpuemu.texture import codegen

    monkeypatch.setattr(codegen, "sampler_key", lambda *a, **k: None)


@pytest.mark.parametrize("mode", LEGACY, ids=[gl.name(m) for m in LEGACY])
def test_legacy_functions_every_base_format(mode, generic_lookups):
    """Tables 3.22 / 3.23 for every base format, on float textures with special values,
    signed and unsigned 8-bit textures."""
    rng = np.random.default_rng(11 + mode)
    attrs = make_attrs(rng)
    cases = []
    for k, base in enumerate(FORMATS):
        fmts = FORMATS[base]
        fmt = fmts[(k + mode) % len(fmts)]
        filt = (gl.LINEAR,) * 2 if (k + mode) % 3 == 0 else (gl.NEAREST,) * 2
        u = tex_unit(mode)
        u.set_env_color(*rng.random(4))
        cases.append(([u], {0: make_texture(rng, fmt, filters=filt)}))
    check(cases, attrs)


def _combine_units(rng, k):
    """Unit 0 a random legacy unit (so that PREVIOUS differs from PRIMARY_COLOR), unit 1
    COMBINE with the k-th function pair, sources and operands cycled, a random scale."""
    rgb_funcs = (gl.REPLACE, gl.MODULATE, gl.ADD, gl.ADD_SIGNED, gl.INTERPOLATE, gl.SUBTRACT,
                 gl.DOT3_RGB, gl.DOT3_RGBA)
    a_funcs = (gl.REPLACE, gl.MODULATE, gl.ADD, gl.ADD_SIGNED, gl.INTERPOLATE, gl.SUBTRACT)
    sources = (gl.TEXTURE, gl.CONSTANT, gl.PRIMARY_COLOR, gl.PREVIOUS, gl.TEXTURE0,
               gl.TEXTURE2, gl.TEXTURE3, gl.TEXTURE7)
    ops_rgb = (gl.SRC_COLOR, gl.ONE_MINUS_SRC_COLOR, gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    ops_a = (gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    u0 = tex_unit(LEGACY[k % 5])
    u0.set_env_color(*rng.random(4))
    u1 = tex_unit(gl.COMBINE, combine_rgb=rgb_funcs[k % 8], combine_alpha=a_funcs[k % 6],
                  source_rgb=tuple(sources[(k + 3 * i) % 8] for i in range(3)),
                  source_alpha=tuple(sources[(k * 5 + 2 + i) % 8] for i in range(3)),
                  operand_rgb=tuple(ops_rgb[(k + i) % 4] for i in range(3)),
                  operand_alpha=tuple(ops_a[(k // 2 + i) % 2] for i in range(3)),
                  rgb_scale=float(rng.choice([1.0, 2.0, 4.0])),
                  alpha_scale=float(rng.choice([1.0, 2.0, 4.0])))
    u1.set_env_color(*rng.random(4))
    return u0, u1


def test_combine_every_function_source_operand_and_the_crossbar(generic_lookups):
    """Table 3.24 for every RGB and alpha function, Tables 3.25 / 3.26 for every source
    (the crossbar to a texturing unit, a unit with mode NONE, an incomplete texture and a
    disabled unit) and operand, with scales."""
    rng = np.random.default_rng(12)
    attrs = make_attrs(rng)
    t0 = make_texture(rng, gl.RGBA_FLOAT32_ATI)
    t1 = make_texture(rng, gl.SIGNED_RGBA8_NV, filters=(gl.LINEAR,) * 2)
    t2 = make_texture(rng, gl.LUMINANCE8_ALPHA8)            # unit 2: mode NONE, read by crossbar
    t3 = Texture(gl.TEXTURE_2D)                              # unit 3: incomplete
    t3.tex_image_2d(gl.TEXTURE_2D, 0, gl.RGBA8, 2, 2, 0, gl.RGBA, gl.FLOAT,
                    np.ones((2, 2, 4), np.float32))
    cases = []
    for k in range(24):
        u0, u1 = _combine_units(rng, k)
        u2 = tex_unit(gl.NONE)
        u3 = tex_unit(gl.MODULATE)
        # unit 7 (TEXTURE7) has no target: reads (0, 0, 0, 0)
        units = [u0, u1, u2, u3] + [TexUnitState() for _ in range(4)]
        cases.append((units, {0: t0, 1: t1, 2: t2, 3: t3}))
    check(cases, attrs)


SAMPLERS = [
    # (target, format, size, filters, wraps): printed lookups (u8 and float32 storage) ...
    (gl.TEXTURE_1D, gl.RGBA8, (8, 1, 1), (gl.LINEAR,) * 2, (gl.CLAMP,) * 3),
    (gl.TEXTURE_2D, gl.RGB8, (4, 4, 1), (gl.LINEAR,) * 2, (gl.CLAMP_TO_EDGE, gl.REPEAT,
                                                           gl.REPEAT)),
    (gl.TEXTURE_2D, gl.RGBA_FLOAT32_ATI, (2, 8, 1), (gl.NEAREST,) * 2,
     (gl.MIRRORED_REPEAT, gl.CLAMP_TO_BORDER, gl.REPEAT)),
    (gl.TEXTURE_3D, gl.LUMINANCE8_ALPHA8, (2, 2, 4), (gl.LINEAR,) * 2,
     (gl.REPEAT, gl.MIRRORED_REPEAT, gl.CLAMP_TO_EDGE)),
    (gl.TEXTURE_RECTANGLE_NV, gl.RGBA8, (6, 3, 1), (gl.NEAREST, gl.LINEAR),
     (gl.CLAMP_TO_EDGE,) * 3),
    # ... and the generic sampler: cube maps (lambda 0 even when mipmapped would matter)
    (gl.TEXTURE_CUBE_MAP, gl.RGBA8, (4, 4, 1), (gl.LINEAR, gl.NEAREST), (gl.CLAMP_TO_EDGE,) * 3),
]


def test_lookups_of_every_target_and_sampler_kind():
    rng = np.random.default_rng(13)
    attrs = make_attrs(rng)
    cases = []
    units, textures = [], {}
    for u, (target, fmt, size, filt, wraps) in enumerate(SAMPLERS):
        tex = make_texture(rng, fmt, target, size, filt, wraps, specials=False)
        if u == 2:
            tex.tex_parameter(gl.TEXTURE_BORDER_VALUES_NV, [0.25, -0.5, 2.0, 0.75])
        textures[u] = tex
        units.append(tex_unit(gl.MODULATE if u % 2 else gl.ADD, target))
        cases.append(([tex_unit(gl.REPLACE, target)], {0: tex}))
    # every unit in one chain too, and with color sum and the three fog modes
    cases.append((units, textures))
    for mode in (gl.LINEAR, gl.EXP, gl.EXP2):
        fog = FogState(enabled=True, mode=mode, density=0.7, start=0.5, end=3.0,
                       color=(0.9, 0.1, 0.4, 1.0))
        cases.append((units, textures, fog, mode != gl.EXP))
    stages = check(cases, attrs)
    kinds = [s.lane.key[1].lookups[0][3] for s in stages[:len(SAMPLERS)]]
    assert [k is None for k in kinds] == [False] * 5 + [True]      # the cube map: generic


def test_depth_texture_compare_through_the_generic_sampler(generic_lookups):
    rng = np.random.default_rng(14)
    attrs = make_attrs(rng)
    tex = Texture(gl.TEXTURE_2D)
    for p, v in ((gl.TEXTURE_MIN_FILTER, gl.LINEAR), (gl.TEXTURE_MAG_FILTER, gl.LINEAR),
                 (gl.TEXTURE_COMPARE_MODE, gl.COMPARE_R_TO_TEXTURE),
                 (gl.TEXTURE_COMPARE_FUNC, gl.GEQUAL), (gl.DEPTH_TEXTURE_MODE, gl.INTENSITY)):
        tex.tex_parameter(p, v)
    tex.tex_image_2d(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT24, 4, 4, 0, gl.DEPTH_COMPONENT,
                     gl.FLOAT, rng.random((4, 4, 1)).astype(np.float32))
    stages = check([([tex_unit(gl.MODULATE)], {0: tex}),
                    ([tex_unit(gl.BLEND)], {0: tex})], attrs)
    assert stages[0].lane.key[1].lookups[0][3] is None


def test_lambda_cannot_change_the_lookups_the_lane_makes_without_it():
    """Where lod_matters is False the staged engine's lambda (any value) gives the lookup of
    no lambda: the lane passes none."""
    rng = np.random.default_rng(15)
    attrs = make_attrs(rng)
    units, textures = [], {}
    for u, filt in enumerate(((gl.NEAREST,) * 2, (gl.LINEAR,) * 2)):
        tex = make_texture(rng, gl.RGBA8, filters=filt, specials=False)
        tex.tex_parameter(gl.TEXTURE_MIN_LOD, -2.0)
        assert not tex.lod_matters
        textures[u] = tex
        units.append(tex_unit(gl.MODULATE))
    with np.errstate(over="ignore"):            # the largest special values overflow to inf
        lod = {u: rng.choice(SPECIAL, N).astype(np.float32) * F32(3) for u in textures}
    got = run_lanes([texenv_lane.texenv_stage(units, textures, FogState(), False, False)],
                    attrs)
    assert same_bits(got[0], staged(units, textures, attrs, lod=lod))
    assert same_bits(got[0], staged(units, textures, attrs))


@pytest.mark.parametrize("filters,why", [
    ((gl.LINEAR_MIPMAP_LINEAR, gl.LINEAR), "a mipmap filter"),
    ((gl.NEAREST, gl.LINEAR), "different minification and magnification filters")])
def test_lambda_keeps_the_draw_staged(filters, why):
    rng = np.random.default_rng(16)
    tex = make_texture(rng, gl.RGBA8, size=(1, 1, 1), filters=filters, specials=False)
    with pytest.raises(Unsupported, match=f"mipmapped texturing: lambda.*{why}"):
        texenv_lane.texenv_stage([tex_unit(gl.MODULATE)], {0: tex}, FogState(), False, False)
    # a unit that does not texture (NONE), or whose colour nothing reads, needs no lambda
    st = texenv_lane.texenv_stage([tex_unit(gl.NONE)], {0: tex}, FogState(), False, False)
    assert st.lane.key == ("conventional", "", None)


def test_key_holds_the_code_and_not_the_data():
    rng = np.random.default_rng(17)
    ta = make_texture(rng, gl.RGBA8, filters=(gl.LINEAR,) * 2, specials=False)
    tb = make_texture(rng, gl.RGBA8, filters=(gl.LINEAR,) * 2, specials=False)

    def key(units, tex, **kw):
        return texenv_lane.texenv_stage(units, {0: tex}, FogState(), False, False).lane.key

    a = tex_unit(gl.COMBINE, combine_rgb=gl.INTERPOLATE, rgb_scale=2.0)
    b = tex_unit(gl.COMBINE, combine_rgb=gl.INTERPOLATE, rgb_scale=4.0, alpha_scale=2.0)
    b.set_env_color(0.1, 0.2, 0.3, 0.4)
    assert key([a], ta) == key([b], tb)            # scales, env colour, texels: data
    assert key([a], ta) != key([tex_unit(gl.COMBINE, combine_rgb=gl.ADD)], ta)
    c = tex_unit(gl.COMBINE, combine_rgb=gl.INTERPOLATE,
                 operand_rgb=(gl.SRC_COLOR, gl.SRC_ALPHA, gl.SRC_ALPHA))
    assert key([a], ta) != key([c], ta)
    d = tex_unit(gl.COMBINE, combine_rgb=gl.INTERPOLATE,
                 source_rgb=(gl.TEXTURE, gl.PRIMARY_COLOR, gl.CONSTANT))
    assert key([a], ta) != key([d], ta)
    tn = make_texture(rng, gl.RGBA8, filters=(gl.NEAREST,) * 2, specials=False)
    tl = make_texture(rng, gl.LUMINANCE8, filters=(gl.LINEAR,) * 2, specials=False)
    assert key([a], ta) != key([a], tn) != key([a], tl)


def test_invalid_state_is_left_to_the_staged_engine():
    tex = make_texture(np.random.default_rng(18), gl.RGBA8, specials=False)
    with pytest.raises(Unsupported, match="decal_undefined"):
        texenv_lane.texenv_stage([tex_unit(gl.DECAL)], {0: make_texture(
            np.random.default_rng(1), gl.LUMINANCE8, specials=False)}, FogState(), False,
            False, decal_undefined="error")
    bad = tex_unit(gl.MODULATE, rgb_scale=3.0)
    with pytest.raises(Unsupported, match="RGB_SCALE"):
        texenv_lane.texenv_stage([bad], {0: tex}, FogState(), False, False)
