"""Integer literals of any length; float literals that read back exactly."""
from __future__ import annotations

import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuemu.lang.literals import MAX_INT_DIGITS, decimal_text, int_text, int_value


def test_int_value_is_exact_up_to_the_limit_and_saturates_beyond():
    assert int_value("0") == 0 and int_value("007") == 7
    assert int_value("9" * MAX_INT_DIGITS) == 10 ** MAX_INT_DIGITS - 1
    assert int_value("1" + "0" * MAX_INT_DIGITS) == 10 ** MAX_INT_DIGITS
    # Python's int() refuses strings of more than 4300 digits
    assert int_value("5" * 100_000) == 10 ** MAX_INT_DIGITS
    assert int_value("0" * 5000 + "3") == 3


def test_int_text_shortens_only_long_literals():
    assert int_text("96") == "96"
    shown = int_text("1234567890" * 500)
    assert shown.startswith("123456789012...") and shown.endswith("(5000 digits)")
    assert len(shown) < 50


DECIMAL = re.compile(r"-?(?:[0-9]+(?:\.[0-9]+)?)\Z")


@settings(max_examples=500, deadline=None)
@given(st.floats(allow_nan=False))
def test_decimal_text_reads_back_as_the_same_double_without_exponent(x):
    s = decimal_text(x)
    assert DECIMAL.match(s), s
    y = float(s)
    assert y == x and math.copysign(1.0, y) == math.copysign(1.0, x)


@pytest.mark.parametrize("x,text", [(1e-07, "0.0000001"), (0.5, "0.5"), (2.0, "2"),
                                    (-0.0, "-0"), (1e22, "10000000000000000000000")])
def test_decimal_text_examples(x, text):
    assert decimal_text(x) == text


def test_infinity_is_an_overlong_literal_and_nan_has_none():
    assert float(decimal_text(math.inf)) == math.inf
    assert float(decimal_text(-math.inf)) == -math.inf
    with pytest.raises(ValueError):
        decimal_text(math.nan)
