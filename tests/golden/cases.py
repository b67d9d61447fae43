"""The golden-image cases: what each standard is and how to make it again.

Each case has a name, a file type (``png`` for 8-bit framebuffers and 8-bit results, ``exr``
for float results), thresholds and settings; :func:`produce` makes the image from the
settings alone. The settings are stored next to the standard (``standards/NAME.json``), and
the test requires the recorded settings to equal these, so a standard always says how it
was made.

Renders: every path x optical model of ``celproj.render`` on a small shipped scene
(``celproj.mesh.generators.box(3)``, 135 cells, radial field), 64x64, and the single
tetrahedron (``celproj.mesh.generators.single_tetrahedron()``) with emission-absorption on every
path. Listings: the slides'
literal vertex-program listings run over a 64x64 sweep of their inputs, the ATI minimum
listing, and the GeForce3 texture shader + combiners over a sweep of texture coordinates.
Context scenes (``ctx_*``): GL command sequences through ``gpuemu.Context`` (points, lines,
PolygonMode LINE and edge flags, polygon offset, stencil, XOR logic op, lighting, sphere-map
TexGen), each drawn with the NumPy and the Numba engine against one standard. And box(3)
moved 1e6 from the origin (``render_far_geforce3_ea``, re-centring).
"""
from __future__ import annotations

import pathlib

import numpy as np

from .compare import Thresholds

ROOT = pathlib.Path(__file__).parents[2]
PROG = ROOT / "programs" / "weiler2002"
HERE = pathlib.Path(__file__).parent

# 8-bit results: the engines are deterministic (bit-identical float32 before quantization),
# so any pixel one level off fails; hardfail names a large change at once in the message.
EIGHT_BIT = Thresholds(fail=0.5 / 255, warn=0.5 / 255, failpercent=0.0, warnpercent=0.0,
                       hardfail=4.5 / 255)
# float32 results: bit-identical by design; allow a relative-size wobble of 1e-6 (last-bit
# differences) in at most 0.1% of the pixels, hard limit 1e-4.
FLOAT = Thresholds(fail=1e-5, warn=1e-6, failpercent=0.1, warnpercent=0.0, hardfail=1e-4)
# Listing outputs include the invalid value 1000: absolute thresholds scaled to it.
FLOAT_WIDE = Thresholds(fail=1e-3, warn=1e-4, failpercent=0.1, warnpercent=0.0, hardfail=1e-2)

PATHS = ("geforce3", "radeon8500", "float")
MODELS = ("ea", "emission", "absorption", "mip")
SIZE = 64


# The keys are the scenes' labels in the standards' recorded settings (the generators' module
# path when the standards were made): a label is data, compared with the standard's, so it
# changes only when a standard is re-recorded.
MESHES = {"celproj.generators.box(3)": lambda g: g.box(3),
          "celproj.generators.single_tetrahedron()": lambda g: g.single_tetrahedron()}


def _render_case(path, model, mesh="celproj.generators.box(3)", prefix="render",
                 edge_fix="on"):
    # edge_fix is recorded, not left to the default: "on" is the renderer's default, "off"
    # the slides' programs as printed (the render_tet_* cases).
    return {
        "name": f"{prefix}_{path}_{model}",
        "ext": "exr" if path == "float" else "png",
        "thresholds": (FLOAT if path == "float" else EIGHT_BIT).to_json(),
        "settings": {"kind": "render", "mesh": mesh, "path": path,
                     "model": model, "size": [SIZE, SIZE], "view": [30.0, 20.0], "zoom": 1.0,
                     "table_size": 16, "min_texture_size": 32, "engine": "numba",
                     "edge_fix": edge_fix,
                     "image": "framebuffer RGBA, top row first (RenderResult.image)"},
    }


