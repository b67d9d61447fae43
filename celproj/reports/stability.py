"""``celproj report stability``: stiff and extreme scenes, rendered by every path and the reference.

:func:`stability_cases` builds the named suite (each a :class:`StabilityCase`: mesh, camera,
transfer function, model, the property it checks and the bound); :func:`run_case` renders one
case with each emulated path and the exact float64 reference and checks it;
:func:`stability_report` writes the table (``stability.md``, ``stability.csv``) and a picture
per case (``stability_<case>.png``: the reference and every path, and the error images).
``tests/celproj/reports/test_stability.py`` runs every case and asserts its property, so a
regression fails CI.

Properties checked for every case and path (:func:`check`):

* **finite**: no NaN or Inf anywhere in the image (premultiplied RGBA);
* **bounded**: every value in [0, 1] (the float path's float32 framebuffer does not clamp, so
  this is a real check there; the RGBA8 paths clamp by construction);
* **error**: the case's error figure (``metric``: ``"max"`` or ``"p99"`` of the absolute
  per-channel error against the reference) within the case's bound for that path;
* **converges** (cases with ``property="converges"``): the reference at ``tol = 1e-3`` and at
  ``tol = 1e-9`` differ by at most ``1e-3`` per channel, and both report
  ``unconverged_pixels == 0`` and ``max_error_bound <= tol``.

The bounds are stated per case in :data:`BOUNDS` with where they come from (the precision
table of docs/cell_projection.md, the edge-artifact band);
docs/error_and_stability.md lists them with the measured figures.
"""
from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .metrics import bounded, error_figures, nonfinite_counts

__all__ = ["StabilityCase", "stability_cases", "case_names", "get_case", "run_case", "check",
           "stability_report", "EMULATED_PATHS", "BOUNDS"]

EMULATED_PATHS = ("geforce3", "radeon8500", "float")
#: The report's paths: the emulated ones and the multi-pass ray caster (celproj.raycast).
REPORT_PATHS = EMULATED_PATHS + ("raycast",)
#: Pass limit of the ray caster in the suite (a frame of these small meshes needs < 100).
RAYCAST_MAX_PASSES = 400

#: Error bounds (absolute, per channel) of the emulated paths, by kind of scene. Each case
#: asserts its ``metric`` (``"p99"`` or ``"max"`` over all pixels and channels) against
#: ``bound`` and, where it has one, the maximum against ``max_bound``.
#:
#: * ``"regular_p99"`` (99th percentile): the documented accuracy away from edges
#:   (docs/cell_projection.md: hardware paths about 2/255 per cell layer, float 3e-4);
#:   measured at most 0.0105 (geforce3), 0.008 (radeon8500), 4.2e-4 (float) over the regular
#:   cases at 32x32 and 48x48, bounds 0.015 / 0.015 / 1e-3.
#: * ``"regular_max"`` (maximum): single pixels of the slides' edge artifact (a centre within
#:   about ``lambda/1000`` of an edge two front faces share, where the interpolated invalid
#:   value undercuts the exit and the cell's segment is lost or shortened) reach 0.27 on
#:   every path, float included, in these 48x48 views (docs/cell_projection.md quotes 0.04 for
#:   one view of box(3)); which pixels hit the band depends on rounding (box(4) at scale 1e-6
#:   has none, the same box rotated by 1e-5 rad has one), so the bound is 0.5: finite,
#:   bounded, and no pixel loses more than about one cell layer's worth.
#: * ``"stiff"`` (99th percentile): opacity saturating inside one cell; the RGBA8 table's
#:   length axis has ``n_l`` texels over the longest edge, so a segment whose optical depth
#:   changes by 1e4 across one texel is off by the opacity step between texels there:
#:   measured 0.013 (hardware), 1.5e-4 (float); bounds 0.1 / 0.1 / 0.05.
#: * ``"degenerate"`` (maximum): a single split tetrahedron (4 cells) seen obliquely: the
#:   GeForce3's 32^3 minimum texture (LINEAR filter at the kink of ``min``, clamped half
#:   texel) is off by up to 0.16 along the thin cells' projected edges, the Radeon's exact
#:   CND0 minimum by up to 0.082, the float path by 1.3e-3 (measured at 32x32 and 48x48);
#:   bounds 0.25 / 0.12 / 3e-3 (regression bounds, about 1.5 times the measurement).
#: * ``"edge_on"`` (maximum): interior faces exactly parallel to the rays (``r . n = 0``)
#:   project to lines along which the invalid value undercuts the exit on every path (float
#:   included): measured up to 0.23 (99th percentile 0.07 at 32x32); bound 0.3.
#: * ``"edge_artifact"`` (maximum 1: only finite and bounded is claimed over the image):
#:   every grid vertex exactly on a pixel centre puts many centres exactly on edges two front
#:   faces share (``beta_j = 0``), the exact case of the slides' edge artifact: the cell's
#:   segment is lost there (measured up to 0.97, float included); the test asserts
#:   that every pixel beyond the regular bound lies on a projected edge, and the same scene
#:   with ``--edge-fix on`` (``vertices_on_pixel_centres_edge_fix``) is regular. The
#:   reference decides centres on the silhouette by the rasterizer's top-left rule, so the
#:   two agree on coverage there.
BOUNDS = {
    "regular_p99": {"geforce3": 0.015, "radeon8500": 0.015, "float": 1e-3},
    "regular_max": {"geforce3": 0.5, "radeon8500": 0.5, "float": 0.5},
    "stiff": {"geforce3": 0.1, "radeon8500": 0.1, "float": 0.05},
    "degenerate": {"geforce3": 0.25, "radeon8500": 0.12, "float": 3e-3},
    "edge_on": {"geforce3": 0.3, "radeon8500": 0.3, "float": 0.3},
    "edge_artifact": {"geforce3": 1.0, "radeon8500": 1.0, "float": 1.0},
}


