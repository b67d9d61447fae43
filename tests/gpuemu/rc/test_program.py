"""RegisterCombiners.run: stage and final-combiner semantics against float64 math."""
import numpy as np
import pytest

from gpuemu import rc


def run(text, regs, **kw):
    return rc.assemble(text).run({k: np.asarray(v, np.float32) for k, v in regs.items()}, **kw)


def rows(*vals):
    return np.array(vals, np.float32)


def test_passes_texture_through_final_combiner():
    t = rows([0.2, 0.4, 0.6, 0.8], [1.0, 0.0, 0.5, 0.25])
    out = run("!!RC1.0 out.rgb = tex0; out.a = tex0;", {"tex0": t})
    np.testing.assert_array_equal(out, t)


def test_signed_stage_value_seen_in_trace_and_unsigned_final():
    # spare0 = expand(tex0) holds -1..1; the final combiner's unsigned identity clamps at 0.
    t = rows([0.0, 0.25, 0.75, 1.0], [-0.3, 0.5, 1.0, 0.0])
    p = rc.assemble("!!RC1.0 { rgb { spare0 = expand(tex0); } } out.rgb = spare0; out.a = one;")
    out, trace = p.run({"tex0": t}, record=True)
    ref = 2 * np.maximum(0, t[:, :3].astype(np.float64)) - 1
    np.testing.assert_allclose(trace[0]["registers"]["spare0"][:, :3], ref, rtol=0, atol=0)
    np.testing.assert_array_equal(out[:, :3], np.maximum(ref, 0).astype(np.float32))
    np.testing.assert_array_equal(out[:, 3], [1, 1])
    assert trace[-1]["stage"] == "final"


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_mux_picks_cd_at_exactly_half(engine):
    text = "!!RC1.0 { rgb { discard = tex2; discard = tex3; spare1 = mux(); } } out.rgb = spare1;"
    a = np.float32([0.5, 0.49999997, -0.75, 1.0, 0.0])
    tex0 = np.zeros((5, 4), np.float32)
    tex0[:, 3] = a                        # spare0.a starts as texture 0's alpha
    out = run(text, {"tex0": tex0, "tex2": np.full((5, 4), 0.25), "tex3": np.full((5, 4), 0.75)},
              engine=engine)
    np.testing.assert_array_equal(out[:, 0], [0.75, 0.25, 0.25, 0.75, 0.25])


def test_scale_bias_and_clamp_to_minus_one():
    text = ("!!RC1.0 { rgb { spare0 = tex0; spare1 = -tex0; "
            "bias_by_negative_one_half_scale_by_two(); } }")
    p = rc.assemble(text + " out.rgb = spare0;")
    t = rows([0.875, 0.25, 1.0, 0.0])
    out, trace = p.run({"tex0": t}, record=True)
    s0 = trace[0]["registers"]["spare0"][0, :3]
    s1 = trace[0]["registers"]["spare1"][0, :3]
    np.testing.assert_array_equal(s0, [0.75, -0.5, 1.0])          # (x - .5) * 2
    np.testing.assert_array_equal(s1, [-1.0, -1.0, -1.0])         # (-x - .5) * 2 clamped


def test_dot_product_is_replicated():
    t0, t1 = rows([1.0, 0.5, 0.75, 0]), rows([0.75, 1.0, 0.25, 0])
    p = rc.assemble("!!RC1.0 { rgb { spare0 = expand(tex0) . expand(tex1); } } out.rgb = spare0;")
    _, trace = p.run({"tex0": t0, "tex1": t1}, record=True)
    e0, e1 = 2 * t0[0, :3].astype(float) - 1, 2 * t1[0, :3].astype(float) - 1
    np.testing.assert_allclose(trace[0]["registers"]["spare0"][0, :3], [e0 @ e1] * 3, atol=1e-7)


def test_stage_outputs_are_written_at_once():
    # stage 1's alpha portion reads spare0.b: it must see stage 0's value, not stage 1's rgb.
    text = ("!!RC1.0 { rgb { spare0 = tex1; } } { rgb { spare0 = tex2; } alpha { spare0 = "
            "spare0.b; } } out.rgb = spare0; out.a = spare0;")
    out = run(text, {"tex1": rows([0, 0, 0.25, 0]), "tex2": rows([0, 0, 0.75, 0])})
    assert out[0, 2] == 0.75 and out[0, 3] == 0.25


def test_final_combiner_formula_and_clamp():
    a, b, c, d = (rows([v] * 4) for v in (0.25, 0.5, 0.75, 0.125))
    text = ("!!RC1.0 out.rgb = lerp(tex0, tex1, tex2) + tex3; out.a = tex3.b;")
    out = run(text, {"tex0": a, "tex1": b, "tex2": c, "tex3": d})
    ref = 0.25 * 0.5 + 0.75 * 0.75 + 0.125
    np.testing.assert_array_equal(out[0], np.float32([ref, ref, ref, 0.125]))
    out = run(text, {"tex0": a, "tex1": b, "tex2": c, "tex3": rows([0.75] * 4)})
    assert out[0, 0] == 1.0