CASES = [_render_case(p, m) for p in PATHS for m in MODELS] + [
    _render_case(p, "ea", "celproj.generators.single_tetrahedron()", "render_tet", "off")
    for p in PATHS] + [
    {"name": "listing_ray_parameter", "ext": "exr", "thresholds": FLOAT_WIDE.to_json(),
     "settings": {"kind": "vp", "programs": [
         "programs/weiler2002/listing_reconstruct_normal.vpfrag",
         "programs/weiler2002/listing_compute_ray_parameter.vpfrag",
         "programs/weiler2002/listing_overwrite_negatives.vpfrag",
         "programs/weiler2002/listing_routing.vpfrag"],
         "sweep": "x: n_x in [-0.9, 0.9], y: n_y in [-0.9, 0.9] (top row n_y = 0.9); "
                  "v[OPOS] = (0.2, 0.3, 0.1, a = 0.05), v[TEX0].z = idx = column mod 3",
         "params": {"c[8]": [1000, 0.5, 0, 0], "c[11]": [-1, -1, 1, 0],
                    "c[12]": [0.3, 0.2, 0.9327379053, 0], "c[18]": [1, 0, 0, 0],
                    "c[19]": [0, 1, 0, 0], "c[20]": [0, 0, 1, 0]},
         "output": "o[TEX0]", "engine": "numba", "size": [SIZE, SIZE]}},
    {"name": "listing_isosurface_lighting", "ext": "exr", "thresholds": FLOAT.to_json(),
     "settings": {"kind": "vp", "programs": [
         "tests/golden/programs/set_gradient.vpfrag",
         "programs/weiler2002/listing_isosurface_lighting.vpfrag"],
         "sweep": "normalized gradient v[NRML] over the sphere: x: azimuth 0..2pi, "
                  "y: polar angle 0..pi (top row 0)",
         "params": {"c[30]": [0.1, 0.1, 0.2, 0], "c[32]": [0.6, 0.0, 0.8, 0],
                    "c[33]": [0.9, 0.8, 0.3, 0]},
         "output": "o[COL0]", "engine": "numba", "size": [SIZE, SIZE]}},
    {"name": "listing_isosurface_lighting_corrected", "ext": "exr",
     "thresholds": FLOAT.to_json(),
     "settings": {"kind": "vp", "programs": [
         "tests/golden/programs/set_gradient.vpfrag",
         "programs/weiler2002/listing_isosurface_lighting_corrected.vpfrag"],
         "sweep": "normalized gradient v[NRML] over the sphere: x: azimuth 0..2pi, "
                  "y: polar angle 0..pi (top row 0)",
         "params": {"c[30]": [0.1, 0.1, 0.2, 0], "c[32]": [0.6, 0.0, 0.8, 0],
                    "c[33]": [0.9, 0.8, 0.3, 0], "c[34]": [0.0, -0.8, 0.6, 0],
                    "c[35]": [0.2, 0.3, 0.7, 0]},
         "output": "o[COL0]", "engine": "numba", "size": [SIZE, SIZE]}},
    {"name": "radeon_minimum_slide", "ext": "exr", "thresholds": FLOAT.to_json(),
     "settings": {"kind": "afs", "programs": ["programs/weiler2002/radeon_minimum.afs"],
                  "sweep": "t0 = (r, s, t, 1): x: r in [0, 1], y: s in [0, 1] (top row 1), "
                           "t = 0.5", "precision": "float", "cnd0": "gt",
                  "output": "r0", "engine": "numba", "size": [SIZE, SIZE]}},
    {"name": "radeon_minimum_hardware", "ext": "exr", "thresholds": FLOAT.to_json(),
     "settings": {"kind": "afs", "programs": ["programs/weiler2002/radeon_minimum.afs"],
                  "sweep": "t0 = (r, s, t, 1): x: r in [0, 1], y: s in [0, 1] (top row 1), "
                           "t = 0.5", "precision": "hardware", "cnd0": "ge",
                  "output": "r0", "engine": "numba", "size": [SIZE, SIZE]}},
    {"name": "geforce3_fragment_stage", "ext": "png", "thresholds": EIGHT_BIT.to_json(),
     "settings": {"kind": "ts+rc", "programs": ["programs/weiler2002/cellproj_geforce3.ts",
                                                "programs/weiler2002/cellproj_geforce3.rc"],
                  "sweep": "tex0 = (x, y, 0.6, 1) over [0, 1]^2 (top row y = 1), tex1 = "
                           "(0.3, 0, 0.2, 1), tex2 = (0, 0, 0.7, 1), tex3 = (0.9, 0, 0, 1)",
                  "textures": {"0": "min:16", "3": "tests/gpuemu/debugger/data/table.npz"},
                  "precision": "hardware", "output": "out", "engine": "numba",
                  "size": [SIZE, SIZE]}},
]

def _grid(n):
    """(u, v) in [0, 1]^2 at pixel centres, row 0 the TOP row (v = 1 there)."""
    c = (np.arange(n) + 0.5) / n
    u, v = np.meshgrid(c, c[::-1])
    return u, v


def _render(s):
    import celproj
    from celproj.mesh import generators

    mesh = MESHES[s["mesh"]](generators)
    extra = {}
    if "offset" in s:          # the mesh moved far from the origin (float64 points)
        from celproj.mesh.tetmesh import TetMesh

        mesh = TetMesh(mesh.points + s["offset"], mesh.cells, mesh.scalars,
                       dict(mesh.point_data), mesh.scalar_name, mesh.name)
    if "recentre" in s:
        extra["recentre"] = s["recentre"]
    r = celproj.render(mesh, size=tuple(s["size"]), path=s["path"], model=s["model"],
                       view=tuple(s["view"]), zoom=s["zoom"], table_size=s["table_size"],
                       min_texture_size=s["min_texture_size"], engine=s["engine"],
                       edge_fix=s["edge_fix"], progress=False, **extra)
    return np.ascontiguousarray(r.image, np.float32)