@dataclass
class StabilityCase:
    """One hard scene.

    Attributes
    ----------
    name : str
    description : str
    mesh : TetMesh
    camera : Camera
    tf : TransferFunction
    model : str
        Optical model name (``celproj.projection.models``).
    property : {"bound", "converges"}
        ``"bound"``: finite, bounded and within the error bound on every path;
        ``"converges"``: that, and the reference converging (module docstring).
    bound : dict
        Path -> largest allowed error figure.
    metric : {"max", "p99"}
        Which error figure the bound applies to (over all channels).
    max_bound : dict or None
        Path -> largest allowed maximum error (besides ``bound`` on ``metric``).
    render_options : dict
        Extra keyword arguments of :meth:`celproj.projection.renderer.Renderer.render`.
    """

    name: str
    description: str
    mesh: object
    camera: object
    tf: object
    model: str = "ea"
    property: str = "bound"
    bound: dict = field(default_factory=lambda: dict(BOUNDS["regular_p99"]))
    metric: str = "p99"
    max_bound: dict | None = field(default_factory=lambda: dict(BOUNDS["regular_max"]))
    render_options: dict = field(default_factory=dict)

    def __iter__(self):
        """``name, mesh, camera, tf, model, property, bound`` (tuple unpacking)."""
        return iter((self.name, self.mesh, self.camera, self.tf, self.model, self.property,
                     self.bound))


# ------------------------------------------------------------------------------ scenes
def _tf(domain=(0.0, 1.0), extinction=None, diag=1.7320508075688772):
    from ..optics.transfer import preset

    tau = 8.0 / diag if extinction is None else extinction
    return preset("cool to warm", domain, extinction=tau, ramp=True)


def _axis_camera(size: int, lo=(0.0, 0.0, 0.0), span: float = 1.0, px_per_unit=None,
                 start: float = 4.5):
    """Looking exactly along -z (modelview = identity rotation): faces with n_z = 0 are
    exactly parallel to the rays. With ``px_per_unit`` a power of two, the box's grid
    vertices at multiples of ``span/4`` fall exactly on pixel centres (binary-exact window
    coordinates): the box spans ``px_per_unit * span`` pixels starting at pixel centre 4.5."""
    from ..projection.camera import Camera, ortho

    lo = np.asarray(lo, np.float64)
    p = span * 32.0 / size if px_per_unit is None else 1.0 / px_per_unit
    left = lo[0] - start * p
    bottom = lo[1] - start * p
    mv = np.eye(4)
    mv[2, 3] = -(lo[2] + 3.0 * span)              # eye 2 spans above the top face
    proj = ortho(left, left + size * p, bottom, bottom + size * p, span, 4.0 * span)
    return Camera(mv, proj, (0, 0, int(size), int(size)))


def _orbit(mesh, size, view=(30.0, 20.0), zoom=1.0):
    from ..projection.camera import Camera

    return Camera.orbit(mesh.bounds, size, size, *view, zoom)


def _split_tet(kind: str, eps: float):
    """Four points of a regular-ish tetrahedron and a fifth, ``P``, placed ``eps`` (relative)
    from a face (``"cap"``: near the centroid of face ABC; the cell PABC is a flat cap), from
    an edge (``"sliver"``: near the midpoint of AB; PABC and PABD are slivers) or from a
    vertex (``"needle"``: near A along the edge AD direction ... see below). The tetrahedron
    is split at P into four cells (a conforming mesh whose hull is the tetrahedron)."""
    from ..mesh.structured import orient_positive
    from ..mesh.tetmesh import TetMesh

    A, B, C, D = (np.array(v, np.float64) for v in
                  ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.5, 0.8660254037844386, 0.0),
                   (0.5, 0.28867513459481287, 0.816496580927726)))
    inward = np.cross(B - A, C - A)
    inward /= np.linalg.norm(inward)
    if np.dot(D - A, inward) < 0:
        inward = -inward
    if kind == "cap":
        P = (A + B + C) / 3.0 + eps * inward
    elif kind == "sliver":
        mid = 0.5 * (A + B)
        P = mid + eps * ((C + D) / 2.0 - mid)
    elif kind == "needle":
        # P close to A: the cells P B C D (large) and PACD, PABD, PABC (needles towards A,
        # with two edges of length ~eps).
        P = A + eps * (B + C + D - 3.0 * A) / 3.0
    else:
        raise ValueError(kind)
    pts = np.stack([A, B, C, D, P])
    cells = np.array([[4, 1, 2, 3], [0, 4, 2, 3], [0, 1, 4, 3], [0, 1, 2, 4]], np.int64)
    cells = orient_positive(pts, cells)
    s = np.array([0.0, 0.4, 0.7, 1.0, 0.5])
    return TetMesh(pts, cells, s, {}, "scalar", f"split tetrahedron ({kind}, eps={eps:g})")


