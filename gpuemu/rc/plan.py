"""What a register-combiner configuration needs: a backward liveness pass.

The compiled kernels (and the interpreter when it is not recording) compute only the products
and outputs whose values can reach the final combiner, and load only the register channels
that are read before they are written.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import ir

__all__ = ["Plan", "make_plan", "input_channels", "REGISTER_INPUTS"]

#: The registers a caller supplies per fragment (colours, texture results, fog), in the order
#: the kernels take them.
REGISTER_INPUTS = ("col0", "col1", "tex0", "tex1", "tex2", "tex3", "fog")


def input_channels(inp: ir.Input, portion_alpha: bool) -> tuple:
    """Channels (0..3) of ``inp.register`` that one variable reads."""
    if inp.usage == "alpha":
        return (3,)
    if inp.usage == "blue":
        return (2,)
    return (0, 1, 2)


def _channels(alpha: bool) -> tuple:
    return (3,) if alpha else (0, 1, 2)


@dataclass(frozen=True)
class Plan:
    """``stages[s]`` is ``((ab, cd, sum) live flags of the rgb portion, same for alpha)``;
    ``loads`` is the frozenset of (register, channel) read from the initial register set;
    ``final_product``/``color_sum`` say whether the final combiner reads them."""

    stages: tuple
    loads: frozenset
    final_product: bool
    color_sum: bool


def _reads(inp: ir.Input, alpha: bool) -> set:
    if inp.register == "zero":
        return set()
    return {(inp.register, c) for c in input_channels(inp, alpha)}


def make_plan(prog: ir.Program) -> Plan:
    """Liveness of every stage output of ``prog`` (see module docstring)."""
    f = prog.final
    live = set()
    fp = cs = False
    for name in "abcdg":
        inp = getattr(f, name)
        if inp.register == "final_product":
            fp = True
        elif inp.register == "color_sum":
            cs = True
        else:
            live |= _reads(inp, False)
    if fp:
        live |= _reads(f.e, False) | _reads(f.f, False)
    if cs:
        live |= {("spare0", c) for c in range(3)} | {("col1", c) for c in range(3)}
    stage_plans = []
    for stage in reversed(prog.stages):
        kill, gen, flags = set(), set(), []
        for p, alpha in ((stage.rgb, False), (stage.alpha, True)):
            chans = _channels(alpha)
            outs = []
            for out in p.outputs:
                if out == "discard":
                    outs.append(False)
                    continue
                written = {(out, c) for c in chans}
                outs.append(bool(written & live))
                kill |= written
            ab_live, cd_live, sum_live = outs
            need_ab = ab_live or sum_live
            need_cd = cd_live or sum_live
            if need_ab:
                gen |= _reads(p.a, alpha) | _reads(p.b, alpha)
            if need_cd:
                gen |= _reads(p.c, alpha) | _reads(p.d, alpha)
            if sum_live and p.mux:
                gen.add(("spare0", 3))
            flags.append((ab_live, cd_live, sum_live))
        live = (live - kill) | gen
        stage_plans.append(tuple(flags))
    return Plan(tuple(reversed(stage_plans)), frozenset(live), fp, cs)
