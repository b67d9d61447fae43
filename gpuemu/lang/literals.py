"""Numeric literals: integers of any length read safely, floats written so they read back.

The languages' integers are register numbers, indices and counts, each checked against a small
limit; their float literals are decimal, with an exponent in ATIfs and ARBfp only.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["MAX_INT_DIGITS", "int_value", "int_text", "decimal_text"]

#: Significant digits of an integer literal converted exactly. Every integer of these languages
#: is a register number, an index or a count checked against a limit far below 10**18.
MAX_INT_DIGITS = 18


def int_value(digits: str) -> int:
    """The value of a decimal digit string; ``10**MAX_INT_DIGITS`` if it has more digits.

    Python's ``int()`` refuses more than 4300 digits (and its time grows with the square of the
    length below that); every caller only compares the value with a small limit.
    """
    significant = digits.lstrip("0")
    if len(significant) > MAX_INT_DIGITS:
        return 10 ** MAX_INT_DIGITS
    return int(significant or "0")


def int_text(digits: str) -> str:
    """A digit string for a message: as written, or shortened when it is very long."""
    if len(digits) <= 2 * MAX_INT_DIGITS:
        return digits
    return f"{digits[:12]}...{digits[-6:]} ({len(digits)} digits)"


def decimal_text(x: float) -> str:
    """A decimal literal without exponent that reads back (``float()``) as exactly ``x``.

    The shortest digits that identify the double, in positional notation (``1e-07`` is
    written ``0.0000001``); an infinity, which an overlong literal reads as, is written as such
    a literal (a 1 and 309 zeros). Raises ``ValueError`` for NaN, which no literal reads as.
    """
    x = float(x)
    if math.isnan(x):
        raise ValueError("NaN has no decimal literal")
    if math.isinf(x):
        return ("-" if x < 0 else "") + "1" + "0" * 309
    return np.format_float_positional(x, unique=True, trim="-")
