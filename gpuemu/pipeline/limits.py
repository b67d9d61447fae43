"""Implementation limits of the emulated GL and the vertex attribute numbers, shared by the
GL API (:mod:`gpuemu.api`) and the pipeline driver (:mod:`gpuemu.pipeline.driver`)."""
from __future__ import annotations

__all__ = ["ENGINES", "MAX_TEXTURE_UNITS", "MAX_TEXTURE_IMAGE_UNITS", "NUM_ATTRIBS",
           "NUM_PARAMS", "MAX_TEXTURE_LOD_BIAS", "A_POS", "A_WEIGHT", "A_NORMAL", "A_COLOR",
           "A_SECONDARY", "A_FOG", "A_TEX0"]

#: The engines: "fused" (one generated routine per draw state, the default), "numba" (the
#: staged engine's compiled kernels), "numpy" (the staged reference interpreter).
ENGINES = ("fused", "numba", "numpy")
MAX_TEXTURE_UNITS = 8
#: MAX_TEXTURE_IMAGE_UNITS_ARB (ARB_fragment_program; 16 like the Radeon 9700): texture objects
#: can be bound on units 0..15 for fragment programs, while the fixed-function texture state
#: (enables, TexEnv, texture matrices, coordinates) exists for the first MAX_TEXTURE_UNITS.
MAX_TEXTURE_IMAGE_UNITS = 16
NUM_ATTRIBS = 16
NUM_PARAMS = 96
#: MAX_TEXTURE_LOD_BIAS (GL 1.4 §3.8.8); 4 is the spec's minimum maximum.
MAX_TEXTURE_LOD_BIAS = 4.0

# Vertex attribute numbers (NV_vertex_program Table X.2), shared by the conventional state.
A_POS, A_WEIGHT, A_NORMAL, A_COLOR, A_SECONDARY, A_FOG, A_TEX0 = 0, 1, 2, 3, 4, 5, 8
