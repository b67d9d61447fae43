"""The one-definition table of gpuemu.arbfp.semantics and the lane interface of the compiler:
the table agrees with the parser, every element function is bit-identical on arrays and Numba
scalars, and a kernel built by hand around lane_source() gives the engine's bits."""
from __future__ import annotations

import inspect

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpuemu.arbfp import assemble, compiler, ir, semantics
from tests.gpuemu.arbfp._textures import mipmapped_2d, unit_textures

SPECIALS = np.array([0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-40, -1e-40, 1e-38, 127.5, 128.0,
                     -126.0, -150.0, 3.4e38, np.inf, -np.inf, np.nan, np.pi, 1e4], np.float32)
floats32 = st.one_of(st.sampled_from(list(SPECIALS)),
                     st.floats(width=32, allow_subnormal=True).map(np.float32))


def same(a, b) -> bool:
    """Bits equal, NaN compared as NaN (IEEE arithmetic does not fix NaN payloads)."""
    a = np.asarray(a, np.float32)
    b = np.asarray(b, np.float32)
    return a.shape == b.shape and bool(np.all((a.view(np.uint32) == b.view(np.uint32))
                                              | (np.isnan(a) & np.isnan(b))))


def test_table_matches_the_parsers_opcode_tables():
    assert set(semantics.TABLE) == set(ir.OPCODES)
    for name, op in semantics.TABLE.items():
        if name in ir.SAMPLE_OPCODES:
            assert op.kind == "sample"
        elif name == "KIL":
            assert op.kind == "kill"
        elif name == "SWZ":
            assert op.kind == "swizzle"
        else:
            assert op.kind == "alu" and len(op.results) == 4, name
            n = (1 if name in ir.VECTOR1_OPCODES + ir.SCALAR_OPCODES else
                 2 if name in ir.BINARY_OPCODES + ir.BINSC_OPCODES else 3)
            assert op.arity == n, name
            assert op.scalar == (name in ir.SCALAR_OPCODES + ir.BINSC_OPCODES), name
            for term in op.results:
                refs: set = set()
                semantics._refs(term, refs)
                assert all(0 <= r.k < op.arity for r in refs), name
                assert not op.scalar or all(r.comp == 0 for r in refs), name


def test_reads_follow_the_spec():
    fp = assemble("!!ARBfp1.0 TEMP a, b; XPD a.x, b, b; DST a, b, b; LIT a.y, b; "
                  "SWZ a, b, -y, 0, 1, w; TEX a, b, texture[0], 2D; KIL b; "
                  "MOV result.color, a; END")
    xpd, dst, lit, swz, tex, kil = fp.program.instructions[:6]
    sc = semantics.source_components
    assert sc(xpd, 0, {0}) == {1, 2} and sc(xpd, 1, {0}) == {1, 2} and sc(xpd, 0, {3}) == set()
    assert sc(dst, 0, {0, 1, 2, 3}) == {1, 2} and sc(dst, 1, {0, 1, 2, 3}) == {1, 3}
    assert sc(lit, 0, {1}) == {0}
    assert sc(swz, 0, {0, 1, 2, 3}) == {1, 3} and sc(swz, 0, {1, 2}) == set()
    assert sc(tex, 0, {0}) == {0, 1, 2, 3} and sc(kil, 0, set()) == {0, 1, 2, 3}


def _lane_loop(fn, k: int):
    """A Numba loop applying ``fn`` to scalars read from arrays, as a kernel does."""
    ins = ", ".join(f"a{j}" for j in range(k))
    src = (f"def loop({ins}, out):\n    for i in range(a0.shape[0]):\n"
           f"        out[i] = fn({', '.join(f'a{j}[i]' for j in range(k))})\n")
    ns = {"fn": fn}
    exec(src, ns)
    return numba.njit(fastmath=False, error_model="numpy")(ns["loop"])


_LOOPS: dict = {}


@pytest.mark.parametrize("name", sorted(semantics.ELEMENTS))
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_element_function_same_bits_on_arrays_and_scalars(name, data):
    fn = semantics.ELEMENTS[name]
    k = len(inspect.signature(fn).parameters)
    if name not in _LOOPS:
        _LOOPS[name] = _lane_loop(fn, k)
    cols = [np.array(data.draw(st.lists(floats32, min_size=1, max_size=16)), np.float32)
            for _ in range(k)]
    m = min(len(c) for c in cols)
    cols = [c[:m] for c in cols]
    with np.errstate(all="ignore"):
        arr = np.broadcast_to(fn(*cols), (m,))
    out = np.empty(m, np.float32)
    _LOOPS[name](*cols, out)
    assert same(arr, out), (name, cols)


# -- lane_source: the program of one fragment inside another kernel -----------------------------

PROGRAM = """!!ARBfp1.0
TEMP a, b, c;
PARAM k = {0.5, -2, 3, 0.25};
TXB a, fragment.texcoord[0], texture[0], 2D;
TXP b, fragment.texcoord[1], texture[1], 3D;
MAD c, a, b, fragment.color;
DP3 b.x, c, k;
LG2 b.y, c.x; EX2 b.z, c.y; POW b.w, c.z, k.w;
SWZ_SAT c, b, -x, 0, 1, -w;
XPD a.xyz, c, b; SCS a.w, b.x;
KIL -fragment.texcoord[1];
CMP result.color, a, c, b;
MOV result.depth.z, b.w;
END
"""


