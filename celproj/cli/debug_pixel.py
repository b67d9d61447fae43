"""``celproj debug-pixel``: the history of one pixel of a cell-projection render.

It renders exactly as ``celproj render`` does (:class:`celproj.projection.renderer.Renderer`), with a draw
observer (:class:`PixelRecorder`, see :mod:`gpuemu.pipeline.observers`) attached to the
render's context; observing changes nothing in the draws. For each fragment that reached the
pixel it prints its cell and face, window depth, interpolated texture coordinates and
colours, every texture-shader stage and combiner (or ATI instruction pair) result -- recorded
by the same interpreter functions the render used (:mod:`gpuemu.debugger`), and checked bit for
bit against the colour the render shaded -- and what the per-fragment operations did: the test
it failed, if any, and the framebuffer value before and after, from the observer's replay of
the render's own :func:`~gpuemu.pipeline.fragment_ops.apply_fragment_ops`, checked against the
rendered pixel.

``--fragment N --debug`` hands fragment N to the instruction debugger; ``--vertex K`` (with
``--fragment N``) hands vertex K (0..2) of its triangle, with the attributes and program
parameters the draw used.

Coordinates are GL window coordinates: x from the left, y from the BOTTOM row (0); the image
files have row 0 at the top, so image row = height - 1 - y.
"""
from __future__ import annotations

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
        Window depth (interpolated even where the render has no depth buffer).
    attrs : dict str -> float32 (4,)
        Interpolated attributes (``TEX0``.., ``COL0``, ...).
    rgba : float32 (4,) or None
        The colour the render's fragment stage produced (None: never shaded, the early depth
        test rejected it).
    kept : bool
        False if the fragment stage discarded it.
    before, after : float32 (4,)
        The pixel before and after this fragment's per-fragment operations.
    outcome : str
        ``"passed"`` or which test removed the fragment
        (:data:`gpuemu.pipeline.observers.OUTCOME_NAMES`).
    depth_buffer : (float, float) or None
        The depth buffer at the pixel before and after (None without a depth buffer).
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
    rgba: np.ndarray | None
    kept: bool
    before: np.ndarray
    after: np.ndarray
    outcome: str = "passed"
    depth_buffer: tuple | None = None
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


class PixelRecorder:
    """A draw observer (:mod:`gpuemu.pipeline.observers`) that keeps, for every draw, what
    happened to the fragments at one window pixel."""

    def __init__(self, x: int, y: int):
        self.x, self.y = int(x), int(y)
        self.pixels = ((self.x, self.y),)
        self.initial = None          # the pixel (as stored) before the first draw
        self.color_format = None
        self.depth_max = None
        self.draws = []              # one dict per draw that has fragments at the pixel
        self._cur = None

    def draw_begin(self, rec):
        from gpuemu import gl

        ctx = rec.context
        fb = ctx.framebuffer
        if self.color_format is None:
            inside = 0 <= self.x < fb.width and 0 <= self.y < fb.height
            self.initial = fb.color[self.y, self.x].copy() if inside else None
            self.color_format = fb.format
            self.depth_max = fb.depth_max if fb.depth is not None else None
        prog = ctx.programs.get(ctx.bound_program) if ctx.IsEnabled(gl.VERTEX_PROGRAM_NV) \
            else None
        self._cur = {"draw": rec.draw, "begin": rec, "params": ctx.params.copy(),
                     "program": None if prog is None else prog[1]}

    def rasterized(self, rec):
        f = rec.fragments
        sel = np.flatnonzero((f.x == self.x) & (f.y == self.y))
        cur, self._cur = self._cur, None
        if sel.size == 0:
            return                   # nothing here: keep no reference to the draw's data
        cur["sel"] = sel
        cur["frags"] = f.subset(sel)
        cur["window_z"] = rec.window_z[sel]
        self.draws.append(cur)
        self._cur = cur

    def shaded(self, rec):
        cur = self._cur
        if cur is None:
            return
        at = np.flatnonzero(np.isin(rec.index, cur["sel"]))
        pos = np.searchsorted(cur["sel"], rec.index[at])
        cur["rgba"] = {int(p): rec.rgba[i].copy() for p, i in zip(pos, at)}
        cur["keep"] = {int(p): bool(rec.keep[i]) for p, i in zip(pos, at)}
        cur["shader"], cur["textures"] = rec.shader, rec.textures

    def fragment_ops(self, rec):
        cur = self._cur
        if cur is None:
            return
        cur["ops"] = rec
        cur["ops_at"] = np.searchsorted(rec.index, cur["sel"])
        self._cur = None


