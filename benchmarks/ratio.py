"""toptrack's default solve against toppra at 100 grid points, interleaved (issue 6).

Run by hand (not in CI):  .venv/bin/python benchmarks/ratio.py [--repeat 60]

The issue's second bar is toptrack's default (rtol 1e-10, ``verify=False``) below toppra's
time at 100 points on the UR5 spline.  On a shared host whose speed drifts by tens of per
cent within minutes, two medians taken minutes apart (``benchmarks/speed.py``) compare
badly; here the two solvers alternate solve by solve on the same problems as
``benchmarks/speed.py``, so that both see the same machine, and the ratio of their 20th
percentiles and of their medians is printed (wall times in ms).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import speed  # noqa: E402
import toptrack  # noqa: E402


def _quantile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return 1e3 * ordered[min(int(q * len(ordered)), len(ordered) - 1)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=60)
    args = parser.parse_args()
    makers: list[Callable[[], speed.Bench]] = [
        lambda: speed.paper_bench("a"),
        lambda: speed.robot_spline_bench("ur5"),
        lambda: speed.robot_spline_bench("panda"),
        speed.ur5_line_bench,
    ]
    print(speed.machine())
    print("| problem | toptrack p20 | median | toppra N = 100 p20 | median | ratio p20 | median |")
    print("|---|---|---|---|---|---|---|")
    for make in makers:
        bench = make()
        for _ in range(3):  # warm-up (compiled kernels loaded, caches filled)
            toptrack.solve(bench.problem, verify=False)
            bench.toppra(100)
        ours: list[float] = []
        theirs: list[float] = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            toptrack.solve(bench.problem, verify=False)
            ours.append(time.perf_counter() - start)
            start = time.perf_counter()
            bench.toppra(100)
            theirs.append(time.perf_counter() - start)
        a20, a50 = _quantile(ours, 0.2), _quantile(ours, 0.5)
        b20, b50 = _quantile(theirs, 0.2), _quantile(theirs, 0.5)
        print(
            f"| {bench.name} | {a20:.1f} | {a50:.1f} | {b20:.1f} | {b50:.1f} | "
            f"{a20 / b20:.2f} | {a50 / b50:.2f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
