"""The pipeline driver: one draw from a :class:`~gpuemu.pipeline.draw_state.DrawState`, the
vertex batch, its elements and the framebuffer (GL 1.4 chapters 2-4 after the commands).

The driver never sees the GL context: :class:`gpuemu.Context` takes a snapshot of its state
(:meth:`gpuemu.api.draw_snapshot.DrawStateSnapshot._draw_state`, cached until a command
changes the state) and hands it here with the draw's inputs; the driver returns the draw's
:class:`~gpuemu.pipeline.stats.DrawStats` (the context records them, counts occlusion
queries, and keeps the captured fragments for the debugger).

The stage-at-a-time path (vertex stage, primitive assembly, clipping, culling,
rasterization, interpolation, fragment shading, per-fragment operations) is here; the fused
one routine per draw state is in :mod:`.driver_fused`; points, lines and PolygonMode POINT /
LINE in :mod:`.driver_prims`.
"""
from __future__ import annotations

import time

import numpy as np

from .. import gl
from ..errors import GLError
from . import fused as _fused
from . import geometry, raster
from . import lighting as _lighting
from . import texgen as _texgen
from .batch import Attribs as _Attribs
from .batch import BoundTextures
from .clip_lines import LINE_MODES
from .driver_fused import FusedDraws
from .driver_prims import PrimitiveDraws, depth_resolution
from .fragments import Fragments
from .limits import A_COLOR, A_FOG, A_NORMAL, A_POS, A_SECONDARY, A_TEX0, MAX_TEXTURE_LOD_BIAS, \
    MAX_TEXTURE_UNITS
from .stats import DrawStats
from .transform import transform_points

__all__ = ["PipelineDriver", "depth_resolution"]


