"""The fused engine's side of the pipeline driver: one generated routine per draw state
(:mod:`gpuemu.pipeline.fused`) rasterizes, shades and blends a draw's triangles straight into
the framebuffer; the same framebuffer bits as the staged path. A mixin of
:class:`gpuemu.pipeline.driver.PipelineDriver`: ``self.s`` is the draw's
:class:`~gpuemu.pipeline.draw_state.DrawState`."""
from __future__ import annotations

import time

import numpy as np

from .. import gl
from . import fused as _fused
from . import raster

__all__ = ["FusedDraws"]


class FusedDraws:
    """The fused draw of the (clipped, culled) triangles of one draw."""

    def _fused_fallback(self, poly_batches, two_side, shader) -> str:
        """Why the fused engine cannot run this (triangle) draw, or ""."""
        if self.s.capture_fragments:
            return "the fragments are captured (capture_fragments)"
        if self._observation is not None:
            return "draw observers are attached"
        if poly_batches:
            return "PolygonMode POINT / LINE"
        if shader is not None and not callable(getattr(shader, "fused_stage", None)):
            return f"the fragment configuration {type(shader).__name__} has no fused_stage"
        return ""

    def _fused_stage(self, shader, bound, vp_mode):
        if shader is not None:
            stage = shader.fused_stage(bound)
            if stage is None:
                raise _fused.Unsupported(f"{type(shader).__name__}.fused_stage declined "
                                         "this state")
            if self.s.keeps_color_sum_and_fog:
                csum = self.s.color_sum_applies or vp_mode
                stage = self._fused_post_stage(
                    (id(stage), csum), stage,
                    lambda: _fused.with_color_sum_and_fog(stage, csum, self.s.fog))
            return stage
        csum = self.s.color_sum_applies or vp_mode
        if any(unit.active_target() is not None for unit in self.s.tex_units):
            # conventional texturing: the texture environments as lane code (the textures'
            # data and the environment colours are the stage's values, so no cache here)
            from .texenv_lane import texenv_stage
            return texenv_stage(self.s.tex_units, bound, self.s.fog,
                                self.s.color_sum_applies, vp_mode)
        return self._fused_post_stage(("conventional", csum), None,
                                      lambda: _fused.conventional_stage([], self.s.fog, csum))

    def _fused_post_stage(self, key, owner, build):
        """The stage ``build()`` makes for ``key`` and the fog state, built once (a small
        cache: ``owner`` is the stage it wraps, checked by identity since ``key`` holds its
        id)."""
        f = self.s.fog
        key = key + (f.enabled, f.mode, f.start, f.end, f.density, tuple(f.color))
        hit = self._fused_post.get(key)
        if hit is None or hit[0] is not owner:
            if len(self._fused_post) > 16:
                self._fused_post.clear()
            hit = self._fused_post[key] = (owner, build())
        return hit[1]

    def _draw_fused(self, st, t2, tris, prim, front, xw, yw, zw, inv_w, vattrs, used_tex,
                    shader, vp_mode, need_fog, cols, two_side=False) -> None:
        """Rasterize, shade and blend the (clipped, culled) triangles with one generated
        routine (:mod:`gpuemu.pipeline.fused`); same framebuffer bits as the staged path."""
        from . import fragment_ops as fo
        from .framebuffer import UNORM8_TO_FLOAT, quantize_unorm8

        sec = st.seconds
        fb = self.framebuffer
        stage, key, plan, ops = self.s.fused(
            lambda: self._fused_setup(shader, vp_mode, vattrs, two_side))
        depth_tested = key[1] is not None
        at = self.s.ops.alpha_test
        alpha_on = at.enabled and fb.format != "float_nv"
        sc = self.s.ops.scissor
        scissor = sc.box if (sc.enabled and sc.box is not None) else None
        stipple = self.s.polygon_stipple if gl.POLYGON_STIPPLE in self.s.enables else None
        offset = plan.z_offset_in_shader or plan.ops_offset
        aref = None
        if alpha_on:
            if fb.format == "rgba8":
                aref = quantize_unorm8(np.float32(at.ref))
            else:
                aref = np.float32(min(max(float(at.ref), 0.0), 1.0))
        poff = self._polygon_offset(xw, yw, zw, tris) if offset else None
        vx, vy, vw, vh = self.s.viewport
        ts = raster.setup_triangles(xw[tris], yw[tris], self.s.width, self.s.height,
                                    self.s.subpixel_bits, (vx, vy, vx + vw, vy + vh))
        cc = np.asarray([min(max(float(v), 0.0), 1.0) for v in self.s.ops.blend.color],
                        np.float32)
        stn = self.s.ops.stencil
        if key[5] is not None:
            smax = fb.stencil_max
            sp = np.asarray([min(max(int(stn.ref), 0), smax), int(stn.value_mask) & smax,
                             int(stn.writemask) & smax, smax], np.int64)
            sbuf = fb.stencil.reshape(-1)
        else:
            sp = np.zeros(4, np.int64)
            sbuf = np.zeros(1, np.uint8)
        ops_values = {"o_cbuf": fb.color.reshape(-1, 4),
                      "o_dbuf": fb.depth.reshape(-1) if depth_tested else np.zeros(1, np.uint32),
                      "o_cc": cc, "o_lut": UNORM8_TO_FLOAT, "o_sbuf": sbuf, "o_sp": sp}
        t3 = time.perf_counter()
        sec["raster"] = t3 - t2
        cnt = _fused.draw_triangles(plan, ops, fb, ts, tris, inv_w, zw, vattrs, poff, stipple,
                                    scissor, aref, ops_values, front[prim])
        sec["fused"] = time.perf_counter() - t3
        st.engine = "fused"
        st.fragments = cnt["fragments"]
        if not st.fragments:
            self._finish_draw(st)           # as the staged path: no fragment, no counters
            return
        early = cnt["early_depth_killed"]
        shaded = cnt["fragments"] - early
        if not shaded:                      # as the staged path: every fragment failed early
            st.killed = early
            st.counters = {"early_depth_killed": early, "shaded": 0, "passed": 0}
            self._finish_draw(st)
            return
        fc = fo.FragmentCounters(fragments_in=shaded,
                                 killed_shader=cnt["killed_shader"],
                                 killed_scissor=cnt["killed_scissor"],
                                 killed_alpha=cnt["killed_alpha"],
                                 killed_stencil=cnt["killed_stencil"],
                                 killed_depth=cnt["killed_depth"], passed=cnt["passed"],
                                 depth_writes=cnt["depth_writes"],
                                 stencil_writes=cnt["stencil_writes"])
        if any(key[4]):
            fc.color_writes = fc.passed
            fc.blended = fc.passed if (key[3] is not None or key[6] is not None) else 0
        st.counters = fc.as_dict()
        st.counters["early_depth_killed"] = early
        st.counters["shaded"] = shaded
        st.killed = int(fc.fragments_in - fc.passed) + early
        st.blended = int(fc.blended)
        st.written = int(fc.color_writes)
        self._finish_draw(st)

    def _fused_setup(self, shader, vp_mode, vattrs, two_side):
        """(stage, ops key, DrawPlan, ops lane) of the fused draws of this state: built once
        per draw state (:meth:`DrawState.fused`)."""
        fb = self.framebuffer
        bound = self._bound()
        stage = self._fused_stage(shader, bound, vp_mode)
        self.s.ops.validate()
        key = self.s.ops_key
        staged_need_z = fb.depth is not None and (self.s.ops.depth.enabled or shader is not None)
        at = self.s.ops.alpha_test
        alpha_on = at.enabled and fb.format != "float_nv"
        sc = self.s.ops.scissor
        scissor = sc.box if (sc.enabled and sc.box is not None) else None
        stipple = self.s.polygon_stipple if gl.POLYGON_STIPPLE in self.s.enables else None
        early = self.s.ops.depth.func if self.s.early_depth else None
        writes_depth = shader is not None and getattr(shader, "writes_depth", True) is not False
        # what the plan (and so the routine) depends on besides the stage: looked up, not
        # rebuilt, by the states that share it
        pkey = (id(stage), key, fb.format, fb.depth_bits, tuple(sorted(vattrs)),
                staged_need_z, bool(self.s.polygon_offset.fill), writes_depth,
                (at.func,) if alpha_on else None, stipple is not None, scissor is not None,
                bool(two_side), early)
        hit = self._fused_plans.get(pkey)
        if hit is None or hit[0] is not stage:
            hit = (stage,) + self._fused_plan(stage, key, fb, vattrs, staged_need_z,
                                              writes_depth, alpha_on, at, stipple, scissor,
                                              two_side, early)
            if len(self._fused_plans) > 64:
                self._fused_plans.clear()
            self._fused_plans[pkey] = hit
        _, plan, ops = hit
        return stage, key, plan, ops

    def _fused_plan(self, stage, key, fb, vattrs, staged_need_z, writes_depth, alpha_on, at,
                    stipple, scissor, two_side, early):
        """(DrawPlan, ops lane) of a fused draw (see _draw_fused)."""
        from . import fragment_ops as fo

        lane = stage.lane
        for name in lane.inputs:
            if name == "front" or name in _fused.FRAGMENT_INPUTS:
                continue
            if not name.startswith("a_"):
                raise _fused.Unsupported(f"fragment stage input {name!r}")
        reads: dict = {}
        for name in lane.inputs:
            if name.startswith("a_"):
                attr, comp = name[2:].rsplit("_", 1)
                if attr not in vattrs:
                    raise _fused.Unsupported(f"the fragment stage reads {attr}, which this "
                                             "draw does not interpolate")
                reads.setdefault(attr, set()).add(int(comp))
        reads = {k: tuple(sorted(v)) for k, v in reads.items()}
        ops = fo.ops_lane(key, "o_")
        depth_tested = key[1] is not None
        need_z = staged_need_z and ("frag_z" in lane.inputs or depth_tested)
        offset = need_z and self.s.polygon_offset.fill
        in_shader = offset and writes_depth
        plan = _fused.DrawPlan(
            stage, key, fb.format, fb.depth_bits, reads, need_z, bool(in_shader),
            bool(offset and not in_shader), stipple is not None, scissor is not None,
            (at.func,) if alpha_on else None,
            tuple(c for c in range(4) if f"fs{c}" in ops.inputs), bool(two_side), early)
        return plan, ops
