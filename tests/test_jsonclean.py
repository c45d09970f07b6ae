"""The one JSON cleaner: plain values, NaN as null, rounding only when asked."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from host.jsonclean import clean

numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**6), 10**6))


json_values = st.recursive(
    numbers | st.booleans() | st.none() | st.text(max_size=3),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner, max_size=4)
    ),
    max_leaves=20,
)


@given(json_values, st.sampled_from([None, 10, 12]))
def test_anything_cleaned_is_strict_json(value, digits) -> None:
    json.dumps(clean(value, digits), allow_nan=False)


@given(st.floats(allow_nan=False, allow_infinity=False), st.sampled_from([10, 12]))
def test_rounding_is_the_significant_digits_asked_for(x: float, digits: int) -> None:
    got = clean(x, digits)
    rounded = float(f"{x:.{digits}g}")
    assert got == (0.0 if x == 0.0 else rounded if math.isfinite(rounded) else x)
    assert math.copysign(1.0, got) > 0 or x < 0  # -0.0 is written as 0.0
    assert clean(x) == x and math.copysign(1.0, clean(x)) == math.copysign(1.0, x)


def test_rounding_never_overflows_the_largest_float() -> None:
    """1.7976931348623157e308 to 10 digits is 1.797693135e308, past the largest
    float: written as infinity it would not be JSON at all."""
    big = float(np.finfo(float).max)
    assert clean([big, -big], 10) == [big, -big]  # kept exact
    assert clean(big, 12) == 1.79769313486e308  # rounds down: no overflow to keep off
    for digits in (10, 12):
        json.dumps(clean([big, -big], digits), allow_nan=False)


def test_numpy_values_become_python_values() -> None:
    doc = {1: np.float64(0.25), "a": np.array([1.5, np.nan]), "b": (np.int64(3), np.bool_(True)),
           "c": np.float32(np.inf)}  # fmt: skip
    got = clean(doc)
    assert got == {"1": 0.25, "a": [1.5, None], "b": [3, True], "c": None}
    assert type(got["b"][0]) is int and type(got["b"][1]) is bool
