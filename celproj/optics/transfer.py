"""Piecewise-linear transfer functions: scalar -> emission colour and extinction.

A :class:`TransferFunction` has control points ``s_0 < s_1 < ... < s_{k-1}`` with an RGB
colour ``c_j`` in [0, 1] and an extinction coefficient ``tau_j >= 0`` each; between control
points both are linear in ``s``, outside ``[s_0, s_{k-1}]`` they are constant (clamped).

Units of extinction: ``tau`` is an optical depth per unit length *of the mesh coordinates*
(``extinction_unit`` records the length the user meant, e.g. ``"mesh unit"``); a segment of
length ``l`` with constant ``tau`` has opacity ``1 - exp(-tau l)``. :func:`opacity_to_extinction`
converts an opacity "per reference length" (what most GUIs show) to ``tau``; ``tf.scaled(k)``
multiplies all ``tau`` by ``k`` (to change the unit).

Emission: by default the colour is *associated* with the extinction (emission density
``c(s) tau(s)``, Engel et al. / the slides), see :mod:`celproj.optics.optical`.

ParaView colour-map presets (``.json``: a list of objects with ``"Name"``, ``"RGBPoints"``
``[x, r, g, b, ...]``, optionally ``"ColorSpace"`` and ``"Points"`` ``[x, opacity, midpoint,
sharpness, ...]``) are read by :func:`from_paraview_json` with VTK's meaning of opacity: an
extinction of ``opacity / unit_distance`` (vtkVolumeProperty's ScalarOpacityUnitDistance, as
VTK's unstructured-grid integrators and its projected-tetrahedra mapper use it), so a segment
of length ``l`` at constant opacity ``a`` has opacity ``1 - exp(-a l / unit_distance)``. The
colour spaces RGB, HSV, Lab (CIELAB), Diverging and Step are interpolated as ParaView does,
sampled into piecewise-linear RGB (:mod:`celproj.optics.colorspace`, within 1/255 of
ParaView's curve); midpoint and sharpness of the opacity points are vtkPiecewiseFunction's
(sampled where they are not (0.5, 0)). Every matplotlib colormap is a preset by its name
(:func:`preset`, :func:`preset_names`). In a render (:func:`load_tf`) a named or JSON map is
rescaled to the data range (or the range asked for), as ParaView rescales a preset it applies.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RenderError, TransferFunctionError

__all__ = ["TransferFunction", "opacity_to_extinction", "from_paraview_json", "from_opacity",
           "preset", "preset_names", "matplotlib_names", "PRESETS", "TransferFunctionError",
           "default_tf", "load_tf", "DEFAULT_EXTINCTION", "default_unit_distance",
           "piecewise_value"]

#: Default extinction of the highest scalar, in optical depths per bounding-box diagonal.
DEFAULT_EXTINCTION = 24.0


@dataclass(frozen=True, eq=False)
class TransferFunction:
    """Piecewise-linear RGB + extinction transfer function.

    Parameters
    ----------
    s : array_like, shape (k,)
        Strictly increasing control-point scalars (k >= 1).
    rgb : array_like, shape (k, 3)
        Colours in [0, 1].
    tau : array_like, shape (k,)
        Extinction coefficients >= 0, per unit of ``extinction_unit`` length.
    name : str
    extinction_unit : str
        The length ``tau`` is measured in ("mesh unit" = one unit of the mesh coordinates).
    color_space : str
        As read from a preset (interpolation is always linear RGB).
    """

    s: np.ndarray
    rgb: np.ndarray
    tau: np.ndarray
    name: str = "custom"
    extinction_unit: str = "mesh unit"
    color_space: str = "RGB"

    def __post_init__(self):
        s = np.asarray(self.s, dtype=np.float64).reshape(-1)
        rgb = np.asarray(self.rgb, dtype=np.float64).reshape(-1, 3)
        tau = np.asarray(self.tau, dtype=np.float64).reshape(-1)
        if s.size == 0:
            raise TransferFunctionError("a transfer function needs at least one control point")
        if rgb.shape[0] != s.size or tau.size != s.size:
            raise TransferFunctionError(f"need one colour and one extinction per control point: "
                                        f"{s.size} points, {rgb.shape[0]} colours, {tau.size} extinctions")
        for nm, a in (("scalar", s), ("colour", rgb), ("extinction", tau)):
            if not np.all(np.isfinite(a)):
                raise TransferFunctionError(f"{nm} values must be finite")
        if np.any(np.diff(s) <= 0):
            j = int(np.flatnonzero(np.diff(s) <= 0)[0])
            raise TransferFunctionError(f"control points must increase strictly: s[{j}] = {s[j]} >= s[{j + 1}] = {s[j + 1]}")
        if np.any(rgb < 0) or np.any(rgb > 1):
            raise TransferFunctionError("colours must lie in [0, 1]")
        if np.any(tau < 0):
            raise TransferFunctionError("extinction must be >= 0")
        for nm, a in (("s", s), ("rgb", rgb), ("tau", tau)):
            a.setflags(write=False)
            object.__setattr__(self, nm, a)

    # ------------------------------------------------------------------ values
    @property
    def domain(self) -> tuple[float, float]:
        """(s_0, s_{k-1})."""
        return float(self.s[0]), float(self.s[-1])

    @property
    def key(self) -> str:
        """Content hash (control points, colours, extinctions): the table cache key."""
        h = hashlib.sha1()
        for a in (self.s, self.rgb, self.tau):
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()

    def __eq__(self, other):
        return isinstance(other, TransferFunction) and self.key == other.key

    def __hash__(self):
        return hash(self.key)

    def color(self, s) -> np.ndarray:
        """``(..., 3)`` float64 colour at scalars ``s`` (any shape)."""
        s = np.asarray(s, dtype=np.float64)
        return np.stack([np.interp(s, self.s, self.rgb[:, c]) for c in range(3)], axis=-1)

    def extinction(self, s) -> np.ndarray:
        """Extinction ``tau(s)`` (same shape as ``s``), float64."""
        return np.interp(np.asarray(s, dtype=np.float64), self.s, self.tau)

    def __call__(self, s):
        """``(rgb (..., 3), tau (...))`` at ``s``."""
        return self.color(s), self.extinction(s)

    def rgba(self, s, unit_length: float = 1.0) -> np.ndarray:
        """``(..., 4)``: colour and the opacity ``1 - exp(-tau * unit_length)`` (for plots)."""
        return np.concatenate([self.color(s), -np.expm1(-self.extinction(s) * unit_length)[..., None]], axis=-1)

    # --------------------------------------------------------------- variants
    def scaled(self, factor: float, unit: str | None = None) -> "TransferFunction":
        """Extinction multiplied by ``factor`` (e.g. to change its length unit)."""
        return TransferFunction(self.s, self.rgb, self.tau * float(factor), self.name,
                                unit or self.extinction_unit, self.color_space)

    def rescaled(self, smin: float, smax: float) -> "TransferFunction":
        """The same function stretched onto the scalar range ``[smin, smax]``."""
        if not smax > smin:
            raise TransferFunctionError(f"need smax > smin, got [{smin}, {smax}]")
        s0, s1 = self.domain
        u = (self.s - s0) / (s1 - s0) if s1 > s0 else np.zeros(1)
        return TransferFunction(smin + u * (smax - smin), self.rgb, self.tau, self.name,
                                self.extinction_unit, self.color_space)

    def with_extinction(self, s, tau) -> "TransferFunction":
        """Combine this colour map with a separate piecewise-linear extinction ``(s, tau)``;
        the control points become the union of both."""
        s2 = np.asarray(s, float)
        t2 = np.asarray(tau, float)
        allp = np.union1d(self.s, s2)
        return TransferFunction(allp, self.color(allp), np.interp(allp, s2, t2), self.name,
                                self.extinction_unit, self.color_space)

    def breakpoints(self) -> np.ndarray:
        """Control-point scalars (where the function may have a kink)."""
        return self.s


def opacity_to_extinction(alpha, reference_length: float):
    """``tau = -ln(1 - alpha) / reference_length``: the extinction that gives opacity ``alpha``
    over ``reference_length`` (``alpha = 1`` gives ``inf``; clip it first)."""
    a = np.asarray(alpha, dtype=np.float64)
    with np.errstate(divide="ignore"):
        return -np.log1p(-a) / float(reference_length)


def piecewise_value(points, x) -> np.ndarray:
    """vtkPiecewiseFunction's value at ``x`` for nodes ``points`` ``(k, 4)``: (x, value,
    midpoint, sharpness) each, the interval after a node shaped by its midpoint (where the
    value is half way, as a fraction of the interval) and sharpness (0 linear, above it a
    Hermite curve flattening at both ends, steepest at the midpoint; VTK 9 takes the curve at
    sharpness 1 too, not a step); constant outside the nodes."""
    p = np.asarray(points, np.float64).reshape(-1, 4)
    x = np.asarray(x, np.float64)
    out = np.interp(x, p[:, 0], p[:, 1])
    for j in range(p.shape[0] - 1):
        x1, v1, mid, sharp = p[j]
        x2, v2 = p[j + 1, :2]
        inside = (x >= x1) & (x <= x2) if j == p.shape[0] - 2 else (x >= x1) & (x < x2)
        if not np.any(inside) or not x2 > x1:
            continue
        t = (x[inside] - x1) / (x2 - x1)
        mid = min(max(mid, 1e-5), 1 - 1e-5)
        t = np.where(t < mid, 0.5 * t / mid, 0.5 + 0.5 * (t - mid) / (1 - mid))
        if sharp < 0.01:
            val = (1 - t) * v1 + t * v2
        else:
            e = 1.0 + 10.0 * sharp
            t = np.where(t < 0.5, 0.5 * (2 * t) ** e,
                         np.where(t > 0.5, 1.0 - 0.5 * (2 * (1 - t)) ** e, t))
            t2, t3 = t * t, t * t * t
            h1, h2 = 2 * t3 - 3 * t2 + 1, -2 * t3 + 3 * t2
            h3, h4 = t3 - 2 * t2 + t, t3 - t2
            slope = (1.0 - sharp) * (v2 - v1)
            val = h1 * v1 + h2 * v2 + h3 * slope + h4 * slope
            val = np.clip(val, min(v1, v2), max(v1, v2))
        out[inside] = val
    return out


#: Samples per interval of an opacity function whose midpoint or sharpness makes it non-linear.
OPACITY_SAMPLES = 64


def _opacity_nodes(op) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (x, opacity) of a piecewise-linear function equal to the vtkPiecewiseFunction
    ``op`` at them: the nodes themselves where every interval is linear (midpoint 0.5,
    sharpness 0), the midpoint added where only the midpoint moves (still linear on both
    sides), :data:`OPACITY_SAMPLES` samples per interval otherwise."""
    xs = [op[:1, 0]]
    for j in range(op.shape[0] - 1):
        x1, _, mid, sharp = op[j]
        x2 = op[j + 1, 0]
        if sharp < 0.01 and abs(mid - 0.5) > 1e-12 and x2 > x1:
            xs.append(np.array([x1 + mid * (x2 - x1), x2]))
        elif sharp >= 0.01 and x2 > x1:
            xs.append(x1 + (x2 - x1) * np.arange(1, OPACITY_SAMPLES + 1) / OPACITY_SAMPLES)
        else:
            xs.append(np.array([x2]))
    x = np.unique(np.concatenate(xs))
    return x, piecewise_value(op, x)


