"""A family of random problems that must all solve and pass the independent checks (dense
resampling of every limit, simulation of the equations of motion): random 2–4-joint arms
(tests/models.py) on cubic and PCHIP splines through random waypoints, with and without one
joint held still, under torque, torque + velocity, and torque + velocity + acceleration
limits.  Sweeps of this family (seeds 0–5 and, in a review, 630 more problems) found the
envelope and singular-point bugs that tests/test_fine_grid_crosscheck.py now pins down; this
keeps a slice of the family in the suite.  (Paths on which a single joint moves — q′ = q″ = 0
at a PCHIP knot, the MVC at 1e6–1e8 — are a known gap and not part of it.)"""

from __future__ import annotations

import numpy as np
import pytest

import toptrack
from models import random_arm
from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
from toptrack.path.explicit import SplinePath

KINDS = {"torque": ForceLimit, "velocity": VelocityLimit, "acceleration": AccelerationLimit}
SETS = [("torque",), ("torque", "velocity"), ("torque", "velocity", "acceleration")]
CASES = [(n, seed) for n in (2, 3, 4) for seed in (0, 1, 2)]


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed"), CASES, ids=[f"n{n}-seed{s}" for n, s in CASES])
def test_random_problems_solve_and_verify(n: int, seed: int) -> None:
    system, lim = random_arm(n, seed)
    waypoints = np.random.default_rng(100 + seed).uniform(-1.0, 1.0, (5, n))
    failures = []
    for held in (False, True) if n > 2 else (False,):
        wp = waypoints.copy()
        if held:
            wp[:, n // 2] = 0.3
        for interpolation in ("cubic", "pchip"):
            for kinds in SETS:
                try:
                    problem = toptrack.Problem(
                        system,
                        SplinePath(wp, interpolation=interpolation),
                        [KINDS[k](lim[k]) for k in kinds],
                    )
                except toptrack.InputError:  # a PCHIP end slope of zero: rejected, rightly
                    continue
                sol = toptrack.solve(problem)
                case = f"held={held} {interpolation} {'+'.join(kinds)}"
                if sol.status != "optimal" or sol.checks is None or not sol.checks.passed:
                    failures.append(f"{case}: {sol.status} {sol.message}")
    assert not failures, failures
