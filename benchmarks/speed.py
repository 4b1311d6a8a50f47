"""Speed and accuracy: toptrack and toppra side by side, in one process (issue 6).

Run by hand (not in CI):  .venv/bin/python benchmarks/speed.py [--repeat 5] [--quick]

Problems: the seed paper's cases a and b; seeded random 5-waypoint cubic splines for the UR5
and the Panda (URDF torque and velocity limits, joint acceleration limits; the paths of
tests/test_robot_crosscheck.py, seed 0); the UR5 tool on a 0.3 m Cartesian line
(examples/ur5_line.yaml).

Ladders: toppra at 50 … 5,000 grid points (its default seidel solver, interpolation
discretization, the same limits; a Cartesian or implicit path is handed to it as a cubic
spline through 4,001 exact joint-space samples of the path, the usual way); toptrack at
rtol 1e-4 … 1e-12 (``solve(..., verify=False)``: the computation of the minimum-time motion
only, as toppra's ``compute_trajectory``; the default call with its verification is timed
separately, the median of 3–5 runs; so is building the ``Problem`` — its validation along the
path, which toppra has no counterpart of; the path and the limits are built once for both).

Each entry is the median wall time of ``--repeat`` runs after one warm-up run, the peak of
memory allocated during one run (tracemalloc: Python and numpy allocations), and the relative
error of the minimum time against a reference computed independently of the solver:

* paper cases: the continuous phase-plane integration of tests/reference/two_link_line.py
  (its own closed-form dynamics, its own integrator);
* robots: the Richardson-extrapolated fine-grid optimum of tests/reference/fine_grid.py, with
  rows built here straight from Pinocchio's RNEA (not from toptrack's projection).  Its error
  bar (printed) is ~1e-8; toptrack's errors below it are measured instead against toptrack at
  rtol 1e-13 with scipy's DOP853 and direct (non-Chebyshev) evaluation of the dynamics, which
  is shown to agree with the fine grid within that bar.

Writes benchmarks/results/speed.md (table) and benchmarks/results/speed.png (accuracy versus
time) and prints the table.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import sys
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))

import toptrack  # noqa: E402
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit  # noqa: E402
from toptrack.path.explicit import SplinePath  # noqa: E402

TOPPRA_N = (50, 100, 200, 500, 1000, 2000, 5000)
TOPTRACK_RTOL = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12)
ACC = {"ur5": np.array([8, 8, 8, 12, 12, 12.0])}


@dataclass
class Bench:
    name: str
    problem: toptrack.Problem
    toppra: Callable[[int], float]
    reference: Callable[[], tuple[float, float, str]]
    rows: list[tuple[str, str, float, float, float, float]] = field(default_factory=list)


def timed(fn: Callable[[], float], repeat: int) -> tuple[float, float, float]:
    """(value, median wall time [s], peak traced memory [MB]) after one warm-up call."""
    fn()
    times, value = [], float("nan")
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return value, statistics.median(times), peak


# -- toppra ----------------------------------------------------------------------------------
def toppra_factory(system, spline, s_end, torque, velocity, acceleration):  # type: ignore[no-untyped-def]
    import toppra
    import toppra.algorithm as algo
    from toppra import constraint

    toppra.setup_logging("CRITICAL")
    n = system.n
    cons = [
        constraint.JointTorqueConstraint(
            system.inverse_dynamics,
            np.column_stack([-torque, torque]),
            np.zeros(n),
            discretization_scheme=constraint.DiscretizationType.Interpolation,
        )
    ]
    if velocity is not None:
        cons.append(constraint.JointVelocityConstraint(np.column_stack([-velocity, velocity])))
    if acceleration is not None:
        cons.append(
            constraint.JointAccelerationConstraint(np.column_stack([-acceleration, acceleration]))
        )

    def run(n_grid: int) -> float:
        grid = np.linspace(0.0, s_end, n_grid + 1)
        instance = algo.TOPPRA(cons, spline, gridpoints=grid, solver_wrapper="seidel")
        traj = instance.compute_trajectory(0, 0)
        return float("nan") if traj is None else float(traj.duration)

    return run


def sampled_spline(problem: toptrack.Problem, samples: int = 4001):  # type: ignore[no-untyped-def]
    import toppra

    path = problem.path
    ss = np.linspace(path.s_start, path.s_end, samples)
    return toppra.SplineInterpolator(ss - ss[0], path.evaluate(ss)[0]), ss[-1] - ss[0]


# -- references ------------------------------------------------------------------------------
def fine_grid_reference(problem: toptrack.Problem, torque, velocity, acceleration):  # type: ignore[no-untyped-def]
    """Richardson-extrapolated fine-grid optimum, rows from Pinocchio's RNEA directly."""
    import pinocchio as pin

    from reference.fine_grid import extrapolated_time

    system = problem.system
    model = system.model
    data = model.createData()
    path = problem.path
    n = system.n

    def rnea(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        return np.asarray(pin.rnea(model, data, q, v, a)).copy()

    def rows(s: np.ndarray):  # type: ignore[no-untyped-def]
        q, d1, d2 = path.evaluate(s)
        a = np.empty((len(s), 2 * n))
        b = np.empty((len(s), 2 * n))
        c = np.zeros((len(s), 2 * n))
        zero = np.zeros(n)
        for i in range(len(s)):
            g = rnea(q[i], zero, zero)
            a[i, :n] = rnea(q[i], zero, d1[i]) - g
            b[i, :n] = rnea(q[i], d1[i], d2[i]) - g
            c[i, :n] = g
        a[:, n:] = d1
        b[:, n:] = d2
        return a, b, c

    bound = np.concatenate([torque, acceleration])

    def cap(s: np.ndarray) -> np.ndarray:
        d1 = np.abs(path.evaluate(s)[1])
        with np.errstate(divide="ignore"):
            return np.min(np.where(d1 > 0, velocity / d1, np.inf), axis=1)

    return extrapolated_time(
        rows, -bound, bound, path.s_start, path.s_end, cap=cap, ns=[2**k for k in range(11, 17)]
    )


def robot_reference(problem, torque, velocity, acceleration):  # type: ignore[no-untyped-def]
    def run() -> tuple[float, float, str]:
        fine, err = fine_grid_reference(problem, torque, velocity, acceleration)
        sol = toptrack.solve(problem, rtol=1e-13, method="dop853", approximate=False, verify=False)
        assert sol.duration is not None
        agree = abs(sol.duration - fine) / fine
        how = (
            f"fine grid {fine:.10f} ± {err / fine:.0e} (rel.); toptrack DOP853, direct dynamics, "
            f"rtol 1e-13: {sol.duration:.12f} (differs by {agree:.1e})"
        )
        if agree > 3 * err / fine + 1e-9:
            raise SystemExit(f"references disagree: {how}")
        return sol.duration, err / fine, how

    return run


# -- problems --------------------------------------------------------------------------------
def paper_bench(case: str) -> Bench:
    from reference.two_link_line import extrapolated_min_time, phase_plane_min_time
    from toptrack.paper import paper_problem

    problem = paper_problem(case)
    c1, c2 = (3.0, 2.0) if case == "a" else (3.0, 0.65)
    spline, s_end = sampled_spline(problem)
    run = toppra_factory(problem.system, spline, s_end, np.array([c1, c2]), None, None)

    def reference() -> tuple[float, float, str]:
        try:
            value = phase_plane_min_time(c1, c2)[0]
            return value, 1e-11, f"tests/reference/two_link_line.py phase plane: {value:.12f}"
        except RuntimeError:  # more than one switch: the Richardson-extrapolated fine grid
            value, err = extrapolated_min_time(c1, c2)
            return (
                value,
                err / value,
                (f"tests/reference/two_link_line.py fine grid: {value:.12f} ± {err / value:.0e}"),
            )

    return Bench(f"paper case {case}", problem, run, reference)


def robot_spline_bench(robot: str, seed: int = 0) -> Bench:
    from test_robot_crosscheck import ROBOTS, random_waypoints
    from toptrack.system.urdf import UrdfSystem

    system = UrdfSystem.from_robot(robot)
    home, acc = ROBOTS[robot]
    wp = random_waypoints(system, home, seed)
    torque, velocity = system.effort_limits, system.velocity_limits
    problem = toptrack.Problem(
        system,
        SplinePath(wp, coordinates=system.coordinates),
        [ForceLimit(torque), VelocityLimit(velocity), AccelerationLimit(acc)],
    )
    import toppra

    knots = np.linspace(0, 1, len(wp))
    run = toppra_factory(system, toppra.SplineInterpolator(knots, wp), 1.0, torque, velocity, acc)
    return Bench(f"{robot} spline", problem, run, robot_reference(problem, torque, velocity, acc))


def ur5_line_bench() -> Bench:
    problem = toptrack.load(os.path.join(HERE, "..", "examples", "ur5_line.yaml"))
    system = problem.system
    torque, velocity, acc = system.effort_limits, system.velocity_limits, ACC["ur5"]
    spline, s_end = sampled_spline(problem)
    run = toppra_factory(system, spline, s_end, torque, velocity, acc)
    return Bench("ur5 line", problem, run, robot_reference(problem, torque, velocity, acc))


# -- run -------------------------------------------------------------------------------------
def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    from importlib.metadata import version

    import scipy

    return (
        f"{cpu}, {os.cpu_count()} cores; Python {platform.python_version()}, numpy "
        f"{np.__version__}, scipy {scipy.__version__}, toppra {version('toppra')}, "
        f"numba {version('numba')}, toptrack {toptrack.__version__}"
    )


def bench_one(b: Bench, repeat: int) -> None:
    ref, ref_err, how = b.reference()
    print(f"## {b.name}: reference {ref:.12f} ({how})", flush=True)
    for r in TOPTRACK_RTOL:

        def ours(r: float = r) -> float:
            d = toptrack.solve(b.problem, rtol=r, verify=False).duration
            return float("nan") if d is None else d

        value, wall, mem = timed(ours, repeat)
        b.rows.append(("toptrack", f"rtol {r:.0e}", value, abs(value - ref) / ref, wall, mem))
        print(f"   toptrack rtol {r:.0e}: {value:.12f} {b.rows[-1][3]:.1e} {wall * 1e3:.2f} ms")
    for n in TOPPRA_N:
        value, wall, mem = timed(lambda n=n: b.toppra(n), repeat)
        b.rows.append(("toppra", f"N = {n}", value, abs(value - ref) / ref, wall, mem))
        print(f"   toppra N={n}: {value:.12f} {b.rows[-1][3]:.1e} {wall * 1e3:.2f} ms")

    # the default call (with its verification): the median of a few runs after a warm-up
    # building the Problem (its validation along the path: the mass matrix at 257 points, the
    # position limits at 1,025 — for an implicit or Cartesian path a Newton projection each),
    # timed on its own: toppra's runs get the path as a spline built outside them
    def build() -> float:
        dataclasses.replace(b.problem)  # (a new Problem: __post_init__ validates again)
        return float("nan")

    _, wall, mem = timed(build, repeat)
    b.rows.append(("toptrack", "Problem() (validation)", float("nan"), float("nan"), wall, mem))
    print(f"   toptrack Problem(): {wall * 1e3:.2f} ms")
    sol = toptrack.solve(b.problem)
    walls = []
    for _ in range(max(3, min(repeat, 5))):
        t0 = time.perf_counter()
        toptrack.solve(b.problem)
        walls.append(time.perf_counter() - t0)
    b.rows.append(
        (
            "toptrack",
            "default + verify",
            sol.duration or float("nan"),
            abs((sol.duration or 0) - ref) / ref,
            statistics.median(walls),
            float("nan"),
        )
    )
    b.__dict__["ref"] = (ref, ref_err, how)


def speedups(b: Bench) -> list[str]:
    """For each toppra entry: toptrack's fastest setting at least as accurate, and the ratio."""
    out = []
    ours = [r for r in b.rows if r[0] == "toptrack" and r[1].startswith("rtol")]
    for _, label, _, err, wall, _ in (r for r in b.rows if r[0] == "toppra"):
        good = [r for r in ours if r[3] <= err]
        if not good:
            out.append(f"{label}: no toptrack setting as accurate")
            continue
        best = min(good, key=lambda r: r[4])
        out.append(f"{label} ({err:.1e}, {wall * 1e3:.1f} ms): {best[1]} {wall / best[4]:.1f}×")
    return out


def write(benches: list[Bench], out_dir: str) -> str:
    lines = [f"Machine: {machine()}.", ""]
    lines.append("| problem | solver | setting | t1 [s] | rel. error | median wall | peak mem |")
    lines.append("|---|---|---|---|---|---|---|")
    for b in benches:
        for solver, setting, value, err, wall, mem in b.rows:
            mem_s = f"{mem:.1f} MB" if np.isfinite(mem) else "–"
            value_s = f"{value:.10f}" if np.isfinite(value) else "–"
            err_s = f"{err:.1e}" if np.isfinite(err) else "–"
            lines.append(
                f"| {b.name} | {solver} | {setting} | {value_s} | {err_s} | "
                f"{wall * 1e3:.1f} ms | {mem_s} |"
            )
    lines.append("")
    for b in benches:
        how = b.__dict__["ref"][2]
        lines.append(f"- **{b.name}** reference: {how}.")
        lines.append("  Speed-up at toppra's accuracy: " + "; ".join(speedups(b)) + ".")
    text = "\n".join(lines) + "\n"
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "speed.md"), "w") as fh:
        fh.write(text)
    plot(benches, os.path.join(out_dir, "speed.png"))
    return text


