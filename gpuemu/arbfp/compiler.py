"""Specialised Numba kernels generated from ``!!ARBfp1.0`` IR (the ``"numba"`` engine).

SwiftShader style: the program is turned into straight-line Python source once, ``exec``-ed,
``numba.njit``-ed with ``fastmath=False`` and cached in memory by what the code depends on (the
instructions and the sizes of the attribute/parameter/temporary files). Attribute
values, parameters, textures and lambdas are data passed at run time, so all values of
``program.env``/``local``/state and all textures share one compilation.

Inside the lane loop each register component read is a float32 local (``t3_x``, ``a0_w``,
``p5_y``, ``o0_z``). Swizzles are renames, negations appear only where a source is negated,
write masks compute only the components written. Each result component is its
:data:`gpuemu.arbfp.semantics.TABLE` term printed as nested calls of the element functions
the interpreter evaluates on arrays, so both engines give bit-identical results. Texture
lookups call :func:`gpuemu.texture.kernels.sample` (or ``sample_inline``) on the unit's
packed texture.

One fragment's program as code: :func:`lane_source`
----------------------------------------------------

``lane_source(program, names=LaneNames(), inline_textures=False)`` returns a
:class:`LaneSource` for *one* fragment, for a kernel that inlines the program into its own
loop (a fused per-draw kernel); :func:`generate_source` builds the ``"numba"`` engine's kernel
from it (``setup`` before a ``for i in range(n):`` loop around ``lines``), so the two are
identical by construction. ``lines, namespace, data_args = lane_source(...)`` unpacks the
main parts.

* :class:`LaneNames` says where the lane's inputs come from and where its results go, as
  format strings: ``attrib`` (an expression for component ``{comp}`` of attribute register
  ``{index}``, an index into ``program.attribs``; default ``"A[{index}, i, {comp}]"``),
  ``param`` (parameter ``{index}`` of ``program.params``, component ``{comp}``: read once, in
  ``setup``; default ``"P[{index}, {comp}]"``), ``lod`` (lambda' of texture unit ``{unit}``:
  ``"lam{unit}[i]"``), ``texture`` (the five kernel arguments of unit ``{unit}``: texels,
  levels, integer and float parameters of its
  :class:`~gpuemu.texture.kernels.PackedTexture` and its :data:`FORMAT_CODES` code;
  ``"tx{unit}" "lv{unit}" "ip{unit}" "fq{unit}" "fm{unit}"``), ``max_bias`` (TXB's bias
  clamp, ``"maxb"``); ``color`` / ``depth`` (the locals that hold result.color / result.depth
  component ``{comp}`` after the lines: ``"o0_{comp}"``, ``"o1_{comp}"``) and ``keep`` (a
  local bool, False when KIL discarded the fragment: ``"kp"``); ``prefix`` is put before every
  other local the lines use (temporaries ``t<k>_<c>``, sources, results), so that they do not
  clash with the enclosing kernel's names; ``lane`` names the lane index the templates use
  (``"i"``).
* ``lines`` (tuple of str, without indentation) compute the lane: they set ``keep`` first,
  then every result component (result.color always; result.depth components only when the
  program writes result.depth).
* ``setup`` (tuple of str) must run once before the lane loop: parameter loads into
  ``<prefix>p<index>_<comp>`` locals and a 4-float scratch buffer ``<prefix>buf<unit>`` per
  texture unit sampled.
* ``namespace`` (dict): the globals the lines call (element functions, ``sample``,
  ``expand``, ``ZERO``, ``ONE``, ``np``); merge it into the kernel's globals.
* ``data_args`` (tuple of str): the names the lines and setup read that the enclosing
  function must bind (its parameters): the parameter array (``P``) when a parameter is read,
  the attribute and lambda arrays named by the templates, each sampled unit's texture
  arguments, and the bias clamp when TXB is used. ``units`` lists the texture units sampled
  (live texture instructions only).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numba
import numpy as np

from ..runtime import KernelCache, jit_generated
from ..texture import kernels as texkernels
from . import ir, semantics
from .interpreter import source_components

__all__ = ["CompiledKernel", "compile_program", "generate_source", "lane_source", "LaneNames",
           "LaneSource", "liveness", "cache_info", "clear_cache", "FORMAT_CODES", "EXPANSION",
           "expand_s"]

_XYZW = "xyzw"
_CACHE = KernelCache()

#: Base format -> code of the RGBA expansion (table 3.21, the texenv mapping); 0 = no texture.
FORMAT_CODES = {None: 0, "ALPHA": 1, "LUMINANCE": 2, "LUMINANCE_ALPHA": 3, "INTENSITY": 4,
                "RGB": 5, "RGBA": 6, "HILO": 7, "DSDT": 7, "DSDT_MAG": 7,
                "DSDT_MAG_INTENSITY": 8}

ZERO = semantics.ZERO
ONE = semantics.ONE


#: The same mapping as a table: code -> four entries, each a component index of the lookup or
#: the constant "ZERO" / "ONE" (the printed lookups of :func:`lane_source`'s ``lookups``, whose
#: code is known when the lane is generated; ``test_compiler.py`` checks it against
#: :func:`expand_s`).
EXPANSION = {0: ("ZERO", "ZERO", "ZERO", "ONE"), 1: ("ZERO", "ZERO", "ZERO", 0),
             2: (0, 0, 0, "ONE"), 3: (0, 0, 0, 1), 4: (0, 0, 0, 0), 5: (0, 1, 2, "ONE"),
             6: (0, 1, 2, 3), 7: ("ZERO", "ZERO", "ZERO", "ZERO"), 8: (3, 3, 3, 3)}


@numba.njit(fastmath=False, error_model="numpy", nogil=True)
def expand_s(fm, b0, b1, b2, b3):
    """RGBA of a lookup's components by :data:`FORMAT_CODES` (as ``to_rgba(.., "texenv")``)."""
    if fm == 0:
        return ZERO, ZERO, ZERO, ONE
    if fm == 1:
        return ZERO, ZERO, ZERO, b0
    if fm == 2:
        return b0, b0, b0, ONE
    if fm == 3:
        return b0, b0, b0, b1
    if fm == 4:
        return b0, b0, b0, b0
    if fm == 5:
        return b0, b1, b2, ONE
    if fm == 6:
        return b0, b1, b2, b3
    if fm == 7:
        return ZERO, ZERO, ZERO, ZERO
    return b3, b3, b3, b3


