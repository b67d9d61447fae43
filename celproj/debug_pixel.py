"""``celproj debug-pixel``: the history of one pixel of a cell-projection render.

It renders exactly as ``celproj render`` does (:class:`celproj.render.Renderer`), with a
context that also keeps, for every draw, the fragments that reached the pixel, what the
fragment stage made of them, and the framebuffer before the draw. For each fragment it prints
its cell and face, its interpolated texture coordinates and colours, every texture-shader
stage and combiner (or ATI instruction pair) result -- recorded by the same interpreter
functions the render used (:mod:`gpuemu.debugger`), and checked bit for bit against the
colour the render shaded -- and the framebuffer value before and after blending, replayed
with the render's own per-fragment operations (:func:`gpuemu.pipeline.fragment_ops.
apply_fragment_ops`) and checked against the rendered pixel.

``--fragment N --debug`` hands fragment N to the instruction debugger; ``--vertex K`` (with
``--fragment N``) hands vertex K (0..2) of its triangle, with the attributes and program
parameters the draw used.

Coordinates are GL window coordinates: x from the left, y from the BOTTOM row (0); the image
files have row 0 at the top, so image row = height - 1 - y.
"""
from __future__ import annotations

import argparse
import copy
import json
import sys
from dataclasses import dataclass, field

import numpy as np

__all__ = ["PixelHistory", "FragmentRecord", "pixel_history", "debug_pixel_command", "add_parser"]


@dataclass
class FragmentRecord:
    """One fragment that reached the pixel.

    Attributes
    ----------
    index : int
        Order of arrival at the pixel (0 first).
    draw, primitive : int
        DrawElements call (batch) and primitive (triangle) within it.
    cell, face : int
        Mesh cell and its face (the face opposite vertex ``face``).
    elements : tuple of 3 int
        Vertex indices of the triangle (rows of the vertex arrays).
    depth : float
        Window depth.
    attrs : dict str -> float32 (4,)
        Interpolated attributes (``TEX0``.., ``COL0``, ...).
    rgba : float32 (4,)
        The colour the render's fragment stage produced.
    kept : bool
        False if the fragment stage discarded it.
    before, after : float32 (4,)
        The pixel before and after this fragment's per-fragment operations.
    trace : gpuemu.debugger.Trace or None
        The instruction trace of the fragment stage (None for the float path, which has no
        program).
    """

    index: int
    draw: int
    primitive: int
    cell: int
    face: int
    elements: tuple
    depth: float
    attrs: dict
    rgba: np.ndarray
    kept: bool
    before: np.ndarray
    after: np.ndarray
    trace: object = None
    session: object = None
    vertex_session: object = None


@dataclass
class PixelHistory:
    x: int
    y: int
    width: int
    height: int
    settings: dict
    initial: np.ndarray
    final: np.ndarray
    rendered: np.ndarray
    fragments: list = field(default_factory=list)
    blend: str = ""
    problems: list = field(default_factory=list)
    camera: object = None


class _Recorder:
    """Wraps the render's fragment stage and keeps what each draw shaded."""

    def __init__(self, inner, log):
        self._inner = inner
        self._log = log

    def __getattr__(self, name):
        return getattr(self._inner, name)

    def shade(self, frags, bound):
        rgba, keep = self._inner.shade(frags, bound)
        self._log.append((frags, bound, np.asarray(rgba, np.float32),
                          None if keep is None else np.asarray(keep, bool)))
        return rgba, keep


def _capturing_context(base, box):
    class CapturingContext(base):
        """A :class:`gpuemu.Context` that records what ``debug-pixel`` needs (nothing else
        changes: the draws run unchanged)."""

        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            self._dp_shaded = []
            self._dp_arrays = {}
            self._dp_draws = []
            box.append(self)

        def VertexAttribPointerNV(self, index, size, type, stride, pointer):
            self._dp_arrays[int(index)] = np.asarray(pointer)
            return super().VertexAttribPointerNV(index, size, type, stride, pointer)

        def set_fragment_shader(self, obj, *, when=None):
            if obj is not None:
                obj = _Recorder(obj, self._dp_shaded)
            return super().set_fragment_shader(obj, when=when)

        def DrawElements(self, mode, count, type, indices):
            fb_before = copy.deepcopy(self.framebuffer)
            params = self.params.copy()
            n_before = len(self._dp_shaded)
            super().DrawElements(mode, count, type, indices)
            shaded = self._dp_shaded[n_before:]
            self._dp_draws.append({"indices": np.asarray(indices).reshape(-1)[:count].copy(),
                                   "fb_before": fb_before, "params": params,
                                   "shaded": shaded[-1] if shaded else None,
                                   "fb_after_pixel": None})
            self._dp_shaded[n_before:] = []
    return CapturingContext


