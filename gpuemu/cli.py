"""``gpuemu``: command line for the program languages of the emulated 2002 pipeline.

    gpuemu check PROGRAM...     assemble, print every diagnostic, exit 1 on errors
    gpuemu format PROGRAM       print the program in canonical form, with its comments
    gpuemu run PROGRAM...       run on every lane of the inputs; print or write the results
    gpuemu debug PROGRAM...     step through one lane instruction by instruction

A PROGRAM is a file or the name of a shipped program (``weiler2002/cellproj.vp``); ``check``
and ``format`` read it as ``run`` does (slide fragments, ``.vpfrag``, become one ``!!VP1.0``
program). Exit status: 0 success, 1 program-text errors (or failed debugger commands with
--batch), 2 bad arguments or input files. See docs/debugger.md.
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import sys

import numpy as np

from .diagnostics import ProgramError

__all__ = ["main"]


def _load_one(name: str):
    """The program object of one PROGRAM argument, read as ``run`` reads it."""
    from .debugger import UsageError, load_programs

    try:
        loaded = load_programs([name])
    except UsageError as exc:
        return None, _fail(str(exc))
    except ProgramError as exc:
        print(exc, file=sys.stderr)
        return None, 1
    (prog,) = loaded.objects.values()
    return prog, 0


def _cmd_check(args) -> int:
    status = 0
    for path in args.programs:
        prog, code = _load_one(path)
        status = max(status, code)
        if prog is not None:
            n = len(getattr(getattr(prog, "program", prog), "instructions", ()) or ())
            print(f"{path}: ok ({type(prog).__name__}, {n} instructions)" if n
                  else f"{path}: ok ({type(prog).__name__})")
    return status


def _cmd_format(args) -> int:
    prog, code = _load_one(args.program)
    if prog is None:
        return code
    # Each language package exports format_program(ir_program, comments=...).
    package = importlib.import_module(type(prog).__module__.rsplit(".", 1)[0])
    text = package.format_program(getattr(prog, "program", prog), comments=True)
    sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0


def _fail(msg: str) -> int:
    print(f"gpuemu: error: {msg}", file=sys.stderr)
    return 2


def _session(args, warn: bool = True):
    from .debugger import open_session

    s = open_session(args.programs, args.inputs, args.params, args.texture or (),
                     precision=args.precision, cnd0=args.cnd0, rounding=args.rounding)
    if warn:        # the debugger prints them in its banner instead
        for w in s.warnings:
            print(f"gpuemu: {w}", file=sys.stderr)
    return s


def _guarded(fn):
    """Map the debugger's errors to exit statuses: program text 1, arguments and inputs 2."""
    def run(args) -> int:
        from .debugger import UsageError

        try:
            return fn(args)
        except ProgramError as exc:
            print(exc, file=sys.stderr)
            return 1
        except UsageError as exc:
            return _fail(str(exc))
    return run


