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
from typing import Any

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
    # (the first solve's own result: a failed one would be solved again evaluating the
    # dynamics directly, on the numpy path, which would hide a fault of the compiled one)
    assert "retry" not in sol.options, sol.options["retry"]
    assert ("compiled" in sol.options["implementation"]) == (jit == "on")
    assert sol.checks is not None
    for kind, value in sol.checks.relative_violations.items():
        assert value <= VIOLATION_TOLERANCE, (kind, value)


@pytest.mark.parametrize("jit", ["on", "off"])
def test_every_anchor_of_a_following_piece_is_on_its_limit(jit: str) -> None:
    """``e ṡ = B`` on every step of a piece that follows a velocity limit, with ``e`` from
    the model directly, to the interpolants' error (≤ 1e-12 here): at the step's end and
    its continuous extension's anchors as stored (after the start, which is where the piece
    began or the projected end before it), and at the midpoints between the anchors as the
    step evaluates them.  Unprojected, the integration at rtol 1e-4 is off by ~1e-5 at the
    anchors, and the anchors' interpolant by up to ~5e-9 between them."""
    problem = _problem(2, 12)
    sol = toptrack.solve(problem, rtol=1e-4, jit=jit, verify=False)
    direct = ProjectedLimits(problem.system, problem.path, problem.limits)
    pieces = _following(sol)
    assert pieces

    def worst_of(curve: Any, piece: Any, y: np.ndarray) -> float:
        row, side = piece.active.row, piece.active.side
        # (the piece's rows are those of its stretch between knots: a step cut at a knot
        # may end a re-step's error beyond it, where its rows are taken at the knot)
        lo, hi = piece.rhs.window or (-np.inf, np.inf)
        co = direct.evaluate(np.clip(curve.origin + y[0], lo, hi))
        bound = co.ehi[:, row] if side > 0 else co.elo[:, row]
        return float(np.max(np.abs(co.e[:, row] * y[1] - bound) / np.abs(bound)))

    at_anchors = between = 0.0
    for curve, piece in pieces:
        for step in piece.steps:
            stored = np.column_stack([step._node_values()[:, 1:], step.y1])
            at_anchors = max(at_anchors, worst_of(curve, piece, stored))
            theta = step.theta_nodes()
            between = max(between, worst_of(curve, piece, step(0.5 * (theta[1:] + theta[:-1]))))
    assert at_anchors <= 1e-12, at_anchors
    assert between <= 1e-12, between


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
# ``v1 → a4 upper`` at one s, (3, 10), (4, 12), (6, 1) undid events where they happened;
# (4, 1) said ``v4 → a2 upper`` twice, then ``a2 upper → v4``, at s = 0.8268 once its
# switch points' curves were taken in another order: three curves there)
CHAINS = [(3, 4), (4, 15), (2, 1), (3, 10), (4, 12), (6, 1), (6, 23), (4, 1)]


@pytest.mark.parametrize("rtol", [1e-10, 1e-6, 1e-4])
@pytest.mark.parametrize(("n", "seed"), CHAINS, ids=[f"n{n}-seed{s}" for n, s in CHAINS])
def test_the_events_chain(n: int, seed: int, rtol: float) -> None:
    """Each change of the active limit starts from the limit the one before went to, and no
    change is undone at the point where it happens: the sequence of limits the optimum
    follows, read off the events, is consistent (an independent property of the list; it
    held on all 220 problems of the review sweep at rtol 1e-10 before these changes, and
    after them at rtol 1e-10, 1e-6 and 1e-4)."""
    events = toptrack.solve(_problem(n, seed), rtol=rtol, verify=False).result.events
    chain = [(e[1], _transition(e[3])) for e in events]
    assert any(tr is not None for _, tr in chain)
    for (s_a, a), (s_b, b) in itertools.pairwise(chain):
        if a is None or b is None:
            continue
        assert a[1] == b[0], (n, seed, s_a, a, s_b, b)
        assert not (abs(s_a - s_b) <= 1e-12 and a == b[::-1]), (n, seed, s_a, a, b)