def _to_float(v, fmt):
    v = np.asarray(v)
    if v.dtype == np.uint8:
        return v.astype(np.float32) / np.float32(255.0)
    return v.astype(np.float32)


def _fragment_program(shader, attrs: dict, lod: dict, bound):
    """A :class:`gpuemu.debugger.Session` for one fragment of the render's fragment stage."""
    from gpuemu import gl
    from gpuemu.debugger.session import Session
    from gpuemu.debugger.sources import load_configuration

    inner = shader
    # a configuration built by the fragment extensions' GL calls is shown as its text form
    loaded = load_configuration(inner)
    if loaded is None:
        return None
    kind, objs = loaded.kind, loaded.objects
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
    fprm = {}
    if kind == "afs":
        # program.env / program.local parameters of a TEXT_FRAGMENT_SHADER_ATI program
        fprm = {"constants": None, **{k: None if getattr(inner, k, None) is None else
                                      {i: np.asarray(v, np.float64)
                                       for i, v in enumerate(getattr(inner, k))}
                                      for k in ("env", "local")}}
    return Session(loaded, 1, fin=fin, fprm=fprm, textures=textures,
                   precision=getattr(inner, "precision", "float"),
                   cnd0=getattr(inner, "cnd0", "ge"))


def _vertex_session(draw, positions, label=None):
    from gpuemu.debugger.session import Session
    from gpuemu.debugger.sources import LoadedProgram, SourceFile

    prog = draw["program"]
    if prog is None:
        return None
    name = label or (prog.source if prog.source and prog.source != "<string>" else
                     "vertex program")
    loaded = LoadedProgram("vp", {"vp": prog}, [SourceFile(name, prog.text.splitlines())],
                           {"vp": lambda line: (0, line)})
    vin = {i: np.asarray(a, np.float64)
           for i, a in draw["begin"].vertex_inputs(positions).items() if i in prog.used_attribs}
    return Session(loaded, len(positions), vin=vin, params=draw["params"].astype(np.float64))


