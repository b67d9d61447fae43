"""Fragments per second of the per-fragment operations (depth LEQUAL + "over" blending, rgba8)
for the NumPy (layered) and Numba (ordered loop) executors.

Run as a script (``python benchmarks/bench_fragment_ops.py [--n N] [--size S]``) or through
pytest (``pytest benchmarks/bench_fragment_ops.py -m benchmark -s``).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.pipeline.fragment_ops import apply_fragment_ops
from gpuemu.pipeline.fragments import Fragments
from gpuemu.pipeline.framebuffer import Framebuffer
from gpuemu.pipeline.state import FragmentOpsState


def run(n: int = 1_000_000, size: int = 256, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    x = rng.integers(0, size, n).astype(np.int32)
    y = rng.integers(0, size, n).astype(np.int32)
    z = rng.random(n).astype(np.float32)
    frags = Fragments(x, y, z, np.arange(n, dtype=np.int32), np.ones(n, bool))
    rgba = rng.random((n, 4)).astype(np.float32)
    st = FragmentOpsState()
    st.depth.enabled = True
    st.depth.func = gl.LEQUAL
    st.blend.enabled = True
    st.blend.set_func(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA)
    out = {}
    images = []
    for engine in ("numba", "numpy"):
        fb = Framebuffer(size, size)
        apply_fragment_ops(fb, frags.subset(slice(0, 1000)), rgba[:1000], st, engine=engine)
        fb = Framebuffer(size, size)
        t = time.perf_counter()
        apply_fragment_ops(fb, frags, rgba, st, engine=engine)
        dt = time.perf_counter() - t
        out[engine] = n / dt
        images.append(fb.color.tobytes())
        print(f"{engine:6s}: {n} fragments, depth complexity ~{n / size ** 2:.0f}: "
              f"{dt:.3f} s, {n / dt / 1e6:.2f} M fragments/s")
    assert images[0] == images[1], "executors disagree"
    return out


@pytest.mark.benchmark
def test_bench_fragment_ops():
    run()


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--size", type=int, default=256)
    a = ap.parse_args()
    run(a.n, a.size)
