"""Per-element float32 semantics of ATI_fragment_shader (AFS Tables 3.21-3.24) by name.

Nothing is defined here: every operation is written once in :mod:`gpuemu.afs.semantics`
(element functions: one body for NumPy arrays and Numba scalars). The ``*_s`` names of the
selects are kept as aliases of the same element functions (they were scalar twins before the
table).
"""
from __future__ import annotations

from ..runtime.quantizers import quantize12, quantize12_scalar
from .semantics import (F0, F1, RANGE, arg_2x, arg_bias, arg_comp, arg_neg, dst_scale,
                        op_add, op_cnd, op_cnd0_ge, op_cnd0_gt, op_dot2add, op_dot3, op_dot4,
                        op_lerp, op_mad, op_mov, op_mul, op_sub, range_clamp, saturate)

__all__ = [
    "F0", "F1", "arg_comp", "arg_bias", "arg_2x", "arg_neg", "op_mov", "op_add", "op_sub",
    "op_mul", "op_mad", "op_lerp", "op_cnd", "op_cnd0_ge", "op_cnd0_gt", "op_dot2add",
    "op_dot3", "op_dot4", "dst_scale", "saturate", "range_clamp", "quantize12",
    "quantize12_scalar", "RANGE",
]

op_cnd_s = op_cnd
op_cnd0_ge_s = op_cnd0_ge
op_cnd0_gt_s = op_cnd0_gt
