"""Extremal curves of the phase plane ``(s, ṡ)``.

A curve is integrated in time (as the seed paper does: ``ds/dt = ṡ``, ``dṡ/dt = s̈``), forward
from a state or backward (negative time) into it, with the path acceleration ``s̈`` at the
largest (``MAX``) or smallest (``MIN``) value the second-order rows admit — one row at a bound,
the *active* row, found by comparing the ``2m`` boundary candidates.  Where the curve reaches
the velocity-limit curve it *follows* it (the active row is then a first-order row, and
``s̈ = −e′ṡ²/e`` keeps ``e ṡ`` at its bound) for as long as that acceleration is admissible.

While the active row is fixed the right-hand side is smooth.  Every change of the active row is
located as an *event* — a root of the violated row's slack on the step's continuous
extension — so the order of the Runge–Kutta scheme is not lost at the kinks.  Events also end
a curve: the admissible interval of ``s̈`` becomes empty (the maximum velocity curve, MVC), the
velocity-limit curve can no longer be followed, ``ṡ`` falls to zero (stall), the end of the
path, or the crossing of another curve (``meet``).  A breakpoint of the path (a knot) ends
a piece as an event too: no accepted step of a piece reaches past it (the compiled
right-hand side continues the piece's side smoothly beyond it, so a step across the knot is
taken at its own size and cut where it crosses; the numpy path holds the knot's value
beyond it, and its steps shrink there).
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..integrate.rk import IntegrationFailure, Step, barycentric, make_stepper
from ..integrate.scalar import brentq
from ..limits.base import Coefficients, ProjectedLimits
from .jit import count_step, jit_enabled, kernel_module, note_compiled
from .rows import acceleration_bounds, row_noise

__all__ = [
    "MAX",
    "MIN",
    "Active",
    "Curve",
    "CurveEvent",
    "CurveSet",
    "Piece",
    "compiled_kernel",
    "initial_active",
    "integrate_curve",
    "safe_evaluate",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
MAX = 1
MIN = -1
_EPS = float(np.finfo(float).eps)
_NOISE = 64.0 * _EPS


@dataclass(frozen=True)
class Active:
    """The row at its bound: ``side = +1`` upper bound ``hi``, ``-1`` lower bound ``lo``;
    ``order = 2`` a second-order row (s̈ from it), ``1`` a first-order (velocity) row whose
    bound is followed."""

    row: int
    side: int
    order: int = 2

    def label(self, limits: ProjectedLimits) -> str:
        if self.order == 0:
            return "singular point"
        if self.order == 1:
            return f"{limits.vnames[self.row]} limit"
        return f"{limits.names[self.row]} {'upper' if self.side > 0 else 'lower'}"


def safe_evaluate(limits: ProjectedLimits, s: FloatArray) -> Coefficients:
    """``limits.evaluate(s)``, with NaN rows where the path cannot be evaluated (a Runge–Kutta
    stage beyond the path's end), which makes the stepper shrink its step."""
    ss = np.atleast_1d(np.asarray(s, dtype=float))
    try:
        return limits.evaluate(ss)
    except (InputError, np.linalg.LinAlgError, FloatingPointError):
        if ss.size == 1:
            nan2 = np.full((1, limits.m), np.nan)
            nan1 = np.full((1, limits.r), np.nan)
            return Coefficients(nan2, nan2, nan2, nan2, nan2, nan2, nan1, nan1, nan1, nan1)
        parts = [safe_evaluate(limits, ss[i : i + 1]) for i in range(ss.size)]
        names = ("a", "b", "c", "d", "lo", "hi", "e", "elo", "ehi", "ed")
        return Coefficients(*(np.concatenate([getattr(p, f) for p in parts]) for f in names))


class PhaseRhs:
    """``d/dt (σ, ṡ) = (ṡ, s̈)`` with the active row held at its bound.

    The state is *relative* to the curve's starting point, ``s = origin + σ``, so that the
    error control and event tests see the motion's own scale, not the offset of ``s``.
    """

    def __init__(
        self,
        limits: ProjectedLimits,
        active: Active,
        origin: float,
        window: tuple[float, float] | None = None,
    ):
        self.limits = limits
        self.active = active
        self.origin = origin
        self.n_evals = 0
        self.window = window
        """Stretch between two breakpoints the curve is on: evaluations here are clamped
        just inside it, so a stage at a knot sees this side's coefficients (``q″`` may jump);
        the compiled right-hand side (:func:`toptrack.solver.kernel.accel`) continues this
        side's interpolant past the edge instead."""

    def coefficients(self, sigma: FloatArray) -> Coefficients:
        s = self.origin + np.asarray(sigma, dtype=float)
        if self.window is not None:
            s = np.clip(s, self.window[0], self.window[1])
        return safe_evaluate(self.limits, s)

    def acceleration(self, co: Coefficients, sd: FloatArray) -> FloatArray:
        k = self.active.row
        if self.active.order == 1:
            out: FloatArray = -co.ed[:, k] * sd * sd / co.e[:, k]
            return out
        bound = co.hi[:, k] if self.active.side > 0 else co.lo[:, k]
        with np.errstate(
            over="ignore", invalid="ignore", divide="ignore"
        ):  # trial stages off the MVC
            out = (bound - co.b[:, k] * sd * sd - co.d[:, k] * sd - co.c[:, k]) / co.a[:, k]
        return out

    def __call__(self, t: Any, y: FloatArray) -> FloatArray:
        self.n_evals += y.shape[1]
        co = self.coefficients(y[0])
        return np.vstack([y[1], self.acceleration(co, y[1])])

    def on_velocity_limit(self, y: FloatArray) -> FloatArray:
        """States ``y`` (``(2, N)``) with ``ṡ`` projected back onto the velocity limit an
        order-1 piece follows, ``ṡ = bound / e`` (the ODE ``s̈ = −e′ṡ²/e`` keeps ``e ṡ``
        only to the integrator's error, which would leave the limit violated by ~rtol);
        unchanged where that is not a finite ``ṡ ≥ 0`` (as the compiled
        :func:`toptrack.solver.kernel.on_velocity_limit`, but with ``s`` clipped to the
        window where that continues the series: ~e′·(s − edge) apart, round-off at a knot
        located as an event)."""
        k = self.active.row
        co = self.coefficients(y[0])
        e = co.e[:, k]
        bound = co.ehi[:, k] if self.active.side > 0 else co.elo[:, k]
        with np.errstate(divide="ignore", invalid="ignore"):
            v = bound / e
        out = np.array(y, dtype=float)
        ok = np.isfinite(v) & (v >= 0)  # (e = 0: ±inf or NaN)
        out[1] = np.where(ok, v, out[1])
        return out


class ConstantRhs(PhaseRhs):
    """A constant path acceleration (the bridge through a singular point)."""

    def __init__(self, limits: ProjectedLimits, origin: float, sdd: float, label: Active):
        super().__init__(limits, label, origin)
        self.sdd = sdd

    def acceleration(self, co: Coefficients, sd: FloatArray) -> FloatArray:
        return np.full(np.shape(sd), self.sdd)


class ConstantStep(Step):
    """Uniform path acceleration: ``σ = ṡ₀ t + ½ u t²``, ``ṡ = ṡ₀ + u t`` (exact)."""

    def __init__(self, t0: float, t1: float, sd0: float, sdd: float):
        self.t0, self.t1, self.sd0, self.sdd = t0, t1, sd0, sdd
        self.y0 = np.array([0.0, sd0])
        self.y1 = self._at(t1)

    def _at(self, t: Any) -> FloatArray:
        tau = np.asarray(t, dtype=float) - self.t0
        return np.array([self.sd0 * tau + 0.5 * self.sdd * tau * tau, self.sd0 + self.sdd * tau])

    def __call__(self, t: ArrayLike) -> FloatArray:
        return self._at(t)

    def truncate(self, t: float) -> ConstantStep:
        return ConstantStep(self.t0, t, self.sd0, self.sdd)


def bridge_curve(
    limits: ProjectedLimits, s_a: float, sd_a: float, s_b: float, sd_b: float, label: str
) -> Curve:
    """The constant-acceleration arc from ``(s_a, ṡ_a)`` to ``(s_b, ṡ_b)`` (forward time)."""
    sdd = (sd_b * sd_b - sd_a * sd_a) / (2 * (s_b - s_a))
    duration = 2 * (s_b - s_a) / (sd_a + sd_b)
    tag = Active(-1, 0, 0)
    rhs = ConstantRhs(limits, s_a, sdd, tag)
    step = ConstantStep(0.0, duration, sd_a, sdd)
    piece = Piece(tag, rhs, [step])
    return Curve(MAX, 1, s_a, [piece], [], "bridge", duration, np.array([s_b, sd_b]), label=label)


@dataclass
class Piece:
    """A stretch of a curve with one active row."""

    active: Active
    rhs: PhaseRhs
    steps: list[Step] = field(default_factory=list)


@dataclass(frozen=True)
class CurveEvent:
    """A change of the active row along a curve (in integration order; ``s`` absolute)."""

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
    """Time direction of integration: +1 forward, -1 backward (negative times)."""
    origin: float
    pieces: list[Piece]
    events: list[CurveEvent]
    end: str
    """Why it ended: ``met``, ``mvc``, ``vlc``, ``stall``, ``path_end``, ``failed``,
    ``infeasible``."""
    end_t: float
    end_y: FloatArray
    end_detail: str = ""
    end_row: Active | None = None
    n_steps: int = 0
    label: str = ""
    through: tuple[float, float, Active] | None = None
    """For a bridge through a singular point that is wider than a few ulps (a series arc,
    :mod:`.singular_arc`): its local time and ``s`` at the point, and the row it holds at
    its bound (the minimum of ``s̈`` before the point, the maximum after it)."""
    _index: tuple[list[Step], FloatArray] | None = field(default=None, repr=False)
    _pack: tuple[FloatArray, FloatArray, FloatArray] | bool | None = field(default=None, repr=False)
    _fast: Any = field(default=None, repr=False)
    _span: tuple[float, float] | None = field(default=None, repr=False)
    _order: tuple[FloatArray, bool, float] | None = field(default=None, repr=False)

    def steps(self) -> list[Step]:
        return [st for p in self.pieces for st in p.steps]

    @property
    def n_evals(self) -> int:
        return sum(p.rhs.n_evals for p in self.pieces)

    @property
    def start_y(self) -> FloatArray:
        steps = self.steps()
        if not steps:
            return self.end_y.copy()
        return np.array([self.origin + float(steps[0].y0[0]), float(steps[0].y0[1])])

    def s_range(self) -> tuple[float, float]:
        if self._span is None:  # (a curve is not changed once integrated: cached)
            a, b = float(self.start_y[0]), float(self.end_y[0])
            self._span = (min(a, b), max(a, b))
        return self._span

    def _lookup(self) -> tuple[list[Step], FloatArray]:
        if self._index is None:
            steps = self.steps()
            starts = np.array([st.y0[0] for st in steps] + ([steps[-1].y1[0]] if steps else []))
            self._index = (steps, starts)
        return self._index

    def locate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
        """Times, velocities and step indices where the curve passes ``s`` (``nan``/-1 where
        it does not reach).  Inverts ``s(t)`` on the step's continuous extension by
        safeguarded Newton iterations (``ds/dt = ṡ``); ``s`` is monotone along a curve."""
        fast = self._fast if self._fast is not None else self._make_fast()
        if fast is not False:  # (all of it compiled: the cached arrays, one call)
            compiled, keys_c, increasing_c, slack_c, packed_c = fast
            sigma = np.asarray(s, dtype=float) - self.origin
            one_d = sigma.ndim == 1  # (then a new contiguous array: no reshaping)
            flat = sigma if one_d else np.ascontiguousarray(sigma.reshape(-1))
            t_c, v_c = np.empty(flat.size), np.empty(flat.size)
            i_c = np.empty(flat.size, dtype=np.int64)
            compiled(keys_c, increasing_c, slack_c, *packed_c, flat, t_c, v_c, i_c)
            if one_d:
                return t_c, v_c, i_c
            shape = sigma.shape if sigma.ndim else (1,)
            return t_c.reshape(shape), v_c.reshape(shape), i_c.reshape(shape)
        sigma = np.atleast_1d(np.asarray(s, dtype=float)) - self.origin
        steps = self._lookup()[0]
        if not steps:
            return (
                np.full(sigma.shape, np.nan),
                np.full(sigma.shape, np.nan),
                np.full(sigma.shape, -1, dtype=np.int64),
            )
        keys, increasing, slack = self._ordered()
        t_out = np.full(sigma.shape, np.nan)
        v_out = np.full(sigma.shape, np.nan)
        i_out = np.full(sigma.shape, -1, dtype=np.int64)
        sigma = np.where((sigma < keys[0]) & (sigma >= keys[0] - slack), keys[0], sigma)
        sigma = np.where((sigma > keys[-1]) & (sigma <= keys[-1] + slack), keys[-1], sigma)
        idx = np.searchsorted(keys, sigma, side="right") - 1
        inside = (sigma >= keys[0]) & (sigma <= keys[-1])
        idx = np.clip(idx, 0, len(steps) - 1)
        if not increasing:
            idx = len(steps) - 1 - idx
        for i in np.unique(idx[inside]):
            mask = inside & (idx == i)
            t_out[mask], v_out[mask] = _invert(steps[int(i)], sigma[mask])
            i_out[mask] = i
        return t_out, v_out, i_out

    def point(self, s: float) -> tuple[float, float]:
        """Time and velocity where the curve passes the one path parameter ``s`` (``nan``
        where it does not reach): :meth:`locate` at one point, without its array handling
        where the inversion is compiled (the same arithmetic, bitwise: ``σ = s − origin``
        and one call of the compiled inversion)."""
        fast = self._fast if self._fast is not None else self._make_fast()
        if fast is False:
            t, v, _ = self.locate(np.array([s]))
            return float(t[0]), float(v[0])
        compiled, keys_c, increasing_c, slack_c, packed_c = fast
        t_c, v_c = np.empty(1), np.empty(1)
        compiled(
            keys_c, increasing_c, slack_c, *packed_c, np.array([float(s) - self.origin]),
            t_c, v_c, np.empty(1, dtype=np.int64),
        )  # fmt: skip
        return float(t_c[0]), float(v_c[0])

    def compiled_locate(self) -> bool:
        """Whether :meth:`locate` inverts the steps compiled, point by point (its values at
        several points then equal those of one call per point)."""
        return (self._fast if self._fast is not None else self._make_fast()) is not False

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_fast"] = None  # (holds the compiled function: rebuilt when first needed)
        return state

    def _make_fast(self) -> Any:
        """What :meth:`locate` passes to the compiled inversion (cached), or ``False``."""
        steps = self._lookup()[0]
        packed = self._packed() if steps else None
        if packed is not None:
            curve_locate = kernel_module().curve_locate

            keys, increasing, slack = self._ordered()
            self._fast = (curve_locate, np.ascontiguousarray(keys), int(increasing), slack, packed)
        else:
            self._fast = self._closed_form(steps) or False
        return self._fast

    def _closed_form(self, steps: list[Step]) -> tuple[Any, ...] | None:
        """For a bridge (constant-acceleration steps only, no anchors) while compiled code is
        in use: what :meth:`locate` passes to :func:`toptrack.solver.kernel.constant_locate`,
        its closed form compiled; else ``None``."""
        arcs = [st for st in steps if isinstance(st, ConstantStep)]
        if not arcs or len(arcs) < len(steps) or not jit_enabled():
            return None
        constant_locate = kernel_module().constant_locate

        note_compiled()
        rows = [
            [st.y0[0], st.y1[0], st.t0, st.t1, st.sd0, st.sdd, st.y0[1], st.y1[1]] for st in arcs
        ]
        keys, increasing, slack = self._ordered()
        return (
            constant_locate,
            np.ascontiguousarray(keys),
            int(increasing),
            slack,
            (np.array(rows, dtype=float),),
        )

    def _ordered(self) -> tuple[FloatArray, bool, float]:
        """The steps' boundaries in σ, ascending; whether σ increases along the curve; and
        the slack at its ends (they are located events: queries within round-off of them
        are accepted).  For a curve with steps."""
        if self._order is None:
            bounds = self._lookup()[1]
            increasing = bool(bounds[-1] >= bounds[0])
            keys = bounds if increasing else bounds[::-1]
            slack = 64 * _EPS * (abs(self.origin) + float(np.max(np.abs(keys))))
            self._order = (keys, increasing, slack)
        return self._order

    def _packed(self) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """Every step's continuous-extension anchors, starts and sizes as arrays for the
        compiled inversion (:func:`toptrack.solver.kernel.curve_locate`), or ``None`` (a step
        without anchors, or no compiled kernels)."""
        if self._pack is None:
            steps = self._lookup()[0]
            anchors = [getattr(st, "_node_values", None) for st in steps]
            if not jit_enabled() or any(a is None for a in anchors):
                self._pack = False
            else:
                note_compiled()
                self._pack = (
                    np.array([a() for a in anchors], dtype=np.float64),  # type: ignore[misc]
                    np.array([st.t0 for st in steps], dtype=float),
                    np.array([st.t1 - st.t0 for st in steps], dtype=float),
                )
        return self._pack if isinstance(self._pack, tuple) else None

    def velocity_at(self, s: ArrayLike) -> FloatArray:
        """``ṡ`` of the curve as a function of ``s`` (``nan`` where the curve does not reach)."""
        return self.locate(s)[1]


class CurveSet:
    """The lower envelope of several curves, as a function of ``s`` (``nan`` where none)."""

    def __init__(self, curves: Sequence[Curve]):
        self.curves = list(curves)
        self._pack: tuple[Any, ...] | bool | None = None

    def _packed(self) -> tuple[Any, ...] | None:
        """All curves' steps as flat arrays for
        :func:`toptrack.solver.kernel.envelope_velocity`, or ``None`` (a curve whose steps
        have no anchors, or no compiled kernels)."""
        if self._pack is None:
            self._pack = False
            parts = []
            for c in self.curves:
                packed = c._packed() if c.steps() else None
                if c.steps() and packed is None:
                    return None
                if packed is not None:
                    parts.append((c, packed))
            if not parts:
                return None
            origins, increasing, keys, key_off, step_off, spans, slacks = (
                [],
                [],
                [],
                [0],
                [0],
                [],
                [],
            )
            for c, (_, _, _) in parts:
                k, inc, slack = c._ordered()
                origins.append(c.origin)
                increasing.append(int(inc))
                keys.append(k)
                key_off.append(key_off[-1] + k.size)
                step_off.append(step_off[-1] + k.size - 1)
                spans.append(c.s_range())
                slacks.append(slack)
            self._pack = (
                np.array(origins, dtype=float),
                np.array(increasing, dtype=np.int64),
                np.array(key_off, dtype=np.int64),
                np.ascontiguousarray(np.concatenate(keys), dtype=float),
                np.array(step_off, dtype=np.int64),
                np.ascontiguousarray(np.concatenate([p[0] for _, p in parts])),
                np.concatenate([p[1] for _, p in parts]),
                np.concatenate([p[2] for _, p in parts]),
                np.array(spans, dtype=float).reshape(-1, 2),
                np.array(slacks, dtype=float),
            )
        return self._pack if isinstance(self._pack, tuple) else None

    def velocity_at(self, s: ArrayLike) -> FloatArray:
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        packed = self._packed()
        if packed is not None:
            envelope_velocity = kernel_module().envelope_velocity

            out = np.empty(ss.shape)
            compiled: Any = envelope_velocity
            compiled(np.ascontiguousarray(ss.ravel()), *packed, out.reshape(-1))
            return out
        out = np.full(ss.shape, np.nan)
        for curve in self.curves:
            lo, hi = curve.s_range()
            mask = (ss >= lo - 64 * _EPS * abs(lo)) & (ss <= hi + 64 * _EPS * abs(hi))
            if np.any(mask):
                v = curve.velocity_at(ss[mask])
                out[mask] = np.fmin(out[mask], v)
        return out


def _invert(step: Step, targets: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Times and velocities where ``σ(t) = target`` within a step (``σ`` monotone)."""
    sa, sb = float(step.y0[0]), float(step.y1[0])
    if sa == sb:
        return np.full(targets.shape, step.t0), np.full(targets.shape, step.y0[1])
    if isinstance(step, ConstantStep):  # in closed form: ṡ² = ṡ₀² + 2 u σ, τ = 2σ/(ṡ₀ + ṡ)
        rise = targets - sa
        v = np.sqrt(np.maximum(step.sd0 * step.sd0 + 2.0 * step.sdd * rise, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(step.sd0 + v > 0, 2.0 * rise / (step.sd0 + v), 0.0)
        t = np.where(targets == sa, step.t0, np.where(targets == sb, step.t1, step.t0 + tau))
        v = np.where(targets == sa, step.y0[1], np.where(targets == sb, step.y1[1], v))
        return t, v
    # bracket [t_low, t_high]: σ(t_low) <= target <= σ(t_high)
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
    # the step's own ends exactly (its continuous extension may be NaN-tainted elsewhere)
    t = np.where(targets == sa, step.t0, np.where(targets == sb, step.t1, t))
    y = step(t).reshape(2, -1)
    v = np.where(targets == sa, step.y0[1], np.where(targets == sb, step.y1[1], y[1]))
    return t, v


_CACHE_SIZE = 4096
"""Entries of the caches keyed by a limits' structure (:func:`_structure`) before they are
emptied (a process that meets very many structures)."""
_ROW_EVENTS: dict[tuple[Any, ...], tuple[Any, ...]] = {}
_KERNEL_EVENTS: dict[tuple[Any, ...], tuple[Any, ...]] = {}


def _structure(limits: ProjectedLimits) -> tuple[Any, ...]:
    """What the rows' events of a piece depend on besides its active row: the numbers of
    second- and first-order rows and which of their bounds are finite (cached on
    ``limits``)."""
    key = limits.__dict__.get("_structure")
    if key is None:
        finite = [
            np.isfinite(np.asarray(x, dtype=float)).tobytes()
            for x in (limits.lo, limits.hi, limits.elo, limits.ehi)
        ]
        key = (limits.m, limits.r, *finite)
        limits.__dict__["_structure"] = key
    return key


@dataclass(frozen=True)
class _EventSpec:
    kind: str  # "row", "vrow", "stall", "path_end", "meet", "breakpoint"
    row: int = -1
    side: int = 0
    value: float = math.nan


_STALL, _PATH_END, _MEET = _EventSpec("stall"), _EventSpec("path_end"), _EventSpec("meet")


class _Events:
    """All event functions of one piece, evaluated together (vectorized over states)."""

    def __init__(
        self,
        limits: ProjectedLimits,
        rhs: PhaseRhs,
        direction: int,
        s_limit: float,
        meet: CurveSet | None,
        breakpoint: float | None,
    ):
        self.limits = limits
        self.rhs = rhs
        self.direction = direction
        self.s_limit = s_limit
        self.meet = meet
        self.breakpoint = breakpoint
        active = rhs.active
        # the rows' events depend on the active row and on which bounds are finite only: made
        # once per such structure and row (shared by every solve with it; read, never written)
        key = (_structure(limits), active.order, active.row)
        made = _ROW_EVENTS.get(key)
        if made is None:
            if len(_ROW_EVENTS) >= _CACHE_SIZE:
                _ROW_EVENTS.clear()
            made = _ROW_EVENTS[key] = self._row_specs(limits, active)
        row_specs, self.rows, self.sides, self.vrows, self.vsides, self.row_codes = made
        specs = list(row_specs)
        specs.append(_STALL)
        specs.append(_PATH_END)
        if meet is not None:
            specs.append(_MEET)
        if breakpoint is not None:
            specs.append(_EventSpec("breakpoint", value=breakpoint))
        self.specs = specs

    @staticmethod
    def _row_specs(limits: ProjectedLimits, active: Active) -> tuple[Any, ...]:
        """The events of every row but the active one: specs, their rows and sides as
        arrays (second-order, then first-order rows), and the rows and sides of all of them
        for the compiled scan."""
        specs: list[_EventSpec] = []
        for k in range(limits.m):
            if active.order == 2 and k == active.row:
                continue
            if math.isfinite(limits.hi[k]):
                specs.append(_EventSpec("row", k, 1))
            if math.isfinite(limits.lo[k]):
                specs.append(_EventSpec("row", k, -1))
        for j in range(limits.r):
            if active.order == 1 and j == active.row:
                continue
            if math.isfinite(limits.ehi[j]):
                specs.append(_EventSpec("vrow", j, 1))
            if math.isfinite(limits.elo[j]):
                specs.append(_EventSpec("vrow", j, -1))
        rows = [(sp.row, sp.side) for sp in specs if sp.kind == "row"]
        vrows = [(sp.row, sp.side) for sp in specs if sp.kind == "vrow"]
        both = (
            np.array([sp.kind == "vrow" for sp in specs], dtype=bool),
            np.array([sp.row for sp in specs], dtype=np.int64),
            np.array([sp.side for sp in specs], dtype=np.int64),
        )
        return (
            tuple(specs),
            np.array([r for r, _ in rows], dtype=int),
            np.array([sd for _, sd in rows], dtype=int),
            np.array([r for r, _ in vrows], dtype=int),
            np.array([sd for _, sd in vrows], dtype=int),
            both,
        )

    def values(self, y: FloatArray) -> FloatArray:
        """Event functions at states ``y`` (``(2, N)``) → ``(E, N)``; an event is ``≤ 0``."""
        s, sd = self.rhs.origin + y[0], y[1]
        co = self.rhs.coefficients(y[0])
        sdd = self.rhs.acceleration(co, sd)
        out = np.empty((len(self.specs), len(s)))
        i = 0
        nr = len(self.rows)
        if nr:
            vals = co.values(sd, sdd)[:, self.rows]
            noise = row_noise(co, sd, sdd)[:, self.rows]
            slack = (
                np.where(self.sides > 0, co.hi[:, self.rows] - vals, vals - co.lo[:, self.rows])
                + noise
            )
            out[:nr] = slack.T
            i = nr
        nv = len(self.vrows)
        if nv:
            ev = co.e[:, self.vrows] * sd[:, None]
            bound = np.where(self.vsides > 0, co.ehi[:, self.vrows], co.elo[:, self.vrows])
            slack = np.where(self.vsides > 0, bound - ev, ev - bound)
            out[i : i + nv] = (slack + _NOISE * (np.abs(ev) + np.abs(bound))).T
            i += nv
        for spec in self.specs[i:]:
            if spec.kind == "stall":
                out[i] = sd
            elif spec.kind == "path_end":
                out[i] = (self.s_limit - s) if self.direction > 0 else (s - self.s_limit)
            elif spec.kind == "meet":
                assert self.meet is not None
                other = self.meet.velocity_at(s)
                out[i] = np.where(np.isnan(other), np.inf, other - sd)
            else:  # breakpoint
                out[i] = (spec.value - s) if self.direction > 0 else (s - spec.value)
            i += 1
        return out


def _first_event(step: Step, events: _Events) -> tuple[float, int] | None:
    """Earliest event within ``step`` (in the direction of integration), as ``(t, index)``.

    The event functions are scanned at the step's Chebyshev nodes; each bracket where one
    becomes ``≤ 0`` is refined by Brent's method on the continuous extension.  NaN values
    (states where the path cannot be evaluated) carry no information.
    """
    ts = step.theta_nodes()
    g = events.values(step(ts))
    h = step.t1 - step.t0
    best: tuple[float, int] | None = None
    for e, spec in enumerate(events.specs):
        bad = np.nonzero(g[e] <= 0)[0]
        # at the start of a step a function at or just below zero is an event only if it
        # keeps falling: a limit the piece has just left sits there (round-off, or the drift
        # of following the velocity limit) and moves away
        if spec.kind in ("stall", "meet") or (bad.size and bad[0] == 0 and not g[e, 1] < g[e, 0]):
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


def _binding_velocity(co: Coefficients, sd: float) -> tuple[Active, float]:
    """The first-order row with the lowest cap at the (single) point of ``co``, and the
    ``s̈ = −e′ṡ²/e`` that keeps ``e ṡ`` constant along the path."""
    e = co.e[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        caps = np.where(e > 0, co.ehi[0] / e, np.where(e < 0, co.elo[0] / e, np.inf))
    caps = np.where(np.isnan(caps), np.inf, caps)
    j = int(np.argmin(caps))
    return Active(j, 1 if e[j] > 0 else -1, 1), float(-co.ed[0, j] * sd * sd / e[j])


def _follow_velocity(
    limits: ProjectedLimits, co: Coefficients, sd: float, direction: int
) -> tuple[Active | None, str]:
    """At a state on the velocity-limit curve: the first-order row to follow, if following
    it is admissible for a curve integrated in ``direction``; else ``None`` and why."""
    follow, sdd_v = _binding_velocity(co, sd)
    j = follow.row
    bd = acceleration_bounds(co, np.array([sd]))
    up, lo = float(bd.upper[0]), float(bd.lower[0])
    tol = _NOISE * max(abs(up), abs(lo), abs(sdd_v), 1e-300) * 16
    if lo - tol <= sdd_v <= up + tol:
        return follow, ""
    if direction > 0 and sdd_v < lo:
        return None, (
            f"the {limits.vnames[j]} limit falls faster than the strongest "
            "admissible deceleration can follow"
        )
    if direction < 0 and sdd_v > up:
        return None, (
            f"the {limits.vnames[j]} limit rises faster than the strongest "
            "admissible acceleration can follow"
        )
    return None, "the velocity limit cannot be followed"


def _bounds_noise(co: Coefficients, sd: float, bd: Any) -> float:
    """Round-off of the admissible interval ``[lower, upper]`` of s̈ at one state: each bound
    is ``(B − b ṡ² − d ṡ − c)/a`` of its row, so its error is the row's round-off
    (:func:`toptrack.solver.rows.row_noise`) over ``|a|`` — large where the row's inertia is
    small (beside a singular point) — and at least 16 times the noise of the values."""
    up, lo = float(bd.upper[0]), float(bd.lower[0])
    floor = _NOISE * max(abs(up), abs(lo)) * 16
    if not (math.isfinite(up) and math.isfinite(lo)):
        return floor
    ru, rl = int(bd.upper_row[0]), int(bd.lower_row[0])
    noise = row_noise(co, np.array([sd]), np.array([up]))[0]
    a = np.abs(co.a[0])
    return max(floor, float(noise[ru] / a[ru] + noise[rl] / a[rl]))


def _evaluating_kernel(limits: ProjectedLimits) -> Any:
    """The compiled kernel through which ``limits.evaluate`` takes the rows at a few points
    on the path (:meth:`toptrack.limits.approximation.ChebyshevLimits._compiled_for`: once it
    exists and while compiled code is in use), or ``None``."""
    kernel = limits.__dict__.get("_kernel")
    if kernel is None or kernel is False:
        return None
    return kernel if jit_enabled() else None


def _initial_compiled(
    limits: ProjectedLimits, s: float, sd: float, mode: int, direction: int
) -> Active | str | None:
    """:func:`initial_active`'s answer from :func:`toptrack.solver.kernel.start_active` where
    it is a second-order row at its bound, or why there is none where the interval of s̈ is
    empty, once the compiled kernel of ``limits`` exists (the rows then come from it, as
    ``ChebyshevLimits.evaluate`` takes them); else ``None``."""
    kernel = _evaluating_kernel(limits)
    if kernel is None:
        return None
    start_active = kernel_module().start_active

    out = np.empty(2, dtype=np.int64)
    bounds = np.empty(2)
    compiled: Any = start_active
    found = compiled(
        kernel.edges, kernel.coef, kernel.ndeg, kernel.m, kernel.r, kernel.lo, kernel.hi,
        kernel.elo, kernel.ehi, kernel.knots(limits.breakpoints),
        float(s), float(sd), int(mode == MAX), int(direction), out, bounds,
    )  # fmt: skip
    if found == 2:
        return _empty_interval(
            limits.names, int(out[0]), float(bounds[0]), int(out[1]), float(bounds[1])
        )
    return Active(int(out[0]), int(out[1])) if found else None


def _empty_interval(names: list[str], ru: int, up: float, rl: int, lo: float) -> str:
    """Why no curve starts where the interval of s̈ is empty: row ``ru`` allows s̈ ≤ ``up``,
    row ``rl`` needs s̈ ≥ ``lo``."""
    return (
        f"no admissible acceleration: {names[ru]} allows s̈ ≤ {up:.6g} but "
        f"{names[rl]} needs s̈ ≥ {lo:.6g}"
    )


def initial_active(
    limits: ProjectedLimits, s: float, sd: float, mode: int, direction: int = 1
) -> tuple[Active | None, str]:
    """The active row of a curve starting at ``(s, ṡ)``, or ``None`` with a reason.  On a
    breakpoint the coefficients are taken on the side the curve moves into."""
    fast = _initial_compiled(limits, s, sd, mode, direction)
    if isinstance(fast, str):
        return None, fast
    if fast is not None:
        return fast, ""
    if np.any(limits.breakpoints == s):
        s = float(np.nextafter(s, direction * np.inf))
    co = safe_evaluate(limits, np.array([s]))
    bd = acceleration_bounds(co, np.array([sd]))
    names = limits.names
    if bd.static_violation[0] > 0:
        k = int(bd.static_row[0])
        return None, f"{names[k]} is out of its bounds whatever the acceleration"
    up, lo = float(bd.upper[0]), float(bd.lower[0])
    if up < lo - _bounds_noise(co, sd, bd):
        return None, _empty_interval(names, int(bd.upper_row[0]), up, int(bd.lower_row[0]), lo)
    cap = float(co.velocity_cap()[0])
    if sd > 0 and sd >= cap * (1 - 16 * _NOISE):
        sdd_v = _binding_velocity(co, sd)[1]
        # the extremal acceleration would leave the velocity-limit curve upward: follow it
        leaves = (
            (up > sdd_v)
            if (mode == MAX and direction > 0)
            else (lo < sdd_v)
            if (mode == MIN and direction < 0)
            else False
        )
        if leaves:
            follow, why = _follow_velocity(limits, co, sd, direction)
            if follow is None:
                return None, why
            return follow, ""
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
    meet: CurveSet | None = None,
    first_step: float | None = None,
    breakpoints: ArrayLike = (),
    label: str = "",
    max_pieces: int = 10_000,
    max_steps: int = 200_000,
) -> Curve:
    """Integrate an extremal curve from ``(t0, y0 = (s, ṡ))`` until a terminal event."""
    start = np.asarray(y0, dtype=float)
    origin = float(start[0])
    y = np.array([0.0, float(start[1])])
    t = float(t0)
    pieces: list[Piece] = []
    events: list[CurveEvent] = []
    total_steps = 0
    bps = np.sort(np.asarray(breakpoints, dtype=float))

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
            label=label,
        )

    knots = bps.tolist()  # (ascending: bisected per piece)

    def next_breakpoint(s_now: float) -> float | None:
        if math.isnan(s_now):
            return None
        if direction > 0:
            i = bisect_right(knots, s_now)
            return knots[i] if i < len(knots) else None
        i = bisect_left(knots, s_now)
        return knots[i - 1] if i > 0 else None

    active, reason = initial_active(limits, origin, float(y[1]), mode, direction)
    if active is None:
        return finish("infeasible", t, y, reason)
    kernel = compiled_kernel(limits) if method == "verner98" else None
    zero_pieces = 0
    knot: float | None = None  # the breakpoint the curve sits on (origin + σ may round off it)
    while True:
        s_now = origin + float(y[0]) if knot is None else knot
        rhs = PhaseRhs(limits, active, origin, _window(knots, s_now, direction))
        piece = Piece(active, rhs)
        pieces.append(piece)
        if len(pieces) > max_pieces:
            return finish("failed", t, y, "too many changes of the active limit (chattering)")
        ev = _Events(limits, rhs, direction, s_limit, meet, next_breakpoint(s_now))
        try:
            stepper: _PieceStepper = (
                _NumpyStepper(method, rhs, ev, t, y, direction, rtol, atol, first_step)
                if kernel is None
                else _KernelStepper(
                    kernel, rhs, ev, t, y, direction, s_limit, rtol, atol, first_step
                )
            )
        except IntegrationFailure as exc:
            return finish("failed", t, y, str(exc))
        while True:
            try:
                step, hit = stepper.step()
            except IntegrationFailure as exc:
                return finish("failed", exc.t, exc.y, f"integration failed: {exc}")
            total_steps += 1
            if total_steps > max_steps:
                return finish("failed", step.t1, step.y1, "too many steps")
            if hit is None:
                piece.steps.append(step)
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
            first_step = stepper.last_step_size or None
            if spec.kind == "breakpoint":
                y_e[0] = spec.value - origin  # land on the knot (to round-off of origin)
                t, y = t_e, y_e
                knot = float(spec.value)
                break
            if t_e != step.t0:
                knot = None  # the curve has moved off the knot
            new, end, detail = _classify(limits, rhs, spec, y_e, mode, direction)
            if new is None and end == "" and spec.kind in ("stall", "path_end", "meet"):
                end = {"stall": "stall", "path_end": "path_end", "meet": "met"}[spec.kind]
            if new is not None and zero_pieces <= 2 * (limits.m + limits.r) + 2:
                if t_e == t0 and all(not p.steps for p in pieces):
                    pieces.clear()  # a tie at the start: not a change of the active row
                else:
                    events.append(
                        CurveEvent(t_e, origin + float(y_e[0]), float(y_e[1]), active, new)
                    )
                active = new
                t, y = t_e, y_e
                break
            if new is not None:
                end, detail = "failed", "the active limit keeps changing at one point"
            return finish(
                end,
                t_e,
                y_e,
                detail,
                Active(spec.row, spec.side, 1 if spec.kind == "vrow" else 2)
                if spec.kind in ("row", "vrow")
                else None,
            )


class _PieceStepper:
    """Steps of one piece, each with its earliest event ``(t, index into ev.specs)``."""

    last_step_size: float

    def step(self) -> tuple[Step, tuple[float, int] | None]:
        raise NotImplementedError


class _OnVelocityLimit(Step):
    """A step of a piece that follows a velocity limit, its ``ṡ`` projected back onto the
    limit (:meth:`PhaseRhs.on_velocity_limit`) at its end, its continuous extension's
    anchors after the start and wherever the extension is evaluated, as the compiled steps
    are (:func:`toptrack.solver.kernel.project_nodes`, :class:`~toptrack.solver.kernel.KernelStep`);
    the stepper continues from the projected end."""

    def __init__(self, inner: Step, rhs: PhaseRhs):
        self.inner, self.rhs = inner, rhs
        self.t0, self.t1 = inner.t0, inner.t1
        # (on the limit: a projected end, or where the piece began on it — to the noise
        # allowance of the event that found it)
        self.y0 = inner.y0
        self.y1 = rhs.on_velocity_limit(inner.y1[:, None])[:, 0]
        self._nodes: FloatArray | None = None
        self._anchored = hasattr(inner, "_node_values")
        if self._anchored:  # (the anchors the curves' packing and scans look for)
            self._node_values = self._projected_nodes

    def _projected_nodes(self) -> FloatArray:
        if self._nodes is None:
            nodes = self.rhs.on_velocity_limit(self.inner._node_values())  # type: ignore[attr-defined]
            nodes[:, 0], nodes[:, -1] = self.y0, self.y1
            self._nodes = nodes
        return self._nodes

    def __call__(self, t: ArrayLike) -> FloatArray:
        y = np.asarray(
            barycentric(self._projected_nodes(), self.t0, self.h, t)
            if self._anchored
            else self.inner(t),
            dtype=float,
        )
        # (on the limit between the anchors too: their interpolation of ṡ = bound / e is
        # off it by up to ~1e-9 on long steps)
        return self.rhs.on_velocity_limit(y.reshape(2, -1)).reshape(y.shape)

    def truncate(self, t: float) -> _OnVelocityLimit:
        if t == self.t1:
            return self
        return _OnVelocityLimit(self.inner.truncate(t), self.rhs)


class _NumpyStepper(_PieceStepper):
    """The numpy path: any stepper of :mod:`toptrack.integrate.rk`, events by
    :func:`_first_event`."""

    def __init__(
        self,
        method: str,
        rhs: PhaseRhs,
        ev: _Events,
        t: float,
        y: FloatArray,
        direction: int,
        rtol: float,
        atol: ArrayLike,
        first_step: float | None,
    ):
        self.ev, self.rhs = ev, rhs
        self.stepper = make_stepper(method, rhs, t, y, direction, rtol, atol, first_step)
        self.last_step_size = self.stepper.last_step_size

    def step(self) -> tuple[Step, tuple[float, int] | None]:
        step = self.stepper.step()
        if self.rhs.active.order == 1:  # (back onto the velocity limit it follows)
            step = _OnVelocityLimit(step, self.rhs)
            self.stepper.restart(step.y1)
        count_step(compiled=False)  # (jit="auto": the numpy path's budget)
        self.last_step_size = self.stepper.last_step_size
        return step, _first_event(step, self.ev)


class _MeetEvents(_Events):
    """Only the crossing of other curves, of an :class:`_Events` (for the kernel path)."""

    def __init__(self, ev: _Events):
        self.__dict__.update(ev.__dict__)
        self.index = next(i for i, sp in enumerate(ev.specs) if sp.kind == "meet")
        self.specs = [ev.specs[self.index]]

    def values(self, y: FloatArray) -> FloatArray:
        assert self.meet is not None
        s, sd = self.rhs.origin + y[0], y[1]
        other = self.meet.velocity_at(s)
        return np.where(np.isnan(other), np.inf, other - sd)[None, :]


_COMPILED_MEET = True
"""Whether the compiled steps' crossings of other curves are scanned and refined by
:func:`toptrack.solver.kernel.meet_event` (else by :func:`_first_event`, the same values)."""

_BATCH = 32
"""Steps per compiled call of the kernel path (fewer where an event ends the piece)."""


class _KernelStepper(_PieceStepper):
    """The compiled path (:mod:`toptrack.solver.kernel`): Verner 9(8) steps and the scan of
    every event but ``meet``, which is scanned here on the step's continuous extension —
    unless the kernel located a clear crossing on direct re-steps (``KernelStep.meet``)."""

    def __init__(
        self,
        kernel: Any,
        rhs: PhaseRhs,
        ev: _Events,
        t: float,
        y: FloatArray,
        direction: int,
        s_limit: float,
        rtol: float,
        atol: ArrayLike,
        first_step: float | None,
    ):
        # the rows' events, then the few others but the crossing of curves: as arrays that
        # depend on the active row and on which others there are only (cached with the rows';
        # the other events' rows and sides are their kinds' fixed defaults, their values per
        # piece — only a breakpoint has one; shared by every solve whose limits have the same
        # structure, as the rows' events)
        active = rhs.active
        has_meet, has_knot = ev.meet is not None, ev.breakpoint is not None
        cache = _KERNEL_EVENTS
        key = (_structure(ev.limits), active.order, active.row, has_meet, has_knot)
        arrays = cache.get(key)
        if arrays is None:
            if len(cache) >= _CACHE_SIZE:
                cache.clear()
            arrays = cache[key] = self._event_arrays(ev)
        # (shared by every piece with these events: read, never written — not made read-only,
        # which numba would compile its kernels again for)
        self.index, kinds, rows, sides, blank = arrays
        # (the layout the arrays and meet_index below take: rows, stall, path end, then the
        # meet and the breakpoint where there are)
        assert len(ev.specs) == len(ev.row_codes[1]) + 2 + has_meet + has_knot
        values = blank.copy()
        if has_knot:  # (the last of them)
            values[-1] = ev.breakpoint
        self.rhs = rhs
        self.piece = kernel_module().KernelPiece(
            kernel,
            active.row,
            active.side,
            active.order,
            rhs.origin,
            rhs.window,
            kinds,
            rows,
            sides,
            values,
            direction,
            s_limit,
            rtol,
            np.asarray(atol, dtype=float),
            counter=rhs,
        )
        self._ev = ev
        self._meet: _MeetEvents | None = None
        # (the crossing's index in ev.specs: after the rows', the stall and the path end)
        self.meet_index = len(ev.row_codes[1]) + 2 if has_meet else -1
        # the other curves as the compiled steps scan them; without a compiled form every
        # step is scanned here, one per call
        self._meet_arrays = ev.meet._packed() if ev.meet is not None else None
        self._scan_each = ev.meet is not None and self._meet_arrays is None
        self.t, self.y = float(t), np.asarray(y, dtype=float).copy()
        # (NaN where the right-hand side is not finite at the start, as VernerStepper checks)
        h = self.piece.first_step(self.t, self.y)
        if not math.isfinite(h):
            raise IntegrationFailure("right-hand side not finite at the start", self.t, self.y)
        self.last_step_size = abs(float(first_step if first_step else h))
        self._queue: deque[tuple[Any, float, float, int, bool] | None] = deque()

    @staticmethod
    def _event_arrays(ev: _Events) -> tuple[IntArray, IntArray, IntArray, IntArray, FloatArray]:
        """The compiled scan's events of ``ev``: the index of each in ``ev.specs``, its kind,
        row and side, and its value (NaN but for a breakpoint, set per piece)."""
        from .kernel import (
            KIND_BREAKPOINT,
            KIND_PATH_END,
            KIND_ROW,
            KIND_STALL,
            KIND_VROW,
        )

        is_v, row_rows, row_sides = ev.row_codes
        n_rows = row_rows.size
        own = [i for i in range(n_rows, len(ev.specs)) if ev.specs[i].kind != "meet"]
        tail = [ev.specs[i] for i in own]
        codes = {
            "row": KIND_ROW,
            "vrow": KIND_VROW,
            "stall": KIND_STALL,
            "path_end": KIND_PATH_END,
            "breakpoint": KIND_BREAKPOINT,
        }
        return (
            np.concatenate([np.arange(n_rows, dtype=np.int64), np.array(own, dtype=np.int64)]),
            np.concatenate(
                [
                    np.where(is_v, KIND_VROW, KIND_ROW).astype(np.int64),
                    np.array([codes[sp.kind] for sp in tail], dtype=np.int64),
                ]
            ),
            np.concatenate([row_rows, np.array([sp.row for sp in tail], dtype=np.int64)]),
            np.concatenate([row_sides, np.array([sp.side for sp in tail], dtype=np.int64)]),
            np.full(n_rows + len(tail), math.nan),
        )

    @property
    def meet(self) -> _MeetEvents | None:
        """The crossing of the other curves alone, as :func:`_first_event` scans it (made
        when first needed)."""
        if self._meet is None and self.meet_index >= 0:
            self._meet = _MeetEvents(self._ev)
        return self._meet

    def _fill(self) -> None:
        """The next steps, from one compiled call (:meth:`KernelPiece.run`): up to the
        first with an event or a possible crossing of another curve (all of them one by
        one where the other curves have no compiled form)."""
        count = 1 if self._scan_each else _BATCH
        steps, collapsed = self.piece.run(
            self.t, self.y, self.last_step_size, self._meet_arrays, count
        )
        self._queue.extend(steps)
        if collapsed:
            self._queue.append(None)

    def step(self) -> tuple[Step, tuple[float, int] | None]:
        if not self._queue:
            self._fill()
        item = self._queue.popleft()
        if item is None:
            raise IntegrationFailure("step size collapsed", self.t, self.y)
        step, h_next, theta, index, may_meet = item
        count_step(compiled=True)
        hit = None if index < 0 else (step.t0 + theta * step.h, int(self.index[index]))
        if self.meet_index >= 0 and (may_meet or self._scan_each):
            located = step.meet
            if located is not None:  # (located by the kernel on a direct re-step)
                h = step.t1 - step.t0
                theta = float(located[0])
                other = None if math.isnan(theta) else (step.t0 + theta * h, self.meet_index)
            elif self._meet_arrays is not None and _COMPILED_MEET:  # (the same, compiled)
                meet_event = kernel_module().meet_event

                compiled: Any = meet_event
                h = step.t1 - step.t0
                theta = float(
                    compiled(step._node_values(), step.t0, h, self.rhs.origin, *self._meet_arrays)
                )
                other = None if math.isnan(theta) else (step.t0 + theta * h, self.meet_index)
            else:
                # (the scan's values at the anchors first: no other curve at or below this
                # one at any anchor after the start is no crossing, as _first_event finds)
                meet = self.meet
                assert meet is not None
                node = step._node_values()
                g = meet.values(node)[0]
                if not step.exact and np.any(g[1:] <= step.margin() * np.abs(node[1, 1:])):
                    # (near another curve on the cheaper anchors: the exact re-steps decide
                    # the crossing, as kernel.run_steps does for the curves it scans; unlike
                    # there, an event the kernel located on a direct re-step is kept, not
                    # scanned again on these anchors — it is as accurate, ~2e-12 in the time)
                    g = meet.values(step.exact_anchors())[0]
                other = _first_event(step, meet) if np.any(g[1:] <= 0) else None
            if other is not None:
                t_m = other[0]
                if (
                    hit is None
                    or (t_m - hit[0]) * (step.t1 - step.t0) < 0
                    or (t_m == hit[0] and self.meet_index < hit[1])
                ):
                    hit = (t_m, self.meet_index)
        self.t, self.y = step.t1, step.y1
        self.last_step_size = h_next
        return step, hit


def compiled_kernel(limits: ProjectedLimits) -> Any:
    """The compiled kernel of ``limits`` (a :class:`toptrack.solver.kernel.Kernel`, built once
    per object), or ``None``."""
    if not jit_enabled():
        return None
    cached = limits.__dict__.get("_kernel", False)
    if cached is False:
        cached = kernel_module().Kernel.create(limits)
        limits.__dict__["_kernel"] = cached
    if cached is not None:
        note_compiled()
    return cached


def _window(knots: list[float], s_now: float, direction: int) -> tuple[float, float] | None:
    """``[left, right]`` just inside the breakpoints ``knots`` (ascending) around ``s_now``
    (on the side the curve moves into when it sits on one)."""
    if not knots:
        return None
    if math.isnan(s_now):  # (no breakpoint compares with it: no window)
        return -math.inf, math.inf
    i = bisect_right(knots, s_now) if direction > 0 else bisect_left(knots, s_now)
    lo = math.nextafter(knots[i - 1], math.inf) if i > 0 else -math.inf
    hi = math.nextafter(knots[i], -math.inf) if i < len(knots) else math.inf
    return lo, hi


def _inertia(limits: ProjectedLimits, rhs: PhaseRhs, sigma: float, row: int) -> float | None:
    """``a`` of second-order ``row`` at ``σ`` as ``rhs.coefficients`` gives it, from the
    compiled kernel's column alone (:func:`toptrack.solver.kernel.some_columns`, bitwise the
    value of the whole evaluation); ``None`` where that evaluation would not use it."""
    kernel = _evaluating_kernel(limits)
    if kernel is None:
        return None
    s = rhs.origin + sigma
    if rhs.window is not None:
        s = min(max(s, rhs.window[0]), rhs.window[1])  # (np.clip's arithmetic)
    if not kernel.edges[0] <= s <= kernel.edges[-1]:
        return None
    some_columns = kernel_module().some_columns

    out = np.empty(1)
    compiled: Any = some_columns
    compiled(kernel.edges, kernel.coef, kernel.ndeg, s, kernel.column(row), out)
    return float(out[0])


def _classify(
    limits: ProjectedLimits,
    rhs: PhaseRhs,
    spec: _EventSpec,
    y_e: FloatArray,
    mode: int,
    direction: int,
) -> tuple[Active | None, str, str]:
    """What a row event means: the next active row, or the reason the curve ends."""
    if spec.kind not in ("row", "vrow"):
        return None, "", ""
    a_k = _inertia(limits, rhs, float(y_e[0]), spec.row) if spec.kind == "row" else None
    if a_k is None:
        co = rhs.coefficients(np.array([y_e[0]]))
    sd = float(y_e[1])
    if spec.kind == "vrow":
        if rhs.active.order == 1:  # another velocity limit becomes the lower one
            return Active(spec.row, spec.side, 1), "", ""
        follow, why = _follow_velocity(limits, co, sd, direction)
        if follow is not None:
            return follow, "", ""
        return None, "vlc", why
    if a_k is None:
        a_k = float(co.a[0, spec.row])
    upper_type = spec.side * np.sign(a_k) > 0  # the row bounds s̈ from above
    name = limits.names[spec.row]
    side = "upper" if spec.side > 0 else "lower"
    if rhs.active.order == 1:  # leaving the velocity-limit curve
        if direction > 0 and upper_type:
            return Active(spec.row, spec.side), "", ""
        if direction < 0 and not upper_type and a_k != 0:
            return Active(spec.row, spec.side), "", ""
        return (
            None,
            "vlc",
            (
                f"following the {limits.vnames[rhs.active.row]} limit would "
                f"break the {side} bound of {name}"
            ),
        )
    if a_k != 0 and upper_type == (mode == MAX):
        return Active(spec.row, spec.side), "", ""
    return (
        None,
        "mvc",
        (
            f"{name} reaches its {side} bound with no admissible acceleration "
            "left (maximum velocity curve)"
        ),
    )
