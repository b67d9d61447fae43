"""The NumPy interpreter and the compiled Numba kernel give bit-identical float32 results.

Bits are compared (NaN as NaN, -0 distinguished from +0) on every program shipped in
``programs/`` and on hypothesis-generated valid programs, over lanes of random and special
inputs. The number of distinct compiled kernels is kept modest (each costs ~0.5 s).
"""
from __future__ import annotations

import pathlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpuemu import vp
from gpuemu.vp import ir

from .strategies import vp_programs, vsp_programs

ROOT = pathlib.Path(__file__).resolve().parents[3]
PROGRAM_FILES = sorted(p for pat in ("programs/**/*.vp", "programs/**/*.vsp", "benchmarks/*.vp")
                       for p in ROOT.glob(pat))

SPECIALS = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 1e-40, -1e-40, 3e38, -3e38,
                     1.0, -1.0, 0.5, 2.0, 1e-30, 127.9, -64.5, 95.0, 1e20], np.float64)


def lanes(n: int, seed: int) -> dict:
    """Attributes for all 16 registers: specials in every position, then random values."""
    rng = np.random.default_rng(seed)
    out = {}
    for i in range(ir.NUM_ATTRIBS):
        a = rng.standard_normal((n, 4)) * 10.0 ** rng.integers(-3, 4, (n, 4))
        k = len(SPECIALS)
        a[: 4 * k] = SPECIALS[(np.arange(4 * k)[:, None] * (i + 1) + np.arange(4) * 7) % k]
        small = rng.integers(-3, 100, (n, 4)).astype(np.float64)   # useful ARL / index values
        pick = rng.random((n, 4)) < 0.2
        a = np.where(pick, small, a)
        out[i] = a
    return out


def params(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    p = rng.standard_normal((96, 4)) * 10.0 ** rng.integers(-2, 3, (96, 4))
    p[::7] = SPECIALS[(np.arange(0, 96, 7)[:, None] + np.arange(4)[None, :]) % len(SPECIALS)]
    p[1::11] = 0.0
    return p


def assert_same_bits(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype == np.float32 and b[k].dtype == np.float32
        diff = a[k].view(np.uint32) != b[k].view(np.uint32)
        assert not diff.any(), (k, np.argwhere(diff)[:5], a[k][diff][:5], b[k][diff][:5])


def run_both(prog: vp.VertexProgram, n: int, seed: int, rounding="nearest", outputs=None):
    inp = lanes(n, seed)
    c = params(seed + 1)
    a = prog.run(inp, c, engine="numpy", rounding=rounding, outputs=outputs)
    b = prog.run(inp, c, engine="numba", rounding=rounding, outputs=outputs)
    assert_same_bits(a, b)
    return a


@pytest.mark.parametrize("path", PROGRAM_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_programs(path):
    prog = vp.assemble(path.read_text(), str(path))
    if prog.kind == "VSP1.0":
        c = params(3)
        for v0 in ((1.0, 2.0, 3.0, 4.0), (np.nan, -0.0, np.inf, 1e-40)):
            a = prog.execute(c, v0, engine="numpy")
            b = prog.execute(c, v0, engine="numba")
            assert np.array_equal(a.view(np.uint32), b.view(np.uint32))
        return
    run_both(prog, 3000, 11)


def test_benchmark_program_both_roundings():
    path = ROOT / "benchmarks" / "cellproj_slides.vp"
    prog = vp.assemble(path.read_text(), str(path))
    run_both(prog, 2000, 5, rounding="zero")


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vp_programs(max_instructions=16))
def test_random_vertex_programs(program):
    prog = vp.VertexProgram(program)
    run_both(prog, 257, 1)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vp_programs(max_instructions=10))
def test_random_vertex_programs_round_toward_zero(program):
    run_both(vp.VertexProgram(program), 200, 2, rounding="zero")


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vsp_programs(max_instructions=12))
def test_random_state_programs(program):
    prog = vp.VertexProgram(program)
    c = params(9)
    for v0 in ((1.5, -2.0, 0.0, 3.0), (np.nan, -0.0, np.inf, -1e-40)):
        a = prog.execute(c, v0, engine="numpy")
        b = prog.execute(c, v0, engine="numba")
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vp_programs(kind="VP1.1", max_instructions=16, position_invariant=False))
def test_dead_code_elimination_keeps_consumed_outputs(program):
    """Consuming a subset of outputs gives exactly the full run's values for that subset."""
    prog = vp.VertexProgram(program)
    full = run_both(prog, 100, 4)
    part = run_both(prog, 100, 4, outputs=["HPOS"])
    assert np.array_equal(full["HPOS"].view(np.uint32), part["HPOS"].view(np.uint32))


