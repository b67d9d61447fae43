"""NV_vertex_program 1.0/1.1 operations, each defined once (FAITHFULNESS 9-27, 89-90).

Two layers, read by every engine:

* **Element functions** (:func:`gpuemu._elementwise.element`): the float32 meaning of one
  result component, written once with ``+ - * /``, comparisons, ``np.floor`` / ``np.sqrt`` and
  the primitives of :mod:`gpuemu._elementwise` plus :func:`canon`. The NumPy interpreter calls
  them on arrays; a generated Numba kernel calls them on scalars (compiled from the same body,
  inlined by LLVM). They are branch-free (selects), so a kernel's lane loop vectorises.
* **The table** :data:`TABLE`: one :class:`Operation` per opcode saying what it reads and
  writes: operand count, whether each source is one component, and for each destination
  component x, y, z, w a *term* built from :class:`Src` (a source component after swizzle and
  negation), :class:`Const` and :class:`Call` (an element function of terms; ``"add"`` and
  ``"mul"`` stand for the float32 ``+`` and ``*`` of the rounding mode, see
  :data:`ARITHMETIC`). :func:`evaluate` computes a term on arrays (the interpreter, the tracer,
  :mod:`gpuemu.vp.ops`); :func:`gpuemu.vp.compiler.generate_source` prints it as nested calls.
  Dead-code elimination reads the same terms (:func:`source_components`).

Adding an opcode: one :data:`TABLE` entry (and its element function if the existing ones do
not compose to it), the mnemonic in :mod:`gpuemu.vp.ir` for the parser, and tests
(``tests/gpuemu/vp/test_semantics.py`` checks the table against the parser's arity and scalar
tables; ``test_engines_identical.py`` runs every opcode through both engines).

Numeric policy (docs/vp_semantics.md):

* Denormals are flushed to a zero of the same sign, on inputs (:func:`flush_denormals`,
  :func:`flush`) and on every arithmetic result (:func:`canon`). A NaN produced by arithmetic
  is the canonical ``+NaN`` (``0x7FC00000``); selections (MIN, MAX, LIT's clamps) and
  negation move bits unchanged.
* "(positive or negative) 0.0 times anything is (positive) 0.0", Inf and NaN included, in
  every multiplication of MUL, MAD, DP3, DP4, DPH, DST and LIT (:func:`fmul_n`).
* ``rounding="nearest"`` (IEEE) or ``"zero"`` (the spec's round-toward-zero, exact for
  ``+ - *`` through float64 error-free transforms: :func:`fadd_z`, :func:`fmul_z`). RCP, RSQ,
  RCC, EXP, LOG and LIT are exempt from the rounding mode.
* No denormal reaches an operation (inputs and results are flushed), so LOG and EXP take
  exponents and mantissas from the bit pattern.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba.extending import overload

from ..lang import terms as _terms
from ..lang.terms import Call, Const, Src
from .._elementwise import (as_f32, as_f64, as_i32, as_i64, element, f32, f64, select,
                            to_f32, to_i32)

__all__ = [
    "FLT_MIN", "FLT_MAX", "NAN", "INF", "ZERO", "ONE", "LIT_POWER_MAX", "RCC_MAX", "RCC_MIN",
    "ARL_MIN", "ARL_MAX", "ROUNDINGS", "EXP_COEFFS", "LOG_COEFFS",
    "canon", "nan_canon", "flush", "flush_denormals", "check_rounding",
    "fadd_n", "fmul_n", "fadd_z", "fmul_z", "rcp", "rsq", "rcc",
    "fadd_n_raw", "fmul_n_raw", "fadd_z_raw", "fmul_z_raw", "rcp_raw", "rsq_raw",
    "fmul_n_rawm", "fmul_z_rawm", "nonzero_mask", "vmin", "vmax", "slt", "sge",
    "absolute", "neg", "arl", "exp_appx", "log_appx", "exp3", "log3", "lit_y", "lit_z",
    "Src", "Const", "Call", "Operation", "TABLE", "ARITHMETIC", "CONSTANTS", "ELEMENTS",
    "RAW", "MASKED", "PAYLOAD_BLIND", "SELECTIONS", "CANONICAL_RESULTS", "KERNEL_ELEMENTS",
    "evaluate", "source_components", "terms_for",
]

F32 = np.float32
I32 = np.int32
FLT_MIN = F32(2.0 ** -126)                 # smallest normal float32
FLT_MAX = F32(np.finfo(np.float32).max)
NAN = np.frombuffer(np.uint32(0x7FC00000).tobytes(), np.float32)[0]   # canonical +NaN
INF = F32(np.inf)
NEG_INF = F32(-np.inf)
ZERO = F32(0.0)
ONE = F32(1.0)
LIT_POWER_MAX = F32(128.0 - 1.0 / 256.0)   # 128 - epsilon, epsilon = 1/256 (s8.8 power)
_NEG_LIT_POWER_MAX = F32(-LIT_POWER_MAX)
RCC_MAX = F32(2.0 ** 64)                   # 0x5F800000 = 1.84467e19
RCC_MIN = F32(2.0 ** -64)                  # 0x1F800000 = 5.42101e-20
_NEG_RCC_MAX = F32(-RCC_MAX)
_NEG_RCC_MIN = F32(-RCC_MIN)
# VP issue "extremely positive or negative ARL values": clamping to [-64, 160] keeps every
# relative read that must be out of range out of range (offsets are -64..63).
ARL_MIN = -64
ARL_MAX = 160
_ARL_MIN_F = F32(ARL_MIN)
_ARL_MAX_F = F32(ARL_MAX)
ROUNDINGS = ("nearest", "zero")

_ZERO64 = np.float64(0.0)
_ONE64 = np.float64(1.0)
_FLT_MAX64 = np.float64(FLT_MAX)
_NEG_FLT_MAX64 = np.float64(-_FLT_MAX64)
_FLT_MIN64 = np.float64(FLT_MIN)
_TWOM30 = np.float64(2.0 ** -30)
#: float64 bits kept by a truncation to 24 significant bits (1 implicit + 23 fraction bits).
_KEEP24 = np.int64(-(1 << 29))
_EXP_LO = F32(-126.0)
_EXP_HI = F32(127.0)
_BIAS = I32(127)
_ABS_BITS = I32(0x7FFFFFFF)
_NAN_KEY = I32(0x7F800001)       # every NaN of one sign orders equal
_MANT_BITS = I32(0x007FFFFF)
_ONE_BITS = I32(0x3F800000)
_IZERO = I32(0)
_IONE = I32(1)
_IMINUS1 = I32(-1)

# APPX(y) ~ 2^y on [0, 1): 1 + y*P(y), degree-5 P fitted in float64 (Chebyshev nodes), rounded
# to float32 and evaluated by Horner in float32. Measured |2^y - APPX(y)| < 1.7e-7 (< 2^-22.5),
# the spec allows 2^-11. The "1 + y*P" form makes APPX(0) = 1 exactly, so EXP of an integer
# gives an exact power of two in z.
EXP_COEFFS = tuple(F32(c) for c in (
    0.6931471824645996, 0.24022722244262695, 0.055495936423540115,
    0.009652440436184406, 0.0012689351569861174, 0.0002082919527310878))
# APPX(m) ~ log2(m) on [1, 2): s*Q(s), s = m - 1, degree-8 Q. Measured error < 1.7e-7;
# APPX(1) = 0 exactly, so LOG of a power of two gives an exact integer in z.
LOG_COEFFS = tuple(F32(c) for c in (
    1.4426950216293335, -0.7213403582572937, 0.4806954860687256, -0.3584284782409668,
    0.27571967244148254, -0.1972852200269699, 0.11305198818445206, -0.04268719255924225,
    0.007579137571156025))
_E0, _E1, _E2, _E3, _E4, _E5 = EXP_COEFFS
_L0, _L1, _L2, _L3, _L4, _L5, _L6, _L7, _L8 = LOG_COEFFS


def check_rounding(rounding: str) -> None:
    if rounding not in ROUNDINGS:
        raise ValueError(f"rounding must be one of {ROUNDINGS}, not {rounding!r}")


# ---------------------------------------------------------------------------------------------
# The VP primitive with two bindings: canonical results
# ---------------------------------------------------------------------------------------------

def canon(r):
    """An arithmetic result made canonical: NaN -> ``+NaN``, denormal -> signed zero.

    Array binding: a fresh float32 array (``r`` is not modified).
    """
    r = np.array(r, np.float32, copy=True)
    a = np.abs(r)
    np.multiply(r, ZERO, out=r, where=a < FLT_MIN)
    np.copyto(r, NAN, where=a != a)
    return r


@overload(canon)
def _canon_scalar(r):
    def impl(r):
        r = NAN if r != r else r
        return r * ZERO if abs(r) < FLT_MIN else r
    return impl


def nan_canon(r):
    """A NaN made the canonical ``+NaN``; everything else unchanged (no denormal flush).

    Array binding: a fresh float32 array. The compiled kernel applies it where a value's NaN
    bits become visible (:data:`PAYLOAD_BLIND`).
    """
    r = np.array(r, np.float32, copy=True)
    np.copyto(r, NAN, where=r != r)
    return r


@overload(nan_canon)
def _nan_canon_scalar(r):
    def impl(r):
        return NAN if r != r else r
    return impl


def flush_denormals(x) -> np.ndarray:
    """Convert to float32 and flush denormals to a zero of the same sign (DAZ on inputs).

    Parameters
    ----------
    x : array_like, any float or integer dtype

    Returns
    -------
    numpy.ndarray of float32, same shape; ``x`` itself when it is float32 without denormals
    (the executors never write into their inputs).
    """
    with np.errstate(all="ignore"):
        r = np.asarray(x, dtype=np.float32)
        if not has_denormals(r):
            return r
        r = np.array(r, copy=True)
        np.multiply(r, ZERO, out=r, where=np.abs(r) < FLT_MIN)
    return r


def has_denormals(x: np.ndarray) -> bool:
    """Whether float32 array ``x`` holds a denormal (one pass, no temporary of x's size when
    contiguous)."""
    x = np.asarray(x, np.float32)
    if x.size == 0:
        return False
    if x.flags.c_contiguous:
        return bool(_any_denormal(x.reshape(-1).view(np.int32)))
    bits = x.view(np.int32) & _ABS_BITS
    return bool(np.any((bits != 0) & (bits < I32(0x00800000))))


def _any_denormal_py(bits):
    found = False
    for k in range(bits.shape[0]):
        m = bits[k] & _ABS_BITS
        found |= (m != _IZERO) & (m < I32(0x00800000))
    return found


def _compiled_scan():
    from ..runtime import jit
    return jit(fastmath=False, nogil=True)(_any_denormal_py)


_scan = None


def _any_denormal(bits) -> bool:
    global _scan
    if _scan is None:
        _scan = _compiled_scan()
    return _scan(bits)


# ---------------------------------------------------------------------------------------------
# Element functions
# ---------------------------------------------------------------------------------------------

@element
def flush(x):
    """A denormal input flushed to a zero of its sign (everything else unchanged)."""
    return select(abs(x) < FLT_MIN, x * ZERO, x)


@element
def fadd_n_raw(a, b):
    """``a + b`` rounded to nearest, denormal flushed; a NaN result's bits unspecified.

    Every ``*_raw`` function is its canonical function with :func:`flush` in place of
    :func:`canon` (``canon = nan_canon . flush``), so ``nan_canon(raw) == canonical`` bit for
    bit: the two differ only in the sign and payload of a NaN. A compiled kernel uses them
    where no NaN bits can be observed (:data:`PAYLOAD_BLIND`).
    """
    return flush(a + b)


@element
def fadd_n(a, b):
    """``a + b`` rounded to nearest, canonical (ADD; SUB adds the negated operand)."""
    return canon(a + b)


@element
def _zero_factor(a, b):
    return (a == ZERO) | (b == ZERO)


@element
def fmul_n_raw(a, b):
    """``a * b`` rounded to nearest with the zero rule; NaN bits unspecified."""
    return select(_zero_factor(a, b), ZERO, flush(a * b))


@element
def fmul_n(a, b):
    """``a * b`` rounded to nearest with "(+/-)0 times anything is +0" (Inf and NaN too)."""
    return select(_zero_factor(a, b), ZERO, canon(a * b))


@element
def nonzero_mask(b):
    """int32 ``0`` where ``b`` is (+/-)0, else ``-1`` (all bits): the zero rule of a factor as a
    bit mask (computed once per draw for a program parameter)."""
    return select(b == ZERO, _IZERO, _IMINUS1)


@element
def fmul_n_rawm(a, b, m):
    """:func:`fmul_n_raw` with ``b``'s half of the zero rule given as ``m =
    nonzero_mask(b)``: the kernel's form when ``b`` is a program parameter (the same for
    every vertex; a bit-and with a loop-invariant mask instead of a per-vertex compare)."""
    return as_f32(as_i32(select(a == ZERO, ZERO, flush(a * b))) & m)


@element
def _finite(x):
    return abs(x) <= FLT_MAX


@element
def _trunc24(x):
    """float64 ``x`` truncated toward zero to 24 significant bits (exact; ``x`` normal)."""
    return as_f64(as_i64(x) & _KEEP24)


@element
def _rz_to_f32(t):
    """float64 with <= 24 significant bits -> float32; overflow saturates (round toward
    zero); below the normal range a signed zero (float32 conversion alone could round
    2^-126 - 2^-150 up to the normal 2^-126)."""
    t = select(t > _FLT_MAX64, _FLT_MAX64, select(t < _NEG_FLT_MAX64, _NEG_FLT_MAX64, t))
    t = select(abs(t) < _FLT_MIN64, t * _ZERO64, t)
    return f32(t)


@element
def fadd_z_raw(a, b):
    """``a + b`` rounded toward zero, exact: float64 TwoSum, then truncation to 24 bits; NaN
    bits unspecified (``fadd_z = canon(fadd_z_raw)``).

    A lane with an Inf or NaN operand keeps the IEEE result, which is exact. No result is a
    denormal (:func:`_rz_to_f32` flushes; Inf/NaN operands give Inf/NaN).
    """
    a64 = f64(a)
    b64 = f64(b)
    s = a64 + b64
    bb = s - a64
    err = (a64 - (s - bb)) + (b64 - bb)              # TwoSum: s + err == a + b exactly
    t = _trunc24(s)
    # s itself on the float32 grid but the exact sum a bit closer to zero: step one float32
    # toward zero (s*(1 - 2^-30) lies strictly between s and its float32 predecessor).
    down = (t == s) & (err != _ZERO64) & ((err < _ZERO64) != (s < _ZERO64))
    t = select(down, _trunc24(s - s * _TWOM30), t)
    return select(_finite(a) & _finite(b), _rz_to_f32(t), a + b)


@element
def fadd_z(a, b):
    """``a + b`` rounded toward zero, canonical."""
    return canon(fadd_z_raw(a, b))


@element
def _mul_z_core(a, b):
    # the float64 product is exact (24 + 24 bits < 53); Inf/NaN operands: the IEEE product
    exact = _rz_to_f32(_trunc24(f64(a) * f64(b)))
    return select(_finite(a) & _finite(b), exact, a * b)


@element
def fmul_z_raw(a, b):
    """``a * b`` rounded toward zero with the zero rule; NaN bits unspecified."""
    return select(_zero_factor(a, b), ZERO, _mul_z_core(a, b))


@element
def fmul_z(a, b):
    """``a * b`` rounded toward zero (exact through float64), with the zero rule of
    :func:`fmul_n`."""
    return select(_zero_factor(a, b), ZERO, canon(_mul_z_core(a, b)))


@element
def fmul_z_rawm(a, b, m):
    """:func:`fmul_z_raw` with ``m = nonzero_mask(b)`` (see :func:`fmul_n_rawm`)."""
    return as_f32(as_i32(select(a == ZERO, ZERO, _mul_z_core(a, b))) & m)


@element
def rcp_raw(x):
    """``1/x`` correctly rounded, a denormal quotient (``|x| > 2^126``) flushed; NaN bits
    unspecified."""
    return flush(ONE / x)


@element
def rcp(x):
    """RCP: ``1/x`` correctly rounded; RCP(+-0) = +-Inf, RCP(+-Inf) = +-0; a denormal
    quotient (``|x| > 2^126``) flushed to a signed zero."""
    return canon(ONE / x)


@element
def rsq_raw(x):
    """``float32(1.0 / sqrt(float64(|x|)))``; NaN bits unspecified. Never a denormal: |x| <=
    FLT_MAX gives at least 2^-64 (and no denormal x reaches it)."""
    return f32(_ONE64 / np.sqrt(f64(abs(x))))


@element
def rsq(x):
    """RSQ: ``float32(1.0 / sqrt(float64(|x|)))`` (double rounding < 1 ulp); RSQ(+-0) = +Inf,
    RSQ(+-Inf) = +0, RSQ(-4) = 0.5."""
    return canon(rsq_raw(x))


@element
def rcc(x):
    """VP1.1 RCC: RCP, then the magnitude clamped to [2^-64, 2^64] with the sign of
    Positive() (the sign bit: +0 positive, -0 negative); NaN stays ``+NaN``."""
    u = rcp(x)
    hi = select(u > RCC_MAX, RCC_MAX, select(u < RCC_MIN, RCC_MIN, u))
    lo = select(u < _NEG_RCC_MAX, _NEG_RCC_MAX, select(u > _NEG_RCC_MIN, _NEG_RCC_MIN, u))
    return select(as_i32(u) >= _IZERO, hi, lo)


@element
def vmin(t, u):
    """MIN as the RTL writes it: ``(t < u) ? t : u`` (IEEE ``<``)."""
    return select(t < u, t, u)


@element
def vmax(t, u):
    """MAX as the RTL writes it: ``(t >= u) ? t : u``."""
    return select(t >= u, t, u)


@element
def _order_key(x):
    """Integer key of the SLT/SGE order: -NaN < -Inf < ... < -0 < +0 < ... < +Inf < +NaN."""
    b = as_i32(x)
    m = b & _ABS_BITS
    m = select(m > _NAN_KEY, _NAN_KEY, m)
    return select(b < _IZERO, -m - _IONE, m)


@element
def slt(t, u):
    """SLT: 1.0 where ``t < u`` in the spec's non-IEEE order, else 0.0."""
    return select(_order_key(t) < _order_key(u), ONE, ZERO)


