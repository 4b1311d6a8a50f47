"""Pieces that follow a velocity limit stay on it at every tolerance.

Along such a piece the row ``e(s) ṡ`` is held at its bound ``B`` by the ODE
``s̈ = −e′ṡ²/e``, whose exact solutions keep ``e ṡ`` constant but whose numerical ones keep
it only to the integrator's error: at rtol 1e-6, 33 of 100 random arms (tests/models.py,
n = 2, 3, 4, 6, seeds 0–24) came out with a velocity limit exceeded by 1.5e-9 … 1.3e-6 of
its bound on the dense resampling (verification failed).  Each step's end and continuous
extension is now projected back onto ``ṡ = B / e`` (compiled: ``kernel.on_velocity_limit``;
numpy: ``PhaseRhs.on_velocity_limit``).

The expected values are the limits themselves and the rows evaluated from the path and the
model directly (``ProjectedLimits``, not the solver's interpolants)."""

from __future__ import annotations

import numpy as np
import pytest

import toptrack
from models import random_arm, random_waypoints
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.limits.base import ProjectedLimits
from toptrack.path.explicit import SplinePath
from toptrack.verify import VIOLATION_TOLERANCE

# random arms whose optimum follows a velocity limit; at rtol 1e-6 before the projection:
# (2, 12) violated it by 1.34e-6, (3, 21) by 5.9e-8 (and an acceleration limit by 9e-7,
# s̈ there being −e′ṡ²/e of the drifted ṡ), (2, 1) by 1.2e-7
ARMS = [(2, 12), (3, 21), (2, 1)]


def _problem(n: int, seed: int) -> toptrack.Problem:
    system, lim = random_arm(n, seed)
    return toptrack.Problem(
        system,
        SplinePath(random_waypoints(n, seed)),
        [
            ForceLimit(lim["torque"]),
            VelocityLimit(lim["velocity"]),
            AccelerationLimit(lim["acceleration"]),
        ],
    )


def _following(sol: toptrack.Solution) -> list[tuple[object, object]]:
    """``(curve, piece)`` of every piece with steps that follows a velocity limit."""
    return [(c, p) for c in sol.result.curves for p in c.pieces if p.active.order == 1 and p.steps]


@pytest.mark.parametrize("jit", ["on", "off"])
@pytest.mark.parametrize("rtol", [1e-6, 1e-4])
@pytest.mark.parametrize(("n", "seed"), ARMS, ids=[f"n{n}-seed{s}" for n, s in ARMS])
def test_no_limit_is_exceeded_at_a_loose_tolerance(
    n: int, seed: int, rtol: float, jit: str
) -> None:
    sol = toptrack.solve(_problem(n, seed), rtol=rtol, jit=jit, simulate=False)
    assert _following(sol), "the optimum of this case follows a velocity limit"
    assert sol.status == "optimal", sol.message
    assert sol.checks is not None
    for kind, value in sol.checks.relative_violations.items():
        assert value <= VIOLATION_TOLERANCE, (kind, value)


@pytest.mark.parametrize("jit", ["on", "off"])
def test_every_anchor_of_a_following_piece_is_on_its_limit(jit: str) -> None:
    """``e ṡ = B`` at every anchor of every step after a piece's start, with ``e`` from the
    model directly: to the interpolants' error (≤ 1e-12 here), where the unprojected
    integration at rtol 1e-6 is off by ~1e-6."""
    problem = _problem(2, 12)
    sol = toptrack.solve(problem, rtol=1e-6, jit=jit, verify=False)
    direct = ProjectedLimits(problem.system, problem.path, problem.limits)
    worst = 0.0
    pieces = _following(sol)
    assert pieces
    for curve, piece in pieces:
        row, side = piece.active.row, piece.active.side
        for step in piece.steps:
            y = step(step.theta_nodes())
            # (the piece's rows are those of its stretch between knots: a step cut at a knot
            # may end a re-step's error beyond it, where its rows are taken at the knot)
            lo, hi = piece.rhs.window or (-np.inf, np.inf)
            s = np.clip(curve.origin + y[0], lo, hi)
            co = direct.evaluate(s)
            bound = co.ehi[:, row] if side > 0 else co.elo[:, row]
            rel = np.abs(co.e[:, row] * y[1] - bound) / np.abs(bound)
            worst = max(worst, float(np.max(rel[1:])))
    assert worst <= 1e-12, worst
