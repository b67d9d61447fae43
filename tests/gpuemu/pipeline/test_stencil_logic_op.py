"""Stencil test (GL 1.4 section 4.1.5, EXT_stencil_wrap) and logic op (section 4.1.10) of the
per-fragment operations, against references written here from the spec's rules.

Both executors (NumPy layered, Numba loop) must agree byte for byte on the color, depth and
stencil buffers and on every counter.
"""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu import gl
from gpuemu.pipeline.fragment_ops import apply_fragment_ops, state_key
from gpuemu.pipeline.fragments import Fragments
from gpuemu.pipeline.framebuffer import Framebuffer
from gpuemu.pipeline.state import FragmentOpsState, LOGIC_OPS, STENCIL_OPS

ENGINES = ["numpy", "numba"]

CMP = {gl.NEVER: lambda a, b: False, gl.ALWAYS: lambda a, b: True,
       gl.LESS: lambda a, b: a < b, gl.LEQUAL: lambda a, b: a <= b,
       gl.EQUAL: lambda a, b: a == b, gl.GEQUAL: lambda a, b: a >= b,
       gl.GREATER: lambda a, b: a > b, gl.NOTEQUAL: lambda a, b: a != b}


def frags(x, y, z=None):
    x = np.asarray(x, np.int32)
    n = x.shape[0]
    z = np.full(n, 0.5, np.float32) if z is None else np.asarray(z, np.float32)
    return Fragments(x, np.asarray(y, np.int32), z, np.arange(n, dtype=np.int32),
                     np.ones(n, bool))


def ref_stencil_action(op, s, ref, bits):
    """Section 4.1.5 in words: KEEP keeps, ZERO sets 0, REPLACE sets ref, INCR adds one
    clamped to 2^s-1, DECR subtracts one clamped to 0, INVERT inverts bitwise; the _WRAP ones
    wrap around (EXT_stencil_wrap)."""
    top = 2 ** bits - 1
    return {gl.KEEP: s, gl.ZERO: 0, gl.REPLACE: ref, gl.INCR: s + 1 if s < top else top,
            gl.DECR: s - 1 if s > 0 else 0, gl.INVERT: top - s,
            gl.INCR_WRAP: 0 if s == top else s + 1,
            gl.DECR_WRAP: top if s == 0 else s - 1}[op]


def ref_run(width, height, bits, xs, ys, zs, st, depth_on, depth_func):
    """A plain Python GL: stencil then depth test per fragment, in order."""
    top = 2 ** bits - 1
    sbuf = {}
    dbuf = {}
    killed_s = killed_d = passed = 0
    ref = min(max(st["ref"], 0), top)
    vm, wm = st["vmask"] & top, st["wmask"] & top
    for x, y, z in zip(xs, ys, zs):
        p = (x, y)
        s = sbuf.get(p, 0)

        def write(op):
            v = ref_stencil_action(op, s, ref, bits)
            sbuf[p] = (s & ~wm & top) | (v & wm)

        if not CMP[st["func"]](ref & vm, s & vm):
            write(st["fail"])
            killed_s += 1
            continue
        zq = int(np.floor(float(z) * (2 ** 24 - 1) + 0.5))
        if depth_on and not CMP[depth_func](zq, dbuf.get(p, 2 ** 24 - 1)):
            write(st["zfail"])
            killed_d += 1
            continue
        if depth_on:
            dbuf[p] = zq
        write(st["zpass"])
        passed += 1
    out = np.zeros((height, width), np.uint8)
    for (x, y), v in sbuf.items():
        out[y, x] = v
    return out, killed_s, killed_d, passed


# ----------------------------------------------------------------------------- stencil
@pytest.mark.parametrize("be", ENGINES)
@pytest.mark.parametrize("op", STENCIL_OPS)
def test_each_stencil_action_on_chosen_values(be, op):
    # Values at the ends of the range and in the middle, 8 bits, ref 0x5A, all-ones masks.
    start = np.array([0, 1, 0x5A, 0x80, 0xFE, 0xFF], np.uint8)
    fb = Framebuffer(6, 1, stencil=True)
    fb.stencil[0] = start
    st = FragmentOpsState()
    st.stencil.enabled = True
    st.stencil.set_func(gl.ALWAYS, 0x5A, 0xFF)
    st.stencil.set_op(gl.KEEP, gl.KEEP, op)
    cnt = apply_fragment_ops(fb, frags(range(6), [0] * 6), np.ones((6, 4), np.float32), st,
                             engine=be)
    want = [ref_stencil_action(op, int(v), 0x5A, 8) for v in start]
    assert fb.stencil[0].tolist() == want
    assert cnt.passed == 6 and cnt.stencil_writes == (0 if op == gl.KEEP else 6)