def plot(benches: list[Bench], filename: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = 3
    rows = (len(benches) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, b in zip(axes.flat, benches, strict=False):
        for solver, style in (("toptrack", "o-"), ("toppra", "s--")):
            pts = [r for r in b.rows if r[0] == solver and r[1].startswith(("rtol", "N ="))]
            floor = 1e-16
            ax.loglog(
                [r[4] * 1e3 for r in pts],
                [max(r[3], floor) for r in pts],
                style,
                label=solver,
            )
        ax.set_title(b.name)
        ax.set_xlabel("median wall time [ms]")
        ax.set_ylabel("relative error of t1")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    for ax in list(axes.flat)[len(benches) :]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(filename, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="paper cases only")
    parser.add_argument("--out", default=os.path.join(HERE, "results"))
    args = parser.parse_args()
    print(machine(), flush=True)
    builders: list[Callable[[], Bench]] = [lambda: paper_bench("a"), lambda: paper_bench("b")]
    if not args.quick:
        builders += [
            lambda: robot_spline_bench("ur5"),
            lambda: robot_spline_bench("panda"),
            ur5_line_bench,
        ]
    benches = []
    for build in builders:
        b = build()
        bench_one(b, args.repeat)
        benches.append(b)
    print(write(benches, args.out))


if __name__ == "__main__":
    main()
