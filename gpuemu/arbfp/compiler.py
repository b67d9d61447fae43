"""Specialised Numba kernels generated from ``!!ARBfp1.0`` IR (the ``"numba"`` engine).

SwiftShader style: the program is turned into straight-line Python source once, ``exec``-ed,
``numba.njit``-ed with ``fastmath=False`` and cached in memory by what the code depends on (the
instructions and the sizes of the attribute/parameter/temporary files). Attribute
values, parameters, textures and lambdas are data passed at run time, so all values of
``program.env``/``local``/state and all textures share one compilation.

The kernel loops over fragments; inside, each register component read is a float32 local
(``t3_x``, ``a0_w``, ``p5_y``, ``o0_z``). Swizzles are renames, negations appear only where a
source is negated, write masks compute only the components written. Every operation is the
same float32 operation, in the same order, as :mod:`gpuemu.arbfp.ops`' NumPy functions (or a
call of its scalar ``_s`` twin), so both engines give bit-identical results. Texture lookups
call :func:`gpuemu.texture.kernels.sample_inline` on the unit's packed texture.
"""
from __future__ import annotations

import numba
import numpy as np

from .._kernel_cache import KernelCache, jit_generated
from ..texture import kernels as texkernels
from . import ir, ops
from .interpreter import source_components

__all__ = ["CompiledKernel", "compile_program", "generate_source", "liveness", "cache_info",
           "clear_cache", "FORMAT_CODES", "expand_s"]

_XYZW = "xyzw"
_CACHE = KernelCache()

#: Base format -> code of the RGBA expansion (table 3.21, the texenv mapping); 0 = no texture.
FORMAT_CODES = {None: 0, "ALPHA": 1, "LUMINANCE": 2, "LUMINANCE_ALPHA": 3, "INTENSITY": 4,
                "RGB": 5, "RGBA": 6, "HILO": 7, "DSDT": 7, "DSDT_MAG": 7,
                "DSDT_MAG_INTENSITY": 8}

ZERO = ops.ZERO
ONE = ops.ONE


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
    "sample_inline": texkernels.sample_inline, "expand": expand_s,
    "rcp_s": ops.rcp_s, "rsq_s": ops.rsq_s, "flr_s": ops.flr_s, "frc_s": ops.frc_s,
    "min_s": ops.min_s, "max_s": ops.max_s, "sge_s": ops.sge_s, "slt_s": ops.slt_s,
    "cmp_s": ops.cmp_s, "abs_s": ops.abs_s, "sat_s": ops.sat_s, "lrp_s": ops.lrp_s,
    "ex2_s": ops.ex2_s, "lg2_s": ops.lg2_s, "pow_s": ops.pow_s, "sin_s": ops.sin_s,
    "cos_s": ops.cos_s, "lit_z_s": ops.lit_z_s,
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


def _base(src: ir.SrcReg, comp: int, used: dict) -> str:
    c = src.swizzle[comp]
    prefix = {"temp": "t", "attrib": "a", "param": "p"}[src.file]
    used.setdefault(src.file, set()).add((src.index, c))
    return f"{prefix}{src.index}_{_XYZW[c]}"


