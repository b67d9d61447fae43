"""The cell-projection renderer: Weiler, Kraus & Ertl's method run through the emulated GL.

>>> import celproj
>>> from celproj.mesh.generators import box
>>> res = celproj.render(box(3), size=(64, 64))                      # doctest: +SKIP
>>> res.image.shape, res.stats["counts"]["cells"]                    # doctest: +SKIP
((64, 64, 4), 135)

What happens (docs/cell_projection.md):

1. **Once per mesh** (:class:`Renderer`): the view-independent cell table
   (:func:`celproj.projection.attributes.build_table`, about 70 bytes per cell) from which the
   vertex arrays of the slide "Vertex Attributes" are expanded, per vertex of every face of
   every cell, for each draw's cells only (the whole mesh's 12-vertex arrays, 576 bytes per
   cell and as many again for the edge fix, are built only for draw observers).
2. **Once per render**: a :class:`gpuemu.Context`, the model's vertex program
   (``cellproj.vp``), ``TrackMatrixNV(MODELVIEW_PROJECTION_NV)`` and the view's program
   parameters (``c[12]`` towards the viewer, ``c[8]`` the invalid value and ``1/D``), the
   path's fragment stage and textures (:mod:`celproj.projection.paths`), the model's blend
   state (:mod:`celproj.projection.models`), back-face culling so only front faces of every cell remain.
3. **Per view**: the cell order (only for non-commutative blending), then one draw per batch
   of cells in that order, of the faces GL will not cull (:mod:`celproj.projection.precull`:
   GL's facing test on the same bits, before the vertex stage). Batches only bound memory:
   fragments blend in submission order either way, and the image is bit for bit that of one
   draw of all faces.

The options are checked first, all of them, by :func:`celproj.projection.options.validate_options`;
:meth:`Renderer.render` then runs one method per step (context set-up, order, drawing,
statistics).

Images: :attr:`RenderResult.pixels` is the framebuffer as GL reads it (row 0 at the bottom);
:attr:`RenderResult.image` is the same flipped for display and files (row 0 at the top).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

from gpuemu import gl

from ..errors import RenderError
from ..mesh.load import load_mesh
from ..mesh.tetmesh import TetMesh
from ..optics.transfer import DEFAULT_EXTINCTION, default_tf, load_tf
from ..result import RenderResult
from .attributes import build_table, program_parameters, translation
from .camera import Camera
from .models import ModelRequest, model_setup
from .options import (ALL_PATHS, DEFAULT_BATCH_CELLS, DEFAULT_EDGE_FIX, DEFAULT_SIZE,
                      DEFAULT_TABLE_SIZE, DEFAULT_VIEW, EXTRA_PATHS, FORCEABLE, RenderOptions,
                      left_out_part, resolve_camera, validate_force, validate_options)
from .paths import TableResources, get_path

__all__ = ["render", "Renderer", "RenderResult", "load_mesh", "load_tf", "default_tf",
           "RenderError", "ALL_PATHS", "EXTRA_PATHS", "FORCEABLE", "left_out_part",
           "DEFAULT_SIZE", "DEFAULT_VIEW", "DEFAULT_TABLE_SIZE", "DEFAULT_BATCH_CELLS",
           "DEFAULT_EDGE_FIX", "DEFAULT_EXTINCTION"]


def _forced_lighting(text: str) -> str:
    """``text`` with the lit isosurface program's lighting block (gradient normalisation,
    ambient, one light: DP3/MAX/MAD) inserted before ``END``, into temporaries only: every
    output is written before, so the image cannot change (``force=("lighting",)``)."""
    block = ["# force=lighting: the lighting instructions of cellproj_isolit.vp (one light),",
             "# results in temporaries only (no output register changes)",
             "DP3 R1.w, v[COL0], v[COL0];", "RSQ R1.w, R1.w;", "MUL R1.xyz, v[COL0], R1.w;",
             "MOV R3, c[30];", "DP3 R2, R1, c[12];", "MAX R2, R2, -R2;",
             "MAD R3, c[33], R2, R3;"]
    i = text.rindex("END")
    return text[:i] + "\n".join(block) + "\n" + text[i:]


#: The float path's vertex program for perspective cameras (docs/cell_projection.md,
#: "Perspective").
PERSPECTIVE_PROGRAM = "weiler2002/cellproj_perspective.vp"


def _perspective_check(setup, opts) -> str | None:
    """A perspective camera on the float path: the emulated programs it has are the default
    emission-absorption ones (cellproj.vp's perspective variant); the edge fix (a rewrite of
    cellproj.vp) is not made for it. Returns the note saying the default edge fix is off (None
    when it was off), raises RenderError for what cannot render in perspective."""
    if setup.vertex_program_text is not None or setup.shader is not None or \
            setup.stage is not None or setup.vertex_program != "weiler2002/cellproj.vp":
        raise RenderError(f"a perspective camera on the float path renders the models of "
                          f"cellproj.vp (ea); model {setup.name!r} has programs of its own "
                          f"that are orthographic only: use path 'reference' or 'raycast'")
    if opts.path == "radeon9700" and setup.table != "3d":
        raise RenderError(f"the radeon9700 path renders the models with the 3D table (ea, "
                          f"absorption), not {setup.name!r}: use path 'float' or 'reference'")
    if opts.edge_fix:
        if opts.edge_fix_asked:
            raise RenderError("--edge-fix on is a rewrite of the orthographic cellproj.vp; "
                              "the perspective program renders without it (edge_fix='off')")
        opts.edge_fix = False
        return ("edge fix off: a perspective camera renders with "
                f"{PERSPECTIVE_PROGRAM}, which the edge fix does not rewrite")
    return None


def _default_edge_fix_fails(setup, path: str) -> str | None:
    """Why the default edge fix cannot rewrite ``setup``'s vertex program, or None if it can.

    A program that does not assemble at all gets None (its load reports the assembler's error);
    one that assembles but has no routing instruction or free temporaries gets the reason,
    also as a warning.
    """
    import warnings

    from .edges import apply_edge_fix

    text, source = get_path(path).vertex_program(setup)
    try:
        apply_edge_fix(text, centred_min_texture=(path == "geforce3"),
                       centred_length_axis=(path in ("geforce3", "radeon8500")
                                            and setup.table == "3d"), source=source)
        return None
    except ValueError as exc:
        from gpuemu import ProgramError, vp
        try:
            vp.assemble(text, source=source)
        except ProgramError:
            return "the edge fix is off: the model's vertex program does not assemble"
        note = f"the edge fix is off (the default could not apply it): {exc}"
        warnings.warn(note, UserWarning, stacklevel=4)
        return note


@dataclass
class _Run:
    """What one render builds before it draws (:meth:`Renderer._resources`)."""

    path: object                 # the path object (celproj.projection.paths)
    forced: list                 # the force= parts that apply, in FORCEABLE order
    precision: str
    res: TableResources
    table: object                # celproj.projection.attributes.CellTable
    thickness: float             # D, the longest edge: c[8].y = 1/D
    centred_length: bool         # the edge fix's texel-centred length axis is in use
    s_range: tuple = (0.0, 1.0)  # the scalar mapping of the table
    whole: bool = False          # the whole mesh's vertex arrays (else each draw's own)
    program_text: str = ""       # the vertex program as loaded (set by _context)
    precull: str = ""            # "on", or why the faces are culled in GL only (set by _draw)


# ------------------------------------------------------------------------------ progress
class _Progress:
    """A one-line progress bar on stderr, only on a terminal."""

    def __init__(self, total: int, enabled, unit: str = "cells") -> None:
        self.unit = unit
        self.total = max(int(total), 1)
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)
        self.start = time.perf_counter()
        self.shown = False

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        el = time.perf_counter() - self.start
        if el < 1.0 and done < self.total:
            return
        frac = done / self.total
        bar = "#" * int(30 * frac)
        eta = el / frac - el if frac > 0 else 0.0
        sys.stderr.write(f"\rcelproj: [{bar:<30}] {100 * frac:5.1f}% "
                         f"{done}/{self.total} {self.unit}"
                         f"  {el:5.1f}s, ~{eta:4.0f}s left ")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _edge_attribs():
    from .edges import EDGE_FIX_ATTRIBS
    return EDGE_FIX_ATTRIBS


def _tf_settings(tf) -> dict:
    """``tf_range`` (the scalars the map spans) and ``extinction_unit`` (what its opacity means)
    for the ``--json`` settings."""
    if tf is None:
        return {}
    return {"tf_range": [float(v) for v in tf.domain], "extinction_unit": tf.extinction_unit}


# ------------------------------------------------------------------------------ renderer
class Renderer:
    """A mesh prepared for cell projection: the vertex arrays are built once (per scalar
    mapping) and reused by every :meth:`render` (view independence).

    Parameters
    ----------
    mesh : TetMesh, path or None
        None: the default scene (the combustion chamber).
    scalar : str, optional
        Point field to render.
    """

    def __init__(self, mesh=None, scalar: str | None = None, q_path=None) -> None:
        t0 = time.perf_counter()
        self.mesh = load_mesh(mesh, scalar, q_path)
        if self.mesh.n_cells == 0:
            raise RenderError("the mesh has no cells")
        if not self.mesh.max_edge_length() > 0:
            # every cell is a point: nothing to project, and no length D to scale by
            b = self.mesh.corners
            span = float(np.max(b[1] - b[0]))
            raise RenderError(
                f"all {self.mesh.n_cells} cells have zero size: " +
                ("the vertices coincide" if span == 0 else
                 f"the mesh spans {span:.3g}, and its edge lengths underflow float64") +
                "; nothing to render")
        self.load_seconds = time.perf_counter() - t0
        self._tables: dict = {}
        self._arrays: dict = {}
        #: Expand the vertex arrays per draw from the cell table (bounded memory; False: the
        #: whole mesh's arrays, built once, as ``draw_observers`` always get them)
        self.stream_arrays = True
        self._edge_attribs: dict = {}
        self.mesh_label = "default scene (combustion chamber)" if mesh is None else \
            (str(mesh) if isinstance(mesh, (str, bytes)) or hasattr(mesh, "__fspath__")
             else (self.mesh.name or "TetMesh"))

    def table(self, s_range, recentre="auto"):
        """The :class:`~celproj.projection.attributes.CellTable` for the scalar mapping
        ``s_range`` (cached), relative to the origin
        :func:`celproj.projection.attributes.recentre_origin` picks with ``recentre``."""
        key = (float(s_range[0]), float(s_range[1]), str(recentre))
        t = self._tables.get(key)
        if t is None:
            try:
                t = build_table(self.mesh, key[:2], recentre=recentre)
            except ValueError as exc:
                raise RenderError(str(exc)) from None
            self._tables = {key: t}          # one mapping kept
            self._arrays = {}
            self._edge_attribs = {}
        return t

    def arrays(self, s_range, recentre="auto"):
        """The whole mesh's vertex arrays for the scalar mapping ``s_range`` (cached; 12
        vertices of 48 bytes per cell: a render builds them only with ``draw_observers`` or
        ``stream_arrays = False``)."""
        key = (float(s_range[0]), float(s_range[1]), str(recentre))
        t = self.table(s_range, recentre)
        a = self._arrays.get(key)
        if a is None:
            a = t.arrays()
            self._arrays = {key: a}          # one mapping kept: they are large
            self._edge_attribs = {}
        return a

    def edge_fix_attributes(self, arrays) -> dict:
        """The edge fix's extra vertex arrays (attributes 9-11) for ``arrays`` (cached)."""
        a = self._edge_attribs.get(id(arrays))
        if a is None:
            from .edges import edge_fix_attributes
            a = edge_fix_attributes(arrays)
            self._edge_attribs = {id(arrays): a}
        return a

    def _streams(self, arrays, edge_fix: bool) -> list:
        """``(attribute, float32 (V, 4) or None)`` of the vertex arrays ``arrays`` (None: only
        which attributes), the edge fix's 9-11 with ``edge_fix``."""
        attrs = [0, 3, 8] + (sorted(_edge_attribs()) if edge_fix else [])
        if arrays is None:
            return [(a, None) for a in attrs]
        out = [(0, arrays.position), (3, arrays.color), (8, arrays.texcoord)]
        if edge_fix:
            out += sorted(self.edge_fix_attributes(arrays).items())
        return out

    def render(self, *, size=None, path: str = "geforce3", model: str = "ea",
               tf=None, iso=None, lights=None, view=DEFAULT_VIEW, zoom: float = 1.0,
               camera: Camera | None = None, table_size: int = DEFAULT_TABLE_SIZE,
               length_size: int | None = None, min_texture_size: int = 32,
               precision: str | None = None, batch_cells: int = DEFAULT_BATCH_CELLS,
               ordering: str = "auto", progress=None, engine: str = "fused",
               model_options: dict | None = None, edge_fix=None,
               reference_tol: float = 1e-6, force=(), recentre="auto",
               draw_observers=(), scalar_range=None, unit_distance=None,
               precull: bool = True) -> RenderResult:
        """Render one image. Parameters as :func:`render`.

        The steps, one method each: the options checked (:func:`validate_options`) and the
        model's setup (:meth:`_model`), the table geometry and vertex arrays
        (:meth:`_resources`), the context and its state (:meth:`_context`), the visibility
        order (:meth:`_order`), the draws (:meth:`_draw`), the ``--json`` object
        (:meth:`_statistics`).
        """
        force = validate_force(force, path)
        t_start = time.perf_counter()
        if path == "raycast":
            # The multi-pass ARB_fragment_program ray caster of the second seed; it refuses
            # the options it cannot honour (iso-values, lights, the edge fix) with a
            # RenderError. Its own options (max_passes, time_limit, ...) come as model_options.
            from ..raycast.caster import render_for_path
            if camera is not None:
                camera = resolve_camera(self.mesh, camera, size)
            if scalar_range is not None or unit_distance is not None:
                tf = load_tf(tf, self.mesh, scalar_range=scalar_range,
                             unit_distance=unit_distance)
            return render_for_path(
                self, size=size, model=model, tf=tf, view=view, zoom=zoom, camera=camera,
                table_size=table_size, length_size=length_size, engine=engine, iso=iso,
                lights=lights, edge_fix=edge_fix, **(model_options or {}))
        opts = validate_options(
            self.mesh, size=size, path=path, model=model, tf=tf, iso=iso, lights=lights,
            view=view, zoom=zoom, camera=camera, table_size=table_size,
            length_size=length_size, min_texture_size=min_texture_size, precision=precision,
            batch_cells=batch_cells, ordering=ordering, progress=progress, engine=engine,
            model_options=model_options, edge_fix=edge_fix, reference_tol=reference_tol,
            force=force, recentre=recentre, draw_observers=draw_observers, precull=precull,
            scalar_range=scalar_range, unit_distance=unit_distance)
        setup, req, fix_note = self._model(opts)
        if path == "reference":
            return self._render_reference(setup, opts.camera, opts.width, opts.height, t_start,
                                          reference_tol, progress, req, table_size)
        times = {}
        run = self._resources(opts, setup, times)
        ctx, source, path_info, invalid = self._context(opts, setup, run)
        times["setup"] = time.perf_counter() - t_start
        order, order_info = self._order(opts, setup, run, times)
        counts = self._draw(ctx, opts, run, order, times)
        pixels = ctx.ReadPixels(0, 0, opts.width, opts.height, gl.RGBA, gl.FLOAT)
        times["total"] = time.perf_counter() - t_start
        stats = self._statistics(opts, setup, run, ctx, counts, times, source=source,
                                 path_info=path_info, invalid=invalid, order_info=order_info,
                                 fix_note=fix_note)
        return RenderResult(np.ascontiguousarray(pixels, np.float32), stats, opts.camera,
                            run.path.color_format)

    # ---- the steps of render()
    def _model(self, opts: RenderOptions):
        """The model's :class:`~celproj.projection.models.ModelSetup` for ``opts``, the request
        it was made from, and the note saying why the default edge fix is off (or None)."""
        mesh = self.mesh
        req = ModelRequest(tf=opts.tf, iso=opts.iso, lights=opts.lights, path=opts.path,
                           scalar_range=mesh.scalar_range, options=dict(opts.model_options),
                           default_tf=lambda: default_tf(mesh),
                           bounds=mesh.corners,
                           edge_fix=opts.edge_fix, origin=opts.origin)
        try:
            setup = model_setup(opts.model, req)
            fix_note = None
            if opts.camera.is_perspective and opts.path in ("float", "radeon9700"):
                fix_note = _perspective_check(setup, opts)
                if fix_note is not None:
                    req.edge_fix = False
                    setup = model_setup(opts.model, req)
            elif opts.edge_fix and not opts.edge_fix_asked and opts.path != "reference":
                fix_note = _default_edge_fix_fails(setup, opts.path)
                if fix_note is not None:
                    # The fix was the default, not asked for: this model's program cannot take
                    # it, so the model renders as the slides do (asked for, it is an error).
                    opts.edge_fix = False
                    req.edge_fix = False
                    setup = model_setup(opts.model, req)
        except (ValueError, TypeError) as exc:
            raise RenderError(str(exc)) from None
        return setup, req, fix_note

    def _resources(self, opts: RenderOptions, setup, times: dict) -> "_Run":
        """What the drawing needs besides the context: the forced parts that apply, the path,
        the table geometry (:class:`~celproj.projection.paths.TableResources`) and the vertex
        arrays (``times["arrays"]``)."""
        mesh = self.mesh
        # Only what the model really leaves out can be forced on; the rest of ``force`` is moot.
        model_left = {left_out_part(t) for t in setup.left_out}
        forced = [f for f in FORCEABLE if f in opts.force and f in model_left
                  and not (f == "table_3d" and opts.path == "float")]   # the float path: no table
        precision = opts.resolved_precision()
        # Scalar mapping: table nodes at the TF's domain ends (or the iso range for models
        # without a TF), texel centres on the nodes.
        if setup.tf is not None:
            nodes = setup.tf.domain
        else:
            lo, hi = mesh.scalar_range
            nodes = (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)
        arrays_t0 = time.perf_counter()
        n_l = opts.length_size
        probe = TableResources(nodes, opts.table_size, n_l, 1.0, opts.min_texture_size,
                               precision)
        table = self.table(probe.s_range, opts.recentre)
        D = float(table.max_scale)
        # Both cards' 3D tables clamp at the first length texel centre (notes 1b): the fix maps
        # l/D onto texel-centred length nodes on the GeForce3 and the Radeon 8500 alike.
        centred_length = (opts.edge_fix and opts.path in ("geforce3", "radeon8500")
                          and setup.table == "3d")
        res = TableResources(nodes, opts.table_size, n_l, D, opts.min_texture_size, precision,
                             edge_fix=opts.edge_fix, centred_length=centred_length,
                             force_3d="table_3d" in forced)
        times["arrays"] = time.perf_counter() - arrays_t0
        return _Run(path=get_path(opts.path), forced=forced, precision=precision, res=res,
                    table=table, thickness=D, centred_length=centred_length,
                    s_range=probe.s_range)

    def _context(self, opts: RenderOptions, setup, run: "_Run"):
        """A :class:`gpuemu.Context` with the render's whole state: the vertex program (edge
        fix, forced lighting), matrices and parameters, vertex arrays, the path's fragment
        stage and textures, culling, blending, depth and alpha tests, cleared. Returns the
        context, the program's source name, the path's setup (``path_setup``) and the
        invalid ray parameter ``c[8].x``."""
        from gpuemu import Context

        cam, pth, forced, arrays = opts.camera, run.path, run.forced, run.table
        depth_on = bool(setup.depth_test) or "depth_buffer" in forced
        ctx = Context(opts.width, opts.height, color=pth.color_format, depth=depth_on,
                      engine=opts.engine)
        for o in opts.draw_observers:
            ctx.add_draw_observer(o)
        perspective = cam.is_perspective
        if perspective:
            from gpuemu import programs
            text, source = programs.read(PERSPECTIVE_PROGRAM), PERSPECTIVE_PROGRAM
        else:
            text, source = pth.vertex_program(setup)
        edge_params = {}
        if opts.edge_fix:
            from .edges import apply_edge_fix, edge_fix_parameters
            try:
                text = apply_edge_fix(text, centred_min_texture=(opts.path == "geforce3"),
                                      centred_length_axis=run.centred_length, source=source)
            except ValueError as exc:
                raise RenderError(f"--edge-fix: {exc}") from None
            source += " + edge fix"
            edge_params = edge_fix_parameters(opts.min_texture_size,
                                              opts.length_size if run.centred_length else None)
        if "lighting" in forced:
            text = _forced_lighting(text)
            source += " + forced lighting instructions"
        run.program_text = text
        data = text.encode()
        ctx.LoadProgramNV(gl.VERTEX_PROGRAM_NV, 1, len(data), data)
        err = ctx.GetError()
        if err:
            log = "; ".join(str(e) for e in ctx.error_log[-1:])
            raise RenderError(f"vertex program {source} did not load: {log}")
        ctx.BindProgramNV(gl.VERTEX_PROGRAM_NV, 1)
        ctx.Enable(gl.VERTEX_PROGRAM_NV)
        ctx.Viewport(*cam.viewport)
        ctx.MatrixMode(gl.PROJECTION)
        ctx.LoadMatrixf(np.asarray(cam.projection, np.float64).T.ravel())
        ctx.MatrixMode(gl.MODELVIEW)
        # Re-centred arrays hold v - o: the translation T(o) is folded into the modelview in
        # float64 before LoadMatrixf (celproj.projection.attributes, "positions far from the
        # origin").
        ctx.LoadMatrixf((np.asarray(cam.modelview, np.float64)
                         @ translation(arrays.origin)).T.ravel())
        ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 0, gl.MODELVIEW_PROJECTION_NV, gl.IDENTITY_NV)
        # c[8].x, the invalid ray parameter: the slides' 1000 for meshes whose longest edge D is
        # at most 1, else 1000 D. It must exceed every cell's longest edge (invalid / scale > 1
        # clamps in the minimum), and the edge-artifact band (beta_j < lambda_exit / invalid,
        # docs/cell_projection.md) keeps the relative width it has with the slides' value.
        invalid = 1000.0 * max(1.0, run.thickness)
        params = program_parameters(cam, run.thickness, invalid=invalid, origin=arrays.origin)
        if perspective:
            # c[12] = (E, 1): the eye in the arrays' coordinates (relative to their origin)
            params[12] = np.append(cam.eye_point() - arrays.origin, 1.0).astype(np.float32)
        for i in (8, 11, 12, 18, 19, 20):
            ctx.ProgramParameter4fvNV(gl.VERTEX_PROGRAM_NV, i, params[i])
        for i, v in {**edge_params, **setup.parameters}.items():
            ctx.ProgramParameter4fvNV(gl.VERTEX_PROGRAM_NV, int(i), np.asarray(v, np.float32))
        # the vertex arrays: the whole mesh's once here, or each draw's own (_draw)
        run.whole = bool(opts.draw_observers) or not self.stream_arrays
        streams = self._streams(self.arrays(run.s_range, opts.recentre) if run.whole else
                                None, opts.edge_fix)
        for attr, arr in streams:
            if arr is not None:
                ctx.VertexAttribPointerNV(attr, 4, gl.FLOAT, 0, arr)
            ctx.EnableClientState(gl.VERTEX_ATTRIB_ARRAY0_NV + attr)
        # the plugged stages' own (staged) kernels: Numba's behind the fused engine
        if perspective and opts.path == "float":
            from .paths.float_ import PerspectiveFloatShader
            shader = PerspectiveFloatShader(setup, run.res)
            ctx.set_fragment_shader(shader)
            path_info = dict(shader.info)
        elif perspective and opts.path != "radeon9700":
            raise RenderError(f"path {opts.path!r} has no perspective fragment stage")
        else:
            path_info = pth.configure(ctx, setup, run.res,
                                      engine="numba" if opts.engine == "fused" else opts.engine)
        ctx.Enable(gl.CULL_FACE)
        ctx.CullFace(gl.BACK)
        b = setup.blend
        if b.enabled:
            ctx.Enable(gl.BLEND)
            ctx.BlendFunc(b.src, b.dst)
            ctx.BlendEquation(b.equation)
        elif "blending" in forced:
            # src * 1 + dst * 0 = src: the blend stage runs, the image stays.
            ctx.Enable(gl.BLEND)
            ctx.BlendFunc(gl.ONE, gl.ZERO)
            ctx.BlendEquation(gl.FUNC_ADD)
        if setup.depth_test:
            ctx.Enable(gl.DEPTH_TEST)
            ctx.DepthFunc(gl.LESS)
        elif "depth_buffer" in forced:
            # Test and writes run; ALWAYS passes every fragment, so the image stays.
            ctx.Enable(gl.DEPTH_TEST)
            ctx.DepthFunc(gl.ALWAYS)
            ctx.DepthMask(gl.TRUE)
        if setup.alpha_test is not None:
            ctx.AlphaFunc(*setup.alpha_test)
            ctx.Enable(gl.ALPHA_TEST)
        ctx.ClearColor(*setup.clear_color)
        ctx.Clear(gl.COLOR_BUFFER_BIT | (gl.DEPTH_BUFFER_BIT if depth_on else 0))
        err = ctx.GetError()
        if err:
            raise RenderError(f"GL error during setup: {'; '.join(str(e) for e in ctx.error_log)}")
        return ctx, source, path_info, invalid

    def _order(self, opts: RenderOptions, setup, run: "_Run", times: dict):
        """The cells in drawing order (``times["sort"]``) and the ordering's report (None when
        none was computed)."""
        mesh = self.mesh
        t0 = time.perf_counter()
        towards = opts.camera.towards_viewer()
        order_info = None
        if setup.sort or "sort" in run.forced:
            from .ordering import visibility_order
            if opts.camera.is_perspective:
                # MPVO from the eye point: each interior face orders its two cells as seen
                # from E (celproj.projection.ordering)
                o = visibility_order(mesh, eye=opts.camera.eye_point(), method=opts.ordering)
            else:
                o = visibility_order(mesh, direction=-towards, method=opts.ordering)
            order = o.order
            order_info = {"method": o.method, "exact": bool(o.exact),
                          "cycles_broken": int(o.cycles_broken)}
        if not setup.sort:
            # force=sort: the order is computed (its time counted) and not used, so the
            # commutative blend's float rounding, and the image, stay those of mesh order.
            if order_info is not None:
                order_info["forced"] = "computed, not used (mesh order drawn)"
            order = np.arange(mesh.n_cells, dtype=np.int64)
        times["sort"] = time.perf_counter() - t0
        return order, order_info

    def _draw(self, ctx, opts: RenderOptions, run: "_Run", order, times: dict) -> dict:
        """The cells' faces in ``order``, ``batch_cells`` cells per draw; the pipeline's counts
        summed over the draws, its phase times into ``times``.

        Each draw's vertex arrays are expanded from the cell table for its cells only
        (:meth:`~celproj.projection.attributes.CellTable.arrays`, ``DrawArrays``), so memory
        is bounded by the batch; with ``run.whole`` (draw observers, ``stream_arrays =
        False``) the whole mesh's arrays are bound once and each draw is ``DrawElements``
        of its cells' vertices (the element values name cell and face for ``debug-pixel``).
        The arrays and the fragments are the same either way, in the same order.

        With ``opts.precull`` the faces GL would cull without clipping them are left out
        (:mod:`celproj.projection.precull`, the same test on the same bits): the vertex stage
        runs on the others only, the image is the same, and the counts say what GL would have
        counted (``culled`` includes the faces left out, ``precull`` how many)."""
        mesh = self.mesh
        t0 = time.perf_counter()
        test, why = None, "off (precull=False)"
        if opts.precull:
            from gpuemu import vp

            from .precull import facing_test
            test, why = facing_test(ctx, vp.assemble(run.program_text), run.table)
        run.precull = "on" if test is not None else why
        bar = _Progress(mesh.n_cells, opts.progress)
        order = np.asarray(order, np.int64)
        per = max(int(opts.batch_cells), 1)
        stage = {"vertex": 0.0, "geometry": 0.0, "raster": 0.0, "interpolate": 0.0,
                 "shade": 0.0, "ops": 0.0, "fused": 0.0}
        counts = {"vertices": 0, "primitives": 0, "culled": 0, "fragments": 0, "killed": 0,
                  "blended": 0, "written": 0, "clipped": 0, "precull": 0}
        ar12 = np.arange(12, dtype=np.uint32)
        try:
            for start in range(0, order.size, per):
                cells = order[start:start + per]
                keep = None
                if test is not None:
                    keep = test.submitted(cells)                       # (B, 4)
                    left = int(keep.size - np.count_nonzero(keep))
                    counts["precull"] += left
                    counts["primitives"] += left
                    counts["culled"] += left
                if run.whole:
                    idx = (cells.astype(np.uint32)[:, None] * np.uint32(12) + ar12)
                    if keep is not None:
                        idx = idx.reshape(-1, 4, 3)[keep]
                    idx = idx.reshape(-1)
                    if idx.size:
                        ctx.DrawElements(gl.TRIANGLES, idx.size, gl.UNSIGNED_INT, idx)
                else:
                    faces = keep if keep is not None else np.ones((cells.size, 4), bool)
                    arrays = run.table.arrays(cells, faces)
                    idx = arrays.cell
                    if idx.size:
                        streams = [(0, arrays.position), (3, arrays.color),
                                   (8, arrays.texcoord)]
                        if opts.edge_fix:
                            streams += sorted(run.table.edge_fix_arrays(cells, faces).items())
                        for attr, arr in streams:
                            ctx.VertexAttribPointerNV(attr, 4, gl.FLOAT, 0, arr)
                        ctx.DrawArrays(gl.TRIANGLES, 0, idx.size)
                    del arrays
                if idx.size:
                    st = ctx.last_draw
                    for k in stage:
                        stage[k] += st.seconds.get(k, 0.0)
                    for k in counts:
                        if k != "precull":
                            counts[k] += getattr(st, k)
                bar.update(min(mesh.n_cells, start + per))
        finally:
            bar.close()
        if ctx.GetError():
            raise RenderError(f"GL error while drawing: {'; '.join(str(e) for e in ctx.error_log)}")
        draw = time.perf_counter() - t0
        times["vertex"] = stage["vertex"] + stage["geometry"]
        times["raster"] = stage["raster"] + stage["interpolate"]
        times["fragment"] = stage["shade"]
        times["blend"] = stage["ops"]
        # the fused engine's routine: rasterize, shade and blend in one (its triangle set-up
        # and binning count as raster)
        times["fused"] = stage["fused"]
        times["fetch"] = max(draw - sum(stage.values()), 0.0)
        return counts

    def _statistics(self, opts: RenderOptions, setup, run: "_Run", ctx, counts: dict,
                    times: dict, *, source: str, path_info: dict, invalid: float, order_info,
                    fix_note) -> dict:
        """The ``--json`` object of a cell-projection render."""
        mesh, cam, path, res = self.mesh, opts.camera, opts.path, run.res
        front = counts["primitives"] - counts["culled"]
        left_out = [t for t in setup.left_out if left_out_part(t) not in run.forced]
        if path == "float":
            left_out.append("pre-integration table and minimum texture (exact per-fragment "
                            "arithmetic)")
        elif setup.table is None:
            left_out.append("pre-integration table (no model uses one)")
        notes = list(setup.notes) + ([fix_note] if fix_note else [])
        if setup.table is not None and path != "float":
            from .paths import table_texels
            if setup.shader is None and setup.stage is None:
                mx = float(table_texels(setup, res).max())
                if mx > 1.0:
                    notes.append(f"table values up to {mx:.3g} clamp to 1 in "
                                 f"{gl.name(setup.table_format)}")
        b = setup.blend
        view, zoom = opts.view, opts.zoom
        return {
            "settings": {
                "mesh": self.mesh_label, "scalar": mesh.scalar_name, "path": path,
                "model": setup.name, "tf": getattr(setup.tf, "name", None) if setup.tf else None,
                **_tf_settings(setup.tf),
                "iso": list(opts.iso), "size": f"{opts.width}x{opts.height}",
                "view": None if opts.camera_given else [float(v) for v in view],
                "zoom": None if opts.camera_given else float(zoom),
                "table_size": int(opts.table_size), "length_size": opts.length_size,
                "invalid_parameter": invalid,
                "thickness_range": run.thickness, "scalar_mapping": list(res.s_range),
                "precision": run.precision, "vertex_program": source,
                "blend": b.describe(), "depth_test": bool(setup.depth_test),
                "depth_buffer": ctx.framebuffer.depth is not None,
                "alpha_test": None if setup.alpha_test is None else
                [gl.name(setup.alpha_test[0]), float(setup.alpha_test[1])],
                "edge_fix": "on" if opts.edge_fix else "off",
                "recentre": opts.recentre, "origin": [float(v) for v in run.table.origin],
                "sorted": bool(setup.sort), "ordering": order_info,
                "framebuffer": run.path.color_format, "batch_cells": int(opts.batch_cells),
                "vertex_arrays": "whole mesh" if run.whole else "per draw",
                "engine": opts.engine, "path_setup": path_info,
                # culling before the vertex stage: "on", or why not (celproj.projection.precull)
                "precull": run.precull,
                "modelview": cam.modelview.tolist(), "projection": cam.projection.tolist(),
                "viewport": list(cam.viewport),
            },
            # Camera.load reads this key: a --json output is a --camera file.
            "camera": cam.to_dict(),
            "counts": {"cells": int(mesh.n_cells), "front_faces": int(front),
                       "back_faces": int(counts["culled"]),
                       "culled_before_vertex_stage": int(counts["precull"]),
                       "vertices": int(counts["vertices"]), "fragments": int(counts["fragments"]),
                       "blended": int(counts["blended"]), "killed": int(counts["killed"]),
                       "clipped_triangles": int(counts["clipped"])},
            "times": {k: round(v, 6) for k, v in times.items()},
            "cells_per_second": round(mesh.n_cells
                                      / max(times["total"] - times["arrays"], 1e-9), 1),
            # which engine drew (fused, or staged with the reason), draws per engine
            "engines": dict(ctx.engine_draws),
            "left_out": left_out,
            "forced": run.forced,
            "notes": list(self.mesh.notes) + notes,
        }

    def _render_reference(self, setup, cam, w, h, t_start, tol, progress, req, table_size):
        """``path="reference"``: the exact float64 ray caster of :mod:`celproj.reference`."""
        from ..reference import render_reference

        if setup.optical is None:
            raise RenderError(f"model {setup.name} has no optical model for the reference path")
        t0 = time.perf_counter()
        bar = _Progress(h, progress, "rows")
        kw = dict(setup.reference_options)
        if req.iso:
            kw["iso"] = list(req.iso)
        if req.lights:
            kw["lights"] = req.lights
        try:
            img, rstats = render_reference(self.mesh, cam, setup.tf, setup.optical, tol=tol,
                                           background=tuple(setup.clear_color),
                                           progress=lambda done, total: bar.update(done), **kw)
        except (ValueError, TypeError) as exc:
            raise RenderError(f"reference path: {exc}") from None
        finally:
            bar.close()
        trace = time.perf_counter() - t0
        times = {"setup": t0 - t_start, "trace": trace, "total": time.perf_counter() - t_start}
        scalar = {k: v for k, v in rstats.items()
                  if isinstance(v, (int, float, str, bool)) or v is None}
        stats = {
            "settings": {
                "mesh": self.mesh_label, "scalar": self.mesh.scalar_name, "path": "reference",
                "model": setup.name, "tf": getattr(setup.tf, "name", None) if setup.tf else None,
                **_tf_settings(setup.tf),
                "iso": list(req.iso), "size": f"{w}x{h}", "tol": tol,
                "reference_options": {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                                      for k, v in kw.items()},
                "modelview": cam.modelview.tolist(), "projection": cam.projection.tolist(),
                "viewport": list(cam.viewport), "framebuffer": "float64",
                "table_size": int(table_size),
            },
            "camera": cam.to_dict(),
            "counts": {"cells": int(self.mesh.n_cells), "pixels": int(w * h)},
            "times": {k: round(v, 6) for k, v in times.items()},
            "cells_per_second": round(self.mesh.n_cells / max(times["total"], 1e-9), 1),
            "reference": scalar,
            "left_out": ["the emulated pipeline (exact float64 ray casting, celproj.reference)"],
            "notes": list(self.mesh.notes),
        }
        return RenderResult(np.ascontiguousarray(img, np.float32), stats, cam, "float64")