_NAMESPACE = {
    "np": np, "ZERO": ZERO, "ONE": ONE, "sample": texkernels.sample,
    "sample_inline": texkernels.sample_inline, "expand": expand_s, **semantics.ELEMENTS,
}


class CompiledKernel:
    """A generated, jitted kernel.

    Attributes
    ----------
    source : str
        The generated Python source.
    units : tuple of int
        Texture image units the kernel samples, in argument order.
    func : numba dispatcher
        ``func(n, P, A, maxb, [tex args per unit], OC, OD, K)``.
    """

    def __init__(self, source: str, units: tuple, func, writes_depth: bool = True):
        self.source = source
        self.units = units
        self.func = func
        self.writes_depth = bool(writes_depth)

    def __call__(self, attribs: np.ndarray, params: np.ndarray, n: int, textures: dict,
                 lods: dict, max_bias: float):
        """Run on n fragments.

        Parameters
        ----------
        attribs : float32 (NA, N, 4), C-contiguous
        params : float32 (P, 4)
        textures : dict unit -> (PackedTexture or None, format code)
        lods : dict unit -> float32 (N,)

        Returns
        -------
        (color, depth, keep) : float32 (N, 4), float32 (N, 4), bool (N,)
            ``depth`` has no rows when the program does not write result.depth.
        """
        args = [n, params, attribs, np.float32(max_bias)]
        dummy_t = np.zeros((1, 4), np.float32)
        dummy_l = np.zeros((1, 4), np.int64)
        dummy_i = np.zeros(16, np.int64)
        dummy_f = np.zeros(8, np.float32)
        zeros = None
        for u in self.units:
            packed, code = textures.get(u, (None, 0))
            if packed is None:
                args += [dummy_t, dummy_l, dummy_i, dummy_f, 0]
            else:
                args += [packed.texels, packed.levels, packed.iparams, packed.fparams, code]
            lam = lods.get(u)
            if lam is None:
                if zeros is None:
                    zeros = np.zeros(max(n, 1), np.float32)
                lam = zeros
            args.append(np.ascontiguousarray(lam, dtype=np.float32))
        oc = np.empty((n, 4), np.float32)      # the kernel stores every lane
        od = np.empty((n if self.writes_depth else 0, 4), np.float32)
        keep = np.ones(n, np.bool_)
        self.func(*args, oc, od, keep)
        return oc, od, keep


