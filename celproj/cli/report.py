"""``celproj report {error-vs-time,stability}``: registered with :func:`celproj.cli.register_subcommand`."""
from __future__ import annotations

import argparse
import sys

__all__ = ["add_parser", "report_command"]


def add_parser(sub):
    p = sub.add_parser("report", help="error-against-time sweep and stability suite "
                       "(docs/error_and_stability.md)",
                       description="Reports on the renderer's accuracy against the float64 "
                       "reference.")
    rs = p.add_subparsers(dest="report", metavar="REPORT")
    e = rs.add_parser("error-vs-time", help="sweep paths, table, minimum texture, precision, "
                      "image size (and the ray caster's passes, and MIP and isosurfaces); "
                      "plot error against time",
                      description="Render every setting of a sweep, time it (median of "
                      "repeats) and measure its error against the exact reference; write "
                      "DIR/results.csv, DIR/error_vs_time.png and DIR/report.md.")
    e.add_argument("mesh", nargs="?", default=None, metavar="MESH",
                   help="mesh file, 'chamber' (the default scene) or 'box:N' "
                        "(default: box:8 for the short sweep, chamber with --full)")
    e.add_argument("-o", "--output", default="report", metavar="DIR", help="output folder")
    e.add_argument("--full", action="store_true", help="the full sweep (hours) instead of the "
                   "short default (minutes)")
    e.add_argument("--repeats", type=int, default=None, metavar="N",
                   help="timed renders per setting (default 3, 5 with --full)")
    e.add_argument("--size", type=int, default=None, metavar="N",
                   help="base image size N x N (default 64; --full: every size becomes N)")
    e.add_argument("--sizes", default=None, metavar="N[,M...]",
                   help="the full-size sweep at these image sizes (e.g. 512,800): every path, "
                        "table size, minimum texture size, precision and the edge fix one axis "
                        "at a time, the ray caster by passes, the other models, and VTK's "
                        "mappers when VTK is installed (default mesh: chamber)")
    e.add_argument("--peers", default=None, action=argparse.BooleanOptionalAction,
                   help="VTK's projected tetrahedra and ray cast mappers as points and rows "
                        "(pip install 'gpuemu[peers]'; default: with --full and --sizes when "
                        "VTK is installed)")
    e.add_argument("--view", default="30,20", metavar="AZIMUTH,ELEVATION")
    e.add_argument("--metric", default="rmse", choices=("rmse", "p99", "max"),
                   help="error axis of the plot and the targets (default rmse)")
    e.add_argument("--doc", default=None, metavar="PAGE.md",
                   help="also write the Pareto table into PAGE.md between its "
                        "'<!-- BEGIN/END celproj report error-vs-time -->' markers")
    e.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    e.add_argument("--scheduler", default="none", metavar="none|local[:N]|tcp://HOST:PORT",
                   help="where the renders run: none (this process, the default), local[:N] "
                        "(a Dask LocalCluster of N worker processes, started and stopped "
                        "here), or an existing Dask scheduler's address; needs "
                        "pip install 'gpuemu[distributed]' (docs/distributed.md)")
    s = rs.add_parser("stability", help="the suite of stiff and extreme scenes on every path",
                      description="Render the named hard scenes with every path and the "
                      "reference; write DIR/stability.md, DIR/stability.csv and "
                      "DIR/stability_<case>.png.")
    s.add_argument("-o", "--output", default="stability", metavar="DIR", help="output folder")
    s.add_argument("--size", type=int, default=48, metavar="N", help="image size (default 48)")
    s.add_argument("--case", action="append", default=None, metavar="NAME",
                   help="only this case (repeatable); default all")
    s.add_argument("--list", action="store_true", help="list the cases and exit")
    s.add_argument("--doc", default=None, metavar="PAGE.md",
                   help="also write the summary table into PAGE.md between its "
                        "'<!-- BEGIN/END celproj report stability -->' markers")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    s.add_argument("--scheduler", default="none", metavar="none|local[:N]|tcp://HOST:PORT",
                   help="where the renders run: none (this process, the default), local[:N] "
                        "(a Dask LocalCluster of N worker processes, started and stopped "
                        "here), or an existing Dask scheduler's address; needs "
                        "pip install 'gpuemu[distributed]' (docs/distributed.md)")
    p.set_defaults(_report_parser=p)
    return p


