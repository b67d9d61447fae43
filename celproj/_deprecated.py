"""The module names celproj had before it was laid out by part, kept for one release.

``import celproj.readers`` (and every other name in :data:`MOVED`, with its submodules) still
works: it warns with DeprecationWarning and gives a module object whose attributes are the new
module's (each access warns too). A meta path finder, installed by ``celproj/__init__.py``,
answers for the old names; no file is left at the old place.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings

__all__ = ["MOVED", "install"]

#: Old module -> new module (a package maps its submodules too).
MOVED = {
    "celproj.readers": "celproj.mesh.readers",
    "celproj.generators": "celproj.mesh.generators",
    "celproj.validate": "celproj.mesh.validate",
    "celproj.connectivity": "celproj.mesh.connectivity",
    "celproj.transfer": "celproj.optics.transfer",
    "celproj.optical": "celproj.optics.optical",
    "celproj.preintegration": "celproj.optics.preintegration",
    "celproj.attributes": "celproj.projection.attributes",
    "celproj.ordering": "celproj.projection.ordering",
    "celproj.edges": "celproj.projection.edges",
    "celproj.camera": "celproj.projection.camera",
    "celproj.paths": "celproj.projection.paths",
    "celproj.models": "celproj.projection.models",
    "celproj.render": "celproj.projection.renderer",
    "celproj.debug_pixel": "celproj.cli.debug_pixel",
    "celproj.reports.cli": "celproj.cli.report",
}


def new_name(old: str) -> str | None:
    """The module that ``old`` (a name of :data:`MOVED` or a submodule of one) is now."""
    for prefix, target in MOVED.items():
        if old == prefix:
            return target
        if old.startswith(prefix + "."):
            return target + old[len(prefix):]
    return None


def _warn(old: str, new: str, what: str = "") -> None:
    warnings.warn(f"{old}{what} is deprecated: use {new}{what} (the old name goes in the next "
                  f"release)", DeprecationWarning, stacklevel=3)


class _Alias(types.ModuleType):
    """The old module name: every attribute is the new module's, with a warning."""

    def __init__(self, old: str, target: types.ModuleType) -> None:
        super().__init__(old, f"Deprecated alias of {target.__name__}.")
        object.__setattr__(self, "_target", target)

    def __getattr__(self, name):
        target = object.__getattribute__(self, "_target")
        if name.startswith("__") and name.endswith("__"):
            return getattr(target, name)
        _warn(self.__name__, target.__name__, "." + name)
        return getattr(target, name)

    def __dir__(self):
        return dir(object.__getattribute__(self, "_target"))

    def __call__(self, *args, **kwargs):
        # ``celproj.render`` is the render function; once ``import celproj.render`` has bound
        # the name to this module, calling it still renders.
        return object.__getattribute__(self, "_target").render(*args, **kwargs)


class _Loader(importlib.abc.Loader):
    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec):
        _warn(spec.name, self.new)
        return _Alias(spec.name, importlib.import_module(self.new))

    def exec_module(self, module) -> None:
        pass


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        new = new_name(fullname)
        if new is None:
            return None
        spec = importlib.machinery.ModuleSpec(fullname, _Loader(new), is_package=True)
        spec.submodule_search_locations = []
        return spec


_FINDER = _Finder()


def install() -> None:
    """Answer imports of the old names (once per process)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _FINDER)
