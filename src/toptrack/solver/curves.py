"""Extremal curves of the phase plane ``(s, ṡ)``.

A curve is integrated in time (as the seed paper does: ``ds/dt = ṡ``, ``dṡ/dt = s̈``) with the
path acceleration ``s̈`` at the largest (``mode = MAX``) or smallest (``mode = MIN``) value the
projected limits admit at each state.  That extremum is attained with one row at a bound —
the *active* row, found by comparing the ``2m`` boundary candidates (no LP solver, seed §4).
While the active row is fixed the right-hand side is smooth, so it is integrated with a fixed
active row and every change of the active row is located as an *event* (a root of the
violated row's slack on the step's continuous extension): the order of the Runge–Kutta
scheme is not lost at the kinks.

Events also end a curve: the admissible interval of ``s̈`` becomes empty (the curve reaches
the maximum velocity curve, MVC), ``ṡ`` falls to zero (stall), the end of the path, or — for
the forward curve — the meeting with a previously integrated backward curve.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..integrate.rk import IntegrationFailure, Step, make_stepper
from ..limits.base import Coefficients, ProjectedLimits

__all__ = [
    "MAX",
    "MIN",
    "Active",
    "Curve",
    "CurveEvent",
    "Piece",
    "acceleration_bounds",
    "integrate_curve",
]

FloatArray = NDArray[np.float64]
MAX = 1
MIN = -1
_EPS = float(np.finfo(float).eps)
_NOISE = 64.0 * _EPS


@dataclass(frozen=True)
class Active:
    """The row at its bound: ``side = +1`` upper bound ``hi``, ``-1`` lower bound ``lo``."""

    row: int
    side: int

    def label(self, names: list[str]) -> str:
        return f"{names[self.row]} {'upper' if self.side > 0 else 'lower'}"


@dataclass
class Bounds:
    """Admissible ``s̈`` interval at states, with the rows that bound it."""

    upper: FloatArray
    upper_row: NDArray[np.int64]
    upper_side: NDArray[np.int64]
    lower: FloatArray
    lower_row: NDArray[np.int64]
    lower_side: NDArray[np.int64]
    static_violation: FloatArray
    """Largest violation of rows with ``a = 0`` (independent of ``s̈``); 0 if none."""
    static_row: NDArray[np.int64]


def acceleration_bounds(co: Coefficients, sd: ArrayLike) -> Bounds:
    """The ``2m`` candidates ``s̈ = (B − b ṡ² − d ṡ − c)/a`` compared at each state."""
    v = np.asarray(sd, dtype=float)[:, None]
    rest = co.b * v * v + co.d * v + co.c
    with np.errstate(divide="ignore", invalid="ignore"):
        from_hi = (co.hi - rest) / co.a
        from_lo = (co.lo - rest) / co.a
    pos = co.a > 0
    neg = co.a < 0
    up_hi = np.where(pos, from_hi, np.inf)
    up_lo = np.where(neg, from_lo, np.inf)
    lo_hi = np.where(neg, from_hi, -np.inf)
    lo_lo = np.where(pos, from_lo, -np.inf)
    up_hi = np.where(np.isnan(up_hi), np.inf, up_hi)
    up_lo = np.where(np.isnan(up_lo), np.inf, up_lo)
    lo_hi = np.where(np.isnan(lo_hi), -np.inf, lo_hi)
    lo_lo = np.where(np.isnan(lo_lo), -np.inf, lo_lo)
    ups = np.concatenate([up_hi, up_lo], axis=1)
    los = np.concatenate([lo_hi, lo_lo], axis=1)
    m = co.a.shape[1]
    iu = np.argmin(ups, axis=1)
    il = np.argmax(los, axis=1)
    idx = np.arange(len(v))
    zero = co.a == 0
    viol = np.where(zero, np.maximum(rest - co.hi, co.lo - rest), -np.inf)
    srow = np.argmax(viol, axis=1) if m else np.zeros(len(v), dtype=np.int64)
    sval = np.maximum(viol[idx, srow], 0.0) if m else np.zeros(len(v))
    return Bounds(
        upper=ups[idx, iu],
        upper_row=iu % m,
        upper_side=np.where(iu < m, 1, -1),
        lower=los[idx, il],
        lower_row=il % m,
        lower_side=np.where(il < m, 1, -1),
        static_violation=sval,
        static_row=srow,
    )


def row_noise(co: Coefficients, sd: FloatArray, sdd: FloatArray) -> FloatArray:
    """Round-off scale of evaluating each row at ``(ṡ, s̈)``: ``64 ε Σ|terms|``."""
    v = sd[:, None]
    u = sdd[:, None]
    bound = np.maximum(
        np.where(np.isfinite(co.hi), np.abs(co.hi), 0.0),
        np.where(np.isfinite(co.lo), np.abs(co.lo), 0.0),
    )
    out: FloatArray = _NOISE * (
        np.abs(co.a * u) + np.abs(co.b * v * v) + np.abs(co.d * v) + np.abs(co.c) + bound
    )
    return out


class PhaseRhs:
    """``d/dt (σ, ṡ) = (ṡ, s̈)`` with the active row held at its bound.

    The state is *relative* to the curve's starting point: ``s = origin + σ``, so that the
    error control and event tests see the motion's own scale, not the offset of ``s``.
    """

    def __init__(self, limits: ProjectedLimits, active: Active, origin: float):
        self.limits = limits
        self.active = active
        self.origin = origin
        self.n_evals = 0

    def coefficients(self, sigma: FloatArray) -> Coefficients:
        """Row coefficients at ``s = origin + σ``; NaN where the path cannot be evaluated
        (e.g. a Runge–Kutta stage beyond its end), which makes the stepper shrink."""
        return safe_evaluate(self.limits, self.origin + sigma)

    def acceleration(self, co: Coefficients, sd: FloatArray) -> FloatArray:
        k = self.active.row
        bound = co.hi[:, k] if self.active.side > 0 else co.lo[:, k]
        out: FloatArray = (bound - co.b[:, k] * sd * sd - co.d[:, k] * sd - co.c[:, k]) / co.a[:, k]
        return out

    def __call__(self, t: Any, y: FloatArray) -> FloatArray:
        self.n_evals += y.shape[1]
        co = self.coefficients(y[0])
        return np.vstack([y[1], self.acceleration(co, y[1])])


def safe_evaluate(limits: ProjectedLimits, s: FloatArray) -> Coefficients:
    """``limits.evaluate(s)``, with NaN rows where the path cannot be evaluated."""
    ss = np.atleast_1d(np.asarray(s, dtype=float))
    try:
        return limits.evaluate(ss)
    except (InputError, np.linalg.LinAlgError, FloatingPointError):
        if ss.size == 1:
            nan = np.full((1, limits.m), np.nan)
            return Coefficients(nan, nan, nan, nan, nan, nan)
        parts = [safe_evaluate(limits, ss[i : i + 1]) for i in range(ss.size)]
        return Coefficients(
            *(
                np.concatenate([getattr(p, f) for p in parts])
                for f in ("a", "b", "c", "d", "lo", "hi")
            )
        )


@dataclass
class Piece:
    """A stretch of a curve with one active row."""

    active: Active
    rhs: PhaseRhs
    steps: list[Step] = field(default_factory=list)


@dataclass(frozen=True)
class CurveEvent:
    """A change of the active row along a curve (in integration order)."""

    t: float
    s: float
    sd: float
    before: Active
    after: Active


@dataclass
class Curve:
    """An integrated extremal curve.

    Its steps hold states ``(σ, ṡ)`` relative to ``origin`` (``s = origin + σ``); ``end_y``
    and the events are in absolute ``s``.
    """

    mode: int
    direction: int
    """Time direction of integration: +1 forward (from the start), -1 backward (from the end)."""
    origin: float
    pieces: list[Piece]
    events: list[CurveEvent]
    end: str
    """Why it ended: ``met``, ``mvc``, ``stall``, ``path_end``, ``failed``, ``infeasible``."""
    end_t: float
    end_y: FloatArray
    end_detail: str = ""
    end_row: Active | None = None
    n_steps: int = 0
    _index: tuple[list[Step], FloatArray] | None = field(default=None, repr=False)

    def steps(self) -> list[Step]:
        return [st for p in self.pieces for st in p.steps]

    @property
    def n_evals(self) -> int:
        return sum(p.rhs.n_evals for p in self.pieces)

    def s_range(self) -> tuple[float, float]:
        ss = [self.origin + st.y0[0] for st in self.steps()] + [float(self.end_y[0])]
        return float(min(ss)), float(max(ss))

    def _lookup(self) -> tuple[list[Step], FloatArray]:
        if self._index is None:
            steps = self.steps()
            starts = np.array([st.y0[0] for st in steps] + [steps[-1].y1[0]] if steps else [])
            self._index = (steps, starts)
        return self._index

    def velocity_at(self, s: ArrayLike) -> FloatArray:
        """``ṡ`` of the curve as a function of ``s`` (``nan`` where the curve does not reach).

        Inverts ``s(t)`` on each step's continuous extension by safeguarded Newton iterations
        (``ds/dt = ṡ``).  ``s`` is monotone along a curve, so the step is found by bisection.
        """
        sigma = np.atleast_1d(np.asarray(s, dtype=float)) - self.origin
        out = np.full(sigma.shape, np.nan)
        steps, bounds = self._lookup()
        if not steps:
            return out
        increasing = bounds[-1] >= bounds[0]
        keys = bounds if increasing else bounds[::-1]
        # the curve's ends are located events: accept queries within round-off of them
        slack = 64 * _EPS * (abs(self.origin) + float(np.max(np.abs(keys))))
        sigma = np.where((sigma < keys[0]) & (sigma >= keys[0] - slack), keys[0], sigma)
        sigma = np.where((sigma > keys[-1]) & (sigma <= keys[-1] + slack), keys[-1], sigma)
        idx = np.searchsorted(keys, sigma, side="right") - 1
        inside = (sigma >= keys[0]) & (sigma <= keys[-1])
        idx = np.clip(idx, 0, len(steps) - 1)
        if not increasing:
            idx = len(steps) - 1 - idx
        for i in np.unique(idx[inside]):
            mask = inside & (idx == i)
            out[mask] = _invert(steps[int(i)], sigma[mask])[1]
        return out


def _invert(step: Step, targets: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Times and velocities where ``s(t) = target`` within a step (``s`` monotone)."""
    sa, sb = float(step.y0[0]), float(step.y1[0])
    if sa == sb:
        return np.full(targets.shape, step.t0), np.full(targets.shape, step.y0[1])
    # bracket [t_low, t_high]: s(t_low) <= target <= s(t_high)
    t_low = np.full(targets.shape, step.t0 if sa < sb else step.t1)
    t_high = np.full(targets.shape, step.t1 if sa < sb else step.t0)
    t = step.t0 + (targets - sa) / (sb - sa) * (step.t1 - step.t0)
    span = abs(step.t1 - step.t0)
    for _ in range(60):
        y = step(t).reshape(2, -1)
        err = y[0] - targets
        below = err < 0
        t_low = np.where(below, t, t_low)
        t_high = np.where(below, t_high, t)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = t - err / y[1]
        inside = (newton - t_low) * (newton - t_high) <= 0
        t_new = np.where(inside & np.isfinite(newton), newton, 0.5 * (t_low + t_high))
        done = np.abs(t_new - t) <= 4 * _EPS * max(span, float(np.max(np.abs(t))))
        t = t_new
        if np.all(done):
            break
    y = step(t).reshape(2, -1)
    return t, y[1]


