"""The cell-projection renderer: Weiler, Kraus & Ertl's method run through the emulated GL.

>>> import celproj
>>> res = celproj.render(celproj.generators.box(3), size=(64, 64))   # doctest: +SKIP
>>> res.image.shape, res.stats["counts"]["cells"]                    # doctest: +SKIP
((64, 64, 4), 135)

What happens (docs/cell_projection.md):

1. **Once per mesh** (:class:`Renderer`): the view-independent vertex arrays
   (:func:`celproj.attributes.build_arrays`) -- per vertex of every face of every cell the
   attributes of the slide "Vertex Attributes".
2. **Once per render**: a :class:`gpuemu.Context`, the model's vertex program
   (``cellproj.vp``), ``TrackMatrixNV(MODELVIEW_PROJECTION_NV)`` and the view's program
   parameters (``c[12]`` towards the viewer, ``c[8]`` the invalid value and ``1/D``), the
   path's fragment stage and textures (:mod:`celproj.paths`), the model's blend state
   (:mod:`celproj.models`), back-face culling so only front faces of every cell remain.
3. **Per view**: the cell order (only for non-commutative blending), then ``DrawElements``
   of all cells' faces in batches of cells (batches only bound memory; fragments blend in
   submission order either way).

Images: :attr:`RenderResult.pixels` is the framebuffer as GL reads it (row 0 at the bottom);
:attr:`RenderResult.image` is the same flipped for display and files (row 0 at the top).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gpuemu import gl

from .attributes import (build_arrays, program_parameters, recentre_mode, recentre_origin,
                         translation)
from .camera import Camera
from .mesh import TetMesh
from .models import ModelRequest, model_setup
from .paths import PATHS, TableResources, get_path

__all__ = ["render", "Renderer", "RenderResult", "load_mesh", "load_tf", "default_tf",
           "RenderError", "ALL_PATHS"]

#: The emulated paths and the exact float64 ray caster (celproj.reference).
ALL_PATHS = PATHS + ("reference",)
# Paths Renderer.render dispatches to other renderers (their own options, see celproj.raycast).
EXTRA_PATHS = ("raycast",)

#: The quick start's size: the emulated fragment path costs about a microsecond per fragment,
#: so the default scene renders in seconds at this size (see the benchmark numbers in
#: docs/cell_projection.md).
DEFAULT_SIZE = (256, 256)
DEFAULT_VIEW = (30.0, 20.0)
DEFAULT_TABLE_SIZE = 64
DEFAULT_BATCH_CELLS = 5000
#: The edge-artifact fix is on unless asked off (``edge_fix="off"``: the slides' method and
#: its artifacts); what it costs and gains is measured in docs/cell_projection.md.
DEFAULT_EDGE_FIX = True
#: Default extinction of the highest scalar, in optical depths per bounding-box diagonal.
DEFAULT_EXTINCTION = 24.0


#: The left-out parts ``force=`` can keep anyway (:meth:`Renderer.render`), in the order of
#: ``stats["forced"]``; the keys of :func:`left_out_part`.
FORCEABLE = ("sort", "depth_buffer", "lighting", "blending", "table_3d")


def left_out_part(text: str) -> str | None:
    """The ``force=`` name of a ``stats["left_out"]`` entry (``"sort"``, ``"depth_buffer"``,
    ``"lighting"``, ``"blending"``, ``"table_3d"``), or None for parts no switch names (the
    pre-integration table of the float path, the emulated pipeline of the reference)."""
    low = text.lower()
    for prefix, part in (("visibility sort", "sort"), ("depth buffer", "depth_buffer"),
                         ("lighting instructions", "lighting"), ("blending", "blending"),
                         ("3d table", "table_3d")):
        if low.startswith(prefix):
            return part
    return None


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
        warnings.warn(note, UserWarning, stacklevel=3)
        return note


class RenderError(ValueError):
    """Bad render arguments or an unreadable mesh (the CLI's exit status 2)."""


# ------------------------------------------------------------------------------ inputs
def load_mesh(mesh=None, scalar: str | None = None, q_path=None) -> TetMesh:
    """A :class:`TetMesh` from None (the default scene), a path, or a TetMesh."""
    from .mesh import MeshError

    try:
        if mesh is None:
            from .generators import default_scene
            m = default_scene(scalar or "density")
            return m
        if isinstance(mesh, TetMesh):
            m = mesh
        else:
            from .readers import read_mesh
            p = Path(mesh)
            if not p.exists():
                raise RenderError(f"mesh file {str(p)!r} does not exist")
            if q_path is None and p.suffix.lower() in (".xyz", ".x", ".g", ".p3d", ".bin"):
                q_path = _sibling_q(p)
            if q_path is not None or p.suffix.lower() in (".xyz", ".x", ".g", ".p3d", ".bin"):
                kw = {"scalar": scalar} if scalar else {}
                m = read_mesh(p, q_path, **kw)
                scalar = None
            else:
                m = read_mesh(p)
        if scalar and scalar != m.scalar_name:
            m = m.with_scalar(scalar)
        return m
    except RenderError:
        raise
    except (MeshError, OSError, ValueError, KeyError) as exc:
        what = "the default scene" if mesh is None else f"mesh {mesh!s}"
        text = str(exc)
        if mesh is not None and text.startswith(str(mesh)):   # the reader named the file
            raise RenderError(f"cannot read mesh {text}") from None
        raise RenderError(f"cannot read {what}: {text}") from None


def _sibling_q(xyz: Path):
    """The PLOT3D solution file next to ``xyz``: the name with 'xyz' replaced by 'q'."""
    name = xyz.name
    for a, b in (("xyz", "q"), ("XYZ", "Q")):
        if a in name:
            cand = xyz.with_name(name.replace(a, b))
            if cand.exists():
                return cand
    return None


def default_tf(mesh: TetMesh):
    """The default transfer function: ParaView's "cool to warm" on the mesh's scalar range,
    extinction rising linearly from 0 to ``24 / diagonal`` (``DEFAULT_EXTINCTION``: the
    highest scalar is 24 optical depths along the bounding box's diagonal, so thin structures
    show and low values stay clear)."""
    from .transfer import preset

    lo, hi = mesh.scalar_range
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5
    b = np.asarray(mesh.bounds, np.float64).reshape(2, 3)
    diag = float(np.linalg.norm(b[1] - b[0])) or 1.0
    return preset("cool to warm", (lo, hi), extinction=DEFAULT_EXTINCTION / diag, ramp=True)


def load_tf(tf, mesh: TetMesh):
    """A TransferFunction from None (default), a preset name, a ParaView JSON file or text,
    or a TransferFunction."""
    from .transfer import PRESETS, TransferFunction, TransferFunctionError, from_paraview_json, \
        preset

    if tf is None:
        return None
    if isinstance(tf, TransferFunction):
        return tf
    if not isinstance(tf, str):
        raise RenderError(f"--tf wants a preset name or a JSON file, got {tf!r}")
    if tf.lower() in PRESETS:
        d = default_tf(mesh)
        lo, hi = d.domain
        b = np.asarray(mesh.bounds, np.float64).reshape(2, 3)
        diag = float(np.linalg.norm(b[1] - b[0])) or 1.0
        return preset(tf, (lo, hi), extinction=DEFAULT_EXTINCTION / diag, ramp=True)
    # A file is read as a file (its text is never taken for a path); JSON text as JSON.
    is_file = Path(tf).is_file()
    if not is_file and not tf.lstrip().startswith(("[", "{")):
        raise RenderError(f"--tf {tf!r}: not a preset ({', '.join(PRESETS)}) and no such file")
    try:
        return from_paraview_json(Path(tf) if is_file else tf)
    except (OSError, TransferFunctionError, ValueError, KeyError, TypeError) as exc:
        raise RenderError(f"--tf {tf!r}: not a preset ({', '.join(PRESETS)}) and not a "
                          f"readable ParaView JSON colour map: {exc}") from None


def _pow2(what: str, n) -> int:
    try:
        v = int(n)
    except (TypeError, ValueError):
        v = 0
    if not (2 <= v <= 1024) or v & (v - 1) or v != n:
        raise RenderError(f"{what} must be a power of two between 2 and 1024 (TEXTURE_3D), "
                          f"got {n!r}")
    return v


def _size(size):
    try:
        if isinstance(size, str):
            w, h = (int(v) for v in size.lower().split("x"))
        else:
            w, h = (int(v) for v in size)
    except (ValueError, TypeError):
        raise RenderError(f"size wants WxH (e.g. 512x512), got {size!r}") from None
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise RenderError(f"size must be between 1x1 and 8192x8192, got {w}x{h}")
    return w, h


# ------------------------------------------------------------------------------ result
@dataclass
class RenderResult:
    """An image and how it was made.

    Attributes
    ----------
    pixels : float32 (H, W, 4)
        The framebuffer, GL order (row 0 is the bottom row).
    stats : dict
        Settings (including the camera matrices and viewport), counts, phase times, what was
        left out: the ``--json`` object.
    camera : Camera
    """

    pixels: np.ndarray
    stats: dict
    camera: Camera
    color_format: str = "rgba8"

    @property
    def image(self) -> np.ndarray:
        """float32 (H, W, 4), row 0 the top row (for display and files)."""
        return self.pixels[::-1]

    def rgb_over(self, background=(0.0, 0.0, 0.0)) -> np.ndarray:
        """float32 (H, W, 3), top row first: the associated colour composited over
        ``background`` (``C + (1 - alpha) background``)."""
        img = self.image
        bg = np.asarray(background, np.float32)
        return np.clip(img[..., :3] + (1.0 - img[..., 3:4]) * bg, 0, 1).astype(np.float32)

    def display_image(self) -> np.ndarray:
        """What a viewer should see, top row first, (H, W, 3) float32: over black for the
        additive models, the colour buffer as it is for absorption (cleared to white)."""
        if self.stats.get("settings", {}).get("model") == "absorption":
            return self.image[..., :3].copy()
        return self.rgb_over()

    def save(self, path, attributes: dict | None = None) -> None:
        """Write a PNG (8-bit RGB of :meth:`display_image`) or an EXR (float RGBA of the
        framebuffer, associated alpha), atomically (an existing file is replaced only by a
        complete one)."""
        from gpuemu.imageio import write_image

        ext = Path(path).suffix.lower()
        attrs = {"celproj:settings": _short_settings(self.stats)}
        attrs.update(attributes or {})
        if ext == ".png":
            write_image(path, self.display_image(), attrs)
        elif ext == ".exr":
            write_image(path, self.image, attrs, pixel_type="float")
        else:
            raise RenderError(f"output must end in .png or .exr, got {str(path)!r}")

    def _repr_png_(self) -> bytes:
        import os
        import tempfile

        fd, tmp = tempfile.mkstemp(suffix=".png")
        os.close(fd)
        try:
            self.save(tmp)
            with open(tmp, "rb") as fh:
                return fh.read()
        finally:
            os.unlink(tmp)

    def __repr__(self) -> str:
        s = self.stats.get("settings", {})
        c = self.stats.get("counts", {})
        return (f"<RenderResult {s.get('size')} path={s.get('path')} model={s.get('model')} "
                f"cells={c.get('cells')} fragments={c.get('fragments')} "
                f"{self.stats.get('times', {}).get('total', 0):.2f}s>")


def _short_settings(stats) -> str:
    s = stats.get("settings", {})
    keep = ("mesh", "path", "model", "tf", "size", "view", "zoom", "table_size", "iso")
    return ", ".join(f"{k}={s[k]}" for k in keep if k in s)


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
            b = self.mesh.bounds
            span = float(np.max(b[1] - b[0]))
            raise RenderError(
                f"all {self.mesh.n_cells} cells have zero size: " +
                ("the vertices coincide" if span == 0 else
                 f"the mesh spans {span:.3g}, and its edge lengths underflow float64") +
                "; nothing to render")
        self.load_seconds = time.perf_counter() - t0
        self._arrays: dict = {}
        self._edge_attribs: dict = {}
        self.mesh_label = "default scene (combustion chamber)" if mesh is None else \
            (str(mesh) if not isinstance(mesh, TetMesh) else (self.mesh.name or "TetMesh"))

    def arrays(self, s_range, recentre="auto"):
        """The vertex arrays for the scalar mapping ``s_range`` (cached), relative to the origin
        :func:`celproj.attributes.recentre_origin` picks with ``recentre``."""
        key = (float(s_range[0]), float(s_range[1]), str(recentre))
        a = self._arrays.get(key)
        if a is None:
            try:
                a = build_arrays(self.mesh, key[:2], recentre=recentre)
            except ValueError as exc:
                raise RenderError(str(exc)) from None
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

    def render(self, *, size=None, path: str = "geforce3", model: str = "ea",
               tf=None, iso=None, lights=None, view=DEFAULT_VIEW, zoom: float = 1.0,
               camera: Camera | None = None, table_size: int = DEFAULT_TABLE_SIZE,
               length_size: int | None = None, min_texture_size: int = 32,
               precision: str | None = None, batch_cells: int = DEFAULT_BATCH_CELLS,
               ordering: str = "auto", progress=None, engine: str = "fused",
               model_options: dict | None = None, edge_fix=None,
               reference_tol: float = 1e-6, force=(), recentre="auto",
               draw_observers=()) -> RenderResult:
        """Render one image. Parameters as :func:`render`."""
        if isinstance(force, str):
            force = (force,)
        force = tuple(dict.fromkeys(str(f).replace("-", "_") for f in (force or ())))
        for f in force:
            if f not in FORCEABLE:
                raise RenderError(f"cannot force {f!r}; forceable parts: "
                                  f"{', '.join(FORCEABLE)}")
        if force and path in ("raycast", "reference"):
            raise RenderError(f"force applies to the cell-projection paths, not {path!r}")
        times = {}
        t_start = time.perf_counter()
        mesh = self.mesh
        if path == "raycast":
            # The multi-pass ARB_fragment_program ray caster of the second seed; it refuses
            # the options it cannot honour (iso-values, lights, the edge fix) with a
            # RenderError. Its own options (max_passes, time_limit, ...) come as model_options.
            from .raycast import render_for_path
            return render_for_path(
                self, size=size, model=model, tf=tf, view=view, zoom=zoom, camera=camera,
                table_size=table_size, length_size=length_size, engine=engine, iso=iso,
                lights=lights, edge_fix=edge_fix, **(model_options or {}))
        if path not in ALL_PATHS:
            raise RenderError(f"unknown path {path!r}; paths: {', '.join(ALL_PATHS)}")
        edge_fix_asked = edge_fix is not None
        if edge_fix is None:
            edge_fix = DEFAULT_EDGE_FIX
        if isinstance(edge_fix, str):
            if edge_fix not in ("on", "off"):
                raise RenderError(f"edge_fix must be 'on' or 'off', got {edge_fix!r}")
            edge_fix = edge_fix == "on"
        edge_fix = bool(edge_fix)
        if camera is not None:
            try:
                cam = camera if isinstance(camera, Camera) else Camera.load(camera)
            except (OSError, ValueError) as exc:
                raise RenderError(f"camera {camera!s}: {exc}") from None
            if size is not None:
                # An explicit size wins: same matrices, the viewport of the new window.
                w, h = _size(size)
                cam = Camera(cam.modelview, cam.projection, (0, 0, w, h))
            else:
                w, h = cam.viewport[2] + cam.viewport[0], cam.viewport[3] + cam.viewport[1]
        else:
            w, h = _size(size if size is not None else DEFAULT_SIZE)
            try:
                az, el = (float(v) for v in view)
            except (TypeError, ValueError):
                raise RenderError(f"view wants (azimuth, elevation), got {view!r}") from None
            if not (np.isfinite(zoom) and zoom > 0):
                raise RenderError(f"zoom must be positive, got {zoom!r}")
            cam = Camera.orbit(mesh.bounds, w, h, az, el, zoom)
        if cam.is_perspective:
            what = ("the reference ray caster" if path == "reference" else
                    "the cell projection (its vertex program takes one view direction, c[12], "
                    "for every ray)")
            raise RenderError(f"path {path!r}: {what} is orthographic only; the camera is "
                              f"perspective: use path 'raycast' (--path raycast), which renders "
                              f"perspective cameras")
        _pow2("table size", table_size)
        n_l = _pow2("length size", length_size or table_size)
        _pow2("minimum texture size", min_texture_size)
        if precision not in (None, "hardware", "float"):
            raise RenderError(f"precision must be 'hardware' or 'float', got {precision!r}")
        if ordering not in ("auto", "mpvo", "mpvonc", "centroid"):
            raise RenderError(f"ordering must be auto, mpvo, mpvonc or centroid, got {ordering!r}")
        try:
            batch_cells = int(batch_cells)
        except (TypeError, ValueError):
            batch_cells = 0
        if batch_cells < 1:
            raise RenderError("batch_cells must be a positive integer")
        try:
            recentre = recentre_mode(recentre)
            origin = recentre_origin(mesh.bounds, recentre)
        except ValueError as exc:
            raise RenderError(str(exc)) from None
        tf_obj = load_tf(tf, mesh)
        iso_t = tuple(float(v) for v in (iso or ()))
        req = ModelRequest(tf=tf_obj, iso=iso_t, lights=list(lights or []), path=path,
                           scalar_range=mesh.scalar_range, options=dict(model_options or {}),
                           default_tf=lambda: default_tf(mesh),
                           bounds=np.asarray(mesh.bounds, np.float64).reshape(2, 3),
                           edge_fix=edge_fix, origin=origin)
        try:
            setup = model_setup(model, req)
            fix_note = None
            if edge_fix and not edge_fix_asked and path != "reference":
                fix_note = _default_edge_fix_fails(setup, path)
                if fix_note is not None:
                    # The fix was the default, not asked for: this model's program cannot take
                    # it, so the model renders as the slides do (asked for, it is an error).
                    edge_fix = False
                    req.edge_fix = False
                    setup = model_setup(model, req)
        except (ValueError, TypeError) as exc:
            raise RenderError(str(exc)) from None
        if path == "reference":
            return self._render_reference(setup, cam, w, h, t_start, reference_tol, progress,
                                          req, table_size)
        # Only what the model really leaves out can be forced on; the rest of ``force`` is moot.
        model_left = {left_out_part(t) for t in setup.left_out}
        forced = [f for f in FORCEABLE if f in force and f in model_left
                  and not (f == "table_3d" and path == "float")]   # the float path: no table
        pth = get_path(path)
        if precision is None:
            precision = "float" if path == "float" else "hardware"

        # Scalar mapping: table nodes at the TF's domain ends (or the iso range for models
        # without a TF), texel centres on the nodes.
        if setup.tf is not None:
            nodes = setup.tf.domain
        else:
            lo, hi = mesh.scalar_range
            nodes = (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)
        arrays_t0 = time.perf_counter()
        probe = TableResources(nodes, table_size, n_l, 1.0, min_texture_size, precision)
        arrays = self.arrays(probe.s_range, recentre)
        D = float(arrays.max_scale)
        # Both cards' 3D tables clamp at the first length texel centre (notes 1b): the fix maps
        # l/D onto texel-centred length nodes on the GeForce3 and the Radeon 8500 alike.
        centred_length = edge_fix and path in ("geforce3", "radeon8500") and setup.table == "3d"
        res = TableResources(nodes, table_size, n_l, D, min_texture_size, precision,
                             edge_fix=edge_fix, centred_length=centred_length,
                             force_3d="table_3d" in forced)
        times["arrays"] = time.perf_counter() - arrays_t0

        # ---- the context and its state
        from gpuemu import Context
        depth_on = bool(setup.depth_test) or "depth_buffer" in forced
        ctx = Context(w, h, color=pth.color_format, depth=depth_on, engine=engine)
        for o in draw_observers:
            ctx.add_draw_observer(o)
        text, source = pth.vertex_program(setup)
        edge_params = {}
        if edge_fix:
            from .edges import apply_edge_fix, edge_fix_parameters
            try:
                text = apply_edge_fix(text, centred_min_texture=(path == "geforce3"),
                                      centred_length_axis=centred_length, source=source)
            except ValueError as exc:
                raise RenderError(f"--edge-fix: {exc}") from None
            source += " + edge fix"
            edge_params = edge_fix_parameters(min_texture_size, n_l if centred_length else None)
        if "lighting" in forced:
            text = _forced_lighting(text)
            source += " + forced lighting instructions"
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
        # float64 before LoadMatrixf (celproj.attributes, "positions far from the origin").
        ctx.LoadMatrixf((np.asarray(cam.modelview, np.float64)
                         @ translation(arrays.origin)).T.ravel())
        ctx.TrackMatrixNV(gl.VERTEX_PROGRAM_NV, 0, gl.MODELVIEW_PROJECTION_NV, gl.IDENTITY_NV)
        # c[8].x, the invalid ray parameter: the slides' 1000 for meshes whose longest edge D is
        # at most 1, else 1000 D. It must exceed every cell's longest edge (invalid / scale > 1
        # clamps in the minimum), and the edge-artifact band (beta_j < lambda_exit / invalid,
        # docs/cell_projection.md) keeps the relative width it has with the slides' value.
        invalid = 1000.0 * max(1.0, D)
        params = program_parameters(cam, D, invalid=invalid, origin=arrays.origin)
        for i in (8, 11, 12, 18, 19, 20):
            ctx.ProgramParameter4fvNV(gl.VERTEX_PROGRAM_NV, i, params[i])
        for i, v in {**edge_params, **setup.parameters}.items():
            ctx.ProgramParameter4fvNV(gl.VERTEX_PROGRAM_NV, int(i), np.asarray(v, np.float32))
        streams = [(0, arrays.position), (3, arrays.color), (8, arrays.texcoord)]
        if edge_fix:
            streams += sorted(self.edge_fix_attributes(arrays).items())
        for attr, arr in streams:
            ctx.VertexAttribPointerNV(attr, 4, gl.FLOAT, 0, arr)
            ctx.EnableClientState(gl.VERTEX_ATTRIB_ARRAY0_NV + attr)
        # the plugged stages' own (staged) kernels: Numba's behind the fused engine
        path_info = pth.configure(ctx, setup, res,
                                  engine="numba" if engine == "fused" else engine)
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
        times["setup"] = time.perf_counter() - t_start

        # ---- order
        t0 = time.perf_counter()
        towards = cam.towards_viewer()
        order_info = None
        if setup.sort or "sort" in forced:
            from .ordering import visibility_order
            o = visibility_order(mesh, direction=-towards, method=ordering)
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

        # ---- draw
        t0 = time.perf_counter()
        bar = _Progress(mesh.n_cells, progress)
        idx_all = arrays.indices(order)
        per = max(int(batch_cells), 1) * 12
        stage = {"vertex": 0.0, "geometry": 0.0, "raster": 0.0, "interpolate": 0.0,
                 "shade": 0.0, "ops": 0.0}
        counts = {"vertices": 0, "primitives": 0, "culled": 0, "fragments": 0, "killed": 0,
                  "blended": 0, "written": 0, "clipped": 0}
        try:
            for start in range(0, idx_all.size, per):
                idx = idx_all[start:start + per]
                ctx.DrawElements(gl.TRIANGLES, idx.size, gl.UNSIGNED_INT, idx)
                st = ctx.last_draw
                for k in stage:
                    stage[k] += st.seconds.get(k, 0.0)
                for k in counts:
                    counts[k] += getattr(st, k)
                bar.update(min(mesh.n_cells, (start + per) // 12))
        finally:
            bar.close()
        if ctx.GetError():
            raise RenderError(f"GL error while drawing: {'; '.join(str(e) for e in ctx.error_log)}")
        draw = time.perf_counter() - t0
        times["vertex"] = stage["vertex"] + stage["geometry"]
        times["raster"] = stage["raster"] + stage["interpolate"]
        times["fragment"] = stage["shade"]
        times["blend"] = stage["ops"]
        times["fetch"] = max(draw - sum(stage.values()), 0.0)
        pixels = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)
        times["total"] = time.perf_counter() - t_start

        front = counts["primitives"] - counts["culled"]
        left_out = [t for t in setup.left_out if left_out_part(t) not in forced]
        if path == "float":
            left_out.append("pre-integration table and minimum texture (exact per-fragment "
                            "arithmetic)")
        elif setup.table is None:
            left_out.append("pre-integration table (no model uses one)")
        notes = list(setup.notes) + ([fix_note] if fix_note else [])
        if setup.table is not None and path != "float":
            from .paths import table_texels
            if setup.shader is None:
                mx = float(table_texels(setup, res).max())
                if mx > 1.0:
                    notes.append(f"table values up to {mx:.3g} clamp to 1 in "
                                 f"{gl.name(setup.table_format)}")
        stats = {
            "settings": {
                "mesh": self.mesh_label, "scalar": mesh.scalar_name, "path": path,
                "model": setup.name, "tf": getattr(setup.tf, "name", None) if setup.tf else None,
                "iso": list(iso_t), "size": f"{w}x{h}",
                "view": None if camera is not None else [float(v) for v in view],
                "zoom": None if camera is not None else float(zoom),
                "table_size": int(table_size), "length_size": n_l,
                "invalid_parameter": invalid,
                "thickness_range": D, "scalar_mapping": list(res.s_range),
                "precision": precision, "vertex_program": source,
                "blend": b.describe(), "depth_test": bool(setup.depth_test),
                "depth_buffer": ctx.framebuffer.depth is not None,
                "alpha_test": None if setup.alpha_test is None else
                [gl.name(setup.alpha_test[0]), float(setup.alpha_test[1])],
                "edge_fix": "on" if edge_fix else "off",
                "recentre": recentre, "origin": [float(v) for v in arrays.origin],
                "sorted": bool(setup.sort), "ordering": order_info,
                "framebuffer": pth.color_format, "batch_cells": int(batch_cells),
                "engine": engine, "path_setup": path_info,
                "modelview": cam.modelview.tolist(), "projection": cam.projection.tolist(),
                "viewport": list(cam.viewport),
            },
            # Camera.load reads this key: a --json output is a --camera file.
            "camera": cam.to_dict(),
            "counts": {"cells": int(mesh.n_cells), "front_faces": int(front),
                       "vertices": int(counts["vertices"]), "fragments": int(counts["fragments"]),
                       "blended": int(counts["blended"]), "killed": int(counts["killed"]),
                       "clipped_triangles": int(counts["clipped"])},
            "times": {k: round(v, 6) for k, v in times.items()},
            "cells_per_second": round(mesh.n_cells
                                      / max(times["total"] - times["arrays"], 1e-9), 1),
            # which engine drew (fused, or staged with the reason), draws per engine
            "engines": dict(ctx.engine_draws),
            "left_out": left_out,
            "forced": forced,
            "notes": notes,
        }
        return RenderResult(np.ascontiguousarray(pixels, np.float32), stats, cam,
                            pth.color_format)

    def _render_reference(self, setup, cam, w, h, t_start, tol, progress, req, table_size):
        """``path="reference"``: the exact float64 ray caster of :mod:`celproj.reference`."""
        from .reference import render_reference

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
            "notes": [],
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
        :mod:`celproj.models` registers, e.g. ``"iso"``).
    tf : TransferFunction, preset name or ParaView JSON, optional
    iso : sequence of float, optional
    lights : list of (direction (3,), colour (3,)), optional
    view : (azimuth, elevation) degrees
    zoom : float
    camera : Camera or path of a ``--json``/camera JSON file, optional
        Overrides ``view`` and ``zoom``. Orthographic on every path but ``"raycast"``: a
        perspective camera is refused there with a :class:`RenderError`.
    table_size : int
        Pre-integration table texels per scalar axis (power of two); ``length_size`` for the
        length axis (default the same).
    min_texture_size : int
        GeForce3 minimum texture size.
    precision : {"hardware", "float"}, optional
        Combiner / ATI register precision; default "hardware" except on the float path.
    batch_cells : int
        Cells per DrawElements call (bounds memory only).
    ordering : {"auto", "mpvo", "mpvonc", "centroid"}
    progress : bool or None
        Progress bar on stderr; None: only on a terminal.
    edge_fix : bool or {"off", "on"}, optional
        The edge-artifact fix (:mod:`celproj.edges`); default on (:data:`DEFAULT_EDGE_FIX`;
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
        into the modelview in float64 (:func:`celproj.attributes.recentre_origin`): ``"auto"``
        (default) where the mesh's offset from the origin would cost float32 positions more
        than 4 bits, ``"on"`` always, ``"off"`` never (the slides' model coordinates).
        ``stats["settings"]["origin"]`` says which origin was used.
    draw_observers : sequence, optional
        Draw observers (:mod:`gpuemu.pipeline.observers`) attached to the cell-projection
        paths' context (``celproj debug-pixel`` records a pixel's history with one).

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


class _CallableModule(type(sys)):
    """``celproj.render`` is this module once it is imported; calling it renders, so
    ``celproj.render(mesh)`` works however the module was imported."""

    def __call__(self, *args, **kwargs):
        return render(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
