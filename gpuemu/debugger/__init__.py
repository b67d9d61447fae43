"""The instruction-level debugger of the emulated 2002 pipeline (``gpuemu debug``).

Record the run of one lane (a vertex or a fragment) once, with the same interpreter the
engines use, then step through it both ways in a ``cmd.Cmd`` monitor. See docs/debugger.md.

>>> from gpuemu.debugger import open_session, Monitor           # doctest: +SKIP
>>> s = open_session(["programs/weiler2002/cellproj.vp"], "in.npz", "params.json")
>>> Monitor(s.trace(0), s.trace, stdin=commands, stdout=out, batch=True).cmdloop()
"""
from __future__ import annotations

from .monitor import ALIASES, Monitor
from .session import Session, open_session
from .sources import LoadedProgram, UsageError, load_configuration, load_programs
from .trace import Change, Step, Trace, fmt_scalar, fmt_value

__all__ = ["Monitor", "ALIASES", "Session", "open_session", "LoadedProgram", "UsageError",
           "load_programs", "load_configuration", "Trace", "Step", "Change", "fmt_value",
           "fmt_scalar"]
