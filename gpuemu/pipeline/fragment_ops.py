"""Per-fragment operations of GL 1.4 chapter 4.1, in the GL order (FAITHFULNESS 84-88):

pixel ownership -> scissor -> alpha test -> stencil test -> depth test -> blend ->
(dither: off) -> logic op -> color / depth / stencil writes under ColorMask / DepthMask /
StencilMask.

Fragments arrive in primitive submission order (:class:`~gpuemu.pipeline.fragments.Fragments`)
and several may land on one pixel; the depth test and blending of each one see the result of
all earlier ones, exactly as a sequential GL implementation. Two executors do this:

* ``engine="numpy"``: layered vectorisation. Each fragment gets its rank among the earlier
  fragments of its pixel; layer r holds the r-th fragment of every pixel, so inside a layer no
  pixel repeats and the depth test and blend are one vectorised step. Layers run in rank order.
* ``engine="numba"``: one loop in fragment order, generated as straight-line Python source for
  the state key (depth function, depth write, blend equation and factors, color mask, formats,
  stencil function and actions, logic op), ``numba.njit``-ed with ``fastmath=False`` and
  cached in memory by that key; the blend constant color and the stencil reference and masks
  are passed as data.

The blend factors, equations, logic ops, stencil actions and the formats' store rules are
defined once, in the tables of :mod:`gpuemu.pipeline.blending`: the NumPy executor evaluates
them on arrays, the kernel generator prints them (and the fused engine inlines the printed
lane), so the two cannot drift apart.

Both do the same float32 operations in the same order, so they are bit-identical (tested).
The order-independent tests (ownership, scissor, alpha) and the quantization of the incoming
colors and depths are shared NumPy code.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
import re

import numpy as np

from .. import gl
from .._deprecation import renamed as _renamed
from ..runtime import jit_generated
from . import blending as _bl
from . import outcomes as _obs
from .blending import LOGIC_OP_SOURCE, STENCIL_OP_SOURCE
from .fragments import Fragments
from .lanes import LaneCode, indent
from .framebuffer import UNORM8_TO_FLOAT, Framebuffer, quantize_unorm8
from .state import FragmentOpsState

__all__ = ["FragmentCounters", "apply_fragment_ops", "state_key", "kernel_cache_size",
           "ENGINES", "LOGIC_OP_SOURCE", "STENCIL_OP_SOURCE"]

#: The executors of the order-dependent stage (``engine=``).
ENGINES = ("numpy", "numba")

_ONE = np.float32(1.0)
_ZERO = np.float32(0.0)

_CMP_SRC = {gl.LESS: "<", gl.LEQUAL: "<=", gl.EQUAL: "==", gl.GEQUAL: ">=", gl.GREATER: ">",
            gl.NOTEQUAL: "!="}


@dataclass
class FragmentCounters:
    """What happened to the fragments of one call.

    ``killed_shader`` counts fragments that arrived with ``keep`` False (texture-shader
    CULL_FRAGMENT, combiner / ATI discards). ``passed`` = fragments that passed every test;
    ``blended`` = those of them that went through blending (or a logic op other than COPY,
    which replaces it); ``color_writes`` = those that updated at least one color component;
    ``depth_writes`` = depth buffer updates; ``stencil_writes`` = stencil buffer updates (an
    action other than KEEP under a non-zero StencilMask, whether the fragment then passes
    or not).
    """

    fragments_in: int = 0
    killed_shader: int = 0
    killed_ownership: int = 0
    killed_scissor: int = 0
    killed_alpha: int = 0
    killed_stencil: int = 0
    killed_depth: int = 0
    passed: int = 0
    blended: int = 0
    color_writes: int = 0
    depth_writes: int = 0
    stencil_writes: int = 0

    def as_dict(self) -> dict:
        return asdict(self)

    def __add__(self, other: "FragmentCounters") -> "FragmentCounters":
        a, b = self.as_dict(), other.as_dict()
        return FragmentCounters(**{k: a[k] + b[k] for k in a})


def _compare(func: int, a: np.ndarray, b) -> np.ndarray:
    """The eight comparison functions on arrays (a is the incoming value)."""
    if func == gl.NEVER:
        return np.zeros(np.shape(a), bool)
    if func == gl.ALWAYS:
        return np.ones(np.shape(a), bool)
    return {gl.LESS: np.less, gl.LEQUAL: np.less_equal, gl.EQUAL: np.equal,
            gl.GEQUAL: np.greater_equal, gl.GREATER: np.greater,
            gl.NOTEQUAL: np.not_equal}[func](a, b)


def state_key(fb: Framebuffer, state: FragmentOpsState) -> tuple:
    """What changes the ordered (stencil + depth + blend / logic op + write) code; constants
    are not in it.

    ``(color format, depth func or None, depth write, blend key or None, color mask,
    stencil key or None, logic op or None)`` where the blend key is
    ``(equation, src_rgb, dst_rgb, src_alpha, dst_alpha)`` and the factors are dropped (None)
    for MIN / MAX, which ignore them; it is None for a "float_nv" buffer (NV_float_buffer does
    not blend). A missing alpha component masks alpha writes; a missing depth buffer means no
    depth work. The stencil key is ``(func, sfail, dpfail, dppass)`` (actions KEEP when
    StencilMask has no bit of the buffer); None when the test is disabled or there is no
    stencil buffer (section 4.1.5: the test then passes and nothing is modified). The logic
    op is None unless COLOR_LOGIC_OP is enabled on an rgba8 buffer with some channel written;
    COPY is None too (it writes the source color, as no logic op does). When it is set the
    blend key is None (section 4.1.10: the logic op replaces blending).
    """
    depth_on = state.depth.enabled and fb.depth is not None
    depth_func = state.depth.func if depth_on else None
    depth_write = bool(depth_on and state.depth.mask and state.depth.func != gl.NEVER)
    mask = tuple(bool(m) for m in state.color_mask)
    if not fb.has_alpha:
        mask = mask[:3] + (False,)
    b = state.blend
    blend = None
    # NV_float_buffer: blending does not apply to floating-point color buffers.
    if b.enabled and any(mask) and _bl.COLOR_FORMATS[fb.format].blends:
        if not _bl.EQUATIONS[b.equation].factors:
            blend = (b.equation, None, None, None, None)
        else:
            blend = (b.equation, b.src_rgb, b.dst_rgb, b.src_alpha, b.dst_alpha)
    lo = state.logic_op
    logic = None
    # Logic ops apply to fixed-point color buffers only (section 4.1.10); the float buffers
    # ignore COLOR_LOGIC_OP and blend as usual (the rule later GL versions write down).
    if lo.enabled and _bl.COLOR_FORMATS[fb.format].logic_op and any(mask):
        blend = None
        logic = None if lo.op == gl.COPY else lo.op
    st = state.stencil
    stencil = None
    if st.enabled and fb.stencil is not None:
        if int(st.writemask) & fb.stencil_max:
            stencil = (st.func, st.fail, st.zfail, st.zpass)
        else:
            stencil = (st.func, gl.KEEP, gl.KEEP, gl.KEEP)
    return (fb.format, depth_func, depth_write, blend, mask, stencil, logic)


def _eval_np(expr: str, **env):
    return _bl.eval_integer(expr, **env)


def _stencil_write_np(op: int, sbuf, p, s, ref, wm, smax) -> int:
    """Apply StencilOp action ``op`` at pixels ``p`` (stored values ``s``, int64) under the
    write mask; returns the number of buffer updates."""
    if op == gl.KEEP or p.shape[0] == 0:
        return 0
    v = _eval_np(STENCIL_OP_SOURCE[op], s=s, ref=ref, smax=smax)
    sbuf[p] = ((s & (smax & ~wm)) | (v & wm)).astype(np.uint8)
    return int(p.shape[0])


# ---------------------------------------------------------------------------- blending
def _blend_np(fmt: str, blend: tuple, ch: int, s, d, cc) -> np.ndarray:
    """Channel ``ch`` of the blend key ``blend`` on float32 arrays (n, 4), stored in the
    format ``fmt``: the table's term evaluated as written (the reference), then the
    format's store rule (:mod:`gpuemu.pipeline.blending`)."""
    v = _bl.evaluate(_bl.blend_term(blend, ch), ch, s, d, cc)
    return _bl.COLOR_FORMATS[fmt].store(v)


