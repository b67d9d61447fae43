"""celproj: Weiler, Kraus & Ertl's view-independent cell projection of tetrahedral meshes with
pre-integrated transfer functions, run through the emulated 2002 pipeline of :mod:`gpuemu`.

Laid out by part (docs/architecture.md, "celproj"):

* :mod:`celproj.mesh`: the mesh, readers, generators, validation, connectivity;
* :mod:`celproj.optics`: transfer functions, optical models, pre-integration;
* :mod:`celproj.projection`: the cell projection (vertex attributes, visibility ordering, the
  edge fix, cameras, the minimum texture, the hardware paths, the models, the renderer);
* :mod:`celproj.raycast`: the multi-pass ray caster on the emulated GL;
* :mod:`celproj.reference`: the exact float64 ray caster;
* :mod:`celproj.reports`: error against time, stability;
* :mod:`celproj.cli`: the command line; :mod:`celproj.errors`: every error and warning.

``celproj.render(mesh, ...)`` renders (:func:`celproj.projection.renderer.render`); it, the
:class:`Renderer` and :class:`RenderResult` are imported lazily. The module names of the
earlier flat layout (``celproj.mesh.readers``, ``celproj.render``, ...) still import, with a
DeprecationWarning, for one release (:mod:`celproj._deprecated`).
"""
from __future__ import annotations

from . import _deprecated

__version__ = "0.1.0"

__all__ = ["__version__", "render", "Renderer", "RenderResult"]

_deprecated.install()


def __getattr__(name):
    if name in ("render", "Renderer", "RenderResult"):
        import importlib

        mod = importlib.import_module(f"{__name__}.projection.renderer")
        for k in ("render", "Renderer", "RenderResult"):
            globals()[k] = getattr(mod, k)
        return globals()[name]
    raise AttributeError(f"module 'celproj' has no attribute {name!r}")
