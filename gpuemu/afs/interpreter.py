"""Vectorised NumPy executor of the ALU part of one ATI fragment shader pass.

Registers are channel-major float32 ``(6, 4, n)``. The color and alpha op of a pair read all
their sources before either writes (FAITHFULNESS 66).
"""
from __future__ import annotations

import numpy as np

from ..lang.terms import Src, evaluate
from . import ir, semantics as sem

__all__ = ["run_pass_interpreter", "fetch_arg"]

_CH = {"r": 0, "g": 1, "b": 2, "a": 3}
_X = Src(0, 0)


def fetch_arg(a: ir.Arg, regs, consts, colors, n: int, alpha: bool) -> list:
    """The four channels (float32 (n,) each) of an argument after replication and modifiers
    (:func:`gpuemu.afs.semantics.argument_term`).

    For an alpha op only element 3 is meaningful (rep None means A)."""
    if a.kind == "r":
        src = [regs[a.index, c] for c in range(4)]
    elif a.kind == "c":
        src = [np.broadcast_to(consts[a.index, c], (n,)) for c in range(4)]
    elif a.kind == "zero":
        src = [np.zeros(n, np.float32)] * 4
    elif a.kind == "one":
        src = [np.ones(n, np.float32)] * 4
    else:
        src = [colors[0 if a.kind == "color0" else 1, c] for c in range(4)]
    if a.rep is not None:
        src = [src[_CH[a.rep]]] * 4
    term = sem.argument_term(a, _X)
    return [evaluate(term, [[x]], sem.CONSTANTS) for x in src]


class _Ops:
    """The tables' terms evaluated on arrays for one precision and CND0 rule."""

    def __init__(self, hardware: bool, cnd0: str):
        self.resolve = sem.resolver(hardware, cnd0)

    def value(self, op: str, args: list, ch: int, memo: dict):
        """Channel ``ch`` of ALU opcode ``op`` (its :data:`~gpuemu.afs.semantics.TABLE` row);
        ``memo`` is shared by the channels of one op (a dot product is computed once)."""
        return evaluate(sem.TABLE[op].results[ch], args, sem.CONSTANTS, self.resolve, memo)

    def finish(self, x, mod: str, sat: bool):
        """What the destination receives (:func:`~gpuemu.afs.semantics.destination_term`)."""
        return evaluate(sem.destination_term(mod, sat), [[x]], sem.CONSTANTS, self.resolve)


def run_pass_interpreter(p: ir.Pass, plan, regs: np.ndarray, consts: np.ndarray,
                         colors: np.ndarray, hardware: bool, cnd0: str,
                         trace: list | None = None) -> np.ndarray:
    """Run the ALU pairs of one pass.

    Parameters
    ----------
    p : ir.Pass
    plan : PassPlan or None
        Liveness (None computes every op).
    regs : float32 (6, 4, n)
        Registers after the pass's routing instructions.
    consts : float32 (8, 4)
    colors : float32 (2, 4, n)
        Primary and secondary color.
    hardware : bool
    cnd0 : {"ge", "gt"}
    trace : list or None
        If given, receives ``{"pair": k, "registers": float32 (6, n, 4)}`` after each pair.

    Returns
    -------
    float32 (6, 4, n)
    """
    regs = regs.copy()
    n = regs.shape[2]
    e = _Ops(hardware, cnd0)
    for k, pair in enumerate(p.pairs):
        cc, cl, al = plan.pairs[k] if plan is not None else (True, True, True)
        c, a = pair.color, pair.alpha
        writes = []
        dot_value = None
        if c is not None and cc:
            args = [fetch_arg(x, regs, consts, colors, n, False) for x in c.args]
            memo = {}
            if sem.TABLE[c.op].dot:
                dot_value = e.value(c.op, args, 0, memo)
            if cl:
                for m in c.mask:
                    ch = "rgb".index(m)
                    writes.append((c.dst, ch, e.finish(e.value(c.op, args, ch, memo),
                                                       c.mod, c.sat)))
        if a is not None and al:
            if sem.TABLE[a.op].dot:
                v = dot_value      # the alpha op gets the color op's scalar (AFS Table 3.21)
            else:
                args = [fetch_arg(x, regs, consts, colors, n, True) for x in a.args]
                v = e.value(a.op, args, 3, {})
            writes.append((a.dst, 3, e.finish(v, a.mod, a.sat)))
        for dst, ch, v in writes:
            regs[dst, ch] = v
        if trace is not None:
            trace.append({"pair": k, "registers": regs.transpose(0, 2, 1).copy()})
    return regs