def _vp_inputs(s):
    n = s["size"][0]
    u, v = _grid(n)
    if "ray_parameter" in s["programs"][-1] or "routing" in s["programs"][-1]:
        nx, ny = -0.9 + 1.8 * u, -0.9 + 1.8 * v
        cols = np.tile(np.arange(n), (n, 1))
        opos = np.tile([0.2, 0.3, 0.1, 0.05], (n * n, 1))
        tex0 = np.stack([nx.ravel(), ny.ravel(), (cols % 3).ravel(), np.ones(n * n)], axis=1)
        return {"OPOS": opos, "TEX0": tex0}
    az, pol = 2 * np.pi * u, np.pi * (1 - v)
    g = np.stack([np.sin(pol) * np.cos(az), np.sin(pol) * np.sin(az), np.cos(pol),
                  np.zeros_like(az)], axis=-1).reshape(-1, 4)
    return {"NRML": g}


def produce(case) -> np.ndarray:
    """The case's image, float32 (H, W, C), row 0 at the top."""
    from gpuemu.debugger import open_session

    s = case["settings"]
    if s["kind"] == "render":
        return _render(s)
    if s["kind"] == "context":
        return _context_image(s, s["engines"][0])
    n = s["size"][0]
    progs = [str(ROOT / p) for p in s["programs"]]
    if s["kind"] == "vp":
        sess = open_session(progs, _vp_inputs(s), dict(s["params"]))
        out = sess.run(engine=s["engine"])[s["output"][2:-1]]
        return np.ascontiguousarray(out.reshape(n, n, 4), np.float32)
    u, v = _grid(n)
    ones = np.ones(n * n)
    if s["kind"] == "afs":
        tc = np.stack([u.ravel(), v.ravel(), 0.5 * ones, ones], axis=1)
        sess = open_session(progs, {"tex0": tc}, None, precision=s["precision"], cnd0=s["cnd0"])
    else:
        tc0 = np.stack([u.ravel(), v.ravel(), 0.6 * ones, ones], axis=1)
        rows = {"tex0": tc0, "tex1": np.tile([0.3, 0, 0.2, 1], (n * n, 1)),
                "tex2": np.tile([0, 0, 0.7, 1], (n * n, 1)),
                "tex3": np.tile([0.9, 0, 0, 1], (n * n, 1))}
        tex = [f"{k}={ROOT / v if not v.startswith('min') else v}"
               for k, v in s["textures"].items()]
        sess = open_session(progs, rows, None, tex, precision=s["precision"])
    out = sess.run(engine=s["engine"])[s["output"]]
    return np.ascontiguousarray(np.asarray(out, np.float32).reshape(n, n, 4))


# ----------------------------------------------------------------------------------------------
# gpuemu.Context scenes: points and lines, polygon modes and offset, stencil, logic op,
# fixed-function lighting and TexGen. The settings hold the whole GL command sequence
# (``commands``: [name, *args], a string argument that names a ``gpuemu.gl`` enum is that
# enum); two pseudo-commands make arrays that would be unreadable as literals:
#   ["sphere", {"stacks", "slices", "radius"}] draws a UV sphere with DrawElements(TRIANGLES)
#     (vertex + normal arrays, float32, built by _sphere below);
#   ["texture_checker", {"size", "cell", "a", "b"}] binds a new TEXTURE_2D of size^2 RGBA
#     float texels, colour a / b in alternating cell x cell squares, NEAREST, REPEAT.
# Each scene is drawn with every engine in ``engines``; all are compared with one standard
# (the engines are bit-identical by design). The image is ReadPixels(RGBA, FLOAT) of the
# rgba8 framebuffer, top row first, so every value is k/255 and PNG is exact.

CTX_ENGINES = ["numba", "numpy"]
ORTHO = [["MatrixMode", "PROJECTION"], ["Ortho", 0, SIZE, 0, SIZE, -1, 1],
         ["MatrixMode", "MODELVIEW"]]
OPAQUE_BLACK = [["ClearColor", 0, 0, 0, 1], ["Clear", "COLOR_BUFFER_BIT"]]


def _ctx_case(name, commands, *, depth=False, stencil=False, what=""):
    return {"name": name, "ext": "png", "thresholds": EIGHT_BIT.to_json(),
            "settings": {"kind": "context", "what": what,
                         "context": {"size": [SIZE, SIZE], "color": "rgba8", "depth": depth,
                                     "stencil": stencil},
                         "engines": CTX_ENGINES, "commands": commands,
                         "image": "ReadPixels(0, 0, 64, 64, RGBA, FLOAT), top row first"}}


def _v(*pts):
    return [["Vertex2f", x, y] for x, y in pts]


