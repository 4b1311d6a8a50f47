"""The general solver on problems with closed-form answers (design.md §4 failure modes).

Expected values:
* double integrator m ẍ = Q, |Q| ≤ C (a = C/m) over D: bang-bang T = 2√(D/a); with a velocity
  cap v (v² < aD): trapezoid T = D/v + v/a; between boundary velocities v0, v1 the peak v_p
  solves D = (2v_p² − v0² − v1²)/(2a), T = (2v_p − v0 − v1)/a; the largest start velocity from
  which the end can still be reached at rest is √(2aD) (then T = √(2D/a));
* acceleration limits only, path scaled by λ: T(λ) = √λ·T(1) (q̈ = q′s̈ + q″ṡ² scales by λ
  when t scales by √λ);
* unit point mass on the unit circle with |q̈_x|, |q̈_y| ≤ A: the MVC is
  ṡ² = A(|cos s| + |sin s|) (the support function of the square in the normal direction);
* a force that only exists near one point, Π = G y exp(−(x − ½)²/w²), on the line y = 0:
  |Q_y| = G exp(−(x − ½)²/w²) ≤ C_y fails from x = ½ − w√ln(G/C_y) on, at any speed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import toptrack
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.path.explicit import SplinePath
from toptrack.path.implicit import ImplicitPath, SymbolicEquations
from toptrack.solver.rows import max_velocity
from toptrack.system.tensor import TensorSystem


def double_integrator(distance: float, limits: list, **kw: float) -> toptrack.Problem:  # type: ignore[type-arg]
    system = TensorSystem(["x"], [["2"]])  # m = 2
    path = ImplicitPath(SymbolicEquations(["x"], [], None), [0.0], [distance])
    return toptrack.Problem(system, path, limits, **kw)


def test_velocity_limit_arc_is_followed() -> None:
    # a = C/m = 1.5, v = 0.5, D = 2: T = D/v + v/a
    sol = toptrack.solve(double_integrator(2.0, [ForceLimit([3.0]), VelocityLimit([0.5])]))
    assert sol.duration == pytest.approx(2.0 / 0.5 + 0.5 / 1.5, rel=1e-12)
    details = [e.detail for e in sol.events]
    assert details[0] == "Q1 upper → v1 limit" and details[-1] == "v1 limit → Q1 lower"
    assert sol.events[0].t == pytest.approx(0.5 / 1.5, rel=1e-12)
    assert sol.checks.relative_violations["velocity"] < 1e-12
    assert sol.checks.relative_violations["force"] < 1e-12


def test_the_largest_admissible_start_velocity_works_exactly() -> None:
    # a = 1.5, D = 1: the end can be reached at rest from at most √(2aD) = √3
    v0 = math.sqrt(3.0)
    sol = toptrack.solve(double_integrator(1.0, [ForceLimit([3.0])], start_velocity=v0))
    assert sol.status == "optimal"
    assert sol.duration == pytest.approx(v0 / 1.5, rel=1e-10)
    too_fast = toptrack.solve(double_integrator(1.0, [ForceLimit([3.0])], start_velocity=1.01 * v0))
    assert too_fast.status == "infeasible"
    assert too_fast.location == 0.0 and too_fast.limit == "Q1 lower"
    assert "start_velocity 1.749" in too_fast.message and "is too high" in too_fast.message
    assert f"is {v0:.10g} (limited by Q1 lower)" in too_fast.message


def test_the_largest_reachable_end_velocity_works_exactly() -> None:
    v1 = math.sqrt(3.0)
    sol = toptrack.solve(double_integrator(1.0, [ForceLimit([3.0])], end_velocity=v1))
    assert sol.duration == pytest.approx(v1 / 1.5, rel=1e-10)
    bad = toptrack.solve(double_integrator(1.0, [ForceLimit([3.0])], end_velocity=1.01 * v1))
    assert bad.status == "infeasible" and "end_velocity" in bad.message
    assert bad.location == 1.0


def test_start_velocity_above_the_velocity_limit_names_it() -> None:
    sol = toptrack.solve(
        double_integrator(1.0, [ForceLimit([3.0]), VelocityLimit([0.5])], start_velocity=0.505)
    )
    assert sol.status == "infeasible"
    assert "exceeds the largest admissible path velocity at the start, 0.5" in sol.message
    assert sol.limit == "the v1 limit"
    at_cap = toptrack.solve(
        double_integrator(1.0, [ForceLimit([3.0]), VelocityLimit([0.5])], start_velocity=0.5)
    )
    assert at_cap.duration == pytest.approx(1.0 / 0.5 + 0.5 / (2 * 1.5), rel=1e-11)


def test_boundary_velocities_between() -> None:
    v0, v1, a, d = 0.5, 0.8, 1.5, 1.0
    vp = math.sqrt((2 * a * d + v0**2 + v1**2) / 2)
    sol = toptrack.solve(
        double_integrator(d, [ForceLimit([3.0])], start_velocity=v0, end_velocity=v1)
    )
    assert sol.duration == pytest.approx((2 * vp - v0 - v1) / a, rel=1e-12)
    samples = sol.sample(1000.0)
    assert samples.qd[0, 0] == pytest.approx(v0, rel=1e-12)


@pytest.mark.parametrize("scale", [1e-8, 1e-4, 1e4])
def test_time_scales_with_the_square_root_of_the_path(scale: float) -> None:
    waypoints = np.array([[0.0, 0.0], [0.4, -0.3], [0.9, 0.2], [1.2, 1.0]])
    system = TensorSystem(["q1", "q2"], [["1", "0"], ["0", "1"]])
    limits = [AccelerationLimit([1.0, 2.0])]
    base = toptrack.solve(toptrack.Problem(system, SplinePath(waypoints), limits))
    scaled = toptrack.solve(toptrack.Problem(system, SplinePath(scale * waypoints), limits))
    assert scaled.status == "optimal"
    assert scaled.duration == pytest.approx(math.sqrt(scale) * base.duration, rel=1e-10)
    assert len(scaled.events) == len(base.events)


def test_circle_maximum_velocity_curve_matches_the_closed_form() -> None:
    system = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]])
    eq = SymbolicEquations(["x", "y"], ["x**2 + y**2 - 1"], "atan2(y, x)")
    path = ImplicitPath(eq, [math.cos(-3.0), math.sin(-3.0)], [math.cos(3.0), math.sin(3.0)])
    problem = toptrack.Problem(system, path, [ForceLimit([0.7, 0.7])])
    s = np.linspace(-3.0, 3.0, 301)
    mvc = max_velocity(problem.projected_limits().evaluate(s)).acceleration
    np.testing.assert_allclose(mvc**2, 0.7 * (np.abs(np.cos(s)) + np.abs(np.sin(s))), rtol=1e-12)


def test_maximum_velocity_curve_reaching_zero_is_located() -> None:
    g, cap, w = 4.0, 1.0, 0.1
    system = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]], f"{g}*y*exp(-(x - 0.5)**2/{w}**2)")
    path = ImplicitPath(SymbolicEquations(["x", "y"], ["y"], "x"), [0.0, 0.0], [1.0, 0.0])
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit([5.0, cap])]))
    assert sol.status == "infeasible"
    assert sol.location == pytest.approx(0.5 - w * math.sqrt(math.log(g / cap)), abs=1e-12)
    assert "maximum velocity curve reaches zero" in sol.message and sol.limit == "Q2"


@pytest.mark.parametrize("approximate", [True, False])
def test_a_narrow_well_where_no_motion_passes_is_found(approximate: bool) -> None:
    """A gravity well 2.4e-3 of the path wide (|Q2| = 4 e^(−(x − c)²/w²) > 1 for
    |x − c| < w √(ln 4), whatever the motion: y ≡ 0), between two points of a uniform sampling
    of 250 intervals (0.500 and 0.504): the search samples each stretch of the interpolants
    at twice their coefficients (the fit splits the path around the well and takes 256 there),
    so it sees the MVC vanish; the direct evaluation samples 1,000 intervals.  With 250 uniform
    intervals (a trial of 2026-12-22) the curves stepped over it and the result was "optimal"
    with |Q2| = 4 at x = c.  Expected location: the closed form c − w √(ln 4)."""
    g, cap, w, c = 4.0, 1.0, 1e-3, 0.5024
    system = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]], f"{g}*y*exp(-(x - {c})**2/{w}**2)")
    path = ImplicitPath(SymbolicEquations(["x", "y"], ["y"], "x"), [0.0, 0.0], [1.0, 0.0])
    problem = toptrack.Problem(system, path, [ForceLimit([5.0, cap])])
    sol = toptrack.solve(problem, approximate=approximate)
    assert sol.status == "infeasible", sol.message
    assert sol.location == pytest.approx(c - w * math.sqrt(math.log(g / cap)), abs=1e-12)
    assert "maximum velocity curve reaches zero" in sol.message and sol.limit == "Q2"


def test_a_narrow_zone_of_a_broad_bump_where_no_motion_passes_is_found() -> None:
    """A broad gravity bump (w = 0.05: the fit takes one stretch, 121 coefficients) whose
    peak g = e^((h/w)²) just exceeds the bound: |Q2| = g e^(−(x − c)²/w²) > 1 exactly for
    |x − c| < h = 1.25e-3, whatever the motion.  The candidates' 250 intervals step over
    the zone (the result was "optimal", the dense check passing, |Q2| = 1.0006 planned at
    x = c: found by a helper's review of 2026-12-22); the MVC's zeros are sought on 1,000
    intervals a path length.  Expected location: the closed form c − h."""
    w, h, c = 0.05, 1.25e-3, 0.5503
    g = math.exp((h / w) ** 2)
    system = TensorSystem(
        ["x", "y"], [["1", "0"], ["0", "1"]], f"{g!r}*y*exp(-(x - {c})**2/{w}**2)"
    )
    path = ImplicitPath(SymbolicEquations(["x", "y"], ["y"], "x"), [0.0, 0.0], [1.0, 0.0])
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit([5.0, 1.0])]))
    assert sol.status == "infeasible", sol.message
    assert sol.location == pytest.approx(c - h, abs=1e-12)
    assert "maximum velocity curve reaches zero" in sol.message and sol.limit == "Q2"


def test_a_zero_of_the_mvc_inside_a_gap_is_found_by_the_gaps_sampling(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Where the first search's sampling misses a well where no motion passes (here forced:
    samples at 0, 0.3, 0.8 and 1 only, the well |x − 0.55| < 0.05 √(ln 4) between them), the
    extremal curves stop at its sides, and the gap between them is sampled again (400
    intervals): there the MVC vanishes, and the answer is that, not a failure ("no extremal
    curve covers …", as before 2026-12-22).  Expected location: c − w √(ln 4)."""
    from toptrack.solver import phase_plane, switch_points

    def coarse(limits: object, a: float, b: float, dense: bool = False) -> np.ndarray:
        return np.array([a, 0.3, 0.8, b])

    monkeypatch.setattr(phase_plane, "sampling", coarse)
    monkeypatch.setattr(switch_points, "sampling", coarse)
    g, cap, w, c = 4.0, 1.0, 5e-2, 0.55
    system = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]], f"{g}*y*exp(-(x - {c})**2/{w}**2)")
    path = ImplicitPath(SymbolicEquations(["x", "y"], ["y"], "x"), [0.0, 0.0], [1.0, 0.0])
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit([5.0, cap])]))
    assert sol.status == "infeasible", sol.message
    assert sol.location == pytest.approx(c - w * math.sqrt(math.log(g / cap)), abs=1e-12)
    assert "maximum velocity curve reaches zero" in sol.message and sol.limit == "Q2"