def _from_points(name, rgbpoints, opacity_points, extinction_scale, color_space,
                 unit_label="mesh unit"):
    from .colorspace import COLOR_SPACES, resample
    rp = np.asarray(rgbpoints, dtype=np.float64)
    if rp.size < 4 or rp.size % 4:
        raise TransferFunctionError(f"preset {name!r}: RGBPoints must be groups of 4 numbers (x, r, g, b)")
    rp = rp.reshape(-1, 4)
    if not np.all(np.isfinite(rp)):
        raise TransferFunctionError(f"preset {name!r}: RGBPoints must be finite numbers")
    # Merge repeated x (ParaView allows steps): nudge to keep strict increase.
    x = rp[:, 0].copy()
    for j in range(1, x.size):
        if x[j] <= x[j - 1]:
            x[j] = np.nextafter(x[j - 1], np.inf)
    space = {"lab": "Lab", "cielab": "CIELAB", "rgb": "RGB", "hsv": "HSV",
             "diverging": "Diverging", "step": "Step"}.get(str(color_space).lower())
    if space is None:
        raise TransferFunctionError(f"preset {name!r}: ColorSpace {color_space!r} is not one "
                                    f"of {', '.join(COLOR_SPACES)}")
    x, rgb_nodes = resample(x, np.clip(rp[:, 1:], 0, 1), space)
    if opacity_points is not None:
        op = np.asarray(opacity_points, dtype=np.float64)
        if op.size < 4 or op.size % 4:
            raise TransferFunctionError(f"preset {name!r}: Points must be groups of 4 numbers (x, o, mid, sharp)")
        op = op.reshape(-1, 4)
        if not np.all(np.isfinite(op)) or np.any(np.diff(op[:, 0]) < 0):
            raise TransferFunctionError(f"preset {name!r}: Points must be finite with "
                                        f"non-decreasing x")
        if np.any(op[:, 1] < 0) or np.any(op[:, 1] > 1):
            raise TransferFunctionError(f"preset {name!r}: opacities must lie in [0, 1]")
        ox, ov = _opacity_nodes(op)
        allx = np.union1d(x, ox)
        rgb = np.stack([np.interp(allx, x, rgb_nodes[:, c]) for c in range(3)], axis=1)
        tau = np.interp(allx, ox, ov) * extinction_scale
        x = allx
    else:
        rgb = rgb_nodes
        tau = np.full(x.size, float(extinction_scale))
    return TransferFunction(x, np.clip(rgb, 0, 1), tau, name, unit_label, str(color_space))