def liveness(program: ir.Program) -> tuple:
    """Per instruction, the components (0..3) of its destination that must be computed.

    A backward pass over the straight-line program: the result registers (``result.color``,
    ``result.depth``) are live at the end, a KIL is always performed (it reads all four
    components of its source), and a component written to a temporary is needed only where a
    later instruction reads it before it is written again. An empty set: the instruction is
    not generated (for TEX/TXP/TXB: no texture is sampled). ARB_fragment_program has no
    branches and reading a result register is an error, so this is exact.

    Returns
    -------
    tuple of frozenset of int, one per instruction (KIL: all four).
    """
    live = set()           # (temp index, component) read later
    out = []
    for ins in reversed(program.instructions):
        d = ins.dst
        if d is None:       # KIL
            want = frozenset(range(4))
        else:
            mask = frozenset(_XYZW.index(ch) for ch in d.mask)
            want = mask if d.file != "temp" else frozenset(
                c for c in mask if (d.index, c) in live)
            if d.file == "temp":
                live -= {(d.index, c) for c in mask}
        if want:
            for k, src in enumerate(ins.srcs):
                if src.file == "temp":
                    live |= {(src.index, src.swizzle[c])
                             for c in source_components(ins, k, want)}
        out.append(want)
    out.reverse()
    return tuple(out)


@dataclass(frozen=True)
class LaneNames:
    """Where one lane's inputs come from and where its results go (see the module docstring).

    Every field is a format string; the defaults are the ``"numba"`` engine's kernel.
    ``attrib`` may also be a function ``(index, comp) -> expression`` whose expressions name
    the enclosing kernel's own locals or constants (they are not data arguments).
    """

    attrib: object = "A[{index}, i, {comp}]"
    param: str = "P[{index}, {comp}]"
    lod: str = "lam{unit}[i]"
    texture: tuple = ("tx{unit}", "lv{unit}", "ip{unit}", "fq{unit}", "fm{unit}")
    max_bias: str = "maxb"
    color: str = "o0_{comp}"
    depth: str = "o1_{comp}"
    keep: str = "kp"
    prefix: str = ""
    lane: str = "i"


class LaneSource:
    """One fragment's program as source lines (:func:`lane_source`).

    Attributes
    ----------
    lines : tuple of str
    namespace : dict
    data_args : tuple of str
    setup : tuple of str
    units : tuple of int
    writes_depth : bool

    Iterating gives ``(lines, namespace, data_args)``.
    """

    def __init__(self, lines, namespace, data_args, setup, units, writes_depth):
        self.lines = tuple(lines)
        self.namespace = dict(namespace)
        self.data_args = tuple(data_args)
        self.setup = tuple(setup)
        self.units = tuple(units)
        self.writes_depth = bool(writes_depth)

    def __iter__(self):
        return iter((self.lines, self.namespace, self.data_args))


def _names_in(template: str, lane: str, **fields) -> set:
    """The identifiers an expression template refers to (what the caller binds), less the
    lane index."""
    text = template.format(**fields)
    return set(re.findall(r"[A-Za-z_]\w*", text)) - {lane}


