"""Multi-pass ray casting in tetrahedral meshes on emulated programmable pixel shading.

The ray caster of Kraus's technical report (seed 000), built as the report sketches it and run
on the emulated GL: ARB_fragment_program 1.0 programs (``programs/kraus2002/*.fp``), float
textures (ATI_texture_float ``RGBA_FLOAT32_ATI``), a float render target (NV_float_buffer) with
auxiliary colour buffers, CopyTexSubImage2D as the render-to-texture, an occlusion query
(ARB_occlusion_query) for "whether any new intersection points have been computed", and the
context's early depth test for rays that have left the mesh.

>>> from celproj import raycast
>>> from celproj.mesh import generators
>>> res = raycast.render_raycast(generators.box(3), size=(64, 64))   # doctest: +SKIP
>>> res.stats["raycast"]["passes"]                                   # doctest: +SKIP

A frame (:func:`render_raycast`, run by a :class:`Frame`):

1. clear the maps; draw the front-facing boundary faces with ``enter_cell.fp`` (depth test
   LESS: the nearest; fold edges moved out by two subpixel units, :func:`widened_boundary`,
   so that no entry just after a reflex edge is lost to the vertex snapping), then
   ``enter_point.fp`` over the window;
2. ``advance.fp`` (under an occlusion query): the exit point of the entered cell;
3. ``composite.fp``: the pre-integrated segment between the previous and the new point,
   blended front to back; ``update_cell.fp``: the neighbour entered (and early ray
   termination); with the early depth test, ``mask_dead.fp`` marks the stopped rays in the
   depth buffer;
4. repeat from 2 until no ray advanced (the query counts 0), the pass limit or the time limit;
   with re-entry on (non-convex meshes), restart the rays that left the mesh at the next
   boundary face behind their exit (``enter_cell.fp`` again, which peels the boundary faces in
   depth order) and go on.

Every rendering pass draws into one auxiliary buffer of the float render target and is copied
into its texture (CopyTexSubImage2D), so a pass reads what the previous one wrote; killed
fragments leave the buffer as it was. See docs/ray_casting.md.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from gpuemu import gl

from ..errors import RaycastError
from ..mesh.tetmesh import TetMesh
from ..projection.camera import Camera, parse_size
from .maps import (BIG, UNITS, CellTextures, encode_mesh, perspective_camera, ray_maps,
                   widened_boundary)

__all__ = ["PROGRAMS", "load_programs", "RaycastFrame", "Frame", "render_raycast",
           "render_for_path", "RaycastError"]

#: The programs, in the order of a frame.
PROGRAMS = ("enter_cell", "enter_point", "advance", "composite", "update_cell", "mask_dead")

# Auxiliary buffers of the float render target.
_AUX_POINTS, _AUX_CELLS, _AUX_ACCUM = gl.AUX0, gl.AUX1, gl.AUX2
# Flags of the entered-cells map.
ALIVE, LEFT, TERMINATED, STUCK = 1.0, -1.0, -2.0, -3.0
#: Steps in a row without progress after which a ray is stopped as stuck (update_cell.fp).
STUCK_STEPS = 16


# ------------------------------------------------------------------------------ programs
_PROGRAM_CACHE: dict = {}


def load_programs(limits: str | None = None) -> dict:
    """The assembled programs by name (cached per limits profile).

    Raises
    ------
    gpuemu.ProgramError
        If a program does not assemble under ``limits`` (e.g. ``"minimum"``: two texture
        image units).
    """
    from gpuemu import arbfp, programs

    key = limits or "radeon9700"
    hit = _PROGRAM_CACHE.get(key)
    if hit is None:
        hit = {n: arbfp.assemble(programs.read(f"kraus2002/{n}.fp"), f"kraus2002/{n}.fp",
                                 limits=key) for n in PROGRAMS}
        _PROGRAM_CACHE[key] = hit
    return hit


# ------------------------------------------------------------------------------ the frame
@dataclass
class RaycastFrame:
    """What a per-pass callback sees (``on_pass(frame)`` after each pass of steps 2-3).

    Attributes
    ----------
    passes : int
        Passes of steps 2-3 done so far.
    alive : int
        Rays that computed a new intersection in this pass (the occlusion query).
    elapsed : float
        Seconds since the frame started.
    """

    passes: int
    alive: int
    elapsed: float
    _ctx: object = field(repr=False, default=None)

    def image(self) -> np.ndarray:
        """The accumulated image so far: float32 (H, W, 4) premultiplied RGBA, GL order
        (row 0 at the bottom), read from the accumulation buffer (ReadPixels)."""
        ctx = self._ctx
        ctx.ReadBuffer(_AUX_ACCUM)
        return ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.RGBA, gl.FLOAT)

    def cells(self) -> np.ndarray:
        """The entered-cells map: float32 (H, W, 4) ``(t_col, t_row, f, flag)``."""
        ctx = self._ctx
        ctx.ReadBuffer(_AUX_CELLS)
        return ctx.ReadPixels(0, 0, ctx.width, ctx.height, gl.RGBA, gl.FLOAT)


def _table_texels(table) -> np.ndarray:
    """(n_l, n_s, n_s, 4) float32 texels: width s_f, height s_b, depth l."""
    return np.ascontiguousarray(np.transpose(table.data, (2, 1, 0, 3)), np.float32)


def _check_pow2(name, v, lo, hi):
    if not (lo <= int(v) <= hi) or int(v) & (int(v) - 1):
        raise RaycastError(f"{name} must be a power of two between {lo} and {hi} (TEXTURE_3D), "
                           f"got {v}")


class Frame:
    """One frame of the ray caster: its context (a float render target with three auxiliary
    buffers), the textures and bound programs, and the report's steps as methods.

    Build it (the maps loaded, the programs bound), then :meth:`start` (step 1) and
    :meth:`run` (steps 2-4); :meth:`read` reads the image and how the rays ended. The
    counters (rendering passes, copies, fragments shaded and instructions executed per
    program) accumulate on the object.

    Parameters
    ----------
    ctx : gpuemu.Context
        ``color="float_nv"``, ``depth=True``, ``aux_buffers=3``, its viewport the window.
    tex : CellTextures
    table : celproj.optics.preintegration.PreintegrationTable
    programs : dict
        :func:`load_programs`.
    camera : Camera
    length_size : int
        Texels of the table's length axis.
    engine : str
    opacity_threshold : float or None
    early_depth_test, conservative_entry : bool
    table_format : {"rgba8", "float32"}
    """

    def __init__(self, ctx, tex: CellTextures, table, programs: dict, camera: Camera, *,
                 length_size: int, engine: str, opacity_threshold, early_depth_test: bool,
                 conservative_entry: bool, table_format: str) -> None:
        self.ctx, self.tex, self.camera = ctx, tex, camera
        self.width, self.height = ctx.width, ctx.height
        self.early_depth_test = bool(early_depth_test)
        ctx.Viewport(0, 0, self.width, self.height)
        self.names = names = {k: int(v) for k, v in zip(UNITS, ctx.GenTextures(len(UNITS)))}
        for key in ("vertices", "normals", "neighbours", "scalar"):
            self._image3d(UNITS[key], names[key], getattr(tex, key), gl.RGBA_FLOAT32_ATI,
                          gl.NEAREST)
        self._image3d(UNITS["table"], names["table"], _table_texels(table),
                      gl.RGBA8 if table_format == "rgba8" else gl.RGBA_FLOAT32_ATI, gl.LINEAR)
        origins, dirs = ray_maps(camera, tex.origin)

        def four(a):
            return np.concatenate([a, np.zeros(a.shape[:2] + (1,))], -1).astype(np.float32)

        h, w = self.height, self.width
        self._rect(UNITS["origins"], names["origins"], four(origins))
        self._rect(UNITS["directions"], names["directions"], four(dirs))
        cleared_cells = np.full((h, w, 4), -1.0, np.float32)       # no cell, flag -1 (outside)
        cleared_points = np.zeros((h, w, 4), np.float32)
        cleared_points[..., 0] = -BIG
        cleared_points[..., 2] = -1.0
        self._rect(UNITS["cells"], names["cells"], cleared_cells)
        self._rect(UNITS["points_prev"], names["points_prev"], cleared_points)
        self._rect(UNITS["points_new"], names["points_new"], cleared_points)
        self._rect(UNITS["accum"], names["accum"], np.zeros((h, w, 4), np.float32))
        # [previous, new]: swapped per pass
        self.ping = [names["points_prev"], names["points_new"]]

        # ---- program parameters (env, shared by all programs)
        n_l = int(length_size)
        env = np.zeros((8, 4), np.float32)
        env[0] = (1.0 / tex.width, 1.0 / tex.height, 0.0, 0.0)
        for i in range(4):
            env[1 + i] = (0.5 / tex.width, 0.5 / tex.height, (i + 0.5) / 4.0, 0.0)
        # The maps hold sn = (s - lo) / ds; the table's texel coordinate of s is
        # ((s - s0) (ns - 1) / (s1 - s0) + 0.5) / ns = a sn + b (in float64: exactly the
        # [0, 1] -> texel-centre mapping when (lo, hi) is the table's range).
        s0, s1 = (float(v) for v in table.s_range)
        ns = table.n_s
        lo, ds = float(tex.s_range[0]), tex.s_scale
        a_s = (ns - 1) * ds / ((s1 - s0) * ns)
        env[5] = (a_s, ((lo - s0) * (ns - 1) / (s1 - s0) + 0.5) / ns,
                  (n_l - 1) / (table.l_max * n_l), 0.5 / n_l)
        thr = 2.0 if opacity_threshold is None else float(opacity_threshold)
        env[6] = (thr, BIG, 1e-6 * tex.l_max, float(STUCK_STEPS))
        # The float render target (NV_float_buffer) keeps result.color unclamped: the [0, 1]
        # clamp of ARB_fragment_program 3.11.4.4 is the fixed-point buffers' conversion. None
        # of the programs writes result.depth, so the context may test depth before shading.
        # the programs' staged kernels (Numba's behind the fused engine, which runs each
        # program as a lane of its routine: BoundFragmentProgram.fused_stage)
        self.shaders = {k: fp.bind(env=env, engine="numba" if engine == "fused" else engine,
                                   clamp_color=False) for k, fp in programs.items()}
        self.n_instr = {k: len(fp.program.instructions) for k, fp in programs.items()}

        # The boundary faces are in the maps' coordinates (x - origin): the translation is
        # folded into the modelview in float64 before LoadMatrixf.
        shift = np.eye(4)
        shift[:3, 3] = tex.origin
        self.mvp_rows = (np.asarray(camera.projection, np.float64).T.ravel(),
                         (np.asarray(camera.modelview, np.float64) @ shift).T.ravel())
        self.quad_xy = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], np.float32)
        # Step 1 rasterizes the boundary faces with their fold edges moved out by two subpixel
        # units (widened_boundary: no pixel centre a face covers is lost to the vertex snapping
        # at a reflex edge between a front- and a back-facing boundary face).
        self.entry_positions = (widened_boundary(tex, camera, 2.0 / (1 << ctx.subpixel_bits))
                                if conservative_entry else tex.boundary_positions)
        self.query = int(ctx.GenQueriesARB(1)[0])
        self.instr = {k: 0 for k in PROGRAMS}
        self.shaded = {k: 0 for k in PROGRAMS}
        self.counts = {"rendering_passes": 0, "copies": 0}

    # ---- texture uploads
    def _image3d(self, unit, name, texels, internal, filt) -> None:
        ctx = self.ctx
        ctx.ActiveTexture(gl.TEXTURE0 + unit)
        ctx.BindTexture(gl.TEXTURE_3D, name)
        d, hh, ww = texels.shape[:3]
        ctx.TexImage3D(gl.TEXTURE_3D, 0, internal, ww, hh, d, 0, gl.RGBA, gl.FLOAT, texels)
        for p, v in ((gl.TEXTURE_MIN_FILTER, filt), (gl.TEXTURE_MAG_FILTER, filt),
                     (gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE), (gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE),
                     (gl.TEXTURE_WRAP_R, gl.CLAMP_TO_EDGE)):
            ctx.TexParameteri(gl.TEXTURE_3D, p, v)

    def _rect(self, unit, name, texels) -> None:
        ctx = self.ctx
        ctx.ActiveTexture(gl.TEXTURE0 + unit)
        ctx.BindTexture(gl.TEXTURE_RECTANGLE_NV, name)
        ctx.TexImage2D(gl.TEXTURE_RECTANGLE_NV, 0, gl.RGBA_FLOAT32_ATI, self.width, self.height,
                       0, gl.RGBA, gl.FLOAT, texels)
        for p in (gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER):
            ctx.TexParameteri(gl.TEXTURE_RECTANGLE_NV, p, gl.NEAREST)

    # ---- the building blocks of the steps
    def use_camera(self, on: bool) -> None:
        """The camera's matrices (drawing the boundary faces) or identities (window quads)."""
        ctx = self.ctx
        ctx.MatrixMode(gl.PROJECTION)
        if on:
            ctx.LoadMatrixf(self.mvp_rows[0])
        else:
            ctx.LoadIdentity()
        ctx.MatrixMode(gl.MODELVIEW)
        if on:
            ctx.LoadMatrixf(self.mvp_rows[1])
        else:
            ctx.LoadIdentity()

    def run_pass(self, name, buffer, *, z=0.0, boundary=False, counted=False) -> int:
        """One rendering pass of program ``name`` into ``buffer``: the boundary faces or a
        window quad at depth ``z``; with ``counted``, the fragments that passed (the occlusion
        query), else 0."""
        ctx = self.ctx
        ctx.set_fragment_shader(self.shaders[name])
        ctx.DrawBuffer(buffer)
        if counted:
            ctx.BeginQueryARB(gl.SAMPLES_PASSED_ARB, self.query)
        if boundary:
            st = ctx.draw(gl.TRIANGLES, self.entry_positions,
                          texcoord={0: self.tex.boundary_cell, 1: self.tex.boundary_plane})
        else:
            q = np.zeros((4, 3), np.float32)
            q[:, :2] = self.quad_xy
            q[:, 2] = z
            st = ctx.draw(gl.QUADS, q)
        n = 0
        if counted:
            ctx.EndQueryARB(gl.SAMPLES_PASSED_ARB)
            n = int(ctx.GetQueryObjectuivARB(self.query, gl.QUERY_RESULT_ARB))
        k = int(st.counters.get("shaded", 0))
        self.shaded[name] += k
        self.instr[name] += k * self.n_instr[name]
        self.counts["rendering_passes"] += 1
        return n

    def copy(self, buffer, unit, name) -> None:
        """``buffer`` into the RECT texture ``name`` of ``unit`` (CopyTexSubImage2D)."""
        ctx = self.ctx
        ctx.ReadBuffer(buffer)
        ctx.ActiveTexture(gl.TEXTURE0 + unit)
        ctx.BindTexture(gl.TEXTURE_RECTANGLE_NV, name)
        ctx.CopyTexSubImage2D(gl.TEXTURE_RECTANGLE_NV, 0, 0, 0, 0, 0, self.width, self.height)
        self.counts["copies"] += 1

    def bind_points(self) -> None:
        """The previous and the new intersection-point maps on their units."""
        ctx = self.ctx
        for unit, name in ((UNITS["points_prev"], self.ping[0]),
                           (UNITS["points_new"], self.ping[1])):
            ctx.ActiveTexture(gl.TEXTURE0 + unit)
            ctx.BindTexture(gl.TEXTURE_RECTANGLE_NV, name)

    def clear_buffer(self, buffer, value) -> None:
        ctx = self.ctx
        ctx.DrawBuffer(buffer)
        ctx.ClearColor(*value)
        ctx.Clear(gl.COLOR_BUFFER_BIT)

    def mask_stopped(self) -> None:
        """Depth 0 where a ray has stopped (window depth 0 rectangle, LESS, writes)."""
        if not self.early_depth_test:
            return
        ctx = self.ctx
        ctx.Enable(gl.DEPTH_TEST)
        ctx.DepthFunc(gl.LESS)
        ctx.DepthMask(True)
        self.run_pass("mask_dead", gl.NONE, z=-1.0)
        ctx.DepthMask(False)

    def enter(self, counted: bool) -> int:
        """enter_cell over the front-facing boundary faces (nearest beyond each ray's last
        point), then enter_point over the window; returns the rays (re)started."""
        ctx = self.ctx
        self.use_camera(True)
        ctx.Enable(gl.CULL_FACE)
        ctx.CullFace(gl.BACK)
        ctx.FrontFace(gl.CCW)
        ctx.Enable(gl.DEPTH_TEST)
        ctx.DepthFunc(gl.LESS)
        ctx.DepthMask(True)
        ctx.ClearDepth(1.0)
        ctx.Clear(gl.DEPTH_BUFFER_BIT)
        self.run_pass("enter_cell", _AUX_CELLS, boundary=True)
        ctx.Disable(gl.CULL_FACE)
        self.use_camera(False)
        self.copy(_AUX_CELLS, UNITS["cells"], self.names["cells"])
        # The boundary depths are not a mask: enter_point runs without the depth test. It
        # kills the rays without an entered cell, so its query counts the rays (re)started
        # (enter_cell's count would include farther faces drawn before nearer ones).
        ctx.Disable(gl.DEPTH_TEST)
        started = self.run_pass("enter_point", _AUX_POINTS, counted=counted)
        self.copy(_AUX_POINTS, UNITS["points_prev"], self.ping[0])
        ctx.Clear(gl.DEPTH_BUFFER_BIT)
        self.mask_stopped()
        return started

    # ---- the steps
    def start(self) -> int:
        """Step 1: clear the maps, enter the rays; returns the rays entered."""
        self.bind_points()
        self.clear_buffer(_AUX_CELLS, (-1.0, -1.0, -1.0, -1.0))
        self.clear_buffer(_AUX_POINTS, (-BIG, 0.0, -1.0, 0.0))
        self.clear_buffer(_AUX_ACCUM, (0.0, 0.0, 0.0, 0.0))
        self.copy(_AUX_ACCUM, UNITS["accum"], self.names["accum"])
        return self.enter(counted=True)

    def step(self) -> int:
        """Steps 2-3 once: the next intersection (counted by the occlusion query), and, if any
        ray advanced, the composite, the neighbour entered and the stopped rays masked; returns
        the rays that advanced."""
        ctx = self.ctx
        self.bind_points()
        if self.early_depth_test:
            ctx.Enable(gl.DEPTH_TEST)
            ctx.DepthFunc(gl.LESS)
            ctx.DepthMask(False)
        else:
            ctx.Disable(gl.DEPTH_TEST)
        # step 2, first pass: the next intersection, counted by the occlusion query
        n_adv = self.run_pass("advance", _AUX_POINTS, counted=True)
        if n_adv == 0:
            return 0
        self.copy(_AUX_POINTS, UNITS["points_new"], self.ping[1])
        # step 3: composite the segment front to back
        self.run_pass("composite", _AUX_ACCUM)
        self.copy(_AUX_ACCUM, UNITS["accum"], self.names["accum"])
        # step 2, second pass: the cell entered at the new point
        self.run_pass("update_cell", _AUX_CELLS)
        self.copy(_AUX_CELLS, UNITS["cells"], self.names["cells"])
        self.mask_stopped()
        self.ping.reverse()
        return n_adv

    def run(self, t_start: float, *, max_passes=None, time_limit=None, reentry: bool = True,
            on_pass=None) -> dict:
        """Step 4: :meth:`step` until no ray advances (re-entering the rays that left a
        non-convex mesh, with ``reentry``), the pass limit or the time limit (seconds since
        ``t_start``). Returns ``passes``, ``stop``, ``alive_per_pass`` and ``reentered``
        (rays restarted per re-entry round)."""
        alive_per_pass, reentered = [], []
        passes = 0
        while True:
            if max_passes is not None and passes >= int(max_passes):
                stop = "pass limit"
                break
            if time_limit is not None and time.perf_counter() - t_start >= float(time_limit):
                stop = "time limit"
                break
            n_adv = self.step()
            if n_adv == 0:
                # No ray computed a new intersection: the frame is complete, unless rays that
                # left a non-convex mesh enter it again further on.
                if reentry and not self.tex.convex:
                    started = self.enter(counted=True)
                    if started:
                        reentered.append(started)
                        continue
                stop = "complete"
                break
            passes += 1
            alive_per_pass.append(n_adv)
            if on_pass is not None:
                on_pass(RaycastFrame(passes, n_adv, time.perf_counter() - t_start, self.ctx))
        return {"passes": passes, "stop": stop, "alive_per_pass": alive_per_pass,
                "reentered": reentered}

    def read(self) -> tuple[np.ndarray, dict]:
        """The accumulated image (float32 (H, W, 4), GL order) and how the rays ended."""
        ctx, w, h = self.ctx, self.width, self.height
        ctx.ReadBuffer(_AUX_ACCUM)
        pixels = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)
        # For the statistics only (the frame itself needs no read-back): how the rays ended.
        ctx.ReadBuffer(_AUX_CELLS)
        flags = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)[..., 3]
        ctx.ReadBuffer(_AUX_POINTS)
        hit = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)[..., 0] > -0.5 * BIG
        ended = {"unfinished": int(np.count_nonzero(flags == ALIVE)),
                 "left_mesh": int(np.count_nonzero((flags == LEFT) & hit)),
                 "terminated": int(np.count_nonzero(flags == TERMINATED)),
                 "stuck": int(np.count_nonzero(flags == STUCK)),
                 "missed": int(np.count_nonzero(~hit))}
        if ctx.GetError():
            raise RaycastError("GL error: " + "; ".join(str(e) for e in ctx.error_log))
        return pixels, ended