def generate_source(program: ir.Program, inline_textures: bool = False) -> tuple:
    """Straight-line kernel source for ``program``.

    ``inline_textures`` calls :func:`gpuemu.texture.kernels.sample_inline` (inlined at Numba
    IR level: faster lookups, seconds more compile time per texture instruction) instead of
    the shared compiled :func:`~gpuemu.texture.kernels.sample`.

    Returns
    -------
    (source, units) : (str, tuple of int)
    """
    body = []
    used: dict = {}
    wants = liveness(program)
    units = sorted({ins.unit for ins, w in zip(program.instructions, wants)
                    if ins.unit is not None and w})
    for n_ins, (ins, want) in enumerate(zip(program.instructions, wants)):
        op = ins.opcode
        d = ins.dst
        if not want:
            continue        # its result reaches neither result.color, result.depth nor a KIL
        body.append(f"# {n_ins}: {op}{'_SAT' if ins.saturate else ''}")
        s = []
        for k, src in enumerate(ins.srcs):
            names = {}
            for comp in sorted(source_components(ins, k, want)):
                nm = f"s{k}{_XYZW[comp]}"
                b = _base(src, comp, used)
                body.append(f"{nm} = -{b}" if src.negate else f"{nm} = {b}")
                names[comp] = nm
            s.append(names)
        if op == "KIL":
            a = s[0]
            body.append(f"if {a[0]} < ZERO or {a[1]} < ZERO or {a[2]} < ZERO or {a[3]} < ZERO:")
            body.append("    kp = False")
            continue
        res = {}
        if op == "MOV":
            res = {c: s[0][c] for c in want}
        elif op in ("ADD", "SUB", "MUL"):
            sym = {"ADD": "+", "SUB": "-", "MUL": "*"}[op]
            res = {c: f"{s[0][c]} {sym} {s[1][c]}" for c in want}
        elif op in ("MAX", "MIN", "SGE", "SLT"):
            res = {c: f"{op.lower()}_s({s[0][c]}, {s[1][c]})" for c in want}
        elif op in ("ABS", "FLR", "FRC"):
            res = {c: f"{op.lower()}_s({s[0][c]})" for c in want}
        elif op == "MAD":
            res = {c: f"({s[0][c]} * {s[1][c]}) + {s[2][c]}" for c in want}
        elif op in ("LRP", "CMP"):
            res = {c: f"{op.lower()}_s({s[0][c]}, {s[1][c]}, {s[2][c]})" for c in want}
        elif op in ("DP3", "DP4", "DPH"):
            t, u = s[0], s[1]
            e = f"(({t[0]} * {u[0]} + {t[1]} * {u[1]}) + {t[2]} * {u[2]})"
            if op == "DP4":
                e = f"({e} + {t[3]} * {u[3]})"
            elif op == "DPH":
                e = f"({e} + {u[3]})"
            body.append(f"dd = {e}")
            res = {c: "dd" for c in want}
        elif op in ("RCP", "RSQ", "EX2", "LG2", "SIN", "COS"):
            body.append(f"dd = {op.lower()}_s({s[0][0]})")
            res = {c: "dd" for c in want}
        elif op == "POW":
            body.append(f"dd = pow_s({s[0][0]}, {s[1][0]})")
            res = {c: "dd" for c in want}
        elif op == "SCS":
            res = {c: (f"cos_s({s[0][0]})" if c == 0 else
                       f"sin_s({s[0][0]})" if c == 1 else "ZERO") for c in want}
        elif op == "XPD":
            t, u = s[0], s[1]
            xp = {0: f"{t.get(1)} * {u.get(2)} - {t.get(2)} * {u.get(1)}",
                  1: f"{t.get(2)} * {u.get(0)} - {t.get(0)} * {u.get(2)}",
                  2: f"{t.get(0)} * {u.get(1)} - {t.get(1)} * {u.get(0)}"}
            res = {c: (xp[c] if c < 3 else "ZERO") for c in want}
        elif op == "DST":
            res = {c: {0: "ONE", 1: f"{s[0].get(1)} * {s[1].get(1)}", 2: s[0].get(2),
                       3: s[1].get(3)}[c] for c in want}
        elif op == "LIT":
            for c in want:
                if c in (0, 3):
                    res[c] = "ONE"
                elif c == 1:
                    res[c] = f"(ZERO if {s[0][0]} < ZERO else {s[0][0]})"
                else:
                    res[c] = f"lit_z_s({s[0][0]}, {s[0][1]}, {s[0][3]})"
        elif op == "SWZ":
            for c in want:
                sel, neg = ins.ext_swizzle[c]
                v = "ZERO" if sel == ir.SWZ_ZERO else ("ONE" if sel == ir.SWZ_ONE else s[0][sel])
                res[c] = f"-{v}" if neg else v
        elif op in ir.SAMPLE_OPCODES:
            u = ins.unit
            a = s[0]
            if op == "TXP":
                body.append(f"cs = {a[0]} / {a[3]}")
                body.append(f"ct = {a[1]} / {a[3]}")
                body.append(f"cr = {a[2]} / {a[3]}")
            else:
                body.append(f"cs = {a[0]}")
                body.append(f"ct = {a[1]}")
                body.append(f"cr = {a[2]}")
            body.append(f"lam = lam{u}[i]")
            if op == "TXB":
                body.append(f"bias = {a[3]}")
                body.append("if bias < -maxb:")
                body.append("    bias = -maxb")
                body.append("elif bias > maxb:")
                body.append("    bias = maxb")
                body.append("lam = lam + bias")
            body.append(f"if fm{u} != 0:")
            fn = "sample_inline" if inline_textures else "sample"
            body.append(f"    {fn}(tx{u}, lv{u}, ip{u}, fq{u}, cs, ct, cr, lam, buf{u})")
            body.append(f"    q0, q1, q2, q3 = expand(fm{u}, buf{u}[0], buf{u}[1], buf{u}[2], "
                        f"buf{u}[3])")
            body.append("else:")
            body.append("    q0, q1, q2, q3 = ZERO, ZERO, ZERO, ONE")
            res = {c: f"q{c}" for c in want}
        else:  # pragma: no cover
            raise ValueError(f"unknown opcode {op}")
        for c in sorted(res):
            expr = res[c]
            body.append(f"r{_XYZW[c]} = sat_s({expr})" if ins.saturate else f"r{_XYZW[c]} = {expr}")
        prefix = "t" if d.file == "temp" else "o"
        for c in sorted(res):
            body.append(f"{prefix}{d.index}_{_XYZW[c]} = r{_XYZW[c]}")

    args = ["n", "P", "A", "maxb"]
    for u in units:
        args += [f"tx{u}", f"lv{u}", f"ip{u}", f"fq{u}", f"fm{u}", f"lam{u}"]
    args += ["OC", "OD", "K"]
    lines = [f"def fp_kernel({', '.join(args)}):"]
    for idx, c in sorted(used.get("param", ())):
        lines.append(f"    p{idx}_{_XYZW[c]} = P[{idx}, {c}]")
    for u in units:
        lines.append(f"    buf{u} = np.zeros(4, dtype=np.float32)")
    lines.append("    for i in range(n):")
    ind = "        "
    lines.append(ind + "kp = True")
    for t in range(program.num_temps):
        for c in range(4):
            lines.append(ind + f"t{t}_{_XYZW[c]} = ZERO")
    for o in range(2):
        for c in range(4):
            lines.append(ind + f"o{o}_{_XYZW[c]} = ZERO")
    for idx, c in sorted(used.get("attrib", ())):
        lines.append(ind + f"a{idx}_{_XYZW[c]} = A[{idx}, i, {c}]")
    lines += [ind + ln for ln in body]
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
