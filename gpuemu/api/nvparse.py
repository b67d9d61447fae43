"""The text forms as GL calls: nvparse's road from ``!!RC1.0`` / ``!!TS1.0`` (and
``!!ATIfs1.0``) to the extensions' entry points, and back from the GL state to text.

In 2002 nvparse turned a text into the GL calls of its extension and issued them on the
current context; :func:`nvparse` does that on a :class:`gpuemu.Context`::

    from gpuemu.api import nvparse
    nvparse(ctx, programs.read("weiler2002/cellproj_geforce3.ts"))
    nvparse(ctx, programs.read("weiler2002/cellproj_geforce3.rc"))
    ctx.Enable(gl.TEXTURE_SHADER_NV); ctx.Enable(gl.REGISTER_COMBINERS_NV)

:func:`calls_of` gives the call sequence itself (``str(call)`` is its C form), so a text can
be ported to C call for call; :func:`state_text` writes the configuration that the calls built
back as its text form (the debugger shows it).
"""
from __future__ import annotations

from ..loader import language_of, load
from ._common import Call
from . import ati_fragment_shader, register_combiners, texture_shader

__all__ = ["nvparse", "calls_of", "program_calls", "state_text", "text_form"]


def program_calls(header: str, program, *, restore_unit: int | None = 0,
                  defaults: bool = True) -> list:
    """The call sequence of a parsed program of language ``header`` (``"!!RC1.0"``,
    ``"!!TS1.0"`` or ``"!!ATIfs1.0"``; the ATI one between Begin/EndFragmentShaderATI).
    ``restore_unit`` and ``defaults``: see :func:`gpuemu.api.texture_shader.program_calls`."""
    if header == "!!RC1.0":
        return register_combiners.program_calls(program)
    if header == "!!TS1.0":
        return texture_shader.program_calls(program, restore_unit=restore_unit,
                                            defaults=defaults)
    if header == "!!ATIfs1.0":
        if any(b.kind != "literal" for b in program.constants):
            raise ValueError("program.env / program.local constants have no "
                             "ATI_fragment_shader call: load the text with "
                             "ProgramStringARB(TEXT_FRAGMENT_SHADER_ATI, ...)")
        return ([Call("BeginFragmentShaderATI", ())]
                + ati_fragment_shader.program_calls(program)
                + [Call("EndFragmentShaderATI", ())])
    raise ValueError(f"{header} has no extension calls (the fragment texts are !!RC1.0, "
                     "!!TS1.0 and !!ATIfs1.0)")


def calls_of(text: str, source: str = "<string>", *, defaults: bool = True) -> list:
    """The GL calls that load the program ``text`` (parsed and checked first).

    Raises
    ------
    gpuemu.ProgramError
        The text's diagnostics.
    ValueError
        A text without fragment-extension calls, or one they cannot express.
    """
    header = language_of(text)
    obj = load(text, source)
    return program_calls(header, obj.program, defaults=defaults)


def nvparse(ctx, text: str, source: str = "<string>") -> None:
    """Parse ``text`` and issue its calls on ``ctx``, as nvparse did.

    ``!!TS1.0`` sets the texture shader state of units 0..3 (every parameter) and leaves the
    active texture unit as it was; ``!!RC1.0`` sets the combiner state; ``!!ATIfs1.0``
    defines the bound ATI fragment shader. GL errors the calls raise are recorded on
    ``ctx`` as for any call.

    Raises
    ------
    gpuemu.ProgramError
        A text error: no call is issued.
    """
    header = language_of(text)
    obj = load(text, source)
    for call in program_calls(header, obj.program, restore_unit=ctx.active_texture):
        call.issue(ctx)


def _state_objects(config) -> dict:
    """The language objects of a fragment configuration: ``{"ts": .., "rc": .., "afs": ..}``."""
    out = {}
    for key, attr in (("ts", "ts"), ("rc", "rc")):
        if getattr(config, attr, None) is not None:
            out[key] = getattr(config, attr)
    prog = getattr(config, "program", None)
    if type(prog).__name__ == "AtiFragmentShader":
        out["afs"] = prog
    elif type(config).__name__ == "AtiFragmentShader":
        out["afs"] = config
    return out


def text_form(obj, source: str):
    """``obj`` (a TextureShader, RegisterCombiners or AtiFragmentShader) with its text: the
    object itself if it came from a text, else an equal one read back from its formatted
    text under the name ``source`` (its IR then has the positions a debugger shows).

    Raises
    ------
    ValueError
        State that the text form cannot express (a lone DOT_PRODUCT stage, ...).
    """
    prog = obj.program
    if prog.text:
        return obj
    from .. import afs, rc, ts
    if isinstance(obj, ts.TextureShader):
        text = ts.format_program(_texture_shader_for_text(prog))
        return ts.TextureShader(ts.parse(text, source), obj.depth_range)
    if isinstance(obj, rc.RegisterCombiners):
        return rc.RegisterCombiners(rc.parse(rc.format_program(prog), source))
    if isinstance(obj, afs.AtiFragmentShader):
        return afs.AtiFragmentShader(afs.parse(afs.format_program(prog), source))
    raise TypeError(f"no text form for {type(obj).__name__}")


def _texture_shader_for_text(program):
    """The program with the parameters that no operation reads set to their initial values
    (they do not change a result, and the text form cannot write them)."""
    from ..ts import ir
    reads = {"cull_modes": {"CULL_FRAGMENT"},
             "previous_input": ir.USES_PREVIOUS_INPUT,
             "mapping": ir.DOT_OPERATIONS,
             "offset_matrix": {op for op in ir.OPERATIONS if op.startswith("OFFSET_")},
             "offset_scale": {op for op in ir.OPERATIONS if op.endswith("_SCALE")},
             "offset_bias": {op for op in ir.OPERATIONS if op.endswith("_SCALE")},
             "const_eye": {"DOT_PRODUCT_CONST_EYE_REFLECT_CUBE_MAP"}}
    stages = []
    for st in program.stages:
        init = ir.Stage(st.operation)
        stages.append(st.with_(**{k: getattr(init, k) for k, ops in reads.items()
                                  if st.operation not in ops}))
    return ir.Program(tuple(stages), program.nvparse_bugs)


def state_text(config) -> str:
    """The text form of a fragment configuration (call-built or from text): ``!!TS1.0``
    then ``!!RC1.0``, or ``!!ATIfs1.0``; a part the text form cannot express is written as
    a comment saying why."""
    parts = []
    for key, obj in _state_objects(config).items():
        try:
            parts.append(text_form(obj, f"<GL state: {key}>").program.text)
        except ValueError as exc:
            parts.append(f"# {key}: no text form: {exc}\n")
    return "".join(parts)