def _rotated_box(angle: float, n: int = 4):
    """box(n) rotated about the x axis by ``angle`` (radians) about its centre: the faces whose
    normal was +-y get ``n_z = -+sin(angle)``, close to 0 and of both signs."""
    from ..mesh.generators import box
    from ..mesh.tetmesh import TetMesh

    m = box(n)
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]], np.float64)
    pts = (m.points - 0.5) @ R.T + 0.5
    return TetMesh(pts, m.cells, m.scalars, {}, m.scalar_name, f"box({n}) rotated {angle:g} rad about x")


def _with(mesh, *, points=None, scalars=None, name=None):
    from ..mesh.tetmesh import TetMesh

    return TetMesh(mesh.points if points is None else points, mesh.cells,
                   mesh.scalars if scalars is None else scalars, {}, mesh.scalar_name,
                   name or mesh.name)


def stability_cases(size: int = 32, names=None) -> list[StabilityCase]:
    """The named suite (``size`` x ``size`` images, small meshes).

    Parameters
    ----------
    size : int
        Image width and height (tests: 32; the report: 48).
    names : iterable of str, optional
        Only these cases.

    Returns
    -------
    list of StabilityCase
    """
    from ..mesh.generators import box, hollow_box, notched_box
    from ..optics.transfer import TransferFunction

    want = None if names is None else set(names)
    out = []

    def add(name, builder):
        if want is None or name in want:
            out.append(builder())

    # --- stiff extinction: tau * l from 1e-6 to 1e4 in one scene
    def stiff():
        m = box(4, field="linear")                     # s = (x + y + z) / 3 in [0, 1]
        l_cell = 0.25
        s = np.linspace(0.0, 1.0, 21)
        tau = 10.0 ** (-6.0 + 10.0 * s) / l_cell       # tau * (cell size) = 1e-6 ... 1e4
        rgb = np.stack([s, 0.3 + 0.4 * s, 1.0 - s], axis=1)
        tf = TransferFunction(s, rgb, tau, "stiff 1e-6..1e4")
        return StabilityCase("stiff_extinction", "tau*l from 1e-6 to 1e4 per cell in one box "
                             "(opacity saturating within a cell)", m, _orbit(m, size), tf,
                             property="converges", bound=dict(BOUNDS["stiff"]), metric="p99",
                             max_bound=None)
    add("stiff_extinction", stiff)

    for kind in ("cap", "sliver", "needle"):
        def degenerate(kind=kind):
            m = _split_tet(kind, 1e-12)
            vol = np.abs(m.signed_volumes())
            ratio = float(vol.min() / vol.mean())
            return StabilityCase(f"degenerate_{kind}", f"tetrahedron split at a point 1e-12 from "
                                 f"{'a face' if kind == 'cap' else 'an edge' if kind == 'sliver' else 'a vertex'}"
                                 f" ({kind}s; smallest volume {ratio:.1e} of the mean)",
                                 m, _orbit(m, size), _tf((0.0, 1.0), extinction=4.0),
                                 bound=dict(BOUNDS["degenerate"]), metric="max",
                             max_bound=None)
        add(f"degenerate_{kind}", degenerate)

    def parallel():
        m = box(4)
        # The slides' method (edge fix off, explicitly: the renderer's default is on): the
        # artifact lines are what this case shows; with the fix it is regular.
        return StabilityCase("parallel_faces", "box seen exactly along -z: faces with r . n = 0 "
                             "(RCP of zero in the vertex program), the slides' method", m,
                             _axis_camera(size, px_per_unit=size * 0.75 + 0.1, start=4.3),
                             _tf(), bound=dict(BOUNDS["edge_on"]), metric="max",
                             max_bound=None, render_options={"edge_fix": "off"})
    add("parallel_faces", parallel)

    def on_centres(edge_fix=False):
        m = box(4)
        name = "vertices_on_pixel_centres" + ("_edge_fix" if edge_fix else "")
        fix = {"edge_fix": "on"} if edge_fix else {}
        desc = ("box along -z with every grid vertex exactly on a pixel centre: rays through "
                "edges and vertices")
        cam = _axis_camera(size, px_per_unit=float(2 ** int(math.log2(size * 0.7))))
        if edge_fix:
            return StabilityCase(name, desc + ", with --edge-fix on", m, cam, _tf(),
                                 render_options=fix)
        return StabilityCase(name, desc + " (the slides' method: centres on shared edges are "
                             "the edge artifact's exact case)", m, cam, _tf(),
                             bound=dict(BOUNDS["edge_artifact"]), metric="max", max_bound=None,
                             render_options={"edge_fix": "off"})
    add("vertices_on_pixel_centres", on_centres)
    add("vertices_on_pixel_centres_edge_fix", lambda: on_centres(True))

    def constant():
        m = box(4)
        m = _with(m, scalars=np.full(m.n_points, 0.6), name="box(4), constant scalar 0.6")
        return StabilityCase("equal_scalars", "constant field: front and back scalars equal in "
                             "every cell", m, _orbit(m, size), _tf())
    add("equal_scalars", constant)

    def ends():
        m = box(4)
        parity = (np.round(m.points * 4).astype(np.int64).sum(axis=1)) % 2
        m = _with(m, scalars=parity.astype(np.float64), name="box(4), scalars 0 and 1")
        return StabilityCase("scalars_at_tf_ends", "every vertex exactly at one end of the TF's "
                             "range (0 or 1)", m, _orbit(m, size), _tf())
    add("scalars_at_tf_ends", ends)

    def huge_range():
        m = box(4)
        sc = (m.scalars - 0.5) * 2e30
        m = _with(m, scalars=sc, name="box(4), scalars +-1e30")
        lo, hi = float(sc.min()), float(sc.max())
        return StabilityCase("huge_scalar_range", "scalars spanning 1e30 around 0", m,
                             _orbit(m, size), _tf((lo, hi)))
    add("huge_scalar_range", huge_range)

    def tiny_range():
        m = box(4)
        sc = 1.0 + 1e-9 * m.scalars
        m = _with(m, scalars=sc, name="box(4), scalars 1 + 1e-9 radial")
        lo, hi = float(sc.min()), float(sc.max())
        return StabilityCase("tiny_scalar_range", "scalars spanning 1e-9 at 1.0", m,
                             _orbit(m, size), _tf((lo, hi)))
    add("tiny_scalar_range", tiny_range)

    def far():
        m = box(4)
        m = _with(m, points=m.points + 1e6, name="box(4) + 1e6")
        return StabilityCase("offset_1e6", "box of size 1 at 1e6 from the origin (float32 "
                             "positions keep only 0.0625 there: the renderer re-centres the "
                             "vertex arrays, recentre='auto')", m, _orbit(m, size), _tf())
    add("offset_1e6", far)

    for label, scale in (("tiny", 1e-6), ("huge", 1e6)):
        def scaled(label=label, scale=scale):
            m = box(4)
            m = _with(m, points=m.points * scale, name=f"box(4) scaled {scale:g}")
            return StabilityCase(f"{label}_scale", f"box of size {scale:g} (extinction per unit "
                                 f"scaled by {1 / scale:g})", m, _orbit(m, size),
                                 _tf(extinction=8.0 / (math.sqrt(3.0) * scale)))
        add(f"{label}_scale", scaled)

    def hollow():
        m = hollow_box(4)
        return StabilityCase("nonconvex_hollow", "box with a closed cavity: two entries along "
                             "most rays", m, _orbit(m, size), _tf())
    add("nonconvex_hollow", hollow)

    def notched():
        m = notched_box(4)
        return StabilityCase("nonconvex_notched", "U-shaped box seen across its slot: rays "
                             "leave and re-enter", m, _orbit(m, size, view=(90.0, 10.0)), _tf())
    add("nonconvex_notched", notched)

    for label, angle in (("nz_near_zero", 1e-5), ("nz_below_zero", -1e-5)):
        def nz(label=label, angle=angle):
            m = _rotated_box(angle)
            return StabilityCase(label, f"box rotated {angle:g} rad about x: face normals with "
                                 f"n_z = {-math.sin(angle):+.0e} and {math.sin(angle):+.0e} (the "
                                 "slides' reconstruction n_z = sqrt(1 - nx^2 - ny^2))", m,
                                 _orbit(m, size), _tf())
        add(label, nz)
    if want is not None:
        missing = want - {c.name for c in out}
        if missing:
            raise ValueError(f"unknown stability case(s): {', '.join(sorted(missing))}")
    return out