@dataclass
class _EventSpec:
    kind: str  # "row", "stall", "path_end", "meet"
    row: int = -1
    side: int = 0


class _Events:
    """All event functions of one piece, evaluated together (vectorized over states)."""

    def __init__(
        self,
        limits: ProjectedLimits,
        rhs: PhaseRhs,
        direction: int,
        s_limit: float,
        meet: Curve | None,
    ):
        self.limits = limits
        self.rhs = rhs
        self.direction = direction
        self.s_limit = s_limit
        self.meet = meet
        specs: list[_EventSpec] = []
        for k in range(limits.m):
            if k == rhs.active.row:
                continue
            if math.isfinite(limits.hi[k]):
                specs.append(_EventSpec("row", k, 1))
            if math.isfinite(limits.lo[k]):
                specs.append(_EventSpec("row", k, -1))
        specs.append(_EventSpec("stall"))
        specs.append(_EventSpec("path_end"))
        if meet is not None:
            specs.append(_EventSpec("meet"))
        self.specs = specs
        self.rows = np.array([sp.row for sp in specs if sp.kind == "row"], dtype=int)
        self.sides = np.array([sp.side for sp in specs if sp.kind == "row"], dtype=int)

    def values(self, y: FloatArray) -> FloatArray:
        """Event functions at states ``y`` (``(2, N)``) → ``(E, N)``; an event is ``≤ 0``."""
        s, sd = self.rhs.origin + y[0], y[1]
        co = self.rhs.coefficients(y[0])
        sdd = self.rhs.acceleration(co, sd)
        out = np.empty((len(self.specs), len(s)))
        nr = len(self.rows)
        if nr:
            vals = co.values(sd, sdd)[:, self.rows]
            noise = row_noise(co, sd, sdd)[:, self.rows]
            hi = co.hi[:, self.rows]
            lo = co.lo[:, self.rows]
            slack = np.where(self.sides > 0, hi - vals, vals - lo) + noise
            out[:nr] = slack.T
        out[nr] = sd
        if self.direction > 0:
            out[nr + 1] = self.s_limit - s
        else:
            out[nr + 1] = s - self.s_limit
        if self.meet is not None:
            other = self.meet.velocity_at(s)
            out[nr + 2] = np.where(np.isnan(other), np.inf, other - sd)
        return out