def _to_float(v, fmt):
    v = np.asarray(v)
    if v.dtype == np.uint8:
        return v.astype(np.float32) / np.float32(255.0)
    return v.astype(np.float32)


def _fragment_program(shader, attrs: dict, lod: dict, bound):
    """A :class:`gpuemu.debugger.Session` for one fragment of the render's fragment stage."""
    from gpuemu import gl
    from gpuemu.debugger.session import Session
    from gpuemu.debugger.sources import LoadedProgram, SourceFile

    inner = getattr(shader, "_inner", shader)
    objs = {}
    if hasattr(inner, "ts") and hasattr(inner, "rc"):
        objs = {"ts": inner.ts, "rc": inner.rc}
        kind = "ts+rc"
    elif hasattr(inner, "program") and type(inner.program).__name__ == "AtiFragmentShader":
        objs = {"afs": inner.program}
        kind = "afs"
    else:
        return None
    files, line_map = [], {}
    for key, obj in objs.items():
        prog = obj.program
        files.append(SourceFile(prog.source, prog.text.splitlines()))
        line_map[key] = (lambda fi: (lambda line: (fi, line)))(len(files) - 1)
    loaded = LoadedProgram(kind, objs, files, line_map)
    tc = {int(k[3:]): v[None].astype(np.float64) for k, v in attrs.items() if k.startswith("TEX")}
    cols = {int(k[3:]): v[None].astype(np.float64) for k, v in attrs.items()
            if k in ("COL0", "COL1")}
    fin = {"texcoords": tc, "colors": cols, "fog": None,
           "lods": {int(u): np.asarray([v], np.float64) for u, v in lod.items()}, "n": 1}
    textures = {}
    units = set()
    if "ts" in objs:
        from gpuemu.ts import ir as tsir
        for u, st in enumerate(objs["ts"].program.stages):
            if st.operation in tsir.FETCH_TARGET:
                name = tsir.FETCH_TARGET[st.operation]
                target = getattr(gl, name, None) or getattr(gl, name + "_NV")
                textures[u] = bound.get_target(u, target)
    if "afs" in objs:
        units = objs["afs"].texture_units
        for u in units:
            for target in (gl.TEXTURE_3D, gl.TEXTURE_2D, gl.TEXTURE_1D):
                t = bound.get_target(u, target)
                if t is not None:
                    textures[u] = t
                    break
    fprm = {"constants": None, "env": None, "local": None} if kind == "afs" else {}
    return Session(loaded, 1, fin=fin, fprm=fprm, textures=textures,
                   precision=getattr(inner, "precision", "float"))


def _vertex_session(ctx, draw, elements, label=None):
    from gpuemu.debugger.session import Session
    from gpuemu.debugger.sources import LoadedProgram, SourceFile

    p = ctx.programs.get(ctx.bound_program)
    if p is None:
        return None
    prog = p[1]
    name = label or (prog.source if prog.source and prog.source != "<string>" else
                     "vertex program")
    loaded = LoadedProgram("vp", {"vp": prog}, [SourceFile(name, prog.text.splitlines())],
                           {"vp": lambda line: (0, line)})
    rows = np.asarray(elements, np.int64)
    vin = {i: np.asarray(a, np.float64).reshape(a.shape[0], -1)[rows]
           for i, a in ctx._dp_arrays.items() if i in prog.used_attribs}
    return Session(loaded, len(rows), vin=vin, params=draw["params"].astype(np.float64))