def from_paraview_json(path_or_text, name: str | None = None, *,
                       extinction_scale: float | None = None,
                       unit_distance: float | None = None) -> TransferFunction:
    """Read a ParaView colour-map preset.

    Parameters
    ----------
    path_or_text : str or Path
        A ``.json`` file or its text; a list of presets or a single preset object.
    name : str, optional
        Which preset of a list (default: the first).
    unit_distance : float, optional
        VTK's ScalarOpacityUnitDistance, in mesh units: the extinction is ``opacity /
        unit_distance`` (default 1, vtkVolumeProperty's default). Without ``"Points"`` the
        opacity is 1 everywhere.
    extinction_scale : float, optional
        The older spelling: ``tau = opacity * extinction_scale`` (= ``unit_distance =
        1 / extinction_scale``); not with ``unit_distance``.

    The map keeps the preset's scalar positions; :meth:`TransferFunction.rescaled` (or
    :func:`load_tf` in a render) stretches it onto a data range.
    """
    if extinction_scale is not None and unit_distance is not None:
        raise TransferFunctionError("give unit_distance or extinction_scale, not both")
    if unit_distance is not None:
        u = float(unit_distance)
        if not (np.isfinite(u) and u > 0):
            raise TransferFunctionError(f"unit distance must be positive, got {unit_distance!r}")
        scale, label = 1.0 / u, f"opacity / {u:g} mesh units (ScalarOpacityUnitDistance)"
    elif extinction_scale is not None:
        scale, label = float(extinction_scale), "mesh unit"
    else:
        scale, label = 1.0, "opacity / 1 mesh unit (ScalarOpacityUnitDistance)"
    p = Path(path_or_text) if not str(path_or_text).lstrip().startswith(("[", "{")) else None
    text = p.read_text() if p is not None else str(path_or_text)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise TransferFunctionError(f"{p or '<text>'}:{e.lineno}:{e.colno}: error: invalid JSON: {e.msg}") from None
    items = data if isinstance(data, list) else [data]
    items = [d for d in items if isinstance(d, dict) and "RGBPoints" in d]
    if not items:
        raise TransferFunctionError(f"{p or '<text>'}: no colour map with 'RGBPoints' found")
    if name is not None:
        sel = [d for d in items if d.get("Name") == name]
        if not sel:
            raise TransferFunctionError(f"no preset named {name!r}; available: {', '.join(str(d.get('Name')) for d in items)}")
        d = sel[0]
    else:
        d = items[0]
    return _from_points(str(d.get("Name", "preset")), d["RGBPoints"], d.get("Points"), scale,
                        str(d.get("ColorSpace", "RGB")), label)


