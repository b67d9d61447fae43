"""Specialised Numba kernels generated from NV_vertex_program IR (the ``"numba"`` engine).

SwiftShader style: the program and the configuration that changes the code (consumed outputs,
rounding mode, parallel loop) are turned into straight-line Python source once, ``exec``-ed,
``numba.njit``-ed with ``fastmath=False`` and cached in memory under that key. Constants,
attributes and parameters are passed as arrays at run time.

The generated code has one loop over lanes and, inside it, one float32 local per register
component that is read (``R3_x``, ``v0_w``, ``o7_y``); there is no per-lane opcode dispatch.
Swizzles become local renames, negations appear only where a source is negated, write masks
only compute the components written, and instructions whose results reach no consumed output
(:func:`gpuemu.vp.interpreter.liveness`) are not generated at all. Every operation calls the
scalar functions of :mod:`gpuemu.vp.ops`, the same semantics the NumPy interpreter uses, so
the two engines give bit-identical results.
"""
from __future__ import annotations

import numba
import numpy as np

from .._kernel_cache import KernelCache, jit_generated, run_lanes
from . import ir, ops
from .interpreter import liveness, source_components

__all__ = ["CompiledKernel", "compile_program", "generate_source", "cache_info", "clear_cache"]

_XYZW = "xyzw"
_CACHE = KernelCache()

_NAMESPACE = {
    "np": np, "numba": numba, "prange": numba.prange,
    "ZERO": ops.ZERO, "ONE": ops.ONE,
    "fadd_n": ops.add_s, "fmul_n": ops.mul_s, "fadd_z": ops.add_rz_s, "fmul_z": ops.mul_rz_s,
    "rcp_s": ops.rcp_s, "rsq_s": ops.rsq_s, "rcc_s": ops.rcc_s, "min_s": ops.min_s,
    "max_s": ops.max_s, "slt_s": ops.slt_s, "sge_s": ops.sge_s, "abs_s": ops.abs_s,
    "arl_s": ops.arl_s, "exp_s": ops.exp_s, "log_s": ops.log_s, "lit_z_s": ops.lit_z_s,
}


class CompiledKernel:
    """A generated, jitted kernel and what it needs.

    Attributes
    ----------
    source : str
        The generated Python source.
    attribs : tuple of int
        Attribute registers the kernel reads, in argument order.
    outputs : tuple of int
        Output registers the kernel writes, in argument order (consumed and written).
    func : numba dispatcher
    """

    def __init__(self, source: str, attribs: tuple, outputs: tuple, func, state_program: bool):
        self.source = source
        self.attribs = attribs
        self.outputs = outputs
        self.func = func
        self.state_program = state_program

    def __call__(self, attribs: dict, params: np.ndarray, n: int) -> dict:
        """Run on ``n`` lanes.

        Parameters
        ----------
        attribs : dict int -> numpy.ndarray (n, 4) float32 (C-contiguous)
        params : numpy.ndarray (96, 4) float32 (written in place by a VSP kernel)

        Returns
        -------
        dict int -> numpy.ndarray (n, 4) float32 for :attr:`outputs`.
        """
        default = np.broadcast_to(np.array([0, 0, 0, 1], np.float32), (max(n, 1), 4))
        args = [np.ascontiguousarray(attribs[i]) if i in attribs else np.ascontiguousarray(default)
                for i in self.attribs]
        outs = [np.empty((n, 4), np.float32) for _ in self.outputs]
        if self.state_program or n == 0:
            self.func(n, params, *args, *outs)      # a VSP writes params: one call, in order
        else:
            # vertices are independent (params only read): threads on contiguous chunks
            run_lanes(lambda a, b: self.func(b - a, params, *[x[a:b] for x in args],
                                             *[o[a:b] for o in outs]), n)
        return dict(zip(self.outputs, outs))


def _src_expr_base(src: ir.SrcReg, comp: int, state_program: bool) -> str:
    c = src.swizzle[comp]
    if src.file == "R":
        return f"R{src.index}_{_XYZW[c]}"
    if src.file == "v":
        return f"v{src.index}_{_XYZW[c]}"
    if state_program:
        return f"P[{src.index}, {c}]"
    return f"c{src.index}_{_XYZW[c]}"


