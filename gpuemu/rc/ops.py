"""Per-element float32 semantics of the register combiners (RC §3.8.12, FAITHFULNESS 54-59).

Every function works on NumPy float32 arrays (the interpreter) and, compiled with
``numba.njit``, on float32 scalars (the generated kernels), so the two executors perform the
same IEEE operations in the same order and cannot drift apart. Constants are float32 so that
no operation is promoted to float64 (except :func:`quantize9`, which is exact in float64).
"""
from __future__ import annotations

import numpy as np

from ..runtime.quantizers import quantize9, quantize9_scalar

__all__ = [
    "MAPPING_FUNCTIONS", "map_input", "output_clamp", "quantize9", "quantize9_scalar", "final_rgb",
    "color_sum", "mux_select", "load_clamp",
]

# np.maximum returns its second operand on a tie of -0 and +0, Numba's its first; adding +0
# after every max(e, 0) turns -0 into +0 so both executors give the same bits.
F0 = np.float32(0.0)
F1 = np.float32(1.0)
F2 = np.float32(2.0)
FH = np.float32(0.5)
FM1 = np.float32(-1.0)


# RC Table 4. Every unsigned, expand and half-bias mapping clamps negatives to 0 first.
def unsigned_identity(e):
    return (np.maximum(e, F0) + F0)


def unsigned_invert(e):
    return F1 - np.minimum((np.maximum(e, F0) + F0), F1)


def expand_normal(e):
    return F2 * (np.maximum(e, F0) + F0) - F1


def expand_negate(e):
    return -(F2 * (np.maximum(e, F0) + F0)) + F1


def half_bias_normal(e):
    return (np.maximum(e, F0) + F0) - FH


def half_bias_negate(e):
    return -(np.maximum(e, F0) + F0) + FH


def signed_identity(e):
    return e


def signed_negate(e):
    return -e


MAPPING_FUNCTIONS = {
    "unsigned_identity": unsigned_identity, "unsigned_invert": unsigned_invert,
    "expand_normal": expand_normal, "expand_negate": expand_negate,
    "half_bias_normal": half_bias_normal, "half_bias_negate": half_bias_negate,
    "signed_identity": signed_identity, "signed_negate": signed_negate,
}


def map_input(e, mapping: str):
    """Apply an input mapping (RC Table 4) to float32 values ``e`` (any shape)."""
    return MAPPING_FUNCTIONS[mapping](e)


def load_clamp(x):
    """Registers hold values in [-1, 1] (RC §3.8.12); inputs are clamped when loaded."""
    return np.minimum(np.maximum(x, FM1), F1)


def output_clamp(x, bias, scale):
    """General combiner output: clamp((x + bias) * scale, -1, 1); bias before scale."""
    return np.minimum(np.maximum((x + bias) * scale, FM1), F1)


def mux_select(spare0_alpha, ab, cd):
    """muxSum: (spare0.a < 0.5) ? AB : CD, so spare0.a >= 0.5 picks CD, negative picks AB."""
    return np.where(spare0_alpha < FH, ab, cd)


def mux_select_scalar(spare0_alpha, ab, cd):
    return ab if spare0_alpha < FH else cd


def color_sum(spare0, secondary, clamp):
    """SPARE0_PLUS_SECONDARY_COLOR_NV: max(0, spare0) + max(0, csec), clamped iff
    COLOR_SUM_CLAMP_NV."""
    s = (np.maximum(spare0, F0) + F0) + (np.maximum(secondary, F0) + F0)
    return np.minimum(s, F1) if clamp else s


def final_rgb(a, b, c, d):
    """Final combiner RGB: min(A*B + (1-A)*C + D, 1) in that order of operations."""
    return np.minimum(a * b + (F1 - a) * c + d, F1)