@element
def sge(t, u):
    """SGE: the complement of SLT."""
    return select(_order_key(t) < _order_key(u), ZERO, ONE)


@element
def absolute(t):
    """VP1.1 ABS as its RTL writes it: ``(t >= 0) ? t : -t`` (ABS(-0) = -0, ABS(NaN) flips)."""
    return select(t >= ZERO, t, -t)


@element
def arl(x):
    """ARL: ``A0.x = floor(x)`` (the floor EXP uses), clamped to [-64, 160]; NaN loads -64.
    Returns an int32."""
    f = np.floor(x)
    f = select(f != f, _ARL_MIN_F, f)
    f = select(f < _ARL_MIN_F, _ARL_MIN_F, select(f > _ARL_MAX_F, _ARL_MAX_F, f))
    return to_i32(f)


@element
def exp_appx(y):
    """APPX(y) ~ 2^y for y in [0, 1], float32 Horner (see ``EXP_COEFFS``)."""
    p = _E5 * y + _E4
    p = p * y + _E3
    p = p * y + _E2
    p = p * y + _E1
    p = p * y + _E0
    return ONE + y * p


@element
def log_appx(m):
    """APPX(m) ~ log2(m) for m in [1, 2), float32 Horner in s = m - 1 (see ``LOG_COEFFS``)."""
    s = m - ONE
    p = _L8 * s + _L7
    p = p * s + _L6
    p = p * s + _L5
    p = p * s + _L4
    p = p * s + _L3
    p = p * s + _L2
    p = p * s + _L1
    p = p * s + _L0
    return s * p


