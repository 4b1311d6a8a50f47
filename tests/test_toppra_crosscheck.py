"""Cross-check against toppra (TOPP-RA, a test dependency only) on seeded random problems.

Random 5-waypoint cubic splines (not-a-knot, knots uniform on [0, 1] — the same spline toppra's
SplineInterpolator builds), 2–12 joints, a random configuration-dependent mass matrix with
gravity (tests/models.py), torque + velocity + acceleration limits.  toppra solves the
first-order discretization on N grid points; its error shrinks like 1/N, so
``toppra(2500) − toppra(5000)`` estimates the error of ``toppra(5000)``.  Required: toptrack
succeeds wherever toppra does, its time is ≤ toppra's at 5,000 points and within that error
estimate of it, and it violates no limit on a dense resampling.
"""

from __future__ import annotations

import numpy as np
import pytest

import toptrack
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.path.explicit import SplinePath

CASES = [(2, 0), (2, 1), (3, 1), (4, 2), (6, 0), (6, 2), (8, 1), (12, 0)]


class _PchipPath:  # toppra's path protocol on scipy's PchipInterpolator
    def __init__(self, knots, waypoints):  # type: ignore[no-untyped-def]
        from scipy.interpolate import PchipInterpolator

        self._f = PchipInterpolator(knots, waypoints)
        self.dof = waypoints.shape[1]
        self.path_interval = np.array([knots[0], knots[-1]])
        self.duration = float(knots[-1] - knots[0])

    def __call__(self, s, order=0):  # type: ignore[no-untyped-def]
        return self._f.derivative(order)(s) if order else self._f(s)

    def eval(self, s):  # type: ignore[no-untyped-def]
        return self(s, 0)

    def evald(self, s):  # type: ignore[no-untyped-def]
        return self(s, 1)

    def evaldd(self, s):  # type: ignore[no-untyped-def]
        return self(s, 2)


def toppra_duration(system, lim, waypoints, n_grid, knots=None, interpolation="cubic"):  # type: ignore[no-untyped-def]
    import toppra
    import toppra.algorithm as algo
    from toppra import constraint

    toppra.setup_logging("CRITICAL")
    n = waypoints.shape[1]
    knots = np.linspace(0, 1, len(waypoints)) if knots is None else np.asarray(knots)
    if interpolation == "pchip":
        spline = _PchipPath(knots, waypoints)
    else:
        spline = toppra.SplineInterpolator(knots, waypoints)
    cons = [
        constraint.JointVelocityConstraint(np.column_stack([-lim["velocity"], lim["velocity"]])),
        constraint.JointTorqueConstraint(
            system.inverse_dynamics,
            np.column_stack([-lim["torque"], lim["torque"]]),
            np.zeros(n),
            discretization_scheme=constraint.DiscretizationType.Interpolation,
        ),
    ]
    if lim.get("acceleration") is not None:
        cons.append(
            constraint.JointAccelerationConstraint(
                np.column_stack([-lim["acceleration"], lim["acceleration"]])
            )
        )
    instance = algo.TOPPRA(
        cons,
        spline,
        gridpoints=np.linspace(knots[0], knots[-1], n_grid + 1),
        solver_wrapper="seidel",
    )
    traj = instance.compute_trajectory(0, 0)
    return None if traj is None else float(traj.duration)


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed"), CASES, ids=[f"{n}dof-seed{s}" for n, s in CASES])
def test_toptrack_is_at_least_as_fast_as_toppra_and_within_its_error(n: int, seed: int) -> None:
    pytest.importorskip("toppra")
    from models import random_arm, random_waypoints

    system, lim = random_arm(n, seed)
    waypoints = random_waypoints(n, seed)
    t5000 = toppra_duration(system, lim, waypoints, 5000)
    t2500 = toppra_duration(system, lim, waypoints, 2500)
    problem = toptrack.Problem(
        system,
        SplinePath(waypoints),
        [
            ForceLimit(lim["torque"]),
            VelocityLimit(lim["velocity"]),
            AccelerationLimit(lim["acceleration"]),
        ],
    )
    sol = toptrack.solve(problem)
    if t5000 is None:
        pytest.skip("toppra finds no solution")  # toptrack is not required to fail then
    assert sol.status == "optimal", sol.message
    assert sol.duration <= t5000
    assert t5000 - sol.duration <= 2 * abs(t2500 - t5000) + 1e-9 * t5000
    for kind, value in sol.checks.relative_violations.items():
        assert value <= 1e-9, (kind, value)
    assert sol.checks.passed
