"""The vertex-program engine on the cell-projection program, against two hand-written kernels.

Measures, in one run and one thread, per 10^6 vertices:

* **engine**: ``VertexProgram.run(engine="numba")`` of ``programs/weiler2002/cellproj.vp`` as
  celproj runs it (inputs OPOS, COL0, TEX0 as float32 (N, 4) arrays; outputs HPOS, COL0,
  TEX0..TEX3), everything included: input checks, output allocation, the kernel;
* **hand-written, rules**: a Numba kernel of the same math written by hand the usual way
  (scalar, (N, 4) indexing, ``if`` branches for the rules: 0 * anything = +0, NaN canonical,
  denormals flushed, the RCP/RSQ specials, out-of-range relative reads give 0), checked to be
  bit-identical to the engine;
* **bare arithmetic**: the same kernel with plain float32 ``+ - * /`` and no rules (not
  bit-identical: on these inputs it agrees to 1e-4 except on the rare lanes whose ray
  parameter is near 0).

Also the engine on ``benchmarks/cellproj_slides.vp`` (the slides' listings alone) and the
engine on two threads (``GPUEMU_THREADS=2``, as a draw of 65,536 vertices or more runs it;
wall time and the process's CPU time).

Both hand-written kernels allocate their six outputs in the timed call, as the engine does;
each case's previous results are kept alive during its next call (see ``keep`` in
:func:`measure`); the kernel writing into outputs it wrote before is shown too.
Each case is timed ``repeat`` times, interleaved, best of; wall time and the thread's CPU
time are both reported (on a shared machine the CPU time is the steadier one) and the ratios
are taken from the same run.

``--baseline DIR`` also times the engine of another source tree (``DIR`` put first on
``PYTHONPATH`` in a subprocess, before and after this run; best of both).

Run ``python benchmarks/bench_vp_engine.py [N] [--baseline DIR]`` or
``pytest -m benchmark benchmarks/bench_vp_engine.py``. Target: engine <= 15 ms per 10^6
vertices.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import pathlib
import subprocess
import sys
import time

import numba
import numpy as np
import pytest

from gpuemu import vp

ROOT = pathlib.Path(__file__).resolve().parents[1]
CELLPROJ = ROOT / "programs" / "weiler2002" / "cellproj.vp"
OUTPUTS = ("HPOS", "COL0", "TEX0", "TEX1", "TEX2", "TEX3")
SLIDES = ROOT / "benchmarks" / "cellproj_slides.vp"     # the slides' listings, 23 instructions
SLIDES_OUTPUTS = ("HPOS", "COL0", "TEX0")

F32 = np.float32
ZERO = F32(0.0)
ONE = F32(1.0)
FLT_MIN = F32(2.0 ** -126)
NAN = np.frombuffer(np.uint32(0x7FC00000).tobytes(), np.float32)[0]
_J = dict(fastmath=False, error_model="numpy", nogil=True)


# -- the rules, written the usual scalar way (branches) ---------------------------------------

@numba.njit(**_J)
def _fix(r):
    if r != r:
        return NAN
    if abs(r) < FLT_MIN:
        return r * ZERO
    return r


@numba.njit(**_J)
def _add(a, b):
    return _fix(a + b)


@numba.njit(**_J)
def _mul(a, b):
    if a == ZERO or b == ZERO:
        return ZERO
    return _fix(a * b)


@numba.njit(**_J)
def _rcp(x):
    return _fix(ONE / x)


@numba.njit(**_J)
def _rsq(x):
    return _fix(F32(1.0 / math.sqrt(np.float64(abs(x)))))


@numba.njit(**_J)
def _sge(t, u):
    tn = t != t
    un = u != u
    tneg = math.copysign(1.0, t) < 0.0
    uneg = math.copysign(1.0, u) < 0.0
    if tn or un:
        ct = (0 if tneg else 2) if tn else 1
        cu = (0 if uneg else 2) if un else 1
        return ZERO if ct < cu else ONE
    if t < u or (t == u and t == ZERO and tneg and not uneg):
        return ZERO
    return ONE


@numba.njit(**_J)
def _arl(x):
    f = np.floor(x)
    if f != f or f < -64:
        return -64
    if f > 160:
        return 160
    return int(f)


@numba.njit(**_J)
def _flush(x):
    if abs(x) < FLT_MIN:
        return x * ZERO
    return x


@numba.njit(**_J)
def hand_rules(n, P, pos, col, tex, hpos, col0, tex0, tex1, tex2, tex3):
    """programs/weiler2002/cellproj.vp by hand, with the rules as branches."""
    c8x, c8y, c8w = P[8, 0], P[8, 1], P[8, 3]
    c11x, c11y, c11z = P[11, 0], P[11, 1], P[11, 2]
    c12x, c12y, c12z = P[12, 0], P[12, 1], P[12, 2]
    for i in range(n):
        px, py, pz, pw = _flush(pos[i, 0]), _flush(pos[i, 1]), _flush(pos[i, 2]), _flush(pos[i, 3])
        gx, gy, gz, s = _flush(col[i, 0]), _flush(col[i, 1]), _flush(col[i, 2]), _flush(col[i, 3])
        nx, ny, idx, scale = _flush(tex[i, 0]), _flush(tex[i, 1]), _flush(tex[i, 2]), _flush(tex[i, 3])
        # normal: n.z = 1 / rsq(1 - nx^2 - ny^2)
        d = _add(_add(_mul(c11x, _mul(nx, nx)), _mul(c11y, _mul(ny, ny))), _mul(c11z, c11z))
        nz = _rcp(_rsq(d))
        # ray parameter, clamped, overwrite negatives
        t = _add(_add(_add(_mul(px, nx), _mul(py, ny)), _mul(pz, nz)), -pw)
        t = _mul(t, _rcp(_add(_add(_mul(c12x, nx), _mul(c12y, ny)), _mul(c12z, nz))))
        t = t if t < c8x else c8x
        t = t if t >= -c8x else -c8x
        sg = _sge(-t, c8w)
        t = _add(_mul(sg, -t), t)
        t = _add(_mul(sg, c8x), t)
        # routing
        a = _arl(idx) + 18
        if a >= 0 and a < 96:
            e0, e1, e2 = P[a, 0], P[a, 1], P[a, 2]
        else:
            e0 = e1 = e2 = ZERO
        tex0[i, 0] = _mul(t, e0)
        tex0[i, 1] = _mul(t, e1)
        tex0[i, 2] = _mul(t, e2)
        tex0[i, 3] = scale
        gr = _add(_add(_mul(gx, -c12x), _mul(gy, -c12y)), _mul(gz, -c12z))
        tex1[i, 0] = _mul(gr, scale)
        tex1[i, 1] = ZERO
        tex1[i, 2] = s
        tex1[i, 3] = ONE
        tex2[i, 0] = ZERO
        tex2[i, 1] = ZERO
        tex2[i, 2] = s
        tex2[i, 3] = ONE
        tex3[i, 0] = _mul(scale, c8y)
        tex3[i, 1] = ZERO
        tex3[i, 2] = ZERO
        tex3[i, 3] = ONE
        for k in range(4):
            col0[i, k] = s
        for r in range(4):
            hpos[i, r] = _add(_add(_add(_mul(P[r, 0], px), _mul(P[r, 1], py)), _mul(P[r, 2], pz)),
                              _mul(P[r, 3], c11z))
    return 0


@numba.njit(**_J)
def hand_bare(n, P, pos, col, tex, hpos, col0, tex0, tex1, tex2, tex3):
    """The same math in plain float32 arithmetic, no rules."""
    c8x, c8y, c8w = P[8, 0], P[8, 1], P[8, 3]
    c11x, c11y, c11z = P[11, 0], P[11, 1], P[11, 2]
    c12x, c12y, c12z = P[12, 0], P[12, 1], P[12, 2]
    for i in range(n):
        px, py, pz, pw = pos[i, 0], pos[i, 1], pos[i, 2], pos[i, 3]
        gx, gy, gz, s = col[i, 0], col[i, 1], col[i, 2], col[i, 3]
        nx, ny, idx, scale = tex[i, 0], tex[i, 1], tex[i, 2], tex[i, 3]
        d = (c11x * (nx * nx) + c11y * (ny * ny)) + c11z * c11z
        nz = ONE / (ONE / np.sqrt(abs(d)))
        t = (((px * nx + py * ny) + pz * nz) - pw) * (ONE / ((c12x * nx + c12y * ny) + c12z * nz))
        t = min(max(t, -c8x), c8x)
        sg = ONE if -t >= c8w else ZERO
        t = sg * -t + t
        t = sg * c8x + t
        a = min(max(int(np.floor(idx)), -64), 160) + 18
        tex0[i, 0] = t * P[a, 0]
        tex0[i, 1] = t * P[a, 1]
        tex0[i, 2] = t * P[a, 2]
        tex0[i, 3] = scale
        gr = (gx * -c12x + gy * -c12y) + gz * -c12z
        tex1[i, 0] = gr * scale
        tex1[i, 1] = ZERO
        tex1[i, 2] = s
        tex1[i, 3] = ONE
        tex2[i, 0] = ZERO
        tex2[i, 1] = ZERO
        tex2[i, 2] = s
        tex2[i, 3] = ONE
        tex3[i, 0] = scale * c8y
        tex3[i, 1] = ZERO
        tex3[i, 2] = ZERO
        tex3[i, 3] = ONE
        for k in range(4):
            col0[i, k] = s
        for r in range(4):
            hpos[i, r] = ((P[r, 0] * px + P[r, 1] * py) + P[r, 2] * pz) + P[r, 3] * c11z
    return 0


def make_inputs(n: int, seed: int = 1):
    """Front-face vertex attributes laid out as cellproj.vp reads them, and its parameters."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-1, 1, (n, 4)).astype(np.float32)          # (v, a): a = plane offset
    col = rng.uniform(-1, 1, (n, 4)).astype(np.float32)          # (gradient, s)
    tex = np.empty((n, 4), np.float32)
    tex[:, :2] = rng.uniform(-0.7, 0.7, (n, 2))                  # (nx, ny): nz >= 0 implied
    tex[:, 2] = rng.integers(0, 3, n)                            # index in the face
    tex[:, 3] = rng.uniform(0.01, 0.2, n)                        # edge length
    c = np.zeros((96, 4), np.float32)
    c[0:4] = rng.normal(size=(4, 4))
    c[8] = (1000, 1 / 1.5, 0, 0)
    c[11] = (-1, -1, 1, 0)
    v = rng.normal(size=3)
    c[12, :3] = v / np.linalg.norm(v)
    c[18:21, :3] = np.eye(3)
    return {"OPOS": pos, "COL0": col, "TEX0": tex}, c