ALL_OPCODES = """!!VP1.1
ARL A0.x, v[TEX0].x;
MOV R0, -v[OPOS].yzwx;
MUL R1, R0, c[A0.x+3];
ADD R2, R1, -v[OPOS];
MAD R3, R2, R0.x, c[A0.x-2];
RCP R4.x, R3.y;
RSQ R4.y, -R3.z;
RCC R4.z, R3.w;
DP3 R5.x, R3, R2;
DP4 R5.y, R3, R0;
DPH R5.z, R2, R1;
DST R6, R3, R4;
MIN R7, R6, -R2;
MAX R8, R2, R7.wzyx;
SLT R9, R8, R3;
SGE R10, R3, -R8;
EXP R11, R5.y;
LOG R6, R5.x;
LIT R7, R3;
SUB R8, R6, R7;
ABS R9, -R8;
MOV o[HPOS], R1;
MOV o[COL0], R2;  MOV o[COL1], R3;  MOV o[BFC0], R4;  MOV o[BFC1], R5;
MOV o[FOGC], R6;  MOV o[PSIZ], R7;  MOV o[TEX0], R8;  MOV o[TEX1], R9;
MOV o[TEX2], R10; MOV o[TEX3], R11; MOV o[TEX4].xz, R0;
END"""


@pytest.mark.parametrize("rounding", ["nearest", "zero"])
def test_every_opcode_on_special_values(rounding):
    prog = vp.assemble(ALL_OPCODES, "all_opcodes.vp")
    out = run_both(prog, 4000, 21, rounding=rounding)
    assert set(out) == set(ir.OUTPUT_NAMES) - {"TEX5", "TEX6", "TEX7"}
    assert np.isnan(out["COL1"]).any() and np.isinf(out["COL1"]).any()   # specials reached


PAIRWISE = """!!VP1.1
MOV R0, v[OPOS];
MOV R1, v[NRML];
MUL o[HPOS], R0, R1;
MAD o[COL0], R0, R1, R0.yzwx;
MIN o[COL1], R0, R1;
MAX o[BFC0], R0, R1;
SLT o[BFC1], R0, R1;
SGE o[FOGC], R0, R1;
SUB o[PSIZ], R0, R1;
DP4 o[TEX0], R0, R1;
DPH o[TEX1].x, R0, R1;
DP3 o[TEX1].y, R0, R1;
RCP o[TEX1].z, R0.x;
RSQ o[TEX1].w, R0.y;
DST o[TEX2], R0, R1;
LIT o[TEX3], R0;
EXP o[TEX4], R0.z;
LOG o[TEX5], R0.w;
ABS o[TEX6], -R0;
RCC o[TEX7], R1.w;
END"""


@pytest.mark.parametrize("rounding", ["nearest", "zero"])
def test_every_pair_of_special_values(rounding):
    """Each operation on every ordered pair of special values, in every component."""
    k = len(SPECIALS)
    a = np.repeat(SPECIALS, k)
    b = np.tile(SPECIALS, k)
    opos = np.stack([a, np.roll(a, 3), np.roll(a, 5), np.roll(a, 11)], axis=1)
    nrml = np.stack([b, np.roll(b, 3), np.roll(b, 5), np.roll(b, 11)], axis=1)
    prog = vp.assemble(PAIRWISE, "pairwise.vp")
    x = prog.run({"OPOS": opos, "NRML": nrml}, engine="numpy", rounding=rounding)
    y = prog.run({"OPOS": opos, "NRML": nrml}, engine="numba", rounding=rounding)
    assert_same_bits(x, y)
    # spot checks from the spec
    i = np.flatnonzero((a == 0) & np.signbit(a) & (b == 0) & ~np.signbit(b))[0]   # (-0, +0)
    assert x["BFC1"][i, 0] == 1.0 and x["FOGC"][i, 0] == 0.0      # SLT(-0,+0)=1, SGE=0
    assert not np.signbit(x["COL1"][i, 0]) and np.signbit(x["BFC0"][i, 0])      # MIN -> u, MAX -> t


# -- the vectorised kernel's own paths: unflushed float32 inputs, records, chunks -----------------

