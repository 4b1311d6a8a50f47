"""The general solver against an independent fine-grid reference (tests/reference/fine_grid.py:
the exact optimum of the first-order discretization on grids of 2¹¹…2¹⁷ intervals,
Richardson-extrapolated, with an error estimate).  The reference gets the path rows from the
problem's closed forms, never from toptrack.

Cases: the circle under box acceleration limits (its profile touches the MVC at the
zero-inertia point s = π/2); two tangent arcs whose curvature jumps (a discontinuous MVC);
a spline under velocity and acceleration limits (arcs on a varying velocity-limit curve); a
random dynamic model with torque, velocity and acceleration limits (slow).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import toptrack
from reference.fine_grid import extrapolated_time
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.path.explicit import CallablePath, SplinePath
from toptrack.path.implicit import ImplicitPath, SymbolicEquations
from toptrack.solver.switch_points import find_switch_points
from toptrack.system.tensor import TensorSystem

POINT_MASS = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]])


def agree(sol: toptrack.Solution, value: float, err: float) -> None:
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(value, abs=3 * err + 1e-9 * value)
    for kind, viol in sol.checks.relative_violations.items():
        assert viol < 1e-9, kind


def test_circle_touches_the_maximum_velocity_curve_at_a_singular_point() -> None:
    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a = np.column_stack([-np.sin(s), np.cos(s)])
        b = np.column_stack([-np.cos(s), -np.sin(s)])
        return a, b, np.zeros_like(a)

    value, err = extrapolated_time(rows, [-1, -1], [1, 1], 0.1, 3.0)
    eq = SymbolicEquations(["x", "y"], ["x**2 + y**2 - 1"], "atan2(y, x)")
    path = ImplicitPath(eq, [math.cos(0.1), math.sin(0.1)], [math.cos(3.0), math.sin(3.0)])
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, [ForceLimit([1.0, 1.0])]))
    agree(sol, value, err)
    assert [p.kind for p in sol.result.switch_points if p.kind == "singular"] == ["singular"]
    assert any("zero-inertia" in e.detail for e in sol.events)


def _two_arcs() -> tuple[CallablePath, object]:
    r2, s1, s_end = 0.3, 1.0, 1.6
    center2 = np.array([math.cos(s1), math.sin(s1)]) * (1 - r2)

    def split(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        first = s < s1
        phi = np.where(first, s, s1 + (s - s1) / r2)
        radius = np.where(first, 1.0, r2)
        center = np.where(first[:, None], 0.0, center2)
        return phi, radius, center

    def q(s: np.ndarray) -> np.ndarray:
        phi, radius, center = split(s)
        return center + radius[:, None] * np.column_stack([np.cos(phi), np.sin(phi)])

    def dq(s: np.ndarray) -> np.ndarray:
        phi, _, _ = split(s)
        return np.column_stack([-np.sin(phi), np.cos(phi)])

    def ddq(s: np.ndarray) -> np.ndarray:
        phi, radius, _ = split(s)
        return -np.column_stack([np.cos(phi), np.sin(phi)]) / radius[:, None]

    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b = dq(s), ddq(s)
        return a, b, np.zeros_like(a)

    return CallablePath(q, dq, ddq, 0.0, s_end, ["x", "y"], breakpoints=[s1]), rows


def test_curvature_jump_is_a_discontinuous_switch_point() -> None:
    path, rows = _two_arcs()
    value, err = extrapolated_time(rows, [-1, -1], [1, 1], 0.0, 1.6)  # type: ignore[arg-type]
    sol = toptrack.solve(toptrack.Problem(POINT_MASS, path, [AccelerationLimit([1.0, 1.0])]))
    agree(sol, value, err)
    # the knot is a candidate (the optimum itself passes below it, on the singular point's
    # backward curve, so the solver drops it: a candidate above an extremal curve is not on
    # the optimum)
    limits = toptrack.Problem(POINT_MASS, path, [AccelerationLimit([1.0, 1.0])]).projected_limits()
    found = find_switch_points(limits, 0.0, 1.6)
    assert any(p.kind == "breakpoint" and p.s == 1.0 for p in found)


def test_spline_under_velocity_and_acceleration_limits() -> None:
    waypoints = np.array([[0.0, 0.0], [0.6, -0.4], [1.1, 0.5], [1.3, 1.6], [2.0, 1.8]])
    vmax, amax = np.array([0.8, 0.6]), np.array([1.5, 1.0])
    path = SplinePath(waypoints, coordinates=["x", "y"])

    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, dq, ddq = path.evaluate(s)  # the spline itself is the problem's input
        return dq, ddq, np.zeros_like(dq)

    def cap(s: np.ndarray) -> np.ndarray:
        dq = path.evaluate(s)[1]
        with np.errstate(divide="ignore"):
            return np.min(vmax / np.abs(dq), axis=1)

    value, err = extrapolated_time(rows, -amax, amax, 0.0, 1.0, cap=cap)
    sol = toptrack.solve(
        toptrack.Problem(POINT_MASS, path, [VelocityLimit(vmax), AccelerationLimit(amax)])
    )
    agree(sol, value, err)
    assert any(
        ("limit" in e.detail and e.detail.startswith("v")) or "→ v" in e.detail for e in sol.events
    )


def _torque_rows(system: Any, path: Any) -> Any:
    """The torque rows ``a = M q′, b = M q″ + h(q, q′), c = g`` of a tests/models.py arm on
    ``path``, from the model's own closed forms (never from toptrack's projection)."""

    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, dq, ddq = path.evaluate(s)
        m = system._m(q)
        a_t = np.einsum("nij,nj->ni", m, dq)
        b_t = np.einsum("nij,nj->ni", m, ddq) + system._h(q, dq)
        return a_t, b_t, system._g(q)

    return rows


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed"), [(2, 1), (4, 3)])
def test_random_dynamics_against_the_fine_grid(n: int, seed: int) -> None:
    from models import random_arm, random_waypoints

    system, lim = random_arm(n, seed)
    path = SplinePath(random_waypoints(n, seed))

    torque = _torque_rows(system, path)

    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        (a_t, b_t, c_t), (_, dq, ddq) = torque(s), path.evaluate(s)
        return (np.hstack([a_t, dq]), np.hstack([b_t, ddq]), np.hstack([c_t, 0 * dq]))

    def cap(s: np.ndarray) -> np.ndarray:
        dq = path.evaluate(s)[1]
        with np.errstate(divide="ignore"):
            return np.min(lim["velocity"] / np.abs(dq), axis=1)

    lo = -np.concatenate([lim["torque"], lim["acceleration"]])
    value, err = extrapolated_time(rows, lo, -lo, 0.0, 1.0, cap=cap)
    sol = toptrack.solve(
        toptrack.Problem(
            system,
            path,
            [
                ForceLimit(lim["torque"]),
                VelocityLimit(lim["velocity"]),
                AccelerationLimit(lim["acceleration"]),
            ],
        )
    )
    agree(sol, value, err)


@pytest.mark.slow
@pytest.mark.parametrize("jit", ["on", "off"])
def test_a_curve_stopped_by_one_curve_can_pass_below_another(jit: str) -> None:
    """A random 3-DOF arm under torque limits on a PCHIP path (four singular points, three
    knots).  Two backward curves from s ≈ 0.748 (a singular point) and s = 0.75 (a knot) run
    within 2e-4 of each other; the forward curve from the singular point at s ≈ 0.502 was
    integrated before the lower of the two existed, so it stopped at the upper one after
    passing below the lower.  The envelope must switch where it crosses the lower one (it
    used to end the forward curve's piece at its stop: "the profile is discontinuous at
    s = 0.6518"), in both implementations."""
    from models import random_arm

    system, lim = random_arm(3, 2)
    path = SplinePath(np.random.default_rng(2).uniform(-1.0, 1.0, (5, 3)), interpolation="pchip")
    rows = _torque_rows(system, path)
    value, err = extrapolated_time(rows, -lim["torque"], lim["torque"], 0.0, 1.0)
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(lim["torque"])]), jit=jit)
    agree(sol, value, err)
    assert sum(p.kind == "singular" for p in sol.result.switch_points) >= 4


