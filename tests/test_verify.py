"""The independent checks can fail: they detect a wrong motion."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import toptrack
from toptrack.limits import ForceLimit
from toptrack.system.tensor import TensorSystem
from toptrack.verify import dense_check, simulate


def test_dense_check_reports_a_violated_limit(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    sol = paper_solutions["a"]
    p = sol.problem
    tighter = [ForceLimit([2.97, 2.0])]  # the motion uses |Q1| = 3 throughout
    viol, rel, _, _, worst, _ = dense_check(p.system, p.path, tighter, sol.trajectory)
    assert viol["force"] == pytest.approx(0.03, rel=1e-9)
    assert rel["force"] == pytest.approx(0.03 / 2.97, rel=1e-9)
    assert worst["force"]["row"] == "Q1"


def test_dense_check_sees_between_the_samples(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    # Q2 peaks strictly inside the motion of case (a); a bound just below that peak is
    # violated only there, not at the ends
    sol = paper_solutions["a"]
    p = sol.problem
    motion = sol.evaluate(np.linspace(0, sol.duration, 20001))
    peak = float(np.max(np.abs(motion.force[:, 1])))
    viol, *_ = dense_check(p.system, p.path, [ForceLimit([3.0, peak * (1 - 1e-4)])], sol.trajectory)
    assert viol["force"] == pytest.approx(peak * 1e-4, rel=0.02)


def test_dense_check_computes_the_inverse_dynamics_of_its_samples_once(
    paper_solutions, monkeypatch: pytest.MonkeyPatch
) -> None:  # type: ignore[no-untyped-def]
    """The force limits of the dense check reuse the inverse dynamics the trajectory computed
    for the same samples: one RNEA pass over them for any number of force-type limits, and
    bitwise the values of a separate pass (the check computed independently: each limit's
    own ``quantity``)."""
    sol = paper_solutions["a"]
    p = sol.problem
    limits = [ForceLimit([3.0, 2.0]), ForceLimit([2.9, 2.5])]
    system = p.system
    calls: list[int] = []
    original = type(system).inverse_dynamics

    def counted(self, q, v, a):  # type: ignore[no-untyped-def]
        calls.append(len(q))
        return original(self, q, v, a)

    monkeypatch.setattr(type(system), "inverse_dynamics", counted)
    shared = dense_check(system, p.path, limits, sol.trajectory)
    count = shared[3]
    assert calls.count(count) == 1  # (the trajectory's pass; none by the two limits)

    class Recompute:  # the limits' own passes, as before the reuse
        def __init__(self, system, motion, rnea):  # type: ignore[no-untyped-def]
            self.system = system

        def __getattr__(self, name):  # type: ignore[no-untyped-def]
            return getattr(self.system, name)

    from toptrack import verify

    monkeypatch.setattr(verify, "_KnownDynamics", Recompute)
    calls.clear()
    separate = dense_check(system, p.path, limits, sol.trajectory)
    assert calls.count(count) == 3
    assert shared[0] == separate[0] and shared[1] == separate[1] and shared[4] == separate[4]


def test_dense_check_against_another_model_uses_that_model(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    """The dense check's forces of another system than the trajectory's (here 1.5 times the
    paper arm's inertia, no gravity term) come from that system: the reuse of the
    trajectory's own inverse dynamics applies to its own system only (a review found the
    check passing such a motion)."""
    sol = paper_solutions["a"]
    p = sol.problem
    heavier = TensorSystem(
        ["q1", "q2"],
        [["1.5*(3 + 2*cos(q2))", "1.5*(1 + cos(q2))"], ["1.5*(1 + cos(q2))", "1.5"]],
    )
    limits = [ForceLimit([3.0, 2.0])]
    own = dense_check(p.system, p.path, limits, sol.trajectory)
    other = dense_check(heavier, p.path, limits, sol.trajectory)
    assert own[1]["force"] < 1e-9
    assert other[1]["force"] > 0.3  # (|Q1| = 3 at its bound, times 1.5)


def test_simulation_detects_a_model_mismatch(arm, paper_solutions) -> None:  # type: ignore[no-untyped-def]
    sol = paper_solutions["a"]
    heavier = TensorSystem(
        ["q1", "q2"],
        [
            ["1.01*(3 + 2*cos(q2))", "1.01*(1 + cos(q2))"],
            ["1.01*(1 + cos(q2))", "1.01"],
        ],
    )
    report = simulate(heavier, sol.problem.path, sol.trajectory)
    assert report.final_position_error > 1e-4
    assert report.max_path_residual > 1e-5
    exact = simulate(arm, sol.problem.path, sol.trajectory)
    assert exact.final_position_error < 1e-9


def test_verify_is_recorded_in_the_json_report(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    report = paper_solutions["b"].to_dict()
    for key in (
        "status",
        "duration",
        "events",
        "max_force_violation",
        "max_path_residual",
        "simulation",
    ):
        assert key in report
    assert report["status"] == "optimal"
    assert report["max_force_violation"] < 1e-12
    assert {e["kind"] for e in report["events"]} == {"switch", "saturation"}
    _ = toptrack  # the API is what produced the report


def test_simulation_integrators_agree(arm, paper_solutions) -> None:  # type: ignore[no-untyped-def]
    """The simulation by toptrack's Verner 9(8) (default) and by scipy's DOP853 (independent
    code): both track the planned motion of case (b) to ~1e-11, so they agree to that."""
    sol = paper_solutions["b"]
    p = sol.problem
    ours = simulate(arm, p.path, sol.trajectory, method="verner98")
    scipy = simulate(arm, p.path, sol.trajectory, method="dop853")
    for report in (ours, scipy):
        assert report.max_deviation < 1e-10
        assert report.final_position_error < 1e-10
        assert report.final_velocity_error < 1e-9
        assert report.max_path_residual < 1e-11


def test_simulation_controls_are_one_sided_at_the_switch(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    """Case (a) switches Q1 from +3 to −3 N m at t = 0.5208 s (seed paper, Fig. 2): the
    segment ending there is driven by +3 up to its end, the next one by −3 from its start,
    and both are interpolated (no stretch evaluated directly)."""
    from toptrack.verify import _Controls

    sol = paper_solutions["a"]
    traj = sol.trajectory
    segs = traj.time_law.segments
    k = next(i for i in range(len(segs) - 1) if segs[i].active.side != segs[i + 1].active.side)
    assert segs[k].t_end == pytest.approx(0.5208, abs=1e-4)
    before = _Controls(traj, [k], False, 1e-12)
    after = _Controls(traj, [k + 1], False, 1e-12)
    assert before.direct_pieces == after.direct_pieces == 0
    assert before(segs[k].t_end)[0] == pytest.approx(3.0, abs=1e-9)
    assert after(segs[k + 1].t_start)[0] == pytest.approx(-3.0, abs=1e-9)
    # between the nodes, the interpolant is the trajectory's own force
    t = np.linspace(segs[k].t_start, segs[k].t_end, 7)[1:-1]
    direct = traj.evaluate(t, k).force[:, 0]
    assert np.max(np.abs([before(x)[0] for x in t] - direct)) < 1e-11


def test_simulation_controls_of_all_segments_at_once_equal_one_at_a_time(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    """The simulation builds the control interpolants of every segment from a few batched
    evaluations of the trajectory (each time on its own segment): the same sub-intervals,
    and the same values to round-off, as built segment by segment."""
    from toptrack.verify import _control_pieces

    traj = paper_solutions["b"].trajectory
    segments = [k for k, sg in enumerate(traj.time_law.segments) if sg.t_end > sg.t_start]
    assert len(segments) > 3
    together = sorted(_control_pieces(traj, segments, False, 1e-12), key=lambda p: (p[2], p[0]))
    alone = sorted(
        (p for k in segments for p in _control_pieces(traj, [k], False, 1e-12)),
        key=lambda p: (p[2], p[0]),
    )
    assert [p[:3] for p in together] == [p[:3] for p in alone]
    for a, b in zip(together, alone, strict=True):
        assert (a[3] is None) == (b[3] is None)
        if a[3] is not None and b[3] is not None:
            np.testing.assert_allclose(a[3], b[3], rtol=1e-14, atol=1e-14)


def test_the_dense_checks_tangent_is_the_trajectorys_own() -> None:
    """The dense check takes the direction of motion ``q′`` from the same evaluation as the
    motion (``Trajectory.evaluate_with_dynamics``): bitwise ``Trajectory.tangent``, also on a
    piecewise-linear path, whose corners are stops where ``q′`` jumps."""
    from models import random_arm
    from toptrack.path.explicit import LinearPath
    from toptrack.verify import dense_times

    system, lim = random_arm(2, 5)
    path = LinearPath(np.array([[0.0, 0.0], [0.5, 0.2], [0.1, 0.6]]))
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(lim["torque"])]))
    t = dense_times(sol.trajectory, 100)
    motion, rnea, tangent = sol.trajectory.evaluate_with_dynamics(t)
    assert np.array_equal(tangent, sol.trajectory.tangent(t))
    assert np.array_equal(rnea, system.inverse_dynamics(motion.q, motion.qd, motion.qdd))
    assert np.max(np.abs(np.diff(tangent, axis=0))) > 0.1  # (it jumps at the corner)


def test_simulation_controls_of_a_steps_stages_at_once_equal_one_at_a_time(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    """``_Controls.many`` (the controls of all stages of a simulation step in one call) gives
    what ``_Controls.__call__`` gives time by time — the independent value: the barycentric
    formula of each sub-interval evaluated alone — to round-off; bitwise on the anchors
    (a step starts and ends on a sub-interval's end), across sub-intervals, and on a stretch
    with a directly evaluated sub-interval."""
    from toptrack.integrate.rk import DENSE_NODES
    from toptrack.verify import _Controls

    traj = paper_solutions["b"].trajectory
    segments = [k for k, sg in enumerate(traj.time_law.segments) if sg.t_end > sg.t_start]
    controls = _Controls(traj, segments, False, 1e-12)
    pieces = controls._pieces
    assert len(pieces) > 5
    rng = np.random.default_rng(3)
    anchors = np.concatenate([p[0] + DENSE_NODES * p[1] for p in pieces[:4]])
    inside = np.sort(rng.uniform(pieces[0][0], pieces[5][0] + pieces[5][1], 40))
    for t in (anchors, inside, np.concatenate([inside[:7], anchors[::5]])):
        together = controls.many(t)
        alone = np.column_stack([controls(float(x)) for x in t])
        scale = np.max(np.abs(alone), axis=1, keepdims=True)
        assert np.max(np.abs(together - alone) / scale) < 1e-14
    assert np.array_equal(controls.many(anchors), np.column_stack([controls(x) for x in anchors]))
    # a sub-interval evaluated directly: there as time by time (the trajectory's own values)
    start, width, segment, _ = pieces[2]
    direct = _Controls(traj, segments, False, 1e-12, [*pieces[:2], (start, width, segment, None)])
    t = np.concatenate([start + width * np.array([0.1, 0.5, 0.9]), inside[:5]])
    alone = np.column_stack([direct(float(x)) for x in t])
    assert np.max(np.abs(direct.many(t) - alone) / np.max(np.abs(alone), axis=1)[:, None]) < 1e-14
    # within a subnormal of an anchor: no warning, the values of one time at a time
    assert pieces[0][0] == 0.0  # (a subnormal away from its first anchor)
    near = np.array([1e-320, pieces[1][0] + 0.3 * pieces[1][1]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = controls.many(near)
        alone = np.column_stack([controls(float(x)) for x in near])
    assert np.array_equal(got, alone) and np.array_equal(got[:, 0], pieces[0][3][:, 0])


def test_the_simulation_takes_its_stage_controls_from_the_announced_batch(
    paper_solutions, monkeypatch: pytest.MonkeyPatch
) -> None:  # type: ignore[no-untyped-def]
    """With toptrack's Verner stepper the simulation's right-hand side finds every stage's
    controls in the batch the step announced: the one-time-at-a-time interpolation runs
    only for the starting-step estimates (two per stretch), not per stage."""
    from toptrack import verify

    sol = paper_solutions["b"]
    calls = {"one": 0, "rhs": 0}
    one, rhs = verify._Controls.__call__, verify._StretchRhs.__call__

    def counted_one(self, t):  # type: ignore[no-untyped-def]
        calls["one"] += 1
        return one(self, t)

    def counted_rhs(self, tau, y):  # type: ignore[no-untyped-def]
        calls["rhs"] += 1
        return rhs(self, tau, y)

    monkeypatch.setattr(verify._Controls, "__call__", counted_one)
    monkeypatch.setattr(verify._StretchRhs, "__call__", counted_rhs)
    p = sol.problem
    report = simulate(p.system, p.path, sol.trajectory)
    stretches = len({id(sg.rhs) for sg in sol.trajectory.time_law.segments})
    assert calls["rhs"] > 10 * stretches and calls["one"] <= 2 * stretches
    assert report.max_deviation < 1e-8


def test_the_integrator_announces_the_stage_times_it_calls_at() -> None:
    """``rk_step`` tells a right-hand side with ``stage_times`` every time it is then called
    at, as the very floats (the simulation looks its controls up by them), and the step is
    bitwise the step without the announcement."""
    from toptrack.integrate.rk import rk_step
    from toptrack.integrate.tableaus import VERNER98

    class Rhs:
        def __init__(self) -> None:
            self.announced: list[float] = []
            self.called: list[float] = []

        def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
            self.called.append(float(t))
            return np.vstack([y[1], -np.sin(3.0 * t) * y[0]])

    class Announcing(Rhs):
        def stage_times(self, times: np.ndarray) -> None:
            self.announced += times.tolist()

    y0 = np.array([[0.3], [-1.2]])
    plain, told = Rhs(), Announcing()
    t0, h = 0.7123456789, 0.0317
    a = rk_step(plain, VERNER98, t0, y0, h)
    b = rk_step(told, VERNER98, t0, y0, h)
    assert len(told.announced) == VERNER98.stages
    assert told.called == plain.called and set(told.called) <= set(told.announced)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_the_configuration_alone_is_the_evaluated_motions() -> None:
    """``Trajectory.configuration`` (the simulation's planned ``q`` at every accepted step,
    all stretches at once) is bitwise the ``q`` of ``Trajectory.evaluate`` at the same times
    — also on a path with a stop, where the motion switches pieces, and after the end."""
    from models import random_arm
    from toptrack.path.explicit import LinearPath

    system, lim = random_arm(2, 5)
    path = LinearPath(np.array([[0.0, 0.0], [0.5, 0.2], [0.1, 0.6]]))
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit(lim["torque"])]))
    t = np.concatenate([np.linspace(0.0, sol.duration, 997), [sol.duration + 0.1]])
    q = sol.trajectory.configuration(t)
    assert np.array_equal(q, sol.trajectory.evaluate(t).q)
    assert np.array_equal(q[-1], path.q_end)


def test_the_dense_check_covers_the_path_and_sees_a_narrow_well_the_solver_missed() -> None:
    """A gravity well 7e-4 of the path wide (|Q2| = 4 e^(−(x − c)²/w²) > 1 for
    |x − c| < w √(ln 4), w = 3e-4, whatever the motion) that the interpolants' first samples
    miss (the fit converges to a constant) and the curves' steps pass over: the motion
    planned through it has |Q2| = 4 there.  The dense check's samples are about 1/2,000 of
    the path apart in s, at most (``verify.PATH_SAMPLES``), so it sees the violation and the result
    is failed, not optimal (with 100 points a step alone, as until 2026-12-22, it was
    "optimal", the check passing)."""
    from toptrack.path.implicit import ImplicitPath, SymbolicEquations
    from toptrack.verify import PATH_SAMPLES, dense_times

    g, w, c = 4.0, 3e-4, 0.5024
    system = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]], f"{g}*y*exp(-(x - {c})**2/{w}**2)")
    path = ImplicitPath(SymbolicEquations(["x", "y"], ["y"], "x"), [0.0, 0.0], [1.0, 0.0])
    problem = toptrack.Problem(system, path, [ForceLimit([5.0, 1.0])])
    unchecked = toptrack.solve(problem, verify=False)
    assert unchecked.status == "optimal"  # (the solver's own resolution misses it)
    s = unchecked.trajectory.time_law.evaluate(dense_times(unchecked.trajectory, 100))[0]
    assert np.max(np.diff(s)) <= 1.1 / PATH_SAMPLES  # (uniform in time between two: ~1/2,000)
    sol = toptrack.solve(problem)
    assert sol.status == "failed" and "force limit violated" in sol.message, sol.message
