"""Specialised Numba kernels generated from NV_vertex_program IR (the ``"numba"`` engine).

SwiftShader style: the program and the configuration that changes the code (consumed outputs,
rounding mode, parallel loop) are turned into straight-line Python source once, ``exec``-ed,
``numba.njit``-ed with ``fastmath=False`` and cached in memory under that key. Constants,
attributes and parameters are passed as arrays at run time.

The generated code has one loop over lanes and, inside it, one float32 local per register
component that is read (``R3_x``, ``v0_w``, ``o7_y``); there is no per-lane opcode dispatch.
Swizzles become local renames, negations appear only where a source is negated, write masks
only compute the components written, and instructions whose results reach no consumed output
(:func:`gpuemu.vp.interpreter.liveness`) are not generated at all. Each result component is
its :data:`gpuemu.vp.semantics.TABLE` term printed as nested calls of the element functions
(``fadd_n(fmul_n(s0x, s1x), s2x)``), the same functions the NumPy interpreter evaluates on
arrays, so the two engines give bit-identical results.

The lane loop vectorises (LLVM, AVX2: eight lanes per instruction):

* the element functions are branch-free (selects), and so is the generated code: a relative
  read ``c[A0.x + k]`` loads from a clamped index and selects 0 for an out-of-range one;
* attributes and results are ``(N, 4)`` float32 arrays passed as one-dimensional arrays of
  4-float records (:data:`RECORD`, a view: no copy), so a lane's components lie at a constant
  16-byte stride that LLVM de-interleaves; the lane index is unsigned (``n`` is passed as
  uint64), so Numba emits no negative-index wraparound that would hide the stride;
* the kernel is compiled with :class:`gpuemu._elementwise.NoAliasPipeline` (its arrays never
  overlap: results are fresh, attributes and parameters are only read), without which LLVM
  cannot reorder the parameter reads of relative addressing around the result stores;
* attributes are flushed (denormal -> signed zero) as the kernel loads them, so the caller's
  float32 arrays are used as they are, without a flushed copy.
"""
from __future__ import annotations

import numba
import numpy as np

from .._elementwise import NoAliasPipeline
from ..runtime import KernelCache, jit_generated, run_lanes
from . import ir, semantics
from .interpreter import liveness, source_components

__all__ = ["CompiledKernel", "compile_program", "generate_source", "cache_info", "clear_cache",
           "RECORD", "records"]

_XYZW = "xyzw"
_CACHE = KernelCache()

#: One vertex's four float32 components: the element type of attribute and result arrays in
#: the kernel (an (N, 4) float32 C-contiguous array viewed as (N,) records).
RECORD = np.dtype([("x", np.float32), ("y", np.float32), ("z", np.float32), ("w", np.float32)])

_NAMESPACE = {"np": np, "numba": numba, "prange": numba.prange, "ZERO": semantics.ZERO,
              "ONE": semantics.ONE, **semantics.ELEMENTS}


