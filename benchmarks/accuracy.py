"""Accuracy of toptrack and toppra against independent references, in one run.

Run by hand:  .venv/bin/python benchmarks/accuracy.py   (needs the [bench] or [test] extra)

References (none computed by toptrack):
* closed forms (double integrator with a velocity cap: T = D/v + v/a);
* tests/reference/two_link_line.py for the seed paper's arm (explicit closed-form IK path,
  textbook dynamics, scipy DOP853 phase-plane integration);
* tests/reference/fine_grid.py: the exact optimum of the first-order discretization on 2¹¹…2¹⁷
  intervals, Richardson-extrapolated (its error estimate is printed).

toppra gets the same path (the spline itself, or a cubic spline through 4001 exact points of
an implicit or piecewise path) and the same limits (JointTorque with toptrack's inverse
dynamics, JointVelocity, JointAcceleration), its default seidel solver.
"""

from __future__ import annotations

import math
import os
import platform
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))

import toptrack  # noqa: E402
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit  # noqa: E402
from toptrack.path.explicit import SplinePath  # noqa: E402
from toptrack.path.implicit import ImplicitPath, SymbolicEquations  # noqa: E402
from toptrack.system.tensor import TensorSystem  # noqa: E402


def toppra_time(
    problem: toptrack.Problem,
    n_grid: int,
    *,
    torque: Any = None,
    velocity: Any = None,
    acceleration: Any = None,
) -> float:
    import toppra
    import toppra.algorithm as algo
    from toppra import constraint

    toppra.setup_logging("CRITICAL")
    path = problem.path
    if isinstance(path, SplinePath):
        spline = toppra.SplineInterpolator(path.knots, path.waypoints)
        grid = np.linspace(path.s_start, path.s_end, n_grid + 1)
    else:
        ss = np.linspace(path.s_start, path.s_end, 4001)
        spline = toppra.SplineInterpolator(ss - ss[0], path.evaluate(ss)[0])
        grid = np.linspace(0.0, ss[-1] - ss[0], n_grid + 1)
    cons: list[Any] = []
    if velocity is not None:
        cons.append(constraint.JointVelocityConstraint(np.column_stack([-velocity, velocity])))
    if acceleration is not None:
        cons.append(
            constraint.JointAccelerationConstraint(np.column_stack([-acceleration, acceleration]))
        )
    if torque is not None:
        cons.append(
            constraint.JointTorqueConstraint(
                problem.system.inverse_dynamics,
                np.column_stack([-torque, torque]),
                np.zeros(problem.system.n),
                discretization_scheme=constraint.DiscretizationType.Interpolation,
            )
        )
    instance = algo.TOPPRA(cons, spline, gridpoints=grid, solver_wrapper="seidel")
    traj = instance.compute_trajectory(0, 0)
    return math.nan if traj is None else float(traj.duration)