_LINES = ORTHO + OPAQUE_BLACK + [
    # LINES, colour interpolated red -> blue / green -> white, slopes 0, 1/3, 1, 3, vertical
    ["Begin", "LINES"],
    ["Color4f", 1, 0, 0, 1], ["Vertex2f", 2.5, 60.5], ["Color4f", 0, 0, 1, 1],
    ["Vertex2f", 30.5, 60.5],
    ["Color4f", 1, 0, 0, 1], ["Vertex2f", 2.25, 57.75], ["Color4f", 0, 0, 1, 1],
    ["Vertex2f", 29.75, 48.5],
    ["Color4f", 0, 1, 0, 1], ["Vertex2f", 2.5, 46.5], ["Color4f", 1, 1, 1, 1],
    ["Vertex2f", 14.5, 34.5],
    ["Color4f", 0, 1, 0, 1], ["Vertex2f", 17.0, 46.0], ["Color4f", 1, 1, 1, 1],
    ["Vertex2f", 21.0, 34.0],
    ["Color4f", 1, 1, 0, 1], ["Vertex2f", 26.5, 46.5], ["Color4f", 0, 1, 1, 1],
    ["Vertex2f", 26.5, 34.5],
    ["End"],
    # LINE_STRIP zigzag, a colour per vertex
    ["Begin", "LINE_STRIP"],
    ["Color4f", 1, 0, 0, 1], *_v((34.5, 60.5)), ["Color4f", 1, 1, 0, 1], *_v((40.5, 50.5)),
    ["Color4f", 0, 1, 0, 1], *_v((46.5, 60.5)), ["Color4f", 0, 1, 1, 1], *_v((52.5, 50.5)),
    ["Color4f", 0, 0, 1, 1], *_v((60.5, 60.5)),
    ["End"],
    # LINE_LOOP pentagon (the closing segment from the last vertex to the first)
    ["Begin", "LINE_LOOP"],
    ["Color4f", 1, 0.5, 0, 1], *_v((47.0, 46.5)), ["Color4f", 1, 0, 1, 1], *_v((57.2, 39.1)),
    ["Color4f", 0, 1, 1, 1], *_v((53.3, 27.1)), ["Color4f", 1, 1, 1, 1], *_v((40.7, 27.1)),
    ["Color4f", 0.5, 1, 0, 1], *_v((36.8, 39.1)),
    ["End"],
    # wide line: width 4.4 rounds to 4 (x-major: columns of 4 fragments), then width 3 y-major
    ["LineWidth", 4.4],
    ["Begin", "LINES"], ["Color4f", 1, 0.5, 0.5, 1], *_v((3.5, 27.5)),
    ["Color4f", 0.5, 0.5, 1, 1], *_v((30.5, 19.5)), ["End"],
    ["LineWidth", 3.0],
    ["Begin", "LINES"], ["Color4f", 1, 1, 1, 1], *_v((33.5, 4.5)),
    ["Color4f", 1, 0, 0, 1], *_v((38.5, 24.5)), ["End"],
    ["LineWidth", 1.0],
    # stippled line strip (factor 2, pattern 0x0F3F: the counter runs on through the strip)
    ["Enable", "LINE_STIPPLE"], ["LineStipple", 2, 0x0F3F],
    ["Color4f", 1, 1, 0, 1],
    ["Begin", "LINE_STRIP"], *_v((2.5, 15.5), (30.5, 15.5), (30.5, 5.5)), ["End"],
    ["Disable", "LINE_STIPPLE"],
    # clipped by the viewport edges: every segment leaves the window (clip volume) somewhere
    ["Begin", "LINES"],
    ["Color4f", 0, 1, 0, 1], ["Vertex2f", -20.0, 9.0], ["Color4f", 1, 0, 1, 1],
    ["Vertex2f", 20.0, -3.0],
    ["Color4f", 0, 1, 1, 1], ["Vertex2f", 44.0, -10.0], ["Color4f", 1, 1, 0, 1],
    ["Vertex2f", 80.0, 14.0],
    ["Color4f", 1, 1, 1, 1], ["Vertex2f", 58.5, -5.0], ["Color4f", 0, 0, 1, 1],
    ["Vertex2f", 62.5, 80.0],
    ["Color4f", 1, 0, 0, 1], ["Vertex2f", 70.0, 70.0], ["Color4f", 0, 1, 0, 1],
    ["Vertex2f", 40.0, 20.0],
    ["End"],
]