def from_opacity(s, rgb, opacity, unit_distance: float = 1.0, name: str = "custom"
                 ) -> TransferFunction:
    """A transfer function as VTK's volume property gives it: colours ``rgb`` and opacities
    (in [0, 1]) at the scalars ``s``, with ScalarOpacityUnitDistance ``unit_distance``: the
    extinction is ``opacity / unit_distance``."""
    u = float(unit_distance)
    if not (np.isfinite(u) and u > 0):
        raise TransferFunctionError(f"unit distance must be positive, got {unit_distance!r}")
    a = np.asarray(opacity, np.float64)
    if np.any(a < 0) or np.any(a > 1):
        raise TransferFunctionError("opacities must lie in [0, 1]")
    return TransferFunction(s, rgb, a / u, name,
                            f"opacity / {u:g} mesh units (ScalarOpacityUnitDistance)")


def default_unit_distance(mesh) -> float:
    """ParaView's default ScalarOpacityUnitDistance for a data set: its bounds' diagonal
    divided by the cube root of its number of cells (an approximate cell length), 1 for a
    mesh of no extent."""
    from ..mesh.tetmesh import as_corner_bounds
    b = as_corner_bounds(mesh.bounds)
    diag = float(np.linalg.norm(b[1] - b[0]))
    n = max(int(mesh.n_cells), 1)
    return diag / n ** (1.0 / 3.0) if diag > 0 else 1.0