def _ordered_numpy(key, pix, zq, src, cbuf, dbuf, cc, sbuf, sp, failed=None):
    """Layered NumPy executor of the ordered stage. Returns (killed_depth, depth_writes,
    passed, killed_stencil, stencil_writes). ``cbuf`` is (npix, 4), ``dbuf`` and ``sbuf``
    (npix,) — views into the framebuffer; ``sp`` = (ref, value mask, write mask, smax).
    ``failed`` (int8 (n,), optional) receives the observers' code of the test each fragment
    fails (:mod:`gpuemu.pipeline.observers`)."""
    fmt, depth_func, depth_write, blend, mask, stencil, logic = key
    n = pix.shape[0]
    if n == 0:
        return 0, 0, 0, 0, 0
    chans = [c for c in range(4) if mask[c]]
    ref, vm, wm, smax = (int(v) for v in sp)
    if depth_func is None and blend is None and stencil is None and logic is None:
        # No fragment reads the buffers: the last fragment of each pixel wins.
        _, first_rev = np.unique(pix[::-1], return_index=True)
        last = n - 1 - first_rev
        for c in chans:
            cbuf[pix[last], c] = src[last, c]
        return 0, 0, n, 0, 0
    order = np.argsort(pix, kind="stable")
    sp = pix[order]
    starts = np.empty(n, bool)
    starts[0] = True
    starts[1:] = sp[1:] != sp[:-1]
    ar = np.arange(n)
    rank_sorted = ar - np.maximum.accumulate(np.where(starts, ar, 0))
    rank = np.empty(n, np.int64)
    rank[order] = rank_sorted
    layer_order = np.argsort(rank, kind="stable")
    bounds = np.concatenate(([0], np.cumsum(np.bincount(rank))))
    killed = dwrites = passed = skilled = swrites = 0
    for r in range(bounds.shape[0] - 1):
        idx = layer_order[bounds[r]:bounds[r + 1]]
        p = pix[idx]
        if stencil is not None:
            sfunc, sfail, zfail, zpass = stencil
            sv = sbuf[p].astype(np.int64)
            ok = _compare(sfunc, np.full(p.shape[0], ref & vm, np.int64), sv & vm)
            bad = ~ok
            if failed is not None:
                failed[idx[bad]] = _obs.STENCIL
            skilled += int(np.count_nonzero(bad))
            swrites += _stencil_write_np(sfail, sbuf, p[bad], sv[bad], ref, wm, smax)
            idx, p, sv = idx[ok], p[ok], sv[ok]
        if depth_func is not None:
            ok = _compare(depth_func, zq[idx], dbuf[p])
            if failed is not None:
                failed[idx[~ok]] = _obs.DEPTH
            killed += int(idx.shape[0] - np.count_nonzero(ok))
            if stencil is not None:
                bad = ~ok
                swrites += _stencil_write_np(zfail, sbuf, p[bad], sv[bad], ref, wm, smax)
                sv = sv[ok]
            idx, p = idx[ok], p[ok]
            if depth_write:
                dbuf[p] = zq[idx]
                dwrites += int(idx.shape[0])
        if stencil is not None:
            swrites += _stencil_write_np(zpass, sbuf, p, sv, ref, wm, smax)
        passed += int(idx.shape[0])
        if idx.shape[0] == 0 or not chans:
            continue
        if logic is not None:
            expr = LOGIC_OP_SOURCE[logic]
            for c in chans:
                v = _eval_np(expr, s=src[idx, c].astype(np.int64), d=cbuf[p, c].astype(np.int64))
                cbuf[p, c] = (v & 255).astype(np.uint8)
            continue
        if blend is None:
            for c in chans:
                cbuf[p, c] = src[idx, c]
            continue
        if _bl.COLOR_FORMATS[fmt].unorm8:
            s = UNORM8_TO_FLOAT[src[idx]]
            d = UNORM8_TO_FLOAT[cbuf[p]]
        else:
            s = src[idx]
            d = cbuf[p]
        for c in chans:
            cbuf[p, c] = _blend_np(fmt, blend, c, s, d, cc)
    return killed, dwrites, passed, skilled, swrites


