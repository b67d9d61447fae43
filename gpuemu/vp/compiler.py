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

__all__ = ["CompiledKernel", "compile_program", "generate_source", "param_layout", "cache_info",
           "clear_cache", "RECORD", "records"]

_XYZW = "xyzw"
_CACHE = KernelCache()

#: One vertex's four float32 components: the element type of attribute and result arrays in
#: the kernel (an (N, 4) float32 C-contiguous array viewed as (N,) records).
RECORD = np.dtype([("x", np.float32), ("y", np.float32), ("z", np.float32), ("w", np.float32)])

_NAMESPACE = {"np": np, "numba": numba, "prange": numba.prange, "ZERO": semantics.ZERO,
              "ONE": semantics.ONE, **semantics.ELEMENTS, **semantics.KERNEL_ELEMENTS}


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
        ``func(n, P, Z, *attribs, *outputs)`` (see :func:`generate_source`).
    layout : (int, int)
        :func:`param_layout` of the program (VP1.x).
    """

    def __init__(self, source: str, attribs: tuple, outputs: tuple, func, state_program: bool,
                 layout: tuple = (0, ir.NUM_PARAMS)):
        self.source = source
        self.attribs = attribs
        self.outputs = outputs
        self.func = func
        self.state_program = state_program
        self.layout = layout

    def tables(self, params: np.ndarray) -> tuple:
        """``(P, Z)``: the kernel's parameter table (``params`` itself for VSP1.0 and for
        programs without relative reads, else the padded copy of :func:`param_layout`) and
        the zero-rule masks ``semantics.nonzero_mask(params)``."""
        z = semantics.nonzero_mask(params)
        offset, rows = self.layout
        if self.state_program or (offset == 0 and rows == ir.NUM_PARAMS):
            return params, z
        table = np.zeros((rows, 4), np.float32)
        table[offset:offset + ir.NUM_PARAMS] = params
        return table, z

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
        table, z = self.tables(params)
        if self.state_program or n == 0:
            self.func(np.uint64(n), table, z, *args, *rec)   # a VSP writes params: one call
        else:
            # vertices are independent (params only read): threads on contiguous chunks
            run_lanes(lambda a, b: self.func(np.uint64(b - a), table, z, *[x[a:b] for x in args],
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


# -- NaN bits: which values must be canonicalised where ---------------------------------------
#
# Every value the generated code holds has a *state* saying how its bits relate to the value
# the interpreter computes (which canonicalises every arithmetic NaN to +NaN):
#   "C"  the interpreter's bits, and a NaN is +NaN (constants, canonical results);
#   "E"  the interpreter's bits (an attribute or parameter may hold any NaN);
#   "L"  the interpreter's value is canonical; ours is the same number, or a NaN with any
#        bits (a raw arithmetic result): nan_canon() of it gives the interpreter's bits;
#   "NL" the negation of an "L" value (its exact form is -nan_canon(base)).
# Raw arithmetic (semantics.RAW) accepts any state and gives "L"; a selection (MIN, MAX, MOV,
# LIT's clamp) keeps "L" when all its operands are "L" or "C"; everything that reads NaN
# bits (SLT, SGE, ABS, an output store, a selection mixing "L" with "E") gets exact values.

class _Value:
    """A generated expression, its state and, for a program parameter (possibly negated),
    the parameter's local name (``alias``: its zero rule is known per draw)."""

    __slots__ = ("code", "state", "alias", "_exact")

    def __init__(self, code: str, state: str = "E", alias=None, exact: str | None = None):
        self.code = code
        self.state = state
        self.alias = alias
        self._exact = exact

    def exact(self) -> "_Value":
        """The same value with the interpreter's bits."""
        if self.state == "L":
            return _Value(f"nan_canon({self.code})", "C", self.alias)
        if self.state == "NL":
            return _Value(self._exact, "E", self.alias)
        return self