# Built-in presets on [0, 1]; colours from the published maps (ParaView's "Cool to Warm"
# end points by Moreland 2009, "Black-Body Radiation", grayscale, a rainbow, and viridis
# sampled from matplotlib at 9 points).
_PRESET_POINTS = {
    "grayscale": [0, 0, 0, 0, 1, 1, 1, 1],
    "cool to warm": [0, 0.23137254902, 0.298039215686, 0.752941176471,
                     0.5, 0.865, 0.865, 0.865,
                     1, 0.705882352941, 0.0156862745098, 0.149019607843],
    "black-body radiation": [0, 0, 0, 0, 0.4, 0.901960784314, 0, 0, 0.8, 0.901960784314, 0.901960784314, 0,
                             1, 1, 1, 1],
    "rainbow": [0, 0, 0, 1, 0.25, 0, 1, 1, 0.5, 0, 1, 0, 0.75, 1, 1, 0, 1, 1, 0, 0],
}


def _presets():
    return dict(_PRESET_POINTS)


#: celproj's own presets (matplotlib's colormaps are presets too: :func:`preset_names`).
PRESETS = ("grayscale", "cool to warm", "black-body radiation", "rainbow", "viridis")


def matplotlib_names() -> tuple:
    """Every colormap matplotlib registers, sorted case-insensitively (``_r`` reversed ones
    included); empty without matplotlib."""
    try:
        from matplotlib import colormaps
    except ImportError:      # matplotlib is a dependency; this only guards odd installs
        return ()
    return tuple(sorted(colormaps, key=lambda n: (n.lower(), n)))


