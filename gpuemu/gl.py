"""OpenGL enumerants of the emulated subset: GL 1.0-1.4 and the extensions of 2002.

Use them as ``gl.TRIANGLES``, ``gl.VERTEX_PROGRAM_NV`` (PyOpenGL spelling without the ``GL_``
prefix); the values are the registry's. ``gl.name(value)`` gives a name back for messages.
"""

from __future__ import annotations

# The tables, in the registry's order: GL 1.0-1.4, then the extensions (``name`` gives the
# first name of a value in this order).
from ._gl_core import *  # noqa: E402,F401,F403
from ._gl_ext import *  # noqa: E402,F401,F403


_NAMES: dict[int, str] = {}
for _k, _v in list(globals().items()):
    if _k.isupper() and isinstance(_v, int) and not _k.startswith("_"):
        _NAMES.setdefault(_v, _k)


def name(value: int) -> str:
    """The first enumerant name with this value, or its hex form."""
    return _NAMES.get(value, f"0x{value:04X}")
