"""The fused engine: one generated routine per draw state (SwiftShader's "one routine per
state"), rasterizing, shading and blending screen tiles straight into the framebuffer.

The staged engine (:mod:`gpuemu.context`'s draw with ``engine="numba"`` or ``"numpy"``) runs
each stage over a whole draw and hands the next one arrays: fragments, interpolated
attributes, texture results, colours. Here, after the per-vertex and per-triangle work
(vertex stage, clipping, window transform, culling: shared with the staged engine), the
triangles are set up (:func:`gpuemu.pipeline.raster.setup_triangles`, the staged
rasterizer's own integer setup) and binned into square screen tiles in submission order; one
generated Numba kernel per draw state then walks each tile's triangles in order and, for every
covered pixel centre:

1. evaluates the same int64 edge functions with the same top-left bias,
2. forms the same float64 barycentrics and perspective weights and interpolates only the
   attribute components the fragment stage reads (the same float64 products and sums,
   rounded once to float32), and the window depth where something reads it,
3. runs the fragment stage's inlined lane code (:class:`~gpuemu.pipeline.lanes.LaneCode`:
   texture shader + register combiners, ATI fragment shader, ARB fragment program, the
   conventional texture environment with color sum and fog, or a plugged configuration's own
   code),
4. runs the per-fragment operations' lane code (scissor, alpha, stencil, depth, blend or
   logic op, masked writes) on the framebuffer.

Each pixel belongs to one tile and each tile's triangles are walked in submission order, so
every pixel sees its fragments in the order the staged engine's ordered stage does, and the
tiles may run on several threads at once. Every expression is the staged engine's (the lane
code is generated once and used by both), so the framebuffers agree bit for bit
(``tests/gpuemu/test_fused.py`` checks it on every golden scene, shipped program and
generated states).

No per-fragment arrays exist. A draw the fused engine cannot serve (points, lines, polygon
modes, two-sided colors, an observer that wants the fragments, a fragment configuration
without lane code, ...) runs staged; :attr:`DrawStats.engine <gpuemu.context.DrawStats>`
says which engine ran and why.
"""
from __future__ import annotations

import hashlib
import os
import re
import threading
from dataclasses import dataclass, field

import numpy as np

from .. import gl
from ..runtime import jit, jit_generated, thread_count
from .framebuffer import UNORM8_TO_FLOAT, quantize_unorm8
from .lanes import LaneCode, indent, merge_env

__all__ = ["FusedStage", "FRAGMENT_INPUTS", "TILE", "draw_triangles", "kernel_cache_info",
           "conventional_stage", "Unsupported"]

#: Tile side in pixels (a power of two).
TILE = 32
_TILE_SHIFT = TILE.bit_length() - 1

#: Attribute names a fragment stage's lane code may read as ``a_{NAME}_{k}`` (float32).
ATTRIBUTE_NAMES = ("COL0", "COL1", "FOGC") + tuple(f"TEX{u}" for u in range(16))
#: Other inputs a fragment stage's lane code may read.
FRAGMENT_INPUTS = {
    "frag_x": "int64 window x of the pixel",
    "frag_y": "int64 window y",
    "frag_z": "float32 window depth (as the staged engine's Fragments.z: the interpolated "
              "depth where a depth buffer exists and the depth test is on or a configuration "
              "is plugged, else 0; with polygon offset folded in for a configuration that may "
              "replace the depth)",
    "front": "bool, the primitive faces front",
}


class Unsupported(Exception):
    """The fused engine cannot serve this draw state (the message says why)."""


@dataclass
class FusedStage:
    """A fragment stage for the fused kernel.

    Attributes
    ----------
    lane : LaneCode
        Reads ``a_{NAME}_{k}`` (:data:`ATTRIBUTE_NAMES`) and :data:`FRAGMENT_INPUTS`; assigns
        ``col_0`` .. ``col_3`` (float32 RGBA, as the staged stage's ``shade`` returns it),
        optionally ``keep`` (bool: False discards the fragment) and ``frag_depth`` (float32,
        a replaced window depth).
    values : dict
        Data argument name (``lane.args``) -> value for this draw.
    label : str
        What it is, for the draw statistics.
    errors : dict
        Data argument name -> message: an int64 (1,) array the lane increments where the
        staged stage would raise; the draw then raises ValueError(message) (after the draw:
        the fused routine cannot stop in the middle).
    """

    lane: LaneCode
    values: dict = field(default_factory=dict)
    label: str = ""
    errors: dict = field(default_factory=dict)


