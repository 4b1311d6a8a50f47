"""Several changes of the active limit, ties, and a stalling backward curve.

Problem: a unit point mass in the plane, M = I, on the line q2 = q1 (progress q1 = s), with the
potential Π = G cos q1.  Rows: Q1 = s̈ − G sin s, Q2 = s̈, |Q1| ≤ C1, |Q2| ≤ C2.  With G = 1,
C1 = 1, C2 = 1.5 the largest s̈ is min(1 + sin s, 1.5): the saturated joint changes exactly
where sin s = ½ on the forward curve and where sin s = −½ on the backward one — closed forms
for every event location.  The minimum time comes from tests/reference/phase_plane.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import toptrack
from reference.phase_plane import min_time
from toptrack.limits import ForceLimit
from toptrack.path.implicit import ImplicitPath, SymbolicEquations
from toptrack.system.tensor import TensorSystem

LENGTH = 6 * math.pi


@pytest.fixture(scope="module")
def solution() -> toptrack.Solution:
    system = TensorSystem(["q1", "q2"], [["1", "0"], ["0", "1"]], "G*cos(q1)", {"G": 1.0})
    path = ImplicitPath(
        SymbolicEquations(["q1", "q2"], ["q2 - q1"], "q1"), [0.0, 0.0], [LENGTH, LENGTH]
    )
    return toptrack.solve(toptrack.Problem(system, path, [ForceLimit([1.0, 1.5])]))


def test_minimum_time_matches_the_reference(solution: toptrack.Solution) -> None:
    rows = [lambda s: (1.0, 0.0, -math.sin(s)), lambda s: (1.0, 0.0, 0.0)]
    t1, t_switch, s_switch = min_time(rows, (1.0, 1.5), 0.0, LENGTH)
    assert solution.status == "optimal"
    assert solution.duration == pytest.approx(t1, rel=1e-9)
    switch = next(e for e in solution.events if e.kind == "switch")
    assert switch.t == pytest.approx(t_switch, rel=1e-8)
    assert switch.s == pytest.approx(s_switch, rel=1e-8)


def test_every_change_of_the_saturated_joint_is_located(solution: toptrack.Solution) -> None:
    switch = next(e for e in solution.events if e.kind == "switch")
    changes = [e for e in solution.events if e.kind == "saturation"]
    # closed form: sin s = 1/2 before the switch, sin s = -1/2 after it
    k = np.arange(-1, 5)
    upper = np.sort(
        np.concatenate([math.pi / 6 + 2 * math.pi * k, 5 * math.pi / 6 + 2 * math.pi * k])
    )
    lower = np.sort(
        np.concatenate([7 * math.pi / 6 + 2 * math.pi * k, 11 * math.pi / 6 + 2 * math.pi * k])
    )
    expected = np.concatenate(
        [upper[(upper > 0) & (upper < switch.s)], lower[(lower > switch.s) & (lower < LENGTH)]]
    )
    assert len(changes) == len(expected) >= 6
    np.testing.assert_allclose([e.s for e in changes], expected, rtol=0, atol=1e-9)
    for e in changes:
        assert e.detail in (
            "Q1 upper → Q2 upper",
            "Q2 upper → Q1 upper",
            "Q1 lower → Q2 lower",
            "Q2 lower → Q1 lower",
        )


def test_limits_hold_and_tolerance_converges(solution: toptrack.Solution) -> None:
    assert solution.checks.relative_violations["force"] < 1e-12
    assert solution.checks.simulation.max_deviation < 1e-8
    fine = toptrack.solve(solution.problem, rtol=1e-12, verify=False).duration
    assert abs(fine - solution.duration) / fine < 1e-9


def test_identical_rows_tie_without_spurious_events() -> None:
    # Q1 = Q2 = s̈ (M = I on q2 = q1): |s̈| ≤ 1 over 1 m: bang-bang, t1 = 2 s
    system = TensorSystem(["q1", "q2"], [["1", "0"], ["0", "1"]])
    path = ImplicitPath(SymbolicEquations(["q1", "q2"], ["q2 - q1"], "q1"), [0.0, 0.0], [1.0, 1.0])
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit([1.0, 1.0])]))
    assert sol.duration == pytest.approx(2.0, rel=1e-13)
    assert [e.kind for e in sol.events] == ["switch"]


def test_backward_curve_that_stalls_means_the_end_cannot_be_reached() -> None:
    # pendulum q̈ = Q − sin q from 2.2 down to 1.0, |Q| ≤ 0.9: braking into q = 1.0 fails from
    # above the q* where the work of full braking, 0.9 (q* − 1), equals cos 1 − cos q*
    from scipy.optimize import brentq

    stall = brentq(lambda q: 0.9 * (q - 1.0) - (math.cos(1.0) - math.cos(q)), 1.2, 2.0)
    system = TensorSystem(["q"], [["1"]], "1 - cos(q)")
    path = ImplicitPath(SymbolicEquations(["q"], [], None), [2.2], [1.0])
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit([0.9])]))
    assert sol.status == "infeasible"
    assert sol.location == pytest.approx(stall, rel=1e-9)
    assert "cannot come to rest at the end" in sol.message
    assert f"q = {stall:.6f}"[:10] in sol.message