def generate_source(program: ir.Program, consumed_outputs=(), rounding: str = "nearest",
                    parallel: bool = False, eliminate: bool = True) -> tuple:
    """Straight-line kernel source for ``program``.

    Returns
    -------
    (source, attribs, outputs) : (str, tuple of int, tuple of int)
    """
    ops._check_rounding(rounding)
    state_program = program.is_state_program
    consumed = sorted(set(consumed_outputs))
    if eliminate:
        wants = liveness(program, consumed)
    else:
        wants = tuple(frozenset(_XYZW.index(ch) for ch in ins.dst.mask) for ins in program.instructions)
    fadd = "fadd_z" if rounding == "zero" else "fadd_n"
    fmul = "fmul_z" if rounding == "zero" else "fmul_n"

    body = []
    read_attr = {}     # index -> set of components
    read_param = {}    # absolute c index -> set of components (VP only)
    read_temp = set()  # (index, comp) read
    written_out = set()
    uses_a0 = False

    for n_ins, (ins, want) in enumerate(zip(program.instructions, wants)):
        if not want:
            continue
        body.append(f"# {n_ins}: {ins.opcode} -> {ins.dst.file}[{ins.dst.index}].{ins.dst.mask}")
        s = []
        for k, src in enumerate(ins.srcs):
            logical = sorted(source_components(ins.opcode, k, want))
            names = {}
            negate = src.negate and ins.opcode != "ABS"     # ABS's RTL applies no negation
            if not logical:
                s.append(names)
                continue
            if src.file == "c" and src.relative:
                uses_a0 = True
                body.append(f"ia = A0 + ({src.index})")
                body.append(f"if ia >= 0 and ia < {ir.NUM_PARAMS}:")
                for comp in logical:
                    body.append(f"    s{k}{_XYZW[comp]} = P[ia, {src.swizzle[comp]}]")
                body.append("else:")
                for comp in logical:
                    body.append(f"    s{k}{_XYZW[comp]} = ZERO")
                for comp in logical:
                    nm = f"s{k}{_XYZW[comp]}"
                    if negate:
                        body.append(f"{nm} = -{nm}")
                    names[comp] = nm
            else:
                for comp in logical:
                    base = _src_expr_base(src, comp, state_program)
                    ch = src.swizzle[comp]
                    if src.file == "v":
                        read_attr.setdefault(src.index, set()).add(ch)
                    elif src.file == "R":
                        read_temp.add((src.index, ch))
                    elif not state_program:
                        read_param.setdefault(src.index, set()).add(ch)
                    nm = f"s{k}{_XYZW[comp]}"
                    body.append(f"{nm} = -{base}" if negate else f"{nm} = {base}")
                    names[comp] = nm
            s.append(names)

        res = {}
        op = ins.opcode
        if op == "MOV":
            for c in want:
                res[c] = s[0][c]
        elif op in ("MUL", "ADD", "SUB", "MIN", "MAX", "SLT", "SGE"):
            for c in want:
                a, b = s[0][c], s[1][c]
                res[c] = {"MUL": f"{fmul}({a}, {b})", "ADD": f"{fadd}({a}, {b})",
                          "SUB": f"{fadd}({a}, -{b})", "MIN": f"min_s({a}, {b})",
                          "MAX": f"max_s({a}, {b})", "SLT": f"slt_s({a}, {b})",
                          "SGE": f"sge_s({a}, {b})"}[op]
        elif op == "MAD":
            for c in want:
                res[c] = f"{fadd}({fmul}({s[0][c]}, {s[1][c]}), {s[2][c]})"
        elif op == "ABS":
            for c in want:
                res[c] = f"abs_s({s[0][c]})"
        elif op in ("DP3", "DP4", "DPH"):
            t, u = s[0], s[1]
            e = f"{fadd}({fadd}({fmul}({t[0]}, {u[0]}), {fmul}({t[1]}, {u[1]})), {fmul}({t[2]}, {u[2]}))"
            if op == "DP4":
                e = f"{fadd}({e}, {fmul}({t[3]}, {u[3]}))"
            elif op == "DPH":
                e = f"{fadd}({e}, {u[3]})"
            body.append(f"d = {e}")
            for c in want:
                res[c] = "d"
        elif op == "DST":
            for c in want:
                res[c] = {0: "ONE", 1: f"{fmul}({s[0].get(1)}, {s[1].get(1)})",
                          2: s[0].get(2), 3: s[1].get(3)}[c]
        elif op == "LIT":
            for c in want:
                if c in (0, 3):
                    res[c] = "ONE"
                elif c == 1:
                    res[c] = f"(ZERO if {s[0][0]} < ZERO else {s[0][0]})"
                else:
                    res[c] = f"lit_z_s({s[0][0]}, {s[0][1]}, {s[0][3]})"
        elif op in ("RCP", "RSQ", "RCC"):
            body.append(f"d = {op.lower()}_s({s[0][0]})")
            for c in want:
                res[c] = "d"
        elif op in ("EXP", "LOG"):
            if want & {0, 1, 2}:
                body.append(f"q0, q1, q2 = {op.lower()}_s({s[0][0]})")
            for c in want:
                res[c] = "ONE" if c == 3 else f"q{c}"
        elif op == "ARL":
            res[0] = f"arl_s({s[0][0]})"
        else:  # pragma: no cover
            raise ValueError(f"unknown opcode {op}")

        # All sources are in s* locals: compute every result before the first store.
        d = ins.dst
        if d.file == "A":
            body.append(f"A0 = {res[0]}")
            continue
        for c in sorted(res):
            body.append(f"r{_XYZW[c]} = {res[c]}")
        for c in sorted(res):
            if d.file == "R":
                body.append(f"R{d.index}_{_XYZW[c]} = r{_XYZW[c]}")
            elif d.file == "o":
                written_out.add(d.index)
                body.append(f"o{d.index}_{_XYZW[c]} = r{_XYZW[c]}")
            else:
                body.append(f"P[{d.index}, {c}] = r{_XYZW[c]}")

    attribs = tuple(sorted(read_attr))
    outputs = tuple(j for j in consumed if j in written_out) if not state_program else ()
    lines = []
    args = ["n", "P"] + [f"v{i}" for i in attribs] + [f"o{j}" for j in outputs]
    lines.append(f"def vp_kernel({', '.join(args)}):")
    for idx in sorted(read_param):
        for ch in sorted(read_param[idx]):
            lines.append(f"    c{idx}_{_XYZW[ch]} = P[{idx}, {ch}]")
    loop = "prange" if parallel else "range"
    lines.append(f"    for i in {loop}(n):")
    ind = "        "
    lines.append(ind + "pass")
    if uses_a0:
        lines.append(ind + "A0 = 0")
    for idx, ch in sorted(read_temp):
        lines.append(ind + f"R{idx}_{_XYZW[ch]} = ZERO")
    for j in outputs:
        for ch in range(4):
            lines.append(ind + f"o{j}_{_XYZW[ch]} = {'ONE' if ch == 3 else 'ZERO'}")
    for i in attribs:
        for ch in sorted(read_attr[i]):
            lines.append(ind + f"v{i}_{_XYZW[ch]} = v{i}[i, {ch}]")
    for line in body:
        lines.append(ind + line)
    for j in outputs:
        for ch in range(4):
            lines.append(ind + f"o{j}[i, {ch}] = o{j}_{_XYZW[ch]}")
    lines.append("    return 0")
    return "\n".join(lines) + "\n", attribs, outputs