def _expr(term, names: dict) -> str:
    if isinstance(term, semantics.Src):
        return names[term.k][term.comp]
    if isinstance(term, semantics.Const):
        return term.name
    return f"{term.fn.__name__}({', '.join(_expr(a, names) for a in term.args)})"


def lane_source(program: ir.Program, names: LaneNames = LaneNames(),
                inline_textures: bool = False, lookups: dict | None = None) -> LaneSource:
    """The code of one fragment of ``program`` (see the module docstring).

    Parameters
    ----------
    program : ir.Program
    names : LaneNames
    inline_textures : bool
        Call :func:`gpuemu.texture.kernels.sample_inline` (inlined at Numba IR level: faster
        lookups, seconds more compile time per texture instruction) instead of the shared
        compiled :func:`~gpuemu.texture.kernels.sample`.
    lookups : dict int -> (SamplerKey or None, int), optional
        Texture units whose sampler state is known when the lane is generated: their lookups
        are printed by :func:`gpuemu.texture.codegen.lookup_lane` (the same operations as
        ``sample``) and the :data:`FORMAT_CODES` code is expanded statically
        (:data:`EXPANSION`); ``(None, 0)`` is a unit without a usable texture ((0, 0, 0, 1),
        nothing sampled). Such a unit's data arguments are the sampler's
        ``<prefix>x<unit>_tx``, ``_lv``, ``_fp`` instead of the five of ``names.texture``.
        The other units call ``sample``.

    Returns
    -------
    LaneSource
    """
    from ..texture import codegen

    px = names.prefix
    body = []
    params_read = set()
    attribs_read = set()
    data = []
    lookups = dict(lookups or {})
    namespace = dict(_NAMESPACE)
    if any(k is not None for k, _ in lookups.values()):
        namespace.update(codegen.ENV)
    printed_setup = []
    printed = set()

    def need(name: str) -> None:
        # a template may name one of the lane's globals (ZERO, ...): not a data argument
        if name not in data and name not in namespace:
            data.append(name)

    def base(src: ir.SrcReg, comp: int) -> str:
        c = src.swizzle[comp]
        if src.file == "temp":
            return f"{px}t{src.index}_{_XYZW[c]}"
        if src.file == "param":
            params_read.add((src.index, c))
            return f"{px}p{src.index}_{_XYZW[c]}"
        attribs_read.add((src.index, c))
        return f"{px}a{src.index}_{_XYZW[c]}"

    wants = liveness(program)
    units = sorted({ins.unit for ins, w in zip(program.instructions, wants)
                    if ins.unit is not None and w})
    keep = names.keep
    for n_ins, (ins, want) in enumerate(zip(program.instructions, wants)):
        op = ins.opcode
        kind = semantics.TABLE[op].kind
        d = ins.dst
        if not want:
            continue        # its result reaches neither result.color, result.depth nor a KIL
        body.append(f"# {n_ins}: {op}{'_SAT' if ins.saturate else ''}")
        s = []
        for k, src in enumerate(ins.srcs):
            srcnames = {}
            for comp in sorted(source_components(ins, k, want)):
                nm = f"{px}s{k}{_XYZW[comp]}"
                b = base(src, comp)
                body.append(f"{nm} = -{b}" if src.negate else f"{nm} = {b}")
                srcnames[comp] = nm
            s.append(srcnames)
        if kind == "kill":
            a = s[0]
            body.append(f"if {a[0]} < ZERO or {a[1]} < ZERO or {a[2]} < ZERO or {a[3]} < ZERO:")
            body.append(f"    {keep} = False")
            continue
        if kind == "sample":
            u = ins.unit
            a = s[0]
            cs, ct, cr, lam = f"{px}cs", f"{px}ct", f"{px}cr", f"{px}lam"
            if op == "TXP":
                body.append(f"{cs} = {a[0]} / {a[3]}")
                body.append(f"{ct} = {a[1]} / {a[3]}")
                body.append(f"{cr} = {a[2]} / {a[3]}")
            else:
                body.append(f"{cs} = {a[0]}")
                body.append(f"{ct} = {a[1]}")
                body.append(f"{cr} = {a[2]}")
            lod = names.lod.format(unit=u)
            for nm in sorted(_names_in(names.lod, names.lane, unit=u)):
                need(nm)
            body.append(f"{lam} = {lod}")
            if op == "TXB":
                mb = names.max_bias
                need(mb)
                body.append(f"{px}bias = {a[3]}")
                body.append(f"if {px}bias < -{mb}:")
                body.append(f"    {px}bias = -{mb}")
                body.append(f"elif {px}bias > {mb}:")
                body.append(f"    {px}bias = {mb}")
                body.append(f"{lam} = {lam} + {px}bias")
            if u in lookups:
                skey, code = lookups[u]
                expansion = EXPANSION[code if skey is not None else 0]
                comps = [e for e in expansion if not isinstance(e, str)]
                if skey is not None and comps:
                    if max(comps) >= skey.ncomp:
                        raise ValueError(f"texture unit {u}: format code {code} reads "
                                         f"component {max(comps)} of a {skey.ncomp}-component "
                                         "texture")
                    P = f"{px}x{u}_"
                    outs = [f"{px}b{c}" for c in range(skey.ncomp)]
                    st_, lk, lk_args = codegen.lookup_lane(skey, P, cs, ct, cr, lam, outs)
                    if u not in printed:
                        printed.add(u)
                        printed_setup.extend(st_)
                        for nm in lk_args:
                            need(nm)
                    body.extend(lk)
                for c in range(4):
                    e = expansion[c]
                    body.append(f"{px}q{c} = {e if isinstance(e, str) else f'{px}b{e}'}")
            else:
                tx, lv, ip, fq, fm = (t.format(unit=u) for t in names.texture)
                for nm in (tx, lv, ip, fq, fm):
                    need(nm)
                buf = f"{px}buf{u}"
                fn = "sample_inline" if inline_textures else "sample"
                body.append(f"if {fm} != 0:")
                body.append(f"    {fn}({tx}, {lv}, {ip}, {fq}, {cs}, {ct}, {cr}, {lam}, {buf})")
                body.append(f"    {px}q0, {px}q1, {px}q2, {px}q3 = expand({fm}, {buf}[0], "
                            f"{buf}[1], {buf}[2], {buf}[3])")
                body.append("else:")
                body.append(f"    {px}q0, {px}q1, {px}q2, {px}q3 = ZERO, ZERO, ZERO, ONE")
            res = {c: f"{px}q{c}" for c in want}
        else:
            terms = semantics.terms_for(ins, want)
            shared = [t for t in terms.values() if isinstance(t, semantics.Call)]
            res = {}
            if len(shared) > 1 and all(t == shared[0] for t in shared):
                # one value for every component (DP3, RCP, POW, ...): computed once
                body.append(f"{px}dd = {_expr(shared[0], s)}")
                res = {c: (f"{px}dd" if isinstance(t, semantics.Call) else _expr(t, s))
                       for c, t in terms.items()}
            else:
                res = {c: _expr(t, s) for c, t in terms.items()}
        for c in sorted(res):
            expr = res[c]
            body.append(f"{px}r{_XYZW[c]} = saturate({expr})" if ins.saturate else
                        f"{px}r{_XYZW[c]} = {expr}")
        for c in sorted(res):
            if d.file == "temp":
                body.append(f"{px}t{d.index}_{_XYZW[c]} = {px}r{_XYZW[c]}")
            else:
                target = (names.color if d.index == 0 else names.depth).format(comp=_XYZW[c])
                body.append(f"{target} = {px}r{_XYZW[c]}")

    lines = [f"{keep} = True"]
    for t in range(program.num_temps):
        for c in range(4):
            lines.append(f"{px}t{t}_{_XYZW[c]} = ZERO")
    results = (names.color, names.depth) if program.writes_depth else (names.color,)
    for tmpl in results:
        for c in range(4):
            lines.append(f"{tmpl.format(comp=_XYZW[c])} = ZERO")
    for idx, c in sorted(attribs_read):
        if callable(names.attrib):
            expr = names.attrib(idx, c)
        else:
            for nm in sorted(_names_in(names.attrib, names.lane, index=idx, comp=c)):
                need(nm)
            expr = names.attrib.format(index=idx, comp=c)
        lines.append(f"{px}a{idx}_{_XYZW[c]} = {expr}")
    lines += body
    setup = []
    for idx, c in sorted(params_read):
        for nm in sorted(_names_in(names.param, names.lane, index=idx, comp=c)):
            need(nm)
        setup.append(f"{px}p{idx}_{_XYZW[c]} = {names.param.format(index=idx, comp=c)}")
    for u in units:
        if u not in lookups:
            setup.append(f"{px}buf{u} = np.zeros(4, dtype=np.float32)")
    setup += printed_setup
    return LaneSource(lines, namespace, data, setup, units, program.writes_depth)


