"""The outcome of each fragment in the per-fragment operations: passed, or the test that
removed it. :func:`gpuemu.pipeline.fragment_ops.apply_fragment_ops` writes the codes, the draw
observers (:mod:`gpuemu.pipeline.observers`, which re-exports them) report them.
"""
from __future__ import annotations

__all__ = ["OUTCOME_NAMES", "PASSED", "DISCARDED", "OWNERSHIP", "SCISSOR", "ALPHA", "STENCIL",
           "DEPTH", "EARLY_DEPTH", "outcome_name"]

PASSED, DISCARDED, OWNERSHIP, SCISSOR, ALPHA, STENCIL, DEPTH, EARLY_DEPTH = range(8)
#: Text of each outcome code, as a pixel history prints it.
OUTCOME_NAMES = ("passed", "discarded by the fragment stage", "outside the window (pixel "
                 "ownership)", "failed the scissor test", "failed the alpha test",
                 "failed the stencil test", "failed the depth test",
                 "failed the early depth test (not shaded)")


def outcome_name(code: int) -> str:
    """The text of an outcome code."""
    return OUTCOME_NAMES[int(code)]
