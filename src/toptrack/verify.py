"""Independent verification of a computed motion.

Two checks that do not trust the solver's own grid:

1. **Dense resampling.**  The final trajectory is evaluated at ``points_per_step`` (≥ 100)
   points in every integration step, and about every 1/2,000 of the path at least (in ``s``:
   :data:`PATH_SAMPLES`), and every limit's quantity is recomputed *directly* from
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

import bisect
import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from .integrate.rk import (
    DENSE_NODES,
    IntegrationFailure,
    barycentric,
    barycentric_weights,
    make_stepper,
)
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


PATH_SAMPLES = 2000
"""The dense check's samples are about 1/this of the path apart in ``s``, at most (besides
``points_per_step`` in every step): a long step at speed covers much of the path, and a
narrow feature of another limit between its samples would pass unseen."""


def dense_times(trajectory: Trajectory, points_per_step: int) -> FloatArray:
    """``points_per_step`` uniformly spaced times in every segment of the time law (ends
    included), and more where consecutive ones are more than 1/:data:`PATH_SAMPLES` of the
    path apart in ``s``: as many as that needs, uniformly in time between them (so about
    that far apart in ``s``: within a few per cent where ṡ changes between them)."""
    chunks = []
    frac = np.linspace(0.0, 1.0, points_per_step + 1)
    for seg in trajectory.time_law.segments:
        chunks.append(seg.t_start + frac * (seg.t_end - seg.t_start))
    t = np.unique(np.concatenate(chunks))
    path = trajectory.path
    spacing = abs(float(path.s_end) - float(path.s_start)) / PATH_SAMPLES
    if t.size < 2 or not spacing > 0:
        return t
    s = trajectory.time_law.evaluate(t)[0]
    more = np.ceil(np.abs(np.diff(s)) / spacing).astype(np.int64) - 1
    wide = np.nonzero(more > 0)[0]
    if not wide.size:
        return t
    extra = [
        t[i] + (t[i + 1] - t[i]) * np.arange(1, k + 1) / (k + 1)
        for i, k in zip(wide, more[wide], strict=True)
    ]
    return np.unique(np.concatenate([t, *extra]))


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
    # q′: the direction of motion, also at rest points
    motion, rnea, direction = trajectory.evaluate_with_dynamics(t)
    # the limits' own inverse dynamics of these samples is the one just computed (when they
    # are checked against the trajectory's own system)
    if system is trajectory.system:
        system = cast(System, _KnownDynamics(system, motion, rnea))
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


class _KnownDynamics:
    """``system``, whose inverse dynamics of the very arrays ``motion.q, .qd, .qdd`` is the
    already computed ``rnea`` (a copy of it); of anything else, the system's own."""

    def __init__(self, system: System, motion: Any, rnea: FloatArray):
        self._system, self._motion, self._rnea = system, motion, rnea

    def __getattr__(self, name: str) -> Any:
        return getattr(self._system, name)

    def inverse_dynamics(self, q: Any, v: Any, a: Any) -> FloatArray:
        m = self._motion
        if q is m.q and v is m.qd and a is m.qdd:
            return self._rnea.copy()
        return self._system.inverse_dynamics(q, v, a)


def cartesian_deviation(path: Path, q: FloatArray) -> dict[str, float] | None:
    """Largest position (m) and orientation (rad) deviation of a Cartesian path's frame at the
    configurations ``q`` (``None`` for other paths)."""
    deviation = getattr(getattr(path, "equations", None), "deviation", None)
    if deviation is None:
        return None
    pos, rot = deviation(q)
    return {"position": float(np.max(pos)), "orientation": float(np.max(rot))}


_CONTROL_DEPTH = 4
"""Halvings of a segment before a stretch of the controls is evaluated directly instead (a
segment is one step of a smooth curve: its controls are polynomial to round-off at once)."""
_CONTROL_NOISE = 1e3
"""Largest scatter of the trajectory's own values, in multiples of the tolerance (relative to
the largest control of its kind), that an interpolant is accepted at when halving no longer
reduces its error (round-off of the inverse dynamics on a very short step reaches ~1e-10)."""


_Piece = tuple[float, float, int, FloatArray | None]
"""A sub-interval of a segment for the controls: start, width, segment, and the values at
its 17 anchors (``None``: evaluated directly)."""


