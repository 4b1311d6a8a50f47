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

import itertools
import re

import numpy as np
import pytest

import toptrack
from models import random_arm, random_waypoints
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.limits.base import ProjectedLimits
from toptrack.path.explicit import SplinePath
from toptrack.solver import phase_plane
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


def _transition(text: str) -> tuple[str, str] | None:
    """``(from, to)`` of an event's text: ``"X → Y"``, or ``"… (X → Y)"`` of a switch."""
    m = re.search(r"\(([^()]*) → ([^()]*)\)\s*$", text)
    if m:
        return m.group(1), m.group(2)
    if " → " in text and "(" not in text:
        a, b = text.split(" → ")
        return a, b
    return None


# velocity limits followed by curves that change their active limit at one point, met by
# others there (each case was wrong once while these changes were made: (3, 4) lost its
# ``a3 lower → v1 limit``, (4, 15) said ``v1 → a4 upper``, ``a4 upper → v1``,
# ``v1 → a4 upper`` at one s, (3, 10), (4, 12), (6, 1) undid events where they happened)
CHAINS = [(3, 4), (4, 15), (2, 1), (3, 10), (4, 12), (6, 1), (6, 23)]


@pytest.mark.parametrize(("n", "seed"), CHAINS, ids=[f"n{n}-seed{s}" for n, s in CHAINS])
def test_the_events_chain(n: int, seed: int) -> None:
    """Each change of the active limit starts from the limit the one before went to, and no
    change is undone at the point where it happens: the sequence of limits the optimum
    follows, read off the events, is consistent (an independent property of the list; at the
    previous commit it held on all 220 problems of the review sweep)."""
    events = toptrack.solve(_problem(n, seed), verify=False).result.events
    chain = [(e[1], _transition(e[3])) for e in events]
    assert any(tr is not None for _, tr in chain)
    for (s_a, a), (s_b, b) in itertools.pairwise(chain):
        if a is None or b is None:
            continue
        assert a[1] == b[0], (n, seed, s_a, a, s_b, b)
        assert not (abs(s_a - s_b) <= 1e-12 and a == b[::-1]), (n, seed, s_a, a, b)


def test_net_saturations_merge_a_chain_at_one_point() -> None:
    """Hand-made lists: a chain at one point becomes its net change, or nothing where it
    comes back; events apart, or not chaining, are kept as they are."""
    net = phase_plane._net_saturations
    sat = "saturation"
    run = [
        (1.0, 0.5, sat, "v1 limit → a4 upper"),
        (1.0, 0.5 + 4e-16, sat, "a4 upper → v1 limit"),
        (1.0, 0.5, sat, "v1 limit → a4 upper"),
    ]
    assert net(run, 1e-15) == [(1.0, 0.5, sat, "v1 limit → a4 upper")]
    assert net(run[:2], 1e-15) == []
    assert net(run, 0.0) == run  # (4e-16 apart: not one point at no slack)
    apart = [(1.0, 0.5, sat, "a1 upper → v1 limit"), (2.0, 0.6, sat, "v1 limit → a1 upper")]
    assert net(apart, 1e-15) == apart
    other = [(1.0, 0.5, sat, "a1 upper → v1 limit"), (1.0, 0.5, sat, "a2 upper → v2 limit")]
    assert net(other, 1e-15) == other
    switch = [(1.0, 0.5, "switch", "maximum → minimum progress acceleration (a1 upper → a1 lower)")]
    assert net(switch + switch, 1e-15) == switch + switch