# ---------------------------------------------------------------------------- Numba kernels
_KERNELS: dict = {}


def kernel_cache_size() -> int:
    """Number of compiled ordered-stage kernels held in memory."""
    return len(_KERNELS)


def _stencil_write_src(op: int, P: str = "") -> list[str]:
    if op == gl.KEEP:
        return []
    expr = re.sub(r"\b(smax|ref)\b", P + r"\1", STENCIL_OP_SOURCE[op])
    return [f"{P}sbuf[p] = np.uint8((s & {P}nwm) | (({expr}) & {P}wm))",
            f"{P}swrites += 1"]


def ops_lane(key, prefix: str = "") -> LaneCode:
    """The ordered per-fragment operations of one fragment (stencil test, depth test, blend or
    logic op, writes) for the state ``key`` (:func:`state_key`), as a
    :class:`~gpuemu.pipeline.lanes.LaneCode`.

    Inputs (locals): ``p`` the pixel's flat index, ``fz`` the fragment's depth in the depth
    buffer's fixed point (uint32; only with a depth test), ``fs0`` .. ``fs3`` the fragment's
    color already in the buffer's storage (uint8 k or float32; only the components read).
    A fragment that fails a test ends with ``continue``. The counters are locals named
    ``killed``, ``dwrites``, ``passed``, ``skilled``, ``swrites`` (with ``prefix``), set to 0
    in ``setup`` and added to ``counts[0..4]`` by :attr:`finish`. Data arguments (with
    ``prefix``): ``cbuf`` (npix, 4), ``dbuf``, ``cc`` (the clamped constant color), ``lut``
    (uint8 -> float32), ``sbuf``, ``sp`` (stencil ref, value mask, write mask, smax),
    ``counts`` (int64 (5,)).
    """
    P = prefix
    fmt, depth_func, depth_write, blend, mask, stencil, logic = key
    chans = [c for c in range(4) if mask[c]]
    lane = LaneCode(key=("ops", key))
    lane.args = [f"{P}{a}" for a in ("cbuf", "dbuf", "cc", "lut", "sbuf", "sp", "counts")]
    lane.setup = [f"{P}{c} = 0" for c in ("killed", "dwrites", "passed", "skilled", "swrites")]
    lane.inputs["p"] = "pixel"
    blend_src = _blend_body(fmt, blend, chans, P) if blend is not None and chans else None
    if blend_src is not None:
        lane.setup += [f"{P}c{c} = {P}cc[{c}]" for c in range(4) if f"c{c}" in blend_src[1]]
    if stencil is not None:
        sfunc, sfail, zfail, zpass = stencil
        lane.setup += [f"{P}ref = {P}sp[0]", f"{P}vm = {P}sp[1]", f"{P}wm = {P}sp[2]",
                       f"{P}smax = {P}sp[3]", f"{P}nwm = {P}smax & ~{P}wm",
                       f"{P}rv = {P}ref & {P}vm"]
    L = lane.body
    if stencil is not None:
        L += [f"s = np.int64({P}sbuf[p])"]
        fail_src = [f"    {P}skilled += 1"] + ["    " + x for x in _stencil_write_src(sfail, P)] \
            + ["    continue"]
        if sfunc == gl.NEVER:
            L += [line[4:] for line in fail_src]
        elif sfunc != gl.ALWAYS:
            L += [f"if not ({P}rv {_CMP_SRC[sfunc]} (s & {P}vm)):"] + fail_src
    if depth_func is not None:
        lane.inputs["fz"] = "depth"
        zfail_src = (["    " + x for x in _stencil_write_src(zfail, P)]
                     if stencil is not None else []) + [f"    {P}killed += 1", "    continue"]
        if depth_func == gl.NEVER:
            L += [line[4:] for line in zfail_src]
        elif depth_func != gl.ALWAYS:
            L += [f"if not (fz {_CMP_SRC[depth_func]} {P}dbuf[p]):"] + zfail_src
        if depth_write:
            L += [f"{P}dbuf[p] = fz", f"{P}dwrites += 1"]
    if stencil is not None:
        L += _stencil_write_src(zpass, P)
    L += [f"{P}passed += 1"]
    if chans and logic is not None:
        for c in chans:
            lane.inputs[f"fs{c}"] = f"color[{c}]"
            L += [f"s = np.int64(fs{c})", f"d = np.int64({P}cbuf[p, {c}])",
                  f"{P}cbuf[p, {c}] = np.uint8(({LOGIC_OP_SOURCE[logic]}) & 255)"]
    elif chans and blend is None:
        for c in chans:
            lane.inputs[f"fs{c}"] = f"color[{c}]"
            L += [f"{P}cbuf[p, {c}] = fs{c}"]
    elif chans:
        for c in range(4):
            if f"s{c}" in blend_src[1]:
                lane.inputs[f"fs{c}"] = f"color[{c}]"
        L += blend_src[0]
    lane.finish = [f"{P}counts[0] += {P}killed", f"{P}counts[1] += {P}dwrites",
                   f"{P}counts[2] += {P}passed", f"{P}counts[3] += {P}skilled",
                   f"{P}counts[4] += {P}swrites"]
    lane.env = {"np": np, "ONE": _ONE, "ZERO": _ZERO, "c01": _c01, "q8": _q8, "min": min,
                "max": max, **_bl.ELEMENTS}
    return lane


