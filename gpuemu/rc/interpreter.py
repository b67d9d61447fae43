"""Vectorised NumPy executor of a register-combiner configuration.

Registers are channel-major ``(4, n)`` float32 arrays (STYLE.md). Each stage computes all its
outputs from the stage's input register set and writes them at once (FAITHFULNESS 56).
"""
from __future__ import annotations

import numpy as np

from ..lang.terms import evaluate
from . import ir, semantics as sem
from .plan import Plan, input_channels

__all__ = ["run_interpreter"]

_C = sem.CONSTANTS


def _chans(alpha: bool) -> tuple:
    return (3,) if alpha else (0, 1, 2)


def _var(regs: dict, inp: ir.Input, chans: tuple) -> dict:
    """A variable, ``mapping(select(register, usage))``, as {channel: (n,) array} for the
    portion's channels (a single selected channel replicated)."""
    r = regs[inp.register]
    term = sem.variable_term(inp)
    sel = input_channels(inp, chans == (3,))
    if len(sel) == 1:
        v = evaluate(term, [[r[sel[0]]]], _C)
        return {c: v for c in chans}
    return {c: evaluate(term, [[r[c]]], _C) for c in chans}


def _part(terms: tuple, operands: list, chans: tuple, resolve) -> dict:
    """The channels ``chans`` of a table row (one memo: a dot product is computed once)."""
    memo: dict = {}
    return {c: evaluate(terms[c], operands, _C, resolve, memo) for c in chans}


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
        Quantize every register write (:func:`gpuemu.rc.semantics.quantize9`).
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
    resolve = sem.resolver(hardware)
    regs = dict(regs)
    for s, stage in enumerate(prog.stages):
        regs["const0"] = np.broadcast_to(stage_consts[s, 0][:, None], (4, n))
        regs["const1"] = np.broadcast_to(stage_consts[s, 1][:, None], (4, n))
        writes = []
        flags = plan.stages[s] if plan is not None else ((True,) * 3, (True,) * 3)
        for p, alpha, live in ((stage.rgb, False, flags[0]), (stage.alpha, True, flags[1])):
            chans = _chans(alpha)
            ab_live, cd_live, sum_live = (
                live[k] and out != "discard" for k, out in enumerate(p.outputs))
            ab = cd = None
            if ab_live or sum_live:
                ab = _part(sem.PORTION["dot" if p.ab_dot else "product"],
                           [_var(regs, p.a, chans), _var(regs, p.b, chans)], chans, resolve)
            if cd_live or sum_live:
                cd = _part(sem.PORTION["dot" if p.cd_dot else "product"],
                           [_var(regs, p.c, chans), _var(regs, p.d, chans)], chans, resolve)
            scale_bias = [[np.float32(p.bias)], [np.float32(p.scale)]]

            def output(x):
                return {c: evaluate(sem.OUTPUT, [[x[c]]] + scale_bias, _C, resolve)
                        for c in chans}

            if ab_live:
                writes.append((p.ab_output, output(ab)))
            if cd_live:
                writes.append((p.cd_output, output(cd)))
            if sum_live:
                x = _part(sem.PORTION["mux" if p.mux else "sum"], [ab, cd, regs["spare0"]],
                          chans, resolve)
                writes.append((p.sum_output, output(x)))
        for out, values in writes:
            r = regs[out].copy()
            for c, v in values.items():
                r[c] = v
            regs[out] = r
        if trace is not None:
            trace.append({"stage": s, "registers": {k: v.T.copy() for k, v in regs.items()
                                                    if k != "zero"}})
    f = prog.final
    regs["const0"] = np.broadcast_to(final_consts[0][:, None], (4, n))
    regs["const1"] = np.broadcast_to(final_consts[1][:, None], (4, n))
    zeros = np.zeros(n, np.float32)
    rgb = (0, 1, 2)
    if plan is None or plan.final_product:
        ef = _part(sem.FINAL["final_product"], [_var(regs, f.e, rgb), _var(regs, f.f, rgb)],
                   rgb, resolve)
        regs["final_product"] = np.stack([ef[c] for c in rgb] + [zeros])
    if plan is None or plan.color_sum:
        cs = _part(sem.FINAL["color_sum_clamped" if f.color_sum_clamp else "color_sum"],
                   [regs["spare0"], regs["col1"]], rgb, resolve)
        regs["color_sum"] = np.stack([cs[c] for c in rgb] + [zeros])
    v = {k: _var(regs, getattr(f, k), (3,) if k == "g" else rgb) for k in "abcdg"}
    color = _part(sem.FINAL["rgb"], [v[k] for k in "abcd"], rgb, resolve)
    alpha = evaluate(sem.FINAL["alpha"][0], [v["g"]], _C, resolve)
    out = np.stack([color[c] for c in rgb] + [alpha]).astype(np.float32)
    if trace is not None:
        values = {}
        for k in "abcdefg":
            var = v.get(k) or _var(regs, getattr(f, k), rgb)
            values[k] = np.ascontiguousarray(np.stack(list(var.values()), axis=1))
        if "final_product" in regs:
            values["final_product"] = regs["final_product"].T.copy()
        if "color_sum" in regs:
            values["color_sum"] = regs["color_sum"].T.copy()
        values["out"] = out.T.copy()
        trace.append({"stage": "final", "variables": values})
    return out