@contextlib.contextmanager
def _one_thread():
    """GPUEMU_THREADS=1 while measuring (the kernels' own speed), restored afterwards."""
    saved = os.environ.get("GPUEMU_THREADS")
    os.environ["GPUEMU_THREADS"] = "1"
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop("GPUEMU_THREADS", None)
        else:
            os.environ["GPUEMU_THREADS"] = saved


def _timed(fn, repeat: int, store: dict, key: str) -> None:
    w = time.perf_counter()
    t = time.thread_time()
    fn()
    cpu = time.thread_time() - t
    wall = time.perf_counter() - w
    best = store.setdefault(key, [math.inf, math.inf])
    best[0] = min(best[0], wall)
    best[1] = min(best[1], cpu)


def _hand_call(kernel, inputs, c, n):
    outs = [np.empty((n, 4), np.float32) for _ in OUTPUTS]
    kernel(n, c, inputs["OPOS"], inputs["COL0"], inputs["TEX0"], *outs)
    return dict(zip(OUTPUTS, outs))


def engine_only(n: int, repeat: int) -> dict:
    """Best (wall, cpu) seconds of the engine alone (what ``--baseline`` runs)."""
    with _one_thread():
        return _engine_only(n, repeat)


def _engine_only(n: int, repeat: int) -> dict:
    inputs, c = make_inputs(n)
    prog = vp.assemble(CELLPROJ.read_text(), str(CELLPROJ))
    prog.run(inputs, c, engine="numba", outputs=OUTPUTS)
    slides = vp.assemble(SLIDES.read_text(), str(SLIDES))
    slides.run(inputs, c, engine="numba", outputs=SLIDES_OUTPUTS)
    best: dict = {}
    held: dict = {}
    for _ in range(repeat):
        _timed(lambda: held.__setitem__(
            "e", prog.run(inputs, c, engine="numba", outputs=OUTPUTS)), repeat, best, "e")
        _timed(lambda: held.__setitem__(
            "s", slides.run(inputs, c, engine="numba", outputs=SLIDES_OUTPUTS)), repeat, best, "s")
    return {"engine": best["e"], "slides": best["s"]}


