"""Chebyshev interpolants of the row coefficients (toptrack.limits.approximation): the solver's
default evaluation.  Expected values: the exact coefficients (the dynamics evaluated directly,
``ProjectedLimits.evaluate``) and the minimum time solved without the interpolants."""

from __future__ import annotations

import os

import numpy as np
import pytest

import toptrack
from conftest import EXAMPLES
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.limits.approximation import ChebyshevLimits
from toptrack.path.explicit import CallablePath, SplinePath
from toptrack.system.tensor import TensorSystem

ARM = TensorSystem(
    ["q1", "q2"],
    [["3 + 2*cos(q2)", "1 + cos(q2)"], ["1 + cos(q2)", "1"]],
    "9.81*(2*sin(q1) + sin(q1 + q2))",
)
WAYPOINTS = np.array([[-1.2, 0.4], [-0.6, 1.1], [0.2, 0.9], [0.9, -0.3]])


def _limits(interpolation: str = "cubic") -> list[object]:
    # PCHIP puts q2′ = 0 at a knot, a Coulomb reversal of joint 2 there: that case leaves a gap
    # in the envelope today (README, known gaps), so the PCHIP variant has viscous friction only
    coulomb = None if interpolation == "pchip" else [1.0, 0.5]
    return [
        ForceLimit([60.0, 25.0], viscous=[0.5, 0.3], coulomb=coulomb),
        VelocityLimit([2.0, 3.0]),
        AccelerationLimit([8.0, 12.0]),
    ]


def _problem(interpolation: str = "cubic") -> toptrack.Problem:
    path = SplinePath(WAYPOINTS, interpolation=interpolation, coordinates=ARM.coordinates)
    return toptrack.Problem(ARM, path, _limits(interpolation))  # type: ignore[arg-type]


def _compare(exact: object, approx: ChebyshevLimits, s: np.ndarray) -> float:
    """Largest difference, relative to the largest value of the same coefficient over the
    path among the rows of the same kind of limit (the same units)."""
    a, b = exact.evaluate(s), approx.evaluate(s)  # type: ignore[attr-defined]
    dense = exact.evaluate(np.linspace(exact.path.s_start, exact.path.s_end, 401))  # type: ignore[attr-defined]
    worst = 0.0
    for field, kinds in (
        ("a", exact.kinds),
        ("b", exact.kinds),
        ("c", exact.kinds),
        ("d", exact.kinds),  # type: ignore[attr-defined]
        ("e", exact.vkinds),
        ("ed", exact.vkinds),  # type: ignore[attr-defined]
    ):
        x, y, ref = getattr(a, field), getattr(b, field), np.abs(getattr(dense, field))
        for j, kind in enumerate(kinds):
            same = [i for i, k in enumerate(kinds) if k == kind]
            scale = float(np.max(ref[:, same])) + 1e-300
            worst = max(worst, float(np.max(np.abs(x[:, j] - y[:, j]))) / scale)
    return worst


@pytest.mark.parametrize("interpolation", ["cubic", "pchip"])
def test_interpolants_match_the_dynamics_to_round_off_and_one_sidedly_at_knots(
    interpolation: str,
) -> None:
    exact = _problem(interpolation).projected_limits()
    approx = ChebyshevLimits(exact)
    assert all(st.coef is not None for st in approx.stretches)
    s = np.random.default_rng(3).uniform(0.0, 1.0, 3000)
    assert _compare(exact, approx, s) <= 1e-12
    # at each knot (q″ jumps) both one-sided values, as the solver evaluates them
    for k in exact.breakpoints:
        sides = np.array([np.nextafter(k, -np.inf), np.nextafter(k, np.inf)])
        assert _compare(exact, approx, sides) <= 1e-12
    assert approx.direct_points == 0


def test_an_implicit_cartesian_path_is_interpolated_too() -> None:
    pytest.importorskip("pinocchio")
    problem = toptrack.load(os.path.join(EXAMPLES, "ur5_line.yaml"))
    exact = problem.projected_limits()
    approx = ChebyshevLimits(exact)
    s = np.linspace(exact.path.s_start, exact.path.s_end, 777)
    assert _compare(exact, approx, s) <= 1e-12