_POINTS = ORTHO + OPAQUE_BLACK + [
    *[cmd for k in range(1, 6) for cmd in (
        ["PointSize", float(k)], ["Begin", "POINTS"],
        # column k: the same size at four sub-pixel positions (odd sizes centre on the
        # pixel centre of floor(x), even sizes on the pixel corner nearest x)
        ["Color4f", 1, 0.2 * k, 0, 1], ["Vertex2f", 11.0 * k - 2.0, 56.0],
        ["Color4f", 0, 1, 0.2 * k, 1], ["Vertex2f", 11.0 * k - 2.0 + 0.25, 46.25],
        ["Color4f", 0.2 * k, 0, 1, 1], ["Vertex2f", 11.0 * k - 2.0 + 0.5, 36.5],
        ["Color4f", 1, 1, 0.2 * k, 1], ["Vertex2f", 11.0 * k - 2.0 + 0.75, 26.75],
        ["End"])],
    # point size 0.4 rounds to 1, 2.5 to 3 (halves up), 5.6 to 6
    ["PointSize", 0.4], ["Begin", "POINTS"], ["Color4f", 1, 1, 1, 1], *_v((8.3, 14.6)),
    ["End"],
    ["PointSize", 2.5], ["Begin", "POINTS"], *_v((20.3, 14.6)), ["End"],
    ["PointSize", 5.6], ["Begin", "POINTS"], *_v((32.3, 14.6)), ["End"],
    # a wide point whose vertex is inside is drawn whole (cut by the window only); one whose
    # vertex is outside is discarded
    ["PointSize", 5.0], ["Begin", "POINTS"], ["Color4f", 0, 1, 1, 1], *_v((63.5, 14.5)),
    *_v((65.5, 30.5)), ["End"],
    ["Viewport", 44, 2, 12, 12], ["Color4f", 1, 0, 1, 1],
    ["Begin", "POINTS"], *_v((1.0, 1.0)), ["End"],
]


def _hexagon(cx, cy, r, flags):
    """TRIANGLES fan of a hexagon around (cx, cy) as Begin/End commands; ``flags`` False
    turns the spokes (edges shared by two triangles) into non-boundary edges."""
    import math

    rim = [(round(cx + r * math.cos(math.pi / 3 * k + 0.2), 3),
            round(cy + r * math.sin(math.pi / 3 * k + 0.2), 3)) for k in range(7)]
    cols = [[1, 0, 0, 1], [1, 1, 0, 1], [0, 1, 0, 1], [0, 1, 1, 1], [0, 0, 1, 1], [1, 0, 1, 1],
            [1, 0, 0, 1]]
    out = [["Begin", "TRIANGLES"]]
    for k in range(6):
        # triangle (centre, rim k, rim k+1): edges centre->k (spoke), k->k+1 (rim),
        # k+1->centre (spoke); an edge flag belongs to the edge its vertex starts
        out += [["EdgeFlag", flags], ["Color4f", 1, 1, 1, 1], ["Vertex2f", cx, cy],
                ["EdgeFlag", True], ["Color4f", *cols[k]], ["Vertex2f", *rim[k]],
                ["EdgeFlag", flags], ["Color4f", *cols[k + 1]], ["Vertex2f", *rim[k + 1]]]
    return out + [["End"], ["EdgeFlag", True]]


_WIREFRAME = ORTHO + OPAQUE_BLACK + [
    ["PolygonMode", "FRONT_AND_BACK", "LINE"],
    *_hexagon(16.0, 46.0, 14.0, True),        # every edge drawn
    *_hexagon(47.0, 46.0, 14.0, False),       # spokes flagged off: the outline only
    # a QUAD_STRIP (every edge of a strip is a boundary edge, the quads' diagonals are not)
    ["Begin", "QUAD_STRIP"], ["Color4f", 1, 1, 1, 1],
    *_v((20.5, 2.5), (20.5, 15.5), (30.5, 3.5), (30.5, 14.5), (44.5, 2.5), (44.5, 15.5),
        (58.5, 4.5), (58.5, 13.5)), ["End"],
    # a triangle cut by the left window edge: its clip edge lies on x = 0, where it touches
    # only the corners of column 0's diamonds, so the diamond-exit rule draws nothing there
    ["Begin", "TRIANGLES"], ["Color4f", 0, 1, 0, 1], *_v((-8.0, 4.0)),
    ["Color4f", 1, 1, 0, 1], *_v((14.0, 12.0)), ["Color4f", 0, 1, 1, 1], *_v((-6.0, 28.0)),
    ["End"],
    # a triangle cut by the far plane (Ortho: z_clip = -z_eye; the apex at z_eye = 1.6 is
    # beyond z_clip = -1): the clip edge, at y = 25.5 through pixel centres, is drawn
    ["Begin", "TRIANGLES"], ["Color4f", 1, 0.5, 0, 1], ["Vertex3f", 20.0, 18.0, 0.0],
    ["Color4f", 1, 0, 0.5, 1], ["Vertex3f", 60.0, 18.0, 0.0],
    ["Color4f", 1, 1, 1, 1], ["Vertex3f", 40.0, 30.0, 1.6], ["End"],
]


def _grid_quads(x0, x1, n, color):
    """QUADS of an n x n grid over [x0, x1] x [-1, 1] in the z = 0 plane."""
    xs = [x0 + (x1 - x0) * i / n for i in range(n + 1)]
    ys = [-1 + 2 * j / n for j in range(n + 1)]
    out = [["Begin", "QUADS"], ["Color4f", *color]]
    for i in range(n):
        for j in range(n):
            out += [["Vertex3f", xs[i], ys[j], 0.0], ["Vertex3f", xs[i + 1], ys[j], 0.0],
                    ["Vertex3f", xs[i + 1], ys[j + 1], 0.0],
                    ["Vertex3f", xs[i], ys[j + 1], 0.0]]
    return out + [["End"]]


