"""The compiled inner loop (toptrack.solver.kernel) against the numpy code it replaces.

Every expected value here comes from the pure-numpy implementation (``TOPTRACK_NO_JIT=1``),
which the rest of the suite validated against closed forms and independent references before
the kernel existed; the two share no arithmetic code (numba compiles its own copy of the
Verner stepping, the Chebyshev evaluation — Clenshaw's recurrence there, cos(j arccos x)
here — the event scan and Brent's method).  One difference is by design: away from events
the compiled steps' continuous extension is cheaper than the numpy path's exact re-steps —
Verner's own at rtol ≤ 1e-8 (``kernel.extension_nodes``, within ~1.4–1.7 error scales of
them here), a Hermite interpolant at looser tolerances (``kernel.hermite_nodes``, within 0.1) — so
times agree to about the tolerance, not to round-off.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import toptrack
from models import random_arm, robot_spline
from toptrack.integrate.rk import IntegrationFailure, VernerStepper
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.limits.approximation import ChebyshevLimits
from toptrack.limits.base import Coefficients, ProjectedLimits
from toptrack.paper import paper_problem
from toptrack.path.explicit import SplinePath
from toptrack.solver import kernel, rows

pytestmark = pytest.mark.skipif(not kernel.HAVE_NUMBA, reason="numba not installed")


def _both(problem: toptrack.Problem, monkeypatch: pytest.MonkeyPatch) -> tuple[float, float]:
    monkeypatch.delenv("TOPTRACK_NO_JIT", raising=False)
    fast = toptrack.solve(problem, verify=False)
    monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
    slow = toptrack.solve(problem, verify=False)
    monkeypatch.delenv("TOPTRACK_NO_JIT")
    assert fast.status == slow.status == "optimal", (fast.message, slow.message)
    assert fast.duration is not None and slow.duration is not None
    # the same switch structure
    assert [(round(e[1], 6), e[2]) for e in fast.result.events] == [
        (round(e[1], 6), e[2]) for e in slow.result.events
    ]
    return fast.duration, slow.duration


def _pchip_arm() -> toptrack.Problem:
    """A random 2-DOF arm with gravity on a PCHIP path under torque, velocity and acceleration
    limits (seed 1: seed 0 takes the numpy path two minutes, with the same time)."""
    system, lim = random_arm(2, 1)
    wp = np.array([[0.0, 0.0], [0.6, -0.3], [0.2, 0.5], [0.9, 0.4], [0.5, 1.0]])
    return toptrack.Problem(
        system,
        SplinePath(wp, interpolation="pchip"),
        [
            ForceLimit(lim["torque"]),
            VelocityLimit(lim["velocity"]),
            AccelerationLimit(lim["acceleration"]),
        ],
    )


@pytest.mark.parametrize("case", ["a", "b"])
def test_paper_cases_same_time_compiled_and_numpy(
    case: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    fast, slow = _both(paper_problem(case), monkeypatch)
    assert fast == pytest.approx(slow, rel=1e-12)


def test_velocity_and_acceleration_limits_pchip_cusps_same_time(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A random 2-DOF arm with gravity on a PCHIP path (knots where joints turn, q″ jumps)
    under torque, velocity and acceleration limits: every kind of event, velocity-limit arcs
    and singular points on knots included."""
    fast, slow = _both(_pchip_arm(), monkeypatch)
    assert fast == pytest.approx(slow, rel=1e-11)


def _random_coefficients(rng: np.random.Generator, count: int, m: int) -> Coefficients:
    a = rng.normal(size=(count, m))
    a[rng.random((count, m)) < 0.15] = 0.0  # static rows
    b, c, d = (rng.normal(size=(count, m)) for _ in range(3))
    d[rng.random((count, m)) < 0.5] = 0.0
    hi = np.abs(rng.normal(size=(count, m))) + 0.1
    lo = -np.abs(rng.normal(size=(count, m))) - 0.1
    hi[rng.random((count, m)) < 0.1] = np.inf  # one-sided rows
    lo[rng.random((count, m)) < 0.1] = -np.inf
    e = np.zeros((count, 0))
    return Coefficients(a, b, c, d, lo, hi, e, e, e, e)


