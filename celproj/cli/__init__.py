"""``celproj``: the cell-projection application's command line.

With no command it runs the main job, ``render`` of the default scene. Commands:

    celproj [render] [MESH] [-o OUT] [...]   render a mesh (default: the combustion chamber)
    celproj vertex-demo                      run the complete cell-projection vertex program
                                             on a built-in tetrahedron with both engines and
                                             print its per-vertex outputs

Other modules add commands through :func:`~celproj.cli.common.register_subcommand`:
``register_subcommand("debug-pixel", add_parser, run)`` (:mod:`celproj.cli.debug_pixel`,
:mod:`celproj.cli.report`).
"""
from __future__ import annotations

import argparse
import json
import re
import sys

import numpy as np

from .common import _SUBCOMMANDS, parse_view, register_subcommand

__all__ = ["main", "vertex_demo", "build_parser", "register_subcommand", "render_command",
           "parse_view"]

#: Further modules whose import registers subcommands (missing ones are skipped); the
#: package's own (debug-pixel, report) are imported by :func:`build_parser`.
HOOK_MODULES: tuple = ()


def _load_hooks() -> None:
    import importlib

    from . import debug_pixel, info, report  # noqa: F401  (importing them registers their commands)

    for mod in HOOK_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise


def vertex_demo(out=None, azimuth: float = 30.0, elevation: float = 20.0) -> int:
    """Assemble ``programs/weiler2002/cellproj.vp``, run it on the front faces of a built-in
    tetrahedron with the NumPy interpreter and the compiled kernel, print the outputs and
    whether the two engines agree bit for bit. Returns the exit status."""
    from gpuemu import programs, vp

    from ..projection.attributes import build_arrays, program_parameters
    from ..projection.camera import Camera
    from ..mesh.generators import single_tetrahedron

    out = out or sys.stdout
    mesh = single_tetrahedron()
    arrays = build_arrays(mesh)
    cam = Camera.orbit(mesh.bounds, 256, 256, azimuth, elevation)
    params = program_parameters(cam, thickness_range=arrays.max_scale, origin=arrays.origin)
    prog = vp.assemble(programs.read("weiler2002/cellproj.vp"), source="weiler2002/cellproj.vp")

    front = arrays.front_face_mask(cam.towards_viewer())[0]          # (4,) faces of cell 0
    sel = np.flatnonzero(np.repeat(front, 3))
    inputs = {"OPOS": arrays.position[sel], "COL0": arrays.color[sel], "TEX0": arrays.texcoord[sel]}
    wanted = ("HPOS", "TEX0", "TEX1", "TEX2", "TEX3", "COL0")
    res = {e: prog.run(inputs, params, engine=e, outputs=wanted) for e in ("numpy", "numba")}
    same = all(np.array_equal(res["numpy"][k].view(np.uint32), res["numba"][k].view(np.uint32))
               for k in wanted)

    print(f"{prog!r}", file=out)
    print(f"mesh: {mesh.name}, view azimuth {azimuth:g}, elevation {elevation:g}; "
          f"{int(front.sum())} front faces of 4, {sel.size} vertices", file=out)
    print("c[12] (towards viewer) = " + " ".join(f"{v:+.6f}" for v in params[12, :3]), file=out)
    np.set_printoptions(precision=6, suppress=True, linewidth=120)
    for i, vtx in enumerate(sel):
        face, j = divmod(int(vtx), 3)
        print(f"face {face} vertex idx {j}: v = {arrays.position[vtx, :3]}", file=out)
        for k in wanted:
            vals = " ".join(f"{v:+.6f}" for v in res["numba"][k][i])
            print(f"    o[{k}] = ({vals})", file=out)
    print("engines bit-identical: " + ("yes" if same else "NO"), file=out)
    return 0 if same else 1


