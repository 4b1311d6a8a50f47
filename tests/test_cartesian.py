"""Cartesian tool paths (toptrack.path.cartesian) on the UR5 and the Panda of example-robot-data.

Expected values come from the geometry itself, evaluated independently of the path code with
Pinocchio's own forward kinematics (``forwardKinematics`` + ``updateFramePlacements``): the
frame's origin on the prescribed line/circle at the prescribed progress, its orientation
unchanged, and its velocity/acceleration those of a point moving along the curve at unit speed
(``dp/ds = d`` and ``d²p/ds² = 0`` on a line; ``d²p/dσ² = −P(p − c)`` on a circle).
Singular configurations are located from the UR5's closed-form Jacobian determinant or by
solving the defining equations directly.
"""

from __future__ import annotations

import math
import os
import sysconfig
from typing import Any

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from toptrack.errors import ExpressionError, PathError  # noqa: E402
from toptrack.path.cartesian import Arc, FrameEquations, Line, cartesian_path  # noqa: E402
from toptrack.path.implicit import ImplicitPath  # noqa: E402


def _robots_dir() -> str:
    candidates = [
        os.path.join(
            sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data"
        ),
        os.path.join(os.path.dirname(pin.__file__), *[".."] * 4, "share", "example-robot-data"),
    ]
    for base in candidates:
        robots = os.path.join(os.path.normpath(base), "robots")
        if os.path.isdir(robots):
            return robots
    pytest.skip("example-robot-data (URDF files) is not installed")


ROBOTS = _robots_dir()
UR5_URDF = os.path.join(ROBOTS, "ur_description", "urdf", "ur5_robot.urdf")
PANDA_URDF = os.path.join(ROBOTS, "panda_description", "urdf", "panda.urdf")
Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
LINE_DIRECTION = np.array([0.2, 0.9, -0.4]) / math.sqrt(0.2**2 + 0.9**2 + 0.4**2)
LINE_LENGTH = 0.3
PANDA_Q0 = np.array([0.0, -0.785, 0.3, -2.356, 0.0, 1.571, 0.785])
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def ur5() -> Any:
    return pin.buildModelFromUrdf(UR5_URDF)


@pytest.fixture(scope="module")
def panda() -> Any:
    full = pin.buildModelFromUrdf(PANDA_URDF)
    fingers = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    return pin.buildReducedModel(full, fingers, pin.neutral(full))


def _kinematics(
    model: Any, frame: str, q: np.ndarray, dq: Any = None, ddq: Any = None
) -> list[np.ndarray]:
    """Independent forward kinematics: position, rotation, LWA velocity and classical
    acceleration (the last two only with ``dq``, ``ddq``) of ``frame`` for each row of ``q``."""
    data = model.createData()
    fid = model.getFrameId(frame)
    out: list[list[np.ndarray]] = [[], [], [], []]
    for k, qk in enumerate(np.atleast_2d(q)):
        if dq is None:
            pin.forwardKinematics(model, data, qk)
        else:
            pin.forwardKinematics(model, data, qk, dq[k], ddq[k])
        pin.updateFramePlacements(model, data)
        out[0].append(data.oMf[fid].translation.copy())
        out[1].append(data.oMf[fid].rotation.copy())
        if dq is not None:
            vel = pin.getFrameVelocity(model, data, fid, LWA)
            acc = pin.getFrameClassicalAcceleration(model, data, fid, LWA)
            out[2].append(np.concatenate([vel.linear, vel.angular]))
            out[3].append(np.concatenate([acc.linear, acc.angular]))
    return [np.array(x) for x in out]


def _rotation_error(r0: np.ndarray, rs: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.norm(pin.log3(r0.T @ r)) for r in rs])


@pytest.fixture(scope="module")
def line_path(ur5: Any) -> ImplicitPath:
    return cartesian_path(
        ur5, None, "tool0", Q0, line=Line(direction=LINE_DIRECTION.tolist(), length=LINE_LENGTH)
    )