def _direct(
    trajectory: Trajectory, t: FloatArray, segment: int | NDArray[np.int64], voltage: bool
) -> FloatArray:
    """Controls and planned ``q̇`` at times ``t`` from the trajectory (``(2n, N)``), on
    ``segment`` (or one per time)."""
    motion = trajectory.evaluate(t, segment)
    u = motion.voltage if voltage else motion.force
    assert u is not None
    return np.concatenate([u.T, motion.qd.T])


def _control_pieces(
    trajectory: Trajectory, segments: list[int], voltage: bool, tol: float
) -> list[_Piece]:
    """The sub-intervals of :class:`_Controls` for ``segments``: each level of halvings of
    all of them from one evaluation of the trajectory."""
    nodes_at, mid = DENSE_NODES, 0.5 * (DENSE_NODES[:-1] + DENSE_NODES[1:])
    local = np.concatenate([nodes_at, mid])  # (the values of an interval: nodes, checks)
    pieces: list[_Piece] = []
    scale: dict[int, FloatArray] = {}
    segs = trajectory.time_law.segments
    # (start, end, segment, halvings, error before the last halving)
    level = [(segs[k].t_start, segs[k].t_end, k, 0, math.inf) for k in segments]
    while level:
        t = np.concatenate([a + local * (b - a) for a, b, *_ in level])
        which = np.repeat(np.array([k for _, _, k, *_ in level], dtype=np.int64), local.size)
        values = _direct(trajectory, t, which, voltage)
        deeper = []
        for i, (a, b, k, depth, parent) in enumerate(level):
            these = values[:, i * local.size : (i + 1) * local.size]
            nodes, check = these[:, : nodes_at.size], these[:, nodes_at.size :]
            if depth == 0:  # the largest control, and velocity, on the segment
                size = np.maximum(np.max(np.abs(these), axis=1), 1e-300)
                n = size.size // 2
                scale[k] = np.repeat([np.max(size[:n]), np.max(size[n:])], n)
            miss = np.abs(barycentric(nodes, a, b - a, a + mid * (b - a)) - check)
            err = float(np.max(miss / scale[k][:, None]))
            noise = depth > 0 and err > parent / 8 and err <= _CONTROL_NOISE * tol
            if err <= tol or noise or depth >= _CONTROL_DEPTH:
                pieces.append((a, b - a, k, nodes if err <= tol or noise else None))
            else:
                c = 0.5 * (a + b)
                deeper += [(a, c, k, depth + 1, err), (c, b, k, depth + 1, err)]
        level = deeper
    return pieces


