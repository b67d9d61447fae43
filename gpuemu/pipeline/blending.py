"""Blend factors, blend equations, logic ops, stencil actions and the color formats' store
rules of the per-fragment operations, each defined once (GL 1.4 sections 4.1.5, 4.1.7, 4.1.10;
EXT_blend_minmax, EXT_blend_subtract; FAITHFULNESS 86).

Both executors of :mod:`gpuemu.pipeline.fragment_ops` and the fused engine read these tables:

* **Terms.** A blend factor and an equation are *terms*: a leaf names an operand of the
  channel ``ch`` being blended (``"S"``, ``"D"``, ``"C"``: the source, destination and
  constant color's component ``ch``; ``"SA"``, ``"DA"``, ``"CA"``: their alpha; ``"ZERO"``,
  ``"ONE"``: the float32 constants; in an equation ``"SF"`` / ``"DF"``: the source and
  destination factor), a node is ``(op, a, b)`` with ``op`` a key of :data:`OPS`.
  :func:`evaluate` computes a term on float32 arrays (the NumPy executor, the reference);
  :func:`print_term` prints it as the source text of one channel in a generated kernel (the
  staged Numba executor and the fused engine), after :func:`fold` has left out the products
  with a ZERO or ONE factor.
* **Primitives.** The float32 ``+ - *`` are the same operators on arrays and scalars;
  ``minimum`` / ``maximum`` and ``to_u8`` of :mod:`gpuemu._elementwise` are the only
  functions with two bindings (array: ``np.minimum`` / ``np.maximum`` / ``astype``; scalar:
  the builtin ``min`` / ``max``, ``np.uint8``).
* **Store rules.** :data:`COLOR_FORMATS` gives each framebuffer format whether it blends,
  whether it takes logic ops, whether its stored value is read through the ``k -> k / 255``
  table before blending, and the element function that clamps a blend result and converts it
  to the buffer's storage (:func:`clamp01`, :func:`store_unorm8`), called on arrays by the
  NumPy executor and compiled into the kernels from the same body.
* **Integer tables.** :data:`LOGIC_OP_SOURCE` (Table 4.2) and :data:`STENCIL_OP_SOURCE`
  (StencilOp) are source text over integers, evaluated on arrays by the NumPy executor
  (:func:`eval_integer`) and printed into the kernels.

Adding a blend factor: one :data:`FACTORS` entry (and its enumerant in :mod:`gpuemu.gl`);
an equation: one :data:`EQUATIONS` entry; a color format: one :data:`COLOR_FORMATS` entry
and its storage in :class:`~gpuemu.pipeline.framebuffer.Framebuffer`. The tests
(``tests/gpuemu/pipeline/test_blending.py``) check that both paths follow every row.
"""
from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np
from .. import gl
from .._elementwise import element, f64, maximum, minimum, select, to_u8

__all__ = ["ONE", "ZERO", "clamp01", "store_unorm8",
           "Factor", "Equation", "ColorFormat", "Op", "OPS", "FACTORS", "EQUATIONS",
           "COLOR_FORMATS", "LOGIC_OP_SOURCE", "STENCIL_OP_SOURCE", "SOURCE_ONLY_FACTORS",
           "blend_term", "fold", "evaluate", "print_term", "term_names", "eval_integer",
           "ELEMENTS"]

ONE = np.float32(1.0)
ZERO = np.float32(0.0)
_F255 = np.float64(255.0)
_HALF = np.float64(0.5)


# ------------------------------------------------------------------ store rules (section 4.1.7)
@element
def clamp01(v):
    """A blend result clamped to [0, 1], float32; NaN becomes 0 (the float32 buffer's store,
    and the incoming color's clamp in the fused engine)."""
    return select(v > ZERO, minimum(v, ONE), ZERO)


@element
def store_unorm8(v):
    """A blend result clamped to [0, 1] and rounded to the nearest k / 255 (half up), uint8
    ``k``: float32 ``v * 255`` is exact in float64, so this is the correctly rounded value."""
    return to_u8(np.floor(f64(clamp01(v)) * _F255 + _HALF))


#: The primitives and store rules under the names the generated kernels call them by (their
#: globals; prefixed where another lane has a ``clamp01`` of its own).
ELEMENTS = {"minimum": minimum, "maximum": maximum, "blend_clamp01": clamp01,
            "blend_store_unorm8": store_unorm8}


