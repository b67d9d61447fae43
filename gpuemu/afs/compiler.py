"""Numba kernels specialised by ATI fragment shader pass.

For each pass the generator emits straight-line per-fragment code for the ALU pairs that
:mod:`gpuemu.afs.plan` marks live: no opcode, argument or modifier dispatch remains per
fragment, and only the register channels that are read are loaded. What each operation,
argument modifier, destination step and routing swizzle computes is printed from the tables
of :mod:`gpuemu.afs.semantics` (:func:`gpuemu.lang.terms.render`): calls of the same element
functions the interpreter evaluates on arrays, which Numba compiles (``fastmath=False``) into
the kernel. Kernels are cached by source.
"""
from __future__ import annotations

import numpy as np

from ..runtime import jit_generated
from ..pipeline.lanes import LaneCode, indent
from ..lang.terms import Call, Src, render
from . import ir, semantics as sem

__all__ = ["generate_pass_source", "generate_program_source", "lane_code", "compile_pass",
           "compile_program", "run_pass_compiled", "cache_info"]

_CACHE: dict = {}
_CH = {"r": 0, "g": 1, "b": 2, "a": 3}
_X = Src(0, 0)
#: The globals of generated kernels: the element functions and constants of the tables.
NAMESPACE = {**sem.ELEMENTS, **sem.CONSTANTS}


class _Emitter:
    """Straight-line code for the live ALU pairs of a pass (shared by both kernel kinds): the
    terms of :mod:`gpuemu.afs.semantics` printed, every call bound to a temporary."""

    def __init__(self, hardware: bool, cnd0: str, load_reg, load_color, prefix: str = "",
                 pad: str = "        ", consts: str = "consts"):
        self.lines = []
        self.cur = {}
        self.n = 0
        self.name = sem.element_name(hardware, cnd0)
        self.load_reg = load_reg          # (index, ch) -> source expression
        self.load_color = load_color      # (kind, ch) -> source expression
        self.prefix = prefix              # of every temporary's name
        self.pad = pad                    # indentation of the emitted statements
        self.consts = consts              # name of the constants array

    def tmp(self, expr: str) -> str:
        self.n += 1
        name = f"{self.prefix}t{self.n}"
        self.lines.append(f"{self.pad}{name} = {expr}")
        return name

    def term(self, term, values, memo: dict | None = None) -> str:
        """``term`` printed, ``Src(k, c)`` standing for ``values[k][c]``."""
        return render(term, lambda s: values[s.k][s.comp], self.name, self.tmp, memo)

    def store(self, x: str) -> str:
        """A value stored at the precision (a loaded color)."""
        return self.term(Call("store", (_X,)), [[x]])

    def src(self, a: ir.Arg, ch: int) -> str:
        if a.kind == "r":
            key = ("r", a.index, ch)
            if key not in self.cur:
                self.cur[key] = self.tmp(self.load_reg(a.index, ch))
            return self.cur[key]
        if a.kind == "c":
            key = ("c", a.index, ch)
            if key not in self.cur:
                self.cur[key] = self.tmp(f"{self.consts}[{a.index}, {ch}]")
            return self.cur[key]
        if a.kind == "zero":
            return "F0"
        if a.kind == "one":
            return "F1"
        key = (a.kind, ch)
        if key not in self.cur:
            self.cur[key] = self.tmp(self.load_color(a.kind, ch))
        return self.cur[key]

    def arg(self, a: ir.Arg, ch: int, memo: dict) -> str:
        ch = _CH[a.rep] if a.rep is not None else ch
        key = (id(a), ch)
        if key not in memo:
            memo[key] = self.term(sem.argument_term(a, _X), [[self.src(a, ch)]])
        return memo[key]

    def finish(self, x: str, mod: str, sat: bool) -> str:
        return self.term(sem.destination_term(mod, sat), [[x]])

    def value(self, op: str, args: tuple, ch: int, memo: dict) -> str:
        """Channel ``ch`` of ``op``'s :data:`~gpuemu.afs.semantics.TABLE` row; ``memo`` is
        shared by the channels of one op (arguments and a dot product printed once)."""
        return render(sem.TABLE[op].results[ch], lambda s: self.arg(args[s.k], s.comp, memo),
                      self.name, self.tmp, memo.setdefault("terms", {}))

    def alu(self, p: ir.Pass, plan) -> dict:
        """Emit the live pairs; returns {(register, ch): name} of the values written."""
        written = {}
        for k, pair in enumerate(p.pairs):
            cc, cl, al = plan.pairs[k]
            c, a = pair.color, pair.alpha
            writes = []
            dot_value = None
            self.lines.append(f"{self.pad}# pair {k}")
            if c is not None and cc:
                memo = {}
                if sem.TABLE[c.op].dot:
                    dot_value = self.value(c.op, c.args, 0, memo)
                if cl:
                    for m in c.mask:
                        ch = "rgb".index(m)
                        v = self.value(c.op, c.args, ch, memo)
                        writes.append(((c.dst, ch), self.finish(v, c.mod, c.sat)))
            if a is not None and al:
                v = dot_value if sem.TABLE[a.op].dot else self.value(a.op, a.args, 3, {})
                writes.append(((a.dst, 3), self.finish(v, a.mod, a.sat)))
            for (dst, ch), v in writes:     # pair parallelism: write after both ops read
                self.cur[("r", dst, ch)] = v
                written[(dst, ch)] = v
        return written