def test_net_saturations_merge_a_chain_at_one_point() -> None:
    """Hand-made lists: a chain at one point that goes back and forth becomes its net
    change; a touch of a limit (there and back, or through it to a third) at one point,
    events apart, events that do not chain, switches and names that do not parse are kept
    as they are."""
    net = phase_plane._net_saturations
    sat = "saturation"
    run = [
        (1.0, 0.5, sat, "v1 limit → a4 upper"),
        (1.0, 0.5 + 4e-16, sat, "a4 upper → v1 limit"),
        (1.0, 0.5, sat, "v1 limit → a4 upper"),
    ]
    assert net(run, 1e-15) == [(1.0, 0.5, sat, "v1 limit → a4 upper")]
    assert net(run[:2], 1e-15) == run[:2]  # (touched and left: kept)
    assert net(run, 0.0) == run  # (4e-16 apart: not one point at no slack)
    # (three curves at one point: their changes' times out of order, netted all the same)
    tie = [
        (1.0, 0.5, sat, "v4 limit → a2 upper"),
        (1.0, 0.5 + 4e-16, sat, "v4 limit → a2 upper"),
        (1.0, 0.5, sat, "a2 upper → v4 limit"),
    ]
    assert net(tie, 1e-15) == [(1.0, 0.5, sat, "v4 limit → a2 upper")]
    assert net(tie[::-1], 1e-15) == [(1.0, 0.5, sat, "v4 limit → a2 upper")]
    # (a change and, apart from it in the graph, a limit touched twice: kept)
    loose = [(1.0, 0.5, sat, "a1 upper → v1 limit")] + 2 * [
        (1.0, 0.5, sat, "a3 lower → v3 limit"),
        (1.0, 0.5, sat, "v3 limit → a3 lower"),
    ]
    assert net(loose, 1e-15) == loose
    # (a change of other limits at the point neither blocks a back and forth's netting nor
    # is merged into it; one that chains with it is: a1 → v1 → a4 → v1 → a4 is a1 → a4)
    other = (1.0, 0.5, sat, "a1 upper → a2 lower")
    beside = [run[0], other, *run[1:]]
    assert net(beside, 1e-15) == [run[0], other]
    separate = [
        (1.0, 0.5, sat, "a1 upper → v1 limit"),
        (1.0, 0.5, sat, "a3 lower → v3 limit"),
        (1.0, 0.5, sat, "v3 limit → a3 lower"),
        (1.0, 0.5, sat, "a3 lower → v3 limit"),
    ]
    assert net(separate, 1e-15) == separate[:2]
    joined = [(1.0, 0.5, sat, "a1 upper → v1 limit"), *run]
    assert net(joined, 1e-15) == [(1.0, 0.5, sat, "a1 upper → a4 upper")]
    through = [(1.0, 0.5, sat, "a1 upper → v1 limit"), (1.0, 0.5, sat, "v1 limit → a2 lower")]
    assert net(through, 1e-15) == through
    apart = [(1.0, 0.5, sat, "a1 upper → v1 limit"), (2.0, 0.6, sat, "v1 limit → a1 upper")]
    assert net(apart, 1e-15) == apart
    other = [(1.0, 0.5, sat, "a1 upper → v1 limit"), (1.0, 0.5, sat, "a2 upper → v2 limit")]
    assert net(other, 1e-15) == other
    switch = [(1.0, 0.5, "switch", "maximum → minimum progress acceleration (a1 upper → a1 lower)")]
    assert net(switch + switch, 1e-15) == switch + switch
    odd = [(1.0, 0.5, sat, "x → y → z upper"), (1.0, 0.5, sat, "z upper → x → y")]
    assert net(odd, 1e-15) == odd