#: The last Renderer made by render(), reused while the same mesh (object, or the default scene
#: with the same scalar) is rendered again: its vertex arrays are view independent.
_LAST: dict = {}


def _renderer_for(mesh, scalar) -> Renderer:
    import weakref

    if mesh is None or isinstance(mesh, TetMesh):
        key = ("default", scalar) if mesh is None else ("mesh", id(mesh), scalar)
        hit = _LAST.get("key") == key and _LAST.get("renderer")
        if hit and (mesh is None or _LAST["ref"]() is mesh):
            return hit
        r = Renderer(mesh, scalar)
        _LAST.clear()
        _LAST.update(key=key, renderer=r,
                     ref=(lambda: None) if mesh is None else weakref.ref(mesh))
        return r
    return Renderer(mesh, scalar)


def render(mesh=None, *, scalar: str | None = None, **kw) -> RenderResult:
    """Render a tetrahedral mesh by view-independent cell projection.

    Parameters
    ----------
    mesh : TetMesh, str/Path, or None
        None renders the default scene (the combustion chamber, 215,040 cells).
    scalar : str, optional
        Point field to render.
    size : (int, int) or "WxH", optional
        Default 256x256, or the camera's viewport when ``camera`` is given (an explicit size
        with a camera keeps its matrices and takes the viewport (0, 0, W, H)).
    path : {"geforce3", "radeon8500", "float", "reference"}
        ``"reference"``: the exact float64 ray caster (:mod:`celproj.reference`).
    model : str
        ``"ea"``, ``"emission"``, ``"absorption"``, ``"mip"`` (and whatever
        :mod:`celproj.projection.models` registers, e.g. ``"iso"``).
    tf : TransferFunction, preset name or ParaView JSON, optional
        A name is celproj's (:data:`celproj.optics.transfer.PRESETS`) or any matplotlib
        colormap; a named or JSON map is rescaled onto ``scalar_range`` (default the data
        range), a ParaView JSON map's opacity is VTK's (extinction = opacity /
        ``unit_distance``).
    scalar_range : (min, max), optional
        The scalars the transfer function spans (a TransferFunction is rescaled onto it too).
    unit_distance : float, optional
        VTK's ScalarOpacityUnitDistance in mesh units (for a JSON map default ParaView's,
        :func:`celproj.optics.transfer.default_unit_distance`; a named map takes its opacity
        ramp 0..1 with it).
    iso : sequence of float, optional
    lights : list of (direction (3,), colour (3,)), optional
    view : (azimuth, elevation) degrees
    zoom : float
    camera : Camera, ViewCamera, dict or path of a ``--json``/camera JSON file, optional
        Overrides ``view`` and ``zoom``. A :class:`~celproj.projection.camera.ViewCamera`
        (VTK's position, focal point, view up, view angle, parallel scale, projection) is
        turned into matrices for the window (``size``), its clipping range fitted to the
        mesh's bounds where it has none. Orthographic on every path but ``"raycast"``: a
        perspective camera is refused there with a :class:`RenderError`.
    table_size : int
        Pre-integration table texels per scalar axis (power of two); ``length_size`` for the
        length axis (default the same).
    min_texture_size : int
        GeForce3 minimum texture size.
    precision : {"hardware", "float"}, optional
        Combiner / ATI register precision; default "hardware" except on the float path.
    batch_cells : int
        Cells per draw (bounds memory only: each draw's vertex arrays are its own cells').
    ordering : {"auto", "mpvo", "mpvonc", "centroid"}
    progress : bool or None
        Progress bar on stderr; None: only on a terminal.
    edge_fix : bool or {"off", "on"}, optional
        The edge-artifact fix (:mod:`celproj.projection.edges`); default on (:data:`DEFAULT_EDGE_FIX`;
        the ray caster has no edge artifacts and takes none). ``"off"`` is the slides' method
        as printed, with its edge artifacts.
    reference_tol : float
        Error bound of the reference path.
    force : sequence of str
        Left-out parts to keep anyway, for measuring what leaving them out saves
        (:mod:`celproj.reports.accounting`): ``"sort"`` (the visibility order is computed and
        not used), ``"depth_buffer"`` (a depth buffer, test ALWAYS, writes on),
        ``"lighting"`` (the lit program's lighting instructions into temporaries),
        ``"blending"`` (ONE, ZERO), ``"table_3d"`` (a model's one-slice table built and
        fetched as a full ``n_l``-slice 3D table; hardware paths only). Each applies only where
        the model leaves the part out (listed in ``stats["forced"]``, dropped from
        ``stats["left_out"]``) and leaves the image bit for bit unchanged, except
        ``"table_3d"``: within 1/255 (trilinear weights between equal slices round
        differently in float32).
    recentre : {"auto", "on", "off"}
        Build the vertex arrays relative to an origin near the mesh and fold the translation
        into the modelview in float64 (:func:`celproj.projection.attributes.recentre_origin`): ``"auto"``
        (default) where the mesh's offset from the origin would cost float32 positions more
        than 4 bits, ``"on"`` always, ``"off"`` never (the slides' model coordinates).
        ``stats["settings"]["origin"]`` says which origin was used.
    draw_observers : sequence, optional
        Draw observers (:mod:`gpuemu.pipeline.observers`) attached to the cell-projection
        paths' context (``celproj debug-pixel`` records a pixel's history with one).
    precull : bool
        Leave out of the draws the faces GL would cull without clipping them, decided with
        GL's own facing test on the same bits before the vertex stage
        (:mod:`celproj.projection.precull`; default True). The image and the counts of
        culled faces are the same either way; the vertex program runs on half the vertices.

    Returns
    -------
    RenderResult
        ``.image`` float32 (H, W, 4) top row first, ``.pixels`` GL order, ``.stats``.

    Notes
    -----
    The vertex arrays are built once per mesh: rendering the same TetMesh object (or the
    default scene) again reuses the last call's; :class:`Renderer` keeps them explicitly.
    """
    return _renderer_for(mesh, scalar).render(**kw)