@pytest.mark.parametrize("be", ENGINES)
def test_stencil_counts_overlapping_fragments(be):
    # INCR on every fragment: the stencil value is the number of fragments of the pixel,
    # saturating at 2^s - 1 = 7 with 3 bits; INCR_WRAP wraps to 0 after 7.
    rng = np.random.default_rng(1)
    x = rng.integers(0, 4, 300)
    y = rng.integers(0, 3, 300)
    n_per = np.zeros((3, 4), int)
    np.add.at(n_per, (y, x), 1)
    for op, want in ((gl.INCR, np.minimum(n_per, 7)), (gl.INCR_WRAP, n_per % 8)):
        fb = Framebuffer(4, 3, stencil=True, stencil_bits=3)
        st = FragmentOpsState()
        st.stencil.enabled = True
        st.stencil.set_op(gl.KEEP, gl.KEEP, op)
        apply_fragment_ops(fb, frags(x, y), np.ones((300, 4), np.float32), st, engine=be)
        assert np.array_equal(fb.stencil, want)


@pytest.mark.parametrize("be", ENGINES)
def test_stencil_func_ref_and_masks(be):
    # Section 4.1.5: (ref & mask) func (stored & mask), ref clamped to [0, 2^s - 1]; the
    # write mask keeps the other bits. 4 bits: ref 100 -> 15.
    fb = Framebuffer(4, 1, stencil=True, stencil_bits=4)
    fb.stencil[0] = [0b0011, 0b1011, 0b0111, 0b1111]
    st = FragmentOpsState()
    st.stencil.enabled = True
    st.stencil.set_func(gl.EQUAL, 100, 0b1011)       # (15 & 1011b) = 1011b
    st.stencil.set_op(gl.ZERO, gl.KEEP, gl.REPLACE)
    st.stencil.writemask = 0b0110
    cnt = apply_fragment_ops(fb, frags(range(4), [0] * 4), np.ones((4, 4), np.float32), st,
                             engine=be)
    # stored & 1011b: 0011, 1011, 0011, 1011 -> pass at pixels 1 and 3 (REPLACE with 1111
    # under mask 0110), fail at 0 and 2 (ZERO under mask 0110).
    assert fb.stencil[0].tolist() == [0b0001, 0b1111, 0b0001, 0b1111]
    assert (cnt.killed_stencil, cnt.passed) == (2, 2)
    assert fb.color[0, :, 0].tolist() == [0, 255, 0, 255]


@pytest.mark.parametrize("be", ENGINES)
def test_depth_fail_and_pass_actions(be):
    # z-fail counting as in shadow volumes: a first fragment sets depth 0.25; later ones at
    # 0.75 fail LESS (dpfail INCR), ones at 0.1 pass (dppass DECR).
    fb = Framebuffer(1, 1, stencil=True)
    st = FragmentOpsState()
    st.depth.enabled = True
    st.depth.mask = False
    fb.depth[0, 0] = int(np.floor(0.25 * (2 ** 24 - 1) + 0.5))
    st.stencil.enabled = True
    st.stencil.set_op(gl.KEEP, gl.INCR, gl.DECR)
    fb.stencil[0, 0] = 10
    z = [0.75, 0.75, 0.75, 0.1, 0.75]
    cnt = apply_fragment_ops(fb, frags([0] * 5, [0] * 5, z), np.ones((5, 4), np.float32), st,
                             engine=be)
    assert fb.stencil[0, 0] == 10 + 4 - 1
    assert (cnt.killed_depth, cnt.passed, cnt.stencil_writes) == (4, 1, 5)


@pytest.mark.parametrize("seed", range(4))
def test_random_stencil_depth_sequences_match_reference_and_each_other(seed):
    rng = np.random.default_rng(seed)
    n = 400
    x = rng.integers(0, 5, n)
    y = rng.integers(0, 4, n)
    z = rng.choice([0.1, 0.3, 0.5, 0.7, 0.9], n).astype(np.float32)
    funcs = [gl.LESS, gl.GEQUAL, gl.NOTEQUAL, gl.ALWAYS]
    cfg = dict(func=funcs[seed], ref=int(rng.integers(0, 8)), vmask=int(rng.integers(1, 256)),
               wmask=int(rng.integers(1, 256)),
               fail=STENCIL_OPS[seed + 1], zfail=STENCIL_OPS[(seed + 3) % 8],
               zpass=STENCIL_OPS[(seed + 4) % 8])
    want, ks, kd, passed = ref_run(5, 4, 3, x.tolist(), y.tolist(), z.tolist(), cfg, True,
                                   gl.LEQUAL)
    rgba = rng.uniform(0, 1, (n, 4)).astype(np.float32)
    bufs = []
    for be in ENGINES:
        fb = Framebuffer(5, 4, stencil=True, stencil_bits=3)
        st = FragmentOpsState()
        st.depth.enabled = True
        st.depth.func = gl.LEQUAL
        st.stencil.enabled = True
        st.stencil.set_func(cfg["func"], cfg["ref"], cfg["vmask"])
        st.stencil.set_op(cfg["fail"], cfg["zfail"], cfg["zpass"])
        st.stencil.writemask = cfg["wmask"]
        cnt = apply_fragment_ops(fb, frags(x, y, z), rgba, st, engine=be)
        assert np.array_equal(fb.stencil, want), be
        assert (cnt.killed_stencil, cnt.killed_depth, cnt.passed) == (ks, kd, passed)
        bufs.append((fb.stencil.copy(), fb.depth.copy(), fb.color.copy(), cnt.as_dict()))
    for a, b in zip(bufs[0][:3], bufs[1][:3]):
        assert a.tobytes() == b.tobytes()
    assert bufs[0][3] == bufs[1][3]