def texture_key(textures: dict):
    """``(key, keep)`` identifying the textures' current state for a stage's cache: their
    packed forms (cached by each texture until it changes) by identity; ``keep`` holds them
    so the identities stay valid. ``(None, None)`` where one cannot be packed (incomplete)."""
    key, keep = [], []
    for u in sorted(textures):
        t = textures[u]
        try:
            pk = t.packed()
        except Exception:           # incomplete, or not a gpuemu texture: no caching
            return None, None
        key.append((u, id(pk)))
        keep.append(pk)
    return tuple(key), keep


class StageCache:
    """The last few :class:`FusedStage` objects a configuration built, by a key of what
    they depend on (so a draw reuses the stage, its lane and its compiled kernel instead of
    generating them again)."""

    def __init__(self, size: int = 4):
        self.size = size
        self.entries: list = []

    def get(self, key, build):
        if key is None:
            return build()
        for k, keep, stage in self.entries:
            if k == key:
                return stage
        stage = build()
        self.entries.insert(0, (key, None, stage))
        del self.entries[self.size:]
        return stage

    def get_with(self, key, keep, build):
        if key is None:
            return build()
        for i, (k, kept, stage) in enumerate(self.entries):
            if k == key:
                return stage
        stage = build()
        self.entries.insert(0, (key, keep, stage))
        del self.entries[self.size:]
        return stage


# ----------------------------------------------------------------------------- binning
@jit(nogil=True)
def _bin_count(i0, i1, j0, j1, area, ntx, shift, counts):
    for t in range(area.shape[0]):
        if area[t] == 0 or i0[t] > i1[t] or j0[t] > j1[t]:
            continue
        for ty in range(j0[t] >> shift, (j1[t] >> shift) + 1):
            for tx in range(i0[t] >> shift, (i1[t] >> shift) + 1):
                counts[ty * ntx + tx] += 1


@jit(nogil=True)
def _bin_fill(i0, i1, j0, j1, area, ntx, shift, ptr, out):
    fill = ptr[:-1].copy()
    for t in range(area.shape[0]):
        if area[t] == 0 or i0[t] > i1[t] or j0[t] > j1[t]:
            continue
        for ty in range(j0[t] >> shift, (j1[t] >> shift) + 1):
            for tx in range(i0[t] >> shift, (i1[t] >> shift) + 1):
                k = ty * ntx + tx
                out[fill[k]] = t
                fill[k] += 1


def bin_triangles(ts, width: int, height: int):
    """Tile lists in submission order: ``(ptr int64 (ntiles + 1,), tri int64 (M,), ntx)``;
    tile ``k``'s triangles are ``tri[ptr[k]:ptr[k + 1]]``, ascending."""
    ntx = (width + TILE - 1) >> _TILE_SHIFT
    nty = (height + TILE - 1) >> _TILE_SHIFT
    counts = np.zeros(ntx * nty, np.int64)
    _bin_count(ts.i0, ts.i1, ts.j0, ts.j1, ts.area, ntx, _TILE_SHIFT, counts)
    ptr = np.zeros(ntx * nty + 1, np.int64)
    np.cumsum(counts, out=ptr[1:])
    out = np.empty(int(ptr[-1]), np.int64)
    _bin_fill(ts.i0, ts.i1, ts.j0, ts.j1, ts.area, ntx, _TILE_SHIFT, ptr, out)
    return ptr, out, ntx


