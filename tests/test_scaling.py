"""Scale invariance and determinism (design.md §4, failure modes 4 and 10).

Expected values: a double integrator m ẍ = Q, |Q| ≤ C, rest to rest over a distance D takes
2√(D m / C) (bang-bang); the seed's arm with l → λl and C → λ²C has M → λ²M along the same
joint path, so the same minimum time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import toptrack
from conftest import DEG, LINE, TIP_X
from toptrack.limits import ForceLimit
from toptrack.path.implicit import EndPoint, ImplicitPath, SymbolicEquations
from toptrack.system.tensor import TensorSystem


@pytest.mark.parametrize("distance", [1e-12, 1e-8, 1e-3, 1.0, 1e3, 1e8])
def test_double_integrator_at_every_scale(distance: float) -> None:
    system = TensorSystem(["x"], [["2"]])
    path = ImplicitPath(SymbolicEquations(["x"], [], None), [0.0], [distance])
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit([3.0])]))
    assert sol.status == "optimal"
    assert sol.duration == pytest.approx(2 * math.sqrt(distance * 2 / 3.0), rel=1e-12)
    assert sol.checks.violations["force"] <= 3.0 * 1e-15
    assert sol.checks.simulation.final_position_error <= 1e-9 * distance


@pytest.mark.parametrize("distance", [1e3, 1e9])
def test_a_long_cruise_is_verified_in_local_time(distance: float) -> None:
    """Trapezoid, closed form T = D/v + v/a: a motion of 2e9 s once failed verification, the
    simulation's absolute clock having no room for its steps."""
    from toptrack.limits import VelocityLimit

    system = TensorSystem(["x"], [["2"]])
    path = ImplicitPath(SymbolicEquations(["x"], [], None), [0.0], [distance])
    limits = [ForceLimit([3.0]), VelocityLimit([0.5])]
    sol = toptrack.solve(toptrack.Problem(system, path, limits))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(distance / 0.5 + 0.5 / 1.5, rel=1e-12)
    assert sol.checks.simulation.final_position_error <= 1e-9 * distance


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_scaled_arm_has_the_same_minimum_time(scale: float, paper_solutions) -> None:  # type: ignore[no-untyped-def]
    params = {"m": 1.0, "l": scale}
    arm = TensorSystem(
        ["q1", "q2"],
        [["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"], ["m*l**2*(1 + cos(q2))", "m*l**2"]],
        0,
        params,
    )
    eq = SymbolicEquations(["q1", "q2"], [LINE], TIP_X, params)
    path = ImplicitPath(
        eq,
        EndPoint(progress=0.75 * scale, guess=[15.8 * DEG, 86.4 * DEG]),
        EndPoint(progress=0.5 * scale, guess=[33.8 * DEG, 75.5 * DEG]),
    )
    sol = toptrack.solve(
        toptrack.Problem(arm, path, [ForceLimit([3.0 * scale**2, 0.65 * scale**2])])
    )
    ref = paper_solutions["b"]
    assert sol.duration == pytest.approx(ref.duration, rel=1e-11)
    np.testing.assert_allclose([e.t for e in sol.events], [e.t for e in ref.events], rtol=1e-9)


def test_same_input_same_output_bit_for_bit(paper_problems) -> None:  # type: ignore[no-untyped-def]
    first = toptrack.solve(paper_problems["b"], verify=False)
    second = toptrack.solve(paper_problems["b"], verify=False)
    assert first.duration == second.duration
    a, b = first.sample(997.0), second.sample(997.0)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.force, b.force)


def test_an_offset_progress_variable_keeps_the_accuracy(paper_problems, paper_solutions) -> None:  # type: ignore[no-untyped-def]
    # the same path with progress x + 1e6: the phase plane is integrated relative to its start,
    # so only the rounding of s itself (ε·1e6 ≈ 2e-10 of a 0.25 m motion) is lost
    base = paper_problems["b"]
    eq = SymbolicEquations(["q1", "q2"], [LINE], f"{TIP_X} + 1e6", {"l": 1.0})
    path = ImplicitPath(eq, base.path.q_start, base.path.q_end)
    problem = toptrack.Problem(base.system, path, base.limits)
    coarse = toptrack.solve(problem)
    fine = toptrack.solve(problem, rtol=1e-12, verify=False)
    assert abs(coarse.duration - fine.duration) / fine.duration < 1e-9
    assert coarse.duration == pytest.approx(paper_solutions["b"].duration, rel=1e-8)
    assert [e.kind for e in coarse.events] == ["saturation", "switch"]
    # the planned force on a saturated arc, evaluated where s is off by its rounding
    # (ε·1e6 ≈ 2.2e-10 on a 0.25 m path), misses its bound by about that share of it:
    # ~1e-9 (measured 7.6e-12 on an AVX2 machine; 1e-15 without the offset).
    assert coarse.checks.relative_violations["force"] < 1e6 * np.finfo(float).eps / 0.25