def _fill_and_lines(x0, x1, offset):
    fill = _grid_quads(x0, x1, 4, [0.35, 0.35, 0.45, 1])
    lines = [["PolygonMode", "FRONT_AND_BACK", "LINE"],
             *_grid_quads(x0, x1, 4, [1, 0.9, 0.2, 1]),
             ["PolygonMode", "FRONT_AND_BACK", "FILL"]]
    if offset:
        fill = [["Enable", "POLYGON_OFFSET_FILL"], ["PolygonOffset", 1.0, 1.0], *fill,
                ["Disable", "POLYGON_OFFSET_FILL"]]
    return fill + lines


_POLYGON_OFFSET = [
    ["ClearColor", 0, 0, 0, 1], ["Clear", "COLOR_BUFFER_BIT"], ["Clear", "DEPTH_BUFFER_BIT"],
    ["Enable", "DEPTH_TEST"], ["DepthFunc", "LESS"],
    ["MatrixMode", "PROJECTION"], ["Frustum", -0.5, 0.5, -0.5, 0.5, 1.0, 10.0],
    ["MatrixMode", "MODELVIEW"], ["Translatef", 0.0, 0.0, -3.0],
    ["Rotatef", -55.0, 1.0, 0.0, 0.0], ["Rotatef", 20.0, 0.0, 0.0, 1.0],
    # left: the lines at the fill's own depth lose the LESS test wherever the triangle's
    # interpolated z rounds at or below the line's; right: the fill pushed back by
    # PolygonOffset(1, 1), the lines win everywhere
    *_fill_and_lines(-1.3, -0.05, False),
    *_fill_and_lines(0.05, 1.3, True),
]


def _quad(x0, y0, x1, y1):
    return [["Begin", "QUADS"], *_v((x0, y0), (x1, y0), (x1, y1), (x0, y1)), ["End"]]


_STENCIL = ORTHO + OPAQUE_BLACK + [
    ["ClearStencil", 0], ["Clear", "STENCIL_BUFFER_BIT"], ["Enable", "STENCIL_TEST"],
    # left half: a six-pointed star written into the stencil (REPLACE 1), colour masked off
    ["ColorMask", False, False, False, False],
    ["StencilFunc", "ALWAYS", 1, 0xFF], ["StencilOp", "KEEP", "KEEP", "REPLACE"],
    ["Begin", "TRIANGLES"], *_v((3.0, 16.0), (29.0, 16.0), (16.0, 48.5)),
    *_v((3.0, 40.0), (16.0, 7.5), (29.0, 40.0)), ["End"],
    # ... then a colour-gradient quad drawn only where the stencil is 1
    ["ColorMask", True, True, True, True],
    ["StencilFunc", "EQUAL", 1, 0xFF], ["StencilOp", "KEEP", "KEEP", "KEEP"],
    ["Begin", "QUADS"], ["Color4f", 1, 0, 0, 1], *_v((0.0, 0.0)), ["Color4f", 1, 1, 0, 1],
    *_v((32.0, 0.0)), ["Color4f", 0, 1, 1, 1], *_v((32.0, 64.0)), ["Color4f", 0, 0, 1, 1],
    *_v((0.0, 64.0)), ["End"],
    # right half: three overlapping quads counted with INCR (colour masked off) ...
    ["ColorMask", False, False, False, False],
    ["StencilFunc", "ALWAYS", 0, 0xFF], ["StencilOp", "KEEP", "KEEP", "INCR"],
    *_quad(35.0, 6.0, 53.0, 40.0), *_quad(44.0, 18.0, 61.0, 50.0), *_quad(38.0, 30.0, 57.0, 60.0),
    # ... and the counts made visible: one full-height quad per count with EQUAL k
    ["ColorMask", True, True, True, True], ["StencilOp", "KEEP", "KEEP", "KEEP"],
    ["StencilFunc", "EQUAL", 1, 0xFF], ["Color4f", 0.25, 0.25, 0.8, 1],
    *_quad(32.0, 0.0, 64.0, 64.0),
    ["StencilFunc", "EQUAL", 2, 0xFF], ["Color4f", 0.2, 0.8, 0.2, 1],
    *_quad(32.0, 0.0, 64.0, 64.0),
    ["StencilFunc", "EQUAL", 3, 0xFF], ["Color4f", 1, 1, 1, 1],
    *_quad(32.0, 0.0, 64.0, 64.0),
    ["Disable", "STENCIL_TEST"],
]