def pixel_history(x: int, y: int, mesh=None, *, trace: bool = True, **render_kw) -> PixelHistory:
    """Render with ``render_kw`` (as :meth:`celproj.render.Renderer.render`) and return the
    history of window pixel (x, y).

    Raises
    ------
    celproj.render.RenderError
        Bad render arguments, or a pixel outside the image.
    """
    import gpuemu
    from gpuemu.pipeline.fragment_ops import apply_fragment_ops

    from .render import RenderError, Renderer

    renderer = mesh if isinstance(mesh, Renderer) else Renderer(mesh, render_kw.pop("scalar", None),
                                                                render_kw.pop("q_path", None))
    box = []
    original = gpuemu.Context
    gpuemu.Context = _capturing_context(original, box)
    try:
        res = renderer.render(**render_kw)
    finally:
        gpuemu.Context = original
    ctx = box[-1]
    h, w = res.pixels.shape[:2]
    if not (0 <= x < w and 0 <= y < h):
        raise RenderError(f"pixel ({x}, {y}) is outside the {w}x{h} image (x 0..{w - 1}, "
                          f"y 0..{h - 1} from the bottom)")
    fmt = ctx.framebuffer.format if hasattr(ctx.framebuffer, "format") else ""
    hist = PixelHistory(x, y, w, h, res.stats["settings"], None, None,
                        res.pixels[y, x].astype(np.float32))
    hist.blend = res.stats["settings"].get("blend", "")
    hist.camera = res.camera
    k = 0
    for di, draw in enumerate(ctx._dp_draws):
        color = draw["fb_before"].color
        if hist.initial is None:
            hist.initial = _to_float(color[y, x], fmt)
        if draw["shaded"] is None:
            continue
        frags, bound, rgba, keep = draw["shaded"]
        sel = np.flatnonzero((frags.x == x) & (frags.y == y))
        if sel.size == 0:
            continue
        fb = copy.deepcopy(draw["fb_before"])
        idx = draw["indices"]
        for i in sel:
            before = _to_float(fb.color[y, x], fmt)
            one = frags.subset(np.array([i]))
            apply_fragment_ops(fb, one, rgba[i:i + 1], ctx.ops,
                               keep=None if keep is None else keep[i:i + 1],
                               backend=ctx.engine)
            after = _to_float(fb.color[y, x], fmt)
            p = int(frags.prim[i])
            elems = tuple(int(e) for e in idx[3 * p:3 * p + 3])
            cell, face = elems[0] // 12, (elems[0] % 12) // 3
            attrs = {kk: np.asarray(v[i], np.float32) for kk, v in frags.attrs.items()}
            lod = {u: float(v[i]) for u, v in frags.lod.items()}
            rec = FragmentRecord(k, di, p, cell, face, elems, float(frags.z[i]), attrs,
                                 rgba[i].copy(), True if keep is None else bool(keep[i]),
                                 before, after)
            rec.vertex_session = (ctx, draw, elems,
                                  res.stats["settings"].get("vertex_program"))
            if trace:
                sess = _fragment_program(ctx.active_fragment_shader(), attrs, lod, bound)
                rec.session = sess
                if sess is not None:
                    rec.trace = sess.trace(0)
                    got = _final_color(rec.trace)
                    if got is not None and not np.array_equal(
                            got.view(np.uint32), rec.rgba.astype(np.float32).view(np.uint32)):
                        hist.problems.append(
                            f"fragment {k}: the debugger's colour {got.tolist()} differs from "
                            f"the render's {rec.rgba.tolist()}")
            hist.fragments.append(rec)
            k += 1
    if hist.initial is None:
        hist.initial = _to_float(ctx.framebuffer.color[y, x], fmt)
    hist.final = hist.fragments[-1].after if hist.fragments else hist.initial
    if not np.array_equal(hist.final, hist.rendered):
        hist.problems.append(f"the replayed pixel {hist.final.tolist()} differs from the rendered "
                             f"{hist.rendered.tolist()}")
    return hist


def _final_color(trace):
    for key in ("out", "r0"):
        if key in trace.outputs:
            return np.asarray(trace.outputs[key], np.float32)
    return None


def vertex_session_of(rec: FragmentRecord, k: int):
    """The debugger session of vertex ``k`` (0..2) of the fragment's triangle."""
    ctx, draw, elems, label = rec.vertex_session
    return _vertex_session(ctx, draw, elems, label)