def test_start_configuration_is_not_singular(ur5: Any) -> None:
    # smallest/largest singular value of the 6×6 frame Jacobian at Q0 (0.218/1.87 = 0.117)
    data = ur5.createData()
    jac = pin.computeFrameJacobian(ur5, data, Q0, ur5.getFrameId("tool0"), LWA)
    sv = np.linalg.svd(jac, compute_uv=False)
    assert sv[-1] / sv[0] > 0.1


def test_line_points_lie_on_the_line_at_distance_s(ur5: Any, line_path: ImplicitPath) -> None:
    assert (line_path.s_start, line_path.s_end) == (0.0, LINE_LENGTH)
    assert line_path.coordinates == tuple(ur5.names[1:])
    np.testing.assert_allclose(line_path.q_start, Q0, rtol=0, atol=1e-15)
    p0, r0 = (x[0] for x in _kinematics(ur5, "tool0", Q0)[:2])
    s = np.linspace(0.0, LINE_LENGTH, 601)
    q = line_path.evaluate(s)[0]
    p, r = _kinematics(ur5, "tool0", q)[:2]
    rel = p - p0
    along = rel @ LINE_DIRECTION
    off = rel - along[:, None] * LINE_DIRECTION
    assert np.max(np.linalg.norm(off, axis=1)) <= 1e-12  # on the line
    assert np.max(np.abs(along - s)) <= 1e-12  # at distance s from p0
    assert np.max(_rotation_error(r0, r)) <= 1e-12  # orientation kept
    # the equations' own report agrees
    eq = line_path.equations
    assert isinstance(eq, FrameEquations)
    pos_err, rot_err = eq.deviation(q)
    assert pos_err.shape == (601,) and np.max(pos_err) <= 1e-12 and np.max(rot_err) <= 1e-12
    assert np.max(np.abs(line_path.residual(q))) <= 1e-12


def test_line_derivatives_match_finite_differences(line_path: ImplicitPath) -> None:
    # Tolerances from the step h: a central difference errs by h²/6·max|f‴| and a second
    # central difference by h²/12·max|f⁗|, plus round-off (q(s) is exact to ~1e-15, giving
    # ~1e-15/h and ~4e-15/h²).  The higher derivatives are estimated from differences of the
    # path's own q″ (here max|q‴| ≈ 42, max|q⁗| ≈ 550); the bound is used with a factor 1.5.
    s = np.linspace(0.01, LINE_LENGTH - 0.01, 29)
    _, dq, ddq = line_path.evaluate(s)

    def at(x: np.ndarray, k: int) -> np.ndarray:
        return line_path.evaluate(x)[k]

    q3 = np.max(np.abs((at(s + 1e-4, 2) - at(s - 1e-4, 2)) / 2e-4))
    q4 = np.max(np.abs((at(s + 1e-3, 2) - 2 * ddq + at(s - 1e-3, 2)) / 1e-6))
    assert 1 < q3 < 100 and 10 < q4 < 2000  # sanity of the estimates
    h = 1e-4  # q′ vs the central difference of q: bound 1e-8/6·42 ≈ 7e-8
    fd1 = (at(s + h, 0) - at(s - h, 0)) / (2 * h)
    np.testing.assert_allclose(dq, fd1, rtol=0, atol=1.5 * h**2 / 6 * q3 + 1e-15 / h)
    h = 1e-3  # q″ vs the second central difference of q: bound 1e-6/12·550 ≈ 5e-5
    fd2 = (at(s + h, 0) - 2 * at(s, 0) + at(s - h, 0)) / h**2
    np.testing.assert_allclose(ddq, fd2, rtol=0, atol=1.5 * h**2 / 12 * q4 + 4e-15 / h**2)
    h = 1e-4  # q″ vs the central difference of q′: bound 1e-8/6·550 ≈ 9e-7
    fd2b = (at(s + h, 1) - at(s - h, 1)) / (2 * h)
    np.testing.assert_allclose(ddq, fd2b, rtol=0, atol=1.5 * h**2 / 6 * q4 + 1e-14 / h)