def measure(n: int = 10 ** 6, repeat: int = 7) -> dict:
    """Best (wall, cpu) seconds of each case, and the ratios (one thread).

    Returns
    -------
    dict: ``engine``, ``hand``, ``bare``, ``kernel`` (the engine's compiled kernel with its
    output allocation), ``warm`` (the kernel function writing into arrays written before: no
    page faults), ``engine2`` (the engine on two threads; cpu = the process's CPU time)
    -> [wall, cpu] seconds; ``n``; ``ratios`` (cpu-time ratios engine/hand, engine/bare,
    hand/bare).
    """
    with _one_thread():
        return _measure(n, repeat)


def _measure(n: int, repeat: int) -> dict:
    inputs, c = make_inputs(n)
    prog = vp.assemble(CELLPROJ.read_text(), str(CELLPROJ))
    got = prog.run(inputs, c, engine="numba", outputs=OUTPUTS)
    ref = prog.run(inputs, c, engine="numpy", outputs=OUTPUTS)
    hand = _hand_call(hand_rules, inputs, c, n)
    bare = _hand_call(hand_bare, inputs, c, n)
    for k in OUTPUTS:
        assert np.array_equal(got[k].view(np.uint32), ref[k].view(np.uint32)), k
        assert np.array_equal(got[k].view(np.uint32), hand[k].view(np.uint32)), k
        # without the rules a ray parameter near 0 can land on the other side of the
        # "overwrite negatives" test (0 <-> 1000): compare all but such rare lanes
        far = ~np.isclose(got[k], bare[k], rtol=1e-4, atol=1e-4)
        assert far.mean() < 1e-3, (k, far.mean())
    kernel = vp.compiler.compile_program(prog.program, [vp.ir.OUTPUT_INDEX[k] for k in OUTPUTS])
    attribs = {0: inputs["OPOS"], 3: inputs["COL0"], 8: inputs["TEX0"]}
    # the kernel alone into outputs written before (no page faults of fresh memory)
    rec_in = [vp.compiler.records(attribs[i]) for i in kernel.attribs]
    rec_out = [np.zeros(n, vp.compiler.RECORD) for _ in kernel.outputs]
    table, z = kernel.tables(c)
    slides = vp.assemble(SLIDES.read_text(), str(SLIDES))
    slides.run(inputs, c, engine="numba", outputs=SLIDES_OUTPUTS)
    best: dict = {}
    held: dict = {}

    def keep(key, fn):
        # a case's previous results stay alive while it computes the next ones (as a batch's
        # vertices live until its primitives are drawn): freed right before the next call,
        # glibc may give the memory back to the system and the next call's first writes
        # fault it in again, a cost of the allocator's state, not of the code
        return lambda: held.__setitem__(key, fn())

    for _ in range(repeat):
        _timed(keep("engine", lambda: prog.run(inputs, c, engine="numba", outputs=OUTPUTS)),
               repeat, best, "engine")
        _timed(keep("hand", lambda: _hand_call(hand_rules, inputs, c, n)), repeat, best, "hand")
        _timed(keep("bare", lambda: _hand_call(hand_bare, inputs, c, n)), repeat, best, "bare")
        _timed(keep("kernel", lambda: kernel(attribs, c, n)), repeat, best, "kernel")
        _timed(lambda: kernel.func(np.uint64(n), table, z, *rec_in, *rec_out), repeat, best, "warm")
        _timed(keep("slides", lambda: slides.run(inputs, c, engine="numba",
                                                 outputs=SLIDES_OUTPUTS)), repeat, best, "slides")
    # the engine as a draw runs it: lanes split over two threads (this machine's 2 cores);
    # wall time (the thread CPU time misses the second thread), process CPU time beside it
    os.environ["GPUEMU_THREADS"] = "2"
    try:
        for _ in range(repeat):
            w = time.perf_counter()
            t = time.process_time()
            held["engine2"] = prog.run(inputs, c, engine="numba", outputs=OUTPUTS)
            cpu = time.process_time() - t
            wall = time.perf_counter() - w
            b2 = best.setdefault("engine2", [math.inf, math.inf])
            b2[0] = min(b2[0], wall)
            b2[1] = min(b2[1], cpu)
    finally:
        os.environ["GPUEMU_THREADS"] = "1"
    best["n"] = n
    best["ratios"] = {
        "engine/hand": best["engine"][1] / best["hand"][1],
        "engine/bare": best["engine"][1] / best["bare"][1],
        "hand/bare": best["hand"][1] / best["bare"][1],
    }
    return best


