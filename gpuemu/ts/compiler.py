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

from .._kernel_cache import jit, jit_generated
from . import ir, ops
from .plan import CONVENTIONAL

__all__ = ["compile_plan", "kernel_source", "kernel_arguments", "cache_info"]

_JIT = dict(fastmath=False, error_model="numpy", nogil=True)
_OPS = {name: jit(**_JIT)(getattr(ops, name)) for name in (
    "clamp01", "project", "dot3", "expand_normal", "signed_hilo_z", "offset_coord",
    "offset_scale_factor", "reflect", "depth_replace", "depth_in_range", "cull_less",
    "cull_gequal")}
_CACHE: dict = {}
NCOMP = {"ALPHA": 1, "LUMINANCE": 1, "INTENSITY": 1, "LUMINANCE_ALPHA": 2, "RGB": 3, "RGBA": 4,
         "HILO": 2, "DSDT": 2, "DSDT_MAG": 3, "DSDT_MAG_INTENSITY": 4}


def _convert(u: int, base: str) -> tuple[list, list | None]:
    """Source expressions of the shader and RGBA results from ``b{u}`` (Table 3.E / 3.D)."""
    b = [f"b{u}[{k}]" for k in range(NCOMP[base])]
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


def kernel_source(plans) -> tuple[str, list]:
    """Python source of the kernel for ``plans`` and the fetching units it takes textures of."""
    fetch_units = [p.unit for p in plans if p.fetch]
    args = kernel_arguments(len(plans))
    for u in fetch_units:
        args += [f"tx{u}", f"lv{u}", f"ip{u}", f"fp{u}"]
    L = [f"def ts_kernel({', '.join(args)}):"]
    for u in fetch_units:
        L.append(f"    b{u} = np.empty(4, np.float32)")
    L.append("    for i in range(n):")
    body = []
    emit = body.append
    have_dot = set()
    have_sh = set()

    def coord(u, k):
        return f"tc{u}[i, {k}]"

    def dot(u):
        if u in have_dot:
            return f"d{u}"
        p = plans[u]
        x, y, z = (f"sh{p.previous}_{k}" for k in range(3))
        if p.dot_mode == "hilo_unsigned":
            z = "F1"
        elif p.dot_mode == "hilo_signed":
            z = f"signed_hilo_z({x}, {y})"
        elif p.dot_mode == "expand":
            x, y, z = (f"expand_normal({v})" for v in (x, y, z))
        emit(f"d{u} = dot3({coord(u, 0)}, {coord(u, 1)}, {coord(u, 2)}, {x}, {y}, {z})")
        have_dot.add(u)
        return f"d{u}"

    for p in plans:
        u, op = p.unit, p.operation
        s, t, r, q = (coord(u, k) for k in range(4))
        cs = None
        if op == "NONE" or (op in ir.FETCH_TARGET and not p.fetch):
            continue
        if op == "PASS_THROUGH":
            for k, c in enumerate((s, t, r, q)):
                emit(f"sh{u}_{k} = clamp01({c})")
                if p.shader:
                    emit(f"shader_out{u}[i, {k}] = sh{u}_{k}")
            have_sh.add(u)
            if p.rgba:
                for k in range(4):
                    emit(f"rgba_out{u}[i, {k}] = sh{u}_{k}")
            continue
        if op == "CULL_FRAGMENT":
            tests = [f"cull_{'less' if m == 'LESS' else 'gequal'}({c})"
                     for c, m in zip((s, t, r, q), p.cull_modes)]
            emit(f"if not ({' and '.join(tests)}):")
            emit("    keep[i] = False")
            continue
        if op == "TEXTURE_1D":
            cs = [f"project({s}, {q})", "F0", "F0"]
        elif op in ("TEXTURE_2D", "TEXTURE_RECTANGLE"):
            cs = [f"project({s}, {q})", f"project({t}, {q})", "F0"]
        elif op == "TEXTURE_3D":
            cs = [f"project({s}, {q})", f"project({t}, {q})", f"project({r}, {q})"]
        elif op == "TEXTURE_CUBE_MAP":
            cs = [s, t, r]
        elif op.startswith("OFFSET_TEXTURE"):
            v = p.previous
            cs = [f"offset_coord({s}, sh{v}_0, sh{v}_1, params[{u}, 0], params[{u}, 2])",
                  f"offset_coord({t}, sh{v}_0, sh{v}_1, params[{u}, 1], params[{u}, 3])", "F0"]
        elif op == "DEPENDENT_AR_TEXTURE_2D":
            cs = [f"sh{p.previous}_3", f"sh{p.previous}_0", "F0"]
        elif op == "DEPENDENT_GB_TEXTURE_2D":
            cs = [f"sh{p.previous}_1", f"sh{p.previous}_2", "F0"]
        elif op == "DOT_PRODUCT":
            if p.dot:
                dot(u)
                if p.shader:
                    emit(f"shader_out{u}[i, 0] = d{u}")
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
                e3 = (coord(u - 2, 3), coord(u - 1, 3), q)
            else:
                e3 = (f"params[{u}, 6]", f"params[{u}, 7]", f"params[{u}, 8]")
            emit(f"c{u}_0, c{u}_1, c{u}_2 = reflect({', '.join(n3)}, {', '.join(e3)})")
            cs = [f"c{u}_0", f"c{u}_1", f"c{u}_2"]
        elif op == "DOT_PRODUCT_DEPTH_REPLACE":
            emit(f"dr = depth_replace({dot(u - 1)}, {dot(u)})")
            emit("depth_out[i] = dr")
            emit("if not depth_in_range(dr, lo, hi):")
            emit("    keep[i] = False")
            continue
        else:  # pragma: no cover
            raise AssertionError(op)
        lod = f"lods{u}[i]" if op in CONVENTIONAL else "FNAN"
        emit(f"sample(tx{u}, lv{u}, ip{u}, fp{u}, {cs[0]}, {cs[1]}, {cs[2]}, {lod}, b{u})")
        sh, rg = _convert(u, p.base)
        for k in range(4):
            emit(f"sh{u}_{k} = {sh[k]}")
            if p.shader:    # a result only later stages read stays in locals
                emit(f"shader_out{u}[i, {k}] = sh{u}_{k}")
        have_sh.add(u)
        if op in ("OFFSET_TEXTURE_2D_SCALE", "OFFSET_TEXTURE_RECTANGLE_SCALE"):
            emit(f"sc{u} = offset_scale_factor(params[{u}, 5], params[{u}, 4], sh{p.previous}_2)")
            rg = [f"sc{u} * sh{u}_0", f"sc{u} * sh{u}_1", f"sc{u} * sh{u}_2", f"sh{u}_3"]
        if p.rgba and rg is not None:
            for k in range(4):
                emit(f"rgba_out{u}[i, {k}] = {rg[k]}")
    if not body:
        body.append("pass")
    L += ["        " + line for line in body]
    return "\n".join(L) + "\n", fetch_units


def compile_plan(plans):
    """``(kernel, fetch units, source, writes)`` for ``plans``, cached in memory by the plan
    (``writes``: see :func:`_writes`)."""
    key = tuple(plans)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    from ..texture import kernels

    src, fetch_units = kernel_source(plans)
    # kernels.sample, called (not kernels.sample_inline): inlining the sampler at Numba IR
    # level gives the same bits and a ~17 % faster kernel warm (GeForce3 cell projection,
    # 5.2 M fragments: 0.55 s instead of 0.665 s), but compiling the two-fetch kernel takes
    # 1.7 s longer, so a one-render process such as the `celproj` quick start (0.02 s saved)
    # loses; measured 2026-12-13, docs/cell_projection.md "Benchmark".
    env = dict(_OPS, np=np, F0=ops.F0, F1=ops.F1, FNAN=np.float32(np.nan),
               sample=kernels.sample)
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
