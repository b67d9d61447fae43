"""Element functions: one body for NumPy arrays and for Numba scalars.

An *element function* is an ordinary Python function decorated with :func:`element`
(``numba.extending.register_jitable``). Called from Python on float32 NumPy arrays it computes
element-wise with NumPy; referenced from a ``numba.njit`` kernel it is compiled from the same
source for float32 scalars (and LLVM inlines it). The same body gives the same float32 bits
both ways as long as it uses only

* ``+ - * /``, comparisons, ``abs``, ``np.floor``, ``np.sqrt`` (IEEE, correctly rounded in NumPy
  and in LLVM; no libm transcendental), ``&`` / ``|`` on comparison results, float32 / int32
  constants (module-level ``np.float32`` / ``np.int32`` values: a Python float literal would be
  float64 in Numba), and
* the primitives below, the only functions with two bindings: an array binding (the Python
  function itself) and a scalar binding (a ``numba.extending.overload``):

  ======================  ===========================================  =========================
  primitive               array binding                                scalar binding
  ======================  ===========================================  =========================
  ``select(c, a, b)``     ``np.where(c, a, b)``                        ``a if c else b`` (an
                                                                       LLVM select)
  ``f32(x)`` / ``f64(x)``  ``asarray(x, float32 / float64)``           ``np.float32(x)`` ...
  ``as_i32(x)``           float32 bits as int32 (``.view``)            bit cast
  ``as_f32(i)``           int32 bits as float32                        bit cast
  ``as_i64`` / ``as_f64``  the same for float64                        bit cast
  ``to_i32(x)``           ``astype(int32)`` (toward zero)              ``np.int32(x)``
  ``to_f32(i)``           ``astype(float32)``                          ``np.float32(i)``
  ``frexp32(x)``          ``np.frexp``: (float32 mantissa, exponent)   ``math.frexp``
  ``minimum(a, b)``       ``np.minimum``                               ``min(a, b)``
  ``maximum(a, b)``       ``np.maximum``                               ``max(a, b)``
  ``to_i64(x)``           ``astype(int64)`` (toward zero)              ``np.int64(x)``
  ``to_u8(x)``            ``astype(uint8)``                            ``np.uint8(x)``
  ======================  ===========================================  =========================

Language packages add their own primitives the same way (``gpuemu.vp.semantics.canon``: NaN
canonicalisation and denormal flushing, in place for arrays).

Avoid ``~``, ``not``, ``and``, ``or`` and ``if`` on values: they differ between arrays and
scalars (``~True == -2``) or are not element-wise; write :func:`select` chains instead, which
also keeps the compiled loops branch-free (vectorisable).

:class:`NoAliasPipeline` is the Numba compiler pipeline of generated lane loops whose array
arguments are distinct (fresh outputs, read-only inputs): it marks every array argument
``noalias`` so that LLVM vectorises loops with data-dependent reads (relative addressing).
"""
from __future__ import annotations

import math

import numpy as np
from numba import types
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import FunctionPass, register_pass
from numba.core.untyped_passes import TranslateByteCode
from numba.extending import overload, register_jitable

__all__ = ["element", "select", "f32", "f64", "as_i32", "as_f32", "as_i64", "as_f64", "to_i32",
           "to_f32", "frexp32", "minimum", "maximum", "to_i64", "to_u8", "NoAliasPipeline"]

#: Decorator of element functions (see the module docstring).
element = register_jitable


def _scalar(*tys) -> bool:
    return all(isinstance(t, (types.Number, types.Boolean)) for t in tys)


def select(cond, a, b):
    """``a`` where ``cond`` else ``b``, element-wise."""
    return np.where(cond, a, b)


@overload(select)
def _select_scalar(cond, a, b):
    if _scalar(cond, a, b):
        def impl(cond, a, b):
            return a if cond else b
        return impl
    return None


def f32(x):
    """Round to float32 (nearest)."""
    return np.asarray(x, np.float32)


@overload(f32)
def _f32_scalar(x):
    if _scalar(x):
        return lambda x: np.float32(x)
    return None


def f64(x):
    """Convert to float64 (exact from float32)."""
    return np.asarray(x, np.float64)


@overload(f64)
def _f64_scalar(x):
    if _scalar(x):
        return lambda x: np.float64(x)
    return None