def cases() -> list[tuple[str, str, toptrack.Problem, float, float, dict[str, Any]]]:
    from reference.fine_grid import extrapolated_time
    from reference.two_link_line import phase_plane_min_time
    from toptrack.paper import paper_problem

    out = []
    # 1. double integrator, velocity cap: T = D/v + v/a with a = C/m
    system = TensorSystem(["x"], [["2"]])
    path = ImplicitPath(SymbolicEquations(["x"], [], None), [0.0], [2.0])
    problem = toptrack.Problem(system, path, [ForceLimit([3.0]), VelocityLimit([0.5])])
    out.append(
        (
            "double integrator + velocity cap",
            "closed form",
            problem,
            2.0 / 0.5 + 0.5 / 1.5,
            0.0,
            {"torque": np.array([3.0]), "velocity": np.array([0.5])},
        )
    )
    # 2-3. the seed paper's arm
    for case, lim in (("a", (3.0, 2.0)), ("b", (3.0, 0.65))):
        out.append(
            (
                f"seed paper, case ({case})",
                "two_link_line (DOP853)",
                paper_problem(case),
                phase_plane_min_time(*lim)[0],
                1e-10,
                {"torque": np.array(lim)},
            )
        )
    # 4. circle under box acceleration limits (touches the MVC at a zero-inertia point)
    point = TensorSystem(["x", "y"], [["1", "0"], ["0", "1"]])
    eq = SymbolicEquations(["x", "y"], ["x**2 + y**2 - 1"], "atan2(y, x)")
    circle = ImplicitPath(eq, [math.cos(0.1), math.sin(0.1)], [math.cos(3.0), math.sin(3.0)])

    def circle_rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a = np.column_stack([-np.sin(s), np.cos(s)])
        return a, np.column_stack([-np.cos(s), -np.sin(s)]), np.zeros_like(a)

    value, err = extrapolated_time(circle_rows, [-1, -1], [1, 1], 0.1, 3.0)
    out.append(
        (
            "circle, box acceleration limits",
            "fine grid",
            toptrack.Problem(point, circle, [AccelerationLimit([1.0, 1.0])]),
            value,
            err,
            {"acceleration": np.array([1.0, 1.0])},
        )
    )
    # 5. spline, velocity + acceleration limits
    wp = np.array([[0.0, 0.0], [0.6, -0.4], [1.1, 0.5], [1.3, 1.6], [2.0, 1.8]])
    vmax, amax = np.array([0.8, 0.6]), np.array([1.5, 1.0])
    spline = SplinePath(wp, coordinates=["x", "y"])

    def spline_rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, dq, ddq = spline.evaluate(s)
        return dq, ddq, np.zeros_like(dq)

    def spline_cap(s: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.min(vmax / np.abs(spline.evaluate(s)[1]), axis=1)

    value, err = extrapolated_time(spline_rows, -amax, amax, 0.0, 1.0, cap=spline_cap)
    out.append(
        (
            "spline, velocity + acceleration",
            "fine grid",
            toptrack.Problem(point, spline, [VelocityLimit(vmax), AccelerationLimit(amax)]),
            value,
            err,
            {"velocity": vmax, "acceleration": amax},
        )
    )
    # 6. random 3-DOF dynamics on a spline, torque + velocity + acceleration
    from models import random_arm, random_waypoints

    system3, lim = random_arm(3, 1)
    path3 = SplinePath(random_waypoints(3, 1))

    def arm_rows(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, dq, ddq = path3.evaluate(s)
        m = system3._m(q)  # type: ignore[misc]
        a = np.einsum("nij,nj->ni", m, dq)
        b = np.einsum("nij,nj->ni", m, ddq) + system3._h(q, dq)  # type: ignore[misc]
        zero = np.zeros_like(dq)
        return np.hstack([a, dq]), np.hstack([b, ddq]), np.hstack([system3._g(q), zero])  # type: ignore[misc]

    def arm_cap(s: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.min(lim["velocity"] / np.abs(path3.evaluate(s)[1]), axis=1)

    lo = -np.concatenate([lim["torque"], lim["acceleration"]])
    value, err = extrapolated_time(arm_rows, lo, -lo, 0.0, 1.0, cap=arm_cap)
    out.append(
        (
            "random 3-DOF arm, spline, all limits",
            "fine grid",
            toptrack.Problem(
                system3,
                path3,
                [
                    ForceLimit(lim["torque"]),
                    VelocityLimit(lim["velocity"]),
                    AccelerationLimit(lim["acceleration"]),
                ],
            ),
            value,
            err,
            {
                "torque": lim["torque"],
                "velocity": lim["velocity"],
                "acceleration": lim["acceleration"],
            },
        )
    )
    return out


def main() -> None:
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    header = (
        f"{'problem':<38}{'reference':>16}{'± ref':>9}{'toptrack err':>14}"
        f"{'toppra 1000':>13}{'toppra 5000':>13}"
    )
    print(header)
    rows: list[str] = []
    timer: Callable[[], float] = time.perf_counter
    for name, _source, problem, ref, ref_err, lim in cases():
        t0 = timer()
        sol = toptrack.solve(problem, verify=False)
        assert sol.duration is not None, sol.message
        elapsed = timer() - t0
        e_tt = abs(sol.duration - ref) / ref
        e1 = abs(toppra_time(problem, 1000, **lim) - ref) / ref
        e5 = abs(toppra_time(problem, 5000, **lim) - ref) / ref
        line = f"{name:<38}{ref:>16.10f}{ref_err / ref:>9.0e}{e_tt:>14.1e}{e1:>13.1e}{e5:>13.1e}"
        rows.append(line)
        print(line, f"  (toptrack {elapsed:.2f} s)", flush=True)


if __name__ == "__main__":
    main()
