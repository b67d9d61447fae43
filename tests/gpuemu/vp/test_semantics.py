"""The one-definition table of gpuemu.vp.semantics: consistent with the parser, every element
function bit-identical on arrays and on Numba scalars, and the generated loop vectorised."""
from __future__ import annotations

import inspect
import pathlib

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpuemu import vp
from gpuemu._elementwise import NoAliasPipeline
from gpuemu.vp import compiler, ir, semantics

ROOT = pathlib.Path(__file__).resolve().parents[3]

# float32 values that exercise the rules: signed zeros, denormals (flushed on input, never
# produced), the normal range's ends, Inf, NaNs of both signs and odd payloads.
_SPECIAL_BITS = [0x00000000, 0x80000000, 0x00000001, 0x807FFFFF, 0x00800000, 0x80800000,
                 0x3F800000, 0xBF800000, 0x7F7FFFFF, 0xFF7FFFFF, 0x7F800000, 0xFF800000,
                 0x7FC00000, 0xFFC00000, 0x7F800001, 0xFFBFFFFF, 0x1F800000, 0x5F800000,
                 0x42FE0000, 0xC2FC0000, 0x3F000000, 0x40000000]
SPECIALS = np.array(_SPECIAL_BITS, np.uint32).view(np.float32)

floats32 = st.one_of(st.sampled_from(list(SPECIALS)),
                     st.floats(width=32, allow_nan=True, allow_infinity=True,
                               allow_subnormal=True).map(np.float32),
                     st.integers(-70, 170).map(np.float32))


def _bits(x) -> np.ndarray:
    return np.asarray(x, np.float32).view(np.uint32)


def test_table_matches_the_parsers_opcode_tables():
    assert set(semantics.TABLE) == set(ir.VP11_OPCODES)
    for name, op in semantics.TABLE.items():
        assert op.opcode == name
        assert op.arity == ir.OPCODE_ARITY[name], name
        assert op.scalar == (name in ir.SCALAR_OPCODES), name
        assert len(op.results) == 4
        for term in op.results:
            refs: set = set()
            semantics._refs(term, refs)
            assert all(0 <= r.k < op.arity for r in refs), name
            # a scalar operation reads the one component (.x after swizzle) only
            assert not op.scalar or all(r.comp == 0 for r in refs), name


def test_reads_follow_the_spec():
    sc = semantics.source_components
    x, y, z, w = range(4)
    assert sc("DST", 0, {x, y, z, w}) == {y, z} and sc("DST", 1, {x, y, z, w}) == {y, w}
    assert sc("DST", 0, {x}) == set() and sc("DST", 1, {w}) == {w}
    assert sc("DPH", 0, {x}) == {x, y, z} and sc("DPH", 1, {x}) == {x, y, z, w}
    assert sc("DP3", 1, {w}) == {x, y, z}
    assert sc("LIT", 0, {y}) == {x} and sc("LIT", 0, {z}) == {x, y, w}
    assert sc("LIT", 0, {x, w}) == set()                # constants 1
    assert sc("EXP", 0, {w}) == set() and sc("LOG", 0, {y}) == {x}
    assert sc("MAD", 2, {y, w}) == {y, w} and sc("RCP", 0, {z}) == {x}
    assert not semantics.TABLE["ABS"].negate and semantics.TABLE["SUB"].negate
    assert semantics.TABLE["ARL"].destination == "address"


def _arity(fn) -> int:
    return len(inspect.signature(fn).parameters)


def _lane_loop(fn, k):
    """A Numba loop calling ``fn`` on scalars read from arrays, as a kernel does (calling a
    jitted function from Python would pass each float32 through a float64, which quiets a
    signalling NaN)."""
    ins = ", ".join(f"a{j}" for j in range(k))
    src = (f"def loop({ins}, out):\n"
           f"    for i in range(a0.shape[0]):\n"
           f"        out[i] = fn({', '.join(f'a{j}[i]' for j in range(k))})\n")
    ns = {"fn": fn}
    exec(src, ns)
    return numba.njit(fastmath=False, error_model="numpy")(ns["loop"])


_LOOPS: dict = {}
_TUPLES = ("exp3", "log3")


def _loop(name, part=None):
    key = (name, part)
    if key not in _LOOPS:
        fn = semantics.ELEMENTS[name]
        k = _arity(fn)
        if part is not None:
            ns = {"fn": fn, "j": part}
            exec("def part(x):\n    return fn(x)[j]\n", ns)
            fn = numba.njit(ns["part"])
        _LOOPS[key] = _lane_loop(fn, k)
    return _LOOPS[key]


