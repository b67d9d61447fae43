"""Every error and warning celproj raises, in one place.

The command line maps :class:`RenderError` (and its subclasses) to one ``celproj render:
error: ...`` line and exit status 2; the mesh classes are what readers, generators and
validation raise or warn with; :func:`format_indices` writes the index lists their messages
name.
"""
from __future__ import annotations

import numpy as np

__all__ = ["MeshError", "MeshRepairWarning", "MeshQualityWarning", "TransferFunctionError",
           "RenderError", "RaycastError", "DistributedError", "format_indices"]


class MeshError(ValueError):
    """A mesh that cannot be used as given (the message names the cells or vertices)."""


class MeshRepairWarning(UserWarning):
    """A mesh was changed to make it usable (the message says what was done)."""


class MeshQualityWarning(UserWarning):
    """A mesh has cells of doubtful quality (zero volume, slivers) that were kept or dropped."""


class TransferFunctionError(ValueError):
    """Bad transfer function input (non-increasing control points, colour out of range, ...)."""


class RenderError(ValueError):
    """Bad render arguments or an unreadable mesh (the CLI's exit status 2)."""


class RaycastError(RenderError):
    """Bad arguments for the ray caster (a RenderError: the CLI's exit status 2)."""


def format_indices(idx, limit: int = 8) -> str:
    """``"3 cells (0, 5, 17)"``-style list of at most ``limit`` indices for messages."""
    idx = np.asarray(idx).ravel()
    shown = ", ".join(str(int(i)) for i in idx[:limit])
    more = f", ... {idx.size - limit} more" if idx.size > limit else ""
    return f"{shown}{more}"


class DistributedError(RenderError):
    """Bad ``--scheduler`` / ``--bricks`` arguments, Dask missing, or a cluster that cannot be
    reached (a RenderError: the CLI's exit status 2)."""
