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
``[x, r, g, b, ...]`` and optionally ``"Points"`` ``[x, opacity, midpoint, sharpness, ...]``)
are read by :func:`from_paraview_json`; ``"ColorSpace"`` other than ``"RGB"`` is recorded but
colours are interpolated linearly in RGB (documented approximation), and midpoint/sharpness
other than (0.5, 0) are ignored.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RenderError, TransferFunctionError

__all__ = ["TransferFunction", "opacity_to_extinction", "from_paraview_json", "preset", "PRESETS",
           "TransferFunctionError", "default_tf", "load_tf", "DEFAULT_EXTINCTION"]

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


def _from_points(name, rgbpoints, opacity_points, extinction_scale, color_space):
    rp = np.asarray(rgbpoints, dtype=np.float64)
    if rp.size < 4 or rp.size % 4:
        raise TransferFunctionError(f"preset {name!r}: RGBPoints must be groups of 4 numbers (x, r, g, b)")
    rp = rp.reshape(-1, 4)
    # Merge repeated x (ParaView allows steps): nudge to keep strict increase.
    x = rp[:, 0].copy()
    for j in range(1, x.size):
        if x[j] <= x[j - 1]:
            x[j] = np.nextafter(x[j - 1], np.inf)
    if opacity_points is not None:
        op = np.asarray(opacity_points, dtype=np.float64)
        if op.size % 4:
            raise TransferFunctionError(f"preset {name!r}: Points must be groups of 4 numbers (x, o, mid, sharp)")
        op = op.reshape(-1, 4)
        allx = np.union1d(x, op[:, 0])
        rgb = np.stack([np.interp(allx, x, rp[:, c]) for c in (1, 2, 3)], axis=1)
        tau = np.interp(allx, op[:, 0], op[:, 1]) * extinction_scale
        x = allx
    else:
        rgb = rp[:, 1:]
        tau = np.full(x.size, float(extinction_scale))
    return TransferFunction(x, np.clip(rgb, 0, 1), tau, name, "mesh unit", color_space)


def from_paraview_json(path_or_text, name: str | None = None, *, extinction_scale: float = 1.0) -> TransferFunction:
    """Read a ParaView colour-map preset.

    Parameters
    ----------
    path_or_text : str or Path
        A ``.json`` file or its text; a list of presets or a single preset object.
    name : str, optional
        Which preset of a list (default: the first).
    extinction_scale : float
        ``tau = opacity * extinction_scale`` per mesh unit for the preset's ``"Points"``
        opacity (linear, so the function stays piecewise linear); without ``"Points"`` the
        extinction is constant ``extinction_scale``.
    """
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
    return _from_points(str(d.get("Name", "preset")), d["RGBPoints"], d.get("Points"), extinction_scale,
                        str(d.get("ColorSpace", "RGB")))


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


def _viridis_points():
    try:
        from matplotlib import colormaps
        cm = colormaps["viridis"]
        u = np.linspace(0, 1, 9)
        c = cm(u)[:, :3]
        return np.column_stack([u, c]).ravel().tolist()
    except Exception:  # matplotlib is a dependency; this only guards odd installs
        return [0, 0.267, 0.005, 0.329, 0.5, 0.128, 0.567, 0.551, 1, 0.993, 0.906, 0.144]


def _presets():
    d = dict(_PRESET_POINTS)
    d["viridis"] = _viridis_points()
    return d


PRESETS = ("grayscale", "cool to warm", "black-body radiation", "rainbow", "viridis")


def preset(name: str, domain=(0.0, 1.0), *, extinction=1.0, ramp: bool = False) -> TransferFunction:
    """A built-in colour map as a transfer function.

    Parameters
    ----------
    name : str
        One of :data:`PRESETS` (case-insensitive).
    domain : (smin, smax)
        Scalar range the map is stretched onto (use the mesh's ``scalar_range``).
    extinction : float
        Extinction per mesh unit: constant, or the maximum of a linear ramp.
    ramp : bool
        If True the extinction rises linearly from 0 at ``smin`` to ``extinction`` at ``smax``.
    """
    key = name.lower()
    pts = _presets()
    if key not in pts:
        raise TransferFunctionError(f"unknown preset {name!r}; built-in: {', '.join(PRESETS)}")
    tf = _from_points(key, pts[key], [0, 0, 0.5, 0, 1, 1, 0.5, 0] if ramp else None, extinction, "RGB")
    return tf.rescaled(*domain)


# ------------------------------------------------------------------ a render's transfer function
def default_tf(mesh):
    """The default transfer function: ParaView's "cool to warm" on the mesh's scalar range,
    extinction rising linearly from 0 to ``24 / diagonal`` (``DEFAULT_EXTINCTION``: the
    highest scalar is 24 optical depths along the bounding box's diagonal, so thin structures
    show and low values stay clear)."""
    lo, hi = mesh.scalar_range
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5
    b = np.asarray(mesh.bounds, np.float64).reshape(2, 3)
    diag = float(np.linalg.norm(b[1] - b[0])) or 1.0
    return preset("cool to warm", (lo, hi), extinction=DEFAULT_EXTINCTION / diag, ramp=True)


def load_tf(tf, mesh):
    """A TransferFunction from None (default), a preset name, a ParaView JSON file or text,
    or a TransferFunction."""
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