def _printer(rounding: str, lazy: bool, masks: set):
    """``expr(term, names) -> _Value``: a :data:`~.semantics.TABLE` term as nested calls.

    ``lazy``: arithmetic in its raw form (NaN bits unspecified) and canonicalisation only
    where NaN bits are read; a multiplication by a program parameter takes the parameter's
    zero rule as the mask ``M<name>`` (collected into ``masks``).
    """
    arith = semantics.ARITHMETIC[rounding]

    def call(fn, args) -> str:
        return f"{fn.__name__}({', '.join(a.code for a in args)})"

    def expr(term, names: dict) -> _Value:
        if isinstance(term, semantics.Src):
            return names[term.k][term.comp]
        if isinstance(term, semantics.Const):
            return _Value(term.name, "C")
        fn = arith[term.fn] if isinstance(term.fn, str) else term.fn
        args = [expr(a, names) for a in term.args]
        if fn in semantics.RAW:
            if not lazy:
                return _Value(call(fn, args), "C")
            masked = semantics.MASKED.get(fn)
            if masked is not None and len(args) == 2 and (args[0].alias is None) != (args[1].alias is None):
                a, b = args if args[1].alias is not None else args[::-1]
                masks.add(b.alias)
                return _Value(f"{masked.__name__}({a.code}, {b.code}, M{b.alias})", "L")
            return _Value(call(semantics.RAW[fn], args), "L")
        if fn is semantics.neg:
            (a,) = args
            if a.state == "L":
                return _Value(call(fn, [a]), "NL", a.alias, f"neg(nan_canon({a.code}))")
            if a.state == "NL":
                return _Value(call(fn, [a]), "L", a.alias)
            return _Value(call(fn, [a]), "E", a.alias)
        if fn in semantics.SELECTIONS:
            states = {a.state for a in args}
            if states <= {"C", "L"}:
                return _Value(call(fn, args), "L" if "L" in states else "C")
            if states <= {"C", "E"}:
                return _Value(call(fn, args), "E" if "E" in states else "C")
            args = [a.exact() for a in args]
            return _Value(call(fn, args), "E")
        if fn not in semantics.PAYLOAD_BLIND:
            args = [a.exact() for a in args]            # SLT, SGE, ABS read the NaN bits
        return _Value(call(fn, args), "C" if fn in semantics.CANONICAL_RESULTS else "E")
    return expr


