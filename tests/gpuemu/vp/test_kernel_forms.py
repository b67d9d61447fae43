"""The compiled kernel's cheaper forms of the rules give the interpreter's bits.

The kernel (docs/vp_semantics.md, "Branch-free forms") computes arithmetic without NaN
canonicalisation (``semantics.RAW``) and canonicalises only where NaN bits are read, takes a
parameter factor's zero rule as a per-draw mask (``semantics.MASKED``) and reads relative
addresses from a zero-padded table. Here: the properties those forms rely on, on special
float32 bit patterns, on arrays and on Numba scalars; then programs that move NaNs, signed
zeros, denormals and infinities through every place where the kernel canonicalises (or does
not), checked bit for bit against the interpreter and, where the spec fixes a value, against
that value.
"""
from __future__ import annotations

import pathlib

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpuemu import vp
from gpuemu.vp import compiler, ir, semantics

from .test_engines_identical import assert_same_bits

ROOT = pathlib.Path(__file__).resolve().parents[3]
_BITS = [0x00000000, 0x80000000, 0x00000001, 0x807FFFFF, 0x00800000, 0x80800000, 0x3F800000,
         0xBF800000, 0x7F7FFFFF, 0xFF7FFFFF, 0x7F800000, 0xFF800000, 0x7FC00000, 0xFFC00000,
         0x7F812345, 0xFFFFFFFF, 0x7F800001, 0x1F800000, 0x5F800000, 0x42FE0000, 0xC3000000,
         0x0C000000, 0x8C000000, 0x72000000, 0x3F000000, 0x40000000]
SPECIALS = np.array(_BITS, np.uint32).view(np.float32)
# NaNs an arithmetic result or an input may carry instead of +NaN
OTHER_NANS = np.array([0xFFC00000, 0x7F812345, 0xFFFFFFFF, 0x7F800001], np.uint32).view(np.float32)
floats32 = st.one_of(st.sampled_from(list(SPECIALS)),
                     st.floats(width=32, allow_subnormal=True).map(np.float32))


def _bits(x) -> np.ndarray:
    return np.asarray(x, np.float32).view(np.uint32)


def _flushed(x):
    return semantics.flush_denormals(np.asarray(x, np.float32))


_LOOPS: dict = {}


def _scalar(fn, *cols, out_dtype=np.float32):
    """``fn`` called lane by lane inside a Numba loop (as a kernel calls it)."""
    key = (fn, len(cols), out_dtype)
    if key not in _LOOPS:
        ins = ", ".join(f"a{j}" for j in range(len(cols)))
        src = (f"def loop({ins}, out):\n    for i in range(a0.shape[0]):\n"
               f"        out[i] = fn({', '.join(f'a{j}[i]' for j in range(len(cols)))})\n")
        ns = {"fn": fn}
        exec(src, ns)
        _LOOPS[key] = numba.njit(fastmath=False, error_model="numpy")(ns["loop"])
    out = np.empty(len(cols[0]), out_dtype)
    _LOOPS[key](*cols, out)
    return out


def _pairs():
    a = _flushed(np.repeat(SPECIALS, len(SPECIALS)))
    b = _flushed(np.tile(SPECIALS, len(SPECIALS)))
    return a, b


# -- the element-level properties ----------------------------------------------------------------

@pytest.mark.parametrize("fn", sorted(semantics.RAW, key=lambda f: f.__name__),
                         ids=lambda f: f.__name__)
def test_raw_forms_differ_only_in_nan_bits(fn):
    raw = semantics.RAW[fn]
    k = fn.__code__.co_argcount
    cols = _pairs()[:k] if k == 2 else (_flushed(SPECIALS),)
    with np.errstate(all="ignore"):
        want = fn(*cols)
        got_a = raw(*cols)
    got_s = _scalar(raw, *cols)
    for got in (got_a, got_s):
        nan = want != want
        assert np.array_equal(nan, got != got)
        assert np.array_equal(_bits(want[~nan]), _bits(got[~nan]))
        assert np.all(_bits(want[nan]) == 0x7FC00000)
        mag = _bits(got[~nan]) & 0x7FFFFFFF
        assert not np.any((mag != 0) & (mag < 0x00800000))      # no denormal result


