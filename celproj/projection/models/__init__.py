"""Optical models of the cell-projection renderer, one small module each.

A model module describes *what* a scene needs from the pipeline; the paths
(:mod:`celproj.projection.paths`) decide *how* their hardware does it. Each module registers a factory
with :func:`register`; the factory gets the render's :class:`ModelRequest` and returns a
:class:`ModelSetup`. ``celproj.render`` and the ``--model`` option find models by name
through :func:`model_setup`. docs/cell_projection.md, "How to add a model", walks through it.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from gpuemu import gl

__all__ = ["Blend", "TableStage", "ModelRequest", "ModelSetup", "register", "model_setup",
           "model_names", "no_options", "OVER", "ADD", "MULTIPLY", "MAX"]


@dataclass(frozen=True)
class Blend:
    """Blend state: ``BlendFunc(src, dst)`` and ``BlendEquation(equation)``; ``enabled``
    False leaves blending off (the fragment replaces the pixel)."""

    src: int = gl.ONE
    dst: int = gl.ZERO
    equation: int = gl.FUNC_ADD
    enabled: bool = True

    def describe(self) -> str:
        if not self.enabled:
            return "off"
        eq = gl.name(self.equation)
        if self.equation in (gl.MAX, gl.MIN):
            return eq
        return f"{eq}({_factor(self.src)}, {_factor(self.dst)})"


def _factor(f: int) -> str:
    # ZERO and ONE share their values with other enums (ONE == CURRENT_BIT), so gl.name
    # cannot name them.
    return {gl.ZERO: "ZERO", gl.ONE: "ONE"}.get(f) or gl.name(f)


@dataclass(frozen=True)
class TableStage:
    """A model's fragment stage as data: the slides' stage reading a table, optionally times
    the interpolated primary colour. Each path builds its own version of it
    (:meth:`celproj.projection.paths.geforce3.GeForce3Path.table_stage` and the others), so a
    model names what it needs and imports no path.

    Attributes
    ----------
    texels : callable (setup, res) -> float32 (depth, n_s, n_s, 4), or None
        The table the hardware paths upload; None: the standard table of the model's segment
        (:func:`celproj.projection.paths.table_texels`).
    modulate : bool
        Multiply the table colour by the primary colour (lighting, depth cueing): the
        ``cellproj_modulate_*`` combiners / ATI shader, and the float path's product.
    exact_segment : callable (sf, sb, l) -> float64 (..., 4), or None
        The float path's per-fragment value (default ``setup.segment_rgba``).
    """

    texels: Callable | None = None
    modulate: bool = False
    exact_segment: Callable | None = None


#: Back-to-front "over" with associated (premultiplied) colour.
OVER = Blend(gl.ONE, gl.ONE_MINUS_SRC_ALPHA)
#: Commutative sum (emission only).
ADD = Blend(gl.ONE, gl.ONE)
#: Commutative attenuation ``dst * (1 - alpha)`` (absorption only).
MULTIPLY = Blend(gl.ZERO, gl.ONE_MINUS_SRC_ALPHA)
#: EXT_blend_minmax MAX (maximum intensity projection); the factors are ignored.
MAX = Blend(gl.ONE, gl.ONE, gl.MAX)


@dataclass
class ModelRequest:
    """What the user asked for, as a model factory sees it.

    Attributes
    ----------
    tf : celproj.optics.transfer.TransferFunction or None
        Transfer function on the mesh's scalar (None when the user gave none: a model that
        needs one picks a default with :attr:`default_tf`).
    iso : tuple of float
        ``--iso`` values (empty if none).
    lights : list of ((3,), (3,))
        Directional lights (unit direction towards the light in model coordinates, colour).
    path : str
        ``"geforce3"``, ``"radeon8500"`` or ``"float"``.
    scalar_range : (float, float)
        The mesh's scalar range.
    options : dict
        Any further model options (``celproj.render(..., model_options={...})``).
    bounds : float64 (2, 3) or None
        The mesh's bounding box (min, max corners).
    edge_fix : bool
        Whether the render uses the edge-artifact fix (``--edge-fix on``).
    default_tf : callable () -> TransferFunction
        The renderer's default transfer function for this mesh.
    origin : float64 (3,) or None
        The origin the vertex arrays are relative to (``celproj.projection.attributes.recentre_origin``);
        program parameters that hold model-space points subtract it (None: 0).
    """

    tf: object = None
    iso: tuple = ()
    lights: list = field(default_factory=list)
    path: str = "geforce3"
    scalar_range: tuple = (0.0, 1.0)
    options: dict = field(default_factory=dict)
    default_tf: Callable | None = None
    bounds: object = None
    edge_fix: bool = False
    origin: object = None

    def transfer_function(self):
        return self.tf if self.tf is not None else self.default_tf()


@dataclass
class ModelSetup:
    """Everything the renderer and the paths need to know about an optical model.

    Attributes
    ----------
    name : str
        Short name (``"ea"``, ``"emission"``...), as in ``--model``.
    optical : celproj.optics.optical.OpticalModel or None
        The model whose segment integral the table holds (None: no table).
    tf : TransferFunction or None
        The transfer function the table integrates.
    vertex_program : str
        Shipped program name (``gpuemu.programs.read``), e.g. ``"weiler2002/cellproj.vp"``.
    vertex_program_text : str or None
        Generated program text instead of a shipped one (e.g. a lighting block for any number
        of lights); wins over ``vertex_program``.
    parameters : dict int -> (4,) floats
        Program parameters beyond the ones of ``celproj.projection.attributes.program_parameters``.
    table : {"3d", "2d", None}
        Pre-integration table: 3D in (s_back, s_front, l/D); 2D in (s_back, s_front) only,
        stored as a 3D texture of depth 1 so the same texture-shader stage reads it (the
        length coordinate then clamps onto the one slice); None: no table.
    table_format : int
        Internal format of the table texture on the hardware paths (``gl.RGBA8``).
    segment : callable (sf, sb, l) -> float64 (..., 4), or None
        The RGBA of a ray segment (front scalar, back scalar in the TF's units, length in mesh
        units): fills the table, and the float path evaluates it per fragment instead of the
        table. Default: :func:`celproj.optics.optical.segment_integral` of ``optical``.
    blend : Blend
    sort : bool
        Whether cells are drawn in visibility order (non-commutative blending).
    depth_test : bool
        Whether a depth buffer is allocated and tested (LESS, writes on).
    clear_color : (4,) floats
        The framebuffer's clear colour (absorption only clears to white).
    alpha_test : (func, ref) or None
        ``AlphaFunc(func, ref)`` + ``Enable(ALPHA_TEST)`` (e.g. ``(gl.GREATER, 0.5)`` for
        opaque isosurfaces); None: no alpha test.
    stage : TableStage or None
        A model-specific fragment stage described as data (isosurfaces, depth cueing); each
        path builds it. None: the path's standard cell-projection stage.
    shader : callable (path, setup, resources, ctx) -> fragment configuration, or None
        A fragment stage the model builds itself (a model outside celproj with a stage no
        :class:`TableStage` describes); wins over ``stage``.
    reference_options : dict
        Extra keyword arguments of :func:`celproj.reference.render_reference` for
        ``--path reference`` (e.g. ``depth_reference``, ``depth_cue_sampling``,
        ``mip_mode``), so the reference computes the model's own definition.
    left_out : list of str
        What this model does not compile or allocate, for ``--json``.
    notes : list of str
        Anything the user should know (table values clamped, ...), for ``--json``.
    """

    name: str
    optical: object = None
    tf: object = None
    vertex_program: str = "weiler2002/cellproj.vp"
    vertex_program_text: str | None = None
    parameters: dict = field(default_factory=dict)
    table: str | None = "3d"
    table_format: int = gl.RGBA8
    segment: Callable | None = None
    blend: Blend = OVER
    sort: bool = True
    depth_test: bool = False
    clear_color: tuple = (0.0, 0.0, 0.0, 0.0)
    alpha_test: tuple | None = None
    stage: TableStage | None = None
    shader: Callable | None = None
    reference_options: dict = field(default_factory=dict)
    left_out: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    def segment_rgba(self, sf, sb, l) -> np.ndarray:
        """RGBA (float64) of segments: ``segment`` or the optical model's integral."""
        if self.segment is not None:
            return self.segment(sf, sb, l)
        from ...optics.optical import segment_integral
        return segment_integral(self.tf, sf, sb, l, self.optical)


