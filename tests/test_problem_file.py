"""YAML problem files: the paper's examples, expressions as numbers, synonyms."""

from __future__ import annotations

import os

import pytest
import yaml

import toptrack
from conftest import EXAMPLES


def test_examples_load_and_solve_like_the_problems_built_in_code(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    # the file ends are the paper's rounded angles (27), the code ends the exact IK of (23):
    # the times differ by the rounding only (the two ends move by < 2e-6 rad)
    for case in ("a", "b"):
        problem = toptrack.load(os.path.join(EXAMPLES, f"paper_case_{case}.yaml"))
        assert problem.name == f"paper_case_{case}"
        sol = toptrack.solve(problem, verify=False)
        assert sol.duration == pytest.approx(paper_solutions[case].duration, rel=2e-6)
    exact = toptrack.load(os.path.join(EXAMPLES, "paper_case_a_tip_x.yaml"))
    sol = toptrack.solve(exact, verify=False)
    assert sol.duration == pytest.approx(paper_solutions["a"].duration, rel=1e-10)  # same problem


def test_parameters_may_be_expressions_of_earlier_parameters() -> None:
    text = """
system:
  coordinates: [x]
  parameters: {m: 2.0, w: "sqrt(m)*pi", c: "w/pi"}
  mass_matrix: [["m"]]
path:
  constraints: []
  start: {q: [0]}
  end: {q: ["c"]}
limits:
  force: ["2*m"]
"""
    problem = toptrack.loads(text)
    assert problem.system.parameters["c"] == pytest.approx(2.0**0.5)
    # double integrator ẍ = Q/m, |Q| ≤ 2m ⇒ |ẍ| ≤ 2: bang-bang over distance D takes 2√(D/2)
    sol = toptrack.solve(problem)
    assert sol.duration == pytest.approx(2 * (2.0**0.5 / 2) ** 0.5, rel=1e-12)


def _case_a() -> dict:  # type: ignore[type-arg]
    with open(os.path.join(EXAMPLES, "paper_case_a.yaml")) as fh:
        return yaml.safe_load(fh)  # type: ignore[no-any-return]


def test_torque_is_a_synonym_of_force_and_inf_is_unbounded() -> None:
    data = _case_a()
    data["limits"] = {"torque": [3.0, ".inf"]}
    problem = toptrack.loads(yaml.safe_dump(data))
    sol = toptrack.solve(problem, verify=False)
    # Q2 never binds in case (a), so dropping its bound changes nothing
    ref = toptrack.solve(toptrack.load(os.path.join(EXAMPLES, "paper_case_a.yaml")), verify=False)
    assert sol.duration == pytest.approx(ref.duration, rel=1e-12)
    data["limits"] = {"torque": [3.0, 2.0], "force": [3.0, 2.0]}
    with pytest.raises(toptrack.SchemaError, match=r"limits\.torque"):
        toptrack.loads(yaml.safe_dump(data))


def test_solver_options_in_the_file_are_used(tmp_path) -> None:  # type: ignore[no-untyped-def]
    data = _case_a()
    data["solver"] = {"rtol": 1e-8, "method": "dop853"}
    problem = toptrack.loads(yaml.safe_dump(data))
    assert problem.metadata["rtol"] == 1e-8 and problem.metadata["method"] == "dop853"


def test_spline_example_with_every_limit_kind(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import numpy as np

    problem = toptrack.load(os.path.join(EXAMPLES, "arm_spline_vertical.yaml"))
    sol = toptrack.solve(problem)
    assert sol.status == "optimal" and sol.checks.passed
    assert set(sol.checks.violations) == {"force", "velocity", "acceleration"}
    report = sol.to_dict()
    for kind in ("force", "velocity", "acceleration"):
        assert report[f"max_{kind}_violation_relative"] <= 1e-9
    # the reported forces are the actuator forces (friction included): where a torque limit
    # is the saturated one they sit exactly on it
    motion = sol.evaluate(np.linspace(0, sol.events[0].t, 50))
    np.testing.assert_allclose(motion.force[:, 1], 25.0, rtol=1e-12)


def test_boundary_velocities_from_the_file() -> None:
    text = """
system: {coordinates: [x], mass_matrix: [["1"]]}
path: {constraints: [], start: {q: [0]}, end: {q: [1]}, start_velocity: 0.5, end_velocity: 0.5}
limits: {force: [1.0]}
"""
    sol = toptrack.solve(toptrack.loads(text))
    # from 0.5 up to v_p and back to 0.5 over 1 m at 1 m/s²: v_p = √1.25
    assert sol.duration == pytest.approx(2 * (1.25**0.5 - 0.5), rel=1e-12)