_LOGIC_XOR = ORTHO + [
    ["ClearColor", 0.2, 0.4, 0.6, 1], ["Clear", "COLOR_BUFFER_BIT"],
    ["Enable", "COLOR_LOGIC_OP"], ["LogicOp", "XOR"],
    ["ColorMask", True, True, True, False],      # alpha stays 1 (the mask applies to the op)
    ["Color4f", 1, 0.5, 0, 1], *_quad(4.0, 4.0, 40.0, 40.0),
    ["Color4f", 0, 1, 0.25, 1], *_quad(24.0, 20.0, 60.0, 56.0),
    # a smooth-shaded quad: XOR of interpolated values shows their bit patterns
    ["Begin", "QUADS"], ["Color4f", 0, 0, 0, 1], *_v((12.0, 28.0)), ["Color4f", 1, 0, 0, 1],
    *_v((52.0, 28.0)), ["Color4f", 1, 1, 1, 1], *_v((52.0, 62.0)), ["Color4f", 0, 0, 1, 1],
    *_v((12.0, 62.0)), ["End"],
    ["Disable", "COLOR_LOGIC_OP"],
]

_PERSPECTIVE = [["MatrixMode", "PROJECTION"], ["Frustum", -0.5, 0.5, -0.5, 0.5, 1.0, 10.0],
                ["MatrixMode", "MODELVIEW"]]
_SPHERE = {"stacks": 16, "slices": 24, "radius": 1.4}

_LIT_SPHERE = _PERSPECTIVE + [
    ["ClearColor", 0.1, 0.1, 0.15, 1], ["Clear", "COLOR_BUFFER_BIT"],
    ["Clear", "DEPTH_BUFFER_BIT"], ["Enable", "DEPTH_TEST"],
    ["Enable", "LIGHTING"],
    # lights given under the identity modelview: positions are eye coordinates
    ["Enable", "LIGHT0"], ["Lightfv", "LIGHT0", "POSITION", [-1.0, 1.0, 1.0, 0.0]],
    ["Lightfv", "LIGHT0", "DIFFUSE", [0.8, 0.75, 0.6, 1.0]],
    ["Lightfv", "LIGHT0", "SPECULAR", [1.0, 1.0, 1.0, 1.0]],
    ["Enable", "LIGHT1"], ["Lightfv", "LIGHT1", "POSITION", [1.3, -0.8, -1.6, 1.0]],
    ["Lightfv", "LIGHT1", "AMBIENT", [0.0, 0.0, 0.05, 1.0]],
    ["Lightfv", "LIGHT1", "DIFFUSE", [0.2, 0.5, 1.0, 1.0]],
    ["Lightfv", "LIGHT1", "SPECULAR", [0.6, 0.8, 1.0, 1.0]],
    ["Lightf", "LIGHT1", "CONSTANT_ATTENUATION", 0.5],
    ["Lightf", "LIGHT1", "LINEAR_ATTENUATION", 0.3],
    ["Lightf", "LIGHT1", "QUADRATIC_ATTENUATION", 0.4],
    ["Materialfv", "FRONT", "AMBIENT_AND_DIFFUSE", [0.8, 0.5, 0.3, 1.0]],
    ["Materialfv", "FRONT", "SPECULAR", [0.9, 0.9, 0.9, 1.0]],
    ["Materialf", "FRONT", "SHININESS", 24.0],
    ["Translatef", 0.0, 0.0, -3.5],
    ["sphere", _SPHERE],
]

_SPHERE_MAP = _PERSPECTIVE + [
    ["ClearColor", 0.1, 0.1, 0.15, 1], ["Clear", "COLOR_BUFFER_BIT"],
    ["Clear", "DEPTH_BUFFER_BIT"], ["Enable", "DEPTH_TEST"],
    ["texture_checker", {"size": 16, "cell": 2, "a": [1.0, 0.8, 0.2, 1.0],
                         "b": [0.1, 0.2, 0.6, 1.0]}],
    ["Enable", "TEXTURE_2D"],
    ["TexGeni", "S", "TEXTURE_GEN_MODE", "SPHERE_MAP"],
    ["TexGeni", "T", "TEXTURE_GEN_MODE", "SPHERE_MAP"],
    ["Enable", "TEXTURE_GEN_S"], ["Enable", "TEXTURE_GEN_T"],
    ["Color4f", 1, 1, 1, 1],                      # MODULATE by white: the texel
    ["Translatef", 0.3, 0.0, -3.5], ["Rotatef", 30.0, 1.0, 1.0, 0.0],
    ["sphere", _SPHERE],
]