def pixel_history(x: int, y: int, mesh=None, *, trace: bool = True, **render_kw) -> PixelHistory:
    """Render with ``render_kw`` (as :meth:`celproj.projection.renderer.Renderer.render`) and return the
    history of window pixel (x, y).

    Raises
    ------
    celproj.errors.RenderError
        Bad render arguments, or a pixel outside the image.
    """
    from gpuemu.pipeline.observers import PASSED, outcome_name

    from ..errors import RenderError
    from ..projection.renderer import Renderer

    renderer = mesh if isinstance(mesh, Renderer) else Renderer(mesh, render_kw.pop("scalar", None),
                                                                render_kw.pop("q_path", None))
    rec = PixelRecorder(x, y)
    res = renderer.render(draw_observers=(rec,), **render_kw)
    h, w = res.pixels.shape[:2]
    if not (0 <= x < w and 0 <= y < h):
        raise RenderError(f"pixel ({x}, {y}) is outside the {w}x{h} image (x 0..{w - 1}, "
                          f"y 0..{h - 1} from the bottom)")
    fmt = rec.color_format
    hist = PixelHistory(x, y, w, h, res.stats["settings"], None, None,
                        res.pixels[y, x].astype(np.float32))
    hist.blend = res.stats["settings"].get("blend", "")
    hist.camera = res.camera
    label = res.stats["settings"].get("vertex_program")
    if rec.initial is not None:
        hist.initial = _to_float(rec.initial, fmt)
    k = 0
    for draw in rec.draws:
        ops, at = draw["ops"], draw["ops_at"]
        begin = draw["begin"]
        frags = draw["frags"]
        # the outcome record's fragments are the selected ones, in the same order
        for j in range(len(frags)):
            p = int(frags.prim[j])
            positions = begin.primitive_vertices(p)
            elems = tuple(int(e) for e in begin.elements[positions])
            cell, face = elems[0] // 12, (elems[0] % 12) // 3
            attrs = {kk: np.asarray(v[j], np.float32) for kk, v in frags.attrs.items()}
            lod = {u: float(v[j]) for u, v in frags.lod.items()}
            rgba = draw.get("rgba", {}).get(j)
            i = at[j]
            code = int(ops.outcome[i])
            depth_buffer = None
            if ops.depth_before is not None:
                dm = float(rec.depth_max)
                depth_buffer = (float(ops.depth_before[i]) / dm, float(ops.depth_after[i]) / dm)
            r = FragmentRecord(k, draw["draw"], p, cell, face, elems,
                               float(draw["window_z"][j]), attrs, rgba,
                               draw.get("keep", {}).get(j, True),
                               _to_float(ops.color_before[i], fmt),
                               _to_float(ops.color_after[i], fmt),
                               outcome_name(code) if code != PASSED else "passed", depth_buffer)
            r.vertex_session = (draw, positions, label)
            if trace and rgba is not None:
                sess = _fragment_program(draw["shader"], attrs, lod, draw["textures"])
                r.session = sess
                if sess is not None:
                    r.trace = sess.trace(0)
                    got = _final_color(r.trace)
                    if got is not None and not np.array_equal(
                            got.view(np.uint32), r.rgba.astype(np.float32).view(np.uint32)):
                        hist.problems.append(
                            f"fragment {k}: the debugger's colour {got.tolist()} differs from "
                            f"the render's {r.rgba.tolist()}")
            hist.fragments.append(r)
            k += 1
    if hist.initial is None:
        hist.initial = res.pixels[y, x].astype(np.float32)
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
    """The debugger session of the vertices of the fragment's triangle (trace lane ``k``,
    0..2, for vertex k)."""
    draw, positions, label = rec.vertex_session
    return _vertex_session(draw, positions, label)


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
        if r.rgba is not None:
            out.append(f"    shaded colour = {fmt_value(r.rgba)}" + (
                "" if r.kept else "  (discarded by the fragment stage)"))
        if r.outcome == "passed":
            out.append(f"    framebuffer: {fmt_value(r.before)} -> {fmt_value(r.after)}")
        else:
            out.append(f"    {r.outcome}: the framebuffer keeps {fmt_value(r.before)}")
        if r.depth_buffer is not None:
            out.append(f"    depth buffer: {fmt_value(np.float32(r.depth_buffer[0]))} -> "
                       f"{fmt_value(np.float32(r.depth_buffer[1]))}")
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
                "attrs": {k: v(a) for k, a in r.attrs.items()},
                "rgba": None if r.rgba is None else v(r.rgba),
                "kept": r.kept, "outcome": r.outcome, "before": v(r.before), "after": v(r.after),
                "depth_buffer": None if r.depth_buffer is None else
                [fmt_scalar(np.float32(d)) for d in r.depth_buffer],
                "trace": r.trace.to_json() if r.trace is not None else None}
                for r in h.fragments]}


# ------------------------------------------------------------------ command line

def add_parser(sub):
    from ..projection.paths import PATHS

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
    from ..projection.camera import Camera
    from .common import parse_view
    from ..errors import RenderError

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
        if rec.rgba is None:
            print(f"celproj debug-pixel: error: fragment {rec.index} was never shaded "
                  f"({rec.outcome})", file=err)
            return 2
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
    from .common import register_subcommand

    register_subcommand("debug-pixel", add_parser, debug_pixel_command)


_register()