def _kernel_source(key) -> str:
    """The staged ordered kernel: a loop in fragment order around :func:`ops_lane`."""
    lane = ops_lane(key)
    loads = ["p = pix[i]"]
    if "fz" in lane.inputs:
        loads.append("fz = zq[i]")
    loads += [f"fs{c} = src[i, {c}]" for c in range(4) if f"fs{c}" in lane.inputs]
    L = ["def ordered_kernel(pix, zq, src, cbuf, dbuf, cc, lut, sbuf, sp, counts):"]
    L += indent(lane.setup, 1)
    L.append("    for i in range(pix.shape[0]):")
    L += indent(loads + lane.body, 2)
    L += indent(lane.finish, 1)
    return "\n".join(L) + "\n"


def _blend_body(fmt: str, blend: tuple, chans: list, P: str = "") -> tuple[list[str], set[str]]:
    """Lane-body lines of blending the written channels ``chans``, and the names they read.

    Each channel's expression is the table's term (:func:`gpuemu.pipeline.blending.blend_term`)
    with the ZERO / ONE products folded, printed; only the source (``s0``..``s3``),
    destination (``d0``..``d3``) and constant color (``c0``..``c3``) components it reads are
    loaded: with ZERO/ONE factors, a color mask or MIN/MAX the others are left out (the
    loaded values and the arithmetic are unchanged, so are the bits). The result is stored by
    the format's store rule."""
    row = _bl.COLOR_FORMATS[fmt]
    terms = [(c, _bl.fold(_bl.blend_term(blend, c))) for c in chans]
    names = set().union(*(_bl.term_names(t, c) for c, t in terms))
    if row.unorm8:
        def load(a, c):
            return f"{P}lut[fs{c}]" if a == "src" else f"{P}lut[{P}cbuf[p, {c}]]"
    else:
        def load(a, c):
            return f"fs{c}" if a == "src" else f"{P}cbuf[p, {c}]"
    body = [f"s{c} = {load('src', c)}" for c in range(4) if f"s{c}" in names]
    body += [f"d{c} = {load('cbuf', c)}" for c in range(4) if f"d{c}" in names]
    body += [f"r{c} = " + re.sub(r"\bc([0-3])\b", P + r"c\1", _bl.print_term(t, c))
             for c, t in terms]
    store = row.store_name
    body += [f"{P}cbuf[p, {c}] = {store}(r{c})" for c in chans]
    return body, names


