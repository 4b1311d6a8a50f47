"""The seed paper's example (Section 5), reproduced and checked independently.

Independent references (tests/reference/two_link_line.py, which does not import toptrack):
* ``phase_plane_min_time``: the arm on an *explicit* closed-form path (law-of-cosines IK,
  exact derivatives), textbook dynamics, curves integrated with scipy's DOP853 in the
  (p, ṗ²) plane and timed separately;
* ``extrapolated_min_time``: the exact optimum of the standard first-order discretization
  (TOPP-RA's scheme) on grids of 2¹⁰…2¹⁷ intervals, Richardson-extrapolated (slow test).
The paper's figures are rounded to 3 decimals: compared to ±5e-4 where they are right.
"""

from __future__ import annotations

import pytest

import toptrack


@pytest.fixture(scope="module")
def reference_times() -> dict[str, float]:
    from reference.two_link_line import phase_plane_min_time

    return {"a": phase_plane_min_time(3.0, 2.0)[0], "b": phase_plane_min_time(3.0, 0.65)[0]}


@pytest.fixture(scope="module")
def reference_events() -> dict[str, tuple[list[float], float]]:
    from reference.two_link_line import forward_event_times

    return {"a": forward_event_times(3.0, 2.0), "b": forward_event_times(3.0, 0.65)}


def test_case_a_minimum_time_break_and_saturation(  # type: ignore[no-untyped-def]
    paper_solutions, reference_times, reference_events
) -> None:
    import numpy as np

    sol = paper_solutions["a"]
    assert sol.status == "optimal"
    assert sol.duration == pytest.approx(reference_times["a"], rel=1e-9)
    assert sol.duration == pytest.approx(1.042, abs=5e-4)  # paper
    switches = [e for e in sol.events if e.kind == "switch"]
    assert [e.kind for e in sol.events] == ["switch"]
    assert switches[0].t == pytest.approx(0.521, abs=5e-4)  # paper: break at 0.521 s
    changes, t_switch = reference_events["a"]
    assert changes == [] and switches[0].t == pytest.approx(t_switch, rel=1e-9)
    assert "Q1 upper → Q1 lower" in switches[0].detail
    # Q1 saturated throughout: |Q1| = 3 on a fine sampling, computed by inverse dynamics
    motion = sol.evaluate(np.linspace(0.0, sol.duration, 5001))
    np.testing.assert_allclose(np.abs(motion.force[:, 0]), 3.0, rtol=1e-12)
    assert np.all(np.abs(motion.force[:, 1]) < 2.0)


def test_case_b_structure_matches_the_paper(  # type: ignore[no-untyped-def]
    paper_solutions, reference_times, reference_events
) -> None:
    sol = paper_solutions["b"]
    assert sol.status == "optimal"
    assert [(e.kind, e.detail.split(" (")[0]) for e in sol.events] == [
        ("saturation", "Q2 upper → Q1 upper"),
        ("switch", "maximum → minimum progress acceleration"),
    ]
    sat, switch = sol.events
    changes, t_switch = reference_events["b"]
    assert sat.t == pytest.approx(changes[0], rel=1e-9)
    assert switch.t == pytest.approx(t_switch, rel=1e-9)
    # the paper: Q2 upper until "0.396 s" — the reference gives 0.395021, 1e-3 earlier
    assert sat.t == pytest.approx(0.396, abs=1.5e-3)
    assert switch.t == pytest.approx(0.543, abs=5e-4)  # paper: Q1 upper until 0.543 s
    assert "Q1 upper → Q1 lower" in switch.detail
    assert sol.duration == pytest.approx(reference_times["b"], rel=1e-9)