def _spline_problem() -> toptrack.Problem:
    import sys

    sys.path.insert(0, __file__.rsplit("/", 1)[0])
    from models import random_arm, random_waypoints

    system, lim = random_arm(3, 7)
    return toptrack.Problem(
        system,
        SplinePath(random_waypoints(3, 7)),
        [
            ForceLimit(lim["torque"]),
            VelocityLimit(lim["velocity"]),
            AccelerationLimit(lim["acceleration"]),
        ],
    )


def test_spline_problem_is_deterministic_and_converges_monotonically() -> None:
    problem = _spline_problem()
    times = [
        toptrack.solve(problem, rtol=r, verify=False).duration for r in (1e-6, 1e-8, 1e-10, 1e-12)
    ]
    again = toptrack.solve(problem, rtol=1e-12, verify=False).duration
    assert again == times[-1]  # bit for bit
    errors = [abs(t - times[-1]) for t in times[:-1]]
    assert errors[0] >= errors[1] >= errors[2]
    assert errors[2] < 1e-9 * times[-1]


def test_a_curve_landing_on_a_knot_through_round_off_does_not_chatter() -> None:
    """A curve's state is relative to its origin; landing on a knot k sets σ = k − origin, and
    origin + σ can round to just past k (here origin = 0.7713737889711537, k = 0.05 rounds
    above k).  The curve then saw the same knot ahead again and added empty pieces until
    'chattering' (a UR5 with drives took 164 s to fail so).  Regression: it passes the knot."""
    from toptrack.solver.curves import MIN, integrate_curve

    origin, knot = 0.7713737889711537, 0.05
    assert origin + (knot - origin) > knot  # the round-off this is about
    system = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]])
    path = SplinePath(
        np.array([[0.0, 0.0], [0.05, 0.02], [1.0, 0.3]]),
        knots=[0.0, knot, 1.0],
        coordinates=system.coordinates,
    )
    limits = toptrack.Problem(system, path, [AccelerationLimit([1.0, 1.0])]).projected_limits()
    assert knot in limits.breakpoints
    curve = integrate_curve(
        limits,
        0.0,
        [origin, 0.05],
        MIN,
        -1,
        0.0,
        method="verner98",
        rtol=1e-10,
        atol=np.array([1e-10, 1e-10]),
        breakpoints=limits.breakpoints,
        max_pieces=50,
    )
    assert curve.end in ("path_end", "mvc", "stall"), curve.end_detail
    assert curve.s_range()[0] < knot


