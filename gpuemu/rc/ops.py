"""Per-element float32 semantics of the register combiners (RC 3.8.12) by name.

Nothing is defined here: every operation is written once in :mod:`gpuemu.rc.semantics`
(element functions: one body for NumPy arrays and Numba scalars). ``mux_select_scalar`` is
kept as an alias of the same element function (it was a scalar twin before the table).
"""
from __future__ import annotations

from ..runtime.quantizers import quantize9, quantize9_scalar
from ..lang.terms import evaluate
from .semantics import (CONSTANTS, F0, F1, INPUT_MAPPINGS, color_sum, expand_negate, expand_normal,
                        final_rgb, half_bias_negate, half_bias_normal, load_clamp, mux_select,
                        output_clamp, signed_identity, signed_negate, unsigned_identity,
                        unsigned_invert)

__all__ = [
    "MAPPING_FUNCTIONS", "map_input", "output_clamp", "quantize9", "quantize9_scalar", "final_rgb",
    "color_sum", "mux_select", "load_clamp",
]

MAPPING_FUNCTIONS = {name: term.fn for name, term in INPUT_MAPPINGS.items()}
mux_select_scalar = mux_select


def map_input(e, mapping: str):
    """Apply an input mapping (RC Table 4) to float32 values ``e`` (any shape)."""
    return evaluate(INPUT_MAPPINGS[mapping], [[e]], CONSTANTS)
