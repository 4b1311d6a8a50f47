"""Implicit trajectories (eq. 6): tracing, projection, derivatives, end points, diagnostics.

Expected values: the closed-form inverse kinematics of the two-link arm on the line x + y = 2l
(tests/reference/two_link_line.py, exact sympy derivatives of the law-of-cosines solution), the
paper's eq. (27), and curves whose turning or singular points are known in closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DEG, LINE, TIP_X
from toptrack.errors import KinematicsError, PathError
from toptrack.path.implicit import EndPoint, ImplicitPath, SymbolicEquations


@pytest.fixture(scope="module")
def tip_path() -> ImplicitPath:
    eq = SymbolicEquations(["q1", "q2"], [LINE], TIP_X, {"l": 1.0})
    return ImplicitPath(
        eq,
        EndPoint(progress=0.75, guess=[15 * DEG, 85 * DEG]),
        EndPoint(progress=0.5, guess=[35 * DEG, 75 * DEG]),
    )


def test_decreasing_progress_variable_gives_increasing_parameter(tip_path: ImplicitPath) -> None:
    assert tip_path.direction == -1.0
    assert (tip_path.s_start, tip_path.s_end) == (-0.75, -0.5)
    np.testing.assert_allclose(tip_path.progress([-0.75, -0.5]), [0.75, 0.5])


def test_end_points_by_inverse_kinematics_match_closed_form_and_paper(
    tip_path: ImplicitPath,
) -> None:
    from reference.two_link_line import ik_tip

    for q, x in ((tip_path.q_start, 0.75), (tip_path.q_end, 0.5)):
        np.testing.assert_allclose(q, ik_tip(x, 2.0 - x), atol=1e-13)
    # the paper's eq. (27), printed to 1e-4 degree
    np.testing.assert_allclose(tip_path.q_start / DEG, [15.8279, 86.4167], atol=5e-5)
    np.testing.assert_allclose(tip_path.q_end / DEG, [33.8038, 75.5225], atol=5e-5)


def test_interior_points_and_derivatives_match_closed_form(tip_path: ImplicitPath) -> None:
    from reference.two_link_line import d2q_dx2, dq_dx, q_of_x

    x = np.linspace(0.75, 0.5, 41)
    q, dq, ddq = tip_path.evaluate(-x)
    np.testing.assert_allclose(q, q_of_x(x).T, atol=2e-15)
    np.testing.assert_allclose(dq, -dq_dx(x).T, rtol=1e-12, atol=1e-13)  # s = −x
    np.testing.assert_allclose(ddq, d2q_dx2(x).T, rtol=1e-11, atol=1e-12)


def test_residual_stays_at_round_off(tip_path: ImplicitPath) -> None:
    s = np.linspace(tip_path.s_start, tip_path.s_end, 2001)
    q = tip_path.evaluate(s)[0]
    assert np.max(np.abs(tip_path.residual(q))) < 2e-15  # a few ulp of the terms (~2)
    # and the progress value is exactly the requested one
    x = np.cos(q[:, 0]) + np.cos(q[:, 0] + q[:, 1])
    np.testing.assert_allclose(x, -s, atol=2e-16)


def test_rounded_end_configurations_are_projected_onto_the_path() -> None:
    eq = SymbolicEquations(["q1", "q2"], [LINE], None, {"l": 1.0})
    path = ImplicitPath(eq, [15.8279 * DEG, 86.4167 * DEG], [33.8038 * DEG, 75.5225 * DEG])
    assert 0 < path.start_offset < 2e-6 and 0 < path.end_offset < 2e-6
    assert path.q_start[0] == 15.8279 * DEG  # q1 is the progress variable: kept
    assert abs(path.residual(path.q_start)[0, 0]) < 1e-15


def test_one_coordinate_needs_no_equations() -> None:
    path = ImplicitPath(SymbolicEquations(["x"], [], None), [0.5], [2.0])
    q, dq, ddq = path.evaluate(np.array([0.5, 1.0, 2.0]))
    np.testing.assert_allclose(q[:, 0], [0.5, 1.0, 2.0])
    np.testing.assert_allclose(dq, 1.0)
    np.testing.assert_allclose(ddq, 0.0)


def test_non_monotone_progress_is_reported_at_the_turning_point() -> None:
    # y = x³ − 3x has a local maximum y = 2 at x = −1: y (the progress) turns there
    eq = SymbolicEquations(["x", "y"], ["y - (x**3 - 3*x)"], "y")
    with pytest.raises(PathError, match="stops being monotone") as info:
        ImplicitPath(eq, [-2.0, -2.0], [3.0, 18.0])
    assert info.value.progress == pytest.approx(2.0, abs=1e-9)
    np.testing.assert_allclose(info.value.q, [-1.0, 2.0], atol=1e-6)


def test_rank_loss_of_the_tangent_is_reported_with_location() -> None:
    # x² − y² = 0 is two lines crossing at the origin, where ∇f = 0
    eq = SymbolicEquations(["x", "y"], ["x**2 - y**2"], "x")
    with pytest.raises(PathError, match="tangent loses rank") as info:
        ImplicitPath(eq, [-1.0, -1.0], [1.0, 1.0])
    assert abs(info.value.progress) < 1e-7
    assert np.linalg.norm(info.value.q) < 1e-7


def test_end_on_another_branch_is_reported() -> None:
    # unit circle, progress x: from (cos −60°, sin −60°) the path reaches x = 0.5 again at
    # −60° itself... choose an end at +80°: tracing toward smaller x meets x = cos 80° at −80°
    eq = SymbolicEquations(["x", "y"], ["x**2 + y**2 - 1"], "x")
    a, b = -60 * DEG, 80 * DEG
    with pytest.raises(PathError, match="another branch") as info:
        ImplicitPath(eq, [math.cos(a), math.sin(a)], [math.cos(b), math.sin(b)])
    assert info.value.field == "end"


def test_inverse_kinematics_failure_names_the_end() -> None:
    eq = SymbolicEquations(["q1", "q2"], [LINE], TIP_X, {"l": 1.0})
    with pytest.raises(KinematicsError, match="end: inverse kinematics") as info:
        ImplicitPath(
            eq,
            EndPoint(progress=0.75, guess=[15 * DEG, 85 * DEG]),
            EndPoint(progress=2.5, guess=[35 * DEG, 75 * DEG]),
        )  # out of reach
    assert isinstance(info.value, ValueError)
    assert info.value.progress == 2.5


def test_end_off_the_path_is_rejected() -> None:
    eq = SymbolicEquations(["q1", "q2"], [LINE], None, {"l": 1.0})
    with pytest.raises(PathError, match=r"end.q: is not on the path"):
        ImplicitPath(eq, [15.8279 * DEG, 86.4167 * DEG], [33.8038 * DEG, 76.0 * DEG])


def test_constraint_count_must_be_n_minus_one() -> None:
    with pytest.raises(PathError, match="needs exactly n−1 = 1 equation"):
        SymbolicEquations(["q1", "q2"], [LINE, "q1 - q2"], None, {"l": 1.0})


def test_both_ends_by_inverse_kinematics_from_one_guess() -> None:
    from reference.two_link_line import ik_tip

    eq = SymbolicEquations(["q1", "q2"], [LINE], TIP_X, {"l": 1.0})
    guess = [15.8279 * DEG, 86.4167 * DEG]
    path = ImplicitPath(
        eq, EndPoint(progress=0.75, guess=guess), EndPoint(progress=0.7, guess=guess)
    )
    np.testing.assert_allclose(path.q_end, ik_tip(0.7, 1.3), atol=1e-13)