@dataclass(frozen=True)
class ColorFormat:
    """What the ordered stage does with one color buffer format."""

    name: str
    blends: bool          # blending applies (NV_float_buffer: it does not)
    logic_op: bool        # COLOR_LOGIC_OP applies (fixed-point buffers, section 4.1.10)
    unorm8: bool          # stored as uint8 k, read as float32 k / 255 before blending
    store: object         # element function: blend result -> stored value (None: no blend)

    @property
    def store_name(self) -> str:
        """The kernels' global name of :attr:`store` (a key of :data:`ELEMENTS`)."""
        return next(k for k, v in ELEMENTS.items() if v is self.store)


COLOR_FORMATS = {
    "rgba8": ColorFormat("rgba8", True, True, True, store_unorm8),
    "float32": ColorFormat("float32", True, False, False, clamp01),
    "float_nv": ColorFormat("float_nv", False, False, False, None),
}


# ------------------------------------------------------------------ terms
@dataclass(frozen=True)
class Op:
    """A binary operation of a term: its array/scalar function and its printed form."""

    fn: object
    src: str


OPS = {
    "+": Op(operator.add, "({a} + {b})"),
    "-": Op(operator.sub, "({a} - {b})"),
    "*": Op(operator.mul, "({a} * {b})"),
    "min": Op(minimum, "minimum({a}, {b})"),
    "max": Op(maximum, "maximum({a}, {b})"),
}


@dataclass(frozen=True)
class Factor:
    """A Table 4.1 blend factor: its term for the RGB channels and for alpha."""

    rgb: object
    alpha: object
    source_only: bool = False     # allowed as a source factor only


def _f(term, alpha=None, source_only=False) -> Factor:
    return Factor(term, term if alpha is None else alpha, source_only)


#: Table 4.1 (GL 1.4 imaging subset for the constant color factors).
FACTORS = {
    gl.ZERO: _f("ZERO"),
    gl.ONE: _f("ONE"),
    gl.SRC_COLOR: _f("S"),
    gl.ONE_MINUS_SRC_COLOR: _f(("-", "ONE", "S")),
    gl.DST_COLOR: _f("D"),
    gl.ONE_MINUS_DST_COLOR: _f(("-", "ONE", "D")),
    gl.SRC_ALPHA: _f("SA"),
    gl.ONE_MINUS_SRC_ALPHA: _f(("-", "ONE", "SA")),
    gl.DST_ALPHA: _f("DA"),
    gl.ONE_MINUS_DST_ALPHA: _f(("-", "ONE", "DA")),
    gl.CONSTANT_COLOR: _f("C"),
    gl.ONE_MINUS_CONSTANT_COLOR: _f(("-", "ONE", "C")),
    gl.CONSTANT_ALPHA: _f("CA"),
    gl.ONE_MINUS_CONSTANT_ALPHA: _f(("-", "ONE", "CA")),
    gl.SRC_ALPHA_SATURATE: _f(("min", "SA", ("-", "ONE", "DA")), "ONE", source_only=True),
}

#: The factors allowed only as source factors.
SOURCE_ONLY_FACTORS = tuple(f for f, row in FACTORS.items() if row.source_only)


@dataclass(frozen=True)
class Equation:
    """A BlendEquation mode: its term over S, D, SF, DF; ``factors`` False when it reads no
    factor (MIN, MAX: the state key then drops them)."""

    term: object
    factors: bool


#: BlendEquation (GL 1.4 imaging subset, EXT_blend_subtract, EXT_blend_minmax).
EQUATIONS = {
    gl.FUNC_ADD: Equation(("+", ("*", "S", "SF"), ("*", "D", "DF")), True),
    gl.FUNC_SUBTRACT: Equation(("-", ("*", "S", "SF"), ("*", "D", "DF")), True),
    gl.FUNC_REVERSE_SUBTRACT: Equation(("-", ("*", "D", "DF"), ("*", "S", "SF")), True),
    gl.MIN: Equation(("min", "S", "D"), False),
    gl.MAX: Equation(("max", "S", "D"), False),
}

_LEAVES = ("S", "D", "C", "SA", "DA", "CA", "ZERO", "ONE")


def blend_term(blend: tuple, ch: int):
    """The term of channel ``ch`` (3 = alpha) for the blend key ``(equation, src_rgb,
    dst_rgb, src_alpha, dst_alpha)``: the equation with its factors substituted."""
    eq, src_rgb, dst_rgb, src_a, dst_a = blend
    row = EQUATIONS[eq]
    if not row.factors:
        return row.term
    sf = FACTORS[src_a if ch == 3 else src_rgb]
    df = FACTORS[dst_a if ch == 3 else dst_rgb]
    sub = {"SF": sf.alpha if ch == 3 else sf.rgb, "DF": df.alpha if ch == 3 else df.rgb}

    def walk(t):
        if isinstance(t, tuple):
            return (t[0],) + tuple(walk(a) for a in t[1:])
        return sub.get(t, t)
    return walk(row.term)