@pytest.mark.parametrize("fn", sorted(semantics.PAYLOAD_BLIND, key=lambda f: f.__name__),
                         ids=lambda f: f.__name__)
def test_payload_blind_functions_ignore_nan_bits(fn):
    """Replacing a NaN operand by a NaN of any sign and payload changes no result bit (after
    nan_canon): why the kernel may feed them raw results."""
    k = fn.__code__.co_argcount
    base = [_flushed(np.roll(np.repeat(SPECIALS, len(SPECIALS)), 7 * j)) for j in range(k)]
    for j in range(k):
        base[j][:: 5 + j] = semantics.NAN
    with np.errstate(all="ignore"):
        want = fn(*base)
        for other in OTHER_NANS:
            cols = [np.where(c != c, other, c).astype(np.float32) for c in base]
            got = fn(*cols)
            got_s = [_scalar(fn, *cols, out_dtype=np.int32)] if fn is semantics.arl else None
            if isinstance(want, tuple):
                for w, g in zip(want, got):
                    assert np.array_equal(_bits(semantics.nan_canon(w)), _bits(semantics.nan_canon(g)))
            elif fn is semantics.arl:
                assert np.array_equal(want, got) and np.array_equal(want, got_s[0])
            else:
                assert np.array_equal(_bits(semantics.nan_canon(want)),
                                      _bits(semantics.nan_canon(got)))
                assert np.array_equal(_bits(semantics.nan_canon(want)),
                                      _bits(semantics.nan_canon(_scalar(fn, *cols))))


@pytest.mark.parametrize("fn", sorted(semantics.MASKED, key=lambda f: f.__name__),
                         ids=lambda f: f.__name__)
def test_masked_zero_rule_equals_the_compare(fn):
    raw, masked = semantics.RAW[fn], semantics.MASKED[fn]
    a, b = _pairs()
    m = semantics.nonzero_mask(b)
    assert m.dtype == np.int32 and set(np.unique(m)) <= {0, -1}
    assert np.array_equal(m == 0, b == 0)                        # -0 and +0 are zeros
    with np.errstate(all="ignore"):
        want = raw(a, b)
        got = masked(a, b, m)
    got_s = _scalar(masked, a, b, m)
    for g in (got, got_s):
        assert np.array_equal(_bits(semantics.nan_canon(want)), _bits(semantics.nan_canon(g)))
    # spec: (+/-)0 times anything (Inf, NaN) is +0, whichever factor is the zero
    zero = (a == 0) | (b == 0)
    assert np.all(_bits(got[zero]) == 0) and np.all(_bits(got_s[zero]) == 0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(floats32, floats32), min_size=1, max_size=32))
def test_masked_and_raw_multiplies_on_drawn_bits(rows):
    a = _flushed([r[0] for r in rows])
    b = _flushed([r[1] for r in rows])
    m = semantics.nonzero_mask(b)
    with np.errstate(all="ignore"):
        for fn in semantics.MASKED:
            want = fn(a, b)
            for got in (semantics.MASKED[fn](a, b, m), _scalar(semantics.MASKED[fn], a, b, m),
                        semantics.RAW[fn](b, a)):                 # and commuted
                assert np.array_equal(_bits(want), _bits(semantics.nan_canon(got)))


def test_nan_canon_and_selections():
    x = SPECIALS.copy()
    for got in (semantics.nan_canon(x), _scalar(semantics.nan_canon, x)):
        nan = x != x
        assert np.all(_bits(got[nan]) == 0x7FC00000)
        assert np.array_equal(_bits(got[~nan]), _bits(x[~nan]))   # denormals untouched
    a, b = _pairs()
    for fn in semantics.SELECTIONS:
        k = fn.__code__.co_argcount
        cols = (a, b)[:k]
        r = _bits(fn(*cols))
        ok = np.zeros(r.shape, bool)
        for c in (*cols, np.full_like(a, semantics.ZERO)):
            ok |= r == _bits(c)
        assert ok.all(), fn.__name__                           # one operand's bits, or +0