CASE_NAMES = ("stiff_extinction", "degenerate_cap", "degenerate_sliver", "degenerate_needle",
              "parallel_faces", "vertices_on_pixel_centres",
              "vertices_on_pixel_centres_edge_fix", "equal_scalars", "scalars_at_tf_ends",
              "huge_scalar_range", "tiny_scalar_range", "offset_1e6", "tiny_scale", "huge_scale",
              "nonconvex_hollow", "nonconvex_notched", "nz_near_zero", "nz_below_zero")


def case_names() -> tuple:
    """Names of the suite, in order."""
    return CASE_NAMES


def get_case(name: str, size: int = 32) -> StabilityCase:
    """One case by name."""
    return stability_cases(size, names=[name])[0]


# ------------------------------------------------------------------------------ running
def _reference(case, tol):
    from ..reference import render_reference

    return render_reference(case.mesh, case.camera, case.tf, case.model, tol=tol)


def run_case(case: StabilityCase, paths=EMULATED_PATHS, *, reference_tol: float = 1e-7,
             convergence=None) -> dict:
    """Render a case with the reference and each path, and check it.

    Parameters
    ----------
    case : StabilityCase
    paths : sequence of str
    reference_tol : float
    convergence : bool, optional
        Run the reference convergence check (default: for ``property="converges"``).

    Returns
    -------
    dict
        ``reference`` (image float64 (H, W, 4), GL order), ``reference_stats``, ``images``
        (path -> float32 (H, W, 4)), ``stats`` (path -> render stats), ``figures`` (path ->
        :func:`error_figures` dict), ``checks`` (path -> :func:`check` dict), ``convergence``
        (dict or None), ``seconds`` (path -> render time), ``renderer`` (the
        :class:`~celproj.projection.renderer.Renderer` of the case's mesh).
    """
    from ..projection.renderer import Renderer

    t0 = time.perf_counter()
    ref, rstats = _reference(case, reference_tol)
    out = {"case": case, "reference": ref, "reference_stats": rstats, "images": {}, "stats": {},
           "figures": {}, "checks": {}, "seconds": {"reference": time.perf_counter() - t0}}
    renderer = Renderer(case.mesh)
    out["renderer"] = renderer                    # the run-time accounting renders with it
    size = (case.camera.viewport[2], case.camera.viewport[3])
    for p in paths:
        t0 = time.perf_counter()
        if p == "raycast":
            # The multi-pass ray caster (celproj.raycast; emission-absorption only): reported,
            # checked for finite and bounded; no error bound is claimed for it yet.
            from ..raycast.caster import render_raycast
            res = render_raycast(case.mesh, camera=case.camera, tf=case.tf,
                                 max_passes=RAYCAST_MAX_PASSES)
        else:
            res = renderer.render(path=p, camera=case.camera, tf=case.tf, model=case.model,
                                  size=size, progress=False, **case.render_options)
        out["seconds"][p] = time.perf_counter() - t0
        out["images"][p] = res.pixels
        out["stats"][p] = res.stats
        out["figures"][p] = error_figures(res.pixels, ref)
        out["checks"][p] = check(case, p, res.pixels, out["figures"][p])
    out["reference_check"] = {"finite": nonfinite_counts(ref) == (0, 0),
                              "bounded": bounded(ref),
                              "error_bound": float(rstats["max_error_bound"])}
    if convergence is None:
        convergence = case.property == "converges"
    out["convergence"] = reference_convergence(case) if convergence else None
    return out


