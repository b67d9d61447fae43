"""Numba kernel specialised by a texture shader configuration.

For a tuple of :class:`~gpuemu.ts.plan.StagePlan` (operations actually performed, fetched
base formats, dot-product mappings, cull modes, which results are needed), generate
straight-line Python source with one loop over fragments, ``exec`` it and ``numba.njit`` it
(``fastmath=False``, ``error_model="numpy"`` so a division by zero gives inf/NaN as in NumPy).
Stages that do nothing (NONE, inconsistent) and fetches nobody reads emit no code. Texture
lookups call :func:`gpuemu.texture.kernels.sample` on the four arrays of ``tex.packed()``;
textures, offset matrices, scales, biases and eye vectors are passed as data, so the cache key
is the plan alone (the sampler's filters and wraps are read from ``iparams`` at run time).

What each operation computes is printed from its row of :data:`gpuemu.ts.semantics.TABLE`
(:func:`gpuemu.lang.terms.render`): calls of the element functions the NumPy interpreter
evaluates on arrays, compiled by Numba into the kernel: both executors give bit-identical
float32 results.
"""
from __future__ import annotations

import numpy as np

from ..runtime import jit_generated
from ..pipeline.lanes import LaneCode, indent
from ..lang.terms import render
from . import semantics as sem

__all__ = ["compile_plan", "kernel_source", "kernel_arguments", "lane_code", "cache_info"]

_JIT = dict(fastmath=False, error_model="numpy", nogil=True)
_CACHE: dict = {}
#: Components of a fetched texel by base format.
NCOMP = {base: sem.texel_components(base) for base in sem.SHADER_RESULTS}


def _convert(buf, base: str) -> tuple[list, list | None]:
    """Source expressions of the shader and RGBA results from the fetched texel
    (:data:`~gpuemu.ts.semantics.SHADER_RESULTS`); ``buf(k)`` is the expression of its
    component k."""
    sh, rgba = sem.SHADER_RESULTS[base]

    def text(terms):
        return [render(t, lambda s: buf(s.comp), sem.element_name) for t in terms]
    sh_text = text(sh)
    if rgba is None:
        return sh_text, None
    return sh_text, (sh_text if rgba is sh else text(rgba))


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
    kills = any(sem.TABLE[p.operation].tests for p in plans)
    if kills:
        emit(f"{P}keep = True")
        lane.outputs[f"{P}keep"] = "keep"
    have_dot = set()
    count = [0]

    def tmp(expr):
        count[0] += 1
        name = f"{P}e{count[0]}"
        emit(f"{name} = {expr}")
        return name

    def coord(u, k):
        name = f"{P}tc{u}_{k}"
        lane.inputs[name] = f"tc{u}[{k}]"
        return name

    def operands(p):
        """``src(Src(k, c))`` of unit ``p.unit``'s terms (see :mod:`gpuemu.ts.semantics`)."""
        u = p.unit
        names = {
            sem.TC: lambda c: coord(u, c),
            sem.PREV: lambda c: f"{P}sh{p.previous}_{c}",
            sem.PARAM: lambda c: f"{P}params[{u}, {c}]",
            sem.DOT: lambda c: dot(u - 2 + c),
            sem.EYE: lambda c: coord(u - 2 + c, 3),
            sem.TEXEL: lambda c: f"{P}sh{u}_{c}",
            sem.RANGE: lambda c: (f"{P}lo", f"{P}hi")[c],
        }
        return lambda s: names[s.k](s.comp)

    def term(t, p, memo=None):
        return render(t, operands(p), sem.element_name, tmp, memo)

    def dot(u):
        if u not in have_dot:
            d = term(sem.DOT_PRODUCT(plans[u].dot_mode), plans[u])
            emit(f"{P}d{u} = {d}")
            have_dot.add(u)
        return f"{P}d{u}"

    def out_rgba(u, vals):
        for k in range(4):
            emit(f"{P}rgba{u}_{k} = {vals[k]}")
            lane.outputs[f"{P}rgba{u}_{k}"] = f"rgba{u}[{k}]"

    for p in plans:
        u, op = p.unit, p.operation
        row = sem.TABLE[op]
        if op == "NONE" or (row.coords is not None and not p.fetch):
            continue
        memo = {}
        if row.shader is not None:
            if op == "DOT_PRODUCT" and not p.dot:
                continue
            for k, t in enumerate(row.shader):
                emit(f"{P}sh{u}_{k} = {term(t, p, memo)}")
                lane.outputs[f"{P}sh{u}_{k}"] = f"shader{u}[{k}]"
            if p.rgba:
                out_rgba(u, [f"{P}sh{u}_{k}" for k in range(4)])
            continue
        tests = []
        for test in row.tests:
            if test == "cull":
                tests += [render(sem.CULL_MODES[m], lambda s, k=k: coord(u, k), sem.element_name,
                                 tmp) for k, m in enumerate(p.cull_modes)]
            else:
                tests.append(term(test, p, memo))
        if row.depth is not None:
            emit(f"{P}dr = {term(row.depth, p, memo)}")
            lane.outputs[f"{P}dr"] = "depth"
        if tests:
            emit(f"if not ({' and '.join(tests)}):")
            emit(f"    {P}keep = False")
        if row.coords is None:
            continue
        cs = [term(t, p, memo) for t in row.coords]
        if row.conventional:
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
        if row.rgba is not None:
            rg = [term(t, p, memo) for t in row.rgba]
        if p.rgba and rg is not None:
            out_rgba(u, rg)
    lane.env = dict(sem.ELEMENTS, np=np, F0=sem.F0, F1=sem.F1, FNAN=np.float32(np.nan),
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
