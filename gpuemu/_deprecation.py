"""Deprecated names kept for one release: a module's ``__getattr__`` that warns."""
from __future__ import annotations

import importlib
import warnings


def renamed(module: str, names: dict):
    """A module ``__getattr__`` for ``names`` (old name -> ``"package.module:new_name"``):
    each access warns with DeprecationWarning and returns the new object."""

    def __getattr__(name):
        target = names.get(name)
        if target is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        mod, _, new = target.partition(":")
        warnings.warn(f"{module}.{name} is deprecated; use {mod}.{new}", DeprecationWarning,
                      stacklevel=2)
        return getattr(importlib.import_module(mod), new)

    return __getattr__
