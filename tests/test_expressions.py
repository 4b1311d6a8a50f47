"""String expressions: parsing without eval, evaluation of numbers, compilation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from toptrack.errors import ExpressionError, InputError
from toptrack.expressions import compile_function, evaluate_number, parse_expression


def test_numbers_and_expressions_evaluate_like_python() -> None:
    assert evaluate_number("15.8279*pi/180", "f") == 15.8279 * math.pi / 180
    assert evaluate_number("2^3 + 1", "f") == 9.0  # ^ is a power, with power precedence
    assert evaluate_number("m*l**2", "f", {"m": 2.0, "l": 3.0}) == 18.0
    assert evaluate_number(".inf", "f", allow_infinite=True) == math.inf


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("__import__('os').system('true')", "not an allowed function"),
        ("q1.real", "unsupported syntax"),
        ("open('x')", "'open', which is not an allowed function"),
        ("foo + 1", "unknown name 'foo'"),
        ("1/0", "not a finite real expression"),
        ("sqrt(-1)", "not a finite real expression"),
        ("(1, 2)", "unsupported syntax"),
        ("", "empty expression"),
        ("1 +", "not a valid expression"),
    ],
)
def test_malicious_or_malformed_expressions_are_rejected(text: str, message: str) -> None:
    with pytest.raises(ExpressionError, match=message) as info:
        parse_expression(text, "path.constraints[0]", {"q1": sp.Symbol("q1")})
    assert info.value.field == "path.constraints[0]"
    assert isinstance(info.value, ValueError)


def test_bool_and_none_are_not_numbers() -> None:
    for value in (True, None, [1.0]):
        with pytest.raises(InputError, match=r"limits\.force"):
            evaluate_number(value, "limits.force[0]")


def test_compiled_function_broadcasts_and_matches_sympy() -> None:
    x, y = sp.symbols("x y")
    exprs = [sp.sin(x) * y, sp.Integer(2), sp.exp(x - y), x**2]
    fn = compile_function("f", [[x, y]], exprs, (2, 2))
    pts = np.array([[0.1, 0.2], [1.5, -0.3], [2.0, 4.0]])
    out = fn(pts)
    assert out.shape == (3, 2, 2)
    for p, o in zip(pts, out, strict=True):
        expected = [float(e.subs({x: p[0], y: p[1]})) for e in exprs]
        np.testing.assert_allclose(o.ravel(), expected, rtol=1e-15)
    assert fn(pts[0]).shape == (2, 2)
