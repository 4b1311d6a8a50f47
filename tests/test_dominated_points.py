"""Singular points above an extremal curve are not integrated from (issue 6).

The comparison principle (Miele; ``solver/phase_plane.py``): an extremal curve bounds the
optimum from above, and the curves from a point above one of them stay above it where it
exists — so a singular point above a curve already integrated is not on the optimum, and
the solver skips its curves and its bridge (backward curves from right to left).  The
other kinds of candidates (kinks, transitions, velocity switch points) are not even located
where the curves so far lie well below the MVC beside them.

Expected values: the same problem solved with every singular point's curves integrated
(the solver before the pruning, obtained by making the domination test always say "no") —
a second run of the algorithm whose candidates include every point of the first (its
forward curves may stop earlier, at the extra backward curves they meet).  The
minimum time and the sampled motion must agree to round-off, and every point the pruned run
skipped must lie above the optimal profile of the full run (its lower envelope of all
curves), which checks the principle on the result rather than trusting it.
"""

from __future__ import annotations

import numpy as np
import pytest

import toptrack
from toptrack.solver import phase_plane
from toptrack.solver.curves import CurveSet

pytest.importorskip("pinocchio")

from models import robot_spline


def _problem(robot: str, seed: int) -> toptrack.Problem:
    return toptrack.Problem(*robot_spline(robot, seed))


@pytest.mark.parametrize(("robot", "seed"), [("ur5", 0), ("ur5", 1), ("panda", 0)])
def test_singular_points_above_a_curve_are_skipped_and_the_motion_is_unchanged(
    robot: str, seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    problem = _problem(robot, seed)
    pruned = toptrack.solve(problem, verify=False)
    monkeypatch.setattr(phase_plane, "_above", lambda *args: False)
    full = toptrack.solve(problem, verify=False)
    assert pruned.status == full.status == "optimal", (pruned.message, full.message)
    assert pruned.duration == pytest.approx(full.duration, rel=1e-13, abs=0.0)
    rate = 500.0
    a, b = pruned.trajectory.sample(rate), full.trajectory.sample(rate)
    assert a.q.shape == b.q.shape
    for x, y in ((a.q, b.q), (a.qd, b.qd), (a.force, b.force)):
        assert np.max(np.abs(x - y)) <= 1e-11 * (np.max(np.abs(y)) + 1.0)

    def singular(res: phase_plane.PhasePlaneResult) -> list[float]:
        return [p.s for p in res.switch_points if p.kind == "singular"]

    kept = singular(pruned.result)
    skipped = [
        p
        for p in full.result.switch_points
        if p.kind == "singular" and not any(p.s == s for s in kept)
    ]
    # (these problems have dominated singular points: the test would not test otherwise)
    assert skipped
    assert set(kept) <= set(singular(full.result))
    assert len(pruned.result.curves) < len(full.result.curves)
    envelope = CurveSet(full.result.curves)
    for p in skipped:
        optimum = float(envelope.velocity_at(p.s)[0])
        assert p.sd > optimum * (1 + 1e-6), (p.s, p.sd, optimum)


def test_a_point_is_dominated_only_strictly_above_a_curve_that_reaches_it() -> None:
    """``_above`` on a curve of a solved problem: a point 2e-6 above the curve's velocity
    (``Curve.velocity_at``, its own inversion of the steps) at its ``s`` is dominated; 5e-7
    above (within the 1e-6 allowance for the curves' round-off), on it or below it, it is
    not; nor where no curve reaches (beyond the curve's span), nor without curves."""
    from toptrack.solver.switch_points import SwitchPoint

    sol = toptrack.solve(_problem("ur5", 0), verify=False)
    curve = max(sol.result.curves, key=lambda c: len(c.steps()))
    lo, hi = curve.s_range()
    s = 0.5 * (lo + hi)
    v = float(curve.velocity_at(s)[0])
    assert v > 0

    def at(sd: float, where: float = s) -> bool:
        return phase_plane._above(SwitchPoint(where, sd, "singular"), [curve])

    assert at(v * (1 + 2e-6))
    assert not at(v * (1 + 5e-7))
    assert not at(v)
    assert not at(0.5 * v)
    assert not at(10 * v, hi + 0.01 * (hi - lo))
    assert not phase_plane._above(SwitchPoint(s, 10 * v, "singular"), [])


@pytest.mark.parametrize(("robot", "seed"), [("ur5", 0), ("panda", 1), ("panda", 2)])
def test_other_candidates_far_above_the_curves_are_not_located(
    robot: str, seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The kinks, transitions and velocity switch points the first search defers
    (``find_switch_points(deferred=…)``) and the phase plane never locates change nothing:
    the same problem solved with every candidate located first (the search without
    ``deferred``, as before 2026-12-22) has the same minimum time, to the last bit on these
    (the same curves), and the same events; and every candidate that was not located lies
    above the optimal profile of that run (the lower envelope of its curves) once located,
    by more than the 1 % the skip allows for (but for one on a switch point that outranks it,
    which the phase plane would drop once located: a kink on a singular point)."""
    from toptrack.solver.switch_points import Deferred, coincide, rank

    problem = _problem(robot, seed)
    find = phase_plane.find_switch_points
    seen: list[Deferred] = []
    asked: list[Deferred] = []

    def spy(*args: object, **kwargs: object) -> object:
        out = find(*args, **kwargs)  # type: ignore[arg-type]
        seen.extend(kwargs.get("deferred") or [])  # type: ignore[arg-type]
        return out

    locate = Deferred.locate
    monkeypatch.setattr(phase_plane, "find_switch_points", spy)

    def noted(d: Deferred) -> object:
        asked.append(d)
        return locate(d)

    monkeypatch.setattr(Deferred, "locate", noted)
    lazy = toptrack.solve(problem, verify=False)

    def every(*args: object, deferred: object = None, **kwargs: object) -> object:
        return find(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(phase_plane, "find_switch_points", every)
    eager = toptrack.solve(problem, verify=False)
    assert lazy.status == eager.status == "optimal", (lazy.message, eager.message)
    assert lazy.duration == eager.duration
    assert [(e.s, e.kind, e.detail) for e in lazy.events] == [
        (e.s, e.kind, e.detail) for e in eager.events
    ]
    skipped = [d for d in seen if not any(d is x for x in asked)]
    assert len(skipped) >= 5 and asked  # (the test would not test otherwise)
    envelope = CurveSet(eager.result.curves)
    length = float(problem.path.s_end - problem.path.s_start)
    for d in skipped:
        p = locate(d)
        # (one that coincides with a switch point of the eager run ranked before it would
        # be dropped once located, as the phase plane drops it: a kink on a singular point)
        if p is None or any(
            coincide(p, q, length) and rank(q) < rank(p) for q in eager.result.switch_points
        ):
            continue
        optimum = float(envelope.velocity_at(p.s)[0])
        assert p.sd > optimum * 1.01, (d.kind, p.s, p.sd, optimum)