def check(case: StabilityCase, path: str, image, figures=None) -> dict:
    """The case's property for one path's image: ``finite``, ``bounded``, ``error`` (the
    figure), ``bound``, ``within`` and ``ok`` (all three)."""
    n_nan, n_inf = nonfinite_counts(image)
    finite = n_nan == 0 and n_inf == 0
    b = bounded(image)
    if figures is None:
        figures = error_figures(image, np.zeros_like(np.asarray(image, np.float64)))
    err = float(figures[case.metric])
    lim = float(case.bound.get(path, math.inf))
    max_lim = math.inf if case.max_bound is None else float(case.max_bound.get(path, math.inf))
    within = bool(err <= lim and float(figures["max"]) <= max_lim)
    return {"finite": finite, "nan": n_nan, "inf": n_inf, "bounded": b, "error": err,
            "metric": case.metric, "bound": lim, "max": float(figures["max"]),
            "max_bound": max_lim, "within": within, "ok": bool(finite and b and within)}


def reference_convergence(case: StabilityCase, coarse: float = 1e-3, fine: float = 1e-9) -> dict:
    """The reference at two tolerances: their largest difference, each one's
    ``unconverged_pixels`` and ``max_error_bound``, and ``ok`` (difference <= coarse + fine,
    no unconverged pixels, each bound <= its tol)."""
    a, sa = _reference(case, coarse)
    b, sb = _reference(case, fine)
    diff = float(np.max(np.abs(a - b))) if a.size else 0.0
    ok = (diff <= coarse + fine and sa["unconverged_pixels"] == 0 and sb["unconverged_pixels"] == 0
          and sa["max_error_bound"] <= coarse and sb["max_error_bound"] <= fine
          and bool(np.all(np.isfinite(a))) and bool(np.all(np.isfinite(b))))
    return {"coarse_tol": coarse, "fine_tol": fine, "difference": diff,
            "coarse_bound": float(sa["max_error_bound"]), "fine_bound": float(sb["max_error_bound"]),
            "unconverged": int(sa["unconverged_pixels"]) + int(sb["unconverged_pixels"]),
            "refined_pixels": int(sb.get("refined_pixels", 0)), "ok": bool(ok)}


# ------------------------------------------------------------------------------ report
def _display(img):
    """Premultiplied RGBA (GL order) -> RGB over black, top row first, clipped to [0, 1]."""
    a = np.nan_to_num(np.asarray(img, np.float64)[::-1, :, :3], nan=1.0, posinf=1.0, neginf=0.0)
    return np.clip(a, 0.0, 1.0)


