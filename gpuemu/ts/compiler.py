"""Numba kernel specialised by a texture shader configuration.

For a tuple of :class:`~gpuemu.ts.plan.StagePlan` (operations actually performed, fetched
base formats, dot-product mappings, cull modes, which results are needed), generate
straight-line Python source with one loop over fragments, ``exec`` it and ``numba.njit`` it
(``fastmath=False``, ``error_model="numpy"`` so a division by zero gives inf/NaN as in NumPy).
Stages that do nothing (NONE, inconsistent) and fetches nobody reads emit no code. Texture
lookups call :func:`gpuemu.texture.kernels.sample` on the four arrays of ``tex.packed()``;
textures, offset matrices, scales, biases and eye vectors are passed as data, so the cache key
is the plan alone (the sampler's filters and wraps are read from ``iparams`` at run time).

The per-operation arithmetic is the functions of :mod:`.ops`, njit-ed, which the NumPy
interpreter applies to arrays: both executors give bit-identical float32 results.
"""
from __future__ import annotations

import numpy as np

from ..runtime import jit, jit_generated
from ..pipeline.lanes import LaneCode, indent
from . import ir, ops
from .plan import CONVENTIONAL

__all__ = ["compile_plan", "kernel_source", "kernel_arguments", "lane_code", "cache_info"]

_JIT = dict(fastmath=False, error_model="numpy", nogil=True)
_OPS = {name: jit(**_JIT)(getattr(ops, name)) for name in (
    "clamp01", "project", "dot3", "expand_normal", "signed_hilo_z", "offset_coord",
    "offset_scale_factor", "reflect", "depth_replace", "depth_in_range", "cull_less",
    "cull_gequal")}
_CACHE: dict = {}
NCOMP = {"ALPHA": 1, "LUMINANCE": 1, "INTENSITY": 1, "LUMINANCE_ALPHA": 2, "RGB": 3, "RGBA": 4,
         "HILO": 2, "DSDT": 2, "DSDT_MAG": 3, "DSDT_MAG_INTENSITY": 4}


def _convert(buf, base: str) -> tuple[list, list | None]:
    """Source expressions of the shader and RGBA results from the fetched texel (Table 3.E /
    3.D); ``buf(k)`` is the expression of its component k."""
    b = [buf(k) for k in range(NCOMP[base])]
    if base == "ALPHA":
        sh = ["F1", "F1", "F1", b[0]]
    elif base == "LUMINANCE":
        sh = [b[0], b[0], b[0], "F1"]
    elif base == "INTENSITY":
        sh = [b[0]] * 4
    elif base == "LUMINANCE_ALPHA":
        sh = [b[0], b[0], b[0], b[1]]
    elif base == "RGB":
        sh = [b[0], b[1], b[2], "F1"]
    elif base == "RGBA":
        sh = b
    else:
        sh = b + ["F0"] * (4 - len(b))
        return sh, ([b[3]] * 4 if base == "DSDT_MAG_INTENSITY" else None)
    return sh, sh


def kernel_arguments(units: int) -> list:
    """The kernel's array arguments before the textures, per unit ``u`` of ``units``:
    ``tc{u}`` float32 (N, 4) coordinates, ``lods{u}`` float32 (N,) lambda, ``shader_out{u}`` and
    ``rgba_out{u}`` float32 (N, 4) results. Per-unit arrays (not one (units, N, 4) block) let
    the caller pass the interpolated attributes as they are and allocate only the results a
    draw produces; an array the kernel does not touch may have no rows."""
    args = ["n", "params", "lo", "hi", "keep", "depth_out"]
    for name in ("tc", "lods", "shader_out", "rgba_out"):
        args += [f"{name}{u}" for u in range(units)]
    return args