def test_no_stencil_buffer_means_pass_and_no_change():
    fb = Framebuffer(2, 1)
    st = FragmentOpsState()
    st.stencil.enabled = True
    st.stencil.set_func(gl.NEVER, 0, 0xFF)
    cnt = apply_fragment_ops(fb, frags([0, 1], [0, 0]), np.ones((2, 4), np.float32), st)
    assert cnt.passed == 2 and cnt.killed_stencil == 0
    assert state_key(fb, st)[5] is None


@pytest.mark.parametrize("be", ENGINES)
def test_stencil_writemask_zero_writes_nothing(be):
    fb = Framebuffer(1, 1, stencil=True)
    fb.stencil[0, 0] = 3
    st = FragmentOpsState()
    st.stencil.enabled = True
    st.stencil.set_op(gl.ZERO, gl.ZERO, gl.ZERO)
    st.stencil.writemask = 0x100        # no bit of an 8-bit buffer
    cnt = apply_fragment_ops(fb, frags([0], [0]), np.ones((1, 4), np.float32), st, engine=be)
    assert fb.stencil[0, 0] == 3 and cnt.stencil_writes == 0


def test_clear_stencil_mask_and_scissor():
    from gpuemu.pipeline.state import ClearState, ScissorState
    fb = Framebuffer(3, 2, stencil=True)
    fb.stencil[:] = 0b1010_1010
    fb.clear(color=False, depth=False, stencil=True, clear=ClearState(stencil=0x1FF),
             stencil_mask=0x0F, scissor=ScissorState(True, (1, 0, 2, 1)))
    # 0x1FF masked to 8 bits = 0xFF, written under mask 0x0F, only in the scissor box.
    want = np.full((2, 3), 0b1010_1010, np.uint8)
    want[0, 1:] = 0b1010_1111
    assert np.array_equal(fb.stencil, want)
    assert np.array_equal(fb.read_stencil(1, 0, 2, 1), [[0b1010_1111] * 2])


# ----------------------------------------------------------------------------- logic op
def truth_table_op(op, s, d):
    """Table 4.2 read as a truth table: op - CLEAR is a 4-bit code whose bit 0 is the result
    for (s, d) = (1, 1), bit 1 for (1, 0), bit 2 for (0, 1), bit 3 for (0, 0)."""
    code = op - gl.CLEAR
    out = 0
    for b in range(8):
        sb, db = (s >> b) & 1, (d >> b) & 1
        pos = {(1, 1): 0, (1, 0): 1, (0, 1): 2, (0, 0): 3}[(sb, db)]
        out |= ((code >> pos) & 1) << b
    return out


@pytest.mark.parametrize("be", ENGINES)
def test_all_sixteen_logic_ops_on_bit_patterns(be):
    # Source 0xCA = 202 (a fragment color 202/255 rounds back to 202), destination 0xAC,
    # and the reverse pair in the green channel, all zeros/ones in blue / alpha.
    fb0 = Framebuffer(1, 1)
    src = np.array([[202, 0xAC, 0x00, 0xFF]], np.float64) / 255.0
    dst = np.array([0xAC, 0xCA, 0xFF, 0x0F], np.uint8)
    for op in LOGIC_OPS:
        fb = Framebuffer(1, 1)
        fb.color[0, 0] = dst
        st = FragmentOpsState()
        st.logic_op.enabled = True
        st.logic_op.op = op
        st.blend.enabled = True             # replaced by the logic op
        st.blend.set_func(gl.ZERO, gl.ZERO)
        cnt = apply_fragment_ops(fb, frags([0], [0]), src.astype(np.float32), st, engine=be)
        s8 = [202, 0xAC, 0x00, 0xFF]
        want = [truth_table_op(op, s8[c], int(dst[c])) for c in range(4)]
        assert fb.color[0, 0].tolist() == want, gl.name(op)
        assert cnt.blended == (0 if op == gl.COPY else 1)   # COPY is a plain write
    del fb0