@pytest.mark.slow
def test_a_singular_point_just_beside_a_knot() -> None:
    """A random 4-DOF arm (one joint held) under torque limits on a PCHIP path: the inertia
    of Q4 changes sign 1.05e-6 after the knot at s = 0.25.  That root is the singular point;
    it used to be found twice — once as a sign change across the knot, once beside it, with
    a central difference straddling the jump of q″ there (slope −625 instead of ~0.2) — and
    the solve failed "the profile is discontinuous at s = 0.250001"."""
    from models import random_arm

    system, lim = random_arm(4, 0)
    wp = np.random.default_rng(100).uniform(-1.0, 1.0, (5, 4))
    wp[:, 2] = 0.3
    path = SplinePath(wp, interpolation="pchip")
    rows = _torque_rows(system, path)
    value, err = extrapolated_time(rows, -lim["torque"], lim["torque"], 0.0, 1.0)
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(lim["torque"])]))
    agree(sol, value, err)
    near = [p for p in sol.result.switch_points if p.kind == "singular" and abs(p.s - 0.25) < 1e-4]
    assert len(near) == 1 and 0 < near[0].s - 0.25 < 2e-6


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed"), [(3, 23), (2, 28)])
def test_a_round_off_root_beside_a_pchip_knot_is_on_the_knot(n: int, seed: int) -> None:
    """PCHIP puts q′_j = 0 exactly at a knot where joint j turns: next to it the row
    a_j = q′_j of an acceleration limit is round-off, and the root search lands 1–2e-9 off the
    knot.  That root is the knot's own singular point (one-sided on each side); taken as a
    separate one it got a slope from a double zero (s̈ ≈ 1e16) and started a curve at ṡ = 0
    (a review found both cases failing after the one-sided differences beside knots)."""
    from models import random_arm

    system, lim = random_arm(n, seed)
    path = SplinePath(
        np.random.default_rng(1000 * seed + 10 * n + 1).uniform(-1.0, 1.0, (5, n)),
        interpolation="pchip",
    )

    def rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, dq, ddq = path.evaluate(s)
        return dq, ddq, np.zeros_like(dq)

    amax = lim["acceleration"]
    value, err = extrapolated_time(rows, -amax, amax, 0.0, 1.0)
    sol = toptrack.solve(toptrack.Problem(system, path, [AccelerationLimit(amax)]))
    agree(sol, value, err)


