"""Real robots against toppra (issue 4): seeded random 5-waypoint cubic splines for the UR5 and
the Panda (Pinocchio models from example-robot-data), torque + velocity limits from the URDF
and joint acceleration limits (Panda: Franka's datasheet; UR5: 8 rad/s² on the three big
joints, 12 on the wrist — UR publishes none).

As in tests/test_toppra_crosscheck.py, ``toppra(2500) − toppra(5000)`` estimates toppra's
first-order discretization error; required: toptrack succeeds, its time is ≤ toppra's at 5,000
points and within that error of it, no limit is violated on a dense resampling, and the ABA
forward simulation with the computed torques tracks the path.
"""

from __future__ import annotations

import numpy as np
import pytest

import toptrack
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.path.explicit import SplinePath

pytest.importorskip("pinocchio")
pytest.importorskip("toppra")

from models import ROBOTS
from models import robot_waypoints as random_waypoints
from test_toppra_crosscheck import toppra_duration
from toptrack.system.urdf import UrdfSystem

CASES = [("ur5", 0), ("ur5", 1), ("panda", 0), ("panda", 1)]


@pytest.mark.slow
@pytest.mark.parametrize(("robot", "seed"), CASES, ids=[f"{r}-seed{s}" for r, s in CASES])
def test_robot_splines_against_toppra(robot: str, seed: int) -> None:
    system = UrdfSystem.from_robot(robot)
    home, acc = ROBOTS[robot]
    waypoints = random_waypoints(system, home, seed)
    lim = {"torque": system.effort_limits, "velocity": system.velocity_limits, "acceleration": acc}
    t5000 = toppra_duration(system, lim, waypoints, 5000)
    t2500 = toppra_duration(system, lim, waypoints, 2500)
    assert t5000 is not None and t2500 is not None
    problem = toptrack.Problem(
        system,
        SplinePath(waypoints, coordinates=system.coordinates),
        [ForceLimit(lim["torque"]), VelocityLimit(lim["velocity"]), AccelerationLimit(acc)],
    )
    sol = toptrack.solve(problem)
    assert sol.status == "optimal", sol.message
    assert sol.duration <= t5000
    assert t5000 - sol.duration <= 2 * abs(t2500 - t5000) + 1e-9 * t5000
    for kind, value in sol.checks.relative_violations.items():
        assert value <= 1e-9, (kind, value)
    assert sol.checks.simulation.max_deviation <= 1e-6
    assert sol.checks.passed


PCHIP_CASES = [("ur5", 102), ("ur5", 103), ("panda", 101)]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("robot", "seed"), PCHIP_CASES, ids=[f"{r}-seed{s}" for r, s in PCHIP_CASES]
)
def test_robot_pchip_paths_against_toppra(robot: str, seed: int) -> None:
    """PCHIP through random waypoints: several joints turn at each interior knot (q′_j = 0
    while q″_j jumps), a zero-inertia point of their acceleration rows on a curvature jump,
    with the other joints still moving (2–6 of them per knot here).  Most such paths failed
    (gaps, or a bridge that broke another joint's acceleration limit by 13–28 %).  toppra gets
    the same PchipInterpolator through its path protocol.  (Paths with a cusp, every joint
    turning at once, are not compared with toppra: its first-order grid cannot let ṡ jump
    there and converges far more slowly than its 2,500/5,000-point difference suggests.)"""
    system = UrdfSystem.from_robot(robot)
    home, acc = ROBOTS[robot]
    waypoints = random_waypoints(system, home, seed)
    lim = {"torque": system.effort_limits, "velocity": system.velocity_limits, "acceleration": acc}
    t5000 = toppra_duration(system, lim, waypoints, 5000, interpolation="pchip")
    t2500 = toppra_duration(system, lim, waypoints, 2500, interpolation="pchip")
    assert t5000 is not None and t2500 is not None
    problem = toptrack.Problem(
        system,
        SplinePath(waypoints, interpolation="pchip", coordinates=system.coordinates),
        [ForceLimit(lim["torque"]), VelocityLimit(lim["velocity"]), AccelerationLimit(acc)],
    )
    sol = toptrack.solve(problem)
    assert sol.status == "optimal", sol.message
    assert sol.checks.passed
    assert sol.duration <= t5000
    assert t5000 - sol.duration <= 2 * abs(t2500 - t5000) + 1e-9 * t5000


@pytest.mark.slow
def test_a_crossing_just_before_a_curve_starts_is_not_a_nan_time_law() -> None:
    """Review finding: a planar 2-DOF arm, torque + velocity limits from its URDF.  Two curves
    crossed 40 ulps before one of them starts; the time law became NaN and was reported
    optimal.  Now: optimal, verified, and within toppra's discretization error."""
    system = UrdfSystem.from_robot("asr_twodof")
    wp = np.array([[0.5661, 0.2157], [0.4709, 0.3548], [0.1766, 0.5536], [0.5216, 0.2185]])
    lim = {"torque": system.effort_limits, "velocity": system.velocity_limits}
    problem = toptrack.Problem(
        system,
        SplinePath(wp, coordinates=system.coordinates),
        [ForceLimit(lim["torque"]), VelocityLimit(lim["velocity"])],
    )
    sol = toptrack.solve(problem)
    assert sol.status == "optimal", sol.message
    assert np.isfinite(sol.duration) and sol.checks.passed
    t5000 = toppra_duration(system, lim, wp, 5000)
    t2500 = toppra_duration(system, lim, wp, 2500)
    assert sol.duration <= t5000
    assert t5000 - sol.duration <= 2 * abs(t2500 - t5000) + 1e-9 * t5000