def _add_render_arguments(r: argparse.ArgumentParser) -> None:
    from ..raycast.options import add_arguments as add_raycast_arguments
    from ..projection.options import ALL_PATHS, EXTRA_PATHS
    from ..projection.paths import PERSPECTIVE_PATHS

    r.add_argument("mesh", nargs="?", metavar="MESH",
                   help="mesh file (.off, PLOT3D .xyz with its q file, meshio formats); "
                        "default: the embedded combustion chamber")
    r.add_argument("-o", "--output", default="celproj.png", metavar="OUT",
                   help="image file in any format OpenImageIO writes, by its extension: .png "
                        "(8-bit), .exr (float RGBA), .tif, .jpg, .bmp, .tga, .webp, .hdr, ...; "
                        "default celproj.png")
    r.add_argument("--background", default=None, metavar="COLOUR",
                   help="background colour: R,G,B in [0, 1], #rrggbb or a colour name "
                        "(default black; white for --model absorption)")
    r.add_argument("--legend", default=None, metavar="FILE",
                   help="also write a colour legend of the transfer function (its colour bar "
                        "over the scalar range and the opacity per unit distance) to FILE "
                        "(.png, .pdf, .svg)")
    r.add_argument("--transparent", action="store_true",
                   help="RGBA with the coverage as alpha (PNG, TIFF, EXR, ...; models ea "
                        "and iso)")
    r.add_argument("--size", default=None, metavar="WxH", help="image size (default 256x256)")
    r.add_argument("--path", default="geforce3",
                   choices=ALL_PATHS + PERSPECTIVE_PATHS + EXTRA_PATHS,
                   help="fragment stage: the GeForce3/4 or Radeon 8500 programs, exact float "
                        "arithmetic, the float64 reference ray caster, the perspective "
                        "program on ARB_fragment_program hardware (radeon9700, perspective "
                        "cameras only), or the multi-pass ARB_fragment_program ray caster "
                        "(raycast)")
    from ..projection.models import model_names
    r.add_argument("--model", default="ea",
                   help=f"optical model: {', '.join(model_names())} (default ea)")
    r.add_argument("--iso", default=None, metavar="VALUES",
                   help="comma-separated iso-values (for --model iso)")
    r.add_argument("--light", action="append", default=None, metavar="X,Y,Z[,R,G,B]",
                   help="directional light (model coordinates, towards the light) and its "
                        "colour (default 1,1,1) for lit isosurfaces; repeat for more lights")
    from ..optics.transfer import PRESETS, matplotlib_names
    mpl = [n for n in matplotlib_names() if not n.endswith("_r")]
    r.add_argument("--tf", default=None, metavar="PRESET_OR_JSON",
                   help="transfer function: a ParaView JSON colour map (its opacity "
                        "'Points' with VTK's meaning, see --unit-distance; colour spaces RGB, "
                        "HSV, Lab, Diverging, Step) or a name: celproj's "
                        f"{', '.join(repr(n) for n in PRESETS)} or a matplotlib colormap "
                        f"({', '.join(mpl)}; NAME_r reversed); rescaled to the data range "
                        "or --range")
    r.add_argument("--range", default=None, metavar="MIN,MAX",
                   help="scalar range the transfer function spans (default: the data range)")
    r.add_argument("--unit-distance", default=None, type=float, metavar="U",
                   help="VTK's ScalarOpacityUnitDistance in mesh units: extinction = opacity "
                        "/ U (default for a JSON map: ParaView's, the bounds' diagonal over "
                        "the cube root of the cell count; a named map then has an opacity "
                        "ramp 0..1)")
    r.add_argument("--scalar", default=None, metavar="NAME", help="point field to render")
    r.add_argument("--q", default=None, metavar="QFILE", help="PLOT3D solution file")
    r.add_argument("--view", default=None, metavar="AZIMUTH,ELEVATION",
                   help="view direction in degrees (default 30,20): in VTK's terms a parallel "
                        "camera on the -y side of the data's centre with view-up +z, "
                        "ResetCamera, then Azimuth(AZIMUTH), Elevation(ELEVATION), Zoom(--zoom)")
    r.add_argument("--zoom", default=1.0, type=float, metavar="F",
                   help="zoom factor (vtkCamera::Zoom: the parallel scale, or the view angle in "
                        "perspective, divided by F)")
    r.add_argument("--camera", default=None, metavar="FILE.json",
                   help="camera from a --json output or a camera file: matrices (modelview, "
                        "projection, viewport) or VTK's parameters (position, focal_point, "
                        "view_up, view_angle, parallel_scale, parallel_projection, or "
                        "ParaView's CameraPosition, ...)")
    g = r.add_argument_group(
        "camera as VTK has it",
        "vtkCamera's parameters and operations (instead of --view). Without --position the "
        "camera is reset to the data's bounds (vtkRenderer::ResetCamera) looking along its "
        "view direction (default -z, view-up +y as in VTK); then Azimuth, Elevation, Roll, "
        "Dolly and Zoom are applied in that order and the clipping range fitted to the "
        "bounds. With --camera FILE they change that file's camera.")
    g.add_argument("--position", default=None, metavar="X,Y,Z", help="camera position")
    g.add_argument("--focal-point", default=None, metavar="X,Y,Z",
                   help="focal point (default: the centre of the bounds)")
    g.add_argument("--view-up", default=None, metavar="X,Y,Z", help="view-up (default 0,1,0)")
    g.add_argument("--view-angle", default=None, type=float, metavar="DEG",
                   help="vertical view angle, degrees (default 30; perspective projection, "
                        "and what ResetCamera uses to place the camera)")
    g.add_argument("--parallel-scale", default=None, type=float, metavar="S",
                   help="half the image height in data units (parallel projection; default "
                        "ResetCamera's: the radius of the bounds' sphere)")
    g.add_argument("--projection", default=None, choices=("parallel", "perspective"),
                   help="parallel (default; the cell-projection paths are parallel only) or "
                        "perspective (VTK's own default; --path raycast)")
    g.add_argument("--azimuth", default=0.0, type=float, metavar="DEG",
                   help="vtkCamera::Azimuth: rotate the position about the view-up through "
                        "the focal point")
    g.add_argument("--elevation", default=0.0, type=float, metavar="DEG",
                   help="vtkCamera::Elevation: rotate the position about the camera's right "
                        "axis (negated) through the focal point")
    g.add_argument("--roll", default=0.0, type=float, metavar="DEG",
                   help="vtkCamera::Roll: rotate the view-up about the view direction")
    g.add_argument("--dolly", default=1.0, type=float, metavar="F",
                   help="vtkCamera::Dolly: divide the distance to the focal point by F")
    r.add_argument("--table-size", default=64, type=int, metavar="N",
                   help="pre-integration table texels per axis (power of two, default 64)")
    r.add_argument("--edge-fix", default=None, choices=("off", "on"),
                   help="the edge-artifact fix (default on; off: the slides' method as "
                        "printed, with its edge artifacts)")
    r.add_argument("--model-option", action="append", default=None, metavar="KEY=VALUE",
                   help="a model option (repeatable), VALUE as JSON or else a string, e.g. "
                        "ambient=0.5, colors=[[1,0,0]], alpha=ramp, far_weight=0.1")
    r.add_argument("--force", action="append", default=None, metavar="PART",
                   choices=("sort", "depth_buffer", "lighting", "blending", "table_3d"),
                   help="keep a part the model leaves out (repeatable): sort, depth_buffer, "
                        "lighting, blending (the image stays bit for bit), table_3d (within "
                        "1/255); --json lists it under forced (for timing what leaving it "
                        "out saves)")
    r.add_argument("--recentre", default="auto", choices=("auto", "on", "off"),
                   help="build the vertex arrays relative to an origin near the mesh, the "
                        "translation folded into the modelview in float64 (default auto: "
                        "where the mesh's offset would cost float32 positions over 4 bits)")
    r.add_argument("--engine", default="fused", choices=("fused", "numba", "numpy"),
                   help="the emulator's engine: fused (default: one generated routine per draw "
                        "state), numba (stage at a time, compiled) or numpy (stage at a time, "
                        "the reference interpreter); the same image bits")
    r.add_argument("--json", action="store_true",
                   help="print one JSON object with settings, camera, counts and times")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--bricks", type=int, default=None, metavar="K",
                   help="sort-last: partition the mesh into K k-d bricks (crossing cells "
                        "clipped), render each, composite in visibility order "
                        "(docs/distributed.md)")
    r.add_argument("--scheduler", default="none", metavar="none|local[:N]|tcp://HOST:PORT",
                   help="where the bricks render (with --bricks): none (this process), "
                        "local[:N] (a Dask LocalCluster of N workers), or a Dask scheduler's "
                        "address; needs pip install 'gpuemu[distributed]'")
    add_raycast_arguments(r)