@pytest.mark.slow
def test_a_knot_switch_point_on_a_nearly_singular_row_starts() -> None:
    """A random 2-DOF arm under torque limits on a PCHIP path: at the knot s = 0.75 the MVC
    from the left is set by Q1 and by Q2, whose inertia is 0.0055 there (it vanishes at
    s ≈ 0.7558).  The backward curve of the knot's switch point starts exactly on the MVC,
    where the two bounds of s̈ agree only to Q2's round-off over its inertia (4.9e-12 apart,
    against 2.9e-12 allowed when the tolerance was relative to s̈ alone): the start was
    taken for an empty interval, no curve covered s = 0.7118 … 0.75 and the solve failed.
    (An independent RK4 integration of dṡ/ds = s̈_min/ṡ from the knot leaves the MVC at once
    and runs on; so does the solver's curve started 1e-12 below it.)"""
    from models import random_arm

    system, lim = random_arm(2, 7)
    path = SplinePath(np.random.default_rng(107).uniform(-1.0, 1.0, (5, 2)), interpolation="pchip")
    rows = _torque_rows(system, path)
    value, err = extrapolated_time(rows, -lim["torque"], lim["torque"], 0.0, 1.0)
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(lim["torque"])]))
    agree(sol, value, err)


def _single_joint_pchip(reverse: bool) -> toptrack.Problem:
    """A random 2-DOF arm whose second joint is held, on a PCHIP path: the moving joint turns
    back at the knot s = 0.25, and on the arriving side of that cusp the limiter clipped
    the slope of the knot before to three times the secant, so q′ ∝ ε² and q″ ∝ ε there
    (``reverse``: the same path backwards, the flat side leaving the cusp at s = 0.75)."""
    from models import random_arm

    system, lim = random_arm(2, 3)
    wp = np.random.default_rng(103).uniform(-1.0, 1.0, (5, 2))
    wp[:, 1] = 0.3
    path = SplinePath(wp[::-1].copy() if reverse else wp, interpolation="pchip")
    return toptrack.Problem(system, path, [ForceLimit(lim["torque"])])


def test_a_cusp_where_the_path_is_flat_to_second_order() -> None:
    """The optimal arrival at such a cusp has ṡ² ≈ K/ε, unbounded (the joint decelerates to
    rest at the waypoint at its torque limit), and the rows' inertia is round-off within
    ~1e-4 of the cusp.  toptrack rests 2e-4 of the path before the cusp here
    (phase_plane._REST_NOISE); it used to fail ("no extremal curve covers s = 0.249999 …
    0.25").  Reference: the fine grid (2.9353323 ± 1.6e-7 s), which needs no special
    treatment there.  The motion passes verification; its time is at most 3e-5 above the
    reference (measured 7.7e-6) and not below it; backwards, the same time (a time-reversed
    motion of this arm meets the same symmetric torque bounds)."""
    problem = _single_joint_pchip(False)
    rows = _torque_rows(problem.system, problem.path)
    lim = problem.limits[0].values
    value, err = extrapolated_time(rows, -lim, lim, 0.0, 1.0)
    sol = toptrack.solve(problem)
    assert sol.status == "optimal", sol.message
    assert "comes to rest 0.0002 of the path before s = 0.25," in sol.message
    for kind, viol in sol.checks.relative_violations.items():
        assert viol < 1e-9, kind
    assert value - 3 * err <= sol.duration <= value * (1 + 3e-5)
    back = toptrack.solve(_single_joint_pchip(True))
    assert back.status == "optimal", back.message
    assert back.duration == pytest.approx(sol.duration, rel=1e-10)
    # the flat side is the arriving one; at the other cusps q″ is of its own size
    from toptrack.limits.base import ProjectedLimits
    from toptrack.solver.phase_plane import _flat_side

    projected = ProjectedLimits(problem.system, problem.path, problem.limits)
    assert _flat_side(projected, 0.25, -1, 0.1) and not _flat_side(projected, 0.25, 1, 0.1)
    assert not _flat_side(projected, 0.5, -1, 0.1) and not _flat_side(projected, 0.5, 1, 0.1)