class PipelineDriver(FusedDraws, PrimitiveDraws):
    """Runs draws. Holds only caches that outlive one draw (the fused engine's plans and
    post-stages); everything else comes with each :meth:`run`."""

    def __init__(self) -> None:
        self._fused_plans: dict = {}
        self._fused_post: dict = {}
        # the draw in progress (set by run)
        self.s = None
        self.framebuffer = None
        self._observation = None
        self.captured = None
        self._stats = None

    def run(self, state, mode: int, attribs: _Attribs, elements: np.ndarray | None,
            framebuffer, observation=None) -> DrawStats:
        """Draw ``mode`` primitives of ``attribs`` (``elements``: the vertex row of each
        sequence position, None for the identity) with ``state`` into ``framebuffer``;
        ``observation`` (:class:`~gpuemu.pipeline.observers.DrawObservation` or None) gets the
        stages' records. Returns the draw's statistics; ``self.captured`` holds
        (Fragments, shaded rgba, keep) when ``state.capture_fragments`` is set, else None.
        A GLError (vertex program mode without a valid program) propagates."""
        self.s = state
        self.framebuffer = framebuffer
        self._observation = observation
        self.captured = None
        self._stats = None
        try:
            self._draw(mode, attribs, elements)
            return self._stats
        finally:
            self.s = self.framebuffer = self._observation = None

    def _finish_draw(self, st: DrawStats) -> None:
        if not st.engine:
            st.engine = self.s.staged_engine
        self._stats = st

    def _bound(self, lod_for=None) -> BoundTextures:
        """The state's bound textures, with ``lod_for`` for the stages that ask for lambda'."""
        return BoundTextures(self.s.active_textures, self.s.bound_targets, lod_for)

    def _vertex_stage(self, attribs: _Attribs, outputs: list[str]) -> dict:
        """Vertex program or fixed-function transform: output name -> float32 (N, 4)."""
        n = attribs.n
        s = self.s
        if s.vp_mode:
            prog = s.program
            if prog is None:
                raise GLError(gl.INVALID_OPERATION,
                              "vertex program mode is enabled but no valid program is bound")
            inputs = {i: np.ascontiguousarray(attribs[i]) for i in {0, *prog.used_attribs}}
            # gpuemu.vp: attributes by number, c[] as (96, 4) float32; only ``outputs`` are
            # computed (dead-code elimination in the program)
            out = prog.run(inputs, s.params, engine=s.staged_engine, outputs=outputs,
                           modelview=s.modelview, projection=s.projection)
            return {k: np.asarray(v, np.float32) for k, v in out.items()}
        eye = transform_points(s.modelview, attribs[A_POS])
        out = {"HPOS": transform_points(s.projection, eye),
               "COL0": attribs[A_COLOR], "COL1": attribs[A_SECONDARY].copy()}
        lighting = gl.LIGHTING in self.s.enables
        gen_units = [u for u in range(MAX_TEXTURE_UNITS) if self.s.texgen[u].active
                     and f"TEX{u}" in outputs]
        nf = None
        if lighting or any(
                mode in (gl.SPHERE_MAP, gl.REFLECTION_MAP, gl.NORMAL_MAP)
                for u in gen_units for c, mode in enumerate(self.s.texgen[u].mode)
                if self.s.texgen[u].enabled[c]):
            nf = _lighting.transform_normals(
                s.modelview, attribs[A_NORMAL], rescale=gl.RESCALE_NORMAL in self.s.enables,
                normalize=gl.NORMALIZE in self.s.enables, engine=self.s.staged_engine)
        if lighting:
            out.update(_lighting.light_vertices(eye, nf, attribs[A_COLOR], s.light_setup,
                                                s.staged_engine))
        for u in range(MAX_TEXTURE_UNITS):
            tm = s.texture_matrices[u]
            tc = attribs[A_TEX0 + u]
            if u in gen_units:
                # generated before the texture matrix (2.10.2, 2.10.4)
                tc = _texgen.generate(self.s.texgen[u], tc, attribs[A_POS], eye, nf,
                                      self.s.staged_engine)
            out[f"TEX{u}"] = tc if np.array_equal(tm, np.eye(4, dtype=np.float32)) \
                else transform_points(tm, tc)
        f = self.s.fog
        fogc = np.zeros((n, 4), np.float32)
        fogc[:, 3] = 1.0
        if f.coord_source == gl.FOG_COORDINATE:
            fogc[:, 0] = attribs[A_FOG][:, 0]
        elif f.distance_mode == gl.EYE_RADIAL_NV:
            e = eye[:, :3].astype(np.float64)
            fogc[:, 0] = np.sqrt((e * e).sum(axis=1)).astype(np.float32)
        elif f.distance_mode == gl.EYE_PLANE:
            fogc[:, 0] = eye[:, 2]
        else:
            fogc[:, 0] = np.abs(eye[:, 2])
        out["FOGC"] = fogc
        return out

    def _vertex_attributes(self, attribs: _Attribs, n_run: int, st: DrawStats, t0: float,
                           extra=()) -> dict:
        """The vertex stage of a draw and the per-vertex attributes the fragment stage reads:
        clip coordinates, colors clamped to [0, 1] (before clipping and interpolation), fog
        coordinate, texture coordinates of the used units (plus ``extra`` outputs)."""
        sec = st.seconds
        s = self.s
        vp_mode, two_side, used_tex, shader = s.vp_mode, s.two_side, list(s.used_tex), s.shader
        need_fog, cols, names = s.need_fog, list(s.cols), list(s.names)
        out = self._vertex_stage(attribs, ["HPOS"] + names + list(extra))
        st.vertices = n_run
        t1 = time.perf_counter()
        sec["vertex"] = t1 - t0
        clip = out["HPOS"]
        one = None
        vattrs = {}
        if vp_mode and need_fog and self.s.fog.enabled and \
                "FOGC" not in s.program.written_outputs:
            # FAITHFULNESS 6: fog enabled but o[FOGC] never written forces the fog factor to 1.
            # The fog back end computes f from the distance c, so hand it the c that gives
            # f = 1 exactly: c = 0 for EXP / EXP2 (exp(0)), c = start for LINEAR ((e-s)/(e-s)).
            c = self.s.fog.start if self.s.fog.mode == gl.LINEAR else 0.0
            out = dict(out)
            out["FOGC"] = np.tile(np.float32([c, 0, 0, 1]), (n_run, 1))
        for k in names:
            v = out.get(k)
            if v is None:
                if one is None:
                    one = np.zeros((n_run, 4), np.float32)
                    one[:, 3] = 1.0
                v = one           # unwritten outputs read (0, 0, 0, 1) (FAITHFULNESS 5)
            if k in ("COL0", "COL1", "BFC0", "BFC1"):
                # clamp before interpolation (float32 in, float32 out: no second copy)
                v = np.clip(v, 0.0, 1.0).astype(np.float32, copy=False)
            vattrs[k] = v
        return dict(vp_mode=vp_mode, two_side=two_side, used_tex=used_tex, shader=shader,
                    cols=cols, names=names, vattrs=vattrs, clip=clip, need_fog=need_fog,
                    out=out, t1=t1)

    def _draw(self, mode: int, attribs: _Attribs, elements: np.ndarray | None) -> None:
        st = DrawStats()
        sec = st.seconds
        t0 = time.perf_counter()
        n_run = attribs.n
        count = n_run if elements is None else elements.size
        if mode == gl.POINTS or mode in LINE_MODES:
            self._draw_points_lines(st, mode, attribs, elements, t0)
            return
        asm = geometry.assemble(mode, count)
        st.primitives = asm.n_primitives
        if asm.tris.shape[0] == 0 or n_run == 0:
            self._finish_draw(st)
            return
        vs = self._vertex_attributes(attribs, n_run, st, t0)
        vp_mode, two_side, used_tex, shader, cols, names, vattrs, clip, need_fog = (
            vs["vp_mode"], vs["two_side"], vs["used_tex"], vs["shader"], vs["cols"],
            vs["names"], vs["vattrs"], vs["clip"], vs["need_fog"])
        sec = st.seconds
        t1 = vs["t1"]
        pm = self.s.polygon_mode
        poly_mode = pm[gl.FRONT] != gl.FILL or pm[gl.BACK] != gl.FILL
        vertex_rows = (clip, dict(vattrs)) if poly_mode else None
        tris = asm.tris if elements is None else elements[asm.tris]
        prim = asm.prim
        if self.s.shade_model == gl.FLAT:
            # Flat shading: every vertex of a primitive takes the provoking vertex's colors
            # (Table 2.9); each triangle gets its own copies of its vertices.
            prov = asm.provoking if elements is None else elements[asm.provoking]
            flat_rows = tris.reshape(-1)
            clip = clip[flat_rows]
            for k in list(vattrs):
                v = vattrs[k][flat_rows]
                if k in ("COL0", "COL1", "BFC0", "BFC1"):
                    v = np.repeat(vattrs[k][prov[prim]], 3, axis=0)
                vattrs[k] = v
            tris = np.arange(flat_rows.size, dtype=np.int64).reshape(-1, 3)

        clip, vattrs, tris, prim, st.clipped = geometry.clip_triangles(
            clip, vattrs, tris, prim, guard_band=self.s.guard_band)
        st.triangles = int(tris.shape[0])
        xw, yw, zw, inv_w = geometry.window_transform(clip, self.s.viewport, self.s.depth_range)
        area2 = geometry.signed_area(xw, yw, tris)
        front = geometry.primitive_facing(area2, prim, asm.n_primitives, self.s.front_face)
        alive = geometry.cull(front, gl.CULL_FACE in self.s.enables, self.s.cull_face)
        if prim.size:
            # primitives that reach this point (clipping may drop or split some): a mask
            # instead of np.unique (a hash of every triangle's primitive, 3 % of a draw)
            present = np.zeros(alive.shape[0], bool)
            present[prim] = True
            st.culled = int(np.count_nonzero(present & ~alive))
        else:
            st.culled = 0
        keep_t = alive[prim]
        tris, prim = tris[keep_t], prim[keep_t]
        poly_batches = []
        if poly_mode:
            tris, prim, poly_batches = self._polygon_mode_split(
                st, mode, asm, attribs, elements, vertex_rows, vs, front, alive, xw, yw, zw,
                tris, prim)
        t2 = time.perf_counter()
        sec["geometry"] = t2 - t1

        if self.s.fused_engine:
            why = self._fused_fallback(poly_batches, two_side, shader)
            if not why:
                try:
                    self._draw_fused(st, t2, tris, prim, front, xw, yw, zw, inv_w, vattrs,
                                     used_tex, shader, vp_mode, need_fog, cols, two_side)
                    return
                except _fused.Unsupported as exc:
                    why = str(exc)
            st.fallback = why
        st.engine = self.s.staged_engine
        # With a guard band the primitives reach past the viewport: rasterize only inside it
        # (exact clipping ends on the viewport's border, where no pixel centre lies).
        vx, vy, vw, vh = self.s.viewport
        r = raster.rasterize(xw[tris], yw[tris], self.s.width, self.s.height,
                             subpixel_bits=self.s.subpixel_bits, engine=self.s.staged_engine,
                             bounds=(vx, vy, vx + vw, vy + vh))
        if gl.POLYGON_STIPPLE in self.s.enables and len(r):
            # §3.5.2: a fragment is produced iff the stipple bit (x mod 32, y mod 32) is 1.
            ok = self.s.polygon_stipple[np.asarray(r.y) % 32, np.asarray(r.x) % 32]
            if not ok.all():
                r = raster.RasterResult(r.x[ok], r.y[ok], r.tri[ok], r.bary[ok], r.dbdx,
                                        r.dbdy)
        st.fragments = len(r) + sum(len(f) for f, _ in poly_batches)
        t3 = time.perf_counter()
        sec["raster"] = t3 - t2
        if len(r) == 0 and not st.fragments:
            self._finish_draw(st)
            return

        tri_inv_w = inv_w[tris]
        frag_prim = prim[r.tri]
        ff = front[frag_prim]
        pw = raster.perspective_weights(r.bary, r.tri, tri_inv_w, self.s.staged_engine)
        # The attributes read from the vertex rows through ``tris`` (raster.interpolate_vertices):
        # bit for bit the interpolation of per-triangle (T, 3, 4) copies, without the copies.
        # Two-sided colors are chosen per triangle, so they keep per-triangle copies.
        order = list(cols) + (["FOGC"] if need_fog else []) + [f"TEX{u}" for u in used_tex]
        fused = order[len(cols):] if two_side else order
        done = dict(zip(fused, raster.interpolate_vertices(
            pw, r.tri, tris, [vattrs[k] for k in fused], self.s.staged_engine)))
        if two_side:
            back = ~front[prim]
            for k in cols:
                vals = np.where(back[:, None, None], vattrs["BFC" + k[3]][tris],
                                vattrs[k][tris])
                done[k] = raster.interpolate_weighted(pw, r.tri, vals, self.s.staged_engine)
        attrs = {k: done[k] for k in order}
        lod = {}
        tex_at: dict[int, np.ndarray] = {}

        def tex_tri(unit):
            """float32 (T, 3, 4): the unit's coordinates at each triangle's vertices (only
            where a level of detail is computed)."""
            tv = tex_at.get(unit)
            if tv is None:
                tv = tex_at[unit] = vattrs[f"TEX{unit}"][tris]
            return tv

        # Fragments the early depth test removes before shading (a boolean mask, set below);
        # lod_for must then answer for the surviving fragments only.
        early_keep = []
        merged = []      # set when PolygonMode LINE / POINT fragments join the batch

        def lod_for(unit, texture):
            tv = tex_tri(unit) if unit in used_tex else None
            lam = None if tv is None else self._texture_lod(texture, r, tri_inv_w, tv)
            if lam is not None and merged:
                lam = merged[0](lam, texture)
            return lam[early_keep[0]] if (lam is not None and early_keep) else lam

        bound = self._bound(lod_for)
        for u in used_tex:
            tex = bound.get(u)
            if tex is not None and shader is None:
                lam = self._texture_lod(tex, r, tri_inv_w, tex_tri(u))
                if lam is not None:
                    lod[u] = lam
        # Depth only where it is tested (a plugged configuration may replace it: it gets it).
        need_z = self.framebuffer.depth is not None and (self.s.ops.depth.enabled
                                                         or shader is not None)
        z = raster.interpolate_depth(r.bary, r.tri, zw[tris]) if need_z else \
            np.zeros(len(r), np.float32)
        frags = Fragments(r.x, r.y, z, frag_prim.astype(np.int32), ff, attrs, lod)
        depth_offset = None
        if need_z and self.s.polygon_offset.fill:
            depth_offset = self._polygon_offset(xw, yw, zw, tris)[r.tri]
        obs = self._observation
        if obs is not None and not need_z:
            # the observers get the window depth the draw does not need (the image is the same)
            wz = raster.interpolate_depth(r.bary, r.tri, zw[tris])
            obs.window_z = wz if not poly_batches else self._merge_polygon_batches(
                Fragments(r.x, r.y, wz, frags.prim, ff, {}, {}), None, poly_batches, bound,
                [])[0].z
        if poly_batches:
            frags, depth_offset = self._merge_polygon_batches(frags, depth_offset, poly_batches,
                                                              bound, merged)
        t4 = time.perf_counter()
        sec["interpolate"] = t4 - t3

        self._fragment_stage(st, frags, shader, bound, vp_mode, early_keep, t4,
                             depth_offset=depth_offset)

    def _fragment_stage(self, st: DrawStats, frags: Fragments, shader, bound, vp_mode: bool,
                        early_keep: list, t4: float, depth_offset=None) -> None:
        """Early depth test (where it applies), fragment shading, the per-fragment
        operations, and the draw's counters. ``depth_offset`` (float64 (N,)) is the polygon
        offset o of each fragment, or None."""
        sec = st.seconds
        obs = self._observation
        if obs is not None:
            obs.rasterized(frags, depth_offset)
        if depth_offset is not None and shader is not None and \
                getattr(shader, "writes_depth", True) is not False:
            # A configuration that may replace the depth (DEPTH_REPLACE, result.depth) replaces
            # the offset one (FAITHFULNESS 46): fold o into z before shading (float64 sum,
            # clamped, rounded once to float32).
            zo = np.asarray(frags.z, np.float64) + depth_offset
            frags.z = np.clip(zo, 0.0, 1.0).astype(np.float32)
            depth_offset = None
        early_killed = 0
        if self.s.early_depth:
            ok = self._early_depth_pass(frags)
            early_killed = int(ok.size - np.count_nonzero(ok))
            if early_killed:
                frags = frags.subset(ok)
                early_keep.append(ok)
                if obs is not None:
                    obs.early_depth(ok)
                if depth_offset is not None:
                    depth_offset = depth_offset[ok]
        if len(frags) == 0:
            if obs is not None:
                none = np.zeros((0, 4), np.float32)
                obs.shaded(frags, none, None, shader, bound)
                obs.fragment_ops(self.framebuffer, frags, none, self.s.ops, None, None)
            st.killed = early_killed
            st.counters = {"early_depth_killed": early_killed, "shaded": 0, "passed": 0}
            sec["shade"] = sec["ops"] = 0.0
            self._finish_draw(st)
            return
        if shader is not None:
            rgba, keep = shader.shade(frags, bound)
            if self.s.keeps_color_sum_and_fog:
                from .texenv import color_sum_and_fog
                rgba = color_sum_and_fog(frags, np.asarray(rgba, np.float32), self.s.fog,
                                         self.s.color_sum_applies, vp_mode)
        else:
            rgba, keep = self._conventional_shade(frags, bound, vp_mode)
        t5 = time.perf_counter()
        sec["shade"] = t5 - t4

        from .fragment_ops import apply_fragment_ops

        if self.s.capture_fragments:
            self.captured = (frags, np.asarray(rgba, np.float32), keep)
        if obs is not None:
            obs.shaded(frags, rgba, keep, shader, bound)
            obs.fragment_ops(self.framebuffer, frags, rgba, self.s.ops, keep, depth_offset)
        cnt = apply_fragment_ops(self.framebuffer, frags, np.asarray(rgba, np.float32),
                                 self.s.ops, keep=keep, engine=self.s.staged_engine,
                                 depth_offset=depth_offset)
        sec["ops"] = time.perf_counter() - t5
        st.counters = cnt.as_dict()
        st.counters["early_depth_killed"] = early_killed
        st.counters["shaded"] = len(frags)
        st.killed = int(cnt.fragments_in - cnt.passed) + early_killed
        st.blended = int(cnt.blended)
        st.written = int(cnt.color_writes)
        self._finish_draw(st)

    def _early_depth_pass(self, frags: Fragments) -> np.ndarray:
        """bool (N,): fragments that pass the depth test against the current buffer (no
        writes); the per-fragment operations test the survivors again in order."""
        from .fragment_ops import _compare

        fb = self.framebuffer
        x = np.asarray(frags.x, np.int64)
        y = np.asarray(frags.y, np.int64)
        inside = (x >= 0) & (x < fb.width) & (y >= 0) & (y < fb.height)
        ok = np.ones(x.shape[0], bool)
        zq = fb.encode_depth(np.asarray(frags.z, np.float32)[inside])
        ok[inside] = _compare(self.s.ops.depth.func, zq, fb.depth[y[inside], x[inside]])
        return ok

    def _texture_lod(self, tex, r, tri_inv_w, tv):
        """lambda' = log2(rho) + clamp(TEXTURE_LOD_BIAS) of a conventional lookup (§3.8.8),
        float32 (N,); None (lambda = 0) where no LOD is needed or defined here: rectangle
        textures (never mipmapped) and cube maps (see docs/pipeline.md)."""
        if getattr(tex, "rect", False) or getattr(tex, "cube", False):
            return None
        img = tex.image(tex.base_level)
        if img is None or img.null:
            return None
        size = (img.width, img.height, img.depth)
        lam = raster.texture_lod(r, tri_inv_w, tv, size, int(tex.dims), self.s.staged_engine)
        b = float(tex.lod_bias)
        m = MAX_TEXTURE_LOD_BIAS
        bias = np.float32(min(max(b, -m), m))
        return (lam + bias).astype(np.float32)

    def _conventional_shade(self, frags: Fragments, bound: BoundTextures, vp_mode: bool):
        """Texture environment, color sum and fog (the fragment back end's texenv)."""
        from .texenv import texenv_shade

        rgba = texenv_shade(frags, self.s.tex_units, bound, self.s.fog,
                            self.s.color_sum_applies, vp_mode=vp_mode)
        return rgba, None
