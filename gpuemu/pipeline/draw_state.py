"""A snapshot of what one draw needs: :class:`DrawState`.

:class:`gpuemu.Context` builds one from its state containers
(:meth:`gpuemu.api.draw_snapshot.DrawStateSnapshot._draw_state`) when a draw finds none, and
keeps it until a command changes the state; the pipeline driver
(:class:`gpuemu.pipeline.driver.PipelineDriver`) reads nothing else. The snapshot holds copies
of the mutable state (per-fragment operations, fog, texture environments, TexGen, matrices,
program parameters) and references to the objects a draw reads but does not copy (texture
objects, vertex program, fragment configuration).

Its stage keys are computed once per snapshot, not per draw:

* ``vertex_key``: the vertex stage's plan (program or fixed function, the outputs the fragment
  stage reads), computed when the snapshot is built, with the light setup;
* ``ops_key``: the per-fragment operations' code key (:func:`gpuemu.pipeline.fragment_ops.
  state_key`), computed when the snapshot is built;
* :meth:`DrawState.fused`: the fused engine's stage (the texture-shader plan, the combiner
  source, each sampler's static state, all inside the stage the configuration builds), its
  draw plan and the routine's key, built by the first fused draw of the snapshot and reused
  by every later one.

:data:`KEY_COMPUTATIONS` counts how often each is computed (tests check that repeated draws
of an unchanged state compute none).
"""
from __future__ import annotations

import collections
from dataclasses import dataclass, field

__all__ = ["DrawState", "KEY_COMPUTATIONS"]

#: How many times each stage key was computed: "vertex", "ops", "fused" (stage, plan and
#: routine key of the fused engine).
KEY_COMPUTATIONS: collections.Counter = collections.Counter()


@dataclass(frozen=True, eq=False)
class DrawState:
    """The state of one draw, frozen (fields are never reassigned; the copies it holds are
    its own). Built by the context; see the module docstring for the keys."""

    # ---- the context's configuration
    width: int
    height: int
    subpixel_bits: int
    guard_band: float
    #: The stage-at-a-time engine ("numba" or "numpy") and whether the fused one is tried.
    staged_engine: str
    fused_engine: bool
    capture_fragments: bool
    #: The enabled caps (a copy).
    enables: frozenset

    # ---- vertex stage
    vp_mode: bool
    #: The bound vertex program (gpuemu.vp) when it is valid, else None.
    program: object
    params: object                 # float32 (96, 4) copy of c[]
    modelview: object              # float32 (4, 4) tops of the stacks (copies)
    projection: object
    texture_matrices: tuple
    texgen: tuple                  # TexGenState copies per unit
    #: lighting.LightingSetup of the enabled lights (None without LIGHTING in fixed-function
    #: mode).
    light_setup: object
    two_side: bool
    #: What the fragment stage reads: the primary (and secondary) colors, the vertex outputs
    #: interpolated (with BFC0/BFC1 for two-sided colors), whether the fog coordinate is.
    cols: tuple
    names: tuple
    need_fog: bool
    vertex_key: tuple

    # ---- rasterization
    viewport: tuple
    depth_range: tuple
    cull_face: int
    front_face: int
    shade_model: int
    polygon_mode: dict
    polygon_offset: object         # PolygonOffsetState copy
    polygon_stipple: object        # bool (32, 32)
    line_stipple: tuple
    line_width: float
    point_size: float
    point_size_min: float
    point_size_max: float
    point_attenuation: tuple
    max_point_size: float
    max_line_width: float

    # ---- texturing and fragment shading
    tex_units: tuple               # TexUnitState copies
    fog: object                    # FogState copy
    #: unit -> Texture of the enabled conventional target; (unit, target) -> Texture.
    active_textures: dict
    bound_targets: dict
    #: The fragment configuration (None: conventional texenv) and what it implies.
    shader: object
    keeps_color_sum_and_fog: bool
    color_sum_applies: bool
    used_tex: tuple

    # ---- per-fragment operations
    ops: object                    # FragmentOpsState copy, validated
    ops_key: tuple
    early_depth: bool
    #: FRAGMENT_PROGRAM_ARB is enabled but the bound program object holds no valid program.
    invalid_fragment_program: bool

    #: Values derived by the first draw that needs them (the fused engine's stage and plan).
    derived: dict = field(default_factory=dict)

    def fused(self, build):
        """The fused engine's (stage, ops key, plan, ops lane, plan key) for this state:
        ``build()`` makes them at the first call (counted in :data:`KEY_COMPUTATIONS`), later
        calls return them. A :class:`gpuemu.pipeline.fused.Unsupported` that ``build``
        raises is kept and raised again (the state's draws fall back without retrying)."""
        hit = self.derived.get("fused")
        if hit is None:
            KEY_COMPUTATIONS["fused"] += 1
            from .fused import Unsupported
            try:
                hit = ("ok", build())
            except Unsupported as exc:
                hit = ("unsupported", str(exc))
            self.derived["fused"] = hit
        if hit[0] == "unsupported":
            from .fused import Unsupported
            raise Unsupported(hit[1])
        return hit[1]