@element
def exp3(t):
    """EXP of a scalar: ``(2^floor(t), t - floor(t), 2^floor(t) * APPX(t - floor(t)))``.

    floor(t) < -126 (2^floor would be a denormal) or t = -Inf gives (0, 0, 0);
    floor(t) > 127 or +Inf gives (+Inf, 0, +Inf); NaN gives (+NaN, +NaN, +NaN). (w is 1.)
    """
    fl = np.floor(t)
    under = fl < _EXP_LO
    over = fl > _EXP_HI
    nan = t != t
    ok = (fl >= _EXP_LO) & (fl <= _EXP_HI)
    e = select(ok, fl, ZERO)
    x = as_f32((to_i32(e) + _BIAS) << 23)           # 2^e, exact
    y = select(ok, t, ZERO) - e
    z = x * exp_appx(y)
    x = select(under, ZERO, select(over, INF, select(nan, NAN, x)))
    y = select(under | over, ZERO, select(nan, NAN, y))
    z = select(under, ZERO, select(over, INF, select(nan, NAN, z)))
    return x, y, z


@element
def log3(t):
    """LOG of ``|t|``: ``(exponent, mantissa in [1, 2), exponent + APPX(mantissa))``.

    LOG(+-0) = (-Inf, 1, -Inf), LOG(+-Inf) = (+Inf, 1, +Inf), LOG(NaN) = (+NaN, +NaN, +NaN).
    A denormal reads as 0 (DAZ; none reaches an operation).
    """
    a = abs(t)
    b = as_i32(a)
    ex = to_f32((b >> 23) - _BIAS)
    mant = as_f32((b & _MANT_BITS) | _ONE_BITS)
    z = ex + log_appx(mant)
    zero = a < FLT_MIN
    inf = a == INF
    nan = a != a
    x = select(zero, NEG_INF, select(inf, INF, select(nan, NAN, ex)))
    y = select(zero | inf, ONE, select(nan, NAN, mant))
    z = select(zero, NEG_INF, select(inf, INF, select(nan, NAN, z)))
    return x, y, z


