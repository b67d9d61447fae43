"""What the emulator leaves out: every compiled stage generates code only for the state a scene
uses (docs/architecture.md, "What the emulator leaves out").

Each test states, from the GL state or the program text alone, what must be absent from the
generated source (or which kernel must not run), so a regression that computes unused work
again fails here. Most tests inspect generated source and compile nothing; the few that run
kernels use tiny inputs.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from gpuemu import Context, afs, gl, programs, rc, ts, vp
from gpuemu.afs import compiler as afs_compiler
from gpuemu.arbfp import assemble as arbfp_assemble
from gpuemu.arbfp import compiler as fp_compiler
from gpuemu.pipeline import fragment_ops, lighting, texgen
from gpuemu.pipeline.framebuffer import Framebuffer
from gpuemu.pipeline.state import FragmentOpsState
from gpuemu.rc.compiler import generate_source as rc_source
from gpuemu.ts.compiler import kernel_source as ts_source
from gpuemu.ts.consistency import analyse
from gpuemu.ts.plan import build_plan
from gpuemu.vp.compiler import generate_source as vp_source

from tests.gpuemu.ts.helpers import const_texture, ramp_2d


# ------------------------------------------------------------------ vertex program compiler
VP_TEXT = """!!VP1.0
DP4 o[HPOS].x, c[0], v[OPOS];
DP4 o[HPOS].y, c[1], v[OPOS];
DP4 o[HPOS].z, c[2], v[OPOS];
DP4 o[HPOS].w, c[3], v[OPOS];
MUL R1, v[COL0], c[8];
ADD o[COL0], R1, c[9];
MOV o[TEX0], v[TEX0];
END
"""


def test_vp_hpos_only_kernel_has_no_colour_or_texture_work():
    prog = vp.assemble(VP_TEXT).program
    hpos, col0, tex0 = (vp.ir.OUTPUT_INDEX[k] for k in ("HPOS", "COL0", "TEX0"))
    src, attribs, outputs = vp_source(prog, consumed_outputs=[hpos])
    generated = sorted(int(m) for m in re.findall(r"# (\d+): ", src))
    assert generated == [0, 1, 2, 3]        # the four DP4s; MUL/ADD feed COL0, MOV feeds TEX0
    assert attribs == (0,) and outputs == (hpos,)
    assert "v3" not in src and "v8" not in src and "c8_" not in src and "c9_" not in src
    assert "R1_" not in src and f"o{col0}" not in src and f"o{tex0}" not in src
    # asking for COL0 too brings back exactly the MUL and the ADD (v[COL0] is attribute 3)
    src2, attribs2, _ = vp_source(prog, consumed_outputs=[hpos, col0])
    assert sorted(int(m) for m in re.findall(r"# (\d+): ", src2)) == [0, 1, 2, 3, 4, 5]
    assert attribs2 == (0, 3)


def test_vp_write_mask_components_not_consumed_are_not_computed():
    prog = vp.assemble("!!VP1.0\nMOV o[HPOS], v[OPOS];\nDP4 R0.x, c[0], v[OPOS];\n"
                       "MUL R0.yzw, v[OPOS], c[1];\nMOV o[COL0].x, R0.x;\nEND\n").program
    src, _, _ = vp_source(prog, consumed_outputs=[0, vp.ir.OUTPUT_INDEX["COL0"]])
    # the MUL writes R0.yzw, which nothing consumed reads
    assert "# 2:" not in src and "c1_" not in src


# ------------------------------------------------------------------ register combiners
RC_TWO_STAGES = """!!RC1.0
{ rgb { spare0 = tex0 * col0; spare1 = tex1 * col1; } }
{ rgb { spare0 = spare0 * tex2; } }
out.rgb = spare0;
out.a = unsigned_invert(zero);
"""


def test_rc_two_stages_generate_two_stages_and_only_read_registers():
    prog = rc.assemble(RC_TWO_STAGES).program
    present = ("col0", "col1", "tex0", "tex1", "tex2", "tex3", "fog")
    src, _ = rc_source(prog, False, present)
    stages = re.findall(r"# general combiner stage (\d+)", src)
    assert stages == ["0", "1"]             # nothing for stages 2..7
    # spare1 = tex1 * col1 reaches no output: neither its product nor its loads are emitted
    for reg in ("tex1", "col1", "tex3", "fog"):
        assert f"{reg}[i," not in src, reg
    for reg, ch in (("tex0", 0), ("col0", 2), ("tex2", 1)):
        assert f"{reg}[i, {ch}]" in src
    # alpha is read from no register (out.a = 1 - 0): no channel-3 loads at all
    assert not re.search(r"\w+\[i, 3\]\)", src)
    # the final combiner uses neither the final product nor the color sum
    assert "color_sum_s" not in src
    assert src.count("output_clamp(") == 6  # stage 0 spare0 rgb + stage 1 spare0 rgb


# ------------------------------------------------------------------ texture shader
def _ts_plans(text, textures, outputs):
    sh = ts.assemble(text)
    return build_plan(sh.program, analyse(sh.program, textures), outputs)


def test_ts_none_stages_and_unread_units_emit_nothing():
    t = ramp_2d(4)
    plans = _ts_plans("!!TS1.0 nop(); texture_2d(); nop(); texture_2d();", {1: t, 3: t},
                      outputs=[1])
    src, fetch_units = ts_source(plans)
    assert fetch_units == [1]                # unit 3 is fetched by nobody
    assert "tc0[" not in src and "tc2[" not in src and "tc3[" not in src
    assert src.count("sample(") == 1 and "sample(tx1" in src
    assert "rgba_out3" not in src.split("for i in range")[1]


def test_ts_intermediate_results_are_not_stored():
    """The cell-projection chain consumes unit 3 only: unit 0's fetch and the dot products
    of units 1 and 2 feed it but their shader results are not stored."""
    t0 = const_texture(gl.TEXTURE_2D, gl.RGBA8, "RGBA", [0.5, 0.5, 0.5, 1])
    text = ("!!TS1.0 texture_2d(); dot_product_2d_1of2(tex0); dot_product_2d_2of2(tex0); "
            "texture_2d();")
    plans = _ts_plans(text, {0: t0, 2: ramp_2d(4), 3: ramp_2d(4)}, outputs=[2])
    src, fetch_units = ts_source(plans)
    assert fetch_units == [0, 2]
    body = src.split("for i in range")[1]
    assert "shader_out0" not in body and "shader_out1" not in body
    assert "shader_out2[i, 3]" in body and "rgba_out2[i, 3]" in body
    assert "shader_out3" not in body and "tc3[" not in body
    # without outputs (inspection) every computed result is stored
    src_all, _ = ts_source(_ts_plans(text, {0: t0, 2: ramp_2d(4), 3: ramp_2d(4)}, None))
    assert "shader_out0[i, 3]" in src_all and "shader_out1[i, 0]" in src_all


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_ts_run_returns_shader_results_of_consumed_units_only(engine):
    t0 = const_texture(gl.TEXTURE_2D, gl.RGBA8, "RGBA", [0.5, 0.25, 1.0, 1.0])
    sh = ts.assemble("!!TS1.0 texture_2d(); dot_product_2d_1of2(tex0); "
                     "dot_product_2d_2of2(tex0); nop();")
    n = 4
    tc = {u: np.tile(np.float32([0.5, 0.5, 0.5, 1.0]), (n, 1)) for u in range(3)}
    tex = {0: t0, 2: ramp_2d(4)}
    part = sh.run(tc, tex, engine=engine, outputs=[2])
    full = sh.run(tc, tex, engine=engine)
    assert sorted(part.shader) == [2] and sorted(full.shader) == [0, 1, 2]
    np.testing.assert_array_equal(part.rgba[2], full.rgba[2])
    np.testing.assert_array_equal(part.shader[2], full.shader[2])
    # unit 1's dot product: its (0.5, 0.5, 0.5) coordinates with unit 0's RGBA8 texel (each
    # component stored as floor(255 v + 0.5) / 255), worked out here in float64
    texel = [math.floor(255 * v + 0.5) / 255 for v in (0.5, 0.25, 1.0)]
    np.testing.assert_allclose(full.shader[1][:, 0], 0.5 * sum(texel), rtol=1e-6)


# ------------------------------------------------------------------ ATI_fragment_shader
def test_afs_single_pass_program_has_one_pass_and_no_unread_routes():
    text = ("!!ATIfs1.0\nStartOutputPass;\n  SampleMap r0, t0.str;\n  SampleMap r2, t2.str;\n"
            "  MUL r0, r0, color0;\n  ADD r3, r2, r2;\nEndPass;\n")
    p = afs.parse(text)
    from gpuemu.afs.plan import make_plan
    plan = make_plan(p)
    assert len(plan) == 1                   # no preliminary pass is run
    assert plan[0].routes == (True, False)  # r2 feeds only the dead ADD: t2 is not sampled
    src = afs_compiler.generate_pass_source(p.passes[0], plan[0], False, "ge")
    assert "op_add" not in src and "op_mul" in src


# ------------------------------------------------------------------ ARB_fragment_program
FP_TEXT = """!!ARBfp1.0
TEMP a, b, c;
TEX a, fragment.texcoord[0], texture[0], 2D;
TEX b, fragment.texcoord[1], texture[1], 2D;
MUL c, b, program.local[0];
MUL c.x, a, fragment.color;
ADD a.yzw, a, c;
MOV result.color, c.x;
END
"""


def test_arbfp_dead_instructions_and_unread_textures_are_left_out():
    prog = arbfp_assemble(FP_TEXT).program
    wants = fp_compiler.liveness(prog)
    # result.color = c.x; c.x comes from instruction 3 (a * color), which overwrites the x
    # of instruction 2's c; b (texture 1) feeds only c.yzw, and instruction 4's a.yzw is
    # never read: instructions 1, 2 and 4 are dead; of instruction 0 only a.x is needed
    assert [sorted(w) for w in wants] == [[0], [], [], [0], [], [0, 1, 2, 3]]
    src, units = fp_compiler.generate_source(prog)
    assert units == (0,)                    # texture 1 is never sampled
    assert "tx1" not in src and "lam1" not in src and "local" not in src
    assert "# 1:" not in src and "# 2:" not in src and "# 4:" not in src


def test_arbfp_kil_is_never_left_out():
    prog = arbfp_assemble("!!ARBfp1.0\nTEMP t;\nSUB t, fragment.color, 0.5;\nKIL t;\n"
                          "MOV result.color, fragment.color;\nEND\n").program
    assert [sorted(w) for w in fp_compiler.liveness(prog)] == [[0, 1, 2, 3]] * 3


def test_arbfp_left_out_code_gives_the_interpreter_bits():
    from tests.gpuemu.arbfp._textures import rgba8_2d
    fp = arbfp_assemble(FP_TEXT)
    rng = np.random.default_rng(7)
    n = 16
    inputs = {"texcoord0": rng.random((n, 4)), "texcoord1": rng.random((n, 4)),
              "color": rng.random((n, 4))}
    tex = {0: rgba8_2d(), 1: rgba8_2d(seed=1)}
    a = fp.run(inputs, tex, engine="numpy", local={0: (0.5, 2.0, -1.0, 0.25)})
    b = fp.run(inputs, tex, engine="numba", local={0: (0.5, 2.0, -1.0, 0.25)})
    np.testing.assert_array_equal(a.color, b.color)
    np.testing.assert_array_equal(a.keep, b.keep)
    # result.color = (texture 0 at texcoord 0).x * fragment.color.x, in every component
    t0 = fp.run(inputs, tex, engine="numpy").color     # same program: a.x * color.x
    np.testing.assert_array_equal(b.color, t0)
    assert np.all(b.color == b.color[:, :1])


# ------------------------------------------------------------------ per-fragment operations
def _src(fb, state):
    return fragment_ops._kernel_source(fragment_ops.state_key(fb, state))


def test_fragment_ops_disabled_tests_leave_no_code():
    fb = Framebuffer(4, 4, "rgba8", depth=True, stencil=True)
    state = FragmentOpsState()              # GL's initial state: every test and blend off
    src = _src(fb, state)
    loop = src.split("for i in range")[1]
    for absent in ("zq", "dbuf", "sbuf", "lut[", "q8(", "cc[", "np.int64(src"):
        assert absent not in loop, absent
    assert [ln.strip() for ln in loop.splitlines() if "cbuf" in ln] == \
        [f"cbuf[p, {c}] = fs{c}" for c in range(4)]
    assert [ln.strip() for ln in loop.splitlines() if "src[" in ln] == \
        [f"fs{c} = src[i, {c}]" for c in range(4)]
    state.depth.enabled = True
    src = _src(fb, state)
    assert "fz = zq[i]" in src and "fz < dbuf[p]" in src  # LESS is the initial depth function


def test_fragment_ops_depth_test_without_buffer_and_masked_channels():
    fb = Framebuffer(4, 4, "rgba8", depth=False)
    state = FragmentOpsState()
    state.depth.enabled = True              # no depth buffer: the test always passes (4.1.6)
    state.color_mask = (True, False, True, False)
    src = _src(fb, state).split("for i in range")[1]
    assert "zq" not in src and "dbuf" not in src
    assert "cbuf[p, 1]" not in src and "cbuf[p, 3]" not in src


def test_fragment_ops_blend_loads_only_what_the_factors_read():
    fb = Framebuffer(4, 4, "rgba8", depth=False)
    state = FragmentOpsState()
    state.blend.enabled = True
    state.blend.src_rgb = state.blend.src_alpha = gl.SRC_ALPHA
    state.blend.dst_rgb = state.blend.dst_alpha = gl.ONE_MINUS_SRC_ALPHA
    state.color_mask = (True, True, True, False)
    src = _src(fb, state)
    # rgb = s * s.a + d * (1 - s.a): the destination alpha and the constant color are unread
    assert "d3 =" not in src and "cc[" not in src and "cbuf[p, 3]" not in src
    assert "s3 = lut[fs3]" in src and "fs3 = src[i, 3]" in src
    state.blend.src_rgb = gl.CONSTANT_COLOR
    state.blend.dst_rgb = gl.ZERO
    src = _src(fb, state)
    assert "d0 =" not in src and "s3 =" not in src and "c1 = cc[1]" in src and "c3" not in src
    state.blend.equation = gl.MAX            # MIN/MAX ignore the factors
    src = _src(fb, state)
    assert "cc[" not in src and "d3" not in src and "maximum(s0, d0)" in src


def test_fragment_ops_blend_with_pruned_loads_gives_the_numpy_bits():
    from gpuemu.pipeline.fragments import Fragments
    rng = np.random.default_rng(3)
    results = []
    for engine in ("numpy", "numba"):
        fb = Framebuffer(4, 2, "rgba8", depth=False)
        fb.color[:] = rng.integers(0, 256, fb.color.shape, dtype=np.uint8) if not results \
            else results[0][1]
        state = FragmentOpsState()
        state.blend.enabled = True
        state.blend.src_rgb, state.blend.dst_rgb = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA
        state.blend.src_alpha, state.blend.dst_alpha = gl.ONE, gl.ONE
        state.color_mask = (True, True, True, False)
        n = 16
        x = np.tile(np.arange(4, dtype=np.int32), 4)
        y = np.repeat(np.arange(2, dtype=np.int32), 8)
        fr = Fragments(x, y, np.full(n, 0.5, np.float32), np.arange(n, dtype=np.int32),
                       np.ones(n, bool))
        rgba = np.random.default_rng(5).random((n, 4), dtype=np.float32)
        before = fb.color.copy()
        fragment_ops.apply_fragment_ops(fb, fr, rgba, state, engine=engine)
        results.append((fb.color.copy(), before))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][0][..., 3], results[0][1][..., 3])  # alpha masked


# ------------------------------------------------------------------ fixed-function vertex stage
def _triangle(ctx):
    ctx.Begin(gl.TRIANGLES)
    ctx.Normal3f(0, 0, 1)
    for p in ((-1, -1), (3, -1), (-1, 3)):
        ctx.TexCoord2f(0.25, 0.5)
        ctx.Vertex2f(*p)
    ctx.End()


def _forbid(monkeypatch, module, name, calls):
    orig = getattr(module, name)

    def spy(*a, **k):
        calls.append(name)
        return orig(*a, **k)
    monkeypatch.setattr(module, name, spy)


def test_lighting_off_never_runs_lighting_or_normals(monkeypatch):
    calls = []
    for name in ("light_vertices", "transform_normals", "setup"):
        _forbid(monkeypatch, lighting, name, calls)
    _forbid(monkeypatch, texgen, "generate", calls)
    ctx = Context(4, 4, color="float32", depth=False, engine="numpy", strict=True)
    _triangle(ctx)
    assert calls == []                      # LIGHTING off, no TexGen: none of them runs
    ctx.Enable(gl.LIGHTING)
    _triangle(ctx)                          # the spy can see them: lighting runs now
    assert sorted(set(calls)) == ["light_vertices", "setup", "transform_normals"]


def test_lights_not_enabled_are_not_packed_and_one_sided_lights_one_face(monkeypatch):
    ctx = Context(4, 4, color="float32", depth=False, engine="numpy", strict=True)
    s = lighting.setup(ctx._arb_lighting(), [2, 5], False)
    assert s.lights.shape[0] == 2 and not s.two_side
    seen = []
    orig = lighting._light_kernel

    def spy(*a):
        seen.append(a[9])                   # nfaces
        return orig(*a)
    monkeypatch.setattr(lighting, "_light_kernel", spy)
    eye = np.tile(np.float32([0, 0, -1, 1]), (3, 1))
    nrm = np.tile(np.float32([0, 0, 1]), (3, 1))
    out = lighting.light_vertices(eye, nrm, np.ones((3, 4), np.float32), s, "numba")
    assert seen == [1] and sorted(out) == ["COL0", "COL1"]


def test_texgen_linear_modes_skip_the_reflection_vector(monkeypatch):
    seen = []
    orig = texgen._kernel

    def spy(obj, eye, nf, mode, enabled, planes, reflect, out):
        seen.append((bool(reflect), nf.shape[0]))
        return orig(obj, eye, nf, mode, enabled, planes, reflect, out)
    monkeypatch.setattr(texgen, "_kernel", spy)
    st = texgen.TexGenState()
    st.enabled[0] = True
    st.mode[0] = gl.OBJECT_LINEAR
    st.object_plane[0] = (0.5, 0.25, 0.0, 1.0)
    rng = np.random.default_rng(11)
    obj = rng.random((5, 4), dtype=np.float32)
    eye = rng.random((5, 4), dtype=np.float32)
    tc = np.zeros((5, 4), np.float32)
    got = texgen.generate(st, tc, obj, eye, None, "numba")
    assert seen == [(False, 0)]             # no normals needed, none allocated
    want = (0.5 * obj[:, 0].astype(np.float64) + 0.25 * obj[:, 1]) + obj[:, 3]
    np.testing.assert_allclose(got[:, 0], want, rtol=1e-6)
    np.testing.assert_array_equal(got[:, 1:], tc[:, 1:])
    np.testing.assert_array_equal(got, texgen.generate(st, tc, obj, eye, None, "numpy"))
    st.mode[0] = gl.SPHERE_MAP
    nf = np.tile(np.float32([0, 0, 1]), (5, 1))
    a = texgen.generate(st, tc, obj, eye, nf, "numba")
    assert seen[-1] == (True, 5)
    np.testing.assert_array_equal(a, texgen.generate(st, tc, obj, eye, nf, "numpy"))


# ------------------------------------------------------------------ interpolation
class _Recorder:
    """A plugged fragment stage that reads texture units 0 and 3 and records what it got."""

    texture_units = (0, 3)

    def __init__(self):
        self.attrs = None

    def shade(self, frags, textures):
        self.attrs = set(frags.attrs)
        return np.tile(np.float32([1, 0, 0, 1]), (len(frags), 1)), np.ones(len(frags), bool)


def test_fragment_stage_reading_units_0_and_3_gets_no_tex1_tex2():
    ctx = Context(4, 4, color="float32", depth=False, engine="numpy", strict=True)
    rec = _Recorder()
    ctx.set_fragment_shader(rec)
    for u in range(4):
        ctx.ActiveTexture(gl.TEXTURE0 + u)
        ctx.Enable(gl.TEXTURE_GEN_S)        # generation on every unit: still only 0 and 3
    ctx.ActiveTexture(gl.TEXTURE0)
    _triangle(ctx)
    assert rec.attrs is not None
    assert {"TEX0", "TEX3"} <= rec.attrs
    assert not {"TEX1", "TEX2"} & rec.attrs


def test_vertex_program_is_asked_only_for_the_units_read(monkeypatch):
    asked = []
    orig = vp.VertexProgram.run

    def spy(self, inputs, params=None, **k):
        asked.append(set(k.get("outputs") or ()))
        return orig(self, inputs, params, **k)
    monkeypatch.setattr(vp.VertexProgram, "run", spy)
    ctx = Context(4, 4, color="float32", depth=False, engine="numpy", strict=True)
    ctx.set_fragment_shader(_Recorder())
    text = ("!!VP1.0\nMOV o[HPOS], v[OPOS];\nMOV o[TEX0], v[TEX0];\nMOV o[TEX1], v[TEX0];\n"
            "MOV o[TEX2], v[TEX0];\nMOV o[TEX3], v[TEX0];\nEND\n")
    ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(text), text)
    ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
    ctx.Enable(gl.VERTEX_PROGRAM_NV)
    _triangle(ctx)
    assert asked, "the vertex program did not run"
    names = {vp.ir.OUTPUT_NAMES[o] if isinstance(o, int) else o for o in asked[-1]}
    assert {"HPOS", "TEX0", "TEX3"} <= names and not {"TEX1", "TEX2"} & names


def test_rc_registers_read_names_what_a_caller_must_interpolate():
    # the cell-projection final combiner: out.rgb = tex3.rgb, out.a = tex3.a (nvparse's
    # added general stage discards everything)
    comb = rc.assemble(programs.read("weiler2002/cellproj_geforce3.rc"))
    assert comb.registers_read == {"tex3"}
    comb = rc.assemble(RC_TWO_STAGES)
    assert comb.registers_read == {"tex0", "col0", "tex2"}     # not tex1 * col1 (spare1)
    # spare0.a starts as texture 0's alpha
    comb = rc.assemble("!!RC1.0\nout.rgb = col0;\nout.a = spare0.a;\n")
    assert comb.registers_read == {"col0", "tex0"}


def test_arbfp_no_depth_store_without_result_depth():
    src, _ = fp_compiler.generate_source(arbfp_assemble(FP_TEXT).program)
    assert "OD[i" not in src                 # FP_TEXT writes result.color only
    prog = arbfp_assemble("!!ARBfp1.0\nMOV result.color, fragment.color;\n"
                          "MOV result.depth.z, fragment.color.x;\nEND\n").program
    src, _ = fp_compiler.generate_source(prog)
    assert "OD[i, 2]" in src


def test_rc_kernel_takes_only_the_registers_it_reads(monkeypatch):
    from gpuemu.rc import compiler as rc_compiler
    seen = []
    orig = rc_compiler.compile_kernel

    def spy(prog, hardware, present=()):
        seen.append(present)
        return orig(prog, hardware, present)
    monkeypatch.setattr(rc_compiler, "compile_kernel", spy)
    comb = rc.assemble(programs.read("weiler2002/cellproj_geforce3.rc"))
    rng = np.random.default_rng(2)
    regs = {k: rng.random((6, 4), dtype=np.float32) for k in ("col0", "col1", "tex3", "fog")}
    out = comb.run(regs, precision="float", engine="numba")
    assert seen == [("tex3",)]              # col0, col1 and fog are supplied but never read
    np.testing.assert_array_equal(out, regs["tex3"])     # out = tex3, unsigned identity
    np.testing.assert_array_equal(out, comb.run(regs, precision="float", engine="numpy"))


def test_fragment_ops_depth_only_pass_encodes_no_colour(monkeypatch):
    from gpuemu.pipeline.fragments import Fragments
    rows = []
    orig = Framebuffer.encode_color

    def spy(self, rgba):
        rows.append(np.asarray(rgba).shape[0])
        return orig(self, rgba)
    monkeypatch.setattr(Framebuffer, "encode_color", spy)
    for engine in ("numpy", "numba"):
        fb = Framebuffer(2, 2, "rgba8", depth=True)
        fb.color[:] = 7
        state = FragmentOpsState()
        state.depth.enabled = True
        state.color_mask = (False, False, False, False)       # a depth pre-pass
        n = 4
        fr = Fragments(np.int32([0, 1, 0, 1]), np.int32([0, 0, 1, 1]),
                       np.float32([0.25, 0.5, 0.75, 1.0]), np.arange(n, dtype=np.int32),
                       np.ones(n, bool))
        cnt = fragment_ops.apply_fragment_ops(fb, fr, np.ones((n, 4), np.float32), state,
                                              engine=engine)
        assert rows[-1] == 0 and cnt.passed == 3            # z = 1.0 fails LESS against 1.0
        assert np.all(fb.color == 7)
        want = np.floor(np.float64([0.25, 0.5, 0.75]) * (2 ** 24 - 1) + 0.5)
        np.testing.assert_array_equal(fb.depth.reshape(-1)[:3], want)
        state.alpha_test.enabled = True                     # the alpha test reads the colour
        fragment_ops.apply_fragment_ops(fb, fr, np.ones((n, 4), np.float32), state,
                                        engine=engine)
        assert rows[-1] == n


@pytest.mark.parametrize("filters, matters", [
    ((gl.LINEAR, gl.LINEAR), False), ((gl.NEAREST, gl.NEAREST), False),
    ((gl.NEAREST, gl.LINEAR), True), ((gl.LINEAR_MIPMAP_LINEAR, gl.LINEAR), True)])
def test_texture_lod_matters_only_where_lambda_selects_something(filters, matters):
    """lambda picks magnification or minification (3.8.9) and a level (3.8.8): with one
    non-mipmap filter for both nothing depends on it, which a caller may rely on to leave
    the level-of-detail computation out."""
    from gpuemu.texture import sampling
    from tests.gpuemu.arbfp._textures import mipmapped_2d
    tex = mipmapped_2d()                    # a complete mipmap pyramid
    tex.tex_parameter(gl.TEXTURE_MIN_FILTER, filters[0])
    tex.tex_parameter(gl.TEXTURE_MAG_FILTER, filters[1])
    assert tex.lod_matters is matters
    rng = np.random.default_rng(9)
    coords = rng.random((64, 2), dtype=np.float32)
    lods = [np.full(64, v, np.float32) for v in (np.nan, -2.0, 0.25, 1.5, 6.0)]
    res = [sampling.sample(tex.packed(), coords, lam) for lam in lods]
    same = all(np.array_equal(res[0], r) for r in res[1:])
    assert same is (not matters)
