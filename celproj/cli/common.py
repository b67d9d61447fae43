"""What the command's modules share: the subcommand registry and option parsers."""
from __future__ import annotations

__all__ = ["register_subcommand", "parse_view"]

#: name -> (add(subparsers) -> parser, run(args) -> int); see register_subcommand.
_SUBCOMMANDS: dict = {}


def register_subcommand(name: str, add, run) -> None:
    """Add a ``celproj NAME`` command.

    Parameters
    ----------
    name : str
    add : callable (subparsers) -> argparse.ArgumentParser
        Creates the command's parser: ``sub.add_parser(name, help=...)`` plus its options.
    run : callable (args) -> int
        Runs it; returns the exit status (2 for bad arguments).
    """
    _SUBCOMMANDS[name] = (add, run)


def parse_view(text: str) -> tuple:
    """``"AZ,EL"`` -> ``(azimuth, elevation)`` floats (the subcommands' ``--view``).

    Raises
    ------
    ValueError
        Not two comma-separated numbers; the message names the option.
    """
    try:
        az, el = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--view wants AZIMUTH,ELEVATION, got {text!r}") from None
    return az, el
