"""Program files for the command line and the debugger: any program form, with a line map.

A *program* on the command line is one file of any language (``!!VP1.0``, ``!!VP1.1``,
``!!VSP1.0``, ``!!TS1.0``, ``!!RC1.0``, ``!!ATIfs1.0``), or several:

* slide listing fragments (``.vpfrag``, see ``programs/weiler2002/README.md``) are
  concatenated in the order given into one ``!!VP1.0`` program, as the NV_vertex_program
  issues expect programs to be built; the slide's ``...`` line is dropped (kept as an empty
  line, so line numbers stay the file's own); if no fragment writes ``o[HPOS]``, a last line
  ``MOV o[HPOS], v[OPOS];`` is added (VP §2.14.1.4: a program must write HPOS) and marked
  ``<added>`` in listings;
* a texture shader followed by register combiners (``X.ts Y.rc``) is one fragment-shading
  configuration: the texture shader's RGBA results are the combiners' ``tex0``..``tex3``.

A name that is not an existing file but names a shipped program (``weiler2002/cellproj.vp``)
is read from :mod:`gpuemu.programs`.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

from ..diagnostics import ProgramError
from ..loader import language_of, load

__all__ = ["SourceFile", "LoadedProgram", "load_programs", "load_configuration", "UsageError"]


class UsageError(ValueError):
    """A bad command-line argument or input file (the command line exits with status 2)."""


@dataclass
class SourceFile:
    """One program text and its lines.

    Attributes
    ----------
    name : str
        As given on the command line (used in messages and listings).
    lines : list of str
        The text's lines without newlines, line 1 first.
    """

    name: str
    lines: list


@dataclass
class LoadedProgram:
    """What the command line loaded.

    Attributes
    ----------
    kind : str
        ``"vp"``, ``"vsp"``, ``"ts"``, ``"rc"``, ``"afs"``, ``"arbfp"`` or ``"ts+rc"``.
    objects : dict
        ``{"vp": VertexProgram}``, ``{"ts": TextureShader, "rc": RegisterCombiners}``, ...
    files : list of SourceFile
    line_map : dict
        Per language key, a function from a (line) position in the text the language's
        assembler saw to ``(file index, line)`` in :attr:`files`.
    """

    kind: str
    objects: dict
    files: list
    line_map: dict = field(default_factory=dict)

    def locate(self, key: str, line: int | None):
        """``(SourceFile, line)`` of a position of language ``key``'s text, or None."""
        if line is None:
            return None
        f = self.line_map.get(key)
        if f is None:
            return None
        loc = f(line)
        if loc is None:
            return None
        return self.files[loc[0]], loc[1]


def _read(name: str) -> str:
    if os.path.exists(name):
        if os.path.isdir(name):
            raise UsageError(f"{name}: is a directory, not a program file")
        try:
            with open(name, encoding="utf-8") as fh:
                return fh.read()
        except UnicodeDecodeError:
            raise UsageError(f"{name}: not a text file (UTF-8 expected)") from None
        except OSError as exc:
            raise UsageError(f"{name}: cannot read: {exc.strerror}") from None
    from .. import programs

    try:
        return programs.read(name)
    except (FileNotFoundError, OSError, ValueError):
        raise UsageError(f"{name}: no such file (nor a shipped program of that name)") from None


def _language(name: str, text: str) -> str:
    if name.endswith(".vpfrag"):
        return "vpfrag"
    header = language_of(text)
    if header is None:
        # Let the loader produce its own diagnostic (unknown header, whitespace before it).
        load(text, source=name)
        raise AssertionError("unreachable")  # pragma: no cover
    return {"!!VP1.0": "vp", "!!VP1.1": "vp", "!!VSP1.0": "vsp", "!!TS1.0": "ts",
            "!!RC1.0": "rc", "!!ATIfs1.0": "afs", "!!ARBfp1.0": "arbfp"}[header]


