"""Back faces culled before the vertex stage, with GL's own facing test (``precull``).

Every cell's four faces are four triangles; with ``CullFace(BACK)`` the GL keeps the front
ones, about two per cell, after the vertex program has run on all twelve vertices. The
application knows which faces GL will cull when it can evaluate GL's facing test itself,
bit for bit, before drawing; it then submits only the others, and the vertex program runs
on half the vertices.

Why the test here is GL's test, exactly (docs/cell_projection.md, "Culling before the vertex
stage"):

1. **The clip coordinates.** GL's facing uses the window coordinates of ``o[HPOS]``.
   :func:`position_only` checks, with the vertex-program engine's own dead-code analysis
   (:func:`gpuemu.vp.interpreter.liveness`), that the instructions reaching ``o[HPOS]`` read
   no attribute but ``v[OPOS].xyz`` (celproj's programs: ``MOV R0.xyz, v[OPOS]; MOV R0.w,
   c[11].z; DP4 o[HPOS].x, c[0], R0; ...``). Then a vertex's ``o[HPOS]`` is a function of
   its position alone, and the twelve vertices of a cell share the four positions of its
   corners: the same program (:meth:`gpuemu.vp.VertexProgram.run`, ``outputs=["HPOS"]``:
   the same instructions, the engines bit-identical, dead-code elimination exact by
   construction) on the same float32 positions and the same ``c[]`` (read back with
   ``GetProgramParameterfvNV``, so the tracked matrix is GL's) gives the same bits, once per
   mesh point.
2. **Clipping.** GL (:func:`gpuemu.pipeline.geometry.clip_triangles`) passes a triangle
   unchanged when its three vertices lie inside all six planes (float32 ``g w +- x``,
   ``g w +- y``, ``w +- z`` with the context's guard band ``g``); a clipped triangle's facing
   is the area of its clipped polygon, and one wholly outside a plane is dropped (not
   culled). Only triangles wholly inside, by the same float32 distances
   (:func:`inside_view_volume`), are decided here; every other one (crossing or outside a
   plane, behind the eye in perspective, NaN or infinite positions) is submitted and GL
   decides it, so perspective and orthographic cameras are the same case.
3. **Facing.** For a triangle passed unchanged, GL computes the window coordinates per vertex
   (:func:`geometry.window_transform`, elementwise float32), twice the signed area in float64
   of those float32 values (:func:`geometry.signed_area`), the primitive's area as the sum of
   its one triangle (``bincount``: ``0 + a = a``), front where that is ``>= 0`` under
   ``FrontFace(CCW)`` (:func:`geometry.primitive_facing`) and culls with
   :func:`geometry.cull`. The same functions run here on the same values.

Degenerate faces: a zero-area (edge-on, or collapsed) face has area ``+-0``, which is
``>= 0``: front, never culled, here as in GL, so it is submitted (it covers no pixel centre
of its own; whatever GL makes of it is GL's). A face whose area is NaN compares false and is
back: culled by both. Near edge-on faces whose float32 window coordinates round to the other
side get the sign of the rounded coordinates in both, since both compute from the same bits.

So the triangles submitted are exactly those GL would not cull plus those it decides
itself, in the same order; a dropped triangle produces no fragment in GL either, so the
fragments, their order and the image are bit for bit the same, and the number GL would have
culled is the dropped ones plus those GL culls (``stats["counts"]["back_faces"]``).
"""
from __future__ import annotations

import numpy as np

from gpuemu import gl
from gpuemu.pipeline import geometry
from gpuemu.vp import ir
from gpuemu.vp.interpreter import liveness, source_components

__all__ = ["position_only", "inside_view_volume", "FacingTest", "facing_test"]


def position_only(program) -> str | None:
    """None if ``program``'s ``o[HPOS]`` reads no attribute but ``v[OPOS].xyz``, else why
    not (a :class:`gpuemu.vp.VertexProgram`)."""
    p = program.program
    if p.position_invariant:
        return "the vertex program is position invariant (HPOS reads v[OPOS].w)"
    wants = liveness(p, [ir.OUTPUT_INDEX["HPOS"]])
    for ins, want in zip(p.instructions, wants):
        if not want:
            continue
        for k, src in enumerate(ins.srcs):
            logical = source_components(ins.opcode, k, want)
            if not logical or src.file != "v":
                continue
            comps = {src.swizzle[c] for c in logical}
            if src.index != 0 or 3 in comps:
                return (f"the vertex program's o[HPOS] reads v[{src.index}]."
                        f"{''.join('xyzw'[c] for c in sorted(comps))}, not only v[OPOS].xyz")
    return None


