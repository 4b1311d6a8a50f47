"""Accuracy and wall time on the seed paper's example: toptrack and toppra in one run.

Run by hand:  .venv/bin/python benchmarks/paper_example.py

Reference minimum times: toptrack at rtol 1e-13, confirmed independently by the continuous
phase-plane integration and the Richardson-extrapolated fine-grid discretization of
tests/reference/two_link_line.py (they agree to ~1e-10).  toppra is given the same path as a
cubic spline through 4001 exact points of it (the spline's own error is < 1e-13 rad) and the
same torque limits through its inverse-dynamics constraint; its default (seidel) solver and
its interpolation discretization are used.
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

import toptrack
from toptrack.paper import paper_problem


def timed(fn: Callable[[], float], repeat: int) -> tuple[float, float]:
    times, value = [], float("nan")
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return value, statistics.median(times)


def toppra_runner(problem: toptrack.Problem, limits: tuple[float, float], n: int):  # type: ignore[no-untyped-def]
    import toppra
    import toppra.algorithm as algo
    from toppra import constraint

    toppra.setup_logging("CRITICAL")
    path = problem.path
    ss = np.linspace(path.s_start, path.s_end, 4001)
    spline = toppra.SplineInterpolator(ss - ss[0], path.evaluate(ss)[0])
    system = problem.system
    tau = np.array([[-limits[0], limits[0]], [-limits[1], limits[1]]])
    torque = constraint.JointTorqueConstraint(
        system.inverse_dynamics,
        tau,
        np.zeros(2),
        discretization_scheme=constraint.DiscretizationType.Interpolation,
    )

    def run() -> float:
        grid = np.linspace(0.0, ss[-1] - ss[0], n + 1)
        instance = algo.TOPPRA([torque], spline, gridpoints=grid, solver_wrapper="seidel")
        traj = instance.compute_trajectory(0, 0)
        return float("nan") if traj is None else float(traj.duration)

    return run


def _duration(problem: toptrack.Problem, rtol: float) -> float:
    value = toptrack.solve(problem, rtol=rtol, verify=False).duration
    assert value is not None
    return value


def main() -> None:
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, numpy {np.__version__}"
    )
    rows = []
    for case, limits in (("a", (3.0, 2.0)), ("b", (3.0, 0.65))):
        problem = paper_problem(case)
        ref = toptrack.solve(problem, rtol=1e-13, verify=False).duration
        assert ref is not None
        for rtol in (1e-6, 1e-8, 1e-10, 1e-12):
            value, wall = timed(lambda r=rtol, p=problem: _duration(p, r), 5)
            rows.append((case, f"toptrack rtol={rtol:.0e}", value, abs(value - ref) / ref, wall))
        for n in (100, 1000, 5000):
            run = toppra_runner(problem, limits, n)
            value, wall = timed(run, 3)
            rows.append((case, f"toppra N={n}", value, abs(value - ref) / ref, wall))
    print(f"{'case':<5}{'solver':<24}{'t1 [s]':>16}{'rel. error':>12}{'median wall':>14}")
    for case, name, value, err, wall in rows:
        print(f"{case:<5}{name:<24}{value:>16.10f}{err:>12.1e}{wall * 1e3:>11.1f} ms")


if __name__ == "__main__":
    main()