@element
def lit_y(x):
    """LIT's y: ``(x < 0) ? 0 : x`` (IEEE ``<``, as the RTL writes it: -0 stays -0)."""
    return select(x < ZERO, ZERO, x)


@element
def lit_z(x, y, w):
    """LIT's z: ``(x > 0) ? EXP_z(w *0 LOG_z(y')) : 0`` with w clamped to +-(128 - 1/256) and
    y' = (y < 0) ? 0 : y; the zero-rule multiply gives 0^0 = 1, 0^w = 0 for w > 0 and +Inf for
    w < 0. Exempt from the rounding mode."""
    w = select(w < _NEG_LIT_POWER_MAX, _NEG_LIT_POWER_MAX,
               select(w > LIT_POWER_MAX, LIT_POWER_MAX, w))
    y = select(y < ZERO, ZERO, y)
    power = exp3(fmul_n(w, log3(y)[2]))[2]
    return select(x > ZERO, power, ZERO)


# ---------------------------------------------------------------------------------------------
# The table
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Operation:
    """What one opcode reads and writes.

    Attributes
    ----------
    opcode : str
    arity : int
        Number of source operands.
    scalar : bool
        Each source is one component (the parser requires a replicated swizzle such as ``.x``).
    results : tuple of 4 terms
        Destination components x, y, z, w (``None`` where the destination has no such
        component: ARL writes A0.x only).
    destination : str
        ``"register"`` (R, o, VSP c[]) or ``"address"`` (A0.x, an int32).
    negate : bool
        Source negation applies (VP1.1 ABS: the RTL applies none).
    """

    opcode: str
    arity: int
    scalar: bool
    results: tuple
    destination: str = "register"
    negate: bool = True


