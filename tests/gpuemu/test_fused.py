"""The fused engine (gpuemu.pipeline.fused) gives the staged engine's framebuffer bits.

Compared bit for bit (colour, depth, stencil, the draw counters): every golden scene (the
celproj renders and the Context command sequences of tests/golden/cases.py), the shipped
programs as the celproj paths run them, and hypothesis-generated pipeline states (random
overlapping triangles, blend / depth / stencil / alpha / scissor / logic op / colour mask /
polygon offset / stipple / fog / colour sum state and framebuffer formats).

Draw states the fused engine cannot serve run staged (the draw statistics say why); where a
state is meant to be fused, the test also checks that it was.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from gpuemu import Context, gl

from ..golden.cases import CASES, _context_image, _render

RENDERS = [c for c in CASES if c["settings"]["kind"] == "render"]
SCENES = [c for c in CASES if c["settings"]["kind"] == "context"]
#: (path, model) whose fragment stage the fused engine runs (the others fall back, and say so)
FUSED = {("geforce3", m) for m in ("ea", "emission", "absorption", "mip")} | \
    {("radeon8500", m) for m in ("ea", "emission", "absorption", "mip")} | {("float", "ea")}


def same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f":
        return a.shape == b.shape and np.array_equal(a.view(np.uint32 if a.itemsize == 4
                                                            else np.uint64),
                                                     b.view(np.uint32 if b.itemsize == 4
                                                            else np.uint64))
    return np.array_equal(a, b)


@pytest.mark.parametrize("case", RENDERS, ids=[c["name"] for c in RENDERS])
def test_golden_renders(case):
    import celproj
    from celproj.mesh import generators

    from ..golden.cases import MESHES

    s = dict(case["settings"])
    staged = _render(s)
    s["engine"] = "fused"
    fused = _render(s)
    assert same_bits(staged, fused), case["name"]
    if (s["path"], s["model"]) in FUSED and "offset" not in s:
        mesh = MESHES[s["mesh"]](generators)
        r = celproj.render(mesh, size=tuple(s["size"]), path=s["path"], model=s["model"],
                           view=tuple(s["view"]), table_size=s["table_size"],
                           engine="fused", edge_fix=s["edge_fix"], progress=False)
        assert set(r.stats["engines"]) == {"fused"}, r.stats["engines"]


@pytest.mark.parametrize("case", SCENES, ids=[c["name"] for c in SCENES])
def test_golden_context_scenes(case):
    s = case["settings"]
    assert same_bits(_context_image(s, "numba"), _context_image(s, "fused")), case["name"]


# ------------------------------------------------------------------ generated states
def _fog(ctx, mode):
    ctx.Enable(gl.FOG)
    ctx.Fogf(gl.FOG_MODE, mode)
    ctx.Fogfv(gl.FOG_COLOR, [0.9, 0.1, 0.4, 1.0])
    ctx.Fogf(gl.FOG_START, 0.5)
    ctx.Fogf(gl.FOG_END, 3.0)
    ctx.Fogf(gl.FOG_DENSITY, 0.7)


#: State recipes: each changes the fused kernel's code (its cache key), so the test compiles
#: one kernel per recipe; the geometry, colours and constants drawn by hypothesis are data.
RECIPES = {
    "over": dict(blend=(gl.FUNC_ADD, gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)),
    "premultiplied_over_depth": dict(blend=(gl.FUNC_ADD, gl.ONE, gl.ONE_MINUS_SRC_ALPHA),
                                     depth=gl.LEQUAL),
    "add_constant": dict(blend=(gl.FUNC_ADD, gl.CONSTANT_COLOR, gl.ONE_MINUS_CONSTANT_ALPHA)),
    "subtract_saturate": dict(blend=(gl.FUNC_REVERSE_SUBTRACT, gl.SRC_ALPHA_SATURATE,
                                     gl.DST_COLOR)),
    "max_masked": dict(blend=(gl.MAX, gl.ONE, gl.ONE), mask=(True, False, True, True)),
    "depth_less_offset": dict(depth=gl.LESS, offset=True, cull=gl.BACK),
    "depth_greater_nowrite": dict(depth=gl.GREATER, depth_mask=False, clear_depth=0.0),
    "stencil": dict(stencil=(gl.NOTEQUAL, gl.INCR_WRAP, gl.DECR, gl.INVERT), depth=gl.LESS),
    "alpha_scissor": dict(alpha=gl.GEQUAL, scissor=True),
    "logic_xor_stipple": dict(logic=gl.XOR, stipple=True),
    "fog_linear_colorsum": dict(fog=gl.LINEAR, color_sum=True),
    "fog_exp2_flat": dict(fog=gl.EXP2, flat=True, cull=gl.FRONT),
    "float_buffer_over": dict(color="float32", blend=(gl.FUNC_ADD, gl.ONE,
                                                      gl.ONE_MINUS_SRC_ALPHA), fog=gl.EXP),
    "two_sided_lighting": dict(lighting=True, depth=gl.LESS),
    "early_depth": dict(early=True, depth=gl.LEQUAL, blend=(gl.FUNC_ADD, gl.SRC_ALPHA,
                                                            gl.ONE_MINUS_SRC_ALPHA)),
}


def _scene(engine, recipe, seed, n_tris, w, h, values):
    r = RECIPES[recipe]
    rng = np.random.default_rng(seed)
    ctx = Context(w, h, color=r.get("color", "rgba8"), depth=True, stencil=True,
                  engine=engine, strict=True, early_depth_test=r.get("early", False))
    ctx.ClearColor(*values["clear"])
    if "clear_depth" in r:
        ctx.ClearDepth(r["clear_depth"])
    ctx.ClearStencil(3)
    ctx.Clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT | gl.STENCIL_BUFFER_BIT)
    if "blend" in r:
        eq, sf, df = r["blend"]
        ctx.Enable(gl.BLEND)
        ctx.BlendEquation(eq)
        ctx.BlendFunc(sf, df)
        ctx.BlendColor(*values["const"])
    if "depth" in r:
        ctx.Enable(gl.DEPTH_TEST)
        ctx.DepthFunc(r["depth"])
        ctx.DepthMask(r.get("depth_mask", True))
    if "mask" in r:
        ctx.ColorMask(*r["mask"])
    if r.get("offset"):
        ctx.Enable(gl.POLYGON_OFFSET_FILL)
        ctx.PolygonOffset(values["factor"], values["units"])
    if "cull" in r:
        ctx.Enable(gl.CULL_FACE)
        ctx.CullFace(r["cull"])
    if "stencil" in r:
        func, sfail, zfail, zpass = r["stencil"]
        ctx.Enable(gl.STENCIL_TEST)
        ctx.StencilFunc(func, values["sref"], 0xFF)
        ctx.StencilOp(sfail, zfail, zpass)
    if "alpha" in r:
        ctx.Enable(gl.ALPHA_TEST)
        ctx.AlphaFunc(r["alpha"], values["aref"])
    if r.get("scissor"):
        ctx.Enable(gl.SCISSOR_TEST)
        ctx.Scissor(2, 3, w - 5, h - 7)
    if "logic" in r:
        ctx.Enable(gl.COLOR_LOGIC_OP)
        ctx.LogicOp(r["logic"])
    if r.get("stipple"):
        ctx.Enable(gl.POLYGON_STIPPLE)
        ctx.PolygonStipple(np.asarray(values["stipple"], np.uint8))
    if "fog" in r:
        _fog(ctx, r["fog"])
    if r.get("color_sum"):
        ctx.Enable(gl.COLOR_SUM)
    if r.get("flat"):
        ctx.ShadeModel(gl.FLAT)
    if r.get("lighting"):
        # two-sided lighting: back-facing triangles take the back colours (BFC0 / BFC1)
        ctx.Enable(gl.LIGHTING)
        ctx.Enable(gl.LIGHT0)
        ctx.Lightfv(gl.LIGHT0, gl.POSITION, [0.3, 0.5, 1.0, 0.0])
        ctx.Lightfv(gl.LIGHT0, gl.DIFFUSE, [0.9, 0.7, 0.5, 1.0])
        ctx.Lightfv(gl.LIGHT0, gl.SPECULAR, [0.6, 0.6, 0.6, 1.0])
        ctx.LightModeliv(gl.LIGHT_MODEL_TWO_SIDE, [1])
        ctx.Materialfv(gl.BACK, gl.DIFFUSE, [0.2, 0.8, 0.3, 1.0])
        ctx.Materialfv(gl.FRONT_AND_BACK, gl.SPECULAR, [0.5, 0.5, 0.5, 1.0])
        ctx.Materialfv(gl.FRONT_AND_BACK, gl.SHININESS, [12.0])
    pos = rng.uniform(-1.3, 1.3, (3 * n_tris, 4)).astype(np.float32)
    pos[:, 3] = rng.uniform(0.4, 2.0, 3 * n_tris)
    pos[:, 2] = rng.uniform(-1.2, 1.2, 3 * n_tris) * pos[:, 3]
    col = rng.uniform(-0.3, 1.3, (3 * n_tris, 4)).astype(np.float32)
    sec = rng.uniform(-0.3, 1.3, (3 * n_tris, 4)).astype(np.float32)
    fogc = rng.uniform(-1, 4, (3 * n_tris,)).astype(np.float32)
    stats = []
    for k in range(0, 3 * n_tris, 3 * max(1, n_tris // 3)):      # several draws
        sl = slice(k, k + 3 * max(1, n_tris // 3))
        nrm = {2: rng.normal(size=(pos[sl].shape[0], 3)).astype(np.float32)} \
            if r.get("lighting") else None
        stats.append(ctx.draw(gl.TRIANGLES, pos[sl], color=col[sl], secondary_color=sec[sl],
                              fog_coord=fogc[sl], attribs=nrm))
    fb = ctx.framebuffer
    return fb, stats, ctx


_values = st.fixed_dictionaries({
    "clear": st.tuples(*[st.floats(0, 1, width=32)] * 4),
    "const": st.tuples(*[st.floats(-0.5, 1.5, width=32)] * 4),
    "factor": st.sampled_from([-2.0, 0.0, 1.0, 3.5]),
    "units": st.sampled_from([-4.0, 0.0, 1.0, 50.0]),
    "sref": st.integers(0, 6),
    "aref": st.floats(0, 1, width=32),
    "stipple": st.lists(st.integers(0, 255), min_size=128, max_size=128),
})


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(recipe=st.sampled_from(sorted(RECIPES)), seed=st.integers(0, 2 ** 16),
       n_tris=st.integers(1, 40), w=st.integers(1, 70), h=st.integers(1, 50), values=_values)
def test_generated_states(recipe, seed, n_tris, w, h, values):
    a, sa, _ = _scene("numba", recipe, seed, n_tris, w, h, values)
    b, sb, _ = _scene("fused", recipe, seed, n_tris, w, h, values)
    assert same_bits(a.color, b.color), recipe
    assert same_bits(a.depth, b.depth), recipe
    assert same_bits(a.stencil, b.stencil), recipe
    for x, y in zip(sa, sb):
        assert y.engine == "fused" or not y.fragments, (recipe, y.fallback)
        assert x.fragments == y.fragments and x.killed == y.killed, recipe
        assert x.blended == y.blended and x.written == y.written, recipe
        assert x.counters == y.counters, recipe


def test_every_recipe_is_exercised_and_fused():
    """Each recipe renders something and runs fused (no silent fallback)."""
    vals = {"clear": (0.1, 0.2, 0.3, 0.4), "const": (0.3, 0.6, 0.9, 0.5), "factor": 1.0,
            "units": 1.0, "sref": 2, "aref": 0.4, "stipple": [0x5A, 0xC3] * 64}
    for recipe in RECIPES:
        a, sa, _ = _scene("numba", recipe, 7, 30, 48, 40, vals)
        b, sb, ctx = _scene("fused", recipe, 7, 30, 48, 40, vals)
        assert same_bits(a.color, b.color) and same_bits(a.depth, b.depth), recipe
        assert same_bits(a.stencil, b.stencil), recipe
        assert sum(s.fragments for s in sb) > 0, recipe
        assert set(ctx.engine_draws) == {"fused"}, (recipe, ctx.engine_draws)


def test_fallback_is_reported():
    ctx = Context(16, 16, engine="fused")
    ctx.PolygonMode(gl.FRONT_AND_BACK, gl.LINE)
    st_ = ctx.draw(gl.TRIANGLES, np.array([[-1, -1], [1, -1], [0, 1]], np.float32))
    assert st_.engine == "numba" and "PolygonMode" in st_.fallback
    ctx.PolygonMode(gl.FRONT_AND_BACK, gl.FILL)
    st_ = ctx.draw(gl.TRIANGLES, np.array([[-1, -1], [1, -1], [0, 1]], np.float32))
    assert st_.engine == "fused" and st_.fallback == ""
    assert ctx.engine_draws == {"numba (PolygonMode POINT / LINE)": 1, "fused": 1}


# ------------------------------------------------------------------ ARB fragment programs
def _arb_scene(engine, text, seed, n_tris, w, h, color, lod=False):
    from .arbfp._textures import mipmapped_2d, unit_textures
    from .arbfp.strategies import UNIT_TARGETS

    rng = np.random.default_rng(seed)
    ctx = Context(w, h, color=color, depth=True, engine=engine, strict=True)
    ctx.ClearColor(0.1, 0.2, 0.3, 0.4)
    ctx.Clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT)
    ctx.Enable(gl.DEPTH_TEST)
    texs = unit_textures()
    if lod:
        texs[4] = mipmapped_2d()            # lambda from the derivatives: runs staged
    else:
        for t in texs.values():             # no mipmap, one filter: lambda does not matter
            t.tex_parameter(gl.TEXTURE_MAG_FILTER, t.min_filter)
    targets = {u: getattr(gl, f"TEXTURE_{UNIT_TARGETS[u]}" if UNIT_TARGETS[u] != "CUBE"
                          else "TEXTURE_CUBE_MAP") for u in UNIT_TARGETS}
    targets[4] = gl.TEXTURE_2D
    for u, tex in texs.items():
        name = int(ctx.GenTextures(1)[0])
        ctx.ActiveTexture(gl.TEXTURE0 + u)
        ctx.BindTexture(targets[u], name)
        ctx.textures[name] = tex
    ctx.ActiveTexture(gl.TEXTURE0)
    pid = int(ctx.GenProgramsARB(1)[0])
    ctx.BindProgramARB(gl.FRAGMENT_PROGRAM_ARB, pid)
    ctx.ProgramStringARB(gl.FRAGMENT_PROGRAM_ARB, gl.PROGRAM_FORMAT_ASCII_ARB, len(text), text)
    for i in range(8):
        ctx.ProgramEnvParameter4fvARB(gl.FRAGMENT_PROGRAM_ARB, i, rng.uniform(-2, 2, 4))
        ctx.ProgramLocalParameter4fvARB(gl.FRAGMENT_PROGRAM_ARB, i, rng.uniform(-2, 2, 4))
    ctx.Enable(gl.FRAGMENT_PROGRAM_ARB)
    n = 3 * n_tris
    pos = rng.uniform(-1.3, 1.3, (n, 4)).astype(np.float32)
    pos[:, 3] = rng.uniform(0.4, 2.0, n)
    pos[:, 2] = rng.uniform(-1.2, 1.2, n) * pos[:, 3]
    tc = {u: rng.uniform(-0.5, 1.5, (n, 4)).astype(np.float32) for u in range(5)}
    stats = [ctx.draw(gl.TRIANGLES, pos, color=rng.uniform(-0.3, 1.3, (n, 4)).astype(np.float32),
                      secondary_color=rng.uniform(0, 1, (n, 4)).astype(np.float32),
                      fog_coord=rng.uniform(-1, 4, n).astype(np.float32), texcoord=tc)]
    return ctx.framebuffer, stats


TEX_PROGRAM = """!!ARBfp1.0
TEMP a, b;
TEX a, fragment.texcoord[0], texture[0], 2D;
TXP b, fragment.texcoord[1], texture[1], 3D;
MAD a, a, b.x, fragment.color;
LRP a, b.w, a, fragment.color.secondary;
TEX b, fragment.texcoord[2], texture[2], 1D;
MUL result.color, a, b.w;
END
"""
LOD_PROGRAM = """!!ARBfp1.0
TEMP a;
TXB a, fragment.texcoord[4], texture[4], 2D;
MUL result.color, a, fragment.color;
END
"""


@pytest.mark.parametrize("color", ["rgba8", "float32"])
def test_arb_fragment_program_with_textures(color):
    a, sa = _arb_scene("numba", TEX_PROGRAM, 3, 30, 40, 36, color)
    b, sb = _arb_scene("fused", TEX_PROGRAM, 3, 30, 40, 36, color)
    assert sb[0].engine == "fused", sb[0].fallback
    assert sa[0].fragments > 100
    assert same_bits(a.color, b.color) and same_bits(a.depth, b.depth)
    assert sa[0].counters == sb[0].counters


def test_arb_fragment_program_needing_lambda_runs_staged_and_says_why():
    a, sa = _arb_scene("numba", LOD_PROGRAM, 4, 20, 32, 30, "rgba8", lod=True)
    b, sb = _arb_scene("fused", LOD_PROGRAM, 4, 20, 32, 30, "rgba8", lod=True)
    assert sb[0].engine == "numba" and "lambda" in sb[0].fallback
    assert same_bits(a.color, b.color) and sa[0].fragments > 100


@settings(max_examples=30, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data(), seed=st.integers(0, 2 ** 16), n_tris=st.integers(1, 12))
def test_generated_arb_fragment_programs(data, seed, n_tris):
    from gpuemu.arbfp.formatter import format_program

    from .arbfp.strategies import programs

    text = format_program(data.draw(programs(tex=True)))
    a, sa = _arb_scene("numba", text, seed, n_tris, 17, 13, "float32")
    b, sb = _arb_scene("fused", text, seed, n_tris, 17, 13, "float32")
    assert same_bits(a.color, b.color), text
    assert same_bits(a.depth, b.depth), text
    for x, y in zip(sa, sb):
        # only the cube-map unit, which has no complete texture, sends a program staged
        assert y.engine == "fused" or not y.fragments or \
            "texture image unit 3" in y.fallback, (text, y.fallback)
        assert x.fragments == y.fragments and x.counters == y.counters, text