def generate_pass_source(p: ir.Pass, plan, hardware: bool, cnd0: str) -> str:
    """Source of ``kernel(regs, consts, colors)`` for one pass (regs updated in place)."""
    e = _Emitter(hardware, cnd0, lambda r, ch: f"regs[{r}, {ch}, i]",
                 lambda kind, ch: f"colors[{0 if kind == 'color0' else 1}, {ch}, i]")
    written = e.alu(p, plan)
    for (dst, ch), v in sorted(written.items()):
        e.lines.append(f"        regs[{dst}, {ch}, i] = {v}")
    e.lines.append("        pass")      # the body may hold only comments (nothing live)
    head = ["def kernel(regs, consts, colors):", "    for i in range(regs.shape[2]):"]
    return "\n".join(head + e.lines) + "\n"


# texenv expansion of each base format's components to RGBA (index into the texel, or a
# constant), as gpuemu.texture.rgba.to_rgba(..., "texenv") does.
TEXENV_RGBA = {
    "ALPHA": ("F0", "F0", "F0", 0), "LUMINANCE": (0, 0, 0, "F1"),
    "LUMINANCE_ALPHA": (0, 0, 0, 1), "INTENSITY": (0, 0, 0, 0), "RGB": (0, 1, 2, "F1"),
    "RGBA": (0, 1, 2, 3), "HILO": ("F0",) * 4, "DSDT": ("F0",) * 4, "DSDT_MAG": ("F0",) * 4,
    "DSDT_MAG_INTENSITY": (3, 3, 3, 3),
}


def lane_code(prog: ir.Program, plans, hardware: bool, cnd0: str, units: dict,
              prefix: str = "", samplers: dict | None = None) -> LaneCode:
    """One fragment's whole program, routing and sampling included, as a
    :class:`~gpuemu.pipeline.lanes.LaneCode`.

    Locals (names start with ``prefix``): inputs ``tc{k}_{c}`` (float32, texture coordinate
    set k), ``primary_{c}``, ``secondary_{c}`` (the colors, unquantized); outputs ``out0`` ..
    ``out3`` (r0). Data arguments: ``consts`` (float32 (8, 4), quantized in hardware precision)
    and, per sampled unit u (``units``: unit -> base format), the four arrays of
    ``tex.packed()`` (``texels{u}``, ``levels{u}``, ``iparams{u}``, ``fparams{u}``) or, for a
    unit in ``samplers`` (unit -> :class:`gpuemu.texture.codegen.SamplerKey`), the printed
    lookup's ``s{u}_tx``, ``s{u}_lv``, ``s{u}_fp`` (the same bits as
    :func:`gpuemu.texture.kernels.sample`).
    """
    from ..texture import codegen as tcg

    P = prefix
    samplers = samplers or {}
    lane = LaneCode(key=("afs", prog, tuple(plans), hardware, cnd0,
                         tuple(sorted(units.items())), tuple(sorted(samplers.items()))))

    def color(kind, ch):
        name = f"{P}{'primary' if kind == 'color0' else 'secondary'}_{ch}"
        lane.inputs[name] = name[len(P):]
        return e.store(name)

    e = _Emitter(hardware, cnd0, None, color, P, "", f"{P}consts")

    def coords(r: ir.Route, prev: dict) -> list:
        if r.src_kind == "t":
            v = []
            for c in range(4):
                name = f"{P}tc{r.src}_{c}"
                lane.inputs[name] = f"tc{r.src}[{c}]"
                v.append(e.tmp(name))
        else:
            v = [prev.get(("r", r.src, c), "F0") for c in range(4)]
        return [e.term(c, [v]) for c in sem.ROUTE_SWIZZLES[r.swizzle]]

    lane.args = [f"{P}consts"]
    for u in sorted(units):
        if u in samplers:
            continue
        lane.args += [f"{P}texels{u}", f"{P}levels{u}", f"{P}iparams{u}", f"{P}fparams{u}"]
    if any(u not in samplers for u in units):
        lane.setup.append(f"{P}buf = np.empty(4, np.float32)")
    for p, plan in zip(prog.passes, plans):
        prev = e.cur
        routed = {}
        for r, on in zip(p.routes, plan.routes):
            if not on:
                continue
            c3 = coords(r, prev)
            if r.op == "PassTexCoord":
                vals = c3 + ["F0"]
            elif r.dst in samplers:
                key = samplers[r.dst]
                outs = [e.tmp("F0") for _ in range(key.ncomp)]
                setup, look, args = tcg.lookup_lane(key, f"{P}s{r.dst}_", c3[0], c3[1], c3[2],
                                                    None, outs)
                if f"{P}s{r.dst}_tx" not in lane.args:
                    lane.setup += setup
                    lane.args += args
                e.lines += look
                vals = [src if isinstance(src, str) else outs[src]
                        for src in TEXENV_RGBA[units[r.dst]]]
            else:
                e.lines.append(f"sample({P}texels{r.dst}, {P}levels{r.dst}, {P}iparams{r.dst}, "
                               f"{P}fparams{r.dst}, {c3[0]}, {c3[1]}, {c3[2]}, NAN, {P}buf)")
                vals = []
                for src in TEXENV_RGBA[units[r.dst]]:
                    vals.append(src if isinstance(src, str) else e.tmp(f"{P}buf[{src}]"))
            for ch, v in enumerate(vals):
                routed[("r", r.dst, ch)] = e.term(sem.ROUTE_STORE, [[v]])
        # a new pass: every register is undefined (0) except what its routing wrote
        e.cur = {k: v for k, v in prev.items() if k[0] == "c" or k[0].startswith("color")}
        for reg in range(ir.NUM_REGISTERS):
            for ch in range(4):
                e.cur[("r", reg, ch)] = routed.get(("r", reg, ch), "F0")
        e.alu(p, plan)
    for ch in range(4):
        e.lines.append(f"{P}out{ch} = {e.cur[('r', 0, ch)]}")
        lane.outputs[f"{P}out{ch}"] = f"r0[{ch}]"
    lane.body = e.lines
    from ..texture import kernels
    lane.env = dict(NAMESPACE, sample=kernels.sample, np=np, NAN=np.float32(np.nan))
    if samplers:
        lane.env.update(tcg.ENV)
    return lane


