"""gpuemu: a faithful emulator of the 2002 programmable graphics pipeline.

Layers: program text -> checked IR -> executors (a vectorised NumPy interpreter and a
Numba-compiled straight-line kernel, bit-identical in float32). ``gpuemu`` never imports
``celproj``.

Public API: :class:`Context` (the GL context, GL-named entry points; enumerants in
:mod:`gpuemu.gl`), :func:`load` (any program text, dispatching on its header),
:class:`ProgramError` and :class:`Diagnostic`, and the language packages :mod:`gpuemu.vp`,
:mod:`gpuemu.ts`, :mod:`gpuemu.rc`, :mod:`gpuemu.afs`, :mod:`gpuemu.arbfp` (with :mod:`gpuemu.gl`
and :mod:`gpuemu.programs`, reachable as attributes after a plain ``import gpuemu``).
"""
from __future__ import annotations

from .diagnostics import Diagnostic, ProgramError
from .loader import load, load_file

__version__ = "0.1.0"

__all__ = ["Context", "Diagnostic", "ProgramError", "load", "load_file", "__version__"]

#: Subpackages reachable as ``gpuemu.<name>`` without importing them first; each is imported
#: on first use, like the Context (the fragment languages pull in Numba).
LAZY_SUBMODULES = ("vp", "ts", "rc", "afs", "arbfp", "gl", "programs")


def __getattr__(name):
    # The context pulls in the whole pipeline (Numba, OpenImageIO); import it on first use so
    # that `import gpuemu` stays cheap for the assemblers and the command line.
    if name == "Context":
        from .context import Context
        return Context
    if name in LAZY_SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'gpuemu' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | {"Context", *LAZY_SUBMODULES})