def test_case_b_paper_time_is_inconsistent_with_case_a(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    """The paper's t₁ = 1.069 s for (b) cannot hold.

    The final phase of both cases is the same motion (Q1 at its lower bound, integrated back
    from rest at the end; Q2 stays within 0.65 there), so the final phase of (b), which starts
    later on the path, is shorter than that of (a).  Hence t₁(b) < t′(b) + t″(a).
    """
    a, b = paper_solutions["a"].result, paper_solutions["b"].result
    assert b.t_backward < a.t_backward
    bound = 0.543 + a.t_backward  # using even the paper's own switch time for (b)
    assert bound < 1.069 - 1e-3
    assert paper_solutions["b"].duration < bound


def test_tightening_the_tolerance_100x_changes_the_time_by_less_than_1e_9(paper_problems) -> None:  # type: ignore[no-untyped-def]
    for problem in paper_problems.values():
        coarse = toptrack.solve(problem, rtol=1e-10, verify=False).duration
        fine = toptrack.solve(problem, rtol=1e-12, verify=False).duration
        assert abs(coarse - fine) / fine < 1e-9


def test_dop853_cross_check_agrees(paper_problems, paper_solutions) -> None:  # type: ignore[no-untyped-def]
    for case, problem in paper_problems.items():
        other = toptrack.solve(problem, method="dop853", rtol=1e-12, verify=False)
        assert other.duration == pytest.approx(paper_solutions[case].duration, rel=1e-9)
        assert [e.kind for e in other.events] == [e.kind for e in paper_solutions[case].events]


def test_limits_and_path_hold_on_dense_resampling(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    for sol in paper_solutions.values():
        checks = sol.checks
        steps = len(sol.result.time_law.segments)
        assert checks.dense_points >= 100 * steps
        assert checks.relative_violations["force"] < 1e-12
        assert checks.max_path_residual < 1e-10


def test_forward_simulation_tracks_the_path_and_ends_at_rest(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    for sol in paper_solutions.values():
        sim = sol.checks.simulation
        assert sim.max_path_residual < 1e-9
        assert sim.max_deviation < 1e-9
        assert sim.final_position_error < 1e-9
        assert sim.final_velocity_error < 1e-9


def test_the_time_does_not_depend_on_the_progress_variable(paper_problems, paper_solutions) -> None:  # type: ignore[no-untyped-def]
    from conftest import LINE
    from toptrack.path.implicit import ImplicitPath, SymbolicEquations

    base = paper_problems["a"]
    eq = SymbolicEquations(["q1", "q2"], [LINE], "q1", {"l": 1.0})
    path = ImplicitPath(eq, base.path.q_start, base.path.q_end)
    problem = toptrack.Problem(base.system, path, base.limits)
    sol = toptrack.solve(problem, verify=False)
    assert sol.duration == pytest.approx(paper_solutions["a"].duration, rel=1e-10)


def test_sampling_at_a_control_rate(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    import numpy as np

    sol = paper_solutions["a"]
    samples = sol.sample(500.0)
    assert samples.t[0] == 0.0 and samples.t[-1] >= sol.duration > samples.t[-2]
    np.testing.assert_allclose(np.diff(samples.t), 1 / 500.0, rtol=1e-12)
    np.testing.assert_allclose(samples.q[0], sol.problem.path.q_start, atol=1e-15)
    np.testing.assert_allclose(samples.q[-1], sol.problem.path.q_end, atol=1e-12)
    np.testing.assert_allclose(samples.qd[[0, -1]], 0.0, atol=1e-12)
    assert np.all(np.abs(samples.force) <= np.array([3.0, 2.0]) * (1 + 1e-12))
    # q̇ is the derivative of q: compare with central differences of the samples
    fd = (samples.q[2:-2] - samples.q[:-4]) / (2 / 500.0)
    np.testing.assert_allclose(fd, samples.qd[1:-3], atol=2e-3)


@pytest.mark.slow
def test_fine_grid_discretization_confirms_both_cases(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    from reference.two_link_line import extrapolated_min_time

    for case, limits in (("a", (3.0, 2.0)), ("b", (3.0, 0.65))):
        value, err = extrapolated_min_time(*limits)
        assert err < 1e-7
        assert paper_solutions[case].duration == pytest.approx(value, abs=3 * err + 1e-9)
