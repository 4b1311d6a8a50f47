"""Joint-space paths of issue 4: piecewise-linear waypoints (stopped at every corner) and the
shape-preserving PCHIP spline.

Expected values:
* a point mass under box acceleration limits a_i on a straight segment of joint-space length L
  and unit direction d moves rest to rest in 2√(L / a_eff), a_eff = min_i a_i / |d_i|
  (bang-bang), so a polyline takes the sum over its segments;
* PCHIP: the fine-grid reference (tests/reference/fine_grid.py) on rows taken from scipy's
  ``PchipInterpolator`` directly.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

import toptrack
from reference.fine_grid import extrapolated_time
from toptrack.errors import PathError
from toptrack.io.problem_file import loads
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.path.explicit import LinearPath, SplinePath
from toptrack.system.tensor import TensorSystem

POINT_MASS = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]])
POLYLINE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0], [0.5, 1.0]])
ACC = np.array([1.0, 2.0])


def bang_bang_time(waypoints: np.ndarray, acc: np.ndarray) -> float:
    total = 0.0
    for w0, w1 in itertools.pairwise(waypoints):
        d = w1 - w0
        length = float(np.linalg.norm(d))
        unit = np.abs(d) / length
        a_eff = min(a / u for a, u in zip(acc, unit, strict=True) if u > 0)
        total += 2 * math.sqrt(length / a_eff)
    return total


def cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def test_a_polyline_stops_at_every_corner_in_the_closed_form_time() -> None:
    path = LinearPath(POLYLINE, coordinates=POINT_MASS.coordinates)
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, [AccelerationLimit(ACC)]))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(bang_bang_time(POLYLINE, ACC), rel=1e-12)
    stops = [e for e in sol.events if e.kind == "stop"]
    assert [e.s for e in stops] == pytest.approx(path.stops.tolist(), abs=1e-15)
    assert sol.checks.passed
    assert max(sol.checks.relative_violations.values()) <= 1e-12


def test_no_spike_at_a_corner() -> None:
    """Right at and around each stop, q̇ → 0 and q̈ stays inside the box: each side uses its
    own segment's direction, never the other one's."""
    path = LinearPath(POLYLINE, coordinates=POINT_MASS.coordinates)
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, [AccelerationLimit(ACC)]))
    for e in (e for e in sol.events if e.kind == "stop"):
        offsets = np.array([-1e-3, -1e-7, -1e-10, -1e-13, 0.0, 1e-13, 1e-10, 1e-7, 1e-3])
        m = sol.evaluate(e.t + offsets)
        assert np.all(np.abs(m.qdd) <= ACC * (1 + 1e-12))
        assert np.allclose(m.qd[4], 0.0, atol=1e-14)
        k = int(np.searchsorted(path.knots, e.s))  # corner between segments k-1 and k
        before, after = POLYLINE[k] - POLYLINE[k - 1], POLYLINE[k + 1] - POLYLINE[k]
        for i in range(4):  # on the way in: along the segment before the corner
            assert abs(cross(m.qdd[i], before)) <= 1e-12 * np.linalg.norm(m.qdd[i]) * 10
        for i in range(4, 9):  # from the corner on: along the segment after it
            assert abs(cross(m.qdd[i], after)) <= 1e-12 * np.linalg.norm(m.qdd[i]) * 10


def test_polyline_with_start_and_end_velocity_and_a_velocity_limit() -> None:
    """Velocity cap 0.5 on each joint: the first segment (1 along x, a = 1) from ṡ-rest
    would take 2 s; the cap makes it a trapezoid T = L/v + v/a = 2.5 s."""
    wp = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    path = LinearPath(wp, knots=[0.0, 1.0, 2.0], coordinates=POINT_MASS.coordinates)
    limits = [AccelerationLimit([1.0, 1.0]), VelocityLimit([0.5, 0.5])]
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, limits))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(2 * (1 / 0.5 + 0.5 / 1.0), rel=1e-12)


def test_repeated_polyline_waypoint_is_an_error() -> None:
    with pytest.raises(PathError) as info:
        LinearPath([[0, 0], [1, 1], [1, 1], [2, 0]])
    assert info.value.field == "waypoints[2]"


def test_pchip_never_overshoots_and_matches_the_fine_grid_reference() -> None:
    wp = np.array([[0.0, 0.0], [1.0, 0.2], [1.1, 1.0], [1.15, 2.0], [2.0, 2.1]])
    knots = np.linspace(0, 1, 5)
    path = SplinePath(wp, interpolation="pchip", coordinates=POINT_MASS.coordinates)
    s = np.linspace(0, 1, 4001)
    q = path.evaluate(s)[0]
    assert np.all(np.diff(q, axis=0) >= -1e-15)  # monotone data, monotone path: no overshoot
    cubic = SplinePath(wp).evaluate(s)[0]
    assert np.any(np.diff(cubic, axis=0) < -1e-4)  # (the cubic spline does overshoot here)
    ref = PchipInterpolator(knots, wp)
    d1, d2 = ref.derivative(1), ref.derivative(2)

    def rows(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return d1(x), d2(x), np.zeros((len(x), 2))

    value, err = extrapolated_time(rows, -ACC, ACC, 0.0, 1.0)
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, [AccelerationLimit(ACC)]))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9 * value)
    assert max(sol.checks.relative_violations.values()) <= 1e-9


def test_yaml_interpolation_choices() -> None:
    base = (
        "system: {coordinates: [x, y], mass_matrix: [[1, 0], [0, 1]]}\n"
        "path: {waypoints: [[0, 0], [1, 0], [1, 2], [0, 2], [0.5, 1]]%s}\n"
        "limits: {acceleration: [1, 2]}\n"
    )
    sol = toptrack.solve(loads(base % ", interpolation: linear"))
    assert sol.duration == pytest.approx(bang_bang_time(POLYLINE, ACC), rel=1e-12)
    assert isinstance(loads(base % ", interpolation: pchip").path, SplinePath)
    with pytest.raises(ValueError) as info:
        loads(base % ", interpolation: akima")
    assert getattr(info.value, "field", "") == "path.interpolation"


def test_a_pchip_end_with_zero_slope_is_rejected_clearly() -> None:
    """PCHIP's end slope (three-point formula (3δ₁ − δ₂)/2 = (0.6 − 1.8)/2 < 0 here, opposite
    to δ₁ = 0.2) is set to 0; with the other joint still, q′(0) = 0: rejected, not "infeasible"."""
    wp = [[0.0, 0.5], [0.1, 0.5], [1.0, 0.5]]
    path = SplinePath(wp, interpolation="pchip", coordinates=POINT_MASS.coordinates)
    assert np.allclose(path.evaluate(np.array([0.0]))[1], 0.0)
    with pytest.raises(PathError) as info:
        toptrack.Problem(POINT_MASS, path, [AccelerationLimit(ACC)])
    assert "vanishes at the start" in str(info.value) and "cubic" in str(info.value)


def test_pchip_knots_where_every_joint_turns_are_cusps_with_closed_form_straight_pieces() -> None:
    """PCHIP sets q′ = 0 at a knot where every joint has an extremum: a cusp, where the joints
    rest and ṡ may jump.  Between two such knots the Hermite cubic with zero end slopes is a
    straight joint-space segment, p0 + (p1 − p0)(3t² − 2t³), so that stretch is a rest-to-rest
    bang-bang motion taking 2√(L/a_eff) exactly (the closed form above); the whole time is
    checked against the fine-grid reference on scipy's PchipInterpolator."""
    wp = np.array([[0.0, 0.0], [1.0, 0.5], [0.4, 0.1], [0.9, 1.0], [0.2, 0.3]])
    knots = np.linspace(0, 1, len(wp))
    path = SplinePath(wp, interpolation="pchip", coordinates=POINT_MASS.coordinates)
    assert np.all(path.evaluate(knots[1:-1])[1] == 0)  # every interior knot is a cusp
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, [AccelerationLimit(ACC)]))
    assert sol.status == "optimal", sol.message
    assert sol.checks is not None and sol.checks.passed
    cusps = [e for e in sol.events if e.kind == "cusp"]
    assert [e.s for e in cusps] == pytest.approx(knots[1:-1], abs=1e-12)
    for k, (e0, e1) in enumerate(itertools.pairwise(cusps), start=1):
        expected = bang_bang_time(wp[k : k + 2], ACC)
        assert e1.t - e0.t == pytest.approx(expected, rel=1e-9)
    ref = PchipInterpolator(knots, wp)
    d1, d2 = ref.derivative(1), ref.derivative(2)

    def rows(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return d1(x), d2(x), np.zeros((len(x), 2))

    value, err = extrapolated_time(rows, -ACC, ACC, 0.0, 1.0)
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9 * value)
    assert max(sol.checks.relative_violations.values()) <= 1e-9


