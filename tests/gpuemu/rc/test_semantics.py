"""The register combiners' tables (gpuemu.rc.semantics): every input mapping, portion
function, output and final-combiner part is one row, and both engines (the NumPy interpreter
and the generated kernel) take it from there."""
import numpy as np
import pytest

from gpuemu import rc
from gpuemu.lang.terms import Call, Src
from gpuemu.rc import compiler, ir, semantics as sem

I = ir.Input
ONE = I("zero", "rgb", "unsigned_invert")
ONE_A = I("zero", "alpha", "unsigned_invert")
# tex0, tex1 per fragment (dyadic: every expected value below is exact in float32)
T0 = np.array([[0.25, 0.75, 1.0, 0.5], [0.0, 0.625, 0.125, 0.875], [0.5, 0.375, 0.9375, 0.0]])
T1 = np.array([[0.5, 0.25, 0.75, 0.125], [1.0, 0.0, 0.5, 0.625], [0.375, 0.875, 0.25, 1.0]])

# float64 reference formulas of RC Table 4 (negatives clamp to 0 first)
MAPPING = {
    "unsigned_identity": lambda e: np.maximum(0, e),
    "unsigned_invert": lambda e: 1 - np.clip(e, 0, 1),
    "expand_normal": lambda e: 2 * np.maximum(0, e) - 1,
    "expand_negate": lambda e: -2 * np.maximum(0, e) + 1,
    "half_bias_normal": lambda e: np.maximum(0, e) - 0.5,
    "half_bias_negate": lambda e: -np.maximum(0, e) + 0.5,
    "signed_identity": lambda e: e,
    "signed_negate": lambda e: -e,
}


def _shown(rgb: ir.Portion, alpha: ir.Portion) -> ir.Program:
    """Stage 0 writes spare0 from ``rgb`` / ``alpha``; stage 1 maps spare0 from [-1, 1] to
    [0, 1] as spare0 * 1/2 + 1/2 (exact), which the final combiner outputs (D and G)."""
    half = I("const0", "rgb", "signed_identity")
    half_a = I("const0", "alpha", "signed_identity")
    show = ir.Stage(ir.Portion(I("spare0", "rgb", "signed_identity"), half, ONE, half,
                               sum_output="spare0"),
                    ir.Portion(I("spare0", "alpha", "signed_identity"), half_a, ONE_A, half_a,
                               sum_output="spare0"))
    final = ir.FinalCombiner(d=I("spare0", "rgb"), g=I("spare0", "alpha"))
    return ir.Program((ir.Stage(rgb, alpha), show), final, const0=(0.5, 0.5, 0.5, 0.5))


def _shown_value(x):
    return np.clip(x, -1, 1) * 0.5 + 0.5


def _both(prog, precision="float"):
    """Output of the two engines; asserts they agree bit for bit."""
    p = rc.RegisterCombiners(prog)
    regs = {"tex0": T0.astype(np.float32), "tex1": T1.astype(np.float32),
            "col1": T1[:, ::-1].astype(np.float32)}
    a = p.run(regs, precision=precision, engine="numpy")
    b = p.run(regs, precision=precision, engine="numba")
    np.testing.assert_array_equal(a.view(np.uint32), b.view(np.uint32))
    return a


def test_the_mapping_table_is_the_parsers():
    assert set(sem.INPUT_MAPPINGS) == set(ir.MAPPINGS)
    assert set(sem.PORTION) == {"product", "dot", "sum", "mux"}


@pytest.mark.parametrize("mapping", sorted(MAPPING))
def test_every_input_mapping_through_both_engines(mapping):
    rgb = ir.Portion(I("tex0", "rgb", mapping), ONE, I("zero", "rgb"), I("zero", "rgb"),
                     ab_output="spare0")
    alpha = ir.Portion(I("tex0", "alpha", mapping), ONE_A, I("zero", "alpha"),
                       I("zero", "alpha"), ab_output="spare0")
    got = _both(_shown(rgb, alpha))
    want = _shown_value(MAPPING[mapping](T0))
    np.testing.assert_array_equal(got, want.astype(np.float32))