# float32 bit patterns the kernel must treat exactly as the interpreter does: denormals (the
# kernel flushes them as it loads them), NaNs of both signs with payloads (kept until
# arithmetic touches them), signed zeros, the ends of the normal range, Inf, small integers
# (ARL, relative reads in and out of c[0..95]).
_BITS = [0x00000000, 0x80000000, 0x00000001, 0x807FFFFF, 0x00400000, 0x00800000, 0x80800000,
         0x3F800000, 0xBF800000, 0x7F7FFFFF, 0xFF7FFFFF, 0x7F800000, 0xFF800000, 0x7FC00000,
         0xFFC00000, 0x7FC12345, 0xFF812345, 0x7F800001]
BIT_SPECIALS = np.array(_BITS, np.uint32).view(np.float32)
_f32 = st.one_of(st.sampled_from(list(BIT_SPECIALS)),
                 st.integers(-70, 170).map(np.float32),
                 st.floats(width=32, allow_subnormal=True).map(np.float32))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.lists(_f32, min_size=8, max_size=8), min_size=1, max_size=40))
def test_float32_inputs_with_special_bits_unflushed(rows):
    """float32 (N, 4) inputs go to the kernel as they are (no flushed copy); the kernel
    flushes what it loads and must give the interpreter's bits, and leave the inputs alone."""
    a = np.array(rows, np.float32)
    opos, nrml = np.ascontiguousarray(a[:, :4]), np.ascontiguousarray(a[:, 4:])
    keep = (opos.copy(), nrml.copy())
    prog = vp.assemble(PAIRWISE, "pairwise.vp")
    for rounding in ("nearest", "zero"):
        x = prog.run({"OPOS": opos, "NRML": nrml}, engine="numpy", rounding=rounding)
        y = prog.run({"OPOS": opos, "NRML": nrml}, engine="numba", rounding=rounding)
        assert_same_bits(x, y)
    assert np.array_equal(opos.view(np.uint32), keep[0].view(np.uint32))
    assert np.array_equal(nrml.view(np.uint32), keep[1].view(np.uint32))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(_f32, _f32, _f32, _f32), min_size=1, max_size=60),
       st.lists(_f32, min_size=384, max_size=384))
def test_every_opcode_and_relative_reads_on_special_bits(rows, cvals):
    """ALL_OPCODES (relative reads c[A0.x+3], c[A0.x-2] in and out of range) on hypothesis-
    drawn special float32 attributes and parameters."""
    v = np.array(rows, np.float32)
    c = np.array(cvals, np.float32).reshape(96, 4)
    prog = vp.assemble(ALL_OPCODES, "all_opcodes.vp")
    inp = {"OPOS": v, "TEX0": np.ascontiguousarray(v[:, ::-1])}
    assert_same_bits(prog.run(inp, c, engine="numpy"), prog.run(inp, c, engine="numba"))


def test_inputs_of_any_layout_and_dtype():
    """Fortran order, strided views, float64 with values that become denormal or overflow in
    float32, integers, (N, 1..3) arrays: converted the same way for both engines."""
    rng = np.random.default_rng(8)
    n = 301
    base = rng.standard_normal((n, 8)) * 10.0 ** rng.integers(-40, 40, (n, 8))
    with np.errstate(over="ignore"):
        base32 = base.astype(np.float32)
    inputs = {
        "OPOS": np.asfortranarray(base[:, :4]),
        "NRML": base32[:, ::2],                              # strided float32 view
        "COL0": base[:, 4:6],                                # (N, 2): (x, y, 0, 1)
        "TEX0": rng.integers(-3, 99, (n, 3)),                # integers, (N, 3)
    }
    prog = vp.assemble(ALL_OPCODES, "all_opcodes.vp")
    c = params(17)
    assert_same_bits(prog.run(inputs, c, engine="numpy"), prog.run(inputs, c, engine="numba"))


def test_lane_chunks_on_threads_give_one_call_bits(monkeypatch):
    """run_lanes splits the record arrays into slices for threads: the same bits."""
    from gpuemu.runtime import lanes as runtime_lanes
    prog = vp.assemble(ALL_OPCODES, "all_opcodes.vp")
    inp = lanes(997, 31)
    c = params(32)
    one = prog.run(inp, c, engine="numba")
    monkeypatch.setattr(runtime_lanes, "MIN_LANES_PER_THREAD", 7)
    monkeypatch.setenv("GPUEMU_THREADS", "3")
    assert runtime_lanes.lane_chunks(997) != [(0, 997)]
    assert_same_bits(one, prog.run(inp, c, engine="numba"))