def as_i32(x):
    """The bits of float32 ``x`` as int32."""
    return np.asarray(x, np.float32).view(np.int32)


@overload(as_i32)
def _as_i32_scalar(x):
    if _scalar(x):
        return lambda x: np.float32(x).view(np.int32)
    return None


def as_f32(i):
    """int32 bits (or an integer that fits them) as float32."""
    return np.asarray(i).astype(np.int32, copy=False).view(np.float32)


@overload(as_f32)
def _as_f32_scalar(i):
    if _scalar(i):
        return lambda i: np.int32(i).view(np.float32)
    return None


def as_i64(x):
    """The bits of float64 ``x`` as int64."""
    return np.asarray(x, np.float64).view(np.int64)


@overload(as_i64)
def _as_i64_scalar(x):
    if _scalar(x):
        return lambda x: np.float64(x).view(np.int64)
    return None


def as_f64(i):
    """int64 bits as float64."""
    return np.asarray(i).astype(np.int64, copy=False).view(np.float64)


@overload(as_f64)
def _as_f64_scalar(i):
    if _scalar(i):
        return lambda i: np.int64(i).view(np.float64)
    return None


def to_i32(x):
    """float -> int32, toward zero (the value must fit)."""
    return np.asarray(x).astype(np.int32)


@overload(to_i32)
def _to_i32_scalar(x):
    if _scalar(x):
        return lambda x: np.int32(x)
    return None


def to_f32(i):
    """integer -> float32 (exact for |i| < 2^24)."""
    return np.asarray(i).astype(np.float32)


@overload(to_f32)
def _to_f32_scalar(i):
    if _scalar(i):
        return lambda i: np.float32(i)
    return None


def frexp32(x):
    """``x = m * 2**e`` with ``0.5 <= |m| < 1`` (exact, denormals included).

    Returns
    -------
    (m, e) : float32 mantissa, integer exponent
    """
    m, e = np.frexp(np.asarray(x, np.float32))
    return m.astype(np.float32), e


@overload(frexp32)
def _frexp32_scalar(x):
    if _scalar(x):
        def impl(x):
            m, e = math.frexp(np.float64(x))
            return np.float32(m), e
        return impl
    return None


def minimum(a, b):
    """The smaller of ``a`` and ``b``, element-wise (NaN-free operands: the bindings agree)."""
    return np.minimum(a, b)


@overload(minimum)
def _minimum_scalar(a, b):
    if _scalar(a, b):
        return lambda a, b: min(a, b)
    return None


def maximum(a, b):
    """The larger of ``a`` and ``b``, element-wise (NaN-free operands: the bindings agree)."""
    return np.maximum(a, b)


@overload(maximum)
def _maximum_scalar(a, b):
    if _scalar(a, b):
        return lambda a, b: max(a, b)
    return None


def to_i64(x):
    """float -> int64, toward zero (the value must fit)."""
    return np.asarray(x).astype(np.int64)


@overload(to_i64)
def _to_i64_scalar(x):
    if _scalar(x):
        return lambda x: np.int64(x)
    return None


def to_u8(x):
    """An integral value in [0, 255] -> uint8."""
    return np.asarray(x).astype(np.uint8)


@overload(to_u8)
def _to_u8_scalar(x):
    if _scalar(x):
        return lambda x: np.uint8(x)
    return None


@register_pass(mutates_CFG=False, analysis_only=False)
class _AssumeNoAlias(FunctionPass):
    """Sets ``flags.noalias``: Numba then gives every pointer argument LLVM's ``noalias``."""

    _name = "gpuemu_assume_noalias"

    def __init__(self):
        FunctionPass.__init__(self)

    def run_pass(self, state):
        state.flags.noalias = True
        return False


class NoAliasPipeline(CompilerBase):
    """Numba's nopython pipeline with the array arguments declared non-aliasing.

    Pass as ``numba.njit(pipeline_class=NoAliasPipeline)`` to kernels whose array arguments
    never share memory that the kernel writes (LLVM's ``noalias``: read-only arguments may
    overlap). Without it LLVM cannot vectorise a loop that reads through a data-dependent
    index (``c[A0.x + k]``) while it stores to other arrays.
    """

    def define_pipelines(self):
        pm = DefaultPassBuilder.define_nopython_pipeline(self.state)
        pm.add_pass_after(_AssumeNoAlias, TranslateByteCode)
        pm.finalize()
        return [pm]