def _render_options(args) -> dict:
    """The model options, plus the ray caster's own options for ``--path raycast`` (given for
    another path, they are an error rather than silently ignored)."""
    from ..raycast.options import options_from_args

    opts = _model_options(args.model_option or [])
    ray = options_from_args(args)
    if args.path == "raycast":
        return {**opts, **ray}
    defaults = {"max_passes": None, "time_limit": None, "opacity_threshold": None,
                "perspective": None, "table_format": "rgba8", "reentry": True,
                "early_depth_test": True}
    given = [k for k, v in ray.items() if v != defaults[k]]
    if given:
        names = ", ".join("--" + {"reentry": "no-reentry", "early_depth_test": "no-early-depth"}
                          .get(k, k.replace("_", "-")) for k in given)
        raise _ArgError(f"{names} only apply to --path raycast")
    return opts


def _model_options(items) -> dict:
    """``--model-option KEY=VALUE`` items as a dict; VALUE parsed as JSON (numbers, lists,
    true/false), otherwise kept as a string. The model checks the keys and values."""
    opts = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise _ArgError(f"--model-option wants KEY=VALUE (e.g. ambient=0.5), got {item!r}")
        try:
            opts[key] = json.loads(value)
        except ValueError:
            opts[key] = value.strip()
    return opts


