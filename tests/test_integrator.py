"""The Runge–Kutta integrators on ODEs with known solutions.

Expected values are closed forms: y' = 1 + y² with y(0) = 0 has y = tan t; y' = y cos t with
y(0) = 1 has y = exp(sin t).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from toptrack.integrate.rk import VernerStep, make_stepper, rk_step
from toptrack.integrate.tableaus import VERNER98


def riccati(t: object, y: np.ndarray) -> np.ndarray:
    return 1.0 + y**2


def growth(t: object, y: np.ndarray) -> np.ndarray:
    return y * np.cos(t)


def fixed_step_error(fun, exact, t_end: float, n: int) -> float:  # type: ignore[no-untyped-def]
    h = t_end / n
    y = np.array([[exact(0.0)]])
    t = 0.0
    for _ in range(n):
        y = rk_step(fun, VERNER98, t, y, h)[0]
        t += h
    return abs(float(y[0, 0]) - exact(t_end))


@pytest.mark.parametrize(
    ("fun", "exact", "t_end"),
    [(riccati, math.tan, 1.2), (growth, lambda t: math.exp(math.sin(t)), 6.0)],
)
def test_verner_converges_at_order_nine(fun, exact, t_end) -> None:  # type: ignore[no-untyped-def]
    ns = [6, 12, 24]
    errs = [fixed_step_error(fun, exact, t_end, n) for n in ns]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(len(ns) - 1)]
    # asymptotic order 9: the observed order approaches 9 as h -> 0
    assert 8.3 < orders[-1] < 10.5, (errs, orders)


def test_embedded_error_estimate_is_order_nine_locally() -> None:
    # local error estimate ||b - b_hat|| part scales like h^9 (embedded order 8)
    y0 = np.array([[0.3]])
    ests = [abs(float(rk_step(riccati, VERNER98, 0.0, y0, h)[1][0, 0])) for h in (0.2, 0.1)]
    assert 8.0 < math.log2(ests[0] / ests[1]) < 10.0


def test_dense_output_matches_direct_restep() -> None:
    y0 = np.array([0.0])
    step = VernerStep(riccati, VERNER98, 0.0, y0, 0.2)
    ts = np.linspace(0.0, 0.2, 23)
    dense = step(ts)[0]
    direct = np.array([step.exact(float(t))[0] for t in ts])
    np.testing.assert_allclose(dense, direct, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dense, np.tan(ts), rtol=1e-12)
    assert step(0.2)[0] == step.y1[0]


@pytest.mark.parametrize("method", ["verner98", "dop853"])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_adaptive_stepper_meets_tolerance(method: str, direction: float) -> None:
    stepper = make_stepper(method, growth, 0.0, [1.0], direction, 1e-11, 1e-13)
    worst = 0.0
    while abs(stepper.t) < 10.0:
        step = stepper.step()
        ts = np.linspace(step.t0, step.t1, 7)
        worst = max(worst, float(np.max(np.abs(step(ts)[0] - np.exp(np.sin(ts))))))
    assert worst < 1e-9
    assert stepper.n_steps < 200


def test_truncated_step_restarts_from_same_start() -> None:
    """A step cut at ``t`` ends at its continuous extension's value there (where an event
    located on the extension vanishes), within the step's accuracy of the direct re-step
    and of the exact solution ``tan t``; the cut step's own extension is re-stepped from
    the same start."""
    step = VernerStep(riccati, VERNER98, 0.0, np.array([0.0]), 0.5)
    short = step.truncate(0.3)
    assert short.t1 == 0.3
    assert short.y0 is step.y0
    assert short.y1[0] == step(0.3)[0]
    assert abs(short.y1[0] - step.exact(0.3)[0]) < 1e-12
    assert abs(short.y1[0] - math.tan(0.3)) < 1e-11
    assert abs(short(0.15)[0] - step.exact(0.15)[0]) < 1e-12
    assert abs(short(0.15)[0] - math.tan(0.15)) < 1e-11


def test_dense_output_on_and_beside_an_anchor() -> None:
    """The barycentric formula at a time on an anchor, or a subnormal away from one (where
    its weights, the inverse distances, overflow), gives the anchor's value — the
    interpolant's there to round-off — without a warning, for one time and for many; at
    other times the same value one by one as all at once."""
    import warnings

    from toptrack.integrate.rk import DENSE_NODES, barycentric

    values = np.vstack([np.cos(3 * DENSE_NODES), np.exp(DENSE_NODES)])
    t = np.array([1e-320, 0.0, DENSE_NODES[8], 0.123, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        many = barycentric(values, 0.0, 1.0, t)
        one = np.column_stack([barycentric(values, 0.0, 1.0, float(x)) for x in t])
    assert np.array_equal(many[:, :3], values[:, [0, 0, 8]]) and np.array_equal(
        many[:, 4], values[:, 16]
    )
    np.testing.assert_allclose(many, one, rtol=1e-15, atol=0)
    np.testing.assert_allclose(many[:, 3], [np.cos(0.369), np.exp(0.123)], rtol=1e-12)
