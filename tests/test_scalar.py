"""toptrack's own Brent root finder and bounded minimizer (``toptrack.integrate.scalar``),
checked against closed-form roots and minimizers, and against scipy.optimize, whose
algorithms they carry (scipy's brentq is C; the two must agree to the tolerance)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq
from scipy.optimize import minimize_scalar

from toptrack.integrate.scalar import brentq, brentq_or_bisect, minimize_bounded

ROOTS = [
    # (f, a, b, exact root)
    (lambda x: x * x - 2.0, 0.0, 2.0, math.sqrt(2.0)),
    (lambda x: math.cos(x) - x, 0.0, 1.0, 0.7390851332151607),  # Dottie number
    (lambda x: math.exp(x) - 10.0, -5.0, 10.0, math.log(10.0)),
    (lambda x: x**3 - 2.0 * x - 5.0, 2.0, 3.0, 2.0945514815423265),  # Wallis' cubic
    (lambda x: math.atan(1e6 * (x - 0.3)), -1.0, 1.0, 0.3),  # nearly a step
    (lambda x: x, -1.0, 0.0, 0.0),  # root at an end
]


@pytest.mark.parametrize("case", range(len(ROOTS)))
def test_brentq_roots(case: int) -> None:
    f, a, b, exact = ROOTS[case]
    xtol = 1e-15
    x = brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps)
    tol = xtol + 4 * np.finfo(float).eps * abs(exact)
    assert abs(x - exact) <= 2 * tol
    ref = scipy_brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps)
    assert abs(x - ref) <= 2 * tol


def test_brentq_errors() -> None:
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: math.nan if 0.2 < x < 0.8 else x - 0.5, 0.0, 1.0)
    with pytest.raises(ValueError, match="xtol"):
        brentq(lambda x: x, -1.0, 1.0, xtol=0.0)
    with pytest.raises(ValueError, match="different signs"):  # (f(a)·f(b) underflows to 0)
        brentq(lambda x: 1e-170, 0.0, 1.0)
    with pytest.raises(RuntimeError, match="converge"):
        brentq(lambda x: x - 1e-3, -1.0, 1.0, xtol=1e-300, maxiter=2)


def test_brentq_or_bisect_finds_a_root_of_even_order() -> None:
    """3 (x − c)|x − c| (the inertia of test_approximation's |s − 0.37|³ path) on the bracket
    the switch-point search once gave it: Brent's 100 iterations crawl (a RuntimeError, as
    scipy's brentq there), the fallback bisects to the tolerance; the root is c itself."""
    c, a, b, xtol = 0.37, 0.369140625, 0.3701171875, 8.881784197001252e-16

    def f(x: float) -> float:
        return 3 * (x - c) * abs(x - c)

    with pytest.raises(RuntimeError, match="converge"):
        scipy_brentq(f, a, b, xtol=xtol)
    with pytest.raises(RuntimeError, match="converge"):
        brentq(f, a, b, xtol=xtol)
    assert abs(brentq_or_bisect(f, a, b, xtol=xtol) - c) <= xtol + 4 * 2.2e-16 * c
    assert brentq_or_bisect(lambda x: x - 0.25, 0.0, 1.0, xtol=1e-14) == brentq(
        lambda x: x - 0.25, 0.0, 1.0, xtol=1e-14
    )
    with pytest.raises(ValueError, match="different signs"):
        brentq_or_bisect(lambda x: x * x + 1.0, -1.0, 1.0, xtol=1e-12)


MINIMA = [
    # (f, a, b, exact minimizer)
    (lambda x: (x - 0.3) ** 2, -1.0, 2.0, 0.3),
    (lambda x: -math.sin(x), 0.0, 3.0, 0.5 * math.pi),
    (lambda x: math.cosh(x - 1.7) + 0.1 * (x - 1.7) ** 4, 0.0, 2.0, 1.7),
    (lambda x: x, 0.0, 1.0, 0.0),  # minimum at the bound: approached, never evaluated on it
]


@pytest.mark.parametrize("case", range(len(MINIMA)))
def test_minimize_bounded(case: int) -> None:
    f, a, b, exact = MINIMA[case]
    x, fx = minimize_bounded(f, a, b, xatol=1e-10)
    assert fx == f(x)
    assert a < x < b
    # at a smooth minimum f is flat: x is found to ~sqrt(ε) relative, f to ε
    assert abs(x - exact) <= 1e-7 * max(1.0, abs(exact))
    ref = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": 1e-10})
    assert x == pytest.approx(float(ref.x), abs=1e-7)
    assert fx <= float(ref.fun) + 1e-14 * max(1.0, abs(float(ref.fun)))


def test_minimize_bounded_counts_evaluations_as_scipy() -> None:
    calls = [0]

    def f(x: float) -> float:
        calls[0] += 1
        return math.cos(3.0 * x) + 0.1 * x

    minimize_bounded(f, 0.0, 10.0, xatol=1e-14, maxiter=8)  # (12 needed: the cap binds)
    ours, calls[0] = calls[0], 0
    options = {"maxiter": 8, "xatol": 1e-14}
    ref = minimize_scalar(f, bounds=(0.0, 10.0), method="bounded", options=options)
    assert ours == calls[0] == int(ref.nfev) == 8
    assert minimize_bounded(f, 2.0, 2.0) == (2.0, f(2.0))
