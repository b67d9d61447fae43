"""VTK's unstructured-grid volume mappers as peers: the same mesh, transfer function and camera
as a celproj render, rendered by VTK (an optional extra: ``pip install 'gpuemu[peers]'``).

Two mappers, each a *kind*:

* ``vtk-pt``: ``vtkProjectedTetrahedraMapper`` (OpenGL; here Mesa's llvmpipe through
  offscreen EGL),
* ``vtk-rc``: ``vtkUnstructuredGridVolumeRayCastMapper`` (its default Bunyk ray caster and
  integrator, one thread per core).

The transfer function is given to VTK the way a VTK user gives it: the colour points as a
``vtkColorTransferFunction``, the extinction as a scalar opacity function with a
``ScalarOpacityUnitDistance`` ``d`` (VTK's extinction is ``opacity / d``,
:mod:`celproj.optics.transfer`), so ``opacity_i = tau_i * d``; ``d`` is chosen so that the
largest opacity is :data:`MAX_OPACITY` (an opacity of 1 would be a special case to some of
VTK's integrators).

The image is read back as 8-bit RGBA. VTK composites over its background, so the
premultiplied colour is the render over black, and alpha comes from a second, untimed render
over white: ``C_white - C_black = 1 - alpha`` per channel (the mean of the three; the 8-bit
framebuffer's rounding is VTK's own error and counts as such). Rows are bottom row first, as
``RenderResult.pixels``.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

__all__ = ["KINDS", "MAX_OPACITY", "have_vtk", "render_vtk", "vtk_grid", "vtk_property",
           "set_vtk_camera"]

#: kind -> description.
KINDS = {"vtk-pt": "VTK projected tetrahedra", "vtk-rc": "VTK unstructured ray cast"}
#: The largest opacity given to VTK (the unit distance is chosen for it).
MAX_OPACITY = 0.9


def _offscreen_default() -> None:
    # Without an X display VTK's default window tries X first and warns before it falls back;
    # ask for the EGL window directly (a user's own choice is kept).
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def have_vtk() -> bool:
    """Whether VTK imports (the ``peers`` extra)."""
    _offscreen_default()
    try:
        import vtkmodules.vtkRenderingCore  # noqa: F401
    except ImportError:
        return False
    return True


def _need_vtk():
    if not have_vtk():
        from ..errors import RenderError
        raise RenderError("the VTK peers need VTK: pip install 'gpuemu[peers]'")


def vtk_grid(mesh):
    """The mesh as a ``vtkUnstructuredGrid`` of tetrahedra with the point scalars ``s``."""
    _need_vtk()
    import vtk
    from vtk.util import numpy_support as ns

    pts = vtk.vtkPoints()
    pts.SetData(ns.numpy_to_vtk(np.ascontiguousarray(mesh.points, np.float64), deep=True))
    grid = vtk.vtkUnstructuredGrid()
    grid.SetPoints(pts)
    cells = np.hstack([np.full((mesh.n_cells, 1), 4), mesh.cells]).astype(np.int64).ravel()
    ca = vtk.vtkCellArray()
    legacy = ns.numpy_to_vtkIdTypeArray(cells, deep=True)     # (4, i, j, k, l) per cell
    if hasattr(ca, "ImportLegacyFormat"):
        ca.ImportLegacyFormat(legacy)
    else:                                                      # VTK before 9.0
        ca.SetCells(mesh.n_cells, legacy)
    grid.SetCells(vtk.VTK_TETRA, ca)
    sc = ns.numpy_to_vtk(np.ascontiguousarray(mesh.scalars, np.float64), deep=True)
    sc.SetName("s")
    grid.GetPointData().SetScalars(sc)
    return grid


def unit_distance(tf) -> float:
    """The ``ScalarOpacityUnitDistance`` given to VTK for ``tf``: the largest extinction times
    it is :data:`MAX_OPACITY` (1 for a transparent TF)."""
    top = float(np.max(tf.tau))
    return MAX_OPACITY / top if top > 0 else 1.0


def vtk_property(tf):
    """A ``vtkVolumeProperty`` equal to ``tf`` (linear interpolation, no shading)."""
    _need_vtk()
    import vtk

    d = unit_distance(tf)
    ctf, otf = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    for s, (r, g, b), tau in zip(tf.s, tf.rgb, tf.tau):
        ctf.AddRGBPoint(float(s), float(r), float(g), float(b))
        otf.AddPoint(float(s), float(tau) * d)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(d)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    return prop


def set_vtk_camera(vcam, camera) -> None:
    """Make the ``vtkCamera`` ``vcam`` show what the celproj :class:`Camera` ``camera`` shows:
    the eye, view direction and view up from the modelview, the parallel scale (orthographic)
    or view angle (perspective) and the clipping range from the projection. The projection must
    be centred (a symmetric ``glOrtho`` / ``glFrustum`` window, as every celproj camera is)."""
    mv = np.asarray(camera.modelview, np.float64)
    p = np.asarray(camera.projection, np.float64)
    if abs(p[0, 2]) > 1e-9 or abs(p[1, 2]) > 1e-9 or abs(p[0, 3]) > 1e-9 or abs(p[1, 3]) > 1e-9:
        raise ValueError("VTK peers need a centred projection window")
    inv = np.linalg.inv(mv)
    eye = inv[:3, 3]
    back = inv[:3, 2] / np.linalg.norm(inv[:3, 2])         # eye-space +z in world space
    up = inv[:3, 1] / np.linalg.norm(inv[:3, 1])
    perspective = bool(getattr(camera, "is_perspective", False))
    if perspective:
        near = p[2, 3] / (p[2, 2] - 1.0)
        far = p[2, 3] / (p[2, 2] + 1.0)
    else:
        near = (p[2, 3] + 1.0) / p[2, 2]
        far = (p[2, 3] - 1.0) / p[2, 2]
    dist = 0.5 * (near + far)
    vcam.SetPosition(*eye)
    vcam.SetFocalPoint(*(eye - back * dist))
    vcam.SetViewUp(*up)
    if perspective:
        vcam.ParallelProjectionOff()
        vcam.SetViewAngle(math.degrees(2.0 * math.atan(1.0 / p[1, 1])))
    else:
        vcam.ParallelProjectionOn()
        vcam.SetParallelScale(1.0 / p[1, 1])
    vcam.SetClippingRange(float(near), float(far))


def render_vtk(mesh, tf, camera, size, kind="vtk-pt", *, repeats=3, grid=None):
    """Render ``mesh`` with VTK's mapper ``kind`` at ``size`` x ``size``.

    Returns
    -------
    (pixels, info)
        ``pixels``: premultiplied RGBA float32 (H, W, 4), bottom row first; ``info``:
        ``seconds`` (median of ``repeats`` warm renders, after one untimed render),
        ``seconds_min``, ``first_seconds`` (the first render: VTK's set-up, sorting
        structures, shader compilation), ``fragments`` (0: VTK does not say) and
        ``left_out`` (empty).
    """
    _need_vtk()
    import vtk
    from vtk.util import numpy_support as ns

    if kind not in KINDS:
        raise ValueError(f"VTK peer kind must be one of {sorted(KINDS)}, got {kind!r}")
    grid = vtk_grid(mesh) if grid is None else grid
    if kind == "vtk-pt":
        mapper = vtk.vtkProjectedTetrahedraMapper()
    else:
        mapper = vtk.vtkUnstructuredGridVolumeRayCastMapper()
        mapper.SetNumberOfThreads(os.cpu_count() or 1)
    mapper.SetInputData(grid)
    vol = vtk.vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(vtk_property(tf))
    ren = vtk.vtkRenderer()
    ren.SetBackground(0.0, 0.0, 0.0)
    ren.AddVolume(vol)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(int(size), int(size))
    set_vtk_camera(ren.GetActiveCamera(), camera)

    def grab():
        g = vtk.vtkWindowToImageFilter()
        g.SetInput(win)
        g.SetInputBufferTypeToRGB()
        g.ReadFrontBufferOff()
        g.Update()
        a = ns.vtk_to_numpy(g.GetOutput().GetPointData().GetScalars())
        return a.reshape(int(size), int(size), 3).astype(np.float32) / np.float32(255.0)

    t0 = time.perf_counter()
    win.Render()
    first = time.perf_counter() - t0
    times = []
    for _ in range(max(int(repeats), 1)):
        t0 = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t0)
    black = grab()
    ren.SetBackground(1.0, 1.0, 1.0)
    win.Render()
    white = grab()
    win.Finalize()
    alpha = np.clip(1.0 - (white - black).mean(axis=-1), 0.0, 1.0).astype(np.float32)
    pixels = np.concatenate([black, alpha[..., None]], axis=-1)
    info = {"seconds": float(np.median(times)), "seconds_min": float(min(times)),
            "first_seconds": first, "fragments": 0, "left_out": []}
    return pixels, info
