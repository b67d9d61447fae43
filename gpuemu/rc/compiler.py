"""Numba kernels specialised by register-combiner configuration.

The generator walks the stages once at generation time and emits straight-line per-fragment
code: no mapping, usage or opcode dispatch remains per fragment, products and outputs that
cannot reach the final combiner (:mod:`gpuemu.rc.plan`) are not emitted, and only the
register channels that are read are loaded. What each input mapping, portion function,
output and final-combiner part computes is printed from the tables of
:mod:`gpuemu.rc.semantics` (:func:`gpuemu.lang.terms.render`): calls of the element functions
the interpreter evaluates on arrays, compiled by Numba (``fastmath=False``) into the kernel,
so it performs exactly the interpreter's float32 operations. Kernels are cached in memory by
their source.
"""
from __future__ import annotations

import numpy as np

from ..runtime import jit_generated, run_lanes
from ..pipeline.lanes import LaneCode, indent
from ..lang.terms import render
from . import ir, semantics as sem
from .plan import REGISTER_INPUTS, input_channels, make_plan

__all__ = ["generate_source", "lane_code", "compile_kernel", "run_compiled", "cache_info"]

_SLOT = {name: i for i, name in enumerate(ir.REGISTER_SLOTS)}
_CACHE: dict = {}
#: The globals of generated kernels: the element functions and constants of the tables.
NAMESPACE = {**sem.ELEMENTS, "np": np, "F0": sem.F0, "F1": sem.F1}


class _Gen:
    def __init__(self, hardware: bool, prefix: str = ""):
        self.lines = []
        self.n = 0
        self.consts = {}
        self.name = sem.element_name(hardware)
        self.prefix = prefix

    def tmp(self, expr: str) -> str:
        self.n += 1
        name = f"{self.prefix}t{self.n}"
        self.lines.append(f"{name} = {expr}")
        return name

    def f32(self, value: float) -> str:
        key = float(value)
        if key not in self.consts:
            self.consts[key] = f"{self.prefix}K{len(self.consts)}"
        return self.consts[key]

    def term(self, term, operands, memo: dict | None = None) -> str:
        """``term`` printed, ``Src(k, c)`` standing for ``operands[k][c]``."""
        return render(term, lambda s: operands[s.k][s.comp], self.name, self.tmp, memo)

    def part(self, terms: tuple, operands: list, chans: tuple) -> dict:
        """The channels ``chans`` of a table row (one memo: a dot product printed once)."""
        memo: dict = {}
        return {c: self.term(terms[c], operands, memo) for c in chans}


