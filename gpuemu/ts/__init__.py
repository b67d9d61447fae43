"""NV_texture_shader / NV_texture_shader2: texture shader configurations and their executors.

>>> from gpuemu import ts
>>> shader = ts.assemble("!!TS1.0 texture_3d(); dot_product_3d_1of3(tex0); "
...                      "dot_product_3d_2of3(tex0); dot_product_3d_3of3(tex0);")
>>> [st.operation for st in shader.stages]
['TEXTURE_3D', 'DOT_PRODUCT', 'DOT_PRODUCT', 'DOT_PRODUCT_TEXTURE_3D']
>>> res = shader.run(texcoords, textures, engine="numba")     # doctest: +SKIP
>>> res.rgba[3].shape                                          # doctest: +SKIP
(N, 4)

Layers, one file each: ``lexer`` and ``parser`` (``!!TS1.0`` text to :mod:`ir`, with nvparse's
checks and the TexEnv INVALID_OPERATION rules), ``formatter`` (IR back to text),
``consistency`` (stage consistency for the bound textures), ``plan`` (what each stage computes),
``ops`` (per-operation float32 arithmetic), ``interpreter`` (NumPy), ``compiler`` (Numba kernel
specialised by the configuration), ``program`` (:class:`TextureShader`). The Weiler et al.
2002 minimum texture is the application's: :mod:`celproj.projection.mintex`.
"""
from __future__ import annotations

from ..diagnostics import ProgramError
from . import ir
from .formatter import format_program
from .parser import parse
from .program import TextureShader, TextureShaderResult

__all__ = ["assemble", "parse", "format_program", "TextureShader", "TextureShaderResult",
           "ProgramError", "ir"]


def assemble(text: str, source: str = "<string>", *, nvparse_bugs: bool = False,
             depth_range=(0.0, 1.0)) -> TextureShader:
    """Parse and check a ``!!TS1.0`` text.

    Parameters
    ----------
    text : str
    source : str
        Name for messages.
    nvparse_bugs : bool
        False (default): the statements do what they were meant to. True: reproduce nvparse's
        documented bugs (``dot_product_3d_3of3`` sets DOT_PRODUCT_TEXTURE_2D; the const-eye
        macros set CONST_EYE to (0,0,0)). See docs/texture_shader.md.

    Raises
    ------
    gpuemu.ProgramError
        With every diagnostic found (line, column, message).
    """
    return TextureShader(parse(text, source, nvparse_bugs=nvparse_bugs), depth_range)
