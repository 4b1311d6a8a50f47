"""``toptrack.solve``: minimum-time motion of a problem (the optimization front door)."""

from __future__ import annotations

import math
import time
from typing import Any

from .errors import InputError
from .integrate.rk import METHODS
from .limits.approximation import ChebyshevLimits
from .limits.base import ProjectedLimits
from .problem import Problem
from .solution import Solution
from .solver.jit import (
    AUTO_STEP_BUDGET,
    JIT_MODES,
    BudgetExceeded,
    could_compile,
    implementation,
)
from .solver.phase_plane import concatenate, solve_phase_plane

__all__ = ["solve"]


def solve(
    problem: Problem,
    *,
    rtol: float = 1e-10,
    method: str = "verner98",
    verify: bool = True,
    simulate: bool = True,
    points_per_step: int = 100,
    approximate: bool = True,
    jit: str = "on",
) -> Solution:
    """Solve ``problem`` by the seed paper's phase-plane algorithm.

    Parameters
    ----------
    rtol:
        Relative local tolerance of the Runge–Kutta integration (absolute tolerances are
        scaled from the path length and a characteristic path velocity).
    method:
        ``"verner98"`` (default, Verner's 9(8) pair) or ``"dop853"`` (scipy, a cross-check).
    verify:
        Check every limit on a dense resampling (``points_per_step`` points per integration
        step) of the result.
    simulate:
        With ``verify``, also integrate the equations of motion with the computed forces.
    approximate:
        Let the solver evaluate the rows' coefficients from Chebyshev interpolants on each
        smooth stretch of the path, converged to round-off (:mod:`toptrack.limits.approximation`;
        the verification never uses them); ``False`` evaluates the dynamics directly.  A
        result that fails with them (status ``"failed"``, its verification included) is
        solved again evaluating the dynamics directly; ``solution.options["retry"]`` then says
        so and why (``solve_time`` counts both).
    jit:
        ``"on"`` (default): the compiled inner loop (numba; ~0.5 s to load once per process,
        then 3–20× faster); ``"off"``: the numpy path; ``"auto"``: the numpy path unless the
        problem needs more than :data:`toptrack.solver.jit.AUTO_STEP_BUDGET` integration
        steps, then the compiled one (for one solve per process, as the command line does).
        The two agree to round-off; ``solution.options["implementation"]`` says which ran.
    """
    if not isinstance(problem, Problem):
        raise InputError("problem", "must be a toptrack.Problem", type(problem).__name__)
    if (
        isinstance(rtol, bool)
        or not isinstance(rtol, int | float)
        or not math.isfinite(rtol)
        or not 1e-14 <= rtol <= 1e-3
    ):
        raise InputError("rtol", "must be a number in [1e-14, 1e-3]", rtol)
    if method not in METHODS:
        raise InputError("method", f"must be one of {', '.join(METHODS)}", method)
    if (
        isinstance(points_per_step, bool)
        or not isinstance(points_per_step, int)
        or points_per_step < 1
    ):
        raise InputError("points_per_step", "must be a positive integer", points_per_step)
    if jit not in JIT_MODES:
        raise InputError("jit", f"must be one of {', '.join(JIT_MODES)}", jit)
    # "auto" is "off" where nothing could be compiled: no numba, or DOP853's stepping
    auto = jit == "auto" and method == "verner98" and could_compile()

    def attempt(interpolated: bool) -> Solution:
        start = time.perf_counter()
        try:
            with implementation(jit == "on", AUTO_STEP_BUDGET if auto else None) as usage:
                result = _solve_pieces(problem, rtol, method, interpolated)
        except BudgetExceeded:  # (jit="auto") a longer problem: start again, compiled
            with implementation() as usage:
                result = _solve_pieces(problem, rtol, method, interpolated)
        elapsed = time.perf_counter() - start
        options: dict[str, Any] = {"rtol": rtol, "method": method, "implementation": usage.name}
        solution = Solution(problem, result, options, elapsed)
        if verify and solution.status == "optimal":
            solution.verify(points_per_step=points_per_step, simulation=simulate)
        return solution

    solution = attempt(approximate)
    if approximate and solution.status == "failed":
        # The interpolated rows are an approximation, converged to round-off of each
        # stretch's scale; where the motion's scale varies by orders of magnitude within a
        # stretch (a joint nearly at rest beside a waypoint, s̈ and ṡ² ~1/q′), that is not
        # enough.  The direct evaluation is the reference: solve again with it.
        first = solution
        solution = attempt(False)
        solution.solve_time += first.solve_time
        solution.options["retry"] = (
            "solved again evaluating the dynamics directly (approximate=False); with the "
            f"rows' interpolants: {first.message}"
        )
    return solution


def _solve_pieces(problem: Problem, rtol: float, method: str, approximate: bool) -> Any:
    """The phase-plane solution of each piece of the path between stops, joined."""
    path = problem.path
    pieces = path.pieces()
    stops = [float(x) for x in path.stops]
    results = []
    for k, piece in enumerate(pieces):
        limits = ProjectedLimits(problem.system, piece, problem.limits)
        if approximate:
            limits = ChebyshevLimits(limits)
        result = solve_phase_plane(
            limits,
            piece.s_start,
            piece.s_end,
            sd_start=abs(float(problem.start_velocity)) if k == 0 else 0.0,
            sd_end=abs(float(problem.end_velocity)) if k == len(pieces) - 1 else 0.0,
            method=method,
            rtol=rtol,
            where=lambda s: f"{path.progress_name} = {float(path.progress(s)):.10g}",
        )
        results.append(result)
        if result.status != "optimal":
            break
    return results[0] if len(results) == 1 else concatenate(results, stops)