def lane_code(prog: ir.Program, hardware: bool, present: tuple = (),
              prefix: str = "") -> LaneCode:
    """One fragment's combiner code (:class:`~gpuemu.pipeline.lanes.LaneCode`).

    Locals (names start with ``prefix``): inputs ``{reg}_{ch}`` (float32, unclamped) for the
    channels read of each supplied register in ``present`` (:data:`plan.REGISTER_INPUTS`
    names; an absent one reads as 0, fog alpha as 1); outputs ``out0`` .. ``out3``. Data
    argument ``consts``: float32 (num_stages + 1, 2, 4), the last row the global constants for
    the final combiner. Register loads are clamped to [-1, 1] (and quantized in hardware
    precision) in the body.
    """
    P = prefix
    plan = make_plan(prog)
    g = _Gen(hardware, P)
    cur = {}
    lane = LaneCode(args=[f"{P}consts"])

    def load(reg: str, ch: int) -> str:
        key = ("in", reg, ch)
        if key not in cur:
            name = f"{P}{reg}_{ch}"
            lane.inputs[name] = f"{reg}[{ch}]"
            cur[key] = g.term(sem.LOAD, [[name]])
        return cur[key]

    for reg, ch in sorted(plan.loads, key=lambda rc: (_SLOT[rc[0]], rc[1])):
        if reg in ("const0", "const1"):
            continue
        if reg in present:
            cur[(reg, ch)] = load(reg, ch)
        elif reg == "spare0" and ch == 3 and "tex0" in present:
            cur[(reg, ch)] = load("tex0", 3)      # spare0.a starts as texture 0's alpha
        elif reg == "fog" and ch == 3:
            cur[(reg, ch)] = "F1"                 # fog off: fog alpha 1
        else:
            cur[(reg, ch)] = "F0"                 # undefined: 0

    def const_ch(stage_row: int, reg: str, ch: int) -> str:
        key = (f"{reg}@{stage_row}", ch)
        if key not in cur:
            cur[key] = g.tmp(f"{P}consts[{stage_row}, {int(reg[-1])}, {ch}]")
        return cur[key]

    def read(reg: str, ch: int, row: int) -> str:
        if reg == "zero":
            return "F0"
        if reg in ("const0", "const1"):
            return const_ch(row, reg, ch)
        return cur[(reg, ch)]

    def var(inp: ir.Input, chans: tuple, row: int) -> dict:
        """{channel: name} of a variable for the portion's channels ``chans``."""
        sel = input_channels(inp, chans == (3,))
        term = sem.variable_term(inp)
        if len(sel) == 1:
            v = g.term(term, [[read(inp.register, sel[0], row)]])
            return {c: v for c in chans}
        return {c: g.term(term, [[read(inp.register, c, row)]]) for c in chans}

    def product(dot: bool, x: dict, y: dict, chans: tuple) -> dict:
        return g.part(sem.PORTION["dot" if dot else "product"], [x, y], chans)

    for s, stage in enumerate(prog.stages):
        g.lines.append(f"# general combiner stage {s}")
        writes = []
        for p, alpha, live in ((stage.rgb, False, plan.stages[s][0]),
                               (stage.alpha, True, plan.stages[s][1])):
            chans = (3,) if alpha else (0, 1, 2)
            ab_live, cd_live, sum_live = live
            ab = cd = None
            if ab_live or sum_live:
                ab = product(p.ab_dot, var(p.a, chans, s), var(p.b, chans, s), chans)
            if cd_live or sum_live:
                cd = product(p.cd_dot, var(p.c, chans, s), var(p.d, chans, s), chans)
            scale_bias = [[g.f32(p.bias)], [g.f32(p.scale)]]

            def emit(out, vals):
                for c in chans:
                    writes.append(((out, c), g.term(sem.OUTPUT, [[vals[c]]] + scale_bias)))

            if ab_live:
                emit(p.ab_output, ab)
            if cd_live:
                emit(p.cd_output, cd)
            if sum_live:
                spare0 = {3: read("spare0", 3, s)} if p.mux else {}
                emit(p.sum_output, g.part(sem.PORTION["mux" if p.mux else "sum"],
                                          [ab, cd, spare0], chans))
        for key, name in writes:       # all outputs of a stage are written at once
            cur[key] = name
    f = prog.final
    row = len(prog.stages)
    rgb = (0, 1, 2)
    g.lines.append("# final combiner")
    if plan.final_product:
        ef = g.part(sem.FINAL["final_product"], [var(f.e, rgb, row), var(f.f, rgb, row)], rgb)
        for c in rgb:
            cur[("final_product", c)] = ef[c]
        cur[("final_product", 3)] = "F0"
    if plan.color_sum:
        regs = [{c: cur[(reg, c)] for c in rgb} for reg in ("spare0", "col1")]
        cs = g.part(sem.FINAL["color_sum_clamped" if f.color_sum_clamp else "color_sum"],
                    regs, rgb)
        for c in rgb:
            cur[("color_sum", c)] = cs[c]
        cur[("color_sum", 3)] = "F0"
    v = {k: var(getattr(f, k), (3,) if k == "g" else rgb, row) for k in "abcdg"}
    color = g.part(sem.FINAL["rgb"], [v[k] for k in "abcd"], rgb)
    for ch in rgb:
        g.lines.append(f"{P}out{ch} = {color[ch]}")
    g.lines.append(f"{P}out3 = {g.term(sem.FINAL['alpha'][0], [v['g']])}")
    for ch in range(4):
        lane.outputs[f"{P}out{ch}"] = f"out[{ch}]"
    lane.body = g.lines
    lane.env = dict(NAMESPACE)
    lane.env.update({v: np.float32(k) for k, v in g.consts.items()})
    lane.key = ("rc", prog, hardware, tuple(present))
    return lane


