"""Generated kernels: specialisation, caching, dead-code elimination."""
from __future__ import annotations

import numpy as np

from gpuemu import vp
from gpuemu.vp import compiler, ir

TEXT = ("!!VP1.0 MOV R0, v[NRML]; MUL R1.xy, -v[COL0].wzyx, c[3]; MOV o[COL0], R1;"
        " DP4 o[HPOS].x, c[0], v[OPOS]; MOV o[TEX2].z, v[TEX5].w; END")


def test_source_is_specialised():
    prog = vp.parse(TEXT)
    src, attribs, outputs = compiler.generate_source(prog, [0, 1, 9])
    assert "v2" not in attribs                    # MOV R0, v[NRML] is dead
    assert attribs == (0, 3, 13) and outputs == (0, 1, 9)
    assert "v3_x" not in src and "v3_y" not in src and "s0x = -v3_w" in src and "s0y = -v3_z" in src
    assert "R1_x = rx" in src and "R1_z = rz" not in src   # only masked components computed
    assert "c3_x = P[3, 0]" in src and "c3_z" not in src
    assert "for i in range(n)" in src and "fmul_n" in src


def test_dead_code_elimination_by_consumed_outputs():
    prog = vp.parse(TEXT)
    src, attribs, outputs = compiler.generate_source(prog, [ir.OUTPUT_INDEX["HPOS"]])
    assert attribs == (0,) and outputs == (0,)
    # c[0] is a parameter: its zero rule comes as a mask; arithmetic in raw form, the output
    # made canonical when stored
    assert "fmul_n_rawm(s1x, s0x, Mc0_x)" in src and src.count("# ") == 1
    assert "Mc0_x = Z[0, 0]" in src and "o0[i].x = nan_canon(o0_x)" in src


def test_rounding_changes_the_code():
    prog = vp.parse(TEXT)
    src = compiler.generate_source(prog, [0], rounding="zero")[0]
    assert "fmul_z" in src and "fmul_n" not in src


def test_cache_key():
    prog = vp.parse(TEXT)
    a = compiler.compile_program(prog, [0, 1])
    assert compiler.compile_program(vp.parse(TEXT, "other.vp"), [1, 0]) is a   # same program
    assert compiler.compile_program(prog, [0]) is not a
    assert compiler.compile_program(prog, [0, 1], "zero") is not a


def test_parallel_kernel_identical():
    prog = vp.assemble("!!VP1.0 ARL A0.x, v[TEX0].x; MAD R0, v[OPOS], c[A0.x+1], v[OPOS].wzyx;"
                       " RSQ R1.y, R0.x; EXP R2, R0.y; LOG R3, R0.z; LIT R4, R0;"
                       " ADD o[HPOS], R1.y, R2; MUL o[TEX0], R3, R4; END")
    rng = np.random.default_rng(1)
    inp = {"OPOS": rng.standard_normal((5000, 4)) * 30, "TEX0": rng.integers(-2, 97, (5000, 4))}
    c = rng.standard_normal((96, 4))
    a = prog.run(inp, c, engine="numba")
    b = prog.run(inp, c, engine="numba", parallel=True)
    d = prog.run(inp, c, engine="numpy")
    for k in a:
        assert np.array_equal(a[k].view(np.uint32), b[k].view(np.uint32))
        assert np.array_equal(a[k].view(np.uint32), d[k].view(np.uint32))
