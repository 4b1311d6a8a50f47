"""Cartesian robot paths end to end (issue 4): problem files, the solve, its checks.

Expected values: the same UR5 line given implicitly (5 equations in 6 joints, Newton only at
the end) and as a cubic spline through a dense joint-space sampling of it must have the same
minimum time (to 1e-6; the sampled path's interpolation error is O(h⁶)).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import toptrack
from conftest import EXAMPLES
from toptrack.errors import InputError
from toptrack.io.problem_file import loads

pytest.importorskip("pinocchio")


@pytest.fixture(scope="module")
def line_solution() -> toptrack.Solution:
    return toptrack.solve(toptrack.load(os.path.join(EXAMPLES, "ur5_line.yaml")))


def test_ur5_line_is_tracked_at_round_off(line_solution: toptrack.Solution) -> None:
    sol = line_solution
    assert sol.status == "optimal", sol.message
    dev = sol.checks.cartesian_deviation
    assert dev is not None and dev["position"] <= 1e-12 and dev["orientation"] <= 1e-12
    assert sol.checks.simulation.max_deviation <= 1e-8  # Pinocchio ABA with the torques
    for kind, value in sol.checks.relative_violations.items():
        assert value <= 1e-9, kind
    out = sol.to_dict()
    assert out["max_cartesian_position_deviation"] == dev["position"]


def test_implicit_line_and_its_joint_space_sampling_agree(
    line_solution: toptrack.Solution,
) -> None:
    """The line sampled in joint space — q, q′, q″ at 11 points, joined by scipy's quintic
    Hermite ``BPoly.from_derivatives`` (interpolation error O(h⁶), C² at the samples) — is an
    explicit path with its own dynamics evaluations: the minimum times must agree to 1e-6
    (measured: 6e-9).  (A cubic spline through many more samples agrees as well but is slow
    today: every knot restarts the integration — issue 6.)"""
    from scipy.interpolate import BPoly

    from toptrack.path.explicit import CallablePath

    problem = line_solution.problem
    s = np.linspace(problem.path.s_start, problem.path.s_end, 11)
    q, dq, ddq = problem.path.evaluate(s)
    poly = BPoly.from_derivatives(s, np.stack([q, dq, ddq], axis=1))
    sampled_path = CallablePath(
        poly,
        poly.derivative(1),
        poly.derivative(2),
        s[0],
        s[-1],
        problem.system.coordinates,
        breakpoints=s[1:-1],
    )
    sampled = toptrack.solve(toptrack.Problem(problem.system, sampled_path, problem.limits))
    assert sampled.status == "optimal", sampled.message
    assert sampled.duration == pytest.approx(line_solution.duration, rel=1e-6)


UR5 = """
system: {robot: ur5}
path:
  start: {q: [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]}
  %s
limits: {torque: urdf}
"""


@pytest.mark.parametrize(
    ("path", "field", "words"),
    [
        (
            "line: {direction: [0, 1, 0], length: 0.3}\n  arc: {center: [0,0,0], axis: [0,0,1], "
            "angle: 1}",
            "path.line",
            "exactly one of line: or arc:",
        ),
        ("frame: nowhere\n  line: {direction: [0, 1, 0], length: 0.3}", "path.frame", "nowhere"),
        ("line: {direction: [0, 0, 0], length: 0.3}", "path.line.direction", ""),
        ("line: {direction: [0, 1, 0], length: -0.3}", "path.line.length", ""),
        (
            "line: {direction: [0, 1, 0], length: 0.3}\n  orientation: free",
            "path.equations",
            "missing",
        ),
        (
            "line: {direction: [0, 1, 0], length: 0.1}\n  orientation: free\n  equations: "
            "['wrist_3_joint - 1', 'wrist_1_joint + 1.9', 'wrist_2_joint + 1.57']",
            "path.start.q",
            "not on the path",
        ),
        (
            "line: {direction: [0, 1, 0], length: 0.3}\n  waypoints: [[0], [1]]",
            "path.waypoints",
            "cannot be combined",
        ),
    ],
)
def test_cartesian_yaml_errors_name_the_field(path: str, field: str, words: str) -> None:
    with pytest.raises(InputError) as info:
        loads(UR5 % path)
    assert info.value.field == field, str(info.value)
    assert words in str(info.value)


def test_cartesian_path_needs_a_robot_model_and_a_start() -> None:
    text = (
        "system: {coordinates: [x, y], mass_matrix: [[1, 0], [0, 1]]}\n"
        "path: {frame: tool0, line: {direction: [1, 0, 0], length: 1}, start: {q: [0, 0]}}\n"
        "limits: {torque: [1, 1]}\n"
    )
    with pytest.raises(InputError) as info:
        loads(text)
    assert info.value.field == "path.frame" and "robot model" in str(info.value)
    with pytest.raises(InputError) as info:
        loads(
            UR5.replace("start: {q: [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]}", "")
            % "line: {to: [0.6, 0.2, 0.3]}"
        )
    assert info.value.field == "path.start.q"


def test_panda_line_needs_one_more_equation_and_takes_it_from_yaml() -> None:
    base = (
        "system: {robot: panda}\n"
        "path:\n"
        "  start: {q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]}\n"
        "  line: {direction: [0, 1, 0], length: 0.2}\n%s"
        "limits: {torque: urdf, velocity: urdf}\n"
    )
    with pytest.raises(InputError) as info:
        loads(base % "")
    assert info.value.field == "path.equations" and "1 equation(s) missing" in str(info.value)
    # the Panda's self-motion here leaves joints 2, 4 and 6 still (computed from the
    # 6 × 7 Jacobian's null space): fixing joint 2 adds nothing the line does not fix
    with pytest.raises(InputError) as info:
        loads(base % "  equations: ['panda_joint2 + 0.785']\n")
    assert info.value.field == "path.equations" and "not independent" in str(info.value)
    problem = loads(base % "  equations: ['panda_joint1 - 0.1*panda_joint3']\n")
    q = problem.path.evaluate(np.linspace(problem.path.s_start, problem.path.s_end, 11))[0]
    assert np.allclose(q[:, 0], 0.1 * q[:, 2], atol=1e-14)
    assert problem.path.s_end == pytest.approx(0.2, abs=1e-15)


def test_a_cartesian_start_at_a_wrist_singularity_is_named_clearly() -> None:
    """UR5 with q5 = 0: joints 4 and 6 are aligned, the 6×6 Jacobian of the path equations is
    singular (a review saw the end-point Newton run off to |q| ~ 1e43 and a message about
    monotonicity instead)."""
    text = UR5.replace("-1.57, 0.0]}", "0.0, 0.0]}") % "line: {direction: [0, 1, 0], length: 0.2}"
    assert "0.0, 0.0]}" in text
    with pytest.raises(InputError) as info:
        loads(text)
    assert info.value.field == "path.start.q"
    assert "kinematic singularity" in str(info.value)
