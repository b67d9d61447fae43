"""Fragments per second through the slides' GeForce3 texture shader configuration.

Compiled kernel vs NumPy interpreter vs a hand-written Numba kernel of the same math.
Run: ``.venv/bin/python -m pytest benchmarks/bench_ts.py -m benchmark -s``.
"""
import time

import numba
import numpy as np
import pytest

from gpuemu import gl, programs, ts
from gpuemu.texture import kernels
from celproj.projection.mintex import make_min_texture

N = 400_000


@numba.njit(fastmath=False, error_model="numpy", nogil=True)
def _hand(tc, tx0, lv0, ip0, fp0, tx3, lv3, ip3, fp3, out):
    b0 = np.empty(4, np.float32)
    b3 = np.empty(4, np.float32)
    nan = np.float32(np.nan)
    for i in range(tc.shape[1]):
        q = tc[0, i, 3]
        kernels.sample(tx0, lv0, ip0, fp0, tc[0, i, 0] / q, tc[0, i, 1] / q, tc[0, i, 2] / q, nan, b0)
        m0, m1, m2 = b0[0], b0[1], b0[2]
        d1 = tc[1, i, 0] * m0 + tc[1, i, 1] * m1 + tc[1, i, 2] * m2
        d2 = tc[2, i, 0] * m0 + tc[2, i, 1] * m1 + tc[2, i, 2] * m2
        d3 = tc[3, i, 0] * m0 + tc[3, i, 1] * m1 + tc[3, i, 2] * m2
        kernels.sample(tx3, lv3, ip3, fp3, d1, d2, d3, nan, b3)
        out[i, 0] = b3[0]
        out[i, 1] = b3[1]
        out[i, 2] = b3[2]
        out[i, 3] = np.float32(1.0)


def _best(f, reps=3):
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


@pytest.mark.benchmark
def test_bench_geforce3_setup():
    shader = ts.assemble(programs.read("weiler2002/cellproj_geforce3.ts"))
    rng = np.random.default_rng(0)
    tc = {u: rng.uniform(0, 1, (N, 4)).astype(np.float32) for u in range(4)}
    tc[0][:, 3] = 1.25
    table = make_min_texture(32, gl.LINEAR)   # any RGB 3D texture works as the table
    textures = {0: make_min_texture(32, gl.LINEAR), 3: table}
    shader.run({u: v[:10] for u, v in tc.items()}, textures, engine="numba")  # compile
    t_numba = _best(lambda: shader.run(tc, textures, engine="numba", outputs=[3]))
    t_numpy = _best(lambda: shader.run(tc, textures, engine="numpy", outputs=[3]), reps=1)
    stack = np.stack([tc[u] for u in range(4)])
    p0, p3 = textures[0].packed(), textures[3].packed()
    out = np.empty((N, 4), np.float32)
    _hand(stack[:, :10], *p0, *p3, out[:10])
    t_hand = _best(lambda: _hand(stack, *p0, *p3, out))
    ref = shader.run(tc, textures, engine="numba", outputs=[3]).rgba[3]
    np.testing.assert_array_equal(ref, out)   # same math, same bits
    for name, t in (("compiled", t_numba), ("interpreter", t_numpy), ("hand-written", t_hand)):
        print(f"{name:>13}: {N / t / 1e6:7.2f} M fragments/s ({t * 1e3:.1f} ms for {N})")
