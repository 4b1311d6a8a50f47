"""Independent verification of a computed motion.

Two checks that do not trust the solver's own grid:

1. **Dense resampling.**  The final trajectory is evaluated at ``points_per_step`` (≥ 100)
   points in every integration step, and every limit's quantity is recomputed *directly* from
   the motion ``(q, q̇, q̈)`` — for force limits by inverse dynamics, not through the projected
   coefficients the solver used.  Reported: the largest violation of each limit kind (0 if
   none) and the largest path residual ``|f^M(q)|``.
2. **Forward simulation.**  The equations of motion (eq. 11 of the seed paper) are integrated
   in time with scipy's DOP853 from the initial rest state, driven by the computed forces
   ``Q(t)``, restarting at every segment boundary (the forces jump there).  Reported: how far
   the simulated motion leaves the path, deviates from the planned ``q(t)``, and misses the
   final rest state (eq. 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .limits.base import Limit
from .path.base import Path
from .system.base import System
from .trajectory import Trajectory

__all__ = ["Checks", "SimulationReport", "dense_check", "simulate"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SimulationReport:
    """Result of integrating the equations of motion with the computed forces."""

    max_path_residual: float
    """Largest ``|f^M(q(t))|`` of the simulated motion (0 for explicit paths)."""
    max_deviation: float
    """Largest ``‖q_sim(t) − q(t)‖`` (coordinate units)."""
    final_position_error: float
    """``‖q_sim(t₁) − q¹‖``."""
    final_velocity_error: float
    """``‖q̇_sim(t₁) − q̇(t₁)‖`` (at rest, or at the end velocity)."""
    rtol: float

    def to_dict(self) -> dict[str, float]:
        return {
            "max_path_residual": self.max_path_residual,
            "max_deviation": self.max_deviation,
            "final_position_error": self.final_position_error,
            "final_velocity_error": self.final_velocity_error,
            "rtol": self.rtol,
        }


@dataclass(frozen=True)
class Checks:
    """Verification results of a solution."""

    violations: dict[str, float]
    """Largest violation of each limit kind on the dense resampling (same units as the limit)."""
    relative_violations: dict[str, float]
    """The same, divided by the magnitude of the violated bound."""
    max_path_residual: float
    dense_points: int
    simulation: SimulationReport | None = None
    worst: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Where each kind comes closest to (or beyond) its bound: ``{t, row, value, margin}``."""
    failures: list[str] = field(default_factory=list)
    """What is wrong with the motion, if anything (empty: verified)."""
    cartesian_deviation: dict[str, float] | None = None
    """For Cartesian paths: the largest distance of the frame from the line or arc (m) and
    of its orientation from the prescribed one (rad) on the dense resampling."""

    @property
    def passed(self) -> bool:
        return not self.failures

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {f"max_{k}_violation": v for k, v in self.violations.items()}
        out.update({f"max_{k}_violation_relative": v for k, v in self.relative_violations.items()})
        out["max_path_residual"] = self.max_path_residual
        if self.cartesian_deviation is not None:
            out["max_cartesian_position_deviation"] = self.cartesian_deviation["position"]
            out["max_cartesian_orientation_deviation"] = self.cartesian_deviation["orientation"]
        out["dense_points"] = self.dense_points
        if self.simulation is not None:
            out["simulation"] = self.simulation.to_dict()
        out["verified"] = self.passed
        if self.failures:
            out["verification_failures"] = list(self.failures)
        return out


VIOLATION_TOLERANCE = 1e-9
"""Largest relative violation of a bound accepted on the dense resampling."""
DEVIATION_TOLERANCE = 1e-4
"""Largest drift of the open-loop simulation, relative to the size of the motion, before a
result is declared wrong (generous: open-loop errors may grow on unstable dynamics)."""


def judge(checks: Checks, motion_size: float) -> list[str]:
    """The verification failures of ``checks`` (empty if the motion is verified)."""
    out = [
        f"{kind} limit violated by {value:.3g} (relative) on the dense resampling"
        for kind, value in checks.relative_violations.items()
        if value > VIOLATION_TOLERANCE
    ]
    sim = checks.simulation
    if sim is not None:
        drift = max(sim.max_deviation, sim.final_position_error)
        if not drift <= DEVIATION_TOLERANCE * motion_size:
            out.append(
                f"the simulated motion drifts {drift:.3g} from the planned one "
                f"(motion size {motion_size:.3g})"
            )
    return out


def dense_times(trajectory: Trajectory, points_per_step: int) -> FloatArray:
    """``points_per_step`` uniformly spaced times in every segment of the time law (ends
    included)."""
    chunks = []
    frac = np.linspace(0.0, 1.0, points_per_step + 1)
    for seg in trajectory.time_law.segments:
        chunks.append(seg.t_start + frac * (seg.t_end - seg.t_start))
    return np.unique(np.concatenate(chunks))