def test_rsq_raw_never_denormal_and_specials():
    # RSQ(+-0) = +Inf, RSQ(-4) = 0.5, RSQ(FLT_MAX) ~ 2^-64 (VP 2.14.1.10.7): no flush needed
    x = np.array([0.0, -0.0, -4.0, np.finfo(np.float32).max, np.inf], np.float32)
    with np.errstate(divide="ignore"):
        got = semantics.rsq_raw(x)
    assert np.isposinf(got[0]) and np.isposinf(got[1]) and got[2] == 0.5
    assert 5.42e-20 < got[3] < 5.43e-20 and _bits(got[4]) == 0


# -- programs through both engines ------------------------------------------------------------

NAN_FLOWS = """!!VP1.1
ADD R0, v[OPOS], -v[OPOS];        # Inf - Inf: an arithmetic NaN (raw in the kernel)
MUL R1, R0, c[0];                 # NaN * parameter (masked zero rule), 0 * NaN = +0
MOV o[HPOS], -R0;                 # -(+NaN) = -NaN: negation of a raw value, stored
ABS R2, R0;                       # ABS reads the sign: (+NaN >= 0) is false -> -NaN
MOV o[COL0], R2;
SLT o[COL1], R0, v[NRML];         # +NaN is above +Inf in the SLT order
SGE o[BFC0], -R0, v[NRML];
MIN R3, R0, v[NRML];              # raw NaN against an attribute that may carry a payload
MAX R4, R0, c[1];                 # raw NaN against a parameter
MOV o[BFC1], R3;
MOV o[FOGC], R4;
MIN R5, R0, R1;                   # two raw values: stays raw, canonical when stored
MOV o[PSIZ], R5;
MOV R6, -R1;                      # negated raw value held in a register
ADD o[TEX0], R6, v[NRML];
MOV o[TEX1], R6;
DST o[TEX2], -R0, R1;             # DST passes t.z and u.w through
LIT o[TEX3], R0;
EXP o[TEX4], R0.x;
LOG o[TEX5], -R0.y;
RCC o[TEX6].x, R0.z;
SUB o[TEX6].yzw, R0, -R1;
DP4 o[TEX7], R1, -R0;
END"""


def _special_rows(n_lanes: int, seed: int):
    rng = np.random.default_rng(seed)
    k = len(SPECIALS)
    idx = (np.arange(n_lanes)[:, None] * np.array([1, 3, 5, 7]) + np.arange(4)) % k
    a = SPECIALS[idx]
    b = SPECIALS[(idx * 11 + 5) % k]
    pick = rng.random((n_lanes, 4)) < 0.3
    a = np.where(pick, rng.standard_normal((n_lanes, 4)).astype(np.float32) * 100, a)
    return np.ascontiguousarray(a, np.float32), np.ascontiguousarray(b, np.float32)