def _floats(text: str, what: str, n=None):
    try:
        vals = [float(v) for v in text.split(",") if v.strip() != ""]
    except ValueError:
        vals = None
    if not vals or (n is not None and len(vals) != n) or not all(np.isfinite(vals)):
        want = f"{n} comma-separated numbers" if n else "comma-separated numbers"
        raise _ArgError(f"{what} wants {want}, got {text!r}")
    return vals


class _ArgError(Exception):
    pass


def render_command(args, out=None, err=None) -> int:
    """Run ``celproj render``; returns the exit status (2 for bad arguments, meshes, cameras or
    output files: every failure is one ``celproj render: error: ...`` line on ``err``).

    Warnings (mesh repairs, zero-volume cells, iso-values outside the scalar range) are printed
    as ``celproj render: warning: ...`` lines; the render goes on.
    """
    import warnings

    from ..errors import RenderError

    out = out or sys.stdout
    err = err or sys.stderr
    shown = set()

    def warn_line(message, *rest, **kw):
        text = " ".join(str(message).split())
        if text not in shown:
            shown.add(text)
            print(f"celproj render: warning: {text}", file=err)

    try:
        with warnings.catch_warnings():
            # every repair or doubt about the input, each once; other categories keep
            # their filters (a deprecation inside a library is not the user's business)
            warnings.simplefilter("always", UserWarning)
            warnings.showwarning = warn_line
            res = _render_and_save(args, warn_line)
    except (_ArgError, RenderError, OSError) as exc:
        print(f"celproj render: error: {_one_line(exc)}", file=err)
        return 2
    except Exception as exc:     # a bug, not bad input: say so, keep the one-line contract
        import os
        if os.environ.get("CELPROJ_TRACEBACK"):
            raise
        print(f"celproj render: error: internal error ({type(exc).__name__}: {_one_line(exc)}); "
              f"set CELPROJ_TRACEBACK=1 for the traceback", file=err)
        return 2
    if args.json:
        print(json.dumps(res.stats, indent=None, default=_jsonable), file=out)
    else:
        print(_summary(args.output, res.stats), file=out)
    return 0


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _render_and_save(args, warn):
    """Check the arguments and the output file, load the mesh, render, write the image."""
    from gpuemu.imageio import check_writable

    from ..errors import RenderError
    from ..projection.camera import ViewCamera, load_camera
    from ..projection.renderer import Renderer

    view = _floats(args.view if args.view is not None else "30,20", "--view", 2)
    iso = _floats(args.iso, "--iso") if args.iso else None
    lights = []
    for text in args.light or []:
        v = _floats(text, "--light")
        if len(v) not in (3, 6) or not any(v[:3]):
            raise _ArgError(f"--light wants X,Y,Z (non-zero) or X,Y,Z,R,G,B, got {text!r}")
        d = np.asarray(v[:3], np.float64)
        lights.append((d / np.linalg.norm(d), np.asarray(v[3:] or (1.0, 1.0, 1.0))))
    from ..output import check_output, parse_colour
    try:
        check_output(args.output, args.transparent)
    except RenderError as exc:
        raise _ArgError(f"-o: {exc}") from None
    background = parse_colour(args.background) if args.background is not None else None
    if background is not None and args.transparent:
        raise _ArgError("--background and --transparent exclude each other")
    # Before the render, not after it: a missing, non-folder or unwritable destination.
    try:
        check_writable(args.output)
    except OSError as exc:
        raise _ArgError(f"-o: {exc}") from None
    camera = None
    if args.camera:
        try:
            camera = load_camera(args.camera)
        except (OSError, ValueError) as exc:
            raise _ArgError(f"--camera {args.camera}: {_one_line(exc)}") from None
    vtk_given = _vtk_camera_options(args)
    if vtk_given and args.view is not None:
        raise _ArgError(f"--view is celproj's orbit camera; it does not combine with "
                        f"{', '.join(vtk_given)} (VTK's camera): use --azimuth and "
                        f"--elevation instead")
    options = _render_options(args)
    if args.bricks is not None or args.scheduler not in (None, "none"):
        if args.legend:
            raise _ArgError("--legend is not available with --bricks / --scheduler")
        return _render_sort_last(args, view, iso, lights, camera, options, vtk_given,
                                 background)
    r = Renderer(args.mesh, args.scalar, args.q)
    if vtk_given or isinstance(camera, ViewCamera):
        camera = _vtk_camera(args, camera, r.mesh)
    if iso:
        lo, hi = r.mesh.scalar_range
        outside = [v for v in iso if not lo <= v <= hi]
        if outside:
            warn(f"--iso {', '.join(f'{v:g}' for v in outside)} outside the range "
                 f"[{lo:g}, {hi:g}] of the scalar {r.mesh.scalar_name!r}: nothing is drawn "
                 f"for {'it' if len(outside) == 1 else 'them'}")
    res = r.render(size=args.size or None, path=args.path, model=args.model, tf=args.tf,
                   iso=iso, lights=lights, view=view, zoom=args.zoom, camera=camera,
                   table_size=args.table_size,
                   progress=False if args.no_progress else None,
                   edge_fix=args.edge_fix, force=tuple(args.force or ()),
                   recentre=args.recentre, model_options=options, engine=args.engine,
                   scalar_range=_floats(args.range, "--range", 2) if args.range else None,
                   unit_distance=args.unit_distance)
    res.stats["settings"]["output"] = args.output
    if background is not None:
        res.stats["settings"]["background"] = list(background)
    if args.transparent:
        res.stats["settings"]["transparent"] = True
    res.save(args.output, background=background, transparent=args.transparent)
    if args.legend:
        _legend(args, r, res)
    return res