# ------------------------------------------------------------------ text

def format_history(h: PixelHistory) -> str:
    from gpuemu.debugger import fmt_value

    s = h.settings
    out = [f"pixel ({h.x}, {h.y}) of {h.width}x{h.height} (image row {h.height - 1 - h.y} "
           f"from the top); path {s.get('path')}, model {s.get('model')}, blend {h.blend}",
           f"framebuffer before the first draw: {fmt_value(h.initial)}",
           f"{len(h.fragments)} fragment{'s' if len(h.fragments) != 1 else ''} reached it"]
    for r in h.fragments:
        out.append(f"fragment {r.index}: draw {r.draw}, primitive {r.primitive}: cell {r.cell}, "
                   f"face {r.face}, vertices {r.elements[0]}, {r.elements[1]}, {r.elements[2]}; "
                   f"depth {fmt_value(np.float32(r.depth))}")
        for name in sorted(r.attrs):
            out.append(f"    {name} = {fmt_value(r.attrs[name])}")
        if r.trace is not None:
            for st in r.trace.steps:
                parts = []
                for label, v in st.details:
                    if label in ("coords", "texel", "dot"):
                        parts.append(f"{label} {fmt_value(v)}")
                for c in st.changes:
                    parts.append(f"{c.name} = {fmt_value(c.after)}")
                ev = "".join(f"  !! {e}" for e in st.events)
                out.append(f"    {st.text}: " + ("; ".join(parts) if parts else "no change") + ev)
        out.append(f"    shaded colour = {fmt_value(r.rgba)}" + ("" if r.kept else
                                                                 "  (discarded by the fragment stage)"))
        out.append(f"    framebuffer: {fmt_value(r.before)} -> {fmt_value(r.after)}")
    out.append(f"final pixel = {fmt_value(h.final)} (rendered {fmt_value(h.rendered)})")
    for p in h.problems:
        out.append(f"!! {p}")
    return "\n".join(out) + "\n"


def history_json(h: PixelHistory) -> dict:
    from gpuemu.debugger import fmt_scalar

    def v(a):
        return [fmt_scalar(x) for x in np.asarray(a, np.float32).reshape(-1)]
    return {"pixel": [h.x, h.y], "size": [h.width, h.height], "settings_path": h.settings.get("path"),
            "model": h.settings.get("model"), "blend": h.blend, "initial": v(h.initial),
            "final": v(h.final), "rendered": v(h.rendered), "problems": h.problems,
            "fragments": [{
                "index": r.index, "draw": r.draw, "primitive": r.primitive, "cell": r.cell,
                "face": r.face, "vertices": list(r.elements), "depth": fmt_scalar(r.depth),
                "attrs": {k: v(a) for k, a in r.attrs.items()}, "rgba": v(r.rgba),
                "kept": r.kept, "before": v(r.before), "after": v(r.after),
                "trace": r.trace.to_json() if r.trace is not None else None}
                for r in h.fragments]}


# ------------------------------------------------------------------ command line

def add_parser(sub):
    from .paths import PATHS

    d = sub.add_parser("debug-pixel", help="the history of one pixel of a render "
                       "(and the instruction debugger for one of its fragments or vertices)",
                       description="Render as 'celproj render' does and print every fragment "
                       "that reached window pixel X Y (y from the bottom row).")
    d.add_argument("where", nargs="+", metavar="[MESH] X Y",
                   help="optional mesh file, then the pixel's window coordinates")
    d.add_argument("--size", default="256x256", metavar="WxH")
    d.add_argument("--path", default="geforce3", choices=PATHS)
    d.add_argument("--model", default="ea")
    d.add_argument("--iso", default=None, metavar="VALUES")
    d.add_argument("--tf", default=None, metavar="PRESET_OR_JSON")
    d.add_argument("--scalar", default=None, metavar="NAME")
    d.add_argument("--q", default=None, metavar="QFILE")
    d.add_argument("--view", default="30,20", metavar="AZIMUTH,ELEVATION")
    d.add_argument("--zoom", default=1.0, type=float, metavar="F")
    d.add_argument("--camera", default=None, metavar="FILE.json")
    d.add_argument("--table-size", default=64, type=int, metavar="N")
    d.add_argument("--engine", default="numba", choices=("numba", "numpy"),
                   help="render engine (numpy avoids compiling kernels for a small image)")
    d.add_argument("--json", action="store_true", help="print the history as one JSON object")
    d.add_argument("--fragment", type=int, default=None, metavar="N",
                   help="with --debug or --vertex: which fragment of the history")
    d.add_argument("--debug", action="store_true",
                   help="hand fragment N to the instruction debugger")
    d.add_argument("--vertex", type=int, default=None, metavar="K",
                   help="hand vertex K (0..2) of fragment N's triangle to the debugger")
    d.add_argument("--batch", action="store_true",
                   help="the debugger reads commands from standard input (plain text)")
    return d