def inside_view_volume(clip: np.ndarray, guard: float) -> np.ndarray:
    """bool (V,): the vertices GL's clipping finds inside all six planes (GL 1.4 2.11:
    ``-g w <= x, y <= g w``, ``-w <= z <= w`` with the guard-band factor ``g``), by the float32
    operations of :func:`gpuemu.pipeline.geometry.clip_triangles`: ``g w`` rounded to float32
    (``w`` itself when ``g = 1``), then ``g w + x`` and ``g w - x`` rounded, inside where
    ``>= 0`` (a NaN is outside). tests/celproj/projection/test_precull.py checks it against the
    pipeline's distances."""
    clip = np.asarray(clip, np.float32)
    w = clip[:, 3]
    gw = w * np.float32(guard) if guard != 1.0 else w
    ok = np.ones(clip.shape[0], bool)
    for a in range(3):
        b = gw if a < 2 else w
        ok &= (b + clip[:, a] >= 0) & (b - clip[:, a] >= 0)
    return ok


class FacingTest:
    """GL's culling of a context's current state, per face, before the vertex stage.

    Parameters
    ----------
    ctx : gpuemu.Context
        Set up for drawing (program parameters, viewport, depth range, culling).
    program : gpuemu.vp.VertexProgram
        The bound program, the same text as loaded (:func:`position_only` holds).
    points : float32 (P, 3)
        The mesh points as the vertex arrays hold them (relative to the arrays' origin).
    face_points : callable
        ``face_points(cells)``: int (B, 4, 3), each triangle's three points, in the arrays'
        vertex order (:meth:`celproj.projection.attributes.CellTable.face_points`).
    """

    def __init__(self, ctx, program, points, face_points) -> None:
        params = np.stack([ctx.GetProgramParameterfvNV(gl.VERTEX_PROGRAM_NV, i,
                                                       gl.PROGRAM_PARAMETER_NV)
                           for i in range(ir.NUM_PARAMS)])
        pos = np.ones((points.shape[0], 4), np.float32)
        pos[:, :3] = points
        clip = np.asarray(program.run({0: pos}, params, engine="numpy",
                                      outputs=["HPOS"])["HPOS"], np.float32)
        self.clip = clip
        self.inside = inside_view_volume(clip, ctx.guard_band)
        self.xw, self.yw, _, _ = geometry.window_transform(clip, ctx.viewport, ctx.depth_range)
        self.front_face = ctx.front_face
        self.cull_face = ctx.cull_face
        self.face_points = face_points

    def submitted(self, cells) -> np.ndarray:
        """bool (len(cells), 4): the faces of ``cells`` to submit (all but those GL culls
        without clipping them)."""
        fp = self.face_points(np.asarray(cells)).reshape(-1, 3)
        t = fp.shape[0]
        area2 = geometry.signed_area(self.xw, self.yw, fp)
        front = geometry.primitive_facing(area2, np.arange(t), t, self.front_face)
        alive = geometry.cull(front, True, self.cull_face)
        decided = self.inside[fp].all(axis=1)
        return (alive | ~decided).reshape(-1, 4)


def facing_test(ctx, program, table) -> tuple:
    """``(FacingTest, None)`` where the facing can be decided before the vertex stage for
    ``ctx``'s state, else ``(None, why not)``; ``table`` the
    :class:`~celproj.projection.attributes.CellTable` the vertex arrays come from."""
    if gl.CULL_FACE not in ctx.enables:
        return None, "culling is off"
    pm = ctx.polygon_mode
    if pm[gl.FRONT] != gl.FILL or pm[gl.BACK] != gl.FILL:
        return None, "polygon mode is not FILL"
    why = position_only(program)
    if why is not None:
        return None, why
    return FacingTest(ctx, program, table.points, table.face_points), None