def generate_source(program: ir.Program, inline_textures: bool = False) -> tuple:
    """Straight-line kernel source for ``program``: a loop over fragments around
    :func:`lane_source`'s lines, storing the results.

    The kernel is ``fp_kernel(n, P, A, maxb, [tx lv ip fq fm lam] per unit, OC, OD, K)``.

    Returns
    -------
    (source, units) : (str, tuple of int)
    """
    lane = lane_source(program, LaneNames(), inline_textures)
    units = lane.units
    args = ["n", "P", "A", "maxb"]
    for u in units:
        args += [f"tx{u}", f"lv{u}", f"ip{u}", f"fq{u}", f"fm{u}", f"lam{u}"]
    args += ["OC", "OD", "K"]
    unbound = set(lane.data_args) - set(args)
    if unbound:     # pragma: no cover - the default names are the kernel's arguments
        raise AssertionError(f"lane code reads {sorted(unbound)}")
    lines = [f"def fp_kernel({', '.join(args)}):"]
    lines += ["    " + ln for ln in lane.setup]
    lines.append("    for i in range(n):")
    ind = "        "
    lines += [ind + ln for ln in lane.lines]
    for c in range(4):
        lines.append(ind + f"OC[i, {c}] = o0_{_XYZW[c]}")
    if program.writes_depth:        # else OD has no rows: nobody reads a depth not written
        for c in range(4):
            lines.append(ind + f"OD[i, {c}] = o1_{_XYZW[c]}")
    lines.append(ind + "K[i] = kp")
    lines.append("    return 0")
    return "\n".join(lines) + "\n", tuple(units)


def compile_program(program: ir.Program, inline_textures: bool = False) -> CompiledKernel:
    """The cached kernel of ``program`` (compiled on first use).

    The key is what the generated code depends on: the instructions (register numbers, not
    names or positions), the register file sizes and the inlining flag. Constant values and
    bindings are data, so programs that differ only in their constants share a kernel.
    """
    key = (program.instructions, program.num_temps, len(program.attribs), len(program.params),
           bool(inline_textures))
    return _CACHE.get(key, lambda: _build(program, inline_textures))


def _build(program: ir.Program, inline_textures: bool) -> CompiledKernel:
    source, units = generate_source(program, inline_textures)
    func = jit_generated(source, "fp_kernel", _NAMESPACE, "arbfp",
                         f"<arbfp kernel {program.source}>", fastmath=False,
                         error_model="numpy", nogil=True)
    return CompiledKernel(source, units, func, program.writes_depth)


def cache_info() -> int:
    """Number of kernels held in the in-memory cache."""
    return len(_CACHE)


def clear_cache() -> None:
    """Forget every compiled kernel."""
    _CACHE.clear()