def test_the_envelope_finds_a_crossing_inside_one_step_of_both_curves() -> None:
    """Three constant-acceleration arcs (one step each; ṡ² linear in s): A from (0, 1) to
    (1, 2), B from (0.4, 3) to (1, 1.5), C from (1, 1.5) to (2, 1).  On [0.4, 1] A is lower at
    the midpoint, B at the end: they cross inside that one interval, where 1 + 3s =
    9 − 11.25 (s − 0.4), s = 12.5 / 14.25 (closed form).  The lower envelope is A, B, C with
    the switches there and at 1 — judging the interval by its midpoint alone gave A up to 1,
    then C: a jump from 2 to 1.5 (it happened at a knot of a PCHIP path once the steps no
    longer shrank towards the knot)."""
    from toptrack.limits.base import ProjectedLimits
    from toptrack.solver.curves import bridge_curve
    from toptrack.solver.phase_plane import _envelope

    problem = double_integrator(2.0, [AccelerationLimit([1.0])])
    limits = ProjectedLimits(problem.system, problem.path, problem.limits)
    arcs = [
        bridge_curve(limits, 0.0, 1.0, 1.0, 2.0, "A"),
        bridge_curve(limits, 0.4, 3.0, 1.0, 1.5, "B"),
        bridge_curve(limits, 1.0, 1.5, 2.0, 1.0, "C"),
    ]
    pieces, gap = _envelope(arcs, 0.0, 2.0, 2.0)
    assert gap is None
    assert [p[0] for p in pieces] == [0, 1, 2]
    crossing = 12.5 / 14.25
    assert pieces[0][2] == pytest.approx(crossing, rel=1e-12)
    assert pieces[1][1] == pytest.approx(crossing, rel=1e-12)
    assert pieces[1][2] == pytest.approx(1.0, rel=1e-12)
    assert (pieces[0][1], pieces[2][2]) == (0.0, 2.0)


