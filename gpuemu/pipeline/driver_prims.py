"""Points, lines and PolygonMode POINT / LINE for the pipeline driver (GL 1.4 §2.6.1, §2.11,
§3.3, §3.4, §3.5.4, §3.5.5). A mixin of :class:`gpuemu.pipeline.driver.PipelineDriver`:
``self.s`` is the draw's :class:`~gpuemu.pipeline.draw_state.DrawState`."""
from __future__ import annotations

import time

import numpy as np

from .. import gl
from . import geometry, raster
from .batch import Attribs as _Attribs
from .fragments import Fragments
from .limits import A_POS, MAX_TEXTURE_LOD_BIAS
from .stats import DrawStats
from .transform import transform_points

__all__ = ["PrimitiveDraws", "depth_resolution"]


def depth_resolution(fb) -> float:
    """r of §3.5.5, the minimum resolvable difference: one step 1 / (2^b - 1) of the b-bit
    fixed-point depth buffer of ``fb`` (2^-24 without one)."""
    return 1.0 / fb.depth_max if fb.depth is not None else 2.0 ** -24


def _enum_name(v) -> str:
    try:
        return gl.name(v)
    except Exception:  # noqa: BLE001 - any non-enum value just prints as is
        return repr(v)


class PrimitiveDraws:
    """Point and line draws, and the LINE / POINT polygons of a triangle draw."""

    def _max_depth_slope(self, xw, yw, zw, tris) -> np.ndarray:
        """m of eq. 3.8, max(|dz/dx|, |dz/dy|), per triangle from its window coordinates in
        float64, float64 (T,) (0 for a degenerate triangle, which has no fragments)."""
        x = xw[tris].astype(np.float64)
        y = yw[tris].astype(np.float64)
        z = zw[tris].astype(np.float64)
        x1, x2 = x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]
        y1, y2 = y[:, 1] - y[:, 0], y[:, 2] - y[:, 0]
        z1, z2 = z[:, 1] - z[:, 0], z[:, 2] - z[:, 0]
        area = x1 * y2 - x2 * y1
        safe = np.where(area != 0, area, 1.0)
        dzdx = np.where(area != 0, (z1 * y2 - z2 * y1) / safe, 0.0)
        dzdy = np.where(area != 0, (z2 * x1 - z1 * x2) / safe, 0.0)
        return np.maximum(np.abs(dzdx), np.abs(dzdy))

    def _polygon_mode_split(self, st, mode, asm, attribs, elements, vertex_rows, vs, front,
                            alive, xw, yw, zw, tris, prim):
        """PolygonMode (§3.5.4): keep the triangles of FILL primitives and turn the boundary
        edges (LINE) or boundary-edge start vertices (POINT) of the others into line or point
        fragment batches. The polygons are clipped again with their edge flags (exactly, no
        guard band): edges made by clipping are boundary edges (§2.11). Facing and culling
        are those decided for the polygon as a whole."""
        from . import clip_lines as cl

        pm = self.s.polygon_mode
        pmode = np.where(front, pm[gl.FRONT], pm[gl.BACK])
        fill_t = pmode[prim] == gl.FILL
        present = np.zeros(front.shape[0], bool)
        present[prim] = True
        todo = np.flatnonzero(present & alive & (pmode != gl.FILL))
        # Polygon offset of LINE / POINT polygons: the largest m of their triangles (any
        # value in the polygon's [min, max] is allowed, §3.5.5).
        po = self.s.polygon_offset
        m_prim = np.zeros(front.shape[0], np.float64)
        if po.line or po.point:
            np.maximum.at(m_prim, prim, self._max_depth_slope(xw, yw, zw, tris))
        o_prim = m_prim * po.factor + depth_resolution(self.framebuffer) * po.units
        tris, prim = tris[fill_t], prim[fill_t]
        if todo.size == 0:
            return tris, prim, []
        clip_v, vattrs_v = vertex_rows
        names = [k for k in vs["names"] if not k.startswith("BFC")]
        rows = np.concatenate([clip_v] + [vattrs_v[k] for k in names], axis=1)
        count = attribs.n if elements is None else elements.size
        rings = cl.polygon_rings(mode, count, asm.tris)
        use_flags = attribs.edge is not None and cl.edge_flags_apply(mode)
        prov = asm.provoking if elements is None else elements[asm.provoking]
        col_slices = {k: slice(4 + 4 * i, 8 + 4 * i) for i, k in enumerate(names)}
        out = {gl.LINE: ([], [], []), gl.POINT: ([], [], [])}   # vertex rows, segs/pts, prims
        base = {gl.LINE: 0, gl.POINT: 0}
        for j in todo:
            ring = rings[j]
            vr = ring if elements is None else elements[ring]
            R = rows[vr].copy()
            for k in ("COL0", "COL1"):
                if k not in col_slices:
                    continue
                c = col_slices[k]
                if vs["two_side"] and not front[j]:
                    R[:, c] = vattrs_v["BFC" + k[3]][vr]
                if self.s.shade_model == gl.FLAT:
                    R[:, c] = (vattrs_v["BFC" + k[3]] if vs["two_side"] and not front[j]
                               else vattrs_v[k])[prov[j]]
            flags = attribs.edge[vr] if use_flags else np.ones(len(ring), bool)
            cr, cf = cl.clip_polygon_edges(R, flags)
            md = int(pmode[j])
            rws, segs, prms = out[md]
            n = cr.shape[0]
            if n < 3 and md == gl.LINE:
                continue
            b = base[md]
            rws.append(cr)
            k = np.flatnonzero(cf)
            if md == gl.LINE:
                segs.append(np.stack([b + k, b + (k + 1) % n], axis=1))
            else:
                segs.append(b + k)
            prms.append(np.full(k.shape[0], j, np.int64))
            base[md] = b + n
        batches = []
        for md, (rws, segs, prms) in out.items():
            if not rws or not sum(len(p) for p in prms):
                continue
            V = np.concatenate(rws).astype(np.float32)
            pj = np.concatenate(prms)
            fake = dict(vs)
            fake["clip"] = np.ascontiguousarray(V[:, :4])
            fake["vattrs"] = {k: np.ascontiguousarray(V[:, col_slices[k]]) for k in names}
            fake["out"] = {}
            tmp = DrawStats()
            if md == gl.LINE:
                seg = np.concatenate(segs).astype(np.int64)
                la = cl.LineAssembly(seg, pj, seg[:, 0])
                f, off, line_lod = self._line_fragments(
                    tmp, fake, names, la, None, gl.LINES,
                    offset=o_prim[pj] if po.line else None, prim_of_seg=pj)
                if self.s.shader is None:
                    bound = self._bound()
                    for u in vs["used_tex"]:
                        tex = bound.get(u)
                        lam = None if tex is None else line_lod(u, tex)
                        if lam is not None:
                            f.lod[u] = lam
            else:
                pts = np.concatenate(segs).astype(np.int64)
                f, off = self._point_fragments(tmp, fake, names, pts, None,
                                               offset=o_prim[pj] if po.point else None,
                                               prim_of_point=pj)
            f.front_facing = front[f.prim]
            st.segments += tmp.segments
            st.points += tmp.points
            batches.append((f, off))
        return tris, prim, batches

    def _merge_polygon_batches(self, frags, depth_offset, batches, bound, merged):
        """One batch in primitive order from the FILL fragments and the PolygonMode LINE /
        POINT ones (stable: a primitive's fragments keep their order)."""
        parts = [frags] + [f for f, _ in batches]
        n = [len(p) for p in parts]
        units = set().union(*(p.lod for p in parts))
        shader = self.s.shader
        for p in parts[1:]:
            const = self._constant_lod(bound, sorted(units), len(p), shader)
            p.lod = {u: p.lod[u] if u in p.lod else const.get(u, np.zeros(len(p), np.float32))
                     for u in units}
        for p in parts[:1]:
            p.lod = {u: p.lod.get(u, np.zeros(len(p), np.float32)) for u in units}
        cat = lambda vals: np.concatenate(vals)  # noqa: E731
        prim = cat([p.prim for p in parts])
        order = np.argsort(prim, kind="stable")
        attrs = {k: cat([p.attrs[k] for p in parts])[order] for k in frags.attrs}
        lod = {u: cat([p.lod[u] for p in parts])[order] for u in units}
        out = Fragments(cat([p.x for p in parts])[order], cat([p.y for p in parts])[order],
                        cat([p.z for p in parts])[order], prim[order],
                        cat([p.front_facing for p in parts])[order], attrs, lod)
        offs = [depth_offset] + [o for _, o in batches]
        off = None
        if any(o is not None for o in offs):
            off = cat([np.zeros(k) if o is None else o for o, k in zip(offs, n)])[order]
        inv = np.empty_like(order)
        inv[order] = np.arange(order.size)
        fill_pos = inv[:n[0]]

        def widen(lam, texture):
            m = MAX_TEXTURE_LOD_BIAS
            full = np.full(order.size, np.float32(min(max(float(texture.lod_bias), -m), m)),
                           np.float32)
            full[fill_pos] = lam
            return full

        merged.append(widen)
        return out, off

    def _check_smooth(self, cap: int, what: str) -> None:
        if cap in self.s.enables:
            raise NotImplementedError(f"{what} antialiasing ({_enum_name(cap)}) is not "
                                      "emulated (docs/pipeline.md); disable it")

    def _point_widths(self, out: dict, rows: np.ndarray, eye=None) -> np.ndarray:
        """Widths of the points at vertex rows ``rows`` (§3.3, §3.3.1): o[PSIZ].x in
        vertex-program mode with VERTEX_PROGRAM_POINT_SIZE_NV, else PointSize with the
        distance attenuation of eq. 3.1 in fixed-function mode (``eye``: float32 (V, 4) eye
        coordinates; VP mode has none, so no attenuation), clamped to [POINT_SIZE_MIN,
        POINT_SIZE_MAX]; then rounded (§3.3.1)."""
        from .points import point_width
        if self.s.vp_mode and gl.VERTEX_PROGRAM_POINT_SIZE_NV in self.s.enables:
            ps = out.get("PSIZ")
            size = np.ones(rows.shape[0]) if ps is None else ps[rows, 0].astype(np.float64)
        else:
            size = np.full(rows.shape[0], self.s.point_size)
            a, b, c = self.s.point_attenuation
            if eye is not None and (a, b, c) != (1.0, 0.0, 0.0):
                e = eye[rows, :3].astype(np.float64)
                d = np.sqrt((e * e).sum(axis=1))
                with np.errstate(divide="ignore", invalid="ignore"):
                    size = size * np.sqrt(1.0 / (a + b * d + c * d * d))
            # derived size = clamp(size * sqrt(1 / (a + b d + c d^2))); without multisampling
            # it is the point width (§3.3: the fade threshold applies only with multisampling,
            # which is not emulated). A lower bound above the upper one is undefined in GL;
            # here the upper bound wins.
            size = np.minimum(np.maximum(size, self.s.point_size_min), self.s.point_size_max)
        return point_width(size, self.s.max_point_size)

    def _constant_lod(self, bound, used_tex, n: int, shader) -> dict:
        """lambda' of points and lines: rho = 1 (§3.8.8 for points), so lambda' is the clamped
        TEXTURE_LOD_BIAS; rectangle and cube-map textures get none (lambda = 0)."""
        lod = {}
        if shader is not None:
            return lod
        m = MAX_TEXTURE_LOD_BIAS
        for u in used_tex:
            tex = bound.get(u)
            if tex is None or getattr(tex, "rect", False) or getattr(tex, "cube", False):
                continue
            lod[u] = np.full(n, np.float32(min(max(float(tex.lod_bias), -m), m)), np.float32)
        return lod

    def _draw_points_lines(self, st: DrawStats, mode: int, attribs: _Attribs,
                           elements: np.ndarray | None, t0: float) -> None:
        """A POINTS, LINES, LINE_STRIP or LINE_LOOP draw (§2.6.1, §2.11, §3.3, §3.4)."""
        from . import clip_lines as cl

        n_run = attribs.n
        count = n_run if elements is None else elements.size
        if mode == gl.POINTS:
            self._check_smooth(gl.POINT_SMOOTH, "point")
            pts = cl.assemble_points(count)
            st.primitives = int(pts.shape[0])
        else:
            self._check_smooth(gl.LINE_SMOOTH, "line")
            asm = cl.assemble_lines(mode, count)
            st.primitives = 1 if mode != gl.LINES and asm.seg.shape[0] else \
                int(asm.seg.shape[0])
        if st.primitives == 0 or n_run == 0:
            self._finish_draw(st)
            return
        extra = ("PSIZ",) if mode == gl.POINTS else ()
        vs = self._vertex_attributes(attribs, n_run, st, t0, extra)
        vs["eye_source"] = attribs[A_POS] if mode == gl.POINTS else None
        names = vs["names"]
        sec = st.seconds
        t1 = vs["t1"]
        # Points and lines are never back facing: two-sided color keeps COL0 / COL1.
        names = [k for k in names if not k.startswith("BFC")]
        line_lod = None
        if mode == gl.POINTS:
            frags, depth_offset = self._point_fragments(st, vs, names, pts, elements)
        else:
            frags, depth_offset, line_lod = self._line_fragments(st, vs, names, asm, elements,
                                                                 mode)
        t4 = time.perf_counter()
        sec["interpolate"] = (t4 - t1) - sec.get("geometry", 0.0) - sec.get("raster", 0.0)
        st.fragments = len(frags)
        if len(frags) == 0:
            self._finish_draw(st)
            return
        early_keep: list = []

        def lod_for(unit, texture):
            lam = None if line_lod is None else line_lod(unit, texture)
            return lam[early_keep[0]] if (lam is not None and early_keep) else lam

        bound = self._bound(lod_for)
        if vs["shader"] is None and line_lod is not None:
            for u in vs["used_tex"]:
                tex = bound.get(u)
                lam = None if tex is None else line_lod(u, tex)
                if lam is not None:
                    frags.lod[u] = lam
        for u, lam in self._constant_lod(bound, vs["used_tex"], len(frags),
                                         vs["shader"]).items():
            frags.lod.setdefault(u, lam)
        self._fragment_stage(st, frags, vs["shader"], bound, vs["vp_mode"], early_keep, t4,
                             depth_offset=depth_offset)

    def _point_fragments(self, st, vs, names, pts, elements, offset=None, prim_of_point=None):
        """Clip, window-transform and rasterize points at sequence positions ``pts``;
        ``offset`` (float64 per point) is a polygon offset for PolygonMode POINT."""
        from . import clip_lines as cl
        from .points import rasterize_points

        t_start = time.perf_counter()
        rows = pts if elements is None else elements[pts]
        clip = vs["clip"]
        keep = cl.inside_volume(clip[rows])
        st.clipped = int(keep.size - np.count_nonzero(keep))
        rows = rows[keep]
        st.points = int(rows.shape[0])
        prim = np.flatnonzero(keep) if prim_of_point is None else \
            np.asarray(prim_of_point)[keep]
        xw, yw, zw, _ = geometry.window_transform(clip[rows], self.s.viewport, self.s.depth_range)
        eye = None
        if vs.get("eye_source") is not None and not self.s.vp_mode and \
                self.s.point_attenuation != (1.0, 0.0, 0.0):
            eye = transform_points(self.s.modelview, vs["eye_source"])
        width = self._point_widths(vs["out"], rows, eye)
        t_geo = time.perf_counter()
        pf = rasterize_points(xw, yw, width, (self.s.width, self.s.height),
                              subpixel_bits=self.s.subpixel_bits, engine=self.s.staged_engine)
        st.seconds["geometry"] = t_geo - t_start
        st.seconds["raster"] = time.perf_counter() - t_geo
        sel = rows[pf.point]
        attrs = {k: np.ascontiguousarray(vs["vattrs"][k][sel]) for k in names}
        z = np.clip(zw[pf.point].astype(np.float64), 0.0, 1.0).astype(np.float32)
        frags = Fragments(pf.x.astype(np.int32), pf.y.astype(np.int32), z,
                          prim[pf.point].astype(np.int32), np.ones(len(pf), bool), attrs, {})
        depth_offset = None if offset is None else np.asarray(offset, np.float64)[keep][pf.point]
        return frags, depth_offset

    def _line_fragments(self, st, vs, names, asm, elements, mode, offset=None,
                        prim_of_seg=None):
        """Clip, window-transform, rasterize (diamond exit, width, stipple) and interpolate
        line segments; ``offset`` (float64 per segment) is a polygon offset for PolygonMode
        LINE, ``prim_of_seg`` the primitive number of each segment (default: LINES numbers
        its segments, strips and loops are one primitive). Returns (Fragments, depth offset
        or None, ``lod_fn(unit, texture)`` giving lambda' of the fragments or None)."""
        from . import clip_lines as cl
        from .lines import line_parameter, rasterize_lines, stipple_counters, \
            stipple_mask

        t_start = time.perf_counter()
        seg = asm.seg if elements is None else elements[asm.seg]
        vattrs = vs["vattrs"]
        flat = self.s.shade_model == gl.FLAT
        prov = None if not flat else (asm.provoking if elements is None
                                      else elements[asm.provoking])
        blocks = [vs["clip"]] + [vattrs[k] for k in names]
        rows = np.concatenate(blocks, axis=1).astype(np.float32)
        ra, rb = rows[seg[:, 0]], rows[seg[:, 1]]
        if flat:
            # Flat shading: both ends take the provoking vertex's colors (Table 2.9).
            for i, k in enumerate(names):
                if k in ("COL0", "COL1"):
                    c = slice(4 + 4 * i, 8 + 4 * i)
                    ra[:, c] = rows[prov, c]
                    rb[:, c] = rows[prov, c]
        keep, ra, rb, clipped = cl.clip_lines(ra, rb)
        st.clipped = int(np.count_nonzero(clipped))
        st.culled = 0
        ks = np.flatnonzero(keep)
        st.segments = int(ks.shape[0])
        ra, rb = ra[ks], rb[ks]
        group = asm.group[ks]
        if prim_of_seg is None:
            prim_of_seg = ks if mode == gl.LINES else np.zeros(ks.shape[0], np.int64)
        else:
            prim_of_seg = np.asarray(prim_of_seg)[ks]
        ends = np.concatenate([ra[:, None, :4], rb[:, None, :4]], axis=1).reshape(-1, 4)
        xw, yw, zw, inv_w = geometry.window_transform(ends, self.s.viewport, self.s.depth_range)
        xw, yw, zw, inv_w = (v.reshape(-1, 2) for v in (xw, yw, zw, inv_w))
        width = int(max(1.0, np.floor(min(self.s.line_width, self.s.max_line_width) + 0.5)))
        t_geo = time.perf_counter()
        lf = rasterize_lines(xw, yw, width, subpixel_bits=self.s.subpixel_bits,
                             engine=self.s.staged_engine)
        st.seconds["geometry"] = t_geo - t_start
        st.seconds["raster"] = time.perf_counter() - t_geo
        live = (lf.x >= 0) & (lf.x < self.s.width) & (lf.y >= 0) & (lf.y < self.s.height)
        if gl.LINE_STIPPLE in self.s.enables:
            r, pattern = self.s.line_stipple
            s0 = stipple_counters(lf.count, group)
            live &= stipple_mask(s0[lf.seg] + lf.k, r, pattern)
        t = line_parameter(lf, self.s.subpixel_bits)[live]
        sg = lf.seg[live]
        bary = np.zeros((t.shape[0], 3), np.float64)
        bary[:, 0] = 1.0 - t
        bary[:, 1] = t
        iw = np.ones((ks.shape[0], 3), np.float64)
        iw[:, :2] = inv_w
        pw = raster.perspective_weights(bary, sg, iw, self.s.staged_engine)
        attrs = {}
        for i, k in enumerate(names):
            vals = np.zeros((ks.shape[0], 3, 4), np.float32)
            vals[:, 0] = ra[:, 4 + 4 * i:8 + 4 * i]
            vals[:, 1] = rb[:, 4 + 4 * i:8 + 4 * i]
            attrs[k] = raster.interpolate_weighted(pw, sg, vals, self.s.staged_engine)
        z3 = np.zeros((ks.shape[0], 3), np.float32)
        z3[:, :2] = zw
        z = raster.interpolate_depth(bary, sg, z3)
        frags = Fragments(lf.x[live].astype(np.int32), lf.y[live].astype(np.int32), z,
                          prim_of_seg[sg].astype(np.int32), np.ones(sg.shape[0], bool),
                          attrs, {})
        depth_offset = None if offset is None else np.asarray(offset, np.float64)[ks][sg]
        # Texture LOD of a line (§3.8.8): rho = |d(u, v, w)/dt| / l, the derivative along the
        # segment per unit of window length. The triangle LOD code evaluates exactly that when
        # both barycentric "pixel steps" are the step along the line, d(1-t, t, 0)/ds.
        one = float(1 << self.s.subpixel_bits)
        ln = np.hypot((lf.X[:, 1] - lf.X[:, 0]).astype(np.float64),
                      (lf.Y[:, 1] - lf.Y[:, 0]).astype(np.float64)) / one
        inv_l = np.where(ln > 0, 1.0 / np.where(ln > 0, ln, 1.0), 0.0)
        dstep = np.stack([-inv_l, inv_l, np.zeros_like(inv_l)], axis=1)
        rr = raster.RasterResult(frags.x, frags.y, sg, bary, dstep, dstep)
        tex_names = {int(k[3:]): i for i, k in enumerate(names) if k.startswith("TEX")}

        def lod_fn(unit, texture):
            i = tex_names.get(unit)
            if i is None:
                return None
            vals = np.zeros((ks.shape[0], 3, 4), np.float32)
            vals[:, 0] = ra[:, 4 + 4 * i:8 + 4 * i]
            vals[:, 1] = rb[:, 4 + 4 * i:8 + 4 * i]
            return self._texture_lod(texture, rr, iw, vals)

        return frags, depth_offset, lod_fn

    def _polygon_offset(self, xw, yw, zw, tris) -> np.ndarray:
        """o = m * factor + r * units (§3.5.5, eq. 3.9) per triangle, float64 (T,), with m of
        eq. 3.8 (:meth:`_max_depth_slope`) and r one step of the depth buffer."""
        return self._max_depth_slope(xw, yw, zw, tris) * self.s.polygon_offset.factor + \
            depth_resolution(self.framebuffer) * self.s.polygon_offset.units