def generate_source(prog: ir.Program, hardware: bool, present: tuple = ()) -> tuple:
    """Python source of the staged kernel for ``prog`` (a loop around :func:`lane_code`), and
    the float32 constants it names.

    The kernel is ``kernel(<one (N, 4) float32 array per register in present>, consts, out)``:
    ``present`` names the supplied registers in :data:`plan.REGISTER_INPUTS` order.
    """
    lane = lane_code(prog, hardware, present)
    loads = []
    for name in lane.inputs:
        reg, ch = name.rsplit("_", 1)
        loads.append(f"{name} = {reg}[i, {ch}]")
    stores = [f"out[i, {ch}] = out{ch}" for ch in range(4)]
    L = [f"def kernel({', '.join(list(present) + ['consts', 'out'])}):",
         "    for i in range(out.shape[0]):"]
    L += indent(loads + lane.body + stores, 2)
    src = "\n".join(L) + "\n"
    consts = {k: v for k, v in lane.env.items() if k.startswith("K") and k[1:].isdigit()}
    return src, consts


def compile_kernel(prog: ir.Program, hardware: bool, present: tuple = ()):
    """The cached ``numba.njit`` kernel for ``prog`` at the given precision and inputs."""
    src, consts = generate_source(prog, hardware, present)
    key = (src, tuple(sorted((k, float(v)) for k, v in consts.items())))
    fn = _CACHE.get(key)
    if fn is None:
        ns = dict(NAMESPACE)
        ns.update(consts)
        fn = jit_generated(src, "kernel", ns, "rc", "<rc kernel>", fastmath=False, nogil=True)
        _CACHE[key] = fn
    return fn


def run_compiled(prog: ir.Program, registers: dict, consts: np.ndarray,
                 hardware: bool) -> np.ndarray:
    """Run the kernel.

    Parameters
    ----------
    registers : dict str -> float32 (N, 4)
        The supplied registers (nvparse names), unclamped.
    consts : float32 (num_stages + 1, 2, 4)

    Returns
    -------
    float32 (N, 4)
    """
    # Only the supplied registers the configuration reads are passed (the kernel loads no
    # other): unread ones are neither copied nor part of the kernel's signature, so the
    # same configuration compiles once whatever else the caller supplies.
    read = _registers_read(prog)
    present = tuple(k for k in REGISTER_INPUTS if k in registers and k in read)
    arrays = [np.ascontiguousarray(registers[k], np.float32) for k in present]
    fn = compile_kernel(prog, hardware, present)
    n = np.asarray(next(iter(registers.values()))).shape[0]
    out = np.empty((n, 4), np.float32)
    consts = np.ascontiguousarray(consts)
    # fragments are independent: threads on contiguous chunks give the same bits
    run_lanes(lambda a, b: fn(*[x[a:b] for x in arrays], consts, out[a:b]), n)
    return out


def _registers_read(prog: ir.Program) -> frozenset:
    """Input register names whose values the kernel of ``prog`` loads."""
    key = ("read", prog)
    hit = _READ.get(key)
    if hit is None:
        loads = make_plan(prog).loads
        hit = {r for r, _ in loads}
        if ("spare0", 3) in loads:
            hit.add("tex0")       # spare0.a starts as texture 0's alpha
        hit = _READ[key] = frozenset(hit)
    return hit


_READ: dict = {}


def cache_info() -> int:
    """Number of kernels compiled so far (for tests of the cache)."""
    return len(_CACHE)