@pytest.mark.parametrize("be", ENGINES)
def test_logic_op_ordered_and_masked(be):
    # XOR applied three times on one pixel under ColorMask(R, B): R = 0x0F ^ a ^ b ^ c.
    fb = Framebuffer(1, 1)
    fb.color[0, 0] = (0x0F, 7, 0x33, 9)
    st = FragmentOpsState()
    st.logic_op.enabled = True
    st.logic_op.op = gl.XOR
    st.color_mask = (True, False, True, False)
    vals = np.array([0x11, 0x80, 0xFF], np.float64)
    rgba = np.repeat((vals / 255.0)[:, None], 4, axis=1).astype(np.float32)
    apply_fragment_ops(fb, frags([0] * 3, [0] * 3), rgba, st, engine=be)
    x = 0x11 ^ 0x80 ^ 0xFF
    assert fb.color[0, 0].tolist() == [0x0F ^ x, 7, 0x33 ^ x, 9]


def test_logic_op_ignored_on_float_buffer():
    # Floating-point buffers have no logic op (later GL versions say so; GL 1.4 has only
    # fixed-point buffers): blending applies as if COLOR_LOGIC_OP were off.
    fb = Framebuffer(1, 1, color="float32")
    fb.color[0, 0] = 0.25
    st = FragmentOpsState()
    st.logic_op.enabled = True
    st.logic_op.op = gl.CLEAR
    st.blend.enabled = True
    st.blend.set_func(gl.ONE, gl.ONE)
    apply_fragment_ops(fb, frags([0], [0]), np.full((1, 4), 0.5, np.float32), st)
    assert fb.color[0, 0].tolist() == [0.75] * 4


def test_logic_op_state_key():
    fb = Framebuffer(1, 1)
    st = FragmentOpsState()
    st.logic_op.enabled = True
    st.blend.enabled = True
    assert state_key(fb, st)[3] is None and state_key(fb, st)[6] is None   # COPY
    st.logic_op.op = gl.NAND
    assert state_key(fb, st)[6] == gl.NAND


@pytest.mark.parametrize("be", ENGINES)
def test_stencil_never_and_depth_never(be):
    # Stencil NEVER: every fragment fails and takes sfail (INCR): the count of fragments.
    fb = Framebuffer(2, 1, stencil=True)
    st = FragmentOpsState()
    st.stencil.enabled = True
    st.stencil.set_func(gl.NEVER, 0, 0xFF)
    st.stencil.set_op(gl.INCR, gl.KEEP, gl.KEEP)
    cnt = apply_fragment_ops(fb, frags([0, 0, 1], [0, 0, 0]), np.ones((3, 4), np.float32), st,
                             engine=be)
    assert fb.stencil[0].tolist() == [2, 1] and cnt.killed_stencil == 3 and cnt.passed == 0
    # Stencil passes, depth NEVER: dpfail (REPLACE with ref 9) on every fragment.
    st.stencil.set_func(gl.ALWAYS, 9, 0xFF)
    st.stencil.set_op(gl.KEEP, gl.REPLACE, gl.ZERO)
    st.depth.enabled = True
    st.depth.func = gl.NEVER
    cnt = apply_fragment_ops(fb, frags([0, 1], [0, 0]), np.ones((2, 4), np.float32), st,
                             engine=be)
    assert fb.stencil[0].tolist() == [9, 9] and cnt.killed_depth == 2


def test_logic_ops_random_overlaps_engines_identical():
    rng = np.random.default_rng(7)
    n = 500
    x, y = rng.integers(0, 3, n), rng.integers(0, 2, n)
    rgba = rng.uniform(0, 1, (n, 4)).astype(np.float32)
    for op in (gl.XOR, gl.NAND, gl.OR_REVERSE, gl.EQUIV):
        out = []
        for be in ENGINES:
            fb = Framebuffer(3, 2)
            fb.color[:] = rng.integers(0, 256, (2, 3, 4), dtype=np.uint8) if be == "numpy" \
                else out[0][1]
            start = fb.color.copy()
            st = FragmentOpsState()
            st.logic_op.enabled = True
            st.logic_op.op = op
            apply_fragment_ops(fb, frags(x, y), rgba, st, engine=be)
            out.append((fb.color.copy(), start))
        assert out[0][0].tobytes() == out[1][0].tobytes()
        # and against a per-fragment Python loop over Table 4.2
        ref = out[0][1].astype(int).copy()
        s8 = np.floor(np.clip(rgba.astype(np.float64), 0, 1) * 255 + 0.5).astype(int)
        for i in range(n):
            for c in range(4):
                ref[y[i], x[i], c] = truth_table_op(op, s8[i, c], ref[y[i], x[i], c])
        assert np.array_equal(out[0][0], ref)