#: The float32 ``+`` and ``*`` of each rounding mode (``"add"`` / ``"mul"`` in terms).
ARITHMETIC = {"nearest": {"add": fadd_n, "mul": fmul_n}, "zero": {"add": fadd_z, "mul": fmul_z}}
CONSTANTS = {"ZERO": ZERO, "ONE": ONE}
_ONE_T = Const("ONE")


def _add(a, b):
    return Call("add", (a, b))


def _mul(a, b):
    return Call("mul", (a, b))


def _dot(n: int, t: int = 0, u: int = 1):
    """``((t.x*u.x + t.y*u.y) + t.z*u.z) [+ t.w*u.w]``: the RTL's order."""
    e = _add(_mul(Src(t, 0), Src(u, 0)), _mul(Src(t, 1), Src(u, 1)))
    for c in range(2, n):
        e = _add(e, _mul(Src(t, c), Src(u, c)))
    return e


def _per_component(build) -> tuple:
    return tuple(build(c) for c in range(4))


def _same(term) -> tuple:
    return (term,) * 4


def _ops() -> dict:
    s0 = Src(0, 0)
    ops = [
        Operation("MOV", 1, False, _per_component(lambda c: Src(0, c))),
        Operation("MUL", 2, False, _per_component(lambda c: _mul(Src(0, c), Src(1, c)))),
        Operation("ADD", 2, False, _per_component(lambda c: _add(Src(0, c), Src(1, c)))),
        # SUB is t + (-u), which IEEE makes identical to t - u in both rounding modes
        Operation("SUB", 2, False, _per_component(lambda c: _add(Src(0, c), Call(neg, (Src(1, c),))))),
        # MAD = mul then add, two roundings (never fused)
        Operation("MAD", 3, False,
                  _per_component(lambda c: _add(_mul(Src(0, c), Src(1, c)), Src(2, c)))),
        Operation("MIN", 2, False, _per_component(lambda c: Call(vmin, (Src(0, c), Src(1, c))))),
        Operation("MAX", 2, False, _per_component(lambda c: Call(vmax, (Src(0, c), Src(1, c))))),
        Operation("SLT", 2, False, _per_component(lambda c: Call(slt, (Src(0, c), Src(1, c))))),
        Operation("SGE", 2, False, _per_component(lambda c: Call(sge, (Src(0, c), Src(1, c))))),
        Operation("ABS", 1, False, _per_component(lambda c: Call(absolute, (Src(0, c),))),
                  negate=False),
        Operation("DP3", 2, False, _same(_dot(3))),
        Operation("DP4", 2, False, _same(_dot(4))),
        # DPH adds u.w last and never reads t.w
        Operation("DPH", 2, False, _same(_add(_dot(3), Src(1, 3)))),
        Operation("DST", 2, False, (_ONE_T, _mul(Src(0, 1), Src(1, 1)), Src(0, 2), Src(1, 3))),
        Operation("LIT", 1, False, (_ONE_T, Call(lit_y, (s0,)),
                                    Call(lit_z, (s0, Src(0, 1), Src(0, 3))), _ONE_T)),
        Operation("RCP", 1, True, _same(Call(rcp, (s0,)))),
        Operation("RSQ", 1, True, _same(Call(rsq, (s0,)))),
        Operation("RCC", 1, True, _same(Call(rcc, (s0,)))),
        Operation("EXP", 1, True, (Call(exp3, (s0,), 0), Call(exp3, (s0,), 1),
                                   Call(exp3, (s0,), 2), _ONE_T)),
        Operation("LOG", 1, True, (Call(log3, (s0,), 0), Call(log3, (s0,), 1),
                                   Call(log3, (s0,), 2), _ONE_T)),
        Operation("ARL", 1, True, (Call(arl, (s0,)), None, None, None), destination="address"),
    ]
    return {op.opcode: op for op in ops}