def dense_check(
    system: System,
    path: Path,
    limits: list[Limit],
    trajectory: Trajectory,
    points_per_step: int = 100,
) -> tuple[
    dict[str, float],
    dict[str, float],
    float,
    int,
    dict[str, dict[str, Any]],
    dict[str, float] | None,
]:
    """Largest limit violations and path residual on a dense resampling of the trajectory."""
    t = dense_times(trajectory, points_per_step)
    motion = trajectory.evaluate(t)
    direction = trajectory.tangent(t)  # q′: the direction of motion, also at rest points
    violations: dict[str, float] = {}
    relative: dict[str, float] = {}
    worst: dict[str, dict[str, Any]] = {}
    for limit in limits:
        lo, hi = limit.bounds(system)
        value = limit.quantity(system, motion.q, motion.qd, motion.qdd, direction)
        over = np.maximum(value - hi, lo - value)
        # an infinite bound gives −inf (never violated); a NaN sample is a violation
        over = np.where(np.isnan(value), np.inf, np.where(np.isnan(over), -np.inf, over))
        size = np.maximum(
            np.where(np.isfinite(hi), np.abs(hi), 0), np.where(np.isfinite(lo), np.abs(lo), 0)
        )
        k = int(np.argmax(over))
        i, j = np.unravel_index(k, over.shape)
        names = limit.row_names(system)
        violations[limit.kind] = max(violations.get(limit.kind, 0.0), float(max(over[i, j], 0.0)))
        rel = np.where(size > 0, over / np.where(size > 0, size, 1.0), over)
        relative[limit.kind] = max(relative.get(limit.kind, 0.0), float(max(np.max(rel), 0.0)))
        worst[limit.kind] = {
            "t": float(t[i]),
            "row": names[j],
            "value": float(value[i, j]),
            "margin": float(-over[i, j]),
        }
    residual = path.residual(motion.q)
    max_residual = float(np.max(np.abs(residual))) if residual.size else 0.0
    return violations, relative, max_residual, len(t), worst, cartesian_deviation(path, motion.q)


def cartesian_deviation(path: Path, q: FloatArray) -> dict[str, float] | None:
    """Largest position (m) and orientation (rad) deviation of a Cartesian path's frame at the
    configurations ``q`` (``None`` for other paths)."""
    deviation = getattr(getattr(path, "equations", None), "deviation", None)
    if deviation is None:
        return None
    pos, rot = deviation(q)
    return {"position": float(np.max(pos)), "orientation": float(np.max(rot))}


def simulate(
    system: System,
    path: Path,
    trajectory: Trajectory,
    rtol: float = 1e-12,
    friction: Any = None,
    drives: Any = None,
) -> SimulationReport:
    """Integrate ``q̈ = FD(q, q̇, τ(t) − friction)`` with the computed actuator forces ``τ(t)``
    from the initial state.  Coulomb friction takes the sign of the planned joint velocity
    (the simulated one would chatter at reversals); viscous friction uses the simulated one.

    With DC ``drives`` the controls are the planned drive voltages ``U(t)``, and the drive
    equations are integrated with the link dynamics: ``(M + N²J) q̈ = N k_t (U − k_e N q̇)/R
    − N²B q̇ − F sign(q̇) − h − g`` (back-EMF and viscous friction from the simulated q̇)."""
    from scipy.integrate import solve_ivp

    n = system.n
    q0 = path.q_start
    q1 = path.q_end
    excursion = path.evaluate(np.linspace(path.s_start, path.s_end, 65))[0] - q0
    scale_q = max(float(np.max(np.linalg.norm(excursion, axis=1))), 1e-300)
    duration = trajectory.duration
    ends = trajectory.evaluate(np.array([0.0, duration]))
    qd_start, qd_end = ends.qd[0], ends.qd[1]
    scale_v = max(scale_q / duration, float(np.max(np.abs(ends.qd))))
    atol = np.concatenate([np.full(n, rtol * scale_q), np.full(n, rtol * scale_v)])

    origin = 0.0  # each segment is integrated in its own clock (late, long motions)

    def rhs(tau: float, y: FloatArray) -> FloatArray:
        motion = trajectory.evaluate(np.array([origin + tau]))
        if drives is not None:
            assert motion.voltage is not None
            acc = drives.forward(system, y[:n], y[n:], motion.voltage[0], sign_of=motion.qd[0])
            return np.concatenate([y[n:], acc])
        force = motion.force[0]
        if friction is not None:
            force = force - friction(y[n:], motion.qd[0])
        acc = system.forward_dynamics(y[:n], y[n:], force)
        return np.concatenate([y[n:], acc])

    state = np.concatenate([q0, qd_start])
    max_resid = 0.0
    max_dev = 0.0
    for seg in trajectory.time_law.segments:
        if seg.t_end <= seg.t_start:
            continue
        origin = seg.t_start
        sol = solve_ivp(
            rhs,
            (0.0, seg.t_end - seg.t_start),
            state,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            dense_output=True,
        )
        if not sol.success:
            return SimulationReport(math.inf, math.inf, math.inf, math.inf, rtol)
        probe = np.linspace(0.0, seg.t_end - seg.t_start, 9)
        ys = sol.sol(probe).T
        planned = trajectory.evaluate(origin + probe)
        max_dev = max(max_dev, float(np.max(np.linalg.norm(ys[:, :n] - planned.q, axis=1))))
        res = path.residual(ys[:, :n])
        if res.size:
            max_resid = max(max_resid, float(np.max(np.abs(res))))
        state = sol.y[:, -1]
    return SimulationReport(
        max_path_residual=max_resid,
        max_deviation=max_dev,
        final_position_error=float(np.linalg.norm(state[:n] - q1)),
        final_velocity_error=float(np.linalg.norm(state[n:] - qd_end)),
        rtol=rtol,
    )