class _Controls:
    """The planned controls on consecutive segments of the time law — the actuator forces
    ``Q(t)`` (or with drives the voltages ``U(t)``) and the planned ``q̇(t)`` (for the sign of
    Coulomb friction) — as polynomials through their values at 17 Chebyshev–Lobatto points of
    sub-intervals of each segment.

    Between switches the controls are smooth, so a simulation right-hand side costs a
    polynomial evaluation and the forward dynamics, not a trajectory evaluation (an implicit
    path's Newton projection, the time law's inversion and the inverse dynamics).  A
    sub-interval's polynomial is accepted when it matches the trajectory's values at the 16
    midpoints between its nodes to ``tol`` times the largest value of the same kind (controls,
    or velocities) on the segment.  Otherwise it is halved: the truncation error of a
    degree-16 interpolant then falls ~10⁵-fold, so an error that falls less than 8-fold is
    the values' own scatter (round-off of the inverse dynamics on a very short step, for
    instance) and is accepted if below :data:`_CONTROL_NOISE` ``× tol``; past
    :data:`_CONTROL_DEPTH` halvings (a jump, a kink) the trajectory is evaluated directly at
    each right-hand side.  Each
    segment is evaluated on its own side of its ends (the forces jump at a switch).
    """

    def __init__(
        self,
        trajectory: Trajectory,
        segments: list[int],
        voltage: bool,
        tol: float,
        pieces: list[_Piece] | None = None,
    ):
        self._trajectory = trajectory
        self._voltage = voltage
        if pieces is None:
            pieces = _control_pieces(trajectory, segments, voltage, tol)
        self._pieces = sorted(pieces, key=lambda p: p[0])
        self._starts = [p[0] for p in self._pieces]  # (bisect: one time per call)
        # every interpolated sub-interval's table, start and width, for :meth:`many`
        self._start_array = np.array(self._starts)
        self._widths = np.array([p[1] for p in self._pieces])
        self._tables = (
            np.stack([cast(FloatArray, p[3]) for p in self._pieces])
            if self._pieces and all(p[3] is not None for p in self._pieces)
            else None
        )

    @property
    def pieces(self) -> int:
        """Number of sub-intervals (interpolated or direct)."""
        return len(self._pieces)

    @property
    def direct_pieces(self) -> int:
        """Number of sub-intervals evaluated directly."""
        return sum(p[3] is None for p in self._pieces)

    def direct(self, t: FloatArray, segment: int) -> FloatArray:
        """Controls and planned ``q̇`` at times ``t`` from the trajectory, on ``segment``
        (``(2n, N)``)."""
        return _direct(self._trajectory, t, segment, self._voltage)

    def __call__(self, t: float) -> FloatArray:
        """Controls and planned ``q̇`` at time ``t`` (``(2n,)``)."""
        k = max(bisect.bisect_right(self._starts, t) - 1, 0)
        start, width, segment, table = self._pieces[k]
        if table is None:
            return self.direct(np.array([t]), segment)[:, 0]
        return barycentric(table, start, width, t)

    def many(self, t: FloatArray) -> FloatArray:
        """Controls and planned ``q̇`` at the times ``t`` (1-D; ``(2n, N)``): each on the
        sub-interval :meth:`__call__` takes it on, by the barycentric formula of
        :func:`~toptrack.integrate.rk.barycentric` with each time's own table, for all of
        them at once (the same values to round-off; on or beside an anchor its value; on a
        directly evaluated sub-interval, or far outside, sub-interval by sub-interval as
        there)."""
        which = np.maximum(np.searchsorted(self._start_array, t, side="right") - 1, 0)
        if self._tables is not None:
            theta = (t - self._start_array[which]) / self._widths[which]
            weights, den, rows, cols = barycentric_weights(theta)
            if den.all():
                values = np.matmul(self._tables[which], weights[:, :, None])[:, :, 0].T / den
                values[:, rows] = self._tables[which[rows], :, cols].T
                return np.asarray(values, dtype=float)
        out = np.empty((2 * self._trajectory.system.n, t.size))
        for k in np.unique(which):
            mask = which == k
            start, width, segment, table = self._pieces[int(k)]
            if table is None:
                out[:, mask] = self.direct(t[mask], segment)
            else:
                out[:, mask] = barycentric(table, start, width, t[mask])
        return out


class _StretchRhs:
    """The simulation's right-hand side ``(q̇, q̈)`` on one stretch, in the stretch's clock
    ``τ = t − origin``: the controls of a step's stages come from one :meth:`_Controls.many`
    call when the integrator announces the stage times (:func:`~toptrack.integrate.rk.rk_step`),
    the forward dynamics from ``acceleration(y, u)`` per state."""

    def __init__(
        self,
        n: int,
        controls: _Controls,
        origin: float,
        acceleration: Any,
    ):
        self._n, self._controls, self._origin = n, controls, origin
        self._acceleration = acceleration
        self._stages: dict[float, FloatArray] = {}

    def stage_times(self, tau: FloatArray) -> None:
        values = self._controls.many(self._origin + tau)
        self._stages = dict(zip(tau.tolist(), values.T, strict=True))

    def _u(self, tau: float) -> FloatArray:
        u = self._stages.get(tau)
        return self._controls(self._origin + tau) if u is None else u

    def __call__(self, tau: Any, y: FloatArray) -> FloatArray:
        n = self._n
        out = np.empty_like(y)
        out[:n] = y[n:]
        if y.shape[1] == 1 and np.ndim(tau) == 0:  # (one state: each stage of a step)
            out[n:, 0] = self._acceleration(y[:, 0], self._u(float(tau)))
            return out
        times = np.broadcast_to(np.asarray(tau, dtype=float), (y.shape[1],))
        for i in range(y.shape[1]):
            out[n:, i] = self._acceleration(y[:, i], self._u(float(times[i])))
        return out