def _scalar_results(name, cols):
    """The scalar binding's results lane by lane (tuple results one part at a time)."""
    m = len(cols[0])
    if name in _TUPLES:
        parts = []
        for j in range(3):
            out = np.empty(m, np.float32)
            _loop(name, j)(*cols, out)
            parts.append(out)
        return tuple(parts)
    out = np.empty(m, np.int32 if name == "arl" else np.float32)
    _loop(name)(*cols, out)
    return out


@pytest.mark.parametrize("name", sorted(semantics.ELEMENTS))
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_element_function_same_bits_on_arrays_and_scalars(name, data):
    """One body, two bindings: NumPy arrays (the interpreter) and Numba scalars (kernels)."""
    fn = semantics.ELEMENTS[name]
    k = _arity(fn)
    cols = [np.array(data.draw(st.lists(floats32, min_size=1, max_size=16)), np.float32)
            for _ in range(k)]
    m = min(len(c) for c in cols)
    cols = [c[:m] for c in cols]
    with np.errstate(all="ignore"):
        arr = fn(*cols)
    got = _scalar_results(name, cols)
    if isinstance(arr, tuple):
        for j, part in enumerate(arr):
            assert np.array_equal(_bits(np.broadcast_to(part, (m,))), _bits(got[j])), (name, j, cols)
    else:
        a = np.broadcast_to(arr, (m,))
        if a.dtype == np.int32:
            assert np.array_equal(a, got), (name, cols)
        else:
            assert np.array_equal(_bits(a), _bits(got)), (name, cols)


@pytest.mark.parametrize("name", ["fadd_n", "fmul_n", "fadd_z", "fmul_z", "vmin", "vmax", "slt",
                                  "sge"])
def test_binary_element_functions_on_every_pair_of_specials(name):
    fn = semantics.ELEMENTS[name]
    a = np.repeat(SPECIALS, len(SPECIALS))
    b = np.tile(SPECIALS, len(SPECIALS))
    with np.errstate(all="ignore"):
        arr = fn(a, b)
    assert np.array_equal(_bits(arr), _bits(_scalar_results(name, [a, b])))


def test_arithmetic_results_are_canonical():
    a = np.repeat(SPECIALS, len(SPECIALS))
    b = np.tile(SPECIALS, len(SPECIALS))
    with np.errstate(all="ignore"):
        for fn in (semantics.fadd_n, semantics.fmul_n, semantics.fadd_z, semantics.fmul_z):
            r = fn(a, b)
            nan = r != r
            assert np.all(_bits(r[nan]) == 0x7FC00000)
            mag = _bits(r[~nan]) & 0x7FFFFFFF
            assert not np.any((mag != 0) & (mag < 0x00800000))       # no denormal result
        zero = (a == 0) | (b == 0)
        assert np.all(_bits(semantics.fmul_n(a, b)[zero]) == 0)     # 0 * anything = +0


def _cellproj_kernel_source():
    prog = vp.assemble((ROOT / "programs/weiler2002/cellproj.vp").read_text())
    consumed = [ir.OUTPUT_INDEX[k] for k in ("HPOS", "COL0", "TEX0", "TEX1", "TEX2", "TEX3")]
    return compiler.generate_source(prog.program, consumed)


def test_cellproj_kernel_is_branch_free_and_vectorised():
    """The slides' program compiles to a SIMD loop (the point of the branch-free rules, the
    record layout and the no-alias pipeline; docs/vp_semantics.md)."""
    src, attribs, outputs = _cellproj_kernel_source()
    loop = src[src.index("for i in"):]
    assert " if " not in loop                 # selects only (relative reads: a padded table)
    ns = dict(compiler._NAMESPACE)
    exec(src, ns)
    k = numba.njit(fastmath=False, error_model="numpy", nogil=True,
                   pipeline_class=NoAliasPipeline)(ns["vp_kernel"])
    n = 32
    rng = np.random.default_rng(0)
    params = rng.normal(size=(96, 4)).astype(np.float32)
    offset, rows = compiler.param_layout(vp.assemble(
        (ROOT / "programs/weiler2002/cellproj.vp").read_text()).program)
    table = np.zeros((rows, 4), np.float32)
    table[offset:offset + 96] = params
    args = [np.uint64(n), table, semantics.nonzero_mask(params)]
    args += [compiler.records(rng.normal(size=(n, 4))) for _ in attribs]
    args += [np.zeros(n, compiler.RECORD) for _ in outputs]
    k(*args)
    llvm = k.inspect_llvm(k.signatures[0])
    assert "x float>" in llvm            # <4 x float>, <8 x float>, ...: SIMD float arithmetic


def test_records_are_views_of_float32_rows():
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    r = compiler.records(a)
    assert r.shape == (3,) and np.shares_memory(r, a) and r[1]["z"] == 6.0
    f = np.asfortranarray(a)
    assert not np.shares_memory(compiler.records(f), f) and compiler.records(f)[2]["w"] == 11.0