def report_command(args, out=None, err=None) -> int:
    """Run ``celproj report ...``; returns the exit status (2 for bad arguments)."""
    from .common import parse_view
    from ..errors import RenderError

    out = out or sys.stdout
    err = err or sys.stderr
    which = getattr(args, "report", None)
    if which is None:
        args._report_parser.print_help(file=err)
        return 2
    doc = getattr(args, "doc", None)
    if doc is not None:
        from pathlib import Path
        if not Path(doc).is_file():
            print(f"celproj report: error: --doc {doc}: no such file", file=err)
            return 2
    log = None if getattr(args, "quiet", False) else (lambda msg: print(msg, file=err, flush=True))
    try:
        from ..distributed.scheduler import parse_scheduler
        scheduler = parse_scheduler(getattr(args, "scheduler", "none"))
        if which == "error-vs-time":
            from ..reports.error_vs_time import error_vs_time
            try:
                view = parse_view(args.view)
            except ValueError as exc:
                raise RenderError(str(exc)) from None
            if args.repeats is not None and args.repeats < 1:
                raise RenderError(f"--repeats must be at least 1, got {args.repeats}")
            if args.size is not None and not 4 <= args.size <= 4096:
                raise RenderError(f"--size must be between 4 and 4096, got {args.size}")
            sizes = None
            if args.sizes is not None:
                try:
                    sizes = tuple(int(v) for v in args.sizes.split(",") if v.strip())
                except ValueError:
                    raise RenderError(f"--sizes wants integers like 512,800, got "
                                      f"{args.sizes!r}") from None
                if not sizes or any(not 4 <= n <= 4096 for n in sizes):
                    raise RenderError(f"--sizes wants sizes between 4 and 4096, got "
                                      f"{args.sizes!r}")
                if args.full or args.size is not None:
                    raise RenderError("--sizes is its own sweep: not with --full or --size")
            if args.peers:
                from ..reports.peers import have_vtk
                if not have_vtk():
                    raise RenderError("--peers needs VTK: pip install 'gpuemu[peers]'")
            cmd = "celproj report error-vs-time" + (f" {args.mesh}" if args.mesh else "") + \
                f" -o {args.output}" + (" --full" if args.full else "") + \
                (f" --sizes {','.join(map(str, sizes))}" if sizes else "") + \
                ("" if args.peers is None else " --peers" if args.peers else " --no-peers")
            rows = error_vs_time(args.mesh, args.output, full=args.full, repeats=args.repeats,
                                 size=args.size, view=view, y=args.metric, command=cmd, log=log,
                                 doc=args.doc, scheduler=scheduler, sizes=sizes,
                                 peers=args.peers)
            bad = [r for r in rows if r.get("error")]
            print(f"celproj report: wrote {args.output}/results.csv, error_vs_time.png, "
                  f"report.md ({len(rows)} settings"
                  + (f", {len(bad)} failed: see report.md" if bad else "") + ")", file=out)
            return 0
        from ..reports import stability
        if args.list:
            for c in stability.stability_cases(size=args.size):
                print(f"{c.name}: {c.description}", file=out)
            return 0
        names = args.case
        if names:
            known = set(stability.case_names())
            bad = [n for n in names if n not in known]
            if bad:
                raise RenderError(f"unknown case(s) {', '.join(bad)}; cases: "
                                  f"{', '.join(sorted(known))}")
        results = stability.stability_report(args.output, size=args.size, names=names, log=log,
                                             doc=args.doc, scheduler=scheduler)
        failed = [r for r in results if not r["ok"]]
        crashed = [r for r in results if str(r.get("note", "")).startswith("FAILED")]
        print(f"celproj report: wrote {args.output}/stability.md ({len(results)} renders, "
              f"{len(failed)} outside their property"
              + (f", {len(crashed)} failed to run" if crashed else "") + ")", file=out)
        return 0
    except RenderError as exc:
        print(f"celproj report: error: {exc}", file=err)
        return 2


def _register():
    from .common import register_subcommand

    register_subcommand("report", add_parser, report_command)


_register()