def simulate(
    system: System,
    path: Path,
    trajectory: Trajectory,
    rtol: float = 1e-12,
    friction: Any = None,
    drives: Any = None,
    method: str = "verner98",
) -> SimulationReport:
    """Integrate ``q̈ = FD(q, q̇, τ(t) − friction)`` with the computed actuator forces ``τ(t)``
    from the initial state.  Coulomb friction takes the sign of the planned joint velocity
    (the simulated one would chatter at reversals); viscous friction uses the simulated one.

    With DC ``drives`` the controls are the planned drive voltages ``U(t)``, and the drive
    equations are integrated with the link dynamics: ``(M + N²J) q̈ = N k_t (U − k_e N q̇)/R
    − N²B q̇ − F sign(q̇) − h − g`` (back-EMF and viscous friction from the simulated q̇).

    Each smooth stretch of the controls — consecutive segments of the time law on the same
    piece of the same curve (one active row, no knot): the controls jump only between them —
    is integrated in its own clock by ``method`` (``"verner98"``, toptrack's Verner 9(8), or
    ``"dop853"``, scipy's) at ``rtol``; the controls are applied through :class:`_Controls`
    (polynomials matching the trajectory to ``rtol`` of their size, else the trajectory
    itself).  The deviation from the planned motion and the path residual are measured at
    every accepted step."""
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

    def acceleration(y: FloatArray, u: FloatArray) -> FloatArray:
        if drives is not None:
            return np.asarray(drives.forward(system, y[:n], y[n:], u[:n], sign_of=u[n:]))
        force = u[:n]
        if friction is not None:
            force = force - friction(y[n:], u[n:])
        return system.forward_dynamics(y[:n], y[n:], force)

    state = np.concatenate([q0, qd_start])
    max_resid = 0.0
    segments = trajectory.time_law.segments
    stretches: list[list[int]] = []
    for k, seg in enumerate(segments):
        if seg.t_end <= seg.t_start:
            continue
        last = segments[stretches[-1][-1]] if stretches else None
        if last is not None and last.rhs is seg.rhs and last.t_end == seg.t_start:
            stretches[-1].append(k)
        else:
            stretches.append([k])
    # the controls of every stretch, from a few evaluations of the trajectory
    by_segment: dict[int, list[_Piece]] = {}
    all_segments = [k for st in stretches for k in st]
    for piece in _control_pieces(trajectory, all_segments, drives is not None, rtol):
        by_segment.setdefault(piece[2], []).append(piece)
    at: list[float] = []  # every accepted step's end (trajectory time) and state
    visited: list[FloatArray] = []
    for stretch in stretches:
        origin = segments[stretch[0]].t_start
        length = segments[stretch[-1]].t_end - origin
        own = [p for k in stretch for p in by_segment.get(k, [])]
        controls = _Controls(trajectory, stretch, drives is not None, rtol, own)
        rhs = _StretchRhs(n, controls, origin, acceleration)
        try:
            stepper = make_stepper(method, rhs, 0.0, state, 1.0, rtol, atol, max_step=length)
            times, states = [], []
            while length - stepper.t > 64 * np.finfo(float).eps * length:
                stepper.limit(length - stepper.t)  # land on the segment's end
                stepper.step()
                times.append(min(stepper.t, length))
                states.append(stepper.y.copy())
        except IntegrationFailure:
            return SimulationReport(math.inf, math.inf, math.inf, math.inf, rtol)
        at += (origin + np.array(times)).tolist()
        visited += states
        state = states[-1]
    # the deviation from the planned motion and the path residual at every accepted step
    max_dev = 0.0
    if visited:
        ys = np.array(visited)[:, :n]
        planned = trajectory.configuration(np.array(at))
        max_dev = float(np.max(np.linalg.norm(ys - planned, axis=1)))
        res = path.residual(ys)
        if res.size:
            max_resid = float(np.max(np.abs(res)))
    return SimulationReport(
        max_path_residual=max_resid,
        max_deviation=max_dev,
        final_position_error=float(np.linalg.norm(state[:n] - q1)),
        final_velocity_error=float(np.linalg.norm(state[n:] - qd_end)),
        rtol=rtol,
    )