def _table(results: dict, n: int, out) -> None:
    from .debugger import fmt_value

    names = list(results)
    cells = [[str(i)] + [fmt_value(np.asarray(results[k][i])) for k in names] for i in range(n)]
    head = ["lane"] + names
    widths = [max(len(r[j]) for r in cells + [head]) for j in range(len(head))]
    out.write("  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip() + "\n")
    for r in cells:
        out.write("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() + "\n")


@_guarded
def _cmd_run(args) -> int:
    s = _session(args)
    results = s.run(engine=args.engine)
    results = {k: np.asarray(v) for k, v in results.items()}
    n = next(iter(results.values())).shape[0] if results else 0
    if args.output is None:
        _table(results, n, sys.stdout)
        return 0
    ext = os.path.splitext(args.output)[1].lower()
    if ext == ".npz":
        tmp = args.output + ".tmp.npz"
        try:
            np.savez(tmp, **results)
            os.replace(tmp, args.output)
        except OSError as exc:
            if os.path.exists(tmp):
                os.unlink(tmp)
            return _fail(f"{args.output}: cannot write: {exc.strerror}")
    elif ext == ".json":
        from .debugger.trace import json_number

        if n > 4096:
            return _fail(f"{args.output}: {n} lanes are too many for .json (limit 4096); use .npz")
        data = {k: [[json_number(x) for x in np.atleast_1d(row)] for row in v]
                for k, v in results.items()}
        try:
            with open(args.output, "w", encoding="utf-8") as fh:
                json.dump(data, fh, indent=1)
                fh.write("\n")
        except OSError as exc:
            return _fail(f"{args.output}: cannot write: {exc.strerror}")
    else:
        return _fail(f"-o {args.output}: unknown output type {ext!r} (use .npz or .json)")
    print(f"{args.output}: {n} lanes, {', '.join(results)}", file=sys.stderr)
    return 0


@_guarded
def _cmd_debug(args) -> int:
    from .debugger import Monitor

    s = _session(args, warn=args.json is not None)
    trace = s.trace(args.lane)
    if args.json is not None:
        data = trace.to_json()
        if args.json == "-":
            json.dump(data, sys.stdout, indent=1)
            sys.stdout.write("\n")
        else:
            try:
                with open(args.json, "w", encoding="utf-8") as fh:
                    json.dump(data, fh, indent=1)
                    fh.write("\n")
            except OSError as exc:
                return _fail(f"--json {args.json}: cannot write: {exc.strerror}")
        return 0
    mon = Monitor(trace, s.trace, s.title(), stdin=sys.stdin, stdout=sys.stdout,
                  batch=args.batch)
    mon.files = [f for f in s.loaded.files]
    mon.banner()
    try:
        mon.cmdloop()
    except KeyboardInterrupt:
        sys.stdout.write("\n")
    return 1 if args.batch and mon.errors else 0


def _add_program_args(p) -> None:
    p.add_argument("programs", nargs="+", metavar="PROGRAM",
                   help="program file(s): one program of any form, slide fragments "
                        "(A.vpfrag B.vpfrag ...), or a texture shader and combiners (X.ts Y.rc)")
    p.add_argument("--inputs", metavar="FILE", help="per-lane inputs (.npz or .json)")
    p.add_argument("--params", metavar="FILE", help="parameters / constants (.npz or .json)")
    p.add_argument("--texture", action="append", metavar="UNIT=SPEC",
                   help="texture for a unit: min[:SIZE[:nearest]] or FILE.npz (repeatable)")
    p.add_argument("--precision", choices=("float", "hardware"), default="float",
                   help="register combiners / ATI fragment shader arithmetic (default float)")
    p.add_argument("--cnd0", choices=("ge", "gt"), default="ge",
                   help="ATI CND0 condition: spec rev 1.3 (ge, default) or the slides' (gt)")
    p.add_argument("--rounding", choices=("nearest", "zero"), default="nearest",
                   help="vertex program float rounding (default nearest)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gpuemu", description=__doc__.split("\n\n")[0].split(": ", 1)[1])
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="assemble programs and report diagnostics")
    c.add_argument("programs", nargs="+", metavar="PROGRAM",
                   help="program file(s) or shipped program names, each checked on its own")
    c.set_defaults(func=_cmd_check)
    f = sub.add_parser("format", help="print a program in canonical form, with its comments")
    f.add_argument("program", metavar="PROGRAM", help="a program file or shipped program name")
    f.set_defaults(func=_cmd_format)
    r = sub.add_parser("run", help="run a program on every lane of its inputs")
    _add_program_args(r)
    r.add_argument("-o", "--output", metavar="OUT", help="write results to OUT (.npz or .json); "
                   "without it, print a table")
    r.add_argument("--engine", choices=("numba", "numpy"), default="numba",
                   help="compiled kernel (default) or the NumPy interpreter")
    r.set_defaults(func=_cmd_run)
    d = sub.add_parser("debug", help="step through one lane instruction by instruction")
    _add_program_args(d)
    d.add_argument("--lane", type=int, default=0, metavar="N", help="lane to trace (default 0)")
    d.add_argument("--batch", action="store_true",
                   help="read commands from standard input, print plain text (for scripts)")
    d.add_argument("--json", nargs="?", const="-", metavar="FILE",
                   help="write the whole trace as JSON (to FILE, or standard output) and exit")
    d.set_defaults(func=_cmd_debug)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