def test_line_velocity_is_the_direction_and_acceleration_vanishes(
    ur5: Any, line_path: ImplicitPath
) -> None:
    # unit speed along a straight line: dp/ds = d, ω = 0; d²p/ds² = 0 and dω/ds = 0
    s = np.linspace(0.0, LINE_LENGTH, 41)
    q, dq, ddq = line_path.evaluate(s)
    _, _, vel, acc = _kinematics(ur5, "tool0", q, dq, ddq)
    np.testing.assert_allclose(vel[:, :3], np.broadcast_to(LINE_DIRECTION, (41, 3)), atol=1e-12)
    np.testing.assert_allclose(vel[:, 3:], 0.0, atol=1e-12)
    np.testing.assert_allclose(acc, 0.0, atol=1e-10)


def test_arc_keeps_radius_and_plane_and_progresses_by_angle(ur5: Any) -> None:
    # a horizontal circle of radius 0.08 m about a vertical axis, turned by −4 rad (> π, the
    # negative sense): expected from the geometry, angle measured by np.unwrap(atan2)
    p0, r0 = (x[0] for x in _kinematics(ur5, "tool0", Q0)[:2])
    center = p0 + np.array([-0.08, 0.0, 0.0])
    path = cartesian_path(
        ur5, None, "tool0", Q0, arc=Arc(center=center.tolist(), axis=[0, 0, 2.0], angle=-4.0)
    )
    assert path.direction == -1.0 and (path.s_start, path.s_end) == (0.0, 4.0)
    s = np.linspace(0.0, 4.0, 801)
    q, dq, ddq = path.evaluate(s)
    p, r, _, acc = _kinematics(ur5, "tool0", q, dq, ddq)
    rel = p - center
    np.testing.assert_allclose(rel[:, 2], 0.0, atol=1e-12)  # in the plane of p0
    np.testing.assert_allclose(np.hypot(rel[:, 0], rel[:, 1]), 0.08, atol=1e-12)  # radius
    theta = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    np.testing.assert_allclose(theta - theta[0], -s, atol=1e-12)  # σ = −s: the angle
    np.testing.assert_allclose(path.progress(s), -s)
    assert np.max(_rotation_error(r0, r)) <= 1e-12
    # unit angular rate about the axis: d²p/ds² = −(p − c) in the plane, ω′ = 0
    np.testing.assert_allclose(acc[:, :3], -rel, atol=1e-10)
    np.testing.assert_allclose(acc[:, 3:], 0.0, atol=1e-10)


def test_an_arc_that_almost_closes_is_traced(ur5: Any) -> None:
    # 6.28 rad of a circle (2π − 0.0032): the end lies 2.5e-4 m from the start, so the
    # tracing must be scaled by the path's length, not by the distance between its ends
    p0 = _kinematics(ur5, "tool0", Q0)[0][0]
    center = p0 + np.array([-0.08, 0.0, 0.0])
    path = cartesian_path(
        ur5, None, "tool0", Q0, arc=Arc(center=center.tolist(), axis=[0, 0, 1.0], angle=6.28)
    )
    s = np.linspace(0.0, 6.28, 1001)
    rel = _kinematics(ur5, "tool0", path.evaluate(s)[0])[0] - center
    np.testing.assert_allclose(np.hypot(rel[:, 0], rel[:, 1]), 0.08, atol=1e-12)
    theta = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    np.testing.assert_allclose(theta - theta[0], s, atol=1e-12)