def test_a_joint_that_creeps_1e_7_on_one_stretch() -> None:
    """The same arm, its second joint held, the first through the waypoints 0, 1e-7, −1, −0.5,
    0.2 (PCHIP): on the first stretch the whole motion is 1e-7 rad, so s̈ and ṡ² are ~1e7
    times their size elsewhere, and an absolute error of the rows' interpolants of 1e-14 of
    their size elsewhere made the torque miss its bound by 1.4e-7 relative: verification
    failed.  The interpolants' error scale for a, b, d (e, e′) is now the stretch's own
    (ChebyshevLimits): the motion passes verification (5e-13).  Reference: the fine grid
    (1.6958112 ± 4e-8 s); toptrack is 1.6e-6 above it (it rests 0.0064 of the path before
    the reversal at s = 0.25, as the approximations' message says), not below.  Backwards
    the same time (the time-reversed motion meets the same symmetric bounds; the fine grid
    cannot start there: its first nodes have no upper bound on ṡ²)."""
    from models import random_arm

    system, lim = random_arm(2, 3)
    wp = np.zeros((5, 2))
    wp[:, 0] = [0.0, 1e-7, -1.0, -0.5, 0.2]
    wp[:, 1] = 0.3
    torque = lim["torque"]
    path = SplinePath(wp, interpolation="pchip")
    value, err = extrapolated_time(_torque_rows(system, path), -torque, torque, 0.0, 1.0)
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(torque)]))
    assert sol.status == "optimal", sol.message
    for kind, viol in sol.checks.relative_violations.items():
        assert viol < 1e-9, kind
    assert value - 3 * err <= sol.duration <= value * (1 + 1e-5)
    back = SplinePath(wp[::-1].copy(), interpolation="pchip")
    reverse = toptrack.solve(toptrack.Problem(system, back, [ForceLimit(torque)]))
    assert reverse.status == "optimal", reverse.message
    assert reverse.duration == pytest.approx(sol.duration, rel=1e-10)


def test_a_joint_that_turns_back_twice_within_2e_4_of_the_path() -> None:
    """A random 2-DOF arm, its second joint held, along q₁ = 1e-3 u² + 4 u³ (u = s − ½):
    q′₁ vanishes at s = ½ and 1.7e-4 before it, where the MVC is steep.  The switch-point
    search's sampling of the MVC and its bisections of kinks between pairs of rows must use
    the same arithmetic (kernel.all_columns and kernel.columns): with the sampling in the
    event scan's form (basis times coefficients, equal to round-off only) it failed, "no
    extremal curve covers s = 0.4997494 … 0.4997689" (found by review).  Reference: the fine
    grid (1.1357838 ± 2e-7 s)."""
    from models import random_arm

    system, lim = random_arm(2, 3)

    def q(s: np.ndarray) -> np.ndarray:
        u = s - 0.5
        return np.column_stack([1e-3 * u**2 + 4 * u**3, np.full_like(s, 0.3)])

    def dq(s: np.ndarray) -> np.ndarray:
        u = s - 0.5
        return np.column_stack([2e-3 * u + 12 * u**2, np.zeros_like(s)])

    def ddq(s: np.ndarray) -> np.ndarray:
        u = s - 0.5
        return np.column_stack([2e-3 + 24 * u, np.zeros_like(s)])

    path = CallablePath(q, dq, ddq, 0.0, 1.0, 2)
    rows = _torque_rows(system, path)
    value, err = extrapolated_time(rows, -lim["torque"], lim["torque"], 0.0, 1.0)
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(lim["torque"])]))
    agree(sol, value, err)