# ----------------------------------------------------------------------------- the plan
@dataclass
class DrawPlan:
    """What a fused draw needs besides the data: everything that changes the kernel's code.

    Built by the caller (the context) from its state; ``key()`` is the kernel cache key.
    """

    stage: FusedStage
    ops_key: tuple
    color_format: str                 # "rgba8", "float32", "float_nv"
    depth_bits: int
    reads: dict                       # attribute name -> sorted components read
    need_z: bool                      # frag_z is interpolated (else 0)
    z_offset_in_shader: bool          # polygon offset folded into frag_z before shading
    ops_offset: bool                  # polygon offset added in the depth quantisation
    stipple: bool
    scissor: bool
    alpha_test: tuple | None          # (func,) or None
    encode: tuple                     # components of the fragment colour the ops read
    two_side: bool = False            # COL0 / COL1 from BFC0 / BFC1 on back-facing triangles
    early_depth: int | None = None    # depth func of the early test (against the buffer as
                                      # it was before the draw), or None

    def key(self) -> tuple:
        return (self.stage.lane.key, self.ops_key, self.color_format, self.depth_bits,
                tuple(sorted((k, tuple(v)) for k, v in self.reads.items())), self.need_z,
                self.z_offset_in_shader, self.ops_offset, self.stipple, self.scissor,
                self.alpha_test, self.encode, self.two_side, self.early_depth)


_CMP = {gl.LESS: "<", gl.LEQUAL: "<=", gl.EQUAL: "==", gl.GEQUAL: ">=", gl.GREATER: ">",
        gl.NOTEQUAL: "!="}

#: Counter slots of the fused kernel's ``cnt`` row: the ordered stage's five, then these.
_COUNTERS = ("killed_depth", "depth_writes", "passed", "killed_stencil", "stencil_writes",
             "fragments", "killed_shader", "killed_scissor", "killed_alpha", "early_depth_killed")