def test_a_stretch_whose_dynamics_fail_is_evaluated_directly_and_the_others_fitted(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The first samples of every stretch are taken in one evaluation of the dynamics; where
    that raises (here: any point in (1/3, 2/3), the second knot interval), each stretch is sampled
    on its own, so only the failing one is left to the direct evaluation, and the others'
    interpolants are those of the unbatched fit (bitwise: the dynamics treat each point
    alone).  Expected values: the same fit with the exact evaluation never failing."""
    exact = _problem().projected_limits()
    good = ChebyshevLimits(exact)
    real = type(exact).evaluate_with_tangent

    def flaky(self: object, s: np.ndarray) -> object:
        if np.any((s > 1 / 3) & (s < 2 / 3)):
            raise FloatingPointError("no dynamics here")
        return real(self, s)  # type: ignore[arg-type]

    monkeypatch.setattr(type(exact), "evaluate_with_tangent", flaky)
    approx = ChebyshevLimits(exact)
    inside = [st.lo >= 1 / 3 and st.hi <= 2 / 3 for st in approx.stretches]
    assert any(inside) and not all(inside)
    assert [st.coef is None for st in approx.stretches] == inside
    for st, ref in zip(approx.stretches, good.stretches, strict=True):
        assert (st.lo, st.hi) == (ref.lo, ref.hi)
        if st.coef is not None:
            assert ref.coef is not None and np.array_equal(st.coef, ref.coef)


_KINK = 0.37


def _kinked_problem() -> toptrack.Problem:
    """A point mass on q = (s, |s − 0.37|³) under acceleration limits: q‴ jumps at 0.37."""
    c = _KINK
    path = CallablePath(
        lambda s: np.column_stack([s, np.abs(s - c) ** 3]),
        lambda s: np.column_stack([np.ones_like(s), 3 * np.sign(s - c) * (s - c) ** 2]),
        lambda s: np.column_stack([np.zeros_like(s), 6 * np.abs(s - c)]),
        0.0,
        1.0,
        ["x", "y"],
    )
    point = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]])
    return toptrack.Problem(point, path, [AccelerationLimit([1.0, 1.0])])


def test_a_stretch_that_does_not_converge_is_evaluated_directly() -> None:
    """q = |s − 0.37|³ has a jump in q‴ at 0.37 that no breakpoint announces: Chebyshev
    converges only algebraically there, so after its bisections the stretch holding 0.37 is
    evaluated directly, and the answer is the direct one."""
    c = _KINK
    problem = _kinked_problem()
    approx = ChebyshevLimits(problem.projected_limits())
    direct = [st for st in approx.stretches if st.coef is None]
    assert direct and all(st.lo <= c <= st.hi for st in direct)
    fast = toptrack.solve(problem)
    slow = toptrack.solve(problem, approximate=False)
    assert fast.status == slow.status == "optimal"
    assert fast.duration == pytest.approx(slow.duration, rel=1e-10)


@pytest.mark.parametrize("interpolation", ["cubic", "pchip"])
def test_the_minimum_time_does_not_depend_on_the_interpolants(interpolation: str) -> None:
    fast = toptrack.solve(_problem(interpolation))
    slow = toptrack.solve(_problem(interpolation), approximate=False)
    assert fast.status == slow.status == "optimal", (fast.message, slow.message)
    assert fast.duration == pytest.approx(slow.duration, rel=1e-10)
    assert fast.checks is not None and fast.checks.passed


@pytest.mark.parametrize("n", [1, 2, 3, 8, 17, 64, 257])
def test_chebyshev_coefficients_are_the_type_two_dct(n: int) -> None:
    """The FFT-based coefficients (Makhoul's reordering) against the defining cosine sum
    c_j = (2/n) Σ_k v_k cos(πj(k + ½)/n), c_0 halved, and against scipy's DCT-II; and the
    interpolant reproduces the values at the Chebyshev points."""
    from scipy.fft import dct

    from toptrack.limits.approximation import _cheb_coefficients, _cheb_points, _chebyshev_sum

    v = np.random.default_rng(n).standard_normal((n, 4))
    coef = _cheb_coefficients(v)
    j, k = np.arange(n)[:, None], np.arange(n)[None, :]
    direct = (2.0 / n) * np.cos(np.pi * j * (k + 0.5) / n) @ v
    direct[0] /= 2.0
    assert np.max(np.abs(coef - direct)) <= 1e-14 * max(1.0, np.sqrt(n))
    ref = dct(v, type=2, axis=0) / n
    ref[0] /= 2.0
    assert np.max(np.abs(coef - ref)) <= 1e-14 * max(1.0, np.sqrt(n))
    # (the cos(j·arccos x) evaluation loses ~n ε near x = ±1 on non-decaying coefficients)
    assert np.max(np.abs(_chebyshev_sum(coef, _cheb_points(n)) - v)) <= 1e-13 * n
    # one column given as a vector: the same numbers, as a vector
    np.testing.assert_array_equal(_cheb_coefficients(v[:, 0]), coef[:, 0])


@pytest.mark.parametrize("points", [5, 63, 64, 1004])
def test_chebyshev_sums_against_an_extended_precision_sum(points: int) -> None:
    """Both bases of ``_chebyshev_sum`` — ``cos(j arccos x)`` below ``_RECURRENCE`` points,
    the three-term recurrence from there — against numpy's ``chebval`` (Clenshaw) in
    extended precision, on decaying and on non-decaying coefficients (degree 31, ends ±1
    included): within 4e-15 of the series' size, resp. 2e-14 · degree."""
    from numpy.polynomial import chebyshev

    from toptrack.limits.approximation import _RECURRENCE, _chebyshev_sum

    assert 5 < _RECURRENCE <= 64
    rng = np.random.default_rng(points)
    x = rng.uniform(-1.0, 1.0, points)
    x[:2] = (-1.0, 1.0)
    for decay, tol in ((2.0, 4e-15), (0.0, 2e-14 * 31)):
        coef = rng.standard_normal((32, 3)) / np.arange(1, 33)[:, None] ** decay
        ref = np.array(
            [
                [
                    chebyshev.chebval(np.longdouble(xi), coef[:, c].astype(np.longdouble))
                    for c in range(3)
                ]
                for xi in x
            ]
        )
        got = _chebyshev_sum(coef, x)
        assert np.max(np.abs(got - ref)) <= tol * float(np.max(np.abs(ref)))


def test_a_result_that_fails_with_the_interpolants_is_solved_again_directly() -> None:
    """PCHIP through 0, 1, 1 + 1e-4, 1, 0 (a random 2-DOF arm, second joint held): beside the
    near-duplicate waypoint q′ falls to ~1e-4 of its size within a stretch, s̈ and ṡ² grow
    in inverse proportion, and the interpolants' error (round-off of the stretch's scale)
    makes the planned torque miss its bound by ~3e-8 relative on the dense resampling.
    ``solve`` then solves again with the dynamics evaluated directly, which passes (~5e-12),
    and says so in ``options["retry"]`` and the summary.  Expected: the result of
    ``approximate=False`` (bitwise), and the verification — independent of both."""
    from models import random_arm

    system, lim = random_arm(2, 3)
    wp = np.zeros((5, 2))
    wp[:, 0] = [0.0, 1.0, 1.0 + 1e-4, 1.0, 0.0]
    wp[:, 1] = 0.3
    problem = toptrack.Problem(
        system, SplinePath(wp, interpolation="pchip"), [ForceLimit(lim["torque"])]
    )
    fast = toptrack.solve(problem, verify=False)
    assert fast.status == "optimal"
    assert fast.verify(simulation=False).failures  # the interpolated result alone fails
    sol = toptrack.solve(problem, simulate=False)
    assert sol.status == "optimal", sol.message
    assert max(sol.checks.relative_violations.values()) < 1e-9
    assert "solved again evaluating the dynamics directly" in sol.options["retry"]
    assert "force limit violated" in sol.options["retry"]
    assert "note: solved again" in sol.summary()
    direct = toptrack.solve(problem, approximate=False, verify=False)
    assert sol.duration == direct.duration
    assert "retry" not in direct.options


def test_round_off_of_the_dynamics_does_not_block_convergence() -> None:
    """UR5, PCHIP, a waypoint 1e-5 from the one before it: on the stretch between the two
    the rows are ~1e-5 of their size elsewhere, while their round-off (inverse dynamics
    differenced against gravity) stays on the path's scale, so the stretch's own scale
    cannot be reached.  A column whose tail stops falling as the degree doubles is accepted
    at the path's scale (what the direct evaluation has too): every stretch converges, and
    the solve passes verification without a retry.  (With the stretch's scale alone: 67
    fits, two stretches evaluated directly, 2 s instead of 0.07 s.)"""
    from models import ROBOTS, robot_waypoints
    from toptrack.limits.base import ProjectedLimits
    from toptrack.system.urdf import UrdfSystem

    system = UrdfSystem.from_robot("ur5")
    home, acc = ROBOTS["ur5"]
    wp0 = robot_waypoints(system, home, 0)
    nudge = 1e-5 * np.random.default_rng(0).standard_normal(wp0.shape[1])
    wp = np.insert(wp0, 2, wp0[1] + nudge, axis=0)
    path = SplinePath(wp, coordinates=system.coordinates, interpolation="pchip")
    limits = [
        ForceLimit(system.effort_limits),
        VelocityLimit(system.velocity_limits),
        AccelerationLimit(acc),
    ]
    fitted = ChebyshevLimits(ProjectedLimits(system, path, limits))  # type: ignore[arg-type]
    assert all(st.coef is not None for st in fitted.stretches)
    assert len(fitted.stretches) == len(wp) - 1  # no bisection either
    sol = toptrack.solve(toptrack.Problem(system, path, limits), simulate=False)  # type: ignore[arg-type]
    assert sol.status == "optimal", sol.message
    assert "retry" not in sol.options
    assert max(sol.checks.relative_violations.values()) < 1e-9


def test_the_candidates_sampling_follows_the_interpolants() -> None:
    """The switch-point search's samples (``switch_points.sampling``): on each stretch of the
    interpolants, uniformly, max(⌈250·width⌉, 2·coefficients) intervals — 1,000 a path length
    on a stretch evaluated directly (the |s − 0.37|³ path's) and on the exact rows — counted
    here from the stretches themselves; the grid is computed once per limits object, read-only."""
    import math

    from toptrack.solver.switch_points import sampling

    def expected(approx: ChebyshevLimits) -> list[int]:
        return [
            math.ceil(1000 * (st.hi - st.lo))
            if st.coef is None
            else max(math.ceil(250 * (st.hi - st.lo)), 2 * st.coef.shape[0])
            for st in approx.stretches
        ]

    for problem in (_problem(), _kinked_problem()):
        approx = ChebyshevLimits(problem.projected_limits())
        grid = sampling(approx, 0.0, 1.0)
        assert np.all(np.diff(grid) > 0) and grid[0] == 0.0 and grid[-1] == 1.0
        counts = [
            int(np.count_nonzero((grid > st.lo) & (grid < st.hi))) + 1 for st in approx.stretches
        ]
        assert counts == expected(approx)
        assert all(st.lo in grid for st in approx.stretches)
        assert sampling(approx, 0.0, 1.0) is grid and not grid.flags.writeable
        # the MVC's zeros: a multiple of those on each stretch, at least 1,000 a path length,
        # holding them bitwise (the search reuses the MVC computed there)
        dense = sampling(approx, 0.0, 1.0, dense=True)
        assert np.all(np.isin(grid, dense))
        fine = [
            int(np.count_nonzero((dense > st.lo) & (dense < st.hi))) + 1 for st in approx.stretches
        ]
        assert fine == [
            n * max(math.ceil(1000 * (st.hi - st.lo) / n), 1)
            for n, st in zip(counts, approx.stretches, strict=True)
        ]
    assert any(st.coef is None for st in approx.stretches)  # (the second: a direct stretch)
    exact = _problem().projected_limits()
    np.testing.assert_array_equal(sampling(exact, 0.0, 1.0), np.linspace(0.0, 1.0, 1001))
    # the exact object's caches are not the interpolated one's (it was copied from its
    # __dict__; a helper's review of 2026-12-22 found the uniform grid shared)
    assert sampling(ChebyshevLimits(exact), 0.0, 1.0).size < 1001
    exact.__dict__["_kernel"] = None  # (as a solve of the exact rows leaves it: not compiled)
    assert "_kernel" not in ChebyshevLimits(exact).__dict__  # (it compiles its own)