@element
def neg(x):
    """Negation (flips the sign bit; of a NaN too)."""
    return -x


TABLE = _ops()

#: The operands of a term (``gpuemu.lang.terms.refs``; the interpreter's dead-code pass).
_refs = _terms.refs

#: Every element function a term may call, by the name generated kernels use.
ELEMENTS = {f.__name__: f for f in (
    fadd_n, fmul_n, fadd_z, fmul_z, rcp, rsq, rcc, vmin, vmax, slt, sge, absolute, arl,
    exp3, log3, lit_y, lit_z, neg, flush)}

# -- what the compiled kernel may use instead (same results, fewer instructions) --------------
#
# A NaN's sign and payload change no result of an arithmetic operation (its result is NaN,
# made +NaN, or a number that does not depend on them), so the kernel computes arithmetic
# with the ``*_raw`` forms, which skip the NaN canonicalisation, and applies
# :func:`nan_canon` only where NaN bits become visible: a store to an output, an operand of
# SLT/SGE/ABS (which read the sign), a selection (MIN, MAX, MOV, LIT's clamps) mixing such a
# value with one whose NaN bits are exact, a negated operand of anything but arithmetic.

#: Canonical function -> the same without NaN canonicalisation (``f == nan_canon(raw)``).
RAW = {fadd_n: fadd_n_raw, fmul_n: fmul_n_raw, fadd_z: fadd_z_raw, fmul_z: fmul_z_raw,
       rcp: rcp_raw, rsq: rsq_raw}