def test_equation_derivatives_match_finite_differences(ur5: Any) -> None:
    # the Jacobian is exact everywhere; the second derivatives are exact everywhere for the
    # position rows and on the path (R = R0) for the orientation rows, for any v (module
    # docstring).  Central differences: Jacobian h = 1e-6 (error ~h²·|G‴| + 1e-16/h ≈ 1e-10),
    # second derivative h = 1e-4 (error ~h²/12·|G⁗| + 4e-16/h²: ≈ 1e-7 relative)
    p0 = _kinematics(ur5, "tool0", Q0)[0][0]
    eq = FrameEquations(
        ur5,
        None,
        "tool0",
        Q0,
        arc=dict(center=(p0 + np.array([0.05, 0.03, 0.0])).tolist(), axis=[0.1, 0.2, 1], angle=1.0),
    )
    rng = np.random.default_rng(7)
    v = rng.normal(size=6)
    for q, exact_rows in ((Q0 + 0.05 * rng.normal(size=6), [0, 1, 5]), (Q0, range(6))):
        h = 1e-6
        fd = np.array([(eq.values(q + h * e) - eq.values(q - h * e)) / (2 * h) for e in np.eye(6)])
        np.testing.assert_allclose(eq.jacobian(q), fd.T, rtol=0, atol=1e-8)
        h = 1e-4
        fd2 = (eq.values(q + h * v) - 2 * eq.values(q) + eq.values(q - h * v)) / h**2
        rows = list(exact_rows)
        np.testing.assert_allclose(eq.second(q, v)[rows], fd2[rows], rtol=1e-6, atol=1e-6)
    # vectorized over leading axes
    qs = np.broadcast_to(Q0, (2, 3, 6))
    assert eq.values(qs).shape == (2, 3, 6) and eq.jacobian(qs).shape == (2, 3, 6, 6)
    assert eq.second(qs, v).shape == (2, 3, 6)
    np.testing.assert_allclose(eq.values(qs)[1, 2], eq.values(Q0), rtol=0, atol=0)


def test_panda_needs_one_more_equation(panda: Any) -> None:
    line = Line(direction=[0.0, 0.3, -1.0], length=0.2)
    with pytest.raises(PathError) as info:
        cartesian_path(panda, None, "panda_hand_tcp", PANDA_Q0, line=line)
    err = info.value
    assert err.field == "path.equations"
    for text in ("5 equation(s)", "7 joint coordinates", "n−1 = 6", "1 equation(s) missing"):
        assert text in str(err)
    assert "locked_joints" in str(err) and "equations:" in str(err)


def test_panda_with_an_extra_equation_follows_the_line(panda: Any) -> None:
    # the extra equation holds joint 3 at its start value; locking the joint instead must give
    # the same motion (same end configuration)
    line = Line(direction=[0.0, 0.3, -1.0], length=0.2)
    d = np.array([0.0, 0.3, -1.0]) / math.sqrt(1.09)
    path = cartesian_path(
        panda, None, "panda_hand_tcp", PANDA_Q0, line=line, equations=["panda_joint3 - 0.3"]
    )
    s = np.linspace(0.0, 0.2, 201)
    q = path.evaluate(s)[0]
    np.testing.assert_allclose(q[:, 2], 0.3, atol=1e-12)
    p0, r0 = (x[0] for x in _kinematics(panda, "panda_hand_tcp", PANDA_Q0)[:2])
    p, r = _kinematics(panda, "panda_hand_tcp", q)[:2]
    rel = p - p0
    np.testing.assert_allclose(rel, s[:, None] * d, atol=1e-12)
    assert np.max(_rotation_error(r0, r)) <= 1e-12
    locked = cartesian_path(
        panda, None, "panda_hand_tcp", PANDA_Q0, line=line, locked_joints=["panda_joint3"]
    )
    assert locked.coordinates == tuple(n for n in path.coordinates if n != "panda_joint3")
    np.testing.assert_allclose(locked.q_end, np.delete(path.q_end, 2), atol=1e-10)