def _fused_kernel(program):
    """A hand-written kernel in the style of a fused per-draw loop: attributes come from
    separate (N, 4) arrays into locals, parameters from a flat array, texture arguments
    under other names, results into differently named locals; lane_source's lines are
    pasted into the loop unchanged."""
    names = compiler.LaneNames(
        attrib="att{index}_{comp}", param="prm[{index} * 4 + {comp}]", lod="lod{unit}[j]",
        texture=("t{unit}_texels", "t{unit}_levels", "t{unit}_ip", "t{unit}_fp", "t{unit}_fmt"),
        max_bias="bias_max", color="col_{comp}", depth="dep_{comp}", keep="alive",
        prefix="fp_", lane="j")
    lane = compiler.lane_source(program, names)
    lines, namespace, data_args = lane          # the three main parts unpack
    assert lines == lane.lines and namespace is not None
    n_att = len(program.attribs)
    units = lane.units
    args = ["n", "prm", "bias_max"] + [f"att{i}" for i in range(n_att)]
    for u in units:
        args += [f"t{u}_texels", f"t{u}_levels", f"t{u}_ip", f"t{u}_fp", f"t{u}_fmt", f"lod{u}"]
    args += ["out_c", "out_d", "out_k"]
    src = [f"def fused({', '.join(args)}):"]
    src += ["    " + ln for ln in lane.setup]
    src.append("    for j in range(n):")
    for i in range(n_att):
        for c in range(4):
            src.append(f"        att{i}_{c} = att{i}[j, {c}]")
    src += ["        " + ln for ln in lines]
    for c, ch in enumerate("xyzw"):
        src.append(f"        out_c[j, {c}] = col_{ch}")
        src.append(f"        out_d[j, {c}] = dep_{ch}")
    src.append("        out_k[j] = alive")
    src.append("    return 0")
    text = "\n".join(src) + "\n"
    bound = set(args) | {f"att{i}_{c}" for i in range(n_att) for c in range(4)}
    assert set(data_args) <= bound, set(data_args) - bound
    ns = dict(namespace)
    exec(text, ns)
    return numba.njit(fastmath=False, error_model="numpy")(ns["fused"]), units, text


def test_a_kernel_built_around_lane_source_gives_the_engines_bits():
    fp = assemble(PROGRAM)
    prog = fp.program
    kernel, units, text = _fused_kernel(prog)
    assert "fp_t0_x" in text and "alive = True" in text and "kp" not in text
    rng = np.random.default_rng(5)
    n = 400
    tc0 = rng.uniform(-1, 2, (n, 4)).astype(np.float32)
    tc0[:, 3] = rng.uniform(-6, 6, n)
    tc1 = rng.uniform(0.1, 2, (n, 4)).astype(np.float32)
    tc1[::7] *= -1
    inputs = {"texcoord0": tc0, "texcoord1": tc1, "color": rng.random((n, 4))}
    textures = {0: mipmapped_2d(), 1: unit_textures()[1]}
    lods = {0: rng.uniform(-1, 4, n).astype(np.float32)}
    ref = fp.run(inputs, textures, engine="numpy", lods=lods)
    eng = fp.run(inputs, textures, engine="numba", lods=lods)
    attribs, params, n = fp._setup(inputs, None, None, None, n)
    args = [n, np.ascontiguousarray(params.reshape(-1)), np.float32(fp.max_lod_bias)]
    args += [np.ascontiguousarray(a, np.float32) for a in attribs]
    from gpuemu.arbfp.interpreter import texture_for
    for u in units:
        t = texture_for(textures, u, prog.texture_targets[u])
        pk = t.packed()
        args += [pk.texels, pk.levels, pk.iparams, pk.fparams,
                 compiler.FORMAT_CODES[t.base_format],
                 lods.get(u, np.zeros(n, np.float32))]
    oc, od, ok = np.empty((n, 4), np.float32), np.empty((n, 4), np.float32), np.ones(n, bool)
    kernel(*args, oc, od, ok)
    for r in (ref, eng):
        assert same(oc, r.color) and same(od[:, 2], r.depth) and np.array_equal(ok, r.keep)
    assert not ok.all() and ok.any()


def test_the_engines_kernel_is_a_loop_around_lane_source():
    prog = assemble(PROGRAM).program
    lane = compiler.lane_source(prog)
    src, units = compiler.generate_source(prog)
    loop = src[src.index("    for i in range(n):\n") + len("    for i in range(n):\n"):]
    assert loop.startswith("\n".join("        " + ln for ln in lane.lines) + "\n")
    head = src[:src.index("    for i in range(n):")]
    assert all(("    " + ln) in head for ln in lane.setup)
    assert units == lane.units == (0, 1)
    assert set(lane.data_args) == {"A", "P", "maxb", "tx0", "lv0", "ip0", "fq0", "fm0", "lam0",
                                   "tx1", "lv1", "ip1", "fq1", "fm1", "lam1"}
