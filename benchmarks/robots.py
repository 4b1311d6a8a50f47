"""Real robots: toptrack and toppra side by side (run by hand: ``python benchmarks/robots.py``).

The seeded random 5-waypoint splines of tests/test_robot_crosscheck.py (UR5 and Panda, URDF
torque and velocity limits, joint acceleration limits), and the UR5 examples (a Cartesian line
and arc — toppra gets a cubic spline through 400 joint-space samples of toptrack's path, the
usual way to hand it a Cartesian path).  Prints minimum times, toppra's distance from
toptrack's, and wall times (one run each, not a speed benchmark: that is issue 6).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))

import toptrack  # noqa: E402
from test_robot_crosscheck import ROBOTS, random_waypoints  # noqa: E402
from test_toppra_crosscheck import toppra_duration  # noqa: E402
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit  # noqa: E402
from toptrack.path.explicit import SplinePath  # noqa: E402
from toptrack.system.urdf import UrdfSystem  # noqa: E402


def timed(fn):  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start


def row(label: str, system, problem, waypoints, knots, lim) -> None:  # type: ignore[no-untyped-def]
    sol, t_ours = timed(lambda: toptrack.solve(problem))
    assert sol.status == "optimal", sol.message
    cells = [label, f"{sol.duration:.10f}", f"{t_ours:.1f} s"]
    for n in (1000, 5000):
        value, t_theirs = timed(lambda n=n: toppra_duration(system, lim, waypoints, n, knots))
        rel = (value - sol.duration) / sol.duration if value is not None else float("nan")
        cells += [f"{value:.10f}" if value else "None", f"{rel:+.1e}", f"{t_theirs:.2f} s"]
    print("| " + " | ".join(cells) + " |", flush=True)


def main() -> None:
    print(
        "| problem | toptrack t1 [s] | time | toppra N=1000 | rel. | time | toppra N=5000 |"
        " rel. | time |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for robot in ("ur5", "panda"):
        system = UrdfSystem.from_robot(robot)
        home, acc = ROBOTS[robot]
        lim = {
            "torque": system.effort_limits,
            "velocity": system.velocity_limits,
            "acceleration": acc,
        }
        for seed in (0, 1):
            wp = random_waypoints(system, home, seed)
            limits = [
                ForceLimit(lim["torque"]),
                VelocityLimit(lim["velocity"]),
                AccelerationLimit(acc),
            ]
            problem = toptrack.Problem(
                system, SplinePath(wp, coordinates=system.coordinates), limits
            )
            row(f"{robot} spline, seed {seed}", system, problem, wp, None, lim)
    for name in ("ur5_line", "ur5_arc"):
        problem = toptrack.load(os.path.join(HERE, "..", "examples", f"{name}.yaml"))
        system = problem.system
        s = np.linspace(problem.path.s_start, problem.path.s_end, 400)
        wp = problem.path.evaluate(s)[0]
        lim = {
            "torque": system.effort_limits,
            "velocity": system.velocity_limits,
            "acceleration": np.array([8, 8, 8, 12, 12, 12.0]),
        }
        row(name, system, problem, wp, s, lim)


if __name__ == "__main__":
    main()