def test_line_into_full_stretch_is_reported_where_the_arm_stretches(ur5: Any) -> None:
    # a 1 m line along +x leaves the workspace: the elbow straightens (elbow_joint = 0) first.
    # Expected σ*: solve [line (2), orientation (3), elbow_joint = 0] for q directly.
    from scipy.optimize import fsolve

    with pytest.raises(PathError) as info:
        cartesian_path(ur5, None, "tool0", Q0, line={"direction": [1, 0, 0], "length": 1.0})
    err = info.value
    assert err.field == "path.line" and "singular" in str(err) and "full stretch" in str(err)
    assert err.progress is not None and err.q is not None
    p0, r0 = (x[0] for x in _kinematics(ur5, "tool0", Q0)[:2])

    def equations(q: np.ndarray) -> np.ndarray:
        p, r = (x[0] for x in _kinematics(ur5, "tool0", q)[:2])
        return np.array([p[1] - p0[1], p[2] - p0[2], *pin.log3(r0.T @ r), q[2]])

    q_star = fsolve(equations, err.q, xtol=1e-12)
    assert np.max(np.abs(equations(q_star))) < 1e-12
    sigma_star = _kinematics(ur5, "tool0", q_star)[0][0][0] - p0[0]
    assert 0.2 < sigma_star < 0.3
    # the path is followed to within 1e-7 m of the fold (q ~ √(σ* − σ) there)
    assert sigma_star - 1e-7 < err.progress <= sigma_star + 1e-12
    assert abs(err.q[2]) < 1e-3


def test_line_through_a_shoulder_singularity_loses_rank_there(ur5: Any) -> None:
    # UR5 shoulder singularity: det J ∝ a2·cos q2 + a3·cos(q2+q3) + d5·sin(q2+q3+q4) = 0
    # (UR5 DH: a2 = −0.425, a3 = −0.39225, d5 = 0.09465).  Through it runs a line whose
    # direction the singular Jacobian can still produce (⟂ the missing linear direction), so
    # the path equations lose rank exactly there: 0.1 m after the start.
    a2, a3, d5 = -0.425, -0.39225, 0.09465
    q2, q3 = -2.0, 1.0
    q4 = math.asin(-(a2 * math.cos(q2) + a3 * math.cos(q2 + q3)) / d5) - q2 - q3
    q_sing = np.array([0.3, q2, q3, q4, -1.2, 0.4])
    data = ur5.createData()
    fid = ur5.getFrameId("tool0")
    u, sv, _ = np.linalg.svd(pin.computeFrameJacobian(ur5, data, q_sing, fid, LWA))
    assert sv[-1] < 1e-12 * sv[0]  # the closed form is singular
    missing = u[:3, -1]
    d = np.cross(missing, [0.0, 0.0, 1.0])
    d /= np.linalg.norm(d)
    # start 0.1 m before the singular point, same orientation (inverse kinematics by Newton)
    pin.framesForwardKinematics(ur5, data, q_sing)
    target = pin.SE3(data.oMf[fid].rotation.copy(), data.oMf[fid].translation - 0.1 * d)
    q = q_sing.copy()
    for _ in range(30):
        pin.framesForwardKinematics(ur5, data, q)
        err6 = pin.log6(data.oMf[fid].actInv(target)).vector
        q = q + np.linalg.solve(pin.computeFrameJacobian(ur5, data, q, fid, pin.LOCAL), err6)
    assert np.linalg.norm(err6) < 1e-14
    with pytest.raises(PathError) as info:
        cartesian_path(ur5, None, "tool0", q, line=Line(direction=d.tolist(), length=0.2))
    err = info.value
    assert err.field == "constraints" and "loses rank" in str(err)
    assert f"line_distance = {err.progress:.10g}" in str(err)
    assert err.progress is not None and abs(err.progress - 0.1) < 1e-6  # rank event at κ = 1e-8
    np.testing.assert_allclose(err.q, q_sing, atol=1e-5)