@pytest.mark.parametrize("part", ["product", "dot", "sum", "mux"])
def test_every_portion_function_through_both_engines(part):
    """AB = tex0 * expand(tex1) (or the dot product), CD = tex1 * 1; outputs with the
    bias -1/2 and scale 2: clamp((x - 1/2) * 2, -1, 1)."""
    a, b = I("tex0", "rgb"), I("tex1", "rgb", "expand_normal")
    c, d = I("tex1", "rgb"), ONE
    t0, e1, t1 = T0[:, :3], 2 * T1[:, :3] - 1, T1[:, :3]
    ab = (t0 * e1).sum(1, keepdims=True).repeat(3, 1) if part == "dot" else t0 * e1
    portion = dict(a=a, b=b, c=c, d=d, ab_dot=part == "dot", bias=-0.5, scale=2.0)
    if part in ("product", "dot"):
        portion["ab_output"] = "spare0"
        x = ab
    else:
        portion.update(sum_output="spare0", mux=part == "mux")
        # muxSum reads spare0.a, which starts as tex0's alpha: >= 1/2 picks CD
        x = np.where(T0[:, 3:] < 0.5, ab, t1) if part == "mux" else ab + t1
    rgb = ir.Portion(**portion)
    got = _both(_shown(rgb, ir.Portion.zeroed(True)))
    want = _shown_value(np.clip((x - 0.5) * 2, -1, 1))
    np.testing.assert_array_equal(got[:, :3], want.astype(np.float32))


@pytest.mark.parametrize("clamp", [False, True])
def test_the_final_combiner_parts_through_both_engines(clamp):
    """out.rgb = min(A*B + (1-A)*C + D, 1) with A = tex0.a, B = final_product
    (tex0 * tex1), C = color_sum (spare0 + col1, spare0 = tex1 here), D = 1/8; out.a = G."""
    prog = ir.Program(
        (ir.Stage(ir.Portion(I("tex1", "rgb"), ONE, I("zero", "rgb"), I("zero", "rgb"),
                             ab_output="spare0"), ir.Portion.zeroed(True)),),
        ir.FinalCombiner(a=I("tex0", "alpha"), b=I("final_product", "rgb"),
                         c=I("color_sum", "rgb"), d=I("const0", "rgb"),
                         e=I("tex0", "rgb"), f=I("tex1", "rgb"), g=I("tex1", "blue"),
                         color_sum_clamp=clamp),
        const0=(0.125, 0.125, 0.125, 0.125))
    got = _both(prog)
    alpha = T0[:, 3:]
    cs = T1[:, :3] + T1[:, ::-1][:, :3]
    cs = np.minimum(cs, 1) if clamp else cs
    want = np.minimum(alpha * (T0[:, :3] * T1[:, :3]) + (1 - alpha) * cs + 0.125, 1)
    np.testing.assert_array_equal(got[:, :3], want.astype(np.float32))
    np.testing.assert_array_equal(got[:, 3], T1[:, 2].astype(np.float32))


def test_the_store_in_hardware_precision():
    """Every register load and write is the nearest k/255 (half up, k in [-256, 255])."""
    rgb = ir.Portion(I("tex0", "rgb"), I("tex1", "rgb"), I("zero", "rgb"), I("zero", "rgb"),
                     ab_output="spare0")
    prog = ir.Program((ir.Stage(rgb, ir.Portion.zeroed(True)),),
                      ir.FinalCombiner(d=I("spare0", "rgb"), g=ONE_A))
    got = _both(prog, "hardware")

    def q(v):
        return np.clip(np.floor(v * 255 + 0.5), -256, 255) / 255

    want = q(q(q(T0[:, :3]) * q(T1[:, :3])))
    np.testing.assert_array_equal(got[:, :3], want.astype(np.float32))
    np.testing.assert_array_equal(got[:, 3], np.float32(1.0))


def test_a_new_row_is_the_only_edit_both_engines_need(monkeypatch):
    """A mapping composed of existing element functions: -(expand_negate(e)) = 2 max(0, e) - 1."""
    term = Call(sem.signed_negate, (Call(sem.expand_negate, (Src(0, 0),)),))
    monkeypatch.setitem(sem.INPUT_MAPPINGS, "negated_expand_negate", term)
    rgb = ir.Portion(I("tex0", "rgb", "negated_expand_negate"), ONE, I("zero", "rgb"),
                     I("zero", "rgb"), ab_output="spare0")
    got = _both(_shown(rgb, ir.Portion.zeroed(True)))
    np.testing.assert_array_equal(got[:, :3], _shown_value(2 * T0[:, :3] - 1).astype(np.float32))
    src, _ = compiler.generate_source(_shown(rgb, ir.Portion.zeroed(True)), False, ("tex0",))
    assert "m_expand_negate(" in src and "m_signed_negate(" in src