def test_pchip_cusps_of_a_double_pendulum_under_torque_limits() -> None:
    """The double pendulum of example-robot-data through waypoints where both joints turn at
    both interior knots (a review's failing case: it was reported `failed`).  Expected value:
    the fine-grid reference on rows built here from Pinocchio's RNEA and scipy's
    PchipInterpolator, a = RNEA(q, 0, q′) − g, b = RNEA(q, q′, q″) − g, c = g."""
    pin = pytest.importorskip("pinocchio")
    from toptrack.system.urdf import UrdfSystem

    system = UrdfSystem.from_robot("double_pendulum")
    model, data = system.model, system.model.createData()
    wp = np.array([[0.0029, 0.5585], [0.4707, 0.2006], [0.4118, 0.4394], [0.4948, 0.0645]])
    knots = np.linspace(0, 1, len(wp))
    ref = PchipInterpolator(knots, wp)
    d1, d2 = ref.derivative(1), ref.derivative(2)
    assert np.all(d1(knots[1:-1]) == 0)

    def rows(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, dq, ddq = ref(x), d1(x), d2(x)
        a, b, c = np.empty_like(q), np.empty_like(q), np.empty_like(q)
        z = np.zeros(2)
        for i in range(len(x)):
            c[i] = pin.rnea(model, data, q[i], z, z)
            a[i] = pin.rnea(model, data, q[i], z, dq[i]) - c[i]
            b[i] = pin.rnea(model, data, q[i], dq[i], ddq[i]) - c[i]
        return a, b, c

    torque = np.array([5.0, 5.0])
    value, err = extrapolated_time(rows, -torque, torque, 0.0, 1.0)
    path = SplinePath(wp, interpolation="pchip", coordinates=system.coordinates)
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(torque)]))
    assert sol.status == "optimal", sol.message
    assert sol.checks is not None and sol.checks.passed
    assert sum(e.kind == "cusp" for e in sol.events) == 2
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9 * value)


