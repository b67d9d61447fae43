"""NV_register_combiners operations, each defined once (RC 3.8.12, FAITHFULNESS 54-60).

The layout of :mod:`gpuemu.vp.semantics`, read by every engine (the NumPy interpreter
:mod:`gpuemu.rc.interpreter`, the generated kernels of :mod:`gpuemu.rc.compiler` and the
fused engine's texture-shader + combiners lane, which inlines them):

* **Element functions** (:func:`gpuemu._elementwise.element`): the float32 meaning of one
  channel, one body for NumPy arrays and for Numba scalars. The primitives with two bindings
  are :func:`~gpuemu._elementwise.select` and :func:`quantize9` (the register precision's
  rounding, computed in float64 where it is exact).
* **The tables**, each row what one part of a combiner reads and writes, as
  :mod:`gpuemu.lang.terms` terms over ``Src(k, c)`` (channel c, 0..3, of operand k):

  - :data:`INPUT_MAPPINGS`: the input mappings (RC Table 4), one element function each;
    :func:`variable_term` applies one.
  - :data:`PORTION`: the portion functions of a general combiner (RC 3.8.12.2): the
    ``"product"`` (A*B) and ``"dot"`` (A.B, RGB portion only) of two variables, the
    ``"sum"`` (AB + CD) and ``"mux"`` (spare0.a < 0.5 ? AB : CD) of the two products; four
    channel terms each (r, g, b, a; None where the portion cannot compute it).
  - :data:`OUTPUT`: the output scale and bias, ``clamp((x + bias) * scale, -1, 1)``, over
    the value, the bias and the scale, and the register store; :data:`LOAD` the register
    load.
  - :data:`FINAL`: the parts of the final combiner (RC 3.8.12.3): ``"final_product"``
    (E*F), ``"color_sum"`` / ``"color_sum_clamped"`` (spare0 + secondary color), ``"rgb"``
    (min(A*B + (1-A)*C + D, 1)) and ``"alpha"`` (G), stored.

  ``"store"`` is the register store of the precision (:func:`resolver`: ``quantize9`` in
  hardware precision, the identity in float precision).

Adding an input mapping or a portion function: one row (and an element function if the
existing ones do not compose to it), its name in :mod:`gpuemu.rc.ir` for the parser, and tests
(``tests/gpuemu/rc/test_semantics.py`` runs every row through both engines).

Constants are float32 so that no operation is promoted to float64 (except the store, exact in
float64). ``np.maximum`` returns its second operand on a tie of -0 and +0, Numba's its first;
adding +0 after every ``max(e, 0)`` turns -0 into +0 so both engines give the same bits.
"""
from __future__ import annotations

import numpy as np
from numba.extending import overload

from .._elementwise import element, select
from ..lang.terms import Call, Const, Src
from ..runtime import quantizers as _q
from . import ir

__all__ = [
    "F0", "F1", "unsigned_identity", "unsigned_invert", "expand_normal", "expand_negate",
    "half_bias_normal", "half_bias_negate", "signed_identity", "signed_negate", "load_clamp",
    "output_clamp", "mux_select", "color_sum", "final_rgb", "mul", "add", "dot3",
    "quantize9", "INPUT_MAPPINGS", "PORTION", "OUTPUT", "LOAD", "FINAL", "CONSTANTS",
    "ELEMENTS", "resolver", "element_name", "variable_term",
]

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F2 = np.float32(2.0)
FH = np.float32(0.5)
FM1 = np.float32(-1.0)


# ---------------------------------------------------------------------------------------------
# The primitive with two bindings: the register precision's store
# ---------------------------------------------------------------------------------------------

def quantize9(x):
    """:func:`gpuemu.runtime.quantizers.quantize9` (array binding; scalar binding in kernels:
    ``quantize9_scalar``, the same float64 operations)."""
    return _q.quantize9(x)


_quantize9_scalar = element(_q.quantize9_scalar)


@overload(quantize9)
def _quantize9_overload(x):
    return lambda x: _quantize9_scalar(x)


# ---------------------------------------------------------------------------------------------
# Element functions
# ---------------------------------------------------------------------------------------------

# RC Table 4. Every unsigned, expand and half-bias mapping clamps negatives to 0 first.
@element
def unsigned_identity(e):
    return np.maximum(e, F0) + F0


@element
def unsigned_invert(e):
    return F1 - np.minimum((np.maximum(e, F0) + F0), F1)


@element
def expand_normal(e):
    return F2 * (np.maximum(e, F0) + F0) - F1


@element
def expand_negate(e):
    return -(F2 * (np.maximum(e, F0) + F0)) + F1


@element
def half_bias_normal(e):
    return (np.maximum(e, F0) + F0) - FH


@element
def half_bias_negate(e):
    return -(np.maximum(e, F0) + F0) + FH


@element
def signed_identity(e):
    return e


@element
def signed_negate(e):
    return -e


@element
def load_clamp(x):
    """Registers hold values in [-1, 1] (RC 3.8.12); inputs are clamped when loaded."""
    return np.minimum(np.maximum(x, FM1), F1)


@element
def mul(a, b):
    """A*B of a general combiner (component-wise) and E*F of the final combiner."""
    return a * b


@element
def add(a, b):
    """AB + CD (the sum output without muxSum)."""
    return a + b


