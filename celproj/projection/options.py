"""The options of a cell-projection render, checked once (:func:`validate_options`).

:meth:`celproj.projection.renderer.Renderer.render` takes its keywords as the user gave them;
every check that can fail before anything is built is here, in the order the renderer has
always made them (so the first bad option is the one reported), and what comes out is a
:class:`RenderOptions` whose values are the ones the render uses (the camera built, the edge fix
a bool, sizes as ints, the transfer function loaded).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import RenderError
from ..optics.transfer import load_tf
from .attributes import recentre_mode, recentre_origin
from .camera import Camera, ViewCamera, load_camera, parse_size
from .paths import PATHS, PERSPECTIVE_PATHS

__all__ = ["RenderOptions", "validate_options", "resolve_camera", "validate_force", "left_out_part", "FORCEABLE",
           "ALL_PATHS", "EXTRA_PATHS", "DEFAULT_SIZE", "DEFAULT_VIEW", "DEFAULT_TABLE_SIZE",
           "DEFAULT_BATCH_CELLS", "DEFAULT_EDGE_FIX"]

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


def validate_force(force, path: str) -> tuple:
    """``force=`` as a tuple of :data:`FORCEABLE` names (``"depth-buffer"`` is
    ``"depth_buffer"``, repeats dropped); refused on the paths that are no cell projection."""
    if isinstance(force, str):
        force = (force,)
    force = tuple(dict.fromkeys(str(f).replace("-", "_") for f in (force or ())))
    for f in force:
        if f not in FORCEABLE:
            raise RenderError(f"cannot force {f!r}; forceable parts: "
                              f"{', '.join(FORCEABLE)}")
    if force and path in ("raycast", "reference"):
        raise RenderError(f"force applies to the cell-projection paths, not {path!r}")
    return force


def _pow2(what: str, n) -> int:
    try:
        v = int(n)
    except (TypeError, ValueError):
        v = 0
    if not (2 <= v <= 1024) or v & (v - 1) or v != n:
        raise RenderError(f"{what} must be a power of two between 2 and 1024 (TEXTURE_3D), "
                          f"got {n!r}")
    return v


@dataclass
class RenderOptions:
    """A cell-projection (or reference) render's options, checked.

    Attributes
    ----------
    path, model : str
    width, height : int
        The window (the camera's viewport ends there).
    camera : Camera
        Orthographic; built from ``view`` and ``zoom`` unless one was given.
    camera_given : bool
        A camera was passed (``view`` and ``zoom`` are then reported as None).
    view : (float, float)
    zoom : float
    tf : TransferFunction or None
        The user's transfer function, loaded (None: the model picks its default).
    iso : tuple of float
    lights : list
    table_size, length_size, min_texture_size : int
        Powers of two; ``length_size`` defaults to ``table_size``.
    precision : {"hardware", "float"} or None
        None until the path is known (:meth:`resolved_precision`).
    ordering : str
    batch_cells : int
    recentre : {"auto", "on", "off"}
    origin : float64 (3,)
        The origin the vertex arrays are built relative to.
    engine : str
    edge_fix : bool
    edge_fix_asked : bool
        The caller chose the edge fix (False: the default, which a model's program may refuse).
    force : tuple of str
    model_options : dict
    progress : bool or None
    reference_tol : float
    draw_observers : tuple
    precull : bool
        Culling before the vertex stage (:mod:`celproj.projection.precull`).
    """

    path: str
    model: str
    width: int
    height: int
    camera: Camera
    camera_given: bool
    view: tuple
    zoom: float
    tf: object
    iso: tuple
    lights: list
    table_size: int
    length_size: int
    min_texture_size: int
    precision: str | None
    ordering: str
    batch_cells: int
    recentre: str
    origin: np.ndarray
    engine: str
    edge_fix: bool
    edge_fix_asked: bool
    force: tuple = ()
    model_options: dict = field(default_factory=dict)
    progress: object = None
    reference_tol: float = 1e-6
    draw_observers: tuple = ()
    precull: bool = True

    def resolved_precision(self) -> str:
        """``precision``, or the path's default: float on the float path, else hardware."""
        if self.precision is not None:
            return self.precision
        return "float" if self.path == "float" else "hardware"


def _edge_fix_option(edge_fix) -> tuple[bool, bool]:
    asked = edge_fix is not None
    if edge_fix is None:
        edge_fix = DEFAULT_EDGE_FIX
    if isinstance(edge_fix, str):
        if edge_fix not in ("on", "off"):
            raise RenderError(f"edge_fix must be 'on' or 'off', got {edge_fix!r}")
        edge_fix = edge_fix == "on"
    return bool(edge_fix), asked


def resolve_camera(mesh, camera, size=None) -> Camera:
    """``camera`` as a :class:`Camera`: a Camera as it is; a :class:`ViewCamera` (VTK's
    parameters) for the window ``size`` (default 256x256), its clipping range fitted to the
    mesh's bounds where it has none; a dict or a JSON file (:func:`load_camera`) either way.
    A :class:`~celproj.errors.RenderError` for anything else."""
    if isinstance(camera, Camera):
        return camera
    try:
        if not isinstance(camera, ViewCamera):
            if not isinstance(camera, (str, dict)) and not hasattr(camera, "__fspath__"):
                raise ValueError(f"wants a Camera, a ViewCamera, a dict or a JSON file, got "
                                 f"{type(camera).__name__}")
            camera = load_camera(camera)
        if isinstance(camera, ViewCamera):
            w, h = parse_size(size if size is not None else DEFAULT_SIZE)
            return camera.to_camera(w, h, mesh.bounds)
        return camera
    except (OSError, ValueError) as exc:
        label = camera if isinstance(camera, str) else type(camera).__name__
        raise RenderError(f"camera {label!s}: {exc}") from None


def _camera_option(mesh, camera, size, view, zoom, path):
    """The camera and window size; a perspective camera is refused (orthographic paths)."""
    if camera is not None:
        cam = resolve_camera(mesh, camera, size)
        if size is not None:
            # An explicit size wins: same matrices, the viewport of the new window (the VTK
            # parameters stay with them where the window is the one they were made for).
            w, h = parse_size(size)
            same = tuple(cam.viewport) == (0, 0, w, h)
            cam = Camera(cam.modelview, cam.projection, (0, 0, w, h),
                         cam.view if same else None)
        else:
            w, h = cam.viewport[2] + cam.viewport[0], cam.viewport[3] + cam.viewport[1]
    else:
        w, h = parse_size(size if size is not None else DEFAULT_SIZE)
        try:
            az, el = (float(v) for v in view)
        except (TypeError, ValueError):
            raise RenderError(f"view wants (azimuth, elevation), got {view!r}") from None
        if not (np.isfinite(zoom) and zoom > 0):
            raise RenderError(f"zoom must be positive, got {zoom!r}")
        cam = Camera.orbit(mesh.bounds, w, h, az, el, zoom)
    if path in PERSPECTIVE_PATHS and not cam.is_perspective:
        raise RenderError(f"path {path!r} renders perspective cameras (the perspective "
                          f"program); for a parallel view use geforce3, radeon8500 or float")
    if cam.is_perspective and path not in ("reference", "float") + PERSPECTIVE_PATHS:
        what = ("the slides' cell projection (its vertex program takes one view direction, "
                "c[12], for every ray)")
        raise RenderError(f"path {path!r}: {what} is orthographic only on this path; the "
                          f"camera is perspective: use path 'float' or 'radeon9700' (the "
                          f"perspective program), 'raycast' (--path raycast) or 'reference', "
                          f"which render perspective cameras")
    return cam, w, h


def _bool_option(name: str, value) -> bool:
    if value is True or value is False or isinstance(value, (np.bool_,)):
        return bool(value)
    raise RenderError(f"{name} must be True or False, got {value!r}")


def validate_options(mesh, *, size=None, path: str = "geforce3", model: str = "ea", tf=None,
                     iso=None, lights=None, view=DEFAULT_VIEW, zoom: float = 1.0, camera=None,
                     table_size: int = DEFAULT_TABLE_SIZE, length_size: int | None = None,
                     min_texture_size: int = 32, precision: str | None = None,
                     batch_cells: int = DEFAULT_BATCH_CELLS, ordering: str = "auto",
                     progress=None, engine: str = "fused", model_options: dict | None = None,
                     edge_fix=None, reference_tol: float = 1e-6, force=(), recentre="auto",
                     draw_observers=(), scalar_range=None, unit_distance=None,
                     precull=True) -> RenderOptions:
    """Check a render's keywords (those of :func:`celproj.projection.renderer.render`) for
    ``mesh``; raises :class:`~celproj.errors.RenderError` naming the first bad one.

    ``force`` must already have passed :func:`validate_force`.
    """
    if path not in ALL_PATHS + PERSPECTIVE_PATHS:
        raise RenderError(f"unknown path {path!r}; paths: "
                          f"{', '.join(ALL_PATHS + PERSPECTIVE_PATHS)}")
    edge_fix, edge_fix_asked = _edge_fix_option(edge_fix)
    cam, w, h = _camera_option(mesh, camera, size, view, zoom, path)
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
    tf_obj = load_tf(tf, mesh, scalar_range=scalar_range, unit_distance=unit_distance)
    return RenderOptions(
        path=path, model=model, width=w, height=h, camera=cam,
        camera_given=camera is not None, view=view, zoom=zoom, tf=tf_obj,
        iso=tuple(float(v) for v in (iso or ())), lights=list(lights or []),
        table_size=table_size, length_size=n_l, min_texture_size=min_texture_size,
        precision=precision, ordering=ordering, batch_cells=batch_cells, recentre=recentre,
        origin=origin, engine=engine, edge_fix=edge_fix, edge_fix_asked=edge_fix_asked,
        force=tuple(force), model_options=dict(model_options or {}), progress=progress,
        reference_tol=reference_tol, draw_observers=tuple(draw_observers),
        precull=_bool_option("precull", precull))
