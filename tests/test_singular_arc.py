"""The analytic arc through a singular point (``solver/singular_arc.py``, issue 6).

Expected values, each from an independent computation:

* Taylor coefficients of a Chebyshev series: numpy's ``Chebyshev.deriv(r)(x₀)/r!``;
* the series recursion: a row built around a chosen solution ``X(u)`` (``a = u``, ``b``
  arbitrary, ``c = bound − a X′/2 − b X``) must give back ``X``'s coefficients;
* the arcs of a robot solve: scipy's DOP853 integration (rtol 1e-13) of
  ``dX/ds = 2 (bound − b X − c)/a`` on the problem's *direct* row coefficients (Pinocchio,
  no interpolant), started 1e-6 of the path from the point on L'Hôpital's slope (as the
  solver did before the arcs; the solutions leaving a singular point converge onto the
  analytic one), must reach the arc's ends at the arc's velocities; the arc's time, by
  scipy's ``quad`` of ``1/ṡ``; its ``s̈``, by differences of ``ṡ²``;
* the whole solve: the same problem with the short constant-acceleration bridge everywhere
  (the solver before the arcs) gives the same minimum time to its error (~1e-11), and both
  pass the dense limit checks and the simulation of the equations of motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import chebyshev as C
from scipy.integrate import quad, solve_ivp

import toptrack
from toptrack.integrate.rk import DENSE_NODES
from toptrack.limits.base import ProjectedLimits
from toptrack.solver import kernel, phase_plane
from toptrack.solver.singular_arc import SeriesStep

pytest.importorskip("pinocchio")

from models import robot_spline


def test_taylor_coefficients_of_a_chebyshev_stretch_are_numpy_s_derivatives() -> None:
    rng = np.random.default_rng(3)
    n, cols = 24, 3
    coef = rng.standard_normal((2, n, cols)) * (0.7 ** np.arange(n))[None, :, None]
    lo, hi = 0.25, 0.75  # (stretch 1 of edges 0, 0.25, 0.75)
    scale = 2.0 / (hi - lo)
    for s0 in (0.3, 0.5, 0.74):
        x0 = (2 * s0 - (lo + hi)) / (hi - lo)
        for col in range(cols):
            out = np.empty(14)
            kernel.taylor_column(coef, n, 1, x0, col, scale, out)
            series = C.Chebyshev(coef[1, :, col], domain=[lo, hi])
            ref = np.array([series.deriv(r)(s0) / math.factorial(r) for r in range(14)])
            # (each order to round-off of its own size: the derivatives grow like scaleʳ)
            assert np.all(np.abs(out - ref) <= 1e-10 * np.abs(ref)), (s0, col)


def test_the_series_recursion_gives_back_the_solution_a_row_was_built_around() -> None:
    x_true = np.array([1.3, -0.4, 0.25, 0.1, -0.05, 0.02] + [0.0] * 10)
    nt = x_true.size
    u = np.polynomial.Polynomial([0.0, 1.0])
    a = 0.8 * u + 0.3 * u**2 - 0.1 * u**3  # a(0) = 0: the singular point
    b = np.polynomial.Polynomial([2.0, 0.5, -0.3])
    x = np.polynomial.Polynomial(x_true)
    bound = 3.0
    c = bound - a * x.deriv() / 2 - b * x

    def taylor(p: np.polynomial.Polynomial) -> np.ndarray:
        out = np.zeros(nt)
        out[: min(nt, p.coef.size)] = p.coef[:nt]
        return out

    got = np.empty(nt)
    assert kernel.singular_series(taylor(a), taylor(b), taylor(c), bound, got)
    assert np.allclose(got, x_true, rtol=0, atol=1e-13)
    # a resonance n a₁/2 + b₀ = 0 (here n = 5) has no such series
    res = np.empty(nt)
    assert not kernel.singular_series(taylor(a), taylor(b - 2.0 - 2.0), taylor(c), bound, res)


def _problem(robot: str, seed: int) -> toptrack.Problem:
    return toptrack.Problem(*robot_spline(robot, seed))


@pytest.fixture(scope="module")
def ur5() -> tuple[toptrack.Problem, toptrack.Solution]:
    problem = _problem("ur5", 0)
    return problem, toptrack.solve(problem)


def test_the_arcs_are_the_integrated_extremal_curves(
    ur5: tuple[toptrack.Problem, toptrack.Solution],
) -> None:
    problem, sol = ur5
    assert sol.status == "optimal", sol.message
    arcs = [c for c in sol.result.curves if c.through is not None]
    assert len(arcs) >= 2  # (UR5 seed 0: three arcs; its other singular points are bridged)
    points = {p.s: p for p in sol.result.switch_points if p.kind == "singular"}
    direct = ProjectedLimits(problem.system, problem.path, problem.limits)
    length = problem.path.s_end - problem.path.s_start
    for curve in arcs:
        (step,) = curve.steps()
        assert isinstance(step, SeriesStep)
        arc = step.arc
        p = points[arc.s0]
        k = p.row
        co0 = direct.evaluate(np.array([arc.s0]))
        static = co0.b[0, k] * p.sd**2 + co0.c[0, k]
        bound = (
            co0.hi[0, k]
            if abs(co0.hi[0, k] - static) < abs(static - co0.lo[0, k])
            else co0.lo[0, k]
        )

        def rhs(s: float, x: np.ndarray, k: int = k, bound: float = bound) -> np.ndarray:
            co = direct.evaluate(np.array([s]))
            return 2 * (bound - co.b[0, k] * x - co.c[0, k]) / co.a[0, k]

        delta = 1e-6 * length
        for sign, end in ((1, arc.s_end), (-1, arc.s_start)):
            s_a = arc.s0 + sign * delta
            x_a = p.sd**2 + 2 * p.sdd * sign * delta
            sol_ivp = solve_ivp(rhs, (s_a, end), [x_a], method="DOP853", rtol=1e-13, atol=1e-15)
            assert sol_ivp.success
            x_ref = float(sol_ivp.y[0, -1])
            v_arc = float(step(step.t1 if sign > 0 else step.t0)[1])
            assert math.sqrt(x_ref) == pytest.approx(v_arc, rel=1e-10), (arc.s0, sign)
        # the time across it: the quadrature of 1/ṡ; its anchors: points of the series
        t_ref = quad(
            lambda u, arc=arc: 1 / arc.velocity(arc.s0 + u),
            -arc.dl,
            arc.dr,
            epsabs=0,
            epsrel=1e-13,
        )[0]
        assert step.t1 == pytest.approx(t_ref, rel=1e-12)
        # each anchor (σ_p, ṡ_p) is where the motion is at its time θ_p·t1 (the Chebyshev–
        # Lobatto times of the step): quad from the arc's start to σ_p, and ṡ_p the series'
        nodes = step._node_values()
        for theta, (sigma, sd) in zip(DENSE_NODES, nodes.T, strict=True):
            t_at = quad(
                lambda s, arc=arc: 1 / arc.velocity(s),
                arc.s_start,
                curve.origin + sigma,
                epsabs=0,
                epsrel=1e-13,
            )[0]
            assert t_at == pytest.approx(theta * step.t1, rel=1e-11, abs=1e-14 * step.t1)
            assert sd == pytest.approx(arc.velocity(curve.origin + sigma), rel=1e-13)
        # s̈ = X′/2 against central differences of ṡ²
        sig = 0.5 * (arc.dl + arc.dr) * np.array([0.3, 1.0, 1.7])
        h = 1e-5 * (arc.dl + arc.dr)
        x_at = [arc.velocity(curve.origin + z) ** 2 for z in np.concatenate([sig - h, sig + h])]
        fd = (np.array(x_at[3:]) - np.array(x_at[:3])) / (4 * h)
        assert np.allclose(step.path_acceleration(sig, np.zeros(3)), fd, rtol=1e-7)


def test_a_solve_with_arcs_is_the_solve_with_short_bridges(
    ur5: tuple[toptrack.Problem, toptrack.Solution], monkeypatch: pytest.MonkeyPatch
) -> None:
    problem, with_arcs = ur5
    monkeypatch.setattr(phase_plane, "series_arc", lambda *args: None)
    bridged = toptrack.solve(problem)
    assert with_arcs.status == bridged.status == "optimal"
    assert not any(c.through is not None for c in bridged.result.curves)
    assert with_arcs.duration == pytest.approx(bridged.duration, rel=2e-11)
    for sol in (with_arcs, bridged):
        assert sol.checks.passed, sol.checks.failures
        for kind, value in sol.checks.relative_violations.items():
            assert value <= 1e-9, kind
    # fewer integration steps (the point of the arcs)
    steps = lambda s: sum(len(c.steps()) for c in s.result.curves)  # noqa: E731
    assert steps(with_arcs) < 0.8 * steps(bridged)
    # the switch through each zero-inertia point is reported at the point, at the time the
    # motion passes it
    points = [p.s for p in with_arcs.result.switch_points if p.kind == "singular"]
    through = [e for e in with_arcs.result.events if "zero-inertia" in e[3]]
    assert len(through) >= 2
    law = with_arcs.result.time_law
    for t, s, _, _ in through:
        assert min(abs(s - x) for x in points) <= 1e-12, (s, points)
        assert float(law.evaluate(np.array([t]))[0][0]) == pytest.approx(s, abs=1e-10)
    # and the events are those of the bridged solve: the same switches, in the same order,
    # naming the same limits — where the envelope enters or leaves an arc by crossing
    # another curve too (at s within the bridge's 1e-6 of the path, t likewise)
    length = problem.path.s_end - problem.path.s_start
    a, b = with_arcs.result.events, bridged.result.events
    assert [(e[2], e[3]) for e in a] == [(e[2], e[3]) for e in b]
    for ea, eb in zip(a, b, strict=True):
        assert ea[1] == pytest.approx(eb[1], abs=2e-6 * length), (ea, eb)
        assert ea[0] == pytest.approx(eb[0], abs=1e-5 * with_arcs.duration), (ea, eb)


@pytest.mark.parametrize(("robot", "seed"), [("ur5", 8), ("panda", 21)])
def test_an_arc_holds_its_row_within_the_dense_check_at_a_loose_tolerance(
    robot: str, seed: int
) -> None:
    """The arc holds its row at the bound to its equation's residual; with the arc's
    tolerance following rtol all the way, these two at rtol 1e-6 exceeded an acceleration
    bound on a series arc by 1.75e-9 and 1.07e-9 of it (past the dense check's 1e-9, so that
    the solve was repeated directly).  With it capped (``singular_arc.RTOL_CAP``) the
    interpolated solve's own result — no retry — passes, with an arc on the optimum."""
    from toptrack.verify import VIOLATION_TOLERANCE

    system, path, limits = robot_spline(robot, seed)
    sol = toptrack.solve(toptrack.Problem(system, path, limits), rtol=1e-6, simulate=False)
    assert sol.status == "optimal", sol.message
    assert "retry" not in sol.options, sol.options["retry"]
    assert any(isinstance(sg.step, SeriesStep) for sg in sol.result.time_law.segments)
    assert sol.checks is not None
    assert max(sol.checks.relative_violations.values()) <= VIOLATION_TOLERANCE