@element
def dot3(a0, a1, a2, b0, b1, b2):
    """A.B (abDotProduct / cdDotProduct): ``a0*b0 + a1*b1 + a2*b2`` in that order."""
    return a0 * b0 + a1 * b1 + a2 * b2


@element
def mux_select(spare0_alpha, ab, cd):
    """muxSum: (spare0.a < 0.5) ? AB : CD, so spare0.a >= 0.5 picks CD, negative picks AB."""
    return select(spare0_alpha < FH, ab, cd)


@element
def output_clamp(x, bias, scale):
    """General combiner output: clamp((x + bias) * scale, -1, 1); bias before scale."""
    return np.minimum(np.maximum((x + bias) * scale, FM1), F1)


@element
def color_sum(spare0, secondary, clamp):
    """SPARE0_PLUS_SECONDARY_COLOR_NV: max(0, spare0) + max(0, csec), clamped iff
    COLOR_SUM_CLAMP_NV (``clamp``, a constant of the configuration)."""
    s = (np.maximum(spare0, F0) + F0) + (np.maximum(secondary, F0) + F0)
    return np.minimum(s, F1) if clamp else s


@element
def final_rgb(a, b, c, d):
    """Final combiner RGB: min(A*B + (1-A)*C + D, 1) in that order of operations."""
    return np.minimum(a * b + (F1 - a) * c + d, F1)


# ---------------------------------------------------------------------------------------------
# The tables
# ---------------------------------------------------------------------------------------------

_X = Src(0, 0)
_MAPPING_FNS = (unsigned_identity, unsigned_invert, expand_normal, expand_negate,
                half_bias_normal, half_bias_negate, signed_identity, signed_negate)
#: Input mapping (RC Table 4) -> the variable's channel from the register channel Src(0, 0).
INPUT_MAPPINGS = {f.__name__: Call(f, (_X,)) for f in _MAPPING_FNS}


def _store(term):
    return Call("store", (term,))


def _pc(fn, *operands) -> tuple:
    return tuple(Call(fn, tuple(Src(k, c) for k in operands)) for c in range(4))


_DOT = Call(dot3, tuple(Src(k, c) for k in (0, 1) for c in range(3)))

#: The portion functions: name -> channel terms (r, g, b, a). ``"product"`` and ``"dot"``
#: read the two variables (Src(0, c), Src(1, c)); ``"sum"`` and ``"mux"`` the products AB and
#: CD (Src(0, c), Src(1, c)) and, for ``"mux"``, spare0.a (Src(2, 3)).
PORTION = {
    "product": _pc(mul, 0, 1),
    "dot": (_DOT, _DOT, _DOT, None),
    "sum": _pc(add, 0, 1),
    "mux": tuple(Call(mux_select, (Src(2, 3), Src(0, c), Src(1, c))) for c in range(4)),
}

#: A general combiner output: the value x (Src(0, 0)), the bias (Src(1, 0)) and the scale
#: (Src(2, 0)) -> the register write.
OUTPUT = _store(Call(output_clamp, (_X, Src(1, 0), Src(2, 0))))

#: The register load of a supplied register channel Src(0, 0).
LOAD = _store(Call(load_clamp, (_X,)))

#: The final combiner's parts; operands: E, F / spare0, secondary color / A, B, C, D / G,
#: each channel c of operand k as Src(k, c).
FINAL = {
    "final_product": tuple(_store(t) for t in _pc(mul, 0, 1)[:3]),
    "color_sum": tuple(_store(Call(color_sum, (Src(0, c), Src(1, c), Const("False"))))
                       for c in range(3)),
    "color_sum_clamped": tuple(_store(Call(color_sum, (Src(0, c), Src(1, c), Const("True"))))
                               for c in range(3)),
    "rgb": tuple(_store(Call(final_rgb, tuple(Src(k, c) for k in range(4)))) for c in range(3)),
    "alpha": (_store(Src(0, 3)),),
}

#: Constants a term may name (``True`` / ``False``: COLOR_SUM_CLAMP_NV, printed as literals).
CONSTANTS = {"F0": F0, "F1": F1, "True": True, "False": False}

#: Every function a term may call, by the name generated kernels use (``m_<mapping>``,
#: ``rc_<function>``: the fused engine binds the texture shader's names beside them).
ELEMENTS = {**{"m_" + f.__name__: f for f in _MAPPING_FNS},
            **{"rc_" + f.__name__: f for f in (load_clamp, mul, add, dot3, mux_select,
                                               output_clamp, color_sum, final_rgb, quantize9)}}
_NAMES = {id(f): name for name, f in ELEMENTS.items()}


def resolver(hardware: bool):
    """``resolve(name)`` for :func:`gpuemu.lang.terms.evaluate`: ``"store"`` by the
    precision (None: the identity)."""
    bound = {"store": quantize9 if hardware else None}
    return bound.__getitem__


def element_name(hardware: bool):
    """``name(fn)`` for :func:`gpuemu.lang.terms.render` (``"store"`` as :func:`resolver`)."""
    resolve = resolver(hardware)

    def name(fn):
        if isinstance(fn, str):
            fn = resolve(fn)
            if fn is None:
                return None
        return _NAMES[id(fn)]
    return name


def variable_term(inp: ir.Input):
    """A variable's channel from the selected register channel Src(0, 0): its input
    mapping (:data:`INPUT_MAPPINGS`)."""
    return INPUT_MAPPINGS[inp.mapping]
