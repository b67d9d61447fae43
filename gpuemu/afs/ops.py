"""Per-element float32 semantics of ATI_fragment_shader (AFS Tables 3.21-3.24).

Every function works on NumPy float32 arrays (the interpreter) and, compiled with
``numba.njit``, on float32 scalars (the generated kernels): both executors perform the same
IEEE float32 operations in the same order. The selects have a scalar twin because
``np.where`` is an array function.
"""
from __future__ import annotations

import numpy as np

from ..runtime.quantizers import quantize12, quantize12_scalar

__all__ = [
    "F0", "F1", "arg_comp", "arg_bias", "arg_2x", "arg_neg", "op_mov", "op_add", "op_sub",
    "op_mul", "op_mad", "op_lerp", "op_cnd", "op_cnd0_ge", "op_cnd0_gt", "op_dot2add",
    "op_dot3", "op_dot4", "dst_scale", "saturate", "range_clamp", "quantize12",
    "quantize12_scalar", "RANGE",
]

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F2 = np.float32(2.0)
FH = np.float32(0.5)
RANGE = np.float32(8.0)       # the internal range [-8, 8] (AFS Table 3.22 note)
FMR = np.float32(-8.0)


# Argument modifiers, applied in the order COMP, BIAS, 2X, NEGATE (AFS Table 3.24).
def arg_comp(x):
    return F1 - x


def arg_bias(x):
    return x - FH


def arg_2x(x):
    return F2 * x


def arg_neg(x):
    return -x


# Operations (AFS Table 3.21), per component.
def op_mov(a):
    return a


def op_add(a, b):
    return a + b


def op_sub(a, b):
    return a - b


def op_mul(a, b):
    return a * b


def op_mad(a, b, c):
    return a * b + c


def op_lerp(a, b, c):
    return a * b + (F1 - a) * c


def op_cnd(a, b, c):
    """CND: (a3 > 0.5) ? a1 : a2 (strictly greater)."""
    return np.where(c > FH, a, b)


def op_cnd_s(a, b, c):
    return a if c > FH else b


def op_cnd0_ge(a, b, c):
    """CND0 since AFS rev 1.3: (a3 >= 0) ? a1 : a2, so -0.0 selects a1."""
    return np.where(c >= F0, a, b)


def op_cnd0_ge_s(a, b, c):
    return a if c >= F0 else b


def op_cnd0_gt(a, b, c):
    """CND0 before rev 1.3 (and on the Weiler slides): (a3 > 0) ? a1 : a2."""
    return np.where(c > F0, a, b)


def op_cnd0_gt_s(a, b, c):
    return a if c > F0 else b


def op_dot2add(ar, ag, br, bg, cb):
    """DOT2_ADD: a1.r*a2.r + a1.g*a2.g + a3.b (the spec's a3.b, FAITHFULNESS 91i)."""
    return ar * br + ag * bg + cb


def op_dot3(ar, ag, ab, br, bg, bb):
    return ar * br + ag * bg + ab * bb


def op_dot4(ar, ag, ab, aa, br, bg, bb, ba):
    return ar * br + ag * bg + ab * bb + aa * ba


# Destination (AFS Table 3.22): scale, then optional saturate, then the [-8, 8] range.
def dst_scale(x, s):
    return x * s


def saturate(x):
    # "+ F0" turns -0 into +0: np.maximum and Numba's differ on which zero a tie returns.
    return np.minimum(np.maximum(x, F0) + F0, F1)


def range_clamp(x):
    return np.minimum(np.maximum(x, FMR), RANGE)