def preset_names() -> tuple:
    """The names :func:`preset` takes: celproj's :data:`PRESETS` and matplotlib's colormaps."""
    own = set(PRESETS)
    return PRESETS + tuple(n for n in matplotlib_names() if n.lower() not in own)


def _matplotlib_points(name):
    """``[x, r, g, b, ...]`` of matplotlib's colormap ``name`` (exact case first, then
    case-insensitive), or None. A colormap is a table of N colours, entry i for [i/N,
    (i+1)/N); the nodes are the entries' centres (and the ends), so between centres the
    colour is linear where matplotlib steps (within one entry's difference)."""
    try:
        from matplotlib import colormaps
    except ImportError:
        return None
    names = {n.lower(): n for n in colormaps}
    key = name if name in colormaps else names.get(name.lower())
    if key is None:
        return None
    cm = colormaps[key]
    n = int(getattr(cm, "N", 256))
    u = np.concatenate([[0.0], (np.arange(n) + 0.5) / n, [1.0]])
    c = cm(np.concatenate([[0.0], (np.arange(n) + 0.5) / n, [1.0]]))[:, :3]
    return key, np.column_stack([u, c]).ravel().tolist()


def preset(name: str, domain=(0.0, 1.0), *, extinction=1.0, ramp: bool = False,
           unit_distance: float | None = None) -> TransferFunction:
    """A named colour map as a transfer function.

    Parameters
    ----------
    name : str
        One of :data:`PRESETS` (case-insensitive) or any matplotlib colormap
        (:func:`preset_names`; ``viridis`` is matplotlib's).
    domain : (smin, smax)
        Scalar range the map is stretched onto (use the mesh's ``scalar_range``).
    extinction : float
        Extinction per mesh unit: constant, or the maximum of a linear ramp.
    ramp : bool
        If True the extinction rises linearly from 0 at ``smin`` to ``extinction`` at ``smax``.
    unit_distance : float, optional
        VTK's meaning instead: the opacity is 1 (or the ramp from 0 to 1) and the extinction
        ``opacity / unit_distance``; ``extinction`` is then not used.
    """
    key = name.lower()
    pts = _presets()
    if key in pts and key != "viridis":
        points = pts[key]
    else:
        got = _matplotlib_points(name)
        if got is None:
            raise TransferFunctionError(f"unknown preset {name!r}; built-in: "
                                        f"{', '.join(PRESETS)}, or a matplotlib colormap "
                                        f"(celproj render --help lists them)")
        key, points = got
    label = "mesh unit"
    if unit_distance is not None:
        u = float(unit_distance)
        if not (np.isfinite(u) and u > 0):
            raise TransferFunctionError(f"unit distance must be positive, got {unit_distance!r}")
        extinction, label = 1.0 / u, f"opacity / {u:g} mesh units (ScalarOpacityUnitDistance)"
    tf = _from_points(key, points, [0, 0, 0.5, 0, 1, 1, 0.5, 0] if ramp else None, extinction,
                      "RGB", label)
    return tf.rescaled(*domain)


# ------------------------------------------------------------------ a render's transfer function
def default_tf(mesh):
    """The default transfer function: ParaView's "cool to warm" on the mesh's scalar range,
    extinction rising linearly from 0 to ``24 / diagonal`` (``DEFAULT_EXTINCTION``: the
    highest scalar is 24 optical depths along the bounding box's diagonal, so thin structures
    show and low values stay clear)."""
    from ..mesh.tetmesh import as_corner_bounds
    lo, hi = data_range(mesh)
    b = as_corner_bounds(mesh.bounds)
    diag = float(np.linalg.norm(b[1] - b[0])) or 1.0
    return preset("cool to warm", (lo, hi), extinction=DEFAULT_EXTINCTION / diag, ramp=True)