def _first_event(step: Step, events: _Events) -> tuple[float, int] | None:
    """Earliest event within ``step`` (in the direction of integration), as ``(t, index)``.

    The event functions are scanned at the step's Chebyshev nodes; each bracket where one
    becomes ``≤ 0`` is refined by Brent's method on the continuous extension.  NaN values
    (states where the path cannot be evaluated) carry no information.
    """
    from scipy.optimize import brentq

    ts = step.theta_nodes()
    g = events.values(step(ts))
    h = step.t1 - step.t0
    best: tuple[float, int] | None = None
    for e, spec in enumerate(events.specs):
        bad = np.nonzero(g[e] <= 0)[0]
        if spec.kind in ("stall", "meet"):
            bad = bad[bad > 0]

        def fn(th: float, e: int = e) -> float:
            value = float(events.values(step(step.t0 + th * h).reshape(2, 1))[e, 0])
            return value if not math.isnan(value) else math.inf

        for j in bad:
            if j == 0:
                theta = 0.0
            else:
                a_th = float((ts[j - 1] - step.t0) / h)
                b_th = float((ts[j] - step.t0) / h)
                fa, fb = fn(a_th), fn(b_th)
                if math.isinf(fa) and fb <= 0:
                    # undefined at the bracket's start (the other curve does not reach there):
                    # move the start to where it becomes defined
                    lo, hi = a_th, b_th
                    for _ in range(80):
                        mid = 0.5 * (lo + hi)
                        lo, hi = (mid, hi) if math.isinf(fn(mid)) else (lo, mid)
                    a_th, fa = hi, fn(hi)
                if not fa > 0:
                    theta = a_th
                elif not fb <= 0:  # the node value was noise: no crossing in this bracket
                    continue
                else:
                    theta = float(brentq(fn, a_th, b_th, xtol=4 * _EPS, rtol=4 * _EPS))
            if best is None or theta < (best[0] - step.t0) / h:
                best = (step.t0 + theta * h, e)
            break
    return best