#: Multiplications -> their raw form taking the second factor's zero rule as a bit mask
#: (``fmul_n_raw(a, b) == fmul_n_rawm(a, b, nonzero_mask(b))``).
MASKED = {fmul_n: fmul_n_rawm, fmul_z: fmul_z_rawm}
#: Functions whose result (after :func:`nan_canon`) does not depend on the sign or payload
#: of a NaN operand (the operand's NaN-ness and its other values are what count).
PAYLOAD_BLIND = frozenset((fadd_n, fmul_n, fadd_z, fmul_z, rcp, rsq, rcc, exp3, log3, lit_z,
                           arl))
#: Functions whose result is one of their operands or a constant (never a new NaN).
SELECTIONS = frozenset((vmin, vmax, lit_y))
#: Functions whose results are canonical whatever their operands' NaN bits.
CANONICAL_RESULTS = frozenset((rcc, exp3, log3, lit_z, slt, sge))
#: The functions a kernel may call in addition to :data:`ELEMENTS`.
KERNEL_ELEMENTS = {f.__name__: f for f in (
    *RAW.values(), *MASKED.values(), nan_canon, nonzero_mask)}


def terms_for(opcode: str, want) -> dict:
    """``{component: term}`` of ``opcode`` for the destination components ``want``."""
    res = TABLE[opcode].results
    return {c: res[c] for c in sorted(want) if res[c] is not None}


def source_components(opcode: str, k: int, result) -> frozenset:
    """Logical components (after swizzle, 0..3) of source ``k`` that the operation reads to
    produce the ``result`` components (0..3) of its destination."""
    refs: set = set()
    for term in terms_for(opcode, result).values():
        _terms.refs(term, refs)
    return frozenset(r.comp for r in refs if r.k == k)


def evaluate(term, sources, rounding: str = "nearest", memo: dict | None = None):
    """The value of ``term`` (arrays in, arrays out: the interpreter's evaluation).

    Parameters
    ----------
    term : Src, Const or Call
    sources : sequence of per-component sequences
        ``sources[k][c]``: component c of source k (float32 arrays, broadcastable).
    rounding : {"nearest", "zero"}
    memo : dict, optional
        Shared between the components of one instruction, so that a call they share (DP4's
        sum, EXP's tuple) is evaluated once.
    """
    return _terms.evaluate(term, sources, CONSTANTS, ARITHMETIC[rounding].__getitem__, memo)