def baseline(tree: str, n: int, repeat: int) -> dict:
    """Best (wall, cpu) of the engine of source tree ``tree`` (a subprocess): ``engine``
    (cellproj.vp) and, where that tree's benchmark measures it, ``slides``."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tree), str(ROOT)]),
               GPUEMU_THREADS="1")
    code = ("import json, sys; sys.path.insert(0, %r); import bench_vp_engine as b; "
            "print(json.dumps(b.engine_only(%d, %d)))" % (str(ROOT / "benchmarks"), n, repeat))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=str(tree))
    return json.loads(out.stdout.strip().splitlines()[-1])


def report(res: dict, base=None) -> str:
    scale = 1e6 / res["n"] * 1e3          # seconds -> ms per 10^6 vertices
    lines = [f"programs/weiler2002/cellproj.vp, N = {res['n']}, one thread, best of each, "
             f"ms per 10^6 vertices (wall / CPU)"]
    for key, label in (("engine", "engine: run(engine='numba')"),
                       ("kernel", "  of which the compiled kernel"),
                       ("warm", "  the kernel, outputs not fresh"),
                       ("hand", "hand-written, rules (branches)"),
                       ("bare", "bare arithmetic, no rules"),
                       ("engine2", "engine, 2 threads (CPU: process)"),
                       ("slides", "engine, cellproj_slides.vp")):
        w, cpu = res[key]
        lines.append(f"  {label:34s} {w * scale:7.1f} / {cpu * scale:7.1f}")
    if base is not None:
        for key, label in (("engine", "baseline tree engine"),
                           ("slides", "baseline tree, cellproj_slides.vp")):
            if key in base:
                w, cpu = base[key]
                lines.append(f"  {label:34s} {w * scale:7.1f} / {cpu * scale:7.1f}")
    r = res["ratios"]
    lines.append(f"  CPU-time ratios: engine/hand {r['engine/hand']:.2f}, engine/bare "
                 f"{r['engine/bare']:.2f}, hand/bare {r['hand/bare']:.2f}")
    if base is not None:
        lines.append(f"  baseline engine / engine (CPU) {base['engine'][1] / res['engine'][1]:.2f}")
    return "\n".join(lines)


@pytest.mark.benchmark
def test_bench_vp_engine():
    res = measure()
    print("\n" + report(res))
    assert res["ratios"]["engine/hand"] < 1.0


def main(argv) -> None:
    args = list(argv)
    tree = None
    if "--baseline" in args:
        k = args.index("--baseline")
        tree = args[k + 1]
        del args[k:k + 2]
    n = int(args[0]) if args else 10 ** 6
    bases = []
    if tree:
        bases.append(baseline(tree, n, 5))
    res = measure(n)
    if tree:
        bases.append(baseline(tree, n, 5))
    base = None
    if bases:
        base = {k: [min(b[k][0] for b in bases), min(b[k][1] for b in bases)] for k in bases[0]}
    print(report(res, base))


if __name__ == "__main__":
    main(sys.argv[1:])