def _parse_where(words):
    if len(words) not in (2, 3):
        raise ValueError(f"expected [MESH] X Y, got {' '.join(words)!r}")
    mesh = words[0] if len(words) == 3 else None
    try:
        x, y = int(words[-2]), int(words[-1])
    except ValueError:
        raise ValueError(f"X and Y must be integers, got {words[-2]!r} {words[-1]!r}") from None
    return mesh, x, y


def debug_pixel_command(args, out=None, err=None, stdin=None) -> int:
    """Run ``celproj debug-pixel``; returns the exit status (2 for bad arguments)."""
    from .camera import Camera
    from .cli import parse_view
    from .render import RenderError

    out = out or sys.stdout
    err = err or sys.stderr
    try:
        mesh, x, y = _parse_where(args.where)
        view = parse_view(args.view)
        iso = [float(v) for v in args.iso.split(",")] if args.iso else None
        camera = Camera.load(args.camera) if args.camera else None
        if (args.debug or args.vertex is not None) and args.fragment is None:
            raise ValueError("--debug and --vertex need --fragment N (see the history for N)")
        if args.vertex is not None and not 0 <= args.vertex <= 2:
            raise ValueError(f"--vertex wants 0, 1 or 2 (a triangle's vertices), got {args.vertex}")
        kw = dict(size=args.size, path=args.path, model=args.model, tf=args.tf, iso=iso,
                  view=view, zoom=args.zoom, camera=camera, table_size=args.table_size,
                  engine=args.engine, progress=False)
        if args.scalar:
            kw["scalar"] = args.scalar
        if args.q:
            kw["q_path"] = args.q
        h = pixel_history(x, y, mesh, **kw)
    except (ValueError, RenderError, OSError) as exc:
        print(f"celproj debug-pixel: error: {exc}", file=err)
        return 2
    if args.fragment is None:
        if args.json:
            print(json.dumps(history_json(h)), file=out)
        else:
            out.write(format_history(h))
        return 1 if h.problems else 0
    if not 0 <= args.fragment < len(h.fragments):
        print(f"celproj debug-pixel: error: --fragment {args.fragment}: the pixel has "
              f"{len(h.fragments)} fragment(s) (0..{len(h.fragments) - 1})", file=err)
        return 2
    rec = h.fragments[args.fragment]
    from gpuemu.debugger import Monitor

    if args.vertex is not None:
        sess = vertex_session_of(rec, args.vertex)
        trace = sess.trace(args.vertex)
        title = (f"celproj debug-pixel: vertex {args.vertex} (row {rec.elements[args.vertex]}) of "
                 f"fragment {rec.index}'s triangle (cell {rec.cell}, face {rec.face})")
    else:
        sess = rec.session
        if sess is None:
            print(f"celproj debug-pixel: error: the {h.settings.get('path')} path's fragment stage "
                  f"is not a program (nothing to step through); its inputs and colour are in the "
                  f"history", file=err)
            return 2
        trace = rec.trace
        title = (f"celproj debug-pixel: fragment {rec.index} at ({x}, {y}) (cell {rec.cell}, "
                 f"face {rec.face})")
    mon = Monitor(trace, sess.trace, title, stdin=stdin or sys.stdin, stdout=out,
                  batch=args.batch)
    mon.files = sess.loaded.files
    mon.banner()
    mon.cmdloop()
    return 1 if args.batch and mon.errors else 0


def _register():
    from .cli import register_subcommand

    register_subcommand("debug-pixel", add_parser, debug_pixel_command)


_register()
