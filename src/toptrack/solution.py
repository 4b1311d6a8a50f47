"""The result of :func:`toptrack.solve`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import NotSolvedError
from .problem import Problem
from .solver.curves import Curve
from .solver.phase_plane import PhasePlaneResult
from .trajectory import Samples, Trajectory
from .verify import Checks, dense_check, judge, simulate

__all__ = ["Event", "Solution"]


@dataclass(frozen=True)
class Event:
    """Something that happens at time ``t`` (s) along the optimal motion.

    ``s`` is the value of the progress variable there.  ``kind`` is ``"switch"`` where the
    motion changes between maximum and minimum progress acceleration, ``"saturation"`` where
    the saturated limit changes without such a switch.
    """

    t: float
    s: float
    kind: str
    detail: str

    def to_dict(self) -> dict[str, Any]:
        return {"t": self.t, "s": self.s, "kind": self.kind, "detail": self.detail}


class Solution:
    """Outcome of a solve.

    Attributes
    ----------
    status:
        ``"optimal"``; ``"infeasible"`` (no motion satisfies the limits: ``message``,
        ``location`` and ``limit`` say where and why); ``"failed"`` (a numerical failure, a
        switch point that could not be found, or a result that failed its verification —
        ``message`` says which).
    duration:
        Minimum time ``t₁`` (s) when optimal, else ``None``.
    events:
        Switches and saturation changes along the motion.
    """

    def __init__(
        self, problem: Problem, result: PhasePlaneResult, options: dict[str, Any], solve_time: float
    ):
        self.problem = problem
        self.result = result
        self.options = options
        self.solve_time = solve_time
        self.status: str = result.status
        self.message: str = result.message
        path = problem.path
        self.location: float | None = (
            float(path.progress(result.location)) if result.location is not None else None
        )
        self.limit: str | None = result.limit
        self.checks: Checks | None = None
        self.trajectory: Trajectory | None = None
        self.duration: float | None = None
        self.events: list[Event] = []
        if result.status == "optimal" and result.time_law is not None:
            fl = problem.friction_limit
            self.trajectory = Trajectory(
                problem.system,
                path,
                result.time_law,
                None if fl is None else fl.friction,
                drives=problem.drives,
            )
            self.duration = result.time_law.duration
            self.events = self._events()

    # -- events -----------------------------------------------------------------------
    def _events(self) -> list[Event]:
        path = self.problem.path
        return [
            Event(t, float(path.progress(s)), kind, detail)
            for t, s, kind, detail in self.result.events
        ]

    # -- motion -----------------------------------------------------------------------
    def _require(self) -> Trajectory:
        if self.trajectory is None:
            raise NotSolvedError(f"no trajectory: status is {self.status!r} ({self.message})")
        return self.trajectory

    def sample(self, rate: float) -> Samples:
        """The motion at ``rate`` Hz (see :meth:`Trajectory.sample`)."""
        return self._require().sample(rate)

    def evaluate(self, t: Any) -> Samples:
        """The motion at arbitrary times ``t`` (s)."""
        return self._require().evaluate(t)

    @property
    def curves(self) -> list[Curve]:
        """Every extremal curve integrated (forward and backward, from the end states and the
        switch points); the optimal profile is their lower envelope."""
        return list(self.result.curves)

    @property
    def forward_curve(self) -> Curve | None:
        """The curve the optimal motion starts on."""
        return self.result.forward

    @property
    def backward_curve(self) -> Curve | None:
        """The curve the optimal motion ends on."""
        return self.result.backward

    # -- verification -----------------------------------------------------------------
    def verify(
        self, points_per_step: int = 100, simulation: bool = True, simulation_rtol: float = 1e-12
    ) -> Checks:
        """Check every limit on a dense resampling and simulate the equations of motion."""
        traj = self._require()
        p = self.problem
        viol, rel, resid, count, worst, cartesian = dense_check(
            p.system, p.path, list(p.limits), traj, points_per_step
        )
        fl = p.friction_limit
        friction = None if fl is None else fl.friction
        sim = (
            simulate(p.system, p.path, traj, simulation_rtol, friction, p.drives)
            if simulation
            else None
        )
        checks = Checks(viol, rel, resid, count, sim, worst, cartesian_deviation=cartesian)
        q = p.path.evaluate(np.linspace(p.path.s_start, p.path.s_end, 65))[0]
        size = float(np.max(np.linalg.norm(q - q[0], axis=1)))  # largest excursion
        checks.failures.extend(judge(checks, size))
        self.checks = checks
        if checks.failures and self.status == "optimal":
            self.status = "failed"
            self.message = "verification failed: " + "; ".join(checks.failures)
        return checks

    @property
    def max_force_violation(self) -> float:
        checks = self.checks if self.checks is not None else self.verify(simulation=False)
        return checks.violations.get("force", 0.0)

    @property
    def max_path_residual(self) -> float:
        checks = self.checks if self.checks is not None else self.verify(simulation=False)
        return checks.max_path_residual

    # -- reports ----------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-serializable summary (the CLI's ``--json``)."""
        res = self.result
        out: dict[str, Any] = {
            "status": self.status,
            "message": self.message,
            "duration": self.duration,
            "events": [e.to_dict() for e in self.events],
        }
        if self.status != "optimal":
            out["location"] = {"s": self.location, "limit": self.limit}
        else:
            out["switch_points"] = [
                {
                    "s": float(self.problem.path.progress(p.s)),
                    "progress_velocity": p.sd,
                    "kind": p.kind,
                }
                for p in res.switch_points
            ]
        if self.checks is not None:
            out.update(self.checks.to_dict())
        out["progress"] = self.problem.path.progress_name
        out["options"] = dict(self.options)
        stats = {
            "solve_time": self.solve_time,
            "curves": float(len(res.curves)),
            "steps": float(sum(len(c.steps()) for c in res.curves)),
            "rhs_evaluations": float(sum(c.n_evals for c in res.curves)),
        }
        out["stats"] = stats
        result: dict[str, Any] = _jsonable(out)
        return result

    def summary(self) -> str:
        """A readable multi-line summary."""
        lines = [f"status: {self.status}"]
        if self.duration is not None:
            lines.append(f"minimum time t1 = {self.duration:.10f} s")
        if self.message and self.status != "optimal":
            lines.append(f"reason: {self.message}")
        if "retry" in self.options:
            lines.append(f"note: {self.options['retry']}")
        if self.location is not None:
            lines.append(f"where: {self.problem.path.progress_name} = {self.location:.10g}")
        for e in self.events:
            lines.append(
                f"  t = {e.t:.6f} s  {self.problem.path.progress_name} = {e.s:.6g}  "
                f"{e.kind}: {e.detail}"
            )
        if self.checks is not None:
            c = self.checks
            for kind, v in c.violations.items():
                lines.append(f"max {kind} violation (dense, {c.dense_points} points): {v:.3g}")
            lines.append(f"max path residual |f|: {c.max_path_residual:.3g}")
            if c.cartesian_deviation is not None:
                lines.append(
                    f"max Cartesian deviation (dense): {c.cartesian_deviation['position']:.3g} m, "
                    f"{c.cartesian_deviation['orientation']:.3g} rad"
                )
            if c.simulation is not None:
                sim = c.simulation
                what = (
                    "the equations of motion with the drive equations (voltages as controls)"
                    if self.problem.drives is not None
                    else "the equations of motion"
                )
                lines.append(
                    f"simulation of {what}: path residual "
                    f"{sim.max_path_residual:.3g}, deviation {sim.max_deviation:.3g}, final "
                    f"position error {sim.final_position_error:.3g}, final velocity "
                    f"{sim.final_velocity_error:.3g}"
                )
        return "\n".join(lines)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value
