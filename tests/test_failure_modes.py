"""The remaining failure modes of design.md §4 with independent expected outcomes.

* A path that reverses, q(s) = (s − c)² under |q̈| ≤ 1: the joint must come to rest at the
  reversal (q̇ = q′ṡ = 0 there automatically) while q̈ keeps its sign through it, so the
  motion is two rest-to-rest bang-bang moves over c² and (1 − c)²: T = 2c + 2(1 − c) = 2.
  The reversal is a zero-inertia point of the acceleration row (a = q′ = 0).
* A corner (q′ jumps): a clear error, never a spike.
* Near-duplicate spline waypoints and a path that almost closes on itself: compared with the
  independent fine-grid reference (tests/reference/fine_grid.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import toptrack
from reference.fine_grid import extrapolated_time
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.path.explicit import CallablePath, SplinePath
from toptrack.path.implicit import ImplicitPath, SymbolicEquations
from toptrack.system.tensor import TensorSystem

POINT_MASS = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]])


@pytest.mark.parametrize("c", [0.5, 0.4321])
def test_path_reversal_stops_the_joint_without_a_spike(c: float) -> None:
    path = CallablePath(
        lambda s: ((s - c) ** 2)[:, None],
        lambda s: (2 * (s - c))[:, None],
        lambda s: np.full((len(s), 1), 2.0),
        0.0,
        1.0,
        ["q"],
    )
    sol = toptrack.solve(
        toptrack.Problem(TensorSystem(["q"], [["1"]]), path, [AccelerationLimit([1.0])])
    )
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(2.0, rel=1e-10)
    assert sol.checks.relative_violations["acceleration"] < 1e-12
    # the joint rests at the reversal (q′ = 0): a cusp, located to round-off
    assert any(e.kind == "cusp" and e.s == pytest.approx(c, abs=1e-12) for e in sol.events)
    motion = sol.evaluate(np.linspace(0.0, sol.duration, 4001))
    assert np.max(np.abs(motion.qdd)) <= 1.0 + 1e-12  # no spike anywhere


def test_a_corner_is_rejected_clearly() -> None:
    with pytest.raises(toptrack.PathError, match=r"breakpoints\[0\]: is a corner of the path"):
        CallablePath(
            lambda s: np.column_stack([s, np.abs(s - 0.5)]),
            lambda s: np.column_stack([np.ones_like(s), np.sign(s - 0.5)]),
            lambda s: np.zeros((len(s), 2)),
            0.0,
            1.0,
            ["x", "y"],
            breakpoints=[0.5],
        )


def test_near_duplicate_waypoints() -> None:
    wp = np.array([[0, 0], [0.5, 0.2], [0.5 + 1e-9, 0.2 + 1e-9], [1.0, 0.0], [1.2, 0.8]])
    path = SplinePath(wp, coordinates=["x", "y"])
    vmax, amax = np.array([1.0, 1.0]), np.array([1.0, 1.0])

    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, dq, ddq = path.evaluate(s)
        return dq, ddq, np.zeros_like(dq)

    def cap(s: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.min(vmax / np.abs(path.evaluate(s)[1]), axis=1)

    value, err = extrapolated_time(rows, -amax, amax, 0.0, 1.0, cap=cap)
    sol = toptrack.solve(
        toptrack.Problem(POINT_MASS, path, [AccelerationLimit(amax), VelocityLimit(vmax)])
    )
    assert sol.status == "optimal" and sol.checks.passed
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9)


@pytest.mark.slow
def test_a_path_that_almost_closes_on_itself() -> None:
    a0, a1 = -math.pi + 0.05, math.pi - 0.05

    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a = np.column_stack([-np.sin(s), np.cos(s)])
        return a, np.column_stack([-np.cos(s), -np.sin(s)]), np.zeros_like(a)

    value, err = extrapolated_time(rows, [-1, -1], [1, 1], a0, a1)
    eq = SymbolicEquations(["x", "y"], ["x**2 + y**2 - 1"], "atan2(y, x)")
    path = ImplicitPath(eq, [math.cos(a0), math.sin(a0)], [math.cos(a1), math.sin(a1)])
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, [ForceLimit([1.0, 1.0])]))
    assert sol.status == "optimal" and sol.checks.passed
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9)
    assert [p.kind for p in sol.result.switch_points].count("singular") == 3


PENDULUM = TensorSystem(["x"], [["1"]], "-cos(x)")  # unit pendulum: gravity torque sin x


def _reversal_at_the_top(c: float, sign: float) -> CallablePath:
    """θ(s) = π/2 + sign·2(s − c)²: the pendulum swings to the horizontal-arm top and back."""
    return CallablePath(
        lambda s: (np.pi / 2 + sign * 2 * (s - c) ** 2)[:, None],
        lambda s: (sign * 4 * (s - c))[:, None],
        lambda s: np.full((len(s), 1), sign * 4.0),
        0.0,
        1.0,
        ["x"],
    )


def test_a_cusp_passable_only_while_moving_is_not_called_infeasible() -> None:
    """At the reversal (θ = π/2, gravity torque 1 > the limit 0.99) the joint cannot be held,
    but it passes while the path accelerates: 0.0025 ≤ ṡ² ≤ 0.4975 there (b ṡ² + c = −4ṡ² + 1
    within ±0.99).  A review found this reported 'infeasible' (the MVC check saw ṡ = 0 at the
    cusp, which lay on its sampling).  Expected value: the fine-grid reference on the rows
    a = θ′, b = θ″, c = sin θ (with a velocity cap of 50 where the MVC is infinite)."""
    path = _reversal_at_the_top(0.5, -1.0)

    def rows(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, dq, ddq = path.evaluate(x)
        return dq, ddq, np.sin(q)

    value, err = extrapolated_time(
        rows, [-0.99], [0.99], 0.0, 1.0, cap=lambda x: np.full(x.shape, 50.0)
    )
    sol = toptrack.solve(toptrack.Problem(PENDULUM, path, [ForceLimit([0.99])]))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9 * value)


def test_a_cusp_no_path_velocity_can_pass_is_infeasible_there() -> None:
    """θ = π/2 + 2(s − 0.5003)²: at the reversal b ṡ² + c = 4ṡ² + 1 ≥ 1 > 0.95 for every ṡ."""
    sol = toptrack.solve(
        toptrack.Problem(PENDULUM, _reversal_at_the_top(0.5003, 1.0), [ForceLimit([0.95])])
    )
    assert sol.status == "infeasible", sol.message
    assert sol.limit == "Q1" and sol.location == pytest.approx(0.5003, abs=1e-12)
    assert "reverses in joint space" in sol.message