#: The store rules under the names the fused engine's routine calls them by (the incoming
#: colour's encoding is the blend result's store: clamp to [0, 1], round half up to 8 bits).
_c01 = _bl.clamp01
_q8 = _bl.store_unorm8


def _get_kernel(key):
    k = _KERNELS.get(key)
    if k is not None:
        return k
    src = _kernel_source(key)
    ns = ops_lane(key).env
    # the disk cache keys the kernel by its source and these globals (gpuemu.runtime)
    k = jit_generated(src, "ordered_kernel", ns, "fragops", f"<fragment_ops kernel {key!r}>",
                      fastmath=False, nogil=True)
    k.source = src  # kept for inspection / debugging
    _KERNELS[key] = k
    return k


def _ordered_numba(key, pix, zq, src, cbuf, dbuf, cc, sbuf, sp):
    kern = _get_kernel(key)
    counts = np.zeros(5, np.int64)
    kern(pix, zq, np.ascontiguousarray(src), cbuf, dbuf, cc, UNORM8_TO_FLOAT, sbuf, sp, counts)
    return tuple(int(v) for v in counts)


# ---------------------------------------------------------------------------- entry point
def apply_fragment_ops(fb: Framebuffer, frags: Fragments, rgba: np.ndarray,
                       state: FragmentOpsState, keep: np.ndarray | None = None,
                       engine: str = "numba",
                       depth_offset: np.ndarray | None = None,
                       outcome: np.ndarray | None = None, *,
                       backend: str | None = None) -> FragmentCounters:
    """Run the per-fragment operations on one batch and update ``fb`` in place.

    Parameters
    ----------
    fb : Framebuffer
        Destination; the only thing this call mutates.
    frags : Fragments
        The batch (x, y int32 (N,); z float32 (N,) window depth), in submission order.
    rgba : float32 (N, 4)
        The shaded fragment colors (after texturing, color sum and fog).
    state : FragmentOpsState
    keep : bool (N,), optional
        False for fragments already discarded by fragment shading.
    engine : {"numba", "numpy"}
        Executor of the order-dependent stage; results are bit-identical.
    depth_offset : float64 (N,), optional
        Polygon offset o (GL 1.4 section 3.5.5) added to each fragment's window z in float64;
        the sum is clamped to [0, 1] (the spec's preferred choice) and then converted to the
        depth buffer's fixed point, so an offset of one step 1/(2^b - 1) moves the stored
        value by exactly one.
    outcome : int8 (N,), optional
        Receives, per fragment, :data:`~gpuemu.pipeline.observers.PASSED` or the code of the
        test that removed it (for draw observers). The ordered stage then runs on the NumPy
        executor, the one that reports per fragment (the two are bit-identical).

    backend : str, optional
        Deprecated name of ``engine`` (one release).

    Returns
    -------
    FragmentCounters
    """
    if backend is not None:
        import warnings
        warnings.warn("apply_fragment_ops(backend=) is deprecated; use engine=",
                      DeprecationWarning, stacklevel=2)
        engine = backend
    if engine not in ENGINES:
        raise ValueError(f"apply_fragment_ops: engine must be one of {ENGINES}, got {engine!r}")
    state.validate()
    n = len(frags)
    rgba = np.asarray(rgba, dtype=np.float32)
    if rgba.shape != (n, 4):
        raise ValueError(f"apply_fragment_ops: rgba must have shape ({n}, 4), got {rgba.shape}")
    cnt = FragmentCounters(fragments_in=n)
    x = np.asarray(frags.x, np.int64)
    y = np.asarray(frags.y, np.int64)
    live = np.ones(n, bool) if keep is None else np.asarray(keep, bool).copy()
    if live.shape != (n,):
        raise ValueError(f"apply_fragment_ops: keep must have shape ({n},), got {live.shape}")
    cnt.killed_shader = int(n - np.count_nonzero(live))
    if outcome is not None:
        outcome[:] = np.where(live, _obs.PASSED, _obs.DISCARDED)

    # Pixel ownership: the window owns exactly the pixels inside it.
    inside = (x >= 0) & (x < fb.width) & (y >= 0) & (y < fb.height)
    cnt.killed_ownership = int(np.count_nonzero(live & ~inside))
    if outcome is not None:
        outcome[live & ~inside] = _obs.OWNERSHIP
    live &= inside

    sc = state.scissor
    if sc.enabled and sc.box is not None:
        bx, by, bw, bh = (int(v) for v in sc.box)
        ins = (x >= bx) & (x < bx + bw) & (y >= by) & (y < by + bh)
        cnt.killed_scissor = int(np.count_nonzero(live & ~ins))
        if outcome is not None:
            outcome[live & ~ins] = _obs.SCISSOR
        live &= ins

    idx = np.flatnonzero(live)
    key = state_key(fb, state)
    at = state.alpha_test
    # NV_float_buffer: nor does the alpha test.
    alpha_on = at.enabled and fb.format != "float_nv"
    if any(key[4]) or alpha_on:
        src = fb.encode_color(rgba[idx])
    else:
        # no channel written and no alpha test (a depth or stencil only pass): neither
        # executor reads the colour, so it is not encoded
        src = fb.encode_color(rgba[:0])

    if alpha_on:
        if fb.format == "rgba8":
            # Section 4.1.4: ref and the fragment alpha both as 8-bit fixed point.
            ref = quantize_unorm8(np.float32(at.ref))
            ok = _compare(at.func, src[:, 3], ref)
        else:
            ref = np.float32(min(max(float(at.ref), 0.0), 1.0))
            ok = _compare(at.func, src[:, 3], ref)
        cnt.killed_alpha = int(idx.shape[0] - np.count_nonzero(ok))
        if outcome is not None:
            outcome[idx[~ok]] = _obs.ALPHA
        idx, src = idx[ok], src[ok]

    _, depth_func, _, blend, mask, stencil, logic = key
    pix = y[idx] * fb.width + x[idx]
    if depth_func is not None and depth_offset is not None:
        zo = np.asarray(frags.z, np.float32)[idx].astype(np.float64) + \
            np.asarray(depth_offset, np.float64)[idx]
        zo = np.where(zo > 0, np.minimum(zo, 1.0), 0.0)       # NaN -> 0 as quantize_depth
        zq = np.floor(zo * float(fb.depth_max) + 0.5).astype(np.uint32)
        dbuf = fb.depth.reshape(-1)
    elif depth_func is not None:
        zq = fb.encode_depth(np.asarray(frags.z, np.float32)[idx])
        dbuf = fb.depth.reshape(-1)
    else:
        zq = np.zeros(0, np.uint32)         # no depth test: the kernels never read zq
        dbuf = np.zeros(1, np.uint32)
    cbuf = fb.color.reshape(-1, 4)
    cc = np.asarray([min(max(float(v), 0.0), 1.0) for v in state.blend.color], np.float32)
    if stencil is not None:
        st = state.stencil
        smax = fb.stencil_max
        # Section 4.1.5: ref is clamped to [0, 2^s - 1]; the masks act on the low s bits.
        sp = np.asarray([min(max(int(st.ref), 0), smax), int(st.value_mask) & smax,
                         int(st.writemask) & smax, smax], np.int64)
        sbuf = fb.stencil.reshape(-1)
    else:
        sp = np.zeros(4, np.int64)
        sbuf = np.zeros(1, np.uint8)
    if outcome is not None:
        failed = np.zeros(idx.shape[0], np.int8)
        killed, dwrites, passed, skilled, swrites = _ordered_numpy(
            key, pix, zq, src, cbuf, dbuf, cc, sbuf, sp, failed)
        outcome[idx] = failed
    else:
        run = _ordered_numba if engine == "numba" else _ordered_numpy
        killed, dwrites, passed, skilled, swrites = run(key, pix, zq, src, cbuf, dbuf, cc, sbuf,
                                                        sp)
    cnt.killed_depth = killed
    cnt.depth_writes = dwrites
    cnt.passed = passed
    cnt.killed_stencil = skilled
    cnt.stencil_writes = swrites
    if any(mask):
        cnt.color_writes = passed
        cnt.blended = passed if (blend is not None or logic is not None) else 0
    return cnt


__getattr__ = _renamed(__name__, {"BACKENDS": "gpuemu.pipeline.fragment_ops:ENGINES"})