def lane_code(plans, prefix: str = "", samplers: dict | None = None) -> LaneCode:
    """One fragment's texture-shader code for ``plans`` (:class:`~gpuemu.pipeline.lanes.LaneCode`).

    Locals (all names start with ``prefix``): inputs ``tc{u}_{k}`` (float32, the unit's
    interpolated s, t, r, q) and ``lod{u}`` (float32 lambda, NaN = none); outputs
    ``rgba{u}_{k}`` for the units whose RGBA result is produced (``plan.rgba``),
    ``sh{u}_{k}`` (shader results; stored by the staged kernel where ``plan.shader``),
    ``keep`` (only with a CULL_FRAGMENT or depth-replace stage: False where it discards) and
    ``dr``
    (the replaced depth, with a DOT_PRODUCT_DEPTH_REPLACE stage). Data arguments:
    ``params``, ``lo``, ``hi`` and, per fetching unit, the four arrays of ``tex.packed()``
    (``tx{u}``, ``lv{u}``, ``ip{u}``, ``fp{u}``).

    ``samplers`` (unit -> :class:`gpuemu.texture.codegen.SamplerKey`): units whose lookup is
    printed for its static sampler state instead of calling the generic
    :func:`gpuemu.texture.kernels.sample` (the same bits); such a unit's data arguments are
    ``s{u}_tx`` (texels in the key's storage), ``s{u}_lv``, ``s{u}_fp``.
    """
    from ..texture import codegen as tcg
    samplers = samplers or {}
    P = prefix
    fetch_units = [p.unit for p in plans if p.fetch]
    lane = LaneCode(key=("ts", tuple(plans)))
    lane.args = [f"{P}params", f"{P}lo", f"{P}hi"]
    for u in fetch_units:
        if u in samplers:
            continue
        lane.args += [f"{P}tx{u}", f"{P}lv{u}", f"{P}ip{u}", f"{P}fp{u}"]
        lane.setup.append(f"{P}b{u} = np.empty(4, np.float32)")
    if samplers:
        lane.key = lane.key + (tuple(sorted(samplers.items())),)
    body = lane.body
    emit = body.append
    kills = any(p.operation in ("CULL_FRAGMENT", "DOT_PRODUCT_DEPTH_REPLACE") for p in plans)
    if kills:
        emit(f"{P}keep = True")
        lane.outputs[f"{P}keep"] = "keep"
    have_dot = set()

    def coord(u, k):
        name = f"{P}tc{u}_{k}"
        lane.inputs[name] = f"tc{u}[{k}]"
        return name

    def dot(u):
        if u in have_dot:
            return f"{P}d{u}"
        p = plans[u]
        x, y, z = (f"{P}sh{p.previous}_{k}" for k in range(3))
        if p.dot_mode == "hilo_unsigned":
            z = "F1"
        elif p.dot_mode == "hilo_signed":
            z = f"signed_hilo_z({x}, {y})"
        elif p.dot_mode == "expand":
            x, y, z = (f"expand_normal({v})" for v in (x, y, z))
        emit(f"{P}d{u} = dot3({coord(u, 0)}, {coord(u, 1)}, {coord(u, 2)}, {x}, {y}, {z})")
        have_dot.add(u)
        return f"{P}d{u}"

    def out_rgba(u, vals):
        for k in range(4):
            emit(f"{P}rgba{u}_{k} = {vals[k]}")
            lane.outputs[f"{P}rgba{u}_{k}"] = f"rgba{u}[{k}]"

    for p in plans:
        u, op = p.unit, p.operation
        cs = None
        if op == "NONE" or (op in ir.FETCH_TARGET and not p.fetch):
            continue
        if op == "PASS_THROUGH":
            for k in range(4):
                emit(f"{P}sh{u}_{k} = clamp01({coord(u, k)})")
                lane.outputs[f"{P}sh{u}_{k}"] = f"shader{u}[{k}]"
            if p.rgba:
                out_rgba(u, [f"{P}sh{u}_{k}" for k in range(4)])
            continue
        s, t, r, q = (f"{P}tc{u}_{k}" for k in range(4))
        if op == "CULL_FRAGMENT":
            tests = [f"cull_{'less' if m == 'LESS' else 'gequal'}({coord(u, k)})"
                     for k, m in enumerate(p.cull_modes)]
            emit(f"if not ({' and '.join(tests)}):")
            emit(f"    {P}keep = False")
            continue
        if op == "TEXTURE_1D":
            cs = [f"project({coord(u, 0)}, {coord(u, 3)})", "F0", "F0"]
        elif op in ("TEXTURE_2D", "TEXTURE_RECTANGLE"):
            cs = [f"project({coord(u, 0)}, {coord(u, 3)})",
                  f"project({coord(u, 1)}, {q})", "F0"]
        elif op == "TEXTURE_3D":
            cs = [f"project({coord(u, 0)}, {coord(u, 3)})", f"project({coord(u, 1)}, {q})",
                  f"project({coord(u, 2)}, {q})"]
        elif op == "TEXTURE_CUBE_MAP":
            cs = [coord(u, 0), coord(u, 1), coord(u, 2)]
        elif op.startswith("OFFSET_TEXTURE"):
            v = p.previous
            cs = [f"offset_coord({coord(u, 0)}, {P}sh{v}_0, {P}sh{v}_1, {P}params[{u}, 0], "
                  f"{P}params[{u}, 2])",
                  f"offset_coord({coord(u, 1)}, {P}sh{v}_0, {P}sh{v}_1, {P}params[{u}, 1], "
                  f"{P}params[{u}, 3])", "F0"]
        elif op == "DEPENDENT_AR_TEXTURE_2D":
            cs = [f"{P}sh{p.previous}_3", f"{P}sh{p.previous}_0", "F0"]
        elif op == "DEPENDENT_GB_TEXTURE_2D":
            cs = [f"{P}sh{p.previous}_1", f"{P}sh{p.previous}_2", "F0"]
        elif op == "DOT_PRODUCT":
            if p.dot:
                d = dot(u)
                emit(f"{P}sh{u}_0 = {d}")
                lane.outputs[f"{P}sh{u}_0"] = f"shader{u}[0]"
            continue
        elif op in ("DOT_PRODUCT_TEXTURE_2D", "DOT_PRODUCT_TEXTURE_RECTANGLE"):
            cs = [dot(u - 1), dot(u), "F0"]
        elif op in ("DOT_PRODUCT_TEXTURE_CUBE_MAP", "DOT_PRODUCT_TEXTURE_3D"):
            cs = [dot(u - 2), dot(u - 1), dot(u)]
        elif op == "DOT_PRODUCT_DIFFUSE_CUBE_MAP":
            cs = [dot(u - 1), dot(u), dot(u + 1)]
        elif op in ("DOT_PRODUCT_REFLECT_CUBE_MAP", "DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP"):
            n3 = (dot(u - 2), dot(u - 1), dot(u))
            if op == "DOT_PRODUCT_REFLECT_CUBE_MAP":
                e3 = (coord(u - 2, 3), coord(u - 1, 3), coord(u, 3))
            else:
                e3 = (f"{P}params[{u}, 6]", f"{P}params[{u}, 7]", f"{P}params[{u}, 8]")
            emit(f"{P}c{u}_0, {P}c{u}_1, {P}c{u}_2 = reflect({', '.join(n3)}, {', '.join(e3)})")
            cs = [f"{P}c{u}_0", f"{P}c{u}_1", f"{P}c{u}_2"]
        elif op == "DOT_PRODUCT_DEPTH_REPLACE":
            emit(f"{P}dr = depth_replace({dot(u - 1)}, {dot(u)})")
            lane.outputs[f"{P}dr"] = "depth"
            emit(f"if not depth_in_range({P}dr, {P}lo, {P}hi):")
            emit(f"    {P}keep = False")
            continue
        else:  # pragma: no cover
            raise AssertionError(op)
        if op in CONVENTIONAL:
            lod = f"{P}lod{u}"
            lane.inputs[lod] = f"lod{u}"
        else:
            lod = "FNAN"
        if u in samplers:
            key = samplers[u]
            outs = [f"{P}b{u}_{k}" for k in range(key.ncomp)]
            setup, look, args = tcg.lookup_lane(key, f"{P}s{u}_", cs[0], cs[1], cs[2], lod, outs)
            lane.setup += setup
            lane.args += args
            body += look
            sh, rg = _convert(lambda k, u=u: f"{P}b{u}_{k}", p.base)
        else:
            emit(f"sample({P}tx{u}, {P}lv{u}, {P}ip{u}, {P}fp{u}, {cs[0]}, {cs[1]}, {cs[2]}, "
                 f"{lod}, {P}b{u})")
            sh, rg = _convert(lambda k, u=u: f"{P}b{u}[{k}]", p.base)
        for k in range(4):
            emit(f"{P}sh{u}_{k} = {sh[k]}")
            lane.outputs[f"{P}sh{u}_{k}"] = f"shader{u}[{k}]"
        if op in ("OFFSET_TEXTURE_2D_SCALE", "OFFSET_TEXTURE_RECTANGLE_SCALE"):
            emit(f"{P}sc{u} = offset_scale_factor({P}params[{u}, 5], {P}params[{u}, 4], "
                 f"{P}sh{p.previous}_2)")
            rg = [f"{P}sc{u} * {P}sh{u}_0", f"{P}sc{u} * {P}sh{u}_1", f"{P}sc{u} * {P}sh{u}_2",
                  f"{P}sh{u}_3"]
        if p.rgba and rg is not None:
            out_rgba(u, rg)
    lane.env = dict(_OPS, np=np, F0=ops.F0, F1=ops.F1, FNAN=np.float32(np.nan),
                    sample=_sampler())
    if samplers:
        lane.env.update(tcg.ENV)
    return lane


