"""The ray caster's own options on the command line (``celproj render --path raycast``)."""
from __future__ import annotations

__all__ = ["add_arguments", "options_from_args"]


def add_arguments(parser) -> None:
    """The ``celproj render --path raycast`` options (argparse), next to the common ones."""
    g = parser.add_argument_group("ray casting (--path raycast)")
    g.add_argument("--max-passes", type=int, default=None, metavar="N",
                   help="stop after N passes of steps 2-3 (default: until no ray advances)")
    g.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="stop when the frame has taken SECONDS (constant frame rate)")
    g.add_argument("--opacity-threshold", type=float, default=None, metavar="A",
                   help="early ray termination at accumulated opacity A (default off)")
    g.add_argument("--perspective", type=float, default=None, metavar="FOV",
                   help="perspective camera with this vertical field of view (degrees)")
    g.add_argument("--table-format", default="rgba8", choices=("rgba8", "float32"),
                   help="pre-integration table texture format (default rgba8)")
    g.add_argument("--no-reentry", action="store_true",
                   help="no re-entry into non-convex meshes (the report's scheme)")
    g.add_argument("--no-early-depth", action="store_true",
                   help="no early depth test for stopped rays")


def options_from_args(args) -> dict:
    """:func:`render_raycast` keywords from parsed :func:`add_arguments` options."""
    get = lambda k, d=None: getattr(args, k, d)  # noqa: E731
    return {"max_passes": get("max_passes"), "time_limit": get("time_limit"),
            "opacity_threshold": get("opacity_threshold"), "perspective": get("perspective"),
            "table_format": get("table_format", "rgba8"), "reentry": not get("no_reentry", False),
            "early_depth_test": not get("no_early_depth", False)}