@pytest.mark.parametrize("clamp", [True, False])
def test_color_sum_clamp(clamp):
    # lerp(1/4, color_sum, 0): 0.25 * (0.75 + 0.5) = 0.3125 unclamped, 0.25 clamped.
    text = ("!!RC1.0 { rgb { spare0 = tex0; } } " + ("clamp_color_sum(); " if clamp else "") +
            "out.rgb = lerp(tex1, color_sum, zero); out.a = one;")
    out = run(text, {"tex0": rows([0.75] * 4), "col1": rows([0.5] * 4), "tex1": rows([0.25] * 4)})
    assert out[0, 0] == (0.25 if clamp else 0.3125)
    assert out[0, 3] == 1.0


def test_final_product_and_missing_out_a():
    text = "!!RC1.0 final_product = tex0 * unsigned_invert(tex1); out.rgb = final_product;"
    out = run(text, {"tex0": rows([0.5, 1.0, 0.25, 1]), "tex1": rows([0.5, 0.75, 0.0, 1])})
    np.testing.assert_array_equal(out[0], np.float32([0.25, 0.25, 0.25, 0.0]))


def test_fog_alpha_is_one_when_no_fog_is_given():
    out = run("!!RC1.0 out.rgb = fog.a; out.a = fog.a;", {"col0": rows([0, 0, 0, 0])})
    np.testing.assert_array_equal(out[0], [1, 1, 1, 1])


def test_per_stage_constants_and_final_reads_global():
    text = ("!!RC1.0 const0 = (0.25, 0.25, 0.25, 0.25); { const0 = (0.75, 0.75, 0.75, 2.0); "
            "rgb { spare0 = const0; } alpha { spare0 = const0; } } out.rgb = lerp(spare0, one, "
            "zero) + const0; out.a = spare0;")
    out = run(text, {"col0": rows([0, 0, 0, 0])})
    # stage const0 = (0.75, .., clamped 1.0); final: 0.75 + global 0.25 = 1.0; alpha 1.0
    np.testing.assert_array_equal(out[0], [1.0, 1.0, 1.0, 1.0])
    out = run(text.replace("+ const0", "+ zero"), {"col0": rows([0, 0, 0, 0])})
    assert out[0, 0] == 0.75


def test_inputs_clamped_to_minus_one_one():
    out = run("!!RC1.0 { rgb { spare0 = -tex0; } } out.rgb = unsigned_invert(spare0);",
              {"tex0": rows([-3.0, 0.0, 0.0, 0.0])})
    # -(-1) = 1 -> unsigned_invert -> 0; a value of 3 would also give 0, so check via trace
    assert out[0, 0] == 0.0
    _, trace = rc.assemble("!!RC1.0 { rgb { spare0 = tex0 * tex0; } } out.rgb = spare0;").run(
        {"tex0": rows([-3.0, 0, 0, 0])}, record=True)
    assert trace[0]["registers"]["spare0"][0, 0] == 1.0       # (-1)(-1), not 9 -> 1


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_hardware_precision_quantizes_register_writes(engine):
    text = "!!RC1.0 { rgb { spare0 = tex0 * tex1; } } out.rgb = spare0; out.a = tex0;"
    t0, t1 = rows([0.3, 0.5, 0.7, 0.3]), rows([0.3, 0.5, 0.9, 0.0])
    f = run(text, {"tex0": t0, "tex1": t1}, engine=engine)
    h = run(text, {"tex0": t0, "tex1": t1}, precision="hardware", engine=engine)
    np.testing.assert_array_equal(f[0, :3], (t0 * t1)[0, :3])

    def q(x):
        return np.floor(np.float64(x) * 255 + 0.5) / 255
    a, b = q(t0[0, :3]), q(t1[0, :3])
    np.testing.assert_array_equal(h[0, :3], q(np.float32(a) * np.float32(b)).astype(np.float32))
    assert h[0, 3] == np.float32(77 / 255)
    assert np.abs(h - f).max() > 1e-3          # the difference is measurable


def test_bad_arguments():
    p = rc.assemble("!!RC1.0 out.rgb = tex0;")
    with pytest.raises(ValueError, match="unknown combiner register"):
        p.run({"texture0": np.zeros((1, 4))})
    with pytest.raises(ValueError, match="shape"):
        p.run({"tex0": np.zeros((4,))})
    with pytest.raises(ValueError, match="precision"):
        p.run({"tex0": np.zeros((1, 4))}, precision="double")
    with pytest.raises(ValueError, match="engine"):
        p.run({"tex0": np.zeros((1, 4))}, engine="gpu")


def test_shade_reads_fragment_colors():
    from gpuemu.pipeline.fragments import Fragments
    n = 3
    z = np.zeros(n, np.int32)
    col = np.tile(np.float32([0.25, 0.5, 0.75, 1.0]), (n, 1))
    frags = Fragments(z, z, np.zeros(n, np.float32), z, np.ones(n, bool), {"COL0": col})
    rgba, keep = rc.assemble("!!RC1.0 out.rgb = col0; out.a = col0;").shade(frags, {})
    np.testing.assert_array_equal(rgba, col)
    assert keep.all()


def test_per_stage_constants_clamp_or_frac():
    text = ("!!RC1.0 { const0 = (1.25, -0.25, 0.5, 0.0); rgb { spare0 = const0; } } "
            "out.rgb = spare0;")
    z = {"col0": rows([0, 0, 0, 0])}
    np.testing.assert_array_equal(run(text, z)[0, :3], [1.0, 0.0, 0.5])
    np.testing.assert_array_equal(run(text, z, stage_constants="frac")[0, :3], [0.25, 0.75, 0.5])