def _kernel_source(plan: DrawPlan, ops: LaneCode) -> tuple[str, list]:
    """Source of the fused kernel and its data arguments after the fixed ones."""
    stage = plan.stage.lane
    reads = plan.reads
    fixed = ["tiles", "ptr", "tri", "ntx", "width", "height", "X", "Y", "EX", "EY", "BI",
             "AREA", "I0", "I1", "J0", "J1", "one", "half", "tris", "invw", "zw", "poff",
             "stip", "scbox", "aref", "FRONT", "edb", "cnt"]
    back = {"COL0": "BFC0", "COL1": "BFC1"} if plan.two_side else {}
    vattr = [f"V_{name}" for name in sorted(reads)] + \
        [f"V_{back[name]}" for name in sorted(reads) if name in back]
    # the ordered stage's counters go to this thread's row of cnt, not to its counts array
    data = list(dict.fromkeys(list(stage.args) + [a for a in ops.args
                                                  if not a.endswith("counts")]))
    L = [f"def fused_kernel({', '.join(fixed + vattr + data)}):"]
    L += indent(stage.setup, 1)
    L += indent(ops.setup, 1)
    L += ["    n_frag = 0", "    n_kshader = 0", "    n_kscissor = 0", "    n_kalpha = 0",
          "    n_early = 0"]
    if plan.scissor:
        L += ["    sx0 = scbox[0]", "    sy0 = scbox[1]", "    sx1 = scbox[0] + scbox[2]",
              "    sy1 = scbox[1] + scbox[3]"]
    L += ["    for ti in range(tiles.shape[0]):",
          "        tile = tiles[ti]",
          f"        tx0 = (tile % ntx) << {_TILE_SHIFT}",
          f"        ty0 = (tile // ntx) << {_TILE_SHIFT}",
          f"        tx1 = min(tx0 + {TILE}, width) - 1",
          f"        ty1 = min(ty0 + {TILE}, height) - 1",
          "        for k in range(ptr[tile], ptr[tile + 1]):",
          "            t = tri[k]"]
    T = []                                     # per-triangle statements
    T += ["X0 = X[t, 0]", "X1 = X[t, 1]", "X2 = X[t, 2]",
          "Y0 = Y[t, 0]", "Y1 = Y[t, 1]", "Y2 = Y[t, 2]",
          "edx0 = EX[t, 0]", "edx1 = EX[t, 1]", "edx2 = EX[t, 2]",
          "edy0 = EY[t, 0]", "edy1 = EY[t, 1]", "edy2 = EY[t, 2]",
          "bi0 = BI[t, 0]", "bi1 = BI[t, 1]", "bi2 = BI[t, 2]",
          "af = np.float64(AREA[t])",
          "i_lo = max(I0[t], tx0)", "i_hi = min(I1[t], tx1)",
          "j_lo = max(J0[t], ty0)", "j_hi = min(J1[t], ty1)",
          "v0 = tris[t, 0]", "v1 = tris[t, 1]", "v2 = tris[t, 2]"]
    if reads:
        T += ["iw0 = invw[t, 0]", "iw1 = invw[t, 1]", "iw2 = invw[t, 2]"]
    for name in sorted(reads):
        if name in back:
            # two-sided colours: the back colours on a back-facing triangle (the staged
            # engine's per-triangle choice, the same values)
            T.append("if FRONT[t]:")
            T += [f"    A_{name}_{c}_{v} = np.float64(V_{name}[v{v}, {c}])"
                  for c in reads[name] for v in range(3)]
            T.append("else:")
            T += [f"    A_{name}_{c}_{v} = np.float64(V_{back[name]}[v{v}, {c}])"
                  for c in reads[name] for v in range(3)]
            continue
        for c in reads[name]:
            for v in range(3):
                T.append(f"A_{name}_{c}_{v} = np.float64(V_{name}[v{v}, {c}])")
    if plan.need_z:
        T += ["z0 = np.float64(zw[v0])", "z1 = np.float64(zw[v1])", "z2 = np.float64(zw[v2])"]
    if plan.z_offset_in_shader or plan.ops_offset:
        T.append("po = poff[t]")
    T += ["for jj in range(j_lo, j_hi + 1):",
          "    py = jj * one + half",
          "    for ii in range(i_lo, i_hi + 1):",
          "        px = ii * one + half",
          "        e0 = edx0 * (py - Y1) - edy0 * (px - X1)",
          "        e1 = edx1 * (py - Y2) - edy1 * (px - X2)",
          "        e2 = edx2 * (py - Y0) - edy2 * (px - X0)",
          "        if e0 + bi0 <= 0 or e1 + bi1 <= 0 or e2 + bi2 <= 0:",
          "            continue"]
    F = []                                     # per-fragment statements
    if plan.stipple:
        F += ["if not stip[jj & 31, ii & 31]:", "    continue"]
    F += ["n_frag += 1", "q0 = np.float64(e0) / af", "q1 = np.float64(e1) / af",
          "q2 = np.float64(e2) / af"]
    if reads:
        F += ["w0 = q0 * iw0", "w1 = q1 * iw1", "w2 = q2 * iw2", "ws = (w0 + w1) + w2",
              "pw0 = w0 / ws", "pw1 = w1 / ws", "pw2 = w2 / ws"]
    for name in sorted(reads):
        for c in reads[name]:
            F.append(f"a_{name}_{c} = np.float32((pw0 * A_{name}_{c}_0 + pw1 * A_{name}_{c}_1)"
                     f" + pw2 * A_{name}_{c}_2)")
    if plan.need_z:
        F += ["zz = (q0 * z0 + q1 * z1) + q2 * z2",
              "if zz < 0.0:", "    zz = 0.0", "elif zz > 1.0:", "    zz = 1.0",
              "frag_z = np.float32(zz)"]
    else:
        F.append("frag_z = np.float32(0.0)")
    if plan.z_offset_in_shader:
        F += ["zo = np.float64(frag_z) + po",
              "if zo < 0.0:", "    zo = 0.0", "elif zo > 1.0:", "    zo = 1.0",
              "frag_z = np.float32(zo)"]
    F += ["frag_x = ii", "frag_y = jj", "front = FRONT[t]" if "front" in stage.inputs else "pass"]
    scale = float((1 << plan.depth_bits) - 1)
    if plan.early_depth is not None:
        # the staged engine's early test: against the buffer as it was before the draw
        # (no polygon offset, no depth replacement: the ordered stage's own fz)
        func = plan.early_depth
        F += ["ez = np.float64(frag_z)", "if not ez > 0.0:", "    ez = 0.0",
              "elif ez > 1.0:", "    ez = 1.0", f"efz = np.uint32(np.floor(ez * {scale!r} + 0.5))"]
        if func == gl.NEVER:
            F += ["n_early += 1", "continue"]
        else:
            F += [f"if not (efz {_CMP[func]} edb[jj * width + ii]):", "    n_early += 1",
                  "    continue"]
    F += list(stage.body)
    if "keep" in stage.outputs:
        F += ["if not keep:", "    n_kshader += 1", "    continue"]
    if plan.scissor:
        F += ["if ii < sx0 or ii >= sx1 or jj < sy0 or jj >= sy1:", "    n_kscissor += 1",
              "    continue"]
    F += ["p = jj * width + ii"]
    fmt = plan.color_format
    need_enc = sorted(set(plan.encode) | ({3} if plan.alpha_test is not None else set()))
    for c in need_enc:
        if fmt == "rgba8":
            F.append(f"fs{c} = q8(col_{c})")
        elif fmt == "float32":
            F.append(f"fs{c} = c01(col_{c})")
        else:
            F.append(f"fs{c} = col_{c}")
    if plan.alpha_test is not None:
        func = plan.alpha_test[0]
        if func == gl.NEVER:
            F += ["n_kalpha += 1", "continue"]
        elif func != gl.ALWAYS:
            F += [f"if not (fs3 {_CMP[func]} aref):", "    n_kalpha += 1", "    continue"]
    zsrc = "frag_depth" if "frag_depth" in stage.outputs else "frag_z"
    if "fz" in ops.inputs:
        if plan.ops_offset:
            F += [f"zq = np.float64({zsrc}) + po"]
        else:
            F += [f"zq = np.float64({zsrc})"]
        F += ["if not zq > 0.0:", "    zq = 0.0", "elif zq > 1.0:", "    zq = 1.0",
              f"fz = np.uint32(np.floor(zq * {scale!r} + 0.5))"]
    F += list(ops.body)
    T += indent(F, 2)
    L += indent(T, 3)
    P = ops.args[0][:-len("cbuf")]
    L += [f"    cnt[{i}] += {P}{c}"
          for i, c in enumerate(("killed", "dwrites", "passed", "skilled", "swrites"))]
    L += ["    cnt[5] += n_frag", "    cnt[6] += n_kshader", "    cnt[7] += n_kscissor",
          "    cnt[8] += n_kalpha", "    cnt[9] += n_early"]
    return "\n".join(L) + "\n", vattr + data