#: The VTK camera options and their defaults (given = not the default).
_VTK_OPTIONS = {"position": None, "focal_point": None, "view_up": None, "view_angle": None,
                "parallel_scale": None, "projection": None, "azimuth": 0.0, "elevation": 0.0,
                "roll": 0.0, "dolly": 1.0}


def _vtk_camera_options(args) -> list:
    """The ``--position``-style options given on the command line, as option names."""
    return ["--" + k.replace("_", "-") for k, d in _VTK_OPTIONS.items()
            if getattr(args, k, d) != d]


def _vtk_camera(args, camera, mesh):
    """The Camera of the VTK options (:meth:`ViewCamera.build`) on ``mesh``, starting from a
    camera file's VTK parameters if one was given."""
    from ..projection.camera import Camera, ViewCamera, parse_size
    from ..errors import RenderError

    base = None
    if isinstance(camera, ViewCamera):
        base = camera
    elif isinstance(camera, Camera):
        if camera.view is None:
            raise _ArgError(f"--camera {args.camera} gives matrices only; "
                            f"{', '.join(_vtk_camera_options(args))} need VTK's parameters "
                            f"(a camera with 'view', or position, focal_point, ...)")
        base = camera.view
    if args.size:
        w, h = parse_size(args.size)
    elif isinstance(camera, Camera):
        w, h = camera.viewport[2], camera.viewport[3]
    else:
        w, h = 256, 256
    vec = {k: _floats(getattr(args, k), "--" + k.replace("_", "-"), 3)
           for k in ("position", "focal_point", "view_up") if getattr(args, k) is not None}
    try:
        view = ViewCamera.build(
            mesh.bounds, w / float(h), base=base, **vec, view_angle=args.view_angle,
            parallel_scale=args.parallel_scale, projection=args.projection,
            azimuth=args.azimuth, elevation=args.elevation, roll=args.roll,
            dolly=args.dolly, zoom=args.zoom)
    except ValueError as exc:
        raise RenderError(f"camera: {exc}") from None
    return view.to_camera(w, h)


