"""The ATI fragment shader's table (gpuemu.afs.semantics): every operation is one row, and
both engines (the NumPy interpreter and the generated kernel) take it from there."""
import dataclasses

import numpy as np
import pytest

from gpuemu import afs
from gpuemu.afs import ir, semantics as sem
from gpuemu.afs.compiler import generate_pass_source, run_pass_compiled
from gpuemu.afs.interpreter import run_pass_interpreter
from gpuemu.afs.plan import PassPlan
from gpuemu.lang.terms import Call, Src, refs

# Three arguments per fragment (r1, r2, r3 after routing t0, t1, t2), dyadic so that every
# expected value below is exact in float32 and computed independently in float64.
A = np.array([[0.5, -1.25, 0.75, 0.25], [-0.5, 2.0, 0.125, -1.0]])
B = np.array([[1.5, 0.25, -0.5, 2.0], [0.75, -0.375, 1.0, 0.5]])
C = np.array([[0.625, -0.25, 0.0, 1.0], [-0.0, 0.5, -1.5, 0.25]])


def _expected(op, cnd0="ge"):
    """float64 (2, 4): AFS Table 3.21 per fragment, the color op writing rgb and the alpha op
    of the same opcode alpha (a dot product: the color op's scalar everywhere)."""
    a, b, c = A, B, C
    if op == "DOT3":
        return np.repeat((a[:, :3] * b[:, :3]).sum(1, keepdims=True), 4, 1)
    if op == "DOT4":
        return np.repeat((a * b).sum(1, keepdims=True), 4, 1)
    if op == "DOT2ADD":
        return np.repeat((a[:, :2] * b[:, :2]).sum(1, keepdims=True) + c[:, 2:3], 4, 1)
    return {"MOV": a, "ADD": a + b, "SUB": a - b, "MUL": a * b, "MAD": a * b + c,
            "LERP": a * b + (1 - a) * c, "CND": np.where(c > 0.5, a, b),
            "CND0": np.where(c >= 0 if cnd0 == "ge" else c > 0, a, b),
            "TST": a * b - c}[op]


def _pass(op):
    """``op`` on r1, r2, r3 into r0: the color op writes rgb, the alpha op of the same opcode
    alpha (a dot product's alpha op takes the color op's value)."""
    arity = sem.TABLE[op].arity
    args = tuple(ir.Arg("r", k + 1) for k in range(arity))
    color = ir.ColorOp(op, 0, "rgb", "none", False, args)
    return ir.Pass((), (ir.Pair(color, ir.AlphaOp(op, 0, "none", False, args)),))


def _run(op, engine, cnd0="ge", hardware=False, mod="none", sat=False):
    p = _pass(op)
    if mod != "none" or sat:
        pr = p.pairs[0]
        p = ir.Pass((), (ir.Pair(dataclasses.replace(pr.color, mod=mod, sat=sat),
                                 dataclasses.replace(pr.alpha, mod=mod, sat=sat)),))
    regs = np.zeros((ir.NUM_REGISTERS, 4, 2), np.float32)
    for k, v in enumerate((A, B, C)):
        regs[k + 1] = np.asarray(v, np.float32).T
    consts = np.zeros((ir.NUM_CONSTANTS, 4), np.float32)
    colors = np.zeros((2, 4, 2), np.float32)
    plan = PassPlan((), ((True, True, True),))
    run = run_pass_interpreter if engine == "numpy" else run_pass_compiled
    return run(p, plan, regs, consts, colors, hardware, cnd0)[0].T


def test_the_table_has_one_row_per_opcode_the_parser_knows():
    assert set(sem.TABLE) == set(ir.OPCODES)
    for op, row in sem.TABLE.items():
        assert row.arity == ir.OPCODE_ARITY[op]
        assert row.dot == (op in ir.DOT_OPCODES)
        assert len(row.results) == 4
        read = set().union(*(refs(t) for t in row.results))
        assert {s.k for s in read} == set(range(row.arity))      # every argument is read


@pytest.mark.parametrize("op, cnd0", [(op, "ge") for op in sorted(ir.OPCODES)] + [("CND0", "gt")])
def test_every_row_through_both_engines(op, cnd0):
    want = _expected(op, cnd0).astype(np.float32)
    for engine in ("numpy", "numba"):
        np.testing.assert_array_equal(_run(op, engine, cnd0), want, err_msg=engine)


def test_a_new_row_is_the_only_edit_both_engines_need(monkeypatch):
    """A row composed of existing element functions: TST = a*b - c."""
    row = sem.Operation("TST", 3, tuple(
        Call(sem.op_sub, (Call(sem.op_mul, (Src(0, c), Src(1, c))), Src(2, c)))
        for c in range(4)))
    monkeypatch.setitem(sem.TABLE, "TST", row)
    want = _expected("TST").astype(np.float32)
    for engine in ("numpy", "numba"):
        np.testing.assert_array_equal(_run("TST", engine), want, err_msg=engine)
    src = generate_pass_source(_pass("TST"), PassPlan((), ((True, True, True),)), False, "ge")
    assert "op_sub(" in src and "op_mul(" in src


@pytest.mark.parametrize("hardware", [False, True])
def test_destination_steps_and_the_store(hardware):
    """MAD with the 8x scale and saturation: clamp(8 (a*b + c), 0, 1), then in hardware
    precision the nearest k/4096 (half up); with 8x alone the [-8, 8] range clamps."""
    x = A * B + C
    def q(v):       # the nearest k/4096, k in [-32768, 32767]
        return np.clip(np.floor(v * 4096 + 0.5), -32768, 32767) / 4096 if hardware else v

    for sat, want in ((True, np.clip(8 * x, 0, 1)), (False, np.clip(8 * x, -8, 8))):
        for engine in ("numpy", "numba"):
            got = _run("MAD", engine, hardware=hardware, mod="8x", sat=sat)
            np.testing.assert_array_equal(got, q(want).astype(np.float32), err_msg=engine)


def test_route_swizzles_and_store():
    """str_dr: (s/r, t/r, 1/r); the routed value is clamped to [-8, 8], 4th channel 0."""
    text = ("!!ATIfs1.0\nStartOutputPass;\n    PassTexCoord r0, t0.str_dr;\nEndPass;\n")
    sh = afs.AtiFragmentShader(afs.parse(text))
    tc = np.array([[1.0, -3.0, 0.25, 7.0], [0.5, 0.25, -2.0, 1.0]], np.float32)
    s, t, r = tc[:, 0].astype(np.float64), tc[:, 1], tc[:, 2]
    want = np.stack([np.clip(s / r, -8, 8), np.clip(t / r, -8, 8), np.clip(1 / r, -8, 8),
                     np.zeros(2)], 1).astype(np.float32)
    for engine in ("numpy", "numba"):
        np.testing.assert_array_equal(sh.run(texcoords={0: tc}, engine=engine), want,
                                      err_msg=engine)