_KERNELS: dict = {}
_LOCK = threading.Lock()


def kernel_cache_info() -> int:
    """Number of fused kernels compiled in this process."""
    return len(_KERNELS)


def _kernel(plan: DrawPlan, ops: LaneCode):
    key = plan.key()
    k = _KERNELS.get(key)
    if k is not None:
        return k
    src, data_args = _kernel_source(plan, ops)
    from .fragment_ops import _c01, _q8
    # q8 / c01: the ordered stage's own store conversions are the incoming colour's
    # encoding too (Framebuffer.encode_color: clamp to [0, 1], round half up to 8 bits)
    env = merge_env(plan.stage.lane.env, ops.env, {"np": np, "q8": _q8, "c01": _c01})
    # a local of the routine must not shadow a global of a lane (ARBfp's ex2 was once an edge
    # coefficient's name)
    shadowed = sorted(set(re.findall(r"^\s*(\w+) = ", src, re.M)) & set(env))
    if shadowed:
        raise ValueError(f"fused kernel: the locals {shadowed} shadow the lanes' globals")
    label = hashlib.sha1(repr(key).encode()).hexdigest()[:10]
    fn = jit_generated(src, "fused_kernel", env, "fused", f"<fused kernel {label}>",
                       fastmath=False, nogil=True, error_model="numpy")
    fn.source = src
    with _LOCK:
        _KERNELS[key] = (fn, data_args)
    return fn, data_args