def _legend(args, renderer, res) -> None:
    """``--legend FILE``: the transfer function the render used, as a colour legend."""
    from ..optics.transfer import default_tf, load_tf
    from ..output import write_legend

    tf = load_tf(args.tf, renderer.mesh,
                 scalar_range=_floats(args.range, "--range", 2) if args.range else None,
                 unit_distance=args.unit_distance)
    if tf is None:
        tf = default_tf(renderer.mesh)
    try:
        write_legend(tf, args.legend, label=renderer.mesh.scalar_name,
                     unit_distance=args.unit_distance)
    except (ValueError, OSError) as exc:
        raise _ArgError(f"--legend {args.legend}: {_one_line(exc)}") from None
    res.stats["settings"]["legend"] = args.legend

def _render_sort_last(args, view, iso, lights, camera, options, vtk_given=(),
                      background=None):
    """``--bricks K`` (and ``--scheduler``): the k-d bricks rendered (on the cluster) and
    composited (celproj.distributed.sortlast, docs/distributed.md)."""
    from ..distributed.scheduler import open_client, parse_scheduler
    from ..distributed.sortlast import SortLastScene
    from ..mesh.load import load_mesh

    if args.path not in ("geforce3", "radeon8500", "float"):
        raise _ArgError(f"--bricks: sort-last rendering composites the emulated paths "
                        f"(geforce3, radeon8500, float), not {args.path!r}")
    bricks = args.bricks if args.bricks is not None else 1
    spec = parse_scheduler(args.scheduler)
    mesh = load_mesh(args.mesh, args.scalar, args.q)
    from ..projection.camera import ViewCamera

    if vtk_given or isinstance(camera, ViewCamera):
        camera = _vtk_camera(args, camera, mesh)
    extra = {}
    if args.range:
        extra["scalar_range"] = _floats(args.range, "--range", 2)
    if args.unit_distance is not None:
        extra["unit_distance"] = args.unit_distance
    with open_client(spec) as cl:
        scene = SortLastScene(mesh, bricks, client=cl)
        res = scene.render(size=args.size or None, path=args.path, model=args.model,
                           tf=args.tf, iso=iso, lights=lights, view=view, zoom=args.zoom,
                           camera=camera, table_size=args.table_size, edge_fix=args.edge_fix,
                           force=tuple(args.force or ()), recentre=args.recentre,
                           model_options=options, engine=args.engine, **extra)
    res.stats["settings"]["output"] = args.output
    res.stats["settings"]["scheduler"] = str(spec)
    if background is not None:
        res.stats["settings"]["background"] = list(background)
    if args.transparent:
        res.stats["settings"]["transparent"] = True
    res.save(args.output, background=background, transparent=args.transparent)
    return res