def records(a: np.ndarray) -> np.ndarray:
    """``(N, 4)`` float32 values as ``(N,)`` :data:`RECORD` (a view when ``a`` is float32 and
    C-contiguous, else a converted copy)."""
    a = np.ascontiguousarray(a, dtype=np.float32)
    return a.view(RECORD).reshape(a.shape[0])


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
        attribs : dict int -> numpy.ndarray (n, 4)
            Float32 C-contiguous arrays are read in place (anything else is converted);
            denormals need not be flushed (the kernel flushes what it loads).
        params : numpy.ndarray (96, 4) float32, flushed
            Written in place by a VSP kernel; must not share memory with an attribute array.

        Returns
        -------
        dict int -> numpy.ndarray (n, 4) float32 for :attr:`outputs` (fresh arrays).
        """
        default = None
        args = []
        for i in self.attribs:
            a = attribs.get(i)
            if a is None:
                if default is None:
                    default = np.empty((n, 4), np.float32)
                    default[:] = (0.0, 0.0, 0.0, 1.0)
                a = default
            args.append(records(a))
        outs = [np.empty((n, 4), np.float32) for _ in self.outputs]
        rec = [o.view(RECORD).reshape(n) for o in outs]
        if self.state_program or n == 0:
            self.func(np.uint64(n), params, *args, *rec)   # a VSP writes params: one call, in order
        else:
            # vertices are independent (params only read): threads on contiguous chunks
            run_lanes(lambda a, b: self.func(np.uint64(b - a), params, *[x[a:b] for x in args],
                                             *[o[a:b] for o in rec]), n)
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


def _printer(rounding: str):
    """``expr(term, names)``: a :data:`~.semantics.TABLE` term as nested calls."""
    arith = semantics.ARITHMETIC[rounding]

    def expr(term, names: dict) -> str:
        if isinstance(term, semantics.Src):
            return names[term.k][term.comp]
        if isinstance(term, semantics.Const):
            return term.name
        fn = arith[term.fn] if isinstance(term.fn, str) else term.fn
        call = f"{fn.__name__}({', '.join(expr(a, names) for a in term.args)})"
        return call if term.out is None else f"{call}[{term.out}]"
    return expr


def _results(op: str, want, names: dict, expr, body: list, tag: str) -> dict:
    """Result expressions ``{c: str}``; a call shared by several components (DP4's sum) or
    returning a tuple (EXP, LOG) is computed once into ``h<tag>_<j>`` (a name per
    instruction: Numba gives a name one type)."""
    terms = semantics.terms_for(op, want)
    uses: dict = {}
    for t in terms.values():
        if isinstance(t, semantics.Call):
            uses[t.base] = uses.get(t.base, 0) + 1
    hoisted: dict = {}
    res = {}
    for c, t in terms.items():
        if isinstance(t, semantics.Call) and (uses[t.base] > 1 or t.out is not None):
            name = hoisted.get(t.base)
            if name is None:
                name = hoisted[t.base] = f"h{tag}_{len(hoisted)}"
                body.append(f"{name} = {expr(t.base, names)}")
            res[c] = name if t.out is None else f"{name}[{t.out}]"
        else:
            res[c] = expr(t, names)
    return res


def generate_source(program: ir.Program, consumed_outputs=(), rounding: str = "nearest",
                    parallel: bool = False, eliminate: bool = True) -> tuple:
    """Straight-line kernel source for ``program``.

    The kernel is ``vp_kernel(n, P, v<i>..., o<j>...)``: ``n`` (uint64) lanes, ``P`` the
    (96, 4) float32 parameters, then one (n,) :data:`RECORD` array per attribute read (in
    ``attribs`` order) and per result written (``outputs`` order).

    Returns
    -------
    (source, attribs, outputs) : (str, tuple of int, tuple of int)
    """
    semantics.check_rounding(rounding)
    state_program = program.is_state_program
    consumed = sorted(set(consumed_outputs))
    if eliminate:
        wants = liveness(program, consumed)
    else:
        wants = tuple(frozenset(_XYZW.index(ch) for ch in ins.dst.mask) for ins in program.instructions)
    expr = _printer(rounding)

    body = []
    read_attr = {}     # index -> set of components
    read_param = {}    # absolute c index -> set of components (VP only)
    read_temp = set()  # (index, comp) read
    written_out = set()
    uses_a0 = False

    for n_ins, (ins, want) in enumerate(zip(program.instructions, wants)):
        if not want:
            continue
        op = semantics.TABLE[ins.opcode]
        body.append(f"# {n_ins}: {ins.opcode} -> {ins.dst.file}[{ins.dst.index}].{ins.dst.mask}")
        s = []
        for k, src in enumerate(ins.srcs):
            logical = sorted(source_components(ins.opcode, k, want))
            names = {}
            negate = src.negate and op.negate
            if not logical:
                s.append(names)
                continue
            if src.file == "c" and src.relative:
                # branch-free: load from a clamped index, select 0 out of range (item 12)
                uses_a0 = True
                body.append(f"ia = A0 + ({src.index})")
                body.append(f"ok = (ia >= 0) & (ia < {ir.NUM_PARAMS})")
                body.append("ib = ia if ok else 0")
                # every load before the selects: with loads and selects interleaved LLVM's
                # cost model declines to vectorise the loop
                for comp in logical:
                    body.append(f"g{k}{_XYZW[comp]} = P[ib, {src.swizzle[comp]}]")
                for comp in logical:
                    nm = f"s{k}{_XYZW[comp]}"
                    g = f"g{k}{_XYZW[comp]}"
                    body.append(f"{nm} = -({g} if ok else ZERO)" if negate else
                                f"{nm} = {g} if ok else ZERO")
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

        # All sources are in s* locals: compute every result before the first store.
        res = _results(ins.opcode, want, s, expr, body, str(n_ins))
        d = ins.dst
        if op.destination == "address":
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
            lines.append(ind + f"v{i}_{_XYZW[ch]} = flush(v{i}[i].{_XYZW[ch]})")
    for line in body:
        lines.append(ind + line)
    for j in outputs:
        for ch in range(4):
            lines.append(ind + f"o{j}[i].{_XYZW[ch]} = o{j}_{_XYZW[ch]}")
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
    consumed = tuple(sorted(set(consumed_outputs)))
    # By identity first: hashing the program (its every instruction) costs more than a
    # small draw, and a context runs the same program object draw after draw.
    fast = (id(program), consumed, rounding, bool(parallel))
    hit = _BY_ID.get(fast)
    if hit is not None and hit[0] is program:
        return hit[1]
    key = (program, consumed, rounding, bool(parallel))
    kernel = _CACHE.get(key, lambda: _build(program, consumed, rounding, parallel))
    if len(_BY_ID) > 256:
        _BY_ID.clear()
    _BY_ID[fast] = (program, kernel)
    return kernel


_BY_ID: dict = {}


def _build(program: ir.Program, consumed: tuple, rounding: str, parallel: bool) -> CompiledKernel:
    source, attribs, outputs = generate_source(program, consumed, rounding, parallel)
    func = jit_generated(source, "vp_kernel", _NAMESPACE, "vp", f"<vp kernel {program.source}>",
                         fastmath=False, error_model="numpy", parallel=bool(parallel),
                         nogil=True, pipeline_class=NoAliasPipeline)
    return CompiledKernel(source, attribs, outputs, func, program.is_state_program)


def cache_info() -> int:
    """Number of kernels held in the in-memory cache."""
    return len(_CACHE)


def clear_cache() -> None:
    """Forget every compiled kernel."""
    _CACHE.clear()
    _BY_ID.clear()