def test_a_pchip_knot_where_one_joint_turns_under_velocity_and_acceleration_limits() -> None:
    """PCHIP through waypoints where joint 2 alone turns at the first interior knot: q2′ = 0
    there while q2″ jumps, so the acceleration row of joint 2 has zero inertia exactly on a
    curvature jump (a singular point whose two sides differ), and the velocity-limit curve of
    joint 2 goes to infinity there.  It left a gap in the envelope (status failed).  Expected
    value: the fine-grid reference, with rows written out here for the two-link arm
    (M = [[3 + 2 cos q2, 1 + cos q2], [1 + cos q2, 1]], its Christoffel terms, gravity
    9.81 (2 sin q1 + sin(q1 + q2))) on scipy's PchipInterpolator."""
    arm = TensorSystem(
        ["q1", "q2"],
        [["3 + 2*cos(q2)", "1 + cos(q2)"], ["1 + cos(q2)", "1"]],
        "9.81*(2*sin(q1) + sin(q1 + q2))",
    )
    wp = np.array([[-1.2, 0.4], [-0.6, 1.1], [0.2, 0.9], [0.9, -0.3]])
    knots = np.linspace(0, 1, len(wp))
    ref = PchipInterpolator(knots, wp)
    d1, d2 = ref.derivative(1), ref.derivative(2)
    assert d1(knots[1])[1] == 0 and d1(knots[1])[0] != 0
    torque, vel, acc = np.array([60.0, 25.0]), np.array([2.0, 3.0]), np.array([8.0, 12.0])

    def rows(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, dq, ddq = ref(x), d1(x), d2(x)
        c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
        m11, m12 = 3 + 2 * c2, 1 + c2
        a = np.column_stack([m11 * dq[:, 0] + m12 * dq[:, 1], m12 * dq[:, 0] + dq[:, 1]])
        h1 = -s2 * (2 * dq[:, 0] * dq[:, 1] + dq[:, 1] ** 2)
        h2 = s2 * dq[:, 0] ** 2
        b = np.column_stack(
            [m11 * ddq[:, 0] + m12 * ddq[:, 1] + h1, m12 * ddq[:, 0] + ddq[:, 1] + h2]
        )
        g = 9.81 * np.column_stack(
            [2 * np.cos(q[:, 0]) + np.cos(q[:, 0] + q[:, 1]), np.cos(q[:, 0] + q[:, 1])]
        )
        zeros = np.zeros_like(a)
        return np.hstack([a, dq]), np.hstack([b, ddq]), np.hstack([g, zeros])

    def cap(x: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.min(vel / np.abs(d1(x)), axis=1)

    bounds = np.concatenate([torque, acc])
    value, err = extrapolated_time(rows, -bounds, bounds, 0.0, 1.0, cap=cap)
    path = SplinePath(wp, interpolation="pchip", coordinates=arm.coordinates)
    lims = [ForceLimit(torque), VelocityLimit(vel), AccelerationLimit(acc)]
    sol = toptrack.solve(toptrack.Problem(arm, path, lims))
    assert sol.status == "optimal", sol.message
    assert sol.checks is not None and sol.checks.passed
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9 * value)


@pytest.mark.slow
def test_pchip_with_a_cusp_at_every_knot_under_velocity_limits_in_closed_form() -> None:
    """A review's random case (it ran for more than 10 minutes): PCHIP through 5 waypoints,
    every interior knot a cusp, joint acceleration and velocity limits.  Between two cusps the
    piece is a straight joint-space segment traversed rest to rest, so the time between the
    cusp events is the closed-form trapezoid (or triangle) along it: a_eff = min a_i/|u_i|,
    v_eff = min v_i/|u_i|, T = L/v_eff + v_eff/a_eff when L ≥ v_eff²/a_eff."""
    wp = np.array(
        [
            [0.33356659, 0.1023893],
            [-0.48994787, -0.2088316],
            [-0.35262772, 0.46572976],
            [-0.97272322, -0.11842262],
            [-0.23059072, 0.07413653],
        ]
    )
    acc, vel = np.array([1.14894619, 1.50394595]), np.array([0.53822774, 0.70654752])
    path = SplinePath(wp, interpolation="pchip", coordinates=POINT_MASS.coordinates)
    lims = [AccelerationLimit(acc), VelocityLimit(vel)]
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, lims))
    assert sol.status == "optimal", sol.message
    assert sol.checks is not None and sol.checks.passed
    cusps = [e for e in sol.events if e.kind == "cusp"]
    assert [e.s for e in cusps] == pytest.approx([0.25, 0.5, 0.75], abs=1e-12)
    for k in (1, 2):
        d = wp[k + 1] - wp[k]
        length = float(np.linalg.norm(d))
        unit = np.abs(d) / length
        a, v = float(np.min(acc / unit)), float(np.min(vel / unit))
        expected = length / v + v / a if length >= v * v / a else 2 * math.sqrt(length / a)
        assert cusps[k].t - cusps[k - 1].t == pytest.approx(expected, rel=1e-9)