def case_picture(result: dict, path) -> None:
    """One PNG per case: the reference and each path (top), the error images (bottom, the
    largest absolute channel error, scaled to the case's bound)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    case = result["case"]
    paths = list(result["images"])
    n = 1 + len(paths)
    fig = Figure(figsize=(2.2 * n, 4.6), dpi=80)
    ax = fig.add_subplot(2, n, 1)
    ax.imshow(_display(result["reference"]), interpolation="nearest")
    ax.set_title("reference", fontsize=8)
    ax.axis("off")
    for k, p in enumerate(paths):
        ax = fig.add_subplot(2, n, 2 + k)
        ax.imshow(_display(result["images"][p]), interpolation="nearest")
        c = result["checks"][p]
        ax.set_title(f"{p}\n{c['metric']} {c['error']:.2g} (bound {c['bound']:.2g})", fontsize=7)
        ax.axis("off")
        ax = fig.add_subplot(2, n, n + 2 + k)
        e = np.abs(np.asarray(result["images"][p], np.float64) - result["reference"]).max(axis=2)
        e = np.nan_to_num(e, nan=np.inf)[::-1]
        # no bound claimed (the ray caster): scale to the largest finite error instead
        top = c["bound"] if math.isfinite(c["bound"]) else \
            float(np.max(e[np.isfinite(e)], initial=0.0))
        top = max(top, 1e-12)
        ax.imshow(np.minimum(e, top), vmin=0.0, vmax=top, cmap="magma", interpolation="nearest")
        ax.set_title(f"|error| {p}\n(black 0, white >= {top:.2g})", fontsize=7)
        ax.axis("off")
    fig.suptitle(f"{case.name}: {case.description}", fontsize=8, wrap=True)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    fig.savefig(path)


def _row(result, path):
    case = result["case"]
    if path == "reference":
        rc = result["reference_check"]
        st = result["reference_stats"]
        return {"case": case.name, "path": "reference", "nan": 0 if rc["finite"] else -1,
                "inf": 0 if rc["finite"] else -1, "max": rc["error_bound"], "p99": "",
                "rmse": "", "bounded": int(rc["bounded"]), "metric": "error bound",
                "bound": "", "ok": int(rc["finite"] and rc["bounded"]),
                "seconds": result["seconds"]["reference"], "left_out": "",
                "time_saved_s": "", "time_saved": "",
                "note": f"segments {st.get('segments', '')}"}
    f, c = result["figures"][path], result["checks"][path]
    stats = result["stats"][path]
    return {"case": case.name, "path": path, "nan": f["nan"], "inf": f["inf"], "max": f["max"],
            "p99": f["p99"], "rmse": f["rmse"], "bounded": int(c["bounded"]),
            "metric": c["metric"] + ("" if not math.isfinite(c["max_bound"]) else
                                     f", max <= {c['max_bound']:g}"),
            "bound": c["bound"], "ok": int(c["ok"]),
            "seconds": result["seconds"][path],
            "left_out": "; ".join(stats.get("left_out", [])),
            "time_saved_s": result.get("saved", {}).get(path, ""),
            "time_saved": result.get("saved_detail", {}).get(path, ""), "note": ""}


STABILITY_COLUMNS = ("case", "path", "nan", "inf", "max", "p99", "rmse", "bounded", "metric",
                     "bound", "ok", "seconds", "left_out", "time_saved_s", "time_saved",
                     "note")


def _case_reference_task(name: str, size: int, reference_tol: float = 1e-7) -> dict:
    """A case's reference, once (every path's task of the case compares against it)."""
    case = get_case(name, size)
    t0 = time.perf_counter()
    ref, rstats = _reference(case, reference_tol)
    return {"reference": ref, "reference_stats": rstats, "seconds": time.perf_counter() - t0,
            "reference_check": {"finite": nonfinite_counts(ref) == (0, 0),
                                "bounded": bounded(ref),
                                "error_bound": float(rstats["max_error_bound"])}}


def _case_path_task(name: str, size: int, path: str, ref, accounting: bool) -> dict:
    """One case rendered by one path: image, stats, figures, check, seconds, time saved."""
    from ..distributed.scheduler import TaskFailure
    from ..projection.renderer import Renderer
    from .accounting import describe, time_saved, total_saved

    if isinstance(ref, TaskFailure):
        raise RuntimeError(f"the case's reference failed: {ref.error}")
    case = get_case(name, size)
    renderer = Renderer(case.mesh)
    t0 = time.perf_counter()
    if path == "raycast":
        # The multi-pass ray caster (celproj.raycast; emission-absorption only): reported,
        # checked for finite and bounded; no error bound is claimed for it yet.
        from ..raycast.caster import render_raycast
        res = render_raycast(case.mesh, camera=case.camera, tf=case.tf,
                             max_passes=RAYCAST_MAX_PASSES)
    else:
        res = renderer.render(path=path, camera=case.camera, tf=case.tf, model=case.model,
                              size=(case.camera.viewport[2], case.camera.viewport[3]),
                              progress=False, **case.render_options)
    out = {"seconds": time.perf_counter() - t0, "image": res.pixels, "stats": res.stats}
    out["figures"] = error_figures(res.pixels, ref["reference"])
    out["check"] = check(case, path, res.pixels, out["figures"])
    if accounting:
        kw = None if path == "raycast" else dict(
            path=path, camera=case.camera, tf=case.tf, model=case.model,
            size=(case.camera.viewport[2], case.camera.viewport[3]), progress=False,
            **case.render_options)
        entries = time_saved(res.stats.get("left_out", []), case.mesh, case.camera, case.tf,
                             repeats=3, renderer=renderer if kw else None, render_kwargs=kw)
        out["saved"], out["saved_detail"] = total_saved(entries), describe(entries)
    return out


def _case_convergence_task(name: str, size: int) -> dict:
    return reference_convergence(get_case(name, size))


def _failed_rows(case, paths, error, ref_failed: bool):
    rows = []
    for p in (["reference"] if ref_failed else []) + list(paths):
        rows.append({"case": case.name, "path": p, "nan": "", "inf": "", "max": "", "p99": "",
                     "rmse": "", "bounded": 0, "metric": "", "bound": "", "ok": 0,
                     "seconds": "", "left_out": "", "time_saved_s": "", "time_saved": "",
                     "note": f"FAILED: {error}"})
    return rows


def stability_report(out_dir, *, size: int = 48, names=None, paths=REPORT_PATHS,
                     accounting: bool = True, log=None, doc=None, scheduler=None,
                     client=None) -> list[dict]:
    """Run the suite and write ``stability.md``, ``stability.csv`` and the pictures (and, with
    ``doc``, the summary table into that Markdown file's ``stability`` block).

    ``scheduler`` (``none``, ``local[:N]``, ``tcp://host:port``) or an open ``client``: where
    the tasks run (:mod:`celproj.distributed.scheduler`): one task per case and path, each
    case's reference one task whose image its paths share, the convergence check one task;
    the rows are in the suite's order whatever the scheduler. A task that fails gives rows
    with ``ok = 0`` and the error in ``note``; the others finish.

    Returns the table's rows (one per case and path, the reference included), each with
    ``ok``."""
    import contextlib

    from ..distributed.scheduler import TaskFailure, _guarded, open_client, run_tasks

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cases = stability_cases(size, names)
    paths = list(paths)
    rows, conv = [], {}
    ctx = contextlib.nullcontext(client) if client is not None else open_client(scheduler,
                                                                                log=log)
    with ctx as cl:
        jobs = [(c.name, p) for c in cases for p in paths]
        if cl is None:
            refs = dict(zip([c.name for c in cases], run_tasks(
                None, _case_reference_task, [(c.name, size) for c in cases],
                labels=[f"{c.name} reference" for c in cases], log=log, what="references")))
        else:
            refs = {c.name: cl.submit(_guarded, _case_reference_task, f"{c.name} reference",
                                      (c.name, size), {}, pure=False, retries=2)
                    for c in cases}
        conv_cases = [c.name for c in cases if c.property == "converges"]
        items = ([(_case_path_task, (n, size, p, refs[n], accounting)) for n, p in jobs]
                 + [(_case_convergence_task, (n, size)) for n in conv_cases])
        labels = [f"{n} {p}" for n, p in jobs] + [f"{n} convergence" for n in conv_cases]
        results = run_tasks(cl, _dispatch, items, labels=labels, log=log, what="renders",
                            describe=_progress_note)
        if cl is not None:
            refs = dict(zip(refs, [f.result() for f in refs.values()]))
    by_job = dict(zip(jobs, results))
    conv_res = dict(zip(conv_cases, results[len(jobs):]))
    for case in cases:
        ref = refs[case.name]
        if isinstance(ref, TaskFailure):
            rows += _failed_rows(case, paths, ref.error, True)
            conv[case.name] = None
            continue
        res = {"case": case, "reference": ref["reference"],
               "reference_stats": ref["reference_stats"],
               "reference_check": ref["reference_check"], "images": {}, "stats": {},
               "figures": {}, "checks": {}, "seconds": {"reference": ref["seconds"]},
               "saved": {}, "saved_detail": {}}
        bad = {}
        for p in paths:
            r = by_job[(case.name, p)]
            if isinstance(r, TaskFailure):
                bad[p] = r.error
                continue
            res["images"][p], res["stats"][p] = r["image"], r["stats"]
            res["figures"][p], res["checks"][p] = r["figures"], r["check"]
            res["seconds"][p] = r["seconds"]
            if accounting:
                res["saved"][p], res["saved_detail"][p] = r["saved"], r["saved_detail"]
        c = conv_res.get(case.name)
        if isinstance(c, TaskFailure):
            bad["convergence"] = c.error
            c = None
        res["convergence"] = c
        if res["images"]:
            case_picture(res, out / f"stability_{case.name}.png")
        rows.append(_row(res, "reference"))
        for p in paths:
            rows += ([_row(res, p)] if p not in bad else
                     _failed_rows(case, [p], bad[p], False))
        if "convergence" in bad:
            rows += _failed_rows(case, ["convergence"], bad["convergence"], False)
        conv[case.name] = res["convergence"]
    for r in rows:
        r["ok"] = int(r["ok"]) if r["ok"] != "" else ""
    with open(out / "stability.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=STABILITY_COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    _write_md(rows, conv, out / "stability.md", size)
    if doc is not None:
        from . import update_doc_block
        update_doc_block(doc, "stability", summary_table(rows))
    for r in rows:
        r["ok"] = bool(r["ok"])
    return rows


def _progress_note(r) -> str:
    if "check" in r:
        c = r["check"]
        return (f": {c['metric']} {c['error']:.2g} (bound {c['bound']:.2g})"
                f"{'' if c['ok'] else ' OUTSIDE'}, {r['seconds']:.2f} s")
    return f": reference converges {'yes' if r.get('ok') else 'NO'}"


def _dispatch(fn, args):
    return fn(*args)


def summary_table(rows) -> str:
    """A compact Markdown table: one line per case, per path the case's error figure (and
    ``ok``/``NO``), NaN + Inf over all paths."""
    paths = [p for p in dict.fromkeys(r["path"] for r in rows) if p != "reference"]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    head = "| case | metric | " + " | ".join(paths) + " | NaN+Inf | all bounded |"
    out = [head, "|" + "---|" * (len(paths) + 4)]
    for c in cases:
        rs = {r["path"]: r for r in rows if r["case"] == c}
        metric = next((rs[p]["metric"].split(",")[0] for p in paths if p in rs), "")
        cells = []
        for p in paths:
            r = rs.get(p)
            if r is None:
                cells.append("")
                continue
            fig = r["p99"] if metric == "p99" else r["max"]
            cells.append(f"{_g(fig)}{'' if int(r['ok']) else ' NO'}")
        bad = sum(int(r["nan"] or 0) + int(r["inf"] or 0) for r in rs.values()
                  if r["path"] != "reference")
        allb = all(int(r["bounded"]) for r in rs.values())
        out.append(f"| `{c}` | {metric} | " + " | ".join(cells) + f" | {bad} | "
                   f"{'yes' if allb else 'NO'} |")
    return "\n".join(out)


def _g(v):
    if v == "" or v is None:
        return ""
    v = float(v)
    return f"{v:.2g}" if math.isfinite(v) else str(v)


def _write_md(rows, conv, path, size):
    cases = {c.name: c for c in stability_cases(size)}
    lines = ["# Stability suite", "",
             f"Generated by `celproj report stability` ({size}x{size} images). Per case and path: "
             "NaN/Inf count, maximum and 99th-percentile absolute channel error against the exact "
             "float64 reference (for the reference row: its own a-priori error bound), whether "
             "every value is in [0, 1], the bound the case asserts (on `metric`), and ok.", "",
             "| case | path | NaN | Inf | max | p99 | bounded | bound (metric) | ok | left out "
             "| time saved (s) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        bnd = f"{_g(r['bound'])} ({r['metric']})" if r["path"] != "reference" else "error bound"
        lines.append(f"| {r['case']} | {r['path']} | {r['nan']} | {r['inf']} | {_g(r['max'])} | "
                     f"{_g(r['p99'])} | {'yes' if int(r['bounded']) else 'NO'} | {bnd} | "
                     f"{'yes' if int(r['ok']) else 'NO'} | {r['left_out']} | "
                     f"{_g(r['time_saved_s'])} |")
    lines += ["", "## Time saved per left-out part", "",
              "`forced`: median render time with the part forced on (`force=`, same image) "
              "minus the median without, 3 interleaved renders each, same case, same run (it "
              "can be slightly negative where the part costs next to nothing); `isolated`: "
              "the part timed alone (`celproj.reports.accounting`).", "",
              "| case | path | time saved per part |", "|---|---|---|"]
    for r in rows:
        if r.get("time_saved"):
            lines.append(f"| {r['case']} | {r['path']} | {r['time_saved']} |")
    failed = [r for r in rows if str(r.get("note", "")).startswith("FAILED")]
    if failed:
        lines += ["", "## Failed tasks", "",
                  f"{len(failed)} task(s) raised; every other task finished and is above.", "",
                  "| case | path | error |", "|---|---|---|"]
        for r in failed:
            err = str(r["note"])[len("FAILED: "):].replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {r['case']} | {r['path']} | {err} |")
    lines += ["", "## Reference convergence", "",
              "| case | tol 1e-3 vs 1e-9: max difference | bounds | unconverged | ok |",
              "|---|---|---|---|---|"]
    for name, c in conv.items():
        if c is not None:
            lines.append(f"| {name} | {c['difference']:.2g} | {c['coarse_bound']:.2g}, "
                         f"{c['fine_bound']:.2g} | {c['unconverged']} | "
                         f"{'yes' if c['ok'] else 'NO'} |")
    lines += ["", "## Cases", ""]
    for name, c in cases.items():
        lines.append(f"* `{name}`: {c.description}; {c.mesh.n_cells} cells.")
        lines.append(f"  ![{name}](stability_{name}.png)")
    lines.append("")
    Path(path).write_text("\n".join(lines), encoding="utf-8")