def initial_active(
    limits: ProjectedLimits, s: float, sd: float, mode: int
) -> tuple[Active | None, str]:
    """The active row of a curve starting at ``(s, ṡ)``, or ``None`` with a reason."""
    co = safe_evaluate(limits, np.array([s]))
    bd = acceleration_bounds(co, np.array([sd]))
    names = limits.names
    if bd.static_violation[0] > 0:
        k = int(bd.static_row[0])
        return None, f"{names[k]} is out of its bounds whatever the acceleration"
    up, lo = float(bd.upper[0]), float(bd.lower[0])
    if up < lo:
        ru, rl = int(bd.upper_row[0]), int(bd.lower_row[0])
        return None, (
            f"no admissible acceleration: {names[ru]} allows s̈ ≤ {up:.6g} but "
            f"{names[rl]} needs s̈ ≥ {lo:.6g}"
        )
    if mode == MAX:
        if not math.isfinite(up):
            return None, "the acceleration is unbounded (no finite limit constrains it)"
        return Active(int(bd.upper_row[0]), int(bd.upper_side[0])), ""
    if not math.isfinite(lo):
        return None, "the deceleration is unbounded (no finite limit constrains it)"
    return Active(int(bd.lower_row[0]), int(bd.lower_side[0])), ""


def integrate_curve(
    limits: ProjectedLimits,
    t0: float,
    y0: ArrayLike,
    mode: int,
    direction: int,
    s_limit: float,
    *,
    method: str,
    rtol: float,
    atol: ArrayLike,
    meet: Curve | None = None,
    first_step: float | None = None,
    max_pieces: int = 10_000,
    max_steps: int = 200_000,
    on_step: Callable[[Step], None] | None = None,
) -> Curve:
    """Integrate an extremal curve from ``(t0, y0 = (s, ṡ))`` until a terminal event."""
    start = np.asarray(y0, dtype=float)
    origin = float(start[0])
    y = np.array([0.0, float(start[1])])
    t = float(t0)
    pieces: list[Piece] = []
    events: list[CurveEvent] = []
    active, reason = initial_active(limits, origin, float(y[1]), mode)

    def finish(
        end: str, t_end: float, y_end: FloatArray, detail: str = "", row: Active | None = None
    ) -> Curve:
        absolute = np.array([origin + float(y_end[0]), float(y_end[1])])
        return Curve(
            mode,
            direction,
            origin,
            pieces,
            events,
            end,
            t_end,
            absolute,
            detail,
            row,
            n_steps=total_steps,
        )

    total_steps = 0
    if active is None:
        return finish("infeasible", t, y, reason)
    zero_pieces = 0
    while True:
        rhs = PhaseRhs(limits, active, origin)
        piece = Piece(active, rhs)
        pieces.append(piece)
        if len(pieces) > max_pieces:
            return finish("failed", t, y, "too many changes of the active limit (chattering)")
        ev = _Events(limits, rhs, direction, s_limit, meet)
        try:
            stepper = make_stepper(method, rhs, t, y, direction, rtol, atol, first_step)
        except IntegrationFailure as exc:
            return finish("failed", t, y, str(exc))
        while True:
            try:
                step = stepper.step()
            except IntegrationFailure as exc:
                return finish("failed", exc.t, exc.y, f"integration failed: {exc}")
            total_steps += 1
            if total_steps > max_steps:
                return finish("failed", step.t1, step.y1, "too many steps")
            hit = _first_event(step, ev)
            if hit is None:
                piece.steps.append(step)
                if on_step is not None:
                    on_step(step)
                continue
            t_e, index = hit
            if t_e != step.t0:
                cut = step.truncate(t_e)
                piece.steps.append(cut)
                y_e = cut.y1.copy()
                zero_pieces = 0
            else:
                y_e = step.y0.copy()
                zero_pieces += 1
            spec = ev.specs[index]
            if spec.kind == "row":
                co = rhs.coefficients(np.array([y_e[0]]))
                a_k = float(co.a[0, spec.row])
                if spec.side * np.sign(a_k) * mode > 0 and zero_pieces <= 2 * limits.m + 2:
                    new = Active(spec.row, spec.side)
                    if t_e == t0 and all(not p.steps for p in pieces):
                        pieces.clear()  # a tie at the start: not a change of the active row
                    else:
                        events.append(
                            CurveEvent(t_e, origin + float(y_e[0]), float(y_e[1]), active, new)
                        )
                    active = new
                    t, y = t_e, y_e
                    first_step = stepper.last_step_size or None
                    break
                detail = (
                    f"{limits.names[spec.row]} reaches its "
                    f"{'upper' if spec.side > 0 else 'lower'} bound with no admissible "
                    "acceleration left (maximum velocity curve)"
                )
                return finish("mvc", t_e, y_e, detail, Active(spec.row, spec.side))
            end = {"stall": "stall", "path_end": "path_end", "meet": "met"}[spec.kind]
            return finish(end, t_e, y_e)