# ----------------------------------------------------------------------------- running
def _tile_groups(ptr: np.ndarray, threads: int) -> list:
    """Non-empty tiles split into ``threads`` groups of about equal work (triangle count),
    largest first (longest-processing-time order)."""
    counts = np.diff(ptr)
    tiles = np.flatnonzero(counts)
    if threads <= 1 or tiles.size <= 1:
        return [tiles.astype(np.int64)]
    order = tiles[np.argsort(-counts[tiles], kind="stable")]
    groups = [[] for _ in range(threads)]
    load = np.zeros(threads, np.int64)
    for t in order:
        g = int(np.argmin(load))
        groups[g].append(t)
        load[g] += counts[t]
    return [np.asarray(g, np.int64) for g in groups if g]


def draw_triangles(plan: DrawPlan, ops: LaneCode, fb, ts, tris, inv_w, zw, vattrs: dict,
                   poff, stipple, scissor_box, alpha_ref, ops_values: dict, front,
                   threads: int | None = None) -> dict:  # noqa: C901
    """Run one fused draw into ``fb``; returns the counters (:data:`_COUNTERS` names).

    Parameters
    ----------
    plan : DrawPlan
    ops : LaneCode
        The per-fragment operations' lane (:func:`gpuemu.pipeline.fragment_ops.ops_lane`).
    fb : Framebuffer
    ts : raster.TriangleSetup
    tris : int64 (T, 3)
        Vertex rows of the triangles (after clipping and culling).
    inv_w : float64 (V,)
    zw : float32 (V,)
    vattrs : dict name -> float32 (V, 4)
    poff : float64 (T,) or None
        Polygon offset per triangle.
    stipple : bool (32, 32) or None
    scissor_box : (x, y, w, h) or None
    alpha_ref : uint8 / float32 or None
    ops_values : dict
        Values of the ordered stage's data arguments (``cbuf``, ``dbuf``, ...).
    front : bool (T,)
        The triangle's primitive faces front.
    """
    ptr, tri_list, ntx = bin_triangles(ts, fb.width, fb.height)
    fn, data_args = _kernel(plan, ops)
    threads = thread_count() if threads is None else int(threads)
    groups = _tile_groups(ptr, threads)
    tri_invw = np.ascontiguousarray(inv_w[tris]) if plan.reads else np.zeros((1, 3))
    values = dict(plan.stage.values)
    values.update(ops_values)
    for name in plan.reads:
        values[f"V_{name}"] = np.ascontiguousarray(vattrs[name], np.float32)
        if plan.two_side and name in ("COL0", "COL1"):
            b = "BFC" + name[3]
            values[f"V_{b}"] = np.ascontiguousarray(vattrs[b], np.float32)
    data = [values[a] for a in data_args]
    cnt = np.zeros((len(groups), len(_COUNTERS)), np.int64)
    zw_ = np.ascontiguousarray(zw, np.float32)
    po = np.zeros(1) if poff is None else np.ascontiguousarray(poff, np.float64)
    stip = np.ones((32, 32), np.bool_) if stipple is None else np.ascontiguousarray(stipple)
    box = np.zeros(4, np.int64) if scissor_box is None else np.asarray(scissor_box, np.int64)
    if alpha_ref is None:
        alpha_ref = np.uint8(0) if plan.color_format == "rgba8" else np.float32(0)
    tris = np.ascontiguousarray(tris, np.int64)
    front = np.ascontiguousarray(front, np.bool_)
    # the early depth test reads the buffer as it was before the draw
    edb = fb.depth.reshape(-1).copy() if plan.early_depth is not None else np.zeros(1, np.uint32)

    def run(g):
        fn(groups[g], ptr, tri_list, ntx, fb.width, fb.height, ts.X, ts.Y, ts.ex, ts.ey,
           ts.bias, ts.area, ts.i0, ts.i1, ts.j0, ts.j1, ts.one, ts.half, tris, tri_invw,
           zw_, po, stip, box, alpha_ref, front, edb, cnt[g], *data)

    if len(groups) == 1:
        run(0)
    else:
        from ..runtime import run_lanes
        run_lanes(lambda a, b: [run(g) for g in range(a, b)], len(groups), threads=len(groups),
                  min_lanes=1)
    for name, message in plan.stage.errors.items():
        if values[name][0]:
            values[name][0] = 0
            raise ValueError(message)
    tot = cnt.sum(axis=0)
    return {k: int(v) for k, v in zip(_COUNTERS, tot)}