def render_raycast(mesh=None, *, camera: Camera | None = None, size=(256, 256),
                   view=(30.0, 20.0), zoom: float = 1.0, perspective: float | None = None,
                   tf=None, model: str = "ea", table_size: int = 64,
                   length_size: int | None = None, table_format: str = "rgba8",
                   max_passes: int | None = None, time_limit: float | None = None,
                   opacity_threshold: float | None = None, reentry: bool = True,
                   early_depth_test: bool = True, conservative_entry: bool = True,
                   engine: str = "fused", limits: str | None = None, cells_per_row: int | None = None,
                   on_pass=None, scalar: str | None = None, encoded: CellTextures | None = None):
    """Render a tetrahedral mesh by multi-pass ray casting on the emulated GL.

    Parameters
    ----------
    mesh : TetMesh, path or None
        None: the default scene (as :func:`celproj.projection.renderer.render`).
    camera : Camera, optional
        Orthographic or perspective matrices and the viewport (overrides size/view/zoom).
    size : (int, int) or "WxH"
    view : (azimuth, elevation)
    zoom : float
    perspective : float, optional
        Vertical field of view in degrees: a perspective camera (:func:`perspective_camera`)
        instead of :meth:`Camera.orbit`'s orthographic one.
    tf : TransferFunction, preset name or ParaView JSON, optional
    model : {"ea"}
        Emission-absorption (the only model composited front to back here).
    table_size, length_size : int
        Pre-integration table nodes per scalar axis and along the length axis (powers of
        two; ``celproj.optics.preintegration.build_table``, nodes on the texel centres).
    table_format : {"rgba8", "float32"}
        Texture format of the table: RGBA8 as the 2002 hardware filtered 3D textures (the
        cell projection's), or RGBA_FLOAT32_ATI (filtered by the emulator; the cards of 2002
        did not filter float textures).
    max_passes : int, optional
        Stop after this many passes of steps 2-3 (the report's pass limit).
    time_limit : float, optional
        Stop when this many seconds (wall clock of the emulation) have passed since the frame
        started (the report's constant-frame-rate stop), checked after each pass.
    opacity_threshold : float, optional
        Early ray termination: stop rays whose accumulated opacity reaches this (e.g. 0.99);
        None: off (every ray runs to the end of the mesh).
    reentry : bool
        Restart rays that left a non-convex mesh at the next boundary face (beyond the
        report, which notes that re-entry breaks its scheme); False: the report's scheme.
    early_depth_test : bool
        Mask stopped rays in the depth buffer and let the context test depth before shading.
    conservative_entry : bool
        Draw the boundary faces of step 1 (and re-entry) with their fold edges moved out by
        two subpixel units (:func:`widened_boundary`), so that a ray that re-enters the mesh
        just after a reflex edge of the boundary gets its entry also where the snapped
        rasterization leaves the pixel centre just outside the face; False: the faces as
        they are (such a ray is not restarted and misses the rest of the mesh).
    engine : {"fused", "numba", "numpy"}
        Executors of the context and of the fragment programs (bit-identical images).
    limits : str, optional
        ARB_fragment_program limits profile (default ``"radeon9700"``).
    cells_per_row : int, optional
        Width of the cell textures (:func:`encode_mesh`).
    on_pass : callable(RaycastFrame), optional
        Called after every pass of steps 2-3 (e.g. to record the image after k passes).
    scalar : str, optional
        Point field to render.
    encoded : CellTextures, optional
        A prepared :func:`encode_mesh` of ``mesh`` (reused across frames).

    Returns
    -------
    celproj.result.RenderResult
        ``pixels`` float32 (H, W, 4) premultiplied RGBA, row 0 at the bottom;
        ``stats["raycast"]``: passes, rendering passes, rays alive per pass, instructions
        executed per program, stop reason, re-entry rounds.
    """
    from gpuemu import Context

    from ..optics.preintegration import build_table
    from ..result import RenderResult
    from ..optics.transfer import default_tf, load_tf
    from ..mesh.load import load_mesh

    t_start = time.perf_counter()
    times = {}
    if isinstance(mesh, TetMesh) and scalar is None:
        m = mesh
    else:
        m = load_mesh(mesh, scalar)
    if model not in ("ea", "emission_absorption"):
        raise RaycastError(f"the ray caster composites emission-absorption only (model 'ea'), "
                           f"got {model!r}")
    if engine not in ("fused", "numba", "numpy"):
        raise RaycastError(f"engine must be 'fused', 'numba' or 'numpy', got {engine!r}")
    if table_format not in ("rgba8", "float32"):
        raise RaycastError(f"table_format must be 'rgba8' or 'float32', got {table_format!r}")
    if max_passes is not None and int(max_passes) < 0:
        raise RaycastError(f"max_passes must be >= 0, got {max_passes}")
    if time_limit is not None and not float(time_limit) >= 0:
        raise RaycastError(f"time_limit must be >= 0 seconds, got {time_limit}")
    _check_pow2("table size", table_size, 2, 512)
    n_l = int(length_size or table_size)
    _check_pow2("length size", n_l, 2, 512)

    if camera is None:
        w, h = parse_size(size)
        az, el = (float(v) for v in view)
        if perspective is not None:
            cam = perspective_camera(m.bounds, w, h, az, el, float(perspective))
            if zoom != 1.0:
                cam.projection = cam.projection @ np.diag([zoom, zoom, 1.0, 1.0])
        else:
            cam = Camera.orbit(m.bounds, w, h, az, el, zoom)
    else:
        cam = camera if isinstance(camera, Camera) else Camera.load(camera)
    vx, vy, w, h = (int(v) for v in cam.viewport)
    if (vx, vy) != (0, 0):
        raise RaycastError("the ray caster renders the viewport at the window origin")
    if not (1 <= w <= 4096 and 1 <= h <= 4096):
        raise RaycastError(f"size must be at most 4096x4096 (MAX_RECTANGLE_TEXTURE_SIZE), "
                           f"got {w}x{h}")
    tf_obj = load_tf(tf, m) if tf is not None else default_tf(m)

    t0 = time.perf_counter()
    tex = encoded if encoded is not None else \
        encode_mesh(m, cells_per_row, s_range=tf_obj.domain)
    times["encode"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    table = build_table(tf_obj, "emission_absorption", n_s=int(table_size), n_l=n_l,
                        l_max=tex.l_max, s_range=tf_obj.domain)
    times["table"] = time.perf_counter() - t0
    progs = load_programs(limits)

    # ---- the frame: a float render target with three auxiliary buffers
    ctx = Context(w, h, color="float_nv", depth=True, aux_buffers=3, engine=engine,
                  early_depth_test=bool(early_depth_test))
    frame = Frame(ctx, tex, table, progs, cam, length_size=n_l, engine=engine,
                  opacity_threshold=opacity_threshold, early_depth_test=early_depth_test,
                  conservative_entry=conservative_entry, table_format=table_format)
    entered = frame.start()
    times["setup"] = time.perf_counter() - t_start
    t_loop = time.perf_counter()
    done = frame.run(t_start, max_passes=max_passes, time_limit=time_limit, reentry=reentry,
                     on_pass=on_pass)
    times["passes"] = time.perf_counter() - t_loop
    pixels, ended = frame.read()
    times["total"] = time.perf_counter() - t_start
    stats = {
        "settings": {"mesh": m.name or "TetMesh", "scalar": m.scalar_name, "path": "raycast",
                     "model": "ea", "tf": getattr(tf_obj, "name", None), "size": f"{w}x{h}",
                     "tf_range": [float(v) for v in tf_obj.domain],
                     "extinction_unit": tf_obj.extinction_unit,
                     "view": None if camera is not None else [float(v) for v in view],
                     "zoom": float(zoom), "perspective": perspective,
                     "table_size": int(table_size), "length_size": n_l,
                     "table_format": table_format, "max_passes": max_passes,
                     "time_limit": time_limit, "opacity_threshold": opacity_threshold,
                     "reentry": bool(reentry), "early_depth_test": bool(early_depth_test),
                     "conservative_entry": bool(conservative_entry),
                     "engine": engine, "limits": limits or "radeon9700",
                     "framebuffer": "float_nv", "camera": cam.to_dict(),
                     "cell_textures": [tex.width, tex.height, 4]},
        "counts": {"cells": int(m.n_cells), "boundary_faces": int(tex.boundary_cell.shape[0] // 3),
                   "rays_entered": int(entered)},
        "raycast": {"passes": done["passes"], "stop": done["stop"],
                    "alive_per_pass": done["alive_per_pass"],
                    "reentry_rounds": len(done["reentered"]),
                    "rays_reentered": done["reentered"],
                    "rendering_passes": frame.counts["rendering_passes"],
                    "copies": frame.counts["copies"], "fragments_shaded": frame.shaded,
                    "instructions_executed": frame.instr,
                    "instructions_total": int(sum(frame.instr.values())),
                    "program_instructions": dict(frame.n_instr),
                    "convex": tex.convex, "rays": ended},
        # which engine drew (fused, or staged with the reason), draws per engine
        "engines": dict(ctx.engine_draws),
        "times": {k: round(v, 6) for k, v in times.items()},
        "left_out": [] if reentry or tex.convex else
        ["re-entry of rays into the non-convex mesh (reentry=False)"],
        "notes": list(getattr(m, "notes", ())),
    }
    if ended["stuck"]:
        stats["notes"].append(f"{ended['stuck']} rays stopped after {STUCK_STEPS} steps in a "
                              "row without progress (running along an edge or grazing a "
                              "boundary face)")
    if opacity_threshold is not None:
        stats["notes"].append(f"early ray termination at accumulated opacity "
                              f"{float(opacity_threshold):g}")
    return RenderResult(np.ascontiguousarray(pixels, np.float32), stats, cam, "float32")


# ------------------------------------------------------------------------------ the renderer's path
def render_for_path(renderer, *, size=(256, 256), model: str = "ea", tf=None, view=(30.0, 20.0),
                    zoom: float = 1.0, camera=None, table_size: int = 64,
                    length_size: int | None = None, engine: str = "fused", **options):
    """``Renderer.render(path="raycast", ...)``: the ray caster with the cell projection's
    options (the mesh of ``renderer``, size, model, tf, view, zoom, camera, table size,
    engine) plus :func:`render_raycast`'s own (``max_passes``, ``time_limit``, ...). Options
    the ray caster has no use for (``iso``, ``lights``, ``progress``, ``edge_fix``,
    ``precision``, ``batch_cells``, ``ordering``, ``min_texture_size``) are accepted and
    ignored when they are unset, refused otherwise.

    Returns
    -------
    celproj.result.RenderResult
        With ``stats["counts"]`` also giving ``front_faces`` (boundary faces drawn in step 1)
        and ``fragments`` (fragments shaded), as the cell projection's summary prints them.
    """
    ignored = ("iso", "lights", "progress", "edge_fix", "precision", "batch_cells", "ordering",
               "min_texture_size", "model_options")
    own = {k: options.pop(k) for k in list(options) if k not in ignored}
    for k, v in options.items():
        if v not in (None, (), [], {}, False, "off", "auto", 32, 20000, "hardware"):
            raise RaycastError(f"--path raycast does not use {k.replace('_', '-')}")
    if camera is not None and size in (None, (256, 256)):
        size = None
    res = render_raycast(renderer.mesh, camera=camera, size=size or (256, 256), view=view,
                         zoom=zoom, tf=tf, model=model, table_size=table_size,
                         length_size=length_size, engine=engine, **own)
    c = res.stats["counts"]
    c["front_faces"] = c["boundary_faces"]
    c["fragments"] = int(sum(res.stats["raycast"]["fragments_shaded"].values()))
    res.stats["settings"]["mesh"] = getattr(renderer, "mesh_label", res.stats["settings"]["mesh"])
    return res