def _sampler():
    from ..texture import kernels
    return kernels.sample


def kernel_source(plans) -> tuple[str, list]:
    """Python source of the staged kernel for ``plans`` (a loop around :func:`lane_code`)
    and the fetching units it takes textures of."""
    lane = lane_code(plans)
    fetch_units = [p.unit for p in plans if p.fetch]
    args = kernel_arguments(len(plans))
    for u in fetch_units:
        args += [f"tx{u}", f"lv{u}", f"ip{u}", f"fp{u}"]
    loads = []
    for name in lane.inputs:
        if name.startswith("lod"):
            loads.append(f"{name} = lods{name[3:]}[i]")
        else:
            u, k = name[2:].split("_")
            loads.append(f"{name} = tc{u}[i, {k}]")
    stores = ["if not keep:", "    keep_arr[i] = False"] if "keep" in lane.outputs else []
    if "dr" in lane.outputs:
        stores.append("depth_out[i] = dr")
    for p in plans:
        u = p.unit
        if p.shader:    # a result only later stages read stays in locals
            for k in range(4):
                if f"sh{u}_{k}" in lane.outputs:
                    stores.append(f"shader_out{u}[i, {k}] = sh{u}_{k}")
        if f"rgba{u}_0" in lane.outputs:
            stores += [f"rgba_out{u}[i, {k}] = rgba{u}_{k}" for k in range(4)]
    head = [a if a != "keep" else "keep_arr" for a in args]
    L = [f"def ts_kernel({', '.join(head)}):"] + indent(lane.setup, 1)
    L.append("    for i in range(n):")
    L += indent(loads + lane.body + stores or ["pass"], 2)
    return "\n".join(L) + "\n", fetch_units


