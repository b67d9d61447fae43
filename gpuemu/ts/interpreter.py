"""Vectorised NumPy executor of a texture shader configuration.

Walks the stages in unit order and evaluates each stage's operation, its row of
:data:`gpuemu.ts.semantics.TABLE`, on whole arrays of fragments
(:func:`gpuemu.lang.terms.evaluate`); texture accesses go through
:func:`gpuemu.texture.sampling.sample` on ``tex.packed()``. The compiled executor
(:mod:`.compiler`) prints the same rows per lane, so results are bit-identical.
"""
from __future__ import annotations

import numpy as np

from ..lang.terms import evaluate
from . import semantics as sem

__all__ = ["execute", "to_shader_rgba"]

F0, F1 = sem.F0, sem.F1
_C = sem.CONSTANTS


def _full(v, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(v, np.float32), (n,))


def to_shader_rgba(raw: np.ndarray, base: str):
    """Table 3.E and Table 3.D for one fetched texel (:data:`~.semantics.SHADER_RESULTS`).

    Parameters
    ----------
    raw : float32 (N, C)
        The texture's own components (C by base format).
    base : str

    Returns
    -------
    shader : list of 4 float32 (N,) arrays
        The shader result: expanded RGBA for colour formats, (HI, LO, 0, 0) for HILO,
        (DS, DT, MAG, I) with missing components 0 for texture offset groups.
    rgba : list of 4 arrays or None
        The texture unit RGBA result (None means (0,0,0,0)): the shader result for colour
        formats, (I, I, I, I) for DSDT_MAG_INTENSITY (vibrance as intensity), else zero.
    """
    n = raw.shape[0]
    texel = [[raw[:, k] for k in range(raw.shape[1])]]
    sh_terms, rgba_terms = sem.SHADER_RESULTS[base]
    sh = [_full(evaluate(t, texel, _C), n) for t in sh_terms]
    if rgba_terms is None:
        return sh, None
    if rgba_terms is sh_terms:
        return sh, sh
    return sh, [_full(evaluate(t, texel, _C), n) for t in rgba_terms]


class _Lazy:
    """``x[c]`` computed by ``fn(c)`` when read (a dot product is computed only when a term
    reads it)."""

    def __init__(self, fn):
        self.fn = fn

    def __getitem__(self, c):
        return self.fn(c)


def execute(plans, params, tc, textures, lods, depth, depth_range, record=False):
    """Run the planned stages over N fragments.

    Parameters
    ----------
    plans : tuple of StagePlan
    params : float32 (units, N_PARAMS)
    tc : list of float32 (N, 4)
        Texture coordinates (s, t, r, q) per unit.
    textures : dict int -> texture
    lods : list of float32 (N,)
        lambda per unit (NaN: none).
    depth : float32 (N,) or None
        Incoming window depth; needed only for a depth-replace stage.
    depth_range : (float, float)
        DepthRange near and far.
    record : bool
        Also return per-stage intermediate values.

    Returns
    -------
    dict with ``rgba`` {unit: (N,4)}, ``shader`` {unit: (N,4)}, ``keep`` (N,) bool,
    ``depth`` (N,) float32 or None, ``trace`` {unit: {name: array}}.
    """
    from ..texture import sampling

    n = tc[0].shape[0]
    keep = np.ones(n, bool)
    shader = {}
    rgba = {}
    dots = {}
    partial = {}      # shader results of fewer than 4 components (DOT_PRODUCT)
    trace = {u: {} for u in range(len(plans))}
    new_depth = None
    lo = np.float32(min(depth_range))
    hi = np.float32(max(depth_range))

    def cols(u):
        return _Lazy(lambda c: tc[u][:, c])

    def dot_of(u):
        if u not in dots:
            p = plans[u]
            srcs = [cols(u), shader[p.previous]]
            memo = {}
            xyz = [_full(evaluate(t, srcs, _C, None, memo), n)
                   for t in sem.DOT_INPUTS[p.dot_mode]]
            dots[u] = evaluate(sem.DOT_PRODUCT(p.dot_mode), srcs, _C, None, memo)
            if record:
                trace[u]["dot_input"] = np.stack(xyz, axis=1)
                trace[u]["dot"] = dots[u]
        return dots[u]

    def operands(p, texel=None):
        """``Src(k, c)`` of unit ``p.unit``'s terms (see :mod:`gpuemu.ts.semantics`)."""
        u = p.unit
        prev = _Lazy(lambda c: shader[p.previous][c])
        return [cols(u), prev, params[u], _Lazy(lambda c: dot_of(u - 2 + c)),
                _Lazy(lambda c: tc[u - 2 + c][:, 3]), texel, (lo, hi)]

    with np.errstate(all="ignore"):
        for p in plans:
            u, op = p.unit, p.operation
            row = sem.TABLE[op]
            if op == "NONE" or (row.coords is not None and not p.fetch):
                continue   # nothing to do, or a fetch nothing live reads
            srcs = operands(p)
            memo = {}
            if row.shader is not None:
                if op == "DOT_PRODUCT" and not p.dot:
                    continue
                sh = [_full(evaluate(t, srcs, _C, None, memo), n) for t in row.shader]
                if len(sh) < 4:       # DOT_PRODUCT: (dot, 0, 0, 0), assembled at the end
                    partial[u] = sh
                    continue
                shader[u] = sh
                if p.rgba:
                    rgba[u] = sh
                continue
            for test in row.tests:
                if test == "cull":
                    for k, mode in enumerate(p.cull_modes):
                        keep &= evaluate(sem.CULL_MODES[mode], [[tc[u][:, k]]], _C)
                else:
                    keep &= evaluate(test, srcs, _C, None, memo)
            if row.depth is not None:
                new_depth = evaluate(row.depth, srcs, _C, None, memo)
                if record:
                    trace[u]["depth"] = new_depth
            if row.coords is None:
                continue
            coords = [_full(evaluate(t, srcs, _C, None, memo), n) for t in row.coords]
            c3 = np.stack(coords, axis=1).astype(np.float32, copy=False)
            lod = lods[u] if row.conventional else np.full(n, np.nan, np.float32)
            raw = sampling.sample(textures[u].packed(), c3, lod)
            sh, rg = to_shader_rgba(raw, p.base)
            if row.rgba is not None:
                srcs[sem.TEXEL] = sh
                rg = [_full(evaluate(t, srcs, _C, None, memo), n) for t in row.rgba]
                if record:
                    trace[u]["scale"] = evaluate(sem.OFFSET_SCALE, srcs, _C, None, memo)
            shader[u] = sh
            if p.rgba and rg is not None:
                rgba[u] = rg
            if record:
                trace[u]["coords"] = c3
                trace[u]["texel"] = raw

    out_rgba = {u: np.stack(v, axis=1) for u, v in rgba.items()}
    out_shader = {u: np.stack(v, axis=1) for u, v in shader.items()}
    for u, sh in partial.items():
        z = np.zeros(n, np.float32)
        out_shader.setdefault(u, np.stack(sh + [z] * (4 - len(sh)), axis=1))
    return {"rgba": out_rgba, "shader": out_shader, "keep": keep, "depth": new_depth,
            "trace": trace if record else None}