def no_options(req: ModelRequest, name: str) -> None:
    """Raise ValueError if ``req.options`` is not empty (for models without options: a
    misspelt ``--model-option`` must not be ignored silently)."""
    if req.options:
        raise ValueError(f"model {name} has no options (got {', '.join(sorted(req.options))})")


_REGISTRY: dict[str, Callable] = {}
_ALIASES: dict[str, str] = {}
#: Modules imported on first use; a new model module adds its name here or calls register()
#: from anywhere before rendering.
BUILTIN_MODULES = ("ea", "emission", "absorption", "mip", "iso", "depthcue")
_loaded = False


def register(name: str, factory: Callable, aliases=()) -> None:
    """Register ``factory(request: ModelRequest) -> ModelSetup`` under ``name``."""
    _REGISTRY[name] = factory
    for a in aliases:
        _ALIASES[a] = name


def _load_builtins() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for mod in BUILTIN_MODULES:
        try:
            importlib.import_module(f"{__name__}.{mod}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{mod}":
                raise


def model_names() -> list[str]:
    """Registered model names."""
    _load_builtins()
    return sorted(_REGISTRY)


def model_setup(name: str, request: ModelRequest) -> ModelSetup:
    """The :class:`ModelSetup` of model ``name`` for ``request``."""
    _load_builtins()
    key = _ALIASES.get(name, name)
    if key not in _REGISTRY:
        raise ValueError(f"unknown model {name!r}; models: {', '.join(model_names())}")
    return _REGISTRY[key](request)