def _fragments_program(files: list) -> tuple:
    """Concatenate ``.vpfrag`` files into one ``!!VP1.0`` text; return (text, line map)."""
    from ..vp.parser import parse_instructions

    out = ["!!VP1.0"]
    where = [None]           # combined line k+1 -> (file index, line) or None
    for fi, f in enumerate(files):
        for ln, line in enumerate(f.lines, start=1):
            out.append("" if line.strip() == "..." else line)
            where.append((fi, ln))
    body = "\n".join(out[1:])
    try:
        probe = parse_instructions(body, source=files[0].name)
    except ProgramError:
        probe = ()      # the full assembly below reports the errors with their lines
    writes_hpos = any(i.dst.file == "o" and i.dst.index == 0 for i in probe)
    if not writes_hpos:
        added = SourceFile("<added>", ["MOV o[HPOS], v[OPOS];"])
        files.append(added)
        out.append(added.lines[0])
        where.append((len(files) - 1, 1))
    out.append("END")
    where.append(None)
    text = "\n".join(out) + "\n"

    def line_map(line: int):
        return where[line - 1] if 1 <= line <= len(where) else None

    return text, line_map


def load_programs(names) -> LoadedProgram:
    """Load the program(s) named on the command line.

    Parameters
    ----------
    names : list of str
        File paths (or shipped program names).

    Raises
    ------
    UsageError
        Missing files, or a combination of forms that does not make one program.
    gpuemu.ProgramError
        The programs' own diagnostics (naming the files and lines).
    """
    names = list(names)
    if not names:
        raise UsageError("no program given")
    texts = [_read(n) for n in names]
    files = [SourceFile(n, t.splitlines()) for n, t in zip(names, texts)]
    langs = [_language(n, t) for n, t in zip(names, texts)]
    identity = (lambda fi: (lambda line: (fi, line)))
    if all(lang == "vpfrag" for lang in langs):
        from .. import vp

        text, line_map = _fragments_program(files)
        try:
            prog = vp.assemble(text, source=names[0] if len(names) == 1 else "+".join(names))
        except ProgramError as exc:
            raise ProgramError([_relocate(d, line_map, files) for d in exc.diagnostics]) from None
        return LoadedProgram("vp", {"vp": prog}, files, {"vp": line_map})
    if "vpfrag" in langs:
        raise UsageError("slide fragments (.vpfrag) can only be combined with other fragments")
    objs = [load(t, source=n) for n, t in zip(names, texts)]
    if len(names) == 1:
        lang = langs[0]
        key = "vp" if lang == "vsp" else lang
        return LoadedProgram(lang, {key: objs[0]}, files, {key: identity(0)})
    if langs == ["ts", "rc"]:
        return LoadedProgram("ts+rc", {"ts": objs[0], "rc": objs[1]}, files,
                             {"ts": identity(0), "rc": identity(1)})
    raise UsageError("several programs make one only as slide fragments (A.vpfrag B.vpfrag ...) "
                     f"or a texture shader followed by register combiners (X.ts Y.rc); got "
                     f"{', '.join(langs)}")


def load_configuration(config) -> LoadedProgram | None:
    """The :class:`LoadedProgram` of a fragment configuration of the pipeline: a texture
    shader with register combiners (``ts`` and ``rc`` attributes) or an ATI fragment shader
    (``program`` attribute, or itself). A configuration that the extensions' GL calls built
    has no text: it is shown as its text form (:func:`gpuemu.api.text_form`), read back so
    that the debugger's lines are that text's. None for other configurations.

    Raises
    ------
    UsageError
        State that the text form cannot express.
    """
    from ..api import text_form

    objs = {}
    if getattr(config, "ts", None) is not None and getattr(config, "rc", None) is not None:
        kind, objs = "ts+rc", {"ts": config.ts, "rc": config.rc}
    elif type(getattr(config, "program", None)).__name__ == "AtiFragmentShader":
        kind, objs = "afs", {"afs": config.program}
    elif type(config).__name__ == "AtiFragmentShader":
        kind, objs = "afs", {"afs": config}
    else:
        return None
    files, line_map = [], {}
    for key, obj in objs.items():
        try:
            obj = text_form(obj, f"<GL state: {key}>")
        except ValueError as exc:
            raise UsageError(f"the {key} configuration built by GL calls has no text form to "
                             f"show: {exc}") from None
        objs[key] = obj
        files.append(SourceFile(obj.program.source, obj.program.text.splitlines()))
        line_map[key] = (lambda fi: (lambda line: (fi, line)))(len(files) - 1)
    return LoadedProgram(kind, objs, files, line_map)


def _relocate(d, line_map, files):
    """A diagnostic of the combined fragment text, moved to its own file and line."""
    from dataclasses import replace

    loc = line_map(d.line)
    if loc is None:
        return d
    return replace(d, source=files[loc[0]].name, line=loc[1])