def fold(term):
    """``term`` with the products by a ZERO or ONE factor folded: ``x * ONE`` -> ``x`` and
    ``x * ZERO`` -> ``ZERO``. The same bits as the full products for the finite,
    non-negative colors blending sees (``x * 1 == x``, ``x * 0 == +0``), with fewer loads."""
    if not isinstance(term, tuple):
        return term
    op, a, b = term[0], fold(term[1]), fold(term[2])
    if op == "*":
        if "ZERO" in (a, b):
            return "ZERO"
        if b == "ONE":
            return a
        if a == "ONE":
            return b
    return (op, a, b)


def evaluate(term, ch: int, s: np.ndarray, d: np.ndarray, cc: np.ndarray):
    """A term for channel ``ch`` on float32 arrays: ``s``, ``d`` (n, 4) source and
    destination colors, ``cc`` (4,) the clamped constant color. Returns float32 (n,)."""
    if isinstance(term, tuple):
        return OPS[term[0]].fn(evaluate(term[1], ch, s, d, cc),
                               evaluate(term[2], ch, s, d, cc))
    leaf = {"S": lambda: s[:, ch], "D": lambda: d[:, ch], "C": lambda: cc[ch],
            "SA": lambda: s[:, 3], "DA": lambda: d[:, 3], "CA": lambda: cc[3],
            "ZERO": lambda: ZERO, "ONE": lambda: ONE}[term]
    return leaf()


def _leaf_src(leaf: str, ch: int) -> str:
    if leaf in ("ZERO", "ONE"):
        return leaf
    c = 3 if len(leaf) == 2 else ch
    return f"{leaf[0].lower()}{c}"


def print_term(term, ch: int) -> str:
    """Source text of a term for channel ``ch`` over the locals ``s0..s3``, ``d0..d3``,
    ``c0..c3`` and the globals ``ONE``, ``ZERO``, ``minimum``, ``maximum``."""
    if isinstance(term, tuple):
        return OPS[term[0]].src.format(a=print_term(term[1], ch), b=print_term(term[2], ch))
    return _leaf_src(term, ch)


def term_names(term, ch: int) -> set:
    """The locals (``s0`` .. ``c3``) a term of channel ``ch`` reads."""
    if isinstance(term, tuple):
        return term_names(term[1], ch) | term_names(term[2], ch)
    return set() if term in ("ZERO", "ONE") else {_leaf_src(term, ch)}


# ------------------------------------------------------------------ integer tables
#: Table 4.2 as source text over the integer source s and destination d (the low 8 bits of
#: the result are stored); evaluated by both executors.
LOGIC_OP_SOURCE = {
    gl.CLEAR: "0 * s", gl.AND: "s & d", gl.AND_REVERSE: "s & ~d", gl.COPY: "s",
    gl.AND_INVERTED: "~s & d", gl.NOOP: "d", gl.XOR: "s ^ d", gl.OR: "s | d",
    gl.NOR: "~(s | d)", gl.EQUIV: "~(s ^ d)", gl.INVERT: "~d", gl.OR_REVERSE: "s | ~d",
    gl.COPY_INVERTED: "~s", gl.OR_INVERTED: "~s | d", gl.NAND: "~(s & d)",
    gl.SET: "0 * s + 255",
}

#: StencilOp actions (section 4.1.5, EXT_stencil_wrap) as source text over the stored value
#: s, the clamped reference ref and the largest value smax = 2^s - 1 (integers).
STENCIL_OP_SOURCE = {
    gl.ZERO: "0 * s", gl.REPLACE: "0 * s + ref", gl.INCR: "minimum(s + 1, smax)",
    gl.DECR: "maximum(s - 1, 0)", gl.INVERT: "~s & smax", gl.INCR_WRAP: "(s + 1) & smax",
    gl.DECR_WRAP: "(s - 1) & smax",
}


def eval_integer(expr: str, **env):
    """Evaluate a :data:`LOGIC_OP_SOURCE` / :data:`STENCIL_OP_SOURCE` entry on int64
    arrays (the same text the kernels compile, with the array primitives)."""
    return eval(expr, {"minimum": minimum, "maximum": maximum}, env)  # noqa: S307
