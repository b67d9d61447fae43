"""Float32 arithmetic of the texture shader operations (NV_texture_shader 3.8.13.1, TS2) by
name.

Nothing is defined here: every operation is written once in :mod:`gpuemu.ts.semantics`
(element functions: one body for NumPy arrays and Numba float32 scalars, in the spec's
evaluation order).
"""
from __future__ import annotations

from .semantics import (F0, F1, F2, clamp01, cull_gequal, cull_less, depth_in_range,
                        depth_replace, dot3, expand_normal, offset_coord, offset_scale_factor,
                        project, reflect, signed_hilo_z)

__all__ = [
    "F0", "F1", "F2", "clamp01", "project", "dot3", "expand_normal", "signed_hilo_z",
    "offset_coord", "offset_scale_factor", "reflect", "depth_replace", "depth_in_range",
    "cull_less", "cull_gequal",
]
