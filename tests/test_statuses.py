"""Problems the seed paper's algorithm cannot solve get a clear status, location and reason.

Expected locations come from closed forms: a pendulum ``I q̈ + mgl sin q = Q`` with
``|Q| ≤ C`` (energy balance).
"""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

import toptrack
from toptrack.limits import ForceLimit
from toptrack.path.implicit import ImplicitPath, SymbolicEquations
from toptrack.system.tensor import TensorSystem


def pendulum(q0: float, q1: float, limit: float) -> toptrack.Problem:
    system = TensorSystem(["q"], [["m*l**2"]], "m*g*l*(1 - cos(q))", {"m": 1.0, "l": 1.0, "g": 1.0})
    path = ImplicitPath(SymbolicEquations(["q"], [], None), [q0], [q1])
    return toptrack.Problem(system, path, [ForceLimit([limit])])


def test_cannot_start_when_gravity_exceeds_the_limit() -> None:
    sol = toptrack.solve(pendulum(1.0, 1.2, 0.8))  # holding needs sin(1.0) = 0.841 > 0.8
    assert sol.status == "infeasible"
    assert sol.location == pytest.approx(1.0)
    assert sol.limit == "Q1"
    assert "needs 0.841471 just to hold the system at rest (limit 0.8;" in sol.message
    assert sol.duration is None
    with pytest.raises(toptrack.NotSolvedError):
        sol.sample(100.0)


def test_cannot_stop_at_the_end() -> None:
    sol = toptrack.solve(pendulum(-1.2, -1.0, 0.8))  # moving toward q = 0, gravity helps
    assert sol.status == "infeasible"
    assert sol.location == pytest.approx(-1.0)
    assert "cannot come to rest at the end" in sol.message


def test_stall_in_the_middle_is_located() -> None:
    # holdable at both ends (sin 1.0, sin 2.2 < 0.9) but not near q = π/2; the motion from rest
    # at 1.0 at full torque stops where the work done equals the potential gained:
    # 0.9 (q − 1) = cos 1 − cos q
    stall = brentq(lambda q: 0.9 * (q - 1.0) - (math.cos(1.0) - math.cos(q)), 1.2, 2.0)
    sol = toptrack.solve(pendulum(1.0, 2.2, 0.9))
    assert sol.status == "infeasible"
    assert sol.location == pytest.approx(stall, rel=1e-9)
    assert "cannot get past" in sol.message
    assert sol.limit == "Q1"