def compile_program(program: ir.Program, consumed_outputs=(), rounding: str = "nearest",
                    parallel: bool = False) -> CompiledKernel:
    """The cached kernel for (program, consumed outputs, rounding, parallel).

    Parameters
    ----------
    program : ir.Program
    consumed_outputs : iterable of int
        Output indices the caller reads (ignored for VSP1.0).
    rounding : {"nearest", "zero"}
    parallel : bool
        ``prange`` over lanes (``numba.njit(parallel=True)``); results are identical because
        lanes are independent.
    """
    key = (program, tuple(sorted(set(consumed_outputs))), rounding, bool(parallel))
    return _CACHE.get(key, lambda: _build(program, key[1], rounding, parallel))


def _build(program: ir.Program, consumed: tuple, rounding: str, parallel: bool) -> CompiledKernel:
    source, attribs, outputs = generate_source(program, consumed, rounding, parallel)
    func = jit_generated(source, "vp_kernel", _NAMESPACE, "vp", f"<vp kernel {program.source}>",
                         fastmath=False, error_model="numpy", parallel=bool(parallel),
                         nogil=True)
    return CompiledKernel(source, attribs, outputs, func, program.is_state_program)


def cache_info() -> int:
    """Number of kernels held in the in-memory cache."""
    return len(_CACHE)


def clear_cache() -> None:
    """Forget every compiled kernel."""
    _CACHE.clear()
