"""Vectorised NumPy executor of a register-combiner configuration.

Registers are channel-major ``(4, n)`` float32 arrays (STYLE.md). Each stage computes all its
outputs from the stage's input register set and writes them at once (FAITHFULNESS 56).
"""
from __future__ import annotations

import numpy as np

from . import ir, ops
from .plan import Plan

__all__ = ["run_interpreter"]


def _select(regs: dict, inp: ir.Input, width: int) -> np.ndarray:
    """select(register, usage) as a (width, n) array (width 3 for rgb, 1 for alpha)."""
    r = regs[inp.register]
    if inp.usage == "rgb":
        v = r[0:3]
    elif inp.usage == "alpha":
        v = r[3:4]
    else:
        v = r[2:3]
    if v.shape[0] != width:
        v = np.broadcast_to(v, (width, v.shape[1]))
    return v


def _var(regs, inp, width):
    return ops.map_input(_select(regs, inp, width), inp.mapping)


def _product(a, b, dot):
    if dot:
        d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
        return np.broadcast_to(d, a.shape)
    return a * b


def run_interpreter(prog: ir.Program, regs: dict, stage_consts: np.ndarray,
                    final_consts: np.ndarray, hardware: bool, plan: Plan | None = None,
                    trace: list | None = None) -> np.ndarray:
    """Run all stages and the final combiner.

    Parameters
    ----------
    prog : ir.Program
    regs : dict str -> float32 (4, n)
        Every slot of :data:`ir.REGISTER_SLOTS` except the constants, already clamped to
        [-1, 1] (and quantized in hardware precision).
    stage_consts : float32 (num_stages, 2, 4)
        CONSTANT_COLOR0/1 as each general stage reads them.
    final_consts : float32 (2, 4)
        The global constants (the final combiner always reads these, FAITHFULNESS 60).
    hardware : bool
        Quantize every register write with :func:`ops.quantize9`.
    plan : Plan or None
        Liveness; None computes every output (used when recording).
    trace : list or None
        If given, receives one dict per stage (the register set after it) and one for the
        final combiner's variables.

    Returns
    -------
    float32 (4, n)
        The final combiner's RGBA.
    """
    n = next(iter(regs.values())).shape[1]
    q = ops.quantize9 if hardware else (lambda x: x)
    regs = dict(regs)
    for s, stage in enumerate(prog.stages):
        regs["const0"] = np.broadcast_to(stage_consts[s, 0][:, None], (4, n))
        regs["const1"] = np.broadcast_to(stage_consts[s, 1][:, None], (4, n))
        writes = []
        flags = plan.stages[s] if plan is not None else ((True,) * 3, (True,) * 3)
        for p, alpha, live in ((stage.rgb, False, flags[0]), (stage.alpha, True, flags[1])):
            width = 1 if alpha else 3
            rows = slice(3, 4) if alpha else slice(0, 3)
            ab_live, cd_live, sum_live = (
                live[k] and out != "discard" for k, out in enumerate(p.outputs))
            ab = cd = None
            if ab_live or sum_live:
                ab = _product(_var(regs, p.a, width), _var(regs, p.b, width), p.ab_dot)
            if cd_live or sum_live:
                cd = _product(_var(regs, p.c, width), _var(regs, p.d, width), p.cd_dot)
            bias, scale = np.float32(p.bias), np.float32(p.scale)
            if ab_live:
                writes.append((p.ab_output, rows, q(ops.output_clamp(ab, bias, scale))))
            if cd_live:
                writes.append((p.cd_output, rows, q(ops.output_clamp(cd, bias, scale))))
            if sum_live:
                x = ops.mux_select(regs["spare0"][3], ab, cd) if p.mux else ab + cd
                writes.append((p.sum_output, rows, q(ops.output_clamp(x, bias, scale))))
        for out, rows, value in writes:
            r = regs[out].copy()
            r[rows] = value
            regs[out] = r
        if trace is not None:
            trace.append({"stage": s, "registers": {k: v.T.copy() for k, v in regs.items()
                                                    if k != "zero"}})
    f = prog.final
    regs["const0"] = np.broadcast_to(final_consts[0][:, None], (4, n))
    regs["const1"] = np.broadcast_to(final_consts[1][:, None], (4, n))
    zeros = np.zeros((1, n), np.float32)
    if plan is None or plan.final_product:
        ef = _var(regs, f.e, 3) * _var(regs, f.f, 3)
        regs["final_product"] = np.concatenate([q(ef), zeros])
    if plan is None or plan.color_sum:
        cs = ops.color_sum(regs["spare0"][0:3], regs["col1"][0:3], f.color_sum_clamp)
        regs["color_sum"] = np.concatenate([q(cs), zeros])
    a, b, c, d = (_var(regs, getattr(f, k), 3) for k in "abcd")
    g = _var(regs, f.g, 1)
    rgb = ops.final_rgb(a, b, c, d)
    out = q(np.concatenate([rgb, g]).astype(np.float32))
    if trace is not None:
        fin = {k: getattr(f, k) for k in "abcdefg"}
        values = {k: np.ascontiguousarray(_var(regs, v, 1 if k == "g" else 3).T)
                  for k, v in fin.items()}
        if "final_product" in regs:
            values["final_product"] = regs["final_product"].T.copy()
        if "color_sum" in regs:
            values["color_sum"] = regs["color_sum"].T.copy()
        values["out"] = out.T.copy()
        trace.append({"stage": "final", "variables": values})
    return out
