"""The expression evaluator of 'print' and conditional breakpoints: float32 arithmetic as the
programs do it, and a grammar that never hands user text to Python."""
from __future__ import annotations

import numpy as np
import pytest

from gpuemu.debugger.expr import ExprError, parse_expression

REGS = {"R1": np.float32([1.5, -2.0, 0.1, 4.0]), "R2": np.float32([3.0, 3.0, 3.0, 3.0])}


def resolve(text):
    base, _, comp = text.partition(".")
    if base not in REGS:
        raise KeyError(f"no register {base!r}")
    return base, ("xyzw".index(comp) if comp else None)


def value(text):
    e = parse_expression(text, resolve)
    return e.evaluate(lambda key: REGS[key[0]] if key[1] is None else REGS[key[0]][key[1]])


def test_precedence_unary_minus_and_parentheses():
    assert value("1 + 2 * 3").tolist() == [7.0]
    assert value("(1 + 2) * 3").tolist() == [9.0]
    assert value("-2 * -3").tolist() == [6.0]
    assert value("2 - 3 - 4").tolist() == [-5.0]          # left to right
    assert value("8 / 2 / 2").tolist() == [2.0]


def test_float32_arithmetic():
    # 0.1 + 0.2 in float32 is the float32 sum of the float32 constants, not the float64 one
    got = value("0.1 + 0.2")[0]
    assert got == np.float32(np.float32(0.1) + np.float32(0.2)) and got.dtype == np.float32
    assert value("R1.z * 3")[0] == np.float32(np.float32(0.1) * np.float32(3))
    assert np.isposinf(value("1 / 0")[0]) and np.isnan(value("0 / 0")[0])
    assert np.signbit(value("-0")[0])


def test_vectors_broadcast_and_compare():
    assert value("R1 * 2").tolist() == [3.0, -4.0, np.float32(0.2), 8.0]
    assert value("R1 < R2").tolist() == [1, 1, 1, 0]
    assert value("dot(R1, R2)")[0] == np.float32(
        np.float32(np.float32(np.float32(4.5) + np.float32(-6.0)) + np.float32(np.float32(0.1) * 3))
        + np.float32(12.0))
    assert value("max(R1.x, R1.y, 2)").tolist() == [2.0]
    assert value("abs(R1.y)").tolist() == [2.0]
    assert value("isnan(0 / 0) + isinf(1 / 0)").tolist() == [2.0]


@pytest.mark.parametrize("text, message", [
    ("R1 +", "the expression ends too early"),
    ("(R1.x", "expected ')'"),
    ("R9", "no register 'R9'"),
    ("1 < 2 < 3", "comparisons do not chain"),
    ("min(1)", "min takes 2 to 8 arguments, got 1"),
    ("__import__('os')", "unexpected \"'\""),
    ("R1 @ 2", "unexpected '@'"),
    ("", "empty expression"),
])
def test_errors(text, message):
    with pytest.raises(ExprError, match=message.replace("(", r"\(").replace(")", r"\)")):
        value(text)


def test_vectors_of_different_lengths_do_not_combine():
    with pytest.raises(ExprError, match="4-component value and a 2-component"):
        parse_expression("R1 + R2", lambda t: (t, None)).evaluate(
            lambda key: REGS["R1"] if key[0] == "R1" else REGS["R2"][:2])