def compile_plan(plans):
    """``(kernel, fetch units, source, writes)`` for ``plans``, cached in memory by the plan
    (``writes``: see :func:`_writes`)."""
    key = tuple(plans)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    src, fetch_units = kernel_source(plans)
    # kernels.sample, called (not kernels.sample_inline): inlining the sampler at Numba IR
    # level gives the same bits and a ~17 % faster kernel warm (GeForce3 cell projection,
    # 5.2 M fragments: 0.55 s instead of 0.665 s), but compiling the two-fetch kernel takes
    # 1.7 s longer, so a one-render process such as the `celproj` quick start (0.02 s saved)
    # loses; measured 2026-12-13, docs/cell_projection.md "Benchmark".
    env = lane_code(plans).env
    kern = jit_generated(src, "ts_kernel", env, "ts", f"<ts kernel {len(_CACHE)}>", **_JIT)
    _CACHE[key] = (kern, fetch_units, src, _writes(src, len(plans)))
    return _CACHE[key]


def _writes(src: str, units: int) -> dict:
    """What the kernel stores, per kind, as sets of units: ``"shader"`` all four components of
    ``shader_out{u}``, ``"dot"`` only component 0 (a DOT_PRODUCT result), ``"rgba"`` all of
    ``rgba_out{u}``, ``"tc"`` / ``"lods"`` the inputs it reads. Every store in the loop body is
    unconditional (culling only clears ``keep``), so a unit listed is written for every lane."""
    out = {k: set() for k in ("shader", "dot", "rgba", "tc", "lods")}
    for u in range(units):
        if f"shader_out{u}[i, 3] =" in src:
            out["shader"].add(u)
        elif f"shader_out{u}[i, 0] =" in src:
            out["dot"].add(u)
        if f"rgba_out{u}[i, 3] =" in src:
            out["rgba"].add(u)
        if f"tc{u}[i," in src:
            out["tc"].add(u)
        if f"lods{u}[i]" in src:
            out["lods"].add(u)
    return out


def cache_info() -> int:
    """Number of distinct compiled kernels."""
    return len(_CACHE)