def generate_program_source(prog: ir.Program, plans, hardware: bool, cnd0: str,
                            texcoord_sets: tuple, units: dict) -> str:
    """Source of one kernel for the whole program, routing and sampling included (a loop
    around :func:`lane_code`).

    ``kernel(tc0, .., primary, secondary, consts, <texels, levels, iparams, fparams per
    sampled unit>, out)``: ``tc<k>`` (N, 4) for each set in ``texcoord_sets``; ``units`` maps
    each sampled unit to its base format. Lookups call :func:`gpuemu.texture.kernels.sample`,
    the per-lane twin of the interpreter's ``Texture.sample``.
    """
    lane = lane_code(prog, plans, hardware, cnd0, units)
    loads = []
    for name in lane.inputs:
        base, c = name.rsplit("_", 1)
        loads.append(f"{name} = {base}[i, {c}]")
    stores = [f"out[i, {ch}] = out{ch}" for ch in range(4)]
    args = [f"tc{k}" for k in texcoord_sets] + ["primary", "secondary", "consts"]
    for u in sorted(units):
        args += [f"texels{u}", f"levels{u}", f"iparams{u}", f"fparams{u}"]
    head = [f"def kernel({', '.join(args + ['out'])}):"] + indent(lane.setup, 1) + \
        ["    for i in range(out.shape[0]):"]
    return "\n".join(head + indent(loads + lane.body + stores, 2)) + "\n"


def compile_program(prog: ir.Program, plans, hardware: bool, cnd0: str, texcoord_sets: tuple,
                    units: dict):
    """The cached whole-program kernel (see :func:`generate_program_source`)."""
    src = generate_program_source(prog, plans, hardware, cnd0, texcoord_sets, units)
    fn = _CACHE.get(src)
    if fn is None:
        ns = lane_code(prog, plans, hardware, cnd0, units).env
        # error_model="numpy": a division by a zero coordinate gives Inf/NaN as in NumPy
        fn = jit_generated(src, "kernel", ns, "afs", "<afs program kernel>", fastmath=False,
                           error_model="numpy")
        _CACHE[src] = fn
    return fn


def compile_pass(p: ir.Pass, plan, hardware: bool, cnd0: str):
    """The cached compiled kernel for one pass."""
    src = generate_pass_source(p, plan, hardware, cnd0)
    fn = _CACHE.get(src)
    if fn is None:
        fn = jit_generated(src, "kernel", dict(NAMESPACE), "afs", "<afs kernel>", fastmath=False)
        _CACHE[src] = fn
    return fn


def run_pass_compiled(p: ir.Pass, plan, regs: np.ndarray, consts: np.ndarray,
                      colors: np.ndarray, hardware: bool, cnd0: str) -> np.ndarray:
    """Same contract as :func:`gpuemu.afs.interpreter.run_pass_interpreter`."""
    # program.run hands each pass a fresh register array, so the kernel may update it in place
    out = np.ascontiguousarray(regs, np.float32)
    fn = compile_pass(p, plan, hardware, cnd0)
    fn(out, np.ascontiguousarray(consts, np.float32), np.ascontiguousarray(colors, np.float32))
    return out


def cache_info() -> int:
    return len(_CACHE)