def data_range(mesh) -> tuple:
    """The rendered scalar's (min, max), widened by 0.5 either side when it is constant."""
    lo, hi = mesh.scalar_range
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5
    return float(lo), float(hi)


def _range_option(scalar_range):
    try:
        lo, hi = (float(v) for v in scalar_range)
    except (TypeError, ValueError):
        raise RenderError(f"scalar range wants (min, max), got {scalar_range!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise RenderError(f"scalar range wants finite min < max, got ({lo:g}, {hi:g})")
    return lo, hi


def load_tf(tf, mesh, *, scalar_range=None, unit_distance=None):
    """A TransferFunction from None (default), a preset name (celproj's or matplotlib's), a
    ParaView JSON file or text, or a TransferFunction.

    Named and JSON maps are rescaled onto ``scalar_range`` (default: the data range, as
    ParaView rescales a preset it applies). ``unit_distance`` is VTK's
    ScalarOpacityUnitDistance (mesh units): the extinction is ``opacity / unit_distance``;
    for a JSON map its default is ParaView's (:func:`default_unit_distance`); a named map
    without it keeps celproj's default opacity ramp (``DEFAULT_EXTINCTION`` optical depths
    along the diagonal at the top of the range). A TransferFunction is used as it is, or
    rescaled onto ``scalar_range``; it has its extinction already, so ``unit_distance`` is
    an error with it. None with neither option: None (the model's default).
    """
    rng = _range_option(scalar_range) if scalar_range is not None else None
    if unit_distance is not None:
        try:
            u = float(unit_distance)
        except (TypeError, ValueError):
            u = float("nan")
        if not (np.isfinite(u) and u > 0):
            raise RenderError(f"unit distance must be a positive length, got {unit_distance!r}")
        unit_distance = u
    if tf is None:
        if rng is None and unit_distance is None:
            return None
        tf = "cool to warm"
    if isinstance(tf, TransferFunction):
        if unit_distance is not None:
            raise RenderError("unit distance applies to a named or ParaView JSON map; a "
                              "TransferFunction has its extinction already (use "
                              "celproj.optics.transfer.from_opacity)")
        return tf.rescaled(*rng) if rng is not None else tf
    if not isinstance(tf, str):
        raise RenderError(f"--tf wants a preset name or a JSON file, got {tf!r}")
    lo, hi = rng if rng is not None else data_range(mesh)
    if tf.lstrip()[:1] not in ("[", "{") and not Path(tf).is_file():
        try:
            if unit_distance is not None:
                return preset(tf, (lo, hi), ramp=True, unit_distance=unit_distance)
            from ..mesh.tetmesh import as_corner_bounds
            b = as_corner_bounds(mesh.bounds)
            diag = float(np.linalg.norm(b[1] - b[0])) or 1.0
            return preset(tf, (lo, hi), extinction=DEFAULT_EXTINCTION / diag, ramp=True)
        except TransferFunctionError:
            raise RenderError(f"--tf {tf!r}: not a preset ({', '.join(PRESETS)} or a "
                              f"matplotlib colormap, listed by --help) and no such file") from None
    # A file is read as a file (its text is never taken for a path); JSON text as JSON.
    is_file = Path(tf).is_file()
    u = unit_distance if unit_distance is not None else default_unit_distance(mesh)
    try:
        got = from_paraview_json(Path(tf) if is_file else tf, unit_distance=u)
    except (OSError, TransferFunctionError, ValueError, KeyError, TypeError) as exc:
        raise RenderError(f"--tf {tf!r}: not a preset ({', '.join(PRESETS)} or a matplotlib "
                          f"colormap) and not a readable ParaView JSON colour map: {exc}") from None
    return got.rescaled(lo, hi)