@pytest.mark.parametrize(
    ("kwargs", "field", "text"),
    [
        ({"frame": "nope", "line": Line([1, 0, 0], 0.1)}, "path.frame", "tool0"),
        ({"line": Line([0, 0, 0], 0.1)}, "path.line.direction", "non-zero"),
        ({"line": Line([1, 0, 0], 0.0)}, "path.line.length", "> 0"),
        ({"line": Line([1, 0, 0], -0.1)}, "path.line.length", "> 0"),
        ({"line": {"direction": [1, 0, 0]}}, "path.line.length", "required"),
        ({"line": {"to": "P0"}}, "path.line.to", "coincides"),
        ({"line": {"dir": [1, 0, 0]}}, "path.line", "unknown key"),
        (
            {"arc": {"center": "ABOVE", "axis": [0, 0, 1], "angle": 1.0}},
            "path.arc.center",
            "radius 0",
        ),
        (
            {"arc": {"center": [0, 0, 0], "axis": [0, 0, 0], "angle": 1.0}},
            "path.arc.axis",
            "non-zero",
        ),
        ({"arc": {"center": [0, 0, 0], "axis": [0, 0, 1], "angle": 0.0}}, "path.arc.angle", "2π"),
        ({"arc": {"center": [0, 0, 0], "axis": [0, 0, 1], "angle": 7.0}}, "path.arc.angle", "2π"),
        (
            {"line": Line([1, 0, 0], 0.1), "arc": Arc([0, 0, 0], [0, 0, 1], 1.0)},
            "path.line",
            "exactly one",
        ),
        ({}, "path.line", "exactly one"),
        ({"line": Line([1, 0, 0], 0.1), "orientation": "tilted"}, "path.orientation", "fixed"),
        (
            {"line": Line([1, 0, 0], 0.1), "orientation": "free"},
            "path.equations",
            "3 equation(s) missing",
        ),
        (
            {"line": Line([1, 0, 0], 0.1), "equations": ["elbow_joint - 1.5"]},
            "path.equations",
            "1 too many",
        ),
        (
            {"line": Line([1, 0, 0], 0.1), "locked_joints": ["elbow"]},
            "path.locked_joints[0]",
            "not a coordinate",
        ),
        (
            {"line": Line([1, 0, 0], 0.1), "locked_joints": ["elbow_joint"]},
            "path.orientation",
            "1 too many",
        ),
        ({"line": Line([1, 0, 0], 0.1), "q_start": [0.0] * 5}, "path.start.q", "6 values"),
    ],
)
def test_bad_input_names_the_field(ur5: Any, kwargs: dict[str, Any], field: str, text: str) -> None:
    p0 = _kinematics(ur5, "tool0", Q0)[0][0]
    args = {"frame": "tool0", "q_start": Q0, **kwargs}
    line, arc = args.get("line"), args.get("arc")
    if isinstance(line, dict) and line.get("to") == "P0":
        args["line"] = {"to": p0.tolist()}
    if isinstance(arc, dict) and arc.get("center") == "ABOVE":
        args["arc"] = {**arc, "center": (p0 + np.array([0.0, 0.0, 0.1])).tolist()}
    with pytest.raises(PathError) as info:
        FrameEquations(ur5, None, **args)
    assert info.value.field == field
    assert text in str(info.value)


def test_models_other_than_fixed_base_one_dof_joints_are_rejected() -> None:
    floating = pin.buildModelFromUrdf(UR5_URDF, pin.JointModelFreeFlyer())
    with pytest.raises(PathError) as info:
        FrameEquations(floating, None, "tool0", pin.neutral(floating), line=Line([1, 0, 0], 0.1))
    assert info.value.field == "path.model" and "nq = 7" in str(info.value)


def test_bad_extra_equation_names_its_field(panda: Any) -> None:
    with pytest.raises(ExpressionError) as info:
        FrameEquations(
            panda, None, "panda_hand", PANDA_Q0, line=Line([1, 0, 0], 0.1), equations=["q3 - 1"]
        )
    assert info.value.field == "path.equations[0]" and "panda_joint3" in str(info.value)