# ----------------------------------------------------------------------------- stages
def _check_fog(fog):
    if fog.enabled:
        fog.validate()
        if fog.mode == gl.LINEAR and np.float32(fog.end) == np.float32(fog.start):
            raise Unsupported("LINEAR fog with FOG_START == FOG_END (the staged engine "
                              "reports the error)")


def color_sum_fog_lines(lane: LaneCode, values: dict, color_sum: bool, fog) -> None:
    """Append color sum (section 3.9) and fog (section 3.10) to ``lane``: from its ``c_0`` ..
    ``c_3`` to ``col_0`` .. ``col_3``, the float32 operations of
    :func:`gpuemu.pipeline.texenv.color_sum_and_fog`."""
    from .texenv import clamp01_s, exp_f32_s

    _check_fog(fog)
    B = lane.body
    if color_sum:
        for k in range(3):
            lane.inputs[f"a_COL1_{k}"] = "COL1"
            B.append(f"c_{k} = clamp01(c_{k} + clamp01(a_COL1_{k}))")
        B.append("c_3 = clamp01(c_3)")
    if fog.enabled:
        lane.inputs["a_FOGC_0"] = "FOGC"
        lane.args.append("fog_p")
        if fog.mode == gl.LINEAR:
            B.append("ff = (fog_p[0] - a_FOGC_0) / (fog_p[0] - fog_p[1])")
        elif fog.mode == gl.EXP:
            B.append("ff = exp_f32(-(fog_p[2] * a_FOGC_0))")
        else:
            B.append("dcf = fog_p[2] * a_FOGC_0")
            B.append("ff = exp_f32(-(dcf * dcf))")
        B.append("ff = clamp01(ff)")
        for k in range(3):
            B.append(f"c_{k} = ff * c_{k} + (F1 - ff) * fog_p[{3 + k}]")
        values["fog_p"] = np.array([fog.end, fog.start, fog.density, *fog.color[:3]],
                                   np.float32)
    B += [f"col_{k} = c_{k}" for k in range(4)]
    lane.outputs.update({f"col_{k}": "color" for k in range(4)})
    lane.env.update({"clamp01": clamp01_s, "exp_f32": exp_f32_s, "F1": np.float32(1.0),
                     "np": np})
    lane.key = lane.key + ("color sum" if color_sum else "",
                           None if not fog.enabled else ("fog", fog.mode))


def with_color_sum_and_fog(stage: FusedStage, color_sum: bool, fog) -> FusedStage:
    """``stage`` followed by color sum and fog (for a configuration they still follow, as
    ATI_fragment_shader's)."""
    lane = LaneCode(body=list(stage.lane.body) + [f"c_{k} = col_{k}" for k in range(4)],
                    setup=list(stage.lane.setup), inputs=dict(stage.lane.inputs),
                    outputs={k: v for k, v in stage.lane.outputs.items()
                             if not k.startswith("col_")},
                    args=list(stage.lane.args), env=dict(stage.lane.env),
                    key=("post", stage.lane.key))
    values = dict(stage.values)
    color_sum_fog_lines(lane, values, color_sum, fog)
    return FusedStage(lane, values, stage.label + " + color sum and fog", dict(stage.errors))


def conventional_stage(units_active: list, fog, color_sum: bool):
    """The conventional fragment stage (texture environment, color sum, fog) as lane code,
    for the states it covers: no texture unit active (texturing that passes the primary
    color on), color sum on or off, fog off or LINEAR / EXP / EXP2. Raises
    :class:`Unsupported` otherwise. Same float32 operations as
    :func:`gpuemu.pipeline.texenv.texenv_shade`."""
    from .texenv import clamp01_s

    if units_active:
        raise Unsupported("conventional texturing with an active texture unit")
    lane = LaneCode(key=("conventional",))
    for k in range(4):
        lane.body.append(f"c_{k} = clamp01(clamp01(a_COL0_{k}))")
        lane.inputs[f"a_COL0_{k}"] = "COL0"
    lane.env["clamp01"] = clamp01_s
    values: dict = {}
    color_sum_fog_lines(lane, values, color_sum, fog)
    return FusedStage(lane, values, "conventional")