def test_compiled_mvc_equals_the_numpy_closed_form(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(3)
    for m in (1, 2, 5, 12):
        co = _random_coefficients(rng, 400, m)
        fast = rows.max_velocity(co)
        monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
        slow = rows.max_velocity(co)
        monkeypatch.delenv("TOPTRACK_NO_JIT")
        finite = np.isfinite(slow.acceleration)
        assert np.array_equal(np.isfinite(fast.acceleration), finite)
        np.testing.assert_allclose(fast.acceleration[finite], slow.acceleration[finite], rtol=1e-13)
        assert np.array_equal(fast.pair, slow.pair)
        assert np.count_nonzero(finite) > 50  # the comparison is not vacuous
        assert np.any(slow.acceleration == 0.0)  # rows already violated at ṡ = 0 appear too


@pytest.mark.parametrize("jit", [True, False])
def test_static_row_with_a_one_sided_bound(jit: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """A row with a = 0 and only a lower bound: ``b ṡ² + d ṡ + c ≥ lo`` fails at the smaller
    root of ``b v² + d v + (c − lo)`` (here 0.2 v² − v + 0.1: (1 − √0.92)/0.4).  The numpy
    closed form used to lose it: the infinite upper bound gave NaN, which hid the row."""
    if not jit:
        monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
    one = np.ones((1, 1))
    e = np.zeros((1, 0))
    co = Coefficients(0 * one, 0.2 * one, -0.1 * one, -one, -0.2 * one, np.inf * one, e, e, e, e)
    mv = rows.max_velocity(co)
    assert mv.acceleration[0] == pytest.approx((1 - math.sqrt(0.92)) / 0.4, rel=1e-14)
    assert mv.pair[0].tolist() == [0, 0]


@pytest.mark.parametrize(
    ("qa", "qb", "qc", "expected"),
    [
        (1.0, -3.0, 2.0, 1.0),  # (v − 1)(v − 2): negative after its smaller root
        (-1.0, 0.0, 4.0, 2.0),  # 4 − v²
        (0.0, -2.0, 3.0, 1.5),  # linear
        (0.0, 2.0, 3.0, math.inf),
        (1.0, 1.0, 1.0, math.inf),  # positive for v > 0
        (1.0, 0.0, -1.0, 0.0),  # already negative at 0
        (-1.0, 1.0, math.inf, math.inf),  # an infinite bound never fails
    ],
)
def test_first_failure_closed_forms(qa: float, qb: float, qc: float, expected: float) -> None:
    assert kernel.first_failure(qa, qb, qc) == pytest.approx(expected, rel=1e-15)


def test_compiled_inversion_equals_newton_on_the_continuous_extension() -> None:
    """Where a step of ``σ̈ = −σ`` (σ = sin t, monotone on the step) passes given σ: arcsin."""

    def fun(t: object, y: np.ndarray) -> np.ndarray:
        return np.vstack([y[1], -y[0]])

    stepper = VernerStepper(fun, 0.0, [0.0, 1.0], 1.0, 1e-12, 1e-14, first_step=1.2)
    step = stepper.step()
    end = float(step.y1[0])
    # beyond the step's ends (by more than the slack): not reached
    targets = np.concatenate([np.linspace(0.0, end, 11), [-1e-3, end + 1e-3]])
    t_out = np.empty(targets.size)
    v_out = np.empty(targets.size)
    i_out = np.empty(targets.size, dtype=np.int64)
    kernel.curve_locate(
        np.array([0.0, end]),
        1,
        1e-12,
        step._node_values()[None],
        np.array([step.t0]),
        np.array([step.h]),
        targets,
        t_out,
        v_out,
        i_out,
    )
    inside = targets[:11]
    np.testing.assert_allclose(t_out[:11], np.arcsin(inside), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(v_out[:11], np.sqrt(1 - inside**2), rtol=1e-10)
    assert np.array_equal(i_out, [0] * 11 + [-1, -1])
    assert np.all(np.isnan(t_out[11:])) and np.all(np.isnan(v_out[11:]))


def test_step_size_collapse_at_time_zero_is_reported() -> None:
    """A right-hand side finite only at the start: the step size shrinks to zero.  At t = 0
    the collapse threshold 16 ε max(|t|, |h|) is itself zero; this used to loop forever."""

    def fun(t: object, y: np.ndarray) -> np.ndarray:
        out = np.vstack([y[1], np.ones_like(y[0])])
        out[:, np.asarray(y[0]) != 0.0] = np.nan
        return out

    stepper = VernerStepper(fun, 0.0, [0.0, 1.0], 1.0, 1e-10, 1e-12, first_step=0.1)
    with pytest.raises(IntegrationFailure, match="collapsed"):
        stepper.step()


def _knotted_limits() -> tuple[ChebyshevLimits, SplinePath]:
    """A random 3-DOF arm on a cubic spline with knots, under every kind of limit, as the
    solver sees it (Chebyshev interpolants)."""
    system, lim = random_arm(3, 2)
    wp = np.array([[0.0, 0.0, 0.0], [0.6, -0.3, 0.2], [0.2, 0.5, 0.9], [0.9, 0.4, 0.3]])
    path = SplinePath(wp)
    limits = ChebyshevLimits(
        ProjectedLimits(
            system,
            path,
            [
                ForceLimit(lim["torque"]),
                VelocityLimit(lim["velocity"]),
                AccelerationLimit(lim["acceleration"]),
            ],
        )
    )
    return limits, path


def test_compiled_coefficient_evaluations_agree() -> None:
    """The kernel evaluates the interpolants two ways: Clenshaw's recurrence (four columns
    interleaved, :func:`kernel.columns`, for the right-hand side and the MVC of a few rows;
    all of them, :func:`kernel.all_columns`, for the switch-point search's sampling of the
    MVC) and the basis times the coefficients for every column (:func:`kernel.every_column`,
    the event scan) and for a few (:func:`kernel.some_columns`, the location of one event).
    Reference: numpy's own sum ``cos(j arccos x) @ c`` (``ChebyshevLimits``, independent
    arithmetic), to round-off of each column's size; and each pair of forms bitwise equal (an
    event located on one event function must see the value the scan of all of them saw; a
    kink between two pairs of rows is bisected on the values the sampling saw — with the
    sampling in the basis form, a near-cusp path failed)."""
    from toptrack.solver.curves import compiled_kernel

    limits, path = _knotted_limits()
    k = compiled_kernel(limits)
    ncol = k.coef.shape[2]
    s = np.concatenate([np.linspace(path.s_start, path.s_end, 301), limits.breakpoints])
    ref = np.concatenate([getattr(limits.evaluate(s), f) for f in ("a", "b", "c", "d")], axis=1)
    ref = np.concatenate([ref, limits.evaluate(s).e, limits.evaluate(s).ed], axis=1)
    assert ref.shape[1] == ncol
    size = np.max(np.abs(ref), axis=0) + 1e-300
    every, some, clen, full = np.empty(ncol), np.empty(ncol), np.empty(ncol), np.empty(ncol)
    cols = np.arange(ncol, dtype=np.int64)[::-1].copy()  # (any order, any count)
    for i, x in enumerate(s):
        kernel.every_column(k.edges, k.coef, k.ndeg, float(x), every)
        kernel.some_columns(k.edges, k.coef, k.ndeg, float(x), cols, some)
        kernel.columns(k.edges, k.coef, k.ndeg, float(x), cols, clen)
        kernel.all_columns(k.edges, k.coef, k.ndeg, float(x), full)
        assert np.array_equal(every[cols], some)
        assert np.array_equal(full[cols], clen)  # (the switch-point search's forms)
        assert np.all(np.abs(every - ref[i]) <= 1e-13 * size)
        assert np.all(np.abs(clen - ref[i][cols]) <= 1e-13 * size[cols])
    for count in (1, 2, 3, 5):  # the interleaved recurrence's ragged last group
        sub = np.arange(count, dtype=np.int64) * 3
        out = np.empty(count)
        kernel.columns(k.edges, k.coef, k.ndeg, 0.37, sub, out)
        kernel.every_column(k.edges, k.coef, k.ndeg, 0.37, every)
        np.testing.assert_allclose(out, every[sub], rtol=0, atol=1e-13 * float(np.max(size)))
    # far off the path every form is NaN
    kernel.every_column(k.edges, k.coef, k.ndeg, path.s_end + 10.0, every)
    kernel.some_columns(k.edges, k.coef, k.ndeg, path.s_end + 10.0, cols, some)
    kernel.columns(k.edges, k.coef, k.ndeg, path.s_end + 10.0, cols, clen)
    assert np.all(np.isnan(every)) and np.all(np.isnan(some)) and np.all(np.isnan(clen))


def test_compiled_mvc_profile_equals_the_numpy_one(monkeypatch: pytest.MonkeyPatch) -> None:
    """The switch-point search's MVC sampling (acceleration part, velocity part and the rows
    that set them) from the compiled kernel and from numpy, on a path with knots."""
    from toptrack.solver.switch_points import boundary_profile

    limits, path = _knotted_limits()
    s = np.linspace(path.s_start, path.s_end, 2001)
    fast = boundary_profile(limits, s)
    monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
    slow = boundary_profile(limits, s)
    np.testing.assert_allclose(fast.mvc_acc, slow.mvc_acc, rtol=1e-12)
    np.testing.assert_allclose(fast.vlc, slow.vlc, rtol=1e-12)
    assert np.mean(np.all(fast.pair == slow.pair, axis=1)) > 0.999  # (ties at round-off)
    assert np.array_equal(fast.vrow, slow.vrow)
    assert np.any(fast.mvc_acc < fast.vlc) and np.any(fast.mvc_acc > fast.vlc)  # both parts

    # the MVC of a few rows alone (the kink search) is the numpy closed form on those rows
    from toptrack.solver.curves import compiled_kernel

    monkeypatch.delenv("TOPTRACK_NO_JIT")
    k = compiled_kernel(limits)
    co = limits.evaluate(s)  # (numpy's closed form below: rows.max_velocity, jit off)
    for subset in (np.array([0, 4]), np.array([1, 2, 5]), np.array([2, 3])):
        acc, pair = np.empty(s.size), np.empty((s.size, 2), dtype=np.int64)
        kernel.profile_rows(k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, subset, s, acc, pair)
        sub = Coefficients(
            *(getattr(co, f)[:, subset] for f in ("a", "b", "c", "d", "lo", "hi")),
            co.e[:, :0], co.elo[:, :0], co.ehi[:, :0], co.ed[:, :0],
        )  # fmt: skip
        monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
        ref = rows.max_velocity(sub)
        monkeypatch.delenv("TOPTRACK_NO_JIT")
        np.testing.assert_allclose(acc, ref.acceleration, rtol=1e-12)
        finite = np.isfinite(ref.acceleration)
        assert np.mean(finite) > 0.5
        assert np.mean(np.all(pair[finite] == subset[ref.pair[finite]], axis=1)) > 0.999


def test_a_round_off_sign_change_in_the_switch_point_search_is_not_a_crash() -> None:
    """A random 6-DOF arm on a PCHIP path (found by a sweep of 32 random problems comparing the
    compiled and numpy paths): a row's inertia a_k changed sign between two samples of the
    vectorized grid, but evaluated one point at a time its value at round-off had the other
    sign, and Brent's method raised instead of returning that end.  Both paths now agree."""
    from models import random_waypoints
    from toptrack.solver.switch_points import _root

    assert _root(lambda x: x * x + 1e-30, -1e-3, 2.0, 1e-15) == -1e-3  # no sign change
    assert _root(lambda x: x - 0.25, 0.0, 1.0, 1e-15) == pytest.approx(0.25, abs=1e-15)
    system, lim = random_arm(6, 2)
    problem = toptrack.Problem(
        system,
        SplinePath(random_waypoints(6, 2), interpolation="pchip"),
        [
            ForceLimit(lim["torque"]),
            VelocityLimit(lim["velocity"]),
            AccelerationLimit(lim["acceleration"]),
        ],
    )
    sol = toptrack.solve(problem)
    assert sol.status == "optimal", sol.message
    assert max(sol.checks.relative_violations.values()) <= 1e-9


def test_jit_modes_choose_the_implementation_and_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    """``jit="auto"`` takes the numpy path for the seed paper's case (a) (9 accepted steps,
    within the budget) and the compiled kernel for a spline problem that needs more; each
    mode's time matches the numpy path's (the reference, as above), and the solution says
    which implementation ran.  (To rtol/10 = 1e-11: away from events the compiled steps'
    continuous extension is cheaper than the numpy path's re-steps — module docstring — and
    the minimum time moves by less than that.)"""
    from toptrack.solver.jit import AUTO_STEP_BUDGET

    monkeypatch.delenv("TOPTRACK_NO_JIT", raising=False)
    paper = paper_problem("a")
    ref = toptrack.solve(paper, verify=False, jit="off")
    assert ref.options["implementation"] == "numpy"
    auto = toptrack.solve(paper, verify=False, jit="auto")
    assert auto.options["implementation"] == "numpy"
    assert auto.duration == ref.duration  # the same code path: the same numbers
    on = toptrack.solve(paper, verify=False, jit="on")
    assert on.options["implementation"] == "compiled"
    assert on.duration == pytest.approx(ref.duration, rel=1e-12)

    problem = _pchip_arm()
    slow = toptrack.solve(problem, verify=False, jit="off")
    from toptrack.solver import curves

    steps = [0]
    original = curves._NumpyStepper.step

    def counted(self):  # type: ignore[no-untyped-def]
        steps[0] += 1
        return original(self)

    monkeypatch.setattr(curves._NumpyStepper, "step", counted)
    fast = toptrack.solve(problem, verify=False, jit="auto")
    # it gave up on the numpy path at the first step over the budget, then ran compiled
    assert steps[0] == AUTO_STEP_BUDGET + 1
    assert fast.options["implementation"] == "compiled"
    assert fast.duration == pytest.approx(slow.duration, rel=1e-11)
    # (the environment switch still wins over "on")
    monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
    assert toptrack.solve(paper, verify=False).options["implementation"] == "numpy"
    # and makes "auto" the numpy path at once: no 40-step attempt solved again
    steps[0] = 0
    again = toptrack.solve(problem, verify=False, jit="auto")
    assert again.options["implementation"] == "numpy"
    assert again.duration == slow.duration
    counted_off = steps[0]
    steps[0] = 0
    toptrack.solve(problem, verify=False, jit="off")
    assert counted_off == steps[0] > AUTO_STEP_BUDGET
    monkeypatch.delenv("TOPTRACK_NO_JIT")
    # DOP853 steps in numpy: "auto" runs no compiled code; "on" compiles the MVC search
    dop_auto = toptrack.solve(paper, verify=False, jit="auto", method="dop853")
    assert dop_auto.options["implementation"] == "numpy"
    dop_on = toptrack.solve(paper, verify=False, jit="on", method="dop853")
    assert dop_on.options["implementation"] == "compiled+numpy"
    assert dop_on.duration == pytest.approx(dop_auto.duration, rel=1e-11)


def test_jit_mode_is_checked() -> None:
    with pytest.raises(toptrack.InputError, match="jit"):
        toptrack.solve(paper_problem("a"), jit="fast")


def test_pair_branch_of_the_mvc_is_the_mvc_where_that_pair_binds() -> None:
    """``rows.pair_max_velocity``: the MVC of the binding pair alone equals the MVC (every
    other pair fails later), and a pair's branch is never below the MVC; the compiled
    ``kernel.pair_mvc`` gives the same numbers from the interpolants."""
    from toptrack.solver.curves import compiled_kernel

    limits, path = _knotted_limits()
    s = np.linspace(path.s_start, path.s_end, 801)
    co = limits.evaluate(s)
    mv = rows.max_velocity(co)
    finite = np.isfinite(mv.acceleration)
    assert np.mean(finite) > 0.5
    own = rows.pair_max_velocity(co, mv.pair)
    np.testing.assert_allclose(own[finite], mv.acceleration[finite], rtol=1e-13)
    other = rows.pair_max_velocity(co, np.roll(mv.pair, 37, axis=0))  # other points' pairs
    assert np.all(other[finite] >= mv.acceleration[finite] * (1 - 1e-13))
    k = compiled_kernel(limits)
    compiled = [
        kernel.pair_mvc(k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, int(j), int(i), float(x))
        for x, (j, i) in zip(s[finite], mv.pair[finite], strict=True)
    ]
    np.testing.assert_allclose(compiled, mv.acceleration[finite], rtol=1e-12)


def test_compiled_tangent_and_velocity_functions_equal_the_numpy_ones(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The switch-point search's tangent function ``α − MVC·MVC′`` and velocity function
    (s̈ to follow the VLC − smallest admissible s̈), compiled and numpy.  The central
    difference of step h amplifies the two evaluations' round-off by 1/h (1e6 here): the
    values agree to 1e-7 of their range, and the sign changes the search refines agree."""
    from toptrack.solver import switch_points as sp

    limits, path = _knotted_limits()
    h = 1e-6 * (path.s_end - path.s_start)
    s = np.linspace(path.s_start + 2 * h, path.s_end - 2 * h, 1201)
    s = s[np.min(np.abs(s[:, None] - limits.breakpoints[None, :]), axis=1) > 2 * h]
    fast_g, fast_v = sp._tangent_function(limits, s, h), sp._velocity_function(limits, s)
    monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
    slow_g, slow_v = sp._tangent_function(limits, s, h), sp._velocity_function(limits, s)
    for fast, slow, tol in ((fast_g, slow_g, 1e-7), (fast_v, slow_v, 1e-12)):
        finite = np.isfinite(slow)
        assert np.array_equal(np.isfinite(fast), finite)
        assert np.mean(finite) > 0.3
        scale = np.max(np.abs(slow[finite]))
        np.testing.assert_allclose(fast[finite], slow[finite], rtol=0, atol=tol * scale)
        both = finite[:-1] & finite[1:]
        flips = lambda x: np.sign(x[:-1]) != np.sign(x[1:])  # noqa: E731
        assert np.array_equal(flips(fast)[both], flips(slow)[both])


@pytest.mark.parametrize(
    ("n", "seed", "kinds", "expected"),
    [
        (3, 0, ("torque",), {"kink", "tangent", "singular", "breakpoint"}),
        (
            2,
            1,
            ("torque", "velocity", "acceleration"),
            {"transition", "velocity", "velocity kink", "tangent"},
        ),
    ],
)
def test_compiled_switch_point_search_equals_the_numpy_one(
    n: int, seed: int, kinds: tuple[str, ...], expected: set[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every candidate switch point, compiled (kinks, velocity kinks and transitions bisected
    one point at a time in ``kernel.bisect_key``, tangent and velocity points on
    ``kernel.tangent_values`` / ``velocity_values``) and numpy (31-point passes of
    ``switch_points._bisect``): the same kinds at the same places.  (Random arms, 5 random
    waypoints, cubic spline; chosen to contain the kinds listed.)"""
    from toptrack.solver.switch_points import find_switch_points

    system, lim = random_arm(n, seed)
    path = SplinePath(np.random.default_rng(seed).uniform(-1, 1, (5, n)))
    cls = {"torque": ForceLimit, "velocity": VelocityLimit, "acceleration": AccelerationLimit}
    limits = ChebyshevLimits(ProjectedLimits(system, path, [cls[k](lim[k]) for k in kinds]))
    fast = find_switch_points(limits, path.s_start, path.s_end)
    monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
    slow = find_switch_points(limits, path.s_start, path.s_end)
    assert [p.kind for p in fast] == [p.kind for p in slow]
    assert expected <= {p.kind for p in fast}
    for a, b in zip(fast, slow, strict=True):
        tol = 1e-7 if a.kind in ("tangent", "velocity") else 64 * np.finfo(float).eps
        assert a.s == pytest.approx(b.s, rel=0, abs=tol * (path.s_end - path.s_start))
        assert a.sd == pytest.approx(b.sd, rel=1e-6)


def test_batched_compiled_steps_equal_one_step_per_call(monkeypatch: pytest.MonkeyPatch) -> None:
    """``kernel.run_steps`` takes up to 32 steps per call, stopping at an event or a possible
    crossing; one step per call (``_BATCH = 1``) must give the identical solution."""
    from toptrack.solver import curves

    problem = _pchip_arm()
    batched = toptrack.solve(problem, verify=False)
    monkeypatch.setattr(curves, "_BATCH", 1)
    single = toptrack.solve(problem, verify=False)
    assert batched.status == single.status == "optimal"
    assert batched.duration == single.duration
    assert batched.result.events == single.result.events


def _event_free_steps(monkeypatch: pytest.MonkeyPatch, rtol: float) -> list[Any]:
    """The event-free compiled steps of a solve of the PCHIP arm at ``rtol``."""
    problem = _pchip_arm()
    steps = []
    original = kernel.KernelPiece.run

    def run(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        out, collapsed = original(self, *args, **kwargs)
        steps.extend(item[0] for item in out if item[3] < 0 and not item[4])
        return out, collapsed

    monkeypatch.setattr(kernel.KernelPiece, "run", run)
    toptrack.solve(problem, verify=False, rtol=rtol)
    monkeypatch.setattr(kernel.KernelPiece, "run", original)
    assert len(steps) > 30
    return steps


def _args_of(step: Any) -> tuple[Any, ...]:
    p, k = step.piece, step.piece.k
    return (k.edges, k.coef, k.ndeg, p.acols, p.order, p.bound, p.origin, p.wlo, p.whi)


def _cheap_anchors(step: Any, h: float, which: str) -> tuple[Any, Any]:
    """The exact re-steps (``kernel.rk_nodes``) and the cheap anchors (``which``:
    ``"hermite"``, ``kernel.hermite_nodes``; ``"extension"``, ``kernel.extension_nodes``) of
    the step of size ``h`` from ``step``'s start, as ``kernel.step_scan`` makes them."""
    args = _args_of(step)
    y0 = (float(step.y0[0]), float(step.y0[1]))
    buf, kk = np.empty(4), np.empty((26, 2))
    res = np.empty(4)
    f0 = kernel.accel(*args, *y0, buf)
    kk[0] = y0[1], f0  # (the first stage, as the step leaves it)
    kernel.rk(*args, *y0, h, res, buf, kk, 1)  # (the step's stages in kk[:16])
    y1 = res[:2].copy()
    if step.piece.order == 1:
        y1[1] = step.piece.restep(step.y0, h)[1]  # (onto the velocity limit)
    exact, cheap = np.empty((2, 17)), np.empty((2, 17))
    if which == "hermite":
        kernel.hermite_nodes(*args, *y0, h, float(y1[0]), float(y1[1]), f0, cheap, buf, kk)
    else:
        kernel.extension_nodes(*args, *y0, h, float(y1[0]), float(y1[1]), cheap, buf, kk)
    kernel.rk_nodes(*args, *y0, h, float(y1[0]), float(y1[1]), exact)
    return exact, cheap


@pytest.mark.parametrize(
    ("rtol", "which", "bound"),
    [(1e-6, "hermite", 0.25), (1e-10, "extension", 4.0)],
)
def test_cheap_extensions_match_the_exact_re_steps_at_order_nine(
    monkeypatch: pytest.MonkeyPatch, rtol: float, which: str, bound: float
) -> None:
    """The anchors the solver keeps for its event-free steps — at rtol > 1e-8
    ``kernel.hermite_nodes``, the degree-9 Hermite interpolant of the step's ends and of
    re-steps to three interior points; at rtol ≤ 1e-8 ``kernel.extension_nodes``, Verner's
    order-9 continuous extension (ten more stages) — against ``kernel.rk_nodes`` (a Verner
    re-step to every anchor) for the same step, within ``bound`` of the integrator's error
    scale ``atol + rtol·|y|`` (σ alone on a piece following a velocity limit, where ṡ is
    B/e(σ) on both): the accepted step's own error estimate is ≤ 1 in it.  Measured here:
    Hermite ≤ 0.04 at 1e-6 (≤ 0.11 at 1e-10; ≤ 0.36 on the Panda benchmark at 1e-6), the
    extension ≤ 1.4 at 1e-10 (1.7 at 1e-8; UR5 and Panda benchmarks ≤ 0.16 and ≤ 1.0) — the
    kernel's margins for exact re-steps near events, ``_SUSPECT`` and
    ``_SUSPECT_EXTENSION``, are ~150× these.  Both are of order 9 in the step size (halving
    h divides the difference by ~2¹⁰, here > 2⁸ in the median over steps whose difference
    is above round-off)."""
    steps = _event_free_steps(monkeypatch, rtol)
    cheap_kept = 0
    for step in steps:  # the production anchors (t₁ − t₀ is the step's own size exactly)
        exact = np.empty((2, 17))
        y0, y1 = step.y0, step.y1
        kernel.rk_nodes(*_args_of(step), y0[0], y0[1], step.h, y1[0], y1[1], exact)
        kept = step._node_values()
        scale = step.piece.atol[:, None] + rtol * np.max(np.abs(exact), axis=1, keepdims=True)
        # (on a piece following a velocity limit both have ṡ = B / e(σ) at every anchor,
        # a function of σ: their σ differ within the error scale, their ṡ by its slope)
        rows = slice(0, 2) if step.piece.order == 2 else slice(0, 1)
        assert np.all(np.abs(kept - exact)[rows] <= bound * scale[rows])
        if np.any(kept != exact):
            cheap_kept += 1
            # (the production anchors are the ones named: recomputed, bitwise)
            assert np.array_equal(kept, _cheap_anchors(step, step.h, which)[1])
    assert cheap_kept > 30  # (most of them are cheap anchors)

    ratios = []
    for step in steps:
        exact, cheap = _cheap_anchors(step, step.h, which)
        scale = step.piece.atol[:, None] + rtol * np.max(np.abs(exact), axis=1, keepdims=True)
        d_full = float(np.max(np.abs(cheap - exact) / scale))
        exact2, cheap2 = _cheap_anchors(step, step.h / 2, which)
        d_half = float(np.max(np.abs(cheap2 - exact2) / scale))
        if d_full > 1e-3:  # (above the round-off of the comparison)
            ratios.append(d_full / max(d_half, 1e-300))
    assert len(ratios) >= 5
    assert np.median(ratios) > 2.0**8


def _event_args(step: Any) -> tuple[Any, ...]:
    """``kernel.event_values``' arguments up to the state, for ``step``'s piece."""
    p, k = step.piece, step.piece.k
    return (
        k.edges, k.coef, k.ndeg, k.m, k.r, k.lo, k.hi, k.elo, k.ehi, p.row, p.order, p.bound,
        p.origin, p.wlo, p.whi, p.kinds, p.rows, p.sides, p.values, p.direction, p.s_limit,
    )  # fmt: skip


def _reference_root(step: Any, function: Any, theta: float) -> float:
    """The root near ``θ`` of ``function`` (of a state) on a reference solution of ``step``'s
    piece: 64 direct re-steps to each θ, scipy's brentq."""
    from scipy.optimize import brentq

    def value(th: float) -> float:
        y = step.y0.copy()
        for _ in range(64):
            y = step.piece.restep(y, th * (step.t1 - step.t0) / 64)
        return float(function(y))

    a, b = max(theta - 1e-4, 0.0), min(theta + 1e-4, 1.0)
    assert value(a) > 0 > value(b)
    return float(brentq(value, a, b, xtol=1e-16, rtol=9e-16))


@pytest.mark.parametrize("rtol", [1e-10, 1e-6])
def test_events_and_crossings_located_on_direct_re_steps(
    monkeypatch: pytest.MonkeyPatch, rtol: float
) -> None:
    """Where the cheaper anchors show a clear crossing of a limit or of another curve,
    ``kernel.exact_root`` locates it on direct re-steps (Newton, then secants) instead of
    re-stepping to all 17 anchors.  Checked on every such step of the PCHIP arm against
    independent computations:

    - the state kept is the piece's own direct re-step to θh (``KernelPiece.restep``),
      bitwise, and the truncated step ends there;
    - on the exact re-steps to every anchor (``kernel.rk_nodes``, what the solver did
      before) ``kernel.scan_events`` finds the same event and ``kernel.meet_event`` the
      crossing, at a time within 0.01·rtol (measured ≤ 2.2e-6·rtol and ≤ 4.1e-6·rtol);
    - the function's root on a reference solution (:func:`_reference_root`) is within
      0.01·rtol of the time kept (measured ≤ 1.4e-3·rtol at 1e-10, ≤ 4.8e-4·rtol at 1e-6:
      the step's own error, the same for the anchors' root);
    - the function at the state kept is ≤ 1e-12 of its size on the step (events, measured
      ≤ 8e-14) or of ``ṡ`` (crossings, ≤ 5e-16)."""
    steps = []
    original = kernel.KernelPiece.run

    def run(self, t, y, h, meet, count):  # type: ignore[no-untyped-def]
        out, collapsed = original(self, t, y, h, meet, count)
        steps.extend((*item, meet) for item in out if item[0].event or item[0].meet)
        return out, collapsed

    monkeypatch.setattr(kernel.KernelPiece, "run", run)
    assert toptrack.solve(_pchip_arm(), verify=False, rtol=rtol).status == "optimal"
    monkeypatch.setattr(kernel.KernelPiece, "run", original)
    assert sum(item[0].event is not None for item in steps) >= 5
    assert sum(item[0].meet is not None for item in steps) >= 2
    for step, _, _, index, _, meet in steps:
        piece, h = step.piece, step.t1 - step.t0
        exact = np.empty((2, 17))
        kernel.rk_nodes(*_args_of(step), step.y0[0], step.y0[1], h, step.y1[0], step.y1[1], exact)
        co = np.empty(piece.k.coef.shape[2])
        if step.event is not None:
            kept, state = step.event
            result = np.zeros(17)
            kernel.scan_events(*_event_args(step), exact, result, 0.0)
            assert int(result[5]) == index
            on_anchors = result[4]
            g = np.empty((piece.kinds.size, 17))
            for q in range(17):
                kernel.event_values(*_event_args(step), exact[0, q], exact[1, q], co, g[:, q], -1)
            size = float(np.nanmax(np.abs(g[index])))

            def function(y: Any, _step: Any = step, _index: int = index) -> float:
                out = np.empty(_step.piece.kinds.size)
                cols = np.empty(_step.piece.k.coef.shape[2])
                kernel.event_values(*_event_args(_step), y[0], y[1], cols, out, _index)
                return float(out[_index])

            _check_located(step, kept, state, on_anchors, function, size, rtol)
        if step.meet is not None:
            kept, state = step.meet
            on_anchors = kernel.meet_event(exact, 0.0, h, piece.origin, *meet)

            def gap(y: Any, _step: Any = step, _meet: Any = meet) -> float:
                v = np.empty(1)
                kernel.envelope_velocity(np.array([_step.piece.origin + y[0]]), *_meet, v)
                return float(v[0] - y[1])

            _check_located(step, kept, state, on_anchors, gap, abs(float(state[1])), rtol)


def _check_located(
    step: Any, theta: float, state: Any, on_anchors: float, function: Any, size: float, rtol: float
) -> None:
    h = step.t1 - step.t0
    assert np.array_equal(state, step.piece.restep(step.y0, theta * h))
    assert np.array_equal(step.truncate(step.t0 + theta * step.h).y1, state)
    assert abs(on_anchors - theta) * abs(h) <= 1e-2 * rtol
    assert abs(function(state)) <= 1e-12 * size
    assert abs(_reference_root(step, function, theta) - theta) * abs(h) <= 1e-2 * rtol


def test_a_forward_curve_stops_where_it_meets_a_backward_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The seed paper's case (a): the forward curve from rest at maximum acceleration meets
    the backward one from rest at the end (at the switch, s ≈ 0.5 of the path).  Compiled
    (``kernel.run_steps`` flags the step where the other curve comes within reach, which the
    crossing refinement then locates on exact anchors) and numpy: both end ``met`` at the
    same state."""
    from toptrack.solver.curves import CurveSet, integrate_curve
    from toptrack.solver.phase_plane import MAX, MIN

    problem = paper_problem("a")
    path = problem.path.pieces()[0]
    limits = ChebyshevLimits(ProjectedLimits(problem.system, path, problem.limits))
    a, b = path.s_start, path.s_end
    atol = 1e-10 * np.array([b - a, 1.0])

    def curves() -> tuple[Any, Any]:
        back = integrate_curve(
            limits, 0.0, [b, 0.0], MIN, -1, a, method="verner98", rtol=1e-10, atol=atol
        )
        fwd = integrate_curve(
            limits, 0.0, [a, 0.0], MAX, 1, b, method="verner98", rtol=1e-10, atol=atol,
            meet=CurveSet([back]),
        )  # fmt: skip
        return back, fwd

    monkeypatch.delenv("TOPTRACK_NO_JIT", raising=False)
    back, fast = curves()
    monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
    _, slow = curves()
    assert back.end == "path_end"
    assert fast.end == slow.end == "met"
    assert a < fast.end_y[0] < b
    np.testing.assert_allclose(fast.end_y, slow.end_y, rtol=1e-9)


def test_mvc_pruned_by_a_hint_pair_is_the_full_search_bit_for_bit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``kernel.mvc_point`` with a hint pair (the previous point's, in ``profile_points``)
    skips pairs whose quadratic is provably positive up to the hint's value; the MVC and the
    pair that sets it must be those of the full search over every pair, bitwise, for every
    hint — on random rows with static rows (a = 0), NaN coefficients, infinite bounds and
    duplicated rows (exact ties, resolved to the first pair in either search), and on rows of
    ~1e-200 whose products underflow (``first_failure`` then reports a failure at 0 the
    quadratic does not have, and the pruning must leave it to it: a case from a review) —
    and the pruning must skip pairs: ``first_failure`` is called fewer times (counted on the
    Python function, ``mvc_point.py_func``)."""
    rng = np.random.default_rng(3)
    cases = []
    for trial in range(400):
        m = int(rng.integers(1, 7))
        a, b, c, d = (rng.normal(size=(1, m)) for _ in range(4))
        r = rng.random(size=(4, m))
        a[0, r[0] < 0.1] = 0.0
        b[0, r[1] < 0.05] = np.nan
        b[0, r[2] < 0.4] = np.abs(b[0, r[2] < 0.4])  # (mostly a finite MVC)
        hi, lo = np.abs(rng.normal(size=(1, m))) + 0.1, -np.abs(rng.normal(size=(1, m))) - 0.1
        hi[0, r[3] < 0.1] = np.inf
        if m > 2 and trial % 5 == 0:  # an exact tie: a duplicated row
            for x in (a, b, c, d, lo, hi):
                x[0, 2] = x[0, 0]
        cases.append((a, b, c, d, lo, hi))
    tiny = 1e-200  # (4·qa·qc underflows)
    cases.append(
        (
            np.array([[1.0, 1.0, 1.0]]),
            np.array([[0.0, tiny, 0.0]]),
            np.array([[0.0, 0.0, 0.5]]),
            np.array([[0.0, 0.0, -1.0]]),
            np.array([[0.0, 0.5 * tiny, 0.0]]),
            np.array([[tiny, 2.5 * tiny, 1.0]]),
        )
    )
    for n, (a, b, c, d, lo, hi) in enumerate(cases):
        m = a.shape[1]
        work = np.empty((7, m))
        full = kernel.mvc_point(a, b, c, d, lo, hi, 0, work)
        for hj in range(-1, m):
            for hk in range(-1, m):
                hinted = kernel.mvc_point(a, b, c, d, lo, hi, 0, work, hj, hk)
                assert hinted[1:] == full[1:], (n, hj, hk, hinted, full)
                assert np.array_equal(np.array(hinted[0]), np.array(full[0])), (n, hj, hk)

    calls = [0]
    compiled = kernel.first_failure

    def counted(qa: float, qb: float, qc: float) -> float:
        calls[0] += 1
        return float(compiled(qa, qb, qc))

    monkeypatch.setattr(kernel, "first_failure", counted)
    pure = kernel.mvc_point.py_func  # type: ignore[attr-defined]
    unhinted = hinted_calls = 0
    for a, b, c, d, lo, hi in cases:
        work = np.empty((7, a.shape[1]))
        with np.errstate(all="ignore"):  # (numpy scalars: inf·0 and NaN as the compiled code)
            calls[0] = 0
            full = pure(a, b, c, d, lo, hi, 0, work)
            unhinted += calls[0]
            calls[0] = 0
            assert pure(a, b, c, d, lo, hi, 0, work, full[1], full[2]) == full
            hinted_calls += calls[0]
    assert hinted_calls < 0.6 * unhinted


def test_compiled_bounds_at_one_state_equal_numpy_bit_for_bit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``rows.acceleration_bounds`` at a single state goes to ``kernel.bounds_one``; on random
    rows with zeros of a (static rows), NaN coefficients, infinite bounds and ṡ = ∞, every
    field — bounds, their rows and sides, the static row and its violation — equals the
    numpy computation exactly (ties and NaN resolved to the same first index)."""
    rng = np.random.default_rng(1)

    def column(m: int) -> np.ndarray:
        x = rng.normal(size=(1, m))
        r = rng.random(size=(1, m))
        x[r < 0.15] = 0.0
        x[(r > 0.15) & (r < 0.2)] = np.nan
        return x

    fields = (
        "upper",
        "upper_row",
        "upper_side",
        "lower",
        "lower_row",
        "lower_side",
        "static_violation",
        "static_row",
    )
    for trial in range(600):
        m = int(rng.integers(1, 6))
        a, b, c, d = column(m), column(m), column(m), column(m)
        if trial % 7 == 0:
            a[:] = 0.0
        hi, lo = np.abs(rng.normal(size=(1, m))), -np.abs(rng.normal(size=(1, m)))
        hi[rng.random((1, m)) < 0.2] = np.inf
        lo[rng.random((1, m)) < 0.2] = -np.inf
        lo[rng.random((1, m)) < 0.1] = -0.0
        if trial == 0:  # a static row at rest on its bound −0.0: the violation is +0.0
            a, b, c, d = (np.zeros((1, m)) for _ in range(4))
            lo, hi = np.full((1, m), -0.0), np.ones((1, m))
        none = np.zeros((1, 0))
        co = Coefficients(a, b, c, d, lo, hi, none, none, none, none)
        v = np.array([rng.choice([0.0, 1.3, np.inf, 0.5]) if trial else 0.0])
        monkeypatch.delenv("TOPTRACK_NO_JIT", raising=False)
        fast = rows.acceleration_bounds(co, v)
        monkeypatch.setenv("TOPTRACK_NO_JIT", "1")
        with np.errstate(all="ignore"):
            slow = rows.acceleration_bounds(co, v)
        for f in fields:
            x, y = getattr(fast, f), getattr(slow, f)
            assert x.dtype.kind == y.dtype.kind, (trial, f)
            assert np.array_equal(x, y, equal_nan=True), (trial, f, x, y)
            real = ~np.isnan(x)  # (and the sign of zero; NaN's sign means nothing)
            assert np.array_equal(np.signbit(x[real]), np.signbit(y[real])), (trial, f, x, y)


@pytest.mark.parametrize("rtol", [1e-10, 1e-6])
def test_crossings_of_curves_without_compiled_form_are_decided_on_exact_anchors(
    monkeypatch: pytest.MonkeyPatch, rtol: float
) -> None:
    """Where the other curves have no compiled form (``CurveSet._packed`` is ``None``: here
    forced) a compiled step is scanned for crossings in Python, one step per call; near
    another curve on the cheaper anchors its exact re-steps decide (``KernelStep.
    exact_anchors``), as ``kernel.run_steps`` does for the curves it scans.  The PCHIP arm's
    time then equals the compiled scan's within 1e-11 (measured ≤ 2.2e-12; 1.2e-9 at rtol
    1e-6 when the cheaper anchors decided)."""
    from toptrack.solver import curves

    problem = _pchip_arm()
    compiled = toptrack.solve(problem, verify=False, rtol=rtol)
    scanned = []
    original = curves._KernelStepper.__init__

    def init(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        original(self, *args, **kwargs)
        scanned.append(self._scan_each)

    exact = [0]
    anchors = kernel.KernelStep.exact_anchors

    def exact_anchors(self):  # type: ignore[no-untyped-def]
        exact[0] += 1
        return anchors(self)

    monkeypatch.setattr(curves.CurveSet, "_packed", lambda self: None)
    monkeypatch.setattr(curves._KernelStepper, "__init__", init)
    monkeypatch.setattr(kernel.KernelStep, "exact_anchors", exact_anchors)
    python = toptrack.solve(problem, verify=False, rtol=rtol)
    assert sum(scanned) >= 2
    assert exact[0] >= 2  # (the exact re-steps decided there)
    assert compiled.status == python.status == "optimal"
    assert python.duration == pytest.approx(compiled.duration, rel=1e-11, abs=0)
    assert len(python.result.events) == len(compiled.result.events)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_compiled_crossing_scan_equals_the_python_one(
    robot: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A compiled step that may cross another curve is scanned and refined by
    ``kernel.meet_event``; with ``curves._COMPILED_MEET = False`` the same is done by
    ``curves._first_event`` in Python.  Both follow the same arithmetic (the continuous
    extension, the other curves' envelope, Brent's method), so the solution is bit for bit
    the same: duration, events and the sampled motion (UR5 and Panda random splines, whose
    forward curves meet backward ones several times)."""
    pytest.importorskip("pinocchio")
    from toptrack.solver import curves

    problem = toptrack.Problem(*robot_spline(robot, 0))
    fast = toptrack.solve(problem, verify=False)
    monkeypatch.setattr(curves, "_COMPILED_MEET", False)
    slow = toptrack.solve(problem, verify=False)
    assert fast.status == slow.status == "optimal"
    assert fast.duration == slow.duration
    assert fast.result.events == slow.result.events
    t = np.linspace(0.0, fast.duration, 301)
    a, b = fast.trajectory.evaluate(t), slow.trajectory.evaluate(t)
    assert np.array_equal(a.q, b.q)
    assert np.array_equal(a.force, b.force)


def test_compiled_column_root_is_the_python_search_bit_for_bit() -> None:
    """``kernel.column_root`` (the singular-point search's root of one a_k, compiled) against
    ``switch_points._root`` — scipy's algorithm of Brent's method in Python on the same
    compiled values of the column, the independent driver — at every sign change of every
    a_k of a knotted random arm on a 2,001-point grid (bitwise), and at brackets without a
    sign change (the end nearer zero, as there)."""
    from toptrack.solver.curves import compiled_kernel
    from toptrack.solver.switch_points import _root

    limits, path = _knotted_limits()
    k = compiled_kernel(limits)
    grid = np.linspace(path.s_start, path.s_end, 2001)
    out = np.empty(1)
    checked = same_sign = 0
    for col in range(limits.m):
        cols = np.array([col], dtype=np.int64)

        def a_k(x: float, cols: np.ndarray = cols) -> float:
            kernel.columns(k.edges, k.coef, k.ndeg, x, cols, out)
            return float(out[0])

        values = np.array([a_k(float(x)) for x in grid])
        for i in range(grid.size - 1):
            changes = np.sign(values[i]) * np.sign(values[i + 1]) < 0
            if not changes and i % 97:
                continue
            a, b = float(grid[i]), float(grid[i + 1])
            xtol = 4 * np.finfo(float).eps * max(abs(a), 1.0)
            compiled = kernel.column_root(k.edges, k.coef, k.ndeg, cols, a, b, xtol)
            assert compiled == _root(a_k, a, b, xtol)
            checked += bool(changes)
            same_sign += not changes
    assert checked >= 8 and same_sign >= 50


def test_singular_point_values_batched_equal_one_root_at_a_time(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The singular-point search takes the MVC and the coefficients beside every root of
    every a_k in a few compiled calls (``switch_points._RootValues.prepare``), and every
    candidate's MVC in one (``_mvc_values``): the same switch points, bitwise, as one call per
    root and per candidate (the independent form: without the batches),
    on a PCHIP arm with singular points beside knots and an arm whose a_k have many roots."""
    from models import random_arm
    from toptrack.solver import switch_points as sp

    cases = []
    system, lim = random_arm(3, 2)
    path = SplinePath(np.random.default_rng(2).uniform(-1.0, 1.0, (5, 3)), interpolation="pchip")
    cases.append((system, path, [ForceLimit(lim["torque"])]))
    system, lim = random_arm(4, 0)
    wp = np.random.default_rng(100).uniform(-1.0, 1.0, (5, 4))
    wp[:, 2] = 0.3
    path = SplinePath(wp, interpolation="pchip")
    cases.append(
        (system, path, [ForceLimit(lim["torque"]), AccelerationLimit(lim["acceleration"])])
    )
    found = 0
    for system, path, limits in cases:
        cheb = ChebyshevLimits(ProjectedLimits(system, path, limits))
        batched = sp.find_switch_points(cheb, path.s_start, path.s_end)
        with monkeypatch.context() as mp:
            mp.setattr(sp._RootValues, "prepare", lambda self, roots: None)
            mp.setattr(
                sp,
                "_mvc_values",
                lambda limits, points: {x: sp._mvc_at(limits, x)[:2] for x in points},
            )
            alone = sp.find_switch_points(cheb, path.s_start, path.s_end)
        assert [(p.s, p.sd, p.kind, p.sdd, p.side) for p in batched] == [
            (p.s, p.sd, p.kind, p.sdd, p.side) for p in alone
        ]
        found += sum(p.kind == "singular" for p in batched)
    assert found >= 5


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_compiled_initial_active_is_the_python_decision(
    robot: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``curves.initial_active`` answers from ``kernel.start_active`` where the curve starts
    on a second-order row or cannot start (the interval of s̈ empty): at random points, on
    the breakpoints and the path's ends, from rest to above the MVC — and at the MVC within
    a few ulps, where the round-off allowance of the admissible interval (``_bounds_noise``)
    decides — and on the velocity-limit curve, for both modes and directions, the active row
    (or the reason there is none) is the Python function's (the independent form: with the
    compiled answer switched off)."""
    from toptrack.solver import curves

    system, path, rows_ = robot_spline(robot, 1)
    limits = ChebyshevLimits(ProjectedLimits(system, path, rows_))
    assert curves.compiled_kernel(limits) is not None
    rng = np.random.default_rng(3)
    ss = np.concatenate(
        [rng.uniform(path.s_start, path.s_end, 60), limits.breakpoints, [path.s_start, path.s_end]]
    )
    co = limits.evaluate(ss)
    mvc = rows.max_velocity(co)
    python_only = lambda *args: None  # noqa: E731
    answered = decided = empty = 0
    for i, s in enumerate(ss):
        acc_mvc, vlc = float(mvc.acceleration[i]), float(mvc.velocity[i])
        speeds = [0.0, 0.5 * acc_mvc, vlc, vlc * (1 - 1e-13), 2 * vlc]
        speeds += [acc_mvc * (1 + k * 2.2e-16) for k in (-8, -2, -1, 0, 1, 2, 8)]
        for sd in (x for x in speeds if math.isfinite(x)):
            for mode in (curves.MAX, curves.MIN):
                for direction in (1, -1):
                    fast = curves.initial_active(limits, float(s), sd, mode, direction)
                    got = curves._initial_compiled(limits, float(s), sd, mode, direction)
                    answered += got is not None
                    empty += isinstance(got, str)
                    with monkeypatch.context() as mp:
                        mp.setattr(curves, "_initial_compiled", python_only)
                        slow = curves.initial_active(limits, float(s), sd, mode, direction)
                    assert fast == slow, (s, sd, mode, direction)
                    decided += 1
    assert answered > decided // 3  # (the compiled answer is the common case)
    assert answered < decided  # (and the rest went to the Python function)
    assert empty > 0  # (the compiled code says why where the interval is empty)


def test_a_row_s_inertia_at_an_event_is_that_of_the_full_evaluation() -> None:
    """``curves._classify`` takes ``a`` of the event's row from one compiled column
    (``curves._inertia``): bitwise the value of the whole evaluation
    (``PhaseRhs.coefficients``) at random points, inside and clamped to a piece's window,
    and ``None`` (the full evaluation decides) beyond the interpolants."""
    from toptrack.solver import curves

    system, lim = random_arm(3, 2)
    path = SplinePath(np.random.default_rng(2).uniform(-1.0, 1.0, (5, 3)))
    limits = ChebyshevLimits(
        ProjectedLimits(system, path, [ForceLimit(lim["torque"]), VelocityLimit(lim["velocity"])])
    )
    assert curves.compiled_kernel(limits) is not None
    rng = np.random.default_rng(4)
    bps = limits.breakpoints
    compared = 0
    for trial in range(300):
        origin = float(rng.uniform(path.s_start, path.s_end))
        window = None if trial % 3 == 0 else (float(bps[0]), float(bps[-1]))
        rhs = curves.PhaseRhs(limits, curves.Active(0, 1), origin, window)
        sigma = float(rng.normal(scale=0.3))
        row = int(rng.integers(limits.m))
        got = curves._inertia(limits, rhs, sigma, row)
        s = origin + sigma
        if window is None and not path.s_start <= s <= path.s_end:
            assert got is None
            continue
        expected = float(rhs.coefficients(np.array([sigma])).a[0, row])
        assert got == expected, (origin, sigma, row)
        compared += 1
    assert compared > 200


class _ConstantRows:
    """Rows constant along ``0 ≤ s ≤ 1``, as ``ProjectedLimits`` presents them to
    ``curves.initial_active``, with the compiled kernel of the same constants (one Chebyshev
    term per column: the compiled value is the constant exactly)."""

    def __init__(self, cols: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        m = lo.size
        self.m, self.r = m, 0
        self.lo, self.hi = lo, hi
        self.elo = self.ehi = np.zeros(0)
        self.names = [f"row{k}" for k in range(m)]
        self.vnames: list[str] = []
        self.breakpoints = np.zeros(0)
        self.cols = cols
        self._kernel = kernel.Kernel(
            np.array([0.0, 1.0]), cols.reshape(1, 1, -1).copy(), np.array([1]), m, 0, lo, hi,
            self.elo, self.ehi,
        )  # fmt: skip

    def evaluate(self, s: np.ndarray) -> Coefficients:
        n, m = np.atleast_1d(s).size, self.m
        rows = np.broadcast_to(self.cols, (n, self.cols.size))
        empty = np.zeros((n, 0))
        return Coefficients(
            rows[:, :m], rows[:, m : 2 * m], rows[:, 2 * m : 3 * m], rows[:, 3 * m :],
            np.broadcast_to(self.lo, (n, m)), np.broadcast_to(self.hi, (n, m)),
            empty, empty, empty, empty,
        )  # fmt: skip


def test_compiled_initial_active_keeps_the_round_off_allowance_of_the_interval(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Where a row's inertia a is tiny and it sits at its static bound (beside a singular
    point), an interval of s̈ that is empty by less than the rows' round-off over |a|
    (``curves._bounds_noise``) still starts a curve: on random such rows at states just above
    the MVC the compiled answer (``kernel.start_active``) is the Python function's, and the
    allowance decides a good share of them: the compiled code answers many of those with a
    row (a smaller allowance would say the interval is empty there, as the Python function
    would then; a larger one would answer with a row where it says the interval is empty)."""
    from toptrack.solver import curves

    rng = np.random.default_rng(5)
    python_only = lambda *args: None  # noqa: E731
    decided_by_noise = compared = rescued = 0
    for _ in range(400):
        m = int(rng.integers(2, 5))
        a = rng.normal(size=m)
        a[0] = 10.0 ** rng.uniform(-12, -6) * rng.choice([-1.0, 1.0])
        b, c, d = rng.normal(size=m), rng.normal(size=m), np.zeros(m)
        hi, lo = np.abs(rng.normal(size=m)) + 1.0, -np.abs(rng.normal(size=m)) - 1.0
        if b[0] <= 0:
            b[0] = -b[0]
        c[0] = 0.0
        limits = _ConstantRows(np.concatenate([a, b, c, d]), lo, hi)
        co = limits.evaluate(np.array([0.5]))
        mvc = float(rows.max_velocity(co).acceleration[0])
        if not math.isfinite(mvc):
            continue
        for k in (1, 3, 10, 30, 100, 300, 1000, 3000):
            sd = mvc * (1 + k * 2.2e-16)
            bd = rows.acceleration_bounds(co, np.array([sd]))
            up, low = float(bd.upper[0]), float(bd.lower[0])
            floor = 16 * 64 * 2.220446049250313e-16 * max(abs(up), abs(low))
            decided_by_noise += (up < low - floor) != (up < low - curves._bounds_noise(co, sd, bd))
            for mode in (curves.MAX, curves.MIN):
                fast = curves.initial_active(limits, 0.5, sd, mode, 1)  # type: ignore[arg-type]
                compiled = curves._initial_compiled(limits, 0.5, sd, mode, 1)  # type: ignore[arg-type]
                rescued += isinstance(compiled, curves.Active) and up < low - floor
                with monkeypatch.context() as mp:
                    mp.setattr(curves, "_initial_compiled", python_only)
                    slow = curves.initial_active(limits, 0.5, sd, mode, 1)  # type: ignore[arg-type]
                assert fast == slow, (a, b, c, lo, hi, sd, mode)
                compared += 1
    assert compared > 1000
    assert decided_by_noise > 50, decided_by_noise
    assert rescued > 50, rescued  # (answered by the compiled code thanks to the allowance)


def test_a_bridge_is_located_in_closed_form_compiled_as_in_numpy() -> None:
    """A bridge (constant-acceleration arc through a singular point) is located by
    ``kernel.constant_locate``: bitwise the times, velocities and step indices of the numpy
    closed form (``curves._invert``; the independent form: the curve's compiled inversion
    switched off) at random points on and beyond it, at its ends and one ulp outside them,
    from rest and to rest, and NaN where it does not reach."""
    from toptrack.solver import curves

    rng = np.random.default_rng(6)
    compared = 0
    for trial in range(400):
        s_a = float(rng.uniform(-2.0, 2.0))
        s_b = s_a + float(10.0 ** rng.uniform(-6, 0))
        sd_a = 0.0 if trial % 4 == 0 else float(rng.uniform(0.0, 3.0))
        sd_b = 0.0 if trial % 4 == 1 else float(rng.uniform(0.1, 3.0))
        xs = np.concatenate(
            [
                rng.uniform(s_a - 1e-3, s_b + 1e-3, 30),
                [s_a, s_b, np.nextafter(s_a, -np.inf), np.nextafter(s_b, np.inf), np.nan],
            ]
        )
        fast = curves.bridge_curve(None, s_a, sd_a, s_b, sd_b, "bridge")  # type: ignore[arg-type]
        got = fast.locate(xs)
        assert fast.compiled_locate()
        slow = curves.bridge_curve(None, s_a, sd_a, s_b, sd_b, "bridge")  # type: ignore[arg-type]
        slow._fast = False
        expected = slow.locate(xs)
        for x, y in zip(got, expected, strict=True):
            assert np.array_equal(x, y, equal_nan=True), (trial, x, y)
            real = ~np.isnan(y)
            assert np.array_equal(np.signbit(x[real]), np.signbit(y[real])), trial
        compared += int(np.count_nonzero(~np.isnan(expected[0])))
    assert compared > 5000


def test_the_assembly_locates_each_curve_once_with_the_values_of_one_call_per_point(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``phase_plane._assemble`` locates the arcs' ends and the continuity checks with one
    call per curve (``_Located``): the arcs, the events and the sampled motion are bitwise
    those of one ``Curve.locate`` call per point (the independent form: the batching switched
    off), on a UR5 path whose profile crosses singular points on bridges."""
    from toptrack.solver import curves

    problem = toptrack.Problem(*robot_spline("ur5", 0))
    batched = toptrack.solve(problem, verify=False)
    with monkeypatch.context() as mp:
        mp.setattr(curves.Curve, "compiled_locate", lambda self: False)
        alone = toptrack.solve(problem, verify=False)
    assert batched.status == alone.status == "optimal"
    assert any(a.curve.end == "bridge" for a in batched.result.arcs)
    assert [(a.s_lo, a.s_hi, a.t_lo, a.t_hi, a.offset) for a in batched.result.arcs] == [
        (a.s_lo, a.s_hi, a.t_lo, a.t_hi, a.offset) for a in alone.result.arcs
    ]
    assert batched.result.events == alone.result.events
    assert batched.duration == alone.duration
    x, y = batched.trajectory.sample(500.0), alone.trajectory.sample(500.0)
    assert np.array_equal(x.q, y.q) and np.array_equal(x.force, y.force)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_switch_point_search_reusing_the_profile_s_columns_is_bitwise_the_same(
    robot: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The tangent and velocity functions of the switch-point search take every column at
    the grid from the MVC profile that computed them (``_Profile.columns``): the switch
    points, their velocities and slopes, are bitwise those found with the columns computed
    again (the independent form: profiles without columns), on UR5 and Panda paths with
    torque, velocity and acceleration limits."""
    from toptrack.solver import switch_points as sp

    original = sp.boundary_profile

    def without_columns(limits: Any, s: Any) -> Any:
        prof = original(limits, s)
        prof.columns = None
        return prof

    found = 0
    for seed in (0, 2):
        system, path, rows_ = robot_spline(robot, seed)
        cheb = ChebyshevLimits(ProjectedLimits(system, path, rows_))
        grid = np.linspace(path.s_start, path.s_end, 1001)
        prof = sp.boundary_profile(cheb, grid)
        assert prof.columns is not None
        tangent = sp._tangent_function(
            cheb, grid[1:-1], 1e-6, sp._profile_reusing(cheb, grid[1:-1], prof)
        )
        velocity = sp._velocity_function(cheb, grid, prof)
        reused = sp.find_switch_points(cheb, path.s_start, path.s_end)
        with monkeypatch.context() as mp:
            mp.setattr(sp, "boundary_profile", without_columns)
            again = sp.find_switch_points(cheb, path.s_start, path.s_end)
            tangent_again = sp._tangent_function(
                cheb, grid[1:-1], 1e-6, without_columns(cheb, grid[1:-1])
            )
            velocity_again = sp._velocity_function(cheb, grid, without_columns(cheb, grid))
        assert np.array_equal(tangent, tangent_again, equal_nan=True)
        assert np.array_equal(velocity, velocity_again, equal_nan=True)
        assert [(p.s, p.sd, p.kind, p.sdd, p.side) for p in reused] == [
            (p.s, p.sd, p.kind, p.sdd, p.side) for p in again
        ]
        found += len(reused)
    assert found >= 4


def test_the_right_hand_side_continues_its_stretch_past_the_breakpoint() -> None:
    """Past the edge of its window (the stretch between two breakpoints a curve is on) the
    compiled right-hand side ``kernel.accel`` continues that stretch's Chebyshev series —
    checked against numpy's ``chebval`` of the same coefficients at the same |x| > 1
    (independent arithmetic), on both sides of a knot (a forward curve's window ends there,
    a backward one's begins) — not the other stretch's series and not the value at the edge
    (a kink: steps shrank towards every knot) — on a PCHIP path, whose q″ jumps at the
    knots, so that the two sides' series differ; inside the window it is the plain
    evaluation, bitwise; past ``EXTEND`` stretch widths, NaN (the step shrinks)."""
    from numpy.polynomial import chebyshev

    from toptrack.solver.curves import compiled_kernel

    limits = ChebyshevLimits(_pchip_arm().projected_limits())  # (q″ jumps at the knots)
    k = compiled_kernel(limits)
    row, order_ = 1, 2  # a torque row
    acols = k.active_columns(row, order_)
    bound, sd = float(limits.evaluate(np.array([0.3])).hi[0, row]), 0.7
    buf = np.empty(4)
    edges = [float(e) for e in k.edges]

    def series(s: float, stretch: int) -> float:
        a_, b_, c_, d_ = (
            chebyshev.chebval(
                (2 * s - (edges[stretch] + edges[stretch + 1]))
                / (edges[stretch + 1] - edges[stretch]),
                k.coef[stretch, : k.ndeg[stretch], col],
            )
            for col in acols
        )
        return float((bound - b_ * sd * sd - d_ * sd - c_) / a_)

    bp = float(limits.breakpoints[0])
    j = edges.index(bp)  # the stretch beginning at the breakpoint
    # (stretch, the window just inside it as curves._window makes it, the direction past bp)
    for own, other, direction in ((j - 1, j, 1), (j, j - 1, -1)):
        lo, hi = edges[own], edges[own + 1]
        wlo = -np.inf if own == 0 else float(np.nextafter(lo, np.inf))
        whi = np.inf if own + 1 == len(edges) - 1 else float(np.nextafter(hi, -np.inf))
        width = hi - lo

        def accel(s: float, wlo: float = wlo, whi: float = whi) -> float:
            return float(
                kernel.accel(
                    k.edges, k.coef, k.ndeg, acols, order_, bound, 0.0, wlo, whi, s, sd, buf
                )
            )

        edge = whi if direction > 0 else wlo
        for frac in (0.001, 0.01, 0.09, 0.24):
            s = bp + direction * frac * width
            got = accel(s)
            assert got == pytest.approx(series(s, own), rel=1e-11, abs=1e-12)
            assert abs(got - accel(edge)) > 1e-9 * abs(got)  # (not the edge's value)
            assert abs(got - series(s, other)) > 1e-6 * abs(got)  # (not the other stretch)
        assert math.isnan(accel(bp + direction * (kernel.EXTEND + 0.01) * width))
        assert math.isnan(accel(math.nan))
        inside = lo + 0.6 * width
        cols = np.asarray(acols, dtype=np.int64)
        kernel.columns(k.edges, k.coef, k.ndeg, inside, cols, buf)
        plain = float((bound - buf[1] * sd * sd - buf[3] * sd - buf[2]) / buf[0])
        assert accel(inside) == plain


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_a_curve_crosses_a_breakpoint_without_shrinking_its_steps(robot: str) -> None:
    """Every compiled piece that ends on a breakpoint reaches it in one step from where the
    steps were of their own size: at most two steps start within 1 % of a stretch's width
    before the knot.  (With the right-hand side held at the window's edge beyond it, the
    steps shrank towards every knot, to ~1e-5 in time, and restarted small: three to five
    steps in that last 1 % on these splines, eight to ten in all.)"""
    system, path, limits = robot_spline(robot, 0)
    logged: list[Any] = []
    import toptrack.solver.phase_plane as pp

    original = pp.integrate_curve

    def logging(*args: Any, **kwargs: Any) -> Any:
        curve = original(*args, **kwargs)
        logged.append(curve)
        return curve

    mp = pytest.MonkeyPatch()
    mp.setattr(pp, "integrate_curve", logging)
    try:
        sol = toptrack.solve(toptrack.Problem(system, path, limits), verify=False)
    finally:
        mp.undo()
    assert sol.status == "optimal"
    bps = np.asarray(path.breakpoints, dtype=float)
    width = float(np.min(np.diff(np.concatenate([[path.s_start], bps, [path.s_end]]))))
    crossings = 0
    for curve in logged:
        for piece in curve.pieces[:-1]:
            if not piece.steps:
                continue
            end = curve.origin + float(piece.steps[-1].y1[0])
            if not np.any(np.abs(bps - end) <= 1e-12):
                continue
            crossings += 1
            near = [
                st
                for st in piece.steps
                if abs(curve.origin + float(st.y0[0]) - end) <= 0.01 * width
            ]
            assert len(near) <= 2, [float(st.h) for st in piece.steps]
    assert crossings >= 3


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_a_kink_located_in_one_compiled_call_is_the_python_check_s(
    robot: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``kernel.kink_locate`` (the bisection on the two pairs' rows and its check a few ulps
    either side, in one call) against the check as it is made in Python, on the direct
    path's ``boundary_profile`` (forced by the status "NaN beside it", 2): every switch point
    of the search bitwise the same.  And on rows that do not set the MVC on either side the
    check fails (status 1: the caller bisects on every row)."""
    from toptrack.solver import switch_points as sp

    compiled = kernel.kink_locate
    statuses: list[int] = []

    def counted(*args: Any) -> int:
        status = int(compiled(*args))
        statuses.append(status)
        return status

    def python_check(*args: Any) -> int:
        compiled(*args)  # (its bisection: out[0])
        return 2

    for seed in (0, 1, 2):
        system, path, rows_ = robot_spline(robot, seed)
        cheb = ChebyshevLimits(ProjectedLimits(system, path, rows_))
        with monkeypatch.context() as mp:
            mp.setattr(kernel, "kink_locate", counted)
            one_call = sp.find_switch_points(cheb, path.s_start, path.s_end)
            mp.setattr(kernel, "kink_locate", python_check)
            in_python = sp.find_switch_points(cheb, path.s_start, path.s_end)
        assert [(p.s, p.sd, p.kind, p.sdd, p.side) for p in one_call] == [
            (p.s, p.sd, p.kind, p.sdd, p.side) for p in in_python
        ]
    assert statuses and set(statuses) == {0}
    # its status against the check made in Python from its bisection (``_rows_pair_key``
    # and ``boundary_profile`` a few ulps either side), on every kink of the profile with
    # its own rows and with other rows beside them (where the check must fail, both ways)
    from itertools import combinations

    from toptrack.solver.curves import compiled_kernel

    system, path, rows_ = robot_spline(robot, 0)
    cheb = ChebyshevLimits(ProjectedLimits(system, path, rows_))
    k = compiled_kernel(cheb)
    assert k is not None
    grid = np.linspace(path.s_start, path.s_end, 1001)
    prof = sp.boundary_profile(cheb, grid)
    args = (k.edges, k.coef, k.ndeg, k.m, k.r, k.lo, k.hi, k.elo, k.ehi)
    length = float(path.s_end - path.s_start)
    eps = float(np.finfo(float).eps)
    seen = {0: 0, 1: 0, "pairs differ, full fails": 0}
    kinks = [j for j in range(grid.size - 1) if not np.array_equal(prof.pair[j], prof.pair[j + 1])]
    for j in kinks:
        own = np.unique(np.concatenate([prof.pair[j], prof.pair[j + 1]]))
        if own.min() < 0:
            continue
        for extra in [(), *combinations(range(k.m), 1)]:
            rows = np.unique(np.concatenate([own[:2], np.array(extra, dtype=np.int64)]))
            a, b, out = float(grid[j]), float(grid[j + 1]), np.empty(1)
            status = compiled(*args, rows, a, b, length, out)
            x = float(out[0])
            delta = 64 * eps * max(abs(x), length)
            ends = np.array([max(x - delta, a), min(x + delta, b)])
            few = sp._rows_pair_key(k, rows, k.m)(ends)
            pair = sp.boundary_profile(cheb, ends).pair
            full = pair[:, 0] * (k.m + 1) + pair[:, 1]
            expected = 1 if few[0] == few[1] else (0 if np.array_equal(full, few) else 1)
            assert status == expected, (j, rows, status)
            seen[status] += 1
            if few[0] != few[1] and expected == 1:
                seen["pairs differ, full fails"] += 1
    assert seen[0] and seen[1] and seen["pairs differ, full fails"], seen


def test_the_rows_events_are_shared_only_by_limits_of_one_structure() -> None:
    """The rows' events of a piece are cached across solves by the limits' structure (the
    numbers of rows and which bounds are finite): limits that differ only in a bound's value
    share them, limits with another bound infinite do not — each gets the events of its own
    finite bounds (a hand-made expectation: a row event per finite bound of every row but
    the active one)."""
    from types import SimpleNamespace

    from toptrack.solver.curves import Active, _Events

    def limits(lo1: float, hi1: float) -> Any:
        return SimpleNamespace(
            m=2,
            r=1,
            lo=np.array([-1.0, lo1]),
            hi=np.array([1.0, hi1]),
            elo=np.array([-np.inf]),
            ehi=np.array([2.0]),
        )

    rhs = SimpleNamespace(active=Active(row=0, side=1, order=2))

    def events(lim: Any) -> list[tuple[str, int, int]]:
        return [(sp.kind, sp.row, sp.side) for sp in _Events(lim, rhs, 1, 1.0, None, None).specs]

    both = [("row", 1, 1), ("row", 1, -1), ("vrow", 0, 1), ("stall", -1, 0), ("path_end", -1, 0)]
    assert events(limits(-3.0, 3.0)) == both
    assert events(limits(-5.0, 4.0)) == both  # (the same structure: shared)
    assert events(limits(-np.inf, 3.0)) == [both[0], *both[2:]]
    assert events(limits(-3.0, np.inf)) == both[1:]
    assert events(limits(-3.0, 3.0)) == both


def test_rest_flags_mark_where_rest_is_not_admissible() -> None:
    """``kernel.rest_flags`` (the dense search for the MVC's zeros): on a gravity bump
    g e^(−(x − c)²/w²) just above its bound (g = e^((h/w)²)), rest is inadmissible exactly
    for |x − c| < h (closed form; points within 1e-9 of the zone's edges not judged); and it
    agrees with ``rows.acceleration_bounds`` at ṡ = 0 on the same interpolated rows of a
    UR5 spline (torque, velocity and acceleration limits), where rest is admissible, and with
    a tenth of its torques, where it is not at some points (409 of 2,001)."""
    from toptrack.path.implicit import ImplicitPath, SymbolicEquations
    from toptrack.solver.switch_points import rest_suspects
    from toptrack.system.tensor import TensorSystem

    w, h, c = 0.05, 1.25e-3, 0.5503
    g = math.exp((h / w) ** 2)
    system = TensorSystem(
        ["x", "y"], [["1", "0"], ["0", "1"]], f"{g!r}*y*exp(-(x - {c})**2/{w}**2)"
    )
    path = ImplicitPath(SymbolicEquations(["x", "y"], ["y"], "x"), [0.0, 0.0], [1.0, 0.0])
    limits = ChebyshevLimits(
        toptrack.Problem(system, path, [ForceLimit([5.0, 1.0])]).projected_limits()
    )
    assert kernel.Kernel.create(limits) is not None
    limits.__dict__["_kernel"] = kernel.Kernel.create(limits)
    s = np.linspace(0.0, 1.0, 100_001)
    flags = rest_suspects(limits, s)
    judged = np.abs(np.abs(s - c) - h) > 1e-9
    np.testing.assert_array_equal(flags[judged], (np.abs(s - c) < h)[judged])
    assert flags.sum() > 200
    arm, spline, others = robot_spline("ur5", 0)
    for scale in (1.0, 0.1):  # (at 0.1 of its torques gravity wins at places)
        problem = toptrack.Problem(
            arm, spline, [ForceLimit(arm.effort_limits * scale), *others[1:]]
        )
        ur5 = ChebyshevLimits(problem.projected_limits())
        ur5.__dict__["_kernel"] = kernel.Kernel.create(ur5)
        s = np.linspace(0.0, 1.0, 2001)
        bounds = rows.acceleration_bounds(ur5.evaluate(s), np.zeros(s.size))
        inadmissible = (bounds.lower > bounds.upper) | (bounds.static_violation > 0)
        np.testing.assert_array_equal(rest_suspects(ur5, s), inadmissible)
        assert (0 < inadmissible.sum() < s.size) if scale < 1 else not inadmissible.any()


def test_rest_proved_admissible_from_the_coefficients_only_where_it_is() -> None:
    """``Kernel.rest_safe`` (the dense search for the MVC's zeros skipped where the rows'
    coefficients prove rest admissible): on a UR5 spline, every stretch is proved and the
    full ``rest_flags`` finds no inadmissible point among 20,001 (independent: the compiled
    flags of every point); at a tenth of the torques, every stretch holding a point the full
    flags mark is unproved, and ``rest_suspects`` with the proof equals the full flags point
    for point (so the infeasible answers of the dense search are unchanged)."""
    from toptrack.solver.switch_points import rest_proved, rest_suspects

    arm, spline, others = robot_spline("ur5", 0)
    s = np.linspace(0.0, 1.0, 20_001)
    for scale in (1.0, 0.1):
        problem = toptrack.Problem(
            arm, spline, [ForceLimit(arm.effort_limits * scale), *others[1:]]
        )
        ur5 = ChebyshevLimits(problem.projected_limits())
        k = kernel.Kernel.create(ur5)
        assert k is not None
        ur5.__dict__["_kernel"] = k
        full = np.empty(s.size, dtype=np.int64)
        kernel.rest_flags(k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, s, full)
        safe = k.rest_safe()
        where = np.clip(np.searchsorted(k.edges, s, side="right") - 1, 0, safe.size - 1)
        assert not np.any(full[safe[where]]), "a point marked on a stretch proved safe"
        np.testing.assert_array_equal(rest_suspects(ur5, s), full != 0)
        if scale == 1.0:
            assert safe.all() and rest_proved(ur5, 0.0, 1.0) and not full.any()
        else:
            assert full.any() and not safe.all() and not rest_proved(ur5, 0.0, 1.0)


def test_rest_proof_allows_for_the_position_rounding_past_a_stretch_end() -> None:
    """At a stretch's ends a point's position ``x`` on it rounds past ±1 by up to
    ~ε·|s|/width, where ``Σ c_j T_j(x)`` may exceed ``c_0 + Σ|c_j|``: on a stretch of width
    5e-5 at s ≈ 1001 (x(hi) − 1 = 2.3e-9, computed) a row's ``c = 0.5 + 0.5x`` evaluates to
    1 + 1.1e-9 at the upper end, past a bound 1.5e-10 above 1, and the compiled flags mark
    the point; the proof must not hold there (the room for that rounding, δ·Σ j²|c_j|), and
    it holds once the bound is 1e-6 above (a counterexample from a review, built so)."""
    lo, hi = 1000.9780356080079, 1000.9780856088037
    x_hi = (2.0 * hi - (lo + hi)) / (hi - lo)
    assert x_hi - 1.0 > 1e-9  # (the rounding the case is about)
    coef = np.zeros((1, 2, 8))  # m = 2 rows: columns a0 a1 b0 b1 c0 c1 d0 d1
    coef[0, 0, 0], coef[0, 0, 1] = 1e-4, 1e5
    coef[0, 0, 4], coef[0, 1, 4] = 0.5, 0.5  # c of row 0 = 0.5 + 0.5 x
    coef[0, 0, 5] = 0.5
    for margin, marked in ((1.5e-10, True), (1e-6, False)):
        k = kernel.Kernel(
            np.array([lo, hi]), coef, np.array([2]), 2, 0, np.array([-5.0, 0.0]),
            np.array([1.0 + margin, 1.0]), np.zeros(0), np.zeros(0),
        )  # fmt: skip
        out = np.empty(3, dtype=np.int64)
        s = np.array([lo, 0.5 * (lo + hi), hi])
        kernel.rest_flags(k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, s, out)
        assert bool(out[2]) == marked and not out[:2].any()
        assert bool(k.rest_safe()[0]) == (not marked)


def test_no_cusp_proof_holds_only_where_the_search_finds_none(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``switch_points._no_cusp_proved`` (the cusp search skipped where the interpolants of
    q′ prove that no coordinate set vanishes together): on 2–4-joint random arms through
    random waypoints, cubic and PCHIP, the full search (the proof disabled) finds a cusp on
    none of the paths proved, and the proof holds on every path where the full search
    finds none (of the 25 paths that make problems, 10 have PCHIP cusps at knots; the proof
    holds on the other 15, the UR5 and Panda splines among them)."""
    from toptrack.solver import switch_points

    proved = found = 0
    cases = []
    for n in (2, 3, 4):
        for seed in range(4):
            system, lim = random_arm(n, seed)
            wp = np.random.default_rng(100 + seed).uniform(-1.0, 1.0, (5, n))
            for interp in ("cubic", "pchip"):
                path = SplinePath(wp, interpolation=interp)
                cases.append((system, path, [ForceLimit(lim["torque"])]))
    for robot in ("ur5", "panda"):
        cases.append(robot_spline(robot, 0))
    prove = switch_points._no_cusp_proved
    for system, path, limits_ in cases:
        try:
            problem = toptrack.Problem(system, path, limits_)
        except toptrack.InputError:  # (a PCHIP end slope of zero: not a path to solve)
            continue
        limits = ChebyshevLimits(problem.projected_limits())
        proof = prove(limits, path.s_start, path.s_end)
        with monkeypatch.context() as patch:
            patch.setattr(switch_points, "_no_cusp_proved", lambda *args: False)
            cusps = switch_points.find_cusps(limits, path.s_start, path.s_end)
        assert not (proof and cusps), (path, cusps)
        assert proof or cusps, "a cusp-free path not proved"
        proved += proof
        found += bool(cusps)
    assert proved >= 12 and found >= 8  # (measured: 15 and 10)


def test_no_cusp_proof_is_sound_near_a_cusp_and_on_parts_of_a_path(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Soundness only, where the proof is tight: waypoints on a line through the origin,
    reversing along it (a cusp at every reversal of a PCHIP path, near them on a cubic
    one), moved off it by η = 1e-1 … 1e-12 (a review's sweep: the proof holds only from
    η ~ 1e-3 and the search finds cusps only below ~1e-9, neither in between) — and on random
    sub-ranges of the random arms' paths: the full search (the proof disabled) finds no
    cusp wherever the proof holds, and the sweep has cases of both."""
    from toptrack.solver import switch_points

    prove = switch_points._no_cusp_proved

    def full(limits: Any, a: float, b: float) -> list[float]:
        with monkeypatch.context() as patch:
            patch.setattr(switch_points, "_no_cusp_proved", lambda *args: False)
            return switch_points.find_cusps(limits, a, b)

    proved = found = 0
    rng = np.random.default_rng(7)
    f = np.array([0.0, 1.0, 0.3, 0.9, -0.2])
    g = np.array([0.0, 0.4, -0.7, 0.1, 0.5])
    for n in (2, 3):
        system, lim = random_arm(n, 1)
        v = rng.normal(size=n)
        v /= np.linalg.norm(v)
        w = rng.normal(size=n)
        w -= w.dot(v) * v
        w /= np.linalg.norm(w)
        for interp in ("cubic", "pchip"):
            for eta in 10.0 ** -np.arange(1, 13):
                path = SplinePath(np.outer(f, v) + eta * np.outer(g, w), interpolation=interp)
                try:
                    problem = toptrack.Problem(system, path, [ForceLimit(lim["torque"])])
                except toptrack.InputError:
                    continue
                limits = ChebyshevLimits(problem.projected_limits())
                for a, b in [(0.0, 1.0), *np.sort(rng.uniform(0.0, 1.0, (2, 2)), axis=1)]:
                    proof = prove(limits, float(a), float(b))
                    cusps = full(limits, float(a), float(b))
                    assert not (proof and cusps), (n, interp, eta, a, b, cusps)
                    proved += proof
                    found += bool(cusps)
    assert proved > 0 and found > 0
