"""ARB_fragment_program 1.0 operations, each defined once (section 3.11.5).

Two layers, read by both engines (the layout of :mod:`gpuemu.vp.semantics`):

* **Element functions** (:func:`gpuemu._elementwise.element`): the float32 meaning of one
  result component, one body for NumPy arrays (the interpreter, the tracer,
  :mod:`gpuemu.arbfp.ops`) and for Numba scalars (the generated kernel, which calls them and
  LLVM inlines them). Only the primitives of :mod:`gpuemu._elementwise` (``select``, float32
  rounding, ``frexp32``, integer conversion) have two bindings.
* **The table** :data:`TABLE`: one :class:`Operation` per opcode: its ``kind``
  (``"alu"``, ``"swizzle"`` (SWZ: terms from the instruction's extended swizzle, see
  :func:`terms_for`), ``"sample"`` (TEX/TXP/TXB: the engines sample textures) or ``"kill"``
  (KIL)), its operand count and, for ALU operations, one term per destination component
  (:class:`Src`, :class:`Const`, :class:`Call`). :func:`evaluate` computes terms on arrays;
  :func:`gpuemu.arbfp.compiler.lane_source` prints them as nested calls.

Adding an opcode: one :data:`TABLE` entry (and an element function if the existing ones do
not compose to it), the mnemonic in :mod:`gpuemu.arbfp.ir` for the parser, and tests
(``tests/gpuemu/arbfp/test_semantics.py`` checks the table against the parser's tables;
``test_compiler.py`` runs every opcode through both engines).

Numeric policy (docs/arb_fragment_program.md): IEEE float32, round to nearest, denormals
kept (the GeForce FX's fp32 path); MAD and LRP round after each operation (never fused).
Choices where the spec says "undefined":

* LG2(+-0) = -Inf, LG2(x < 0) = NaN, LG2(+Inf) = +Inf; POW(a, b) = EX2(b * LG2(a)) except
  POW(a, 0) = 1 for every a (so RoughApproxPower(0, 0) = 1 as LIT requires);
* EX2: results below 2^-126 are 0 (no denormal results), EX2(x >= 128) = +Inf;
* SCS reduces its argument like SIN/COS; SCS's z, w and XPD's w are 0.0;
* ``_SAT`` follows the pseudo-code literally: NaN is not clamped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..lang import terms as _terms
from ..lang.terms import Call, Const, Src
from .._elementwise import element, f32, f64, frexp32, select, to_f32, to_i32
from . import ir

__all__ = [
    "ZERO", "ONE", "NAN", "LIT_W_MAX", "LOG2E",
    "add", "sub", "mul", "neg", "lrp", "cmp", "vmin", "vmax", "sge", "slt", "absolute",
    "flr", "frc", "rcp", "rsq", "ex2", "lg2", "power", "sin", "cos", "lit_y", "lit_z",
    "saturate",
    "Src", "Const", "Call", "Operation", "TABLE", "CONSTANTS", "ELEMENTS",
    "evaluate", "terms_for", "source_components",
]

F32 = np.float32
I32 = np.int32
ZERO = F32(0.0)
ONE = F32(1.0)
HALF = F32(0.5)
TWO = F32(2.0)
NEG_INF = F32(-np.inf)
POS_INF = F32(np.inf)
NAN = F32(np.nan)
#: LIT clamps the specular exponent to (-128, 128) exclusive: the float32 nearest 128 below it.
LIT_W_MAX = F32(np.nextafter(F32(128.0), F32(0.0)))
_NEG_LIT_W_MAX = F32(-LIT_W_MAX)
LOG2E = F32(1.4426950408889634)
_ONE64 = np.float64(1.0)
_K_LO = F32(-126.0)
_K_HI = F32(127.0)

# EX2: 2^x = 2^k * 2^f, k = floor(x + 1/2), f = x - k in [-1/2, 1/2] (exact); 2^f by the
# Taylor series of exp(f ln2) to degree 7: truncation < 5.2e-9 relative. The "1 + f*P" form
# makes EX2 of an integer an exact power of two.
_E = tuple(F32(math.log(2.0) ** k / math.factorial(k)) for k in range(1, 8))
_E1, _E2, _E3, _E4, _E5, _E6, _E7 = _E
# LG2: x = 2^e * m, m in [sqrt(1/2), sqrt(2)); log2 m = 2/ln2 atanh(s), s = (m-1)/(m+1),
# |s| <= 0.1716, series to s^9: truncation < 1e-9. LG2 of a power of two is an exact integer.
_L = tuple(F32(2.0 / math.log(2.0) / k) for k in (1, 3, 5, 7, 9))
_L1, _L3, _L5, _L7, _L9 = _L
_SQRT2 = F32(math.sqrt(2.0))
# SIN/COS: k = floor(x 2/pi + 1/2), r = x - k pi/2 in three parts (Cody-Waite; the first two
# parts have few bits so k * part is exact for |k| < 2^15), then minimax-fitted polynomials
# on [-pi/4, pi/4] (fitted in float64 by least squares on Chebyshev nodes, rounded to
# float32): sin r = r + r^3 S(r^2), cos r = 1 - r^2/2 + r^4 C(r^2).
_TWO_OVER_PI = F32(2.0 / math.pi)
_PIO2_1 = F32(1.5703125)
_PIO2_2 = F32(4.837512969970703125e-4)
_PIO2_3 = F32(math.pi / 2 - 1.5703125 - 4.837512969970703125e-4)
_S0, _S1, _S2, _S3 = (F32(-0.1666666716337204), F32(0.008333331905305386),
                      F32(-0.00019840087043121457), F32(2.724990736169275e-06))
_C0, _C1, _C2, _C3 = (F32(0.0416666716337204), F32(-0.0013889478286728263),
                      F32(2.499214679119177e-05), F32(-4.504544222072582e-07))
#: 2^k for k = -126..127 (index k + 126): exact scaling without bit casts in either engine.
_POW2 = np.array([2.0 ** k for k in range(-126, 128)], np.float32)
_QUARTER = F32(0.25)
_FOUR = F32(4.0)
_THREE = F32(3.0)
_I0 = I32(0)
_I1 = I32(1)


# ---------------------------------------------------------------------------------------------
# Element functions
# ---------------------------------------------------------------------------------------------

@element
def add(a, b):
    """ADD: ``a + b``."""
    return a + b


@element
def sub(a, b):
    """SUB: ``a - b``."""
    return a - b


@element
def mul(a, b):
    """MUL: ``a * b`` (IEEE: 0 * Inf is NaN)."""
    return a * b


@element
def neg(a):
    """Negation (SWZ's signed selectors; ``-0`` of the ZERO selector is -0.0)."""
    return -a


@element
def lrp(a, b, c):
    """LRP: ``a*b + (1 - a)*c`` in the spec's order."""
    return a * b + (ONE - a) * c


@element
def cmp(a, b, c):
    """CMP: ``(a < 0) ? b : c`` (so -0.0 and NaN select c)."""
    return select(a < ZERO, b, c)


@element
def vmax(a, b):
    """MAX: ``(a > b) ? a : b``."""
    return select(a > b, a, b)


@element
def vmin(a, b):
    """MIN: ``(a > b) ? b : a``."""
    return select(a > b, b, a)


@element
def sge(a, b):
    """SGE: 1.0 where ``a >= b`` (IEEE), else 0.0."""
    return select(a >= b, ONE, ZERO)


@element
def slt(a, b):
    """SLT: 1.0 where ``a < b`` (IEEE), else 0.0."""
    return select(a < b, ONE, ZERO)


@element
def absolute(a):
    """ABS: ``fabs`` (clears the sign bit: ABS(-0) = +0)."""
    return abs(a)


@element
def flr(a):
    """FLR: floor toward -Inf (exact)."""
    return np.floor(a)


@element
def frc(a):
    """FRC: ``a - floor(a)``; a tiny negative a rounds to 1.0, +-Inf gives NaN."""
    return a - np.floor(a)


@element
def rcp(a):
    """RCP: ``1/a`` correctly rounded; RCP(+-0) = +-Inf, RCP(1) = 1."""
    return ONE / a


@element
def rsq(a):
    """RSQ: ``float32(1 / sqrt(float64(|a|)))``; RSQ(+-0) = +Inf, RSQ(Inf) = 0."""
    return f32(_ONE64 / np.sqrt(f64(abs(a))))


@element
def saturate(a):
    """``_SAT``: ``a < 0 -> 0``, ``a > 1 -> 1`` (NaN unchanged, as the pseudo-code).

    The explicit NaN arm changes no value; it keeps LLVM from folding two saturations in a
    row into a clamp it then treats as never NaN (Numba 0.6x: ``c01(sat(sat(NaN)))`` compiled
    returned NaN, the float32 buffer's store conversion of a NaN folded away)."""
    return select(a != a, a, select(a < ZERO, ZERO, select(a > ONE, ONE, a)))


@element
def ex2(x):
    """EX2: 2^x (see the module notes); NaN in, the same NaN out."""
    k = np.floor(x + HALF)
    f = x - k
    p = f * _E7 + _E6
    p = p * f + _E5
    p = p * f + _E4
    p = p * f + _E3
    p = p * f + _E2
    p = p * f + _E1
    p = ONE + f * p
    kc = select(k == k, k, ZERO)
    kc = select(kc < _K_LO, _K_LO, select(kc > _K_HI, _K_HI, kc))
    r = p * _POW2[to_i32(kc) + 126]
    r = select(k > _K_HI, POS_INF, r)
    r = select(k < _K_LO, ZERO, r)
    return select(x != x, x, r)


@element
def lg2(x):
    """LG2: log2(x) (see the module notes); NaN in, the same NaN out."""
    mant, e = frexp32(x)                  # exact, denormals included: x = mant * 2^e
    m = mant * TWO
    big = m > _SQRT2
    m = select(big, m * HALF, m)
    ef = to_f32(e - _I1 + select(big, _I1, _I0))
    s = (m - ONE) / (m + ONE)
    z = s * s
    p = z * _L9 + _L7
    p = p * z + _L5
    p = p * z + _L3
    p = p * z + _L1
    r = ef + s * p
    r = select(x == ZERO, NEG_INF, r)
    r = select(x < ZERO, NAN, r)
    r = select(x == POS_INF, POS_INF, r)
    return select(x != x, x, r)


@element
def power(a, b):
    """POW: ``EX2(b * LG2(a))``, and 1.0 where b == 0."""
    return select(b == ZERO, ONE, ex2(b * lg2(a)))


@element
def _reduce(x):
    """Quadrant q (0..3, float32) and sin / cos of the reduced argument."""
    k = np.floor(x * _TWO_OVER_PI + HALF)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    q = k - _FOUR * np.floor(k * _QUARTER)
    z = r * r
    sp = z * _S3 + _S2
    sp = sp * z + _S1
    sp = sp * z + _S0
    sr = r + (r * z) * sp
    cp = z * _C3 + _C2
    cp = cp * z + _C1
    cp = cp * z + _C0
    cr = (ONE - z * HALF) + (z * z) * cp
    return q, sr, cr


@element
def sin(x):
    """SIN with reduction to the quadrant (see the module notes)."""
    q, sr, cr = _reduce(x)
    return select(q == ZERO, sr, select(q == ONE, cr, select(q == TWO, -sr, -cr)))


@element
def cos(x):
    """COS with reduction to the quadrant (see the module notes)."""
    q, sr, cr = _reduce(x)
    return select(q == ZERO, cr, select(q == ONE, -sr, select(q == TWO, -cr, sr)))


@element
def lit_y(x):
    """LIT's y: ``max(x, 0)`` as ``(x < 0) ? 0 : x``."""
    return select(x < ZERO, ZERO, x)


@element
def lit_z(x, y, w):
    """LIT's z: ``x > 0 ? RoughApproxPower(max(y, 0), clamp(w)) : 0``."""
    y = select(y < ZERO, ZERO, y)
    w = select(w < _NEG_LIT_W_MAX, _NEG_LIT_W_MAX, select(w > LIT_W_MAX, LIT_W_MAX, w))
    return select(x > ZERO, power(y, w), ZERO)


# ---------------------------------------------------------------------------------------------
# The table
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Operation:
    """What one opcode reads and writes.

    Attributes
    ----------
    opcode : str
    kind : str
        ``"alu"``, ``"swizzle"`` (SWZ), ``"sample"`` (TEX, TXP, TXB) or ``"kill"`` (KIL).
    arity : int
        Number of vector or scalar source operands.
    scalar : bool
        The sources are scalars (one component, a suffix such as ``.x``).
    results : tuple of 4 terms, or None
        Destination components x, y, z, w of an ``"alu"`` operation.
    """

    opcode: str
    kind: str
    arity: int
    scalar: bool = False
    results: tuple | None = None


CONSTANTS = {"ZERO": ZERO, "ONE": ONE}
_ZERO_T = Const("ZERO")
_ONE_T = Const("ONE")


def _pc(fn, arity: int) -> tuple:
    """Component-wise: result c = fn(source 0 comp c, source 1 comp c, ...)."""
    return tuple(Call(fn, tuple(Src(k, c) for k in range(arity))) for c in range(4))


def _dot(n: int):
    e = Call(add, (Call(mul, (Src(0, 0), Src(1, 0))), Call(mul, (Src(0, 1), Src(1, 1)))))
    for c in range(2, n):
        e = Call(add, (e, Call(mul, (Src(0, c), Src(1, c)))))
    return e


def _cross(a: int, b: int):
    """``t.a * u.b - t.b * u.a``."""
    return Call(sub, (Call(mul, (Src(0, a), Src(1, b))), Call(mul, (Src(0, b), Src(1, a)))))


def _table() -> dict:
    s0 = Src(0, 0)
    ops = [
        Operation("MOV", "alu", 1, results=tuple(Src(0, c) for c in range(4))),
        Operation("ADD", "alu", 2, results=_pc(add, 2)),
        Operation("SUB", "alu", 2, results=_pc(sub, 2)),
        Operation("MUL", "alu", 2, results=_pc(mul, 2)),
        # MAD = (a*b) + c, two roundings (never fused)
        Operation("MAD", "alu", 3, results=tuple(
            Call(add, (Call(mul, (Src(0, c), Src(1, c))), Src(2, c))) for c in range(4))),
        Operation("LRP", "alu", 3, results=_pc(lrp, 3)),
        Operation("CMP", "alu", 3, results=_pc(cmp, 3)),
        Operation("MAX", "alu", 2, results=_pc(vmax, 2)),
        Operation("MIN", "alu", 2, results=_pc(vmin, 2)),
        Operation("SGE", "alu", 2, results=_pc(sge, 2)),
        Operation("SLT", "alu", 2, results=_pc(slt, 2)),
        Operation("ABS", "alu", 1, results=_pc(absolute, 1)),
        Operation("FLR", "alu", 1, results=_pc(flr, 1)),
        Operation("FRC", "alu", 1, results=_pc(frc, 1)),
        Operation("DP3", "alu", 2, results=(_dot(3),) * 4),
        Operation("DP4", "alu", 2, results=(_dot(4),) * 4),
        Operation("DPH", "alu", 2, results=(Call(add, (_dot(3), Src(1, 3))),) * 4),
        Operation("XPD", "alu", 2, results=(_cross(1, 2), _cross(2, 0), _cross(0, 1), _ZERO_T)),
        Operation("DST", "alu", 2, results=(_ONE_T, Call(mul, (Src(0, 1), Src(1, 1))),
                                            Src(0, 2), Src(1, 3))),
        Operation("LIT", "alu", 1, results=(_ONE_T, Call(lit_y, (s0,)),
                                            Call(lit_z, (s0, Src(0, 1), Src(0, 3))), _ONE_T)),
        Operation("RCP", "alu", 1, True, (Call(rcp, (s0,)),) * 4),
        Operation("RSQ", "alu", 1, True, (Call(rsq, (s0,)),) * 4),
        Operation("EX2", "alu", 1, True, (Call(ex2, (s0,)),) * 4),
        Operation("LG2", "alu", 1, True, (Call(lg2, (s0,)),) * 4),
        Operation("SIN", "alu", 1, True, (Call(sin, (s0,)),) * 4),
        Operation("COS", "alu", 1, True, (Call(cos, (s0,)),) * 4),
        Operation("SCS", "alu", 1, True, (Call(cos, (s0,)), Call(sin, (s0,)), _ZERO_T, _ZERO_T)),
        Operation("POW", "alu", 2, True, (Call(power, (s0, Src(1, 0))),) * 4),
        Operation("SWZ", "swizzle", 1),
        Operation("TEX", "sample", 1),
        Operation("TXP", "sample", 1),
        Operation("TXB", "sample", 1),
        Operation("KIL", "kill", 1),
    ]
    return {op.opcode: op for op in ops}


TABLE = _table()

#: The operands of a term (``gpuemu.lang.terms.refs``).
_refs = _terms.refs

#: Every element function a term may call, by the name generated kernels use.
ELEMENTS = {f.__name__: f for f in (
    add, sub, mul, neg, lrp, cmp, vmax, vmin, sge, slt, absolute, flr, frc, rcp, rsq, ex2,
    lg2, power, sin, cos, lit_y, lit_z, saturate)}


def terms_for(ins: ir.Instruction, want) -> dict:
    """``{component: term}`` of an ALU or SWZ instruction for its components ``want``."""
    op = TABLE[ins.opcode]
    if op.kind == "swizzle":
        out = {}
        for c in sorted(want):
            sel, negate = ins.ext_swizzle[c]
            t = _ZERO_T if sel == ir.SWZ_ZERO else (_ONE_T if sel == ir.SWZ_ONE else Src(0, sel))
            out[c] = Call(neg, (t,)) if negate else t
        return out
    return {c: op.results[c] for c in sorted(want)}


def source_components(ins: ir.Instruction, k: int, want) -> frozenset:
    """Components (after swizzle) of source ``k`` that the written components ``want`` need
    (TEX/TXP/TXB and KIL read all four)."""
    kind = TABLE[ins.opcode].kind
    if kind in ("sample", "kill"):
        return frozenset(range(4))
    refs: set = set()
    for term in terms_for(ins, want).values():
        _terms.refs(term, refs)
    return frozenset(r.comp for r in refs if r.k == k)


def evaluate(term, sources, memo: dict | None = None):
    """The value of ``term`` on arrays: ``sources[k][c]`` is component c of source k."""
    return _terms.evaluate(term, sources, CONSTANTS, None, memo)
