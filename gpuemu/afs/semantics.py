"""ATI_fragment_shader operations, each defined once (AFS Tables 3.20-3.24).

The layout of :mod:`gpuemu.vp.semantics`, read by every engine (the NumPy interpreter
:mod:`gpuemu.afs.interpreter`, the generated kernels of :mod:`gpuemu.afs.compiler` and the
fused engine's ATI lane, which inlines them):

* **Element functions** (:func:`gpuemu._elementwise.element`): the float32 meaning of one
  result component, one body for NumPy arrays and for Numba scalars. The primitives with two
  bindings are :func:`~gpuemu._elementwise.select` and :func:`quantize12` (the hardware
  precision's rounding, computed in float64 where it is exact).
* **The tables**, each row what one operation reads and writes, as
  :mod:`gpuemu.lang.terms` terms:

  - :data:`TABLE`: one :class:`Operation` per ALU opcode (Table 3.21): four result terms
    (r, g, b, a) over ``Src(k, c)``, channel c of argument k after replication and argument
    modifiers. A CND0 term calls ``"cnd0"``, resolved by the CND0 rule (:data:`CND0`).
  - :data:`ARG_MODIFIERS`: the argument modifiers in the order they apply (Table 3.24).
  - :data:`DST_STEPS`: the destination modifier (scale), saturation, the [-8, 8] range
    and the register store (Table 3.22), in order; :func:`destination_term` composes them.
  - :data:`ROUTE_SWIZZLES`: the three coordinates a routing instruction takes (Table 3.20);
    :data:`ROUTE_STORE` what it writes.

  ``"store"`` is the register store of the precision (:func:`resolver`: ``quantize12`` in
  hardware precision, the identity in float precision).

Adding an opcode: one :data:`TABLE` row (and an element function if the existing ones do not
compose to it), the mnemonic and arity in :mod:`gpuemu.afs.ir` for the parser, and tests
(``tests/gpuemu/afs/test_semantics.py`` checks the table against the parser's opcodes and runs
every row through both engines).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba.extending import overload

from .._elementwise import element, select
from ..lang.terms import Call, Const, Src
from ..runtime import quantizers as _q
from . import ir

__all__ = [
    "F0", "F1", "RANGE", "arg_comp", "arg_bias", "arg_2x", "arg_neg", "op_mov", "op_add",
    "op_sub", "op_mul", "op_mad", "op_lerp", "op_cnd", "op_cnd0_ge", "op_cnd0_gt",
    "op_dot2add", "op_dot3", "op_dot4", "dst_scale", "saturate", "range_clamp", "route_divide",
    "quantize12", "Operation", "TABLE", "ARG_MODIFIERS", "DST_STEPS", "ROUTE_SWIZZLES",
    "ROUTE_STORE", "CND0", "CONSTANTS", "ELEMENTS", "resolver", "element_name",
    "destination_term",
]

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F2 = np.float32(2.0)
FH = np.float32(0.5)
RANGE = np.float32(8.0)       # the internal range [-8, 8] (AFS Table 3.22 note)
FMR = np.float32(-8.0)


# ---------------------------------------------------------------------------------------------
# The primitive with two bindings: the hardware precision's store
# ---------------------------------------------------------------------------------------------

def quantize12(x):
    """:func:`gpuemu.runtime.quantizers.quantize12` (array binding; scalar binding in
    kernels: ``quantize12_scalar``, the same float64 operations)."""
    return _q.quantize12(x)


_quantize12_scalar = element(_q.quantize12_scalar)


@overload(quantize12)
def _quantize12_overload(x):
    return lambda x: _quantize12_scalar(x)


# ---------------------------------------------------------------------------------------------
# Element functions
# ---------------------------------------------------------------------------------------------

# Argument modifiers, applied in the order COMP, BIAS, 2X, NEGATE (AFS Table 3.24).
@element
def arg_comp(x):
    """COMP: ``1 - x``."""
    return F1 - x


@element
def arg_bias(x):
    """BIAS: ``x - 0.5``."""
    return x - FH


@element
def arg_2x(x):
    """2X: ``2 * x``."""
    return F2 * x


@element
def arg_neg(x):
    """NEGATE: ``-x``."""
    return -x


# Operations (AFS Table 3.21), per component.
@element
def op_mov(a):
    return a


@element
def op_add(a, b):
    return a + b


@element
def op_sub(a, b):
    return a - b


@element
def op_mul(a, b):
    return a * b


@element
def op_mad(a, b, c):
    """MAD: ``a*b + c``, two roundings (never fused)."""
    return a * b + c


@element
def op_lerp(a, b, c):
    """LERP: ``a*b + (1 - a)*c``."""
    return a * b + (F1 - a) * c


@element
def op_cnd(a, b, c):
    """CND: (a3 > 0.5) ? a1 : a2 (strictly greater)."""
    return select(c > FH, a, b)


@element
def op_cnd0_ge(a, b, c):
    """CND0 since AFS rev 1.3: (a3 >= 0) ? a1 : a2, so -0.0 selects a1."""
    return select(c >= F0, a, b)


@element
def op_cnd0_gt(a, b, c):
    """CND0 before rev 1.3 (and on the Weiler slides): (a3 > 0) ? a1 : a2."""
    return select(c > F0, a, b)


@element
def op_dot2add(ar, ag, br, bg, cb):
    """DOT2_ADD: a1.r*a2.r + a1.g*a2.g + a3.b (the spec's a3.b, FAITHFULNESS 91i)."""
    return ar * br + ag * bg + cb


@element
def op_dot3(ar, ag, ab, br, bg, bb):
    return ar * br + ag * bg + ab * bb


@element
def op_dot4(ar, ag, ab, aa, br, bg, bb, ba):
    return ar * br + ag * bg + ab * bb + aa * ba


# Destination (AFS Table 3.22): scale, then optional saturate, then the [-8, 8] range.
@element
def dst_scale(x, s):
    return x * s


@element
def saturate(x):
    """Clamp to [0, 1]; ``+ F0`` turns -0 into +0 (np.maximum and Numba's differ on which
    zero a tie returns)."""
    return np.minimum(np.maximum(x, F0) + F0, F1)


@element
def range_clamp(x):
    """The internal range: clamp to [-8, 8]."""
    return np.minimum(np.maximum(x, FMR), RANGE)


@element
def route_divide(a, b):
    """The projective division of the ``_dr`` / ``_dq`` routing swizzles."""
    return a / b


# ---------------------------------------------------------------------------------------------
# The tables
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Operation:
    """What one ALU opcode reads and writes (AFS Table 3.21).

    Attributes
    ----------
    opcode : str
    arity : int
    results : tuple of 4 terms
        Channels r, g, b, a over ``Src(k, c)`` (channel c of argument k after replication
        and modifiers).
    dot : bool
        One scalar for every channel; the alpha op of a pair whose opcode is a dot product
        takes the color op's value (it reads no arguments of its own).
    """

    opcode: str
    arity: int
    results: tuple
    dot: bool = False


def _pc(fn, arity: int) -> tuple:
    """Component-wise: channel c = fn(argument 0 channel c, argument 1 channel c, ...)."""
    return tuple(Call(fn, tuple(Src(k, c) for k in range(arity))) for c in range(4))


def _dot(fn, reads) -> tuple:
    return (Call(fn, tuple(Src(k, c) for k, c in reads)),) * 4


def _table() -> dict:
    rgb = ((0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2))
    ops = [
        Operation("MOV", 1, _pc(op_mov, 1)),
        Operation("ADD", 2, _pc(op_add, 2)),
        Operation("MUL", 2, _pc(op_mul, 2)),
        Operation("SUB", 2, _pc(op_sub, 2)),
        Operation("MAD", 3, _pc(op_mad, 3)),
        Operation("LERP", 3, _pc(op_lerp, 3)),
        Operation("CND", 3, _pc(op_cnd, 3)),
        Operation("CND0", 3, _pc("cnd0", 3)),
        Operation("DOT3", 2, _dot(op_dot3, rgb), dot=True),
        Operation("DOT4", 2, _dot(op_dot4, rgb[:3] + ((0, 3),) + rgb[3:] + ((1, 3),)),
                  dot=True),
        Operation("DOT2ADD", 3, _dot(op_dot2add, ((0, 0), (0, 1), (1, 0), (1, 1), (2, 2))),
                  dot=True),
    ]
    return {op.opcode: op for op in ops}


TABLE = _table()

#: The CND0 rule (``cnd0`` of the engines) -> the function a ``"cnd0"`` term calls.
CND0 = {"ge": op_cnd0_ge, "gt": op_cnd0_gt}

#: Argument modifiers: (flag of :class:`gpuemu.afs.ir.Arg`, element function), in the order
#: they apply (AFS Table 3.24).
ARG_MODIFIERS = (("comp", arg_comp), ("bias", arg_bias), ("x2", arg_2x), ("neg", arg_neg))

_X = Src(0, 0)


def _scale(mod: str):
    return Call(dst_scale, (_X, Const("S_" + mod)))


#: The destination steps, in order: (name, applies(mod, sat) -> bool, term of the value so
#: far ``Src(0, 0)``). ``mod`` is the destination modifier (:data:`gpuemu.afs.ir.DST_MODS`).
DST_STEPS = (
    ("scale", lambda mod, sat: mod != "none", _scale),
    ("saturate", lambda mod, sat: sat, lambda mod: Call(saturate, (_X,))),
    ("range", lambda mod, sat: True, lambda mod: Call(range_clamp, (_X,))),
    ("store", lambda mod, sat: True, lambda mod: Call("store", (_X,))),
)

#: What a routing instruction writes into each of the three channels: the value clamped to
#: the range and stored (the fourth channel is 0).
ROUTE_STORE = Call("store", (Call(range_clamp, (_X,)),))


def _div(a, b):
    return Call(route_divide, (a, b))


_S, _T, _R, _Q = (Src(0, c) for c in range(4))
#: The three coordinates s', t', r' each routing swizzle takes from (s, t, r, q) = Src(0, 0..3)
#: (AFS Table 3.20).
ROUTE_SWIZZLES = {
    "str": (_S, _T, _R),
    "stq": (_S, _T, _Q),
    "str_dr": (_div(_S, _R), _div(_T, _R), _div(Const("F1"), _R)),
    "stq_dq": (_div(_S, _Q), _div(_T, _Q), _div(Const("F1"), _Q)),
}

CONSTANTS = {"F0": F0, "F1": F1, **{"S_" + m: np.float32(s) for m, s in ir.DST_SCALE.items()}}

#: Every function a term may call, by the name generated kernels use.
ELEMENTS = {f.__name__: f for f in (
    arg_comp, arg_bias, arg_2x, arg_neg, op_mov, op_add, op_sub, op_mul, op_mad, op_lerp,
    op_cnd, op_cnd0_ge, op_cnd0_gt, op_dot2add, op_dot3, op_dot4, dst_scale, saturate,
    range_clamp, route_divide, quantize12)}
_NAMES = {id(f): name for name, f in ELEMENTS.items()}


def resolver(hardware: bool, cnd0: str):
    """``resolve(name)`` for :func:`gpuemu.lang.terms.evaluate`: ``"cnd0"`` by the CND0
    rule, ``"store"`` by the precision (None: the identity)."""
    bound = {"cnd0": CND0[cnd0], "store": quantize12 if hardware else None}
    return bound.__getitem__


def element_name(hardware: bool, cnd0: str):
    """``name(fn)`` for :func:`gpuemu.lang.terms.render` (strings resolved as
    :func:`resolver`)."""
    resolve = resolver(hardware, cnd0)

    def name(fn):
        if isinstance(fn, str):
            fn = resolve(fn)
            if fn is None:
                return None
        return _NAMES[id(fn)]
    return name


def destination_term(mod: str, sat: bool):
    """The term of a written channel, over ``Src(0, 0)`` (the operation's value): the
    :data:`DST_STEPS` that apply, composed in order."""
    term = _X
    for _, applies, step in DST_STEPS:
        if applies(mod, sat):
            term = _substitute(step(mod), term)
    return term


def _substitute(term, x):
    """``term`` with ``Src(0, 0)`` replaced by ``x``."""
    if term == _X:
        return x
    if isinstance(term, Call):
        return Call(term.fn, tuple(_substitute(a, x) for a in term.args), term.out)
    return term


def argument_term(a: ir.Arg, x):
    """The term of argument ``a``'s channel whose raw value is ``x``: :data:`ARG_MODIFIERS`
    that ``a`` sets, applied in order."""
    for flag, fn in ARG_MODIFIERS:
        if getattr(a, flag):
            x = Call(fn, (x,))
    return x