def _results(op: str, want, names: dict, expr, body: list, tag: str) -> dict:
    """Result values ``{c: _Value}``; a call shared by several components (DP4's sum) or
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
            got = hoisted.get(t.base)
            if got is None:
                name = f"h{tag}_{len(hoisted)}"
                v = expr(t.base, names)
                if v.state == "NL":
                    v = v.exact()
                body.append(f"{name} = {v.code}")
                got = hoisted[t.base] = (name, v.state)
            name, state = got
            res[c] = _Value(name if t.out is None else f"{name}[{t.out}]", state)
        else:
            res[c] = expr(t, names)
    return res


def param_layout(program: ir.Program) -> tuple:
    """``(offset, rows)`` of the parameter table a VP kernel reads: c[k] is row ``k +
    offset`` of a ``(rows, 4)`` table that holds zeros around c[0..95], so that every relative
    read ``c[A0.x + k]`` (A0.x in [ARL_MIN, ARL_MAX]) lands in the table and reads 0 outside
    c[0..95] without a per-vertex range test (item 12). ``(0, 96)`` without relative reads."""
    ks = [src.index for ins in program.instructions for src in ins.srcs
          if src.file == "c" and src.relative]
    if not ks or program.is_state_program:
        return 0, ir.NUM_PARAMS
    offset = max(0, -(semantics.ARL_MIN + min(ks)))
    return offset, offset + max(ir.NUM_PARAMS, semantics.ARL_MAX + max(ks) + 1)


def generate_source(program: ir.Program, consumed_outputs=(), rounding: str = "nearest",
                    parallel: bool = False, eliminate: bool = True) -> tuple:
    """Straight-line kernel source for ``program``.

    The kernel is ``vp_kernel(n, P, Z, v<i>..., o<j>...)``: ``n`` (uint64) lanes, ``P`` the
    float32 parameters (a VP1.x kernel: the padded table of :func:`param_layout`; VSP1.0:
    the (96, 4) parameters, written in place), ``Z`` the int32 (96, 4)
    ``semantics.nonzero_mask`` of the parameters (unused by VSP1.0), then one (n,)
    :data:`RECORD` array per attribute read (in ``attribs`` order) and per result written
    (``outputs`` order).

    Returns
    -------
    (source, attribs, outputs) : (str, tuple of int, tuple of int)
    """
    semantics.check_rounding(rounding)
    state_program = program.is_state_program
    lazy = not state_program
    offset = param_layout(program)[0]
    consumed = sorted(set(consumed_outputs))
    if eliminate:
        wants = liveness(program, consumed)
    else:
        wants = tuple(frozenset(_XYZW.index(ch) for ch in ins.dst.mask) for ins in program.instructions)
    masks: set = set()
    expr = _printer(rounding, lazy, masks)

    body = []
    read_attr = {}     # index -> set of components
    read_param = {}    # absolute c index -> set of components (VP only)
    read_temp = set()  # (index, comp) read
    written_out = set()
    uses_a0 = False
    state: dict = {}   # register component local -> state ("E" for v and c, "C" initially)
    alias: dict = {}   # register component local -> the parameter local it holds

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
                uses_a0 = True
                if state_program:
                    # branch-free: load from a clamped index, select 0 out of range (item 12)
                    body.append(f"ia = A0 + ({src.index})")
                    body.append(f"ok = (ia >= 0) & (ia < {ir.NUM_PARAMS})")
                    body.append("ib = ia if ok else 0")
                else:
                    # the padded table holds zeros out of c[0..95]: no test (param_layout)
                    body.append(f"ib = A0 + ({src.index + offset})")
                # every load before the selects: with loads and selects interleaved LLVM's
                # cost model declines to vectorise the loop
                for comp in logical:
                    body.append(f"g{k}{_XYZW[comp]} = P[ib, {src.swizzle[comp]}]")
                for comp in logical:
                    nm = f"s{k}{_XYZW[comp]}"
                    g = f"g{k}{_XYZW[comp]}"
                    if state_program:
                        g = f"({g} if ok else ZERO)"
                    body.append(f"{nm} = -{g}" if negate else f"{nm} = {g}")
                    names[comp] = _Value(nm, "E")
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
                    st = state.get(base, "C" if src.file == "R" else "E")
                    al = base if src.file == "c" and not state_program else alias.get(base)
                    if negate:
                        names[comp] = (_Value(nm, "NL", al, f"(-nan_canon({base}))") if st == "L"
                                       else _Value(nm, "E", al))
                    else:
                        names[comp] = _Value(nm, st, al)
            s.append(names)

        # All sources are in s* locals: compute every result before the first store.
        res = _results(ins.opcode, want, s, expr, body, str(n_ins))
        d = ins.dst
        if op.destination == "address":
            body.append(f"A0 = {res[0].code}")
            continue
        terms = semantics.terms_for(ins.opcode, want)
        for c in sorted(res):
            v = res[c]
            if v.state == "NL" or (d.file == "c" and v.state == "L"):
                res[c] = v = v.exact()
            body.append(f"r{_XYZW[c]} = {v.code}")
        for c in sorted(res):
            if d.file == "R":
                local = f"R{d.index}_{_XYZW[c]}"
            elif d.file == "o":
                written_out.add(d.index)
                local = f"o{d.index}_{_XYZW[c]}"
            else:
                body.append(f"P[{d.index}, {c}] = r{_XYZW[c]}")
                continue
            body.append(f"{local} = r{_XYZW[c]}")
            state[local] = res[c].state
            if isinstance(terms[c], semantics.Src) and res[c].alias is not None:
                alias[local] = res[c].alias
            else:
                alias.pop(local, None)

    attribs = tuple(sorted(read_attr))
    outputs = tuple(j for j in consumed if j in written_out) if not state_program else ()
    lines = []
    args = ["n", "P", "Z"] + [f"v{i}" for i in attribs] + [f"o{j}" for j in outputs]
    lines.append(f"def vp_kernel({', '.join(args)}):")
    for idx in sorted(read_param):
        for ch in sorted(read_param[idx]):
            lines.append(f"    c{idx}_{_XYZW[ch]} = P[{idx + offset}, {ch}]")
    for name in sorted(masks):
        idx, ch = name[1:].split("_")
        # from memory: LLVM cannot see the mask is P's compare, so keeps it as one int32
        lines.append(f"    M{name} = Z[{idx}, {_XYZW.index(ch)}]")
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
            local = f"o{j}_{_XYZW[ch]}"
            value = f"nan_canon({local})" if state.get(local) == "L" else local
            lines.append(ind + f"o{j}[i].{_XYZW[ch]} = {value}")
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
    return CompiledKernel(source, attribs, outputs, func, program.is_state_program,
                          param_layout(program))


def cache_info() -> int:
    """Number of kernels held in the in-memory cache."""
    return len(_CACHE)


def clear_cache() -> None:
    """Forget every compiled kernel."""
    _CACHE.clear()
    _BY_ID.clear()