def _summary(output: str, stats: dict) -> str:
    """The one-line report of a render; the counts each path has (the reference ray caster
    has pixels, not faces and fragments)."""
    s, c, t = stats["settings"], stats["counts"], stats["times"]
    names = (("cells", "cells"), ("front_faces", "front faces"), ("fragments", "fragments"),
             ("pixels", "pixels"))
    counts = ", ".join(f"{c[k]} {label}" for k, label in names if k in c)
    if "sort_last" in stats:
        sl = stats["sort_last"]
        counts += (f", {sl['bricks']} bricks ({sl['cells_cut']} cells clipped, composited "
                   f"'{sl['operator']}')")
    return (f"celproj: wrote {output} ({s['size']}, {s['path']}, {s['model']}): {counts} "
            f"in {t['total']:.2f} s")


def _jsonable(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def _gpuemu_version() -> str:
    import gpuemu
    return gpuemu.__version__


def build_parser() -> argparse.ArgumentParser:
    _load_hooks()
    p = argparse.ArgumentParser(prog="celproj", description="View-independent cell projection "
                                "of tetrahedral meshes on the emulated 2002 pipeline. "
                                "Without a command: render the default scene.")
    from .. import __version__
    p.add_argument("--version", action="version",
                   version=f"celproj {__version__} (gpuemu {_gpuemu_version()})")
    sub = p.add_subparsers(dest="command")
    r = sub.add_parser("render", help="render a mesh (the default command)")
    _add_render_arguments(r)
    d = sub.add_parser("vertex-demo",
                       help="run the cell-projection vertex program on a tetrahedron")
    d.add_argument("--view", default="30,20", help="AZIMUTH,ELEVATION in degrees")
    for name, (add, _run) in _SUBCOMMANDS.items():
        add(sub)
    return p


def _view(text: str):
    try:
        return parse_view(text)
    except ValueError as exc:
        raise SystemExit(f"celproj: error: {exc}") from None


#: A value that starts like a negative number: "-30,20", "-.5", "-1e3".
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d)")


def _attach_negative_values(parser: argparse.ArgumentParser, argv: list) -> list:
    """``--view -30,20`` as ``--view=-30,20``.

    argparse takes a token that starts with ``-`` for an option unless it is a plain negative
    number (``-30``), so ``-30,20`` (a list of numbers) after an option that wants a value is
    rejected with "expected one argument". Joining the two for every long option that takes
    one value (in any subcommand) lets such values through; anything else is left alone.
    """
    takes_value = set()
    todo = [parser]
    while todo:
        p = todo.pop()
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                todo.extend(a.choices.values())
            elif isinstance(a, (argparse._StoreAction, argparse._AppendAction)) \
                    and a.nargs is None:
                takes_value.update(o for o in a.option_strings if o.startswith("--"))
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok == "--":
            out.extend(argv[i:])
            break
        if tok in takes_value and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    argv = _attach_negative_values(parser, argv)
    commands = {"render", "vertex-demo", *_SUBCOMMANDS}
    # No command (or only render options): the default job is `render`.
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help", "--version")):
        argv = ["render"] + argv
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:       # argparse prints its message; bad arguments are status 2
        return int(exc.code or 0)
    if args.command == "render":
        return render_command(args)
    if args.command == "vertex-demo":
        az, el = _view(getattr(args, "view", "30,20"))
        return vertex_demo(azimuth=az, elevation=el)
    if args.command in _SUBCOMMANDS:
        return int(_SUBCOMMANDS[args.command][1](args) or 0)
    parser.error(f"unknown command {args.command!r}")
    return 2