CASES += [
    _ctx_case("ctx_lines", _LINES, what="LINES (colour interpolated), LINE_STRIP, LINE_LOOP, "
              "wide lines (4.4 -> 4, 3), a stippled strip, lines clipped at the window edges"),
    _ctx_case("ctx_points", _POINTS, what="points of sizes 1-5 at four sub-pixel positions, "
              "sizes 0.4, 2.5, 5.6 (rounding), wide points at and outside the window and a "
              "small viewport"),
    _ctx_case("ctx_wireframe", _WIREFRAME, what="PolygonMode LINE: hexagon fans with and "
              "without edge flags on the shared spokes, a QUAD_STRIP, triangles clipped "
              "at the left window edge and by the far plane"),
    _ctx_case("ctx_polygon_offset", _POLYGON_OFFSET, depth=True, what="FILL grid + LINE "
              "overlay under perspective, DepthFunc LESS: left without, right with "
              "POLYGON_OFFSET_FILL PolygonOffset(1, 1) on the fill"),
    _ctx_case("ctx_stencil", _STENCIL, stencil=True, what="left: a star written to the "
              "stencil, a gradient drawn where it is 1; right: INCR counts of three "
              "overlapping quads shown by EQUAL 1 / 2 / 3"),
    _ctx_case("ctx_logic_op_xor", _LOGIC_XOR, what="COLOR_LOGIC_OP XOR of two flat and one "
              "smooth-shaded quad on a coloured clear, alpha masked"),
    _ctx_case("ctx_lit_sphere", _LIT_SPHERE, depth=True, what="fixed-function lighting: "
              "a directional and a local light with attenuation, specular, on a UV sphere"),
    _ctx_case("ctx_sphere_map", _SPHERE_MAP, depth=True, what="TexGen SPHERE_MAP (S, T) "
              "of a checker texture on a UV sphere"),
]

# celproj far from the origin: box(3) translated by 1e6 on every axis (re-centring, auto).
_far = _render_case("geforce3", "ea", prefix="render_far")
_far["settings"].update({"offset": 1e6, "recentre": "auto"})
CASES.append(_far)

BY_NAME = {c["name"]: c for c in CASES}


def _sphere(p):
    """UV sphere: positions (float32 (V, 3)), unit normals (float32 (V, 3)), triangle
    indices (uint32 (3T,)), counter-clockwise seen from outside."""
    import math

    st, sl, r = p["stacks"], p["slices"], p["radius"]
    nrm = np.array([[math.sin(math.pi * i / st) * math.cos(2 * math.pi * j / sl),
                     math.cos(math.pi * i / st),
                     -math.sin(math.pi * i / st) * math.sin(2 * math.pi * j / sl)]
                    for i in range(st + 1) for j in range(sl + 1)])
    idx = []
    for i in range(st):
        for j in range(sl):
            a, b = i * (sl + 1) + j, (i + 1) * (sl + 1) + j
            idx += [a, b, b + 1, a, b + 1, a + 1]
    return ((r * nrm).astype(np.float32), nrm.astype(np.float32),
            np.array(idx, np.uint32))


def _context_image(s, engine):
    from gpuemu import gl
    from gpuemu.context import Context

    c = s["context"]
    ctx = Context(*c["size"], color=c["color"], depth=c["depth"], stencil=c["stencil"],
                  engine=engine, strict=True)

    def arg(a):
        return getattr(gl, a) if isinstance(a, str) and hasattr(gl, a) else a

    for name, *args in s["commands"]:
        if name == "sphere":
            pos, nrm, idx = _sphere(args[0])
            ctx.VertexPointer(3, gl.FLOAT, 0, pos)
            ctx.NormalPointer(gl.FLOAT, 0, nrm)
            ctx.EnableClientState(gl.VERTEX_ARRAY)
            ctx.EnableClientState(gl.NORMAL_ARRAY)
            ctx.DrawElements(gl.TRIANGLES, len(idx), gl.UNSIGNED_INT, idx)
        elif name == "texture_checker":
            p = args[0]
            n, k = p["size"], p["cell"]
            i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
            texels = np.where((((i // k) + (j // k)) % 2 == 0)[..., None],
                              np.float32(p["a"]), np.float32(p["b"])).astype(np.float32)
            tid = int(ctx.GenTextures(1)[0])
            ctx.BindTexture(gl.TEXTURE_2D, tid)
            ctx.TexImage2D(gl.TEXTURE_2D, 0, gl.RGBA, n, n, 0, gl.RGBA, gl.FLOAT, texels)
            for pname, v in ((gl.TEXTURE_MIN_FILTER, gl.NEAREST),
                             (gl.TEXTURE_MAG_FILTER, gl.NEAREST),
                             (gl.TEXTURE_WRAP_S, gl.REPEAT), (gl.TEXTURE_WRAP_T, gl.REPEAT)):
                ctx.TexParameteri(gl.TEXTURE_2D, pname, v)
        else:
            getattr(ctx, name)(*[arg(a) for a in args])
    w, h = c["size"]
    img = ctx.ReadPixels(0, 0, w, h, gl.RGBA, gl.FLOAT)[::-1]     # top row first
    return np.ascontiguousarray(img, np.float32)


def produce_all(case) -> dict:
    """``{engine: image}`` for a case drawn with several engines, else ``{None: image}``."""
    s = case["settings"]
    if s["kind"] == "context":
        return {e: _context_image(s, e) for e in s["engines"]}
    return {None: produce(case)}