def test_no_switch_point_candidate_inside_a_cusps_bridge() -> None:
    """A random 5-DOF arm on a PCHIP path with a cusp at s = 0.5 (every joint turns at that
    knot), torque, velocity and acceleration limits (a problem of the 630-problem review
    sweep).  Within 1e-6 of the cusp every row's inertia is round-off and the MVC runs to
    ~3,000 with round-off kinks (two were found 2e-9 and 5e-9 from it); the cusp's halves
    and bridge make the profile there, so no kink, tangent or velocity candidate is kept
    inside (a forward curve from one such kink once chattered for 1,310 pieces).  The
    solve is optimal and passes the dense checks."""
    from models import random_arm
    from toptrack.limits.approximation import ChebyshevLimits
    from toptrack.limits.base import ProjectedLimits
    from toptrack.solver.switch_points import find_cusps, find_switch_points

    system, lim = random_arm(5, 17)
    path = SplinePath(
        np.random.default_rng(17051).uniform(-1.0, 1.0, (5, 5)), interpolation="pchip"
    )
    kinds = [
        ForceLimit(lim["torque"]),
        VelocityLimit(lim["velocity"]),
        AccelerationLimit(lim["acceleration"]),
    ]
    limits = ChebyshevLimits(ProjectedLimits(system, path, kinds))
    cusps = find_cusps(limits, path.s_start, path.s_end)
    assert cusps and abs(cusps[0] - 0.5) < 1e-12
    found = find_switch_points(limits, path.s_start, path.s_end, cusps=cusps)
    inside = [p for p in found if any(abs(p.s - x) < 1e-6 for x in cusps)]
    assert inside and {p.kind for p in inside} <= {"cusp", "singular", "breakpoint"}
    sol = toptrack.solve(toptrack.Problem(system, path, kinds), simulate=False)
    assert sol.status == "optimal", sol.message
    assert max(sol.checks.relative_violations.values()) <= 1e-9