def _params(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    c = rng.standard_normal((96, 4)).astype(np.float32)
    c[0] = (0.0, -0.0, np.inf, 2.0)                              # zeros of both signs, Inf
    c[1] = np.array([0x7F812345, 0xFFC00000, 0x00000001, 0x80000000], np.uint32).view(np.float32)
    c[2] = np.array([-np.inf, np.nan, 3e38, 1e-30], np.float32)
    return c


@pytest.mark.parametrize("rounding", ["nearest", "zero"])
def test_nan_flows_bit_identical(rounding):
    prog = vp.assemble(NAN_FLOWS, "nan_flows.vp")
    opos, nrml = _special_rows(700, 3)
    opos[:4] = np.inf                                            # Inf - Inf in every component
    c = _params(4)
    inp = {"OPOS": opos, "NRML": nrml}
    a = prog.run(inp, c, engine="numpy", rounding=rounding)
    b = prog.run(inp, c, engine="numba", rounding=rounding)
    assert_same_bits(a, b)
    # values the spec fixes, in the lanes where v[OPOS] = +Inf (R0 = +NaN, R1 = 0 * ... )
    assert np.all(_bits(a["HPOS"][:4]) == 0xFFC00000)            # -(+NaN): sign flipped
    assert np.all(_bits(a["COL0"][:4]) == 0xFFC00000)            # ABS(+NaN) = -(+NaN)
    assert np.all(a["COL1"][:4] == 0.0)                          # SLT(+NaN, u) = 0
    assert np.all(_bits(a["TEX3"][:4, 0]) == 0x3F800000) and np.all(a["TEX3"][:4, 3] == 1.0)
    assert np.all(a["TEX4"][:4, 3] == 1.0) and np.all(np.isnan(a["TEX4"][:4, :3]))


RELATIVE_EDGES = """!!VP1.0
ARL A0.x, v[TEX0].x;
MOV o[TEX0], c[A0.x - 64];
MOV o[TEX1], c[A0.x + 63];
MUL o[TEX2], v[OPOS], c[A0.x + 0];
ARL A0.x, v[TEX0].y;
ADD o[TEX3], -c[A0.x + 5], v[OPOS];
MOV o[HPOS], v[OPOS];
END"""


def test_relative_reads_at_the_edges_of_the_padded_table():
    prog = vp.assemble(RELATIVE_EDGES, "relative_edges.vp")
    assert compiler.param_layout(prog.program) == (128, 128 + 160 + 63 + 1)
    src = compiler.generate_source(prog.program, [ir.OUTPUT_INDEX[k] for k in
                                                  ("HPOS", "TEX0", "TEX1", "TEX2", "TEX3")])[0]
    assert " if " not in src[src.index("for i in"):]             # no range test per vertex
    x = np.array([-1e20, -np.inf, np.nan, -65.0, -64.5, -64.0, -1.0, -0.5, 0.0, 31.99, 32.0,
                  63.0, 64.0, 95.0, 96.0, 158.5, 159.0, 160.0, 161.0, 1e20, np.inf], np.float32)
    n = len(x)
    tex0 = np.stack([x, x[::-1], x, x], axis=1).astype(np.float32)
    opos = np.ones((n, 4), np.float32)
    c = (np.arange(384, dtype=np.float32).reshape(96, 4) + 1.0)
    inp = {"OPOS": opos, "TEX0": tex0}
    a = prog.run(inp, c, engine="numpy")
    b = prog.run(inp, c, engine="numba")
    assert_same_bits(a, b)
    # spec (item 12): index A0.x + k outside 0..95 reads (0, 0, 0, 0); A0.x = floor, clamped
    a0 = np.clip(np.where(np.isnan(x), -64, np.floor(np.nan_to_num(x, posinf=1e9, neginf=-1e9))),
                 semantics.ARL_MIN, semantics.ARL_MAX).astype(int)
    for name, k in (("TEX0", -64), ("TEX1", 63)):
        i = a0 + k
        want = np.where(((i >= 0) & (i <= 95))[:, None], c[np.clip(i, 0, 95)], 0.0)
        assert np.array_equal(a[name], want.astype(np.float32)), name


EDGES = """!!VP1.1
RCP o[HPOS].x, v[OPOS].x;
RCP o[HPOS].y, v[OPOS].y;
RSQ o[HPOS].z, v[OPOS].z;
RSQ o[HPOS].w, v[OPOS].w;
EXP o[TEX0], v[NRML].x;
LOG o[TEX1], v[NRML].y;
LIT o[TEX2], v[COL0];
MOV R0, v[NRML];
MUL o[TEX3], v[OPOS], R0;
RCC o[TEX4].x, v[OPOS].x;
MAD o[TEX4].yzw, v[OPOS], c[0], R0;
END"""


def test_edges_of_the_rules():
    """-0, denormals in (flushed) and out (flushed), Inf, RCP(0), RSQ(-0), huge exponents
    for EXP/LOG/LIT: both engines, and the spec's values."""
    f = np.float32
    den = np.array([0x00000001, 0x807FFFFF], np.uint32).view(np.float32)
    opos = np.array([[0.0, -0.0, -0.0, 0.0], [den[0], den[1], den[1], -4.0],
                     [np.inf, -np.inf, -np.inf, 3e38], [3e38, -3e38, 1e-38, 2.0]], f)
    nrml = np.array([[127.999, 2.0 ** -126, 0.0, 1], [128.0, 3e38, 0, 1],
                     [-126.0, den[0], 0, 1], [-127.5, np.inf, 0, 1]], f)
    col0 = np.array([[1.0, 0.0, 0, 0.0], [1.0, 0.0, 0, 200.0], [1.0, den[0], 0, -200.0],
                     [1.0, np.inf, 0, 127.99]], f)
    c = np.zeros((96, 4), f)
    c[0] = (1e-30, -0.0, np.inf, 1e-20)
    inp = {"OPOS": opos, "NRML": nrml, "COL0": col0}
    for rounding in ("nearest", "zero"):
        a = prog_edges().run(inp, c, engine="numpy", rounding=rounding)
        b = prog_edges().run(inp, c, engine="numba", rounding=rounding)
        assert_same_bits(a, b)
    a = prog_edges().run(inp, c, engine="numba")
    h = a["HPOS"]
    assert np.isposinf(h[0, 0]) and np.isneginf(h[0, 1])         # RCP(+0) = +Inf, RCP(-0) = -Inf
    assert np.isposinf(h[0, 2])                                  # RSQ(-0) = +Inf
    assert np.isposinf(h[1, 0]) and np.isneginf(h[1, 1])         # denormal in: +-0 -> +-Inf
    assert h[1, 3] == 0.5                                        # RSQ(-4) = 0.5
    assert _bits(h[2, 0]) == 0 and _bits(h[2, 1]) == 0x80000000  # RCP(+-Inf) = +-0
    assert _bits(h[3, 0]) == 0 and _bits(h[3, 1]) == 0x80000000  # 1/3e38 denormal -> +-0
    t0 = a["TEX0"]
    assert t0[0, 0] == 2.0 ** 127 and t0[0, 3] == 1.0
    assert np.isposinf(t0[1, 0]) and t0[1, 1] == 0 and np.isposinf(t0[1, 2])   # overflow
    assert t0[2, 0] == 2.0 ** -126
    assert np.all(t0[3, :3] == 0) and t0[3, 3] == 1.0                          # underflow
    t1 = a["TEX1"]
    assert t1[0, 0] == -126 and t1[0, 1] == 1.0 and t1[0, 2] == -126.0         # LOG(FLT_MIN)
    assert t1[1, 0] == 127                                                     # LOG(3e38)
    assert np.isneginf(t1[2, 0]) and t1[2, 1] == 1 and np.isneginf(t1[2, 2])   # denormal -> 0
    assert np.isposinf(t1[3, 0]) and np.isposinf(t1[3, 2])                     # LOG(Inf)
    t2 = a["TEX2"]
    assert t2[0, 2] == 1.0                                       # 0^0 = 1
    assert t2[1, 2] == 0.0                                       # 0^128-eps = 0
    assert np.isposinf(t2[2, 2])                                 # (flushed 0)^-128 = +Inf
    assert np.isposinf(t2[3, 2])                                 # Inf^127.99
    t3 = a["TEX3"]
    assert np.all(_bits(t3[0]) == 0)                             # 0 * x = +0, also -0 * x
    assert _bits(t3[2, 2]) == 0                                  # -Inf * (flushed) 0 = +0
    assert _bits(t3[3, 2]) == 0                                  # 1e-38 * 0 = +0
    t4 = a["TEX4"]
    assert t4[0, 0] == np.float32(2.0 ** 64) and t4[2, 0] == np.float32(2.0 ** -64)   # RCC


def prog_edges():
    return vp.assemble(EDGES, "edges.vp")


def test_generated_forms_in_the_cellproj_kernel():
    prog = vp.assemble((ROOT / "programs/weiler2002/cellproj.vp").read_text())
    consumed = [ir.OUTPUT_INDEX[k] for k in ("HPOS", "COL0", "TEX0", "TEX1", "TEX2", "TEX3")]
    src = compiler.generate_source(prog.program, consumed)[0]
    loop = src[src.index("for i in"):]
    assert "fadd_n(" not in loop and "fmul_n(" not in loop      # arithmetic in raw form
    assert "fmul_n_rawm(" in loop and "Mc0_x = Z[0, 0]" in src   # the MVP rows' zero rules
    assert "o0[i].x = nan_canon(o0_x)" in loop                   # HPOS canonical when stored
    assert "o1[i].x = o1_x" in loop                              # COL0 = v[COL0].w: exact bits