def _arcs(*ends: tuple[float, float, float, float]) -> list:  # type: ignore[type-arg]
    """Constant-acceleration arcs (s_a, ṡ_a, s_b, ṡ_b), one step each."""
    from toptrack.limits.base import ProjectedLimits
    from toptrack.solver.curves import bridge_curve

    problem = double_integrator(2.0, [AccelerationLimit([1.0])])
    limits = ProjectedLimits(problem.system, problem.path, problem.limits)
    return [bridge_curve(limits, *e, f"arc {k}") for k, e in enumerate(ends)]


def test_the_envelope_keeps_a_genuine_jump() -> None:
    """A from (0, 1) to (1, 2), C from (1, 1.5) to (2, 1), nothing else: no crossing to find,
    the envelope jumps at 1 (2 → 1.5), which the assembly then reports — the search for a
    crossing inside an interval must not invent one."""
    from toptrack.solver.phase_plane import _envelope

    pieces, gap = _envelope(_arcs((0.0, 1.0, 1.0, 2.0), (1.0, 1.5, 2.0, 1.0)), 0.0, 2.0, 2.0)
    assert gap is None
    assert pieces == [(0, 0.0, 1.0), (1, 1.0, 2.0)]


@pytest.mark.xfail(strict=True, reason="known: a third curve below a meeting point is missed")
def test_the_envelope_finds_a_curve_below_where_two_others_meet() -> None:
    """A from (0, 1) to (1, 1.5) meets C from (1, 1.5) to (2, 1) at s = 1, while B (ṡ² = 2.1
    on [0.4, 2]) passes below both between s = 0.88 and 1.12 (ṡ² of A is 1 + 1.25 s, of C
    2.25 − 1.25 (s − 1): closed form).  The envelope looks at interval ends only where the
    winner jumps, so it misses B; the solver's forward curves stop at the first backward
    curve they meet, which keeps this configuration out of its own results (a reviewer's
    construction, left as a known limitation)."""
    from toptrack.solver.phase_plane import _envelope

    b = math.sqrt(2.1)
    arcs = _arcs((0.0, 1.0, 1.0, 1.5), (0.4, b, 2.0, b), (1.0, 1.5, 2.0, 1.0))
    pieces, gap = _envelope(arcs, 0.0, 2.0, 2.0)
    assert gap is None
    assert [p[0] for p in pieces] == [0, 1, 2]
    assert pieces[0][2] == pytest.approx(1.1 / 1.25, rel=1e-12)
    assert pieces[1][2] == pytest.approx(1 + 0.15 / 1.25, rel=1e-12)
